"""The straight-line planner's orientation: slerp at every relative angle, exact at the knots.

The Cartesian straight line checked against independent computations.

* the flange's distance from the line by a dense scan of the joint path and a projection written
  out here, against the planner's refined maximum;
* the orientation along the line against SciPy's rotation vector of ``R_start^T R_goal``
  (scaled by the fraction), not its ``Slerp``;
* the via points against forward kinematics and the line's poses, on a goal both moved and
  rotated against the start, for AKB86 and a PUMA with other lengths;
* the refinement's stopping rule at its boundaries: a tolerance equal to a reached deviation,
  ``max_points`` equal to the number of points needed and one fewer;
* every refused argument, each on its own, and the distances to a segment worked by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from arms import PUMA_ALT
from puma_pin import pose, straight_line, tool_pose
from puma_pin.kinematics.inverse import UnreachablePose
from puma_pin.kinematics.rotations import rot_x, rot_z
from puma_pin.model.parameters import AKB86, ArmParameters
from puma_pin.trajectory.cartesian import (
    StraightLine,
    _distance_to_segment,
    _max_deviation,
    line_poses,
)
from puma_pin.trajectory.paths import ViaPath

HALF_TURN = math.pi
AXES = {
    "x": (1.0, 0.0, 0.0),
    "y": (0.0, 1.0, 0.0),
    "z": (0.0, 0.0, 1.0),
    "(1, 2, 3)": (1.0, 2.0, 3.0),
    "(1, -1, 0)": (1.0, -1.0, 0.0),
}
ANGLES = [0.0, 1e-12, 0.4, HALF_TURN - 1e-7, HALF_TURN]
START = pose((0.3, -0.2, 0.5), 0.4, -0.7, 1.9)
S = np.linspace(0.0, 1.0, 21)


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _turned(start: np.ndarray, axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """``start`` turned by ``angle`` about ``axis`` (in the start frame), by the matrix
    exponential (independent of quaternions), and moved."""
    u = np.array(axis) / np.linalg.norm(axis)
    goal = start.copy()
    goal[:3, :3] = start[:3, :3] @ scipy.linalg.expm(angle * _skew(u))
    goal[:3, 3] += (0.05, -0.1, 0.02)
    return goal


def _assert_rotations(rs: np.ndarray) -> None:
    np.testing.assert_allclose(
        rs @ rs.transpose(0, 2, 1), np.broadcast_to(np.eye(3), rs.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rs), 1.0, atol=1e-12)


@pytest.mark.parametrize("angle", ANGLES)
@pytest.mark.parametrize("axis", AXES.values(), ids=AXES.keys())
def test_line_orientation_is_the_geodesic(axis: tuple[float, float, float], angle: float) -> None:
    goal = _turned(START, axis, angle)
    poses = line_poses(START, goal, S)
    np.testing.assert_array_equal(poses[0], START)  # exact at both ends
    np.testing.assert_array_equal(poses[-1], goal)
    _assert_rotations(poses[:, :3, :3])
    np.testing.assert_allclose(poses[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (len(S), 4)))
    line = START[:3, 3] + S[:, None] * (goal[:3, 3] - START[:3, 3])
    np.testing.assert_allclose(poses[:, :3, 3], line, atol=1e-15)
    # the rotation a fraction s of the way about the fixed axis, as the exponential says;
    # exactly at a half turn both ways round are as short: either is the geodesic
    u = np.array(axis) / np.linalg.norm(axis)
    ways = (1.0, -1.0) if angle == HALF_TURN else (1.0,)
    errors = [
        np.abs(
            poses[:, :3, :3]
            - [START[:3, :3] @ scipy.linalg.expm(w * s * angle * _skew(u)) for s in S]
        ).max()
        for w in ways
    ]
    assert min(errors) <= 1e-12


@given(
    axis=st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3)]).filter(
        lambda v: sum(x * x for x in v) > 1e-2
    ),
    angle=st.floats(0.0, HALF_TURN - 1e-9),
    s=st.floats(0.0, 1.0),
)
@example(axis=(1.0, 0.0, 0.0), angle=HALF_TURN - 1e-7, s=0.5)  # the case: off by 1.6e-3
@example(axis=(0.3, -0.2, 0.9), angle=HALF_TURN - 1e-9, s=0.999)
@example(axis=(0.0, 1.0, 0.0), angle=1e-12, s=0.5)
@example(axis=(0.0, 0.0, 1.0), angle=0.0, s=0.3)
def test_line_orientation_at_any_fraction(
    axis: tuple[float, float, float], angle: float, s: float
) -> None:
    goal = _turned(START, axis, angle)
    r = line_poses(START, goal, [s])[0, :3, :3]
    _assert_rotations(r[None])
    u = np.array(axis) / np.linalg.norm(axis)
    np.testing.assert_allclose(
        r, START[:3, :3] @ scipy.linalg.expm(s * angle * _skew(u)), atol=1e-12
    )


def test_line_poses_refuses_bad_input() -> None:
    with pytest.raises(ValueError, match="s must be a 1-D array of fractions"):
        line_poses(START, START, [0.5, 1.5])
    with pytest.raises(ValueError, match="s must be a 1-D array of fractions"):
        line_poses(START, START, [math.nan])
    with pytest.raises(TypeError, match="s must be a real array"):
        line_poses(START, START, [True])
    with pytest.raises(ValueError, match="goal must be a rigid transform"):
        line_poses(START, 2.0 * START, [0.5])


Q0 = np.array([0.2, -0.4, 2.6, 0.3, 0.7, 0.1])


def _check_line_orientation(goal: np.ndarray, tolerance: float) -> None:
    line = straight_line(Q0, goal, 1.0, tolerance)
    assert line.max_deviation <= tolerance
    count = len(line.knots)
    s = np.linspace(0.0, 1.0, count)
    targets = line_poses(tool_pose(Q0), goal, s)
    # the joint path passes through the knots at their times; there the flange pose is the
    # line's pose, orientation included
    q_at_knots = line.evaluate(line.path.times)[0]
    for q, target in zip(q_at_knots, targets, strict=True):
        np.testing.assert_allclose(tool_pose(q), target, atol=1e-9)
    np.testing.assert_allclose(tool_pose(q_at_knots[-1]), goal, atol=1e-9)
    # and a proper rotation everywhere along the path
    dense = line.evaluate(np.linspace(0.0, 1.0, 201))[0]
    _assert_rotations(np.array([tool_pose(q)[:3, :3] for q in dense]))


@pytest.mark.parametrize(
    ("axis", "angle"),
    [
        ((0.3, -0.5, 0.8), 0.6),
        ((0.0, 0.0, 1.0), HALF_TURN - 1e-7),
        ((1.0, 1.0, 0.0), HALF_TURN - 1e-7),
    ],
)
def test_straight_line_with_a_rotated_goal(axis: tuple[float, float, float], angle: float) -> None:
    _check_line_orientation(_turned(tool_pose(Q0), axis, angle), 1e-3)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"duration": True}, TypeError, "duration"),
        ({"duration": math.nan}, ValueError, "duration"),
        ({"tolerance": 0.0}, ValueError, "tolerance"),
        ({"tolerance": True}, TypeError, "tolerance"),
        ({"max_points": 1}, ValueError, "max_points"),
        ({"max_points": 2.5}, TypeError, "max_points"),
        ({"max_points": True}, TypeError, "max_points"),
        ({"goal": np.diag([1.0, 1.0, -1.0, 1.0])}, ValueError, "goal must be a rigid"),
        ({"q_start": np.full(6, math.nan)}, ValueError, "q_start"),
    ],
)
def test_straight_line_refuses_bad_input(
    kwargs: dict[str, object], error: type, match: str
) -> None:
    args: dict[str, object] = {
        "q_start": Q0,
        "goal": tool_pose(Q0),
        "duration": 1.0,
        "tolerance": 1e-3,
        **kwargs,
    }
    with pytest.raises(error, match=match):
        straight_line(**args)  # type: ignore[arg-type]


# --- The Cartesian straight line checked against independent computations.


DURATION = 2.5


def _goal(params: ArmParameters) -> np.ndarray:
    """Moved by distinct amounts along x, y, z and turned about two axes against the start."""
    start = tool_pose(Q0, params)
    goal: np.ndarray = start.copy()
    goal[:3, 3] += [0.12, -0.17, 0.08]
    goal[:3, :3] = start[:3, :3] @ rot_z(0.5) @ rot_x(-0.3)
    return goal


def _distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance of p from the segment ab, by the projection clamped to the ends."""
    u = b - a
    s = min(1.0, max(0.0, float(np.dot(p - a, u) / np.dot(u, u))))
    return float(np.linalg.norm(p - a - s * u))


