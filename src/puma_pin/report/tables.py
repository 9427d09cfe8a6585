"""The study's tables: ``table.csv``, ``estimates.csv``, ``results.json``, ``table.md``,
``SUMMARY.md`` and ``RANKING.md``, each a pure function of the study's results.

``table.csv`` and ``estimates.csv`` are a contract other tools read: tidy, one row per
observation, header first, UTF-8, ``.`` as decimal point, the columns of :data:`TABLE_COLUMNS`
and :data:`ESTIMATE_COLUMNS`. A number is rounded to :data:`CSV_DIGITS` significant digits and
written in the shortest form that reads back as that rounded value (``1.311``, not the
``1.3109999999999997`` that ``1.15 * 1.14`` is in binary).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._table import format_table, num
from ..study import extensions, scenarios
from ..study.controllers import (
    TIMED_CLAIMS,
    chapter5_claims,
    comparison_results,
    overall_ranking,
    ranking,
)
from ..study.findings import Finding
from ..study.run import ComparisonResult, Result, StudyResult

__all__ = [
    "CSV_DIGITS",
    "ESTIMATE_COLUMNS",
    "TABLE_COLUMNS",
    "csv_number",
    "deg",
    "estimates_csv",
    "identification_entry",
    "ranking_markdown",
    "results_json",
    "summary_markdown",
    "table_csv",
    "table_markdown",
]

TABLE_COLUMNS = (
    "scenario",
    "variant",
    "controller",
    "trial",
    "joint",
    "max_abs_e_deg",
    "final_e_deg",
    "rms_e_deg",
)
ESTIMATE_COLUMNS = ("scenario", "variant", "trial", "parameter", "value", "lower", "upper")
CSV_DIGITS = 12
"""Significant digits of a number in the CSV files: far below any error the study measures,
above the last bits of rounding noise."""


def csv_number(x: float) -> str:
    """``x`` rounded to :data:`CSV_DIGITS` significant digits, in its shortest round-trip form.

    >>> csv_number(1.15 * 1.14), csv_number(-0.123456789012345), csv_number(2.0)
    ('1.311', '-0.123456789012', '2.0')
    """
    return repr(float(f"{x:.{CSV_DIGITS}g}"))


def _csv(columns: Sequence[str], rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: (csv_number(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


def table_csv(study: StudyResult) -> str:
    """``table.csv``: scenario, variant, controller, trial, joint and the three errors, deg."""
    return _csv(TABLE_COLUMNS, [row for r in study.results for row in r.table_rows()])


def estimates_csv(study: StudyResult) -> str:
    """``estimates.csv``: the adapted parameters after each trial (trial 0: the initial ones)."""
    return _csv(ESTIMATE_COLUMNS, [row for r in study.results for row in r.estimate_rows()])


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, np.floating):
        return float(x)
    return x


FINDING_FIELDS = ("key", "claim", "verdict", "measured", "reason")
"""What ``results.json`` keeps of a finding."""


def _entry(r: Result) -> dict[str, Any]:
    """A scenario's entry of ``results.json``."""
    adapted = ("parameters", "truth", "initial", "lower", "upper")
    if isinstance(r, ComparisonResult):  # each controller records its own estimates
        extra: dict[str, Any] = {k: [] for k in adapted}
        extra["diverged"] = [d.__dict__ for d in r.diverged]
    else:
        extra = {k: _jsonable(getattr(r, k)) for k in adapted}
    return {
        "scenario": r.scenario.name,
        "variant": r.scenario.variant,
        "settings": _jsonable(r.scenario.settings()),
        **extra,
        "runs": [
            {
                "controller": run.controller,
                "trial": run.trial,
                "max_abs_e_deg": run.max_abs_deg.tolist(),
                "final_e_deg": run.final_deg.tolist(),
                "rms_e_deg": run.rms_deg.tolist(),
                "estimates": (run.result.record[-1].tolist() if run.trial else None),
            }
            for run in r.runs
        ],
    }


def identification_entry(ident: extensions.OfflineIdentification) -> dict[str, Any]:
    """``results.json``'s ``identification``: the extension's settings, each path's numbers,
    the motor inertias beside the chapter's adaptive estimates, and the verdict."""
    return {
        "settings": dataclasses.asdict(ident.settings),
        "base_parameters": list(ident.labels),
        "truth": ident.truth.tolist(),
        "paths": [
            {
                "path": p.path,
                "condition": p.condition,
                "rank": p.rank,
                "data_condition": p.data_condition,
                "equations": p.equations,
                "estimate": p.estimate.tolist(),
                "std": p.std.tolist(),
                "error_pct": ident.errors_pct(p).tolist(),
                "median_error_pct": ident.median_error_pct(p),
                "well_identified": [m for m, ok in zip(ident.labels, p.well, strict=True) if ok],
                "im": p.im.tolist(),
                "im_std": p.im_std.tolist(),
            }
            for p in ident.paths
        ],
        "im_truth": ident.im_truth.tolist(),
        "adaptive": [
            {
                "scenario": a.scenario,
                "variant": a.variant,
                "parameters": list(a.parameters),
                "estimate": a.estimate.tolist(),
                "truth": a.truth.tolist(),
            }
            for a in ident.adapted
        ],
        "better": extensions.better_path(ident),
        "rule": extensions.BETTER_RULE,
    }


