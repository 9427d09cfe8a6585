"""The chapter-5 claims' numbers and a case's ranking, recomputed from the runs of the
controller comparison's no-load case (2 trials): max |e| of joints 1-3 from ``q_d - q``, the
torque's rms, the update costs the case recorded. Divergences and missing controllers are put
in by hand (``dataclasses.replace``) to reach the branches a stable run never takes."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from puma_pin.study import controllers as c
from puma_pin.study.findings import Runs
from puma_pin.study.run import ComparisonResult, Divergence, Run, StudyResult, run_study
from puma_pin.study.scenarios import COMPARED, CONTROLLERS, NO_LOAD, THESIS


@pytest.fixture(scope="module")
def case() -> ComparisonResult:
    (r,) = run_study([(CONTROLLERS, NO_LOAD)], trials=2).comparisons
    return r


def _runs(case: ComparisonResult) -> Runs:
    return Runs(StudyResult((case,)), THESIS)


def _arm_max(run: Run) -> float:
    e = np.asarray(run.result.q_d - run.result.q)[:, :3] * (180.0 / math.pi)
    return float(np.abs(e).max())


def _per_trial(case: ComparisonResult, name: str) -> list[float]:
    return [_arm_max(run) for run in case.runs if run.controller == name]


def _lost(case: ComparisonResult, *names: str) -> ComparisonResult:
    return replace(case, diverged=tuple(Divergence(n, 1, 0.1, 2, "lost") for n in names))


def test_c1_ratio_and_divergence(case: ComparisonResult) -> None:
    n = c.C1.measure(_runs(case))
    ratio = max(_per_trial(case, c.CRAIG)) / _per_trial(case, c.COMPUTED_TORQUE)[0]
    assert n["cases"] == [NO_LOAD] and n["diverged"] == [False]
    np.testing.assert_allclose(n["ratio"], [ratio])
    assert c.C1.measure(_runs(_lost(case, c.CRAIG)))["diverged"] == [True]
    assert c.C1.measure(_runs(_lost(case, "mrac")))["diverged"] == [False]


def test_c2_lists_the_reviewed_schemes_that_degrade_or_diverge(case: ComparisonResult) -> None:
    grew = []
    for name in c.REVIEWED:
        e = _per_trial(case, name)
        if e[-1] > c.DEGRADES * e[0]:
            grew.append(f"{name} on {NO_LOAD} ({e[0]:.2f} -> {e[-1]:.2f} deg)")
    e = _per_trial(case, c.CRAIG)
    craig = [NO_LOAD] if e[-1] > c.DEGRADES * e[0] else []
    assert c.C2.measure(_runs(case)) == {"grew": grew, "craig_grew": craig}
    lost = c.C2.measure(_runs(_lost(case, "str")))["grew"]
    assert f"str on {NO_LOAD} (diverged)" in lost
    others = [g for g in grew if not g.startswith("str ")]
    assert [g for g in lost if not g.startswith("str ")] == others


def test_c2_degrades_by_the_first_trial_against_the_last() -> None:
    # three adaptive trials: the second-last and the last differ
    (r,) = run_study([(CONTROLLERS, NO_LOAD)], trials=3).comparisons
    grew = [
        name for name in c.REVIEWED
        if (e := _per_trial(r, name))[-1] > c.DEGRADES * e[0]
    ]  # fmt: skip
    n = c.C2.measure(_runs(r))
    assert [g.split(" ")[0] for g in n["grew"]] == grew
    e = _per_trial(r, c.CRAIG)
    assert n["craig_grew"] == ([NO_LOAD] if e[-1] > c.DEGRADES * e[0] else [])


def test_c3_ratio_and_a_missing_scheme(case: ComparisonResult) -> None:
    n = c.C3.measure(_runs(case))
    expected = _per_trial(case, "slotine-li")[-1] / _per_trial(case, c.CRAIG)[-1]
    np.testing.assert_allclose(n["ratio"], [expected])
    without = replace(case, runs=tuple(x for x in case.runs if x.controller != "slotine-li"))
    assert c.C3.measure(_runs(without))["ratio"].tolist() == [np.inf]


def test_c4_ratio_is_the_recorded_update_costs(case: ComparisonResult) -> None:
    cost = dict(case.update_us)
    n = c.C4.measure(_runs(case))
    np.testing.assert_allclose(n["ratio"], [cost["lpac-pd"] / cost["lpac"]])


def test_c5_pairs_and_rates(case: ComparisonResult) -> None:
    n = c.C5.measure(_runs(case))
    ct = _per_trial(case, c.COMPUTED_TORQUE)[0]
    assert n["pairs"] == pytest.approx(
        {f"{name} on {NO_LOAD}": _per_trial(case, name)[-1] / ct for name in c.ADAPTIVE}
    )
    period, dt = case.scenario.period, case.runs[0].result.settings.dt
    assert n["steps"] == round(period / dt) and n["steps"] > 1
    assert n["period_ms"] == pytest.approx(1e3 * period)
    assert n["period_us"] == pytest.approx(1e6 * period)
    lost = c.C5.measure(_runs(_lost(case, "lpac")))["pairs"]
    assert np.isnan(lost[f"lpac on {NO_LOAD}"])
    assert not np.isnan(lost[f"str on {NO_LOAD}"])
    without = replace(case, runs=tuple(x for x in case.runs if x.controller != "lpac"))
    assert c.C5.measure(_runs(without))["pairs"][f"lpac on {NO_LOAD}"] == np.inf


def test_claims_without_a_case_are_not_run() -> None:
    for claim in c.CLAIMS:
        finding = claim(StudyResult(()))
        assert (finding.verdict, finding.measured) == ("not run", "")


def test_ranking_rows_are_the_last_trials(case: ComparisonResult) -> None:
    rows = c.ranking(case)
    cost = dict(case.update_us)
    assert [x.rank for x in rows] == list(range(1, len(COMPARED) + 1))
    last = {name: [x for x in case.runs if x.controller == name][-1] for name in COMPARED}
    order = sorted(COMPARED, key=lambda name: _arm_max(last[name]))
    assert [x.controller for x in rows] == order
    for x in rows:
        run = last[x.controller]
        assert x.trials == len(_per_trial(case, x.controller))
        assert x.max_abs_deg == pytest.approx(_arm_max(run))
        assert x.rms_torque == pytest.approx(float(np.sqrt(np.mean(run.result.tau**2))))
        assert x.update_us == cost.get(x.controller, x.update_us)


def test_ranking_puts_the_diverged_last_and_keeps_a_missing_controller(
    case: ComparisonResult,
) -> None:
    rows = c.ranking(_lost(case, c.ranking(case)[0].controller))
    assert rows[-1].diverged is not None and rows[-1].rank == len(COMPARED)
    without = replace(
        case,
        runs=tuple(x for x in case.runs if x.controller != "pd"),
        update_us=tuple(u for u in case.update_us if u[0] != "pd"),
    )
    pd = next(x for x in c.ranking(without) if x.controller == "pd")
    assert pd.trials == 0 and math.isnan(pd.max_abs_deg) and math.isnan(pd.update_us)
