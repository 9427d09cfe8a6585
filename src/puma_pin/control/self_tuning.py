"""Indirect self-tuning regulator: per-joint ARMA model by RLS, pole placement (Koivo & Guo
1983; Walters & Bayoumi 1982; thesis eq. 5.16).

Each joint is a decoupled second-order ARMA model, sampled at the controller period ``T``,

    y(k) = -a1 y(k-1) - a2 y(k-2) + b1 u(k-1) + b2 u(k-2)                        (5.16)

with ``y`` the joint angle and ``u = tau - g^(q)`` the torque beyond the model's gravity
torque. ``theta = [a1, a2, b1, b2]`` is estimated by recursive least squares with forgetting
and a bounded covariance (:mod:`.rls`; the torque is scaled by ``u_ref = 2 D^_ii / T^2`` in the
regressor, so every entry of theta is of order one). From the estimates, at every update
(certainty equivalence):

* **pole placement** (Walters & Bayoumi) on the tracking error ``e = y_d - y``: ``u_fb`` from
  ``R(q^-1) u_fb = S(q^-1) e`` with ``R = 1 + r1 q^-1``, ``S = s0 + s1 q^-1`` solving the
  Diophantine equation ``A R + B S = A_c`` (a 3x3 Sylvester system; a joint whose estimates
  make it singular, or whose ``b1 + b2 <= 0``, keeps its previous regulator);
* **feedforward** of the desired path through the estimated model,
  ``u_ff = A(q^-1) y_d(k+1) / B(1)``: the inverse of A, with B replaced by its static gain so
  the sampled zero near ``z = -1`` is never inverted (the zero-phase-error idea of Tomizuka
  1987); ``y_d(k +- 1)`` from the reference's derivatives, to second order in ``T``.

``tau = g^(q) + u_ff + u_fb``; on a joint that is exactly the estimated ARMA model the error
obeys ``A_c(q) e = B(q) w`` with ``w`` the feedforward's residual (its static-gain and
second-order approximations), so the poles of the error are those placed.

Settings fixed once by a stated rule (never retuned per scenario):

* model order 2 with one delay (5.16), as both papers;
* ``A_c(z) = (z - p)^2 (z - p_o)``: ``p`` the sampled double pole of computed torque's closed
  loop ``s^2 + kv s + kp`` (``p = exp(-sqrt(kp) T)``: -10 -> 0.951 at 5 ms), the observer pole
  ``p_o = exp(-2 sqrt(kp) T)`` twice as fast;
* the prior: the ZOH samples of a double integrator with the controller model's effective
  inertia at the path's start, ``a1 = -2, a2 = 1, b1 = b2 = T^2 / (2 D^_ii)``; its covariance
  ``P0 = diag(1e-4, 1e-4, 1, 1) / sigma^2`` with ``sigma = 1e-4 rad`` (the equation error's
  expected size: a 10 % inertia error times a typical ``qdd T^2``); the forgetting factor and
  the covariance bound of :class:`~puma_pin.control.rls.RLSSettings`.

References
----------
A. J. Koivo, T.-H. Guo, "Adaptive linear controller for robotic manipulators", IEEE Trans.
Automatic Control 28(2), 1983. R. G. Walters, M. M. Bayoumi, "Application of a self-tuning
pole-placement regulator to an industrial manipulator", Proc. 21st IEEE CDC, 1982.
K. J. Astrom, B. Wittenmark, *Adaptive Control*, 2nd ed., 1995, ch. 3 (indirect STR).
M. Tomizuka, "Zero phase error tracking algorithm for digital control", ASME JDSMC 109, 1987.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import FloatArray, check_real, check_vector
from ..dynamics.arms import arms_of
from ..dynamics.interface import Dynamics
from ._joint import Q_NOMINAL, by_arm, effective_inertia, where_arms
from .base import ArrayController, Gains, Reference, Sensed, check_model_gains, check_period, law
from .rls import RLSSettings, rls_update_arms

__all__ = ["SelfTuning", "SelfTuningSettings", "place_poles"]


@dataclass(frozen=True)
class SelfTuningSettings:
    """Open settings of :class:`SelfTuning` (module docstring: the rule behind each default).

    ============== ====== =============================================================
    field          unit   meaning
    ============== ====== =============================================================
    rls            --     :class:`~puma_pin.control.rls.RLSSettings`
    sigma          rad    the equation error's expected size (scales the prior's P0)
    observer       --     the observer pole's speed relative to the closed loop's
    q_nominal      rad    where the prior's effective inertias are read
    gravity        --     add the model's gravity torque ``g^(q)``
    ============== ====== =============================================================
    """

    rls: RLSSettings = field(default_factory=RLSSettings)
    sigma: float = 1e-4
    observer: float = 2.0
    q_nominal: tuple[float, ...] = field(default=Q_NOMINAL)
    gravity: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.rls, RLSSettings):
            raise TypeError(f"SelfTuningSettings.rls must be RLSSettings, got {self.rls!r}")
        check_real("SelfTuningSettings.sigma", self.sigma, low=0.0, strict=True)
        check_real("SelfTuningSettings.observer", self.observer, low=0.0, strict=True)
        check_vector("SelfTuningSettings.q_nominal", self.q_nominal, len(self.q_nominal))
        if not isinstance(self.gravity, bool):
            raise TypeError(f"SelfTuningSettings.gravity must be a bool, got {self.gravity!r}")


def place_poles(theta: FloatArray, closed: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Solve ``A R + B S = A_c`` for ``n`` joints at once.

    Parameters
    ----------
    theta : (n, 4) float
        ``[a1, a2, b1, b2]`` of ``A = z^2 + a1 z + a2``, ``B = b1 z + b2``.
    closed : (3,) or (n, 3) float
        ``[c1, c2, c3]`` of ``A_c = z^3 + c1 z^2 + c2 z + c3``.

    Returns
    -------
    rst : (n, 3) float
        ``[r1, s0, s1]`` of ``R = z + r1``, ``S = s0 z + s1`` (nan where singular).
    ok : (n,) bool
        Where the Sylvester matrix is well conditioned and ``b1 + b2 > 0``.

    >>> b = 0.005**2 / 4.0  # a double integrator of 2 kg m^2 sampled at 5 ms
    >>> rst, ok = place_poles(np.array([[-2.0, 1.0, b, b]]), np.array([-2.7, 2.43, -0.729]))
    >>> r1, s0, s1 = rst[0]
    >>> closed = np.polyadd(np.polymul([1, -2, 1], [1, r1]), np.polymul([b, b], [s0, s1]))
    >>> bool(ok[0]), np.round(closed, 10).tolist()  # (z - 0.9)^3
    (True, [1.0, -2.7, 2.43, -0.729])
    """
    a1, a2, b1, b2 = theta.T
    n = len(theta)
    sylvester = np.zeros((n, 3, 3))
    sylvester[:, 0, 0], sylvester[:, 0, 1] = 1.0, b1
    sylvester[:, 1, 0], sylvester[:, 1, 1], sylvester[:, 1, 2] = a1, b2, b1
    sylvester[:, 2, 0], sylvester[:, 2, 2] = a2, b2
    c = np.broadcast_to(closed, (n, 3))
    rhs = np.stack([c[:, 0] - a1, c[:, 1] - a2, c[:, 2]], axis=1)
    ok = (b1 + b2 > 0.0) & _well_conditioned(sylvester, 1e10)
    out = np.full((n, 3), np.nan)
    if ok.any():
        out[ok] = np.linalg.solve(sylvester[ok], rhs[ok][:, :, None])[:, :, 0]
    return out, ok


