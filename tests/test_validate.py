"""``puma-pin validate``, ``describe`` and ``urdf`` from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from puma_pin import AKB86, cli
from puma_pin.dynamics import backends
from puma_pin.dynamics.explicit import ExplicitConstants, ExplicitDynamics
from puma_pin.dynamics.validate import validate
from puma_pin.report.text import constants_report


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
    doc = Path(__file__).resolve().parents[1] / "docs" / "explicit_constants.md"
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
