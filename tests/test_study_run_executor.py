"""``run_study`` on an executor deals the scenarios out and puts the results back in the order
asked, the same numbers as serially; progress sees each result once; a reduced run keeps a
scenario's own smaller trial count. Threads stand in for processes (same dealing, no spawn)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest

from puma_pin.report.tables import estimates_csv, table_csv
from puma_pin.study.run import Result, run_study
from puma_pin.study.scenarios import CONVERGENCE, FULL_LOAD, NO_LOAD, THESIS, scenario

SPECS = [(NO_LOAD, THESIS), (FULL_LOAD, THESIS), (CONVERGENCE, THESIS)]


@pytest.mark.parametrize("workers", [2, 3, 5])
def test_an_executor_gives_the_serial_results_in_order(workers: int) -> None:
    serial = run_study(SPECS, trials=1)
    seen: list[Result] = []
    with ThreadPoolExecutor(workers) as pool:
        dealt = run_study(SPECS, pool, seen.append, trials=1)
    assert [r.key for r in dealt.results] == SPECS
    assert table_csv(dealt) == table_csv(serial)
    assert estimates_csv(dealt) == estimates_csv(serial)
    assert sorted(r.key for r in seen) == sorted(SPECS)
    assert all(any(r is d for d in dealt.results) for r in seen)


def test_serial_progress_sees_each_result_in_order() -> None:
    seen: list[Result] = []
    study = run_study(SPECS[:2], progress=seen.append, trials=1)
    assert [r.key for r in seen] == SPECS[:2]
    assert all(a is b for a, b in zip(seen, study.results, strict=True))


def test_a_reduced_run_keeps_a_scenarios_smaller_trial_count() -> None:
    assert scenario(NO_LOAD).trials < scenario(CONVERGENCE).trials
    wanted = scenario(NO_LOAD).trials + 1
    study = run_study([(NO_LOAD, THESIS)], trials=wanted)
    assert len(study.results[0].adaptive) == scenario(NO_LOAD).trials
    assert len(run_study([(NO_LOAD, THESIS)], trials=2).results[0].adaptive) == 2
