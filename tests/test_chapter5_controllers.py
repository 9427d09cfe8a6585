"""The controllers the thesis's chapter 5 reviews: tracking on an exact model, estimators on a
simulated linear second-order joint, resolved-acceleration control in Cartesian space, and bad
settings refused.

Bounds are stated relative to a reference measured in the same test (computed torque's error on
the exact model is the 5 ms torque hold's own error; the fixed PD at the same bandwidth is what
the decoupled schemes improve on), never tuned numbers.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from hypothesis import given

from conftest import angles, velocities
from puma_pin import (
    AKB86,
    MRAC,
    PD,
    ComputedTorque,
    ExplicitDynamics,
    Gains,
    GuoAngeles,
    LeeChung,
    MRACSettings,
    PerturbationSettings,
    PinocchioDynamics,
    Reference,
    ResolvedAcceleration,
    ResolvedAccelerationSettings,
    RLSSettings,
    SelfTuning,
    SelfTuningSettings,
    Sensed,
    SimulationSettings,
    jacobian,
    jacobian_dot,
    make_controller,
    run_trials,
    simulate,
    straight_line,
    thesis_path,
    tool_pose,
)
from puma_pin.control.resolved_acceleration import damped_solve, pose_error
from puma_pin.control.rls import rls_update
from puma_pin.kinematics.forward import link_transforms

PLANT = ExplicitDynamics.from_parameters(AKB86)
PIN = PinocchioDynamics(AKB86)
GAINS = Gains.thesis()
T = 0.005
ZERO = np.zeros(6)


def _worst(results: list) -> float:  # type: ignore[type-arg]
    return max(float(np.degrees(np.abs(r.e).max())) for r in results)


@pytest.fixture(scope="module")
def references() -> dict[str, float]:
    """The two references of the tracking bounds, measured on the exact model."""
    mass = np.diag(PLANT.mass_matrix(np.full(6, 0.1)))
    pd = simulate(PLANT, PD(Gains(GAINS.kp * mass, GAINS.kv * mass), PLANT), thesis_path())
    ct = simulate(PLANT, ComputedTorque(PLANT, GAINS), thesis_path())
    return {"pd": _worst([pd]), "computed-torque": _worst([ct])}


@pytest.mark.parametrize("name", ["lpac", "lpac-pd", "slotine-li", "adaptive"])
def test_model_based_schemes_track_within_twice_computed_torque(
    name: str, references: dict[str, float]
) -> None:
    """Bound: on the exact model, no worse than twice computed torque's error (which is the
    5 ms hold's), over three trials (learning must not make it worse than that)."""
    model = PIN if name == "slotine-li" else PLANT
    runs = run_trials(3, PLANT, make_controller(name, model), thesis_path())
    assert _worst(runs) <= 2.0 * references["computed-torque"]


@pytest.mark.parametrize("name", ["mrac", "str"])
def test_decoupled_schemes_beat_the_fixed_pd_threefold(
    name: str, references: dict[str, float]
) -> None:
    """Bound: the decoupled schemes ignore the coupling, so they are held to a third of the
    error of a fixed PD of the same bandwidth on the same effective inertias."""
    runs = run_trials(3, PLANT, make_controller(name, PLANT), thesis_path())
    assert _worst(runs) <= references["pd"] / 3.0


