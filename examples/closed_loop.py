"""Computed torque against Craig's adaptive computed torque on the thesis path: the README figure.

python examples/closed_loop.py            # writes docs/closed_loop.png
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from puma_pin import (
    AKB86,
    Adaptation,
    ComputedTorque,
    CraigAdaptive,
    ExplicitConstants,
    ExplicitDynamics,
    Gains,
    run_trials,
    simulate,
    thesis_path,
)

plant = ExplicitDynamics.from_parameters(AKB86)  # the true arm
model = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(0.1))  # +10 % inertia
path = thesis_path()  # every joint 0.1 -> 1.1 rad in 0.5 s
fixed = simulate(plant, ComputedTorque(model, Gains.thesis()), path)
adaptive = CraigAdaptive(model, Gains.thesis(), Adaptation.thesis([1.14, 4.71, 0.827]))
trials = run_trials(5, plant, adaptive, path)

fig, axes = plt.subplots(1, 3, figsize=(10, 3), sharey=True, layout="constrained")
for j, ax in enumerate(axes):
    ax.plot(fixed.t * 1e3, np.degrees(fixed.e[:, j]), "k--", label="computed torque")
    for i, r in enumerate(trials, start=1):
        ax.plot(r.t * 1e3, np.degrees(r.e[:, j]), lw=1, label=f"adaptive, trial {i}")
    ax.set(title=f"joint {j + 1}", xlabel="time (ms)")
    ax.grid(alpha=0.3)
axes[0].set_ylabel("position error (deg)")
axes[-1].legend(fontsize=7)
out = Path(__file__).resolve().parents[1] / "docs" / "closed_loop.png"
fig.savefig(out, dpi=110)
print(out)
