"""Running the study: one scenario at a time, or all of them on any executor.

:func:`build` turns a :class:`~puma_pin.study.scenarios.Scenario` into a plant, the
non-adaptive and the adaptive controller (the scenario's scheme from :data:`SCHEMES`), the path
and the simulation settings;
:func:`run_scenario` runs the non-adaptive trial (trial 0) and the adaptive trials (1, 2, ...,
estimates carried over) and returns a frozen :class:`ScenarioResult` (a case of the controller
comparison: a :class:`ComparisonResult`); :func:`run_study` runs
many scenarios, on a ``concurrent.futures.Executor`` if given. Pure numerics: files and
figures are :mod:`puma_pin.report`'s, progress bars the command line's.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..control.adaptive import Adaptation, CraigAdaptive
from ..control.base import Controller, Gains
from ..control.computed_torque import ComputedTorque
from ..control.mrac import MRAC
from ..control.perturbation import GuoAngeles, LeeChung
from ..control.pid import PD, PID
from ..control.self_tuning import SelfTuning
from ..control.slotine_li import SlotineLi
from ..dynamics.arms import Arms
from ..dynamics.explicit import NAMES, QUOTED_AKB86, ExplicitConstants, ExplicitDynamics
from ..dynamics.interface import Dynamics
from ..dynamics.pinocchio_backend import PinocchioDynamics
from ..dynamics.recursive import NewtonEulerDynamics
from ..model.parameters import AKB86, PARAMETER_SETS, ArmParameters
from ..sim.engine import Mixed, as_array_controller
from ..sim.metrics import final_error, max_abs_error, rms_error
from ..sim.simulate import (
    Sensing,
    SimulationDiverged,
    SimulationResult,
    SimulationSettings,
    _arm_result,
    _engine_run,
    _grid,
)
from ..trajectory.paths import Path, ViaPath, thesis_path
from .scenarios import COMPARED, Scenario, scenario

__all__ = [
    "LOAD_PARAMETERS",
    "SCHEMES",
    "Basis",
    "ComparisonResult",
    "Divergence",
    "Result",
    "Run",
    "ScenarioResult",
    "Scheme",
    "Setup",
    "StudyResult",
    "build",
    "compared_controllers",
    "excitation_path",
    "run_scenario",
    "run_study",
]

IM = ("Im1", "Im2", "Im3")
IM_ALL = ("Im1", "Im2", "Im3", "Im4", "Im5", "Im6")
LOAD_PARAMETERS = ("m6", "MZ6")
"""The payload parameters the ``craig-load`` scheme adapts besides Im1..Im6: link 6's mass and
first moment along its axis (a load at link 6's centre of mass changes these, and the inertias
``XX6 = YY6`` about the joint by ``m rz6^2``, below the model's other errors)."""


def excitation_path(duration: float = 0.5, start: float = 0.1, end: float = 1.1) -> Path:
    """A path designed to excite the motor inertias: every joint ``start -> end -> start`` by
    two quintics, each half the duration (4x the thesis path's peak acceleration and 16x its
    integral of ``qdd^2``)."""
    points = np.array([np.full(6, start), np.full(6, end), np.full(6, start)])
    return ViaPath.through(points, [0.0, duration / 2.0, duration])


def _constants(params: ArmParameters, source: str) -> ExplicitConstants:
    """The explicit constants of ``params``: derived, or AKB86's quoted values where quoted
    (plus what ``params`` adds to AKB86, e.g. a payload's share)."""
    derived = ExplicitConstants.from_parameters(params)
    if source == "derived":
        return derived
    base = ExplicitConstants.from_parameters(AKB86)
    quoted = {n: QUOTED_AKB86[n][0] + derived[n] - base[n] for n in NAMES if n in QUOTED_AKB86}
    return derived.replace(**quoted)


def _model_constants(s: Scenario) -> ExplicitConstants:
    """The controller model's constants: +bias on every inertial constant, the model's load."""
    arm = PARAMETER_SETS[s.arm]
    loaded = _constants(arm.with_payload(s.model_payload), s.constants)
    if s.load_bias == "scaled" or s.model_payload == 0.0:
        return loaded.scaled(s.inertia_bias)
    bare = _constants(arm, s.constants)
    return ExplicitConstants.from_vector(
        bare.scaled(s.inertia_bias).vector + (loaded.vector - bare.vector)
    )


@dataclass(frozen=True)
class Setup:
    """What one scenario runs: the plant, both controllers, the path, the settings, and the
    adapted parameters with their truth, initial values and bounds."""

    plant: Any
    baseline: Controller
    adaptive: Controller
    path: Path
    settings: SimulationSettings
    parameters: tuple[str, ...]
    truth: FloatArray
    initial: FloatArray
    lower: FloatArray
    upper: FloatArray
    adaptive_name: str


def _biased(params: ArmParameters, bias: float) -> ArmParameters:
    """The link parameters whose explicit constants are ``scaled(bias)``: masses, inertias and
    motor inertias times ``1 + bias``, gravity divided by it (as ``build_model(..., bias)``)."""
    f = 1.0 + bias
    links = [
        replace(
            k,
            mass=f * k.mass,
            inertia=tuple(f * v for v in k.inertia),  # type: ignore[arg-type]  # six floats
            motor_inertia=f * k.motor_inertia,
        )
        for k in params.links
    ]
    return replace(params.with_links(links, f"inertia x {f:g}"), gravity=params.gravity / f)


@dataclass(frozen=True)
class Basis:
    """What every scheme builds on: the scenario, the plant's parameters and dynamics, the
    controller model's constants (:func:`_model_constants`), and the gains."""

    scenario: Scenario
    plant_params: ArmParameters
    plant: ExplicitDynamics
    constants: ExplicitConstants
    gains: Gains

    def bounds(self, truth: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The projection's bounds about ``truth``: ``truth (1 + bounds)``."""
        lo, hi = 1.0 + self.scenario.bounds[0], 1.0 + self.scenario.bounds[1]
        return truth * lo, truth * hi


@dataclass(frozen=True)
class Scheme:
    """What a scheme builds: the adaptive controller (its table name ``label``), the model the
    non-adaptive controller shares, and the adapted parameters' truth, start and bounds."""

    label: str
    adaptive: Controller
    model: ExplicitDynamics
    parameters: tuple[str, ...]
    truth: FloatArray
    initial: FloatArray
    lower: FloatArray
    upper: FloatArray


def _craig(b: Basis) -> Scheme:
    """Craig's scheme on the explicit model, adapting ``Scenario.adapted`` (Im1..Im3)."""
    s = b.scenario
    names = s.adapted
    truth = b.plant.parameters()[[NAMES.index(n) for n in names]]
    initial = (
        np.asarray(s.initial, dtype=np.float64)
        if s.initial is not None
        else truth * (1.0 + s.initial_bias)
    )
    lower, upper = b.bounds(truth)
    model = ExplicitDynamics(b.constants.replace(**dict(zip(names, initial.tolist(), strict=True))))
    adaptation = Adaptation(names, s.gamma, lower, upper, s.psi, s.acceleration)
    adaptive = CraigAdaptive(model, b.gains, adaptation, period=s.period)
    return Scheme("adaptive", adaptive, model, names, truth, initial, lower, upper)


def _pinocchio(
    b: Basis, im: tuple[str, ...]
) -> tuple[PinocchioDynamics, ExplicitDynamics, FloatArray, FloatArray]:
    """The Pinocchio controller model (the model's load, inertial parameters +bias) with the
    motor inertias ``im`` at their start, the explicit model with the same, the plant's
    Pinocchio parameters (the truth) and the start of ``im``."""
    s = b.scenario
    truth = PinocchioDynamics(b.plant_params).parameters()
    model = PinocchioDynamics(AKB86.with_payload(s.model_payload), inertia_bias=s.inertia_bias)
    theta = model.parameters()
    at = [model.parameter_names.index(p) for p in im]
    theta[at] = truth[at] * (1.0 + s.initial_bias) if s.initial is None else s.initial
    model = model.with_parameters(theta)
    start = theta[at]
    explicit = ExplicitDynamics(b.constants.replace(**dict(zip(im, start.tolist(), strict=True))))
    return model, explicit, truth, start


def _slotine_li(b: Basis) -> Scheme:
    """Slotine & Li's law adapting Im1..Im3 (no measured acceleration); its Gamma by the stated
    rule, Craig's gains divided by D^_ii at the start (his law has D^^-1)."""
    s = b.scenario
    model, explicit, theta, initial = _pinocchio(b, IM)
    truth = theta[[model.parameter_names.index(p) for p in IM]]
    lower, upper = b.bounds(truth)
    d = np.diag(model.mass_matrix(np.full(6, 0.1)))[: len(IM)]
    adaptation = Adaptation(IM, np.asarray(s.gamma) / d, lower, upper)
    adaptive = SlotineLi(model, b.gains, adaptation, period=s.period)
    return Scheme("slotine-li", adaptive, explicit, IM, truth, initial, lower, upper)


def _craig_load(b: Basis) -> Scheme:
    """Craig's scheme on the Pinocchio model adapting Im1..Im6 and the payload's m6, MZ6."""
    s = b.scenario
    model, explicit, theta, _ = _pinocchio(b, IM_ALL)
    names = (*IM_ALL, *LOAD_PARAMETERS)
    idx = [model.parameter_names.index(p) for p in names]
    truth, initial = theta[idx], model.parameters()[idx]
    lower, upper = b.bounds(truth[:6])
    lower = np.concatenate([lower, [0.0, -0.5]])  # m6 >= 0; |MZ6| <= 0.5 kg m
    upper = np.concatenate([upper, [5.0, 0.5]])
    adaptation = Adaptation(names, s.gamma, lower, upper, s.psi, s.acceleration)
    adaptive = CraigAdaptive(model, b.gains, adaptation, period=s.period)
    return Scheme("adaptive-load", adaptive, explicit, names, truth, initial, lower, upper)


SCHEMES: dict[str, Callable[[Basis], Scheme]] = {
    "craig": _craig,
    "craig-load": _craig_load,
    "slotine-li": _slotine_li,
    "comparison": _craig,
}
"""Every adaptive scheme by its name (:data:`~puma_pin.study.scenarios.SCHEME_NAMES`): each
builds its controller from a scenario's :class:`Basis`. A ``comparison`` scenario's plant, path
and settings are Craig's; its controllers are :func:`compared_controllers`'."""


def build(s: Scenario) -> Setup:
    """The plant, controllers, path and settings of a scenario (see :class:`Scenario`)."""
    plant_params = PARAMETER_SETS[s.arm].with_payload(s.payload)
    if s.friction:
        plant_params = plant_params.with_thesis_friction()
    if s.arm == "akb86":
        plant = ExplicitDynamics(
            _constants(plant_params, s.constants), plant_params.viscous, plant_params.coulomb
        )
    else:  # another set's own friction, asymmetric Coulomb included
        plant = ExplicitDynamics.from_parameters(plant_params)
    gains = Gains.thesis()
    scheme = SCHEMES[s.scheme](Basis(s, plant_params, plant, _model_constants(s), gains))
    baseline_model: Any = scheme.model
    if s.baseline_model == "newton_euler":
        if s.constants != "derived" or s.model_payload or s.scheme != "craig":
            raise ValueError("baseline_model 'newton_euler' supports the derived, unloaded model")
        im_values = dict(zip(scheme.parameters, scheme.initial.tolist(), strict=True))
        params = _biased(AKB86, s.inertia_bias)
        links = [
            replace(k, motor_inertia=im_values.get(f"Im{i + 1}", k.motor_inertia))
            for i, k in enumerate(params.links)
        ]
        baseline_model = NewtonEulerDynamics(params.with_links(links, "initial Im"))
    baseline = ComputedTorque(baseline_model, gains, period=s.period)
    path: Path = (
        thesis_path(s.path_duration) if s.path == "quintic" else excitation_path(s.path_duration)
    )
    sensing = (
        Sensing(s.encoder_resolution, "differenced") if s.encoder_resolution > 0 else Sensing()
    )
    settings = SimulationSettings(integrator=s.integrator, duration=s.trial_length, sensing=sensing)
    return Setup(
        plant, baseline, scheme.adaptive, path, settings, scheme.parameters, scheme.truth,
        scheme.initial, scheme.lower, scheme.upper, scheme.label,
    )  # fmt: skip


@dataclass(frozen=True)
class Divergence:
    """A trial that diverged: the controller, the trial, and where the simulator stopped it
    (``t`` s, ``joint`` 1-based) with its message."""

    controller: str
    trial: int
    t: float
    joint: int
    message: str


def compared_controllers(s: Scenario) -> dict[str, Controller]:
    """Every controller of :data:`~puma_pin.study.scenarios.COMPARED` for scenario ``s``.

    Each gets the same controller model, the scenario's (the explicit model, inertial
    constants +10 %, the model's load), and the thesis's kp = 100, kv = 20 read as the target
    closed loop ``s^2 + kv s + kp``. The rules fixing what the papers leave open:

    * PD and PID are torque gains, so the closed loop is matched on the model's effective
      inertia at the path's start: PD ``(kp, kv) D^_ii`` (a double pole at -10), PID ``(3 w^2,
      3 w, w^3) D^_ii`` with ``w = 10`` (a triple pole at -10), both with the model's gravity
      torque (PID's integral clamped at 20 N m);
    * computed torque and Craig's scheme as the thesis scenario (Craig's Gamma is the case's);
      Slotine & Li's as the ``no-acceleration`` extension's rule;
    * MRAC, STR, LPAC and its PD variant with the defaults of their modules (each module
      states its rule).
    """
    base = build(s.with_(scheme="craig"))
    if not isinstance(base.baseline, ComputedTorque):  # pragma: no cover - build makes one
        raise TypeError("the scenario's baseline must be computed torque")
    model: Dynamics = base.baseline.model
    gains, period = Gains.thesis(), s.period
    d = np.diag(model.mass_matrix(np.full(6, 0.1)))
    w = np.sqrt(gains.kp)
    out: dict[str, Controller] = {
        "pd": PD(Gains(gains.kp * d, gains.kv * d), model, period),
        "pid": PID(Gains(3 * w**2 * d, 3 * w * d, w**3 * d), 20.0, model, period),
        "computed-torque": base.baseline,
        "adaptive": base.adaptive,
        "mrac": MRAC(model, gains, period=period),
        "str": SelfTuning(model, gains, period=period),
        "lpac": LeeChung(model, gains, period=period),
        "lpac-pd": GuoAngeles(model, gains, period=period),
        "slotine-li": build(s.with_(scheme="slotine-li")).adaptive,
    }
    return out


@dataclass(frozen=True)
class Run:
    """One trial: the controller's name (table column ``controller``), its number, the result."""

    controller: str
    trial: int
    result: SimulationResult

    @property
    def max_abs_deg(self) -> FloatArray:
        return np.degrees(max_abs_error(self.result))

    @property
    def final_deg(self) -> FloatArray:
        return np.degrees(final_error(self.result))

    @property
    def rms_deg(self) -> FloatArray:
        return np.degrees(rms_error(self.result))


@dataclass(frozen=True)
class _Trials:
    """What both kinds of result hold: the scenario, its trials and the time they took."""

    scenario: Scenario
    runs: tuple[Run, ...]
    seconds: float

    @property
    def key(self) -> tuple[str, str]:
        return self.scenario.name, self.scenario.variant

    def of(self, controller: str) -> tuple[Run, ...]:
        """The runs of one controller, in trial order."""
        return tuple(run for run in self.runs if run.controller == controller)

    def table_rows(self) -> list[dict[str, Any]]:
        """Rows of ``table.csv`` (columns in the README): one per controller, trial and joint."""
        rows = []
        for run in self.runs:
            for j, (mx, fi, rms) in enumerate(
                zip(run.max_abs_deg, run.final_deg, run.rms_deg, strict=True)
            ):
                rows.append(
                    {
                        "scenario": self.scenario.name,
                        "variant": self.scenario.variant,
                        "controller": run.controller,
                        "trial": run.trial,
                        "joint": j + 1,
                        "max_abs_e_deg": float(mx),
                        "final_e_deg": float(fi),
                        "rms_e_deg": float(rms),
                    }
                )
        return rows

    def estimate_rows(self) -> list[dict[str, Any]]:
        """Rows of ``estimates.csv``: the adapted parameters at the end of each trial."""
        return []


@dataclass(frozen=True)
class ScenarioResult(_Trials):
    """An adaptive scenario's trials -- the non-adaptive run (trial 0), then the adaptive
    trials from 1 on -- and the adapted parameters' truth, initial values and bounds."""

    parameters: tuple[str, ...]
    truth: FloatArray
    initial: FloatArray
    lower: FloatArray
    upper: FloatArray

    @property
    def baseline(self) -> Run:
        """The non-adaptive run (trial 0)."""
        return self.runs[0]

    @property
    def adaptive(self) -> tuple[Run, ...]:
        """The adaptive trials, 1, 2, ..."""
        return self.runs[1:]

    def estimates(self) -> FloatArray:
        """The estimates trial by trial.

        Returns
        -------
        (trials + 1, p) float ndarray
            The initial estimates, then each adaptive trial's final ones, in ``parameters``
            order (SI units).
        """
        return np.array([self.initial, *(r.result.record[-1] for r in self.adaptive)])

    def estimate_rows(self) -> list[dict[str, Any]]:
        """The estimates as table rows (``estimates.csv``).

        Returns
        -------
        list of dict
            One per trial and parameter: ``scenario``, ``variant``, ``trial``, ``parameter``,
            ``value``, ``lower`` and ``upper``.
        """
        rows = []
        for trial, values in enumerate(self.estimates()):
            for name, v, lo, hi in zip(
                self.parameters, values, self.lower, self.upper, strict=True
            ):
                rows.append(
                    {
                        "scenario": self.scenario.name,
                        "variant": self.scenario.variant,
                        "trial": trial,
                        "parameter": name,
                        "value": float(v),
                        "lower": float(lo),
                        "upper": float(hi),
                    }
                )
        return rows


@dataclass(frozen=True)
class ComparisonResult(_Trials):
    """A case of the ``controllers`` family: every compared controller's trials (trial 0 for
    the controllers that learn nothing from trial to trial, trials 1..N for the others), the
    runs that diverged and the cost of an update."""

    diverged: tuple[Divergence, ...] = ()
    """Runs that stopped with :class:`~puma_pin.sim.simulate.SimulationDiverged` (a diverged
    controller's later trials are not run)."""
    update_us: tuple[tuple[str, float], ...] = ()
    """(controller, mean wall-clock cost of one ``update`` in microseconds, measured in this
    run); timings, so never in ``results.json``."""


Result = ScenarioResult | ComparisonResult
"""A scenario's result: an adaptive scenario's or a case of the controller comparison."""


def run_scenario(
    name: str | Scenario,
    variant: str = "thesis",
    progress: Callable[[int, float], None] | None = None,
    **overrides: Any,
) -> Result:
    """Run one scenario: the non-adaptive trial 0, then ``trials`` adaptive trials.

    Parameters
    ----------
    name : str or Scenario
        A scenario name (with ``variant``) or a :class:`~puma_pin.study.scenarios.Scenario` itself.
    variant : str
        ``"thesis"``, an extension's variant, or a sensitivity variant's name.
    progress : callable, optional
        ``progress(trial, fraction)``; trial 0 is the non-adaptive run.
    **overrides
        Scenario fields to change, e.g. ``trials=2``.

    Returns
    -------
    ScenarioResult or ComparisonResult
        The runs (with their time series), the estimates and the timings.

    Examples
    --------
    >>> r = run_scenario("no-load", trials=1)
    >>> [(run.controller, run.trial) for run in r.runs]
    [('computed-torque', 0), ('adaptive', 1)]
    """
    s = (
        name.with_(**overrides)
        if isinstance(name, Scenario)
        else scenario(name, variant, **overrides)
    )
    return _run_batch([s], progress)[0]


# -- the study on the engine: runs that share a path, settings and a controller class go through
# -- it together, as the arms of one batch (each arm its own plant, controller and state) -------
@dataclass
class _Job:
    """The trials of one controller in one scenario: a row of a batch."""

    scenario: int
    label: str  # Run.controller
    plant: Any
    controller: Any
    path: Path
    settings: SimulationSettings
    trials: tuple[int, ...]  # the trial numbers, in order: (0,) or (1, ..., T)
    record_divergence: bool  # the controllers family: a diverged run is a result, not an error


def _jobs(index: int, s: Scenario, setup: Setup) -> list[_Job]:
    adaptive = tuple(range(1, s.trials + 1))
    if s.scheme != "comparison":
        return [
            _Job(index, "computed-torque", setup.plant, setup.baseline, setup.path,
                 setup.settings, (0,), False),
            _Job(index, setup.adaptive_name, setup.plant, setup.adaptive, setup.path,
                 setup.settings, adaptive, False),
        ]  # fmt: skip
    out = []
    for name, c in compared_controllers(s).items():
        # a controller that learns nothing from trial to trial (PD, PID, computed torque) runs
        # once, as trial 0 (the non-adaptive run, as elsewhere); the others trials 1..N
        learned = set(c.snapshot().values) - set(getattr(c, "transient", ()))
        trials = adaptive if learned else (0,)
        out.append(_Job(index, name, setup.plant, c, setup.path, setup.settings, trials, True))
    return out


def _grid_key(job: _Job, grid: Any) -> tuple[Any, ...]:
    """Jobs with equal keys step their plants as the arms of one batch."""
    reference = b"".join(x.tobytes() for x in grid.reference)
    kernel = job.plant.unchecked  # plants of one kind: one kernel of N arms where it pays
    kind = (type(kernel).__name__, kernel.parameter_table().shape[1])
    return (job.controller.n, job.controller.period, job.settings, reference, kind)


def _law_key(job: _Job) -> tuple[Any, ...]:
    """Jobs of a batch with equal keys share one controller law over their rows."""
    c = job.controller
    structure = tuple(repr(getattr(c, a)) for a in getattr(c, "shared", ()))
    models = tuple(getattr(c, m) is None for m in getattr(c, "models", ()))
    return (type(c).__name__, structure, models)


def _run_group(
    jobs: list[_Job], grid: Any
) -> tuple[dict[int, list[Run]], dict[int, Divergence], dict[int, float]]:
    """Run the jobs' trials as the arms of one batch: trial r of every job at once (a job with
    fewer trials, or whose run diverged, leaves the batch), the plants in one batch and each
    kind of controller's law over its own rows. Returns each job's runs, its divergence and
    its law's mean time per update (us, over every arm and update of that law)."""
    laws: dict[tuple[Any, ...], list[int]] = {}
    for i, job in enumerate(jobs):
        laws.setdefault(_law_key(job), []).append(i)
    members = list(laws.values())
    order = [i for m in members for i in m]  # the batch's arms, grouped by law
    parts = [as_array_controller([jobs[i].controller for i in m]) for m in members]
    index, start = [], 0
    for m in members:
        index.append(np.arange(start, start + len(m)))
        start += len(m)
    label_of = {i: g for g, m in enumerate(members) for i in m}
    law = Mixed(parts, index, list(range(len(members))))
    plant = Arms([jobs[i].plant.unchecked for i in order])
    rows = order  # job numbers of the batch's arms
    runs: dict[int, list[Run]] = {i: [] for i in rows}
    diverged: dict[int, Divergence] = {}
    updates = dict.fromkeys(range(len(members)), 0)
    s = jobs[0].settings
    for r in range(max(len(j.trials) for j in jobs)):
        want = [i for i in rows if len(jobs[i].trials) > r and i not in diverged]
        if not want:
            break
        if want != rows:
            keep = np.array([rows.index(i) for i in want])
            law, plant, rows = law.take(keep), plant.take(keep), want
        tr = _engine_run(plant, law, grid, s, None, None, True, None)
        for pos, i in enumerate(rows):
            job, trial = jobs[i], jobs[i].trials[r]
            updates[label_of[i]] += max(1, -(-int(tr.samples[pos]) // grid.m))
            if tr.status[pos] == 0:
                result = _arm_result(tr, pos, job.controller, law.arm(pos), job.settings)
                runs[i].append(Run(job.label, trial, result))
                continue
            if not job.record_divergence:
                done = int(tr.samples[pos])
                assert tr.q is not None
                raise SimulationDiverged(
                    tr.message[pos], float(tr.stop_t[pos]), int(tr.joint[pos]),
                    tr.q_end[pos], tr.qd_end[pos], tr.q_d[:done] - tr.q[pos, :done],
                )  # fmt: skip
            diverged[i] = Divergence(
                job.label, trial, float(tr.stop_t[pos]), int(tr.joint[pos]) + 1, tr.message[pos]
            )
    seconds = law.seconds
    us = {i: 1e6 * seconds[label_of[i]] / max(1, updates[label_of[i]]) for i in order}
    return runs, diverged, us


def _run_batch(
    scenarios: Sequence[Scenario], progress: Callable[[int, float], None] | None = None
) -> list[Result]:
    """Every scenario's runs, grouped into batches on the engine, as scenario results."""
    start = time.perf_counter()
    setups = [build(s) for s in scenarios]
    jobs = [j for i, (s, setup) in enumerate(zip(scenarios, setups, strict=True))
            for j in _jobs(i, s, setup)]  # fmt: skip
    groups: dict[tuple[Any, ...], tuple[Any, list[int]]] = {}
    for k, job in enumerate(jobs):
        grid = _grid(job.path, job.settings, job.controller.period, job.plant.n)
        groups.setdefault(_grid_key(job, grid), (grid, []))[1].append(k)
    runs: dict[int, list[Run]] = {}
    diverged: dict[int, Divergence] = {}
    us: dict[int, float] = {}
    for done, (grid, members) in enumerate(groups.values()):
        r, d, c = _run_group([jobs[k] for k in members], grid)
        for pos, k in enumerate(members):
            runs[k] = r[pos]
            if pos in d:
                diverged[k] = d[pos]
            us[k] = c[pos]
        if progress is not None:
            progress(0, (done + 1) / len(groups))
    share = (time.perf_counter() - start) / max(1, len(scenarios))
    out: list[Result] = []
    for i, (s, p) in enumerate(zip(scenarios, setups, strict=True)):
        mine = [k for k, job in enumerate(jobs) if job.scenario == i]
        found = tuple(run for k in mine for run in runs[k])
        if s.scheme == "comparison":
            lost = tuple(diverged[k] for k in mine if k in diverged)
            costs = tuple((jobs[k].label, us[k]) for k in mine)
            out.append(ComparisonResult(s, found, share, lost, costs))
        else:
            bounds = (p.truth, p.initial, p.lower, p.upper)
            out.append(ScenarioResult(s, found, share, p.parameters, *bounds))
    return out


@dataclass(frozen=True)
class StudyResult:
    """Every scenario's result, in the order asked for; look-up by (name, variant)."""

    results: tuple[Result, ...]

    def __getitem__(self, key: tuple[str, str]) -> Result:
        for r in self.results:
            if r.key == key:
                return r
        raise KeyError(f"no result for scenario {key[0]!r}, variant {key[1]!r}")

    def get(self, name: str, variant: str = "thesis") -> ScenarioResult | None:
        """The adaptive scenario ``(name, variant)``, if it ran.

        Parameters
        ----------
        name : str
            A scenario name, e.g. ``"full-load"``.
        variant : str
            ``"thesis"`` or another variant's name.

        Returns
        -------
        ScenarioResult or None
            None if the study did not run it.
        """
        return next((r for r in self.scenarios if r.key == (name, variant)), None)

    def comparison(self, name: str, variant: str) -> ComparisonResult | None:
        """The comparison case ``(name, variant)``, if it ran.

        Parameters
        ----------
        name : str
            A case of the controller comparison.
        variant : str
            Its variant.

        Returns
        -------
        ComparisonResult or None
            None if the study did not run it.
        """
        return next((r for r in self.comparisons if r.key == (name, variant)), None)

    @property
    def scenarios(self) -> tuple[ScenarioResult, ...]:
        """The adaptive scenarios' results, in order."""
        return tuple(r for r in self.results if isinstance(r, ScenarioResult))

    @property
    def comparisons(self) -> tuple[ComparisonResult, ...]:
        """The controller comparison's cases, in order."""
        return tuple(r for r in self.results if isinstance(r, ComparisonResult))

    @property
    def seconds(self) -> float:
        return sum(r.seconds for r in self.results)


def _run_specs(specs: Sequence[tuple[str, str, dict[str, Any]]]) -> list[Result]:
    """A task for an executor: some scenarios, batched (a pure function of its input)."""
    return _run_batch([scenario(name, variant, **o) for name, variant, o in specs])


def run_study(
    specs: Sequence[tuple[str, str]],
    executor: Executor | None = None,
    progress: Callable[[Result], None] | None = None,
    **overrides: Any,
) -> StudyResult:
    """Run scenarios ``(name, variant)``, serially or on ``executor`` (threads, processes, a
    Dask client's executor, ...); the result is the same, in the order of ``specs``.

    The runs go through the closed-loop engine in batches: runs that share a path, settings
    and a controller class are the arms of one batch (each arm computed from its own plant,
    controller and state only, so a batch's numbers do not depend on which runs share it). On
    an executor each batch's scenarios are one task, the costliest first.

    Parameters
    ----------
    specs : sequence of (str, str)
        ``(name, variant)`` of each scenario, e.g. ``[("full-load", "thesis")]``.
    executor : concurrent.futures.Executor, optional
        Where to run; default here, serially.
    progress : callable, optional
        Called with each scenario's result as it is ready.
    **overrides
        Scenario fields applied to every scenario (e.g. ``trials=2`` for a reduced run; a
        scenario keeps fewer trials if it has).

    Returns
    -------
    StudyResult
        The results, in the order of ``specs``.
    """
    tasks = []
    for name, variant in specs:
        s = scenario(name, variant)
        o = dict(overrides)
        if "trials" in o:
            o["trials"] = min(o["trials"], s.trials)
        tasks.append((name, variant, o))
    if executor is None:
        results = _run_specs(tasks)
        if progress is not None:
            for r in results:
                progress(r)
        return StudyResult(tuple(results))
    by_spec: dict[int, Result] = {}
    futures = {executor.submit(_run_specs, [tasks[i] for i in t]): t for t in _deal(tasks)}
    for f in as_completed(futures):
        for i, r in zip(futures[f], f.result(), strict=True):
            by_spec[i] = r
            if progress is not None:
                progress(r)
    return StudyResult(tuple(by_spec[i] for i in range(len(tasks))))


def _batch_key(s: Scenario) -> tuple[Any, ...]:
    """What the runs of a batch share (as :func:`_grid_key` reads it from the built runs): the
    path, the trial's length, the controller's period, the integrator, the sensing and the arm's
    parameter set (its kernel's table)."""
    return (s.path, s.path_duration, s.trial_length, s.period, s.integrator,
            s.encoder_resolution, s.arm)  # fmt: skip


_STAGES = {"rk4": 4}
"""Plant evaluations per step of an integrator (1 unless listed)."""


def _cost(s: Scenario) -> float:
    """A scenario's share of its batch's work, for ordering the tasks only (a rough measure):
    per trial and controller, the plant's evaluations (steps at ``dt``, times the
    integrator's stages) and the law's updates (worth about five evaluations: an adaptive
    law's regressor and estimate)."""
    length = s.path_duration if s.trial_length is None else s.trial_length
    steps = length / SimulationSettings.dt * _STAGES.get(s.integrator, 1)
    laws = len(COMPARED) if s.scheme == "comparison" else 2
    return (steps + 5.0 * length / s.period) * (s.trials + 1) * laws


def _deal(tasks: Sequence[tuple[str, str, dict[str, Any]]]) -> list[list[int]]:
    """The executor's tasks: the specs of each batch together (a batch's cost per step is shared
    by its arms, so it is never split across workers), the costliest batch first, so that the
    workers that finish early take the smaller ones."""
    batches: dict[tuple[Any, ...], list[int]] = {}
    cost: dict[tuple[Any, ...], float] = {}
    for i, (name, variant, o) in enumerate(tasks):
        s = scenario(name, variant, **o)
        key = _batch_key(s)
        batches.setdefault(key, []).append(i)
        cost[key] = cost.get(key, 0.0) + _cost(s)
    return [batches[k] for k in sorted(batches, key=lambda k: -cost[k])]
