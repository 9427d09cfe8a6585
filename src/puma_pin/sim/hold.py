"""The plant between two controller updates: ``count`` steps of an integrator at a held torque.

:func:`holder` gives the engine, for a plant, an integrator and the steps of one update, a
:class:`Hold`: the call

    hold(q, qd, tau, count, rec=None, at=0) -> (done, error)

integrates every arm ``count`` steps (each arm its own torque row), recording in ``rec`` (4, N,
S, n; default the hold's own buffer) from column ``at`` on the state, the acceleration at the
start of each step and the torque (``rec[0][:, at + j]``, ``rec[1][:, at + j]`` the state at
step j, ``rec[2][:, at + j]`` its acceleration, ``rec[3][:, at + j]`` the torque held), and the
state after the last step in ``hold.end`` (``q``, ``qd``): the engine passes its time series as
``rec``, so the steps are written where they belong, once. ``done < count`` says step ``done``
failed (a mass matrix not positive definite, a non-finite result: ``error``); ``hold.end`` is
then the state it failed at. The buffers are reused from call to call (no arrays are made per
update: the compiled call returns one integer, not five arrays to box).

Three implementations compute the same numbers, bit for bit:

* in Python, on any plant: the integrator of :data:`~.integrators.INTEGRATORS` called with the
  plant's forward dynamics over rows, step after step;
* compiled, on explicit-model plants with the compiled kernels (the ``fast`` extra): the same
  integrator's source, with its calls of ``f`` pointed at the compiled model's forward dynamics,
  compiled by numba and run over all the period's steps and arms in one call, arm after arm;
* compiled in lanes, on explicit-model plants in SIMD lanes (:mod:`~puma_pin.dynamics.lanes`,
  from :data:`~puma_pin.dynamics.arms.LANES_FROM` arms): the same source with ``f`` pointed at
  the lanes' forward dynamics, run on the state as ``(6, N)`` lane arrays (the integrator's
  array operations are numba's array expressions, the same operations element by element as
  NumPy's), all the period's steps in one call; the rows are transposed in once and out once.

The integrator is not written twice: its Python source is transformed
(:func:`compiled_source`).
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
from ..control.computed_torque import ComputedTorque, pd_command
from ..dynamics import compiled as _compiled
from ..dynamics.arms import Arms
from ..dynamics.explicit import CompiledExplicitKernel, compiled_functions
from ..dynamics.interface import DynamicsError
from ..dynamics.lanes import LaneKernel, lane_functions
from .integrators import INTEGRATORS

__all__ = ["Hold", "compiled_source", "holder", "whole_run"]

_FAILURES = (DynamicsError, np.linalg.LinAlgError, FloatingPointError, ValueError)


class Hold:
    """The plant's steps at a held torque, into reused buffers (the module's docstring).

    ``rec`` (4, N, m, n): the state, acceleration and torque at the start of each step; ``end``
    (2, N, n): the state after the last step (or where one failed). ``m`` is the most steps one
    call takes.
    """

    def __init__(self, arms: int, m: int, n: int, run: Callable[..., Any]) -> None:
        # laid out time first, as the engine's time series: a step's rows of every arm side by
        # side (and the engine's reductions over time run along rows of arms and joints)
        self.rec = np.empty((4, m, arms, n)).transpose(0, 2, 1, 3)
        self.end = np.empty((2, arms, n))
        self._run = run

    def __call__(
        self,
        q: FloatArray,
        qd: FloatArray,
        tau: FloatArray,
        count: int,
        rec: FloatArray | None = None,
        at: int = 0,
    ) -> tuple[int, Exception | None]:
        rec = self.rec if rec is None else rec
        out: tuple[int, Exception | None] = self._run(q, qd, tau, count, rec, at, self.end)
        return out


def _python_hold(step: Any, f: Any, dt: float) -> Callable[..., Any]:
    def hold(
        q: FloatArray, qd: FloatArray, tau: FloatArray, count: int, rec: Any, at: int, end: Any
    ) -> tuple[int, Exception | None]:
        for j in range(count):
            rec[0, :, at + j], rec[1, :, at + j], rec[3, :, at + j] = q, qd, tau
            try:
                q, qd, qdd = step(f, q, qd, tau, dt)
            except _FAILURES as exc:
                end[0], end[1] = q, qd
                return j, exc
            rec[2, :, at + j] = qdd
        end[0], end[1] = q, qd
        return count, None

    return hold


def _python_hold_one(step: Any, f: Any, dt: float) -> Callable[..., Any]:
    """:func:`_python_hold` for one arm on its kernel's one-state call (the same numbers, without
    the rows' indexing at every step)."""

    def hold(
        q: FloatArray, qd: FloatArray, tau: FloatArray, count: int, rec: Any, at: int, end: Any
    ) -> tuple[int, Exception | None]:
        x, v, u = q[0], qd[0], tau[0]
        out_q, out_qd, out_qdd = rec[0, 0, at:], rec[1, 0, at:], rec[2, 0, at:]
        rec[3, 0, at : at + count] = u
        for j in range(count):
            out_q[j], out_qd[j] = x, v
            try:
                x, v, a = step(f, x, v, u, dt)
            except _FAILURES as exc:
                end[0, 0], end[1, 0] = x, v
                return j, exc
            out_qdd[j] = a
        end[0, 0], end[1, 0] = x, v
        return count, None

    return hold


