"""The ``controllers`` family's numerics: the ranking of every chapter-5 controller and the
thesis's chapter-5 claims beside what the simulation measures.

Each adaptive controller of :data:`~puma_pin.study.scenarios.COMPARED` runs 5 repeated trials of
each case (PD, PID and computed torque, which learn nothing, run once, as trial 0) (no load, full
load, friction, inaccurate load); the ranking reads the **last trial** a controller completed
(learning controllers have then learned what they can):

================= ===================================================================
column            meaning
================= ===================================================================
max |e|           the largest ``|e|`` over joints 1-3 (the arm) and the trial, deg
final |e|         the largest ``|e|`` over joints 1-3 at the end of the trial, deg
RMS torque        ``sqrt(mean(tau^2))`` over the trial's samples and the six joints, N m
us / update       the mean wall-clock cost of one controller update in this run
diverged          the trial, time and joint where the simulator stopped a run
================= ===================================================================

Controllers are ranked per case by max |e| (a diverged controller last), and overall by
their mean rank over the cases. The claims are :class:`~puma_pin.study.findings.Check` s, as
the chapter-6 findings: a measure, a rule with named thresholds, one verdict function. No
verdict rests on a wall-clock time, which varies with the machine and its load: a cost is
judged, if at all, on a ratio of two costs timed in the same process (C4, kept apart in
:data:`TIMED_CLAIMS`, since even a ratio varies a little from run to run), and a time in
microseconds is only ever reported as a figure (C5).

References
----------
The thesis's chapter 5 ("Control"), section on adaptive control.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .findings import Check, Finding, NotRun, Numbers, Runs, check_all, times
from .run import ComparisonResult, Divergence, StudyResult
from .scenarios import COMPARED, COMPARISON, SLOTINE_LI, THESIS

__all__ = [
    "CASES",
    "CHAPTER5_SETTINGS",
    "CLAIMS",
    "COMPUTED_TORQUE",
    "CRAIG",
    "KEYS",
    "REVIEWED",
    "TIMED_CLAIMS",
    "Ranked",
    "chapter5_claims",
    "comparison_results",
    "overall_ranking",
    "ranking",
]

CASES = tuple(s.variant for s in COMPARISON)
"""The cases of the family, in the thesis's order."""
KEYS = tuple((s.name, s.variant) for s in COMPARISON)
"""The cases' (scenario, variant) keys."""
CRAIG, COMPUTED_TORQUE = "adaptive", "computed-torque"
"""The table names of Craig's scheme and of the non-adaptive computed torque."""
DEGRADES = 1.25
"""C2: a scheme degrades when its last trial's max |e| is over 1.25 times its first's."""

REVIEWED = ("mrac", "str", "lpac", "lpac-pd")
"""The schemes chapter 5 reviews whose stability proofs rest on decoupled or linearised
models (Dubowsky & DesForges; Koivo & Guo, Walters & Bayoumi; Lee & Chung; Guo & Angeles)."""

TIMED_CLAIMS = ("C4 Guo & Angeles cheaper",)
"""Claims whose verdicts rest on the measured update cost, as a ratio of two costs timed in the
same process (not in the README's summary: a ratio still varies a little from run to run)."""

ADAPTIVE = (CRAIG, SLOTINE_LI, *REVIEWED)
"""The compared controllers that adapt (the others, PD, PID and computed torque, learn nothing)."""

ARM = slice(0, 3)

