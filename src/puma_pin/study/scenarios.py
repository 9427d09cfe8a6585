"""The thesis's Chapter 6 study as data: scenarios, their settings, and the sensitivity variants.

A :class:`Scenario` holds every setting of one row of the thesis's study (its Table 6.1, which
the text lacks), including the ones the thesis leaves open; each open setting is a named field
with the choice made and the thesis's words that support it (:data:`OPEN_SETTINGS`). The
sensitivity variants (:data:`VARIANTS`) change one open setting each; the report measures what
the alternative does to every finding.

The thesis's settings (chapter 6): the explicit model for plant and controller; the controller's
inertial constants +10 %; kp = 100, kv = 20; psi = 8; a 1 ms plant and a 5 ms controller; the
thesis's integrator; Im1..Im3 adapted within -10 % / +15 % of the truth from +10 % (1.254,
5.181, 0.9097; the thesis prints 0.90); every joint 0.1 -> 1.1 rad by a quintic in 0.5 s.

References
----------
The thesis's chapter 6 ("Simulation and Results").
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any

from .._checks import check_real
from ..model.parameters import PARAMETER_SETS

__all__ = [
    "COMPARED",
    "COMPARISON",
    "CONSENSUS_ARM",
    "CONTROLLERS",
    "CONVERGENCE",
    "CRAIG_DIFFERENCED",
    "EXACT_START",
    "EXCITATION",
    "EXTENSIONS",
    "FRICTION",
    "FRICTION_LOAD",
    "FULL_LOAD",
    "HALF_LOAD",
    "HOLD_1MS",
    "INACCURATE_LOAD",
    "LARGE_GAMMA",
    "LINK_INERTIAS",
    "LOAD_ESTIMATION",
    "NEWTON_EULER",
    "NO_ACCELERATION",
    "NO_ACCELERATION_CASES",
    "NO_LOAD",
    "OPEN_SETTINGS",
    "SCENARIOS",
    "SCHEME_NAMES",
    "SLOTINE_LI",
    "THESIS",
    "THESIS_SCENARIOS",
    "VARIANTS",
    "WIDE_BOUNDS",
    "Scenario",
    "Variant",
    "no_acceleration_variant",
    "scenario",
    "scenarios_named",
]

THESIS = "thesis"
"""The variant name of a scenario under the thesis's settings."""
CONVERGENCE, NO_LOAD, HALF_LOAD, FULL_LOAD, FRICTION, INACCURATE_LOAD = (
    "convergence", "no-load", "half-load", "full-load", "friction", "inaccurate-load",
)  # fmt: skip
"""The names of the thesis's scenarios (:data:`THESIS_SCENARIOS`)."""
LOAD_ESTIMATION, NO_ACCELERATION, EXCITATION, CONTROLLERS = (
    "load-estimation", "no-acceleration", "excitation", "controllers",
)  # fmt: skip
"""The names of the extensions (:data:`EXTENSIONS`) and of the controller comparison."""
HOLD_1MS, EXACT_START, LARGE_GAMMA, WIDE_BOUNDS, FRICTION_LOAD, LINK_INERTIAS, NEWTON_EULER = (
    "hold-1ms", "exact-start", "large-gamma", "wide-bounds", "friction-load", "link-inertias",
    "newton-euler",
)  # fmt: skip
CONSENSUS_ARM = "consensus-arm"
"""The variant with the consensus parameter set as the true arm (issue 25)."""
"""The names of the variants some findings read besides the thesis's (:data:`VARIANTS`)."""
SLOTINE_LI, CRAIG_DIFFERENCED = "slotine-li", "craig-differenced"
"""The two ways of the ``no-acceleration`` extension: Slotine & Li's law, and Craig's scheme
with W from differenced, quantised encoder positions."""


def no_acceleration_variant(case: str, way: str) -> str:
    """The variant of the ``no-acceleration`` extension running ``case`` the ``way`` given.

    >>> no_acceleration_variant(NO_LOAD, SLOTINE_LI)
    'no-load/slotine-li'
    """
    return f"{case}/{way}"