def results_json(
    study: StudyResult,
    findings: dict[str, list[Finding]],
    identification: extensions.OfflineIdentification | None = None,
) -> str:
    """``results.json``: every scenario's settings, runs and estimates, every finding, and the
    identification extension when it ran.

    Deterministic: two runs give the same text (no timings, no dates).
    """
    data: dict[str, Any] = {
        "units": {"errors": "deg", "estimates": "SI (kg m^2, kg, kg m)"},
        "scenarios": [_entry(r) for r in study.results],
        "findings": {
            variant: [{k: getattr(f, k) for k in FINDING_FIELDS} for f in fs]
            for variant, fs in findings.items()
        },
    }
    if identification is not None:
        data["identification"] = identification_entry(identification)
    return json.dumps(data, indent=1) + "\n"


def _scenario_table(r: Result) -> str:
    headers = ["controller", "trial"] + [
        f"joint {j + 1}\nmax / final / rms [deg]" for j in range(6)
    ]
    rows = []
    for run in r.runs:
        cells = [
            f"{mx:.3f} / {fi:+.3f} / {rm:.3f}"
            for mx, fi, rm in zip(run.max_abs_deg, run.final_deg, run.rms_deg, strict=True)
        ]
        rows.append([run.controller, str(run.trial), *cells])
    if isinstance(r, ComparisonResult):  # no shared estimates
        return format_table(headers, rows, markdown=True)
    est = r.estimates()
    est_headers = ["trial", *(f"{p}" for p in r.parameters)]
    est_rows = [[str(i), *(num(v, 5) for v in row)] for i, row in enumerate(est)]
    est_rows.append(["truth", *(num(v, 5) for v in r.truth)])
    est_rows.append(
        [
            "bounds",
            *(f"[{num(lo, 4)}, {num(hi, 4)}]" for lo, hi in zip(r.lower, r.upper, strict=True)),
        ]
    )
    return (
        format_table(headers, rows, markdown=True)
        + "\n\nestimates after each trial (trial 0: initial):\n\n"
        + format_table(est_headers, est_rows, markdown=True)
    )


def table_markdown(study: StudyResult) -> str:
    """``table.md``: per scenario, the errors of every run and joint and the estimates."""
    out = [
        "# Results table",
        "",
        "The thesis's Table 6.1 is not in its text; this is the table a run of `puma-pin study` "
        "measures. Errors `e = q_desired - q` in degrees over the trial, sampled at the 1 ms "
        "plant step; `final` is signed, at the end of the trial. Trial 0 is the non-adaptive "
        "computed-torque run. The same numbers, tidy: `table.csv`, `estimates.csv`.",
        "",
    ]
    for r in study.results:
        out += [f"## {r.scenario.name} / {r.scenario.variant}", "", r.scenario.description, ""]
        out += [_scenario_table(r), ""]
    return "\n".join(out)


def summary_markdown(study: StudyResult, findings: list[Finding]) -> str:
    """``SUMMARY.md``: the headline rows (the README quotes this text as it is)."""
    rows = []
    for s in scenarios.THESIS_SCENARIOS:
        r = study.get(s.name)
        if r is None:
            continue
        last = r.adaptive[-1]
        rows.append(
            [
                s.name,
                _fmt3(r.baseline.max_abs_deg),
                f"{last.trial}: {_fmt3(last.max_abs_deg)}",
                f"{r.baseline.final_deg[2]:+.2f} / {last.final_deg[2]:+.2f}",
                ", ".join(f"{v:.3f}" for v in r.estimates()[-1][:3]),
            ]
        )
    table = format_table(
        [
            "scenario",
            "computed torque\nmax |e| j1-3 [deg]",
            "adaptive, last trial\nmax |e| j1-3 [deg]",
            "j3 final e [deg]\nCT / adaptive",
            "Im1^, Im2^, Im3^\n[kg m^2]",
        ],
        rows,
        align="lllrl",
        markdown=True,
    )
    verdicts = format_table(
        ["finding", "verdict"], [[f.key, f.verdict] for f in findings], align="ll", markdown=True
    )
    return table + "\n\n" + verdicts + "\n"


def _fmt3(x: Any) -> str:
    return ", ".join(f"{v:.2f}" for v in np.asarray(x)[:3])


def deg(x: float) -> str:
    """An error in degrees for the rankings, ``-`` if there is none."""
    return "-" if not np.isfinite(x) else f"{x:.2f}"


def ranking_markdown(study: StudyResult) -> str:
    """``RANKING.md``: each case's order by max |e| j1-3 and the verdicts of the claims that
    do not rest on timings (the README quotes this text as it is; deterministic)."""
    results = comparison_results(study)
    rows = [
        [r.scenario.variant, ", ".join(f"{x.controller} {deg(x.max_abs_deg)}" for x in ranking(r))]
        for r in results
    ]
    overall = overall_ranking(results)
    rows.append(["mean rank", ", ".join(f"{name} {rank:.2f}" for name, rank in overall)])
    table = format_table(
        ["case", "controllers, best first: last trial's max |e| j1-3 [deg]"],
        rows,
        align="ll",
        markdown=True,
    )
    claims = [f for f in chapter5_claims(study) if f.key not in TIMED_CLAIMS]
    verdicts = format_table(
        ["chapter 5 claim", "verdict"],
        [[f.key, f.verdict] for f in claims],
        align="ll",
        markdown=True,
    )
    return table + "\n\n" + verdicts + "\n"
