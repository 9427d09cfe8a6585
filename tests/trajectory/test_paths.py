"""Quintic, LSPB, via-point and straight-line paths.

Joint paths checked against their boundary conditions and against their own derivatives by
finite differences (independent of the coefficient formulas), with end velocities and
accelerations that differ per joint and per end, at the blend boundary of LSPB, and through via
points whose slopes change sign.

Joint paths at the edges the other path tests leave out: the sampling grid when the step is
as long as the path or longer, the paths held at their ends before 0 and after the duration
(every kind, with end states that differ per joint), the end state itself (not "outside"), and
the argument checks of LSPB each with its message. Expected values are the end conditions and
the grids worked by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from puma_pin import LSPB, Quintic, ViaPath, sample, straight_line, thesis_path, tool_pose
from puma_pin.trajectory.paths import Path
from strategies import durations, vec


def _fd_check(path: Path, t: np.ndarray, h: float = 1e-6) -> None:
    _, qd, qdd = path.evaluate(t)
    qp, qdp, _ = path.evaluate(t + h)
    qm, qdm, _ = path.evaluate(t - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-5 * (1 + np.abs(qd).max()))
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-4 * (1 + np.abs(qdd).max()))


@given(qi=vec(2.0), qf=vec(2.0), vi=vec(1.0), vf=vec(1.0), ai=vec(3.0), af=vec(3.0), T=durations)
def test_quintic_end_conditions_and_derivatives(
    qi: np.ndarray,
    qf: np.ndarray,
    vi: np.ndarray,
    vf: np.ndarray,
    ai: np.ndarray,
    af: np.ndarray,
    T: float,
) -> None:
    path = Quintic.between(qi, qf, T, vi, vf, ai, af)
    q, qd, qdd = path.polynomial(np.array([0.0, T]))
    scale = 1 + max(np.abs([qi, qf, vi, vf, ai, af]).max(), 1.0)
    np.testing.assert_allclose(q, [qi, qf], atol=1e-9 * scale)
    np.testing.assert_allclose(qd, [vi, vf], atol=1e-8 * scale / T)
    np.testing.assert_allclose(qdd, [ai, af], atol=1e-7 * scale / T**2)
    _fd_check(path, np.linspace(0.05 * T, 0.95 * T, 7))


def test_thesis_path() -> None:
    path = thesis_path()
    t, q, qd, qdd = sample(path, 0.001)
    assert t.shape == (501,) and q.shape == qd.shape == qdd.shape == (501, 6)
    np.testing.assert_allclose(q[0], 0.1)
    np.testing.assert_allclose(q[-1], 1.1)
    np.testing.assert_allclose([qd[0], qd[-1], qdd[0], qdd[-1]], 0.0, atol=1e-9)
    # symmetric rest-to-rest quintic: peak velocity 15/8 (qf - qi) / T at the midpoint
    assert qd[250, 0] == pytest.approx(15 / 8 * 1.0 / 0.5)
    q_after, qd_after, _ = path.evaluate(np.array([-1.0, 2.0]))
    np.testing.assert_allclose(q_after, [[0.1] * 6, [1.1] * 6])
    np.testing.assert_allclose(qd_after, 0.0)


@given(qi=vec(2.0), qf=vec(2.0), T=durations, extra=st.floats(1.0, 4.0))
def test_lspb_continuity_and_symmetry(
    qi: np.ndarray, qf: np.ndarray, T: float, extra: float
) -> None:
    acc = extra * 4 * np.abs(qf - qi) / T**2 + 1e-3
    path = LSPB.between(qi, qf, T, acc)
    q, qd, _ = path.evaluate(np.array([0.0, T]))
    np.testing.assert_allclose(q, [qi, qf], atol=1e-12 * (1 + np.abs(qi).max() + np.abs(qf).max()))
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    eps = 1e-9
    for j in range(6):  # continuity at both blends: jumps no larger than the slope times 2 eps
        for tb in (float(path.tb[j]), T - float(path.tb[j])):
            (q2, qd2, _) = path.evaluate(np.array([tb - eps, tb + eps]))
            v, a = abs(float(path.acc[j] * path.tb[j])), abs(float(path.acc[j]))
            assert abs(q2[1, j] - q2[0, j]) <= 2 * eps * v + 1e-12
            assert abs(qd2[1, j] - qd2[0, j]) <= 2 * eps * a + 1e-9
    # symmetric about the midpoint: q(t) - qi = qf - q(T - t)
    t = np.linspace(0, T, 11)
    qa, _, _ = path.evaluate(t)
    qb, _, _ = path.evaluate(T - t)
    np.testing.assert_allclose(qa - qi, qf - qb, atol=1e-10 * (1 + np.abs(qf - qi).max()))


def test_lspb_rejects_too_small_acceleration() -> None:
    with pytest.raises(ValueError, match="acc of joint 2"):
        LSPB.between(np.zeros(6), np.array([0, 0, 1.0, 0, 0, 0]), 1.0, 3.9)
    with pytest.raises(ValueError, match="duration"):
        LSPB.between(np.zeros(6), np.ones(6), -1.0, 10.0)


@given(
    points=st.lists(vec(2.0), min_size=2, max_size=6),
    gaps=st.lists(st.floats(0.2, 2.0), min_size=5, max_size=5),
)
def test_via_path_passes_through_points_continuously(
    points: list[np.ndarray], gaps: list[float]
) -> None:
    p = np.array(points)
    times = np.concatenate([[0.0], np.cumsum(gaps[: len(p) - 1])])
    path = ViaPath.through(p, times)
    q, qd, _ = path.evaluate(times)
    np.testing.assert_allclose(q, p, atol=1e-9)
    np.testing.assert_allclose([qd[0], qd[-1]], 0.0, atol=1e-9)
    eps = 1e-7
    for tk in times[1:-1]:
        (qa, qda, qdda), (qb, qdb, qddb) = (
            path.evaluate(np.array([tk - eps])),
            path.evaluate(np.array([tk + eps])),
        )
        np.testing.assert_allclose(qa, qb, atol=1e-5)
        np.testing.assert_allclose(qda, qdb, atol=1e-4)
        np.testing.assert_allclose(qdda, qddb, atol=1e-2)
    _fd_check(path, times[:-1] + 0.37 * np.diff(times))


def test_via_path_rejects_bad_times() -> None:
    with pytest.raises(ValueError, match="increasing"):
        ViaPath.through(np.zeros((3, 6)), [0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="times must have shape"):
        ViaPath.through(np.zeros((3, 6)), [0.0, 1.0])


def _deviation(line: Path, a: np.ndarray, b: np.ndarray, samples: int) -> float:
    t = np.linspace(0.0, line.duration, samples)
    q = line.evaluate(t)[0]
    p = np.array([tool_pose(x)[:3, 3] for x in q])
    ab = b - a
    s = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
    return float(np.max(np.linalg.norm(p - (a + s[:, None] * ab), axis=1)))


def test_straight_line_within_bound_and_refines() -> None:
    q0 = np.array([0.2, -0.4, 2.6, 0.3, 0.7, 0.1])
    start = tool_pose(q0)
    goal = start.copy()
    goal[:3, 3] += [0.15, -0.2, 0.1]
    a, b = start[:3, 3], goal[:3, 3]
    counts = []
    for tol in (1e-2, 1e-3, 1e-4):
        line = straight_line(q0, goal, 1.0, tol)
        counts.append(len(line.knots))
        assert line.max_deviation <= tol
        # an independent dense scan finds nothing beyond the reported maximum
        assert _deviation(line, a, b, 4000) <= line.max_deviation + 1e-12
        np.testing.assert_allclose(tool_pose(line.knots[-1]), goal, atol=1e-9)
    assert counts[0] < counts[1] < counts[2]


# Bad input is refused by name (issue 9, item 6).


@pytest.mark.parametrize(
    ("dt", "error"),
    [
        (True, TypeError),
        ("0.001", TypeError),
        (math.nan, ValueError),
        (math.inf, ValueError),
        (0.0, ValueError),
        (-0.001, ValueError),
    ],
)
def test_sample_refuses_a_bad_dt(dt: object, error: type) -> None:
    with pytest.raises(error, match="dt must be"):
        sample(thesis_path(), dt)  # type: ignore[arg-type]


def test_sample_takes_numpy_scalars() -> None:
    t, q, _, _ = sample(thesis_path(), np.float32(0.1))  # type: ignore[arg-type]
    assert t.shape == (6,) and q.shape == (6, 6)


@pytest.mark.parametrize(
    ("t", "error", "match"),
    [
        (np.array([0.1, math.nan]), ValueError, "t must be finite"),
        (np.zeros((2, 2)), ValueError, r"t must be a 1-D array"),
        ("0.1", TypeError, "t must be a real array"),
        (np.array([True, False]), TypeError, "t must be a real array"),
        (np.array([0.1j]), TypeError, "t must be a real array"),
    ],
)
def test_evaluate_refuses_bad_times(t: object, error: type, match: str) -> None:
    paths: list[Path] = [
        thesis_path(),
        LSPB.between(np.zeros(6), np.ones(6), 1.0, 6.0),
        ViaPath.through(np.zeros((2, 6)), [0.0, 1.0]),
    ]
    for path in paths:
        with pytest.raises(error, match=match):
            path.evaluate(t)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"duration": True}, TypeError, "duration must be a real number"),
        ({"duration": math.nan}, ValueError, "duration must be finite"),
        ({"qi": np.full(6, math.nan)}, ValueError, "qi must be finite"),
        ({"qi": ["0"] * 6}, TypeError, "qi must be a real array"),
        ({"qi": np.zeros((2, 6))}, ValueError, r"qi must have shape \(n,\)"),
        ({"qf": np.zeros(5)}, ValueError, r"qf must have shape \(6,\)"),
        ({"qf": np.zeros(6, dtype=bool)}, TypeError, "qf must be a real array"),
        ({"vi": np.full(6, math.inf)}, ValueError, "vi must be finite"),
        ({"af": np.zeros(6, dtype=complex)}, TypeError, "af must be a real array"),
    ],
)
def test_quintic_refuses_bad_input(kwargs: dict[str, object], error: type, match: str) -> None:
    args: dict[str, object] = {"qi": np.zeros(6), "qf": np.ones(6), "duration": 1.0, **kwargs}
    with pytest.raises(error, match=match):
        Quintic.between(**args)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"acc": True}, TypeError, "acc must be a real array"),
        ({"acc": "6"}, TypeError, "acc must be a real array"),
        ({"acc": math.nan}, ValueError, "acc must be finite and > 0"),
        ({"acc": 0.0}, ValueError, "acc must be finite and > 0"),
        ({"acc": np.full(5, 6.0)}, ValueError, r"acc must be a scalar or have shape \(6,\)"),
        ({"duration": "1"}, TypeError, "duration must be a real number"),
        ({"qi": np.full(6, math.nan)}, ValueError, "qi must be finite"),
        ({"qf": [1j] * 6}, TypeError, "qf must be a real array"),
    ],
)
def test_lspb_refuses_bad_input(kwargs: dict[str, object], error: type, match: str) -> None:
    args: dict[str, object] = {
        "qi": np.zeros(6),
        "qf": np.ones(6),
        "duration": 1.0,
        "acc": 6.0,
        **kwargs,
    }
    with pytest.raises(error, match=match):
        LSPB.between(**args)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("points", "times", "error", "match"),
    [
        ([["0"] * 6, ["1"] * 6], [0.0, 1.0], TypeError, "points must be a real array"),
        (np.zeros((2, 6), dtype=bool), [0.0, 1.0], TypeError, "points must be a real array"),
        (np.array([[0.0] * 6, [math.nan] * 6]), [0.0, 1.0], ValueError, "points must be finite"),
        (np.zeros(6), [0.0, 1.0], ValueError, r"points must have shape \(K, n\)"),
        (np.zeros((1, 6)), [0.0], ValueError, "K >= 2"),
        (np.zeros((2, 0)), [0.0, 1.0], ValueError, "n >= 1"),
        (np.zeros((2, 6)), [0.0, math.nan], ValueError, "times must be finite"),
        (np.zeros((2, 6)), [False, True], TypeError, "times must be a real array"),
    ],
)
def test_via_path_refuses_bad_input(points: object, times: object, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        ViaPath.through(points, times)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"start": math.nan}, ValueError, "start must be finite"),
        ({"end": True}, TypeError, "end must be a real number"),
        ({"duration": -0.5}, ValueError, "duration must be > 0"),
    ],
)
def test_thesis_path_refuses_bad_input(kwargs: dict[str, object], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        thesis_path(**kwargs)  # type: ignore[arg-type]


# ---- finite but absurd durations, moves and accelerations -------------------------------------
Z3, O3 = np.zeros(3), np.ones(3)


@pytest.mark.parametrize("duration", [1e-300, 1e-62])
def test_quintic_refuses_a_duration_too_short_for_finite_coefficients(duration: float) -> None:
    with pytest.raises(ValueError, match=r"^duration .* s is too short for these end states"):
        Quintic.between(Z3, O3, duration)


def test_quintic_shortest_and_longest_durations_stay_exact() -> None:
    from puma_pin.trajectory.paths import MAX_DURATION

    for duration in (1e-60, MAX_DURATION):  # finite coefficients, and the path is still right
        path = Quintic.between(Z3, O3, duration)
        assert np.all(np.isfinite(path.coefficients))
        q, _, _ = path.evaluate(np.array([duration / 3, duration]))
        np.testing.assert_allclose(q[:, 0], [10 / 27 - 15 / 81 + 6 / 243, 1.0], rtol=1e-12)
    for too_long in (np.nextafter(MAX_DURATION, math.inf), 1e100, 1e308):
        with pytest.raises(ValueError, match=r"^duration must be <= MAX_DURATION = 1e\+06 s"):
            Quintic.between(Z3, O3, too_long)
    with pytest.raises(ValueError, match=r"or they are too far apart"):
        thesis_path(start=1e308, end=-1e308)  # a move of 2e308 rad overflows


def test_lspb_refuses_absurd_durations_and_accelerations() -> None:
    with pytest.raises(ValueError, match=r"^duration 1e-300 s is too short to move joint 0"):
        LSPB.between(Z3, O3, 1e-300, 1.0)
    for acc in (1e308, 1e20, 1e14):  # blends far shorter than an ulp of the duration: still a
        # path at rest at both ends, at 2 rad/s in between
        path = LSPB.between(Z3, O3, 0.5, acc)
        q, qd, qdd = path.evaluate(np.array([0.0, 0.25, 0.5]))
        np.testing.assert_allclose(q[:, 0], [0.0, 0.5, 1.0], atol=1e-12)
        np.testing.assert_allclose(qd[:, 0], [0.0, 2.0, 0.0], atol=1e-9)
        assert qdd[0, 0] == acc and np.all(np.isfinite(qdd))
    # the extreme: the largest acc on the longest path, its blend time subnormal (1e-314 s)
    path = LSPB.between(Z3, O3, 1e6, 1.7e308)
    assert 0.0 < path.tb[0] < 1e-300
    q, qd, _ = path.evaluate(np.array([0.0, 5e5, 1e6]))
    np.testing.assert_allclose(q[:, 0], [0.0, 0.5, 1.0], atol=1e-9)
    np.testing.assert_allclose(qd[:, 0], [0.0, 1e-6, 0.0], rtol=1e-9, atol=1e-15)
    still = LSPB.between(Z3, Z3, 1e-300, 1e308)  # no move: nothing to blend, at rest throughout
    assert np.all(np.isfinite(still.tb)) and np.all(still.evaluate([0.0])[1] == 0.0)


@pytest.mark.parametrize(
    ("points", "times", "match"),
    [
        ([[0.0], [1e308], [-1e308]], [0.0, 1.0, 2.0], r"^points and times give non-finite slopes"),
        ([[0.0], [1.0]], [0.0, 1e-300], r"^times: segment 0 \(1e-300 s\): duration"),
        ([[0.0], [1.0]], [-1e308, 1e308], r"^times\[-1\] - times\[0\] must be finite"),
        ([[0.0], [1.0]], [0.0, 1e7], r"^times\[-1\] - times\[0\] must be <= MAX_DURATION"),
    ],
)
def test_via_path_refuses_absurd_points_and_times(
    points: object, times: object, match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        ViaPath.through(points, times)  # type: ignore[arg-type]


def test_sample_refuses_a_grid_too_fine_and_straight_line_a_duration_too_short() -> None:
    with pytest.raises(ValueError, match=r"^dt = 1e-300 s cuts the 0\.5 s path into 5e\+299"):
        sample(thesis_path(), 1e-300)
    t, q, _, _ = sample(thesis_path(), 1e308)  # longer than the path: its two ends
    assert t.tolist() == [0.0, 0.5] and np.all(np.isfinite(q))
    q0 = np.full(6, 0.3)
    with pytest.raises(ValueError, match=r"^duration 1e-300 s with 2 via points: times"):
        straight_line(q0, tool_pose(q0 + 0.2), 1e-300, 1e-3)


# --- Joint paths checked against their boundary conditions and against their own derivatives by
# finite differences (independent of the coefficient formulas), with end velocities and
# accelerations that differ per joint and per end, at the blend boundary of LSPB, and through via
# points whose slopes change sign.


QI = np.array([0.1, -0.4, 0.9])
QF = np.array([1.3, 0.2, -0.5])
VI = np.array([0.5, -0.2, 0.7])
VF = np.array([-0.3, 0.6, 0.1])
AI = np.array([1.1, -0.9, 0.4])
AF = np.array([-0.6, 0.8, 1.5])
T = 1.7


def _fd_agrees(path: object, t: np.ndarray) -> None:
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
    _fd_agrees(path, np.linspace(0.01, T - 0.01, 13))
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
    _fd_agrees(path, np.array([0.05, 0.5, 0.85, 1.2, 1.6]))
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
    _fd_agrees(path, np.array([0.1, 0.59, 0.61, 1.0, 1.49, 1.51, 2.0]))
    with pytest.raises(ValueError, match="strictly increasing"):
        ViaPath.through(points, [0.0, 1.0, 1.0, 2.0])
    with pytest.raises(ValueError, match=r"^points must have shape \(K, n\) with K >= 2"):
        ViaPath.through(points[:1], [0.0])


# --- Joint paths at the edges the other path tests leave out: the sampling grid when the step is
# as long as the path or longer, the paths held at their ends before 0 and after the duration
# (every kind, with end states that differ per joint), the end state itself (not "outside"), and
# the argument checks of LSPB each with its message. Expected values are the end conditions and the
# grids worked by hand.


@pytest.mark.parametrize(
    ("dt", "count"),
    [(T, 2), (3.0 * T, 2), (0.74 * T, 2), (0.6 * T, 3), (T / 2.6, 4), (T / 10, 11)],
)
def test_sample_grid_by_hand(dt: float, count: int) -> None:
    """``round(T / dt)`` steps, at least one: a step as long as the path or longer gives the
    two ends only."""
    path = Quintic.between(QI, QF, T, VI, VF)
    t, q, qd, qdd = sample(path, dt)
    np.testing.assert_allclose(t, np.linspace(0.0, T, count), atol=1e-15)
    assert t[0] == 0.0 and t[-1] == T
    for got, want in zip((q, qd, qdd), path.evaluate(t), strict=True):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_allclose(q[[0, -1]], [QI, QF], atol=1e-12)
    np.testing.assert_allclose(qd[[0, -1]], [VI, VF], atol=1e-12)  # the ends are inside


def _paths() -> dict[str, object]:
    return {
        "quintic": Quintic.between(QI, QF, T, VI, VF),
        "lspb": LSPB.between(QI, QF, T, np.array([3.0, 5.0, 4.0])),
        "via": ViaPath.through(np.array([QI, (QI + 2 * QF) / 3, QF]), np.array([0.0, 0.6, T])),
    }


@pytest.mark.parametrize("kind", ["quintic", "lspb", "via"])
def test_every_path_holds_its_ends_outside(kind: str) -> None:
    path = _paths()[kind]
    q, qd, qdd = path.evaluate(np.array([-0.9, -1e-9, T + 1e-9, T + 2.0]))  # type: ignore[attr-defined]
    np.testing.assert_allclose(q, [QI, QI, QF, QF], atol=1e-8)
    np.testing.assert_array_equal(q[0], q[1])  # held: the same state however far before
    np.testing.assert_array_equal(q[2], q[3])
    np.testing.assert_array_equal(qd, np.zeros((4, 3)))
    np.testing.assert_array_equal(qdd, np.zeros((4, 3)))
    inside = path.evaluate(np.array([0.0, T]))  # type: ignore[attr-defined]
    np.testing.assert_allclose(inside[0], [QI, QF], atol=1e-12)


def test_lspb_at_its_ends_and_in_its_blends() -> None:
    acc = np.array([3.0, 5.0, 4.0])
    path = LSPB.between(QI, QF, T, acc)
    a = np.sign(QF - QI) * acc
    tb = path.tb
    # inside the first blend q = qi + a t^2 / 2, in the last q = qf - a (T - t)^2 / 2
    t = np.array([0.0, 0.5 * tb.min(), T - 0.5 * tb.min(), T])
    q, qd, qdd = path.evaluate(t)
    np.testing.assert_allclose(q[1], QI + 0.5 * a * t[1] ** 2, atol=1e-14)
    np.testing.assert_allclose(q[2], QF - 0.5 * a * (T - t[2]) ** 2, atol=1e-14)
    np.testing.assert_allclose(qd[1], a * t[1], atol=1e-14)
    np.testing.assert_allclose(qdd[[1, 2]], [a, -a], atol=0.0)
    np.testing.assert_allclose(q[[0, 3]], [QI, QF], atol=1e-14)


def test_lspb_refuses_each_acceleration_argument_by_name() -> None:
    with pytest.raises(TypeError, match=r"^acc must be a real array of shape \(\) or \(3,\)"):
        LSPB.between(QI, QF, T, "fast")
    with pytest.raises(TypeError, match=r"^acc must be a real array of shape \(\) or \(3,\)"):
        LSPB.between(QI, QF, T, [1j, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"^acc must be a scalar or have shape \(3,\), got \(2,"):
        LSPB.between(QI, QF, T, [[5.0], [5.0]])
    with pytest.raises(ValueError, match=r"^acc must be finite and > 0, got \[5.0, nan, 5.0\]$"):
        LSPB.between(QI, QF, T, [5.0, np.nan, 5.0])
    with pytest.raises(ValueError, match=r"^qf must have shape \(3,\), got \(2,\)$"):
        LSPB.between(QI, QF[:2], T, 5.0)
    with pytest.raises(ValueError, match=r"^qi must have shape \(n,\), got \(1, 3\)$"):
        LSPB.between([QI], QF, T, 5.0)
    with pytest.raises(ValueError, match=r"^duration must be > 0, got 0$"):
        LSPB.between(QI, QF, 0.0, 5.0)


@pytest.mark.parametrize("kind", ["quintic", "lspb"])
def test_start_positions_of_any_length_are_checked_by_name(kind: str) -> None:
    def make(qi: object, qf: object = (1.0,)) -> object:
        if kind == "quintic":
            return Quintic.between(qi, qf, T)  # type: ignore[arg-type]
        return LSPB.between(qi, qf, T, 5.0)  # type: ignore[arg-type]

    with pytest.raises(TypeError, match=r"^qi must be a real array of shape \(n,\), got a string"):
        make("0.1")
    with pytest.raises(
        TypeError, match=r"^qi must be a real array of shape \(n,\), got dtype bool"
    ):
        make([True, False])
    with pytest.raises(ValueError, match=r"^qi must be finite, got \[0.1, inf\]$"):
        make([0.1, np.inf])
    with pytest.raises(ValueError, match=r"^qf must have shape \(2,\), got \(1,\)$"):
        make([0.1, 0.2])
    with pytest.raises(ValueError, match=r"^qf must have shape \(1,\), got \(\)$"):
        make(0.1, 1.0)  # only the start is taken as one joint
    one = make(0.25)  # a scalar is one joint
    q = one.evaluate(np.array([0.0, T]))[0]  # type: ignore[attr-defined]
    np.testing.assert_allclose(q, [[0.25], [1.0]], atol=1e-12)


def test_a_via_path_of_one_joint() -> None:
    """n = 1 is allowed (n >= 1); K = 2 points is the smallest path."""
    path = ViaPath.through([[0.2], [0.9]], [0.0, 1.5])
    q, qd, _ = path.evaluate(np.array([0.0, 0.75, 1.5]))
    np.testing.assert_allclose(q[:, 0], [0.2, 0.55, 0.9], atol=1e-12)
    np.testing.assert_allclose(qd[[0, 2], 0], [0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match=r"^points must have shape \(K, n\) with K >= 2, n >= 1"):
        ViaPath.through(np.zeros((2, 0)), [0.0, 1.0])
