"""The study beyond the thesis, analysed: what each extension compares, and its numbers.

The report formats what this module computes and never names a scenario itself:

* load estimation: the thesis's Im1-Im3 scheme against Craig's scheme adapting the payload
  too, per load case, and its goal (:data:`GOAL_DEG` on every joint by trial
  :data:`GOAL_TRIAL` at :data:`GOAL_CASE`);
* adaptation without measured acceleration: per case, Craig's scheme with measured and with
  differenced acceleration, and Slotine & Li's law;
* persistent excitation: per path, the excitation of ``int W^T W dt`` and how close the
  estimates come (the first trial within :data:`WITHIN` of the truth);
* offline identification (:func:`identification`, beside the convergence scenario): the base
  parameters and Im1..Im6 identified from simulated measurements on the thesis's quintic path
  and on an optimised Fourier path, beside the chapter's adaptive estimates, and which path
  identifies better (:func:`better_path`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import FloatArray
from ..dynamics.pinocchio_backend import PinocchioDynamics
from ..identify import (
    WELL_IDENTIFIED,
    BaseParameters,
    Limits,
    base_parameters,
    filter_measurements,
    observation,
    optimise_excitation,
    simulate_measurements,
    stacked_regressor,
    wls,
)
from ..identify.base import RANK_TOLERANCE
from ..model.parameters import AKB86
from ..trajectory.paths import Path, thesis_path
from .findings import excitation_gramian
from .run import ScenarioResult, StudyResult
from .scenarios import (
    CONVERGENCE,
    CRAIG_DIFFERENCED,
    EXCITATION,
    FULL_LOAD,
    LOAD_ESTIMATION,
    NO_ACCELERATION,
    NO_ACCELERATION_CASES,
    SLOTINE_LI,
    THESIS,
    THESIS_SCENARIOS,
    no_acceleration_variant,
    scenarios_named,
)

__all__ = [
    "BETTER_RULE",
    "CONDITION_SAMPLES",
    "FOURIER",
    "GOAL_CASE",
    "GOAL_DEG",
    "GOAL_TRIAL",
    "IDENTIFICATION",
    "QUINTIC",
    "WELL_IDENTIFIED",
    "WITHIN",
    "Adapted",
    "Excitation",
    "IdentificationSettings",
    "Identified",
    "Line",
    "OfflineIdentification",
    "better_path",
    "excitation",
    "goal_met",
    "identification",
    "load_estimation",
    "no_acceleration",
    "offline_identification",
    "worst_final",
]

GOAL_DEG = 0.5
"""Load estimation's goal: the final error under this on every joint, deg ..."""
GOAL_TRIAL = 5
"""... by this trial ..."""
GOAL_CASE = FULL_LOAD
"""... in this load case."""
WITHIN = 0.05
"""Persistent excitation: an estimate "within" the truth is within this fraction of it."""


@dataclass(frozen=True)
class Line:
    """One line of an extension's comparison: the case, the scheme's label in a table and in
    a figure, and the result."""

    case: str
    label: str
    short: str
    result: ScenarioResult


def worst_final(r: ScenarioResult, trial: int) -> float:
    """The largest ``|final e|`` over the six joints in adaptive trial ``trial`` (the last
    trial if the run has fewer), deg."""
    return float(np.max(np.abs(r.adaptive[min(trial, len(r.adaptive)) - 1].final_deg)))


def load_estimation(study: StudyResult) -> list[Line]:
    """Per load case with both runs present: the thesis's scheme, then load estimation."""
    out = []
    for s in scenarios_named(LOAD_ESTIMATION):
        case = s.variant
        thesis, est = study.get(case), study.get(LOAD_ESTIMATION, case)
        if thesis is None or est is None:
            continue
        out.append(Line(case, "Im1-Im3 (thesis)", "Im1-Im3 (thesis)", thesis))
        out.append(Line(case, "Im1-Im6, m6, MZ6", "Im1-Im6 + m6, MZ6", est))
    return out


def goal_met(study: StudyResult) -> bool | None:
    """Whether load estimation meets its goal (``None``: its run at :data:`GOAL_CASE` is
    missing); a run with fewer than :data:`GOAL_TRIAL` trials does not."""
    r = study.get(LOAD_ESTIMATION, GOAL_CASE)
    if r is None:
        return None
    return len(r.adaptive) >= GOAL_TRIAL and worst_final(r, GOAL_TRIAL) < GOAL_DEG


