"""
Computed torque against adaptive control
========================================

The thesis's closed loop: the explicit model is the true arm, the controller's model has every
inertial constant 10 % too large. Computed torque on that model is beside five trials of Craig's
adaptive computed torque, which adapts the motor inertias Im1-Im3 and keeps its estimates from
one trial to the next.

Run as a script, ``python examples/closed_loop.py docs/closed_loop.png`` writes the README's
figure.
"""

import sys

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
    max_abs_error,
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

# %%
# The largest error of joints 1-3 (degrees), computed torque and the fifth adaptive trial:
print(np.degrees(max_abs_error(fixed)[:3]).round(2))
print(np.degrees(max_abs_error(trials[-1])[:3]).round(2))

# %%
# The position error of joints 1-3 over the 0.5 s path:
fig, axes = plt.subplots(1, 3, figsize=(10, 3), sharey=True, layout="constrained")
for j, ax in enumerate(axes):
    ax.plot(fixed.t * 1e3, np.degrees(fixed.e[:, j]), "k--", label="computed torque")
    for i, r in enumerate(trials, start=1):
        ax.plot(r.t * 1e3, np.degrees(r.e[:, j]), lw=1, label=f"adaptive, trial {i}")
    ax.set(title=f"joint {j + 1}", xlabel="time (ms)")
    ax.grid(alpha=0.3)
axes[0].set_ylabel("position error (deg)")
axes[-1].legend(fontsize=7)
if len(sys.argv) > 1:
    fig.savefig(sys.argv[1], dpi=110)
    print(sys.argv[1])
