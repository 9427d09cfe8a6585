"""``puma-pin bench``'s comparisons with other engines and issue 20's targets.

The sections run on tiny sizes and print their rows (nothing is timed against a bound: the
numbers are the machine's); what they compare is checked to compute the same dynamics on the
very states and torques the bench times, since a benchmark of other dynamics is worthless.
"""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from puma_pin import cli
from puma_pin.cli.bench import (
    LEAD,
    HeldTorques,
    dynamics_calls,
    engine_inputs,
    rollout_calls,
    rollout_inputs,
)
from puma_pin.control.base import Reference, Sensed
from puma_pin.dynamics import compiled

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
