"""The Hypothesis strategies the tests share (the profiles are set in ``conftest.py``)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays


def vec(bound: float, n: int = 6) -> st.SearchStrategy[np.ndarray]:
    """(n,) float64 arrays with entries in [-bound, bound]."""
    return arrays(np.float64, (n,), elements=st.floats(-bound, bound, allow_nan=False, width=64))


def point3(bound: float) -> st.SearchStrategy[tuple[float, float, float]]:
    """Three floats in [-bound, bound]: an offset such as a centre of mass."""
    return st.tuples(*[st.floats(-bound, bound)] * 3)


angles = vec(np.pi)
"""Joint angles: every joint in [-pi, pi]."""
velocities = vec(3.0)
"""Joint velocities, rad/s."""
accelerations = vec(10.0)
"""Joint accelerations, rad/s^2."""
payload_masses = st.floats(0.0, 5.0, allow_nan=False)
"""Payload masses, kg, from none to the thesis's full load."""
coms = point3(0.1)
"""A payload's centre of mass in the flange frame, m."""
durations = st.floats(0.1, 5.0)
"""Path durations, s."""
yaw = st.floats(-math.pi, math.pi)
"""Z-Y-X Euler yaw (and roll): the whole turn."""
pitch = st.floats(-math.pi / 2, math.pi / 2)
"""Z-Y-X Euler pitch: the half turn where the angles are unique."""
