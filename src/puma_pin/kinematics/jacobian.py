"""Geometric Jacobian, manipulability and the PUMA's singularity margins."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_real, check_vector
from ..model.dh import check_puma_geometry
from ..model.parameters import AKB86, ArmParameters
from .forward import link_transforms

__all__ = ["Singularities", "jacobian", "manipulability", "singularities"]


def jacobian(
    q: ArrayLike, params: ArmParameters = AKB86, point: str | ArrayLike = "flange"
) -> FloatArray:
    """(6, n) geometric Jacobian in frame 0: rows ``[v (m/s); w (rad/s)]`` per unit ``qd``.

    Column i is ``[z_i x (p - o_i); z_i]`` with ``z_i, o_i`` joint i's axis and origin.

    Parameters
    ----------
    point : "flange" | "wrist" | (3,) float
        The point whose velocity ``v`` is: frame n's origin, the wrist centre (frame 4's origin),
        or a point given in frame n (a tool point), m.
    """
    ts = link_transforms(q, params)
    if isinstance(point, str):
        if point not in ("flange", "wrist"):
            raise ValueError(f"point must be 'flange', 'wrist' or a (3,) array, got {point!r}")
        p = ts[-1][:3, 3] if point == "flange" else ts[3][:3, 3]
    else:
        p = ts[-1][:3, :3] @ check_vector("point", point, 3) + ts[-1][:3, 3]
    z, o = ts[:, :3, 2], ts[:, :3, 3]
    j = np.empty((6, params.n))
    j[:3] = np.cross(z, p - o).T
    j[3:] = z.T
    return j


def manipulability(
    q: ArrayLike, params: ArmParameters = AKB86, point: str | ArrayLike = "flange"
) -> float:
    """Yoshikawa's manipulability ``sqrt(det(J J^T))`` (= ``|det J|`` for six joints).

    Computed as the product of J's singular values, which stays accurate near a singularity
    (the square root of ``det(J J^T)`` would turn its round-off of 1e-18 into 1e-9).
    """
    j = jacobian(q, params, point)
    return float(np.prod(np.linalg.svd(j, compute_uv=False)))


@dataclass(frozen=True)
class Singularities:
    """Distances from the PUMA's three singularities and whether each is reached.

    ``|det J_wrist| = |a2| rho3 |elbow| |shoulder| |wrist|`` (J at the wrist centre), so the
    Jacobian is singular exactly when one margin vanishes.

    Attributes
    ----------
    elbow : float
        ``sin(q3 - psi)``, ``psi = atan2(d4, a3)``, ``rho3 = hypot(a3, d4)``: 0 with the arm
        stretched out or folded back (workspace boundary).
    shoulder : float, m
        ``X = a2 c2 + a3 c23 + d4 s23``: 0 with the wrist centre on the vertical plane through
        axis 1 normal to the arm (for an arm without shoulder offset, on axis 1).
    wrist : float
        ``sin q5``: 0 with axes 4 and 6 aligned.
    """

    elbow: float
    shoulder: float
    wrist: float
    tolerance: float

    @property
    def any(self) -> bool:
        """True if any margin is within the tolerance."""
        return bool(self.at_elbow or self.at_shoulder or self.at_wrist)

    @property
    def at_elbow(self) -> bool:
        return abs(self.elbow) <= self.tolerance

    @property
    def at_shoulder(self) -> bool:
        return abs(self.shoulder) <= self.tolerance

    @property
    def at_wrist(self) -> bool:
        return abs(self.wrist) <= self.tolerance


def singularities(
    q: ArrayLike, params: ArmParameters = AKB86, tolerance: float = 1e-6
) -> Singularities:
    """The three singularity margins of a configuration (see :class:`Singularities`).

    >>> singularities(np.array([0.0, 0.3, 0.5, 0.2, 0.0, 0.1])).at_wrist
    True
    """
    check_puma_geometry(params)
    q = check_vector("q", q, 6)
    tolerance = check_real("tolerance", tolerance, low=0.0)
    links = params.links
    a2, a3, d4 = links[2].a, links[3].a, links[3].d
    psi = math.atan2(d4, a3)
    x = a2 * math.cos(q[1]) + a3 * math.cos(q[1] + q[2]) + d4 * math.sin(q[1] + q[2])
    return Singularities(
        elbow=math.sin(q[2] - psi), shoulder=x, wrist=math.sin(q[4]), tolerance=tolerance
    )
