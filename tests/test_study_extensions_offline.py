"""The identification extension split in two: the part that reads no study, computed beside
the runs (``offline_identification``), completed by ``identification(study, offline=...)``."""

from __future__ import annotations

import numpy as np

from puma_pin.study.extensions import identification, offline_identification
from puma_pin.study.run import StudyResult, run_study


def test_identification_from_an_offline_part_equals_the_whole_computed_at_once() -> None:
    study = run_study([("convergence", "thesis"), ("no-load", "thesis")], trials=1)
    offline = offline_identification()
    assert offline.adapted == ()
    whole = identification(study)
    split = identification(study, offline=offline)
    assert whole is not None and split is not None
    assert [a.scenario for a in split.adapted] == ["convergence", "no-load"]
    assert split.labels == whole.labels
    np.testing.assert_array_equal(split.truth, whole.truth)
    for p, q in zip(split.paths, whole.paths, strict=True):
        assert p.path == q.path
        np.testing.assert_array_equal(p.estimate, q.estimate)
        np.testing.assert_array_equal(p.relative_std, q.relative_std)
    for a, b in zip(split.adapted, whole.adapted, strict=True):
        assert (a.scenario, a.variant, a.parameters) == (b.scenario, b.variant, b.parameters)
        np.testing.assert_array_equal(a.estimate, b.estimate)


def test_without_the_convergence_scenario_there_is_no_identification() -> None:
    study = run_study([("no-load", "thesis")], trials=1)
    assert identification(study) is None
    assert identification(StudyResult(())) is None
