"""The explicit model in SIMD lanes (numba) against the NumPy path, and the engine's pick-up."""

from __future__ import annotations

import ast
import contextlib
import functools
import math
import os
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics, thesis_path
from puma_pin.control.registry import make_controller
from puma_pin.dynamics import arms as arms_module
from puma_pin.dynamics import compiled, explicit, lanes
from puma_pin.dynamics.arms import LANES_FROM, Arms
from puma_pin.dynamics.explicit import CompiledExplicitKernel
from puma_pin.dynamics.interface import SingularMassMatrix
from puma_pin.sim import engine
from puma_pin.sim.batch import simulate_batch
from puma_pin.sim.engine import as_array_controller
from puma_pin.sim.hold import (
    _LANE_MODEL,
    Hold,
    _lane_hold,
    _python_hold,
    compiled_source,
    holder,
)
from puma_pin.sim.integrators import INTEGRATORS
from puma_pin.sim.simulate import SimulationSettings, _engine_run, _grid
from strategies import accelerations, angles, vec, velocities

METHODS = (
    ("inverse_dynamics_batch", 3),
    ("bias_torques_batch", 2),
    ("mass_matrix_batch", 1),
    ("gravity_batch", 1),
    ("forward_dynamics_batch", 3),
)
"""The batch methods that run in lanes, and how many of (q, qd, x) each takes."""

BASE = ExplicitConstants.from_parameters(AKB86)


def _pair(constants: object, fast: bool = False, **kw: object) -> tuple[Any, lanes.LaneKernel]:
    """(the NumPy kernel, the lane kernel, exact or fast) of one model."""
    slow = ExplicitDynamics(constants, compiled=False, **kw).unchecked  # type: ignore[arg-type]
    kernel = ExplicitDynamics(constants, compiled=True, **kw).unchecked  # type: ignore[arg-type]
    return slow, lanes.LaneKernel.of(kernel, fast)


def _close(fast: np.ndarray, slow: np.ndarray, reference: np.ndarray | None = None) -> None:
    """Equal to 1e-12 relative: each state's entries within 1e-12 of its largest (or of the
    largest of ``reference``, if that is larger)."""
    n = len(slow)
    scale = np.abs(slow).reshape(n, -1).max(axis=1)
    if reference is not None:
        scale = np.maximum(scale, np.abs(reference).reshape(n, -1).max(axis=1))
    scale = np.maximum(scale, np.finfo(float).tiny)
    err = np.abs(fast - slow).reshape(n, -1).max(axis=1)
    assert np.all(err <= 1e-12 * scale), (err / scale).max()


def _compare(slow: Any, lane: lanes.LaneKernel, q: np.ndarray, qd: np.ndarray,
             x: np.ndarray) -> None:  # fmt: skip
    """Every batch method: the exact lanes bit for bit, the fast ones to 1e-12 relative
    (forward dynamics relative to the accelerations its torques alone give, ``M^-1 tau``:
    where ``tau`` balances the bias exactly, ``qdd`` is 0 on the NumPy path and a rounding
    error on the fast lanes)."""
    for name, count in METHODS:
        args = (q, qd, x)[:count]
        a, b = getattr(lane, name)(*args), getattr(slow, name)(*args)
        if not lane.fast:
            np.testing.assert_array_equal(a, b)
            continue
        alone = np.linalg.solve(slow.mass_matrix_batch(q), x[..., None])[..., 0]
        _close(a, b, alone if name == "forward_dynamics_batch" else None)


