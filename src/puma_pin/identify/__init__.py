"""Identification: does the model explain measurements, and which parameters do?

The layer above ``sim`` and below ``study``; it works on any
:class:`~puma_pin.dynamics.interface.LinearInParameters` model (the PUMA backends, any URDF
through ``PinocchioDynamics.from_urdf``).

============== ==============================================================================
module         what
============== ==============================================================================
``base``       base parameters: the identifiable combinations (QR with column pivoting)
``excitation`` exciting paths: Fourier series optimised for cond(Y_b) within joint limits
``data``       measurements: CSV / .npz loading, simulated "measured" data, zero-phase filtering,
               differentiation and decimation (the same filter on regressor and torques),
               the equations near velocity reversals (where Coulomb's sign qd fails)
``estimate``   OLS, WLS (standard deviations, relative %), physically consistent (log-Cholesky)
``validate``   cross-validation on a fresh record, the estimates side by side
``pipeline``   :func:`~.pipeline.identify`: all of it, as ``puma-pin identify`` runs it
============== ==============================================================================

A typical run (``puma-pin identify`` does this and writes the report)::

    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp)
    measured, _ = simulate_measurements(plant, model, path)       # or load_measurements(file)
    w, y = observation(plant, bp, filter_measurements(measured), 50, REVERSAL_SPEED)
    weighted = wls(w, y, plant.n)
    physical = consistent(plant, bp, w, y, weighted.sigma)
    cross_validate(plant, bp, weighted, fresh).ratio                 # RMS / noise, ~1
"""

from __future__ import annotations

from .base import RANK_TOLERANCE, BaseParameters, base_parameters, random_states, stacked_regressor
from .data import (
    REVERSAL_SPEED,
    Measurements,
    decimate,
    filter_measurements,
    load_measurements,
    near_reversal,
    simulate_measurements,
)
from .estimate import WELL_IDENTIFIED, Estimate, consistent, observation, ols, wls
from .excitation import FourierPath, Limits, condition_number, optimise_excitation
from .validate import Prediction, compare, cross_validate

__all__ = [
    "RANK_TOLERANCE",
    "REVERSAL_SPEED",
    "WELL_IDENTIFIED",
    "BaseParameters",
    "Estimate",
    "FourierPath",
    "Limits",
    "Measurements",
    "Prediction",
    "base_parameters",
    "compare",
    "condition_number",
    "consistent",
    "cross_validate",
    "decimate",
    "filter_measurements",
    "load_measurements",
    "near_reversal",
    "observation",
    "ols",
    "optimise_excitation",
    "random_states",
    "simulate_measurements",
    "stacked_regressor",
    "wls",
]
