"""Controllers: shared properties over the registry, each law against its equation, bad settings.

The controllers' shared plumbing and the model-free and feedforward laws, each term checked
on its own: per-joint gains that differ from joint to joint, errors and error rates that differ
(so a swap of e and ed, kp and kv, or q and q_d shows), each refused setting, and the state
plumbing (what begin_trial, reset, snapshot and restore keep or clear).

Gains or an adaptation of the wrong type are refused by name, before any of their attributes
is read (found by the controller mutation tests, issue 14).

Adaptation's parameter names against its per-parameter settings (found by Hypothesis in
tests/test_bad_input.py: a mismatch was named by gamma alone, and an empty name was accepted).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from arms import RUBBING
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
    SlotineLi,
    make_controller,
)
from puma_pin.control.base import check_period, positive_vector
from puma_pin.control.computed_torque import reduce_mass
from strategies import angles, velocities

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


# --- The controllers' shared plumbing and the model-free and feedforward laws, each term checked
# on its own: per-joint gains that differ from joint to joint, errors and error rates that differ
# (so a swap of e and ed, kp and kv, or q and q_d shows), each refused setting, and the state
# plumbing (what begin_trial, reset, snapshot and restore keep or clear).


FRICTION_MODEL = PinocchioDynamics(
    AKB86.with_friction([0.3, 0.4, 0.1, 0.02, 0.01, 0.05], [0.9, 1.7, 0.6, 0.13, 0.21, 0.08])
)
KP = np.array([100.0, 90.0, 80.0, 70.0, 60.0, 50.0])
KV = np.array([20.0, 19.0, 18.0, 17.0, 16.0, 15.0])
KI = np.array([3.0, 0.0, 5.0, 7.0, 11.0, 13.0])
PER_JOINT_GAINS = Gains(KP, KV, KI)
SENSED = Sensed(
    np.array([0.1, -0.2, 0.3, 0.05, -0.4, 0.6]),
    np.array([0.7, 0.2, -0.5, 0.9, 0.1, -0.3]),
    np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06]),
)
REF = Reference(
    np.array([0.25, -0.1, 0.1, 0.3, -0.2, 0.4]),
    np.array([0.2, -0.6, 0.4, 0.1, 0.8, 0.5]),
    np.array([1.1, -0.7, 0.3, 2.0, -1.4, 0.9]),
)
E, ED = REF.q - SENSED.q, REF.qd - SENSED.qd


def test_positive_vector_scalar_array_and_bounds() -> None:
    np.testing.assert_array_equal(positive_vector("x", 2.5, 4), [2.5] * 4)
    given = np.array([1.0, 2.0, 3.0])
    out = positive_vector("x", given, 3)
    given[0] = -1.0
    np.testing.assert_array_equal(out, [1.0, 2.0, 3.0])  # a copy
    np.testing.assert_array_equal(positive_vector("x", [0.0, 1.0], 2, allow_zero=True), [0, 1])
    with pytest.raises(ValueError, match=r"^x must be > 0 on every joint, got \[1.0, 0.0\]$"):
        positive_vector("x", [1.0, 0.0], 2)
    with pytest.raises(ValueError, match=r"^x must be >= 0 on every joint, got \[-0.5, -0.5\]$"):
        positive_vector("x", -0.5, 2, allow_zero=True)
    with pytest.raises(ValueError, match=r"^x must be > 0"):
        positive_vector("x", 0.0, 2)


def test_check_period() -> None:
    assert check_period(0.004) == 0.004
    for bad in (0.0, -0.001, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="period"):
            check_period(bad)


def test_gains_fields_defaults_and_refusals() -> None:
    np.testing.assert_array_equal(PER_JOINT_GAINS.kp, KP)
    np.testing.assert_array_equal(PER_JOINT_GAINS.kv, KV)
    np.testing.assert_array_equal(PER_JOINT_GAINS.ki, KI)
    g = Gains(4.0, 3.0, n=2)
    assert g.n == 2
    np.testing.assert_array_equal(g.ki, [0.0, 0.0])
    t = Gains.thesis(3)
    assert t.n == 3 and t.kp.tolist() == [100.0] * 3 and t.kv.tolist() == [20.0] * 3
    assert not np.any(t.ki)
    for n in (0, -1, True, 2.0):
        with pytest.raises(ValueError, match=r"^n must be a positive integer"):
            Gains(1.0, 1.0, n=n)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^kp "):
        Gains(0.0, 1.0)
    with pytest.raises(ValueError, match=r"^kv "):
        Gains(1.0, 0.0)
    with pytest.raises(ValueError, match=r"^ki "):
        Gains(1.0, 1.0, -1.0)


def test_gains_equality_and_hash_field_by_field() -> None:
    same = Gains(KP.copy(), KV.copy(), KI.copy())
    assert same == PER_JOINT_GAINS and hash(same) == hash(PER_JOINT_GAINS)
    for other in (
        Gains(KP + 1.0, KV, KI),
        Gains(KP, KV + 1.0, KI),
        Gains(KP, KV, KI + 1.0),
        Gains(1.0, 1.0, n=5),
    ):
        assert other != PER_JOINT_GAINS
    assert Gains(1.0, 1.0, n=5) != Gains(1.0, 1.0, n=4)
    # usable as keys: distinct gains hash apart (a constant hash would put them in one bucket)
    assert len({hash(Gains(k, 1.0)) for k in (1.0, 2.0, 3.0)}) == 3
    assert PER_JOINT_GAINS != "gains"


def test_controller_state_copies_in_and_out() -> None:
    src = {"a": np.array([1.0, 2.0])}
    state = ControllerState(src)
    src["a"][0] = 9.0
    assert state["a"].tolist() == [1.0, 2.0]
    out = state["a"]
    out[1] = 9.0
    assert state["a"].tolist() == [1.0, 2.0]
    assert state.values["a"].dtype == np.float64


def test_pd_each_term() -> None:
    pd = PD(PER_JOINT_GAINS)
    np.testing.assert_allclose(pd.update(0.0, SENSED, REF), KP * E + KV * ED, rtol=1e-15)
    with_g = PD(PER_JOINT_GAINS, gravity_model=FRICTION_MODEL)
    expected = KP * E + KV * ED + FRICTION_MODEL.gravity(SENSED.q)  # gravity at the measured q
    np.testing.assert_allclose(with_g.update(0.0, SENSED, REF), expected, rtol=1e-14)
    assert pd.period == 0.005 and PD(PER_JOINT_GAINS, period=0.002).period == 0.002
    assert pd.n == 6 and pd.record().shape == (0,)
    assert repr(pd) == "<PD 'pd', period 0.005 s>"


def test_pd_pid_feedforward_refuse_bad_settings() -> None:
    three = Gains(1.0, 1.0, 1.0, n=3)
    with pytest.raises(ValueError, match=r"^gravity_model has 6 joints, gains 3$"):
        PD(three, gravity_model=FRICTION_MODEL)
    with pytest.raises(ValueError, match=r"^model has 6 joints, gains 3$"):
        Feedforward(FRICTION_MODEL, three)
    for make in (lambda g: PD(g), lambda g: Feedforward(FRICTION_MODEL, g), lambda g: PID(g)):
        with pytest.raises(TypeError, match=r"^gains must be Gains, got dict$"):
            make({"kp": 1.0})
    with pytest.raises(ValueError, match=r"^gains.ki must be > 0 on some joint for a PID \(use PD"):
        PID(Gains(KP, KV))
    with pytest.raises(ValueError, match=r"^integral_limit "):
        PID(PER_JOINT_GAINS, integral_limit=0.0)
    with pytest.raises(ValueError, match="period"):
        PD(PER_JOINT_GAINS, period=0.0)
    with pytest.raises(ValueError, match="period"):
        Feedforward(FRICTION_MODEL, PER_JOINT_GAINS, period=-1.0)


def test_pid_integrates_and_clamps_per_joint() -> None:
    period = 0.01
    limit = np.array([1e3, 1e3, 1e-3, 1e3, 2e-3, 1e3])  # joints 3 and 5 clamp at once
    pid = PID(PER_JOINT_GAINS, integral_limit=limit, period=period)
    integral = np.zeros(6)
    for k in range(3):
        integral = integral + E * period
        bound = np.divide(limit, KI, out=np.zeros(6), where=KI > 0)
        integral = np.clip(integral, -bound, bound)
        tau = pid.update(k * period, SENSED, REF)
        np.testing.assert_allclose(tau, KP * E + KV * ED + KI * integral, rtol=1e-14)
        np.testing.assert_allclose(pid.state["integral"], integral, rtol=1e-14)
    assert pid.state["integral"][1] == 0.0  # ki = 0: no integral kept
    np.testing.assert_allclose(np.abs(KI * pid.state["integral"])[[2, 4]], limit[[2, 4]])
    assert abs(KI[0] * pid.state["integral"][0]) < limit[0]  # not clamped: 3 E period
    np.testing.assert_allclose(pid.state["integral"][0], 3 * E[0] * period, rtol=1e-14)
    np.testing.assert_array_equal(PID(PER_JOINT_GAINS).integral_limit, [20.0] * 6)


def test_pid_gravity_and_state_plumbing() -> None:
    pid = PID(PER_JOINT_GAINS, gravity_model=FRICTION_MODEL, period=0.01)
    tau = pid.update(0.0, SENSED, REF)
    expected = KP * E + KV * ED + FRICTION_MODEL.gravity(SENSED.q) + KI * E * 0.01
    np.testing.assert_allclose(tau, expected, rtol=1e-14)
    snap = pid.snapshot()
    pid.update(0.0, SENSED, REF)
    pid.begin_trial()  # the integral is transient
    np.testing.assert_array_equal(pid.state["integral"], np.zeros(6))
    pid.restore(snap)
    np.testing.assert_allclose(pid.state["integral"], np.where(KI > 0, E * 0.01, 0.0), rtol=1e-15)
    snap_values = snap["integral"]
    pid.update(0.0, SENSED, REF)
    np.testing.assert_array_equal(snap["integral"], snap_values)  # restore copied
    pid.reset()
    np.testing.assert_array_equal(pid.state["integral"], np.zeros(6))
    with pytest.raises(ValueError, match=r"^state does not belong to this controller: keys"):
        pid.restore(ControllerState({"x": np.zeros(6)}))
    with pytest.raises(ValueError, match="same shapes"):
        pid.restore(ControllerState({"integral": np.zeros(5)}))


def test_feedforward_is_inverse_dynamics_on_the_reference_plus_pd() -> None:
    ff = Feedforward(FRICTION_MODEL, PER_JOINT_GAINS)
    tau = ff.update(0.0, SENSED, REF)
    expected = FRICTION_MODEL.inverse_dynamics(REF.q, REF.qd, REF.qdd) + KP * E + KV * ED
    np.testing.assert_allclose(tau, expected, rtol=1e-13)
    assert ff.period == 0.005 and ff.n == 6


# -- computed torque: each command form and each reduced-model term on its own

VISC = np.array([0.3, 0.4, 0.1, 0.02, 0.01, 0.05])
COUL = np.array([0.9, 1.7, 0.6, 0.13, 0.21, 0.08])


def _parts(q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
    """Mass matrix, Coriolis, gravity and friction of MODEL from Pinocchio's RNEA directly."""
    import pinocchio as pin

    from puma_pin.dynamics.pinocchio_backend import build_model

    model = build_model(AKB86)
    data = model.createData()
    zero = np.zeros(6)
    g = pin.rnea(model, data, q, zero, zero).copy()
    c = pin.rnea(model, data, q, qd, zero).copy() - g
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T
    return m, c, g, VISC * qd + COUL * np.sign(qd)


