"""``puma-pin bench``: the benchmark suite in a few minutes, tables of ratios from one run.

The measuring code lives here (the CLI layer may import Pinocchio); ``benchmarks/*.py`` call it.
Every ratio is of two times measured in the same run, best of a few repeats: the machine is
shared, so compare ratios, not absolute times. Sections (``--only`` picks some, :data:`SECTIONS`):

* ``dynamics``: inverse dynamics per state, explicit model single and batch, NumPy and compiled,
  against a Python loop of ``pin.rnea`` and ``pin.rneaInParallel``;
* ``recursive``: the recursive algorithms against their Pinocchio counterparts (Newton–Euler /
  ``pin.rnea``, Walker–Orin 1 and 3 / ``pin.crba``, forward dynamics / ``pin.aba``);
* ``closed-loop``: the closed loop's real-time factor per plant, controller model and integrator
  beside a bare loop of raw Pinocchio calls;
* ``batch``: :func:`~puma_pin.sim.batch.simulate_batch` against sequential
  :func:`~puma_pin.sim.simulate` calls at N = 10 ... 10000 arms (sequential time: N times the
  time of one run, measured);
* ``engines``: the engines a user would pick instead, on the MJCF that ships, at 1 ms steps with
  open-loop torques: the explicit model's batch forward and inverse dynamics against
  ``pin.abaInParallel`` / ``pin.rneaInParallel`` (1 thread) and MuJoCo's ``mj_forward`` /
  ``mj_inverse`` loops, per state; the engine's open-loop rollout (:class:`HeldTorques`)
  against ``mujoco.rollout`` (1 thread), per arm-step. The compiled engine's lead over each is
  to stay at least :data:`LEAD` (issue 20); ``tests/cli/test_bench.py`` checks that every engine
  timed computes the same numbers on the inputs timed;
* ``targets``: issue 20's targets for the engine, each a row with what it is measured from;
* ``lanes``: issue 27's, the explicit model in SIMD lanes (:mod:`~puma_pin.dynamics.lanes`):
  batch inverse and forward dynamics per state (exact and fast lanes, the compiled rows,
  ``pin.rneaInParallel`` / ``pin.abaInParallel`` on 1 thread), the fraction of the machine's
  peak, and the engine's rollout on the exact lanes (its default), the fast lanes
  (``PUMA_PIN_LANES=fast``) and the compiled rows (``PUMA_PIN_LANES=0``) against
  ``mujoco.rollout``.

``--arms`` and ``--steps`` size the last two (the tests run them tiny).
"""

from __future__ import annotations

import argparse
import os
import platform
import timeit
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from .._checks import FloatArray
from .._table import format_table
from ..control.base import ArrayController, Reference, Sensed
from .arguments import UsageError, count

__all__ = [
    "SECTIONS",
    "HeldTorques",
    "add_parser",
    "bare_loop",
    "batch_rows",
    "best",
    "best_within",
    "closed_loop_rows",
    "dynamics_calls",
    "engine_inputs",
    "engine_rows",
    "explicit_rows",
    "lane_operations",
    "lane_rows",
    "machine",
    "mujoco_model",
    "recursive_rows",
    "rollout_calls",
    "rollout_inputs",
    "run",
    "side_by_side",
    "states",
    "target_rows",
]

SECTIONS = ("dynamics", "recursive", "closed-loop", "batch", "engines", "targets", "lanes")
"""The sections of a run, in order (``--only`` picks some)."""

Row = tuple[str, float, str, float]
"""(what, its time in s, the reference's name, the reference's time in s)."""


