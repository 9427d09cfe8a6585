"""Tiny 3-D primitives on tuples, generic in the scalar type.

The hand-written recursions (:mod:`~puma_pin.dynamics.newton_euler`,
:mod:`~puma_pin.dynamics.walker_orin`) are written with these so that one code path runs on floats
for results and on :class:`~puma_pin.dynamics.opcount.CountingFloat` for operation counts. A vector
is a 3-tuple, a matrix a 3-tuple of row 3-tuples; nothing here knows about frames, each caller says
which frame a vector is in.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "add",
    "cross",
    "dot",
    "matadd",
    "matmul",
    "matvec",
    "matvec_t",
    "scale",
    "transpose",
]

Vec = tuple[Any, Any, Any]
Mat = tuple[Vec, Vec, Vec]


def add(a: Vec, b: Vec) -> Vec:
    """``a + b``.

    >>> add((1.0, 2.0, 3.0), (1.0, 1.0, 1.0))
    (2.0, 3.0, 4.0)
    """
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(s: Any, a: Vec) -> Vec:
    """``s a`` for a scalar ``s``."""
    return (s * a[0], s * a[1], s * a[2])


def dot(a: Vec, b: Vec) -> Any:
    """``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> Vec:
    """``a x b``.

    >>> cross((1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    (0.0, 0.0, 1.0)
    """
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def matvec(m: Mat, v: Vec) -> Vec:
    """``M v``: with ``M = ^iR_j`` it maps a vector from frame j to frame i."""
    return (dot(m[0], v), dot(m[1], v), dot(m[2], v))


def matvec_t(m: Mat, v: Vec) -> Vec:
    """``M^T v``: with ``M = ^iR_j`` it maps a vector from frame i to frame j."""
    return (
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    )


def transpose(m: Mat) -> Mat:
    """``M^T``."""
    return (
        (m[0][0], m[1][0], m[2][0]),
        (m[0][1], m[1][1], m[2][1]),
        (m[0][2], m[1][2], m[2][2]),
    )


def matmul(a: Mat, b: Mat) -> Mat:
    """``A B``."""
    bt = transpose(b)
    return (
        (dot(a[0], bt[0]), dot(a[0], bt[1]), dot(a[0], bt[2])),
        (dot(a[1], bt[0]), dot(a[1], bt[1]), dot(a[1], bt[2])),
        (dot(a[2], bt[0]), dot(a[2], bt[1]), dot(a[2], bt[2])),
    )


def matadd(a: Mat, b: Mat) -> Mat:
    """``A + B``."""
    return (add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2]))
