"""Base parameters: the identifiable linear combinations of a model's standard parameters.

A model linear in its parameters, ``tau = Y(q, qd, qdd) theta`` (p parameters), has fewer
identifiable combinations than parameters: some columns of ``Y`` are zero at every state (a
parameter that moves no joint) and others are linear combinations of the rest (``m2`` of a planar
arm acts only through ``ZZ1`` and ``MX1``). The *base parameters* ``beta = E theta`` (r of them,
``r = rank Y``) are found numerically (Gautier 1990): regressors stacked over random states,
columns scaled to unit norm, rank by QR with column pivoting (:func:`scipy.linalg.qr`,
``pivoting=True``) at the stated tolerance ``|R_ii| > rtol |R_00|``; the independent columns
``Y_b`` are then chosen in a preferred order (a column is kept when its residual after projection
on the columns kept before it exceeds ``rtol`` of its norm) and each dependent column is written
``Y_d = Y_b K`` (least squares, exact to rounding). Then ``Y theta = Y_b beta`` with
``beta = theta_b + K theta_d``.

The preferred order keeps Khalil's customary choice for link parameters named as
:data:`~puma_pin.dynamics.pinocchio_backend.LINK_PARAMETERS`: ``ZZ, XX, XY, XZ, YZ, MX, MY``
before ``YY, MZ, m`` (so ``YY``, ``MZ`` and ``m`` are regrouped: ``XX2 - YY2``, ``MX1 + a m2``),
then motor inertias, then friction; other names keep the model's order.

References
----------
M. Gautier, W. Khalil, "Direct calculation of minimum set of inertial parameters of serial
robots", IEEE Trans. Robotics and Automation 6(3), 1990.
M. Gautier, "Numerical calculation of the base inertial parameters of robots", J. Robotic Systems
8(4), 1991.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_batch, check_names, check_real
from ..dynamics.interface import Dynamics, LinearInParameters
from ._threads import one_blas_thread

__all__ = [
    "RANK_TOLERANCE",
    "BaseParameters",
    "Identifiable",
    "base_parameters",
    "check_model",
    "random_states",
    "stacked_regressor",
]

RANK_TOLERANCE = 1e-8
"""Default ``rtol``, 1e-8: a unit-norm column whose part outside the span of the others is below
this is dependent (random states give independent columns at 1e-3 or more, dependent ones at
1e-14)."""

_COEFFICIENT_ZERO = 1e-9
"""A coefficient of ``K`` below this (relative to the columns' norms) is rounding, set to 0."""

_LINK = re.compile(r"^(m|MX|MY|MZ|XX|XY|YY|XZ|YZ|ZZ)(\d+)$")
_RANK_OF = {"ZZ": 0, "XX": 1, "XY": 2, "XZ": 3, "YZ": 4, "MX": 5, "MY": 6, "YY": 7, "MZ": 8, "m": 9}


@runtime_checkable
class Identifiable(LinearInParameters, Dynamics, Protocol):
    """A dynamics backend linear in its parameters: what identification needs."""


def check_model(model: object) -> Identifiable:
    """``model`` if it is a dynamics backend linear in its parameters, else :class:`TypeError`."""
    if not isinstance(model, Identifiable):
        raise TypeError(
            "model must be a LinearInParameters dynamics backend (parameters(), regressor(), "
            f"parameter_names, n), got {type(model).__name__}"
        )
    return model


def _preference(name: str, index: int) -> tuple[int, int, int]:
    """Sort key: rigid-body link parameters first (Khalil's kept ones, then YY, MZ, m), then
    motor inertias, friction, and anything else in the model's order."""
    if match := _LINK.match(name):
        kind, link = match.groups()
        group = 0 if _RANK_OF[kind] < 7 else 1
        return (group, _RANK_OF[kind] * 1000 + int(link), index)
    if name.startswith("Im"):
        return (2, 0, index)
    if name.startswith(("viscous", "coulomb")):
        return (3, 0, index)
    return (0, 10**6, index)


def random_states(
    n: int, count: int, seed: int = 0, speed: float = 2.0, acceleration: float = 5.0
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``count`` random states ``(q, qd, qdd)``, each (count, n): ``q`` uniform in [-pi, pi]
    rad, ``qd`` and ``qdd`` normal with standard deviations ``speed`` (rad/s) and
    ``acceleration`` (rad/s^2). The same seed gives the same states.

    Parameters
    ----------
    n : int
        Number of joints.
    count : int
        Number of states.
    seed : int
        Seed of NumPy's default generator.
    speed : float, rad/s
        Standard deviation of ``qd``.
    acceleration : float, rad/s^2
        Standard deviation of ``qdd``.

    Returns
    -------
    q, qd, qdd : (count, n) float ndarray
        The states, rad, rad/s and rad/s^2.
    """
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, n))
    return (
        q,
        speed * rng.standard_normal((count, n)),
        acceleration * rng.standard_normal((count, n)),
    )


def stacked_regressor(model: object, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
    """The regressors of ``N`` states stacked: (N n, p), rows ``k n`` to ``k n + n - 1`` state k's.

    Each block is ``model.regressor`` of one state (the public, checked call), so
    ``stacked_regressor(...) @ theta`` is the torques ``(N, n)`` flattened row by row.

    Parameters
    ----------
    model : LinearInParameters
        Any backend linear in its parameters.
    q, qd, qdd : (N, n) float
        The states: joint angles (rad), rates (rad/s) and accelerations (rad/s^2), N >= 1.

    Returns
    -------
    (N n, p) float ndarray
        The stacked regressor, in the model's ``parameter_names`` order.
    """
    lin = check_model(model)
    n = lin.n
    q_ = check_batch("q", q, n)
    qd_ = check_batch("qd", qd, n, q_.shape[0])
    qdd_ = check_batch("qdd", qdd, n, q_.shape[0])
    if q_.shape[0] == 0:
        raise ValueError("q must hold at least one state, got 0")
    return np.vstack([lin.regressor(*s) for s in zip(q_, qd_, qdd_, strict=True)])


def _fmt(c: float) -> str:
    return f"{c:.6g}"


def _combination(names: tuple[str, ...], lead: str, terms: list[tuple[float, str]]) -> str:
    """``lead + c1 name1 - c2 name2 ...`` with unit coefficients written as signs."""
    text = lead
    for c, name in terms:
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        text += (
            f" {sign} {name}"
            if np.isclose(mag, 1.0, rtol=1e-12, atol=0)
            else (f" {sign} {_fmt(mag)} {name}")
        )
    return text


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a model: ``beta = E theta``, ``Y theta = Y[:, independent] beta``.

    ============== ============ ===========================================================
    field          shape        meaning
    ============== ============ ===========================================================
    standard_names (p,) str     the model's ``parameter_names``
    independent    (r,) int     columns of ``Y`` kept (the base regressor ``Y_b``)
    dependent      (d,) int     columns regrouped into the independent ones (not zero ones)
    zero           (z,) int     columns that are zero at every state (unidentifiable)
    coefficients   (r, d)       ``K``: ``Y[:, dependent] = Y_b K``
    rtol           --           the rank tolerance used
    ============== ============ ===========================================================
    """

    standard_names: tuple[str, ...]
    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    zero: tuple[int, ...]
    coefficients: FloatArray
    rtol: float

    @property
    def count(self) -> int:
        """r, the number of base parameters (the rank of the stacked regressor)."""
        return len(self.independent)

    @property
    def labels(self) -> tuple[str, ...]:
        """A short name per base parameter: its independent standard parameter, with ``R``
        appended when others are regrouped into it (Khalil's ``ZZ1R``)."""
        k = self.coefficients
        return tuple(
            self.standard_names[j] + ("R" if k.shape[1] and np.any(k[i] != 0.0) else "")
            for i, j in enumerate(self.independent)
        )

    @property
    def names(self) -> tuple[str, ...]:
        """Each base parameter as its combination of standard ones, e.g. ``XX2 - YY2 + ...``."""
        out = []
        for i, j in enumerate(self.independent):
            terms = [
                (float(c), self.standard_names[d])
                for c, d in zip(self.coefficients[i], self.dependent, strict=True)
                if c != 0.0
            ]
            out.append(_combination(self.standard_names, self.standard_names[j], terms))
        return tuple(out)

    @property
    def matrix(self) -> FloatArray:
        """E : (r, p) with ``beta = E theta``."""
        e = np.zeros((self.count, len(self.standard_names)))
        e[np.arange(self.count), list(self.independent)] = 1.0
        if self.dependent:
            e[:, list(self.dependent)] = self.coefficients
        return e

    def of(self, theta: ArrayLike) -> FloatArray:
        """The base parameters of given standard parameters, ``beta = E theta``.

        Parameters
        ----------
        theta : (p,) float
            Standard parameters, in ``standard_names`` order.

        Returns
        -------
        beta : (r,) float ndarray
            The base parameters, in ``names`` order.
        """
        th = np.asarray(theta, dtype=np.float64)
        if th.shape != (len(self.standard_names),):
            raise ValueError(f"theta must have shape ({len(self.standard_names)},), got {th.shape}")
        out: FloatArray = self.matrix @ th
        return out

    def reduce(self, y: FloatArray) -> FloatArray:
        """The base columns of a (stacked) regressor.

        Parameters
        ----------
        y : (..., p) float ndarray
            A regressor over the standard parameters (unchecked).

        Returns
        -------
        Y_b : (..., r) float ndarray
            Its independent columns: ``Y_b beta == y theta`` for ``beta = of(theta)``.
        """
        out: FloatArray = y[..., list(self.independent)]
        return out


@one_blas_thread
def base_parameters(
    model: object,
    states: int = 100,
    seed: int = 0,
    rtol: float = RANK_TOLERANCE,
    subset: Sequence[str] | None = None,
) -> BaseParameters:
    """The base parameters of ``model`` from its regressor stacked over random states.

    Parameters
    ----------
    model : LinearInParameters
        Any backend linear in its parameters (the PUMA backends, a URDF through
        ``PinocchioDynamics.from_urdf``).
    states : int
        Number of random states (:func:`random_states`); ``states * n`` must be at least p.
    seed : int
        Seed of the states.
    rtol : float
        Rank tolerance (see the module docstring), in (0, 1).
    subset : sequence of str, optional
        Only these parameters (the others taken as known and zero), e.g. the rigid-body ones
        without motor inertias and friction; default all of ``parameter_names``.

    Raises
    ------
    ValueError
        If the greedy choice and the pivoted QR disagree on the rank (states too few or
        ``rtol`` too loose), naming both counts.

    Returns
    -------
    BaseParameters
        The independent combinations: names, the standard parameters they group, and the
        matrix ``E`` of ``beta = E theta``.

    Examples
    --------
    >>> from puma_pin import AKB86, PinocchioDynamics
    >>> dyn = PinocchioDynamics(AKB86)
    >>> bp = base_parameters(dyn)
    >>> bp.count, bp.labels[1], bp.names[1]
    (52, 'MX2R', 'MX2 + 0.4318 m3 + 0.4318 m4 + 0.4318 m5 + 0.4318 m6')
    >>> rigid = [name for name in dyn.parameter_names if not name.startswith(("Im", "vis", "cou"))]
    >>> base_parameters(dyn, subset=rigid).count
    36
    """
    lin = check_model(model)
    tol = check_real("rtol", rtol, low=0.0, strict=True)
    if tol >= 1.0:
        raise ValueError(f"rtol must be in (0, 1), got {tol}")
    if isinstance(states, bool) or not isinstance(states, int) or states < 1:
        raise ValueError(f"states must be a positive integer, got {states!r}")
    every = tuple(lin.parameter_names)
    names = every if subset is None else check_names("subset", subset)
    unknown = [name for name in names if name not in every]
    if unknown or not names:
        raise ValueError(f"subset must be parameter names of the model, got unknown {unknown}")
    n, p = int(lin.n), len(names)
    if states * n < p:
        raise ValueError(
            f"states must be >= {-(-p // n)} ({p} parameters, {n} joints), got {states}"
        )
    w = stacked_regressor(lin, *random_states(n, states, seed))[:, [every.index(m) for m in names]]
    norms = np.linalg.norm(w, axis=0)
    zero = norms <= tol * norms.max()
    ws = np.where(zero, 0.0, w / np.where(zero, 1.0, norms))
    r_diag = np.abs(np.diag(scipy.linalg.qr(ws, mode="r", pivoting=True)[0]))
    rank = int(np.sum(r_diag > tol * r_diag[0]))
    # greedy choice in the preferred order, by Gram-Schmidt with re-orthogonalisation
    basis: list[FloatArray] = []
    kept: list[int] = []
    for j in sorted(range(p), key=lambda j: _preference(names[j], j)):
        if zero[j]:
            continue
        v = ws[:, j].copy()
        for _ in range(2):
            for b in basis:
                v -= (b @ v) * b
        size = float(np.linalg.norm(v))
        if size > tol:
            basis.append(v / size)
            kept.append(j)
    if len(kept) != rank:
        raise ValueError(
            f"the rank is ambiguous at rtol = {tol:g}: pivoted QR finds {rank} independent "
            f"columns, the ordered choice {len(kept)}; use more states or another rtol"
        )
    kept.sort()
    dependent = [j for j in range(p) if j not in kept and not zero[j]]
    wb = w[:, kept]
    k = np.zeros((len(kept), len(dependent)))
    if dependent:
        k = np.asarray(np.linalg.lstsq(wb, w[:, dependent], rcond=None)[0], dtype=np.float64)
        scale = norms[dependent][None, :] / norms[kept][:, None]
        k[np.abs(k) <= _COEFFICIENT_ZERO * scale] = 0.0
    return BaseParameters(
        standard_names=names,
        independent=tuple(kept),
        dependent=tuple(dependent),
        zero=tuple(int(j) for j in np.flatnonzero(zero)),
        coefficients=k,
        rtol=tol,
    )
