"""Time to identify the PUMA 560 from 10 s of 1 kHz data, stage by stage.

    python benchmarks/bench_identify.py            # best of 3
    python benchmarks/bench_identify.py --quick    # once

The record is simulated once (the physical AKB86 with the thesis friction under computed
torque on AKB86, an optimised Fourier path of period 10 s, encoder 1e-4 rad, torque noise 0.5 %
of each joint's range); then timed: filtering and differentiation, the decimated observation
(the base regressor at every sample, the parallel decimation filter), OLS + WLS, the physically
consistent estimate, and the whole (best of the repeats, wall seconds). Last, the study's
identification extension (both 1.5 s records simulated, the Fourier path optimised, both
identified: what it adds to ``puma-pin study``), wall and CPU seconds.
"""

from __future__ import annotations

import argparse
import platform
import time
import timeit

import numpy as np
import pinocchio as pin

from puma_pin import AKB86, AKB86_PHYSICAL, PinocchioDynamics
from puma_pin.identify import (
    base_parameters,
    consistent,
    filter_measurements,
    observation,
    ols,
    optimise_excitation,
    simulate_measurements,
    wls,
)
from puma_pin.study.extensions import identification
from puma_pin.study.run import run_study
from puma_pin.study.scenarios import CONVERGENCE, THESIS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="once instead of best of 3")
    args = parser.parse_args()
    repeat = 1 if args.quick else 3
    plant = PinocchioDynamics(AKB86_PHYSICAL.with_thesis_friction())
    model = PinocchioDynamics(AKB86)
    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp, period=10.0, harmonics=5, samples=40, maxiter=30)
    record, _ = simulate_measurements(plant, model, path)
    filtered = filter_measurements(record)
    w, y = observation(plant, bp, filtered, 50)
    weights = wls(w, y, 6).sigma

    def whole() -> None:
        f = filter_measurements(record)
        ww, yy = observation(plant, bp, f, 50)
        ols(ww, yy, 6)
        consistent(plant, bp, ww, yy, wls(ww, yy, 6).sigma)

    stages = {
        "filter + differentiate": lambda: filter_measurements(record),
        "observation (regressor, decimation)": lambda: observation(plant, bp, filtered, 50),
        "OLS + WLS": lambda: (ols(w, y, 6), wls(w, y, 6)),
        "consistent (log-Cholesky)": lambda: consistent(plant, bp, w, y, weights),
        "identify from the record": whole,
    }
    print(
        f"# Identification time ({platform.machine()}, Python {platform.python_version()}, "
        f"pin {pin.__version__}, numpy {np.__version__})\n"
    )
    print(
        f"{len(record.t)} samples at 1 kHz ({record.t[-1]:g} s), {bp.count} base parameters, "
        f"{w.shape[0]} equations after decimation; best of {repeat}\n"
    )
    print("| stage | s |\n|---|---:|")
    for name, fn in stages.items():
        print(f"| {name} | {min(timeit.repeat(fn, number=1, repeat=repeat)):.3f} |")
    study = run_study([(CONVERGENCE, THESIS)], trials=1)
    times = []
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        identification(study)
        times.append((time.perf_counter() - wall, time.process_time() - cpu))
    wall_s, cpu_s = min(times)
    print(f"| study extension: identification (wall / CPU) | {wall_s:.3f} / {cpu_s:.3f} |")


if __name__ == "__main__":
    main()
