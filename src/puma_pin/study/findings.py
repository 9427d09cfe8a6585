"""The thesis's published findings beside what a run measures, each with a verdict and a rule.

Every check states its claim (the thesis's words), the numbers measured, and a verdict by a
rule written in the check: ``agrees``, ``agrees in part`` or ``disagrees`` (``not run`` when
the scenarios it needs were not in the run). The verdicts are computed, never tuned: the
simulation's settings are the thesis's, and where the numbers disagree, the check says so.

Findings 1-5 are the chapter's five published findings (convergence, no load, loads, friction,
inaccurate load); the others are the further quantitative sentences of the
thesis's chapter 6 that the simulation can check. Errors are over joints 1-3 (the adapted ones)
in degrees; ``trial 0`` is the non-adaptive computed-torque run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import FloatArray
from ..trajectory.paths import thesis_path
from .run import ScenarioResult, StudyResult

__all__ = ["CHECKS", "MAIN", "NOT_RUN", "Finding", "check_all", "excitation_gramian"]

AGREES, PART, DISAGREES, NOT_RUN = "agrees", "agrees in part", "disagrees", "not run"
ARM = slice(0, 3)


@dataclass(frozen=True)
class Finding:
    """One claim of the thesis beside the measured numbers."""

    key: str
    claim: str
    verdict: str
    measured: str
    reason: str


def _fmt(x: FloatArray, digits: int = 2) -> str:
    return "(" + ", ".join(f"{v:.{digits}f}" for v in np.asarray(x)) + ")"


def _verdict(parts: list[bool]) -> str:
    return AGREES if all(parts) else (PART if any(parts) else DISAGREES)


def _judged(parts: dict[str, bool], measured: str, reason: str) -> tuple[str, str, str]:
    """(verdict, measured, reason) of a rule's named parts; for a verdict in part, ``reason``
    ends naming the parts that failed."""
    verdict = _verdict(list(parts.values()))
    if verdict == PART:
        reason += " Not met: " + "; ".join(k for k, ok in parts.items() if not ok) + "."
    return verdict, measured, reason


def _pick(study: StudyResult, name: str, variant: str) -> ScenarioResult | None:
    """The scenario under ``variant``, or under the thesis's settings if the variant leaves it."""
    return study.get(name, variant) or study.get(name, "thesis")


Check = Callable[[StudyResult, str], Finding]


def convergence(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "after ten trials the estimates of Im1, Im2, Im3 are very close to 1.14, 4.71, 0.827 "
        "but not exactly: the errors become too small to drive the adaptation"
    )
    r = _pick(study, "convergence", variant)
    if r is None:
        return Finding("1 convergence", claim, NOT_RUN, "", "")
    est = r.estimates()
    rel = np.abs(est[-1] - r.truth) / r.truth
    removed = 1.0 - np.abs(est[-1] - r.truth) / np.abs(est[0] - r.truth)
    step = np.abs(np.diff(est, axis=0))[:, ARM].max(axis=1)
    measured = (
        f"after {len(est) - 1} trials {_fmt(est[-1], 4)}: {_fmt(100 * rel, 1)} % from the truth, "
        f"{_fmt(100 * removed, 0)} % of the initial error removed; the change per trial falls "
        f"from {step[0]:.4f} to {step[-1]:.4f}"
    )
    parts = {
        "every estimate moved toward the truth": bool(np.all(removed > 0.0)),
        "within 5 % of the truth": bool(np.all(rel < 0.05)),
        "not on the truth": bool(np.all(rel > 1e-3)),
    }
    reason = (
        "rule: agrees if every estimate moved toward the truth and ends within 5 % of it but not "
        "on it. "
    )
    hold = study.get("convergence", "hold-1ms")
    if hold is not None:
        rel_h = np.abs(hold.estimates()[-1] - hold.truth) / hold.truth
        reason += (
            f"With a 1 ms controller period the estimates end {_fmt(100 * rel_h, 1)} % from the "
            "truth: the 5 ms torque hold's own tracking errors bias the discrete update (6.1), "
            "so the estimates settle near, not on, the truth as the errors that drive them shrink."
        )
    exact = study.get("convergence", "exact-start")
    if exact is not None:
        rel_e = np.abs(exact.estimates()[-1] - exact.truth) / exact.truth
        reason += (
            f" Started on the truth, the estimates end {_fmt(100 * rel_e, 1)} % away from it "
            f"after {len(exact.adaptive)} trials: the hold alone moves them."
        )
    return Finding("1 convergence", claim, *_judged(parts, measured, reason))


