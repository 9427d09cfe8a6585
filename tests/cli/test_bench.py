"""``puma-pin bench``'s comparisons with other engines and issue 20's targets.

The sections run on tiny sizes and print their rows (nothing is timed against a bound: the
numbers are the machine's); what they compare is checked to compute the same dynamics on the
very states and torques the bench times, since a benchmark of other dynamics is worthless.

``puma-pin bench`` without timing anything: the tables' arithmetic on given times, the timer
helpers on a scripted clock, and which sections, sizes and repeats a run asks for.
"""

from __future__ import annotations

import argparse
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from puma_pin import cli
from puma_pin.cli import bench
from puma_pin.cli.arguments import count
from puma_pin.cli.bench import (
    LEAD,
    HeldTorques,
    dynamics_calls,
    engine_inputs,
    rollout_calls,
    rollout_inputs,
)
from puma_pin.control import registry
from puma_pin.control.base import Gains, Reference, Sensed
from puma_pin.dynamics import compiled
from puma_pin.sim import simulate as sim

REL = 1e-9
"""Largest difference between two engines' results, relative to the largest magnitude."""


def close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.abs(a - b).max() <= REL * np.abs(b).max())


def tables(out: str) -> dict[str, list[list[str]]]:
    """The printed Markdown tables by their ``##`` title: rows of cells (header row dropped)."""
    found: dict[str, list[list[str]]] = {}
    for block in out.split("\n## ")[1:]:
        title, *lines = block.splitlines()
        cells = [ln.strip("|").split(" | ") for ln in lines if ln.startswith("| ")]
        found[title] = [[c.strip() for c in row] for row in cells[1:]]
    return found


def number(cell: str) -> float:
    return float(re.fullmatch(r"([-+0-9.e]+)x?", cell).group(1))  # type: ignore[union-attr]


