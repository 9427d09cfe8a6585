"""Many arms in lockstep: :func:`simulate_batch`, the batched twin of :func:`~.simulate.simulate`.

N arms follow one path, each with its own plant (explicit-model constants, so its own payload,
and friction) and its own controller state: computed torque (5.7, full model) or Craig's
adaptive computed torque (5.20, 6.1) on motor-inertia parameters (``Im1``..``Im6``), each arm with
its own controller model and estimates. For every arm the result equals what
:func:`~.simulate.simulate` gives for that arm alone, to rounding (tests: 1e-12): the same
integrator, the same zero-order hold, the same order of the update (torque with the estimates
of the period before, then the estimates).

Three paths compute the same thing; ``method="auto"`` chooses by what is installed and by size:

========== ==================================================================================
method     how
========== ==================================================================================
compiled   the whole closed loop compiled (numba, :mod:`puma_pin.dynamics.compiled`), one arm
           after another, chunk by chunk (each arm's working set is a few kB)
numpy      the explicit model's per-arm batches (:class:`~puma_pin.dynamics.explicit.
           ExplicitDynamics` with (N, 33) constants), all arms of a chunk in lockstep; chunks of
           :data:`NUMPY_CHUNK` arms keep the temporaries in cache
loop       a plain loop of :func:`~.simulate.simulate` calls, where the batch's fixed cost per
           step does not pay (fewer than :data:`LOOP_BELOW` arms)
========== ==================================================================================

Sensing is exact (the plant's state); the adaptive regressor takes the measured acceleration.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_batch
from ..control.adaptive import Adaptation, CraigAdaptive
from ..control.base import ControllerState, Gains
from ..control.computed_torque import ComputedTorque
from ..dynamics import compiled as _compiled
from ..dynamics.explicit import NAMES, ExplicitDynamics, ExplicitKernel, compiled_functions
from ..dynamics.interface import DynamicsError
from ..trajectory.paths import Path as JointPath
from .integrators import INTEGRATORS
from .simulate import SimulationDiverged, SimulationResult, SimulationSettings, simulate

__all__ = [
    "LOOP_BELOW",
    "METHODS",
    "NUMPY_CHUNK",
    "BatchControl",
    "BatchResult",
    "simulate_batch",
    "stack_arms",
]

METHODS = ("auto", "compiled", "numpy", "loop")
"""The ways :func:`simulate_batch` can run (module docstring)."""

LOOP_BELOW = 8
"""Without numba, fewer arms than this run as a loop of :func:`~.simulate.simulate` calls."""

NUMPY_CHUNK = 1024
"""Arms per lockstep chunk on the NumPy path."""

COMPILED_CHUNK = 256
"""Arms per call of the compiled closed loop (the progress callback's granularity)."""

_IM = tuple(f"Im{i}" for i in range(1, 7))
_STATUS = ("ran to the end", "left the divergence bound", "mass matrix not positive definite")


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
        if self.period <= 0.0:
            raise ValueError(f"period must be > 0, got {self.period}")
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


def _stack(models: Sequence[Any]) -> ExplicitDynamics:
    if not all(isinstance(m, ExplicitDynamics) for m in models):
        raise TypeError("simulate_batch needs controller models that are ExplicitDynamics")
    return stack_arms(models)


@dataclass(frozen=True)
class BatchResult:
    """N runs: per-arm error metrics and end state; the time series if asked for.

    ================== ============== ===================================================
    field              shape          meaning
    ================== ============== ===================================================
    t                  (S+1,)         s, the plant steps
    max_abs_e          (N, 6)         ``max_k |e_k|``, rad (as :mod:`.metrics`)
    final_e            (N, 6)         the signed error at the end, rad
    rms_e              (N, 6)         ``sqrt(mean_k e_k^2)``, rad
    estimates          (N, p)         the estimates at the end (p = 0: computed torque)
    record_t, record   (K,), (N,K,p)  the estimates after each controller update
    q_end, qd_end      (N, 6)         the state at the end (or where the arm stopped)
    status             (N,)           0 ran to the end, 1 diverged, 2 a mass matrix not SPD
    stop_t             (N,)           when each arm stopped (the run's end for status 0)
    q, qd, qdd, tau    (N, S+1, 6)    the time series (``keep="trajectories"``), else None
    q_d, qd_d, qdd_d   (S+1, 6)       the reference
    method             --             the path that ran (:data:`METHODS`)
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

    @property
    def arms(self) -> int:
        return len(self.status)

    @property
    def ok(self) -> NDArray:
        """(N,) bool: the arms that ran to the end."""
        out: NDArray = self.status == 0
        return out

    def arm(self, i: int) -> SimulationResult:
        """Arm ``i`` as a :class:`~.simulate.SimulationResult` (needs ``keep="trajectories"``)."""
        if self.q is None or self.qd is None or self.qdd is None or self.tau is None:
            raise ValueError(
                "arm() needs the time series: simulate_batch(..., keep='trajectories')"
            )
        if self.status[i] != 0:
            raise ValueError(f"arm {i} did not run to the end: {_STATUS[int(self.status[i])]}")
        state = (
            {"integral": np.zeros(6)}
            if self.controller == "computed-torque"
            else {
                "estimates": self.estimates[i],
                "qd_previous": np.zeros(6),
                "has_previous": np.zeros(1),
            }
        )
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
            final_state=ControllerState(state),
            settings=self.settings,
        )


NDArray = np.ndarray[Any, Any]


@dataclass
class _Problem:
    """Everything a chunk needs, as arrays (rows: 1 shared, or one per arm)."""

    kp_arms: FloatArray
    vp: FloatArray
    cp: FloatArray
    kc_arms: FloatArray
    vc: FloatArray
    cc: FloatArray
    adaptive: bool
    index: NDArray
    rate: FloatArray
    lower: FloatArray
    upper: FloatArray
    est0: FloatArray
    psi: FloatArray
    kp: FloatArray
    kv: FloatArray
    m: int
    steps: int
    dt: float
    integrator: str
    q_d: FloatArray
    qd_d: FloatArray
    qdd_d: FloatArray
    limit: FloatArray | None
    bound2: float
    path: JointPath

    def take(self, lo: int, hi: int) -> _Problem:
        """Arms ``lo..hi``: per-arm rows sliced, shared rows kept."""

        def cut(x: FloatArray) -> FloatArray:
            return x if len(x) == 1 else x[lo:hi]

        d = dict(self.__dict__)
        for f in ("kp_arms", "vp", "cp", "kc_arms", "vc", "cc", "lower", "upper", "est0"):
            d[f] = cut(d[f])
        return _Problem(**d)


def _friction_rows(model: ExplicitDynamics) -> tuple[FloatArray, FloatArray]:
    k = model.unchecked
    rows = max(np.atleast_2d(k.viscous).shape[0], np.atleast_2d(k.coulomb).shape[0])
    v, c = (np.ascontiguousarray(np.broadcast_to(x, (rows, 6))) for x in (k.viscous, k.coulomb))
    return v, c


def simulate_batch(
    plant: ExplicitDynamics | Sequence[ExplicitDynamics],
    control: BatchControl,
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
    plant : ExplicitDynamics (1 or N arms) or sequence of N single-arm ExplicitDynamics
        The true arms.
    control : BatchControl
        The N controllers (:meth:`BatchControl.from_controllers` builds it from controller
        objects). N is the larger of the plant's and the controllers' arm counts; the other
        must be N or 1 (shared).
    path : Path
    settings : SimulationSettings, optional
        Exact sensing only; any integrator, torque limit, duration.
    keep : ``"summary"`` or ``"trajectories"``
        Whether to keep the (N, S+1, 6) time series (memory: 4 x 8 x 6 (S+1) bytes per arm).
    method : one of :data:`METHODS`
    chunk : int, optional
        Arms per chunk; default :data:`NUMPY_CHUNK` or :data:`COMPILED_CHUNK`.
    on_divergence : ``"raise"`` or ``"mark"``
        Raise :class:`~.simulate.SimulationDiverged` for the first arm that diverges, or mark
        it in ``status`` and go on with the others.
    progress : callable, optional
        Called with the number of arms done after each chunk.

    Raises
    ------
    ValueError, TypeError
        For arm counts that do not match, an unknown method or option, inexact sensing.
    SimulationDiverged
        With ``on_divergence="raise"``, naming the arm.
    """
    s = SimulationSettings() if settings is None else settings
    if not isinstance(s, SimulationSettings):
        raise TypeError(f"settings must be SimulationSettings, got {type(s).__name__}")
    if not isinstance(control, BatchControl):
        raise TypeError(f"control must be BatchControl, got {type(control).__name__}")
    if not isinstance(plant, ExplicitDynamics):
        plant = stack_arms(list(plant))
    if keep not in ("summary", "trajectories"):
        raise ValueError(f"keep must be 'summary' or 'trajectories', got {keep!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if on_divergence not in ("raise", "mark"):
        raise ValueError(f"on_divergence must be 'raise' or 'mark', got {on_divergence!r}")
    if not s.sensing.exact:
        raise ValueError("simulate_batch models exact sensing only (settings.sensing)")
    counts = {plant.arms or 1, control.arms}
    n_arms = max(counts)
    if not counts <= {1, n_arms}:
        raise ValueError(f"the plant holds {plant.arms or 1} arms, the controllers {control.arms}")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    m = round(control.period / s.dt)
    if m < 1 or abs(m * s.dt - control.period) > 1e-9 * control.period:
        raise ValueError(
            f"the controller's period ({control.period:g} s) must be a whole multiple of dt "
            f"({s.dt:g} s)"
        )
    if method == "auto":
        method = "compiled" if _compiled.enabled() else "loop" if n_arms < LOOP_BELOW else "numpy"
    if method == "compiled" and not _compiled.available():
        raise _compiled.CompiledPathUnavailable("method='compiled' needs numba (extra 'fast')")

    duration = float(path.duration) if s.duration is None else s.duration
    steps = max(1, round(duration / s.dt))
    t: FloatArray = np.arange(steps + 1, dtype=np.float64) * s.dt
    q_d, qd_d, qdd_d = (np.ascontiguousarray(x) for x in path.evaluate(t))
    if q_d.shape != (steps + 1, 6):
        raise ValueError(f"path has {q_d.shape[1]} joints, the plant 6")
    a = control.adaptation
    index = np.array([NAMES.index(p) for p in a.parameters] if a else [], dtype=np.int64)
    p = len(index)
    empty = np.zeros((1, p))
    vp, cp = _friction_rows(plant)
    vc, cc = _friction_rows(control.model)
    prob = _Problem(
        kp_arms=np.ascontiguousarray(plant.constants_table),
        vp=vp,
        cp=cp,
        kc_arms=np.ascontiguousarray(control.model.constants_table),
        vc=vc,
        cc=cc,
        adaptive=a is not None,
        index=index,
        rate=control.period * a.gamma if a else np.zeros(0),
        lower=empty if control.lower is None else control.lower,
        upper=empty if control.upper is None else control.upper,
        est0=empty if control.estimates is None else control.estimates,
        psi=np.broadcast_to(np.asarray(a.psi if a else 1.0, dtype=np.float64), (6,)).copy(),
        kp=control.gains.kp,
        kv=control.gains.kv,
        m=m,
        steps=steps,
        dt=s.dt,
        integrator=s.integrator,
        q_d=q_d,
        qd_d=qd_d,
        qdd_d=qdd_d,
        limit=None
        if s.torque_limit is None
        else np.broadcast_to(np.asarray(s.torque_limit, dtype=np.float64), (6,)).copy(),
        bound2=s.divergence * s.divergence,
        path=path,
    )
    updates = (steps + m - 1) // m
    trajectories = keep == "trajectories"
    out = _Out(n_arms, steps, updates, p, trajectories)
    size = chunk or (COMPILED_CHUNK if method == "compiled" else NUMPY_CHUNK)
    runner = {"compiled": _run_compiled, "numpy": _run_numpy, "loop": _run_loop}[method]
    for lo in range(0, n_arms, size):
        hi = min(n_arms, lo + size)
        runner(prob.take(lo, hi) if n_arms > 1 else prob, out, lo, hi, control)
        if on_divergence == "raise" and np.any(out.status[lo:hi]):
            i = lo + int(np.argmax(out.status[lo:hi] != 0))
            raise SimulationDiverged(
                f"arm {i} diverged at t = {out.stop[i]:.4f} s: {_STATUS[int(out.status[i])]}",
                float(out.stop[i]),
                int(np.argmax(np.abs(out.qd_end[i]))),
            )
        if progress is not None:
            progress(hi)
    counts_e = np.where(out.status == 0, steps + 1, np.maximum(1, np.rint(out.stop / s.dt)))
    return BatchResult(
        t=t,
        max_abs_e=out.max_e,
        final_e=out.final_e,
        rms_e=np.sqrt(out.sq_e / counts_e[:, None]),
        estimates=out.est_end,
        record_t=t[::m][:updates].copy(),
        record=out.record,
        record_names=tuple(a.parameters) if a else (),
        q_end=out.q_end,
        qd_end=out.qd_end,
        status=out.status,
        stop_t=out.stop,
        q_d=q_d,
        qd_d=qd_d,
        qdd_d=qdd_d,
        controller=control.name,
        method=method,
        settings=s,
        q=out.q if trajectories else None,
        qd=out.qd if trajectories else None,
        qdd=out.qdd if trajectories else None,
        tau=out.tau if trajectories else None,
    )


class _Out:
    """The preallocated outputs of all arms; chunks write their slices."""

    def __init__(self, n: int, steps: int, updates: int, p: int, trajectories: bool) -> None:
        self.max_e, self.final_e, self.sq_e = (np.zeros((n, 6)) for _ in range(3))
        self.q_end, self.qd_end = np.zeros((n, 6)), np.zeros((n, 6))
        self.est_end, self.record = np.zeros((n, p)), np.zeros((n, updates, p))
        self.status, self.stop = np.zeros(n, dtype=np.int64), np.zeros(n)
        shape = (n, steps + 1, 6) if trajectories else (1, 1, 6)
        self.q, self.qd, self.qdd, self.tau = (np.zeros(shape) for _ in range(4))
        self.keep = trajectories


_INTEGRATOR_CODE = {"thesis": 0, "euler": 1, "rk4": 2}


def _run_compiled(pr: _Problem, out: _Out, lo: int, hi: int, control: BatchControl) -> None:
    fn = compiled_functions()
    sl = slice(lo, hi) if out.keep else slice(0, 1)
    fn.closed_loop(
        pr.kp_arms, pr.vp, pr.cp, bool(np.any(pr.vp) or np.any(pr.cp)),
        pr.kc_arms, pr.vc, pr.cc, bool(np.any(pr.vc) or np.any(pr.cc)),
        pr.adaptive, pr.index, pr.index - NAMES.index("Im1"), pr.rate,
        pr.lower, pr.upper, pr.est0, pr.psi, pr.kp, pr.kv, pr.m, pr.steps, pr.dt,
        _INTEGRATOR_CODE[pr.integrator], pr.q_d, pr.qd_d, pr.qdd_d,
        np.zeros(6) if pr.limit is None else pr.limit, pr.limit is not None, pr.bound2,
        out.keep, out.q[sl], out.qd[sl], out.qdd[sl], out.tau[sl],
        out.max_e[lo:hi], out.final_e[lo:hi], out.sq_e[lo:hi], out.record[lo:hi],
        out.est_end[lo:hi], out.q_end[lo:hi], out.qd_end[lo:hi], out.status[lo:hi],
        out.stop[lo:hi],
    )  # fmt: skip


def _row(x: FloatArray, i: int) -> FloatArray:
    out: FloatArray = x[0] if len(x) == 1 else x[i]
    return out


def _run_loop(pr: _Problem, out: _Out, lo: int, hi: int, control: BatchControl) -> None:
    """One :func:`simulate` call per arm (NumPy kernels): the reference the others equal."""
    settings = SimulationSettings(
        dt=pr.dt,
        integrator=pr.integrator,
        duration=pr.steps * pr.dt,
        torque_limit=None if pr.limit is None else tuple(pr.limit.tolist()),
        divergence=float(np.sqrt(pr.bound2)),
    )
    a = control.adaptation
    for i in range(hi - lo):
        plant = ExplicitDynamics(_row(pr.kp_arms, i), _row(pr.vp, i), _row(pr.cp, i), False)
        kc = _row(pr.kc_arms, i).copy()
        model = ExplicitDynamics(kc, _row(pr.vc, i), _row(pr.cc, i), False)
        ctrl: Any
        if a is None:
            ctrl = ComputedTorque(model, control.gains, period=control.period)
        else:
            kc[pr.index] = _row(pr.est0, i)
            base = ExplicitDynamics(kc, _row(pr.vc, i), _row(pr.cc, i), False)
            own = Adaptation(a.parameters, a.gamma, _row(pr.lower, i), _row(pr.upper, i), a.psi)
            ctrl = CraigAdaptive(base, control.gains, own, control.period)
        j = lo + i
        try:
            res = simulate(plant, ctrl, pr.path, settings)
        except SimulationDiverged as exc:  # where it stopped, as the lockstep paths report
            singular = isinstance(exc.__cause__, DynamicsError)
            out.status[j], out.stop[j] = (2 if singular else 1), exc.t
            assert exc.q is not None and exc.qd is not None and exc.e is not None
            out.q_end[j], out.qd_end[j] = exc.q, exc.qd
            out.final_e[j] = pr.q_d[pr.steps] - exc.q
            if len(exc.e):
                out.max_e[j], out.sq_e[j] = np.max(np.abs(exc.e), axis=0), np.sum(exc.e**2, 0)
            continue
        out.stop[j] = pr.steps * pr.dt
        e = res.e
        out.max_e[j], out.final_e[j] = np.max(np.abs(e), axis=0), e[-1]
        out.sq_e[j] = np.sum(e * e, axis=0)
        out.q_end[j], out.qd_end[j] = res.q[-1], res.qd[-1]
        if a is not None:
            out.est_end[j], out.record[j] = ctrl.state["estimates"], res.record
        if out.keep:
            out.q[j], out.qd[j], out.qdd[j], out.tau[j] = res.q, res.qd, res.qdd, res.tau


def _kernel(k: FloatArray, v: FloatArray, c: FloatArray, n: int) -> ExplicitKernel:
    """The NumPy explicit kernel of ``n`` arms (rows broadcast when shared)."""
    k = np.broadcast_to(k, (n, k.shape[1]))
    cols = tuple(np.ascontiguousarray(k.T))
    return ExplicitKernel(cols, np.broadcast_to(v, (n, 6)), np.broadcast_to(c, (n, 6)), n)


def _run_numpy(pr: _Problem, out: _Out, lo: int, hi: int, control: BatchControl) -> None:
    """All arms of the chunk in lockstep on the explicit model's per-arm batches.

    Arms that stop (diverged, or a mass matrix not positive definite) leave the lockstep; the
    others go on unchanged (each row is computed independently of the others).
    """
    n = hi - lo
    live = np.arange(n)  # chunk rows still running
    kp_all = np.broadcast_to(pr.kp_arms, (n, 33))
    vp_all, cp_all = np.broadcast_to(pr.vp, (n, 6)), np.broadcast_to(pr.cp, (n, 6))
    kc_all = np.broadcast_to(pr.kc_arms, (n, 33)).copy()
    vc_all, cc_all = np.broadcast_to(pr.vc, (n, 6)), np.broadcast_to(pr.cc, (n, 6))
    est = np.broadcast_to(pr.est0, (n, pr.est0.shape[1])).copy()
    lower = np.broadcast_to(pr.lower, est.shape)
    upper = np.broadcast_to(pr.upper, est.shape)
    joint = pr.index - NAMES.index("Im1")
    if pr.adaptive:
        kc_all[:, pr.index] = est
    q = np.repeat(pr.q_d[:1], n, axis=0)
    qd = np.repeat(pr.qd_d[:1], n, axis=0)
    qdd_last = np.zeros((n, 6))
    step = INTEGRATORS[pr.integrator]
    max_e, sq_e = np.zeros((n, 6)), np.zeros((n, 6))
    status, stop = np.zeros(n, dtype=np.int64), np.full(n, pr.steps * pr.dt)
    record = np.zeros((n, out.record.shape[1], est.shape[1]))
    keep = out.keep
    plant = _kernel(kp_all, vp_all, cp_all, n)
    tau = np.zeros((n, 6))

    def drop(bad: NDArray, code: int, t_stop: float) -> NDArray:
        """Take the chunk rows ``live[bad]`` out of the lockstep; the kept mask."""
        nonlocal plant
        rows = live[bad]
        status[rows], stop[rows] = code, t_stop
        out.q_end[lo + rows], out.qd_end[lo + rows] = q[bad], qd[bad]
        out.final_e[lo + rows] = pr.q_d[pr.steps] - q[bad]
        kept: NDArray = ~bad
        plant = _kernel(kp_all[live[kept]], vp_all[live[kept]], cp_all[live[kept]], int(kept.sum()))
        return kept

    for u in range((pr.steps + pr.m - 1) // pr.m):
        if len(live) == 0:
            break
        k0 = u * pr.m
        ctrl = _kernel(kc_all[live], vc_all[live], cc_all[live], len(live))
        if pr.adaptive:
            e, ed = pr.q_d[k0] - q, pr.qd_d[k0] - qd
            tau = ctrl.inverse_dynamics_batch(q, qd, pr.qdd_d[k0] + pr.kv * ed + pr.kp * e)
            mass = ctrl.mass_matrix_batch(q)
            bad = ~_positive_definite(mass)
            if np.any(bad):
                kept = drop(bad, 2, k0 * pr.dt)
                live, q, qd, qdd_last, tau = (
                    live[kept],
                    q[kept],
                    qd[kept],
                    qdd_last[kept],
                    tau[kept],
                )
                mass, e, ed = mass[kept], e[kept], ed[kept]
            x = np.linalg.solve(mass, (ed + pr.psi * e)[..., None])[..., 0]
            w = qdd_last[:, joint] * x[:, joint]
            est[live] = np.clip(est[live] + pr.rate * w, lower[live], upper[live])
            kc_all[live[:, None], pr.index] = est[live]
        else:
            e = pr.q_d[k0] - q
            cmd = pr.qdd_d[k0] + (pr.kp * e + pr.kv * (pr.qd_d[k0] - qd))
            tau = ctrl.inverse_dynamics_batch(q, qd, cmd)
        if pr.limit is not None:
            tau = np.clip(tau, -pr.limit, pr.limit)
        record[live, u] = est[live]
        k = k0
        for k in range(k0, min(k0 + pr.m, pr.steps)):
            e = pr.q_d[k] - q
            max_e[live] = np.maximum(max_e[live], np.abs(e))
            sq_e[live] += e * e
            if keep:
                out.q[lo + live, k], out.qd[lo + live, k], out.tau[lo + live, k] = q, qd, tau
            try:
                q_next, qd_next, qdd_last = step(plant.forward_dynamics_batch, q, qd, tau, pr.dt)
            except (DynamicsError, np.linalg.LinAlgError):
                bad = ~_positive_definite(plant.mass_matrix_batch(q))
                kept = drop(bad, 2, k * pr.dt)
                live, q, qd, tau = live[kept], q[kept], qd[kept], tau[kept]
                q_next, qd_next, qdd_last = step(plant.forward_dynamics_batch, q, qd, tau, pr.dt)
            q, qd = q_next, qd_next
            if keep:
                out.qdd[lo + live, k] = qdd_last
        gone = ~((np.sum(q * q, axis=1) < pr.bound2) & (np.sum(qd * qd, axis=1) < pr.bound2))
        if np.any(gone):
            kept = drop(gone, 1, (k + 1) * pr.dt)
            live, q, qd, qdd_last, tau = live[kept], q[kept], qd[kept], qdd_last[kept], tau[kept]
    e = pr.q_d[pr.steps] - q
    max_e[live] = np.maximum(max_e[live], np.abs(e))
    sq_e[live] += e * e
    out.final_e[lo + live] = e
    out.q_end[lo + live], out.qd_end[lo + live] = q, qd
    if keep and len(live):
        out.q[lo + live, pr.steps], out.qd[lo + live, pr.steps] = q, qd
        out.tau[lo + live, pr.steps] = tau
        out.qdd[lo + live, pr.steps] = plant.forward_dynamics_batch(q, qd, tau)
    out.max_e[lo:hi], out.sq_e[lo:hi] = max_e, sq_e
    out.status[lo:hi], out.stop[lo:hi] = status, stop
    out.est_end[lo:hi], out.record[lo:hi] = est, record


def _positive_definite(m: FloatArray) -> NDArray:
    """(N,) bool: which of the (N, 6, 6) symmetric matrices are positive definite."""
    ok: NDArray = np.all(np.linalg.eigvalsh(m) > 0.0, axis=-1)
    return ok