SCHEME_NAMES = ("craig", "craig-load", "slotine-li", "comparison")
"""Adaptive schemes: Craig's with the thesis's Im1..Im3 (``craig``), Craig's adapting the
payload's mass and first moment too, through the Pinocchio regressor (``craig-load``), and
Slotine & Li's, which needs no measured acceleration (``slotine-li``); ``comparison`` runs
every controller of :data:`COMPARED` on the scenario instead (the ``controllers`` family)."""

COMPARED = (
    "pd", "pid", "computed-torque", "adaptive", "mrac", "str", "lpac", "lpac-pd", "slotine-li",
)  # fmt: skip
"""The controllers of the ``controllers`` family (thesis chapter 5), by their table names: PD
(5.2) and PID (5.3) with gravity compensation, computed torque (5.6-5.7), Craig's adaptive
computed torque (5.20-5.28), Dubowsky & DesForges' MRAC (5.13-5.15), the self-tuning
regulator (5.16), Lee & Chung's LPAC and Guo & Angeles' PD variant (5.17-5.19), and Slotine &
Li's adaptive control."""


@dataclass(frozen=True)
class Scenario:
    """One scenario of the study; fields in SI units (kg, s, rad).

    ===================== ===================================================================
    field                 meaning
    ===================== ===================================================================
    name, variant         the ``scenario`` and ``variant`` columns of ``table.csv``
    description           one line for the report
    payload               the plant's load on link 6 at link 6's centre of mass, kg
    friction              the plant's friction: viscous = Coulomb = 0.1 Im (thesis eq. 4.26)
    model_payload         the load the controller's model assumes, kg
    inertia_bias          the controller model's inertial constants times ``1 + inertia_bias``
    load_bias             ``"scaled"``: the bias applies to the model's load too; ``"exact"``:
                          the load's part of the constants is exact
    initial_bias          initial estimates: the truth times ``1 + initial_bias``
    initial               explicit initial estimates (overrides ``initial_bias``)
    gamma                 the adaptation gains (diagonal of Gamma), one per adapted parameter
    psi                   the filter of ``E1 = ed + psi e``, 1/s
    bounds                the projection, relative to the truth: (-0.10, +0.15)
    trials                adaptive trials; the non-adaptive run is trial 0
    scheme                one of ``SCHEME_NAMES``
    acceleration          W's acceleration: ``"measured"`` (the plant's) or ``"differenced"``
    encoder_resolution    rad; > 0 quantises the sensed positions and differences velocities
    integrator            the plant integrator (``thesis``, ``euler``, ``rk4``)
    period                the controller period, s
    constants             the plant's (and so the model's) constants: ``"derived"`` from the
                          link parameters, or ``"quoted"``: AKB86's printed table where quoted
    adapted               the adapted parameters (``craig`` scheme): Im1..Im3 in the thesis
    baseline_model        the non-adaptive controller's model: ``"explicit"`` or, to check the
                          thesis's remark that both agree, ``"newton_euler"``
    path_duration         the quintic's duration, s
    path                  ``"quintic"`` (0.1 -> 1.1 rad) or ``"excitation"`` (0.1 -> 1.1 ->
                          0.1 rad, a path designed to excite the adapted inertias)
    trial_length          length of a trial, s; ``None``: the path's duration
    arm                   the true arm's parameter set, a name of
                          ``puma_pin.model.parameters.PARAMETER_SETS``: ``"akb86"`` (the
                          thesis's) or ``"consensus"`` (the Robotics Toolbox's, with its own
                          friction, asymmetric Coulomb included); the controller model is
                          derived from the same set
    ===================== ===================================================================
    """

    name: str
    description: str
    variant: str = THESIS
    payload: float = 0.0
    friction: bool = False
    model_payload: float = 0.0
    inertia_bias: float = 0.1
    load_bias: str = "scaled"
    initial_bias: float = 0.1
    initial: tuple[float, ...] | None = None
    gamma: tuple[float, ...] = (2.0, 2.0, 0.2)
    psi: float = 8.0
    bounds: tuple[float, float] = (-0.10, 0.15)
    trials: int = 5
    scheme: str = "craig"
    acceleration: str = "measured"
    encoder_resolution: float = 0.0
    integrator: str = "thesis"
    period: float = 0.005
    constants: str = "derived"
    adapted: tuple[str, ...] = ("Im1", "Im2", "Im3")
    baseline_model: str = "explicit"
    path_duration: float = 0.5
    path: str = "quintic"
    trial_length: float | None = None
    arm: str = "akb86"

    def __post_init__(self) -> None:
        for f in ("payload", "model_payload", "encoder_resolution"):
            check_real(f"Scenario.{f}", getattr(self, f), low=0.0)
        for f in ("period", "path_duration", "psi"):
            check_real(f"Scenario.{f}", getattr(self, f), low=0.0, strict=True)
        check_real("Scenario.inertia_bias", self.inertia_bias, low=-1.0, strict=True)
        choices = {
            "load_bias": ("scaled", "exact"),
            "scheme": SCHEME_NAMES,
            "acceleration": ("measured", "differenced"),
            "constants": ("derived", "quoted"),
            "path": ("quintic", "excitation"),
            "baseline_model": ("explicit", "newton_euler"),
            "arm": tuple(PARAMETER_SETS),
        }
        for f, allowed in choices.items():
            if getattr(self, f) not in allowed:
                raise ValueError(f"Scenario.{f} must be one of {allowed}, got {getattr(self, f)!r}")
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise ValueError(f"Scenario.trials must be an integer >= 1, got {self.trials!r}")
        if self.arm != "akb86" and (self.friction or self.constants != "derived"):
            raise ValueError(
                f"Scenario.arm {self.arm!r} carries its own friction and has no quoted "
                "constants: friction must be False and constants 'derived'"
            )
        lo, hi = self.bounds
        if not -1.0 < lo <= 0.0 <= hi:
            raise ValueError(f"Scenario.bounds must be (lower <= 0, upper >= 0), got {self.bounds}")

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values by field name, e.g. ``trials=2``.

        Returns
        -------
        Scenario
            The copy; this scenario is unchanged.
        """
        return replace(self, **changes)

    def settings(self) -> dict[str, Any]:
        """Every field as plain data (for ``results.json``).

        Returns
        -------
        dict of str to object
            Field name to value.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}


