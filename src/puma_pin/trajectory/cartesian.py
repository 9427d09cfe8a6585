"""A Cartesian straight line approximated by joint-space via points (Taylor 1979; thesis ch. 3).

References
----------
R. H. Taylor, "Planning and execution of straight line manipulator trajectories", IBM J. Res.
Develop. 23(4), 1979.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_vector
from ..kinematics.forward import tool_pose
from ..kinematics.inverse import inverse_kinematics
from ..kinematics.rotations import check_pose
from ..model.parameters import AKB86, ArmParameters
from .paths import State, ViaPath, _positive

__all__ = ["StraightLine", "straight_line"]


@dataclass(frozen=True)
class StraightLine:
    """A joint-space via path whose flange position stays within ``max_deviation`` of a line.

    Attributes
    ----------
    path : ViaPath
    knots : (K, 6) float, rad
        IK solutions of equally spaced points of the line (the via points).
    max_deviation : float, m
        Largest distance of the flange from the line along ``path`` (found by a dense scan of
        every segment refined by a bounded scalar maximisation).
    """

    path: ViaPath
    knots: FloatArray
    max_deviation: float

    @property
    def duration(self) -> float:
        return self.path.duration

    def evaluate(self, t: ArrayLike) -> State:
        return self.path.evaluate(t)


def _distance_to_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    s = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    out: FloatArray = np.linalg.norm(p - (a + s[:, None] * ab), axis=1)
    return out


def _slerp(r0: FloatArray, r1: FloatArray, s: float) -> FloatArray:
    """Rotation a fraction ``s`` of the way from ``r0`` to ``r1``, about their relative axis."""
    rel = r0.T @ r1
    angle = math.acos(max(-1.0, min(1.0, (np.trace(rel) - 1.0) / 2.0)))
    if angle < 1e-12:
        same: FloatArray = r0.copy()
        return same
    axis = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
    axis /= 2.0 * math.sin(angle)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    th = s * angle
    out: FloatArray = r0 @ (np.eye(3) + math.sin(th) * k + (1 - math.cos(th)) * (k @ k))
    return out


def straight_line(
    q_start: ArrayLike,
    goal: ArrayLike,
    duration: float,
    tolerance: float,
    params: ArmParameters = AKB86,
    max_points: int = 257,
) -> StraightLine:
    """Move the flange along the straight line from its pose at ``q_start`` to ``goal``.

    The line is cut into equally spaced points (orientation interpolated about a fixed axis);
    each is converted by inverse kinematics, keeping the solution nearest the previous one; a
    :class:`ViaPath` joins them at times proportional to distance. While the flange's largest
    deviation from the line exceeds ``tolerance`` the number of points is doubled (Taylor 1979,
    thesis chapter 3).

    Parameters
    ----------
    q_start : (6,) float, rad
    goal : (4, 4) float
        Target flange pose in frame 0.
    duration : float, s
    tolerance : float, m
        Largest allowed distance from the line.
    max_points : int
        Refinement stops with ``ValueError`` beyond this many via points.

    Raises
    ------
    UnreachablePose
        If a point of the line is out of reach.
    """
    q0 = check_vector("q_start", q_start, 6)
    t_goal = check_pose("goal", goal)
    _positive("duration", duration)
    _positive("tolerance", tolerance)
    t_start = tool_pose(q0, params)
    a, b = t_start[:3, 3], t_goal[:3, 3]
    segments = 1
    while True:
        count = segments + 1
        knots = [q0]
        for s in np.linspace(0.0, 1.0, count)[1:]:
            target = np.eye(4)
            target[:3, :3] = _slerp(t_start[:3, :3], t_goal[:3, :3], float(s))
            target[:3, 3] = a + s * (b - a)
            knots.append(inverse_kinematics(target, params).closest(knots[-1]))
        path = ViaPath.through(np.array(knots), np.linspace(0.0, duration, count))
        deviation = _max_deviation(path, a, b, params)
        if deviation <= tolerance:
            return StraightLine(path, np.array(knots), deviation)
        segments *= 2
        if segments + 1 > max_points:
            raise ValueError(
                f"max_points: {max_points} via points keep the flange only within "
                f"{deviation:.3g} m of the line, not {tolerance:.3g} m"
            )


def _max_deviation(path: ViaPath, a: FloatArray, b: FloatArray, params: ArmParameters) -> float:
    def dist(t: float) -> float:
        q = path.evaluate(np.array([t]))[0][0]
        return float(_distance_to_segment(tool_pose(q, params)[None, :3, 3], a, b)[0])

    worst = 0.0
    for k in range(len(path.segments)):
        t0, t1 = float(path.times[k]), float(path.times[k + 1])
        grid = np.linspace(t0, t1, 17)
        values = [dist(t) for t in grid]
        i = int(np.argmax(values))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        res = scipy.optimize.minimize_scalar(
            lambda t: -dist(t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-9}
        )
        worst = max(worst, values[i], -float(res.fun))
    return worst
