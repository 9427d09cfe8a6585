"""Stopping the commands: Ctrl-C, Ctrl-C twice, SIGTERM, the main process killed (issue 22).

Real ``python -m puma_pin`` processes and real signals. Each command is started on work that
takes minutes if not stopped, in a session of its own (so a "terminal" Ctrl-C can go to its
whole process group, workers included), and signalled once its worker processes exist. The
bound on the exit is generous (a loaded 2-core machine); the target is 2 s.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from puma_pin.cli.workers import process_pool

SRC = Path(__file__).resolve().parents[2] / "src"
BOUND = 10.0  # seconds from the signal to the exit (the target is 2)
START = 180.0  # seconds allowed for the command to start its work on a loaded machine
# The whole study, on 2 processes: about a minute and more if nothing stops it.
STUDY = ["study", "--jobs", "2", "--no-figures", "--quiet"]
ROBUSTNESS = ["robustness", "--workers", "2", "--quiet"]


def _children(pid: int) -> list[int]:
    kids: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(k) for k in (task / "children").read_text().split()]
        except OSError:  # the task ended meanwhile
            pass
    return kids


def _stat(pid: int) -> tuple[str, str] | None:
    """(state, start time) of a process, None if there is none with this id."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()  # after "pid (command)"
    return fields[0], fields[19]


def _alive(worker: tuple[int, str]) -> bool:
    """Whether this worker (id, start time) still runs: not gone, not a zombie, not reused."""
    pid, started = worker
    stat = _stat(pid)
    return stat is not None and stat[1] == started and stat[0] not in ("Z", "X")


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


class Command:
    """A running ``python -m puma_pin`` in its own session, output into files."""

    def __init__(self, args: list[str], folder: Path) -> None:
        self.folder = folder
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]),
        }
        self.out = (folder / "stdout").open("wb")
        self.err = (folder / "stderr").open("wb")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "puma_pin", *args],
            cwd=folder,
            env=env,
            stdout=self.out,
            stderr=self.err,
            start_new_session=True,
        )
        self.workers: list[tuple[int, str]] = []

    def wait_for_workers(self, count: int) -> None:
        """Wait until the command runs ``count`` worker processes; remember them."""
        deadline = time.monotonic() + START
        while len(kids := _children(self.proc.pid)) < count:
            assert self.proc.poll() is None, f"ended before its workers: {self.stderr()}"
            assert time.monotonic() < deadline, f"no {count} workers after {START} s"
            time.sleep(0.05)
        stats = {pid: _stat(pid) for pid in kids}
        self.workers = [(pid, s[1]) for pid, s in stats.items() if s is not None]
        assert len(self.workers) >= count
        time.sleep(0.5)  # the workers are at work

    def wait_for_library(self, name: str) -> None:
        """Wait until the command has loaded a shared library whose path contains ``name``."""
        deadline = time.monotonic() + START
        while name not in Path(f"/proc/{self.proc.pid}/maps").read_text():
            assert self.proc.poll() is None, f"ended before loading {name}: {self.stderr()}"
            assert time.monotonic() < deadline, f"{name} not loaded after {START} s"
            time.sleep(0.05)
        time.sleep(0.5)

    def signal(self, signum: int, group: bool = False) -> None:
        if group:  # as a terminal's Ctrl-C: the whole foreground group
            os.killpg(self.proc.pid, signum)
        else:  # as kill(1): the main process only
            os.kill(self.proc.pid, signum)

    def wait(self) -> int:
        """The exit status; fails if the command does not exit within BOUND seconds."""
        try:
            return self.proc.wait(BOUND)
        except subprocess.TimeoutExpired:
            pytest.fail(f"still running {BOUND} s after the signal")

    def stderr(self) -> str:
        self.err.flush()
        return (self.folder / "stderr").read_text()

    def survivors(self) -> list[int]:
        """The recorded workers still alive after a short grace."""
        deadline = time.monotonic() + 3.0
        while (alive := [w[0] for w in self.workers if _alive(w)]) and time.monotonic() < deadline:
            time.sleep(0.05)
        return alive

    def close(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        for pid, started in self.workers:  # a worker that left the group (a failed test)
            if _alive((pid, started)):
                os.kill(pid, signal.SIGKILL)
        self.out.close()
        self.err.close()


@pytest.fixture
def start(tmp_path: Path) -> Iterator[Callable[..., Command]]:
    commands: list[Command] = []

    def start(*args: str) -> Command:
        commands.append(Command(list(args), tmp_path))
        return commands[-1]

    yield start
    for c in commands:
        c.close()


@pytest.fixture
def previous(tmp_path: Path) -> Path:
    """An --out folder holding a previous run's files (as the study writes them)."""
    out = tmp_path / "previous"
    (out / "figures").mkdir(parents=True)
    for name in ("REPORT.md", "table.csv", "table.md", "results.json", "figures/a.png"):
        (out / name).write_text(f"the previous run's {name}\n")
    return out


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
@pytest.mark.slow
@pytest.mark.parametrize("group", [True, False], ids=["ctrl-c", "kill-int"])
@pytest.mark.parametrize("command", [STUDY, ROBUSTNESS], ids=["study", "robustness"])
def test_one_interrupt_stops_the_command_and_its_workers(
    start: Callable[..., Command], previous: Path, command: list[str], group: bool
) -> None:
    before = _snapshot(previous)
    run = start(*command, "--out", str(previous))
    run.wait_for_workers(2)
    run.signal(signal.SIGINT, group=group)
    assert run.wait() == 130
    assert run.stderr().splitlines() == [f"puma-pin {command[0]}: interrupted"]
    assert run.survivors() == []
    assert _snapshot(previous) == before  # nothing written, nothing left half-written


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
@pytest.mark.slow
@pytest.mark.parametrize("gap", [1.0, 0.05], ids=["1s-later", "during-the-stop"])
def test_a_second_interrupt_does_not_hang(
    start: Callable[..., Command], previous: Path, gap: float
) -> None:
    before = _snapshot(previous)
    run = start(*STUDY, "--out", str(previous))
    run.wait_for_workers(2)
    run.signal(signal.SIGINT, group=True)
    time.sleep(gap)
    if run.proc.poll() is None:  # the first one may have ended it already
        run.signal(signal.SIGINT, group=True)
    assert run.wait() == 130
    assert run.stderr().splitlines() == ["puma-pin study: interrupted"]
    assert run.survivors() == []
    assert _snapshot(previous) == before


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
@pytest.mark.slow
@pytest.mark.parametrize("command", [STUDY, ROBUSTNESS], ids=["study", "robustness"])
def test_sigterm_stops_the_command_and_leaves_no_worker(
    start: Callable[..., Command], previous: Path, command: list[str]
) -> None:
    before = _snapshot(previous)
    run = start(*command, "--out", str(previous))
    run.wait_for_workers(2)
    run.signal(signal.SIGTERM)
    assert run.wait() == 128 + signal.SIGTERM
    assert run.stderr().splitlines() == [f"puma-pin {command[0]}: terminated"]
    assert run.survivors() == []
    assert _snapshot(previous) == before


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
@pytest.mark.slow
def test_workers_die_with_a_killed_main_process(
    start: Callable[..., Command], previous: Path
) -> None:
    run = start(*STUDY, "--out", str(previous))
    run.wait_for_workers(2)
    run.signal(signal.SIGKILL)
    assert run.wait() == -signal.SIGKILL
    assert run.survivors() == []


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
@pytest.mark.slow
def test_validate_stops_on_one_interrupt(start: Callable[..., Command]) -> None:
    run = start("validate", "--samples", "1000000", "--quiet")
    run.wait_for_library("pinocchio")  # the command runs (the CLI loads it only then)
    run.signal(signal.SIGINT, group=True)
    assert run.wait() == 130
    assert run.stderr().splitlines() == ["puma-pin validate: interrupted"]


# The pool itself, in this process: the normal end, and an error in the body.


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
def test_a_pool_that_ends_normally_restores_the_signal_handlers() -> None:
    handlers = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
    with process_pool(2) as pool:
        assert pool is not None
        assert signal.getsignal(signal.SIGTERM) is not handlers[1]  # the clean stop is armed
        assert pool.submit(signal.getsignal, signal.SIGINT).result() == signal.SIG_IGN
        assert sorted(pool.map(abs, [-1, -2, 3])) == [1, 2, 3]
    assert [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)] == handlers
    with process_pool(0) as none:
        assert none is None


