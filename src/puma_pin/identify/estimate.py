"""Estimates of the base parameters: ordinary and weighted least squares, and a physically
consistent estimate of the standard parameters.

With ``W`` the base regressor stacked over the samples (N n, r) and ``y`` the torques (N n,):

* OLS: ``beta = argmin |W beta - y|`` (QR), residual variance ``s^2 = |r|^2 / (N n - r)``,
  covariance ``s^2 (W^T W)^-1``;
* WLS (Gautier 1997): each joint's rows divided by its OLS residual standard deviation
  ``s_j`` (``|r_j|^2 / (N - r / n)``), covariance ``(W^T S^-1 W)^-1``;
* relative standard deviation ``100 std / |beta|`` %; a parameter with less than
  :data:`WELL_IDENTIFIED` % is *well identified*.
* physically consistent (Wensing, Kim & Slotine 2017): every link's pseudo-inertia
  ``J = [[Sigma, h], [h^T, m]]`` (``Sigma = tr(I)/2 1 - I`` about the joint frame's origin,
  ``h = m c``) positive definite, motor inertias and friction coefficients >= 0. Each ``J`` is
  written ``U U^T`` with the log-Cholesky factor of Rucker & Wensing (2022),
  ``U = e^alpha [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]]``,
  so any ten real numbers give a realisable link; :func:`scipy.optimize.least_squares`
  minimises the WLS residual over them (its bounds keep the motor inertias and friction >= 0)
  plus a small ridge ``gamma`` towards a prior (the model's own parameters, made consistent)
  that fixes the combinations the data cannot see. A parameter that is a base parameter by
  itself (a friction coefficient, ``Im3``) gets no ridge: the data alone determine it.

References
----------
M. Gautier, "Dynamic identification of robots with power model", ICRA 1997.
P. M. Wensing, S. Kim, J.-J. E. Slotine, "Linear matrix inequalities for physically consistent
inertial parameter identification", IEEE Robotics and Automation Letters 3(1), 2017.
C. Rucker, P. M. Wensing, "Smooth parameterization of rigid-body inertia", IEEE Robotics and
Automation Letters 7(2), 2022.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from .._checks import FloatArray, check_real
from ._threads import one_blas_thread
from .base import BaseParameters, check_model, stacked_regressor
from .data import Measurements, decimate, near_reversal

__all__ = [
    "WELL_IDENTIFIED",
    "Estimate",
    "consistent",
    "link_blocks",
    "log_cholesky",
    "observation",
    "ols",
    "pseudo_inertia",
    "theta_from_log_cholesky",
    "wls",
]

WELL_IDENTIFIED = 5.0
"""A base parameter whose relative standard deviation is below this, 5 %, is well
identified."""

_LINK = ("m", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")
_NONNEGATIVE = re.compile(r"^(Im|viscous|coulomb)\d+$")


@dataclass(frozen=True)
class Estimate:
    """Base parameters estimated from data.

    ============ ========= ==============================================================
    field        shape     meaning
    ============ ========= ==============================================================
    method       --        ``"OLS"``, ``"WLS"`` or ``"consistent"``
    values       (r,)      the base parameters (in :class:`BaseParameters` order)
    std          (r,)      their standard deviations (for ``consistent``: the WLS ones)
    sigma        (n,)      the residual standard deviation of each joint, N m
    theta        (p,)      standard parameters (``consistent`` only; else None)
    ============ ========= ==============================================================
    """

    method: str
    values: FloatArray
    std: FloatArray
    sigma: FloatArray
    theta: FloatArray | None = None

    @property
    def relative(self) -> FloatArray:
        """Relative standard deviation, %: ``100 std / |value|`` (inf for a zero value)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            out: FloatArray = np.where(
                self.values != 0.0, 100.0 * self.std / np.abs(self.values), np.inf
            )
        return out

    @property
    def well_identified(self) -> np.ndarray:
        """(r,) bool: relative standard deviation below
        :data:`~puma_pin.identify.estimate.WELL_IDENTIFIED` %."""
        out: np.ndarray = self.relative < WELL_IDENTIFIED
        return out


