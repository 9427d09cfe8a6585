"""Identification with large Coulomb friction: the equations near velocity reversals.

A UR5 whose Coulomb friction (5 N m) outweighs its wrist's inertia sticks at each velocity
reversal: the friction there is not ``coulomb sign(qd)``, and the decimation filter smears the
``sign qd`` column's step besides. Before these equations were dropped, cross-validation
RMS / noise reached ~8 on joints 4-6; the test below measures both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from puma_pin import PinocchioDynamics
from puma_pin.dynamics.pinocchio_backend import example_robot_urdf
from puma_pin.identify import BaseParameters, base_parameters, optimise_excitation
from puma_pin.identify.data import (
    REVERSAL_SPEED,
    Measurements,
    decimation_rows,
    filter_measurements,
    near_reversal,
    simulate_measurements,
)
from puma_pin.identify.estimate import observation, wls
from puma_pin.identify.pipeline import Settings, identify
from puma_pin.identify.validate import predict

FACTOR = 50
COULOMB = 5.0
"""N m on every joint: 17 times the wrist's inertial torque on the path (0.3 kg m^2 armature
at ~1 rad/s^2)."""


@dataclass
class Sticky:
    plant: PinocchioDynamics
    base: BaseParameters
    measured: Measurements
    fresh: Measurements


@pytest.fixture(scope="module")
def sticky() -> Sticky:
    """The UR5 with armature, viscous and large Coulomb friction as the plant; computed torque
    on it with every parameter +10 %; 6 s of an exciting path, a fresh one to validate."""
    plant = PinocchioDynamics.from_urdf(
        example_robot_urdf(), armature=[0.3] * 6, viscous=[2.0] * 6, coulomb=[COULOMB] * 6
    )
    model = plant.with_parameters(1.1 * plant.parameters())
    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp, period=6.0, harmonics=4, samples=30, maxiter=5)
    other = optimise_excitation(plant, bp, period=6.0, harmonics=4, samples=30, maxiter=2, seed=3)
    measured, _ = simulate_measurements(plant, model, path)
    fresh, _ = simulate_measurements(plant, model, other, seed=1)
    return Sticky(plant, bp, measured, fresh)


def _ratio(s: Sticky, speed: float) -> np.ndarray:
    w, y = observation(s.plant, s.base, filter_measurements(s.measured), FACTOR, speed)
    est = wls(w, y, 6)
    ratio = predict(s.plant, s.base, [est], s.fresh, factor=FACTOR, speed=speed)["WLS"].ratio
    assert ratio is not None
    return ratio


def test_cross_validation_explains_the_data_down_to_the_noise(sticky: Sticky) -> None:
    ratio = _ratio(sticky, REVERSAL_SPEED)
    assert np.all(ratio <= 1.2), ratio


def test_keeping_the_reversals_is_what_failed(sticky: Sticky) -> None:
    """The cause, measured: the same data with every equation kept miss by far more."""
    assert _ratio(sticky, 0.0)[3:].min() > 2.0


def test_near_reversal_marks_rows_within_the_filter_reach_of_a_slow_joint() -> None:
    dt, factor = 0.001, 10
    t = np.arange(0.0, 4.0, dt)
    qd = np.column_stack([np.cos(np.pi * t), np.ones_like(t)])  # joint 1 reverses at 0.5, 1.5 s
    q = np.cumsum(qd, axis=0) * dt
    meas = Measurements(t, q, np.zeros_like(q), qd, np.zeros_like(q))
    rows = decimation_rows(len(t), dt, factor)
    near = near_reversal(meas, factor, speed=0.1)
    assert near.shape == (len(t[rows]), 2)
    assert not near[:, 1].any()  # joint 2 never slows
    reach = rows.start * dt  # s
    slow = np.abs(qd[:, 0]) < 0.1
    times = t[rows]
    gap = np.array([np.min(np.abs(t[slow] - x)) for x in times])
    np.testing.assert_array_equal(near[:, 0], gap <= reach + 1e-9)
    assert near[:, 0].any() and not near[:, 0].all()


def test_dropped_equations_are_zero_rows_and_not_counted(sticky: Sticky) -> None:
    f = filter_measurements(sticky.measured)
    w, y = observation(sticky.plant, sticky.base, f, FACTOR, REVERSAL_SPEED)
    near = near_reversal(f, FACTOR).ravel()
    assert 0 < near.sum() < len(near)
    assert not w[near].any() and not y[near].any()
    assert np.all(np.any(w[~near] != 0.0, axis=1))


def test_speed_refused_by_name(sticky: Sticky) -> None:
    f = filter_measurements(sticky.measured)
    with pytest.raises(ValueError, match="speed"):
        observation(sticky.plant, sticky.base, f, FACTOR, -1.0)
    with pytest.raises(ValueError, match="qd"):
        near_reversal(sticky.measured, FACTOR)


@pytest.mark.slow
def test_the_pipeline_drops_them_by_default() -> None:
    """``identify`` on the same arm (its Settings.speed): every joint within 1.2 of the noise."""
    plant = PinocchioDynamics.from_urdf(
        example_robot_urdf(), armature=[0.3] * 6, viscous=[2.0] * 6, coulomb=[COULOMB] * 6
    )
    model = plant.with_parameters(1.1 * plant.parameters())
    settings = Settings(period=5.0, harmonics=3, samples=30, maxiter=4)
    result = identify(model, plant=plant, settings=settings)
    assert result.dropped > 0 and result.equations > 0
    ratio = result.predictions["WLS"].ratio
    assert ratio is not None and np.all(ratio <= 1.2), ratio
