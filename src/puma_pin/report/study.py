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
from collections.abc import Callable
from concurrent.futures import Executor, Future, as_completed, wait
from functools import partial
from pathlib import Path
from typing import Any

from .._io import OutputError, move_into_place, output_target
from ..study import extensions, scenarios
from ..study.controllers import comparison_results
from ..study.findings import all_findings
from ..study.run import Result, StudyResult
from ..study.scenarios import CONVERGENCE, NO_ACCELERATION, THESIS
from . import figures, markdown, tables

__all__ = ["FILES", "FOLDERS", "run_file_name", "write_study"]


Figure = tuple[str, Callable[..., Path], tuple[Any, ...]]
"""A figure to draw: its file name, its function in :mod:`.figures` (or a ``partial`` of one) and
what it draws: the function is called as ``function(*args, path)``."""


def _figure_list(study: StudyResult) -> list[Figure]:
    """Every figure whose results are present, in the report's order, but the identification's
    (:func:`write_study` adds it once computed)."""
    out: list[Figure] = [("path.png", figures.path_figure, ())]
    conv = study.get(CONVERGENCE)
    if conv is not None:
        out.append(("convergence.png", figures.convergence_figure, (conv,)))
    for s in scenarios.THESIS_SCENARIOS:
        r = study.get(s.name)
        if r is not None and s.name != CONVERGENCE:
            out.append((f"error_{s.name}.png", figures.error_figure, (r,)))
    loads = [
        r
        for s in scenarios.THESIS_SCENARIOS
        if s.payload > 0 and (r := study.get(s.name)) is not None
    ]
    if loads:
        out.append(("estimates_loads.png", figures.estimates_figure, (loads,)))
    lines = extensions.load_estimation(study)
    if lines:
        drawn = partial(figures.load_estimation_figure, goal_deg=extensions.GOAL_DEG)
        out.append(("load_estimation.png", drawn, (lines,)))
    groups = extensions.no_acceleration(study)
    if any(x.result.scenario.name == NO_ACCELERATION for g in groups.values() for x in g):
        out.append(("no_acceleration.png", figures.no_acceleration_figure, (groups,)))
    paths = extensions.excitation(study)
    if paths:
        out.append(("excitation.png", figures.excitation_figure, (paths,)))
    for case in comparison_results(study):
        name = f"controllers_{case.scenario.variant}.png"
        out.append((name, figures.comparison_figure, (case,)))
    return out


def _draw(function: Callable[..., Path], args: tuple[Any, ...], path: Path) -> str:
    """Draw one figure into ``path`` (written atomically); a task for an executor."""
    return function(*args, path).name


def _submit(todo: list[Figure], folder: Path, executor: Executor) -> dict[Future[str], str]:
    """Every figure of ``todo`` as a task on ``executor``, the costliest first (many lines on
    three log axes: the controller comparison) so that the last task to finish is a short one."""
    first = sorted(todo, key=lambda f: f[1] is not figures.comparison_figure)
    return {executor.submit(_draw, fn, args, folder / name): name for name, fn, args in first}


def _collect(futures: dict[Future[str], str], progress: Callable[[int, int], None] | None) -> None:
    """Wait for the figures' tasks (an error in one is raised here), reporting each done."""
    for done, f in enumerate(as_completed(futures), 1):
        f.result()
        if progress is not None:
            progress(done, len(futures))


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
    executor: Executor | None = None,
    progress: Callable[[int, int], None] | None = None,
    offline: Callable[[], extensions.OfflineIdentification] | None = None,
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
    executor : concurrent.futures.Executor, optional
        Where to draw the figures, one task each: a process pool (``ProcessPoolExecutor``, a
        Dask client's executor; not threads, pyplot's state is global) draws them in parallel
        while the tables are written here; default here, serially. The files are the same.
    progress : callable, optional
        ``progress(done, total)`` once the figures are known (``done`` 0), then after each.
    offline : callable, optional
        Returns the identification's part that reads no study
        (``puma_pin.study.extensions.offline_identification()``), computed elsewhere, e.g.
        ``future.result`` of a task run beside the study; default: computed here.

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
    futures: dict[Future[str], str] = {}
    try:
        folder = (staging / "figures").absolute()  # the workers' cwd may not be this one's
        todo = _figure_list(study) if with_figures else []  # all but the identification's
        if executor is not None:
            futures = _submit(todo, folder, executor)
        findings = all_findings(study)
        ident = extensions.identification(study, offline=offline() if offline else None)
        if with_figures and ident is not None:  # in the report's order, before chapter 5's
            at = next((i for i, f in enumerate(todo) if f[1] is figures.comparison_figure), None)
            figure = ("identification.png", figures.identification_figure, (ident,))
            todo.insert(len(todo) if at is None else at, figure)
            if executor is not None:
                futures.update(_submit([figure], folder, executor))
        if progress is not None and todo:
            progress(0, len(todo))
        if executor is None:
            for done, (name, fn, args) in enumerate(todo, 1):
                _draw(fn, args, folder / name)
                if progress is not None:
                    progress(done, len(todo))
        names = [name for name, _, _ in todo]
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
        _collect(futures, progress)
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
        try:  # on an error: the queued figures are not drawn, and the running ones finish
            for f in futures:  # before their folder goes (they would create it again)
                f.cancel()
            wait(futures)
        finally:  # even if a second Ctrl-C ends the wait
            shutil.rmtree(staging, ignore_errors=True)
