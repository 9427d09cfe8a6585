"""The study's files: tables (CSV, Markdown, JSON), figures and ``REPORT.md``.

:func:`write_study` renders everything into a temporary folder inside ``out``, then moves each
file into place (an atomic rename per file), so an interrupted or failed run leaves the previous
files as they were; files in ``out`` that the study does not write are never touched.

``table.csv`` and ``estimates.csv`` are a contract other tools read: tidy, one row per
observation, header first, UTF-8, ``.`` as decimal point, the columns of :data:`TABLE_COLUMNS`
and :data:`ESTIMATE_COLUMNS`. A number is rounded to :data:`CSV_DIGITS` significant digits and
written in the shortest form that reads back as that rounded value (``1.311``, not the
``1.3109999999999997`` that ``1.15 * 1.14`` is in binary).
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import OutputError, move_into_place, output_target
from .._table import format_table, num
from ..study.controllers import (
    CHAPTER5_SETTINGS,
    TIMED_CLAIMS,
    chapter5_claims,
    comparison_results,
    overall_ranking,
    ranking,
)
from ..study.findings import CHECKS, MAIN, NOT_RUN, Finding, check_all, excitation_gramian
from ..study.run import ScenarioResult, StudyResult
from ..study.scenarios import EXTENSIONS, OPEN_SETTINGS, THESIS_SCENARIOS, VARIANTS
from . import figures

__all__ = [
    "CSV_DIGITS",
    "ESTIMATE_COLUMNS",
    "FILES",
    "FOLDERS",
    "TABLE_COLUMNS",
    "controllers_markdown",
    "csv_number",
    "estimates_csv",
    "ranking_markdown",
    "report_markdown",
    "results_json",
    "summary_markdown",
    "table_csv",
    "table_markdown",
    "write_study",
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


def results_json(study: StudyResult, findings: dict[str, list[Finding]]) -> str:
    """``results.json``: every scenario's settings, runs and estimates, and every finding.

    Deterministic: two runs give the same text (no timings, no dates).
    """
    scenarios = []
    for r in study.results:
        scenarios.append(
            {
                "scenario": r.scenario.name,
                "variant": r.scenario.variant,
                "settings": _jsonable(r.scenario.settings()),
                "parameters": list(r.parameters),
                "truth": r.truth.tolist(),
                "initial": r.initial.tolist(),
                "lower": r.lower.tolist(),
                "upper": r.upper.tolist(),
                **(
                    {"diverged": [d.__dict__ for d in r.diverged]}
                    if r.scenario.name == "controllers"
                    else {}
                ),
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
        )
    data = {
        "units": {"errors": "deg", "estimates": "SI (kg m^2, kg, kg m)"},
        "scenarios": scenarios,
        "findings": {variant: [f.__dict__ for f in fs] for variant, fs in findings.items()},
    }
    return json.dumps(data, indent=1) + "\n"


def _scenario_table(r: ScenarioResult) -> str:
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
    if not r.parameters:  # the controllers family: no shared estimates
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
    for name in ("convergence", "no-load", "half-load", "full-load", "friction", "inaccurate-load"):
        r = study.get(name)
        if r is None:
            continue
        last = r.adaptive[-1]
        rows.append(
            [
                name,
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


def _findings_table(fs: list[Finding]) -> str:
    return format_table(
        ["finding", "verdict", "measured"],
        [[f.key, f"**{f.verdict}**", f.measured] for f in fs],
        align="lll",
        markdown=True,
    )


def _run_summary(study: StudyResult, command: str | None) -> list[str]:
    """What this run was: the command, how many scenario runs, whether it was reduced."""
    thesis_trials = {(s.name, s.variant): s.trials for s in (*THESIS_SCENARIOS, *EXTENSIONS)}
    reduced = [
        r.key
        for r in study.results
        if r.key in thesis_trials and r.scenario.trials < thesis_trials[r.key]
    ]
    missing = [s.name for s in THESIS_SCENARIOS if study.get(s.name) is None]
    variants = sorted({r.scenario.variant for r in study.results} & {v.name for v in VARIANTS})
    lines = [
        f"This run: `{command or 'puma-pin study'}`: {len(study.results)} scenario runs; "
        + (
            f"**reduced**: at most {min(r.scenario.trials for r in study.results)} trial(s) per "
            "scenario, so verdicts that compare trials are weaker or not run; "
            if reduced
            else "the thesis's trials; "
        )
        + (f"thesis scenarios left out: {', '.join(missing)}; " if missing else "")
        + (f"{len(variants)} sensitivity variants." if variants else "no sensitivity variant."),
        "",
    ]
    return lines


def _estimates_table(study: StudyResult) -> list[str]:
    rows = []
    for s in THESIS_SCENARIOS:
        r = study.get(s.name)
        if r is None or not r.parameters:
            continue
        est = r.estimates()[-1]
        cells = []
        for v, lo, hi in zip(est[:3], r.lower[:3], r.upper[:3], strict=True):
            flag = (
                " (lower bound)"
                if np.isclose(v, lo)
                else " (upper bound)"
                if np.isclose(v, hi)
                else ""
            )
            cells.append(f"{v:.4f}{flag}")
        rows.append([s.name, *cells, ", ".join(f"{t:.3f}" for t in r.truth[:3])])
    if not rows:
        return []
    return [
        "## Estimates after the last trial",
        "",
        "An estimate on a bound stops adapting (the projection of the discrete update).",
        "",
        format_table(
            ["scenario", "Im1^\n[kg m^2]", "Im2^\n[kg m^2]", "Im3^\n[kg m^2]", "truth\n[kg m^2]"],
            rows,
            align="lllll",
            markdown=True,
        ),
        "",
    ]


def _sensitivity(findings: dict[str, list[Finding]]) -> list[str]:
    thesis = findings["thesis"][: len(MAIN)]
    variants = [v for v in VARIANTS if v.name in findings and v.sensitivity]
    if not variants:
        return ["No sensitivity variant was run (`--no-sensitivity`).", ""]
    rows = [["thesis", "the thesis's settings", *(f.verdict for f in thesis)]]
    rows += [[v.name, v.description, *(f.verdict for f in findings[v.name])] for v in variants]
    out = [
        format_table(
            ["variant", "what it changes", *(f.key for f in thesis)],
            rows,
            align="l" * (2 + len(MAIN)),
            markdown=True,
        ),
        "",
    ]
    judged = [f for f in thesis if f.verdict != NOT_RUN]
    survive = [
        f.key
        for f in judged
        if all(findings[v.name][thesis.index(f)].verdict in (f.verdict, NOT_RUN) for v in variants)
    ]
    out += [
        "Verdicts no variant changes: " + (", ".join(survive) if survive else "none") + ".",
        "",
    ]
    changed = [
        (v, k, f)
        for v in variants
        for k, f in enumerate(findings[v.name])
        if f.verdict not in (thesis[k].verdict, NOT_RUN) and thesis[k].verdict != NOT_RUN
    ]
    if changed:
        out += ["Where a variant changes a verdict, what it measured:", ""]
        out += [
            f"* **{v.name}**, {f.key}: {thesis[k].verdict} -> **{f.verdict}**: {f.measured}."
            for v, k, f in changed
        ]
        out += [""]
    return out


def report_markdown(
    study: StudyResult,
    findings: dict[str, list[Finding]],
    figure_names: Sequence[str],
    animation_names: Sequence[str] = (),
    command: str | None = None,
) -> str:
    """``REPORT.md``: every finding beside the measured numbers, the open settings, the
    sensitivity of the conclusions, the extensions, and the figures."""
    thesis = findings["thesis"]
    out = [
        "# The thesis's chapter 6, reproduced and extended",
        "",
        "Written by `puma-pin study`: every number below is computed by this run; nothing is "
        "tuned to agree. Settings are the thesis's (the explicit model as plant and controller, "
        "+10 % inertial constants in the controller, kp = 100, kv = 20, psi = 8, 1 ms plant, "
        "5 ms controller, the thesis's integrator, Im1-Im3 adapted within -10 % / +15 % from "
        "+10 %, every joint 0.1 -> 1.1 rad in 0.5 s). Verdicts follow the rule stated with "
        "each finding. Errors are in degrees; trial 0 is non-adaptive computed torque.",
        "",
        *_run_summary(study, command),
        "## Findings",
        "",
        _findings_table(thesis),
        "",
    ]
    for f in thesis:
        out += [
            f"### {f.key}: {f.verdict}",
            "",
            f"*Thesis:* {f.claim}.",
            "",
            f"*Measured:* {f.measured}.",
            "",
        ]
        if f.reason:
            out += [f"*Why, and the rule:* {f.reason}", ""]
    out += [
        "## Settings the thesis leaves open",
        "",
        "Each is a named field of `puma_pin.study.scenarios.Scenario`; the sensitivity section "
        "measures the alternative.",
        "",
        format_table(
            ["setting", "choice", "the thesis's words", "variant"],
            [list(row) for row in OPEN_SETTINGS],
            align="llll",
            markdown=True,
        ),
        "",
        "## Sensitivity: which conclusions survive",
        "",
        "Findings 1-5 under each variant (a variant changes one setting; the scenarios it does "
        "not cover keep the thesis's settings).",
        "",
    ]
    out += _sensitivity(findings)
    out += _estimates_table(study)
    out += _extensions(study)
    out += controllers_markdown(study)
    out += ["## Figures", ""]
    out += [f"![{name}](figures/{name})" for name in figure_names]
    if animation_names:
        out += [
            "",
            "## Animations",
            "",
            "Self-contained pages (open offline in a browser): the non-adaptive run and the last "
            "adaptive trial of each scenario.",
            "",
        ]
        out += [f"* [{name}](animations/{name})" for name in animation_names]
    out += [
        "",
        "## Reproduce",
        "",
        f"    {command or 'puma-pin study --out results'}",
        "",
    ]
    return "\n".join(out) + "\n"


def _extensions(study: StudyResult) -> list[str]:
    out = ["## Beyond the thesis", ""]
    rows = []
    for case in ("half-load", "full-load"):
        thesis, est = study.get(case), study.get("load-estimation", case)
        if thesis is None or est is None:
            continue
        for r, scheme in ((thesis, "Im1-Im3 (thesis)"), (est, "Im1-Im6, m6, MZ6")):
            worst = np.max(np.abs(r.adaptive[min(4, len(r.adaptive) - 1)].final_deg))
            rows.append(
                [case, scheme, f"{np.max(np.abs(r.baseline.final_deg)):.3f}", f"{worst:.3f}"]
            )
    if rows:
        full = study.get("load-estimation", "full-load")
        met = (
            full is not None
            and len(full.adaptive) >= 5
            and float(np.max(np.abs(full.adaptive[4].final_deg))) < 0.5
        )
        out += [
            "### Load estimation",
            "",
            "Craig's scheme adapting the payload's mass `m6` and first moment `MZ6` through the "
            "Pinocchio model's regressor, with all six motor inertias, against the thesis's "
            "Im1-Im3 scheme (Gamma by one stated rule: `puma_pin.study.scenarios`). Goal: final "
            "error under 0.5 deg on every joint by trial 5 at full load: "
            + ("**met**." if met else "**not met**."),
            "",
            format_table(
                [
                    "load",
                    "adapted",
                    "computed torque\nmax |final e| [deg]",
                    "trial 5\nmax |final e| [deg]",
                ],
                rows,
                markdown=True,
            ),
            "",
        ]
    rows = []
    for case in ("no-load", "friction", "full-load"):
        for res, label in (
            (study.get(case), "Craig, measured acceleration"),
            (
                study.get("no-acceleration", f"{case}/craig-differenced"),
                "Craig, differenced 1e-4 rad encoder",
            ),
            (study.get("no-acceleration", f"{case}/slotine-li"), "Slotine & Li (no acceleration)"),
        ):
            if res is not None:
                rows.append(
                    [
                        case,
                        label,
                        f"{np.max(res.baseline.max_abs_deg[:3]):.3f}",
                        f"{np.max(res.adaptive[-1].max_abs_deg[:3]):.3f}",
                    ]
                )
    if rows:
        out += [
            "### Adaptation without measured acceleration",
            "",
            "Slotine & Li's law needs only the desired acceleration; its gains by the stated rule "
            "(Lambda = kv / 2, K_D = (kv / 2) D^, Gamma = Craig's / D^_ii at the start). Craig's "
            "scheme is also run with W from twice-differenced, quantised encoder positions.",
            "",
            format_table(
                [
                    "case",
                    "scheme",
                    "computed torque\nmax |e| j1-3 [deg]",
                    "last trial\nmax |e| j1-3 [deg]",
                ],
                rows,
                markdown=True,
            ),
            "",
        ]
    rs = [r for r in study.results if r.scenario.name == "excitation"]
    if rs:
        rows = []
        for r in rs:
            g = excitation_gramian(r)
            eig = np.linalg.eigvalsh(g)
            err = np.max(np.abs(r.estimates() - r.truth) / r.truth, axis=1) * 100
            within = next((i for i, e in enumerate(err) if e < 5.0), None)
            rows.append(
                [
                    r.scenario.variant,
                    num(eig[0], 4),
                    num(eig[-1] / eig[0], 4),
                    f"{err[-1]:.2f}",
                    "-" if within is None else str(within),
                ]
            )
        out += [
            "### Persistent excitation",
            "",
            "The convergence scenario (exact model but Im1-Im3 +10 %) on quintics of 0.25 to 2 s "
            "and on a path designed to excite the motor inertias (0.1 -> 1.1 -> 0.1 rad in "
            "0.5 s). `int W^T W dt` with the thesis's `W = diag(qdd1, qdd2, qdd3)` along the "
            "desired path; its condition number is 1 on these paths (every joint moves alike), "
            "so excitation is its size.",
            "",
            format_table(
                [
                    "path",
                    "smallest eigenvalue\n[rad^2/s^3]",
                    "condition\nnumber",
                    "largest error\nafter trial 5 [%]",
                    "first trial\nwithin 5 %",
                ],
                rows,
                markdown=True,
            ),
            "",
        ]
    return out


def _us(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.0f}"


def _deg(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.2f}"


def controllers_markdown(study: StudyResult) -> list[str]:
    """``REPORT.md``'s section on the ``controllers`` family: the ranking of every case, the
    overall ranking, and the thesis's chapter-5 claims beside what the run measured."""
    results = comparison_results(study)
    if not results:
        return []
    out = [
        "## The thesis's chapter 5, tested: every controller on the same study",
        "",
        "Chapter 5 reviews the adaptive schemes before Craig's and argues for his on stability "
        "grounds, but simulates only computed torque and Craig's scheme. Here every controller "
        "it reviews runs the same cases (the thesis's settings: the explicit model as plant, "
        "the controller model's inertial constants +10 %, the 0.5 s quintic, a 5 ms "
        "controller), 5 repeated trials each, learned state carried over. Each gets the same "
        "controller model; the thesis's kp = 100, kv = 20 is every scheme's target closed loop "
        "(a double pole at -10), and every setting its paper leaves open is fixed once by a "
        "rule stated in its module (`puma_pin.control.mrac`, `.self_tuning`, `.perturbation`; "
        "PD and PID: `puma_pin.study.run.compared_controllers`). Ranked by the last trial's "
        "max |e| over joints 1-3; RMS torque over the six joints; the cost of one update is "
        "the mean wall-clock time in this run (Python, so a relative measure). Every "
        "adaptive controller runs trials 1-5; PD, PID and computed torque, which learn nothing "
        "from trial to trial, run once, as trial 0.",
        "",
        format_table(
            ["controllers", "setting", "choice", "rule"],
            [list(row) for row in CHAPTER5_SETTINGS],
            align="llll",
            markdown=True,
        ),
        "",
    ]
    for r in results:
        rows = [
            [
                str(x.rank), x.controller, str(x.trials), _deg(x.max_abs_deg),
                _deg(x.final_abs_deg), _deg(x.rms_torque), _us(x.update_us), x.status,
            ]
            for x in ranking(r)
        ]  # fmt: skip
        out += [
            f"### {r.scenario.variant}",
            "",
            format_table(
                [
                    "rank", "controller", "trials", "max |e| j1-3\n[deg]",
                    "final |e| j1-3\n[deg]", "RMS torque\n[N m]", "cost\n[us/update]",
                    "status",
                ],
                rows,
                align="rlrrrrrl",
                markdown=True,
            ),
            "",
        ]  # fmt: skip
    overall = overall_ranking(results)
    out += [
        "### Overall",
        "",
        "Mean rank over the cases: "
        + ", ".join(f"{k + 1}. {name} ({rank:.2f})" for k, (name, rank) in enumerate(overall))
        + ".",
        "",
        "### The chapter's claims",
        "",
    ]
    claims = chapter5_claims(study)
    out += [_findings_table(claims), ""]
    for f in claims:
        out += [f"*{f.key}: {f.verdict}.* Thesis: {f.claim}. {f.reason}", ""]
    place = {name: k + 1 for k, (name, _) in enumerate(overall)}
    lines = [
        f"Beside the stability argument, the tracking: the best mean rank is "
        f"{overall[0][0]}'s; Craig's scheme (`adaptive`) ranks {place.get('adaptive', '-')} of "
        f"{len(overall)}."
    ]
    for r in results:
        ranked = ranking(r)
        best = ranked[0]
        craig = next(x for x in ranked if x.controller == "adaptive")
        if best.controller != "adaptive":
            lines.append(
                f"On {r.scenario.variant}, {best.controller} ends trial {best.trials} at "
                f"{_deg(best.max_abs_deg)} deg against Craig's {_deg(craig.max_abs_deg)} deg."
            )
    out += [
        " ".join(lines),
        "",
        "Not tested here: Dubowsky & DesForges' assumption of slowly varying effective masses "
        "(no case varies them faster than this path does), and the proofs themselves.",
        "",
    ]
    return out


