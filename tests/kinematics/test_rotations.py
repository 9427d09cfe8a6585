"""Rotations: Z-Y-X Euler angles (Craig's convention) at and next to gimbal lock, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from puma_pin import euler_zyx_to_matrix, matrix_to_euler_zyx, pose
from puma_pin.kinematics.rotations import (
    check_pose,
    check_rotation,
    rigid_inverse,
    rot_x,
    rot_y,
    rot_z,
)
from strategies import pitch, yaw

HALF_PI = math.pi / 2


def _wrap(a: float) -> float:
    return math.pi - (math.pi - a) % (2 * math.pi)


def _assert_rotation(r: np.ndarray, tol: float = 1e-12) -> None:
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=tol)
    assert abs(np.linalg.det(r) - 1.0) <= tol


@given(a=yaw, b=st.floats(-4.0, 4.0), c=yaw)
@example(a=0.3, b=HALF_PI, c=-0.2)
@example(a=0.3, b=-HALF_PI, c=-0.2)
@example(a=math.pi, b=0.0, c=-math.pi)
def test_euler_to_matrix_is_rz_ry_rx(a: float, b: float, c: float) -> None:
    # SciPy's intrinsic "ZYX" against the product of the written-out elementary rotations
    r = euler_zyx_to_matrix(a, b, c)
    np.testing.assert_allclose(r, rot_z(a) @ rot_y(b) @ rot_x(c), atol=1e-15)
    _assert_rotation(r)


@given(a=yaw, b=pitch, c=yaw)
@example(a=0.7, b=HALF_PI, c=-1.1)
@example(a=0.7, b=-HALF_PI, c=-1.1)
@example(a=0.7, b=HALF_PI - 1e-12, c=-1.1)
@example(a=0.7, b=-(HALF_PI - 1e-12), c=-1.1)
@example(a=0.7, b=HALF_PI - 1e-9, c=-1.1)  # SciPy's as_euler: off by 1e-9 here
@example(a=-2.9, b=-(HALF_PI - 1e-9), c=3.0)
@example(a=0.7, b=HALF_PI - 1e-7, c=-1.1)
@example(a=math.pi, b=0.0, c=math.pi)
@example(a=-math.pi, b=1e-12, c=-math.pi)
@example(a=0.0, b=0.0, c=0.0)
def test_euler_round_trip_gives_the_matrix_back(a: float, b: float, c: float) -> None:
    r = euler_zyx_to_matrix(a, b, c)
    alpha, beta, gamma = matrix_to_euler_zyx(r)
    np.testing.assert_allclose(euler_zyx_to_matrix(alpha, beta, gamma), r, atol=1e-14)
    assert -HALF_PI <= beta <= HALF_PI
    assert -math.pi <= alpha <= math.pi and -math.pi <= gamma <= math.pi
    cb = math.cos(b)
    if cb > 1e-11:  # away from the lock the angles come back too, within their conditioning:
        # alpha and gamma are read from entries of size cos(beta), so eps / cos(beta)
        bound = 1e-14 / cb + 1e-14
        assert abs(_wrap(alpha - a)) <= bound
        assert abs(beta - b) <= 1e-14
        assert abs(_wrap(gamma - c)) <= bound


@pytest.mark.parametrize("a", [-3.0, -0.4, 0.0, 0.7, math.pi])
@pytest.mark.parametrize("c", [-math.pi, -1.1, 0.0, 2.5])
def test_gimbal_lock_chooses_alpha_zero(a: float, c: float) -> None:
    # beta = +pi/2: only alpha - gamma is defined, so (a, c) -> (0, c - a)
    alpha, beta, gamma = matrix_to_euler_zyx(euler_zyx_to_matrix(a, HALF_PI, c))
    assert alpha == 0.0 and beta == pytest.approx(HALF_PI, abs=1e-15)
    assert abs(_wrap(gamma - (c - a))) < 1e-14
    # beta = -pi/2: only alpha + gamma is defined, so (a, c) -> (0, c + a)
    alpha, beta, gamma = matrix_to_euler_zyx(euler_zyx_to_matrix(a, -HALF_PI, c))
    assert alpha == 0.0 and beta == pytest.approx(-HALF_PI, abs=1e-15)
    assert abs(_wrap(gamma - (c + a))) < 1e-14


@given(
    quat=st.tuples(*[st.floats(-1.0, 1.0) for _ in range(4)]).filter(
        lambda x: sum(v * v for v in x) > 1e-3
    )
)
@example(quat=(1.0, 0.0, 0.0, 0.0))  # half turn about x
@example(quat=(0.0, 0.0, 0.0, 1.0))  # identity
@example(quat=(0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5)))  # beta = pi/2 exactly
@example(quat=(0.0, -math.sqrt(0.5), 0.0, math.sqrt(0.5)))  # beta = -pi/2 exactly
def test_any_rotation_round_trips(quat: tuple[float, float, float, float]) -> None:
    # a rotation matrix from a quaternion (x, y, z, w), written out (Craig eq. 2.91)
    x, y, z, w = np.array(quat) / np.linalg.norm(quat)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(euler_zyx_to_matrix(*matrix_to_euler_zyx(r)), r, atol=1e-14)


@pytest.mark.parametrize(
    ("r", "error", "match"),
    [
        (np.diag([1.0, 1.0, -1.0]), ValueError, "rotation matrix"),  # a reflection
        (2.0 * np.eye(3), ValueError, "rotation matrix"),
        (np.eye(3) + 1e-6, ValueError, "rotation matrix"),
        (np.full((3, 3), np.nan), ValueError, "finite"),
        (np.eye(4), ValueError, r"shape \(3, 3\)"),
        ("eye", TypeError, "string"),
        (np.eye(3, dtype=complex), TypeError, "complex"),
        (np.eye(3, dtype=bool), TypeError, "bool"),
    ],
)
def test_matrix_to_euler_refuses_non_rotations(r: object, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        matrix_to_euler_zyx(r)  # type: ignore[arg-type]
    with pytest.raises(error, match=match):
        check_rotation("r", r)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["alpha", "beta", "gamma"])
@pytest.mark.parametrize(
    ("bad", "error"),
    [(math.nan, ValueError), (math.inf, ValueError), (True, TypeError), ("0.1", TypeError)],
)
def test_bad_euler_angles_are_named(name: str, bad: object, error: type) -> None:
    with pytest.raises(error, match=name):
        euler_zyx_to_matrix(**{"alpha": 0.1, "beta": 0.2, "gamma": 0.3, name: bad})  # type: ignore[arg-type]
    with pytest.raises(error, match=name):
        pose((0.1, 0.2, 0.3), **{name: bad})  # type: ignore[arg-type]


def test_pose_names_a_bad_position() -> None:
    with pytest.raises(ValueError, match="position must be finite"):
        pose((0.1, math.nan, 0.3))
    with pytest.raises(ValueError, match=r"position must have shape \(3,\)"):
        pose((0.1, 0.2))


@given(p=st.tuples(*[st.floats(-2.0, 2.0) for _ in range(3)]), a=yaw, b=pitch, c=yaw)
@example(p=(0.0, 0.0, 0.0), a=0.0, b=HALF_PI, c=0.0)
def test_rigid_inverse_is_the_inverse(
    p: tuple[float, float, float], a: float, b: float, c: float
) -> None:
    t = pose(p, a, b, c)
    np.testing.assert_allclose(rigid_inverse(t), np.linalg.inv(t), atol=1e-13)
    np.testing.assert_allclose(rigid_inverse(t) @ t, np.eye(4), atol=1e-14)


def test_check_pose_refuses() -> None:
    t = pose((0.1, 0.2, 0.3), 0.1, 0.2, 0.3)
    assert check_pose("t", t) is not None
    bad_row = t.copy()
    bad_row[3, 0] = 0.1
    for bad in (bad_row, np.diag([1.0, 1.0, -1.0, 1.0]), np.diag([2.0, 1.0, 1.0, 1.0])):
        with pytest.raises(ValueError, match="t must be a rigid transform"):
            check_pose("t", bad)
    with pytest.raises(TypeError, match="t must be a real array"):
        check_pose("t", np.eye(4, dtype=bool))
    with pytest.raises(ValueError, match="t must be finite"):
        check_pose("t", np.full((4, 4), np.inf))
