"""The simulator's pieces checked against independent results: each integrator's step on a
linear system (RK4 is the fourth-order Taylor polynomial of the exact flow), each refused
setting one at a time, the settings' normalisation and round trip, and the metrics on errors
that differ per joint and per sample."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest

from puma_pin import (
    AKB86,
    PD,
    Gains,
    PinocchioDynamics,
    Sensing,
    SimulationDiverged,
    SimulationSettings,
    final_error,
    max_abs_error,
    rms_error,
    run_trials,
    simulate,
    thesis_path,
)
from puma_pin.sim.integrators import INTEGRATORS, euler, rk4, thesis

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


PLANT = PinocchioDynamics(AKB86)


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
