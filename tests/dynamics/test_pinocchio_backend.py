"""Pinocchio backend specifics: Coriolis matrix, regressor, external wrench, other URDFs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given

from puma_pin import AKB86, PinocchioDynamics
from puma_pin.dynamics.pinocchio_backend import LINK_PARAMETERS, example_robot_urdf
from strategies import accelerations, angles, payload_masses, velocities

DYN = PinocchioDynamics()


@given(q=angles, qd=velocities)
def test_coriolis_matrix_reproduces_bias(q: np.ndarray, qd: np.ndarray) -> None:
    c = DYN.coriolis_matrix(q, qd)
    np.testing.assert_allclose(c @ qd + DYN.gravity(q), DYN.bias_torques(q, qd), atol=1e-10)


@given(q=angles, qd=velocities)
def test_mdot_minus_2c_is_skew(q: np.ndarray, qd: np.ndarray) -> None:
    h = 1e-6  # central difference of M along the motion: error O(h^2) ~ 1e-12
    mdot = (DYN.mass_matrix(q + h * qd) - DYN.mass_matrix(q - h * qd)) / (2 * h)
    s = mdot - 2 * DYN.coriolis_matrix(q, qd)
    np.testing.assert_allclose(s, -s.T, atol=1e-7)


@given(q=angles, qd=velocities, qdd=accelerations, m=payload_masses)
def test_regressor_with_payload_armature_friction(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float
) -> None:
    dyn = PinocchioDynamics(AKB86.with_payload(m, com=(0.01, -0.02, 0.1)).with_thesis_friction())
    y = dyn.regressor(q, qd, qdd)
    assert y.shape == (6, 78)
    np.testing.assert_allclose(y @ dyn.parameters(), dyn.inverse_dynamics(q, qd, qdd), atol=1e-9)


@given(q=angles, qd=velocities, qdd=accelerations, w=velocities)
def test_external_wrench_adds_jacobian_transpose(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, w: np.ndarray
) -> None:
    # A wrench w applied to link 6 (local frame) is balanced by tau = -J_local^T w.
    j = pin.computeJointJacobian(DYN.model, DYN.model.createData(), q, 6)
    np.testing.assert_allclose(
        DYN.inverse_dynamics(q, qd, qdd, f_ext=w),
        DYN.inverse_dynamics(q, qd, qdd) - j.T @ w,
        atol=1e-9,
    )


def test_two_instances_do_not_share_data() -> None:
    a, b = PinocchioDynamics(), PinocchioDynamics(AKB86.with_payload(2.3))
    q = np.full(6, 0.3)
    ga = a.gravity(q)
    b.gravity(-q)
    np.testing.assert_array_equal(a.gravity(q), ga)
    assert a.unchecked.data is not b.unchecked.data


def test_other_urdf_ur5() -> None:
    ur5 = PinocchioDynamics.from_urdf(example_robot_urdf(), armature=np.full(6, 0.1))
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-2, 2, size=(3, 6))
        m = ur5.mass_matrix(q)
        assert np.linalg.eigvalsh(m)[0] > 0.0
        tau = ur5.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(ur5.forward_dynamics(q, qd, tau), qdd, atol=1e-9)
        np.testing.assert_allclose(ur5.regressor(q, qd, qdd) @ ur5.parameters(), tau, atol=1e-9)
    with pytest.raises(ValueError, match="armature"):
        PinocchioDynamics.from_urdf(example_robot_urdf(), armature=np.zeros(5))


def test_build_model_bias_scales_inertia_and_divides_gravity() -> None:
    from puma_pin.dynamics.pinocchio_backend import build_model

    plain, biased = build_model(AKB86), build_model(AKB86, inertia_bias=0.25)
    for j in range(1, 7):
        a, b = plain.inertias[j], biased.inertias[j]
        assert b.mass == pytest.approx(1.25 * a.mass, rel=1e-15)
        np.testing.assert_allclose(b.lever, a.lever, rtol=1e-15)
        np.testing.assert_allclose(b.inertia, 1.25 * a.inertia, rtol=1e-15)
    np.testing.assert_allclose(biased.armature, 1.25 * AKB86.motor_inertias, rtol=1e-15)
    np.testing.assert_allclose(biased.gravity.linear, [0.0, 0.0, -9.81 / 1.25], rtol=1e-15)
    np.testing.assert_allclose(plain.gravity.linear, [0.0, 0.0, -9.81], rtol=1e-15)
    np.testing.assert_array_equal(biased.gravity.angular, np.zeros(3))
    with pytest.raises(ValueError, match=r"inertia_bias must be > -1, got -1\.5"):
        build_model(AKB86, inertia_bias=-1.5)
    assert PinocchioDynamics(AKB86, inertia_bias=0.25).inertia_bias == 0.25


def test_parameters_are_pinocchios_dynamic_parameters_then_im_and_friction() -> None:
    params = AKB86.with_friction([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [1, 2, 3, 4, 5, 6])
    dyn = PinocchioDynamics(params)
    theta = dict(zip(dyn.parameter_names, dyn.parameters(), strict=True))
    link2 = AKB86.links[1]
    assert theta["m2"] == link2.mass
    assert theta["MX2"] == pytest.approx(link2.mass * link2.com[0], rel=1e-15)
    assert theta["MZ2"] == pytest.approx(link2.mass * link2.com[2], rel=1e-15)
    assert dyn.parameter_names[:10] == tuple(f"{p}1" for p in LINK_PARAMETERS)
    assert [theta[f"Im{i}"] for i in range(1, 7)] == AKB86.motor_inertias.tolist()
    assert [theta[f"viscous{i}"] for i in range(1, 7)] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    assert [theta[f"coulomb{i}"] for i in range(1, 7)] == [1, 2, 3, 4, 5, 6]


def test_with_parameters_builds_a_new_model() -> None:
    dyn = PinocchioDynamics(AKB86.with_thesis_friction())
    theta = dyn.parameters()
    theta[dyn.parameter_names.index("m3")] *= 1.5
    theta[dyn.parameter_names.index("coulomb2")] = 0.9
    other = dyn.with_parameters(theta)
    assert other.params is None and dyn.params is not None
    assert other.model.inertias[3].mass == pytest.approx(1.5 * AKB86.links[2].mass)
    assert other.unchecked.coulomb[1] == 0.9 and dyn.unchecked.coulomb[1] != 0.9
    # a massless link keeps its inertia about the joint origin (link 1 of AKB86: m1 = 0)
    np.testing.assert_allclose(other.model.inertias[1].inertia, dyn.model.inertias[1].inertia)
    assert other.model.inertias[1].mass == 0.0


def test_from_urdf_carries_armature_and_both_friction_kinds() -> None:
    ur5 = PinocchioDynamics.from_urdf(
        example_robot_urdf(), armature=np.full(6, 0.1), viscous=np.full(6, 0.2),
        coulomb=np.full(6, 0.5),
    )  # fmt: skip
    np.testing.assert_array_equal(ur5.model.armature, np.full(6, 0.1))
    np.testing.assert_allclose(ur5.friction(np.full(6, 2.0)), np.full(6, 0.2 * 2.0 + 0.5))
    bare = PinocchioDynamics.from_urdf(example_robot_urdf())
    np.testing.assert_array_equal(bare.friction(np.ones(6)), np.zeros(6))
    with pytest.raises(FileNotFoundError, match=r"has no file 'nope\.urdf'"):
        example_robot_urdf("nope.urdf")


def test_models_with_nq_other_than_nv_refused() -> None:
    model = pin.Model()
    model.addJoint(0, pin.JointModelRUBX(), pin.SE3.Identity(), "continuous")  # nq 2, nv 1
    with pytest.raises(ValueError, match=r"nq == nv .* got nq = 2, nv = 1"):
        PinocchioDynamics(model)


def test_model_source_messages() -> None:
    model = PinocchioDynamics().model
    with pytest.raises(ValueError, match=r"^viscous must have shape \(6,\)"):
        PinocchioDynamics(model, viscous=np.zeros(5))
    with pytest.raises(ValueError, match=r"^coulomb must have shape \(6,\)"):
        PinocchioDynamics(model, coulomb=np.zeros(5))
    with pytest.raises(TypeError, match=r"pinocchio\.Model, got str$"):
        PinocchioDynamics("AKB86")  # type: ignore[arg-type]
    continuous = pin.Model()
    continuous.addJoint(0, pin.JointModelRUBX(), pin.SE3.Identity(), "continuous")
    with pytest.raises(ValueError, match=r"^source: only models with nq == nv \(revolute or "):
        PinocchioDynamics(continuous)


def test_build_model_and_with_parameters_messages() -> None:
    from puma_pin.dynamics.pinocchio_backend import build_model

    with pytest.raises(TypeError, match=r"^inertia_bias must be a real number, got 'x'$"):
        build_model(AKB86, inertia_bias="x")  # type: ignore[arg-type]
    dyn = PinocchioDynamics()
    theta = dyn.parameters()
    theta[dyn.parameter_names.index("MY1")] = 0.2
    with pytest.raises(ValueError, match=r"link 1 has zero mass but a first moment \[0\.0, 0\.2, "):
        dyn.with_parameters(theta)
