"""The shipped URDFs are the generator's output; joint frames are the modified-DH frames.

(The AKB86 frames against Pinocchio are also checked in test_kinematics.)

The URDF carries every field of every link to the place it belongs, read back by Pinocchio's
own parser (an independent reader) on data where each pair of quantities differs: friction with
viscous != Coulomb on every joint and distinct per joint, six distinct inertia entries, distinct
joint limits, a generic geometry (every twist, length and offset non-zero).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from arms import COULOMB, GENERIC, LIMITS, VISCOUS
from puma_pin import AKB86, AKB86_PHYSICAL, ArmParameters
from puma_pin.kinematics.forward import link_transforms
from puma_pin.model.urdf import (
    DEFAULT_URDF,
    MODELS_DIR,
    TOOL_FRAME,
    check_xml_name,
    urdf_path,
    urdf_string,
    write_urdf,
    xml_comment,
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    ("physical", "params", "command"),
    [
        (False, AKB86, "puma-pin urdf --out src/puma_pin/models/puma560.urdf"),
        (
            True,
            AKB86_PHYSICAL,
            "puma-pin urdf --physical --out src/puma_pin/models/puma560_physical.urdf",
        ),
    ],
)
def test_shipped_urdf_is_generated(physical: bool, params: object, command: str) -> None:
    assert urdf_path(physical).read_text(encoding="utf-8") == urdf_string(params), (  # type: ignore[arg-type]
        f"{urdf_path(physical)} is stale: run `{command}`"
    )


def test_shipped_models_are_package_data() -> None:
    # Inside the package (so the wheel carries them), and models/ in a checkout is the same folder.
    import puma_pin

    assert MODELS_DIR == Path(puma_pin.__file__).resolve().parent / "models"
    assert DEFAULT_URDF == urdf_path()
    assert (ROOT / "models").resolve() == MODELS_DIR
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert '"models/*.urdf", "models/*.xml"' in pyproject


def test_tool_frame_is_frame_6() -> None:
    model = pin.buildModelFromUrdf(str(DEFAULT_URDF))
    data = model.createData()
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    pin.framesForwardKinematics(model, data, q)
    tool = model.getFrameId("tool0")
    assert model.frames[tool].parentJoint == 6
    np.testing.assert_allclose(data.oMf[tool].homogeneous, data.oMi[6].homogeneous, atol=1e-15)


def test_urdf_loads_in_pinocchio() -> None:
    model = pin.buildModelFromUrdf(str(DEFAULT_URDF))
    assert model.nq == model.nv == 6
    for j, link in enumerate(AKB86.links, start=1):
        assert model.inertias[j].mass == pytest.approx(link.mass)
        np.testing.assert_allclose(model.inertias[j].lever, link.com, atol=1e-15)


def test_joint_angle_offsets_reach_the_urdf() -> None:
    # theta offsets take the generator's general roll-pitch-yaw path.
    from dataclasses import replace

    from puma_pin.kinematics.forward import link_transforms

    offsets = (0.3, -1.2, 0.7, 2.9, -0.4, 1.6)
    params = AKB86.with_links(
        [replace(k, theta=th) for k, th in zip(AKB86.links, offsets, strict=True)], "offsets"
    )
    model = pin.buildModelFromXML(urdf_string(params))
    data = model.createData()
    q = np.array([0.1, 0.2, -0.3, 0.4, -0.5, 0.6])
    pin.forwardKinematics(model, data, q)
    for j, t in enumerate(link_transforms(q, params), start=1):
        np.testing.assert_allclose(data.oMi[j].homogeneous, t, atol=1e-12)


def test_write_urdf_is_atomic(tmp_path: Path) -> None:
    out = write_urdf(tmp_path / "sub" / "arm.urdf", AKB86.with_payload(1.0))
    assert out.read_text(encoding="utf-8").count("<link ") == 8  # base, 6 links, tool0
    assert [p.name for p in out.parent.iterdir()] == ["arm.urdf"]  # no temporary left behind


def test_write_urdf_into_a_folder_and_needs_a_destination(tmp_path: Path) -> None:
    assert write_urdf(tmp_path) == tmp_path / "puma560.urdf"
    with pytest.raises(TypeError):
        write_urdf()  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="ArmParameters"):
        urdf_string("AKB86")  # type: ignore[arg-type]


def test_names_that_would_break_the_xml_are_refused_or_escaped() -> None:
    from puma_pin.model.mjcf import mjcf_string

    for bad in ('a"b', "a b", "", "<x>", 7):
        with pytest.raises(ValueError, match="robot_name"):
            urdf_string(AKB86, robot_name=bad)  # type: ignore[arg-type]
        with pytest.raises(ValueError, match="model_name"):
            mjcf_string(AKB86_PHYSICAL, model_name=bad)  # type: ignore[arg-type]
    tricky = AKB86_PHYSICAL.with_links(AKB86_PHYSICAL.links, "-- a <test> -")
    pin.buildModelFromXML(urdf_string(tricky))  # the name sits in a comment: still valid XML
    import xml.etree.ElementTree as ET

    ET.fromstring(urdf_string(tricky).split("\n", 1)[1])
    ET.fromstring(mjcf_string(tricky))


# --- The URDF carries every field of every link to the place it belongs, read back by Pinocchio's
# own parser (an independent reader) on data where each pair of quantities differs: friction with
# viscous != Coulomb on every joint and distinct per joint, six distinct inertia entries, distinct
# joint limits, a generic geometry (every twist, length and offset non-zero).


ARM = GENERIC.with_friction(VISCOUS, COULOMB)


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