def _states(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    q, qd = rng.uniform(-np.pi, np.pi, (n, 6)), rng.uniform(-3, 3, (n, 6))
    return q, qd, rng.uniform(-10, 10, (n, 6))


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
@settings(max_examples=60, deadline=None)
@given(q=angles, qd=velocities, qdd=accelerations, m=st.floats(0.0, 3.0), fast=st.booleans(),
       friction=st.sampled_from(["none", "symmetric", "asymmetric"]))  # fmt: skip
def test_lanes_equal_the_numpy_path_on_hypothesis_states(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float, friction: str, fast: bool
) -> None:
    # the state in every lane of a batch of 9, beside others (shared constants)
    c = ExplicitConstants.from_parameters(AKB86.with_payload(m))
    kw: dict[str, object] = {}
    if friction != "none":
        kw = {"viscous": 0.1 * AKB86.motor_inertias, "coulomb": 0.05 * AKB86.motor_inertias}
    if friction == "asymmetric":
        kw["coulomb_neg"] = 0.07 * AKB86.motor_inertias
    slow, lane = _pair(c, fast, **kw)
    rng = np.random.default_rng(0)
    others = _states(rng, 9)
    batch = [np.vstack([x, o])[:9] for x, o in zip((q, qd, qdd), others, strict=True)]
    _compare(slow, lane, *batch)
    _compare(slow, lane, batch[0], batch[1], slow.inverse_dynamics_batch(*batch))


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
@pytest.mark.parametrize("fast", [False, True])
@pytest.mark.parametrize("asymmetric", [False, True])
def test_per_arm_constants_and_friction(asymmetric: bool, fast: bool) -> None:
    rng = np.random.default_rng(3)
    n = 37
    table = np.array([BASE.scaled(b).vector for b in rng.uniform(-0.2, 0.2, n)])
    kw = {"viscous": rng.uniform(0, 0.2, (n, 6)), "coulomb": rng.uniform(0, 0.1, (n, 6))}
    if asymmetric:
        kw["coulomb_neg"] = rng.uniform(0, 0.1, (n, 6))
    slow, lane = _pair(table, fast, **kw)
    q, qd, qdd = _states(rng, n)
    qd[:5, 2] = 0.0  # at rest: no Coulomb torque
    _compare(slow, lane, q, qd, qdd)
    with pytest.raises(ValueError, match="one per arm"):
        lane.inverse_dynamics_batch(q[:3], qd[:3], qdd[:3])


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
@pytest.mark.parametrize("fast", [False, True])
def test_a_lane_does_not_depend_on_its_batch(fast: bool) -> None:
    rng = np.random.default_rng(1)
    _, lane = _pair(BASE, fast, viscous=0.1 * AKB86.motor_inertias)
    q, qd, x = _states(rng, 19)
    whole = [getattr(lane, name)(*(q, qd, x)[:count]) for name, count in METHODS]
    for lo, hi in ((0, 1), (3, 4), (2, 9), (5, 19), (1, 18)):
        for (name, count), ref in zip(METHODS, whole, strict=True):
            part = getattr(lane, name)(*(a[lo:hi] for a in (q, qd, x)[:count]))
            np.testing.assert_array_equal(part, ref[lo:hi])


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
@pytest.mark.parametrize("fast", [False, True])
def test_large_angles_take_the_compiled_path_and_nan_propagates(fast: bool) -> None:
    rng = np.random.default_rng(2)
    slow, lane = _pair(BASE, fast, viscous=0.1 * AKB86.motor_inertias)
    q, qd, x = _states(rng, 8)
    q[2, 3], q[5, 1] = 3.0 * lanes.TRIG_LIMIT, -7.0e8
    for name, count in METHODS:
        args = (q, qd, x)[:count]
        a, b = getattr(lane, name)(*args), getattr(slow, name)(*args)
        np.testing.assert_array_equal(a[[2, 5]], b[[2, 5]])  # the compiled path's: bit for bit
        _close(a, b)
    q[4, 2] = np.nan
    assert np.all(np.isnan(lane.inverse_dynamics_batch(q, qd, x)[4, 1:5]))


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
def test_sincos_is_within_two_units_in_the_last_place_of_one_of_libm() -> None:
    rng = np.random.default_rng(4)
    near = np.arange(-40, 41) * (np.pi / 2)
    wide = rng.uniform(-lanes.TRIG_LIMIT, lanes.TRIG_LIMIT, 500)
    xs = np.concatenate([rng.uniform(-10, 10, 2000), near, near + 1e-9, near - 3e-16, wide])
    for x in xs:
        s, c = lanes.sincos(float(x))
        assert (
            abs(s - math.sin(x))
            <= 2 * math.ulp(max(abs(math.sin(x)), 1e-300)) + 4e-16 * abs(x) * 1e-5
        )
        assert (
            abs(c - math.cos(x))
            <= 2 * math.ulp(max(abs(math.cos(x)), 1e-300)) + 4e-16 * abs(x) * 1e-5
        )
    with np.errstate(invalid="ignore"):  # NumPy's floor in Python: inf - inf warns
        assert all(math.isnan(v) for v in lanes.sincos(math.inf) + lanes.sincos(math.nan))


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
@pytest.mark.parametrize("fast", [False, True])
def test_not_positive_definite_names_the_row(fast: bool) -> None:
    bad = BASE.replace(Im1=-50.0, I1=-50.0).vector
    _, lane = _pair(np.array([BASE.vector, BASE.vector, bad, BASE.vector]), fast)
    with pytest.raises(SingularMassMatrix, match="row 2"):
        lane.forward_dynamics_batch(np.zeros((4, 6)), np.zeros((4, 6)), np.zeros((4, 6)))


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
def test_parameters_set_in_place_reach_the_lanes() -> None:
    rng = np.random.default_rng(5)
    n = 20
    slow, fast = _pair(np.tile(BASE.vector, (n, 1)), viscous=np.full((n, 6), 0.1))
    q, qd, qdd = _states(rng, n)
    index = [ExplicitDynamics.parameter_names.index(p) for p in ("Im1", "I3", "g1")]
    values = rng.uniform(0.5, 2.0, (n, 3)) * slow.parameter_table()[:, index]  # type: ignore[attr-defined]
    for k in (slow, fast):
        k.set_parameters(index, values)  # type: ignore[attr-defined]
    _compare(slow, fast, q, qd, qdd)
    friction = [ExplicitDynamics.parameter_names.index("viscous2")]
    for k in (slow, fast):
        k.set_parameters(friction, np.full((n, 1), 0.7))  # type: ignore[attr-defined]
    _compare(slow, fast, q, qd, qdd)
    other = fast.fork()
    other.set_parameters(index, 2.0 * values)
    _compare(slow, fast, q, qd, qdd)  # the fork's parameters are its own


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
def test_the_engine_picks_the_lanes_from_the_threshold(monkeypatch: pytest.MonkeyPatch) -> None:
    def plant(n: int) -> Arms:
        return Arms([ExplicitDynamics(BASE, compiled=True).unchecked for _ in range(n)])

    merged = plant(LANES_FROM)._merged
    assert isinstance(merged, lanes.LaneKernel) and not merged.fast  # the exact lanes
    assert not isinstance(plant(LANES_FROM - 1)._merged, lanes.LaneKernel)
    fork = plant(LANES_FROM).fork()
    assert isinstance(fork._merged, lanes.LaneKernel)
    monkeypatch.setenv(lanes.ENVIRONMENT_VARIABLE, "0")
    assert not isinstance(plant(LANES_FROM)._merged, lanes.LaneKernel)
    monkeypatch.delenv(lanes.ENVIRONMENT_VARIABLE)
    merged = plant(2)._merged
    assert isinstance(merged, CompiledExplicitKernel)
    monkeypatch.setattr(compiled, "available", lambda: False)  # without numba: today's path
    assert not lanes.available() and not lanes.enabled()
    assert arms_module._in_lanes(merged) is merged
    with pytest.raises(compiled.CompiledPathUnavailable, match="numba"):
        lanes.build((), (), (), (), (), None)


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
def test_engine_rows_in_lanes_equal_each_arm_alone_bit_for_bit() -> None:
    rng = np.random.default_rng(6)
    n = LANES_FROM + 3
    kernels = [ExplicitDynamics(BASE.scaled(b), compiled=True).unchecked
               for b in rng.uniform(-0.1, 0.1, n)]  # fmt: skip
    plant = Arms(kernels)
    assert isinstance(plant._merged, lanes.LaneKernel)
    q, qd, tau = _states(rng, n)
    qdd = plant.forward_dynamics(q, qd, tau)
    alone = np.array(
        [k.forward_dynamics(a, b, c) for k, a, b, c in zip(kernels, q, qd, tau, strict=True)]
    )
    _close(qdd, alone, np.linalg.solve(plant.mass_matrix(q), tau[..., None])[..., 0])


@pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")
def test_the_bench_section_runs_on_tiny_sizes(capsys: pytest.CaptureFixture[str]) -> None:
    from puma_pin import cli
    from puma_pin.cli.bench import lane_operations

    argv = ["bench", "--only", "lanes", "--arms", "3", "--steps", "10", "--repeat", "1"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    titles = [line[3:] for line in out.splitlines() if line.startswith("## ")]
    assert titles == [
        "The explicit model in SIMD lanes (issue 27), per state / per arm-step, 1 thread",
        "Issue 27's targets",
    ]
    rows = (
        "inverse dynamics, lanes, fast, N = 30",
        "forward dynamics, lanes, exact, N = 30",
        "open-loop rollout, 3 arms x 10 steps, per arm-step, engine with lanes",
    )
    for what in rows:
        assert f"| {what} |" in out
    ops = lane_operations()  # the fraction of peak is the instrumented count's
    assert ops["forward"] != ops["inverse"]
    for what in ("inverse", "forward"):
        assert f"| {ops[what]} operations: " in out


# --- The rollout in SIMD lanes (issue 27): the lane hold, each integrator's own source over the ---
# lanes' (6, N) arrays compiled, equals the Python hold on the same lanes and the compiled per-arm
# hold (the scalar path) bit for bit; the engine picks it up; its bookkeeping (the error metrics,
# the batch's time series) gives the numbers it gave before.


pytestmark = pytest.mark.skipif(not compiled.enabled(), reason="the lanes need numba")

DT = 0.001
N = LANES_FROM + 5
FRICTION = ("none", "symmetric", "asymmetric")


@contextlib.contextmanager
def _lanes_off() -> Iterator[None]:
    old = os.environ.get(lanes.ENVIRONMENT_VARIABLE)
    os.environ[lanes.ENVIRONMENT_VARIABLE] = "0"
    try:
        yield
    finally:
        if old is None:
            del os.environ[lanes.ENVIRONMENT_VARIABLE]
        else:
            os.environ[lanes.ENVIRONMENT_VARIABLE] = old


def _kernels(friction: str, arms: int = N) -> list[CompiledExplicitKernel]:
    """``arms`` compiled one-arm kernels, each its own payload (and friction)."""
    out = []
    for i in range(arms):
        p = AKB86.with_payload(0.11 * i)
        c = ExplicitConstants.from_parameters(p)
        kw: dict[str, Any] = {}
        if friction != "none":
            im = p.motor_inertias
            kw = {"viscous": (0.1 + 0.01 * i) * im, "coulomb": 0.05 * im}
        if friction == "asymmetric":
            kw["coulomb_neg"] = (0.07 + 0.002 * i) * p.motor_inertias
        out.append(ExplicitDynamics(c, compiled=True, **kw).unchecked)
    return out


@functools.cache
def _plants(friction: str, fast: bool = False) -> tuple[Arms, Arms]:
    """(the arms in lanes, the same arms on the compiled rows and the per-arm hold)."""
    kernels = _kernels(friction)
    lane = Arms(kernels)
    assert isinstance(lane._merged, lanes.LaneKernel)
    if fast:
        lane._merged = lanes.LaneKernel.of(lane._merged, fast=True)
    with _lanes_off():
        rows = Arms(kernels)
    assert type(rows._merged) is CompiledExplicitKernel
    return lane, rows


def _outputs(hold: Hold) -> list[np.ndarray]:
    return [*hold.rec, *hold.end]


def _state(seed: int, arms: int = N) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (arms, 6)),
        rng.uniform(-2, 2, (arms, 6)),
        rng.uniform(-30, 30, (arms, 6)),
    )


