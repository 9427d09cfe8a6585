"""A Cartesian straight line approximated by joint-space via points (Taylor 1979; thesis ch. 3).

References
----------
R. H. Taylor, "Planning and execution of straight line manipulator trajectories", IBM J. Res.
Develop. 23(4), 1979.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation, Slerp

from .._checks import FloatArray, _as_real, check_vector
from ..kinematics.forward import tool_pose
from ..kinematics.inverse import UnreachablePose, inverse_kinematics
from ..kinematics.rotations import check_pose
from ..model.parameters import AKB86, ArmParameters
from .paths import State, ViaPath, _duration, _positive

__all__ = ["StraightLine", "line_poses", "straight_line"]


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
        """The path's state at given times (:meth:`ViaPath.evaluate` of ``path``).

        Parameters
        ----------
        t : (N,) float, s
            Times, a 1-D array.

        Returns
        -------
        q, qd, qdd : (N, 6) float ndarray
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        """
        return self.path.evaluate(t)


def _distance_to_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    s = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    out: FloatArray = np.linalg.norm(p - (a + s[:, None] * ab), axis=1)
    return out


def line_poses(start: ArrayLike, goal: ArrayLike, s: ArrayLike) -> FloatArray:
    """(N, 4, 4) poses a fraction ``s`` (N,) of the way along the line from ``start`` to ``goal``.

    The position moves linearly, the orientation by quaternion slerp (SciPy's ``Slerp``): about
    the fixed axis of ``R_start^T R_goal``, at constant rate, the short way round (at a half turn
    exactly, either way is as short; SciPy's choice is kept). ``s = 0`` and ``s = 1`` give
    ``start`` and ``goal`` themselves, not a round-off copy.

    Parameters
    ----------
    start, goal : (4, 4) float
        Rigid transforms.
    s : (N,) float in [0, 1]
        Fractions of the way.

    Returns
    -------
    (N, 4, 4) float ndarray
        The poses, in the frame of ``start`` and ``goal``.

    Examples
    --------
    >>> from puma_pin.kinematics.rotations import rot_x
    >>> goal = np.eye(4)
    >>> goal[:3, :3] = rot_x(np.pi - 1e-7)
    >>> half = line_poses(np.eye(4), goal, [0.5])[0, :3, :3]
    >>> bool(np.allclose(half, rot_x((np.pi - 1e-7) / 2), atol=1e-15))
    True
    """
    t0, t1 = check_pose("start", start), check_pose("goal", goal)
    frac = _as_real("s", s, "(N,)")
    if frac.ndim != 1 or not np.all((frac >= 0.0) & (frac <= 1.0)):
        raise ValueError(f"s must be a 1-D array of fractions in [0, 1], got {frac!r}")
    ends = Rotation.from_matrix(np.array([t0[:3, :3], t1[:3, :3]]))
    out = np.tile(np.eye(4), (len(frac), 1, 1))
    out[:, :3, :3] = Slerp([0.0, 1.0], ends)(frac).as_matrix()
    out[:, :3, 3] = t0[:3, 3] + frac[:, None] * (t1[:3, 3] - t0[:3, 3])
    out[frac == 0.0] = t0
    out[frac == 1.0] = t1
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

    The line is cut into equally spaced points (:func:`line_poses`: orientation by slerp);
    each is converted by inverse kinematics, keeping the solution nearest the previous one; a
    :class:`ViaPath` joins them at times proportional to distance. While the flange's largest
    deviation from the line exceeds ``tolerance`` the number of points is doubled (Taylor 1979,
    thesis chapter 3).

    Parameters
    ----------
    q_start : (6,) float, rad
        Where the arm starts; the line starts at its flange's pose.
    goal : (4, 4) float
        Target flange pose in frame 0.
    duration : float, s
        In ``(0, MAX_DURATION]``, long enough for the via points (else ``ValueError``).
    tolerance : float, m
        Largest allowed distance from the line.
    params : ArmParameters
        The arm; default AKB86.
    max_points : int
        Refinement stops with ``ValueError`` beyond this many via points.

    Returns
    -------
    StraightLine
        The joint-space path, its via points and the deviation it achieves.

    Raises
    ------
    UnreachablePose
        If a point of the line is out of reach.
    """
    q0 = check_vector("q_start", q_start, 6)
    t_goal = check_pose("goal", goal)
    _duration("duration", duration)
    _positive("tolerance", tolerance)
    if isinstance(max_points, (bool, np.bool_)) or not isinstance(max_points, (int, np.integer)):
        raise TypeError(f"max_points must be an int, got {max_points!r}")
    if max_points < 2:
        raise ValueError(f"max_points must be >= 2 (the two ends), got {max_points}")
    t_start = tool_pose(q0, params)
    a, b = t_start[:3, 3], t_goal[:3, 3]
    segments = 1
    while True:
        count = segments + 1
        knots = [q0]
        for target in line_poses(t_start, t_goal, np.linspace(0.0, 1.0, count))[1:]:
            try:
                knots.append(inverse_kinematics(target, params).closest(knots[-1]))
            except UnreachablePose as exc:
                raise UnreachablePose(
                    f"goal: the line leaves the workspace ({exc})", exc.distance
                ) from None
        try:
            path = ViaPath.through(np.array(knots), np.linspace(0.0, duration, count))
        except ValueError as exc:  # a duration too short for its segments
            raise ValueError(f"duration {duration:g} s with {count} via points: {exc}") from None
        deviation = _max_deviation(path, a, b, params)
        if deviation <= tolerance:
            return StraightLine(path, np.array(knots), deviation)
        segments *= 2
        if segments + 1 > max_points:
            raise ValueError(
                f"tolerance, max_points: {max_points} via points keep the flange only within "
                f"{deviation:.3g} m of the line, not tolerance = {tolerance:.3g} m"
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
