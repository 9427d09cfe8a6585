"""The numerics of ``dynamics/validate.py``: the pass flag, the failures, the errors it measures.

The command line only prints what :func:`validate` returns, so a pass flag that ignores a
failing backend, or an error that is not the largest one, must fail here. Backends with a known,
planted error (the reference plus a fixed offset in one quantity) give the exact errors the
report must contain.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from puma_pin import AKB86, PinocchioDynamics
from puma_pin.dynamics import backends
from puma_pin.dynamics.interface import coupling_coefficients
from puma_pin.dynamics.validate import (
    QUANTITIES,
    RELATIVE_TOLERANCE,
    TOLERANCE,
    BackendReport,
    ValidationReport,
    random_states,
    validate,
)


def _entry(name: str, **errors: float) -> BackendReport:
    return BackendReport(name, dict(errors), {k: 0.0 for k in errors}, (1.0, 2.0), (0.1, 0.2))


def _report(*entries: BackendReport) -> ValidationReport:
    return ValidationReport("arm", 3, 0, TOLERANCE, (_entry("pinocchio"), *entries))


# ---- the pass flag and the failures list -------------------------------------------------------
def test_error_at_the_tolerance_passes_and_above_fails() -> None:
    at = _report(_entry("a", torque=TOLERANCE, gravity=0.0))
    assert at.passed and at.failures() == []
    above = _report(_entry("a", torque=0.0, gravity=TOLERANCE * 1.001))
    assert not above.passed
    assert above.failures() == [("a", "gravity", TOLERANCE * 1.001)]


@pytest.mark.parametrize("bad", range(3))
def test_one_failing_backend_fails_the_whole_report(bad: int) -> None:
    # whichever backend fails, first, middle or last, the flag is the AND of all of them
    entries = [_entry(n, torque=0.0, bias=1e-12) for n in ("a", "b", "c")]
    entries[bad] = _entry(entries[bad].name, torque=0.0, bias=1e-6)
    report = _report(*entries)
    assert not report.passed
    assert report.failures() == [(entries[bad].name, "bias", 1e-6)]


def test_failures_lists_every_error_above_the_tolerance() -> None:
    report = _report(
        _entry("a", torque=2e-9, mass_matrix=0.0, gravity=3e-9),
        _entry("b", torque=1e-10, forward_dynamics=4e-9),
    )
    assert report.failures() == [("a", "torque", 2e-9), ("a", "gravity", 3e-9),
                                 ("b", "forward_dynamics", 4e-9)]  # fmt: skip


def test_reference_only_report_passes_and_to_dict_carries_the_flag() -> None:
    only_ref = ValidationReport("arm", 1, 7, TOLERANCE, (_entry("pinocchio"),))
    assert only_ref.passed and only_ref.backends[0].is_reference
    assert not _entry("a", torque=0.0).is_reference
    failing = _report(_entry("a", torque=1.0))
    d = failing.to_dict()
    assert d["passed"] is False and d["samples"] == 3 and d["params"] == "arm"
    assert d["backends"][1]["max_abs"] == {"torque": 1.0}
    assert _report(_entry("a", torque=0.0)).to_dict()["passed"] is True


def test_the_allowance_is_absolute_plus_relative_to_the_scale() -> None:
    big = BackendReport("a", {"torque": 2e-3, "gravity": 2e-9}, {}, (1.0, 2.0), (0.1, 0.2),
                        {"torque": 1e10, "gravity": 1.0})  # fmt: skip
    report = _report(big)
    assert report.rtol == RELATIVE_TOLERANCE
    assert report.allowed(big, "torque") == TOLERANCE + RELATIVE_TOLERANCE * 1e10
    assert report.allowed(big, "mass_matrix") == TOLERANCE  # no scale: the absolute part alone
    # 2e-3 N m on torques of 1e10 N m passes; 2e-9 on a quantity of order one does not
    assert report.failures() == [("a", "gravity", 2e-9)]
    assert not _report(_entry("a", torque=math.nan)).passed  # a NaN error is no pass


# ---- validate() on planted errors ------------------------------------------------------------
OFFSET = 1e-6


class Planted:
    """The reference backend with an error ``OFFSET (1 + |q1|)`` added to one quantity's first
    entry: it differs from state to state, so the report must hold the largest, not the last."""

    def __init__(self, params: Any, which: str) -> None:
        self._ref = PinocchioDynamics(params)
        self.n, self.name, self.which = 6, f"planted_{which}", which

    def _bump(self, key: str, q: Any, x: np.ndarray) -> np.ndarray:
        x = np.array(x, dtype=float)
        if key == self.which:
            x.flat[0] += planted_error(q)
        return x

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        return self._bump("torque", q, self._ref.inverse_dynamics(q, qd, qdd))

    def mass_matrix(self, q: Any) -> np.ndarray:
        return self._bump("mass_matrix", q, self._ref.mass_matrix(q))

    def gravity(self, q: Any) -> np.ndarray:
        return self._bump("gravity", q, self._ref.gravity(q))

    def bias_torques(self, q: Any, qd: Any) -> np.ndarray:
        return self._bump("bias", q, self._ref.bias_torques(q, qd))

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> np.ndarray:
        return self._bump("forward_dynamics", q, self._ref.forward_dynamics(q, qd, tau))


def planted_error(q: Any) -> float:
    return OFFSET * (1.0 + abs(float(q[0])))


@pytest.fixture
def planted(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    names = []
    for key in QUANTITIES:
        name = f"planted_{key}"
        monkeypatch.setitem(
            backends.BACKENDS,
            name,
            lambda p, key=key: Planted(p, key),  # type: ignore[misc]
        )
        names.append(name)
    return names


def test_each_quantity_measured_on_its_own(planted: list[str]) -> None:
    samples, seed = 6, 5
    report = validate(samples=samples, seed=seed, backends=planted)
    qs, _, _ = random_states(6, samples, seed)
    errors = [planted_error(q) for q in qs]
    assert errors[-1] < max(errors)  # the largest error is not the last one
    assert not report.passed
    assert [b.name for b in report.backends] == ["pinocchio", *planted]
    for entry, key in zip(report.backends[1:], QUANTITIES, strict=True):
        assert set(entry.max_abs) == set(QUANTITIES) == set(entry.max_rel)
        for other, err in entry.max_abs.items():
            if other == key:
                assert err == pytest.approx(max(errors), rel=1e-6)
            else:
                assert err == 0.0, (entry.name, other)
    assert sorted(report.failures()) == sorted(
        (f"planted_{k}", k, report.backends[1 + i].max_abs[k]) for i, k in enumerate(QUANTITIES)
    )


def test_relative_error_is_against_the_largest_reference_entry(planted: list[str]) -> None:
    samples, seed = 4, 2
    report = validate(samples=samples, seed=seed, backends=["planted_gravity"])
    ref = PinocchioDynamics()
    qs, _, _ = random_states(6, samples, seed)
    want = max(planted_error(q) / np.max(np.abs(ref.gravity(q))) for q in qs)
    assert report.backends[1].max_rel["gravity"] == pytest.approx(want, rel=1e-6)
    assert report.backends[1].max_rel["torque"] == 0.0


def test_condition_numbers_and_couplings_over_the_states() -> None:
    samples, seed = 5, 11
    report = validate(samples=samples, seed=seed, backends=["explicit"])
    ref = PinocchioDynamics()
    qs, _, _ = random_states(6, samples, seed)
    ms = [ref.mass_matrix(q) for q in qs]
    conds = [np.linalg.cond(m) for m in ms]
    couplings = [np.max(coupling_coefficients(m) - np.eye(6)) for m in ms]
    for entry in report.backends:
        np.testing.assert_allclose(entry.condition_number, (min(conds), max(conds)), rtol=1e-9)
        np.testing.assert_allclose(
            entry.coupling_max_offdiag, (min(couplings), max(couplings)), rtol=1e-9
        )
    assert report.passed
    assert (report.samples, report.seed, report.tolerance) == (samples, seed, TOLERANCE)
    assert report.params == AKB86.name


def test_the_parameter_set_reaches_every_backend() -> None:
    loaded = AKB86.with_payload(2.3).with_friction([0.1] * 6, [0.3] * 6)
    report = validate(loaded, samples=2, backends=["newton_euler", "lagrange_euler"])
    # (had a backend been built from another set than the reference, it would fail)
    assert report.passed and report.params == loaded.name
    alone = validate(loaded, samples=2, backends=[])  # an empty list: the reference alone
    assert [b.name for b in alone.backends] == ["pinocchio"] and alone.passed


def test_default_backends_are_all_but_the_reference() -> None:
    calls: list[tuple[str, int]] = []
    report = validate(samples=2, progress=lambda name, done: calls.append((name, done)))
    names = [b.name for b in report.backends]
    assert names == ["pinocchio", *(b for b in backends.BACKENDS if b != "pinocchio")]
    assert calls == [(name, k) for name in names for k in (1, 2)]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"samples": 0}, "samples must be an integer >= 1"),
        ({"samples": True}, "samples must be an integer >= 1"),
        ({"samples": 2.0}, "samples must be an integer >= 1"),
        ({"seed": -1}, "seed must be an integer >= 0"),
        ({"seed": False}, "seed must be an integer >= 0"),
        ({"seed": 1.0}, "seed must be an integer >= 0"),
        ({"backends": ["explicit", "nope"]}, "backends must be names from"),
    ],
)
def test_bad_arguments_refused(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        validate(**{"samples": 1, **kwargs})


def test_smallest_samples_and_seed_accepted() -> None:
    report = validate(samples=1, seed=0, backends=["explicit"])
    assert report.samples == 1 and report.seed == 0 and report.passed


def test_random_states_ranges_and_seed() -> None:
    q, qd, qdd = random_states(6, 2000, 4)
    assert q.shape == qd.shape == qdd.shape == (2000, 6)
    for x, bound in ((q, math.pi), (qd, 3.0), (qdd, 10.0)):
        assert np.max(np.abs(x)) <= bound
        assert np.max(x) > 0.99 * bound and np.min(x) < -0.99 * bound
    again = random_states(6, 2000, 4)
    np.testing.assert_array_equal(again[0], q)
    assert not np.array_equal(random_states(6, 2000, 5)[0], q)
    assert not np.array_equal(qd, qdd / 10.0 * 3.0)  # three independent draws


def test_documented_defaults() -> None:
    import inspect

    defaults = {k: p.default for k, p in inspect.signature(validate).parameters.items()}
    assert defaults["samples"] == 100 and defaults["seed"] == 0 and defaults["params"] is AKB86
    report = validate(backends=[])  # the reference alone: cheap even at the default size
    assert (report.samples, report.seed, report.params) == (100, 0, AKB86.name)


# ---- the relative criterion on a huge payload ------------------------------------------------
HUGE_LOAD = 1e6  # kg, the largest payload a parameter set accepts (MAX_PAYLOAD)


def test_huge_payload_passes_on_its_relative_rounding() -> None:
    report = validate(AKB86.with_payload(HUGE_LOAD), samples=5, backends=["newton_euler"])
    entry = report.backends[1]
    # rounding alone exceeds the absolute tolerance on torques of 1e7 N m ...
    assert entry.max_abs["torque"] > TOLERANCE and entry.scale["torque"] > 1e6
    # ... but not the allowance relative to them, for every quantity
    assert report.passed, report.failures()
    for key, err in entry.max_abs.items():
        assert err <= report.allowed(entry, key)


class RelativelyWrong(Planted):
    """The reference with its torque wrong by ``1e-9`` relative: beyond any rounding."""

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        tau = self._ref.inverse_dynamics(q, qd, qdd)
        return tau * (1.0 + 1e-9)


def test_huge_payload_still_fails_a_real_discrepancy(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(backends.BACKENDS, "wrong", lambda p: RelativelyWrong(p, "none"))
    report = validate(AKB86.with_payload(HUGE_LOAD), samples=3, backends=["wrong"])
    entry = report.backends[1]
    assert [(b, k) for b, k, _ in report.failures()] == [("wrong", "torque")]
    assert entry.max_abs["torque"] > report.allowed(entry, "torque")
    assert entry.max_rel["torque"] == pytest.approx(1e-9, rel=1e-3)