def _well_conditioned(m: FloatArray, limit: float) -> np.ndarray[Any, Any]:
    """Whether each (3, 3) matrix of ``m`` has a 2-norm condition number below ``limit``: as
    ``np.linalg.cond(m) < limit``, with the SVD only where the Frobenius condition number
    (its inverse by the adjugate) leaves it open (``cond_2 <= cond_F <= 3 cond_2``)."""
    adj = np.cross(m[..., [1, 2, 0], :], m[..., [2, 0, 1], :])  # rows of the adjugate's transpose
    det = np.einsum("...j,...j->...", m[..., 0, :], adj[..., 0, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        norms = np.sum(m * m, axis=(-2, -1)) * np.sum(adj * adj, axis=(-2, -1))
        cond_f = np.sqrt(norms) / np.abs(det)
    out: np.ndarray[Any, Any] = cond_f < (1.0 - 1e-3) * limit
    open_ = ~out & ~(cond_f > 3.0 * (1.0 + 1e-3) * limit)  # NaN (singular) included
    if open_.any():
        out[open_] = np.linalg.cond(m[open_]) < limit
    return out


class SelfTuning(ArrayController):
    """Indirect self-tuning pole-placement regulator per joint (5.16; module docstring).

    Parameters
    ----------
    model : Dynamics
        The controller's model: its gravity torque and its effective inertias (the prior).
    gains : Gains
        The target closed loop ``s^2 + kv s + kp`` (1/s^2, 1/s), sampled at ``period``.
    settings : SelfTuningSettings, optional
    period : float, s
        ``T``, the sampling period of (5.16).

    Learned state (carried between trials): ``theta`` (n, 4) in scaled units (``b`` times
    ``u_ref``), ``P`` (n, 4, 4), the regulator ``rst`` (n, 3). The record is ``theta``, row by
    row, in SI units (``b`` in rad/(N m)). ``u_ref`` and ``closed`` are one arm's numbers,
    rows for a controller of N arms.
    """

    name = "str"
    transient = ("y1", "y2", "u1", "u2", "ufb1", "e1", "count")
    per_arm = ("_u_ref", "_closed", "_tmax", "_forgetting")
    models = ("_gravity",)

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: SelfTuningSettings | None = None,
        period: float = 0.005,
    ) -> None:
        check_model_gains(model, gains)
        s = SelfTuningSettings() if settings is None else settings
        if not isinstance(s, SelfTuningSettings):
            raise TypeError(f"settings must be SelfTuningSettings, got {type(s).__name__}")
        n, T = gains.n, check_period(period)
        self.n, self.period, self.settings = n, T, s
        mass = effective_inertia(model, s.q_nominal)
        u_ref = 2.0 * mass / T**2  # N m/rad: the prior's b1 = b2 = 1 in scaled units
        wn = np.sqrt(gains.kp)
        zeta = gains.kv / (2.0 * wn)
        # the sampled poles of s^2 + kv s + kp: z = exp(s T); a double pole for kv = 2 sqrt(kp)
        roots = np.stack(
            [-zeta * wn + np.emath.sqrt(zeta**2 - 1.0) * wn,
             -zeta * wn - np.emath.sqrt(zeta**2 - 1.0) * wn], axis=1,
        )  # fmt: skip
        z = np.exp(roots * T)
        am1, am2 = -(z[:, 0] + z[:, 1]).real, (z[:, 0] * z[:, 1]).real  # z^2 + am1 z + am2
        po = np.exp(-s.observer * wn * T)
        closed = np.stack([am1 - po, am2 - am1 * po, -am2 * po], axis=1)
        theta0 = np.tile([-2.0, 1.0, 1.0, 1.0], (n, 1))
        p0 = np.tile(np.diag([1e-4, 1e-4, 1.0, 1.0]) / s.sigma**2, (n, 1, 1))
        self._u_ref, self._closed = u_ref[None], closed[None]
        self._tmax = (s.rls.trace_limit * np.einsum("nii->n", p0))[None]
        self._forgetting = np.full((1, 1), s.rls.forgetting)
        rst0, ok = place_poles(theta0, closed)
        if not ok.all():  # pragma: no cover - the prior is a double integrator: always coprime
            raise ValueError("the prior model admits no pole placement")
        self._gravity = arms_of([model]) if s.gravity else None
        self.record_names = tuple(
            f"{c}{i + 1}" for i in range(n) for c in ("a1_", "a2_", "b1_", "b2_")
        )
        z6 = np.zeros(n)
        self._init_state(
            {
                "theta": theta0, "P": p0, "rst": rst0,
                "y1": z6, "y2": z6, "u1": z6, "u2": z6, "ufb1": z6, "e1": z6,
                "count": np.zeros(1),
            }
        )  # fmt: skip

    @property
    def u_ref(self) -> FloatArray:
        """The torque scale ``2 D^_ii / T^2`` of the regressor, N m/rad."""
        return by_arm(self._u_ref, self.arms)

    @property
    def closed(self) -> FloatArray:
        """``[c1, c2, c3]`` of each joint's placed polynomial ``A_c`` (n, 3)."""
        return by_arm(self._closed, self.arms)

    @property
    def _trace_max(self) -> FloatArray:
        """The covariance bound, the largest ``trace(P)`` of each joint."""
        return by_arm(self._tmax, self.arms)

    def record_rows(self) -> FloatArray:
        """What each arm records after an update.

        Returns
        -------
        (N, 4 n) float ndarray
            Each joint's estimates ``[a1, a2, b1, b2]`` in SI units (``b`` in rad/(N m)), joint
            by joint, per arm.
        """
        theta = self._rows["theta"].copy()
        theta[..., 2:] /= self._u_ref[..., None]
        out: FloatArray = theta.reshape(self.arms, -1)
        return out

    def _estimate(self, y: FloatArray) -> None:
        """The estimation and controller steps, on the arms with two samples before."""
        st, (arms, n) = self._rows, y.shape
        learn = st["count"][:, 0] >= 2.0
        if not learn.any():
            return
        phi = np.stack([-st["y1"], -st["y2"], st["u1"], st["u2"]], axis=-1)
        theta, p = rls_update_arms(st["theta"], st["P"], phi, y, self._forgetting, self._tmax)
        # controller step: a joint whose estimates admit no placement keeps its regulator
        rst, ok = place_poles(theta.reshape(arms * n, 4), self._closed.reshape(arms * n, 3))
        rst = np.where(ok[:, None], rst, st["rst"].reshape(arms * n, 3))
        new = {"theta": theta, "P": p, "rst": rst.reshape(arms, n, 3)}
        for k, v in new.items():
            st[k] = where_arms(learn, v, st[k])

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: the RLS estimate of each joint's model, then the pole-
        placement regulator (5.16)."""
        st, T = self._rows, self.period
        y = sensed.q
        self._estimate(y)  # y(k) against the two samples before
        theta, rst = st["theta"], st["rst"]
        a1, a2, b1, b2 = (theta[..., i] for i in range(4))
        r1, s0, s1 = (rst[..., i] for i in range(3))
        e = ref.q - y
        u_fb = -r1 * st["ufb1"] + s0 * e + s1 * st["e1"]
        ay = (1.0 + a1 + a2) * ref.q + T * (1.0 - a2) * ref.qd + 0.5 * T**2 * (1.0 + a2) * ref.qdd
        b = b1 + b2
        u_ff = np.divide(ay, b, out=np.zeros_like(ay), where=b > 0.0)  # scaled units
        u = u_ff + u_fb  # scaled: u / u_ref
        st["y2"], st["y1"] = st["y1"], y.copy()
        st["u2"], st["u1"] = st["u1"], u
        st["ufb1"], st["e1"] = u_fb, e
        st["count"] = st["count"] + 1.0
        tau: FloatArray = u * self._u_ref
        if self._gravity is not None:
            tau += self._gravity.gravity(y)
        return tau
