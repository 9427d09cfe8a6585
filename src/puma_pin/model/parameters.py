"""Kinematic and inertial parameters of the PUMA 560: the one source of truth.

Every number the library uses for the arm lives here, in frozen dataclasses. The URDF
(:mod:`puma_pin.model.urdf`), the Pinocchio model, the explicit model's constants and the hand-
written recursions are all built from an :class:`ArmParameters` object; nothing else holds a copy.

Joints are indexed 0..5 in code; the thesis and AKB86 number them 1..6 (``links[0]`` is AKB86's
link 1).

Field table of :class:`Link` (all SI, in link ``i``'s own modified-DH frame):

============== ===================== =====================================================
field          unit                  meaning
============== ===================== =====================================================
alpha          rad                   twist alpha_{i-1} of Craig's modified DH
a              m                     length a_{i-1}
d              m                     offset d_i
theta          rad                   joint-angle offset theta_i (angle = q_i + theta)
mass           kg                    link mass
com            m                     centre of mass (x, y, z) in frame i
inertia        kg m^2                (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the centre of mass
motor_inertia  kg m^2                reflected motor and drive inertia (Pinocchio armature)
viscous        N m s / rad           viscous friction alpha_i (thesis eq. 4.26), at the joint
coulomb        N m                   Coulomb friction beta_i (thesis eq. 4.26), at the joint:
                                     one level (symmetric), or a pair (negative, positive) of
                                     levels, both >= 0, for ``qd < 0`` and ``qd > 0``
rotor_inertia  kg m^2                motor rotor inertia Jm at the motor (0: not given)
gear_ratio     1                     gear ratio G, motor over joint speed, signed (0: not
                                     given); ``motor_inertia = Jm G^2`` where both are given
q_min, q_max   rad                   joint limits
waiver         text                  non-empty: why a failed triangle inequality is accepted
============== ===================== =====================================================

References
----------
.. [AKB86] B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial
   parameters of the PUMA 560 arm", Proc. IEEE ICRA 1986, pp. 510-518.
.. [Corke] P. Corke, Robotics Toolbox, ``mdl_puma560akb.m`` (modified-DH AKB86 transcription).
.. [WC91] L.-C. T. Wang, C. C. Chen, "A combined optimization method for solving the inverse
   kinematics problem", IEEE Trans. Robotics and Automation 7(4), 1991 (joint limits, via
   Corke's ``Puma560.py``).
.. [thesis] The master's thesis whose simulation study the project reproduces (adaptive
   computed-torque control of the PUMA 560; its CONST routine, payload m6ld and friction eq.
   4.26). Its author, title and year are not in the project's OCR copy; see the README.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import check_batch, check_real, check_vector
from .._table import format_table, num

__all__ = [
    "AKB86",
    "AKB86_PHYSICAL",
    "CONSENSUS",
    "CONSENSUS_FRAMES",
    "FULL_LOAD",
    "HALF_LOAD",
    "MAX_PAYLOAD",
    "PARAMETER_SETS",
    "PHYSICAL_LINK1_MASS",
    "POSES",
    "TOOLBOX_PUMA560",
    "ArmParameters",
    "Link",
    "ToolboxLink",
    "parallel_axis",
]

FloatArray = NDArray[np.float64]

_TOL = 1e-12

_INERTIA_INDEX = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
"""Matrix entries of ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)``."""

MAX_PAYLOAD = 1.0e6
"""Largest load mass, kg, that :meth:`ArmParameters.with_payload` accepts.

