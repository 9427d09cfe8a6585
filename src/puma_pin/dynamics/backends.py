"""The registry of dynamics backends: name -> factory taking an :class:`ArmParameters`.

``puma-pin validate`` and the shared property tests iterate over it, so a backend registered
here is checked against Pinocchio without further wiring. Each key is the backend's own
``name`` (a test holds them equal).

>>> sorted(BACKENDS)
['explicit', 'lagrange_euler', 'newton_euler', 'newton_euler_wo3', 'pinocchio']
>>> make("explicit").name
'explicit'
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

from .._checks import check_choice
from ..model.parameters import AKB86, ArmParameters
from .explicit import ExplicitDynamics
from .interface import Dynamics
from .lagrange_euler import LagrangeEulerDynamics
from .pinocchio_backend import PinocchioDynamics
from .recursive import NewtonEulerDynamics

__all__ = ["BACKENDS", "REFERENCE", "make"]

BACKENDS: dict[str, Callable[[ArmParameters], Dynamics]] = {
    "pinocchio": PinocchioDynamics,
    "explicit": ExplicitDynamics.from_parameters,
    "newton_euler": partial(NewtonEulerDynamics, mass_matrix="walker_orin_1"),
    "newton_euler_wo3": partial(NewtonEulerDynamics, mass_matrix="walker_orin_3"),
    "lagrange_euler": LagrangeEulerDynamics,
}
"""Every backend, by name; ``newton_euler`` uses Walker & Orin method 1, ``_wo3`` method 3."""

REFERENCE = "pinocchio"
"""The backend the others are validated against."""


def make(name: str, params: ArmParameters = AKB86) -> Dynamics:
    """Build backend ``name`` for ``params``.

    Parameters
    ----------
    name : str
        A key of :data:`~puma_pin.dynamics.backends.BACKENDS` (``"pinocchio"``,
        ``"explicit"``, ``"newton_euler"``, ...).
    params : ArmParameters
        The arm; default AKB86.

    Returns
    -------
    Dynamics
        The backend.

    Raises
    ------
    TypeError, ValueError
        For a name that is not a string, or unknown, listing the known ones.
    """
    return BACKENDS[check_choice("backend", name, BACKENDS)](params)
