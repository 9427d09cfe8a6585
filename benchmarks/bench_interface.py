"""Wrapper overhead of the public dynamics API against the raw Pinocchio calls, in one run.

    python benchmarks/bench_interface.py            # 15 repeats
    python benchmarks/bench_interface.py --quick    # 5 repeats

Each public method validates its input (shape, dtype, finiteness) and adds friction when the
model has some; the ``unchecked`` kernel skips the validation. Times are the best of the repeats;
compare the ratios, not the absolute figures (the machines are shared and noisy).
"""

from __future__ import annotations

import argparse
import platform
import timeit
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from puma_pin import AKB86, PinocchioDynamics


def best(fn: Callable[[], Any], number: int, repeat: int) -> float:
    """Best time of one call, s."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


Case = tuple[str, str, Callable[[], Any], Callable[[], Any], Callable[[], Any]]


def cases(dyn: PinocchioDynamics, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> list[Case]:
    """(method, raw call, raw, public, unchecked) for one backend."""
    model, data, k = dyn.model, dyn.model.createData(), dyn.unchecked
    tau = dyn.inverse_dynamics(q, qd, qdd)
    return [
        ("forward_dynamics", "pin.aba", lambda: pin.aba(model, data, q, qd, tau),
         lambda: dyn.forward_dynamics(q, qd, tau), lambda: k.forward_dynamics(q, qd, tau)),
        ("inverse_dynamics", "pin.rnea", lambda: pin.rnea(model, data, q, qd, qdd),
         lambda: dyn.inverse_dynamics(q, qd, qdd), lambda: k.inverse_dynamics(q, qd, qdd)),
        ("mass_matrix", "pin.crba", lambda: pin.crba(model, data, q),
         lambda: dyn.mass_matrix(q), lambda: k.mass_matrix(q)),
        ("bias_torques", "pin.nonLinearEffects", lambda: pin.nonLinearEffects(model, data, q, qd),
         lambda: dyn.bias_torques(q, qd), lambda: k.bias_torques(q, qd)),
    ]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 repeats instead of 15")
    args = parser.parse_args()
    repeat, number = (5, 5000) if args.quick else (15, 20000)
    print(
        f"# Interface overhead ({platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}, pin {pin.__version__}, numpy {np.__version__})"
    )
    print(f"best of {repeat} x {number} calls\n")
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-1, 1, (3, 6))
    for label, params in (
        ("no friction", AKB86),
        ("thesis friction", AKB86.with_thesis_friction()),
    ):
        rows = cases(PinocchioDynamics(params), q, qd, qdd)
        print(f"## {label}\n")
        print("| method | raw call | raw us | public us | public / raw | unchecked / raw |")
        print("|---|---|---:|---:|---:|---:|")
        for name, raw_name, raw, public, unchecked in rows:
            t_raw = best(raw, number, repeat)
            t_pub = best(public, number, repeat)
            t_unc = best(unchecked, number, repeat)
            print(
                f"| `{name}` | `{raw_name}` | {t_raw * 1e6:.2f} | {t_pub * 1e6:.2f} | "
                f"{t_pub / t_raw:.2f}x | {t_unc / t_raw:.2f}x |"
            )
        print()


if __name__ == "__main__":
    main()
