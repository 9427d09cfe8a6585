"""Kinematics of the PUMA 560: forward, closed-form inverse (8 branches), Jacobian, rotations.

Layer 1: may import :mod:`puma_pin.model`.

* :mod:`.rotations` -- rotations, Z-Y-X Euler angles, rigid transforms;
* :mod:`.forward` -- link transforms, flange pose, potential energy (KPUMA, RPUMA);
* :mod:`.inverse` -- closed-form inverse kinematics (IKPUMA);
* :mod:`.jacobian` -- geometric Jacobian, manipulability, singularity margins.
"""
