"""Monte Carlo robustness over parameter error: any controllers of the registry side by side.

Each sampled arm is the AKB86 arm (its explicit-model constants, optionally with a payload) with
its 28 inertial constants (I1..I23 less I19, Im1..Im6) perturbed, independently and uniformly:

* ``spread = S`` (a number): each constant times ``1 + S u``, ``u ~ U(-1, 1)`` (relative spread);
* ``spread = "akb86"``: each constant plus ``pm u``, ``pm`` the ± AKB86 quotes for it
  (:data:`~puma_pin.dynamics.explicit.QUOTED_AKB86`; labelled "AKB86 quoted ±").

Gravity constants stay exact. The controllers do not know the sample: each is built from
:data:`~puma_pin.control.registry.CONTROLLERS` on the nominal arm's explicit model (no payload)
with the thesis gains, except ``adaptive``, whose Im1..Im3 adapt within the sampling range
(``nominal (1 ± S)``, or ``nominal ± pm``), ``Gamma = diag(2, 2, 0.2)``. A controller that learns
(state kept from one trial to the next: estimates, adapted gains) runs ``trials`` trials with its
state carried over and the last is reported; one that learns nothing (PD, PID, computed torque)
runs once. Path, gains and integrator are the thesis's (chapter 6); the sensing is
``settings.sensing``.

The samples are drawn up front from ``seed``; the arms are then split into chunks, each a pure
function of its samples, run on any :class:`concurrent.futures.Executor` (local processes, a
Dask cluster's executor) or serially: the numbers do not depend on the executor or the chunk
size.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..control.adaptive import Adaptation, CraigAdaptive
from ..control.base import Controller, Gains
from ..control.registry import CONTROLLERS
from ..dynamics.arms import Arms
from ..dynamics.explicit import INERTIAL, NAMES, QUOTED_AKB86, ExplicitConstants, ExplicitDynamics
from ..model.parameters import AKB86
from ..sim.engine import as_array_controller
from ..sim.simulate import Sensing, SimulationSettings, _engine_run, _grid
from ..trajectory.paths import thesis_path

__all__ = [
    "DEFAULT_CONTROLLERS",
    "METHODS",
    "SPREAD_AKB86",
    "ControllerRuns",
    "RobustnessResult",
    "RobustnessSettings",
    "check_controllers",
    "run_robustness",
    "sample_constants",
    "summary_rows",
]

SPREAD_AKB86 = "akb86"
"""``spread`` value for AKB86's quoted ± (absolute) on each inertial constant."""

DEFAULT_CONTROLLERS = ("computed-torque", "adaptive")
"""The controllers compared by default: computed torque (5.7) and Craig's adaptive law."""

METHODS = ("auto", "compiled", "numpy")
"""How the arms run: on numba's compiled explicit kernels, on NumPy's, or ``auto`` (compiled
where numba is installed and not switched off)."""

_INERTIAL_INDEX = np.array([NAMES.index(n) for n in INERTIAL])
_ADAPTED = ("Im1", "Im2", "Im3")
_ADAPTED_INDEX = np.array([NAMES.index(n) for n in _ADAPTED])


@functools.cache
def _refusal(name: str) -> str:
    """Why controller ``name`` cannot run on the explicit model ("" if it can)."""
    try:
        CONTROLLERS[name](ExplicitDynamics.from_parameters(AKB86), Gains.thesis())
    except (TypeError, ValueError) as exc:
        return str(exc)
    return ""


