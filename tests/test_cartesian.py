"""The straight-line planner's orientation: slerp at every relative angle, exact at the knots."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given
from hypothesis import strategies as st

from puma_pin import pose, straight_line, tool_pose
from puma_pin.trajectory.cartesian import line_poses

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
