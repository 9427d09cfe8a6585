"""A walk over the library's public entry points with hostile values.

Each entry point is one argument of one public constructor, function or method, the others
valid. Every hostile value (text, booleans, complex numbers, NaN, +-inf, 1e308, wrong shapes,
negative sizes, None, arbitrary objects) put in that argument must end in one of two ways:

* a named error: :class:`TypeError` or :class:`ValueError` (``DynamicsError`` and
  ``UnreachablePose`` are ValueErrors) whose message names the argument (or, for a
  ``NonFiniteResult``, the method), not NumPy's, Python's or Pinocchio's own message;
* a finite result: every float in what is returned (arrays, dataclasses, tuples, paths evaluated
  at a few times) is finite.

Anything else fails: NaN or inf in a result, AttributeError, IndexError, KeyError, a
ZeroDivisionError, an OverflowError, a message that does not name the argument.

A fixed corpus covers every entry point with every kind of hostile value; a Hypothesis
strategy of hostile values adds a few generated ones per entry point.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from puma_pin import (
    AKB86,
    LSPB,
    Adaptation,
    ArmParameters,
    ExplicitConstants,
    ExplicitDynamics,
    Gains,
    LagrangeEulerDynamics,
    NewtonEulerDynamics,
    PinocchioDynamics,
    Quintic,
    Sensing,
    SimulationSettings,
    ViaPath,
    coupling_coefficients,
    euler_zyx_to_matrix,
    inverse_kinematics,
    inverse_kinematics_euler,
    jacobian,
    jacobian_dot,
    kinetic_energy,
    line_poses,
    link_transforms,
    make_backend,
    make_controller,
    manipulability,
    matrix_to_euler_zyx,
    pose,
    potential_energy,
    run_trials,
    sample,
    simulate,
    singularities,
    straight_line,
    thesis_path,
    tool_pose,
    validate,
)
from puma_pin.control.registry import CONTROLLERS
from puma_pin.dynamics.interface import DynamicsError, NonFiniteResult

# ---- the hostile values -------------------------------------------------------------------------


class Opaque:
    """An object of no expected type."""

    def __repr__(self) -> str:
        return "<Opaque>"


HOSTILE: dict[str, Any] = {
    "text": "abc",
    "empty text": "",
    "bool": True,
    "complex": 1 + 2j,
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "1e308": 1e308,
    "-1e308": -1e308,
    "negative size": -3,
    "zero": 0,
    "None": None,
    "object": Opaque(),
    "empty list": [],
    "nested empty": [[]],
    "vector 5": np.zeros(5),
    "vector 7": np.ones(7),
    "matrix 2x3": np.zeros((2, 3)),
    "vector of nan": np.full(6, math.nan),
    "vector of 1e308": np.full(6, 1e308),
    "vector of text": ["a"] * 6,
    "vector of complex": [1j] * 6,
    "vector of bool": [True] * 6,
    "ragged": [[0.0], [0.0, 1.0]],
    "batch of 1e308": np.full((2, 6), 1e308),
    "3-vector of 1e308": np.full(3, 1e308),
    "pose at 1e308": np.block([[np.eye(3), np.full((3, 1), 1e308)], [np.zeros((1, 3)), 1.0]]),
}
"""The fixed corpus: each kind of hostile value once."""


def hostile() -> st.SearchStrategy[Any]:
    """Generated hostile values: text, booleans, complex, extreme or non-finite floats, negative
    sizes, and arrays of a wrong shape or of such entries."""
    extreme = st.one_of(
        st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324]),
        st.floats(1e150, 1.7e308),
        st.floats(-1.7e308, -1e150),
    )
    shapes = st.sampled_from([(0,), (1,), (5,), (7,), (2, 3), (6, 6, 1), (3, 5)])
    return st.one_of(
        st.text(max_size=4),
        st.booleans(),
        st.complex_numbers(max_magnitude=1e3, allow_nan=False, allow_infinity=False),
        extreme,
        st.integers(-(10**6), -1),
        arrays(np.float64, shapes, elements=st.floats(-1.0, 1.0)),
        arrays(np.float64, st.just((6,)), elements=extreme),
        st.lists(st.text(max_size=2), min_size=6, max_size=6),
    )


# ---- the oracle ---------------------------------------------------------------------------------
_NUMPY_WORDS = (
    "could not convert",
    "operands could not be broadcast",
    "object of type",
    "not iterable",
    "not subscriptable",
    "unsupported operand",
    "has no attribute",
    "index out of range",
    "unhashable",
)


def _names(message: str, names: Iterable[str]) -> bool:
    return any(
        re.search(rf"(?<![A-Za-z0-9_]){re.escape(n)}(?![A-Za-z0-9_])", message) for n in names
    )


def _finite(x: Any, depth: int = 0) -> bool:
    """Whether every float reachable in ``x`` is finite (arrays, numbers, containers,
    dataclasses, and paths evaluated at a few times)."""
    if depth > 6:
        return True
    if isinstance(x, (bool, str, type(None))):
        return True
    if isinstance(x, (int, float, complex, np.number)):
        return bool(np.isfinite(x))
    if isinstance(x, np.ndarray):
        return x.dtype.kind not in "fc" or bool(np.all(np.isfinite(x)))
    if isinstance(x, (list, tuple)):
        return all(_finite(v, depth + 1) for v in x)
    if isinstance(x, dict):
        return all(_finite(v, depth + 1) for v in x.values())
    if hasattr(x, "evaluate") and hasattr(x, "duration"):
        t = np.linspace(0.0, float(x.duration), 5)
        return _finite(float(x.duration)) and _finite(x.evaluate(t), depth + 1)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return all(_finite(getattr(x, f.name), depth + 1) for f in dataclasses.fields(x))
    return True  # a backend, a controller: built, nothing to read


@dataclass(frozen=True)
class Entry:
    """One argument of one public entry point: ``call(value)`` with the others valid."""

    name: str
    call: Callable[[Any], Any]
    names: tuple[str, ...]  # what a message may name: the argument, its field, the method
    errors: tuple[type[Exception], ...] = (TypeError, ValueError)


def check(entry: Entry, value: Any) -> str:
    """Run ``entry`` on ``value``; fail unless a named error or a finite result. Returns how it
    ended: "refused" or "accepted"."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # NumPy's overflow notes
            out = entry.call(value)
    except entry.errors as exc:
        message = str(exc)
        assert _names(message, entry.names), (
            f"{entry.name}({value!r}): {type(exc).__name__} does not name {entry.names}: "
            f"{message!r}"
        )
        assert not any(w in message for w in _NUMPY_WORDS), (
            f"{entry.name}({value!r}): a message of NumPy or Python, not ours: {message!r}"
        )
        if isinstance(exc, DynamicsError):
            assert isinstance(exc, NonFiniteResult) or _names(message, entry.names)
        return "refused"
    assert _finite(out), f"{entry.name}({value!r}) returned a non-finite result: {out!r}"
    return "accepted"