A thousand tonnes: 4e5 times the PUMA 560's rated 2.3 kg, far beyond any arm, so no study of an
overloaded arm is cut short. Bounded so that what is derived from the load stays finite and
meaningful in floats: the link's inertia (``m r^2``), the explicit model's constants, torques of
order ``m g r`` (1e7 N m) and their products with velocities of a few rad/s, all far inside the
float range (a payload of 1e308 kg overflows the inertia, one of 1e200 the torques). Validation
still passes there on its relative tolerance (:mod:`puma_pin.dynamics.validate`)."""

PHYSICAL_LINK1_MASS = 1.0
"""Mass, kg, that :meth:`ArmParameters.physical` gives AKB86's unmeasured link 1: any value > 0
gives the same torques (the centre of mass is on joint 1's vertical axis)."""


def _as_tuple(name: str, value: ArrayLike, length: int) -> tuple[float, ...]:
    """``value`` as a tuple of ``length`` finite floats (no text, complex or booleans)."""
    return tuple(check_vector(name, value, length).tolist())


def _coulomb_level(name: str, value: Any) -> float | tuple[float, float]:
    """A Coulomb level >= 0, or a (negative, positive) pair of them (a tuple, list or array)."""
    if isinstance(value, (tuple, list, np.ndarray)):
        pair = check_vector(name, value, 2)
        if np.any(pair < 0.0):
            raise ValueError(
                f"{name} must be levels >= 0 (negative, positive), got {pair.tolist()}"
            )
        return (float(pair[0]), float(pair[1]))
    level = check_real(name, value)
    if level < 0.0:
        raise ValueError(f"{name} must be >= 0, got {level}")
    return level


def _nearest_rigid_inertia(
    inertia: FloatArray,
) -> tuple[float, float, float, float, float, float] | None:
    """The valid inertia nearest ``inertia`` (Frobenius), or None if it is valid already.

    Principal moments ``l1 <= l2 <= l3`` with ``l1 + l2 < l3`` move by ``d = (l3 - l1 - l2) / 3``
    to ``(l1 + d, l2 + d, l3 - d)``: the orthogonal projection onto ``l1 + l2 = l3`` with the
    axes kept (the nearest point of a set defined by eigenvalues shares the eigenvectors). Values
    are rounded to 1e-12 kg m^2 and the largest nudged so that the inequality holds in floats.
    """
    off = np.array([inertia[0, 1], inertia[0, 2], inertia[1, 2]])
    if np.all(off == 0.0):  # principal axes are the link axes: no eigen-solver round-off
        order = np.argsort(np.diag(inertia), kind="stable")
        eig, vec = np.diag(inertia)[order], np.eye(3)[:, order]
    else:
        eig, vec = np.linalg.eigh(inertia)
    d = (eig[2] - eig[0] - eig[1]) / 3.0
    if d <= 0.0:
        return None
    eig = np.round(eig + np.array([d, d, -d]), 12)
    eig[2] = min(eig[2], eig[0] + eig[1])
    new = vec @ np.diag(eig) @ vec.T
    new = np.where(np.abs(new) < 1e-15, 0.0, new)
    ixx, iyy, izz, ixy, ixz, iyz = (float(new[j, k]) for j, k in _INERTIA_INDEX)
    return ixx, iyy, izz, ixy, ixz, iyz


def inertia_matrix(inertia: Sequence[float]) -> FloatArray:
    """3x3 symmetric matrix from ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)``.

    >>> float(inertia_matrix((1.0, 2.0, 3.0, 0.0, 0.0, 0.5))[1, 2])
    0.5
    """
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=np.float64)


def parallel_axis(mass: float, r: FloatArray) -> FloatArray:
    """Inertia of a point mass ``mass`` at offset ``r`` (3,) m about the origin (Steiner).

    ``mass * (|r|^2 E - r r^T)``, the term the parallel-axis theorem adds.

    >>> float(parallel_axis(2.0, np.array([0.0, 0.0, 1.0]))[0, 0])
    2.0
    """
    m = check_real("mass", mass, low=0.0)
    r = check_vector("r", r, 3)
    return m * (float(r @ r) * np.eye(3) - np.outer(r, r))


@dataclass(frozen=True)
class Link:
    """One link and its joint; see the module's field table for units and frames."""

    alpha: float
    a: float
    d: float
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]
    motor_inertia: float = 0.0
    viscous: float = 0.0
    coulomb: float | tuple[float, float] = 0.0
    theta: float = 0.0
    q_min: float = -math.pi
    q_max: float = math.pi
    waiver: str = ""
    rotor_inertia: float = 0.0
    gear_ratio: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "alpha",
            "a",
            "d",
            "theta",
            "mass",
            "motor_inertia",
            "viscous",
            "q_min",
            "q_max",
            "rotor_inertia",
            "gear_ratio",
        ):
            object.__setattr__(self, name, check_real(f"Link.{name}", getattr(self, name)))
        object.__setattr__(self, "coulomb", _coulomb_level("Link.coulomb", self.coulomb))
        if not isinstance(self.waiver, str):
            raise TypeError(f"Link.waiver must be a string, got {self.waiver!r}")
        object.__setattr__(self, "com", _as_tuple("Link.com", self.com, 3))
        object.__setattr__(self, "inertia", _as_tuple("Link.inertia", self.inertia, 6))
        if self.mass < 0.0:
            raise ValueError(f"Link.mass must be >= 0 kg, got {self.mass}")
        for name in ("motor_inertia", "viscous", "rotor_inertia"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"Link.{name} must be >= 0, got {getattr(self, name)}")
        if not self.q_min < self.q_max:
            raise ValueError(f"Link.q_min must be < Link.q_max, got {self.q_min} >= {self.q_max}")
        eig = np.linalg.eigvalsh(self.inertia_matrix)
        scale = max(1.0, float(np.max(np.abs(eig))))
        if eig[0] < -_TOL * scale:
            raise ValueError(
                f"Link.inertia must be positive semi-definite, eigenvalues {eig.tolist()}"
            )
        violation = eig[0] + eig[1] - eig[2]
        if violation < -_TOL * scale and not self.waiver:
            raise ValueError(
                "Link.inertia violates the triangle inequality (I1 + I2 >= I3 for principal "
                f"moments {eig.tolist()}); no rigid body has it. Set Link.waiver to a reason "
                "if the measured data really are so."
            )

    @property
    def inertia_matrix(self) -> FloatArray:
        """(3, 3) inertia about the centre of mass, kg m^2, in the link frame."""
        return inertia_matrix(self.inertia)

    @property
    def com_array(self) -> FloatArray:
        """(3,) centre of mass, m, in the link frame."""
        return np.array(self.com, dtype=np.float64)

    @property
    def asymmetric(self) -> bool:
        """True when the Coulomb friction is a (negative, positive) pair."""
        return isinstance(self.coulomb, tuple)

    @property
    def coulomb_neg(self) -> float:
        """Coulomb level, N m, for ``qd < 0`` (the torque is ``-coulomb_neg``)."""
        return self.coulomb[0] if isinstance(self.coulomb, tuple) else self.coulomb

    @property
    def coulomb_pos(self) -> float:
        """Coulomb level, N m, for ``qd > 0``."""
        return self.coulomb[1] if isinstance(self.coulomb, tuple) else self.coulomb


