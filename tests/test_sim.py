"""The simulator: integrators on known solutions, closed loops against their error equations,
adaptation over trials, sensing, limits, divergence, saving."""

from __future__ import annotations

import itertools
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
