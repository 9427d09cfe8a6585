"""``puma-pin identify``: the model validated against data, the parameters that explain it."""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from .._io import OutputError, atomic_output, write_text_atomic
from .._table import format_table, num
from .arguments import Parser, UsageError, count, writable_folder

__all__ = ["FILES", "add_parser", "run"]

FILES = (
    "IDENTIFICATION.md",
    "parameters.csv",
    "base_parameters.csv",
    "standard_parameters.csv",
    "path.png",
    "validation.png",
)
"""What ``identify`` writes into ``--out``."""

DESCRIPTION = """\
Identifies the PUMA 560's base parameters (rigid body, motor inertias, viscous and Coulomb
friction) from a record, and validates them on data not used to identify them.

DATA is a CSV file (header t, q1..q6, tau1..tau6, optionally qd1..qd6, qdd1..qdd6) or an .npz
file (arrays t, q, tau, optionally qd, qdd), SI units, on a regular time grid; its first 70 %
identifies, the rest validates. --simulate instead makes the record: the physical AKB86 arm
with the thesis friction as the plant, computed torque on AKB86 tracking an exciting Fourier
path optimised for the condition number, encoder quantisation and torque noise; a second
path validates. Writes into --out: IDENTIFICATION.md (the tables), parameters.csv (each base
parameter: estimate, std, relative %, AKB86, truth when simulated), base_parameters.csv (each
base parameter as its combination of standard parameters), standard_parameters.csv (the
physically consistent estimate), path.png and validation.png.

--urdf PATH identifies another arm instead of the PUMA: any serial arm Pinocchio reads from a
URDF (e.g. the UR5 of example-robot-data). With --simulate, the plant is that arm as written
(its <dynamics damping friction> as viscous and Coulomb friction) and the controller's model
is it with every standard parameter +10 %."""


