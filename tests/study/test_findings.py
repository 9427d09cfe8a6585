"""Every finding and chapter-5 claim read for its values: measured numbers on both sides of each
threshold flip the verdict, and the narrative's words follow the numbers (a sentence of one side
never appears in the other's text). Synthetic numbers and synthetic results, no simulation.

The numbers the variant findings measure, read from the runs they need: the 1 ms hold and
the exact start of finding 1, the larger Gamma (9), the wider bounds (10), friction under load
(12) and the link inertias (13), each recomputed here from the runs' raw records. One reduced
run (2 trials) of the scenarios those findings need.

The chapter-5 verdicts do not depend on the machine: the same verdicts on a machine a
thousand times slower or faster (the timer monkeypatched), and C5's rule read back.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from puma_pin import ControllerState, SimulationSettings
from puma_pin.sim.simulate import SimulationResult
from puma_pin.study import controllers as c5
from puma_pin.study import findings as f
from puma_pin.study.controllers import ADAPTIVE, CASES, TIMED_CLAIMS, chapter5_claims
from puma_pin.study.findings import AGREES, DISAGREES, NOT_RUN, PART, Check, verdict
from puma_pin.study.run import Run, ScenarioResult, StudyResult, run_study
from puma_pin.study.scenarios import (
    CONVERGENCE,
    EXACT_START,
    FRICTION,
    FRICTION_LOAD,
    FULL_LOAD,
    HALF_LOAD,
    HOLD_1MS,
    INACCURATE_LOAD,
    LARGE_GAMMA,
    LINK_INERTIAS,
    NEWTON_EULER,
    NO_LOAD,
    THESIS,
    WIDE_BOUNDS,
    scenario,
)

TRUTH = np.array([1.14, 4.71, 0.827])


def test_one_verdict_function() -> None:
    assert verdict([True, True]) == AGREES
    assert verdict([True, False]) == PART
    assert verdict([False, False]) == DISAGREES
    assert verdict([True], required=[False]) == DISAGREES  # a required part fails
    assert verdict([False], required=[True]) == PART


def _text(x: Any) -> str:
    return x.measured + " " + x.reason


def _flips(check: Check, low: dict[str, Any], high: dict[str, Any]) -> tuple[Any, Any]:
    a, b = check.judge(low), check.judge(high)
    assert a.verdict != b.verdict, (a.verdict, b.verdict)
    return a, b


# -- 1 convergence ---------------------------------------------------------------------------
def _conv(rel: float, removed: float = 0.6, **extra: Any) -> dict[str, Any]:
    r = np.full(3, rel)
    step = np.array([0.06, 0.03, 0.01])
    n = {"trials": 10, "final": TRUTH * (1 + r), "rel": r, "removed": np.full(3, removed)}
    n.update({"step": step, "rel_pct": 100 * r, "removed_pct": np.full(3, 100 * removed)})
    return {**n, **extra}


def test_convergence_within_threshold_both_sides() -> None:
    inside, outside = _flips(f.CONVERGENCE_CHECK, _conv(0.049), _conv(0.051))
    assert inside.verdict == AGREES and "Not met" not in inside.reason
    assert outside.verdict == PART and outside.reason.endswith("Not met: within 5 % of the truth.")
    on, off = _flips(f.CONVERGENCE_CHECK, _conv(0.0009), _conv(0.0011))
    assert on.reason.endswith("Not met: not on the truth.") and off.verdict == AGREES
    away = f.CONVERGENCE_CHECK.judge(_conv(0.03, removed=-0.1))
    assert away.reason.endswith("Not met: every estimate moved toward the truth.")


def test_convergence_narrative_follows_the_hold_and_the_exact_start() -> None:
    closer = f.CONVERGENCE_CHECK.judge(
        _conv(0.03, hold_rel_pct=np.full(3, 1.0), held_rel_pct=np.full(3, 3.0))
    )
    farther = f.CONVERGENCE_CHECK.judge(
        _conv(0.03, hold_rel_pct=np.full(3, 4.0), held_rel_pct=np.full(3, 3.0))
    )
    assert "bias the discrete update" in closer.reason and "not closer" not in closer.reason
    assert "not closer than with 5 ms" in farther.reason and "bias" not in farther.reason
    assert "(4.0, 4.0, 4.0) % from the truth" in farther.reason
    moved = f.CONVERGENCE_CHECK.judge(_conv(0.03, exact_rel_pct=np.full(3, 2.0), exact_trials=10))
    still = f.CONVERGENCE_CHECK.judge(_conv(0.03, exact_rel_pct=np.full(3, 0.01), exact_trials=10))
    assert "the hold alone moves them" in moved.reason and "stay within" not in moved.reason
    assert "stay within 0.1 %" in still.reason and "moves them" not in still.reason
    plain = f.CONVERGENCE_CHECK.judge(_conv(0.03))
    assert "1 ms" not in plain.reason and "Started on the truth" not in plain.reason


def test_convergence_says_how_the_change_per_trial_went() -> None:
    falling = f.CONVERGENCE_CHECK.judge(_conv(0.03))
    rising = f.CONVERGENCE_CHECK.judge({**_conv(0.03), "step": np.array([0.01, 0.02, 0.05])})
    assert "falls from 0.0600 to 0.0100" in falling.measured
    assert "rises from 0.0100 to 0.0500" in rising.measured and "falls" not in rising.measured


# -- 2 no load -------------------------------------------------------------------------------
def _no_load(last_growth: float = -0.1, hits: Any = (), stall: float = 0.0) -> dict[str, Any]:
    m = np.array([[0.8, 0.8, 0.7], [0.7, 0.7, 0.6], [0.6, 0.6, 0.5]])
    m = np.vstack([m, m[-1] + [stall, 0.0, last_growth]])
    return {"max": m, "hits": list(hits), "bias_pct": 10.0, "lower_pct": -10.0}


def test_no_load_growth_threshold_both_sides() -> None:
    below, above = _flips(f.NO_LOAD_CHECK, _no_load(0.0009), _no_load(0.0011))
    assert below.verdict == AGREES and "never growing on joints [1, 2, 3]" in below.measured
    assert above.verdict == PART and "never growing on joints [1, 2]" in above.measured
    assert above.reason.endswith("Not met: max |e| never grows on every joint.")


def test_no_load_names_the_estimate_on_a_bound_it_saw() -> None:
    im1 = f.NO_LOAD_CHECK.judge(_no_load(hits=[("Im1", "lower", 1.026)]))
    assert "Im1^ on its lower bound (1.026)" in im1.measured
    assert "Im1^ goes as far down as its -10 % bound" in im1.reason
    assert "joint 1's error then stalls" in im1.reason and "still changes" not in im1.reason
    moving = f.NO_LOAD_CHECK.judge(_no_load(hits=[("Im1", "lower", 1.026)], stall=-0.01))
    assert "still changes" in moving.reason and "stalls" not in moving.reason
    other = f.NO_LOAD_CHECK.judge(_no_load(hits=[("I1", "lower", 1.398)]))
    assert "Im1^" not in _text(other) and "stops adapting there" in other.reason
    none = f.NO_LOAD_CHECK.judge(_no_load())
    assert "bound" not in none.measured and "stops adapting" not in none.reason


# -- 3 loads ---------------------------------------------------------------------------------
def _loads(
    poor: float = 4.0, final3: float = -8.6, saturated: bool = True, worse: bool = True
) -> dict[str, Any]:
    upper = np.array([1.311, 5.4165, 0.951])
    est = upper if saturated else upper * np.array([1.0, 0.9, 0.9])
    j2 = [0.5, 0.6, 0.7, 0.8] if worse else [0.5, 0.4, 0.3, 0.2]
    m = np.array([[0.3, j2[k], 1.0 * poor] for k in range(4)])
    load = {"max": m, "estimates": est, "upper": upper}
    return {
        "free": np.array([0.8, 0.8, 1.0]),
        "loads": ("half-load", FULL_LOAD),
        "half-load": load,
        FULL_LOAD: load,
        "final3": np.array([-9.0, final3, final3, final3]),
    }


def test_loads_thresholds_both_sides() -> None:
    beyond, short = _flips(f.LOADS_CHECK, _loads(final3=-8.51), _loads(final3=-8.49))
    assert beyond.verdict == AGREES
    assert short.reason.endswith("Not met: full-load: joint 3 ends below -8.5 deg.")
    poor, fine = f.LOADS_CHECK.judge(_loads(poor=3.01)), f.LOADS_CHECK.judge(_loads(poor=2.99))
    assert "both poor" not in poor.reason and "half-load: both poor" in fine.reason
    better = f.LOADS_CHECK.judge(_loads(worse=False))
    assert "joint 2 worse every trial" in better.reason.split("Not met:")[1]


def test_loads_explains_only_estimates_that_stop_short_of_their_bounds() -> None:
    on, short = f.LOADS_CHECK.judge(_loads()), f.LOADS_CHECK.judge(_loads(saturated=False))
    assert "gravitational" not in on.reason and "Not met" not in on.reason
    assert "gravitational" in short.reason
    assert "Not met: half-load: Im2^ and Im3^ saturated" in short.reason


# -- 4 friction ------------------------------------------------------------------------------
def _friction(ratio: float, last: float = 0.4, final_last: float = 0.3) -> dict[str, Any]:
    ct = np.full(3, 0.8)
    return {
        "ct": ct,
        "ratio": np.full(3, ratio),
        "last": np.full(3, last),
        "final_ct": np.full(3, 0.6),
        "final_last": np.full(3, final_last),
    }


def test_friction_thresholds_both_sides() -> None:
    similar, drastic = _flips(f.FRICTION_CHECK, _friction(1.24), _friction(1.26))
    assert similar.verdict == AGREES
    assert drastic.reason.endswith("Not met: not drastically different.")
    assert f.FRICTION_CHECK.judge(_friction(1.0, last=0.81)).reason.endswith("max |e| reduced.")
    worse_final = f.FRICTION_CHECK.judge(_friction(1.0, final_last=0.61))
    assert worse_final.reason.endswith("final |e| reduced.")


# -- 5 inaccurate load -----------------------------------------------------------------------
def _inaccurate(max3: float, final3: float) -> dict[str, Any]:
    """Joint 3's max |e| and |final| of the last trial, against 0.5 and 0.2 for computed torque."""
    ct, last = np.array([0.7, 0.76, 0.5]), np.array([0.4, 0.5, max3])
    return {
        "ct": ct, "last": last, "max3_ct": 0.5, "max3_last": max3, "final3_ct": 0.2,
        "final3_last": final3, "final3_change_pct": 100 * abs(1 - final3 / 0.2),
        "max3_change_pct": 100 * abs(max3 / 0.5 - 1), "missing_kg": 0.15, "bias_pct": 10.0,
    }  # fmt: skip


