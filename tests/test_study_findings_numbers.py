"""The numbers findings 2-6 and 11 measure, and the sentences that state them, recomputed from
the runs' records: max |e| and final e of joints 1-3 per trial from ``q_d - q``, the last
estimates from the adaptation record. One reduced run (2 trials, so trial 0, the first and the
last adaptive trial differ) of the scenarios they need."""

from __future__ import annotations

import math

import numpy as np
import pytest

from puma_pin.study import findings as f
from puma_pin.study.run import Run, ScenarioResult, StudyResult, run_study
from puma_pin.study.scenarios import (
    CONVERGENCE,
    FRICTION,
    FULL_LOAD,
    HALF_LOAD,
    INACCURATE_LOAD,
    NEWTON_EULER,
    NO_LOAD,
    THESIS,
    WIDE_BOUNDS,
)

SPECS = [
    (NO_LOAD, THESIS), (NO_LOAD, NEWTON_EULER), (HALF_LOAD, THESIS), (FULL_LOAD, THESIS),
    (FRICTION, THESIS), (INACCURATE_LOAD, THESIS),
]  # fmt: skip


@pytest.fixture(scope="module")
def study() -> StudyResult:
    return run_study(SPECS, trials=2)


def _e(run: Run) -> np.ndarray:
    """(N+1, 3) the error of joints 1-3, deg."""
    return np.asarray(run.result.q_d - run.result.q)[:, :3] * (180.0 / math.pi)


def _max(r: ScenarioResult) -> np.ndarray:
    return np.array([np.abs(_e(run)).max(axis=0) for run in r.runs])


def _final(r: ScenarioResult) -> np.ndarray:
    return np.array([_e(run)[-1] for run in r.runs])


def _vec(x: np.ndarray, digits: int = 2) -> str:
    return "(" + ", ".join(f"{v:.{digits}f}" for v in x) + ")"


def test_friction_numbers_are_the_first_and_last_trials(study: StudyResult) -> None:
    finding = f.FRICTION_CHECK(study)
    m, fi = _max(study[(FRICTION, THESIS)]), _final(study[(FRICTION, THESIS)])
    free = _max(study[(NO_LOAD, THESIS)])
    n = finding.numbers
    assert set(n) == {"ct", "ratio", "last", "final_ct", "final_last"}
    np.testing.assert_allclose(n["ct"], m[0])
    np.testing.assert_allclose(n["last"], m[-1])
    np.testing.assert_allclose(n["ratio"], m[0] / free[0])
    np.testing.assert_allclose(n["final_ct"], np.abs(fi[0]))
    np.testing.assert_allclose(n["final_last"], np.abs(fi[-1]))
    assert f"{_vec(m[0])} deg, {_vec(m[0] / free[0])} x" in finding.measured


def test_inaccurate_load_numbers_are_joint_3s_first_and_last_trials(study: StudyResult) -> None:
    r = study[(INACCURATE_LOAD, THESIS)]
    n = f.INACCURATE_LOAD_CHECK(study).numbers
    m, fi = _max(r), np.abs(_final(r))
    np.testing.assert_allclose(n["ct"], m[0])
    np.testing.assert_allclose(n["last"], m[-1])
    expected = {
        "max3_ct": m[0, 2], "max3_last": m[-1, 2], "final3_ct": fi[0, 2], "final3_last": fi[-1, 2],
        "final3_change_pct": 100 * abs(fi[-1, 2] - fi[0, 2]) / fi[0, 2],
        "max3_change_pct": 100 * abs(m[-1, 2] - m[0, 2]) / m[0, 2],
        "missing_kg": r.scenario.payload - r.scenario.model_payload,
        "bias_pct": 100 * r.scenario.inertia_bias,
    }  # fmt: skip
    for key, value in expected.items():
        assert n[key] == pytest.approx(value, rel=1e-9), key


