"""Cross-validation of every registered backend against Pinocchio (``puma-pin validate``).

Pure numerics: :func:`validate` returns a frozen :class:`ValidationReport`; printing and files
are the command line's.

The pass criterion is relative to the size of what is compared: a quantity agrees when its
largest absolute error over the states is at most ``atol + rtol * scale``, with ``atol =``
:data:`TOLERANCE`, ``rtol =`` :data:`RELATIVE_TOLERANCE` and ``scale`` the largest ``|entry|``
of that quantity over the states, the backend's and the reference's (times the largest
``cond(M)`` of the reference for forward dynamics, whose rounding error the conditioning of
``M`` amplifies).
On the bare arm the scale is of order 1-100 and the absolute term decides; with a payload of
1e6 kg the torques are of order 1e7 N m, rounding alone differs by a few 1e-9 N m, and the
relative term decides.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .._checks import FloatArray, check_names
from ..model.parameters import AKB86, ArmParameters
from .backends import BACKENDS, REFERENCE
from .interface import Dynamics, coupling_coefficients

__all__ = [
    "QUANTITIES",
    "RELATIVE_TOLERANCE",
    "TOLERANCE",
    "BackendReport",
    "ValidationReport",
    "validate",
]

TOLERANCE = 1e-9
"""The absolute part ``atol`` of the accepted difference (N m, kg m^2, rad/s^2) between a backend
and Pinocchio: what decides for quantities of order one."""

RELATIVE_TOLERANCE = 1e-12
"""The relative part ``rtol``: the accepted difference is ``atol + rtol * scale``. Independent
implementations agree to a few 1e-16 relative (measured: at most 3e-15 of the scale for torques
and ``M``, 2e-16 of ``cond(M) * scale`` for accelerations, payloads 0 to 1e9 kg), so 1e-12 leaves
a margin of 300 while a real discrepancy (a constant wrong in its 9th digit) still fails."""

Quantity = Callable[[Dynamics, FloatArray, FloatArray, FloatArray, FloatArray], Any]

QUANTITIES: dict[str, tuple[str, Quantity]] = {
    "torque": ("N m", lambda d, q, qd, qdd, tau: d.inverse_dynamics(q, qd, qdd)),
    "mass_matrix": ("kg m^2", lambda d, q, qd, qdd, tau: d.mass_matrix(q)),
    "gravity": ("N m", lambda d, q, qd, qdd, tau: d.gravity(q)),
    "bias": ("N m", lambda d, q, qd, qdd, tau: d.bias_torques(q, qd)),
    "forward_dynamics": ("rad/s^2", lambda d, q, qd, qdd, tau: d.forward_dynamics(q, qd, tau)),
}
"""What is compared: name -> (unit, function of (backend, q, qd, qdd, tau))."""


@dataclass(frozen=True)
class BackendReport:
    """One backend's agreement with the reference over the sampled states.

    Attributes
    ----------
    name : str
    max_abs, max_rel : dict of quantity -> float
        Largest absolute (in the quantity's unit) and relative error; empty for the reference.
    condition_number : (float, float)
        Range of cond(M) over the states.
    coupling_max_offdiag : (float, float)
        Range of the largest off-diagonal coupling coefficient ``k_ij``.
    scale : dict of quantity -> float
        The ``scale`` of the relative tolerance (see the module): the largest ``|entry|`` over
        the states, times the reference's largest cond(M) for forward dynamics. Empty for the
        reference; a quantity missing from it is held to the absolute tolerance alone.
    """

    name: str
    max_abs: dict[str, float]
    max_rel: dict[str, float]
    condition_number: tuple[float, float]
    coupling_max_offdiag: tuple[float, float]
    scale: dict[str, float] = field(default_factory=dict)

    @property
    def is_reference(self) -> bool:
        return not self.max_abs


@dataclass(frozen=True)
class ValidationReport:
    """The result of :func:`validate`; ``passed`` when every error is within its allowance.

    Attributes
    ----------
    tolerance, rtol : float
        ``atol`` and ``rtol``: a quantity's largest error may be
        :meth:`allowed` ``= tolerance + rtol * scale`` (see the module).
    """

    params: str
    samples: int
    seed: int
    tolerance: float
    backends: tuple[BackendReport, ...]
    rtol: float = RELATIVE_TOLERANCE

    def allowed(self, backend: BackendReport, quantity: str) -> float:
        """The largest error accepted for ``quantity`` of ``backend``: ``atol + rtol * scale``."""
        return self.tolerance + self.rtol * backend.scale.get(quantity, 0.0)

    @property
    def passed(self) -> bool:
        return not self.failures()

    def failures(self) -> list[tuple[str, str, float]]:
        """(backend, quantity, error) of every error above its allowance (:meth:`allowed`)."""
        return [
            (b.name, key, err)
            for b in self.backends
            for key, err in b.max_abs.items()
            if not err <= self.allowed(b, key)  # a NaN error fails too
        ]

    def to_dict(self) -> dict[str, Any]:
        """Plain data for JSON, with ``passed``."""
        return {**asdict(self), "passed": self.passed}


def random_states(n: int, samples: int, seed: int) -> tuple[FloatArray, FloatArray, FloatArray]:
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
) -> ValidationReport:
    """Compare backends with Pinocchio over random states.

    A quantity passes when its largest absolute error is at most ``atol + rtol * scale``
    (``TOLERANCE``, ``RELATIVE_TOLERANCE``; ``scale`` the largest ``|entry|`` of the
    quantity over the states, times the largest cond(M) for forward dynamics), so a huge payload
    is judged on its rounding relative to its huge torques, and a bare arm on ``atol``.

    Parameters
    ----------
    params : ArmParameters
        The arm; default AKB86.
    samples : int
        Number of random states (>= 1).
    seed : int
        Seed of the random states (>= 0).
    backends : list of str, optional
        Names from :data:`~puma_pin.dynamics.backends.BACKENDS`; default all but the reference.
    progress : callable, optional
        Called as ``progress(backend, samples_done)``.

    Returns
    -------
    ValidationReport
        Per backend and quantity the largest error and its bound; ``passed`` if all pass.

    Examples
    --------
    >>> report = validate(samples=2, backends=["explicit"])
    >>> report.passed, [b.name for b in report.backends]
    (True, ['pinocchio', 'explicit'])
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ValueError(f"samples must be an integer >= 1, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    names = (
        [b for b in BACKENDS if b != REFERENCE]
        if backends is None
        else list(check_names("backends", backends))
    )
    for b in names:
        if b not in BACKENDS:
            raise ValueError(f"backends must be names from {sorted(BACKENDS)}, got {b!r}")
    ref = BACKENDS[REFERENCE](params)
    qs, qds, qdds = random_states(ref.n, samples, seed)
    taus = [ref.inverse_dynamics(q, qd, qdd) for q, qd, qdd in zip(qs, qds, qdds, strict=True)]
    states = list(zip(qs, qds, qdds, taus, strict=True))
    expected = {key: [f(ref, *s) for s in states] for key, (_, f) in QUANTITIES.items()}
    reports = []
    worst_cond = 1.0
    for name in [REFERENCE, *names]:
        dyn = ref if name == REFERENCE else BACKENDS[name](params)
        max_abs: dict[str, float] = {}
        max_rel: dict[str, float] = {}
        scale: dict[str, float] = {}
        conds, couplings = [], []
        for s, state in enumerate(states):
            m = dyn.mass_matrix(state[0])
            conds.append(float(np.linalg.cond(m)))
            k = coupling_coefficients(m)
            couplings.append(float(np.max(k - np.eye(len(k)))))
            if name != REFERENCE:
                for key, (_, f) in QUANTITIES.items():
                    got, want = np.asarray(f(dyn, *state)), np.asarray(expected[key][s])
                    diff = float(np.max(np.abs(got - want)))
                    rel = diff / max(float(np.max(np.abs(want))), 1e-300)
                    size = max(float(np.max(np.abs(got))), float(np.max(np.abs(want))))
                    max_abs[key] = max(max_abs.get(key, 0.0), diff)
                    max_rel[key] = max(max_rel.get(key, 0.0), rel)
                    scale[key] = max(scale.get(key, 0.0), size)
            if progress is not None:
                progress(name, s + 1)
        if name == REFERENCE:
            worst_cond = max(conds)  # the reference's: a wrong M cannot widen its own allowance
        elif "forward_dynamics" in scale:  # M^-1 amplifies rounding by up to cond(M)
            scale["forward_dynamics"] *= worst_cond
        reports.append(
            BackendReport(
                name,
                max_abs,
                max_rel,
                (min(conds), max(conds)),
                (min(couplings), max(couplings)),
                scale,
            )
        )
    return ValidationReport(
        params.name, samples, seed, TOLERANCE, tuple(reports), RELATIVE_TOLERANCE
    )