_WAYS = (
    (None, "Craig, measured acceleration", "Craig, measured qdd"),
    (CRAIG_DIFFERENCED, "Craig, differenced 1e-4 rad encoder", "Craig, differenced encoder"),
    (SLOTINE_LI, "Slotine & Li (no acceleration)", "Slotine & Li"),
)
"""(the ``no-acceleration`` way, or ``None`` for the thesis scenario; table and figure label)."""


def no_acceleration(study: StudyResult) -> dict[str, list[Line]]:
    """Per case of the extension: the runs present, Craig's with measured acceleration (the
    thesis scenario) first."""
    out: dict[str, list[Line]] = {}
    for case in NO_ACCELERATION_CASES:
        out[case] = []
        for way, label, short in _WAYS:
            r = (
                study.get(case)
                if way is None
                else study.get(NO_ACCELERATION, no_acceleration_variant(case, way))
            )
            if r is not None:
                out[case].append(Line(case, label, short, r))
    return out


@dataclass(frozen=True)
class Excitation:
    """One path of the excitation extension: the result, the smallest eigenvalue and the
    condition number of ``int W^T W dt`` (rad^2/s^3, 1), the largest relative error of the
    estimates after each trial (%, trial 0 the initial one), and the first trial within
    :data:`WITHIN` (``None``: none)."""

    result: ScenarioResult
    smallest: float
    condition: float
    errors_pct: FloatArray
    first_within: int | None


def excitation(study: StudyResult) -> list[Excitation]:
    """Every path of the excitation extension that ran, in order."""
    keys = {(s.name, s.variant) for s in scenarios_named(EXCITATION)}
    out = []
    for r in study.scenarios:
        if r.key not in keys:
            continue
        eig = np.linalg.eigvalsh(excitation_gramian(r))
        err = np.max(np.abs(r.estimates() - r.truth) / r.truth, axis=1) * 100
        within = next((i for i, e in enumerate(err) if e < 100 * WITHIN), None)
        out.append(Excitation(r, float(eig[0]), float(eig[-1] / eig[0]), err, within))
    return out


# -- offline identification ------------------------------------------------------------------
@dataclass(frozen=True)
class IdentificationSettings:
    """How the identification extension measures (every number a stated choice).

    ============ ======= ==================================================================
    field        unit    meaning
    ============ ======= ==================================================================
    record       s       each record's length: the same for both paths (the same
                         experiment time)
    lead         s       at rest before the motion (and, for the Fourier path, after it):
                         the filters' start-up at the record's ends falls on it
    harmonics    --      the Fourier path's harmonics (its period ``record - 2 lead``)
    samples      --      states of its condition number while optimising
    maxiter      --      SLSQP iterations of the optimisation
    cutoff       Hz      the position filter
    factor       --      decimation (1 kHz to 100 Hz)
    speed        rad/s   equations slower than this dropped (near a velocity reversal, or
                         at rest, the friction is not ``coulomb sign(qd)``)
    encoder      rad     encoder resolution
    torque_noise --      torque noise, fraction of each joint's torque range
    bias         --      the controller's model: AKB86 with inertial constants ``1 + bias``
                         (the thesis's +10 %)
    seed         --      the noise's and the optimisation's seed
    ============ ======= ==================================================================

    The plant is AKB86 with the thesis's friction (the friction scenario's arm), simulated by
    :func:`~puma_pin.identify.data.simulate_measurements` under computed torque; the Fourier
    path keeps to the arm's joint limits and to the quintic's own peak speed and acceleration
    on every joint, so it asks no more of the arm.
    """

    record: float = 1.5
    lead: float = 0.2
    harmonics: int = 3
    samples: int = 16
    maxiter: int = 6
    cutoff: float = 20.0
    factor: int = 10
    speed: float = 0.05
    encoder: float = 1e-4
    torque_noise: float = 0.005
    bias: float = 0.10
    seed: int = 0


IDENTIFICATION = IdentificationSettings()
"""The extension's settings."""
CONDITION_SAMPLES = 100
"""States of a path's cond(Y_b), evenly spread (as :func:`~puma_pin.identify.condition_number`)."""
QUINTIC, FOURIER = "thesis quintic", "optimised Fourier"
"""The two paths' names."""


@dataclass(frozen=True)
class _AtRest:
    """``path`` started ``lead`` s late and held at its end: a record of ``length`` s."""

    path: Path
    lead: float
    length: float

    @property
    def duration(self) -> float:
        return self.length

    def evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self.path.evaluate(np.asarray(t, dtype=np.float64) - self.lead)


