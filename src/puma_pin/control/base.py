"""The controller contract, gains, and what every controller shares.

A controller is a small object with explicit state. The simulator calls it once per control
period (its :attr:`~Controller.period`, a whole multiple of the plant step) and holds the
returned torque until the next call (a zero-order hold, as Drake's periodic discrete update):

============================ ==================================================================
member                       meaning
============================ ==================================================================
``name``                     short name used in tables (``computed-torque``, ``adaptive``, ...)
``n``                        number of joints
``period``                   control period, s (thesis: 5 ms)
``update(t, sensed, ref)``   the torque (n,) N m for this period, from what is sensed and the
                             reference; advances the controller's discrete state
``begin_trial()``            forget the transient state (integrals, last samples) before a run;
                             learned state (parameter estimates) is kept
``reset()``                  back to the initial state, learned state included
``snapshot()`` / ``restore`` the whole state as a frozen :class:`ControllerState`, and back
``record_names``             names of the quantities :meth:`~Controller.record` returns
``record()``                 (m,) values logged after every update (estimates; empty if none)
============================ ==================================================================

The error is ``e = q_d - q``, ``ed = qd_d - qd`` (thesis chapter 5). Each controller is given
its own model through the dynamics interface only; the plant is a separate object.

References
----------
J. J. Craig, *Adaptive Control of Mechanical Manipulators*, Addison-Wesley, 1988.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_real, check_vector

__all__ = [
    "ArrayController",
    "Controller",
    "ControllerState",
    "Gains",
    "Reference",
    "Sensed",
    "StatefulController",
    "check_model",
    "check_model_gains",
    "check_period",
    "law",
    "positive_vector",
]


_LAW_SECTIONS = """

Parameters
----------
sensed : Sensed
    What each arm measures, fields (N, n) (one row per arm).
ref : Reference
    The reference, fields (N, n).

Returns
-------
(N, n) float ndarray, N m
    The torques to hold over this period; the controller's state advances (use
    :meth:`Controller.update` for one arm's (n,) vectors).
"""


def law(step: Callable[..., FloatArray]) -> Callable[..., FloatArray]:
    """Decorator of a controller's ``step(sensed, ref)``, the law over rows: its docstring (what
    the law computes) gets the Parameters and Returns every law shares, written once here."""
    step.__doc__ = inspect.cleandoc(step.__doc__ or "") + _LAW_SECTIONS
    return step


class Sensed(NamedTuple):
    """What the controller is given at an update: measurements, not necessarily the true state.

    Attributes
    ----------
    q : (n,) float, rad
        Measured joint positions (quantised when the simulator models encoders).
    qd : (n,) float, rad/s
        Measured joint velocities (differenced positions when the simulator is so set).
    qdd : (n,) float, rad/s^2
        The plant's joint acceleration over the last plant step (the thesis's measured
        acceleration for the adaptive regressor W); zeros before the first step.
    """

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


class Reference(NamedTuple):
    """The desired motion at an update: ``q_d`` (rad), ``qd_d`` (rad/s), ``qdd_d`` (rad/s^2)."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


@dataclass(frozen=True)
class ControllerState:
    """A frozen copy of a controller's whole state: name -> array (copied on the way in)."""

    values: dict[str, FloatArray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "values", {k: np.array(v, dtype=np.float64) for k, v in self.values.items()}
        )

    def __getitem__(self, name: str) -> FloatArray:
        out: FloatArray = self.values[name].copy()
        return out


@runtime_checkable
class Controller(Protocol):
    """What the simulator needs of a controller (see the module's table)."""

    name: str
    n: int
    period: float
    record_names: tuple[str, ...]

    def update(self, t: float, sensed: Sensed, ref: Reference) -> FloatArray:
        """The torque for this control period; advances the controller's discrete state.

        Parameters
        ----------
        t : float, s
            Time of the update.
        sensed : Sensed
            What is measured now, (n,) each.
        ref : Reference
            The desired motion now, (n,) each.

        Returns
        -------
        (n,) float ndarray, N m
            The torque the simulator holds until the next update.
        """
        ...

    def begin_trial(self) -> None:
        """Forget the transient state (integrals, last samples) before a run; learned state
        (parameter estimates) is kept."""
        ...

    def reset(self) -> None:
        """Back to the initial state, learned state included."""
        ...

    def snapshot(self) -> ControllerState:
        """The whole state, frozen.

        Returns
        -------
        ControllerState
            A copy that :meth:`restore` puts back; later updates do not change it.
        """
        ...

    def restore(self, state: ControllerState) -> None:
        """Put back a state :meth:`snapshot` took.

        Parameters
        ----------
        state : ControllerState
            From this controller (the same entries and shapes), else ``ValueError``.
        """
        ...

    def record(self) -> FloatArray:
        """What the controller logs after an update (estimates, adapted gains).

        Returns
        -------
        (m,) float ndarray
            In ``record_names`` order; empty for a controller that learns nothing.
        """
        ...


