"""Arm data the tests share: friction, a loaded arm, and an arm on which every quantity differs.

Imported by name (``from arms import GENERIC``) from any test folder, since the data appear in
``parametrize`` lists and module constants, where a fixture cannot stand.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from puma_pin import AKB86, ArmParameters, Link

# Viscous and Coulomb coefficients differ from each other and from joint to joint, so a swap of
# the two, or of two joints, changes every friction torque.
VISCOUS = np.array([0.31, 0.47, 0.11, 0.023, 0.017, 0.052])
COULOMB = np.array([0.9, 1.7, 0.6, 0.13, 0.21, 0.08])
RUBBING = AKB86.with_payload(1.15).with_friction(VISCOUS, COULOMB)
"""AKB86 with a 1.15 kg payload and that friction."""
LIMITS = ((-2.1, 2.3), (-3.0, 0.7), (-0.8, 3.1), (-1.9, 2.9), (-1.7, 1.6), (-4.6, 4.4))
"""Joint limits: every bound differs from every other and from AKB86's."""


def generic_arm() -> ArmParameters:
    """A six-joint arm with nothing special: twists not multiples of 90 degrees, every length,
    angle offset, centre-of-mass coordinate and product of inertia non-zero and all distinct,
    distinct masses, motor inertias and joint limits, gravity 9.7, no friction. Data on which
    any swap of two quantities, or a dropped term, changes the result (AKB86 has zero products
    of inertia, Ixx4 = Iyy4, Ixx5 = Iyy5, ...)."""
    rng = np.random.default_rng(2024)
    links = []
    for i, (lo, hi) in enumerate(LIMITS):
        r = np.linalg.qr(rng.normal(size=(3, 3)))[0]  # a rotation (or reflection: fine here)
        ic = r @ np.diag(np.array([0.02, 0.03, 0.04]) * (1.0 + 0.3 * i)) @ r.T
        links.append(
            Link(
                alpha=float(rng.uniform(-2.5, 2.5)),
                a=float(rng.uniform(-0.3, 0.3)),
                d=float(rng.uniform(-0.3, 0.3)),
                theta=float(rng.uniform(-1.0, 1.0)),
                mass=float(3.0 - 0.4 * i),
                com=tuple(float(x) for x in rng.uniform(-0.1, 0.1, 3)),
                inertia=(ic[0, 0], ic[1, 1], ic[2, 2], ic[0, 1], ic[0, 2], ic[1, 2]),
                motor_inertia=0.5 + 0.1 * i,
                q_min=lo,
                q_max=hi,
            )
        )
    return ArmParameters("generic", tuple(links), gravity=9.7)


GENERIC = generic_arm()
"""The arm of :func:`generic_arm`."""


_L = AKB86.links
PUMA_ALT = ArmParameters(
    "puma, other lengths",
    (
        _L[0],
        dataclasses.replace(_L[1], d=0.21),
        dataclasses.replace(_L[2], a=0.47, d=-0.05),
        dataclasses.replace(_L[3], a=0.035, d=0.39),
        _L[4],
        _L[5],
    ),
    gravity=9.7,
)
"""A PUMA structure with lengths unlike AKB86's: a3 > 0, d2 + d3 = 0.16, d4 / a3 another ratio."""
