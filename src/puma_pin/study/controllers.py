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
their mean rank over the cases. The claims' verdicts follow rules stated in each check, in the
vocabulary of :mod:`~puma_pin.study.findings`. No verdict rests on a wall-clock time, which
varies with the machine and its load: a cost is judged, if at all, on a ratio of two costs
timed in the same process (C4, kept apart in :data:`TIMED_CLAIMS`, since even a ratio varies a
little from run to run), and a time in microseconds is only ever reported as a figure (C5).

References
----------
The thesis's chapter 5 ("Control"), section on adaptive control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .findings import AGREES, DISAGREES, NOT_RUN, PART, Finding
from .run import Divergence, ScenarioResult, StudyResult
from .scenarios import COMPARED, COMPARISON

__all__ = [
    "CASES",
    "CHAPTER5_SETTINGS",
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

REVIEWED = ("mrac", "str", "lpac", "lpac-pd")
"""The schemes chapter 5 reviews whose stability proofs rest on decoupled or linearised
models (Dubowsky & DesForges; Koivo & Guo, Walters & Bayoumi; Lee & Chung; Guo & Angeles)."""

TIMED_CLAIMS = ("C4 Guo & Angeles cheaper",)
"""Claims whose verdicts rest on the measured update cost, as a ratio of two costs timed in the
same process (not in the README's summary: a ratio still varies a little from run to run)."""

ADAPTIVE = ("adaptive", "slotine-li", *REVIEWED)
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


def comparison_results(study: StudyResult) -> list[ScenarioResult]:
    """The family's results present in ``study``, in the order of :data:`CASES`."""
    return [r for case in CASES if (r := study.get("controllers", case)) is not None]


def ranking(r: ScenarioResult) -> list[Ranked]:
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


def overall_ranking(results: list[ScenarioResult]) -> list[tuple[str, float]]:
    """(controller, mean rank over the cases), best first (ties by name)."""
    ranks: dict[str, list[int]] = {name: [] for name in COMPARED}
    for r in results:
        for row in ranking(r):
            ranks[row.controller].append(row.rank)
    out = [(name, float(np.mean(v))) for name, v in ranks.items() if v]
    return sorted(out, key=lambda x: (x[1], x[0]))


def _runs(r: ScenarioResult, name: str) -> list[float]:
    return [float(np.max(run.max_abs_deg[ARM])) for run in r.of(name)]


def chapter5_claims(study: StudyResult) -> list[Finding]:
    """The thesis's chapter-5 claims the simulation can speak to, each with a verdict."""
    results = comparison_results(study)
    claims = [
        (
            "C1 Craig globally stable",
            "Craig's adaptive computed torque is globally stable, unlike the schemes before it",
        ),
        (
            "C2 proofs only for linear models",
            "the reviewed schemes' stability proofs rest on decoupled linear (or linearised) "
            "robot models, so they hold only under constrained conditions, not for all motion",
        ),
        ("C3 Slotine & Li like Craig", "Slotine's method is very similar to Craig's scheme"),
        (
            "C4 Guo & Angeles cheaper",
            "compared with Lee & Chung's scheme, Guo & Angeles' is simpler and computationally "
            "less complex",
        ),
        (
            "C5 real-time rates",
            "adaptive control offers acceptable results at computationally acceptable update rates",
        ),
    ]
    if not results:
        return [Finding(k, c, NOT_RUN, "", "") for k, c in claims]
    cases = [r.scenario.variant for r in results]
    out = []

    # C1: no divergence, every trial within twice computed torque's max error
    worst = []
    for r in results:
        craig, ct = _runs(r, "adaptive"), _runs(r, "computed-torque")
        craig_div = any(d.controller == "adaptive" for d in r.diverged)
        worst.append((craig_div, max(craig) / ct[0] if craig and ct else np.inf))
    parts = [not d and ratio <= 2.0 for d, ratio in worst]
    out.append(
        Finding(
            *claims[0],
            verdict=AGREES if all(parts) else (PART if any(parts) else DISAGREES),
            measured="largest max |e| j1-3 over the trials / computed torque's: "
            + ", ".join(f"{c} {w:.2f}" for c, (_, w) in zip(cases, worst, strict=True))
            + "; diverged: "
            + (", ".join(c for c, (d, _) in zip(cases, worst, strict=True) if d) or "never"),
            reason="rule: agrees if Craig's runs never diverge and no trial's max |e| exceeds "
            "twice the non-adaptive computed torque's, in every case (a simulation can show "
            "bounded behaviour on these paths, not a proof of global stability).",
        )
    )

    # C2: a reviewed scheme diverging or getting worse from trial 1 to trial 5
    grew = []
    for r in results:
        for name in REVIEWED:
            e = _runs(r, name)
            stopped = any(d.controller == name for d in r.diverged)
            if stopped or (len(e) >= 2 and e[-1] > 1.25 * e[0]):
                what = "diverged" if stopped else f"{e[0]:.2f} -> {e[-1]:.2f} deg"
                grew.append(f"{name} on {r.scenario.variant} ({what})")
    craig_grew = [
        r.scenario.variant
        for r in results
        if len(e := _runs(r, "adaptive")) >= 2 and e[-1] > 1.25 * e[0]
    ]
    one_trial = all(len(r.of(name)) < 2 for r in results for name in REVIEWED)
    if not grew and one_trial:
        verdict = NOT_RUN  # the rule compares the first trial with the last
    elif grew:
        verdict = PART if craig_grew else AGREES
    else:
        verdict = DISAGREES
    out.append(
        Finding(
            *claims[1],
            verdict=verdict,
            measured="reviewed schemes whose max |e| j1-3 grows by more than 25 % from the "
            "first trial to the last, or that diverge: "
            + ("; ".join(grew) if grew else "none")
            + "; Craig's: "
            + (", ".join(craig_grew) if craig_grew else "none"),
            reason="rule: agrees if some reviewed scheme (MRAC, STR, LPAC, LPAC-PD) diverges "
            "or degrades over the repeated trials on the coupled, nonlinear arm while Craig's "
            "does not (in part if Craig's degrades too); disagrees if every reviewed scheme "
            "stays stable and does not degrade, since the simulation then shows no cost of the "
            "missing proofs (not run with a single trial). A missing proof itself cannot be "
            "simulated.",
        )
    )

    # C3: Slotine & Li's last trial within a factor 1.5 of Craig's
    ratios = []
    for r in results:
        sl, cr = _runs(r, "slotine-li"), _runs(r, "adaptive")
        ratios.append(sl[-1] / cr[-1] if sl and cr else np.inf)
    parts = [1 / 1.5 <= x <= 1.5 for x in ratios]
    out.append(
        Finding(
            *claims[2],
            verdict=AGREES if all(parts) else (PART if any(parts) else DISAGREES),
            measured="Slotine & Li's last-trial max |e| j1-3 / Craig's: "
            + ", ".join(f"{c} {x:.2f}" for c, x in zip(cases, ratios, strict=True)),
            reason="rule: agrees if the ratio is within a factor 1.5 either way in every case.",
        )
    )

    # C4: a ratio of two costs timed in the same process (a case runs in one process)
    cost = [dict(r.update_us) for r in results]
    ga = [c.get("lpac-pd", np.nan) / c.get("lpac", np.nan) for c in cost]
    parts = [bool(x < 1.0) for x in ga]
    out.append(
        Finding(
            *claims[3],
            verdict=AGREES if all(parts) else (PART if any(parts) else DISAGREES),
            measured="cost per update, Guo & Angeles / Lee & Chung: "
            + ", ".join(f"{c} {x:.2f}" for c, x in zip(cases, ga, strict=True)),
            reason="rule: agrees if Guo & Angeles' update is cheaper in every case (measured "
            "in this run, so the numbers vary from run to run).",
        )
    )
    out.append(_real_time_rates(claims[4], results, cost))
    return out


def _real_time_rates(
    claim: tuple[str, str], results: list[ScenarioResult], cost: list[dict[str, float]]
) -> Finding:
    """C5, judged on what does not depend on the machine: the results at the thesis's update
    rate. The cost of an update on this machine is reported beside it, as figures."""
    period = results[0].scenario.period
    dt = next((run.result.settings.dt for r in results for run in r.runs), period)
    steps = round(period / dt)
    failed = []
    for r in results:
        ct = _runs(r, "computed-torque")
        for name in ADAPTIVE:
            e = _runs(r, name)
            if any(d.controller == name for d in r.diverged):
                failed.append(f"{name} on {r.scenario.variant} (diverged)")
            elif not e or not ct or e[-1] > 2.0 * ct[0]:
                x = e[-1] / ct[0] if e and ct else np.inf
                failed.append(f"{name} on {r.scenario.variant} ({x:.2f} x)")
    pairs = len(results) * len(ADAPTIVE)
    verdict = AGREES if not failed else (PART if len(failed) < pairs else DISAGREES)
    slowest_us, slowest = max((us, name) for c in cost for name, us in c.items())
    return Finding(
        *claim,
        verdict=verdict,
        measured=f"at one update per {steps} plant steps ({1e3 * period:g} ms), adaptive "
        "schemes whose last trial's max |e| j1-3 exceeds twice computed torque's, or that "
        "diverge: "
        + ("; ".join(failed) if failed else "none")
        + f" (of {pairs} scheme-case pairs). Figures of this machine, not part of the verdict: "
        f"the slowest update, {slowest}'s, {slowest_us:.0f} us against the "
        f"{1e6 * period:.0f} us period (the mean wall-clock cost of one update in Python)",
        reason="rule: the update rate is the thesis's (200 Hz, a fifth of the 1 ms plant rate); "
        "agrees if at that rate every adaptive scheme (Craig, Slotine & Li, MRAC, STR, LPAC, "
        "LPAC-PD) completes every case and ends its last trial within twice the max |e| of "
        "computed torque at the same rate (C1's bound); in part if some scheme-case pairs fail "
        "(named above). Whether an update fits in 5 ms depends on the processor, its load and "
        "the language, so the measured cost is given as figures and decides nothing.",
    )