_LOAD_GAMMA = (0.5, 0.5, 0.05)
_LOAD_ESTIMATION_GAMMA = (2.0, 2.0, 0.2, 0.2, 0.2, 0.2, 2.0, 0.05)
"""Gamma of ``craig-load`` (Im1..Im6, m6, MZ6), by one rule, never retuned: the thesis's no-load
gains for Im1..Im3; its joint-3 gain 0.2 for every motor inertia under 1 kg m^2 (Im4..Im6);
the mass m6 the gain of Im2 (the joint it loads most); the first moment MZ6, which acts on the
light wrist, the thesis's smallest load-case gain, 0.05."""

_NO_ACCELERATION = (
    (NO_LOAD, 0.0, (2.0, 2.0, 0.2)),
    (FRICTION, 0.0, (2.0, 2.0, 0.2)),
    (FULL_LOAD, 2.3, _LOAD_GAMMA),
)
"""(case, payload, Gamma) of the ``no-acceleration`` extension."""
NO_ACCELERATION_CASES = tuple(case for case, _, _ in _NO_ACCELERATION)
"""The thesis scenarios the ``no-acceleration`` extension reruns."""

THESIS_SCENARIOS: tuple[Scenario, ...] = (
    Scenario(
        CONVERGENCE,
        "exact model but Im1-Im3 +10 %; 10 trials (thesis fig. 6.5-6.7)",
        inertia_bias=0.0,
        trials=10,
    ),
    Scenario(NO_LOAD, "all inertial constants +10 %, no load (fig. 6.8-6.10)"),
    Scenario(
        HALF_LOAD,
        "plant + 1.15 kg on link 6, model without load (fig. 6.11-6.13)",
        payload=1.15,
        gamma=_LOAD_GAMMA,
    ),
    Scenario(
        FULL_LOAD,
        "plant + 2.3 kg on link 6, model without load (fig. 6.14-6.16)",
        payload=2.3,
        gamma=_LOAD_GAMMA,
    ),
    Scenario(
        FRICTION,
        "plant with viscous and Coulomb friction, model without (fig. 6.17-6.19)",
        friction=True,
    ),
    Scenario(
        INACCURATE_LOAD,
        "plant + 1.15 kg, model + 1.0 kg (fig. 6.20-6.22)",
        payload=1.15,
        model_payload=1.0,
    ),
)
"""The thesis's chapter-6 scenarios, in its order."""

