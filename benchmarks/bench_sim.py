"""Closed-loop real-time factor of the simulator, side by side in one run.

    python benchmarks/bench_sim.py            # best of 7
    python benchmarks/bench_sim.py --quick    # best of 3

The thesis path (0.5 s), computed torque at 5 ms on a 1 ms plant. Real-time factor = simulated
seconds per wall second (best of the repeats). Beside the library's ``simulate``, a bare loop of
raw Pinocchio calls written here (``pin.aba`` for the plant, ``pin.rnea`` for the controller, the
thesis's integrator in NumPy, the reference sampled up front): the floor for a Python loop.
"""

from __future__ import annotations

import argparse
import platform
import timeit
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from puma_pin import (
    AKB86,
    ComputedTorque,
    ExplicitConstants,
    ExplicitDynamics,
    Gains,
    PinocchioDynamics,
    SimulationSettings,
    simulate,
    thesis_path,
)
from puma_pin.cli.bench import bare_loop as _bare_loop

PATH = thesis_path()
DURATION = PATH.duration


def bare_loop(model: pin.Model, ctrl_model: pin.Model) -> None:
    """The floor: raw Pinocchio, the thesis's integrator (shared with ``puma-pin bench``)."""
    _bare_loop(model, ctrl_model, PATH)


def rtf(fn: Callable[[], Any], repeat: int) -> float:
    """Simulated seconds per wall second, best of ``repeat``."""
    return DURATION / min(timeit.repeat(fn, number=1, repeat=repeat))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats instead of 7")
    args = parser.parse_args()
    repeat = 3 if args.quick else 7
    print(
        f"# Closed-loop real-time factor ({platform.machine()}, Python "
        f"{platform.python_version()}, pin {pin.__version__}, numpy {np.__version__})\n"
    )
    print(f"thesis path {DURATION:g} s, 1 ms plant, 5 ms computed torque; best of {repeat}\n")
    c = ExplicitConstants.from_parameters(AKB86).scaled(0.1)
    pin_plant = PinocchioDynamics(AKB86)
    exp_plant = ExplicitDynamics.from_parameters(AKB86)
    pin_biased = PinocchioDynamics(AKB86, inertia_bias=0.1)
    exp_biased = ExplicitDynamics(c)

    def run(plant: Any, model: Any, integrator: str = "thesis") -> Callable[[], Any]:
        ctrl = ComputedTorque(model, Gains.thesis())
        settings = SimulationSettings(integrator=integrator)
        return lambda: simulate(plant, ctrl, PATH, settings)

    bare = rtf(lambda: bare_loop(pin_plant.model, pin_biased.model), repeat)
    rows = [
        ("bare loop of raw Pinocchio calls (the floor)", bare),
        (
            "simulate: Pinocchio plant, Pinocchio biased model",
            rtf(run(pin_plant, pin_biased), repeat),
        ),
        (
            "simulate: Pinocchio plant, explicit biased model",
            rtf(run(pin_plant, exp_biased), repeat),
        ),
        (
            "simulate: explicit plant, explicit biased model",
            rtf(run(exp_plant, exp_biased), repeat),
        ),
        (
            "simulate: explicit plant, Pinocchio biased model",
            rtf(run(exp_plant, pin_biased), repeat),
        ),
    ]
    for integrator in ("thesis", "euler", "rk4"):
        rows.append(
            (
                f"simulate: Pinocchio plant and model, integrator {integrator}",
                rtf(run(pin_plant, pin_biased, integrator), repeat),
            )
        )
    print("| run | real-time factor | bare loop / run |")
    print("|---|---:|---:|")
    for label, x in rows:
        print(f"| {label} | {x:.0f}x | {bare / x:.2f} |")


if __name__ == "__main__":
    main()
