"""The shipped URDFs are the generator's output; joint frames are the modified-DH frames.

(The AKB86 frames against Pinocchio are also checked in test_kinematics.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from puma_pin import AKB86, AKB86_PHYSICAL
from puma_pin.model.urdf import DEFAULT_URDF, MODELS_DIR, urdf_path, urdf_string, write_urdf

ROOT = Path(__file__).resolve().parents[1]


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
