"""Every controller by name, built on a controller model with given gains.

The shared property tests run over this registry (reset restores the initial state; zero error
at rest on a gravity-compensated model gives the holding torque), so a controller registered
here is checked without further wiring. The adaptive entries (``adaptive``, ``slotine-li``)
adapt Im1..Im3 within +-50 % of the model's values with the thesis's Gamma.

Every controller of the thesis's chapter 5 meets both shared properties, so none needs an
exception: the decoupled schemes (``mrac``, ``str``) add the model's gravity torque, the
perturbation schemes (``lpac``, ``lpac-pd``) the model's torque along the desired path (at rest,
its gravity torque), and resolved-acceleration control commands ``qdd = 0`` at zero error.
``slotine-li`` needs a model with a ``coriolis_matrix`` (Pinocchio's).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import check_choice
from ..dynamics.interface import LinearInParameters
from .adaptive import Adaptation, CraigAdaptive
from .base import Controller, Gains, check_model, check_model_gains
from .computed_torque import ComputedTorque
from .feedforward import Feedforward
from .mrac import MRAC
from .perturbation import GuoAngeles, LeeChung
from .pid import PD, PID
from .resolved_acceleration import ResolvedAcceleration
from .self_tuning import SelfTuning
from .slotine_li import SlotineLi

__all__ = ["CONTROLLERS", "make_controller"]


def _within_half(model: Any, gains: Gains) -> Adaptation:
    """Im1..Im3 adapted within +-50 % of ``model``'s values, the arguments checked first."""
    names = ("Im1", "Im2", "Im3")
    check_model("model", model)
    if not isinstance(model, LinearInParameters):
        raise TypeError(
            f"model must implement LinearInParameters (parameters, regressor), got "
            f"{type(model).__name__}"
        )
    check_model_gains(model, gains)
    missing = [p for p in names if p not in model.parameter_names]
    if missing:
        raise ValueError(f"model has no parameters {missing} to adapt")
    start = model.parameters()[[model.parameter_names.index(p) for p in names]]
    return Adaptation(names, (2.0, 2.0, 0.2), 0.5 * start, 1.5 * start)


def _adaptive(model: Any, gains: Gains) -> CraigAdaptive:
    return CraigAdaptive(model, gains, _within_half(model, gains))


def _slotine_li(model: Any, gains: Gains) -> SlotineLi:
    return SlotineLi(model, gains, _within_half(model, gains))


def _pd(model: Any, gains: Gains) -> PD:
    check_model_gains(model, gains)
    return PD(gains, gravity_model=model)


def _pid(model: Any, gains: Gains) -> PID:
    check_model_gains(model, gains)  # before gains are read
    return PID(Gains(gains.kp, gains.kv, np.maximum(gains.ki, 1.0), gains.n), gravity_model=model)


CONTROLLERS: dict[str, Callable[[Any, Gains], Controller]] = {
    "pd": _pd,
    "pid": _pid,
    "feedforward": Feedforward,
    "computed-torque": ComputedTorque,
    "adaptive": _adaptive,
    "slotine-li": _slotine_li,
    "mrac": MRAC,
    "str": SelfTuning,
    "lpac": LeeChung,
    "lpac-pd": GuoAngeles,
    "resolved-acceleration": lambda model, gains: ResolvedAcceleration(model, gains),
}
"""Name -> factory ``(model, gains) -> controller``; the name is the controller's ``name``."""


def make_controller(name: str, model: Any, gains: Gains | None = None) -> Controller:
    """Build controller ``name`` on ``model`` (default gains: the thesis's kp = 100, kv = 20).

    Parameters
    ----------
    name : str
        A key of :data:`~puma_pin.control.registry.CONTROLLERS` (``"pd"``,
        ``"computed-torque"``, ``"adaptive"``, ...).
    model : Dynamics
        The controller's model (the plant is a separate object).
    gains : Gains, optional
        Default ``Gains.thesis(model.n)``.

    Returns
    -------
    Controller
        The controller, with its other settings at their defaults.
    """
    factory = CONTROLLERS[check_choice("controller", name, CONTROLLERS)]
    if gains is None:
        check_model("model", model)
    return factory(model, Gains.thesis(model.n) if gains is None else gains)
