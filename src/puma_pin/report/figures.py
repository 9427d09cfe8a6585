"""The study's figures (matplotlib, one style), each drawn from results, saved as PNG.

Every function takes what it draws and a path, and returns the path; nothing here runs a
simulation. The thesis's figure numbers are in each title.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_output
from ..study.extensions import WELL_IDENTIFIED, Excitation, Line, OfflineIdentification
from ..study.run import ComparisonResult, ScenarioResult
from ..trajectory.paths import thesis_path

__all__ = [
    "comparison_figure",
    "convergence_figure",
    "error_figure",
    "estimates_figure",
    "excitation_figure",
    "identification_figure",
    "load_estimation_figure",
    "no_acceleration_figure",
    "path_figure",
]

_STYLE: dict[str, Any] = {
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "font.size": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.fontsize": 7,
    "legend.frameon": False,
}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.style.use(_STYLE)
    return plt


def _save(fig: Any, path: Path) -> Path:
    """Save ``fig`` as ``path`` atomically (a temporary file beside it, renamed), close it."""
    import matplotlib.pyplot as plt

    try:
        engine = fig.get_layout_engine()
        if engine is not None:  # laid out once, without the dry draw savefig makes for it
            engine.execute(fig)
            fig.set_layout_engine("none")
        with atomic_output(path) as tmp:
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)
    return path


def path_figure(path: Path) -> Path:
    """The desired path of every joint: position, velocity, acceleration (thesis fig. 6.2-6.4)."""
    plt = _plt()
    p = thesis_path()
    t = np.linspace(0.0, p.duration, 501)
    q, qd, qdd = p.evaluate(t)
    fig, axes = plt.subplots(1, 3, figsize=(9, 2.6), layout="constrained")
    for ax, y, label in zip(axes, (q, qd, qdd), ("rad", "rad/s", "rad/s$^2$"), strict=True):
        ax.plot(t * 1e3, y[:, 0], "k")
        ax.set(xlabel="time (ms)", ylabel=label)
    axes[0].set_title("position (fig. 6.2)")
    axes[1].set_title("velocity (fig. 6.3)")
    axes[2].set_title("acceleration (fig. 6.4)")
    fig.suptitle("desired path, every joint: 0.1 -> 1.1 rad by a quintic in 0.5 s")
    return _save(fig, path)


def _trial_colours(n: int) -> list[tuple[float, float, float, float]]:
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.9, max(n, 1))]


def convergence_figure(r: ScenarioResult, path: Path) -> Path:
    """Im1..Im3 estimates over the repeated trials with truth and bounds (fig. 6.5-6.7)."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(9, 2.6), layout="constrained")
    length = r.adaptive[0].result.t[-1]
    for k, ax in enumerate(axes):
        for run in r.adaptive:
            ax.plot(
                run.result.record_t + (run.trial - 1) * length,
                run.result.record[:, k],
                "C0",
                label="estimate" if run.trial == 1 else None,
            )
        ax.axhline(r.truth[k], color="k", lw=1, label="truth")
        ax.axhline(r.lower[k], color="0.6", ls=":", lw=1, label="bounds")
        ax.axhline(r.upper[k], color="0.6", ls=":", lw=1)
        ax.set(title=f"{r.parameters[k]} (fig. 6.{5 + k})", xlabel="adaptation time (s)")
    axes[0].set_ylabel("estimate (kg m$^2$)")
    axes[0].legend()
    fig.suptitle(f"convergence over {len(r.adaptive)} trials (variant {r.scenario.variant})")
    return _save(fig, path)


def error_figure(r: ScenarioResult, path: Path, joints: Sequence[int] = (0, 1, 2)) -> Path:
    """Position error of some joints: the non-adaptive run and every adaptive trial."""
    plt = _plt()
    fig, axes = plt.subplots(
        1, len(joints), figsize=(3 * len(joints), 2.6), layout="constrained", sharey=False
    )
    colours = _trial_colours(len(r.adaptive))
    for ax, j in zip(np.atleast_1d(axes), joints, strict=True):
        base = r.baseline.result
        ax.plot(base.t * 1e3, np.degrees(base.e[:, j]), "k--", lw=1.2, label="computed torque")
        for run, c in zip(r.adaptive, colours, strict=True):
            ax.plot(
                run.result.t * 1e3,
                np.degrees(run.result.e[:, j]),
                color=c,
                lw=1,
                label=f"{run.controller} {run.trial}",
            )
        ax.set(title=f"joint {j + 1}", xlabel="time (ms)")
    np.atleast_1d(axes)[0].set_ylabel("position error (deg)")
    fig.legend(
        *np.atleast_1d(axes)[0].get_legend_handles_labels(), loc="outside right center", ncol=1
    )
    fig.suptitle(f"{r.scenario.name} ({r.scenario.variant}): {r.scenario.description}")
    return _save(fig, path)


