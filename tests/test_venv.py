"""The tests pass when they themselves run in a venv (the README's test command in a venv).

The packaging test makes a venv of its own. It used ``--system-site-packages``, which shows the
new venv the *base* interpreter's packages: run from a venv whose packages are installed in the
venv, it could not import numpy or Pinocchio. These tests run the packaging test's venv recipe
(:func:`venvs.make_venv`) and the packaging test itself from inside a venv. About 25 s.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from venvs import make_venv, run

pytestmark = pytest.mark.slow  # venvs and the wheel build, in real subprocesses

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
MARKER = "only_in_the_outer_venv"


def _outer_venv(where: Path) -> Path:
    """A venv standing for the user's: it sees this interpreter's packages, plus a module of its
    own in its own site-packages that the base interpreter does not have."""
    bin_dir = make_venv(where, pip=False)
    purelib = run(
        bin_dir / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))",
        cwd=where,
    ).stdout.strip()  # fmt: skip
    (Path(purelib) / f"{MARKER}.py").write_text("WHERE = 'outer venv'\n", encoding="utf-8")
    return bin_dir


def test_a_venv_made_from_a_venv_sees_that_venvs_packages(tmp_path: Path) -> None:
    outer = _outer_venv(tmp_path / "outer")
    code = (
        f"import sys; sys.path.insert(0, {str(TESTS)!r}); from pathlib import Path;"
        f"from venvs import make_venv; make_venv(Path({str(tmp_path / 'inner')!r}), pip=False)"
    )
    run(outer / "python", "-c", code, cwd=tmp_path)  # the recipe, run by the venv's interpreter
    inner = tmp_path / "inner" / "bin" / "python"
    seen = run(
        inner, "-c", f"import {MARKER}, numpy, pinocchio; print({MARKER}.WHERE)", cwd=tmp_path
    )
    assert seen.stdout.strip() == "outer venv"
    # the old recipe, for contrast: --system-site-packages reaches past the venv to its base
    run(outer / "python", "-m", "venv", "--without-pip", "--system-site-packages", tmp_path / "old",
        cwd=tmp_path)  # fmt: skip
    old = tmp_path / "old" / "bin" / "python"
    missing = run(old, "-c", f"import importlib.util as u; print(u.find_spec({MARKER!r}))",
                  cwd=tmp_path)  # fmt: skip
    assert missing.stdout.strip() == "None"


def test_the_packaging_test_passes_when_pytest_runs_in_a_venv(tmp_path: Path) -> None:
    outer = _outer_venv(tmp_path / "outer")
    out = run(
        outer / "python", "-m", "pytest", "-q", "-p", "no:cacheprovider", "--basetemp",
        tmp_path / "pytest", "tests/test_packaging.py", cwd=ROOT,
    ).stdout  # fmt: skip
    last = out.strip().splitlines()[-1]  # run() has checked the exit status: 0, tests ran
    assert " passed" in last and "failed" not in last and "skipped" not in last, out[-2000:]