class _Parser(Parser):
    """``identify``'s parser: a leftover word (``-x``, taken for an option) is a DATA error."""

    def error(self, message: str) -> NoReturn:
        if message.startswith("unrecognized arguments"):
            message += " (DATA is a file name; write ./NAME for a name that starts with -)"
        super().error(message)


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("identify")
    p.__class__ = _Parser
    p.description = DESCRIPTION
    p.add_argument("data", nargs="?", default=None, metavar="DATA", help="a .csv or .npz record")
    p.add_argument("--simulate", action="store_true", help="simulate the record instead of DATA")
    p.add_argument(
        "--urdf",
        default=None,
        metavar="PATH",
        help="identify the arm of this URDF file instead of the PUMA 560",
    )
    p.add_argument(
        "--out", default="identification", metavar="DIR", help="output folder (default %(default)s)"
    )
    p.add_argument(
        "--period",
        type=float,
        default=10.0,
        metavar="S",
        help="the simulated exciting path's period and length, s (default %(default)s)",
    )
    p.add_argument(
        "--iterations",
        type=count(1),
        default=30,
        metavar="N",
        help="iterations of the exciting path's optimisation (default %(default)s)",
    )
    p.add_argument(
        "--seed", type=count(0), default=0, metavar="S", help="seed (default %(default)s)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    p.set_defaults(handler=run)


def _csv(rows: list[list[Any]]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def _value(x: object) -> str:
    return f"{x:.10g}" if isinstance(x, float) else str(x)


def _files(result: Any, command: str, seconds: float, label: str = "AKB86") -> dict[str, str]:
    """The text files' contents (``label``: the column name of the model's own parameters)."""
    from ..identify.pipeline import well_identified
    from ..identify.validate import compare

    bp = result.base
    refs = {(label if k == "model" else k): v for k, v in result.references.items()}
    rows = compare(bp, list(result.estimates), refs)
    methods = [e.method for e in result.estimates]
    head = ["name", "combination", "estimate", "std", "relative %", "well identified"]
    head += [*refs, *methods]
    table: list[list[object]] = [list(head)]
    for r in rows:
        table.append(
            [
                r["label"], r["combination"], r["WLS"], r["WLS std"], r["WLS %"],
                r["well identified"], *(r[k] for k in refs), *(r[m] for m in methods),
            ]
        )  # fmt: skip
    parameters = _csv([[_value(c) for c in row] for row in table])
    base_rows = [["name", "independent", "combination"]]
    base_rows += [
        [label, bp.standard_names[j], combo]
        for label, j, combo in zip(bp.labels, bp.independent, bp.names, strict=True)
    ]
    std_rows = [["name", *refs, *(["consistent"] if "consistent" in methods else [])]]
    physical = result.estimate("consistent").theta if "consistent" in methods else None
    for i, name in enumerate(bp.standard_names):
        values = [v[i] for v in refs.values()]
        std_rows.append([name, *(_value(float(v)) for v in values)])
        if physical is not None:
            std_rows[-1].append(_value(float(physical[i])))
    return {
        "IDENTIFICATION.md": _report(result, rows, refs, methods, command, seconds),
        "parameters.csv": parameters,
        "base_parameters.csv": _csv(base_rows),
        "standard_parameters.csv": _csv(std_rows),
    } | {"_well": ", ".join(well_identified(result)[0])}


def _report(
    result: Any,
    rows: list[dict[str, Any]],
    refs: dict[str, Any],
    methods: list[str],
    command: str,
    seconds: float,
) -> str:
    from ..identify.estimate import WELL_IDENTIFIED
    from ..identify.pipeline import well_identified

    bp = result.base
    rec = result.record
    well, poor = well_identified(result)
    lines = [
        "# Identification",
        "",
        f"Command: `{command}` ({seconds:.1f} s).",
        "",
        "## Base parameters",
        "",
        f"{bp.count} base parameters of {len(bp.standard_names)} standard ones "
        f"({result.rigid_count} without motor inertias and friction), from the regressor "
        f"stacked over random states, QR with column pivoting, rank tolerance {bp.rtol:g}; "
        f"{len(bp.zero)} parameters act on no joint, {len(bp.dependent)} are regrouped. "
        "Their combinations are in base_parameters.csv.",
        "",
        "## Data",
        "",
        f"{len(rec.t)} samples at {1 / rec.dt:g} Hz ({rec.t[-1] - rec.t[0]:.2f} s); "
        f"{result.equations} equations after filtering and decimation"
        + (
            f" ({result.dropped} more dropped: a joint near a velocity reversal, where the "
            "friction is not coulomb sign(qd); validation leaves them out too)."
            if result.dropped
            else "."
        ),
    ]
    if result.path is not None:
        lines += [
            "",
            f"Simulated: the exciting path (path.png) is a Fourier series of "
            f"{result.path.harmonics} harmonics, period {result.path.period:g} s; "
            f"cond(Y_b) = {result.condition:.4g}"
            + (
                f", against {result.condition_thesis:.3g} on the thesis's quintic path (it "
                "moves every joint alike and does not excite every base parameter)."
                if result.condition_thesis is not None
                else "."
            ),
        ]
    lines += ["", "## Estimates", ""]
    head = ["name", *refs]
    for m in methods:
        head += [m, f"{m} %"] if m != "consistent" else [m]
    body = []
    for r in rows:
        cells = [str(r["label"]), *(num(r[k]) for k in refs)]
        for m in methods:
            cells.append(num(r[m]))
            if m != "consistent":
                cells.append(num(r[f"{m} %"], 3))
        body.append(cells)
    lines.append(format_table(head, body, markdown=True))
    lines += [
        "",
        f"`%`: relative standard deviation. Well identified (WLS relative std < "
        f"{WELL_IDENTIFIED:g} %), {len(well)}: {', '.join(well) or 'none'}. Poorly "
        f"identified, {len(poor)}: {', '.join(poor) or 'none'}.",
        "",
        "The consistent estimate keeps every link's pseudo-inertia positive definite "
        "(log-Cholesky parametrisation, scipy.optimize.least_squares) and the motor inertias "
        "and friction coefficients >= 0; its standard parameters are in "
        "standard_parameters.csv."
        if "consistent" in methods
        else "",
        *(["", *result.notes] if result.notes else []),
        "",
        "## Validation",
        "",
        "Torques predicted on a record not used to identify (validation.png): RMS error per "
        "joint, N m"
        + (
            ", and divided by the torque noise's standard deviation."
            if next(iter(result.predictions.values())).ratio is not None
            else "."
        ),
        "",
    ]
    vhead = ["method", *(f"joint {j + 1}" for j in range(rec.n))]
    vbody = []
    for m, p in result.predictions.items():
        vbody.append([f"{m} RMS", *(num(x, 3) for x in p.rms)])
        if p.ratio is not None:
            vbody.append([f"{m} RMS / sigma", *(num(x, 3) for x in p.ratio)])
    lines.append(format_table(vhead, vbody, markdown=True))
    return "\n".join(lines) + "\n"


def _figures(result: Any, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    if result.path is not None:
        t = np.linspace(0.0, result.path.duration, 1000)
        q = result.path.evaluate(t)[0]
        fig, ax = plt.subplots(figsize=(8, 4))
        for j in range(q.shape[1]):
            ax.plot(t, q[:, j], label=f"q{j + 1}")
        ax.set(xlabel="t [s]", ylabel="q [rad]", title="exciting path")
        ax.legend(ncol=6, fontsize=8)
        with atomic_output(out / "path.png") as tmp:
            fig.savefig(tmp, dpi=100)
        plt.close(fig)
        written.append(out / "path.png")
    method = "consistent" if "consistent" in result.predictions else "WLS"
    p = result.predictions[method]
    n = p.measured.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n), sharex=True)
    for j, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(p.t, p.measured[:, j], lw=0.8, label="measured")
        ax.plot(p.t, p.predicted[:, j], lw=0.8, label=f"predicted ({method})")
        residual = p.measured[:, j] - p.predicted[:, j]
        if p.used is not None:  # the equations near a velocity reversal are not predicted
            residual = np.where(p.used[:, j], residual, np.nan)
        ax.plot(p.t, residual, lw=0.8, label="residual")
        ax.set_ylabel(f"tau{j + 1} [N m]", fontsize=8)
    np.atleast_1d(axes)[0].legend(ncol=3, fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    with atomic_output(out / "validation.png") as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    written.append(out / "validation.png")
    return written


MODEL_BIAS = 0.10
"""With ``--urdf`` and ``--simulate``: the controller's model is the arm with every standard
parameter ``1 +`` this (the thesis's +10 % on the controller's inertial constants)."""


@contextlib.contextmanager
def _native_stderr_silenced() -> Iterator[None]:
    """File descriptor 2 to the null device meanwhile (a C++ library's own messages), so that
    a refusal stays the one line this command prints."""
    sys.stderr.flush()
    saved = os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def _urdf_arm(path: str, simulate: bool) -> tuple[Any, Any, str]:
    """(model, plant or None, the model's column label) of ``--urdf PATH``; a file Pinocchio
    cannot read is a :class:`UsageError` naming ``--urdf``."""
    from ..dynamics.pinocchio_backend import PinocchioDynamics

    try:
        with _native_stderr_silenced():  # urdfdom prints its parse errors to fd 2
            arm = PinocchioDynamics.from_urdf(path)
    except (TypeError, ValueError, OSError) as exc:
        raise UsageError("--urdf", str(exc)) from exc
    if not simulate:
        return arm, None, "URDF"
    damping = np.asarray(arm.model.damping, dtype=np.float64)
    friction = np.asarray(arm.model.friction, dtype=np.float64)
    plant = PinocchioDynamics.from_urdf(path, viscous=damping, coulomb=friction)
    model = plant.with_parameters((1.0 + MODEL_BIAS) * plant.parameters())
    return model, plant, f"URDF +{100 * MODEL_BIAS:g} %"


def run(args: argparse.Namespace) -> int:
    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..identify.data import load_measurements
    from ..identify.pipeline import STAGES, Settings, identify
    from ..model.parameters import AKB86
    from .progress import progress_bar

    if args.simulate == (args.data is not None):
        raise UsageError("DATA", "give a record (DATA) or --simulate, not both and not neither")
    if not (args.period > 0 and args.period <= 600):
        raise UsageError("--period", f"expected a period in (0, 600] s, got {args.period:g}")
    out = writable_folder(args.out, "--out", files=FILES)  # before the work
    data = plant = None
    if args.urdf is not None:
        model, plant, label = _urdf_arm(args.urdf, args.simulate)
        arm = f"the arm of {args.urdf}"
    else:
        model, label, arm = PinocchioDynamics(AKB86), "AKB86", "the PUMA 560"
        if args.simulate:
            from ..model.parameters import AKB86_PHYSICAL

            plant = PinocchioDynamics(AKB86_PHYSICAL.with_thesis_friction())
    if args.data is not None:
        try:
            data = load_measurements(args.data)
        except (ValueError, OSError) as exc:
            raise UsageError("DATA", str(exc)) from exc
        if data.n != model.n:
            raise UsageError("DATA", f"the record has {data.n} joints, {arm} has {model.n}")
    start = time.perf_counter()
    settings = Settings(period=args.period, maxiter=args.iterations, seed=args.seed)
    with progress_bar(len(STAGES), "identify", quiet=args.quiet, unit="stage") as progress:
        try:
            result = identify(model, data, plant, settings, progress=progress)
        except ValueError as exc:
            raise UsageError("DATA" if data is not None else "--simulate", str(exc)) from exc
    seconds = time.perf_counter() - start
    command = " ".join(
        ["puma-pin identify", args.data or "--simulate", f"--out {args.out}"]
        + ([f"--urdf {args.urdf}"] if args.urdf is not None else [])
        + ([f"--period {args.period:g}"] if args.period != 10.0 else [])
        + ([f"--iterations {args.iterations}"] if args.iterations != 30 else [])
        + ([f"--seed {args.seed}"] if args.seed else [])
    )
    texts = _files(result, command, seconds, label)
    well = texts.pop("_well")
    try:
        written = [write_text_atomic(out / name, text) for name, text in texts.items()]
        written += _figures(result, out)
    except OutputError as exc:
        raise UsageError("--out", str(exc)) from exc
    if not args.quiet:
        key = "consistent" if "consistent" in result.predictions else "WLS"
        ratio = result.predictions[key].ratio
        print(f"{result.base.count} base parameters; well identified: {well}")
        if ratio is not None:
            print(f"validation RMS / noise ({key}): {' '.join(f'{x:.2f}' for x in ratio)}")
        print(f"{len(written)} files in {out}/ in {seconds:.1f} s (start with IDENTIFICATION.md)")
    return 0
