"""Recursive least squares with a forgetting factor and a bounded covariance, per joint.

The estimator of the self-tuning regulator (thesis eq. 5.16) and of the linear perturbation
adaptive controllers (5.19): for each of ``n`` independent regressions, ``y = phi^T theta``,

    K     = P phi / (lambda + phi^T P phi)
    theta = theta + K (y - phi^T theta)
    P     = (P - K phi^T P) / lambda,

(Astrom & Wittenmark 1995, section 2.2, "RLS with exponential forgetting"). With little
excitation, forgetting makes ``P`` grow without bound ("covariance wind-up"); here the trace of
each ``P`` is kept at or below ``trace_limit`` by scaling it down (covariance bounding), so the
estimator cannot blow up however long the input stays quiet.

References
----------
K. J. Astrom, B. Wittenmark, *Adaptive Control*, 2nd ed., Addison-Wesley, 1995, sec. 2.2, 11.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import FloatArray, check_real

__all__ = ["RLSSettings", "rls_update", "rls_update_arms"]


@dataclass(frozen=True)
class RLSSettings:
    """Settings of the estimator.

    ============ ======== =================================================================
    field        default  meaning
    ============ ======== =================================================================
    forgetting   0.99     ``lambda`` in (0, 1]; memory ``1 / (1 - lambda)`` updates (100
                          controller periods = 0.5 s, the thesis path's duration)
    trace_limit  10.0     the bound of ``trace(P) / trace(P0)`` (covariance bounding)
    ============ ======== =================================================================
    """

    forgetting: float = 0.99
    trace_limit: float = 10.0

    def __post_init__(self) -> None:
        lam = check_real("RLSSettings.forgetting", self.forgetting, low=0.0, strict=True)
        if lam > 1.0:
            raise ValueError(f"RLSSettings.forgetting must be in (0, 1], got {lam}")
        check_real("RLSSettings.trace_limit", self.trace_limit, low=1.0)


def rls_update(
    theta: FloatArray,
    p: FloatArray,
    phi: FloatArray,
    y: FloatArray,
    forgetting: float | FloatArray,
    trace_max: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """One RLS step for ``n`` regressions at once.

    Parameters
    ----------
    theta : (n, k) float
        Estimates before the step.
    p : (n, k, k) float
        Covariances before the step (symmetric positive definite).
    phi : (n, k) float
        Regressors.
    y : (n,) float
        Observations.
    forgetting : float or (n,) float
        ``lambda`` in (0, 1], one for all or one per regression.
    trace_max : (n,) float
        Largest allowed ``trace(P)`` after the step.

    Returns
    -------
    theta, p : the estimates and covariances after the step (new arrays).

    >>> theta, p = np.zeros((1, 2)), np.eye(2)[None] * 1e6
    >>> for x in ([1.0, 0.0], [0.0, 1.0], [1.0, 1.0]):
    ...     phi = np.array([x])
    ...     theta, p = rls_update(theta, p, phi, phi @ [2.0, -3.0], 1.0, np.array([1e7]))
    >>> np.round(theta, 4).tolist()
    [[2.0, -3.0]]
    """
    lam = np.asarray(forgetting, dtype=np.float64)
    pphi = np.einsum("nij,nj->ni", p, phi)
    denom = lam + np.einsum("ni,ni->n", phi, pphi)
    gain = pphi / denom[:, None]
    residual = y - np.einsum("ni,ni->n", phi, theta)
    theta_new: FloatArray = theta + gain * residual[:, None]
    p_new = (p - np.einsum("ni,nj->nij", gain, pphi)) / lam[..., None, None]
    p_new = 0.5 * (p_new + np.swapaxes(p_new, 1, 2))  # keep it symmetric against round-off
    trace = np.einsum("nii->n", p_new)
    scale = np.where(trace > trace_max, trace_max / np.maximum(trace, 1e-300), 1.0)
    out: FloatArray = p_new * scale[:, None, None]
    return theta_new, out


def rls_update_arms(
    theta: FloatArray,
    p: FloatArray,
    phi: FloatArray,
    y: FloatArray,
    forgetting: FloatArray,
    trace_max: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """:func:`rls_update` of N arms' ``n`` regressions each: ``theta`` (N, n, k), ``p`` (N, n,
    k, k), ``phi`` (N, n, k), ``y`` (N, n), ``forgetting`` (N, 1) (one per arm) or (N, n),
    ``trace_max`` (N, n); as the N n regressions of one step, so each arm's numbers are those
    of its own step."""
    arms, n, k = theta.shape
    theta_new, p_new = rls_update(
        theta.reshape(arms * n, k),
        p.reshape(arms * n, k, k),
        phi.reshape(arms * n, k),
        y.reshape(arms * n),
        np.broadcast_to(forgetting, (arms, n)).reshape(arms * n),
        trace_max.reshape(arms * n),
    )
    return theta_new.reshape(arms, n, k), p_new.reshape(arms, n, k, k)
