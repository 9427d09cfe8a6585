"""The plant between two updates (sim/hold.py): the compiled hold, generated from each
integrator's own source, equals the Python hold bit for bit, and a failing step is reported.

The one-arm compiled run (sim/hold.py ``whole_run``): computed torque's law and the plant
compiled together from their own sources give the engine's loop's numbers bit for bit, and an
arm that would stop is run by the loop, so it stops where and as the loop stops it.
"""

from __future__ import annotations

import ast

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics
from puma_pin.control.base import Gains
from puma_pin.control.computed_torque import ComputedTorque, ModelTerms
from puma_pin.dynamics import compiled
from puma_pin.dynamics.arms import arms_of
from puma_pin.dynamics.interface import SingularMassMatrix
from puma_pin.sim.hold import Hold, _compiled_hold, _python_hold, compiled_source, holder, whole_run
from puma_pin.sim.integrators import INTEGRATORS
from puma_pin.sim.simulate import SimulationDiverged, SimulationSettings, simulate
from puma_pin.trajectory.paths import thesis_path

DT = 0.001


def _plants(arms: int, compiled: bool) -> list[ExplicitDynamics]:
    out = []
    for i in range(arms):
        p = AKB86.with_payload(0.7 * i)
        p = p.with_thesis_friction() if i % 2 else p
        out.append(ExplicitDynamics.from_parameters(p, compiled=compiled))
    return out


def _state(arms: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-1, 1, (arms, 6)),
        rng.uniform(-2, 2, (arms, 6)),
        rng.uniform(-30, 30, (arms, 6)),
    )


def _python(plant: object, integrator: str, arms: int, count: int) -> Hold:
    f = plant.forward_dynamics  # type: ignore[attr-defined]
    return Hold(arms, count, 6, _python_hold(INTEGRATORS[integrator], f, DT))


def _outputs(hold: Hold) -> list[np.ndarray]:
    return [*hold.rec, *hold.end]


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
@pytest.mark.parametrize("arms", [1, 3])
def test_compiled_hold_equals_the_python_hold_bit_for_bit(integrator: str, arms: int) -> None:
    plant = arms_of(_plants(arms, compiled=True))
    fast = holder(plant, integrator, DT, 5)
    slow = _python(plant, integrator, arms, 5)
    q, qd, tau = _state(arms, 7)
    assert fast(q, qd, tau, 5) == slow(q, qd, tau, 5) == (5, None)
    for x, y in zip(_outputs(fast), _outputs(slow), strict=True):
        np.testing.assert_array_equal(x, y)
    # the arms differ, and so do their trajectories: rows are not mixed up
    assert arms == 1 or not np.allclose(fast.rec[0][0], fast.rec[0][1])
    np.testing.assert_array_equal(q, _state(arms, 7)[0])  # the input state is not changed
    # the buffers are reused: a shorter call writes its steps and the state after them
    assert fast(q, qd, tau, 2) == (2, None)
    np.testing.assert_array_equal(fast.end, np.stack(slow.rec[:2])[:, :, 2])