_MODEL = ("k", "v", "c", "friction")
"""The compiled forward dynamics' model arguments (constants, viscous, Coulomb, the flag)."""

_LANE_MODEL = ("k", "v", "c", "cn", "friction")
"""The lanes' (:meth:`~puma_pin.dynamics.lanes.LaneKernel._lanes`: the Coulomb levels for
``qd < 0`` apart)."""


class _Rename(ast.NodeTransformer):
    """``f(x, y, tau)`` -> ``accel(x, y, tau, *model)``; ``f`` leaves the signature."""

    def __init__(self, model: tuple[str, ...]) -> None:
        self.model = model

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.func, ast.Name) and node.func.id == "f":
            extra = [ast.Name(id=x, ctx=ast.Load()) for x in self.model]
            return ast.Call(func=ast.Name(id="accel", ctx=ast.Load()), args=[*node.args, *extra],
                            keywords=[])  # fmt: skip
        return node


def _plain(fn: Any, name: str, drop: tuple[str, ...] = ()) -> ast.Module:
    """``fn``'s own source as a module of one function ``name``: annotations, decorators and
    docstring dropped, and the arguments ``drop``. Nothing else of it changes."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    f = tree.body[0]
    assert isinstance(f, ast.FunctionDef)
    f.name, f.returns, f.decorator_list = name, None, []
    names = [a.arg for a in f.args.args if a.arg not in drop]
    f.args = ast.arguments(posonlyargs=[], args=[ast.arg(arg=a) for a in names], kwonlyargs=[],
                           kw_defaults=[], defaults=[])  # fmt: skip
    body = f.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        f.body = body[1:]  # the docstring
    return tree


def compiled_source(name: str, model: tuple[str, ...] = _MODEL) -> str:
    """The integrator ``name``'s own source as a numba-compilable function ``step(q, qd, tau,
    dt, *model)`` (default ``k, v, c, friction``): annotations and docstring dropped, ``f(...)``
    calls pointed at the compiled forward dynamics (``accel(..., *model)``). Nothing else of it
    changes: on the lanes' ``(6, N)`` arrays its operations are numba's array expressions, the
    same operations element by element as NumPy's."""
    tree = _plain(INTEGRATORS[name], "step", ("f",))
    fn = tree.body[0]
    assert isinstance(fn, ast.FunctionDef)
    fn.args.args += [ast.arg(arg=a) for a in model]
    tree = _Rename(model).visit(tree)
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
def hold(q, qd, tau, dt, count, plant, friction, rec, at, end):
    """Every arm count steps, time outermost (a failing step leaves every arm at it); plant
    rows: the 33 constants, 6 viscous, then the Coulomb levels."""
    n = q.shape[0]
    end[0], end[1] = q, qd
    nq, nqd = np.empty((n, 6)), np.empty((n, 6))
    for j in range(count):
        for r in range(n):
            rec[0, r, at + j] = end[0, r]
            rec[1, r, at + j] = end[1, r]
            rec[3, r, at + j] = tau[r]
        for r in range(n):
            p = plant[r if plant.shape[0] > 1 else 0]
            try:
                a, b, acc = step(end[0, r], end[1, r], tau[r], dt, p[:33], p[33:39], p[39:],
                                 friction)
            except Exception:
                return j
            nq[r], nqd[r], rec[2, r, at + j] = a, b, acc
        end[0], end[1] = nq, nqd
    return count


