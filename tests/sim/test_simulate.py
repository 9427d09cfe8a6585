"""The simulator: integrators on known solutions, closed loops against their error equations,
adaptation over trials, sensing, limits, divergence, saving.

The simulator's pieces checked against independent results: each integrator's step on a
linear system (RK4 is the fourth-order Taylor polynomial of the exact flow), each refused
setting one at a time, the settings' normalisation and round trip, and the metrics on errors
that differ per joint and per sample.
"""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest

from puma_pin import (
    AKB86,
    INTEGRATORS,
    PD,
    Adaptation,
    ComputedTorque,
    ControllerState,
    CraigAdaptive,
    ExplicitConstants,
    ExplicitDynamics,
    Gains,
    PinocchioDynamics,
    Quintic,
    Reference,
    Sensed,
    Sensing,
    SimulationDiverged,
    SimulationResult,
    SimulationSettings,
    final_error,
    kinetic_energy,
    max_abs_error,
    potential_energy,
    rms_error,
    run_trials,
    simulate,
    thesis_path,
)
from puma_pin.control.base import StatefulController
from puma_pin.sim.integrators import euler, rk4, thesis

PLANT = PinocchioDynamics(AKB86)
TRUE_IM = [1.14, 4.71, 0.827]


class Constant(StatefulController):
    """A test controller: a constant torque; records nothing."""

    name = "constant"

    def __init__(self, tau: np.ndarray, period: float = 0.005) -> None:
        self.tau, self.n, self.period = tau, len(tau), period
        self.seen: list[Sensed] = []
        self._init_state({})

    def update(self, t: float, sensed: Sensed, ref: Reference) -> np.ndarray:
        self.seen.append(sensed)
        return self.tau


