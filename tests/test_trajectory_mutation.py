"""Joint paths checked against their boundary conditions and against their own derivatives by
finite differences (independent of the coefficient formulas), with end velocities and
accelerations that differ per joint and per end, at the blend boundary of LSPB, and through via
points whose slopes change sign."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import LSPB, Quintic, ViaPath

QI = np.array([0.1, -0.4, 0.9])
QF = np.array([1.3, 0.2, -0.5])
VI = np.array([0.5, -0.2, 0.7])
VF = np.array([-0.3, 0.6, 0.1])
AI = np.array([1.1, -0.9, 0.4])
AF = np.array([-0.6, 0.8, 1.5])
T = 1.7


def _fd_check(path: object, t: np.ndarray) -> None:
    h = 1e-6
    _, qd, qdd = path.evaluate(t)  # type: ignore[attr-defined]
    qp, qdp, _ = path.evaluate(t + h)  # type: ignore[attr-defined]
    qm, qdm, _ = path.evaluate(t - h)  # type: ignore[attr-defined]
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-6)
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-5)


def test_quintic_boundary_conditions_each_distinct() -> None:
    path = Quintic.between(QI, QF, T, VI, VF, AI, AF)
    q, qd, qdd = path.polynomial(np.array([0.0, T]))
    np.testing.assert_allclose(q, [QI, QF], atol=1e-12)
    np.testing.assert_allclose(qd, [VI, VF], atol=1e-12)
    np.testing.assert_allclose(qdd, [AI, AF], atol=1e-11)
    _fd_check(path, np.linspace(0.01, T - 0.01, 13))
    assert path.duration == T


def test_quintic_defaults_at_rest_and_outside() -> None:
    path = Quintic.between(QI, QF, T)
    q, qd, qdd = path.evaluate(np.array([-1.0, 0.0, T / 2, T, T + 1.0]))
    np.testing.assert_allclose(q[0], QI, atol=1e-15)
    np.testing.assert_allclose(q[-1], QF, atol=1e-12)
    np.testing.assert_allclose(q[2], (QI + QF) / 2, atol=1e-12)  # symmetric at rest
    np.testing.assert_array_equal(qd[[0, -1]], 0.0)
    np.testing.assert_array_equal(qdd[[0, -1]], 0.0)
    moving = Quintic.between(QI, QF, T, VI, VF, AI, AF)
    q, qd, qdd = moving.evaluate(np.array([-0.5, T + 0.5]))
    np.testing.assert_allclose(q, [QI, QF], atol=1e-12)  # holds the end positions
    np.testing.assert_array_equal(qd, 0.0)
    np.testing.assert_array_equal(qdd, 0.0)
    with pytest.raises(ValueError, match="duration"):
        Quintic.between(QI, QF, 0.0)
    for name in ("vi", "vf", "ai", "af"):
        with pytest.raises(ValueError, match=rf"^{name} must have shape"):
            Quintic.between(QI, QF, T, **{name: np.zeros(2)})


def test_lspb_shape_and_boundary() -> None:
    acc = np.array([3.0, 5.0, 4.0])
    path = LSPB.between(QI, QF, T, acc)
    t = np.linspace(0.0, T, 401)
    q, qd, qdd = path.evaluate(t)
    np.testing.assert_allclose(q[[0, -1]], [QI, QF], atol=1e-12)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(qdd).max(axis=0), acc)
    np.testing.assert_allclose(q[200], (QI + QF) / 2, atol=1e-12)  # symmetric in time
    # the blend time solves tb^2 a - a T tb + |qf - qi| = 0 (cruise reached at tb)
    h = np.abs(QF - QI)
    np.testing.assert_allclose(acc * path.tb**2 - acc * T * path.tb + h, 0.0, atol=1e-12)
    assert np.all(path.tb < T / 2)
    _fd_check(path, np.array([0.05, 0.5, 0.85, 1.2, 1.6]))
    np.testing.assert_allclose(np.trapezoid(qd, t, axis=0), QF - QI, atol=1e-4)


def test_lspb_acceleration_at_and_below_the_bound() -> None:
    need = 4.0 * np.abs(QF - QI) / T**2
    path = LSPB.between(QI, QF, T, need)  # exactly at the bound: triangular velocity
    np.testing.assert_allclose(path.tb, T / 2, atol=1e-6)
    q, _, _ = path.evaluate(np.array([T]))
    np.testing.assert_allclose(q[0], QF, atol=1e-9)
    low = need.copy()
    low[1] *= 0.99
    with pytest.raises(ValueError, match=r"^acc of joint 1 must be >= 4 \|qf - qi\| / T\^2"):
        LSPB.between(QI, QF, T, low)
    for bad in (0.0, -1.0, np.inf):
        with pytest.raises(ValueError, match=r"^acc must be finite and > 0"):
            LSPB.between(QI, QF, T, bad)
    with pytest.raises(ValueError, match=r"^acc must be a scalar or have shape \(3,\)"):
        LSPB.between(QI, QF, T, np.ones(2))
    scalar = LSPB.between(QI, QF, T, 10.0)
    np.testing.assert_array_equal(np.abs(scalar.acc), [10.0] * 3)
    np.testing.assert_array_equal(np.sign(scalar.acc), np.sign(QF - QI))


def test_via_path_through_points_with_the_heuristic_velocities() -> None:
    points = np.array([[0.0, 1.0], [0.5, 0.4], [1.5, 0.9], [1.2, 1.4]])
    times = np.array([2.0, 2.6, 3.5, 4.2])  # not starting at 0: the path starts at 0
    path = ViaPath.through(points, times)
    assert path.duration == pytest.approx(2.2)
    q, qd, qdd = path.evaluate(times - times[0])
    np.testing.assert_allclose(q, points, atol=1e-12)
    slopes = np.diff(points, axis=0) / np.diff(times)[:, None]
    expected = np.zeros_like(points)
    for k in (1, 2):
        same = np.sign(slopes[k - 1]) == np.sign(slopes[k])
        expected[k] = np.where(same, 0.5 * (slopes[k - 1] + slopes[k]), 0.0)
    np.testing.assert_allclose(qd, expected, atol=1e-12)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-10)
    _fd_check(path, np.array([0.1, 0.59, 0.61, 1.0, 1.49, 1.51, 2.0]))
    with pytest.raises(ValueError, match="strictly increasing"):
        ViaPath.through(points, [0.0, 1.0, 1.0, 2.0])
    with pytest.raises(ValueError, match=r"^points must have shape \(K, n\) with K >= 2"):
        ViaPath.through(points[:1], [0.0])