def test_the_engine_and_target_sections_run_on_tiny_sizes(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["bench", "--only", "engines,targets", "--arms", "3", "--steps", "10", "--repeat", "1"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert f"mujoco {mujoco.__version__}" in out  # the machine line names the versions
    found = tables(out)
    engines = "The engines a user would pick instead (the shipped MJCF, 1 ms steps)"
    assert list(found) == [engines, "Issue 20's targets"]  # only the sections asked for

    paths = (["compiled"] if compiled.enabled() else []) + ["NumPy"]
    expected = [
        (f"{what} dynamics, explicit {p} batch, N = 3", other)
        for what, others in (
            ("forward", ("pin.abaInParallel, 1 thread", "mj_forward loop")),
            ("inverse", ("pin.rneaInParallel, 1 thread", "mj_inverse loop")),
        )
        for p in paths
        for other in others
    ] + [
        (
            f"open-loop rollout, engine {p}, 3 arms x 10 steps, per arm-step",
            "mujoco.rollout, 1 thread",
        )
        for p in paths
    ]
    rows = found[engines]
    assert [(r[0], r[2]) for r in rows] == expected
    for what, t, _, t_ref, speed_up, target, met in rows:
        assert number(t) > 0 and number(t_ref) > 0
        ratio = number(t_ref) / number(t)
        assert number(speed_up) == pytest.approx(ratio, rel=0.01)
        if "compiled" in what:  # the leads kept
            assert target == f">= {LEAD:g}x" and met == ("yes" if ratio >= LEAD else "**no**")
        else:
            assert target == met == ""

    targets = found["Issue 20's targets"]
    names = [r[0] for r in targets]
    batch = [f"simulate_batch, 3 arms, {c}, numpy: real time per arm"
             for c in ("mrac", "str", "lpac", "slotine-li", "pid")]  # fmt: skip
    if compiled.enabled():
        assert names[0] == "simulate, explicit plant + model, compiled: real-time factor"
        assert names[3] == "simulate_batch, 3 arms, Craig adaptive, compiled: real time per arm"
    assert "simulate, explicit plant + model, NumPy: real-time factor" in names
    assert "simulate, Pinocchio plant and model / bare raw-Pinocchio loop" in names
    assert names[-5:] == batch and len(names) == (9 if compiled.enabled() else 7)
    for what, measured, source, wanted, met in targets:
        value, goal = number(measured), number(wanted.split()[-1])
        assert value > 0 and re.search(r"\d", source)
        ok = value <= goal if wanted.startswith("<=") else value >= goal
        assert met == ("yes" if ok else "**no**"), what


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["--only", "engines,nope"], "--only"),
        (["--only", "engines,engines"], "--only"),
        (["--only", ""], "--only"),
        (["--arms", "0"], "--arms"),
        (["--steps", "100001"], "--steps"),
        (["--steps", "9"], "--steps"),  # a run needs two 5 ms updates
        (["--arms", "100000", "--steps", "100"], "--arms"),
    ],
)
def test_bad_sections_and_sizes_are_refused_by_name(
    argv: list[str], option: str, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        status = cli.main(["bench", *argv])
    except SystemExit as exc:  # argparse's own refusals
        status = int(exc.code or 0)
    out, err = capsys.readouterr()
    assert status == 2 and out == ""
    assert len(err.splitlines()) == 1 and option in err and "error" in err


def test_every_engine_timed_computes_the_same_dynamics() -> None:
    q, qd, qdd, tau = engine_inputs(1000)  # the states the bench times
    assert close(tau, tau) and np.abs(tau).max() > 10.0  # torques that move the arm
    for inverse, x, want in ((False, tau, qdd), (True, qdd, tau)):
        calls = dynamics_calls(q, qd, x, inverse)
        expected = {"explicit NumPy batch", "pin.rneaInParallel, 1 thread" if inverse
                    else "pin.abaInParallel, 1 thread",
                    "mj_inverse loop" if inverse else "mj_forward loop"}  # fmt: skip
        assert expected <= set(calls)
        assert ("explicit compiled batch" in calls) == compiled.enabled()
        for name, fn in calls.items():
            got = fn()
            assert got.shape == (1000, 6), name
            assert close(got, want), (name, float(np.abs(got - want).max()))


def test_the_rollouts_timed_agree_with_mujoco_to_1e_9() -> None:
    arms, steps = 20, 500
    _, _, table = rollout_inputs(arms, steps)
    # the first arms of the bench's own 1000-arm rollout: the inputs timed
    np.testing.assert_array_equal(table, rollout_inputs(1000, steps)[2][:arms])
    calls = rollout_calls(arms, steps)
    assert "mujoco.rollout, 1 thread" in calls and "engine NumPy" in calls
    assert ("engine compiled" in calls) == compiled.enabled()
    q_mj, qd_mj = calls["mujoco.rollout, 1 thread"]()
    assert q_mj.shape == qd_mj.shape == (arms, steps, 6)
    q0 = rollout_inputs(1, 1)[0]
    assert np.abs(q_mj[:, -1] - q0).max() > 0.1  # the arms moved
    assert np.abs(q_mj[0, -1] - q_mj[1, -1]).max() > 1e-3  # each its own way
    for name, fn in calls.items():
        q, qd = fn()
        assert close(q, q_mj) and close(qd, qd_mj), name


def test_held_torques_replays_its_table_row_by_row() -> None:
    table = np.arange(18.0).reshape(3, 6)
    c = HeldTorques(table)
    sensed = Sensed(np.zeros(6), np.zeros(6), np.zeros(6))
    ref = Reference(np.ones(6), np.ones(6), np.ones(6))
    got = [c.update(0.0, sensed, ref) for _ in range(3)]
    np.testing.assert_array_equal(got, table)
    c.begin_trial()  # the step count is transient: a new trial replays from the start
    np.testing.assert_array_equal(c.update(0.0, sensed, ref), table[0])
    both = HeldTorques.stack([HeldTorques(table), HeldTorques(-table)])
    rows = Sensed(*(np.zeros((2, 6)),) * 3)
    np.testing.assert_array_equal(both.step(rows, Reference(*(np.ones((2, 6)),) * 3)),
                                  [table[0], -table[0]])  # fmt: skip


def test_the_mujoco_model_is_the_shipped_one_at_1_ms_without_limits() -> None:
    from puma_pin.cli.bench import mujoco_model
    from puma_pin.model.mjcf import mjcf_path

    m = mujoco_model()
    shipped = mujoco.MjModel.from_xml_path(str(mjcf_path()))
    assert m.opt.timestep == 0.001 and shipped.opt.timestep != 0.001
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER  # the engine's "euler"
    np.testing.assert_array_equal(m.body_mass, shipped.body_mass)
    np.testing.assert_array_equal(m.dof_armature, shipped.dof_armature)


# --- ``puma-pin bench`` without timing anything: the tables' arithmetic on given times, the timer
# helpers on a scripted clock, and which sections, sizes and repeats a run asks for.


def _rows(text: str) -> list[list[str]]:
    lines = [ln for ln in text.splitlines() if ln.startswith("| ")]
    return [[c.strip() for c in ln.strip("|").split(" | ")] for ln in lines[1:]]


def test_table_cells_are_the_times_scaled_and_their_ratio() -> None:
    rows: list[bench.Row] = [("a", 2e-6, "ref a", 5e-6), ("b", 4e-3, "ref b", 1e-3)]
    text = bench._table("Title", rows)
    assert text.startswith("## Title\n\n") and text.endswith("\n")
    assert _rows(text) == [
        ["a", "2.000", "ref a", "5.000", "2.5x"],
        ["b", "4000.000", "ref b", "1000.000", "0.25x"],
    ]
    assert _rows(bench._table("T", rows, "ms"))[1] == ["b", "4.000", "ref b", "1.000", "0.25x"]
    assert _rows(bench._table("T", rows, "s"))[0][1] == "0.000"
    assert "[ms]" in bench._table("T", rows, "ms")


def test_a_lead_row_states_its_target_and_whether_it_is_met() -> None:
    rows: list[bench.Lead] = [
        ("fast", 1e-6, "other", 3e-6, 2.0),
        ("slow", 1e-6, "other", 1.5e-6, 2.0),
        ("exact", 1e-6, "other", 2e-6, 2.0),
        ("free", 1e-6, "other", 1e-7, 0.0),
    ]
    got = _rows(bench._table("Leads", rows))
    assert got == [
        ["fast", "1.000", "other", "3.000", "3x", ">= 2x", "yes"],
        ["slow", "1.000", "other", "1.500", "1.5x", ">= 2x", "**no**"],
        ["exact", "1.000", "other", "2.000", "2x", ">= 2x", "yes"],
        ["free", "1.000", "other", "0.100", "0.1x", "", ""],
    ]
    header = bench._table("Leads", rows).splitlines()[2]
    assert "target" in header and "met" in header
    assert "target" not in bench._table("T", [("a", 1.0, "b", 1.0)])


def test_targets_table() -> None:
    rows: list[bench.Target] = [
        ("x", "2x", "from", ">= 1x", True),
        ("y", "1x", "f", "<= 0x", False),
    ]
    text = bench._targets(rows)
    assert text.startswith("## Issue 20's targets\n\n")
    assert _rows(text) == [["x", "2x", "from", ">= 1x", "yes"], ["y", "1x", "f", "<= 0x", "**no**"]]


class Clock:
    """``timeit`` scripted: each call takes the next of ``times`` (s, for all its ``number``)."""

    def __init__(self, times: list[float]) -> None:
        self.times = list(times)
        self.calls: list[tuple[str, int]] = []

    def timeit(self, fn: Callable[[], Any], number: int) -> float:
        self.calls.append((getattr(fn, "__name__", "?"), number))
        return self.times.pop(0)

    def repeat(self, fn: Callable[[], Any], number: int, repeat: int) -> list[float]:
        return [self.timeit(fn, number) for _ in range(repeat)]


def _named(name: str) -> Callable[[], None]:
    def fn() -> None:
        return None

    fn.__name__ = name
    return fn


def test_best_is_the_fastest_repeat_per_call(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = Clock([0.9, 0.3, 0.6])
    monkeypatch.setattr(bench, "timeit", clock)
    assert bench.best(_named("f"), 3, 3) == pytest.approx(0.1)
    assert clock.calls == [("f", 3)] * 3


def test_side_by_side_takes_turns_and_stops_at_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = {"a": _named("a"), "b": _named("b")}
    clock = Clock([4.0, 2.0, 1.0, 6.0, 3.0, 3.0])
    monkeypatch.setattr(bench, "timeit", clock)
    got = bench.side_by_side(calls, 2, 5, budget=9.0)  # rounds of 6 s then 7 s: stops after two
    assert got == {"a": 0.5, "b": 1.0}
    assert clock.calls == [("a", 2), ("b", 2)] * 2 and clock.times == [3.0, 3.0]
    clock = Clock([1.0, 1.0])
    monkeypatch.setattr(bench, "timeit", clock)
    assert bench.side_by_side(calls, 1, 1, budget=100.0) == {"a": 1.0, "b": 1.0}
    clock = Clock([2.0, 1.0, 3.0])
    monkeypatch.setattr(bench, "timeit", clock)
    assert bench.best_within(_named("c"), 5, budget=3.0) == 1.0  # 2 s, then 3 s: stop
    assert clock.times == [3.0]
    clock = Clock([1.0, 2.0])
    monkeypatch.setattr(bench, "timeit", clock)
    assert bench.side_by_side({"d": _named("d")}, 1, 5, budget=1.0) == {"d": 1.0}  # at budget


@pytest.fixture
def sections(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, tuple[Any, ...]]]:
    """Every section's rows replaced by one row that records the call."""
    seen: list[tuple[str, tuple[Any, ...]]] = []

    def fake(name: str, lead: bool = False) -> Callable[..., list[Any]]:
        def rows(*args: Any) -> list[Any]:
            seen.append((name, args))
            return [(name, 1e-3, "ref", 2e-3, *((0.0,) if lead else ()))]

        return rows

    for name in ("explicit_rows", "recursive_rows", "closed_loop_rows", "batch_rows"):
        monkeypatch.setattr(bench, name, fake(name))
    monkeypatch.setattr(bench, "engine_rows", fake("engine_rows", lead=True))
    monkeypatch.setattr(
        bench,
        "target_rows",
        lambda *a: seen.append(("target_rows", a)) or [("t", "m", "f", "g", True)],
    )
    monkeypatch.setattr(
        bench,
        "lane_rows",
        lambda *a: (
            seen.append(("lane_rows", a))
            or ([("lane", 1e-6, "ref", 2e-6, 0.0)], [("t", "m", "f", "g", True)])
        ),
    )
    monkeypatch.setattr(bench, "machine", lambda: "a test machine")
    return seen


def test_a_run_asks_each_section_for_its_sizes_and_repeats(
    sections: list[tuple[str, tuple[Any, ...]]], capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["bench"]) == 0
    assert sections == [
        ("explicit_rows", (5,)),
        ("recursive_rows", (5,)),
        ("closed_loop_rows", (5,)),
        ("batch_rows", ((10, 100, 1000, 10000), 1000, 5)),
        ("engine_rows", (5, 1000, 500)),
        ("target_rows", (5, 1000, 500)),
        ("lane_rows", (5, 10000, 1000, 500)),
    ]
    out = capsys.readouterr().out
    assert out.startswith("# puma-pin bench\n\nMachine: a test machine\n\n")
    titles = re.findall(r"^## (.*)$", out, re.M)
    assert titles == [
        "Inverse dynamics per state",
        "Recursive algorithms per call",
        "Closed loop, one 0.5 s run",
        "Batched against sequential simulation",
        "The engines a user would pick instead (the shipped MJCF, 1 ms steps)",
        "Issue 20's targets",
        "The explicit model in SIMD lanes (issue 27), per state / per arm-step, 1 thread",
        "Issue 27's targets",
    ]
    assert "| closed_loop_rows | 1.000 |" in out  # in ms
    assert "| batch_rows | 0.001 |" in out  # in s
    assert "| explicit_rows | 1000.000 |" in out  # in us
    sections.clear()
    assert cli.main(["bench", "--quick", "--only", "batch,targets"]) == 0
    assert sections == [("batch_rows", ((10, 100), 1000, 2)), ("target_rows", (2, 100, 100))]
    sections.clear()
    argv = ["bench", "--repeat", "3", "--only", "engines", "--arms", "7", "--steps", "20"]
    assert cli.main(argv) == 0
    assert sections == [("engine_rows", (3, 7, 20))]
    capsys.readouterr()


def test_the_largest_run_is_accepted_and_one_step_more_refused(
    sections: list[tuple[str, tuple[Any, ...]]], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["bench", "--only", "targets", "--arms", "50000", "--steps", "100"]
    assert cli.main(argv) == 0 and sections == [("target_rows", (5, 50000, 100))]
    assert cli.main(["bench", "--only", "targets", "--arms", "50000", "--steps", "101"]) == 2
    err = capsys.readouterr().err
    assert "--arms: --arms x --steps must be <= 5000000, got 5050000" in err


def test_section_and_range_parsers() -> None:
    assert bench._sections("batch, engines") == ("batch", "engines")
    parse = count(10, 20)
    assert parse("10") == 10 and parse("20") == 20 and parse.__name__ == "integer >= 10 and <= 20"
    for text in ("9", "21", "x"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            parse(text)
        assert str(exc.value) == f"expected an integer >= 10 and <= 20, got {text!r}"


C = 0.6
"""The scripted clock's time of every ``timeit`` call (s, for all its ``number`` calls)."""


class Constant:
    """``timeit`` taking :data:`C` per call; records ``number``. With ``run``, each timed
    function is called once (the first time it is timed), so what it would time must work."""

    def __init__(self, run: bool = False) -> None:
        self.numbers: list[int] = []
        self.run, self.seen = run, []  # kept alive: a freed function's id can come back
        self.outputs: list[Any] = []  # what each timed function returned, in order

    def timeit(self, fn: Callable[[], Any], number: int) -> float:
        self.numbers.append(number)
        if self.run and not any(fn is f for f in self.seen):
            self.seen.append(fn)
            self.outputs.append(fn())
        return C

    def repeat(self, fn: Callable[[], Any], number: int, repeat: int) -> list[float]:
        return [self.timeit(fn, number) for _ in range(repeat)]


def _approx(rows: list[Any]) -> list[Any]:
    return [
        tuple(pytest.approx(x, rel=1e-12) if isinstance(x, float) else x for x in r) for r in rows
    ]


def test_dynamics_rows_divide_each_time_by_its_calls_and_states(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import pinocchio as pin

    from puma_pin.dynamics import compiled

    clock = Constant(run=True)
    monkeypatch.setattr(bench, "timeit", clock)
    rows = bench.explicit_rows(1, sizes=(10,))
    ref, loop = "pin.rnea loop, per state", C / 1000
    expected: list[Any] = []
    par = hasattr(pin, "rneaInParallel")
    if par:
        expected += [(f"pin.rneaInParallel, {th} thread(s), N = 1e3", C / 5 / 1000, ref, loop)
                     for th in (1, 2)]  # fmt: skip
    for label, number in [("NumPy", 200)] + ([("compiled", 2000)] if compiled.enabled() else []):
        expected.append((f"explicit {label}, single call (kernel)", C / number, ref, loop))
        expected.append((f"explicit {label}, batch N = 1e+01, per state", C / 3 / 10, ref, loop))
        if par:
            expected.append(
                (f"explicit {label}, batch N = 1e+01", C / 3 / 10, "rneaInParallel 2 thr", C / 5000)
            )
    assert rows == _approx(expected)
    # what is timed computes the dynamics: every call against pin.rnea on the same states
    from puma_pin.dynamics.pinocchio_backend import PinocchioDynamics

    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = bench.states(1000)
    ref = np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(1000)])
    outs = clock.outputs
    np.testing.assert_allclose(np.array(outs.pop(0)), ref)
    for _ in range(2 if par else 0):
        np.testing.assert_allclose(np.asarray(outs.pop(0)).T, ref)
    ref10 = np.array([pin.rnea(model, data, *(x[i] for x in bench.states(10))) for i in range(10)])
    while outs:
        np.testing.assert_allclose(outs.pop(0), ref[0], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(outs.pop(0), ref10, rtol=1e-9, atol=1e-9)


def test_recursive_rows_set_each_algorithm_against_its_pinocchio_call(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    clock = Constant(run=True)
    monkeypatch.setattr(bench, "timeit", clock)
    assert bench.recursive_rows(2) == _approx(
        [
            ("Newton-Euler inverse dynamics", C / 100, "pin.rnea", C / 2000),
            ("Walker-Orin 1 mass matrix", C / 30, "pin.crba", C / 2000),
            ("Walker-Orin 3 mass matrix", C / 30, "pin.crba", C / 2000),
            ("forward dynamics, Walker-Orin 3 + Cholesky", C / 30, "pin.aba", C / 2000),
        ]
    )
    # what is timed computes the dynamics of one state: rnea, crba, aba, then each algorithm
    qdd = bench.states(1)[2][0]
    tau, crba, aba, ne, wo1, wo3, forward = (np.array(x) for x in clock.outputs)
    upper = np.triu_indices(6)
    np.testing.assert_allclose(aba, qdd, rtol=1e-9)
    np.testing.assert_allclose(ne, tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(wo1[upper], crba[upper], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(wo3, wo1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(forward, qdd, rtol=1e-8, atol=1e-9)


def test_batch_rows_set_n_arms_against_n_sequential_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    from puma_pin.dynamics import compiled

    clock = Constant(run=True)
    monkeypatch.setattr(bench, "timeit", clock)
    rows = bench.batch_rows((2, 3), 2, 1)
    methods = (["compiled"] if compiled.enabled() else []) + ["numpy"]
    expected = []
    for n in (2, 3):
        for method in methods:
            if method == "numpy" and n > 2:
                continue
            what = f"simulate_batch {method}, N = {n} ({n * 0.5 / C:.0f}x real time per arm)"
            seq = "explicit compiled" if method == "compiled" else "explicit NumPy"
            expected.append((what, C, f"{n} x simulate, Pinocchio plant", n * C))
            expected.append((what, C, f"{n} x simulate, {seq} plant", n * C))
    assert rows == _approx(expected)
    models = 3 if compiled.enabled() else 2
    assert clock.numbers == [1] * (3 * (models - 1) + 5 + len(expected) // 2)  # best of 3, 5, 1


def test_closed_loop_rows_time_each_plant_model_and_integrator(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every call of the section simulates what its row names (a spy stands in for simulate)."""
    from puma_pin.sim import simulate as simulate_module

    ran: list[tuple[object, object, str]] = []

    def spy(plant: Any, ctrl: Any, path: Any, settings: Any) -> None:
        ran.append((plant, ctrl.model, settings.integrator))

    bare: list[tuple[object, object]] = []
    monkeypatch.setattr(simulate_module, "simulate", spy)
    monkeypatch.setattr(bench, "bare_loop", lambda plant, model, path: bare.append((plant, model)))
    monkeypatch.setattr(bench, "timeit", Constant())
    real = bench._plants_and_models()
    models = {k: real[k] for k in ("Pinocchio", "explicit NumPy")}
    monkeypatch.setattr(bench, "_plants_and_models", lambda: models)
    (P, p), (E, e) = models.values()
    rows = bench.closed_loop_rows(1)
    names = (
        ["bare loop"]
        + [f"simulate: {p} plant, {m} model" for p in models for m in models]
        + ["simulate: Pinocchio plant and model, euler", "simulate: Pinocchio plant and model, rk4"]
    )
    speed = f"{0.5 / C:.0f}x"
    assert rows == _approx(
        [
            (
                f"{n} ({speed}{' real time' if n == 'bare loop' else ''})",
                C,
                "bare raw-Pinocchio loop",
                C,
            )
            for n in names
        ]
    )
    expected = [(P, p, "thesis"), (P, e, "thesis"), (E, p, "thesis"), (E, e, "thesis"),
                (P, p, "euler"), (P, p, "rk4")]  # fmt: skip
    assert len(ran) == len(expected)
    assert all(
        a[0] is b[0] and a[1] is b[1] and a[2] == b[2] for a, b in zip(ran, expected, strict=True)
    )
    assert len(bare) == 1 and bare[0][0] is P.model and bare[0][1] is p.model


def test_the_bare_loop_computes_what_simulate_computes() -> None:
    """The floor the closed loop is timed against runs the same loop: Pinocchio plant, computed
    torque on the +10 % model every 5 ms, the thesis's integrator at 1 ms."""
    from puma_pin import ComputedTorque, Gains, thesis_path
    from puma_pin.sim.simulate import SimulationSettings, simulate

    plant, model = bench._plants_and_models()["Pinocchio"]
    path = thesis_path()
    ran = simulate(
        plant, ComputedTorque(model, Gains.thesis()), path, SimulationSettings(duration=0.05)
    )
    q, qd = bench.bare_loop(plant.model, model.model, path, 50)
    np.testing.assert_allclose(q, ran.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, ran.qd, rtol=0, atol=1e-12)
    assert np.abs(q[-1] - q[0]).max() > 1e-3  # it moved
    assert bench.bare_loop(plant.model, model.model, path)[0].shape == (501, 6)  # 0.5 s at 1 ms


# --- ``puma-pin bench``'s tables and machine line, from rows given here: the headers, the --------
# alignment, the speed-up and target cells, the ``--only`` refusal, and the CPU named as
# ``/proc/cpuinfo`` names it. Nothing is timed.


def test_table_headers_alignment_and_cells() -> None:
    text = bench._table("T", [("ours", 1e-6, "theirs", 3e-6)])
    assert text.splitlines() == [
        "## T",
        "",
        "| measured | time [us] | against | time [us] | speed-up |",
        "|---|---:|---|---:|---:|",
        "| ours | 1.000 | theirs | 3.000 | 3x |",
    ]


def test_table_with_targets_adds_the_target_and_met_columns() -> None:
    text = bench._table("T", [("a", 1e-3, "b", 2e-3, 1.5), ("c", 1e-3, "d", 1e-3, 1.5)], "ms")
    assert text.splitlines()[2:] == [
        "| measured | time [ms] | against | time [ms] | speed-up | target | met |",
        "|---|---:|---|---:|---:|---|---|",
        "| a | 1.000 | b | 2.000 | 2x | >= 1.5x | yes |",
        "| c | 1.000 | d | 1.000 | 1x | >= 1.5x | **no** |",
    ]


def test_targets_table_has_its_heading_and_one_row_per_target() -> None:
    text = bench._targets([("rtf", "50x", "2 ms", ">= 40x", True)])
    assert text.splitlines() == [
        "## Issue 20's targets",
        "",
        "| target | measured | from | wanted | met |",
        "|---|---:|---|---|---|",
        "| rtf | 50x | 2 ms | >= 40x | yes |",
    ]


def test_only_refuses_an_unknown_or_repeated_section() -> None:
    with pytest.raises(argparse.ArgumentTypeError) as bad:
        bench._sections("nope")
    assert str(bad.value) == (
        f"expected section names from {', '.join(bench.SECTIONS)}, comma-separated, each once; "
        "got 'nope'"
    )
    first = bench.SECTIONS[0]
    with pytest.raises(argparse.ArgumentTypeError):
        bench._sections(f"{first},{first}")


@pytest.mark.skipif(not Path("/proc/cpuinfo").exists(), reason="needs /proc/cpuinfo")
def test_machine_names_the_cpu_the_load_and_numba() -> None:
    with open("/proc/cpuinfo", encoding="utf-8") as f:
        cpu = next(line.partition(":")[2].strip() for line in f if line.startswith("model name"))
    line = bench.machine()
    assert line.startswith(f"{cpu}, {os.cpu_count()} cores (load ")
    load = line.split("(load ", 1)[1].split(")", 1)[0].split(", ")
    assert len(load) == 3 and all(float(x) >= 0.0 for x in load)
    if not compiled.enabled():  # a mutation run: PUMA_PIN_COMPILED=0
        assert "numba off," in line


# --- ``puma-pin bench``'s issue-20 targets on a fixed clock: ``target_rows`` runs its warm-up ----
# calls for real (a short path, two arms) and turns the times it is given into exactly these
# rows: each real-time factor, time and wanted figure from the time it measured; every run it
# times is as long as the rows say, and every controller has the thesis's gains. NumPy path
# (the compiled rows are checked where numba runs).


def test_target_rows_from_given_times(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled, "enabled", lambda: False)
    monkeypatch.setattr(bench, "best", lambda fn, number, repeat: 0.25)

    def pair(calls: dict[str, Any], number: int, repeat: int, budget: float = 3.0) -> Any:
        assert list(calls) == ["simulate", "bare"]
        return {"simulate": 0.25, "bare": 0.5}

    monkeypatch.setattr(bench, "side_by_side", pair)
    monkeypatch.setattr(bench, "best_within", lambda fn, repeat, budget=3.0: 0.5)
    durations: list[float] = []
    real_simulate, real_make = sim.simulate, registry.make_controller

    def spy(plant: Any, controller: Any, path: Any, settings: Any, *a: Any, **k: Any) -> Any:
        durations.append(settings.duration)
        return real_simulate(plant, controller, path, settings, *a, **k)

    gains: list[Any] = []

    def make(name: str, model: Any, g: Any = None, **k: Any) -> Any:
        gains.append(g)
        return real_make(name, model, g, **k)

    monkeypatch.setattr(sim, "simulate", spy)
    monkeypatch.setattr(registry, "make_controller", make)
    arms, steps = 2, 20
    seconds = steps * bench.DT
    rows = bench.target_rows(1, arms, steps)
    batch = [
        (f"simulate_batch, {arms} arms, {name}, numpy: real time per arm",
         f"{arms * seconds / 0.5:.3g}x", "0.500 s", ">= 200x", arms * seconds / 0.5 >= 200)
        for name in ("mrac", "str", "lpac", "slotine-li", "pid")
    ]  # fmt: skip
    assert rows == [
        ("simulate, explicit plant + model, NumPy: real-time factor", f"{seconds / 0.25:.3g}x",
         f"250.00 ms per {seconds:g} s run", ">= 40x", seconds / 0.25 >= 40),
        ("simulate, Pinocchio plant and model / bare raw-Pinocchio loop", "0.50x",
         "250.00 ms against 500.00 ms", "<= 1.3x", True),
        *batch,
    ]  # fmt: skip
    assert durations and all(d == pytest.approx(seconds) for d in durations)
    thesis = Gains.thesis()
    assert len(gains) == 5
    for g in gains:
        np.testing.assert_array_equal(g.kp, thesis.kp)
        np.testing.assert_array_equal(g.kv, thesis.kv)
