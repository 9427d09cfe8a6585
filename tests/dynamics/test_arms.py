"""Arms.solve_mass (dynamics/arms.py): ``M(q_i)^-1 rhs_i`` in one compiled call on compiled
explicit arms, the numbers of ``solve_spd_rows(mass_matrix(q), rhs)`` bit for bit, on every
kind of arms; a mass matrix that is not positive definite is named.
"""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, ExplicitDynamics
from puma_pin.dynamics import compiled
from puma_pin.dynamics.arms import arms_of, solve_spd_rows
from puma_pin.dynamics.interface import SingularMassMatrix
from puma_pin.dynamics.pinocchio_backend import PinocchioDynamics

KINDS = [False, True] if compiled.enabled() else [False]


def _rows(arms: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(arms)
    return rng.uniform(-2, 2, (arms, 6)), rng.uniform(-50, 50, (arms, 6))


@pytest.mark.parametrize("flag", KINDS)
@pytest.mark.parametrize("arms", [1, 3, 30])
def test_solve_mass_is_the_mass_matrix_solved_bit_for_bit(flag: bool, arms: int) -> None:
    models = [
        ExplicitDynamics.from_parameters(AKB86.with_payload(0.4 * i), compiled=flag)
        for i in range(arms)
    ]
    a = arms_of(models)
    q, rhs = _rows(arms)
    got = a.solve_mass(q, rhs)
    np.testing.assert_array_equal(got, solve_spd_rows(a.mass_matrix(q), rhs))
    assert arms == 1 or not np.allclose(got[0], got[1])  # rows are not mixed up


def test_solve_mass_on_other_backends_is_the_generic_solve() -> None:
    a = arms_of([PinocchioDynamics(AKB86), PinocchioDynamics(AKB86.with_payload(1.0))])
    q, rhs = _rows(2)
    np.testing.assert_array_equal(a.solve_mass(q, rhs), solve_spd_rows(a.mass_matrix(q), rhs))


@pytest.mark.parametrize("flag", KINDS)
def test_a_mass_matrix_not_positive_definite_is_named(flag: bool) -> None:
    bad = ExplicitConstants.from_parameters(AKB86).replace(Im1=-50.0, I1=-50.0)
    good = ExplicitDynamics.from_parameters(AKB86, compiled=flag)
    a = arms_of([good, good, ExplicitDynamics(bad, compiled=flag)])
    q, rhs = _rows(3)
    with pytest.raises(SingularMassMatrix, match=r"the batch is not positive definite \(row 2\)"):
        a.solve_mass(q, rhs)
    with pytest.raises(SingularMassMatrix, match="not positive definite"):
        arms_of([ExplicitDynamics(bad, compiled=flag)]).solve_mass(q[:1], rhs[:1])
