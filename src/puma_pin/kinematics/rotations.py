"""Rotations, Z-Y-X Euler angles and rigid transforms (Craig, *Introduction to Robotics*, ch. 2).

What goes through :mod:`scipy.spatial.transform` and what stays written out, and why:

* Euler angles to a matrix: ``Rotation.from_euler("ZYX", ...)`` (upper case: intrinsic axes, so
  ``R = Rz(alpha) Ry(beta) Rx(gamma)``, Craig eq. 2.64).
* Matrix to Euler angles: written out (Craig eq. 2.66, with gamma taken from the well-conditioned
  row of ``Rz(alpha)^T R``). SciPy's ``as_euler`` treats every ``|beta -+ pi/2| < 1e-7`` as gimbal
  lock, sets the *third* angle to 0 and warns; at ``beta = pi/2 - 1e-9`` its round trip is off
  by 1e-9, this one by under 1e-15 (``tests/kinematics/test_rotations.py`` checks 1e-14); and it
  takes 50 us against this one's 13 us, validation included.
* ``rot_x``, ``rot_y``, ``rot_z``: the three elementary rotations, written out. They appear
  inside formulas (the inverse kinematics' wrist, ``Rz(q5)^T Ry(q4) M``), where they read like
  the derivation, and cost 1 us against SciPy's 15 us per rotation.
* ``rigid_inverse``: ``[R^T, -R^T p]``, the textbook formula. NumPy only has the general
  ``np.linalg.inv``; Pinocchio's ``SE3.inverse`` would pull Pinocchio into the hand-written
  Lagrange-Euler model, which must stay independent of it.
* Interpolation of orientations (the straight-line planner): SciPy's quaternion ``Slerp``.

References
----------
J. J. Craig, *Introduction to Robotics: Mechanics and Control*, 2nd ed., 1989, eq. 2.64-2.66.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from .._checks import FloatArray, _as_real, check_real, check_vector

__all__ = [
    "check_pose",
    "check_rotation",
    "euler_zyx_to_matrix",
    "matrix_to_euler_zyx",
    "pose",
    "rigid_inverse",
    "rot_x",
    "rot_y",
    "rot_z",
]


def rot_x(a: float) -> FloatArray:
    """(3, 3) rotation about x by ``a`` rad (unchecked: a building block of formulas)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> FloatArray:
    """(3, 3) rotation about y by ``a`` rad (unchecked: a building block of formulas)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """(3, 3) rotation about z by ``a`` rad (unchecked: a building block of formulas)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zyx_to_matrix(alpha: float, beta: float, gamma: float) -> FloatArray:
    """(3, 3) ``R = Rz(alpha) Ry(beta) Rx(gamma)``: Craig's Z-Y-X Euler angles, rad (Craig 2.64).

    Any finite angles are accepted (``beta`` need not lie in [-pi/2, pi/2]).

    Parameters
    ----------
    alpha, beta, gamma : float, rad
        Rotations about z, then the new y, then the new x.

    Returns
    -------
    (3, 3) float ndarray
        The rotation matrix.

    Raises
    ------
    TypeError, ValueError
        If an angle is not a finite real number, naming it.

    Examples
    --------
    >>> r = euler_zyx_to_matrix(0.1, 0.2, 0.3)
    >>> bool(np.allclose(r, rot_z(0.1) @ rot_y(0.2) @ rot_x(0.3)))
    True
    """
    angles = [check_real("alpha", alpha), check_real("beta", beta), check_real("gamma", gamma)]
    out: FloatArray = Rotation.from_euler("ZYX", angles).as_matrix()
    return out


_GIMBAL_LOCK = 1e-12  # |cos beta| below this: alpha is not defined by the matrix, alpha = 0