# ---- the entry points ---------------------------------------------------------------------------
Z = np.zeros(6)
Q = np.array([0.1, -0.4, 0.9, 0.2, 0.5, -0.3])
QD = np.linspace(-1.0, 1.0, 6)
ZZ = np.zeros((2, 6))
PATH = thesis_path()
SHORT = SimulationSettings(duration=0.02)
T0 = tool_pose(Q)
LINK = AKB86.links[2]
IK = inverse_kinematics(T0)

BACKENDS: dict[str, Any] = {
    "pinocchio": PinocchioDynamics(AKB86),
    "explicit": ExplicitDynamics.from_parameters(AKB86),
    "explicit-numpy": ExplicitDynamics.from_parameters(AKB86, compiled=False),
    "newton_euler": NewtonEulerDynamics(AKB86),
    "newton_euler_wo3": NewtonEulerDynamics(AKB86, mass_matrix="walker_orin_3"),
    "lagrange_euler": LagrangeEulerDynamics(AKB86),
}
MODEL = BACKENDS["pinocchio"]


def _entries() -> list[Entry]:
    out: list[Entry] = []

    def add(name: str, call: Callable[[Any], Any], *names: str) -> None:
        out.append(Entry(name, call, names))

    # dynamics: every method of every backend, each argument in turn
    for b, d in BACKENDS.items():
        add(f"{b}.inverse_dynamics(q)", lambda x, d=d: d.inverse_dynamics(x, Z, Z), "q")
        add(
            f"{b}.inverse_dynamics(qd)",
            lambda x, d=d: d.inverse_dynamics(Q, x, Z),
            "qd",
            "inverse_dynamics",
        )
        add(
            f"{b}.inverse_dynamics(qdd)",
            lambda x, d=d: d.inverse_dynamics(Q, QD, x),
            "qdd",
            "inverse_dynamics",
        )
        add(f"{b}.mass_matrix(q)", lambda x, d=d: d.mass_matrix(x), "q")
        add(f"{b}.bias_torques(qd)", lambda x, d=d: d.bias_torques(Q, x), "qd", "bias_torques")
        add(f"{b}.gravity(q)", lambda x, d=d: d.gravity(x), "q")
        add(f"{b}.friction(qd)", lambda x, d=d: d.friction(x), "qd", "friction")
        add(
            f"{b}.forward_dynamics(qd)",
            lambda x, d=d: d.forward_dynamics(Q, x, Z),
            "qd",
            "forward_dynamics",
        )
        add(
            f"{b}.forward_dynamics(tau)",
            lambda x, d=d: d.forward_dynamics(Q, QD, x),
            "tau",
            "forward_dynamics",
        )
        add(
            f"{b}.inverse_dynamics_batch(qd)",
            lambda x, d=d: d.inverse_dynamics_batch(ZZ, x, ZZ),
            "qd",
            "inverse_dynamics_batch",
        )
        add(f"{b}.mass_matrix_batch(q)", lambda x, d=d: d.mass_matrix_batch(x), "q")
        add(
            f"{b}.bias_torques_batch(qd)",
            lambda x, d=d: d.bias_torques_batch(ZZ, x),
            "qd",
            "bias_torques_batch",
        )
        add(f"{b}.gravity_batch(q)", lambda x, d=d: d.gravity_batch(x), "q")
        add(
            f"{b}.forward_dynamics_batch(tau)",
            lambda x, d=d: d.forward_dynamics_batch(ZZ, ZZ, x),
            "tau",
            "forward_dynamics_batch",
        )
        add(
            f"kinetic_energy({b}, qd)",
            lambda x, d=d: kinetic_energy(d, Q, x),
            "qd",
            "kinetic_energy",
        )
        if hasattr(d, "regressor"):
            add(f"{b}.regressor(qd)", lambda x, d=d: d.regressor(Q, x, Z), "qd", "regressor")
            add(
                f"{b}.regressor_columns(names)",
                lambda x, d=d: d.regressor_columns(Q, QD, Z, x),
                "names",
            )
            add(f"{b}.with_parameters(theta)", lambda x, d=d: d.with_parameters(x), "theta")
    add(
        "pinocchio.inverse_dynamics(f_ext)",
        lambda x: MODEL.inverse_dynamics(Q, QD, Z, f_ext=x),
        "f_ext",
        "inverse_dynamics",
    )
    add(
        "newton_euler.inverse_dynamics(f_ext)",
        lambda x: BACKENDS["newton_euler"].inverse_dynamics(Q, QD, Z, f_ext=x),
        "f_ext",
        "inverse_dynamics",
    )
    add(
        "pinocchio.coriolis_matrix(qd)",
        lambda x: MODEL.coriolis_matrix(Q, x),
        "qd",
        "coriolis_matrix",
    )
    add("explicit.matrices(q)", lambda x: BACKENDS["explicit"].matrices(x), "q")
    add("explicit.matrices_batch(q)", lambda x: BACKENDS["explicit"].matrices_batch(x), "q")
    add("coupling_coefficients(m)", coupling_coefficients, "m")
    add("validate(params)", lambda x: validate(x, samples=1, backends=[]), "params")
    add("validate(samples)", lambda x: validate(samples=x, backends=[]), "samples")
    add("validate(seed)", lambda x: validate(samples=1, seed=x, backends=[]), "seed")
    add("validate(backends)", lambda x: validate(samples=1, backends=x), "backends")

    # backend constructors
    add("PinocchioDynamics(source)", PinocchioDynamics, "source")
    add(
        "PinocchioDynamics(inertia_bias)",
        lambda x: PinocchioDynamics(AKB86, inertia_bias=x),
        "inertia_bias",
    )
    add("PinocchioDynamics.from_urdf(path)", PinocchioDynamics.from_urdf, "path")
    add("ExplicitDynamics(constants)", ExplicitDynamics, "constants")
    add(
        "ExplicitDynamics(viscous)",
        lambda x: ExplicitDynamics(ExplicitConstants.from_parameters(AKB86), viscous=x),
        "viscous",
    )
    add(
        "ExplicitDynamics(compiled)",
        lambda x: ExplicitDynamics(ExplicitConstants.from_parameters(AKB86), compiled=x),
        "compiled",
    )
    add("ExplicitDynamics.from_parameters(params)", ExplicitDynamics.from_parameters, "params")
    add("ExplicitConstants(values)", ExplicitConstants, "ExplicitConstants.values", "values")
    add("ExplicitConstants.from_vector(vector)", ExplicitConstants.from_vector, "vector")
    add(
        "ExplicitConstants.scaled(inertia_bias)",
        lambda x: ExplicitConstants.from_parameters(AKB86).scaled(x),
        "inertia_bias",
    )
    add(
        "ExplicitConstants.replace(Im1)",
        lambda x: ExplicitConstants.from_parameters(AKB86).replace(Im1=x),
        "Im1",
    )
    add("NewtonEulerDynamics(params)", NewtonEulerDynamics, "params")
    add(
        "NewtonEulerDynamics(mass_matrix)",
        lambda x: NewtonEulerDynamics(AKB86, mass_matrix=x),
        "mass_matrix",
    )
    add("LagrangeEulerDynamics(params)", LagrangeEulerDynamics, "params")
    add("make_backend(name)", make_backend, "backend", "name")
    add("make_backend(params)", lambda x: make_backend("explicit", x), "params")

    # parameters
    add("with_payload(mass)", AKB86.with_payload, "mass")
    add("with_payload(com)", lambda x: AKB86.with_payload(1.0, com=x), "com")
    add("with_payload(inertia)", lambda x: AKB86.with_payload(1.0, inertia=x), "inertia")
    add("with_friction(viscous)", lambda x: AKB86.with_friction(x, Z), "viscous")
    add("with_friction(coulomb)", lambda x: AKB86.with_friction(Z, x), "coulomb")
    add("with_thesis_friction(fraction)", AKB86.with_thesis_friction, "fraction")
    add("physical(first_link_mass)", AKB86.physical, "first_link_mass")
    add("with_links(links)", lambda x: AKB86.with_links(x, "s"), "links", "ArmParameters.links")
    add("with_links(suffix)", lambda x: AKB86.with_links(AKB86.links, x), "suffix")
    add(
        "ArmParameters(gravity)",
        lambda x: ArmParameters("a", AKB86.links, gravity=x),
        "ArmParameters.gravity",
    )
    add("ArmParameters(name)", lambda x: ArmParameters(x, AKB86.links), "ArmParameters.name")
    for field in (
        "alpha",
        "a",
        "d",
        "mass",
        "com",
        "inertia",
        "motor_inertia",
        "viscous",
        "coulomb",
        "theta",
        "q_min",
        "q_max",
        "waiver",
    ):
        add(
            f"Link({field})",
            lambda x, f=field: dataclasses.replace(LINK, **{f: x}),
            f"Link.{field}",
        )

    # paths
    add("Quintic.between(qi)", lambda x: Quintic.between(x, Z, 1.0), "qi", "qf")  # a scalar qi
    # is one joint: then qf's shape is wrong
    add("Quintic.between(qf)", lambda x: Quintic.between(Z, x, 1.0), "qf")
    add("Quintic.between(duration)", lambda x: Quintic.between(Z, QD, x), "duration")
    add("Quintic.between(vi)", lambda x: Quintic.between(Z, QD, 1.0, vi=x), "vi")
    add("Quintic.between(af)", lambda x: Quintic.between(Z, QD, 1.0, af=x), "af")
    add("LSPB.between(qf)", lambda x: LSPB.between(Z, x, 1.0, 10.0), "qf", "acc", "duration")
    add("LSPB.between(duration)", lambda x: LSPB.between(Z, QD, x, 10.0), "duration", "acc")
    add("LSPB.between(acc)", lambda x: LSPB.between(Z, QD, 1.0, x), "acc")
    add("ViaPath.through(points)", lambda x: ViaPath.through(x, [0.0, 0.5, 1.0]), "points", "times")
    add("ViaPath.through(times)", lambda x: ViaPath.through([Z, QD, Z], x), "times")
    add("thesis_path(duration)", thesis_path, "duration")
    add("thesis_path(start)", lambda x: thesis_path(start=x), "start", "duration")
    add("sample(dt)", lambda x: sample(PATH, x), "dt")
    add("path.evaluate(t)", PATH.evaluate, "t")
    add("line_poses(s)", lambda x: line_poses(T0, T0, x), "s")
    add("line_poses(goal)", lambda x: line_poses(T0, x, [0.5]), "goal")
    add("straight_line(duration)", lambda x: straight_line(Q, T0, x, 1e-3), "duration")
    add("straight_line(tolerance)", lambda x: straight_line(Q, T0, 1.0, x), "tolerance")
    add(
        "straight_line(max_points)",
        lambda x: straight_line(Q, T0, 1.0, 1e-3, max_points=x),
        "max_points",
    )
    add("straight_line(goal)", lambda x: straight_line(Q, x, 1.0, 1e-3), "goal")

    # kinematics
    add("link_transforms(q)", link_transforms, "q")
    add("link_transforms(params)", lambda x: link_transforms(Q, x), "params")
    add("tool_pose(q)", tool_pose, "q")
    add("tool_pose(tool)", lambda x: tool_pose(Q, tool=x), "tool")
    add("potential_energy(q)", potential_energy, "q")
    add("inverse_kinematics(t)", inverse_kinematics, "t")
    add("inverse_kinematics(params)", lambda x: inverse_kinematics(T0, x), "params")
    add("inverse_kinematics(tool)", lambda x: inverse_kinematics(T0, tool=x), "tool")
    add(
        "inverse_kinematics_euler(position)",
        lambda x: inverse_kinematics_euler(x, 0.0, 0.0, 0.0),
        "position",
        "t",
    )
    add(
        "inverse_kinematics_euler(beta)",
        lambda x: inverse_kinematics_euler([0.5, 0.1, 0.2], 0.0, x, 0.0),
        "beta",
    )
    add("IKSolutions.closest(q_ref)", lambda x: inverse_kinematics(T0).closest(x), "q_ref")
    out.append(Entry("IKSolutions[label]", lambda x: IK[x], ("label",), (KeyError,)))
    add("IKSolutions.within_limits(params)", lambda x: IK.within_limits(x), "params")
    add("jacobian(q)", jacobian, "q")
    add("jacobian(params)", lambda x: jacobian(Q, x), "params")
    add("potential_energy(params)", lambda x: potential_energy(Q, x), "params")
    add("singularities(params)", lambda x: singularities(Q, x), "params")
    add("jacobian(point)", lambda x: jacobian(Q, point=x), "point")
    add("jacobian_dot(qd)", lambda x: jacobian_dot(Q, x), "qd")
    add("manipulability(q)", manipulability, "q")
    add("singularities(q)", singularities, "q")
    add("singularities(tolerance)", lambda x: singularities(Q, AKB86, x), "tolerance")
    add("pose(position)", pose, "position")
    add("pose(alpha)", lambda x: pose(Z[:3], x), "alpha")
    add("euler_zyx_to_matrix(gamma)", lambda x: euler_zyx_to_matrix(0.0, 0.0, x), "gamma")
    add("matrix_to_euler_zyx(r)", matrix_to_euler_zyx, "r")

    # control
    gains = Gains.thesis()
    add("Gains(kp)", lambda x: Gains(x, 20.0), "kp")
    add("Gains(kv)", lambda x: Gains(100.0, x), "kv")
    add("Gains(ki)", lambda x: Gains(100.0, 20.0, x), "ki")
    add("Gains(n)", lambda x: Gains(100.0, 20.0, n=x), "n")
    add("Gains.thesis(n)", Gains.thesis, "n")
    im = ("Im1", "Im2", "Im3")
    one3 = np.ones(3)
    add("Adaptation(parameters)", lambda x: Adaptation(x, one3, one3, one3), "parameters")
    add("Adaptation(gamma)", lambda x: Adaptation(im, x, one3, one3), "gamma")
    add("Adaptation(lower)", lambda x: Adaptation(im, one3, x, one3), "lower")
    add("Adaptation(psi)", lambda x: Adaptation(im, one3, one3, one3, psi=x), "psi")
    add(
        "Adaptation(acceleration)",
        lambda x: Adaptation(im, one3, one3, one3, acceleration=x),
        "acceleration",
    )
    for name, factory in sorted(CONTROLLERS.items()):
        add(f"{name}(model)", lambda x, f=factory: f(x, gains), "model")
        add(f"{name}(gains)", lambda x, f=factory: f(MODEL, x), "gains")
    add("make_controller(name)", lambda x: make_controller(x, MODEL), "controller")
    add("make_controller(model)", lambda x: make_controller("pd", x), "model")

    # simulation
    add("Sensing(encoder_resolution)", Sensing, "Sensing.encoder_resolution")
    add("Sensing(velocity)", lambda x: Sensing(velocity=x), "Sensing.velocity")
    for field in ("dt", "integrator", "duration", "torque_limit", "sensing", "divergence"):
        add(
            f"SimulationSettings({field})",
            lambda x, f=field: SimulationSettings(**{f: x}),
            f"SimulationSettings.{field}",
        )
    ctrl = make_controller("computed-torque", MODEL)
    add("simulate(plant)", lambda x: simulate(x, ctrl, PATH, SHORT), "plant")
    add("simulate(controller)", lambda x: simulate(MODEL, x, PATH, SHORT), "controller")
    add("simulate(path)", lambda x: simulate(MODEL, ctrl, x, SHORT), "path")
    add("simulate(settings)", lambda x: simulate(MODEL, ctrl, PATH, x), "settings")
    add("simulate(q0)", lambda x: simulate(MODEL, ctrl, PATH, SHORT, q0=x), "q0")
    add("simulate(qd0)", lambda x: simulate(MODEL, ctrl, PATH, SHORT, qd0=x), "qd0")
    add("simulate(progress)", lambda x: simulate(MODEL, ctrl, PATH, SHORT, progress=x), "progress")
    add("run_trials(trials)", lambda x: run_trials(x, MODEL, ctrl, PATH, SHORT), "trials")
    return out