@njit(cache=True)
def run_one(q, qd, q_d, qd_d, qdd_d, kp, kv, model, model_friction, plant, plant_friction, dt,
            m, bound2, out):
    """One arm under computed torque (5.7, the full model) over the whole grid, as the engine
    runs it: the law every m steps, the plant between; False where an arm would stop."""
    steps = q_d.shape[0] - 1
    tau = np.zeros(6)
    for k0 in range(0, steps, m):
        qdd = command(kp, kv, q, qd, (q_d[k0], qd_d[k0], qdd_d[k0]))
        tau = inverse_one(q, qd, qdd, model[:33], model[33:39], model[39:], model_friction,
                          True)
        for k in range(k0, min(k0 + m, steps)):
            out[0, k] = q
            out[1, k] = qd
            out[3, k] = tau
            try:
                q, qd, acc = step(q, qd, tau, dt, plant[:33], plant[33:39], plant[39:],
                                  plant_friction)
            except Exception:
                return False
            out[2, k] = acc
        if not (np.sum(q * q) < bound2 and np.sum(qd * qd) < bound2):
            return False
    out[0, steps] = q
    out[1, steps] = qd
    out[3, steps] = tau
    return True
'''


_LANE_DRIVER = '''
@njit(cache=True)
def accel(q, qd, tau, k, v, c, cn, friction):
    """The lanes' forward dynamics of (6, N) arrays (every arm at once)."""
    out = np.empty(q.shape)
    ok = np.empty(q.shape[1], np.bool_)
    forward_lanes(q, qd, tau, k, v, c, cn, friction, out, ok)
    if not ok.all():
        raise ValueError("a mass matrix is not positive definite")
    return out


@njit(cache=True)
def hold(q, qd, tau, dt, count, k, v, c, cn, friction, rec, at, end):
    """Every arm count steps in lanes: (N, 6) rows in, the state kept as (6, N) lanes, each
    step's record written to rec's rows; a failing step leaves every arm at it."""
    n = q.shape[0]
    x, y, u = lanes_of(q), lanes_of(qd), lanes_of(tau)
    for j in range(count):
        for r in range(n):
            for s in range(6):
                rec[0, r, at + j, s] = x[s, r]
                rec[1, r, at + j, s] = y[s, r]
                rec[3, r, at + j, s] = u[s, r]
        try:
            a, b, acc = step(x, y, u, dt, k, v, c, cn, friction)
        except Exception:
            end[0], end[1] = rows_of(x), rows_of(y)
            return j
        for r in range(n):
            for s in range(6):
                rec[2, r, at + j, s] = acc[s, r]
        x, y = a, b
    end[0], end[1] = rows_of(x), rows_of(y)
    return count