@dataclass(frozen=True)
class ArmParameters:
    """A serial arm of revolute joints in Craig's modified DH convention.

    ``T(i-1 -> i) = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i + theta_i) Tz(d_i)``, gravity ``gravity``
    m/s^2 along ``-z0``. Derived sets (payload, friction) are new objects; this one never
    changes.

    >>> AKB86.n
    6
    >>> round(AKB86.with_payload(2.3).links[5].mass, 2)
    2.39
    """

    name: str
    links: tuple[Link, ...]
    gravity: float = 9.81
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not isinstance(self.source, str):
            raise TypeError("ArmParameters.name and ArmParameters.source must be strings")
        if not isinstance(self.links, tuple) or not all(isinstance(k, Link) for k in self.links):
            raise TypeError("ArmParameters.links must be a tuple of Link objects")
        if len(self.links) == 0:
            raise ValueError("ArmParameters.links must hold at least one link")
        object.__setattr__(
            self, "gravity", check_real("ArmParameters.gravity", self.gravity, low=0.0)
        )

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    def _column(self, name: str) -> FloatArray:
        return np.array([getattr(k, name) for k in self.links], dtype=np.float64)

    @property
    def motor_inertias(self) -> FloatArray:
        """(n,) reflected motor inertias Im, kg m^2."""
        return self._column("motor_inertia")

    @property
    def viscous(self) -> FloatArray:
        """(n,) viscous friction coefficients, N m s/rad."""
        return self._column("viscous")

    @property
    def coulomb(self) -> FloatArray:
        """(n,) Coulomb friction levels, N m, of a set with symmetric friction.

        Raises
        ------
        ValueError
            If the set has asymmetric Coulomb friction (:attr:`asymmetric_friction`): then
            :attr:`coulomb_neg` and :attr:`coulomb_pos` are its levels.
        """
        if self.asymmetric_friction:
            raise ValueError(
                f"{self.name} has asymmetric Coulomb friction (negative, positive); use "
                "coulomb_neg and coulomb_pos"
            )
        return self._column("coulomb")

    @property
    def asymmetric_friction(self) -> bool:
        """True when any joint's Coulomb friction is a (negative, positive) pair."""
        return any(k.asymmetric for k in self.links)

    @property
    def coulomb_neg(self) -> FloatArray:
        """(n,) Coulomb levels for ``qd < 0``, N m (the symmetric levels if symmetric)."""
        return self._column("coulomb_neg")

    @property
    def coulomb_pos(self) -> FloatArray:
        """(n,) Coulomb levels for ``qd > 0``, N m (the symmetric levels if symmetric)."""
        return self._column("coulomb_pos")

    @property
    def masses(self) -> FloatArray:
        """(n,) link masses, kg."""
        return self._column("mass")

    @property
    def has_friction(self) -> bool:
        """True when any viscous or Coulomb coefficient is non-zero."""
        return bool(np.any(self.viscous) or np.any(self.coulomb_neg) or np.any(self.coulomb_pos))

    @property
    def q_limits(self) -> FloatArray:
        """(n, 2) joint limits (min, max), rad."""
        return np.array([[k.q_min, k.q_max] for k in self.links], dtype=np.float64)

    def with_links(self, links: Sequence[Link], suffix: str) -> ArmParameters:
        """A copy with other links and a name telling how it was derived.

        Parameters
        ----------
        links : sequence of Link
            The new links, base to tool.
        suffix : str
            Appended to the name (``"AKB86 + 2.3 kg load"``).

        Returns
        -------
        ArmParameters
            This set with ``links`` and the longer name; gravity unchanged.
        """
        if not isinstance(suffix, str):
            raise TypeError(f"suffix must be a string, got {suffix!r}")
        if isinstance(links, (str, bytes)) or not hasattr(links, "__iter__"):
            raise TypeError(f"links must be a sequence of Link objects, got {links!r}")
        return replace(self, links=tuple(links), name=f"{self.name} {suffix}")

    def with_payload(
        self,
        mass: float,
        com: Sequence[float] | None = None,
        inertia: Sequence[float] | None = None,
    ) -> ArmParameters:
        """The arm holding a load rigidly attached to the last link (thesis CONST ``m6ld``).

        Parameters
        ----------
        mass : float, kg
            Load mass, ``0 <= mass <=`` ``MAX_PAYLOAD`` (1e6 kg).
        com : (3,) float, m, optional
            Load centre of mass in the last link's frame. Default: the last link's own centre of
            mass, the thesis's model (AKB86: "an increase in mass of the sixth link").
        inertia : (6,) float, kg m^2, optional
            Load inertia ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` about its own centre of mass. Default:
            zero (a point mass).

        Returns
        -------
        ArmParameters
            The last link replaced by the rigid union of link and load (combined mass, centre of
            mass and inertia about the new centre of mass, by the parallel-axis theorem).

        Raises
        ------
        TypeError, ValueError
            Naming ``mass`` (not a real number in ``[0, MAX_PAYLOAD]``), ``com`` or ``inertia``
            (not 3 or 6 finite reals, not a rigid body's inertia, or so large that the combined
            inertia is not finite).
        """
        mass = check_real("mass", mass, low=0.0)
        if mass > MAX_PAYLOAD:
            raise ValueError(
                f"mass must be <= MAX_PAYLOAD = {MAX_PAYLOAD:g} kg (a finite, physical load), "
                f"got {mass:g} kg"
            )
        last = self.links[-1]
        c_link = last.com_array
        c_load = c_link if com is None else np.array(_as_tuple("com", com, 3))
        i_load = np.zeros((3, 3))
        if inertia is not None:
            i_load = inertia_matrix(_as_tuple("inertia", inertia, 6))
            eig = np.linalg.eigvalsh(i_load)
            scale = max(1.0, float(np.max(np.abs(eig))))
            if eig[0] < -_TOL * scale or eig[0] + eig[1] - eig[2] < -_TOL * scale:
                raise ValueError(
                    "inertia must be a rigid body's: positive semi-definite, principal moments "
                    f"with I1 + I2 >= I3; got principal moments {eig.tolist()}"
                )
        total = last.mass + mass
        c = c_link if total == 0.0 else (last.mass * c_link + mass * c_load) / total
        i_total = (
            last.inertia_matrix
            + parallel_axis(last.mass, c_link - c)
            + i_load
            + parallel_axis(mass, c_load - c)
        )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(i_total))):
            raise ValueError(
                "com and inertia of the load must be such that the combined inertia is finite; "
                f"got com {c_load.tolist()} m, inertia {np.diag(i_load).tolist()} kg m^2"
            )
        new_last = replace(
            last,
            mass=total,
            com=(float(c[0]), float(c[1]), float(c[2])),
            inertia=(
                float(i_total[0, 0]),
                float(i_total[1, 1]),
                float(i_total[2, 2]),
                float(i_total[0, 1]),
                float(i_total[0, 2]),
                float(i_total[1, 2]),
            ),
        )
        return self.with_links((*self.links[:-1], new_last), f"+ {mass:g} kg load")

    def with_friction(self, viscous: ArrayLike, coulomb: ArrayLike) -> ArmParameters:
        """The arm with joint friction ``tau_f = viscous * qd + coulomb * sign(qd)`` (eq. 4.26).

        Parameters
        ----------
        viscous : (n,) float, N m s/rad
        coulomb : (n,) or (n, 2) float, N m
            Symmetric levels, or per joint the levels (negative, positive) for ``qd < 0`` and
            ``qd > 0``: ``tau_f = viscous qd + coulomb_pos`` when ``qd > 0``, ``viscous qd -
            coulomb_neg`` when ``qd < 0``. All >= 0.

        Returns
        -------
        ArmParameters
            This set with every joint's friction replaced, named ``"... + friction"``.
        """
        v = _as_tuple("viscous", viscous, self.n)
        c: Sequence[Any]
        try:
            pairs = np.ndim(coulomb) == 2
        except ValueError:  # ragged: refused by name below
            pairs = False
        if pairs:
            c = [tuple(row) for row in check_batch("coulomb", coulomb, 2, self.n).tolist()]
        else:
            c = _as_tuple("coulomb", coulomb, self.n)
        links = [
            replace(k, viscous=vi, coulomb=ci) for k, vi, ci in zip(self.links, v, c, strict=True)
        ]
        return self.with_links(links, "+ friction")

    def with_thesis_friction(self, fraction: float = 0.1) -> ArmParameters:
        """Friction of the thesis study: ``alpha_i = beta_i = fraction * Im_i`` (thesis ch. 6).

        Parameters
        ----------
        fraction : float, 1/s
            Viscous and Coulomb coefficients per unit motor inertia, >= 0.

        Returns
        -------
        ArmParameters
            This set with symmetric friction from the motor inertias.

        Examples
        --------
        >>> round(float(AKB86.with_thesis_friction().viscous[1]), 6)
        0.471
        """
        f = check_real("fraction", fraction, low=0.0)
        im = self.motor_inertias
        if not np.all(np.isfinite(f * im)):
            raise ValueError(f"fraction {f:g} times the motor inertias is not finite")
        return self.with_friction(f * im, f * im)

    def without_friction(self) -> ArmParameters:
        """The same arm with all friction coefficients zero.

        Returns
        -------
        ArmParameters
            A copy under the same name, ``viscous`` and ``coulomb`` all 0.
        """
        zeros = np.zeros(self.n)
        return replace(self.with_friction(zeros, zeros), name=self.name)

    def physical(self, first_link_mass: float = PHYSICAL_LINK1_MASS) -> ArmParameters:
        """The nearest set that every rigid-body engine accepts (MuJoCo, Drake).

        Two changes, and only where needed:

        * a link whose inertia breaks the triangle inequality (it carries a ``waiver``; AKB86's
          link 3) gets the nearest valid inertia in the Frobenius norm: same principal axes,
          principal moments ``l1 <= l2 <= l3`` moved by ``d = (l3 - l1 - l2) / 3`` to
          ``(l1 + d, l2 + d, l3 - d)``, so that ``l1 + l2 = l3`` (a flat body); the waiver goes;
          A massless first link's is mended by raising ``Ixx`` and ``Iyy`` to at least
          ``Izz / 2`` instead, since only ``Izz`` enters its torques;
        * a massless first link (AKB86 did not measure m1) gets ``first_link_mass`` kg. That
          changes no torque only when its centre of mass is on joint 1's axis and that axis is
          vertical (gravity along it), which is checked: the mass then has no lever arm about
          any joint and gravity pulls along joint 1's axis.

        A massless link further out would change torques, so it raises ``ValueError``.

        Parameters
        ----------
        first_link_mass : float, kg
            Mass given to a massless first link, > 0.

        Returns
        -------
        ArmParameters
            The mended set, named ``"... physical"``; the same set when nothing needs mending.

        Examples
        --------
        >>> p = AKB86.physical()
        >>> p.links[2].inertia[:3], p.links[0].mass
        ((0.0685, 0.015, 0.0835), 1.0)
        """
        m1 = check_real("first_link_mass", first_link_mass, low=0.0, strict=True)
        links = list(self.links)
        for i, link in enumerate(links):
            inertia = _nearest_rigid_inertia(link.inertia_matrix)
            ixx, iyy, izz, *off = link.inertia
            if inertia is not None and i == 0 and link.mass == 0.0 and not any(off):
                # only Izz1 enters the torques of a massless link 1 on a vertical axis (checked
                # below): keep it, raise Ixx1 and Iyy1 to a valid body instead (the consensus
                # set's I1 = (0, 0, 0.35) becomes AKB86's flat disc)
                inertia = (max(ixx, izz / 2), max(iyy, izz / 2), izz, 0.0, 0.0, 0.0)
            if inertia is not None:
                links[i] = replace(link, inertia=inertia, waiver="")
            if link.mass == 0.0:
                if i != 0:
                    raise ValueError(
                        f"link {i + 1} is massless; a mass there would change the torques"
                    )
                if link.com[:2] != (0.0, 0.0) or link.alpha != 0.0:
                    raise ValueError(
                        "link 1 is massless but a mass there would change the torques: its "
                        "centre of mass must be on a vertical joint-1 axis (com x = y = 0, "
                        "alpha = 0)"
                    )
                links[i] = replace(links[i], mass=m1)
        return self.with_links(links, "physical")

    def __repr__(self) -> str:
        """A named set's constant (``AKB86``: so ``help()`` shows ``params=AKB86``, not three
        thousand characters); any other set field by field, as the dataclass would."""
        for name, named in _NAMED.items():
            if self == named:
                return name
        items = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in fields(self))
        return f"{type(self).__name__}({items})"

    def __str__(self) -> str:
        """The parameter table with units (links numbered 1..n as in AKB86)."""
        k_head = ["link", "alpha\n[deg]", "a\n[m]", "d\n[m]", "theta\n[deg]"]
        k_head += ["q_min\n[deg]", "q_max\n[deg]", "Im\n[kg m^2]"]
        k_head += [
            "viscous\n[N m s/rad]",
            "Coulomb (-, +)\n[N m]" if self.asymmetric_friction else "Coulomb\n[N m]",
        ]
        k_rows = [
            [
                str(i),
                *(num(math.degrees(x)) for x in (k.alpha,)),
                num(k.a),
                num(k.d),
                *(num(math.degrees(x)) for x in (k.theta, k.q_min, k.q_max)),
                num(k.motor_inertia),
                num(k.viscous),
                f"{num(k.coulomb_neg)}, {num(k.coulomb_pos)}"
                if k.asymmetric
                else num(k.coulomb_pos),
            ]
            for i, k in enumerate(self.links, start=1)
        ]
        i_head = ["link", "mass\n[kg]", "com x\n[m]", "com y\n[m]", "com z\n[m]"]
        i_head += [f"{c}\n[kg m^2]" for c in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")]
        i_rows = [
            [str(i), num(k.mass), *(num(c) for c in k.com), *(num(c) for c in k.inertia)]
            for i, k in enumerate(self.links, start=1)
        ]
        notes = [
            textwrap.fill(
                f"link {i}: {k.waiver}", 98, initial_indent="  ", subsequent_indent="    "
            )
            for i, k in enumerate(self.links, start=1)
            if k.waiver
        ]
        return "\n".join(
            [
                f"{self.name}: {self.n} revolute joints, gravity {num(self.gravity)} m/s^2 "
                "along -z0",
                "",
                "Kinematics (Craig's modified DH, T = Rx(alpha) Tx(a) Rz(q + theta) Tz(d)), "
                "limits, drives:",
                format_table(k_head, k_rows),
                "",
                "Inertia (centre of mass and inertia about it, in the link frame):",
                format_table(i_head, i_rows),
                "(links numbered 1..n as in AKB86; in code, links[0] is link 1)",
                *(["Waivers:", *notes] if notes else []),
            ]
        )


_DEG = math.pi / 180.0

_AKB86_LINK3_WAIVER = (
    "Izz3 = 0.086 kg m^2 (Corke's consensus file and the CS327A URDF) is the only value that "
    "reproduces AKB86's I6 = 0.333; with the bifilar-measured Ixx3 = 0.066 and Iyy3 = 0.0125 it "
    "exceeds Ixx3 + Iyy3 by 0.0075 kg m^2. Each moment was measured separately; the set is kept "
    "as published (Corke's 0.066 repeats Ixx3 and gives I6 = 0.314)."
)

_NAMED: dict[str, ArmParameters] = {}
"""The named sets by their constant's name (``repr`` shows the name)."""

AKB86 = ArmParameters(
    name="PUMA 560 (AKB86)",
    source=(
        "Armstrong, Khatib & Burdick, ICRA 1986: kinematics, masses, centres of mass, inertias "
        "about the centre of mass and reflected motor inertias, as transcribed in Corke's "
        "mdl_puma560akb.m, with Izz3 = 0.086 (see Link 3's waiver). m1 was not measured and is "
        "0 (it does not enter the dynamics: link 1 turns about its own vertical axis through its "
        "centre of mass); Ixx1 = Iyy1 = Izz1/2, values that do not enter the dynamics either "
        "and make link 1's inertia a physically valid flat disc. Joint limits from Wang & Chen "
        "1991 via Corke, with the signs of q2 and q3 turned to the AKB86 frames."
    ),
    links=(
        Link(
            alpha=0.0,
            a=0.0,
            d=0.0,
            mass=0.0,
            com=(0.0, 0.0, 0.0),
            inertia=(0.175, 0.175, 0.35, 0.0, 0.0, 0.0),
            motor_inertia=1.14,
            q_min=-160 * _DEG,
            q_max=160 * _DEG,
        ),
        Link(
            alpha=-math.pi / 2,
            a=0.0,
            d=0.2435,
            mass=17.4,
            com=(0.068, 0.006, -0.016),
            inertia=(0.130, 0.524, 0.539, 0.0, 0.0, 0.0),
            motor_inertia=4.71,
            q_min=-225 * _DEG,
            q_max=45 * _DEG,
        ),
        Link(
            alpha=0.0,
            a=0.4318,
            d=-0.0934,
            mass=4.8,
            com=(0.0, -0.070, 0.014),
            inertia=(0.066, 0.0125, 0.086, 0.0, 0.0, 0.0),
            motor_inertia=0.827,
            q_min=-45 * _DEG,
            q_max=225 * _DEG,
            waiver=_AKB86_LINK3_WAIVER,
        ),
        Link(
            alpha=math.pi / 2,
            a=-0.0203,
            d=0.4331,
            mass=0.82,
            com=(0.0, 0.0, -0.019),
            inertia=(1.8e-3, 1.8e-3, 1.3e-3, 0.0, 0.0, 0.0),
            motor_inertia=0.200,
            q_min=-110 * _DEG,
            q_max=170 * _DEG,
        ),
        Link(
            alpha=-math.pi / 2,
            a=0.0,
            d=0.0,
            mass=0.34,
            com=(0.0, 0.0, 0.0),
            inertia=(0.3e-3, 0.3e-3, 0.4e-3, 0.0, 0.0, 0.0),
            motor_inertia=0.179,
            q_min=-100 * _DEG,
            q_max=100 * _DEG,
        ),
        Link(
            alpha=math.pi / 2,
            a=0.0,
            d=0.0,
            mass=0.09,
            com=(0.0, 0.0, 0.032),
            inertia=(0.15e-3, 0.15e-3, 0.04e-3, 0.0, 0.0, 0.0),
            motor_inertia=0.193,
            q_min=-266 * _DEG,
            q_max=266 * _DEG,
        ),
    ),
)
"""The AKB86 PUMA 560 (Armstrong, Khatib & Burdick 1986); provenance in ``AKB86.source``."""

AKB86_PHYSICAL = AKB86.physical()
"""AKB86 made acceptable to every rigid-body engine (:meth:`~puma_pin.ArmParameters.physical`):
link 3's inertia (0.066, 0.0125, 0.086) becomes (0.0685, 0.015, 0.0835) kg m^2, link 1 gets 1 kg
on its axis. Used by the MJCF export and ``models/puma560_physical.urdf``; AKB86 stays the
default."""
_NAMED.update(AKB86=AKB86, AKB86_PHYSICAL=AKB86_PHYSICAL)


# --------------------------------------------------------------------------------------------
# The consensus set (Corke & Armstrong-Helouvry 1994), as the Robotics Toolbox carries it
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ToolboxLink:
    """One link of the Robotics Toolbox's ``Puma560`` (standard DH), transcribed as given.

    All SI, in the toolbox's standard-DH link frame ``i`` (at the far end of link ``i``, on
    joint ``i + 1``'s axis): ``A_i = Rz(q) Tz(d) Tx(a) Rx(alpha)``. ``inertia`` is its ``I``,
    (Ixx, Iyy, Izz) about the centre of mass (its off-diagonal entries are all zero); ``jm``,
    ``b`` and ``tc`` are measured at the motor, ``tc = (Tc+, Tc-)`` in the toolbox's ``Link``
    order (its ``Puma560.py`` comment says "[-,+]"; the README explains why that label is wrong).
    """

    d: float
    a: float
    alpha: float
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]
    jm: float
    g: float
    b: float
    tc: tuple[float, float]


