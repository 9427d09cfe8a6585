"""Independent-joint PD (thesis eq. 5.2) and PID with anti-windup (eq. 5.3).

``tau = Kp e + Kv ed (+ Ki int e dt) (+ g(q))`` with ``e = q_d - q``: the joints are treated as
decoupled servos; the optional gravity term comes from a controller model (PD plus gravity
compensation). The gains are torque gains here: N m/rad, N m s/rad, N m/(rad s).

Anti-windup (PID): the integral term ``Ki int e dt`` is clamped to ``+-integral_limit`` on each
joint, so a long saturation cannot wind it up beyond what one joint should ever contribute.

References
----------
R. P. Paul, *Robot Manipulators*, MIT Press, 1981 (independent-joint servos).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray
from ..dynamics.arms import arms_of
from ..dynamics.interface import Dynamics
from .base import (
    ArrayController,
    Gains,
    Reference,
    Sensed,
    check_model,
    check_period,
    law,
    positive_vector,
)

__all__ = ["PD", "PID"]


class PD(ArrayController):
    """PD servo per joint (5.2), optionally with the gravity torque of a controller model.

    Parameters
    ----------
    gains : Gains
        ``kp`` (N m/rad) and ``kv`` (N m s/rad); ``ki`` is ignored.
    gravity_model : Dynamics, optional
        If given, ``g(q)`` of this model is added (gravity compensation).
    period : float, s

    Examples
    --------
    >>> pd = PD(Gains(100.0, 20.0))
    >>> ref = Reference(np.full(6, 0.1), np.zeros(6), np.zeros(6))
    >>> pd.update(0.0, Sensed(np.zeros(6), np.zeros(6), np.zeros(6)), ref).tolist()[:2]
    [10.0, 10.0]
    """

    name = "pd"
    per_arm: tuple[str, ...] = ("_kp", "_kv")
    models = ("_gravity",)

    def __init__(
        self, gains: Gains, gravity_model: Dynamics | None = None, period: float = 0.005
    ) -> None:
        if not isinstance(gains, Gains):
            raise TypeError(f"gains must be Gains, got {type(gains).__name__}")
        if gravity_model is not None:
            check_model("gravity_model", gravity_model)
            if gravity_model.n != gains.n:
                raise ValueError(f"gravity_model has {gravity_model.n} joints, gains {gains.n}")
        self.gains, self.n, self.period = gains, gains.n, check_period(period)
        self._kp, self._kv = gains.kp[None], gains.kv[None]
        self._gravity = None if gravity_model is None else arms_of([gravity_model])
        self._init_state({})

    def _servo(self, sensed: Sensed, ref: Reference) -> FloatArray:
        tau: FloatArray = self._kp * (ref.q - sensed.q) + self._kv * (ref.qd - sensed.qd)
        if self._gravity is not None:
            tau += self._gravity.gravity(sensed.q)
        return tau

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: ``tau = kp e + kv ed`` (5.2), plus the model's ``g(q)`` if
        given."""
        return self._servo(sensed, ref)


class PID(PD):
    """PID servo per joint (5.3) with the integral term clamped to ``+-integral_limit``.

    Parameters
    ----------
    gains : Gains
        ``kp``, ``kv``, ``ki`` (N m/rad, N m s/rad, N m/(rad s)).
    integral_limit : float or (n,) float, N m
        Largest magnitude of ``Ki int e dt`` (anti-windup by clamping); default 20 N m.
    gravity_model : Dynamics, optional
    period : float, s

    The integral is a transient state: :meth:`begin_trial` clears it.
    """

    name = "pid"
    transient = ("integral",)
    per_arm: tuple[str, ...] = ("_kp", "_kv", "_ki", "_bound")

    def __init__(
        self,
        gains: Gains,
        integral_limit: ArrayLike | float = 20.0,
        gravity_model: Dynamics | None = None,
        period: float = 0.005,
    ) -> None:
        super().__init__(gains, gravity_model, period)
        if not np.any(gains.ki):
            raise ValueError("gains.ki must be > 0 on some joint for a PID (use PD otherwise)")
        self.integral_limit = positive_vector("integral_limit", integral_limit, self.n)
        ki = gains.ki
        self._ki = ki[None]
        # anti-windup: |ki * integral| <= limit (joints with ki = 0 keep no integral)
        self._bound = np.divide(self.integral_limit, ki, out=np.zeros(self.n), where=ki > 0)[None]
        self._init_state({"integral": np.zeros(self.n)})

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: PD plus ``ki`` times the clamped integral of ``e`` (5.3)."""
        integral = self._rows["integral"] + (ref.q - sensed.q) * self.period
        integral = np.clip(integral, -self._bound, self._bound)
        self._rows["integral"] = integral
        out: FloatArray = self._servo(sensed, ref) + self._ki * integral
        return out
