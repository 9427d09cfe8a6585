"""The whole identification, from a model and data (or a simulated arm) to the estimates and
their validation: what ``puma-pin identify`` runs and reports.

Stages (each reported to ``progress(stage, done)``): base parameters; for simulated data the
exciting path, its record and a fresh record on another path; filtering and the observation;
OLS, WLS and the consistent estimate; cross-validation. User data are split in time: the first
:data:`IDENTIFY_FRACTION` identifies, the rest validates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._checks import FloatArray, check_real
from ..dynamics.interface import Dynamics
from ..trajectory.paths import thesis_path
from ._threads import one_blas_thread
from .base import BaseParameters, base_parameters, check_model
from .data import REVERSAL_SPEED, Measurements, filter_measurements, simulate_measurements
from .estimate import Estimate, consistent, link_blocks, observation, ols, wls
from .excitation import FourierPath, condition_number, optimise_excitation
from .validate import Prediction, predict

__all__ = ["IDENTIFY_FRACTION", "STAGES", "Identification", "Settings", "identify"]

IDENTIFY_FRACTION = 0.7
"""Share of a user's record (from its start) used to identify; the rest validates."""

STAGES = ("base parameters", "excitation", "data", "estimates", "consistent", "validation")
"""The stages :func:`identify` reports, in order."""


