"""Controllers (thesis chapter 5): PD, PID, feedforward, computed torque, Craig's adaptive.

Layer 3: may import :mod:`puma_pin.model`, :mod:`puma_pin.kinematics`,
:mod:`puma_pin.dynamics` and :mod:`puma_pin.trajectory`. A controller sees its own model only
through the dynamics interface (``Dynamics``, ``LinearInParameters``), never a backend's
internals, so any backend can be a controller's model.

* :mod:`.base` -- the contract, ``Gains``, sensed and reference samples, shared state plumbing;
* :mod:`.pid` -- PD (5.2) and PID with anti-windup (5.3);
* :mod:`.feedforward` -- model-based feedforward plus PD (5.4);
* :mod:`.computed_torque` -- computed torque (5.6-5.7), command forms (5.10-5.12), reduced models;
* :mod:`.adaptive` -- Craig's adaptive computed torque (5.20-5.28, discrete update 6.1);
* :mod:`.registry` -- every controller by name, for the shared property tests.
"""
