"""Explicit versus recursive dynamics, side by side in one run: times and operation counts.

    python benchmarks/bench_dynamics.py            # full run (about a minute)
    python benchmarks/bench_dynamics.py --quick    # fewer repeats, no N = 1e5

Times are the best of several repeats (``timeit``), per state or per call; compare the ratios,
not the absolute figures, the machines are shared and noisy. Operation counts are instrumented
(:mod:`puma_pin.dynamics.opcount`): every multiplication and addition the code executes on one
state.
"""

from __future__ import annotations

import argparse
import platform
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from puma_pin import AKB86, LagrangeEulerDynamics, NewtonEulerDynamics, PinocchioDynamics
from puma_pin.cli.bench import best, states
from puma_pin.dynamics import explicit as ex
from puma_pin.dynamics.newton_euler import build_chain, rne
from puma_pin.dynamics.opcount import OpCounter
from puma_pin.dynamics.walker_orin import cholesky_solve, mass_matrix_1, mass_matrix_3


def explicit_vs_rnea(quick: bool) -> list[tuple[str, float]]:
    """Per-state inverse dynamics: explicit single, explicit batch, pin.rnea loop, in parallel."""
    rows = []
    rep = 3 if quick else 15
    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = states(1000)
    t_loop = (
        best(lambda: [pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(1000)], 1, rep)
        / 1000
    )
    rows.append(("pin.rnea, Python loop over 1e3 states", t_loop))
    if hasattr(pin, "rneaInParallel"):
        pool = pin.ModelPool(model, 2)
        qt, qdt, qddt = (np.ascontiguousarray(x.T) for x in (q, qd, qdd))
        for threads in (1, 2):
            t = best(lambda th=threads: pin.rneaInParallel(th, pool, qt, qdt, qddt), 5, rep) / 1000
            rows.append((f"pin.rneaInParallel, {threads} thread(s), 1e3 states", t))
    dyn = ex.ExplicitDynamics.from_parameters(AKB86)
    rows.append(
        ("explicit, single call", best(lambda: dyn.inverse_dynamics(q[0], qd[0], qdd[0]), 200, rep))
    )
    for n in (1000, 10000) if quick else (1000, 10000, 100000):
        qn, qdn, qddn = states(n)
        t = best(lambda a=qn, b=qdn, c=qddn: dyn.inverse_dynamics_batch(a, b, c), 1, rep) / n
        rows.append((f"explicit, batch N = {n:.0e}", t))
    return [(name, t) for name, t in rows] + [("__ref__", t_loop)]


def recursive_per_call(quick: bool) -> list[tuple[str, float]]:
    """Per-call times of the recursive algorithms and Pinocchio's."""
    rep = 3 if quick else 15
    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = (x[0] for x in states(1))
    tau = pin.rnea(model, data, q, qd, qdd)
    ne1, ne3, le = (
        NewtonEulerDynamics(AKB86),
        NewtonEulerDynamics(AKB86, "walker_orin_3"),
        LagrangeEulerDynamics(AKB86),
    )
    return [
        ("pin.rnea", best(lambda: pin.rnea(model, data, q, qd, qdd), 2000, rep)),
        ("Newton-Euler (puma_pin)", best(lambda: ne1.inverse_dynamics(q, qd, qdd), 200, rep)),
        ("pin.crba", best(lambda: pin.crba(model, data, q), 2000, rep)),
        ("Walker-Orin method 1 mass matrix", best(lambda: ne1.mass_matrix(q), 50, rep)),
        ("Walker-Orin method 3 mass matrix", best(lambda: ne3.mass_matrix(q), 50, rep)),
        ("pin.aba", best(lambda: pin.aba(model, data, q, qd, tau), 2000, rep)),
        (
            "forward dynamics, Walker-Orin 1 + Cholesky",
            best(lambda: ne1.forward_dynamics(q, qd, tau), 50, rep),
        ),
        (
            "forward dynamics, Walker-Orin 3 + Cholesky",
            best(lambda: ne3.forward_dynamics(q, qd, tau), 50, rep),
        ),
        ("Lagrange-Euler inverse dynamics", best(lambda: le.inverse_dynamics(q, qd, qdd), 20, rep)),
    ]


