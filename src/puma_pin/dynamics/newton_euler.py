"""Recursive Newton-Euler inverse dynamics in Craig's modified-DH frames (thesis eq. 4.12-4.13).

The thesis's IDPUMA (its "forward dynamics": torques from motion). Outward iteration ``i = 0..5``
(Craig, *Introduction to Robotics*, eq. 6.45-6.50; thesis chapter 4)::

    w_{i+1}   = R^T w_i + qd_{i+1} z
    wd_{i+1}  = R^T wd_i + (R^T w_i) x qd_{i+1} z + qdd_{i+1} z
    vd_{i+1}  = R^T (wd_i x p_{i+1} + w_i x (w_i x p_{i+1}) + vd_i)
    vdc_{i+1} = wd_{i+1} x pc_{i+1} + w_{i+1} x (w_{i+1} x pc_{i+1}) + vd_{i+1}
    F_{i+1}   = m_{i+1} vdc_{i+1}                                        (eq. 4.12)
    N_{i+1}   = Ic_{i+1} wd_{i+1} + w_{i+1} x Ic_{i+1} w_{i+1}           (eq. 4.13)

and inward iteration ``i = 6..1``::

    f_i   = R_{i+1} f_{i+1} + F_i
    n_i   = N_i + R_{i+1} n_{i+1} + pc_i x F_i + p_{i+1} x R_{i+1} f_{i+1}
    tau_i = n_i . z

with ``R = ^iR_{i+1}`` and ``p_{i+1} = ^iP_{i+1}``. Gravity enters as a base acceleration,
``vd_0 = -g`` (pointing up), and an external load as the force ``f_7`` and moment ``n_7`` of the
imaginary link 7 (the force the hand exerts on the environment, at frame 6's origin).

The recursion is written with :mod:`~puma_pin.dynamics.vec3` on any scalar type, so the same code
yields floats or operation counts (:mod:`~puma_pin.dynamics.opcount`). This module does not use
Pinocchio.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..model.dh import dh_origin, dh_rotation
from ..model.parameters import AKB86, ArmParameters  # noqa: F401 (doctest)
from .vec3 import Mat, Vec, add, cross, matvec, matvec_t, scale

__all__ = ["ChainLink", "build_chain", "link_rotation", "rne"]

SinCos = Callable[[Any], tuple[Any, Any]]
ZERO: Vec = (0.0, 0.0, 0.0)


def _snap(x: float) -> float:
    """Round-off of cos/sin of multiples of 90 degrees to the exact 0 or +-1."""
    for exact in (0.0, 1.0, -1.0):
        if abs(x - exact) < 1e-15:
            return exact
    return x


def _sincos(x: float) -> tuple[float, float]:
    return math.sin(x), math.cos(x)


@dataclass(frozen=True)
class ChainLink:
    """One link as the recursion sees it (all in link frame i; read-only).

    ============ =================================================================
    field        meaning
    ============ =================================================================
    ca, sa       cos and sin of the twist alpha_{i-1} (snapped to 0 / +-1)
    p            ^{i-1}P_i, origin of frame i in frame i-1, m
    theta        joint-angle offset, rad
    m            mass, kg
    pc           centre of mass, m
    ic           inertia about the centre of mass, kg m^2 (3x3 rows)
    ============ =================================================================
    """

    ca: float
    sa: float
    p: Vec
    theta: float
    m: float
    pc: Vec
    ic: Mat


def build_chain(params: ArmParameters) -> tuple[ChainLink, ...]:
    """The recursion's view of a parameter set.

    >>> build_chain(AKB86)[1].p
    (0.0, 0.2435, 0.0)
    """
    out = []
    for link in params.links:
        ca, sa = _snap(math.cos(link.alpha)), _snap(math.sin(link.alpha))
        i = link.inertia_matrix
        out.append(
            ChainLink(
                ca=ca,
                sa=sa,
                p=dh_origin(ca, sa, link.a, link.d),
                theta=link.theta,
                m=link.mass,
                pc=link.com,
                ic=(tuple(i[0]), tuple(i[1]), tuple(i[2])),
            )
        )
    return tuple(out)


def link_rotation(link: ChainLink, s: Any, c: Any) -> Mat:
    """``^{i-1}R_i = Rx(alpha_{i-1}) Rz(theta_i)`` from ``s, c = sin, cos theta_i``."""
    return dh_rotation(link.ca, link.sa, c, s)


def rne(
    chain: Sequence[ChainLink],
    q: Sequence[Any],
    qd: Sequence[Any],
    qdd: Sequence[Any],
    base_acc: Vec,
    f_tip: Vec = ZERO,
    n_tip: Vec = ZERO,
    sincos: SinCos = _sincos,
) -> list[Any]:
    """Rigid-body joint torques by the recursive Newton-Euler algorithm (no motor inertia).

    Parameters
    ----------
    chain : the links, from :func:`build_chain`
    q, qd, qdd : (n,) scalars, rad, rad/s, rad/s^2
    base_acc : 3 scalars, m/s^2
        ``vd_0`` in frame 0: ``(0, 0, g)`` includes gravity, zeros leave it out.
    f_tip, n_tip : 3 scalars each, N and N m
        Force and moment of the imaginary link 7, in frame n (Craig's ``f_{n+1}, n_{n+1}``).
    sincos : callable
        ``x -> (sin x, cos x)``; swapped for counting operations.

    Returns
    -------
    list of n scalars, N m
    """
    n = len(chain)
    rots: list[Mat] = []
    forces: list[Vec] = []
    moments: list[Vec] = []
    w, wd, vd = ZERO, ZERO, base_acc
    for i, link in enumerate(chain):
        angle = q[i] if link.theta == 0.0 else q[i] + link.theta
        s, c = sincos(angle)
        r = link_rotation(link, s, c)  # ^{i}R_{i+1} in Craig's numbering (1-based links)
        rots.append(r)
        vd = matvec_t(r, add(add(cross(wd, link.p), cross(w, cross(w, link.p))), vd))
        rw, rwd = matvec_t(r, w), matvec_t(r, wd)
        w = (rw[0], rw[1], rw[2] + qd[i])
        wd = (rwd[0] + rw[1] * qd[i], rwd[1] - rw[0] * qd[i], rwd[2] + qdd[i])  # + (R^T w) x qd z
        vdc = add(add(cross(wd, link.pc), cross(w, cross(w, link.pc))), vd)
        forces.append(scale(link.m, vdc))  # eq. 4.12
        moments.append(add(matvec(link.ic, wd), cross(w, matvec(link.ic, w))))  # eq. 4.13
    tau: list[Any] = [0.0] * n
    f, nm = f_tip, n_tip
    for i in reversed(range(n)):
        link = chain[i]
        if i == n - 1:
            rf, rn, p_next = f, nm, ZERO  # link 7 sits at frame n, unrotated
        else:
            rf, rn, p_next = matvec(rots[i + 1], f), matvec(rots[i + 1], nm), chain[i + 1].p
        f = add(rf, forces[i])
        nm = add(add(add(moments[i], rn), cross(link.pc, forces[i])), cross(p_next, rf))
        tau[i] = nm[2]
    return tau
