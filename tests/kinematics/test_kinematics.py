"""Forward and inverse kinematics, Jacobian, singularities.

Forward kinematics, the Jacobian and its derivative, the rotations and inverse kinematics
checked against independent computations.

* Pinocchio's own algorithms on the URDF model of the same parameter set (joint placements,
  frame placements, potential energy, frame Jacobians and their time variation, with a frame of
  Pinocchio's own for a tool point);
* finite differences of forward kinematics (the Jacobian) and of the Jacobian (its derivative);
* ``scipy.spatial.transform.Rotation`` and matrix exponentials for the rotations;
* formulas worked by hand (singularity margins, unreachable distances, gimbal lock).

The data tell quantities apart: a generic six-joint arm (twists not multiples of 90 degrees,
every length and angle offset non-zero and distinct, distinct masses, gravity 9.7), a PUMA
with lengths unlike AKB86's (``a3 > 0``, ``d2 + d3`` of another size), joint angles and rates
distinct per joint. Every error path is made to fail, and each check on its own.

Inverse kinematics checked against forward kinematics and the labels' own definitions, on
poses that separate the branches (every shoulder, elbow and wrist solution distinct), next to
the wrist singularity (1e-6 < |sin q5| < 1e-4) and on it, with the distances of each
unreachable case worked by hand.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from arms import GENERIC, PUMA_ALT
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
from puma_pin.kinematics.forward import potential_energy
from puma_pin.kinematics.inverse import IKSolutions, _angle_in, _wrap
from puma_pin.kinematics.jacobian import Singularities, jacobian_dot, jacobians
from puma_pin.kinematics.rotations import (
    check_pose,
    check_rotation,
    euler_zyx_to_matrix,
    rigid_inverse,
    rot_x,
    rot_y,
    rot_z,
)
from puma_pin.model.parameters import ArmParameters
from strategies import angles

MODEL = build_model()


def _wrap_pi(a: np.ndarray) -> np.ndarray:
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
    assert np.min(np.max(np.abs(_wrap_pi(sol.q - q)), axis=1)) < 1e-7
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
    assert np.min(np.max(np.abs(_wrap_pi(sol.q - q)), axis=1)) < 1e-9


def test_ik_with_tool_and_limits() -> None:
    tool = pose((0.0, 0.0, 0.1), 0.0, 0.2, 0.0)
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    sol = inverse_kinematics(tool_pose(q, tool=tool), tool=tool)
    np.testing.assert_allclose(sol.closest(q), q, atol=1e-9)
    inside = sol.within_limits(AKB86)
    assert inside.dtype == bool and inside[sol.labels.index(_label_of(sol, q))]


def _label_of(sol: object, q: np.ndarray) -> str:
    d = np.max(np.abs(_wrap_pi(sol.q - q)), axis=1)  # type: ignore[attr-defined]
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
# kinematics/test_rotations.py.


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


# --- Forward kinematics, the Jacobian and its derivative, the rotations and inverse kinematics
# checked against independent computations.


Q = np.array([0.4, -0.7, 0.9, 0.6, 1.1, -0.8])
QD = np.array([0.3, -1.2, 0.8, 1.7, -0.5, 1.1])
POINT = np.array([0.013, -0.027, 0.151])  # a tool point in frame 6, every coordinate distinct
TOOL = pose(POINT, 0.3, -0.2, 0.1)


THREE = ArmParameters("three links", GENERIC.links[:3], gravity=9.7)
D23_AKB = AKB86.links[1].d + AKB86.links[2].d  # the shoulder offset d2 + d3 of AKB86


def _pin(params: ArmParameters, q: np.ndarray) -> tuple[pin.Model, pin.Data]:
    model = build_model(params)
    model.addFrame(
        pin.Frame(
            "point",
            params.n,
            model.getFrameId("tool0"),
            pin.SE3(np.eye(3), POINT),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return model, data


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


# ---------------------------------------------------------------- forward kinematics


@pytest.mark.parametrize("params", [AKB86, GENERIC, PUMA_ALT, THREE], ids=lambda p: p.name)
def test_link_transforms_are_pinocchios_joint_placements(params: ArmParameters) -> None:
    q = Q[: params.n]
    model, data = _pin(params, q)
    ts = link_transforms(q, params)
    assert ts.shape == (params.n, 4, 4)
    for i in range(params.n):
        np.testing.assert_allclose(ts[i], data.oMi[i + 1].homogeneous, atol=1e-12)
    tool0 = data.oMf[model.getFrameId("tool0")].homogeneous
    np.testing.assert_allclose(tool_pose(q, params), tool0, atol=1e-12)
    with_tool = (data.oMf[model.getFrameId("tool0")] * pin.SE3(TOOL)).homogeneous
    np.testing.assert_allclose(tool_pose(q, params, tool=TOOL), with_tool, atol=1e-12)


def test_link_transforms_compose_the_dh_steps_by_hand() -> None:
    """Rx(alpha) Tx(a) Rz(q + theta) Tz(d) from elementary matrices, link by link."""
    t = np.eye(4)
    ts = link_transforms(Q, GENERIC)
    for i, link in enumerate(GENERIC.links):
        rx, tx, rz, tz = np.eye(4), np.eye(4), np.eye(4), np.eye(4)
        rx[:3, :3] = scipy.linalg.expm(link.alpha * _skew(np.array([1.0, 0.0, 0.0])))
        tx[0, 3] = link.a
        rz[:3, :3] = scipy.linalg.expm((Q[i] + link.theta) * _skew(np.array([0.0, 0.0, 1.0])))
        tz[2, 3] = link.d
        t = t @ rx @ tx @ rz @ tz
        np.testing.assert_allclose(ts[i], t, atol=1e-12)


@pytest.mark.parametrize("params", [AKB86, GENERIC, THREE], ids=lambda p: p.name)
def test_potential_energy_is_pinocchios(params: ArmParameters) -> None:
    q = Q[: params.n]
    model, data = _pin(params, q)
    want = pin.computePotentialEnergy(model, data, q)
    got = potential_energy(q, params)
    assert isinstance(got, float)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
    # and composed by hand: every mass at its centre's height, with the set's own gravity
    ts = link_transforms(q, params)
    heights = [(ts[i] @ np.append(k.com, 1.0))[2] for i, k in enumerate(params.links)]
    assert got == pytest.approx(
        sum(k.mass * params.gravity * h for k, h in zip(params.links, heights, strict=True)),
        rel=1e-12,
    )
    assert params is AKB86 or params.gravity == 9.7


def test_forward_kinematics_refuse_bad_input_by_name() -> None:
    with pytest.raises(TypeError, match=r"^params must be an ArmParameters, got str$"):
        link_transforms(Q, "AKB86")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^q must have shape \(6,\), got \(5,\)$"):
        link_transforms(Q[:5])
    with pytest.raises(ValueError, match=r"^q must have shape \(3,\), got \(6,\)$"):
        link_transforms(Q, THREE)
    with pytest.raises(ValueError, match=r"^q must be finite"):
        potential_energy(np.array([0.0, 0.0, math.nan, 0.0, 0.0, 0.0]))
    with pytest.raises(TypeError, match=r"^params must be an ArmParameters"):
        tool_pose(Q, None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^tool must be a rigid transform"):
        tool_pose(Q, tool=np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match=r"^tool must have shape \(4, 4\), got \(3, 3\)$"):
        tool_pose(Q, tool=np.eye(3))
    assert link_transforms([0, 0, 0, 0, 0, 0]).dtype == np.float64  # integers are accepted


# ---------------------------------------------------------------- Jacobian


@pytest.mark.parametrize("params", [AKB86, GENERIC, PUMA_ALT, THREE], ids=lambda p: p.name)
def test_jacobian_is_pinocchios_frame_jacobian(params: ArmParameters) -> None:
    q = Q[: params.n]
    model, data = _pin(params, q)
    pin.computeJointJacobians(model, data, q)
    lwa = pin.LOCAL_WORLD_ALIGNED
    flange = pin.getFrameJacobian(model, data, model.getFrameId("tool0"), lwa)
    point = pin.getFrameJacobian(model, data, model.getFrameId("point"), lwa)
    np.testing.assert_allclose(jacobian(q, params), flange, atol=1e-12)
    np.testing.assert_allclose(jacobian(q, params, "flange"), flange, atol=1e-12)
    np.testing.assert_allclose(jacobian(q, params, POINT), point, atol=1e-12)
    np.testing.assert_allclose(jacobian(q, params, tuple(POINT)), point, atol=1e-12)


@pytest.mark.parametrize("params", [GENERIC, PUMA_ALT], ids=lambda p: p.name)
def test_wrist_jacobian_is_the_flange_jacobian_moved_to_the_wrist_centre(
    params: ArmParameters,
) -> None:
    """v_p = v_o + w x (p - o): the wrist centre (frame 4's origin) as a point of the last link."""
    ts = link_transforms(Q, params)
    j = jacobian(Q, params)
    arm = ts[3][:3, 3] - ts[5][:3, 3]
    want = j.copy()
    want[:3] = j[:3] - _skew(arm) @ j[3:]
    np.testing.assert_allclose(jacobian(Q, params, "wrist"), want, atol=1e-12)
    if params is GENERIC:  # the shift is not zero: the generic wrist centre is not the flange
        assert np.abs(arm).min() > 1e-3


@pytest.mark.parametrize("point", ["flange", "wrist", POINT])
def test_jacobian_is_the_finite_difference_of_forward_kinematics(point: object) -> None:
    """Column i: the velocity of the point (fixed in the last link) and the angular velocity
    ``[dR/dq_i R^T]_x`` of the last link, by central differences."""
    h = 1e-6

    def position(q: np.ndarray) -> np.ndarray:
        ts = link_transforms(q, GENERIC)
        if isinstance(point, str):
            # the wrist centre moves with the last link: its place in frame 6 at Q
            local = rigid_inverse(link_transforms(Q, GENERIC)[5]) @ np.append(
                link_transforms(Q, GENERIC)[3 if point == "wrist" else 5][:3, 3], 1.0
            )
            out: np.ndarray = (ts[5] @ local)[:3]
            return out
        out = ts[5][:3, :3] @ np.asarray(point) + ts[5][:3, 3]
        return out

    j = jacobian(Q, GENERIC, point)  # type: ignore[arg-type]
    r = tool_pose(Q, GENERIC)[:3, :3]
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        np.testing.assert_allclose(
            j[:3, i], (position(Q + e) - position(Q - e)) / (2 * h), atol=1e-8
        )
        dr = (tool_pose(Q + e, GENERIC)[:3, :3] - tool_pose(Q - e, GENERIC)[:3, :3]) / (2 * h)
        w = dr @ r.T
        np.testing.assert_allclose(j[3:, i], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-8)


@pytest.mark.parametrize("params", [AKB86, GENERIC, PUMA_ALT, THREE], ids=lambda p: p.name)
def test_jacobian_dot_is_pinocchios_time_variation(params: ArmParameters) -> None:
    q, qd = Q[: params.n], QD[: params.n]
    model, data = _pin(params, q)
    pin.computeJointJacobiansTimeVariation(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    lwa = pin.LOCAL_WORLD_ALIGNED
    flange = pin.getFrameJacobianTimeVariation(model, data, model.getFrameId("tool0"), lwa)
    point = pin.getFrameJacobianTimeVariation(model, data, model.getFrameId("point"), lwa)
    np.testing.assert_allclose(jacobian_dot(q, qd, params), flange, atol=1e-12)
    np.testing.assert_allclose(jacobian_dot(q, qd, params, "flange"), flange, atol=1e-12)
    np.testing.assert_allclose(jacobian_dot(q, qd, params, POINT), point, atol=1e-12)


@pytest.mark.parametrize("params", [GENERIC, PUMA_ALT, THREE], ids=lambda p: p.name)
@pytest.mark.parametrize("point", ["flange", "wrist", POINT], ids=["flange", "wrist", "tool"])
def test_jacobian_dot_is_the_finite_difference_of_the_jacobian(
    params: ArmParameters, point: object
) -> None:
    q, qd = Q[: params.n], QD[: params.n]
    h = 1e-6
    # the point fixed in the last link: J(q + h qd) at the same material point
    if isinstance(point, str):
        ts = link_transforms(q, params)
        p0 = ts[3 if point == "wrist" and params.n > 3 else -1][:3, 3]
        local = (rigid_inverse(ts[-1]) @ np.append(p0, 1.0))[:3]
    else:
        local = np.asarray(point)
    fd = (jacobian(q + h * qd, params, local) - jacobian(q - h * qd, params, local)) / (2 * h)
    if isinstance(point, str) and point == "wrist" and params.n == 3:
        return  # frame 4 does not exist
    np.testing.assert_allclose(jacobian_dot(q, qd, params, point), fd, atol=1e-8)  # type: ignore[arg-type]


def test_jacobians_give_both_from_one_pass() -> None:
    ts = link_transforms(Q, GENERIC)
    p = ts[-1][:3, :3] @ POINT + ts[-1][:3, 3]
    j, jd = jacobians(ts, QD, p)
    np.testing.assert_allclose(j, jacobian(Q, GENERIC, POINT), atol=1e-14)
    np.testing.assert_allclose(jd, jacobian_dot(Q, QD, GENERIC, POINT), atol=1e-14)
    # at rest the Jacobian does not change
    np.testing.assert_allclose(jacobians(ts, np.zeros(6), p)[1], np.zeros((6, 6)), atol=0.0)
    # J' qd is the acceleration of the point at qdd = 0 (Pinocchio's classical acceleration)
    model, data = _pin(GENERIC, Q)
    pin.forwardKinematics(model, data, Q, QD, np.zeros(6))
    pin.updateFramePlacements(model, data)
    fid = model.getFrameId("point")
    acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(jd @ QD, acc.vector, atol=1e-12)


@pytest.mark.parametrize("params", [AKB86, GENERIC, PUMA_ALT], ids=lambda p: p.name)
@pytest.mark.parametrize("point", ["flange", "wrist", POINT], ids=["flange", "wrist", "tool"])
def test_manipulability_is_yoshikawas(params: ArmParameters, point: object) -> None:
    j = jacobian(Q, params, point)  # type: ignore[arg-type]
    got = manipulability(Q, params, point)  # type: ignore[arg-type]
    assert isinstance(got, float)
    assert got == pytest.approx(math.sqrt(np.linalg.det(j @ j.T)), rel=1e-9)
    assert got == pytest.approx(abs(np.linalg.det(j)), rel=1e-9)


def test_manipulability_defaults_are_the_flange_of_akb86() -> None:
    assert manipulability(Q) == pytest.approx(abs(np.linalg.det(jacobian(Q, AKB86))), rel=1e-12)
    assert manipulability(Q) != pytest.approx(manipulability(Q, PUMA_ALT), rel=1e-3)
    # for six joints |det J| is the same at every point (J_p = [[I, -[p - o]x], [0, I]] J);
    # with three joints the point matters: the product of the singular values of the (6, 3) J,
    # sqrt(det(J^T J))
    q = Q[:3]
    for point in ("flange", POINT):
        j = jacobian(q, THREE, point)
        assert manipulability(q, THREE, point) == pytest.approx(
            math.sqrt(np.linalg.det(j.T @ j)), rel=1e-9
        )
    assert manipulability(q, THREE) != pytest.approx(manipulability(q, THREE, POINT), rel=1e-3)


def test_jacobian_refuses_bad_input_by_name() -> None:
    msg = "^point must be 'flange', 'wrist' or a (3,) array, got 'elbow'$"
    for f in (
        lambda: jacobian(Q, point="elbow"),
        lambda: jacobian_dot(Q, QD, point="elbow"),
        lambda: manipulability(Q, point="elbow"),
    ):
        with pytest.raises(ValueError, match=msg.replace("(", r"\(").replace(")", r"\)")):
            f()
    with pytest.raises(ValueError, match=r"^point must have shape \(3,\), got \(2,\)$"):
        jacobian(Q, point=np.zeros(2))
    with pytest.raises(ValueError, match=r"^point must be finite"):
        jacobian_dot(Q, QD, point=np.array([0.0, math.inf, 0.0]))
    with pytest.raises(ValueError, match=r"^qd must have shape \(6,\), got \(5,\)$"):
        jacobian_dot(Q, QD[:5])
    with pytest.raises(ValueError, match=r"^qd must have shape \(3,\), got \(6,\)$"):
        jacobian_dot(Q[:3], QD, THREE)
    with pytest.raises(ValueError, match=r"^qd must be finite"):
        jacobian_dot(Q, np.full(6, math.nan))
    with pytest.raises(ValueError, match=r"^q must have shape \(6,\)"):
        jacobian_dot(Q[:5], QD)
    with pytest.raises(TypeError, match=r"^params must be an ArmParameters"):
        jacobian(Q, "AKB86")  # type: ignore[arg-type]


# ---------------------------------------------------------------- singularities


@pytest.mark.parametrize("field", ["elbow", "shoulder", "wrist"])
@pytest.mark.parametrize("value", [0.25, -0.25, 0.0])
def test_each_singularity_flag_on_its_own(field: str, value: float) -> None:
    """Each margin at exactly the tolerance (either sign) or zero is reached, alone."""
    margins = {"elbow": 0.7, "shoulder": -0.6, "wrist": 0.5, field: value}
    s = Singularities(tolerance=0.25, **margins)
    flags = {"elbow": s.at_elbow, "shoulder": s.at_shoulder, "wrist": s.at_wrist}
    assert flags == {k: k == field for k in flags}
    assert s.any is True


@pytest.mark.parametrize("field", ["elbow", "shoulder", "wrist"])
@pytest.mark.parametrize("value", [0.25 + 1e-12, -0.25 - 1e-12])
def test_a_margin_just_beyond_the_tolerance_is_not_singular(field: str, value: float) -> None:
    margins = {"elbow": 0.7, "shoulder": -0.6, "wrist": 0.5, field: value}
    s = Singularities(tolerance=0.25, **margins)
    assert not (s.at_elbow or s.at_shoulder or s.at_wrist)
    assert s.any is False


@pytest.mark.parametrize("params", [AKB86, PUMA_ALT], ids=lambda p: p.name)
def test_singularity_margins_by_hand_and_by_the_jacobian(params: ArmParameters) -> None:
    s = singularities(Q, params)
    a2, a3, d4 = params.links[2].a, params.links[3].a, params.links[3].d
    assert s.elbow == pytest.approx(math.sin(Q[2] - math.atan2(d4, a3)), rel=1e-12)
    assert s.wrist == pytest.approx(math.sin(Q[4]), rel=1e-12)
    # X: the wrist centre's coordinate along the arm's plane direction (c1, s1, 0)
    p = link_transforms(Q, params)[3][:3, 3]
    assert s.shoulder == pytest.approx(math.cos(Q[0]) * p[0] + math.sin(Q[0]) * p[1], rel=1e-12)
    det = abs(np.linalg.det(jacobian(Q, params, "wrist")))
    rho3 = math.hypot(a3, d4)
    assert det == pytest.approx(abs(a2) * rho3 * abs(s.elbow * s.shoulder * s.wrist), rel=1e-9)
    assert s.tolerance == 1e-6
    assert not s.any


def test_singularities_tolerance_is_used_and_checked() -> None:
    q = Q.copy()
    q[4] = 1e-3  # sin q5 = 1e-3 - 1.7e-10
    assert not singularities(q).at_wrist
    assert singularities(q, tolerance=1e-3).at_wrist
    assert not singularities(q, AKB86, 0.999e-3).at_wrist
    assert singularities(q, AKB86, 2e-3).tolerance == 2e-3
    assert singularities(np.zeros(6), tolerance=0.0).at_wrist  # sin 0 = 0 exactly
    with pytest.raises(ValueError, match=r"^tolerance must be >= 0, got -1e-09$"):
        singularities(Q, tolerance=-1e-9)
    with pytest.raises(TypeError, match=r"^tolerance must be a real number"):
        singularities(Q, tolerance="small")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^q must have shape \(6,\), got \(3,\)$"):
        singularities(Q[:3])
    with pytest.raises(ValueError, match=r"^params: joint 0 must have twist"):
        singularities(Q, GENERIC)
    with pytest.raises(ValueError, match=r"^params must have six joints"):
        singularities(Q[:3], THREE)


# ---------------------------------------------------------------- rotations


@pytest.mark.parametrize("a", [0.7, -2.3, math.pi])
def test_elementary_rotations_are_scipys(a: float) -> None:
    for f, axis in ((rot_x, "x"), (rot_y, "y"), (rot_z, "z")):
        np.testing.assert_allclose(f(a), Rotation.from_euler(axis, a).as_matrix(), atol=1e-15)


@pytest.mark.parametrize(
    ("alpha", "beta", "gamma"),
    [(0.3, -0.5, 1.2), (-2.9, 2.1, 0.4), (1.0, math.pi / 2, -0.6), (0.2, -math.pi / 2, 2.5)],
)
def test_euler_zyx_is_extrinsic_xyz_and_the_product_of_exponentials(
    alpha: float, beta: float, gamma: float
) -> None:
    r = euler_zyx_to_matrix(alpha, beta, gamma)
    np.testing.assert_allclose(
        r, Rotation.from_euler("xyz", [gamma, beta, alpha]).as_matrix(), atol=1e-15
    )
    ex, ey, ez = (np.eye(3)[k] for k in range(3))
    product = (
        scipy.linalg.expm(alpha * _skew(ez))
        @ scipy.linalg.expm(beta * _skew(ey))
        @ scipy.linalg.expm(gamma * _skew(ex))
    )
    np.testing.assert_allclose(r, product, atol=1e-14)
    t = pose((0.1, -0.2, 0.3), alpha, beta, gamma)
    np.testing.assert_allclose(t[:3, :3], product, atol=1e-14)
    np.testing.assert_array_equal(t[:3, 3], [0.1, -0.2, 0.3])
    np.testing.assert_array_equal(t[3], [0.0, 0.0, 0.0, 1.0])


def test_pose_defaults_to_no_rotation_and_each_angle_is_its_own() -> None:
    np.testing.assert_array_equal(pose((1.0, 2.0, 3.0))[:3, :3], np.eye(3))
    np.testing.assert_allclose(pose((0, 0, 0), alpha=0.4)[:3, :3], rot_z(0.4), atol=1e-15)
    np.testing.assert_allclose(pose((0, 0, 0), beta=0.4)[:3, :3], rot_y(0.4), atol=1e-15)
    np.testing.assert_allclose(pose((0, 0, 0), gamma=0.4)[:3, :3], rot_x(0.4), atol=1e-15)


@pytest.mark.parametrize(
    ("alpha", "beta", "gamma"),
    [(0.3, -0.5, 1.2), (-2.9, 1.4, 0.4), (2.0, -1.2, -3.0), (-0.1, 0.05, -0.2)],
)
def test_matrix_to_euler_is_scipys_away_from_gimbal_lock(
    alpha: float, beta: float, gamma: float
) -> None:
    r = Rotation.from_euler("ZYX", [alpha, beta, gamma]).as_matrix()
    got = matrix_to_euler_zyx(r)
    np.testing.assert_allclose(got, [alpha, beta, gamma], atol=1e-13)
    np.testing.assert_allclose(got, Rotation.from_matrix(r).as_euler("ZYX"), atol=1e-13)
    assert all(isinstance(x, float) for x in got)


@pytest.mark.parametrize(("alpha", "gamma"), [(0.5, 0.2), (-1.3, 2.9), (2.8, -2.7)])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gimbal_lock_at_plus_and_minus_half_pi(alpha: float, gamma: float, sign: float) -> None:
    """At beta = +pi/2 only alpha - gamma is defined, at -pi/2 only alpha + gamma: alpha = 0."""
    r = rot_z(alpha) @ rot_y(sign * math.pi / 2) @ rot_x(gamma)
    a, b, c = matrix_to_euler_zyx(r)
    assert a == 0.0
    assert b == pytest.approx(sign * math.pi / 2, abs=1e-15)
    want = float(_wrap(np.array(gamma - sign * alpha)))
    assert math.remainder(c - want, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(euler_zyx_to_matrix(a, b, c), r, atol=1e-15)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("gap", [1e-11, 1e-8, 1e-5])
def test_next_to_gimbal_lock_alpha_is_kept(sign: float, gap: float) -> None:
    """|cos beta| above the 1e-12 threshold: alpha is read from the matrix, not set to 0, and
    the matrix comes back to round-off."""
    alpha, gamma = 0.9, -0.4
    beta = sign * (math.pi / 2 - gap)
    r = rot_z(alpha) @ rot_y(beta) @ rot_x(gamma)
    a, b, c = matrix_to_euler_zyx(r)
    assert a == pytest.approx(alpha, abs=1e-15 / gap)
    assert b == pytest.approx(beta, abs=1e-15)
    np.testing.assert_allclose(euler_zyx_to_matrix(a, b, c), r, atol=1e-15)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_at_exactly_the_gimbal_lock_threshold_alpha_is_read(sign: float) -> None:
    """|cos beta| = 1e-12 exactly is not below the threshold: alpha comes from the matrix."""
    alpha, gamma = 0.9, -0.4
    ry = np.array([[1e-12, 0.0, sign], [0.0, 1.0, 0.0], [-sign, 0.0, 1e-12]])
    r = rot_z(alpha) @ ry @ rot_x(gamma)
    assert math.hypot(r[0, 0], r[1, 0]) == 1e-12
    a, b, c = matrix_to_euler_zyx(r)
    assert a == pytest.approx(alpha, abs=1e-3)
    assert b == pytest.approx(sign * math.pi / 2, abs=1e-11)
    np.testing.assert_allclose(euler_zyx_to_matrix(a, b, c), r, atol=1e-14)


def test_within_round_off_of_gimbal_lock_alpha_is_zero() -> None:
    r = rot_z(0.9) @ rot_y(math.pi / 2 - 1e-13) @ rot_x(-0.4)
    a, b, c = matrix_to_euler_zyx(r)
    assert a == 0.0
    np.testing.assert_allclose(euler_zyx_to_matrix(a, b, c), r, atol=1e-12)


def test_rigid_inverse_is_the_matrix_inverse() -> None:
    t = pose((0.4, -1.3, 2.2), 0.7, -0.3, 1.9)
    inv = rigid_inverse(t)
    np.testing.assert_allclose(inv, np.linalg.inv(t), atol=1e-14)
    np.testing.assert_array_equal(inv[3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(inv @ t, np.eye(4), atol=1e-14)


def test_check_rotation_each_check_on_its_own() -> None:
    good = rot_z(0.3) @ rot_x(-1.1)
    out = check_rotation("frame", good)
    np.testing.assert_array_equal(out, good)
    assert out.dtype == np.float64
    assert check_rotation("frame", np.eye(3, dtype=np.int64)).dtype == np.float64
    with pytest.raises(TypeError, match=r"^frame must be a real array of shape \(3, 3\)"):
        check_rotation("frame", "eye")
    with pytest.raises(TypeError, match=r"^frame must be a real array of shape \(3, 3\)"):
        check_rotation("frame", np.eye(3, dtype=complex))
    with pytest.raises(ValueError, match=r"^frame must have shape \(3, 3\), got \(3, 4\)$"):
        check_rotation("frame", np.eye(3, 4))
    with pytest.raises(ValueError, match=r"^frame must be finite$"):
        check_rotation("frame", np.diag([1.0, math.nan, 1.0]))
    stretched = np.diag([2.0, 0.5, 1.0])  # det 1, not orthonormal
    with pytest.raises(ValueError, match=r"^frame must be a rotation matrix \(R\^T R = I, det \+1"):
        check_rotation("frame", stretched)
    mirrored = np.diag([1.0, -1.0, 1.0])  # orthonormal, det -1
    with pytest.raises(ValueError, match=r"^frame must be a rotation matrix"):
        check_rotation("frame", mirrored)
    off = good * (1.0 + 1e-8)  # R^T R off by 2e-8, det by 3e-8
    with pytest.raises(ValueError, match=r"det \+1 to 1e-09\)$"):
        check_rotation("frame", off)
    np.testing.assert_array_equal(check_rotation("frame", off, tol=1e-7), off)
    with pytest.raises(ValueError, match=r"det \+1 to 1e-08\)$"):
        check_rotation("frame", off, tol=1e-8)
    skew = good.copy()
    skew[0, 1] += 1e-8  # orthonormality off by ~1e-8, det by less
    with pytest.raises(ValueError, match=r"^frame must be a rotation matrix"):
        check_rotation("frame", skew)
    check_rotation("frame", good + 1e-11)  # within the default tolerance


@pytest.mark.parametrize(
    "r",
    [
        np.eye(3),
        np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        np.diag([-1.0, -1.0, 1.0]),
    ],
    ids=["identity", "quarter turn", "half turn"],
)
def test_exact_rotations_pass_a_zero_tolerance(r: np.ndarray) -> None:
    """R^T R = I and det R = 1 exactly: an error of 0 is not above a tolerance of 0."""
    assert np.linalg.det(r) == 1.0
    np.testing.assert_array_equal(check_rotation("r", r, tol=0.0), r)
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = (0.5, -0.25, 2.0)
    np.testing.assert_array_equal(check_pose("t", t, tol=0.0), t)
    with pytest.raises(ValueError, match=r"^r must be a rotation matrix"):
        check_rotation("r", r * (1.0 + 2.0**-52), tol=0.0)
    t[3, 3] = 1.0 + 2.0**-52
    with pytest.raises(ValueError, match=r"^t must be a rigid transform"):
        check_pose("t", t, tol=0.0)


def test_check_pose_each_check_on_its_own() -> None:
    good = pose((0.3, -0.1, 0.2), 0.2, 0.4, -0.6)
    np.testing.assert_array_equal(check_pose("frame", good), good)
    with pytest.raises(TypeError, match=r"^frame must be a real array of shape \(4, 4\)"):
        check_pose("frame", [[True] * 4] * 4)
    with pytest.raises(ValueError, match=r"^frame must have shape \(4, 4\), got \(3, 4\)$"):
        check_pose("frame", good[:3])
    bad = good.copy()
    bad[1, 3] = math.inf
    with pytest.raises(ValueError, match=r"^frame must be finite$"):
        check_pose("frame", bad)
    msg = r"^frame must be a rigid transform \(rotation with det \+1, last row 0 0 0 1\)$"
    stretched = good.copy()
    stretched[:3, :3] = np.diag([2.0, 0.5, 1.0])
    mirrored = good.copy()
    mirrored[:3, :3] = np.diag([-1.0, 1.0, 1.0])
    for k in range(4):
        last = good.copy()
        last[3, k] += 1e-8
        with pytest.raises(ValueError, match=msg):
            check_pose("frame", last)
        np.testing.assert_array_equal(check_pose("frame", last, tol=1e-7), last)
    for bad in (stretched, mirrored):
        with pytest.raises(ValueError, match=msg):
            check_pose("frame", bad)
    scaled = good.copy()
    scaled[:3, :3] *= 1.0 + 1e-8
    with pytest.raises(ValueError, match=msg):
        check_pose("frame", scaled)
    check_pose("frame", scaled, tol=1e-7)
    check_pose("frame", good + 1e-11)


# ---------------------------------------------------------------- inverse kinematics


@pytest.mark.parametrize(
    "q",
    [Q, np.array([-2.1, 0.3, -0.4, -1.7, -0.5, 2.6]), np.array([2.8, -2.0, 2.5, 0.1, 2.9, 0.2])],
)
def test_inverse_kinematics_of_other_puma_lengths(q: np.ndarray) -> None:
    t = tool_pose(q, PUMA_ALT)
    sol = inverse_kinematics(t, PUMA_ALT)
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row, PUMA_ALT), t, atol=1e-10)
    assert len({tuple(np.round(r, 6)) for r in sol.q}) == 8
    assert np.min(np.max(np.abs(_wrap(sol.q - q)), axis=1)) < 1e-9
    sol_t = inverse_kinematics(tool_pose(q, PUMA_ALT, TOOL), PUMA_ALT, TOOL)
    np.testing.assert_allclose(sol_t.q, sol.q, atol=1e-9)
    a, b, c = matrix_to_euler_zyx(t[:3, :3])
    e = inverse_kinematics_euler(t[:3, 3], a, b, c, PUMA_ALT)
    np.testing.assert_allclose(e.q, sol.q, atol=1e-9)
    tt = tool_pose(q, PUMA_ALT, TOOL)
    a, b, c = matrix_to_euler_zyx(tt[:3, :3])
    et = inverse_kinematics_euler(tt[:3, 3], a, b, c, PUMA_ALT, TOOL)
    np.testing.assert_allclose(et.q, sol.q, atol=1e-9)


def test_unreachable_distances_for_other_lengths() -> None:
    links = PUMA_ALT.links
    d23, a2 = links[1].d + links[2].d, links[2].a
    rho3 = math.hypot(links[3].a, links[3].d)
    with pytest.raises(UnreachablePose, match="inside the shoulder-offset cylinder") as info:
        inverse_kinematics(pose((0.0, 0.25 * d23, 0.1)), PUMA_ALT)
    assert info.value.distance == pytest.approx(0.75 * d23, rel=1e-12)
    assert (
        str(info.value)
        == f"t: wrist centre lies {0.75 * d23:.6g} m inside the shoulder-offset cylinder"
    )
    with pytest.raises(UnreachablePose, match="out of reach") as info:
        inverse_kinematics(pose((0.0, d23, a2 + rho3 + 0.03)), PUMA_ALT)
    assert info.value.distance == pytest.approx(0.03, rel=1e-9)
    assert str(info.value) == f"t: wrist centre is {info.value.distance:.6g} m out of reach"
    hole = a2 - rho3
    with pytest.raises(UnreachablePose, match="out of reach") as info:
        inverse_kinematics(pose((0.02, d23, 0.0)), PUMA_ALT)
    assert info.value.distance == pytest.approx(hole - math.hypot(0.02, 0.0), rel=1e-9)
    assert isinstance(info.value, ValueError)


def test_inverse_kinematics_refuse_bad_input_by_name() -> None:
    with pytest.raises(ValueError, match=r"^t must be a rigid transform"):
        inverse_kinematics(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match=r"^t must have shape \(4, 4\)"):
        inverse_kinematics(np.eye(3))
    with pytest.raises(ValueError, match=r"^tool must be a rigid transform"):
        inverse_kinematics(tool_pose(Q), tool=np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match=r"^params: joint 0 must have twist"):
        inverse_kinematics(tool_pose(Q), GENERIC)
    with pytest.raises(ValueError, match=r"^position must be finite"):
        inverse_kinematics_euler([0.3, math.nan, 0.2], 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"^beta must be finite"):
        inverse_kinematics_euler([0.3, 0.2, 0.2], 0.0, math.inf, 0.0)


@pytest.mark.parametrize("pz", [0.3, -0.25])
def test_on_the_shoulder_offset_cylinder_the_left_labels_are_continuous(pz: float) -> None:
    """Wrist centre exactly on the cylinder (X = 0, the boundary of *left*: X >= 0): each left
    solution is the limit of the same-labelled left solution just outside, from either side."""
    exact = inverse_kinematics(pose((0.0, D23_AKB, pz), 0.3, 0.2, -0.4))
    for eps in (1e-7, -1e-7):
        near = inverse_kinematics(pose((eps, D23_AKB, pz), 0.3, 0.2, -0.4))
        for k, label in enumerate(exact.labels[:4]):
            assert label.startswith("left/")
            assert np.abs(_wrap(exact.q[k] - near.q[k])).max() < 1e-5, label
    for row in exact.q:
        np.testing.assert_allclose(
            tool_pose(row), pose((0.0, D23_AKB, pz), 0.3, 0.2, -0.4), atol=1e-10
        )


def test_angle_in_and_wrap_at_their_boundaries() -> None:
    assert _angle_in(1.0, -1.0, 1.0) and _angle_in(-1.0, -1.0, 1.0)
    assert _angle_in(1.0 + 2 * math.pi, -1.0, 1.0) and _angle_in(-1.0 - 4 * math.pi, -1.0, 1.0)
    assert not _angle_in(1.0 + 1e-9, -1.0, 1.0) and not _angle_in(-1.0 - 1e-9, -1.0, 1.0)
    assert _angle_in(1.0 + 1e-13, -1.0, 1.0)  # round-off at the upper limit
    assert _angle_in(4.0, 3.5, 5.0) and not _angle_in(3.0, 3.5, 5.0)
    assert _angle_in(-2.0, 3.5, 5.0)  # -2 + 2 pi = 4.28
    np.testing.assert_allclose(
        _wrap(np.array([math.pi, -math.pi, 3 * math.pi, 0.5, -0.5 - 2 * math.pi])),
        [math.pi, math.pi, math.pi, 0.5, -0.5],
        atol=1e-15,
    )


def test_ik_solutions_lookup_closest_and_limits_with_distinct_limits() -> None:
    sol = inverse_kinematics(tool_pose(Q))
    assert isinstance(sol, IKSolutions)
    for k, label in enumerate(sol.labels):
        np.testing.assert_array_equal(sol[label], sol.q[k])
    with pytest.raises(KeyError, match="got 'left/up'"):
        sol["left/up"]
    for k in range(8):
        ref = sol.q[k] + np.array([0.01, -0.02, 0.015, -0.01, 0.02, 2 * math.pi])
        want = sol.q[k] + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 2 * math.pi])
        np.testing.assert_allclose(sol.closest(ref), want, atol=1e-12)
    with pytest.raises(ValueError, match=r"^q_ref must have shape \(6,\)"):
        sol.closest(Q[:5])
    limits = ((-0.5, 0.5), (-1.0, 0.0), (0.0, 1.5), (0.0, 1.0), (0.5, 2.0), (-1.0, 0.0))
    narrow = ArmParameters(
        "narrow",
        tuple(
            dataclasses.replace(k, q_min=lo, q_max=hi)
            for k, (lo, hi) in zip(AKB86.links, limits, strict=True)
        ),
    )
    inside = sol.within_limits(narrow)
    assert inside.dtype == bool and inside.shape == (8,)
    for ok, row in zip(inside, sol.q, strict=True):
        fits = all(
            any(lo <= a + 2 * math.pi * k <= hi for k in (-1, 0, 1))
            for a, (lo, hi) in zip(row, limits, strict=True)
        )
        assert bool(ok) == fits
    assert inside.sum() == 1  # only the pose's own solution fits the narrow box
    # limits of another joint count are refused, not compared with the first joints only
    with pytest.raises(ValueError, match=r"^params must be an ArmParameters of 6 joints"):
        sol.within_limits(THREE)
    assert bool(inside[int(np.argmin(np.max(np.abs(_wrap(sol.q - Q)), axis=1)))])


# --- Inverse kinematics checked against forward kinematics and the labels' own definitions, on
# poses that separate the branches (every shoulder, elbow and wrist solution distinct), next to the
# wrist singularity (1e-6 < |sin q5| < 1e-4) and on it, with the distances of each unreachable case
# worked by hand.


L = AKB86.links
D23, A2, A3, D4 = L[1].d + L[2].d, L[2].a, L[3].a, L[3].d


def _check_all(t: np.ndarray, **kwargs: object) -> None:
    sol = inverse_kinematics(t, **kwargs)  # type: ignore[arg-type]
    assert sol.q.shape == (8, 6)
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row, **kwargs), t, atol=1e-10)  # type: ignore[arg-type]
    assert len({tuple(np.round(r, 6)) for r in sol.q}) == 8


