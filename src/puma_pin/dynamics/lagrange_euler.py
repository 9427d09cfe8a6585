"""Lagrange-Euler dynamics from link transforms and their derivatives (thesis eq. 4.1-4.10).

The slow reference (Uicker 1965, Kahn 1969; Paul 1981). With ``T_p = T_0^p`` the link poses,
``U_pj = dT_p/dq_j`` and ``U_pjk = d^2 T_p / dq_j dq_k``, the pseudo-inertia ``J_p = int r r^T dm``
(4x4, about frame p's origin) and ``g = (0, 0, -9.81, 0)``, the thesis's eq. 4.9 reads::

    D_ik  = sum_{p >= max(i, k)}    Tr(U_pk J_p U_pi^T)
    h_ikm = sum_{p >= max(i, k, m)} Tr(U_pkm J_p U_pi^T),     h_i = sum_km h_ikm qd_k qd_m
    G_i   = sum_{p >= i} -m_p g^T U_pi rbar_p

and ``tau = (D + diag(Im)) qdd + h + G + tau_f`` (eq. 4.1, 4.11). In Craig's modified DH
convention the joint-j rotation acts in frame j, so ``U_pj = T_0^j Q T_j^p`` with
``Q = [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]`` (not ``T_0^{j-1} Q T_{j-1}^p``
as in standard DH). This module does not use Pinocchio.

References
----------
R. P. Paul, *Robot Manipulators: Mathematics, Programming, and Control*, MIT Press, 1981.
C. S. G. Lee, "Robot arm kinematics, dynamics, and control", IEEE Computer 15(12), 1982.
"""

from __future__ import annotations

import numpy as np

from .._checks import FloatArray
from ..kinematics.rotations import rigid_inverse
from ..model.dh import link_transform
from ..model.parameters import AKB86, ArmParameters
from .interface import CheckedDynamics, KernelBase, friction_of

__all__ = ["LagrangeEulerDynamics", "LagrangeEulerKernel", "pseudo_inertia"]

_Q = np.zeros((4, 4))
_Q[0, 1], _Q[1, 0] = -1.0, 1.0


def pseudo_inertia(mass: float, com: FloatArray, inertia_com: FloatArray) -> FloatArray:
    """(4, 4) ``J = int [r; 1][r; 1]^T dm`` about the link frame's origin.

    From the inertia about the centre of mass: ``I_o = I_c + m (|c|^2 E - c c^T)`` and
    ``int r r^T dm = tr(I_o)/2 E - I_o``.

    >>> pseudo_inertia(2.0, np.array([1.0, 0.0, 0.0]), np.zeros((3, 3)))[0, 0]  # m x^2
    np.float64(2.0)
    """
    i_o = inertia_com + mass * (float(com @ com) * np.eye(3) - np.outer(com, com))
    j = np.empty((4, 4))
    j[:3, :3] = 0.5 * np.trace(i_o) * np.eye(3) - i_o
    j[:3, 3] = j[3, :3] = mass * com
    j[3, 3] = mass
    return j


class LagrangeEulerKernel(KernelBase):
    """Unchecked Lagrange-Euler on a parameter set (the :class:`Kernel` contract)."""

    def __init__(self, params: ArmParameters) -> None:
        self.params = params
        self.n = params.n
        self._set_friction(*friction_of(params))
        self._j = np.array(
            [pseudo_inertia(k.mass, k.com_array, k.inertia_matrix) for k in params.links]
        )
        self._mass = params.masses
        self._com = np.array([[*k.com, 1.0] for k in params.links])
        self._g = np.array([0.0, 0.0, -params.gravity, 0.0])
        self._im = params.motor_inertias

    def _derivatives(self, q: FloatArray, second: bool) -> tuple[FloatArray, FloatArray | None]:
        """U (p, j, 4, 4) and, if asked, U2 (p, k, m, 4, 4); p, j, k, m are 0-based."""
        n = self.n
        a = [
            link_transform(k.alpha, k.a, q[i] + k.theta, k.d)
            for i, k in enumerate(self.params.links)
        ]
        t0 = []  # T_0^{p+1}
        t = np.eye(4)
        for ai in a:
            t = t @ ai
            t0.append(t)
        inv = [rigid_inverse(x) for x in t0]

        def rel(j: int, p: int) -> FloatArray:  # T_{j+1}^{p+1}
            return inv[j] @ t0[p]

        u = np.zeros((n, n, 4, 4))
        for p in range(n):
            for j in range(p + 1):
                u[p, j] = t0[j] @ _Q @ rel(j, p)
        if not second:
            return u, None
        u2 = np.zeros((n, n, n, 4, 4))
        for p in range(n):
            for k in range(p + 1):
                for m in range(p + 1):
                    lo, hi = min(k, m), max(k, m)
                    u2[p, k, m] = t0[lo] @ _Q @ rel(lo, hi) @ _Q @ rel(hi, p)
        return u, u2

    def _mass_matrix(self, u: FloatArray) -> FloatArray:
        d: FloatArray = np.einsum("pkab,pbc,piac->ik", u, self._j, u)  # Tr(U_pk J_p U_pi^T)
        d = 0.5 * (d + d.T) + np.diag(self._im)
        return d

    def _gravity(self, u: FloatArray) -> FloatArray:
        g: FloatArray = -np.einsum("p,a,piab,pb->i", self._mass, self._g, u, self._com)
        return g

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """D + diag(Im) : (n, n) kg m^2 (eq. 4.9a, 4.11)."""
        return self._mass_matrix(self._derivatives(q, second=False)[0])

    def gravity(self, q: FloatArray) -> FloatArray:
        """G : (n,) N m (eq. 4.9c)."""
        return self._gravity(self._derivatives(q, second=False)[0])

    def _velocity(self, u: FloatArray, u2: FloatArray, qd: FloatArray) -> FloatArray:
        h_ikm = np.einsum("pkmab,pbc,piac->ikm", u2, self._j, u)
        h: FloatArray = np.einsum("ikm,k,m->i", h_ikm, qd, qd)
        return h

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        """tau : (n,) N m = (D + Im) qdd + h + G + tau_f (eq. 4.1)."""
        u, u2 = self._derivatives(q, second=True)
        assert u2 is not None
        tau: FloatArray = (
            self._mass_matrix(u) @ qdd
            + self._velocity(u, u2, qd)
            + self._gravity(u)
            + self.friction(qd)
        )
        return tau


class LagrangeEulerDynamics(CheckedDynamics):
    """The Lagrange-Euler model as a dynamics backend: O(n^4), a reference, not for speed.

    ``bias_torques`` and ``forward_dynamics`` come from the interface's defaults (inverse
    dynamics at ``qdd = 0``; a Cholesky solve with ``D + diag(Im)``, eq. 4.10).

    >>> dyn = LagrangeEulerDynamics(AKB86)
    >>> np.round(dyn.gravity(np.zeros(6)), 4).tolist()
    [0.0, -36.9858, 0.2489, 0.0, 0.0, 0.0]
    """

    name = "lagrange_euler"
    unchecked: LagrangeEulerKernel

    def __init__(self, params: ArmParameters = AKB86) -> None:
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
        self.params = params
        self.n = params.n
        self.unchecked = LagrangeEulerKernel(params)
