"""The plant between two controller updates: ``count`` steps of an integrator at a held torque.

:func:`holder` gives the engine, for a plant and an integrator, the function

    hold(q, qd, tau, count) -> (Q, QD, QDD, q, qd, done, error)

that integrates every arm ``count`` steps (each arm its own torque row), recording the state and
the acceleration at the start of each step: ``Q[:, j]``, ``QD[:, j]`` the state at step j,
``QDD[:, j]`` its acceleration. ``done < count`` says step ``done`` failed (a mass matrix not
positive definite, a non-finite result: ``error``); ``q``, ``qd`` are then the state it failed
at, else the state after the last step.

Two implementations compute the same numbers, bit for bit:

* in Python, on any plant: the integrator of :data:`~.integrators.INTEGRATORS` called with the
  plant's forward dynamics over rows, step after step;
* compiled, on explicit-model plants with the compiled kernels (the ``fast`` extra): the same
  integrator's source, with its calls of ``f`` pointed at the compiled model's forward dynamics,
  compiled by numba and run over all the period's steps and arms in one call. The integrator is
  not written twice: its Python source is transformed (:func:`compiled_source`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import os
import textwrap
from collections.abc import Callable
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..dynamics import compiled as _compiled
from ..dynamics.arms import Arms
from ..dynamics.explicit import CompiledExplicitKernel, compiled_functions
from ..dynamics.interface import DynamicsError
from ..dynamics.lanes import LaneKernel
from .integrators import INTEGRATORS

__all__ = ["Hold", "compiled_source", "holder"]

Hold = Callable[[FloatArray, FloatArray, FloatArray, int], tuple[Any, ...]]

_FAILURES = (DynamicsError, np.linalg.LinAlgError, FloatingPointError, ValueError)


def _python_hold(step: Any, f: Any, dt: float) -> Hold:
    def hold(q: FloatArray, qd: FloatArray, tau: FloatArray, count: int) -> tuple[Any, ...]:
        shape = (q.shape[0], count, q.shape[1])
        rec_q, rec_qd, rec_qdd = np.empty(shape), np.empty(shape), np.empty(shape)
        for j in range(count):
            rec_q[:, j], rec_qd[:, j] = q, qd
            try:
                q, qd, qdd = step(f, q, qd, tau, dt)
            except _FAILURES as exc:
                return rec_q, rec_qd, rec_qdd, q, qd, j, exc
            rec_qdd[:, j] = qdd
        return rec_q, rec_qd, rec_qdd, q, qd, count, None

    return hold


def _python_hold_one(step: Any, f: Any, dt: float) -> Hold:
    """:func:`_python_hold` for one arm on its kernel's one-state call (the same numbers, without
    the rows' indexing at every step)."""

    def hold(q: FloatArray, qd: FloatArray, tau: FloatArray, count: int) -> tuple[Any, ...]:
        shape = (1, count, q.shape[1])
        rec_q, rec_qd, rec_qdd = np.empty(shape), np.empty(shape), np.empty(shape)
        x, v, u = q[0], qd[0], tau[0]
        out_q, out_qd, out_qdd = rec_q[0], rec_qd[0], rec_qdd[0]
        for j in range(count):
            out_q[j], out_qd[j] = x, v
            try:
                x, v, a = step(f, x, v, u, dt)
            except _FAILURES as exc:
                return rec_q, rec_qd, rec_qdd, x[None], v[None], j, exc
            out_qdd[j] = a
        return rec_q, rec_qd, rec_qdd, x[None], v[None], count, None

    return hold


class _Rename(ast.NodeTransformer):
    """``f(x, y, tau)`` -> ``accel(x, y, tau, k, v, c, friction)``; ``f`` leaves the signature."""

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.func, ast.Name) and node.func.id == "f":
            extra = [ast.Name(id=x, ctx=ast.Load()) for x in ("k", "v", "c", "friction")]
            return ast.Call(func=ast.Name(id="accel", ctx=ast.Load()), args=[*node.args, *extra],
                            keywords=[])  # fmt: skip
        return node