def _inaccurate(ct: list[float], last: list[float], f3: tuple[float, float]) -> dict[str, bool]:
    n = {
        "ct": np.array(ct), "last": np.array(last), "max3_ct": ct[2], "max3_last": last[2],
        "final3_ct": f3[0], "final3_last": f3[1],
    }  # fmt: skip
    return f.INACCURATE_LOAD_CHECK.parts(n, f.INACCURATE_LOAD_CHECK.thresholds)


def test_inaccurate_load_rule_at_its_boundaries() -> None:
    t = f.INACCURATE_LOAD_CHECK.thresholds
    better, grows, much = (
        "better (max |e| no larger)", "joint 3's max |e| grows slightly",
        "joint 3's final |e| much better",
    )  # fmt: skip
    equal = _inaccurate([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], (1.0, 1.0))
    assert equal[better] and not equal[grows] and not equal[much]
    edge = _inaccurate([1.0, 1.0, 1.0], [1.0, 1.0, 1.0 + t["slightly"]], (1.0, 0.1))
    assert not edge[grows] and not edge[better] and edge[much]
    inside = _inaccurate([1.0, 1.0, 1.0], [1.0, 1.0, 1.0 + t["slightly"] / 2], (1.0, t["much"]))
    assert inside[grows] and inside[better] and not inside[much]


def test_loads_numbers_per_load(study: StudyResult) -> None:
    finding = f.LOADS_CHECK(study)
    n = finding.numbers
    assert n["loads"] == (HALF_LOAD, FULL_LOAD)
    np.testing.assert_allclose(n["free"], _max(study[(NO_LOAD, THESIS)])[0])
    for name in n["loads"]:
        r = study[(name, THESIS)]
        assert set(n[name]) == {"max", "estimates", "upper"}
        np.testing.assert_allclose(n[name]["max"], _max(r))
        np.testing.assert_allclose(n[name]["estimates"], r.runs[-1].result.record[-1])
        np.testing.assert_allclose(n[name]["upper"], r.upper)
        m = _max(r)
        est = r.runs[-1].result.record[-1]
        assert (
            f"{name}: max |e| computed torque {_vec(m[0])}, last trial {_vec(m[-1])} deg; "
            f"Im2^, Im3^ end at {_vec(est[1:3], 3)} (upper {_vec(r.upper[1:3], 3)})"
        ) in finding.measured
    np.testing.assert_allclose(n["final3"], _final(study[(FULL_LOAD, THESIS)])[:, 2])


def _loads(m: list[list[float]], free: float = 1.0) -> dict[str, bool]:
    x = np.array(m)
    n = {
        "free": np.full(3, free), "loads": ("x",), "final3": np.array([-9.0, -9.0]),
        "x": {"max": x, "estimates": np.ones(3), "upper": np.ones(3)},
    }  # fmt: skip
    return f.LOADS_CHECK.parts(n, f.LOADS_CHECK.thresholds)


def test_loads_rule_at_its_boundaries() -> None:
    poor = f.LOADS_CHECK.thresholds["poor"]
    over = poor + 0.5
    assert not _loads([[poor, 1, 1], [over, 1, 1]])["x: both poor"]
    assert not _loads([[over, 1, 1], [1, 1, 1], [poor, 1, 1]])["x: both poor"]
    assert _loads([[over, 1, 1], [1, 1, 1], [over, 1, 1]])["x: both poor"]
    worse = "x: joint 2 worse every trial"
    assert _loads([[1, 1, 1], [1, 2, 1], [1, 3, 1]])[worse]
    assert _loads([[1, 2, 1], [1, 1, 1], [1, 3, 1]])[worse]  # the first trial below the start
    assert not _loads([[1, 1, 1], [1, 2, 1], [1, 3, 1], [1, 0.5, 1]])[worse]


def test_newton_euler_gap_is_the_two_baselines_largest_difference(study: StudyResult) -> None:
    a, b = study[(NO_LOAD, THESIS)], study[(NO_LOAD, NEWTON_EULER)]
    gap = float(np.max(np.abs(a.runs[0].result.q - b.runs[0].result.q)))
    assert gap > 0.0
    assert f.NEWTON_EULER_CHECK(study).numbers == {"gap": pytest.approx(gap, rel=1e-9, abs=0.0)}


