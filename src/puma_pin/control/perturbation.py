"""Linear perturbation adaptive control (Lee & Chung 1982; thesis eq. 5.17-5.19) and Guo &
Angeles' PD variant (1989).

Both add to the model's torque along the desired path (5.17),

    tau = D^(q_d) qdd_d + C^(q_d, qd_d) + G^(q_d) + delta_tau,

a perturbation torque that drives the deviation from the desired path to zero, computed from a
linear model of that deviation (5.19), identified on line per joint by recursive least squares
(:mod:`.rls`). The deviation is ``dx = [dq, dqd] = [q - q_d, qd - qd_d] = -[e, ed]``.

**Lee & Chung** (:class:`LeeChung`): per joint, the sampled perturbation model
``dx(k+1) = F dx(k) + G dtau(k)``; the velocity row ``dqd(k+1) = f21 dq + f22 dqd + g2 dtau`` is
identified (``theta = [f21, f22, g2]``), the position row follows from it by the trapezoidal
rule, ``dq(k+1) = dq + T (dqd(k) + dqd(k+1)) / 2``. A discrete linear-quadratic regulator
``dtau = -K dx`` on ``(F, G)`` with weights ``Q = diag(kp^2, kv^2 - 2 kp) T``,
``R = T / D^_ii^2``: on the continuous double integrator ``D^_ii dq'' = dtau`` these weights
give exactly computed torque's closed loop ``s^2 + kv s + kp`` (for ``qdd = v``, cost
``q1 x^2 + q2 x'^2 + v^2`` gives ``K = [sqrt(q1), sqrt(q2 + 2 sqrt(q1))]``). The Riccati
equation is solved at every update (doubling algorithm).

**Guo & Angeles** (:class:`GuoAngeles`): the perturbation model reparameterised so that least
squares gives what the PD gains need, ``dtau = m dqdd + c dqd + k dq`` per joint
(``theta = [m, c, k]``, the measured acceleration as in Craig's W), and the PD gains solved
directly from it by matching ``s^2 + kv s + kp``: ``Kp = m kp - k``, ``Kv = m kv - c``
(clipped at zero), ``dtau = Kp e + Kv ed``. Simpler and cheaper than Lee & Chung's (no Riccati
equation), as the thesis says.

Settings fixed once by a stated rule (never retuned per scenario):

* the LQ weights above (the closed loop of computed torque's kp = 100, kv = 20);
* the priors from the controller model's effective inertia at the path's start
  (:data:`~puma_pin.control._joint.Q_NOMINAL`): ``f21 = 0, f22 = 1, g2 = T / D^_ii`` with prior
  standard deviations ``kp T``, ``kv T`` (a spring and a damper as stiff as the loop itself) and
  100 % of ``g2``, against an equation error of 1 % of ``T`` rad/s; ``m = D^_ii, c = k = 0``
  with standard deviations ``m``, ``m kv``, ``m kp``, against an equation error of 1 % of
  ``m kp`` N m;
* the forgetting factor and the covariance bound of
  :class:`~puma_pin.control.rls.RLSSettings` (the same as the self-tuning regulator's).

Both identify in closed loop without external excitation: along the desired path the
perturbation torque is a function of the deviation (``dtau = -K dx``), so the regression is
close to degenerate and the estimates drift with the data (the study measures the effect over
repeated trials); the covariance bound keeps them finite, not right.

References
----------
C. S. G. Lee, M. J. Chung, "An adaptive control strategy for computer-based manipulators",
Proc. 21st IEEE CDC, 1982; IEEE Trans. Automatic Control 29(9), 1984.
L. Guo, J. Angeles, "Controller estimation for the adaptive control of robotic manipulators",
IEEE Trans. Robotics and Automation 5(3), 1989.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import FloatArray, check_vector
from ..dynamics.arms import arms_of
from ..dynamics.interface import Dynamics
from ._joint import Q_NOMINAL, by_arm, effective_inertia, where_arms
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
from .rls import RLSSettings, rls_update_arms

__all__ = ["GuoAngeles", "LeeChung", "PerturbationSettings", "discrete_lqr"]


@dataclass(frozen=True)
class PerturbationSettings:
    """Open settings of :class:`LeeChung` and :class:`GuoAngeles` (module docstring).

    ============== ====== =============================================================
    field          unit   meaning
    ============== ====== =============================================================
    rls            --     :class:`~puma_pin.control.rls.RLSSettings`
    q_nominal      rad    where the prior's effective inertias are read
    ============== ====== =============================================================
    """

    rls: RLSSettings = field(default_factory=RLSSettings)
    q_nominal: tuple[float, ...] = field(default=Q_NOMINAL)

    def __post_init__(self) -> None:
        if not isinstance(self.rls, RLSSettings):
            raise TypeError(f"PerturbationSettings.rls must be RLSSettings, got {self.rls!r}")
        check_vector("PerturbationSettings.q_nominal", self.q_nominal, len(self.q_nominal))


def discrete_lqr(
    f: FloatArray, g: FloatArray, q: FloatArray, r: FloatArray, iterations: int = 60
) -> tuple[FloatArray, FloatArray]:
    """The discrete LQ gains of ``n`` single-input systems at once (of N groups of them).

    The discrete algebraic Riccati equation ``S = Q + F^T S F - F^T S G (R + G^T S G)^-1 G^T S
    F`` is solved by the structure-preserving doubling algorithm (quadratic convergence, a
    dozen steps from scratch; Chu et al. 2004), then ``K = (R + G^T S G)^-1 G^T S F``. The
    doubling stops when the ``n`` solutions have converged; with a leading shape (the arms of
    a controller), each group of ``n`` stops on its own, so its gains are what it gets alone.

    Parameters
    ----------
    f : (..., n, 2, 2) float
    g : (..., n, 2) float
    q : (..., n, 2, 2) float
        State weights (symmetric, >= 0).
    r : (..., n) float
        Input weights, > 0.

    Returns
    -------
    k : (..., n, 2) float
        ``u = -k x``.
    s : (..., n, 2, 2) float
        The Riccati solution.

    >>> T = 0.01
    >>> f, g = np.array([[[1.0, T], [0.0, 1.0]]]), np.array([[T**2 / 2, T]])
    >>> k, _ = discrete_lqr(f, g, np.eye(2)[None] * T, np.array([T]))
    >>> np.round(k, 1).tolist()  # the continuous answer: [1, sqrt(3)]
    [[1.0, 1.7]]

    References
    ----------
    E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for
    periodic discrete-time algebraic Riccati equations", Int. J. Control 77(8), 2004.
    """
    eye = np.eye(2)
    a = f.copy()
    gg = np.einsum("...i,...j->...ij", g, g) / r[..., None, None]  # G R^-1 G^T
    h = q.copy()
    live = np.ones(f.shape[:-3], dtype=bool)  # the groups still iterating
    each = (-3, -2, -1)
    for _ in range(iterations):
        w = _inv2(eye + gg @ h)  # (I + G H)^-1
        aw = a @ w
        at = np.swapaxes(a, -1, -2)
        a_new = aw @ a
        gg_new = gg + aw @ gg @ at
        h_new = h + at @ h @ w @ a
        size = np.maximum(1.0, np.max(np.abs(h_new), axis=each))
        done = np.max(np.abs(h_new - h), axis=each) <= 1e-12 * size
        h_new = 0.5 * (h_new + np.swapaxes(h_new, -1, -2))
        if live.all():
            a, gg, h = a_new, gg_new, h_new
        else:  # the groups done before keep their solution
            m = live[..., None, None, None]
            a, gg, h = np.where(m, a_new, a), np.where(m, gg_new, gg), np.where(m, h_new, h)
        live = live & ~done
        if not live.any():
            break
    sg = np.einsum("...ij,...j->...i", h, g)
    k = np.einsum("...i,...ij->...j", sg, f) / (r + np.einsum("...i,...i->...", g, sg))[..., None]
    return k, h


def _inv2(m: FloatArray) -> FloatArray:
    """Inverses of (..., 2, 2) matrices by the adjugate (cheaper than LAPACK at this size)."""
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    out = np.empty_like(m)
    out[..., 0, 0], out[..., 1, 1] = m[..., 1, 1], m[..., 0, 0]
    out[..., 0, 1], out[..., 1, 0] = -m[..., 0, 1], -m[..., 1, 0]
    result: FloatArray = out / det[..., None, None]
    return result


class _Perturbation(ArrayController):
    """The nominal torque along the desired path (5.17), the deviation, the shared set-up."""

    per_arm: tuple[str, ...] = ("_mass", "_tmax", "_forgetting")
    models = ("_model",)
    _tmax: FloatArray
    """(1, n) per arm: the covariance bound, set by each law's prior."""

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: PerturbationSettings | None,
        period: float,
    ) -> None:
        check_model_gains(model, gains)
        s = PerturbationSettings() if settings is None else settings
        if not isinstance(s, PerturbationSettings):
            raise TypeError(f"settings must be PerturbationSettings, got {type(s).__name__}")
        self.n, self.period, self.settings, self.gains = gains.n, check_period(period), s, gains
        self._mass = effective_inertia(model, s.q_nominal)[None]
        self._forgetting = np.full((1, 1), s.rls.forgetting)
        self._model = arms_of([model])

    @property
    def mass(self) -> FloatArray:
        """The effective inertias ``D^_ii`` at ``settings.q_nominal``, kg m^2."""
        return by_arm(self._mass, self.arms)

    @property
    def _trace_max(self) -> FloatArray:
        """The covariance bound, the largest ``trace(P)`` of each joint."""
        return by_arm(self._tmax, self.arms)

    def nominal(self, ref: Reference) -> FloatArray:
        """(5.17) without ``delta_tau``: the model's inverse dynamics on the desired path, (n,)
        for one arm's ``ref`` (or (N, n) for rows)."""
        if np.ndim(ref.q) == 1:
            out: FloatArray = self._nominal(rows(ref))[0]
            return out
        return self._nominal(ref)

    def _nominal(self, ref: Reference) -> FloatArray:
        return self._model.inverse_dynamics(ref.q, ref.qd, ref.qdd)