@settings(max_examples=30, deadline=None)
@given(
    q=angles,
    qd=velocities,
    tau=vec(50.0),
    lane=st.integers(0, N - 1),
    integrator=st.sampled_from(sorted(INTEGRATORS)),
    friction=st.sampled_from(FRICTION),
)
def test_the_lane_hold_equals_the_scalar_holds_bit_for_bit_on_hypothesis_states(
    q: np.ndarray, qd: np.ndarray, tau: np.ndarray, lane: int, integrator: str, friction: str
) -> None:
    # the drawn state in one lane of a batch of others (each arm its own constants)
    lanes_plant, rows_plant = _plants(friction)
    x, v, u = _state(lane)
    x[lane], v[lane], u[lane] = q, qd, tau
    got = holder(lanes_plant, integrator, DT, 4)
    per_arm = holder(rows_plant, integrator, DT, 4)  # the compiled per-arm hold
    python = Hold(N, 4, 6, _python_hold(INTEGRATORS[integrator], lanes_plant.forward_dynamics, DT))
    assert got(x, v, u, 4) == per_arm(x, v, u, 4) == python(x, v, u, 4) == (4, None)
    for a, b, c in zip(_outputs(got), _outputs(per_arm), _outputs(python), strict=True):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)


@pytest.mark.parametrize("fast", [False, True])
@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_the_lane_hold_writes_where_asked_and_reuses_its_buffers(
    integrator: str, fast: bool
) -> None:
    plant, _ = _plants("symmetric", fast)
    x, v, u = _state(3)
    hold = holder(plant, integrator, DT, 5)
    python = Hold(N, 5, 6, _python_hold(INTEGRATORS[integrator], plant.forward_dynamics, DT))
    out, want = np.zeros((4, N, 12, 6)), np.zeros((4, N, 12, 6))
    assert hold(x, v, u, 5, out, 3) == python(x, v, u, 5, want, 3) == (5, None)
    np.testing.assert_array_equal(out, want)  # columns 3..7, nothing else
    assert not out[:, :, :3].any() and not out[:, :, 8:].any()
    np.testing.assert_array_equal(hold.end, python.end)
    assert not np.allclose(out[0, 0, 7], out[0, 1, 7])  # the arms differ: rows not mixed up
    np.testing.assert_array_equal(x, _state(3)[0])  # the input state is not changed
    assert hold(x, v, u, 2) == (2, None)  # a shorter call into the hold's own buffer
    np.testing.assert_array_equal(hold.end, want[:2, :, 5])


