"""The thesis path under a 2.3 kg load: computed torque beside Craig's adaptive controller.

python examples/animation.py               # writes animation.html (open it in a browser)
"""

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
print(animate([fixed, trials[-1]], "animation.html", labels=labels, payload=2.3))
