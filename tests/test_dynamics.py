"""Interface properties every backend must satisfy (SPEC section 5), on Hypothesis states."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from backends import BACKENDS
from conftest import accelerations, angles, payload_masses, velocities
from puma_pin import AKB86, Dynamics
from puma_pin.dynamics import coupling_coefficients, mass_matrix_from_inverse

PLAIN = {name: make(AKB86) for name, make in BACKENDS.items()}
RUBBING = {
    name: make(AKB86.with_thesis_friction().with_payload(1.15)) for name, make in BACKENDS.items()
}
names = pytest.mark.parametrize("name", sorted(BACKENDS))


@names
@given(q=angles)
def test_mass_matrix_symmetric_positive_definite(name: str, q: np.ndarray) -> None:
    m = PLAIN[name].mass_matrix(q)
    assert m.shape == (6, 6)
    np.testing.assert_array_equal(m, m.T)
    assert np.linalg.eigvalsh(m)[0] > 0.17  # at least the smallest motor inertia (0.179)
    k = coupling_coefficients(m)
    assert np.all(k <= 1.0 + 1e-12)


@names
@given(q=angles, qd=velocities, qdd=accelerations)
def test_forward_inverts_inverse(name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
    for dyn in (PLAIN[name], RUBBING[name]):
        tau = dyn.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(dyn.forward_dynamics(q, qd, tau), qdd, atol=1e-9)


@names
@given(q=angles, qd=velocities, qdd=accelerations)
def test_derived_quantities_agree(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    for dyn in (PLAIN[name], RUBBING[name]):
        zero = np.zeros(6)
        np.testing.assert_allclose(dyn.gravity(q), dyn.inverse_dynamics(q, zero, zero), atol=1e-10)
        np.testing.assert_allclose(
            dyn.bias_torques(q, qd), dyn.inverse_dynamics(q, qd, zero), atol=1e-10
        )
        np.testing.assert_allclose(
            dyn.inverse_dynamics(q, qd, qdd),
            dyn.mass_matrix(q) @ qdd + dyn.bias_torques(q, qd),
            atol=1e-9,
        )


@names
@given(q=angles)
def test_mass_matrix_equals_inverse_dynamics_columns(name: str, q: np.ndarray) -> None:
    dyn: Dynamics = PLAIN[name]
    np.testing.assert_allclose(mass_matrix_from_inverse(dyn, q), dyn.mass_matrix(q), atol=1e-10)


@names
@given(q=angles, m=payload_masses)
def test_payload_adds_its_gravity_moment(name: str, q: np.ndarray, m: float) -> None:
    # Hand computation: a point mass m at link 6's centre of mass p needs, at joint i with axis z_i
    # through o_i, the holding torque -(z_i x (p - o_i)) . (m g_vec), g_vec = (0, 0, -9.81).
    from puma_pin.kinematics import link_transforms

    ts = link_transforms(q)
    p = (ts[5] @ np.append(AKB86.links[5].com_array, 1.0))[:3]
    g_vec = np.array([0.0, 0.0, -AKB86.gravity])
    hand = np.array([-np.cross(t[:3, 2], p - t[:3, 3]) @ (m * g_vec) for t in ts])
    loaded = BACKENDS[name](AKB86.with_payload(m))
    np.testing.assert_allclose(loaded.gravity(q) - PLAIN[name].gravity(q), hand, atol=1e-10)


@names
@pytest.mark.parametrize(
    ("args", "bad"),
    [
        ((np.zeros(5), np.zeros(6), np.zeros(6)), "q"),
        ((np.zeros(6), np.zeros((6, 1)), np.zeros(6)), "qd"),
        ((np.zeros(6), np.zeros(6), [0, 0, 0, 0, 0, np.nan]), "qdd"),
        ((np.zeros(6), np.zeros(6), "abc"), "qdd"),
    ],
)
def test_bad_input_names_argument(name: str, args: tuple[object, ...], bad: str) -> None:
    dyn = PLAIN[name]
    with pytest.raises(ValueError, match=rf"^{bad} must"):
        dyn.inverse_dynamics(*args)
    with pytest.raises(ValueError, match=r"^tau must"):
        dyn.forward_dynamics(np.zeros(6), np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"^q must"):
        dyn.mass_matrix(np.zeros((6, 6)))