def ranking_markdown(study: StudyResult) -> str:
    """``RANKING.md``: each case's order by max |e| j1-3 and the verdicts of the claims that
    do not rest on timings (the README quotes this text as it is; deterministic)."""
    results = comparison_results(study)
    rows = [
        [r.scenario.variant, ", ".join(f"{x.controller} {_deg(x.max_abs_deg)}" for x in ranking(r))]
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


def _figures(study: StudyResult, folder: Path) -> list[str]:
    """Draw every figure whose results are present; returns the file names."""
    made: list[Path] = [figures.path_figure(folder / "path.png")]
    conv = study.get("convergence")
    if conv is not None:
        made.append(figures.convergence_figure(conv, folder / "convergence.png"))
    for name in ("no-load", "half-load", "full-load", "friction", "inaccurate-load"):
        r = study.get(name)
        if r is not None:
            made.append(figures.error_figure(r, folder / f"error_{name}.png"))
    loads = [
        r for n in ("half-load", "full-load", "inaccurate-load") if (r := study.get(n)) is not None
    ]
    if loads:
        made.append(figures.estimates_figure(loads, folder / "estimates_loads.png"))
    if study.get("load-estimation", "full-load") is not None:
        made.append(figures.load_estimation_figure(study, folder / "load_estimation.png"))
    if any(r.scenario.name == "no-acceleration" for r in study.results):
        made.append(figures.no_acceleration_figure(study, folder / "no_acceleration.png"))
    if any(r.scenario.name == "excitation" for r in study.results):
        made.append(figures.excitation_figure(study, folder / "excitation.png"))
    for r in comparison_results(study):
        made.append(figures.comparison_figure(r, folder / f"controllers_{r.scenario.variant}.png"))
    return [p.name for p in made]


def all_findings(study: StudyResult) -> dict[str, list[Finding]]:
    """Every check under the thesis's settings, findings 1-5 under every variant that ran."""
    out = {"thesis": check_all(study, "thesis", CHECKS)}
    ran = {r.scenario.variant for r in study.results}
    for v in VARIANTS:
        if v.name in ran and v.sensitivity:
            out[v.name] = check_all(study, v.name, MAIN)
    return out


def run_file_name(r: ScenarioResult, controller: str, trial: int) -> str:
    """``runs/``'s name of one trial's saved result, e.g. ``no-load--thesis--adaptive-3.npz``."""
    variant = r.scenario.variant.replace("/", "--")
    return f"{r.scenario.name}--{variant}--{controller}-{trial}.npz"


def _animations(study: StudyResult, folder: Path) -> list[str]:
    """One page per scenario (thesis settings and extensions): the non-adaptive run beside the
    last adaptive trial, the plant's payload drawn."""
    from .animation import animate

    names = []
    for r in study.results:
        if r.scenario.variant != "thesis" and r.scenario.name not in (
            "load-estimation",
            "no-acceleration",
            "excitation",
        ):
            continue
        last = r.adaptive[-1]
        name = run_file_name(r, "animation", last.trial).replace(
            f"--animation-{last.trial}.npz", ".html"
        )
        animate(
            [r.baseline.result, last.result],
            folder / name,
            labels=["computed torque", f"{last.controller}, trial {last.trial}"],
            payload=r.scenario.payload,
            title=f"{r.scenario.name} / {r.scenario.variant}: {r.scenario.description}",
        )
        names.append(name)
    return names


FILES = (
    "REPORT.md",
    "SUMMARY.md",
    "RANKING.md",
    "table.csv",
    "estimates.csv",
    "table.md",
    "results.json",
)
"""The files :func:`write_study` writes at the top of its folder (RANKING.md with chapter 5's
comparison)."""
FOLDERS = ("figures", "runs", "animations")
"""The folders it writes into (with figures, saved runs, animations)."""


def write_study(
    study: StudyResult,
    out: str | Path,
    with_figures: bool = True,
    save_runs: bool = False,
    animations: bool = False,
    command: str | None = None,
) -> list[Path]:
    """Write the study's files into ``out``; returns the paths written.

    Parameters
    ----------
    study : StudyResult
    out : path
        The folder (created if missing). Files the study does not write are left alone.
    with_figures : bool
        Draw the figures (``figures/*.png``).
    save_runs : bool
        Also save every trial's :class:`~puma_pin.sim.simulate.SimulationResult` as
        ``runs/<scenario>--<variant>--<controller>-<trial>.npz`` (about 0.1 MB each).
    command : str, optional
        The command that made the run, quoted in ``REPORT.md``.
    animations : bool
        Also write ``animations/<scenario>--<variant>.html``, one 3-D page per scenario (needs
        the ``viz`` extra), linked from ``REPORT.md``.

    Raises
    ------
    OutputError
        If ``out`` cannot be written, or a file it would replace is a folder, device, FIFO or
        socket (checked before any file is moved); the previous files are then untouched.
    """
    target = Path(out)
    try:
        target.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".puma-pin-study-", dir=target))
    except OSError as exc:
        raise OutputError(target, exc.strerror or str(exc)) from exc
    try:
        findings = all_findings(study)
        names = _figures(study, staging / "figures") if with_figures else []
        pages = _animations(study, staging / "animations") if animations else []
        files = {
            "table.csv": table_csv(study),
            "estimates.csv": estimates_csv(study),
            "table.md": table_markdown(study),
            "results.json": results_json(study, findings),
            "SUMMARY.md": summary_markdown(study, findings["thesis"]),
            **({"RANKING.md": ranking_markdown(study)} if comparison_results(study) else {}),
            "REPORT.md": report_markdown(study, findings, names, pages, command),
        }
        for name, text in files.items():
            (staging / name).write_text(text, encoding="utf-8")
        if save_runs:
            for r in study.results:
                for run in r.runs:
                    run.result.save(staging / "runs" / run_file_name(r, run.controller, run.trial))
        mask = os.umask(0)
        os.umask(mask)
        sources = sorted(p for p in staging.rglob("*") if p.is_file())
        written = [target / src.relative_to(staging) for src in sources]
        for dest in written:
            output_target(dest)  # a FIFO, device or folder in the way: refused before any move
        for src, dest in zip(sources, written, strict=True):
            os.chmod(src, 0o666 & ~mask)
            move_into_place(src, dest)
        return written
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(target, exc.strerror or str(exc)) from exc
    finally:
        shutil.rmtree(staging, ignore_errors=True)
