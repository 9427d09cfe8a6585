"""REPORT.md's sections line by line: the findings table, the estimates table (with the bound
an estimate sits on), the run summary (reduced or not, what it left out) and the sensitivity
section (which verdicts no variant changes, and what a changing variant measured), each from
synthetic findings or a short run, against the text it must be."""

from __future__ import annotations

import pytest

from puma_pin.report import markdown as md
from puma_pin.study.findings import MAIN, NOT_RUN, Finding, on_bounds
from puma_pin.study.run import StudyResult, run_study
from puma_pin.study.scenarios import FULL_LOAD, NO_LOAD, THESIS, THESIS_SCENARIOS, VARIANTS


@pytest.fixture(scope="module")
def study() -> StudyResult:
    return run_study([(NO_LOAD, THESIS), (FULL_LOAD, THESIS)], trials=2)


def _finding(key: str, verdict: str, measured: str = "m") -> Finding:
    return Finding(key, "claim", verdict, measured, "reason")


def test_findings_table_is_markdown_with_bold_verdicts() -> None:
    text = md._findings_table([_finding("1 a", "agrees", "x = 1")])
    assert text.splitlines() == [
        "| finding | verdict | measured |",
        "|---|---|---|",
        "| 1 a | **agrees** | x = 1 |",
    ]


def test_estimates_table_names_the_bound_an_estimate_sits_on(study: StudyResult) -> None:
    lines = md._estimates_table(study)
    assert lines[:4] == [
        "## Estimates after the last trial",
        "",
        "An estimate on a bound stops adapting (the projection of the discrete update).",
        "",
    ]
    table = lines[4].splitlines()
    assert table[:2] == [
        "| scenario | Im1^ [kg m^2] | Im2^ [kg m^2] | Im3^ [kg m^2] | truth [kg m^2] |",
        "|---|---|---|---|---|",
    ]
    assert lines[5:] == [""]
    for row, name in zip(table[2:], (NO_LOAD, FULL_LOAD), strict=True):
        r = study.get(name)
        assert r is not None
        est = r.runs[-1].result.record[-1]
        side = {p: s for p, s, _ in on_bounds(r)}
        cells = [
            f"{v:.4f}" + (f" ({side[p]} bound)" if p in side else "")
            for p, v in zip(r.parameters, est, strict=True)
        ]
        truth = ", ".join(f"{t:.3f}" for t in r.truth)
        assert row == f"| {name} | " + " | ".join(cells) + f" | {truth} |"
    assert "(upper bound)" in table[3]


def test_estimates_table_is_empty_without_a_thesis_scenario() -> None:
    assert md._estimates_table(StudyResult(())) == []


def test_run_summary_full_reduced_and_left_out() -> None:
    full = run_study([(NO_LOAD, THESIS)])
    assert full.results[0].scenario.trials == 5
    left = ", ".join(s.name for s in THESIS_SCENARIOS if s.name != NO_LOAD)
    assert md._run_summary(full, None) == [
        f"This run: `puma-pin study`: 1 scenario runs; the thesis's trials; thesis scenarios "
        f"left out: {left}; no sensitivity variant.",
        "",
    ]
    reduced = run_study([(NO_LOAD, THESIS), (NO_LOAD, "rk4")], trials=1)
    assert md._run_summary(reduced, "puma-pin study --trials 1") == [
        "This run: `puma-pin study --trials 1`: 2 scenario runs; **reduced**: at most 1 "
        "trial(s) per scenario, so verdicts that compare trials are weaker or not run; thesis "
        f"scenarios left out: {left}; 1 sensitivity variants.",
        "",
    ]


def test_sensitivity_without_variants() -> None:
    assert md._sensitivity({THESIS: [_finding("1", "agrees")] * len(MAIN)}) == [
        "No sensitivity variant was run (`--no-sensitivity`).",
        "",
    ]


def test_sensitivity_lists_the_verdicts_no_variant_changes() -> None:
    keys = [f"{k + 1} f" for k in range(len(MAIN))]
    thesis = [_finding(k, "agrees") for k in keys]
    thesis[-1] = _finding(keys[-1], NOT_RUN)
    a, b = [v for v in VARIANTS if v.sensitivity][:2]
    changed = list(thesis)
    changed[0] = _finding(keys[0], "disagrees", "e = 2")
    changed[1] = _finding(keys[1], NOT_RUN)
    changed[-1] = _finding(keys[-1], "disagrees")  # the thesis's not run: nothing to change
    findings = {THESIS: [*thesis, _finding("extra", "agrees")], a.name: changed,
                b.name: list(thesis)}  # fmt: skip
    lines = md._sensitivity(findings)
    assert lines[0].splitlines() == [
        "| variant | what it changes | " + " | ".join(keys) + " |",
        "|---" * (2 + len(MAIN)) + "|",
        f"| {THESIS} | the thesis's settings | " + " | ".join(f.verdict for f in thesis) + " |",
        f"| {a.name} | {a.description} | " + " | ".join(f.verdict for f in changed) + " |",
        f"| {b.name} | {b.description} | " + " | ".join(f.verdict for f in thesis) + " |",
    ]
    assert lines[1:] == [
        "",
        "Verdicts no variant changes: " + ", ".join(keys[1:-1]) + ".",
        "",
        "Where a variant changes a verdict, what it measured:",
        "",
        f"* **{a.name}**, {keys[0]}: agrees -> **disagrees**: e = 2.",
        "",
    ]


def test_sensitivity_when_every_verdict_changes() -> None:
    (a,) = [v for v in VARIANTS if v.sensitivity][:1]
    thesis = [_finding(f"{k}", "agrees") for k in range(len(MAIN))]
    lines = md._sensitivity({THESIS: thesis, a.name: [_finding("x", "disagrees")] * len(MAIN)})
    assert lines[2] == "Verdicts no variant changes: none."


def test_us_prints_a_dash_for_no_cost() -> None:
    assert md._us(float("inf")) == "-" and md._us(float("nan")) == "-"
    assert md._us(12.4) == "12"
