"""Exciting trajectories: a finite Fourier series per joint, optimised for the condition number
of the stacked base regressor (Swevers, Ganseman, Tukel, De Schutter & Van Brussel 1997).

Joint j follows, with ``w = 2 pi / period`` and harmonics ``l = 1..L``,

    q_j(t)   = q0_j + sum_l  a_jl / (w l) sin(w l t) - b_jl / (w l) cos(w l t)
    qd_j(t)  =        sum_l  a_jl cos(w l t) + b_jl sin(w l t)
    qdd_j(t) =        sum_l -a_jl w l sin(w l t) + b_jl w l cos(w l t)

periodic, so averaging over periods filters noise. The optimised path starts and ends at rest at
its centre: ``sum_l a_jl = 0``, ``sum_l l b_jl = 0`` (``a_j1`` and ``b_j1`` are eliminated) and
``q0_j = centre_j + sum_l b_jl / (w l)``. Then ``q - centre``, ``qd`` and ``qdd`` are linear in
the free coefficients, so the position, velocity and acceleration limits are linear
inequalities on a time grid; SciPy's SLSQP minimises ``log10 cond(Y_b)`` under them.

References
----------
J. Swevers, C. Ganseman, D. B. Tukel, J. De Schutter, H. Van Brussel, "Optimal robot excitation
and identification", IEEE Trans. Robotics and Automation 13(5), 1997.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from .._checks import FloatArray, _as_real, check_real, check_vector
from ..trajectory.paths import Path
from ._threads import one_blas_thread
from .base import BaseParameters, base_parameters, check_model, stacked_regressor

__all__ = [
    "FourierPath",
    "Limits",
    "condition_number",
    "optimise_excitation",
]

State = tuple[FloatArray, FloatArray, FloatArray]


def _positive_vector(name: str, x: ArrayLike, n: int) -> FloatArray:
    v = check_vector(name, np.broadcast_to(_as_real(name, x, f"({n},)"), (n,)).copy(), n)
    if not np.all(v > 0.0):
        raise ValueError(f"{name} must be > 0 on every joint, got {v.tolist()}")
    return v


@dataclass(frozen=True)
class Limits:
    """Joint limits an exciting path keeps to.

    ======== ======== ================================================================
    field    unit     meaning
    ======== ======== ================================================================
    q_min    rad      (n,) lowest position
    q_max    rad      (n,) highest position, > q_min
    qd_max   rad/s    (n,) largest speed
    qdd_max  rad/s^2  (n,) largest acceleration
    ======== ======== ================================================================
    """

    q_min: FloatArray
    q_max: FloatArray
    qd_max: FloatArray
    qdd_max: FloatArray

    def __post_init__(self) -> None:
        lo = np.atleast_1d(_as_real("Limits.q_min", self.q_min, "(n,)"))
        n = lo.shape[0]
        object.__setattr__(self, "q_min", check_vector("Limits.q_min", lo, n))
        object.__setattr__(self, "q_max", check_vector("Limits.q_max", self.q_max, n))
        if not np.all(self.q_max > self.q_min):
            raise ValueError(
                f"Limits.q_max must exceed Limits.q_min on every joint, got {self.q_min.tolist()}"
                f" and {self.q_max.tolist()}"
            )
        object.__setattr__(self, "qd_max", _positive_vector("Limits.qd_max", self.qd_max, n))
        object.__setattr__(self, "qdd_max", _positive_vector("Limits.qdd_max", self.qdd_max, n))

    @property
    def n(self) -> int:
        return int(self.q_min.shape[0])

    @property
    def centre(self) -> FloatArray:
        """(n,) the middle of each joint's range, rad."""
        out: FloatArray = 0.5 * (self.q_min + self.q_max)
        return out

    @classmethod
    def default(cls, model: object, speed: float = 1.5, acceleration: float = 6.0) -> Limits:
        """The model's position limits where it has them (an ``ArmParameters``' ``q_limits``;
        a Pinocchio model's finite position limits), else ``[-pi, pi]``; ``speed`` (rad/s) and
        ``acceleration`` (rad/s^2) on every joint.

        Parameters
        ----------
        model : LinearInParameters
            The model whose joints are limited.
        speed : float, rad/s
            Largest ``|qd|`` on every joint.
        acceleration : float, rad/s^2
            Largest ``|qdd|`` on every joint.

        Returns
        -------
        Limits
            Position limits clipped to ``[-pi, pi]``, the speed and acceleration limits.
        """
        n = check_model(model).n
        lo, hi = np.full(n, -np.pi), np.full(n, np.pi)
        params = getattr(model, "params", None)
        pin_model = getattr(model, "model", None)
        if params is not None and hasattr(params, "q_limits"):
            lim = np.asarray(params.q_limits, dtype=np.float64)
            lo, hi = lim[:, 0], lim[:, 1]
        elif pin_model is not None and hasattr(pin_model, "lowerPositionLimit"):
            low = np.asarray(pin_model.lowerPositionLimit, dtype=np.float64)
            high = np.asarray(pin_model.upperPositionLimit, dtype=np.float64)
            ok = np.isfinite(low) & np.isfinite(high) & (high > low) & (high - low < 1e3)
            lo, hi = (
                np.where(ok, np.maximum(low, -np.pi), lo),
                np.where(ok, np.minimum(high, np.pi), hi),
            )
        return cls(lo, hi, np.full(n, speed), np.full(n, acceleration))


