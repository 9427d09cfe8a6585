"""Identification (puma_pin.identify): base parameters, exciting paths, data, estimates.

Identification with large Coulomb friction: the equations near velocity reversals.

A UR5 whose Coulomb friction (5 N m) outweighs its wrist's inertia sticks at each velocity
reversal: the friction there is not ``coulomb sign(qd)``, and the decimation filter smears the
``sign qd`` column's step besides. Before these equations were dropped, cross-validation
RMS / noise reached ~8 on joints 4-6; the test below measures both.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from experiments import Experiment
from puma_pin import AKB86, PinocchioDynamics, thesis_path
from puma_pin.dynamics.pinocchio_backend import example_robot_urdf
from puma_pin.identify import (
    BaseParameters,
    base_parameters,
    optimise_excitation,
    random_states,
    stacked_regressor,
)
from puma_pin.identify.data import (
    REVERSAL_SPEED,
    Measurements,
    decimate,
    decimation_rows,
    filter_measurements,
    load_measurements,
    near_reversal,
    simulate_measurements,
)
from puma_pin.identify.estimate import (
    consistent,
    link_blocks,
    log_cholesky,
    observation,
    ols,
    pseudo_inertia,
    theta_from_log_cholesky,
    wls,
)
from puma_pin.identify.excitation import FourierPath, Limits, condition_number
from puma_pin.identify.pipeline import Settings, identify
from puma_pin.identify.validate import cross_validate, predict

L1 = 0.7
"""Length of the planar arm's first link, m (joint 2 sits at x = L1 in link 1's frame)."""

PLANAR_URDF = f"""<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="0.3 0.02 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.06"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.25 -0.01 0"/><mass value="1.5"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.035"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
</robot>
"""


def planar_arm() -> PinocchioDynamics:
    """Two links turning about parallel z axes in the vertical x-y plane (gravity along -y),
    with motor inertias and friction on both joints."""
    model = pin.buildModelFromXML(PLANAR_URDF)
    model.gravity = pin.Motion(np.array([0.0, -9.81, 0.0, 0.0, 0.0, 0.0]))
    model.armature = np.array([0.3, 0.2])
    return PinocchioDynamics(model, viscous=[0.5, 0.4], coulomb=[0.2, 0.1])


def _rank_svd(w: np.ndarray) -> int:
    s = np.linalg.svd(w / np.linalg.norm(w, axis=0).clip(1e-300), compute_uv=False)
    return int(np.sum(s > 1e-8 * s[0]))


# --------------------------------------------------------------------------------------------
# 1. Base parameters
# --------------------------------------------------------------------------------------------
def test_planar_arm_combinations_are_the_hand_derived_ones() -> None:
    """The 2-link planar arm's base parameters, derived by hand.

    Link i's standard parameters are about its joint frame's origin O_i, in that frame; O_2 is
    at distance L1 on link 1's x axis, both joints turn about z, gravity lies in the x-y plane.
    Rotation only about z: no XX, YY, XY, XZ, YZ appears, and MZ (along the axes) does not
    either; m1 (at O_1, on the fixed axis) does nothing. Link 2's mass enters only through the
    motion of O_2: kinetic energy ``0.5 m2 L1^2 qd1^2`` (the same regressor column as ZZ1: the
    torque ``qdd1`` on joint 1) and potential energy ``m2 g . O_2`` (L1 times MX1's column);
    the motor inertia of joint 1 acts as ``Im1 qdd1``, ZZ1's column again. So (Khalil &
    Dombre, *Modeling, Identification and Control of Robots*, 2002, sec. 12.4's planar example):

    ``ZZ1R = ZZ1 + Im1 + L1^2 m2``, ``MX1R = MX1 + L1 m2``, ``MY1``, ``ZZ2``, ``MX2``, ``MY2``,
    ``Im2`` (joint 2's column ``(0, qdd2)`` is not ZZ2's ``(qdd1 + qdd2)(1, 1)``), and the four
    friction coefficients: 11 base parameters.
    """
    bp = base_parameters(planar_arm(), states=30)
    expected = {
        "ZZ1": {"ZZ1": 1.0, "Im1": 1.0, "m2": L1**2},
        "MX1": {"MX1": 1.0, "m2": L1},
        "MY1": {"MY1": 1.0},
        "ZZ2": {"ZZ2": 1.0},
        "MX2": {"MX2": 1.0},
        "MY2": {"MY2": 1.0},
        "Im2": {"Im2": 1.0},
        **{f: {f: 1.0} for f in ("viscous1", "viscous2", "coulomb1", "coulomb2")},
    }
    got = {}
    for row, j in zip(bp.matrix, bp.independent, strict=True):
        got[bp.standard_names[j]] = {
            bp.standard_names[k]: float(c) for k, c in enumerate(row) if c != 0.0
        }
    assert got.keys() == expected.keys()
    for key, combo in expected.items():
        assert got[key].keys() == combo.keys(), key
        for name, c in combo.items():
            assert got[key][name] == pytest.approx(c, rel=1e-12), (key, name)
    named = dict(zip(bp.labels, bp.names, strict=True))
    assert named["ZZ1R"] == "ZZ1 + 0.49 m2 + Im1"
    assert named["MX1R"] == "MX1 + 0.7 m2"
    assert named["MY1"] == "MY1"


@pytest.mark.parametrize("rigid_only", [False, True])
def test_puma_count_agrees_with_an_svd_rank_on_other_states(rigid_only: bool) -> None:
    dyn = PinocchioDynamics(AKB86.with_thesis_friction())
    rigid = [m for m in dyn.parameter_names if not m.startswith(("Im", "viscous", "coulomb"))]
    bp = base_parameters(dyn, seed=1, subset=rigid if rigid_only else None)
    cols = [dyn.parameter_names.index(m) for m in bp.standard_names]
    w = stacked_regressor(dyn, *random_states(6, 80, seed=99))[:, cols]
    assert bp.count == _rank_svd(w)
    assert bp.count == (36 if rigid_only else 52)  # Gautier & Khalil's 36, + Im3..6 + 12 friction
    assert len(bp.independent) + len(bp.dependent) + len(bp.zero) == len(bp.standard_names)


@pytest.mark.parametrize("which", ["puma", "ur5", "planar"])
def test_base_regressor_times_base_parameters_is_the_torque(which: str) -> None:
    if which == "puma":
        dyn = PinocchioDynamics(AKB86.with_thesis_friction())
    elif which == "ur5":
        dyn = PinocchioDynamics.from_urdf(
            example_robot_urdf(), armature=[0.1] * 6, viscous=[1.0] * 6, coulomb=[0.5] * 6
        )
    else:
        dyn = planar_arm()
    bp = base_parameters(dyn)
    q, qd, qdd = random_states(dyn.n, 40, seed=7)
    tau = dyn.inverse_dynamics_batch(q, qd, qdd).ravel()
    w = stacked_regressor(dyn, q, qd, qdd)
    assert bp.count == _rank_svd(w)
    err = np.abs(bp.reduce(w) @ bp.of(dyn.parameters()) - tau)
    assert err.max() <= 1e-10 * np.abs(tau).max()


def test_base_parameters_refuse_bad_input_by_name() -> None:
    dyn = planar_arm()
    with pytest.raises(TypeError, match="model must be a LinearInParameters"):
        base_parameters(object())
    with pytest.raises(ValueError, match="rtol"):
        base_parameters(dyn, rtol=2.0)
    with pytest.raises(ValueError, match="states"):
        base_parameters(dyn, states=1)
    with pytest.raises(ValueError, match="subset"):
        base_parameters(dyn, subset=["ZZ1", "nope"])
    with pytest.raises(ValueError, match="theta"):
        base_parameters(dyn).of([1.0, 2.0])


# --------------------------------------------------------------------------------------------
# 2. Exciting trajectories
# --------------------------------------------------------------------------------------------
def test_fourier_path_derivatives_and_rest_at_the_ends() -> None:
    rng = np.random.default_rng(3)
    path = FourierPath.at_rest(4.0, [0.2, -0.1], rng.normal(size=(2, 3)), rng.normal(size=(2, 3)))
    t = np.linspace(0.1, 3.9, 50)
    h = 1e-6
    _, qd, qdd = path.evaluate(t)
    qp, qdp, _ = path.evaluate(t + h)
    qm, qdm, _ = path.evaluate(t - h)
    assert np.allclose((qp - qm) / (2 * h), qd, atol=1e-7)
    assert np.allclose((qdp - qdm) / (2 * h), qdd, atol=1e-6)
    for at in (0.0, path.duration):
        q0, qd0, qdd0 = path.evaluate([at])
        assert np.allclose(q0, [0.2, -0.1], atol=1e-12)
        assert np.allclose(qd0, 0.0, atol=1e-12) and np.allclose(qdd0, 0.0, atol=1e-12)
    q_late, qd_late, _ = path.evaluate([path.duration + 1.0])
    assert np.allclose(q_late, [0.2, -0.1]) and np.all(qd_late == 0.0)


def test_optimised_path_excites_ten_times_better_than_the_thesis_quintic_within_limits() -> None:
    dyn = PinocchioDynamics(AKB86.with_thesis_friction())
    bp = base_parameters(dyn)
    lim = Limits.default(dyn, speed=1.5, acceleration=6.0)
    path = optimise_excitation(dyn, bp, lim, period=8.0, harmonics=3, samples=30, maxiter=6)
    optimised = condition_number(dyn, bp, path)
    quintic = condition_number(dyn, bp, thesis_path())
    assert 10.0 * optimised <= quintic
    assert optimised < 1e4  # every base parameter excited, not merely less degenerate
    q, qd, qdd = path.evaluate(np.linspace(0.0, path.duration, 4001))
    slack = 1e-6
    assert np.all(q >= lim.q_min - slack) and np.all(q <= lim.q_max + slack)
    assert np.all(np.abs(qd) <= lim.qd_max + slack)
    assert np.all(np.abs(qdd) <= lim.qdd_max + slack)


def test_excitation_refuses_bad_input_by_name() -> None:
    dyn = planar_arm()
    with pytest.raises(ValueError, match="harmonics"):
        optimise_excitation(dyn, harmonics=1)
    with pytest.raises(ValueError, match="limits has 1 joints"):
        optimise_excitation(dyn, limits=Limits([-1.0], [1.0], [1.0], [1.0]))
    with pytest.raises(ValueError, match=r"Limits\.q_max must exceed"):
        Limits([0.0, 0.0], [1.0, -1.0], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"Limits\.qd_max"):
        Limits([0.0], [1.0], [0.0], [1.0])
    with pytest.raises(ValueError, match="b must have the shape"):
        FourierPath(1.0, [0.0], [[1.0, 2.0]], [[1.0]])


# --------------------------------------------------------------------------------------------
# 3-5. Data, estimates, validation (simulated data with a known truth)
# --------------------------------------------------------------------------------------------
FACTOR = 50
"""Decimation: 1 kHz to 20 Hz, the decimation filter at 8 Hz."""


def _relative_error(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """|estimate - truth| / |truth|, a truth of exactly zero (an off-diagonal inertia of AKB86)
    measured against the largest parameter instead."""
    big = np.abs(truth).max()
    scale = np.where(np.abs(truth) > 1e-9 * big, np.abs(truth), big)
    out: np.ndarray = np.abs(estimate - truth) / scale
    return out


def test_noise_free_data_recover_the_base_parameters(puma: Experiment) -> None:
    truth = puma.base.of(puma.plant.parameters())
    w, y = observation(puma.plant, puma.base, puma.exact, FACTOR)
    for est in (ols(w, y, 6), wls(w, y, 6)):
        assert _relative_error(est.values, truth).max() <= 1e-6, est.method


def test_realistic_noise_truth_within_three_sigma(puma: Experiment) -> None:
    """WLS's standard deviations are those of the noise (each joint weighted by its own), so
    the truth lies within 3 of them; OLS pools one residual variance over joints whose noise
    differs 100-fold, so its are only roughly right (checked on average)."""
    truth = puma.base.of(puma.plant.parameters())
    filtered = filter_measurements(puma.measured, cutoff=20.0)
    w, y = observation(puma.plant, puma.base, filtered, FACTOR)
    weighted = wls(w, y, 6)
    z = (weighted.values - truth) / weighted.std
    well = weighted.well_identified
    assert well.sum() >= 15
    assert np.all(np.abs(z[well]) <= 3.0), z[well]
    for est in (ols(w, y, 6), weighted):
        z = (est.values - truth) / est.std
        assert np.sqrt(np.mean(z**2)) <= 1.5, est.method


def test_consistent_estimate_is_physical_and_predicts_like_wls(puma: Experiment) -> None:
    filtered = filter_measurements(puma.measured, cutoff=20.0)
    w, y = observation(puma.plant, puma.base, filtered, FACTOR)
    weighted = wls(w, y, 6)
    # the prior is AKB86 as published: a massless link 1, link 3 breaking the triangle inequality
    est = consistent(puma.plant, puma.base, w, y, weighted.sigma, prior=puma.model.parameters())
    assert est.theta is not None
    blocks = link_blocks(puma.base.standard_names)
    assert len(blocks) == 6
    for b in blocks:
        assert np.linalg.eigvalsh(pseudo_inertia(est.theta[b])).min() > 0.0
    names = puma.base.standard_names
    assert all(est.theta[i] >= 0.0 for i, m in enumerate(names) if m[:2] in ("Im", "vi", "co"))
    for method, p in predict(puma.plant, puma.base, [weighted, est], puma.fresh).items():
        assert p.ratio is not None and np.all(p.ratio <= 1.2), (method, p.ratio)
    single = cross_validate(puma.plant, puma.base, weighted, puma.fresh, factor=FACTOR)
    assert single.ratio is not None and single.rms.shape == (6,)


def test_log_cholesky_round_trip() -> None:
    rng = np.random.default_rng(2)
    for _ in range(5):
        x = rng.normal(size=10)
        pi = theta_from_log_cholesky(x)
        assert np.linalg.eigvalsh(pseudo_inertia(pi)).min() > 0
        assert np.allclose(log_cholesky(pi, floor=0.0), x, atol=1e-9)


def test_ur5_pipeline_recovers_the_simulated_truth() -> None:
    urdf = example_robot_urdf()
    plant = PinocchioDynamics.from_urdf(
        urdf, armature=[0.3] * 6, viscous=[2.0] * 6, coulomb=[1.0] * 6
    )
    model = PinocchioDynamics.from_urdf(urdf)
    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp, period=4.0, harmonics=3, samples=30, maxiter=4)
    _, exact = simulate_measurements(plant, model, path)
    w, y = observation(plant, bp, exact, FACTOR)
    est = ols(w, y, 6)
    assert _relative_error(est.values, bp.of(plant.parameters())).max() <= 1e-6
    sure = consistent(plant, bp, w, y, np.ones(6))
    assert sure.theta is not None
    for b in link_blocks(bp.standard_names):
        assert np.linalg.eigvalsh(pseudo_inertia(sure.theta[b])).min() > 0.0


def test_filtering_recovers_velocity_and_acceleration() -> None:
    t = np.arange(0.0, 4.0, 0.001)
    q = np.column_stack([np.sin(2 * t), 0.5 * np.cos(3 * t)])
    meas = Measurements(t, 1e-4 * np.round(q / 1e-4), np.zeros_like(q))
    f = filter_measurements(meas, cutoff=20.0)
    assert f.qd is not None and f.qdd is not None
    qd = np.column_stack([2 * np.cos(2 * f.t), -1.5 * np.sin(3 * f.t)])
    qdd = np.column_stack([-4 * np.sin(2 * f.t), -4.5 * np.cos(3 * f.t)])
    assert np.abs(f.qd - qd).max() < 0.01
    assert np.abs(decimate(f.qdd - qdd, f.dt, FACTOR)).max() < 0.02


def test_load_csv_and_npz(tmp_path: Path) -> None:
    t = np.arange(5) * 0.01
    q = np.arange(10.0).reshape(5, 2)
    tau = -q
    lines = ["t,q1,q2,tau1,tau2"] + [
        ",".join(f"{v:.17g}" for v in (t[k], *q[k], *tau[k])) for k in range(5)
    ]
    (tmp_path / "d.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    got = load_measurements(tmp_path / "d.csv")
    assert np.array_equal(got.t, t) and np.array_equal(got.q, q) and np.array_equal(got.tau, tau)
    assert not got.complete
    Measurements(t, q, tau, q, q).save(tmp_path / "d.npz")
    back = load_measurements(tmp_path / "d.npz")
    assert back.qd is not None and np.array_equal(back.qd, q)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.01,0,abc,0,0\n0.02,0,0,0,0\n", "column q2, row 2"),
        ("t,q1,q2,tau1\n0,0,0,0\n0.01,0,0,0\n0.02,0,0,0\n", "column tau2"),
        ("t,q1,tau1\n0,0,0\n0.01,0,0\n0.01,0,0\n", "column t, row 2"),
        ("t,q1,tau1\n0,0,0\n0.01,0,nan\n0.02,0,0\n", "column tau1, row 2"),
        ("q1,tau1\n0,0\n", "column t is missing"),
        ("t,q1,q3,tau1\n0,0,0,0\n", "column q2 is missing"),
        ("t,q1,tau1\n0,0,0\n0.01,0\n", "row 2"),
    ],
)
def test_bad_data_refused_by_column_and_row(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match=message):
        load_measurements(path)


def test_bad_arrays_refused_by_name(tmp_path: Path) -> None:
    t = np.arange(4) * 0.01
    q = np.zeros((4, 2))
    bad = q.copy()
    bad[2, 1] = np.inf
    with pytest.raises(ValueError, match="column q2, row 2"):
        Measurements(t, bad, q)
    with pytest.raises(ValueError, match="tau must have shape"):
        Measurements(t, q, q[:, :1])
    np.savez(tmp_path / "x.npz", t=t, q=q)
    with pytest.raises(ValueError, match="no array 'tau'"):
        load_measurements(tmp_path / "x.npz")
    (tmp_path / "x.json").write_text("{}", encoding="utf-8")
    with pytest.raises(ValueError, match=r"must be a \.csv or \.npz"):
        load_measurements(tmp_path / "x.json")
    with pytest.raises(ValueError, match="is not a file"):
        load_measurements(tmp_path / "none.csv")


def test_pipeline_refuses_bad_settings_and_arguments_by_name() -> None:
    with pytest.raises(ValueError, match=r"Settings\.period"):
        Settings(period=0.0)
    with pytest.raises(ValueError, match=r"Settings\.harmonics"):
        Settings(harmonics=1)
    with pytest.raises(ValueError, match=r"Settings\.torque_noise"):
        Settings(torque_noise=-1.0)
    dyn = planar_arm()
    with pytest.raises(ValueError, match="either data"):
        identify(dyn)
    with pytest.raises(TypeError, match="model must be"):
        identify(object(), plant=dyn)


# --- Identification with large Coulomb friction: the equations near velocity reversals.


STICKY_FACTOR = 50
COULOMB = 5.0
"""N m on every joint: 17 times the wrist's inertial torque on the path (0.3 kg m^2 armature
at ~1 rad/s^2)."""


@dataclass
class Sticky:
    plant: PinocchioDynamics
    base: BaseParameters
    measured: Measurements
    fresh: Measurements


@pytest.fixture(scope="module")
def sticky() -> Sticky:
    """The UR5 with armature, viscous and large Coulomb friction as the plant; computed torque
    on it with every parameter +10 %; 6 s of an exciting path, a fresh one to validate."""
    plant = PinocchioDynamics.from_urdf(
        example_robot_urdf(), armature=[0.3] * 6, viscous=[2.0] * 6, coulomb=[COULOMB] * 6
    )
    model = plant.with_parameters(1.1 * plant.parameters())
    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp, period=6.0, harmonics=4, samples=30, maxiter=5)
    other = optimise_excitation(plant, bp, period=6.0, harmonics=4, samples=30, maxiter=2, seed=3)
    measured, _ = simulate_measurements(plant, model, path)
    fresh, _ = simulate_measurements(plant, model, other, seed=1)
    return Sticky(plant, bp, measured, fresh)


def _ratio(s: Sticky, speed: float) -> np.ndarray:
    w, y = observation(s.plant, s.base, filter_measurements(s.measured), STICKY_FACTOR, speed)
    est = wls(w, y, 6)
    ratio = predict(s.plant, s.base, [est], s.fresh, factor=STICKY_FACTOR, speed=speed)["WLS"].ratio
    assert ratio is not None
    return ratio


def test_cross_validation_explains_the_data_down_to_the_noise(sticky: Sticky) -> None:
    ratio = _ratio(sticky, REVERSAL_SPEED)
    assert np.all(ratio <= 1.2), ratio


def test_keeping_the_reversals_is_what_failed(sticky: Sticky) -> None:
    """The cause, measured: the same data with every equation kept miss by far more."""
    assert _ratio(sticky, 0.0)[3:].min() > 2.0


def test_near_reversal_marks_rows_within_the_filter_reach_of_a_slow_joint() -> None:
    dt, factor = 0.001, 10
    t = np.arange(0.0, 4.0, dt)
    qd = np.column_stack([np.cos(np.pi * t), np.ones_like(t)])  # joint 1 reverses at 0.5, 1.5 s
    q = np.cumsum(qd, axis=0) * dt
    meas = Measurements(t, q, np.zeros_like(q), qd, np.zeros_like(q))
    rows = decimation_rows(len(t), dt, factor)
    near = near_reversal(meas, factor, speed=0.1)
    assert near.shape == (len(t[rows]), 2)
    assert not near[:, 1].any()  # joint 2 never slows
    reach = rows.start * dt  # s
    slow = np.abs(qd[:, 0]) < 0.1
    times = t[rows]
    gap = np.array([np.min(np.abs(t[slow] - x)) for x in times])
    np.testing.assert_array_equal(near[:, 0], gap <= reach + 1e-9)
    assert near[:, 0].any() and not near[:, 0].all()


def test_dropped_equations_are_zero_rows_and_not_counted(sticky: Sticky) -> None:
    f = filter_measurements(sticky.measured)
    w, y = observation(sticky.plant, sticky.base, f, STICKY_FACTOR, REVERSAL_SPEED)
    near = near_reversal(f, STICKY_FACTOR).ravel()
    assert 0 < near.sum() < len(near)
    assert not w[near].any() and not y[near].any()
    assert np.all(np.any(w[~near] != 0.0, axis=1))


def test_speed_refused_by_name(sticky: Sticky) -> None:
    f = filter_measurements(sticky.measured)
    with pytest.raises(ValueError, match="speed"):
        observation(sticky.plant, sticky.base, f, STICKY_FACTOR, -1.0)
    with pytest.raises(ValueError, match="qd"):
        near_reversal(sticky.measured, STICKY_FACTOR)


@pytest.mark.slow
def test_the_pipeline_drops_them_by_default() -> None:
    """``identify`` on the same arm (its Settings.speed): every joint within 1.2 of the noise."""
    plant = PinocchioDynamics.from_urdf(
        example_robot_urdf(), armature=[0.3] * 6, viscous=[2.0] * 6, coulomb=[COULOMB] * 6
    )
    model = plant.with_parameters(1.1 * plant.parameters())
    settings = Settings(period=5.0, harmonics=3, samples=30, maxiter=4)
    result = identify(model, plant=plant, settings=settings)
    assert result.dropped > 0 and result.equations > 0
    ratio = result.predictions["WLS"].ratio
    assert ratio is not None and np.all(ratio <= 1.2), ratio
