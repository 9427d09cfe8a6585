"""The controllers' shared plumbing and the model-free and feedforward laws, each term checked
on its own: per-joint gains that differ from joint to joint, errors and error rates that differ
(so a swap of e and ed, kp and kv, or q and q_d shows), each refused setting, and the state
plumbing (what begin_trial, reset, snapshot and restore keep or clear)."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import (
    AKB86,
    PD,
    PID,
    ControllerState,
    Feedforward,
    Gains,
    PinocchioDynamics,
    Reference,
    Sensed,
)
from puma_pin.control.base import check_period, positive_vector

MODEL = PinocchioDynamics(
    AKB86.with_friction([0.3, 0.4, 0.1, 0.02, 0.01, 0.05], [0.9, 1.7, 0.6, 0.13, 0.21, 0.08])
)
KP = np.array([100.0, 90.0, 80.0, 70.0, 60.0, 50.0])
KV = np.array([20.0, 19.0, 18.0, 17.0, 16.0, 15.0])
KI = np.array([3.0, 0.0, 5.0, 7.0, 11.0, 13.0])
GAINS = Gains(KP, KV, KI)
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
    np.testing.assert_array_equal(GAINS.kp, KP)
    np.testing.assert_array_equal(GAINS.kv, KV)
    np.testing.assert_array_equal(GAINS.ki, KI)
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
    assert same == GAINS and hash(same) == hash(GAINS)
    for other in (
        Gains(KP + 1.0, KV, KI),
        Gains(KP, KV + 1.0, KI),
        Gains(KP, KV, KI + 1.0),
        Gains(1.0, 1.0, n=5),
    ):
        assert other != GAINS
    assert Gains(1.0, 1.0, n=5) != Gains(1.0, 1.0, n=4)
    # usable as keys: distinct gains hash apart (a constant hash would put them in one bucket)
    assert len({hash(Gains(k, 1.0)) for k in (1.0, 2.0, 3.0)}) == 3
    assert GAINS != "gains"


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
    pd = PD(GAINS)
    np.testing.assert_allclose(pd.update(0.0, SENSED, REF), KP * E + KV * ED, rtol=1e-15)
    with_g = PD(GAINS, gravity_model=MODEL)
    expected = KP * E + KV * ED + MODEL.gravity(SENSED.q)  # gravity at the measured q
    np.testing.assert_allclose(with_g.update(0.0, SENSED, REF), expected, rtol=1e-14)
    assert pd.period == 0.005 and PD(GAINS, period=0.002).period == 0.002
    assert pd.n == 6 and pd.record().shape == (0,)
    assert repr(pd) == "<PD 'pd', period 0.005 s>"


def test_pd_pid_feedforward_refuse_bad_settings() -> None:
    three = Gains(1.0, 1.0, 1.0, n=3)
    with pytest.raises(ValueError, match=r"^gravity_model has 6 joints, gains 3$"):
        PD(three, gravity_model=MODEL)
    with pytest.raises(ValueError, match=r"^model has 6 joints, gains 3$"):
        Feedforward(MODEL, three)
    for make in (lambda g: PD(g), lambda g: Feedforward(MODEL, g), lambda g: PID(g)):
        with pytest.raises(TypeError, match=r"^gains must be Gains, got dict$"):
            make({"kp": 1.0})
    with pytest.raises(ValueError, match=r"^gains.ki must be > 0 on some joint for a PID \(use PD"):
        PID(Gains(KP, KV))
    with pytest.raises(ValueError, match=r"^integral_limit "):
        PID(GAINS, integral_limit=0.0)
    with pytest.raises(ValueError, match="period"):
        PD(GAINS, period=0.0)
    with pytest.raises(ValueError, match="period"):
        Feedforward(MODEL, GAINS, period=-1.0)


def test_pid_integrates_and_clamps_per_joint() -> None:
    period = 0.01
    limit = np.array([1e3, 1e3, 1e-3, 1e3, 2e-3, 1e3])  # joints 3 and 5 clamp at once
    pid = PID(GAINS, integral_limit=limit, period=period)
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
    np.testing.assert_array_equal(PID(GAINS).integral_limit, [20.0] * 6)


def test_pid_gravity_and_state_plumbing() -> None:
    pid = PID(GAINS, gravity_model=MODEL, period=0.01)
    tau = pid.update(0.0, SENSED, REF)
    expected = KP * E + KV * ED + MODEL.gravity(SENSED.q) + KI * E * 0.01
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
    ff = Feedforward(MODEL, GAINS)
    tau = ff.update(0.0, SENSED, REF)
    expected = MODEL.inverse_dynamics(REF.q, REF.qd, REF.qdd) + KP * E + KV * ED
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

    ct = ComputedTorque(MODEL, GAINS, command=command, period=0.01)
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
    ct = ComputedTorque(MODEL, GAINS, terms=terms)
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
        ComputedTorque(MODEL, GAINS, command="pi")
    with pytest.raises(ValueError, match=r"^command 'pid' needs gains.ki > 0"):
        ComputedTorque(MODEL, Gains(KP, KV), command="pid")
    with pytest.raises(TypeError, match=r"^terms must be ModelTerms, got str$"):
        ComputedTorque(MODEL, GAINS, terms="full")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^model has 6 joints, gains 2$"):
        ComputedTorque(MODEL, Gains(1.0, 1.0, n=2))
    with pytest.raises(TypeError, match=r"^gains must be Gains"):
        ComputedTorque(MODEL, None)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^ModelTerms.mass must be one of"):
        ModelTerms(mass="tridiagonal")
    for field in ("coriolis", "gravity", "friction"):
        with pytest.raises(TypeError, match=rf"^ModelTerms.{field} must be a bool, got 1$"):
            ModelTerms(**{field: 1})  # type: ignore[arg-type]
    ct = ComputedTorque(MODEL, GAINS, command="pid")
    ct.update(0.0, SENSED, REF)
    ct.begin_trial()
    np.testing.assert_array_equal(ct.state["integral"], np.zeros(6))
    assert ct.period == 0.005 and ct.command == "pid" and ct.terms == ModelTerms()