@pytest.mark.parametrize("arms", [1, 2])
def test_numpy_plants_take_the_python_hold(arms: int) -> None:
    """NumPy plants step in Python: one arm on its kernel's one-state call, more on rows."""
    plant = arms_of(_plants(arms, compiled=False))
    q, qd, tau = _state(arms, 3)
    got, want = holder(plant, "rk4", DT, 3), _python(plant, "rk4", arms, 3)
    assert got(q, qd, tau, 3) == want(q, qd, tau, 3)
    for x, y in zip(_outputs(got), _outputs(want), strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_failing_step_stops_every_arm_at_its_state_and_names_the_error(compiled: bool) -> None:
    bad = ExplicitConstants.from_parameters(AKB86).replace(Im1=-50.0, I1=-50.0)
    plants = [_plants(1, compiled)[0], ExplicitDynamics(bad, compiled=compiled)]
    plant = arms_of(plants)
    q, qd, tau = _state(2, 5)
    hold = holder(plant, "thesis", DT, 4)
    done, error = hold(q, qd, tau, 4)
    assert done == 0 and isinstance(error, SingularMassMatrix)
    np.testing.assert_array_equal(hold.end[0], q)
    np.testing.assert_array_equal(hold.end[1], qd)
    np.testing.assert_array_equal(hold.rec[0][:, 0], q)


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_the_compiled_step_is_the_integrators_source_with_f_pointed_at_the_model(
    integrator: str,
) -> None:
    text = compiled_source(integrator)
    tree = ast.parse(text)
    fn = tree.body[0]
    assert isinstance(fn, ast.FunctionDef) and fn.name == "step"
    assert [a.arg for a in fn.args.args] == ["q", "qd", "tau", "dt", "k", "v", "c", "friction"]
    calls = {
        n.func.id
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
    }
    assert "f" not in calls and "accel" in calls
    assert hasattr(_compiled_hold(integrator), "hold")


# --- The one-arm compiled run (sim/hold.py ``whole_run``): computed torque's law and the plant
# compiled together from their own sources give the engine's loop's numbers bit for bit, and an arm
# that would stop is run by the loop, so it stops where and as the loop stops it.


def _pair(friction: bool) -> tuple[ExplicitDynamics, ExplicitDynamics]:
    p = AKB86.with_thesis_friction() if friction else AKB86
    plant = ExplicitDynamics.from_parameters(p.with_payload(1.3), compiled=True)
    c = ExplicitConstants.from_parameters(p).scaled(0.1)
    model = ExplicitDynamics(c, plant.unchecked.viscous * 0.8, plant.unchecked.coulomb, True)
    return plant, model


def _both(plant, model, settings, **kw):  # type: ignore[no-untyped-def]
    """The run as simulate makes it (the compiled whole run) and the loop's (a progress
    callback keeps the engine in its loop)."""
    fast = simulate(plant, ComputedTorque(model, Gains.thesis()), thesis_path(), settings, **kw)
    slow = simulate(
        plant, ComputedTorque(model, Gains.thesis()), thesis_path(), settings,
        progress=lambda fraction: None, **kw,
    )  # fmt: skip
    return fast, slow


@pytest.mark.skipif(not compiled.enabled(), reason="needs numba (extra 'fast')")
@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
@pytest.mark.parametrize("friction", [False, True])
def test_the_whole_run_is_the_loops_run_bit_for_bit(integrator: str, friction: bool) -> None:
    plant, model = _pair(friction)
    s = SimulationSettings(integrator=integrator, duration=0.4)
    fast, slow = _both(plant, model, s, q0=np.full(6, 0.05))
    for name in ("q", "qd", "qdd", "tau"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    assert np.abs(fast.e).max() > 0.0  # the model is wrong: the run has something to equal


@pytest.mark.skipif(not compiled.enabled(), reason="needs numba (extra 'fast')")
def test_only_computed_torque_pd_on_the_full_compiled_model_runs_whole() -> None:
    plant, model = _pair(True)
    arms = arms_of([plant])
    assert whole_run(arms, ComputedTorque(model, Gains.thesis()), "thesis") is not None
    reduced = ComputedTorque(model, Gains.thesis(), terms=ModelTerms(coriolis=False))
    assert whole_run(arms, reduced, "thesis") is None
    velocity = ComputedTorque(model, Gains.thesis(), command="velocity")
    assert whole_run(arms, velocity, "thesis") is None
    numpy_model = ExplicitDynamics(model.constants_table[0], compiled=False)
    assert whole_run(arms, ComputedTorque(numpy_model, Gains.thesis()), "thesis") is None


@pytest.mark.skipif(not compiled.enabled(), reason="needs numba (extra 'fast')")
def test_an_arm_that_diverges_stops_as_in_the_loop() -> None:
    plant, _ = _pair(False)
    wild = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(-0.9), compiled=True)
    s = SimulationSettings(duration=0.5, divergence=5.0)
    errors = []
    for progress in (None, lambda fraction: None):
        with pytest.raises(SimulationDiverged) as info:
            simulate(plant, ComputedTorque(wild, Gains.thesis()), thesis_path(), s,
                     progress=progress)  # fmt: skip
        errors.append(info.value)
    assert str(errors[0]) == str(errors[1]) and errors[0].t == errors[1].t
    np.testing.assert_array_equal(errors[0].q, errors[1].q)


@pytest.mark.skipif(not compiled.enabled(), reason="needs numba (extra 'fast')")
def test_a_stopped_arms_time_series_is_the_loops_to_the_end() -> None:
    """A stopped arm's time series (the compiled attempt, then the loop) is the one it has in a
    batch of two, where the whole run is never taken: zero past the stop."""
    from puma_pin.sim.batch import simulate_batch

    plant, _ = _pair(False)
    wild = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(-0.9), compiled=True)
    s = SimulationSettings(duration=0.5, divergence=5.0)
    runs = [
        simulate_batch([plant] * arms, [ComputedTorque(wild, Gains.thesis())], thesis_path(), s,
                       keep="trajectories", on_divergence="mark", method="compiled")
        for arms in (1, 2)
    ]  # fmt: skip
    assert runs[0].status[0] == runs[1].status[0] == 1
    assert runs[0].q is not None and runs[1].q is not None
    np.testing.assert_array_equal(runs[0].q[0], runs[1].q[0])
    assert not runs[0].q[0, -1].any()  # nothing recorded past the stop