@dataclass(frozen=True)
class Settings:
    """How :func:`identify` runs.

    ============ ======= ==============================================================
    field        unit    meaning
    ============ ======= ==============================================================
    period       s       the exciting path's base period (and the simulated record's length)
    harmonics    --      its harmonics
    maxiter      --      SLSQP iterations of its optimisation
    samples      --      states stacked for its condition number
    cutoff       Hz      the position filter's cutoff
    factor       --      decimation (with the parallel filter)
    speed        rad/s   equations of a joint slower than this (within the decimation
                         filter's reach) are dropped: near a velocity reversal the
                         friction is not ``coulomb sign(qd)`` (0: keep every equation)
    encoder      rad     simulated encoder resolution
    torque_noise --      simulated torque noise, fraction of each joint's torque range
    seed         --      seed of the random start and the noise
    ============ ======= ==============================================================
    """

    period: float = 10.0
    harmonics: int = 5
    maxiter: int = 30
    samples: int = 40
    cutoff: float = 20.0
    factor: int = 50
    speed: float = REVERSAL_SPEED
    encoder: float = 1e-4
    torque_noise: float = 0.005
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("period", "cutoff"):
            check_real(f"Settings.{name}", getattr(self, name), low=0.0, strict=True)
        for name in ("speed", "encoder", "torque_noise"):
            check_real(f"Settings.{name}", getattr(self, name), low=0.0)
        for name, low in (("harmonics", 2), ("maxiter", 1), ("samples", 2), ("factor", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"Settings.{name} must be an integer >= {low}, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"Settings.seed must be an integer >= 0, got {self.seed!r}")


@dataclass(frozen=True)
class Identification:
    """What :func:`identify` found.

    ================= =============================================================
    field             meaning
    ================= =============================================================
    base              the :class:`BaseParameters`
    rigid_count       base parameters without motor inertias and friction
    estimates         OLS, WLS and (when the model has per-link inertias) consistent
    predictions       method -> :class:`Prediction` on the validation record
    references        name -> standard parameters: the model's own, the truth if known
    path              the exciting path (simulated data), or None
    condition         cond(Y_b) of the path (None for user data)
    condition_thesis  cond(Y_b) of the thesis's quintic path (None for user data)
    equations         rows of the regression after decimation, those used
    dropped           rows dropped near a velocity reversal (``Settings.speed``)
    record            the identification record (raw)
    notes             what was skipped and why
    ================= =============================================================
    """

    base: BaseParameters
    rigid_count: int
    estimates: tuple[Estimate, ...]
    predictions: dict[str, Prediction]
    references: dict[str, FloatArray]
    path: FourierPath | None
    condition: float | None
    condition_thesis: float | None
    equations: int
    dropped: int
    record: Measurements
    notes: tuple[str, ...] = field(default=())

    def estimate(self, method: str) -> Estimate:
        """The estimate of ``method`` (``"OLS"``, ``"WLS"``, ``"consistent"``)."""
        for e in self.estimates:
            if e.method == method:
                return e
        raise KeyError(f"no {method} estimate (have {[e.method for e in self.estimates]})")


def _split(meas: Measurements) -> tuple[Measurements, Measurements]:
    cut = int(IDENTIFY_FRACTION * len(meas.t))

    def part(rows: slice) -> Measurements:
        def pick(x: FloatArray | None) -> FloatArray | None:
            return None if x is None else x[rows]

        return Measurements(
            meas.t[rows], meas.q[rows], meas.tau[rows], pick(meas.qd), pick(meas.qdd),
            meas.tau_sigma, meas.held,
        )  # fmt: skip

    return part(slice(0, cut)), part(slice(cut, None))


@one_blas_thread
def identify(
    model: object,
    data: Measurements | None = None,
    plant: Dynamics | None = None,
    settings: Settings | None = None,
    references: dict[str, FloatArray] | None = None,
    progress: Callable[[str, int], None] | None = None,
) -> Identification:
    """Identify ``model``'s base parameters from ``data``, or from data simulated on ``plant``.

    Parameters
    ----------
    model : LinearInParameters
        The model identified (its regressor; its own parameters are the consistent estimate's
        prior and the reference ``"model"``).
    data : Measurements, optional
        A user's record (raw: velocities are computed unless given).
    plant : Dynamics and LinearInParameters, optional
        Instead of ``data``: the simulated arm (its parameters are the truth); the controller
        runs computed torque on ``model``.
    settings : Settings, optional
    references : dict, optional
        Further standard-parameter vectors to compare (name -> (p,)).
    progress : callable, optional
        ``progress(stage, done)`` after each of :data:`STAGES`.
    """
    lin = check_model(model)
    s = Settings() if settings is None else settings
    if (data is None) == (plant is None):
        raise ValueError("give either data (a record) or plant (to simulate one), not both")
    done = [0]

    def tick(stage: str) -> None:
        done[0] += 1
        if progress is not None:
            progress(stage, done[0])

    refs: dict[str, FloatArray] = {"model": lin.parameters()}
    truth_model = lin if plant is None else check_model(plant)
    if tuple(truth_model.parameter_names) != tuple(lin.parameter_names):
        raise ValueError("plant must have the model's parameter names")
    bp = base_parameters(truth_model)
    rigid = [m for m in bp.standard_names if not m.startswith(("Im", "viscous", "coulomb"))]
    rigid_count = base_parameters(truth_model, subset=rigid).count
    tick(STAGES[0])
    path = None
    condition = condition_thesis = None
    if plant is not None:
        path = optimise_excitation(
            plant, bp, period=s.period, harmonics=s.harmonics, samples=s.samples,
            maxiter=s.maxiter, seed=s.seed,
        )  # fmt: skip
        other = optimise_excitation(
            plant, bp, period=s.period, harmonics=s.harmonics, samples=s.samples,
            maxiter=max(1, s.maxiter // 8), seed=s.seed + 1,
        )  # fmt: skip
        condition = condition_number(plant, bp, path)
        if plant.n == 6:
            condition_thesis = condition_number(plant, bp, thesis_path())
        refs["truth"] = check_model(plant).parameters()
        tick(STAGES[1])
        record, _ = simulate_measurements(
            plant, lin, path, encoder=s.encoder, torque_noise=s.torque_noise, seed=s.seed
        )
        fresh, _ = simulate_measurements(
            plant, lin, other, encoder=s.encoder, torque_noise=s.torque_noise, seed=s.seed + 1
        )
    else:
        assert data is not None
        if data.n != lin.n:
            raise ValueError(f"data has {data.n} joints, the model {lin.n}")
        record, fresh = _split(data)
        tick(STAGES[1])
    filtered = record if record.complete else filter_measurements(record, s.cutoff)
    w, y = observation(lin, bp, filtered, s.factor, s.speed)
    used = np.any(w != 0.0, axis=1)
    tick(STAGES[2])
    estimates = [ols(w, y, lin.n), wls(w, y, lin.n)]
    tick(STAGES[3])
    notes = []
    if link_blocks(bp.standard_names):
        estimates.append(consistent(lin, bp, w, y, estimates[1].sigma))
    else:
        notes.append("no consistent estimate: the model's parameters are not per-link inertias")
    tick(STAGES[4])
    predictions = predict(lin, bp, estimates, fresh, s.cutoff, s.factor, s.speed)
    tick(STAGES[5])
    refs.update(references or {})
    return Identification(
        base=bp,
        rigid_count=rigid_count,
        estimates=tuple(estimates),
        predictions=predictions,
        references=refs,
        path=path,
        condition=condition,
        condition_thesis=condition_thesis,
        equations=int(used.sum()),
        dropped=int((~used).sum()),
        record=record,
        notes=tuple(notes),
    )


def well_identified(result: Identification) -> tuple[list[str], list[str]]:
    """(well, poorly): the base parameters' labels by WLS's relative standard deviation."""
    est = result.estimate("WLS")
    labels = result.base.labels
    well = [m for m, ok in zip(labels, est.well_identified, strict=True) if ok]
    return well, [m for m in labels if m not in well]
