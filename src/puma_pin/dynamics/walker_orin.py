"""Walker & Orin 1982: the mass matrix from Newton-Euler, and forward dynamics (thesis DYPUMA).

* **Method 1** (thesis eq. 4.14): column ``j`` of M is the Newton-Euler torque with ``qd = 0``,
  no gravity, no external load and ``qdd = e_j``; the motor inertias go on the diagonal.
* **Method 3** (composite rigid body): for ``j = n..1`` the links ``j..n`` are lumped into one
  body (mass ``M_j``, first moment ``h_j`` and inertia ``E_j`` about origin j, in frame j). A
  unit acceleration of joint j alone needs the force ``z x h_j`` and the moment ``E_j z`` at
  origin j, which the inward recursion ``f_i = R f_{i+1}``, ``n_i = R n_{i+1} + p_{i+1} x f_i``
  carries to the joints below: ``M_ij = n_i . z``.

Then ``qdd = M^{-1} (tau - b)`` with ``b`` the torque of one Newton-Euler pass at ``qdd = 0``,
solved by Cholesky (:func:`cholesky_solve`, written out so that its operations count too).
Generic in the scalar type like :mod:`~puma_pin.dynamics.newton_euler`; does not use Pinocchio.

References
----------
M. W. Walker, D. E. Orin, "Efficient dynamic computer simulation of robotic mechanisms",
ASME J. Dynamic Systems, Measurement and Control 104, 1982, pp. 205-211.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .newton_euler import ZERO, ChainLink, SinCos, _sincos, link_rotation, rne
from .vec3 import Mat, Vec, add, cross, dot, matadd, matmul, matvec, scale, transpose

__all__ = ["cholesky_solve", "mass_matrix_1", "mass_matrix_3"]


def mass_matrix_1(
    chain: Sequence[ChainLink], q: Sequence[Any], im: Sequence[Any], sincos: SinCos = _sincos
) -> list[list[Any]]:
    """M (n x n nested lists) by Walker & Orin method 1: one Newton-Euler pass per column."""
    n = len(chain)
    zero = [0.0] * n
    cols = []
    for j in range(n):
        e = [0.0] * n
        e[j] = 1.0
        cols.append(rne(chain, q, zero, e, ZERO, sincos=sincos))
    m = [[cols[j][i] for j in range(n)] for i in range(n)]
    for i in range(n):
        m[i][i] = m[i][i] + im[i]
    return m


def _about_origin(mass: Any, first_moment: Vec, inertia: Mat, shift: Vec) -> Mat:
    """Inertia about the point ``-shift`` of a body known about the origin (same axes).

    ``I_B = I_O + M (|s|^2 E - s s^T) + 2 (s.h) E - s h^T - h s^T`` for ``B = O - s``, with
    ``h`` the first moment about O (the general parallel-axis theorem).
    """
    s, h = shift, first_moment
    ss, sh = dot(s, s), dot(s, h)
    diag = mass * ss + 2.0 * sh
    rows = []
    for a in range(3):
        row = []
        for b in range(3):
            v = inertia[a][b] - mass * s[a] * s[b] - s[a] * h[b] - h[a] * s[b]
            row.append(v + diag if a == b else v)
        rows.append((row[0], row[1], row[2]))
    return (rows[0], rows[1], rows[2])


def mass_matrix_3(
    chain: Sequence[ChainLink], q: Sequence[Any], im: Sequence[Any], sincos: SinCos = _sincos
) -> list[list[Any]]:
    """M (n x n nested lists) by Walker & Orin method 3 (composite rigid bodies)."""
    n = len(chain)
    rots = [link_rotation(link, *sincos(q[i] if link.theta == 0.0 else q[i] + link.theta))
            for i, link in enumerate(chain)]  # fmt: skip
    m: list[list[Any]] = [[0.0] * n for _ in range(n)]
    mass_c: Any = 0.0
    h_c: Vec = ZERO
    e_c: Mat = (ZERO, ZERO, ZERO)
    for j in reversed(range(n)):
        link = chain[j]
        # link j about its own origin: first moment m pc, inertia Ic + m (|pc|^2 E - pc pc^T)
        own_h = scale(link.m, link.pc)
        own_e = _about_origin(link.m, ZERO, link.ic, link.pc)  # origin = com - pc
        if j == n - 1:
            mass_c, h_c, e_c = link.m, own_h, own_e
        else:
            r, p = rots[j + 1], chain[j + 1].p  # ^{j}R_{j+1}, ^{j}P_{j+1}
            h_rot = matvec(r, h_c)
            e_rot = matmul(matmul(r, e_c), transpose(r))
            e_here = _about_origin(mass_c, h_rot, e_rot, p)  # origin j = o_{j+1} - p
            h_here = add(h_rot, scale(mass_c, p))
            mass_c = mass_c + link.m
            h_c = add(h_here, own_h)
            e_c = matadd(e_here, own_e)
        # unit acceleration of joint j: force z x h, moment E z (about origin j)
        f: Vec = (-h_c[1], h_c[0], 0.0)
        nm: Vec = (e_c[0][2], e_c[1][2], e_c[2][2])
        m[j][j] = nm[2] + im[j]
        for i in reversed(range(j)):
            r, p = rots[i + 1], chain[i + 1].p
            f = matvec(r, f)
            nm = add(matvec(r, nm), cross(p, f))
            m[i][j] = nm[2]
            m[j][i] = nm[2]
    return m


def cholesky_solve(m: Sequence[Sequence[Any]], b: Sequence[Any]) -> list[Any]:
    """Solve ``M x = b`` for symmetric positive definite M by Cholesky, ``M = L L^T``.

    Raises
    ------
    ValueError
        If M is not positive definite.

    >>> cholesky_solve([[4.0, 2.0], [2.0, 3.0]], [2.0, 1.0])
    [0.5, 0.0]
    """
    n = len(b)
    low: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = m[i][j]
            for k in range(j):
                s = s - low[i][k] * low[j][k]
            if i == j:
                if not s > 0.0:
                    raise ValueError("mass matrix is not positive definite")
                low[i][i] = s.sqrt() if hasattr(s, "sqrt") else math.sqrt(s)
            else:
                low[i][j] = s / low[j][j]
    y: list[Any] = [0.0] * n
    for i in range(n):
        s = b[i]
        for k in range(i):
            s = s - low[i][k] * y[k]
        y[i] = s / low[i][i]
    x: list[Any] = [0.0] * n
    for i in reversed(range(n)):
        s = y[i]
        for k in range(i + 1, n):
            s = s - low[k][i] * x[k]
        x[i] = s / low[i][i]
    return x