def best(fn: Callable[..., Any], number: int, repeat: int) -> float:
    """Best time of one call, s."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def states(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` random states (q, qd, qdd), each (n, 6)."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (n, 6)),
        rng.uniform(-3, 3, (n, 6)),
        rng.uniform(-10, 10, (n, 6)),
    )


def machine() -> str:
    """One line on the machine and the versions that matter."""
    import pinocchio as pin

    from ..dynamics import compiled

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    numba = "off"
    if compiled.enabled():
        import numba as nb

        numba = nb.__version__
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    mujoco = _module("mujoco")
    return (
        f"{cpu}, {os.cpu_count()} cores (load {load}); {platform.system()} "
        f"{platform.release()}; Python {platform.python_version()}, numpy {np.__version__}, "
        f"pin {pin.__version__}, numba {numba}, "
        f"mujoco {'not installed' if mujoco is None else mujoco.__version__}"
    )


def explicit_rows(repeat: int, sizes: tuple[int, ...] = (1000,)) -> list[Row]:
    """Inverse dynamics per state: the explicit model against ``pin.rnea``."""
    import pinocchio as pin

    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitDynamics
    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..model.parameters import AKB86

    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = states(1000)
    loop = best(
        lambda: [pin.rnea(model, data, q[i], qd[i], qdd[i]) for i in range(1000)], 1, repeat
    )
    loop /= 1000
    ref = "pin.rnea loop, per state"
    rows: list[Row] = []
    if hasattr(pin, "rneaInParallel"):
        pool = pin.ModelPool(model, 2)
        qt, qdt, qddt = (np.ascontiguousarray(x.T) for x in (q, qd, qdd))
        for th in (1, 2):
            t = best(lambda th=th: pin.rneaInParallel(th, pool, qt, qdt, qddt), 5, repeat) / 1000
            rows.append((f"pin.rneaInParallel, {th} thread(s), N = 1e3", t, ref, loop))
    paths = [("NumPy", False)] + ([("compiled", True)] if compiled.enabled() else [])
    par2 = next((r[1] for r in rows if "2 thread" in r[0]), None)
    for label, flag in paths:
        dyn = ExplicitDynamics.from_parameters(AKB86, compiled=flag)
        k = dyn.unchecked
        number = 2000 if flag else 200
        one = best(lambda k=k: k.inverse_dynamics(q[0], qd[0], qdd[0]), number, repeat)
        rows.append((f"explicit {label}, single call (kernel)", one, ref, loop))
        for n in sizes:
            qn, qdn, qddn = states(n)
            t = best(lambda k=k, a=qn, b=qdn, c=qddn: k.inverse_dynamics_batch(a, b, c), 3, repeat)
            rows.append((f"explicit {label}, batch N = {n:.0e}, per state", t / n, ref, loop))
            if par2 is not None:
                rows.append(
                    (f"explicit {label}, batch N = {n:.0e}", t / n, "rneaInParallel 2 thr", par2)
                )
    return rows


def recursive_rows(repeat: int) -> list[Row]:
    """The hand-written recursive algorithms against their Pinocchio counterparts, per call."""
    import pinocchio as pin

    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..dynamics.recursive import NewtonEulerDynamics
    from ..model.parameters import AKB86

    model = PinocchioDynamics().model
    data = model.createData()
    q, qd, qdd = (x[0] for x in states(1))
    tau = pin.rnea(model, data, q, qd, qdd)
    ne1, ne3 = NewtonEulerDynamics(AKB86), NewtonEulerDynamics(AKB86, "walker_orin_3")
    rnea = best(lambda: pin.rnea(model, data, q, qd, qdd), 2000, repeat)
    crba = best(lambda: pin.crba(model, data, q), 2000, repeat)
    aba = best(lambda: pin.aba(model, data, q, qd, tau), 2000, repeat)
    return [
        ("Newton-Euler inverse dynamics", best(lambda: ne1.inverse_dynamics(q, qd, qdd), 100, repeat), "pin.rnea", rnea),  # noqa: E501
        ("Walker-Orin 1 mass matrix", best(lambda: ne1.mass_matrix(q), 30, repeat), "pin.crba", crba),  # noqa: E501
        ("Walker-Orin 3 mass matrix", best(lambda: ne3.mass_matrix(q), 30, repeat), "pin.crba", crba),  # noqa: E501
        ("forward dynamics, Walker-Orin 3 + Cholesky", best(lambda: ne3.forward_dynamics(q, qd, tau), 30, repeat), "pin.aba", aba),  # noqa: E501
    ]  # fmt: skip


def bare_loop(
    model: Any, ctrl_model: Any, path: Any, steps: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The floor: raw Pinocchio (``pin.aba`` plant, ``pin.rnea`` computed torque), the thesis's
    integrator, the torque held for 5 steps, the reference sampled up front; ``steps`` of 1 ms
    (default: the path's duration). Returns the recorded ``q`` and ``qd``, ``(steps + 1, 6)``:
    what ``simulate`` computes for the same loop."""
    import pinocchio as pin

    data, cdata = model.createData(), ctrl_model.createData()
    dt, m = 0.001, 5
    steps = round(path.duration / dt) if steps is None else steps
    t = np.arange(steps + 1) * dt
    q_d, qd_d, qdd_d = path.evaluate(t)
    kp, kv = 100.0, 20.0
    q, qd = q_d[0].copy(), qd_d[0].copy()
    out_q, out_qd = np.empty((steps + 1, 6)), np.empty((steps + 1, 6))
    tau = np.zeros(6)
    for k in range(steps):
        out_q[k], out_qd[k] = q, qd
        if k % m == 0:
            cmd = qdd_d[k] + kv * (qd_d[k] - qd) + kp * (q_d[k] - q)
            tau = pin.rnea(ctrl_model, cdata, q, qd, cmd)
        qdd = pin.aba(model, data, q, qd, tau)
        qd = qd + qdd * dt
        q = q + qd * dt + (0.5 * dt * dt) * qdd
    out_q[steps], out_qd[steps] = q, qd
    return out_q, out_qd


def _plants_and_models() -> dict[str, Any]:
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitConstants, ExplicitDynamics
    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..model.parameters import AKB86

    c = ExplicitConstants.from_parameters(AKB86)
    out: dict[str, Any] = {
        "Pinocchio": (PinocchioDynamics(AKB86), PinocchioDynamics(AKB86, inertia_bias=0.1)),
        "explicit NumPy": (
            ExplicitDynamics(c, compiled=False),
            ExplicitDynamics(c.scaled(0.1), compiled=False),
        ),
    }
    if compiled.enabled():
        out["explicit compiled"] = (
            ExplicitDynamics(c, compiled=True),
            ExplicitDynamics(c.scaled(0.1), compiled=True),
        )
    return out