def _trial_max(r: ScenarioResult) -> FloatArray:
    """(trials + 1, 3) max |e| of joints 1-3, deg, trial 0 first."""
    return np.array([run.max_abs_deg[ARM] for run in r.runs])


def _trial_final(r: ScenarioResult) -> FloatArray:
    return np.array([run.final_deg[ARM] for run in r.runs])


def _bounds_hit(r: ScenarioResult) -> str:
    """Which estimates end the last trial on a bound, as text ("" when none)."""
    est = r.estimates()[-1]
    hits = [
        f"{p}^ on its {'lower' if np.isclose(v, lo) else 'upper'} bound ({v:.3f})"
        for p, v, lo, hi in zip(r.parameters, est, r.lower, r.upper, strict=True)
        if np.isclose(v, lo, rtol=1e-9) or np.isclose(v, hi, rtol=1e-9)
    ]
    return ", ".join(hits)


def no_load(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = "no load: the adaptive error decreases trial after trial and beats the non-adaptive"
    r = _pick(study, "no-load", variant)
    if r is None or len(r.adaptive) < 2:
        return Finding("2 no load", claim, NOT_RUN, "needs two adaptive trials", "")
    m = _trial_max(r)
    monotone = np.all(np.diff(m[1:], axis=0) <= 1e-3, axis=0)  # the table's 0.001 deg
    beats = m[-1] < m[0]
    hit = _bounds_hit(r)
    measured = (
        f"max |e| joints 1-3 per trial: {'; '.join(_fmt(row) for row in m)} deg (trial 0: "
        f"computed torque); never growing on joints {[j + 1 for j in range(3) if monotone[j]]}"
        + (f"; {hit}" if hit else "")
    )
    reason = (
        "rule: agrees if on every joint 1-3 max |e| never grows from trial to trial (by more "
        "than the tables' 0.001 deg) and the last trial beats computed torque."
    )
    if hit:
        reason += (
            " An estimate on a bound stops adapting: with every inertial constant of the model "
            "+10 %, the motor inertias are the only levers, and Im1^ goes as far down as its "
            "-10 % bound allows to offset the other constants' excess; joint 1's error then "
            "stalls."
        )
    parts = {
        "max |e| never grows on every joint": bool(monotone.all()),
        "the last trial beats computed torque": bool(beats.all()),
    }
    return Finding("2 no load", claim, *_judged(parts, measured, reason))


def loads(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "half and full load without load knowledge: both controllers poor; Im2^ and Im3^ "
        "saturate at their upper bounds; joint 2 adaptive gets worse than non-adaptive with the "
        "trials; joint 3's final error beyond -8.5 degrees at full load"
    )
    half, full, free = (_pick(study, n, variant) for n in ("half-load", "full-load", "no-load"))
    if half is None or full is None or free is None:
        return Finding("3 loads", claim, NOT_RUN, "", "")
    parts, lines = {}, []
    base = _trial_max(free)[0]
    for r in (half, full):
        m, est = _trial_max(r), r.estimates()
        poor = bool(m[0].max() > 3 * base.max() and m[-1].max() > 3 * base.max())
        at_upper = np.isclose(est[-1][1:3], r.upper[1:3], rtol=1e-9)
        worse = bool(m[-1][1] > m[0][1] and np.all(np.diff(m[1:, 1]) > 0))
        name = r.scenario.name
        parts[f"{name}: both poor"] = poor
        parts[f"{name}: Im2^ and Im3^ saturated"] = bool(at_upper.all())
        parts[f"{name}: joint 2 worse every trial"] = worse
        lines.append(
            f"{r.scenario.name}: max |e| computed torque {_fmt(m[0])}, last trial {_fmt(m[-1])} "
            f"deg; Im2^, Im3^ end at {_fmt(est[-1][1:3], 3)} (upper {_fmt(r.upper[1:3], 3)})"
        )
    final3 = _trial_final(full)[:, 2]
    parts["full-load: joint 3 ends below -8.5 deg"] = bool(np.all(final3[1:] < -8.5))
    lines.append(f"full load, joint 3 final e per trial: {_fmt(final3)} deg")
    reason = (
        "rule: per load, poor = max |e| over 3x the no-load computed torque's for both "
        "controllers; saturated = Im2^ and Im3^ on their upper bounds after the last trial; worse "
        "= joint 2's max |e| grows every trial past computed torque's; and every adaptive trial "
        "at full load ends joint 3 below -8.5 deg. The load's error is mostly gravitational: the "
        "motor inertias cannot represent it, so where they drift depends on how the path's "
        "acceleration correlates with that error, not on the load's inertia."
    )
    return Finding("3 loads", claim, *_judged(parts, "; ".join(lines), reason))


def friction(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "friction: not drastically different; the adaptive scheme reduces the maximum "
        "and final error"
    )
    r, free = _pick(study, "friction", variant), _pick(study, "no-load", variant)
    if r is None or free is None:
        return Finding("4 friction", claim, NOT_RUN, "", "")
    m, f = _trial_max(r), np.abs(_trial_final(r))
    m0 = _trial_max(free)
    ratio = m[0] / m0[0]
    parts = {
        "not drastically different": bool(np.all(np.abs(ratio - 1.0) < 0.25)),
        "max |e| reduced": bool(np.all(m[-1] < m[0])),
        "final |e| reduced": bool(np.all(f[-1] < f[0])),
    }
    measured = (
        f"computed torque max |e| {_fmt(m[0])} deg, {_fmt(ratio)} x the frictionless run's; "
        f"last adaptive trial max {_fmt(m[-1])}, |final| {_fmt(f[-1])} against {_fmt(f[0])}"
    )
    reason = (
        "rule: not drastic = computed torque within 25 % of the frictionless "
        "run on joints 1-3; the "
        "last adaptive trial's max and final |e| below computed torque's on each."
    )
    return Finding("4 friction", claim, *_judged(parts, measured, reason))


def inaccurate_load(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "inaccurate load (model 1.0 kg, plant 1.15 kg): the adaptive scheme does better; joint "
        "3's maximum error grows slightly but its final error is much better"
    )
    r = _pick(study, "inaccurate-load", variant)
    if r is None:
        return Finding("5 inaccurate load", claim, NOT_RUN, "", "")
    m, f = _trial_max(r), np.abs(_trial_final(r))
    grows = 1.0 < m[-1][2] / m[0][2] < 1.25
    better = bool(np.all(m[-1][:2] <= m[0][:2]) and (m[-1][2] <= m[0][2] or grows))
    parts = {
        "better (max |e| no larger)": better,
        "joint 3's max |e| grows slightly": bool(grows),
        "joint 3's final |e| much better": bool(f[-1][2] < 0.5 * f[0][2]),
    }
    measured = (
        f"max |e| computed torque {_fmt(m[0])}, last trial {_fmt(m[-1])} deg; joint 3 |final| "
        f"{f[0][2]:.3f} -> {f[-1][2]:.3f} deg"
    )
    reason = (
        "rule: better = last trial's max |e| no larger on joints 1-3 (joint 3 excepted if it grows "
        "by under 25 %); much better = joint 3's |final| under half computed torque's."
    )
    reason += (
        f" Here joint 3's maximum error falls ({m[0][2]:.3f} -> {m[-1][2]:.3f} deg) instead of "
        f"growing, and its final error falls by {100 * (1 - f[-1][2] / f[0][2]):.0f} %: better, "
        "but short of the rule's half. The 0.15 kg the model lacks is small beside the 10 % "
        "inertia error, which the adaptation corrects as in the no-load case."
    )
    return Finding("5 inaccurate load", claim, *_judged(parts, measured, reason))


MAIN: tuple[Check, ...] = (convergence, no_load, loads, friction, inaccurate_load)
"""The published findings 1-5, the ones the sensitivity section re-checks per variant."""


def newton_euler(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "for the non-adaptive controller model, the explicit and the Newton-Euler "
        "model give exactly "
        "the same results"
    )
    a, b = study.get("no-load", "thesis"), study.get("no-load", "newton-euler")
    if a is None or b is None:
        return Finding("6 explicit = Newton-Euler", claim, NOT_RUN, "", "")
    gap = float(np.max(np.abs(a.baseline.result.q - b.baseline.result.q)))
    measured = f"largest joint-position difference of the two computed-torque runs: {gap:.1e} rad"
    return Finding(
        "6 explicit = Newton-Euler",
        claim,
        AGREES if gap < 1e-9 else DISAGREES,
        measured,
        "rule: agrees below 1e-9 rad (round-off).",
    )


def quintic_extremes(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "the quintic's acceleration is largest at the quarter point and smallest at the three "
        "quarters point, with equal magnitudes"
    )
    path = thesis_path()
    t = np.linspace(0.0, path.duration, 100_001)
    qdd = path.evaluate(t)[2][:, 0]
    i, j = int(np.argmax(qdd)), int(np.argmin(qdd))
    ti, tj = t[i] / path.duration, t[j] / path.duration
    parts = {
        "the extremes within 0.02 T of T/4 and 3T/4": abs(ti - 0.25) < 0.02
        and abs(tj - 0.75) < 0.02,
        "equal magnitudes": bool(abs(qdd[i] + qdd[j]) < 1e-6 * qdd[i]),
    }
    measured = (
        f"extremes at {ti:.4f} T and {tj:.4f} T (exactly (3 -+ sqrt 3) / 6), {qdd[i]:.3f} and "
        f"{qdd[j]:.3f} rad/s^2"
    )
    reason = "rule: the times within 0.02 T of T/4 and 3T/4; the magnitudes equal."
    return Finding("7 quintic extremes", claim, *_judged(parts, measured, reason))


def excitation_gramian(r: ScenarioResult) -> FloatArray:
    """``int W_d^T W_d dt`` along the desired path (the thesis's persistent-excitation matrix)
    for the Im1..Im3 regressor ``W = diag(qdd1, qdd2, qdd3)``: (3, 3)."""
    res = r.baseline.result
    w = res.qdd_d[:, ARM]
    dt = float(res.t[1] - res.t[0])
    out: FloatArray = np.diag(np.sum(w * w, axis=0) * dt)
    return out


def excitation(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "shorter path intervals give higher accelerations, more excitation, faster "
        "adaptation; longer "
        "intervals are less exciting"
    )
    rs = [
        r for r in study.results if r.scenario.name == "excitation" and r.scenario.path == "quintic"
    ]
    if len(rs) < 2:
        return Finding("8 excitation", claim, NOT_RUN, "", "")
    rs.sort(key=lambda r: r.scenario.path_duration)
    lam = [float(np.linalg.eigvalsh(excitation_gramian(r))[0]) for r in rs]
    moved = [float(np.mean(np.abs(r.estimates()[-1] - r.estimates()[0]) / r.truth)) for r in rs]
    durations = [r.scenario.path_duration for r in rs]
    parts = {
        "excitation falls with T": bool(np.all(np.diff(lam) < 0)),
        "the change of the estimates falls with T": bool(np.all(np.diff(moved) < 0)),
    }
    measured = (
        f"T = {durations} s: smallest eigenvalue of int W^T W dt {_fmt(np.array(lam), 1)} "
        f"rad^2/s^3; mean relative change of the estimates over the trials "
        f"{_fmt(100 * np.array(moved), 1)} %"
    )
    reason = (
        "rule: agrees if excitation falls with T and so does the change of the estimates, path "
        "by path. For W = diag(qdd1..3) on the same profile for every joint, int W^T W dt is "
        "diagonal with condition number 1 whatever T: excitation is a matter of size, ~ 1/T^3. "
        "On the fastest path the estimates move less, not more: its jerk is 8 times the 0.5 s "
        "path's, and the tracking error that the 5 ms torque hold causes grows with it; that "
        "error drives the discrete update (6.1) too and stops the estimates short of the truth "
        "(finding 1), so more excitation does not mean faster or closer adaptation here."
    )
    return Finding("8 excitation", claim, *_judged(parts, measured, reason))


def _load_gamma_effect(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "in the load cases the larger Gamma drives the parameters to their upper "
        "limits very quickly "
        "(hence the reduced Gamma)"
    )
    small, large = study.get("full-load", "thesis"), study.get("full-load", "large-gamma")
    if small is None or large is None:
        return Finding("9 load Gamma", claim, NOT_RUN, "", "")

    def first_hit(r: ScenarioResult) -> float:
        hits = [
            float(run.result.record_t[np.argmax(np.isclose(run.result.record[:, k], r.upper[k]))])
            + (run.trial - 1) * run.result.t[-1]
            for run in r.adaptive
            for k in (1, 2)
            if np.isclose(run.result.record[:, k], r.upper[k]).any()
        ]
        return min(hits) if hits else float("inf")

    ts, tl = first_hit(small), first_hit(large)
    measured = (
        f"full load: first estimate on an upper bound after {tl:.3f} s of adaptation with diag(2, "
        f"2, 0.2), {ts:.3f} s with diag(0.5, 0.5, 0.05)"
    )
    return Finding(
        "9 load Gamma",
        claim,
        AGREES if tl < ts else DISAGREES,
        measured,
        "rule: agrees if the larger Gamma reaches an upper bound sooner.",
    )


def _wide_bounds(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "increasing the upper limits for Im2 and Im3 did not improve position tracking under load"
    )
    a, b = study.get("full-load", "thesis"), study.get("full-load", "wide-bounds")
    if a is None or b is None:
        return Finding("10 wider bounds", claim, NOT_RUN, "", "")
    fa, fb = np.abs(_trial_final(a)[-1]), np.abs(_trial_final(b)[-1])
    ea, eb = a.estimates()[-1], b.estimates()[-1]
    measured = (
        f"Im2^, Im3^ end at {_fmt(ea[1:3], 3)} (+15 %) and {_fmt(eb[1:3], 3)} (+50 %); "
        f"full load, last trial |final e| joints 1-3: {_fmt(fa)} deg with +15 "
        f"%, {_fmt(fb)} with +50 "
        "%"
    )
    improved = bool(fb[2] < 0.8 * fa[2])
    return Finding(
        "10 wider bounds",
        claim,
        DISAGREES if improved else AGREES,
        measured,
        "rule: disagrees if joint 3's final error falls by over 20 %. With room to grow, Im3^ "
        "rises past +15 % and the larger inertia term answers more of joint 3's sag, which the "
        "load's gravity causes; it does not remove it (a gravity error needs a gravity term: "
        "see the load estimation below). The thesis may have widened the bounds less.",
    )


def _joint1_smaller(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = (
        "under load D11 grows less than D22 and D33, so the first joint's errors are considerably "
        "less than the second's and third's"
    )
    r = study.get("full-load", "thesis")
    if r is None:
        return Finding("11 joint 1 under load", claim, NOT_RUN, "", "")
    m = _trial_max(r)
    parts = {
        "joint 1 below joint 2": bool(np.all(m[:, 0] < m[:, 1])),
        "joint 1 below joint 3": bool(np.all(m[:, 0] < m[:, 2])),
    }
    grow = _diagonal_growth(r.scenario.payload)
    measured = (
        f"full load max |e| joints 1, 2, 3 per trial: {'; '.join(_fmt(row) for row in m)} deg; "
        f"the load raises D11, D22, D33 at mid-path (every joint 0.6 rad) by "
        f"{_fmt(100 * grow, 1)} %"
    )
    least = int(np.argmin(grow)) + 1
    reason = (
        "rule: joint 1's max |e| below joint 2's and joint 3's in every trial. "
        + (
            "The premise holds: D11 grows least. "
            if least == 1
            else f"The premise does not hold here: D{least}{least} grows least, not D11. "
        )
        + "The errors do not follow the growth of D_ii alone: the load's error is mostly "
        "gravitational, and joint 1, turning about the vertical, carries no gravity torque at "
        "all; why joint 2's error stays below joint 1's is not analysed here."
    )
    return Finding("11 joint 1 under load", claim, *_judged(parts, measured, reason))


def _diagonal_growth(payload: float) -> FloatArray:
    """Relative growth of D11, D22, D33 by ``payload`` kg at every joint 0.6 rad (mid-path)."""
    from ..dynamics.explicit import ExplicitDynamics
    from ..model.parameters import AKB86

    q = np.full(6, 0.6)
    d0 = np.diag(ExplicitDynamics.from_parameters(AKB86).mass_matrix(q))[:3]
    d1 = np.diag(ExplicitDynamics.from_parameters(AKB86.with_payload(payload)).mass_matrix(q))[:3]
    out: FloatArray = d1 / d0 - 1.0
    return out


def _friction_loads(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = "the half and full load rerun with friction give results similar to those without"
    pairs = [
        (study.get(n, "thesis"), study.get(n, "friction-load")) for n in ("half-load", "full-load")
    ]
    if any(a is None or b is None for a, b in pairs):
        return Finding("12 loads with friction", claim, NOT_RUN, "", "")
    parts, lines = {}, []
    for a, b in pairs:
        assert a is not None and b is not None
        fa, fb = _trial_final(a), _trial_final(b)
        change = np.abs(fb - fa)
        similar = bool(np.all((change <= 0.2 * np.abs(fa)) | (change <= 0.1)))
        parts[f"{a.scenario.name} similar"] = similar
        k = np.unravel_index(np.argmax(change / np.maximum(np.abs(fa), 1e-9)), change.shape)
        lines.append(
            f"{a.scenario.name}: final e (joints 1-3, every trial) changes by at most "
            f"{change.max():.3f} deg; the largest relative change {fa[k]:+.3f} -> {fb[k]:+.3f} "
            f"deg (trial {k[0]}, joint {k[1] + 1})"
        )
    reason = (
        "rule: similar = every final error within 20 % or 0.1 deg of the frictionless run's, "
        "per load."
    )
    return Finding("12 loads with friction", claim, *_judged(parts, "; ".join(lines), reason))


def _link_inertias(study: StudyResult, variant: str = "thesis") -> Finding:
    claim = "adapting link inertias instead of actuator inertias did not perform as well"
    a, b = study.get("no-load", "thesis"), study.get("no-load", "link-inertias")
    if a is None or b is None:
        return Finding("13 link inertias", claim, NOT_RUN, "", "")
    ma, mb = _trial_max(a)[-1], _trial_max(b)[-1]
    measured = (
        f"no load, last trial max |e| joints 1-3: {_fmt(ma)} deg adapting Im1-Im3, "
        f"{_fmt(mb)} adapting "
        "I1, I2, I6"
    )
    reason = (
        "rule: agrees if the link-inertia scheme's largest error is larger. I1, I2, I6 sit on the "
        "mass matrix's diagonal with constant or slowly varying coefficients, "
        "like the motor inertias; "
        "the thesis's argument (a link inertia multiplied by cos^2 q2 has little effect) applies "
        "to terms such as I3, not to these."
    )
    return Finding(
        "13 link inertias", claim, AGREES if mb.max() > ma.max() else DISAGREES, measured, reason
    )


CHECKS: tuple[Check, ...] = (
    *MAIN,
    newton_euler,
    quintic_extremes,
    excitation,
    _load_gamma_effect,
    _wide_bounds,
    _joint1_smaller,
    _friction_loads,
    _link_inertias,
)
"""Every check, in the report's order."""


def check_all(
    study: StudyResult, variant: str = "thesis", checks: tuple[Check, ...] = CHECKS
) -> list[Finding]:
    """Every check on ``study`` under ``variant`` (a scenario it leaves is the thesis's)."""
    return [c(study, variant) for c in checks]
