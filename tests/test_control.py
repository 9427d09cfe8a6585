"""Controllers: shared properties over the registry, each law against its equation, bad settings."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import angles, velocities
from puma_pin import (
    AKB86,
    CONTROLLERS,
    PD,
    PID,
    Adaptation,
    ComputedTorque,
    ControllerState,
    CraigAdaptive,
    ExplicitConstants,
    ExplicitDynamics,
    Feedforward,
    Gains,
    ModelTerms,
    PinocchioDynamics,
    Reference,
    Sensed,
    make_controller,
)
from puma_pin.control.computed_torque import reduce_mass

VISCOUS = np.array([0.31, 0.47, 0.11, 0.023, 0.017, 0.052])
COULOMB = np.array([0.9, 1.7, 0.6, 0.13, 0.21, 0.08])
RUBBING = AKB86.with_payload(1.15).with_friction(VISCOUS, COULOMB)
MODEL = PinocchioDynamics(RUBBING)
GAINS = Gains([100.0, 90.0, 80.0, 70.0, 60.0, 50.0], [20.0, 19.0, 18.0, 17.0, 16.0, 15.0], 3.0)
ZERO = np.zeros(6)


def _at(q: np.ndarray, qd: np.ndarray = ZERO, qdd: np.ndarray = ZERO) -> Sensed:
    return Sensed(q, qd, qdd)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@given(q=angles)
def test_zero_error_at_rest_gives_the_holding_torque(name: str, q: np.ndarray) -> None:
    ctrl = make_controller(name, MODEL, GAINS)
    assert ctrl.name == name
    tau = ctrl.update(0.0, _at(q), Reference(q, ZERO, ZERO))
    np.testing.assert_allclose(tau, MODEL.gravity(q), atol=1e-9)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_reset_restores_the_initial_state_and_snapshots_round_trip(name: str) -> None:
    ctrl = make_controller(name, MODEL, GAINS)
    start = ctrl.snapshot()
    q = np.full(6, 0.2)
    first = ctrl.update(
        0.0, _at(q, np.full(6, 0.1), np.full(6, 2.0)), Reference(q + 0.05, ZERO, ZERO)
    )
    for k in range(1, 5):  # errors that drive integrals and estimates
        ctrl.update(
            k * 0.005, _at(q, np.full(6, 0.1), np.full(6, 2.0)), Reference(q + 0.05, ZERO, ZERO)
        )
    moved = ctrl.snapshot()
    ctrl.reset()
    assert {k: v.tolist() for k, v in ctrl.snapshot().values.items()} == {
        k: v.tolist() for k, v in start.values.items()
    }
    again = ctrl.update(
        0.0, _at(q, np.full(6, 0.1), np.full(6, 2.0)), Reference(q + 0.05, ZERO, ZERO)
    )
    np.testing.assert_array_equal(again, first)
    ctrl.restore(moved)
    assert {k: v.tolist() for k, v in ctrl.snapshot().values.items()} == {
        k: v.tolist() for k, v in moved.values.items()
    }
    with pytest.raises(ValueError, match="does not belong"):
        ctrl.restore(ControllerState({"nope": np.zeros(2)}))


@given(q=angles, qd=velocities, e=velocities, ed=velocities)
def test_computed_torque_full_is_inverse_dynamics_at_the_command(
    q: np.ndarray, qd: np.ndarray, e: np.ndarray, ed: np.ndarray
) -> None:
    qdd_d = np.linspace(-2.0, 2.0, 6)
    ref = Reference(q + 0.01 * e, qd + 0.1 * ed, qdd_d)
    cmd = qdd_d + GAINS.kv * (ref.qd - qd) + GAINS.kp * (ref.q - q)
    tau = ComputedTorque(MODEL, GAINS).update(0.0, _at(q, qd), ref)
    np.testing.assert_allclose(tau, MODEL.inverse_dynamics(q, qd, cmd), atol=1e-9)


@pytest.mark.parametrize("mass", ["full", "diagonal", "block"])
@pytest.mark.parametrize("coriolis", [True, False])
@pytest.mark.parametrize("gravity", [True, False])
@pytest.mark.parametrize("friction", [True, False])
def test_reduced_models_compose_from_parts(
    mass: str, coriolis: bool, gravity: bool, friction: bool
) -> None:
    q, qd = np.linspace(-1.0, 1.2, 6), np.linspace(0.8, -1.5, 6)
    ref = Reference(q + 0.02, qd - 0.1, np.linspace(1.0, -1.0, 6))
    terms = ModelTerms(mass, coriolis, gravity, friction)
    tau = ComputedTorque(MODEL, GAINS, terms=terms).update(0.0, _at(q, qd), ref)
    cmd = ref.qdd + GAINS.kv * (ref.qd - qd) + GAINS.kp * (ref.q - q)
    g, f = MODEL.gravity(q), MODEL.friction(qd)
    c = MODEL.bias_torques(q, qd) - g - f
    want = reduce_mass(MODEL.mass_matrix(q), mass) @ cmd + coriolis * c + gravity * g + friction * f
    np.testing.assert_allclose(tau, want, atol=1e-9)
    assert terms.is_full == (mass == "full" and coriolis and gravity and friction)


def test_mass_reductions() -> None:
    m = np.arange(36.0).reshape(6, 6)
    np.testing.assert_array_equal(reduce_mass(m, "diagonal"), np.diag(np.diag(m)))
    b = reduce_mass(m, "block")
    np.testing.assert_array_equal(b[:3, :3], m[:3, :3])
    np.testing.assert_array_equal(b[3:, 3:], m[3:, 3:])
    assert not b[:3, 3:].any() and not b[3:, :3].any()


def test_command_accelerations() -> None:
    q, qd = np.full(6, 0.3), np.full(6, -0.4)
    ref = Reference(np.full(6, 0.5), np.full(6, 0.6), np.full(6, 7.0))
    e, ed = ref.q - q, ref.qd - qd
    g = GAINS
    expect = {
        "pd": ref.qdd + g.kv * ed + g.kp * e,
        "position": g.kp * e - g.kv * qd,
        "velocity": g.kp * e + g.kv * ed,
    }
    for command, want in expect.items():
        ct = ComputedTorque(MODEL, g, command=command)
        np.testing.assert_allclose(ct.command_acceleration(_at(q, qd), ref), want, rtol=1e-15)
    pid = ComputedTorque(MODEL, g, command="pid", period=0.01)
    first = pid.command_acceleration(_at(q, qd), ref)
    second = pid.command_acceleration(_at(q, qd), ref)
    np.testing.assert_allclose(first, expect["pd"] + g.ki * e * 0.01, rtol=1e-14)
    np.testing.assert_allclose(second, expect["pd"] + g.ki * e * 0.02, rtol=1e-14)
    pid.begin_trial()  # the integral is transient
    np.testing.assert_allclose(pid.command_acceleration(_at(q, qd), ref), first, rtol=1e-15)


def test_pd_pid_feedforward_laws() -> None:
    q, qd = np.full(6, 0.3), np.full(6, -0.4)
    ref = Reference(np.full(6, 0.5), np.full(6, 0.6), np.full(6, 7.0))
    e, ed = ref.q - q, ref.qd - qd
    servo = GAINS.kp * e + GAINS.kv * ed
    np.testing.assert_allclose(PD(GAINS).update(0.0, _at(q, qd), ref), servo, rtol=1e-15)
    np.testing.assert_allclose(
        PD(GAINS, MODEL).update(0.0, _at(q, qd), ref), servo + MODEL.gravity(q), rtol=1e-12
    )
    np.testing.assert_allclose(
        Feedforward(MODEL, GAINS).update(0.0, _at(q, qd), ref),
        MODEL.inverse_dynamics(ref.q, ref.qd, ref.qdd) + servo,
        rtol=1e-12,
    )
    pid = PID(GAINS, integral_limit=1.0, period=0.1)
    np.testing.assert_allclose(pid.update(0.0, _at(q, qd), ref), servo + GAINS.ki * e * 0.1)
    for k in range(100):  # a long error: the integral term saturates at the limit
        tau = pid.update(0.1 * k, _at(q, qd), ref)
    np.testing.assert_allclose(tau, servo + 1.0, rtol=1e-12)
    np.testing.assert_allclose(GAINS.ki * pid.snapshot()["integral"], np.ones(6), rtol=1e-12)


def _im(model: ExplicitDynamics | PinocchioDynamics) -> np.ndarray:
    return model.parameters()[[model.parameter_names.index(f"Im{i}") for i in (1, 2, 3)]]


@pytest.mark.parametrize("backend", ["explicit", "pinocchio"])
def test_adaptive_update_is_equation_6_1(backend: str) -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    model = (
        ExplicitDynamics(c.replace(Im1=1.254, Im2=5.181, Im3=0.9097))
        if backend == "explicit"
        else PinocchioDynamics(AKB86).with_parameters(_bumped_pinocchio())
    )
    gamma = np.array([2.0, 1.5, 0.2])
    a = Adaptation(("Im1", "Im2", "Im3"), gamma, [1.0, 4.0, 0.7], [1.4, 5.5, 1.0], psi=8.0)
    ctrl = CraigAdaptive(model, Gains.thesis(), a, period=0.005)
    np.testing.assert_allclose(ctrl.record(), [1.254, 5.181, 0.9097], rtol=1e-12)
    q, qd, qdd = np.full(6, 0.3), np.full(6, 0.5), np.array([3.0, -2.0, 4.0, 1.0, 1.0, 1.0])
    ref = Reference(q + 0.01, qd + 0.02, np.ones(6))
    tau = ctrl.update(0.0, _at(q, qd, qdd), ref)
    e, ed = ref.q - q, ref.qd - qd
    np.testing.assert_allclose(  # (5.20) on the estimates before the update
        tau, model.inverse_dynamics(q, qd, ref.qdd + 20.0 * ed + 100.0 * e), atol=1e-9
    )
    w = np.zeros((6, 3))
    w[[0, 1, 2], [0, 1, 2]] = qdd[:3]  # the thesis's W = diag(qdd1, qdd2, qdd3)
    x = np.linalg.solve(model.mass_matrix(q), ed + 8.0 * e)
    want = np.clip([1.254, 5.181, 0.9097] + 0.005 * gamma * (w.T @ x), a.lower, a.upper)
    np.testing.assert_allclose(ctrl.record(), want, rtol=1e-12)
    np.testing.assert_allclose(_im(ctrl.model), want, rtol=1e-12)  # the model follows


def _bumped_pinocchio() -> np.ndarray:
    dyn = PinocchioDynamics(AKB86)
    theta = dyn.parameters()
    for name, v in zip(("Im1", "Im2", "Im3"), (1.254, 5.181, 0.9097), strict=True):
        theta[dyn.parameter_names.index(name)] = v
    return theta


def test_adaptive_projection_clips_to_the_bounds() -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    model = ExplicitDynamics(c)
    a = Adaptation(("Im1", "Im2", "Im3"), [1e6, 1e6, 1e6], [1.13, 4.7, 0.8], [1.15, 4.72, 0.83])
    ctrl = CraigAdaptive(model, Gains.thesis(), a)
    q = np.full(6, 0.3)
    ctrl.update(0.0, _at(q, ZERO, np.full(6, 5.0)), Reference(q + 0.1, ZERO, ZERO))
    np.testing.assert_array_equal(ctrl.record(), a.upper)  # pushed up, held at the upper bound
    ctrl.update(0.0, _at(q, ZERO, np.full(6, 5.0)), Reference(q - 0.1, ZERO, ZERO))
    np.testing.assert_array_equal(ctrl.record(), a.lower)


def test_adaptive_differenced_acceleration() -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    a = Adaptation(("Im2",), [10.0], [4.0], [5.5], acceleration="differenced")
    ctrl = CraigAdaptive(ExplicitDynamics(c), Gains.thesis(), a, period=0.01)
    q = np.full(6, 0.3)
    ref = Reference(q + 0.05, ZERO, ZERO)
    ctrl.update(0.0, _at(q, ZERO, np.full(6, 99.0)), ref)  # first: no previous velocity, W = 0
    assert ctrl.record()[0] == c["Im2"]
    ctrl.update(0.01, _at(q, np.full(6, 0.02), np.full(6, 99.0)), ref)  # qdd = 0.02 / 0.01 = 2
    x = np.linalg.solve(ExplicitDynamics(c).mass_matrix(q), -np.full(6, 0.02) + 8.0 * 0.05)
    np.testing.assert_allclose(ctrl.record(), c["Im2"] + 0.01 * 10.0 * 2.0 * x[1], rtol=1e-12)


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (lambda: Gains(-1.0, 20.0), ValueError, "kp must be > 0"),
        (lambda: Gains(100.0, np.nan), ValueError, "kv must be finite"),
        (lambda: Gains(100.0, 20.0, -0.1), ValueError, "ki must be >= 0"),
        (lambda: Gains(100.0, [20.0, 20.0]), ValueError, r"kv must have shape \(6,\)"),
        (lambda: Gains(True, 20.0), TypeError, "kp must be a real number"),
        (lambda: PID(Gains(100.0, 20.0)), ValueError, "ki must be > 0"),
        (lambda: PID(GAINS, integral_limit=0.0), ValueError, "integral_limit must be > 0"),
        (lambda: PD(GAINS, period=0.0), ValueError, "period must be > 0"),
        (lambda: PD("gains"), TypeError, "gains must be Gains"),  # type: ignore[arg-type]
        (lambda: ComputedTorque(MODEL, GAINS, command="nope"), ValueError, "command must be"),
        (
            lambda: ComputedTorque(MODEL, Gains(1.0, 1.0), command="pid"),
            ValueError,
            "needs gains.ki",
        ),
        (lambda: ModelTerms(mass="half"), ValueError, "ModelTerms.mass must be"),
        (lambda: ModelTerms(coriolis=1), TypeError, "ModelTerms.coriolis must be a bool"),  # type: ignore[arg-type]
        (lambda: Adaptation((), [], [], []), ValueError, "non-empty"),
        (lambda: Adaptation(("Im1", "Im1"), [1, 1], [0, 0], [2, 2]), ValueError, "repeat"),
        (lambda: Adaptation(("Im1",), [-1.0], [0.0], [2.0]), ValueError, "gamma must be >= 0"),
        (lambda: Adaptation(("Im1",), [1.0], [2.0], [1.0]), ValueError, "lower must be <= upper"),
        (
            lambda: Adaptation(("Im1",), [1.0], [0.0], [2.0], acceleration="x"),
            ValueError,
            "acceleration",
        ),
        (
            lambda: _adaptive(Adaptation(("Im9",), [1.0], [0.0], [2.0])),
            ValueError,
            "not parameters",
        ),
        (
            lambda: _adaptive(Adaptation(("Im1",), [1.0], [1.2], [2.0])),
            ValueError,
            "initial estimates",
        ),
        (
            lambda: _adaptive(Adaptation(("Im1",), [1.0], [0.0], [2.0], psi=20.0)),
            ValueError,
            "psi < kv",
        ),
        (
            lambda: _adaptive(Adaptation(("Im1",), [1.0], [0.0], [2.0], psi=0.0)),
            ValueError,
            "0 < psi",
        ),
        (lambda: CraigAdaptive(object(), Gains.thesis(), None), TypeError, "LinearInParameters"),  # type: ignore[arg-type]
        (lambda: make_controller("nope", MODEL), ValueError, "controller must be one of"),
    ],
)
def test_bad_settings_are_refused(build: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()  # type: ignore[operator]


def _adaptive(a: Adaptation) -> CraigAdaptive:
    return CraigAdaptive(ExplicitDynamics.from_parameters(AKB86), Gains.thesis(), a)


@given(scale=st.floats(0.5, 2.0))
def test_gains_scalars_broadcast_and_compare(scale: float) -> None:
    g = Gains(100.0 * scale, 20.0)
    assert g == Gains(np.full(6, 100.0 * scale), np.full(6, 20.0))
    assert g != Gains(100.0 * scale + 1.0, 20.0)
    assert hash(g) == hash(Gains(np.full(6, 100.0 * scale), 20.0))
