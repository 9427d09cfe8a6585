"""``puma-pin study`` in-process on a reduced run: which scenarios it runs, what it prints, the
files it writes and the command line it quotes, each against the study run directly with the
same reduced settings (no-load, 2 trials, no sensitivity, no figures).
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

from puma_pin import cli
from puma_pin.cli.study import specs
from puma_pin.report.study import FILES, run_file_name
from puma_pin.study import scenarios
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
