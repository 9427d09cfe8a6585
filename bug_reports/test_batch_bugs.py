"""Real bugs found while testing sim.batch (issue 14), as failing tests; not in testpaths, run with
``PYTHONPATH=src python -m pytest bug_reports/test_batch_bugs.py``. Library code left unchanged.

1-3: the loop path of simulate_batch (method="loop", also what method="auto"
runs without numba for fewer than 8 arms): it disagrees with the NumPy and compiled paths and
with its docstring on stop_t, and on the state / metrics / joint of an arm that diverged."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin.control.adaptive import Adaptation
from puma_pin.control.base import Gains
from puma_pin.dynamics.explicit import NAMES, ExplicitConstants, ExplicitDynamics
from puma_pin.model.parameters import AKB86
from puma_pin.sim.batch import BatchControl, simulate_batch
from puma_pin.sim.simulate import SimulationDiverged, SimulationSettings
from puma_pin.trajectory.paths import thesis_path

TRUTH = ExplicitConstants.from_parameters(AKB86)


def _heavy() -> np.ndarray:
    k: np.ndarray = TRUTH.vector.copy()
    k[NAMES.index("g1") :] *= 400.0  # 400 times the gravity the controller expects: it falls
    return k


PLANT = ExplicitDynamics(np.array([TRUTH.vector, _heavy()]), compiled=False)
CONTROL = BatchControl(ExplicitDynamics(TRUTH, compiled=False), Gains.thesis())
S = SimulationSettings(duration=0.1, divergence=20.0)


def test_stop_t_is_the_runs_end_for_arms_that_ran_to_the_end() -> None:
    # BatchResult docstring: "stop_t (N,) when each arm stopped (the run's end for status 0)"
    for method in ("numpy", "loop"):
        res = simulate_batch(PLANT, CONTROL, thesis_path(), S, method=method, on_divergence="mark")
        assert res.status[0] == 0
        assert res.stop_t[0] == pytest.approx(0.1), method  # loop: 0.0


def test_a_diverged_arm_reports_where_it_stopped_on_every_path() -> None:
    a, b = (
        simulate_batch(PLANT, CONTROL, thesis_path(), S, method=m, on_divergence="mark")
        for m in ("numpy", "loop")
    )
    assert a.status.tolist() == b.status.tolist() == [0, 1]
    for f in ("q_end", "qd_end", "max_abs_e", "final_e", "rms_e"):
        np.testing.assert_allclose(getattr(b, f)[1], getattr(a, f)[1], atol=1e-12, err_msg=f)
    # loop: all zeros for the diverged arm


def test_the_raised_error_names_the_diverging_joint_on_every_path() -> None:
    joints = []
    for method in ("numpy", "loop"):
        with pytest.raises(SimulationDiverged) as info:
            simulate_batch(PLANT, CONTROL, thesis_path(), S, method=method)
        joints.append(info.value.joint)
    assert joints[0] == 1 and joints[1] == joints[0]  # loop: 0 (argmax of zeros)


def test_batch_control_refuses_text_and_booleans_by_name_like_adaptation() -> None:
    # 4: _rows converts to float64 before check_batch, so check_batch's refusal of text and
    # booleans (what Adaptation's check_vector does for the same numbers) never fires.
    a = Adaptation(("Im1", "Im2"), [1.0, 2.0], [0.5, 0.5], [5.0, 9.0])
    model = ExplicitDynamics(TRUTH, compiled=False)
    with pytest.raises(TypeError, match="lower"):
        Adaptation(("Im1", "Im2"), [1.0, 2.0], ["0.5", "0.5"], [5.0, 9.0])  # refused: passes
    with pytest.raises(TypeError, match="estimates"):
        BatchControl(model, Gains.thesis(), a, np.array(["1.0", "2.0"]))  # accepted as floats
    with pytest.raises(TypeError, match="estimates"):
        BatchControl(model, Gains.thesis(), a, np.array([True, True]))  # accepted as 1.0
