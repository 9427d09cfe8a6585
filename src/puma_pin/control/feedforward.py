"""Model-based feedforward plus PD (thesis eq. 5.4).

``tau = D(q_d) qdd_d + C(q_d, qd_d) + G(q_d) + Kv ed + Kp e``: the model's inverse dynamics
along the desired path (friction included when the model has it), plus a PD servo with torque
gains. With an exact model the error obeys ``D e'' + Kv e' + Kp e = 0``.

References
----------
C. H. An, C. G. Atkeson, J. M. Hollerbach, *Model-Based Control of a Robot Manipulator*, MIT
Press, 1988. P. K. Khosla, T. Kanade, "Real-time implementation and evaluation of computed-
torque scheme", IEEE Trans. Robotics and Automation 5(2), 1989.
"""

from __future__ import annotations

from .._checks import FloatArray
from ..dynamics.arms import arms_of
from ..dynamics.interface import Dynamics
from .base import ArrayController, Gains, Reference, Sensed, check_model_gains, check_period, law

__all__ = ["Feedforward"]


class Feedforward(ArrayController):
    """Feedforward of the model's inverse dynamics on the desired path, plus PD (5.4).

    Parameters
    ----------
    model : Dynamics
        The controller's model.
    gains : Gains
        Torque gains ``kp`` (N m/rad), ``kv`` (N m s/rad).
    period : float, s
    """

    name = "feedforward"
    per_arm = ("_kp", "_kv")
    models = ("_model",)

    def __init__(self, model: Dynamics, gains: Gains, period: float = 0.005) -> None:
        check_model_gains(model, gains)
        self.gains, self.n, self.period = gains, gains.n, check_period(period)
        self._kp, self._kv = gains.kp[None], gains.kv[None]
        self._model = arms_of([model])
        self._init_state({})

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: the model's ``inverse_dynamics(q_d, qd_d, qdd_d)`` plus PD
        (5.4)."""
        tau: FloatArray = self._model.inverse_dynamics(ref.q, ref.qd, ref.qdd)
        return tau + self._kp * (ref.q - sensed.q) + self._kv * (ref.qd - sensed.qd)
