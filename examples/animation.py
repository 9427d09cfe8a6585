"""
The animation page
==================

The thesis path under a 2.3 kg load, computed torque beside Craig's adaptive controller's fifth
trial, as a self-contained 3-D page (MeshCat's viewer inside, no network needed; the ``viz``
extra). Play, pause, scrub, slow motion, a choice of trial; the desired (green) and actual (red)
flange paths.

``python examples/animation.py`` writes ``animation.html``; another path may be given as the
argument.
"""

# %%
# The page this example wrote when the site was built:
# :download:`arm_animation.html <arm_animation.html>` (about 1 MB; opens in a browser).
import sys

from puma_pin import (
    AKB86,
    Adaptation,
    ComputedTorque,
    CraigAdaptive,
    ExplicitConstants,
    ExplicitDynamics,
    Gains,
    animate,
    run_trials,
    simulate,
    thesis_path,
)

plant = ExplicitDynamics.from_parameters(AKB86.with_payload(2.3))  # the true arm, full load
model = ExplicitDynamics(ExplicitConstants.from_parameters(AKB86).scaled(0.1))  # +10 %, no load
fixed = simulate(plant, ComputedTorque(model, Gains.thesis()), thesis_path())
adaptive = CraigAdaptive(model, Gains.thesis(), Adaptation.thesis([1.14, 4.71, 0.827]))
trials = run_trials(5, plant, adaptive, thesis_path())
labels = ["computed torque", "adaptive, trial 5"]
out = sys.argv[1] if len(sys.argv) > 1 else "animation.html"
print(animate([fixed, trials[-1]], out, labels=labels, payload=2.3).name)
