"""The ``puma-pin`` command line: ``describe``, ``validate``, ``constants``, ``urdf``, ``mjcf``,
``study``."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

from .._io import OutputError, write_text_atomic
from ..model.parameters import PARAMETER_SETS, ArmParameters
from .arguments import MAX_PAYLOAD, Parser, UsageError, count, payload, writable_destination
from .workers import Terminated

__all__ = ["main"]

DESCRIPTION = """\
Dynamics of the PUMA 560 arm (AKB86 parameters: Armstrong, Khatib & Burdick 1986), backed by
Pinocchio.

commands:
  describe   the parameter table, and M, g and the wrist position at the zero and ready poses
  validate   every dynamics backend against Pinocchio over random states (exit 1 on a failure)
  constants  the explicit model's constants beside AKB86's quoted values (Markdown)
  urdf       the URDF generated from the parameters
  mjcf       the MJCF (MuJoCo) model, physical variant, with the motor inertias as armature
  study      the thesis's chapter 6 study reproduced and extended: report, tables, figures
  animate    a self-contained 3-D animation page (HTML) of saved simulation results
  bench      the benchmark suite (a few minutes): one table of ratios measured in the run
  robustness Monte Carlo over parameter error: any controllers of the registry side by side
  identify   base parameters estimated from a record (or a simulated one) and validated