def _dense_deviation(
    line: StraightLine, params: ArmParameters, a: np.ndarray, b: np.ndarray
) -> float:
    t = np.linspace(0.0, line.duration, 2001)
    q = line.evaluate(t)[0]
    return max(_distance(tool_pose(row, params)[:3, 3], a, b) for row in q)


def _line_rotation(r0: np.ndarray, r1: np.ndarray, s: float) -> np.ndarray:
    """``R0 exp(s log(R0^T R1))`` by SciPy's rotation vector."""
    w = Rotation.from_matrix(r0.T @ r1).as_rotvec()
    out: np.ndarray = r0 @ Rotation.from_rotvec(s * w).as_matrix()
    return out


def test_distance_to_segment_by_hand() -> None:
    a, b = np.array([1.0, 2.0, 3.0]), np.array([3.0, 2.0, 3.0])
    p = np.array(
        [
            [2.0, 3.0, 3.0],  # above the middle: 1
            [0.0, 2.0, 3.0],  # before a on the line: 1 (clamped to a)
            [4.0, 2.0, 5.0],  # beyond b: hypot(1, 2)
            [1.5, 2.0, 3.0],  # on the segment: 0
            [2.5, -1.0, 7.0],  # off the middle: 5
        ]
    )
    np.testing.assert_allclose(
        _distance_to_segment(p, a, b), [1.0, 1.0, math.sqrt(5.0), 0.0, 5.0], atol=1e-15
    )
    np.testing.assert_allclose(
        _distance_to_segment(p, b, a), [1.0, 1.0, math.sqrt(5.0), 0.0, 5.0], atol=1e-15
    )
    # a segment of zero length: the distance from its point
    np.testing.assert_allclose(
        _distance_to_segment(p, a, a), np.linalg.norm(p - a, axis=1), atol=1e-15
    )


