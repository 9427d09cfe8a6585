"""Input validation at the library's boundary, shared by every layer.

Public functions validate their arguments once with these; inner loops (the simulator, batch
kernels) call unchecked kernels. The fast path costs a type test and one sum: a float64 array of
the right shape whose sum is finite is finite (a sum of finite values is finite or overflows to
inf; any NaN or inf makes it non-finite). Only when that test fails does the full check run, to
tell overflow from a real NaN or inf and to name the offending entries.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FloatArray",
    "check_batch",
    "check_choice",
    "check_finite_result",
    "check_names",
    "check_real",
    "check_state",
    "check_vector",
]

FloatArray = NDArray[np.float64]

_F64 = np.dtype(np.float64)
_REAL_KINDS = frozenset("iuf")  # integer, unsigned and floating dtypes; not bool, complex, text


def _as_real(name: str, x: Any, want: str) -> FloatArray:
    """``x`` as a float64 array, refusing text, complex, booleans and objects by name."""
    if isinstance(x, (str, bytes)):
        raise TypeError(f"{name} must be a real array of shape {want}, got a string {x!r}")
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as exc:  # ragged sequences
        raise TypeError(f"{name} must be a real array of shape {want}, got {x!r}") from exc
    if raw.dtype.kind not in _REAL_KINDS:
        raise TypeError(
            f"{name} must be a real array of shape {want}, got dtype {raw.dtype} ({x!r})"
        )
    return raw.astype(np.float64, copy=False)


def check_vector(name: str, x: ArrayLike, n: int) -> FloatArray:
    """Validate one vector: float64, shape ``(n,)``, finite.

    Raises
    ------
    TypeError
        For text, complex, boolean or object input, naming the argument.
    ValueError
        Naming the argument and the expected shape, or the non-finite entries.

    >>> check_vector("q", [0, 1, 2], 3)
    array([0., 1., 2.])
    >>> check_vector("q", [0, 1], 3)
    Traceback (most recent call last):
    ...
    ValueError: q must have shape (3,), got (2,)
    >>> check_vector("q", [1j, 0, 0], 3)
    Traceback (most recent call last):
    ...
    TypeError: q must be a real array of shape (3,), got dtype complex128 ([1j, 0, 0])
    """
    if type(x) is np.ndarray and x.dtype is _F64 and x.shape == (n,):
        if math.isfinite(sum(x.tolist())):
            return x
        arr = x
    else:
        arr = _as_real(name, x, f"({n},)")
        if arr.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def check_state(
    n: int,
    a: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    names: tuple[str, str, str] = ("q", "qd", "qdd"),
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Three vectors of shape ``(n,)`` at once (a state and its third argument), as
    :func:`check_vector` would check each, with one fast test for the common case.

    >>> q, qd, tau = check_state(2, [0, 1], [2, 3], [4, 5], ("q", "qd", "tau"))
    >>> tau
    array([4., 5.])
    """
    try:  # the common case in one test: float64 arrays of the right shape, all finite
        if (
            a.shape == b.shape == c.shape == (n,)  # type: ignore[union-attr]
            and a.dtype is b.dtype is c.dtype is _F64  # type: ignore[union-attr]
            and math.isfinite(sum([*a.tolist(), *b.tolist(), *c.tolist()]))  # type: ignore[union-attr]
        ):
            return a, b, c  # type: ignore[return-value]
    except AttributeError:
        pass
    return check_vector(names[0], a, n), check_vector(names[1], b, n), check_vector(names[2], c, n)


def check_batch(name: str, x: ArrayLike, n: int, rows: int | None = None) -> FloatArray:
    """Validate a batch: float64, shape ``(N, n)``, finite (``N == rows`` if given).

    >>> check_batch("q", np.zeros((2, 3)), 3).shape
    (2, 3)
    >>> check_batch("qd", np.zeros((2, 3)), 3, rows=4)
    Traceback (most recent call last):
    ...
    ValueError: qd must have shape (4, 3), got (2, 3)
    """
    want = f"({rows if rows is not None else 'N'}, {n})"
    arr = _as_real(name, x, want)
    if arr.ndim != 2 or arr.shape[1] != n or (rows is not None and arr.shape[0] != rows):
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not math.isfinite(float(arr.sum())) and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0].tolist()
        raise ValueError(f"{name} must be finite; first non-finite entry at {bad}")
    return arr


def check_choice(name: str, x: Any, choices: Any) -> str:
    """Validate a name among ``choices`` (a tuple, listed in its order; a dict's keys or a set,
    listed sorted).

    >>> check_choice("integrator", "rk4", ("rk4", "euler"))
    'rk4'
    >>> check_choice("integrator", ["rk4"], {"rk4": 1, "euler": 2})
    Traceback (most recent call last):
    ...
    TypeError: integrator must be one of ['euler', 'rk4'], got ['rk4']
    """
    known = choices if isinstance(choices, tuple) else sorted(choices)  # a tuple in its order
    if not isinstance(x, str):
        raise TypeError(f"{name} must be one of {known}, got {x!r}")
    if x not in choices:
        raise ValueError(f"{name} must be one of {known}, got {x!r}")
    return x


def check_finite_result(what: str, x: FloatArray, cause: str) -> FloatArray:
    """``x`` if all finite, else a :class:`ValueError` saying ``what`` overflowed and ``cause``
    (the argument to blame): finite input can overflow (``qd = 1e308`` times a lever arm).

    >>> check_finite_result("jacobian_dot", np.array([np.inf]), "qd too large")
    Traceback (most recent call last):
    ...
    ValueError: jacobian_dot is not finite for this input (qd too large)
    """
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{what} is not finite for this input ({cause})")
    return x


def check_names(name: str, x: Any) -> tuple[str, ...]:
    """Validate a sequence of names (strings; a single string is not a sequence of names).

    >>> check_names("names", ["Im1", "Im2"])
    ('Im1', 'Im2')
    >>> check_names("names", "Im1")
    Traceback (most recent call last):
    ...
    TypeError: names must be a sequence of names (strings), got 'Im1'
    """
    message = f"{name} must be a sequence of names (strings), got {x!r}"
    if isinstance(x, (str, bytes)):
        raise TypeError(message)
    try:
        out = tuple(x)
    except TypeError:
        raise TypeError(message) from None
    if not all(isinstance(v, str) for v in out):
        raise TypeError(message)
    return out


def check_real(name: str, x: Any, low: float | None = None, strict: bool = False) -> float:
    """Validate one real number (not bool), finite, and ``>= low`` (``> low`` if ``strict``).

    Accepts Python and NumPy integers and floats (``np.float32(2.3)`` included).

    >>> check_real("mass", np.float32(2.5), low=0.0)
    2.5
    >>> check_real("mass", True)
    Traceback (most recent call last):
    ...
    TypeError: mass must be a real number, got True
    """
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {x!r}")
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    if low is not None and (v <= low if strict else v < low):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low:g}, got {v:g}")
    return v
