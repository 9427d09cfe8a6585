"""Craig's adaptive computed torque (thesis eq. 5.20-5.28, discrete update 6.1; ADPT).

The control law is computed torque on the current estimates ``P^`` (5.20),
``tau = D^(q) (qdd_d + Kv ed + Kp e) + N^(q, qd)``, so the error obeys (5.22)

    e'' + Kv e' + Kp e = D^^{-1} W(q, qd, qdd) (P - P^),

with ``W`` the columns of the model's regressor for the adapted parameters (for the thesis's
``Im1..Im3``, ``W = diag(qdd1, qdd2, qdd3)`` padded to six rows). The filtered error
``E1 = ed + psi e`` (5.23) is strictly positive real for ``0 < psi_i < kv_i``; Lyapunov's method
gives ``P^' = Gamma W^T D^^{-1} E1`` (5.28), here in the thesis's discrete form (6.1)

    P^(n) = P^(n-1) + dt_c Gamma W^T D^^{-1} E1,        D^ evaluated at P^(n-1),

followed by the projection of each estimate onto its bounds ``[lower, upper]``.

Order of one update (a choice the thesis leaves implicit): the torque of period n is computed
with ``P^(n-1)``; the same mass matrix ``D^(q; P^(n-1))`` serves the update, whose result is the
model of period n + 1.

``W`` needs the joint acceleration. ``acceleration="measured"`` (the default, as in the thesis)
takes the plant's acceleration over the last plant step from the simulator;
``acceleration="differenced"`` estimates it from the sensed velocities,
``(qd(n) - qd(n-1)) / dt_c`` (zero at the first update of a trial).

References
----------
J. J. Craig, P. Hsu, S. S. Sastry, "Adaptive control of mechanical manipulators", Int. J.
Robotics Research 6(2), 1987. J. J. Craig, *Adaptive Control of Mechanical Manipulators*,
Addison-Wesley, 1988.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, _as_real, check_choice, check_real, check_vector
from ..dynamics.arms import Arms, arms_of
from ..dynamics.interface import Dynamics, LinearInParameters
from .base import ArrayController, Gains, Reference, Sensed, check_period, law, positive_vector

__all__ = [
    "ACCELERATION_SOURCES",
    "Adaptation",
    "AdaptiveController",
    "CraigAdaptive",
    "check_adaptive_arguments",
]

ACCELERATION_SOURCES = ("measured", "differenced")
"""Where the regressor's joint acceleration comes from (see the module docstring)."""


@dataclass(frozen=True)
class Adaptation:
    """What is adapted and how (thesis chapter 6 settings as the example).

    ============== ============ ==========================================================
    field          unit         meaning
    ============== ============ ==========================================================
    parameters     names        adapted entries of the model's ``parameter_names``
    gamma          per param.   adaptation gains, diagonal of Gamma (thesis 2, 2, 0.2)
    lower, upper   per param.   bounds of the projection (thesis: -10 % / +15 % of truth)
    psi            1/s          filter of ``E1 = ed + psi e``, per joint, ``0 < psi < kv``
    acceleration   --           ``"measured"`` or ``"differenced"`` (module docstring)
    ============== ============ ==========================================================

    >>> a = Adaptation(("Im1",), gamma=[2.0], lower=[1.0], upper=[1.3])
    >>> a.gamma.tolist(), float(a.psi)
    ([2.0], 8.0)
    """

    parameters: tuple[str, ...]
    gamma: FloatArray
    lower: FloatArray
    upper: FloatArray
    psi: FloatArray | float = 8.0
    acceleration: str = "measured"

    def __init__(
        self,
        parameters: Sequence[str],
        gamma: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        psi: ArrayLike | float = 8.0,
        acceleration: str = "measured",
    ) -> None:
        try:
            if isinstance(parameters, (str, bytes)):  # one string is not a sequence of names
                raise TypeError
            names = tuple(parameters)
        except TypeError:
            raise TypeError(
                f"parameters must be a non-empty sequence of names, got {parameters!r}"
            ) from None
        if not names or not all(isinstance(p, str) and p for p in names):
            raise ValueError(
                f"parameters must be a non-empty sequence of names, got {parameters!r}"
            )
        if len(set(names)) != len(names):
            raise ValueError(f"parameters must not repeat a name, got {names}")
        p = len(names)
        for field, x in (("gamma", gamma), ("lower", lower), ("upper", upper)):
            try:  # a ragged or odd value: the field's own check below names it
                flat = isinstance(x, (list, tuple, np.ndarray)) and np.ndim(x) == 1
            except ValueError:
                flat = False
            if flat and len(x) != p:  # type: ignore[arg-type]
                raise ValueError(
                    f"{field} must have shape ({p},), one entry per name of parameters "
                    f"{names}, got ({len(x)},)"  # type: ignore[arg-type]
                )
        set_ = object.__setattr__
        set_(self, "parameters", names)
        set_(self, "gamma", positive_vector("gamma", gamma, p, allow_zero=True))
        lo, hi = check_vector("lower", lower, p).copy(), check_vector("upper", upper, p).copy()
        if np.any(lo > hi):
            raise ValueError(f"lower must be <= upper for every parameter, got {lo} and {hi}")
        set_(self, "lower", lo)
        set_(self, "upper", hi)
        raw = _as_real("psi", psi, "() or (n,)")
        if raw.ndim == 0:
            set_(self, "psi", check_real("psi", psi))
        elif raw.ndim == 1 and len(raw) > 0:
            set_(self, "psi", check_vector("psi", raw, len(raw)).copy())
        else:
            raise ValueError(f"psi must be a number or one per joint, shape (n,), got {raw.shape}")
        set_(self, "acceleration", check_choice("acceleration", acceleration, ACCELERATION_SOURCES))

    @classmethod
    def thesis(
        cls, truth: Sequence[float], gamma: Sequence[float] = (2.0, 2.0, 0.2), **kw: Any
    ) -> Adaptation:
        """Im1..Im3 with bounds 10 % below to 15 % above ``truth`` (thesis chapter 6).

        Parameters
        ----------
        truth : (3,) float, kg m^2
            The true motor inertias Im1..Im3 (AKB86: 1.14, 4.71, 0.827).
        gamma : (3,) float
            Adaptation gains; default the thesis's (2, 2, 0.2).
        **kw
            ``psi`` and ``acceleration``, as :class:`Adaptation` takes them.

        Returns
        -------
        Adaptation
            Adapting ``("Im1", "Im2", "Im3")``, bounds ``0.9 truth`` and ``1.15 truth``.
        """
        t = check_vector("truth", truth, 3)
        return cls(("Im1", "Im2", "Im3"), gamma, 0.9 * t, 1.15 * t, **kw)