CHAPTER5_SETTINGS: tuple[tuple[str, str, str, str], ...] = (
    ("all", "target closed loop", "s^2 + 20 s + 100 (double pole at -10)",
     "computed torque's kp = 100, kv = 20 (the thesis's gains)"),
    ("pd", "torque gains", "(100, 20) x D^_ii(q = 0.1 rad)",
     "the target closed loop on the model's effective inertia at the path's start"),
    ("pid", "torque gains", "(300, 30, 1000) x D^_ii, integral clamped at 20 N m",
     "a triple pole at -10 on the same inertia"),
    ("mrac", "reference model", "a = 1/kp, b = kv/kp", "the target closed loop"),
    ("mrac", "adaptation rate", "gamma = sqrt(kp) / 2, normalised by 1 + qdd^2 + qd^2",
     "half the reference model's speed (the slow-variation assumption)"),
    ("mrac", "initial gains, bounds", "matched on D^_ii; within [1/4, 4] x initial",
     "the model's prior; a projection"),
    ("str", "model order", "2, one delay (eq. 5.16)", "both papers"),
    ("str", "closed-loop poles", "exp(-10 T) twice, observer exp(-20 T)",
     "the target loop sampled; an observer twice as fast"),
    ("str, lpac, lpac-pd", "forgetting factor", "0.99",
     "a memory of 100 updates = 0.5 s, the thesis path's duration"),
    ("str, lpac, lpac-pd", "covariance", "trace bounded at 10 x trace(P0)",
     "cannot wind up with no excitation"),
    ("str", "prior", "a ZOH double integrator of D^_ii, P0 = diag(1e-4, 1e-4, 1, 1) / 1e-8",
     "the model; a 1e-4 rad equation error"),
    ("lpac", "LQ weights", "Q = diag(kp^2, kv^2 - 2 kp) T, R = T / D^_ii^2",
     "exactly the target loop on the double integrator D^_ii"),
    ("lpac, lpac-pd", "prior", "the model's D^_ii; standard deviations as stiff as the loop",
     "the model; module docstring"),
    ("slotine-li", "Lambda, K_D, Gamma", "kv / 2, (kv / 2) D^, Craig's Gamma / D^_ii",
     "a double pole at -kv / 2 = -10; Craig's gains through his D^^-1"),
)  # fmt: skip
"""(controllers, setting, choice, rule) of every setting the chapter-5 papers leave open, fixed
once for every case (each controller's module says more)."""


@dataclass(frozen=True)
class Ranked:
    """One controller's line of a case's ranking (module docstring)."""

    controller: str
    rank: int
    trials: int
    max_abs_deg: float
    final_abs_deg: float
    rms_torque: float
    update_us: float
    diverged: Divergence | None

    @property
    def status(self) -> str:
        d = self.diverged
        if d is None:
            return "stable"
        return f"diverged in trial {d.trial} at t = {d.t:.3f} s (joint {d.joint})"


def comparison_results(study: StudyResult) -> list[ComparisonResult]:
    """The family's results present in ``study``, in the order of :data:`CASES`."""
    return [r for name, case in KEYS if (r := study.comparison(name, case)) is not None]


def ranking(r: ComparisonResult) -> list[Ranked]:
    """The ranking of one case (module docstring), best first."""
    costs = dict(r.update_us)
    rows = []
    for name in COMPARED:
        runs = r.of(name)
        div = next((d for d in r.diverged if d.controller == name), None)
        if runs:
            last = runs[-1]
            mx = float(np.max(last.max_abs_deg[ARM]))
            fi = float(np.max(np.abs(last.final_deg[ARM])))
            rms = float(np.sqrt(np.mean(last.result.tau**2)))
        else:
            mx = fi = rms = float("nan")
        rows.append((name, len(runs), mx, fi, rms, costs.get(name, float("nan")), div))
    rows.sort(key=lambda x: (x[6] is not None, x[2] if np.isfinite(x[2]) else np.inf))
    return [
        Ranked(name, k + 1, n, mx, fi, rms, us, div)
        for k, (name, n, mx, fi, rms, us, div) in enumerate(rows)
    ]


def overall_ranking(results: list[ComparisonResult]) -> list[tuple[str, float]]:
    """(controller, mean rank over the cases), best first (ties by name)."""
    ranks: dict[str, list[int]] = {name: [] for name in COMPARED}
    for r in results:
        for row in ranking(r):
            ranks[row.controller].append(row.rank)
    out = [(name, float(np.mean(v))) for name, v in ranks.items() if v]
    return sorted(out, key=lambda x: (x[1], x[0]))


def _runs(r: ComparisonResult, name: str) -> list[float]:
    return [float(np.max(run.max_abs_deg[ARM])) for run in r.of(name)]


def _cases(runs: Runs) -> list[ComparisonResult]:
    results = runs.cases(KEYS)
    if not results:
        raise NotRun("")
    return results


def _c1(runs: Runs) -> Numbers:
    results = _cases(runs)
    ratio, diverged = [], []
    for r in results:
        craig, ct = _runs(r, CRAIG), _runs(r, COMPUTED_TORQUE)
        diverged.append(any(d.controller == CRAIG for d in r.diverged))
        ratio.append(max(craig) / ct[0] if craig and ct else np.inf)
    return {
        "cases": [r.scenario.variant for r in results],
        "ratio": np.array(ratio),
        "diverged": diverged,
    }


