"""``puma-pin bench``: the benchmark suite in about a minute, one table of ratios from one run.

The measuring code lives here (the CLI layer may import Pinocchio); ``benchmarks/*.py`` call it.
Every ratio is of two times measured in the same run, best of a few repeats: the machine is
shared, so compare ratios, not absolute times. Rows:

* inverse dynamics per state: explicit model single and batch, NumPy and compiled, against a
  Python loop of ``pin.rnea`` and ``pin.rneaInParallel``;
* the recursive algorithms against their Pinocchio counterparts (Newton–Euler / ``pin.rnea``,
  Walker–Orin 1 and 3 / ``pin.crba``, forward dynamics / ``pin.aba``);
* the closed loop's real-time factor per plant, controller model and integrator beside a bare
  loop of raw Pinocchio calls;
* :func:`~puma_pin.sim.batch.simulate_batch` against sequential :func:`~puma_pin.sim.simulate`
  calls at N = 10 ... 10000 arms (sequential time: N times the time of one run, measured).
"""

from __future__ import annotations

import argparse
import os
import platform
import timeit
from collections.abc import Callable
from typing import Any

import numpy as np

from .._table import format_table
from .arguments import count

__all__ = [
    "add_parser",
    "bare_loop",
    "batch_rows",
    "best",
    "closed_loop_rows",
    "explicit_rows",
    "machine",
    "recursive_rows",
    "run",
    "states",
]

Row = tuple[str, float, str, float]
"""(what, its time in s, the reference's name, the reference's time in s)."""


