"""The committed URDF is the generator's output and encodes the modified-DH frames."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from puma_pin import AKB86, POSES
from puma_pin.urdf import DEFAULT_URDF, urdf_string, write_urdf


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


def _mdh(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@pytest.mark.parametrize("pose", sorted(POSES))
def test_joint_frames_are_modified_dh(pose: str) -> None:
    # Craig's modified-DH link transform, written out as a matrix, against Pinocchio's frames.
    q = np.array(POSES[pose]) + np.array([0.3, -0.2, 0.1, 0.7, -0.4, 1.1])
    model = pin.buildModelFromUrdf(str(DEFAULT_URDF))
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    t = np.eye(4)
    for j, link in enumerate(AKB86.links, start=1):
        t = t @ _mdh(link.alpha, link.a, q[j - 1] + link.theta, link.d)
        np.testing.assert_allclose(data.oMi[j].homogeneous, t, atol=1e-12)


def test_write_urdf_is_atomic(tmp_path: Path) -> None:
    out = write_urdf(tmp_path / "sub" / "arm.urdf", AKB86.with_payload(1.0))
    assert out.read_text(encoding="utf-8").count("<link ") == 7
    assert [p.name for p in out.parent.iterdir()] == ["arm.urdf"]  # no temporary left behind
