"""What the study builds, read off the objects before any run: the compared controllers' gains
and update period by the rules ``compared_controllers`` states, the Slotine & Li and the
load-estimation schemes' start, truth, name and period, and the variant a run keeps."""

from __future__ import annotations

import numpy as np

from puma_pin.control.base import Gains
from puma_pin.study.run import build, compared_controllers, run_scenario
from puma_pin.study.scenarios import (
    COMPARED,
    CONTROLLERS,
    FULL_LOAD,
    LINK_INERTIAS,
    LOAD_ESTIMATION,
    NO_LOAD,
    THESIS,
    scenario,
)


def test_compared_controllers_follow_the_stated_rules() -> None:
    s = scenario(CONTROLLERS, NO_LOAD)
    out = compared_controllers(s)
    assert tuple(out) == COMPARED
    thesis = Gains.thesis()
    model = build(s.with_(scheme="craig")).baseline.model
    d = np.diag(model.mass_matrix(np.full(6, 0.1)))
    w = np.sqrt(thesis.kp)
    pd, pid = out["pd"], out["pid"]
    np.testing.assert_allclose(pd.gains.kp, thesis.kp * d)
    np.testing.assert_allclose(pd.gains.kv, thesis.kv * d)
    np.testing.assert_allclose(pid.gains.kp, 3 * w**2 * d)
    np.testing.assert_allclose(pid.gains.kv, 3 * w * d)
    np.testing.assert_allclose(pid.gains.ki, w**3 * d)
    np.testing.assert_array_equal(pid.integral_limit, 20.0)
    assert {name: c.period for name, c in out.items()} == dict.fromkeys(COMPARED, s.period)
    assert s.period != 0.001  # the default of the controllers' modules is not the case's


def test_slotine_li_starts_off_the_truth_by_the_initial_bias() -> None:
    s = scenario(NO_LOAD, THESIS).with_(scheme="slotine-li")
    setup = build(s)
    assert setup.adaptive_name == "slotine-li"
    assert setup.truth is not None and setup.truth.shape == (3,)
    np.testing.assert_allclose(setup.initial, setup.truth * (1.0 + s.initial_bias))
    assert s.initial_bias != 0.0


def test_load_estimation_updates_at_the_scenarios_period() -> None:
    s = scenario(LOAD_ESTIMATION, FULL_LOAD)
    setup = build(s)
    assert setup.adaptive.period == s.period != 0.001


def test_a_run_keeps_its_variant() -> None:
    r = run_scenario(NO_LOAD, LINK_INERTIAS, trials=1)
    assert r.scenario.variant == LINK_INERTIAS
    assert r.parameters != run_scenario(NO_LOAD, THESIS, trials=1).parameters


def test_every_controller_updates_at_another_period_too() -> None:
    s = scenario(CONTROLLERS, NO_LOAD).with_(period=0.002)  # not the modules' default, 5 ms
    out = compared_controllers(s)
    assert {name: c.period for name, c in out.items()} == dict.fromkeys(COMPARED, 0.002)
    load = scenario(LOAD_ESTIMATION, FULL_LOAD).with_(period=0.002)
    assert build(load).adaptive.period == 0.002
