"""``puma-pin study`` in-process on a reduced run: which scenarios it runs, what it prints, the
files it writes and the command line it quotes, each against the study run directly with the
same reduced settings (no-load, 2 trials, no sensitivity, no figures).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import puma_pin
from puma_pin import cli
from puma_pin._io import OutputError
from puma_pin.cli import progress, workers
from puma_pin.cli import study as command
from puma_pin.cli.main import main
from puma_pin.cli.study import specs
from puma_pin.report import animation
from puma_pin.report import study as report
from puma_pin.report.study import FILES, run_file_name
from puma_pin.study import run, scenarios
from puma_pin.study.controllers import CLAIMS, TIMED_CLAIMS
from puma_pin.study.findings import all_findings
from puma_pin.study.run import StudyResult, run_study

REDUCED = ["--scenario", "no-load", "--trials", "2", "--no-sensitivity", "--no-figures"]


@pytest.fixture(scope="module")
def direct() -> StudyResult:
    return run_study([(scenarios.NO_LOAD, scenarios.THESIS)], trials=2)


def _study(capsys: pytest.CaptureFixture[str], out: Path, *extra: str) -> tuple[int, str]:
    status = cli.main(["study", "--out", str(out), *REDUCED, "--jobs", "1", *extra])
    return status, capsys.readouterr().out


def test_specs_are_the_data_in_the_reports_order_and_filtered_by_name() -> None:
    base = [(s.name, s.variant) for s in scenarios.THESIS_SCENARIOS]
    base += [(s.name, s.variant) for s in scenarios.EXTENSIONS]
    base += [(s.name, s.variant) for s in scenarios.COMPARISON]
    assert specs(None, False) == base
    varied = [(n, v.name) for v in scenarios.VARIANTS for n in v.scenarios]
    assert varied and specs(None, True) == base + varied
    assert specs([], False) == base  # an empty selection is no selection
    chosen = [scenarios.NO_LOAD, scenarios.CONVERGENCE]
    assert specs(chosen, True) == [s for s in base + varied if s[0] in chosen]
    assert {v for _, v in specs(chosen, True)} > {scenarios.THESIS}


def test_the_command_prints_each_thesis_verdict_and_the_counts(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, direct: StudyResult
) -> None:
    status, out = _study(capsys, tmp_path)
    assert status == 0
    lines = out.splitlines()
    expected = [f"{f.verdict:>15}  {f.key}" for f in all_findings(direct)["thesis"]]
    assert lines[:-1] == expected
    assert any(f.verdict != "not run" for f in all_findings(direct)["thesis"])
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted(set(FILES) - {"RANKING.md"})  # no comparison case ran
    assert re.fullmatch(
        rf"1 scenario runs in \d+\.\d s, files in \d+\.\d s: {len(written)} files in "
        rf"{re.escape(str(tmp_path))}/ \(start with {re.escape(str(tmp_path / 'REPORT.md'))}\)",
        lines[-1],
    ), lines[-1]


def test_the_files_hold_the_reduced_runs_numbers(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, direct: StudyResult
) -> None:
    _study(capsys, tmp_path, "--quiet")
    with open(tmp_path / "table.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {(r["scenario"], r["variant"]) for r in rows} == {("no-load", "thesis")}
    assert {int(r["trial"]) for r in rows} == {0, 1, 2}
    run = direct.results[0].runs[-1]
    last = [r for r in rows if r["trial"] == "2"]
    assert [float(r["max_abs_e_deg"]) for r in last] == pytest.approx(run.max_abs_deg, rel=1e-11)


def test_report_quotes_the_command_that_reproduces_the_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    _study(capsys, tmp_path, "--quiet", "--save-runs")
    command = (
        f"puma-pin study --out {tmp_path} --scenario no-load --trials 2 --no-sensitivity "
        "--no-figures --save-runs"
    )
    report = (tmp_path / "REPORT.md").read_text()
    assert f"This run: `{command}`" in report
    assert f"    {command}\n" in report


def test_the_command_without_options_is_quoted_bare(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    direct: StudyResult,
) -> None:
    """Without --scenario or --trials the command adds nothing for them (the runner is
    replaced by the reduced run already made, so only the quoting is the command's)."""
    from puma_pin.study import run as run_module

    monkeypatch.setattr(run_module, "run_study", lambda todo, *a, **k: direct)
    assert cli.main(["study", "--out", str(tmp_path), "--quiet", "--no-figures"]) == 0
    report = (tmp_path / "REPORT.md").read_text()
    assert f"This run: `puma-pin study --out {tmp_path} --no-figures`:" in report
    capsys.readouterr()


def test_saved_runs_are_every_trial_by_name(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, direct: StudyResult
) -> None:
    _study(capsys, tmp_path, "--save-runs")
    r = direct.results[0]
    expected = {run_file_name(r, run.controller, run.trial) for run in r.runs}
    assert len(expected) == 3
    assert {p.name for p in (tmp_path / "runs").iterdir()} == expected


def test_quiet_prints_nothing(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    status, out = _study(capsys, tmp_path, "--quiet")
    assert status == 0 and out == ""
    assert (tmp_path / "REPORT.md").is_file()


def test_the_comparison_prints_the_chapter5_claims_and_writes_the_ranking(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    case = scenarios.COMPARISON[0]
    quick = ["--trials", "1", "--no-sensitivity", "--no-figures", "--jobs", "1"]
    status = cli.main(["study", "--out", str(tmp_path), "--scenario", case.name, *quick])
    out = capsys.readouterr().out.splitlines()
    assert status == 0
    claims = out[len(all_findings(StudyResult(()))["thesis"]) : -1]
    assert [line.split("  ")[-1] for line in claims] == [c.key for c in CLAIMS]
    ranking = (tmp_path / "RANKING.md").read_text()
    rows = re.findall(r"^\| (C\d[^|]*?) +\| ([a-z ]+?) +\|$", ranking, re.M)
    untimed = [c.key for c in CLAIMS if c.key not in TIMED_CLAIMS]
    assert [key for key, _ in rows] == untimed
    for key, verdict in rows:
        assert f"{verdict:>15}  {key}" in claims


# --- ``puma-pin study`` stopped while its pool draws the figures: the previous files stay as they
# were, no hidden staging folder is left, and the command exits as on any SIGTERM.
#
# A real ``python -m puma_pin`` process and a real signal, sent once the study has begun writing
# (its staging folder exists in --out: the figures are then queued on the pool). The bound is
# generous: this tests the handling of the signal, not a speed.


SRC = Path(puma_pin.__file__).resolve().parents[1]
START = 120.0  # seconds at most until the study writes (two workers, one scenario)
BOUND = 30.0  # seconds from the signal to the exit


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_sigterm_while_the_figures_are_drawn_leaves_the_previous_files(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    (out / "REPORT.md").write_text("the previous report\n", encoding="utf-8")
    (out / "figures" / "path.png").write_bytes(b"the previous figure")
    before = _snapshot(out)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]),
    }
    args = ["study", "--scenario", "controllers", "--no-sensitivity", "--trials", "1"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "puma_pin", *args, "--jobs", "2", "--quiet", "--out", str(out)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + START
        while not [p for p in out.iterdir() if p.name.startswith(".puma-pin-study-")]:
            assert proc.poll() is None, "the study ended before it began writing"
            assert time.monotonic() < deadline, f"the study did not begin writing in {START} s"
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGTERM)
        try:
            status = proc.wait(BOUND)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"still running {BOUND} s after the signal") from None
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert status == 128 + signal.SIGTERM
    assert _snapshot(out) == before
    assert sorted(p.name for p in out.iterdir()) == ["REPORT.md", "figures"]


