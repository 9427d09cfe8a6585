"""The arm as data: parameter sets (AKB86), the modified-DH transform, URDF generation.

Layer 0: imports nothing else of puma_pin (only the private ``_checks`` and ``_io``).

* :mod:`.parameters` -- ``Link``, ``ArmParameters``, ``AKB86``, payload and friction variants;
* :mod:`.dh` -- Craig's modified-DH joint transform, used by kinematics, Newton-Euler and URDF;
* :mod:`.urdf` -- the URDF generator behind ``models/puma560.urdf``.
"""
