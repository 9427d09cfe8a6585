"""N arms, each with its own parameters: the kernel calls of the closed-loop engine.

:class:`Arms` holds one unchecked kernel per arm (or, for the explicit model, one kernel of N
arms with per-arm constants) and evaluates every :class:`~.interface.Kernel` method on ``(N, n)``
rows, row i with arm i's parameters. Parameters can be set in place
(:meth:`Arms.set_parameters`, an adaptive law's estimates): nothing is rebuilt or validated per
update. One arm is the case ``N = 1``, evaluated with the kernel's single-state methods (the
fastest path for one arm, and the same numbers).

================================== ==========================================================
kernels                            evaluation
================================== ==========================================================
all explicit, compiled, N >= 2     one explicit kernel of N arms in SIMD lanes
                                   (:data:`LANES_FROM`, :mod:`.lanes`); with the lanes off
                                   (``PUMA_PIN_LANES=0``), numba's compiled rows
all explicit, NumPy, N >= 24       the same on NumPy: array code over the arms
                                   (:data:`MERGE_FROM`)
anything else                      a loop over the arms' kernels
================================== ==========================================================

Either way row i is computed from arm i alone, and the same numbers as the arm's own
one-state call (bit for bit: the explicit batch evaluates the same contractions and solves
each row with the same Cholesky solve; the lanes perform the same operations in the same
order), so a run does not depend on which arms share its batch.

:func:`arms_of` takes the kernels as given (sharing them: fine for a plant or a model whose
parameters never change); :meth:`Arms.fork` makes private copies first (an adaptive law's).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .._checks import FloatArray
from .explicit import CompiledExplicitKernel, ExplicitKernel
from .interface import SingularMassMatrix, solve_spd_rows

Index = Sequence[int] | np.ndarray[Any, Any]
"""Arm or parameter indices: a sequence of ints or an integer array."""

__all__ = ["LANES_FROM", "MERGE_FROM", "Arms", "arms_of", "solve_spd_rows"]

MERGE_FROM = 24
"""From this many explicit-model arms on, NumPy evaluates them as one kernel of N arms (array
code over the arms); below it, arm by arm. Each NumPy operation costs about a microsecond
whatever its length, so the batch pays only for enough arms: measured here (forward dynamics,
2 cores under load, one run), a batch of 32 arms cost 0.64 of 32 single calls, one of 16 arms
1.25, one of 128 arms 0.16. Compiled kernels have no such cost: two arms already merge."""


LANES_FROM = 2
"""From this many compiled explicit-model arms on, they run in SIMD lanes (the exact
:class:`~.lanes.LaneKernel`: the same numbers, bit for bit), where numba is installed and
``PUMA_PIN_LANES`` is not ``0``; the hold then steps them in lanes too (the integrator's step
over the lanes' arrays, compiled: :mod:`puma_pin.sim.hold`). Measured (hold of 5 steps per
call, N arms of AKB86, best of 11 interleaved rounds, load 4.7, us per arm-step, compiled per-arm
hold / lane hold): at 2 arms euler 2.18 / 1.46 (1.5x), rk4 6.30 / 3.91 (1.6x); at 8 arms 2.3x;
at 32 arms 4.7x and 3.7x. (The Python integrator on the lanes' rows, before the compiled lane
hold, broke even only at 16 arms.)"""


def _in_lanes(kernel: CompiledExplicitKernel) -> ExplicitKernel:
    """``kernel`` on the lanes if they are enabled (exact, or fast if asked), else itself."""
    from . import lanes

    return lanes.LaneKernel.of(kernel, lanes.fast()) if lanes.enabled() else kernel


def _explicit_arms(kernels: Sequence[ExplicitKernel], tables: list[FloatArray]) -> ExplicitKernel:
    """One explicit kernel of N arms from N single-arm explicit kernels (their ``tables``)."""
    table = np.vstack(tables)
    arms = len(kernels)
    k0 = kernels[0]
    out: ExplicitKernel = copy_kernel(k0)
    out.arms = arms
    out._load(table)
    return out


def copy_kernel(k: Any) -> Any:
    """A shallow copy of a kernel (its parameters are then replaced by ``_load``)."""
    out = object.__new__(type(k))
    out.__dict__.update(k.__dict__)
    return out


def _one(fn: Any) -> Any:
    """A kernel's one-state call ``fn(q, qd, x)`` over rows of one arm."""

    def call(q: FloatArray, qd: FloatArray, x: FloatArray) -> FloatArray:
        out: FloatArray = fn(q[0], qd[0], x[0])[None]
        return out

    return call


