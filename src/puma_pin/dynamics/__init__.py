"""Dynamics: the interface and its backends, one module per algorithm family.

Layer 2: may import :mod:`puma_pin.model` and :mod:`puma_pin.kinematics`. Only
:mod:`.pinocchio_backend` imports Pinocchio (and :mod:`.backends`, the registry, names it);
importing the hand-written backends does not load it.

* :mod:`.interface` -- the ``Dynamics`` / ``LinearInParameters`` contract, kernels, friction;
* :mod:`.pinocchio_backend` -- RNEA, CRBA, ABA, Coriolis matrix, regressor;
* :mod:`.explicit` -- the AKB86 closed form (MAPUMA, COPUMA, CEPUMA, GRPUMA), per-arm batches;
* :mod:`.newton_euler`, :mod:`.walker_orin`, :mod:`.recursive` -- IDPUMA and DYPUMA;
* :mod:`.lagrange_euler` -- the O(n^4) reference;
* :mod:`.vec3`, :mod:`.opcount` -- generic-scalar 3-D primitives, operation counting;
* :mod:`.backends` -- the registry; :mod:`.validate` -- every backend against Pinocchio.
"""

from . import lanes as _lanes  # noqa: F401  (puts the compiled explicit kernel's batches on lanes)
