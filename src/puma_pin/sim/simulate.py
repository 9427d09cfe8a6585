"""The multi-rate simulation of a plant under a controller (thesis chapter 6, figure 6.1).

The plant (a dynamics backend with the true parameters, payload and friction) is integrated at
``dt`` (thesis: 1 ms); the controller (with its own model) is updated every ``period`` (thesis:
5 ms) and its torque held in between. Time runs ``t_k = k dt``, ``k = 0..N``; at every control
instant the controller sees the sensed state and the reference at ``t_k``; the held torque
``tau[k]`` acts over ``[t_k, t_k+1)``, and ``qdd[k]`` is the plant's acceleration at ``t_k``
under it. The controller is told the acceleration of the step before (the latest a sensor
could know; zeros at ``t_0``).

:func:`simulate` validates its inputs once, then runs a loop of unchecked kernel calls that
writes preallocated arrays, and returns a frozen :class:`SimulationResult`. It mutates only the
controller (its estimates learn); :func:`run_trials` uses that to carry estimates from trial to
trial while the arm restarts at the start of the path.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, _as_real, check_choice, check_real, check_vector
from .._io import write_bytes_atomic
from ..control.base import Controller, ControllerState
from ..dynamics.arms import Arms, arms_of
from ..dynamics.interface import Dynamics
from ..trajectory.paths import MAX_SAMPLES
from ..trajectory.paths import Path as JointPath
from .engine import Trace, as_array_controller, run
from .integrators import INTEGRATORS

__all__ = [
    "VELOCITY_SOURCES",
    "Sensing",
    "SimulationDiverged",
    "SimulationResult",
    "SimulationSettings",
    "run_trials",
    "simulate",
]

VELOCITY_SOURCES = ("true", "differenced")
"""How the sensed velocity is formed: the plant's, or differenced sensed positions over the
control period (zero at the first update of a run)."""


class SimulationDiverged(RuntimeError):
    """The plant's state became non-finite or exploded; ``t`` (s) and ``joint`` (0-based) say
    when and where.

    Raised by :func:`simulate`, it also carries where the run stopped: ``q`` and ``qd`` (n,),
    the state at ``t``, and ``e`` (samples, n), the tracking errors ``q_d - q`` of the samples
    recorded before it (so a caller can report a diverged run's errors; ``None`` elsewhere).
    """

    def __init__(
        self,
        message: str,
        t: float,
        joint: int,
        q: FloatArray | None = None,
        qd: FloatArray | None = None,
        e: FloatArray | None = None,
    ) -> None:
        super().__init__(message)
        self.t, self.joint = t, joint
        self.q, self.qd, self.e = q, qd, e


@dataclass(frozen=True)
class Sensing:
    """What the controller measures.

    ================== ======== ==========================================================
    field              unit     meaning
    ================== ======== ==========================================================
    encoder_resolution rad      position quantum (``q`` rounded to a multiple); 0: exact
    velocity           --       ``"true"`` or ``"differenced"`` (``VELOCITY_SOURCES``)
    ================== ======== ==========================================================
    """

    encoder_resolution: float = 0.0
    velocity: str = "true"

    def __post_init__(self) -> None:
        check_real("Sensing.encoder_resolution", self.encoder_resolution, low=0.0)
        check_choice("Sensing.velocity", self.velocity, VELOCITY_SOURCES)

    @property
    def exact(self) -> bool:
        return self.encoder_resolution == 0.0 and self.velocity == "true"


@dataclass(frozen=True)
class SimulationSettings:
    """Settings of one run (thesis chapter 6 defaults).

    ============== ======== ==============================================================
    field          unit     meaning
    ============== ======== ==============================================================
    dt             s        plant step (thesis 1 ms); the controller period is a multiple;
                            at most the run's duration
    integrator     --       a name from :data:`~puma_pin.sim.integrators.INTEGRATORS`
    duration       s        length of the run; ``None``: the path's duration (thesis); it must
                            hold 2 controller updates or more (:func:`simulate` checks)
    torque_limit   N m      symmetric actuator limit, scalar or (n,); ``None``: none
    sensing        --       :class:`Sensing`; default exact positions and velocities
    divergence     rad, s   the run stops with :class:`SimulationDiverged` once ``|q|`` (rad)
                            or ``|qd|`` (rad/s) exceeds this on some joint
    ============== ======== ==============================================================
    """

    dt: float = 0.001
    integrator: str = "thesis"
    duration: float | None = None
    torque_limit: float | tuple[float, ...] | None = None
    sensing: Sensing = field(default_factory=Sensing)
    divergence: float = 1.0e3

    def __post_init__(self) -> None:
        check_real("SimulationSettings.dt", self.dt, low=0.0, strict=True)
        check_choice("SimulationSettings.integrator", self.integrator, INTEGRATORS)
        if self.duration is not None:
            check_real("SimulationSettings.duration", self.duration, low=0.0, strict=True)
            if self.dt > self.duration:
                raise ValueError(
                    f"SimulationSettings.dt ({self.dt:g} s) must not be longer than "
                    f"SimulationSettings.duration ({self.duration:g} s)"
                )
        if self.torque_limit is not None:
            want = "() or (n,)"
            lim = np.atleast_1d(
                _as_real("SimulationSettings.torque_limit", self.torque_limit, want)
            )
            if lim.ndim != 1 or len(lim) == 0 or not np.all(np.isfinite(lim)) or np.any(lim <= 0):
                raise ValueError(
                    "SimulationSettings.torque_limit must be a finite number > 0 or one per "
                    f"joint, got {self.torque_limit!r}"
                )
            object.__setattr__(
                self,
                "torque_limit",
                float(lim[0]) if np.ndim(self.torque_limit) == 0 else tuple(lim.tolist()),
            )
        if not isinstance(self.sensing, Sensing):
            raise TypeError(f"SimulationSettings.sensing must be Sensing, got {self.sensing!r}")
        check_real("SimulationSettings.divergence", self.divergence, low=0.0, strict=True)

    def to_dict(self) -> dict[str, Any]:
        """The settings as plain data (JSON-ready), as :meth:`from_dict` reads them.

        Returns
        -------
        dict of str to object
            Field name to value; ``sensing`` as a dict of its own fields.
        """
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SimulationSettings:
        """Settings from the plain data :meth:`to_dict` gives (a list is read as a tuple).

        Parameters
        ----------
        d : dict of str to object
            Field name to value; ``sensing`` a dict of :class:`Sensing`'s fields.

        Returns
        -------
        SimulationSettings
            Validated as any settings are.
        """
        d = dict(d)
        d["sensing"] = Sensing(**d.get("sensing", {}))
        if isinstance(d.get("torque_limit"), list):
            d["torque_limit"] = tuple(d["torque_limit"])
        return cls(**d)


@dataclass(frozen=True)
class SimulationResult:
    """One run: time series at the plant step, the reference, the controller's record.

    ================== ============ ======================================================
    field              shape        meaning
    ================== ============ ======================================================
    t                  (N+1,)       s
    q, qd, qdd         (N+1, n)     plant state and acceleration, rad, rad/s, rad/s^2
    tau                (N+1, n)     torque applied from ``t_k`` on (held), N m
    q_d, qd_d, qdd_d   (N+1, n)     the reference
    record_t           (K,)         times of the controller updates, s
    record             (K, m)       the controller's record after each update (estimates)
    record_names       m names      what the record's columns are
    controller         str          the controller's name
    final_state        --           the controller's state at the end (estimates)
    settings           --           the :class:`SimulationSettings`
    ================== ============ ======================================================
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    tau: FloatArray
    q_d: FloatArray
    qd_d: FloatArray
    qdd_d: FloatArray
    record_t: FloatArray
    record: FloatArray
    record_names: tuple[str, ...]
    controller: str
    final_state: ControllerState
    settings: SimulationSettings

    @property
    def e(self) -> FloatArray:
        """(N+1, n) position error ``q_d - q``, rad."""
        out: FloatArray = self.q_d - self.q
        return out

    @property
    def ed(self) -> FloatArray:
        """(N+1, n) velocity error ``qd_d - qd``, rad/s."""
        out: FloatArray = self.qd_d - self.qd
        return out

    _ARRAYS = ("t", "q", "qd", "qdd", "tau", "q_d", "qd_d", "qdd_d", "record_t", "record")

    def save(self, path: str | Path) -> Path:
        """Write the result as ``.npz`` (atomically); :meth:`load` reads it back.

        Parameters
        ----------
        path : str or pathlib.Path
            The file to write, named as given (``.npz`` by convention).

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        import io

        meta = {
            "record_names": list(self.record_names),
            "controller": self.controller,
            "settings": self.settings.to_dict(),
            "final_state": {k: v.tolist() for k, v in self.final_state.values.items()},
        }
        buf = io.BytesIO()
        np.savez_compressed(
            buf, **{k: getattr(self, k) for k in self._ARRAYS}, meta=np.array(json.dumps(meta))
        )
        target = Path(path)
        write_bytes_atomic(target, buf.getvalue())
        return target

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save`.

        Parameters
        ----------
        path : str or pathlib.Path
            An ``.npz`` file :meth:`save` wrote.

        Returns
        -------
        SimulationResult
            Equal to the one saved, field by field.
        """
        with np.load(Path(path), allow_pickle=False) as z:
            arrays = {k: z[k] for k in cls._ARRAYS}
            meta = json.loads(str(z["meta"]))
        return cls(
            **arrays,
            record_names=tuple(meta["record_names"]),
            controller=meta["controller"],
            final_state=ControllerState(
                {k: np.asarray(v, dtype=np.float64) for k, v in meta["final_state"].items()}
            ),
            settings=SimulationSettings.from_dict(meta["settings"]),
        )


def _steps_per_update(period: float, dt: float) -> int:
    m = round(period / dt)
    if m < 1 or abs(m * dt - period) > 1e-9 * period:
        raise ValueError(
            f"the controller's period ({period:g} s) must be a whole multiple of dt ({dt:g} s)"
        )
    return int(m)


def _check_start(
    s: SimulationSettings,
    progress: Callable[[float], None] | None,
    n: int,
    q0: ArrayLike | None,
    qd0: ArrayLike | None,
) -> None:
    """Refuse, by name, a start :func:`simulate` cannot make sense of (before any work)."""
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable or None, got {progress!r}")
    for name, x in (("q0", q0), ("qd0", qd0)):
        v = None if x is None else check_vector(name, x, n)
        if v is not None and not float(np.sqrt(np.sum(np.square(v / s.divergence)))) < 1.0:
            raise ValueError(
                f"{name} must lie within SimulationSettings.divergence (|{name}| < "
                f"{s.divergence:g}, as the run checks the state): the run would stop at once"
            )


@dataclass(frozen=True)
class _Grid:
    """A run's time grid and reference, from a path and the settings (validated)."""

    t: FloatArray
    reference: tuple[FloatArray, FloatArray, FloatArray]
    m: int
    limit: FloatArray | None


def _grid(path: JointPath, s: SimulationSettings, period: float, n: int) -> _Grid:
    """Check a run's path, settings and controller period against each other, once."""
    if not (hasattr(path, "duration") and callable(getattr(path, "evaluate", None))):
        raise TypeError(
            f"path must be a Path (with duration and evaluate), got {type(path).__name__}"
        )
    if s.duration is None:
        duration = check_real("path.duration", path.duration, low=0.0, strict=True)
        what = f"the path's duration ({duration:g} s)"
    else:
        duration, what = s.duration, f"SimulationSettings.duration ({s.duration:g} s)"
    if s.dt > duration:
        raise ValueError(f"SimulationSettings.dt ({s.dt:g} s) must not be longer than {what}")
    if duration / s.dt > MAX_SAMPLES:
        raise ValueError(
            f"SimulationSettings.dt ({s.dt:g} s) cuts {what} into more than MAX_SAMPLES = "
            f"{MAX_SAMPLES} steps"
        )
    m = _steps_per_update(period, s.dt)
    steps = max(1, round(duration / s.dt))
    updates = (steps + m - 1) // m
    if updates < 2:
        raise ValueError(
            f"a simulation needs at least 2 controller updates: {what} at the controller's "
            f"period ({period:g} s) gives {updates}; lengthen the run or shorten the period"
        )
    t: FloatArray = np.arange(steps + 1, dtype=np.float64) * s.dt
    q_d, qd_d, qdd_d = (np.ascontiguousarray(x) for x in path.evaluate(t))
    if q_d.shape != (steps + 1, n):
        raise ValueError(f"path has {q_d.shape[1]} joints, the plant {n}")
    limit = None
    if s.torque_limit is not None:
        lim = np.asarray(s.torque_limit, dtype=np.float64)
        if lim.ndim == 1 and lim.shape != (n,):
            raise ValueError(
                f"SimulationSettings.torque_limit must be one value or one per joint ({n}), "
                f"got {len(lim)} values"
            )
        limit = np.broadcast_to(lim, (n,)).copy()
    return _Grid(t, (q_d, qd_d, qdd_d), m, limit)


def _engine_run(
    plant: Arms,
    controller: Any,
    grid: _Grid,
    s: SimulationSettings,
    q0: FloatArray | None,
    qd0: FloatArray | None,
    keep: bool,
    progress: Callable[[float], None] | None,
) -> Trace:
    return run(
        plant,
        controller,
        grid.t,
        grid.reference,
        grid.m,
        dt=s.dt,
        integrator=s.integrator,
        q0=q0,
        qd0=qd0,
        torque_limit=grid.limit,
        encoder_resolution=s.sensing.encoder_resolution,
        differenced=s.sensing.velocity == "differenced",
        bound=s.divergence,
        keep=keep,
        progress=progress,
    )


_IMPLEMENTS: set[tuple[type, type]] = set()


def _implements(x: Any, protocol: type) -> bool:
    """``isinstance(x, protocol)``, remembered by class for the protocols' ``ArrayController``
    and backend classes (a runtime protocol check costs tens of microseconds a call)."""
    key = (type(x), protocol)
    if key in _IMPLEMENTS:
        return True
    ok = isinstance(x, protocol)
    if ok and type(x).__module__.startswith("puma_pin."):  # the library's classes only: a
        _IMPLEMENTS.add(key)  # user's object may gain or lose members
    return ok


def simulate(
    plant: Dynamics,
    controller: Controller,
    path: JointPath,
    settings: SimulationSettings | None = None,
    q0: ArrayLike | None = None,
    qd0: ArrayLike | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Simulate ``plant`` under ``controller`` tracking ``path``: the one-arm case of the
    closed-loop engine (``puma_pin.sim.engine``).

    Parameters
    ----------
    plant : Dynamics
        The true arm (the controller has its own model).
    controller : Controller
        Updated every ``controller.period``; :meth:`~Controller.begin_trial` is called first,
        so transient state starts afresh and learned estimates carry on.
    path : Path
        The reference; evaluated at every plant step.
    settings : SimulationSettings, optional
        Step, integrator, duration, limits, sensing; default the thesis's.
    q0, qd0 : (n,) float, optional
        Initial state; default the path's start (rad, rad/s).
    progress : callable, optional
        Called with the fraction done (0..1) about every 1 % of the run.

    Returns
    -------
    SimulationResult
        The run's time series at the plant step, the reference and the controller's record.

    Raises
    ------
    TypeError, ValueError
        Naming the argument, before the run: also a ``dt`` longer than the run, a run of fewer
        than 2 controller updates, a torque limit that is neither one value nor one per joint,
        or a ``q0`` or ``qd0`` beyond ``settings.divergence``.
    SimulationDiverged
        With the time and the joint, when the state leaves ``settings.divergence`` or stops
        being finite, or the plant's dynamics fail.

    Examples
    --------
    >>> from puma_pin import AKB86, PinocchioDynamics, thesis_path
    >>> from puma_pin.control.base import Gains
    >>> from puma_pin.control.computed_torque import ComputedTorque
    >>> plant, model = PinocchioDynamics(AKB86), PinocchioDynamics(AKB86)
    >>> res = simulate(plant, ComputedTorque(model, Gains.thesis()), thesis_path())
    >>> res.q.shape, round(float(np.degrees(np.abs(res.e).max())), 2)  # exact model, 5 ms hold
    ((501, 6), 0.2)
    """
    s = SimulationSettings() if settings is None else settings
    if not isinstance(s, SimulationSettings):
        raise TypeError(f"settings must be SimulationSettings, got {type(s).__name__}")
    if not _implements(plant, Dynamics):
        raise TypeError(f"plant must implement Dynamics, got {type(plant).__name__}")
    if not _implements(controller, Controller):
        raise TypeError(f"controller must implement Controller, got {type(controller).__name__}")
    n = plant.n
    if controller.n != n:
        raise ValueError(f"controller has {controller.n} joints, the plant {n}")
    _check_start(s, progress, n, q0, qd0)
    grid = _grid(path, s, controller.period, n)
    x0 = None if q0 is None else check_vector("q0", q0, n)[None].copy()
    v0 = None if qd0 is None else check_vector("qd0", qd0, n)[None].copy()
    law = as_array_controller([controller])
    tr = _engine_run(arms_of([plant]), law, grid, s, x0, v0, True, progress)
    assert tr.q is not None and tr.qd is not None and tr.qdd is not None and tr.tau is not None
    if tr.status[0] != 0:
        done = int(tr.samples[0])
        raise SimulationDiverged(
            tr.message[0],
            float(tr.stop_t[0]),
            int(tr.joint[0]),
            tr.q_end[0],
            tr.qd_end[0],
            tr.q_d[:done] - tr.q[0, :done],
        )
    return _arm_result(tr, 0, controller, controller.snapshot(), s)


def _arm_result(
    tr: Trace, i: int, controller: Any, state: ControllerState, s: SimulationSettings
) -> SimulationResult:
    """Arm ``i`` of an engine run kept with its time series, as a :class:`SimulationResult`
    (``controller`` names it and its record; ``state`` its controller state at the end)."""
    assert tr.q is not None and tr.qd is not None and tr.qdd is not None and tr.tau is not None
    names = tuple(controller.record_names)
    return SimulationResult(
        t=tr.t,
        q=tr.q[i],
        qd=tr.qd[i],
        qdd=tr.qdd[i],
        tau=tr.tau[i],
        q_d=tr.q_d,
        qd_d=tr.qd_d,
        qdd_d=tr.qdd_d,
        record_t=tr.t[:: tr.steps_per_update][: tr.record.shape[1]].copy(),
        record=tr.record[i, :, : len(names)].copy(),
        record_names=names,
        controller=controller.name,
        final_state=state,
        settings=s,
    )


def run_trials(
    trials: int,
    plant: Dynamics,
    controller: Controller,
    path: JointPath,
    settings: SimulationSettings | None = None,
    progress: Callable[[int, float], None] | None = None,
) -> list[SimulationResult]:
    """Repeated trials (thesis chapter 6): each starts at the path's start, the controller's
    learned state carries over from one trial to the next.

    The controller is :meth:`~Controller.reset` first, so trial 1 starts from its initial
    estimates.

    Parameters
    ----------
    trials : int
        Number of trials, >= 1.
    plant, controller, path, settings
        As :func:`simulate`.
    progress : callable, optional
        Called as ``progress(trial, fraction)`` with the 1-based trial number.

    Returns
    -------
    list of SimulationResult
        One per trial, in order.
    """
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be an integer >= 1, got {trials!r}")
    controller.reset()
    out = []
    for i in range(1, trials + 1):
        cb = None if progress is None else (lambda fr, i=i: progress(i, fr))
        out.append(simulate(plant, controller, path, settings, progress=cb))
    return out
