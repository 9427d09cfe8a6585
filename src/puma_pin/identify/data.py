"""Measurements for identification: loading them, simulating them, filtering them.

A record is times ``t`` (N,) s on a regular grid, positions ``q`` (N, n) rad and torques ``tau``
(N, n) N m; velocities ``qd`` and accelerations ``qdd`` (N, n) are optional (a simulator knows
them; a real arm's are computed from ``q``). Positions are then low-pass filtered without phase
shift (a Butterworth filter run forwards and backwards, :func:`scipy.signal.filtfilt`) and
differentiated by central differences (:func:`filter_measurements`). The regressor's columns and
the torques then go through one decimation filter (:func:`decimate`), so that both sides of
``tau = Y(q, qd, qdd) beta`` see the same filter (Gautier's parallel filtering): it removes the
noise the differentiation amplified, and a nonlinear column (Coulomb's ``sign qd``) is smoothed
on both sides alike.

File formats (:func:`load_measurements`):

* CSV with a header row naming the columns ``t, q1..qn, tau1..taun`` and optionally
  ``qd1..qdn``, ``qdd1..qddn`` (any order; ``,`` separated);
* ``.npz`` with the arrays ``t`` (N,), ``q``, ``tau`` and optionally ``qd``, ``qdd`` (N, n).

Every error names the column (``q3``) and the row (1-based data row of a CSV, 0-based index of
an array) it found.

References
----------
M. Gautier, "Dynamic identification of robots with power model", ICRA 1997 (parallel filtering
and decimation).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import FloatArray, _as_real, check_real
from ..control.base import Gains
from ..control.computed_torque import ComputedTorque
from ..dynamics.interface import Dynamics
from ..sim.simulate import Sensing, SimulationSettings, simulate
from ..trajectory.paths import Path as JointPath

__all__ = [
    "REVERSAL_SPEED",
    "Measurements",
    "decimate",
    "decimation_rows",
    "filter_measurements",
    "load_measurements",
    "near_reversal",
    "simulate_measurements",
]

_UNIFORM = 1e-6
"""Largest relative spread of the time steps of a record that counts as regular."""


def _check_array(name: str, x: ArrayLike, rows: int | None, n: int | None) -> FloatArray:
    """(N, n) real, finite; the first bad entry named by column ``name<j+1>`` and row."""
    arr = np.asarray(_as_real(name, x, "(N, n)"))
    if (
        arr.ndim != 2
        or (rows is not None and arr.shape[0] != rows)
        or (n is not None and arr.shape[1] != n)
    ):
        want = f"({rows if rows is not None else 'N'}, {n if n is not None else 'n'})"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"column {name}{col + 1}, row {row}: {arr[row, col]} is not finite")
    return arr


@dataclass(frozen=True)
class Measurements:
    """A record of an arm's motion and torques.

    ============ ========= ===========================================================
    field        shape     meaning
    ============ ========= ===========================================================
    t            (N,)      s, a regular grid (steps equal to 1e-6 relative)
    q            (N, n)    rad
    tau          (N, n)    N m
    qd, qdd      (N, n)    rad/s, rad/s^2, or ``None`` (computed by filtering)
    tau_sigma    (n,)      N m, the torque noise's standard deviation when known, or None
    held         --        True when ``tau[k]`` is held over ``[t_k, t_k+1)`` (a digital
                           controller's zero-order hold): see :func:`filter_measurements`
    ============ ========= ===========================================================
    """

    t: FloatArray
    q: FloatArray
    tau: FloatArray
    qd: FloatArray | None = None
    qdd: FloatArray | None = None
    tau_sigma: FloatArray | None = None
    held: bool = False

    def __post_init__(self) -> None:
        t = np.asarray(_as_real("t", self.t, "(N,)"))
        if t.ndim != 1 or t.shape[0] < 3:
            raise ValueError(f"t must be a 1-D array of 3 or more times, got shape {t.shape}")
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            raise ValueError(f"column t, row {bad[0]}: {t[bad[0]]} is not finite")
        steps = np.diff(t)
        if not np.all(steps > 0):
            row = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise ValueError(
                f"column t, row {row}: times must increase, got {t[row - 1]} then {t[row]}"
            )
        dt = float(np.median(steps))
        off = np.abs(steps - dt) > _UNIFORM * dt
        if off.any():
            row = int(np.flatnonzero(off)[0]) + 1
            raise ValueError(
                f"column t, row {row}: the time step {steps[row - 1]:.9g} s differs from the "
                f"record's {dt:.9g} s (a regular grid is needed for filtering)"
            )
        object.__setattr__(self, "t", t)
        q = _check_array("q", self.q, t.shape[0], None)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "tau", _check_array("tau", self.tau, t.shape[0], q.shape[1]))
        for name in ("qd", "qdd"):
            if getattr(self, name) is not None:
                value = _check_array(name, getattr(self, name), t.shape[0], q.shape[1])
                object.__setattr__(self, name, value)
        if (self.qd is None) != (self.qdd is None):
            raise ValueError("qd and qdd must be given together, or neither")
        if self.tau_sigma is not None:
            sigma = np.asarray(_as_real("tau_sigma", self.tau_sigma, f"({q.shape[1]},)"))
            if sigma.shape != (q.shape[1],) or not np.all(np.isfinite(sigma) & (sigma >= 0)):
                raise ValueError(f"tau_sigma must be ({q.shape[1]},) finite and >= 0, got {sigma}")
            object.__setattr__(self, "tau_sigma", sigma)

    @property
    def n(self) -> int:
        return int(self.q.shape[1])

    @property
    def dt(self) -> float:
        """The sampling period, s."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))

    @property
    def complete(self) -> bool:
        """True when ``qd`` and ``qdd`` are known."""
        return self.qd is not None

    def states(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The measured states, for a regressor.

        Returns
        -------
        q, qd, qdd : (N, n) float ndarray
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).

        Raises
        ------
        ValueError
            If velocities are not known (:func:`filter_measurements` first).
        """
        if self.qd is None or self.qdd is None:
            raise ValueError("these measurements have no qd and qdd: filter_measurements first")
        return self.q, self.qd, self.qdd

    def save(self, path: str | Path) -> Path:
        """Write as ``.npz`` (atomically); :func:`load_measurements` reads it back.

        Parameters
        ----------
        path : str or pathlib.Path
            The file to write, named as given (``.npz`` by convention).

        Returns
        -------
        pathlib.Path
            The file written.
        """
        import io

        from .._io import write_bytes_atomic

        arrays: dict[str, Any] = {"t": self.t, "q": self.q, "tau": self.tau}
        if self.qd is not None and self.qdd is not None:
            arrays |= {"qd": self.qd, "qdd": self.qdd}
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        return write_bytes_atomic(Path(path), buf.getvalue())


def _joint_columns(header: list[str], prefix: str) -> list[int]:
    """Indices of ``prefix1..prefixn`` in ``header``, in joint order ([] if none)."""
    found = {}
    for i, name in enumerate(header):
        rest = name[len(prefix) :]
        if name.startswith(prefix) and rest.isdigit():
            found[int(rest)] = i
    if not found:
        return []
    want = list(range(1, max(found) + 1))
    missing = [f"{prefix}{j}" for j in want if j not in found]
    if missing:
        raise ValueError(f"column {missing[0]} is missing (the header has {prefix}{max(found)})")
    return [found[j] for j in want]


def _load_csv(path: Path) -> Measurements:
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"data {str(path)!r} is empty; expected a header t, q1.., tau1..")
    header = [h.strip() for h in rows[0]]
    if "t" not in header:
        raise ValueError(f"column t is missing from the header of {str(path)!r}: {header}")
    cols = {p: _joint_columns(header, p) for p in ("q", "tau", "qd", "qdd")}
    for need in ("q", "tau"):
        if not cols[need]:
            raise ValueError(f"column {need}1 is missing from the header of {str(path)!r}")
    n = len(cols["q"])
    for name in ("tau", "qd", "qdd"):
        if cols[name] and len(cols[name]) != n:
            raise ValueError(
                f"column {name}{min(len(cols[name]), n) + 1}: {name} has "
                f"{len(cols[name])} joints, q has {n}"
            )
    data = np.empty((len(rows) - 1, len(header)))
    for r, row in enumerate(rows[1:], start=1):
        if len(row) != len(header):
            raise ValueError(f"row {r}: {len(row)} values, the header names {len(header)} columns")
        for c, text in enumerate(row):
            try:
                value = float(text)
            except ValueError:
                raise ValueError(f"column {header[c]}, row {r}: {text!r} is not a number") from None
            if not math.isfinite(value):
                raise ValueError(f"column {header[c]}, row {r}: {text!r} is not finite")
            data[r - 1, c] = value

    def take(name: str) -> FloatArray | None:
        return data[:, cols[name]] if cols[name] else None

    return Measurements(
        data[:, header.index("t")],
        data[:, cols["q"]],
        data[:, cols["tau"]],
        take("qd"),
        take("qdd"),
    )


def load_measurements(path: str | Path) -> Measurements:
    """Measurements from a CSV or ``.npz`` file (the module docstring's formats).

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.csv`` (or ``.txt``) or ``.npz`` file.

    Returns
    -------
    Measurements
        ``t``, ``q``, ``tau`` and, where the file has them, ``qd`` and ``qdd``.

    Raises
    ------
    ValueError
        Naming the file, or the column and the row of the first bad value.
    """
    if not isinstance(path, (str, Path)):
        raise TypeError(f"path must be a str or Path, got {type(path).__name__}")
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"data {str(p)!r} is not a file")
    if p.suffix.lower() == ".npz":
        with np.load(p, allow_pickle=False) as z:
            missing = [k for k in ("t", "q", "tau") if k not in z.files]
            if missing:
                raise ValueError(f"data {str(p)!r} has no array {missing[0]!r} (has {z.files})")
            get = {k: z[k] for k in z.files if k in ("t", "q", "tau", "qd", "qdd")}
        return Measurements(get["t"], get["q"], get["tau"], get.get("qd"), get.get("qdd"))
    if p.suffix.lower() in (".csv", ".txt"):
        return _load_csv(p)
    raise ValueError(f"data {str(p)!r} must be a .csv or .npz file")


def simulate_measurements(
    plant: Dynamics,
    model: Dynamics,
    path: JointPath,
    dt: float = 0.001,
    encoder: float = 1e-4,
    torque_noise: float = 0.005,
    seed: int = 0,
    gains: Gains | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[Measurements, Measurements]:
    """ "Measured" data: ``plant`` under computed torque on ``model`` tracking ``path``.

    The plant is integrated by RK4 at ``dt`` (the thesis's integrator moves ``q`` by
    ``1.5 qdd dt^2`` a step, which no continuous motion does, and would bias the accelerations
    differentiated from ``q``). The controller runs every ``dt`` on encoder readings (positions
    quantised to ``encoder`` rad; velocities the plant's); the record holds the quantised
    positions and the applied (held) torques plus white Gaussian noise of standard deviation
    ``torque_noise`` times each joint's torque range (max - min over the run).

    Parameters
    ----------
    plant : Dynamics
        The true arm.
    model : Dynamics
        The computed-torque controller's model.
    path : Quintic, ViaPath, FourierPath or any path
        The motion to track (an exciting path: :func:`optimise_excitation`).
    dt : float, s
        Plant step, controller period and sampling period.
    encoder : float, rad
        Encoder resolution, >= 0 (0: exact positions).
    torque_noise : float
        Noise standard deviation per unit torque range, >= 0.
    seed : int
        Seed of the noise.
    gains : Gains, optional
        The controller's gains; default ``Gains.thesis(plant.n)``.
    progress : callable, optional
        Called with the fraction of the run done.

    Returns
    -------
    measured : Measurements
        ``t, q`` (quantised), ``tau`` (noisy), no ``qd``, ``qdd``; ``tau_sigma`` the noise's
        standard deviations.
    exact : Measurements
        The plant's exact ``q, qd, qdd`` and the noise-free torques.
    """
    check_real("encoder", encoder, low=0.0)
    level = check_real("torque_noise", torque_noise, low=0.0)
    settings = SimulationSettings(
        dt=dt, integrator="rk4", sensing=Sensing(encoder_resolution=encoder)
    )
    law = ComputedTorque(model, Gains.thesis(plant.n) if gains is None else gains, period=dt)
    res = simulate(plant, law, path, settings, progress=progress)
    q = res.q if encoder == 0.0 else encoder * np.round(res.q / encoder)
    sigma = level * (res.tau.max(axis=0) - res.tau.min(axis=0))
    rng = np.random.default_rng(seed)
    tau = res.tau + sigma * rng.standard_normal(res.tau.shape)
    measured = Measurements(res.t, q, tau, tau_sigma=sigma, held=True)
    return measured, Measurements(res.t, res.q, res.tau, res.qd, res.qdd, np.zeros(plant.n))


def filter_measurements(meas: Measurements, cutoff: float = 20.0, order: int = 4) -> Measurements:
    """Velocities and accelerations from positions by zero-phase filtering.

    Positions go through a zero-phase Butterworth low-pass filter (``order``, ``cutoff`` Hz;
    ``scipy.signal.filtfilt``); velocity and acceleration are central differences of the
    filtered positions (``numpy.gradient``). The first and last ``3 / cutoff`` s (the
    filter's start-up) are dropped. The torques stay as measured (:func:`decimate` filters
    them and the regressor alike), except held ones (``meas.held``): the central differences
    of a motion under torques held over each step see, at ``t_k``, the average of the torques
    held before and after it, so those torques become ``(tau[k-1] + tau[k]) / 2`` (without it
    they lead the accelerations by half a step, which biases the estimates).

    Parameters
    ----------
    meas : Measurements
        Raw measurements (positions and torques).
    cutoff : float, Hz
        The low-pass filter's cutoff, below the Nyquist frequency ``0.5 / meas.dt``.
    order : int
        The Butterworth filter's order, >= 1.

    Returns
    -------
    Measurements
        Complete (``qd`` and ``qdd`` set), shorter by the start-up at each end.

    Raises
    ------
    ValueError
        If ``cutoff`` is not below the Nyquist frequency, or too few samples remain.
    """
    fc = check_real("cutoff", cutoff, low=0.0, strict=True)
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise ValueError(f"order must be a positive integer, got {order!r}")
    b, a = _lowpass(order, fc, meas.dt, "cutoff")
    edge = math.ceil(_START_UP / (fc * meas.dt))
    if len(meas.t) <= 2 * edge + 3 * (order + 1):
        raise ValueError(
            f"meas has {len(meas.t)} samples; filtering at {fc:g} Hz needs more than {2 * edge}"
        )
    import scipy.signal  # imported when used: 1 s of import the study's parent never needs

    q = scipy.signal.filtfilt(b, a, meas.q, axis=0)
    qd = np.gradient(q, meas.dt, axis=0)
    qdd = np.gradient(qd, meas.dt, axis=0)
    tau = meas.tau.copy()
    if meas.held:
        tau[1:] = 0.5 * (meas.tau[1:] + meas.tau[:-1])
    keep = slice(edge, len(meas.t) - edge)
    return Measurements(meas.t[keep], q[keep], tau[keep], qd[keep], qdd[keep], meas.tau_sigma)


_START_UP = 3.0
"""Periods of the cutoff frequency dropped at each end of a filtered record."""


def _lowpass(order: int, fc: float, dt: float, name: str) -> tuple[FloatArray, FloatArray]:
    nyquist = 0.5 / dt
    if fc >= nyquist:
        raise ValueError(f"{name} must be below the Nyquist frequency {nyquist:g} Hz, got {fc:g}")
    import scipy.signal

    b, a = scipy.signal.butter(order, fc / nyquist)
    return np.asarray(b, dtype=np.float64), np.asarray(a, dtype=np.float64)


DECIMATION_CUTOFF = 0.8
"""The decimation filter's cutoff as a fraction of the decimated record's Nyquist frequency."""


def decimate(x: FloatArray, dt: float, factor: int, order: int = 4) -> FloatArray:
    """Every ``factor``-th row of ``x`` (N, ...) after a zero-phase Butterworth low-pass at
    ``DECIMATION_CUTOFF`` (0.8) of the new Nyquist frequency, with ``factor / 0.8`` rows dropped
    at each end (the filter's start-up). Applied alike to the regressor's columns and to the
    torques (Gautier's parallel filter), it keeps ``tau = Y beta`` exact for exact data:
    the filter is linear.

    Parameters
    ----------
    x : (N, ...) float ndarray
        Rows sampled every ``dt``.
    dt : float, s
        Sampling period.
    factor : int
        Decimation factor, >= 1 (1: ``x`` as it is).
    order : int
        The Butterworth filter's order.

    Returns
    -------
    (M, ...) float ndarray
        Every ``factor``-th row without the start-up at each end, filtered.
    """
    keep = decimation_rows(x.shape[0], dt, factor)
    if factor == 1:
        return x
    fc = DECIMATION_CUTOFF * 0.5 / (dt * factor)
    b, a = _lowpass(order, fc, dt, "the decimation cutoff")
    import scipy.signal

    out: FloatArray = scipy.signal.filtfilt(b, a, x, axis=0)[keep]
    return out


def decimation_rows(samples: int, dt: float, factor: int) -> slice:
    """The rows :func:`decimate` keeps of ``samples`` rows at ``dt``: every ``factor``-th,
    without ``1 / cutoff`` s at each end."""
    if isinstance(factor, bool) or not isinstance(factor, int) or factor < 1:
        raise ValueError(f"factor must be a positive integer, got {factor!r}")
    if factor == 1:
        return slice(0, samples)
    edge = math.ceil(1.0 / (DECIMATION_CUTOFF * 0.5 / (dt * factor) * dt))
    if samples <= 2 * edge + factor:
        raise ValueError(f"{samples} samples are too few to decimate by {factor}")
    return slice(edge, samples - edge, factor)


REVERSAL_SPEED = 0.05
"""rad/s: a joint slower than this is near a velocity reversal, where Coulomb's ``sign qd`` does
not describe the friction (the joint may stick) and the filtered ``sign qd`` column is smeared
(see :func:`~puma_pin.identify.near_reversal`)."""


def near_reversal(
    meas: Measurements, factor: int, speed: float = REVERSAL_SPEED
) -> NDArray[np.bool_]:
    """(M, n) bool: joint j's equation at each row :func:`decimate` keeps is near a velocity
    reversal, i.e. ``|qd_j| < speed`` somewhere within the decimation filter's reach of it
    (``1 / cutoff`` s, the rows ``decimation_rows`` drops at each end; none for
    ``factor`` 1).

    Why: at a reversal the friction is not ``coulomb sign(qd)``. A joint whose Coulomb friction
    outweighs its inertia sticks there (the friction takes any value in ``[-c, c]`` until the
    controller's error breaks it away), and even without sticking the decimation filter
    smears the step of the ``sign qd`` column over its reach while the measured torque steps
    where the true velocity changes sign. Identification and validation drop these equations
    (the customary practice: the friction model holds away from zero velocity).

    Parameters
    ----------
    meas : Measurements
        Measurements carrying ``qd`` (a simulator's, or :func:`filter_measurements`').
    factor : int
        Decimation factor, as :func:`decimate`.
    speed : float, rad/s
        The speed below which a joint counts as reversing.

    Returns
    -------
    (M, n) bool ndarray
        True where joint j's equation at a kept row is near a reversal.
    """
    check_real("speed", speed, low=0.0)
    if meas.qd is None:
        raise ValueError("meas has no qd: filter_measurements first")
    rows = decimation_rows(len(meas.t), meas.dt, factor)
    slow = np.abs(meas.qd) < speed
    if factor > 1 and slow.any():
        reach = rows.start  # the filter's reach in samples (decimation_rows' edge)
        count = np.cumsum(np.vstack([np.zeros((1, meas.n)), slow]), axis=0)
        lo = np.clip(np.arange(len(meas.t)) - reach, 0, len(meas.t))
        hi = np.clip(np.arange(len(meas.t)) + reach + 1, 0, len(meas.t))
        slow = (count[hi] - count[lo]) > 0
    out: NDArray[np.bool_] = slow[rows]
    return out
