"""The consensus parameter set (Corke & Armstrong-Helouvry 1994) in this library's frames.

Its transcription is checked against the installed Robotics Toolbox value by value; the frame
transformation (``CONSENSUS_FRAMES``) is recovered from the two kinematic chains; the derived
drive values (``Jm G^2``, ``B G^2``, ``|G| Tc``) from the motor-side data. The dynamics'
agreement with the toolbox is in ``test_toolbox_dynamics.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import roboticstoolbox as rtb
from hypothesis import given

from backends import BACKENDS
from conftest import accelerations, angles, velocities
from puma_pin import AKB86, CONSENSUS, link_transforms
from puma_pin.dynamics.backends import REFERENCE, make
from puma_pin.model.parameters import CONSENSUS_FRAMES, PARAMETER_SETS, TOOLBOX_PUMA560

TOOLBOX = rtb.models.DH.Puma560()
OFFSET = np.array([math.pi, math.pi, math.pi, 0.0, 0.0, 0.0])
"""q = q_toolbox + OFFSET (the proved mapping of test_toolbox_mapping.py)."""


def lift() -> np.ndarray:
    """The toolbox's base (on the floor) to ours (at the shoulder): up by its pedestal d1."""
    out = np.eye(4)
    out[2, 3] = TOOLBOX.links[0].d
    return out


def test_transcription_equals_the_installed_toolbox_value_for_value() -> None:
    assert len(TOOLBOX_PUMA560) == TOOLBOX.n == 6
    for i, (ours, theirs) in enumerate(zip(TOOLBOX_PUMA560, TOOLBOX.links, strict=True)):
        where = f"link {i + 1}"
        assert (ours.d, ours.a, ours.alpha) == (theirs.d, theirs.a, theirs.alpha), where
        assert ours.mass == theirs.m, where
        assert list(ours.com) == theirs.r.tolist(), where
        assert list(ours.inertia) == np.diag(theirs.I).tolist(), where
        assert not np.any(theirs.I - np.diag(np.diag(theirs.I))), where  # no products
        assert (ours.jm, ours.g, ours.b) == (theirs.Jm, theirs.G, theirs.B), where
        assert list(ours.tc) == theirs.Tc.tolist(), where
        assert theirs.offset == 0.0 and not theirs.isprismatic, where
    assert not TOOLBOX.mdh  # standard DH
    assert TOOLBOX.gravity.tolist() == [0.0, 0.0, -CONSENSUS.gravity]


@given(angles)
def test_the_frame_transformation_is_the_two_chains(q_toolbox: np.ndarray) -> None:
    ours = link_transforms(q_toolbox + OFFSET, CONSENSUS)
    theirs = TOOLBOX.fkine_all(q_toolbox).A[1:]  # [0] is the base
    for i, (rot, origin) in enumerate(CONSENSUS_FRAMES):
        x = np.linalg.inv(lift() @ ours[i]) @ theirs[i]
        np.testing.assert_allclose(x[:3, :3], np.array(rot), atol=1e-12, err_msg=f"R{i + 1}")
        np.testing.assert_allclose(x[:3, 3], origin, atol=1e-12, err_msg=f"p{i + 1}")


def test_centres_of_mass_and_inertias_are_the_toolbox_values_moved() -> None:
    # independent of CONSENSUS_FRAMES: the toolbox's centre of mass, taken to our base through
    # the toolbox's chain, lands where ours does through ours
    q_toolbox = np.array([0.3, -0.7, 1.1, 0.4, -0.9, 2.0])
    ours = link_transforms(q_toolbox + OFFSET, CONSENSUS)
    theirs = TOOLBOX.fkine_all(q_toolbox).A[1:]
    for i, (link, t) in enumerate(zip(CONSENSUS.links, TOOLBOX.links, strict=True)):
        com_ours = (lift() @ ours[i] @ np.append(link.com, 1.0))[:3]
        com_theirs = (theirs[i] @ np.append(t.r, 1.0))[:3]
        np.testing.assert_allclose(com_ours, com_theirs, atol=1e-12, err_msg=f"link {i + 1}")
        r_ours, r_theirs = (lift() @ ours[i])[:3, :3], theirs[i][:3, :3]
        np.testing.assert_allclose(
            r_ours @ link.inertia_matrix @ r_ours.T,
            r_theirs @ t.I @ r_theirs.T,
            atol=1e-15,
            err_msg=f"link {i + 1}",
        )