def check_controllers(names: Sequence[str], what: str = "controllers") -> tuple[str, ...]:
    """``names`` as a tuple, once each checked: registry names, no repeats, and each able to
    run on the explicit model (``slotine-li`` needs a ``coriolis_matrix``: refused with it).

    >>> check_controllers(["pd", "mrac"])
    ('pd', 'mrac')
    """
    if isinstance(names, str) or not isinstance(names, Sequence) or not names:
        raise ValueError(f"{what} must be a non-empty sequence of controller names, got {names!r}")
    out = tuple(names)
    unknown = [n for n in out if not isinstance(n, str) or n not in CONTROLLERS]
    if unknown:
        raise ValueError(
            f"{what}: unknown {', '.join(map(repr, unknown))}; expected names among "
            f"{', '.join(n for n in sorted(CONTROLLERS) if not _refusal(n))}"
        )
    repeated = sorted({n for n in out if out.count(n) > 1})
    if repeated:
        raise ValueError(f"{what}: each controller once, got {', '.join(repeated)} repeated")
    for n in out:
        why = _refusal(n)
        if why:
            raise ValueError(f"{what}: {n!r} cannot run on the explicit model ({why})")
    return out


@dataclass(frozen=True)
class RobustnessSettings:
    """One Monte Carlo sweep.

    =========== ======== ===============================================================
    field       unit     meaning
    =========== ======== ===============================================================
    samples     --       number of sampled arms
    spread      1 or --  relative spread S >= 0 on the inertial constants, or ``"akb86"``
    seed        --       seed of the samples
    trials      --       trials of a controller that learns (state carried over); the last
                         is reported
    payload     kg       load on link 6 of every sampled arm (the controllers assume none)
    chunk       --       arms per task given to the executor
    method      --       ``METHODS``
    controllers --       registry names (``check_controllers``), one column each
    sensing     --       :class:`~puma_pin.sim.simulate.Sensing` of every run
    =========== ======== ===============================================================
    """

    samples: int = 1000
    spread: float | str = 0.1
    seed: int = 0
    trials: int = 5
    payload: float = 0.0
    chunk: int = 500
    method: str = "auto"
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    sensing: Sensing = field(default_factory=Sensing)

    def __post_init__(self) -> None:
        for name in ("samples", "trials", "chunk"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"RobustnessSettings.{name} must be an integer >= 1, got {v!r}")
        if isinstance(self.spread, str):
            if self.spread != SPREAD_AKB86:
                raise ValueError(
                    f"RobustnessSettings.spread must be a number >= 0 or {SPREAD_AKB86!r}, "
                    f"got {self.spread!r}"
                )
        elif not (np.isfinite(self.spread) and 0.0 <= self.spread < 1.0):
            raise ValueError(f"RobustnessSettings.spread must be in [0, 1), got {self.spread!r}")
        if not (np.isfinite(self.payload) and self.payload >= 0.0):
            raise ValueError(f"RobustnessSettings.payload must be >= 0 kg, got {self.payload!r}")
        if self.method not in METHODS:
            raise ValueError(f"RobustnessSettings.method must be one of {METHODS}, got "
                             f"{self.method!r}")  # fmt: skip
        names = check_controllers(self.controllers, "RobustnessSettings.controllers")
        object.__setattr__(self, "controllers", names)
        if not isinstance(self.sensing, Sensing):
            raise TypeError(f"RobustnessSettings.sensing must be Sensing, got {self.sensing!r}")

    @property
    def label(self) -> str:
        """How the parameter error is drawn, in words."""
        if self.spread == SPREAD_AKB86:
            return "AKB86 quoted ± on each inertial constant (uniform)"
        return f"±{float(self.spread):.0%} relative on each inertial constant (uniform)"


def _half_widths(nominal: FloatArray, spread: float | str) -> FloatArray:
    """(28,) the absolute half-width of each inertial constant's range."""
    if spread == SPREAD_AKB86:
        return np.array([QUOTED_AKB86[n][1] for n in INERTIAL])
    out: FloatArray = np.abs(nominal[_INERTIAL_INDEX]) * float(spread)
    return out


def sample_constants(settings: RobustnessSettings) -> tuple[FloatArray, FloatArray]:
    """(plants (N, 33), nominal (33,)): the sampled arms' constants and the controllers' model.

    >>> plants, nominal = sample_constants(RobustnessSettings(samples=3, spread=0.1, seed=1))
    >>> plants.shape, bool(np.all(np.abs(plants / nominal - 1.0) <= 0.1 + 1e-15))
    ((3, 33), True)
    """
    nominal = ExplicitConstants.from_parameters(AKB86).vector
    truth = ExplicitConstants.from_parameters(AKB86.with_payload(settings.payload)).vector
    u = np.random.default_rng(settings.seed).uniform(-1.0, 1.0, (settings.samples, len(INERTIAL)))
    plants = np.tile(truth, (settings.samples, 1))
    plants[:, _INERTIAL_INDEX] += u * _half_widths(truth, settings.spread)
    return plants, nominal