def test_every_solution_reaches_the_pose() -> None:
    for q in (
        Q,
        np.array([-2.1, 0.3, -0.4, -1.7, -0.5, 2.6]),
        np.array([2.8, -2.0, 2.5, 0.1, 2.9, 0.2]),
    ):
        _check_all(tool_pose(q))


def test_labels_mean_what_they_say() -> None:
    sol = inverse_kinematics(tool_pose(Q))
    assert sol.labels == tuple(
        f"{s}/{e}/{w}"
        for s in ("left", "right")
        for e in ("up", "down")
        for w in ("noflip", "flip")
    )
    p = tool_pose(Q)[:3, 3]
    for label, row in zip(sol.labels, sol.q, strict=True):
        shoulder, elbow, wrist = label.split("/")
        x = math.cos(row[0]) * p[0] + math.sin(row[0]) * p[1]
        assert (x >= 0) == (shoulder == "left")
        assert (math.sin(row[4]) >= 0) == (wrist == "noflip")
        ts = link_transforms(row)
        shoulder_o, elbow_o, wrist_o = ts[1][:3, 3], ts[2][:3, 3], ts[3][:3, 3]
        line = wrist_o - shoulder_o
        up = np.cross(line, elbow_o - shoulder_o) @ np.cross(line, [0.0, 0.0, 1.0])
        assert (up > 0) == (elbow == "up") or abs(up) < 1e-12
    np.testing.assert_array_equal(sol["left/up/noflip"], sol.q[0])
    np.testing.assert_array_equal(sol["right/down/flip"], sol.q[7])
    with pytest.raises(KeyError, match="label must be one of"):
        sol["middle/up/noflip"]
    assert np.all(np.abs(sol.q) <= math.pi)