def closed_loop_rows(repeat: int) -> list[Row]:
    """Time of one closed-loop run (thesis path, 5 ms computed torque, 1 ms plant) per plant,
    controller model and integrator, against the bare raw-Pinocchio loop (timed in turn, round
    by round: :func:`side_by_side`)."""
    from ..control.base import Gains
    from ..control.computed_torque import ComputedTorque
    from ..sim.simulate import SimulationSettings, simulate
    from ..trajectory.paths import thesis_path

    path = thesis_path()
    models = _plants_and_models()
    pin_plant, pin_model = models["Pinocchio"]
    calls: dict[str, Callable[[], Any]] = {
        "bare loop": lambda: bare_loop(pin_plant.model, pin_model.model, path)
    }

    def run(plant: Any, model: Any, integrator: str) -> Callable[[], Any]:
        ctrl = ComputedTorque(model, Gains.thesis())
        s = SimulationSettings(integrator=integrator)
        return lambda: simulate(plant, ctrl, path, s)

    for pname, (plant, _) in models.items():
        for mname, (_, model) in models.items():
            calls[f"simulate: {pname} plant, {mname} model"] = run(plant, model, "thesis")
    for integrator in ("euler", "rk4"):
        calls[f"simulate: Pinocchio plant and model, {integrator}"] = run(
            pin_plant, pin_model, integrator
        )
    for fn in calls.values():  # warm
        fn()
    t = side_by_side(calls, 1, repeat, budget=float("inf"))
    ref, bare = "bare raw-Pinocchio loop", t["bare loop"]
    return [
        (f"{name} ({path.duration / x:.0f}x{' real time' if name == 'bare loop' else ''})", x,
         ref, bare)
        for name, x in t.items()
    ]  # fmt: skip


def batch_rows(sizes: tuple[int, ...], numpy_up_to: int, repeat: int) -> list[Row]:
    """``simulate_batch`` (computed torque, one model, every arm its own plant) against N
    sequential ``simulate`` runs, N times the measured time of one run."""
    from ..control.base import Gains
    from ..control.computed_torque import ComputedTorque
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitConstants, ExplicitDynamics
    from ..model.parameters import AKB86
    from ..sim.batch import BatchControl, simulate_batch
    from ..sim.simulate import simulate
    from ..trajectory.paths import thesis_path

    path = thesis_path()
    models = _plants_and_models()
    one = {}
    for name, (plant, model) in models.items():
        ctrl = ComputedTorque(model, Gains.thesis())
        one[name] = best(
            lambda p=plant, c=ctrl: simulate(p, c, path), 1, 3 if name != "Pinocchio" else 5
        )
    c = ExplicitConstants.from_parameters(AKB86)
    rng = np.random.default_rng(0)
    rows: list[Row] = []
    methods = (["compiled"] if compiled.enabled() else []) + ["numpy"]
    for n in sizes:
        table = np.tile(c.vector, (n, 1)) * rng.uniform(0.95, 1.05, (n, 1))
        for method in methods:
            if method == "numpy" and n > numpy_up_to:
                continue
            flag = method == "compiled"
            plant = ExplicitDynamics(table, compiled=flag)
            control = BatchControl(ExplicitDynamics(c.scaled(0.1), compiled=flag), Gains.thesis())
            reps = repeat if n * (1 if flag else 20) <= 2000 else 1
            t = best(
                lambda p=plant, k=control, m=method: simulate_batch(p, k, path, method=m), 1, reps
            )
            rtf = n * path.duration / t
            what = f"simulate_batch {method}, N = {n} ({rtf:.0f}x real time per arm)"
            rows.append((what, t, f"{n} x simulate, Pinocchio plant", n * one["Pinocchio"]))
            seq = "explicit compiled" if flag else "explicit NumPy"
            rows.append((what, t, f"{n} x simulate, {seq} plant", n * one[seq]))
    return rows


# -- the engines a user would pick instead (issue 20) -------------------------------------------
Lead = tuple[str, float, str, float, float]
"""(what, its time in s, the other engine, its time in s, the least speed-up wanted; 0: none)."""

LEAD = 2.0
"""The least speed-up the compiled engine keeps over each engine a user would pick instead."""

DT = 0.001
"""The plant step of every comparison, s."""


def _module(name: str) -> Any:
    """An optional package's module, or ``None`` when it is not installed."""
    import importlib

    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def mujoco_model() -> Any:
    """The shipped MJCF in MuJoCo at 1 ms steps, joint limits off (the explicit model has none:
    MuJoCo would add constraint forces outside their range); ``None`` without ``mujoco``."""
    from ..model.mjcf import mjcf_path

    mujoco = _module("mujoco")
    if mujoco is None:
        return None
    m = mujoco.MjModel.from_xml_path(str(mjcf_path()))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    m.opt.timestep = DT
    return m


def _explicit_kernels() -> dict[str, Any]:
    """The explicit model of the shipped MJCF's parameter set, unchecked, by path."""
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitDynamics
    from ..model.parameters import AKB86_PHYSICAL

    out = {}
    if compiled.enabled():
        out["compiled"] = ExplicitDynamics.from_parameters(AKB86_PHYSICAL, compiled=True).unchecked
    out["NumPy"] = ExplicitDynamics.from_parameters(AKB86_PHYSICAL, compiled=False).unchecked
    return out


