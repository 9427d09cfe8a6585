"""The study's consensus-arm variant: the consensus set as the true arm, the model from it."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import CONSENSUS, ExplicitConstants, ExplicitDynamics
from puma_pin.study.run import build
from puma_pin.study.scenarios import CONSENSUS_ARM, scenario


def test_the_plant_is_the_consensus_arm_with_its_friction_and_the_model_is_derived_from_it() -> (
    None
):
    s = scenario("full-load", CONSENSUS_ARM)
    assert s.arm == "consensus" and s.payload == 2.3
    setup = build(s)
    truth = ExplicitDynamics.from_parameters(CONSENSUS.with_payload(2.3), compiled=False)
    rng = np.random.default_rng(4)
    q, qd, qdd = rng.uniform(-1, 1, (3, 6))
    np.testing.assert_array_equal(
        setup.plant.inverse_dynamics(q, qd, qdd), truth.inverse_dynamics(q, qd, qdd)
    )
    up, down = setup.plant.friction(np.full(6, 0.5)), setup.plant.friction(np.full(6, -0.5))
    assert up[0] != -down[0]  # joint 1's Coulomb levels differ by direction (asymmetric)
    model = ExplicitConstants.from_parameters(CONSENSUS).scaled(0.1)
    k = setup.baseline.model.constants
    for name in ("I1", "I2", "g1"):  # the model: the consensus arm's constants +10 % (no load)
        assert k[name] == pytest.approx(model[name], rel=1e-15)
    np.testing.assert_allclose(setup.truth, truth.parameters()[[22, 23, 24]], rtol=1e-15)


def test_a_set_with_its_own_friction_refuses_the_thesis_friction_and_quoted_constants() -> None:
    base = scenario("no-load")
    with pytest.raises(ValueError, match=r"Scenario\.arm 'consensus' carries its own friction"):
        base.with_(arm="consensus", friction=True)
    with pytest.raises(ValueError, match=r"Scenario\.arm 'consensus'"):
        base.with_(arm="consensus", constants="quoted")
    with pytest.raises(ValueError, match=r"Scenario\.arm must be one of"):
        base.with_(arm="toolbox")