@pytest.mark.parametrize("s5", [1e-6, 3e-5, 1e-4, -2e-5])
def test_near_the_wrist_singularity(s5: float) -> None:
    q = Q.copy()
    q[4] = math.asin(s5)
    t = tool_pose(q)
    sol = inverse_kinematics(t)
    assert not sol.wrist_singular.any()
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row), t, atol=1e-9)


@pytest.mark.parametrize("q5", [0.0, math.pi])
def test_on_the_wrist_singularity(q5: float) -> None:
    q = Q.copy()
    q[4] = q5
    t = tool_pose(q)
    sol = inverse_kinematics(t)
    # singular on the arm branch the pose came from (the other arms see another wrist)
    assert sol.wrist_singular.sum() == 2
    for label, row, singular in zip(sol.labels, sol.q, sol.wrist_singular, strict=True):
        np.testing.assert_allclose(tool_pose(row), t, atol=1e-10)
        if singular:
            assert abs(row[3]) == (0.0 if label.endswith("noflip") else math.pi)


def test_unreachable_distances() -> None:
    inside = pose((0.3 * abs(D23), 0.0, 0.2))
    with pytest.raises(UnreachablePose, match="inside the shoulder-offset cylinder") as info:
        inverse_kinematics(inside)
    assert info.value.distance == pytest.approx(abs(D23) - 0.3 * abs(D23), rel=1e-12)
    reach = abs(A2) + math.hypot(A3, D4)
    far = pose((0.0, D23, reach + 0.05))
    with pytest.raises(UnreachablePose, match="out of reach") as info:
        inverse_kinematics(far)
    assert info.value.distance == pytest.approx(0.05, rel=1e-9)
    hole = abs(abs(A2) - math.hypot(A3, D4))
    near = pose((0.0, D23, 0.5 * hole))
    with pytest.raises(UnreachablePose, match="out of reach") as info:
        inverse_kinematics(near)
    assert info.value.distance == pytest.approx(0.5 * hole, rel=1e-9)