def test_inaccurate_load_joint3_max_words_follow_the_numbers() -> None:
    falls = f.INACCURATE_LOAD_CHECK.judge(_inaccurate(0.3, 0.05))
    slight = f.INACCURATE_LOAD_CHECK.judge(_inaccurate(0.6, 0.05))  # +20 %: under +25 %
    much = f.INACCURATE_LOAD_CHECK.judge(_inaccurate(0.65, 0.05))  # +30 %
    assert "maximum error falls (0.500 -> 0.300 deg)" in falls.reason
    assert "grows" not in falls.reason.split("Not met")[0].split("rule's half")[-1]
    assert "grows slightly (0.500 -> 0.600 deg)" in slight.reason and slight.verdict == AGREES
    assert "falls (" not in slight.reason and "more than slightly" not in slight.reason
    assert "grows by 30 %" in much.reason and "more than slightly" in much.reason
    assert much.verdict == PART and "better (max |e| no larger)" in much.reason.split("Not met")[1]
    assert "the adaptation corrects" not in much.reason  # not better: no claim that it corrects


def test_inaccurate_load_final_words_follow_the_numbers_both_sides_of_half() -> None:
    past, short = _flips(f.INACCURATE_LOAD_CHECK, _inaccurate(0.6, 0.099), _inaccurate(0.6, 0.102))
    assert "falls by 50 %, past the rule's half" in past.reason
    assert "short of" not in past.reason
    assert "falls by 49 %: better, but short of the rule's half" in short.reason
    assert "past the rule's half" not in short.reason
    rises = f.INACCURATE_LOAD_CHECK.judge(_inaccurate(0.3, 0.25))
    assert "does not fall (0.200 -> 0.250 deg)" in rises.reason and "falls by" not in rises.reason