ENTRIES = _entries()
ENTRY = {e.name: e for e in ENTRIES}
assert len(ENTRY) == len(ENTRIES), "entry names must be unique"


# ---- the tests -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(ENTRY))
def test_every_hostile_kind_is_refused_by_name_or_gives_a_finite_result(name: str) -> None:
    entry = ENTRY[name]
    failures = []
    for kind, value in HOSTILE.items():
        try:
            check(entry, value)
        except AssertionError as exc:
            failures.append(f"[{kind}] {exc}")
        except Exception as exc:  # the point: any other exception fails
            failures.append(f"[{kind}] {entry.name}({value!r}) raised {type(exc).__name__}: {exc}")
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("name", sorted(ENTRY))
@settings(max_examples=4, deadline=None, suppress_health_check=list(HealthCheck))
@given(value=hostile())
def test_generated_hostile_values_are_refused_by_name_or_give_a_finite_result(
    name: str, value: Any
) -> None:
    check(ENTRY[name], value)


def test_the_walk_covers_the_entry_points_and_both_outcomes() -> None:
    # every part of the library the walk is for, and the oracle can fail both ways
    prefixes = (
        "pinocchio.",
        "explicit.",
        "newton_euler.",
        "lagrange_euler.",
        "with_payload",
        "Link(",
        "Quintic",
        "LSPB",
        "ViaPath",
        "jacobian",
        "inverse_kinematics",
        "Gains",
        "Adaptation",
        "SimulationSettings",
        "Sensing",
        "simulate",
    )
    for p in prefixes:
        assert any(n.startswith(p) for n in ENTRY), p
    assert {f"{c}(model)" for c in CONTROLLERS} <= set(ENTRY)
    assert len(ENTRIES) >= 200
    # a valid value is accepted, and the oracle refuses a NaN result and an unnamed error
    assert check(ENTRY["pinocchio.gravity(q)"], Q) == "accepted"
    with pytest.raises(AssertionError, match="non-finite result"):
        check(Entry("nan", lambda x: np.array([math.nan]), ("x",)), 0.0)
    with pytest.raises(AssertionError, match="does not name"):
        check(Entry("unnamed", lambda x: float("abc"), ("x",)), 0.0)
    with pytest.raises(AttributeError):
        check(Entry("attr", lambda x: x.shape, ("x",)), None)


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("pinocchio.inverse_dynamics(qd)", np.full(6, 1e200), "^inverse_dynamics is not finite"),
        ("explicit.bias_torques(qd)", np.full(6, 1e200), "^bias_torques is not finite"),
        ("with_payload(mass)", 1e308, "^mass must be <= MAX_PAYLOAD"),
        ("Quintic.between(duration)", 1e-300, "^duration 1e-300 s is too short"),
        ("ExplicitDynamics(constants)", "abc", "^constants must be a real array"),
        ("simulate(path)", None, "^path must be a Path"),
        ("SimulationSettings(duration)", 1e-9, "^SimulationSettings.dt"),
    ],
)
def test_extreme_and_wrong_typed_values_are_refused_with_their_reason(
    name: str, value: Any, match: str
) -> None:
    with pytest.raises((TypeError, ValueError), match=match):
        ENTRY[name].call(value)
