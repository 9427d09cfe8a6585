"""Craig's modified Denavit-Hartenberg convention: the one joint transform of the library.

``T(i-1 -> i) = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`` (Craig eq. 3.6). Kinematics, the
Newton-Euler recursion and the URDF generator all build their joint transforms from
:func:`dh_rotation` and :func:`dh_origin`; :func:`link_transform` assembles the 4x4 from them.

References
----------
J. J. Craig, *Introduction to Robotics: Mechanics and Control*, 2nd ed., 1989, eq. 3.6.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._checks import FloatArray
from .parameters import ArmParameters

__all__ = ["check_puma_geometry", "dh_origin", "dh_rotation", "link_transform"]

Rows = tuple[tuple[Any, Any, Any], tuple[Any, Any, Any], tuple[Any, Any, Any]]


def dh_rotation(ca: Any, sa: Any, c: Any, s: Any) -> Rows:
    """``^{i-1}R_i = Rx(alpha) Rz(theta)`` as nested rows, from ``ca, sa = cos, sin alpha`` and
    ``c, s = cos, sin theta``; generic in the scalar type (floats, operation counters).

    >>> dh_rotation(1.0, 0.0, 0.0, 1.0)[0]  # Rz(90 deg): x1 along y0
    (0.0, -1.0, 0.0)
    """
    return ((c, -s, 0.0), (s * ca, c * ca, -sa), (s * sa, c * sa, ca))


def dh_origin(ca: Any, sa: Any, a: Any, d: Any) -> tuple[Any, Any, Any]:
    """``^{i-1}P_i``, origin of frame i in frame i-1: ``(a, 0, 0) + Rx(alpha) (0, 0, d)``.

    >>> dh_origin(0.0, -1.0, 0.0, 0.2435)  # AKB86 joint 2 (alpha = -90 deg)
    (0.0, 0.2435, 0.0)
    """
    return (a, -sa * d + 0.0, ca * d + 0.0)


def link_transform(alpha: float, a: float, theta: float, d: float) -> FloatArray:
    """(4, 4) ``T(i-1 -> i)`` of one modified-DH link (Craig eq. 3.6).

    >>> float(link_transform(0.0, 1.0, 0.0, 0.0)[0, 3])
    1.0
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    out = np.eye(4)
    out[:3, :3] = dh_rotation(ca, sa, math.cos(theta), math.sin(theta))
    out[:3, 3] = dh_origin(ca, sa, a, d)
    return out


_PUMA_ALPHAS = (0.0, -math.pi / 2, 0.0, math.pi / 2, -math.pi / 2, math.pi / 2)


def check_puma_geometry(params: ArmParameters) -> None:
    """Raise ``ValueError`` unless ``params`` has the AKB86 PUMA kinematic structure.

    Six joints; twists (0, -90, 0, 90, -90, 90) degrees; ``a0 = d1 = a1 = 0``; a spherical wrist
    (``a4 = d5 = a5 = d6 = 0``); no angle offsets. The closed forms (inverse kinematics, the
    explicit model) hold only for it; lengths ``d2, a2, d3, a3, d4`` are free.
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    if params.n != 6:
        raise ValueError(f"params must have six joints for the PUMA closed forms, got {params.n}")
    links = params.links
    for i, (link, alpha) in enumerate(zip(links, _PUMA_ALPHAS, strict=True)):
        if abs(link.alpha - alpha) > 1e-12 or link.theta != 0.0:
            raise ValueError(f"params: joint {i} must have twist {alpha:+.4f} rad and no offset")
    if not links[0].a == links[0].d == links[1].a == 0.0:
        raise ValueError("params: the PUMA closed forms need a0 = d1 = a1 = 0")
    if not links[4].a == links[4].d == links[5].a == links[5].d == 0.0:
        raise ValueError(
            "params: the PUMA closed forms need a spherical wrist (a4 = d5 = a5 = d6 = 0)"
        )
