"""puma_pin: dynamics, simulation and control of the PUMA 560 arm, backed by Pinocchio.

Joints are indexed 0..5 in code (1..6 in the thesis and in AKB86). SI units, radians.
"""

from .dynamics import Dynamics
from .parameters import AKB86, FULL_LOAD, HALF_LOAD, POSES, ArmParameters, Link
from .pinocchio_backend import PinocchioDynamics

__all__ = [
    "AKB86",
    "FULL_LOAD",
    "HALF_LOAD",
    "POSES",
    "ArmParameters",
    "Dynamics",
    "Link",
    "PinocchioDynamics",
]
__version__ = "0.1.0"
