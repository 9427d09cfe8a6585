"""The recursive backend: Newton-Euler inverse dynamics (thesis IDPUMA) with the Walker & Orin
mass matrix and forward dynamics (DYPUMA), all hand-written; this module does not use Pinocchio.

:mod:`~puma_pin.dynamics.newton_euler` holds the recursion and
:mod:`~puma_pin.dynamics.walker_orin` the mass-matrix methods; this module puts them behind the
dynamics interface.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_choice, check_state, check_vector
from ..model.parameters import AKB86, ArmParameters
from .interface import CheckedDynamics, KernelBase, finite_result, friction_of
from .newton_euler import ZERO, build_chain, rne
from .vec3 import Vec
from .walker_orin import cholesky_solve, mass_matrix_1, mass_matrix_3

__all__ = ["METHODS", "NewtonEulerDynamics", "NewtonEulerKernel"]

METHODS = {
    "walker_orin_1": (mass_matrix_1, "newton_euler"),
    "walker_orin_3": (mass_matrix_3, "newton_euler_wo3"),
}
"""Mass-matrix method -> (function, backend name)."""


class NewtonEulerKernel(KernelBase):
    """Unchecked Newton-Euler / Walker-Orin on a parameter set (the :class:`Kernel` contract)."""

    def __init__(self, params: ArmParameters, method: str) -> None:
        self.n = params.n
        self.chain = build_chain(params)
        self._mass = METHODS[method][0]
        self._up: Vec = (0.0, 0.0, params.gravity)
        self._im = params.motor_inertias
        self._zero = [0.0] * self.n
        self._set_friction(*friction_of(params))

    def rigid_torques(
        self, q: FloatArray, qd: FloatArray, qdd: FloatArray, tip: tuple[Vec, Vec] = (ZERO, ZERO)
    ) -> FloatArray:
        """Rigid-body torques with gravity, no motor inertia, no friction; ``tip`` = f7, n7."""
        tau = rne(self.chain, q.tolist(), qd.tolist(), qdd.tolist(), self._up, *tip)
        return np.array(tau)

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        return self.rigid_torques(q, qd, qdd) + self._im * qdd + self.friction(qd)

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """Method 1's columns are symmetric only to round-off; the upper triangle is mirrored."""
        m = np.array(self._mass(self.chain, q.tolist(), self._im.tolist()))
        out: FloatArray = np.triu(m) + np.triu(m, 1).T
        return out

    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """One Newton-Euler pass with ``qdd = 0`` (Walker & Orin's ``b``)."""
        tau = rne(self.chain, q.tolist(), qd.tolist(), self._zero, self._up)
        return np.array(tau) + self.friction(qd)

    def gravity(self, q: FloatArray) -> FloatArray:
        return np.array(rne(self.chain, q.tolist(), self._zero, self._zero, self._up))

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        """``M^{-1} (tau - b)``, thesis eq. 4.14 (DYPUMA), by the written-out Cholesky solve."""
        b = self.bias_torques(q, qd)
        return np.array(cholesky_solve(self.mass_matrix(q).tolist(), (tau - b).tolist()))


class NewtonEulerDynamics(CheckedDynamics):
    """Dynamics by Newton-Euler (IDPUMA) and Walker & Orin (DYPUMA), without Pinocchio.

    Parameters
    ----------
    params : ArmParameters
    mass_matrix : {"walker_orin_1", "walker_orin_3"}
        Walker & Orin 1982 method 1 (one Newton-Euler pass per column, thesis eq. 4.14) or
        method 3 (composite rigid bodies). The backend is named ``newton_euler`` or
        ``newton_euler_wo3`` accordingly.

    Examples
    --------
    >>> dyn = NewtonEulerDynamics(AKB86)
    >>> np.round(dyn.gravity(np.zeros(6)), 4).tolist()
    [0.0, -36.9858, 0.2489, 0.0, 0.0, 0.0]
    """

    unchecked: NewtonEulerKernel

    def __init__(self, params: ArmParameters = AKB86, mass_matrix: str = "walker_orin_1") -> None:
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
        check_choice("mass_matrix", mass_matrix, METHODS)
        self.params = params
        self.method = mass_matrix
        self.name = METHODS[mass_matrix][1]
        self.n = params.n
        self.unchecked = NewtonEulerKernel(params, mass_matrix)

    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, f_ext: ArrayLike | None = None
    ) -> FloatArray:
        """The joint torques by the recursive Newton-Euler equations (Craig ch. 6).

        Parameters
        ----------
        q, qd, qdd : (n,) float
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        f_ext : (6,) float, optional
            ``[force (N); moment (N m)]`` applied *to* link n by the environment, in frame n about
            its origin, as in :meth:`PinocchioDynamics.inverse_dynamics`; so Craig's ``f_{n+1},
            n_{n+1}`` (what the hand applies to the environment) is ``-f_ext``.

        Returns
        -------
        tau : (n,) float ndarray, N m
            As :meth:`Dynamics.inverse_dynamics`, with the wrench's reaction added.
        """
        q, qd, qdd = check_state(self.n, q, qd, qdd)
        k = self.unchecked
        if f_ext is None:
            return finite_result("inverse_dynamics", k.inverse_dynamics(q, qd, qdd))
        w = -check_vector("f_ext", f_ext, 6)
        tip = ((w[0], w[1], w[2]), (w[3], w[4], w[5]))
        tau = k.rigid_torques(q, qd, qdd, tip) + k._im * qdd + k.friction(qd)
        return finite_result("inverse_dynamics", tau)