EXTENSIONS: tuple[Scenario, ...] = (
    Scenario(
        LOAD_ESTIMATION,
        "half load; Craig's scheme adapting Im1-Im6 and the payload's mass and first moment",
        variant=HALF_LOAD,
        payload=1.15,
        scheme="craig-load",
        gamma=_LOAD_ESTIMATION_GAMMA,
    ),
    Scenario(
        LOAD_ESTIMATION,
        "full load; Craig's scheme adapting Im1-Im6 and the payload's mass and first moment",
        variant=FULL_LOAD,
        payload=2.3,
        scheme="craig-load",
        gamma=_LOAD_ESTIMATION_GAMMA,
    ),
    *(
        Scenario(
            NO_ACCELERATION,
            f"{case}: Slotine & Li's adaptive law, no measured acceleration",
            variant=no_acceleration_variant(case, SLOTINE_LI),
            payload=load,
            friction=case == FRICTION,
            scheme="slotine-li",
            gamma=gamma,
        )
        for case, load, gamma in _NO_ACCELERATION
    ),
    *(
        Scenario(
            NO_ACCELERATION,
            f"{case}: Craig's scheme with W from differenced, quantised encoder positions "
            "(1e-4 rad)",
            variant=no_acceleration_variant(case, CRAIG_DIFFERENCED),
            payload=load,
            friction=case == FRICTION,
            acceleration="differenced",
            encoder_resolution=1e-4,
            gamma=gamma,
        )
        for case, load, gamma in _NO_ACCELERATION
    ),
    *(
        Scenario(
            EXCITATION,
            f"convergence scenario on a {duration:g} s quintic",
            variant=f"T={duration:g}s",
            inertia_bias=0.0,
            path_duration=duration,
        )
        for duration in (0.25, 0.5, 1.0, 2.0)
    ),
    Scenario(
        EXCITATION,
        "convergence scenario on the designed path 0.1 -> 1.1 -> 0.1 rad in 0.5 s",
        variant="designed",
        inertia_bias=0.0,
        path="excitation",
    ),
)
"""The study beyond the thesis (its chapter 7's future work)."""

COMPARISON: tuple[Scenario, ...] = tuple(
    case.with_(
        name=CONTROLLERS,
        variant=case.name,
        description="every controller of chapter 5 (adaptive ones: trials 1-5): "
        + case.description.split(" (fig.")[0],
        scheme="comparison",
    )
    for case in THESIS_SCENARIOS
    if case.name in (NO_LOAD, FULL_LOAD, FRICTION, INACCURATE_LOAD)
)
"""The ``controllers`` family: every controller of :data:`COMPARED` on the no-load, full-load,
friction and inaccurate-load cases with the thesis's settings (the variant names the case;
Craig's Gamma is the case's, Slotine & Li's by its stated rule), 5 repeated trials each."""

