"""Forward and inverse kinematics, Jacobian, singularities."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from conftest import angles
from puma_pin import (
    AKB86,
    POSES,
    UnreachablePose,
    inverse_kinematics,
    inverse_kinematics_euler,
    jacobian,
    link_transforms,
    manipulability,
    matrix_to_euler_zyx,
    pose,
    singularities,
    tool_pose,
)
from puma_pin.dynamics.pinocchio_backend import build_model

MODEL = build_model()


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


@given(q=angles)
def test_fk_matches_pinocchio(q: np.ndarray) -> None:
    data = MODEL.createData()
    pin.forwardKinematics(MODEL, data, q)
    for j, t in enumerate(link_transforms(q), start=1):
        np.testing.assert_allclose(t, data.oMi[j].homogeneous, atol=1e-12)


@given(q=angles)
def test_ik_eight_solutions_round_trip(q: np.ndarray) -> None:
    s = singularities(q)
    assume(abs(s.wrist) > 1e-6 and abs(s.elbow) > 1e-6 and abs(s.shoulder) > 1e-6)
    t = tool_pose(q)
    sol = inverse_kinematics(t)
    assert sol.q.shape == (8, 6) and len(set(sol.labels)) == 8
    for qs in sol.q:
        back = tool_pose(qs)
        np.testing.assert_allclose(back[:3, 3], t[:3, 3], atol=1e-9)
        np.testing.assert_allclose(back[:3, :3], t[:3, :3], atol=1e-9)
    # the original configuration is among them (mod 2 pi)
    assert np.min(np.max(np.abs(_wrap(sol.q - q)), axis=1)) < 1e-7
    assert np.all((sol.q > -np.pi - 1e-12) & (sol.q <= np.pi + 1e-12))


@given(q=angles)
def test_ik_labels_are_geometric(q: np.ndarray) -> None:
    s = singularities(q)
    assume(abs(s.wrist) > 1e-6 and abs(s.elbow) > 1e-6 and abs(s.shoulder) > 1e-6)
    sol = inverse_kinematics(tool_pose(q))
    for label, qs in zip(sol.labels, sol.q, strict=True):
        shoulder, elbow, wrist = label.split("/")
        ts = link_transforms(qs)
        c1, s1 = math.cos(qs[0]), math.sin(qs[0])
        x = c1 * ts[3][0, 3] + s1 * ts[3][1, 3]  # wrist centre in front of (>= 0) the shoulder
        assert (x >= 0) == (shoulder == "left")
        assert (math.sin(qs[4]) >= 0) == (wrist == "noflip")
        # elbow above the shoulder-wrist line, heights compared at the elbow's horizontal place
        to_plane = np.array([c1, s1])
        sh, el, wr = (np.array([to_plane @ ts[i][:2, 3], ts[i][2, 3]]) for i in (1, 2, 3))
        line_h = sh[1] + (wr[1] - sh[1]) * (el[0] - sh[0]) / (wr[0] - sh[0])
        assert (el[1] > line_h) == (elbow == "up")


def test_ik_zero_pose_is_left_down_noflip_and_wrist_singular() -> None:
    sol = inverse_kinematics(tool_pose(np.zeros(6)))
    np.testing.assert_allclose(sol["left/down/noflip"], np.zeros(6), atol=1e-12)
    # q5 = 0 on that arm: the canonical choice q4 = 0 (noflip) or pi (flip)
    singular = dict(zip(sol.labels, sol.wrist_singular, strict=True))
    assert singular["left/down/noflip"] and singular["left/down/flip"]
    np.testing.assert_allclose(sol["left/down/flip"][3], np.pi)
    np.testing.assert_allclose(tool_pose(sol["left/down/flip"]), tool_pose(np.zeros(6)), atol=1e-12)


@given(q=angles, q46=st.floats(-3.0, 3.0))
def test_wrist_singularity_keeps_the_pose(q: np.ndarray, q46: float) -> None:
    q = q.copy()
    q[4] = 0.0
    q[3], q[5] = q46, 0.3
    sol = inverse_kinematics(tool_pose(q))
    assert sol.wrist_singular.any()
    for qs in sol.q[sol.wrist_singular]:
        np.testing.assert_allclose(tool_pose(qs), tool_pose(q), atol=1e-9)


@pytest.mark.parametrize(
    ("position", "outside"),
    [
        ((2.0, 0.0, 0.0), "out of reach"),
        ((0.0, 0.05, 0.3), "cylinder"),
        ((0.0, 0.0, 0.0), "cylinder"),
    ],
)
def test_unreachable_pose(position: tuple[float, float, float], outside: str) -> None:
    with pytest.raises(UnreachablePose, match=outside) as err:
        inverse_kinematics(pose(position))
    assert err.value.distance > 0


@given(scale=st.floats(1.001, 3.0), q=angles)
def test_ik_beyond_reach_raises_with_distance(scale: float, q: np.ndarray) -> None:
    # Push the wrist centre radially outwards from the shoulder beyond the longest reach.
    t = tool_pose(q)
    shoulder = link_transforms(q)[1][:3, 3]
    reach = 0.4318 + math.hypot(0.0203, 0.4331)
    arm = t[:3, 3] - shoulder
    assume(np.linalg.norm(arm) > 0.1)
    t[:3, 3] = shoulder + arm / np.linalg.norm(arm) * reach * scale * 1.5
    with pytest.raises(UnreachablePose):
        inverse_kinematics(t)


def test_not_rigid_raises() -> None:
    t = tool_pose(np.zeros(6))
    t[0, 0] = 2.0
    with pytest.raises(ValueError, match="rigid transform"):
        inverse_kinematics(t)
    with pytest.raises(ValueError, match=r"shape \(4, 4\)"):
        inverse_kinematics(np.eye(3))


def test_ik_from_position_and_euler() -> None:
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    t = tool_pose(q)
    sol = inverse_kinematics_euler(t[:3, 3], *matrix_to_euler_zyx(t[:3, :3]))
    assert np.min(np.max(np.abs(_wrap(sol.q - q)), axis=1)) < 1e-9


def test_ik_with_tool_and_limits() -> None:
    tool = pose((0.0, 0.0, 0.1), 0.0, 0.2, 0.0)
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    sol = inverse_kinematics(tool_pose(q, tool=tool), tool=tool)
    np.testing.assert_allclose(sol.closest(q), q, atol=1e-9)
    inside = sol.within_limits(AKB86)
    assert inside.dtype == bool and inside[sol.labels.index(_label_of(sol, q))]


def _label_of(sol: object, q: np.ndarray) -> str:
    d = np.max(np.abs(_wrap(sol.q - q)), axis=1)  # type: ignore[attr-defined]
    return sol.labels[int(np.argmin(d))]  # type: ignore[attr-defined]


@given(q=angles)
def test_jacobian_matches_finite_differences_and_pinocchio(q: np.ndarray) -> None:
    j = jacobian(q)
    h = 1e-6
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        tp, tm = tool_pose(q + e), tool_pose(q - e)
        np.testing.assert_allclose(j[:3, i], (tp[:3, 3] - tm[:3, 3]) / (2 * h), atol=1e-8)
        dr = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ tool_pose(q)[:3, :3].T  # [w]x
        np.testing.assert_allclose(j[3:, i], [dr[2, 1], dr[0, 2], dr[1, 0]], atol=1e-8)
    data = MODEL.createData()
    jp = pin.computeJointJacobian(MODEL, data, q, 6)
    pin.forwardKinematics(MODEL, data, q)
    rot = data.oMi[6].rotation
    np.testing.assert_allclose(j[:3], rot @ jp[:3], atol=1e-12)  # LOCAL -> world-aligned
    np.testing.assert_allclose(j[3:], rot @ jp[3:], atol=1e-12)


@given(q=angles)
def test_det_jacobian_factors_into_the_three_singularities(q: np.ndarray) -> None:
    s = singularities(q)
    rho = math.hypot(0.0203, 0.4331)
    det = abs(np.linalg.det(jacobian(q, point="wrist")))
    assert det == pytest.approx(0.4318 * rho * abs(s.elbow * s.shoulder * s.wrist), abs=1e-12)
    assert manipulability(q, point="wrist") == pytest.approx(det, abs=1e-12)


def test_named_singular_configurations() -> None:
    assert singularities(np.array(POSES["zero"])).at_wrist
    stretched = np.array([0.0, 0.3, math.atan2(0.4331, -0.0203), 0.2, 0.5, 0.0])
    assert singularities(stretched).at_elbow and not singularities(stretched).at_wrist
    # upper arm leaning back, forearm tilted forward so that the wrist centre comes over the
    # shoulder: a3 c23 + d4 s23 = -a2 c2 = rho sin(q23 + atan2(a3, d4))
    q2 = -math.pi / 2 - 0.5
    rho = math.hypot(0.0203, 0.4331)
    q23 = math.asin(-0.4318 * math.cos(q2) / rho) - math.atan2(-0.0203, 0.4331)
    over = np.array([0.0, q2, q23 - q2, 0.2, 0.5, 0.0])
    s = singularities(over)
    assert s.at_shoulder and not s.at_elbow and not s.at_wrist
    assert manipulability(over, point="wrist") < 1e-12


# Bad input is refused by name (issue 9, item 6): the Euler angles' own cases are in
# test_rotations.py.


@pytest.mark.parametrize("name", ["alpha", "beta", "gamma"])
def test_pose_and_ik_refuse_a_nan_angle(name: str) -> None:
    angles = {"alpha": 0.1, "beta": 0.2, "gamma": 0.3, name: math.nan}
    with pytest.raises(ValueError, match=f"{name} must be finite"):
        pose((0.5, 0.2, 0.1), **angles)
    with pytest.raises(ValueError, match=f"{name} must be finite"):
        inverse_kinematics_euler((0.5, 0.2, 0.1), **angles)


@pytest.mark.parametrize(
    ("tool", "error", "match"),
    [
        (np.diag([2.0, 1.0, 1.0, 1.0]), ValueError, "tool must be a rigid transform"),  # scaled
        (np.diag([1.0, 1.0, -1.0, 1.0]), ValueError, "tool must be a rigid transform"),  # mirror
        (np.eye(3), ValueError, r"tool must have shape \(4, 4\)"),
        (np.full((4, 4), np.nan), ValueError, "tool must be finite"),
        (np.eye(4, dtype=bool), TypeError, "tool must be a real array"),
    ],
)
def test_tool_pose_and_ik_refuse_a_non_rigid_tool(
    tool: np.ndarray, error: type, match: str
) -> None:
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    with pytest.raises(error, match=match):
        tool_pose(q, tool=tool)
    with pytest.raises(error, match=match):
        inverse_kinematics(tool_pose(q), tool=tool)


def test_a_rigid_tool_is_applied() -> None:
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    tool = pose((0.0, 0.0, 0.1), 0.0, 0.2, 0.0)
    np.testing.assert_allclose(tool_pose(q, tool=tool), tool_pose(q) @ tool, atol=1e-15)


@pytest.mark.parametrize(
    ("bad", "error"),
    [(math.nan, ValueError), (-1e-6, ValueError), (True, TypeError), ("1", TypeError)],
)
def test_singularities_refuse_a_bad_tolerance(bad: object, error: type) -> None:
    with pytest.raises(error, match="tolerance"):
        singularities(np.zeros(6), tolerance=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("q", "error"),
    [
        (np.full(6, math.nan), ValueError),
        (np.zeros(5), ValueError),
        (["0"] * 6, TypeError),
        (np.zeros(6, dtype=complex), TypeError),
        (np.zeros(6, dtype=bool), TypeError),
    ],
)
def test_kinematics_refuse_bad_joint_vectors(q: object, error: type) -> None:
    for f in (link_transforms, tool_pose, jacobian, singularities):
        with pytest.raises(error, match="q must"):
            f(q)  # type: ignore[operator]
    with pytest.raises(error, match="q_ref must"):
        inverse_kinematics(tool_pose(np.zeros(6))).closest(q)  # type: ignore[arg-type]


def test_jacobian_refuses_a_bad_point() -> None:
    with pytest.raises(ValueError, match="point must be"):
        jacobian(np.zeros(6), point="elbow")
    with pytest.raises(ValueError, match="point must be finite"):
        jacobian(np.zeros(6), point=(0.0, math.nan, 0.0))


def test_a_parameter_set_that_is_not_one_is_refused_by_name() -> None:
    from puma_pin.model.dh import check_puma_geometry

    with pytest.raises(TypeError, match="params must be an ArmParameters, got str"):
        link_transforms(np.zeros(6), "AKB86")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="params must be an ArmParameters, got str"):
        check_puma_geometry("AKB86")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="params must be an ArmParameters"):
        inverse_kinematics(tool_pose(np.zeros(6)), "AKB86")  # type: ignore[arg-type]