'''


def _generated(prefix: str, source: str, injected: dict[str, Any]) -> Any:
    """The generated module ``source`` (its globals ``injected``), written to the cache
    directory under a name hashing it and the injected modules' names (numba's on-disk cache
    stays valid exactly as long as both do)."""
    import importlib.util
    import sys

    from numba import njit

    names = "".join(sorted(getattr(v, "__module__", "") or "" for v in injected.values()))
    key = hashlib.sha256((source + names).encode()).hexdigest()[:16]
    path = _compiled._cache_dir() / f"{prefix}_{key}.py"
    if not path.exists() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source, encoding="utf-8")
        os.replace(tmp, path)
    name = f"puma_pin_{prefix}_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(injected, njit=njit)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@functools.cache
def _compiled_hold(integrator: str) -> Any:
    """The compiled module of ``integrator``'s hold (cached on disk by its source)."""
    kernel = compiled_functions()
    law = ast.unparse(_plain(pd_command, "command")) + "\n"
    source = "\n".join(
        ["import numpy as np", "from numba import njit", "", "@njit(cache=True)",
         compiled_source(integrator), "", "@njit(cache=True)", law, _DRIVER]
    )  # fmt: skip
    injected = {"forward_into": kernel.forward_into, "inverse_one": kernel.inverse_one}
    return _generated(f"hold_{integrator}", source, injected)


@functools.cache
def _lane_hold(integrator: str, exact: bool) -> Any:
    """The compiled module of ``integrator``'s hold in lanes (exact or fast lanes)."""
    fl = lane_functions(exact)
    source = "\n".join(
        ["import numpy as np", "from numba import njit", "", "@njit(cache=True)",
         compiled_source(integrator, _LANE_MODEL), _LANE_DRIVER]
    )  # fmt: skip
    injected = {"forward_lanes": fl.forward_lanes, "lanes_of": fl.lanes_of, "rows_of": fl.rows_of}
    return _generated(f"lane_hold_{integrator}_{'exact' if exact else 'fast'}", source, injected)


def holder(plant: Arms, integrator: str, dt: float, m: int) -> Hold:
    """The hold of ``plant`` for up to ``m`` steps a call (compiled where its kernels are the
    compiled explicit model's)."""
    kernel = plant._merged if plant._merged is not None else plant.kernels[0]
    step = INTEGRATORS[integrator]
    if isinstance(kernel, LaneKernel) and plant._merged is not None and _compiled.enabled():
        return _lane_holder(plant, kernel, step, integrator, dt, m)
    fast = (
        isinstance(kernel, CompiledExplicitKernel)
        and (plant._merged is not None or plant.arms == 1)
        and _compiled.enabled()
    )
    if not fast:
        if plant.arms == 1:
            return Hold(1, m, plant.n, _python_hold_one(step, kernel.forward_dynamics, dt))
        return Hold(plant.arms, m, plant.n, _python_hold(step, plant.forward_dynamics, dt))
    assert isinstance(kernel, CompiledExplicitKernel)
    module = _compiled_hold(integrator)
    packed, friction = _packed(kernel), kernel.has_friction

    def steps(q: Any, qd: Any, tau: Any, count: int, rec: Any, at: int, end: Any) -> int:
        tau = np.ascontiguousarray(tau)
        done: int = module.hold(q, qd, tau, dt, count, packed, friction, rec, at, end)
        return done

    return Hold(
        plant.arms, m, plant.n, _or_python(steps, _python_hold(step, plant.forward_dynamics, dt))
    )


def _lane_holder(plant: Arms, kernel: LaneKernel, step: Any, integrator: str, dt: float,
                 m: int) -> Hold:  # fmt: skip
    """The hold of a plant in lanes: the integrator's step over the lanes' ``(6, N)`` arrays,
    compiled, all the period's steps in one call (the same numbers as the Python hold on the
    lanes' rows, bit for bit)."""
    module = _lane_hold(integrator, not kernel.fast)

    def steps(q: Any, qd: Any, tau: Any, count: int, rec: Any, at: int, end: Any) -> int:
        done: int = module.hold(q, qd, tau, dt, count, *kernel._lanes(), rec, at, end)
        return done

    return Hold(
        plant.arms, m, plant.n, _or_python(steps, _python_hold(step, plant.forward_dynamics, dt))
    )


def _or_python(steps: Callable[..., int], python: Callable[..., Any]) -> Callable[..., Any]:
    """A compiled hold's ``steps`` (it returns the steps done) as a hold's run: where a step
    failed, the Python hold runs the period again from the same state and names the error."""

    def run(
        q: FloatArray, qd: FloatArray, tau: FloatArray, count: int, rec: Any, at: int, end: Any
    ) -> tuple[int, Exception | None]:
        done = steps(q, qd, tau, count, rec, at, end)
        if done < count:
            out: tuple[int, Exception | None] = python(q, qd, tau, count, rec, at, end)
            return out
        return done, None

    run.__qualname__ = steps.__qualname__  # named after the hold it runs (``_lane_holder...``)
    return run


def _packed(kernel: CompiledExplicitKernel) -> FloatArray:
    """A compiled explicit kernel's rows as the compiled calls take them: the 33 constants, 6
    viscous, then the Coulomb levels."""
    parts = (kernel._table, kernel._v2, kernel._c2)
    rows = max(len(x) for x in parts)
    wide = np.hstack([np.broadcast_to(x, (rows, x.shape[1])) for x in parts])
    return np.ascontiguousarray(wide)


Run = Callable[[FloatArray, FloatArray, Any, float, int, float, FloatArray], bool]


def whole_run(plant: Arms, controller: Any, integrator: str) -> Run | None:
    """One compiled call for a whole one-arm run, where the law compiles: computed torque
    (5.7, :func:`~puma_pin.control.computed_torque.pd_command`, the full model) on a compiled
    explicit model, on a compiled explicit plant; else ``None``. The call
    ``run(q, qd, reference, dt, m, bound2, out)`` writes the time series ``out`` (4, S+1, n) as
    the engine would and says whether the arm ran to the end (else the engine runs it, to stop
    it where and as it does)."""
    if not (
        plant.arms == 1
        and type(controller) is ComputedTorque
        and controller.command == "pd"
        and controller._full
    ):
        return None
    model, arm = controller._kernel.kernels[0], plant.kernels[0]
    if not (
        isinstance(model, CompiledExplicitKernel)
        and isinstance(arm, CompiledExplicitKernel)
        and _compiled.enabled()
    ):
        return None
    fn = _compiled_hold(integrator).run_one
    kp, kv = controller._kp[0], controller._kv[0]
    law, plant_row = _packed(model)[0], _packed(arm)[0]
    law_friction, plant_friction = model.has_friction, arm.has_friction

    def run(
        q: FloatArray, qd: FloatArray, ref: Any, dt: float, m: int, bound2: float, out: FloatArray
    ) -> bool:
        ok: bool = fn(q, qd, *ref, kp, kv, law, law_friction, plant_row, plant_friction, dt, m,
                      bound2, out)  # fmt: skip
        return ok

    return run