@dataclass(frozen=True)
class ControllerRuns:
    """One controller over the sampled arms (rad); ``status`` 0 where the arm ran to the end.

    ============ ========= ===========================================================
    field        shape     meaning
    ============ ========= ===========================================================
    name         --        the registry name
    trials       --        trials run (1 for a controller that learns nothing); the
                           numbers are the last's
    max_e        (N, 6)    max |e| over the run, rad
    final_e      (N, 6)    signed final e, rad
    status       (N,)      0 ran, 1 diverged, 2 its dynamics failed (in any trial)
    record_names (p,)      what the controller records (adaptive: Im1..Im3)
    record       (N, p)    its record after its last update (adaptive: the estimates,
                           kg m^2)
    ============ ========= ===========================================================
    """

    name: str
    trials: int
    max_e: FloatArray
    final_e: FloatArray
    status: np.ndarray[Any, Any]
    record_names: tuple[str, ...]
    record: FloatArray


@dataclass(frozen=True)
class RobustnessResult:
    """The sweep: the sampled constants ``plants`` (N, 33) and each controller's runs, in the
    order of ``settings.controllers`` (look-up by name: ``result["adaptive"]``)."""

    settings: RobustnessSettings
    plants: FloatArray
    runs: tuple[ControllerRuns, ...]

    def __getitem__(self, name: str) -> ControllerRuns:
        for r in self.runs:
            if r.name == name:
                return r
        raise KeyError(f"no controller {name!r} in this sweep; it has {self.settings.controllers}")

    @property
    def ok(self) -> np.ndarray[Any, Any]:
        """(N,) bool: arms where every controller ran to the end."""
        out: np.ndarray[Any, Any] = np.all([r.status == 0 for r in self.runs], axis=0)
        return out


def _controller(name: str, model: ExplicitDynamics, spread: float | str) -> Controller:
    """Controller ``name`` on ``model`` (the nominal arm) with the thesis gains."""
    gains = Gains.thesis()
    if name != "adaptive":
        return CONTROLLERS[name](model, gains)
    nominal = model.constants_table[0]
    im = nominal[_ADAPTED_INDEX]
    pm = _half_widths(nominal, spread)[[INERTIAL.index(n) for n in _ADAPTED]]
    return CraigAdaptive(model, gains, Adaptation(_ADAPTED, (2.0, 2.0, 0.2), im - pm, im + pm))


def _learns(c: Controller) -> bool:
    """Whether ``c`` keeps state from one trial to the next (as the study decides)."""
    return bool(set(c.snapshot().values) - set(getattr(c, "transient", ())))


