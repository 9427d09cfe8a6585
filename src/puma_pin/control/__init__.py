"""Controllers (thesis chapter 5): PD, PID, feedforward, computed torque, Craig's adaptive, and
the schemes chapter 5 reviews (MRAC, STR, LPAC, Slotine & Li, resolved acceleration).

Layer 3: may import :mod:`puma_pin.model`, :mod:`puma_pin.kinematics`,
:mod:`puma_pin.dynamics` and :mod:`puma_pin.trajectory`. A controller sees its own model only
through the dynamics interface (``Dynamics``, ``LinearInParameters``), never a backend's
internals, so any backend can be a controller's model.

* :mod:`.base` -- the contract, ``Gains``, sensed and reference samples, shared state plumbing;
* :mod:`.pid` -- PD (5.2) and PID with anti-windup (5.3);
* :mod:`.feedforward` -- model-based feedforward plus PD (5.4);
* :mod:`.computed_torque` -- computed torque (5.6-5.7), command forms (5.10-5.12), reduced models;
* :mod:`.adaptive` -- Craig's adaptive computed torque (5.20-5.28, discrete update 6.1);
* :mod:`.slotine_li` -- Slotine & Li's adaptive control (no measured acceleration);
* :mod:`.mrac` -- model reference adaptive control, gradient approach (5.13-5.15);
* :mod:`.self_tuning` -- indirect self-tuning pole-placement regulator (5.16);
* :mod:`.perturbation` -- linear perturbation adaptive control, LQ and PD (5.17-5.19);
* :mod:`.resolved_acceleration` -- resolved-acceleration control in Cartesian space;
* :mod:`.rls` -- recursive least squares with forgetting and a bounded covariance;
* :mod:`.registry` -- every controller by name, for the shared property tests.
"""