@pytest.mark.parametrize(("name", "order"), [("thesis", 1), ("euler", 1), ("rk4", 4)])
def test_integrators_converge_at_their_order_on_an_oscillator(name: str, order: int) -> None:
    # q'' = -w^2 q + tau: exact q = A cos(w t) + tau / w^2 (q(0) = A + tau/w^2, qd(0) = 0)
    w, tau, a = 3.0, np.array([0.5]), 0.2

    def f(q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> np.ndarray:
        return -w * w * q + u

    errors = []
    for dt in (0.01, 0.005):
        q, qd = np.array([a + tau[0] / w**2]), np.zeros(1)
        steps = round(1.0 / dt)
        for _ in range(steps):
            q, qd, _ = INTEGRATORS[name](f, q, qd, tau, dt)
        errors.append(abs(q[0] - (a * np.cos(w * 1.0) + tau[0] / w**2)))
    rate = np.log2(errors[0] / errors[1])
    assert order - 0.3 < rate < order + 0.5, (name, errors, rate)


def test_thesis_integrator_is_the_printed_formula() -> None:
    q, qd, tau, dt = np.array([0.1, -0.2]), np.array([0.3, 0.4]), np.array([2.0, -1.0]), 0.001
    f_calls = []

    def f(q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> np.ndarray:
        f_calls.append(1)
        return u * 2.0

    q1, qd1, qdd = INTEGRATORS["thesis"](f, q, qd, tau, dt)
    np.testing.assert_allclose(qdd, 2.0 * tau)
    np.testing.assert_allclose(qd1, qd + qdd * dt)
    np.testing.assert_allclose(q1, q + qd1 * dt + 0.5 * qdd * dt * dt)
    assert len(f_calls) == 1


@pytest.mark.parametrize("period", [0.001, 0.005])
def test_computed_torque_exact_model_follows_the_error_equation(period: float) -> None:
    # e'' + 20 e' + 100 e = 0 from e(0) = e0, e'(0) = ed0: e = (e0 + (ed0 + 10 e0) t) exp(-10 t)
    e0 = np.array([0.02, -0.015, 0.01, -0.02, 0.015, -0.01])
    ed0 = np.array([-0.05, 0.04, 0.0, 0.03, -0.02, 0.01])
    start = np.array([0.1, -0.5, 1.2, 0.3, 0.8, -0.2])
    path = Quintic.between(start, start, 1.0)  # a resting reference: only the error moves
    ctrl = ComputedTorque(PinocchioDynamics(AKB86), Gains.thesis(), period=period)
    res = simulate(PLANT, ctrl, path, SimulationSettings(integrator="rk4"), q0=start - e0, qd0=-ed0)
    t = res.t[:, None]
    analytic = (e0 + (ed0 + 10.0 * e0) * t) * np.exp(-10.0 * t)
    gap = np.max(np.abs(res.e - analytic))
    # the hold of the torque over a period bounds the gap (first order in the period)
    assert gap < 0.005 * np.max(np.abs(e0)) * period / 0.001, gap


def test_hold_gap_shrinks_with_the_period() -> None:
    gaps = []
    for period in (0.005, 0.001):
        ctrl = ComputedTorque(PinocchioDynamics(AKB86), Gains.thesis(), period=period)
        res = simulate(PLANT, ctrl, thesis_path(), SimulationSettings(integrator="rk4"))
        gaps.append(np.max(np.abs(res.e)))
    assert gaps[1] < gaps[0] / 3.0  # first order in the hold


def test_pd_without_gravity_compensation_settles_at_kp_inverse_g() -> None:
    kp = np.array([800.0, 900.0, 700.0, 300.0, 200.0, 100.0])
    target = np.array([0.2, -0.6, 1.3, 0.4, -0.7, 0.3])
    hold = Quintic.between(target, target, 1.0)
    settings = SimulationSettings(duration=8.0, integrator="rk4")
    res = simulate(PLANT, PD(Gains(kp, 2.0 * np.sqrt(kp))), hold, settings)
    q_end = res.q[-1]
    np.testing.assert_allclose(final_error(res), PLANT.gravity(q_end) / kp, atol=1e-7)
    assert abs(final_error(res)[1]) > 0.01  # joint 2 sags visibly: the test has teeth


def test_torque_free_motion_conserves_energy_with_rk4() -> None:
    qd0 = np.array([0.5, -0.8, 1.0, 1.5, -1.2, 2.0])
    q0 = np.array([0.1, -0.4, 0.9, 0.2, 0.6, -0.3])
    settings = SimulationSettings(integrator="rk4", duration=1.0)
    res = simulate(PLANT, Constant(np.zeros(6)), thesis_path(), settings, q0=q0, qd0=qd0)

    def energy(k: int) -> float:
        return kinetic_energy(PLANT, res.q[k], res.qd[k]) + potential_energy(res.q[k])

    e = np.array([energy(k) for k in range(0, len(res.t), 50)])
    assert np.max(np.abs(e - e[0])) < 1e-6 * max(1.0, abs(e[0]))
    with_thesis = simulate(
        PLANT,
        Constant(np.zeros(6)),
        thesis_path(),
        SimulationSettings(duration=1.0),
        q0=q0,
        qd0=qd0,
    )
    drift = abs(
        kinetic_energy(PLANT, with_thesis.q[-1], with_thesis.qd[-1])
        + potential_energy(with_thesis.q[-1])
        - e[0]
    )
    assert drift > 1e3 * np.max(np.abs(e - e[0]))  # the first-order scheme drifts far more


def _thesis_adaptive(model: ExplicitDynamics | PinocchioDynamics) -> CraigAdaptive:
    return CraigAdaptive(model, Gains.thesis(), Adaptation.thesis(TRUE_IM))


def test_adaptive_with_exact_estimates_stays_put() -> None:
    # The law's fixed point is the truth: with exact estimates only the torque hold's small
    # tracking errors move them, and that drift is first order in the control period.
    plant = ExplicitDynamics.from_parameters(AKB86)
    drifts = []
    for period, dt in ((0.001, 0.001), (0.0005, 0.0005)):
        ctrl = CraigAdaptive(
            ExplicitDynamics.from_parameters(AKB86),
            Gains.thesis(),
            Adaptation.thesis(TRUE_IM),
            period=period,
        )
        res = simulate(plant, ctrl, thesis_path(), SimulationSettings(dt=dt, integrator="rk4"))
        drifts.append(np.max(np.abs(res.record - TRUE_IM) / TRUE_IM))
    assert drifts[1] < 0.6 * drifts[0] and drifts[1] < 6e-3, drifts
    biased = ExplicitConstants.from_parameters(AKB86).replace(Im1=1.254, Im2=5.181, Im3=0.9097)
    moved = simulate(plant, _thesis_adaptive(ExplicitDynamics(biased)), thesis_path())
    assert np.max(np.abs(moved.record[-1] - moved.record[0]) / TRUE_IM) > 5 * drifts[1]


@pytest.mark.parametrize("backend", ["explicit", "pinocchio"])
def test_adaptive_learns_over_trials_within_bounds(backend: str) -> None:
    c = ExplicitConstants.from_parameters(AKB86).replace(Im1=1.254, Im2=5.181, Im3=0.9097)
    if backend == "explicit":
        plant, model = ExplicitDynamics.from_parameters(AKB86), ExplicitDynamics(c)
    else:
        plant = PinocchioDynamics(AKB86)
        base = PinocchioDynamics(AKB86)
        theta = base.parameters()
        for name, v in zip(("Im1", "Im2", "Im3"), (1.254, 5.181, 0.9097), strict=True):
            theta[base.parameter_names.index(name)] = v
        model = base.with_parameters(theta)
    ctrl = _thesis_adaptive(model)
    results = run_trials(4, plant, ctrl, thesis_path())
    start = np.array([1.254, 5.181, 0.9097])
    ends = np.array([r.record[-1] for r in results])
    assert np.all(np.abs(ends[-1] - TRUE_IM) < np.abs(start - TRUE_IM))  # toward the truth
    assert np.all(np.diff(np.abs(ends - TRUE_IM), axis=0) < 0)  # closer every trial
    errors = [np.max(max_abs_error(r)[:3]) for r in results]
    assert all(b < a for a, b in itertools.pairwise(errors))  # tracking improves
    a = ctrl.adaptation
    for r in results:
        assert np.all(r.record >= a.lower) and np.all(r.record <= a.upper)
        np.testing.assert_allclose(r.q[0], 0.1)  # each trial restarts at the path's start
    np.testing.assert_array_equal(results[1].record[0], results[0].record[-1])  # carried over


def test_run_trials_resets_first_and_agrees_with_explicit_and_pinocchio_plants() -> None:
    c = ExplicitConstants.from_parameters(AKB86).replace(Im1=1.254, Im2=5.181, Im3=0.9097)
    ctrl = _thesis_adaptive(ExplicitDynamics(c))
    a = run_trials(2, ExplicitDynamics.from_parameters(AKB86), ctrl, thesis_path())
    b = run_trials(2, PinocchioDynamics(AKB86), ctrl, thesis_path())  # reset: same start
    np.testing.assert_allclose(a[1].q, b[1].q, atol=1e-10)
    np.testing.assert_allclose(a[1].record, b[1].record, atol=1e-10)
    with pytest.raises(ValueError, match="trials must be"):
        run_trials(0, PLANT, ctrl, thesis_path())


def test_the_controller_sees_the_held_torque_and_last_acceleration() -> None:
    ctrl = Constant(np.full(6, 3.0))
    res = simulate(PLANT, ctrl, thesis_path(), SimulationSettings(duration=0.02))
    assert len(ctrl.seen) == 4 and len(res.record_t) == 4
    np.testing.assert_allclose(res.record_t, [0.0, 0.005, 0.01, 0.015])
    np.testing.assert_array_equal(ctrl.seen[0].qdd, np.zeros(6))
    np.testing.assert_array_equal(ctrl.seen[1].qdd, res.qdd[4])  # the step before t = 5 ms
    np.testing.assert_array_equal(ctrl.seen[1].q, res.q[5])
    np.testing.assert_array_equal(res.tau, np.full((21, 6), 3.0))
    np.testing.assert_allclose(res.qdd[7], PLANT.forward_dynamics(res.q[7], res.qd[7], res.tau[7]))


def test_sensing_quantises_and_differences() -> None:
    ctrl = Constant(np.full(6, 5.0))
    sensing = Sensing(encoder_resolution=1e-3, velocity="differenced")
    res = simulate(PLANT, ctrl, thesis_path(), SimulationSettings(duration=0.05, sensing=sensing))
    for i, s in enumerate(ctrl.seen):
        np.testing.assert_allclose(s.q / 1e-3, np.round(s.q / 1e-3), atol=1e-9)
        np.testing.assert_allclose(s.q, np.round(res.q[5 * i] / 1e-3) * 1e-3, atol=1e-12)
        if i:
            np.testing.assert_allclose(s.qd, (s.q - ctrl.seen[i - 1].q) / 0.005, atol=1e-9)
    np.testing.assert_array_equal(ctrl.seen[0].qd, np.zeros(6))
    assert Sensing().exact is not False  # exact by default
    with pytest.raises(ValueError, match=r"Sensing\.velocity"):
        Sensing(velocity="guess")


def test_torque_limit_clips() -> None:
    res = simulate(
        PLANT, Constant(np.full(6, 50.0)), thesis_path(),
        SimulationSettings(duration=0.02, torque_limit=(10.0, 20.0, 30.0, 1.0, 1.0, 1.0)),
    )  # fmt: skip
    np.testing.assert_array_equal(res.tau[0], [10.0, 20.0, 30.0, 1.0, 1.0, 1.0])


def test_diverging_run_names_time_and_joint() -> None:
    push = np.zeros(6)
    push[4] = 1e4  # joint 5 spun up: |qd5| passes 1e3 rad/s within milliseconds
    with pytest.raises(SimulationDiverged, match=r"joint 5") as info:
        simulate(PLANT, Constant(push), thesis_path())
    assert info.value.joint == 4 and 0.0 < info.value.t < 0.1


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": 0.0}, "dt must be > 0"),
        ({"integrator": "leapfrog"}, "integrator must be one of"),
        ({"duration": -1.0}, "duration must be > 0"),
        ({"torque_limit": -5.0}, "torque_limit"),
        ({"torque_limit": (1.0, np.nan)}, "torque_limit"),
        ({"divergence": 0.0}, "divergence must be > 0"),
        ({"sensing": "exact"}, "sensing must be Sensing"),
    ],
)
def test_bad_settings(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises((TypeError, ValueError), match=match):
        SimulationSettings(**kwargs)  # type: ignore[arg-type]


def test_bad_simulate_arguments() -> None:
    with pytest.raises(ValueError, match="whole multiple of dt"):
        simulate(
            PLANT, Constant(np.zeros(6), period=0.0025), thesis_path(), SimulationSettings(dt=0.001)
        )
    with pytest.raises(ValueError, match="controller has 3 joints"):
        simulate(PLANT, Constant(np.zeros(3)), thesis_path())
    with pytest.raises(TypeError, match="plant must implement Dynamics"):
        simulate("plant", Constant(np.zeros(6)), thesis_path())  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="controller must implement Controller"):
        simulate(PLANT, object(), thesis_path())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="q0 must have shape"):
        simulate(PLANT, Constant(np.zeros(6)), thesis_path(), q0=np.zeros(5))


