"""Monte Carlo robustness over parameter error: computed torque against adaptive control.

Each sampled arm is the AKB86 arm (its explicit-model constants, optionally with a payload) with
its 28 inertial constants (I1..I23 less I19, Im1..Im6) perturbed, independently and uniformly:

* ``spread = S`` (a number): each constant times ``1 + S u``, ``u ~ U(-1, 1)`` (relative spread);
* ``spread = "akb86"``: each constant plus ``pm u``, ``pm`` the ± AKB86 quotes for it
  (:data:`~puma_pin.dynamics.explicit.QUOTED_AKB86`; labelled "AKB86 quoted ±").

Gravity constants stay exact. The controllers do not know the sample: their model is the
nominal arm (no payload). Computed torque (5.7) runs once; Craig's adaptive law adapts Im1..Im3
from the nominal values within the sampling range (``nominal (1 ± S)``, or ``nominal ± pm``),
gains ``Gamma = diag(2, 2, 0.2)``, for ``trials`` trials with the estimates carried over; the
last trial is reported. Path, gains and integrator are the thesis's (chapter 6).

The samples are drawn up front from ``seed``; the arms are then split into chunks, each a pure
function of its samples, run on any :class:`concurrent.futures.Executor` (local processes, a
Dask cluster's executor) or serially: the numbers do not depend on the executor or the chunk
size.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..control.adaptive import Adaptation
from ..control.base import Gains
from ..dynamics.explicit import INERTIAL, NAMES, QUOTED_AKB86, ExplicitConstants, ExplicitDynamics
from ..model.parameters import AKB86
from ..sim.batch import BatchControl, simulate_batch
from ..sim.simulate import SimulationSettings
from ..trajectory.paths import thesis_path

__all__ = [
    "SPREAD_AKB86",
    "RobustnessResult",
    "RobustnessSettings",
    "run_robustness",
    "sample_constants",
    "summary_rows",
]

SPREAD_AKB86 = "akb86"
"""``spread`` value for AKB86's quoted ± (absolute) on each inertial constant."""

_INERTIAL_INDEX = np.array([NAMES.index(n) for n in INERTIAL])
_ADAPTED = ("Im1", "Im2", "Im3")
_ADAPTED_INDEX = np.array([NAMES.index(n) for n in _ADAPTED])


@dataclass(frozen=True)
class RobustnessSettings:
    """One Monte Carlo sweep.

    ========== ======== ================================================================
    field      unit     meaning
    ========== ======== ================================================================
    samples    --       number of sampled arms
    spread     1 or --  relative spread S >= 0 on the inertial constants, or ``"akb86"``
    seed       --       seed of the samples
    trials     --       adaptive trials (estimates carried over); the last is reported
    payload    kg       load on link 6 of every sampled arm (the controllers assume none)
    chunk      --       arms per task given to the executor
    method     --       :data:`puma_pin.sim.batch.METHODS`
    ========== ======== ================================================================
    """

    samples: int = 1000
    spread: float | str = 0.1
    seed: int = 0
    trials: int = 5
    payload: float = 0.0
    chunk: int = 500
    method: str = "auto"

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
class RobustnessResult:
    """The sweep's per-arm numbers (rad, kg m^2); ``status`` 0 where the arm ran to the end.

    ================ ========= ========================================================
    field            shape     meaning
    ================ ========= ========================================================
    plants           (N, 33)   the sampled constants
    ct_max, ct_final (N, 6)    computed torque: max |e| and signed final e, rad
    ad_max, ad_final (N, 6)    adaptive, last trial
    estimates        (N, 3)    Im1..Im3 at the end of the last trial, kg m^2
    ct_status        (N,)      0 ran, 1 diverged, 2 a mass matrix not positive definite
    ad_status        (N,)      the same for the adaptive runs (any trial)
    ================ ========= ========================================================
    """

    settings: RobustnessSettings
    plants: FloatArray
    ct_max: FloatArray
    ct_final: FloatArray
    ad_max: FloatArray
    ad_final: FloatArray
    estimates: FloatArray
    ct_status: np.ndarray[Any, Any]
    ad_status: np.ndarray[Any, Any]

    @property
    def ok(self) -> np.ndarray[Any, Any]:
        """(N,) bool: arms where both controllers ran to the end."""
        out: np.ndarray[Any, Any] = (self.ct_status == 0) & (self.ad_status == 0)
        return out