def estimates_figure(results: Sequence[ScenarioResult], path: Path) -> Path:
    """The estimates at the end of each trial, per scenario, with truth and bounds."""
    plt = _plt()
    p = len(results[0].parameters[:3])
    fig, axes = plt.subplots(
        len(results), p, figsize=(3 * p, 2.1 * len(results)), layout="constrained", squeeze=False
    )
    for row, r in zip(axes, results, strict=True):
        est = r.estimates()
        for k, ax in enumerate(row):
            ax.plot(range(len(est)), est[:, k], "o-", color="C0", ms=3)
            ax.axhline(r.truth[k], color="k", lw=1)
            ax.axhline(r.lower[k], color="0.6", ls=":", lw=1)
            ax.axhline(r.upper[k], color="0.6", ls=":", lw=1)
            ax.set_title(f"{r.scenario.name}: {r.parameters[k]}")
        row[0].set_ylabel("kg m$^2$")
    for ax in axes[-1]:
        ax.set_xlabel("trial (0: initial)")
    fig.suptitle("estimates after each trial; truth (solid) and bounds (dotted)")
    return _save(fig, path)


def _by_case(lines: Sequence[Line]) -> dict[str, list[Line]]:
    out: dict[str, list[Line]] = {}
    for x in lines:
        out.setdefault(x.case, []).append(x)
    return out


def load_estimation_figure(lines: Sequence[Line], path: Path, goal_deg: float) -> Path:
    """Final |error| per trial and joint, per load case: the thesis's Im-only scheme against
    load estimation (:func:`~puma_pin.study.extensions.load_estimation`), and the goal."""
    plt = _plt()
    cases = _by_case(lines)
    fig, axes = plt.subplots(
        1, len(cases), figsize=(4.5 * len(cases), 2.8), layout="constrained", sharey=True,
        squeeze=False,
    )  # fmt: skip
    for ax, (case, group) in zip(axes[0], cases.items(), strict=True):
        for x, style in zip(group, ("--", "-"), strict=False):
            worst = [np.max(np.abs(run.final_deg)) for run in x.result.runs]
            ax.semilogy(range(len(worst)), worst, style, marker="o", ms=3, label=x.short)
        ax.axhline(goal_deg, color="k", lw=0.8, ls=":", label=f"{goal_deg:g} deg goal")
        ax.set(title=case, xlabel="trial (0: computed torque)")
    axes[0][0].set_ylabel("largest |final e| over the 6 joints (deg)")
    axes[0][-1].legend()
    fig.suptitle("load estimation through the Pinocchio regressor")
    return _save(fig, path)


def no_acceleration_figure(groups: Mapping[str, Sequence[Line]], path: Path) -> Path:
    """Max |error| (joints 1-3) per trial, per case: Craig's measured and differenced W,
    Slotine & Li (:func:`~puma_pin.study.extensions.no_acceleration`)."""
    plt = _plt()
    fig, axes = plt.subplots(
        1, len(groups), figsize=(3 * len(groups), 2.6), layout="constrained", squeeze=False
    )
    for ax, (case, group) in zip(axes[0], groups.items(), strict=True):
        for x in group:
            worst = [np.max(run.max_abs_deg[:3]) for run in x.result.runs]
            ax.plot(range(len(worst)), worst, marker="o", ms=3, label=x.short)
        ax.set(title=case, xlabel="trial (0: computed torque)")
    axes[0][0].set_ylabel("max |e|, joints 1-3 (deg)")
    axes[0][0].legend()
    fig.suptitle("adaptation without measured acceleration")
    return _save(fig, path)


