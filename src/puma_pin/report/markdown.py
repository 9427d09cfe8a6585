"""``REPORT.md``: every finding beside the measured numbers, the settings the thesis leaves
open, the sensitivity of the conclusions, the extensions, the controller comparison, and the
figures. Every section formats what :mod:`puma_pin.study` computed and iterates over what it
declares; none names a scenario.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._table import format_table, num
from ..study import extensions, scenarios
from ..study.controllers import (
    CHAPTER5_SETTINGS,
    CRAIG,
    chapter5_claims,
    comparison_results,
    overall_ranking,
    ranking,
)
from ..study.findings import MAIN, NOT_RUN, Finding, on_bounds
from ..study.run import StudyResult
from ..study.scenarios import OPEN_SETTINGS, THESIS, VARIANTS
from .tables import deg

__all__ = ["controllers_markdown", "identification_markdown", "report_markdown"]


def _findings_table(fs: list[Finding]) -> str:
    return format_table(
        ["finding", "verdict", "measured"],
        [[f.key, f"**{f.verdict}**", f.measured] for f in fs],
        align="lll",
        markdown=True,
    )


def _run_summary(study: StudyResult, command: str | None) -> list[str]:
    """What this run was: the command, how many scenario runs, whether it was reduced."""
    thesis_trials = {
        (s.name, s.variant): s.trials for s in (*scenarios.THESIS_SCENARIOS, *scenarios.EXTENSIONS)
    }
    reduced = [
        r.key
        for r in study.results
        if r.key in thesis_trials and r.scenario.trials < thesis_trials[r.key]
    ]
    missing = [s.name for s in scenarios.THESIS_SCENARIOS if study.get(s.name) is None]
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
    for s in scenarios.THESIS_SCENARIOS:
        r = study.get(s.name)
        if r is None:
            continue
        est = r.estimates()[-1]
        side = {p: f" ({where} bound)" for p, where, _ in on_bounds(r)}
        cells = [
            f"{v:.4f}{side.get(p, '')}" for p, v in zip(r.parameters[:3], est[:3], strict=True)
        ]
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
    thesis = findings[THESIS][: len(MAIN)]
    variants = [v for v in VARIANTS if v.name in findings and v.sensitivity]
    if not variants:
        return ["No sensitivity variant was run (`--no-sensitivity`).", ""]
    rows = [[THESIS, "the thesis's settings", *(f.verdict for f in thesis)]]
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
    identification: extensions.OfflineIdentification | None = None,
) -> str:
    """``REPORT.md``: every finding beside the measured numbers, the open settings, the
    sensitivity of the conclusions, the extensions (with ``identification``, the offline
    identification's section), and the figures."""
    thesis = findings[THESIS]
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
    if identification is not None:
        out += identification_markdown(identification)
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
    lines = extensions.load_estimation(study)
    if lines:
        met = extensions.goal_met(study)
        rows = [
            [
                x.case,
                x.label,
                f"{np.max(np.abs(x.result.baseline.final_deg)):.3f}",
                f"{extensions.worst_final(x.result, extensions.GOAL_TRIAL):.3f}",
            ]
            for x in lines
        ]
        out += [
            "### Load estimation",
            "",
            "Craig's scheme adapting the payload's mass `m6` and first moment `MZ6` through the "
            "Pinocchio model's regressor, with all six motor inertias, against the thesis's "
            "Im1-Im3 scheme (Gamma by one stated rule: `puma_pin.study.scenarios`). Goal: final "
            f"error under {extensions.GOAL_DEG:g} deg on every joint by trial "
            f"{extensions.GOAL_TRIAL} at {extensions.GOAL_CASE}: "
            + {True: "**met**.", False: "**not met**.", None: "not run."}[met],
            "",
            format_table(
                [
                    "load",
                    "adapted",
                    "computed torque\nmax |final e| [deg]",
                    f"trial {extensions.GOAL_TRIAL}\nmax |final e| [deg]",
                ],
                rows,
                markdown=True,
            ),
            "",
        ]
    rows = [
        [
            x.case,
            x.label,
            f"{np.max(x.result.baseline.max_abs_deg[:3]):.3f}",
            f"{np.max(x.result.adaptive[-1].max_abs_deg[:3]):.3f}",
        ]
        for case in extensions.no_acceleration(study).values()
        for x in case
    ]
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
    paths = extensions.excitation(study)
    if paths:
        rows = [
            [
                x.result.scenario.variant,
                num(x.smallest, 4),
                num(x.condition, 4),
                f"{x.errors_pct[-1]:.2f}",
                "-" if x.first_within is None else str(x.first_within),
            ]
            for x in paths
        ]
        quintics = [
            x.result.scenario.path_duration for x in paths if x.result.scenario.path == "quintic"
        ]
        trials = {len(x.errors_pct) - 1 for x in paths}
        alike = all(abs(x.condition - 1.0) < 1e-6 for x in paths)
        out += [
            "### Persistent excitation",
            "",
            "The convergence scenario (exact model but Im1-Im3 +10 %)"
            + (f" on quintics of {min(quintics):g} to {max(quintics):g} s and" if quintics else "")
            + " on a path designed to excite the motor inertias (0.1 -> 1.1 -> 0.1 rad in "
            "0.5 s). `int W^T W dt` with the thesis's `W = diag(qdd1, qdd2, qdd3)` along the "
            "desired path; "
            + (
                "its condition number is 1 on these paths (every joint moves alike), so "
                "excitation is its size."
                if alike
                else "its smallest eigenvalue and condition number per path:"
            ),
            "",
            format_table(
                [
                    "path",
                    "smallest eigenvalue\n[rad^2/s^3]",
                    "condition\nnumber",
                    "largest error\nafter trial "
                    + (f"{trials.pop()}" if len(trials) == 1 else "the last")
                    + " [%]",
                    f"first trial\nwithin {100 * extensions.WITHIN:g} %",
                ],
                rows,
                markdown=True,
            ),
            "",
        ]
    return out


def _im_cell(value: float, truth: float) -> str:
    return f"{value:.4g} ({100 * (value - truth) / truth:+.1f} %)"


def identification_markdown(ident: extensions.OfflineIdentification) -> list[str]:
    """The offline identification's section: what was measured, each path's numbers, the
    motor inertias beside the chapter's adaptive estimates, and the verdict by its rule."""
    s = ident.settings
    r = len(ident.labels)
    rows = [
        [
            p.path,
            f"{p.condition:.3g}",
            f"{p.rank} of {r}",
            f"{p.data_condition:.3g}",
            str(p.equations),
            f"{int(p.well.sum())} of {r}",
            f"{ident.median_error_pct(p):.3g}",
        ]
        for p in ident.paths
    ]
    ims = [f"Im{j}" for j in range(1, 7)]
    im_rows = [["truth", "-", *(f"{v:.4g}" for v in ident.im_truth)]]
    for p in ident.paths:
        im_rows.append(
            [f"identified, {p.path}", "WLS", *map(_im_cell, p.im, ident.im_truth)]
        )  # fmt: skip
    for a in ident.adapted:
        got = dict(zip(a.parameters, zip(a.estimate, a.truth, strict=True), strict=True))
        im_rows.append(
            [
                f"adaptive, {a.scenario} / {a.variant}",
                "last trial",
                *(_im_cell(*got[m]) if m in got else "-" for m in ims),
            ]
        )
    better = extensions.better_path(ident)
    well = {
        p.path: [m for m, ok in zip(ident.labels, p.well, strict=True) if ok] for p in ident.paths
    }
    return [
        "### Offline identification",
        "",
        "The base parameters identified from simulated measurements (`puma_pin.identify`), "
        "on the thesis's quintic path and on an exciting Fourier path, beside the chapter's "
        "adaptive estimates. The plant is AKB86 with the thesis's friction, under computed "
        f"torque on AKB86 +{100 * s.bias:g} %; encoder {s.encoder:g} rad, torque noise "
        f"{100 * s.torque_noise:g} % of each joint's range; one {s.record:g} s record at 1 kHz "
        f"per path, at rest for the first {s.lead:g} s. The Fourier path ({s.harmonics} "
        f"harmonics, period {s.record - 2 * s.lead:g} s) is optimised for cond(Y_b) within the "
        "arm's joint limits and the quintic's own peak speed and acceleration. Positions "
        f"filtered at {s.cutoff:g} Hz, the regression decimated by {s.factor} (the same filter "
        f"on both sides), equations slower than {s.speed:g} rad/s dropped (at rest and at "
        "reversals the friction is not `coulomb sign(qd)`); weighted least squares.",
        "",
        format_table(
            [
                "path",
                "cond(Y_b)\non the path",
                "rank",
                "cond of the data\n(columns scaled)",
                "equations\nused",
                f"well identified\n(rel. std < {extensions.WELL_IDENTIFIED:g} %)",
                "median |error|\n[%]",
            ],
            rows,
            align="l" + "r" * 6,
            markdown=True,
        ),
        "",
        *(
            f"Well identified on the {name} path: {', '.join(labels) or 'none'}."
            for name, labels in well.items()
        ),
        "",
        "Motor inertias [kg m^2] (error against the truth). Im3-Im6 are base parameters by "
        "themselves; Im1 and Im2 are identifiable only inside ZZ1R and ZZ2R, so their values "
        "here take the rest of those combinations at the truth (the links known, as the "
        "adaptive scheme assumes).",
        "",
        format_table(["estimate", "how", *ims], im_rows, align="ll" + "r" * 6, markdown=True),
        "",
        f"Rule: {extensions.BETTER_RULE}. Verdict: "
        + (
            f"**the {better} path identifies better**."
            if better is not None
            else "**neither path identifies clearly better**."
        ),
        "",
    ]


def _us(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{x:.0f}"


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
            ["controller(s)", "setting", "choice", "rule"],
            [list(row) for row in CHAPTER5_SETTINGS],
            align="llll",
            markdown=True,
        ),
        "",
    ]
    for r in results:
        rows = [
            [
                str(x.rank), x.controller, str(x.trials), deg(x.max_abs_deg),
                deg(x.final_abs_deg), deg(x.rms_torque), _us(x.update_us), x.status,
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
        f"{overall[0][0]}'s; Craig's scheme (`{CRAIG}`) ranks {place.get(CRAIG, '-')} of "
        f"{len(overall)}."
    ]
    for r in results:
        ranked = ranking(r)
        best = ranked[0]
        craig = next(x for x in ranked if x.controller == CRAIG)
        if best.controller != CRAIG:
            lines.append(
                f"On {r.scenario.variant}, {best.controller} ends trial {best.trials} at "
                f"{deg(best.max_abs_deg)} deg against Craig's {deg(craig.max_abs_deg)} deg."
            )
    out += [
        " ".join(lines),
        "",
        "Not tested here: Dubowsky & DesForges' assumption of slowly varying effective masses "
        "(no case varies them faster than this path does), and the proofs themselves.",
        "",
    ]
    return out
