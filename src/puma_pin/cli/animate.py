"""``puma-pin animate RESULT.npz [RESULT.npz ...] --out FILE.html``: watch simulations.

Writes :func:`puma_pin.report.animation.animate`'s self-contained page for one or more saved
:class:`~puma_pin.sim.simulate.SimulationResult` files (one per trial, offered in a choice of
trial). Needs the ``viz`` extra (``meshcat``); without it, says how to install it on one line of
stderr and exits 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> None:
    """Add the ``animate`` sub-command to ``puma-pin``'s sub-parsers."""
    p = sub.add_parser(
        "animate",
        help="write a self-contained 3-D animation (HTML) of saved simulation results",
        description=(
            "Write one HTML page, viewable offline, in which the arm follows each saved "
            "simulation result (one per trial) at real speed. Needs the viz extra (meshcat)."
        ),
    )
    p.add_argument("results", type=Path, nargs="+", help="SimulationResult .npz files (trials)")
    p.add_argument("--out", type=Path, required=True, help="the HTML page to write")
    p.add_argument("--labels", nargs="+", default=None, help="names of the trials (default: files)")
    p.add_argument(
        "--payload", type=float, default=0.0, help="load drawn at the flange, kg (default 0)"
    )
    p.add_argument(
        "--payload-com",
        type=float,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="where the load sits in frame 6, m (default: link 6's centre of mass)",
    )
    p.add_argument(
        "--fps", type=float, default=100.0, help="frames per simulated second (default 100)"
    )
    p.add_argument("--title", default="", help="shown on the page (default: the arm's name)")


def run(args: argparse.Namespace) -> int:
    """Run ``puma-pin animate``; 0 on success, 2 when the ``viz`` extra is missing."""
    from ..report.animation import VizUnavailable, animate, require_viz

    try:
        require_viz()  # before any work is done
    except VizUnavailable as exc:
        print(f"puma-pin animate: {exc}", file=sys.stderr)
        return 2
    from ..sim.simulate import SimulationResult

    results = [SimulationResult.load(p) for p in args.results]
    labels = args.labels if args.labels is not None else [p.stem for p in args.results]
    if len(labels) != len(results):
        print(f"puma-pin animate: {len(labels)} labels for {len(results)} results", file=sys.stderr)
        return 2
    out = animate(
        results,
        args.out,
        labels=labels,
        payload=args.payload,
        payload_com=args.payload_com,
        fps=args.fps,
        title=args.title,
    )
    print(out)
    return 0
