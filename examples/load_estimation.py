"""
Load estimation
===============

Beyond the thesis (its chapter 7): adapt the payload's mass ``m6`` and first moment ``MZ6`` with
all six motor inertias, instead of the thesis's Im1-Im3 only. At full load (2.3 kg, unknown to
the controller's model) the thesis's scheme ends with joint 3 beyond 8 deg; the extended one
brings every joint's final error under the goal within five trials.
"""

import matplotlib.pyplot as plt
import numpy as np

from puma_pin.study.extensions import GOAL_DEG, worst_final
from puma_pin.study.run import run_scenario

thesis = run_scenario("full-load")
estimated = run_scenario("load-estimation", "full-load")
for label, r in (("Im1-Im3 (thesis)", thesis), ("Im1-Im6, m6, MZ6", estimated)):
    worst = [worst_final(r, k) for k in range(1, len(r.adaptive) + 1)]
    print(f"{label:>18}: worst final |e| per trial [deg]", np.round(worst, 2))
print("goal:", GOAL_DEG, "deg")

# %%
# The largest final error over the six joints, trial by trial:
fig, ax = plt.subplots(figsize=(6, 3.2), layout="constrained")
for label, r in (("Im1-Im3 (thesis)", thesis), ("Im1-Im6, m6, MZ6", estimated)):
    trials = range(1, len(r.adaptive) + 1)
    ax.semilogy(trials, [worst_final(r, k) for k in trials], "o-", label=label)
ax.axhline(GOAL_DEG, color="k", lw=0.8, ls=":", label=f"goal {GOAL_DEG} deg")
ax.set(xlabel="adaptive trial", ylabel="max |final e| over joints (deg)", title="full load")
ax.legend()
ax.grid(alpha=0.3, which="both")
