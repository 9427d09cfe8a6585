"""Closed-form inverse kinematics of the PUMA 560 (thesis IKPUMA, Appendix A), re-derived for the
AKB86 frames: all 8 solutions, labelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_vector
from ..model.dh import check_puma_geometry
from ..model.parameters import AKB86, ArmParameters
from .forward import link_transforms, tool_pose  # noqa: F401 (doctest)
from .rotations import check_pose, pose, rigid_inverse, rot_x, rot_y, rot_z

__all__ = ["IKSolutions", "UnreachablePose", "inverse_kinematics", "inverse_kinematics_euler"]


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
        """(8,) bool: the solutions inside the parameter set's joint limits (mod 2 pi).

        Parameters
        ----------
        params : ArmParameters
            Whose ``q_limits`` to test; default AKB86. Must have as many joints as the solutions.

        Returns
        -------
        (8,) bool ndarray
            True where some ``q + 2 pi k`` of every joint lies within its limits.
        """
        n = self.q.shape[1]
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters of {n} joints, got {params!r:.60}")
        if params.n != n:
            raise ValueError(f"params must be an ArmParameters of {n} joints, got {params.n}")
        lim = params.q_limits
        inside: FloatArray = np.array(
            [
                all(_angle_in(qi, lo, hi) for qi, (lo, hi) in zip(row, lim, strict=True))
                for row in self.q
            ]
        )
        return inside

    def closest(self, q_ref: ArrayLike) -> FloatArray:
        """The (6,) solution nearest to ``q_ref`` (angle differences wrapped to (-pi, pi]).

        Parameters
        ----------
        q_ref : (6,) float, rad
            Reference configuration, e.g. the arm's current one.

        Returns
        -------
        (6,) float ndarray, rad
            ``q_ref`` plus the wrapped difference to the nearest solution (so it is continuous
            with ``q_ref``, not wrapped itself).
        """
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
_RX_MINUS_90 = rot_x(-math.pi / 2)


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
        Needs the PUMA structure (``check_puma_geometry``: a spherical wrist, axes 2 and 3
        parallel).
    tool : (4, 4) float, optional
        Tool frame in frame 6.

    Returns
    -------
    IKSolutions
        The 8 solutions in a fixed order, their labels and where the wrist is singular.

    Raises
    ------
    UnreachablePose
        With the distance (m) by which the wrist centre is out of reach.
    ValueError
        If ``t`` is not a rigid transform.

    Examples
    --------
    >>> sol = inverse_kinematics(tool_pose(np.zeros(6)))
    >>> np.round(sol["left/down/noflip"], 12).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    check_puma_geometry(params)
    target = check_pose("t", t)
    who = "t"  # what an unreachable pose's message blames
    if tool is not None:
        target = target @ rigid_inverse(check_pose("tool", tool))
        who = "t and tool"
    links = params.links
    d23, a2, a3, d4 = links[1].d + links[2].d, links[2].a, links[3].a, links[3].d
    px, py, pz = target[:3, 3]
    r = target[:3, :3]
    if not math.isfinite(px * px + py * py + pz * pz):  # so far that |p|^2 overflows
        gap = math.hypot(px, py, pz)  # the arm's reach, under 2 m, is lost in rounding
        raise UnreachablePose(f"{who}: wrist centre is {gap:.6g} m out of reach", gap)
    r_xy2 = px * px + py * py
    if r_xy2 < d23 * d23:
        gap = abs(d23) - math.sqrt(r_xy2)
        raise UnreachablePose(
            f"{who}: wrist centre lies {gap:.6g} m inside the shoulder-offset cylinder", gap
        )
    rho3, psi = math.hypot(a3, d4), math.atan2(d4, a3)
    plane = math.sqrt(r_xy2 - d23 * d23)  # |X|
    dist = math.hypot(plane, pz)  # wrist centre from the shoulder, in the arm plane
    k = (dist * dist - a2 * a2 - rho3 * rho3) / (2.0 * a2)
    if abs(k) > rho3:
        gap = dist - (abs(a2) + rho3) if k > 0 else abs(abs(a2) - rho3) - dist
        raise UnreachablePose(f"{who}: wrist centre is {gap:.6g} m out of reach", gap)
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
            m = r03.T @ r @ _RX_MINUS_90  # = Ry(-q4) Rz(q5) Ry(-q6)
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
    beta, gamma).

    Parameters
    ----------
    position : (3,) float, m
        Target origin of frame 6 (of the tool frame if ``tool`` is given) in frame 0.
    alpha, beta, gamma : float, rad
        Target orientation, ``R = Rz(alpha) Ry(beta) Rx(gamma)``.
    params : ArmParameters
        As :func:`inverse_kinematics`.
    tool : (4, 4) float, optional
        Tool frame in frame 6.

    Returns
    -------
    IKSolutions
        ``inverse_kinematics(pose(position, alpha, beta, gamma), params, tool)``.
    """
    return inverse_kinematics(pose(position, alpha, beta, gamma), params, tool)