_FIELDS = ("ct_max", "ct_final", "ad_max", "ad_final", "estimates", "ct_status", "ad_status")


def run_chunk(
    plants: FloatArray, nominal: FloatArray, settings: RobustnessSettings
) -> dict[str, Any]:
    """The sweep for some sampled arms (a task for an executor; a pure function of its input)."""
    gains = Gains.thesis()
    model = ExplicitDynamics(nominal)
    path = thesis_path()
    sim = SimulationSettings()
    arms = ExplicitDynamics(plants)
    ct = simulate_batch(
        arms, BatchControl(model, gains), path, sim, method=settings.method, on_divergence="mark"
    )
    im = nominal[_ADAPTED_INDEX]
    pm = _half_widths(nominal, settings.spread)[[INERTIAL.index(n) for n in _ADAPTED]]
    adaptation = Adaptation(_ADAPTED, (2.0, 2.0, 0.2), im - pm, im + pm)
    control = BatchControl(model, gains, adaptation)
    status = np.zeros(len(plants), dtype=np.int64)
    for _ in range(settings.trials):
        ad = simulate_batch(arms, control, path, sim, method=settings.method, on_divergence="mark")
        status = np.maximum(status, ad.status)
        control = control.with_estimates(ad.estimates)
    return {
        "ct_max": ct.max_abs_e,
        "ct_final": ct.final_e,
        "ad_max": ad.max_abs_e,
        "ad_final": ad.final_e,
        "estimates": ad.estimates,
        "ct_status": ct.status,
        "ad_status": status,
    }


def run_robustness(
    settings: RobustnessSettings,
    executor: Executor | None = None,
    progress: Callable[[int], None] | None = None,
) -> RobustnessResult:
    """Run the sweep, chunk by chunk, on ``executor`` (``None``: here, serially).

    ``progress`` is called with the number of arms done as chunks complete (in any order).
    The result does not depend on the executor or the chunk size.
    """
    plants, nominal = sample_constants(settings)
    n, size = settings.samples, settings.chunk
    bounds = [(lo, min(lo + size, n)) for lo in range(0, n, size)]
    parts: dict[int, dict[str, Any]] = {}
    done = 0
    if executor is None:
        for lo, hi in bounds:
            parts[lo] = run_chunk(plants[lo:hi], nominal, settings)
            done += hi - lo
            if progress is not None:
                progress(done)
    else:
        from concurrent.futures import as_completed

        futures: dict[Future[dict[str, Any]], tuple[int, int]] = {
            executor.submit(run_chunk, plants[lo:hi], nominal, settings): (lo, hi)
            for lo, hi in bounds
        }
        for fut in as_completed(futures):
            lo, hi = futures[fut]
            parts[lo] = fut.result()
            done += hi - lo
            if progress is not None:
                progress(done)
    joined = {f: np.concatenate([parts[lo][f] for lo, _ in bounds]) for f in _FIELDS}
    return RobustnessResult(settings=settings, plants=plants, **joined)


def summary_rows(result: RobustnessResult) -> list[dict[str, Any]]:
    """Per controller and joint, over the arms that ran: percentiles of max |e| and final e
    (degrees)."""
    rows = []
    ok = result.ok
    if not ok.any():
        raise ValueError("no sampled arm ran to the end under both controllers")
    for name, mx, fin in (
        ("computed-torque", result.ct_max, result.ct_final),
        ("adaptive", result.ad_max, result.ad_final),
    ):
        for j in range(6):
            m, f = np.degrees(mx[ok, j]), np.degrees(fin[ok, j])
            rows.append(
                {
                    "controller": name,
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
