"""The numbers the variant findings measure, read from the runs they need: the 1 ms hold and
the exact start of finding 1, the larger Gamma (9), the wider bounds (10), friction under load
(12) and the link inertias (13), each recomputed here from the runs' raw records. One reduced
run (2 trials) of the scenarios those findings need."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from puma_pin.study import findings as f
from puma_pin.study.run import ScenarioResult, StudyResult, run_study
from puma_pin.study.scenarios import (
    CONVERGENCE,
    EXACT_START,
    FRICTION_LOAD,
    FULL_LOAD,
    HALF_LOAD,
    HOLD_1MS,
    LARGE_GAMMA,
    LINK_INERTIAS,
    NO_LOAD,
    THESIS,
    WIDE_BOUNDS,
)

SPECS = [
    (CONVERGENCE, THESIS), (CONVERGENCE, HOLD_1MS), (CONVERGENCE, EXACT_START),
    (NO_LOAD, THESIS), (NO_LOAD, LINK_INERTIAS),
    (HALF_LOAD, THESIS), (HALF_LOAD, FRICTION_LOAD),
    (FULL_LOAD, THESIS), (FULL_LOAD, WIDE_BOUNDS), (FULL_LOAD, LARGE_GAMMA),
    (FULL_LOAD, FRICTION_LOAD),
]  # fmt: skip


@pytest.fixture(scope="module")
def study() -> StudyResult:
    return run_study(SPECS, trials=2)


def _last_estimate(r: ScenarioResult) -> np.ndarray:
    return r.runs[-1].result.record[-1]


def _rel_pct(r: ScenarioResult) -> np.ndarray:
    return 100 * np.abs(_last_estimate(r) - r.truth) / r.truth


def test_convergence_reads_the_hold_and_the_exact_start(study: StudyResult) -> None:
    finding = f.CONVERGENCE_CHECK(study)
    n = finding.numbers
    conv = study[(CONVERGENCE, THESIS)]
    first = conv.initial  # the estimates before any trial
    assert n["trials"] == 2
    np.testing.assert_allclose(n["rel"], np.abs(_last_estimate(conv) - conv.truth) / conv.truth)
    np.testing.assert_allclose(
        n["removed"],
        1 - np.abs(_last_estimate(conv) - conv.truth) / np.abs(first - conv.truth),
    )
    np.testing.assert_allclose(n["hold_rel_pct"], _rel_pct(study[(CONVERGENCE, HOLD_1MS)]))
    np.testing.assert_allclose(n["held_rel_pct"], _rel_pct(conv))
    np.testing.assert_allclose(n["exact_rel_pct"], _rel_pct(study[(CONVERGENCE, EXACT_START)]))
    assert n["exact_trials"] == 2
    assert f"{n['hold_rel_pct'][0]:.1f}" in finding.reason
    assert finding.outcome["hold compared"] and finding.outcome["exact start ran"]
    moved = bool(np.any(n["exact_rel_pct"] > 100 * f.CONVERGENCE_CHECK.thresholds["on"]))
    assert finding.outcome["moved from the truth"] is moved
    on_exactly = {**n, "exact_rel_pct": np.full(3, 100 * f.CONVERGENCE_CHECK.thresholds["on"])}
    assert f.CONVERGENCE_CHECK.judge(on_exactly).outcome["moved from the truth"] is False


def _first_upper(r: ScenarioResult) -> float:
    """First time, s of adaptation, an estimate of Im2 or Im3 is on its upper bound."""
    out = float("inf")
    for run in r.runs[1:]:
        for p in (1, 2):
            on = np.flatnonzero(np.isclose(run.result.record[:, p], r.upper[p]))
            if on.size:
                out = min(out, run.result.record_t[on[0]] + (run.trial - 1) * run.result.t[-1])
    return out


def test_load_gamma_reads_when_an_estimate_first_reaches_its_upper_bound(
    study: StudyResult,
) -> None:
    n = f.LOAD_GAMMA_CHECK(study).numbers
    small, large = study[(FULL_LOAD, THESIS)], study[(FULL_LOAD, LARGE_GAMMA)]
    assert n["large"] == pytest.approx(_first_upper(large))
    assert n["small"] == pytest.approx(_first_upper(small))
    assert np.isfinite(n["large"])
    second = replace(large, runs=(large.runs[0], large.runs[2]))  # trial 2 alone
    assert f._first_upper(second) == pytest.approx(_first_upper(second))
    assert f._first_upper(second) >= large.runs[2].result.t[-1]  # after trial 1's length
    np.testing.assert_array_equal(n["gamma_large"], large.scenario.gamma)
    assert f._first_upper(replace(small, upper=small.upper + 1.0)) == float("inf")


def test_wide_bounds_reads_the_last_trials_errors_and_estimates(study: StudyResult) -> None:
    n = f.WIDE_BOUNDS_CHECK(study).numbers
    a, b = study[(FULL_LOAD, THESIS)], study[(FULL_LOAD, WIDE_BOUNDS)]
    np.testing.assert_allclose(n["final"], np.abs(a.runs[-1].final_deg[:3]))
    np.testing.assert_allclose(n["final_wide"], np.abs(b.runs[-1].final_deg[:3]))
    np.testing.assert_allclose(n["estimates"], _last_estimate(a)[1:3])
    np.testing.assert_allclose(n["estimates_wide"], _last_estimate(b)[1:3])
    np.testing.assert_allclose(n["upper"], a.upper[1:3])
    assert (n["upper_pct"], n["upper_wide_pct"]) == (
        100 * a.scenario.bounds[1],
        100 * b.scenario.bounds[1],
    )
    assert n["upper_wide_pct"] > n["upper_pct"]


def test_friction_loads_reads_every_trials_final_error(study: StudyResult) -> None:
    n = f.FRICTION_LOADS_CHECK(study).numbers
    assert n["loads"] == (HALF_LOAD, FULL_LOAD)
    for name in (HALF_LOAD, FULL_LOAD):
        for key, variant in (("final", THESIS), ("final_friction", FRICTION_LOAD)):
            r = study[(name, variant)]
            np.testing.assert_allclose(n[name][key], [run.final_deg[:3] for run in r.runs])
        assert not np.allclose(n[name]["final"], n[name]["final_friction"])


def test_friction_loads_similar_at_the_degree_threshold_exactly() -> None:
    t = f.FRICTION_LOADS_CHECK.thresholds
    fa = np.array([[0.0, 0.0, 0.0]])
    at = {"loads": ("x",), "x": {"final": fa, "final_friction": fa + t["similar_deg"]}}
    assert f.FRICTION_LOADS_CHECK.parts(at, t) == {"x similar": True}
    beyond = {"loads": ("x",), "x": {"final": fa, "final_friction": fa + 1.01 * t["similar_deg"]}}
    assert f.FRICTION_LOADS_CHECK.parts(beyond, t) == {"x similar": False}


def test_link_inertias_reads_both_runs_last_trial(study: StudyResult) -> None:
    n = f.LINK_INERTIAS_CHECK(study).numbers
    a, b = study[(NO_LOAD, THESIS)], study[(NO_LOAD, LINK_INERTIAS)]
    np.testing.assert_allclose(n["motor"], a.runs[-1].max_abs_deg[:3])
    np.testing.assert_allclose(n["link"], b.runs[-1].max_abs_deg[:3])
    assert n["motor_names"] == ", ".join(a.parameters) == "Im1, Im2, Im3"
    assert n["link_names"] == ", ".join(b.parameters) and n["link_names"] != n["motor_names"]


def test_trend_words() -> None:
    assert f.trend(1.0, 2.0) == "rises" and f.trend(2.0, 1.0) == "falls"
    assert f.trend(1.0, 1.0) == "stays"
    assert f.trend(1.0, 2.0, up="grows", down="shrinks") == "grows"
    assert f.trend(2.0, 1.0, up="grows", down="shrinks") == "shrinks"


def test_diagonal_growth_is_the_loaded_diagonal_over_the_unloaded() -> None:
    from puma_pin import AKB86, ExplicitDynamics

    q = np.full(6, 0.6)
    d0 = np.diag(ExplicitDynamics.from_parameters(AKB86).mass_matrix(q))[:3]
    d1 = np.diag(ExplicitDynamics.from_parameters(AKB86.with_payload(2.3)).mass_matrix(q))[:3]
    np.testing.assert_allclose(f._diagonal_growth(2.3), d1 / d0 - 1.0)
    assert np.all(f._diagonal_growth(2.3) > 0) and np.allclose(f._diagonal_growth(0.0), 0.0)