@pytest.mark.parametrize("command", ["pd", "position", "velocity", "pid"])
def test_computed_torque_command_forms(command: str) -> None:
    from puma_pin import ComputedTorque

    ct = ComputedTorque(FRICTION_MODEL, PER_JOINT_GAINS, command=command, period=0.01)
    expected = {
        "pd": REF.qdd + KP * E + KV * ED,
        "position": KP * E - KV * SENSED.qd,
        "velocity": KP * E + KV * ED,
        "pid": REF.qdd + KP * E + KV * ED + KI * E * 0.01,
    }[command]
    for k in (1, 2):
        if command == "pid" and k == 2:
            expected = expected + KI * E * 0.01  # the integral grows by e * period each update
        np.testing.assert_allclose(ct.command_acceleration(SENSED, REF), expected, rtol=1e-14)


@pytest.mark.parametrize("mass", ["full", "diagonal", "block"])
@pytest.mark.parametrize("dropped", [None, "coriolis", "gravity", "friction"])
def test_computed_torque_reduced_models(mass: str, dropped: str | None) -> None:
    from puma_pin import ComputedTorque, ModelTerms

    flags = {"coriolis": True, "gravity": True, "friction": True}
    if dropped:
        flags[dropped] = False
    terms = ModelTerms(mass=mass, **flags)
    assert terms.is_full == (mass == "full" and dropped is None)
    ct = ComputedTorque(FRICTION_MODEL, PER_JOINT_GAINS, terms=terms)
    m, c, g, f = _parts(SENSED.q, SENSED.qd)
    if mass == "diagonal":
        m = np.diag(np.diag(m))
    elif mass == "block":
        m = m.copy()
        m[:3, 3:] = 0.0
        m[3:, :3] = 0.0
    qdd = REF.qdd + KP * E + KV * ED
    expected = m @ qdd + sum(
        x for name, x in (("coriolis", c), ("gravity", g), ("friction", f)) if flags[name]
    )
    np.testing.assert_allclose(ct.update(0.0, SENSED, REF), expected, rtol=1e-10, atol=1e-10)


