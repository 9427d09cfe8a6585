"""Visual geometry: sized from the link parameters, read by Pinocchio, no effect on the dynamics."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from puma_pin import AKB86, POSES
from puma_pin.kinematics.forward import link_transforms
from puma_pin.model.urdf import urdf_string
from puma_pin.model.visuals import PEDESTAL_HEIGHT, Visual, link_visuals, payload_radius


def _without_visuals(xml: str) -> str:
    xml = re.sub(r"\s*<visual .*?</visual>", "", xml, flags=re.S)
    return xml.replace('<link name="base_link">\n  </link>', '<link name="base_link"/>')


def test_visuals_leave_the_inertials_alone() -> None:
    xml = urdf_string(AKB86.with_payload(2.3))
    assert xml.count("<visual ") == sum(len(v) for v in link_visuals())
    drawn, bare = pin.buildModelFromXML(xml), pin.buildModelFromXML(_without_visuals(xml))
    params = AKB86.with_payload(2.3)
    for j, link in enumerate(params.links, start=1):
        for model in (drawn, bare):
            assert model.inertias[j].mass == link.mass
            np.testing.assert_allclose(model.inertias[j].lever, link.com, atol=1e-15)
            np.testing.assert_allclose(model.inertias[j].inertia, link.inertia_matrix, atol=1e-15)
        assert drawn.jointPlacements[j] == bare.jointPlacements[j]


def _shape_of(obj: pin.GeometryObject) -> tuple[str, tuple[float, ...]]:
    g = obj.geometry
    name = type(g).__name__
    if name == "Box":
        return "box", tuple(2.0 * g.halfSide)
    if name == "Cylinder":
        return "cylinder", (g.radius, 2.0 * g.halfLength)
    return "sphere", (g.radius,)


def test_pinocchio_reads_the_shapes_where_the_visuals_put_them() -> None:
    """What any URDF viewer gets: Pinocchio's visual model (its MeshCat viewer's input) places
    each shape at ``T_0^i @ visual.pose``, the pose the animation draws."""
    xml = urdf_string()
    model = pin.buildModelFromXML(xml)
    geom = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL)
    visuals = link_visuals()
    flat = [(i, v) for i, shapes in enumerate(visuals) for v in shapes]
    assert len(geom.geometryObjects) == len(flat)
    q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    frames = np.concatenate([np.eye(4)[None], link_transforms(q)])
    for k, (obj, (i, v)) in enumerate(zip(geom.geometryObjects, flat, strict=True)):
        assert obj.parentJoint == i
        kind, size = _shape_of(obj)
        assert kind == v.kind
        np.testing.assert_allclose(size, v.size, atol=1e-12)
        np.testing.assert_allclose(obj.meshColor, v.rgba, atol=1e-7)
        np.testing.assert_allclose(gdata.oMg[k].homogeneous, frames[i] @ v.pose, atol=1e-11)


def _world(q: tuple[float, ...], link: int, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Centre and axis (a cylinder's z, a box's x) of a shape in frame 0."""
    shape = next(v for v in link_visuals()[link] if v.name == name)
    t = link_transforms(np.array(q))[link - 1] @ shape.pose
    return t[:3, 3], t[:3, 0] if shape.kind == "box" else t[:3, 2]


def test_zero_and_ready_poses_look_right() -> None:
    # Zero pose: upper arm horizontal along +x0 at shoulder height, forearm pointing up.
    centre, axis = _world(POSES["zero"], 2, "upper_arm")
    np.testing.assert_allclose(axis, [1.0, 0.0, 0.0], atol=1e-12)
    assert centre[0] == pytest.approx(0.4318 / 2) and centre[2] == pytest.approx(0.0, abs=1e-12)
    centre, axis = _world(POSES["zero"], 3, "forearm")
    np.testing.assert_allclose(np.abs(axis), [0.0, 0.0, 1.0], atol=1e-12)
    assert centre[2] == pytest.approx(0.4331 / 2)
    # Ready pose (Corke's qr): the arm straight up, upper arm and forearm in one vertical line.
    centre, axis = _world(POSES["ready"], 2, "upper_arm")
    np.testing.assert_allclose(np.abs(axis), [0.0, 0.0, 1.0], atol=1e-12)
    assert centre[2] == pytest.approx(0.4318 / 2)
    centre, axis = _world(POSES["ready"], 3, "forearm")
    np.testing.assert_allclose(np.abs(axis), [0.0, 0.0, 1.0], atol=1e-12)
    assert centre[0] == pytest.approx(-0.0203) and centre[2] == pytest.approx(0.4318 + 0.4331 / 2)
    # The pedestal stands on the floor, PEDESTAL_HEIGHT below the shoulder.
    (pedestal,) = link_visuals()[0]
    assert pedestal.xyz[2] - pedestal.size[1] / 2 == pytest.approx(-PEDESTAL_HEIGHT)


def test_shapes_follow_the_link_lengths() -> None:
    links = list(AKB86.links)
    links[2] = replace(links[2], a=0.6)  # a2: the upper arm
    links[3] = replace(links[3], d=0.3)  # d4: the forearm
    longer = AKB86.with_links(links, "long upper arm, short forearm")
    before, after = link_visuals()[2], link_visuals(longer)[2]
    assert before[1].size[0] == pytest.approx(0.4318) and after[1].size[0] == pytest.approx(0.6)
    assert after[2].xyz[0] == pytest.approx(0.6)  # the elbow offset moved out with it
    forearm = next(v for v in link_visuals(longer)[3] if v.name == "forearm")
    assert forearm.size[1] == pytest.approx(0.3)


def test_a_payload_is_a_steel_ball_at_the_flange() -> None:
    assert "payload" not in [v.name for v in link_visuals()[6]]
    ball = next(v for v in link_visuals(payload=2.3)[6] if v.name == "payload")
    assert ball.kind == "sphere" and ball.size == (payload_radius(2.3),)
    assert ball.xyz == AKB86.links[5].com
    elsewhere = link_visuals(payload=1.15, payload_com=(0.0, 0.0, 0.1))[6][-1]
    assert elsewhere.xyz == (0.0, 0.0, 0.1) and elsewhere.size[0] < ball.size[0]
    assert payload_radius(8.0) == pytest.approx(2 * payload_radius(1.0))  # r ~ m^(1/3)
    with pytest.raises(ValueError, match="payload must be"):
        link_visuals(payload=-1.0)
    with pytest.raises(ValueError, match="payload_com"):
        link_visuals(payload=1.0, payload_com=(0.0, 0.0))


def test_visual_validates_its_fields() -> None:
    with pytest.raises(ValueError, match="kind"):
        Visual("x", "cone", (1.0,), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="size of a box"):
        Visual("x", "box", (1.0, 1.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="material"):
        Visual("x", "sphere", (1.0,), (0.0, 0.0, 0.0), material="gold")
