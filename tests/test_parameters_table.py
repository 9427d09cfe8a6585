"""The parameter table read back, and the nearest rigid-body inertia of ``physical()`` against
the inertia built from a known rotation and projected principal moments.

The table is what a user reads (``print(AKB86)``): it is parsed back, cell by cell, and every
number compared with the parameter it names, on an arm whose values all differ, so a swapped
column, a shifted link number or a wrong unit shows. The nearest valid inertia is checked on
inertias whose principal axes are the link axes (the sorted branch) and on rotated ones (the
eigen-solver branch), with a single product of inertia in each slot.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from puma_pin import AKB86, ArmParameters, Link
from puma_pin.model.parameters import inertia_matrix

K_NAMES = ["link", "alpha", "a", "d", "theta", "q_min", "q_max", "Im", "viscous", "Coulomb"]
K_UNITS = "[deg] [m] [m] [deg] [deg] [deg] [kg m^2] [N m s/rad] [N m]".split()
I_NAMES = ["link", "mass", "com", "x", "com", "y", "com", "z"]
I_NAMES += ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"]
I_UNITS = ("[kg] [m] [m] [m]" + " [kg m^2]" * 6).split()


def _distinct_arm() -> ArmParameters:
    """AKB86 with every tabulated number of every link different from every other."""
    links = []
    for i, k in enumerate(AKB86.links):
        s = 1.0 + 0.01 * (i + 1)
        links.append(
            replace(
                k,
                theta=0.01 * (i + 1),
                q_min=k.q_min + 0.02 * (i + 1),
                motor_inertia=k.motor_inertia * s,
                viscous=0.3 + 0.1 * i,
                coulomb=0.9 + 0.2 * i,
                mass=1.5 + i,
                com=(0.011 * (i + 1), -0.013 * (i + 1), 0.017 * (i + 1)),
                inertia=(
                    0.05 * s,
                    0.06 * s,
                    0.07 * s,
                    0.001 * (i + 1),
                    -0.002 * (i + 1),
                    0.003 * (i + 1),
                ),
                waiver="",
            )
        )
    return AKB86.with_links(links, "distinct")


def _table(lines: list[str], title: str) -> tuple[list[str], list[str], list[list[str]]]:
    at = lines.index(title)
    names, units, rule = lines[at + 1], lines[at + 2], lines[at + 3]
    assert set(rule.replace(" ", "")) == {"-"}
    rows = []
    for line in lines[at + 4 :]:
        if not line or not line[0].isdigit():
            break
        rows.append(line.split())
    return names.split(), units.split(), rows


def _close(cell: str, value: float) -> None:
    """A cell printed in four significant figures (round-off below 1e-12 as 0)."""
    assert float(cell) == pytest.approx(value, rel=6e-4, abs=1e-12), (cell, value)


def test_the_table_reads_back_as_the_parameters() -> None:
    arm = _distinct_arm()
    lines = str(arm).splitlines()
    assert lines[0] == f"{arm.name}: 6 revolute joints, gravity 9.81 m/s^2 along -z0"
    assert lines[1] == ""
    names, units, rows = _table(
        lines,
        "Kinematics (Craig's modified DH, T = Rx(alpha) Tx(a) Rz(q + theta) Tz(d)), "
        "limits, drives:",
    )
    assert names == K_NAMES and units == K_UNITS
    assert [r[0] for r in rows] == ["1", "2", "3", "4", "5", "6"]
    for row, k in zip(rows, arm.links, strict=True):
        _close(row[1], math.degrees(k.alpha))
        _close(row[2], k.a)
        _close(row[3], k.d)
        for cell, x in zip(row[4:7], (k.theta, k.q_min, k.q_max), strict=True):
            _close(cell, math.degrees(x))
        _close(row[7], k.motor_inertia)
        _close(row[8], k.viscous)
        _close(row[9], k.coulomb)
    names, units, rows = _table(
        lines, "Inertia (centre of mass and inertia about it, in the link frame):"
    )
    assert names == I_NAMES and units == I_UNITS
    assert [r[0] for r in rows] == ["1", "2", "3", "4", "5", "6"]
    for row, k in zip(rows, arm.links, strict=True):
        _close(row[1], k.mass)
        for cell, x in zip(row[2:5], k.com, strict=True):
            _close(cell, x)
        for cell, x in zip(row[5:11], k.inertia, strict=True):
            _close(cell, x)
    assert lines[-1] == "(links numbered 1..n as in AKB86; in code, links[0] is link 1)"
    assert "Waivers:" not in lines  # no link carries one


def test_waivers_are_listed_by_link_and_wrapped_with_a_hanging_indent() -> None:
    reason = "a reason long enough to wrap: " + " ".join(f"word{j}" for j in range(40))
    arm = AKB86.with_links(
        [replace(k, waiver=reason) if i == 4 else replace(k, waiver="") for i, k in
         enumerate(AKB86.with_links([replace(k, inertia=(0.3, 0.4, 0.5, 0.0, 0.0, 0.0))
                                     if i == 2 else k for i, k in enumerate(AKB86.links)],
                                    "valid3").links)],
        "waived5",
    )  # fmt: skip
    lines = str(arm).splitlines()
    at = lines.index("Waivers:")
    assert lines[at + 1].startswith("  link 5: a reason long enough to wrap: word0")
    wrapped = lines[at + 2 :]
    assert len(wrapped) >= 2 and all(line.startswith("    word") for line in wrapped)
    assert " ".join(line.strip() for line in lines[at + 1 :]) == f"link 5: {reason}"
    assert max(len(line) for line in lines[at + 1 :]) <= 98


def _violating(moments: tuple[float, float, float], rotation: np.ndarray) -> Link:
    m = rotation @ np.diag(moments) @ rotation.T
    inertia = (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2])
    return replace(AKB86.links[3], inertia=inertia, waiver="measured so")


def _projected(moments: tuple[float, float, float]) -> np.ndarray:
    """The moments, in their own order, with the largest lowered and the other two raised by
    ``d = (l3 - l1 - l2) / 3``."""
    l1, l2, l3 = sorted(moments)
    d = (l3 - l1 - l2) / 3.0
    largest = int(np.argmax(moments))
    return np.array([x - d if j == largest else x + d for j, x in enumerate(moments)])


def _physical_link(link: Link) -> Link:
    links = list(AKB86.physical().links)
    links[3] = link
    return AKB86.with_links(links, "violating").physical().links[3]


@pytest.mark.parametrize(
    "rotation",
    [
        Rotation.from_rotvec([0.0, 0.0, 0.0]),
        Rotation.from_rotvec([0.0, 0.0, 0.3]),  # Ixy only
        Rotation.from_rotvec([0.0, 0.4, 0.0]),  # Ixz only
        Rotation.from_rotvec([0.5, 0.0, 0.0]),  # Iyz only
        Rotation.from_rotvec([0.3, -0.5, 0.7]),  # every product
    ],
    ids=["axes", "xy", "xz", "yz", "all"],
)
@pytest.mark.parametrize("moments", [(0.02, 0.013, 0.047), (0.05, 0.011, 0.017)])
def test_nearest_rigid_inertia_projects_the_principal_moments(
    rotation: Rotation, moments: tuple[float, float, float]
) -> None:
    r = rotation.as_matrix()
    new = _physical_link(_violating(moments, r))
    assert not new.waiver
    m = inertia_matrix(new.inertia)
    expected = r @ np.diag(_projected(moments)) @ r.T  # same principal axes
    np.testing.assert_allclose(m, expected, rtol=0, atol=2e-12)
    eig = np.linalg.eigvalsh(m)
    assert eig[0] + eig[1] == pytest.approx(eig[2], abs=1e-11)  # on the boundary


def test_nearest_rigid_inertia_holds_the_inequality_in_floats() -> None:
    """The largest moment is nudged down to ``l1 + l2`` where rounding left it above."""
    rng = np.random.default_rng(7)
    nudged = 0
    for _ in range(300):
        l1, l2 = rng.uniform(0.001, 0.05, size=2)
        l3 = (l1 + l2) * rng.uniform(1.01, 1.5)
        moments = (float(l1), float(l2), float(l3))  # the largest about z
        new = _physical_link(_violating(moments, np.eye(3)))
        ixx, iyy, izz = new.inertia[:3]
        assert ixx + iyy >= izz  # exactly, in floats
        rounded = np.round(_projected(moments), 12)
        nudged += rounded[2] > rounded[0] + rounded[1]
        rounded[2] = min(rounded[2], rounded[0] + rounded[1])  # the documented nudge
        np.testing.assert_allclose(new.inertia[:3], rounded, rtol=0, atol=1e-16)
    assert nudged > 0  # the nudge was needed in some of the cases


def test_a_valid_inertia_is_kept() -> None:
    link = replace(AKB86.links[3], inertia=(0.011, 0.013, 0.017, 0.001, -0.002, 0.003))
    assert _physical_link(link) == link


def test_massless_first_link_off_the_vertical_axis_is_refused() -> None:
    links = list(AKB86.links)
    links[0] = replace(links[0], com=(0.0, 0.01, 0.0))
    with pytest.raises(
        ValueError,
        match=r"^link 1 is massless but a mass there would change the torques: its centre of "
        r"mass must be on a vertical joint-1 axis \(com x = y = 0, alpha = 0\)$",
    ):
        AKB86.with_links(links, "off-axis").physical()


def test_thesis_friction_refuses_its_fraction_by_name() -> None:
    with pytest.raises(ValueError, match=r"^fraction must be >= 0, got -0.1$"):
        AKB86.with_thesis_friction(-0.1)
    with pytest.raises(TypeError, match=r"^fraction must be a real number, got 'a'$"):
        AKB86.with_thesis_friction("a")  # type: ignore[arg-type]


@pytest.mark.parametrize("field", ["name", "source"])
def test_name_and_source_must_each_be_text(field: str) -> None:
    with pytest.raises(
        TypeError, match=r"^ArmParameters\.name and ArmParameters\.source must be strings$"
    ):
        replace(AKB86, **{field: 1})


def test_gravity_is_stored_as_a_python_float() -> None:
    arm = replace(AKB86, gravity=np.float32(9.5))
    assert type(arm.gravity) is float and arm.gravity == 9.5
