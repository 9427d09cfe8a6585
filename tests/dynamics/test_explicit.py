"""The explicit model against Pinocchio, its structure, batches and regressor."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from puma_pin import AKB86, ArmParameters, PinocchioDynamics
from puma_pin.dynamics.explicit import (
    NAMES,
    PAIRS,
    QUOTED_AKB86,
    ExplicitConstants,
    ExplicitDynamics,
)
from strategies import accelerations, angles, payload_masses, velocities

TOL = 1e-9  # N m and kg m^2: both models are the same rigid body, so only round-off differs
EXPLICIT = ExplicitDynamics.from_parameters(AKB86)
PIN = PinocchioDynamics()


@given(q=angles, qd=velocities, qdd=accelerations, m=payload_masses)
def test_agrees_with_pinocchio(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float) -> None:
    params = AKB86.with_payload(m)
    ex, pn = ExplicitDynamics.from_parameters(params), PinocchioDynamics(params)
    np.testing.assert_allclose(
        ex.inverse_dynamics(q, qd, qdd), pn.inverse_dynamics(q, qd, qdd), atol=TOL, rtol=0
    )
    np.testing.assert_allclose(ex.mass_matrix(q), pn.mass_matrix(q), atol=TOL, rtol=0)
    np.testing.assert_allclose(ex.gravity(q), pn.gravity(q), atol=TOL, rtol=0)
    np.testing.assert_allclose(ex.bias_torques(q, qd), pn.bias_torques(q, qd), atol=TOL, rtol=0)
    tau = pn.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(
        ex.forward_dynamics(q, qd, tau), pn.forward_dynamics(q, qd, tau), atol=TOL, rtol=0
    )


@given(q=angles, qd=velocities)
def test_friction_matches_pinocchio(q: np.ndarray, qd: np.ndarray) -> None:
    params = AKB86.with_thesis_friction()
    ex, pn = ExplicitDynamics.from_parameters(params), PinocchioDynamics(params)
    np.testing.assert_allclose(ex.bias_torques(q, qd), pn.bias_torques(q, qd), atol=TOL, rtol=0)


@given(q=angles)
def test_coriolis_centrifugal_split_matches_pinocchio(q: np.ndarray) -> None:
    # C [qd^2] alone: a single joint moving; B [qd qd] then from two joints moving.
    _, b, c, g = EXPLICIT.matrices(q)
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        np.testing.assert_allclose(c[:, j], PIN.bias_torques(q, e) - g, atol=TOL, rtol=0)
    for p, (j, k) in enumerate(PAIRS):
        e = np.zeros(6)
        e[[j, k]] = 1.0
        expected = PIN.bias_torques(q, e) - g - c[:, j] - c[:, k]
        np.testing.assert_allclose(b[:, p], expected, atol=TOL, rtol=0)


@given(q=angles, shift=st.floats(-3.0, 3.0), joint=st.integers(0, 5))
def test_a_ij_depends_only_on_later_joints(q: np.ndarray, shift: float, joint: int) -> None:
    # a_ij depends only on q_k with k > min(i, j) (AKB86; 0-based here), never on q1 or q6.
    a = EXPLICIT.mass_matrix(q)
    q2 = q.copy()
    q2[joint] += shift
    a2 = EXPLICIT.mass_matrix(q2)
    for i in range(6):
        for j in range(6):
            if joint <= min(i, j) or joint in (0, 5):
                assert a2[i, j] == pytest.approx(a[i, j], abs=1e-14)


def test_motor_inertias_only_on_the_diagonal() -> None:
    q = np.array([0.3, -0.7, 1.1, 0.4, -0.9, 0.2])
    c = ExplicitConstants.from_parameters(AKB86)
    bumped = ExplicitDynamics(c.replace(**{f"Im{i}": c[f"Im{i}"] + i for i in range(1, 7)}))
    np.testing.assert_allclose(
        bumped.mass_matrix(q) - EXPLICIT.mass_matrix(q), np.diag(np.arange(1.0, 7.0)), atol=1e-15
    )


@given(q=angles)
def test_listed_b_symmetries(q: np.ndarray) -> None:
    _, b, _, _ = EXPLICIT.matrices(q)
    col = {pair: p for p, pair in enumerate(PAIRS)}
    for i in range(6):
        for k in (
            3,
            4,
            5,
        ):  # b_i,2k = b_i,3k for k >= 4 (joints 2, 3 parallel), 0-based (1, k) (2, k)
            assert b[i, col[(1, k)]] == pytest.approx(b[i, col[(2, k)]], abs=1e-14)
    np.testing.assert_allclose(b[3, col[(0, 1)]], -b[1, col[(0, 3)]], atol=1e-14)  # b4,12 = -b2,14
    np.testing.assert_allclose(b[5, col[(0, 1)]], -b[1, col[(0, 5)]], atol=1e-14)  # b6,12 = -b2,16


@given(st.lists(st.tuples(angles, velocities, accelerations), min_size=1, max_size=8))
def test_batch_equals_loop(states: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> None:
    q, qd, qdd = (np.array(x) for x in zip(*states, strict=True))
    dyn = ExplicitDynamics.from_parameters(AKB86.with_thesis_friction())
    loop = np.array([dyn.inverse_dynamics(*s) for s in states])
    # the same operations in the same order: equal bit for bit
    np.testing.assert_array_equal(dyn.inverse_dynamics_batch(q, qd, qdd), loop)
    np.testing.assert_array_equal(dyn.mass_matrix_batch(q), [dyn.mass_matrix(x) for x in q])
    np.testing.assert_array_equal(dyn.gravity_batch(q), [dyn.gravity(x) for x in q])
    np.testing.assert_allclose(dyn.forward_dynamics_batch(q, qd, loop), qdd, atol=1e-9, rtol=0)
    for name, many in zip(("A", "B", "C", "g"), dyn.matrices_batch(q), strict=True):
        one = np.array([dyn.matrices(x)[("A", "B", "C", "g").index(name)] for x in q])
        np.testing.assert_array_equal(many, one, err_msg=name)


@given(q=angles, qd=velocities, qdd=accelerations, m=payload_masses)
def test_regressor_identity(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float) -> None:
    dyn = ExplicitDynamics.from_parameters(AKB86.with_payload(m))
    y = dyn.regressor(q, qd, qdd)
    assert y.shape == (6, len(NAMES) + 12)
    np.testing.assert_allclose(
        y @ dyn.parameters(), dyn.inverse_dynamics(q, qd, qdd), atol=1e-10, rtol=0
    )


def test_regressor_column_of_im1_is_qdd1() -> None:
    q, qd, qdd = np.full(6, 0.2), np.full(6, -0.5), np.arange(6.0)
    y = EXPLICIT.regressor(q, qd, qdd)
    np.testing.assert_allclose(
        y[:, NAMES.index("Im1")], [0.0, 0, 0, 0, 0, 0] + np.eye(6)[0] * qdd[0]
    )


def test_scaled_zero_is_identity_and_scaling_is_selective() -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    assert c.scaled(0.0) == c
    s = c.scaled(0.1)
    for name in NAMES:
        factor = 1.0 if name.startswith("g") else 1.1
        assert s[name] == pytest.approx(factor * c[name], rel=1e-15)
    with pytest.raises(ValueError, match="inertia_bias"):
        c.scaled(-1.5)


def test_constants_against_quoted_akb86() -> None:
    # Every derived constant lies within the quoted uncertainty, except I1 and I3: the
    # documented, unresolved disagreement (explicit_model.md section 2).
    c = ExplicitConstants.from_parameters(AKB86)
    outside = {n for n in NAMES if abs(c[n] - QUOTED_AKB86[n][0]) > QUOTED_AKB86[n][1]}
    assert outside == {"I1", "I3"}


def test_i19_is_absent_with_an_explanation() -> None:
    with pytest.raises(KeyError, match="I19"):
        ExplicitConstants.from_parameters(AKB86)["I19"]


def test_rejects_params_outside_the_closed_form() -> None:
    off_axis = AKB86.with_payload(1.0, com=(0.05, 0.0, 0.1))
    with pytest.raises(ValueError, match=r"explicit model.s assumption"):
        ExplicitConstants.from_parameters(off_axis)
    with pytest.raises(ValueError, match="values"):
        ExplicitConstants((1.0, 2.0))


def test_bad_batch_input_names_argument() -> None:
    with pytest.raises(ValueError, match="qd must have shape"):
        EXPLICIT.inverse_dynamics_batch(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="q must have shape"):
        EXPLICIT.mass_matrix_batch(np.zeros(6))


def _distinct_puma() -> ArmParameters:
    """The PUMA structure with every free quantity changed and all of them distinct: lengths,
    masses (m1 > 0), every admissible centre-of-mass coordinate, principal moments different on
    every axis (AKB86 has Ixx4 = Iyy4 and Ixx5 = Iyy5, so a swap of the two passes on it), and
    gravity 9.7. Only Ixx6 = Iyy6 and the zero coordinates remain, as the closed form needs."""
    new = {
        0: {"mass": 2.1, "com": (0.0, 0.0, 0.05), "inertia": (0.21, 0.17, 0.33, 0, 0, 0)},
        1: {"d": 0.25, "mass": 16.0, "com": (0.07, 0.009, -0.02),
            "inertia": (0.14, 0.51, 0.55, 0, 0, 0)},
        2: {"a": 0.44, "d": -0.09, "mass": 5.1, "com": (0.0, -0.068, 0.017),
            "inertia": (0.061, 0.027, 0.08, 0, 0, 0), "waiver": ""},
        3: {"a": -0.022, "d": 0.42, "mass": 0.9, "com": (0.0, 0.0, -0.021),
            "inertia": (1.9e-3, 1.5e-3, 1.2e-3, 0, 0, 0)},
        4: {"mass": 0.37, "inertia": (0.35e-3, 0.28e-3, 0.45e-3, 0, 0, 0)},
        5: {"mass": 0.11, "com": (0.0, 0.0, 0.035),
            "inertia": (0.16e-3, 0.16e-3, 0.05e-3, 0, 0, 0)},
    }  # fmt: skip
    links = [replace(k, **new[i]) for i, k in enumerate(AKB86.links)]
    return replace(AKB86.with_links(links, "distinct"), gravity=9.7)


DISTINCT = _distinct_puma()


@given(q=angles, qd=velocities, qdd=accelerations)
@example(q=np.zeros(6), qd=np.zeros(6), qdd=np.zeros(6))
def test_distinct_puma_agrees_with_pinocchio(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    ex, pn = ExplicitDynamics.from_parameters(DISTINCT), PinocchioDynamics(DISTINCT)
    np.testing.assert_allclose(
        ex.inverse_dynamics(q, qd, qdd), pn.inverse_dynamics(q, qd, qdd), atol=TOL, rtol=0
    )
    np.testing.assert_allclose(ex.mass_matrix(q), pn.mass_matrix(q), atol=TOL, rtol=0)
    np.testing.assert_allclose(ex.gravity(q), pn.gravity(q), atol=TOL, rtol=0)
    tau = pn.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(ex.forward_dynamics(q, qd, tau), qdd, atol=TOL, rtol=0)


def _changed(link: int, **fields: object) -> ArmParameters:
    links = list(AKB86.links)
    links[link] = replace(links[link], **fields)  # type: ignore[arg-type]
    return AKB86.with_links(links, "changed")


def _with_product(link: int, slot: int) -> ArmParameters:
    inertia = list(AKB86.links[link].inertia)
    inertia[slot] = 1e-5  # small enough to keep the inertia positive definite
    return _changed(link, inertia=tuple(inertia), waiver="link 1 is a flat disc at the limit")


@pytest.mark.parametrize("link", range(6))
@pytest.mark.parametrize("slot", [3, 4, 5])
def test_each_product_of_inertia_refused(link: int, slot: int) -> None:
    with pytest.raises(ValueError, match=rf"assumption: link {link} has no products of inertia"):
        ExplicitConstants.from_parameters(_with_product(link, slot))


@pytest.mark.parametrize(
    ("link", "com", "what"),
    [
        (0, (0.01, 0.0, 0.0), "r1 on axis 1"),
        (0, (0.0, 0.01, 0.0), "r1 on axis 1"),
        (2, (0.01, -0.07, 0.014), "rx3 = 0"),
        (3, (0.01, 0.0, -0.019), "r4 on axis 4"),
        (3, (0.0, 0.01, -0.019), "r4 on axis 4"),
        (4, (0.01, 0.0, 0.0), "r5 = 0"),
        (4, (0.0, 0.01, 0.0), "r5 = 0"),
        (4, (0.0, 0.0, 0.01), "r5 = 0"),
        (5, (0.01, 0.0, 0.032), "r6 on axis 6"),
        (5, (0.0, 0.01, 0.032), "r6 on axis 6"),
    ],
)
def test_each_centre_of_mass_assumption_refused(
    link: int, com: tuple[float, float, float], what: str
) -> None:
    mass = {"mass": 1.0} if link == 0 else {}  # r1 matters only when m1 > 0
    with pytest.raises(ValueError, match=rf"assumption: {what}$"):
        ExplicitConstants.from_parameters(_changed(link, com=com, **mass))


def test_assumptions_at_their_boundaries() -> None:
    # m1 = 0: link 1's centre of mass does not enter the model and may be anywhere
    ExplicitConstants.from_parameters(_changed(0, com=(0.05, 0.02, 0.0)))
    # link 1 on its axis with mass, r3 / r4 / r6 along their free coordinates: accepted
    ExplicitConstants.from_parameters(_changed(0, mass=1.0, com=(0.0, 0.0, 0.3)))
    ExplicitConstants.from_parameters(_changed(2, com=(0.0, 0.1, -0.2)))
    with pytest.raises(ValueError, match="assumption: Ixx6 = Iyy6"):
        ExplicitConstants.from_parameters(
            _changed(5, inertia=(0.15e-3, 0.1501e-3, 0.04e-3, 0, 0, 0))
        )
    with pytest.raises(ValueError, match="twist"):  # the kinematic structure comes first
        ExplicitConstants.from_parameters(_changed(3, alpha=0.0))


def test_constants_api() -> None:
    c = ExplicitConstants.from_parameters(AKB86)
    assert ExplicitConstants.from_vector(c.vector) == c
    assert c.as_dict()["I6"] == c["I6"] and list(c.as_dict()) == list(NAMES)
    assert c.replace(Im1=1.254)["Im1"] == 1.254 and c.replace(Im1=1.254)["I1"] == c["I1"]
    with pytest.raises(KeyError, match="no constant named 'I24'"):
        c.replace(I24=1.0)
    with pytest.raises(KeyError, match=r"^\"no constant named 'x'\"$"):  # no I19 hint here
        c["x"]
    with pytest.raises(ValueError, match="vector must have shape"):
        ExplicitConstants.from_vector(np.zeros(32))
    with pytest.raises(ValueError, match="values must be finite"):
        ExplicitConstants((*c.values[:-1], math.inf))
    for bad in (math.nan, math.inf, -1.0):
        with pytest.raises(ValueError, match=r"^inertia_bias must be (finite|> -1)"):
            c.scaled(bad)
    assert c.scaled(-0.999)["Im2"] == pytest.approx(0.001 * c["Im2"])
    with pytest.raises(TypeError, match=r"^inertia_bias must be a real number, got 'x'"):
        c.scaled("x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^inertia_bias 1e\+308 overflows the inertial constants"):
        c.scaled(1e308)
    with pytest.raises(TypeError, match=r"^Im1 must be a real number, got 'abc'"):
        c.replace(Im1="abc")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^ExplicitConstants.values must be a real array"):
        ExplicitConstants(("a",) * 33)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^constants must be a real array of shape"):
        ExplicitDynamics("abc")
    with pytest.raises(TypeError, match=r"^constants must be a real array of shape"):
        ExplicitDynamics([1j] * 33)


def test_constants_of_absurd_parameters_are_refused_by_name() -> None:
    from dataclasses import replace

    for com in ((0.0, 0.0, 1e200), (0.0, 0.0, 1e155)):  # OverflowError in **, inf in products
        heavy = replace(AKB86.links[5], mass=1e300, com=com)
        params = AKB86.with_links((*AKB86.links[:5], heavy), "absurd")
        with pytest.raises(ValueError, match=r"^params: the explicit model's constants of"):
            ExplicitConstants.from_parameters(params)


def test_backend_parameters_and_with_parameters() -> None:
    dyn = ExplicitDynamics.from_parameters(AKB86.with_friction([0.1] * 6, [0.2] * 6))
    theta = dyn.parameters()
    np.testing.assert_array_equal(theta[:33], ExplicitConstants.from_parameters(AKB86).vector)
    np.testing.assert_array_equal(theta[33:39], [0.1] * 6)
    np.testing.assert_array_equal(theta[39:], [0.2] * 6)
    theta[NAMES.index("Im3")] = 2.0
    other = dyn.with_parameters(theta)
    assert other.constants is not None and other.constants["Im3"] == 2.0
    np.testing.assert_array_equal(other.unchecked.viscous, [0.1] * 6)
    np.testing.assert_array_equal(other.unchecked.coulomb, [0.2] * 6)
    with pytest.raises(ValueError, match="constants must be finite"):
        ExplicitDynamics(np.full((2, 33), np.nan))
    with pytest.raises(ValueError, match=r"constants must have shape \(33,\)"):
        ExplicitDynamics(np.zeros(32))
    with pytest.raises(ValueError, match=r"got \(0, 33\)"):
        ExplicitDynamics(np.zeros((0, 33)))


def test_matrices_names_its_bad_argument() -> None:
    with pytest.raises(ValueError, match=r"^q must have shape \(6,\)"):
        EXPLICIT.matrices(np.zeros(5))
    with pytest.raises(ValueError, match=r"^vector must have shape \(33,\)"):
        ExplicitConstants.from_vector(np.zeros(34))


def test_per_arm_table_is_stored_as_floats() -> None:
    table = np.ones((2, 33), dtype=int)
    dyn = ExplicitDynamics(table)
    assert dyn.constants_table.dtype == np.float64 and dyn.arms == 2
    with pytest.raises(
        ValueError, match=r"coulomb must have shape \(6,\) or \(2, 6\), got \(2, 6, 1\)$"
    ):
        ExplicitDynamics(table, coulomb=np.zeros((2, 6, 1)))


def test_messages_and_stored_values_of_the_constants() -> None:
    with pytest.raises(KeyError, match=r"the model has no I19: see puma_pin\.dynamics\.explicit"):
        ExplicitConstants.from_parameters(AKB86)["I19"]
    ints = ExplicitConstants(tuple(range(33)))  # stored as floats, whatever they were given as
    assert ints.values == tuple(float(i) for i in range(33))
    assert all(type(v) is float for v in ints.values)
    with pytest.raises(ValueError, match=r"^constants must be finite$"):
        ExplicitDynamics(np.full((2, 33), np.nan))
    arms = ExplicitDynamics(np.ones((3, 33)))
    with pytest.raises(ValueError, match=r"use the \*_batch methods with one row per arm$"):
        arms.mass_matrix(np.zeros(6))
