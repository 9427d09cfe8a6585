"""simulate_batch against sequential simulate, arm by arm, on every path."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics, Gains, thesis_path
from puma_pin.control.adaptive import Adaptation, CraigAdaptive
from puma_pin.control.computed_torque import ComputedTorque, ModelTerms
from puma_pin.dynamics import compiled
from puma_pin.sim.batch import BatchControl, simulate_batch, stack_arms
from puma_pin.sim.simulate import Sensing, SimulationDiverged, SimulationSettings, simulate

PATH = thesis_path()
TRUTH = ExplicitConstants.from_parameters(AKB86)
IM = TRUTH.vector[22:25]
METHODS = ["numpy", "loop", "compiled"]  # the test extra installs numba
N = 4


def _arms(seed: int) -> tuple[list[ExplicitDynamics], list[ExplicitDynamics]]:
    """Per-arm plants (own payloads and friction) and per-arm controller models."""
    rng = np.random.default_rng(seed)
    plants = [
        ExplicitDynamics.from_parameters(
            AKB86.with_payload(m).with_thesis_friction() if i % 2 else AKB86.with_payload(m),
            compiled=False,
        )
        for i, m in enumerate(rng.uniform(0.0, 2.3, N))
    ]
    models = [ExplicitDynamics(TRUTH.scaled(b), compiled=False) for b in rng.uniform(-0.05, 0.1, N)]
    return plants, models


def _adaptive(model: ExplicitDynamics, i: int) -> CraigAdaptive:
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
    seq = [simulate(p, c, PATH, s) for p, c in zip(plants, ctrls, strict=True)]
    batch = simulate_batch(
        plants, BatchControl.from_controllers(ctrls), PATH, s, keep="trajectories", method=method
    )
    assert batch.method == method and batch.ok.all()
    _compare(batch, seq)


@pytest.mark.parametrize("method", METHODS)
def test_adaptive_batch_equals_sequential_trials_with_estimates_carried(method: str) -> None:
    plants, models = _arms(2)
    ctrls = [_adaptive(m, i) for i, m in enumerate(models)]
    s = SimulationSettings(integrator="euler")
    control = BatchControl.from_controllers(ctrls)
    for _trial in range(2):
        seq = [simulate(p, c, PATH, s) for p, c in zip(plants, ctrls, strict=True)]
        batch = simulate_batch(plants, control, PATH, s, keep="trajectories", method=method)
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
    res = {m: simulate_batch(stack_arms(plants), control, PATH, method=m, chunk=3) for m in METHODS}
    for r in res.values():
        np.testing.assert_allclose(r.max_abs_e, res["loop"].max_abs_e, rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.final_e, res["loop"].final_e, rtol=0, atol=1e-12)
        assert r.q is None
    auto = simulate_batch(plants, control, PATH).method
    assert auto == ("compiled" if compiled.enabled() else "loop")


@pytest.mark.parametrize("method", METHODS)
def test_divergence_is_marked_or_raised_by_arm(method: str) -> None:
    good = TRUTH.vector
    bad = TRUTH.replace(Im2=-40.0, I2=-40.0).vector  # a plant whose mass matrix is not SPD
    plant = ExplicitDynamics(np.array([good, bad, good]), compiled=False)
    control = BatchControl(ExplicitDynamics(TRUTH), Gains.thesis())
    r = simulate_batch(plant, control, PATH, method=method, on_divergence="mark")
    assert r.status.tolist() == [0, 2, 0]
    np.testing.assert_allclose(r.max_abs_e[0], r.max_abs_e[2], rtol=0, atol=1e-15)
    with pytest.raises(SimulationDiverged, match="arm 1"):
        simulate_batch(plant, control, PATH, method=method)


def test_bad_input_raises_named_errors() -> None:
    plants, models = _arms(4)
    control = BatchControl(models[0], Gains.thesis())
    with pytest.raises(ValueError, match="method must be"):
        simulate_batch(plants, control, PATH, method="gpu")
    with pytest.raises(ValueError, match="keep must be"):
        simulate_batch(plants, control, PATH, keep="all")
    with pytest.raises(ValueError, match="arms"):
        three = BatchControl(stack_arms(models[:3]), Gains.thesis())
        simulate_batch(plants, three, PATH)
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
            PATH,
            SimulationSettings(dt=0.002),
        )
    with pytest.raises(TypeError, match="BatchControl"):
        simulate_batch(plants, ComputedTorque(models[0], Gains.thesis()), PATH)  # type: ignore[arg-type]


@pytest.mark.parametrize("method", METHODS)
def test_quantised_differenced_sensing_batch_equals_each_sequential_run(method: str) -> None:
    plants, models = _arms(3)
    s = SimulationSettings(sensing=Sensing(2e-4, "differenced"), integrator="euler")
    ctrls = [ComputedTorque(m, Gains.thesis()) for m in models]
    seq = [simulate(p, c, PATH, s) for p, c in zip(plants, ctrls, strict=True)]
    fresh = [ComputedTorque(m, Gains.thesis()) for m in models]
    batch = simulate_batch(plants, fresh, PATH, s, keep="trajectories", method=method)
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
