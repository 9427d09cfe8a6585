"""The study of the thesis's chapter 6, reproduced and extended: scenarios as data, runs,
and the published findings checked against what a run measures.

Layer 6: may import every layer below it (model to identify) and Pinocchio.

* :mod:`.scenarios` -- the scenarios, their open settings and the sensitivity variants;
* :mod:`.run` -- building and running scenarios, on any ``concurrent.futures.Executor``;
* :mod:`.findings` -- each published finding beside the measured numbers, with a verdict.
* :mod:`.robustness` -- Monte Carlo over parameter error, computed torque against adaptive
  control, in chunks on any executor.
"""
