"""The multi-rate simulator (thesis chapter 6): a plant stepped at ``dt``, a controller at its
period with the torque held in between, repeated trials, error metrics.

Layer 4: may import every layer below (model, kinematics, dynamics, trajectory, control).

* :mod:`.integrators` -- the registry of plant integrators (the thesis's, semi-implicit Euler,
  RK4);
* :mod:`.simulate` -- ``simulate``, ``run_trials``, settings, the frozen ``SimulationResult``;
* :mod:`.metrics` -- maximum, final and RMS tracking error.
"""