@dataclass(frozen=True)
class FourierPath:
    """A finite Fourier series per joint (the module's equations): a path.

    ============ ======== ============================================================
    field        unit     meaning
    ============ ======== ============================================================
    period       s        base period ``2 pi / w``
    q0           rad      (n,) offset
    a, b         rad/s    (n, L) coefficients of harmonics 1..L
    periods      --       the path lasts ``periods * period``
    ============ ======== ============================================================

    Before 0 and after the end it holds its end state (at rest).

    >>> p = FourierPath.at_rest(2.0, np.zeros(1), np.array([[0.3, -0.1]]), np.array([[0.2, 0.1]]))
    >>> [np.round(x, 12).tolist() for x in p.evaluate(np.array([0.0]))]
    [[[0.0]], [[0.0]], [[0.0]]]
    """

    period: float
    q0: FloatArray
    a: FloatArray
    b: FloatArray
    periods: int = 1

    def __post_init__(self) -> None:
        check_real("period", self.period, low=0.0, strict=True)
        a = _as_real("a", self.a, "(n, L)")
        if a.ndim != 2 or a.size == 0:
            raise ValueError(f"a must have shape (n, L), got {a.shape}")
        b = _as_real("b", self.b, "(n, L)")
        if b.shape != a.shape:
            raise ValueError(f"b must have the shape of a {a.shape}, got {b.shape}")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValueError("a and b must be finite")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "q0", check_vector("q0", self.q0, a.shape[0]))
        if isinstance(self.periods, bool) or not isinstance(self.periods, int) or self.periods < 1:
            raise ValueError(f"periods must be a positive integer, got {self.periods!r}")

    @classmethod
    def at_rest(
        cls, period: float, centre: ArrayLike, a: ArrayLike, b: ArrayLike, periods: int = 1
    ) -> FourierPath:
        """The path at rest at ``centre`` (n,) at t = 0 from the coefficients of harmonics
        2..L+1, ``a`` and ``b`` (n, L): harmonic 1's are set so that ``qd(0) = qdd(0) = 0``.

        Parameters
        ----------
        period : float, s
            Base period, > 0.
        centre : (n,) float, rad
            Where the path starts (and, periodic, ends).
        a, b : (n, L) float, rad/s
            Coefficients of harmonics 2..L+1.
        periods : int
            The path lasts ``periods * period``.

        Returns
        -------
        FourierPath
            With L+1 harmonics.
        """
        a2, b2 = np.atleast_2d(np.asarray(a, np.float64)), np.atleast_2d(np.asarray(b, np.float64))
        l = np.arange(2, a2.shape[1] + 2)
        full_a = np.hstack([-a2.sum(axis=1, keepdims=True), a2])
        full_b = np.hstack([-(b2 * l).sum(axis=1, keepdims=True), b2])
        w = 2 * np.pi / check_real("period", period, low=0.0, strict=True)
        harm = np.arange(1, full_a.shape[1] + 1)
        q0 = np.asarray(centre, np.float64) + (full_b / (w * harm)).sum(axis=1)
        return cls(float(period), q0, full_a, full_b, periods)

    @property
    def n(self) -> int:
        return int(self.a.shape[0])

    @property
    def harmonics(self) -> int:
        return int(self.a.shape[1])

    @property
    def duration(self) -> float:
        return self.periods * self.period

    def evaluate(self, t: ArrayLike) -> State:
        """The path's state at given times; at rest beyond the ends.

        Parameters
        ----------
        t : (N,) float, s
            Times (a scalar is taken as (1,)).

        Returns
        -------
        q, qd, qdd : (N, n) float ndarray
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        """
        raw = np.atleast_1d(_as_real("t", t, "(N,)"))
        if raw.ndim != 1:
            raise ValueError(f"t must be a 1-D array of times, shape (N,), got {raw.shape}")
        raw = check_vector("t", raw, raw.shape[0])
        tt = np.clip(raw, 0.0, self.duration)
        w = 2 * np.pi / self.period
        wl = w * np.arange(1, self.harmonics + 1)
        s, c = np.sin(tt[:, None] * wl), np.cos(tt[:, None] * wl)
        q = self.q0 + (s / wl) @ self.a.T - (c / wl) @ self.b.T
        qd = c @ self.a.T + s @ self.b.T
        qdd = (-s * wl) @ self.a.T + (c * wl) @ self.b.T
        outside = ((raw < 0.0) | (raw > self.duration))[:, None]
        return q, np.where(outside, 0.0, qd), np.where(outside, 0.0, qdd)


