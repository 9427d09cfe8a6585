"""Forward kinematics in Craig's modified DH convention (thesis KPUMA / RPUMA).

``T(i-1 -> i) = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i + theta_i) Tz(d_i)``; frame 0 has ``z0`` up
on axis 1 at shoulder height.

References
----------
J. J. Craig, *Introduction to Robotics: Mechanics and Control*, 2nd ed., 1989, eq. 3.6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .dynamics import FloatArray, check_vector
from .parameters import AKB86, ArmParameters

__all__ = [
    "IKSolutions",
    "Singularities",
    "UnreachablePose",
    "check_pose",
    "check_puma_geometry",
    "euler_zyx_to_matrix",
    "inverse_kinematics",
    "inverse_kinematics_euler",
    "jacobian",
    "link_transform",
    "link_transforms",
    "manipulability",
    "matrix_to_euler_zyx",
    "pose",
    "potential_energy",
    "rigid_inverse",
    "rot_x",
    "rot_y",
    "rot_z",
    "singularities",
    "tool_pose",
]


def link_transform(alpha: float, a: float, theta: float, d: float) -> FloatArray:
    """(4, 4) ``T(i-1 -> i)`` of one modified-DH link (Craig eq. 3.6).

    >>> float(link_transform(0.0, 1.0, 0.0, 0.0)[0, 3])
    1.0
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    ct, st = math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def link_transforms(q: ArrayLike, params: ArmParameters = AKB86) -> FloatArray:
    """(n, 4, 4) poses ``T_0^i`` of every link frame i = 1..n in frame 0 (KPUMA).

    >>> t = link_transforms(np.zeros(6))
    >>> np.round(t[3][:3, 3], 4).tolist()  # the wrist centre at the zero pose
    [0.4115, 0.1501, 0.4331]
    """
    q = check_vector("q", q, params.n)
    out = np.empty((params.n, 4, 4))
    t = np.eye(4)
    for i, link in enumerate(params.links):
        t = t @ link_transform(link.alpha, link.a, q[i] + link.theta, link.d)
        out[i] = t
    return out


def potential_energy(q: ArrayLike, params: ArmParameters = AKB86) -> float:
    """Gravitational potential energy ``sum_i m_i g z_i`` of the link centres of mass, J.

    >>> lowered = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])  # q2 > 0 swings the upper arm down
    >>> potential_energy(lowered) < potential_energy(np.zeros(6))
    True
    """
    ts = link_transforms(q, params)
    heights = [(t @ np.append(k.com_array, 1.0))[2] for t, k in zip(ts, params.links, strict=True)]
    return float(params.gravity * np.dot(params.masses, heights))


def tool_pose(
    q: ArrayLike, params: ArmParameters = AKB86, tool: ArrayLike | None = None
) -> FloatArray:
    """(4, 4) pose of the last frame, ``T_0^n``, optionally times a ``tool`` (4, 4) transform."""
    t = link_transforms(q, params)[-1]
    if tool is not None:
        tool_t = np.asarray(tool, dtype=np.float64)
        if tool_t.shape != (4, 4):
            raise ValueError(f"tool must have shape (4, 4), got {tool_t.shape}")
        t = t @ tool_t
    out: FloatArray = t
    return out


