"""The dynamics interface every backend implements, and what follows from it for free.

Modern names (the thesis swaps them, SPEC section 1):

* ``inverse_dynamics(q, qd, qdd) -> tau`` (thesis "forward dynamics", FDPUMA-style routines),
* ``forward_dynamics(q, qd, tau) -> qdd`` (thesis "inverse dynamics", DYPUMA).

The rigid-body equation, with reflected motor inertia ``Im`` and joint friction,

    tau = (M_rb(q) + diag(Im)) qdd + C(q, qd) qd + g(q) + tau_f(qd),
    tau_f = viscous * qd + coulomb * sign(qd)          (thesis eq. 4.26, FRIC)

``mass_matrix`` includes ``diag(Im)``; ``bias_torques(q, qd) = inverse_dynamics(q, qd, 0)``
(Coriolis, centrifugal, gravity and, where the parameter set has it, friction);
``gravity(q) = inverse_dynamics(q, 0, 0)`` is the torque that holds the arm still.

Input is validated here, once, at the boundary: each backend's public methods call
:func:`check_vector`; the ``*_unchecked`` helpers below assume validated arrays.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Dynamics",
    "check_batch",
    "check_vector",
    "coupling_coefficients",
    "forward_dynamics_by_solve",
    "friction_torque",
    "kinetic_energy",
    "mass_matrix_from_inverse",
]

FloatArray = NDArray[np.float64]


@runtime_checkable
class Dynamics(Protocol):
    """What a dynamics backend provides. Shapes are fixed: ``q, qd, qdd, tau`` are ``(n,)``.

    Attributes
    ----------
    n : int
        Number of joints.
    name : str
        Short backend name used in tables (``"pinocchio"``, ``"explicit"``, ...).
    """

    n: int
    name: str

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """tau : (n,) N m, the joint torque producing ``qdd`` at state ``(q, qd)``."""
        ...

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M : (n, n) kg m^2, symmetric positive definite, motor inertias included."""
        ...

    def bias_torques(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """h : (n,) N m, equal to ``inverse_dynamics(q, qd, 0)``."""
        ...

    def gravity(self, q: ArrayLike) -> FloatArray:
        """g : (n,) N m, equal to ``inverse_dynamics(q, 0, 0)``."""
        ...

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd : (n,) rad/s^2, solving ``M qdd = tau - h``."""
        ...


def check_vector(name: str, x: ArrayLike, n: int) -> FloatArray:
    """Validate one state vector: float64, shape ``(n,)``, finite.

    Raises
    ------
    ValueError
        Naming the argument and the expected shape.

    >>> check_vector("q", [0, 1, 2], 3)
    array([0., 1., 2.])
    >>> check_vector("q", [0, 1], 3)
    Traceback (most recent call last):
    ...
    ValueError: q must have shape (3,), got (2,)
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real array of shape ({n},), got {x!r}") from exc
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def check_batch(name: str, x: ArrayLike, n: int, rows: int | None = None) -> FloatArray:
    """Validate a batch of states: float64, shape ``(N, n)``, finite (``N == rows`` if given)."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real array of shape (N, {n}), got {x!r}") from exc
    if arr.ndim != 2 or arr.shape[1] != n or (rows is not None and arr.shape[0] != rows):
        want = f"({rows if rows is not None else 'N'}, {n})"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def friction_torque(viscous: FloatArray, coulomb: FloatArray, qd: FloatArray) -> FloatArray:
    """Joint friction, thesis eq. 4.26 (FRIC): ``viscous * qd + coulomb * sign(qd)``.

    Works on ``(n,)`` and, broadcasting, on ``(N, n)`` velocities. ``sign(0) = 0``: a joint at
    rest carries no friction torque (static friction is not modelled).

    >>> friction_torque(np.array([0.1]), np.array([0.5]), np.array([-2.0]))
    array([-0.7])
    """
    return viscous * qd + coulomb * np.sign(qd)


def forward_dynamics_by_solve(m: FloatArray, h: FloatArray, tau: FloatArray) -> FloatArray:
    """``qdd = M^{-1} (tau - h)`` by a Cholesky factorisation (no inverse is formed)."""
    c, low = scipy.linalg.cho_factor(m, check_finite=False)
    out: FloatArray = scipy.linalg.cho_solve((c, low), tau - h, check_finite=False)
    return out


def mass_matrix_from_inverse(dyn: Dynamics, q: ArrayLike) -> FloatArray:
    """M built column by column from ``inverse_dynamics(q, 0, e_j) - g(q)``.

    A slow, backend-independent check (Walker & Orin 1982, method 1, in terms of the interface).
    """
    g = dyn.gravity(q)
    zero = np.zeros(dyn.n)
    cols = [dyn.inverse_dynamics(q, zero, e) - g for e in np.eye(dyn.n)]
    return np.column_stack(cols)


def kinetic_energy(dyn: Dynamics, q: ArrayLike, qd: ArrayLike) -> float:
    """``0.5 qd^T M(q) qd``, J (motor inertias included)."""
    v = np.asarray(qd, dtype=np.float64)
    return 0.5 * float(v @ dyn.mass_matrix(q) @ v)


def coupling_coefficients(m: FloatArray) -> FloatArray:
    """Tourassis & Neuman's coupling coefficients ``k_ij = |D_ij| / sqrt(D_ii D_jj)``.

    Parameters
    ----------
    m : (n, n) float
        A symmetric positive definite mass matrix.

    Returns
    -------
    (n, n) float in [0, 1], ones on the diagonal.

    References
    ----------
    V. D. Tourassis, C. P. Neuman, "Properties and structure of dynamic robot models for
    control engineering applications", Mechanism and Machine Theory 20(1), 1985.

    >>> float(coupling_coefficients(np.array([[4.0, 1.0], [1.0, 1.0]]))[0, 1])
    0.5
    """
    d = np.sqrt(np.diag(m))
    out: FloatArray = np.abs(m) / np.outer(d, d)
    return out