# -- 6, 7 ------------------------------------------------------------------------------------
def test_newton_euler_round_off_both_sides() -> None:
    same, apart = _flips(f.NEWTON_EULER_CHECK, {"gap": 0.9e-9}, {"gap": 1.1e-9})
    assert (same.verdict, apart.verdict) == (AGREES, DISAGREES)
    assert "rule: agrees below 1e-9 rad" in same.reason


def test_quintic_extremes_both_sides() -> None:
    n = {"t_max": 0.2401, "t_min": 0.7599, "qdd_max": 23.0, "qdd_min": -23.0}
    near, far = _flips(f.QUINTIC_CHECK, n, {**n, "t_max": 0.2299})
    assert near.verdict == AGREES and far.verdict == PART
    unequal = f.QUINTIC_CHECK.judge({**n, "qdd_min": -22.0})
    assert unequal.reason.endswith("Not met: equal magnitudes.")
    measured = f.QUINTIC_CHECK(StudyResult(()))  # the real quintic: (3 -+ sqrt 3) / 6
    assert measured.numbers["t_max"] == pytest.approx((3 - np.sqrt(3)) / 6, abs=1e-5)


# -- 8 excitation ----------------------------------------------------------------------------
def _excitation(moved: list[float], condition: float = 1.0) -> dict[str, Any]:
    d = np.array([0.25, 0.5, 1.0, 2.0])
    return {
        "durations": d, "lam": 17.14 / d**3, "condition": np.full(4, condition),
        "moved": np.array(moved), "jerk_ratio": 8.0, "second": 0.5,
    }  # fmt: skip


def test_excitation_both_sides_and_the_fastest_path_sentence() -> None:
    faster, slower = _flips(
        f.EXCITATION_CHECK,
        _excitation([0.06, 0.05, 0.03, 0.01]),
        _excitation([0.03, 0.06, 0.03, 0.01]),
    )
    assert faster.verdict == AGREES and "move less, not more" not in faster.reason
    assert (
        slower.verdict == PART
        and "move less, not more: its jerk is 8 times the 0.5 s" in slower.reason
    )
    assert "condition number 1 whatever T" in faster.reason
    skewed = f.EXCITATION_CHECK.judge(_excitation([0.06, 0.05, 0.03, 0.01], condition=3.0))
    assert "condition number 1" not in skewed.reason


# -- 9, 10 -----------------------------------------------------------------------------------
def test_load_gamma_both_sides() -> None:
    g = {"gamma_small": np.array([0.5, 0.5, 0.05]), "gamma_large": np.array([2.0, 2.0, 0.2])}
    sooner, later = _flips(
        f.LOAD_GAMMA_CHECK, {**g, "small": 0.16, "large": 0.095}, {**g, "small": 0.16, "large": 0.2}
    )
    assert (sooner.verdict, later.verdict) == (AGREES, DISAGREES)
    assert "with diag(2, 2, 0.2), 0.160 s with diag(0.5, 0.5, 0.05)" in sooner.measured


def _wide(final3_wide: float, im3_wide: float = 1.24) -> dict[str, Any]:
    return {
        "final": np.array([0.5, 1.4, 8.0]), "final_wide": np.array([0.2, 1.4, final3_wide]),
        "estimates": np.array([4.4, 0.951]), "estimates_wide": np.array([4.8, im3_wide]),
        "upper": np.array([5.4165, 0.951]), "upper_pct": 15.0, "upper_wide_pct": 50.0,
    }  # fmt: skip


def test_wide_bounds_threshold_both_sides() -> None:
    improved, not_improved = _flips(f.WIDE_BOUNDS_CHECK, _wide(6.39), _wide(6.41))
    assert (improved.verdict, not_improved.verdict) == (DISAGREES, AGREES)
    assert "may have widened the bounds less" in improved.reason
    assert "may have widened" not in not_improved.reason


def test_wide_bounds_says_im3_rises_only_when_it_rose() -> None:
    rose = f.WIDE_BOUNDS_CHECK.judge(_wide(6.1))
    stayed = f.WIDE_BOUNDS_CHECK.judge(_wide(6.1, im3_wide=0.95))
    assert "Im3^ rises past +15 %" in rose.reason and "does not remove it" in rose.reason
    assert "rises" not in stayed.reason and "stays within +15 %" in stayed.reason
    removed = f.WIDE_BOUNDS_CHECK.judge(_wide(0.4))
    assert "ends under 0.5 deg" in removed.reason and "does not remove" not in removed.reason
    no_fall = f.WIDE_BOUNDS_CHECK.judge(_wide(8.5))
    assert "does not fall" in no_fall.reason and "answers more" not in no_fall.reason