# --------------------------------------------------------------------------------------------
# Rotations and Euler angles
# --------------------------------------------------------------------------------------------
def rot_x(a: float) -> FloatArray:
    """(3, 3) rotation about x by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> FloatArray:
    """(3, 3) rotation about y by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """(3, 3) rotation about z by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zyx_to_matrix(alpha: float, beta: float, gamma: float) -> FloatArray:
    """(3, 3) ``R = Rz(alpha) Ry(beta) Rx(gamma)``: Craig's Z-Y-X Euler angles (eq. 2.64).

    >>> r = euler_zyx_to_matrix(0.1, 0.2, 0.3)
    >>> bool(np.allclose(r, rot_z(0.1) @ rot_y(0.2) @ rot_x(0.3)))
    True
    """
    return rot_z(alpha) @ rot_y(beta) @ rot_x(gamma)


def matrix_to_euler_zyx(r: ArrayLike) -> tuple[float, float, float]:
    """``(alpha, beta, gamma)`` of a rotation matrix (Craig eq. 2.66), ``beta`` in [-pi/2, pi/2].

    At ``beta = +-pi/2`` (gimbal lock) only ``alpha -+ gamma`` is defined: ``alpha = 0`` is chosen.

    >>> [round(x, 12) for x in matrix_to_euler_zyx(euler_zyx_to_matrix(0.1, 0.2, 0.3))]
    [0.1, 0.2, 0.3]
    """
    m = np.asarray(r, dtype=np.float64)
    if m.shape != (3, 3):
        raise ValueError(f"r must have shape (3, 3), got {m.shape}")
    cb = math.hypot(m[0, 0], m[1, 0])
    beta = math.atan2(-m[2, 0], cb)
    if cb < 1e-12:
        return 0.0, beta, math.copysign(1.0, beta) * math.atan2(m[0, 1], m[1, 1])
    return math.atan2(m[1, 0], m[0, 0]), beta, math.atan2(m[2, 1], m[2, 2])


def pose(
    position: ArrayLike, alpha: float = 0.0, beta: float = 0.0, gamma: float = 0.0
) -> FloatArray:
    """(4, 4) homogeneous pose from a position (3,) m and Z-Y-X Euler angles, rad."""
    t = np.eye(4)
    t[:3, :3] = euler_zyx_to_matrix(alpha, beta, gamma)
    t[:3, 3] = check_vector("position", position, 3)
    return t


def rigid_inverse(t: FloatArray) -> FloatArray:
    """(4, 4) inverse of a rigid transform, ``[R^T, -R^T p]`` (no general matrix inverse).

    >>> t = pose((1.0, 2.0, 3.0), 0.3, 0.2, 0.1)
    >>> bool(np.allclose(rigid_inverse(t) @ t, np.eye(4)))
    True
    """
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def check_pose(name: str, t: ArrayLike, tol: float = 1e-9) -> FloatArray:
    """Validate a 4x4 rigid transform (orthonormal rotation, det +1, last row 0 0 0 1)."""
    m = np.asarray(t, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"{name} must have shape (4, 4), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite")
    r = m[:3, :3]
    if (
        np.max(np.abs(r.T @ r - np.eye(3))) > tol
        or abs(np.linalg.det(r) - 1.0) > tol
        or np.max(np.abs(m[3] - [0.0, 0.0, 0.0, 1.0])) > tol
    ):
        raise ValueError(
            f"{name} must be a rigid transform (rotation with det +1, last row 0 0 0 1)"
        )
    return m


# --------------------------------------------------------------------------------------------
# Inverse kinematics (IKPUMA), re-derived for the AKB86 frames
# --------------------------------------------------------------------------------------------
_PUMA_ALPHAS = (0.0, -math.pi / 2, 0.0, math.pi / 2, -math.pi / 2, math.pi / 2)


def check_puma_geometry(params: ArmParameters) -> None:
    """Raise ``ValueError`` unless ``params`` has the AKB86 PUMA kinematic structure.

    Six joints; twists (0, -90, 0, 90, -90, 90) degrees; ``a0 = d1 = a1 = 0``; a spherical wrist
    (``a4 = d5 = a5 = d6 = 0``); no angle offsets. The closed forms (inverse kinematics, the
    explicit model) hold only for it; lengths ``d2, a2, d3, a3, d4`` are free.
    """
    if params.n != 6:
        raise ValueError(f"params must have six joints for the PUMA closed forms, got {params.n}")
    links = params.links
    for i, (link, alpha) in enumerate(zip(links, _PUMA_ALPHAS, strict=True)):
        if abs(link.alpha - alpha) > 1e-12 or link.theta != 0.0:
            raise ValueError(f"params: joint {i} must have twist {alpha:+.4f} rad and no offset")
    if not links[0].a == links[0].d == links[1].a == 0.0:
        raise ValueError("params: the PUMA closed forms need a0 = d1 = a1 = 0")
    if not links[4].a == links[4].d == links[5].a == links[5].d == 0.0:
        raise ValueError(
            "params: the PUMA closed forms need a spherical wrist (a4 = d5 = a5 = d6 = 0)"
        )


class UnreachablePose(ValueError):
    """The requested pose is outside the workspace; ``distance`` (m) says by how much."""

    def __init__(self, message: str, distance: float) -> None:
        super().__init__(message)
        self.distance = distance


@dataclass(frozen=True)
class IKSolutions:
    """The 8 closed-form solutions of one pose, in a fixed order.

    Attributes
    ----------
    q : (8, 6) float, rad, each angle in (-pi, pi]
    labels : 8 str
        ``"shoulder/elbow/wrist"``, shoulder ``left | right``, elbow ``up | down``, wrist
        ``noflip | flip``, in the order ``left/up/noflip, left/up/flip, left/down/noflip, ...,
        right/down/flip``. *left*: the wrist centre is in front of the shoulder
        (``X = c1 px + s1 py >= 0``), so the shoulder offset d2 + d3 is on the arm's left (the
        zero pose is left). *up*: the elbow lies above the line from the shoulder to the wrist
        centre. *noflip*: ``sin q5 >= 0``.
    wrist_singular : (8,) bool
        True where ``s5 = 0``; there only ``q4 + q6`` (or ``q4 - q6`` when ``q5 = pi``) is
        defined and the canonical choice is ``q4 = 0`` (noflip) or ``q4 = pi`` (flip).
    """

    q: FloatArray
    labels: tuple[str, ...]
    wrist_singular: FloatArray

    def __getitem__(self, label: str) -> FloatArray:
        """The (6,) solution with a given label, e.g. ``sol["left/down/noflip"]``."""
        try:
            row: FloatArray = self.q[self.labels.index(label)]
            return row
        except ValueError:
            raise KeyError(f"label must be one of {self.labels}, got {label!r}") from None

    def within_limits(self, params: ArmParameters = AKB86) -> FloatArray:
        """(8,) bool: the solutions inside the parameter set's joint limits (mod 2 pi)."""
        lim = params.q_limits
        inside: FloatArray = np.array(
            [
                all(_angle_in(qi, lo, hi) for qi, (lo, hi) in zip(row, lim, strict=True))
                for row in self.q
            ]
        )
        return inside

    def closest(self, q_ref: ArrayLike) -> FloatArray:
        """The (6,) solution nearest to ``q_ref`` (angle differences wrapped to (-pi, pi])."""
        ref = check_vector("q_ref", q_ref, 6)
        d = _wrap(self.q - ref)
        out: FloatArray = ref + d[int(np.argmin(np.sum(d * d, axis=1)))]
        return out


