"""Resolved-acceleration control (Luh, Walker & Paul 1980): computed torque in Cartesian space.

The flange's pose error is driven to zero by a Cartesian PD law, resolved into joint
accelerations through the Jacobian and turned into torques by the controller model:

    a*      = xdd_d + Kv (xd_d - xd) + Kp e,             e = [p_d - p; e_o]
    qdd_cmd = J^-1 (a* - J' qd),                          tau = D^(q) qdd_cmd + N^(q, qd)

with the orientation error of Luh, Walker & Paul, ``e_o = (n x n_d + s x s_d + a x a_d) / 2``
(the columns of the flange's rotation; for small errors the rotation vector of ``R_d R^T``).
With an exact model and a non-singular Jacobian, the flange's position error obeys
``e'' + Kv e' + Kp e = 0`` (kp = 100, kv = 20: a double pole at -10, as joint-space computed
torque).

The desired Cartesian motion is the flange's motion along the joint-space reference:
``x_d = FK(q_d)``, ``xd_d = J(q_d) qd_d``, ``xdd_d = J(q_d) qdd_d + J'(q_d, qd_d) qd_d``. On the
straight line of :func:`~puma_pin.trajectory.cartesian.straight_line` the reference is the
line to within the path's tolerance; on any joint path it is that path's flange motion.

``J'`` is computed analytically (:func:`~puma_pin.kinematics.jacobian.jacobian_dot`), not by a
finite difference: the control layer may not import Pinocchio, and a test checks the formula
against Pinocchio's ``getFrameJacobianTimeVariation`` to round-off.

Near singularities, ``J^-1`` becomes the damped least-squares inverse (Nakamura & Hanafusa
1986; Maciejewski & Klein 1988): with ``J = U diag(s) V^T``, ``J^+ = V diag(s / (s^2 +
lambda^2)) U^T``, ``lambda^2 = lambda_max^2 (1 - (s_min / epsilon)^2)`` when the smallest
singular value ``s_min < epsilon``, else 0 (the exact inverse). The command then stays bounded,
``|qdd_cmd| <= max(1 / epsilon, 1 / (2 lambda_max)) |a* - J' qd|``, at the price of a
Cartesian error along the lost direction. Settings fixed once: ``epsilon = 0.05`` and
``lambda_max = 0.05`` (the Jacobian's singular values are in m or m/rad: 5 cm of lever arm;
the thesis path's smallest is 0.063, the tests' straight line stays above it too, so both are
tracked with the exact inverse).

References
----------
J. Y. S. Luh, M. W. Walker, R. P. C. Paul, "Resolved-acceleration control of mechanical
manipulators", IEEE Trans. Automatic Control 25(3), 1980, pp. 468-474.
Y. Nakamura, H. Hanafusa, "Inverse kinematic solutions with singularity robustness for robot
manipulator control", ASME JDSMC 108, 1986. A. A. Maciejewski, C. A. Klein, "Numerical
filtering for the operation of robotic manipulators through kinematically singular
configurations", J. Robotic Systems 5(6), 1988.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import FloatArray, check_real
from ..dynamics.arms import arms_of
from ..dynamics.interface import Dynamics
from ..kinematics.forward import link_transforms
from ..kinematics.jacobian import jacobians
from ..model.parameters import AKB86, ArmParameters
from .base import ArrayController, Gains, Reference, Sensed, check_model, check_period, law, rows

__all__ = ["ResolvedAcceleration", "ResolvedAccelerationSettings", "damped_solve", "pose_error"]


@dataclass(frozen=True)
class ResolvedAccelerationSettings:
    """Open settings of :class:`ResolvedAcceleration` (module docstring: the rule).

    ============ ====== ================================================================
    field        unit   meaning
    ============ ====== ================================================================
    epsilon      m      smallest singular value of J below which damping starts
    lambda_max   m      the damping at an exact singularity
    ============ ====== ================================================================
    """

    epsilon: float = 0.05
    lambda_max: float = 0.05

    def __post_init__(self) -> None:
        check_real("ResolvedAccelerationSettings.epsilon", self.epsilon, low=0.0, strict=True)
        check_real("ResolvedAccelerationSettings.lambda_max", self.lambda_max, low=0.0, strict=True)


def damped_solve(
    j: FloatArray, rhs: FloatArray, epsilon: float, lambda_max: float
) -> tuple[FloatArray, float]:
    """``J^+ rhs`` by damped least squares (the exact solve when ``s_min >= epsilon``).

    Returns the solution (n,) and the damping ``lambda`` used (0 away from singularities).

    >>> x, lam = damped_solve(np.diag([1.0, 2.0]), np.array([1.0, 1.0]), 0.05, 0.05)
    >>> x.tolist(), lam
    ([1.0, 0.5], 0.0)
    >>> x, lam = damped_solve(np.diag([1.0, 0.0]), np.array([1.0, 1.0]), 0.05, 0.05)
    >>> np.round(x, 4).tolist(), lam  # the lost direction gets nothing, the other is damped
    ([0.9975, 0.0], 0.05)
    """
    u, s, vt = np.linalg.svd(j)
    s_min = float(s[-1])
    lam2 = 0.0 if s_min >= epsilon else lambda_max**2 * (1.0 - (s_min / epsilon) ** 2)
    out: FloatArray = vt.T @ ((s / (s * s + lam2)) * (u.T @ rhs))
    return out, float(np.sqrt(lam2))


def pose_error(t_d: FloatArray, t: FloatArray) -> FloatArray:
    """(6,) ``[p_d - p; e_o]`` of two poses (4, 4), ``e_o`` Luh, Walker & Paul's
    ``(n x n_d + s x s_d + a x a_d) / 2``.

    >>> from puma_pin.kinematics.rotations import rot_z
    >>> t_d = np.eye(4); t_d[:3, :3] = rot_z(0.01)
    >>> np.round(pose_error(t_d, np.eye(4)), 6).tolist()  # about sin(0.01) around z
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.01]
    """
    r_d, r = t_d[:3, :3], t[:3, :3]
    e_o = 0.5 * np.sum(np.cross(r.T, r_d.T), axis=0)
    return np.concatenate([t_d[:3, 3] - t[:3, 3], e_o])


class ResolvedAcceleration(ArrayController):
    """Luh, Walker & Paul's resolved-acceleration control of the flange (module docstring).

    Parameters
    ----------
    model : Dynamics
        The controller's model (computed torque at ``qdd_cmd``).
    gains : Gains
        Cartesian ``kp`` (1/s^2) and ``kv`` (1/s); joint i's entry weighs Cartesian row i
        (x, y, z, then the three rotations).
    params : ArmParameters
        The kinematics the controller believes (default AKB86).
    settings : ResolvedAccelerationSettings, optional
    period : float, s

    The record is the damping ``lambda`` used at each update (0 away from singularities).
    With N arms, the kinematics (each arm its own ``params`` and settings) are evaluated arm by
    arm, the model's inverse dynamics for all the arms at once.
    """

    name = "resolved-acceleration"
    record_names: tuple[str, ...] = ("lambda",)
    per_arm = ("_kp", "_kv", "_params", "_limits")
    models = ("_kernel",)

    def __init__(
        self,
        model: Dynamics,
        gains: Gains,
        params: ArmParameters = AKB86,
        settings: ResolvedAccelerationSettings | None = None,
        period: float = 0.005,
    ) -> None:
        if not isinstance(gains, Gains):
            raise TypeError(f"gains must be Gains, got {type(gains).__name__}")
        check_model("model", model)
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
        if model.n != 6 or gains.n != 6 or params.n != 6:
            raise ValueError("resolved-acceleration control needs six joints (a 6 x 6 Jacobian)")
        s = ResolvedAccelerationSettings() if settings is None else settings
        if not isinstance(s, ResolvedAccelerationSettings):
            raise TypeError(
                f"settings must be ResolvedAccelerationSettings, got {type(s).__name__}"
            )
        self.model, self.gains, self.params, self.settings = model, gains, params, s
        self.n, self.period = 6, check_period(period)
        self._kp, self._kv = gains.kp[None], gains.kv[None]
        self._params = np.empty(1, dtype=object)  # each arm's kinematics
        self._params[0] = params
        self._limits = np.array([[s.epsilon, s.lambda_max]])
        self._kernel = arms_of([model])
        self._init_state({"lambda": np.zeros(1)})

    def record_rows(self) -> FloatArray:
        """What each arm records after an update.

        Returns
        -------
        (N, 1) float ndarray
            The damping ``lambda`` of the last update, per arm.
        """
        out: FloatArray = self._rows["lambda"]
        return out

    def command_acceleration(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The resolved joint acceleration ``qdd_cmd``; records the damping used.

        Parameters
        ----------
        sensed : Sensed
            One arm's measurements, (6,) each, or rows (N, 6).
        ref : Reference
            The reference, shaped as ``sensed``.

        Returns
        -------
        (6,) or (N, 6) float ndarray, rad/s^2
            ``qdd_cmd``, shaped as ``sensed.q``.
        """
        if np.ndim(sensed.q) == 1:
            out: FloatArray = self._command(rows(sensed), rows(ref))[0]
            return out
        return self._command(sensed, ref)

    def _command(self, sensed: Sensed, ref: Reference) -> FloatArray:
        qdd, lam = np.empty_like(sensed.q), np.empty((len(sensed.q), 1))
        for i, params in enumerate(self._params):  # the kinematics, arm by arm
            q, qd, q_d, qd_d, qdd_d = sensed.q[i], sensed.qd[i], ref.q[i], ref.qd[i], ref.qdd[i]
            ts, ts_d = link_transforms(q, params), link_transforms(q_d, params)
            j, j_dot = jacobians(ts, qd, ts[-1][:3, 3])
            j_d, j_d_dot = jacobians(ts_d, qd_d, ts_d[-1][:3, 3])
            xd_d = j_d @ qd_d
            xdd_d = j_d @ qdd_d + j_d_dot @ qd_d
            e = pose_error(ts_d[-1], ts[-1])
            a = xdd_d + self._kv[i] * (xd_d - j @ qd) + self._kp[i] * e
            rhs = a - j_dot @ qd
            qdd[i], lam[i, 0] = damped_solve(j, rhs, *self._limits[i])
        self._rows["lambda"] = lam
        return qdd

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: the model's torque at the resolved joint acceleration
        ``qdd_cmd``."""
        return self._kernel.inverse_dynamics(sensed.q, sensed.qd, self._command(sensed, ref))
