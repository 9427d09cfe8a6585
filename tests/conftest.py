"""Shared Hypothesis strategies and settings."""

from __future__ import annotations

import os

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

# The default is derandomised: the README's command, and CI, see the same examples on every
# run, so a verdict never depends on the draw (a red CI is reproducible and a green one is not
# luck). "explore" and "thorough" draw new examples each run, to look for what the fixed ones miss.
_COMMON = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("default", max_examples=40, derandomize=True, **_COMMON)
settings.register_profile("ci", max_examples=40, derandomize=True, **_COMMON)
settings.register_profile("explore", max_examples=40, **_COMMON)
settings.register_profile("thorough", max_examples=500, **_COMMON)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "default")
)


def vec(bound: float, n: int = 6) -> st.SearchStrategy[np.ndarray]:
    """(n,) float64 arrays with entries in [-bound, bound]."""
    return arrays(np.float64, (n,), elements=st.floats(-bound, bound, allow_nan=False, width=64))


angles = vec(np.pi)
velocities = vec(3.0)
accelerations = vec(10.0)
payload_masses = st.floats(0.0, 5.0, allow_nan=False)