C1 = Check(
    key="C1 Craig globally stable",
    claim="Craig's adaptive computed torque is globally stable, unlike the schemes before it",
    needs=(),
    measure=_c1,
    thresholds={"bound": 2.0},
    parts=lambda n, t: {
        f"{c}: never diverges, within {times(t['bound'])} computed torque's": not d
        and x <= t["bound"]
        for c, x, d in zip(n["cases"], n["ratio"], n["diverged"], strict=True)
    },
    rule="rule: agrees if Craig's runs never diverge and no trial's max |e| exceeds "
    "{bound_times} the non-adaptive computed torque's, in every case (a simulation can show "
    "bounded behaviour on these paths, not a proof of global stability).",
    measured=lambda n: (
        "largest max |e| j1-3 over the trials / computed torque's: "
        + ", ".join(f"{c} {w:.2f}" for c, w in zip(n["cases"], n["ratio"], strict=True))
        + "; diverged: "
        + (", ".join(c for c, d in zip(n["cases"], n["diverged"], strict=True) if d) or "never")
    ),
)


def _c2(runs: Runs) -> Numbers:
    results = _cases(runs)
    grew, craig_grew = [], []
    for r in results:
        for name in REVIEWED:
            e = _runs(r, name)
            stopped = any(d.controller == name for d in r.diverged)
            if stopped or (len(e) >= 2 and e[-1] > DEGRADES * e[0]):
                what = "diverged" if stopped else f"{e[0]:.2f} -> {e[-1]:.2f} deg"
                grew.append(f"{name} on {r.scenario.variant} ({what})")
        if len(e := _runs(r, CRAIG)) >= 2 and e[-1] > DEGRADES * e[0]:
            craig_grew.append(r.scenario.variant)
    if not grew and all(len(r.of(name)) < 2 for r in results for name in REVIEWED):
        raise NotRun("the rule compares the first trial with the last: needs two trials")
    return {"grew": grew, "craig_grew": craig_grew}


C2 = Check(
    key="C2 proofs only for linear models",
    claim="the reviewed schemes' stability proofs rest on decoupled linear (or linearised) "
    "robot models, so they hold only under constrained conditions, not for all motion",
    needs=(),
    measure=_c2,
    thresholds={"degrades": DEGRADES - 1.0},
    parts=lambda n, t: {
        "a reviewed scheme diverges or degrades": bool(n["grew"]),
        "Craig's does not degrade": not n["craig_grew"],
    },
    required=("a reviewed scheme diverges or degrades",),
    rule="rule: agrees if some reviewed scheme (MRAC, STR, LPAC, LPAC-PD) diverges "
    "or degrades over the repeated trials on the coupled, nonlinear arm while Craig's "
    "does not (in part if Craig's degrades too); disagrees if every reviewed scheme "
    "stays stable and does not degrade, since the simulation then shows no cost of the "
    "missing proofs (not run with a single trial). A missing proof itself cannot be "
    "simulated.",
    measured=lambda n: (
        "reviewed schemes whose max |e| j1-3 grows by more than "
        f"{100 * (DEGRADES - 1.0):.0f} % from the first trial to the last, or that diverge: "
        + ("; ".join(n["grew"]) if n["grew"] else "none")
        + "; Craig's: "
        + (", ".join(n["craig_grew"]) if n["craig_grew"] else "none")
    ),
)


def _c3(runs: Runs) -> Numbers:
    results = _cases(runs)
    ratios = []
    for r in results:
        sl, cr = _runs(r, SLOTINE_LI), _runs(r, CRAIG)
        ratios.append(sl[-1] / cr[-1] if sl and cr else np.inf)
    return {"cases": [r.scenario.variant for r in results], "ratio": np.array(ratios)}


C3 = Check(
    key="C3 Slotine & Li like Craig",
    claim="Slotine's method is very similar to Craig's scheme",
    needs=(),
    measure=_c3,
    thresholds={"factor": 1.5},
    parts=lambda n, t: {
        f"{c}: within a factor {t['factor']:g}": bool(1 / t["factor"] <= x <= t["factor"])
        for c, x in zip(n["cases"], n["ratio"], strict=True)
    },
    rule="rule: agrees if the ratio is within a factor {factor:g} either way in every case.",
    measured=lambda n: (
        "Slotine & Li's last-trial max |e| j1-3 / Craig's: "
        + ", ".join(f"{c} {x:.2f}" for c, x in zip(n["cases"], n["ratio"], strict=True))
    ),
)


