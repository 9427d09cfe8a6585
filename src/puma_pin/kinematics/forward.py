"""Forward kinematics in Craig's modified DH convention (thesis KPUMA / RPUMA).

``T(i-1 -> i) = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i + theta_i) Tz(d_i)``; frame 0 has ``z0`` up
on axis 1 at shoulder height.

References
----------
J. J. Craig, *Introduction to Robotics: Mechanics and Control*, 2nd ed., 1989, eq. 3.6.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_finite_result, check_vector
from ..model.dh import link_transform
from ..model.parameters import AKB86, ArmParameters
from .rotations import check_pose

__all__ = ["link_transforms", "potential_energy", "tool_pose"]


def link_transforms(q: ArrayLike, params: ArmParameters = AKB86) -> FloatArray:
    """(n, 4, 4) poses ``T_0^i`` of every link frame i = 1..n in frame 0 (KPUMA).

    Parameters
    ----------
    q : (n,) float, rad
        Joint angles.
    params : ArmParameters
        The arm; default AKB86.

    Returns
    -------
    (n, 4, 4) float ndarray
        ``out[i]`` is link ``i``'s frame (joint ``i + 1`` in the thesis) in frame 0; lengths m.

    Raises
    ------
    TypeError, ValueError
        Naming ``params`` or ``q`` (not n finite reals).

    Examples
    --------
    >>> t = link_transforms(np.zeros(6))
    >>> np.round(t[3][:3, 3], 4).tolist()  # the wrist centre at the zero pose
    [0.4115, 0.1501, 0.4331]
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    q = check_vector("q", q, params.n)
    out = np.empty((params.n, 4, 4))
    t = np.eye(4)
    for i, link in enumerate(params.links):
        t = t @ link_transform(link.alpha, link.a, q[i] + link.theta, link.d)
        out[i] = t
    return check_finite_result("link_transforms", out, "q or the params' lengths too large")


def potential_energy(q: ArrayLike, params: ArmParameters = AKB86) -> float:
    """Gravitational potential energy ``sum_i m_i g z_i`` of the link centres of mass, J.

    Parameters
    ----------
    q : (n,) float, rad
        Joint angles.
    params : ArmParameters
        The arm; default AKB86.

    Returns
    -------
    float, J
        Zero with every centre of mass at the height of frame 0 (the shoulder).

    Examples
    --------
    >>> lowered = np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0])  # q2 > 0 swings the upper arm down
    >>> potential_energy(lowered) < potential_energy(np.zeros(6))
    True
    """
    ts = link_transforms(q, params)
    heights = [(t @ np.append(k.com_array, 1.0))[2] for t, k in zip(ts, params.links, strict=True)]
    energy = float(params.gravity * np.dot(params.masses, heights))
    if not math.isfinite(energy):
        raise ValueError("potential_energy is not finite for this input (params too heavy)")
    return energy


def tool_pose(
    q: ArrayLike, params: ArmParameters = AKB86, tool: ArrayLike | None = None
) -> FloatArray:
    """(4, 4) pose of the last frame, ``T_0^n``, optionally times a ``tool`` (4, 4) transform.

    Parameters
    ----------
    q : (n,) float, rad
        Joint angles.
    params : ArmParameters
        The arm; default AKB86.
    tool : (4, 4) float, optional
        Rigid transform from frame n to the tool frame (lengths m); default none (the flange).

    Returns
    -------
    (4, 4) float ndarray
        ``T_0^n`` or ``T_0^n tool``: rotation and position (m) in frame 0.

    Raises
    ------
    ValueError
        If ``tool`` is not a rigid transform (rotation with det +1, last row 0 0 0 1).

    Examples
    --------
    >>> np.round(tool_pose(np.zeros(6))[:3, 3], 4).tolist()  # the flange at the zero pose (d6 = 0)
    [0.4115, 0.1501, 0.4331]
    >>> tool_pose(np.zeros(6), tool=np.diag([2.0, 1.0, 1.0, 1.0]))
    Traceback (most recent call last):
    ...
    ValueError: tool must be a rigid transform (rotation with det +1, last row 0 0 0 1)
    """
    t = link_transforms(q, params)[-1]
    if tool is not None:
        t = check_finite_result("tool_pose", t @ check_pose("tool", tool), "tool too far away")
    out: FloatArray = t
    return out
