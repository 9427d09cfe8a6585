"""The AKB86 explicit closed-form model of the PUMA 560 (thesis eq. 4.25).

``tau = A(q) qdd + B(q) [qd qd] + C(q) [qd^2] + g(q)`` with

* ``A`` (6, 6): the kinetic-energy matrix, motor inertias ``Im_i`` on its diagonal (MAPUMA);
* ``B`` (6, 15): Coriolis coefficients for ``[qd qd] = (qd1 qd2, qd1 qd3, ..., qd5 qd6)`` (COPUMA);
* ``C`` (6, 6): centrifugal coefficients for ``[qd^2] = (qd1^2, ..., qd6^2)`` (CEPUMA);
* ``g`` (6,): the holding torque against gravity (GRPUMA).

The formulas are a full closed form of AKB86's model (its A, B, C and g), re-derived symbolically
from the AKB86 link parameters and grouped into constants in the paper's style (nothing dropped;
checked against Pinocchio and Newton-Euler, since the printed appendix was not available),
written out with each trigonometric monomial computed once. The entries keep AKB86's names in their
comments (``b1,23`` is row 1, velocity product ``qd2 qd3``, in AKB86's 1-based numbering); where
an entry equals another up to sign (joints 2 and 3 are parallel, and ``b_i,jk = -b_j,ik`` when
``a_ij`` does not depend on ``q_k``) the code reuses it. Nothing depends on ``q1`` or ``q6``.

The model is linear in its 33 constants (:data:`NAMES`), so :meth:`ExplicitDynamics.regressor`
comes for free: it is the same formulas evaluated with the constants replaced by unit vectors.

**I19.** AKB86's table lists I19 = 0.0003 ± 0.0014 kg m^2, but no term of the full derived model
carries a separate I19 (its place in the paper's grouping is unknown, and its uncertainty exceeds
its value). The library's constant set therefore has no I19: 22 inertial constants I1..I23 less
I19, six motor inertias, five gravity constants.

References
----------
B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial parameters of the
PUMA 560 arm", IEEE ICRA 1986. Thesis chapter 4, eq. 4.25 and Appendix B (MAPUMA, COPUMA, CEPUMA,
GRPUMA, CONST).
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import (
    FloatArray,
    _as_real,
    check_batch,
    check_names,
    check_real,
    check_state,
    check_vector,
)
from ..model.dh import check_puma_geometry
from ..model.parameters import AKB86, ArmParameters
from . import compiled as _compiled
from .interface import (
    CheckedDynamics,
    KernelBase,
    SingularMassMatrix,
    finite_result,
    friction_names,
    friction_of,
    friction_torque,
    solve_spd,
    solve_spd_rows,
)

__all__ = [
    "INERTIAL",
    "NAMES",
    "PAIRS",
    "PARAMETER_NAMES",
    "PARAMETER_NAMES_ASYMMETRIC",
    "QUOTED_AKB86",
    "CompiledExplicitKernel",
    "ExplicitConstants",
    "ExplicitDynamics",
    "ExplicitKernel",
    "compiled_functions",
    "velocity_products",
]

NAMES: tuple[str, ...] = (
    *(f"I{i}" for i in range(1, 24) if i != 19),
    *(f"Im{i}" for i in range(1, 7)),
    *(f"g{i}" for i in range(1, 6)),
)
"""The 33 constants, in the order of :attr:`ExplicitConstants.vector` (no I19, see above)."""

INERTIAL = tuple(n for n in NAMES if n.startswith("I"))
"""The 28 inertial constants (I and Im) that :meth:`ExplicitConstants.scaled` scales."""

PAIRS: tuple[tuple[int, int], ...] = tuple((j, k) for j in range(6) for k in range(j + 1, 6))
"""The 15 velocity products of ``[qd qd]``, 0-based joint pairs (0, 1), (0, 2), ..., (4, 5)."""

QUOTED_AKB86: dict[str, tuple[float, float]] = {
    "I1": (1.43, 0.05), "I2": (1.75, 0.07), "I3": (1.38, 0.05), "I4": (0.69, 0.02),
    "I5": (0.372, 0.031), "I6": (0.333, 0.016), "I7": (0.298, 0.029), "I8": (-0.134, 0.014),
    "I9": (0.0238, 0.012), "I10": (-0.0213, 0.0022), "I11": (-0.0142, 0.0070),
    "I12": (-0.011, 0.0011), "I13": (-0.00379, 0.0009), "I14": (0.00164, 0.00007),
    "I15": (0.00125, 0.0003), "I16": (0.00124, 0.0003), "I17": (0.000642, 0.0003),
    "I18": (0.000431, 0.00013), "I19": (0.0003, 0.0014), "I20": (-0.000202, 0.0008),
    "I21": (-0.0001, 0.00006), "I22": (-0.000058, 0.000015), "I23": (0.00004, 0.00002),
    "Im1": (1.14, 0.27), "Im2": (4.71, 0.54), "Im3": (0.827, 0.093), "Im4": (0.200, 0.016),
    "Im5": (0.179, 0.014), "Im6": (0.193, 0.016),
    "g1": (-37.2, 0.5), "g2": (-8.44, 0.20), "g3": (1.02, 0.50), "g4": (0.249, 0.025),
    "g5": (-0.0282, 0.0056),
}  # fmt: skip
"""AKB86's printed constants (value, ±) as commonly quoted; not verified against the paper.
For comparison only: the model uses constants computed from the link parameters."""


def _require(ok: bool, what: str) -> None:
    if not ok:
        raise ValueError(f"params violate the explicit model's assumption: {what}")


@dataclass(frozen=True)
class ExplicitConstants:
    """The 33 constants of the explicit model (thesis CONST): I1..I23 less I19, Im1..Im6, g1..g5.

    Parameters
    ----------
    values : tuple of 33 float
        In ``NAMES`` order; kg m^2 for I and Im, N m for g.

    Examples
    --------
    >>> c = ExplicitConstants.from_parameters(AKB86)
    >>> round(c["I6"], 4), round(c["g1"], 2)
    (0.3336, -37.23)
    >>> c.scaled(0.1)["Im2"] == 1.1 * c["Im2"], c.scaled(0.1)["g1"] == c["g1"]
    (True, True)
    """

    values: tuple[float, ...]

    def __post_init__(self) -> None:
        vals = check_vector("ExplicitConstants.values", self.values, len(NAMES))
        object.__setattr__(self, "values", tuple(vals.tolist()))

    def __getitem__(self, name: str) -> float:
        try:
            return self.values[NAMES.index(name)]
        except ValueError:
            hint = (
                " (the model has no I19: see puma_pin.dynamics.explicit)" if name == "I19" else ""
            )
            raise KeyError(f"no constant named {name!r}{hint}") from None

    @property
    def vector(self) -> FloatArray:
        """(33,) the constants in ``NAMES`` order."""
        return np.array(self.values, dtype=np.float64)

    def as_dict(self) -> dict[str, float]:
        """The constants by name.

        Returns
        -------
        dict of str to float
            ``{"I1": ..., ..., "g5": ...}`` in ``NAMES`` order; SI units (kg m^2, N m).
        """
        return dict(zip(NAMES, self.values, strict=True))

    @classmethod
    def from_vector(cls, vector: ArrayLike) -> ExplicitConstants:
        """Constants from a vector.

        Parameters
        ----------
        vector : (33,) float
            The constants in ``NAMES`` order (``I1..I23, Im1..Im6, g1..g5``), as :attr:`vector`
            gives them.

        Returns
        -------
        ExplicitConstants
            The same numbers as a named set.
        """
        return cls(tuple(check_vector("vector", vector, len(NAMES)).tolist()))

    def replace(self, **changes: float) -> ExplicitConstants:
        """A copy with some constants changed by name, e.g. ``replace(Im1=1.254)``.

        Parameters
        ----------
        **changes : float
            New values by constant name (``I1``, ``Im1``, ``g1``, ...).

        Returns
        -------
        ExplicitConstants
            The copy; this set is unchanged.

        Raises
        ------
        KeyError
            If a name is not a constant's.
        """
        d = self.as_dict()
        for name, value in changes.items():
            if name not in d:
                raise KeyError(f"no constant named {name!r}")
            d[name] = check_real(name, value)
        return ExplicitConstants(tuple(d[n] for n in NAMES))

    def scaled(self, inertia_bias: float) -> ExplicitConstants:
        """Inertial constants (I and Im) times ``1 + inertia_bias``; g unchanged (thesis ``bias``).

        The thesis's controller model uses ``inertia_bias = 0.1``: lengths, masses and gravity
        constants stay exact.

        Parameters
        ----------
        inertia_bias : float
            Relative error of the inertial constants, > -1 (0.1: 10 % too large).

        Returns
        -------
        ExplicitConstants
            The scaled copy.
        """
        f = 1.0 + check_real("inertia_bias", inertia_bias, low=-1.0, strict=True)
        values = [v * f if n in INERTIAL else v for n, v in zip(NAMES, self.values, strict=True)]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"inertia_bias {inertia_bias:g} overflows the inertial constants")
        return ExplicitConstants(tuple(values))

    @classmethod
    def from_parameters(cls, params: ArmParameters = AKB86) -> ExplicitConstants:
        """Compute the constants I1..I23, Im1..Im6, g1..g5 from link parameters (AKB86's grouping).

        Parameters
        ----------
        params : ArmParameters
            The arm; default AKB86 (payloads included as the last link's mass and inertia).

        Returns
        -------
        ExplicitConstants
            The 33 constants of the explicit model.

        Raises
        ------
        ValueError
            If the constants overflow (absurd masses or lengths), or the parameters break an
            assumption of the closed form: AKB86 kinematic structure,
            centres of mass r1 = 0 (or m1 = 0), rx3 = 0, r4 and r6 on their z axes, r5 = 0, no
            products of inertia, and a symmetric link 6 (Ixx6 = Iyy6).
        """
        check_puma_geometry(params)
        links = params.links
        for i, link in enumerate(links):
            _require(
                all(p == 0.0 for p in link.inertia[3:]), f"link {i} has no products of inertia"
            )
        _require(links[0].mass == 0.0 or links[0].com[:2] == (0.0, 0.0), "r1 on axis 1")
        _require(links[2].com[0] == 0.0, "rx3 = 0")
        _require(links[3].com[:2] == (0.0, 0.0), "r4 on axis 4")
        _require(links[4].com == (0.0, 0.0, 0.0), "r5 = 0")
        _require(links[5].com[:2] == (0.0, 0.0), "r6 on axis 6")
        _require(abs(links[5].inertia[0] - links[5].inertia[1]) < 1e-15, "Ixx6 = Iyy6")

        try:  # Python floats raise OverflowError on ** where NumPy would give inf
            izz1 = links[0].inertia[2]
            ixx2, iyy2, izz2 = links[1].inertia[:3]
            ixx3, iyy3, izz3 = links[2].inertia[:3]
            ixx4, iyy4, izz4 = links[3].inertia[:3]
            ixx5, iyy5, izz5 = links[4].inertia[:3]
            ixx6, _, izz6 = links[5].inertia[:3]
            m2, m3, m4, m5, m6 = (k.mass for k in links[1:])
            rx2, ry2, rz2 = links[1].com
            rx3, ry3, rz3 = links[2].com
            rz4, rz6 = links[3].com[2], links[5].com[2]
            d2, d3, d4 = links[1].d, links[2].d, links[3].d
            a2, a3 = links[2].a, links[3].a
            g0 = params.gravity
            d23 = d2 + d3
            m56, m456 = m5 + m6, m4 + m5 + m6
            m3456 = m3 + m456
            w4 = m4 * (d4 + rz4) + m56 * d4  # first mass moment of links 4-6 along the forearm
            d = {
                "I1": izz1 + ixx2 + iyy3 + izz4 + iyy5 + izz6 + m2 * (ry2**2 + (d2 + rz2) ** 2)
                + m3 * (d23 + rz3) ** 2 + m456 * (d23**2 + a3**2),
                "I2": izz2 + m2 * (rx2**2 + ry2**2) + m3456 * a2**2,
                "I3": iyy2 - ixx2 + m2 * (rx2**2 - ry2**2) + m3456 * a2**2,
                "I4": m2 * rx2 * (d2 + rz2) + a2 * (m3 * (d23 + rz3) + m456 * d23),
                "I5": a2 * (w4 - m3 * ry3),
                "I6": izz3 + ixx4 + ixx5 + ixx6 + m3 * ry3**2 + m4 * ((d4 + rz4) ** 2 + a3**2)
                + m56 * (d4**2 + a3**2) + m6 * rz6**2,
                "I7": ixx3 - iyy3 + iyy4 - izz4 + izz5 - iyy5 + ixx6 - izz6 + m3 * ry3**2
                + m4 * ((d4 + rz4) ** 2 - a3**2) + m56 * (d4**2 - a3**2) + m6 * rz6**2,
                "I8": m3 * ry3 * (d23 + rz3) - d23 * w4,
                "I9": m2 * ry2 * (d2 + rz2),
                "I10": 2.0 * a3 * w4,
                "I11": -2.0 * m2 * rx2 * ry2,
                "I12": a2 * a3 * m456,
                "I13": a3 * d23 * m456,
                "I14": izz4 + iyy5 + izz6,
                "I15": m6 * rz6 * d4,
                "I16": m6 * rz6 * a2,
                "I17": izz5 + ixx6 + m6 * rz6**2,
                "I18": m6 * rz6 * d23,
                "I20": iyy5 + izz6 - ixx5 - ixx6 - m6 * rz6**2,
                "I21": ixx4 + ixx5 - iyy4 - izz5,
                "I22": m6 * rz6 * a3,
                "I23": izz6,
                **{f"Im{i + 1}": k.motor_inertia for i, k in enumerate(links)},
                "g1": -g0 * (m2 * rx2 + m3456 * a2),
                "g2": -g0 * (w4 - m3 * ry3),
                "g3": g0 * m2 * ry2,
                "g4": -g0 * (m3 * rx3 + m456 * a3),
                "g5": -g0 * m6 * rz6,
            }  # fmt: skip
        except OverflowError:
            d = {"overflow": math.inf}
        bad = [n for n, v in d.items() if not math.isfinite(v)]
        if bad:
            raise ValueError(
                f"params: the explicit model's constants of {params.name!r} are not finite "
                f"({', '.join(bad)}): an absurd mass, length or inertia"
            )
        return cls(tuple(d[n] for n in NAMES))


# --------------------------------------------------------------------------------------------
# The formulas. ``t`` holds (S2, C2, S3, C3, S4, C4, S5, C5, S23, C23), ``k`` the 33 constants in
# NAMES order; both may be floats or broadcastable arrays (a batch of states, or unit vectors of
# constants for the regressor). Monomial names list their factors: S4_S5_C23 = S4 * S5 * C23.
# --------------------------------------------------------------------------------------------


# fmt: off


def _mass_entries(t: Any, k: Any) -> tuple[Any, ...]:
    """Unique entries of A (MAPUMA); ``A_MAP`` says where each goes."""
    S2, C2, S3, C3, S4, C4, S5, C5, S23, C23 = t
    (I1, I2, I3, I4, I5, I6, I7, I8, I9, I10, I11, I12, I13, I14, I15, I16, I17, I18, I20, I21,
     I22, I23, Im1, Im2, Im3, Im4, Im5, Im6, _, _, _, _, _,) = k
    C2_C23 = C23 * C2
    C2_S23 = C2 * S23
    C2sq = C2 * C2
    C3_S5 = C3 * S5
    C4_C5 = C5 * C4
    C4_S5 = S5 * C4
    C4sq = C4 * C4
    C5_C23 = C5 * C23
    S23_C23 = C23 * S23
    S23sq = S23 * S23
    S2_C2 = C2 * S2
    S3_C5 = S3 * C5
    S4_S23 = S23 * S4
    S4_S5 = S5 * S4
    S5_S23 = S5 * S23
    S5sq = S5 * S5
    C2_C4_S5 = C4_S5 * C2
    C2_C5_S23 = C2_S23 * C5
    S4_C5 = C5 * S4
    C2_S4_C5 = C2 * S4_C5
    C3_C4_S5 = C3_S5 * C4
    C4_C5_C23 = C4_C5 * C23
    C4_S5_C23 = C4_S5 * C23
    C4_S5_S23 = S5_S23 * C4
    C5_S23_C23 = S23_C23 * C5
    C5_S23sq = S23sq * C5
    S2_S4_S5 = S4_S5 * S2
    S3_C4_C5 = S3_C5 * C4
    S3_S4_S5 = S4_S5 * S3
    S4_C4_S23 = S4_S23 * C4
    S4_C5_C23 = S4_C5 * C23
    S4_C5_S23 = S4_C5 * S23
    S4_S5_C23 = S4_S5 * C23
    S4_S5_C5 = S4_C5 * S5
    S4_S5_S23 = S5_S23 * S4
    S5sq_C23 = S5sq * C23
    C2_C4_S5_C23 = C4_S5_C23 * C2
    C4_S5_C23sq = C4_S5_C23 * C23
    C4_S5_C5_S23 = C4_S5_S23 * C5
    C4_S5_S23_C23 = C4_S5_C23 * S23
    C4sq_S23sq = S23sq * C4sq
    S4_S5_C5_C23 = S4_C5_C23 * S5
    S4sq = S4 * S4
    S4sq_S5sq = S5sq * S4sq
    S5sq_S23sq = S5sq * S23sq
    C4_S5_C5_S23_C23 = C4_S5_C5_S23 * C23
    S4_C4_S5sq_S23 = S4_S5_S23 * C4_S5
    C4sq_S5sq_S23sq = C4sq_S23sq * S5sq
    a15 = I23*S4_S5  # a26
    a35 = I23*C5  # a46
    a05 = I23*(C5_C23 - C4_S5_S23)  # a16
    a23 = -I15*S4_S5 + I20*S4_S5_C5  # a34
    a44 = (Im5 + I17)  # a55
    a55 = (Im6 + I23)  # a66
    a13 = a23 - I16*S3_S4_S5  # a24 = a34 + ...
    a24 = I15*C4_C5 + I17*C4 + I22*S5  # a35
    a33 = -I20*S5sq + (Im4 + I14)  # a44
    a14 = a24 + I16*(C3_S5 + S3_C4_C5)  # a25 = a35 + ...
    a04 = I15*S4_C5_S23 + I16*C2_S4_C5 + I17*S4_S23 + I18*(S5_S23 - C4_C5_C23) + I22*S4_C5_C23  # a15
    a22 = 2*I15*C5 + I20*S4sq_S5sq - I21*C4sq + 2*I22*C4_S5 + (Im3 + I6)  # a33
    a03 = I14*C23 + I15*C4_S5_S23 + I16*C2_C4_S5 + I18*S4_S5_C23 - I20*(S5sq_C23 + C4_S5_C5_S23) + I22*C4_S5_C23  # a14
    a02 = I8*C23 + I13*S23 - I15*S4_S5_C23 - I18*(C5_C23 - C4_S5_S23) + I20*(S4_S5_C5_C23 - S4_C4_S5sq_S23) - I21*S4_C4_S23 + I22*S4_S5_S23  # a13
    a12 = a22 + I5*S3 + I12*C3 + I16*(S3_C5 + C3_C4_S5) - Im3  # a23 = a33 + ...
    a11 = a22 + 2*I5*S3 + 2*I12*C3 + 2*I16*(S3_C5 + C3_C4_S5) + (Im2 - Im3 + I2)  # a22 = a33 + ...
    a01 = a02 + I4*S2 + I9*C2 + I16*S2_S4_S5  # a12 = a13 + ...
    a00 = a33 + I3*C2sq + 2*I5*C2_S23 + I7*S23sq + I10*S23_C23 + I11*S2_C2 + 2*I12*C2_C23 + 2*I15*(C5_S23sq + C4_S5_S23_C23) + 2*I16*(C2_C5_S23 + C2_C4_S5_C23) + 2*I18*S4_S5 + I20*S5sq_S23sq + I20*C4sq_S5sq_S23sq - 2*I20*C4_S5_C5_S23_C23 + I21*C4sq_S23sq + 2*I22*(C5_S23_C23 + C4_S5_C23sq) + (Im1 - Im4 + I1 - I14)  # a11 = a44 + ...
    return (a15, a35, a05, a23, a44, a55, a13, a24, a33, a14, a04, a22, a03, a02, a12, a11, a01,
            a00,)


def _velocity_entries(t: Any, k: Any) -> tuple[Any, ...]:
    """Unique entries of B and C (COPUMA, CEPUMA); ``VEL_MAP`` says where each goes."""
    S2, C2, S3, C3, S4, C4, S5, C5, S23, C23 = t
    (_, _, I3, I4, I5, _, I7, I8, I9, I10, I11, I12, I13, I14, I15, I16, I17, I18, I20, I21, I22,
     I23, _, _, _, _, _, _, _, _, _, _, _,) = k
    C2_C23 = C23 * C2
    C2_S23 = C2 * S23
    C2sq = C2 * C2
    C3_C5 = C3 * C5
    C4_C5 = C5 * C4
    C4_S23 = C4 * S23
    C4_S5 = S5 * C4
    C5_S23 = C5 * S23
    S23_C23 = C23 * S23
    S23sq = S23 * S23
    S2_C2 = C2 * S2
    S2_C23 = C23 * S2
    S2_S23 = S2 * S23
    S3_S5 = S3 * S5
    S4_C23 = C23 * S4
    S4_C4 = C4 * S4
    S4_C5 = C5 * S4
    S4_S5 = S5 * S4
    S5_C23 = C23 * S5
    S5_C5 = C5 * S5
    C2_C4_C5 = C4_C5 * C2
    C2_C5_C23 = C2_C23 * C5
    C2_S4_S5 = S4_S5 * C2
    C2_S5_S23 = C2_S23 * S5
    C3_C4_C5 = C3_C5 * C4
    C3_S4_S5 = S4_S5 * C3
    C4_C5_C23 = C4_C5 * C23
    C4_C5_S23 = C4_C5 * S23
    C4_S23_C23 = S23_C23 * C4
    C4_S5_C23 = C4_S5 * C23
    C4_S5_C5 = C4_C5 * S5
    C4_S5_S23 = C4_S5 * S23
    C4sq_S23 = C4_S23 * C4
    C5_S23_C23 = S23_C23 * C5
    C5_S23sq = S23sq * C5
    S2_C4_S5 = C4_S5 * S2
    S2_C5_S23 = C5_S23 * S2
    S2_S4_C5 = S4_C5 * S2
    S3_C4_S5 = C4_S5 * S3
    S3_S4_C5 = S4_C5 * S3
    S4_C4_C23 = S4_C4 * C23
    S4_C5_C23 = S4_C5 * C23
    S4_C5_S23 = S4_C5 * S23
    S4_S5_C23 = S4_C23 * S5
    S4_S5_S23 = S4_S5 * S23
    S4_S5sq = S4_S5 * S5
    S5_C5_C23 = S5_C5 * C23
    S5_S23_C23 = S23_C23 * S5
    S5_S23sq = S23sq * S5
    S5_S23 = S5 * S23
    S5sq_S23 = S5 * S5_S23
    C2_C4_C5_C23 = C4_C5_C23 * C2
    C2_C4_S5_S23 = C2_S5_S23 * C4
    C2_S4_S5_C23 = C2_S4_S5 * C23
    C4_C5_S23_C23 = C4_C5_C23 * S23
    C4_C5_S23sq = C4_C5_S23 * S23
    C4_S5_C5_C23 = C4_C5_C23 * S5
    C4_S5_S23_C23 = C4_S5_C23 * S23
    C4_S5_S23sq = C4_S5_S23 * S23
    C4_S5sq_S23 = S5sq_S23 * C4
    C4sq_S23_C23 = C4sq_S23 * C23
    C4sq_S5_C5 = C4_S5_C5 * C4
    S2_C4_S5_C23 = C4_S5_C23 * S2
    S4_C4_S23sq = S4_C4 * S23sq
    S4_C4_S5sq = S4_S5sq * C4
    S4_S5_C5_S23 = S4_S5_S23 * C5
    S4_S5_S23_C23 = S4_S5_S23 * C23
    S4_S5_S23sq = S4_S5_S23 * S23
    S4_S5sq_C23 = S4_S5sq * C23
    S5_C5_S23sq = C5_S23sq * S5
    S5sq_S23_C23 = S5sq_S23 * C23
    C4_S5_C5_S23sq = C4_S5_S23sq * C5
    C4_S5sq_S23_C23 = S5sq_S23_C23 * C4
    C4sq_S5sq_S23 = C4_S5sq_S23 * C4
    S4_C4_S5_C5_S23 = S4_S5_C5_S23 * C4
    S4_C4_S5sq_C23 = S4_S5sq_C23 * C4
    S4_S5_C5_S23_C23 = S4_S5_S23_C23 * C5
    C4sq_S5_C5_S23sq = C4_S5_C5_S23sq * C4
    C4sq_S5sq_S23_C23 = C4_S5sq_S23_C23 * C4
    S4_C4_S5sq_S23sq = C4_S5_S23sq * S4_S5
    b0_13 = I23*S4_S5_S23  # b1,46
    b1_13 = I23*C4_S5  # b2,46
    b1_14 = I23*S4_C5  # b2,56
    b3_12 = -2*I20*S5_C5  # b4,45
    b3_14 = -I23*S5  # b4,56
    b0_8 = -I23*(C5_S23 + C4_S5_C23)  # b1,26
    b0_14 = -I23*(S5_C23 + C4_C5_S23)  # b1,56
    c23 = -I15*C4_S5 + I20*C4_S5_C5  # c34
    c24 = -I15*C4_S5 + I22*C5  # c35
    b2_6 = 2*I20*S4_C4_S5sq + 2*I21*S4_C4 - 2*I22*S4_S5  # b3,24
    b3_7 = (I17 + I20)*S4 - 2*I20*S4_S5sq  # b4,25
    c13 = c23 - I16*S3_C4_S5  # c24 = c34 + ...
    b1_5 = 2*I5*C3 - 2*I12*S3 + 2*I16*(C3_C5 - S3_C4_S5)  # b2,23
    b1_6 = b2_6 - 2*I16*C3_S4_S5  # b2,24 = b3,24 + ...
    b2_7 = -2*I15*S5 + 2*I20*(S5_C5 - C4sq_S5_C5) + 2*I22*C4_C5  # b3,25
    b2_12 = b3_7 - 2*I15*S4_C5 - 2*I17*S4  # b3,45 = b4,25 + ...
    b3_3 = (-I17 - I20)*C4_S23 - 2*I20*(S5_C5_C23 - C4_S5sq_S23)  # b4,15
    c14 = c24 + I16*(C3_C5 - S3_C4_S5)  # c25 = c35 + ...
    b1_12 = b2_12 - 2*I16*S3_S4_C5  # b2,45 = b3,45 + ...
    c03 = -I15*S4_S5_S23 - I16*C2_S4_S5 + I18*C4_S5_C23 + I20*S4_S5_C5_S23 - I22*S4_S5_C23  # c14
    c04 = c03 + I18*C5_S23 - I20*S4_S5_C5_S23  # c15 = c14 + ...
    b0_6 = (-I14 + I21)*S23 - 2*I18*S4_S5_S23 + 2*I20*(S5sq_S23 - C4sq_S5sq_S23) - 2*I21*C4sq_S23  # b1,24
    b0_7 = (I17 + I20)*S4_C23 + 2*I18*(S5_C23 + C4_C5_S23) - 2*I20*(S4_S5sq_C23 + S4_C4_S5_C5_S23)  # b1,25
    b1_7 = b2_7 - 2*I16*(S3_S5 - C3_C4_C5)  # b2,25 = b3,25 + ...
    b2_3 = -2*I15*S4_C5_C23 + (-I17 + I20)*S4_C23 - 2*I20*(S4_S5sq_C23 + S4_C4_S5_C5_S23) + 2*I22*S4_C5_S23  # b3,15
    b1_3 = b2_3 + 2*I16*S2_S4_C5  # b2,15 = b3,15 + ...
    b2_2 = (I14 + I21)*S23 - 2*I15*C4_S5_C23 + 2*I20*(C4_S5_C5_C23 - C4sq_S5sq_S23) - 2*I21*C4sq_S23 + 2*I22*C4_S5_S23  # b3,14
    b0_2 = -2*I15*S4_S5_S23_C23 - 2*I16*C2_S4_S5_C23 + 2*I18*C4_S5 + 2*I20*(S4_S5_C5_S23_C23 - S4_C4_S5sq_S23sq) - 2*I21*S4_C4_S23sq - 2*I22*(S4_S5 - S4_S5_S23sq)  # b1,14
    b0_12 = b3_3 + 2*I15*C4_C5_S23 + 2*I16*C2_C4_C5 + 2*I17*C4_S23 + 2*I18*S4_C5_C23 + 2*I22*C4_C5_C23  # b1,45 = b4,15 + ...
    b1_2 = b2_2 + 2*I16*S2_C4_S5  # b2,14 = b3,14 + ...
    b0_5 = -2*I8*S23 + 2*I13*C23 + 2*I15*S4_S5_S23 + 2*I18*(C5_S23 + C4_S5_C23) - 2*I20*(S4_S5_C5_S23 + S4_C4_S5sq_C23) - 2*I21*S4_C4_C23 + 2*I22*S4_S5_C23  # b1,23
    c01 = 0.5*b0_5 + I4*C2 - I9*S2 + I16*C2_S4_S5  # c12 = 0.5*b1,23 + ...
    b0_3 = b3_12 - 2*I15*(S5_S23sq - C4_C5_S23_C23) - 2*I16*(C2_S5_S23 - C2_C4_C5_C23) + 2*I18*S4_C5 - 2*I20*C4_S23_C23 + 4*I20*C4_S5sq_S23_C23 + 2*I20*C4sq_S5_C5_S23sq + 2*I20*S5_C5_S23sq + 2*I22*(C4_C5 - S5_S23_C23 - C4_C5_S23sq)  # b1,15 = b4,45 + ...
    b0_1 = -2*c23 + 2*I5*C2_C23 + 2*I7*S23_C23 - 2*I10*S23sq - 2*I12*C2_S23 + 4*I15*(C5_S23_C23 - C4_S5_S23sq) + 2*I16*(C2_C5_C23 - C2_C4_S5_S23) + 2*I20*C4sq_S5sq_S23_C23 + 2*I20*S5sq_S23_C23 + 4*I20*C4_S5_C5_S23sq + 2*I21*C4sq_S23_C23 - 4*I22*C4_S5_S23_C23 + 2*I22*C5 - 4*I22*C5_S23sq + I10  # b1,13 = -2*c34 + ...
    b0_0 = b0_1 - 2*I3*S2_C2 - 2*I5*S2_S23 + 2*I11*C2sq - 2*I12*S2_C23 - 2*I16*(S2_C5_S23 + S2_C4_S5_C23) - I11  # b1,12 = b1,13 + ...
    return (b0_13, b1_13, b1_14, b3_12, b3_14, b0_8, b0_14, c23, c24, b2_6, b3_7, c13, b1_5, b1_6,
            b2_7, b2_12, b3_3, c14, b1_12, c03, c04, b0_6, b0_7, b1_7, b2_3, b1_3, b2_2, b0_2,
            b0_12, b1_2, b0_5, c01, b0_3, b0_1, b0_0,)


def _gravity_entries(t: Any, k: Any) -> tuple[Any, ...]:
    """The non-zero gravity torques (GRPUMA); ``G_MAP`` says where each goes."""
    S2, C2, _, _, S4, C4, S5, C5, S23, C23 = t
    (_, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, _, g1, g2,
     g3, g4, g5,) = k
    C5_S23 = C5 * S23
    S5_C23 = C23 * S5
    C4_C5_S23 = C5_S23 * C4
    C4_S5_C23 = S5_C23 * C4
    S4_S23 = S23 * S4
    S4_S5_S23 = S5 * S4_S23
    gt3 = -g5*S4_S5_S23  # g_4
    gt4 = g5*(S5_C23 + C4_C5_S23)  # g_5
    gt2 = g2*S23 + g4*C23 + g5*(C5_S23 + C4_S5_C23)  # g_3
    gt1 = gt2 + g1*C2 + g3*S2  # g_2 = g_3 + ...
    return (gt3, gt4, gt2, gt1,)


A_MAP: tuple[tuple[str, int, int, int, float], ...] = (
    ('A', 0, 0, 17, 1.0),
    ('A', 0, 1, 16, 1.0),
    ('A', 1, 0, 16, 1.0),
    ('A', 0, 2, 13, 1.0),
    ('A', 2, 0, 13, 1.0),
    ('A', 0, 3, 12, 1.0),
    ('A', 3, 0, 12, 1.0),
    ('A', 0, 4, 10, 1.0),
    ('A', 4, 0, 10, 1.0),
    ('A', 0, 5, 2, 1.0),
    ('A', 5, 0, 2, 1.0),
    ('A', 1, 1, 15, 1.0),
    ('A', 1, 2, 14, 1.0),
    ('A', 2, 1, 14, 1.0),
    ('A', 1, 3, 6, 1.0),
    ('A', 3, 1, 6, 1.0),
    ('A', 1, 4, 9, 1.0),
    ('A', 4, 1, 9, 1.0),
    ('A', 1, 5, 0, 1.0),
    ('A', 5, 1, 0, 1.0),
    ('A', 2, 2, 11, 1.0),
    ('A', 2, 3, 3, 1.0),
    ('A', 3, 2, 3, 1.0),
    ('A', 2, 4, 7, 1.0),
    ('A', 4, 2, 7, 1.0),
    ('A', 2, 5, 0, 1.0),
    ('A', 5, 2, 0, 1.0),
    ('A', 3, 3, 8, 1.0),
    ('A', 3, 5, 1, 1.0),
    ('A', 5, 3, 1, 1.0),
    ('A', 4, 4, 4, 1.0),
    ('A', 5, 5, 5, 1.0),
)
"""(matrix, row, column, index into ``_mass_entries``, factor) of each non-zero entry."""


VEL_MAP: tuple[tuple[str, int, int, int, float], ...] = (
    ('B', 0, 0, 34, 1.0),
    ('B', 0, 1, 33, 1.0),
    ('B', 0, 2, 27, 1.0),
    ('B', 0, 3, 32, 1.0),
    ('B', 0, 5, 30, 1.0),
    ('B', 0, 6, 21, 1.0),
    ('B', 0, 7, 22, 1.0),
    ('B', 0, 8, 5, 1.0),
    ('B', 0, 9, 21, 1.0),
    ('B', 0, 10, 22, 1.0),
    ('B', 0, 11, 5, 1.0),
    ('B', 0, 12, 28, 1.0),
    ('B', 0, 13, 0, 1.0),
    ('B', 0, 14, 6, 1.0),
    ('B', 1, 2, 29, 1.0),
    ('B', 1, 3, 25, 1.0),
    ('B', 1, 4, 5, -1.0),
    ('B', 1, 5, 12, 1.0),
    ('B', 1, 6, 13, 1.0),
    ('B', 1, 7, 23, 1.0),
    ('B', 1, 9, 13, 1.0),
    ('B', 1, 10, 23, 1.0),
    ('B', 1, 12, 18, 1.0),
    ('B', 1, 13, 1, 1.0),
    ('B', 1, 14, 2, 1.0),
    ('B', 2, 2, 26, 1.0),
    ('B', 2, 3, 24, 1.0),
    ('B', 2, 4, 5, -1.0),
    ('B', 2, 6, 9, 1.0),
    ('B', 2, 7, 14, 1.0),
    ('B', 2, 9, 9, 1.0),
    ('B', 2, 10, 14, 1.0),
    ('B', 2, 12, 15, 1.0),
    ('B', 2, 13, 1, 1.0),
    ('B', 2, 14, 2, 1.0),
    ('B', 3, 0, 29, -1.0),
    ('B', 3, 1, 26, -1.0),
    ('B', 3, 3, 16, 1.0),
    ('B', 3, 4, 0, -1.0),
    ('B', 3, 5, 9, -1.0),
    ('B', 3, 7, 10, 1.0),
    ('B', 3, 8, 1, -1.0),
    ('B', 3, 10, 10, 1.0),
    ('B', 3, 11, 1, -1.0),
    ('B', 3, 12, 3, 1.0),
    ('B', 3, 14, 4, 1.0),
    ('B', 4, 0, 25, -1.0),
    ('B', 4, 1, 24, -1.0),
    ('B', 4, 2, 16, -1.0),
    ('B', 4, 4, 6, -1.0),
    ('B', 4, 5, 14, -1.0),
    ('B', 4, 6, 10, -1.0),
    ('B', 4, 8, 2, -1.0),
    ('B', 4, 9, 10, -1.0),
    ('B', 4, 11, 2, -1.0),
    ('B', 4, 13, 4, -1.0),
    ('B', 5, 0, 5, 1.0),
    ('B', 5, 1, 5, 1.0),
    ('B', 5, 2, 0, 1.0),
    ('B', 5, 3, 6, 1.0),
    ('B', 5, 6, 1, 1.0),
    ('B', 5, 7, 2, 1.0),
    ('B', 5, 9, 1, 1.0),
    ('B', 5, 10, 2, 1.0),
    ('B', 5, 12, 4, 1.0),
    ('C', 0, 1, 31, 1.0),
    ('C', 0, 2, 30, 0.5),
    ('C', 0, 3, 19, 1.0),
    ('C', 0, 4, 20, 1.0),
    ('C', 1, 0, 34, -0.5),
    ('C', 1, 2, 12, 0.5),
    ('C', 1, 3, 11, 1.0),
    ('C', 1, 4, 17, 1.0),
    ('C', 2, 0, 33, -0.5),
    ('C', 2, 1, 12, -0.5),
    ('C', 2, 3, 7, 1.0),
    ('C', 2, 4, 8, 1.0),
    ('C', 3, 0, 27, -0.5),
    ('C', 3, 1, 13, -0.5),
    ('C', 3, 2, 9, -0.5),
    ('C', 4, 0, 32, -0.5),
    ('C', 4, 1, 23, -0.5),
    ('C', 4, 2, 14, -0.5),
    ('C', 4, 3, 3, -0.5),
)
"""(matrix, row, column, index into ``_velocity_entries``, factor) of each non-zero entry."""


G_MAP: tuple[tuple[str, int, int, int, float], ...] = (
    ('g', 1, 0, 3, 1.0),
    ('g', 2, 0, 2, 1.0),
    ('g', 3, 0, 0, 1.0),
    ('g', 4, 0, 1, 1.0),
)
"""(matrix, row, column, index into ``_gravity_entries``, factor) of each non-zero entry."""
# fmt: on


# --------------------------------------------------------------------------------------------
# Assembly
# --------------------------------------------------------------------------------------------
def _trig_one(q: FloatArray) -> tuple[float, ...]:
    """(S2, C2, ..., S23, C23) as floats, computed exactly as :func:`_trig_many` does."""
    s, c = np.sin(q[1:5]).tolist(), np.cos(q[1:5]).tolist()
    s23 = s[0] * c[1] + c[0] * s[1]  # sin(q2 + q3)
    c23 = c[0] * c[1] - s[0] * s[1]  # cos(q2 + q3)
    return (s[0], c[0], s[1], c[1], s[2], c[2], s[3], c[3], s23, c23)


def _trig_many(q: FloatArray) -> tuple[FloatArray, ...]:
    """The same for a batch (N, 6): each entry (N,)."""
    angles = np.ascontiguousarray(q[:, 1:5].T)
    s, c = np.sin(angles), np.cos(angles)
    s23 = s[0] * c[1] + c[0] * s[1]
    c23 = c[0] * c[1] - s[0] * s[1]
    return (s[0], c[0], s[1], c[1], s[2], c[2], s[3], c[3], s23, c23)


_SHAPES = {"A": (6, 6), "B": (6, 15), "C": (6, 6), "g": (6, 1)}


def _fill(
    shape: tuple[int, ...],
    values: tuple[Any, ...],
    where: tuple[tuple[str, int, int, int, float], ...],
) -> dict[str, FloatArray]:
    """Scatter unique entries into the matrices their map names, batch ``shape`` leading."""
    out = {m: np.zeros((*shape, *_SHAPES[m])) for m in {w[0] for w in where}}
    for m, i, j, u, f in where:
        out[m][..., i, j] = values[u] if f == 1.0 else f * values[u]
    return out


def _matrices(
    t: Any, k: Any, shape: tuple[int, ...]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """A (..., 6, 6), B (..., 6, 15), C (..., 6, 6), g (..., 6) for trig ``t``, constants ``k``."""
    a = _fill(shape, _mass_entries(t, k), A_MAP)["A"]
    vel = _fill(shape, _velocity_entries(t, k), VEL_MAP)
    g = _fill(shape, _gravity_entries(t, k), G_MAP)["g"][..., 0]
    return a, vel["B"], vel["C"], g


_J, _K = (np.array(ix) for ix in zip(*PAIRS, strict=True))


def velocity_products(qd: FloatArray) -> FloatArray:
    """``[qd qd]`` (..., 15): ``qd_j qd_k`` for the pairs of :data:`PAIRS`.

    >>> velocity_products(np.arange(1.0, 7.0))[:3].tolist()  # qd1 qd2, qd1 qd3, qd1 qd4
    [2.0, 3.0, 4.0]
    """
    out: FloatArray = qd[..., _J] * qd[..., _K]
    return out


# Contraction plans: for each unique entry, the motion terms it multiplies (index into the stacked
# motion [qdd (6); [qd qd] (15); [qd^2] (6); 1]) and, per such term, the rows it adds to with
# their factors. The product entry x motion is formed once however many rows receive it.
_MOTION_OFFSET = {"A": 0, "B": 6, "C": 21, "g": 27}
Plan = tuple[tuple[int, tuple[tuple[int, tuple[tuple[int, float], ...]], ...]], ...]


def _plan(where: tuple[tuple[str, int, int, int, float], ...]) -> Plan:
    by_unique: dict[int, dict[int, list[tuple[int, float]]]] = {}
    for m, i, j, u, f in where:
        by_unique.setdefault(u, {}).setdefault(_MOTION_OFFSET[m] + j, []).append((i, f))
    return tuple(
        (u, tuple((mot, tuple(rows)) for mot, rows in motions.items()))
        for u, motions in sorted(by_unique.items())
    )


_PLANS = (_plan(A_MAP), _plan(VEL_MAP), _plan(G_MAP))


def _contraction_source(plan: Plan, name: str) -> str:
    """A plan as the source of straight-line code: ``tau[row] += factor * value * motion[term]``.

    The function ``name(tau, values, motion)`` performs exactly the plan's operations in the
    plan's order (in place). :func:`_compile` runs it in Python; :mod:`.compiled` compiles the same
    text with numba.
    """
    lines = [f"def {name}(tau, values, motion):"]
    for u, terms in plan:
        lines.append(f"    v = values[{u}]")
        for mot, rows in terms:
            lines.append(f"    p = v * motion[{mot}]")
            for i, f in rows:
                if f == 1.0:
                    lines.append(f"    tau[{i}] += p")
                elif f == -1.0:
                    lines.append(f"    tau[{i}] -= p")
                else:
                    lines.append(f"    tau[{i}] += {f!r} * p")
    return "\n".join(lines) + "\n"


def _compile(plan: Plan, name: str) -> Callable[[Any, tuple[Any, ...], Any], None]:
    """A plan unrolled once, at import, into a function of ``(tau, values, motion)``
    (:func:`_contraction_source`).

    It runs on floats, on NumPy rows of a batch and on operation counters alike (and a batch row
    equals a single call bit for bit). Unrolling removes the interpreter's loop overhead, three
    quarters of a single call's time.
    """
    namespace: dict[str, Any] = {}
    code = compile(_contraction_source(plan, name), f"<explicit model: {name}>", "exec")
    exec(code, namespace)
    fn: Callable[[Any, tuple[Any, ...], Any], None] = namespace[name]
    return fn


_CONTRACT_MASS, _CONTRACT_VELOCITY, _CONTRACT_GRAVITY = (
    _compile(plan, name) for plan, name in zip(_PLANS, ("mass", "velocity", "gravity"), strict=True)
)
_STAGES = (
    (_mass_entries, _CONTRACT_MASS),
    (_velocity_entries, _CONTRACT_VELOCITY),
    (_gravity_entries, _CONTRACT_GRAVITY),
)
"""(unique entries, contraction) of A qdd, of B [qd qd] + C [qd^2], and of g."""

# Where each unique entry of A goes in the flattened (6, 6) matrix, and with which factor.
_A_FLAT = np.array([6 * i + j for _, i, j, _, _ in A_MAP])
_A_SOURCE = np.array([u for _, _, _, u, _ in A_MAP])
_A_FACTOR = np.array([f for _, _, _, _, f in A_MAP])


def _mass_one(t: tuple[Any, ...], k: tuple[Any, ...]) -> FloatArray:
    """A (6, 6) at one state: the unique entries scattered by index arrays."""
    flat = np.zeros(36)
    flat[_A_FLAT] = np.array(_mass_entries(t, k))[_A_SOURCE] * _A_FACTOR
    return flat.reshape(6, 6)


_ZERO6 = np.zeros(6)


class ExplicitKernel(KernelBase):
    """The explicit model, unchecked, for one arm or for N arms (one per batch row).

    ``k`` holds the 33 constants as floats (one arm) or as (N,) arrays (N arms: the batch
    methods then take exactly N rows and evaluate row i with arm i's constants); ``viscous`` and
    ``coulomb`` are (6,) or (N, 6), and so is ``coulomb_neg`` (asymmetric friction: ``coulomb``
    the levels for ``qd > 0``, ``coulomb_neg`` those for ``qd < 0``) unless it is None.
    """

    n = 6

    def __init__(
        self,
        k: tuple[Any, ...],
        viscous: FloatArray,
        coulomb: FloatArray,
        arms: int | None,
        coulomb_neg: FloatArray | None = None,
    ) -> None:
        self._k = k
        self.arms = arms
        self._set_friction(viscous, coulomb, coulomb_neg)

    # -- the parameters, in place (an adaptive law's estimates) --------------------------------
    def parameter_table(self) -> FloatArray:
        """(rows, 45): each arm's constants, viscous and Coulomb coefficients (rows = 1 for one
        arm), in :data:`PARAMETER_NAMES` order; a copy. With asymmetric friction (rows, 51), in
        :data:`PARAMETER_NAMES_ASYMMETRIC` order."""
        rows = 1 if self.arms is None else self.arms
        table = np.array(self._k, dtype=np.float64).reshape(len(NAMES), -1).T
        coulomb = (
            (self.coulomb_pos,)
            if self.coulomb_neg is None
            else (self.coulomb_neg, self.coulomb_pos)
        )
        friction = (np.broadcast_to(x, (rows, 6)) for x in (self.viscous, *coulomb))
        out: FloatArray = np.hstack([np.broadcast_to(table, (rows, len(NAMES))), *friction])
        return out

    def set_parameters(
        self, index: Sequence[int] | np.ndarray[Any, Any], values: FloatArray
    ) -> None:
        """Set the parameters ``index`` (into :data:`PARAMETER_NAMES`) to ``values``, (p,) or
        (rows, p), in place: the next call computes with them. Nothing is validated."""
        idx = np.asarray(index, dtype=np.int64)
        if np.all(idx < len(NAMES)):  # constants only (an adaptive law's): written in place
            self._set_constants(idx, np.atleast_2d(np.asarray(values, dtype=np.float64)))
            return
        table = self.parameter_table()
        table[:, idx] = values
        self._load(table)

    def _set_constants(self, idx: np.ndarray[Any, Any], values: FloatArray) -> None:
        """Constants ``idx`` become ``values`` (1 or rows, p): floats rebuilt for one arm, the
        per-arm rows (views of one array, this kernel's own) written for N arms."""
        if self.arms is None:
            k = list(self._k)
            for c, j in enumerate(idx.tolist()):
                k[j] = float(values[0, c])
            self._k = tuple(k)
        else:
            for c, j in enumerate(idx.tolist()):
                self._k[j][:] = values[:, c]

    def _load(self, table: FloatArray) -> None:
        """Take the constants and friction of ``table`` (rows, 45), or (rows, 51) with
        asymmetric friction."""
        constants, viscous = table[:, :33], table[:, 33:39]
        coulomb, neg = (
            (table[:, 45:51], table[:, 39:45]) if table.shape[1] > 45 else (table[:, 39:45], None)
        )
        if self.arms is None:
            self._k = tuple(constants[0].tolist())
            self._set_friction(
                viscous[0].copy(), coulomb[0].copy(), None if neg is None else neg[0].copy()
            )
        else:
            self._k = tuple(np.ascontiguousarray(constants.T))
            self._set_friction(viscous.copy(), coulomb.copy(), None if neg is None else neg.copy())

    def fork(self) -> ExplicitKernel:
        """A private copy: setting its parameters leaves this kernel as it is."""
        out = copy.copy(self)
        out._load(self.parameter_table())
        return out

    def regressor_columns(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        index: Sequence[int] | np.ndarray[Any, Any],
    ) -> FloatArray:
        """Columns ``index`` of the regressor at one state (6, p), unchecked (the model is
        linear in its parameters, so they do not depend on the parameters' values)."""
        out: FloatArray = self.regressor_columns_batch(q[None], qd[None], qdd[None], index)[0]
        return out

    def regressor_columns_batch(
        self,
        q: FloatArray,
        qd: FloatArray,
        qdd: FloatArray,
        index: Sequence[int] | np.ndarray[Any, Any],
    ) -> FloatArray:
        """The same for N states (N, 6, p): a motor inertia's or a friction coefficient's
        column written down, a constant's the model's torque with that constant 1."""
        out = np.zeros((q.shape[0], 6, len(index)))
        t: tuple[Any, ...] | None = None
        for c, j in enumerate(index):
            if j >= len(NAMES):  # friction: viscous, then coulomb or coulomb_neg, coulomb_pos
                kind, i = divmod(j - len(NAMES), 6)
                if kind == 0:
                    out[:, i, c] = qd[:, i]
                elif self.coulomb_neg is None:
                    out[:, i, c] = np.sign(qd[:, i])
                else:
                    out[:, i, c] = -1.0 * (qd[:, i] < 0.0) if kind == 1 else 1.0 * (qd[:, i] > 0.0)
            elif NAMES[j].startswith("Im"):
                i = int(NAMES[j][2:]) - 1
                out[:, i, c] = qdd[:, i]
            else:
                t = _trig_many(q) if t is None else t
                out[:, :, c] = self._unit_torques(t, int(j), q, qd, qdd)
        return out

    def _unit_torques(
        self, t: Any, j: int, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> FloatArray:
        """(N, 6): the torque (no friction) with constant ``j`` 1 and the others 0."""
        unit = [0.0] * len(NAMES)
        unit[j] = 1.0
        out: FloatArray = np.asarray(_torque_many(t, tuple(unit), qd, qdd)).T
        return out

    def _single(self) -> None:
        if self.arms is not None:
            raise ValueError(
                f"this explicit model holds {self.arms} arms (per-arm constants): "
                "use the *_batch methods with one row per arm"
            )

    def _inverse_dynamics(
        self,
        t: tuple[Any, ...],
        qd: FloatArray,
        qdd: FloatArray,
        shape: tuple[int, ...],
        with_mass: bool = True,
    ) -> FloatArray:
        """Shared by the single (``shape == ()``) and the batch (``shape == (N,)``) paths.

        The unique entries of A, B, C and g are contracted with the motion as they come, in the
        same order of operations on both paths, so a batch row equals the single call bit for bit.
        ``with_mass=False`` skips ``A qdd`` (the bias torques, ``qdd = 0``).
        """
        motion: Any
        if shape:
            motion = _motion_many(qd, qdd)
            tau: Any = (
                friction_torque(self.viscous, self.coulomb_pos, qd, self.coulomb_neg).T.copy()
                if self.has_friction
                else np.zeros((6, *shape))
            )
        else:
            v = qd.tolist()
            motion = [*qdd.tolist(), *(v[j] * v[k] for j, k in PAIRS), *(x * x for x in v), 1.0]
            tau = (
                friction_torque(self.viscous, self.coulomb_pos, qd, self.coulomb_neg).tolist()
                if self.has_friction
                else [0.0] * 6
            )
        stages = _STAGES if with_mass else _STAGES[1:]
        for entries, contract in stages:
            contract(tau, entries(t, self._k), motion)
        out: FloatArray = np.asarray(tau, dtype=np.float64).T
        return out

    def _batch(self, q: FloatArray) -> tuple[tuple[FloatArray, ...], tuple[int, ...]]:
        if self.arms is not None and q.shape[0] != self.arms:
            raise ValueError(f"q must have {self.arms} rows, one per arm, got {q.shape[0]}")
        return _trig_many(q), (q.shape[0],)

    # -- one state -----------------------------------------------------------------------------
    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        self._single()
        return self._inverse_dynamics(_trig_one(q), qd, qdd, ())

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        self._single()
        return _mass_one(_trig_one(q), self._k)

    def gravity(self, q: FloatArray) -> FloatArray:
        self._single()
        return _fill((), _gravity_entries(_trig_one(q), self._k), G_MAP)["g"][:, 0]

    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        self._single()
        return self._inverse_dynamics(_trig_one(q), qd, _ZERO6, (), with_mass=False)

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        self._single()
        t = _trig_one(q)
        h = self._inverse_dynamics(t, qd, _ZERO6, (), with_mass=False)
        return solve_spd(_mass_one(t, self._k), tau - h)

    # -- batches ---------------------------------------------------------------------------------
    def inverse_dynamics_batch(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        t, shape = self._batch(q)
        return self._inverse_dynamics(t, qd, qdd, shape)

    def mass_matrix_batch(self, q: FloatArray) -> FloatArray:
        t, shape = self._batch(q)
        return _fill(shape, _mass_entries(t, self._k), A_MAP)["A"]

    def gravity_batch(self, q: FloatArray) -> FloatArray:
        t, shape = self._batch(q)
        return _fill(shape, _gravity_entries(t, self._k), G_MAP)["g"][..., 0]

    def bias_torques_batch(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        t, shape = self._batch(q)
        return self._inverse_dynamics(t, qd, np.zeros_like(qd), shape, with_mass=False)

    def forward_dynamics_batch(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        """Row by row the single call's numbers, bit for bit: the bias by the same contraction,
        the mass matrix's same entries, the same Cholesky solve per row (so a run of N arms does
        not depend on which arms share its batch)."""
        t, shape = self._batch(q)
        h = self._inverse_dynamics(t, qd, np.zeros_like(qd), shape, with_mass=False)
        m = _fill(shape, _mass_entries(t, self._k), A_MAP)["A"]
        return solve_spd_rows(m, tau - h)


PARAMETER_NAMES: tuple[str, ...] = (*NAMES, *friction_names(6))
"""The explicit backend's parameters: the 33 constants, then ``viscous1..6``, ``coulomb1..6``."""

PARAMETER_NAMES_ASYMMETRIC: tuple[str, ...] = (*NAMES, *friction_names(6, asymmetric=True))
"""Its parameters with asymmetric friction: the 33 constants, ``viscous1..6``,
``coulomb_neg1..6``, ``coulomb_pos1..6``."""


def _torque_many(t: tuple[Any, ...], k: tuple[float, ...], qd: FloatArray, qdd: FloatArray) -> Any:
    """``A qdd + B [qd qd] + C [qd^2] + g`` (no friction) for constants ``k`` at N states
    (trig entries (N,), ``qd``, ``qdd`` (N, 6)): 6 rows (N,)."""
    motion = _motion_many(qd, qdd)
    tau: Any = np.zeros((6, qd.shape[0]))
    for entries, contract in _STAGES:
        contract(tau, entries(t, k), motion)
    return tau


def _motion_many(qd: FloatArray, qdd: FloatArray) -> FloatArray:
    """The stacked motion ``[qdd; [qd qd]; [qd^2]; 1]`` (28, N) of N states (the contraction
    plans' terms)."""
    motion = np.empty((28, qd.shape[0]))
    motion[:6] = qdd.T
    motion[6:21] = velocity_products(qd).T
    motion[21:27] = (qd * qd).T
    motion[27] = 1.0
    return motion


class ExplicitDynamics(CheckedDynamics):
    """The explicit model as a dynamics backend (thesis MAPUMA, COPUMA, CEPUMA, GRPUMA).

    Parameters
    ----------
    constants : ExplicitConstants, or (33,) / (N, 33) float
        The model's constants (e.g. ``ExplicitConstants.from_parameters(AKB86).scaled(0.1)``
        for the thesis's biased controller model). An (N, 33) array holds N arms, one per row:
        the batch methods then take one row per arm, each evaluated with its own constants.
    viscous, coulomb : (6,) or (N, 6) float, optional
        Joint friction added on the torque side (thesis eq. 4.26); default none.
    compiled : bool, optional
        Run on the numba-compiled kernel (``CompiledExplicitKernel``, the ``fast`` extra)
        or on NumPy; default: compiled when numba is installed and ``PUMA_PIN_COMPILED`` is not
        ``0``. Both give the same numbers, bit for bit (``puma_pin.dynamics.compiled``).
    coulomb_neg : (6,) or (N, 6) float, optional
        Asymmetric Coulomb friction: the levels for ``qd < 0``; ``coulomb`` is then the levels
        for ``qd > 0`` and the parameters are ``PARAMETER_NAMES_ASYMMETRIC``.

    Examples
    --------
    >>> dyn = ExplicitDynamics.from_parameters(AKB86)
    >>> q = np.zeros(6)
    >>> np.round(dyn.gravity(q), 4).tolist()
    [0.0, -36.9858, 0.2489, 0.0, 0.0, 0.0]
    """

    name = "explicit"
    n = 6
    parameter_names = PARAMETER_NAMES
    unchecked: ExplicitKernel

    def __init__(
        self,
        constants: ExplicitConstants | ArrayLike,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
        compiled: bool | None = None,
        coulomb_neg: ArrayLike | None = None,
    ) -> None:
        if isinstance(constants, ExplicitConstants):
            table = constants.vector[None, :]
            arms = None
        else:
            table = _as_real("constants", constants, "(33,) or (N, 33)")
            if table.ndim == 1:
                table = check_vector("constants", table, len(NAMES))[None, :]
                arms = None
            elif table.ndim == 2 and table.shape[1] == len(NAMES) and len(table) > 0:
                arms = table.shape[0]
            else:
                raise ValueError(
                    f"constants must be ExplicitConstants or an array of shape (33,) or "
                    f"(N, 33), got {table.shape}"
                )
            if not np.all(np.isfinite(table)):
                raise ValueError("constants must be finite")
        self.arms = arms
        self.constants = ExplicitConstants(tuple(table[0].tolist())) if arms is None else None
        self.constants_table = table
        k = tuple(table[0].tolist()) if arms is None else tuple(np.ascontiguousarray(table.T))
        friction = self._friction_arg("viscous", viscous), self._friction_arg("coulomb", coulomb)
        neg = None if coulomb_neg is None else self._friction_arg("coulomb_neg", coulomb_neg)
        self.parameter_names = PARAMETER_NAMES if neg is None else PARAMETER_NAMES_ASYMMETRIC
        self.compiled = _use_compiled(compiled)
        self.unchecked = (
            CompiledExplicitKernel(k, *friction, arms, table, neg)
            if self.compiled
            else ExplicitKernel(k, *friction, arms, neg)
        )

    def _friction_arg(self, name: str, x: ArrayLike | None) -> FloatArray:
        """(6,) friction coefficients, or (N, 6) for a model of N arms; copied."""
        if x is None:
            return np.zeros(6)
        x = _as_real(name, x, "(6,) or (N, 6)")
        if self.arms is not None and np.ndim(x) == 2:
            out: FloatArray = check_batch(name, x, 6, self.arms).copy()
        elif np.ndim(x) != 1 and self.arms is not None:
            raise ValueError(f"{name} must have shape (6,) or ({self.arms}, 6), got {np.shape(x)}")
        else:
            out = check_vector(name, x, 6).copy()
        return out

    @classmethod
    def from_parameters(
        cls, params: ArmParameters = AKB86, compiled: bool | None = None
    ) -> ExplicitDynamics:
        """The explicit model of a parameter set.

        Parameters
        ----------
        params : ArmParameters
            The arm; default AKB86. Constants from :meth:`ExplicitConstants.from_parameters`,
            friction (symmetric or asymmetric) from its links.
        compiled : bool, optional
            The compiled (numba) kernel; default: when numba is installed.

        Returns
        -------
        ExplicitDynamics
            The backend.
        """
        c = ExplicitConstants.from_parameters(params)
        viscous, coulomb, neg = friction_of(params)
        return cls(c, viscous, coulomb, compiled=compiled, coulomb_neg=neg)

    # -- the model's matrices ----------------------------------------------------------------
    def matrices(self, q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The model's matrices at ``q`` (thesis eq. 4.25).

        ``tau = A qdd + B [qd_i qd_j]_{i<j} + C qd^2 + g`` plus friction.

        Parameters
        ----------
        q : (6,) float, rad
            Joint angles.

        Returns
        -------
        A : (6, 6) float ndarray, kg m^2
            The mass matrix.
        B : (6, 15) float ndarray, kg m^2
            Coriolis terms, per product ``qd_i qd_j``, ``i < j`` in row-major order.
        C : (6, 6) float ndarray, kg m^2
            Centrifugal terms, per ``qd_j^2``.
        g : (6,) float ndarray, N m
            Gravity torques.
        """
        q = check_vector("q", q, 6)
        self.unchecked._single()
        a, b, c, g = _matrices(_trig_one(q), self.unchecked._k, ())
        return _finite_matrices("matrices", a, b, c, g)

    def matrices_batch(self, q: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`matrices` of N configurations at once.

        Parameters
        ----------
        q : (N, 6) float, rad
            Joint angles, one configuration per row.

        Returns
        -------
        A, B, C, g : float ndarrays
            Shapes (N, 6, 6), (N, 6, 15), (N, 6, 6) and (N, 6); ``A[k]`` is ``matrices(q[k])[0]``.
        """
        (q,) = self._rows(q=q)
        t, shape = self.unchecked._batch(q)
        a, b, c, g = _matrices(t, self.unchecked._k, shape)
        return _finite_matrices("matrices_batch", a, b, c, g)

    # -- linear in the parameters -------------------------------------------------------------
    def parameters(self) -> FloatArray:
        """The backend's parameter vector.

        Returns
        -------
        theta : (45,) float ndarray
            The 33 constants, then the viscous and Coulomb coefficients (asymmetric friction:
            (51,), the Coulomb levels for ``qd < 0``, then for ``qd > 0``).
        """
        self.unchecked._single()
        out: FloatArray = self.unchecked.parameter_table()[0]
        return out

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Y : (6, 45) with ``Y @ parameters() == inverse_dynamics(q, qd, qdd)``.

        Column ``j < 33`` is the torque the model gives with constant ``NAMES[j]`` set to 1 and
        all others to 0: the same formulas, evaluated on unit vectors of constants. Then
        ``diag(qd)`` (viscous) and ``diag(sign qd)`` (Coulomb; asymmetric: ``-diag(qd < 0)``
        for ``coulomb_neg``, ``diag(qd > 0)`` for ``coulomb_pos``).

        Parameters
        ----------
        q : (6,) float, rad
            Joint angles.
        qd : (6,) float, rad/s
            Joint rates.
        qdd : (6,) float, rad/s^2
            Joint accelerations.

        Returns
        -------
        Y : (6, 45) float ndarray
            ((6, 51) with asymmetric friction.)
        """
        q = check_vector("q", q, 6)
        qd = check_vector("qd", qd, 6)
        qdd = check_vector("qdd", qdd, 6)
        basis = tuple(np.eye(len(NAMES)))
        a, b, c, g = _matrices(_trig_one(q), basis, (len(NAMES),))
        y: FloatArray = (a @ qdd + b @ velocity_products(qd) + c @ (qd * qd) + g).T
        if self.unchecked.coulomb_neg is None:
            coulomb = [np.diag(np.sign(qd))]
        else:
            coulomb = [-np.diag((qd < 0.0).astype(float)), np.diag((qd > 0.0).astype(float))]
        return finite_result("regressor", np.hstack([y, np.diag(qd), *coulomb]))

    def regressor_columns(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, names: Sequence[str]
    ) -> FloatArray:
        """The columns of :meth:`regressor` for the parameters ``names``: (6, len(names)).

        A motor inertia's or a friction coefficient's column is written down (``qdd_i e_i``,
        ``qd_i e_i``, ``sign(qd_i) e_i``); a constant's is the model evaluated with that
        constant 1 and the others 0. Equal to ``regressor(...)[:, idx]`` (a test checks it),
        in a few microseconds per column instead of the whole regressor's 300.

        Parameters
        ----------
        q, qd, qdd : (6,) float
            Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).
        names : sequence of str
            Entries of ``parameter_names``.

        Returns
        -------
        (6, len(names)) float ndarray
            The columns, in the order of ``names``.
        """
        q, qd, qdd = check_state(6, q, qd, qdd)
        names = check_names("names", names)
        index = []
        for name in names:
            if name not in self.parameter_names:
                raise ValueError(f"names: {name!r} is not one of {self.parameter_names}")
            index.append(self.parameter_names.index(name))
        return finite_result(
            "regressor_columns", self.unchecked.regressor_columns(q, qd, qdd, index)
        )

    def with_parameters(self, theta: ArrayLike) -> ExplicitDynamics:
        """A new backend with other parameters; this one is unchanged.

        Parameters
        ----------
        theta : (45,) float
            In ``PARAMETER_NAMES`` order ((51,) in ``PARAMETER_NAMES_ASYMMETRIC`` order with
            asymmetric friction), as :meth:`parameters` returns it.

        Returns
        -------
        ExplicitDynamics
            The same kind (compiled or not, friction symmetric or not) with ``theta``.
        """
        th = check_vector("theta", theta, len(self.parameter_names))
        if self.unchecked.coulomb_neg is None:
            return ExplicitDynamics(th[:33], th[33:39], th[39:], compiled=self.compiled)
        return ExplicitDynamics(
            th[:33], th[33:39], th[45:], compiled=self.compiled, coulomb_neg=th[39:45]
        )


def _finite_matrices(
    name: str, a: FloatArray, b: FloatArray, c: FloatArray, g: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The model's matrices, each checked finite (:func:`~.interface.finite_result`)."""
    return (
        finite_result(f"{name} (A)", a),
        finite_result(f"{name} (B)", b),
        finite_result(f"{name} (C)", c),
        finite_result(f"{name} (g)", g),
    )


# --------------------------------------------------------------------------------------------
# The compiled path (optional extra ``fast``): the formula functions and plans above, compiled by
# numba in :mod:`.compiled`; nothing below holds a formula.
# --------------------------------------------------------------------------------------------
@functools.cache
def compiled_functions() -> Any:
    """The numba-compiled functions of this model (:func:`.compiled.build`), built once.

    Cached here: building means generating and hashing the sources (milliseconds), and every
    new model (an adaptive controller makes one per update) asks for the functions.

    Raises
    ------
    puma_pin.dynamics.compiled.CompiledPathUnavailable
        Without numba.
    """
    names = ("contract_mass", "contract_velocity", "contract_gravity")
    return _compiled.build(
        (_mass_entries, _velocity_entries, _gravity_entries),
        tuple(_contraction_source(p, n) for p, n in zip(_PLANS, names, strict=True)),
        A_MAP,
        G_MAP,
        PAIRS,
    )


def _use_compiled(compiled: bool | None) -> bool:
    if compiled is None:
        return _compiled.enabled()
    if not isinstance(compiled, (bool, np.bool_)):
        raise TypeError(f"compiled must be True, False or None, got {compiled!r}")
    if compiled and not _compiled.available():
        raise _compiled.CompiledPathUnavailable(
            "compiled=True needs numba: pip install 'puma_pin[fast]'"
        )
    return bool(compiled)


LANES_FROM = 2
"""From this many rows on, a compiled kernel's inverse dynamics, bias torques, mass matrix and
forward dynamics batches run in SIMD lanes (:mod:`.lanes`, the exact ones: the same numbers,
bit for bit), where they are enabled. Measured (one arm's constants, best of 9 interleaved
rounds, load 5; compiled rows / lanes): inverse 1.41 at 1 row, 2.2 at 2, 2.7 at 64; forward
1.06, 1.1, 3.8, 5.0 at 1000; mass 0.65 at 1 row, 1.2 from 2 to 64, 1.0-1.7 beyond; gravity
stays on the rows (0.9 at 256 to 10^4: libm's trigonometry is most of both)."""

LANE_VIEW: Callable[[Any, Any], Any] | None = None
"""``(kernel, its last view) -> its view in lanes, or None`` (lanes off): set by :mod:`.lanes`
as it is imported (the package imports it), since it builds on this module and cannot be
imported from here."""


class CompiledExplicitKernel(ExplicitKernel):
    """:class:`ExplicitKernel` on the compiled functions; ``table`` (1 or N, 33) the constants.

    Inverse dynamics, mass matrix and gravity equal the NumPy kernel's bit for bit; forward
    dynamics too (the same Cholesky solve, :func:`~.interface.cholesky_solve`). Batches of
    :data:`LANES_FROM` rows or more run in lanes (:meth:`_lanes_for`), with the same numbers.
    """

    def __init__(
        self,
        k: tuple[Any, ...],
        viscous: FloatArray,
        coulomb: FloatArray,
        arms: int | None,
        table: FloatArray,
        coulomb_neg: FloatArray | None = None,
    ) -> None:
        super().__init__(k, viscous, coulomb, arms, coulomb_neg)
        self._fn = compiled_functions()
        self._compiled_tables(table)

    def _compiled_tables(self, table: FloatArray) -> None:
        """The compiled functions' arrays: ``_v2`` (rows, 6), ``_c2`` (rows, 6) Coulomb levels,
        or (rows, 12) with asymmetric friction (the levels for ``qd > 0``, then ``qd < 0``)."""
        self._table = np.ascontiguousarray(table, dtype=np.float64)
        self._k1 = self._table[0]
        self._lane_view: Any = None  # made again on the next batch in lanes
        v, c, cn = self.viscous, self.coulomb_pos, self.coulomb_neg
        parts = (v, c) if cn is None else (v, c, cn)
        rows = max(np.atleast_2d(x).shape[0] for x in parts)
        v2, *c2 = (np.broadcast_to(x, (rows, 6)) for x in parts)
        self._v2 = np.ascontiguousarray(v2)
        self._c2 = np.ascontiguousarray(np.hstack(c2))

    def _load(self, table: FloatArray) -> None:
        super()._load(table)
        self._compiled_tables(table[:, :33])

    def _set_constants(self, idx: np.ndarray[Any, Any], values: FloatArray) -> None:
        super()._set_constants(idx, values)
        self._table[:, idx] = values  # in place: _k1 is its first row
        self._lane_view = None

    def _unit_torques(
        self, t: Any, j: int, q: FloatArray, qd: FloatArray, qdd: FloatArray
    ) -> FloatArray:
        """The compiled rows of the torque with constant ``j`` 1 and the others 0 (the same
        numbers as the NumPy contraction: inverse dynamics is bit-identical on both paths)."""
        unit = np.zeros((1, len(NAMES)))
        unit[0, j] = 1.0
        zero = np.zeros((1, 6))
        out: FloatArray = self._fn.inverse_rows(
            np.ascontiguousarray(q), np.ascontiguousarray(qd), np.ascontiguousarray(qdd),
            unit, zero, zero, False, True,
        )  # fmt: skip
        return out

    # -- one state -----------------------------------------------------------------------------
    def inverse_dynamics(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        self._single()
        out: FloatArray = self._fn.inverse_one(
            q, qd, qdd, self._k1, self._v2[0], self._c2[0], self.has_friction, True
        )
        return out

    def bias_torques(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        self._single()
        out: FloatArray = self._fn.inverse_one(
            q, qd, _ZERO6, self._k1, self._v2[0], self._c2[0], self.has_friction, False
        )
        return out

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        self._single()
        out: FloatArray = self._fn.mass_rows(q.reshape(1, 6), self._table)[0]
        return out

    def gravity(self, q: FloatArray) -> FloatArray:
        self._single()
        out: FloatArray = self._fn.gravity_rows(q.reshape(1, 6), self._table)[0]
        return out

    def forward_dynamics(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        self._single()
        out, ok = self._fn.forward_one(
            q, qd, tau, self._k1, self._v2[0], self._c2[0], self.has_friction
        )
        if not ok:
            raise SingularMassMatrix("mass matrix is not positive definite")
        qdd: FloatArray = out
        return qdd

    # -- batches ---------------------------------------------------------------------------------
    def _rows_of(self, *x: FloatArray) -> list[FloatArray]:
        self._batch_rows(x[0])
        return [np.ascontiguousarray(a) for a in x]

    def _batch_rows(self, q: FloatArray) -> None:
        if self.arms is not None and q.shape[0] != self.arms:
            raise ValueError(f"q must have {self.arms} rows, one per arm, got {q.shape[0]}")

    def _lanes_for(self, q: FloatArray) -> Any:
        """This kernel in lanes (:class:`~.lanes.LaneKernel`, exact, or fast with
        ``PUMA_PIN_LANES=fast``; made once per parameters) for a batch of ``q``'s rows, or
        ``None``: fewer than :data:`LANES_FROM` rows, or the lanes switched off."""
        if q.shape[0] < LANES_FROM or LANE_VIEW is None:
            return None
        view = self._lane_view = LANE_VIEW(self, self._lane_view)
        return view

    def inverse_dynamics_batch(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        if (view := self._lanes_for(q)) is not None:
            out: FloatArray = view.inverse_dynamics_batch(q, qd, qdd)
            return out
        q, qd, qdd = self._rows_of(q, qd, qdd)
        f = self._fn.inverse_rows
        out = f(q, qd, qdd, self._table, self._v2, self._c2, self.has_friction, True)
        return out

    def bias_torques_batch(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        if (view := self._lanes_for(q)) is not None:
            h: FloatArray = view.bias_torques_batch(q, qd)
            return h
        q, qd = self._rows_of(q, qd)
        zero = np.zeros_like(qd)
        f = self._fn.inverse_rows
        out: FloatArray = f(q, qd, zero, self._table, self._v2, self._c2, self.has_friction, False)
        return out

    def mass_matrix_batch(self, q: FloatArray) -> FloatArray:
        if (view := self._lanes_for(q)) is not None:
            a: FloatArray = view.mass_matrix_batch(q)
            return a
        (q,) = self._rows_of(q)
        out: FloatArray = self._fn.mass_rows(q, self._table)
        return out

    def gravity_batch(self, q: FloatArray) -> FloatArray:
        (q,) = self._rows_of(q)
        out: FloatArray = self._fn.gravity_rows(q, self._table)
        return out

    def forward_dynamics_batch(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        if (view := self._lanes_for(q)) is not None:
            x: FloatArray = view.forward_dynamics_batch(q, qd, tau)
            return x
        q, qd, tau = self._rows_of(q, qd, tau)
        out, bad = self._fn.forward_rows(
            q, qd, tau, self._table, self._v2, self._c2, self.has_friction
        )
        if bad >= 0:
            raise SingularMassMatrix(
                f"a mass matrix of the batch is not positive definite (row {bad})"
            )
        qdd: FloatArray = out
        return qdd
