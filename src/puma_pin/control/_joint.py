"""What the per-joint (decoupled) schemes of thesis section 5.3 share: the effective inertia
of each joint from the controller's model, and the nominal configuration it is taken at."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_vector
from ..dynamics.interface import Dynamics

__all__ = ["Q_NOMINAL", "effective_inertia"]

Q_NOMINAL = (0.1, 0.1, 0.1, 0.1, 0.1, 0.1)
"""The configuration, rad, at which a decoupled scheme reads each joint's effective inertia
``D^_ii`` from its model: the start of the thesis's path (every joint at 0.1 rad)."""


def effective_inertia(model: Dynamics, q_nominal: ArrayLike) -> FloatArray:
    """(n,) ``D^_ii(q_nominal)``, kg m^2: the diagonal of the model's mass matrix (motor inertia
    included), the joint's inertia if every other joint were locked."""
    q = check_vector("q_nominal", q_nominal, model.n)
    out: FloatArray = np.diag(model.mass_matrix(q)).copy()
    return out
