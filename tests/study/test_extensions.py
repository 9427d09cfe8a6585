"""The extensions' rules and the study's small pieces on reduced runs: the load-estimation goal
on both sides of its threshold and trial count, the designed excitation path, a result looked
up by key, and the animation pages ``write_study`` makes (one per thesis or extension run).

The study's identification extension: the thesis's quintic against an optimised path.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from puma_pin.report import animation, markdown, tables
from puma_pin.report.study import write_study
from puma_pin.study import extensions
from puma_pin.study import extensions as x
from puma_pin.study.extensions import identification, offline_identification
from puma_pin.study.findings import all_findings
from puma_pin.study.run import StudyResult, excitation_path, run_study
from puma_pin.study.scenarios import (
    CONVERGENCE,
    FULL_LOAD,
    LOAD_ESTIMATION,
    NO_LOAD,
    THESIS,
    VARIANTS,
)
from puma_pin.trajectory.paths import thesis_path


@pytest.fixture(scope="module")
def load_estimation() -> StudyResult:
    """Load estimation at the goal's case, as many trials as the goal reads."""
    return run_study([(LOAD_ESTIMATION, FULL_LOAD)], trials=extensions.GOAL_TRIAL)


def test_worst_final_is_the_largest_final_error_of_that_trial(
    load_estimation: StudyResult,
) -> None:
    r = load_estimation.results[0]
    finals = [np.max(np.abs(run.final_deg)) for run in r.runs]  # runs[k]: trial k
    assert len(set(finals)) == len(finals)
    for trial in range(1, len(r.adaptive) + 1):
        assert extensions.worst_final(r, trial) == finals[trial]
    assert extensions.worst_final(r, len(r.adaptive) + 3) == finals[-1]  # beyond: the last