def condition_number(model: object, base: BaseParameters, path: Path, samples: int = 100) -> float:
    """cond(Y_b): the 2-norm condition number of the base regressor stacked over ``samples``
    times evenly spread over the path (the end excluded: a periodic path repeats its start).

    Parameters
    ----------
    model : LinearInParameters
        The model identified.
    base : BaseParameters
        Its base parameters (:func:`base_parameters`).
    path : Quintic, ViaPath, FourierPath or any path
        The motion.
    samples : int
        Number of times.

    Returns
    -------
    float
        >= 1; ``inf`` if the regressor is rank deficient on this path.
    """
    t = np.linspace(0.0, path.duration, samples, endpoint=False)
    w = base.reduce(_columns(model, base, *path.evaluate(t)))
    s = np.linalg.svd(w, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _columns(
    model: object, base: BaseParameters, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> FloatArray:
    lin = check_model(model)
    w = stacked_regressor(lin, q, qd, qdd)
    names = tuple(lin.parameter_names)
    if names == base.standard_names:
        return w
    return w[:, [names.index(m) for m in base.standard_names]]


def _basis(
    period: float, harmonics: int, t: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(q - centre, qd, qdd) per unit free coefficient: each (N, 2 (L - 1)), the free
    coefficients ordered ``a_2..a_L, b_2..b_L``."""
    w = 2 * np.pi / period
    l = np.arange(1, harmonics + 1)
    wl = w * l
    s, c = np.sin(t[:, None] * wl), np.cos(t[:, None] * wl)
    # q - centre = sum a_l s/(wl) - b_l (c - 1)/(wl); a_1 = -sum a_l, b_1 = -sum l b_l
    qa, qb = s / wl, -(c - 1.0) / wl
    va, vb = c, s
    aa, ab = -s * wl, c * wl

    def free(fa: FloatArray, fb: FloatArray) -> FloatArray:
        return np.hstack([fa[:, 1:] - fa[:, :1], fb[:, 1:] - fb[:, :1] * l[1:]])

    return free(qa, qb), free(va, vb), free(aa, ab)


@one_blas_thread
def optimise_excitation(
    model: object,
    base: BaseParameters | None = None,
    limits: Limits | None = None,
    period: float = 10.0,
    harmonics: int = 5,
    samples: int = 60,
    seed: int = 0,
    maxiter: int = 60,
    progress: Callable[[int], None] | None = None,
) -> FourierPath:
    """The Fourier path (at rest at ``limits.centre`` at its ends) of least cond(Y_b).

    Parameters
    ----------
    model : LinearInParameters
        The model to identify.
    base : BaseParameters, optional
        Default :func:`base_parameters` of ``model``.
    limits : Limits, optional
        Default :meth:`Limits.default`; kept on a grid of 400 times per period.
    period : float, s
        Base period (``w = 2 pi / period``).
    harmonics : int
        Number of harmonics L >= 2.
    samples : int
        Times at which the regressor is stacked for the objective.
    seed : int
        Seed of the (feasible) random start.
    maxiter : int
        SLSQP iterations.
    progress : callable, optional
        Called with the iteration number after each iteration.

    Returns
    -------
    FourierPath
        At rest at ``limits.centre`` at t = 0 and at the end, within ``limits`` on the grid.
    """
    lin = check_model(model)
    n = lin.n
    bp = base_parameters(lin) if base is None else base
    lim = Limits.default(lin) if limits is None else limits
    if lim.n != n:
        raise ValueError(f"limits has {lim.n} joints, the model {n}")
    t_period = check_real("period", period, low=0.0, strict=True)
    for name, value, low in (
        ("harmonics", harmonics, 2),
        ("samples", samples, 2),
        ("maxiter", maxiter, 1),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if samples * n < bp.count:
        raise ValueError(f"samples must be >= {-(-bp.count // n)} for {bp.count} base parameters")
    centre = lim.centre
    k = 2 * (harmonics - 1)
    grid = np.linspace(0.0, t_period, 400, endpoint=False)  # then checked on 4000
    gq, gv, ga = _basis(t_period, harmonics, grid)
    # |q - centre| <= half range, |qd| <= qd_max, |qdd| <= qdd_max on every joint: G x <= h
    half = 0.5 * (lim.q_max - lim.q_min)
    blocks, bounds = [], []
    for j in range(n):
        for g, h in ((gq, half[j]), (gv, lim.qd_max[j]), (ga, lim.qdd_max[j])):
            row = np.zeros((2 * len(grid), n * k))
            row[: len(grid), j * k : (j + 1) * k] = g
            row[len(grid) :, j * k : (j + 1) * k] = -g
            blocks.append(row)
            bounds.append(np.full(2 * len(grid), h))
    big_g, big_h = np.vstack(blocks), np.concatenate(bounds)
    t_obj = np.linspace(0.0, t_period, samples, endpoint=False)
    oq, ov, oa = _basis(t_period, harmonics, t_obj)

    def states(x: FloatArray) -> State:
        c = x.reshape(n, k)
        return centre + oq @ c.T, ov @ c.T, oa @ c.T

    def objective(x: FloatArray) -> float:
        w = bp.reduce(_columns(lin, bp, *states(x)))
        s = np.linalg.svd(w, compute_uv=False)
        return float(np.log10(s[0] / max(s[-1], 1e-300)))

    rng = np.random.default_rng(seed)
    x0 = rng.standard_normal(n * k)
    x0 *= 0.8 / max(float(np.max(big_g @ x0 / big_h)), 1e-300)  # feasible, 80 % of the limits
    calls = [0]

    def step(_: FloatArray) -> None:
        calls[0] += 1
        if progress is not None:
            progress(calls[0])

    res = scipy.optimize.minimize(
        objective,
        x0,
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": lambda x: big_h - big_g @ x, "jac": lambda x: -big_g}],
        options={"maxiter": maxiter, "ftol": 1e-6},
        callback=step,
    )
    x = res.x if objective(res.x) <= objective(x0) else x0
    # SLSQP's tolerance and the grid's gaps: shrink onto the limits on a grid 10 times finer
    # (the limits are |linear| <= bound, so a smaller x keeps every one)
    fine = _basis(t_period, harmonics, np.linspace(0.0, t_period, 4000, endpoint=False))
    c = x.reshape(n, k)
    ratio = max(
        float(np.max(np.abs(g @ c.T) / bound))
        for g, bound in zip(fine, (half, lim.qd_max, lim.qdd_max), strict=True)
    )
    if ratio > 1.0:
        x = x / ratio
    c = x.reshape(n, k)
    l = harmonics - 1
    return FourierPath.at_rest(t_period, centre, c[:, :l], c[:, l:])
