"""Every controller of the registry on N arms: each arm of the engine equals its own run.

Three arms, every one different (plant payload and friction, controller model, gains, initial
state), stacked into one controller of three arms and run through the closed-loop engine in
lockstep; each arm's motion, torque, record and final controller state must be its own
one-arm :func:`~puma_pin.sim.simulate.simulate` run's, to 1e-12.

The plants are Pinocchio's, stepped arm by arm with each arm's own kernel, so any difference is
the controller's law over rows; a second test runs every controller on explicit plants, NumPy
and compiled, stepped as one kernel of N arms (its rows equal the one-arm calls bit for bit,
so the identifying laws, which amplify round-off, see no difference either).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics, PinocchioDynamics, thesis_path
from puma_pin.control.base import ArrayController, Gains, Reference, Sensed
from puma_pin.control.mrac import MRAC, MRACSettings
from puma_pin.control.registry import CONTROLLERS
from puma_pin.control.resolved_acceleration import (
    ResolvedAcceleration,
    ResolvedAccelerationSettings,
)
from puma_pin.dynamics.arms import Arms, arms_of
from puma_pin.sim.engine import Looped, Trace, as_array_controller
from puma_pin.sim.simulate import (
    SimulationResult,
    SimulationSettings,
    _engine_run,
    _grid,
    simulate,
)

PATH = thesis_path()
PAYLOADS = (0.0, 1.3, 2.7)
ARMS = len(PAYLOADS)
NAMES = sorted(CONTROLLERS)


def _model(name: str, i: int) -> Any:
    """Arm i's controller model: its own payload, inertia bias and friction."""
    params = AKB86.with_payload(PAYLOADS[i])
    if name == "slotine-li":  # needs a coriolis_matrix: Pinocchio's
        return PinocchioDynamics(params.with_thesis_friction(0.05 * i), inertia_bias=0.04 * i)
    c = ExplicitConstants.from_parameters(params).scaled(0.1 - 0.05 * i)
    fr = params.with_thesis_friction(0.04 * (i + 1))
    return ExplicitDynamics(c, fr.viscous, fr.coulomb, compiled=False)


def _plant(i: int) -> PinocchioDynamics:
    """Arm i's true arm: another payload and friction than its controller's model."""
    return PinocchioDynamics(AKB86.with_payload(0.5 + 0.8 * i).with_thesis_friction(0.1 + 0.05 * i))


def _gains(i: int) -> Gains:
    return Gains(100.0 * (1.0 + 0.1 * i), 20.0 * (1.0 + 0.05 * i), 1.0 + 0.5 * i)


def _controller(name: str, i: int) -> Any:
    return CONTROLLERS[name](_model(name, i), _gains(i))


def _q0(i: int) -> np.ndarray:
    q0: np.ndarray = PATH.evaluate(np.zeros(1))[0][0] + 0.01 * np.array(
        [1.0, -2.0, 0.5, 1.5, -1.0, 2.0]
    ) * (i - 1)
    return q0


def _run_arms(
    controllers: list[Any],
    settings: SimulationSettings,
    q0: np.ndarray,
    plants: list[Any] | None = None,
) -> tuple[Any, Trace]:
    law = as_array_controller(controllers)
    grid = _grid(PATH, settings, law.period, 6)
    plant = arms_of(plants or [_plant(i) for i in range(len(controllers))])
    return law, _engine_run(plant, law, grid, settings, q0, None, True, None)


def _assert_arm(trace: Trace, i: int, law: Any, one: SimulationResult, alone: Any) -> None:
    assert trace.status[i] == 0, trace.message[i]
    assert trace.q is not None and trace.tau is not None
    for got, want, what in (
        (trace.q[i], one.q, "q"),
        (trace.qd[i], one.qd, "qd"),  # type: ignore[index]
        (trace.tau[i], one.tau, "tau"),
        (trace.record[i], one.record, "record"),
    ):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=f"arm {i} {what}")
    state, own = law.arm(i), alone.snapshot()
    assert set(state.values) == set(own.values)
    for k in own.values:
        np.testing.assert_allclose(state[k], own[k], rtol=1e-12, atol=1e-12, err_msg=k)