"""

EPILOG = """\
Run 'puma-pin COMMAND --help' for a command's options. Exit status: 0 success, 1 a validation
found a disagreement, 2 a usage error (a bad option value, an unwritable --out).
"""


def _version() -> str:
    try:
        return metadata.version("puma_pin")
    except metadata.PackageNotFoundError:  # pragma: no cover - an uninstalled source tree
        return "0+unknown"


def _add_arm_options(p: argparse.ArgumentParser, physical_flag: bool = True) -> None:
    p.add_argument(
        "--params",
        choices=sorted(PARAMETER_SETS),
        default="akb86",
        help=(
            "the parameter set: akb86 (Armstrong, Khatib & Burdick 1986) or consensus (Corke & "
            "Armstrong-Helouvry 1994, the Robotics Toolbox's Puma560, with its own friction); "
            "default %(default)s"
        ),
    )
    p.add_argument(
        "--payload",
        type=payload,
        default=None,
        metavar="KG",
        help=(
            "a load of KG kg at link 6's centre of mass (thesis half load 1.15, full 2.3; "
            f"at most {MAX_PAYLOAD:g})"
        ),
    )
    p.add_argument(
        "--friction",
        action="store_true",
        help="add the thesis friction: viscous and Coulomb, 0.1 Im per joint",
    )
    if physical_flag:
        p.add_argument(
            "--physical",
            action="store_true",
            help="the physical variant (link 3's inertia made a rigid body's, 1 kg on link 1)",
        )


def _params(args: argparse.Namespace, physical: bool = False) -> ArmParameters:
    params = PARAMETER_SETS[args.params]
    if args.friction and params.has_friction:
        raise UsageError("--friction", f"--params {args.params} has its own friction")
    params = params.physical() if physical or getattr(args, "physical", False) else params
    if args.payload is not None:
        params = params.with_payload(args.payload)
    if args.friction:
        params = params.with_thesis_friction()
    return params


def _out_option(p: argparse.ArgumentParser, default_name: str, what: str) -> None:
    p.add_argument(
        "--out",
        type=str,
        default=None,
        metavar="PATH",
        help=f"write {what} to PATH: a file, or a folder (then {default_name} in it)",
    )


def build_parser() -> Parser:
    """The ``puma-pin`` argument parser."""
    parser = Parser(prog="puma-pin", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"puma-pin {_version()}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", help="one of the commands above"
    )

    p = sub.add_parser("describe")
    p.description = "The parameter table and M(q), g(q) and the wrist centre at two poses."
    _add_arm_options(p)

    p = sub.add_parser("validate")
    p.description = (
        "Every dynamics backend against Pinocchio over random states: largest errors of torque,\n"
        "mass matrix, gravity, bias torques and forward dynamics. Exit status 1 if any error\n"
        "exceeds 1e-9."
    )
    p.add_argument(
        "--samples",
        type=count(1),
        default=200,
        metavar="N",
        help="number of random states, >= 1 (default %(default)s)",
    )
    p.add_argument(
        "--seed",
        type=count(0),
        default=0,
        metavar="S",
        help="seed of the random states, >= 0 (default %(default)s)",
    )
    _add_arm_options(p)
    _out_option(p, "validation.json", "the report as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("constants")
    p.description = (
        "The explicit model's constants computed from the AKB86 link data, beside the values\n"
        "quoted from AKB86's table, as Markdown (docs/explicit_constants.md is this output)."
    )

    p = sub.add_parser("urdf")
    p.description = (
        "The URDF generated from the parameters (printed, or written with --out). Joint frames\n"
        "are AKB86's modified-DH frames; link tool0 marks frame 6."
    )
    _add_arm_options(p)
    _out_option(p, "puma560.urdf", "the URDF")

    p = sub.add_parser("mjcf")
    p.description = (
        "The MJCF (MuJoCo XML) model, printed or written with --out: always the physical\n"
        "variant, since MuJoCo refuses AKB86's link-3 inertia and massless link 1 as published.\n"
        "Motor inertias are joint armature; site tool0 marks frame 6."
    )
    _add_arm_options(p, physical_flag=False)
    _out_option(p, "puma560.xml", "the MJCF")

    from . import animate, bench, identify, robustness, study

    study.add_parser(sub)
    animate.add_parser(sub)
    bench.add_parser(sub)
    robustness.add_parser(sub)
    identify.add_parser(sub)
    return parser


def _write(out: str, default_name: str, text: str) -> Path:
    """Write ``text`` to the ``--out`` destination, a usage error (exit 2) if it cannot be."""
    dest = writable_destination(out, default_name)
    try:
        return write_text_atomic(dest, text)
    except OutputError as exc:
        raise UsageError("--out", str(exc)) from exc


def _validate(args: argparse.Namespace) -> int:
    import json

    from ..dynamics.backends import BACKENDS
    from ..dynamics.validate import validate
    from ..report.text import format_validation
    from .progress import progress_bar

    if args.out is not None:
        writable_destination(args.out, "validation.json")  # fail before the work, not after
    params = _params(args)
    with progress_bar(
        args.samples * len(BACKENDS), "validate", quiet=args.quiet, unit="state"
    ) as progress:
        report = validate(params, samples=args.samples, seed=args.seed, progress=progress)
    print(format_validation(report))
    if args.out is not None:
        _write(args.out, "validation.json", json.dumps(report.to_dict(), indent=2) + "\n")
    return 0 if report.passed else 1


def _run(args: argparse.Namespace) -> int:
    if hasattr(args, "handler"):  # commands in their own modules register a handler
        return int(args.handler(args))
    if args.command == "describe":
        from ..report.text import describe

        print(describe(_params(args)))
    elif args.command == "validate":
        return _validate(args)
    elif args.command == "study":
        from . import study

        return study.run(args)
    elif args.command == "animate":
        from . import animate

        return animate.run(args)
    elif args.command == "constants":
        from ..report.text import constants_report

        print(constants_report(), end="")
    elif args.command in ("urdf", "mjcf"):
        from ..model.mjcf import mjcf_string
        from ..model.urdf import urdf_string

        if args.command == "urdf":
            name, params = "puma560.urdf", _params(args)
        else:
            name, params = "puma560.xml", _params(args, physical=True)
        if args.out is not None:
            writable_destination(args.out, name)
        text = urdf_string(params) if args.command == "urdf" else mjcf_string(params)
        if args.out is None:
            print(text, end="")
        else:
            print(_write(args.out, name, text))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``puma-pin``; returns the exit status.

    Usage errors end in one line on stderr and status 2, as argparse's own.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = _run(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return status
    except UsageError as exc:
        print(f"puma-pin {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Terminated:  # SIGTERM while workers run (.workers): the same clean stop as Ctrl-C
        print(f"puma-pin {args.command}: terminated", file=sys.stderr)
        return Terminated.status
    except KeyboardInterrupt:  # Ctrl-C: one line; outputs are written atomically, none half-done
        print(f"puma-pin {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`puma-pin urdf | head`): no traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python would flush into the closed pipe on exit
        return 128 + 13  # what the shell reports for a tool ended by SIGPIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