def _runs(c: Controller, plant: Arms, trials: int, sim: SimulationSettings) -> dict[str, Any]:
    """``trials`` runs of ``plant``'s arms, each under its own copy of ``c``, the state carried
    from one trial to the next; an arm that stops leaves the later trials."""
    n = plant.arms
    grid = _grid(thesis_path(), sim, c.period, plant.n)
    law = as_array_controller([c] * n)  # one law over the arms (the states copied)
    p = len(c.record_names)
    max_e, final_e, record = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, p))
    status = np.zeros(n, dtype=np.int64)
    rows = np.arange(n)
    for _ in range(trials):
        tr = _engine_run(plant, law, grid, sim, None, None, False, None)
        max_e[rows], final_e[rows], status[rows] = tr.max_e, tr.final_e, tr.status
        last = np.clip((tr.samples - 1) // grid.m, 0, tr.record.shape[1] - 1)
        record[rows] = tr.record[np.arange(len(rows)), last]  # after each arm's last update
        keep = np.flatnonzero(tr.status == 0)
        if len(keep) == 0:
            break
        if len(keep) < len(rows):
            law, plant, rows = law.take(keep), plant.take(keep.tolist()), rows[keep]
    return {"max_e": max_e, "final_e": final_e, "status": status, "record": record}


def run_chunk(
    plants: FloatArray, nominal: FloatArray, settings: RobustnessSettings
) -> dict[str, dict[str, Any]]:
    """The sweep for some sampled arms, per controller (a task for an executor; a pure function
    of its input)."""
    compiled = None if settings.method == "auto" else settings.method == "compiled"
    model = ExplicitDynamics(nominal, compiled=compiled)
    plant = Arms([ExplicitDynamics(k, compiled=compiled).unchecked for k in plants])
    sim = SimulationSettings(sensing=settings.sensing)
    out = {}
    for name in settings.controllers:
        c = _controller(name, model, settings.spread)
        out[name] = _runs(c, plant, settings.trials if _learns(c) else 1, sim)
    return out


def run_robustness(
    settings: RobustnessSettings,
    executor: Executor | None = None,
    progress: Callable[[int], None] | None = None,
) -> RobustnessResult:
    """Run the sweep, chunk by chunk, on ``executor`` (``None``: here, serially).

    The result does not depend on the executor or the chunk size.

    Parameters
    ----------
    settings : RobustnessSettings
        The sweep: samples, spread, controllers, trials, chunk size.
    executor : concurrent.futures.Executor, optional
        Where the chunks run (threads, processes, a Dask client's executor).
    progress : callable, optional
        Called with the number of arms done as chunks complete (in any order).

    Returns
    -------
    RobustnessResult
        The sampled plants and, per controller, every arm's errors and status.
    """
    plants, nominal = sample_constants(settings)
    n, size = settings.samples, settings.chunk
    bounds = [(lo, min(lo + size, n)) for lo in range(0, n, size)]
    parts: dict[int, dict[str, dict[str, Any]]] = {}
    done = 0
    if executor is None:
        for lo, hi in bounds:
            parts[lo] = run_chunk(plants[lo:hi], nominal, settings)
            done += hi - lo
            if progress is not None:
                progress(done)
    else:
        from concurrent.futures import as_completed

        futures: dict[Future[dict[str, dict[str, Any]]], tuple[int, int]] = {
            executor.submit(run_chunk, plants[lo:hi], nominal, settings): (lo, hi)
            for lo, hi in bounds
        }
        for fut in as_completed(futures):
            lo, hi = futures[fut]
            parts[lo] = fut.result()
            done += hi - lo
            if progress is not None:
                progress(done)
    model = ExplicitDynamics(nominal)
    runs = []
    for name in settings.controllers:
        c = _controller(name, model, settings.spread)
        joined = {f: np.concatenate([parts[lo][name][f] for lo, _ in bounds])
                  for f in ("max_e", "final_e", "status", "record")}  # fmt: skip
        trials = settings.trials if _learns(c) else 1
        runs.append(ControllerRuns(name, trials, record_names=tuple(c.record_names), **joined))
    return RobustnessResult(settings=settings, plants=plants, runs=tuple(runs))


def summary_rows(result: RobustnessResult) -> list[dict[str, Any]]:
    """Per controller and joint, over the arms that ran under every controller: percentiles of
    max |e| and final e (degrees)."""
    rows = []
    ok = result.ok
    if not ok.any():
        raise ValueError("no sampled arm ran to the end under every controller")
    for run in result.runs:
        for j in range(6):
            m, f = np.degrees(run.max_e[ok, j]), np.degrees(run.final_e[ok, j])
            rows.append(
                {
                    "controller": run.name,
                    "joint": j + 1,
                    "max_median": float(np.median(m)),
                    "max_p95": float(np.percentile(m, 95)),
                    "max_worst": float(np.max(m)),
                    "final_p5": float(np.percentile(f, 5)),
                    "final_median": float(np.median(f)),
                    "final_p95": float(np.percentile(f, 95)),
                }
            )
    return rows