def test_computed_torque_refusals() -> None:
    from puma_pin import ComputedTorque, ModelTerms

    with pytest.raises(ValueError, match=r"^command must be one of \('pd', "):
        ComputedTorque(FRICTION_MODEL, PER_JOINT_GAINS, command="pi")
    with pytest.raises(ValueError, match=r"^command 'pid' needs gains.ki > 0"):
        ComputedTorque(FRICTION_MODEL, Gains(KP, KV), command="pid")
    with pytest.raises(TypeError, match=r"^terms must be ModelTerms, got str$"):
        ComputedTorque(FRICTION_MODEL, PER_JOINT_GAINS, terms="full")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^model has 6 joints, gains 2$"):
        ComputedTorque(FRICTION_MODEL, Gains(1.0, 1.0, n=2))
    with pytest.raises(TypeError, match=r"^gains must be Gains"):
        ComputedTorque(FRICTION_MODEL, None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^ModelTerms.mass must be one of"):
        ModelTerms(mass="tridiagonal")
    for field in ("coriolis", "gravity", "friction"):
        with pytest.raises(TypeError, match=rf"^ModelTerms.{field} must be a bool, got 1$"):
            ModelTerms(**{field: 1})  # type: ignore[arg-type]
    ct = ComputedTorque(FRICTION_MODEL, PER_JOINT_GAINS, command="pid")
    ct.update(0.0, SENSED, REF)
    ct.begin_trial()
    np.testing.assert_array_equal(ct.state["integral"], np.zeros(6))
    assert ct.period == 0.005 and ct.command == "pid" and ct.terms == ModelTerms()


# --- Gains or an adaptation of the wrong type are refused by name, before any of their attributes
# is read (found by the controller mutation tests, issue 14).


AKB86_MODEL = PinocchioDynamics(AKB86)
A = Adaptation(("Im1",), [1.0], [0.5], [2.0])
BAD: Any = "not gains"


def test_craig_refuses_gains_of_the_wrong_type_by_name() -> None:
    with pytest.raises(TypeError, match="gains must be Gains"):
        CraigAdaptive(AKB86_MODEL, BAD, A)  # AttributeError: 'str' object has no attribute 'n'


def test_slotine_li_refuses_gains_of_the_wrong_type_by_name() -> None:
    with pytest.raises(TypeError, match="gains must be Gains"):
        SlotineLi(AKB86_MODEL, BAD, A)  # AttributeError: 'str' object has no attribute 'n'


def test_slotine_li_refuses_an_adaptation_of_the_wrong_type_by_name() -> None:
    with pytest.raises(TypeError, match="adaptation an Adaptation"):
        SlotineLi(AKB86_MODEL, Gains.thesis(), BAD)  # AttributeError: ... 'parameters'


# --- Adaptation's parameter names against its per-parameter settings (found by Hypothesis in
# tests/test_bad_input.py: a mismatch was named by gamma alone, and an empty name was accepted).


def test_an_empty_name_is_refused_by_parameters() -> None:
    with pytest.raises(ValueError, match=r"^parameters must be a non-empty sequence of names"):
        Adaptation(["Im1", ""], [1.0, 1.0], [0.0, 0.0], [2.0, 2.0])


@pytest.mark.parametrize("field", ["gamma", "lower", "upper"])
def test_a_setting_of_another_length_names_itself_and_parameters(field: str) -> None:
    kw = {"gamma": [1.0, 1.0], "lower": [0.0, 0.0], "upper": [2.0, 2.0]}
    kw[field] = kw[field] + [kw[field][0]]
    with pytest.raises(ValueError, match=rf"^{field} must have shape \(2,\), one entry per name "
                       r"of parameters \('Im1', 'Im2'\), got \(3,\)"):  # fmt: skip
        Adaptation(["Im1", "Im2"], **kw)


def test_matching_lengths_are_accepted() -> None:
    a = Adaptation(["Im1", "Im2"], [1.0, 2.0], [0.0, 0.5], [2.0, 3.0])
    assert a.parameters == ("Im1", "Im2")
    assert a.gamma.tolist() == [1.0, 2.0] and a.lower.tolist() == [0.0, 0.5]
