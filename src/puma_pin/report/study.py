"""Writing the study's files: the tables, ``REPORT.md``, figures, saved runs, animations.

:func:`write_study` renders everything into a temporary folder inside ``out``, then moves each
file into place (an atomic rename per file), so an interrupted or failed run leaves the previous
files as they were; files in ``out`` that the study does not write are never touched. What each
file holds is :mod:`.tables`' and :mod:`.markdown`'s; the figures are :mod:`.figures`'.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from .._io import OutputError, move_into_place, output_target
from ..study import extensions, scenarios
from ..study.controllers import comparison_results
from ..study.findings import all_findings
from ..study.run import Result, StudyResult
from ..study.scenarios import CONVERGENCE, NO_ACCELERATION, THESIS
from . import figures, markdown, tables

__all__ = ["FILES", "FOLDERS", "run_file_name", "write_study"]


def _figures(
    study: StudyResult, folder: Path, ident: extensions.OfflineIdentification | None = None
) -> list[str]:
    """Draw every figure whose results are present; returns the file names."""
    made: list[Path] = [figures.path_figure(folder / "path.png")]
    conv = study.get(CONVERGENCE)
    if conv is not None:
        made.append(figures.convergence_figure(conv, folder / "convergence.png"))
    for s in scenarios.THESIS_SCENARIOS:
        r = study.get(s.name)
        if r is not None and s.name != CONVERGENCE:
            made.append(figures.error_figure(r, folder / f"error_{s.name}.png"))
    loads = [
        r
        for s in scenarios.THESIS_SCENARIOS
        if s.payload > 0 and (r := study.get(s.name)) is not None
    ]
    if loads:
        made.append(figures.estimates_figure(loads, folder / "estimates_loads.png"))
    lines = extensions.load_estimation(study)
    if lines:
        made.append(
            figures.load_estimation_figure(
                lines, folder / "load_estimation.png", extensions.GOAL_DEG
            )
        )
    groups = extensions.no_acceleration(study)
    if any(x.result.scenario.name == NO_ACCELERATION for g in groups.values() for x in g):
        made.append(figures.no_acceleration_figure(groups, folder / "no_acceleration.png"))
    paths = extensions.excitation(study)
    if paths:
        made.append(figures.excitation_figure(paths, folder / "excitation.png"))
    if ident is not None:
        made.append(figures.identification_figure(ident, folder / "identification.png"))
    for case in comparison_results(study):
        name = f"controllers_{case.scenario.variant}.png"
        made.append(figures.comparison_figure(case, folder / name))
    return [p.name for p in made]


def run_file_name(r: Result, controller: str, trial: int) -> str:
    """``runs/``'s name of one trial's saved result, e.g. ``no-load--thesis--adaptive-3.npz``."""
    variant = r.scenario.variant.replace("/", "--")
    return f"{r.scenario.name}--{variant}--{controller}-{trial}.npz"


def _animations(study: StudyResult, folder: Path) -> list[str]:
    """One page per scenario (thesis settings and extensions): the non-adaptive run beside the
    last adaptive trial, the plant's payload drawn."""
    from .animation import animate

    extended = {s.name for s in scenarios.EXTENSIONS}
    names = []
    for r in study.scenarios:
        if r.scenario.variant != THESIS and r.scenario.name not in extended:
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
        A run of :func:`~puma_pin.study.run.run_study`.
    out : str or pathlib.Path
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

    Returns
    -------
    list of pathlib.Path
        Every file written (tables, ``REPORT.md``, figures, runs, animations).
    """
    target = Path(out)
    try:
        target.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".puma-pin-study-", dir=target))
    except OSError as exc:
        raise OutputError(target, exc.strerror or str(exc)) from exc
    try:
        findings = all_findings(study)
        ident = extensions.identification(study)
        names = _figures(study, staging / "figures", ident) if with_figures else []
        pages = _animations(study, staging / "animations") if animations else []
        files = {
            "table.csv": tables.table_csv(study),
            "estimates.csv": tables.estimates_csv(study),
            "table.md": tables.table_markdown(study),
            "results.json": tables.results_json(study, findings, ident),
            "SUMMARY.md": tables.summary_markdown(study, findings[THESIS]),
            **({"RANKING.md": tables.ranking_markdown(study)} if comparison_results(study) else {}),
            "REPORT.md": markdown.report_markdown(study, findings, names, pages, command, ident),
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