TOOLBOX_PUMA560 = (
    ToolboxLink(26.45 * 0.0254, 0.0, math.pi / 2, 0.0, (0.0, 0.0, 0.0), (0.0, 0.35, 0.0),
                200e-6, -62.6111, 1.48e-3, (0.395, -0.435)),
    ToolboxLink(0.0, 0.4318, 0.0, 17.4, (-0.3638, 0.006, 0.2275), (0.13, 0.524, 0.539),
                200e-6, 107.815, 0.817e-3, (0.126, -0.071)),
    ToolboxLink(0.15005, 0.0203, -math.pi / 2, 4.8, (-0.0203, -0.0141, 0.070),
                (0.066, 0.086, 0.0125), 200e-6, -53.7063, 1.38e-3, (0.132, -0.105)),
    ToolboxLink(0.4318, 0.0, math.pi / 2, 0.82, (0.0, 0.019, 0.0), (1.8e-3, 1.3e-3, 1.8e-3),
                33e-6, 76.0364, 71.2e-6, (11.2e-3, -16.9e-3)),
    ToolboxLink(0.0, 0.0, -math.pi / 2, 0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.4e-3, 0.3e-3),
                33e-6, 71.923, 82.6e-6, (9.26e-3, -14.5e-3)),
    ToolboxLink(0.0, 0.0, 0.0, 0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3),
                33e-6, 76.686, 36.7e-6, (3.96e-3, -10.5e-3)),
)  # fmt: skip
"""The toolbox's ``roboticstoolbox/models/DH/Puma560.py`` (robotics-toolbox-python 1.5.0, the
same numbers as its MATLAB ``mdl_puma560.m``), value for value: d1 is its 26.45 inch pedestal
(mounting surface to shoulder axis); every other value is Corke & Armstrong-Helouvry's consensus
(ICRA 1994) as the toolbox gives it: masses, centres of mass and inertias AKB86's moved to its
frames (with its 8/95 centre-of-mass corrections for links 2 and 3), motor inertias ``Jm``,
gear ratios ``G``, viscous ``B`` and Coulomb ``Tc`` friction at the motor. A test compares every
value with the installed toolbox's."""