def positive_vector(
    name: str, value: ArrayLike | float, n: int, allow_zero: bool = False
) -> FloatArray:
    """A per-joint setting from a scalar (every joint) or an (n,) array; finite, > 0 (>= 0)."""
    try:
        scalar = np.ndim(value) == 0
    except ValueError:  # a ragged sequence: check_vector names it
        scalar = False
    if scalar:
        v = check_real(name, value)
        arr = np.full(n, v)
    else:
        arr = check_vector(name, value, n).copy()
    bad = arr < 0.0 if allow_zero else arr <= 0.0
    if np.any(bad):
        raise ValueError(
            f"{name} must be {'>= 0' if allow_zero else '> 0'} on every joint, got {arr.tolist()}"
        )
    return arr


@dataclass(frozen=True)
class Gains:
    """PD gains of the servo loop, per joint; thesis chapter 6: ``kp = 100``, ``kv = 20``.

    ============ ========= =================================================================
    field        unit      meaning
    ============ ========= =================================================================
    kp           1/s^2     position gain; in computed torque, ``s^2 + kv s + kp``
    kv           1/s       velocity gain (``kv = 2 sqrt(kp)`` is critical damping)
    ki           1/s^3     integral gain (PID and the PID command acceleration, 5.12)
    ============ ========= =================================================================

    For the model-free PD / PID controllers the same numbers are torque gains (N m/rad,
    N m s/rad, N m/(rad s)). A scalar sets every joint.

    >>> g = Gains.thesis()
    >>> g.kp.tolist(), g.kv.tolist()
    ([100.0, 100.0, 100.0, 100.0, 100.0, 100.0], [20.0, 20.0, 20.0, 20.0, 20.0, 20.0])
    """

    kp: FloatArray
    kv: FloatArray
    ki: FloatArray
    n: int = 6

    def __init__(
        self,
        kp: ArrayLike | float,
        kv: ArrayLike | float,
        ki: ArrayLike | float = 0.0,
        n: int = 6,
    ) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"n must be a positive integer, got {n!r}")
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "kp", positive_vector("kp", kp, n))
        object.__setattr__(self, "kv", positive_vector("kv", kv, n))
        object.__setattr__(self, "ki", positive_vector("ki", ki, n, allow_zero=True))

    @classmethod
    def thesis(cls, n: int = 6) -> Gains:
        """``kp = 100``, ``kv = 20`` on every joint: both poles at ``s = -10`` (thesis ch. 6).

        Parameters
        ----------
        n : int
            Number of joints.

        Returns
        -------
        Gains
            ``Gains(100.0, 20.0, 0.0, n)``.
        """
        return cls(100.0, 20.0, 0.0, n)

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Gains)
            and self.n == other.n
            and all(np.array_equal(getattr(self, f), getattr(other, f)) for f in ("kp", "kv", "ki"))
        )

    def __hash__(self) -> int:
        return hash((self.n, tuple(self.kp), tuple(self.kv), tuple(self.ki)))


class StatefulController:
    """The state plumbing every controller shares: named state arrays, snapshots, records.

    A subclass keeps its discrete state in ``self.state`` (name -> (k,) array), lists in
    ``transient`` the entries that :meth:`begin_trial` resets (the rest is learned state that
    carries over between trials), and sets ``initial`` (the state :meth:`reset` restores).
    """

    name: str
    n: int
    period: float
    record_names: tuple[str, ...] = ()
    transient: tuple[str, ...] = ()
    """State entries :meth:`begin_trial` resets."""

    def _init_state(self, initial: dict[str, FloatArray]) -> None:
        self.initial = ControllerState(initial)
        self.state: dict[str, FloatArray] = {k: v.copy() for k, v in self.initial.values.items()}

    def begin_trial(self) -> None:
        for k in self.transient:
            self.state[k] = self.initial.values[k].copy()

    def reset(self) -> None:
        self.state = {k: v.copy() for k, v in self.initial.values.items()}

    def snapshot(self) -> ControllerState:
        return ControllerState(self.state)

    def restore(self, state: ControllerState) -> None:
        if set(state.values) != set(self.state) or any(
            state.values[k].shape != self.state[k].shape for k in self.state
        ):
            raise ValueError(
                f"state does not belong to this controller: keys {sorted(state.values)}, "
                f"expected {sorted(self.state)} with the same shapes"
            )
        self.state = {k: v.copy() for k, v in state.values.items()}

    def record(self) -> FloatArray:
        return np.empty(0)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}, period {self.period:g} s>"


