"""The closed-loop engine: N arms, each its own plant and controller, in lockstep.

This is the one loop of the simulator; :func:`~.simulate.simulate` is its one-arm case and
:func:`~.batch.simulate_batch` its many-arm front. The plant is an
:class:`~puma_pin.dynamics.arms.Arms` (row i stepped with arm i's dynamics), the controller an
:class:`~puma_pin.control.base.ArrayController` of N arms (its law over rows) or, for any other
controller, :class:`Looped` (one controller object per arm).

Time runs ``t_k = k dt``, ``k = 0..S``. At every control instant (every ``m = period / dt``
plant steps) the controller sees the sensed state and the reference at ``t_k``; the held torque
``tau[k]`` acts over ``[t_k, t_k+1)``, ``qdd[k]`` is the plant's acceleration at ``t_k`` under
it, and the controller is told the acceleration of the step before (zeros at ``t_0``).

An arm whose state leaves the divergence bound (checked after each control period) or whose
dynamics fail (a mass matrix not positive definite, a non-finite result) stops there: its state,
time and joint are kept, and the other arms go on unchanged (each row is computed from its own
arm only). Nothing here validates: the fronts do, once.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from .._checks import FloatArray
from ..control.base import ArrayController, Controller, ControllerState, Reference, Sensed
from ..dynamics.arms import Arms
from ..dynamics.interface import DynamicsError
from .hold import holder, whole_run
from .integrators import INTEGRATORS

__all__ = ["STATUS", "Looped", "Mixed", "Trace", "as_array_controller", "divergence", "run"]

STATUS = ("ran to the end", "left the divergence bound", "its dynamics failed")
"""What each arm's ``status`` code means (0, 1, 2)."""

_FAILURES = (DynamicsError, np.linalg.LinAlgError, FloatingPointError, ValueError)

NDArray = np.ndarray[Any, Any]


class Looped:
    """Controllers of any kind as one controller of N arms: each arm's own object, in turn.

    The engine's fallback for a controller class without a law over rows (a user's, say); the
    numbers are the objects' own.
    """

    def __init__(self, controllers: Sequence[Controller]) -> None:
        self.parts = list(controllers)
        c0 = self.parts[0]
        self.name, self.n, self.period = c0.name, c0.n, c0.period
        self.record_names = tuple(c0.record_names)
        self.arms = len(self.parts)

    def step(self, sensed: Sensed, ref: Reference, t: float = 0.0) -> FloatArray:
        return np.array(
            [
                c.update(t, Sensed(*(x[i] for x in sensed)), Reference(*(x[i] for x in ref)))
                for i, c in enumerate(self.parts)
            ]
        )

    def record_rows(self) -> FloatArray:
        return np.array([c.record() for c in self.parts]).reshape(self.arms, -1)

    def begin_trial(self) -> None:
        for c in self.parts:
            c.begin_trial()

    def take(self, index: NDArray) -> Looped:
        return Looped([self.parts[i] for i in index])

    def put(self, index: NDArray, part: Looped) -> None:
        for i, c in zip(index, part.parts, strict=True):
            self.parts[i] = c

    def arm(self, i: int) -> ControllerState:
        return self.parts[i].snapshot()

    def save(self) -> list[ControllerState]:
        return [c.snapshot() for c in self.parts]

    def load(self, saved: list[ControllerState]) -> None:
        for c, s in zip(self.parts, saved, strict=True):
            c.restore(s)