def test_kinematics_are_the_toolboxs_in_modified_dh() -> None:
    a = [k.a for k in CONSENSUS.links]
    d = [k.d for k in CONSENSUS.links]
    assert a[2] == TOOLBOX.links[1].a and a[3] == -TOOLBOX.links[2].a
    assert d[1] + d[2] == pytest.approx(TOOLBOX.links[2].d, abs=1e-15)
    assert d[3] == TOOLBOX.links[3].d
    assert [k.alpha for k in CONSENSUS.links] == [k.alpha for k in AKB86.links]
    assert (AKB86.links[3].d, CONSENSUS.links[3].d) == (0.4331, 0.4318)  # the sets differ here


def test_drives_are_derived_from_the_motor_side_data() -> None:
    for link, t in zip(CONSENSUS.links, TOOLBOX_PUMA560, strict=True):
        assert (link.rotor_inertia, link.gear_ratio) == (t.jm, t.g)
        assert link.motor_inertia == t.jm * t.g**2
        assert link.viscous == pytest.approx(t.b * t.g**2, rel=1e-15)
        assert link.coulomb == (-abs(t.g) * t.tc[1], abs(t.g) * t.tc[0])
        assert link.coulomb_neg > 0.0 and link.coulomb_pos > 0.0
    np.testing.assert_allclose(
        CONSENSUS.motor_inertias, [0.784, 2.325, 0.5769, 0.1908, 0.1707, 0.1941], rtol=1e-3
    )
    assert CONSENSUS.asymmetric_friction
    # AKB86 keeps its reflected values as published, without motor-side data
    assert AKB86.motor_inertias.tolist() == [1.14, 4.71, 0.827, 0.2, 0.179, 0.193]
    assert all(k.rotor_inertia == 0.0 and k.gear_ratio == 0.0 for k in AKB86.links)


def test_waivers_only_where_a_physical_check_fails() -> None:
    waived = [i for i, k in enumerate(CONSENSUS.links, start=1) if k.waiver]
    assert waived == [1, 3]
    for i in waived:
        eig = np.linalg.eigvalsh(CONSENSUS.links[i - 1].inertia_matrix)
        assert eig[0] + eig[1] < eig[2]  # the waived check really fails
    assert "0.35" in CONSENSUS.links[0].waiver and "0.086" in CONSENSUS.links[2].waiver


@given(q=angles, qd=velocities, qdd=accelerations)
def test_the_physical_variant_mends_link_1_without_changing_a_torque(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    phys = CONSENSUS.physical()
    assert not any(k.waiver for k in phys.links)
    assert phys.links[0].inertia == (0.175, 0.175, 0.35, 0.0, 0.0, 0.0)  # Izz1 kept
    assert phys.links[0].mass == 1.0
    # link 1 as mended, the rest as published: the same torques
    mended = CONSENSUS.with_links((phys.links[0], *CONSENSUS.links[1:]), "link 1 mended")
    a, b = make(REFERENCE, CONSENSUS), make(REFERENCE, mended)
    np.testing.assert_allclose(
        b.inverse_dynamics(q, qd, qdd), a.inverse_dynamics(q, qd, qdd), rtol=1e-12, atol=1e-12
    )


def test_named_sets() -> None:
    assert PARAMETER_SETS == {"akb86": AKB86, "consensus": CONSENSUS}
    assert repr(CONSENSUS) == "CONSENSUS"
    text = str(CONSENSUS)
    assert "Coulomb (-, +)" in text and "Waivers:" in text


@pytest.mark.parametrize("name", sorted(BACKENDS))
@given(q=angles, qd=velocities, qdd=accelerations)
def test_every_backend_agrees_with_pinocchio_on_the_consensus_set(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    ref, dyn = make(REFERENCE, CONSENSUS), make(name, CONSENSUS)
    np.testing.assert_allclose(
        dyn.inverse_dynamics(q, qd, qdd), ref.inverse_dynamics(q, qd, qdd), rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(dyn.mass_matrix(q), ref.mass_matrix(q), rtol=1e-9, atol=1e-12)
