"""Plant integrators: one step of ``qdd = f(q, qd, tau)`` at a held torque.

A registry like SciPy's ``solve_ivp`` methods: name -> step function
``step(f, q, qd, tau, dt) -> (q_next, qd_next, qdd)``, with ``f`` the plant's unchecked forward
dynamics and ``qdd`` the acceleration at the start of the step (what the simulator records).

============ ============================================================================
name         step
============ ============================================================================
``thesis``   ``qd' = qd + qdd dt``, ``q' = q + qd' dt + qdd dt^2 / 2`` (thesis ch. 6, as
             printed: the new velocity and the half-acceleration term; first order)
``euler``    semi-implicit (symplectic) Euler: ``qd' = qd + qdd dt``, ``q' = q + qd' dt``
``rk4``      classical fourth-order Runge-Kutta on ``(q, qd)``, all stages at the held torque
============ ============================================================================

References
----------
E. Hairer, C. Lubich, G. Wanner, *Geometric Numerical Integration*, Springer, 2006 (symplectic
Euler). W. H. Press et al., *Numerical Recipes*, 3rd ed., 2007, section 17.1 (RK4).
"""

from __future__ import annotations

from collections.abc import Callable

from .._checks import FloatArray

__all__ = ["INTEGRATORS", "Step", "euler", "rk4", "thesis"]

Accel = Callable[[FloatArray, FloatArray, FloatArray], FloatArray]
Step = Callable[
    [Accel, FloatArray, FloatArray, FloatArray, float], tuple[FloatArray, FloatArray, FloatArray]
]


def thesis(
    f: Accel, q: FloatArray, qd: FloatArray, tau: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The thesis's linear integrator (chapter 6), for reproduction.

    >>> import numpy as np
    >>> q, qd, qdd = thesis(lambda q, qd, tau: tau, np.zeros(1), np.zeros(1), np.ones(1), 0.1)
    >>> round(float(q[0]), 6), round(float(qd[0]), 6)
    (0.015, 0.1)
    """
    qdd = f(q, qd, tau)
    qd_next = qd + qdd * dt
    return q + qd_next * dt + (0.5 * dt * dt) * qdd, qd_next, qdd


def euler(
    f: Accel, q: FloatArray, qd: FloatArray, tau: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Semi-implicit Euler: the velocity first, then the position with the new velocity."""
    qdd = f(q, qd, tau)
    qd_next = qd + qdd * dt
    return q + qd_next * dt, qd_next, qdd


def rk4(
    f: Accel, q: FloatArray, qd: FloatArray, tau: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Classical RK4 on ``x = (q, qd)``, ``x' = (qd, f(q, qd, tau))``, torque held."""
    h = 0.5 * dt
    a1 = f(q, qd, tau)
    v2 = qd + h * a1
    a2 = f(q + h * qd, v2, tau)
    v3 = qd + h * a2
    a3 = f(q + h * v2, v3, tau)
    v4 = qd + dt * a3
    a4 = f(q + dt * v3, v4, tau)
    s = dt / 6.0
    return q + s * (qd + 2.0 * v2 + 2.0 * v3 + v4), qd + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4), a1


INTEGRATORS: dict[str, Step] = {"thesis": thesis, "euler": euler, "rk4": rk4}
"""Every integrator by name."""