SCENARIOS: dict[tuple[str, str], Scenario] = {
    (s.name, s.variant): s for s in (*THESIS_SCENARIOS, *EXTENSIONS, *COMPARISON)
}
"""Every scenario by (name, variant)."""


@dataclass(frozen=True)
class Variant:
    """A sensitivity variant: the thesis's scenarios with one open setting changed."""

    name: str
    description: str
    changes: dict[str, Any] = field(default_factory=dict)
    scenarios: tuple[str, ...] = tuple(s.name for s in THESIS_SCENARIOS)
    sensitivity: bool = True
    """False for a variant run only to explain a finding (its verdicts are not compared)."""


VARIANTS: tuple[Variant, ...] = (
    Variant("rk4", "RK4 instead of the thesis's first-order integrator", {"integrator": "rk4"}),
    Variant(
        "quoted-constants",
        "plant and model constants from AKB86's quoted table where quoted (I1 = 1.43, I3 = 1.38, "
        "...) instead of derived from the link parameters",
        {"constants": "quoted"},
    ),
    Variant(
        "differenced-acceleration",
        "W's acceleration differenced from the sensed velocities instead of the plant's",
        {"acceleration": "differenced"},
    ),
    Variant(
        "settle-1s",
        "trials of 1 s: the 0.5 s path, then 0.5 s holding its end",
        {"trial_length": 1.0},
    ),
    Variant(HOLD_1MS, "the controller updated every 1 ms instead of 5 ms", {"period": 0.001}),
    Variant(
        EXACT_START,
        "the adaptive estimates start on the truth (not +10 %): what moves them is the hold",
        {"initial_bias": 0.0},
        (CONVERGENCE,),
        sensitivity=False,
    ),
    Variant(
        "im3-0.90",
        "initial Im3 estimate 0.90 as the thesis prints, not 0.9097 (+10 %)",
        {"initial": (1.254, 5.181, 0.90)},
        (CONVERGENCE, NO_LOAD, FRICTION),
    ),
    Variant(
        "load-bias-exact",
        "the +10 % bias left off the model's 1.0 kg load",
        {"load_bias": "exact"},
        (INACCURATE_LOAD,),
    ),
    Variant(
        LARGE_GAMMA,
        "the no-load Gamma diag(2, 2, 0.2) for the half and full load (the thesis reduced it)",
        {"gamma": (2.0, 2.0, 0.2)},
        (HALF_LOAD, FULL_LOAD),
    ),
    Variant(
        WIDE_BOUNDS,
        "upper bounds +50 % instead of +15 % for the half and full load",
        {"bounds": (-0.10, 0.50)},
        (HALF_LOAD, FULL_LOAD),
    ),
    Variant(
        FRICTION_LOAD,
        "the half and full load with the plant's friction too",
        {"friction": True},
        (HALF_LOAD, FULL_LOAD),
    ),
    Variant(
        LINK_INERTIAS,
        "link inertias I1, I2, I6 (the arm's largest, on a11, a22, a33) adapted instead of Im1-Im3",
        {"adapted": ("I1", "I2", "I6")},
        (NO_LOAD,),
    ),
    Variant(
        NEWTON_EULER,
        "the non-adaptive controller's model by Newton-Euler instead of the explicit model",
        {"baseline_model": "newton_euler"},
        (NO_LOAD,),
    ),
    Variant(
        "load-gamma",
        "Gamma = diag(0.5, 0.5, 0.05) for the inaccurate load, as for the other load cases",
        {"gamma": _LOAD_GAMMA},
        (INACCURATE_LOAD,),
    ),
    Variant(
        CONSENSUS_ARM,
        "the consensus parameter set (Corke & Armstrong-Helouvry 1994, the Robotics Toolbox's "
        "Puma560) as the true arm, with its own friction; the controller model +10 % from it",
        {"arm": "consensus"},
        (CONVERGENCE, NO_LOAD, HALF_LOAD, FULL_LOAD, INACCURATE_LOAD),
    ),
)
"""The sensitivity variants (each changes one open setting)."""

