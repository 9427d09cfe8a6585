"""The simulated identification experiment the tests of ``puma_pin.identify`` and of
``puma-pin identify`` share (the ``puma`` fixture of ``conftest.py`` builds it once a session)."""

from __future__ import annotations

from dataclasses import dataclass

from puma_pin import AKB86, AKB86_PHYSICAL, PinocchioDynamics
from puma_pin.identify import (
    BaseParameters,
    Measurements,
    base_parameters,
    optimise_excitation,
    simulate_measurements,
)


@dataclass
class Experiment:
    plant: PinocchioDynamics
    model: PinocchioDynamics
    base: BaseParameters
    measured: Measurements
    exact: Measurements
    fresh: Measurements


def puma_experiment() -> Experiment:
    """The physical AKB86 with the thesis friction as the plant, computed torque on AKB86 as
    published, 5 s of an optimised Fourier path; a fresh path for cross-validation."""
    plant = PinocchioDynamics(AKB86_PHYSICAL.with_thesis_friction())
    model = PinocchioDynamics(AKB86)
    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp, period=5.0, harmonics=4, samples=40, maxiter=12)
    other = optimise_excitation(plant, bp, period=5.0, harmonics=4, samples=40, maxiter=3, seed=5)
    measured, exact = simulate_measurements(plant, model, path, encoder=1e-4, torque_noise=0.005)
    fresh, _ = simulate_measurements(plant, model, other, seed=9)
    return Experiment(plant, model, bp, measured, exact, fresh)