class Arms:
    """The dynamics of N arms, row i of every call with arm i's parameters.

    Parameters
    ----------
    kernels : sequence of Kernel
        One unchecked kernel per arm, all with the same joint count.
    merge : bool, optional
        Whether explicit-model arms are evaluated as one kernel of N arms; default by their
        number (:data:`MERGE_FROM`). Either way the numbers are the same. Arms of different
        friction kinds (symmetric and asymmetric Coulomb) are never merged.
    """

    def __init__(self, kernels: Sequence[Any], merge: bool | None = None) -> None:
        if not kernels:
            raise ValueError("kernels must hold at least one arm's kernel")
        n = {int(k.n) for k in kernels}
        if len(n) != 1:
            raise ValueError(f"every arm must have the same joint count, got {sorted(n)}")
        self.n = n.pop()
        self.arms = len(kernels)
        self.kernels = tuple(kernels)
        kinds = {type(k) for k in kernels}
        self._merged: ExplicitKernel | None = None
        kind = kinds.pop() if len(kinds) == 1 else None
        if kind is not None and issubclass(kind, ExplicitKernel):
            least = 2 if issubclass(kind, CompiledExplicitKernel) else MERGE_FROM
            wanted = self.arms >= least if merge is None else merge and self.arms > 1
            seen: dict[int, FloatArray] = {}  # a kernel shared by many arms is read once
            tables = [seen[id(k)] if id(k) in seen else seen.setdefault(id(k), k.parameter_table())
                      for k in kernels] if wanted else []  # fmt: skip
            if (
                wanted
                and len({t.shape[1] for t in tables}) == 1
                and all(k.arms is None for k in kernels)
            ):
                self._merged = _explicit_arms(kernels, tables)
                if self.arms >= LANES_FROM and isinstance(self._merged, CompiledExplicitKernel):
                    self._merged = _in_lanes(self._merged)
        if self.arms == 1:  # the simulator's and the laws' hot calls, without the dispatch
            k0 = kernels[0]
            self.forward_dynamics = _one(k0.forward_dynamics)  # type: ignore[method-assign]
            self.inverse_dynamics = _one(k0.inverse_dynamics)  # type: ignore[method-assign]

    # -- construction ----------------------------------------------------------------------------
    def fork(self) -> Arms:
        """Private copies of every arm's kernel (parameters set on them stay theirs)."""
        if self._merged is None:
            return Arms([k.fork() for k in self.kernels])
        return Arms(self._rows_as_kernels(range(self.arms), copy=copy_kernel))  # loaded: own

    def take(self, index: Index) -> Arms:
        """The arms ``index`` (kernels shared; an explicit batch's copied from its rows)."""
        if self._merged is None:
            return Arms([self.kernels[i] for i in index])
        return Arms(self._rows_as_kernels(index, copy=copy_kernel))

    def _rows_as_kernels(self, index: Index, copy: Any) -> list[Any]:
        """One-arm kernels of the merged batch's rows ``index``: ``copy`` of each arm's kernel,
        loaded with its row's parameters (the batch holds the current ones)."""
        assert self._merged is not None
        table, out = self._merged.parameter_table(), []
        for i in index:
            k = copy(self.kernels[i])
            k._load(table[i : i + 1])
            out.append(k)
        return out

    @staticmethod
    def stack(parts: Sequence[Arms]) -> Arms:
        """The arms of ``parts``, in order, as one :class:`Arms`."""
        return Arms([k for p in parts for k in p.kernels])

    # -- parameters ------------------------------------------------------------------------------
    def parameters(self) -> FloatArray:
        """(N, p): every arm's parameter vector (the backend's ``parameters()`` order)."""
        if self._merged is not None:
            return self._merged.parameter_table()
        return np.vstack([k.parameter_table() for k in self.kernels])

    def set_parameters(self, index: Index, values: FloatArray) -> None:
        """Arm i's parameters ``index`` become ``values[i]`` ((N, p)), in place."""
        if self._merged is not None:
            self._merged.set_parameters(index, values)
            return
        for k, v in zip(self.kernels, values, strict=True):
            k.set_parameters(index, v)

    # -- the kernel methods over (N, n) rows -----------------------------------------------------
    def _call(self, name: str, *x: FloatArray) -> FloatArray:
        if self.arms == 1:
            out: FloatArray = getattr(self.kernels[0], name)(*(a[0] for a in x))[None]
            return out
        if self._merged is not None:
            out = getattr(self._merged, f"{name}_batch")(*x)
            return out
        return np.array([getattr(k, name)(*row) for k, *row in zip(self.kernels, *x, strict=True)])

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        return self._call("inverse_dynamics", q, qd, qdd)

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        return self._call("mass_matrix", q)

    def gravity(self, q: FloatArray) -> FloatArray:
        return self._call("gravity", q)

    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        return self._call("bias_torques", q, qd)

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        return self._call("forward_dynamics", q, qd, tau)

    def friction(self, qd: FloatArray) -> FloatArray:
        if self.arms == 1:
            out: FloatArray = self.kernels[0].friction(qd[0])[None]
            return out
        if self._merged is not None:
            return self._merged.friction(qd)
        return np.array([k.friction(row) for k, row in zip(self.kernels, qd, strict=True)])

    def solve_mass(self, q: FloatArray, rhs: FloatArray) -> FloatArray:
        """(N, n): ``M(q_i)^-1 rhs_i`` on each arm's mass matrix, the numbers of
        ``solve_spd_rows(self.mass_matrix(q), rhs)`` (compiled explicit arms: in one call)."""
        k = self._merged if self._merged is not None else self.kernels[0]
        if isinstance(k, CompiledExplicitKernel) and (self._merged is not None or self.arms == 1):
            x, bad = k._fn.mass_solve_rows(np.ascontiguousarray(q), k._table,
                                           np.ascontiguousarray(rhs))  # fmt: skip
            if bad >= 0:
                raise SingularMassMatrix(
                    f"a mass matrix of the batch is not positive definite (row {bad})"
                    if self.arms > 1
                    else "mass matrix is not positive definite"
                )
            out: FloatArray = x
            return out
        return solve_spd_rows(self.mass_matrix(q), rhs)

    def coriolis_matrix(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """(N, n, n); the kernels must provide ``coriolis_matrix`` (Pinocchio's do)."""
        return np.array(
            [k.coriolis_matrix(a, b) for k, a, b in zip(self.kernels, q, qd, strict=True)]
        )

    def regressor_columns(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray, index: Index
    ) -> FloatArray:
        """(N, n, p): the regressor's columns ``index`` at each arm's state."""
        if self.arms == 1:
            out: FloatArray = self.kernels[0].regressor_columns(q[0], qd[0], qdd[0], index)[None]
            return out
        if self._merged is not None:
            return self._merged.regressor_columns_batch(q, qd, qdd, index)
        return np.array(
            [
                k.regressor_columns(a, b, c, index)
                for k, a, b, c in zip(self.kernels, q, qd, qdd, strict=True)
            ]
        )


def arms_of(models: Sequence[Any]) -> Arms:
    """:class:`Arms` of the ``unchecked`` kernels of checked backends (shared, not copied)."""
    return Arms([m.unchecked for m in models])
