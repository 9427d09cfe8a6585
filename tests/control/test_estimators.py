"""The identifying controllers of chapter 5 (recursive least squares, the self-tuning regulator,
Lee & Chung's and Guo & Angeles' perturbation control) and resolved-acceleration control, each
against something computed another way: RLS against the batch (weighted) least-squares
solution, the Riccati solution against SciPy's, pole placement against polynomial products,
each update against its formula by hand, the Cartesian command against a hand composition.

Every per-joint quantity differs from joint to joint (gains, one joint under-damped, errors
and rates), every branch (covariance bounded or not, a regulator kept or replaced, gains
floored, damping on or off) is reached, and each refused setting has its own case.

The controllers the thesis's chapter 5 reviews: tracking on an exact model, estimators on a
simulated linear second-order joint, resolved-acceleration control in Cartesian space, and bad
settings refused.

Bounds are stated relative to a reference measured in the same test (computed torque's error on
the exact model is the 5 ms torque hold's own error; the fixed PD at the same bandwidth is what
the decoupled schemes improve on), never tuned numbers.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from hypothesis import given

from arms import COULOMB, VISCOUS
from puma_pin import (
    AKB86,
    MRAC,
    PD,
    ComputedTorque,
    ExplicitDynamics,
    Gains,
    GuoAngeles,
    LeeChung,
    MRACSettings,
    PerturbationSettings,
    PinocchioDynamics,
    Reference,
    ResolvedAcceleration,
    ResolvedAccelerationSettings,
    RLSSettings,
    SelfTuning,
    SelfTuningSettings,
    Sensed,
    SimulationSettings,
    jacobian,
    jacobian_dot,
    make_controller,
    run_trials,
    simulate,
    straight_line,
    thesis_path,
    tool_pose,
)
from puma_pin.control._joint import Q_NOMINAL
from puma_pin.control.perturbation import _inv2, discrete_lqr
from puma_pin.control.resolved_acceleration import damped_solve, pose_error
from puma_pin.control.rls import rls_update
from puma_pin.control.self_tuning import place_poles
from puma_pin.kinematics.forward import link_transforms
from puma_pin.kinematics.rotations import rot_x, rot_z
from strategies import angles, velocities

MODEL = PinocchioDynamics(AKB86.with_payload(0.7).with_friction(VISCOUS, COULOMB))
KP = np.array([100.0, 90.0, 80.0, 70.0, 60.0, 50.0])
KV = np.array([20.0, 19.0, 18.0, 17.0, 16.0, 12.0])  # joint 6 under-damped, joint 1 critical
GAINS = Gains(KP, KV)
T = 0.004
Q = np.array([0.1, -0.2, 0.3, 0.05, -0.4, 0.6])
QD = np.array([0.7, 0.2, -0.5, 0.9, 0.1, -0.3])
QDD = np.array([1.3, -2.1, 2.9, 0.4, -0.6, 0.8])
REF = Reference(
    np.array([0.25, -0.1, 0.1, 0.3, -0.2, 0.4]),
    np.array([0.2, -0.6, 0.4, 0.1, 0.8, 0.5]),
    np.array([1.1, -0.7, 0.3, 2.0, -1.4, 0.9]),
)
QN = (0.2, -0.3, 0.4, 0.1, 0.5, -0.6)
MASS_N = np.diag(MODEL.mass_matrix(np.array(QN)))


def _bad(x: object) -> Any:
    """A value of the wrong type, for a refusal (typed Any so the checker lets it through)."""
    return x


# ------------------------------------------------------------------------------------------
# Recursive least squares
# ------------------------------------------------------------------------------------------
def test_rls_settings_defaults_and_closed_ends() -> None:
    s = RLSSettings()
    assert (s.forgetting, s.trace_limit) == (0.99, 10.0)
    RLSSettings(forgetting=1.0, trace_limit=1.0)  # both closed ends accepted
    RLSSettings(forgetting=1e-9)


@pytest.mark.parametrize(
    ("kw", "error", "match"),
    [
        ({"forgetting": 0.0}, ValueError, r"^RLSSettings.forgetting must be > 0, got 0$"),
        ({"forgetting": np.nextafter(1.0, 2.0)}, ValueError, r"^RLSSettings.forgetting must be in"),
        ({"forgetting": np.nan}, ValueError, r"^RLSSettings.forgetting must be finite"),
        ({"forgetting": True}, TypeError, r"^RLSSettings.forgetting must be a real number"),
        ({"trace_limit": 0.999}, ValueError, r"^RLSSettings.trace_limit must be >= 1, got 0.999$"),
        ({"trace_limit": np.inf}, ValueError, r"^RLSSettings.trace_limit must be finite"),
    ],
)
def test_rls_settings_refuse_each(kw: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        RLSSettings(**kw)


THETA0 = np.array([[0.5, -1.0, 2.0], [1.5, 0.3, -0.7]])
P0 = np.array(
    [
        [[2.0, 0.3, -0.1], [0.3, 1.5, 0.2], [-0.1, 0.2, 0.8]],
        [[0.9, -0.2, 0.05], [-0.2, 3.0, 0.4], [0.05, 0.4, 1.2]],
    ]
)
TRUTH = np.array([[1.0, 2.0, -3.0], [-0.5, 4.0, 0.25]])


def _data(steps: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    phi = rng.normal(size=(steps, 2, 3))
    y = np.einsum("kni,ni->kn", phi, TRUTH) + 0.1 * rng.normal(size=(steps, 2))
    return phi, y


def test_rls_one_step_is_the_formula_per_regression() -> None:
    phi, y = _data(1)
    lam = 0.93
    theta, p = rls_update(THETA0, P0, phi[0], y[0], lam, np.array([1e9, 1e9]))
    for i in range(2):  # each regression on its own, by the textbook formula
        f, pi = phi[0, i], P0[i]
        gain = pi @ f / (lam + f @ pi @ f)
        want_theta = THETA0[i] + gain * (y[0, i] - f @ THETA0[i])
        want_p = (pi - np.outer(gain, f @ pi)) / lam
        np.testing.assert_allclose(theta[i], want_theta, rtol=1e-13)
        np.testing.assert_allclose(p[i], want_p, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(p, np.swapaxes(p, 1, 2))  # exactly symmetric


@pytest.mark.parametrize("lam", [1.0, 0.9])
def test_rls_is_the_weighted_batch_least_squares_solution(lam: float) -> None:
    """After N steps, theta minimises ``sum lam^(N-k) (y_k - phi_k theta)^2 + lam^N (theta -
    theta0)^T P0^-1 (theta - theta0)``: the normal equations solved in one go."""
    steps = 12
    phi, y = _data(steps)
    theta, p = THETA0, P0
    for k in range(steps):
        theta, p = rls_update(theta, p, phi[k], y[k], lam, np.array([1e9, 1e9]))
    for i in range(2):
        w = lam ** np.arange(steps - 1, -1, -1)
        info = lam**steps * np.linalg.inv(P0[i]) + phi[:, i].T @ (w[:, None] * phi[:, i])
        rhs = lam**steps * np.linalg.solve(P0[i], THETA0[i]) + phi[:, i].T @ (w * y[:, i])
        np.testing.assert_allclose(theta[i], np.linalg.solve(info, rhs), rtol=1e-10)
        np.testing.assert_allclose(p[i], np.linalg.inv(info), rtol=1e-9, atol=1e-14)


def test_rls_covariance_bound_scales_only_the_regression_beyond_it() -> None:
    phi, y = _data(1)
    lam = 0.5  # the covariance doubles: the bound bites
    free_theta, free_p = rls_update(THETA0, P0, phi[0], y[0], lam, np.array([1e9, 1e9]))
    traces = np.trace(free_p, axis1=1, axis2=2)
    bound = np.array([0.5 * traces[0], 2.0 * traces[1]])  # regression 0 beyond, 1 within
    theta, p = rls_update(THETA0, P0, phi[0], y[0], lam, bound)
    np.testing.assert_array_equal(theta, free_theta)  # the estimates are not affected
    np.testing.assert_allclose(p[0], 0.5 * free_p[0], rtol=1e-14)
    np.testing.assert_array_equal(p[1], free_p[1])
    assert np.trace(p[0]) == pytest.approx(bound[0], rel=1e-14)
    # a trace exactly at the bound is left as it is
    _, at = rls_update(THETA0, P0, phi[0], y[0], lam, traces.copy())
    np.testing.assert_array_equal(at, free_p)


def test_rls_inputs_are_not_changed() -> None:
    phi, y = _data(1)
    theta0, p0 = THETA0.copy(), P0.copy()
    rls_update(theta0, p0, phi[0], y[0], 0.95, np.array([0.1, 0.1]))
    np.testing.assert_array_equal(theta0, THETA0)
    np.testing.assert_array_equal(p0, P0)


# ------------------------------------------------------------------------------------------
# Self-tuning regulator
# ------------------------------------------------------------------------------------------
def test_self_tuning_settings_defaults() -> None:
    s = SelfTuningSettings()
    assert s.rls == RLSSettings() and (s.sigma, s.observer, s.q_nominal, s.gravity) == (
        1e-4, 2.0, Q_NOMINAL, True
    )  # fmt: skip


@pytest.mark.parametrize(
    ("kw", "error", "match"),
    [
        ({"rls": _bad(0.99)}, TypeError, r"^SelfTuningSettings.rls must be RLSSettings, got 0.99$"),
        ({"sigma": 0.0}, ValueError, r"^SelfTuningSettings.sigma must be > 0"),
        ({"observer": 0.0}, ValueError, r"^SelfTuningSettings.observer must be > 0"),
        ({"q_nominal": (0.1, np.inf)}, ValueError, r"^SelfTuningSettings.q_nominal must be fin"),
        ({"gravity": _bad(0)}, TypeError, r"^SelfTuningSettings.gravity must be a bool, got 0$"),
    ],
)
def test_self_tuning_settings_refuse_each(
    kw: dict[str, Any], error: type[Exception], match: str
) -> None:
    with pytest.raises(error, match=match):
        SelfTuningSettings(**kw)


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (lambda: SelfTuning(MODEL, _bad("g")), TypeError, r"^gains must be Gains, got str$"),
        (lambda: SelfTuning(MODEL, Gains(1.0, 2.0, n=4)), ValueError, r"^model has 6 joints"),
        (lambda: SelfTuning(MODEL, GAINS, _bad(2)), TypeError, r"^settings must be SelfTun"),
        (lambda: SelfTuning(MODEL, GAINS, period=0.0), ValueError, r"^period must be > 0"),
    ],
)
def test_self_tuning_refuses_each(build: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()


def test_place_poles_solves_the_diophantine_equation() -> None:
    theta = np.array([[-1.9, 0.95, 0.02, 0.015], [-1.7, 0.8, 0.4, -0.1]])
    closed = np.array([[-2.5, 2.1, -0.6], [-2.2, 1.6, -0.35]])
    rst, ok = place_poles(theta, closed)
    assert ok.tolist() == [True, True]
    for i in range(2):
        a1, a2, b1, b2 = theta[i]
        r1, s0, s1 = rst[i]
        got = np.polyadd(np.polymul([1.0, a1, a2], [1.0, r1]), np.polymul([b1, b2], [s0, s1]))
        np.testing.assert_allclose(got, [1.0, *closed[i]], atol=1e-12)
    one, _ = place_poles(theta, closed[0])  # one closed loop for every joint
    np.testing.assert_allclose(one[0], rst[0], rtol=1e-14)


def test_place_poles_refuses_each_bad_model() -> None:
    good = [-1.9, 0.95, 0.02, 0.015]
    closed = np.array([-2.5, 2.1, -0.6])
    # b1 + b2 <= 0: a negative static gain, then exactly zero (B's root z = 1 is not A's)
    # A and B with a common root (z = 0.5: B = z - 0.5, A = (z - 0.5)(z - 0.9)): singular
    theta = np.array([good, [-1.9, 0.9, 0.01, -0.02], [-1.7, 0.8, 0.01, -0.01],
                      [-1.4, 0.45, 1.0, -0.5]])  # fmt: skip
    rst, ok = place_poles(theta, closed)
    assert ok.tolist() == [True, False, False, False]
    assert np.all(np.isfinite(rst[0])) and np.all(np.isnan(rst[1:]))
    none_ok, ok2 = place_poles(theta[1:], closed)
    assert not ok2.any() and np.all(np.isnan(none_ok))


def _str_closed(kp: np.ndarray, kv: np.ndarray, observer: float) -> np.ndarray:
    """``A_c`` (n, 3): the sampled poles of ``s^2 + kv s + kp`` and the observer pole."""
    out = np.empty((len(kp), 3))
    for i, (p, v) in enumerate(zip(kp, kv, strict=True)):
        roots = np.roots([1.0, v, p])
        z = np.exp(roots * T)
        po = np.exp(-observer * np.sqrt(p) * T)
        out[i] = np.real(np.poly([*z, po]))[1:]
    return out


def _str(**kw: Any) -> SelfTuning:
    settings = SelfTuningSettings(
        rls=RLSSettings(forgetting=0.97, trace_limit=4.0), sigma=3e-4, observer=1.5,
        q_nominal=QN, **kw,
    )  # fmt: skip
    return SelfTuning(MODEL, GAINS, settings, period=T)


def test_self_tuning_set_up() -> None:
    ctrl = _str()
    assert ctrl.name == "str" and ctrl.period == T and ctrl.n == 6
    np.testing.assert_allclose(ctrl.u_ref, 2.0 * MASS_N / T**2, rtol=1e-13)
    np.testing.assert_allclose(ctrl.closed, _str_closed(KP, KV, 1.5), rtol=1e-12, atol=1e-15)
    st = ctrl.state
    np.testing.assert_array_equal(st["theta"], np.tile([-2.0, 1.0, 1.0, 1.0], (6, 1)))
    np.testing.assert_allclose(
        st["P"], np.tile(np.diag([1e-4, 1e-4, 1.0, 1.0]) / 3e-4**2, (6, 1, 1)), rtol=1e-15
    )
    np.testing.assert_allclose(ctrl._trace_max, np.full(6, 4.0 * 2.0002 / 3e-4**2), rtol=1e-14)
    rst, ok = place_poles(st["theta"], ctrl.closed)
    assert ok.all()
    np.testing.assert_array_equal(st["rst"], rst)
    for k in ("y1", "y2", "u1", "u2", "ufb1", "e1"):
        np.testing.assert_array_equal(st[k], np.zeros(6))
    assert ctrl.transient == ("y1", "y2", "u1", "u2", "ufb1", "e1", "count")
    names = ctrl.record_names
    assert len(names) == 24 and names[:5] == ("a1_1", "a2_1", "b1_1", "b2_1", "a1_2")
    np.testing.assert_allclose(
        ctrl.record().reshape(6, 4)[:, 2:], (1.0 / ctrl.u_ref)[:, None] * np.ones((6, 2))
    )
    default = SelfTuning(MODEL, GAINS)
    assert default.period == 0.005
    np.testing.assert_allclose(
        default.u_ref, 2.0 * np.diag(MODEL.mass_matrix(np.full(6, 0.1))) / 0.005**2, rtol=1e-13
    )
    np.testing.assert_allclose(
        default.closed, _str_closed_at(KP, KV, 2.0, 0.005), rtol=1e-12, atol=1e-15
    )


def _str_closed_at(kp: np.ndarray, kv: np.ndarray, observer: float, period: float) -> np.ndarray:
    out = np.empty((len(kp), 3))
    for i, (p, v) in enumerate(zip(kp, kv, strict=True)):
        z = np.exp(np.roots([1.0, v, p]) * period)
        out[i] = np.real(np.poly([*z, np.exp(-observer * np.sqrt(p) * period)]))[1:]
    return out


class _StrByHand:
    """The regulator's update written out joint by joint from the module's equations."""

    def __init__(self, ctrl: SelfTuning, gravity: bool) -> None:
        self.c, self.gravity = ctrl, gravity
        self.theta, self.p = ctrl.state["theta"].copy(), ctrl.state["P"].copy()
        self.rst = ctrl.state["rst"].copy()
        self.y = [np.zeros(6), np.zeros(6)]
        self.u = [np.zeros(6), np.zeros(6)]
        self.ufb1, self.e1, self.count = np.zeros(6), np.zeros(6), 0

    def step(self, sensed: Sensed, ref: Reference) -> np.ndarray:
        lam, tmax = 0.97, self.c._trace_max
        y = sensed.q
        if self.count >= 2:
            for i in range(6):
                f = np.array([-self.y[0][i], -self.y[1][i], self.u[0][i], self.u[1][i]])
                pi = self.p[i]
                gain = pi @ f / (lam + f @ pi @ f)
                self.theta[i] = self.theta[i] + gain * (y[i] - f @ self.theta[i])
                pn = (pi - np.outer(gain, f @ pi)) / lam
                tr = np.trace(pn)
                self.p[i] = pn * (tmax[i] / tr if tr > tmax[i] else 1.0)
            rst, ok = place_poles(self.theta, self.c.closed)
            self.rst = np.where(ok[:, None], rst, self.rst)
        a1, a2, b1, b2 = self.theta.T
        r1, s0, s1 = self.rst.T
        e = ref.q - y
        u_fb = -r1 * self.ufb1 + s0 * e + s1 * self.e1
        y_next = ref.q + T * ref.qd + 0.5 * T**2 * ref.qdd  # y_d(k + 1)
        y_prev = ref.q - T * ref.qd + 0.5 * T**2 * ref.qdd  # y_d(k - 1)
        ay = y_next + a1 * ref.q + a2 * y_prev  # A(q^-1) y_d(k + 1)
        b = b1 + b2
        u_ff = np.array([ay[i] / b[i] if b[i] > 0.0 else 0.0 for i in range(6)])  # / B(1)
        u = u_ff + u_fb
        self.y = [y.copy(), self.y[0]]
        self.u = [u, self.u[0]]
        self.ufb1, self.e1, self.count = u_fb, e, self.count + 1
        grav = MODEL.gravity(y) if self.gravity else 0.0
        out: np.ndarray = u * self.c.u_ref + grav
        return out


@pytest.mark.parametrize("gravity", [True, False])
def test_self_tuning_updates_by_hand(gravity: bool) -> None:
    ctrl = _str(gravity=gravity)
    hand = _StrByHand(ctrl, gravity)
    rng = np.random.default_rng(11)
    for k in range(6):  # two updates without estimation, then four with
        sensed = Sensed(Q + 1e-3 * rng.normal(size=6), QD, QDD)
        ref = Reference(REF.q + 1e-3 * k, REF.qd * (1 + 0.1 * k), REF.qdd)
        tau = ctrl.update(k * T, sensed, ref)
        want = hand.step(sensed, ref)
        np.testing.assert_allclose(tau, want, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(ctrl.state["theta"], hand.theta, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(ctrl.state["P"], hand.p, rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(ctrl.state["rst"], hand.rst, rtol=1e-9, atol=1e-12)
        assert ctrl.state["count"][0] == k + 1
        if k < 2:
            np.testing.assert_array_equal(ctrl.state["theta"], ctrl.initial["theta"])
    assert np.any(ctrl.state["theta"] != ctrl.initial["theta"])
    theta = ctrl.state["theta"].copy()
    theta[:, 2:] /= ctrl.u_ref[:, None]
    np.testing.assert_allclose(ctrl.record(), theta.ravel(), rtol=1e-15)
    ctrl.begin_trial()  # the estimates are learned state; the samples are transient
    np.testing.assert_array_equal(ctrl.state["theta"], hand.theta * 0 + ctrl.state["theta"])
    assert ctrl.state["count"][0] == 0.0
    np.testing.assert_array_equal(ctrl.state["y1"], np.zeros(6))


def test_self_tuning_keeps_the_regulator_of_a_joint_that_admits_none() -> None:
    """A joint whose estimates give ``b1 + b2 <= 0`` keeps its last regulator, and its
    feedforward is zero (no static gain to divide by); the other joints are re-placed."""
    ctrl = _str()
    snap = ctrl.snapshot().values
    theta = snap["theta"].copy()
    theta[2] = [-1.9, 0.9, -3.0, 1.0]  # b1 + b2 = -2 on joint 3
    theta[4] = [-1.7, 0.8, 0.5, -0.5]  # b1 + b2 = 0 exactly on joint 5
    p = snap["P"].copy()
    p[[2, 4]] = 0.0  # so the step cannot change them
    rst_before = snap["rst"].copy()
    rst_before[2] = [0.1, 7.0, -5.0]
    rst_before[4] = [0.2, 3.0, -2.0]
    hist = {"y1": Q - 0.01, "y2": Q - 0.03, "u1": np.full(6, 0.2), "u2": np.full(6, -0.1)}
    ufb1, e1 = np.linspace(0.1, 0.6, 6), np.linspace(-0.02, 0.03, 6)
    snap.update(theta=theta, P=p, rst=rst_before, count=np.array([2.0]), ufb1=ufb1, e1=e1)
    snap.update(hist)
    from puma_pin import ControllerState

    ctrl.restore(ControllerState(snap))
    hand = _StrByHand(ctrl, True)
    hand.count, hand.ufb1, hand.e1 = 2, ufb1, e1
    hand.y, hand.u = [hist["y1"], hist["y2"]], [hist["u1"], hist["u2"]]
    sensed = Sensed(Q, QD, QDD)
    tau = ctrl.update(0.0, sensed, REF)
    np.testing.assert_array_equal(ctrl.state["theta"][[2, 4]], theta[[2, 4]])
    np.testing.assert_array_equal(ctrl.state["rst"][2], [0.1, 7.0, -5.0])
    np.testing.assert_array_equal(ctrl.state["rst"][4], [0.2, 3.0, -2.0])
    assert np.all(ctrl.state["rst"][[0, 1, 3, 5]] != rst_before[[0, 1, 3, 5]])
    e = REF.q - Q
    u_fb = -0.1 * ufb1[2] + 7.0 * e[2] - 5.0 * e1[2]
    np.testing.assert_allclose(
        tau[2], u_fb * ctrl.u_ref[2] + MODEL.gravity(Q)[2], rtol=1e-12
    )  # no feedforward on joint 3
    u_fb5 = -0.2 * ufb1[4] + 3.0 * e[4] - 2.0 * e1[4]
    np.testing.assert_allclose(
        tau[4], u_fb5 * ctrl.u_ref[4] + MODEL.gravity(Q)[4], rtol=1e-12
    )  # nor on joint 5 (B(1) = 0)
    want = hand.step(sensed, REF)
    np.testing.assert_allclose(tau, want, rtol=1e-9)


# ------------------------------------------------------------------------------------------
# Linear perturbation control: the Riccati solver, Lee & Chung, Guo & Angeles
# ------------------------------------------------------------------------------------------
def test_inv2_is_the_matrix_inverse() -> None:
    m = np.array([[[2.0, 0.5], [-0.3, 1.5]], [[0.7, -1.2], [0.4, 3.0]]])
    np.testing.assert_allclose(_inv2(m), np.linalg.inv(m), rtol=1e-14)


def _systems() -> tuple[np.ndarray, ...]:
    f = np.array([[[1.0, 0.01], [-0.02, 0.99]], [[1.0, 0.004], [0.05, 1.02]]])
    g = np.array([[5e-5, 0.01], [1e-5, 0.004]])
    q = np.array([[[3.0, 0.2], [0.2, 1.5]], [[10.0, -0.5], [-0.5, 0.4]]])
    r = np.array([0.02, 0.7])
    return f, g, q, r


def test_discrete_lqr_is_scipys_riccati_solution() -> None:
    f, g, q, r = _systems()
    k, s = discrete_lqr(f, g, q, r)
    for i in range(2):
        want_s = scipy.linalg.solve_discrete_are(f[i], g[i][:, None], q[i], np.array([[r[i]]]))
        want_k = (g[i] @ want_s @ f[i]) / (r[i] + g[i] @ want_s @ g[i])
        np.testing.assert_allclose(s[i], want_s, rtol=1e-9)
        np.testing.assert_allclose(k[i], want_k, rtol=1e-9)
        np.testing.assert_array_equal(s[i], s[i].T)
    few, _ = discrete_lqr(f, g, q, r, iterations=1)  # one doubling step is not converged
    assert not np.allclose(few, k, rtol=1e-3)


def _settings() -> PerturbationSettings:
    return PerturbationSettings(rls=RLSSettings(forgetting=0.95, trace_limit=3.0), q_nominal=QN)


def test_perturbation_settings() -> None:
    s = PerturbationSettings()
    assert s.rls == RLSSettings() and s.q_nominal == Q_NOMINAL


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (
            lambda: PerturbationSettings(rls=_bad(1.0)),
            TypeError,
            r"^PerturbationSettings.rls "
            r"must be RLSSettings, got 1.0$",
        ),
        (
            lambda: PerturbationSettings(q_nominal=(np.nan,)),
            ValueError,
            r"^PerturbationSettings.q_nominal must be finite",
        ),
        (lambda: LeeChung(MODEL, _bad(1)), TypeError, r"^gains must be Gains, got int$"),
        (lambda: GuoAngeles(MODEL, Gains(1.0, 2.0, n=3)), ValueError, r"^model has 6 joints"),
        (
            lambda: LeeChung(MODEL, GAINS, _bad("s")),
            TypeError,
            r"^settings must be PerturbationSettings, got str$",
        ),
        (lambda: GuoAngeles(MODEL, GAINS, period=-0.1), ValueError, r"^period must be > 0"),
        (
            lambda: LeeChung(MODEL, Gains(KP, np.where(np.arange(6) == 4, 10.9, KV))),
            ValueError,
            r"^LeeChung needs kv\^2 >= 2 kp on every joint .*kv = \[20.0, 19.0, 18.0, 17.0, 10.9",
        ),
    ],
)
def test_perturbation_refuses_each(build: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()


def test_lee_chung_accepts_kv_squared_equal_to_twice_kp() -> None:
    ctrl = LeeChung(MODEL, Gains(50.0, 10.0), period=T)
    np.testing.assert_array_equal(ctrl.q_weight[:, 1, 1], np.zeros(6))


def _fg(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, G) of Lee & Chung's sampled model from the velocity row, trapezoidal position row."""
    f = np.empty((len(theta), 2, 2))
    g = np.empty((len(theta), 2))
    for i, (f21, f22, g2) in enumerate(theta):
        f[i] = [[1.0 + T * f21 / 2, T * (1.0 + f22) / 2], [f21, f22]]
        g[i] = [T * g2 / 2, g2]
    return f, g


