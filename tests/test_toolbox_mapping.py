"""The joint-angle mapping to Corke's Robotics Toolbox Puma560 (standard DH) stated in the README.

The toolbox is not installed: its standard-DH table is transcribed here from
``roboticstoolbox/models/DH/Puma560.py`` (robotics-toolbox-python; d1 = 0.672 m is its base
height, from the mounting surface to the shoulder axis), with AKB86's lengths in place of its
own (d3 = 0.1501 for 0.15005, d4 = 0.4331 for 0.4318) so that the poses agree exactly.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given

from conftest import angles
from puma_pin import AKB86, POSES, link_transforms

PI = math.pi
TOOLBOX_DH = ((0.672, 0.0, PI / 2), (0.0, 0.4318, 0.0), (0.1501, 0.0203, -PI / 2))
TOOLBOX_DH += ((0.4331, 0.0, PI / 2), (0.0, 0.0, -PI / 2), (0.0, 0.0, 0.0))
"""(d, a, alpha) per joint, standard DH: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)."""

OFFSET = np.array([PI, PI, PI, 0.0, 0.0, 0.0])
"""q = q_toolbox + OFFSET (mod 2 pi), the base axes taken the same (README)."""
RZ_PI = np.diag([-1.0, -1.0, 1.0, 1.0])


def toolbox_fkine(q: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    for theta, (d, a, alpha) in zip(q, TOOLBOX_DH, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        t = t @ np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )
    return t


@given(angles)
def test_same_pose_with_the_stated_offsets(q_toolbox: np.ndarray) -> None:
    lift = np.eye(4)
    lift[2, 3] = 0.672  # the toolbox's base is on the floor, AKB86's at the shoulder
    ours = lift @ link_transforms(q_toolbox + OFFSET, AKB86)[-1] @ RZ_PI  # flange: Rz(pi)
    np.testing.assert_allclose(ours, toolbox_fkine(q_toolbox), atol=1e-12)


def test_toolbox_qr_is_our_ready_pose_turned_half_a_turn() -> None:
    qr = np.array([0.0, PI / 2, -PI / 2, 0.0, 0.0, 0.0])
    q = (qr + OFFSET + PI) % (2 * PI) - PI
    np.testing.assert_allclose(q[1:], np.array(POSES["ready"])[1:], atol=1e-15)
    assert abs(abs(q[0]) - PI) < 1e-15  # joint 1 differs by pi: the toolbox's x0 is our -x0