def test_tool_euler_form_limits_and_closest() -> None:
    tool = pose((0.01, -0.02, 0.15), 0.3, -0.2, 0.1)
    t = tool_pose(Q, tool=tool)
    sol = inverse_kinematics(t, tool=tool)
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row, tool=tool), t, atol=1e-10)
    np.testing.assert_allclose(sol.closest(Q + 0.01), Q, atol=1e-10)
    np.testing.assert_allclose(sol.closest(Q + 2 * math.pi), Q + 2 * math.pi, atol=1e-10)
    t0 = tool_pose(Q)
    e = inverse_kinematics_euler(t0[:3, 3], 0.0, 0.0, 0.0)
    r = euler_zyx_to_matrix(0.7, -0.3, 1.2)
    e = inverse_kinematics_euler(t0[:3, 3], 0.7, -0.3, 1.2)
    np.testing.assert_allclose(tool_pose(e.q[0])[:3, :3], r, atol=1e-10)
    inside = sol.within_limits()
    for ok, row in zip(inside, sol.q, strict=True):
        lim = AKB86.q_limits
        fits = all(
            any(lo - 1e-12 <= a + 2 * math.pi * k <= hi + 1e-12 for k in (-1, 0, 1))
            for a, (lo, hi) in zip(row, lim, strict=True)
        )
        assert bool(ok) == fits
    assert inside.any() and not inside.all()