def test_a_failing_step_in_lanes_stops_every_arm_at_its_state_and_names_the_error() -> None:
    kernels = _kernels("none")
    bad = ExplicitConstants.from_parameters(AKB86).replace(Im1=-50.0, I1=-50.0)
    kernels[N // 2] = ExplicitDynamics(bad, compiled=True).unchecked
    plant = Arms(kernels)
    assert isinstance(plant._merged, lanes.LaneKernel)
    x, v, u = _state(5)
    hold = holder(plant, "rk4", DT, 4)
    done, error = hold(x, v, u, 4)
    assert done == 0 and isinstance(error, SingularMassMatrix) and f"row {N // 2}" in str(error)
    np.testing.assert_array_equal(hold.end[0], x)
    np.testing.assert_array_equal(hold.end[1], v)
    np.testing.assert_array_equal(hold.rec[0][:, 0], x)


@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_the_lane_step_is_the_integrators_source_on_the_lanes_model(integrator: str) -> None:
    tree = ast.parse(compiled_source(integrator, _LANE_MODEL))
    fn = tree.body[0]
    assert isinstance(fn, ast.FunctionDef) and fn.name == "step"
    assert [a.arg for a in fn.args.args] == ["q", "qd", "tau", "dt", *_LANE_MODEL]
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    accel = [c for c in calls if isinstance(c.func, ast.Name) and c.func.id == "accel"]
    source = ast.parse(compiled_source(integrator))  # the scalar hold's: the same calls
    assert len(accel) == sum(
        isinstance(n, ast.Call) and getattr(n.func, "id", "") == "accel" for n in ast.walk(source)
    )
    assert all([ast.unparse(a) for a in c.args[3:]] == list(_LANE_MODEL) for c in accel)
    module = _lane_hold(integrator, True)
    assert hasattr(module, "hold") and hasattr(module, "step")


def test_the_engine_steps_lane_plants_with_the_lane_hold() -> None:
    plant, rows = _plants("none")
    assert "_lane_holder" in holder(plant, "euler", DT, 5)._run.__qualname__
    assert "_lane_holder" not in holder(rows, "euler", DT, 5)._run.__qualname__
    few = Arms(_kernels("none", LANES_FROM - 1))
    assert not isinstance(few._merged, lanes.LaneKernel)
    assert "_lane_holder" not in holder(few, "euler", DT, 5)._run.__qualname__


@pytest.mark.parametrize("integrator", ["thesis", "rk4"])
def test_a_closed_loop_run_in_lanes_equals_the_compiled_rows_bit_for_bit(integrator: str) -> None:
    s = SimulationSettings(duration=0.05, integrator=integrator)
    path = thesis_path()
    model = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(0.1), compiled=True)
    traces = []
    for plant in _plants("asymmetric"):
        law = as_array_controller([make_controller("computed-torque", model)] * N)
        grid = _grid(path, s, law.period, 6)
        traces.append(_engine_run(plant, law, grid, s, None, None, True, None))
    a, b = traces
    assert np.all(a.status == 0)
    for name in ("q", "qd", "qdd", "tau", "max_e", "sq_e", "q_end", "qd_end"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@settings(max_examples=25, deadline=None)
@given(
    arms=st.integers(1, 150),
    steps=st.integers(1, 40),
    seed=st.integers(0, 2**31),
    stopped=st.floats(0.0, 1.0),
)
def test_the_error_metrics_equal_one_arm_at_a_time_bit_for_bit(
    arms: int, steps: int, seed: int, stopped: float
) -> None:
    rng = np.random.default_rng(seed)
    q_d, out_q = rng.normal(size=(steps, 6)), rng.normal(size=(arms, steps, 6)) * 10.0
    out_q[rng.uniform(size=(arms, steps, 6)) < 0.01] = np.nan
    samples = np.where(rng.uniform(size=arms) < stopped, rng.integers(0, steps, arms), steps)
    got = np.zeros((arms, 6)), np.zeros((arms, 6))
    engine._metrics(q_d, out_q, samples, *got)
    want = np.zeros((arms, 6)), np.zeros((arms, 6))
    for i in range(arms):  # the engine's former loop
        e = q_d[: samples[i]] - out_q[i, : samples[i]]
        if len(e):
            want[0][i], want[1][i] = np.max(np.abs(e), axis=0), np.sum(e * e, axis=0)
    for x, y in zip(got, want, strict=True):
        np.testing.assert_array_equal(x, y)


def test_one_chunk_hands_over_its_time_series_as_more_chunks_copy_them() -> None:
    plant = ExplicitDynamics(
        np.array([ExplicitConstants.from_parameters(AKB86).scaled(b).vector
                  for b in np.linspace(-0.05, 0.05, N)]),
        compiled=True,
    )  # fmt: skip
    model = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(0.1), compiled=True)
    s = SimulationSettings(duration=0.03)
    ctrl = [make_controller("pd", model)]
    one = simulate_batch(plant, ctrl, thesis_path(), s, keep="trajectories")
    more = simulate_batch(plant, ctrl, thesis_path(), s, keep="trajectories", chunk=7)
    assert one.q is not None and one.tau is not None and more.q is not None
    for name in ("q", "qd", "qdd", "tau", "max_abs_e", "rms_e", "q_end"):
        np.testing.assert_array_equal(getattr(one, name), getattr(more, name), err_msg=name)
    assert one.q.shape == (N, len(one.t), 6)


