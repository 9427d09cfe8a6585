"""Computed torque (thesis eq. 5.6-5.7), its command accelerations (5.10-5.12) and reduced
models (Leahy et al.).

``tau = D~(q) qdd* + [c(q, qd)] + [g(q)] + [tau_f(qd)]`` where the bracketed terms are the
controller model's Coriolis/centrifugal, gravity and friction torques, each kept or dropped by
:class:`ModelTerms`, and ``D~`` is the model's mass matrix, full, diagonal, or block-diagonal
(arm joints 1-3 and wrist joints 4-6 decoupled). The command acceleration ``qdd*`` is one of

================= ======== ================================================================
``command``       equation ``qdd*``
================= ======== ================================================================
``"pd"``          5.7      ``qdd_d + Kv ed + Kp e`` (the thesis's choice)
``"position"``    5.10     ``Kp (q_d - q) - Kv qd`` (no desired velocity or acceleration)
``"velocity"``    5.11     ``Kp e + Kv ed`` (no desired acceleration)
``"pid"``         5.12     ``qdd_d + Kv ed + Kp e + Ki int e dt``
================= ======== ================================================================

With an exact, full model and ``"pd"`` the error obeys ``e'' + Kv e' + Kp e = 0`` (5.9).

References
----------
M. B. Leahy, G. N. Saridis, "Compensation of industrial manipulator dynamics", Int. J. Robotics
Research 8(4), 1989; M. B. Leahy, K. P. Valavanis, G. N. Saridis, "Evaluation of dynamic models
for PUMA robot control", IEEE Trans. Robotics and Automation 5(2), 1989.
P. K. Khosla, T. Kanade, IEEE Trans. Robotics and Automation 5(2), 1989 (5.10, 5.11).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import FloatArray
from ..dynamics.arms import Arms, arms_of
from ..dynamics.interface import Dynamics
from .base import (
    ArrayController,
    Gains,
    Reference,
    Sensed,
    check_model_gains,
    check_period,
    law,
    rows,
)

__all__ = ["COMMANDS", "MASS_FORMS", "ComputedTorque", "ModelTerms", "pd_command"]

COMMANDS = ("pd", "position", "velocity", "pid")
"""The command accelerations (5.7, 5.10, 5.11, 5.12)."""

MASS_FORMS = ("full", "diagonal", "block")
"""Mass-matrix reductions: all of D, its diagonal, or its arm (1-3) and wrist (4-6) blocks."""


@dataclass(frozen=True)
class ModelTerms:
    """Which parts of the controller model computed torque uses (Leahy et al.'s reduced models).

    ============ ======= ===============================================================
    field        default meaning
    ============ ======= ===============================================================
    mass         "full"  ``"full"``, ``"diagonal"`` or ``"block"`` (arm / wrist) mass matrix
    coriolis     True    add the Coriolis and centrifugal torque ``c(q, qd)``
    gravity      True    add the gravity torque ``g(q)``
    friction     True    add the model's friction ``tau_f(qd)`` (nothing if it has none)
    ============ ======= ===============================================================
    """

    mass: str = "full"
    coriolis: bool = True
    gravity: bool = True
    friction: bool = True

    def __post_init__(self) -> None:
        if self.mass not in MASS_FORMS:
            raise ValueError(f"ModelTerms.mass must be one of {MASS_FORMS}, got {self.mass!r}")
        for f in ("coriolis", "gravity", "friction"):
            if not isinstance(getattr(self, f), bool):
                raise TypeError(f"ModelTerms.{f} must be a bool, got {getattr(self, f)!r}")

    @property
    def is_full(self) -> bool:
        """True when nothing is dropped: ``tau`` is the model's inverse dynamics at ``qdd*``."""
        return self.mass == "full" and self.coriolis and self.gravity and self.friction


def reduce_mass(m: FloatArray, form: str) -> FloatArray:
    """The mass matrix (..., 6, 6) in one of :data:`MASS_FORMS` (``"block"``: joints 0-2 and
    3-5).

    >>> reduce_mass(np.ones((6, 6)), "block")[0].tolist()
    [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    """
    if form == "full":
        return m
    keep = np.eye(m.shape[-1], dtype=bool)
    if form == "block":
        keep[:3, :3] = keep[3:, 3:] = True
    out: FloatArray = np.where(keep, m, 0.0)
    return out


def pd_command(
    kp: FloatArray, kv: FloatArray, q: FloatArray, qd: FloatArray, ref: Reference
) -> FloatArray:
    """The command acceleration 5.7, ``qdd_d + Kv ed + Kp e`` (rows or one arm; numba compiles
    this function's own source for the one-arm compiled run, :mod:`puma_pin.sim.hold`)."""
    q_d, qd_d, qdd_d = ref
    servo = kp * (q_d - q) + kv * (qd_d - qd)
    return qdd_d + servo


class ComputedTorque(ArrayController):
    """Computed-torque control on a controller model (5.6-5.7).

    Parameters
    ----------
    model : Dynamics
        The controller's model (the thesis: the explicit model with +10 % inertial constants).
    gains : Gains
        ``kp`` (1/s^2), ``kv`` (1/s) and, for ``command="pid"``, ``ki`` (1/s^3).
    command : str
        One of ``COMMANDS``; default ``"pd"`` (5.7).
    terms : ModelTerms
        Reduced-model choices; default the full model.
    period : float, s

    Examples
    --------
    >>> from puma_pin import AKB86, PinocchioDynamics
    >>> ct = ComputedTorque(PinocchioDynamics(AKB86), Gains.thesis())
    >>> at_rest = Sensed(np.zeros(6), np.zeros(6), np.zeros(6))
    >>> hold = ct.update(0.0, at_rest, Reference(np.zeros(6), np.zeros(6), np.zeros(6)))
    >>> bool(np.allclose(hold, PinocchioDynamics(AKB86).gravity(np.zeros(6))))
    True
    """

    name = "computed-torque"
    transient = ("integral",)
    per_arm = ("_kp", "_kv", "_ki")
    models = ("_kernel",)
    shared = ("command", "terms")

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        command: str = "pd",
        terms: ModelTerms | None = None,
        period: float = 0.005,
    ) -> None:
        check_model_gains(model, gains)
        if command not in COMMANDS:
            raise ValueError(f"command must be one of {COMMANDS}, got {command!r}")
        if command == "pid" and not np.any(gains.ki):
            raise ValueError("command 'pid' needs gains.ki > 0 on some joint")
        terms = ModelTerms() if terms is None else terms
        if not isinstance(terms, ModelTerms):
            raise TypeError(f"terms must be ModelTerms, got {type(terms).__name__}")
        self.model, self.gains, self.command, self.terms = model, gains, command, terms
        self._full = terms.is_full
        self.n, self.period = gains.n, check_period(period)
        self._kp, self._kv, self._ki = gains.kp[None], gains.kv[None], gains.ki[None]
        self._kernel: Arms = arms_of([model])
        self._init_state({"integral": np.zeros(self.n)})

    def command_acceleration(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The command acceleration ``qdd*`` of the chosen command form; advances the PID
        integral.

        Parameters
        ----------
        sensed : Sensed
            One arm's measurements, (n,) each, or rows (N, n).
        ref : Reference
            The reference, shaped as ``sensed``.

        Returns
        -------
        (n,) or (N, n) float ndarray, rad/s^2
            ``qdd*``, shaped as ``sensed.q``.
        """
        if np.ndim(sensed.q) == 1:
            out: FloatArray = self._command(rows(sensed), rows(ref))[0]
            return out
        return self._command(sensed, ref)

    def _command(self, sensed: Sensed, ref: Reference) -> FloatArray:
        if self.command == "pd":
            return pd_command(self._kp, self._kv, sensed.q, sensed.qd, ref)
        e = ref.q - sensed.q
        if self.command == "position":
            out: FloatArray = self._kp * e - self._kv * sensed.qd
            return out
        servo = self._kp * e + self._kv * (ref.qd - sensed.qd)
        if self.command == "velocity":
            return servo
        if self.command == "pid":
            self._rows["integral"] = self._rows["integral"] + e * self.period
            servo = servo + self._ki * self._rows["integral"]
        return ref.qdd + servo

    def _torque(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """``D~(q) qdd + [c] + [g] + [tau_f]`` on the model, rows."""
        k, t = self._kernel, self.terms
        if self._full:
            return k.inverse_dynamics(q, qd, qdd)
        tau: FloatArray = np.einsum("nij,nj->ni", reduce_mass(k.mass_matrix(q), t.mass), qdd)
        friction = k.friction(qd)
        gravity = k.gravity(q)
        if t.coriolis:
            tau += k.bias_torques(q, qd) - gravity - friction
        if t.gravity:
            tau += gravity
        if t.friction:
            tau += friction
        return tau

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: the model's torque at the command acceleration (5.6-5.7)."""
        return self._torque(sensed.q, sensed.qd, self._command(sensed, ref))
