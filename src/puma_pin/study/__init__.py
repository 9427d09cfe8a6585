"""Studies: the thesis's chapter 6 and beyond.

Layer 5: may import every layer below (and Pinocchio).

* :mod:`.robustness` -- Monte Carlo over parameter error, computed torque against adaptive
  control, in chunks on any executor.
"""