@pytest.mark.parametrize(
    ("settings", "path", "match"),
    [
        (SimulationSettings(dt=1.0), None, r"^SimulationSettings.dt \(1 s\) must not be longer "
         r"than the path's duration \(0\.5 s\)"),
        (SimulationSettings(duration=0.004), None, r"^a simulation needs at least 2 controller "
         r"updates: SimulationSettings.duration \(0\.004 s\) at the controller's period "
         r"\(0\.005 s\) gives 1"),
        (None, "short", r"^a simulation needs at least 2 controller updates: the path's duration"),
        (SimulationSettings(dt=1e-12), None, r"^SimulationSettings.dt \(1e-12 s\) cuts the "
         r"path's duration \(0\.5 s\) into more than MAX_SAMPLES"),
        (SimulationSettings(torque_limit=(1.0, 2.0)), None,
         r"^SimulationSettings.torque_limit must be one value or one per joint \(6\), got 2"),
    ],
)  # fmt: skip
def test_runs_that_cannot_make_sense_are_refused_before_any_work(
    settings: SimulationSettings | None, path: str | None, match: str
) -> None:
    ctrl = Constant(np.zeros(6))
    reference = Quintic.between(np.zeros(6), np.ones(6), 0.004) if path else thesis_path()
    with pytest.raises(ValueError, match=match):
        simulate(PLANT, ctrl, reference, settings)
    assert ctrl.seen == []  # refused before the first update


