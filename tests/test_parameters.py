"""Parameter sets: provenance values, validation, payload and friction variants."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from puma_pin import AKB86, FULL_LOAD, HALF_LOAD, Link
from puma_pin.model.parameters import parallel_axis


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
    assert repr(AKB86) == "AKB86"  # a named set by its name (tests/test_report_cleanups.py)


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
