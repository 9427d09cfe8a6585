"""Rotations, Z-Y-X Euler angles and rigid transforms (Craig, *Introduction to Robotics*, ch. 2).

References
----------
J. J. Craig, *Introduction to Robotics: Mechanics and Control*, 2nd ed., 1989, eq. 2.64-2.66.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_vector

__all__ = [
    "check_pose",
    "euler_zyx_to_matrix",
    "matrix_to_euler_zyx",
    "pose",
    "rigid_inverse",
    "rot_x",
    "rot_y",
    "rot_z",
]


def rot_x(a: float) -> FloatArray:
    """(3, 3) rotation about x by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> FloatArray:
    """(3, 3) rotation about y by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """(3, 3) rotation about z by ``a`` rad."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zyx_to_matrix(alpha: float, beta: float, gamma: float) -> FloatArray:
    """(3, 3) ``R = Rz(alpha) Ry(beta) Rx(gamma)``: Craig's Z-Y-X Euler angles (eq. 2.64).

    >>> r = euler_zyx_to_matrix(0.1, 0.2, 0.3)
    >>> bool(np.allclose(r, rot_z(0.1) @ rot_y(0.2) @ rot_x(0.3)))
    True
    """
    return rot_z(alpha) @ rot_y(beta) @ rot_x(gamma)


def matrix_to_euler_zyx(r: ArrayLike) -> tuple[float, float, float]:
    """``(alpha, beta, gamma)`` of a rotation matrix (Craig eq. 2.66), ``beta`` in [-pi/2, pi/2].

    At ``beta = +-pi/2`` (gimbal lock) only ``alpha -+ gamma`` is defined: ``alpha = 0`` is chosen.

    >>> [round(x, 12) for x in matrix_to_euler_zyx(euler_zyx_to_matrix(0.1, 0.2, 0.3))]
    [0.1, 0.2, 0.3]
    """
    m = np.asarray(r, dtype=np.float64)
    if m.shape != (3, 3):
        raise ValueError(f"r must have shape (3, 3), got {m.shape}")
    cb = math.hypot(m[0, 0], m[1, 0])
    beta = math.atan2(-m[2, 0], cb)
    if cb < 1e-12:
        return 0.0, beta, math.copysign(1.0, beta) * math.atan2(m[0, 1], m[1, 1])
    return math.atan2(m[1, 0], m[0, 0]), beta, math.atan2(m[2, 1], m[2, 2])


def pose(
    position: ArrayLike, alpha: float = 0.0, beta: float = 0.0, gamma: float = 0.0
) -> FloatArray:
    """(4, 4) homogeneous pose from a position (3,) m and Z-Y-X Euler angles, rad."""
    t = np.eye(4)
    t[:3, :3] = euler_zyx_to_matrix(alpha, beta, gamma)
    t[:3, 3] = check_vector("position", position, 3)
    return t


def rigid_inverse(t: FloatArray) -> FloatArray:
    """(4, 4) inverse of a rigid transform, ``[R^T, -R^T p]`` (no general matrix inverse).

    >>> t = pose((1.0, 2.0, 3.0), 0.3, 0.2, 0.1)
    >>> bool(np.allclose(rigid_inverse(t) @ t, np.eye(4)))
    True
    """
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def check_pose(name: str, t: ArrayLike, tol: float = 1e-9) -> FloatArray:
    """Validate a 4x4 rigid transform (orthonormal rotation, det +1, last row 0 0 0 1)."""
    m = np.asarray(t, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"{name} must have shape (4, 4), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite")
    r = m[:3, :3]
    if (
        np.max(np.abs(r.T @ r - np.eye(3))) > tol
        or abs(np.linalg.det(r) - 1.0) > tol
        or np.max(np.abs(m[3] - [0.0, 0.0, 0.0, 1.0])) > tol
    ):
        raise ValueError(
            f"{name} must be a rigid transform (rotation with det +1, last row 0 0 0 1)"
        )
    return m