@dataclass(frozen=True)
class Identified:
    """One path's identification (WLS on its record).

    ============== ========= ==========================================================
    field          shape     meaning
    ============== ========= ==========================================================
    path           --        :data:`QUINTIC` or :data:`FOURIER`
    condition      --        cond(Y_b) on the path (:data:`CONDITION_SAMPLES` states)
    rank           --        the path's numerical rank of Y_b (columns scaled, pivoted QR
                             at :data:`~puma_pin.identify.base.RANK_TOLERANCE`)
    data_condition --        cond of the record's regression matrix, columns scaled
    equations      --        the equations used (after dropping the slow ones)
    estimate       (r,)      the base parameters
    std            (r,)      their standard deviations
    im             (6,)      Im1..Im6 (Im1, Im2 from ZZ1R, ZZ2R with the links known)
    im_std         (6,)      their standard deviations
    ============== ========= ==========================================================
    """

    path: str
    condition: float
    rank: int
    data_condition: float
    equations: int
    estimate: FloatArray
    std: FloatArray
    im: FloatArray
    im_std: FloatArray

    @property
    def relative_std(self) -> FloatArray:
        """%: ``100 std / |estimate|``."""
        out: FloatArray = 100.0 * self.std / np.maximum(np.abs(self.estimate), 1e-300)
        return out

    @property
    def well(self) -> NDArray[np.bool_]:
        """(r,) bool: relative std below :data:`~puma_pin.identify.WELL_IDENTIFIED` %."""
        out: NDArray[np.bool_] = self.relative_std < WELL_IDENTIFIED
        return out


@dataclass(frozen=True)
class Adapted:
    """A chapter-6 run's adaptive estimates of motor inertias after its last trial."""

    scenario: str
    variant: str
    parameters: tuple[str, ...]
    estimate: FloatArray
    truth: FloatArray


@dataclass(frozen=True)
class OfflineIdentification:
    """The identification extension: the base parameters (labels, truth), both paths, the
    motor inertias' truth, the chapter's adaptive estimates, and the verdict."""

    labels: tuple[str, ...]
    truth: FloatArray
    paths: tuple[Identified, ...]
    im_truth: FloatArray
    adapted: tuple[Adapted, ...]
    settings: IdentificationSettings

    def errors_pct(self, p: Identified) -> FloatArray:
        """(r,) %: ``|estimate - truth|`` relative to ``|truth|`` (a zero truth, an
        off-diagonal inertia of AKB86: relative to the largest base parameter)."""
        big = float(np.abs(self.truth).max())
        scale = np.where(np.abs(self.truth) > 1e-9 * big, np.abs(self.truth), big)
        out: FloatArray = 100.0 * np.abs(p.estimate - self.truth) / scale
        return out

    def median_error_pct(self, p: Identified) -> float:
        return float(np.median(self.errors_pct(p)))

    def path(self, name: str) -> Identified:
        return next(p for p in self.paths if p.path == name)


BETTER_RULE = (
    "a path identifies better when it has more base parameters well identified (WLS relative "
    f"std < {WELL_IDENTIFIED:g} %) and the smaller median relative error against the truth; "
    "neither when the two disagree"
)
"""The rule of :func:`better_path`, in words."""


def better_path(ident: OfflineIdentification) -> str | None:
    """The rule: a path identifies better when it has more base parameters well identified
    (relative std < :data:`~puma_pin.identify.WELL_IDENTIFIED` %) *and* the smaller median
    relative error against the truth; ``None`` when the two measures disagree."""
    a, b = ident.paths
    well_a, well_b = int(a.well.sum()), int(b.well.sum())
    err_a, err_b = ident.median_error_pct(a), ident.median_error_pct(b)
    if well_a > well_b and err_a < err_b:
        return a.path
    if well_b > well_a and err_b < err_a:
        return b.path
    return None


def _rank(w: FloatArray) -> int:
    ws = w / np.maximum(np.linalg.norm(w, axis=0), 1e-300)
    s = np.linalg.svd(ws, compute_uv=False)
    return int(np.sum(s > RANK_TOLERANCE * s[0]))