@pytest.mark.parametrize("params", [AKB86, PUMA_ALT], ids=lambda p: p.name)
def test_line_poses_against_the_rotation_vector(params: ArmParameters) -> None:
    start, goal = tool_pose(Q0, params), _goal(params)
    s = np.array([0.0, 0.1, 0.25, 0.5, 0.9, 1.0])
    poses = line_poses(start, goal, s)
    assert poses.shape == (6, 4, 4)
    for k, f in enumerate(s):
        np.testing.assert_allclose(
            poses[k, :3, :3], _line_rotation(start[:3, :3], goal[:3, :3], f), atol=1e-14
        )
        np.testing.assert_allclose(
            poses[k, :3, 3], (1.0 - f) * start[:3, 3] + f * goal[:3, 3], atol=1e-15
        )
        np.testing.assert_array_equal(poses[k, 3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(poses[0], start)
    np.testing.assert_array_equal(poses[-1], goal)
    assert line_poses(start, goal, []).shape == (0, 4, 4)


def test_line_poses_refuse_bad_input_each_on_its_own() -> None:
    start, goal = tool_pose(Q0), _goal(AKB86)
    with pytest.raises(ValueError, match=r"^s must be a 1-D array of fractions in \[0, 1\]"):
        line_poses(start, goal, [[0.5]])
    with pytest.raises(ValueError, match=r"^s must be a 1-D array of fractions in \[0, 1\]"):
        line_poses(start, goal, 0.5)
    with pytest.raises(ValueError, match=r"^s must be a 1-D array of fractions"):
        line_poses(start, goal, [0.5, -1e-12])
    with pytest.raises(ValueError, match=r"^s must be a 1-D array of fractions"):
        line_poses(start, goal, [1.0 + 1e-12])
    with pytest.raises(TypeError, match=r"^s must be a real array of shape \(N,\)"):
        line_poses(start, goal, ["a"])
    with pytest.raises(ValueError, match=r"^start must be a rigid transform"):
        line_poses(np.diag([1.0, 1.0, -1.0, 1.0]), goal, [0.5])
    with pytest.raises(ValueError, match=r"^goal must have shape \(4, 4\)"):
        line_poses(start, np.eye(3), [0.5])
    with pytest.raises(ValueError, match=r"got array\(\[ 0.5, -2. \]\)$"):
        line_poses(start, goal, [0.5, -2.0])


@pytest.mark.parametrize("params", [AKB86, PUMA_ALT], ids=lambda p: p.name)
@pytest.mark.parametrize("tolerance", [1e-2, 1e-3])
def test_straight_line_to_a_moved_and_rotated_goal(params: ArmParameters, tolerance: float) -> None:
    goal = _goal(params)
    start = tool_pose(Q0, params)
    line = straight_line(Q0, goal, DURATION, tolerance, params)
    assert isinstance(line, StraightLine) and isinstance(line.path, ViaPath)
    count = len(line.knots)
    assert count - 1 in (1, 2, 4, 8, 16)  # doubled from one segment
    assert line.knots.shape == (count, 6)
    np.testing.assert_array_equal(line.knots[0], Q0)
    assert line.duration == DURATION
    np.testing.assert_allclose(line.path.times, np.linspace(0.0, DURATION, count), atol=1e-15)
    # the knots reach the line's poses (IK against forward kinematics of the other lengths)
    s = np.linspace(0.0, 1.0, count)
    for q, f in zip(line.knots, s, strict=True):
        t = tool_pose(q, params)
        np.testing.assert_allclose(
            t[:3, :3], _line_rotation(start[:3, :3], goal[:3, :3], f), atol=1e-9
        )
        np.testing.assert_allclose(t[:3, 3], (1.0 - f) * start[:3, 3] + f * goal[:3, 3], atol=1e-9)
    # the solution nearest the previous one: no jumps between neighbouring knots
    assert np.max(np.abs(np.diff(line.knots, axis=0))) < 0.5
    # the path passes through the knots at their times; evaluate is the path's
    q, qd, qdd = line.evaluate(line.path.times)
    np.testing.assert_allclose(q, line.knots, atol=1e-12)
    np.testing.assert_allclose(qd[[0, -1]], np.zeros((2, 6)), atol=1e-12)  # from and to rest
    np.testing.assert_allclose(
        qdd, np.zeros_like(qdd), atol=1e-9
    )  # accelerations 0 at every via point
    for got, want in zip(line.evaluate([0.3, 1.7]), line.path.evaluate([0.3, 1.7]), strict=True):
        np.testing.assert_array_equal(got, want)
    # the reported deviation is the largest one a dense scan finds, within the bound
    a, b = start[:3, 3], goal[:3, 3]
    dense = _dense_deviation(line, params, a, b)
    assert line.max_deviation <= tolerance
    assert line.max_deviation == pytest.approx(dense, abs=1e-8)
    assert dense <= line.max_deviation + 1e-12


def test_the_refinement_stops_exactly_at_the_tolerance() -> None:
    goal = _goal(AKB86)
    one = straight_line(Q0, goal, DURATION, 1.0)
    assert len(one.knots) == 2
    d1 = one.max_deviation
    assert d1 > 1e-3
    # a tolerance equal to the deviation reached with two points: accepted, two points
    same = straight_line(Q0, goal, DURATION, d1)
    assert len(same.knots) == 2 and same.max_deviation == d1
    # just below it: refined to three points
    three = straight_line(Q0, goal, DURATION, d1 * (1.0 - 1e-9))
    assert len(three.knots) == 3
    d2 = three.max_deviation
    assert d2 < d1
    # max_points: exactly the number needed is enough, one fewer is refused with the numbers
    assert len(straight_line(Q0, goal, DURATION, d2, max_points=3).knots) == 3
    assert len(straight_line(Q0, goal, DURATION, d1, max_points=2).knots) == 2
    assert len(straight_line(Q0, goal, DURATION, d2, max_points=np.int64(3)).knots) == 3
    with pytest.raises(ValueError) as info:
        straight_line(Q0, goal, DURATION, d2, max_points=2)
    assert str(info.value) == (
        f"tolerance, max_points: 2 via points keep the flange only within {d1:.3g} m of the "
        f"line, not tolerance = {d2:.3g} m"
    )
    five = straight_line(Q0, goal, DURATION, d2 * (1.0 - 1e-9))
    assert len(five.knots) == 5
    with pytest.raises(ValueError, match=r"^tolerance, max_points: 4 via points keep the flange"):
        straight_line(Q0, goal, DURATION, d2 * (1.0 - 1e-9), max_points=4)
    assert len(straight_line(Q0, goal, DURATION, d2 * (1.0 - 1e-9), max_points=5).knots) == 5


def test_max_deviation_of_a_given_path_by_a_dense_scan() -> None:
    """Of a path that is not the planner's: its three knots at uneven times."""
    start, goal = tool_pose(Q0), _goal(AKB86)
    knots = straight_line(Q0, goal, DURATION, 1e-2).knots
    assert len(knots) == 3
    path = ViaPath.through(knots, np.array([0.0, 0.7, 2.0]))
    a, b = start[:3, 3], goal[:3, 3]
    t = np.linspace(0.0, 2.0, 2001)
    for params in (AKB86, PUMA_ALT):
        got = _max_deviation(path, a, b, params)
        dense = [_distance(tool_pose(q, params)[:3, 3], a, b) for q in path.evaluate(t)[0]]
        assert got == pytest.approx(max(dense), abs=1e-8)
        if params is AKB86:
            # on its own arm the path's largest distance lies between the knots and between
            # 17 samples of a segment: found by the refinement, not by the coarse scan
            coarse = np.concatenate([np.linspace(0.0, 0.7, 17), np.linspace(0.7, 2.0, 17)])
            scan = [_distance(tool_pose(q)[:3, 3], a, b) for q in path.evaluate(coarse)[0]]
            assert got > max(scan) + 1e-7
    assert abs(_max_deviation(path, a, b, PUMA_ALT) - _max_deviation(path, a, b, AKB86)) > 1e-3


@pytest.mark.parametrize("scale", [1e-3, 20.0])
def test_max_deviation_is_a_property_of_the_geometric_path(scale: float) -> None:
    """The distance from the line does not depend on how fast the path is run: the same knots
    run backwards and at times scaled by 1e-3 (a 2 ms path) or by 20 (segments beyond 17 s,
    the largest distance at 33 s) give the same largest distance, scanned segment by segment
    over each segment's own times and refined to the same round-off."""
    start, goal = tool_pose(Q0), _goal(AKB86)
    knots = straight_line(Q0, goal, DURATION, 1e-2).knots
    a, b = start[:3, 3], goal[:3, 3]
    ref = _max_deviation(ViaPath.through(knots, np.array([0.0, 0.7, 2.0])), a, b, AKB86)
    backwards = ViaPath.through(knots[::-1], scale * np.array([0.0, 1.3, 2.0]))
    assert _max_deviation(backwards, a, b, AKB86) == pytest.approx(ref, rel=0.0, abs=1e-13)
    assert _max_deviation(backwards, b, a, AKB86) == pytest.approx(ref, rel=0.0, abs=1e-13)


def test_straight_line_out_of_reach() -> None:
    goal = pose((2.0, 0.3, 0.1))
    with pytest.raises(UnreachablePose, match="out of reach"):
        straight_line(Q0, goal, DURATION, 1e-3)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"q_start": Q0[:5]}, ValueError, r"^q_start must have shape \(6,\), got \(5,\)$"),
        ({"q_start": "zero"}, TypeError, r"^q_start must be a real array"),
        ({"goal": np.eye(3)}, ValueError, r"^goal must have shape \(4, 4\), got \(3, 3\)$"),
        ({"goal": np.full((4, 4), math.nan)}, ValueError, r"^goal must be finite$"),
        ({"duration": 0.0}, ValueError, r"^duration must be > 0"),
        ({"duration": -1.0}, ValueError, r"^duration must be > 0"),
        ({"duration": "1"}, TypeError, r"^duration must be a real number"),
        ({"tolerance": -1e-3}, ValueError, r"^tolerance must be > 0"),
        ({"tolerance": math.inf}, ValueError, r"^tolerance must be finite"),
        ({"max_points": 0}, ValueError, r"^max_points must be >= 2 \(the two ends\), got 0$"),
        ({"max_points": np.bool_(True)}, TypeError, r"^max_points must be an int, got "),
        ({"max_points": "9"}, TypeError, r"^max_points must be an int, got '9'$"),
        ({"max_points": 3.0}, TypeError, r"^max_points must be an int, got 3.0$"),
    ],
)
def test_straight_line_refuses_each_bad_argument(
    kwargs: dict[str, object], error: type, match: str
) -> None:
    args: dict[str, object] = {
        "q_start": Q0,
        "goal": _goal(AKB86),
        "duration": DURATION,
        "tolerance": 1e-3,
        **kwargs,
    }
    with pytest.raises(error, match=match):
        straight_line(**args)  # type: ignore[arg-type]
