"""The layout of ``table.md``, ``SUMMARY.md``, ``RANKING.md`` and a ``results.json`` entry:
the headers and row labels other text quotes (the README quotes SUMMARY.md and RANKING.md as
they are), each cell the quantity its column names, printed to the digits it says. A reduced
study: no load (2 trials) and the controller comparison's no-load case."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from puma_pin.report import tables
from puma_pin.study.findings import all_findings
from puma_pin.study.run import ComparisonResult, Divergence, Run, StudyResult, run_study
from puma_pin.study.scenarios import CONTROLLERS, NO_LOAD, THESIS


@pytest.fixture(scope="module")
def study() -> StudyResult:
    return run_study([(NO_LOAD, THESIS), (CONTROLLERS, NO_LOAD)], trials=2)


def _tables(text: str) -> list[list[list[str]]]:
    """Every Markdown table of ``text`` as rows of cells (the alignment row left out)."""
    out: list[list[list[str]]] = []
    block: list[list[str]] = []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            block.append([c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]])
        elif block:
            out.append([block[0], *block[2:]])
            block = []
    return out


def _max(run: Run) -> np.ndarray:
    return np.abs(np.asarray(run.result.q_d - run.result.q)).max(axis=0) * (180.0 / math.pi)


def _final(run: Run) -> np.ndarray:
    return np.asarray(run.result.q_d - run.result.q)[-1] * (180.0 / math.pi)


def test_table_md_sections_headers_and_estimates(study: StudyResult) -> None:
    text = tables.table_markdown(study)
    lines = text.splitlines()
    for r in study.results:
        at = lines.index(f"## {r.scenario.name} / {r.scenario.variant}")
        assert lines[at + 1 : at + 4] == ["", r.scenario.description, ""]
    assert lines[:2] == ["# Results table", ""]
    runs, est, case = _tables(text)
    joints = [f"joint {j} max / final / rms [deg]" for j in range(1, 7)]
    assert runs[0] == case[0] == ["controller", "trial", *joints]
    r = study[(NO_LOAD, THESIS)]
    for row, run in zip(runs[1:], r.runs, strict=True):
        assert row[:2] == [run.controller, str(run.trial)]
        mx, fi, rm = (float(x) for x in row[2].split(" / "))
        assert mx == pytest.approx(_max(run)[0], abs=5e-4)
        assert fi == pytest.approx(_final(run)[0], abs=5e-4)
        e = np.asarray(run.result.q_d - run.result.q)[:, 0] * (180.0 / math.pi)
        assert rm == pytest.approx(float(np.sqrt(np.mean(e * e))), abs=5e-4)
    assert est[0] == ["trial", *r.parameters]
    estimates = [r.initial, *(run.result.record[-1] for run in r.runs[1:])]
    assert [row[0] for row in est[1:]] == [*map(str, range(len(estimates))), "truth", "bounds"]
    for row, values in zip(est[1:], [*estimates, r.truth], strict=False):
        assert [float(c) for c in row[1:]] == [float(f"{v:.5g}") for v in values]
    for cell, lo, hi in zip(est[-1][1:], r.lower, r.upper, strict=True):
        low, high = (float(x) for x in cell.strip("[]").split(", "))
        assert (low, high) == (float(f"{lo:.4g}"), float(f"{hi:.4g}"))


def test_summary_md_headers_and_cells(study: StudyResult) -> None:
    findings = all_findings(study)[THESIS]
    text = tables.summary_markdown(study, findings)
    (table, verdicts) = _tables(text)
    assert table[0] == [
        "scenario",
        "computed torque max \\|e\\| j1-3 [deg]",
        "adaptive, last trial max \\|e\\| j1-3 [deg]",
        "j3 final e [deg] CT / adaptive",
        "Im1^, Im2^, Im3^ [kg m^2]",
    ]
    r = study[(NO_LOAD, THESIS)]
    last = r.runs[-1]
    ct, j3 = r.runs[0], ", ".join(f"{v:.3f}" for v in last.result.record[-1][:3])
    assert table[1] == [
        NO_LOAD,
        ", ".join(f"{v:.2f}" for v in _max(ct)[:3]),
        f"{last.trial}: " + ", ".join(f"{v:.2f}" for v in _max(last)[:3]),
        f"{_final(ct)[2]:+.2f} / {_final(last)[2]:+.2f}",
        j3,
    ]
    assert verdicts == [["finding", "verdict"], *([f.key, f.verdict] for f in findings)]
    assert text.endswith("|\n") and "|\n\n|" in text


def test_ranking_md_headers(study: StudyResult) -> None:
    text = tables.ranking_markdown(study)
    table, verdicts = _tables(text)
    assert table[0] == ["case", "controllers, best first: last trial's max \\|e\\| j1-3 [deg]"]
    lines = text.splitlines()
    assert (
        lines[1] == "|---|---|"
        and lines[lines.index("| chapter 5 claim | verdict |") + 1] == "|---|---|"
    )
    assert table[1][0] == NO_LOAD and table[2][0] == "mean rank"
    first = table[1][1].split(", ")
    assert len(first) == 9 and all(re.fullmatch(r"[a-z-]+ \d+\.\d\d", c) for c in first)
    assert verdicts[0] == ["chapter 5 claim", "verdict"]
    assert "|\n\n|" in text and text.endswith("|\n")


def test_deg_prints_a_dash_for_no_error() -> None:
    assert tables.deg(float("inf")) == "-" and tables.deg(float("nan")) == "-"
    assert tables.deg(1.234) == "1.23"


def test_results_json_entries_keep_every_field(study: StudyResult) -> None:
    r = study[(NO_LOAD, THESIS)]
    entry = json.loads(json.dumps(tables._entry(r)))
    assert entry["scenario"] == NO_LOAD and entry["variant"] == THESIS
    assert entry["parameters"] == list(r.parameters)
    for k in ("truth", "initial", "lower", "upper"):
        assert entry[k] == pytest.approx(list(getattr(r, k)))
    assert [x["trial"] for x in entry["runs"]] == [run.trial for run in r.runs]
    for x, run in zip(entry["runs"], r.runs, strict=True):
        assert set(x) == {"controller", "trial", "max_abs_e_deg", "final_e_deg", "rms_e_deg",
                          "estimates"}  # fmt: skip
        assert x["final_e_deg"] == pytest.approx(list(_final(run)), abs=1e-9)
        assert x["estimates"] == (list(run.result.record[-1]) if run.trial else None)


def test_results_json_comparison_entry_lists_the_divergences(study: StudyResult) -> None:
    (case,) = study.comparisons
    lost = Divergence("mrac", 1, 0.25, 2, "lost")
    entry = tables._entry(ComparisonResult(**{**case.__dict__, "diverged": (lost,)}))
    assert entry["diverged"] == [
        {"controller": "mrac", "trial": 1, "t": 0.25, "joint": 2, "message": "lost"}
    ]
    assert all(entry[k] == [] for k in ("parameters", "truth", "initial", "lower", "upper"))


def test_jsonable_converts_nested_values() -> None:
    x = (np.array([1.0, 2.0]), {"a": np.float64(0.5)}, (np.array([3.0]),))
    assert tables._jsonable(x) == [[1.0, 2.0], {"a": 0.5}, [[3.0]]]
    assert type(tables._jsonable(np.float64(0.5))) is float