def test_arms_sharing_a_kernel_read_its_parameters_once_and_keep_their_order() -> None:
    a, b = _kernels("symmetric", 2)
    plant = Arms([a, b, a, a, b])
    assert plant._merged is not None
    table = plant.parameters()
    for i, k in enumerate((a, b, a, a, b)):
        np.testing.assert_array_equal(table[i], k.parameter_table()[0])


# -- ExplicitDynamics' public batch methods on lanes ---------------------------------------------
BATCHES = (
    ("inverse_dynamics_batch", 3),
    ("bias_torques_batch", 2),
    ("mass_matrix_batch", 1),
    ("gravity_batch", 1),
    ("forward_dynamics_batch", 3),
)


def _models(friction: str, arms: int | None) -> tuple[ExplicitDynamics, ExplicitDynamics]:
    """(NumPy, compiled) explicit models: one arm's constants, or ``arms`` arms' own."""
    base = ExplicitConstants.from_parameters(AKB86)
    constants: Any = (
        base
        if arms is None
        else np.array([base.scaled(b).vector for b in np.linspace(-0.1, 0.1, arms)])
    )
    im = AKB86.motor_inertias
    kw: dict[str, Any] = {}
    if friction != "none":
        kw = {"viscous": 0.1 * im, "coulomb": 0.05 * im}
    if friction == "asymmetric":
        kw["coulomb_neg"] = 0.07 * im
    return (ExplicitDynamics(constants, compiled=False, **kw),
            ExplicitDynamics(constants, compiled=True, **kw))  # fmt: skip


