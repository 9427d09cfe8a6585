"""Many arms in lockstep: :func:`simulate_batch`, the many-arm front of the closed-loop engine.

N arms follow one path, each with its own plant (any backend: explicit-model arms share one
kernel of N arms), its own controller (any controller of the registry, or a
:class:`BatchControl` of computed torque or Craig's adaptive law on explicit models) and its own
state. It is :mod:`.engine`'s loop, the same as :func:`~.simulate.simulate` runs for one arm, so
each arm equals its own one-arm run (tests: 1e-12): the same integrator, the same zero-order
hold, the same order of the update.

========== ==================================================================================
method     how
========== ==================================================================================
compiled   explicit-model arms on numba's compiled kernels (the ``fast`` extra)
numpy      explicit-model arms on NumPy's
loop       each arm alone through the engine (the reference the lockstep equals)
auto       compiled where numba is installed, else numpy
========== ==================================================================================

Arms are run in chunks (:data:`NUMPY_CHUNK` / :data:`COMPILED_CHUNK`) that keep the
temporaries in cache and give the progress callback its granularity.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_batch
from ..control.adaptive import Adaptation, CraigAdaptive
from ..control.base import ArrayController, ControllerState, Gains, check_period
from ..control.computed_torque import ComputedTorque
from ..dynamics import compiled as _compiled
from ..dynamics.arms import Arms, copy_kernel
from ..dynamics.explicit import NAMES, ExplicitDynamics
from ..dynamics.interface import Dynamics
from ..trajectory.paths import Path as JointPath
from .engine import STATUS, Trace, as_array_controller
from .simulate import (
    SimulationDiverged,
    SimulationResult,
    SimulationSettings,
    _engine_run,
    _grid,
)

__all__ = [
    "METHODS",
    "NUMPY_CHUNK",
    "BatchControl",
    "BatchResult",
    "simulate_batch",
    "stack_arms",
]

METHODS = ("auto", "compiled", "numpy", "loop")
"""The ways :func:`simulate_batch` can run (module docstring)."""

NUMPY_CHUNK = 1024
"""Arms per lockstep chunk on the NumPy path."""

COMPILED_CHUNK = 1024
"""Arms per lockstep chunk on the compiled path (1000 Craig arms ran 12 % faster in one chunk
than in four of 256: the law's per-update Python is paid per chunk)."""

_IM = tuple(f"Im{i}" for i in range(1, 7))


def stack_arms(models: Sequence[ExplicitDynamics]) -> ExplicitDynamics:
    """One explicit model of N arms (per-arm constants and friction) from N single-arm models.

    >>> from puma_pin import AKB86
    >>> arms = stack_arms([ExplicitDynamics.from_parameters(AKB86.with_payload(m)) for m in (0, 1)])
    >>> arms.arms
    2
    """
    if not models or not all(isinstance(m, ExplicitDynamics) and m.arms is None for m in models):
        raise ValueError("models must be a non-empty sequence of single-arm ExplicitDynamics")
    k = [m.unchecked for m in models]
    return ExplicitDynamics(
        np.array([m.constants_table[0] for m in models]),
        np.array([x.viscous for x in k]),
        np.array([x.coulomb for x in k]),
        compiled=models[0].compiled,
    )


def _rows(name: str, x: ArrayLike, p: int) -> FloatArray:
    a = np.asarray(x)  # no dtype: check_batch refuses text and booleans by name
    out: FloatArray = check_batch(name, a[None, :] if a.ndim == 1 else a, p)
    return out


@dataclass(frozen=True)
class BatchControl:
    """N controllers of one kind, each with its own model and state.

    ============== ============== =========================================================
    field          shape          meaning
    ============== ============== =========================================================
    model          1 or N arms    the controllers' explicit models (:func:`stack_arms`)
    gains          --             :class:`~puma_pin.control.base.Gains`, shared
    adaptation     --             ``None``: computed torque (5.7, ``"pd"``, full model);
                                  else Craig's adaptive law on ``Im`` parameters
    estimates      (1 or N, p)    initial estimates; default the model's values
    lower, upper   (1 or N, p)    projection bounds; default ``adaptation``'s
    period         s              control period (thesis 5 ms)
    ============== ============== =========================================================
    """

    model: ExplicitDynamics
    gains: Gains
    adaptation: Adaptation | None = None
    estimates: FloatArray | None = None
    lower: FloatArray | None = None
    upper: FloatArray | None = None
    period: float = 0.005

    def __post_init__(self) -> None:
        if not isinstance(self.model, ExplicitDynamics):
            raise TypeError(f"model must be ExplicitDynamics, got {type(self.model).__name__}")
        if not isinstance(self.gains, Gains) or self.gains.n != 6:
            raise TypeError("gains must be Gains for 6 joints")
        object.__setattr__(self, "period", check_period(self.period))
        a = self.adaptation
        if a is None:
            return
        if not isinstance(a, Adaptation):
            raise TypeError(f"adaptation must be Adaptation, got {type(a).__name__}")
        if not set(a.parameters) <= set(_IM):
            raise ValueError(
                f"simulate_batch adapts motor inertias only ({', '.join(_IM)}), got {a.parameters}"
            )
        if a.acceleration != "measured":
            raise ValueError("simulate_batch's adaptive law takes the measured acceleration")
        psi = np.broadcast_to(np.asarray(a.psi, dtype=np.float64), (6,))
        if np.any(psi <= 0.0) or np.any(psi >= self.gains.kv):
            raise ValueError(f"adaptation.psi must satisfy 0 < psi < kv, got {psi.tolist()}")
        p = len(a.parameters)
        index = [NAMES.index(n) for n in a.parameters]
        est = self.model.constants_table[:, index] if self.estimates is None else self.estimates
        set_ = object.__setattr__
        set_(self, "estimates", _rows("estimates", est, p).copy())
        set_(self, "lower", _rows("lower", a.lower if self.lower is None else self.lower, p).copy())
        set_(self, "upper", _rows("upper", a.upper if self.upper is None else self.upper, p).copy())
        assert self.estimates is not None and self.lower is not None and self.upper is not None
        if np.any(self.lower > self.upper):
            raise ValueError("lower must be <= upper for every arm and parameter")
        if np.any(self.estimates < self.lower) or np.any(self.estimates > self.upper):
            raise ValueError("the initial estimates must lie within [lower, upper]")

    @property
    def name(self) -> str:
        return "computed-torque" if self.adaptation is None else "adaptive"

    @property
    def arms(self) -> int:
        """The number of arms this holds apart (1: one controller for every arm)."""
        counts = [self.model.arms or 1]
        counts += [len(x) for x in (self.estimates, self.lower, self.upper) if x is not None]
        return max(counts)

    def with_estimates(self, estimates: ArrayLike) -> BatchControl:
        """The same controllers with other estimates (e.g. a result's, for the next trial)."""
        return BatchControl(
            self.model,
            self.gains,
            self.adaptation,
            np.asarray(estimates, dtype=np.float64),
            self.lower,
            self.upper,
            self.period,
        )

    @classmethod
    def from_controllers(cls, controllers: Sequence[Any]) -> BatchControl:
        """The batch of N :class:`ComputedTorque` (``"pd"``, full model) or N
        :class:`CraigAdaptive` controllers on explicit models, in their current state (so the
        estimates learned in earlier trials carry on). Gains, period and adaptation gains must
        be the same for all; models, estimates and bounds may differ."""
        if not controllers:
            raise ValueError("controllers must not be empty")
        first = controllers[0]
        same = ("gains", "period")
        for c in controllers:
            if type(c) is not type(first) or any(getattr(c, f) != getattr(first, f) for f in same):
                raise ValueError("controllers must be of one class with the same gains and period")
        if isinstance(first, ComputedTorque):
            for c in controllers:
                if c.command != "pd" or not c.terms.is_full:
                    raise ValueError("simulate_batch runs computed torque 'pd' on the full model")
            models = [c.model for c in controllers]
            return cls(_stack(models), first.gains, None, period=first.period)
        if isinstance(first, CraigAdaptive):
            a = first.adaptation
            for c in controllers:
                b = c.adaptation
                if b.parameters != a.parameters or not (
                    np.array_equal(b.gamma, a.gamma) and np.array_equal(b.psi, a.psi)
                ):
                    raise ValueError("controllers must adapt the same parameters with one gamma")
            return cls(
                _stack([c.model for c in controllers]),
                first.gains,
                a,
                np.array([c.state["estimates"] for c in controllers]),
                np.array([c.adaptation.lower for c in controllers]),
                np.array([c.adaptation.upper for c in controllers]),
                first.period,
            )
        raise TypeError(f"no batched form of {type(first).__name__}")

    def controllers(self, arms: int, compiled: bool) -> list[Any]:
        """The ``arms`` controller objects this describes (rows shared when there is one)."""
        table = self.model.constants_table
        k = self.model.unchecked
        v, c = (np.broadcast_to(x, (len(table), 6)) for x in (k.viscous, k.coulomb))
        out: list[Any] = []
        a = self.adaptation
        for i in range(arms):
            r = i if len(table) > 1 else 0
            kc = table[r].copy()
            if a is None:
                model = ExplicitDynamics(kc, v[r], c[r], compiled)
                out.append(ComputedTorque(model, self.gains, period=self.period))
                continue
            assert self.estimates is not None and self.lower is not None
            assert self.upper is not None
            e, lo, hi = (_arm(x, i) for x in (self.estimates, self.lower, self.upper))
            kc[[NAMES.index(p) for p in a.parameters]] = e
            own = Adaptation(a.parameters, a.gamma, lo, hi, a.psi)
            model = ExplicitDynamics(kc, v[r], c[r], compiled)
            out.append(CraigAdaptive(model, self.gains, own, self.period))
        return out


def _stack(models: Sequence[Any]) -> ExplicitDynamics:
    if not all(isinstance(m, ExplicitDynamics) for m in models):
        raise TypeError("simulate_batch needs controller models that are ExplicitDynamics")
    return stack_arms(models)


def _arm(x: FloatArray, i: int) -> FloatArray:
    out: FloatArray = x[0] if len(x) == 1 else x[i]
    return out


@dataclass(frozen=True)
class BatchResult:
    """N runs: per-arm error metrics and end state; the time series if asked for.

    ================== ============== ===================================================
    field              shape          meaning
    ================== ============== ===================================================
    t                  (S+1,)         s, the plant steps
    max_abs_e          (N, 6)         ``max_k |e_k|``, rad (as :func:`~puma_pin.max_abs_error`)
    final_e            (N, 6)         the signed error at the end, rad
    rms_e              (N, 6)         ``sqrt(mean_k e_k^2)``, rad
    estimates          (N, p)         the estimates at the end (p = 0: computed torque)
    record_t, record   (K,), (N,K,p)  the estimates after each controller update
    q_end, qd_end      (N, 6)         the state at the end (or where the arm stopped)
    status             (N,)           0 ran to the end, 1 diverged, 2 its dynamics failed
    stop_t             (N,)           when each arm stopped (the run's end for status 0)
    q, qd, qdd, tau    (N, S+1, 6)    the time series (``keep="trajectories"``), else None
    q_d, qd_d, qdd_d   (S+1, 6)       the reference
    method             --             the path that ran (one of ``METHODS``)
    final_states       N states       each arm's controller state at the end
    message            N str          why each arm stopped ("" if it ran to the end)
    ================== ============== ===================================================
    """

    t: FloatArray
    max_abs_e: FloatArray
    final_e: FloatArray
    rms_e: FloatArray
    estimates: FloatArray
    record_t: FloatArray
    record: FloatArray
    record_names: tuple[str, ...]
    q_end: FloatArray
    qd_end: FloatArray
    status: NDArray
    stop_t: FloatArray
    q_d: FloatArray
    qd_d: FloatArray
    qdd_d: FloatArray
    controller: str
    method: str
    settings: SimulationSettings
    q: FloatArray | None = None
    qd: FloatArray | None = None
    qdd: FloatArray | None = None
    tau: FloatArray | None = None
    final_states: tuple[ControllerState, ...] = ()
    message: tuple[str, ...] = ()

    @property
    def arms(self) -> int:
        return len(self.status)

    @property
    def ok(self) -> NDArray:
        """(N,) bool: the arms that ran to the end."""
        out: NDArray = self.status == 0
        return out

    def arm(self, i: int) -> SimulationResult:
        """Arm ``i`` as a :class:`~.simulate.SimulationResult` (needs ``keep="trajectories"``).

        Parameters
        ----------
        i : int
            The arm's index, ``0 <= i < arms``.

        Returns
        -------
        SimulationResult
            The arm's run, as :func:`~puma_pin.simulate` would have returned it.
        """
        if self.q is None or self.qd is None or self.qdd is None or self.tau is None:
            raise ValueError(
                "arm() needs the time series: simulate_batch(..., keep='trajectories')"
            )
        if self.status[i] != 0:
            raise ValueError(f"arm {i} did not run to the end: {STATUS[int(self.status[i])]}")
        return SimulationResult(
            t=self.t,
            q=self.q[i],
            qd=self.qd[i],
            qdd=self.qdd[i],
            tau=self.tau[i],
            q_d=self.q_d,
            qd_d=self.qd_d,
            qdd_d=self.qdd_d,
            record_t=self.record_t,
            record=self.record[i],
            record_names=self.record_names,
            controller=self.controller,
            final_state=self.final_states[i],
            settings=self.settings,
        )


NDArray = np.ndarray[Any, Any]


def _plant_kernels(plant: Any, compiled: bool | None) -> list[Any]:
    """One kernel per arm from an explicit model of N arms or a sequence of backends."""
    if isinstance(plant, ExplicitDynamics):
        k = plant.unchecked
        table = plant.constants_table
        v, c = (np.broadcast_to(x, (len(table), 6)) for x in (k.viscous, k.coulomb))
        use = plant.compiled if compiled is None else compiled
        one = ExplicitDynamics(table[0], v[0], c[0], use).unchecked  # checked once: the rows
        rows = np.hstack([table, v, c])  # are the model's, as valid as its first
        out = []
        for i in range(len(table)):
            arm = copy_kernel(one)
            arm._load(rows[i : i + 1])
            out.append(arm)
        return out
    out = []
    for i, p in enumerate(plant):
        if not isinstance(p, Dynamics):
            raise TypeError(f"plant[{i}] must implement Dynamics, got {type(p).__name__}")
        if isinstance(p, ExplicitDynamics) and compiled is not None and p.compiled != compiled:
            p = ExplicitDynamics(p.constants_table[0], p.unchecked.viscous, p.unchecked.coulomb,
                                 compiled)  # fmt: skip
        out.append(p.unchecked)
    return out


def simulate_batch(
    plant: ExplicitDynamics | Sequence[Dynamics],
    control: BatchControl | Sequence[Any],
    path: JointPath,
    settings: SimulationSettings | None = None,
    *,
    keep: str = "summary",
    method: str = "auto",
    chunk: int | None = None,
    on_divergence: str = "raise",
    progress: Callable[[int], None] | None = None,
) -> BatchResult:
    """Simulate N arms, each under its own controller, tracking ``path`` in lockstep.

    Parameters
    ----------
    plant : ExplicitDynamics (1 or N arms) or sequence of N backends
        The true arms (any :class:`~puma_pin.dynamics.interface.Dynamics`).
    control : BatchControl or sequence of N controllers
        The controllers: a ``BatchControl`` (computed torque or Craig's law on motor inertias, as
        arrays), or controller objects of one class (any of
        the registry, each with its own model; they are copied, not changed). N is the larger
        of the plant's and the controllers' arm counts; the other must be N or 1 (shared).
    path : Path
    settings : SimulationSettings, optional
        Any integrator, sensing, torque limit, duration.
    keep : ``"summary"`` or ``"trajectories"``
        Whether to keep the (N, S+1, n) time series (memory: 4 x 8 x n (S+1) bytes per arm).
    method : one of ``METHODS``
        ``"auto"`` (the engine picks), or a named path of the module's ``METHODS``.
    chunk : int, optional
        Arms per chunk; default the module's ``NUMPY_CHUNK`` or ``COMPILED_CHUNK``.
    on_divergence : ``"raise"`` or ``"mark"``
        Raise :class:`~.simulate.SimulationDiverged` for the first arm that diverges, or mark
        it in ``status`` and go on with the others.
    progress : callable, optional
        Called with the number of arms done after each chunk.

    Raises
    ------
    ValueError, TypeError
        For arm counts that do not match, an unknown method or option.
    SimulationDiverged
        With ``on_divergence="raise"``, naming the arm.

    Returns
    -------
    BatchResult
        Every arm's status, errors and estimates (and time series with
        ``keep="trajectories"``); ``arm(i)`` gives arm i as a ``SimulationResult``.
    """
    s = SimulationSettings() if settings is None else settings
    if not isinstance(s, SimulationSettings):
        raise TypeError(f"settings must be SimulationSettings, got {type(s).__name__}")
    if keep not in ("summary", "trajectories"):
        raise ValueError(f"keep must be 'summary' or 'trajectories', got {keep!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if on_divergence not in ("raise", "mark"):
        raise ValueError(f"on_divergence must be 'raise' or 'mark', got {on_divergence!r}")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    if method == "auto":
        method = "compiled" if _compiled.enabled() else "numpy"
    if method == "compiled" and not _compiled.available():
        raise _compiled.CompiledPathUnavailable("method='compiled' needs numba (extra 'fast')")
    compiled = None if method == "loop" else method == "compiled"
    if isinstance(plant, Dynamics) and not isinstance(plant, ExplicitDynamics):
        plant = [plant]
    if not isinstance(plant, ExplicitDynamics) and (
        isinstance(plant, (str, bytes)) or not isinstance(plant, Sequence) or not plant
    ):
        raise TypeError(
            "plant must be ExplicitDynamics or a non-empty sequence of backends, got "
            f"{type(plant).__name__}"
        )
    kernels = _plant_kernels(plant, compiled)
    if isinstance(control, BatchControl):
        arms = max(len(kernels), control.arms)
        if not {len(kernels), control.arms} <= {1, arms}:
            raise ValueError(f"the plant holds {len(kernels)} arms, the controllers {control.arms}")
        ctrls = control.controllers(control.arms, bool(compiled))
    elif isinstance(control, Sequence) and control and not isinstance(control, (str, bytes)):
        ctrls = [_copy_controller(c) for c in control]
        arms = max(len(kernels), len(ctrls))
    else:
        raise TypeError(
            f"control must be BatchControl or a non-empty sequence of controllers, got "
            f"{type(control).__name__}"
        )
    if not {len(kernels), len(ctrls)} <= {1, arms}:
        raise ValueError(f"the plant holds {len(kernels)} arms, the controllers {len(ctrls)}")
    c0 = ctrls[0]
    if any(c.period != c0.period or c.n != c0.n for c in ctrls):
        raise ValueError("controllers must share their period and joint count")
    n = kernels[0].n
    if c0.n != n:
        raise ValueError(f"the controllers have {c0.n} joints, the plant {n}")
    grid = _grid(path, s, c0.period, n)
    steps = len(grid.t) - 1
    updates = (steps + grid.m - 1) // grid.m
    size = chunk or (COMPILED_CHUNK if method == "compiled" else NUMPY_CHUNK)
    p = len(c0.record_names)
    trajectories = keep == "trajectories"
    # one chunk: its trace's time series are the result's (no copy); more: each chunk's copied
    # into its rows (every row written)
    one_chunk = arms <= size
    shape = (arms, steps + 1, n) if trajectories and not one_chunk else (0,)
    q_all, qd_all, qdd_all, tau_all = (np.empty(shape) for _ in range(4))
    max_e, final_e, rms_e, q_end, qd_end = (np.zeros((arms, n)) for _ in range(5))
    record = np.zeros((arms, updates, p))
    status, stop_t = np.zeros(arms, dtype=np.int64), np.zeros(arms)
    states: list[ControllerState] = []
    message: list[str] = []
    for lo in range(0, arms, size):
        hi = min(arms, lo + size)
        idx = range(lo, hi)
        part_k = [kernels[i if len(kernels) > 1 else 0] for i in idx]
        # one controller for every arm: a law over rows is stacked (so copied) once per chunk
        shared = len(ctrls) == 1 and isinstance(ctrls[0], ArrayController) and len(idx) > 1
        part_c = [
            ctrls[i] if len(ctrls) > 1 else ctrls[0] if shared else _copy_controller(ctrls[0])
            for i in idx
        ]
        if method == "loop":  # each arm alone, then as one chunk's trace
            laws = [as_array_controller([c]) for c in part_c]
            traces = [
                _engine_run(Arms([k]), w, grid, s, None, None, trajectories, None)
                for k, w in zip(part_k, laws, strict=True)
            ]
            law, tr = _Joined(laws), _joined(traces)
        else:
            law = as_array_controller(part_c)
            tr = _engine_run(Arms(part_k), law, grid, s, None, None, trajectories, None)
        sl = slice(lo, hi)
        max_e[sl], final_e[sl] = tr.max_e, tr.final_e
        rms_e[sl] = np.sqrt(tr.sq_e / np.maximum(tr.samples, 1)[:, None])
        q_end[sl], qd_end[sl], record[sl] = tr.q_end, tr.qd_end, tr.record
        status[sl], stop_t[sl] = tr.status, tr.stop_t
        if trajectories:
            assert tr.q is not None and tr.qd is not None
            assert tr.qdd is not None and tr.tau is not None
            if one_chunk:
                q_all, qd_all, qdd_all, tau_all = tr.q, tr.qd, tr.qdd, tr.tau
            else:
                q_all[sl], qd_all[sl], qdd_all[sl], tau_all[sl] = tr.q, tr.qd, tr.qdd, tr.tau
        states += [law.arm(i) for i in range(hi - lo)]
        message += tr.message
        if on_divergence == "raise" and np.any(tr.status):
            i = lo + int(np.argmax(tr.status != 0))
            raise SimulationDiverged(
                f"arm {i} diverged at t = {stop_t[i]:.4f} s: {STATUS[int(status[i])]}",
                float(stop_t[i]),
                int(tr.joint[i - lo]),
                q_end[i],
                qd_end[i],
            )
        if progress is not None:
            progress(hi)
    return BatchResult(
        t=grid.t,
        max_abs_e=max_e,
        final_e=final_e,
        rms_e=rms_e,
        estimates=record[:, -1] if updates else np.zeros((arms, p)),
        record_t=grid.t[:: grid.m][:updates].copy(),
        record=record,
        record_names=tuple(c0.record_names),
        q_end=q_end,
        qd_end=qd_end,
        status=status,
        stop_t=stop_t,
        q_d=grid.reference[0],
        qd_d=grid.reference[1],
        qdd_d=grid.reference[2],
        controller=c0.name,
        method=method,
        settings=s,
        q=q_all if trajectories else None,
        qd=qd_all if trajectories else None,
        qdd=qdd_all if trajectories else None,
        tau=tau_all if trajectories else None,
        final_states=tuple(states),
        message=tuple(message),
    )


class _Joined:
    """One-arm controllers, each run alone, seen as the arms of one (for their states)."""

    def __init__(self, laws: list[Any]) -> None:
        self.laws = laws

    def arm(self, i: int) -> ControllerState:
        out: ControllerState = self.laws[i].arm(0)
        return out


def _joined(traces: list[Trace]) -> Trace:
    """The traces of one-arm runs as the trace of their arms (same grid)."""
    t0 = traces[0]

    def cat(name: str) -> Any:
        parts = [getattr(x, name) for x in traces]
        return None if parts[0] is None else np.concatenate(parts)

    fields = {f: cat(f) for f in ("q", "qd", "qdd", "tau", "record", "max_e", "sq_e",
                                  "samples", "final_e", "q_end", "qd_end", "status", "stop_t",
                                  "joint")}  # fmt: skip
    return Trace(
        t=t0.t, q_d=t0.q_d, qd_d=t0.qd_d, qdd_d=t0.qdd_d,
        message=[m for x in traces for m in x.message],
        steps_per_update=t0.steps_per_update, **fields,
    )  # fmt: skip


def _copy_controller(c: Any) -> Any:
    """A controller in the same state as ``c`` that ``c`` does not share (the batch leaves the
    caller's controllers as they are)."""
    out = copy.copy(c)
    if hasattr(c, "_rows"):
        out._rows = {k: v.copy() for k, v in c._rows.items()}
        for attr in getattr(c, "models", ()):
            if getattr(c, "private_models", False) and getattr(c, attr) is not None:
                setattr(out, attr, getattr(c, attr).fork())
        return out
    return copy.deepcopy(c)
