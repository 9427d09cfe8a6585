"""Identification: does the model explain measurements, and which parameters do?

The layer above ``sim`` and below ``study``; it works on any
:class:`~puma_pin.dynamics.interface.LinearInParameters` model (the PUMA backends, any URDF
through ``PinocchioDynamics.from_urdf``).

============== ==============================================================================
module         what
============== ==============================================================================
``base``       base parameters: the identifiable combinations (QR with column pivoting)
``excitation`` exciting paths: Fourier series optimised for cond(Y_b) within joint limits
============== ==============================================================================
"""

from __future__ import annotations

from .base import RANK_TOLERANCE, BaseParameters, base_parameters, random_states, stacked_regressor
from .excitation import FourierPath, Limits, condition_number, optimise_excitation

__all__ = [
    "RANK_TOLERANCE",
    "BaseParameters",
    "FourierPath",
    "Limits",
    "base_parameters",
    "condition_number",
    "optimise_excitation",
    "random_states",
    "stacked_regressor",
]