_R_X = ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0))
_R_Y = ((-1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, -1.0, 0.0))
_CONSENSUS_D2 = 0.2435
"""d2 of the consensus set in this library's frames: AKB86's, so that frame 2 sits where AKB86's
does; d3 takes the rest of the toolbox's 0.15005 m shoulder offset."""

CONSENSUS_FRAMES: tuple[tuple[tuple[tuple[float, ...], ...], tuple[float, float, float]], ...] = (
    (_R_X, (0.0, 0.0, 0.0)),
    (((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), (0.4318, 0.0, -_CONSENSUS_D2)),
    (_R_Y, (-0.0203, 0.0, 0.0)),
    (_R_X, (0.0, 0.0, 0.0)),
    (_R_Y, (0.0, 0.0, 0.0)),
    (((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)), (0.0, 0.0, 0.0)),
)
"""The toolbox's standard-DH frame ``i`` in this library's modified-DH frame ``i``: ``(R, p)``,
its axes as the columns of ``R`` and its origin ``p`` (m). Both frames are fixed to link ``i``,
so the transform is constant (a test recovers it from the two chains at random angles, through
the joint mapping ``q = q_toolbox + (pi, pi, pi, 0, 0, 0)``):

* frame 1: the toolbox's ``y1`` is our ``z1`` (joint 1's axis), its ``x1`` our ``-x1``;
* frame 2: same axes; the toolbox's origin is at the elbow, ``a2 = 0.4318`` along ``x2``, and on
  the plane of joint 1's axis, ``d2 = 0.2435`` below our origin along the shoulder axis ``z2``;
* frames 3 and 5: ``(x, y, z)_toolbox = (-x, -z, -y)``; frame 3's origin ``a3 = 0.0203`` m along
  ``-x3`` (the toolbox's frame 3 sits on the forearm axis, ours on the elbow axis);
* frame 4: ``(x, y, z)_toolbox = (-x, z, y)`` (the "Y and Z swapped" of the toolbox's notes);
* frame 6: turned half a turn about ``z6``.

A centre of mass ``r`` and an inertia ``I`` in the toolbox's frame are ``p + R r`` and
``R I R^T`` in ours."""


def _from_toolbox(i: int, t: ToolboxLink, **link: Any) -> Link:
    """Link ``i`` (0-based) of the consensus set: the toolbox's values in this library's frame,
    the drive reflected to the joint (``Jm G^2``, ``B G^2``, ``|G| Tc``)."""
    rot, origin = (np.array(x) for x in CONSENSUS_FRAMES[i])
    com = origin + rot @ np.array(t.com)
    inertia = rot @ np.diag(t.inertia) @ rot.T
    g = abs(t.g)
    return Link(
        mass=t.mass,
        com=(float(com[0]), float(com[1]), float(com[2])),
        inertia=(float(inertia[0, 0]), float(inertia[1, 1]), float(inertia[2, 2]), 0.0, 0.0, 0.0),
        rotor_inertia=t.jm,
        gear_ratio=t.g,
        motor_inertia=t.jm * t.g**2,
        viscous=t.b * t.g**2,
        coulomb=(-g * t.tc[1], g * t.tc[0]),
        **link,
    )


_CONSENSUS_LINK1 = (
    "The toolbox's I1 = (0, 0.35, 0) gives only the moment about joint 1's axis (0.35 kg m^2, "
    "AKB86's Izz1); the two others are zero, which no rigid body has. They do not enter the "
    "dynamics (link 1 turns about that axis only and m1 = 0), so they are kept as given."
)
_CONSENSUS_LINK3 = (
    "The toolbox's I3 = (0.066, 0.086, 0.0125) is AKB86's link 3 with Izz3 = 0.086 (about the "
    "elbow axis); it exceeds Ixx3 + Iyy3 by 0.0075 kg m^2, as AKB86's does (see AKB86's waiver); "
    "kept as published."
)

CONSENSUS = ArmParameters(
    name="PUMA 560 (consensus, Corke & Armstrong-Helouvry 1994)",
    source=(
        "Corke & Armstrong-Helouvry, 'A search for consensus among model parameters reported for "
        "the PUMA 560 robot', ICRA 1994, as the Robotics Toolbox's Puma560 carries it "
        "(TOOLBOX_PUMA560), moved to this library's modified-DH frames (CONSENSUS_FRAMES): "
        "d3 = 0.15005 - 0.2435 and d4 = 0.4318 (the toolbox's, against AKB86's 0.1501 and "
        "0.4331), a3 = -0.0203; masses, centres of mass and inertias transformed; motor inertia "
        "Jm G^2, viscous friction B G^2 and Coulomb friction |G| Tc reflected to the joint from "
        "the motor-side values, Jm and G kept. Joint limits as AKB86's (Wang & Chen 1991)."
    ),
    links=tuple(
        _from_toolbox(i, t, alpha=k.alpha, a=a, d=d, q_min=k.q_min, q_max=k.q_max, waiver=w)
        for i, (t, k, a, d, w) in enumerate(
            zip(
                TOOLBOX_PUMA560,
                AKB86.links,
                (0.0, 0.0, 0.4318, -0.0203, 0.0, 0.0),
                (0.0, _CONSENSUS_D2, 0.15005 - _CONSENSUS_D2, 0.4318, 0.0, 0.0),
                (_CONSENSUS_LINK1, "", _CONSENSUS_LINK3, "", "", ""),
                strict=True,
            )
        )
    ),
)
"""The consensus PUMA 560 of the Robotics Toolbox (Corke & Armstrong-Helouvry 1994) in this
library's frames, with its asymmetric Coulomb friction; provenance in ``CONSENSUS.source``."""
_NAMED["CONSENSUS"] = CONSENSUS

PARAMETER_SETS: dict[str, ArmParameters] = {"akb86": AKB86, "consensus": CONSENSUS}
"""The named parameter sets by their command-line name (``--params``)."""

HALF_LOAD = 1.15
"""Thesis half load, 1.15 kg (half the PUMA 560's 2.3 kg rated payload)."""
FULL_LOAD = 2.3
"""Thesis full load, 2.3 kg (the PUMA 560's rated payload)."""

# Named poses in the AKB86 frames (Corke mdl_puma560akb: qz, qr, qstretch), rad.
POSES: dict[str, tuple[float, ...]] = {
    "zero": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "ready": (0.0, -math.pi / 2, math.pi / 2, 0.0, 0.0, 0.0),
    "stretch": (0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0),
}
"""Named configurations (6,) rad, Corke's ``qz``, ``qr``, ``qstretch``: ``"zero"`` (all 0: the
upper arm horizontal, the forearm up), ``"ready"`` (``q2 = -pi/2``, ``q3 = pi/2``: the whole arm
pointing up) and ``"stretch"`` (``q3 = pi/2``: the arm stretched out horizontally)."""
