"""``puma-pin study`` stopped while its pool draws the figures: the previous files stay as they
were, no hidden staging folder is left, and the command exits as on any SIGTERM.

A real ``python -m puma_pin`` process and a real signal, sent once the study has begun writing
(its staging folder exists in --out: the figures are then queued on the pool). The bound is
generous: this tests the handling of the signal, not a speed.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import puma_pin

SRC = Path(puma_pin.__file__).resolve().parents[1]
START = 120.0  # seconds at most until the study writes (two workers, one scenario)
BOUND = 30.0  # seconds from the signal to the exit


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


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
