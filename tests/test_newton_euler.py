"""Newton-Euler, Walker-Orin and Lagrange-Euler against Pinocchio, and their independence."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import accelerations, angles, payload_masses, velocities
from puma_pin import AKB86, PinocchioDynamics
from puma_pin.dynamics.lagrange_euler import LagrangeEulerDynamics
from puma_pin.dynamics.opcount import OpCounter
from puma_pin.dynamics.recursive import NewtonEulerDynamics
from puma_pin.dynamics.walker_orin import cholesky_solve

TOL = 1e-9
coms = st.tuples(*[st.floats(-0.1, 0.1)] * 3)


@given(q=angles, qd=velocities, qdd=accelerations, m=payload_masses, com=coms)
def test_all_agree_with_pinocchio(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float, com: tuple[float, float, float]
) -> None:
    # An off-axis payload gives link 6 products of inertia: beyond the explicit model, not these.
    params = AKB86.with_payload(m, com=com).with_thesis_friction()
    ref = PinocchioDynamics(params)
    tau = ref.inverse_dynamics(q, qd, qdd)
    for dyn in (
        NewtonEulerDynamics(params),
        NewtonEulerDynamics(params, mass_matrix="walker_orin_3"),
        LagrangeEulerDynamics(params),
    ):
        np.testing.assert_allclose(dyn.inverse_dynamics(q, qd, qdd), tau, atol=TOL, rtol=0)
        np.testing.assert_allclose(dyn.mass_matrix(q), ref.mass_matrix(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(dyn.gravity(q), ref.gravity(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(
            dyn.bias_torques(q, qd), ref.bias_torques(q, qd), atol=TOL, rtol=0
        )
        np.testing.assert_allclose(
            dyn.forward_dynamics(q, qd, tau), ref.forward_dynamics(q, qd, tau), atol=TOL, rtol=0
        )


@given(q=angles, qd=velocities, qdd=accelerations, w=velocities, m=payload_masses)
def test_external_wrench_at_link_7(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, w: np.ndarray, m: float
) -> None:
    params = AKB86.with_payload(m)
    ne, ref = NewtonEulerDynamics(params), PinocchioDynamics(params)
    np.testing.assert_allclose(
        ne.inverse_dynamics(q, qd, qdd, f_ext=w),
        ref.inverse_dynamics(q, qd, qdd, f_ext=w),
        atol=TOL,
        rtol=0,
    )


@given(q=angles)
def test_walker_orin_1_equals_3_equals_crba(q: np.ndarray) -> None:
    wo1 = NewtonEulerDynamics(AKB86, mass_matrix="walker_orin_1").mass_matrix(q)
    wo3 = NewtonEulerDynamics(AKB86, mass_matrix="walker_orin_3").mass_matrix(q)
    ref = PinocchioDynamics()
    crba = pin.crba(ref.model, ref.model.createData(), q)
    crba = np.triu(crba) + np.triu(crba, 1).T
    np.testing.assert_allclose(wo1, wo3, atol=1e-12, rtol=0)
    np.testing.assert_allclose(wo3, crba, atol=1e-12, rtol=0)


def test_cholesky_solve_rejects_indefinite() -> None:
    with pytest.raises(ValueError, match="positive definite"):
        cholesky_solve([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0])


def test_unknown_mass_matrix_method() -> None:
    with pytest.raises(ValueError, match="mass_matrix must be one of"):
        NewtonEulerDynamics(AKB86, mass_matrix="walker_orin_2")


def test_operation_counts_are_stable_and_plausible() -> None:
    # Instrumented counts (benchmarks/opcounts.py records them); the recursion's cost does not
    # depend on the state, and trivial operations (x 0, x 1, + 0) are a strict subset.
    from puma_pin.dynamics.newton_euler import build_chain, rne

    counts = []
    for seed in (0, 1):
        c = OpCounter()
        rng = np.random.default_rng(seed)
        q, qd, qdd = ([c.wrap(x) for x in rng.uniform(-2, 2, 6)] for _ in range(3))
        rne(build_chain(AKB86), q, qd, qdd, (0.0, 0.0, c.wrap(9.81)), sincos=c.sincos)
        counts.append(c.as_dict())
    assert counts[0] == counts[1]
    assert 0 < counts[0]["nontrivial"] < counts[0]["total"]
    assert counts[0]["trig"] == 12
