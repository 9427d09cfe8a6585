"""Cross-validation of every registered backend against Pinocchio (``puma-pin validate``).

Pure numerics: :func:`validate` returns a plain dictionary; printing and files are the CLI's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .backends import BACKENDS, REFERENCE
from .dynamics import Dynamics, coupling_coefficients
from .parameters import AKB86, ArmParameters

__all__ = ["QUANTITIES", "TOLERANCE", "validate"]

TOLERANCE = 1e-9
"""Largest absolute difference (N m, kg m^2, rad/s^2) accepted between a backend and Pinocchio."""

QUANTITIES: dict[str, Callable[[Dynamics, np.ndarray, np.ndarray, np.ndarray, np.ndarray], Any]] = {
    "torque": lambda d, q, qd, qdd, tau: d.inverse_dynamics(q, qd, qdd),
    "mass_matrix": lambda d, q, qd, qdd, tau: d.mass_matrix(q),
    "gravity": lambda d, q, qd, qdd, tau: d.gravity(q),
    "bias": lambda d, q, qd, qdd, tau: d.bias_torques(q, qd),
    "forward_dynamics": lambda d, q, qd, qdd, tau: d.forward_dynamics(q, qd, tau),
}
"""What is compared, each as a function of (backend, q, qd, qdd, tau)."""


def random_states(n: int, samples: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(samples, n) ``q`` in [-pi, pi], ``qd`` in [-3, 3] rad/s, ``qdd`` in [-10, 10] rad/s^2."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (samples, n)),
        rng.uniform(-3.0, 3.0, (samples, n)),
        rng.uniform(-10.0, 10.0, (samples, n)),
    )


def validate(
    params: ArmParameters = AKB86,
    samples: int = 100,
    seed: int = 0,
    backends: list[str] | None = None,
    progress: Callable[[str, int], None] | None = None,
) -> dict[str, Any]:
    """Compare backends with Pinocchio over random states.

    Parameters
    ----------
    params : ArmParameters
    samples : int
        Number of random states (> 0).
    seed : int
        Seed of the random states.
    backends : list of str, optional
        Names from :data:`~puma_pin.backends.BACKENDS`; default all but the reference.
    progress : callable, optional
        Called as ``progress(backend, samples_done)``.

    Returns
    -------
    dict
        ``{"params", "samples", "seed", "tolerance", "passed", "backends": {name: {quantity:
        {"max_abs", "max_rel"}, "condition_number": [min, max], "coupling_max_offdiag": [min,
        max]}}}``; the reference's own entry has only the conditioning figures.
    """
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    names = [b for b in BACKENDS if b != REFERENCE] if backends is None else list(backends)
    for b in names:
        if b not in BACKENDS:
            raise ValueError(f"backends must be names from {sorted(BACKENDS)}, got {b!r}")
    ref = BACKENDS[REFERENCE](params)
    qs, qds, qdds = random_states(ref.n, samples, seed)
    taus = [ref.inverse_dynamics(q, qd, qdd) for q, qd, qdd in zip(qs, qds, qdds, strict=True)]
    expected = {
        key: [f(ref, q, qd, qdd, tau) for q, qd, qdd, tau in zip(qs, qds, qdds, taus, strict=True)]
        for key, f in QUANTITIES.items()
    }
    report: dict[str, Any] = {
        "params": params.name,
        "samples": samples,
        "seed": seed,
        "tolerance": TOLERANCE,
        "backends": {},
    }
    passed = True
    for name in [REFERENCE, *names]:
        dyn = ref if name == REFERENCE else BACKENDS[name](params)
        entry: dict[str, Any] = {}
        errors = {key: [0.0, 0.0] for key in QUANTITIES}
        conds, couplings = [], []
        for s, (q, qd, qdd, tau) in enumerate(zip(qs, qds, qdds, taus, strict=True)):
            m = dyn.mass_matrix(q)
            conds.append(float(np.linalg.cond(m)))
            k = coupling_coefficients(m)
            couplings.append(float(np.max(k - np.eye(len(k)))))
            if name != REFERENCE:
                for key, f in QUANTITIES.items():
                    got, want = np.asarray(f(dyn, q, qd, qdd, tau)), np.asarray(expected[key][s])
                    diff = float(np.max(np.abs(got - want)))
                    rel = diff / max(float(np.max(np.abs(want))), 1e-300)
                    errors[key] = [max(errors[key][0], diff), max(errors[key][1], rel)]
            if progress is not None:
                progress(name, s + 1)
        if name != REFERENCE:
            for key, (abs_err, rel_err) in errors.items():
                entry[key] = {"max_abs": abs_err, "max_rel": rel_err}
                passed &= abs_err <= TOLERANCE
        entry["condition_number"] = [min(conds), max(conds)]
        entry["coupling_max_offdiag"] = [min(couplings), max(couplings)]
        report["backends"][name] = entry
    report["passed"] = passed
    return report
