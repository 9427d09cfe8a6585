"""The robustness sweep: the same numbers whatever runs the chunks; the command."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from puma_pin.cli.main import main
from puma_pin.dynamics.explicit import INERTIAL, NAMES, QUOTED_AKB86
from puma_pin.study.robustness import (
    SPREAD_AKB86,
    RobustnessSettings,
    run_robustness,
    sample_constants,
)

FIELDS = (
    "plants",
    "ct_max",
    "ct_final",
    "ad_max",
    "ad_final",
    "estimates",
    "ct_status",
    "ad_status",
)
SETTINGS = RobustnessSettings(samples=12, spread=0.2, seed=7, trials=2, chunk=5)


def _same(a: object, b: object) -> None:
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


def test_the_sweep_is_the_same_serial_with_processes_and_on_a_dask_cluster() -> None:
    import distributed  # the test extra installs the 'cluster' extra's dask.distributed

    serial = run_robustness(SETTINGS)
    assert serial.ok.all() and serial.ct_max.shape == (12, 6)
    with ProcessPoolExecutor(max_workers=2) as pool:
        _same(run_robustness(SETTINGS, pool), serial)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        done: list[int] = []
        _same(run_robustness(SETTINGS, client.get_executor(), done.append), serial)
        assert sorted(done)[-1] == 12 and len(done) == 3
    # the chunk size does not change the numbers either
    _same(run_robustness(RobustnessSettings(**{**SETTINGS.__dict__, "chunk": 12})), serial)


def test_samples_follow_the_spread() -> None:
    plants, nominal = sample_constants(RobustnessSettings(samples=400, spread=0.1, seed=1))
    idx = [NAMES.index(n) for n in INERTIAL]
    rel = plants[:, idx] / nominal[idx] - 1.0
    assert np.all(np.abs(rel) <= 0.1 + 1e-12) and np.abs(rel).max() > 0.09
    rest = [i for i in range(33) if i not in idx]
    np.testing.assert_array_equal(plants[:, rest], np.tile(nominal[rest], (400, 1)))
    quoted, _ = sample_constants(RobustnessSettings(samples=400, spread=SPREAD_AKB86, seed=1))
    pm = np.array([QUOTED_AKB86[n][1] for n in INERTIAL])
    assert np.all(np.abs(quoted[:, idx] - nominal[idx]) <= pm * (1 + 1e-12))
    assert "AKB86 quoted" in RobustnessSettings(spread=SPREAD_AKB86).label


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"samples": 0}, "samples"),
        ({"spread": -0.1}, "spread"),
        ({"spread": "lots"}, "spread"),
        ({"trials": 1.5}, "trials"),
        ({"payload": -1.0}, "payload"),
    ],
)
def test_bad_settings_raise_named_errors(kw: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        RobustnessSettings(**kw)


def test_the_command_writes_table_and_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r"
    code = main(["robustness", "--samples", "6", "--spread", "akb86", "--trials", "1",
                 "--chunk", "3", "--workers", "0", "--out", str(out)])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "AKB86 quoted" in text and "| adaptive | 3 |" in text
    assert (out / "table.md").read_text(encoding="utf-8") == text
    assert (out / "histograms.png").stat().st_size > 10_000
    with pytest.raises(SystemExit):
        main(["robustness", "--spread", "wide"])