def engine_inputs(n: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The states timed: ``n`` random (q, qd, qdd) and the torque ``tau`` that gives ``qdd``
    (the explicit model's inverse dynamics), each (n, 6)."""
    q, qd, qdd = states(n)
    tau: FloatArray = _explicit_kernels()["NumPy"].inverse_dynamics_batch(q, qd, qdd)
    return q, qd, qdd, tau


def dynamics_calls(
    q: FloatArray, qd: FloatArray, x: FloatArray, inverse: bool
) -> dict[str, Callable[[], FloatArray]]:
    """Name -> a call computing, for every state, the accelerations under torques ``x``
    (forward dynamics) or, ``inverse``, the torques giving accelerations ``x``: (N, 6) each.
    The explicit model's batch (compiled where numba is installed, and NumPy), Pinocchio's
    ``abaInParallel`` / ``rneaInParallel`` on one thread and MuJoCo's ``mj_forward`` /
    ``mj_inverse`` in a Python loop (with ``mujoco``), all on the shipped MJCF's arm."""
    import pinocchio as pin

    from ..model.mjcf import mjcf_path

    calls: dict[str, Callable[[], FloatArray]] = {}
    what = "inverse_dynamics_batch" if inverse else "forward_dynamics_batch"
    for path, k in _explicit_kernels().items():
        calls[f"explicit {path} batch"] = partial(getattr(k, what), q, qd, x)
    name = "rneaInParallel" if inverse else "abaInParallel"
    if hasattr(pin, name):
        pool = pin.ModelPool(pin.buildModelFromMJCF(str(mjcf_path())), 1)
        fn = getattr(pin, name)
        qt, qdt, xt = q.T, qd.T, x.T  # (6, N) in column order: Eigen's, no copy

        def parallel() -> FloatArray:
            out: FloatArray = fn(1, pool, qt, qdt, xt).T
            return out

        calls[f"pin.{name}, 1 thread"] = parallel
    m = mujoco_model()
    if m is not None:
        mujoco = _module("mujoco")
        d = mujoco.MjData(m)
        out = np.empty_like(x)
        step, given, result = (
            (mujoco.mj_inverse, d.qacc, d.qfrc_inverse)
            if inverse
            else (mujoco.mj_forward, d.ctrl, d.qacc)
        )

        def loop() -> FloatArray:
            for i in range(len(q)):
                d.qpos[:], d.qvel[:], given[:] = q[i], qd[i], x[i]
                step(m, d)
                out[i] = result
            return out

        calls[f"{'mj_inverse' if inverse else 'mj_forward'} loop"] = loop
    return calls


class HeldTorques(ArrayController):
    """Open loop: arm i's torque at its k-th update is row k of its table, whatever it senses.

    Parameters
    ----------
    table : (S, n) float, N m
        One torque per update.
    period : float, s
    """

    name = "held-torques"
    per_arm = ("_table",)
    transient = ("k",)

    def __init__(self, table: FloatArray, period: float = DT) -> None:
        self._table = np.array(table, dtype=np.float64)[None]
        self.n, self.period = self._table.shape[2], period
        self._init_state({"k": np.zeros(1)})

    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        k = self._rows["k"]
        self._rows["k"] = k + 1.0
        tau: FloatArray = self._table[:, int(k[0, 0])]
        return tau


def rollout_inputs(arms: int, steps: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The rollout timed: every arm starts at rest at the thesis path's start (q0, qd0, each
    (6,)) under its own held torque sequence (arms, steps, 6): the explicit model's torque along
    the path plus a constant offset per arm and joint, uniform in +-1 N m."""
    from ..trajectory.paths import thesis_path

    t = np.arange(steps) * DT
    q_d, qd_d, qdd_d = thesis_path().evaluate(t)
    base = _explicit_kernels()["NumPy"].inverse_dynamics_batch(q_d, qd_d, qdd_d)
    rng = np.random.default_rng(1)
    table: FloatArray = base[None] + rng.uniform(-1.0, 1.0, (arms, 1, 6))
    return q_d[0], qd_d[0], table


def rollout_calls(arms: int, steps: int) -> dict[str, Callable[[], tuple[FloatArray, FloatArray]]]:
    """Name -> a call rolling :func:`rollout_inputs` out open loop at 1 ms steps (semi-implicit
    Euler, MuJoCo's), returning the states after each step, q and qd (arms, steps, 6): the
    engine (:func:`~puma_pin.sim.batch.simulate_batch` of :class:`HeldTorques`, trajectories
    kept) on the explicit model, compiled and NumPy, and ``mujoco.rollout`` on one thread."""
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitDynamics
    from ..model.parameters import AKB86_PHYSICAL
    from ..sim.batch import simulate_batch
    from ..sim.simulate import SimulationSettings
    from ..trajectory.paths import thesis_path

    q0, qd0, table = rollout_inputs(arms, steps)
    path = thesis_path()
    s = SimulationSettings(dt=DT, integrator="euler", duration=steps * DT)
    calls: dict[str, Callable[[], tuple[FloatArray, FloatArray]]] = {}
    methods = (["compiled"] if compiled.enabled() else []) + ["numpy"]
    for method in methods:
        plant = ExplicitDynamics.from_parameters(AKB86_PHYSICAL, compiled=method == "compiled")
        ctrls = [HeldTorques(x) for x in table]

        def engine(p: Any = plant, c: Any = ctrls, how: str = method) -> Any:
            r = simulate_batch(p, c, path, s, keep="trajectories", method=how)
            assert r.q is not None and r.qd is not None
            return r.q[:, 1:], r.qd[:, 1:]

        calls[f"engine {'compiled' if method == 'compiled' else 'NumPy'}"] = engine
    m = mujoco_model()
    if m is not None:
        mujoco, rollout = _module("mujoco"), _module("mujoco.rollout")
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = q0, qd0
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        x0 = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, x0, spec)
        start = np.tile(x0, (arms, 1))
        nq, nv = m.nq, m.nv  # the state: time, qpos, qvel, ...

        def mj() -> tuple[FloatArray, FloatArray]:
            state, _ = rollout.rollout(m, d, start, table)
            return state[:, :, 1 : 1 + nq], state[:, :, 1 + nq : 1 + nq + nv]

        calls["mujoco.rollout, 1 thread"] = mj
    return calls


def best_within(fn: Callable[[], Any], repeat: int, budget: float = 3.0) -> float:
    """Best time of up to ``repeat`` calls of ``fn``, s, stopping once they took ``budget`` s
    (a call already warm: numba's compilation and caches are not timed)."""
    return side_by_side({"": fn}, 1, repeat, budget)[""]


def side_by_side(
    calls: dict[str, Callable[[], Any]], number: int, repeat: int, budget: float = 3.0
) -> dict[str, float]:
    """Best time of one call of each of ``calls``, s, timed in turn (``number`` calls each, in
    up to ``repeat`` rounds, no new round once they took ``budget`` s): the calls compared see
    the same load on a shared machine."""
    times: dict[str, list[float]] = {name: [] for name in calls}
    spent = 0.0
    for _ in range(repeat):
        for name, fn in calls.items():
            t = timeit.timeit(fn, number=number)
            times[name].append(t / number)
            spent += t
        if spent >= budget:
            break
    return {name: min(t) for name, t in times.items()}


def engine_rows(repeat: int, arms: int = 1000, steps: int = 500) -> list[Lead]:
    """The explicit model's batch against ``pin.abaInParallel`` / ``pin.rneaInParallel`` (1
    thread) and MuJoCo's ``mj_forward`` / ``mj_inverse`` loops per state (``arms`` states), and
    the engine's open-loop rollout against ``mujoco.rollout`` (1 thread) per arm-step."""
    q, qd, qdd, tau = engine_inputs(arms)
    rows: list[Lead] = []
    for inverse, x in ((False, tau), (True, qdd)):
        calls = dynamics_calls(q, qd, x, inverse)
        for fn in calls.values():  # warm: numba's compilation, caches
            fn()
        each = side_by_side(calls, max(1, 2000 // arms), repeat, budget=10.0)
        t = {name: x / arms for name, x in each.items()}
        what = "inverse" if inverse else "forward"
        ours = [k for k in t if k.startswith("explicit")]
        for name in ours:
            for other in (k for k in t if k not in ours):
                goal = LEAD if "compiled" in name else 0.0
                label = f"{what} dynamics, {name}, N = {arms}"
                rows.append((label, t[name], other, t[other], goal))
    for warm in rollout_calls(2, 2).values():  # numba's compilation, caches
        warm()
    rollouts = rollout_calls(arms, steps)
    mj = next((k for k in rollouts if k.startswith("mujoco")), "")
    # the lead's pair gets the rounds (the NumPy rollout, twice as slow, is not a lead)
    pair = {k: fn for k, fn in rollouts.items() if k == mj or "compiled" in k}
    each = side_by_side(pair, 1, repeat, budget=15.0)
    rest = {k: fn for k, fn in rollouts.items() if k not in pair}
    each.update(side_by_side(rest, 1, repeat, budget=3.0))
    per = {name: x / (arms * steps) for name, x in each.items()}
    for name in (k for k in per if k.startswith("engine") and mj):
        goal = LEAD if "compiled" in name else 0.0
        label = f"open-loop rollout, {name}, {arms} arms x {steps} steps, per arm-step"
        rows.append((label, per[name], mj, per[mj], goal))
    return rows


# -- the engine's own targets (issue 20's table) ------------------------------------------------
Target = tuple[str, str, str, str, bool]
"""(what, the figure measured, the times it comes from, the target, whether it is met)."""


def target_rows(repeat: int, arms: int = 1000, steps: int = 500) -> list[Target]:
    """Issue 20's targets: one ``simulate`` run's real-time factor (explicit plant and model,
    compiled and NumPy; computed torque on the 0.1-biased model at 5 ms, the thesis path), the
    same with Pinocchio plant and model against the bare raw-Pinocchio loop, and
    ``simulate_batch`` of ``arms`` arms (each its own plant, within +-5 % of AKB86): Craig's
    adaptive law compiled, MRAC, STR, LPAC, Slotine & Li (on Pinocchio models: it needs the
    Coriolis matrix) and PID on the NumPy path, real time per arm. Runs of ``steps`` 1 ms."""
    from ..control.adaptive import Adaptation
    from ..control.base import Gains
    from ..control.computed_torque import ComputedTorque
    from ..control.registry import make_controller
    from ..dynamics import compiled
    from ..dynamics.explicit import ExplicitConstants, ExplicitDynamics
    from ..dynamics.pinocchio_backend import PinocchioDynamics
    from ..model.parameters import AKB86
    from ..sim.batch import BatchControl, simulate_batch
    from ..sim.simulate import SimulationSettings, simulate
    from ..trajectory.paths import thesis_path

    path, s = thesis_path(), SimulationSettings(dt=DT, duration=steps * DT)
    seconds = steps * DT
    models = _plants_and_models()
    rows: list[Target] = []

    def one(plant: Any, model: Any) -> float:
        def go() -> None:
            simulate(plant, ComputedTorque(model, Gains.thesis()), path, s)

        go()  # warm
        return best(go, 1, repeat)

    for label, goal in (("explicit compiled", 150.0), ("explicit NumPy", 40.0)):
        if label in models:
            t = one(*models[label])
            what = f"simulate, {label.replace('explicit ', 'explicit plant + model, ')}"
            rows.append((f"{what}: real-time factor", f"{seconds / t:.3g}x",
                         f"{t * 1e3:.2f} ms per {seconds:g} s run", f">= {goal:.0f}x",
                         seconds / t >= goal))  # fmt: skip
    pin_plant, pin_model = models["Pinocchio"]
    one(pin_plant, pin_model)  # warm
    pair = {
        "simulate": lambda: simulate(pin_plant, ComputedTorque(pin_model, Gains.thesis()), path, s),
        "bare": lambda: bare_loop(pin_plant.model, pin_model.model, path, steps),
    }
    both = side_by_side(pair, 1, repeat, budget=10.0)
    t_sim, t_bare = both["simulate"], both["bare"]
    rows.append(("simulate, Pinocchio plant and model / bare raw-Pinocchio loop",
                 f"{t_sim / t_bare:.2f}x", f"{t_sim * 1e3:.2f} ms against {t_bare * 1e3:.2f} ms",
                 "<= 1.3x", t_sim / t_bare <= 1.3))  # fmt: skip

    c = ExplicitConstants.from_parameters(AKB86)
    rng = np.random.default_rng(0)
    table = np.tile(c.vector, (arms, 1)) * rng.uniform(0.95, 1.05, (arms, 1))

    def batch(what: str, method: str, control: Any, goal: float) -> None:
        flag = method == "compiled"
        plant = ExplicitDynamics(table, compiled=flag)
        run = partial(simulate_batch, plant, control, path, s, method=method,
                      on_divergence="mark")  # fmt: skip
        few = ExplicitDynamics(table[:2], compiled=flag)
        simulate_batch(few, control, path, SimulationSettings(duration=10 * DT), method=method)
        t = best_within(run, repeat)
        rtf = arms * seconds / t
        rows.append((f"simulate_batch, {arms} arms, {what}, {method}: real time per arm",
                     f"{rtf:.3g}x", f"{t:.3f} s", f">= {goal:.0f}x", rtf >= goal))  # fmt: skip

    gains = Gains.thesis()
    if compiled.enabled():
        model = ExplicitDynamics(c.scaled(0.1), compiled=True)
        im = model.parameters()[[model.parameter_names.index(p) for p in ("Im1", "Im2", "Im3")]]
        adaptation = Adaptation(("Im1", "Im2", "Im3"), (2.0, 2.0, 0.2), 0.5 * im, 1.5 * im)
        batch("Craig adaptive", "compiled", BatchControl(model, gains, adaptation), 1500.0)
    explicit = ExplicitDynamics(c.scaled(0.1), compiled=False)
    pinocchio = PinocchioDynamics(AKB86, inertia_bias=0.1)
    for name in ("mrac", "str", "lpac", "slotine-li", "pid"):
        own = pinocchio if name == "slotine-li" else explicit
        batch(name, "numpy", [make_controller(name, own, gains)], 200.0)
    return rows


# -- issue 27: the explicit model in SIMD lanes ---------------------------------------------------
PEAK = 2.25e9 * 16
"""Assumed peak, FLOP/s on one core: the EPYC (Zen 2) of ``lscpu`` (flags ``avx2 fma``, no
AVX-512) at its 2.25 GHz base clock (BogoMIPS / 2), two 256-bit FMA pipes: 16 double
operations a cycle."""


def lane_operations() -> dict[str, int]:
    """Instrumented operations (multiplications and additions, :mod:`~puma_pin.dynamics.opcount`)
    of one state's inverse and forward dynamics on the explicit model's own formula functions
    and plans (the lanes run the same ones; the sines and cosines are not counted)."""
    from ..dynamics import explicit as ex
    from ..dynamics.interface import cholesky_solve
    from ..dynamics.opcount import OpCounter
    from ..model.parameters import AKB86

    out = {}
    for name in ("inverse", "forward"):
        c = OpCounter()
        q, qd, qdd = ([c.wrap(x) for x in v] for v in (x[0] for x in states(1, seed=5)))
        trig = [c.sincos(q[i]) for i in (1, 2, 3, 4)]
        s23 = trig[0][0] * trig[1][1] + trig[0][1] * trig[1][0]
        c23 = trig[0][1] * trig[1][1] - trig[0][0] * trig[1][0]
        t = (*(v for sc in trig for v in sc), s23, c23)
        k = tuple(c.wrap(v) for v in ex.ExplicitConstants.from_parameters(AKB86).values)
        rates = [*(qd[i] * qd[j] for i, j in ex.PAIRS), *(v * v for v in qd), 1.0]
        tau: list[Any] = [0.0] * 6
        if name == "inverse":
            for entries, contract in ex._STAGES:
                contract(tau, entries(t, k), [*qdd, *rates])
        else:
            for entries, contract in ex._STAGES[1:]:
                contract(tau, entries(t, k), [0.0] * 6 + rates)
            a = ex._fill((), ex._mass_entries(t, k), ex.A_MAP)["A"].tolist()
            cholesky_solve(a, [x - h for x, h in zip(qdd, tau, strict=True)])
        out[name] = c.mul + c.add
    return out


def lane_rows(
    repeat: int, n: int = 10_000, arms: int = 1000, steps: int = 500
) -> tuple[list[Lead], list[Target]]:
    """Issue 27: per state of a batch of ``n``, the lanes (exact: the NumPy path's numbers bit
    for bit; fast: to about 1e-15) against the compiled rows and ``pin.rneaInParallel`` /
    ``pin.abaInParallel`` (1 thread); the engine's open-loop rollout (``arms`` x ``steps``) with
    the lanes (as it picks them) and without, against ``mujoco.rollout`` (1 thread), per
    arm-step. Also the targets: time per state and fraction of :data:`PEAK`. Empty without
    numba."""
    from ..dynamics import compiled, lanes

    if not compiled.enabled():
        return [], []
    q, qd, qdd, tau = engine_inputs(n)
    leads, per = _compiled_lane_rows(q, qd, qdd, tau, repeat, lanes)
    ops = lane_operations()
    targets: list[Target] = []
    for what, goal, pin_goal in (("inverse", 0.10e-6, 15.0), ("forward", 0.35e-6, 7.0)):
        t = per[f"{what} lanes, fast"]
        pin = next((v for k, v in per.items() if k.startswith(f"{what} pin.")), float("nan"))
        targets.append(
            (
                f"explicit {what} dynamics, fast lanes, batch of {n}, per state",
                f"{t * 1e6:.3f} us",
                f"{ops[what]} operations: {ops[what] / t / PEAK:.0%} of {PEAK / 1e9:.0f} GFLOP/s",
                f"<= {goal * 1e6:.2f} us",
                t <= goal,
            )
        )
        targets.append((f"lead over pin ({what}, 1 thread)", f"{pin / t:.3g}x",
                        f"{pin * 1e6:.3f} us against {t * 1e6:.3f} us", f">= {pin_goal:g}x",
                        pin / t >= pin_goal))  # fmt: skip
    for warm in rollout_calls(2, 2).values():  # numba's compilation, caches
        warm()
    calls = rollout_calls(arms, steps)
    mj = next((k for k in calls if k.startswith("mujoco")), "")
    engine = calls["engine compiled"]

    fast_lanes = "engine, fast lanes (PUMA_PIN_LANES=fast)"
    pair = {"engine, lanes": engine, fast_lanes: with_lanes("fast", engine),
            "engine, compiled rows": with_lanes("0", engine)}  # fmt: skip
    if mj:
        pair[mj] = calls[mj]
    for fn in pair.values():  # warm: each path's hold compiles (or loads) on its first call
        fn()
    each = side_by_side(pair, 1, repeat, budget=30.0)
    t_arm = {k: v / (arms * steps) for k, v in each.items()}
    label = f"open-loop rollout, {arms} arms x {steps} steps, per arm-step"
    tags = (("engine, lanes", "engine with lanes"), (fast_lanes, "engine with fast lanes"))
    for name, tag in tags:
        leads.append((f"{label}, {tag}", t_arm[name], "engine, compiled rows",
                      t_arm["engine, compiled rows"], 0.0))  # fmt: skip
    if mj:
        for name in ("engine, lanes", fast_lanes, "engine, compiled rows"):
            leads.append((f"{label}, {name}", t_arm[name], mj, t_arm[mj], 12.0))
        for name, what in (("engine, lanes", "exact lanes"), (fast_lanes, "fast lanes")):
            r = t_arm[mj] / t_arm[name]
            targets.append((f"{label}, engine ({what}) against {mj}", f"{r:.3g}x faster",
                            f"{t_arm[name] * 1e6:.3f} us against {t_arm[mj] * 1e6:.3f} us",
                            ">= 12x", r >= 12.0))  # fmt: skip
    return leads, targets


def with_lanes(value: str, fn: Callable[[], Any]) -> Callable[[], Any]:
    """``fn`` called with ``PUMA_PIN_LANES=value`` (``0``: the compiled rows, ``fast``: the fast
    lanes), the variable restored after."""
    from ..dynamics import lanes

    def call() -> Any:
        old = os.environ.get(lanes.ENVIRONMENT_VARIABLE)
        os.environ[lanes.ENVIRONMENT_VARIABLE] = value
        try:
            return fn()
        finally:
            if old is None:
                del os.environ[lanes.ENVIRONMENT_VARIABLE]
            else:
                os.environ[lanes.ENVIRONMENT_VARIABLE] = old

    return call


def _compiled_lane_rows(
    q: FloatArray, qd: FloatArray, qdd: FloatArray, tau: FloatArray, repeat: int, lanes: Any
) -> tuple[list[Lead], dict[str, float]]:
    """The lanes' leads per state and every time per state by name (the public batch,
    ``ExplicitDynamics.*_batch``: checked, then on the exact lanes, against Pinocchio too)."""
    from ..dynamics.explicit import ExplicitDynamics
    from ..model.parameters import AKB86_PHYSICAL

    kernel = _explicit_kernels()["compiled"]
    public = ExplicitDynamics.from_parameters(AKB86_PHYSICAL, compiled=True)
    exact, fast = lanes.LaneKernel.of(kernel), lanes.LaneKernel.of(kernel, fast=True)
    n = len(q)
    leads: list[Lead] = []
    per: dict[str, float] = {}
    for what, x in (("inverse", qdd), ("forward", tau)):
        method = f"{what}_dynamics_batch"
        calls: dict[str, Callable[[], Any]] = {
            f"{what} lanes, fast": partial(getattr(fast, method), q, qd, x),
            f"{what} lanes, exact": partial(getattr(exact, method), q, qd, x),
            f"{what} compiled rows": with_lanes("0", partial(getattr(kernel, method), q, qd, x)),
            f"{what} public": partial(getattr(public, method), q, qd, x),
        }
        others = dynamics_calls(q, qd, x, what == "inverse")
        calls.update({f"{what} {k}": v for k, v in others.items() if k.startswith("pin.")})
        for fn in calls.values():  # warm: numba's compilation, caches
            fn()
        each = side_by_side(calls, max(1, 20_000 // n), repeat, budget=10.0)
        per.update({k: v / n for k, v in each.items()})
        pin = [k for k in calls if "pin." in k]
        for other in pin:
            goal = 15.0 if what == "inverse" else 7.0
            label = f"{what} dynamics, ExplicitDynamics.{method} (checked, exact lanes), N = {n}"
            leads.append((label, per[f"{what} public"], other.split(" ", 1)[1], per[other], goal))
        for ours in (f"{what} lanes, fast", f"{what} lanes, exact"):
            skip = (f"{what} lanes, fast", ours, f"{what} public")
            for other in (k for k in calls if k not in skip):
                goal = (15.0 if what == "inverse" else 7.0) if "pin." in other else 0.0
                label = f"{what} dynamics, {ours.split(' ', 1)[1]}, N = {n}"
                rows_other = other.split(" ", 1)[1]
                leads.append((label, per[ours], rows_other, per[other], goal))
    return leads, per


def _table(title: str, rows: list[Row] | list[Lead], unit: str = "us") -> str:
    scale = {"us": 1e6, "ms": 1e3, "s": 1.0}[unit]
    leads = any(len(r) > 4 for r in rows)
    body = []
    for what, t, ref, tr, *goal in rows:
        cells = [what, f"{t * scale:.3f}", ref, f"{tr * scale:.3f}", f"{tr / t:.3g}x"]
        if leads:
            wanted = goal[0] if goal else 0.0
            met = "yes" if tr / t >= wanted else "**no**"
            cells += [f">= {wanted:g}x", met] if wanted else ["", ""]
        body.append(cells)
    headers = ["measured", f"time\n[{unit}]", "against", f"time\n[{unit}]", "speed-up"]
    table = format_table(
        headers + (["target", "met"] if leads else []),
        body,
        align="lrlrr" + ("ll" if leads else ""),
        markdown=True,
    )
    return f"## {title}\n\n{table}\n"


def _targets(rows: list[Target]) -> str:
    body = [[w, m, t, g, "yes" if ok else "**no**"] for w, m, t, g, ok in rows]
    table = format_table(
        ["target", "measured", "from", "wanted", "met"], body, align="lrlll", markdown=True
    )
    return f"## Issue 20's targets\n\n{table}\n"


def _sections(text: str) -> tuple[str, ...]:
    """``--only``'s value: section names, comma-separated, each once."""
    names = tuple(x.strip() for x in text.split(","))
    bad = [x for x in names if x not in SECTIONS]
    if bad or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"expected section names from {', '.join(SECTIONS)}, comma-separated, each once; "
            f"got {text!r}"
        )
    return names


MAX_ARM_STEPS = 5_000_000
"""The largest ``--arms`` x ``--steps`` of a run: the rollout keeps every arm's states (the
engine's q, qd, qdd, tau and MuJoCo's 13 numbers per step), about 1 GB at this size."""


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Register the ``bench`` subcommand."""
    p: argparse.ArgumentParser = sub.add_parser("bench")
    p.description = (
        "The benchmark suite, about two minutes: explicit model (NumPy and compiled) against\n"
        "Pinocchio, the recursive algorithms, closed-loop real-time factors beside a bare loop,\n"
        "batched against sequential simulation, the engines a user would pick instead\n"
        "(Pinocchio's parallel calls, MuJoCo) and issue 20's targets. Markdown tables of ratios,\n"
        "all measured in this run (read the ratios, not the absolute times: machines are noisy)."
    )
    p.add_argument(
        "--repeat", type=count(1), default=5, metavar="N", help="repeats, best taken (default 5)"
    )
    p.add_argument("--quick", action="store_true", help="fewer repeats and sizes (a smoke run)")
    p.add_argument(
        "--only",
        type=_sections,
        default=SECTIONS,
        metavar="A,B",
        help=f"the sections to run, of {','.join(SECTIONS)} (default all)",
    )
    p.add_argument(
        "--arms",
        type=count(1, 100_000),
        metavar="N",
        help="states per call, arms per rollout and batch (engines, targets; default 1000, "
        "--quick 100)",
    )
    p.add_argument(
        "--steps",
        type=count(10, 100_000),
        metavar="S",
        help="1 ms steps of a rollout or a run, >= 10: two 5 ms updates (engines, targets; "
        "default 500: the 0.5 s path; --quick 100)",
    )
    p.set_defaults(handler=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run the sections asked for and print their tables (markdown)."""
    arms = args.arms or (100 if args.quick else 1000)
    steps = args.steps or (100 if args.quick else 500)
    if arms * steps > MAX_ARM_STEPS:
        raise UsageError(
            "--arms", f"--arms x --steps must be <= {MAX_ARM_STEPS}, got {arms * steps}"
        )
    repeat = 2 if args.quick else max(1, args.repeat)
    sizes = (10, 100) if args.quick else (10, 100, 1000, 10000)
    only = set(args.only)
    print("# puma-pin bench\n")
    print(f"Machine: {machine()}\n")
    print("Ratios of two times measured in this run (best of the repeats); speed-up > 1: the")
    print("measured row is faster than the one it is set against.\n")
    if "dynamics" in only:
        print(_table("Inverse dynamics per state", explicit_rows(repeat)), flush=True)
    if "recursive" in only:
        print(_table("Recursive algorithms per call", recursive_rows(repeat)), flush=True)
    if "closed-loop" in only:
        print(_table("Closed loop, one 0.5 s run", closed_loop_rows(repeat), "ms"), flush=True)
    if "batch" in only:
        rows = batch_rows(sizes, 1000, repeat)
        print(_table("Batched against sequential simulation", rows, "s"), flush=True)
    if "engines" in only:
        title = "The engines a user would pick instead (the shipped MJCF, 1 ms steps)"
        print(_table(title, engine_rows(repeat, arms, steps)), flush=True)
    if "targets" in only:
        print(_targets(target_rows(repeat, arms, steps)), flush=True)
    if "lanes" in only:
        leads, targets = lane_rows(repeat, 10 * arms, arms, steps)
        title = "The explicit model in SIMD lanes (issue 27), per state / per arm-step, 1 thread"
        print(_table(title, leads), flush=True)
        print(_targets(targets).replace("Issue 20's", "Issue 27's"), flush=True)
    return 0
