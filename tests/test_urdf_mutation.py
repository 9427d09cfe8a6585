"""The URDF carries every field of every link to the place it belongs, read back by Pinocchio's
own parser (an independent reader) on data where each pair of quantities differs: friction with
viscous != Coulomb on every joint and distinct per joint, six distinct inertia entries, distinct
joint limits, a generic geometry (every twist, length and offset non-zero)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from puma_pin import AKB86, ArmParameters, Link
from puma_pin.kinematics.forward import link_transforms
from puma_pin.model.urdf import TOOL_FRAME, check_xml_name, urdf_string, xml_comment

VISCOUS = (0.31, 0.47, 0.11, 0.023, 0.017, 0.052)
COULOMB = (0.9, 1.7, 0.6, 0.13, 0.21, 0.08)
LIMITS = ((-2.1, 2.3), (-3.0, 0.7), (-0.8, 3.1), (-1.9, 2.9), (-1.7, 1.6), (-4.6, 4.4))


def _distinct_arm() -> ArmParameters:
    rng = np.random.default_rng(14)
    links = []
    for i, (lo, hi) in enumerate(LIMITS):
        r = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        ic = r @ np.diag(np.array([0.02, 0.03, 0.04]) * (1.0 + 0.3 * i)) @ r.T
        links.append(
            Link(
                alpha=float(rng.uniform(-2.5, 2.5)),
                a=float(rng.uniform(-0.3, 0.3)),
                d=float(rng.uniform(-0.3, 0.3)),
                theta=float(rng.uniform(-1.0, 1.0)),
                mass=float(3.0 - 0.4 * i),
                com=tuple(float(x) for x in rng.uniform(-0.1, 0.1, 3)),
                inertia=(ic[0, 0], ic[1, 1], ic[2, 2], ic[0, 1], ic[0, 2], ic[1, 2]),
                q_min=lo,
                q_max=hi,
            )
        )
    return ArmParameters("distinct", tuple(links), gravity=9.7).with_friction(VISCOUS, COULOMB)


ARM = _distinct_arm()


def _model(params: ArmParameters) -> pin.Model:
    return pin.buildModelFromXML(urdf_string(params))


def test_dynamics_tag_damping_is_viscous_and_friction_is_coulomb() -> None:
    model = _model(ARM)
    np.testing.assert_allclose(model.damping, VISCOUS, rtol=0, atol=0)
    np.testing.assert_allclose(model.friction, COULOMB, rtol=0, atol=0)
    tree = ET.fromstring(urdf_string(ARM).split("\n", 1)[1])
    for i, (v, c) in enumerate(zip(VISCOUS, COULOMB, strict=True), start=1):
        tag = tree.find(f"joint[@name='joint{i}']/dynamics")
        assert tag is not None
        assert float(tag.get("damping", "nan")) == v
        assert float(tag.get("friction", "nan")) == c


def test_each_inertia_entry_mass_and_com_reach_their_link() -> None:
    model = _model(ARM)
    for j, link in enumerate(ARM.links, start=1):
        inertia = model.inertias[j]
        assert inertia.mass == link.mass
        np.testing.assert_allclose(inertia.lever, link.com, rtol=0, atol=1e-15)
        ixx, iyy, izz, ixy, ixz, iyz = link.inertia
        by_hand = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
        np.testing.assert_allclose(inertia.inertia, by_hand, rtol=0, atol=1e-15)


def test_joint_limits_lower_and_upper_per_joint() -> None:
    model = _model(ARM)
    np.testing.assert_allclose(model.lowerPositionLimit, [lo for lo, _ in LIMITS], atol=0)
    np.testing.assert_allclose(model.upperPositionLimit, [hi for _, hi in LIMITS], atol=0)
    text = urdf_string(ARM)
    assert text.count('effort="1e+06" velocity="1e+06"') == 6


def test_generic_geometry_frames_equal_modified_dh() -> None:
    model = _model(ARM)
    data = model.createData()
    for q in (np.zeros(6), np.array([0.4, -1.1, 0.9, 2.2, -0.6, 1.3])):
        pin.forwardKinematics(model, data, q)
        for j, t in enumerate(link_transforms(q, ARM), start=1):
            np.testing.assert_allclose(data.oMi[j].homogeneous, t, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 1e-3, -2.0, math.pi / 2])
def test_joint_origin_with_and_without_offset(theta: float) -> None:
    # A twist not a multiple of 90 degrees with and without an angle offset: both branches of
    # the origin's roll-pitch-yaw.
    links = [replace(k, alpha=k.alpha + 0.37, theta=theta) for k in AKB86.links]
    params = AKB86.with_links(links, "twisted")
    model = _model(params)
    data = model.createData()
    q = np.array([0.2, -0.5, 0.8, -1.1, 0.6, 0.3])
    pin.forwardKinematics(model, data, q)
    for j, t in enumerate(link_transforms(q, params), start=1):
        np.testing.assert_allclose(data.oMi[j].homogeneous, t, atol=1e-12)


def test_structure_names_parents_and_tool() -> None:
    text = urdf_string(ARM, robot_name="arm_7")
    tree = ET.fromstring(text.split("\n", 1)[1])
    assert tree.tag == "robot" and tree.get("name") == "arm_7"
    assert [e.get("name") for e in tree.findall("link")] == [
        "base_link",
        *(f"link{i}" for i in range(1, 7)),
        TOOL_FRAME,
    ]
    for i in range(1, 7):
        joint = tree.find(f"joint[@name='joint{i}']")
        assert joint is not None and joint.get("type") == "revolute"
        parent, child, axis = joint.find("parent"), joint.find("child"), joint.find("axis")
        assert parent is not None and child is not None and axis is not None
        assert parent.get("link") == ("base_link" if i == 1 else f"link{i - 1}")
        assert child.get("link") == f"link{i}"
        assert axis.get("xyz") == "0 0 1"
    tool = tree.find(f"joint[@name='joint6_{TOOL_FRAME}']")
    assert tool is not None and tool.get("type") == "fixed"
    assert [tool.find(t).get("link") for t in ("parent", "child")] == ["link6", TOOL_FRAME]  # type: ignore[union-attr]
    assert f"'{ARM.name}'" in text.splitlines()[1]
    assert text.endswith("</robot>\n")


def test_round_off_snapped_to_zero_and_floats_exact() -> None:
    link = replace(AKB86.links[0], com=(1e-16, -2e-16, 0.125), a=0.0)
    text = urdf_string(AKB86.with_links([link, *AKB86.links[1:]], "snap"))
    assert '<origin xyz="0.0 0.0 0.125" rpy="0 0 0"/>' in text
    keep = replace(AKB86.links[0], com=(1e-14, 0.0, 0.0))
    text = urdf_string(AKB86.with_links([keep, *AKB86.links[1:]], "keep"))
    assert '<origin xyz="1e-14 0.0 0.0" rpy="0 0 0"/>' in text


def test_xml_comment_and_name_checks() -> None:
    assert xml_comment("a\n  b --- c-") == "a b - - - c"
    assert xml_comment("x----y") == "x- - - -y"
    assert check_xml_name("n", "_a.b-9") == "_a.b-9"
    for bad in ("9a", "a b", "-a", "a/b"):
        with pytest.raises(ValueError, match=r"^n must be a plain name .*got '"):
            check_xml_name("n", bad)


def test_urdf_string_refuses_other_parameter_types() -> None:
    with pytest.raises(TypeError, match=r"^params must be an ArmParameters, got dict$"):
        urdf_string({})  # type: ignore[arg-type]
