"""The robustness sweep for people: a markdown table and a histogram figure.

The numbers come from :mod:`puma_pin.study.robustness`; errors are shown in degrees.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._table import format_table
from ..study.robustness import RobustnessResult, summary_rows

__all__ = ["format_robustness", "robustness_figure"]


def format_robustness(result: RobustnessResult) -> str:
    """A markdown table: per controller and joint, max |e| (median, 95th percentile, worst)
    and the signed final e (5th percentile, median, 95th percentile), degrees."""
    s = result.settings
    ok = result.ok
    lines = [
        f"# Robustness: {s.samples} arms, {s.label}, payload {s.payload:g} kg, seed {s.seed}",
        "",
        f"Thesis path, computed torque (one run) against adaptive (Im1..Im3, trial {s.trials} "
        f"of {s.trials}); {int(ok.sum())} of {s.samples} arms ran to the end under both "
        f"(computed torque stopped on {int(np.sum(result.ct_status != 0))}, adaptive on "
        f"{int(np.sum(result.ad_status != 0))}).",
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
                for r in summary_rows(result)
            ],
            align="lrrrrrrr",
            markdown=True,
        ),
    ]
    est = result.estimates[ok]
    lines += [
        "",
        "Errors in degrees. Adapted estimates at the end, median (kg m^2): "
        + ", ".join(f"Im{i + 1} {np.median(est[:, i]):.4f}" for i in range(est.shape[1])),
    ]
    return "\n".join(lines) + "\n"


def robustness_figure(result: RobustnessResult, path: str | Path) -> Path:
    """Histograms of max |e| (top row) and final e (bottom row) per joint, both controllers,
    written as a PNG (matplotlib, Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = result.ok
    fig, axes = plt.subplots(2, 6, figsize=(18, 6), constrained_layout=True)
    series = (
        ("computed torque", result.ct_max, result.ct_final, "tab:orange"),
        ("adaptive", result.ad_max, result.ad_final, "tab:blue"),
    )
    for j in range(6):
        for row, what in enumerate(("max |e|", "final e")):
            ax = axes[row, j]
            data = [np.degrees((mx if row == 0 else fin)[ok, j]) for _, mx, fin, _ in series]
            lo = min(float(d.min()) for d in data)
            hi = max(float(d.max()) for d in data)
            bins = np.linspace(lo, hi if hi > lo else lo + 1e-9, 40)
            for (label, _, _, colour), d in zip(series, data, strict=True):
                ax.hist(d, bins=bins, alpha=0.6, color=colour, label=label)
            ax.set_title(f"joint {j + 1}: {what}")
            ax.set_xlabel("deg")
            if j == 0:
                ax.set_ylabel("arms")
            if j == 0 and row == 0:
                ax.legend(title="(overlap: both)")
    fig.suptitle(f"{int(ok.sum())} sampled arms, {result.settings.label}")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
