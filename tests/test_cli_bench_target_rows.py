"""``puma-pin bench``'s issue-20 targets on a fixed clock: ``target_rows`` runs its warm-up
calls for real (a short path, two arms) and turns the times it is given into exactly these
rows: each real-time factor, time and wanted figure from the time it measured; every run it
times is as long as the rows say, and every controller has the thesis's gains. NumPy path
(the compiled rows are checked where numba runs)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from puma_pin.cli import bench
from puma_pin.control import registry
from puma_pin.control.base import Gains
from puma_pin.dynamics import compiled
from puma_pin.sim import simulate as sim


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