# -- 11 joint 1 ------------------------------------------------------------------------------
def _joint1(m: list[list[float]], growth: list[float]) -> dict[str, Any]:
    m_, g = np.array(m), np.array(growth)
    return {
        "max": m_,
        "growth_pct": g,
        "least": int(np.argmin(g)) + 1,
        "follows": [t for t, row in enumerate(m_) if list(np.argsort(row)) == list(np.argsort(g))],
        "joint2_below": [t for t, row in enumerate(m_) if row[1] < row[0]],
    }


def test_joint1_both_sides_and_the_premise() -> None:
    small, big = _flips(
        f.JOINT1_CHECK,
        _joint1([[0.5, 0.8, 9.0], [0.5, 0.9, 8.0]], [10.0, 20.0, 40.0]),
        _joint1([[1.3, 0.8, 9.0], [1.2, 1.4, 8.0]], [32.0, 20.0, 42.0]),
    )
    assert small.verdict == AGREES and "The premise holds: D11 grows least." in small.reason
    assert "rank as the growth of D_ii in every trial" in small.reason
    assert "below joint 1's" not in small.reason
    assert big.verdict == PART and "D22 grows least, not D11" in big.reason
    assert "in trials [0] only" in big.reason and "below joint 1's in trials [0]" in big.reason


# -- 12 loads with friction ------------------------------------------------------------------
def _friction_loads(change: float) -> dict[str, Any]:
    fa = np.array([[-1.0, -2.0, -5.0], [-1.0, -2.0, -4.0]])
    fb = fa.copy()
    fb[1, 2] += change
    load = {"final": fa, "final_friction": fb}
    return {"loads": ("half-load", FULL_LOAD), "half-load": load, FULL_LOAD: load}


def test_friction_loads_threshold_both_sides() -> None:
    similar, apart = _flips(f.FRICTION_LOADS_CHECK, _friction_loads(0.79), _friction_loads(0.81))
    assert similar.verdict == AGREES and apart.verdict == DISAGREES
    assert (
        "changes by at most 0.810 deg" in apart.measured and "(trial 1, joint 3)" in apart.measured
    )
    small = f.FRICTION_LOADS_CHECK.judge(_friction_loads(0.09))  # 0.1 deg: similar either way
    assert small.verdict == AGREES


# -- 13 link inertias ------------------------------------------------------------------------
def test_link_inertias_both_sides_and_the_explanation_only_when_it_disagrees() -> None:
    n = {"motor": np.array([0.51, 0.58, 0.3]), "motor_names": "Im1, Im2, Im3",
         "link_names": "I1, I2, I6"}  # fmt: skip
    worse, better = _flips(
        f.LINK_INERTIAS_CHECK,
        {**n, "link": np.array([0.5, 0.59, 0.3])},
        {**n, "link": np.array([0.41, 0.5, 0.3])},
    )
    assert worse.verdict == AGREES and "sit on the mass matrix" not in worse.reason
    assert better.verdict == DISAGREES and "I1, I2, I6 sit on the mass matrix" in better.reason


# -- chapter 5 -------------------------------------------------------------------------------
TWO_CASES = ["no-load", "full-load"]


def test_c1_bound_both_sides() -> None:
    n = {"cases": TWO_CASES, "diverged": [False, False]}
    within, beyond = _flips(
        c5.C1, {**n, "ratio": np.array([0.9, 1.99])}, {**n, "ratio": np.array([0.9, 2.01])}
    )
    assert within.verdict == AGREES and beyond.verdict == PART
    assert "full-load: never diverges, within twice" in beyond.reason.split("Not met:")[1]
    lost = c5.C1.judge({**n, "ratio": np.array([0.9, 0.9]), "diverged": [True, True]})
    assert lost.verdict == DISAGREES and "diverged: no-load, full-load" in lost.measured


def test_c2_needs_a_reviewed_scheme_to_degrade() -> None:
    grew = ["lpac on no-load (0.06 -> 0.29 deg)"]
    agrees = c5.C2.judge({"grew": grew, "craig_grew": []})
    part = c5.C2.judge({"grew": grew, "craig_grew": ["full-load"]})
    none = c5.C2.judge({"grew": [], "craig_grew": []})
    both_none = c5.C2.judge({"grew": [], "craig_grew": ["full-load"]})
    assert (agrees.verdict, part.verdict) == (AGREES, PART)
    assert none.verdict == DISAGREES == both_none.verdict  # the required part fails
    assert "Craig's: full-load" in part.measured and "Craig's: none" in agrees.measured


def test_c3_factor_both_sides() -> None:
    inside, outside = _flips(
        c5.C3, {"cases": TWO_CASES, "ratio": np.array([1.49, 0.67])},
        {"cases": TWO_CASES, "ratio": np.array([1.51, 0.67])},
    )  # fmt: skip
    assert inside.verdict == AGREES and outside.verdict == PART
    low = c5.C3.judge({"cases": TWO_CASES, "ratio": np.array([0.66, 0.6])})
    assert low.verdict == DISAGREES


def test_c4_cheaper_both_sides() -> None:
    cheaper, dearer = _flips(
        c5.C4, {"cases": TWO_CASES, "ratio": np.array([0.99, 0.5])},
        {"cases": TWO_CASES, "ratio": np.array([1.01, 1.2])},
    )  # fmt: skip
    assert (cheaper.verdict, dearer.verdict) == (AGREES, DISAGREES)


