"""Slotine & Li's adaptive control: no measured acceleration (the thesis's chapter 7 question).

With the sliding variable ``s = ed + Lambda e`` and the reference motion
``qd_r = qd_d + Lambda e``, ``qdd_r = qdd_d + Lambda ed``,

    tau = D^(q) qdd_r + C^(q, qd) qd_r + g^(q) + K_D s,      P^' = Gamma Y^T s,

where ``Y`` is the regressor of ``D qdd_r + C qd_r + g`` in the adapted parameters: it needs the
desired acceleration, never the measured one. Lyapunov's function ``s^T D s / 2 + P~^T
Gamma^-1 P~ / 2`` proves ``s -> 0`` using ``D' - 2C`` skew-symmetric (so ``C`` must be the
Christoffel Coriolis matrix: the controller's model provides it through ``coriolis_matrix``).

Gains by a stated rule, matching computed torque's ``kp = 100, kv = 20``: ``Lambda = kv / 2``
and ``K_D = (kv / 2) D^(q)``, so that with an exact model ``s' = -(kv/2) s`` and
``e' = -Lambda e + s``: a double pole at ``-kv / 2 = -10``, as computed torque's. The update
is discrete (as the thesis's 6.1), with the projection onto bounds.

Parameters adapted here must enter the torque only as ``Y = diag(qdd_r)`` columns: the motor
inertias ``Im1..Imn`` (the thesis's choice). Other parameters would need the two-velocity
regressor ``Y(q, qd, qd_r, qdd_r)``, which the dynamics interface does not offer.

References
----------
J.-J. E. Slotine, W. Li, "On the adaptive control of robot manipulators", Int. J. Robotics
Research 6(3), 1987, pp. 49-59.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._checks import FloatArray
from .adaptive import Adaptation, AdaptiveController, check_adaptive_arguments
from .base import Gains, Reference, Sensed, law

__all__ = ["SlotineLi"]


class SlotineLi(AdaptiveController):
    """Slotine & Li's adaptive controller adapting motor inertias ``Im``.

    Parameters
    ----------
    model : Dynamics and LinearInParameters with ``coriolis_matrix(q, qd)``
        The controller's model (for example ``PinocchioDynamics(AKB86, inertia_bias=0.1)``);
        its values of the adapted parameters are the initial estimates.
    gains : Gains
        ``kv`` sets ``Lambda = kv / 2`` and ``K_D = (kv / 2) D^`` (module docstring).
    adaptation : Adaptation
        Names ``Im<i>`` only; ``psi`` and ``acceleration`` are not used.
    period : float, s
    """

    name = "slotine-li"

    def __init__(
        self, model: Any, gains: Gains, adaptation: Adaptation, period: float = 0.005
    ) -> None:
        if not hasattr(model, "coriolis_matrix"):
            raise TypeError(
                "model must be LinearInParameters with a coriolis_matrix (e.g. "
                f"PinocchioDynamics), got {type(model).__name__}"
            )
        check_adaptive_arguments(model, gains, adaptation)  # before gains.n is read
        n = gains.n
        joints = []
        for p in adaptation.parameters:
            if not (p.startswith("Im") and p[2:].isdigit() and 1 <= int(p[2:]) <= n):
                raise ValueError(
                    f"adaptation.parameters must be motor inertias Im1..Im{n}, got {p!r}"
                )
            joints.append(int(p[2:]) - 1)
        self._init_adaptive(model, gains, adaptation, period)
        self.joints = np.array(joints)
        self.lam = gains.kv / 2.0
        self._lam = self.lam[None]

    per_arm = (*AdaptiveController.per_arm, "_lam")
    shared = ("record_names", "joints")

    @law
    def step(self, sensed: Sensed, ref: Reference) -> FloatArray:
        """The law over rows: ``M (qdd_r + Lambda s) + C qd_r + g + tau_f`` on the estimates,
        with ``s = ed + Lambda e``, ``qd_r = qd_d + Lambda e``; then the estimates' update."""
        lam, k = self._lam, self._kernel
        q, qd = sensed.q, sensed.qd
        e, ed = ref.q - q, ref.qd - qd
        s = ed + lam * e
        qd_r, qdd_r = ref.qd + lam * e, ref.qdd + lam * ed
        m = k.mass_matrix(q)
        c = k.coriolis_matrix(q, qd)
        tau: FloatArray = (
            np.einsum("nij,nj->ni", m, qdd_r + lam * s)
            + np.einsum("nij,nj->ni", c, qd_r)
            + k.gravity(q)
            + k.friction(qd)
        )
        # Y = diag(qdd_r) restricted to the adapted joints: Y^T s = qdd_r[j] s[j]
        j = self.joints
        step = self.period * self._gamma * qdd_r[:, j] * s[:, j]
        self._update_estimates(self._rows["estimates"] + step)
        return tau
