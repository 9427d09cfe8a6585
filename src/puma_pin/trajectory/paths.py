"""Joint-space paths (thesis chapter 3, JPLAN): quintic, linear with parabolic blends, via
points, and a Cartesian straight line approximated by joint-space via points.

Every path has a ``duration`` (s) and ``evaluate(t) -> (q, qd, qdd)`` for a 1-D array of times,
each ``(N, n)``; before 0 and after ``duration`` it holds its end state. ``sample(dt)`` returns
``(t, q, qd, qdd)`` on a regular grid including both ends.

References
----------
J. J. Craig, *Introduction to Robotics*, 2nd ed., 1989, chapter 7 (eq. 7.3-7.20).
R. H. Taylor, "Planning and execution of straight line manipulator trajectories", IBM J. Res.
Develop. 23(4), 1979.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np
import scipy.interpolate
from numpy.typing import ArrayLike

from .._checks import FloatArray, _as_real, check_batch, check_real, check_vector

__all__ = [
    "LSPB",
    "MAX_DURATION",
    "MAX_SAMPLES",
    "Path",
    "Quintic",
    "ViaPath",
    "sample",
    "thesis_path",
]

State = tuple[FloatArray, FloatArray, FloatArray]


class Path(Protocol):
    """A joint-space path: ``duration`` and ``evaluate``."""

    @property
    def duration(self) -> float:
        """Length in time, s."""
        ...

    def evaluate(self, t: ArrayLike) -> State:
        """``(q, qd, qdd)``, each (N, n), at the (N,) times ``t``."""
        ...


def _times(t: ArrayLike) -> FloatArray:
    """Validate times: a real, finite 1-D array (N,), s."""
    arr = _as_real("t", t, "(N,)")
    if arr.ndim != 1:
        raise ValueError(f"t must be a 1-D array of times, shape (N,), got {arr.shape}")
    return check_vector("t", arr, arr.shape[0])


def _joints(name: str, x: ArrayLike) -> FloatArray:
    """Validate a joint vector of any length n: real, finite, (n,) (a scalar is taken as (1,))."""
    arr = np.atleast_1d(_as_real(name, x, "(n,)"))
    if arr.ndim != 1:
        raise ValueError(f"{name} must have shape (n,), got {arr.shape}")
    return check_vector(name, arr, arr.shape[0])


def _positive(name: str, x: float) -> float:
    """Validate a finite real number > 0 (not a bool), naming it."""
    return check_real(name, x, low=0.0, strict=True)


MAX_DURATION = 1.0e6
"""Longest path, s (11.6 days; an arm's moves last seconds). Far longer paths lose their shape in
floats: a quintic's ``a5 = 6 (qf - qi) / T^5`` underflows to 0 near ``T = 1e61`` s and its
polynomial then no longer reaches ``qf``."""


def _duration(name: str, x: float) -> float:
    """Validate a path duration, s: a finite real number in ``(0, MAX_DURATION]``, naming it."""
    t = _positive(name, x)
    if t > MAX_DURATION:
        raise ValueError(f"{name} must be <= MAX_DURATION = {MAX_DURATION:g} s, got {t:g} s")
    return t


MAX_SAMPLES = 10_000_000
"""Most intervals :func:`sample` makes (10 million: 10^4 s at 1 ms, a few GB of arrays)."""


def sample(path: Path, dt: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(t, q, qd, qdd)`` on ``t = 0, dt, 2 dt, ..., duration`` (the end included).

    Parameters
    ----------
    path : Quintic, LSPB, ViaPath or StraightLine
        Any path (a ``duration`` and ``evaluate(t)``).
    dt : float, s
        Step, > 0; rounded so that a whole number of steps spans the duration.

    Returns
    -------
    t : (N,) float ndarray, s
        The grid, ``t[0] = 0`` and ``t[-1] = duration``.
    q, qd, qdd : (N, n) float ndarray
        Joint angles (rad), rates (rad/s) and accelerations (rad/s^2) at ``t``.

    Raises
    ------
    ValueError
        If ``dt`` is not > 0, or so small that the grid has more than ``MAX_SAMPLES``
        intervals.
    """
    step = _positive("dt", dt)
    ratio = path.duration / step
    if not ratio <= MAX_SAMPLES:
        raise ValueError(
            f"dt = {step:g} s cuts the {path.duration:g} s path into {ratio:.3g} intervals, more "
            f"than MAX_SAMPLES = {MAX_SAMPLES}"
        )
    steps = max(1, round(ratio))
    t = np.linspace(0.0, path.duration, steps + 1)
    return (t, *path.evaluate(t))


@dataclass(frozen=True)
class Quintic:
    """Quintic polynomial per joint between two states (thesis equations 3.1-3.2, JPLAN).

    ``q(t) = a0 + a1 t + ... + a5 t^5`` with ``a0 = qi, a1 = vi, a2 = ai / 2`` and
    ``a3 = (20 qf - 20 qi - (8 vf + 12 vi) T - (3 ai - af) T^2) / (2 T^3)``,
    ``a4 = (30 qi - 30 qf + (14 vf + 16 vi) T + (3 ai - 2 af) T^2) / (2 T^4)``,
    ``a5 = (12 qf - 12 qi - (6 vf + 6 vi) T - (ai - af) T^2) / (2 T^5)``.

    >>> path = Quintic.between(np.full(6, 0.1), np.full(6, 1.1), 0.5)
    >>> q, qd, qdd = path.evaluate(np.array([0.25]))
    >>> round(float(q[0, 0]), 12), round(float(qdd[0, 0]), 9)
    (0.6, 0.0)
    """

    coefficients: FloatArray  # (6, n): a0..a5 per joint
    duration: float

    @classmethod
    def between(
        cls,
        qi: ArrayLike,
        qf: ArrayLike,
        duration: float,
        vi: ArrayLike | None = None,
        vf: ArrayLike | None = None,
        ai: ArrayLike | None = None,
        af: ArrayLike | None = None,
    ) -> Quintic:
        """From end positions (n,), optional end velocities and accelerations (default 0).

        Parameters
        ----------
        qi, qf : (n,) float, rad
            Start and end positions.
        duration : float, s
            The move's duration ``T``.
        vi, vf : (n,) float, rad/s, optional
            Start and end velocities; default 0.
        ai, af : (n,) float, rad/s^2, optional
            Start and end accelerations; default 0.

        Returns
        -------
        Quintic
            The path; at rest (``qi`` or ``qf``) before 0 and after ``duration``.

        Raises
        ------
        ValueError
            Naming the argument: ``duration`` must be in ``(0, MAX_DURATION]`` and
            long enough for the end states that every coefficient of ``q``, ``qd`` and ``qdd``
            is finite (for a 1 rad move at rest, about 1e-61 s: ``a5 = 6 / T^5``).
        """
        t = _duration("duration", duration)
        q0 = _joints("qi", qi)
        n = q0.shape[0]
        q1 = check_vector("qf", qf, n)
        zero = np.zeros(n)
        v0 = zero if vi is None else check_vector("vi", vi, n)
        v1 = zero if vf is None else check_vector("vf", vf, n)
        c0 = zero if ai is None else check_vector("ai", ai, n)
        c1 = zero if af is None else check_vector("af", af, n)
        t = np.float64(t)  # a NumPy scalar: t**5 overflows to inf, a float would raise
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            a3 = (20 * q1 - 20 * q0 - (8 * v1 + 12 * v0) * t - (3 * c0 - c1) * t**2) / (2 * t**3)
            a4 = (30 * q0 - 30 * q1 + (14 * v1 + 16 * v0) * t + (3 * c0 - 2 * c1) * t**2) / (
                2 * t**4
            )
            a5 = (12 * q1 - 12 * q0 - (6 * v1 + 6 * v0) * t - (c0 - c1) * t**2) / (2 * t**5)
            a = np.array([q0, v0, c0 / 2, a3, a4, a5])
            # the coefficients of q, qd and qdd (up to 20 a5) must all be finite
            derived = a * np.array([1.0, 1.0, 2.0, 6.0, 12.0, 20.0])[:, None]
        if not np.all(np.isfinite(derived)):
            raise ValueError(
                f"duration {t:g} s is too short for these end states (qi, qf, vi, vf, ai, af), or "
                "they are too far apart: the quintic's coefficients are not finite"
            )
        return cls(a, float(t))

    def evaluate(self, t: ArrayLike) -> State:
        """The path's state at given times; at rest beyond the ends.

        Parameters
        ----------
        t : (N,) float, s
            Times, a 1-D array.

        Returns
        -------
        q, qd, qdd : (N, n) float ndarray
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        """
        raw = _times(t)
        return _at_rest_outside(
            raw, self.duration, *self.polynomial(np.clip(raw, 0.0, self.duration))
        )

    def polynomial(self, t: FloatArray) -> State:
        """The polynomial and its derivatives at times ``t``, no clipping (unchecked).

        Parameters
        ----------
        t : (N,) float ndarray, s
            Times; outside ``[0, duration]`` the polynomial is extrapolated.

        Returns
        -------
        q, qd, qdd : (N, n) float ndarray
            ``q(t)`` (rad) and its first two derivatives.
        """
        tt = t[:, None]
        a = self.coefficients
        q = a[0] + tt * (a[1] + tt * (a[2] + tt * (a[3] + tt * (a[4] + tt * a[5]))))
        qd = a[1] + tt * (2 * a[2] + tt * (3 * a[3] + tt * (4 * a[4] + tt * 5 * a[5])))
        qdd = 2 * a[2] + tt * (6 * a[3] + tt * (12 * a[4] + tt * 20 * a[5]))
        return q, qd, qdd


def _at_rest_outside(
    t: FloatArray, duration: float, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> State:
    """Zero velocity and acceleration at times before 0 or after ``duration``."""
    outside = ((t < 0.0) | (t > duration))[:, None]
    return q, np.where(outside, 0.0, qd), np.where(outside, 0.0, qdd)


@dataclass(frozen=True)
class LSPB:
    """Linear segment with parabolic blends per joint, at rest at both ends (thesis 3.3-3.7).

    Blend time ``tb = T/2 - sqrt(acc^2 T^2 - 4 acc |qf - qi|) / (2 acc)``; it exists only if
    ``acc >= 4 |qf - qi| / T^2``. Symmetric about the midpoint in time.
    """

    qi: FloatArray
    qf: FloatArray
    duration: float
    acc: FloatArray  # (n,) signed blend accelerations
    tb: FloatArray  # (n,) blend times

    @classmethod
    def between(cls, qi: ArrayLike, qf: ArrayLike, duration: float, acc: ArrayLike) -> LSPB:
        """From end positions (n,), duration (s) and blend acceleration magnitudes (n,) or scalar.

        Parameters
        ----------
        qi, qf : (n,) float, rad
            Start and end positions.
        duration : float, s
            The move's duration ``T``.
        acc : float or (n,) float, rad/s^2
            Blend acceleration magnitudes, at least ``4 |qf - qi| / T^2`` per joint.

        Returns
        -------
        LSPB
            The path, at rest at both ends.

        Raises
        ------
        ValueError
            Naming the argument: a ``duration`` outside ``(0, MAX_DURATION]`` or
            too short for the move, or the joint whose acceleration is too small for the
            duration.
        """
        t = _duration("duration", duration)
        q0 = _joints("qi", qi)
        n = q0.shape[0]
        q1 = check_vector("qf", qf, n)
        raw = _as_real("acc", acc, f"() or ({n},)")
        if raw.shape not in ((), (n,)):
            raise ValueError(f"acc must be a scalar or have shape ({n},), got {raw.shape}")
        a = np.broadcast_to(raw, (n,)).copy()
        if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
            raise ValueError(f"acc must be finite and > 0, got {a.tolist()}")
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            h = np.abs(q1 - q0)
            need = 4.0 * h / t / t
            # tb = T/2 (1 - sqrt(1 - x)), x = need / acc, in the form that loses no digits when
            # x is small (a large acc): 2 |qf - qi| / (acc T (1 + sqrt(1 - x))), rounded once
            # from normal numbers even where tb is subnormal (acc = 1e308, T = MAX_DURATION:
            # tb ~ 1e-314 s, still to 5e-10 relative)
            x = np.minimum(need / a, 1.0)
            tb = (2.0 * h / t) / a / (1.0 + np.sqrt(1.0 - x))
        for j in range(n):
            if not np.isfinite(need[j]):
                raise ValueError(
                    f"duration {t:g} s is too short to move joint {j} by {h[j]:g} rad "
                    "(4 |qf - qi| / T^2 is not finite)"
                )
            if a[j] < need[j] * (1.0 - 1e-12):
                raise ValueError(
                    f"acc of joint {j} must be >= 4 |qf - qi| / T^2 = {need[j]:.6g} rad/s^2 for a "
                    f"blend to exist (eq. 3.6), got {a[j]:.6g}"
                )
        return cls(q0, q1, t, np.sign(q1 - q0) * a, tb)

    def evaluate(self, t: ArrayLike) -> State:
        """The path's state at given times; at rest beyond the ends.

        Parameters
        ----------
        t : (N,) float, s
            Times, a 1-D array.

        Returns
        -------
        q, qd, qdd : (N, n) float ndarray
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        """
        raw = _times(t)
        tt = np.clip(raw, 0.0, self.duration)[:, None]
        tf, tb, a, q0, q1 = self.duration, self.tb, self.acc, self.qi, self.qf
        v = a * tb  # cruise velocity
        qb = q0 + 0.5 * a * tb**2
        first, last = tt < tb, tt >= tf - tb  # >=: at rest at tf even if tb << ulp(tf)
        cruise = qb + v * (tt - tb)
        with np.errstate(over="ignore"):  # a blend's formula off its blend (a huge acc)
            q = np.where(
                first, q0 + 0.5 * a * tt**2, np.where(last, q1 - 0.5 * a * (tf - tt) ** 2, cruise)
            )
            qd = np.where(first, a * tt, np.where(last, a * (tf - tt), v))
        qdd = np.where(first, a, np.where(last, -a, 0.0))
        return _at_rest_outside(raw, tf, q, qd, qdd)


@dataclass(frozen=True)
class ViaPath:
    """Quintic segments through via points, continuous in position, velocity and acceleration.

    Velocities at interior points follow Craig's heuristic (eq. 7.11): the mean of the adjacent
    segments' average slopes where they have the same sign, else 0; accelerations at via points
    are 0; the path starts and ends at rest.
    """

    segments: tuple[Quintic, ...]
    times: FloatArray  # (K,) knot times, s

    @classmethod
    def through(cls, points: ArrayLike, times: ArrayLike) -> ViaPath:
        """Path through ``points`` (K, n) at increasing ``times`` (K,), K >= 2.

        Parameters
        ----------
        points : (K, n) float, rad
            The via points, start and end included.
        times : (K,) float, s
            When the path passes each point, strictly increasing; shifted to start at 0.

        Returns
        -------
        ViaPath
            K - 1 quintic segments, at rest at both ends.

        Raises
        ------
        TypeError, ValueError
            Naming ``points`` or ``times``: shapes, non-finite entries, times not increasing or
            spanning more than ``MAX_DURATION``, or a segment too short for its move.
        """
        p = _as_real("points", points, "(K, n)")
        if p.ndim != 2 or p.shape[0] < 2 or p.shape[1] < 1:
            raise ValueError(f"points must have shape (K, n) with K >= 2, n >= 1, got {p.shape}")
        p = check_batch("points", p, p.shape[1])
        tk = check_vector("times", times, p.shape[0])
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            dts = np.diff(tk)
            slopes = np.diff(p, axis=0) / dts[:, None]
            span = float(tk[-1] - tk[0])
        if np.any(dts <= 0.0):
            raise ValueError("times must be strictly increasing")
        _duration("times[-1] - times[0]", span)  # also: the span is finite
        if not np.all(np.isfinite(slopes)):
            raise ValueError(
                "points and times give non-finite slopes (a move of an absurd size, or times too "
                "close together)"
            )
        v = np.zeros_like(p)
        same = np.sign(slopes[:-1]) == np.sign(slopes[1:])
        v[1:-1] = np.where(same, 0.5 * (slopes[:-1] + slopes[1:]), 0.0)
        segs = []
        for k in range(len(dts)):
            try:
                segs.append(Quintic.between(p[k], p[k + 1], float(dts[k]), v[k], v[k + 1]))
            except ValueError as exc:
                raise ValueError(f"times: segment {k} ({dts[k]:g} s): {exc}") from None
        return cls(tuple(segs), tk - tk[0])

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def evaluate(self, t: ArrayLike) -> State:
        """The path's state at given times; at rest beyond the ends.

        Parameters
        ----------
        t : (N,) float, s
            Times, a 1-D array.

        Returns
        -------
        q, qd, qdd : (N, n) float ndarray
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        """
        raw = _times(t)
        tt = np.clip(raw, 0.0, self.duration)
        q, qd, qdd = (piece(tt) for piece in self._pieces)
        return _at_rest_outside(raw, self.duration, q, qd, qdd)

    @cached_property
    def _pieces(self) -> tuple[scipy.interpolate.PPoly, ...]:
        """The segments as one SciPy piecewise polynomial (its coefficients are the quintics',
        highest power first, in each segment's local time) and its first two derivatives.

        SciPy finds each time's segment and evaluates it in compiled code; the segment search
        and per-segment loop written here before took 1 ms per call on a 257-point line.
        """
        c = np.stack([seg.coefficients[::-1] for seg in self.segments], axis=1)  # (6, K-1, n)
        pp = scipy.interpolate.PPoly(c, self.times)
        return pp, pp.derivative(1), pp.derivative(2)


def thesis_path(duration: float = 0.5, start: float = 0.1, end: float = 1.1) -> Quintic:
    """The thesis study's path: every joint from 0.1 to 1.1 rad by a quintic in 0.5 s, at rest at
    both ends (thesis chapter 6).

    Parameters
    ----------
    duration : float, s
        The move's duration.
    start, end : float, rad
        Every joint's start and end angle.

    Returns
    -------
    Quintic
        The six-joint path.
    """
    first, last = check_real("start", start), check_real("end", end)
    return Quintic.between(np.full(6, first), np.full(6, last), duration)
