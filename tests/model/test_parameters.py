"""Parameter sets: provenance values, validation, payload and friction variants.

The parameter module and the DH transform against independent computations.

Every backend reads the same parameter set, so an error in it (a payload composed wrongly, the
friction coefficients swapped) is invisible to comparing backends. These tests check the shared
inputs against worked numbers and against Pinocchio's own inertia algebra, with data in which
every pair of quantities differs; and each structural check of :func:`check_puma_geometry` gets
a case of its own.

The parameter table read back, and the nearest rigid-body inertia of ``physical()`` against
the inertia built from a known rotation and projected principal moments.

The table is what a user reads (``print(AKB86)``): it is parsed back, cell by cell, and every
number compared with the parameter it names, on an arm whose values all differ, so a swapped
column, a shifted link number or a wrong unit shows. The nearest valid inertia is checked on
inertias whose principal axes are the link axes (the sorted branch) and on rotated ones (the
eigen-solver branch), with a single product of inertia in each slot.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from puma_pin import AKB86, FULL_LOAD, HALF_LOAD, ArmParameters, Link
from puma_pin.model.dh import check_puma_geometry, dh_origin, dh_rotation, link_transform
from puma_pin.model.parameters import POSES, inertia_matrix, parallel_axis


def test_akb86_anchor_values() -> None:
    # Regression anchors: explicit_model.md section 6 (AKB86 via Corke, Izz3 = 0.086).
    assert AKB86.n == 6
    assert AKB86.motor_inertias.tolist() == [1.14, 4.71, 0.827, 0.200, 0.179, 0.193]
    assert AKB86.links[2].inertia[2] == 0.086
    assert AKB86.masses[1:].tolist() == [17.4, 4.8, 0.82, 0.34, 0.09]
    assert not AKB86.has_friction
    assert (HALF_LOAD, FULL_LOAD) == (1.15, 2.3)


def test_link3_waiver_is_needed() -> None:
    # Without the documented waiver the measured link-3 inertia fails the triangle inequality.
    with pytest.raises(ValueError, match="triangle inequality"):
        replace(AKB86.links[2], waiver="")


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"mass": -1.0}, "mass"),
        ({"mass": math.nan}, "mass"),
        ({"com": (0.0, 0.0)}, "com"),
        ({"inertia": (1.0, 1.0, 1.0, 0.0, 0.0)}, "inertia"),
        ({"inertia": (-1.0, 1.0, 1.0, 0.0, 0.0, 0.0)}, "inertia"),
        ({"inertia": (0.1, 0.1, 1.0, 0.0, 0.0, 0.0)}, "triangle"),
        ({"motor_inertia": -0.1}, "motor_inertia"),
        ({"viscous": -0.1}, "viscous"),
        ({"d": math.inf}, "d"),
        ({"q_min": 1.0, "q_max": 0.0}, "q_min"),
    ],
)
def test_bad_link_raises_naming_field(change: dict[str, object], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        replace(AKB86.links[3], **change)  # type: ignore[arg-type]


def test_bad_payload_and_friction_raise() -> None:
    with pytest.raises(ValueError, match="mass"):
        AKB86.with_payload(-1.0)
    with pytest.raises(ValueError, match="com"):
        AKB86.with_payload(1.0, com=(0.0, 0.0))
    with pytest.raises(ValueError, match="viscous"):
        AKB86.with_friction([0.1] * 5, [0.1] * 6)
    with pytest.raises(ValueError, match="viscous"):
        AKB86.with_friction([-0.1] * 6, [0.1] * 6)


def test_absurd_payloads_are_refused_by_name() -> None:
    from puma_pin.model.parameters import MAX_PAYLOAD

    assert AKB86.with_payload(MAX_PAYLOAD).links[5].mass == MAX_PAYLOAD + AKB86.links[5].mass
    for bad in (1e308, 1e9, np.nextafter(MAX_PAYLOAD, math.inf)):
        with pytest.raises(ValueError, match=r"^mass must be <= MAX_PAYLOAD = 1e\+06 kg"):
            AKB86.with_payload(bad)
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match=r"^mass must be finite"):
            AKB86.with_payload(bad)
    with pytest.raises(ValueError, match=r"^com and inertia of the load must be such that"):
        AKB86.with_payload(1.0, com=(1e200, 0.0, 0.0))  # m r^2 overflows
    with pytest.raises(ValueError, match=r"^com must be finite"):
        AKB86.with_payload(1.0, com=(math.inf, 0.0, 0.0))


def test_default_payload_adds_mass_at_link6_com() -> None:
    loaded = AKB86.with_payload(FULL_LOAD)
    l6, new = AKB86.links[5], loaded.links[5]
    assert new.mass == pytest.approx(l6.mass + FULL_LOAD)
    assert new.com == l6.com
    assert new.inertia == pytest.approx(l6.inertia)
    assert loaded.links[:5] == AKB86.links[:5]
    assert AKB86.links[5].mass == 0.09  # the original is untouched


@given(
    st.floats(0.0, 5.0),
    st.tuples(*[st.floats(-0.2, 0.2)] * 3),
    st.tuples(*[st.floats(0.0, 0.01)] * 3),
)
def test_payload_preserves_mass_moments(
    mass: float, com: tuple[float, ...], diag: tuple[float, ...]
) -> None:
    # The union's first and second mass moments about the link origin equal the sum of the parts'.
    ixx, iyy, izz = diag
    ixx, iyy, izz = ixx + iyy, iyy + izz, izz + ixx  # always a valid rigid body
    loaded = AKB86.with_payload(mass, com=com, inertia=(ixx, iyy, izz, 0.0, 0.0, 0.0))
    l6, new = AKB86.links[5], loaded.links[5]
    c_load = np.array(com)
    first = l6.mass * l6.com_array + mass * c_load
    np.testing.assert_allclose(new.mass * new.com_array, first, atol=1e-12)
    second = (
        l6.inertia_matrix
        + parallel_axis(l6.mass, l6.com_array)
        + np.diag([ixx, iyy, izz])
        + parallel_axis(mass, c_load)
    )
    np.testing.assert_allclose(
        new.inertia_matrix + parallel_axis(new.mass, new.com_array), second, atol=1e-12
    )


def test_thesis_friction() -> None:
    f = AKB86.with_thesis_friction()
    np.testing.assert_allclose(f.viscous, 0.1 * AKB86.motor_inertias)
    np.testing.assert_allclose(f.coulomb, 0.1 * AKB86.motor_inertias)
    assert f.has_friction and not f.without_friction().has_friction


def test_link_is_frozen() -> None:
    with pytest.raises(AttributeError):
        AKB86.links[0].mass = 3.0  # type: ignore[misc]
    assert isinstance(AKB86.links[0], Link)


def test_payload_takes_numpy_reals_and_refuses_booleans_and_text() -> None:
    assert AKB86.with_payload(np.float32(2.3)).links[5].mass == pytest.approx(2.39)
    assert AKB86.with_payload(np.int64(1)).links[5].mass == pytest.approx(1.09)
    for bad in (True, "2.3", 1j, None):
        with pytest.raises(TypeError, match="mass must be a real number"):
            AKB86.with_payload(bad)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="com"):
        AKB86.with_payload(1.0, com=("0", "0", "0"))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"Link\.mass"):
        replace(AKB86.links[3], mass=True)
    with pytest.raises(TypeError, match=r"ArmParameters\.links"):
        AKB86.with_links([None], "bad")  # type: ignore[list-item]


def test_str_prints_a_parameter_table_with_units() -> None:
    text = str(AKB86)
    assert "[kg m^2]" in text and "[m]" in text and "[deg]" in text and "[N m s/rad]" in text
    assert "17.4" in text and "0.4318" in text and "link 3:" in text  # the waiver is shown
    assert max(len(line) for line in text.splitlines()) <= 100
    assert repr(AKB86) == "AKB86"  # a named set by its name (tests/test_user_facing.py)


def test_physical_variant_is_a_rigid_body_and_nearest() -> None:
    from puma_pin import AKB86_PHYSICAL

    old, new = AKB86.links[2], AKB86_PHYSICAL.links[2]
    ixx, iyy, izz = new.inertia[:3]
    assert ixx + iyy >= izz and ixx + iyy - izz < 1e-12  # on the boundary, valid in floats
    assert not new.waiver and not any(k.waiver for k in AKB86_PHYSICAL.links)
    step = np.subtract(new.inertia[:3], old.inertia[:3])
    np.testing.assert_allclose(step / step[0], [1.0, 1.0, -1.0])  # orthogonal projection
    assert AKB86_PHYSICAL.links[0].mass > 0.0
    for i in (1, 3, 4, 5):
        assert AKB86_PHYSICAL.links[i] == AKB86.links[i]
    assert AKB86_PHYSICAL.physical().links == AKB86_PHYSICAL.links  # idempotent


@given(st.tuples(*[st.floats(0.0, 0.1)] * 3))
def test_physical_inertia_is_the_nearest_valid_one(moments: tuple[float, float, float]) -> None:
    # No valid diagonal inertia is closer to the published link-3 inertia than the chosen one.
    from puma_pin import AKB86_PHYSICAL

    a, b, c = moments
    candidate = np.array([a + b, b + c, c + a])  # any such sum satisfies the triangle inequality
    published = np.array(AKB86.links[2].inertia[:3])
    chosen = np.array(AKB86_PHYSICAL.links[2].inertia[:3])
    assert np.linalg.norm(candidate - published) >= np.linalg.norm(chosen - published) - 1e-12


def test_physical_refuses_a_massless_link_that_would_change_torques() -> None:
    links = list(AKB86.links)
    links[3] = replace(links[3], mass=0.0, com=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="link 4 is massless"):
        AKB86.with_links(links, "x").physical()
    links = [replace(AKB86.links[0], com=(0.1, 0.0, 0.0)), *AKB86.links[1:]]
    with pytest.raises(ValueError, match="vertical joint-1 axis"):
        AKB86.with_links(links, "x").physical()
    with pytest.raises(ValueError, match="first_link_mass"):
        AKB86.physical(first_link_mass=0.0)


def test_helpers_and_variants_refuse_bad_input() -> None:
    with pytest.raises(TypeError, match="fraction"):
        AKB86.with_thesis_friction(True)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="fraction"):
        AKB86.with_thesis_friction(-0.1)
    with pytest.raises(TypeError, match="suffix"):
        AKB86.with_links(AKB86.links, 3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="r must have shape"):
        parallel_axis(1.0, np.zeros(2))
    with pytest.raises(ValueError, match="mass"):
        parallel_axis(-1.0, np.zeros(3))
    # A load inertia no rigid body has is refused even when the union would pass.
    with pytest.raises(ValueError, match="rigid body"):
        AKB86.with_payload(1.0, inertia=(-1e-5, 1e-5, 1e-5, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="rigid body"):
        AKB86.with_payload(1.0, inertia=(1e-3, 1e-3, 3e-3, 0.0, 0.0, 0.0))


# --- The parameter module and the DH transform against independent computations.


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


# --- The parameter table read back, and the nearest rigid-body inertia of ``physical()`` against
# the inertia built from a known rotation and projected principal moments.


K_NAMES = ["link", "alpha", "a", "d", "theta", "q_min", "q_max", "Im", "viscous", "Coulomb"]
K_UNITS = "[deg] [m] [m] [deg] [deg] [deg] [kg m^2] [N m s/rad] [N m]".split()
I_NAMES = ["link", "mass", "com", "x", "com", "y", "com", "z"]
I_NAMES += ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"]
I_UNITS = ("[kg] [m] [m] [m]" + " [kg m^2]" * 6).split()


def _distinct_arm() -> ArmParameters:
    """AKB86 with every tabulated number of every link different from every other."""
    links = []
    for i, k in enumerate(AKB86.links):
        s = 1.0 + 0.01 * (i + 1)
        links.append(
            replace(
                k,
                theta=0.01 * (i + 1),
                q_min=k.q_min + 0.02 * (i + 1),
                motor_inertia=k.motor_inertia * s,
                viscous=0.3 + 0.1 * i,
                coulomb=0.9 + 0.2 * i,
                mass=1.5 + i,
                com=(0.011 * (i + 1), -0.013 * (i + 1), 0.017 * (i + 1)),
                inertia=(
                    0.05 * s,
                    0.06 * s,
                    0.07 * s,
                    0.001 * (i + 1),
                    -0.002 * (i + 1),
                    0.003 * (i + 1),
                ),
                waiver="",
            )
        )
    return AKB86.with_links(links, "distinct")


def _table(lines: list[str], title: str) -> tuple[list[str], list[str], list[list[str]]]:
    at = lines.index(title)
    names, units, rule = lines[at + 1], lines[at + 2], lines[at + 3]
    assert set(rule.replace(" ", "")) == {"-"}
    rows = []
    for line in lines[at + 4 :]:
        if not line or not line[0].isdigit():
            break
        rows.append(line.split())
    return names.split(), units.split(), rows


def _close(cell: str, value: float) -> None:
    """A cell printed in four significant figures (round-off below 1e-12 as 0)."""
    assert float(cell) == pytest.approx(value, rel=6e-4, abs=1e-12), (cell, value)


def test_the_table_reads_back_as_the_parameters() -> None:
    arm = _distinct_arm()
    lines = str(arm).splitlines()
    assert lines[0] == f"{arm.name}: 6 revolute joints, gravity 9.81 m/s^2 along -z0"
    assert lines[1] == ""
    names, units, rows = _table(
        lines,
        "Kinematics (Craig's modified DH, T = Rx(alpha) Tx(a) Rz(q + theta) Tz(d)), "
        "limits, drives:",
    )
    assert names == K_NAMES and units == K_UNITS
    assert [r[0] for r in rows] == ["1", "2", "3", "4", "5", "6"]
    for row, k in zip(rows, arm.links, strict=True):
        _close(row[1], math.degrees(k.alpha))
        _close(row[2], k.a)
        _close(row[3], k.d)
        for cell, x in zip(row[4:7], (k.theta, k.q_min, k.q_max), strict=True):
            _close(cell, math.degrees(x))
        _close(row[7], k.motor_inertia)
        _close(row[8], k.viscous)
        _close(row[9], k.coulomb)
    names, units, rows = _table(
        lines, "Inertia (centre of mass and inertia about it, in the link frame):"
    )
    assert names == I_NAMES and units == I_UNITS
    assert [r[0] for r in rows] == ["1", "2", "3", "4", "5", "6"]
    for row, k in zip(rows, arm.links, strict=True):
        _close(row[1], k.mass)
        for cell, x in zip(row[2:5], k.com, strict=True):
            _close(cell, x)
        for cell, x in zip(row[5:11], k.inertia, strict=True):
            _close(cell, x)
    assert lines[-1] == "(links numbered 1..n as in AKB86; in code, links[0] is link 1)"
    assert "Waivers:" not in lines  # no link carries one


def test_waivers_are_listed_by_link_and_wrapped_with_a_hanging_indent() -> None:
    reason = "a reason long enough to wrap: " + " ".join(f"word{j}" for j in range(40))
    arm = AKB86.with_links(
        [replace(k, waiver=reason) if i == 4 else replace(k, waiver="") for i, k in
         enumerate(AKB86.with_links([replace(k, inertia=(0.3, 0.4, 0.5, 0.0, 0.0, 0.0))
                                     if i == 2 else k for i, k in enumerate(AKB86.links)],
                                    "valid3").links)],
        "waived5",
    )  # fmt: skip
    lines = str(arm).splitlines()
    at = lines.index("Waivers:")
    assert lines[at + 1].startswith("  link 5: a reason long enough to wrap: word0")
    wrapped = lines[at + 2 :]
    assert len(wrapped) >= 2 and all(line.startswith("    word") for line in wrapped)
    assert " ".join(line.strip() for line in lines[at + 1 :]) == f"link 5: {reason}"
    assert max(len(line) for line in lines[at + 1 :]) <= 98


def _violating(moments: tuple[float, float, float], rotation: np.ndarray) -> Link:
    m = rotation @ np.diag(moments) @ rotation.T
    inertia = (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2])
    return replace(AKB86.links[3], inertia=inertia, waiver="measured so")


def _projected(moments: tuple[float, float, float]) -> np.ndarray:
    """The moments, in their own order, with the largest lowered and the other two raised by
    ``d = (l3 - l1 - l2) / 3``."""
    l1, l2, l3 = sorted(moments)
    d = (l3 - l1 - l2) / 3.0
    largest = int(np.argmax(moments))
    return np.array([x - d if j == largest else x + d for j, x in enumerate(moments)])


def _physical_link(link: Link) -> Link:
    links = list(AKB86.physical().links)
    links[3] = link
    return AKB86.with_links(links, "violating").physical().links[3]


@pytest.mark.parametrize(
    "rotation",
    [
        Rotation.from_rotvec([0.0, 0.0, 0.0]),
        Rotation.from_rotvec([0.0, 0.0, 0.3]),  # Ixy only
        Rotation.from_rotvec([0.0, 0.4, 0.0]),  # Ixz only
        Rotation.from_rotvec([0.5, 0.0, 0.0]),  # Iyz only
        Rotation.from_rotvec([0.3, -0.5, 0.7]),  # every product
    ],
    ids=["axes", "xy", "xz", "yz", "all"],
)
@pytest.mark.parametrize("moments", [(0.02, 0.013, 0.047), (0.05, 0.011, 0.017)])
def test_nearest_rigid_inertia_projects_the_principal_moments(
    rotation: Rotation, moments: tuple[float, float, float]
) -> None:
    r = rotation.as_matrix()
    new = _physical_link(_violating(moments, r))
    assert not new.waiver
    m = inertia_matrix(new.inertia)
    expected = r @ np.diag(_projected(moments)) @ r.T  # same principal axes
    np.testing.assert_allclose(m, expected, rtol=0, atol=2e-12)
    eig = np.linalg.eigvalsh(m)
    assert eig[0] + eig[1] == pytest.approx(eig[2], abs=1e-11)  # on the boundary


def test_nearest_rigid_inertia_holds_the_inequality_in_floats() -> None:
    """The largest moment is nudged down to ``l1 + l2`` where rounding left it above."""
    rng = np.random.default_rng(7)
    nudged = 0
    for _ in range(300):
        l1, l2 = rng.uniform(0.001, 0.05, size=2)
        l3 = (l1 + l2) * rng.uniform(1.01, 1.5)
        moments = (float(l1), float(l2), float(l3))  # the largest about z
        new = _physical_link(_violating(moments, np.eye(3)))
        ixx, iyy, izz = new.inertia[:3]
        assert ixx + iyy >= izz  # exactly, in floats
        rounded = np.round(_projected(moments), 12)
        nudged += rounded[2] > rounded[0] + rounded[1]
        rounded[2] = min(rounded[2], rounded[0] + rounded[1])  # the documented nudge
        np.testing.assert_allclose(new.inertia[:3], rounded, rtol=0, atol=1e-16)
    assert nudged > 0  # the nudge was needed in some of the cases


def test_a_valid_inertia_is_kept() -> None:
    link = replace(AKB86.links[3], inertia=(0.011, 0.013, 0.017, 0.001, -0.002, 0.003))
    assert _physical_link(link) == link


def test_massless_first_link_off_the_vertical_axis_is_refused() -> None:
    links = list(AKB86.links)
    links[0] = replace(links[0], com=(0.0, 0.01, 0.0))
    with pytest.raises(
        ValueError,
        match=r"^link 1 is massless but a mass there would change the torques: its centre of "
        r"mass must be on a vertical joint-1 axis \(com x = y = 0, alpha = 0\)$",
    ):
        AKB86.with_links(links, "off-axis").physical()


def test_thesis_friction_refuses_its_fraction_by_name() -> None:
    with pytest.raises(ValueError, match=r"^fraction must be >= 0, got -0.1$"):
        AKB86.with_thesis_friction(-0.1)
    with pytest.raises(TypeError, match=r"^fraction must be a real number, got 'a'$"):
        AKB86.with_thesis_friction("a")  # type: ignore[arg-type]


@pytest.mark.parametrize("field", ["name", "source"])
def test_name_and_source_must_each_be_text(field: str) -> None:
    with pytest.raises(
        TypeError, match=r"^ArmParameters\.name and ArmParameters\.source must be strings$"
    ):
        replace(AKB86, **{field: 1})


def test_gravity_is_stored_as_a_python_float() -> None:
    arm = replace(AKB86, gravity=np.float32(9.5))
    assert type(arm.gravity) is float and arm.gravity == 9.5