def matrix_to_euler_zyx(r: ArrayLike) -> tuple[float, float, float]:
    """``(alpha, beta, gamma)`` of a rotation matrix (Craig 2.66), ``beta`` in [-pi/2, pi/2].

    ``beta = atan2(-r31, hypot(r11, r21))``, ``alpha = atan2(r21, r11)``; ``gamma`` then comes
    from the second row of ``Rz(alpha)^T R = Ry(beta) Rx(gamma)``, which is ``(0, c_gamma,
    -s_gamma)`` whatever beta is, so ``euler_zyx_to_matrix`` of the result gives ``r`` back to
    round-off also next to gimbal lock (there alpha itself is ill-conditioned, by
    ``eps / |cos beta|``, but gamma follows it).

    **Gimbal lock**: where ``|cos beta| < 1e-12`` (beta = +-pi/2 to round-off) only
    ``alpha - gamma`` (beta = +pi/2) or ``alpha + gamma`` (beta = -pi/2) is defined; the choice
    is ``alpha = 0``, so ``gamma = gamma_in - alpha_in`` or ``gamma_in + alpha_in`` (wrapped
    to (-pi, pi]).

    Parameters
    ----------
    r : (3, 3) float
        A rotation matrix (orthonormal to 1e-9, det +1).

    Returns
    -------
    alpha, beta, gamma : float, rad
        ``beta`` in [-pi/2, pi/2], the others in (-pi, pi]; ``alpha = 0`` at gimbal lock.

    Raises
    ------
    ValueError
        If ``r`` is not a rotation matrix.

    Examples
    --------
    >>> [round(x, 12) for x in matrix_to_euler_zyx(euler_zyx_to_matrix(0.1, 0.2, 0.3))]
    [0.1, 0.2, 0.3]
    >>> [round(x, 12) for x in matrix_to_euler_zyx(euler_zyx_to_matrix(0.5, np.pi / 2, 0.2))]
    [0.0, 1.570796326795, -0.3]
    """
    m = check_rotation("r", r)
    cb = math.hypot(m[0, 0], m[1, 0])
    beta = math.atan2(-m[2, 0], cb)
    alpha = 0.0 if cb < _GIMBAL_LOCK else math.atan2(m[1, 0], m[0, 0])
    ca, sa = math.cos(alpha), math.sin(alpha)
    gamma = math.atan2(sa * m[0, 2] - ca * m[1, 2], ca * m[1, 1] - sa * m[0, 1])
    return alpha, beta, gamma


def pose(
    position: ArrayLike, alpha: float = 0.0, beta: float = 0.0, gamma: float = 0.0
) -> FloatArray:
    """(4, 4) homogeneous pose from a position (3,) m and Z-Y-X Euler angles, rad.

    Parameters
    ----------
    position : (3,) float, m
        The frame's origin.
    alpha, beta, gamma : float, rad
        Its orientation, as :func:`euler_zyx_to_matrix`; default none.

    Returns
    -------
    (4, 4) float ndarray
        ``[[R, position], [0, 0, 0, 1]]``.

    Raises
    ------
    TypeError, ValueError
        Naming ``position``, ``alpha``, ``beta`` or ``gamma`` if it is not finite and real.

    Examples
    --------
    >>> pose((1.0, 2.0, 3.0), gamma=float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: gamma must be finite, got nan
    """
    t = np.eye(4)
    t[:3, 3] = check_vector("position", position, 3)
    t[:3, :3] = euler_zyx_to_matrix(alpha, beta, gamma)
    return t


def rigid_inverse(t: FloatArray) -> FloatArray:
    """(4, 4) inverse of a rigid transform, ``[R^T, -R^T p]`` (no general matrix inverse).

    Unchecked (an inner-loop kernel); validate with :func:`check_pose` at the boundary.

    >>> t = pose((1.0, 2.0, 3.0), 0.3, 0.2, 0.1)
    >>> bool(np.allclose(rigid_inverse(t) @ t, np.eye(4)))
    True
    """
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def check_rotation(name: str, r: ArrayLike, tol: float = 1e-9) -> FloatArray:
    """Validate a (3, 3) rotation matrix: real, finite, ``R^T R = I`` and ``det R = 1`` to ``tol``.

    >>> check_rotation("r", np.diag([1.0, 1.0, -1.0]))
    Traceback (most recent call last):
    ...
    ValueError: r must be a rotation matrix (R^T R = I, det +1 to 1e-09)
    """
    m = _as_real(name, r, "(3, 3)")
    if m.shape != (3, 3):
        raise ValueError(f"{name} must have shape (3, 3), got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite")
    if np.max(np.abs(m.T @ m - np.eye(3))) > tol or abs(np.linalg.det(m) - 1.0) > tol:
        raise ValueError(f"{name} must be a rotation matrix (R^T R = I, det +1 to {tol:g})")
    return m


def check_pose(name: str, t: ArrayLike, tol: float = 1e-9) -> FloatArray:
    """Validate a 4x4 rigid transform (orthonormal rotation, det +1, last row 0 0 0 1).

    Raises
    ------
    TypeError
        For text, complex, boolean or object input, naming the argument.
    ValueError
        Naming the argument, for a wrong shape, a non-finite entry or a non-rigid transform.
    """
    m = _as_real(name, t, "(4, 4)")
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
