"""The arm commands' outputs are the library's own for the arm their options build (every
combination of payload, friction and the physical variant), and ``main`` ends each kind of stop
with its status and one line."""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

import pytest

from puma_pin import AKB86, cli
from puma_pin.cli.workers import Terminated
from puma_pin.model.mjcf import mjcf_string
from puma_pin.model.urdf import urdf_string
from puma_pin.report.text import constants_report, describe


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = cli.main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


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
    options: tuple[str, ...], params: object, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run(capsys, "urdf", *options) == (0, urdf_string(params), "")  # type: ignore[arg-type]
    status, out, _ = run(capsys, "describe", *options)
    assert (status, out) == (0, describe(params) + "\n")  # type: ignore[arg-type]


def test_mjcf_is_always_the_physical_variant(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "mjcf")[1] == mjcf_string(AKB86.physical())
    loaded = AKB86.physical().with_payload(1.0).with_thesis_friction()
    assert run(capsys, "mjcf", "--payload", "1", "--friction")[1] == mjcf_string(loaded)


def test_constants_prints_the_report(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "constants") == (0, constants_report(), "")


def test_out_writes_the_file_and_prints_where(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    status, out, _ = run(capsys, "urdf", "--payload", "1", "--out", str(tmp_path))
    assert status == 0 and out == f"{tmp_path / 'puma560.urdf'}\n"
    assert (tmp_path / "puma560.urdf").read_text() == urdf_string(AKB86.with_payload(1.0))
    status, out, _ = run(capsys, "mjcf", "--out", str(tmp_path / "m.xml"))
    assert out == f"{tmp_path / 'm.xml'}\n"
    assert (tmp_path / "m.xml").read_text() == mjcf_string(AKB86.physical())
    status, out, _ = run(
        capsys, "validate", "--samples", "2", "--quiet", "--payload", "1", "--out", str(tmp_path)
    )
    assert status == 0 and "PASSED" in out
    text = (tmp_path / "validation.json").read_text()
    report = json.loads(text)
    assert text == json.dumps(report, indent=2) + "\n"  # indented for a reader
    assert report["samples"] == 2 and report["passed"] is True
    assert report["params"] == str(AKB86.with_payload(1.0).name)


def test_validate_is_of_the_arm_the_options_build(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from puma_pin.dynamics import validate as validate_module

    seen: list[tuple[object, int, int]] = []
    real = validate_module.validate

    def spy(params: object, samples: int, seed: int, progress: object = None) -> object:
        seen.append((params, samples, seed))
        return real(params, samples=samples, seed=seed)  # type: ignore[arg-type]

    monkeypatch.setattr(validate_module, "validate", spy)
    status, out, _ = run(
        capsys, "validate", "--samples", "3", "--seed", "7", "--friction", "--physical", "--quiet"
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
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def stop(args: argparse.Namespace) -> int:
        raise raised

    monkeypatch.setattr(importlib.import_module("puma_pin.cli.main"), "_run", stop)
    assert run(capsys, "constants") == (status, "", f"puma-pin constants: {word}\n")
    assert Terminated.status == 143


def test_a_usage_error_after_parsing_names_the_command(
    capsys: pytest.CaptureFixture[str],
) -> None:
    status, out, err = run(capsys, "urdf", "--out", "")
    assert status == 2 and out == ""
    assert err == "puma-pin urdf: error: --out: expected a file or folder name, got ''\n"
