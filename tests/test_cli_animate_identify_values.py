"""Two small formatters of the command line: ``animate``'s refusal of a zip that is not a saved
result (a usage error naming it, exit 2), and ``identify``'s table value (a float to ten
significant digits, anything else as it prints)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from puma_pin.cli import animate, identify
from puma_pin.cli.arguments import UsageError


def test_a_zip_that_is_no_result_is_a_usage_error(tmp_path: Path) -> None:
    path = tmp_path / "other.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("x.txt", "not an array")
    with pytest.raises(UsageError) as err:
        animate._load(path)
    assert str(err.value).startswith(f"RESULT: {path} is not a saved result (")
    assert str(err.value).endswith(f"); expected {animate.SAVED}")


def test_identify_values() -> None:
    assert identify._value(0.1 + 0.2) == "0.3"
    assert identify._value(3) == "3" and identify._value("Im1") == "Im1"