def test_c5_names_the_pairs_beyond_the_bound_and_only_those() -> None:
    n = {"steps": 5, "period_ms": 5.0, "period_us": 5000.0, "slowest": "lpac", "slowest_us": 400.0}
    ok = c5.C5.judge({**n, "pairs": {"mrac on no-load": 1.99, "lpac on no-load": 0.5}})
    bad = c5.C5.judge({**n, "pairs": {"mrac on no-load": 2.01, "lpac on no-load": float("nan")}})
    assert ok.verdict == AGREES and "diverge: none (of 2" in ok.measured
    assert bad.verdict == DISAGREES
    assert "mrac on no-load (2.01 x); lpac on no-load (diverged)" in bad.measured
    assert "400 us against the 5000 us period" in bad.measured


# -- measures on synthetic results -----------------------------------------------------------
def _result(errors_deg: list[list[float]], estimates: list[list[float]] | None = None) -> Any:
    """A no-load ScenarioResult whose trial k has |e| = errors_deg[k] on joints 1-3 (constant
    over the trial, the sign negative so the final error is -|e|) and adapted estimates."""
    s = scenario(NO_LOAD).with_(trials=len(errors_deg) - 1)
    t = np.linspace(0.0, 0.5, 6)
    runs = []
    for k, e in enumerate(errors_deg):
        q_d = np.full((6, 6), 0.5)
        q = q_d + np.radians(np.array([*e, 0.0, 0.0, 0.0]))
        est = np.array(estimates[k - 1] if estimates and k else TRUTH)
        result = SimulationResult(
            t=t, q=q, qd=np.zeros((6, 6)), qdd=np.zeros((6, 6)), tau=np.zeros((6, 6)), q_d=q_d,
            qd_d=np.zeros((6, 6)), qdd_d=np.zeros((6, 6)), record_t=t, record=np.tile(est, (6, 1)),
            record_names=("Im1", "Im2", "Im3"), controller="adaptive" if k else "computed-torque",
            final_state=ControllerState({}), settings=SimulationSettings(),
        )  # fmt: skip
        runs.append(Run("adaptive" if k else "computed-torque", k, result))
    lower, upper = 0.9 * TRUTH, 1.15 * TRUTH
    return ScenarioResult(
        s, tuple(runs), 0.0, ("Im1", "Im2", "Im3"), TRUTH, 1.1 * TRUTH, lower, upper
    )


def test_no_load_measured_from_synthetic_runs() -> None:
    lower = 0.9 * TRUTH
    r = _result(
        [[0.8, 0.8, 0.7], [0.7, 0.7, 0.6], [0.6, 0.65, 0.5]],
        [[1.2, 4.9, 0.9], [lower[0], 4.8, 0.85]],
    )
    finding = f.NO_LOAD_CHECK(StudyResult((r,)))
    assert finding.verdict == AGREES
    np.testing.assert_allclose(
        finding.numbers["max"], [[0.8, 0.8, 0.7], [0.7, 0.7, 0.6], [0.6, 0.65, 0.5]]
    )
    assert f"Im1^ on its lower bound ({lower[0]:.3f})" in finding.measured
    assert "Im1^ goes as far down" in finding.reason
    grown = f.NO_LOAD_CHECK(StudyResult((_result([[0.8] * 3, [0.7] * 3, [0.6, 0.75, 0.5]]),)))
    assert grown.verdict == PART and "never growing on joints [1, 3]" in grown.measured
    one = f.NO_LOAD_CHECK(StudyResult((_result([[0.8] * 3, [0.7] * 3]),)))
    assert one.verdict == NOT_RUN and one.measured == "needs two adaptive trials"


def test_a_check_is_not_run_without_the_runs_it_needs() -> None:
    for check in f.CHECKS:
        if check.needs:
            assert check(StudyResult(())).verdict == NOT_RUN
    assert all(x.verdict == NOT_RUN for x in c5.chapter5_claims(StudyResult(())))


# --- The numbers the variant findings measure, read from the runs they need: the 1 ms hold and the
# exact start of finding 1, the larger Gamma (9), the wider bounds (10), friction under load (12)
# and the link inertias (13), each recomputed here from the runs' raw records. One reduced run (2
# trials) of the scenarios those findings need.


SPECS = [
    (CONVERGENCE, THESIS), (CONVERGENCE, HOLD_1MS), (CONVERGENCE, EXACT_START),
    (NO_LOAD, THESIS), (NO_LOAD, LINK_INERTIAS),
    (HALF_LOAD, THESIS), (HALF_LOAD, FRICTION_LOAD),
    (FULL_LOAD, THESIS), (FULL_LOAD, WIDE_BOUNDS), (FULL_LOAD, LARGE_GAMMA),
    (FULL_LOAD, FRICTION_LOAD),
]  # fmt: skip


@pytest.fixture(scope="module")
def study() -> StudyResult:
    return run_study(SPECS, trials=2)


def _last_estimate(r: ScenarioResult) -> np.ndarray:
    return r.runs[-1].result.record[-1]


def _rel_pct(r: ScenarioResult) -> np.ndarray:
    return 100 * np.abs(_last_estimate(r) - r.truth) / r.truth


