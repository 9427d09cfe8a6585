"""The ``puma-pin`` command line: ``describe``, ``urdf``, ``validate``.

Printing lives here, never in the numerics.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ..model.parameters import AKB86
from . import bench, robustness

__all__ = ["main"]


def _validate(args: argparse.Namespace) -> int:
    import json

    from .._io import write_text_atomic
    from ..dynamics.validate import validate
    from ..report.text import format_validation

    params = AKB86.with_payload(args.payload) if args.payload else AKB86
    if args.friction:
        params = params.with_thesis_friction()

    def progress(name: str, done: int) -> None:
        if done == args.samples or done % max(1, args.samples // 4) == 0:
            print(f"  {name}: {done}/{args.samples}", file=sys.stderr, flush=True)

    report = validate(params, samples=args.samples, seed=args.seed, progress=progress)
    print(format_validation(report))
    if args.out is not None:
        write_text_atomic(args.out, json.dumps(report.to_dict(), indent=2) + "\n")
    return 0 if report.passed else 1


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``puma-pin``."""
    parser = argparse.ArgumentParser(prog="puma-pin", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("describe", help="print the AKB86 parameters and M, g at two poses")
    p_val = sub.add_parser("validate", help="compare every backend with Pinocchio")
    p_val.add_argument(
        "--samples", type=int, default=200, help="random states (default %(default)s)"
    )
    p_val.add_argument(
        "--seed", type=int, default=0, help="seed of the states (default %(default)s)"
    )
    p_val.add_argument("--payload", type=float, default=0.0, help="load on link 6, kg (default 0)")
    p_val.add_argument("--friction", action="store_true", help="add the thesis friction")
    p_val.add_argument("--out", type=Path, default=None, help="also write the report as JSON")
    sub.add_parser("constants", help="explicit-model constants vs AKB86's quoted values (markdown)")
    p_urdf = sub.add_parser("urdf", help="write the URDF generated from the AKB86 parameters")
    p_urdf.add_argument(
        "--out", type=Path, default=Path("models/puma560.urdf"), help="default: %(default)s"
    )
    bench.add_parser(sub)
    robustness.add_parser(sub)
    args = parser.parse_args(argv)
    if hasattr(args, "handler"):  # subcommands in their own modules register a handler
        return int(args.handler(args))

    if args.command == "describe":
        from ..report.text import describe

        print(describe())
    elif args.command == "constants":
        from ..report.text import constants_report

        print(constants_report(), end="")
    elif args.command == "validate":
        return _validate(args)
    elif args.command == "urdf":
        from ..model.urdf import write_urdf

        print(write_urdf(args.out))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