def check_adaptive_arguments(model: object, gains: object, adaptation: object) -> None:
    """Refuse, in this order, a ``model`` that is not :class:`Dynamics` and
    :class:`LinearInParameters`, ``gains`` that are not :class:`Gains` or an ``adaptation`` that
    is not an :class:`Adaptation` (a ``TypeError`` naming the argument)."""
    if not isinstance(model, Dynamics) or not isinstance(model, LinearInParameters):
        raise TypeError(
            "model must implement Dynamics and LinearInParameters (regressor, parameters, "
            f"with_parameters), got {type(model).__name__}"
        )
    if not isinstance(gains, Gains) or not isinstance(adaptation, Adaptation):
        raise TypeError("gains must be Gains and adaptation an Adaptation")


class AdaptiveController(ArrayController):
    """What every parameter-adapting controller shares: the model whose named parameters are
    estimated, the estimates as learned state, the projection bounds, the record.

    A subclass calls :meth:`_init_adaptive` in ``__init__`` and :meth:`_update_estimates` with
    each update's estimates (rows). The law computes on a private copy of the model's kernel
    whose adapted parameters are set in place (:class:`~puma_pin.dynamics.arms.Arms`): nothing
    is rebuilt per update. :attr:`model` is one arm's model at the current estimates, built
    when asked for.
    """

    transient: tuple[str, ...] = ()
    per_arm: tuple[str, ...] = ("_kp", "_kv", "_gamma", "_lower", "_upper")
    models = ("_kernel",)
    shared: tuple[str, ...] = ("record_names",)
    private_models = True

    def _init_adaptive(
        self, model: Any, gains: Gains, adaptation: Adaptation, period: float, **state: FloatArray
    ) -> None:
        check_adaptive_arguments(model, gains, adaptation)
        if model.n != gains.n:
            raise ValueError(f"model has {model.n} joints, gains {gains.n}")
        unknown = [p for p in adaptation.parameters if p not in model.parameter_names]
        if unknown:
            raise ValueError(
                f"adaptation.parameters {unknown} are not parameters of the model; it has "
                f"{list(model.parameter_names)}"
            )
        self.index = np.array([model.parameter_names.index(p) for p in adaptation.parameters])
        theta = model.parameters()
        start = theta[self.index]
        if np.any(start < adaptation.lower) or np.any(start > adaptation.upper):
            raise ValueError(
                f"the initial estimates {start.tolist()} of {list(adaptation.parameters)} must "
                f"lie within [lower, upper] = {adaptation.lower.tolist()}, "
                f"{adaptation.upper.tolist()}"
            )
        self.gains, self.adaptation = gains, adaptation
        self.n, self.period = gains.n, check_period(period)
        self._kp, self._kv = gains.kp[None], gains.kv[None]
        self._gamma = adaptation.gamma[None]
        self._lower, self._upper = adaptation.lower[None], adaptation.upper[None]
        self.record_names = adaptation.parameters
        self._base_model: Any = model
        self._start = start
        self._cached: tuple[FloatArray, Any] = (start, model)
        self._kernel: Arms = arms_of([model]).fork()
        self._init_state({"estimates": start, **state})

    @property
    def model(self) -> Any:
        """One arm's model at the current estimates (the model given, while they are its)."""
        if self.arms != 1:
            raise ValueError(f"this controller holds {self.arms} arms; arm() gives their states")
        est = self._rows["estimates"][0]
        if np.array_equal(est, self._start):
            return self._base_model
        if not np.array_equal(est, self._cached[0]):
            theta = self._base_model.parameters()
            theta[self.index] = est
            self._cached = (est.copy(), self._base_model.with_parameters(theta))
        return self._cached[1]

    def _update_estimates(self, new: FloatArray) -> None:
        """Project ``new`` (N, p) onto the bounds and set them on the model (they change at
        nearly every update: comparing first cost more than setting)."""
        new = np.clip(new, self._lower, self._upper)
        self._rows["estimates"] = new
        self._kernel.set_parameters(self.index, new)

    def _changed(self) -> None:
        self._kernel.set_parameters(self.index, self._rows["estimates"])

    def record_rows(self) -> FloatArray:
        out: FloatArray = self._rows["estimates"]
        return out


