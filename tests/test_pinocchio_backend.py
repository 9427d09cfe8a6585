"""Pinocchio backend specifics: Coriolis matrix, regressor, external wrench, other URDFs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given

from conftest import accelerations, angles, payload_masses, velocities
from puma_pin import AKB86, PinocchioDynamics
from puma_pin.dynamics.pinocchio_backend import example_robot_urdf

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