def _c4(runs: Runs) -> Numbers:
    """A ratio of two costs timed in the same process (a case runs in one process)."""
    results = _cases(runs)
    cost = [dict(r.update_us) for r in results]
    return {
        "cases": [r.scenario.variant for r in results],
        "ratio": np.array([c.get("lpac-pd", np.nan) / c.get("lpac", np.nan) for c in cost]),
    }


C4 = Check(
    key="C4 Guo & Angeles cheaper",
    claim="compared with Lee & Chung's scheme, Guo & Angeles' is simpler and computationally "
    "less complex",
    needs=(),
    measure=_c4,
    thresholds={},
    parts=lambda n, t: {
        f"{c}: cheaper": bool(x < 1.0) for c, x in zip(n["cases"], n["ratio"], strict=True)
    },
    rule="rule: agrees if Guo & Angeles' update is cheaper in every case (measured in this run, "
    "so the numbers vary from run to run).",
    measured=lambda n: (
        "cost per update, Guo & Angeles / Lee & Chung: "
        + ", ".join(f"{c} {x:.2f}" for c, x in zip(n["cases"], n["ratio"], strict=True))
    ),
)


def _c5(runs: Runs) -> Numbers:
    """C5, judged on what does not depend on the machine: the results at the thesis's update
    rate. The cost of an update on this machine is reported beside it, as figures."""
    results = _cases(runs)
    period = results[0].scenario.period
    dt = next((run.result.settings.dt for r in results for run in r.runs), period)
    pairs: dict[str, float] = {}  # "scheme on case" -> last trial / computed torque (inf: lost)
    for r in results:
        ct = _runs(r, COMPUTED_TORQUE)
        for name in ADAPTIVE:
            e = _runs(r, name)
            lost = any(d.controller == name for d in r.diverged)
            pairs[f"{name} on {r.scenario.variant}"] = (
                np.nan if lost else (e[-1] / ct[0] if e and ct else np.inf)
            )
    slowest_us, slowest = max((us, name) for r in results for name, us in r.update_us)
    return {
        "pairs": pairs,
        "steps": round(period / dt),
        "period_ms": 1e3 * period,
        "period_us": 1e6 * period,
        "slowest": slowest,
        "slowest_us": slowest_us,
    }


def _c5_parts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    return {pair: bool(x <= t["bound"]) for pair, x in n["pairs"].items()}


def _c5_measured(n: Numbers) -> str:
    failed = [
        f"{pair} (diverged)" if np.isnan(x) else f"{pair} ({x:.2f} x)"
        for pair, x in n["pairs"].items()
        if not x <= C1.thresholds["bound"]
    ]
    return (
        f"at one update per {n['steps']} plant steps ({n['period_ms']:g} ms), adaptive schemes "
        f"whose last trial's max |e| j1-3 exceeds {times(C1.thresholds['bound'])} computed "
        "torque's, or that diverge: "
        + ("; ".join(failed) if failed else "none")
        + f" (of {len(n['pairs'])} scheme-case pairs). Figures of this machine, not part of the "
        f"verdict: the slowest update, {n['slowest']}'s, {n['slowest_us']:.0f} us against the "
        f"{n['period_us']:.0f} us period (the mean wall-clock cost of one update in Python)"
    )


C5 = Check(
    key="C5 real-time rates",
    claim="adaptive control offers acceptable results at computationally acceptable update rates",
    needs=(),
    measure=_c5,
    thresholds={"bound": C1.thresholds["bound"]},
    parts=_c5_parts,
    rule="rule: the update rate is the thesis's (200 Hz, a fifth of the 1 ms plant rate); "
    "agrees if at that rate every adaptive scheme (Craig, Slotine & Li, MRAC, STR, LPAC, "
    "LPAC-PD) completes every case and ends its last trial within {bound_times} the max |e| of "
    "computed torque at the same rate (C1's bound); in part if some scheme-case pairs fail "
    "(named above). Whether an update fits in 5 ms depends on the processor, its load and "
    "the language, so the measured cost is given as figures and decides nothing.",
    measured=_c5_measured,
)

CLAIMS: tuple[Check, ...] = (C1, C2, C3, C4, C5)
"""The thesis's chapter-5 claims the simulation can speak to, in order."""


def chapter5_claims(study: StudyResult) -> list[Finding]:
    """The thesis's chapter-5 claims the simulation can speak to, each with a verdict."""
    return check_all(study, THESIS, CLAIMS)
