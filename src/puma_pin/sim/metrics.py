"""Tracking-error metrics of a run, per joint (the study's table, thesis chapter 6).

All on the error ``e = q_d - q`` sampled at the plant step, in rad: the largest magnitude, the
signed value at the end of the run, and the root mean square over the run.
"""

from __future__ import annotations

import numpy as np

from .._checks import FloatArray
from .simulate import SimulationResult

__all__ = ["final_error", "max_abs_error", "rms_error"]


def max_abs_error(result: SimulationResult) -> FloatArray:
    """(n,) ``max_k |e_k|``, rad.

    Parameters
    ----------
    result : SimulationResult
        A run.

    Returns
    -------
    (n,) float ndarray, rad
        The largest ``|q_d - q|`` of each joint over the run.
    """
    out: FloatArray = np.max(np.abs(result.e), axis=0)
    return out


def final_error(result: SimulationResult) -> FloatArray:
    """(n,) the signed error at the last sample, rad.

    Parameters
    ----------
    result : SimulationResult
        A run.

    Returns
    -------
    (n,) float ndarray, rad
        ``q_d - q`` of each joint at the run's last sample.
    """
    out: FloatArray = result.e[-1].copy()
    return out


def rms_error(result: SimulationResult) -> FloatArray:
    """(n,) ``sqrt(mean_k e_k^2)``, rad.

    Parameters
    ----------
    result : SimulationResult
        A run.

    Returns
    -------
    (n,) float ndarray, rad
        The root mean square of each joint's ``q_d - q`` over the run's samples.
    """
    out: FloatArray = np.sqrt(np.mean(result.e**2, axis=0))
    return out
