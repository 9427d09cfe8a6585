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
from ..dynamics.interface import Dynamics
from ._joint import Q_NOMINAL, effective_inertia
from .base import Gains, Reference, Sensed, StatefulController, check_model_gains, check_period
from .rls import RLSSettings, rls_update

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
    """The discrete LQ gains of ``n`` single-input systems at once.

    The discrete algebraic Riccati equation ``S = Q + F^T S F - F^T S G (R + G^T S G)^-1 G^T S
    F`` is solved by the structure-preserving doubling algorithm (quadratic convergence, a
    dozen steps from scratch; Chu et al. 2004), then ``K = (R + G^T S G)^-1 G^T S F``.

    Parameters
    ----------
    f : (n, 2, 2) float
    g : (n, 2) float
    q : (n, 2, 2) float
        State weights (symmetric, >= 0).
    r : (n,) float
        Input weights, > 0.

    Returns
    -------
    k : (n, 2) float
        ``u = -k x``.
    s : (n, 2, 2) float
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
    gg = np.einsum("ni,nj->nij", g, g) / r[:, None, None]  # G R^-1 G^T
    h = q.copy()
    for _ in range(iterations):
        w = _inv2(eye + gg @ h)  # (I + G H)^-1
        aw = a @ w
        at = np.swapaxes(a, 1, 2)
        a_new = aw @ a
        gg = gg + aw @ gg @ at
        h_new = h + at @ h @ w @ a
        done = np.max(np.abs(h_new - h)) <= 1e-12 * max(1.0, float(np.max(np.abs(h_new))))
        a, h = a_new, 0.5 * (h_new + np.swapaxes(h_new, 1, 2))
        if done:
            break
    sg = np.einsum("nij,nj->ni", h, g)
    k = np.einsum("ni,nij->nj", sg, f) / (r + np.einsum("ni,ni->n", g, sg))[:, None]
    return k, h


def _inv2(m: FloatArray) -> FloatArray:
    """Inverses of (n, 2, 2) matrices by the adjugate (cheaper than LAPACK at this size)."""
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    out = np.empty_like(m)
    out[:, 0, 0], out[:, 1, 1] = m[:, 1, 1], m[:, 0, 0]
    out[:, 0, 1], out[:, 1, 0] = -m[:, 0, 1], -m[:, 1, 0]
    result: FloatArray = out / det[:, None, None]
    return result


class _Perturbation(StatefulController):
    """The nominal torque along the desired path (5.17), the deviation, the shared set-up."""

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
        self.mass = effective_inertia(model, s.q_nominal)
        self._model = model.unchecked

    def nominal(self, ref: Reference) -> FloatArray:
        """(5.17) without ``delta_tau``: the model's inverse dynamics on the desired path."""
        out: FloatArray = self._model.inverse_dynamics(ref.q, ref.qd, ref.qdd)
        return out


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
    """

    name = "lpac"
    transient = ("dx1", "dtau1", "count")

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: PerturbationSettings | None = None,
        period: float = 0.005,
    ) -> None:
        super().__init__(model, gains, settings, period)
        n, T, kp, kv = self.n, self.period, gains.kp, gains.kv
        self.tau_ref = self.mass / T  # N m s/rad: the prior's g2 is 1 in scaled units
        self.q_weight = np.zeros((n, 2, 2))
        self.q_weight[:, 0, 0], self.q_weight[:, 1, 1] = kp**2 * T, (kv**2 - 2.0 * kp) * T
        if np.any(kv**2 < 2.0 * kp):
            raise ValueError(
                "LeeChung needs kv^2 >= 2 kp on every joint (a non-negative velocity weight), "
                f"got kp = {kp.tolist()}, kv = {kv.tolist()}"
            )
        self.r_weight = T * (self.tau_ref / self.mass) ** 2  # R = T / D^2, in scaled torque
        theta0 = np.tile([0.0, 1.0, 1.0], (n, 1))
        # prior std: f21 ~ kp T (a spring of the loop's own stiffness), f22 ~ kv T, g2 100 %
        sig = np.stack([kp * T, kv * T, np.ones(n)], axis=1)
        p0 = np.einsum("ni,ij->nij", sig**2, np.eye(3)) / (1e-2 * T) ** 2
        self._trace_max = self.settings.rls.trace_limit * np.einsum("nii->n", p0)
        k0, s0 = discrete_lqr(*self._model_fg(theta0), self.q_weight, self.r_weight)
        self.record_names = tuple(f"{c}{i + 1}" for i in range(n) for c in ("f21_", "f22_", "g2_"))
        self._init_state(
            {"theta": theta0, "P": p0, "S": s0, "K": k0, "dx1": np.zeros((n, 2)),
             "dtau1": np.zeros(n), "count": np.zeros(1)}
        )  # fmt: skip

    def _model_fg(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(F, G) of the sampled perturbation model from the velocity row (scaled torque)."""
        T = self.period
        f21, f22, g2 = theta.T
        f = np.empty((self.n, 2, 2))
        f[:, 0, 0], f[:, 0, 1] = 1.0 + 0.5 * T * f21, 0.5 * T * (1.0 + f22)
        f[:, 1, 0], f[:, 1, 1] = f21, f22
        g = np.stack([0.5 * T * g2, g2], axis=1)
        return f, g

    def record(self) -> FloatArray:
        theta = self.state["theta"].copy()
        theta[:, 2] /= self.tau_ref
        out: FloatArray = theta.ravel()
        return out

    def update(self, t: float, sensed: Sensed, ref: Reference) -> FloatArray:
        st = self.state
        dx = np.stack([sensed.q - ref.q, sensed.qd - ref.qd], axis=1)
        if st["count"][0] >= 1:
            phi = np.concatenate([st["dx1"], st["dtau1"][:, None]], axis=1)
            st["theta"], st["P"] = rls_update(
                st["theta"], st["P"], phi, dx[:, 1], self.settings.rls.forgetting,
                self._trace_max,
            )  # fmt: skip
            f, g = self._model_fg(st["theta"])
            ok = g[:, 1] > 0.0  # a joint whose input gain lost its sign keeps its regulator
            k, s = discrete_lqr(f, g, self.q_weight, self.r_weight)
            good = ok & np.all(np.isfinite(k), axis=1)
            st["K"] = np.where(good[:, None], k, st["K"])
            st["S"] = np.where(good[:, None, None], s, st["S"])
        dtau = -np.einsum("ni,ni->n", st["K"], dx)  # scaled torque
        st["dx1"], st["dtau1"], st["count"] = dx, dtau, st["count"] + 1.0
        tau: FloatArray = self.nominal(ref) + dtau * self.tau_ref
        return tau