@pytest.mark.parametrize("name", NAMES)
def test_every_arm_is_its_own_run(name: str) -> None:
    """Three different arms in lockstep: each equals its own one-arm run (to 1e-12)."""
    settings = SimulationSettings()
    law, trace = _run_arms(
        [_controller(name, i) for i in range(ARMS)],
        settings,
        np.array([_q0(i) for i in range(ARMS)]),
    )
    assert isinstance(law, ArrayController) and not isinstance(law, Looped)
    assert type(law) is type(_controller(name, 0)) and law.arms == ARMS
    ones = []
    for i in range(ARMS):
        alone = _controller(name, i)
        ones.append(simulate(_plant(i), alone, PATH, settings, q0=_q0(i)))
        _assert_arm(trace, i, law, ones[-1], alone)
    # the arms differ: a test on equal arms would not see rows mixed up
    assert not np.allclose(ones[0].tau, ones[1].tau, rtol=1e-6)
    assert not np.allclose(ones[1].tau, ones[2].tau, rtol=1e-6)


@pytest.mark.parametrize("name", ["mrac", "str", "lpac", "lpac-pd", "resolved-acceleration"])
def test_a_stopped_arm_leaves_the_others_their_own_runs(name: str) -> None:
    """Arm 1 starts beyond the divergence bound and stops; arms 0 and 2 run on, each still its
    own run, arm 1 where and as its own run stopped (the controller's arms taken and put)."""
    settings = SimulationSettings(divergence=12.0)
    q0 = np.array([_q0(i) for i in range(ARMS)])
    q0[1, 1] += 13.0
    law, trace = _run_arms([_controller(name, i) for i in range(ARMS)], settings, q0)
    assert trace.status.tolist() == [0, 1, 0]
    for i in (0, 2):
        alone = _controller(name, i)
        _assert_arm(trace, i, law, simulate(_plant(i), alone, PATH, settings, q0=q0[i]), alone)
    # simulate refuses a start beyond the bound, so arm 1 alone runs on the engine itself
    alone = _controller(name, 1)
    with pytest.raises(ValueError, match=r"q0 must lie within SimulationSettings\.divergence"):
        simulate(_plant(1), alone, PATH, settings, q0=q0[1])
    one_law, one = _run_arms([alone], settings, q0[1:2], plants=[_plant(1)])
    assert one.status.tolist() == [1]
    assert one.stop_t[0] == trace.stop_t[1] and one.joint[0] == trace.joint[1]
    np.testing.assert_allclose(trace.q_end[1], one.q_end[0], rtol=1e-12)
    for k, v in one_law.arm(0).values.items():
        np.testing.assert_allclose(law.arm(1)[k], v, rtol=1e-12, atol=1e-12, err_msg=k)


@pytest.mark.parametrize("name", ["mrac", "str", "lpac", "lpac-pd"])
def test_learned_state_carries_over_trials_per_arm(name: str) -> None:
    """A second trial of the stacked arms starts from each arm's own learned state."""
    settings = SimulationSettings(duration=0.2)
    q0 = np.array([_q0(i) for i in range(ARMS)])
    law = as_array_controller([_controller(name, i) for i in range(ARMS)])
    grid = _grid(PATH, settings, law.period, 6)
    plant = arms_of([_plant(i) for i in range(ARMS)])
    _engine_run(plant, law, grid, settings, q0, None, True, None)  # trial 1
    trace = _engine_run(plant, law, grid, settings, q0, None, True, None)  # trial 2
    for i in range(ARMS):
        alone = _controller(name, i)
        simulate(_plant(i), alone, PATH, settings, q0=q0[i])  # trial 1
        _assert_arm(trace, i, law, simulate(_plant(i), alone, PATH, settings, q0=q0[i]), alone)


def test_stacked_controllers_show_their_numbers_by_arm() -> None:
    """One arm's numbers without the arm axis, N arms' as rows, in the order stacked."""
    parts = [_controller(name, i) for i, name in enumerate(["mrac"] * ARMS)]
    law = as_array_controller(parts)
    np.testing.assert_array_equal(law.a, np.array([c.a for c in parts]))
    np.testing.assert_array_equal(law.kp_bounds[1], np.array([c.kp_bounds[1] for c in parts]))
    parts = [_controller("lpac-pd", i) for i in range(ARMS)]
    law = as_array_controller(parts)
    kp, kv = law.pd_gains()
    assert kp.shape == (ARMS, 6)
    np.testing.assert_array_equal(kv[2], parts[2].pd_gains()[1])
    np.testing.assert_array_equal(law.take([2]).pd_gains()[0], parts[2].pd_gains()[0])


def test_controllers_of_another_structure_are_not_stacked() -> None:
    """Arms with and without the gravity torque are refused by name."""
    with_g = MRAC(_model("mrac", 0), _gains(0))
    without = MRAC(_model("mrac", 1), _gains(1), MRACSettings(gravity=False))
    with pytest.raises(ValueError, match="'_gravity'"):
        as_array_controller([with_g, without])


