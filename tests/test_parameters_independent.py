"""The parameter module and the DH transform against independent computations.

Every backend reads the same parameter set, so an error in it (a payload composed wrongly, the
friction coefficients swapped) is invisible to comparing backends. These tests check the shared
inputs against worked numbers and against Pinocchio's own inertia algebra, with data in which
every pair of quantities differs; and each structural check of :func:`check_puma_geometry` gets
a case of its own.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from puma_pin import AKB86, ArmParameters, Link
from puma_pin.model.dh import check_puma_geometry, dh_origin, dh_rotation, link_transform
from puma_pin.model.parameters import POSES, inertia_matrix, parallel_axis


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _t(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


# ---- inertia algebra ------------------------------------------------------------------------
def test_inertia_matrix_places_each_product() -> None:
    # six distinct values: any swap of two of them changes the matrix
    m = inertia_matrix((1.0, 2.0, 3.0, 0.4, 0.5, 0.6))
    np.testing.assert_array_equal(m, [[1.0, 0.4, 0.5], [0.4, 2.0, 0.6], [0.5, 0.6, 3.0]])


def test_parallel_axis_worked_example() -> None:
    # by hand: m = 2, r = (1, 2, 3), |r|^2 = 14: 2 (14 E - r r^T)
    want = [[26.0, -4.0, -6.0], [-4.0, 20.0, -12.0], [-6.0, -12.0, 10.0]]
    np.testing.assert_allclose(parallel_axis(2.0, np.array([1.0, 2.0, 3.0])), want, atol=1e-15)
    np.testing.assert_array_equal(parallel_axis(0.0, np.array([1.0, 2.0, 3.0])), np.zeros((3, 3)))


@given(
    m=st.floats(0.01, 10.0),
    c=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
)
@example(m=2.0, c=(1.0, 2.0, 3.0))
def test_parallel_axis_equals_pinocchio(m: float, c: tuple[float, float, float]) -> None:
    # Pinocchio's dynamic parameters hold the inertia about the frame origin: I_c + Steiner term
    ic = inertia_matrix((0.3, 0.4, 0.5, 0.01, -0.02, 0.03))
    pi = pin.Inertia(m, np.array(c), ic).toDynamicParameters()
    xx, xy, yy, xz, yz, zz = pi[4:]
    about_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    np.testing.assert_allclose(ic + parallel_axis(m, np.array(c)), about_origin, atol=1e-12)


LOAD_INERTIA = (0.011, 0.013, 0.017, 0.001, -0.002, 0.003)  # distinct moments and products


@given(
    mass=st.floats(0.0, 5.0),
    com=st.tuples(*[st.floats(-0.2, 0.2)] * 3),
)
@example(mass=2.3, com=(0.05, -0.03, 0.1))
@example(mass=0.0, com=(0.05, -0.03, 0.1))
def test_payload_union_equals_pinocchio_inertia_sum(
    mass: float, com: tuple[float, float, float]
) -> None:
    # The union of link 6 and the load, composed by Pinocchio's spatial-inertia algebra
    # (pin.Inertia + pin.Inertia), not by the library's parallel_axis.
    l6 = AKB86.links[5]
    link = pin.Inertia(l6.mass, l6.com_array, l6.inertia_matrix)
    load = pin.Inertia(mass, np.array(com), inertia_matrix(LOAD_INERTIA))
    union = link + load
    new = AKB86.with_payload(mass, com=com, inertia=LOAD_INERTIA).links[5]
    assert new.mass == pytest.approx(union.mass, abs=1e-14)
    np.testing.assert_allclose(new.com_array, union.lever, atol=1e-12)
    np.testing.assert_allclose(new.inertia_matrix, union.inertia, atol=1e-12)
    assert new.motor_inertia == l6.motor_inertia and new.alpha == l6.alpha and new.d == l6.d


def test_payload_worked_example() -> None:
    # Two point masses on a massless link: 1 kg at x = 0 and 3 kg at x = 0.4 m. By hand: the
    # centre of mass is at x = 0.3 m, and about it Iyy = Izz = 1 * 0.3^2 + 3 * 0.1^2 = 0.12.
    link = Link(alpha=0.0, a=0.0, d=0.0, mass=1.0, com=(0.0, 0.0, 0.0), inertia=(0.0,) * 6)
    arm = ArmParameters("two masses", (link,))
    new = arm.with_payload(3.0, com=(0.4, 0.0, 0.0)).links[0]
    assert new.mass == 4.0
    np.testing.assert_allclose(new.com, (0.3, 0.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(new.inertia, (0.0, 0.12, 0.12, 0.0, 0.0, 0.0), atol=1e-15)


def test_payload_defaults_and_massless_union() -> None:
    # com omitted: at link 6's own centre of mass; inertia omitted: a point mass
    loaded = AKB86.with_payload(1.0).links[5]
    assert loaded.com == AKB86.links[5].com and loaded.inertia == AKB86.links[5].inertia
    assert AKB86.with_payload(1.0).name == "PUMA 560 (AKB86) + 1 kg load"
    # a massless link with no load keeps its centre of mass (no 0 / 0)
    massless = Link(alpha=0.0, a=0.0, d=0.0, mass=0.0, com=(0.1, 0.2, 0.3), inertia=(0.0,) * 6)
    arm = ArmParameters("massless", (massless,))
    assert arm.with_payload(0.0).links[0].com == (0.1, 0.2, 0.3)
    assert arm.with_payload(2.0, com=(0.0, -0.1, 0.0)).links[0].com == (0.0, -0.1, 0.0)


@pytest.mark.parametrize(
    ("mass", "error", "pattern"),
    [
        (math.nan, ValueError, r"^mass must be finite"),
        (math.inf, ValueError, r"^mass must be finite"),
        (-1e-9, ValueError, r"^mass must be >= 0"),
        ("1.0", TypeError, r"^mass must be a real number"),
        (None, TypeError, r"^mass must be a real number"),
    ],
)
def test_payload_mass_refused(mass: object, error: type[Exception], pattern: str) -> None:
    with pytest.raises(error, match=pattern):
        AKB86.with_payload(mass)  # type: ignore[arg-type]


def test_payload_inertia_shape_refused() -> None:
    with pytest.raises(ValueError, match=r"^inertia must have shape \(6,\)"):
        AKB86.with_payload(1.0, inertia=(0.1, 0.1, 0.1))


# ---- friction ---------------------------------------------------------------------------------
VISCOUS = (0.31, 0.47, 0.11, 0.023, 0.017, 0.052)
COULOMB = (0.9, 1.7, 0.6, 0.13, 0.21, 0.08)


def test_friction_columns_keep_their_names_and_joints() -> None:
    # distinct per joint and viscous != Coulomb everywhere: a swap of either kind is visible
    arm = AKB86.with_friction(VISCOUS, COULOMB)
    assert arm.viscous.tolist() == list(VISCOUS)
    assert arm.coulomb.tolist() == list(COULOMB)
    assert [k.viscous for k in arm.links] == list(VISCOUS)
    assert [k.coulomb for k in arm.links] == list(COULOMB)
    assert arm.name == "PUMA 560 (AKB86) + friction"
    assert arm.motor_inertias.tolist() == AKB86.motor_inertias.tolist()
    bare = arm.without_friction()
    assert bare.name == arm.name and not bare.has_friction
    assert bare.viscous.tolist() == bare.coulomb.tolist() == [0.0] * 6


def test_has_friction_with_either_kind_alone() -> None:
    zeros = [0.0] * 6
    only_v = AKB86.with_friction([0, 0, 0, 0, 0, 0.1], zeros)
    only_c = AKB86.with_friction(zeros, [0, 0, 0, 0, 0, 0.1])
    assert only_v.has_friction and only_c.has_friction
    assert not AKB86.with_friction(zeros, zeros).has_friction


def test_thesis_friction_fraction() -> None:
    f = AKB86.with_thesis_friction(0.25)
    np.testing.assert_allclose(f.viscous, 0.25 * AKB86.motor_inertias, rtol=1e-15)
    np.testing.assert_allclose(f.coulomb, 0.25 * AKB86.motor_inertias, rtol=1e-15)


@pytest.mark.parametrize("which", ["viscous", "coulomb"])
def test_friction_refuses_bad_vectors(which: str) -> None:
    good = [0.1] * 6
    for bad, match in (([0.1] * 7, r"shape \(6,\)"), ([0.1] * 5 + [math.nan], "finite")):
        args = {"viscous": good, "coulomb": good, which: bad}
        with pytest.raises(ValueError, match=rf"^{which} must .*{match}"):
            AKB86.with_friction(**args)
    with pytest.raises(TypeError, match=rf"^{which} must be a real array of shape \(6,\)"):
        AKB86.with_friction(**{"viscous": good, "coulomb": good, which: {}})


# ---- columns and validation of the parameter set -----------------------------------------------
def test_columns_and_limits() -> None:
    assert AKB86.masses.tolist() == [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]
    limits = AKB86.q_limits
    assert limits.shape == (6, 2)
    np.testing.assert_allclose(
        np.degrees(limits),
        [[-160, 160], [-225, 45], [-45, 225], [-110, 170], [-100, 100], [-266, 266]],
        atol=1e-12,
    )
    assert AKB86.links[3].com_array.tolist() == [0.0, 0.0, -0.019]
    assert POSES["ready"] == (0.0, -math.pi / 2, math.pi / 2, 0.0, 0.0, 0.0)


def test_arm_parameters_refuses_bad_structure() -> None:
    link = AKB86.links[0]
    with pytest.raises(TypeError, match="must be a tuple of Link"):
        ArmParameters("list", [link])  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="must be a tuple of Link"):
        ArmParameters("not links", (link, "link"))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at least one link"):
        ArmParameters("empty", ())
    for g, words in ((math.nan, "finite"), (math.inf, "finite"), (-9.81, ">= 0")):
        with pytest.raises(ValueError, match=rf"^ArmParameters\.gravity must be {words}"):
            ArmParameters("g", (link,), gravity=g)
    assert ArmParameters("weightless", (link,), gravity=0.0).gravity == 0.0


@pytest.mark.parametrize(
    "field", ["alpha", "a", "d", "theta", "mass", "motor_inertia", "viscous", "coulomb", "q_min",
              "q_max"],
)  # fmt: skip
@pytest.mark.parametrize(
    ("bad", "error", "words"),
    [(math.nan, ValueError, "finite"), (math.inf, ValueError, "finite"),
     ("1.0", TypeError, "a real number"), (True, TypeError, "a real number")],
)  # fmt: skip
def test_every_scalar_field_must_be_finite(
    field: str, bad: object, error: type[Exception], words: str
) -> None:
    with pytest.raises(error, match=rf"^Link\.{field} must be {words}"):
        replace(AKB86.links[3], **{field: bad})


@pytest.mark.parametrize("field", ["mass", "motor_inertia", "viscous", "coulomb"])
def test_non_negative_fields(field: str) -> None:
    with pytest.raises(ValueError, match=rf"^Link\.{field} must be >= 0"):
        replace(AKB86.links[3], **{field: -1e-12})
    assert getattr(replace(AKB86.links[3], **{field: 0.0}), field) == 0.0


def test_joint_limits_must_be_increasing() -> None:
    with pytest.raises(ValueError, match=r"^Link\.q_min must be < Link\.q_max"):
        replace(AKB86.links[3], q_min=0.5, q_max=0.5)
    assert replace(AKB86.links[3], q_min=0.5, q_max=0.5 + 1e-9).q_max > 0.5


def test_com_and_inertia_entries_must_be_finite_numbers() -> None:
    with pytest.raises(ValueError, match=r"^Link\.com must be finite"):
        replace(AKB86.links[3], com=(0.0, math.inf, 0.0))
    with pytest.raises(ValueError, match=r"^Link\.inertia must be finite"):
        replace(AKB86.links[3], inertia=(0.1, 0.1, math.nan, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"^Link\.com must have shape \(3,\), got \(2,\)"):
        replace(AKB86.links[3], com=(0.0, 0.0))


def test_inertia_checks_at_their_boundaries() -> None:
    link = AKB86.links[3]
    # a slightly indefinite inertia is refused even with a waiver; round-off within the
    # tolerance is accepted
    with pytest.raises(ValueError, match="positive semi-definite"):
        replace(link, inertia=(1.0, 1.0, 1.0, 1.0 + 1e-9, 0.0, 0.0), waiver="measured")
    replace(link, inertia=(1.0, 1.0, 2.0, 1.0, 0.0, 0.0))  # a rod: eigenvalues 0, 2, 2
    # the triangle inequality: equality (a flat disc) passes, a violation needs the waiver
    replace(link, inertia=(0.2, 0.3, 0.5, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"^Link\.inertia violates the triangle inequality \(I1"):
        replace(link, inertia=(0.2, 0.3, 0.5 + 1e-9, 0.0, 0.0, 0.0))
    waived = replace(link, inertia=(0.2, 0.3, 0.6, 0.0, 0.0, 0.0), waiver="measured so")
    assert waived.inertia[2] == 0.6


# ---- the modified-DH transform ------------------------------------------------------------------
@given(
    alpha=st.floats(-math.pi, math.pi),
    a=st.floats(-1.0, 1.0),
    theta=st.floats(-math.pi, math.pi),
    d=st.floats(-1.0, 1.0),
)
@example(alpha=0.3, a=0.2, theta=-1.1, d=0.7)
def test_link_transform_is_craigs_product(alpha: float, a: float, theta: float, d: float) -> None:
    # Craig eq. 3.6 composed from elementary transforms: Rx(alpha) Tx(a) Rz(theta) Tz(d)
    want = _rx(alpha) @ _t(a, 0.0, 0.0) @ _rz(theta) @ _t(0.0, 0.0, d)
    np.testing.assert_allclose(link_transform(alpha, a, theta, d), want, atol=1e-14)
    ca, sa = math.cos(alpha), math.sin(alpha)
    r = np.array(dh_rotation(ca, sa, math.cos(theta), math.sin(theta)), dtype=float)
    np.testing.assert_allclose(r, want[:3, :3], atol=1e-14)
    np.testing.assert_allclose(dh_origin(ca, sa, a, d), want[:3, 3], atol=1e-14)


def _arm(**changes: dict[str, float]) -> ArmParameters:
    """AKB86 with the fields of some links changed: ``_arm(l2={"a": 0.1})`` (link index)."""
    links = list(AKB86.links)
    for key, fields in changes.items():
        i = int(key[1:])
        links[i] = replace(links[i], **fields)
    return AKB86.with_links(links, "changed")


@pytest.mark.parametrize("joint", range(6))
def test_geometry_each_twist_and_offset_checked(joint: int) -> None:
    with pytest.raises(ValueError, match=rf"joint {joint} must have twist"):
        check_puma_geometry(_arm(**{f"l{joint}": {"alpha": AKB86.links[joint].alpha + 1e-9}}))
    with pytest.raises(
        ValueError,
        match=rf"^params: joint {joint} must have twist [-+]\d\.\d{{4}} rad and no offset$",
    ):
        check_puma_geometry(_arm(**{f"l{joint}": {"theta": 1e-9}}))
    # within the tolerance of 1e-12 rad the twist is accepted (round-off of pi / 2)
    check_puma_geometry(_arm(**{f"l{joint}": {"alpha": AKB86.links[joint].alpha + 1e-13}}))


_NEEDS_A0 = r"^params: the PUMA closed forms need a0 = d1 = a1 = 0$"
_NEEDS_WRIST = r"^params: the PUMA closed forms need a spherical wrist \(a4 = d5 = a5 = d6 = 0\)$"


@pytest.mark.parametrize(
    ("link", "field", "message"),
    [
        (0, "a", _NEEDS_A0),
        (0, "d", _NEEDS_A0),
        (1, "a", _NEEDS_A0),
        (4, "a", _NEEDS_WRIST),
        (4, "d", _NEEDS_WRIST),
        (5, "a", _NEEDS_WRIST),
        (5, "d", _NEEDS_WRIST),
    ],
)
def test_geometry_each_length_checked(link: int, field: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        check_puma_geometry(_arm(**{f"l{link}": {field: 1e-9}}))


def test_geometry_free_lengths_and_joint_count() -> None:
    # d2, a2, d3, a3, d4 are free (0-based links 1..3 here)
    check_puma_geometry(_arm(l1={"d": 0.3}, l2={"a": 0.5, "d": -0.1}, l3={"a": -0.03, "d": 0.45}))
    with pytest.raises(ValueError, match=r"six joints .* got 5"):
        check_puma_geometry(AKB86.with_links(AKB86.links[:5], "five"))
    with pytest.raises(ValueError, match=r"six joints .* got 7"):
        check_puma_geometry(AKB86.with_links((*AKB86.links, AKB86.links[5]), "seven"))


def test_dh_origin_has_no_negative_zeros() -> None:
    # the origins feed printed tables and the URDF: -0.0 would print as "-0"
    assert repr(dh_origin(1.0, 0.0, 0.0, 0.5)) == "(0.0, 0.0, 0.5)"  # -sa d = -0.0
    assert repr(dh_origin(0.0, 1.0, 0.0, -0.5)) == "(0.0, 0.5, 0.0)"  # ca d = -0.0


def test_link_stores_tuples_of_floats_whatever_it_is_given() -> None:
    # com and inertia as a list and an integer array: stored as tuples of floats, so that the
    # closed form's structural checks (com[:2] == (0.0, 0.0)) and hashing work on them
    link = Link(alpha=0.0, a=0.0, d=0.0, mass=1.0, com=[0, 0, 1],
                inertia=np.array([2, 3, 4, 0, 0, 0]))  # type: ignore[arg-type]  # fmt: skip
    assert link.com == (0.0, 0.0, 1.0) and type(link.com) is tuple
    assert link.inertia == (2.0, 3.0, 4.0, 0.0, 0.0, 0.0) and type(link.inertia) is tuple
    assert all(type(v) is float for v in (*link.com, *link.inertia))
    assert hash(link) == hash(replace(link))
    assert inertia_matrix((1, 2, 3, 0, 0, 0)).dtype == np.float64


def test_structure_messages_in_full() -> None:
    link = AKB86.links[0]
    with pytest.raises(TypeError, match=r"^ArmParameters\.links must be a tuple of Link objects$"):
        ArmParameters("list", [link])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^ArmParameters\.links must hold at least one link$"):
        ArmParameters("empty", ())
    with pytest.raises(ValueError, match=r"Set Link\.waiver to a reason if the measured data "
                       r"really are so\.$"):  # fmt: skip
        replace(AKB86.links[3], inertia=(0.1, 0.1, 1.0, 0.0, 0.0, 0.0))
