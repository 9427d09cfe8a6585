"""``puma-pin robustness``: the Monte Carlo sweep over parameter error (printing lives here).

Local processes by default (``--workers``); ``--scheduler ADDRESS`` sends the chunks to a Dask
cluster (the ``cluster`` extra); ``--workers 0`` runs them here, serially. The numbers are the
same whichever runs them.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Iterator
from concurrent.futures import Executor
from contextlib import contextmanager
from typing import Any

from .arguments import (
    MAX_PAYLOAD,
    MAX_PROCESSES,
    UsageError,
    count,
    nonnegative_real,
    payload,
    writable_folder,
)
from .workers import process_pool

__all__ = ["add_parser", "run"]


def _spread(text: str) -> float | str:
    from ..study.robustness import SPREAD_AKB86

    if text.lower() == SPREAD_AKB86:
        return SPREAD_AKB86
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(
            f"expected a relative spread in [0, 1) or {SPREAD_AKB86!r}, got {text!r}"
        )
    return value


def _controllers(text: str) -> tuple[str, ...]:
    """Parser of ``--controllers``: registry names separated by commas, each runnable on the
    explicit model."""
    from ..study.robustness import check_controllers

    try:
        return check_controllers([n.strip() for n in text.split(",")], "expected")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("expected: ")) from None


FILES = ("table.md", "histograms.png")
"""What ``robustness`` writes into ``--out``."""

_ADDRESS = re.compile(r"([a-z][a-z0-9+.-]*://)?([^\s/:\[\]]+|\[[0-9a-fA-F:.]+\]):(\d{1,5})")


def _address(text: str) -> str:
    """Parser of ``--scheduler``: ``HOST:PORT``, optionally with a scheme (``tcp://``)."""
    match = _ADDRESS.fullmatch(text.strip())
    if match is None or not 0 < int(match[3]) < 65536:
        raise argparse.ArgumentTypeError(
            f"expected a Dask scheduler address HOST:PORT or SCHEME://HOST:PORT, got {text!r}"
        )
    return text.strip()


DESCRIPTION = """\
Monte Carlo over parameter error on the thesis path: N arms whose inertial constants are off by
up to +-S (relative, uniform) or by AKB86's quoted +- ('akb86'), each under every controller of
--controllers on the nominal model (default: computed torque, and Craig's adaptive control of
Im1..Im3); a controller that learns runs T trials, its state carried over, and the last is
reported. Prints the tables of maximum and final errors per joint; writes table.md and
histograms.png into --out. The work is split into chunks on local processes, or with
--scheduler on a Dask cluster (the cluster extra); the numbers are the same whichever runs
them."""


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``robustness`` subcommand on ``sub`` (an argparse subparsers object)."""
    from ..sim.simulate import VELOCITY_SOURCES
    from ..study.robustness import DEFAULT_CONTROLLERS

    p: argparse.ArgumentParser = sub.add_parser("robustness")
    p.description = DESCRIPTION
    p.add_argument(
        "--samples",
        type=count(1),
        default=1000,
        metavar="N",
        help="sampled arms (default %(default)s)",
    )
    p.add_argument(
        "--spread",
        type=_spread,
        default=0.1,
        metavar="S",
        help="relative spread in [0, 1), or 'akb86' for AKB86's quoted +- (default %(default)s)",
    )
    p.add_argument("--seed", type=count(0), default=0, metavar="SEED", help="seed (default 0)")
    p.add_argument(
        "--controllers",
        type=_controllers,
        default=",".join(DEFAULT_CONTROLLERS),
        metavar="NAME,NAME",
        help="controllers by name, from puma_pin.control.registry (default %(default)s)",
    )
    p.add_argument(
        "--trials",
        type=count(1),
        default=5,
        metavar="T",
        help="trials of a controller that learns (default 5)",
    )
    p.add_argument(
        "--encoder-resolution",
        type=nonnegative_real("rad"),
        default=0.0,
        metavar="RAD",
        help="sensed positions rounded to a multiple of RAD (default 0: exact)",
    )
    p.add_argument(
        "--velocity",
        choices=VELOCITY_SOURCES,
        default="true",
        help="sensed velocity: the plant's, or differenced positions (default %(default)s)",
    )
    p.add_argument(
        "--payload",
        type=payload,
        default=0.0,
        metavar="KG",
        help=f"load on link 6, at most {MAX_PAYLOAD:g} (default 0)",
    )
    p.add_argument(
        "--chunk", type=count(1), default=500, metavar="K", help="arms per task (default 500)"
    )
    p.add_argument(
        "--workers",
        type=count(0, MAX_PROCESSES),
        default=None,
        metavar="W",
        help=f"local processes, at most {MAX_PROCESSES} (default: the CPUs; 0: serial)",
    )
    p.add_argument(
        "--scheduler",
        type=_address,
        default=None,
        metavar="ADDRESS",
        help="a Dask scheduler's address, HOST:PORT or tcp://HOST:PORT",
    )
    p.add_argument(
        "--out", default="robustness", metavar="DIR", help="output folder (default %(default)s)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)
    return p


@contextmanager
def _executor(args: argparse.Namespace) -> Iterator[Executor | None]:
    """The executor of the chunks: a Dask cluster's, local processes, or None (serial)."""
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise UsageError(
                "--scheduler", "needs dask.distributed: pip install 'puma_pin[cluster]'"
            ) from None
        try:
            client = Client(args.scheduler, timeout=10)  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError) as exc:
            raise UsageError("--scheduler", f"cannot reach {args.scheduler}: {exc}") from exc
        try:
            yield client.get_executor()  # type: ignore[no-untyped-call]
        finally:
            client.close()  # type: ignore[no-untyped-call]  # its tasks go; the cluster stays
        return
    workers = min(os.cpu_count() or 1, MAX_PROCESSES) if args.workers is None else args.workers
    with process_pool(workers) as pool:
        yield pool


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print the table, write ``table.md`` and ``histograms.png``."""
    from .._io import OutputError, atomic_output, write_text_atomic
    from ..report.robustness import format_robustness, robustness_figure
    from ..sim.simulate import Sensing
    from ..study.robustness import RobustnessSettings, run_robustness
    from .progress import progress_bar

    out = writable_folder(args.out, "--out", files=FILES)  # before the work, not after
    settings = RobustnessSettings(
        samples=args.samples,
        spread=args.spread,
        seed=args.seed,
        trials=args.trials,
        payload=args.payload,
        chunk=args.chunk,
        controllers=args.controllers,
        sensing=Sensing(args.encoder_resolution, args.velocity),
    )
    with (
        _executor(args) as executor,
        progress_bar(settings.samples, "robustness", quiet=args.quiet, unit="arm") as bar,
    ):
        result = run_robustness(settings, executor, lambda done: bar("arms", done))
    table = format_robustness(result)
    print(table, end="")
    try:
        write_text_atomic(out / "table.md", table)
        with atomic_output(out / "histograms.png") as tmp:
            robustness_figure(result, tmp)
        print(out / "histograms.png", file=sys.stderr)
    except OutputError as exc:
        raise UsageError("--out", str(exc)) from exc
    return 0
