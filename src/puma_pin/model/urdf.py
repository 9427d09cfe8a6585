"""URDF generation from an :class:`~puma_pin.model.parameters.ArmParameters` set.

The package ships two generated files, found by :func:`urdf_path`: ``models/puma560.urdf``, this
module's output for :data:`~puma_pin.model.parameters.AKB86` as published, and
``models/puma560_physical.urdf`` for :data:`~puma_pin.model.parameters.AKB86_PHYSICAL`, the
variant other engines (MuJoCo, Drake) accept. A test proves both current. Each
joint ``joint{i}`` carries the fixed part of Craig's modified-DH transform,
``Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``, as its origin and turns about its own ``z``
axis, so Pinocchio's joint frame ``i`` *is* the modified-DH frame ``i`` of AKB86. Inertials are
written in the link frames: centre of mass and inertia about it. Visual shapes come from
:mod:`.visuals`.

URDF has no field for reflected motor inertia;
:func:`puma_pin.dynamics.pinocchio_backend.build_model` sets ``model.armature`` from the same
parameters. Friction is written to ``<dynamics>`` for other
tools' sake; Pinocchio ignores it in its dynamics and the library adds it explicitly.

What URDF cannot carry, and what is written instead: ``<dynamics friction>`` is one Coulomb
level, so a joint with asymmetric Coulomb friction (negative, positive) gets the mean of its two
levels there and an XML comment with both (:func:`joint_notes`); the asymmetric part, half their
difference, is a constant torque while the joint moves, which no URDF field holds. A rotor inertia
Jm and gear ratio G (the consensus set's) go to the same comment: URDF has no field for either
(``<transmission>``'s ``mechanicalReduction`` is read by no dynamics library used here), and the
reflected inertia ``Jm G^2`` is the armature the Pinocchio backend sets. A massless
link ``tool0`` on a fixed joint marks frame 6 (AKB86's frame 6, at the wrist centre) as the tool
frame: attach tools there.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .._io import destination, write_text_atomic
from .dh import link_transform
from .parameters import AKB86, ArmParameters, Link
from .visuals import link_visuals, urdf_visual_elements

__all__ = [
    "DEFAULT_URDF",
    "MODELS_DIR",
    "TOOL_FRAME",
    "check_xml_name",
    "coulomb_level",
    "joint_notes",
    "urdf_path",
    "urdf_string",
    "write_urdf",
    "xml_comment",
]

MODELS_DIR = Path(__file__).resolve().parents[1] / "models"
"""The generated model files shipped in the package (``puma_pin/models``); read-only."""

TOOL_FRAME = "tool0"
"""Name of the tool frame (a link on a fixed joint at frame 6) in the URDF and the MJCF."""


def urdf_path(physical: bool = False) -> Path:
    """Path of the URDF shipped with the package (AKB86 as published, or its physical variant).

    Parameters
    ----------
    physical : bool
        The physical variant (:meth:`ArmParameters.physical`) instead of AKB86 as published.

    Returns
    -------
    pathlib.Path
        ``puma_pin/models/puma560.urdf`` or ``puma560_physical.urdf``; read-only.

    Examples
    --------
    >>> urdf_path().name, urdf_path(physical=True).name
    ('puma560.urdf', 'puma560_physical.urdf')
    """
    return MODELS_DIR / ("puma560_physical.urdf" if physical else "puma560.urdf")


DEFAULT_URDF = urdf_path()
"""The shipped URDF of AKB86 (read-only; :func:`write_urdf` needs an explicit destination)."""

# URDF requires effort and velocity limits on a revolute joint; AKB86 gives neither.
_EFFORT_NOT_MODELLED = 1.0e6
_VELOCITY_NOT_MODELLED = 1.0e6


_XML_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*")


def check_xml_name(name: str, value: object) -> str:
    """``value`` if it is a plain XML name (letters, digits, ``_ . -``), else ``ValueError``."""
    if not isinstance(value, str) or not _XML_NAME.fullmatch(value):
        raise ValueError(
            f"{name} must be a plain name (letters, digits, '_', '.', '-'), got {value!r}"
        )
    return value


def xml_comment(text: str) -> str:
    """``text`` made safe inside ``<!-- -->`` (no ``--``, no line breaks).

    >>> xml_comment("a -- b")
    'a - - b'
    """
    text = " ".join(text.split())
    while "--" in text:
        text = text.replace("--", "- -")
    return text.rstrip("-")


def coulomb_level(link: Link) -> float:
    """The one Coulomb level a URDF or MJCF joint can hold: the level, or for an asymmetric
    joint the mean of its two levels (see the module docstring)."""
    return link.coulomb_pos if not link.asymmetric else 0.5 * (link.coulomb_neg + link.coulomb_pos)


def joint_notes(link: Link) -> str:
    """What a URDF or MJCF joint cannot carry, as the text of an XML comment ('' if nothing).

    >>> from dataclasses import replace
    >>> joint_notes(replace(AKB86.links[0], coulomb=(0.2, 0.1)))
    'Coulomb friction asymmetric: 0.2 N m for qd < 0, 0.1 N m for qd > 0; friction holds their mean'
    """
    notes = []
    if link.asymmetric:
        notes.append(
            f"Coulomb friction asymmetric: {link.coulomb_neg:.6g} N m for qd < 0, "
            f"{link.coulomb_pos:.6g} N m for qd > 0; friction holds their mean"
        )
    if link.gear_ratio != 0.0 or link.rotor_inertia != 0.0:
        notes.append(
            f"motor: rotor inertia Jm {link.rotor_inertia:.6g} kg m^2, gear ratio G "
            f"{link.gear_ratio:.6g}; reflected inertia Jm G^2 {link.motor_inertia:.6g} kg m^2"
        )
    return xml_comment("; ".join(notes))


def _num(x: float) -> str:
    """Shortest text that reads back as the same float (snapping round-off below 1e-15 to 0)."""
    if abs(x) < 1e-15:
        x = 0.0
    return repr(float(x))


def _rpy(r: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def _joint_origin(link: Link) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """xyz and rpy of ``Rx(alpha) Tx(a) Rz(theta) Tz(d)`` (the q-independent part)."""
    t = link_transform(link.alpha, link.a, link.theta, link.d)
    rpy = (link.alpha, 0.0, 0.0) if link.theta == 0.0 else _rpy(t[:3, :3])
    return (float(t[0, 3]), float(t[1, 3]), float(t[2, 3])), rpy


def urdf_string(params: ArmParameters = AKB86, robot_name: str = "puma560") -> str:
    """The URDF text of a parameter set.

    Parameters
    ----------
    params : ArmParameters
        Arm to describe; default AKB86.
    robot_name : str
        ``<robot name=...>``.

    Returns
    -------
    str
        URDF with links ``base_link, link1..link{n}`` and revolute joints ``joint1..joint{n}``,
        then the tool frame: link ``tool0`` on a fixed joint at frame n.

    Examples
    --------
    >>> text = urdf_string()
    >>> text.count('type="revolute"'), text.count("<joint ")
    (6, 7)
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    check_xml_name("robot_name", robot_name)
    set_name = xml_comment(params.name)
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- Generated by puma_pin.model.urdf from the parameter set '{set_name}'. "
        "Do not edit by hand: run `puma-pin urdf`. -->",
        "<!-- Joint frames are the modified-DH frames of Craig / AKB86; inertials are about the "
        "centre of mass in the link frame. Reflected motor inertias are not representable in "
        "URDF: puma_pin sets Pinocchio's model.armature from the same parameters. "
        f"Effort and velocity limits are not part of the data set ({_EFFORT_NOT_MODELLED:g} "
        "means not modelled). -->",
        f'<robot name="{robot_name}">',
    ]
    visuals = link_visuals(params)  # drawing only (model/visuals.py); the dynamics never see it
    lines += ['  <link name="base_link">', *urdf_visual_elements(visuals[0]), "  </link>"]
    for i, link in enumerate(params.links, start=1):
        ixx, iyy, izz, ixy, ixz, iyz = link.inertia
        cx, cy, cz = link.com
        lines += [
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{_num(cx)} {_num(cy)} {_num(cz)}" rpy="0 0 0"/>',
            f'      <mass value="{_num(link.mass)}"/>',
            f'      <inertia ixx="{_num(ixx)}" ixy="{_num(ixy)}" ixz="{_num(ixz)}" '
            f'iyy="{_num(iyy)}" iyz="{_num(iyz)}" izz="{_num(izz)}"/>',
            "    </inertial>",
            *urdf_visual_elements(visuals[i]),
            "  </link>",
        ]
        xyz, rpy = _joint_origin(link)
        parent = "base_link" if i == 1 else f"link{i - 1}"
        lines += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i}"/>',
            f'    <origin xyz="{" ".join(_num(v) for v in xyz)}" '
            f'rpy="{" ".join(_num(v) for v in rpy)}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_num(link.q_min)}" upper="{_num(link.q_max)}" '
            f'effort="{_EFFORT_NOT_MODELLED:g}" velocity="{_VELOCITY_NOT_MODELLED:g}"/>',
            f'    <dynamics damping="{_num(link.viscous)}" '
            f'friction="{_num(coulomb_level(link))}"/>',
            *([f"    <!-- {notes} -->"] if (notes := joint_notes(link)) else []),
            "  </joint>",
        ]
    lines += [
        f'  <link name="{TOOL_FRAME}"/>',
        f'  <joint name="joint{params.n}_{TOOL_FRAME}" type="fixed">',
        f'    <parent link="link{params.n}"/>',
        f'    <child link="{TOOL_FRAME}"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


def write_urdf(path: Path | str, params: ArmParameters = AKB86) -> Path:
    """Write the URDF of ``params`` to ``path`` atomically; returns the path written.

    Parameters
    ----------
    path : pathlib.Path or str
        A file, or an existing folder (then ``puma560.urdf`` inside it). There is no default:
        the package's own files (:func:`urdf_path`) are never rewritten by accident.
    params : ArmParameters
        Arm to describe; default AKB86.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    TypeError
        If ``params`` is not an ``ArmParameters``.
    OSError
        If the file cannot be written; the message names ``path``.
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    return write_text_atomic(destination(path, "puma560.urdf"), urdf_string(params))