class LeeChung(_Perturbation):
    """Lee & Chung's linear perturbation adaptive control: RLS model, discrete LQ regulator.

    Parameters
    ----------
    model : Dynamics
        The controller's model (the nominal torque; the prior's effective inertias).
    gains : Gains
        The closed loop the LQ weights reproduce, ``s^2 + kv s + kp`` (1/s^2, 1/s).
    settings : PerturbationSettings, optional
    period : float, s

    Learned state: ``theta`` (n, 3) = ``[f21, f22, g2 tau_ref]`` with ``tau_ref = D^_ii / T``,
    its covariance ``P`` and the Riccati solution ``S``; the record is ``theta`` in SI units.
    ``mass``, ``tau_ref``, ``q_weight`` and ``r_weight`` are one arm's numbers, rows for a
    controller of N arms.
    """

    name = "lpac"
    transient = ("dx1", "dtau1", "count")
    per_arm = (*_Perturbation.per_arm, "_tau_ref", "_q_weight", "_r_weight")

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: PerturbationSettings | None = None,
        period: float = 0.005,
    ) -> None:
        super().__init__(model, gains, settings, period)
        n, T, kp, kv, mass = self.n, self.period, gains.kp, gains.kv, self._mass[0]
        tau_ref = mass / T  # N m s/rad: the prior's g2 is 1 in scaled units
        q_weight = np.zeros((n, 2, 2))
        q_weight[:, 0, 0], q_weight[:, 1, 1] = kp**2 * T, (kv**2 - 2.0 * kp) * T
        if np.any(kv**2 < 2.0 * kp):
            raise ValueError(
                "LeeChung needs kv^2 >= 2 kp on every joint (a non-negative velocity weight), "
                f"got kp = {kp.tolist()}, kv = {kv.tolist()}"
            )
        r_weight = T * (tau_ref / mass) ** 2  # R = T / D^2, in scaled torque
        self._tau_ref, self._q_weight = tau_ref[None], q_weight[None]
        self._r_weight = r_weight[None]
        theta0 = np.tile([0.0, 1.0, 1.0], (n, 1))
        # prior std: f21 ~ kp T (a spring of the loop's own stiffness), f22 ~ kv T, g2 100 %
        sig = np.stack([kp * T, kv * T, np.ones(n)], axis=1)
        p0 = np.einsum("ni,ij->nij", sig**2, np.eye(3)) / (1e-2 * T) ** 2
        self._tmax = (self.settings.rls.trace_limit * np.einsum("nii->n", p0))[None]
        k0, s0 = discrete_lqr(*self._model_fg(theta0), q_weight, r_weight)
        self.record_names = tuple(f"{c}{i + 1}" for i in range(n) for c in ("f21_", "f22_", "g2_"))
        self._init_state(
            {"theta": theta0, "P": p0, "S": s0, "K": k0, "dx1": np.zeros((n, 2)),
             "dtau1": np.zeros(n), "count": np.zeros(1)}
        )  # fmt: skip

    @property
    def tau_ref(self) -> FloatArray:
        """The torque scale ``D^_ii / T`` of the regressor, N m s/rad."""
        return by_arm(self._tau_ref, self.arms)

    @property
    def q_weight(self) -> FloatArray:
        """The LQ state weights ``Q`` (n, 2, 2)."""
        return by_arm(self._q_weight, self.arms)

    @property
    def r_weight(self) -> FloatArray:
        """The LQ input weights ``R`` (n,), in scaled torque."""
        return by_arm(self._r_weight, self.arms)

    def _model_fg(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(F, G) (..., n, 2, 2), (..., n, 2) of the sampled perturbation model from the
        velocity row ``theta`` (..., n, 3) (scaled torque)."""
        T = self.period
        f21, f22, g2 = theta[..., 0], theta[..., 1], theta[..., 2]
        f = np.empty((*theta.shape[:-1], 2, 2))
        f[..., 0, 0], f[..., 0, 1] = 1.0 + 0.5 * T * f21, 0.5 * T * (1.0 + f22)
        f[..., 1, 0], f[..., 1, 1] = f21, f22
        g = np.stack([0.5 * T * g2, g2], axis=-1)
        return f, g

    def record_rows(self) -> FloatArray:
        """What each arm records after an update.

        Returns
        -------
        (N, 3 n) float ndarray
            Each joint's ``[f21, f22, g2]`` in SI units (``g2`` unscaled by ``tau_ref``), joint
            by joint, per arm.
        """
        theta = self._rows["theta"].copy()
        theta[..., 2] /= self._tau_ref
        out: FloatArray = theta.reshape(self.arms, -1)
        return out

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: the nominal torque plus the LQ perturbation torque; the RLS
        model learns from the last period."""
        st = self._rows
        dx = np.stack([sensed.q - ref.q, sensed.qd - ref.qd], axis=-1)
        learn = st["count"][:, 0] >= 1.0
        if learn.any():
            phi = np.concatenate([st["dx1"], st["dtau1"][..., None]], axis=-1)
            theta, p = rls_update_arms(
                st["theta"], st["P"], phi, dx[..., 1], self._forgetting, self._tmax
            )
            st["theta"] = where_arms(learn, theta, st["theta"])
            st["P"] = where_arms(learn, p, st["P"])
            f, g = self._model_fg(st["theta"])
            ok = g[..., 1] > 0.0  # a joint whose input gain lost its sign keeps its regulator
            k, s = discrete_lqr(f, g, self._q_weight, self._r_weight)
            good = ok & np.all(np.isfinite(k), axis=-1) & learn[:, None]
            st["K"] = np.where(good[..., None], k, st["K"])
            st["S"] = np.where(good[..., None, None], s, st["S"])
        dtau = -np.einsum("...i,...i->...", st["K"], dx)  # scaled torque
        st["dx1"], st["dtau1"], st["count"] = dx, dtau, st["count"] + 1.0
        tau: FloatArray = self._nominal(ref) + dtau * self._tau_ref
        return tau


class GuoAngeles(_Perturbation):
    """Guo & Angeles' variant: PD perturbation torque with gains solved from least squares.

    Parameters as :class:`LeeChung`. Learned state: ``theta`` (n, 3) = ``[m, c, k]`` of
    ``dtau = m dqdd + c dqd + k dq`` (kg m^2, N m s/rad, N m/rad) and its covariance; the
    record is ``theta``.
    """

    name = "lpac-pd"
    transient = ("dtau1", "count")
    per_arm = (*_Perturbation.per_arm, "_kp", "_kv")

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: PerturbationSettings | None = None,
        period: float = 0.005,
    ) -> None:
        super().__init__(model, gains, settings, period)
        n, kp, kv, mass = self.n, gains.kp, gains.kv, self._mass[0]
        self._kp, self._kv = kp[None], kv[None]
        theta0 = np.stack([mass, np.zeros(n), np.zeros(n)], axis=1)
        # prior std: m 100 %; c and k as large as the loop's own m kv and m kp
        sig = np.stack([mass, mass * kv, mass * kp], axis=1)
        sigma = 1e-2 * mass * kp  # expected equation error, N m (1 % of m kp per rad)
        p0 = np.einsum("ni,ij->nij", (sig / sigma[:, None]) ** 2, np.eye(3))
        self._tmax = (self.settings.rls.trace_limit * np.einsum("nii->n", p0))[None]
        self.record_names = tuple(f"{c}{i + 1}" for i in range(n) for c in ("m", "c", "k"))
        self._init_state({"theta": theta0, "P": p0, "dtau1": np.zeros(n), "count": np.zeros(1)})

    def record_rows(self) -> FloatArray:
        """What each arm records after an update.

        Returns
        -------
        (N, 3 n) float ndarray
            Each joint's ``[m, c, k]`` (kg m^2, N m s/rad, N m/rad), joint by joint, per arm.
        """
        out: FloatArray = self._rows["theta"].reshape(self.arms, -1)
        return out

    def pd_gains(self) -> tuple[FloatArray, FloatArray]:
        """The PD gains of the perturbation torque, from the current estimates.

        Returns
        -------
        Kp, Kv : float ndarray
            N m/rad and N m s/rad: (n,) each for one arm, (N, n) for a controller of N arms.
        """
        kp, kv = self._pd_gains()
        return by_arm(kp, self.arms), by_arm(kv, self.arms)

    def _pd_gains(self) -> tuple[FloatArray, FloatArray]:
        theta = self._rows["theta"]
        m, c, k = theta[..., 0], theta[..., 1], theta[..., 2]
        m = np.maximum(m, 0.1 * self._mass)  # an inertia estimate cannot fall below 10 %
        kp = np.maximum(m * self._kp - k, 0.0)
        kv = np.maximum(m * self._kv - c, 0.0)
        return kp, kv

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: the nominal torque plus the PD perturbation torque of the
        estimated gains."""
        st = self._rows
        dq, dqd, dqdd = sensed.q - ref.q, sensed.qd - ref.qd, sensed.qdd - ref.qdd
        learn = st["count"][:, 0] >= 1.0
        if learn.any():  # the torque of the last period against what it did
            phi = np.stack([dqdd, dqd, dq], axis=-1)
            theta, p = rls_update_arms(
                st["theta"], st["P"], phi, st["dtau1"], self._forgetting, self._tmax
            )
            st["theta"] = where_arms(learn, theta, st["theta"])
            st["P"] = where_arms(learn, p, st["P"])
        kp, kv = self._pd_gains()
        dtau = -kp * dq - kv * dqd
        st["dtau1"], st["count"] = dtau, st["count"] + 1.0
        return self._nominal(ref) + dtau
