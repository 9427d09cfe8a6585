"""The committed URDF is the generator's output; its joint frames are the modified-DH frames.

(The AKB86 frames against Pinocchio are also checked in test_kinematics.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from puma_pin import AKB86
from puma_pin.model.urdf import DEFAULT_URDF, urdf_string, write_urdf


def test_committed_urdf_is_generated() -> None:
    assert DEFAULT_URDF.read_text(encoding="utf-8") == urdf_string(AKB86), (
        "models/puma560.urdf is stale: run `puma-pin urdf`"
    )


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
    assert out.read_text(encoding="utf-8").count("<link ") == 7
    assert [p.name for p in out.parent.iterdir()] == ["arm.urdf"]  # no temporary left behind