def observation(
    model: object,
    base: BaseParameters,
    meas: Measurements,
    factor: int = 1,
    speed: float = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """``(W, y)``: the base regressor stacked over the samples (M n, r) and the torques (M n,),
    both through :func:`~puma_pin.identify.decimate` by ``factor`` (1: as they are).

    ``meas`` must carry ``qd`` and ``qdd`` (a simulator's, or :func:`filter_measurements`').

    With ``speed`` > 0 (rad/s), the equations near a velocity reversal
    (:func:`~puma_pin.identify.near_reversal`) are zero rows of ``W`` and ``y``: they
    carry no weight, and the estimates count only the other rows.

    Parameters
    ----------
    model : LinearInParameters
        The model identified.
    base : BaseParameters
        Its base parameters.
    meas : Measurements
        Complete measurements (positions, velocities, accelerations, torques).
    factor : int
        Decimation factor, >= 1.
    speed : float, rad/s
        Equations of a joint slower than this within the filter's reach are dropped (0: keep all).

    Returns
    -------
    W : (M n, r) float ndarray
        The base regressor, state by state (rows ``k n`` to ``k n + n - 1`` are sample k's).
    y : (M n,) float ndarray, N m
        The torques, in the same order.
    """
    lin = check_model(model)
    check_real("speed", speed, low=0.0)
    if meas.n != lin.n:
        raise ValueError(f"meas has {meas.n} joints, the model {lin.n}")
    w = stacked_regressor(lin, *meas.states())
    names = tuple(lin.parameter_names)
    if names != base.standard_names:
        w = w[:, [names.index(m) for m in base.standard_names]]
    n, r = lin.n, base.count
    wb = decimate(base.reduce(w).reshape(-1, n * r), meas.dt, factor).reshape(-1, r)
    y = decimate(meas.tau, meas.dt, factor).ravel()
    if speed > 0.0:
        drop = near_reversal(meas, factor, speed).ravel()
        wb[drop] = 0.0
        y[drop] = 0.0
    return wb, y


def _solve(w: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least squares by QR: ``(beta, R^-1)``; :class:`ValueError` if ``W`` is rank deficient."""
    if w.shape[0] <= w.shape[1]:
        raise ValueError(f"need more equations ({w.shape[0]}) than base parameters ({w.shape[1]})")
    qm, r = scipy.linalg.qr(w, mode="economic")
    d = np.abs(np.diag(r))
    if d.min() <= 1e-12 * d.max():
        raise ValueError(
            "the data do not excite every base parameter (the base regressor is rank deficient): "
            "use an exciting path"
        )
    beta = scipy.linalg.solve_triangular(r, qm.T @ y)
    r_inv = scipy.linalg.solve_triangular(r, np.eye(r.shape[0]))
    return beta, r_inv


def _used(w: FloatArray) -> NDArray[np.bool_]:
    """(rows,) bool: the equations that carry data (not the zero rows of a dropped one)."""
    out: NDArray[np.bool_] = np.any(w != 0.0, axis=1)
    return out


def _per_joint_sigma(res: FloatArray, w: FloatArray, n: int) -> FloatArray:
    e = res.reshape(-1, n)
    used = _used(w).reshape(-1, n).sum(axis=0)
    dof = np.maximum(used - w.shape[1] / n, 1.0)
    out: FloatArray = np.sqrt((e**2).sum(axis=0) / dof)
    return out


@one_blas_thread
def ols(w: FloatArray, y: FloatArray, n: int) -> Estimate:
    """Ordinary least squares on ``(W, y)`` of :func:`observation`, ``n`` joints.

    Parameters
    ----------
    w : (M n, r) float ndarray
        The base regressor.
    y : (M n,) float ndarray, N m
        The torques.
    n : int
        Number of joints (the rows cycle through them).

    Returns
    -------
    Estimate
        ``"OLS"``: the base parameters, their standard deviations, each joint's residual
        standard deviation.
    """
    beta, r_inv = _solve(w, y)
    res = y - w @ beta
    s2 = float(res @ res) / max(int(_used(w).sum()) - w.shape[1], 1)
    std = np.sqrt(s2 * np.sum(r_inv**2, axis=1))
    return Estimate("OLS", beta, std, _per_joint_sigma(res, w, n))


@one_blas_thread
def wls(w: FloatArray, y: FloatArray, n: int, sigma: ArrayLike | None = None) -> Estimate:
    """Weighted least squares: each joint's rows divided by its residual standard deviation
    ``sigma`` (n,) (default: OLS's, Gautier's two-step estimate).

    Parameters
    ----------
    w : (M n, r) float ndarray
        The base regressor.
    y : (M n,) float ndarray, N m
        The torques.
    n : int
        Number of joints.
    sigma : (n,) float, N m, optional
        Each joint's weight; > 0.

    Returns
    -------
    Estimate
        ``"WLS"``: the base parameters, their standard deviations, each joint's residual
        standard deviation.
    """
    s = ols(w, y, n).sigma if sigma is None else np.asarray(sigma, dtype=np.float64)
    if s.shape != (n,) or not np.all(s > 0):
        raise ValueError(f"sigma must be (n,) and > 0, got {s}")
    scale = np.tile(1.0 / s, w.shape[0] // n)
    beta, r_inv = _solve(w * scale[:, None], y * scale)
    std = np.sqrt(np.sum(r_inv**2, axis=1))
    res = y - w @ beta
    return Estimate("WLS", beta, std, _per_joint_sigma(res, w, n))


# --------------------------------------------------------------------------------------------
# Physical consistency
# --------------------------------------------------------------------------------------------
def link_blocks(names: tuple[str, ...]) -> list[list[int]]:
    """Indices of each link's ten parameters ``m, MX, .., ZZ`` (Pinocchio's order) in
    ``names``; [] when the model's parameters are not per-link inertias (the explicit model's
    grouped constants)."""
    blocks = []
    link = 1
    while f"m{link}" in names:
        try:
            blocks.append([names.index(f"{p}{link}") for p in _LINK])
        except ValueError:
            return []
        link += 1
    return blocks


def pseudo_inertia(pi: ArrayLike) -> FloatArray:
    """J : (4, 4) the pseudo-inertia of ``[m, MX, MY, MZ, XX, XY, YY, XZ, YZ, ZZ]`` (inertia
    about the frame's origin): ``[[tr(I)/2 1 - I, h], [h^T, m]]``.

    >>> bool(np.all(np.linalg.eigvalsh(pseudo_inertia([1, 0, 0, 0, 0.2, 0, 0.2, 0, 0, 0.2])) > 0))
    True
    """
    m, hx, hy, hz, xx, xy, yy, xz, yz, zz = np.asarray(pi, dtype=np.float64)
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    j = np.zeros((4, 4))
    j[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    j[:3, 3] = j[3, :3] = (hx, hy, hz)
    j[3, 3] = m
    return j


def _theta_of_j(j: FloatArray) -> FloatArray:
    sig = j[:3, :3]
    inertia = np.trace(sig) * np.eye(3) - sig
    return np.array(
        [
            j[3, 3],
            *j[:3, 3],
            inertia[0, 0],
            inertia[0, 1],
            inertia[1, 1],
            inertia[0, 2],
            inertia[1, 2],
            inertia[2, 2],
        ]
    )


def _factor(x: FloatArray) -> FloatArray:
    alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3 = x
    u: FloatArray = np.exp(alpha) * np.array(
        [
            [np.exp(d1), s12, s13, t1],
            [0.0, np.exp(d2), s23, t2],
            [0.0, 0.0, np.exp(d3), t3],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    return u


def theta_from_log_cholesky(x: ArrayLike) -> FloatArray:
    """The link parameters (10,) of log-Cholesky coordinates ``(alpha, d1, d2, d3, s12, s23,
    s13, t1, t2, t3)``: always a positive-definite pseudo-inertia (Rucker & Wensing 2022)."""
    u = _factor(np.asarray(x, dtype=np.float64))
    return _theta_of_j(u @ u.T)


_ENTRY = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))
"""The entry of U each coordinate after ``alpha`` moves (d1, d2, d3, s12, s23, s13, t1..t3)."""


def _theta_and_jacobian(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """theta (10,) of log-Cholesky ``x`` and its Jacobian d theta / d x (10, 10), exactly:
    ``J = U U^T`` gives ``dJ = dU U^T + U dU^T``, and theta is linear in J."""
    u = _factor(x)
    jac = np.empty((10, 10))
    du = [u]  # d/d alpha
    for k, (r, c) in enumerate(_ENTRY):
        d = np.zeros((4, 4))
        d[r, c] = u[r, c] if k < 3 else np.exp(x[0])  # e^alpha e^d_i on the diagonal
        du.append(d)
    for k, d in enumerate(du):
        dj = d @ u.T
        jac[:, k] = _theta_of_j(dj + dj.T)
    return _theta_of_j(u @ u.T), jac


def log_cholesky(pi: ArrayLike, floor: float = 1e-6) -> FloatArray:
    """Log-Cholesky coordinates (10,) of link parameters ``pi`` (10,); a pseudo-inertia that
    is not positive definite is first moved to the nearest one with eigenvalues at least
    ``floor`` times its largest (a massless or flat link)."""
    j = pseudo_inertia(pi)
    lam, vec = np.linalg.eigh(j)
    low = floor * max(float(lam.max()), 1e-12)
    if lam.min() < low:
        j = (vec * np.maximum(lam, low)) @ vec.T
    flip = j[::-1, ::-1]
    u = np.linalg.cholesky(0.5 * (flip + flip.T))[::-1, ::-1]  # J = U U^T, U upper triangular
    alpha = np.log(u[3, 3])
    u = u / u[3, 3]
    return np.array(
        [alpha, *np.log(np.diag(u)[:3]), u[0, 1], u[1, 2], u[0, 2], u[0, 3], u[1, 3], u[2, 3]]
    )


_LOG_CHOLESKY_BOX = np.array([[-20.0, 10.0]] + [[-8.0, 8.0]] * 3 + [[-100.0, 100.0]] * 6)
"""Bounds of the log-Cholesky coordinates. ``alpha`` in [-20, 10]: masses ``e^(2 alpha)`` from
4e-18 to 5e8 kg. ``d`` in [-8, 8]: each ``e^(2 d)``, an eigenvalue of the pseudo-inertia relative
to the mass, above 1e-7 (a link 3e-4 times as thick as it is wide), so that the link stays
positive definite after rounding to standard parameters (at -20 a flat link's smallest
eigenvalue, 1e-18 of its mass, is lost to rounding). ``|s|, |t| < 100`` (m)."""


@one_blas_thread
def consistent(
    model: object,
    base: BaseParameters,
    w: FloatArray,
    y: FloatArray,
    sigma: ArrayLike,
    prior: ArrayLike | None = None,
    gamma: float = 1e-3,
) -> Estimate:
    """The physically consistent estimate (the module docstring) of standard parameters.

    Parameters
    ----------
    model : LinearInParameters
        With per-link parameters named as Pinocchio's (``m1, MX1, .., ZZ1, m2, ..``).
    base : BaseParameters
        Its base parameters.
    w, y : float ndarray
        The observation (:func:`observation`).
    sigma : (n,) float, N m
        The per-joint weights (WLS's residual standard deviations).
    prior : (p,) float, optional
        Parameters the ridge pulls towards; default the model's own.
    gamma : float
        Weight of the ridge relative to the data (>= 0).

    Returns
    -------
    Estimate
        ``"consistent"``: base parameters ``E theta`` of standard parameters ``theta`` (kept
        in ``Estimate.theta``) whose every link has a physical inertia.

    Raises
    ------
    ValueError
        If the model's parameters are not per-link inertias.
    """
    lin = check_model(model)
    names = base.standard_names
    blocks = link_blocks(names)
    if not blocks:
        raise ValueError(
            "model: a consistent estimate needs per-link parameters m1, MX1, .., ZZ1, .. "
            f"(Pinocchio's); this model has {list(names)[:4]}..."
        )
    g = check_real("gamma", gamma, low=0.0)
    n = lin.n
    all_names = tuple(lin.parameter_names)
    theta0 = lin.parameters() if prior is None else np.asarray(prior, dtype=np.float64)
    if theta0.shape == (len(all_names),) and all_names != names:
        theta0 = theta0[[all_names.index(m) for m in names]]
    if theta0.shape != (len(names),):
        raise ValueError(f"prior must have shape ({len(names)},), got {theta0.shape}")
    s = np.asarray(sigma, dtype=np.float64)
    scale = np.tile(1.0 / s, w.shape[0] // n)
    qm, r = scipy.linalg.qr(w * scale[:, None], mode="economic")
    z = qm.T @ (y * scale)
    e = base.matrix
    re = r @ e  # data residual of theta: R E theta - z
    ridge = g * float(np.linalg.norm(re, 2))
    alone = {i for i in range(len(names)) if np.count_nonzero(e[:, i]) == 1}
    alone = {i for i in alone if np.count_nonzero(e[np.flatnonzero(e[:, i])[0]]) == 1}
    tied = np.array([i not in alone for i in range(len(names))])
    in_link = sorted(i for b in blocks for i in b)
    rest = [i for i in range(len(names)) if i not in set(in_link)]
    lower = np.array([0.0 if _NONNEGATIVE.match(names[i]) else -np.inf for i in rest])
    prior_links = [theta_from_log_cholesky(log_cholesky(theta0[b])) for b in blocks]
    theta_prior = theta0.copy()
    for b, pi in zip(blocks, prior_links, strict=True):
        theta_prior[b] = pi

    # residual A theta(x) - b: the weighted data, then the ridge on the tied parameters
    a = np.vstack([re, ridge * np.eye(len(names))[tied]])
    b_vec = np.concatenate([z, ridge * theta_prior[tied]])
    links = len(blocks)

    def theta_of(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        th = np.empty(len(names))
        d = np.zeros((len(names), len(x)))
        for k, blk in enumerate(blocks):
            th[blk], d[np.ix_(blk, range(10 * k, 10 * k + 10))] = _theta_and_jacobian(
                x[10 * k : 10 * k + 10]
            )
        th[rest] = x[10 * links :]
        d[rest, range(10 * links, len(x))] = 1.0
        return th, d

    def residual(x: FloatArray) -> FloatArray:
        out: FloatArray = a @ theta_of(x)[0] - b_vec
        return out

    def jacobian(x: FloatArray) -> FloatArray:
        out: FloatArray = a @ theta_of(x)[1]
        return out

    # start: the prior's links, the WLS values of the parameters outside links
    beta_wls = scipy.linalg.solve_triangular(r, z)
    start_rest = theta0[rest].copy()
    for k, i in enumerate(rest):
        if i in base.independent and not np.any(base.coefficients[base.independent.index(i)]):
            start_rest[k] = beta_wls[base.independent.index(i)]
    start_rest = np.maximum(start_rest, np.where(np.isfinite(lower), 1e-6, -np.inf))
    x0 = np.concatenate([*(log_cholesky(pi) for pi in prior_links), start_rest])
    box = np.tile(_LOG_CHOLESKY_BOX, (len(blocks), 1))
    lo = np.concatenate([box[:, 0], lower])
    hi = np.concatenate([box[:, 1], np.full(len(rest), np.inf)])
    fit = scipy.optimize.least_squares(
        residual,
        np.clip(x0, lo + 1e-9, hi - 1e-9),
        jac=jacobian,
        bounds=(lo, hi),
        x_scale="jac",
        ftol=1e-6,  # the cost to 1e-6: a thousandth of the noise's share (tighter: 2x the time)
        max_nfev=300,
    )
    theta = theta_of(fit.x)[0]
    wls_std = np.sqrt(np.sum(scipy.linalg.solve_triangular(r, np.eye(r.shape[0])) ** 2, axis=1))
    res = y - w @ (e @ theta)
    return Estimate("consistent", e @ theta, wls_std, _per_joint_sigma(res, w, n), theta)
