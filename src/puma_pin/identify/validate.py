"""Validation of identified parameters: torque prediction on data not used to identify them,
and the estimates side by side.

Cross-validation predicts the torques of a fresh record from its positions (filtered and
differentiated as for identification, the regressor decimated) and compares them with the raw
measured torques at the decimated times: with a perfect model the RMS error is the torque
noise, so ``RMS / sigma`` near 1 says the model explains the data down to the noise. The
equations near a velocity reversal (:func:`~puma_pin.identify.data.near_reversal`), where the
friction model does not hold, are left out of the RMS as they are out of the identification.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._checks import FloatArray
from .base import BaseParameters
from .data import Measurements, decimation_rows, filter_measurements, near_reversal
from .estimate import Estimate, observation

__all__ = ["Prediction", "compare", "cross_validate", "predict"]


@dataclass(frozen=True)
class Prediction:
    """Predicted against measured torques on a record.

    ============ ========= ==============================================================
    field        shape     meaning
    ============ ========= ==============================================================
    t            (M,)      s, the decimated times
    measured     (M, n)    N m, the raw measured torques at those times
    predicted    (M, n)    N m, ``Y_b beta`` of the estimate
    sigma        (n,)      N m, the record's torque noise when known, or None
    used         (M, n)    bool, the equations counted (not near a velocity reversal), or
                           None: all
    ============ ========= ==============================================================
    """

    t: FloatArray
    measured: FloatArray
    predicted: FloatArray
    sigma: FloatArray | None
    used: NDArray[np.bool_] | None = None

    @property
    def rms(self) -> FloatArray:
        """(n,) RMS of ``measured - predicted`` per joint over the equations used, N m."""
        e2 = (self.measured - self.predicted) ** 2
        if self.used is None:
            out: FloatArray = np.sqrt(np.mean(e2, axis=0))
            return out
        count = np.maximum(self.used.sum(axis=0), 1)
        out = np.sqrt(np.where(self.used, e2, 0.0).sum(axis=0) / count)
        return out

    @property
    def ratio(self) -> FloatArray | None:
        """(n,) ``rms / sigma`` (None when the noise is not known)."""
        if self.sigma is None or not np.all(self.sigma > 0):
            return None
        out: FloatArray = self.rms / self.sigma
        return out


def cross_validate(
    model: object,
    base: BaseParameters,
    estimate: Estimate,
    meas: Measurements,
    cutoff: float = 20.0,
    factor: int = 50,
    speed: float = 0.0,
) -> Prediction:
    """Predict the torques of the raw record ``meas`` with ``estimate``'s base parameters.

    ``meas`` is filtered and decimated as for identification (``cutoff``, ``factor``); when it
    carries ``qd`` and ``qdd`` (exact, simulated) they are used as they are. With ``speed`` >
    0 the equations near a velocity reversal are not counted (as :func:`observation`).

    Parameters
    ----------
    model : LinearInParameters
        The model identified.
    base : BaseParameters
        Its base parameters.
    estimate : Estimate
        The estimate to check.
    meas : Measurements
        A fresh record, not the one identified from.
    cutoff : float, Hz
        As :func:`~puma_pin.identify.filter_measurements`.
    factor : int
        As :func:`~puma_pin.identify.observation`.
    speed : float, rad/s
        As :func:`~puma_pin.identify.observation`.

    Returns
    -------
    Prediction
        Measured and predicted torques at the decimated times; ``ratio`` is RMS over noise.
    """
    return predict(model, base, [estimate], meas, cutoff, factor, speed)[estimate.method]


def predict(
    model: object,
    base: BaseParameters,
    estimates: Sequence[Estimate],
    meas: Measurements,
    cutoff: float = 20.0,
    factor: int = 50,
    speed: float = 0.0,
) -> dict[str, Prediction]:
    """:func:`cross_validate` of several estimates at the cost of one (method -> result)."""
    f = meas if meas.complete else filter_measurements(meas, cutoff)
    w, _ = observation(model, base, f, factor)
    used = ~near_reversal(f, factor, speed) if speed > 0.0 else None
    rows = decimation_rows(len(f.t), f.dt, factor)
    start = round((f.t[0] - meas.t[0]) / meas.dt)
    idx = start + np.arange(len(f.t))[rows]
    return {
        e.method: Prediction(
            meas.t[idx], meas.tau[idx], (w @ e.values).reshape(-1, meas.n), meas.tau_sigma, used
        )
        for e in estimates
    }


def compare(
    base: BaseParameters,
    estimates: list[Estimate],
    references: dict[str, FloatArray],
) -> list[dict[str, object]]:
    """One row per base parameter: its label and combination, each reference's value (name ->
    standard parameters (p,), e.g. AKB86 as published, the truth), then each estimate's value,
    standard deviation and relative %, and whether WLS (else the first estimate) identifies it
    well.

    Parameters
    ----------
    base : BaseParameters
        The base parameters estimated.
    estimates : list of Estimate
        In the columns' order.
    references : dict of str to (p,) float
        Named standard parameter sets, shown as their base parameters.

    Returns
    -------
    list of dict
        Per base parameter: ``label``, ``combination``, a value per reference, then per
        estimate its value, ``<method> std`` and ``<method> %``, and ``well identified``.
    """
    ref_beta = {name: base.of(theta) for name, theta in references.items()}
    judge = next((e for e in estimates if e.method == "WLS"), estimates[0])
    rows: list[dict[str, object]] = []
    for i, (label, combo) in enumerate(zip(base.labels, base.names, strict=True)):
        row: dict[str, object] = {"label": label, "combination": combo}
        for name, beta in ref_beta.items():
            row[name] = float(beta[i])
        for e in estimates:
            row[e.method] = float(e.values[i])
            row[f"{e.method} std"] = float(e.std[i])
            row[f"{e.method} %"] = float(e.relative[i])
        row["well identified"] = bool(judge.well_identified[i])
        rows.append(row)
    return rows