def _zoh(mass: np.ndarray, damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH samples (Phi (n,2,2), Gamma (n,2)) of ``m x'' + c x' = u`` at the period T."""
    phi, gam = np.empty((6, 2, 2)), np.empty((6, 2))
    for i, (m, c) in enumerate(zip(mass, damping, strict=True)):
        a = np.zeros((3, 3))
        a[0, 1], a[1, 1], a[1, 2] = 1.0, -c / m, 1.0 / m
        e = scipy.linalg.expm(a * T)
        phi[i], gam[i] = e[:2, :2], e[:2, 2]
    return phi, gam


MASS = 1.4 * np.diag(PIN.mass_matrix(np.full(6, 0.1)))  # the true joints: 40 % heavier
DAMPING = np.array([2.0, 5.0, 1.0, 0.1, 0.1, 0.1])


def _arma_truth() -> np.ndarray:
    """(6, 4) ``[a1, a2, b1, b2]`` of the joints' exact ZOH samples (5.16)."""
    phi, gam = _zoh(MASS, DAMPING)
    a1 = -np.trace(phi, axis1=1, axis2=2)
    a2 = np.linalg.det(phi)
    b1, b2 = gam[:, 0], -phi[:, 1, 1] * gam[:, 0] + phi[:, 0, 1] * gam[:, 1]
    return np.stack([a1, a2, b1, b2], axis=1)


def test_rls_recovers_the_arma_model_of_a_linear_joint() -> None:
    """(5.16) from open-loop data: y(k) against y(k-1), y(k-2), u(k-1), u(k-2)."""
    phi, gam = _zoh(MASS, DAMPING)
    rng = np.random.default_rng(1)
    x = np.zeros((6, 2))  # y = x[:, 0] is y(k), then y(k+1) after u(k)
    y_hist, u_hist = [np.zeros(6), np.zeros(6)], [np.zeros(6), np.zeros(6)]
    scale = 1e-5  # u in units of 1e5 N m (the STR scales u the same way)
    theta = np.tile([-2.0, 1.0, 0.0, 0.0], (6, 1))  # a double integrator's a1, a2
    p = np.tile(np.eye(4) * 1e10, (6, 1, 1))
    for _ in range(400):
        u = rng.normal(0.0, 10.0, 6)
        x = np.einsum("nij,nj->ni", phi, x) + gam * u[:, None]
        y = x[:, 0].copy()
        regressor = np.stack([-y_hist[0], -y_hist[1], u * scale, u_hist[0] * scale], axis=1)
        theta, p = rls_update(theta, p, regressor, y, 0.99, np.full(6, 1e12))
        y_hist, u_hist = [y, y_hist[0]], [u, u_hist[0]]
    theta[:, 2:] *= scale
    np.testing.assert_allclose(theta, _arma_truth(), rtol=1e-5)  # the prior, forgotten


def test_rls_covariance_stays_bounded_without_excitation() -> None:
    theta, p = np.ones((1, 2)), np.eye(2)[None].copy()
    for _ in range(5000):  # a regressor that never changes: forgetting winds P up ...
        theta, p = rls_update(
            theta, p, np.array([[1.0, 0.0]]), np.array([1.0]), 0.9, np.array([20.0])
        )
    assert np.trace(p[0]) <= 20.0 * (1 + 1e-12)  # ... the bound holds it
    assert np.all(np.isfinite(theta))


def test_self_tuning_regulator_identifies_the_joint_in_closed_loop() -> None:
    """The STR on six linear joints (40 % heavier than its prior, with damping) tracking two
    sinusoids (the excitation comes through the reference, so the ARMA model is exact): its
    record converges on the exact ZOH coefficients."""
    phi, gam = _zoh(MASS, DAMPING)
    settings = SelfTuningSettings(rls=RLSSettings(forgetting=1.0), gravity=False)
    ctrl = SelfTuning(PIN, GAINS, settings)
    x = np.zeros((6, 2))
    for k in range(3000):
        t = k * T
        ref = Reference(
            0.3 * np.sin(2.0 * t) + 0.1 * np.sin(9.0 * t) + ZERO,
            0.6 * np.cos(2.0 * t) + 0.9 * np.cos(9.0 * t) + ZERO,
            -1.2 * np.sin(2.0 * t) - 8.1 * np.sin(9.0 * t) + ZERO,
        )
        tau = ctrl.update(t, Sensed(x[:, 0].copy(), x[:, 1].copy(), ZERO), ref)
        x = np.einsum("nij,nj->ni", phi, x) + gam * tau[:, None]
    np.testing.assert_allclose(ctrl.record().reshape(6, 4), _arma_truth(), rtol=0.02, atol=1e-8)


def test_lee_chung_regression_recovers_the_perturbation_model() -> None:
    """(5.19) sampled, dx(k+1) = Phi dx(k) + Gamma dtau(k): Lee & Chung's regression (the
    velocity row on [dq, dqd, dtau / tau_ref], its prior and covariance) on open-loop data
    recovers Phi's velocity row and Gamma; the position row follows to O(T^2).

    In closed loop without external excitation the regression is degenerate (dtau = -K dx
    exactly): that is the scheme's drift the study measures, not tested here."""
    phi, gam = _zoh(MASS, DAMPING)
    ctrl = LeeChung(PIN, GAINS, PerturbationSettings(rls=RLSSettings(forgetting=1.0)))
    theta, p = ctrl.state["theta"], ctrl.state["P"]
    rng = np.random.default_rng(3)
    dx = rng.normal(0.0, 0.01, (6, 2))
    for _ in range(400):
        dtau = rng.normal(0.0, 5.0, 6)
        new = np.einsum("nij,nj->ni", phi, dx) + gam * dtau[:, None]
        regressor = np.concatenate([dx, (dtau / ctrl.tau_ref)[:, None]], axis=1)
        theta, p = rls_update(theta, p, regressor, new[:, 1], 1.0, np.full(6, 1e30))
        dx = new
    np.testing.assert_allclose(theta[:, :2], phi[:, 1, :], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(theta[:, 2] / ctrl.tau_ref, gam[:, 1], rtol=1e-6)
    f, g = ctrl._model_fg(theta)
    np.testing.assert_allclose(f, phi, atol=T**2 * GAINS.kp[0])
    np.testing.assert_allclose(g / ctrl.tau_ref[:, None], gam, rtol=1e-2)


def test_lee_chung_weights_give_computed_torques_gains() -> None:
    """The LQ weights' rule: on the prior (the model's effective inertia), the regulator is
    computed torque's kp, kv times that inertia, up to the sampling (a few %)."""
    ctrl = LeeChung(PIN, GAINS)
    k = ctrl.state["K"] * ctrl.tau_ref[:, None]  # N m/rad, N m s/rad
    want = np.stack([GAINS.kp, GAINS.kv], axis=1) * ctrl.mass[:, None]
    np.testing.assert_allclose(k, want, rtol=0.06)


def _substeps(
    x: np.ndarray, v: np.ndarray, tau: np.ndarray, spring: np.ndarray, damping: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One controller period of ``MASS x'' + damping x' + spring x = tau`` at 0.1 ms steps;
    returns x, v and the acceleration at the end (what the simulator reports)."""
    dt = T / 50
    for _ in range(50):
        v = v + dt * (tau - damping * v - spring * x) / MASS
        x = x + dt * v
    return x, v, (tau - damping * v - spring * x) / MASS


def test_guo_angeles_least_squares_recovers_the_joint() -> None:
    """dtau = m dqdd + c dqd + k dq on joints whose deviation from the path obeys exactly that,
    knocked off the path every 0.25 s (as a trial restarts off the path)."""
    ctrl = GuoAngeles(PIN, GAINS, PerturbationSettings(rls=RLSSettings(forgetting=1.0)))
    spring = 0.5 * MASS * GAINS.kp
    ref = Reference(np.full(6, 0.3), ZERO, ZERO)
    rng = np.random.default_rng(4)
    x, v, acc, dtau = ZERO, ZERO, ZERO, ZERO
    for k in range(800):
        if k % 50 == 0:  # a knock: a new deviation, the acceleration it gives under dtau
            x, v = rng.normal(0.0, 0.05, 6), rng.normal(0.0, 0.2, 6)
            acc = (dtau - DAMPING * v - spring * x) / MASS
        tau = ctrl.update(k * T, Sensed(ref.q + x, v, acc), ref)
        dtau = tau - ctrl.nominal(ref)
        x, v, acc = _substeps(x, v, dtau, spring, DAMPING)
    got = ctrl.record().reshape(6, 3)
    want = np.stack([MASS, DAMPING, spring], axis=1)
    scale = np.stack([MASS, MASS * GAINS.kv, MASS * GAINS.kp], axis=1)  # each term's size
    assert np.all(np.abs(got - want) <= 0.01 * scale)  # within 1 % of the PD gains it sets


def test_mrac_gains_converge_on_the_matched_ones() -> None:
    """A known gain: on joints ``M x'' = tau`` the gradient MRAC's gains approach the matched
    ``kp M``, ``kv M`` (the reference model's), from the model's prior, 40 % too light."""
    ctrl = MRAC(PIN, GAINS, MRACSettings(gravity=False))
    amp = np.linspace(0.2, 0.5, 6)
    x, v, acc = ZERO, ZERO, ZERO
    for k in range(4000):
        t = k * T
        s1, c1, s2, c2 = np.sin(3.0 * t), np.cos(3.0 * t), np.sin(7.1 * t), np.cos(7.1 * t)
        ref = Reference(
            amp * (s1 + 0.3 * s2), amp * (3.0 * c1 + 2.13 * c2), amp * (-9.0 * s1 - 15.12 * s2)
        )
        tau = ctrl.update(t, Sensed(x, v, acc), ref)
        x, v, acc = _substeps(x, v, tau, ZERO, ZERO)
    np.testing.assert_allclose(ctrl.state["kp"], GAINS.kp * MASS, rtol=0.05)
    np.testing.assert_allclose(ctrl.state["kv"], GAINS.kv * MASS, rtol=0.05)


@given(q=angles, qd=velocities)
def test_jacobian_dot_is_pinocchios_time_variation(q: np.ndarray, qd: np.ndarray) -> None:
    model = PIN.model
    data = model.createData()
    frame = model.getFrameId("link6")
    pin.computeJointJacobiansTimeVariation(model, data, q, qd)
    pin.updateFramePlacements(model, data)
    want = pin.getFrameJacobianTimeVariation(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(jacobian_dot(q, qd), want, atol=1e-12)
    h = 1e-6  # and a central difference of the Jacobian along qd
    fd = (jacobian(q + h * qd) - jacobian(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(jacobian_dot(q, qd), fd, atol=1e-7)


Q_LINE = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])


@pytest.fixture(scope="module")
def line() -> object:
    goal = tool_pose(Q_LINE)
    goal[:3, 3] += [-0.05, -0.05, -0.05]
    return straight_line(Q_LINE, goal, duration=1.0, tolerance=1e-3)


def _flange(q: np.ndarray) -> np.ndarray:
    return np.array([link_transforms(row)[-1][:3, 3] for row in q])


def test_resolved_acceleration_tracks_the_straight_line(line: object) -> None:
    """On the exact model the flange follows the planned line within its 1 mm tolerance plus
    computed torque's own tracking error on the same path (the 5 ms hold's)."""
    rac = simulate(PLANT, ResolvedAcceleration(PLANT, GAINS), line)  # type: ignore[arg-type]
    ct = simulate(PLANT, ComputedTorque(PLANT, GAINS), line)  # type: ignore[arg-type]
    start, goal = _flange(rac.q_d[[0, -1]])
    u = (goal - start) / np.linalg.norm(goal - start)

    def off_line(p: np.ndarray) -> np.ndarray:
        d = p - start
        return np.linalg.norm(d - np.outer(d @ u, u), axis=1)

    cartesian_ct = np.linalg.norm(_flange(ct.q) - _flange(ct.q_d), axis=1).max()
    cartesian_rac = np.linalg.norm(_flange(rac.q) - _flange(rac.q_d), axis=1).max()
    assert cartesian_rac <= cartesian_ct  # Cartesian control tracks the Cartesian path as well
    assert off_line(_flange(rac.q)).max() <= 1e-3 + cartesian_ct
    assert np.all(rac.record == 0.0)  # far from singularities: no damping


def test_resolved_acceleration_tracks_the_thesis_path_in_cartesian_space() -> None:
    """Bound: on the exact model, its flange error along the thesis path is no larger than
    computed torque's (the joint errors are not the quantity it controls: near the start,
    J's smallest singular value is 0.063, so 1 mm at the flange is up to 1 deg at a joint)."""
    rac = simulate(PLANT, ResolvedAcceleration(PLANT, GAINS), thesis_path())
    ct = simulate(PLANT, ComputedTorque(PLANT, GAINS), thesis_path())
    err = [np.linalg.norm(_flange(r.q) - _flange(r.q_d), axis=1).max() for r in (rac, ct)]
    assert err[0] <= err[1]


def test_resolved_acceleration_error_obeys_the_chosen_dynamics(line: object) -> None:
    """Started 5 mm off, the flange's position error follows e'' + kv e' + kp e = 0 (kp = 100,
    kv = 20: e(t) = e0 (1 + 10 t) exp(-10 t) from rest), to 2 % of e0 with a 1 ms controller
    (the hold and the integrator are the only differences)."""
    j = jacobian(Q_LINE)
    offset = np.linalg.solve(j, np.array([0.003, -0.004, 0.0, 0.0, 0.0, 0.0]))  # 5 mm, no turn
    ctrl = ResolvedAcceleration(PLANT, GAINS, period=0.001)
    res = simulate(
        PLANT,
        ctrl,
        line,
        SimulationSettings(integrator="rk4"),
        q0=Q_LINE + offset,  # type: ignore[arg-type]
    )
    e = _flange(res.q_d) - _flange(res.q)
    e0 = e[0]
    want = e0 * ((1.0 + 10.0 * res.t) * np.exp(-10.0 * res.t))[:, None]
    assert np.linalg.norm(e0) == pytest.approx(0.005, rel=0.05)
    assert np.abs(e - want).max() <= 0.02 * np.linalg.norm(e0)


def test_resolved_acceleration_near_a_singularity_is_damped_and_bounded() -> None:
    """At the wrist singularity (q5 = 0) the command is the damped one, finite and within
    ``max(1 / epsilon, 1 / (2 lambda_max)) |a* - J' qd|``; away from it, the exact solve."""
    settings = ResolvedAccelerationSettings()
    q = Q_LINE.copy()
    q[4] = 0.0  # axes 4 and 6 aligned
    ctrl = ResolvedAcceleration(PLANT, GAINS, settings=settings)
    ref = Reference(q + 0.01, np.full(6, 0.5), np.ones(6))
    sensed = Sensed(q, np.full(6, 0.2), ZERO)
    qdd = ctrl.command_acceleration(sensed, ref)
    assert ctrl.record()[0] == pytest.approx(settings.lambda_max)  # s_min = 0: full damping
    assert np.all(np.isfinite(ctrl.update(0.0, sensed, ref)))
    j, j_d = jacobian(q), jacobian(ref.q)
    a = (
        j_d @ ref.qdd + jacobian_dot(ref.q, ref.qd) @ ref.qd
        + GAINS.kv * (j_d @ ref.qd - j @ sensed.qd)
        + GAINS.kp * pose_error(link_transforms(ref.q)[-1], link_transforms(q)[-1])
    )  # fmt: skip
    rhs = a - jacobian_dot(q, sensed.qd) @ sensed.qd
    bound = max(1 / settings.epsilon, 1 / (2 * settings.lambda_max))
    assert np.linalg.norm(qdd) <= bound * np.linalg.norm(rhs)
    x, lam = damped_solve(jacobian(Q_LINE), np.arange(6.0), settings.epsilon, settings.lambda_max)
    assert lam == 0.0
    np.testing.assert_allclose(x, np.linalg.solve(jacobian(Q_LINE), np.arange(6.0)), rtol=1e-12)


@pytest.mark.parametrize(
    ("build", "error", "match"),
    [
        (lambda: MRACSettings(rate=-1.0), ValueError, "MRACSettings.rate"),
        (lambda: MRACSettings(mu=0.0), ValueError, "MRACSettings.mu"),
        (lambda: MRACSettings(gain_bounds=(2.0, 3.0)), ValueError, "gain_bounds"),
        (lambda: MRACSettings(gravity=1), TypeError, "MRACSettings.gravity"),  # type: ignore[arg-type]
        (lambda: MRAC(PLANT, "gains"), TypeError, "gains must be Gains"),  # type: ignore[arg-type]
        (lambda: MRAC(PLANT, GAINS, settings="x"), TypeError, "MRACSettings"),  # type: ignore[arg-type]
        (lambda: RLSSettings(forgetting=1.5), ValueError, "forgetting must be in"),
        (lambda: RLSSettings(forgetting=0.0), ValueError, "RLSSettings.forgetting"),
        (lambda: RLSSettings(trace_limit=0.5), ValueError, "RLSSettings.trace_limit"),
        (lambda: SelfTuningSettings(sigma=0.0), ValueError, "SelfTuningSettings.sigma"),
        (lambda: SelfTuningSettings(rls=0.99), TypeError, "RLSSettings"),  # type: ignore[arg-type]
        (lambda: SelfTuning(PLANT, Gains.thesis(3)), ValueError, "model has 6 joints"),
        (lambda: PerturbationSettings(rls="x"), TypeError, "RLSSettings"),  # type: ignore[arg-type]
        (lambda: LeeChung(PLANT, Gains(100.0, 10.0)), ValueError, "kv\\^2 >= 2 kp"),
        (lambda: GuoAngeles(PLANT, GAINS, settings=1), TypeError, "PerturbationSettings"),  # type: ignore[arg-type]
        (lambda: ResolvedAccelerationSettings(epsilon=0.0), ValueError, "epsilon"),
        (lambda: ResolvedAccelerationSettings(lambda_max=-1.0), ValueError, "lambda_max"),
        (lambda: ResolvedAcceleration(PLANT, Gains.thesis(3)), ValueError, "six joints"),
    ],
)
def test_bad_settings_are_refused(build: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        build()  # type: ignore[operator]
