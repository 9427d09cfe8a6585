"""Newton-Euler, Walker-Orin and Lagrange-Euler against Pinocchio, and their independence."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from arms import COULOMB, VISCOUS, generic_arm
from puma_pin import AKB86, ArmParameters, PinocchioDynamics
from puma_pin.dynamics.lagrange_euler import LagrangeEulerDynamics
from puma_pin.dynamics.opcount import CountingFloat, OpCounter
from puma_pin.dynamics.recursive import NewtonEulerDynamics
from puma_pin.dynamics.walker_orin import cholesky_solve
from strategies import accelerations, angles, coms, payload_masses, velocities

TOL = 1e-9


def _agree_with_pinocchio(
    params: ArmParameters, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> PinocchioDynamics:
    """Newton-Euler (both mass-matrix algorithms) and Lagrange-Euler give Pinocchio's inverse
    dynamics, mass matrix, gravity, bias torques, friction and forward dynamics on ``params``;
    returns the Pinocchio backend."""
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
        np.testing.assert_allclose(dyn.friction(qd), ref.friction(qd), atol=0, rtol=0)
        np.testing.assert_allclose(
            dyn.forward_dynamics(q, qd, tau), ref.forward_dynamics(q, qd, tau), atol=TOL, rtol=0
        )
    return ref


@given(q=angles, qd=velocities, qdd=accelerations, m=payload_masses, com=coms)
def test_all_agree_with_pinocchio(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float, com: tuple[float, float, float]
) -> None:
    # An off-axis payload gives link 6 products of inertia: beyond the explicit model, not these.
    _agree_with_pinocchio(AKB86.with_payload(m, com=com).with_thesis_friction(), q, qd, qdd)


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


GENERIC = generic_arm().with_friction(VISCOUS, COULOMB)


@given(q=angles, qd=velocities, qdd=accelerations, w=velocities)
@example(q=np.zeros(6), qd=np.zeros(6), qdd=np.zeros(6), w=np.zeros(6))
def test_generic_arm_agrees_with_pinocchio(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, w: np.ndarray
) -> None:
    ref = _agree_with_pinocchio(GENERIC, q, qd, qdd)
    ne = NewtonEulerDynamics(GENERIC)
    np.testing.assert_allclose(
        ne.inverse_dynamics(q, qd, qdd, f_ext=w),
        ref.inverse_dynamics(q, qd, qdd, f_ext=w),
        atol=TOL,
        rtol=0,
    )


def test_pseudo_inertia_worked_example() -> None:
    # m = 2 at c = (0.1, 0.2, 0.3) with I_c = diag(0.01, 0.02, 0.03), by hand:
    # int x^2 dm = (Iyy + Izz - Ixx)/2 + m x^2 = 0.02 + 0.02 = 0.04; int y^2 = 0.01 + 0.08;
    # int z^2 = 0 + 0.18; int xy = m x y = 0.04, int xz = 0.06, int yz = 0.12
    from puma_pin.dynamics.lagrange_euler import pseudo_inertia

    j = pseudo_inertia(2.0, np.array([0.1, 0.2, 0.3]), np.diag([0.01, 0.02, 0.03]))
    want = [
        [0.04, 0.04, 0.06, 0.2],
        [0.04, 0.09, 0.12, 0.4],
        [0.06, 0.12, 0.18, 0.6],
        [0.2, 0.4, 0.6, 2.0],
    ]
    np.testing.assert_allclose(j, want, atol=1e-15)


def test_walker_orin_parallel_axis_general_form() -> None:
    # _about_origin against the textbook route: inertia about the centre of mass, then Steiner
    from puma_pin.dynamics.walker_orin import _about_origin

    m, c = 2.0, np.array([0.1, -0.2, 0.3])
    ic = np.array([[0.05, 0.01, -0.02], [0.01, 0.06, 0.03], [-0.02, 0.03, 0.07]])
    i_o = ic + m * (c @ c * np.eye(3) - np.outer(c, c))  # about the origin O
    s = np.array([0.4, 0.5, -0.6])  # about B = O - s: centre of mass at c + s from B
    want = ic + m * ((c + s) @ (c + s) * np.eye(3) - np.outer(c + s, c + s))
    got = _about_origin(m, tuple(m * c), tuple(map(tuple, i_o)), tuple(s))
    np.testing.assert_allclose(np.array(got), want, atol=1e-15)


@given(st.integers(1, 6), st.integers(0, 2**32 - 1))
@example(2, 0)
def test_cholesky_solve_equals_numpy(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    m = a @ a.T + n * np.eye(n)
    b = rng.normal(size=n)
    x = cholesky_solve(m.tolist(), b.tolist())
    np.testing.assert_allclose(x, np.linalg.solve(m, b), atol=1e-12)
    with pytest.raises(ValueError, match="positive definite"):
        cholesky_solve(np.zeros((n, n)).tolist(), b.tolist())  # s = 0 is not > 0


def test_op_counter_tallies_each_operation_exactly() -> None:
    # every operator on a worked expression, its value and its tally, trivial ones apart
    c = OpCounter()
    x, y = c.wrap(6.0), c.wrap(3.0)
    assert float(x / y) == 2.0 and float(12.0 / y) == 4.0  # truediv, rtruediv: 2 mul
    assert float(x - y) == 3.0 and float(10.0 - y) == 7.0  # sub, rsub: 2 add
    assert float(-x) == -6.0 and isinstance(-x, CountingFloat)  # negation is free
    assert float(x + y) == 9.0 and float(1.0 + x) == 7.0  # add, radd: 2 add
    assert float(x * y) == 18.0 and float(2.0 * y) == 6.0  # mul, rmul: 2 mul
    assert (c.mul, c.add, c.trivial_mul, c.trivial_add) == (4, 4, 0, 0)
    trivial = [x * 0.0, x * 1.0, x * -1.0, 1.0 * y, x + 0.0, 0.0 - y, x / 1.0]
    assert [float(t) for t in trivial] == [0.0, 6.0, -6.0, 3.0, 6.0, -3.0, 6.0]
    assert (c.mul, c.add, c.trivial_mul, c.trivial_add) == (9, 6, 5, 2)
    assert float(x * 2.0) == 12.0 and (c.mul, c.trivial_mul) == (10, 5)  # 2 is not trivial
    assert float(x + 1.0) == 7.0 and (c.add, c.trivial_add) == (7, 2)  # + 1 is not trivial
    r = c.wrap(16.0).sqrt()
    assert float(r) == 4.0 and r.counter is c and c.sqrt == 1
    assert float(c.wrap(9.0).sqrt()) == 3.0 and c.sqrt == 2
    s, co = c.sincos(0.5)
    assert (float(s), float(co)) == (math.sin(0.5), math.cos(0.5)) and c.trig == 2
    assert float((s * co).counter.wrap(1.0)) == 1.0
    assert c.nontrivial == 10 + 8 - 5 - 2
    assert c.as_dict() == {"mul": 11, "add": 7, "total": 18, "trivial_mul": 5,
                           "trivial_add": 2, "nontrivial": 11, "trig": 2, "sqrt": 2}  # fmt: skip


def test_vec3_primitives_against_numpy() -> None:
    from puma_pin.dynamics import vec3

    a, b = (1.0, -2.0, 3.0), (0.5, 4.0, -6.0)
    m = ((1.0, 2.0, 3.0), (4.0, 5.0, 6.5), (7.0, 8.5, 9.0))
    k = ((0.1, -0.2, 0.3), (1.5, 0.0, -2.0), (2.0, 3.0, 4.0))
    na, nb, nm, nk = map(np.array, (a, b, m, k))
    assert vec3.add(a, b) == tuple(na + nb)
    assert vec3.scale(2.5, a) == tuple(2.5 * na)
    assert vec3.dot(a, b) == float(na @ nb)
    assert vec3.cross(a, b) == tuple(np.cross(na, nb))
    assert vec3.matvec(m, a) == tuple(nm @ na)
    assert vec3.matvec_t(m, a) == tuple(nm.T @ na)
    np.testing.assert_array_equal(vec3.transpose(m), nm.T)
    np.testing.assert_allclose(vec3.matmul(m, k), nm @ nk, rtol=1e-15)
    np.testing.assert_array_equal(vec3.matadd(m, k), nm + nk)


def test_chain_snaps_twists_to_exact_values() -> None:
    # cos(pi/2) = 6e-17 is snapped to 0: the recursion then skips those products (counted as
    # trivial), and the results carry no round-off from the twists
    from puma_pin.dynamics.newton_euler import _snap, build_chain

    chain = build_chain(AKB86)
    assert [(k.ca, k.sa) for k in chain] == [(1.0, 0.0), (0.0, -1.0), (1.0, 0.0), (0.0, 1.0),
                                             (0.0, -1.0), (0.0, 1.0)]  # fmt: skip
    assert (_snap(5e-16), _snap(1.0 - 1e-16), _snap(-1.0 + 1e-16)) == (0.0, 1.0, -1.0)
    assert _snap(1e-14) == 1e-14 and _snap(0.5) == 0.5


def test_cholesky_solve_counts_its_square_roots() -> None:
    c = OpCounter()
    m = [[c.wrap(4.0), c.wrap(2.0)], [c.wrap(2.0), c.wrap(3.0)]]
    x = cholesky_solve(m, [c.wrap(2.0), c.wrap(1.0)])
    assert [float(v) for v in x] == [0.5, 0.0] and c.sqrt == 2
    assert all(isinstance(v, CountingFloat) for v in x)


def test_backends_refuse_a_non_parameter_set() -> None:
    for cls in (NewtonEulerDynamics, LagrangeEulerDynamics):
        with pytest.raises(TypeError, match=r"^params must be an ArmParameters, got str$"):
            cls("AKB86")  # type: ignore[arg-type]
        assert cls(GENERIC).params is GENERIC


def test_offsets_of_exactly_one_radian() -> None:
    # the offset branch at round values (the generic arm's offsets are not round)
    from dataclasses import replace

    params = AKB86.with_links([replace(k, theta=1.0) for k in AKB86.links], "offset 1 rad")
    q = np.array([0.1, -0.4, 0.7, 0.2, -0.3, 0.5])
    ref = PinocchioDynamics(params)
    for method in ("walker_orin_1", "walker_orin_3"):
        dyn = NewtonEulerDynamics(params, mass_matrix=method)
        np.testing.assert_allclose(dyn.gravity(q), ref.gravity(q), atol=TOL)
        np.testing.assert_allclose(dyn.mass_matrix(q), ref.mass_matrix(q), atol=TOL)
