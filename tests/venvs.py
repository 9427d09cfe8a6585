"""Fresh venvs that see the packages of the RUNNING interpreter, whatever it is.

``python -m venv --system-site-packages`` shows the new venv the *base* interpreter's packages.
When the tests themselves run in a venv (the README's quick start in a venv: numpy, Pinocchio
and the rest installed there, not in the base), the base has none of them, and the new venv
could not import numpy. :func:`make_venv` instead writes a ``.pth`` file into the new venv's
site-packages that adds, with :func:`site.addsitedir` (so their own ``.pth`` files run too, as
Pinocchio's ``cmeel.pth`` must), every site-packages folder of the running interpreter. They
come after the venv's own folder, so what is installed in the new venv wins.
"""

from __future__ import annotations

import os
import site
import subprocess
import sys
from pathlib import Path

PTH = "_running_interpreter.pth"
"""The file :func:`make_venv` writes into the new venv's site-packages."""


def running_site_dirs() -> list[str]:
    """Every site-packages folder the running interpreter reads, in its order: its own (a
    venv's, and the base's when the venv has ``--system-site-packages``), then the user's."""
    dirs = list(site.getsitepackages())
    if site.ENABLE_USER_SITE and os.path.isdir(site.getusersitepackages()):
        dirs.append(site.getusersitepackages())
    return dirs


def run(*cmd: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run ``cmd`` in ``cwd`` without ``PYTHONPATH`` (so only what is installed is imported);
    fail with its output unless it exits 0."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, (cmd, proc.stdout[-2000:], proc.stderr[-2000:])
    return proc


def make_venv(where: Path, *, pip: bool = True) -> Path:
    """A new venv at ``where`` that also sees the running interpreter's packages (module
    docstring); returns its ``bin`` folder."""
    run(sys.executable, "-m", "venv", *([] if pip else ["--without-pip"]), where, cwd=where.parent)
    bin_dir = where / "bin"
    purelib = run(
        bin_dir / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))",
        cwd=where.parent,
    ).stdout.strip()  # fmt: skip
    lines = [f"import site; site.addsitedir({d!r})\n" for d in running_site_dirs()]
    (Path(purelib) / PTH).write_text("".join(lines), encoding="utf-8")
    return bin_dir
