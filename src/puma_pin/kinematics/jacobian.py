"""Geometric Jacobian, manipulability and the PUMA's singularity margins."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_finite_result, check_real, check_vector
from ..model.dh import check_puma_geometry
from ..model.parameters import AKB86, ArmParameters
from .forward import link_transforms

__all__ = [
    "Singularities",
    "jacobian",
    "jacobian_dot",
    "jacobians",
    "manipulability",
    "singularities",
]


def jacobian(
    q: ArrayLike, params: ArmParameters = AKB86, point: str | ArrayLike = "flange"
) -> FloatArray:
    """(6, n) geometric Jacobian in frame 0: rows ``[v (m/s); w (rad/s)]`` per unit ``qd``.

    Column i is ``[z_i x (p - o_i); z_i]`` with ``z_i, o_i`` joint i's axis and origin.

    Parameters
    ----------
    q : (n,) float, rad
        Joint angles.
    params : ArmParameters
        The arm; default AKB86.
    point : "flange" | "wrist" | (3,) float
        The point whose velocity ``v`` is: frame n's origin, the wrist centre (frame 4's origin),
        or a point given in frame n (a tool point), m.

    Returns
    -------
    (6, n) float ndarray
        ``[v; w] = J qd``: the point's linear velocity (m/s) over the last link's angular
        velocity (rad/s), both in frame 0.
    """
    ts = link_transforms(q, params)
    p = _point(ts, point)
    z, o = ts[:, :3, 2], ts[:, :3, 3]
    j = np.empty((6, params.n))
    j[:3] = np.cross(z, p - o).T
    j[3:] = z.T
    return check_finite_result("jacobian", j, "point too far away")


def _point(ts: FloatArray, point: str | ArrayLike) -> FloatArray:
    if isinstance(point, str):
        if point not in ("flange", "wrist"):
            raise ValueError(f"point must be 'flange', 'wrist' or a (3,) array, got {point!r}")
        out: FloatArray = ts[-1][:3, 3] if point == "flange" else ts[3][:3, 3]
        return out
    p: FloatArray = ts[-1][:3, :3] @ check_vector("point", point, 3) + ts[-1][:3, 3]
    return check_finite_result("point", p, "point too far away")


def jacobian_dot(
    q: ArrayLike, qd: ArrayLike, params: ArmParameters = AKB86, point: str | ArrayLike = "flange"
) -> FloatArray:
    """(6, n) time derivative of :func:`jacobian` along the motion ``qd``, analytically.

    Joint i's axis ``z_i`` is fixed in link i, so ``z_i' = w_i x z_i`` with ``w_i = sum_{k<=i}
    z_k qd_k`` link i's angular velocity; its origin ``o_i`` is fixed in link i-1, so ``o_i' =
    sum_{k<i} z_k x (o_i - o_k) qd_k``; the point moves with ``p' = J_v qd``. Column i is then
    ``[z_i' x (p - o_i) + z_i x (p' - o_i'); z_i']``. ``J' qd`` is the acceleration of the
    point and of the flange's frame at ``qdd = 0`` (a test checks it against Pinocchio's
    ``getFrameJacobianTimeVariation`` and against a finite difference of :func:`jacobian`).

    Parameters
    ----------
    q : (n,) float, rad
        Joint angles.
    qd : (n,) float, rad/s
        Joint rates.
    params : ArmParameters
        The arm; default AKB86.
    point : "flange" | "wrist" | (3,) float
        As :func:`jacobian` (the wrist centre: the PUMA's axes 4-6 meet there, so it moves with
        the last link too).

    Returns
    -------
    (6, n) float ndarray
        ``dJ/dt``, in (m/s, rad/s) per rad/s per second.

    Examples
    --------
    >>> q, qd = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5]), np.full(6, 0.7)
    >>> h = 1e-6
    >>> fd = (jacobian(q + h * qd) - jacobian(q - h * qd)) / (2 * h)
    >>> bool(np.allclose(jacobian_dot(q, qd), fd, atol=1e-8))
    True
    """
    ts = link_transforms(q, params)
    v = check_vector("qd", qd, params.n)
    return check_finite_result(
        "jacobian_dot", jacobians(ts, v, _point(ts, point))[1], "qd too large"
    )


def jacobians(ts: FloatArray, qd: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(J, J')`` (6, n) each from the link transforms ``ts`` (n, 4, 4) of one configuration,
    the joint rates ``qd`` (n,) and the point ``p`` (3,) in frame 0, unchecked (what
    :func:`jacobian` and :func:`jacobian_dot` compute, from one forward-kinematics pass)."""
    n = len(ts)
    z, o = ts[:, :3, 2], ts[:, :3, 3]
    arm = p - o
    j = np.empty((6, n))
    j[:3] = np.cross(z, arm).T
    j[3:] = z.T
    w = np.cumsum(z * qd[:, None], axis=0)  # w_i, link i's angular velocity
    zd = np.cross(w, z)
    zq = z * qd[:, None]  # z_k qd_k
    od = np.zeros_like(o)
    for i in range(1, n):
        od[i] = np.sum(np.cross(zq[:i], o[i] - o[:i]), axis=0)
    pd = j[:3] @ qd
    jd = np.empty((6, n))
    jd[:3] = (np.cross(zd, arm) + np.cross(z, pd - od)).T
    jd[3:] = zd.T
    return j, jd


def manipulability(
    q: ArrayLike, params: ArmParameters = AKB86, point: str | ArrayLike = "flange"
) -> float:
    """Yoshikawa's manipulability: the product of J's singular values, ``sqrt(det(J J^T))``
    (= ``|det J|``) for six joints, ``sqrt(det(J^T J))`` for an arm of fewer.

    Computed as the product of J's singular values, which stays accurate near a singularity
    (the square root of ``det(J J^T)`` would turn its round-off of 1e-18 into 1e-9).

    Parameters
    ----------
    q : (n,) float, rad
        Joint angles.
    params : ArmParameters
        The arm; default AKB86.
    point : "flange" | "wrist" | (3,) float
        As :func:`jacobian`.

    Returns
    -------
    float
        >= 0; zero at a singularity. Mixed units (rows of m/s and rad/s), so compare it only
        between configurations of one arm and point.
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

    Parameters
    ----------
    q : (6,) float, rad
        Joint angles.
    params : ArmParameters
        A PUMA-like arm (a spherical wrist, axes 2 and 3 parallel); default AKB86.
    tolerance : float
        A margin at most this far from zero counts as reached, >= 0.

    Returns
    -------
    Singularities
        The elbow, shoulder and wrist margins and the ``at_*`` flags.

    Examples
    --------
    >>> singularities(np.array([0.0, 0.3, 0.5, 0.2, 0.0, 0.1])).at_wrist
    True
    """
    check_puma_geometry(params)
    q = check_vector("q", q, 6)
    if np.max(np.abs(q)) > 1e300:  # q2 + q3 would overflow: the same angles, reduced
        q = np.mod(q, 2.0 * math.pi)
    tolerance = check_real("tolerance", tolerance, low=0.0)
    links = params.links
    a2, a3, d4 = links[2].a, links[3].a, links[3].d
    psi = math.atan2(d4, a3)
    x = a2 * math.cos(q[1]) + a3 * math.cos(q[1] + q[2]) + d4 * math.sin(q[1] + q[2])
    return Singularities(
        elbow=math.sin(q[2] - psi), shoulder=x, wrist=math.sin(q[4]), tolerance=tolerance
    )
