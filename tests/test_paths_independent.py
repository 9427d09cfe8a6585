"""Joint paths at the edges the other path tests leave out: the sampling grid when the step is
as long as the path or longer, the paths held at their ends before 0 and after the duration
(every kind, with end states that differ per joint), the end state itself (not "outside"), and
the argument checks of LSPB each with its message. Expected values are the end conditions and
the grids worked by hand."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin.trajectory.paths import LSPB, Quintic, ViaPath, sample

QI = np.array([0.1, -0.4, 0.9])
QF = np.array([1.3, 0.2, -0.5])
VI = np.array([0.5, -0.2, 0.7])
VF = np.array([-0.3, 0.6, 0.1])
T = 1.7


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
