"""``puma-pin robustness``: the Monte Carlo sweep over parameter error (printing lives here).

Local processes by default (``--workers``); ``--scheduler ADDRESS`` sends the chunks to a Dask
cluster (the ``cluster`` extra); ``--workers 0`` runs them here, serially. The numbers are the
same whichever runs them.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run"]


def _spread(text: str) -> float | str:
    from ..study.robustness import SPREAD_AKB86

    if text.lower() == SPREAD_AKB86:
        return SPREAD_AKB86
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--spread must be a number or {SPREAD_AKB86!r}, got {text!r}"
        ) from None


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``robustness`` subcommand on ``sub`` (an argparse subparsers object)."""
    p: argparse.ArgumentParser = sub.add_parser(
        "robustness", help="Monte Carlo over parameter error: computed torque vs adaptive"
    )
    p.add_argument("--samples", type=int, default=1000, help="sampled arms (default %(default)s)")
    p.add_argument(
        "--spread",
        type=_spread,
        default=0.1,
        help="relative spread on the inertial constants, or 'akb86' for AKB86's quoted ± "
        "(default %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")
    p.add_argument("--trials", type=int, default=5, help="adaptive trials (default 5)")
    p.add_argument("--payload", type=float, default=0.0, help="load on link 6, kg (default 0)")
    p.add_argument("--chunk", type=int, default=500, help="arms per task (default 500)")
    p.add_argument(
        "--workers", type=int, default=None, help="local processes (default: cores; 0: serial)"
    )
    p.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    p.add_argument(
        "--out", type=Path, default=Path("robustness"), help="directory (default %(default)s)"
    )
    p.set_defaults(handler=run)
    return p


def _executor(args: argparse.Namespace) -> tuple[Executor | None, Callable[[], Any]]:
    """(executor or None for serial, what closes it afterwards)."""
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            sys.exit("--scheduler needs dask.distributed: pip install 'puma_pin[cluster]'")
        client = Client(args.scheduler)  # type: ignore[no-untyped-call]
        executor: Executor = client.get_executor()  # type: ignore[no-untyped-call]
        return executor, client.close  # the cluster itself stays up
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    if workers < 0:
        sys.exit(f"--workers must be >= 0, got {workers}")
    if workers == 0:
        return None, lambda: None
    pool = ProcessPoolExecutor(max_workers=workers)
    return pool, pool.shutdown


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print the table, write ``table.md`` and ``histograms.png``."""
    from tqdm import tqdm

    from .._io import write_text_atomic
    from ..report.robustness import format_robustness, robustness_figure
    from ..study.robustness import RobustnessSettings, run_robustness

    settings = RobustnessSettings(
        samples=args.samples,
        spread=args.spread,
        seed=args.seed,
        trials=args.trials,
        payload=args.payload,
        chunk=args.chunk,
    )
    executor, close = _executor(args)
    try:
        with tqdm(total=settings.samples, unit="arm", file=sys.stderr) as bar:
            result = run_robustness(settings, executor, lambda done: bar.update(done - bar.n))
    finally:
        close()
    table = format_robustness(result)
    print(table, end="")
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "table.md", table)
    print(robustness_figure(result, args.out / "histograms.png"), file=sys.stderr)
    return 0
