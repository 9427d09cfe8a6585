"""``puma-pin study``'s wiring, in-process with the work replaced: the pool it asks for, the
progress bar's unit and the ticks it counts, the scenarios it hands the study, the executor
and callback it passes, and the option a failure is reported under. No study is run."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from puma_pin import cli
from puma_pin._io import OutputError
from puma_pin.cli import progress, workers
from puma_pin.cli import study as command
from puma_pin.report import animation
from puma_pin.report import study as report
from puma_pin.study import run


class Stop(Exception):
    """Raised by the fake study: the test has seen what it needs."""


@pytest.fixture
def seen(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    out: dict[str, Any] = {"ticks": []}
    pool = object()

    @contextlib.contextmanager
    def fake_pool(processes: int) -> Iterator[object]:
        out["processes"] = processes
        yield pool

    @contextlib.contextmanager
    def fake_bar(total: int, desc: str, **kw: Any) -> Iterator[Any]:
        out["bar"] = (total, desc, kw)
        yield lambda name, done: out["ticks"].append((name, done))

    def fake_study(todo: Any, executor: Any = None, tick: Any = None, **kw: Any) -> Any:
        out["study"] = (list(todo), executor is pool, kw)
        tick(None)
        tick(None)
        raise Stop

    monkeypatch.setattr(workers, "process_pool", fake_pool)
    monkeypatch.setattr(progress, "progress_bar", fake_bar)
    monkeypatch.setattr(run, "run_study", fake_study)
    return out


def test_the_pool_bar_and_study_are_wired(seen: dict[str, Any], tmp_path: Path) -> None:
    with pytest.raises(Stop):
        cli.main(["study", "--out", str(tmp_path), "--jobs", "3", "--trials", "2"])
    todo = command.specs(None, True)
    assert seen["processes"] == 3
    assert seen["bar"] == (len(todo), "study", {"quiet": False, "unit": "scenario"})
    assert seen["study"] == (todo, True, {"trials": 2})
    assert seen["ticks"] == [("scenarios", 1), ("scenarios", 2)]
    assert len(todo) > len(command.specs(None, False))  # the sensitivity variants are in


def test_one_job_runs_serially(seen: dict[str, Any], tmp_path: Path) -> None:
    with pytest.raises(Stop):
        cli.main(["study", "--out", str(tmp_path), "--jobs", "1", "--no-sensitivity"])
    assert seen["processes"] == 0
    assert seen["study"] == (command.specs(None, False), True, {})


def test_an_unwritable_output_is_reported_under_out(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    monkeypatch.setattr(run, "run_study", lambda *a, **k: object())

    def full(*a: Any, **k: Any) -> Any:
        raise OutputError(tmp_path / "table.csv", "no space left")

    monkeypatch.setattr(report, "write_study", full)
    status = cli.main(["study", "--out", str(tmp_path), "--jobs", "1", "--quiet"])
    assert status == 2
    assert capsys.readouterr().err == (
        f"puma-pin study: error: --out: cannot write {tmp_path / 'table.csv'}: no space left\n"
    )


def test_animate_without_the_viewer_is_refused_before_any_work(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    def missing() -> None:
        raise animation.VizUnavailable("meshcat is not installed")

    monkeypatch.setattr(animation, "require_viz", missing)
    monkeypatch.setattr(run, "run_study", lambda *a, **k: pytest.fail("the study ran"))
    status = cli.main(["study", "--out", str(tmp_path), "--animate"])
    assert status == 2
    assert capsys.readouterr().err == "puma-pin study: error: --animate: meshcat is not installed\n"


def test_the_quoted_command_names_every_flag_set() -> None:
    args = argparse.Namespace(out=Path("o"), scenario=["no-load"], trials=3, no_sensitivity=True,
                              no_figures=True, save_runs=True, animate=True)  # fmt: skip
    assert command._command(args) == (
        "puma-pin study --out o --scenario no-load --trials 3 --no-sensitivity --no-figures "
        "--save-runs --animate"
    )
