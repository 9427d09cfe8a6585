"""
A small Monte Carlo sweep
=========================

``puma-pin robustness`` in small: 100 arms with every inertial constant off by up to ±10 %,
computed torque on the nominal model against five trials of adaptive control (Im1..Im3 adapted).
The full sweep (``--samples 10000``, on local processes or a Dask cluster) gives the same
numbers per arm; only the histograms fill in.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from puma_pin.report.robustness import format_robustness, robustness_figure
from puma_pin.study.robustness import RobustnessSettings, run_robustness

result = run_robustness(RobustnessSettings(samples=100, spread=0.1, trials=5, chunk=100))
print(format_robustness(result))

# %%
# The histograms of ``puma-pin robustness`` (max and final error per joint), drawn by the report
# layer into a temporary folder:
png = robustness_figure(result, Path(tempfile.mkdtemp()) / "robustness.png")
img = plt.imread(png)
fig, ax = plt.subplots(figsize=(10, 10 * img.shape[0] / img.shape[1]), layout="constrained")
ax.imshow(img)
ax.set_axis_off()
