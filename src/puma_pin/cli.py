"""The ``puma-pin`` command line: ``describe``, ``urdf``, ``validate``.

Printing lives here, never in the numerics.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``puma-pin``."""
    parser = argparse.ArgumentParser(prog="puma-pin", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("describe", help="print the AKB86 parameters and M, g at two poses")
    p_urdf = sub.add_parser("urdf", help="write the URDF generated from the AKB86 parameters")
    p_urdf.add_argument(
        "--out", type=Path, default=Path("models/puma560.urdf"), help="default: %(default)s"
    )
    args = parser.parse_args(argv)

    if args.command == "describe":
        print(describe())
    elif args.command == "urdf":
        from .urdf import write_urdf

        print(write_urdf(args.out))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