def best(fn: Callable[..., Any], number: int, repeat: int) -> float:
    """Best time of one call, s."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def states(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` random states (q, qd, qdd), each (n, 6)."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (n, 6)),
        rng.uniform(-3, 3, (n, 6)),
        rng.uniform(-10, 10, (n, 6)),
    )


def machine() -> str:
    """One line on the machine and the versions that matter."""
    import pinocchio as pin

    from ..dynamics import compiled

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    numba = "off"
    if compiled.enabled():
        import numba as nb

        numba = nb.__version__
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (
        f"{cpu}, {os.cpu_count()} cores (load {load}); {platform.system()} "
        f"{platform.release()}; Python {platform.python_version()}, numpy {np.__version__}, "
        f"pin {pin.__version__}, numba {numba}"
    )


def explicit_rows(repeat: int, sizes: tuple[int, ...] = (1000,)) -> list[Row]:
    """Inverse dynamics per state: the explicit model against ``pin.rnea``."""
    import pinocchio as pin

    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitDynamics
    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..model.parameters import AKB86

    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = states(1000)
    loop = best(
        lambda: [pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(1000)], 1, repeat
    )
    loop /= 1000
    ref = "pin.rnea loop, per state"
    rows: list[Row] = []
    if hasattr(pin, "rneaInParallel"):
        pool = pin.ModelPool(model, 2)
        qt, qdt, qddt = (np.ascontiguousarray(x.T) for x in (q, qd, qdd))
        for th in (1, 2):
            t = best(lambda th=th: pin.rneaInParallel(th, pool, qt, qdt, qddt), 5, repeat) / 1000
            rows.append((f"pin.rneaInParallel, {th} thread(s), N = 1e3", t, ref, loop))
    paths = [("NumPy", False)] + ([("compiled", True)] if compiled.enabled() else [])
    par2 = next((r[1] for r in rows if "2 thread" in r[0]), None)
    for label, flag in paths:
        dyn = ExplicitDynamics.from_parameters(AKB86, compiled=flag)
        k = dyn.unchecked
        number = 2000 if flag else 200
        one = best(lambda k=k: k.inverse_dynamics(q[0], qd[0], qdd[0]), number, repeat)
        rows.append((f"explicit {label}, single call (kernel)", one, ref, loop))
        for n in sizes:
            qn, qdn, qddn = states(n)
            t = best(lambda k=k, a=qn, b=qdn, c=qddn: k.inverse_dynamics_batch(a, b, c), 3, repeat)
            rows.append((f"explicit {label}, batch N = {n:.0e}, per state", t / n, ref, loop))
            if par2 is not None:
                rows.append(
                    (f"explicit {label}, batch N = {n:.0e}", t / n, "rneaInParallel 2 thr", par2)
                )
    return rows


def recursive_rows(repeat: int) -> list[Row]:
    """The hand-written recursive algorithms against their Pinocchio counterparts, per call."""
    import pinocchio as pin

    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..dynamics.recursive import NewtonEulerDynamics
    from ..model.parameters import AKB86

    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = (x[0] for x in states(1))
    tau = pin.rnea(model, data, q, qd, qdd)
    ne1, ne3 = NewtonEulerDynamics(AKB86), NewtonEulerDynamics(AKB86, "walker_orin_3")
    rnea = best(lambda: pin.rnea(model, data, q, qd, qdd), 2000, repeat)
    crba = best(lambda: pin.crba(model, data, q), 2000, repeat)
    aba = best(lambda: pin.aba(model, data, q, qd, tau), 2000, repeat)
    return [
        ("Newton-Euler inverse dynamics", best(lambda: ne1.inverse_dynamics(q, qd, qdd), 100, repeat), "pin.rnea", rnea),  # noqa: E501
        ("Walker-Orin 1 mass matrix", best(lambda: ne1.mass_matrix(q), 30, repeat), "pin.crba", crba),  # noqa: E501
        ("Walker-Orin 3 mass matrix", best(lambda: ne3.mass_matrix(q), 30, repeat), "pin.crba", crba),  # noqa: E501
        ("forward dynamics, Walker-Orin 3 + Cholesky", best(lambda: ne3.forward_dynamics(q, qd, tau), 30, repeat), "pin.aba", aba),  # noqa: E501
    ]  # fmt: skip


def bare_loop(model: Any, ctrl_model: Any, path: Any) -> None:
    """The floor: raw Pinocchio (``pin.aba`` plant, ``pin.rnea`` computed torque), the thesis's
    integrator, the torque held for 5 steps, the reference sampled up front."""
    import pinocchio as pin

    data, cdata = model.createData(), ctrl_model.createData()
    dt, m = 0.001, 5
    steps = round(path.duration / dt)
    t = np.arange(steps + 1) * dt
    q_d, qd_d, qdd_d = path.evaluate(t)
    kp, kv = 100.0, 20.0
    q, qd = q_d[0].copy(), qd_d[0].copy()
    out_q, out_qd = np.empty((steps + 1, 6)), np.empty((steps + 1, 6))
    tau = np.zeros(6)
    for k in range(steps):
        out_q[k], out_qd[k] = q, qd
        if k % m == 0:
            cmd = qdd_d[k] + kv * (qd_d[k] - qd) + kp * (q_d[k] - q)
            tau = pin.rnea(ctrl_model, cdata, q, qd, cmd)
        qdd = pin.aba(model, data, q, qd, tau)
        qd = qd + qdd * dt
        q = q + qd * dt + (0.5 * dt * dt) * qdd


def _plants_and_models() -> dict[str, Any]:
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitConstants, ExplicitDynamics
    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..model.parameters import AKB86

    c = ExplicitConstants.from_parameters(AKB86)
    out: dict[str, Any] = {
        "Pinocchio": (PinocchioDynamics(AKB86), PinocchioDynamics(AKB86, inertia_bias=0.1)),
        "explicit NumPy": (
            ExplicitDynamics(c, compiled=False),
            ExplicitDynamics(c.scaled(0.1), compiled=False),
        ),
    }
    if compiled.enabled():
        out["explicit compiled"] = (
            ExplicitDynamics(c, compiled=True),
            ExplicitDynamics(c.scaled(0.1), compiled=True),
        )
    return out


def closed_loop_rows(repeat: int) -> list[Row]:
    """Time of one closed-loop run (thesis path, 5 ms computed torque, 1 ms plant) per plant,
    controller model and integrator, against the bare raw-Pinocchio loop."""
    from ..control.base import Gains
    from ..control.computed_torque import ComputedTorque
    from ..sim.simulate import SimulationSettings, simulate
    from ..trajectory.paths import thesis_path

    path = thesis_path()
    models = _plants_and_models()
    pin_plant, pin_model = models["Pinocchio"]
    bare = best(lambda: bare_loop(pin_plant.model, pin_model.model, path), 1, repeat)
    ref = "bare raw-Pinocchio loop"
    rows: list[Row] = [(f"bare loop ({path.duration / bare:.0f}x real time)", bare, ref, bare)]

    def run(plant: Any, model: Any, integrator: str) -> float:
        ctrl = ComputedTorque(model, Gains.thesis())
        s = SimulationSettings(integrator=integrator)
        return best(lambda: simulate(plant, ctrl, path, s), 1, repeat)

    for pname, (plant, _) in models.items():
        for mname, (_, model) in models.items():
            t = run(plant, model, "thesis")
            rows.append(
                (f"simulate: {pname} plant, {mname} model ({path.duration / t:.0f}x)", t, ref, bare)
            )
    for integrator in ("euler", "rk4"):
        t = run(pin_plant, pin_model, integrator)
        label = f"simulate: Pinocchio plant and model, {integrator} ({path.duration / t:.0f}x)"
        rows.append((label, t, ref, bare))
    return rows


def batch_rows(sizes: tuple[int, ...], numpy_up_to: int, repeat: int) -> list[Row]:
    """``simulate_batch`` (computed torque, one model, every arm its own plant) against N
    sequential ``simulate`` runs, N times the measured time of one run."""
    from ..control.base import Gains
    from ..control.computed_torque import ComputedTorque
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitConstants, ExplicitDynamics
    from ..model.parameters import AKB86
    from ..sim.batch import BatchControl, simulate_batch
    from ..sim.simulate import simulate
    from ..trajectory.paths import thesis_path

    path = thesis_path()
    models = _plants_and_models()
    one = {}
    for name, (plant, model) in models.items():
        ctrl = ComputedTorque(model, Gains.thesis())
        one[name] = best(
            lambda p=plant, c=ctrl: simulate(p, c, path), 1, 3 if name != "Pinocchio" else 5
        )
    c = ExplicitConstants.from_parameters(AKB86)
    rng = np.random.default_rng(0)
    rows: list[Row] = []
    methods = (["compiled"] if compiled.enabled() else []) + ["numpy"]
    for n in sizes:
        table = np.tile(c.vector, (n, 1)) * rng.uniform(0.95, 1.05, (n, 1))
        for method in methods:
            if method == "numpy" and n > numpy_up_to:
                continue
            flag = method == "compiled"
            plant = ExplicitDynamics(table, compiled=flag)
            control = BatchControl(ExplicitDynamics(c.scaled(0.1), compiled=flag), Gains.thesis())
            reps = repeat if n * (1 if flag else 20) <= 2000 else 1
            t = best(
                lambda p=plant, k=control, m=method: simulate_batch(p, k, path, method=m), 1, reps
            )
            rtf = n * path.duration / t
            what = f"simulate_batch {method}, N = {n} ({rtf:.0f}x real time per arm)"
            rows.append((what, t, f"{n} x simulate, Pinocchio plant", n * one["Pinocchio"]))
            seq = "explicit compiled" if flag else "explicit NumPy"
            rows.append((what, t, f"{n} x simulate, {seq} plant", n * one[seq]))
    return rows


def _table(title: str, rows: list[Row], unit: str = "us") -> str:
    scale = {"us": 1e6, "ms": 1e3, "s": 1.0}[unit]
    body = [
        [what, f"{t * scale:.3f}", ref, f"{tr * scale:.3f}", f"{tr / t:.3g}x"]
        for what, t, ref, tr in rows
    ]
    table = format_table(
        ["measured", f"time\n[{unit}]", "against", f"time\n[{unit}]", "speed-up"],
        body,
        align="lrlrr",
        markdown=True,
    )
    return f"## {title}\n\n{table}\n"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``bench`` subcommand."""
    p: argparse.ArgumentParser = sub.add_parser("bench")
    p.description = (
        "The benchmark suite in about a minute: explicit model (NumPy and compiled) against\n"
        "Pinocchio, the recursive algorithms, closed-loop real-time factors beside a bare loop,\n"
        "batched against sequential simulation. One Markdown table of ratios, all measured in\n"
        "this run (read the ratios, not the absolute times: machines are noisy)."
    )
    p.add_argument(
        "--repeat", type=count(1), default=5, metavar="N", help="repeats, best taken (default 5)"
    )
    p.add_argument("--quick", action="store_true", help="fewer repeats and sizes (a smoke run)")
    p.set_defaults(handler=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run every benchmark and print the tables (markdown)."""
    repeat = 2 if args.quick else max(1, args.repeat)
    sizes = (10, 100) if args.quick else (10, 100, 1000, 10000)
    print("# puma-pin bench\n")
    print(f"Machine: {machine()}\n")
    print("Ratios of two times measured in this run (best of the repeats); speed-up > 1: the")
    print("measured row is faster than the one it is set against.\n")
    print(_table("Inverse dynamics per state", explicit_rows(repeat)), flush=True)
    print(_table("Recursive algorithms per call", recursive_rows(repeat)), flush=True)
    print(_table("Closed loop, one 0.5 s run", closed_loop_rows(repeat), "ms"), flush=True)
    print(_table("Batched against sequential simulation", batch_rows(sizes, 1000, repeat), "s"))
    return 0