class GuoAngeles(_Perturbation):
    """Guo & Angeles' variant: PD perturbation torque with gains solved from least squares.

    Parameters as :class:`LeeChung`. Learned state: ``theta`` (n, 3) = ``[m, c, k]`` of
    ``dtau = m dqdd + c dqd + k dq`` (kg m^2, N m s/rad, N m/rad) and its covariance; the
    record is ``theta``.
    """

    name = "lpac-pd"
    transient = ("dtau1", "count")

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        settings: PerturbationSettings | None = None,
        period: float = 0.005,
    ) -> None:
        super().__init__(model, gains, settings, period)
        n, kp, kv = self.n, gains.kp, gains.kv
        theta0 = np.stack([self.mass, np.zeros(n), np.zeros(n)], axis=1)
        # prior std: m 100 %; c and k as large as the loop's own m kv and m kp
        sig = np.stack([self.mass, self.mass * kv, self.mass * kp], axis=1)
        sigma = 1e-2 * self.mass * kp  # expected equation error, N m (1 % of m kp per rad)
        p0 = np.einsum("ni,ij->nij", (sig / sigma[:, None]) ** 2, np.eye(3))
        self._trace_max = self.settings.rls.trace_limit * np.einsum("nii->n", p0)
        self.record_names = tuple(f"{c}{i + 1}" for i in range(n) for c in ("m", "c", "k"))
        self._init_state({"theta": theta0, "P": p0, "dtau1": np.zeros(n), "count": np.zeros(1)})

    def record(self) -> FloatArray:
        out: FloatArray = self.state["theta"].ravel().copy()
        return out

    def pd_gains(self) -> tuple[FloatArray, FloatArray]:
        """``(Kp, Kv)`` (N m/rad, N m s/rad) from the current estimates."""
        m, c, k = self.state["theta"].T
        m = np.maximum(m, 0.1 * self.mass)  # an inertia estimate cannot fall below 10 %
        kp = np.maximum(m * self.gains.kp - k, 0.0)
        kv = np.maximum(m * self.gains.kv - c, 0.0)
        return kp, kv

    def update(self, t: float, sensed: Sensed, ref: Reference) -> FloatArray:
        st = self.state
        dq, dqd, dqdd = sensed.q - ref.q, sensed.qd - ref.qd, sensed.qdd - ref.qdd
        if st["count"][0] >= 1:  # the torque of the last period against what it did
            phi = np.stack([dqdd, dqd, dq], axis=1)
            st["theta"], st["P"] = rls_update(
                st["theta"],
                st["P"],
                phi,
                st["dtau1"],
                self.settings.rls.forgetting,
                self._trace_max,
            )
        kp, kv = self.pd_gains()
        dtau = -kp * dq - kv * dqd
        st["dtau1"], st["count"] = dtau, st["count"] + 1.0
        return self.nominal(ref) + dtau