def test_convergence_reads_the_hold_and_the_exact_start(study: StudyResult) -> None:
    finding = f.CONVERGENCE_CHECK(study)
    n = finding.numbers
    conv = study[(CONVERGENCE, THESIS)]
    first = conv.initial  # the estimates before any trial
    assert n["trials"] == 2
    np.testing.assert_allclose(n["rel"], np.abs(_last_estimate(conv) - conv.truth) / conv.truth)
    np.testing.assert_allclose(
        n["removed"],
        1 - np.abs(_last_estimate(conv) - conv.truth) / np.abs(first - conv.truth),
    )
    np.testing.assert_allclose(n["hold_rel_pct"], _rel_pct(study[(CONVERGENCE, HOLD_1MS)]))
    np.testing.assert_allclose(n["held_rel_pct"], _rel_pct(conv))
    np.testing.assert_allclose(n["exact_rel_pct"], _rel_pct(study[(CONVERGENCE, EXACT_START)]))
    assert n["exact_trials"] == 2
    assert f"{n['hold_rel_pct'][0]:.1f}" in finding.reason
    assert finding.outcome["hold compared"] and finding.outcome["exact start ran"]
    moved = bool(np.any(n["exact_rel_pct"] > 100 * f.CONVERGENCE_CHECK.thresholds["on"]))
    assert finding.outcome["moved from the truth"] is moved
    on_exactly = {**n, "exact_rel_pct": np.full(3, 100 * f.CONVERGENCE_CHECK.thresholds["on"])}
    assert f.CONVERGENCE_CHECK.judge(on_exactly).outcome["moved from the truth"] is False


def _first_upper(r: ScenarioResult) -> float:
    """First time, s of adaptation, an estimate of Im2 or Im3 is on its upper bound."""
    out = float("inf")
    for run in r.runs[1:]:
        for p in (1, 2):
            on = np.flatnonzero(np.isclose(run.result.record[:, p], r.upper[p]))
            if on.size:
                out = min(out, run.result.record_t[on[0]] + (run.trial - 1) * run.result.t[-1])
    return out


def test_load_gamma_reads_when_an_estimate_first_reaches_its_upper_bound(
    study: StudyResult,
) -> None:
    n = f.LOAD_GAMMA_CHECK(study).numbers
    small, large = study[(FULL_LOAD, THESIS)], study[(FULL_LOAD, LARGE_GAMMA)]
    assert n["large"] == pytest.approx(_first_upper(large))
    assert n["small"] == pytest.approx(_first_upper(small))
    assert np.isfinite(n["large"])
    second = replace(large, runs=(large.runs[0], large.runs[2]))  # trial 2 alone
    assert f._first_upper(second) == pytest.approx(_first_upper(second))
    assert f._first_upper(second) >= large.runs[2].result.t[-1]  # after trial 1's length
    np.testing.assert_array_equal(n["gamma_large"], large.scenario.gamma)
    assert f._first_upper(replace(small, upper=small.upper + 1.0)) == float("inf")


def test_wide_bounds_reads_the_last_trials_errors_and_estimates(study: StudyResult) -> None:
    n = f.WIDE_BOUNDS_CHECK(study).numbers
    a, b = study[(FULL_LOAD, THESIS)], study[(FULL_LOAD, WIDE_BOUNDS)]
    np.testing.assert_allclose(n["final"], np.abs(a.runs[-1].final_deg[:3]))
    np.testing.assert_allclose(n["final_wide"], np.abs(b.runs[-1].final_deg[:3]))
    np.testing.assert_allclose(n["estimates"], _last_estimate(a)[1:3])
    np.testing.assert_allclose(n["estimates_wide"], _last_estimate(b)[1:3])
    np.testing.assert_allclose(n["upper"], a.upper[1:3])
    assert (n["upper_pct"], n["upper_wide_pct"]) == (
        100 * a.scenario.bounds[1],
        100 * b.scenario.bounds[1],
    )
    assert n["upper_wide_pct"] > n["upper_pct"]


def test_friction_loads_reads_every_trials_final_error(study: StudyResult) -> None:
    n = f.FRICTION_LOADS_CHECK(study).numbers
    assert n["loads"] == (HALF_LOAD, FULL_LOAD)
    for name in (HALF_LOAD, FULL_LOAD):
        for key, variant in (("final", THESIS), ("final_friction", FRICTION_LOAD)):
            r = study[(name, variant)]
            np.testing.assert_allclose(n[name][key], [run.final_deg[:3] for run in r.runs])
        assert not np.allclose(n[name]["final"], n[name]["final_friction"])


def test_friction_loads_similar_at_the_degree_threshold_exactly() -> None:
    t = f.FRICTION_LOADS_CHECK.thresholds
    fa = np.array([[0.0, 0.0, 0.0]])
    at = {"loads": ("x",), "x": {"final": fa, "final_friction": fa + t["similar_deg"]}}
    assert f.FRICTION_LOADS_CHECK.parts(at, t) == {"x similar": True}
    beyond = {"loads": ("x",), "x": {"final": fa, "final_friction": fa + 1.01 * t["similar_deg"]}}
    assert f.FRICTION_LOADS_CHECK.parts(beyond, t) == {"x similar": False}


def test_link_inertias_reads_both_runs_last_trial(study: StudyResult) -> None:
    n = f.LINK_INERTIAS_CHECK(study).numbers
    a, b = study[(NO_LOAD, THESIS)], study[(NO_LOAD, LINK_INERTIAS)]
    np.testing.assert_allclose(n["motor"], a.runs[-1].max_abs_deg[:3])
    np.testing.assert_allclose(n["link"], b.runs[-1].max_abs_deg[:3])
    assert n["motor_names"] == ", ".join(a.parameters) == "Im1, Im2, Im3"
    assert n["link_names"] == ", ".join(b.parameters) and n["link_names"] != n["motor_names"]


def test_trend_words() -> None:
    assert f.trend(1.0, 2.0) == "rises" and f.trend(2.0, 1.0) == "falls"
    assert f.trend(1.0, 1.0) == "stays"
    assert f.trend(1.0, 2.0, up="grows", down="shrinks") == "grows"
    assert f.trend(2.0, 1.0, up="grows", down="shrinks") == "shrinks"


