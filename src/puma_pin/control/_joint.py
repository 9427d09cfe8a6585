"""What the per-joint (decoupled) schemes of thesis section 5.3 share: the effective inertia
of each joint from the controller's model, the nominal configuration it is taken at, and how a
controller of N arms shows and updates its per-arm numbers."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_vector
from ..dynamics.interface import Dynamics

__all__ = ["Q_NOMINAL", "by_arm", "effective_inertia", "where_arms"]

Q_NOMINAL = (0.1, 0.1, 0.1, 0.1, 0.1, 0.1)
"""The configuration, rad, at which a decoupled scheme reads each joint's effective inertia
``D^_ii`` from its model: the start of the thesis's path (every joint at 0.1 rad)."""


def effective_inertia(model: Dynamics, q_nominal: ArrayLike) -> FloatArray:
    """(n,) ``D^_ii(q_nominal)``, kg m^2: the diagonal of the model's mass matrix (motor inertia
    included), the joint's inertia if every other joint were locked."""
    q = check_vector("q_nominal", q_nominal, model.n)
    out: FloatArray = np.diag(model.mass_matrix(q)).copy()
    return out


def by_arm(rows: FloatArray, arms: int) -> FloatArray:
    """Per-arm numbers ``rows`` (N, ...) as a controller shows them: one arm's without the arm
    axis, else the rows (as :attr:`~.base.ArrayController.state`)."""
    out: FloatArray = rows[0] if arms == 1 else rows
    return out


def where_arms(arms: np.ndarray[Any, Any], new: FloatArray, old: FloatArray) -> FloatArray:
    """``new`` (N, ...) on the arms where ``arms`` (N,) bool is true, ``old`` on the others."""
    if arms.all():
        return new
    out: FloatArray = np.where(arms.reshape(-1, *[1] * (new.ndim - 1)), new, old)
    return out