class Mixed:
    """Controllers of several kinds as one controller of N arms: each part (an
    :class:`~puma_pin.control.base.ArrayController` of some arms, or :class:`Looped`) steps its
    own arms' rows. The plant's arms are then one batch whatever their controllers. Records
    are padded with NaN to the widest part's; each part's law time is kept in ``seconds``."""

    def __init__(
        self,
        parts: Sequence[Any],
        index: Sequence[NDArray],
        labels: Sequence[Any] | None = None,
        seconds: dict[Any, float] | None = None,
    ) -> None:
        self.parts, self.index = list(parts), [np.asarray(i) for i in index]
        self.labels = list(range(len(self.parts))) if labels is None else list(labels)
        self.arms = sum(len(i) for i in self.index)
        p0 = self.parts[0]
        self.name, self.n, self.period = "mixed", p0.n, p0.period
        width = max(len(p.record_names) for p in self.parts)
        self.record_names = tuple(f"record{j}" for j in range(width))
        self.seconds = dict.fromkeys(self.labels, 0.0) if seconds is None else seconds
        """Label -> wall-clock time in that part's law, s (shared by :meth:`take`'s parts)."""

    def step(self, sensed: Sensed, ref: Reference, t: float = 0.0) -> FloatArray:
        if len(self.parts) == 1:  # one kind of law on every row: no rows to pick
            part, tick = self.parts[0], time.perf_counter()
            out: FloatArray = (
                part.step(sensed, ref, t) if isinstance(part, Looped) else part.step(sensed, ref)
            )
            self.seconds[self.labels[0]] += time.perf_counter() - tick
            return out
        tau = np.empty((self.arms, self.n))
        for part, idx, label in zip(self.parts, self.index, self.labels, strict=True):
            s = Sensed(*(x[idx] for x in sensed))
            r = Reference(*(x[idx] for x in ref))
            tick = time.perf_counter()
            tau[idx] = part.step(s, r, t) if isinstance(part, Looped) else part.step(s, r)
            self.seconds[label] += time.perf_counter() - tick
        return tau

    def record_rows(self) -> FloatArray:
        if len(self.parts) == 1:
            rows: FloatArray = self.parts[0].record_rows()
            return rows
        out = np.full((self.arms, len(self.record_names)), np.nan)
        for part, idx in zip(self.parts, self.index, strict=True):
            rows = part.record_rows()
            out[idx, : rows.shape[1]] = rows
        return out

    def begin_trial(self) -> None:
        for part in self.parts:
            part.begin_trial()

    def _where(self, i: int) -> tuple[int, int]:
        for j, idx in enumerate(self.index):
            hit = np.flatnonzero(idx == i)
            if len(hit):
                return j, int(hit[0])
        raise IndexError(f"no arm {i}")

    def take(self, index: Sequence[int] | NDArray) -> Mixed:
        parts, where, labels = [], [], []
        new = {int(i): pos for pos, i in enumerate(index)}
        for part, idx, label in zip(self.parts, self.index, self.labels, strict=True):
            local = [k for k, i in enumerate(idx) if int(i) in new]
            if local:
                parts.append(part.take(np.array(local)))
                where.append(np.array([new[int(idx[k])] for k in local]))
                labels.append(label)
        return Mixed(parts, where, labels, self.seconds)

    def put(self, index: Sequence[int] | NDArray, part: Mixed) -> None:
        for sub, idx in zip(part.parts, part.index, strict=True):
            arms = [self._where(int(index[k])) for k in idx]
            j = arms[0][0]
            self.parts[j].put(np.array([a[1] for a in arms]), sub)

    def arm(self, i: int) -> ControllerState:
        j, k = self._where(i)
        out: ControllerState = self.parts[j].arm(k)
        return out

    def save(self) -> list[Any]:
        return [p.save() for p in self.parts]

    def load(self, saved: list[Any]) -> None:
        for p, s in zip(self.parts, saved, strict=True):
            p.load(s)


def as_array_controller(controllers: Sequence[Controller]) -> Any:
    """One controller of N arms from N controllers (of one class with a law over rows:
    :meth:`~puma_pin.control.base.ArrayController.stack`, else :class:`Looped`)."""
    c0 = controllers[0]
    if isinstance(c0, ArrayController) and all(type(c) is type(c0) for c in controllers):
        if len(controllers) == 1:
            return c0
        return type(c0).stack(controllers)
    return Looped(controllers)


@dataclass
class Trace:
    """What :func:`run` records, per arm.

    ================ ============== ======================================================
    field            shape          meaning
    ================ ============== ======================================================
    t                (S+1,)         s
    q, qd, qdd, tau  (N, S+1, n)    time series (``keep``), else ``None``: views of one
                                    array laid out time first (the lockstep's order)
    q_d, qd_d, qdd_d (S+1, n)       the reference
    record           (N, K, m)      the controller's record after each update
    max_e, sq_e      (N, n)         ``max |e|`` and ``sum e^2`` over the samples recorded
    samples          (N,)           how many samples each arm recorded
    final_e          (N, n)         ``q_d - q`` at the end (or where the arm stopped)
    q_end, qd_end    (N, n)         the state at the end (or where the arm stopped)
    status           (N,)           :data:`STATUS` code
    stop_t           (N,)           s, when each arm stopped (the run's end for status 0)
    joint            (N,)           the joint (0-based) that diverged, -1 for none
    message          N str          why each arm stopped ("" for none)
    ================ ============== ======================================================
    """

    t: FloatArray
    q: FloatArray | None
    qd: FloatArray | None
    qdd: FloatArray | None
    tau: FloatArray | None
    q_d: FloatArray
    qd_d: FloatArray
    qdd_d: FloatArray
    record: FloatArray
    max_e: FloatArray
    sq_e: FloatArray
    samples: NDArray
    final_e: FloatArray
    q_end: FloatArray
    qd_end: FloatArray
    status: NDArray
    stop_t: FloatArray
    joint: NDArray
    message: list[str]
    steps_per_update: int