# --- ``puma-pin study`` on two processes writes what it writes on one, byte for byte: the runs ---
# dealt by batch, the identification beside them, the figures drawn on the pool.


# the convergence scenario (its identification), a thesis scenario and a case of the
# controller comparison, in two batches
ARGS = ["--scenario", "convergence", "--scenario", "no-load", "--scenario", "controllers",
        "--trials", "1", "--quiet"]  # fmt: skip


def _files(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


@pytest.mark.slow
def test_two_processes_write_the_files_of_one(tmp_path: Path) -> None:
    one, two = tmp_path / "one", tmp_path / "two"
    assert main(["study", "--out", str(one), *ARGS, "--jobs", "1"]) == 0
    assert main(["study", "--out", str(two), *ARGS, "--jobs", "2"]) == 0
    a, b = _files(one), _files(two)
    assert "figures/identification.png" in a and "figures/controllers_no-load.png" in a
    assert a.keys() == b.keys()
    report = "REPORT.md"
    for name in a:
        if name in (report, "RANKING.md"):
            continue  # they quote the command (--out) and the measured cost of an update
        assert a[name] == b[name], name
    figures = [[x for x in f[report].decode().splitlines() if x.startswith("![")] for f in (a, b)]
    assert figures[0] == figures[1]  # in the report's order
    assert sorted(figures[0]) == [f"![{n[8:]}]({n})" for n in a if n.startswith("figures/")]


# --- ``puma-pin study``'s wiring, in-process with the work replaced: the pool it asks for, the ---
# progress bar's unit and the ticks it counts, the scenarios it hands the study, the executor
# and callback it passes, and the option a failure is reported under. No study is run.


class Stop(Exception):
    """Raised by the fake study: the test has seen what it needs."""


@pytest.fixture
def seen(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    out: dict[str, Any] = {"ticks": [], "submitted": []}

    class Pool:
        def submit(self, fn: Any, *args: Any) -> None:
            out["submitted"].append(fn.__name__)

    pool = Pool()

    @contextlib.contextmanager
    def fake_pool(processes: int) -> Iterator[object]:
        out["processes"] = processes
        yield pool if processes else None  # as process_pool: 0 runs serially

    @contextlib.contextmanager
    def fake_bar(total: int, desc: str, **kw: Any) -> Iterator[Any]:
        out["bar"] = (total, desc, kw)
        yield lambda name, done: out["ticks"].append((name, done))

    def fake_study(todo: Any, executor: Any = None, tick: Any = None, **kw: Any) -> Any:
        out["study"] = (list(todo), executor, kw)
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
    assert seen["study"][0] == todo
    assert seen["study"][1] is not None and seen["study"][2] == {"trials": 2}
    assert seen["ticks"] == [("scenarios", 1), ("scenarios", 2)]
    # the offline identification is queued on the pool once, at the first finished batch
    assert seen["submitted"] == ["offline_identification"]
    assert len(todo) > len(command.specs(None, False))  # the sensitivity variants are in


def test_one_job_runs_serially(seen: dict[str, Any], tmp_path: Path) -> None:
    with pytest.raises(Stop):
        cli.main(["study", "--out", str(tmp_path), "--jobs", "1", "--no-sensitivity"])
    assert seen["processes"] == 0
    assert seen["study"] == (command.specs(None, False), None, {})
    assert seen["submitted"] == []  # no pool: the identification is computed in the parent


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
