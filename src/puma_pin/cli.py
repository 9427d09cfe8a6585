"""The ``puma-pin`` command line: ``describe``, ``urdf``, ``validate``.

Printing lives here, never in the numerics.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .parameters import AKB86, POSES, ArmParameters

__all__ = ["main"]


def _fmt_row(values: Iterable[float], width: int = 10, prec: int = 4) -> str:
    """Numbers in columns; round-off below 1e-12 is shown as 0."""
    return " ".join(f"{(0.0 if abs(v) < 1e-12 else v):{width}.{prec}g}" for v in values)


def describe(params: ArmParameters = AKB86) -> str:
    """The parameter table and, at the zero and ready poses, M, g and the wrist position."""
    from .pinocchio_backend import PinocchioDynamics, build_model

    out = [f"{params.name}", "", params.source, ""]
    out.append(
        f"{'joint':>5} {'alpha':>8} {'a':>8} {'d':>8} {'mass':>7} "
        f"{'com x':>7} {'com y':>7} {'com z':>7} {'Ixx':>8} {'Iyy':>8} {'Izz':>8} {'Im':>6} "
        f"{'visc':>6} {'coul':>6}"
    )
    for i, k in enumerate(params.links):
        out.append(
            f"{i:>5} {np.degrees(k.alpha):>7.1f}° {k.a:>8.4f} {k.d:>8.4f} {k.mass:>7.3f} "
            f"{k.com[0]:>7.3f} {k.com[1]:>7.3f} {k.com[2]:>7.3f} {k.inertia[0]:>8.4g} "
            f"{k.inertia[1]:>8.4g} {k.inertia[2]:>8.4g} {k.motor_inertia:>6.3f} "
            f"{k.viscous:>6.3g} {k.coulomb:>6.3g}"
        )
    out.append("(joints indexed 0..5; AKB86 and the thesis number them 1..6)")
    dyn = PinocchioDynamics(params)
    model = build_model(params)
    import pinocchio as pin

    data = model.createData()
    for pose in ("zero", "ready"):
        q = np.array(POSES[pose])
        pin.forwardKinematics(model, data, q)
        wrist = data.oMi[4].translation
        out += ["", f"pose {pose!r}: q = {np.round(q, 4).tolist()} rad"]
        out.append("  mass matrix M(q) [kg m^2]:")
        out += ["    " + _fmt_row(row) for row in dyn.mass_matrix(q)]
        out.append("  gravity torque g(q) [N m]:  " + _fmt_row(dyn.gravity(q)))
        out.append("  wrist centre [m]:           " + _fmt_row(wrist))
    return "\n".join(out)


def format_validation(report: dict[str, Any]) -> str:
    """The validation report as a table."""
    from .validate import QUANTITIES

    keys = list(QUANTITIES)
    lines = [
        f"{report['params']}: {report['samples']} random states (seed {report['seed']}), "
        f"max |error| against Pinocchio; tolerance {report['tolerance']:g}",
        f"{'backend':<18}" + "".join(f"{k:>18}" for k in keys) + f"{'cond(M)':>18}{'max k_ij':>16}",
    ]
    for name, entry in report["backends"].items():
        cells = "".join(
            f"{entry[k]['max_abs']:>10.2e} ({entry[k]['max_rel']:.0e})"
            if k in entry
            else f"{'reference':>18}"
            for k in keys
        )
        c0, c1 = entry["condition_number"]
        k0, k1 = entry["coupling_max_offdiag"]
        lines.append(f"{name:<18}{cells}{c0:>8.1f}-{c1:<9.1f}{k0:>7.3f}-{k1:.3f}")
    lines.append(
        "(relative errors in brackets; k_ij = |D_ij| / sqrt(D_ii D_jj), largest off-diagonal)"
    )
    lines.append("PASSED" if report["passed"] else "FAILED: a backend disagrees beyond tolerance")
    return "\n".join(lines)


def _validate(args: argparse.Namespace) -> int:
    import json

    from ._io import write_text_atomic
    from .validate import validate

    params = AKB86.with_payload(args.payload) if args.payload else AKB86
    if args.friction:
        params = params.with_thesis_friction()

    def progress(name: str, done: int) -> None:
        if done == args.samples or done % max(1, args.samples // 4) == 0:
            print(f"  {name}: {done}/{args.samples}", file=sys.stderr, flush=True)

    report = validate(params, samples=args.samples, seed=args.seed, progress=progress)
    print(format_validation(report))
    if args.out is not None:
        write_text_atomic(args.out, json.dumps(report, indent=2) + "\n")
    return 0 if report["passed"] else 1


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
    p_urdf = sub.add_parser("urdf", help="write the URDF generated from the AKB86 parameters")
    p_urdf.add_argument(
        "--out", type=Path, default=Path("models/puma560.urdf"), help="default: %(default)s"
    )
    args = parser.parse_args(argv)

    if args.command == "describe":
        print(describe())
    elif args.command == "validate":
        return _validate(args)
    elif args.command == "urdf":
        from .urdf import write_urdf

        print(write_urdf(args.out))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