def _im_of(
    bp: BaseParameters, beta: FloatArray, std: FloatArray, theta: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Im1..Im6 and their std from base parameters ``beta``: an Im that is a base parameter
    alone is it; one regrouped (``ZZ1R = ZZ1 + .. + Im1``) is the rest of its combination
    taken at the standard parameters ``theta`` (the links known, as the adaptive scheme
    assumes)."""
    e = bp.matrix
    names = bp.standard_names
    im, im_std = np.empty(6), np.empty(6)
    for j in range(6):
        col = names.index(f"Im{j + 1}")
        i = int(np.flatnonzero(e[:, col])[0])
        c = e[i, col]
        im[j] = theta[col] + (beta[i] - e[i] @ theta) / c
        im_std[j] = std[i] / abs(c)
    return im, im_std


def _identify_path(
    name: str, path: Path, plant: PinocchioDynamics, model: PinocchioDynamics,
    bp: BaseParameters, s: IdentificationSettings,
) -> Identified:  # fmt: skip
    measured, _ = simulate_measurements(
        plant, model, path, encoder=s.encoder, torque_noise=s.torque_noise, seed=s.seed
    )
    w, y = observation(plant, bp, filter_measurements(measured, s.cutoff), s.factor, s.speed)
    used = np.any(w != 0.0, axis=1)
    est = wls(w, y, plant.n)
    im, im_std = _im_of(bp, est.values, est.std, plant.parameters())
    t = np.linspace(0.0, path.duration, CONDITION_SAMPLES, endpoint=False)
    yb = bp.reduce(stacked_regressor(plant, *path.evaluate(t)))
    sv = np.linalg.svd(yb, compute_uv=False)
    return Identified(
        name, float(sv[0] / sv[-1]), _rank(yb),
        float(np.linalg.cond(w[used] / np.linalg.norm(w[used], axis=0))), int(used.sum()),
        est.values, est.std, im, im_std,
    )  # fmt: skip


def _adapted(study: StudyResult) -> tuple[Adapted, ...]:
    keys = [(x.name, THESIS) for x in THESIS_SCENARIOS]
    keys += [(x.name, x.variant) for x in scenarios_named(LOAD_ESTIMATION)]
    out = []
    for name, variant in keys:
        r = study.get(name, variant)
        if r is None:
            continue
        at = [i for i, p in enumerate(r.parameters) if p.startswith("Im")]
        out.append(
            Adapted(
                name, variant, tuple(r.parameters[i] for i in at),
                r.estimates()[-1][at], r.truth[at],
            )
        )  # fmt: skip
    return tuple(out)


def offline_identification(
    settings: IdentificationSettings = IDENTIFICATION,
) -> OfflineIdentification:
    """The identification extension's part that reads no study (both paths identified), its
    ``adapted`` empty: computed while the study runs, completed by :func:`identification`."""
    s = settings
    plant = PinocchioDynamics(AKB86.with_thesis_friction())
    model = PinocchioDynamics(AKB86, inertia_bias=s.bias)
    bp = base_parameters(plant)
    quintic = thesis_path()
    t = np.linspace(0.0, quintic.duration, 1001)
    _, qd, qdd = quintic.evaluate(t)
    arm = Limits.default(plant)
    limits = Limits(
        arm.q_min, arm.q_max, np.abs(qd).max(axis=0), np.abs(qdd).max(axis=0)
    )  # fmt: skip
    fourier = optimise_excitation(
        plant, bp, limits, period=s.record - 2 * s.lead, harmonics=s.harmonics,
        samples=s.samples, maxiter=s.maxiter, seed=s.seed,
    )  # fmt: skip
    paths = tuple(
        _identify_path(name, _AtRest(p, s.lead, s.record), plant, model, bp, s)
        for name, p in ((QUINTIC, quintic), (FOURIER, fourier))
    )
    theta = plant.parameters()
    im_truth = theta[[bp.standard_names.index(f"Im{j}") for j in range(1, 7)]]
    return OfflineIdentification(bp.labels, bp.of(theta), paths, im_truth, (), s)


def identification(
    study: StudyResult,
    settings: IdentificationSettings = IDENTIFICATION,
    offline: OfflineIdentification | None = None,
) -> OfflineIdentification | None:
    """The identification extension, beside the convergence scenario (``None`` when that did
    not run): both paths identified (``offline``, if :func:`offline_identification` computed it
    already, with the same ``settings``), the chapter's adaptive estimates of the motor
    inertias collected from ``study``."""
    if study.get(CONVERGENCE) is None:
        return None
    done = offline_identification(settings) if offline is None else offline
    return replace(done, adapted=_adapted(study))