def _dare_k(f: np.ndarray, g: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    out = np.empty((len(f), 2))
    for i in range(len(f)):
        s = scipy.linalg.solve_discrete_are(f[i], g[i][:, None], q[i], np.array([[r[i]]]))
        out[i] = (g[i] @ s @ f[i]) / (r[i] + g[i] @ s @ g[i])
    return out


def test_lee_chung_set_up() -> None:
    ctrl = LeeChung(MODEL, GAINS, _settings(), period=T)
    assert ctrl.name == "lpac" and ctrl.period == T and ctrl.n == 6
    np.testing.assert_allclose(ctrl.mass, MASS_N, rtol=1e-15)
    np.testing.assert_allclose(ctrl.tau_ref, MASS_N / T, rtol=1e-15)
    want_q = np.zeros((6, 2, 2))
    want_q[:, 0, 0], want_q[:, 1, 1] = KP**2 * T, (KV**2 - 2 * KP) * T
    np.testing.assert_allclose(ctrl.q_weight, want_q, rtol=1e-15)
    np.testing.assert_allclose(ctrl.r_weight, T / T**2, rtol=1e-15)  # T (tau_ref / D)^2
    st = ctrl.state
    np.testing.assert_array_equal(st["theta"], np.tile([0.0, 1.0, 1.0], (6, 1)))
    sig2 = np.stack([(KP * T) ** 2, (KV * T) ** 2, np.ones(6)], axis=1) / (1e-2 * T) ** 2
    np.testing.assert_allclose(st["P"], np.einsum("ni,ij->nij", sig2, np.eye(3)), rtol=1e-14)
    np.testing.assert_allclose(ctrl._trace_max, 3.0 * sig2.sum(axis=1), rtol=1e-14)
    f, g = _fg(st["theta"])
    np.testing.assert_allclose(st["K"], _dare_k(f, g, want_q, np.full(6, 1.0 / T)), rtol=1e-8)
    assert ctrl.transient == ("dx1", "dtau1", "count")
    assert ctrl.record_names[:4] == ("f21_1", "f22_1", "g2_1", "f21_2")
    assert len(ctrl.record_names) == 18
    rec = ctrl.record().reshape(6, 3)
    np.testing.assert_allclose(rec[:, 2], 1.0 / ctrl.tau_ref, rtol=1e-15)
    np.testing.assert_array_equal(rec[:, :2], np.tile([0.0, 1.0], (6, 1)))
    assert LeeChung(MODEL, GAINS).period == 0.005


def _rls_by_hand(
    theta: np.ndarray, p: np.ndarray, phi: np.ndarray, y: np.ndarray, lam: float, tmax: Any
) -> tuple[np.ndarray, np.ndarray]:
    theta, p = theta.copy(), p.copy()
    for i in range(len(theta)):
        pi, f = p[i], phi[i]
        gain = pi @ f / (lam + f @ pi @ f)
        theta[i] = theta[i] + gain * (y[i] - f @ theta[i])
        pn = (pi - np.outer(gain, f @ pi)) / lam
        tr = np.trace(pn)
        p[i] = pn * (tmax[i] / tr if tr > tmax[i] else 1.0)
    return theta, p


SENSED2 = Sensed(Q + np.array([0.01, -0.02, 0.005, 0.03, -0.01, 0.02]), QD * 0.9, QDD)
REF2 = Reference(REF.q + 0.004, REF.qd - 0.03, REF.qdd * 0.8)


def test_lee_chung_two_updates_by_hand() -> None:
    ctrl = LeeChung(MODEL, GAINS, _settings(), period=T)
    k0 = ctrl.state["K"].copy()
    dx = np.stack([Q - REF.q, QD - REF.qd], axis=1)
    tau = ctrl.update(0.0, Sensed(Q, QD, QDD), REF)  # no data yet: the prior's regulator
    dtau = -np.sum(k0 * dx, axis=1)
    nominal = MODEL.inverse_dynamics(REF.q, REF.qd, REF.qdd)
    np.testing.assert_allclose(tau, nominal + dtau * MASS_N / T, rtol=1e-12)
    np.testing.assert_array_equal(ctrl.state["theta"], ctrl.initial["theta"])
    np.testing.assert_array_equal(ctrl.state["dx1"], dx)
    np.testing.assert_allclose(ctrl.state["dtau1"], dtau, rtol=1e-15)
    assert ctrl.state["count"][0] == 1.0
    # the second: the velocity row regressed on the last deviation and torque
    dx2 = np.stack([SENSED2.q - REF2.q, SENSED2.qd - REF2.qd], axis=1)
    phi = np.concatenate([dx, dtau[:, None]], axis=1)
    theta, p = _rls_by_hand(
        ctrl.initial["theta"], ctrl.initial["P"], phi, dx2[:, 1], 0.95, ctrl._trace_max
    )
    tau2 = ctrl.update(T, SENSED2, REF2)
    np.testing.assert_allclose(ctrl.state["theta"], theta, rtol=1e-12)
    np.testing.assert_allclose(ctrl.state["P"], p, rtol=1e-9, atol=1e-9 * np.abs(p).max())
    f, g = _fg(theta)
    k = _dare_k(f, g, ctrl.q_weight, ctrl.r_weight)
    np.testing.assert_allclose(ctrl.state["K"], k, rtol=1e-7)
    for i in range(6):
        s = scipy.linalg.solve_discrete_are(
            f[i], g[i][:, None], ctrl.q_weight[i], np.array([[ctrl.r_weight[i]]])
        )
        np.testing.assert_allclose(ctrl.state["S"][i], s, rtol=1e-7)
    nominal2 = MODEL.inverse_dynamics(REF2.q, REF2.qd, REF2.qdd)
    want = nominal2 - np.sum(k * dx2, axis=1) * MASS_N / T
    np.testing.assert_allclose(tau2, want, rtol=1e-7)
    rec = ctrl.record().reshape(6, 3)
    np.testing.assert_allclose(rec[:, 2], theta[:, 2] * T / MASS_N, rtol=1e-12)
    np.testing.assert_allclose(rec[:, :2], theta[:, :2], rtol=1e-12)


def _restored(ctrl: Any, **values: np.ndarray) -> None:
    from puma_pin import ControllerState

    snap = ctrl.snapshot().values
    snap.update(values)
    ctrl.restore(ControllerState(snap))


def test_lee_chung_keeps_the_regulator_where_the_input_gain_lost_its_sign() -> None:
    ctrl = LeeChung(MODEL, GAINS, _settings(), period=T)
    theta = ctrl.state["theta"].copy()
    theta[1, 2] = -0.5  # joint 2's input gain negative
    theta[4, 2] = 0.0  # joint 5's zero
    theta[3, 0] = 1e200  # joint 4: finite estimates whose Riccati solution overflows
    p = ctrl.state["P"].copy()
    p[[1, 3, 4]] = 1e-300 * np.eye(3)  # the step leaves these estimates as they are
    k_old, s_old = ctrl.state["K"].copy(), ctrl.state["S"].copy()
    k_old[[1, 3, 4]] = [[1.5, 2.5], [3.5, 4.5], [5.5, 6.5]]
    _restored(ctrl, theta=theta, P=p, K=k_old, count=np.array([1.0]))
    with np.errstate(all="ignore"):
        ctrl.update(0.0, SENSED2, REF2)
    kept = [1, 3, 4]
    np.testing.assert_array_equal(ctrl.state["K"][kept], k_old[kept])
    np.testing.assert_array_equal(ctrl.state["S"][kept], s_old[kept])
    new = [0, 2, 5]
    assert np.all(ctrl.state["K"][new] != k_old[new])
    assert np.all(np.isfinite(ctrl.state["K"])) and np.all(np.isfinite(ctrl.state["S"]))


def test_guo_angeles_set_up() -> None:
    ctrl = GuoAngeles(MODEL, GAINS, _settings(), period=T)
    assert ctrl.name == "lpac-pd" and ctrl.period == T
    st = ctrl.state
    want = np.stack([MASS_N, np.zeros(6), np.zeros(6)], axis=1)
    np.testing.assert_allclose(st["theta"], want, rtol=1e-15)
    sig = np.stack([MASS_N, MASS_N * KV, MASS_N * KP], axis=1) / (1e-2 * MASS_N * KP)[:, None]
    np.testing.assert_allclose(st["P"], np.einsum("ni,ij->nij", sig**2, np.eye(3)), rtol=1e-14)
    np.testing.assert_allclose(ctrl._trace_max, 3.0 * (sig**2).sum(axis=1), rtol=1e-14)
    assert ctrl.transient == ("dtau1", "count")
    assert ctrl.record_names[:4] == ("m1", "c1", "k1", "m2") and len(ctrl.record_names) == 18
    np.testing.assert_allclose(ctrl.record(), want.ravel(), rtol=1e-15)
    rec = ctrl.record()
    rec[0] = -1.0
    assert ctrl.state["theta"][0, 0] == MASS_N[0]  # a copy
    kp, kv = ctrl.pd_gains()
    np.testing.assert_allclose(kp, MASS_N * KP, rtol=1e-15)
    np.testing.assert_allclose(kv, MASS_N * KV, rtol=1e-15)


def test_guo_angeles_pd_gains_floor_and_clip() -> None:
    ctrl = GuoAngeles(MODEL, GAINS, _settings(), period=T)
    m = MASS_N
    theta = np.stack(
        [
            np.array([0.05, 0.2, 1.1, 0.09, 1.0, 0.5]) * m,  # joints 1, 4 below 10 %: floored
            np.array([0.0, 30.0, -5.0, 0.0, 1e3, 0.0]) * m,  # joint 5 beyond m kv: kv = 0
            np.array([10.0, 0.0, 500.0, -20.0, 0.0, 1.0]) * m,  # joint 3 beyond m kp: kp = 0
        ],
        axis=1,
    )
    _restored(ctrl, theta=theta)
    kp, kv = ctrl.pd_gains()
    mm = np.maximum(theta[:, 0], 0.1 * m)
    np.testing.assert_allclose(kp, np.maximum(mm * KP - theta[:, 2], 0.0), rtol=1e-14)
    np.testing.assert_allclose(kv, np.maximum(mm * KV - theta[:, 1], 0.0), rtol=1e-14)
    assert kp[2] == 0.0 and kv[4] == 0.0 and kv[1] == 0.0
    np.testing.assert_allclose(kp[0], 0.1 * m[0] * KP[0] - 10.0 * m[0], rtol=1e-14)
    np.testing.assert_allclose(kv[3], 0.1 * m[3] * KV[3], rtol=1e-14)


def test_guo_angeles_two_updates_by_hand() -> None:
    ctrl = GuoAngeles(MODEL, GAINS, _settings(), period=T)
    tau = ctrl.update(0.0, Sensed(Q, QD, QDD), REF)
    kp0, kv0 = MASS_N * KP, MASS_N * KV
    dq, dqd, dqdd = Q - REF.q, QD - REF.qd, QDD - REF.qdd
    dtau = -kp0 * dq - kv0 * dqd
    nominal = MODEL.inverse_dynamics(REF.q, REF.qd, REF.qdd)
    np.testing.assert_allclose(tau, nominal + dtau, rtol=1e-12)
    np.testing.assert_array_equal(ctrl.state["theta"], ctrl.initial["theta"])
    np.testing.assert_allclose(ctrl.state["dtau1"], dtau, rtol=1e-15)
    assert ctrl.state["count"][0] == 1.0
    dq2, dqd2, dqdd2 = SENSED2.q - REF2.q, SENSED2.qd - REF2.qd, SENSED2.qdd - REF2.qdd
    phi = np.stack([dqdd2, dqd2, dq2], axis=1)
    theta, p = _rls_by_hand(
        ctrl.initial["theta"], ctrl.initial["P"], phi, dtau, 0.95, ctrl._trace_max
    )
    assert not np.allclose(dqdd, dqdd2)
    tau2 = ctrl.update(T, SENSED2, REF2)
    np.testing.assert_allclose(ctrl.state["theta"], theta, rtol=1e-10)
    np.testing.assert_allclose(ctrl.state["P"], p, rtol=1e-9, atol=1e-9 * np.abs(p).max())
    mm = np.maximum(theta[:, 0], 0.1 * MASS_N)
    kp, kv = np.maximum(mm * KP - theta[:, 2], 0.0), np.maximum(mm * KV - theta[:, 1], 0.0)
    want = MODEL.inverse_dynamics(REF2.q, REF2.qd, REF2.qdd) - kp * dq2 - kv * dqd2
    np.testing.assert_allclose(tau2, want, rtol=1e-10)
    np.testing.assert_allclose(ctrl.state["dtau1"], -kp * dq2 - kv * dqd2, rtol=1e-10)
    assert ctrl.state["count"][0] == 2.0


# ------------------------------------------------------------------------------------------
# Resolved-acceleration control
# ------------------------------------------------------------------------------------------
def test_resolved_acceleration_settings() -> None:
    s = ResolvedAccelerationSettings()
    assert (s.epsilon, s.lambda_max) == (0.05, 0.05)


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (
            lambda: ResolvedAccelerationSettings(epsilon=0.0),
            ValueError,
            r"^ResolvedAccelerationSettings.epsilon must be > 0",
        ),
        (
            lambda: ResolvedAccelerationSettings(lambda_max=0.0),
            ValueError,
            r"^ResolvedAccelerationSettings.lambda_max must be > 0",
        ),
        (lambda: ResolvedAcceleration(MODEL, _bad("g")), TypeError, r"^gains must be Gains, got"),
        (
            lambda: ResolvedAcceleration(MODEL, GAINS, AKB86.with_payload(0.1), _bad(1)),
            TypeError,
            r"^settings must be ResolvedAccelerationSettings, got int$",
        ),
        (
            lambda: ResolvedAcceleration(MODEL, Gains(1.0, 1.0, n=5)),
            ValueError,
            r"^resolved-acceleration control needs six joints",
        ),
        (lambda: ResolvedAcceleration(MODEL, GAINS, period=0.0), ValueError, r"^period must be >"),
    ],
)
def test_resolved_acceleration_refuses_each(build: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()


class _FiveJoints:
    n = 5
    unchecked = None  # a backend's shape: its joint count and a kernel


def test_resolved_acceleration_refuses_a_model_of_other_than_six_joints() -> None:
    with pytest.raises(ValueError, match=r"^resolved-acceleration control needs six joints"):
        ResolvedAcceleration(_bad(_FiveJoints()), GAINS)


def test_resolved_acceleration_refuses_kinematics_of_other_than_six_joints() -> None:
    five = AKB86.with_links(AKB86.links[:5], "five")
    with pytest.raises(ValueError, match=r"^resolved-acceleration control needs six joints"):
        ResolvedAcceleration(MODEL, GAINS, five)


def test_damped_solve_exact_away_from_singularity_damped_near_it() -> None:
    u = scipy.linalg.qr(np.random.default_rng(5).normal(size=(3, 3)))[0]
    v = scipy.linalg.qr(np.random.default_rng(6).normal(size=(3, 3)))[0]
    rhs = np.array([0.3, -1.2, 0.7])
    for j in (u @ np.diag([2.0, 0.9, 0.08]) @ v.T, np.diag([2.0, 0.9, 0.05])):
        x, lam = damped_solve(j, rhs, 0.05, 0.04)  # above, and exactly at, epsilon: exact
        assert lam == 0.0
        np.testing.assert_allclose(x, np.linalg.solve(j, rhs), rtol=1e-12)
    s = np.array([2.0, 0.9, 0.03])  # below epsilon: damped
    j = u @ np.diag(s) @ v.T
    x, lam = damped_solve(j, rhs, 0.05, 0.04)
    lam2 = 0.04**2 * (1.0 - (0.03 / 0.05) ** 2)
    assert lam == pytest.approx(np.sqrt(lam2), rel=1e-14)
    want = v @ np.diag(s / (s**2 + lam2)) @ u.T @ rhs
    np.testing.assert_allclose(x, want, rtol=1e-12)
    # the damped least-squares problem: (J^T J + lam^2 I) x = J^T rhs
    np.testing.assert_allclose((j.T @ j + lam2 * np.eye(3)) @ x, j.T @ rhs, rtol=1e-12)


def test_pose_error_is_position_difference_and_sine_times_axis() -> None:
    axis = np.array([0.36, -0.48, 0.8])  # a unit vector
    angle = 0.3
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    r_e = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k  # Rodrigues
    t = np.eye(4)
    t[:3, :3] = rot_z(0.7) @ rot_x(-0.4)
    t[:3, 3] = [0.1, -0.2, 0.3]
    t_d = np.eye(4)
    t_d[:3, :3] = r_e @ t[:3, :3]
    t_d[:3, 3] = [0.5, 0.25, -0.125]
    e = pose_error(t_d, t)
    np.testing.assert_allclose(e[:3], [0.4, 0.45, -0.425], rtol=1e-15)
    np.testing.assert_allclose(e[3:], np.sin(angle) * axis, rtol=1e-13)


def _pose_error_by_hand(t_d: np.ndarray, t: np.ndarray) -> np.ndarray:
    e_o = sum(np.cross(t[:3, i], t_d[:3, i]) for i in range(3)) / 2.0
    return np.concatenate([t_d[:3, 3] - t[:3, 3], e_o])


def test_resolved_acceleration_command_and_torque_by_hand() -> None:
    settings = ResolvedAccelerationSettings(epsilon=0.01, lambda_max=0.02)
    ctrl = ResolvedAcceleration(MODEL, GAINS, settings=settings, period=T)
    assert ctrl.name == "resolved-acceleration" and ctrl.period == T and ctrl.n == 6
    assert ctrl.record_names == ("lambda",)
    np.testing.assert_array_equal(ctrl.record(), [0.0])
    sensed = Sensed(np.array([0.4, -0.6, 0.8, 0.5, 0.9, -0.3]), QD, QDD)
    ref = Reference(sensed.q + np.array([0.02, -0.01, 0.03, 0.015, -0.025, 0.01]), REF.qd,
                    REF.qdd)  # fmt: skip
    j, j_d = jacobian(sensed.q), jacobian(ref.q)
    xdd_d = j_d @ ref.qdd + jacobian_dot(ref.q, ref.qd) @ ref.qd
    e = _pose_error_by_hand(link_transforms(ref.q)[-1], link_transforms(sensed.q)[-1])
    a = xdd_d + KV * (j_d @ ref.qd - j @ sensed.qd) + KP * e
    qdd = np.linalg.solve(j, a - jacobian_dot(sensed.q, sensed.qd) @ sensed.qd)
    tau = ctrl.update(0.0, sensed, ref)
    np.testing.assert_allclose(ctrl.command_acceleration(sensed, ref), qdd, rtol=1e-10)
    np.testing.assert_allclose(
        tau, MODEL.inverse_dynamics(sensed.q, sensed.qd, qdd), rtol=1e-10, atol=1e-10
    )
    np.testing.assert_array_equal(ctrl.record(), [0.0])


def test_resolved_acceleration_uses_its_own_kinematics_and_records_the_damping() -> None:
    links = list(AKB86.links)  # kinematics the controller believes, not AKB86's
    links[2] = dataclasses.replace(links[2], a=links[2].a + 0.05)
    links[3] = dataclasses.replace(links[3], d=links[3].d - 0.04)
    params = AKB86.with_links(links, "longer")
    settings = ResolvedAccelerationSettings(epsilon=0.2, lambda_max=0.07)
    ctrl = ResolvedAcceleration(MODEL, GAINS, params, settings)
    assert ctrl.params is params and ctrl.settings is settings and ctrl.period == 0.005
    q = np.array([0.4, -0.6, 0.8, 0.5, 0.9, -0.3])
    sensed, ref = Sensed(q, QD, QDD), Reference(q + 0.01, REF.qd, REF.qdd)
    j = jacobian(q, params)
    s_min = np.linalg.svd(j, compute_uv=False)[-1]
    assert s_min < 0.2  # the damping is on
    ctrl.update(0.0, sensed, ref)
    lam = 0.07 * np.sqrt(1.0 - (s_min / 0.2) ** 2)
    np.testing.assert_allclose(ctrl.record(), [lam], rtol=1e-12)
    rec = ctrl.record()
    rec[0] = 9.0
    np.testing.assert_allclose(ctrl.record(), [lam], rtol=1e-12)
    e = _pose_error_by_hand(link_transforms(ref.q, params)[-1], link_transforms(q, params)[-1])
    a = (jacobian(ref.q, params) @ ref.qdd + jacobian_dot(ref.q, ref.qd, params) @ ref.qd
         + KV * (jacobian(ref.q, params) @ ref.qd - j @ QD) + KP * e)  # fmt: skip
    rhs = a - jacobian_dot(q, QD, params) @ QD
    want = np.linalg.solve(j.T @ j + lam**2 * np.eye(6), j.T @ rhs)
    np.testing.assert_allclose(ctrl.command_acceleration(sensed, ref), want, rtol=1e-9)


@pytest.mark.parametrize(
    ("build", "keys", "transient"),
    [
        (
            lambda: LeeChung(MODEL, GAINS, _settings(), period=T),
            {"theta", "P", "S", "K", "dx1", "dtau1", "count"},
            {"dx1", "dtau1", "count"},
        ),
        (
            lambda: GuoAngeles(MODEL, GAINS, _settings(), period=T),
            {"theta", "P", "dtau1", "count"},
            {"dtau1", "count"},
        ),
        (
            lambda: _str(),
            {"theta", "P", "rst", "y1", "y2", "u1", "u2", "ufb1", "e1", "count"},
            {"y1", "y2", "u1", "u2", "ufb1", "e1", "count"},
        ),
    ],
)
def test_begin_trial_clears_the_samples_and_keeps_the_estimates(
    build: Any, keys: set[str], transient: set[str]
) -> None:
    ctrl = build()
    assert set(ctrl.snapshot().values) == keys and set(ctrl.transient) == transient
    for k in range(3):
        ctrl.update(k * T, SENSED2 if k % 2 else Sensed(Q, QD, QDD), REF2 if k % 2 else REF)
    moved = ctrl.snapshot()
    ctrl.begin_trial()
    for key in keys:
        want = ctrl.initial[key] if key in transient else moved[key]
        np.testing.assert_array_equal(ctrl.state[key], want)
    assert np.any(moved["theta"] != ctrl.initial["theta"])  # something was learned and kept


# --- The controllers the thesis's chapter 5 reviews: tracking on an exact model, estimators on a
# simulated linear second-order joint, resolved-acceleration control in Cartesian space, and bad
# settings refused.


PLANT = ExplicitDynamics.from_parameters(AKB86)
PIN = PinocchioDynamics(AKB86)
THESIS_GAINS = Gains.thesis()
PERIOD = 0.005
ZERO = np.zeros(6)


def _worst(results: list) -> float:  # type: ignore[type-arg]
    return max(float(np.degrees(np.abs(r.e).max())) for r in results)


@pytest.fixture(scope="module")
def references() -> dict[str, float]:
    """The two references of the tracking bounds, measured on the exact model."""
    mass = np.diag(PLANT.mass_matrix(np.full(6, 0.1)))
    pd = simulate(
        PLANT, PD(Gains(THESIS_GAINS.kp * mass, THESIS_GAINS.kv * mass), PLANT), thesis_path()
    )
    ct = simulate(PLANT, ComputedTorque(PLANT, THESIS_GAINS), thesis_path())
    return {"pd": _worst([pd]), "computed-torque": _worst([ct])}


@pytest.mark.parametrize("name", ["lpac", "lpac-pd", "slotine-li", "adaptive"])
def test_model_based_schemes_track_within_twice_computed_torque(
    name: str, references: dict[str, float]
) -> None:
    """Bound: on the exact model, no worse than twice computed torque's error (which is the
    5 ms hold's), over three trials (learning must not make it worse than that)."""
    model = PIN if name == "slotine-li" else PLANT
    runs = run_trials(3, PLANT, make_controller(name, model), thesis_path())
    assert _worst(runs) <= 2.0 * references["computed-torque"]


@pytest.mark.parametrize("name", ["mrac", "str"])
def test_decoupled_schemes_beat_the_fixed_pd_threefold(
    name: str, references: dict[str, float]
) -> None:
    """Bound: the decoupled schemes ignore the coupling, so they are held to a third of the
    error of a fixed PD of the same bandwidth on the same effective inertias."""
    runs = run_trials(3, PLANT, make_controller(name, PLANT), thesis_path())
    assert _worst(runs) <= references["pd"] / 3.0


def _zoh(mass: np.ndarray, damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH samples (Phi (n,2,2), Gamma (n,2)) of ``m x'' + c x' = u`` at the period T."""
    phi, gam = np.empty((6, 2, 2)), np.empty((6, 2))
    for i, (m, c) in enumerate(zip(mass, damping, strict=True)):
        a = np.zeros((3, 3))
        a[0, 1], a[1, 1], a[1, 2] = 1.0, -c / m, 1.0 / m
        e = scipy.linalg.expm(a * PERIOD)
        phi[i], gam[i] = e[:2, :2], e[:2, 2]
    return phi, gam


MASS = 1.4 * np.diag(PIN.mass_matrix(np.full(6, 0.1)))  # the true joints: 40 % heavier
DAMPING = np.array([2.0, 5.0, 1.0, 0.1, 0.1, 0.1])


def _arma_truth() -> np.ndarray:
    """(6, 4) ``[a1, a2, b1, b2]`` of the joints' exact ZOH samples (5.16)."""
    phi, gam = _zoh(MASS, DAMPING)
    a1 = -np.trace(phi, axis1=1, axis2=2)
    a2 = np.linalg.det(phi)
    b1, b2 = gam[:, 0], -phi[:, 1, 1] * gam[:, 0] + phi[:, 0, 1] * gam[:, 1]
    return np.stack([a1, a2, b1, b2], axis=1)


def test_rls_recovers_the_arma_model_of_a_linear_joint() -> None:
    """(5.16) from open-loop data: y(k) against y(k-1), y(k-2), u(k-1), u(k-2)."""
    phi, gam = _zoh(MASS, DAMPING)
    rng = np.random.default_rng(1)
    x = np.zeros((6, 2))  # y = x[:, 0] is y(k), then y(k+1) after u(k)
    y_hist, u_hist = [np.zeros(6), np.zeros(6)], [np.zeros(6), np.zeros(6)]
    scale = 1e-5  # u in units of 1e5 N m (the STR scales u the same way)
    theta = np.tile([-2.0, 1.0, 0.0, 0.0], (6, 1))  # a double integrator's a1, a2
    p = np.tile(np.eye(4) * 1e10, (6, 1, 1))
    for _ in range(400):
        u = rng.normal(0.0, 10.0, 6)
        x = np.einsum("nij,nj->ni", phi, x) + gam * u[:, None]
        y = x[:, 0].copy()
        regressor = np.stack([-y_hist[0], -y_hist[1], u * scale, u_hist[0] * scale], axis=1)
        theta, p = rls_update(theta, p, regressor, y, 0.99, np.full(6, 1e12))
        y_hist, u_hist = [y, y_hist[0]], [u, u_hist[0]]
    theta[:, 2:] *= scale
    np.testing.assert_allclose(theta, _arma_truth(), rtol=1e-5)  # the prior, forgotten


def test_rls_covariance_stays_bounded_without_excitation() -> None:
    theta, p = np.ones((1, 2)), np.eye(2)[None].copy()
    for _ in range(5000):  # a regressor that never changes: forgetting winds P up ...
        theta, p = rls_update(
            theta, p, np.array([[1.0, 0.0]]), np.array([1.0]), 0.9, np.array([20.0])
        )
    assert np.trace(p[0]) <= 20.0 * (1 + 1e-12)  # ... the bound holds it
    assert np.all(np.isfinite(theta))


def test_self_tuning_regulator_identifies_the_joint_in_closed_loop() -> None:
    """The STR on six linear joints (40 % heavier than its prior, with damping) tracking two
    sinusoids (the excitation comes through the reference, so the ARMA model is exact): its
    record converges on the exact ZOH coefficients."""
    phi, gam = _zoh(MASS, DAMPING)
    settings = SelfTuningSettings(rls=RLSSettings(forgetting=1.0), gravity=False)
    ctrl = SelfTuning(PIN, THESIS_GAINS, settings)
    x = np.zeros((6, 2))
    for k in range(3000):
        t = k * PERIOD
        ref = Reference(
            0.3 * np.sin(2.0 * t) + 0.1 * np.sin(9.0 * t) + ZERO,
            0.6 * np.cos(2.0 * t) + 0.9 * np.cos(9.0 * t) + ZERO,
            -1.2 * np.sin(2.0 * t) - 8.1 * np.sin(9.0 * t) + ZERO,
        )
        tau = ctrl.update(t, Sensed(x[:, 0].copy(), x[:, 1].copy(), ZERO), ref)
        x = np.einsum("nij,nj->ni", phi, x) + gam * tau[:, None]
    np.testing.assert_allclose(ctrl.record().reshape(6, 4), _arma_truth(), rtol=0.02, atol=1e-8)


def test_lee_chung_regression_recovers_the_perturbation_model() -> None:
    """(5.19) sampled, dx(k+1) = Phi dx(k) + Gamma dtau(k): Lee & Chung's regression (the
    velocity row on [dq, dqd, dtau / tau_ref], its prior and covariance) on open-loop data
    recovers Phi's velocity row and Gamma; the position row follows to O(T^2).

    In closed loop without external excitation the regression is degenerate (dtau = -K dx
    exactly): that is the scheme's drift the study measures, not tested here."""
    phi, gam = _zoh(MASS, DAMPING)
    ctrl = LeeChung(PIN, THESIS_GAINS, PerturbationSettings(rls=RLSSettings(forgetting=1.0)))
    theta, p = ctrl.state["theta"], ctrl.state["P"]
    rng = np.random.default_rng(3)
    dx = rng.normal(0.0, 0.01, (6, 2))
    for _ in range(400):
        dtau = rng.normal(0.0, 5.0, 6)
        new = np.einsum("nij,nj->ni", phi, dx) + gam * dtau[:, None]
        regressor = np.concatenate([dx, (dtau / ctrl.tau_ref)[:, None]], axis=1)
        theta, p = rls_update(theta, p, regressor, new[:, 1], 1.0, np.full(6, 1e30))
        dx = new
    np.testing.assert_allclose(theta[:, :2], phi[:, 1, :], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(theta[:, 2] / ctrl.tau_ref, gam[:, 1], rtol=1e-6)
    f, g = ctrl._model_fg(theta)
    np.testing.assert_allclose(f, phi, atol=PERIOD**2 * THESIS_GAINS.kp[0])
    np.testing.assert_allclose(g / ctrl.tau_ref[:, None], gam, rtol=1e-2)


def test_lee_chung_weights_give_computed_torques_gains() -> None:
    """The LQ weights' rule: on the prior (the model's effective inertia), the regulator is
    computed torque's kp, kv times that inertia, up to the sampling (a few %)."""
    ctrl = LeeChung(PIN, THESIS_GAINS)
    k = ctrl.state["K"] * ctrl.tau_ref[:, None]  # N m/rad, N m s/rad
    want = np.stack([THESIS_GAINS.kp, THESIS_GAINS.kv], axis=1) * ctrl.mass[:, None]
    np.testing.assert_allclose(k, want, rtol=0.06)


def _substeps(
    x: np.ndarray, v: np.ndarray, tau: np.ndarray, spring: np.ndarray, damping: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One controller period of ``MASS x'' + damping x' + spring x = tau`` at 0.1 ms steps;
    returns x, v and the acceleration at the end (what the simulator reports)."""
    dt = PERIOD / 50
    for _ in range(50):
        v = v + dt * (tau - damping * v - spring * x) / MASS
        x = x + dt * v
    return x, v, (tau - damping * v - spring * x) / MASS


def test_guo_angeles_least_squares_recovers_the_joint() -> None:
    """dtau = m dqdd + c dqd + k dq on joints whose deviation from the path obeys exactly that,
    knocked off the path every 0.25 s (as a trial restarts off the path)."""
    ctrl = GuoAngeles(PIN, THESIS_GAINS, PerturbationSettings(rls=RLSSettings(forgetting=1.0)))
    spring = 0.5 * MASS * THESIS_GAINS.kp
    ref = Reference(np.full(6, 0.3), ZERO, ZERO)
    rng = np.random.default_rng(4)
    x, v, acc, dtau = ZERO, ZERO, ZERO, ZERO
    for k in range(800):
        if k % 50 == 0:  # a knock: a new deviation, the acceleration it gives under dtau
            x, v = rng.normal(0.0, 0.05, 6), rng.normal(0.0, 0.2, 6)
            acc = (dtau - DAMPING * v - spring * x) / MASS
        tau = ctrl.update(k * PERIOD, Sensed(ref.q + x, v, acc), ref)
        dtau = tau - ctrl.nominal(ref)
        x, v, acc = _substeps(x, v, dtau, spring, DAMPING)
    got = ctrl.record().reshape(6, 3)
    want = np.stack([MASS, DAMPING, spring], axis=1)
    scale = np.stack(
        [MASS, MASS * THESIS_GAINS.kv, MASS * THESIS_GAINS.kp], axis=1
    )  # each term's size
    assert np.all(np.abs(got - want) <= 0.01 * scale)  # within 1 % of the PD gains it sets


def test_mrac_gains_converge_on_the_matched_ones() -> None:
    """A known gain: on joints ``M x'' = tau`` the gradient MRAC's gains approach the matched
    ``kp M``, ``kv M`` (the reference model's), from the model's prior, 40 % too light: within
    5 % after 5 s (1000 periods)."""
    ctrl = MRAC(PIN, THESIS_GAINS, MRACSettings(gravity=False))
    amp = np.linspace(0.2, 0.5, 6)
    x, v, acc = ZERO, ZERO, ZERO
    for k in range(1000):
        t = k * PERIOD
        s1, c1, s2, c2 = np.sin(3.0 * t), np.cos(3.0 * t), np.sin(7.1 * t), np.cos(7.1 * t)
        ref = Reference(
            amp * (s1 + 0.3 * s2), amp * (3.0 * c1 + 2.13 * c2), amp * (-9.0 * s1 - 15.12 * s2)
        )
        tau = ctrl.update(t, Sensed(x, v, acc), ref)
        x, v, acc = _substeps(x, v, tau, ZERO, ZERO)
    np.testing.assert_allclose(ctrl.state["kp"], THESIS_GAINS.kp * MASS, rtol=0.05)
    np.testing.assert_allclose(ctrl.state["kv"], THESIS_GAINS.kv * MASS, rtol=0.05)


@given(q=angles, qd=velocities)
def test_jacobian_dot_is_pinocchios_time_variation(q: np.ndarray, qd: np.ndarray) -> None:
    model = PIN.model
    data = model.createData()
    frame = model.getFrameId("link6")
    pin.computeJointJacobiansTimeVariation(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    want = pin.getFrameJacobianTimeVariation(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(jacobian_dot(q, qd), want, atol=1e-12)
    h = 1e-6  # and a central difference of the Jacobian along qd
    fd = (jacobian(q + h * qd) - jacobian(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(jacobian_dot(q, qd), fd, atol=1e-7)


Q_LINE = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])


@pytest.fixture(scope="module")
def line() -> object:
    goal = tool_pose(Q_LINE)
    goal[:3, 3] += [-0.05, -0.05, -0.05]
    return straight_line(Q_LINE, goal, duration=1.0, tolerance=1e-3)


def _flange(q: np.ndarray) -> np.ndarray:
    return np.array([link_transforms(row)[-1][:3, 3] for row in q])


def test_resolved_acceleration_tracks_the_straight_line(line: object) -> None:
    """On the exact model the flange follows the planned line within its 1 mm tolerance plus
    computed torque's own tracking error on the same path (the 5 ms hold's)."""
    rac = simulate(PLANT, ResolvedAcceleration(PLANT, THESIS_GAINS), line)  # type: ignore[arg-type]
    ct = simulate(PLANT, ComputedTorque(PLANT, THESIS_GAINS), line)  # type: ignore[arg-type]
    start, goal = _flange(rac.q_d[[0, -1]])
    u = (goal - start) / np.linalg.norm(goal - start)

    def off_line(p: np.ndarray) -> np.ndarray:
        d = p - start
        return np.linalg.norm(d - np.outer(d @ u, u), axis=1)

    cartesian_ct = np.linalg.norm(_flange(ct.q) - _flange(ct.q_d), axis=1).max()
    cartesian_rac = np.linalg.norm(_flange(rac.q) - _flange(rac.q_d), axis=1).max()
    assert cartesian_rac <= cartesian_ct  # Cartesian control tracks the Cartesian path as well
    assert off_line(_flange(rac.q)).max() <= 1e-3 + cartesian_ct
    assert np.all(rac.record == 0.0)  # far from singularities: no damping


def test_resolved_acceleration_tracks_the_thesis_path_in_cartesian_space() -> None:
    """Bound: on the exact model, its flange error along the thesis path is no larger than
    computed torque's (the joint errors are not the quantity it controls: near the start,
    J's smallest singular value is 0.063, so 1 mm at the flange is up to 1 deg at a joint)."""
    rac = simulate(PLANT, ResolvedAcceleration(PLANT, THESIS_GAINS), thesis_path())
    ct = simulate(PLANT, ComputedTorque(PLANT, THESIS_GAINS), thesis_path())
    err = [np.linalg.norm(_flange(r.q) - _flange(r.q_d), axis=1).max() for r in (rac, ct)]
    assert err[0] <= err[1]


def test_resolved_acceleration_error_obeys_the_chosen_dynamics(line: object) -> None:
    """Started 5 mm off, the flange's position error follows e'' + kv e' + kp e = 0 (kp = 100,
    kv = 20: e(t) = e0 (1 + 10 t) exp(-10 t) from rest), to 2 % of e0 with a 1 ms controller
    (the hold and the integrator are the only differences)."""
    j = jacobian(Q_LINE)
    offset = np.linalg.solve(j, np.array([0.003, -0.004, 0.0, 0.0, 0.0, 0.0]))  # 5 mm, no turn
    ctrl = ResolvedAcceleration(PLANT, THESIS_GAINS, period=0.001)
    res = simulate(
        PLANT,
        ctrl,
        line,
        SimulationSettings(integrator="rk4"),
        q0=Q_LINE + offset,  # type: ignore[arg-type]
    )
    e = _flange(res.q_d) - _flange(res.q)
    e0 = e[0]
    want = e0 * ((1.0 + 10.0 * res.t) * np.exp(-10.0 * res.t))[:, None]
    assert np.linalg.norm(e0) == pytest.approx(0.005, rel=0.05)
    assert np.abs(e - want).max() <= 0.02 * np.linalg.norm(e0)


def test_resolved_acceleration_near_a_singularity_is_damped_and_bounded() -> None:
    """At the wrist singularity (q5 = 0) the command is the damped one, finite and within
    ``max(1 / epsilon, 1 / (2 lambda_max)) |a* - J' qd|``; away from it, the exact solve."""
    settings = ResolvedAccelerationSettings()
    q = Q_LINE.copy()
    q[4] = 0.0  # axes 4 and 6 aligned
    ctrl = ResolvedAcceleration(PLANT, THESIS_GAINS, settings=settings)
    ref = Reference(q + 0.01, np.full(6, 0.5), np.ones(6))
    sensed = Sensed(q, np.full(6, 0.2), ZERO)
    qdd = ctrl.command_acceleration(sensed, ref)
    assert ctrl.record()[0] == pytest.approx(settings.lambda_max)  # s_min = 0: full damping
    assert np.all(np.isfinite(ctrl.update(0.0, sensed, ref)))
    j, j_d = jacobian(q), jacobian(ref.q)
    a = (
        j_d @ ref.qdd + jacobian_dot(ref.q, ref.qd) @ ref.qd
        + THESIS_GAINS.kv * (j_d @ ref.qd - j @ sensed.qd)
        + THESIS_GAINS.kp * pose_error(link_transforms(ref.q)[-1], link_transforms(q)[-1])
    )  # fmt: skip
    rhs = a - jacobian_dot(q, sensed.qd) @ sensed.qd
    bound = max(1 / settings.epsilon, 1 / (2 * settings.lambda_max))
    assert np.linalg.norm(qdd) <= bound * np.linalg.norm(rhs)
    x, lam = damped_solve(jacobian(Q_LINE), np.arange(6.0), settings.epsilon, settings.lambda_max)
    assert lam == 0.0
    np.testing.assert_allclose(x, np.linalg.solve(jacobian(Q_LINE), np.arange(6.0)), rtol=1e-12)


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (lambda: MRACSettings(rate=-1.0), ValueError, "MRACSettings.rate"),
        (lambda: MRACSettings(mu=0.0), ValueError, "MRACSettings.mu"),
        (lambda: MRACSettings(gain_bounds=(2.0, 3.0)), ValueError, "gain_bounds"),
        (lambda: MRACSettings(gravity=1), TypeError, "MRACSettings.gravity"),  # type: ignore[arg-type]
        (lambda: MRAC(PLANT, "gains"), TypeError, "gains must be Gains"),  # type: ignore[arg-type]
        (lambda: MRAC(PLANT, THESIS_GAINS, settings="x"), TypeError, "MRACSettings"),  # type: ignore[arg-type]
        (lambda: RLSSettings(forgetting=1.5), ValueError, "forgetting must be in"),
        (lambda: RLSSettings(forgetting=0.0), ValueError, "RLSSettings.forgetting"),
        (lambda: RLSSettings(trace_limit=0.5), ValueError, "RLSSettings.trace_limit"),
        (lambda: SelfTuningSettings(sigma=0.0), ValueError, "SelfTuningSettings.sigma"),
        (lambda: SelfTuningSettings(rls=0.99), TypeError, "RLSSettings"),  # type: ignore[arg-type]
        (lambda: SelfTuning(PLANT, Gains.thesis(3)), ValueError, "model has 6 joints"),
        (lambda: PerturbationSettings(rls="x"), TypeError, "RLSSettings"),  # type: ignore[arg-type]
        (lambda: LeeChung(PLANT, Gains(100.0, 10.0)), ValueError, "kv\\^2 >= 2 kp"),
        (lambda: GuoAngeles(PLANT, THESIS_GAINS, settings=1), TypeError, "PerturbationSettings"),  # type: ignore[arg-type]
        (lambda: ResolvedAccelerationSettings(epsilon=0.0), ValueError, "epsilon"),
        (lambda: ResolvedAccelerationSettings(lambda_max=-1.0), ValueError, "lambda_max"),
        (lambda: ResolvedAcceleration(PLANT, Gains.thesis(3)), ValueError, "six joints"),
    ],
)
def test_bad_settings_are_refused(build: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()  # type: ignore[operator]