def _until(condition: Callable[[], bool]) -> None:
    deadline = time.monotonic() + START
    while not condition():
        assert time.monotonic() < deadline, "condition not met"
        time.sleep(0.01)


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
def test_an_error_in_the_body_cancels_the_work_and_ends_the_workers() -> None:
    with pytest.raises(RuntimeError, match="in the body"), process_pool(2) as pool:
        assert pool is not None
        assert pool.submit(abs, -1).result() == 1
        workers = multiprocessing.active_children()
        queued = [pool.submit(time.sleep, 600) for _ in range(8)]
        _until(lambda: queued[0].running())  # a worker has it
        raise RuntimeError("in the body")
    assert len(workers) == 2 and not any(p.is_alive() for p in workers)
    _until(lambda: all(f.done() for f in queued))  # none waited for: cancelled or failed
    assert any(f.cancelled() for f in queued)
    assert all(f.exception() is not None for f in queued if not f.cancelled())


@pytest.mark.skipif(
    not Path("/proc/self/task").is_dir(), reason="finds the worker processes through /proc"
)
def test_a_stop_by_interrupt_keeps_ignoring_signals_until_the_exit() -> None:
    handlers = [signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)]
    try:
        with pytest.raises(KeyboardInterrupt), process_pool(2) as pool:
            assert pool is not None
            assert pool.submit(abs, -1).result() == 1
            workers = multiprocessing.active_children()
            raise KeyboardInterrupt
        assert len(workers) == 2 and not any(p.is_alive() for p in workers)
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    finally:
        for s, handler in zip((signal.SIGINT, signal.SIGTERM), handlers, strict=True):
            signal.signal(s, handler)
