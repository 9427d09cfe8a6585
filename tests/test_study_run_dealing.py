"""How run_study deals scenarios to an executor: one task per batch (runs sharing path, trial
length, period, integrator, sensing and arm), the costliest first; the results are the serial
run's exactly."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from puma_pin.study.run import Result, _batch_key, _deal, run_study
from puma_pin.study.scenarios import scenario


def _tasks(specs: list[tuple[str, str]]) -> list[tuple[str, str, dict[str, int]]]:
    return [(name, variant, {}) for name, variant in specs]


def test_each_batch_is_one_task_the_costliest_first() -> None:
    specs = [
        ("no-load", "rk4"),
        ("no-load", "thesis"),
        ("controllers", "no-load"),
        ("excitation", "T=2s"),
        ("full-load", "rk4"),
        ("full-load", "thesis"),
    ]
    dealt = _deal(_tasks(specs))
    assert sorted(i for t in dealt for i in t) == list(range(len(specs)))
    keys = [{_batch_key(scenario(*specs[i])) for i in t} for t in dealt]
    assert all(len(k) == 1 for k in keys)  # a task holds one batch
    assert len({next(iter(k)) for k in keys}) == len(dealt)  # a batch is in one task
    assert dealt[0] == [1, 2, 5]  # the thesis settings: two scenarios and nine controllers
    assert sorted(dealt[1:]) == [[0, 4], [3]]


def _numbers(r: Result) -> list[np.ndarray]:
    return [np.concatenate([run.result.q.ravel(), run.result.tau.ravel()]) for run in r.runs]


def test_dealt_tasks_give_the_serial_results_exactly_and_report_each_scenario() -> None:
    specs = [
        ("no-load", "thesis"),
        ("no-load", "rk4"),
        ("load-estimation", "half-load"),
        ("load-estimation", "full-load"),
    ]
    serial = run_study(specs, trials=1)
    seen: list[tuple[str, str]] = []
    with ThreadPoolExecutor(2) as pool:
        dealt = run_study(specs, pool, lambda r: seen.append(r.key), trials=1)
    assert [r.key for r in dealt.results] == specs
    assert sorted(seen) == sorted(specs)
    for a, b in zip(serial.results, dealt.results, strict=True):
        for x, y in zip(_numbers(a), _numbers(b), strict=True):
            np.testing.assert_array_equal(x, y)
