"""A wheel (not an editable install) carries the models and runs from any folder.

Builds the wheel once from a copy of the sources (so no stale ``build/`` folder can leak into
it), installs it with ``--no-deps`` into a fresh venv that sees the running interpreter's
packages (numpy, Pinocchio, ...; :mod:`venvs`: the tests may themselves run in a venv), and runs
the command line from an unrelated folder. About 15 s.
"""

from __future__ import annotations

import shutil
import sys
import zipfile
from pathlib import Path

import pytest

from venvs import make_venv, run

pytestmark = pytest.mark.slow  # the wheel build and a fresh venv

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("puma560.urdf", "puma560_physical.urdf", "puma560.xml")


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """(wheel, venv bin folder, an unrelated working folder)."""
    work = tmp_path_factory.mktemp("wheel")
    tree = work / "tree"
    shutil.copytree(
        ROOT / "src", tree / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info")
    )
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, tree / name)
    run(
        sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", tree, "-w", work / "dist", cwd=work
    )
    (wheel,) = (work / "dist").glob("puma_pin-*.whl")
    bin_dir = make_venv(work / "venv")
    run(
        bin_dir / "python", "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel, cwd=work
    )
    elsewhere = work / "elsewhere"
    elsewhere.mkdir()
    return wheel, bin_dir, elsewhere


def test_wheel_carries_the_models(installed: tuple[Path, Path, Path]) -> None:
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    for model in MODELS:
        assert f"puma_pin/models/{model}" in names
    assert "puma_pin/py.typed" in names


def test_installed_package_is_the_wheel_not_a_checkout(installed: tuple[Path, Path, Path]) -> None:
    _, bin_dir, elsewhere = installed
    code = (
        "import puma_pin, pathlib; from puma_pin.model.urdf import urdf_path;"
        "from puma_pin.model.mjcf import mjcf_path;"
        "print(pathlib.Path(puma_pin.__file__).resolve()); print(urdf_path().is_file(),"
        " urdf_path(True).is_file(), mjcf_path().is_file())"
    )
    where, found = run(bin_dir / "python", "-c", code, cwd=elsewhere).stdout.splitlines()
    assert Path(where).is_relative_to(bin_dir.parent.resolve()), where
    assert found == "True True True"


def test_installed_command_line_runs_from_another_folder(
    installed: tuple[Path, Path, Path],
) -> None:
    _, bin_dir, elsewhere = installed
    puma_pin = bin_dir / "puma-pin"
    assert "PUMA 560 (AKB86)" in run(puma_pin, "describe", cwd=elsewhere).stdout
    assert "PASSED" in run(puma_pin, "validate", "--samples", "5", cwd=elsewhere).stdout
    run(puma_pin, "urdf", "--out", "X.urdf", cwd=elsewhere)
    run(puma_pin, "mjcf", "--out", ".", cwd=elsewhere)
    assert sorted(p.name for p in elsewhere.iterdir()) == ["X.urdf", "puma560.xml"]
    assert "tool0" in (elsewhere / "X.urdf").read_text(encoding="utf-8")
    site = bin_dir.parent / "lib"
    assert not list(site.rglob("models/X.urdf"))  # nothing written into the install
