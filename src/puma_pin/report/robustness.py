"""The robustness sweep for people: markdown tables and a histogram figure.

The numbers come from :mod:`puma_pin.study.robustness`; errors are shown in degrees. Any number
of controllers: one column of the summary, one block of rows of the detail, one histogram series
each.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._table import format_table
from ..dynamics.explicit import INERTIAL
from ..study.robustness import ControllerRuns, RobustnessResult, summary_rows

__all__ = ["format_robustness", "robustness_figure"]

_COLOURS = {"computed-torque": "tab:orange", "adaptive": "tab:blue"}
_OTHERS = ("tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray",
           "tab:olive", "tab:cyan")  # fmt: skip


def _how(run: ControllerRuns) -> str:
    """How a controller ran, in words: ``adaptive (trial 5 of 5, state carried over)``."""
    if run.trials == 1:
        return f"{run.name} (one run)"
    return f"{run.name} (trial {run.trials} of {run.trials}, state carried over)"


def format_robustness(result: RobustnessResult) -> str:
    """Markdown: max |e| p95 per joint with one column per controller, then per controller and
    joint max |e| (median, 95th percentile, worst) and the signed final e (5th percentile,
    median, 95th percentile), degrees."""
    s = result.settings
    ok = result.ok
    runs = result.runs
    sensing = s.sensing
    how = ", ".join(_how(r) for r in runs[:-1]) + (" against " if len(runs) > 1 else "")
    lines = [
        f"# Robustness: {s.samples} arms, {s.label}, payload {s.payload:g} kg, seed {s.seed}",
        "",
        f"Thesis path, {how}{_how(runs[-1])}"
        + (
            ""
            if sensing.exact
            else f"; sensed: positions to {sensing.encoder_resolution:g} rad, "
            f"{sensing.velocity} velocity"
        )
        + f"; {int(ok.sum())} of {s.samples} arms ran to the end under every controller "
        f"(stopped: {', '.join(f'{r.name} {int(np.sum(r.status != 0))}' for r in runs)}).",
        "",
    ]
    rows = summary_rows(result)
    p95 = {(r["controller"], r["joint"]): r["max_p95"] for r in rows}
    lines += [
        "max |e| 95th percentile over the arms, deg:",
        "",
        format_table(
            ["joint", *(r.name for r in runs)],
            [[str(j), *(f"{p95[r.name, j]:.4f}" for r in runs)] for j in range(1, 7)],
            align="l" + "r" * len(runs),
            markdown=True,
        ),
        "",
        format_table(
            [
                "controller",
                "joint",
                "max |e| median\n[deg]",
                "max |e| p95\n[deg]",
                "max |e| worst\n[deg]",
                "final e p5\n[deg]",
                "final e median\n[deg]",
                "final e p95\n[deg]",
            ],
            [
                [
                    str(r["controller"]),
                    str(r["joint"]),
                    f"{r['max_median']:.4f}",
                    f"{r['max_p95']:.4f}",
                    f"{r['max_worst']:.4f}",
                    f"{r['final_p5']:+.4f}",
                    f"{r['final_median']:+.4f}",
                    f"{r['final_p95']:+.4f}",
                ]
                for r in rows
            ],
            align="lrrrrrrr",
            markdown=True,
        ),
        "",
        "Errors in degrees.",
    ]
    adapted = []  # the estimates of the model's inertial constants
    for r in runs:
        if r.record_names and set(r.record_names) <= set(INERTIAL):
            est = np.median(r.record[ok], axis=0)
            pairs = ", ".join(f"{p} {v:.4f}" for p, v in zip(r.record_names, est, strict=True))
            adapted.append(f"{r.name} {pairs}")
    if adapted:
        lines[-1] += " Adapted estimates at the end, median (kg m^2): " + "; ".join(adapted)
    return "\n".join(lines) + "\n"


def robustness_figure(result: RobustnessResult, path: str | Path) -> Path:
    """Histograms of max |e| (top row) and final e (bottom row) per joint, one series per
    controller, written as a PNG (matplotlib, Agg backend). Where the controllers' max |e|
    differ by more than 30 times, that panel's bins and axis are logarithmic."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = result.ok
    others = iter(_OTHERS * (1 + len(result.runs) // len(_OTHERS)))
    colour = {r.name: _COLOURS.get(r.name) or next(others) for r in result.runs}
    fig, axes = plt.subplots(2, 6, figsize=(18, 6), constrained_layout=True)
    # two series read as overlapping shades; more as outlines. One filled outline per series,
    # not a bar per bin: the same picture, drawn in half the time (the figure took longer than
    # a 1000-arm sweep's runs).
    few = len(result.runs) <= 2
    style: dict[str, Any] = (
        {"alpha": 0.6, "histtype": "stepfilled"} if few else {"histtype": "step", "linewidth": 1.5}
    )
    for j in range(6):
        for row, what in enumerate(("max |e|", "final e")):
            ax = axes[row, j]
            data = [np.degrees((r.max_e if row == 0 else r.final_e)[ok, j]) for r in result.runs]
            lo = min(float(d.min()) for d in data)
            hi = max(float(d.max()) for d in data)
            if row == 0 and lo > 0.0 and hi > 30.0 * lo:
                bins = np.geomspace(lo, hi, 60)
                ax.set_xscale("log")
            else:
                bins = np.linspace(lo, hi if hi > lo else lo + 1e-9, 40)
            for r, d in zip(result.runs, data, strict=True):
                ax.hist(d, bins=bins, color=colour[r.name], label=r.name, **style)
            ax.set_title(f"joint {j + 1}: {what}")
            ax.set_xlabel("deg")
            if j == 0:
                ax.set_ylabel("arms")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside right upper",
               title="(overlap: both)" if few and len(result.runs) == 2 else None)  # fmt: skip
    fig.suptitle(f"{int(ok.sum())} sampled arms, {result.settings.label}")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