def excitation_figure(paths: Sequence[Excitation], path: Path) -> Path:
    """Excitation of each path against how close the estimates come, per trial
    (:func:`~puma_pin.study.extensions.excitation`)."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 2.8), layout="constrained")
    for x in paths:
        s = x.result.scenario
        axes[1].plot(range(len(x.errors_pct)), x.errors_pct, marker="o", ms=3, label=s.variant)
        axes[0].semilogy([s.path_duration], [x.smallest], "o", label=s.variant)
    axes[0].set(
        xlabel="path duration (s)",
        ylabel="smallest eigenvalue of int W'W dt (rad$^2$/s$^3$)",
        title="path excitation",
    )
    axes[0].legend()
    axes[1].set(
        xlabel="trial (0: initial)", ylabel="largest |error| of Im1-Im3 (%)", title="estimates"
    )
    axes[1].legend()
    fig.suptitle("persistent excitation: path duration and a designed path")
    return _save(fig, path)


def identification_figure(ident: OfflineIdentification, path: Path) -> Path:
    """Each path's relative standard deviation per base parameter, and the motor inertias'
    errors beside the chapter's adaptive estimates
    (:func:`~puma_pin.study.extensions.identification`)."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3), layout="constrained")
    x = np.arange(len(ident.labels))
    for p in ident.paths:
        axes[0].semilogy(x, p.relative_std, "o", ms=3, label=p.path)
    axes[0].axhline(WELL_IDENTIFIED, color="k", lw=0.8, ls="--", label="well identified")
    axes[0].set(xlabel="base parameter", ylabel="relative std (%)", title="base parameters")
    axes[0].legend()
    j = np.arange(1, 7)
    for p in ident.paths:
        err = 100 * np.abs(p.im - ident.im_truth) / ident.im_truth
        axes[1].semilogy(j, err, "o-", ms=4, label=f"identified, {p.path}")
    for a in ident.adapted:
        k = [int(m[2:]) for m in a.parameters]
        err = 100 * np.abs(a.estimate - a.truth) / a.truth
        axes[1].semilogy(k, err, "x", ms=5, label=f"adaptive, {a.scenario}/{a.variant}")
    axes[1].set(xlabel="motor", ylabel="|error| of Im (%)", title="motor inertias")
    axes[1].legend(fontsize=6)
    fig.suptitle("offline identification: the thesis's quintic against an optimised path")
    return _save(fig, path)


def comparison_figure(
    r: ComparisonResult, path: Path, joints: Sequence[int] = (0, 1, 2), floor: float = 1e-3
) -> Path:
    """Every compared controller's ``|e|`` on joints 1-3 (those the ranking reads), its last
    trial (the controllers family), on a log axis shared by the joints, so the PD's degrees and
    LPAC's hundredths both show; a zero crossing is a dip towards ``floor`` (deg), below which
    the axis stops."""
    import matplotlib

    plt = _plt()
    fig, axes = plt.subplots(
        1, len(joints), figsize=(3.6 * len(joints), 3.2), layout="constrained", sharey=True
    )
    names = list(dict.fromkeys(run.controller for run in r.runs))
    cmap = matplotlib.colormaps["tab10"]
    for ax, j in zip(np.atleast_1d(axes), joints, strict=True):
        for k, name in enumerate(names):
            last = [run for run in r.runs if run.controller == name][-1]
            ax.plot(
                last.result.t * 1e3,
                np.maximum(np.abs(np.degrees(last.result.e[:, j])), floor),
                color=cmap(k % 10),
                lw=1,
                ls="-" if k < 5 else "--",
                label=f"{name} (trial {last.trial})",
            )
        ax.set_yscale("log")
        ax.set_ylim(bottom=floor)
        ax.set(title=f"joint {j + 1}", xlabel="time (ms)")
    np.atleast_1d(axes)[0].set_ylabel("|position error| (deg, log)")
    np.atleast_1d(axes)[-1].legend(ncol=1, loc="center left", bbox_to_anchor=(1.0, 0.5))
    diverged = ", ".join(f"{d.controller} (trial {d.trial})" for d in r.diverged)
    fig.suptitle(
        f"every controller of chapter 5, {r.scenario.variant}: last trial"
        + (f"; diverged: {diverged}" if diverged else "")
    )
    return _save(fig, path)