def test_no_load_numbers_and_facts(study: StudyResult) -> None:
    r = study[(NO_LOAD, THESIS)]
    finding = f.NO_LOAD_CHECK(study)
    n = finding.numbers
    np.testing.assert_allclose(n["max"], _max(r))
    assert n["bias_pct"] == pytest.approx(100 * r.scenario.inertia_bias)
    assert n["lower_pct"] == pytest.approx(100 * r.scenario.bounds[0])
    assert n["bias_pct"] != 0.0 and n["lower_pct"] != 0.0
    facts = f.NO_LOAD_CHECK.facts
    t = f.NO_LOAD_CHECK.thresholds
    m = np.array([[1.0, 1, 1], [2.0, 1, 1], [2.0 + t["growth"] / 2, 1, 1]])
    on = {"max": m, "hits": [("Im1", "lower", 0.1)]}
    assert facts(on, t) == {
        "Im1^ on its lower bound": True,
        "another estimate on a bound": False,
        "joint 1 stalls": True,
    }
    m[1, 0] = 0.0  # the second-last trial, far from the last
    other = {"max": m, "hits": [("Im2", "upper", 0.1)]}
    assert facts(other, t) == {
        "Im1^ on its lower bound": False,
        "another estimate on a bound": True,
        "joint 1 stalls": False,
    }


def test_on_bounds_names_the_side_each_estimate_sits_on(study: StudyResult) -> None:
    r = study[(FULL_LOAD, THESIS)]
    est = r.runs[-1].result.record[-1]
    hits = f.on_bounds(r)
    assert hits, "full load drives Im2^ and Im3^ to a bound"
    for p, side, v in hits:
        k = r.parameters.index(p)
        bound = r.lower[k] if side == "lower" else r.upper[k]
        assert v == est[k] and np.isclose(v, bound, rtol=f.ON_BOUND_RTOL)
    assert any(side == "upper" for _, side, _ in hits)


def test_joint1_numbers_follow_the_diagonal_growth(study: StudyResult) -> None:
    r = study[(FULL_LOAD, THESIS)]
    n = f.JOINT1_CHECK(study).numbers
    m = _max(r)
    np.testing.assert_allclose(n["max"], m)
    growth = n["growth_pct"] / 100
    assert n["least"] == int(np.argmin(growth)) + 1
    order = list(np.argsort(growth))
    assert n["follows"] == [t for t, row in enumerate(m) if list(np.argsort(row)) == order]
    assert n["joint2_below"] == [t for t, row in enumerate(m) if row[1] < row[0]]


def test_fmt_prints_fixed_decimals() -> None:
    assert f._fmt(np.array([1.0, 2.5])) == "(1.00, 2.50)"
    assert f._fmt(np.array([1.0, 2.5]), 3) == "(1.000, 2.500)"
    assert f._fmt(np.array([[1.0], [2.0]]), 0) == "(1); (2)"


def test_convergence_states_the_final_estimates_to_four_decimals() -> None:
    study = run_study([(CONVERGENCE, THESIS)], trials=1)
    r = study[(CONVERGENCE, THESIS)]
    final = r.runs[-1].result.record[-1]
    assert f"after 1 trials {_vec(final, 4)}: " in f.CONVERGENCE_CHECK(study).measured


def test_wide_bounds_numbers_and_sentence() -> None:
    study = run_study([(FULL_LOAD, THESIS), (FULL_LOAD, WIDE_BOUNDS)], trials=1)
    a, b = study[(FULL_LOAD, THESIS)], study[(FULL_LOAD, WIDE_BOUNDS)]
    finding = f.WIDE_BOUNDS_CHECK(study)
    n = finding.numbers
    wide = b.runs[-1].result.record[-1][1:3]
    np.testing.assert_allclose(n["estimates_wide"], wide)
    np.testing.assert_allclose(n["upper"], a.upper[1:3])
    assert f"and {_vec(wide, 3)} ({n['upper_wide_pct']:+.0f} %)" in finding.measured
