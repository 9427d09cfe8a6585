"""MJCF (MuJoCo's XML) generation from an :class:`~puma_pin.model.parameters.ArmParameters` set.

The package ships ``models/puma560.xml`` (:func:`mjcf_path`), this module's output for
:data:`~puma_pin.model.parameters.AKB86_PHYSICAL` (a test proves it current). AKB86 as
published cannot be written: MuJoCo refuses link 3's inertia, which breaks the triangle
inequality, and the massless link 1 (its ``balanceinertia`` option would silently replace link
3's inertia instead); :func:`mjcf_string` says so and names the link.

What the file holds, as MuJoCo reads it:

* one ``<body>`` per link, nested, placed at the fixed part of Craig's modified-DH transform
  ``Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`` (``pos`` and ``quat``), with a hinge
  ``joint{i}`` about its own ``z``: MuJoCo's body frame ``i`` is AKB86's frame ``i``;
* ``<inertial>`` explicit (``inertiafromgeom="false"``): centre of mass, mass and the full inertia
  about the centre of mass (``fullinertia="Ixx Iyy Izz Ixy Ixz Iyz"``, the parameter order);
* the reflected motor inertias as joint ``armature`` (MuJoCo adds it to the mass-matrix diagonal,
  exactly as Pinocchio's ``model.armature``);
* viscous friction as joint ``damping``; Coulomb friction as ``frictionloss``, which MuJoCo treats
  as a soft constraint (not exactly ``coulomb * sign(qd)``); both zero unless the set has friction;
  ``frictionloss`` is one level, so an asymmetric joint gets the mean of its two and an XML comment
  with both, as does a rotor inertia and gear ratio (:func:`~.urdf.joint_notes`; the ``armature``
  is the reflected ``Jm G^2``, and the motors keep ``gear="1"`` so that ``ctrl`` stays the joint
  torque);
* gravity ``-gravity`` along ``z``; joint limits as ``range``; one unbounded ``motor`` per joint
  (``gear="1"``: ``ctrl`` is the joint torque, N m); a ``site`` named ``tool0`` at frame 6;
* small visual capsules along the links (``contype="0" conaffinity="0"``: no contacts, and no
  mass, since inertia does not come from geometry).

References
----------
MuJoCo XML reference, https://mujoco.readthedocs.io/en/stable/XMLreference.html.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._io import destination, write_text_atomic
from .dh import link_transform
from .parameters import AKB86_PHYSICAL, ArmParameters
from .urdf import MODELS_DIR, TOOL_FRAME, check_xml_name, coulomb_level, joint_notes, xml_comment

__all__ = ["check_mujoco_valid", "mjcf_path", "mjcf_string", "write_mjcf"]

_MJMINVAL = 1e-15  # MuJoCo's smallest mass and inertia of a moving body


def mjcf_path() -> Path:
    """Path of the MJCF shipped with the package (the physical AKB86 variant).

    Returns
    -------
    pathlib.Path
        ``puma_pin/models/puma560.xml``; read-only.

    Examples
    --------
    >>> mjcf_path().name
    'puma560.xml'
    """
    return MODELS_DIR / "puma560.xml"


def _num(x: float) -> str:
    """Shortest text that reads back as the same float (round-off below 1e-15 snapped to 0)."""
    return repr(0.0 if abs(x) < 1e-15 else float(x))


def _vec(values: object) -> str:
    return " ".join(_num(float(v)) for v in np.asarray(values, dtype=np.float64).ravel())


def check_mujoco_valid(params: ArmParameters) -> None:
    """Raise ``ValueError`` naming the first link MuJoCo would refuse.

    MuJoCo needs every moving body to have mass and inertia above 1e-15 and principal moments
    that satisfy the triangle inequality ``A + B >= C``.

    >>> check_mujoco_valid(AKB86_PHYSICAL)
    >>> from puma_pin.model.parameters import AKB86
    >>> check_mujoco_valid(AKB86)
    Traceback (most recent call last):
    ...
    ValueError: link 1 has mass 0 kg; MuJoCo needs a mass > 0 for a moving body. Use ...
    """
    for i, link in enumerate(params.links, start=1):
        hint = "Use params.physical() (the AKB86_PHYSICAL set)."
        if link.mass <= _MJMINVAL:
            raise ValueError(
                f"link {i} has mass {link.mass:g} kg; MuJoCo needs a mass > 0 for a moving "
                f"body. {hint}"
            )
        eig = np.linalg.eigvalsh(link.inertia_matrix)
        if eig[0] <= _MJMINVAL or eig[0] + eig[1] < eig[2]:
            raise ValueError(
                f"link {i} has principal moments {eig.tolist()} kg m^2; MuJoCo needs them "
                f"positive with A + B >= C. {hint}"
            )


def _quat(alpha: float, theta: float) -> tuple[float, float, float, float]:
    """``(w, x, y, z)`` of ``Rx(alpha) Rz(theta)``, the product of the half-angle quaternions."""
    ca, sa = math.cos(alpha / 2), math.sin(alpha / 2)
    ct, st = math.cos(theta / 2), math.sin(theta / 2)
    return ca * ct, sa * ct, -sa * st, ca * st


def mjcf_string(params: ArmParameters = AKB86_PHYSICAL, model_name: str = "puma560") -> str:
    """The MJCF text of a parameter set.

    Parameters
    ----------
    params : ArmParameters
        Arm to describe; default the physical AKB86 variant. It must pass
        ``check_mujoco_valid``.
    model_name : str
        ``<mujoco model=...>``.

    Returns
    -------
    str
        MJCF with bodies ``link1..link{n}``, hinge joints and motors ``joint1..joint{n}`` and a
        site ``tool0`` at frame n.

    Raises
    ------
    ValueError
        If MuJoCo would refuse a link (see ``check_mujoco_valid``).

    Examples
    --------
    >>> text = mjcf_string()
    >>> text.count("<joint "), text.count('armature="4.71"')
    (6, 1)
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    check_xml_name("model_name", model_name)
    check_mujoco_valid(params)
    set_name = xml_comment(params.name)
    lines = [
        f'<mujoco model="{model_name}">',
        f"  <!-- Generated by puma_pin.model.mjcf from the parameter set '{set_name}'. "
        "Do not edit by hand: run `puma-pin mjcf`. -->",
        "  <!-- Body frames are the modified-DH frames of Craig / AKB86. Inertials are explicit "
        "(centre of mass, inertia about it in the link frame); armature is the reflected motor "
        "inertia; the geoms are visual only (no contact, no mass). -->",
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option gravity="0 0 {_num(-params.gravity)}"/>',
        "  <default>",
        '    <geom type="capsule" size="0.03" contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>',
        "  </default>",
        "  <worldbody>",
    ]
    indent = "    "
    for i, link in enumerate(params.links, start=1):
        t = link_transform(link.alpha, link.a, link.theta, link.d)
        lines.append(
            f'{indent}<body name="link{i}" pos="{_vec(t[:3, 3])}" '
            f'quat="{_vec(_quat(link.alpha, link.theta))}">'
        )
        indent += "  "
        lines += [
            f'{indent}<joint name="joint{i}" type="hinge" axis="0 0 1" '
            f'range="{_num(link.q_min)} {_num(link.q_max)}" armature="{_num(link.motor_inertia)}" '
            f'damping="{_num(link.viscous)}" frictionloss="{_num(coulomb_level(link))}"/>',
            *([f"{indent}<!-- {notes} -->"] if (notes := joint_notes(link)) else []),
            f'{indent}<inertial pos="{_vec(link.com)}" mass="{_num(link.mass)}" '
            f'fullinertia="{_vec(link.inertia)}"/>',
        ]
        if i < params.n:  # a capsule from this frame's origin to the next one's
            nxt = params.links[i]
            p = link_transform(nxt.alpha, nxt.a, nxt.theta, nxt.d)[:3, 3]
            if float(np.linalg.norm(p)) > 1e-9:
                lines.append(f'{indent}<geom fromto="0 0 0 {_vec(p)}"/>')
        else:
            lines.append(f'{indent}<site name="{TOOL_FRAME}" pos="0 0 0" size="0.01"/>')
    for _ in params.links:
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    lines += ["  </worldbody>", "  <actuator>"]
    lines += [
        f'    <motor name="joint{i}" joint="joint{i}" gear="1"/>' for i in range(1, params.n + 1)
    ]
    lines += ["  </actuator>", "</mujoco>"]
    return "\n".join(lines) + "\n"


def write_mjcf(path: Path | str, params: ArmParameters = AKB86_PHYSICAL) -> Path:
    """Write the MJCF of ``params`` to ``path`` atomically; returns the path written.

    Parameters
    ----------
    path : pathlib.Path or str
        A file, or an existing folder (then ``puma560.xml`` inside it).
    params : ArmParameters
        Arm to describe; default the physical variant (MuJoCo refuses AKB86's link-3 inertia).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    text = mjcf_string(params)
    return write_text_atomic(destination(path, "puma560.xml"), text)