def divergence(t: float, q: FloatArray, qd: FloatArray, bound: float) -> tuple[int, str]:
    """The offending joint (0-based) of a diverged state and the message saying so: the first
    joint whose state is not finite or outside ``bound``, else the fastest."""
    bad = ~(np.isfinite(q) & np.isfinite(qd) & (np.abs(q) < bound) & (np.abs(qd) < bound))
    joint = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(qd)))
    what = (
        "is not finite"
        if not (np.isfinite(q[joint]) and np.isfinite(qd[joint]))
        else f"left |q|, |qd| < {bound:g} (q = {q[joint]:.4g} rad, qd = {qd[joint]:.4g} rad/s)"
    )
    return joint, f"simulation diverged at t = {t:.4f} s: joint {joint + 1}'s state {what}"


def run(
    plant: Arms,
    controller: Any,
    t: FloatArray,
    reference: tuple[FloatArray, FloatArray, FloatArray],
    steps_per_update: int,
    *,
    dt: float,
    integrator: str = "thesis",
    q0: FloatArray | None = None,
    qd0: FloatArray | None = None,
    torque_limit: FloatArray | None = None,
    encoder_resolution: float = 0.0,
    differenced: bool = False,
    bound: float = 1.0e3,
    keep: bool = True,
    progress: Callable[[float], None] | None = None,
) -> Trace:
    """Run N arms (``plant.arms == controller.arms``) over the time grid ``t`` (S+1,) on the
    shared ``reference`` (q_d, qd_d, qdd_d), each (S+1, n); the controller (mutated: its state
    learns) is updated every ``steps_per_update`` plant steps. ``q0``, ``qd0`` (N, n) default
    to the reference's start. Validated by the caller."""
    n_arms, n = plant.arms, plant.n
    steps, m = len(t) - 1, steps_per_update
    updates = (steps + m - 1) // m
    q_d, qd_d, qdd_d = reference
    q = np.repeat(q_d[:1], n_arms, axis=0) if q0 is None else q0.copy()
    qd = np.repeat(qd_d[:1], n_arms, axis=0) if qd0 is None else qd0.copy()
    # (4, N, S+1, n), laid out time first: the arms step in lockstep, so each step's rows of
    # every arm are written side by side (arm first, a step's rows lie a whole run apart)
    out = np.zeros((4, steps + 1, n_arms, n) if keep else (4, 0, 0, n)).transpose(0, 2, 1, 3)
    out_q, out_qd, out_qdd, out_tau = out  # the hold writes its steps into them
    record = np.zeros((n_arms, updates, len(controller.record_names)))
    max_e, sq_e = np.zeros((n_arms, n)), np.zeros((n_arms, n))
    samples = np.zeros(n_arms, dtype=np.int64)
    final_e, q_end, qd_end = (np.zeros((n_arms, n)) for _ in range(3))
    status = np.zeros(n_arms, dtype=np.int64)
    stop_t = np.full(n_arms, t[-1])
    joint = np.full(n_arms, -1, dtype=np.int64)
    message = [""] * n_arms

    step = INTEGRATORS[integrator]
    bound2 = bound * bound
    res = encoder_resolution
    exact = res == 0.0 and not differenced
    every = max(1, updates // 100)
    period = m * dt

    live = np.arange(n_arms)  # the arms still running
    full_ctrl = controller
    timed = isinstance(controller, (Looped, Mixed))
    ctrl = controller
    controller.begin_trial()
    qdd_last = np.zeros((n_arms, n))
    q_prev: FloatArray | None = None
    tau = np.zeros((n_arms, n))

    def stop(bad: NDArray, code: int, t_stop: float, why: str, k_done: int) -> NDArray:
        """Take the live arms ``bad`` out of the lockstep; returns the kept mask."""
        nonlocal plant, ctrl
        rows = live[bad]
        status[rows], stop_t[rows], samples[rows] = code, t_stop, k_done
        q_end[rows], qd_end[rows] = q[bad], qd[bad]
        final_e[rows] = q_d[steps] - q[bad]
        for r, qi, qdi in zip(rows, q[bad], qd[bad], strict=True):
            joint[r], message[r] = divergence(t_stop, qi, qdi, bound)
            if why:
                message[r] = (
                    f"simulation diverged at t = {t_stop:.4f} s (joint {joint[r] + 1}): {why}"
                )
        kept: NDArray = ~bad
        if ctrl is not full_ctrl:
            full_ctrl.put(live, ctrl)
        if kept.any():
            plant = plant.take(np.flatnonzero(kept))
            ctrl = full_ctrl.take(live[kept])
        return kept

    k = 0
    recorded = len(controller.record_names) > 0
    hold = holder(plant, integrator, dt, m)
    plain = keep and exact and torque_limit is None and progress is None
    whole = whole_run(plant, controller, integrator) if plain else None
    # one compiled call runs it all, as the loop below would; an arm that stops is run by the
    # loop (the call wrote only the columns the loop writes again before it stops)
    if whole is not None and whole(q[0], qd[0], reference, dt, m, bound2, out[:, 0]):
        updates = 0
        q, qd, tau = out[0, :, steps].copy(), out[1, :, steps].copy(), out[3, :, steps].copy()
    for u in range(updates):
        if len(live) == 0:
            break
        k0 = u * m
        if exact:
            sensed = Sensed(q, qd, qdd_last)
        else:
            q_s = np.round(q / res) * res if res > 0.0 else q.copy()
            if differenced:
                prev = q_s if q_prev is None else q_prev
                sensed = Sensed(q_s, (q_s - prev) / period, qdd_last)
                q_prev = q_s
            else:
                sensed = Sensed(q_s, qd, qdd_last)
        n_live = len(live)
        ref = (
            Reference(q_d[k0 : k0 + 1], qd_d[k0 : k0 + 1], qdd_d[k0 : k0 + 1])
            if n_live == 1
            else Reference(*(np.repeat(x[k0 : k0 + 1], n_live, axis=0) for x in reference))
        )
        saved = ctrl.save() if n_live > 1 else None
        try:
            tau = ctrl.step(sensed, ref, t[k0]) if timed else ctrl.step(sensed, ref)
        except _FAILURES as exc:
            if n_live == 1:
                bad = np.ones(1, dtype=bool)
            else:
                ctrl.load(saved)
                bad = _failing(partial(_controller_step, ctrl, sensed, ref), n_live)
                ctrl.load(saved)
            kept = stop(bad, 2, float(t[k0]), str(exc), k0)
            if not kept.any():
                live = live[kept]
                break
            live, q, qd, qdd_last = live[kept], q[kept], qd[kept], qdd_last[kept]
            sensed = Sensed(*(x[kept] for x in sensed))
            if q_prev is not None:
                q_prev = q_prev[kept]
            ref = Reference(*(x[kept] for x in ref))
            tau = ctrl.step(sensed, ref, t[k0]) if timed else ctrl.step(sensed, ref)
            hold = holder(plant, integrator, dt, m)
        if torque_limit is not None:
            tau = np.clip(tau, -torque_limit, torque_limit)
        if recorded:
            record[slice(None) if len(live) == n_arms else live, u] = ctrl.record_rows()
        k, k1 = k0, min(k0 + m, steps)
        while k < k1:  # the plant, the torque held
            direct = keep and len(live) == n_arms  # the hold writes the time series itself
            done, failure = hold(q, qd, tau, k1 - k, out, k) if direct else hold(q, qd, tau, k1 - k)
            state = hold.end.copy()
            q, qd = state[0], state[1]
            if keep and not direct:
                out[:, live, k : k + done] = hold.rec[:, :, :done]
            elif not keep:
                sel = slice(None) if len(live) == n_arms else live
                e = q_d[None, k : k + done] - hold.rec[0, :, :done]
                max_e[sel] = np.maximum(max_e[sel], np.abs(e).max(axis=1, initial=0.0))
                sq_e[sel] += np.einsum("ijk,ijk->ik", e, e)
            if done == k1 - k:
                # the time series' column is written once: a view; the hold's buffer is reused
                qdd_last = out[2, :, k1 - 1] if direct else hold.rec[2, :, done - 1].copy()
                k = k1
                continue
            k += done  # the step at t_k failed for some arm, all arms at their state at t_k
            one = partial(_plant_step, step, plant, q, qd, tau, dt)
            bad = np.ones(1, dtype=bool) if len(live) == 1 else _failing(one, len(live))
            if keep:  # the failed arms' sample at t_k (the others record it again)
                out_q[live, k], out_qd[live, k], out_tau[live, k] = q, qd, tau
            else:
                e = q_d[k] - q[bad]
                max_e[live[bad]] = np.maximum(max_e[live[bad]], np.abs(e))
                sq_e[live[bad]] += e * e
            kept = stop(bad, 2, float(t[k]), str(failure), k + 1)
            live, q, qd, tau = live[kept], q[kept], qd[kept], tau[kept]
            qdd_last = qdd_last[kept]
            if q_prev is not None:
                q_prev = q_prev[kept]
            if len(live) == 0:
                break
            hold = holder(plant, integrator, dt, m)
        if len(live) == 0:
            break
        if len(live) == 1:  # one arm: two dot products (False for NaN too), no array ops
            x, v = q[0], qd[0]
            gone = None if x @ x < bound2 and v @ v < bound2 else np.ones(1, dtype=bool)
        else:
            gone = ~(
                (np.einsum("ij,ij->i", q, q) < bound2) & (np.einsum("ij,ij->i", qd, qd) < bound2)
            )
            gone = gone if gone.any() else None
        if gone is not None:
            kept = stop(gone, 1, float(t[k]), "", k)
            live, q, qd, qdd_last, tau = live[kept], q[kept], qd[kept], qdd_last[kept], tau[kept]
            if q_prev is not None:
                q_prev = q_prev[kept]
            hold = holder(plant, integrator, dt, m)
        if progress is not None and u % every == 0:
            progress(k0 / steps)
    if len(live):
        samples[live] = steps + 1
        final_e[live], q_end[live], qd_end[live] = q_d[steps] - q, q, qd
        if keep:
            out_q[live, steps], out_qd[live, steps], out_tau[live, steps] = q, qd, tau
            out_qdd[live, steps] = plant.forward_dynamics(q, qd, tau)
        else:
            e = q_d[steps] - q
            max_e[live] = np.maximum(max_e[live], np.abs(e))
            sq_e[live] += e * e
        if ctrl is not full_ctrl:
            full_ctrl.put(live, ctrl)
    if keep:  # the metrics over each arm's recorded samples
        _metrics(q_d, out_q, samples, max_e, sq_e)
    if progress is not None:
        progress(1.0)
    return Trace(
        t, out_q if keep else None, out_qd if keep else None, out_qdd if keep else None,
        out_tau if keep else None, q_d, qd_d, qdd_d, record, max_e, sq_e, samples, final_e,
        q_end, qd_end, status, stop_t, joint, message, m,
    )  # fmt: skip


_BLOCK = 64
"""Arms per block of :func:`_metrics` (the block's errors stay in cache)."""


def _metrics(
    q_d: FloatArray, out_q: FloatArray, samples: NDArray, max_e: FloatArray, sq_e: FloatArray
) -> None:
    """``max |e|`` and ``sum e^2`` over each arm's recorded samples, into ``max_e``, ``sq_e``:
    the arms that ran to the end in blocks, their errors laid out time first (a reduction over
    the time axis then runs over rows of the block's arms and joints, and adds the samples in
    order as it does for one arm: the same numbers), the others one by one."""
    whole = samples == len(q_d)
    lo = 0
    while lo < len(samples):
        if not whole[lo]:
            e = q_d[: samples[lo]] - out_q[lo, : samples[lo]]
            if len(e):
                max_e[lo], sq_e[lo] = np.max(np.abs(e), axis=0), np.sum(e * e, axis=0)
            lo += 1
            continue
        hi = lo + 1
        while hi < min(len(samples), lo + _BLOCK) and whole[hi]:
            hi += 1
        e = np.empty((len(q_d), hi - lo, q_d.shape[1]))
        np.subtract(q_d[:, None], out_q[lo:hi].transpose(1, 0, 2), out=e)
        max_e[lo:hi] = np.max(np.abs(e), axis=0)
        sq_e[lo:hi] = np.sum(np.multiply(e, e, out=e), axis=0)
        lo = hi


# -- finding the arms whose own computation fails (only after a batch call raised) --------------
def _failing(fn: Callable[[NDArray], Any], arms: int) -> NDArray:
    """Which of ``arms`` rows fail ``fn([i])`` on their own; all of them if none does (the
    batch failed as a whole)."""
    bad = np.zeros(arms, dtype=bool)
    for i in range(arms):
        try:
            fn(np.array([i]))
        except _FAILURES:
            bad[i] = True
    if not bad.any():
        bad[:] = True
    return bad


def _controller_step(ctrl: Any, sensed: Sensed, ref: Reference, idx: NDArray) -> Any:
    part = ctrl.take(idx)
    return part.step(Sensed(*(x[idx] for x in sensed)), Reference(*(x[idx] for x in ref)))


def _plant_step(
    step: Any, plant: Arms, q: FloatArray, qd: FloatArray, tau: FloatArray, dt: float, idx: NDArray
) -> Any:
    return step(plant.take(idx).forward_dynamics, q[idx], qd[idx], tau[idx], dt)
