"""The dynamics interface every backend implements: the contract, and what follows from it.

Modern names (the thesis swaps them): ``inverse_dynamics(q, qd, qdd) -> tau`` (the thesis's
"forward dynamics", IDPUMA) and ``forward_dynamics(q, qd, tau) -> qdd`` (its "inverse dynamics",
DYPUMA). The model of every backend is

    tau = M(q) qdd + c(q, qd) + g(q) + tau_f(qd),
    tau_f = viscous * qd + coulomb * sign(qd)          (thesis eq. 4.26, FRIC)

or, with asymmetric Coulomb friction (levels ``coulomb_neg``, ``coulomb_pos`` >= 0 for the two
directions, as the Corke & Armstrong-Helouvry consensus set has), ``tau_f = viscous * qd +
coulomb_pos`` for ``qd > 0`` and ``viscous * qd - coulomb_neg`` for ``qd < 0`` (0 at rest),

with ``M`` the rigid-body mass matrix plus the reflected motor inertias ``diag(Im)`` (Pinocchio's
armature), ``c`` the Coriolis and centrifugal torque, ``g`` the holding torque against gravity.

The contract (:class:`Dynamics`)
--------------------------------
============================== ============ ===================================================
method                         returns      equals
============================== ============ ===================================================
``inverse_dynamics(q,qd,qdd)`` (n,) N m     ``M qdd + c + g + tau_f``
``mass_matrix(q)``             (n, n)       ``M``, symmetric positive definite, ``Im`` included
``bias_torques(q, qd)``        (n,) N m     ``c + g + tau_f`` = ``inverse_dynamics(q, qd, 0)``
``gravity(q)``                 (n,) N m     ``g`` = ``inverse_dynamics(q, 0, 0)``
``friction(qd)``               (n,) N m     ``tau_f``; the rigid-body bias is ``bias - friction``
``forward_dynamics(q,qd,tau)`` (n,) rad/s^2 ``M^-1 (tau - bias)``
``*_batch``                    (N, ...)     row k equals the single call on row k
``unchecked``                  a kernel     the same methods without input validation
============================== ============ ===================================================

Public methods validate their input once (:mod:`puma_pin._checks`: shape ``(n,)`` or ``(N, n)``,
real, finite; :class:`TypeError` / :class:`ValueError` naming the argument) and never return a
non-finite result: finite input that overflows (``qd = 1e200``, a payload of 1e300 kg) raises
:class:`NonFiniteResult` naming the method (:func:`finite_result`, applied to every public method
of :class:`CheckedDynamics` and of the backends' extras: regressors, ``coriolis_matrix``,
``matrices``), and an indefinite mass matrix :class:`SingularMassMatrix`. Inner loops
(the simulator) call ``dyn.unchecked``, a :class:`Kernel` that assumes validated float64 arrays.

A backend is a :class:`KernelBase` subclass (the physics, unchecked; defaults derive gravity,
bias, forward dynamics and the batches from the rest, and a backend overrides them for speed)
wrapped by a :class:`CheckedDynamics` subclass (validation, shared by all).

Backends that are linear in their parameters also satisfy :class:`LinearInParameters`:
``regressor(q, qd, qdd) @ parameters() == inverse_dynamics(q, qd, qdd)``, with the same name for
the same physical quantity on every backend (``Im1``..``Im6`` the motor inertias,
``viscous1``..``viscous6`` and ``coulomb1``..``coulomb6`` the friction coefficients; a backend
with asymmetric friction has ``coulomb_neg1``..``coulomb_neg6`` and ``coulomb_pos1``..
``coulomb_pos6`` in place of ``coulomb1``..``coulomb6``, see :func:`friction_names`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, _as_real, check_batch, check_state, check_vector

__all__ = [
    "CheckedDynamics",
    "Dynamics",
    "DynamicsError",
    "Kernel",
    "KernelBase",
    "LinearInParameters",
    "NonFiniteResult",
    "SingularMassMatrix",
    "cholesky_solve",
    "coupling_coefficients",
    "finite_result",
    "friction_names",
    "friction_of",
    "friction_torque",
    "kinetic_energy",
    "mass_matrix_from_inverse",
    "solve_spd",
    "solve_spd_rows",
]


def friction_names(n: int, asymmetric: bool = False) -> tuple[str, ...]:
    """Parameter names of the friction coefficients: ``viscous1..n``, then ``coulomb1..n``
    (asymmetric: ``coulomb_neg1..n``, then ``coulomb_pos1..n``).

    >>> friction_names(2)
    ('viscous1', 'viscous2', 'coulomb1', 'coulomb2')
    >>> friction_names(1, asymmetric=True)
    ('viscous1', 'coulomb_neg1', 'coulomb_pos1')
    """
    kinds = ("coulomb_neg", "coulomb_pos") if asymmetric else ("coulomb",)
    return tuple(f"{kind}{i}" for kind in ("viscous", *kinds) for i in range(1, n + 1))


def friction_of(params: Any) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """``(viscous, coulomb, coulomb_neg)`` of a parameter set, as a kernel holds them.

    ``coulomb`` is the symmetric levels, or for asymmetric friction the levels for ``qd > 0``;
    ``coulomb_neg`` is None (symmetric) or the levels for ``qd < 0``.
    """
    if params.asymmetric_friction:
        return params.viscous, params.coulomb_pos, params.coulomb_neg
    return params.viscous, params.coulomb, None


class DynamicsError(ValueError):
    """A dynamics computation that has no finite answer."""


class SingularMassMatrix(DynamicsError):
    """The mass matrix is not positive definite (a model with non-physical parameters)."""


class NonFiniteResult(DynamicsError):
    """A computation on finite input produced NaN or inf (an absurd state, an overflow)."""


# --------------------------------------------------------------------------------------------
# The contract
# --------------------------------------------------------------------------------------------
@runtime_checkable
class Kernel(Protocol):
    """The physics without validation: float64 arrays of the right shape are assumed."""

    n: int

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray: ...
    def mass_matrix(self, q: FloatArray) -> FloatArray: ...
    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray: ...
    def gravity(self, q: FloatArray) -> FloatArray: ...
    def friction(self, qd: FloatArray) -> FloatArray: ...
    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray: ...
    def inverse_dynamics_batch(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> FloatArray: ...
    def mass_matrix_batch(self, q: FloatArray) -> FloatArray: ...
    def bias_torques_batch(self, q: FloatArray, qd: FloatArray) -> FloatArray: ...
    def gravity_batch(self, q: FloatArray) -> FloatArray: ...
    def forward_dynamics_batch(
        self, q: FloatArray, qd: FloatArray, tau: FloatArray
    ) -> FloatArray: ...


@runtime_checkable
class Dynamics(Protocol):
    """What a dynamics backend provides (see the module's contract table).

    Attributes
    ----------
    n : int
        Number of joints.
    name : str
        Backend name, the key it has in :data:`puma_pin.dynamics.backends.BACKENDS`.
    unchecked : Kernel
        The same physics without input validation, for inner loops.
    """

    n: int
    name: str

    @property
    def unchecked(self) -> Kernel: ...

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """The joint torques of a motion: ``M(q) qdd + c(q, qd) + g(q) + tau_f(qd)``.

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.
        qd : (n,) float, rad/s
            Joint rates.
        qdd : (n,) float, rad/s^2
            Joint accelerations.

        Returns
        -------
        (n,) float ndarray, N m
            The torques ``tau`` that produce ``qdd``.
        """
        ...

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """The joint-space mass matrix ``M(q)``, reflected motor inertias ``diag(Im)`` included.

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.

        Returns
        -------
        (n, n) float ndarray, kg m^2
            Symmetric positive definite.
        """
        ...

    def bias_torques(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Torques at zero acceleration, ``c + g + tau_f`` = ``inverse_dynamics(q, qd, 0)``.

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.
        qd : (n,) float, rad/s
            Joint rates.

        Returns
        -------
        (n,) float ndarray, N m
            Coriolis, centrifugal, gravity and friction torques.
        """
        ...

    def gravity(self, q: ArrayLike) -> FloatArray:
        """The holding torques against gravity, ``g(q)`` = ``inverse_dynamics(q, 0, 0)``.

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.

        Returns
        -------
        (n,) float ndarray, N m
            What the motors must give to hold the arm still at ``q``.
        """
        ...

    def friction(self, qd: ArrayLike) -> FloatArray:
        """The joint friction ``tau_f(qd)`` (viscous and Coulomb, thesis eq. 4.26).

        Parameters
        ----------
        qd : (n,) float, rad/s
            Joint rates.

        Returns
        -------
        (n,) float ndarray, N m
            Opposes the motion; zero at rest. The rigid-body bias is ``bias - friction``.
        """
        ...

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """The joint accelerations under given torques, ``M^-1 (tau - bias)`` (a solve, no inverse).

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.
        qd : (n,) float, rad/s
            Joint rates.
        tau : (n,) float, N m
            Joint torques.

        Returns
        -------
        (n,) float ndarray, rad/s^2
            ``qdd`` with ``inverse_dynamics(q, qd, qdd) == tau``.
        """
        ...

    def inverse_dynamics_batch(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """:meth:`inverse_dynamics` of N states at once.

        Parameters
        ----------
        q : (N, n) float, rad
            Joint angles, one arm state per row.
        qd : (N, n) float, rad/s
            Joint rates, per row.
        qdd : (N, n) float, rad/s^2
            Joint accelerations, per row.

        Returns
        -------
        (N, n) float ndarray, N m
            Row k is ``inverse_dynamics(q[k], qd[k], qdd[k])``.
        """
        ...

    def mass_matrix_batch(self, q: ArrayLike) -> FloatArray:
        """:meth:`mass_matrix` of N configurations at once.

        Parameters
        ----------
        q : (N, n) float, rad
            Joint angles, one arm state per row.

        Returns
        -------
        (N, n, n) float ndarray, kg m^2
            ``out[k]`` is ``mass_matrix(q[k])``.
        """
        ...

    def bias_torques_batch(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """:meth:`bias_torques` of N states at once.

        Parameters
        ----------
        q : (N, n) float, rad
            Joint angles, one arm state per row.
        qd : (N, n) float, rad/s
            Joint rates, per row.

        Returns
        -------
        (N, n) float ndarray, N m
            Row k is ``bias_torques(q[k], qd[k])``.
        """
        ...

    def gravity_batch(self, q: ArrayLike) -> FloatArray:
        """:meth:`gravity` of N configurations at once.

        Parameters
        ----------
        q : (N, n) float, rad
            Joint angles, one arm state per row.

        Returns
        -------
        (N, n) float ndarray, N m
            Row k is ``gravity(q[k])``.
        """
        ...

    def forward_dynamics_batch(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """:meth:`forward_dynamics` of N states at once.

        Parameters
        ----------
        q : (N, n) float, rad
            Joint angles, one arm state per row.
        qd : (N, n) float, rad/s
            Joint rates, per row.
        tau : (N, n) float, N m
            Joint torques, per row.

        Returns
        -------
        (N, n) float ndarray, rad/s^2
            Row k is ``forward_dynamics(q[k], qd[k], tau[k])``.
        """
        ...


@runtime_checkable
class LinearInParameters(Protocol):
    """A model linear in a parameter vector ``theta``: ``tau = Y(q, qd, qdd) theta``.

    Attributes
    ----------
    parameter_names : tuple of str
        One name per entry of ``theta``; the same quantity has the same name on every backend.
    """

    parameter_names: tuple[str, ...]

    def parameters(self) -> FloatArray:
        """The backend's current parameters.

        Returns
        -------
        theta : (p,) float ndarray
            In ``parameter_names`` order, SI units (kg, kg m, kg m^2, N m s/rad, N m).
        """
        ...

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """The regressor ``Y(q, qd, qdd)`` of the model's torques.

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.
        qd : (n,) float, rad/s
            Joint rates.
        qdd : (n,) float, rad/s^2
            Joint accelerations.

        Returns
        -------
        Y : (n, p) float ndarray
            ``Y @ parameters() == inverse_dynamics(q, qd, qdd)``.
        """
        ...

    def regressor_columns(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, names: Sequence[str]
    ) -> FloatArray:
        """The columns of ``regressor`` for the parameters ``names``; a backend may compute them
        without the whole regressor (an adaptive law needs only its own).

        Parameters
        ----------
        q, qd, qdd : (n,) float
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        names : sequence of str
            Entries of ``parameter_names``, in the order wanted.

        Returns
        -------
        (n, len(names)) float ndarray
            ``regressor(q, qd, qdd)[:, [parameter_names.index(k) for k in names]]``.
        """
        ...

    def with_parameters(self, theta: ArrayLike) -> Any:
        """A new backend of the same kind with other parameters; this one is unchanged.

        Parameters
        ----------
        theta : (p,) float
            In ``parameter_names`` order.

        Returns
        -------
        LinearInParameters
            A backend of this one's class whose ``parameters()`` is ``theta``.
        """
        ...


# --------------------------------------------------------------------------------------------
# Shared numerics
# --------------------------------------------------------------------------------------------
def friction_torque(
    viscous: FloatArray,
    coulomb: FloatArray,
    qd: FloatArray,
    coulomb_neg: FloatArray | None = None,
) -> FloatArray:
    """Joint friction, thesis eq. 4.26 (FRIC): ``viscous * qd + coulomb * sign(qd)``.

    With ``coulomb_neg`` (asymmetric Coulomb friction): ``viscous * qd + coulomb`` where
    ``qd > 0``, ``viscous * qd - coulomb_neg`` where ``qd < 0``.

    Works on ``(n,)`` and, broadcasting, on ``(N, n)`` velocities. ``sign(0) = 0``: a joint at
    rest carries no friction torque (static friction is not modelled).

    >>> friction_torque(np.array([0.1]), np.array([0.5]), np.array([-2.0]))
    array([-0.7])
    >>> friction_torque(np.array([0.1]), np.array([0.5]), np.array([-2.0]), np.array([0.3]))
    array([-0.5])
    """
    if coulomb_neg is None:
        out: FloatArray = viscous * qd + coulomb * np.sign(qd)
        return out
    level = np.where(qd > 0.0, coulomb, np.where(qd < 0.0, -coulomb_neg, 0.0))
    out = viscous * qd + level
    return out


def _cholesky_source(n: int, rows: bool) -> str:
    """Straight-line source of :func:`cholesky_solve` for n x n (``rows``: entries are arrays)."""
    positive = "np.all({} > 0.0)" if rows else "{} > 0.0"
    root = "np.sqrt" if rows else "math.sqrt"
    out = [f"def solve_{n}(a, b):"]
    for j in range(n):
        terms = "".join(f" - l{j}_{p} * l{j}_{p}" for p in range(j))
        out += [f"    s = a[{j}][{j}]{terms}", f"    if not {positive.format('s')}:",
                "        return None", f"    r{j} = 1.0 / {root}(s)"]  # fmt: skip
        for i in range(j + 1, n):
            terms = "".join(f" - l{i}_{p} * l{j}_{p}" for p in range(j))
            out.append(f"    l{i}_{j} = (a[{i}][{j}]{terms}) * r{j}")
    for i in range(n):
        terms = "".join(f" - l{i}_{p} * y{p}" for p in range(i))
        out.append(f"    y{i} = (b[{i}]{terms}) * r{i}")
    for i in range(n - 1, -1, -1):
        terms = "".join(f" - l{p}_{i} * x{p}" for p in range(i + 1, n))
        out.append(f"    x{i} = (y{i}{terms}) * r{i}")
    out.append("    return [" + ", ".join(f"x{i}" for i in range(n)) + "]")
    return "\n".join(out) + "\n"


@functools.cache
def _cholesky(n: int, rows: bool) -> Any:
    namespace: dict[str, Any] = {"math": math, "np": np}
    exec(compile(_cholesky_source(n, rows), f"<cholesky {n}>", "exec"), namespace)
    return namespace[f"solve_{n}"]


def cholesky_solve(a: Any, b: Any) -> list[Any] | None:
    """``x = a^{-1} b`` for symmetric positive definite ``a`` by Cholesky: ``a`` nested lists
    (n x n, lower triangle read) and ``b`` a list of n, each entry a float or an (N,) array
    (then N systems at once, each row on its own). ``None`` if a pivot is not positive (for
    arrays: in some row).

    Straight-line code, unrolled once per size (:func:`_cholesky_source`), whose operations and
    order are those of the compiled model's ``cholesky_solve`` (:mod:`.compiled`: ``L`` with its
    diagonal inverted, ``s - l l`` accumulated left to right, then the two substitutions): the
    one-state call, the rows of a batch and the compiled solve give the same numbers, bit for
    bit, whatever the batch's size.
    """
    out: list[Any] | None = _cholesky(len(b), isinstance(b[0], np.ndarray))(a, b)
    return out


def solve_spd(m: FloatArray, rhs: FloatArray) -> FloatArray:
    """``x = M^{-1} rhs`` by a Cholesky factorisation (:func:`cholesky_solve`; no inverse is
    formed).

    Raises
    ------
    SingularMassMatrix
        If ``M`` is not positive definite.

    >>> solve_spd(np.array([[4.0, 2.0], [2.0, 3.0]]), np.array([2.0, 1.0])).tolist()
    [0.5, 0.0]
    """
    x = cholesky_solve(m.tolist(), rhs.tolist())
    if x is None:
        raise SingularMassMatrix("mass matrix is not positive definite")
    return np.array(x)


def solve_spd_rows(m: FloatArray, rhs: FloatArray) -> FloatArray:
    """``m[i] x[i] = rhs[i]`` for N symmetric positive definite ``m`` (N, n, n), ``rhs`` (N, n):
    :func:`cholesky_solve` over the rows at once, each row the same numbers as its own
    :func:`solve_spd` call (so a run does not depend on which arms share its batch);
    :class:`SingularMassMatrix` names the first row that is not positive definite."""
    n = m.shape[-1]
    if len(m) == 1:  # floats beat (1,) arrays; the same numbers
        return solve_spd(m[0], rhs[0])[None]
    cols = np.moveaxis(m, 0, -1)  # (n, n, N): entry (i, j) is the rows' (N,) array
    x = cholesky_solve([[cols[i, j] for j in range(n)] for i in range(n)], list(rhs.T))
    if x is None:
        bad = next(i for i in range(len(m)) if cholesky_solve(m[i].tolist(), [0.0] * n) is None)
        raise SingularMassMatrix(f"a mass matrix of the batch is not positive definite (row {bad})")
    out: FloatArray = np.array(x).T
    return out


class KernelBase:
    """Defaults every kernel gets for free; a backend overrides what it computes faster.

    A subclass sets ``n`` and its friction (:meth:`_set_friction`: ``viscous``, ``coulomb`` and,
    for asymmetric friction, ``coulomb_neg``; (n,) or, for per-arm batches, (N, n)) and
    implements ``inverse_dynamics`` and ``mass_matrix``. Then ``gravity`` is inverse dynamics
    at rest, ``bias_torques`` inverse dynamics at ``qdd = 0``, ``forward_dynamics`` a Cholesky
    solve with ``M``, and each batch method a loop over single calls (so a batch row equals the
    single call exactly).
    """

    n: int
    viscous: FloatArray
    coulomb_pos: FloatArray
    """Symmetric Coulomb levels; with asymmetric friction, the levels for ``qd > 0``."""
    coulomb_neg: FloatArray | None = None
    """None (symmetric friction), or the Coulomb levels for ``qd < 0``."""

    def _set_friction(
        self, viscous: FloatArray, coulomb: FloatArray, coulomb_neg: FloatArray | None = None
    ) -> None:
        self.viscous, self.coulomb_pos, self.coulomb_neg = viscous, coulomb, coulomb_neg
        self.has_friction = bool(
            np.any(viscous) or np.any(coulomb) or (coulomb_neg is not None and np.any(coulomb_neg))
        )

    @property
    def asymmetric(self) -> bool:
        """True when the Coulomb friction has a level per direction."""
        return self.coulomb_neg is not None

    @property
    def coulomb(self) -> FloatArray:
        """The symmetric Coulomb levels; an asymmetric kernel refuses (so that nothing copies
        its friction as symmetric): its levels are ``coulomb_neg`` and ``coulomb_pos``."""
        if self.coulomb_neg is not None:
            raise ValueError(
                "this model has asymmetric Coulomb friction: read coulomb_neg and coulomb_pos, "
                "not coulomb"
            )
        return self.coulomb_pos

    def friction(self, qd: FloatArray) -> FloatArray:
        """tau_f : friction torque (eq. 4.26); zeros when the model has none."""
        if not self.has_friction:
            return np.zeros(qd.shape)
        return friction_torque(self.viscous, self.coulomb_pos, qd, self.coulomb_neg)

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        raise NotImplementedError

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        raise NotImplementedError

    def gravity(self, q: FloatArray) -> FloatArray:
        z = np.zeros(self.n)
        return self.inverse_dynamics(q, z, z)

    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        return self.inverse_dynamics(q, qd, np.zeros(self.n))

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        return solve_spd(self.mass_matrix(q), tau - self.bias_torques(q, qd))

    def inverse_dynamics_batch(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        return np.array([self.inverse_dynamics(*row) for row in zip(q, qd, qdd, strict=True)])

    def mass_matrix_batch(self, q: FloatArray) -> FloatArray:
        return np.array([self.mass_matrix(row) for row in q]).reshape(len(q), self.n, self.n)

    def bias_torques_batch(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        return np.array([self.bias_torques(*row) for row in zip(q, qd, strict=True)])

    def gravity_batch(self, q: FloatArray) -> FloatArray:
        return np.array([self.gravity(row) for row in q]).reshape(len(q), self.n)

    def forward_dynamics_batch(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        return np.array([self.forward_dynamics(*row) for row in zip(q, qd, tau, strict=True)])


def finite_result(name: str, x: FloatArray) -> FloatArray:
    """``x`` if every entry is finite, else :class:`NonFiniteResult` naming ``name``.

    A public method's result goes through here: finite input can still overflow (``qd = 1e200``
    squares to inf), and a backend must then refuse rather than return NaN. The fast test is one
    sum (a sum of finite values is finite or overflows to inf; a NaN or inf entry makes it
    non-finite); only when it fails are the entries themselves tested.

    >>> finite_result("gravity", np.array([1.0, 2.0]))
    array([1., 2.])
    >>> finite_result("bias_torques", np.array([1.0, np.nan]))
    Traceback (most recent call last):
    ...
    puma_pin.dynamics.interface.NonFiniteResult: bias_torques is not finite ...
    """
    total = sum(x.ravel().tolist()) if x.size <= 64 else float(x.sum())
    if not math.isfinite(total):
        bad = ~np.isfinite(x)
        if bad.any():
            where = np.argwhere(bad)[0].tolist()
            raise NonFiniteResult(
                f"{name} is not finite for this input (entry {where} is {x[tuple(where)]}; an "
                "overflow: is a velocity, acceleration or parameter absurdly large?)"
            )
    return x


_QQT = ("q", "qd", "tau")


class CheckedDynamics:
    """The public, validated front of a kernel: every :class:`Dynamics` method, checked once.

    Inputs are validated (:mod:`puma_pin._checks`) and every result is checked finite
    (:func:`finite_result`): a method returns a finite array or raises a named error.

    Subclasses set ``name``, ``n`` and ``unchecked`` (a :class:`Kernel`) in ``__init__``.
    """

    name: str
    n: int
    unchecked: Kernel

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}, {self.n} joints>"

    # -- single states ---------------------------------------------------------------------
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """tau : (n,) N m, the joint torque producing ``qdd`` at ``(q, qd)``.

        Parameters
        ----------
        q, qd, qdd : (n,) float, rad, rad/s, rad/s^2
        """
        tau = self.unchecked.inverse_dynamics(*check_state(self.n, q, qd, qdd))
        return finite_result("inverse_dynamics", tau)

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M : (n, n) kg m^2, symmetric positive definite, motor inertias included."""
        return finite_result(
            "mass_matrix", self.unchecked.mass_matrix(check_vector("q", q, self.n))
        )

    def bias_torques(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """h : (n,) N m = Coriolis + centrifugal + gravity + friction = ``tau(q, qd, 0)``."""
        n = self.n
        h = self.unchecked.bias_torques(check_vector("q", q, n), check_vector("qd", qd, n))
        return finite_result("bias_torques", h)

    def gravity(self, q: ArrayLike) -> FloatArray:
        """g : (n,) N m, the torque that holds the arm still at ``q``."""
        return finite_result("gravity", self.unchecked.gravity(check_vector("q", q, self.n)))

    def friction(self, qd: ArrayLike) -> FloatArray:
        """tau_f : (n,) N m = ``viscous * qd + coulomb * sign(qd)`` (eq. 4.26; asymmetric:
        ``coulomb_pos`` for ``qd > 0``, ``-coulomb_neg`` for ``qd < 0``)."""
        return finite_result("friction", self.unchecked.friction(check_vector("qd", qd, self.n)))

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd : (n,) rad/s^2 solving ``M qdd = tau - h``.

        Raises
        ------
        NonFiniteResult
            If the result is not finite (an absurd state).
        """
        qdd = self.unchecked.forward_dynamics(*check_state(self.n, q, qd, tau, _QQT))
        return finite_result("forward_dynamics", qdd)

    # -- batches -----------------------------------------------------------------------------
    def _rows(self, **arrays: ArrayLike) -> list[FloatArray]:
        out: list[FloatArray] = []
        for name, x in arrays.items():
            out.append(check_batch(name, x, self.n, out[0].shape[0] if out else None))
        return out

    def inverse_dynamics_batch(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """tau : (N, n) for (N, n) ``q, qd, qdd``; row k equals ``inverse_dynamics`` of row k."""
        tau = self.unchecked.inverse_dynamics_batch(*self._rows(q=q, qd=qd, qdd=qdd))
        return finite_result("inverse_dynamics_batch", tau)

    def mass_matrix_batch(self, q: ArrayLike) -> FloatArray:
        """M : (N, n, n) for (N, n) ``q``."""
        return finite_result(
            "mass_matrix_batch", self.unchecked.mass_matrix_batch(*self._rows(q=q))
        )

    def bias_torques_batch(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """h : (N, n) for (N, n) ``q, qd``."""
        h = self.unchecked.bias_torques_batch(*self._rows(q=q, qd=qd))
        return finite_result("bias_torques_batch", h)

    def gravity_batch(self, q: ArrayLike) -> FloatArray:
        """g : (N, n) for (N, n) ``q``."""
        return finite_result("gravity_batch", self.unchecked.gravity_batch(*self._rows(q=q)))

    def forward_dynamics_batch(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd : (N, n) for (N, n) ``q, qd, tau``."""
        qdd = self.unchecked.forward_dynamics_batch(*self._rows(q=q, qd=qd, tau=tau))
        return finite_result("forward_dynamics_batch", qdd)


# --------------------------------------------------------------------------------------------
# What follows from the interface
# --------------------------------------------------------------------------------------------
def mass_matrix_from_inverse(dyn: Dynamics, q: ArrayLike) -> FloatArray:
    """M built column by column from ``inverse_dynamics(q, 0, e_j) - g(q)``.

    A slow, backend-independent check (Walker & Orin 1982, method 1, in terms of the interface).
    """
    g = dyn.gravity(q)
    zero = np.zeros(dyn.n)
    cols = [dyn.inverse_dynamics(q, zero, e) - g for e in np.eye(dyn.n)]
    return np.column_stack(cols)


def kinetic_energy(dyn: Dynamics, q: ArrayLike, qd: ArrayLike) -> float:
    """``0.5 qd^T M(q) qd``, J (motor inertias included).

    Parameters
    ----------
    dyn : Dynamics
        Any backend.
    q : (n,) float, rad
        Joint angles.
    qd : (n,) float, rad/s
        Joint rates.

    Returns
    -------
    float, J
        The arm's kinetic energy, >= 0.
    """
    v = check_vector("qd", qd, dyn.n)
    energy = 0.5 * float(v @ dyn.mass_matrix(q) @ v)
    if not math.isfinite(energy):
        raise NonFiniteResult(f"kinetic_energy is not finite for this input ({energy})")
    return energy


def coupling_coefficients(m: FloatArray) -> FloatArray:
    """Tourassis & Neuman's coupling coefficients ``k_ij = |D_ij| / sqrt(D_ii D_jj)``.

    Parameters
    ----------
    m : (n, n) float
        A symmetric positive definite mass matrix.

    Returns
    -------
    (n, n) float ndarray
        In [0, 1], ones on the diagonal.

    References
    ----------
    V. D. Tourassis, C. P. Neuman, "Properties and structure of dynamic robot models for
    control engineering applications", Mechanism and Machine Theory 20(1), 1985.

    Examples
    --------
    >>> float(coupling_coefficients(np.array([[4.0, 1.0], [1.0, 1.0]]))[0, 1])
    0.5
    """
    arr = _as_real("m", m, "(n, n)")
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or arr.shape[0] == 0:
        raise ValueError(f"m must be a square matrix, shape (n, n), got {arr.shape}")
    arr = check_batch("m", arr, arr.shape[0])
    d = np.sqrt(np.diag(arr))
    if not np.all(d > 0.0):
        raise ValueError(f"m must have a positive diagonal, got {np.diag(arr).tolist()}")
    return finite_result("coupling_coefficients", np.abs(arr) / np.outer(d, d))
