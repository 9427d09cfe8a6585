"""Inverse kinematics checked against forward kinematics and the labels' own definitions, on
poses that separate the branches (every shoulder, elbow and wrist solution distinct), next to
the wrist singularity (1e-6 < |sin q5| < 1e-4) and on it, with the distances of each
unreachable case worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from puma_pin import AKB86, UnreachablePose, inverse_kinematics, inverse_kinematics_euler, tool_pose
from puma_pin.kinematics.forward import link_transforms
from puma_pin.kinematics.rotations import euler_zyx_to_matrix, pose

Q = np.array([0.4, -0.7, 0.9, 0.6, 1.1, -0.8])
L = AKB86.links
D23, A2, A3, D4 = L[1].d + L[2].d, L[2].a, L[3].a, L[3].d


def _check_all(t: np.ndarray, **kwargs: object) -> None:
    sol = inverse_kinematics(t, **kwargs)  # type: ignore[arg-type]
    assert sol.q.shape == (8, 6)
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row, **kwargs), t, atol=1e-10)  # type: ignore[arg-type]
    assert len({tuple(np.round(r, 6)) for r in sol.q}) == 8


def test_every_solution_reaches_the_pose() -> None:
    for q in (
        Q,
        np.array([-2.1, 0.3, -0.4, -1.7, -0.5, 2.6]),
        np.array([2.8, -2.0, 2.5, 0.1, 2.9, 0.2]),
    ):
        _check_all(tool_pose(q))


def test_labels_mean_what_they_say() -> None:
    sol = inverse_kinematics(tool_pose(Q))
    assert sol.labels == tuple(
        f"{s}/{e}/{w}"
        for s in ("left", "right")
        for e in ("up", "down")
        for w in ("noflip", "flip")
    )
    p = tool_pose(Q)[:3, 3]
    for label, row in zip(sol.labels, sol.q, strict=True):
        shoulder, elbow, wrist = label.split("/")
        x = math.cos(row[0]) * p[0] + math.sin(row[0]) * p[1]
        assert (x >= 0) == (shoulder == "left")
        assert (math.sin(row[4]) >= 0) == (wrist == "noflip")
        ts = link_transforms(row)
        shoulder_o, elbow_o, wrist_o = ts[1][:3, 3], ts[2][:3, 3], ts[3][:3, 3]
        line = wrist_o - shoulder_o
        up = np.cross(line, elbow_o - shoulder_o) @ np.cross(line, [0.0, 0.0, 1.0])
        assert (up > 0) == (elbow == "up") or abs(up) < 1e-12
    np.testing.assert_array_equal(sol["left/up/noflip"], sol.q[0])
    np.testing.assert_array_equal(sol["right/down/flip"], sol.q[7])
    with pytest.raises(KeyError, match="label must be one of"):
        sol["middle/up/noflip"]
    assert np.all(np.abs(sol.q) <= math.pi)


@pytest.mark.parametrize("s5", [1e-6, 3e-5, 1e-4, -2e-5])
def test_near_the_wrist_singularity(s5: float) -> None:
    q = Q.copy()
    q[4] = math.asin(s5)
    t = tool_pose(q)
    sol = inverse_kinematics(t)
    assert not sol.wrist_singular.any()
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row), t, atol=1e-9)


@pytest.mark.parametrize("q5", [0.0, math.pi])
def test_on_the_wrist_singularity(q5: float) -> None:
    q = Q.copy()
    q[4] = q5
    t = tool_pose(q)
    sol = inverse_kinematics(t)
    # singular on the arm branch the pose came from (the other arms see another wrist)
    assert sol.wrist_singular.sum() == 2
    for label, row, singular in zip(sol.labels, sol.q, sol.wrist_singular, strict=True):
        np.testing.assert_allclose(tool_pose(row), t, atol=1e-10)
        if singular:
            assert abs(row[3]) == (0.0 if label.endswith("noflip") else math.pi)


def test_unreachable_distances() -> None:
    inside = pose((0.3 * abs(D23), 0.0, 0.2))
    with pytest.raises(UnreachablePose, match="inside the shoulder-offset cylinder") as info:
        inverse_kinematics(inside)
    assert info.value.distance == pytest.approx(abs(D23) - 0.3 * abs(D23), rel=1e-12)
    reach = abs(A2) + math.hypot(A3, D4)
    far = pose((0.0, D23, reach + 0.05))
    with pytest.raises(UnreachablePose, match="out of reach") as info:
        inverse_kinematics(far)
    assert info.value.distance == pytest.approx(0.05, rel=1e-9)
    hole = abs(abs(A2) - math.hypot(A3, D4))
    near = pose((0.0, D23, 0.5 * hole))
    with pytest.raises(UnreachablePose, match="out of reach") as info:
        inverse_kinematics(near)
    assert info.value.distance == pytest.approx(0.5 * hole, rel=1e-9)


def test_tool_euler_form_limits_and_closest() -> None:
    tool = pose((0.01, -0.02, 0.15), 0.3, -0.2, 0.1)
    t = tool_pose(Q, tool=tool)
    sol = inverse_kinematics(t, tool=tool)
    for row in sol.q:
        np.testing.assert_allclose(tool_pose(row, tool=tool), t, atol=1e-10)
    np.testing.assert_allclose(sol.closest(Q + 0.01), Q, atol=1e-10)
    np.testing.assert_allclose(sol.closest(Q + 2 * math.pi), Q + 2 * math.pi, atol=1e-10)
    t0 = tool_pose(Q)
    e = inverse_kinematics_euler(t0[:3, 3], 0.0, 0.0, 0.0)
    r = euler_zyx_to_matrix(0.7, -0.3, 1.2)
    e = inverse_kinematics_euler(t0[:3, 3], 0.7, -0.3, 1.2)
    np.testing.assert_allclose(tool_pose(e.q[0])[:3, :3], r, atol=1e-10)
    inside = sol.within_limits()
    for ok, row in zip(inside, sol.q, strict=True):
        lim = AKB86.q_limits
        fits = all(
            any(lo - 1e-12 <= a + 2 * math.pi * k <= hi + 1e-12 for k in (-1, 0, 1))
            for a, (lo, hi) in zip(row, lim, strict=True)
        )
        assert bool(ok) == fits
    assert inside.any() and not inside.all()