def test_diagonal_growth_is_the_loaded_diagonal_over_the_unloaded() -> None:
    from puma_pin import AKB86, ExplicitDynamics

    q = np.full(6, 0.6)
    d0 = np.diag(ExplicitDynamics.from_parameters(AKB86).mass_matrix(q))[:3]
    d1 = np.diag(ExplicitDynamics.from_parameters(AKB86.with_payload(2.3)).mass_matrix(q))[:3]
    np.testing.assert_allclose(f._diagonal_growth(2.3), d1 / d0 - 1.0)
    assert np.all(f._diagonal_growth(2.3) > 0) and np.allclose(f._diagonal_growth(0.0), 0.0)


# --- The chapter-5 verdicts do not depend on the machine: the same verdicts on a machine a
# thousand times slower or faster (the timer monkeypatched), and C5's rule read back.


FIGURES = "Figures of this machine"


@pytest.fixture(scope="module")
def runs() -> dict[float, StudyResult]:
    """The controllers family, 2 trials, timed by a clock running 1000x slow and 1000x fast."""
    real = time.perf_counter
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        for scale in (1e3, 1e-3):
            mp.setattr(time, "perf_counter", lambda s=scale: s * real())
            out[scale] = run_study([("controllers", case) for case in CASES], trials=2)
    return out


def test_the_timer_was_in_effect_and_would_have_flipped_the_old_rule(
    runs: dict[float, StudyResult],
) -> None:
    slow, fast = (max(us for r in runs[s].results for _, us in r.update_us) for s in (1e3, 1e-3))
    assert slow > 1e4 * fast  # the clocks differ by 1e6; run-to-run noise is far below 100x
    period_us = 1e6 * runs[1e3].results[0].scenario.period
    assert slow > period_us > fast  # "slowest update within the period" said yes and no


def test_chapter5_verdicts_are_the_same_whatever_the_clock(runs: dict[float, StudyResult]) -> None:
    slow, fast = (chapter5_claims(runs[s]) for s in (1e3, 1e-3))
    assert [f.verdict for f in slow] == [f.verdict for f in fast]
    for a, b in zip(slow, fast, strict=True):
        if a.key not in TIMED_CLAIMS:  # C4 prints its ratios; the rest but C5's figures agree
            assert a.measured.split(FIGURES)[0] == b.measured.split(FIGURES)[0]
    c5 = slow[4]
    assert c5.key == "C5 real-time rates" and FIGURES in c5.measured
    assert f"{max(us for r in runs[1e3].results for _, us in r.update_us):.0f} us" in c5.measured


def test_c5_names_exactly_the_schemes_beyond_twice_computed_torque(
    runs: dict[float, StudyResult],
) -> None:
    study = runs[1e3]
    c5 = chapter5_claims(study)[4]
    named = set(re.findall(r"([a-z-]+) on ([a-z-]+) \(", c5.measured.split(FIGURES)[0]))
    beyond = set()
    for r in study.results:
        ct = float(np.max(r.of("computed-torque")[0].max_abs_deg[:3]))
        for name in ADAPTIVE:
            last = r.of(name)[-1]
            if float(np.max(last.max_abs_deg[:3])) > 2.0 * ct:
                beyond.add((name, r.scenario.variant))
    assert named == beyond
    assert not any(r.diverged for r in study.results)
    assert (c5.verdict == PART) == (0 < len(beyond) < len(ADAPTIVE) * len(CASES))


# --- The numbers findings 2-6 and 11 measure, and the sentences that state them, recomputed from
# the runs' records: max |e| and final e of joints 1-3 per trial from ``q_d - q``, the last
# estimates from the adaptation record. One reduced run (2 trials, so trial 0, the first and the
# last adaptive trial differ) of the scenarios they need.


RECORDED_SPECS = [
    (NO_LOAD, THESIS), (NO_LOAD, NEWTON_EULER), (HALF_LOAD, THESIS), (FULL_LOAD, THESIS),
    (FRICTION, THESIS), (INACCURATE_LOAD, THESIS),
]  # fmt: skip


@pytest.fixture(scope="module")
def recorded() -> StudyResult:
    return run_study(RECORDED_SPECS, trials=2)


def _e(run: Run) -> np.ndarray:
    """(N+1, 3) the error of joints 1-3, deg."""
    return np.asarray(run.result.q_d - run.result.q)[:, :3] * (180.0 / math.pi)


def _max(r: ScenarioResult) -> np.ndarray:
    return np.array([np.abs(_e(run)).max(axis=0) for run in r.runs])


def _final(r: ScenarioResult) -> np.ndarray:
    return np.array([_e(run)[-1] for run in r.runs])


def _vec(x: np.ndarray, digits: int = 2) -> str:
    return "(" + ", ".join(f"{v:.{digits}f}" for v in x) + ")"


def test_friction_numbers_are_the_first_and_last_trials(recorded: StudyResult) -> None:
    finding = f.FRICTION_CHECK(recorded)
    m, fi = _max(recorded[(FRICTION, THESIS)]), _final(recorded[(FRICTION, THESIS)])
    free = _max(recorded[(NO_LOAD, THESIS)])
    n = finding.numbers
    assert set(n) == {"ct", "ratio", "last", "final_ct", "final_last"}
    np.testing.assert_allclose(n["ct"], m[0])
    np.testing.assert_allclose(n["last"], m[-1])
    np.testing.assert_allclose(n["ratio"], m[0] / free[0])
    np.testing.assert_allclose(n["final_ct"], np.abs(fi[0]))
    np.testing.assert_allclose(n["final_last"], np.abs(fi[-1]))
    assert f"{_vec(m[0])} deg, {_vec(m[0] / free[0])} x" in finding.measured