def test_the_shortest_run_has_two_updates() -> None:
    res = simulate(PLANT, Constant(np.zeros(6)), thesis_path(), SimulationSettings(duration=0.006))
    assert res.record_t.tolist() == [0.0, 0.005]  # 2 updates: accepted
    one_step = SimulationSettings(dt=0.005, duration=0.01)
    assert simulate(PLANT, Constant(np.zeros(6)), thesis_path(), one_step).t.shape == (3,)


def test_settings_refuse_a_dt_longer_than_the_duration_and_text() -> None:
    with pytest.raises(ValueError, match=r"^SimulationSettings.dt \(0\.001 s\) must not be "
                       r"longer than SimulationSettings.duration \(1e-09 s\)"):  # fmt: skip
        SimulationSettings(duration=1e-9)
    assert SimulationSettings(dt=0.01, duration=0.01).duration == 0.01  # equal: one step
    for bad in ("abc", True, [1j]):
        with pytest.raises(TypeError, match=r"^SimulationSettings.torque_limit must be a real"):
            SimulationSettings(torque_limit=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^SimulationSettings.torque_limit must be a finite"):
        SimulationSettings(torque_limit=())  # type: ignore[arg-type]


def test_simulate_refuses_a_start_beyond_the_divergence_bound() -> None:
    s = SimulationSettings(duration=0.01, divergence=10.0)
    ctrl = Constant(np.zeros(6))
    for kw in ({"q0": np.full(6, 10.0)}, {"qd0": np.full(6, -1e308)}):
        name = next(iter(kw))
        with pytest.raises(ValueError, match=rf"^{name} must lie within SimulationSettings"):
            simulate(PLANT, ctrl, thesis_path(), s, **kw)
    with pytest.raises(ValueError, match=r"^q0 must lie within .*\(\|q0\| < 10"):
        simulate(PLANT, ctrl, thesis_path(), s, q0=np.full(6, 9.99))  # each < 10, the norm not
    res = simulate(PLANT, ctrl, thesis_path(), s, q0=np.full(6, 3.0))  # inside: it runs
    assert res.q[0].tolist() == [3.0] * 6


def test_simulate_names_a_missing_path_and_a_bad_progress() -> None:
    for bad in (None, "path", 0.5):
        with pytest.raises(TypeError, match=r"^path must be a Path \(with duration and evaluate"):
            simulate(PLANT, Constant(np.zeros(6)), bad)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^progress must be callable or None, got 3"):
        simulate(PLANT, Constant(np.zeros(6)), thesis_path(), progress=3)  # type: ignore[arg-type]


def test_save_and_load_round_trip(tmp_path: Path) -> None:
    c = ExplicitConstants.from_parameters(AKB86).replace(Im1=1.254, Im2=5.181, Im3=0.9097)
    settings = SimulationSettings(torque_limit=200.0, sensing=Sensing(1e-4, "differenced"))
    res = simulate(PLANT, _thesis_adaptive(ExplicitDynamics(c)), thesis_path(), settings)
    out = res.save(tmp_path / "run.npz")
    back = SimulationResult.load(out)
    for name in SimulationResult._ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.record_names == ("Im1", "Im2", "Im3") and back.controller == "adaptive"
    assert back.settings == settings
    assert isinstance(back.final_state, ControllerState)
    np.testing.assert_array_equal(back.final_state["estimates"], res.record[-1])
    assert not list(tmp_path.glob(".run.npz.*"))  # no temporary file left


def test_metrics() -> None:
    res = simulate(
        PLANT,
        ComputedTorque(PinocchioDynamics(AKB86.with_payload(2.3)), Gains.thesis()),
        thesis_path(),
    )
    e = res.q_d - res.q
    np.testing.assert_array_equal(max_abs_error(res), np.abs(e).max(axis=0))
    np.testing.assert_array_equal(final_error(res), e[-1])
    np.testing.assert_allclose(rms_error(res), np.sqrt((e**2).mean(axis=0)))
    assert np.all(rms_error(res) <= max_abs_error(res))


# --- The simulator's pieces checked against independent results: each integrator's step on a
# linear system (RK4 is the fourth-order Taylor polynomial of the exact flow), each refused setting
# one at a time, the settings' normalisation and round trip, and the metrics on errors that differ
# per joint and per sample.


# A linear plant qdd = -K q - C qd + tau with distinct coefficients per joint (three joints).
K = np.array([4.0, 9.0, 2.5])
C = np.array([0.3, 0.7, 1.1])
Q0 = np.array([0.2, -0.4, 0.9])
QD0 = np.array([1.3, 0.5, -0.6])
TAU = np.array([0.8, -1.9, 0.35])
DT = 0.05


def _f(q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
    return -K * q - C * qd + tau


def test_integrator_registry() -> None:
    assert INTEGRATORS == {"thesis": thesis, "euler": euler, "rk4": rk4}


def test_euler_and_thesis_steps() -> None:
    a = _f(Q0, QD0, TAU)
    v = QD0 + a * DT
    for step, q_expected in ((euler, Q0 + v * DT), (thesis, Q0 + v * DT + 0.5 * DT**2 * a)):
        q1, qd1, qdd = step(_f, Q0, QD0, TAU, DT)
        np.testing.assert_allclose(q1, q_expected, rtol=1e-14)
        np.testing.assert_allclose(qd1, v, rtol=1e-14)
        np.testing.assert_array_equal(qdd, a)


def test_rk4_step_is_the_taylor_polynomial_of_the_flow() -> None:
    # Per joint, x = (q, qd), x' = A x + b, A = [[0, 1], [-k, -c]], b = (0, tau): one RK4 step
    # is sum_j (A h)^j / j! x + sum_j A^(j-1) h^j / j! b over j <= 4.
    q1, qd1, qdd = rk4(_f, Q0, QD0, TAU, DT)
    for i in range(3):
        a = np.array([[0.0, 1.0], [-K[i], -C[i]]])
        b = np.array([0.0, TAU[i]])
        x = np.array([Q0[i], QD0[i]])
        out = x.copy()
        power = np.eye(2)
        for j in range(1, 5):
            out += (np.linalg.matrix_power(a, j) @ x + power @ b) * DT**j / math.factorial(j)
            power = power @ a
        np.testing.assert_allclose([q1[i], qd1[i]], out, rtol=1e-13)
    np.testing.assert_array_equal(qdd, _f(Q0, QD0, TAU))  # the acceleration at the start


class Recorder:
    """A controller that applies a fixed torque and records what it was given."""

    name, n, period, record_names = "recorder", 6, 0.002, ("a", "b")

    def __init__(self, tau: np.ndarray) -> None:
        self.tau, self.times, self.resets, self.trials = tau, [], 0, 0

    def update(self, t, sensed, ref):  # type: ignore[no-untyped-def]
        self.times.append(t)
        return self.tau

    def begin_trial(self) -> None:
        self.trials += 1

    def reset(self) -> None:
        self.resets += 1

    def snapshot(self):  # type: ignore[no-untyped-def]
        from puma_pin import ControllerState

        return ControllerState({"x": np.array([float(len(self.times))])})

    def restore(self, state) -> None:  # type: ignore[no-untyped-def]
        pass

    def record(self) -> np.ndarray:
        return np.array([len(self.times), 2.0 * len(self.times)], dtype=float)


def test_update_times_records_and_lengths() -> None:
    ctrl = Recorder(np.zeros(6))
    res = simulate(PLANT, ctrl, thesis_path(), SimulationSettings(duration=0.011))
    assert res.t.shape == (12,) and res.t[-1] == pytest.approx(0.011)
    np.testing.assert_allclose(ctrl.times, [0.0, 0.002, 0.004, 0.006, 0.008, 0.010])
    np.testing.assert_allclose(res.record_t, ctrl.times)
    np.testing.assert_array_equal(res.record[:, 0], np.arange(1, 7))
    np.testing.assert_array_equal(res.record[:, 1], 2.0 * np.arange(1, 7))
    assert res.record_names == ("a", "b") and res.controller == "recorder"
    assert res.final_state["x"].tolist() == [6.0] and ctrl.trials == 1
    np.testing.assert_array_equal(res.e, res.q_d - res.q)
    np.testing.assert_array_equal(res.ed, res.qd_d - res.qd)
    q0, qd0 = np.full(6, 0.3), np.linspace(-0.2, 0.3, 6)
    start = simulate(PLANT, Recorder(np.zeros(6)), thesis_path(), None, q0=q0, qd0=qd0)
    np.testing.assert_array_equal(start.q[0], q0)
    np.testing.assert_array_equal(start.qd[0], qd0)
    assert start.settings == SimulationSettings() and start.t.shape == (501,)


def test_progress_reaches_one_and_grows() -> None:
    seen: list[float] = []
    simulate(PLANT, Recorder(np.zeros(6)), thesis_path(), progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert all(b > a for a, b in itertools.pairwise(seen))
    assert 100 <= len(seen) <= 202  # about every 1 %


def test_run_trials_resets_once_and_numbers_trials() -> None:
    ctrl = Recorder(np.zeros(6))
    calls: list[tuple[int, float]] = []
    settings = SimulationSettings(duration=0.01)
    out = run_trials(
        3, PLANT, ctrl, thesis_path(), settings, progress=lambda i, f: calls.append((i, f))
    )
    assert len(out) == 3 and ctrl.resets == 1 and ctrl.trials == 3
    assert sorted({i for i, _ in calls}) == [1, 2, 3]
    assert (3, 1.0) in calls
    for bad in (0, -1, True, 2.0):
        with pytest.raises(ValueError, match=r"^trials must be an integer >= 1"):
            run_trials(bad, PLANT, ctrl, thesis_path())  # type: ignore[arg-type]


def test_settings_normalise_and_round_trip() -> None:
    s = SimulationSettings(torque_limit=np.float64(7.0))
    assert s.torque_limit == 7.0 and isinstance(s.torque_limit, float)
    s = SimulationSettings(torque_limit=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])  # type: ignore[arg-type]
    assert s.torque_limit == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    full = SimulationSettings(
        dt=0.002, integrator="rk4", duration=0.5, torque_limit=(1.0, 2.0),
        sensing=Sensing(1e-4, "differenced"), divergence=50.0,
    )  # fmt: skip
    d = full.to_dict()
    assert d["sensing"] == {"encoder_resolution": 1e-4, "velocity": "differenced"}
    d["torque_limit"] = list(d["torque_limit"])  # as JSON gives it back
    assert SimulationSettings.from_dict(d) == full
    assert SimulationSettings.from_dict({}) == SimulationSettings()
    for bad in ((1.0, 0.0), [[1.0]], float("inf")):
        with pytest.raises(ValueError, match=r"^SimulationSettings.torque_limit must be"):
            SimulationSettings(torque_limit=bad)  # type: ignore[arg-type]


def test_sensing_settings() -> None:
    assert Sensing().exact
    assert not Sensing(encoder_resolution=1e-3).exact
    assert not Sensing(velocity="differenced").exact
    with pytest.raises(ValueError, match="encoder_resolution"):
        Sensing(encoder_resolution=-1e-3)
    with pytest.raises(ValueError, match=r"^Sensing.velocity must be one of \('true', "):
        Sensing(velocity="estimated")


def test_quantised_positions_with_true_velocity() -> None:
    seen = []

    class Spy(Recorder):
        def update(self, t, sensed, ref):  # type: ignore[no-untyped-def]
            seen.append(sensed)
            return super().update(t, sensed, ref)

    res = simulate(
        PLANT, Spy(np.full(6, 2.0)), thesis_path(),
        SimulationSettings(duration=0.01, sensing=Sensing(encoder_resolution=0.05)),
    )  # fmt: skip
    for i, s in enumerate(seen):
        np.testing.assert_allclose(s.q, np.round(res.q[2 * i] / 0.05) * 0.05, atol=1e-15)
        np.testing.assert_array_equal(s.qd, res.qd[2 * i])  # true velocity
    assert not np.array_equal(seen[-1].q, res.q[-3])


def test_period_must_be_a_whole_multiple() -> None:
    for period, dt in ((0.0005, 0.001), (0.0025, 0.001)):
        ctrl = Recorder(np.zeros(6))
        ctrl.period = period
        with pytest.raises(ValueError, match=r"must be a whole multiple of dt \(0.001 s\)"):
            simulate(PLANT, ctrl, thesis_path(), SimulationSettings(dt=dt))
    ctrl = Recorder(np.zeros(6))
    ctrl.period = 0.003
    res = simulate(PLANT, ctrl, thesis_path(), SimulationSettings(dt=0.001, duration=0.01))
    np.testing.assert_allclose(ctrl.times, [0.0, 0.003, 0.006, 0.009])
    assert res.record.shape == (4, 2)
    with pytest.raises(TypeError, match=r"^settings must be SimulationSettings, got dict$"):
        simulate(PLANT, ctrl, thesis_path(), {"dt": 0.001})  # type: ignore[arg-type]


def test_divergence_bound_and_message() -> None:
    push = np.zeros(6)
    push[2] = 3e3
    settings = SimulationSettings(divergence=20.0, integrator="rk4")
    with pytest.raises(
        SimulationDiverged, match=r"joint 3's state left \|q\|, \|qd\| < 20"
    ) as info:
        simulate(PLANT, Recorder(push), thesis_path(), settings)
    assert info.value.joint == 2 and 0.0 < info.value.t < 0.2


def test_pd_run_matches_a_hand_loop() -> None:
    # The simulator's loop against one written out here: PD at 2 ms, plant at 1 ms, held torque.
    gains = Gains([40.0, 50.0, 30.0, 8.0, 6.0, 4.0], [5.0, 6.0, 4.0, 1.0, 0.9, 0.8])
    path = thesis_path()
    settings = SimulationSettings(dt=0.001, duration=0.02, integrator="euler", torque_limit=15.0)
    res = simulate(PLANT, PD(gains, period=0.002), path, settings)
    t = np.arange(21) * 0.001
    q_d, qd_d, _ = path.evaluate(t)
    q, qd = q_d[0].copy(), qd_d[0].copy()
    for k in range(20):
        if k % 2 == 0:
            tau = np.clip(gains.kp * (q_d[k] - q) + gains.kv * (qd_d[k] - qd), -15.0, 15.0)
        np.testing.assert_allclose(res.tau[k], tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(res.q[k], q, rtol=1e-12, atol=1e-14)
        q, qd, qdd = euler(PLANT.forward_dynamics, q, qd, tau, 0.001)
        np.testing.assert_allclose(res.qdd[k], qdd, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res.q[20], q, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(res.qd[20], qd, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(res.tau[20], tau, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.qdd[20], PLANT.forward_dynamics(q, qd, tau), rtol=1e-10)


def test_metrics_on_distinct_errors() -> None:
    res = simulate(
        PLANT, Recorder(np.full(6, 1.0)), thesis_path(), SimulationSettings(duration=0.05)
    )
    e = res.q_d - res.q
    assert len({float(x) for x in np.abs(e).max(axis=0)}) == 6
    np.testing.assert_array_equal(max_abs_error(res), np.abs(e).max(axis=0))
    np.testing.assert_array_equal(final_error(res), e[-1])
    np.testing.assert_allclose(rms_error(res), np.sqrt(np.mean(e**2, axis=0)), rtol=1e-15)
    out = final_error(res)
    out[0] = 99.0
    assert res.e[-1, 0] != 99.0  # a copy


def test_diverged_names_the_offending_joint() -> None:
    from puma_pin.sim.engine import divergence

    q, qd = np.full(6, 0.5), np.full(6, 0.1)
    bad_q = q.copy()
    bad_q[2] = np.nan
    joint, text = divergence(0.25, bad_q, qd, 10.0)
    assert joint == 2 and re.search(r"t = 0.2500 s: joint 3's state is not finite$", text)
    bad_qd = qd.copy()
    bad_qd[4] = np.inf  # only the velocity is bad
    assert re.search(r"joint 5's state is not finite$", divergence(0.5, q, bad_qd, 10.0)[1])
    at = q.copy()
    at[1] = 10.0  # exactly at the bound: outside (|q| < bound is inside)
    text = divergence(0.5, at, qd, 10.0)[1]
    assert re.search(r"joint 2's state left \|q\|, \|qd\| < 10 ", text)
    fast = np.array([0.1, 0.2, 3.0, 0.4, 0.5, 0.6])  # each inside, the norm not: fastest joint
    joint, text = divergence(0.5, q, fast, 3.5)
    assert joint == 2 and "joint 3's state left" in text


def test_run_trials_passes_settings_and_accepts_one() -> None:
    out = run_trials(
        1, PLANT, Recorder(np.zeros(6)), thesis_path(), SimulationSettings(duration=0.01)
    )
    assert len(out) == 1 and out[0].t.shape == (11,)


def test_progress_every_update_of_a_short_run() -> None:
    seen: list[float] = []
    ctrl = Recorder(np.zeros(6))
    ctrl.period = 0.005
    simulate(PLANT, ctrl, thesis_path(), SimulationSettings(duration=0.05), progress=seen.append)
    np.testing.assert_allclose(seen, [*np.arange(10) / 10, 1.0])


def test_differenced_velocity_without_quantisation() -> None:
    seen = []

    class Spy(Recorder):
        def update(self, t, sensed, ref):  # type: ignore[no-untyped-def]
            seen.append(sensed)
            return super().update(t, sensed, ref)

    sensing = Sensing(encoder_resolution=0.0, velocity="differenced")
    res = simulate(
        PLANT,
        Spy(np.full(6, 2.0)),
        thesis_path(),
        SimulationSettings(duration=0.01, sensing=sensing),
    )
    for i, s in enumerate(seen):
        np.testing.assert_array_equal(s.q, res.q[2 * i])  # exact positions
    np.testing.assert_allclose(seen[2].qd, (res.q[4] - res.q[2]) / 0.002, rtol=1e-12)


def test_simulate_refusal_messages() -> None:
    from puma_pin import Quintic

    three = Quintic.between(np.zeros(3), np.ones(3), 0.1)
    with pytest.raises(ValueError, match=r"^path has 3 joints, the plant 6$"):
        simulate(PLANT, Recorder(np.zeros(6)), three)
    with pytest.raises(ValueError, match=r"^qd0 must have shape"):
        simulate(PLANT, Recorder(np.zeros(6)), thesis_path(), qd0=np.zeros(4))
    with pytest.raises(TypeError, match=r"^controller must implement Controller, got object$"):
        simulate(PLANT, object(), thesis_path())  # type: ignore[arg-type]
    s = SimulationSettings(torque_limit=(5, 6, 7, 8, 9, 10))  # type: ignore[arg-type]
    assert all(isinstance(x, float) for x in s.torque_limit)  # type: ignore[union-attr]


def test_a_failing_plant_is_reported_with_time_and_fastest_joint() -> None:
    from dataclasses import replace

    from puma_pin import LagrangeEulerDynamics

    # link 6 massless with no motor inertia: a singular mass matrix, which this backend refuses
    last = replace(AKB86.links[5], mass=0.0, inertia=(0.0,) * 6, motor_inertia=0.0)
    plant = LagrangeEulerDynamics(AKB86.with_links([*AKB86.links[:5], last], "massless 6"))
    qd0 = np.array([0.1, -0.2, 0.3, -0.9, 0.1, 0.5])  # joint 4 the fastest
    with pytest.raises(
        SimulationDiverged, match=r"^simulation diverged at t = 0.0000 s \(joint 4\): "
    ) as info:
        simulate(plant, Recorder(np.zeros(6)), thesis_path(), qd0=qd0)
    assert info.value.joint == 3 and info.value.t == 0.0
