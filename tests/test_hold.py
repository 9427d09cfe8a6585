"""The plant between two updates (sim/hold.py): the compiled hold, generated from each
integrator's own source, equals the Python hold bit for bit, and a failing step is reported."""

from __future__ import annotations

import ast

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics
from puma_pin.dynamics.arms import arms_of
from puma_pin.dynamics.interface import SingularMassMatrix
from puma_pin.sim.hold import Hold, _compiled_hold, _python_hold, compiled_source, holder
from puma_pin.sim.integrators import INTEGRATORS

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
