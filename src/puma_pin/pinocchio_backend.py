"""Pinocchio backend: RNEA, CRBA, ABA, Coriolis matrix and regressor on the generated URDF.

The model is built from :func:`puma_pin.urdf.urdf_string` of a parameter set, then
``model.armature`` is set to the reflected motor inertias (URDF has no field for them) and
``model.gravity`` to ``-gravity * z0``. Pinocchio's RNEA, CRBA and ABA include the armature
(``armature * qdd`` and ``diag(armature)`` on M). Pinocchio ignores joint friction in its
dynamics, so the backend adds ``tau_f = viscous * qd + coulomb * sign(qd)`` on the torque side.

References
----------
J. Carpentier et al., "The Pinocchio C++ library", IEEE/SICE SII 2019.
R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008 (RNEA, CRBA, ABA).
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .dynamics import FloatArray, check_vector, friction_torque
from .parameters import AKB86, ArmParameters
from .urdf import urdf_string

__all__ = ["PinocchioDynamics", "build_model", "example_robot_urdf"]


def build_model(params: ArmParameters = AKB86) -> pin.Model:
    """Pinocchio model of a parameter set: URDF from the generator, plus armature and gravity.

    >>> model = build_model()
    >>> model.nv, float(model.armature[1])
    (6, 4.71)
    """
    model = pin.buildModelFromXML(urdf_string(params))
    model.armature = params.motor_inertias.copy()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity, 0.0, 0.0, 0.0]))
    return model


def example_robot_urdf(relative: str = "ur_description/urdf/ur5_robot.urdf") -> Path:
    """Path of a URDF shipped by the ``example-robot-data`` package (default: the UR5)."""
    dist = metadata.distribution("example-robot-data")
    path = Path(str(dist.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}")))
    if not path.is_file():
        raise FileNotFoundError(f"example-robot-data has no file {relative!r} (looked at {path})")
    return path


class PinocchioDynamics:
    """Dynamics by Pinocchio on the model of a parameter set (or any serial-arm URDF).

    Parameters
    ----------
    params : ArmParameters
        Default AKB86. Payload and friction variants work alike.

    Notes
    -----
    Each instance owns a private ``pin.Data``; it is never shared, so two instances can be used
    side by side (a plant and a controller model) without interfering.

    >>> dyn = PinocchioDynamics()
    >>> q = np.zeros(6)
    >>> bool(np.allclose(dyn.gravity(q), dyn.inverse_dynamics(q, q, q)))
    True
    """

    name = "pinocchio"

    def __init__(self, params: ArmParameters = AKB86) -> None:
        self._init(build_model(params), params.viscous, params.coulomb)
        self.params: ArmParameters | None = params

    def _init(self, model: pin.Model, viscous: FloatArray, coulomb: FloatArray) -> None:
        self.model = model
        self._data = model.createData()
        self.n = int(model.nv)
        if model.nq != model.nv:
            raise ValueError(
                "only models with nq == nv (revolute or prismatic joints) are supported"
            )
        self.viscous = np.asarray(viscous, dtype=np.float64).copy()
        self.coulomb = np.asarray(coulomb, dtype=np.float64).copy()
        self._zero = np.zeros(self.n)

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        armature: ArrayLike | None = None,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
    ) -> PinocchioDynamics:
        """Backend for any serial-arm URDF, with optional armature and friction ``(nv,)``.

        >>> ur5 = PinocchioDynamics.from_urdf(example_robot_urdf())
        >>> ur5.n
        6
        """
        model = pin.buildModelFromUrdf(str(path))
        n = int(model.nv)
        if armature is not None:
            model.armature = check_vector("armature", armature, n)
        self = cls.__new__(cls)
        self._init(
            model,
            np.zeros(n) if viscous is None else check_vector("viscous", viscous, n),
            np.zeros(n) if coulomb is None else check_vector("coulomb", coulomb, n),
        )
        self.params = None
        return self

    # -- the interface ------------------------------------------------------------------------
    def _friction(self, qd: FloatArray) -> FloatArray:
        return friction_torque(self.viscous, self.coulomb, qd)

    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, f_ext: ArrayLike | None = None
    ) -> FloatArray:
        """tau : (n,) N m by RNEA, plus armature and friction.

        Parameters
        ----------
        q, qd, qdd : (n,) float, rad, rad/s, rad/s^2
        f_ext : (6,) float, optional
            Wrench ``[force (N); moment (N m)]`` the environment applies to the last link,
            in the last joint's frame, about its origin (Pinocchio's ``fext`` convention;
            Craig's / the thesis's ``f7, n7`` is its negative).
        """
        q = check_vector("q", q, self.n)
        qd = check_vector("qd", qd, self.n)
        qdd = check_vector("qdd", qdd, self.n)
        if f_ext is None:
            tau = pin.rnea(self.model, self._data, q, qd, qdd)
        else:
            w = check_vector("f_ext", f_ext, 6)
            forces = [pin.Force.Zero() for _ in range(self.model.njoints)]
            forces[-1] = pin.Force(w)
            tau = pin.rnea(self.model, self._data, q, qd, qdd, forces)
        out: FloatArray = np.asarray(tau) + self._friction(qd)
        return out

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M : (n, n) kg m^2 by CRBA (armature on the diagonal), symmetrised."""
        q = check_vector("q", q, self.n)
        m = np.asarray(pin.crba(self.model, self._data, q))
        out: FloatArray = np.triu(m) + np.triu(m, 1).T
        return out

    def bias_torques(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """h : (n,) N m, Coriolis + centrifugal + gravity (``nonLinearEffects``) + friction."""
        q = check_vector("q", q, self.n)
        qd = check_vector("qd", qd, self.n)
        h = np.asarray(pin.nonLinearEffects(self.model, self._data, q, qd))
        out: FloatArray = h + self._friction(qd)
        return out

    def gravity(self, q: ArrayLike) -> FloatArray:
        """g : (n,) N m, holding torque (``computeGeneralizedGravity``)."""
        q = check_vector("q", q, self.n)
        return np.array(pin.computeGeneralizedGravity(self.model, self._data, q), dtype=np.float64)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd : (n,) rad/s^2 by ABA (armature included) on ``tau - tau_f``."""
        q = check_vector("q", q, self.n)
        qd = check_vector("qd", qd, self.n)
        tau = check_vector("tau", tau, self.n)
        qdd = pin.aba(self.model, self._data, q, qd, tau - self._friction(qd))
        return np.array(qdd, dtype=np.float64)

    # -- extras -------------------------------------------------------------------------------
    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """C : (n, n) with ``C qd`` the Coriolis and centrifugal torque and ``Mdot - 2C`` skew."""
        q = check_vector("q", q, self.n)
        qd = check_vector("qd", qd, self.n)
        c = pin.computeCoriolisMatrix(self.model, self._data, q, qd)
        return np.array(c, dtype=np.float64)

    def parameter_vector(self) -> FloatArray:
        """The parameters ``regressor`` multiplies: ``(10 n + 3 n,)``.

        Per link, Pinocchio's dynamic parameters ``[m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz,
        Iyz, Izz]`` (inertia about the joint frame's origin, in that frame); then the ``n``
        armatures, the ``n`` viscous and the ``n`` Coulomb coefficients.
        """
        links = [self.model.inertias[j].toDynamicParameters() for j in range(1, self.model.njoints)]
        return np.concatenate([*links, self.model.armature, self.viscous, self.coulomb])

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Y : (n, 13 n) with ``Y @ parameter_vector() == inverse_dynamics(q, qd, qdd)``.

        Pinocchio's joint-torque regressor (which has neither armature nor friction) followed by
        ``diag(qdd)`` (armature), ``diag(qd)`` (viscous) and ``diag(sign qd)`` (Coulomb).
        """
        q = check_vector("q", q, self.n)
        qd = check_vector("qd", qd, self.n)
        qdd = check_vector("qdd", qdd, self.n)
        y = pin.computeJointTorqueRegressor(self.model, self._data, q, qd, qdd)
        return np.hstack([y, np.diag(qdd), np.diag(qd), np.diag(np.sign(qd))])
