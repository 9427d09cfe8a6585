"""The thesis's published findings beside what a run measures, each with a verdict and a rule.

A finding is data, a :class:`Check`: its key, the thesis's claim (quoted), the runs it needs
(by scenario and variant key), a measure returning named numbers, a rule over those numbers
(its parts, with the thresholds as named values), and a narrative whose sentences are chosen
by conditions computed from the same numbers. :meth:`Check.judge` turns numbers into a
:class:`Finding`, so a sentence of the report states an outcome only when the rule computed it.
The verdict (:func:`verdict`) is ``agrees``, ``agrees in part`` or ``disagrees`` (``not run``
when the runs a check needs were not in the study). The verdicts are computed, never tuned: the
simulation's settings are the thesis's, and where the numbers disagree, the check says so.

Findings 1-5 are the chapter's five published findings (convergence, no load, loads, friction,
inaccurate load); the others are the further quantitative sentences of the thesis's chapter 6
that the simulation can check. Errors are over joints 1-3 (the adapted ones) in degrees;
``trial 0`` is the non-adaptive computed-torque run.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..trajectory.paths import thesis_path
from .run import ComparisonResult, ScenarioResult, StudyResult
from .scenarios import (
    CONVERGENCE,
    EXACT_START,
    EXCITATION,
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
    VARIANTS,
    WIDE_BOUNDS,
    scenarios_named,
)

__all__ = [
    "AGREES",
    "CHECKS",
    "DISAGREES",
    "MAIN",
    "NOT_RUN",
    "PART",
    "VARIED",
    "Check",
    "Finding",
    "NotRun",
    "Runs",
    "Say",
    "all_findings",
    "check_all",
    "excitation_gramian",
    "on_bounds",
    "times",
    "trend",
    "trial_final",
    "trial_max",
    "verdict",
]

AGREES, PART, DISAGREES, NOT_RUN = "agrees", "agrees in part", "disagrees", "not run"
ARM = slice(0, 3)
TABLE_DEG = 1e-3
"""The tables' resolution, deg: a change below it is no change."""
ON_BOUND_RTOL = 1e-9
"""Relative tolerance of an estimate "on its bound" (the projection puts it there exactly)."""
VARIED = "*"
"""The variant of a needed run that is the check's own: the variant the check runs under, or
the thesis's settings where that variant leaves the scenario."""

Numbers = dict[str, Any]
"""What a measure returns: named numbers (floats, arrays) and the names they refer to."""


@dataclass(frozen=True)
class Finding:
    """One claim of the thesis beside the measured numbers.

    ``outcome`` holds every condition the rule computed (its parts and the facts the
    narrative rests on), by name; ``numbers`` what the measure returned.
    """

    key: str
    claim: str
    verdict: str
    measured: str
    reason: str
    outcome: Mapping[str, bool] = field(default_factory=dict, compare=False)
    numbers: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)


def verdict(parts: Iterable[bool], required: Iterable[bool] = ()) -> str:
    """The verdict of a rule's parts: ``agrees`` if all hold, ``agrees in part`` if some do,
    ``disagrees`` if none does or a ``required`` part fails."""
    parts, required = list(parts), list(required)
    if not all(required):
        return DISAGREES
    return AGREES if all(parts) else (PART if any(parts) or required else DISAGREES)


class NotRun(Exception):
    """Raised by a measure when the runs present cannot answer the check (the message says
    what it needs)."""


class _Vec:
    """An array formatted element-wise: ``(a, b, c)``; rows of a matrix joined by ``; ``."""

    def __init__(self, x: Any) -> None:
        self.x = np.asarray(x)

    def __format__(self, spec: str) -> str:
        if self.x.ndim > 1:
            return "; ".join(format(_Vec(row), spec) for row in self.x)
        return "(" + ", ".join(format(v, spec) for v in self.x) + ")"


def _formatted(numbers: Mapping[str, Any]) -> dict[str, Any]:
    return {k: _Vec(v) if isinstance(v, np.ndarray) else v for k, v in numbers.items()}


def times(x: float) -> str:
    """``x`` as a multiple in words: ``twice``, ``1.5 times``."""
    return "twice" if x == 2.0 else f"{x:g} times"


def trend(before: float, after: float, up: str = "rises", down: str = "falls") -> str:
    """The word for how a number went: ``down``, ``up`` or ``stays``."""
    return down if after < before else (up if after > before else "stays")


@dataclass(frozen=True)
class Say:
    """A fragment of a finding's narrative, written only when every condition of ``when``
    holds (a name prefixed ``!``: when it does not); ``text`` is formatted with the numbers
    and the thresholds."""

    when: tuple[str, ...]
    text: str


