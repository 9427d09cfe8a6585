"""The robustness sweep: the same numbers whatever runs the chunks; each arm its own run; the
command and its options.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from puma_pin import ExplicitDynamics, thesis_path
from puma_pin.cli.main import main
from puma_pin.control.adaptive import Adaptation, CraigAdaptive
from puma_pin.control.base import Gains
from puma_pin.control.registry import CONTROLLERS
from puma_pin.dynamics.explicit import INERTIAL, NAMES, QUOTED_AKB86
from puma_pin.report.robustness import format_robustness
from puma_pin.sim.simulate import Sensing, SimulationSettings, run_trials
from puma_pin.study import robustness as robustness_module
from puma_pin.study.robustness import (
    SPREAD_AKB86,
    RobustnessResult,
    RobustnessSettings,
    run_robustness,
    sample_constants,
)

SETTINGS = RobustnessSettings(
    samples=12, spread=0.2, seed=7, trials=2, chunk=5,
    controllers=("computed-torque", "adaptive", "str"),
)  # fmt: skip
RUN_FIELDS = ("name", "trials", "max_e", "final_e", "status", "record_names", "record")


def _same(a: RobustnessResult, b: RobustnessResult) -> None:
    np.testing.assert_array_equal(a.plants, b.plants)
    assert [r.name for r in a.runs] == [r.name for r in b.runs]
    for ra, rb in zip(a.runs, b.runs, strict=True):
        for f in RUN_FIELDS:
            np.testing.assert_array_equal(getattr(ra, f), getattr(rb, f), err_msg=f"{ra.name} {f}")


@pytest.mark.slow
def test_the_sweep_is_the_same_serial_with_processes_and_on_a_dask_cluster() -> None:
    import distributed  # the test extra installs the 'cluster' extra's dask.distributed

    serial = run_robustness(SETTINGS)
    assert serial.ok.all() and serial["str"].max_e.shape == (12, 6)
    assert [r.trials for r in serial.runs] == [1, 2, 2]  # computed torque learns nothing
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
    _same(run_robustness(replace(SETTINGS, chunk=12)), serial)


def _own_controller(name: str, nominal: np.ndarray, spread: float) -> Any:
    """The controller a sampled arm runs, built here: the registry's on the nominal model, but
    Craig's adaptive law adapts Im1..Im3 within the sampling range (the sweep's rule)."""
    model = ExplicitDynamics(nominal)
    if name != "adaptive":
        return CONTROLLERS[name](model, Gains.thesis())
    im = nominal[[NAMES.index(p) for p in ("Im1", "Im2", "Im3")]]
    adaptation = Adaptation(("Im1", "Im2", "Im3"), (2.0, 2.0, 0.2), im * (1 - spread),
                            im * (1 + spread))  # fmt: skip
    return CraigAdaptive(model, Gains.thesis(), adaptation)


def _check_arm(result: RobustnessResult, i: int) -> None:
    """Arm i of the sweep equals its own run(s) through ``run_trials``, to 1e-12."""
    s = result.settings
    plants, nominal = sample_constants(s)
    sim = SimulationSettings(sensing=s.sensing)
    for run in result.runs:
        c = _own_controller(run.name, nominal, float(s.spread))
        own = run_trials(run.trials, ExplicitDynamics(plants[i]), c, thesis_path(), sim)[-1]
        np.testing.assert_allclose(run.max_e[i], np.abs(own.e).max(axis=0), rtol=0, atol=1e-12)
        np.testing.assert_allclose(run.final_e[i], own.e[-1], rtol=0, atol=1e-12)
        assert run.record_names == own.record_names and run.status[i] == 0
        np.testing.assert_allclose(run.record[i], own.record[-1], rtol=1e-12, atol=1e-12)


@pytest.mark.slow
def test_a_sweep_of_other_controllers_each_arm_its_own_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    got: list[RobustnessResult] = []

    def keep(*args: Any, **kwargs: Any) -> RobustnessResult:
        got.append(run_robustness(*args, **kwargs))
        return got[-1]

    monkeypatch.setattr(robustness_module, "run_robustness", keep)
    names = ["pd", "mrac", "str", "lpac", "lpac-pd"]
    out = tmp_path / "r"
    code = main(["robustness", "--samples", "4", "--spread", "0.2", "--trials", "2",
                 "--controllers", ",".join(names), "--chunk", "3", "--workers", "0", "--quiet",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    (result,) = got
    assert result.settings.controllers == tuple(names) and result.ok.all()
    assert [r.trials for r in result.runs] == [1, 2, 2, 2, 2]  # PD learns nothing
    text = capsys.readouterr().out
    assert "| joint | pd | mrac | str | lpac | lpac-pd |" in text  # one column each
    assert all(f"| {n} | 6 |" in text for n in names)  # and their rows of detail
    assert "Adapted estimates" not in text  # no controller here estimates model parameters
    assert (out / "histograms.png").stat().st_size > 10_000
    _check_arm(result, 3)  # in the second chunk
    # what they do differs: PD (no model but gravity) lags far behind on joints 1 and 2
    assert result["pd"].max_e[:, :2].min() > 10 * max(r.max_e[:, :2].max() for r in result.runs[1:])


def test_the_default_sweep_keeps_todays_rule_and_sensing_reaches_the_runs() -> None:
    settings = RobustnessSettings(samples=3, spread=0.1, seed=2, trials=2, chunk=2)
    assert settings.controllers == ("computed-torque", "adaptive")
    sensed = replace(settings, sensing=Sensing(1e-3, "differenced"))
    exact, coarse = run_robustness(settings), run_robustness(sensed)
    for result in (exact, coarse):
        _check_arm(result, 0)
        _check_arm(result, 2)
    assert exact["adaptive"].record_names == ("Im1", "Im2", "Im3")
    for a, b in zip(exact.runs, coarse.runs, strict=True):
        assert np.abs(a.final_e - b.final_e).max() > 1e-5, a.name


def test_an_arm_that_stops_leaves_the_later_trials_and_the_others_go_on() -> None:
    # +-90 % on every inertial constant and 20 kg: arm 4's mass matrix is not positive definite
    settings = RobustnessSettings(samples=6, spread=0.9, payload=20.0, trials=2, chunk=6,
                                  controllers=("adaptive", "mrac"))  # fmt: skip
    result = run_robustness(settings)
    for run in result.runs:
        assert run.status.tolist() == [0, 0, 0, 0, 2, 0], run.name
    assert result.ok.tolist() == [True] * 4 + [False, True]
    _check_arm(result, 5)  # stepped beside arm 4 in trial 1, without it in trial 2
    assert "(stopped: adaptive 1, mrac 1)" in format_robustness(result)


def test_the_command_passes_sensing_and_refuses_bad_options_by_name(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[RobustnessSettings] = []

    class Reached(Exception):
        pass

    def stop(settings: RobustnessSettings, *args: Any) -> None:
        seen.append(settings)
        raise Reached

    monkeypatch.setattr(robustness_module, "run_robustness", stop)
    with pytest.raises(Reached):
        main(["robustness", "--encoder-resolution", "0.002", "--velocity", "differenced",
              "--controllers", " mrac, pid", "--workers", "0", "--quiet"])  # fmt: skip
    assert seen[0].sensing == Sensing(0.002, "differenced")
    assert seen[0].controllers == ("mrac", "pid")
    capsys.readouterr()
    for argv, words in (
        (["--controllers", "pd,fast"], ["--controllers", "'fast'", "mrac", "lpac-pd"]),
        (["--controllers", "slotine-li"], ["--controllers", "'slotine-li'", "coriolis_matrix"]),
        (["--controllers", "pd,pd"], ["--controllers", "pd repeated"]),
        (["--controllers", ""], ["--controllers", "unknown ''"]),
        (["--velocity", "measured"], ["--velocity", "differenced"]),
        (["--encoder-resolution", "-1"], ["--encoder-resolution", "(rad)"]),
    ):
        with pytest.raises(SystemExit) as stopped:
            main(["robustness", *argv])
        err = capsys.readouterr().err
        assert stopped.value.code == 2 and len(err.splitlines()) == 1, err
        assert all(w in err for w in words), (argv, err)
    assert "slotine-li" not in err.split("expected")[-1]  # not offered among the valid ones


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
        ({"method": "loop"}, "method"),
        ({"controllers": ("pd", "nope")}, "controllers: unknown 'nope'; expected .*mrac"),
        ({"controllers": ("slotine-li",)}, "controllers: 'slotine-li' .*coriolis_matrix"),
        ({"controllers": ("pd", "pd")}, "controllers: each controller once"),
        ({"controllers": ()}, "controllers must be a non-empty"),
        ({"controllers": "pd"}, "controllers must be a non-empty sequence"),
    ],
)
def test_bad_settings_raise_named_errors(kw: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        RobustnessSettings(**kw)
    with pytest.raises(TypeError, match="sensing must be Sensing"):
        RobustnessSettings(sensing=0.001)  # type: ignore[arg-type]


@pytest.mark.slow
def test_the_command_writes_table_and_figure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r"
    code = main(["robustness", "--samples", "6", "--spread", "akb86", "--trials", "1",
                 "--chunk", "3", "--workers", "0", "--out", str(out)])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "AKB86 quoted" in text and "| adaptive | 3 |" in text
    assert "| joint | computed-torque | adaptive |" in text and "Im1 " in text
    assert (out / "table.md").read_text(encoding="utf-8") == text
    assert (out / "histograms.png").stat().st_size > 10_000
    with pytest.raises(SystemExit):
        main(["robustness", "--spread", "wide"])
