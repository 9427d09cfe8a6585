"""The adapting controllers of chapter 5 (Craig's adaptive computed torque, Slotine & Li, MRAC),
the registry and the effective inertia, each law's one step against its formula worked by hand.

The data tells every pair of quantities apart: gains, filter constants and adaptation gains
distinct per joint and per parameter, errors distinct from error rates, measured velocities
distinct from accelerations, adapted parameters named out of order. Every refused setting has a
case of its own, and each projection bound (lower, upper, inside) is reached in the same step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from arms import COULOMB, VISCOUS
from puma_pin import (
    AKB86,
    CONTROLLERS,
    MRAC,
    PD,
    PID,
    Adaptation,
    ComputedTorque,
    CraigAdaptive,
    ExplicitDynamics,
    Feedforward,
    Gains,
    GuoAngeles,
    LeeChung,
    MRACSettings,
    PinocchioDynamics,
    Reference,
    ResolvedAcceleration,
    SelfTuning,
    Sensed,
    SlotineLi,
    make_controller,
)
from puma_pin.control._joint import Q_NOMINAL, effective_inertia
from puma_pin.dynamics.recursive import NewtonEulerDynamics

MODEL = PinocchioDynamics(AKB86.with_payload(0.7).with_friction(VISCOUS, COULOMB))
KP = np.array([100.0, 90.0, 80.0, 70.0, 60.0, 50.0])
KV = np.array([20.0, 19.0, 18.0, 17.0, 16.0, 15.0])
GAINS = Gains(KP, KV)
PSI = np.array([8.0, 7.0, 6.0, 5.5, 4.0, 3.0])
T = 0.004  # not the default period, so a default swapped in shows
Q = np.array([0.1, -0.2, 0.3, 0.05, -0.4, 0.6])
QD = np.array([0.7, 0.2, -0.5, 0.9, 0.1, -0.3])
QDD = np.array([1.3, -2.1, 2.9, 0.4, -0.6, 0.8])
SENSED = Sensed(Q, QD, QDD)
REF = Reference(
    np.array([0.25, -0.1, 0.1, 0.3, -0.2, 0.4]),
    np.array([0.2, -0.6, 0.4, 0.1, 0.8, 0.5]),
    np.array([1.1, -0.7, 0.3, 2.0, -1.4, 0.9]),
)
E, ED, EDD = REF.q - Q, REF.qd - QD, REF.qdd - QDD
NAMES = ("Im2", "Im1", "Im3")  # out of order: the index map must follow the names
JOINTS = [1, 0, 2]
GAMMA = np.array([2.0, 1.5, 0.2])


def _im(model: Any, names: tuple[str, ...] = NAMES) -> np.ndarray:
    return np.array([model.parameters()[model.parameter_names.index(p)] for p in names])


START = _im(MODEL)
WIDE = Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=PSI)


def _bad(x: object) -> Any:
    """A value of the wrong type, for a refusal (typed Any so the checker lets it through)."""
    return x


def _craig(adaptation: Adaptation = WIDE, model: Any = MODEL) -> CraigAdaptive:
    return CraigAdaptive(model, GAINS, adaptation, period=T)


# ------------------------------------------------------------------------------------------
# Adaptation: the settings and each refusal
# ------------------------------------------------------------------------------------------
def test_adaptation_stores_copies_and_psi_forms() -> None:
    gamma, lower, upper = np.array([2.0, 0.0]), np.array([1.0, 2.0]), np.array([1.5, 2.0])
    a = Adaptation(["Im1", "Im2"], gamma, lower, upper)  # gamma 0 and lower == upper accepted
    lower[0], upper[0], gamma[0] = -9.0, 9.0, 9.0
    assert a.parameters == ("Im1", "Im2")
    np.testing.assert_array_equal(a.gamma, [2.0, 0.0])
    np.testing.assert_array_equal(a.lower, [1.0, 2.0])
    np.testing.assert_array_equal(a.upper, [1.5, 2.0])
    assert a.psi == 8.0 and isinstance(a.psi, float)
    assert a.acceleration == "measured"
    b = Adaptation(("Im1",), 3.0, [0.0], [1.0], psi=np.int64(5), acceleration="differenced")
    np.testing.assert_array_equal(b.gamma, [3.0])  # a scalar gamma for every parameter
    assert b.psi == 5.0 and isinstance(b.psi, float) and b.acceleration == "differenced"
    c = Adaptation(("Im1",), [1.0], [0.0], [1.0], psi=[1, 2, 3, 4, 5, 6])  # ints stored as floats
    assert isinstance(c.psi, np.ndarray) and c.psi.dtype == np.float64
    np.testing.assert_array_equal(c.psi, [1, 2, 3, 4, 5, 6])


def test_adaptation_thesis_bounds_and_keywords() -> None:
    truth = [1.14, 4.71, 0.827]
    a = Adaptation.thesis(truth)
    assert a.parameters == ("Im1", "Im2", "Im3")
    np.testing.assert_array_equal(a.gamma, [2.0, 2.0, 0.2])
    np.testing.assert_allclose(a.lower, [0.9 * 1.14, 0.9 * 4.71, 0.9 * 0.827], rtol=1e-15)
    np.testing.assert_allclose(a.upper, [1.15 * 1.14, 1.15 * 4.71, 1.15 * 0.827], rtol=1e-15)
    b = Adaptation.thesis(truth, gamma=(0.5, 0.4, 0.05), psi=6.0, acceleration="differenced")
    np.testing.assert_array_equal(b.gamma, [0.5, 0.4, 0.05])
    assert b.psi == 6.0 and b.acceleration == "differenced"
    with pytest.raises(ValueError, match=r"^truth must have shape \(3,\)"):
        Adaptation.thesis([1.0, 2.0])


@pytest.mark.parametrize(
    ("args", "kw", "error", "match"),
    [
        ((), {}, ValueError, r"^parameters must be a non-empty sequence of names, got \(\)$"),
        ((("Im1", 3),), {}, ValueError, r"^parameters must be a non-empty sequence of names"),
        ((("Im1", "Im2", "Im1"),), {}, ValueError, r"^parameters must not repeat a name"),
    ],
)
def test_adaptation_refuses_bad_names(
    args: tuple[Any, ...], kw: dict[str, Any], error: type[Exception], match: str
) -> None:
    p = len(args[0]) if args else 0
    with pytest.raises(error, match=match):
        Adaptation(args[0] if args else (), [1.0] * p, [0.0] * p, [1.0] * p, **kw)


@pytest.mark.parametrize(
    ("gamma", "lower", "upper", "kw", "error", "match"),
    [
        ([1.0, -0.1], [0, 0], [1, 1], {}, ValueError, r"^gamma must be >= 0 on every joint"),
        ([1.0], [0, 0], [1, 1], {}, ValueError, r"^gamma must have shape \(2,\)"),
        ([1.0, 1.0], [0.0], [1, 1], {}, ValueError, r"^lower must have shape \(2,\)"),
        ([1.0, 1.0], [0, 0], [1.0, np.nan], {}, ValueError, r"^upper must be finite"),
        ([1.0, 1.0], [0.0, 1.5], [1.0, 1.0], {}, ValueError, r"^lower must be <= upper"),
        ([1.0, 1.0], [0, 0], [1, 1], {"acceleration": "x"}, ValueError, r"^acceleration must be"),
    ],
)
def test_adaptation_refuses_bad_settings(
    gamma: list[float],
    lower: list[float],
    upper: list[float],
    kw: dict[str, Any],
    error: type[Exception],
    match: str,
) -> None:
    with pytest.raises(error, match=match):
        Adaptation(("Im1", "Im2"), gamma, lower, upper, **kw)


# ------------------------------------------------------------------------------------------
# The adaptive controllers' shared set-up
# ------------------------------------------------------------------------------------------
def test_adaptive_set_up_state_and_names() -> None:
    ctrl = _craig()
    assert ctrl.name == "adaptive" and ctrl.n == 6 and ctrl.period == T
    assert ctrl.record_names == NAMES
    assert ctrl.gains is GAINS and ctrl.adaptation is WIDE
    np.testing.assert_array_equal(ctrl.index, [MODEL.parameter_names.index(p) for p in NAMES])
    np.testing.assert_array_equal(ctrl.record(), START)
    np.testing.assert_array_equal(ctrl.psi, PSI)
    assert ctrl.model is MODEL
    out = ctrl.record()
    out[0] = -1.0  # the record is a copy
    np.testing.assert_array_equal(ctrl.record(), START)
    assert set(ctrl.snapshot().values) == {"estimates", "qd_previous", "has_previous"}
    assert ctrl.transient == ("qd_previous", "has_previous")
    # the defaults: a 5 ms period, psi broadcast from a scalar
    d = CraigAdaptive(MODEL, GAINS, Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=3.0))
    assert d.period == 0.005
    np.testing.assert_array_equal(d.psi, np.full(6, 3.0))


def test_initial_estimates_at_either_bound_are_accepted() -> None:
    at_lower = _craig(Adaptation(NAMES, GAMMA, START, 1.5 * START, psi=PSI))
    at_upper = _craig(Adaptation(NAMES, GAMMA, 0.5 * START, START, psi=PSI))
    np.testing.assert_array_equal(at_lower.record(), START)
    np.testing.assert_array_equal(at_upper.record(), START)


class _SixJoints:
    """Not Gains, but with a joint count (a plain string fails before the check: see the
    report of this branch)."""

    n = 6


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (
            lambda: CraigAdaptive(NewtonEulerDynamics(AKB86), GAINS, WIDE),
            TypeError,
            r"^model must implement Dynamics and LinearInParameters .*got NewtonEulerDynamics$",
        ),
        (
            lambda: CraigAdaptive(MODEL, _bad(_SixJoints()), WIDE),
            TypeError,
            r"^gains must be Gains and",
        ),
        (
            lambda: CraigAdaptive(MODEL, GAINS, _bad("a")),
            TypeError,
            r"^gains must be Gains and adapt",
        ),
        (
            lambda: CraigAdaptive(MODEL, Gains(100.0, 20.0, n=3), WIDE),
            ValueError,
            r"^model has 6 joints, gains 3$",
        ),
        (
            lambda: CraigAdaptive(MODEL, GAINS, Adaptation(("Im1", "Im9"), 1.0, [0, 0], [9, 9])),
            ValueError,
            r"^adaptation.parameters \['Im9'\] are not parameters of the model; it has \['m1'",
        ),
        (
            lambda: CraigAdaptive(
                MODEL, GAINS, Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=PSI), 0.0
            ),
            ValueError,
            r"^period must be > 0",
        ),
    ],
)
def test_adaptive_refuses_each_bad_argument(build: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()


def test_initial_estimate_below_lower_is_refused() -> None:
    low = START.copy()
    low[1] *= 1.01  # only Im1 starts below its lower bound
    with pytest.raises(ValueError, match=r"^the initial estimates \[.*\] of \['Im2', 'Im1', 'Im3'"):
        _craig(Adaptation(NAMES, GAMMA, low, 1.5 * START, psi=PSI))


def test_initial_estimate_above_upper_is_refused() -> None:
    high = START.copy()
    high[2] *= 0.99  # only Im3 starts above its upper bound
    with pytest.raises(ValueError, match=r"must lie within \[lower, upper\]"):
        _craig(Adaptation(NAMES, GAMMA, 0.5 * START, high, psi=PSI))


@pytest.mark.parametrize(
    ("psi", "match"),
    [
        (np.where(np.arange(6) == 3, KV, PSI), r"psi = \[8.0, 7.0, 6.0, 17.0, 4.0, 3.0\]"),
        (np.where(np.arange(6) == 4, 0.0, PSI), r"0 < psi < kv on every joint"),
        (np.where(np.arange(6) == 5, -1.0, PSI), r"kv = \[20.0, 19.0, 18.0, 17.0, 16.0, 15.0\]"),
    ],
)
def test_psi_outside_zero_kv_on_one_joint_is_refused(psi: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=r"^adaptation.psi must satisfy .*" + match):
        _craig(Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=psi))


def test_psi_just_inside_zero_and_kv_is_accepted() -> None:
    ctrl = _craig(Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=np.nextafter(KV, 0.0)))
    np.testing.assert_array_equal(ctrl.psi, np.nextafter(KV, 0.0))
    small = np.array([1e-9, 0.5, 1.0, 2.0, 3.0, 4.0])
    ctrl = _craig(Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=small))
    np.testing.assert_array_equal(ctrl.psi, small)


# ------------------------------------------------------------------------------------------
# Craig's law: (5.20) and (6.1) by hand
# ------------------------------------------------------------------------------------------
def _w(qdd: np.ndarray, joints: list[int] = JOINTS) -> np.ndarray:
    """The motor-inertia columns of the regressor: ``diag(qdd)`` restricted to ``joints``."""
    w = np.zeros((6, len(joints)))
    for col, j in enumerate(joints):
        w[j, col] = qdd[j]
    return w


def _with_im(model: PinocchioDynamics, values: np.ndarray, names: tuple[str, ...] = NAMES) -> Any:
    theta = model.parameters()
    for p, v in zip(names, values, strict=True):
        theta[model.parameter_names.index(p)] = v
    return model.with_parameters(theta)


def test_craig_two_steps_are_equations_5_20_and_6_1() -> None:
    ctrl = _craig()
    tau = ctrl.update(0.0, SENSED, REF)
    np.testing.assert_allclose(
        tau, MODEL.inverse_dynamics(Q, QD, REF.qdd + KV * ED + KP * E), rtol=1e-12, atol=1e-12
    )
    x = np.linalg.solve(MODEL.mass_matrix(Q), ED + PSI * E)  # D^^-1 E1 at P^(n-1)
    est1 = START + T * GAMMA * (_w(QDD).T @ x)
    assert np.all(est1 != START)
    np.testing.assert_allclose(ctrl.record(), est1, rtol=1e-13)
    model1 = ctrl.model
    np.testing.assert_allclose(_im(model1), est1, rtol=1e-13)
    others = np.setdiff1d(np.arange(len(MODEL.parameter_names)), ctrl.index)
    np.testing.assert_array_equal(model1.parameters()[others], MODEL.parameters()[others])
    assert _im(MODEL)[0] == START[0]  # the base model is not changed
    # the second step: the torque and D^ both on the updated estimates
    q2, qd2, qdd2 = Q + 0.01 * QD, QD + 0.02, -0.7 * QDD
    ref2 = Reference(REF.q + 0.03, REF.qd - 0.05, REF.qdd * 1.1)
    e2, ed2 = ref2.q - q2, ref2.qd - qd2
    ref_model = _with_im(MODEL, est1)
    tau2 = ctrl.update(T, Sensed(q2, qd2, qdd2), ref2)
    np.testing.assert_allclose(
        tau2, ref_model.inverse_dynamics(q2, qd2, ref2.qdd + KV * ed2 + KP * e2), rtol=1e-12
    )
    x2 = np.linalg.solve(ref_model.mass_matrix(q2), ed2 + PSI * e2)
    np.testing.assert_allclose(ctrl.record(), est1 + T * GAMMA * (_w(qdd2).T @ x2), rtol=1e-13)


def test_craig_on_the_explicit_model_uses_its_regressor() -> None:
    model = ExplicitDynamics.from_parameters(AKB86)
    names = ("Im3", "Im2")
    start = _im(model, names)
    ctrl = CraigAdaptive(
        model, GAINS, Adaptation(names, [0.7, 3.0], 0.5 * start, 1.5 * start, psi=PSI), period=T
    )
    ctrl.update(0.0, SENSED, REF)
    x = np.linalg.solve(model.mass_matrix(Q), ED + PSI * E)
    want = start + T * np.array([0.7, 3.0]) * (_w(QDD, [2, 1]).T @ x)
    np.testing.assert_allclose(ctrl.record(), want, rtol=1e-13)


def test_craig_projection_hits_upper_lower_and_inside_in_one_step() -> None:
    x = np.linalg.solve(MODEL.mass_matrix(Q), ED + PSI * E)
    # per parameter the sign of qdd_j x_j: Im2 pushed up, Im1 pushed down, Im3 a small step
    qdd = QDD.copy()
    qdd[1] = 50.0 * np.sign(x[1])
    qdd[0] = -50.0 * np.sign(x[0])
    lower, upper = 0.99 * START, 1.01 * START
    gamma = np.array([1e3, 1e3, 1e-3])
    ctrl = _craig(Adaptation(NAMES, gamma, lower, upper, psi=PSI))
    ctrl.update(0.0, Sensed(Q, QD, qdd), REF)
    free = START[2] + T * gamma[2] * qdd[2] * x[2]
    assert lower[2] < free < upper[2] and free != START[2]
    np.testing.assert_array_equal(ctrl.record()[:2], [upper[0], lower[1]])
    np.testing.assert_allclose(ctrl.record()[2], free, rtol=1e-13)
    np.testing.assert_allclose(_im(ctrl.model), [upper[0], lower[1], free], rtol=1e-13)


def test_estimates_held_by_the_bounds_keep_the_model() -> None:
    ctrl = _craig(Adaptation(NAMES, GAMMA, START, START, psi=PSI))  # nothing can move
    ctrl.update(0.0, SENSED, REF)
    assert ctrl.model is MODEL
    np.testing.assert_array_equal(ctrl.record(), START)
    moving = _craig()
    moving.update(0.0, SENSED, REF)
    assert moving.model is not MODEL


def test_reset_and_restore_rebuild_the_model() -> None:
    ctrl = _craig()
    ctrl.update(0.0, SENSED, REF)
    moved, moved_model = ctrl.snapshot(), ctrl.model
    ctrl.begin_trial()  # the estimates are learned state: kept
    np.testing.assert_array_equal(ctrl.record(), moved["estimates"])
    assert ctrl.model is moved_model
    ctrl.reset()
    assert ctrl.model is MODEL
    np.testing.assert_array_equal(ctrl.record(), START)
    ctrl.restore(moved)
    np.testing.assert_array_equal(ctrl.record(), moved["estimates"])
    np.testing.assert_allclose(_im(ctrl.model), moved["estimates"], rtol=1e-15)


def test_differenced_acceleration_first_zero_then_the_difference() -> None:
    a = Adaptation(NAMES, GAMMA, 0.5 * START, 1.5 * START, psi=PSI, acceleration="differenced")
    ctrl = _craig(a)
    qd0 = QD.copy()
    ctrl.update(0.0, Sensed(Q, qd0, QDD), REF)  # no previous velocity: W = 0
    np.testing.assert_array_equal(ctrl.record(), START)
    assert ctrl.model is MODEL
    qd0[:] = 99.0  # the stored velocity is a copy
    np.testing.assert_array_equal(ctrl.snapshot()["qd_previous"], QD)
    np.testing.assert_array_equal(ctrl.snapshot()["has_previous"], [1.0])
    qd1 = QD + np.array([0.03, -0.02, 0.05, 0.01, 0.04, -0.06])
    ctrl.update(T, Sensed(Q, qd1, QDD), REF)
    x = np.linalg.solve(MODEL.mass_matrix(Q), REF.qd - qd1 + PSI * E)
    est = START + T * GAMMA * (_w((qd1 - QD) / T).T @ x)
    np.testing.assert_allclose(ctrl.record(), est, rtol=1e-12)
    ctrl.begin_trial()  # forgets the last velocity, keeps the estimates
    np.testing.assert_array_equal(ctrl.snapshot()["has_previous"], [0.0])
    np.testing.assert_array_equal(ctrl.snapshot()["qd_previous"], np.zeros(6))
    ctrl.update(2 * T, Sensed(Q, qd1 + 1.0, QDD), REF)
    np.testing.assert_allclose(ctrl.record(), est, rtol=1e-12)


def test_measured_acceleration_keeps_no_previous_velocity() -> None:
    ctrl = _craig()
    ctrl.update(0.0, SENSED, REF)
    np.testing.assert_array_equal(ctrl.snapshot()["has_previous"], [0.0])
    np.testing.assert_array_equal(ctrl.snapshot()["qd_previous"], np.zeros(6))


# ------------------------------------------------------------------------------------------
# Slotine & Li
# ------------------------------------------------------------------------------------------
SL_NAMES = ("Im3", "Im1")
SL_JOINTS = [2, 0]
SL_GAMMA = np.array([0.6, 2.5])
SL_START = _im(MODEL, SL_NAMES)


def _slotine(lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> SlotineLi:
    lo = 0.5 * SL_START if lower is None else lower
    hi = 1.5 * SL_START if upper is None else upper
    return SlotineLi(MODEL, GAINS, Adaptation(SL_NAMES, SL_GAMMA, lo, hi), period=T)


def _slotine_parts(ref: Reference = REF) -> tuple[np.ndarray, ...]:
    lam = KV / 2.0
    e, ed = ref.q - Q, ref.qd - QD
    s = ed + lam * e
    qd_r, qdd_r = ref.qd + lam * e, ref.qdd + lam * ed
    return lam, s, qd_r, qdd_r


def test_slotine_li_torque_and_update_by_hand() -> None:
    ctrl = _slotine()
    assert ctrl.name == "slotine-li" and ctrl.period == T and ctrl.record_names == SL_NAMES
    np.testing.assert_array_equal(ctrl.joints, SL_JOINTS)
    np.testing.assert_array_equal(ctrl.lam, KV / 2.0)
    tau = ctrl.update(0.0, SENSED, REF)
    lam, s, qd_r, qdd_r = _slotine_parts()
    data = MODEL.model.createData()
    c = pin.computeCoriolisMatrix(MODEL.model, data, Q, QD)
    m = pin.crba(MODEL.model, data, Q)
    m = np.triu(m) + np.triu(m, 1).T  # Pinocchio's CRBA: the upper triangle, armature included
    g = pin.computeGeneralizedGravity(MODEL.model, data, Q)
    want = m @ (qdd_r + lam * s) + c @ qd_r + g + VISCOUS * QD + COULOMB * np.sign(QD)
    np.testing.assert_allclose(tau, want, rtol=1e-12, atol=1e-12)
    est = SL_START + T * SL_GAMMA * qdd_r[SL_JOINTS] * s[SL_JOINTS]
    np.testing.assert_allclose(ctrl.record(), est, rtol=1e-13)
    np.testing.assert_allclose(_im(ctrl.model, SL_NAMES), est, rtol=1e-13)


def test_slotine_li_projection_each_bound() -> None:
    ref = Reference(REF.q, REF.qd, np.where(np.arange(6) == 2, -10.0, REF.qdd))
    _, s, _, qdd_r = _slotine_parts(ref)
    step = T * SL_GAMMA * qdd_r[SL_JOINTS] * s[SL_JOINTS]
    # the bounds just inside the free step on the side it moves to: each is clipped there
    edge = SL_START + 0.5 * step
    lower = np.minimum(edge, SL_START)
    upper = np.maximum(edge, SL_START)
    ctrl = _slotine(lower, upper)
    ctrl.update(0.0, SENSED, ref)
    np.testing.assert_allclose(ctrl.record(), edge, rtol=1e-14)
    assert np.sign(step[0]) != np.sign(step[1])  # one at its lower, the other at its upper


@pytest.mark.parametrize("bad", ["m1", "Im0", "Im7", "Imx", "XIm1"])
def test_slotine_li_refuses_a_parameter_that_is_not_a_motor_inertia(bad: str) -> None:
    with pytest.raises(ValueError, match=rf"^adaptation.parameters must be motor inertias "
                       rf"Im1..Im6, got '{bad}'$"):  # fmt: skip
        SlotineLi(MODEL, GAINS, Adaptation(("Im1", bad), 1.0, [-9, -9], [9, 9]))


def test_slotine_li_refuses_a_model_without_coriolis_matrix() -> None:
    model = ExplicitDynamics.from_parameters(AKB86)
    with pytest.raises(TypeError, match=r"^model must be LinearInParameters with a coriolis_matrix"
                       r" \(e.g. PinocchioDynamics\), got ExplicitDynamics$"):  # fmt: skip
        SlotineLi(model, GAINS, Adaptation(("Im1",), 1.0, [0.0], [9.0]))


def test_slotine_li_default_period_and_all_six_inertias() -> None:
    names = tuple(f"Im{i}" for i in range(1, 7))
    start = _im(MODEL, names)
    ctrl = SlotineLi(MODEL, GAINS, Adaptation(names, 1.0, 0.5 * start, 1.5 * start))
    assert ctrl.period == 0.005
    np.testing.assert_array_equal(ctrl.joints, np.arange(6))


# ------------------------------------------------------------------------------------------
# MRAC
# ------------------------------------------------------------------------------------------
QN = (0.2, -0.3, 0.4, 0.1, 0.5, -0.6)


def test_mrac_settings_defaults() -> None:
    s = MRACSettings()
    assert (s.rate, s.mu, s.gain_bounds, s.q_nominal, s.gravity) == (
        0.5, 1.0, (0.25, 4.0), Q_NOMINAL, True
    )  # fmt: skip
    MRACSettings(rate=0.0, gain_bounds=(1.0, 1.0))  # the closed ends are accepted


@pytest.mark.parametrize(
    ("kw", "error", "match"),
    [
        ({"rate": -0.1}, ValueError, r"^MRACSettings.rate must be >= 0"),
        ({"rate": np.inf}, ValueError, r"^MRACSettings.rate must be finite"),
        ({"mu": 0.0}, ValueError, r"^MRACSettings.mu must be > 0"),
        ({"gain_bounds": (0.0, 2.0)}, ValueError, r"^MRACSettings.gain_bounds must be"),
        ({"gain_bounds": (1.1, 2.0)}, ValueError, r"^MRACSettings.gain_bounds must be"),
        ({"gain_bounds": (0.5, 0.9)}, ValueError, r"^MRACSettings.gain_bounds must be"),
        ({"gain_bounds": (0.5, np.inf)}, ValueError, r"got \(0.5, inf\)$"),
        ({"q_nominal": (0.1, np.nan)}, ValueError, r"^MRACSettings.q_nominal must be finite"),
        ({"gravity": 1}, TypeError, r"^MRACSettings.gravity must be a bool, got 1$"),
    ],
)
def test_mrac_settings_refuse_each(kw: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        MRACSettings(**kw)


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (lambda: MRAC(MODEL, _bad("g")), TypeError, r"^gains must be Gains, got str$"),
        (lambda: MRAC(MODEL, Gains(1.0, 1.0, n=2)), ValueError, r"^model has 6 joints, gains 2$"),
        (
            lambda: MRAC(MODEL, GAINS, _bad(1)),
            TypeError,
            r"^settings must be MRACSettings, got int",
        ),
        (lambda: MRAC(MODEL, GAINS, period=-1.0), ValueError, r"^period must be > 0"),
    ],
)
def test_mrac_refuses_each(build: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()


def _mrac(**kw: Any) -> MRAC:
    settings = MRACSettings(rate=0.7, mu=2.5, gain_bounds=(0.3, 3.0), q_nominal=QN, **kw)
    return MRAC(MODEL, GAINS, settings, period=T)


def test_mrac_initial_gains_are_the_matched_ones() -> None:
    ctrl = _mrac()
    mass = np.diag(MODEL.mass_matrix(np.array(QN)))
    assert ctrl.name == "mrac" and ctrl.period == T and ctrl.n == 6
    np.testing.assert_allclose(ctrl.a, 1.0 / KP, rtol=1e-15)
    np.testing.assert_allclose(ctrl.b, KV / KP, rtol=1e-15)
    np.testing.assert_allclose(ctrl.gamma, 0.7 * np.sqrt(KP), rtol=1e-15)
    np.testing.assert_allclose(ctrl.state["kp"], mass * KP, rtol=1e-13)
    np.testing.assert_allclose(ctrl.state["kv"], mass * KV, rtol=1e-13)
    np.testing.assert_allclose(ctrl.kp_bounds, [0.3 * mass * KP, 3.0 * mass * KP], rtol=1e-13)
    np.testing.assert_allclose(ctrl.kv_bounds, [0.3 * mass * KV, 3.0 * mass * KV], rtol=1e-13)
    assert ctrl.record_names == (*(f"kp{i}" for i in range(1, 7)), *(f"kv{i}" for i in range(1, 7)))
    np.testing.assert_allclose(ctrl.record(), np.concatenate([mass * KP, mass * KV]), rtol=1e-13)
    assert MRAC(MODEL, GAINS).period == 0.005
    default = MRAC(MODEL, GAINS)
    np.testing.assert_allclose(
        default.state["kp"], np.diag(MODEL.mass_matrix(np.full(6, 0.1))) * KP, rtol=1e-13
    )


def _mrac_by_hand(ctrl: MRAC, sensed: Sensed, ref: Reference, gravity: bool) -> tuple[Any, ...]:
    a, b = 1.0 / KP, KV / KP
    kp, kv = ctrl.state["kp"].copy(), ctrl.state["kv"].copy()
    e, ed, edd = ref.q - sensed.q, ref.qd - sensed.qd, ref.qdd - sensed.qdd
    r = a * ref.qdd + b * ref.qd + ref.q
    tau = kp * (r - sensed.q) - kv * sensed.qd + (MODEL.gravity(sensed.q) if gravity else 0.0)
    eps = a * edd + b * ed + e
    norm = 2.5 + sensed.qdd**2 + sensed.qd**2
    step = 0.7 * np.sqrt(KP) * T * eps / norm
    d_alpha, d_beta = -step * sensed.qdd, -step * sensed.qd
    new_kp = np.clip(kp - kp / a * d_alpha, *ctrl.kp_bounds)
    new_kv = np.clip(kv + kp * d_beta + b * (new_kp - kp), *ctrl.kv_bounds)
    return tau, new_kp, new_kv


@pytest.mark.parametrize("gravity", [True, False])
def test_mrac_one_step_by_hand(gravity: bool) -> None:
    ctrl = _mrac(gravity=gravity)
    tau_w, kp_w, kv_w = _mrac_by_hand(ctrl, SENSED, REF, gravity)
    tau = ctrl.update(0.0, SENSED, REF)
    np.testing.assert_allclose(tau, tau_w, rtol=1e-12, atol=1e-12)
    assert np.all(kp_w != ctrl.initial["kp"]) and np.all(kv_w != ctrl.initial["kv"])
    np.testing.assert_allclose(ctrl.state["kp"], kp_w, rtol=1e-13)
    np.testing.assert_allclose(ctrl.state["kv"], kv_w, rtol=1e-13)
    np.testing.assert_allclose(ctrl.record(), np.concatenate([kp_w, kv_w]), rtol=1e-13)
    # the second step starts from the adapted gains
    s2 = Sensed(Q + 0.02, -0.8 * QD, QDD + 0.3)
    tau_w2, kp_w2, kv_w2 = _mrac_by_hand(ctrl, s2, REF, gravity)
    np.testing.assert_allclose(ctrl.update(T, s2, REF), tau_w2, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ctrl.state["kp"], kp_w2, rtol=1e-13)
    np.testing.assert_allclose(ctrl.state["kv"], kv_w2, rtol=1e-13)


def test_mrac_gains_clipped_at_each_bound() -> None:
    """A large error drives the gains into their bounds: kp and kv each meet the bound their
    step heads for, joint by joint, and kv's step uses kp's clipped step."""
    big = Reference(REF.q * 40.0, REF.qd * 40.0, REF.qdd * 40.0)
    up, down = Sensed(Q, np.full(6, 0.5), np.full(6, 0.5)), Sensed(Q, np.full(6, -0.5), QDD)
    for sensed in (up, down):
        ctrl = MRAC(MODEL, GAINS, MRACSettings(rate=50.0, gain_bounds=(0.9, 1.1)), period=T)
        _, kp_w, kv_w = _mrac_by_hand_default(ctrl, sensed, big)
        ctrl.update(0.0, sensed, big)
        np.testing.assert_allclose(ctrl.state["kp"], kp_w, rtol=1e-13)
        np.testing.assert_allclose(ctrl.state["kv"], kv_w, rtol=1e-13)
        lo, hi = ctrl.kp_bounds
        assert np.any(kp_w == lo) or np.any(kp_w == hi)
        lo, hi = ctrl.kv_bounds
        assert np.any(kv_w == lo) or np.any(kv_w == hi)


def _mrac_by_hand_default(ctrl: MRAC, sensed: Sensed, ref: Reference) -> tuple[Any, ...]:
    a, b = 1.0 / KP, KV / KP
    kp, kv = ctrl.state["kp"].copy(), ctrl.state["kv"].copy()
    e, ed, edd = ref.q - sensed.q, ref.qd - sensed.qd, ref.qdd - sensed.qdd
    eps = a * edd + b * ed + e
    step = 50.0 * np.sqrt(KP) * T * eps / (1.0 + sensed.qdd**2 + sensed.qd**2)
    new_kp = np.clip(kp + kp / a * step * sensed.qdd, *ctrl.kp_bounds)
    new_kv = np.clip(kv - kp * step * sensed.qd + b * (new_kp - kp), *ctrl.kv_bounds)
    return None, new_kp, new_kv


def test_mrac_kv_step_uses_the_clipped_kp_step() -> None:
    """kp pinned by its bounds (low = high = 1): kv moves by its own gradient only."""
    ctrl = MRAC(MODEL, GAINS, MRACSettings(gain_bounds=(1.0, 1.0)), period=T)
    kp0 = ctrl.state["kp"].copy()
    wide = MRAC(MODEL, GAINS, MRACSettings(gain_bounds=(1e-3, 1e3)), period=T)
    ctrl.update(0.0, SENSED, REF)
    wide.update(0.0, SENSED, REF)
    np.testing.assert_array_equal(ctrl.state["kp"], kp0)
    np.testing.assert_array_equal(ctrl.state["kv"], ctrl.initial["kv"])  # kv pinned as well
    a, b = 1.0 / KP, KV / KP
    eps = a * EDD + b * ED + E
    step = 0.5 * np.sqrt(KP) * T * eps / (1.0 + QDD**2 + QD**2)
    d_kp = kp0 / a * step * QDD
    np.testing.assert_allclose(wide.state["kp"], kp0 + d_kp, rtol=1e-13)
    np.testing.assert_allclose(
        wide.state["kv"], wide.initial["kv"] - kp0 * step * QD + b * d_kp, rtol=1e-13
    )


# ------------------------------------------------------------------------------------------
# Effective inertia and the registry
# ------------------------------------------------------------------------------------------
def test_effective_inertia_is_the_mass_matrix_diagonal() -> None:
    assert Q_NOMINAL == (0.1,) * 6  # the thesis path's start
    m = MODEL.mass_matrix(np.array(QN))
    out = effective_inertia(MODEL, QN)
    np.testing.assert_array_equal(out, np.diag(m))
    out[0] = -1.0  # a writable copy
    np.testing.assert_array_equal(effective_inertia(MODEL, QN), np.diag(m))
    with pytest.raises(ValueError, match=r"^q_nominal must have shape \(6,\), got \(5,\)$"):
        effective_inertia(MODEL, QN[:5])


KINDS = {
    "pd": PD,
    "pid": PID,
    "feedforward": Feedforward,
    "computed-torque": ComputedTorque,
    "adaptive": CraigAdaptive,
    "slotine-li": SlotineLi,
    "mrac": MRAC,
    "str": SelfTuning,
    "lpac": LeeChung,
    "lpac-pd": GuoAngeles,
    "resolved-acceleration": ResolvedAcceleration,
}


@pytest.mark.parametrize("name", sorted(KINDS))
def test_registry_builds_each_controller_with_the_given_gains(name: str) -> None:
    ctrl = make_controller(name, MODEL, GAINS)
    assert type(ctrl) is KINDS[name] and ctrl.name == name
    assert ctrl.period == 0.005 and ctrl.n == 6
    if name != "pid" and hasattr(ctrl, "gains"):
        assert ctrl.gains == GAINS


def test_registry_names_and_defaults() -> None:
    assert sorted(CONTROLLERS) == sorted(KINDS)
    ct = make_controller("computed-torque", MODEL)
    assert isinstance(ct, ComputedTorque) and ct.gains == Gains.thesis(6) and ct.model is MODEL
    pd = make_controller("pd", MODEL, GAINS)
    assert isinstance(pd, PD) and pd._gravity.kernels[0] is MODEL.unchecked
    ki = np.array([0.5, 3.0, 1.0, 0.0, 2.0, 7.0])
    pid = make_controller("pid", MODEL, Gains(KP, KV, ki))
    assert isinstance(pid, PID) and pid._gravity.kernels[0] is MODEL.unchecked
    np.testing.assert_array_equal(pid.gains.ki, [1.0, 3.0, 1.0, 1.0, 2.0, 7.0])  # at least 1
    np.testing.assert_array_equal(pid.gains.kp, KP)
    np.testing.assert_array_equal(pid.gains.kv, KV)
    ra = make_controller("resolved-acceleration", MODEL, GAINS)
    assert isinstance(ra, ResolvedAcceleration) and ra.model is MODEL and ra.params is AKB86


@pytest.mark.parametrize("name", ["adaptive", "slotine-li"])
def test_registry_adaptive_entries_adapt_im_within_half(name: str) -> None:
    ctrl = make_controller(name, MODEL, GAINS)
    assert isinstance(ctrl, (CraigAdaptive, SlotineLi))
    names = ("Im1", "Im2", "Im3")
    start = _im(MODEL, names)
    a = ctrl.adaptation
    assert a.parameters == names
    np.testing.assert_array_equal(a.gamma, [2.0, 2.0, 0.2])
    np.testing.assert_allclose(a.lower, 0.5 * start, rtol=1e-15)
    np.testing.assert_allclose(a.upper, 1.5 * start, rtol=1e-15)
    assert ctrl.model is MODEL


def test_registry_refuses_an_unknown_name() -> None:
    with pytest.raises(ValueError, match=r"^controller must be one of \['adaptive', "
                       r"'computed-torque', .*'str'\], got 'nope'$") as info:  # fmt: skip
        make_controller("nope", MODEL)
    assert info.value.__cause__ is None and info.value.__context__ is None  # no KeyError shown
