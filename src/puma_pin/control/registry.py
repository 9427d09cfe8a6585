"""Every controller by name, built on a controller model with given gains.

The shared property tests run over this registry (reset restores the initial state; zero error
at rest on a gravity-compensated model gives the holding torque), so a controller registered
here is checked without further wiring. The adaptive entry adapts Im1..Im3 within +-50 % of the
model's values with the thesis's Gamma.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .adaptive import Adaptation, CraigAdaptive
from .base import Controller, Gains
from .computed_torque import ComputedTorque
from .feedforward import Feedforward
from .pid import PD, PID

__all__ = ["CONTROLLERS", "make_controller"]


def _adaptive(model: Any, gains: Gains) -> CraigAdaptive:
    names = ("Im1", "Im2", "Im3")
    start = model.parameters()[[model.parameter_names.index(p) for p in names]]
    return CraigAdaptive(model, gains, Adaptation(names, (2.0, 2.0, 0.2), 0.5 * start, 1.5 * start))


CONTROLLERS: dict[str, Callable[[Any, Gains], Controller]] = {
    "pd": lambda model, gains: PD(gains, gravity_model=model),
    "pid": lambda model, gains: PID(
        Gains(gains.kp, gains.kv, np.maximum(gains.ki, 1.0), gains.n), gravity_model=model
    ),
    "feedforward": Feedforward,
    "computed-torque": ComputedTorque,
    "adaptive": _adaptive,
}
"""Name -> factory ``(model, gains) -> controller``; the name is the controller's ``name``."""


def make_controller(name: str, model: Any, gains: Gains | None = None) -> Controller:
    """Build controller ``name`` on ``model`` (default gains: the thesis's kp = 100, kv = 20)."""
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise ValueError(f"controller must be one of {sorted(CONTROLLERS)}, got {name!r}") from None
    return factory(model, Gains.thesis(model.n) if gains is None else gains)