def operation_counts() -> dict[str, dict[str, int]]:
    """Instrumented counts for one state of the AKB86 arm."""
    chain = build_chain(AKB86)
    out: dict[str, dict[str, int]] = {}

    def run(name: str, body: Callable[[OpCounter, list[Any], list[Any], list[Any]], Any]) -> None:
        c = OpCounter()
        q, qd, qdd = ([c.wrap(x) for x in v] for v in (x[0] for x in states(1, seed=5)))
        body(c, q, qd, qdd)
        out[name] = c.as_dict()

    up = (0.0, 0.0, AKB86.gravity)
    im = AKB86.motor_inertias.tolist()
    run(
        "Newton-Euler inverse dynamics",
        lambda c, q, qd, qdd: rne(chain, q, qd, qdd, up, sincos=c.sincos),
    )
    run(
        "Walker-Orin method 1 mass matrix",
        lambda c, q, qd, qdd: mass_matrix_1(chain, q, im, c.sincos),
    )
    run(
        "Walker-Orin method 3 mass matrix",
        lambda c, q, qd, qdd: mass_matrix_3(chain, q, im, c.sincos),
    )
    m = mass_matrix_3(chain, states(1)[0][0].tolist(), im)
    run(
        "Cholesky solve (6 x 6)",
        lambda c, q, qd, qdd: cholesky_solve([[c.wrap(x) for x in r] for r in m], qd),
    )

    def fd(
        c: OpCounter, q: list[Any], qd: list[Any], qdd: list[Any], method: Callable[..., Any]
    ) -> None:
        b = rne(chain, q, qd, [0.0] * 6, up, sincos=c.sincos)
        mm = method(chain, q, im, c.sincos)
        cholesky_solve(mm, [t - bi for t, bi in zip(qdd, b, strict=True)])

    run("forward dynamics, Walker-Orin 1", lambda c, q, qd, qdd: fd(c, q, qd, qdd, mass_matrix_1))
    run("forward dynamics, Walker-Orin 3", lambda c, q, qd, qdd: fd(c, q, qd, qdd, mass_matrix_3))

    def explicit_id(c: OpCounter, q: list[Any], qd: list[Any], qdd: list[Any]) -> None:
        trig = [c.sincos(q[i]) for i in (1, 2, 3, 4)]
        s23 = trig[0][0] * trig[1][1] + trig[0][1] * trig[1][0]
        c23 = trig[0][1] * trig[1][1] - trig[0][0] * trig[1][0]
        t = (*(v for sc in trig for v in sc), s23, c23)
        k = tuple(c.wrap(v) for v in ex.ExplicitConstants.from_parameters(AKB86).values)
        motion = [*qdd, *(qd[i] * qd[j] for i, j in ex.PAIRS), *(v * v for v in qd), 1.0]
        tau: list[Any] = [0.0] * 6
        for entries, contract in ex._STAGES:
            contract(tau, entries(t, k), motion)

    run("explicit model inverse dynamics (puma_pin)", explicit_id)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    versions = f"{platform.python_version()}, numpy {np.__version__}, pin {pin.__version__}"
    print(f"# bench_dynamics ({versions})\n")

    rows = explicit_vs_rnea(args.quick)
    ref = dict(rows)["__ref__"]
    print("## Inverse dynamics per state: explicit model vs pin.rnea\n")
    print("| method | us / state | speed-up vs pin.rnea loop |\n|---|---:|---:|")
    for name, t in rows:
        if name != "__ref__":
            print(f"| {name} | {t * 1e6:.3f} | {ref / t:.2f}x |")
    x, y = np.random.default_rng(0).random((2, 1000))
    per_element = best(lambda: x * y, 2000, 5) / 1000
    print(f"\nnumpy's x * y on 1e3 float64 elements: {per_element * 1e9:.2f} ns per element; the")
    print("explicit model's instrumented operation count times this is the floor of a numpy batch.")

    print("\n## Recursive algorithms per call\n")
    rec = recursive_per_call(args.quick)
    base = dict(rec)
    print("| algorithm | us / call | ratio to Pinocchio's counterpart |\n|---|---:|---:|")
    pairs = {
        "Newton-Euler": "pin.rnea",
        "Walker-Orin method": "pin.crba",
        "forward dynamics": "pin.aba",
        "Lagrange-Euler": "pin.rnea",
    }
    for name, t in rec:
        counterpart = next((v for k, v in pairs.items() if name.startswith(k)), None)
        ratio = f"{t / base[counterpart]:.0f}x {counterpart}" if counterpart else "1"
        print(f"| {name} | {t * 1e6:.1f} | {ratio} |")

    print("\n## Floating-point operations for one state (instrumented)\n")
    print(
        "| computation | mul | add | total | trivial (x0, x1, +0) | non-trivial | sin/cos | sqrt |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, c in operation_counts().items():
        trivial = c["trivial_mul"] + c["trivial_add"]
        print(
            f"| {name} | {c['mul']} | {c['add']} | {c['total']} | {trivial} | {c['nontrivial']} | "
            f"{c['trig']} | {c['sqrt']} |"
        )
    print("\nAKB86 quotes 1560 operations for the recursive Newton-Euler, 1165 (739 mul + 426 add)")
    print("for the full explicit model and 305 for its abbreviated form.")


if __name__ == "__main__":
    main()
