"""Worker processes for the commands that use them, and a clean stop: the one place for both.

:func:`process_pool` yields a :class:`~concurrent.futures.ProcessPoolExecutor` (``study
--jobs``, ``robustness --workers``) and makes every way of ending it clean:

* Ctrl-C (SIGINT) in the main process raises :class:`KeyboardInterrupt` as usual; SIGTERM raises
  :class:`Terminated`, a ``KeyboardInterrupt`` whose exit status is 143. On either, and on any
  error, the queued work is cancelled and the workers are terminated (SIGTERM, then SIGKILL
  after a second) before the exception goes on to :func:`puma_pin.cli.main.main`, which prints
  one line. Signals that arrive from then until the exit are ignored: a second Ctrl-C cannot
  interrupt the stop, which is bounded, nor the exit.
* Workers ignore SIGINT (a terminal sends Ctrl-C to the whole process group; only the main
  process acts on it) and die with the main process, even one killed by SIGKILL: on Linux the
  kernel sends them SIGKILL (``prctl(PR_SET_PDEATHSIG)``); elsewhere a thread in each worker
  watches ``os.getppid()``.

Outputs are not this module's concern: the commands write them only after the work is done, so
a stopped run leaves the previous ones as they were.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from multiprocessing.process import BaseProcess
from types import FrameType

__all__ = ["Terminated", "process_pool"]

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_GRACE = 1.0  # seconds a terminated worker gets before SIGKILL
_REAP = 10.0  # seconds at most to wait for a killed worker to be gone


class Terminated(KeyboardInterrupt):
    """SIGTERM received by the main process while its workers ran; exit status ``status``."""

    status = 128 + signal.SIGTERM


def _die_with_parent() -> bool:
    """Have Linux SIGKILL this process when its parent exits; False where that is not possible."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def _init_worker(parent: int | None) -> None:
    """Initializer of every worker: leave SIGINT to the main process, end with the parent.

    ``parent`` is the main process's id when it is the worker's parent (``fork``, ``spawn``),
    None when the worker's parent is a fork server (which itself ends with the main process).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    watched = os.getppid() if parent is None else parent
    if not _die_with_parent():
        threading.Thread(target=_watch_parent, args=(watched,), daemon=True).start()
    if os.getppid() != watched:  # the parent ended before the death signal was armed
        os._exit(1)


def _stop(pool: ProcessPoolExecutor, before: set[BaseProcess]) -> None:
    """Cancel the queued work and end the pool's workers, in bounded time."""
    pool.shutdown(wait=False, cancel_futures=True)
    workers = [p for p in multiprocessing.active_children() if p not in before]
    for p in workers:
        p.terminate()
    deadline = time.monotonic() + _GRACE
    for p in workers:
        _reap(p, deadline)
    for p in workers:
        if p.exitcode is None:
            p.kill()
    deadline = time.monotonic() + _REAP  # SIGKILL cannot be refused: only the reaping is left
    for p in workers:
        _reap(p, deadline)


def _reap(p: BaseProcess, deadline: float) -> None:
    """Wait until ``p``'s exit is recorded, or ``deadline``.

    The executor's own thread may reap the same worker: then this thread's ``waitpid`` fails
    (ECHILD) and ``p`` reads as alive until that thread, which must get the GIL back first,
    records the exit code. On a loaded machine that took long enough for a check right after
    the stop to see a live worker (CI), so this waits for the exit code, not for one ``join``.
    """
    while p.exitcode is None and time.monotonic() < deadline:
        p.join(0.01)
        if p.exitcode is None:
            time.sleep(0.01)


@contextmanager
def process_pool(processes: int) -> Iterator[ProcessPoolExecutor | None]:
    """A pool of ``processes`` worker processes (0: None, the caller runs serially).

    On a normal exit the pool is shut down after its work; on Ctrl-C, SIGTERM (raised here as
    :class:`Terminated`) or any error, the queued work is cancelled, the workers are ended, and
    the exception propagates. The previous SIGINT and SIGTERM handlers are restored, except
    after a stop by one of these signals: the command is then ending, and they stay ignored.
    """
    if processes == 0:
        yield None
        return
    main = os.getpid()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        if os.getpid() != main:  # a worker, forked before its initializer ran: act as it will
            if signum == signal.SIGTERM:
                signal.signal(signum, signal.SIG_DFL)
                os.kill(os.getpid(), signum)
            return
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()

    handled = (signal.SIGINT, signal.SIGTERM)
    restore = threading.current_thread() is threading.main_thread()
    previous = {s: signal.getsignal(s) for s in handled}
    if restore:  # signal handlers can only be set in the main thread
        for s in handled:
            signal.signal(s, on_signal)
    try:
        context = multiprocessing.get_context()
        parent = None if context.get_start_method() == "forkserver" else main
        before = set(multiprocessing.active_children())
        pool = ProcessPoolExecutor(
            processes, mp_context=context, initializer=_init_worker, initargs=(parent,)
        )
        try:
            yield pool
            pool.shutdown()
        except BaseException as exc:
            if restore:  # nothing interrupts the stop
                for s in handled:
                    signal.signal(s, signal.SIG_IGN)
            _stop(pool, before)
            # Stopped by a signal, the command is ending: a second one must not interrupt that.
            restore = restore and not isinstance(exc, KeyboardInterrupt)
            raise
    finally:
        if restore:
            for s, handler in previous.items():
                if handler is not None:  # None: a handler not set from Python, left alone
                    signal.signal(s, handler)