def test_inaccurate_load_numbers_are_joint_3s_first_and_last_trials(recorded: StudyResult) -> None:
    r = recorded[(INACCURATE_LOAD, THESIS)]
    n = f.INACCURATE_LOAD_CHECK(recorded).numbers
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


def _inaccurate_rule(
    ct: list[float], last: list[float], f3: tuple[float, float]
) -> dict[str, bool]:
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
    equal = _inaccurate_rule([1.0, 1.0, 1.0], [1.0, 1.0, 1.0], (1.0, 1.0))
    assert equal[better] and not equal[grows] and not equal[much]
    edge = _inaccurate_rule([1.0, 1.0, 1.0], [1.0, 1.0, 1.0 + t["slightly"]], (1.0, 0.1))
    assert not edge[grows] and not edge[better] and edge[much]
    inside = _inaccurate_rule(
        [1.0, 1.0, 1.0], [1.0, 1.0, 1.0 + t["slightly"] / 2], (1.0, t["much"])
    )
    assert inside[grows] and inside[better] and not inside[much]


def test_loads_numbers_per_load(recorded: StudyResult) -> None:
    finding = f.LOADS_CHECK(recorded)
    n = finding.numbers
    assert n["loads"] == (HALF_LOAD, FULL_LOAD)
    np.testing.assert_allclose(n["free"], _max(recorded[(NO_LOAD, THESIS)])[0])
    for name in n["loads"]:
        r = recorded[(name, THESIS)]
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
    np.testing.assert_allclose(n["final3"], _final(recorded[(FULL_LOAD, THESIS)])[:, 2])


def _loads_rule(m: list[list[float]], free: float = 1.0) -> dict[str, bool]:
    x = np.array(m)
    n = {
        "free": np.full(3, free), "loads": ("x",), "final3": np.array([-9.0, -9.0]),
        "x": {"max": x, "estimates": np.ones(3), "upper": np.ones(3)},
    }  # fmt: skip
    return f.LOADS_CHECK.parts(n, f.LOADS_CHECK.thresholds)


def test_loads_rule_at_its_boundaries() -> None:
    poor = f.LOADS_CHECK.thresholds["poor"]
    over = poor + 0.5
    assert not _loads_rule([[poor, 1, 1], [over, 1, 1]])["x: both poor"]
    assert not _loads_rule([[over, 1, 1], [1, 1, 1], [poor, 1, 1]])["x: both poor"]
    assert _loads_rule([[over, 1, 1], [1, 1, 1], [over, 1, 1]])["x: both poor"]
    worse = "x: joint 2 worse every trial"
    assert _loads_rule([[1, 1, 1], [1, 2, 1], [1, 3, 1]])[worse]
    assert _loads_rule([[1, 2, 1], [1, 1, 1], [1, 3, 1]])[worse]  # the first trial below the start
    assert not _loads_rule([[1, 1, 1], [1, 2, 1], [1, 3, 1], [1, 0.5, 1]])[worse]


def test_newton_euler_gap_is_the_two_baselines_largest_difference(recorded: StudyResult) -> None:
    a, b = recorded[(NO_LOAD, THESIS)], recorded[(NO_LOAD, NEWTON_EULER)]
    gap = float(np.max(np.abs(a.runs[0].result.q - b.runs[0].result.q)))
    assert gap > 0.0
    assert f.NEWTON_EULER_CHECK(recorded).numbers == {"gap": pytest.approx(gap, rel=1e-9, abs=0.0)}


def test_no_load_numbers_and_facts(recorded: StudyResult) -> None:
    r = recorded[(NO_LOAD, THESIS)]
    finding = f.NO_LOAD_CHECK(recorded)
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


def test_on_bounds_names_the_side_each_estimate_sits_on(recorded: StudyResult) -> None:
    r = recorded[(FULL_LOAD, THESIS)]
    est = r.runs[-1].result.record[-1]
    hits = f.on_bounds(r)
    assert hits, "full load drives Im2^ and Im3^ to a bound"
    for p, side, v in hits:
        k = r.parameters.index(p)
        bound = r.lower[k] if side == "lower" else r.upper[k]
        assert v == est[k] and np.isclose(v, bound, rtol=f.ON_BOUND_RTOL)
    assert any(side == "upper" for _, side, _ in hits)


def test_joint1_numbers_follow_the_diagonal_growth(recorded: StudyResult) -> None:
    r = recorded[(FULL_LOAD, THESIS)]
    n = f.JOINT1_CHECK(recorded).numbers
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
    recorded = run_study([(CONVERGENCE, THESIS)], trials=1)
    r = recorded[(CONVERGENCE, THESIS)]
    final = r.runs[-1].result.record[-1]
    assert f"after 1 trials {_vec(final, 4)}: " in f.CONVERGENCE_CHECK(recorded).measured


def test_wide_bounds_numbers_and_sentence() -> None:
    recorded = run_study([(FULL_LOAD, THESIS), (FULL_LOAD, WIDE_BOUNDS)], trials=1)
    a, b = recorded[(FULL_LOAD, THESIS)], recorded[(FULL_LOAD, WIDE_BOUNDS)]
    finding = f.WIDE_BOUNDS_CHECK(recorded)
    n = finding.numbers
    wide = b.runs[-1].result.record[-1][1:3]
    np.testing.assert_allclose(n["estimates_wide"], wide)
    np.testing.assert_allclose(n["upper"], a.upper[1:3])
    assert f"and {_vec(wide, 3)} ({n['upper_wide_pct']:+.0f} %)" in finding.measured