def _angle_in(q: float, lo: float, hi: float) -> bool:
    """Whether some ``q + 2 pi k`` lies in ``[lo, hi]``."""
    k = math.ceil((lo - q) / (2 * math.pi))
    return q + 2 * math.pi * k <= hi + 1e-12


def _wrap(a: FloatArray) -> FloatArray:
    """Angles to (-pi, pi]."""
    out: FloatArray = np.pi - np.mod(np.pi - a, 2 * np.pi)
    return out


_WRIST_SINGULAR = 1e-10  # |s5| below this is treated as the wrist singularity


def inverse_kinematics(
    t: ArrayLike, params: ArmParameters = AKB86, tool: ArrayLike | None = None
) -> IKSolutions:
    """All 8 closed-form inverse-kinematics solutions of a pose (thesis IKPUMA, Appendix A).

    Re-derived for the AKB86 frames. The wrist centre ``p`` (frames 4-6 share an origin) fixes
    the arm: ``-s1 px + c1 py = d2 + d3`` (q1, two shoulder solutions), then in the arm plane
    ``X = c1 px + s1 py``, ``Z = pz``: ``a3 c3 + d4 s3 = (X^2 + Z^2 - a2^2 - a3^2 - d4^2) / (2 a2)``
    (q3, two elbow solutions) and ``(X, -Z) = Rz(q2) (a2 + a3 c3 + d4 s3, a3 s3 - d4 c3)`` (q2).
    The wrist: ``R_3^6 Rx(-90 deg) = Ry(-q4) Rz(q5) Ry(-q6)``, a Y-Z-Y Euler set (two solutions).

    Parameters
    ----------
    t : (4, 4) float
        Target pose of frame 6 (of the tool frame if ``tool`` is given) in frame 0, m.
    params : ArmParameters
        Needs the PUMA structure (:func:`check_puma_geometry`).
    tool : (4, 4) float, optional
        Tool frame in frame 6.

    Returns
    -------
    IKSolutions

    Raises
    ------
    UnreachablePose
        With the distance (m) by which the wrist centre is out of reach.
    ValueError
        If ``t`` is not a rigid transform.

    >>> sol = inverse_kinematics(tool_pose(np.zeros(6)))
    >>> np.round(sol["left/down/noflip"], 12).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    check_puma_geometry(params)
    target = check_pose("t", t)
    if tool is not None:
        target = target @ rigid_inverse(check_pose("tool", tool))
    links = params.links
    d23, a2, a3, d4 = links[1].d + links[2].d, links[2].a, links[3].a, links[3].d
    px, py, pz = target[:3, 3]
    r = target[:3, :3]
    r_xy2 = px * px + py * py
    if r_xy2 < d23 * d23:
        gap = abs(d23) - math.sqrt(r_xy2)
        raise UnreachablePose(
            f"wrist centre lies {gap:.6g} m inside the shoulder-offset cylinder", gap
        )
    rho3, psi = math.hypot(a3, d4), math.atan2(d4, a3)
    plane = math.sqrt(r_xy2 - d23 * d23)  # |X|
    dist = math.hypot(plane, pz)  # wrist centre from the shoulder, in the arm plane
    k = (dist * dist - a2 * a2 - rho3 * rho3) / (2.0 * a2)
    if abs(k) > rho3:
        gap = dist - (abs(a2) + rho3) if k > 0 else abs(abs(a2) - rho3) - dist
        raise UnreachablePose(f"wrist centre is {gap:.6g} m out of reach", gap)
    phi, spread = math.atan2(py, px), math.acos(max(-1.0, min(1.0, k / rho3)))
    rows: list[FloatArray] = []
    labels: list[str] = []
    singular: list[bool] = []
    for shoulder, x in (("left", plane), ("right", -plane)):
        q1 = phi - math.atan2(d23, x)
        arms = []
        for branch in (1.0, -1.0):
            q3 = psi + branch * spread
            u, v = a2 + a3 * math.cos(q3) + d4 * math.sin(q3), a3 * math.sin(q3) - d4 * math.cos(q3)
            q2 = math.atan2(-pz, x) - math.atan2(v, u)
            elbow = (a2 * math.cos(q2), -a2 * math.sin(q2))  # elbow in the arm plane (X, Z)
            height = (x * elbow[1] - pz * elbow[0]) * (1.0 if x >= 0.0 else -1.0)
            arms.append((height, q2, q3))
        arms.sort(key=lambda a: -a[0])  # the elbow above the shoulder-wrist line first: "up"
        for elbow_label, (_, q2, q3) in zip(("up", "down"), arms, strict=True):
            r03 = link_transforms(np.array([q1, q2, q3, 0.0, 0.0, 0.0]), params)[2][:3, :3]
            m = r03.T @ r @ rot_x(-math.pi / 2)  # = Ry(-q4) Rz(q5) Ry(-q6)
            c5, s5_abs = m[1, 1], math.hypot(m[1, 0], m[1, 2])
            for wrist, sign in (("noflip", 1.0), ("flip", -1.0)):
                if s5_abs > _WRIST_SINGULAR:
                    s5 = sign * s5_abs
                    q5 = math.atan2(s5, c5)
                    q4 = math.atan2(-m[2, 1] / s5, -m[0, 1] / s5)
                    q6 = math.atan2(-m[1, 2] / s5, m[1, 0] / s5)
                else:
                    q5 = math.atan2(0.0, c5)
                    q4 = 0.0 if sign > 0 else math.pi
                    p = rot_z(q5).T @ rot_y(q4) @ m  # = Ry(-q6)
                    q6 = -math.atan2(p[0, 2], p[0, 0])
                rows.append(np.array([q1, q2, q3, q4, q5, q6]))
                labels.append(f"{shoulder}/{elbow_label}/{wrist}")
                singular.append(s5_abs <= _WRIST_SINGULAR)
    return IKSolutions(
        q=_wrap(np.array(rows)), labels=tuple(labels), wrist_singular=np.array(singular)
    )


def inverse_kinematics_euler(
    position: ArrayLike,
    alpha: float,
    beta: float,
    gamma: float,
    params: ArmParameters = AKB86,
    tool: ArrayLike | None = None,
) -> IKSolutions:
    """Inverse kinematics of a position (3,) m and Z-Y-X Euler angles (thesis px, py, pz, alpha,
    beta, gamma)."""
    return inverse_kinematics(pose(position, alpha, beta, gamma), params, tool)


# --------------------------------------------------------------------------------------------
# Jacobian and singularities
# --------------------------------------------------------------------------------------------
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
    links = params.links
    a2, a3, d4 = links[2].a, links[3].a, links[3].d
    psi = math.atan2(d4, a3)
    x = a2 * math.cos(q[1]) + a3 * math.cos(q[1] + q[2]) + d4 * math.sin(q[1] + q[2])
    return Singularities(
        elbow=math.sin(q[2] - psi), shoulder=x, wrist=math.sin(q[4]), tolerance=tolerance
    )
