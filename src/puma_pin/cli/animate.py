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

from .arguments import MAX_PAYLOAD, UsageError, payload, writable_destination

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


MAX_OFFSET = 10.0
"""The largest ``--payload-com`` coordinate accepted, m: ten times the arm's reach (0.86 m)."""


def _offset(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and abs(value) <= MAX_OFFSET):
        raise argparse.ArgumentTypeError(
            f"expected a finite number in [-{MAX_OFFSET:g}, {MAX_OFFSET:g}] (m), got {text!r}"
        )
    return value


SAVED = "a .npz written by SimulationResult.save or puma-pin study --save-runs"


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
        type=payload,
        default=0.0,
        metavar="KG",
        help=f"a load drawn at the flange, kg, at most {MAX_PAYLOAD:g} (default 0)",
    )
    p.add_argument(
        "--payload-com",
        type=_offset,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="where the load sits in frame 6, m (default: link 6's centre of mass)",
    )
    p.add_argument(
        "--fps", type=_positive, default=100.0, help="frames per simulated second (default 100)"
    )
    p.add_argument("--title", default="", help="shown on the page (default: the arm's name)")


def _load(path: Path) -> Any:
    """The saved result in ``path``; a usage error naming it if it is not one."""
    from ..sim.simulate import SimulationResult

    if not zipfile.is_zipfile(path):  # np.load would try a pickle and advise allow_pickle
        raise UsageError("RESULT", f"{path} is not a saved result; expected {SAVED}")
    try:
        return SimulationResult.load(path)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise UsageError(
            "RESULT", f"{path} is not a saved result ({exc}); expected {SAVED}"
        ) from exc


def run(args: argparse.Namespace) -> int:
    """Run ``puma-pin animate``; usage errors (and a missing ``viz`` extra) are exit 2."""
    from ..report.animation import VizUnavailable, animate, require_viz

    try:
        require_viz()  # before any work is done
    except VizUnavailable as exc:
        raise UsageError("viz extra", str(exc)) from exc

    for p in args.results:
        if p.is_dir():
            raise UsageError("RESULT", f"{p} is a folder; expected {SAVED}")
        if not p.is_file():
            raise UsageError("RESULT", f"no such file: {p}")
    labels = args.labels if args.labels is not None else [p.stem for p in args.results]
    if len(labels) != len(args.results):
        raise UsageError(
            "--labels", f"expected one label per result ({len(args.results)}), got {len(labels)}"
        )
    out = writable_destination(args.out, "animation.html")
    results = [_load(p) for p in args.results]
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
