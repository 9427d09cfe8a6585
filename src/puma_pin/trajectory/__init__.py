"""Path planning (thesis chapter 3, JPLAN): joint-space paths and the Cartesian straight line.

Layer 2 (beside dynamics): may import :mod:`puma_pin.model` and :mod:`puma_pin.kinematics`.

* :mod:`.paths` -- quintic, linear segments with parabolic blends, via points, sampling;
* :mod:`.cartesian` -- a straight line by joint-space via points within a deviation bound.
"""
