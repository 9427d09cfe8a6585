"""Pinocchio backend: RNEA, CRBA, ABA, Coriolis matrix and regressor on the generated URDF.

The model is built from :func:`puma_pin.model.urdf.urdf_string` of a parameter set, then
``model.armature`` is set to the reflected motor inertias (URDF has no field for them) and
``model.gravity`` to ``-gravity * z0``. Pinocchio's RNEA, CRBA and ABA include the armature
(``armature * qdd`` and ``diag(armature)`` on M). Pinocchio ignores joint friction in its
dynamics, so the backend adds ``tau_f = viscous * qd + coulomb * sign(qd)`` on the torque side
(asymmetric Coulomb friction: ``coulomb_pos`` for ``qd > 0``, ``-coulomb_neg`` for ``qd < 0``).

References
----------
J. Carpentier et al., "The Pinocchio C++ library", IEEE/SICE SII 2019.
R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008 (RNEA, CRBA, ABA).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._checks import FloatArray, check_names, check_real, check_state, check_vector
from ..model.parameters import AKB86, ArmParameters
from ..model.urdf import urdf_string
from .interface import CheckedDynamics, KernelBase, finite_result, friction_names, friction_of

__all__ = ["LINK_PARAMETERS", "PinocchioDynamics", "build_model", "example_robot_urdf"]

LINK_PARAMETERS = ("m", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")
"""Per-link dynamic parameters in Pinocchio's order, named as Khalil's: mass, first moments
``m c`` and the inertia about the joint frame's origin, in that frame (``MX2`` is link 2's)."""


def build_model(params: ArmParameters = AKB86, inertia_bias: float = 0.0) -> pin.Model:
    """Pinocchio model of a parameter set: URDF from the generator, plus armature and gravity.

    Parameters
    ----------
    params : ArmParameters
    inertia_bias : float
        The thesis's controller-model bias (CONST ``bias``): link masses, inertias and armature
        times ``1 + inertia_bias``, gravity divided by it, so every inertial constant of the
        explicit model scales by ``1 + inertia_bias`` and the gravity torques do not change
        (equal to ``ExplicitConstants.scaled(inertia_bias)``).

    >>> model = build_model()
    >>> model.nv, float(model.armature[1])
    (6, 4.71)
    """
    bias = check_real("inertia_bias", inertia_bias)
    if bias <= -1.0:
        raise ValueError(f"inertia_bias must be > -1, got {bias}")
    model = pin.buildModelFromXML(urdf_string(params))
    f = 1.0 + bias
    if bias != 0.0:
        for j in range(1, model.njoints):
            y = model.inertias[j]
            model.inertias[j] = pin.Inertia(f * y.mass, y.lever, f * y.inertia)
    model.armature = f * params.motor_inertias
    model.gravity = pin.Motion(np.array([0.0, 0.0, -params.gravity / f, 0.0, 0.0, 0.0]))
    return model


def example_robot_urdf(relative: str = "ur_description/urdf/ur5_robot.urdf") -> Path:
    """Path of a URDF shipped by the ``example-robot-data`` package (default: the UR5)."""
    dist = metadata.distribution("example-robot-data")
    path = Path(str(dist.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}")))
    if not path.is_file():
        raise FileNotFoundError(f"example-robot-data has no file {relative!r} (looked at {path})")
    return path


def _inertia(pi: FloatArray, link: int) -> pin.Inertia:
    """``pin.Inertia`` from ``[m, m c, XX, XY, YY, XZ, YZ, ZZ]``, a massless link included."""
    if pi[0] != 0.0:
        return pin.Inertia.FromDynamicParameters(pi)
    if np.any(pi[1:4] != 0.0):
        raise ValueError(f"theta: link {link} has zero mass but a first moment {pi[1:4].tolist()}")
    xx, xy, yy, xz, yz, zz = pi[4:]
    i_o = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return pin.Inertia(0.0, np.zeros(3), i_o)


def _friction_from(
    theta: FloatArray, n: int, asymmetric: bool
) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """(viscous, coulomb, coulomb_neg) from the tail of a parameter vector (13 n or 14 n)."""
    viscous = theta[11 * n : 12 * n].copy()
    if asymmetric:
        return viscous, theta[13 * n : 14 * n].copy(), theta[12 * n : 13 * n].copy()
    return viscous, theta[12 * n : 13 * n].copy(), None


class PinocchioKernel(KernelBase):
    """Unchecked Pinocchio calls on a private ``pin.Data`` (the :class:`Kernel` contract)."""

    def __init__(
        self,
        model: pin.Model,
        viscous: FloatArray,
        coulomb: FloatArray,
        coulomb_neg: FloatArray | None = None,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.n = int(model.nv)
        self._set_friction(viscous, coulomb, coulomb_neg)

    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        tau: FloatArray = pin.rnea(self.model, self.data, q, qd, qdd)
        return tau + self.friction(qd) if self.has_friction else tau

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        m: FloatArray = pin.crba(self.model, self.data, q)  # pin >= 3: full symmetric copy
        return m

    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        h: FloatArray = pin.nonLinearEffects(self.model, self.data, q, qd)
        return h + self.friction(qd) if self.has_friction else h

    def gravity(self, q: FloatArray) -> FloatArray:
        g: FloatArray = pin.computeGeneralizedGravity(self.model, self.data, q)
        return g

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        if self.has_friction:
            tau = tau - self.friction(qd)
        qdd: FloatArray = pin.aba(self.model, self.data, q, qd, tau)
        return qdd

    def coriolis_matrix(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """C (n, n), Christoffel-consistent (``Mdot - 2C`` skew), unchecked."""
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, q, qd), dtype=np.float64)

    # -- the parameters, in place (an adaptive law's estimates) --------------------------------
    def parameter_table(self) -> FloatArray:
        """(1, 13 n): the link parameters, armatures, viscous and Coulomb coefficients (the
        checked backend's ``parameter_names`` order; asymmetric friction: (1, 14 n), the
        Coulomb levels for ``qd < 0``, then for ``qd > 0``); a copy."""
        m = self.model
        links = [m.inertias[j].toDynamicParameters() for j in range(1, m.njoints)]
        coulomb = (
            [self.coulomb_pos] if self.coulomb_neg is None else [self.coulomb_neg, self.coulomb_pos]
        )
        return np.concatenate([*links, m.armature, self.viscous, *coulomb])[None, :]

    def set_parameters(
        self, index: Sequence[int] | np.ndarray[Any, Any], values: FloatArray
    ) -> None:
        """Set the parameters ``index`` to ``values`` (p,) in place; nothing is validated
        (link inertias need not be physically consistent)."""
        n, m = self.n, self.model
        idx = np.asarray(index)
        if idx.size and np.all((idx >= 10 * n) & (idx < 11 * n)):  # armatures only (Im)
            armature = np.array(m.armature, dtype=np.float64)
            armature[idx - 10 * n] = np.reshape(values, -1)
            m.armature = armature
            return
        theta = self.parameter_table()[0]
        theta[list(index)] = np.reshape(values, -1)
        for link in sorted({int(j) // 10 + 1 for j in index if j < 10 * n}):
            m.inertias[link] = _inertia(theta[10 * (link - 1) : 10 * link], link)
        m.armature = theta[10 * n : 11 * n].copy()
        self._set_friction(*_friction_from(theta, n, self.asymmetric))

    def fork(self) -> PinocchioKernel:
        """A private copy (its own ``pin.Model`` and ``pin.Data``)."""
        neg = None if self.coulomb_neg is None else self.coulomb_neg.copy()
        return PinocchioKernel(
            pin.Model(self.model), self.viscous.copy(), self.coulomb_pos.copy(), neg
        )

    def regressor_columns(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        index: Sequence[int] | np.ndarray[Any, Any],
    ) -> FloatArray:
        """Columns ``index`` of the regressor (n, p), unchecked."""
        y = pin.computeJointTorqueRegressor(self.model, self.data, q, qd, qdd)
        if self.coulomb_neg is None:
            coulomb = [np.diag(np.sign(qd))]
        else:
            coulomb = [-np.diag((qd < 0.0).astype(float)), np.diag((qd > 0.0).astype(float))]
        full = np.hstack([y, np.diag(qdd), np.diag(qd), *coulomb])
        out: FloatArray = full[:, list(index)]
        return out


class PinocchioDynamics(CheckedDynamics):
    """Dynamics by Pinocchio on the model of a parameter set (or any serial-arm URDF).

    Parameters
    ----------
    source : ArmParameters or pinocchio.Model
        Default AKB86; payload and friction variants work alike. A ``pin.Model`` (with
        ``nq == nv``) is used as given, its armature included; it is copied.
    viscous, coulomb : (n,) float, optional
        Friction for a ``pin.Model`` source; a parameter set carries its own.
    coulomb_neg : (n,) float, optional
        For a ``pin.Model`` source: asymmetric Coulomb friction, the levels for ``qd < 0``
        (``coulomb`` is then the levels for ``qd > 0``).
    inertia_bias : float
        For a parameter set: the thesis's biased controller model (see ``build_model``).

    Notes
    -----
    Each instance owns a private ``pin.Data``; it is never shared, so two instances can be used
    side by side (a plant and a controller model) without interfering.

    Examples
    --------
    >>> dyn = PinocchioDynamics()
    >>> q = np.zeros(6)
    >>> bool(np.allclose(dyn.gravity(q), dyn.inverse_dynamics(q, q, q)))
    True
    """

    name = "pinocchio"
    unchecked: PinocchioKernel

    def __init__(
        self,
        source: ArmParameters | pin.Model = AKB86,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
        inertia_bias: float = 0.0,
        coulomb_neg: ArrayLike | None = None,
    ) -> None:
        self.params: ArmParameters | None
        cn: FloatArray | None
        if isinstance(source, ArmParameters):
            if viscous is not None or coulomb is not None or coulomb_neg is not None:
                raise ValueError(
                    "viscous, coulomb and coulomb_neg come from the parameter set; pass neither"
                )
            model = build_model(source, inertia_bias)
            v, c, cn = friction_of(source)
            self.params = source
        elif isinstance(source, pin.Model):
            if inertia_bias != 0.0:
                raise ValueError("inertia_bias applies to a parameter set, not to a pin.Model")
            model = pin.Model(source)
            if model.nq != model.nv:
                raise ValueError(
                    "source: only models with nq == nv (revolute or prismatic joints) are "
                    f"supported, got nq = {model.nq}, nv = {model.nv}"
                )
            n = int(model.nv)
            v = np.zeros(n) if viscous is None else check_vector("viscous", viscous, n).copy()
            c = np.zeros(n) if coulomb is None else check_vector("coulomb", coulomb, n).copy()
            cn = None if coulomb_neg is None else check_vector("coulomb_neg", coulomb_neg, n).copy()
            self.params = None
        else:
            raise TypeError(
                f"source must be an ArmParameters or a pinocchio.Model, got {type(source).__name__}"
            )
        self.inertia_bias = float(inertia_bias)
        self.unchecked = PinocchioKernel(model, v, c, cn)
        self.model = model
        self.n = self.unchecked.n
        self.parameter_names = (
            *(f"{p}{j}" for j in range(1, self.n + 1) for p in LINK_PARAMETERS),
            *(f"Im{j}" for j in range(1, self.n + 1)),
            *friction_names(self.n, asymmetric=cn is not None),
        )

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        armature: ArrayLike | None = None,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
    ) -> PinocchioDynamics:
        """Backend for any serial-arm URDF, with optional armature and friction ``(nv,)``.

        Parameters
        ----------
        path : str or pathlib.Path
            A URDF file Pinocchio reads.
        armature : (nv,) float, kg m^2, optional
            Reflected motor inertias; default the URDF's (none: zeros).
        viscous : (nv,) float, N m s/rad, optional
            Viscous friction; default none.
        coulomb : (nv,) float, N m, optional
            Coulomb friction levels; default none.

        Returns
        -------
        PinocchioDynamics
            The backend, without an ``ArmParameters`` (its ``params`` is None).

        Raises
        ------
        TypeError, ValueError
            Naming ``path`` (no such file, or not a URDF Pinocchio reads), ``armature``,
            ``viscous`` or ``coulomb`` (not ``(nv,)`` finite reals).

        Examples
        --------
        >>> ur5 = PinocchioDynamics.from_urdf(example_robot_urdf())
        >>> ur5.n
        6
        """
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path must be a str or path-like, got {type(path).__name__}")
        if not Path(path).is_file():
            raise ValueError(f"path must be a URDF file, got {str(path)!r} (no such file)")
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError) as exc:
            raise ValueError(
                f"path {str(path)!r} is not a URDF file Pinocchio reads: {exc}"
            ) from None
        if armature is not None:
            model.armature = check_vector("armature", armature, int(model.nv)).copy()
        return cls(model, viscous, coulomb)

    # -- extras -------------------------------------------------------------------------------
    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, f_ext: ArrayLike | None = None
    ) -> FloatArray:
        """The joint torques by RNEA, plus armature and friction.

        Parameters
        ----------
        q, qd, qdd : (n,) float
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        f_ext : (6,) float, optional
            Wrench ``[force (N); moment (N m)]`` the environment applies to the last link,
            in the last joint's frame, about its origin (Pinocchio's ``fext`` convention;
            Craig's / the thesis's ``f7, n7`` is its negative).

        Returns
        -------
        tau : (n,) float ndarray, N m
            As :meth:`Dynamics.inverse_dynamics`, with the wrench's reaction added.
        """
        q, qd, qdd = check_state(self.n, q, qd, qdd)
        k = self.unchecked
        if f_ext is None:
            return finite_result("inverse_dynamics", k.inverse_dynamics(q, qd, qdd))
        forces = [pin.Force.Zero() for _ in range(self.model.njoints)]
        forces[-1] = pin.Force(check_vector("f_ext", f_ext, 6))
        tau: FloatArray = pin.rnea(self.model, k.data, q, qd, qdd, forces)
        return finite_result("inverse_dynamics", tau + k.friction(qd))

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """The Coriolis matrix of Pinocchio's ``computeCoriolisMatrix``.

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.
        qd : (n,) float, rad/s
            Joint rates.

        Returns
        -------
        C : (n, n) float ndarray, kg m^2 / s
            ``C qd`` is the Coriolis and centrifugal torque and ``Mdot - 2C`` is skew.
        """
        q, qd = check_vector("q", q, self.n), check_vector("qd", qd, self.n)
        return finite_result("coriolis_matrix", self.unchecked.coriolis_matrix(q, qd))

    # -- linear in the parameters ---------------------------------------------------------------
    def parameters(self) -> FloatArray:
        """The backend's parameter vector.

        Per link, ``LINK_PARAMETERS`` (Pinocchio's dynamic parameters ``[m, m c, I_o]``, the
        inertia about the joint frame's origin, in that frame); then the ``n`` armatures
        (``Im``), the ``n`` viscous and the ``n`` Coulomb coefficients (asymmetric friction:
        (14 n,), the ``n`` levels for ``qd < 0``, then the ``n`` for ``qd > 0``).

        Returns
        -------
        theta : (13 n,) float ndarray
            In ``parameter_names`` order.
        """
        out: FloatArray = self.unchecked.parameter_table()[0]
        return out

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Y : (n, 13 n) with ``Y @ parameters() == inverse_dynamics(q, qd, qdd)``.

        Pinocchio's joint-torque regressor (which has neither armature nor friction) followed by
        ``diag(qdd)`` (armature), ``diag(qd)`` (viscous) and ``diag(sign qd)`` (Coulomb;
        asymmetric: ``-diag(qd < 0)`` for ``coulomb_neg``, ``diag(qd > 0)`` for ``coulomb_pos``).

        Parameters
        ----------
        q : (n,) float, rad
            Joint angles.
        qd : (n,) float, rad/s
            Joint rates.
        qdd : (n,) float, rad/s^2
            Joint accelerations.

        Returns
        -------
        Y : (n, 13 n) float ndarray
            ``Y @ parameters() == inverse_dynamics(q, qd, qdd)``; (n, 14 n) with asymmetric
            friction.
        """
        q, qd, qdd = check_state(self.n, q, qd, qdd)
        every = range(len(self.parameter_names))
        return finite_result("regressor", self.unchecked.regressor_columns(q, qd, qdd, every))

    def regressor_columns(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, names: Sequence[str]
    ) -> FloatArray:
        """The columns of :meth:`regressor` for the parameters ``names``.

        Parameters
        ----------
        q, qd, qdd : (n,) float
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        names : sequence of str
            Entries of ``parameter_names``.

        Returns
        -------
        (n, len(names)) float ndarray
            The columns, in the order of ``names``.
        """
        try:
            idx = [self.parameter_names.index(name) for name in check_names("names", names)]
        except ValueError:
            raise ValueError(
                f"names must be parameter names of this model, got {list(names)}"
            ) from None
        q, qd, qdd = check_state(self.n, q, qd, qdd)
        return finite_result("regressor_columns", self.unchecked.regressor_columns(q, qd, qdd, idx))

    def with_parameters(self, theta: ArrayLike) -> PinocchioDynamics:
        """A new backend with parameters ``theta`` (13 n,), or (14 n,) with asymmetric friction,
        in ``parameter_names`` order.

        Link inertias need not be physically consistent (adaptive estimates need not be); the
        result keeps this backend's kinematics and gravity.

        Parameters
        ----------
        theta : (13 n,) float
            In ``parameter_names`` order, as :meth:`parameters` returns it.

        Returns
        -------
        PinocchioDynamics
            A new backend on a copy of the model (its ``params`` is None).

        Examples
        --------
        >>> dyn = PinocchioDynamics()
        >>> theta = dyn.parameters()
        >>> theta[dyn.parameter_names.index("Im2")] = 5.0
        >>> float(dyn.with_parameters(theta).model.armature[1])
        5.0
        """
        n = self.n
        asymmetric = self.unchecked.asymmetric
        th = check_vector("theta", theta, len(self.parameter_names))
        model = pin.Model(self.model)
        for j in range(1, model.njoints):
            model.inertias[j] = _inertia(th[10 * (j - 1) : 10 * j], j)
        model.armature = th[10 * n : 11 * n].copy()
        v, c, cn = _friction_from(th, n, asymmetric)
        out = PinocchioDynamics(model, v, c, coulomb_neg=cn)
        out.params = None
        return out
