"""``puma-pin study``: the thesis's chapter 6 study, reproduced and extended (the main job)."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from concurrent.futures import Future
from contextlib import ExitStack

from .._io import OutputError
from .arguments import MAX_PROCESSES, UsageError, count, writable_folder

__all__ = ["add_parser", "run", "specs"]

DESCRIPTION = """\
Runs the thesis's chapter 6 study (computed torque against Craig's adaptive computed torque on
the PUMA 560: convergence, no load, half and full load, friction, inaccurate load), the
extensions beyond it (load estimation, adaptation without measured acceleration, persistent
excitation, offline identification on the quintic against an optimised path), every controller
of the thesis's chapter 5 on the same cases (the controllers family) and the sensitivity
variants, then writes into --out: REPORT.md (each published finding beside what this run
measured), table.csv, estimates.csv, table.md, results.json, SUMMARY.md, RANKING.md and
figures/*.png. Files are written to a temporary name and moved into place; other files in --out
are left alone."""


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    from ..study.scenarios import SCENARIOS

    names = sorted({name for name, _ in SCENARIOS})
    p = sub.add_parser("study")
    p.description = DESCRIPTION
    p.add_argument(
        "--out", default="results", metavar="DIR", help="output folder (default %(default)s)"
    )
    p.add_argument(
        "--scenario",
        action="append",
        choices=names,
        metavar="NAME",
        help=f"run only this scenario, with its variants (repeatable): {', '.join(names)}",
    )
    p.add_argument(
        "--trials",
        type=count(1),
        default=None,
        metavar="N",
        help="at most N adaptive trials per scenario (a reduced run; default: the thesis's)",
    )
    p.add_argument("--no-sensitivity", action="store_true", help="skip the sensitivity variants")
    p.add_argument("--no-figures", action="store_true", help="tables and report only")
    p.add_argument(
        "--save-runs",
        action="store_true",
        help="also save every trial's trajectories as runs/*.npz (puma-pin animate reads them)",
    )
    p.add_argument(
        "--jobs",
        type=count(1, MAX_PROCESSES),
        default=min(os.cpu_count() or 1, MAX_PROCESSES),
        metavar="N",
        help=f"parallel processes, at most {MAX_PROCESSES} (default: the number of CPUs, "
        "%(default)s here)",
    )
    p.add_argument(
        "--animate",
        action="store_true",
        help="also write a 3-D animation page per scenario (needs the viz extra: meshcat)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def specs(selected: list[str] | None, sensitivity: bool) -> list[tuple[str, str]]:
    """The (scenario, variant) pairs to run, in the report's order."""
    from ..study.scenarios import COMPARISON, EXTENSIONS, THESIS_SCENARIOS, VARIANTS

    keep = set(selected) if selected else None
    out = [(s.name, s.variant) for s in (*THESIS_SCENARIOS, *EXTENSIONS, *COMPARISON)]
    if sensitivity:
        out += [(name, v.name) for v in VARIANTS for name in v.scenarios]
    return [s for s in out if keep is None or s[0] in keep]


def _command(args: argparse.Namespace) -> str:
    """The command line that reproduces this run (for REPORT.md)."""
    parts = ["puma-pin study", f"--out {args.out}"]
    parts += [f"--scenario {name}" for name in args.scenario or ()]
    if args.trials is not None:
        parts.append(f"--trials {args.trials}")
    parts += [
        flag
        for flag, on in (
            ("--no-sensitivity", args.no_sensitivity),
            ("--no-figures", args.no_figures),
            ("--save-runs", args.save_runs),
            ("--animate", args.animate),
        )
        if on
    ]
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    from ..report.study import FILES, FOLDERS, write_study
    from ..study.extensions import OfflineIdentification, offline_identification
    from ..study.run import run_study
    from ..study.scenarios import CONVERGENCE, THESIS
    from .progress import progress_bar
    from .workers import process_pool

    out = writable_folder(args.out, "--out", files=FILES, folders=FOLDERS)  # before the work
    if args.animate:
        from ..report.animation import VizUnavailable, require_viz

        try:
            require_viz()  # before any work is done
        except VizUnavailable as exc:
            raise UsageError("--animate", str(exc)) from exc
    todo = specs(args.scenario, not args.no_sensitivity)
    overrides = {} if args.trials is None else {"trials": args.trials}
    start = time.perf_counter()
    with process_pool(args.jobs if args.jobs > 1 else 0) as executor:  # the runs', the figures'
        offline: list[Future[OfflineIdentification]] = []
        with progress_bar(len(todo), "study", quiet=args.quiet, unit="scenario") as progress:
            done = [0]

            def tick(result: object) -> None:
                done[0] += 1
                progress("scenarios", done[0])
                if executor is not None and not offline and (CONVERGENCE, THESIS) in todo:
                    # the identification reads no run: queued behind the runs, it takes the
                    # first worker they leave idle
                    offline.append(executor.submit(offline_identification))

            study = run_study(todo, executor, tick, **overrides)
        computed = time.perf_counter() - start
        with ExitStack() as bars:
            figures: list[Callable[[str, int], None]] = []

            def drawn(count: int, total: int) -> None:
                if not figures:  # write_study knows the total once it is drawing
                    bar = progress_bar(total, "figures", quiet=args.quiet, unit="figure")
                    figures.append(bars.enter_context(bar))
                figures[0]("figures", count)

            try:
                written = write_study(
                    study,
                    out,
                    with_figures=not args.no_figures,
                    save_runs=args.save_runs,
                    animations=args.animate,
                    command=_command(args),
                    executor=executor,
                    progress=drawn,
                    offline=offline[0].result if offline else None,
                )
            except OutputError as exc:
                raise UsageError("--out", str(exc)) from exc
    if not args.quiet:
        from ..study.controllers import chapter5_claims, comparison_results
        from ..study.findings import all_findings

        for f in all_findings(study)["thesis"]:
            print(f"{f.verdict:>15}  {f.key}")
        if comparison_results(study):
            for f in chapter5_claims(study):
                print(f"{f.verdict:>15}  {f.key}")
        total = time.perf_counter() - start
        print(
            f"{len(todo)} scenario runs in {computed:.1f} s, files in {total - computed:.1f} s: "
            f"{len(written)} files in {out}/ (start with {out / 'REPORT.md'})"
        )
    return 0
