"""The command line as a user meets it: help, errors, exit statuses, outputs, file modes.

The arm commands' outputs are the library's own for the arm their options build (every
combination of payload, friction and the physical variant), and ``main`` ends each kind of stop
with its status and one line.

``--params akb86|consensus`` on describe, validate, urdf and mjcf.

``puma-pin validate``, ``describe`` and ``urdf`` from the command line.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from puma_pin import AKB86, AKB86_PHYSICAL, CONSENSUS, cli
from puma_pin.cli import progress
from puma_pin.cli.arguments import UsageError
from puma_pin.cli.main import build_parser
from puma_pin.cli.progress import progress_bar
from puma_pin.cli.workers import Terminated
from puma_pin.dynamics import backends
from puma_pin.dynamics.backends import BACKENDS
from puma_pin.dynamics.explicit import ExplicitConstants, ExplicitDynamics
from puma_pin.dynamics.validate import validate
from puma_pin.model.mjcf import mjcf_string
from puma_pin.model.urdf import urdf_string
from puma_pin.report.text import constants_report, describe

SRC = Path(__file__).resolve().parents[2] / "src"
COMMANDS = (
    "describe",
    "validate",
    "constants",
    "urdf",
    "mjcf",
    "study",
    "animate",
    "bench",
    "robustness",
    "identify",
)


def assert_one_line_error(err: str, *words: str) -> None:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "error:" in lines[0] and "Traceback" not in err
    for w in words:
        assert w in lines[0], (w, lines[0])


# --- help and version ---------------------------------------------------------------------------


def test_version(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    status, out, _ = cli_run("--version")
    assert status == 0 and out.startswith("puma-pin ") and len(out.split()) == 2


def test_help_lists_every_command_plainly_within_100_columns(
    cli_run: Callable[..., tuple[int, str, str]],
) -> None:
    parser = build_parser()
    subs = next(a for a in parser._actions if a.dest == "command").choices
    assert set(subs) == set(COMMANDS)  # type: ignore[arg-type]
    status, top, _ = cli_run("--help")
    assert status == 0
    for name in COMMANDS:
        assert f"\n  {name} " in top
    for argv in (["--help"], *([c, "--help"] for c in COMMANDS)):
        status, text, _ = cli_run(*argv)
        assert status == 0
        assert max(len(line) for line in text.splitlines()) <= 100, argv
        for markup in ("``", ":func:", ":class:", ":mod:", ".. ", "SPEC"):
            assert markup not in text, (argv, markup)


@pytest.mark.parametrize("command", ["validate", "study", "robustness"])
def test_long_commands_take_quiet(
    command: str, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    _, text, _ = cli_run(command, "--help")
    assert "--quiet" in text


@pytest.mark.parametrize("command", ["describe", "validate", "urdf", "mjcf"])
def test_arm_options(command: str, cli_run: Callable[..., tuple[int, str, str]]) -> None:
    _, text, _ = cli_run(command, "--help")
    assert "--payload KG" in text and "--friction" in text


# --- usage errors: one line, exit 2 -------------------------------------------------------------

BAD_VALUES = [
    (["validate", "--seed", "-1"], "--seed", "integer >= 0"),
    (["validate", "--seed", "1.5"], "--seed", "integer >= 0"),
    (["validate", "--samples", "0"], "--samples", "integer >= 1"),
    (["validate", "--samples", "many"], "--samples", "integer >= 1"),
    (["validate", "--payload", "-2"], "--payload", ">= 0 and <= 100 (kg)"),
    (["validate", "--payload", "nan"], "--payload", "finite"),
    (["validate", "--payload", "inf"], "--payload", "finite"),
    (["validate", "--payload", "two"], "--payload", ">= 0 and <= 100 (kg)"),
    (["describe", "--payload", "-1"], "--payload", ">= 0 and <= 100 (kg)"),
    (["urdf", "--payload", "x"], "--payload", ">= 0 and <= 100 (kg)"),
    (["mjcf", "--payload", "-0.5"], "--payload", ">= 0 and <= 100 (kg)"),
    (["validate", "--bogus"], "--bogus", "unrecognized"),
    (["mjcf", "--physical"], "puma-pin mjcf: error: unrecognized", "--physical"),  # always
    (["urdf", "--out", "x", "extra"], "puma-pin urdf: error: unrecognized", "extra"),
    (["describe", "--payload", "1e308"], "--payload", "<= 100 (kg)"),
    (["robustness", "--payload", "1e308"], "--payload", "<= 100 (kg)"),
    (["animate", "--payload", "101", "a.npz", "--out", "x.html"], "--payload", "<= 100 (kg)"),
    (["animate", "--payload-com", "0", "0", "1e308", "a", "--out", "x"], "--payload-com", "(m)"),
    (["robustness", "--scheduler", "localhost"], "--scheduler", "HOST:PORT"),
    (["robustness", "--scheduler", ""], "--scheduler", "HOST:PORT"),
    (["robustness", "--out", ""], "--out", "expected a folder name, got ''"),
    (["study", "--out", ""], "--out", "expected a folder name, got ''"),
    (["frobnicate"], "frobnicate", "invalid choice"),
    ([], "COMMAND", "required"),
    (["urdf", "--out", ""], "--out", "expected a file or folder name"),
    (["validate", "--out", " ", "--samples", "1"], "--out", "expected a file or folder name"),
    (["study", "--trials", "0"], "--trials", "integer >= 1"),
    (["study", "--jobs", "0"], "--jobs", "integer >= 1"),
    (["study", "--scenario", "nope"], "--scenario", "invalid choice"),
    (["robustness", "--samples", "0"], "--samples", "integer >= 1"),
    (["robustness", "--spread", "1.5"], "--spread", "[0, 1)"),
    (["robustness", "--spread", "akb"], "--spread", "'akb86'"),
    (["robustness", "--payload", "-1"], "--payload", ">= 0 and <= 100 (kg)"),
    (["robustness", "--workers", "-1"], "--workers", "integer >= 0"),
    (["bench", "--repeat", "0"], "--repeat", "integer >= 1"),
    (["animate", "nope.npz", "--out", "x.html"], "RESULT", "no such file"),
    (["animate", "--fps", "0", "a.npz", "--out", "x.html"], "--fps", "> 0"),
]


@pytest.mark.parametrize(("argv", "option", "expects"), BAD_VALUES)
def test_bad_values_end_in_one_line_and_status_2(
    argv: list[str], option: str, expects: str, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    status, out, err = cli_run(*argv)
    assert status == 2 and out == ""
    assert_one_line_error(err, option, expects)


def test_a_real_process_exits_2_with_one_line() -> None:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.run(
        [sys.executable, "-m", "puma_pin", "validate", "--seed", "-1"],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert_one_line_error(proc.stderr, "--seed", "expected an integer >= 0, got '-1'")


@pytest.fixture
def blocked(tmp_path: Path) -> Path:
    """A path no one can write, even root: its parent is a regular file."""
    wall = tmp_path / "wall"
    wall.write_text("not a folder")
    return wall / "out.file"


@pytest.mark.parametrize("command", ["validate", "urdf", "mjcf"])
def test_unwritable_out_is_a_usage_error_naming_the_path(
    command: str, blocked: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    extra = ["--samples", "1", "--quiet"] if command == "validate" else []
    status, out, err = cli_run(command, *extra, "--out", str(blocked))
    assert status == 2 and out == ""  # checked before any work: no table printed
    assert_one_line_error(err, "--out", str(blocked), "not a folder")
    assert ".tmp" not in err


def test_out_that_resolves_to_a_folder_is_a_usage_error(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    (tmp_path / "puma560.urdf").mkdir()
    status, _, err = cli_run("urdf", "--out", str(tmp_path))
    assert status == 2
    assert_one_line_error(err, "--out", str(tmp_path / "puma560.urdf"), "is a folder")


def test_a_write_failure_after_the_check_names_the_destination(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    # The folder vanishes between the check and the write: still one line, exit 2.
    import tempfile

    def fail(*args: object, **kwargs: object) -> tuple[int, str]:
        raise PermissionError(13, "Permission denied", str(tmp_path / ".puma560.xml.abc.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", fail)
    status, _, err = cli_run("mjcf", "--out", str(tmp_path))
    assert status == 2
    assert_one_line_error(err, "--out", str(tmp_path / "puma560.xml"), "Permission denied")
    assert ".tmp" not in err


# --- validation failure: exit 1 -----------------------------------------------------------------


def test_validation_failure_exits_1(
    monkeypatch: pytest.MonkeyPatch, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    def wrong(params: object) -> ExplicitDynamics:
        c = ExplicitConstants.from_parameters(AKB86)
        return ExplicitDynamics(c.replace(I12=c["I12"] * 1.001))

    monkeypatch.setitem(backends.BACKENDS, "wrong", wrong)
    status, out, err = cli_run("validate", "--samples", "2")
    assert status == 1
    assert "FAILED" in out and "wrong: mass_matrix error" in out
    assert err == ""  # stderr is not a terminal here: no progress bar


# --- outputs ------------------------------------------------------------------------------------


def test_out_may_name_a_folder(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    status, out, _ = cli_run("validate", "--samples", "2", "--out", str(tmp_path))
    assert status == 0 and "PASSED" in out
    assert json.loads((tmp_path / "validation.json").read_text())["samples"] == 2
    assert cli_run("urdf", "--out", str(tmp_path))[1].strip() == str(tmp_path / "puma560.urdf")
    assert cli_run("mjcf", "--out", str(tmp_path))[0] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "puma560.urdf",
        "puma560.xml",
        "validation.json",
    ]  # and no temporary file left beside them


@pytest.fixture
def umask() -> Iterator[None]:
    old = os.umask(0o022)
    os.umask(old)
    yield
    os.umask(old)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_file_modes_follow_the_umask(
    mask: int, tmp_path: Path, umask: None, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    os.umask(mask)
    out = tmp_path / "arm.urdf"
    assert cli_run("urdf", "--out", str(out))[0] == 0
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask


def test_urdf_and_mjcf_print_without_out(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    assert cli_run("urdf")[1] == urdf_string(AKB86)
    assert cli_run("urdf", "--physical")[1] == urdf_string(AKB86_PHYSICAL)
    loaded = AKB86.with_payload(2.3).with_thesis_friction()
    assert cli_run("urdf", "--payload", "2.3", "--friction")[1] == urdf_string(loaded)
    assert cli_run("mjcf")[1] == mjcf_string(AKB86_PHYSICAL)
    assert cli_run("mjcf", "--payload", "1.15")[1] == mjcf_string(AKB86_PHYSICAL.with_payload(1.15))


def test_describe_options_reach_the_tables(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    _, plain, _ = cli_run("describe")
    _, loaded, _ = cli_run("describe", "--payload", "2.3", "--friction")
    _, physical, _ = cli_run("describe", "--physical")
    assert "PUMA 560 (AKB86):" in plain and "+ 2.3 kg load + friction" in loaded
    assert "2.39" in loaded and "0.471" in loaded  # link-6 mass; viscous 0.1 Im2
    assert "0.0835" in physical and "0.0835" not in plain
    for text in (plain, loaded, physical):
        assert max(len(line) for line in text.splitlines()) <= 100
        assert "[kg m^2]" in text and "[N m]" in text


def test_validate_and_constants_tables_carry_units_within_100_columns(
    cli_run: Callable[..., tuple[int, str, str]],
) -> None:
    _, text, _ = cli_run("validate", "--samples", "2")
    assert max(len(line) for line in text.splitlines()) <= 100
    for unit in ("[N m]", "[kg m^2]", "[rad/s^2]"):
        assert unit in text
    _, text, _ = cli_run("constants")
    assert "| constant | unit | computed |" in text and "| I1 | kg m^2 |" in text
    assert "shared/" not in text and "SPEC" not in text
    assert max(len(line) for line in text.splitlines()) <= 100


# --- progress -----------------------------------------------------------------------------------


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_only_and_not_when_quiet() -> None:
    screen = _Terminal()
    with progress_bar(10, "validate", file=screen, unit="state") as progress:
        progress("pinocchio", 5)
        progress("explicit", 5)
    assert "validate:" in screen.getvalue() and "/10 " in screen.getvalue()  # drawn, then cleared
    quiet, pipe = _Terminal(), io.StringIO()
    for stream, kwargs in ((quiet, {"quiet": True}), (pipe, {})):
        with progress_bar(10, "validate", file=stream, **kwargs) as progress:  # type: ignore[arg-type]
            progress("pinocchio", 10)
        assert stream.getvalue() == ""


def test_out_ending_in_a_slash_is_a_folder_to_make(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    status, out, _ = cli_run("mjcf", "--out", f"{tmp_path}/new/")
    assert status == 0 and out.strip() == str(tmp_path / "new" / "puma560.xml")
    assert (tmp_path / "new" / "puma560.xml").is_file()


def test_a_closed_pipe_ends_quietly(monkeypatch: pytest.MonkeyPatch) -> None:
    # `puma-pin describe | head -1`: the reader goes away; no traceback, status 141 (SIGPIPE).
    read, write = os.pipe()
    os.close(read)
    stdout = os.fdopen(write, "w")
    errors = io.StringIO()
    monkeypatch.setattr(sys, "stdout", stdout)
    monkeypatch.setattr(sys, "stderr", errors)
    try:
        assert cli.main(["describe"]) == 141
    finally:
        stdout.close()
    assert errors.getvalue() == ""


@pytest.mark.parametrize("command", ["study", "robustness"])
def test_out_that_is_a_file_is_refused_before_the_work(
    command: str, tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    extra = ["--samples", "2", "--workers", "0"] if command == "robustness" else ["--trials", "1"]
    status, out, err = cli_run(command, *extra, "--quiet", "--out", str(blocker))
    assert status == 2 and out == ""
    assert_one_line_error(err, "--out", "not a folder")


# --- animate's inputs ---------------------------------------------------------------------------


def test_animate_names_a_file_that_is_not_a_saved_result(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("not an array\n", encoding="utf-8")
    status, out, err = cli_run("animate", str(text), "--out", str(tmp_path / "a.html"))
    assert status == 2 and out == ""
    assert_one_line_error(err, "RESULT", f"{text} is not a saved result", "expected a .npz")
    assert "pickle" not in err  # NumPy's advice to load it unsafely is not for this user
    assert not (tmp_path / "a.html").exists()


def test_animate_names_a_folder_as_a_folder(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    status, _, err = cli_run("animate", str(tmp_path), "--out", str(tmp_path / "a.html"))
    assert status == 2
    assert_one_line_error(err, "RESULT", f"{tmp_path} is a folder", "expected a .npz")
    assert "no such file" not in err


@pytest.mark.parametrize(("results", "labels"), [(1, 2), (2, 1)])
def test_animate_wants_one_label_per_result(
    results: int, labels: int, tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    files = [tmp_path / f"r{i}.npz" for i in range(results)]
    for f in files:
        f.write_bytes(b"")
    argv = ["animate", *map(str, files), "--labels", *"ab"[:labels], "--out", str(tmp_path)]
    status, _, err = cli_run(*argv)
    assert status == 2
    assert_one_line_error(
        err, "--labels", f"expected one label per result ({results}), got {labels}"
    )


# --- The arm commands' outputs are the library's own for the arm their options build (every
# combination of payload, friction and the physical variant), and ``main`` ends each kind of stop
# with its status and one line.


@pytest.mark.parametrize(
    ("options", "params"),
    [
        ((), AKB86),
        (("--payload", "1.5"), AKB86.with_payload(1.5)),
        (("--friction",), AKB86.with_thesis_friction()),
        (("--payload", "0.5", "--friction"), AKB86.with_payload(0.5).with_thesis_friction()),
        (("--physical",), AKB86.physical()),
        (
            ("--physical", "--payload", "2", "--friction"),
            AKB86.physical().with_payload(2.0).with_thesis_friction(),
        ),
    ],
)
def test_urdf_and_describe_are_of_the_arm_the_options_build(
    options: tuple[str, ...], params: object, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    assert cli_run("urdf", *options) == (0, urdf_string(params), "")  # type: ignore[arg-type]
    status, out, _ = cli_run("describe", *options)
    assert (status, out) == (0, describe(params) + "\n")  # type: ignore[arg-type]


def test_mjcf_is_always_the_physical_variant(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    assert cli_run("mjcf")[1] == mjcf_string(AKB86.physical())
    loaded = AKB86.physical().with_payload(1.0).with_thesis_friction()
    assert cli_run("mjcf", "--payload", "1", "--friction")[1] == mjcf_string(loaded)


def test_constants_prints_the_report(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    assert cli_run("constants") == (0, constants_report(), "")


def test_out_writes_the_file_and_prints_where(
    cli_run: Callable[..., tuple[int, str, str]], tmp_path: Path
) -> None:
    status, out, _ = cli_run("urdf", "--payload", "1", "--out", str(tmp_path))
    assert status == 0 and out == f"{tmp_path / 'puma560.urdf'}\n"
    assert (tmp_path / "puma560.urdf").read_text() == urdf_string(AKB86.with_payload(1.0))
    status, out, _ = cli_run("mjcf", "--out", str(tmp_path / "m.xml"))
    assert out == f"{tmp_path / 'm.xml'}\n"
    assert (tmp_path / "m.xml").read_text() == mjcf_string(AKB86.physical())
    status, out, _ = cli_run(
        "validate", "--samples", "2", "--quiet", "--payload", "1", "--out", str(tmp_path)
    )
    assert status == 0 and "PASSED" in out
    text = (tmp_path / "validation.json").read_text()
    report = json.loads(text)
    assert text == json.dumps(report, indent=2) + "\n"  # indented for a reader
    assert report["samples"] == 2 and report["passed"] is True
    assert report["params"] == str(AKB86.with_payload(1.0).name)


def test_validate_is_of_the_arm_the_options_build(
    cli_run: Callable[..., tuple[int, str, str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    from puma_pin.dynamics import validate as validate_module

    seen: list[tuple[object, int, int]] = []
    real = validate_module.validate

    def spy(params: object, samples: int, seed: int, progress: object = None) -> object:
        seen.append((params, samples, seed))
        return real(params, samples=samples, seed=seed)  # type: ignore[arg-type]

    monkeypatch.setattr(validate_module, "validate", spy)
    status, out, _ = cli_run(
        "validate", "--samples", "3", "--seed", "7", "--friction", "--physical", "--quiet"
    )
    assert status == 0 and out.rstrip().endswith("PASSED")
    assert seen == [(AKB86.physical().with_thesis_friction(), 3, 7)]


@pytest.mark.parametrize(
    ("raised", "status", "word"),
    [
        (KeyboardInterrupt(), 130, "interrupted"),
        (Terminated(), 143, "terminated"),
    ],
)
def test_a_stop_ends_in_one_line_and_its_status(
    raised: BaseException,
    status: int,
    word: str,
    cli_run: Callable[..., tuple[int, str, str]],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def stop(args: argparse.Namespace) -> int:
        raise raised

    monkeypatch.setattr(importlib.import_module("puma_pin.cli.main"), "_run", stop)
    assert cli_run("constants") == (status, "", f"puma-pin constants: {word}\n")
    assert Terminated.status == 143


def test_a_usage_error_after_parsing_names_the_command(
    cli_run: Callable[..., tuple[int, str, str]],
) -> None:
    status, out, err = cli_run("urdf", "--out", "")
    assert status == 2 and out == ""
    assert err == "puma-pin urdf: error: --out: expected a file or folder name, got ''\n"


# --- ``--params akb86|consensus`` on describe, validate, urdf and mjcf.


@pytest.mark.parametrize("command", ["describe", "validate", "urdf", "mjcf"])
def test_every_arm_command_takes_the_set_by_name(
    command: str, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    _, text, _ = cli_run(command, "--help")
    assert "--params {akb86,consensus}" in text


def test_urdf_and_mjcf_of_each_set(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    assert cli_run("urdf", "--params", "consensus")[1] == urdf_string(CONSENSUS)
    assert cli_run("urdf")[1] == cli_run("urdf", "--params", "akb86")[1]
    assert cli_run("urdf")[1] == urdf_string(AKB86)
    assert cli_run("mjcf", "--params", "consensus")[1] == mjcf_string(CONSENSUS.physical())
    assert cli_run("urdf", "--params", "consensus", "--payload", "1")[1] == urdf_string(
        CONSENSUS.with_payload(1.0)
    )


def test_describe_and_validate_name_the_set(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    status, text, _ = cli_run("describe", "--params", "consensus")
    assert status == 0 and CONSENSUS.name in text and "Coulomb (-, +)" in text
    status, text, _ = cli_run("validate", "--params", "consensus", "--samples", "3", "--quiet")
    assert status == 0 and CONSENSUS.name in text and "PASSED" in text
    assert AKB86.name in cli_run("describe")[1]


@pytest.mark.parametrize("command", ["describe", "validate", "urdf", "mjcf"])
def test_thesis_friction_on_a_set_with_its_own_is_a_usage_error(
    command: str, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    status, _, err = cli_run(command, "--params", "consensus", "--friction")
    assert status == 2
    assert "--friction: --params consensus has its own friction" in err
    assert len(err.splitlines()) == 1


def test_unknown_set_is_a_usage_error(cli_run: Callable[..., tuple[int, str, str]]) -> None:
    status, _, err = cli_run("describe", "--params", "akb")
    assert status == 2 and "invalid choice: 'akb'" in err and "consensus" in err


# --- ``puma-pin validate``, ``describe`` and ``urdf`` from the command line.


def test_validate_passes_and_reports_every_backend() -> None:
    report = validate(samples=5, seed=3)
    assert report.passed
    assert {b.name for b in report.backends} == set(backends.BACKENDS)
    for entry in report.backends:
        lo, hi = entry.condition_number
        assert 1.0 <= lo <= hi
        assert entry.is_reference == (entry.name == backends.REFERENCE)
        if not entry.is_reference:
            assert entry.max_abs["torque"] <= report.tolerance


def test_validate_catches_a_wrong_backend(monkeypatch: pytest.MonkeyPatch) -> None:
    def wrong(params: object) -> ExplicitDynamics:
        c = ExplicitConstants.from_parameters(AKB86)
        return ExplicitDynamics(c.replace(I12=c["I12"] * 1.001))

    monkeypatch.setitem(backends.BACKENDS, "wrong", wrong)
    report = validate(samples=3, backends=["wrong"])
    assert not report.passed
    wrong_entry = report.backends[1]
    assert wrong_entry.name == "wrong" and wrong_entry.max_abs["mass_matrix"] > 1e-6
    assert ("wrong", "mass_matrix", wrong_entry.max_abs["mass_matrix"]) in report.failures()
    with pytest.raises(ValueError, match="backends must be"):
        validate(samples=1, backends=["nope"])
    with pytest.raises(ValueError, match="samples"):
        validate(samples=0)


def test_cli_validate_writes_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "report.json"
    assert (
        cli.main(
            ["validate", "--samples", "3", "--payload", "1.15", "--friction", "--out", str(out)]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "PASSED" in text and "lagrange_euler" in text
    data = json.loads(out.read_text())
    assert data["samples"] == 3 and "+ 1.15 kg load" in data["params"]


def test_cli_describe_shows_gravity_and_wrist(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["describe"]) == 0
    text = capsys.readouterr().out
    assert "[m]: 0.4115, 0.1501, 0.4331" in text  # wrist centre at the zero pose (AKB86 frames)
    assert "\n  2      -36.99" in text  # g_2 at the zero pose: g1 + g4 = -37.23 + 0.249 N m


def test_cli_urdf_roundtrip(tmp_path: Path) -> None:
    out = tmp_path / "p.urdf"
    assert cli.main(["urdf", "--out", str(out)]) == 0
    from puma_pin.model.urdf import urdf_string

    assert out.read_text() == urdf_string(AKB86)
    assert np.isfinite(float(AKB86.gravity))


def test_constants_doc_is_current() -> None:
    doc = Path(__file__).resolve().parents[2] / "docs" / "explicit_constants.md"
    assert doc.read_text(encoding="utf-8") == constants_report(), "run `puma-pin constants`"


def test_a_failure_line_shows_the_error_against_its_own_allowance() -> None:
    """The failure line prints the relative allowance (atol + rtol x scale), not atol alone."""
    import dataclasses

    from puma_pin.dynamics.validate import validate
    from puma_pin.report.text import format_validation

    report = validate(samples=2, backends=["explicit"])
    assert report.passed and "FAILED" not in format_validation(report)
    explicit = report.backends[1]
    broken = dataclasses.replace(explicit, max_abs={**explicit.max_abs, "torque": 1.0})
    failing = dataclasses.replace(report, backends=(report.backends[0], broken))
    text = format_validation(failing)
    allowed = failing.allowed(broken, "torque")
    assert allowed > failing.tolerance  # the scale counts: the allowance is not atol alone
    assert f"  explicit: torque error 1 > allowed {allowed:.3g}" in text.splitlines()


# --- ``puma-pin validate``'s progress bar (its total and unit) with the bar replaced, and a usage
# error's line keeping a printable character as it is while escaping a control character.


def test_validate_counts_states_on_its_bar(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    seen: list[tuple[int, str, dict[str, Any]]] = []

    @contextlib.contextmanager
    def fake_bar(total: int, desc: str, **kw: Any) -> Iterator[Any]:
        seen.append((total, desc, kw))
        yield lambda name, done: None

    monkeypatch.setattr(progress, "progress_bar", fake_bar)
    assert cli.main(["validate", "--samples", "2", "--quiet"]) == 0
    assert seen == [(2 * len(BACKENDS), "validate", {"quiet": True, "unit": "state"})]
    capsys.readouterr()


def test_usage_error_escapes_only_what_breaks_the_line() -> None:
    assert str(UsageError("--out", "a\\b é\tc")) == "--out: a\\b é\\tc"