def compiled_source(name: str) -> str:
    """The integrator ``name``'s own source as a numba-compilable function ``step(q, qd, tau,
    dt, k, v, c, friction)``: annotations and docstring dropped, ``f(...)`` calls pointed at the
    compiled forward dynamics (``accel``). Nothing else of it changes."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(INTEGRATORS[name])))
    fn = tree.body[0]
    assert isinstance(fn, ast.FunctionDef)
    fn.name = "step"
    fn.returns = None
    fn.decorator_list = []
    names = [a.arg for a in fn.args.args if a.arg != "f"] + ["k", "v", "c", "friction"]
    fn.args = ast.arguments(posonlyargs=[], args=[ast.arg(arg=a) for a in names], kwonlyargs=[],
                            kw_defaults=[], defaults=[])  # fmt: skip
    body = fn.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]  # the docstring
    fn.body = body
    tree = _Rename().visit(tree)
    ast.fix_missing_locations(tree)
    return ast.unparse(tree) + "\n"


_DRIVER = '''
@njit(cache=True)
def accel(q, qd, tau, k, v, c, friction):
    out = np.empty(6)
    if not forward_into(q, qd, tau, k, v, c, friction, np.empty(28), np.empty(6),
                        np.empty((6, 6)), np.zeros(6), out):
        raise ValueError("mass matrix is not positive definite")
    return out


@njit(cache=True)
def hold(q, qd, tau, dt, count, table, v, c, friction):
    """Every arm count steps, time outermost (a failing step leaves every arm at it)."""
    n = q.shape[0]
    rec_q, rec_qd = np.empty((n, count, 6)), np.empty((n, count, 6))
    rec_qdd = np.empty((n, count, 6))
    q, qd = q.copy(), qd.copy()
    nq, nqd = np.empty((n, 6)), np.empty((n, 6))
    for j in range(count):
        for r in range(n):
            rec_q[r, j] = q[r]
            rec_qd[r, j] = qd[r]
        for r in range(n):
            rk = r if table.shape[0] > 1 else 0
            rf = r if v.shape[0] > 1 else 0
            try:
                a, b, acc = step(q[r], qd[r], tau[r], dt, table[rk], v[rf], c[rf], friction)
            except Exception:
                return rec_q, rec_qd, rec_qdd, q, qd, j
            nq[r], nqd[r], rec_qdd[r, j] = a, b, acc
        q[:], qd[:] = nq, nqd
    return rec_q, rec_qd, rec_qdd, q, qd, count
'''


@functools.cache
def _compiled_hold(integrator: str) -> Any:
    """The compiled module of ``integrator``'s hold (cached on disk by its source)."""
    import importlib.util
    import sys

    from numba import njit

    kernel = compiled_functions()
    source = "\n".join(
        ["import numpy as np", "from numba import njit", "", "@njit(cache=True)",
         compiled_source(integrator), _DRIVER]
    )  # fmt: skip
    key = hashlib.sha256((source + kernel.__name__).encode()).hexdigest()[:16]
    path = _compiled._cache_dir() / f"hold_{integrator}_{key}.py"
    if not path.exists() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source, encoding="utf-8")
        os.replace(tmp, path)
    name = f"puma_pin_hold_{integrator}_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    module.__dict__["forward_into"] = kernel.forward_into
    module.__dict__["njit"] = njit
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def holder(plant: Arms, integrator: str, dt: float) -> Hold:
    """The hold of ``plant`` (compiled where its kernels are the compiled explicit model's)."""
    kernel = plant._merged if plant._merged is not None else plant.kernels[0]
    fast = (
        isinstance(kernel, CompiledExplicitKernel)
        and not isinstance(kernel, LaneKernel)  # lanes: the Python hold on their rows is faster
        and (plant._merged is not None or plant.arms == 1)
        and _compiled.enabled()
    )
    if not fast:
        if plant.arms == 1:
            return _python_hold_one(INTEGRATORS[integrator], kernel.forward_dynamics, dt)
        return _python_hold(INTEGRATORS[integrator], plant.forward_dynamics, dt)
    assert isinstance(kernel, CompiledExplicitKernel)
    module = _compiled_hold(integrator)
    table, v, c, friction = kernel._table, kernel._v2, kernel._c2, kernel.has_friction
    python = _python_hold(INTEGRATORS[integrator], plant.forward_dynamics, dt)

    def hold(q: FloatArray, qd: FloatArray, tau: FloatArray, count: int) -> tuple[Any, ...]:
        out = module.hold(q, qd, np.ascontiguousarray(tau), dt, count, table, v, c, friction)
        if out[5] < count:  # a step failed: the Python hold names the error, from the same state
            return python(q, qd, tau, count)
        return (*out, None)

    return hold
