"""The chapter-5 verdicts do not depend on the machine: the same verdicts on a machine a
thousand times slower or faster (the timer monkeypatched), and C5's rule read back."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from puma_pin.study.controllers import ADAPTIVE, CASES, TIMED_CLAIMS, chapter5_claims
from puma_pin.study.findings import PART
from puma_pin.study.run import StudyResult, run_study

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