def _none(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    return {}


@dataclass(frozen=True)
class Check:
    """One finding as data.

    ================ ================================================================
    field            meaning
    ================ ================================================================
    key, claim       the finding's key and the thesis's claim, in its words
    needs            the runs it needs, (scenario, variant) with :data:`VARIED` for
                     the check's own variant; ``()``: it measures the model alone
    measure          ``measure(runs)``: the named numbers (:class:`Runs` holds the
                     runs); raises :class:`NotRun` if the runs cannot answer it
    thresholds       the rule's thresholds by name
    parts            ``parts(numbers, thresholds)``: the rule's parts, by name
    required         names of parts without which it disagrees (default: none)
    facts            ``facts(numbers, thresholds)``: further conditions the narrative
                     rests on, by name (not part of the verdict)
    rule             the rule, formatted with the thresholds
    measured         ``measured(numbers)``: the measured sentence, or a template
    narrative        the :class:`Say` fragments, in order, after the rule
    ================ ================================================================
    """

    key: str
    claim: str
    needs: tuple[tuple[str, str], ...]
    measure: Callable[[Runs], Numbers]
    thresholds: Mapping[str, float]
    parts: Callable[[Numbers, Mapping[str, float]], dict[str, bool]]
    rule: str
    measured: str | Callable[[Numbers], str]
    facts: Callable[[Numbers, Mapping[str, float]], dict[str, bool]] = _none
    narrative: tuple[Say, ...] = ()
    required: tuple[str, ...] = ()

    def judge(self, numbers: Numbers) -> Finding:
        """The finding these numbers give: the verdict by the rule, the measured sentence,
        and the rule followed by the narrative fragments whose conditions hold (for a verdict
        in part, the parts not met are named at the end)."""
        parts = self.parts(numbers, self.thresholds)
        outcome = {**parts, **self.facts(numbers, self.thresholds)}
        v = verdict(
            (ok for k, ok in parts.items() if k not in self.required),
            (parts[k] for k in self.required),
        )
        values = {**_formatted(numbers), **self.thresholds}
        values.update({f"{k}_pct": 100 * v for k, v in self.thresholds.items()})
        values.update({f"{k}_times": times(v) for k, v in self.thresholds.items()})
        values.update(
            {f"{k}_sci": f"{v:.0e}".replace("e-0", "e-") for k, v in self.thresholds.items()}
        )
        measured = (
            self.measured.format(**values)
            if isinstance(self.measured, str)
            else self.measured(numbers)
        )
        reason = self.rule.format(**values)
        for say in self.narrative:
            if all(not outcome[c[1:]] if c.startswith("!") else outcome[c] for c in say.when):
                reason += say.text.format(**values)
        if v == PART:
            reason += " Not met: " + "; ".join(k for k, ok in parts.items() if not ok) + "."
        return Finding(self.key, self.claim, v, measured, reason, outcome, numbers)

    def __call__(self, study: StudyResult, variant: str = THESIS) -> Finding:
        """The finding on ``study`` under ``variant``."""
        runs = Runs(study, variant)
        if any(runs.optional(name, v) is None for name, v in self.needs):
            return Finding(self.key, self.claim, NOT_RUN, "", "")
        try:
            numbers = self.measure(runs)
        except NotRun as exc:
            return Finding(self.key, self.claim, NOT_RUN, str(exc), "")
        return self.judge(numbers)


@dataclass(frozen=True)
class Runs:
    """The runs a check reads: ``study`` under ``variant``."""

    study: StudyResult
    variant: str

    def optional(self, name: str, variant: str = VARIED) -> ScenarioResult | None:
        """The scenario ``(name, variant)`` if it ran; :data:`VARIED`: under the check's
        variant, or the thesis's settings if the variant leaves the scenario."""
        if variant == VARIED:
            return self.study.get(name, self.variant) or self.study.get(name, THESIS)
        return self.study.get(name, variant)

    def __call__(self, name: str, variant: str = VARIED) -> ScenarioResult:
        """A needed scenario (the check's ``needs`` guarantee that it ran)."""
        r = self.optional(name, variant)
        if r is None:
            raise NotRun(f"needs {name} / {variant}")
        return r

    def all(self, keys: Iterable[tuple[str, str]]) -> list[ScenarioResult]:
        """The scenarios of ``keys`` that ran, in order."""
        return [r for name, v in keys if (r := self.optional(name, v)) is not None]

    def cases(self, keys: Iterable[tuple[str, str]]) -> list[ComparisonResult]:
        """The comparison cases of ``keys`` that ran, in order."""
        return [r for name, v in keys if (r := self.study.comparison(name, v)) is not None]


def _fmt(x: FloatArray, digits: int = 2) -> str:
    return format(_Vec(x), f".{digits}f")


def trial_max(r: ScenarioResult) -> FloatArray:
    """(trials + 1, 3) max |e| of joints 1-3, deg, trial 0 first."""
    return np.array([run.max_abs_deg[ARM] for run in r.runs])


def trial_final(r: ScenarioResult) -> FloatArray:
    """(trials + 1, 3) final e of joints 1-3, deg (signed), trial 0 first."""
    return np.array([run.final_deg[ARM] for run in r.runs])


def on_bounds(r: ScenarioResult) -> list[tuple[str, str, float]]:
    """(parameter, ``"lower"`` or ``"upper"``, value) of each estimate that ends the last
    trial on a bound (within :data:`ON_BOUND_RTOL`)."""
    est = r.estimates()[-1]
    return [
        (p, "lower" if np.isclose(v, lo) else "upper", float(v))
        for p, v, lo, hi in zip(r.parameters, est, r.lower, r.upper, strict=True)
        if np.isclose(v, lo, rtol=ON_BOUND_RTOL) or np.isclose(v, hi, rtol=ON_BOUND_RTOL)
    ]


def _bounds_text(hits: list[tuple[str, str, float]]) -> str:
    return ", ".join(f"{p}^ on its {side} bound ({v:.3f})" for p, side, v in hits)


# -- 1 convergence ---------------------------------------------------------------------------
def _convergence(runs: Runs) -> Numbers:
    r = runs(CONVERGENCE)
    est = r.estimates()
    out: Numbers = {
        "trials": len(est) - 1,
        "final": est[-1],
        "rel": np.abs(est[-1] - r.truth) / r.truth,
        "removed": 1.0 - np.abs(est[-1] - r.truth) / np.abs(est[0] - r.truth),
        "step": np.abs(np.diff(est, axis=0))[:, ARM].max(axis=1),
    }
    out["rel_pct"], out["removed_pct"] = 100 * out["rel"], 100 * out["removed"]
    hold = runs.optional(CONVERGENCE, HOLD_1MS)
    if hold is not None:
        out["hold_rel_pct"] = 100 * np.abs(hold.estimates()[-1] - hold.truth) / hold.truth
    held = runs.optional(CONVERGENCE, THESIS)  # the 5 ms hold the 1 ms run is compared with
    if held is not None:
        out["held_rel_pct"] = 100 * np.abs(held.estimates()[-1] - held.truth) / held.truth
    exact = runs.optional(CONVERGENCE, EXACT_START)
    if exact is not None:
        out["exact_rel_pct"] = 100 * np.abs(exact.estimates()[-1] - exact.truth) / exact.truth
        out["exact_trials"] = len(exact.adaptive)
    return out


def _convergence_measured(n: Numbers) -> str:
    step = n["step"]
    return (
        f"after {n['trials']} trials {_fmt(n['final'], 4)}: {_fmt(n['rel_pct'], 1)} % from the "
        f"truth, {_fmt(n['removed_pct'], 0)} % of the initial error removed; the change per "
        f"trial {trend(step[0], step[-1])} from {step[0]:.4f} to {step[-1]:.4f}"
    )


def _convergence_facts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    hold, held, exact = n.get("hold_rel_pct"), n.get("held_rel_pct"), n.get("exact_rel_pct")
    return {
        "hold ran": hold is not None,
        "hold compared": hold is not None and held is not None,
        "closer with a 1 ms hold": hold is not None
        and held is not None
        and bool(np.all(hold < held)),
        "exact start ran": exact is not None,
        "moved from the truth": exact is not None and bool(np.any(exact > 100 * t["on"])),
    }


CONVERGENCE_CHECK = Check(
    key="1 convergence",
    claim="after ten trials the estimates of Im1, Im2, Im3 are very close to 1.14, 4.71, 0.827 "
    "but not exactly: the errors become too small to drive the adaptation",
    needs=((CONVERGENCE, VARIED),),
    measure=_convergence,
    thresholds={"within": 0.05, "on": 1e-3},
    parts=lambda n, t: {
        "every estimate moved toward the truth": bool(np.all(n["removed"] > 0.0)),
        f"within {100 * t['within']:g} % of the truth": bool(np.all(n["rel"] < t["within"])),
        "not on the truth": bool(np.all(n["rel"] > t["on"])),
    },
    rule="rule: agrees if every estimate moved toward the truth and ends within {within_pct:g} "
    "% of it but not on it.",
    measured=_convergence_measured,
    facts=_convergence_facts,
    narrative=(
        Say(
            ("closer with a 1 ms hold",),
            " With a 1 ms controller period the estimates end {hold_rel_pct:.1f} % from the "
            "truth: the 5 ms torque hold's own tracking errors bias the discrete update (6.1), "
            "so the estimates settle near, not on, the truth as the errors that drive them shrink.",
        ),
        Say(
            ("hold compared", "!closer with a 1 ms hold"),
            " With a 1 ms controller period the estimates end {hold_rel_pct:.1f} % from the "
            "truth, not closer than with 5 ms on every parameter: the hold does not explain the "
            "gap alone.",
        ),
        Say(
            ("hold ran", "!hold compared"),
            " With a 1 ms controller period the estimates end {hold_rel_pct:.1f} % from the truth.",
        ),
        Say(
            ("moved from the truth",),
            " Started on the truth, the estimates end {exact_rel_pct:.1f} % away from it after "
            "{exact_trials} trials: the hold alone moves them.",
        ),
        Say(
            ("exact start ran", "!moved from the truth"),
            " Started on the truth, the estimates stay within {on_pct:g} % of it after "
            "{exact_trials} trials.",
        ),
    ),
)


# -- 2 no load -------------------------------------------------------------------------------
def _no_load(runs: Runs) -> Numbers:
    r = runs(NO_LOAD)
    if len(r.adaptive) < 2:
        raise NotRun("needs two adaptive trials")
    hits = on_bounds(r)
    return {
        "max": trial_max(r),
        "hits": hits,
        "bias_pct": 100 * r.scenario.inertia_bias,
        "lower_pct": 100 * r.scenario.bounds[0],
    }


def _no_load_measured(n: Numbers) -> str:
    m = n["max"]
    monotone = np.all(np.diff(m[1:], axis=0) <= TABLE_DEG, axis=0)
    hit = _bounds_text(n["hits"])
    return (
        f"max |e| joints 1-3 per trial: {'; '.join(_fmt(row) for row in m)} deg (trial 0: "
        f"computed torque); never growing on joints {[j + 1 for j in range(3) if monotone[j]]}"
        + (f"; {hit}" if hit else "")
    )


def _no_load_facts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    m, hits = n["max"], n["hits"]
    im1_lower = ("Im1", "lower") in [(p, side) for p, side, _ in hits]
    return {
        "Im1^ on its lower bound": im1_lower,
        "another estimate on a bound": any((p, s) != ("Im1", "lower") for p, s, _ in hits),
        "joint 1 stalls": bool(abs(m[-1, 0] - m[-2, 0]) < t["growth"]),
    }


NO_LOAD_CHECK = Check(
    key="2 no load",
    claim="no load: the adaptive error decreases trial after trial and beats the non-adaptive",
    needs=((NO_LOAD, VARIED),),
    measure=_no_load,
    thresholds={"growth": TABLE_DEG},
    parts=lambda n, t: {
        "max |e| never grows on every joint": bool(
            np.all(np.diff(n["max"][1:], axis=0) <= t["growth"])
        ),
        "the last trial beats computed torque": bool(np.all(n["max"][-1] < n["max"][0])),
    },
    rule="rule: agrees if on every joint 1-3 max |e| never grows from trial to trial (by more "
    "than the tables' {growth:g} deg) and the last trial beats computed torque.",
    measured=_no_load_measured,
    facts=_no_load_facts,
    narrative=(
        Say(
            ("Im1^ on its lower bound",),
            " An estimate on a bound stops adapting: with every inertial constant of the model "
            "{bias_pct:+.0f} %, the motor inertias are the only levers, and Im1^ goes as far "
            "down as its {lower_pct:.0f} % bound allows to offset the other constants' excess;",
        ),
        Say(("Im1^ on its lower bound", "joint 1 stalls"), " joint 1's error then stalls."),
        Say(
            ("Im1^ on its lower bound", "!joint 1 stalls"),
            " joint 1's error still changes in the last trial.",
        ),
        Say(
            ("!Im1^ on its lower bound", "another estimate on a bound"),
            " An estimate on a bound stops adapting there.",
        ),
    ),
)


# -- 3 loads ---------------------------------------------------------------------------------
def _loads(runs: Runs) -> Numbers:
    out: Numbers = {"free": trial_max(runs(NO_LOAD))[0], "loads": (HALF_LOAD, FULL_LOAD)}
    for name in out["loads"]:
        r = runs(name)
        out[name] = {"max": trial_max(r), "estimates": r.estimates()[-1], "upper": r.upper}
    out["final3"] = trial_final(runs(FULL_LOAD))[:, 2]
    return out


def _loads_parts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    parts = {}
    base = n["free"]
    for name in n["loads"]:
        m, est, upper = n[name]["max"], n[name]["estimates"], n[name]["upper"]
        poor = m[0].max() > t["poor"] * base.max() and m[-1].max() > t["poor"] * base.max()
        parts[f"{name}: both poor"] = bool(poor)
        parts[f"{name}: Im2^ and Im3^ saturated"] = bool(
            np.isclose(est[1:3], upper[1:3], rtol=ON_BOUND_RTOL).all()
        )
        parts[f"{name}: joint 2 worse every trial"] = bool(
            m[-1][1] > m[0][1] and np.all(np.diff(m[1:, 1]) > 0)
        )
    parts[f"{FULL_LOAD}: joint 3 ends below {t['final3']:g} deg"] = bool(
        np.all(n["final3"][1:] < t["final3"])
    )
    return parts


def _loads_measured(n: Numbers) -> str:
    lines = [
        f"{name}: max |e| computed torque {_fmt(n[name]['max'][0])}, last trial "
        f"{_fmt(n[name]['max'][-1])} deg; Im2^, Im3^ end at {_fmt(n[name]['estimates'][1:3], 3)} "
        f"(upper {_fmt(n[name]['upper'][1:3], 3)})"
        for name in n["loads"]
    ]
    lines.append(f"full load, joint 3 final e per trial: {_fmt(n['final3'])} deg")
    return "; ".join(lines)


LOADS_CHECK = Check(
    key="3 loads",
    claim="half and full load without load knowledge: both controllers poor; Im2^ and Im3^ "
    "saturate at their upper bounds; joint 2 adaptive gets worse than non-adaptive with the "
    "trials; joint 3's final error beyond -8.5 degrees at full load",
    needs=((HALF_LOAD, VARIED), (FULL_LOAD, VARIED), (NO_LOAD, VARIED)),
    measure=_loads,
    thresholds={"poor": 3.0, "final3": -8.5},
    parts=_loads_parts,
    rule="rule: per load, poor = max |e| over {poor:g}x the no-load computed torque's for both "
    "controllers; saturated = Im2^ and Im3^ on their upper bounds after the last trial; worse "
    "= joint 2's max |e| grows every trial past computed torque's; and every adaptive trial "
    "at full load ends joint 3 below {final3:g} deg.",
    measured=_loads_measured,
    facts=lambda n, t: {
        "an estimate short of its upper bound": not all(
            np.isclose(n[k]["estimates"][1:3], n[k]["upper"][1:3], rtol=ON_BOUND_RTOL).all()
            for k in n["loads"]
        )
    },
    narrative=(
        Say(
            ("an estimate short of its upper bound",),
            " The load's error is mostly gravitational: the motor inertias cannot represent "
            "it, so where they drift depends on how the path's acceleration correlates with "
            "that error, not on the load's inertia.",
        ),
    ),
)


# -- 4 friction ------------------------------------------------------------------------------
def _friction(runs: Runs) -> Numbers:
    r, free = runs(FRICTION), runs(NO_LOAD)
    m, f = trial_max(r), np.abs(trial_final(r))
    return {
        "ct": m[0],
        "ratio": m[0] / trial_max(free)[0],
        "last": m[-1],
        "final_ct": f[0],
        "final_last": f[-1],
    }


FRICTION_CHECK = Check(
    key="4 friction",
    claim="friction: not drastically different; the adaptive scheme reduces the maximum "
    "and final error",
    needs=((FRICTION, VARIED), (NO_LOAD, VARIED)),
    measure=_friction,
    thresholds={"drastic": 0.25},
    parts=lambda n, t: {
        "not drastically different": bool(np.all(np.abs(n["ratio"] - 1.0) < t["drastic"])),
        "max |e| reduced": bool(np.all(n["last"] < n["ct"])),
        "final |e| reduced": bool(np.all(n["final_last"] < n["final_ct"])),
    },
    rule="rule: not drastic = computed torque within {drastic_pct:g} % of the frictionless "
    "run on joints 1-3; the last adaptive trial's max and final |e| below computed torque's on "
    "each.",
    measured="computed torque max |e| {ct:.2f} deg, {ratio:.2f} x the frictionless run's; last "
    "adaptive trial max {last:.2f}, |final| {final_last:.2f} against {final_ct:.2f}",
)


# -- 5 inaccurate load -----------------------------------------------------------------------
def _inaccurate_load(runs: Runs) -> Numbers:
    r = runs(INACCURATE_LOAD)
    m, f = trial_max(r), np.abs(trial_final(r))
    return {
        "ct": m[0],
        "last": m[-1],
        "max3_ct": float(m[0][2]),
        "max3_last": float(m[-1][2]),
        "final3_ct": float(f[0][2]),
        "final3_last": float(f[-1][2]),
        "final3_change_pct": 100 * abs(1 - f[-1][2] / f[0][2]),
        "max3_change_pct": 100 * abs(m[-1][2] / m[0][2] - 1),
        "missing_kg": r.scenario.payload - r.scenario.model_payload,
        "bias_pct": 100 * r.scenario.inertia_bias,
    }


def _inaccurate_load_parts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    grows = 1.0 < n["max3_last"] / n["max3_ct"] < 1.0 + t["slightly"]
    ct, last = n["ct"], n["last"]
    return {
        "better (max |e| no larger)": bool(
            np.all(last[:2] <= ct[:2]) and (last[2] <= ct[2] or grows)
        ),
        "joint 3's max |e| grows slightly": bool(grows),
        "joint 3's final |e| much better": bool(n["final3_last"] < t["much"] * n["final3_ct"]),
    }


INACCURATE_LOAD_CHECK = Check(
    key="5 inaccurate load",
    claim="inaccurate load (model 1.0 kg, plant 1.15 kg): the adaptive scheme does better; joint "
    "3's maximum error grows slightly but its final error is much better",
    needs=((INACCURATE_LOAD, VARIED),),
    measure=_inaccurate_load,
    thresholds={"slightly": 0.25, "much": 0.5},
    parts=_inaccurate_load_parts,
    rule="rule: better = last trial's max |e| no larger on joints 1-3 (joint 3 excepted if it "
    "grows by under {slightly_pct:g} %); much better = joint 3's |final| under half computed "
    "torque's.",
    measured="max |e| computed torque {ct:.2f}, last trial {last:.2f} deg; joint 3 |final| "
    "{final3_ct:.3f} -> {final3_last:.3f} deg",
    facts=lambda n, t: {
        "joint 3's max |e| falls": n["max3_last"] < n["max3_ct"],
        "joint 3's final |e| falls": n["final3_last"] < n["final3_ct"],
    },
    narrative=(
        Say(
            ("joint 3's max |e| falls",),
            " Here joint 3's maximum error falls ({max3_ct:.3f} -> {max3_last:.3f} deg) instead "
            "of growing,",
        ),
        Say(
            ("joint 3's max |e| grows slightly",),
            " Here joint 3's maximum error grows slightly ({max3_ct:.3f} -> {max3_last:.3f} deg),",
        ),
        Say(
            ("!joint 3's max |e| falls", "!joint 3's max |e| grows slightly"),
            " Here joint 3's maximum error grows by {max3_change_pct:.0f} % ({max3_ct:.3f} -> "
            "{max3_last:.3f} deg), more than slightly,",
        ),
        Say(
            ("joint 3's final |e| much better",),
            " and its final error falls by {final3_change_pct:.0f} %, past the rule's half.",
        ),
        Say(
            ("joint 3's final |e| falls", "!joint 3's final |e| much better"),
            " and its final error falls by {final3_change_pct:.0f} %: better, but short of the "
            "rule's half.",
        ),
        Say(
            ("!joint 3's final |e| falls",),
            " and its final error does not fall ({final3_ct:.3f} -> {final3_last:.3f} deg).",
        ),
        Say(
            ("better (max |e| no larger)",),
            " The {missing_kg:.2f} kg the model lacks is small beside the {bias_pct:.0f} % "
            "inertia error, which the adaptation corrects as in the no-load case.",
        ),
    ),
)

MAIN: tuple[Check, ...] = (
    CONVERGENCE_CHECK,
    NO_LOAD_CHECK,
    LOADS_CHECK,
    FRICTION_CHECK,
    INACCURATE_LOAD_CHECK,
)
"""The published findings 1-5, the ones the sensitivity section re-checks per variant."""


# -- 6 explicit = Newton-Euler ---------------------------------------------------------------
def _newton_euler(runs: Runs) -> Numbers:
    a, b = runs(NO_LOAD, THESIS), runs(NO_LOAD, NEWTON_EULER)
    return {"gap": float(np.max(np.abs(a.baseline.result.q - b.baseline.result.q)))}


NEWTON_EULER_CHECK = Check(
    key="6 explicit = Newton-Euler",
    claim="for the non-adaptive controller model, the explicit and the Newton-Euler model give "
    "exactly the same results",
    needs=((NO_LOAD, THESIS), (NO_LOAD, NEWTON_EULER)),
    measure=_newton_euler,
    thresholds={"round_off": 1e-9},
    parts=lambda n, t: {"the same up to round-off": n["gap"] < t["round_off"]},
    rule="rule: agrees below {round_off_sci} rad (round-off).",
    measured="largest joint-position difference of the two computed-torque runs: {gap:.1e} rad",
)


# -- 7 quintic extremes ----------------------------------------------------------------------
def _quintic(runs: Runs) -> Numbers:
    path = thesis_path()
    t = np.linspace(0.0, path.duration, 100_001)
    qdd = path.evaluate(t)[2][:, 0]
    i, j = int(np.argmax(qdd)), int(np.argmin(qdd))
    return {
        "t_max": t[i] / path.duration,
        "t_min": t[j] / path.duration,
        "qdd_max": float(qdd[i]),
        "qdd_min": float(qdd[j]),
    }


QUINTIC_CHECK = Check(
    key="7 quintic extremes",
    claim="the quintic's acceleration is largest at the quarter point and smallest at the three "
    "quarters point, with equal magnitudes",
    needs=(),
    measure=_quintic,
    thresholds={"near": 0.02, "equal": 1e-6},
    parts=lambda n, t: {
        f"the extremes within {t['near']:g} T of T/4 and 3T/4": abs(n["t_max"] - 0.25) < t["near"]
        and abs(n["t_min"] - 0.75) < t["near"],
        "equal magnitudes": bool(abs(n["qdd_max"] + n["qdd_min"]) < t["equal"] * n["qdd_max"]),
    },
    rule="rule: the times within {near:g} T of T/4 and 3T/4; the magnitudes equal.",
    measured="extremes at {t_max:.4f} T and {t_min:.4f} T (exactly (3 -+ sqrt 3) / 6), "
    "{qdd_max:.3f} and {qdd_min:.3f} rad/s^2",
)


# -- 8 excitation ----------------------------------------------------------------------------
def excitation_gramian(r: ScenarioResult) -> FloatArray:
    """``int W_d^T W_d dt`` along the desired path (the thesis's persistent-excitation matrix)
    for the Im1..Im3 regressor ``W = diag(qdd1, qdd2, qdd3)``: (3, 3)."""
    res = r.baseline.result
    w = res.qdd_d[:, ARM]
    dt = float(res.t[1] - res.t[0])
    out: FloatArray = np.diag(np.sum(w * w, axis=0) * dt)
    return out


EXCITATION_QUINTICS = tuple(
    (s.name, s.variant) for s in scenarios_named(EXCITATION) if s.path == "quintic"
)
"""The excitation extension's quintics of several durations."""


def _excitation(runs: Runs) -> Numbers:
    rs = sorted(runs.all(EXCITATION_QUINTICS), key=lambda r: r.scenario.path_duration)
    if len(rs) < 2:
        raise NotRun("")
    eig = [np.linalg.eigvalsh(excitation_gramian(r)) for r in rs]
    durations = np.array([r.scenario.path_duration for r in rs])
    return {
        "durations": durations,
        "lam": np.array([float(e[0]) for e in eig]),
        "condition": np.array([float(e[-1] / e[0]) for e in eig]),
        "moved": np.array(
            [float(np.mean(np.abs(r.estimates()[-1] - r.estimates()[0]) / r.truth)) for r in rs]
        ),
        "jerk_ratio": float((durations[1] / durations[0]) ** 3),  # a quintic's jerk ~ 1 / T^3
        "second": float(durations[1]),
    }


def _excitation_facts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    size = n["lam"] * n["durations"] ** 3
    return {
        "condition number 1": bool(np.all(np.abs(n["condition"] - 1.0) < t["one"])),
        "excitation ~ 1/T^3": bool(np.ptp(size) < t["one"] * np.max(size) * 1e3),
        "the fastest path moves the estimates less": bool(n["moved"][0] < n["moved"][1]),
    }


EXCITATION_CHECK = Check(
    key="8 excitation",
    claim="shorter path intervals give higher accelerations, more excitation, faster "
    "adaptation; longer intervals are less exciting",
    needs=(),
    measure=_excitation,
    thresholds={"one": 1e-6},
    parts=lambda n, t: {
        "excitation falls with T": bool(np.all(np.diff(n["lam"]) < 0)),
        "the change of the estimates falls with T": bool(np.all(np.diff(n["moved"]) < 0)),
    },
    rule="rule: agrees if excitation falls with T and so does the change of the estimates, path "
    "by path.",
    measured=lambda n: (
        f"T = {[float(d) for d in n['durations']]} s: smallest eigenvalue of int W^T W dt "
        f"{_fmt(n['lam'], 1)} rad^2/s^3; mean relative change of the estimates over the trials "
        f"{_fmt(100 * n['moved'], 1)} %"
    ),
    facts=_excitation_facts,
    narrative=(
        Say(
            ("condition number 1", "excitation ~ 1/T^3"),
            " For W = diag(qdd1..3) on the same profile for every joint, int W^T W dt is "
            "diagonal with condition number 1 whatever T: excitation is a matter of size, ~ "
            "1/T^3.",
        ),
        Say(
            ("the fastest path moves the estimates less",),
            " On the fastest path the estimates move less, not more: its jerk is {jerk_ratio:g} "
            "times the {second:g} s path's, and the tracking error that the 5 ms torque hold "
            "causes grows with it; that error drives the discrete update (6.1) too and stops "
            "the estimates short of the truth (finding 1), so more excitation does not mean "
            "faster or closer adaptation here.",
        ),
    ),
)


# -- 9 load Gamma ----------------------------------------------------------------------------
def _first_upper(r: ScenarioResult) -> float:
    """Adaptation time, s, until Im2^ or Im3^ first reaches its upper bound (inf: never)."""
    hits = [
        float(run.result.record_t[np.argmax(np.isclose(run.result.record[:, k], r.upper[k]))])
        + (run.trial - 1) * run.result.t[-1]
        for run in r.adaptive
        for k in (1, 2)
        if np.isclose(run.result.record[:, k], r.upper[k]).any()
    ]
    return min(hits) if hits else float("inf")


LOAD_GAMMA_CHECK = Check(
    key="9 load Gamma",
    claim="in the load cases the larger Gamma drives the parameters to their upper limits very "
    "quickly (hence the reduced Gamma)",
    needs=((FULL_LOAD, THESIS), (FULL_LOAD, LARGE_GAMMA)),
    measure=lambda runs: {
        "small": _first_upper(runs(FULL_LOAD, THESIS)),
        "large": _first_upper(runs(FULL_LOAD, LARGE_GAMMA)),
        "gamma_small": np.array(runs(FULL_LOAD, THESIS).scenario.gamma),
        "gamma_large": np.array(runs(FULL_LOAD, LARGE_GAMMA).scenario.gamma),
    },
    thresholds={},
    parts=lambda n, t: {"the larger Gamma reaches a bound sooner": n["large"] < n["small"]},
    rule="rule: agrees if the larger Gamma reaches an upper bound sooner.",
    measured="full load: first estimate on an upper bound after {large:.3f} s of adaptation with "
    "diag{gamma_large:g}, {small:.3f} s with diag{gamma_small:g}",
)


# -- 10 wider bounds -------------------------------------------------------------------------
def _wide_bounds(runs: Runs) -> Numbers:
    a, b = runs(FULL_LOAD, THESIS), runs(FULL_LOAD, WIDE_BOUNDS)
    return {
        "final": np.abs(trial_final(a)[-1]),
        "final_wide": np.abs(trial_final(b)[-1]),
        "estimates": a.estimates()[-1][1:3],
        "estimates_wide": b.estimates()[-1][1:3],
        "upper": a.upper[1:3],
        "upper_pct": 100 * a.scenario.bounds[1],
        "upper_wide_pct": 100 * b.scenario.bounds[1],
    }


def _wide_bounds_measured(n: Numbers) -> str:
    return (
        f"Im2^, Im3^ end at {_fmt(n['estimates'], 3)} ({n['upper_pct']:+.0f} %) and "
        f"{_fmt(n['estimates_wide'], 3)} ({n['upper_wide_pct']:+.0f} %); full load, last trial "
        f"|final e| joints 1-3: {_fmt(n['final'])} deg with {n['upper_pct']:+.0f} %, "
        f"{_fmt(n['final_wide'])} with {n['upper_wide_pct']:+.0f} %"
    )


WIDE_BOUNDS_CHECK = Check(
    key="10 wider bounds",
    claim="increasing the upper limits for Im2 and Im3 did not improve position tracking under "
    "load",
    needs=((FULL_LOAD, THESIS), (FULL_LOAD, WIDE_BOUNDS)),
    measure=_wide_bounds,
    thresholds={"improved": 0.2, "removed_deg": 0.5},
    parts=lambda n, t: {
        "joint 3's final error not improved": not bool(
            n["final_wide"][2] < (1.0 - t["improved"]) * n["final"][2]
        )
    },
    rule="rule: disagrees if joint 3's final error falls by over {improved_pct:g} %.",
    measured=_wide_bounds_measured,
    facts=lambda n, t: {
        "Im3^ past the bound": bool(n["estimates_wide"][1] > n["upper"][1]),
        "joint 3's final error falls": bool(n["final_wide"][2] < n["final"][2]),
        "joint 3's final error removed": bool(n["final_wide"][2] < t["removed_deg"]),
    },
    narrative=(
        Say(
            (
                "Im3^ past the bound",
                "joint 3's final error falls",
                "!joint 3's final error removed",
            ),
            " With room to grow, Im3^ rises past {upper_pct:+.0f} % and the larger inertia term "
            "answers more of joint 3's sag, which the load's gravity causes; it does not remove "
            "it (a gravity error needs a gravity term: see the load estimation below).",
        ),
        Say(
            ("Im3^ past the bound", "joint 3's final error removed"),
            " With room to grow, Im3^ rises past {upper_pct:+.0f} % and joint 3's final error "
            "ends under {removed_deg:g} deg.",
        ),
        Say(
            ("Im3^ past the bound", "!joint 3's final error falls"),
            " Im3^ rises past {upper_pct:+.0f} %, but joint 3's final error does not fall.",
        ),
        Say(
            ("!Im3^ past the bound",),
            " Even with room to grow, Im3^ stays within {upper_pct:+.0f} %.",
        ),
        Say(
            ("!joint 3's final error not improved",),
            " The thesis may have widened the bounds less.",
        ),
    ),
)


# -- 11 joint 1 under load -------------------------------------------------------------------
def _diagonal_growth(payload: float) -> FloatArray:
    """Relative growth of D11, D22, D33 by ``payload`` kg at every joint 0.6 rad (mid-path)."""
    from ..dynamics.explicit import ExplicitDynamics
    from ..model.parameters import AKB86

    q = np.full(6, 0.6)
    # the NumPy path (the compiled one's mass matrix is the same bit for bit): two matrices do
    # not pay for loading numba's code into the process that writes the report
    loaded = AKB86.with_payload(payload)
    d0 = np.diag(ExplicitDynamics.from_parameters(AKB86, compiled=False).mass_matrix(q))[:3]
    d1 = np.diag(ExplicitDynamics.from_parameters(loaded, compiled=False).mass_matrix(q))[:3]
    out: FloatArray = d1 / d0 - 1.0
    return out


def _joint1(runs: Runs) -> Numbers:
    r = runs(FULL_LOAD, THESIS)
    m = trial_max(r)
    growth = _diagonal_growth(r.scenario.payload)
    least = int(np.argmin(growth)) + 1
    follows = [t for t, row in enumerate(m) if list(np.argsort(row)) == list(np.argsort(growth))]
    return {
        "max": m,
        "growth_pct": 100 * growth,
        "least": least,
        "follows": follows,
        "joint2_below": [t for t, row in enumerate(m) if row[1] < row[0]],
    }


JOINT1_CHECK = Check(
    key="11 joint 1 under load",
    claim="under load D11 grows less than D22 and D33, so the first joint's errors are "
    "considerably less than the second's and third's",
    needs=((FULL_LOAD, THESIS),),
    measure=_joint1,
    thresholds={},
    parts=lambda n, t: {
        "joint 1 below joint 2": bool(np.all(n["max"][:, 0] < n["max"][:, 1])),
        "joint 1 below joint 3": bool(np.all(n["max"][:, 0] < n["max"][:, 2])),
    },
    rule="rule: joint 1's max |e| below joint 2's and joint 3's in every trial.",
    measured="full load max |e| joints 1, 2, 3 per trial: {max:.2f} deg; the load raises D11, "
    "D22, D33 at mid-path (every joint 0.6 rad) by {growth_pct:.1f} %",
    facts=lambda n, t: {
        "D11 grows least": n["least"] == 1,
        "the errors follow the growth in every trial": len(n["follows"]) == len(n["max"]),
        "the errors follow the growth in some trial": bool(n["follows"]),
        "joint 2 below joint 1 in some trial": bool(n["joint2_below"]),
    },
    narrative=(
        Say(("D11 grows least",), " The premise holds: D11 grows least."),
        Say(
            ("!D11 grows least",),
            " The premise does not hold here: D{least}{least} grows least, not D11.",
        ),
        Say(
            ("the errors follow the growth in every trial",),
            " The errors of joints 1-3 rank as the growth of D_ii in every trial.",
        ),
        Say(
            (
                "the errors follow the growth in some trial",
                "!the errors follow the growth in every trial",
            ),
            " The errors of joints 1-3 rank as the growth of D_ii in trials {follows} only: the "
            "load's error is mostly gravitational, and joint 1, turning about the vertical, "
            "carries no gravity torque at all.",
        ),
        Say(
            ("!the errors follow the growth in some trial",),
            " The errors of joints 1-3 do not rank as the growth of D_ii in any trial: the "
            "load's error is mostly gravitational, and joint 1, turning about the vertical, "
            "carries no gravity torque at all.",
        ),
        Say(
            ("joint 2 below joint 1 in some trial",),
            " Joint 2's error is below joint 1's in trials {joint2_below}; why is not analysed "
            "here.",
        ),
    ),
)


# -- 12 loads with friction ------------------------------------------------------------------
def _friction_loads(runs: Runs) -> Numbers:
    out: Numbers = {"loads": (HALF_LOAD, FULL_LOAD)}
    for name in out["loads"]:
        fa, fb = trial_final(runs(name, THESIS)), trial_final(runs(name, FRICTION_LOAD))
        out[name] = {"final": fa, "final_friction": fb}
    return out


def _friction_loads_parts(n: Numbers, t: Mapping[str, float]) -> dict[str, bool]:
    parts = {}
    for name in n["loads"]:
        fa, fb = n[name]["final"], n[name]["final_friction"]
        change = np.abs(fb - fa)
        parts[f"{name} similar"] = bool(
            np.all((change <= t["similar"] * np.abs(fa)) | (change <= t["similar_deg"]))
        )
    return parts


def _friction_loads_measured(n: Numbers) -> str:
    lines = []
    for name in n["loads"]:
        fa, fb = n[name]["final"], n[name]["final_friction"]
        change = np.abs(fb - fa)
        k = np.unravel_index(np.argmax(change / np.maximum(np.abs(fa), 1e-9)), change.shape)
        lines.append(
            f"{name}: final e (joints 1-3, every trial) changes by at most {change.max():.3f} "
            f"deg; the largest relative change {fa[k]:+.3f} -> {fb[k]:+.3f} deg (trial {k[0]}, "
            f"joint {k[1] + 1})"
        )
    return "; ".join(lines)


FRICTION_LOADS_CHECK = Check(
    key="12 loads with friction",
    claim="the half and full load rerun with friction give results similar to those without",
    needs=tuple((name, v) for name in (HALF_LOAD, FULL_LOAD) for v in (THESIS, FRICTION_LOAD)),
    measure=_friction_loads,
    thresholds={"similar": 0.2, "similar_deg": 0.1},
    parts=_friction_loads_parts,
    rule="rule: similar = every final error within {similar_pct:g} % or {similar_deg:g} deg of the "
    "frictionless run's, per load.",
    measured=_friction_loads_measured,
)


# -- 13 link inertias ------------------------------------------------------------------------
def _link_inertias(runs: Runs) -> Numbers:
    a, b = runs(NO_LOAD, THESIS), runs(NO_LOAD, LINK_INERTIAS)
    return {
        "motor": trial_max(a)[-1],
        "link": trial_max(b)[-1],
        "motor_names": ", ".join(a.parameters),
        "link_names": ", ".join(b.parameters),
    }


LINK_INERTIAS_CHECK = Check(
    key="13 link inertias",
    claim="adapting link inertias instead of actuator inertias did not perform as well",
    needs=((NO_LOAD, THESIS), (NO_LOAD, LINK_INERTIAS)),
    measure=_link_inertias,
    thresholds={},
    parts=lambda n, t: {
        "the link-inertia scheme's largest error larger": bool(n["link"].max() > n["motor"].max())
    },
    rule="rule: agrees if the link-inertia scheme's largest error is larger.",
    measured="no load, last trial max |e| joints 1-3: {motor:.2f} deg adapting {motor_names}, "
    "{link:.2f} adapting {link_names}",
    narrative=(
        Say(
            ("!the link-inertia scheme's largest error larger",),
            " {link_names} sit on the mass matrix's diagonal with constant or slowly varying "
            "coefficients, like the motor inertias; the thesis's argument (a link inertia "
            "multiplied by cos^2 q2 has little effect) applies to terms such as I3, not to "
            "these.",
        ),
    ),
)

CHECKS: tuple[Check, ...] = (
    *MAIN,
    NEWTON_EULER_CHECK,
    QUINTIC_CHECK,
    EXCITATION_CHECK,
    LOAD_GAMMA_CHECK,
    WIDE_BOUNDS_CHECK,
    JOINT1_CHECK,
    FRICTION_LOADS_CHECK,
    LINK_INERTIAS_CHECK,
)
"""Every check, in the report's order."""


def check_all(
    study: StudyResult, variant: str = THESIS, checks: tuple[Check, ...] = CHECKS
) -> list[Finding]:
    """Every check on ``study`` under ``variant`` (a scenario it leaves is the thesis's)."""
    return [c(study, variant) for c in checks]


def all_findings(study: StudyResult) -> dict[str, list[Finding]]:
    """Every check under the thesis's settings, findings 1-5 under every sensitivity variant
    that ran.

    Parameters
    ----------
    study : StudyResult
        A run of :func:`~puma_pin.study.run.run_study`.

    Returns
    -------
    dict of str to list of Finding
        Variant name (``"thesis"`` first) to its findings, each with its verdict.
    """
    out = {THESIS: check_all(study, THESIS, CHECKS)}
    ran = {r.scenario.variant for r in study.results}
    for v in VARIANTS:
        if v.name in ran and v.sensitivity:
            out[v.name] = check_all(study, v.name, MAIN)
    return out
