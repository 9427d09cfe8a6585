"""The explicit model in SIMD lanes (numba) against the NumPy path, and the engine's pick-up."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics
from puma_pin.dynamics import arms as arms_module
from puma_pin.dynamics import compiled, lanes
from puma_pin.dynamics.arms import LANES_FROM, Arms
from puma_pin.dynamics.explicit import CompiledExplicitKernel
from puma_pin.dynamics.interface import SingularMassMatrix
from strategies import accelerations, angles, velocities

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
