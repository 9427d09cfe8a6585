"""``puma-pin animate RESULT.npz [RESULT.npz ...] --out FILE.html``: watch simulations.

Writes :func:`puma_pin.report.animation.animate`'s self-contained page for one or more saved
:class:`~puma_pin.sim.simulate.SimulationResult` files (one per trial, offered in a choice of
trial). Needs the ``viz`` extra (``meshcat``); without it, says how to install it on one line of
stderr and exits 2.
"""

from __future__ import annotations

import argparse
import math
import zipfile
from pathlib import Path
from typing import Any

from .arguments import UsageError, nonnegative_real, writable_destination

__all__ = ["add_parser", "run"]

DESCRIPTION = """\
Writes one HTML page, viewable offline, in which the arm follows each saved simulation result
(one per trial, a choice of trial on the page) at real speed, with the desired and actual
flange paths. Results come from SimulationResult.save or puma-pin study --save-runs. Needs the
viz extra (pip install 'puma_pin[viz]', for meshcat's viewer)."""


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _real(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number (m), got {text!r}")
    return value


def add_parser(sub: Any) -> None:
    """Add the ``animate`` sub-command to ``puma-pin``'s sub-parsers."""
    p = sub.add_parser("animate")
    p.description = DESCRIPTION
    p.add_argument("results", type=Path, nargs="+", metavar="RESULT", help="saved .npz results")
    p.add_argument("--out", required=True, metavar="PATH", help="the page: a file, or a folder")
    p.add_argument(
        "--labels", nargs="+", default=None, metavar="LABEL", help="one per result (default: names)"
    )
    p.add_argument(
        "--payload",
        type=nonnegative_real("kg"),
        default=0.0,
        metavar="KG",
        help="a load drawn at the flange, kg (default 0)",
    )
    p.add_argument(
        "--payload-com",
        type=_real,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="where the load sits in frame 6, m (default: link 6's centre of mass)",
    )
    p.add_argument(
        "--fps", type=_positive, default=100.0, help="frames per simulated second (default 100)"
    )
    p.add_argument("--title", default="", help="shown on the page (default: the arm's name)")


def run(args: argparse.Namespace) -> int:
    """Run ``puma-pin animate``; usage errors (and a missing ``viz`` extra) are exit 2."""
    from ..report.animation import VizUnavailable, animate, require_viz

    try:
        require_viz()  # before any work is done
    except VizUnavailable as exc:
        raise UsageError("viz extra", str(exc)) from exc
    from ..sim.simulate import SimulationResult

    for p in args.results:
        if not p.is_file():
            raise UsageError("RESULT", f"no such file: {p}")
    labels = args.labels if args.labels is not None else [p.stem for p in args.results]
    if len(labels) != len(args.results):
        raise UsageError("--labels", f"expected {len(args.results)} labels, got {len(labels)}")
    out = writable_destination(args.out, "animation.html")
    try:
        results = [SimulationResult.load(p) for p in args.results]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise UsageError("RESULT", f"not a saved SimulationResult: {exc}") from exc
    print(
        animate(
            results,
            out,
            labels=labels,
            payload=args.payload,
            payload_com=args.payload_com,
            fps=args.fps,
            title=args.title,
        )
    )
    return 0
