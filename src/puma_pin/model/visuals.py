"""Visual geometry of the arm: primitive shapes sized from the link parameters, no mesh files.

:func:`link_visuals` gives, per link, the shapes that draw it, each with its pose in the link's
own modified-DH frame. The URDF generator (:mod:`.urdf`) writes them as ``<visual>`` elements,
the animation (:mod:`puma_pin.report.animation`) draws them, and any other exporter can read the
same data. They are drawing only: the dynamics never see them.

How a link is drawn: link ``i`` is rigid from joint ``i`` to joint ``i + 1``, whose frame origin
sits at ``(a_i, 0, 0) + d_{i+1} Rx(alpha_i) z`` in frame ``i`` whatever the joint angles (AKB86,
Craig eq. 3.6). Each link gets a housing about its own joint axis ``z_i``, a segment along
``x_i`` of length ``a_i`` (the link length) and a segment along the next joint's axis of length
``d_{i+1}`` (the link offset), so a changed length or offset moves and stretches the shapes.
Segments shorter than 1 mm are left out. The housings, the thicknesses, the pedestal below the
shoulder and the flange are cosmetic sizes (table below): AKB86 gives no outer dimensions.

=================== ======= ==========================================================
cosmetic size       value   what
=================== ======= ==========================================================
``PEDESTAL_HEIGHT`` 0.6 m   floor to the shoulder (frame 0); the base is drawn down to it
payload density     7850    kg/m^3, steel: a payload of mass m is a sphere of that density
=================== ======= ==========================================================

Shapes follow the URDF conventions: a box's ``size`` is its three edge lengths, a cylinder's is
``(radius, length)`` with its axis along its own ``z``, a sphere's is ``(radius,)``; the pose is
``origin xyz`` then roll-pitch-yaw ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

>>> visuals = link_visuals()
>>> len(visuals), [v.name for v in visuals[2]]
(7, ['joint2', 'upper_arm', 'elbow_offset'])
>>> visuals[2][1].kind, visuals[2][1].size  # AKB86 a2 = 0.4318 m long
('box', (0.4318, 0.12, 0.09))
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .parameters import AKB86, ArmParameters

__all__ = [
    "COLOURS",
    "PEDESTAL_HEIGHT",
    "SHAPE_KINDS",
    "Visual",
    "link_visuals",
    "payload_radius",
    "urdf_visual_elements",
]

FloatArray = NDArray[np.float64]

SHAPE_KINDS = ("box", "cylinder", "sphere")
"""The primitives a :class:`Visual` can be (URDF's ``box``, ``cylinder``, ``sphere``)."""

PEDESTAL_HEIGHT = 0.6
"""Floor to shoulder (frame 0), m; cosmetic, not in AKB86."""

COLOURS: dict[str, tuple[float, float, float, float]] = {
    "pedestal": (0.26, 0.27, 0.30, 1.0),
    "arm": (0.90, 0.87, 0.80, 1.0),
    "joint": (0.52, 0.54, 0.58, 1.0),
    "flange": (0.18, 0.18, 0.20, 1.0),
    "payload": (0.93, 0.42, 0.10, 1.0),
}
"""Material name -> RGBA (0..1): a cream arm on grey housings, the payload orange."""

_STEEL = 7850.0  # kg/m^3
_MIN_SEGMENT = 1e-3  # m: shorter link lengths and offsets are not drawn


@dataclass(frozen=True)
class Visual:
    """One primitive shape in a link frame.

    ======== ======== ============================================================
    field    unit     meaning
    ======== ======== ============================================================
    name     --       unique within its link (``upper_arm``, ``joint2``, ...)
    kind     --       ``"box"``, ``"cylinder"`` or ``"sphere"`` (:data:`SHAPE_KINDS`)
    size     m        box ``(x, y, z)`` edges; cylinder ``(radius, length)``; sphere
                      ``(radius,)``
    xyz      m        origin of the shape in the link frame
    rpy      rad      orientation, ``R = Rz(yaw) Ry(pitch) Rx(roll)``
    material --       a key of :data:`COLOURS`
    ======== ======== ============================================================
    """

    name: str
    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    material: str = "arm"

    def __post_init__(self) -> None:
        lengths = {"box": 3, "cylinder": 2, "sphere": 1}
        if self.kind not in lengths:
            raise ValueError(f"Visual.kind must be one of {SHAPE_KINDS}, got {self.kind!r}")
        if len(self.size) != lengths[self.kind] or not all(
            math.isfinite(s) and s > 0.0 for s in self.size
        ):
            raise ValueError(
                f"Visual.size of a {self.kind} must be {lengths[self.kind]} positive lengths, "
                f"got {self.size!r}"
            )
        if self.material not in COLOURS:
            raise ValueError(f"Visual.material must be one of {sorted(COLOURS)}")

    @property
    def rgba(self) -> tuple[float, float, float, float]:
        """Colour, RGBA in 0..1."""
        return COLOURS[self.material]

    @property
    def pose(self) -> FloatArray:
        """(4, 4) pose of the shape in its link frame."""
        roll, pitch, yaw = self.rpy
        cr, sr, cp, sp, cy, sy = (
            math.cos(roll),
            math.sin(roll),
            math.cos(pitch),
            math.sin(pitch),
            math.cos(yaw),
            math.sin(yaw),
        )
        out = np.eye(4)
        out[:3, :3] = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
        out[:3, 3] = self.xyz
        return out


def _segment(
    name: str, p0: Sequence[float], p1: Sequence[float], radius: float, material: str = "arm"
) -> Visual | None:
    """A cylinder from ``p0`` to ``p1`` (link frame, m); ``None`` when shorter than 1 mm."""
    a, b = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
    u = b - a
    length = float(np.linalg.norm(u))
    if length < _MIN_SEGMENT:
        return None
    u /= length
    # Rz(yaw) Ry(pitch) z = (cos yaw sin pitch, sin yaw sin pitch, cos pitch) = u
    pitch = math.atan2(math.hypot(u[0], u[1]), u[2])
    yaw = math.atan2(u[1], u[0]) if math.hypot(u[0], u[1]) > 1e-12 else 0.0
    c = (a + b) / 2.0
    return Visual(
        name,
        "cylinder",
        (radius, length),
        (float(c[0]), float(c[1]), float(c[2])),
        (0.0, pitch, yaw),
        material,
    )


def _housing(name: str, radius: float, z0: float, z1: float, material: str = "joint") -> Visual:
    """A cylinder about the link's own ``z`` axis from ``z = z0`` to ``z = z1``."""
    return Visual(
        name, "cylinder", (radius, z1 - z0), (0.0, 0.0, (z0 + z1) / 2.0), material=material
    )


# Cosmetic sizes, link by link (m): the joint housing about z_i as (radius, z from, z to) --
# link 1's is the column turning on the pedestal, link 4's the forearm's turning sleeve short of
# the wrist centre -- and the radius of the link-length and link-offset segments.
_HOUSING = (
    (0.085, -0.16, 0.09),
    (0.095, -0.085, 0.085),
    (0.065, -0.06, 0.06),
    (0.045, -0.11, -0.035),
    (0.04, -0.045, 0.045),
)
_SEGMENT = (0.075, 0.05, 0.045, 0.035, 0.03)


def payload_radius(mass: float) -> float:
    """Radius of the sphere that draws a payload: a steel ball of that mass, m.

    >>> round(payload_radius(2.3), 4)  # the thesis's full load
    0.0412
    """
    return float((3.0 * mass / (4.0 * math.pi * _STEEL)) ** (1.0 / 3.0))


def link_visuals(
    params: ArmParameters = AKB86,
    payload: float = 0.0,
    payload_com: Sequence[float] | None = None,
) -> tuple[tuple[Visual, ...], ...]:
    """The shapes that draw each link, in its own frame.

    Parameters
    ----------
    params : ArmParameters
        The arm; its link lengths ``a`` and offsets ``d`` size the segments.
    payload : float, kg
        Mass of a load at the last link; > 0 adds a steel sphere of that mass
        (:func:`payload_radius`) to the last link.
    payload_com : (3,) float, m, optional
        Where the load sits in the last link's frame; default the last link's centre of mass
        (as :meth:`~puma_pin.model.parameters.ArmParameters.with_payload` assumes).

    Returns
    -------
    tuple of tuple of Visual
        ``n + 1`` entries: index 0 the fixed base (frame 0), index ``i`` link ``i``.
    """
    if not math.isfinite(payload) or payload < 0.0:
        raise ValueError(f"payload must be a finite mass >= 0 kg, got {payload!r}")
    n = params.n
    out: list[list[Visual]] = [
        [
            Visual(
                "pedestal",
                "cylinder",
                (0.11, PEDESTAL_HEIGHT - 0.16),
                (0.0, 0.0, -(PEDESTAL_HEIGHT + 0.16) / 2.0),
                material="pedestal",
            )
        ]
    ]
    for i in range(1, n + 1):
        shapes: list[Visual] = []
        if i < n:
            radius, z0, z1 = _HOUSING[min(i, len(_HOUSING)) - 1]
            shapes.append(_housing(f"joint{i}", radius, z0, z1))
            nxt = params.links[i]
            r_seg = _SEGMENT[min(i, len(_SEGMENT)) - 1]
            corner = (nxt.a, 0.0, 0.0)
            axis = (0.0, -math.sin(nxt.alpha), math.cos(nxt.alpha))  # Rx(alpha_i) z
            end = tuple(c + nxt.d * z for c, z in zip(corner, axis, strict=True))
            if i == 2 and abs(nxt.a) >= _MIN_SEGMENT:  # the upper arm: a box, joint 2 to elbow
                shapes.append(
                    Visual("upper_arm", "box", (abs(nxt.a), 0.12, 0.09), (nxt.a / 2.0, 0.0, 0.0))
                )
            else:
                seg = _segment("length", (0.0, 0.0, 0.0), corner, r_seg)
                shapes += [seg] if seg is not None else []
            name = {1: "shoulder_offset", 2: "elbow_offset", 3: "forearm"}.get(i, "offset")
            seg = _segment(name, corner, end, r_seg)
            shapes += [seg] if seg is not None else []
        else:  # the last link: the flange, with a key that shows its turn
            shapes += [
                _housing("flange_stub", 0.025, 0.0, 0.045, "flange"),
                _housing("flange", 0.036, 0.045, 0.056, "flange"),
                Visual("key", "box", (0.02, 0.008, 0.012), (0.03, 0.0, 0.05), material="flange"),
            ]
            if payload > 0.0:
                c = params.links[-1].com if payload_com is None else tuple(payload_com)
                if len(c) != 3 or not all(math.isfinite(x) for x in c):
                    raise ValueError(f"payload_com must be 3 finite numbers, got {payload_com!r}")
                shapes.append(
                    Visual(
                        "payload",
                        "sphere",
                        (payload_radius(payload),),
                        (float(c[0]), float(c[1]), float(c[2])),
                        material="payload",
                    )
                )
        out.append(shapes)
    return tuple(tuple(s) for s in out)


def _num(x: float) -> str:
    """Short text of a size or position (rounded to 1e-12 m: drawing needs no more)."""
    x = round(float(x), 12)
    return repr(0.0 if x == 0.0 else x)


def urdf_visual_elements(visuals: Sequence[Visual], indent: str = "    ") -> list[str]:
    """Lines of the URDF ``<visual>`` elements of one link's shapes.

    >>> ball = Visual("ball", "sphere", (0.5,), (0.0, 0.0, 1.0))
    >>> print("\\n".join(urdf_visual_elements([ball], indent="")))
    <visual name="ball">
      <origin xyz="0.0 0.0 1.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.5"/></geometry>
      <material name="puma_arm"><color rgba="0.9 0.87 0.8 1.0"/></material>
    </visual>
    """
    lines = []
    for v in visuals:
        if v.kind == "box":
            geometry = f'<box size="{" ".join(_num(s) for s in v.size)}"/>'
        elif v.kind == "cylinder":
            geometry = f'<cylinder radius="{_num(v.size[0])}" length="{_num(v.size[1])}"/>'
        else:
            geometry = f'<sphere radius="{_num(v.size[0])}"/>'
        lines += [
            f'{indent}<visual name="{v.name}">',
            f'{indent}  <origin xyz="{" ".join(_num(x) for x in v.xyz)}" '
            f'rpy="{" ".join(_num(x) for x in v.rpy)}"/>',
            f"{indent}  <geometry>{geometry}</geometry>",
            f'{indent}  <material name="puma_{v.material}">'
            f'<color rgba="{" ".join(_num(x) for x in v.rgba)}"/></material>',
            f"{indent}</visual>",
        ]
    return lines