def rows(x: Sensed | Reference) -> Any:
    """One arm's ``Sensed`` or ``Reference`` as rows of one arm (a leading axis of 1)."""
    return type(x)(x.q[None], x.qd[None], x.qdd[None])


class ArrayController(StatefulController):
    """A controller of N arms whose law runs over ``(N, n)`` rows: one configuration class,
    each arm with its own gains, model and state.

    A controller is built for one arm (``arms == 1``); :meth:`stack` makes one controller of the
    arms of several, of the same class and structure. The law is :meth:`step`, over rows;
    :meth:`update` is its one-arm case, so the single-arm and the batched controller are the
    same code. Per-arm numbers are attributes with a leading arm axis (named in ``per_arm``),
    per-arm models :class:`~puma_pin.dynamics.arms.Arms` (named in ``models``); the attributes
    named in ``shared`` must be equal across the arms stacked (the law's structure). The state
    holds rows too; :attr:`state` shows one arm's entries without the arm axis.
    """

    arms: int = 1
    per_arm: tuple[str, ...] = ()
    """Attributes of shape (1, ...) per arm, concatenated by :meth:`stack`."""
    models: tuple[str, ...] = ()
    """Attributes holding an ``Arms`` (or ``None``), stacked by :meth:`stack`."""
    shared: tuple[str, ...] = ()
    """Attributes that must be equal on every arm :meth:`stack` joins."""
    private_models: bool = False
    """Whether :meth:`stack` forks the models (a law that sets their parameters)."""

    def _init_state(self, initial: dict[str, FloatArray]) -> None:
        self._initial = {k: np.array(v, dtype=np.float64)[None] for k, v in initial.items()}
        self._rows = {k: v.copy() for k, v in self._initial.items()}

    # -- the state, by arm -------------------------------------------------------------------
    @property
    def state(self) -> dict[str, FloatArray]:  # type: ignore[override]
        """The state entries: one arm's without the arm axis, else (N, ...) rows (views)."""
        return {k: v[0] for k, v in self._rows.items()} if self.arms == 1 else self._rows

    @property
    def initial(self) -> ControllerState:  # type: ignore[override]
        return ControllerState(
            {k: v[0] for k, v in self._initial.items()} if self.arms == 1 else self._initial
        )

    def begin_trial(self) -> None:
        for k in self.transient:
            self._rows[k] = self._initial[k].copy()
        self._changed()

    def reset(self) -> None:
        self._rows = {k: v.copy() for k, v in self._initial.items()}
        self._changed()

    def snapshot(self) -> ControllerState:
        return ControllerState(self.state)

    def restore(self, state: ControllerState) -> None:
        lead = (self.arms,) if self.arms > 1 else ()
        if set(state.values) != set(self._rows) or any(
            state.values[k].shape != (*lead, *self._rows[k].shape[1:]) for k in self._rows
        ):
            raise ValueError(
                f"state does not belong to this controller: keys {sorted(state.values)}, "
                f"expected {sorted(self._rows)} with the same shapes"
            )
        self._rows = {k: (v[None] if self.arms == 1 else v).copy() for k, v in state.values.items()}
        self._changed()

    def _changed(self) -> None:
        """The state was replaced (a reset, a restore): a law whose models follow it syncs."""

    # -- the law ------------------------------------------------------------------------------
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The torques (N, n) N m for this period from rows ``sensed`` and ``ref`` (N, n);
        advances the state. Unchecked."""
        raise NotImplementedError

    def update(self, t: float, sensed: Sensed, ref: Reference) -> FloatArray:
        if self.arms != 1:
            raise ValueError(f"this controller holds {self.arms} arms: call step with rows")
        out: FloatArray = self.step(rows(sensed), rows(ref))[0]
        return out

    def record_rows(self) -> FloatArray:
        """(N, m): what each arm records after an update (see ``record_names``)."""
        return np.empty((self.arms, 0))

    def record(self) -> FloatArray:
        out: FloatArray = self.record_rows()[0].copy()
        return out

    @classmethod
    def stack(cls, controllers: Any) -> Any:
        """One controller of the arms of ``controllers`` (of this class and structure), in
        order; their states are copied, the controllers themselves are left as they are."""
        from ..dynamics.arms import Arms

        parts = list(controllers)
        if not parts or not all(type(c) is cls for c in parts):
            raise TypeError(f"controllers must be a non-empty sequence of {cls.__name__}")
        c0 = parts[0]
        for attr in ("n", "period", *cls.shared):
            if any(_differ(getattr(c, attr), getattr(c0, attr)) for c in parts):
                raise ValueError(f"controllers must share {attr!r} to be stacked")
        out = object.__new__(cls)
        out.__dict__.update(c0.__dict__)
        out.arms = sum(c.arms for c in parts)
        for attr in cls.per_arm:
            setattr(out, attr, np.concatenate([getattr(c, attr) for c in parts]))
        for attr in cls.models:
            held = [getattr(c, attr) for c in parts]
            if all(m is None for m in held):
                continue
            if any(m is None for m in held):
                raise ValueError(f"controllers must all have {attr!r} or none")
            arms = Arms.stack(held)
            setattr(out, attr, arms.fork() if cls.private_models else arms)
        out._initial = {k: np.concatenate([c._initial[k] for c in parts]) for k in c0._initial}
        out._rows = {k: np.concatenate([c._rows[k] for c in parts]) for k in c0._rows}
        return out

    def arm(self, i: int) -> ControllerState:
        """Arm ``i``'s state (as one arm's controller holds it)."""
        return ControllerState({k: v[i] for k, v in self._rows.items()})

    # -- arms taken apart and put back (the engine, when an arm stops) -------------------------
    def take(self, index: Any) -> Any:
        """A controller of the arms ``index`` (their numbers, models and state, copied)."""
        out = object.__new__(type(self))
        out.__dict__.update(self.__dict__)
        out.arms = len(index)
        for attr in self.per_arm:
            setattr(out, attr, getattr(self, attr)[index])
        for attr in self.models:
            if getattr(self, attr) is not None:
                setattr(out, attr, getattr(self, attr).take(index))
        out._initial = {k: v[index] for k, v in self._initial.items()}
        out._rows = {k: v[index] for k, v in self._rows.items()}
        return out

    def put(self, index: Any, part: Any) -> None:
        """Write the state of ``part`` (a :meth:`take` of ``index``) back into these arms."""
        for k, v in part._rows.items():
            self._rows[k][index] = v
        self._changed()

    def save(self) -> dict[str, FloatArray]:
        return {k: v.copy() for k, v in self._rows.items()}

    def load(self, saved: dict[str, FloatArray]) -> None:
        self._rows = {k: v.copy() for k, v in saved.items()}
        self._changed()


def _differ(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return not np.array_equal(a, b)
    return bool(a != b)


def check_model(name: str, model: Any) -> None:
    """Refuse, by name, a ``model`` that is not a dynamics backend (no joint count ``n`` or no
    ``unchecked`` kernel), before any of it is read."""
    n = getattr(model, "n", None)
    if (
        isinstance(n, bool)
        or not isinstance(n, (int, np.integer))
        or not hasattr(model, "unchecked")
    ):
        raise TypeError(
            f"{name} must be a dynamics backend (Dynamics, with n and unchecked), got "
            f"{type(model).__name__}"
        )


def check_model_gains(model: Any, gains: Gains) -> None:
    """Refuse gains that are not :class:`Gains`, a model that is not a dynamics backend and a
    model of another joint count, by name."""
    if not isinstance(gains, Gains):
        raise TypeError(f"gains must be Gains, got {type(gains).__name__}")
    check_model("model", model)
    if model.n != gains.n:
        raise ValueError(f"model has {model.n} joints, gains {gains.n}")


def check_period(period: float) -> float:
    """A control period, s: finite and > 0."""
    return check_real("period", period, low=0.0, strict=True)
