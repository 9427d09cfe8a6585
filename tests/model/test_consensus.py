"""The consensus parameter set (Corke & Armstrong-Helouvry 1994) in this library's frames.

Its transcription is checked against the installed Robotics Toolbox value by value; the frame
transformation (``CONSENSUS_FRAMES``) is recovered from the two kinematic chains; the derived
drive values (``Jm G^2``, ``B G^2``, ``|G| Tc``) from the motor-side data. The dynamics'
agreement with the toolbox is in ``model/test_consensus.py``.

The joint-angle mapping to Corke's Robotics Toolbox Puma560 (standard DH) stated in the README.

The toolbox is not installed: its standard-DH table is transcribed here from
``roboticstoolbox/models/DH/Puma560.py`` (robotics-toolbox-python; d1 = 0.672 m is its base
height, from the mounting surface to the shoulder axis), with AKB86's lengths in place of its
own (d3 = 0.1501 for 0.15005, d4 = 0.4331 for 0.4318) so that the poses agree exactly.

The consensus set computes the same arm as the Robotics Toolbox's ``Puma560``, to 1e-9.

States are random (Hypothesis) in the toolbox's joint angles and mapped through the proved joint
mapping ``q = q_toolbox + (pi, pi, pi, 0, 0, 0)`` (``model/test_consensus.py``); velocities and
accelerations are the same in both (the joint axes point the same way), and so are torques.

Conventions, both libraries alike (each test below would fail on a sign slip):

* gravity: 9.81 m/s^2 along ``-z0`` (the toolbox's ``gravity = [0, 0, -9.81]``); ``gravload`` is
  the torque that holds the arm still, which is this library's ``gravity(q)``;
* friction: ``rne`` includes it as a torque the motors must supply, ``B G^2 qd + |G| Tc+``
  (``qd > 0``) or ``B G^2 qd + |G| Tc-`` (``qd < 0``, ``Tc- < 0``), which is this library's
  ``friction(qd)``; the toolbox's own ``friction(qd)`` is the torque friction applies to the
  joint, the negative of it;
* ``coriolis(q, qd)`` is the toolbox's particular factorisation, ``C[:, j] = (1/2) dN/dqd_j``
  of the velocity torque ``N(q, qd)``; this library's is Pinocchio's Christoffel form (the two
  differ, both give ``C qd = N``), so the toolbox's is computed here from this library's ``N``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import roboticstoolbox as rtb
from hypothesis import given, settings

from backends import BACKENDS
from puma_pin import AKB86, CONSENSUS, POSES, jacobian, link_transforms
from puma_pin.dynamics.backends import REFERENCE, make
from puma_pin.model.parameters import CONSENSUS_FRAMES, PARAMETER_SETS, TOOLBOX_PUMA560
from strategies import accelerations, angles, payload_masses, velocities

TOOLBOX = rtb.models.DH.Puma560()
OFFSET = np.array([math.pi, math.pi, math.pi, 0.0, 0.0, 0.0])
"""q = q_toolbox + OFFSET (mod 2 pi), the base axes taken the same (README): the mapping proved
below."""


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


# --- The joint-angle mapping to Corke's Robotics Toolbox Puma560 (standard DH) stated in the
# README.


PI = math.pi
TOOLBOX_DH = ((0.672, 0.0, PI / 2), (0.0, 0.4318, 0.0), (0.1501, 0.0203, -PI / 2))
TOOLBOX_DH += ((0.4331, 0.0, PI / 2), (0.0, 0.0, -PI / 2), (0.0, 0.0, 0.0))
"""(d, a, alpha) per joint, standard DH: A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)."""

RZ_PI = np.diag([-1.0, -1.0, 1.0, 1.0])


def toolbox_fkine(q: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    for theta, (d, a, alpha) in zip(q, TOOLBOX_DH, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        t = t @ np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )
    return t


@given(angles)
def test_same_pose_with_the_stated_offsets(q_toolbox: np.ndarray) -> None:
    lift = np.eye(4)
    lift[2, 3] = 0.672  # the toolbox's base is on the floor, AKB86's at the shoulder
    ours = lift @ link_transforms(q_toolbox + OFFSET, AKB86)[-1] @ RZ_PI  # flange: Rz(pi)
    np.testing.assert_allclose(ours, toolbox_fkine(q_toolbox), atol=1e-12)


def test_toolbox_qr_is_our_ready_pose_turned_half_a_turn() -> None:
    qr = np.array([0.0, PI / 2, -PI / 2, 0.0, 0.0, 0.0])
    q = (qr + OFFSET + PI) % (2 * PI) - PI
    np.testing.assert_allclose(q[1:], np.array(POSES["ready"])[1:], atol=1e-15)
    assert abs(abs(q[0]) - PI) < 1e-15  # joint 1 differs by pi: the toolbox's x0 is our -x0


# --- The consensus set computes the same arm as the Robotics Toolbox's ``Puma560``, to 1e-9.


BARE = TOOLBOX.nofriction(coulomb=True, viscous=True)
TOL = {"rtol": 0.0, "atol": 1e-9}

OURS = make(REFERENCE, CONSENSUS)
OURS_BARE = make(REFERENCE, CONSENSUS.without_friction())
ALL = {name: make(name, CONSENSUS) for name in BACKENDS}
names = pytest.mark.parametrize("name", sorted(BACKENDS))


def velocity_torque(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """N(q, qd): Coriolis and centrifugal torque of this library (no gravity, no friction)."""
    return OURS_BARE.bias_torques(q, qd) - OURS_BARE.gravity(q)


@given(angles)
def test_fkine(q_toolbox: np.ndarray) -> None:
    lift = np.eye(4)
    lift[2, 3] = TOOLBOX.links[0].d  # the toolbox's base is on the floor, ours at the shoulder
    flange = np.diag([-1.0, -1.0, 1.0, 1.0])  # its flange is ours turned half a turn about z6
    ours = lift @ link_transforms(q_toolbox + OFFSET, CONSENSUS)[-1] @ flange
    np.testing.assert_allclose(ours, TOOLBOX.fkine(q_toolbox).A, **TOL)


@given(angles)
def test_jacob0(q_toolbox: np.ndarray) -> None:
    # base frames differ by a translation only, and the flange origins coincide
    np.testing.assert_allclose(
        jacobian(q_toolbox + OFFSET, CONSENSUS), TOOLBOX.jacob0(q_toolbox), **TOL
    )


@names
@given(q_toolbox=angles, qd=velocities, qdd=accelerations)
def test_rne_with_friction(
    name: str, q_toolbox: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    want = TOOLBOX.rne(q_toolbox, qd, qdd)
    np.testing.assert_allclose(ALL[name].inverse_dynamics(q_toolbox + OFFSET, qd, qdd), want, **TOL)


@given(q_toolbox=angles, qd=velocities, qdd=accelerations)
def test_rne_python_path_too(q_toolbox: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
    # the toolbox has a C and a Python recursion; both agree with this library
    q = q_toolbox + OFFSET
    np.testing.assert_allclose(
        OURS.inverse_dynamics(q, qd, qdd), TOOLBOX.rne_python(q_toolbox, qd, qdd), **TOL
    )
    np.testing.assert_allclose(
        OURS_BARE.inverse_dynamics(q, qd, qdd), BARE.rne_python(q_toolbox, qd, qdd), **TOL
    )


@given(q_toolbox=angles, qd=velocities, qdd=accelerations)
def test_rne_without_friction(q_toolbox: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
    ours = OURS_BARE.inverse_dynamics(q_toolbox + OFFSET, qd, qdd)
    np.testing.assert_allclose(ours, BARE.rne(q_toolbox, qd, qdd), **TOL)


@given(qd=velocities)
def test_friction_and_its_sign_convention(qd: np.ndarray) -> None:
    np.testing.assert_allclose(OURS.friction(qd), -TOOLBOX.friction(qd), **TOL)
    q = np.zeros(6)
    np.testing.assert_allclose(OURS.friction(qd), TOOLBOX.rne(q, qd, q) - BARE.rne(q, qd, q), **TOL)
    assert float(OURS.friction(qd) @ qd) >= 0.0  # friction takes energy out, never in


def test_coulomb_levels_follow_the_toolbox_link_order_tc_plus_then_minus() -> None:
    # joint 1 moving forward: the toolbox uses Tc[0] = 0.395 (at the motor), so Tc is
    # [Tc+, Tc-] as its Link class documents, not "[-, +]" as the Puma560 comment says
    g = abs(TOOLBOX.links[0].G)
    for sign, level in ((1.0, 0.395), (-1.0, -0.435)):
        qd = np.array([sign * 1e-9, 0, 0, 0, 0, 0])
        tau = TOOLBOX.rne(np.zeros(6), qd, np.zeros(6)) - BARE.rne(np.zeros(6), qd, np.zeros(6))
        assert tau[0] == pytest.approx(g * level, rel=1e-6)
        assert OURS.friction(qd)[0] == pytest.approx(g * level, rel=1e-6)


@names
@settings(max_examples=50)
@given(angles)
def test_inertia(name: str, q_toolbox: np.ndarray) -> None:
    np.testing.assert_allclose(
        ALL[name].mass_matrix(q_toolbox + OFFSET), TOOLBOX.inertia(q_toolbox), **TOL
    )


@names
@given(angles)
def test_gravload(name: str, q_toolbox: np.ndarray) -> None:
    np.testing.assert_allclose(
        ALL[name].gravity(q_toolbox + OFFSET), TOOLBOX.gravload(q_toolbox), **TOL
    )


@settings(max_examples=30)
@given(q_toolbox=angles, qd=velocities)
def test_coriolis(q_toolbox: np.ndarray, qd: np.ndarray) -> None:
    q = q_toolbox + OFFSET
    theirs = TOOLBOX.coriolis(q_toolbox, qd)
    # N is quadratic in qd: (N(qd + e) - N(qd - e)) / 4 = (1/2) dN/dqd along e, exactly
    ours = np.column_stack(
        [(velocity_torque(q, qd + e) - velocity_torque(q, qd - e)) / 4.0 for e in np.eye(6)]
    )
    np.testing.assert_allclose(ours, theirs, **TOL)
    np.testing.assert_allclose(theirs @ qd, velocity_torque(q, qd), **TOL)
    # and both factorisations give the same torque
    np.testing.assert_allclose(OURS.coriolis_matrix(q, qd) @ qd, theirs @ qd, **TOL)  # type: ignore[attr-defined]


@settings(max_examples=20)
@given(q_toolbox=angles, qd=velocities, qdd=accelerations, m=payload_masses)
def test_payload(q_toolbox: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float) -> None:
    # the toolbox's payload(m, p) (a point mass at p in its frame 6) is with_payload(m, com) with
    # p moved to our frame 6; a first payload is replaced, not added to, and its C recursion's
    # cache is refreshed (earlier releases had bugs in both)
    tb = rtb.models.DH.Puma560()
    tb.rne(q_toolbox, qd, qdd)  # the C recursion's cache, before the payload
    p = np.array([0.01, -0.02, 0.05])
    tb.payload(5.0, -p)
    tb.payload(m, p)
    rot, origin = (np.array(x) for x in CONSENSUS_FRAMES[5])
    ours = make(REFERENCE, CONSENSUS.with_payload(m, com=origin + rot @ p))
    want = ours.inverse_dynamics(q_toolbox + OFFSET, qd, qdd)
    np.testing.assert_allclose(want, tb.rne(q_toolbox, qd, qdd), **TOL)
    np.testing.assert_allclose(want, tb.rne_python(q_toolbox, qd, qdd), **TOL)