class CraigAdaptive(AdaptiveController):
    """Craig's adaptive computed torque (5.20-5.28, 6.1; thesis routine ADPT).

    Parameters
    ----------
    model : Dynamics and LinearInParameters
        The controller's model; its current values of ``adaptation.parameters`` are the initial
        estimates (the thesis: the explicit model with +10 % inertial constants, so Im1..Im3
        start at 1.254, 5.181, 0.9097).
    gains : Gains
        ``kp`` (1/s^2), ``kv`` (1/s).
    adaptation : Adaptation
        What is adapted and how: the parameter names, the adaptation gains Gamma, the filter
        constants psi, the bounds the estimates are projected onto, and where W's acceleration
        comes from (measured or differenced).
    period : float, s
        ``dt_c`` of (6.1).

    Raises
    ------
    ValueError
        For an unknown parameter name, bounds that do not contain the initial estimate, or
        ``psi`` outside ``(0, kv)`` on some joint.
    """

    name = "adaptive"
    transient = ("qd_previous", "has_previous")
    per_arm = (*AdaptiveController.per_arm, "_psi")
    shared = ("record_names", "measured")

    def __init__(
        self, model: Any, gains: Gains, adaptation: Adaptation, period: float = 0.005
    ) -> None:
        check_adaptive_arguments(model, gains, adaptation)  # before gains.n is read
        self._init_adaptive(
            model,
            gains,
            adaptation,
            period,
            qd_previous=np.zeros(gains.n),
            has_previous=np.zeros(1),
        )
        if np.ndim(adaptation.psi) == 1 and np.shape(adaptation.psi) != (gains.n,):
            raise ValueError(
                f"adaptation.psi must be one value or one per joint ({gains.n}), got "
                f"{len(adaptation.psi)}"  # type: ignore[arg-type]
            )
        psi = np.broadcast_to(np.asarray(adaptation.psi, dtype=np.float64), (gains.n,)).copy()
        if np.any(psi <= 0.0) or np.any(psi >= gains.kv):
            raise ValueError(
                f"adaptation.psi must satisfy 0 < psi < kv on every joint (E1 strictly positive "
                f"real), got psi = {psi.tolist()}, kv = {gains.kv.tolist()}"
            )
        self.psi = psi
        self._psi = psi[None]
        self.measured = adaptation.acceleration == "measured"

    def _acceleration(self, sensed: Sensed) -> FloatArray:
        if self.measured:
            return sensed.qdd
        s = self._rows
        qdd: FloatArray = np.where(
            s["has_previous"] > 0.0, (sensed.qd - s["qd_previous"]) / self.period, 0.0
        )
        s["qd_previous"], s["has_previous"] = sensed.qd.copy(), np.ones((self.arms, 1))
        return qdd

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: computed torque on the current estimates (5.20), then the
        estimates' adaptation step (6.1)."""
        q, qd = sensed.q, sensed.qd
        e, ed = ref.q - q, ref.qd - qd
        k = self._kernel
        tau: FloatArray = k.inverse_dynamics(q, qd, ref.qdd + self._kv * ed + self._kp * e)  # 5.20
        w = k.regressor_columns(q, qd, self._acceleration(sensed), self.index)
        x = k.solve_mass(q, ed + self._psi * e)  # D^^{-1} E1 at P^(n-1)
        wx = np.einsum("nij,ni->nj", w, x)
        self._update_estimates(self._rows["estimates"] + self.period * self._gamma * wx)  # 6.1
        return tau
