"""The study beyond the thesis, analysed: what each extension compares, and its numbers.

The report formats what this module computes and never names a scenario itself:

* load estimation: the thesis's Im1-Im3 scheme against Craig's scheme adapting the payload
  too, per load case, and its goal (:data:`GOAL_DEG` on every joint by trial
  :data:`GOAL_TRIAL` at :data:`GOAL_CASE`);
* adaptation without measured acceleration: per case, Craig's scheme with measured and with
  differenced acceleration, and Slotine & Li's law;
* persistent excitation: per path, the excitation of ``int W^T W dt`` and how close the
  estimates come (the first trial within :data:`WITHIN` of the truth).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import FloatArray
from .findings import excitation_gramian
from .run import ScenarioResult, StudyResult
from .scenarios import (
    CRAIG_DIFFERENCED,
    EXCITATION,
    FULL_LOAD,
    LOAD_ESTIMATION,
    NO_ACCELERATION,
    NO_ACCELERATION_CASES,
    SLOTINE_LI,
    no_acceleration_variant,
    scenarios_named,
)

__all__ = [
    "GOAL_CASE",
    "GOAL_DEG",
    "GOAL_TRIAL",
    "WITHIN",
    "Excitation",
    "Line",
    "excitation",
    "goal_met",
    "load_estimation",
    "no_acceleration",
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
