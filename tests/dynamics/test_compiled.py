"""The compiled explicit model (numba, extra ``fast``) against the NumPy path."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics
from puma_pin.dynamics import compiled
from puma_pin.dynamics.interface import SingularMassMatrix
from strategies import accelerations, angles, velocities

VISCOUS, COULOMB = 0.1 * AKB86.motor_inertias, 0.05 * AKB86.motor_inertias


def _pair(constants: object, **kw: object) -> tuple[ExplicitDynamics, ExplicitDynamics]:
    return (
        ExplicitDynamics(constants, compiled=False, **kw),  # type: ignore[arg-type]
        ExplicitDynamics(constants, compiled=True, **kw),  # type: ignore[arg-type]
    )


@given(q=angles, qd=velocities, qdd=accelerations, m=st.floats(0.0, 3.0))
def test_single_calls_equal_the_numpy_path_bit_for_bit(
    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, m: float
) -> None:
    c = ExplicitConstants.from_parameters(AKB86.with_payload(m))
    slow, fast = _pair(c, viscous=VISCOUS, coulomb=COULOMB)
    assert fast.compiled and not slow.compiled
    for name, args in (
        ("inverse_dynamics", (q, qd, qdd)),
        ("mass_matrix", (q,)),
        ("gravity", (q,)),
        ("bias_torques", (q, qd)),
    ):
        np.testing.assert_array_equal(getattr(fast, name)(*args), getattr(slow, name)(*args))
    # Forward dynamics: the same Cholesky solve on both paths (interface.cholesky_solve and the
    # compiled cholesky_solve), so bit for bit too.
    tau = slow.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(fast.forward_dynamics(q, qd, tau), qdd, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(
        fast.forward_dynamics(q, qd, tau), slow.forward_dynamics(q, qd, tau)
    )


def test_batches_and_per_arm_constants_equal_the_numpy_path() -> None:
    rng = np.random.default_rng(3)
    n = 7
    q, qd, qdd = rng.uniform(-3, 3, (n, 6)), rng.uniform(-3, 3, (n, 6)), rng.uniform(-9, 9, (n, 6))
    base = ExplicitConstants.from_parameters(AKB86)
    table = np.array([base.scaled(b).vector for b in rng.uniform(-0.2, 0.2, n)])
    visc = VISCOUS * rng.uniform(0, 2, (n, 1))
    for constants, v in ((base, VISCOUS), (table, visc)):
        slow, fast = _pair(constants, viscous=v, coulomb=COULOMB)
        np.testing.assert_array_equal(
            fast.inverse_dynamics_batch(q, qd, qdd), slow.inverse_dynamics_batch(q, qd, qdd)
        )
        np.testing.assert_array_equal(fast.mass_matrix_batch(q), slow.mass_matrix_batch(q))
        np.testing.assert_array_equal(fast.gravity_batch(q), slow.gravity_batch(q))
        np.testing.assert_array_equal(
            fast.bias_torques_batch(q, qd), slow.bias_torques_batch(q, qd)
        )
        tau = slow.inverse_dynamics_batch(q, qd, qdd)
        np.testing.assert_allclose(fast.forward_dynamics_batch(q, qd, tau), qdd, atol=1e-9)
        np.testing.assert_array_equal(
            fast.forward_dynamics_batch(q, qd, tau), slow.forward_dynamics_batch(q, qd, tau)
        )
        np.testing.assert_array_equal(  # NumPy's batch rows are its single calls too
            slow.forward_dynamics_batch(q, qd, tau)[3],
            ExplicitDynamics(
                np.atleast_2d(slow.constants_table)[3 if len(slow.constants_table) > 1 else 0],
                np.atleast_2d(v)[3 if np.ndim(v) == 2 else 0], COULOMB, compiled=False,
            ).forward_dynamics(q[3], qd[3], tau[3]),
        )  # fmt: skip
    # A batch row equals the single call (the same compiled code) bit for bit.
    one = ExplicitDynamics(base, VISCOUS, COULOMB, compiled=True)
    tau = one.forward_dynamics_batch(q, qd, qdd)
    np.testing.assert_array_equal(tau[2], one.forward_dynamics(q[2], qd[2], qdd[2]))
    # with_parameters keeps the path.
    assert one.with_parameters(one.parameters()).compiled


def test_non_positive_definite_mass_matrix_raises_by_name() -> None:
    c = ExplicitConstants.from_parameters(AKB86).replace(Im1=-50.0, I1=-50.0)
    fast = ExplicitDynamics(c, compiled=True)
    with pytest.raises(SingularMassMatrix):
        fast.forward_dynamics(np.zeros(6), np.zeros(6), np.zeros(6))
    with pytest.raises(SingularMassMatrix, match="row 1"):
        ExplicitDynamics(
            np.array([ExplicitConstants.from_parameters(AKB86).vector, c.vector]), compiled=True
        ).forward_dynamics_batch(np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((2, 6)))


def test_environment_variable_turns_the_compiled_path_off() -> None:
    code = (
        "from puma_pin import ExplicitDynamics\n"
        "import sys; sys.exit(ExplicitDynamics.from_parameters().compiled)"
    )
    env = {**__import__("os").environ, compiled.ENVIRONMENT_VARIABLE: "0"}
    assert subprocess.run([sys.executable, "-c", code], env=env, check=False).returncode == 0
    env[compiled.ENVIRONMENT_VARIABLE] = "1"
    assert subprocess.run([sys.executable, "-c", code], env=env, check=False).returncode == 1


def test_compiled_without_numba_raises_a_named_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled, "available", lambda: False)
    assert not compiled.enabled()
    assert not ExplicitDynamics.from_parameters(AKB86).compiled
    with pytest.raises(compiled.CompiledPathUnavailable, match="numba"):
        ExplicitDynamics.from_parameters(AKB86, compiled=True)
