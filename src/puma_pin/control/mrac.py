"""Model reference adaptive control, gradient approach (Dubowsky & DesForges 1979; thesis eq.
5.13-5.15).

Each joint is treated as a decoupled second-order system with a slowly varying effective mass
``M_i``. The reference model (5.13) is ``a y'' + b y' + y = r``; under the PD law
``tau = g^(q) + kp (r - x) - kv x'`` the joint obeys (5.14)-(5.15)

    alpha x'' + beta x' + x = r,      alpha = M / kp,   beta = (kv + d) / kp,

(``d`` the joint's unknown viscous damping; the motor constant ``k_m`` of (5.14) is 1: the
command is a torque). The model-following error ``e = y - x`` filtered by
the reference model's own polynomial (the stabilising choice of Dubowsky & DesForges' ``q``s),
``eps = a e'' + b e' + e``, equals ``(alpha - a) x'' + (beta - b) x'``: the gradient of
``f = eps^2 / 2`` with respect to ``alpha`` and ``beta`` is ``eps x''`` and ``eps x'``
(the MIT rule), normalised here so a step can never overshoot (Astrom & Wittenmark 1995, 5.3):

    d alpha = -gamma T eps x'' / (mu + x''^2 + x'^2),   d beta = -gamma T eps x' / (mu + ...).

The gains follow by differentiating ``alpha = M / kp`` and ``beta = (kv + d) / kp`` with ``M``
and ``d`` held constant (the slow-variation assumption) and ``alpha`` approximated by ``a``:

    d kp = -(kp / a) d alpha,        d kv = kp d beta + b d kp.

Reference input: ``r = a qdd_d + b qd_d + q_d``, so the reference model's output is the desired
path itself (the path's derivatives are known; this is the model's inverse, applied exactly),
``e = q_d - q`` and ``eps = a ed' + b ed + e`` with ``ed' = qdd_d - qdd`` (the measured
acceleration, as Craig's W). The law is ``tau = g^(q) + kp (r - q) - kv qd``.

Settings fixed once by a stated rule (never retuned per scenario):

* reference model: computed torque's closed loop, ``s^2 + kv s + kp`` of :class:`Gains`
  (thesis: a double pole at -10), so ``a = 1 / kp``, ``b = kv / kp``;
* initial gains: the matched ones on the controller model's effective inertia at the path's
  start, ``kp = D^_ii / a``, ``kv = b kp`` (:data:`~puma_pin.control._joint.Q_NOMINAL`);
* ``gamma = sqrt(kp) / 2`` (adaptation at most half as fast as the reference model: the time-
  scale separation the slow-variation assumption needs), ``mu = 1 (rad/s^2)^2``;
* the gains are kept within ``[1/4, 4]`` times their initial values (projection).

References
----------
S. Dubowsky, D. T. DesForges, "The application of model-referenced adaptive control to robotic
manipulators", ASME J. Dynamic Systems, Measurement and Control 101, 1979, pp. 193-200.
K. J. Astrom, B. Wittenmark, *Adaptive Control*, 2nd ed., 1995, sec. 5.2-5.3 (the MIT rule).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import FloatArray, check_real, check_vector
from ..dynamics.arms import arms_of
from ..dynamics.interface import Dynamics
from ._joint import Q_NOMINAL, by_arm, effective_inertia
from .base import ArrayController, Gains, Reference, Sensed, check_model_gains, check_period, law

__all__ = ["MRAC", "MRACSettings"]


@dataclass(frozen=True)
class MRACSettings:
    """Open settings of :class:`MRAC` (module docstring: the rule behind each default).

    ============== ============= ===========================================================
    field          unit          meaning
    ============== ============= ===========================================================
    rate           --            ``gamma / sqrt(kp)``: adaptation rate relative to the model
    mu             (rad/s^2)^2   normalisation of the gradient step
    gain_bounds    --            (low, high) factors on the initial gains (projection)
    q_nominal      rad           where the initial effective inertias are read
    gravity        --            add the model's gravity torque ``g^(q)``
    ============== ============= ===========================================================
    """

    rate: float = 0.5
    mu: float = 1.0
    gain_bounds: tuple[float, float] = (0.25, 4.0)
    q_nominal: tuple[float, ...] = field(default=Q_NOMINAL)
    gravity: bool = True

    def __post_init__(self) -> None:
        check_real("MRACSettings.rate", self.rate, low=0.0)
        check_real("MRACSettings.mu", self.mu, low=0.0, strict=True)
        lo, hi = self.gain_bounds
        if not (0.0 < lo <= 1.0 <= hi and np.isfinite(hi)):
            raise ValueError(
                f"MRACSettings.gain_bounds must be (low, high) with 0 < low <= 1 <= high, got "
                f"{self.gain_bounds}"
            )
        check_vector("MRACSettings.q_nominal", self.q_nominal, len(self.q_nominal))
        if not isinstance(self.gravity, bool):
            raise TypeError(f"MRACSettings.gravity must be a bool, got {self.gravity!r}")


class MRAC(ArrayController):
    """Dubowsky & DesForges' gradient MRAC: per-joint PD gains adapted to a reference model.

    Parameters
    ----------
    model : Dynamics
        The controller's model: its gravity torque and its effective inertias at
        ``settings.q_nominal`` (the initial gains).
    gains : Gains
        The reference model ``s^2 + kv s + kp`` (1/s^2, 1/s): computed torque's closed loop.
    settings : MRACSettings, optional
    period : float, s

    The adapted gains ``kp``, ``kv`` (N m/rad, N m s/rad) are learned state (they carry over
    between trials) and are the controller's record. ``a``, ``b``, ``gamma``, ``kp_bounds`` and
    ``kv_bounds`` are one arm's (n,) numbers, (N, n) rows for a controller of N arms.
    """

    name = "mrac"
    per_arm = ("_a", "_b", "_gamma", "_mu", "_kp_lo", "_kp_hi", "_kv_lo", "_kv_hi")
    models = ("_gravity",)

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: MRACSettings | None = None,
        period: float = 0.005,
    ) -> None:
        check_model_gains(model, gains)
        s = MRACSettings() if settings is None else settings
        if not isinstance(s, MRACSettings):
            raise TypeError(f"settings must be MRACSettings, got {type(s).__name__}")
        self.n, self.period, self.settings = gains.n, check_period(period), s
        a, b = 1.0 / gains.kp, gains.kv / gains.kp  # (5.13)
        self._a, self._b = a[None], b[None]
        self._gamma = (s.rate * np.sqrt(gains.kp))[None]
        self._mu = np.full((1, 1), s.mu)
        mass = effective_inertia(model, s.q_nominal)
        kp0 = mass / a
        kv0 = b * kp0
        self._kp_lo, self._kp_hi = (s.gain_bounds[0] * kp0)[None], (s.gain_bounds[1] * kp0)[None]
        self._kv_lo, self._kv_hi = (s.gain_bounds[0] * kv0)[None], (s.gain_bounds[1] * kv0)[None]
        self._gravity = arms_of([model]) if s.gravity else None
        self.record_names = tuple(f"kp{i + 1}" for i in range(self.n)) + tuple(
            f"kv{i + 1}" for i in range(self.n)
        )
        self._init_state({"kp": kp0, "kv": kv0})

    @property
    def a(self) -> FloatArray:
        """``a = 1 / kp`` of the reference model (5.13), s^2."""
        return by_arm(self._a, self.arms)

    @property
    def b(self) -> FloatArray:
        """``b = kv / kp`` of the reference model (5.13), s."""
        return by_arm(self._b, self.arms)

    @property
    def gamma(self) -> FloatArray:
        """The adaptation rate ``gamma = rate sqrt(kp)``, 1/s."""
        return by_arm(self._gamma, self.arms)

    @property
    def kp_bounds(self) -> tuple[FloatArray, FloatArray]:
        """``(low, high)`` of the adapted ``kp``, N m/rad."""
        return by_arm(self._kp_lo, self.arms), by_arm(self._kp_hi, self.arms)

    @property
    def kv_bounds(self) -> tuple[FloatArray, FloatArray]:
        """``(low, high)`` of the adapted ``kv``, N m s/rad."""
        return by_arm(self._kv_lo, self.arms), by_arm(self._kv_hi, self.arms)

    def record_rows(self) -> FloatArray:
        """What each arm records after an update.

        Returns
        -------
        (N, 2 n) float ndarray
            The adapted ``kp`` (N m/rad), then ``kv`` (N m s/rad), per arm.
        """
        return np.concatenate([self._rows["kp"], self._rows["kv"]], axis=1)

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: ``kp (r - q) - kv qd`` with the adapted gains (``r`` the
        reference model's input), plus the model's gravity; then the gains' gradient update."""
        a, b, kp, kv = self._a, self._b, self._rows["kp"], self._rows["kv"]
        e, ed, edd = ref.q - sensed.q, ref.qd - sensed.qd, ref.qdd - sensed.qdd
        r = a * ref.qdd + b * ref.qd + ref.q  # the reference model's output is q_d
        tau: FloatArray = kp * (r - sensed.q) - kv * sensed.qd
        if self._gravity is not None:
            tau += self._gravity.gravity(sensed.q)
        # gradient (MIT rule, normalised) on alpha = M / kp, beta = (kv + d) / kp
        eps = a * edd + b * ed + e
        x1, x2 = sensed.qd, sensed.qdd
        step = self._gamma * self.period * eps / (self._mu + x2 * x2 + x1 * x1)
        d_alpha, d_beta = -step * x2, -step * x1
        d_kp = -(kp / a) * d_alpha  # alpha approximated by a (Dubowsky & DesForges)
        new_kp = np.clip(kp + d_kp, self._kp_lo, self._kp_hi)
        d_kp = new_kp - kp
        new_kv = np.clip(kv + kp * d_beta + b * d_kp, self._kv_lo, self._kv_hi)
        self._rows["kp"], self._rows["kv"] = new_kp, new_kv
        return tau