def test_resolved_acceleration_arms_keep_their_own_kinematics_and_settings() -> None:
    """Each arm's kinematics, damping settings and damping record are its own."""
    links = list(AKB86.links)
    links[2] = dataclasses.replace(links[2], a=links[2].a + 0.05)
    longer = AKB86.with_links(links, "longer")
    parts = [
        ResolvedAcceleration(_model("resolved-acceleration", 0), _gains(0)),
        ResolvedAcceleration(
            _model("resolved-acceleration", 1),
            _gains(1),
            longer,
            ResolvedAccelerationSettings(epsilon=0.6, lambda_max=0.07),
        ),
    ]
    law = as_array_controller(parts)
    q = np.array([[0.4, -0.6, 0.8, 0.5, 0.9, -0.3], [0.2, -0.4, 0.6, -0.5, 0.7, 0.3]])
    qd = np.array([[0.3, -0.2, 0.1, 0.5, -0.4, 0.2], [-0.1, 0.4, 0.2, -0.3, 0.1, 0.6]])
    zero = np.zeros((2, 6))
    tau = law.step(Sensed(q, qd, zero), Reference(q + 0.01, qd, zero))
    for i, c in enumerate(parts):
        want = c.update(0.0, Sensed(q[i], qd[i], zero[i]), Reference(q[i] + 0.01, qd[i], zero[i]))
        np.testing.assert_allclose(tau[i], want, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(law.record_rows()[i], c.record())
    assert law.record_rows()[0, 0] == 0.0 < law.record_rows()[1, 0]  # only arm 1 damped


@pytest.mark.parametrize("name", ["str", "lpac", "lpac-pd"])
def test_arms_at_different_samples_estimate_only_when_each_can(name: str) -> None:
    """Stacked mid-trial: an arm without its previous samples does not estimate, the others do,
    each as it would alone."""
    rng = np.random.default_rng(7)
    q0 = np.array([_q0(i) for i in range(ARMS)])
    samples = [
        (Sensed(q0 + rng.normal(0, 0.01, q0.shape), rng.normal(0, 0.1, q0.shape),
                rng.normal(0, 1.0, q0.shape)),
         Reference(q0 + rng.normal(0, 0.01, q0.shape), rng.normal(0, 0.1, q0.shape),
                   rng.normal(0, 1.0, q0.shape)))
        for _ in range(4)
    ]  # fmt: skip

    def one(s: Any, i: int) -> tuple[Sensed, Reference]:
        return Sensed(*(x[i] for x in s[0])), Reference(*(x[i] for x in s[1]))

    parts = [_controller(name, i) for i in range(ARMS)]
    for k in range(2):  # arm 0 has seen two samples, arm 1 one, arm 2 none
        for i in range(ARMS - 1 - k):
            parts[i].update(0.0, *one(samples[k], i))
    law = as_array_controller(parts)
    for s in samples[2:]:
        tau = law.step(*s)
        for i, c in enumerate(parts):
            np.testing.assert_allclose(tau[i], c.update(0.0, *one(s, i)), rtol=1e-12, atol=1e-12)
    for i, c in enumerate(parts):
        for k, v in c.snapshot().values.items():
            np.testing.assert_allclose(law.arm(i)[k], v, rtol=1e-12, atol=1e-12, err_msg=k)
    counts = [law.arm(i)["count"][0] for i in range(ARMS)]
    assert counts == [4.0, 3.0, 2.0]


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("name", NAMES)
def test_every_controller_on_explicit_plants_in_one_kernel_equals_its_own_runs(
    name: str, compiled: bool
) -> None:
    settings = SimulationSettings(duration=0.2)
    plants = [
        ExplicitDynamics.from_parameters(
            AKB86.with_payload(0.5 + 0.8 * i).with_thesis_friction(0.1 + 0.05 * i),
            compiled=compiled,
        )
        for i in range(ARMS)
    ]
    q0 = np.array([_q0(i) for i in range(ARMS)])
    law = as_array_controller([_controller(name, i) for i in range(ARMS)])
    plant = Arms([p.unchecked for p in plants], merge=True)  # one kernel of N arms
    assert plant._merged is not None
    trace = _engine_run(plant, law, _grid(PATH, settings, law.period, 6), settings, q0, None,
                        True, None)  # fmt: skip
    for i in range(ARMS):
        alone = _controller(name, i)
        one = simulate(plants[i], alone, PATH, settings, q0=q0[i])
        assert trace.status[i] == 0 and trace.q is not None and trace.tau is not None
        np.testing.assert_allclose(trace.q[i], one.q, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(trace.tau[i], one.tau, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(trace.record[i], one.record, rtol=1e-12, atol=1e-14)
