"""Interface properties every backend must satisfy (SPEC section 5), on Hypothesis states."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given

from backends import BACKENDS
from conftest import accelerations, angles, payload_masses, velocities
from puma_pin import AKB86, Dynamics
from puma_pin.dynamics.interface import coupling_coefficients, mass_matrix_from_inverse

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
    from puma_pin.kinematics.forward import link_transforms

    ts = link_transforms(q)
    p = (ts[5] @ np.append(AKB86.links[5].com_array, 1.0))[:3]
    g_vec = np.array([0.0, 0.0, -AKB86.gravity])
    hand = np.array([-np.cross(t[:3, 2], p - t[:3, 3]) @ (m * g_vec) for t in ts])
    loaded = BACKENDS[name](AKB86.with_payload(m))
    np.testing.assert_allclose(loaded.gravity(q) - PLAIN[name].gravity(q), hand, atol=1e-10)


@names
@pytest.mark.parametrize(
    ("args", "bad", "error"),
    [
        ((np.zeros(5), np.zeros(6), np.zeros(6)), "q", ValueError),
        ((np.zeros(6), np.zeros((6, 1)), np.zeros(6)), "qd", ValueError),
        ((np.zeros(6), np.zeros(6), [0, 0, 0, 0, 0, np.nan]), "qdd", ValueError),
        ((np.zeros(6), np.full(6, np.inf), np.zeros(6)), "qd", ValueError),
        ((np.zeros(6), np.zeros(6), "abc"), "qdd", TypeError),
        ((np.zeros(6), np.zeros(6), np.full(6, "1.0")), "qdd", TypeError),
        ((np.zeros(6, complex), np.zeros(6), np.zeros(6)), "q", TypeError),
        ((np.zeros(6), np.zeros(6, bool), np.zeros(6)), "qd", TypeError),
        ((np.zeros(6), [0.0] * 5 + [[0.0]], np.zeros(6)), "qd", TypeError),
    ],
)
def test_bad_input_names_argument(
    name: str, args: tuple[object, ...], bad: str, error: type[Exception]
) -> None:
    dyn = PLAIN[name]
    with pytest.raises(error, match=rf"^{bad} must"):
        dyn.inverse_dynamics(*args)
    with pytest.raises(ValueError, match=r"^tau must"):
        dyn.forward_dynamics(np.zeros(6), np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"^q must"):
        dyn.mass_matrix(np.zeros((6, 6)))


@names
def test_energy_conserved_in_torque_free_motion(name: str) -> None:
    # With tau = 0 and no friction, kinetic (motor inertias included) plus potential energy is
    # constant along the motion; integrate forward_dynamics tightly for 0.2 s.
    from scipy.integrate import solve_ivp

    from puma_pin.dynamics.interface import kinetic_energy
    from puma_pin.kinematics.forward import potential_energy

    dyn = PLAIN[name]
    zero = np.zeros(6)

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[6:], dyn.forward_dynamics(x[:6], x[6:], zero)])

    x0 = np.array([0.3, -0.6, 1.1, 0.4, 0.8, -0.2, 1.0, -0.5, 0.8, 2.0, -1.5, 3.0])
    sol = solve_ivp(
        rhs, (0.0, 0.2), x0, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=False
    )
    assert sol.success
    energy = [kinetic_energy(dyn, x[:6], x[6:]) + potential_energy(x[:6]) for x in sol.y.T]
    assert max(energy) - min(energy) < 1e-7 * max(abs(e) for e in energy)
    assert np.ptp(sol.y[6:, -1] - x0[6:]) > 0.1  # the motion was not trivial
