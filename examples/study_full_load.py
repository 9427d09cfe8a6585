"""
The full-load study figure
==========================

The thesis's full-load case of chapter 6: the true arm carries 2.3 kg on link 6, the controller's
model knows no load and has every inertial constant 10 % too large. Computed torque, then five
trials of Craig's adaptive computed torque (Im1-Im3 adapted), as ``puma-pin study --scenario
full-load`` runs them and draws them (``figures/error_full-load.png``).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from puma_pin.report import figures
from puma_pin.study.run import run_scenario

r = run_scenario("full-load")  # the thesis's settings: five adaptive trials
for run in r.runs:
    print(f"{run.controller:>16} trial {run.trial}: final e, joints 1-3 [deg]", run.final_deg[:3])

# %%
# Joint 3 ends near -8 deg on every trial: adapting the motor inertias cannot stand in for an
# unknown load. The estimates after each trial, Im1^, Im2^, Im3^ [kg m^2]:
print(np.round(r.estimates(), 3))

# %%
# The study's figure of this scenario, drawn by the report layer (into a temporary folder):
png = figures.error_figure(r, Path(tempfile.mkdtemp()) / "error_full-load.png")
img = plt.imread(png)
fig, ax = plt.subplots(figsize=(10, 10 * img.shape[0] / img.shape[1]), layout="constrained")
ax.imshow(img)
ax.set_axis_off()
