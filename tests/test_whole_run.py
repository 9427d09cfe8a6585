"""The one-arm compiled run (sim/hold.py ``whole_run``): computed torque's law and the plant
compiled together from their own sources give the engine's loop's numbers bit for bit, and an
arm that would stop is run by the loop, so it stops where and as the loop stops it."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics
from puma_pin.control.base import Gains
from puma_pin.control.computed_torque import ComputedTorque, ModelTerms
from puma_pin.dynamics import compiled
from puma_pin.dynamics.arms import arms_of
from puma_pin.sim.hold import whole_run
from puma_pin.sim.integrators import INTEGRATORS
from puma_pin.sim.simulate import SimulationDiverged, SimulationSettings, simulate
from puma_pin.trajectory.paths import thesis_path

pytestmark = pytest.mark.skipif(not compiled.enabled(), reason="needs numba (extra 'fast')")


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


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
@pytest.mark.parametrize("friction", [False, True])
def test_the_whole_run_is_the_loops_run_bit_for_bit(integrator: str, friction: bool) -> None:
    plant, model = _pair(friction)
    s = SimulationSettings(integrator=integrator, duration=0.4)
    fast, slow = _both(plant, model, s, q0=np.full(6, 0.05))
    for name in ("q", "qd", "qdd", "tau"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    assert np.abs(fast.e).max() > 0.0  # the model is wrong: the run has something to equal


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