def test_goal_met_on_both_sides_of_its_threshold_and_trial_count(
    load_estimation: StudyResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert extensions.goal_met(StudyResult(())) is None
    r = load_estimation.results[0]
    worst = float(np.max(np.abs(r.runs[extensions.GOAL_TRIAL].final_deg)))
    assert extensions.goal_met(load_estimation) is (worst < extensions.GOAL_DEG)
    monkeypatch.setattr(extensions, "GOAL_DEG", worst * 1.001)
    assert extensions.goal_met(load_estimation) is True
    monkeypatch.setattr(extensions, "GOAL_DEG", worst)
    assert extensions.goal_met(load_estimation) is False  # below the goal, not at it
    monkeypatch.setattr(extensions, "GOAL_DEG", worst * 1.001)
    monkeypatch.setattr(extensions, "GOAL_TRIAL", extensions.GOAL_TRIAL + 1)
    assert extensions.goal_met(load_estimation) is False  # too few trials


def test_the_designed_path_goes_out_and_back_exciting_four_times_more() -> None:
    p = excitation_path()
    assert p.duration == 0.5
    q, qd, _ = p.evaluate(np.array([0.0, 0.25, 0.5]))
    np.testing.assert_allclose(q, [[0.1] * 6, [1.1] * 6, [0.1] * 6], atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    t = np.linspace(0.0, 0.5, 2001)
    qdd, qdd0 = p.evaluate(t)[2], thesis_path().evaluate(t)[2]
    assert np.abs(qdd).max() / np.abs(qdd0).max() == pytest.approx(4.0, rel=1e-3)
    other = excitation_path(2.0, -1.0, 0.5)
    assert other.duration == 2.0
    np.testing.assert_allclose(other.evaluate(np.array([0.0, 1.0, 2.0]))[0][:, 3], [-1, 0.5, -1])


def test_a_result_is_looked_up_by_scenario_and_variant() -> None:
    variant = next(v.name for v in VARIANTS if NO_LOAD in v.scenarios)
    study = run_study([(NO_LOAD, "thesis"), (NO_LOAD, variant)], trials=1)
    assert study[(NO_LOAD, variant)] is study.results[1]
    assert study[(NO_LOAD, "thesis")] is study.results[0]
    with pytest.raises(KeyError, match="no result for scenario 'no-load', variant 'nope'"):
        study[(NO_LOAD, "nope")]


def test_write_study_animates_each_thesis_and_extension_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[dict[str, Any]] = []

    def animate(results: list[Any], path: Path, **kw: Any) -> Path:
        calls.append({"results": results, "path": path, **kw})
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("page")
        return path

    monkeypatch.setattr(animation, "animate", animate)
    variant = next(v.name for v in VARIANTS if FULL_LOAD in v.scenarios)
    todo = [(FULL_LOAD, "thesis"), (FULL_LOAD, variant), (LOAD_ESTIMATION, FULL_LOAD)]
    study = run_study(todo, trials=2)
    written = write_study(study, tmp_path, with_figures=False, animations=True)
    pages = sorted(p.name for p in (tmp_path / "animations").iterdir())
    assert pages == ["full-load--thesis.html", "load-estimation--full-load.html"]
    assert tmp_path / "animations" / "full-load--thesis.html" in written
    assert len(calls) == 2
    for call, r in zip(calls, [study.results[0], study.results[2]], strict=True):
        last = r.adaptive[-1]
        assert call["results"] == [r.baseline.result, last.result]
        assert call["labels"] == ["computed torque", f"{last.controller}, trial {last.trial}"]
        assert call["payload"] == r.scenario.payload == 2.3
        s = r.scenario
        assert call["title"] == f"{s.name} / {s.variant}: {s.description}"
    assert "animations/full-load--thesis.html" in (tmp_path / "REPORT.md").read_text()


# --- The study's identification extension: the thesis's quintic against an optimised path.


@pytest.fixture(scope="module")
def study() -> StudyResult:
    return run_study(
        [(CONVERGENCE, THESIS), (NO_LOAD, THESIS), (LOAD_ESTIMATION, FULL_LOAD)], trials=1
    )


@pytest.fixture(scope="module")
def ident(study: StudyResult) -> x.OfflineIdentification:
    out = x.identification(study)
    assert out is not None
    return out


def test_the_optimised_path_excites_and_identifies_better(ident: x.OfflineIdentification) -> None:
    quintic, fourier = ident.path(x.QUINTIC), ident.path(x.FOURIER)
    r = len(ident.labels)
    assert fourier.rank == r and quintic.rank < r
    assert fourier.condition * 10 <= quintic.condition
    assert fourier.data_condition < quintic.data_condition
    assert fourier.well.sum() > quintic.well.sum()
    assert ident.median_error_pct(fourier) < ident.median_error_pct(quintic)
    assert x.better_path(ident) == x.FOURIER


def test_well_identified_estimates_hold_the_truth_within_three_sigma(
    ident: x.OfflineIdentification,
) -> None:
    p = ident.path(x.FOURIER)
    z = (p.estimate - ident.truth) / p.std
    assert p.well.sum() >= 5
    assert np.all(np.abs(z[p.well]) <= 3.0), z[p.well]
    assert np.all(np.abs(p.im - ident.im_truth)[2:] <= 3.0 * p.im_std[2:])  # Im3..Im6 alone


def test_motor_inertias_of_regrouped_base_parameters_take_the_links_at_the_truth(
    ident: x.OfflineIdentification,
) -> None:
    """Im1 lives in ZZ1R only: Im1 = Im1_true + (ZZ1R^ - ZZ1R), and its std is ZZ1R's."""
    i = ident.labels.index("ZZ1R")
    for p in ident.paths:
        assert p.im[0] == pytest.approx(ident.im_truth[0] + p.estimate[i] - ident.truth[i])
        assert p.im_std[0] == pytest.approx(p.std[i])
        j = ident.labels.index("Im3")
        assert p.im[2] == pytest.approx(p.estimate[j], rel=1e-12)


def test_adaptive_estimates_are_the_study_runs(
    study: StudyResult, ident: x.OfflineIdentification
) -> None:
    keys = [(a.scenario, a.variant) for a in ident.adapted]
    assert keys == [(CONVERGENCE, THESIS), (NO_LOAD, THESIS), (LOAD_ESTIMATION, FULL_LOAD)]
    full = ident.adapted[-1]
    assert full.parameters == tuple(f"Im{j}" for j in range(1, 7))
    r = study.get(LOAD_ESTIMATION, FULL_LOAD)
    assert r is not None
    np.testing.assert_array_equal(full.estimate, r.estimates()[-1][:6])
    np.testing.assert_array_equal(full.truth, r.truth[:6])


def test_the_rule_is_computed_from_the_numbers(ident: x.OfflineIdentification) -> None:
    quintic, fourier = ident.path(x.QUINTIC), ident.path(x.FOURIER)
    swapped = dataclasses.replace(ident, paths=(fourier, quintic))
    assert x.better_path(swapped) == x.FOURIER
    # more well identified but a larger error: the measures disagree, no verdict
    worse = dataclasses.replace(fourier, estimate=fourier.estimate + 10 * np.abs(ident.truth))
    assert x.better_path(dataclasses.replace(ident, paths=(quintic, worse))) is None
    # the quintic's numbers under the Fourier's name lose
    renamed = dataclasses.replace(quintic, path="other")
    assert x.better_path(dataclasses.replace(ident, paths=(renamed, fourier))) == x.FOURIER


def test_not_run_without_the_convergence_scenario() -> None:
    assert x.identification(run_study([(NO_LOAD, THESIS)], trials=1)) is None


@pytest.mark.slow  # writes the study's report with every figure
def test_report_section_and_results_key(
    study: StudyResult, ident: x.OfflineIdentification, tmp_path: Path
) -> None:
    findings = all_findings(study)
    data = json.loads(tables.results_json(study, findings, ident))
    without = json.loads(tables.results_json(study, findings))
    assert "identification" not in without
    assert {k: v for k, v in data.items() if k != "identification"} == without
    entry = data["identification"]
    assert entry["better"] == x.better_path(ident) and entry["rule"] == x.BETTER_RULE
    assert [p["path"] for p in entry["paths"]] == [x.QUINTIC, x.FOURIER]
    assert entry["paths"][1]["well_identified"] == [
        m for m, ok in zip(ident.labels, ident.path(x.FOURIER).well, strict=True) if ok
    ]
    text = "\n".join(markdown.identification_markdown(ident))
    assert "### Offline identification" in text
    assert f"**the {x.FOURIER} path identifies better**" in text
    assert "adaptive, load-estimation / full-load" in text
    written = write_study(study, tmp_path, with_figures=True)
    report = (tmp_path / "REPORT.md").read_text(encoding="utf-8")
    assert "### Offline identification" in report and "identification.png" in report
    assert tmp_path / "figures" / "identification.png" in written
    on_disk = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert on_disk["identification"]["better"] == x.FOURIER


# --- The identification extension split in two: the part that reads no study, computed beside ----
# the runs (``offline_identification``), completed by ``identification(study, offline=...)``.


def test_identification_from_an_offline_part_equals_the_whole_computed_at_once() -> None:
    study = run_study([("convergence", "thesis"), ("no-load", "thesis")], trials=1)
    offline = offline_identification()
    assert offline.adapted == ()
    whole = identification(study)
    split = identification(study, offline=offline)
    assert whole is not None and split is not None
    assert [a.scenario for a in split.adapted] == ["convergence", "no-load"]
    assert split.labels == whole.labels
    np.testing.assert_array_equal(split.truth, whole.truth)
    for p, q in zip(split.paths, whole.paths, strict=True):
        assert p.path == q.path
        np.testing.assert_array_equal(p.estimate, q.estimate)
        np.testing.assert_array_equal(p.relative_std, q.relative_std)
    for a, b in zip(split.adapted, whole.adapted, strict=True):
        assert (a.scenario, a.variant, a.parameters) == (b.scenario, b.variant, b.parameters)
        np.testing.assert_array_equal(a.estimate, b.estimate)


def test_without_the_convergence_scenario_there_is_no_identification() -> None:
    study = run_study([("no-load", "thesis")], trials=1)
    assert identification(study) is None
    assert identification(StudyResult(())) is None