OPEN_SETTINGS: tuple[tuple[str, str, str, str], ...] = (
    (
        "trial length",
        "0.5 s, the path's duration",
        '"the time axis represents the 500ms required to traverse the 0.5 second trajectory"',
        "settle-1s",
    ),
    (
        "W's acceleration",
        "the plant's acceleration over the last plant step",
        '"in this simulation the joint acceleration appears in the W matrix" (measured, as '
        "chapter 7 calls it a requirement)",
        "differenced-acceleration",
    ),
    (
        "+10 % on the model's load",
        "scaled with the other inertial constants",
        '"all inertial parameters that are not estimated are increased by ten percent"',
        "load-bias-exact",
    ),
    (
        "Gamma, inaccurate load",
        "diag(2, 2, 0.2)",
        "the text gives none; the no-load cases' (the model knows most of the load)",
        "load-gamma",
    ),
    (
        "initial Im3",
        "0.9097 (+10 % of 0.827)",
        '"initially set to 1.254, 5.181, and 0.90" (0.90 is 0.9097 rounded: the others are exact '
        "+10 %)",
        "im3-0.90",
    ),
    (
        "integrator",
        "the thesis's first-order scheme",
        '"a linear integrator is used to update the joint velocity and joint position"',
        "rk4",
    ),
    (
        "plant constants",
        "derived from the link parameters",
        '"the full explicit model where all lengths, masses, and inertias are assumed to be the '
        'true values"',
        "quoted-constants",
    ),
    (
        "update order",
        "torque of period n from P^(n-1); the same D^ serves the update",
        '"the mass matrix D at sample n uses the P(n-1) values"',
        "- (an implementation choice, not varied)",
    ),
    (
        "controller period",
        "5 ms",
        '"the controller is only updated every 5 ms"',
        "hold-1ms",
    ),
)
"""(setting, the choice made, the thesis's words behind it, the variant measuring the other)."""


def scenarios_named(name: str) -> tuple[Scenario, ...]:
    """Every scenario of :data:`SCENARIOS` called ``name``, in order.

    >>> [s.variant for s in scenarios_named(LOAD_ESTIMATION)]
    ['half-load', 'full-load']
    """
    return tuple(s for (n, _), s in SCENARIOS.items() if n == name)


def scenario(name: str, variant: str = THESIS, **overrides: Any) -> Scenario:
    """The scenario ``(name, variant)``, a sensitivity variant of a thesis scenario, with
    ``overrides`` applied.

    Parameters
    ----------
    name : str
        A scenario name (``"no-load"``, ``"full-load"``, ...; the keys of :data:`SCENARIOS`).
    variant : str
        ``"thesis"``, an extension's variant or a sensitivity variant's name.
    **overrides
        Fields to change, e.g. ``trials=2``.

    Returns
    -------
    Scenario
        The scenario, validated.

    Raises
    ------
    ValueError
        For an unknown ``(name, variant)``, listing the known ones.

    Examples
    --------
    >>> scenario("full-load").gamma
    (0.5, 0.5, 0.05)
    >>> scenario("no-load", "rk4").integrator
    'rk4'
    """
    if (name, variant) in SCENARIOS:
        base = SCENARIOS[(name, variant)]
    else:
        thesis = SCENARIOS.get((name, THESIS))
        var = next((v for v in VARIANTS if v.name == variant), None)
        if thesis is None or var is None or name not in var.scenarios:
            known = sorted({f"{n}/{v}" for n, v in SCENARIOS})
            raise ValueError(
                f"no scenario {name!r} with variant {variant!r}; scenarios: {known}; variants of "
                f"the thesis scenarios: {[v.name for v in VARIANTS]}"
            )
        base = thesis.with_(variant=variant, **var.changes)
    return base.with_(**overrides) if overrides else base
