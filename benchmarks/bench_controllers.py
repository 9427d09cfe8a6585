"""Cost of one controller update, every registered controller, side by side in one run.

    python benchmarks/bench_controllers.py            # best of 7
    python benchmarks/bench_controllers.py --quick    # best of 3

Each controller is built by ``make_controller`` on the explicit model (``slotine-li`` on the
Pinocchio model: it needs the Coriolis matrix) and updated along the thesis path at its 5 ms
period, as the simulator calls it; the figure is microseconds per update, best of the repeats.
The study's ranking measures the same quantity inside its own run (``REPORT.md``).
"""

from __future__ import annotations

import argparse
import platform
import timeit

import numpy as np

from puma_pin import (
    AKB86,
    CONTROLLERS,
    ExplicitDynamics,
    PinocchioDynamics,
    Reference,
    Sensed,
    make_controller,
    thesis_path,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats instead of 7")
    repeat = 3 if parser.parse_args().quick else 7
    t = np.arange(100) * 0.005
    q, qd, qdd = thesis_path().evaluate(t)
    samples = [
        (Sensed(q[k] - 1e-3, qd[k], qdd[k]), Reference(q[k], qd[k], qdd[k])) for k in range(100)
    ]
    explicit, pinocchio = ExplicitDynamics.from_parameters(AKB86), PinocchioDynamics(AKB86)
    print(f"# Controller update cost (Python {platform.python_version()}, best of {repeat})\n")
    print("| controller | us / update |\n|---|---:|")
    for name in sorted(CONTROLLERS):
        ctrl = make_controller(name, pinocchio if name == "slotine-li" else explicit)

        def run(ctrl: object = ctrl) -> None:
            ctrl.reset()  # type: ignore[attr-defined]
            for k, (sensed, ref) in enumerate(samples):
                ctrl.update(k * 0.005, sensed, ref)  # type: ignore[attr-defined]

        best = min(timeit.repeat(run, number=1, repeat=repeat))
        print(f"| {name} | {1e6 * best / len(samples):.0f} |")


if __name__ == "__main__":
    main()
