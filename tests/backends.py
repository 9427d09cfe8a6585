"""The registry of dynamics backends the shared property tests run over.

Each later backend adds one line here and gets every interface property test for free.
"""

from __future__ import annotations

from collections.abc import Callable

from puma_pin import ArmParameters, Dynamics, PinocchioDynamics
from puma_pin.explicit import ExplicitDynamics

BACKENDS: dict[str, Callable[[ArmParameters], Dynamics]] = {
    "pinocchio": PinocchioDynamics,
    "explicit": ExplicitDynamics.from_parameters,
}
