"""The dynamics seam: friction apart, the regressor contract, batches, per-arm constants, the
biased Pinocchio model, unchecked kernels and the errors of the checked front.

Interface properties every backend must satisfy (SPEC section 5), on Hypothesis states.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from arms import COULOMB, RUBBING, VISCOUS
from backends import BACKENDS
from puma_pin import (
    AKB86,
    Dynamics,
    ExplicitConstants,
    ExplicitDynamics,
    LinearInParameters,
    NonFiniteResult,
    PinocchioDynamics,
    SingularMassMatrix,
)
from puma_pin.dynamics.backends import make
from puma_pin.dynamics.interface import (
    CheckedDynamics,
    KernelBase,
    coupling_coefficients,
    mass_matrix_from_inverse,
)
from strategies import accelerations, angles, payload_masses, velocities

ALL = {name: make(name, RUBBING) for name in BACKENDS}
LINEAR = {name: dyn for name, dyn in ALL.items() if isinstance(dyn, LinearInParameters)}
names = pytest.mark.parametrize("name", sorted(BACKENDS))
linear = pytest.mark.parametrize("name", sorted(LINEAR))


def test_registry_names_are_the_backends_names() -> None:
    for name in BACKENDS:
        dyn = make(name)
        assert dyn.name == name
        assert isinstance(dyn, Dynamics)
    assert sorted(LINEAR) == ["explicit", "pinocchio"]
    with pytest.raises(ValueError, match="backend must be one of"):
        make("nope")


@names
@given(qd=velocities)
@example(qd=np.array([1.0, -1.0, 0.0, 2.0, -0.5, 1e-300]))
def test_friction_apart(name: str, qd: np.ndarray) -> None:
    dyn = ALL[name]
    want = VISCOUS * qd + COULOMB * np.sign(qd)
    np.testing.assert_allclose(dyn.friction(qd), want, rtol=1e-15, atol=0)
    q = np.linspace(-1.0, 1.0, 6)
    frictionless = make(name, RUBBING.without_friction())
    np.testing.assert_allclose(
        dyn.bias_torques(q, qd) - dyn.friction(qd), frictionless.bias_torques(q, qd), atol=1e-12
    )
    np.testing.assert_array_equal(frictionless.friction(qd), np.zeros(6))


@linear
@given(q=angles, qd=velocities, qdd=accelerations)
def test_regressor_identity(name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
    dyn = LINEAR[name]
    y, theta = dyn.regressor(q, qd, qdd), dyn.parameters()
    assert y.shape == (6, len(dyn.parameter_names)) and theta.shape == (y.shape[1],)
    np.testing.assert_allclose(y @ theta, dyn.inverse_dynamics(q, qd, qdd), atol=1e-9, rtol=0)


@linear
def test_shared_names_mean_the_same_quantity(name: str) -> None:
    dyn = LINEAR[name]
    theta = dict(zip(dyn.parameter_names, dyn.parameters(), strict=True))
    for i in range(6):
        assert theta[f"Im{i + 1}"] == RUBBING.links[i].motor_inertia
        assert theta[f"viscous{i + 1}"] == VISCOUS[i]
        assert theta[f"coulomb{i + 1}"] == COULOMB[i]
    # the friction columns are diag(qd) and diag(sign qd); Im_i's is qdd_i on row i
    q, qd, qdd = np.full(6, 0.4), np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0]), np.arange(1.0, 7.0)
    y = dyn.regressor(q, qd, qdd)
    col = dyn.parameter_names.index
    for i in range(6):
        np.testing.assert_array_equal(y[:, col(f"viscous{i + 1}")], np.eye(6)[i] * qd[i])
        np.testing.assert_array_equal(y[:, col(f"coulomb{i + 1}")], np.eye(6)[i] * np.sign(qd[i]))
        np.testing.assert_allclose(y[:, col(f"Im{i + 1}")], np.eye(6)[i] * qdd[i], atol=1e-15)


@linear
@given(
    q=angles,
    qd=velocities,
    qdd=accelerations,
    scale=st.floats(0.5, 2.0),
    which=st.integers(0, 10_000),
)
def test_with_parameters_round_trip(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, scale: float, which: int
) -> None:
    dyn = LINEAR[name]
    theta = dyn.parameters()
    same = dyn.with_parameters(theta)
    np.testing.assert_allclose(same.parameters(), theta, atol=1e-15, rtol=1e-15)
    np.testing.assert_allclose(
        same.inverse_dynamics(q, qd, qdd), dyn.inverse_dynamics(q, qd, qdd), atol=1e-10
    )
    changed = theta.copy()
    changed[which % len(theta)] *= scale
    other = dyn.with_parameters(changed)
    np.testing.assert_allclose(other.parameters(), changed, atol=1e-15, rtol=1e-14)
    # the new backend's torque is the regressor times the new parameters: linear in theta
    np.testing.assert_allclose(
        other.inverse_dynamics(q, qd, qdd), dyn.regressor(q, qd, qdd) @ changed, atol=1e-9
    )
    np.testing.assert_array_equal(dyn.parameters(), theta)  # the original is unchanged


@names
@given(st.lists(st.tuples(angles, velocities, accelerations), min_size=1, max_size=4))
def test_batch_rows_equal_single_calls(
    name: str, states: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
) -> None:
    dyn = ALL[name]
    q, qd, qdd = (np.array(x) for x in zip(*states, strict=True))
    tau = dyn.inverse_dynamics_batch(q, qd, qdd)
    np.testing.assert_array_equal(tau, [dyn.inverse_dynamics(*s) for s in states])
    np.testing.assert_array_equal(dyn.mass_matrix_batch(q), [dyn.mass_matrix(x) for x in q])
    np.testing.assert_array_equal(dyn.gravity_batch(q), [dyn.gravity(x) for x in q])
    np.testing.assert_array_equal(
        dyn.bias_torques_batch(q, qd), [dyn.bias_torques(a, b) for a, b in zip(q, qd, strict=True)]
    )
    np.testing.assert_allclose(dyn.forward_dynamics_batch(q, qd, tau), qdd, atol=1e-9)
    assert dyn.mass_matrix_batch(q).shape == (len(q), 6, 6)


@given(
    q=st.lists(angles, min_size=1, max_size=5),
    bias=st.lists(st.floats(-0.3, 0.3), min_size=5, max_size=5),
    m=payload_masses,
)
def test_per_arm_constants_equal_each_arm(q: list[np.ndarray], bias: list[float], m: float) -> None:
    base = ExplicitConstants.from_parameters(AKB86.with_payload(m))
    arms = [base.scaled(b) for b in bias[: len(q)]]
    qs = np.array(q)
    qd, qdd = np.cos(qs) * 2.0, np.sin(3.0 * qs) * 5.0
    visc = VISCOUS * np.arange(1, len(q) + 1)[:, None]
    batch = ExplicitDynamics(np.array([c.vector for c in arms]), visc, COULOMB)
    assert batch.arms == len(q)
    singles = [ExplicitDynamics(c, visc[i], COULOMB) for i, c in enumerate(arms)]
    tau = batch.inverse_dynamics_batch(qs, qd, qdd)
    for i, one in enumerate(singles):
        np.testing.assert_allclose(
            tau[i], one.inverse_dynamics(qs[i], qd[i], qdd[i]), atol=1e-12, rtol=0
        )
        np.testing.assert_allclose(
            batch.mass_matrix_batch(qs)[i], one.mass_matrix(qs[i]), atol=1e-12, rtol=0
        )
        np.testing.assert_allclose(batch.gravity_batch(qs)[i], one.gravity(qs[i]), atol=1e-12)
    np.testing.assert_allclose(batch.forward_dynamics_batch(qs, qd, tau), qdd, atol=1e-9)


def test_per_arm_model_refuses_single_calls_and_wrong_row_counts() -> None:
    c = ExplicitConstants.from_parameters(AKB86).vector
    arms = ExplicitDynamics(np.array([c, c, c]))
    with pytest.raises(ValueError, match="holds 3 arms"):
        arms.inverse_dynamics(np.zeros(6), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="3 rows, one per arm"):
        arms.gravity_batch(np.zeros((2, 6)))
    with pytest.raises(ValueError, match="constants must"):
        ExplicitDynamics(np.zeros((2, 5)))
    with pytest.raises(ValueError, match=r"viscous must have shape \(3, 6\)"):
        ExplicitDynamics(np.array([c, c, c]), viscous=np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"coulomb must have shape \(6,\) or \(3, 6\)"):
        ExplicitDynamics(np.array([c, c, c]), coulomb=np.zeros((3, 6, 1)))
    with pytest.raises(ValueError, match=r"viscous must have shape \(6,\)"):
        ExplicitDynamics(c, viscous=np.zeros((3, 6)))


@given(q=angles, qd=velocities, qdd=accelerations, bias=st.floats(-0.5, 0.5))
@example(q=np.zeros(6), qd=np.ones(6), qdd=np.ones(6), bias=0.1)
def test_pinocchio_biased_model_equals_scaled_constants(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, bias: float
) -> None:
    params = AKB86.with_payload(1.15)
    pin_model = PinocchioDynamics(params, inertia_bias=bias)
    explicit = ExplicitDynamics(ExplicitConstants.from_parameters(params).scaled(bias))
    np.testing.assert_allclose(
        pin_model.inverse_dynamics(q, qd, qdd), explicit.inverse_dynamics(q, qd, qdd), atol=1e-12
    )
    np.testing.assert_allclose(pin_model.mass_matrix(q), explicit.mass_matrix(q), atol=1e-12)
    np.testing.assert_allclose(
        pin_model.gravity(q), PinocchioDynamics(params).gravity(q), atol=1e-12
    )


def test_bias_refused_where_it_has_no_meaning() -> None:
    with pytest.raises(ValueError, match=r"inertia_bias must be > -1"):
        PinocchioDynamics(AKB86, inertia_bias=-1.0)
    with pytest.raises(ValueError, match=r"not to a pin\.Model"):
        PinocchioDynamics(PinocchioDynamics().model, inertia_bias=0.1)
    with pytest.raises(TypeError, match="source must be an ArmParameters"):
        PinocchioDynamics("AKB86")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="pass neither"):
        PinocchioDynamics(AKB86, viscous=np.zeros(6))


def test_from_urdf_goes_through_init() -> None:
    from puma_pin.dynamics.pinocchio_backend import example_robot_urdf

    ur5 = PinocchioDynamics.from_urdf(example_robot_urdf(), viscous=np.full(6, 0.2))
    assert ur5.params is None and ur5.n == 6 and ur5.unchecked.n == 6
    assert ur5.unchecked.has_friction and len(ur5.parameter_names) == 78
    np.testing.assert_array_equal(ur5.friction(np.ones(6)), np.full(6, 0.2))


@names
def test_unchecked_kernel_equals_checked(name: str) -> None:
    dyn = ALL[name]
    q, qd, tau = np.full(6, 0.3), np.linspace(-1.0, 1.0, 6), np.linspace(-5.0, 5.0, 6)
    k = dyn.unchecked
    np.testing.assert_array_equal(k.forward_dynamics(q, qd, tau), dyn.forward_dynamics(q, qd, tau))
    np.testing.assert_array_equal(k.inverse_dynamics(q, qd, tau), dyn.inverse_dynamics(q, qd, tau))
    np.testing.assert_array_equal(k.mass_matrix(q), dyn.mass_matrix(q))
    np.testing.assert_array_equal(k.bias_torques(q, qd), dyn.bias_torques(q, qd))
    np.testing.assert_array_equal(k.gravity(q), dyn.gravity(q))


@names
@pytest.mark.filterwarnings("ignore:overflow encountered", "ignore:invalid value encountered")
def test_absurd_state_raises_instead_of_nan(name: str) -> None:
    dyn = ALL[name]
    with pytest.raises(NonFiniteResult, match="forward_dynamics is not finite"):
        dyn.forward_dynamics(np.zeros(6), np.full(6, 1e160), np.zeros(6))


def test_non_positive_definite_model_raises() -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    broken = ExplicitDynamics(c.replace(Im2=-100.0))
    with pytest.raises(SingularMassMatrix, match="not positive definite"):
        broken.forward_dynamics(np.zeros(6), np.zeros(6), np.zeros(6))


@pytest.mark.filterwarnings("ignore:overflow encountered")  # the sum of 1e308s, on purpose
def test_fast_path_and_slow_path_agree_on_what_is_finite() -> None:
    from puma_pin._checks import check_batch, check_vector

    huge = np.full(6, 1e308)  # finite, but its sum overflows: the full check must accept it
    assert check_vector("q", huge, 6) is huge
    assert check_batch("q", huge[None, :], 6).shape == (1, 6)
    for bad in (np.nan, np.inf, -np.inf):
        x = np.zeros(6)
        x[3] = bad
        with pytest.raises(ValueError, match="q must be finite"):
            check_vector("q", x, 6)
        with pytest.raises(ValueError, match=r"first non-finite entry at \[0, 3\]"):
            check_batch("q", x[None, :], 6)


def test_massless_link_with_a_first_moment_is_refused() -> None:
    dyn = PinocchioDynamics()
    theta = dyn.parameters()
    theta[dyn.parameter_names.index("MX1")] = 0.1  # link 1 has m = 0 in AKB86
    with pytest.raises(ValueError, match="link 1 has zero mass but a first moment"):
        dyn.with_parameters(theta)


def test_batch_with_a_non_positive_definite_mass_matrix_raises() -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    arms = ExplicitDynamics(np.array([c.vector, c.replace(Im3=-50.0).vector]))
    with pytest.raises(SingularMassMatrix, match="batch is not positive definite"):
        arms.forward_dynamics_batch(np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((2, 6)))


@linear
@given(
    q=angles,
    qd=velocities,
    qdd=accelerations,
    picks=st.lists(st.integers(0, 10_000), min_size=1, max_size=6),
)
def test_regressor_columns_equal_the_regressor_s(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, picks: list[int]
) -> None:
    dyn = LINEAR[name]
    names = [dyn.parameter_names[p % len(dyn.parameter_names)] for p in picks]
    names += ["Im2", "viscous3", "coulomb5"]  # the written-down columns, always
    names += ["viscous1", "coulomb6", dyn.parameter_names[0]]  # the first and last of each kind
    idx = [dyn.parameter_names.index(n) for n in names]
    np.testing.assert_allclose(
        dyn.regressor_columns(q, qd, qdd, names), dyn.regressor(q, qd, qdd)[:, idx], atol=1e-12
    )
    with pytest.raises(ValueError, match="names"):
        dyn.regressor_columns(q, qd, qdd, ["nope"])


# ---- the interface's defaults on a problem with a known solution ------------------------------
class Pendulum(KernelBase):
    """One point mass m on a massless rod of length l: M = m l^2 + Im, g = m g0 l cos q.

    It implements only ``inverse_dynamics`` and ``mass_matrix``; everything else is the
    interface's default, checked here against the closed form.
    """

    n = 1

    def __init__(self, viscous: float = 0.0, coulomb: float = 0.0) -> None:
        self.m, self.l, self.g0, self.im = 2.0, 0.5, 9.81, 0.3
        self._set_friction(np.array([viscous]), np.array([coulomb]))

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        m, l_ = self.m, self.l
        rigid = (m * l_**2 + self.im) * qdd + m * self.g0 * l_ * np.cos(q)
        out: np.ndarray = rigid + self.friction(qd)
        return out

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return np.array([[self.m * self.l**2 + self.im]])


class CheckedPendulum(CheckedDynamics):
    name = "pendulum"

    def __init__(self, viscous: float = 0.0, coulomb: float = 0.0) -> None:
        self.n = 1
        self.unchecked = Pendulum(viscous, coulomb)


def test_kernel_defaults_on_a_pendulum() -> None:
    dyn = CheckedPendulum(viscous=0.2, coulomb=0.7)
    q, qd, tau = np.array([0.4]), np.array([-1.5]), np.array([3.0])
    hold = 2.0 * 9.81 * 0.5 * np.cos(0.4)
    friction = 0.2 * -1.5 - 0.7
    np.testing.assert_allclose(dyn.gravity(q), [hold], rtol=1e-15)
    np.testing.assert_allclose(dyn.friction(qd), [friction], rtol=1e-15)
    np.testing.assert_allclose(dyn.bias_torques(q, qd), [hold + friction], rtol=1e-15)
    np.testing.assert_allclose(
        dyn.forward_dynamics(q, qd, tau), [(3.0 - hold - friction) / 0.8], rtol=1e-14
    )
    qs, qds, taus = np.array([[0.4], [-1.0]]), np.array([[-1.5], [2.0]]), np.array([[3.0], [0.0]])
    np.testing.assert_array_equal(dyn.gravity_batch(qs), [dyn.gravity(x) for x in qs])
    np.testing.assert_array_equal(dyn.mass_matrix_batch(qs), [[[0.8]], [[0.8]]])
    np.testing.assert_array_equal(
        dyn.bias_torques_batch(qs, qds),
        [dyn.bias_torques(a, b) for a, b in zip(qs, qds, strict=True)],
    )
    np.testing.assert_array_equal(
        dyn.inverse_dynamics_batch(qs, qds, taus),
        [dyn.inverse_dynamics(a, b, c) for a, b, c in zip(qs, qds, taus, strict=True)],
    )
    np.testing.assert_allclose(
        dyn.forward_dynamics_batch(qs, qds, dyn.inverse_dynamics_batch(qs, qds, taus)), taus
    )
    assert repr(dyn) == "<CheckedPendulum 'pendulum', 1 joints>"
    assert not CheckedPendulum().unchecked.has_friction
    assert CheckedPendulum(coulomb=0.1).unchecked.has_friction
    assert CheckedPendulum(viscous=0.1).unchecked.has_friction
    np.testing.assert_array_equal(CheckedPendulum().friction([5.0]), [0.0])


def test_kinetic_energy_and_coupling_by_hand() -> None:
    from puma_pin.dynamics.interface import coupling_coefficients, kinetic_energy

    dyn = CheckedPendulum()
    assert kinetic_energy(dyn, [0.3], [2.0]) == pytest.approx(0.5 * 0.8 * 4.0, rel=1e-15)
    m = np.array([[4.0, -1.0, 0.5], [-1.0, 9.0, 3.0], [0.5, 3.0, 1.0]])
    k = coupling_coefficients(m)
    np.testing.assert_allclose(k[0, 1], 1.0 / 6.0, rtol=1e-15)  # |-1| / sqrt(4 * 9)
    np.testing.assert_allclose(k[1, 2], 1.0, rtol=1e-15)  # 3 / sqrt(9 * 1)
    np.testing.assert_allclose(np.diag(k), 1.0, rtol=1e-15)
    with pytest.raises(ValueError, match=r"^qd must"):
        kinetic_energy(PLAIN_PIN, np.zeros(6), np.zeros(5))


def test_friction_torque_reaches_every_branch() -> None:
    from puma_pin.dynamics.interface import friction_torque

    v, c = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(
        friction_torque(v, c, np.array([2.0, 0.0, -4.0])), [0.2 + 1.0, 0.0, -1.2 - 3.0]
    )
    batch = friction_torque(v, c, np.array([[1.0, -1.0, 0.0], [0.0, 0.0, 2.0]]))
    np.testing.assert_allclose(batch, [[1.1, -2.2, 0.0], [0.0, 0.0, 3.6]])


def test_solve_spd_and_its_error() -> None:
    from puma_pin.dynamics.interface import solve_spd

    m = np.array([[4.0, 2.0], [2.0, 3.0]])
    np.testing.assert_allclose(solve_spd(m, np.array([2.0, 1.0])), [0.5, 0.0], atol=1e-15)
    with pytest.raises(SingularMassMatrix, match=r"^mass matrix is not positive definite"):
        solve_spd(np.array([[1.0, 2.0], [2.0, 1.0]]), np.zeros(2))


def test_non_finite_batch_result_raises() -> None:
    with pytest.raises(NonFiniteResult, match=r"^forward_dynamics_batch is not finite"):
        ALL["explicit"].forward_dynamics_batch(
            np.zeros((2, 6)), np.full((2, 6), 1e160), np.zeros((2, 6))
        )
    # a finite result whose sum overflows is returned, not refused
    from puma_pin.dynamics.interface import finite_result

    huge = np.array([1e308, 1e308])
    assert finite_result("x", huge) is huge
    assert finite_result("x", huge[None, :]) is not None
    big = np.full((10, 10), 1e308)  # the large-array path (one NumPy sum) alike
    assert finite_result("x", big) is big
    big[3, 4] = np.inf
    with pytest.raises(NonFiniteResult, match=r"^x is not finite .*entry \[3, 4\] is inf"):
        finite_result("x", big)


# Every public method on every backend (and the explicit model on both kernels): finite input
# that overflows inside the physics is refused by name, never returned as NaN or inf.
STICKY = RUBBING.with_friction(10 * VISCOUS, COULOMB)  # viscous > 1: 1e308 rad/s overflows it
OVERFLOWING = {
    **{name: make(name, STICKY) for name in BACKENDS},
    "explicit-numpy": ExplicitDynamics.from_parameters(STICKY, compiled=False),
}
HUGE = np.full(6, 1e200)  # qd, qdd or tau: finite, but qd * qd is inf
Z6 = np.zeros(6)
METHODS = {
    "inverse_dynamics": lambda d: d.inverse_dynamics(Z6, HUGE, Z6),
    "inverse_dynamics f_ext": lambda d: d.inverse_dynamics(Z6, HUGE, Z6, f_ext=np.ones(6)),
    "bias_torques": lambda d: d.bias_torques(Z6, HUGE),
    "friction": lambda d: d.friction(np.full(6, 1e308)),  # viscous * qd + coulomb overflows
    "forward_dynamics": lambda d: d.forward_dynamics(Z6, HUGE, Z6),
    "inverse_dynamics_batch": lambda d: d.inverse_dynamics_batch(
        np.zeros((2, 6)), np.stack([Z6, HUGE]), np.zeros((2, 6))
    ),
    "bias_torques_batch": lambda d: d.bias_torques_batch(np.zeros((2, 6)), np.stack([Z6, HUGE])),
    "forward_dynamics_batch": lambda d: d.forward_dynamics_batch(
        np.zeros((2, 6)), np.stack([Z6, HUGE]), np.zeros((2, 6))
    ),
    "regressor": lambda d: d.regressor(Z6, HUGE, Z6),
    "coriolis_matrix": lambda d: d.coriolis_matrix(Z6, np.full(6, 1e308)),
}


F_EXT = ("pinocchio", "newton_euler", "newton_euler_wo3")
OVERFLOW_CASES = [
    (backend, method)
    for backend, dyn in sorted(OVERFLOWING.items())
    for method in sorted(METHODS)
    if hasattr(dyn, method.split()[0]) and (backend in F_EXT or not method.endswith("f_ext"))
]


def test_overflow_cases_cover_every_method_and_backend() -> None:
    assert {b for b, _ in OVERFLOW_CASES} == set(OVERFLOWING)
    assert {m for _, m in OVERFLOW_CASES} == set(METHODS)


@pytest.mark.parametrize(("backend", "method"), OVERFLOW_CASES)
def test_overflow_raises_non_finite_result_naming_the_method(backend: str, method: str) -> None:
    name = method.split()[0]
    with pytest.raises(NonFiniteResult, match=rf"^{name} is not finite"):
        METHODS[method](OVERFLOWING[backend])


@pytest.mark.parametrize("backend", sorted(OVERFLOWING))
def test_absurd_parameters_overflow_in_every_method(backend: str) -> None:
    # gravity and the mass matrix depend on the parameters alone: a link of 1e300 kg at 1e10 m
    # (finite, as the Link accepts it) overflows them
    heavy = replace(RUBBING.links[-1], mass=1e300, com=(0.0, 0.0, 1e10))
    params = RUBBING.with_links((*RUBBING.links[:-1], heavy), "absurd")
    q = np.full(6, 0.3)
    if backend.startswith("explicit"):  # refuses such parameters (test_explicit); its own
        # constants can still be finite and overflow when summed
        with pytest.raises(ValueError, match=r"^params: the explicit model's constants"):
            make("explicit", params)
        dyn: Any = ExplicitDynamics(
            np.full(33, 1e308), compiled=None if backend == "explicit" else False
        )
    else:
        dyn = make(backend, params)
    for call, name in (
        (lambda: dyn.gravity(q), "gravity"),
        (lambda: dyn.mass_matrix(q), "mass_matrix"),
        (lambda: dyn.gravity_batch(np.stack([q, q])), "gravity_batch"),
        (lambda: dyn.mass_matrix_batch(np.stack([q, q])), "mass_matrix_batch"),
    ):
        with pytest.raises(NonFiniteResult, match=rf"^{name}"):
            call()


def test_regressor_columns_and_explicit_matrices_refuse_overflow() -> None:
    for name in ("pinocchio", "explicit"):
        with pytest.raises(NonFiniteResult, match=r"^regressor_columns is not finite"):
            dyn = OVERFLOWING[name]
            dyn.regressor_columns(Z6, HUGE, HUGE, list(dyn.parameter_names))
        # the columns asked for are checked, not the whole regressor: Im1's column is finite
        cols = OVERFLOWING[name].regressor_columns(Z6, HUGE, Z6, ["Im1"])
        np.testing.assert_array_equal(cols, np.zeros((6, 1)))
    explicit = OVERFLOWING["explicit"]
    heavy = ExplicitDynamics(np.full(33, 1e308))
    with pytest.raises(NonFiniteResult, match=r"^matrices \(A\) is not finite"):
        (heavy.with_parameters(np.full(45, 1e308)).matrices(Z6 + 0.3))
    assert all(np.all(np.isfinite(m)) for m in explicit.matrices(Z6))


PLAIN_PIN = make("pinocchio")


@names
def test_every_method_names_its_bad_argument(name: str) -> None:
    dyn = ALL[name]
    z, bad = np.zeros(6), np.zeros(5)
    calls = {
        "q": [lambda: dyn.mass_matrix(bad), lambda: dyn.gravity(bad),
              lambda: dyn.bias_torques(bad, z)],
        "qd": [lambda: dyn.friction(bad), lambda: dyn.bias_torques(z, bad),
               lambda: dyn.forward_dynamics(z, bad, z)],
    }  # fmt: skip
    for arg, fs in calls.items():
        for f in fs:
            with pytest.raises(ValueError, match=rf"^{arg} must"):
                f()
    zb, badb = np.zeros((2, 6)), np.zeros((3, 6))
    with pytest.raises(ValueError, match=r"^qd must"):
        dyn.bias_torques_batch(zb, badb)
    with pytest.raises(ValueError, match=r"^tau must"):
        dyn.forward_dynamics_batch(zb, zb, badb)
    with pytest.raises(ValueError, match=r"^qdd must"):
        dyn.inverse_dynamics_batch(zb, zb, badb)
    with pytest.raises(ValueError, match=r"^q must"):
        dyn.gravity_batch(np.zeros((2, 5)))


@linear
def test_linear_backends_name_their_bad_arguments(name: str) -> None:
    dyn = LINEAR[name]
    z, bad = np.zeros(6), np.zeros(5)
    for i, arg in enumerate(("q", "qd", "qdd")):
        args = [z, z, z]
        args[i] = bad
        with pytest.raises(ValueError, match=rf"^{arg} must"):
            dyn.regressor(*args)
    with pytest.raises(ValueError, match=r"^theta must"):
        dyn.with_parameters(np.zeros(3))


def test_pinocchio_extras_name_their_bad_arguments() -> None:
    dyn = ALL["pinocchio"]
    z, bad = np.zeros(6), np.zeros(5)
    with pytest.raises(ValueError, match=r"^q must"):
        dyn.coriolis_matrix(bad, z)
    with pytest.raises(ValueError, match=r"^qd must"):
        dyn.coriolis_matrix(z, bad)
    with pytest.raises(ValueError, match=r"^f_ext must"):
        dyn.inverse_dynamics(z, z, z, f_ext=bad)
    ne = ALL["newton_euler"]
    with pytest.raises(ValueError, match=r"^f_ext must"):
        ne.inverse_dynamics(z, z, z, f_ext=bad)
    with pytest.raises(ValueError, match=r"^qdd must"):
        ne.inverse_dynamics(z, z, bad, f_ext=z)
    with pytest.raises(ValueError, match=r"^qdd must"):
        dyn.inverse_dynamics(z, z, bad, f_ext=z)


@pytest.mark.parametrize("name", ["pinocchio", "newton_euler"])
def test_zero_wrench_keeps_armature_and_friction(name: str) -> None:
    # the f_ext path adds the motor inertias and the friction like the plain path
    dyn = ALL[name]
    q, qd, qdd = np.full(6, 0.3), np.array([1.0, -2.0, 0.5, -0.1, 3.0, -1.5]), np.arange(6.0)
    np.testing.assert_allclose(
        dyn.inverse_dynamics(q, qd, qdd, f_ext=np.zeros(6)),
        dyn.inverse_dynamics(q, qd, qdd),
        atol=1e-12,
    )


# --- Interface properties every backend must satisfy (SPEC section 5), on Hypothesis states.


PLAIN = {name: make(AKB86) for name, make in BACKENDS.items()}
RUBBING_BACKENDS = {
    name: make(AKB86.with_thesis_friction().with_payload(1.15)) for name, make in BACKENDS.items()
}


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
    for dyn in (PLAIN[name], RUBBING_BACKENDS[name]):
        tau = dyn.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(dyn.forward_dynamics(q, qd, tau), qdd, atol=1e-9)


@names
@given(q=angles, qd=velocities, qdd=accelerations)
def test_derived_quantities_agree(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    for dyn in (PLAIN[name], RUBBING_BACKENDS[name]):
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
