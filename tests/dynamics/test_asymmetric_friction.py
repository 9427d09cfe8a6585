"""Asymmetric Coulomb friction: a (negative, positive) level pair per joint, in the parameter set,
every backend (single and batch), the regressor, the kernels' parameter tables and the exports.

The symmetric case is untouched (its own tests); here a pair ``(c, c)`` is also proved to give
the symmetric model's numbers bit for bit, on every backend.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given

from arms import VISCOUS
from backends import BACKENDS
from puma_pin import AKB86, ExplicitDynamics, LinearInParameters, PinocchioDynamics
from puma_pin.dynamics.arms import Arms
from puma_pin.dynamics.backends import make
from puma_pin.dynamics.explicit import PARAMETER_NAMES, PARAMETER_NAMES_ASYMMETRIC
from puma_pin.dynamics.interface import friction_names, friction_torque
from puma_pin.model.mjcf import mjcf_string
from puma_pin.model.urdf import urdf_string
from strategies import accelerations, angles, velocities

# Every level differs from every other (between joints, directions and kinds), so a swap of the
# two directions, of two joints, or of viscous and Coulomb changes the torques.
NEG = np.array([0.9, 1.7, 0.6, 0.13, 0.21, 0.08])
POS = np.array([0.5, 2.3, 0.35, 0.19, 0.07, 0.15])
PAIRS = np.column_stack([NEG, POS])
ARM = AKB86.with_payload(0.7).with_friction(VISCOUS, PAIRS)
ALL = {name: make(name, ARM) for name in BACKENDS}
names = pytest.mark.parametrize("name", sorted(BACKENDS))
linear = pytest.mark.parametrize("name", ["explicit", "pinocchio"])

MIXED = np.array([1.3, -0.4, 0.0, -2.0, 0.6, -1e-300])
"""Both directions and rest, on different joints."""


def expected(qd: np.ndarray) -> np.ndarray:
    """The friction law written out: ``v qd + pos`` moving forward, ``v qd - neg`` backward."""
    out = VISCOUS * qd
    out = out + np.where(qd > 0, POS, 0.0) - np.where(qd < 0, NEG, 0.0)
    return out


# ---- the parameter set ---------------------------------------------------------------------------
def test_the_set_holds_the_pairs_and_refuses_to_pass_them_off_as_symmetric() -> None:
    assert ARM.asymmetric_friction and not AKB86.asymmetric_friction
    assert ARM.coulomb_neg.tolist() == NEG.tolist()
    assert ARM.coulomb_pos.tolist() == POS.tolist()
    assert ARM.links[1].coulomb == (1.7, 2.3)
    with pytest.raises(ValueError, match="asymmetric Coulomb friction"):
        _ = ARM.coulomb
    assert ARM.has_friction
    # a symmetric set reads the same through both views
    sym = AKB86.with_friction(VISCOUS, NEG)
    assert sym.coulomb.tolist() == sym.coulomb_neg.tolist() == sym.coulomb_pos.tolist()
    assert not ARM.without_friction().has_friction
    assert not ARM.without_friction().asymmetric_friction


def test_pairs_are_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"^Link\.coulomb must be levels >= 0"):
        replace(AKB86.links[0], coulomb=(0.1, -0.2))
    with pytest.raises(ValueError, match=r"^Link\.coulomb must have shape \(2,\)"):
        replace(AKB86.links[0], coulomb=(0.1, 0.2, 0.3))
    with pytest.raises(ValueError, match=r"^Link\.coulomb must be finite"):
        replace(AKB86.links[0], coulomb=[0.1, np.nan])
    with pytest.raises(ValueError, match=r"^coulomb must have shape \(6, 2\)"):
        AKB86.with_friction(VISCOUS, np.ones((5, 2)))
    assert replace(AKB86.links[0], coulomb=np.array([0.1, 0.2])).coulomb == (0.1, 0.2)


def test_the_table_shows_both_levels() -> None:
    text = str(ARM)
    assert "Coulomb (-, +)" in text and "1.7, 2.3" in text
    assert "Coulomb (-, +)" not in str(AKB86)


# ---- every backend ---------------------------------------------------------------------
@names
@given(qd=velocities)
@example(qd=MIXED)
def test_friction_law_on_every_backend(name: str, qd: np.ndarray) -> None:
    dyn = ALL[name]
    np.testing.assert_allclose(dyn.friction(qd), expected(qd), rtol=1e-15, atol=0)
    # power: friction never feeds energy in (each level >= 0 opposes its direction)
    assert float(dyn.friction(qd) @ qd) >= 0.0


@names
@given(q=angles, qd=velocities, qdd=accelerations)
@example(q=np.linspace(-1, 1, 6), qd=MIXED, qdd=np.ones(6))
def test_friction_adds_on_the_torque_side_single_and_batch(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    dyn = ALL[name]
    bare = make(name, ARM.without_friction())
    tau = dyn.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(
        tau - bare.inverse_dynamics(q, qd, qdd), expected(qd), rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(
        dyn.bias_torques(q, qd) - bare.bias_torques(q, qd), expected(qd), rtol=1e-9, atol=1e-9
    )
    np.testing.assert_allclose(dyn.forward_dynamics(q, qd, tau), qdd, rtol=1e-7, atol=1e-7)
    rows = np.array([q, q[::-1]]), np.array([qd, -qd]), np.array([qdd, qdd])
    batch = dyn.inverse_dynamics_batch(*rows)
    for k in range(2):
        np.testing.assert_array_equal(batch[k], dyn.inverse_dynamics(*(r[k] for r in rows)))
    np.testing.assert_allclose(
        dyn.forward_dynamics_batch(rows[0], rows[1], batch), rows[2], rtol=1e-7, atol=1e-7
    )


@names
@given(q=angles, qd=velocities, qdd=accelerations)
@example(q=np.zeros(6), qd=MIXED, qdd=np.zeros(6))
def test_an_equal_pair_is_the_symmetric_model_bit_for_bit(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    sym = make(name, AKB86.with_friction(VISCOUS, NEG))
    pair = make(name, AKB86.with_friction(VISCOUS, np.column_stack([NEG, NEG])))
    np.testing.assert_array_equal(pair.friction(qd), sym.friction(qd))
    np.testing.assert_array_equal(
        pair.inverse_dynamics(q, qd, qdd), sym.inverse_dynamics(q, qd, qdd)
    )
    np.testing.assert_array_equal(pair.bias_torques(q, qd), sym.bias_torques(q, qd))


def test_friction_torque_with_and_without_negative_levels() -> None:
    v, c = np.array([0.1, 0.1, 0.1]), np.array([0.5, 0.5, 0.5])
    qd = np.array([-2.0, 0.0, 2.0])
    np.testing.assert_array_equal(friction_torque(v, c, qd), [-0.7, 0.0, 0.7])
    np.testing.assert_array_equal(
        friction_torque(v, c, qd, np.array([0.3, 0.3, 0.3])), [-0.5, 0.0, 0.7]
    )
    # broadcasting over (N, n) rows with per-row levels
    rows = friction_torque(v, np.array([c, 2 * c]), np.array([qd, qd]), np.array([c, 3 * c]))
    np.testing.assert_allclose(rows, [[-0.7, 0.0, 0.7], [-1.7, 0.0, 1.2]])


# ---- linear in the parameters ------------------------------------------------------------------
def test_parameter_names() -> None:
    assert friction_names(2, asymmetric=True) == (
        "viscous1",
        "viscous2",
        "coulomb_neg1",
        "coulomb_neg2",
        "coulomb_pos1",
        "coulomb_pos2",
    )
    assert ALL["explicit"].parameter_names == PARAMETER_NAMES_ASYMMETRIC  # type: ignore[attr-defined]
    assert len(PARAMETER_NAMES_ASYMMETRIC) == len(PARAMETER_NAMES) + 6
    assert make("explicit").parameter_names == PARAMETER_NAMES  # type: ignore[attr-defined]
    pin_names = ALL["pinocchio"].parameter_names  # type: ignore[attr-defined]
    assert pin_names[-18:] == friction_names(6, asymmetric=True)
    assert "coulomb1" not in pin_names and "coulomb1" in make("pinocchio").parameter_names  # type: ignore[attr-defined]


@linear
@given(q=angles, qd=velocities, qdd=accelerations)
@example(q=np.zeros(6), qd=MIXED, qdd=np.ones(6))
def test_regressor_times_parameters_is_the_torque(
    name: str, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> None:
    dyn = ALL[name]
    assert isinstance(dyn, LinearInParameters)
    theta = dyn.parameters()
    named = dict(zip(dyn.parameter_names, theta, strict=True))
    assert [named[f"coulomb_neg{i}"] for i in range(1, 7)] == NEG.tolist()
    assert [named[f"coulomb_pos{i}"] for i in range(1, 7)] == POS.tolist()
    y = dyn.regressor(q, qd, qdd)
    np.testing.assert_allclose(y @ theta, dyn.inverse_dynamics(q, qd, qdd), rtol=1e-9, atol=1e-9)
    want = ["coulomb_neg2", "coulomb_pos2", "coulomb_neg4", "coulomb_pos6", "viscous3", "Im1"]
    idx = [dyn.parameter_names.index(p) for p in want]
    np.testing.assert_array_equal(dyn.regressor_columns(q, qd, qdd, want), y[:, idx])
    col = dyn.regressor_columns(q, qd, qdd, ["coulomb_neg4", "coulomb_pos4"])
    np.testing.assert_array_equal(col[3], [-float(qd[3] < 0), float(qd[3] > 0)])


@linear
def test_with_parameters_keeps_the_asymmetric_friction(name: str) -> None:
    dyn = ALL[name]
    assert isinstance(dyn, LinearInParameters)
    theta = dyn.parameters()
    theta[dyn.parameter_names.index("coulomb_neg2")] = 4.0
    other = dyn.with_parameters(theta)
    q = np.linspace(-1, 1, 6)
    qd = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 0.0])
    diff = other.inverse_dynamics(q, qd, qd) - dyn.inverse_dynamics(q, qd, qd)
    np.testing.assert_allclose(diff, [0.0, -(4.0 - 1.7), 0, 0, 0, 0], atol=1e-9)
    np.testing.assert_array_equal(other.parameters(), theta)
    with pytest.raises(ValueError, match=r"theta must have shape"):
        dyn.with_parameters(theta[:-6])


@linear
def test_kernel_parameter_table_and_set_parameters(name: str) -> None:
    dyn = ALL[name]
    assert isinstance(dyn, LinearInParameters)
    k = dyn.unchecked.fork()  # type: ignore[attr-defined]
    np.testing.assert_array_equal(k.parameter_table()[0], dyn.parameters())
    j = dyn.parameter_names.index("coulomb_pos3")
    k.set_parameters([j], np.array([9.0]))
    qd = np.array([0.0, 0.0, 1.0, 0.0, 0.0, -1.0])
    assert k.friction(qd)[2] == pytest.approx(VISCOUS[2] + 9.0)
    assert k.friction(qd)[5] == pytest.approx(-VISCOUS[5] - NEG[5])
    assert dyn.friction(qd)[2] == pytest.approx(VISCOUS[2] + POS[2])  # the original unchanged
    with pytest.raises(ValueError, match="asymmetric Coulomb friction: read coulomb_neg"):
        _ = k.coulomb


def test_explicit_arms_merge_with_asymmetric_friction() -> None:
    # a batch of arms with their own levels evaluates row i as arm i's single call
    arms = [ExplicitDynamics.from_parameters(ARM, compiled=False)]
    arms.append(
        ExplicitDynamics.from_parameters(
            AKB86.with_friction(VISCOUS[::-1], PAIRS[::-1]), compiled=False
        )
    )
    kernels = [a.unchecked for a in arms] * 12  # 24 arms: the merged NumPy path
    merged = Arms(kernels)
    assert merged._merged is not None
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-2, 2, (24, 6)) for _ in range(3))
    got = merged.inverse_dynamics(q, qd, qdd)
    for i, k in enumerate(kernels):
        np.testing.assert_allclose(got[i], k.inverse_dynamics(q[i], qd[i], qdd[i]), rtol=1e-13)
    np.testing.assert_array_equal(merged.parameters()[0], arms[0].parameters())


def test_compiled_path_equals_numpy_with_asymmetric_friction() -> None:
    slow = ExplicitDynamics.from_parameters(ARM, compiled=False)
    fast = ExplicitDynamics.from_parameters(ARM, compiled=True)
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (8, 6)) for _ in range(3))
    qd[0] = MIXED
    np.testing.assert_array_equal(
        fast.inverse_dynamics_batch(q, qd, qdd), slow.inverse_dynamics_batch(q, qd, qdd)
    )
    np.testing.assert_array_equal(fast.bias_torques(q[0], qd[0]), slow.bias_torques(q[0], qd[0]))
    tau = slow.inverse_dynamics_batch(q, qd, qdd)
    np.testing.assert_allclose(fast.forward_dynamics_batch(q, qd, tau), qdd, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fast.forward_dynamics(q[0], qd[0], tau[0]), qdd[0], rtol=1e-9)


# ---- the exports -------------------------------------------------------------------------
def test_urdf_and_mjcf_carry_the_mean_level_and_say_so() -> None:
    text = urdf_string(ARM)
    assert 'friction="2.0"' in text  # joint 2: (1.7 + 2.3) / 2
    assert "Coulomb friction asymmetric: 1.7 N m for qd < 0, 2.3 N m for qd > 0" in text
    model = pin.buildModelFromXML(text)
    assert model.friction[1] == pytest.approx(2.0)
    xml = mjcf_string(ARM.physical())
    assert 'frictionloss="2.0"' in xml and "for qd < 0" in xml
    assert "asymmetric" not in urdf_string(AKB86) and "<!-- Coulomb" not in mjcf_string(
        AKB86.physical()
    )


def test_pinocchio_model_source_takes_negative_levels() -> None:
    model = PinocchioDynamics().model
    dyn = PinocchioDynamics(model, VISCOUS, POS, coulomb_neg=NEG)
    np.testing.assert_allclose(dyn.friction(MIXED), expected(MIXED), rtol=1e-15)
    with pytest.raises(ValueError, match="pass neither"):
        PinocchioDynamics(AKB86, coulomb_neg=NEG)


@pytest.mark.parametrize(
    "bad", ["0.1", np.full(6, np.nan), np.ones(5), np.ones((2, 6, 1)), None.__class__, 1j]
)
def test_negative_levels_are_refused_by_name(bad: object) -> None:
    c = ExplicitDynamics.from_parameters(AKB86).constants
    assert c is not None
    model = PinocchioDynamics().model
    for build in (
        lambda: ExplicitDynamics(c, VISCOUS, POS, coulomb_neg=bad),  # type: ignore[arg-type]
        lambda: PinocchioDynamics(model, VISCOUS, POS, coulomb_neg=bad),  # type: ignore[arg-type]
    ):
        with pytest.raises((TypeError, ValueError), match="coulomb_neg"):
            build()
