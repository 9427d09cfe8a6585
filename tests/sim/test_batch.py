"""simulate_batch against sequential simulate, arm by arm, on every path.

The loop path of simulate_batch (``method="loop"``, what ``"auto"`` runs without numba for
fewer than 8 arms) against the NumPy lockstep path, where it reported wrongly before: ``stop_t``
of arms that ran to the end, the state, errors and joint of an arm that diverged; and
BatchControl refusing text and booleans by name. Found by the batch mutation tests (issue 14).

simulate_batch checked arm by arm and against independent results.

* Every arm differs (payload, friction with viscous != Coulomb, controller model and its
  friction, adaptive bounds and estimates), gains and ``psi`` differ per joint, and the path
  starts moving (``q``, ``qd``, ``qdd`` distinct and non-zero): each row must equal its own
  sequential :func:`simulate` run, so a row, joint or field mixed up anywhere shows.
* A decoupled arm (mass matrix ``diag(Im)``, friction only) has a closed-form flow under a held
  torque: every integrator, the multi-rate hold and the adaptive law (with its joint indexing)
  against a loop written out by hand here.
* Every refused argument has a case of its own and its message names the argument.
* Divergence: marked or raised per arm, with time and joint, the other arms untouched.

Runs of 23 plant steps (1 ms) under a 5 ms controller, so the last hold is a partial one.
The tests of the compiled path have "compiled" in their names (the mutation run deselects
them: numba cannot compile mutmut's trampolines).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics, Gains, thesis_path
from puma_pin.control.adaptive import Adaptation, CraigAdaptive
from puma_pin.control.base import Controller
from puma_pin.control.computed_torque import ComputedTorque, ModelTerms
from puma_pin.control.pid import PD
from puma_pin.dynamics import compiled
from puma_pin.dynamics import compiled as _compiled
from puma_pin.dynamics.explicit import NAMES
from puma_pin.dynamics.pinocchio_backend import PinocchioDynamics
from puma_pin.sim import batch as batch_module
from puma_pin.sim.batch import (
    COMPILED_CHUNK,
    NUMPY_CHUNK,
    BatchControl,
    BatchResult,
    simulate_batch,
    stack_arms,
)
from puma_pin.sim.simulate import (
    Sensing,
    SimulationDiverged,
    SimulationResult,
    SimulationSettings,
    simulate,
)
from puma_pin.trajectory.paths import Quintic

THESIS_PATH = thesis_path()
TRUTH = ExplicitConstants.from_parameters(AKB86)
IM = TRUTH.vector[22:25]
METHODS = ["numpy", "loop", "compiled"]  # the test extra installs numba
N_RANDOM = 4


def _arms(seed: int) -> tuple[list[ExplicitDynamics], list[ExplicitDynamics]]:
    """Per-arm plants (own payloads and friction) and per-arm controller models."""
    rng = np.random.default_rng(seed)
    plants = [
        ExplicitDynamics.from_parameters(
            AKB86.with_payload(m).with_thesis_friction() if i % 2 else AKB86.with_payload(m),
            compiled=False,
        )
        for i, m in enumerate(rng.uniform(0.0, 2.3, N_RANDOM))
    ]
    models = [
        ExplicitDynamics(TRUTH.scaled(b), compiled=False) for b in rng.uniform(-0.05, 0.1, N_RANDOM)
    ]
    return plants, models


def _adaptive_for(model: ExplicitDynamics, i: int) -> CraigAdaptive:
    lo, hi = 0.9 * IM * (1 - 0.01 * i), 1.15 * IM
    return CraigAdaptive(
        model, Gains.thesis(), Adaptation(("Im1", "Im2", "Im3"), (2, 2, 0.2), lo, hi)
    )


def _compare(batch: object, seq: list, atol: float = 1e-12) -> None:
    for i, one in enumerate(seq):
        arm = batch.arm(i)  # type: ignore[attr-defined]
        for f in ("q", "qd", "qdd", "tau", "record"):
            np.testing.assert_allclose(
                getattr(arm, f), getattr(one, f), rtol=0, atol=atol, err_msg=f
            )
        np.testing.assert_allclose(
            batch.max_abs_e[i],
            np.abs(one.e).max(axis=0),
            rtol=0,
            atol=atol,  # type: ignore[attr-defined]
        )
        np.testing.assert_allclose(
            batch.rms_e[i],
            np.sqrt(np.mean(one.e**2, axis=0)),
            rtol=0,
            atol=atol,  # type: ignore[attr-defined]
        )
        np.testing.assert_allclose(batch.final_e[i], one.e[-1], rtol=0, atol=atol)  # type: ignore[attr-defined]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("integrator", ["thesis", "rk4"])
def test_computed_torque_batch_equals_each_sequential_run(method: str, integrator: str) -> None:
    plants, models = _arms(1)
    ctrls = [ComputedTorque(m, Gains.thesis()) for m in models]
    s = SimulationSettings(integrator=integrator, torque_limit=60.0)
    seq = [simulate(p, c, THESIS_PATH, s) for p, c in zip(plants, ctrls, strict=True)]
    batch = simulate_batch(
        plants,
        BatchControl.from_controllers(ctrls),
        THESIS_PATH,
        s,
        keep="trajectories",
        method=method,
    )
    assert batch.method == method and batch.ok.all()
    _compare(batch, seq)


@pytest.mark.parametrize("method", METHODS)
def test_adaptive_batch_equals_sequential_trials_with_estimates_carried(method: str) -> None:
    plants, models = _arms(2)
    ctrls = [_adaptive_for(m, i) for i, m in enumerate(models)]
    s = SimulationSettings(integrator="euler")
    control = BatchControl.from_controllers(ctrls)
    for _trial in range(2):
        seq = [simulate(p, c, THESIS_PATH, s) for p, c in zip(plants, ctrls, strict=True)]
        batch = simulate_batch(plants, control, THESIS_PATH, s, keep="trajectories", method=method)
        _compare(batch, seq)
        est = np.array([c.state["estimates"] for c in ctrls])
        np.testing.assert_allclose(batch.estimates, est, rtol=0, atol=1e-12)
        assert not np.allclose(est, control.estimates)  # the estimates did move
        control = control.with_estimates(batch.estimates)
    # from_controllers picks up the learned state just the same
    np.testing.assert_allclose(
        BatchControl.from_controllers(ctrls).estimates, control.estimates, rtol=0, atol=1e-12
    )


def test_paths_agree_on_summaries_and_auto_chooses_by_size() -> None:
    plants, _ = _arms(3)
    control = BatchControl(ExplicitDynamics(TRUTH.scaled(0.1)), Gains.thesis())
    res = {
        m: simulate_batch(stack_arms(plants), control, THESIS_PATH, method=m, chunk=3)
        for m in METHODS
    }
    for r in res.values():
        np.testing.assert_allclose(r.max_abs_e, res["loop"].max_abs_e, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.final_e, res["loop"].final_e, rtol=0, atol=1e-12)
        assert r.q is None
    auto = simulate_batch(plants, control, THESIS_PATH).method
    assert auto == ("compiled" if compiled.enabled() else "loop")


@pytest.mark.parametrize("method", METHODS)
def test_divergence_is_marked_or_raised_by_arm(method: str) -> None:
    good = TRUTH.vector
    bad = TRUTH.replace(Im2=-40.0, I2=-40.0).vector  # a plant whose mass matrix is not SPD
    plant = ExplicitDynamics(np.array([good, bad, good]), compiled=False)
    control = BatchControl(ExplicitDynamics(TRUTH), Gains.thesis())
    r = simulate_batch(plant, control, THESIS_PATH, method=method, on_divergence="mark")
    assert r.status.tolist() == [0, 2, 0]
    np.testing.assert_allclose(r.max_abs_e[0], r.max_abs_e[2], rtol=0, atol=1e-15)
    with pytest.raises(SimulationDiverged, match="arm 1"):
        simulate_batch(plant, control, THESIS_PATH, method=method)


def test_bad_input_raises_named_errors() -> None:
    plants, models = _arms(4)
    control = BatchControl(models[0], Gains.thesis())
    with pytest.raises(ValueError, match="method must be"):
        simulate_batch(plants, control, THESIS_PATH, method="gpu")
    with pytest.raises(ValueError, match="keep must be"):
        simulate_batch(plants, control, THESIS_PATH, keep="all")
    with pytest.raises(ValueError, match="arms"):
        three = BatchControl(stack_arms(models[:3]), Gains.thesis())
        simulate_batch(plants, three, THESIS_PATH)
    with pytest.raises(ValueError, match="motor inertias only"):
        BatchControl(models[0], Gains.thesis(), Adaptation(("I1",), [1.0], [0.0], [2.0]))
    with pytest.raises(ValueError, match="within"):
        BatchControl(models[0], Gains.thesis(), Adaptation(("Im1",), [1.0], [5.0], [6.0]))
    with pytest.raises(ValueError, match="full model"):
        BatchControl.from_controllers(
            [ComputedTorque(models[0], Gains.thesis(), terms=ModelTerms(coriolis=False))]
        )
    with pytest.raises(ValueError, match="whole multiple"):
        simulate_batch(
            plants,
            BatchControl(models[0], Gains.thesis(), period=0.0025),
            THESIS_PATH,
            SimulationSettings(dt=0.002),
        )
    with pytest.raises(TypeError, match="BatchControl"):
        simulate_batch(plants, ComputedTorque(models[0], Gains.thesis()), THESIS_PATH)  # type: ignore[arg-type]


@pytest.mark.parametrize("method", METHODS)
def test_quantised_differenced_sensing_batch_equals_each_sequential_run(method: str) -> None:
    plants, models = _arms(3)
    s = SimulationSettings(sensing=Sensing(2e-4, "differenced"), integrator="euler")
    ctrls = [ComputedTorque(m, Gains.thesis()) for m in models]
    seq = [simulate(p, c, THESIS_PATH, s) for p, c in zip(plants, ctrls, strict=True)]
    fresh = [ComputedTorque(m, Gains.thesis()) for m in models]
    batch = simulate_batch(plants, fresh, THESIS_PATH, s, keep="trajectories", method=method)
    assert batch.q is not None and batch.tau is not None
    for i, r in enumerate(seq):
        np.testing.assert_allclose(batch.q[i], r.q, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(batch.tau[i], r.tau, rtol=1e-12, atol=1e-10)
    assert len({float(x) for x in batch.q[:, -1, 0]}) == len(plants)  # the arms differ


@pytest.mark.parametrize("period", [float("nan"), float("inf"), 0.0, -0.005, "5 ms"])
def test_batch_control_refuses_a_period_by_name_at_construction(period: object) -> None:
    _, models = _arms(5)
    with pytest.raises((ValueError, TypeError), match=r"^period must be"):
        BatchControl(models[0], Gains.thesis(), period=period)  # type: ignore[arg-type]


# --- The loop path of simulate_batch (``method="loop"``, what ``"auto"`` runs without numba for
# fewer than 8 arms) against the NumPy lockstep path, where it reported wrongly before: ``stop_t``
# of arms that ran to the end, the state, errors and joint of an arm that diverged; and
# BatchControl refusing text and booleans by name. Found by the batch mutation tests (issue 14).


def _heavy_constants() -> np.ndarray:
    k: np.ndarray = TRUTH.vector.copy()
    k[NAMES.index("g1") :] *= 400.0  # 400 times the gravity the controller expects: it falls
    return k


PLANT = ExplicitDynamics(np.array([TRUTH.vector, _heavy_constants()]), compiled=False)
CONTROL = BatchControl(ExplicitDynamics(TRUTH, compiled=False), Gains.thesis())
S = SimulationSettings(duration=0.1, divergence=20.0)


def test_stop_t_is_the_runs_end_for_arms_that_ran_to_the_end() -> None:
    # BatchResult docstring: "stop_t (N,) when each arm stopped (the run's end for status 0)"
    for method in ("numpy", "loop"):
        res = simulate_batch(PLANT, CONTROL, thesis_path(), S, method=method, on_divergence="mark")
        assert res.status[0] == 0
        assert res.stop_t[0] == pytest.approx(0.1), method  # loop: 0.0


def test_a_diverged_arm_reports_where_it_stopped_on_every_path() -> None:
    a, b = (
        simulate_batch(PLANT, CONTROL, thesis_path(), S, method=m, on_divergence="mark")
        for m in ("numpy", "loop")
    )
    assert a.status.tolist() == b.status.tolist() == [0, 1]
    for f in ("q_end", "qd_end", "max_abs_e", "final_e", "rms_e"):
        np.testing.assert_allclose(getattr(b, f)[1], getattr(a, f)[1], atol=1e-12, err_msg=f)
    # loop: all zeros for the diverged arm


def test_the_raised_error_names_the_diverging_joint_on_every_path() -> None:
    joints = []
    for method in ("numpy", "loop"):
        with pytest.raises(SimulationDiverged) as info:
            simulate_batch(PLANT, CONTROL, thesis_path(), S, method=method)
        joints.append(info.value.joint)
    assert joints[0] == 1 and joints[1] == joints[0]  # loop: 0 (argmax of zeros)


def test_batch_control_refuses_text_and_booleans_by_name_like_adaptation() -> None:
    # 4: _rows converts to float64 before check_batch, so check_batch's refusal of text and
    # booleans (what Adaptation's check_vector does for the same numbers) never fires.
    a = Adaptation(("Im1", "Im2"), [1.0, 2.0], [0.5, 0.5], [5.0, 9.0])
    model = ExplicitDynamics(TRUTH, compiled=False)
    with pytest.raises(TypeError, match="lower"):
        Adaptation(("Im1", "Im2"), [1.0, 2.0], ["0.5", "0.5"], [5.0, 9.0])  # refused: passes
    with pytest.raises(TypeError, match="estimates"):
        BatchControl(model, Gains.thesis(), a, np.array(["1.0", "2.0"]))  # accepted as floats
    with pytest.raises(TypeError, match="estimates"):
        BatchControl(model, Gains.thesis(), a, np.array([True, True]))  # accepted as 1.0


def test_simulate_reports_where_a_diverged_run_stopped() -> None:
    from puma_pin.control.computed_torque import ComputedTorque
    from puma_pin.sim.simulate import simulate

    plant = ExplicitDynamics(_heavy_constants(), compiled=False)
    model = ExplicitDynamics(TRUTH, compiled=False)
    path = thesis_path()
    with pytest.raises(SimulationDiverged) as info:
        simulate(plant, ComputedTorque(model, Gains.thesis()), path, S)
    exc = info.value
    assert exc.q is not None and exc.qd is not None and exc.e is not None
    samples = round(exc.t / S.dt)  # the states before each step taken
    assert exc.e.shape == (samples, 6)
    assert not (exc.q @ exc.q < 400.0 and exc.qd @ exc.qd < 400.0)  # beyond the bound
    short = SimulationSettings(duration=(samples - 1) * S.dt, divergence=1e9)
    res = simulate(plant, ComputedTorque(model, Gains.thesis()), path, short)
    np.testing.assert_allclose(exc.e, res.e, rtol=0, atol=1e-12)  # the same run, cut short


# --- simulate_batch checked arm by arm and against independent results.


DT, PERIOD, T = (
    0.001,
    0.005,
    0.023,
)  # 23 plant steps, 5 updates, the last holding 3 steps
QI = np.array([0.1, -0.3, 0.45, 0.2, -0.6, 0.35])
VI = np.array([1.2, -0.8, 0.5, 1.5, -1.1, 0.7])
VF = np.array([1.6, -1.3, 0.9, 1.1, -1.9, 1.0])
PATH = Quintic.between(
    QI,
    QI + 0.5 * (VI + VF) * T + np.array([1.0, -2.0, 3.0, -1.5, 2.5, 0.5]) * 1e-4,
    T,
    vi=VI,
    vf=VF,
    ai=[3.0, -2.0, 4.0, -1.0, 2.5, -3.5],
    af=[-2.0, 1.5, 3.0, 2.0, -1.0, 2.2],
)
GAINS = Gains(kp=[81.0, 100.0, 121.0, 64.0, 144.0, 90.0], kv=[18.0, 20.0, 22.0, 16.0, 24.0, 19.0])
PSI = np.array([7.0, 8.5, 6.0, 9.5, 5.5, 10.0])
N = 3
PARAMS = (
    "Im3",
    "Im1",
    "Im5",
)  # not in NAMES order: joint indexing must follow the names
GAMMA = np.array([8.0, 5.0, 0.05])
PAYLOADS = (0.4, 1.7, 0.9)
SCALES = (0.08, -0.04, 0.12)


def _plant(i: int) -> ExplicitDynamics:
    v = np.array([0.31, 0.52, 0.23, 0.07, 0.09, 0.04]) * (1.0 + 0.3 * i)
    c = np.array([0.11, 0.27, 0.45, 0.02, 0.13, 0.06]) * (1.0 + 0.5 * i)
    return ExplicitDynamics.from_parameters(
        AKB86.with_payload(PAYLOADS[i]).with_friction(v, c), compiled=False
    )


def _model(i: int) -> ExplicitDynamics:
    v = np.array([0.2, 0.4, 0.15, 0.05, 0.06, 0.03]) * (1.0 + 0.2 * i)
    c = np.array([0.12, 0.1, 0.3, 0.04, 0.02, 0.05]) * (1.0 + 0.4 * i)
    return ExplicitDynamics(TRUTH.scaled(SCALES[i]), v, c, compiled=False)


PLANTS = [_plant(i) for i in range(N)]
MODELS = [_model(i) for i in range(N)]


def _im(model: ExplicitDynamics) -> np.ndarray:
    out: np.ndarray = model.constants_table[0, [NAMES.index(p) for p in PARAMS]].copy()
    return out


def _bounds(i: int) -> tuple[np.ndarray, np.ndarray]:
    est = _im(MODELS[i])
    if i == 1:  # tight on both sides: the projection engages whichever way the estimates move
        return est - 1e-5, est + 1e-5
    return est * (0.8 - 0.01 * i), est * (1.3 + 0.02 * i)


def _ct() -> list[ComputedTorque]:
    return [ComputedTorque(m, GAINS, period=PERIOD) for m in MODELS]


def _adaptive() -> list[CraigAdaptive]:
    out = []
    for i, m in enumerate(MODELS):
        lo, hi = _bounds(i)
        out.append(CraigAdaptive(m, GAINS, Adaptation(PARAMS, GAMMA, lo, hi, PSI), PERIOD))
    return out


def _settings(**kw: Any) -> SimulationSettings:
    return SimulationSettings(**{"dt": DT, **kw})


def _same_rows(res: BatchResult, seq: list[SimulationResult], atol: float = 1e-12) -> None:
    """Every field of every arm equals its sequential run."""
    kw: dict[str, Any] = {"rtol": 0.0, "atol": atol}
    assert res.arms == len(seq) and res.ok.all() and res.status.tolist() == [0] * len(seq)
    for i, one in enumerate(seq):
        arm = res.arm(i)
        for f in ("q", "qd", "qdd", "tau", "record"):
            np.testing.assert_allclose(getattr(arm, f), getattr(one, f), **kw, err_msg=f)
        np.testing.assert_array_equal(arm.t, one.t)
        np.testing.assert_array_equal(arm.record_t, one.record_t)
        for f in ("q_d", "qd_d", "qdd_d"):
            np.testing.assert_array_equal(getattr(arm, f), getattr(one, f), err_msg=f)
        assert arm.record_names == one.record_names and arm.controller == one.controller
        assert arm.settings is res.settings
        e = one.e
        np.testing.assert_allclose(res.max_abs_e[i], np.abs(e).max(axis=0), **kw)
        np.testing.assert_allclose(res.rms_e[i], np.sqrt(np.mean(e * e, axis=0)), **kw)
        np.testing.assert_allclose(res.final_e[i], e[-1], **kw)
        np.testing.assert_allclose(res.q_end[i], one.q[-1], **kw)
        np.testing.assert_allclose(res.qd_end[i], one.qd[-1], **kw)
        state = one.final_state.values
        assert set(arm.final_state.values) == set(state)
        if "estimates" in state:
            np.testing.assert_allclose(res.estimates[i], state["estimates"], **kw)
            np.testing.assert_allclose(arm.final_state["estimates"], state["estimates"], **kw)
        for k in set(state) - {"estimates"}:  # the transient state, fresh
            np.testing.assert_array_equal(arm.final_state[k], np.zeros_like(state[k]))


def _distinct_data_premises() -> None:
    """The data tell quantities apart (class 2): asserted, not assumed."""
    for m in (*PLANTS, *MODELS):
        k = m.unchecked
        assert not np.allclose(k.viscous, k.coulomb)
    q, qd, qdd = PATH.evaluate(np.array([0.0]))
    assert np.all(np.abs(qd) > 0.1) and np.all(np.abs(qdd) > 0.1) and not np.allclose(q, qd)
    assert len(set(GAINS.kp.tolist())) == 6 and len(set(GAINS.kv.tolist())) == 6


# -- arm by arm against sequential simulate ----------------------------------------------------


@pytest.mark.parametrize("method", ["numpy", "loop"])
@pytest.mark.parametrize("integrator", ["thesis", "euler", "rk4"])
def test_computed_torque_rows_equal_sequential_runs(method: str, integrator: str) -> None:
    _distinct_data_premises()
    s = _settings(integrator=integrator)
    seq = [simulate(p, c, PATH, s) for p, c in zip(PLANTS, _ct(), strict=True)]
    control = BatchControl.from_controllers(_ct())
    assert control.name == "computed-torque" and control.arms == N and control.estimates is None
    res = simulate_batch(PLANTS, control, PATH, s, keep="trajectories", method=method, chunk=2)
    assert res.method == method and res.controller == "computed-torque"
    assert res.estimates.shape == (N, 0) and res.record.shape == (N, 5, 0)
    assert res.record_names == () and res.settings is s
    np.testing.assert_array_equal(res.t, np.arange(24) * DT)
    np.testing.assert_array_equal(res.record_t, np.arange(5) * PERIOD)
    _same_rows(res, seq)
    # the integrators differ, so the comparison above tells them apart
    other = "rk4" if integrator != "rk4" else "euler"
    alt = simulate(PLANTS[0], _ct()[0], PATH, _settings(integrator=other))
    assert np.abs(alt.q - seq[0].q).max() > 1e-9


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_adaptive_rows_equal_sequential_runs_with_per_arm_bounds(method: str) -> None:
    limit = (150.0, 350.0, 6.0, 3.0, 9.0, 2.0)
    s = _settings(integrator="rk4", torque_limit=limit)
    ctrls = _adaptive()
    control = BatchControl.from_controllers(ctrls)
    seq = [simulate(p, c, PATH, s) for p, c in zip(PLANTS, ctrls, strict=True)]
    res = simulate_batch(PLANTS, control, PATH, s, keep="trajectories", method=method, chunk=2)
    assert res.controller == "adaptive" and res.record_names == PARAMS
    _same_rows(res, seq)
    lo, hi = control.lower, control.upper
    assert lo is not None and hi is not None and control.estimates is not None
    # the estimates moved; arm 1's tight bounds held them (both projections seen)
    assert np.all(res.estimates != control.estimates)
    on_bound = (res.estimates == lo) | (res.estimates == hi)
    assert on_bound[1].all() and not on_bound[[0, 2]].any()
    assert np.any(res.record[1] == lo[1]) and np.any(res.record[1] == hi[1])
    # the limit clipped some joints and not others
    assert res.tau is not None
    clipped = np.isclose(np.abs(res.tau), np.array(limit), rtol=0, atol=1e-15)
    assert clipped[..., 2:].any() and not clipped[..., :2].any()
    assert np.all(np.abs(res.tau) <= np.array(limit))


def test_rows_equal_sequential_runs_compiled() -> None:
    cases: tuple[tuple[list[Controller], SimulationSettings], ...] = (
        (
            list(_ct()),
            _settings(integrator="thesis", torque_limit=(150.0, 350.0, 6.0, 3.0, 9.0, 2.0)),
        ),
        (list(_adaptive()), _settings(integrator="rk4")),
        (list(_adaptive()), _settings(integrator="euler", duration=0.017)),
    )
    for ctrls, s in cases:
        control = BatchControl.from_controllers(ctrls)  # before the runs move the estimates
        seq = [simulate(p, c, PATH, s) for p, c in zip(PLANTS, ctrls, strict=True)]
        res = simulate_batch(PLANTS, control, PATH, s, keep="trajectories", method="compiled")
        assert res.method == "compiled"
        _same_rows(res, seq, atol=1e-11)
        summary = simulate_batch(PLANTS, control, PATH, s, method="compiled", chunk=2)
        assert summary.q is None
        for f in (
            "max_abs_e",
            "final_e",
            "rms_e",
            "q_end",
            "qd_end",
            "estimates",
            "record",
        ):
            np.testing.assert_allclose(getattr(summary, f), getattr(res, f), rtol=0, atol=1e-13)
        np.testing.assert_array_equal(summary.stop_t, np.full(N, s.duration or T))


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_a_controller_period_other_than_5_ms(method: str) -> None:
    """2 ms (two plant steps a hold) for both controllers: the period reaches every path."""
    s = _settings(integrator="euler", duration=0.015)
    cases: tuple[list[Controller], ...] = (
        [ComputedTorque(m, GAINS, period=0.002) for m in MODELS],
        [
            CraigAdaptive(m, GAINS, Adaptation(PARAMS, GAMMA, *_bounds(i), PSI), 0.002)
            for i, m in enumerate(MODELS)
        ],
    )
    for ctrls in cases:
        control = BatchControl.from_controllers(list(ctrls))
        assert control.period == 0.002
        seq = [simulate(p, c, PATH, s) for p, c in zip(PLANTS, ctrls, strict=True)]
        res = simulate_batch(PLANTS, control, PATH, s, keep="trajectories", method=method)
        assert res.record_t.tolist() == pytest.approx(np.arange(8) * 0.002, abs=1e-15)
        _same_rows(res, seq)


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_summary_equals_trajectories_and_chunks_do_not_matter(method: str) -> None:
    control = BatchControl.from_controllers(_adaptive())
    s = _settings()
    full = simulate_batch(PLANTS, control, PATH, s, keep="trajectories", method=method)
    assert full.q is not None and full.q.shape == (N, 24, 6)
    for chunk in (None, 1, 2, 3, 5):
        part = simulate_batch(PLANTS, control, PATH, s, method=method, chunk=chunk)
        assert part.q is None and part.qd is None and part.qdd is None and part.tau is None
        assert part.q_d.shape == (24, 6)
        for f in (
            "max_abs_e",
            "final_e",
            "rms_e",
            "q_end",
            "qd_end",
            "estimates",
            "record",
        ):
            # a chunk of one arm runs the kernels' one-state methods, a larger chunk their
            # batch methods (another LAPACK solve): equal to rounding, not bit for bit
            np.testing.assert_allclose(
                getattr(part, f), getattr(full, f), rtol=1e-12, atol=1e-14, err_msg=f
            )
        np.testing.assert_array_equal(part.status, full.status)
    with pytest.raises(ValueError, match=r"arm\(\) needs the time series"):
        part.arm(0)


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_shared_rows_broadcast_to_every_arm(method: str) -> None:
    """One controller for N plants, and N controllers for one plant (rows of 1 broadcast)."""
    s = _settings(integrator="euler")
    one_control = BatchControl(MODELS[2], GAINS, period=PERIOD)
    assert one_control.arms == 1
    res = simulate_batch(
        stack_arms(PLANTS),
        one_control,
        PATH,
        s,
        keep="trajectories",
        method=method,
        chunk=2,
    )
    seq = [simulate(p, ComputedTorque(MODELS[2], GAINS, period=PERIOD), PATH, s) for p in PLANTS]
    _same_rows(res, seq)
    # one plant, three adaptive controllers (estimates and bounds per arm, one model)
    lo = 0.5 * _im(MODELS[0]) * np.array([[1.0], [1.2], [1.4]])
    hi = 2.0 * _im(MODELS[0]) + np.arange(N)[:, None]
    est = _im(MODELS[0]) * np.array([[1.0], [1.1], [0.9]])
    a = Adaptation(PARAMS, GAMMA, lo[0], hi[0], PSI)
    control = BatchControl(MODELS[0], GAINS, a, est, lo, hi, PERIOD)
    assert control.arms == N and control.model.arms is None
    res = simulate_batch(PLANTS[1], control, PATH, s, keep="trajectories", method=method, chunk=2)
    seq = []
    for i in range(N):
        k = MODELS[0].constants_table[0].copy()
        k[[NAMES.index(p) for p in PARAMS]] = est[i]
        u = MODELS[0].unchecked
        base = ExplicitDynamics(k, u.viscous, u.coulomb, compiled=False)
        own = Adaptation(PARAMS, GAMMA, lo[i], hi[i], PSI)
        seq.append(simulate(PLANTS[1], CraigAdaptive(base, GAINS, own, PERIOD), PATH, s))
    _same_rows(res, seq)
    assert not np.allclose(res.estimates[0], res.estimates[1])


# -- a decoupled arm: a closed-form flow and a hand-written loop ------------------------------

IM_D = np.array([1.4, 2.6, 0.7, 0.35, 0.45, 0.25])
V_D = np.array([0.9, 1.7, 0.4, 0.15, 0.3, 0.1])
C_D = np.array([0.3, 0.5, 0.9, 0.05, 0.2, 0.35])
VEL = np.array([1.5, -2.0, 1.0, -1.2, 2.2, 0.8])
Q0_D = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.6])
LINE = Quintic.between(Q0_D, Q0_D + VEL * T + 0.002, T, vi=VEL, vf=VEL)


def _decoupled(im: np.ndarray) -> ExplicitDynamics:
    k = np.zeros(len(NAMES))
    k[NAMES.index("Im1") : NAMES.index("Im6") + 1] = im
    return ExplicitDynamics(k, V_D, C_D, compiled=False)


def _flow(q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float) -> tuple[Any, Any]:
    """Exact flow of ``Im qdd = tau - V qd - C sign(qd)`` over ``h`` (no sign change)."""
    w = (tau - C_D * np.sign(qd)) / V_D  # the terminal velocity
    r = V_D / IM_D
    decay = np.exp(-r * h)
    return q + w * h + (qd - w) * (1.0 - decay) / r, w + (qd - w) * decay


def _hand_loop(integrator: str, adaptive: bool, steps: int = 23) -> dict[str, Any]:
    """The closed loop written out: the controller every 5 steps, the torque held between."""
    q_d, qd_d, qdd_d = LINE.evaluate(np.arange(steps + 1) * DT)
    q, qd = q_d[0].copy(), qd_d[0].copy()
    est = {"Im3": 0.6, "Im1": 1.5, "Im5": 0.5}
    lo, hi = (
        {"Im3": 0.55, "Im1": 1.0, "Im5": 0.44},
        {"Im3": 0.9, "Im1": 2.0, "Im5": 0.5005},
    )
    gamma = dict(zip(PARAMS, GAMMA.tolist(), strict=True))
    qdd_last = np.zeros(6)
    out = {f: np.zeros((steps + 1, 6)) for f in ("q", "qd", "qdd", "tau")}
    record = []
    tau = np.zeros(6)
    for k in range(steps):
        if k % 5 == 0:
            im = IM_D.copy()
            if adaptive:
                for p, x in est.items():
                    im[int(p[2]) - 1] = x
            e, ed = q_d[k] - q, qd_d[k] - qd
            tau = im * (qdd_d[k] + GAINS.kv * ed + GAINS.kp * e) + V_D * qd + C_D * np.sign(qd)
            if adaptive:  # D^-1 E1 is (ed + psi e) / Im; the regressor of Im_j is qdd_j
                x = (ed + PSI * e) / im
                for p in PARAMS:
                    j = int(p[2]) - 1
                    new = est[p] + PERIOD * gamma[p] * qdd_last[j] * x[j]
                    est[p] = min(max(new, lo[p]), hi[p])
                record.append([est[p] for p in PARAMS])
            else:
                record.append([])
        out["q"][k], out["qd"][k], out["tau"][k] = q, qd, tau
        a = (tau - V_D * qd - C_D * np.sign(qd)) / IM_D
        out["qdd"][k] = a
        if integrator == "rk4":
            q, qd = _flow(q, qd, tau, DT)
        else:
            qd_next = qd + a * DT
            q = q + qd_next * DT + (0.5 * DT * DT * a if integrator == "thesis" else 0.0)
            qd = qd_next
        qdd_last = a
    out["q"][steps], out["qd"][steps], out["tau"][steps] = q, qd, tau
    out["qdd"][steps] = (tau - V_D * qd - C_D * np.sign(qd)) / IM_D
    out["e"] = q_d - out["q"]
    out["record"] = np.array(record).reshape(len(record), 3 if adaptive else 0)
    out["lo"], out["hi"] = (np.array([b[p] for p in PARAMS]) for b in (lo, hi))
    out["est0"] = np.array([0.6, 1.5, 0.5])
    return out


def _decoupled_control(adaptive: bool, h: dict[str, Any]) -> BatchControl:
    if not adaptive:
        return BatchControl(_decoupled(IM_D), GAINS, period=PERIOD)
    a = Adaptation(PARAMS, GAMMA, h["lo"], h["hi"], PSI)
    return BatchControl(_decoupled(IM_D), GAINS, a, h["est0"], period=PERIOD)


def _check_decoupled(res: BatchResult, h: dict[str, Any], atol: float) -> None:
    kw: dict[str, Any] = {"rtol": 0.0, "atol": atol}
    assert res.q is not None and res.qd is not None and res.qdd is not None and res.tau is not None
    assert np.all(np.sign(h["qd"]) == np.sign(VEL))  # the premise of the closed form
    for i in range(res.arms):
        for f in ("q", "qd", "qdd", "tau"):
            np.testing.assert_allclose(getattr(res, f)[i], h[f], **kw, err_msg=f)
        np.testing.assert_allclose(res.max_abs_e[i], np.abs(h["e"]).max(axis=0), **kw)
        np.testing.assert_allclose(res.rms_e[i], np.sqrt(np.mean(h["e"] ** 2, axis=0)), **kw)
        np.testing.assert_allclose(res.final_e[i], h["e"][-1], **kw)
        np.testing.assert_allclose(res.q_end[i], h["q"][-1], **kw)
        np.testing.assert_allclose(res.qd_end[i], h["qd"][-1], **kw)
        np.testing.assert_allclose(res.record[i], h["record"], **kw)


@pytest.mark.parametrize("method", ["numpy", "loop"])
@pytest.mark.parametrize("integrator", ["thesis", "euler", "rk4"])
@pytest.mark.parametrize("adaptive", [False, True])
def test_every_integrator_on_a_decoupled_arm_with_a_closed_form(
    method: str, integrator: str, adaptive: bool
) -> None:
    h = _hand_loop(integrator, adaptive)
    plant = stack_arms([_decoupled(IM_D), _decoupled(IM_D)])
    res = simulate_batch(
        plant,
        _decoupled_control(adaptive, h),
        LINE,
        _settings(integrator=integrator),
        keep="trajectories",
        method=method,
        chunk=1,
    )
    _check_decoupled(res, h, atol=1e-11 if integrator == "rk4" else 1e-13)
    if adaptive:  # the law moved each estimate, Im5 up to its bound
        assert np.all(res.estimates[0] != h["est0"]) and res.estimates[0][2] == h["hi"][2]
    # the three integrators differ by more than the tolerance
    others = [_hand_loop(x, adaptive)["q"] for x in ("thesis", "euler", "rk4") if x != integrator]
    assert all(np.abs(o - h["q"]).max() > 1e-9 for o in others)


def test_every_integrator_on_a_decoupled_arm_compiled() -> None:
    for integrator in ("thesis", "euler", "rk4"):
        for adaptive in (False, True):
            h = _hand_loop(integrator, adaptive)
            res = simulate_batch(
                _decoupled(IM_D),
                _decoupled_control(adaptive, h),
                LINE,
                _settings(integrator=integrator),
                keep="trajectories",
                method="compiled",
            )
            _check_decoupled(res, h, atol=1e-11)


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_duration_shorter_than_the_path_and_a_single_step(method: str) -> None:
    # 17, 20 and 21 steps: the last hold partial, full, a single step
    for duration, steps in ((0.017, 17), (0.020, 20), (0.021, 21)):
        h = _hand_loop("euler", True, steps)
        s = _settings(integrator="euler", duration=duration)
        res = simulate_batch(
            _decoupled(IM_D),
            _decoupled_control(True, h),
            LINE,
            s,
            keep="trajectories",
            method=method,
        )
        updates = -(-steps // 5)
        assert res.q is not None and res.q.shape == (1, steps + 1, 6)
        assert res.record.shape == (1, updates, 3) and res.record_t.shape == (updates,)
        np.testing.assert_array_equal(res.t, np.arange(steps + 1) * DT)
        _check_decoupled(res, h, atol=1e-13)
    # a run shorter than one step (round(0.4) = 0) is refused, no longer one silent step
    with pytest.raises(ValueError, match=r"^SimulationSettings.dt \(0\.001 s\) must not be"):
        _settings(integrator="euler", duration=0.0004)


# -- divergence -------------------------------------------------------------------------------


def _heavy() -> ExplicitDynamics:
    """An arm with 400 times the gravity the controller expects: it falls."""
    k = TRUTH.vector.copy()
    k[NAMES.index("g1") :] *= 400.0
    return ExplicitDynamics(k, compiled=False)


def _not_spd() -> ExplicitDynamics:
    return ExplicitDynamics(TRUTH.replace(Im2=-40.0, I2=-40.0), compiled=False)


BOUND = 20.0


def _sequential_stop(
    plant: ExplicitDynamics, model: ExplicitDynamics, s: SimulationSettings
) -> SimulationDiverged:
    with pytest.raises(SimulationDiverged) as info:
        simulate(plant, ComputedTorque(model, GAINS, period=PERIOD), PATH, s)
    return info.value


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_an_arm_leaving_the_bound_is_marked_and_the_others_untouched(
    method: str,
) -> None:
    s = _settings(integrator="rk4", divergence=BOUND)
    plants = [PLANTS[0], _heavy(), PLANTS[2], _heavy()]
    models = [MODELS[0], MODELS[1], MODELS[2], MODELS[0]]
    ctrls = [ComputedTorque(m, GAINS, period=PERIOD) for m in models]
    control = BatchControl.from_controllers(ctrls)
    calls: list[int] = []
    res = simulate_batch(
        plants,
        control,
        PATH,
        s,
        keep="trajectories",
        method=method,
        chunk=2,
        on_divergence="mark",
        progress=calls.append,
    )
    assert calls == [2, 4]
    assert res.status.tolist() == [0, 1, 0, 1] and res.ok.tolist() == [
        True,
        False,
        True,
        False,
    ]
    for j in (1, 3):
        stop = _sequential_stop(plants[j], models[j], s)
        assert res.stop_t[j] == pytest.approx(stop.t, abs=1e-15)
        assert 0.0 < stop.t < T and round(stop.t / PERIOD, 9) == round(stop.t / PERIOD)
        with pytest.raises(
            ValueError,
            match=f"arm {j} did not run to the end: left the divergence bound",
        ):
            res.arm(j)
    for j in (0, 2):
        seq = simulate(plants[j], ctrls[j], PATH, s)
        np.testing.assert_allclose(res.arm(j).q, seq.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(res.max_abs_e[j], np.abs(seq.e).max(axis=0), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            res.rms_e[j], np.sqrt(np.mean(seq.e**2, axis=0)), rtol=0, atol=1e-12
        )


def test_a_diverged_arm_keeps_its_state_and_metrics_where_it_stopped() -> None:
    """NumPy path: the state, errors and RMS of the samples before the stop (the compiled path
    agrees, next test), checked against a run that stops at the same time without the bound.
    The arm is the second row of the second chunk (its rows are offset by the chunk's start)."""
    s = _settings(integrator="rk4", divergence=BOUND)
    plants = [PLANTS[0], PLANTS[1], PLANTS[2], _heavy()]
    control = BatchControl(MODELS[1], GAINS, period=PERIOD)
    res = simulate_batch(plants, control, PATH, s, method="numpy", on_divergence="mark", chunk=2)
    stop = res.stop_t[3]
    seq = _sequential_stop(plants[3], MODELS[1], s)
    assert res.status.tolist() == [0, 0, 0, 1] and stop == pytest.approx(seq.t, abs=1e-15)
    upto = simulate(
        plants[3],
        ComputedTorque(MODELS[1], GAINS, period=PERIOD),
        PATH,
        _settings(integrator="rk4", duration=stop, divergence=1e9),
    )
    kw: dict[str, Any] = {"rtol": 0.0, "atol": 1e-10}
    assert np.linalg.norm(upto.qd[-1]) >= BOUND > np.linalg.norm(upto.qd[-6])
    np.testing.assert_allclose(res.q_end[3], upto.q[-1], **kw)
    np.testing.assert_allclose(res.qd_end[3], upto.qd[-1], **kw)
    e = upto.e[:-1]  # the samples the batch saw before it stopped
    np.testing.assert_allclose(res.max_abs_e[3], np.abs(e).max(axis=0), **kw)
    np.testing.assert_allclose(res.rms_e[3], np.sqrt(np.mean(e * e, axis=0)), **kw)
    np.testing.assert_allclose(
        res.final_e[3], PATH.evaluate(np.array([T]))[0][0] - upto.q[-1], **kw
    )
    np.testing.assert_array_equal(res.stop_t[:3], [T, T, T])
    for j in range(3):  # the others as if alone
        one = simulate(plants[j], ComputedTorque(MODELS[1], GAINS, period=PERIOD), PATH, s)
        np.testing.assert_allclose(res.q_end[j], one.q[-1], **kw)
        np.testing.assert_allclose(res.qd_end[j], one.qd[-1], **kw)
        np.testing.assert_allclose(res.final_e[j], one.e[-1], **kw)
    with pytest.raises(SimulationDiverged) as info:
        simulate_batch(plants, control, PATH, s, method="numpy", chunk=2)
    assert info.value.t == stop and info.value.joint == int(np.argmax(np.abs(upto.qd[-1])))
    assert info.value.joint == seq.joint
    assert str(info.value) == f"arm 3 diverged at t = {stop:.4f} s: left the divergence bound"


def _exact_bound(square: float) -> float | None:
    """A float whose square is exactly ``square`` (a neighbour of its square root), if any."""
    bound = float(np.sqrt(square))
    for b in (bound, *(float(np.nextafter(bound, d)) for d in (np.inf, -np.inf))):
        if b * b == square:
            return b
    return None


@pytest.mark.parametrize("engine", ["numpy", "loop", "simulate"])
@pytest.mark.parametrize("which", ["q", "qd"])
def test_a_state_exactly_on_the_bound_has_diverged(engine: str, which: str) -> None:
    """``|q| = divergence`` (or ``|qd|``) stops the run: the state must stay strictly inside.
    The bound is chosen so that the state's sum of squares after the first hold equals its
    square exactly (computed as each engine computes it; about every other float is the
    square of a float, so the path is nudged until its state's is)."""

    def run(path: Quintic, s: SimulationSettings) -> Any:
        if engine == "simulate":
            return simulate(PLANTS[0], ComputedTorque(MODELS[0], GAINS, period=PERIOD), path, s)
        control = BatchControl(MODELS[0], GAINS, period=PERIOD)
        return simulate_batch(PLANTS[0], control, path, s, keep="trajectories", method=engine)

    for j in range(20):  # the state after the first hold depends on the start only
        nudge = 1e-3 * (1.0 + 0.05 * j)
        if which == "q":  # |qd| << |q|: the position bound decides
            path = Quintic.between(Q0_D + nudge, Q0_D + 2.0 * nudge, T)
        else:  # |q| << |qd|
            path = Quintic.between(np.full(6, nudge), nudge + VEL * T, T, vi=VEL, vf=VEL)
        free = run(path, _settings())
        q, qd = (free.q[5], free.qd[5]) if engine == "simulate" else (free.q[0, 5], free.qd[0, 5])
        x, other = (q, qd) if which == "q" else (qd, q)
        square = float(np.sum(x[None] * x[None], axis=1)[0]) if engine == "numpy" else float(x @ x)
        bound = _exact_bound(square)
        if bound is not None:
            break
    assert bound is not None and bound * bound == square
    assert float(other @ other) < 0.5 * square
    with pytest.raises(SimulationDiverged) as info:
        run(path, _settings(divergence=bound))
    assert info.value.t == pytest.approx(0.005, abs=1e-15)
    # one ulp more and the state after the first hold is inside: the run goes on past it (it may
    # leave later: the path moves on; a run of a single update is refused)
    try:
        run(path, _settings(duration=0.01, divergence=float(np.nextafter(bound, np.inf))))
    except SimulationDiverged as exc:
        assert exc.t > 0.005 + 1e-12


def test_diverged_arms_agree_between_numpy_and_compiled() -> None:
    s = _settings(integrator="euler", divergence=BOUND)
    plants = [_heavy(), PLANTS[1], _not_spd()]
    control = BatchControl.from_controllers(_ct())
    a, b = (
        simulate_batch(plants, control, PATH, s, method=m, on_divergence="mark")
        for m in ("numpy", "compiled")
    )
    np.testing.assert_array_equal(a.status, b.status)
    for f in ("stop_t", "q_end", "qd_end", "max_abs_e", "final_e", "rms_e"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-11, err_msg=f)


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_raise_names_the_first_diverged_arm_of_its_chunk(method: str) -> None:
    s = _settings(divergence=BOUND)
    plants = [PLANTS[0], PLANTS[1], _heavy(), _heavy()]
    control = BatchControl(MODELS[0], GAINS, period=PERIOD)
    stop = _sequential_stop(_heavy(), MODELS[0], s).t
    calls: list[int] = []
    with pytest.raises(SimulationDiverged) as info:
        simulate_batch(plants, control, PATH, s, method=method, chunk=2, progress=calls.append)
    assert str(info.value) == f"arm 2 diverged at t = {stop:.4f} s: left the divergence bound"
    assert calls == [2]  # the first chunk reported, the failing one not
    assert info.value.t == pytest.approx(stop, abs=1e-15)
    calls.clear()
    with pytest.raises(SimulationDiverged, match=r"^arm 0 diverged"):
        simulate_batch(
            plants[::-1],
            control,
            PATH,
            s,
            method=method,
            chunk=4,
            progress=calls.append,
        )
    assert calls == []


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_a_plant_mass_matrix_not_positive_definite_is_status_2(method: str) -> None:
    s = _settings()
    plants = [PLANTS[0], _not_spd(), PLANTS[2]]
    control = BatchControl(MODELS[1], GAINS, period=PERIOD)
    res = simulate_batch(plants, control, PATH, s, method=method, on_divergence="mark", chunk=3)
    assert res.status.tolist() == [0, 2, 0] and res.stop_t[1] == 0.0
    with pytest.raises(
        ValueError,
        match="arm 1 did not run to the end: its dynamics failed",
    ):
        simulate_batch(
            plants,
            control,
            PATH,
            s,
            keep="trajectories",
            method=method,
            on_divergence="mark",
        ).arm(1)
    seq = simulate(plants[2], ComputedTorque(MODELS[1], GAINS, period=PERIOD), PATH, s)
    np.testing.assert_allclose(res.max_abs_e[2], np.abs(seq.e).max(axis=0), rtol=0, atol=1e-12)
    with pytest.raises(
        SimulationDiverged,
        match=r"^arm 1 diverged at t = 0\.0000 s: its dynamics failed$",
    ):
        simulate_batch(plants, control, PATH, s, method=method)


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_an_adaptive_controller_model_not_positive_definite_is_status_2(
    method: str,
) -> None:
    bad = TRUTH.replace(Im2=-40.0, I2=-40.0).vector
    good = MODELS[0].constants_table[0]
    model = ExplicitDynamics(np.array([good, bad, good]), compiled=False)
    est = model.constants_table[:, [NAMES.index("Im1")]]
    a = Adaptation(("Im1",), [3.0], [0.5], [5.0], PSI)
    control = BatchControl(model, GAINS, a, est, period=PERIOD)
    s = _settings()
    res = simulate_batch(PLANTS, control, PATH, s, method=method, on_divergence="mark")
    assert res.status.tolist() == [0, 2, 0] and res.stop_t[1] == 0.0
    one = CraigAdaptive(ExplicitDynamics(good, compiled=False), GAINS, a, PERIOD)
    seq = simulate(PLANTS[2], one, PATH, s)
    np.testing.assert_allclose(res.estimates[2], one.state["estimates"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.record[2], seq.record, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.max_abs_e[2], np.abs(seq.e).max(axis=0), rtol=0, atol=1e-12)


# -- progress, chunks, automatic method -------------------------------------------------------


@pytest.mark.parametrize("method", ["numpy", "loop"])
def test_progress_reports_arms_done_after_each_chunk(method: str) -> None:
    control = BatchControl(MODELS[0], GAINS, period=PERIOD)
    s = _settings(duration=0.006)
    for chunk, expected in (
        (None, [3]),
        (1, [1, 2, 3]),
        (2, [2, 3]),
        (3, [3]),
        (7, [3]),
    ):
        calls: list[int] = []
        simulate_batch(PLANTS, control, PATH, s, method=method, chunk=chunk, progress=calls.append)
        assert calls == expected, chunk
    assert NUMPY_CHUNK == 1024 and COMPILED_CHUNK == 1024


def test_auto_chooses_the_compiled_path_when_enabled(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("PUMA_PIN_COMPILED", "1")
    control = BatchControl(MODELS[0], GAINS, period=PERIOD)
    res = simulate_batch(PLANTS, control, PATH, _settings(duration=0.006))
    assert res.method == "compiled"


def test_friction_given_once_for_all_arms_or_per_arm() -> None:
    """A model of N arms may hold one friction row for all arms and N rows of the other."""
    table = np.array([p.constants_table[0] for p in PLANTS])
    v = np.array([p.unchecked.viscous for p in PLANTS])
    c = np.array([p.unchecked.coulomb for p in PLANTS])
    s = _settings(duration=0.01)
    for vis, cou in ((v[1], c), (v, c[2])):
        plant = ExplicitDynamics(table, vis, cou, compiled=False)
        model = ExplicitDynamics(
            np.array([m.constants_table[0] for m in MODELS]), cou, vis, compiled=False
        )
        for m in ("numpy", "loop"):
            res = simulate_batch(plant, BatchControl(model, GAINS), PATH, s, method=m)
            for i in range(N):
                one_plant = ExplicitDynamics(
                    table[i],
                    np.broadcast_to(vis, (N, 6))[i],
                    np.broadcast_to(cou, (N, 6))[i],
                    compiled=False,
                )
                one_model = ExplicitDynamics(
                    MODELS[i].constants_table[0],
                    np.broadcast_to(cou, (N, 6))[i],
                    np.broadcast_to(vis, (N, 6))[i],
                    compiled=False,
                )
                one = simulate(one_plant, ComputedTorque(one_model, GAINS), PATH, s)
                np.testing.assert_allclose(res.q_end[i], one.q[-1], rtol=0, atol=1e-12)
                np.testing.assert_allclose(
                    res.max_abs_e[i], np.abs(one.e).max(axis=0), rtol=0, atol=1e-12
                )


def test_arm_needs_every_time_series() -> None:
    res = simulate_batch(
        PLANTS[0],
        BatchControl(MODELS[0], GAINS),
        PATH,
        _settings(duration=0.006),
        keep="trajectories",
        method="numpy",
    )
    assert res.arm(0).q.shape == (7, 6)
    for f in ("q", "qd", "qdd", "tau"):
        with pytest.raises(
            ValueError,
            match=r"^arm\(\) needs the time series: simulate_batch\(\.\.\., keep='trajectories'\)$",
        ):
            none: dict[str, Any] = {f: None}
            replace(res, **none).arm(0)


def test_method_needing_numba_is_refused_without_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(_compiled, "available", lambda: False)
    control = BatchControl(MODELS[0], GAINS, period=PERIOD)
    with pytest.raises(_compiled.CompiledPathUnavailable, match=r"method='compiled' needs numba"):
        simulate_batch(PLANTS, control, PATH, _settings(duration=0.006), method="compiled")


# -- BatchControl and stack_arms --------------------------------------------------------------


def test_stack_arms_keeps_each_arms_constants_and_friction() -> None:
    arms = stack_arms(PLANTS)
    assert arms.arms == N and arms.compiled is False
    np.testing.assert_array_equal(
        arms.constants_table, np.array([p.constants_table[0] for p in PLANTS])
    )
    k = arms.unchecked
    np.testing.assert_array_equal(k.viscous, np.array([p.unchecked.viscous for p in PLANTS]))
    np.testing.assert_array_equal(k.coulomb, np.array([p.unchecked.coulomb for p in PLANTS]))
    one = stack_arms(PLANTS[:1])
    assert one.arms == 1


def test_batch_control_defaults_copies_and_arm_counts() -> None:
    a = Adaptation(PARAMS, GAMMA, [0.1, 0.2, 0.15], [9.0, 8.0, 7.0], PSI)
    stacked = stack_arms(MODELS)
    c = BatchControl(stacked, GAINS, a)
    assert c.name == "adaptive" and c.arms == N and c.period == 0.005
    assert c.estimates is not None and c.lower is not None and c.upper is not None
    np.testing.assert_array_equal(
        c.estimates, np.array([_im(m) for m in MODELS])
    )  # in PARAMS order
    np.testing.assert_array_equal(c.lower, [[0.1, 0.2, 0.15]])
    np.testing.assert_array_equal(c.upper, [[9.0, 8.0, 7.0]])
    assert c.lower.shape == (1, 3) and c.estimates.dtype == np.float64
    mine = np.array([0.5, 1.0, 0.4])
    d = BatchControl(
        MODELS[0],
        GAINS,
        a,
        mine,
        np.array([0.2, 0.3, 0.35]),
        np.array([0.6, 1.1, 0.5]),
        0.01,
    )
    mine[0] = 99.0  # copied
    np.testing.assert_array_equal(d.estimates, [[0.5, 1.0, 0.4]])
    assert d.arms == 1 and d.period == 0.01
    e = d.with_estimates(np.array([[0.55, 1.05, 0.45], [0.3, 0.9, 0.36]]))
    assert e.model is d.model and e.gains is d.gains and e.adaptation is d.adaptation
    assert e.period == 0.01 and e.arms == 2
    np.testing.assert_array_equal(e.lower, [[0.2, 0.3, 0.35]])
    np.testing.assert_array_equal(e.upper, [[0.6, 1.1, 0.5]])
    np.testing.assert_array_equal(e.estimates, [[0.55, 1.05, 0.45], [0.3, 0.9, 0.36]])
    assert BatchControl(MODELS[0], GAINS).arms == 1 and BatchControl(stacked, GAINS).arms == N
    # estimates on the bounds are inside
    BatchControl(MODELS[0], GAINS, a, np.array([0.1, 8.0, 0.15]))
    BatchControl(MODELS[0], GAINS, a, np.array([9.0, 0.2, 7.0]))


def test_from_controllers_carries_each_controllers_state() -> None:
    ctrls = _adaptive()
    ctrls[2].state["estimates"] = ctrls[2].state["estimates"] * 1.01
    c = BatchControl.from_controllers(ctrls)
    assert c.adaptation is ctrls[0].adaptation and c.gains == GAINS and c.period == PERIOD
    np.testing.assert_array_equal(c.estimates, [x.state["estimates"] for x in ctrls])
    np.testing.assert_array_equal(c.lower, [_bounds(i)[0] for i in range(N)])
    np.testing.assert_array_equal(c.upper, [_bounds(i)[1] for i in range(N)])
    np.testing.assert_array_equal(c.model.constants_table, [m.constants_table[0] for m in MODELS])
    ct = BatchControl.from_controllers([ComputedTorque(m, GAINS, period=0.01) for m in MODELS])
    assert ct.adaptation is None and ct.period == 0.01 and ct.model.arms == N
    np.testing.assert_array_equal(ct.model.unchecked.coulomb, [m.unchecked.coulomb for m in MODELS])


def test_arm_result_has_the_controllers_final_state_form() -> None:
    s = _settings(duration=0.006)
    ct = simulate_batch(
        PLANTS[0],
        BatchControl(MODELS[0], GAINS),
        PATH,
        s,
        keep="trajectories",
        method="numpy",
    )
    state = ct.arm(0).final_state.values
    assert list(state) == ["integral"]
    np.testing.assert_array_equal(state["integral"], np.zeros(6))
    ad = simulate_batch(
        PLANTS[0],
        BatchControl.from_controllers(_adaptive()[:1]),
        PATH,
        s,
        keep="trajectories",
        method="numpy",
    )
    st = ad.arm(0).final_state
    assert set(st.values) == {"estimates", "qd_previous", "has_previous"}
    np.testing.assert_array_equal(st["qd_previous"], np.zeros(6))
    np.testing.assert_array_equal(st["has_previous"], np.zeros(1))
    np.testing.assert_array_equal(st["estimates"], ad.estimates[0])


# -- refused arguments, one case each ---------------------------------------------------------

ADAPT = Adaptation(("Im1", "Im2"), [1.0, 2.0], [0.5, 1.0], [5.0, 9.0], PSI)


@pytest.mark.parametrize(
    "models",
    [
        [],
        [object()],
        [PinocchioDynamics(AKB86)],
        [stack_arms(PLANTS[:2])],
        [PLANTS[0], stack_arms(PLANTS[:2])],
    ],
    ids=["empty", "object", "pinocchio", "multi-arm", "second-multi-arm"],
)
def test_stack_arms_refuses(models: list[Any]) -> None:
    with pytest.raises(
        ValueError,
        match=r"^models must be a non-empty sequence of single-arm ExplicitDynamics$",
    ):
        stack_arms(models)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        (
            {"model": object()},
            TypeError,
            r"^model must be ExplicitDynamics, got object$",
        ),
        ({"gains": (100.0, 20.0)}, TypeError, r"^gains must be Gains for 6 joints$"),
        ({"gains": Gains.thesis(5)}, TypeError, r"^gains must be Gains for 6 joints$"),
        ({"period": 0.0}, ValueError, r"^period must be > 0, got 0$"),
        ({"period": -0.005}, ValueError, r"^period must be > 0, got -0.005$"),
        (
            {"adaptation": "craig"},
            TypeError,
            r"^adaptation must be Adaptation, got str$",
        ),
        (
            {"adaptation": Adaptation(("Im1", "I2"), [1.0, 1.0], [0.0, 0.0], [9.0, 9.0])},
            ValueError,
            r"^simulate_batch adapts motor inertias only \(Im1, Im2, Im3, Im4, Im5, Im6\), "
            r"got \('Im1', 'I2'\)$",
        ),
        (
            {"adaptation": Adaptation(("Im1",), [1.0], [0.0], [9.0], acceleration="differenced")},
            ValueError,
            r"^simulate_batch's adaptive law takes the measured acceleration$",
        ),
        (
            {"adaptation": Adaptation(("Im1",), [1.0], [0.0], [9.0], psi=[7, 8, 0.0, 9, 5, 10])},
            ValueError,
            r"^adaptation.psi must satisfy 0 < psi < kv, got \[7.0, 8.0, 0.0, 9.0, 5.0, 10.0\]$",
        ),
        (
            {"adaptation": Adaptation(("Im1",), [1.0], [0.0], [9.0], psi=[7, 8, 6, 16.0, 5, 10])},
            ValueError,
            r"^adaptation.psi must satisfy 0 < psi < kv, got \[7.0, 8.0, 6.0, 16.0, 5.0, 10.0\]$",
        ),
        (
            {"adaptation": Adaptation(("Im1",), [1.0], [0.0], [9.0], psi=-1.0)},
            ValueError,
            r"^adaptation.psi must satisfy 0 < psi < kv, got \[-1.0, -1.0",
        ),
        (
            {"adaptation": ADAPT, "estimates": [1.0, 2.0, 3.0]},
            ValueError,
            r"^estimates must have shape \(N, 2\), got \(1, 3\)$",
        ),
        (
            {"adaptation": ADAPT, "lower": [[0.5]]},
            ValueError,
            r"^lower must have shape \(N, 2\), got \(1, 1\)$",
        ),
        (
            {"adaptation": ADAPT, "upper": [[5.0, 9.0, 1.0]]},
            ValueError,
            r"^upper must have shape \(N, 2\), got \(1, 3\)$",
        ),
        (
            {
                "adaptation": ADAPT,
                "lower": [[0.5, 1.0], [0.5, 9.5]],
                "estimates": [1.0, 9.5],
                "upper": [5.0, 9.0],
            },
            ValueError,
            r"^lower must be <= upper for every arm and parameter$",
        ),
        (
            {"adaptation": ADAPT, "estimates": [0.499, 2.0]},
            ValueError,
            r"^the initial estimates must lie within \[lower, upper\]$",
        ),
        (
            {"adaptation": ADAPT, "estimates": [[1.0, 2.0], [1.0, 9.01]]},
            ValueError,
            r"^the initial estimates must lie within \[lower, upper\]$",
        ),
        (
            {"adaptation": ADAPT, "estimates": [[np.nan, 2.0]]},
            ValueError,
            r"^estimates must be finite",
        ),
    ],
    ids=[
        "model",
        "gains-type",
        "gains-joints",
        "period-zero",
        "period-negative",
        "adaptation-type",
        "not-motor-inertia",
        "differenced",
        "psi-zero",
        "psi-kv",
        "psi-negative",
        "estimates-shape",
        "lower-shape",
        "upper-shape",
        "lower-above-upper",
        "estimate-below",
        "estimate-above",
        "estimate-nan",
    ],
)
def test_batch_control_refuses(kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    args: dict[str, Any] = {"model": MODELS[0], "gains": GAINS, **kwargs}
    with pytest.raises(error, match=match):
        BatchControl(**args)


def test_batch_control_accepts_psi_just_inside_and_a_tiny_period() -> None:
    a = Adaptation(("Im1",), [1.0], [0.0], [9.0], psi=[1e-9, 8, 6, 15.999, 5, 10])
    assert BatchControl(MODELS[0], GAINS, a, period=1e-4).period == 1e-4
    assert BatchControl(MODELS[0], GAINS, period=0.5).period == 0.5


def _pd() -> PD:
    return PD(GAINS, period=PERIOD)


@pytest.mark.parametrize(
    ("ctrls", "error", "match"),
    [
        (lambda: [], ValueError, r"^controllers must not be empty$"),
        (
            lambda: [_ct()[0], _adaptive()[0]],
            ValueError,
            r"^controllers must be of one class with the same gains and period$",
        ),
        (
            lambda: [
                _ct()[0],
                ComputedTorque(MODELS[1], Gains.thesis(), period=PERIOD),
            ],
            ValueError,
            "one class with the same gains",
        ),
        (
            lambda: [_ct()[0], ComputedTorque(MODELS[1], GAINS, period=0.01)],
            ValueError,
            "one class with the same gains and period",
        ),
        (
            lambda: [
                _ct()[0],
                ComputedTorque(MODELS[1], GAINS, command="velocity", period=PERIOD),
            ],
            ValueError,
            r"^simulate_batch runs computed torque 'pd' on the full model$",
        ),
        (
            lambda: [
                _ct()[0],
                ComputedTorque(MODELS[1], GAINS, terms=ModelTerms(friction=False), period=PERIOD),
            ],
            ValueError,
            r"^simulate_batch runs computed torque 'pd' on the full model$",
        ),
        (
            lambda: [ComputedTorque(PinocchioDynamics(AKB86), GAINS, period=PERIOD)],
            TypeError,
            r"^simulate_batch needs controller models that are ExplicitDynamics$",
        ),
        (
            lambda: [
                _adaptive()[0],
                CraigAdaptive(
                    MODELS[1],
                    GAINS,
                    Adaptation(("Im3", "Im1"), GAMMA[:2], [0.1, 0.1], [9.0, 9.0], PSI),
                    PERIOD,
                ),
            ],
            ValueError,
            r"^controllers must adapt the same parameters with one gamma$",
        ),
        (
            lambda: [
                _adaptive()[0],
                CraigAdaptive(
                    MODELS[1],
                    GAINS,
                    Adaptation(PARAMS, GAMMA * 1.5, *_bounds(1), PSI),
                    PERIOD,
                ),
            ],
            ValueError,
            r"^controllers must adapt the same parameters with one gamma$",
        ),
        (
            lambda: [
                _adaptive()[0],
                CraigAdaptive(
                    MODELS[1],
                    GAINS,
                    Adaptation(PARAMS, GAMMA, *_bounds(1), PSI * 0.9),
                    PERIOD,
                ),
            ],
            ValueError,
            r"^controllers must adapt the same parameters with one gamma$",
        ),
        (
            lambda: [
                _adaptive()[0],
                CraigAdaptive(
                    PinocchioDynamics(AKB86),
                    GAINS,
                    Adaptation(PARAMS, GAMMA, [0.1] * 3, [9.0] * 3, PSI),
                    PERIOD,
                ),
            ],
            TypeError,
            r"^simulate_batch needs controller models that are ExplicitDynamics$",
        ),
        (lambda: [_pd(), _pd()], TypeError, r"^no batched form of PD$"),
    ],
    ids=[
        "empty",
        "mixed-classes",
        "gains",
        "period",
        "command",
        "terms",
        "ct-pinocchio",
        "parameters",
        "gamma",
        "psi",
        "adaptive-pinocchio",
        "pd",
    ],
)
def test_from_controllers_refuses(ctrls: Any, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        BatchControl.from_controllers(ctrls())


def _refused(**kw: Any) -> None:
    args: dict[str, Any] = {
        "plant": PLANTS,
        "control": BatchControl(MODELS[0], GAINS, period=PERIOD),
        "path": PATH,
        "settings": _settings(duration=0.006),
        **kw,
    }
    simulate_batch(
        args.pop("plant"),
        args.pop("control"),
        args.pop("path"),
        args.pop("settings"),
        **args,
    )


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        (
            {"settings": {"dt": 0.001}},
            TypeError,
            r"^settings must be SimulationSettings, got dict$",
        ),
        (
            {"control": _ct()[0]},
            TypeError,
            r"^control must be BatchControl or a non-empty sequence of controllers, got "
            r"ComputedTorque$",
        ),
        (
            {"keep": "all"},
            ValueError,
            r"^keep must be 'summary' or 'trajectories', got 'all'$",
        ),
        (
            {"method": "gpu"},
            ValueError,
            r"^method must be one of \('auto', 'compiled', 'numpy', 'loop'\), got 'gpu'$",
        ),
        (
            {"on_divergence": "ignore"},
            ValueError,
            r"^on_divergence must be 'raise' or 'mark', got 'ignore'$",
        ),
        (
            {"control": BatchControl(stack_arms(MODELS[:2]), GAINS)},
            ValueError,
            r"^the plant holds 3 arms, the controllers 2$",
        ),
        (
            {
                "plant": stack_arms(PLANTS[:2]),
                "control": BatchControl(stack_arms(MODELS), GAINS),
            },
            ValueError,
            r"^the plant holds 2 arms, the controllers 3$",
        ),
        ({"chunk": 0}, ValueError, r"^chunk must be a positive integer, got 0$"),
        ({"chunk": -2}, ValueError, r"^chunk must be a positive integer, got -2$"),
        ({"chunk": True}, ValueError, r"^chunk must be a positive integer, got True$"),
        ({"chunk": 2.0}, ValueError, r"^chunk must be a positive integer, got 2.0$"),
        (
            {
                "control": BatchControl(MODELS[0], GAINS, period=0.0025),
                "settings": SimulationSettings(dt=0.002),
            },
            ValueError,
            r"^the controller's period \(0.0025 s\) must be a whole multiple of dt \(0.002 s\)$",
        ),
        (
            {"control": BatchControl(MODELS[0], GAINS, period=0.0004)},
            ValueError,
            r"^the controller's period \(0.0004 s\) must be a whole multiple of dt \(0.001 s\)$",
        ),
        (
            {"path": Quintic.between(np.zeros(5), np.ones(5), 0.01)},
            ValueError,
            r"^path has 5 joints, the plant 6$",
        ),
    ],
    ids=[
        "settings",
        "control",
        "keep",
        "method",
        "on_divergence",
        "controllers-2",
        "plant-2",
        "chunk-zero",
        "chunk-negative",
        "chunk-bool",
        "chunk-float",
        "period-multiple",
        "period-below-dt",
        "path-joints",
    ],
)
def test_simulate_batch_refuses(kwargs: dict[str, Any], error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        _refused(**kwargs)


def test_simulate_batch_accepts_a_period_within_rounding_of_a_multiple() -> None:
    res = simulate_batch(
        PLANTS[0],
        BatchControl(MODELS[0], GAINS, period=0.003 * (1 + 1e-12)),
        PATH,
        _settings(duration=0.006),
        method="numpy",
    )
    assert res.record_t.tolist() == [0.0, 0.003]
    assert batch_module.METHODS == ("auto", "compiled", "numpy", "loop")


@pytest.mark.parametrize("method", ["numpy", "loop"])
@pytest.mark.parametrize(("period", "dt"), [(0.0025, 0.002), (0.0055, 0.001), (0.0004, 0.001)])
def test_the_period_check_holds_on_every_path(method: str, period: float, dt: float) -> None:
    """The batch simulator's own check (the loop path would also meet simulate's), for a
    period rounding to one step, to several steps, and to none."""
    with pytest.raises(
        ValueError,
        match=rf"^the controller's period \({period:g} s\) must be a whole multiple of dt "
        rf"\({dt:g} s\)$",
    ):
        simulate_batch(
            PLANTS[0],
            BatchControl(MODELS[0], GAINS, period=period),
            PATH,
            _settings(dt=dt, duration=0.01),
            method=method,
        )