@settings(max_examples=30, deadline=None)
@given(
    q=angles,
    qd=velocities,
    x=vec(10.0),
    rows=st.integers(explicit.LANES_FROM, 40),
    per_arm=st.booleans(),
    friction=st.sampled_from(FRICTION),
)
def test_the_public_batches_in_lanes_equal_the_numpy_path_bit_for_bit(
    q: np.ndarray, qd: np.ndarray, x: np.ndarray, rows: int, per_arm: bool, friction: str
) -> None:
    slow, fast = _models(friction, rows if per_arm else None)
    a, b, c = _state(rows, rows)
    a[-1], b[-1], c[-1] = q, qd, x
    for name, count in BATCHES:
        args = (a, b, c)[:count]
        np.testing.assert_array_equal(getattr(fast, name)(*args), getattr(slow, name)(*args))
    view = fast.unchecked._lane_view  # type: ignore[attr-defined]
    assert isinstance(view, lanes.LaneKernel) and not view.fast


def test_the_public_batches_take_the_lanes_from_the_threshold(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _, dyn = _models("symmetric", None)
    kernel = dyn.unchecked
    assert isinstance(kernel, CompiledExplicitKernel)
    q, qd, tau = _state(8, explicit.LANES_FROM)
    dyn.forward_dynamics_batch(q[:1], qd[:1], tau[:1])
    assert kernel._lane_view is None  # one row: the compiled rows
    dyn.forward_dynamics_batch(q, qd, tau)
    view = kernel._lane_view
    assert isinstance(view, lanes.LaneKernel)
    dyn.inverse_dynamics_batch(q, qd, tau)
    assert kernel._lane_view is view  # made once
    monkeypatch.setenv(lanes.ENVIRONMENT_VARIABLE, "fast")
    slow, _ = _models("symmetric", None)
    want = slow.forward_dynamics_batch(q, qd, tau)
    got = dyn.forward_dynamics_batch(q, qd, tau)
    assert kernel._lane_view.fast
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    monkeypatch.setenv(lanes.ENVIRONMENT_VARIABLE, "0")
    kernel._lane_view = None
    np.testing.assert_array_equal(dyn.forward_dynamics_batch(q, qd, tau), want)
    assert kernel._lane_view is None  # lanes off: the rows


def test_parameters_set_in_place_reach_the_public_batches_in_lanes() -> None:
    n = 12
    slow, fast = _models("symmetric", n)
    q, qd, qdd = _state(9, n)
    fast.inverse_dynamics_batch(q, qd, qdd)
    assert fast.unchecked._lane_view is not None  # type: ignore[attr-defined]
    index = [ExplicitDynamics.parameter_names.index(p) for p in ("Im2", "I5", "viscous3")]
    table = fast.unchecked.parameter_table()  # type: ignore[attr-defined]
    values = np.random.default_rng(2).uniform(0.5, 2.0, (n, 3)) * table[:, index]
    for m in (slow, fast):
        m.unchecked.set_parameters(index, values)
    for name, count in BATCHES:
        args = (q, qd, qdd)[:count]
        np.testing.assert_array_equal(getattr(fast, name)(*args), getattr(slow, name)(*args))
    bad = np.array([BASE_BAD] * n)
    for m in (slow, fast):
        m.unchecked.set_parameters(list(range(33)), bad)
    for m in (slow, fast):
        with pytest.raises(SingularMassMatrix, match="row 0"):
            m.forward_dynamics_batch(q, qd, qdd)


BASE_BAD = ExplicitConstants.from_parameters(AKB86).replace(Im1=-50.0, I1=-50.0).vector


def test_fast_lanes_on_request_step_the_plant_within_1e_12(monkeypatch: pytest.MonkeyPatch) -> None:
    """``PUMA_PIN_LANES=fast``: the engine's plant on the fast lanes and their hold; a few open-
    loop steps (no controller to amplify round-off) within 1e-12 of the exact lanes'."""
    exact, _ = _plants("symmetric")
    monkeypatch.setenv(lanes.ENVIRONMENT_VARIABLE, "fast")
    fast = Arms(_kernels("symmetric"))
    assert isinstance(fast._merged, lanes.LaneKernel) and fast._merged.fast
    x, v, u = _state(11)
    a, b = holder(exact, "rk4", DT, 5), holder(fast, "rk4", DT, 5)
    assert a(x, v, u, 5) == b(x, v, u, 5) == (5, None)
    for got, want in zip(_outputs(b), _outputs(a), strict=True):
        scale = np.abs(want).max(axis=(-1, -2) if want.ndim == 3 else -1, keepdims=True)
        assert np.all(np.abs(got - want) <= 1e-12 * np.maximum(scale, 1.0))
    assert not np.array_equal(b.rec[2], a.rec[2])  # other arithmetic: not the exact numbers
