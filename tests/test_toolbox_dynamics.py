"""The consensus set computes the same arm as the Robotics Toolbox's ``Puma560``, to 1e-9.

States are random (Hypothesis) in the toolbox's joint angles and mapped through the proved joint
mapping ``q = q_toolbox + (pi, pi, pi, 0, 0, 0)`` (``test_toolbox_mapping.py``); velocities and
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
from conftest import accelerations, angles, payload_masses, velocities
from puma_pin import CONSENSUS, jacobian, link_transforms
from puma_pin.dynamics.backends import REFERENCE, make
from puma_pin.model.parameters import CONSENSUS_FRAMES

TOOLBOX = rtb.models.DH.Puma560()
BARE = TOOLBOX.nofriction(coulomb=True, viscous=True)
OFFSET = np.array([math.pi, math.pi, math.pi, 0.0, 0.0, 0.0])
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
