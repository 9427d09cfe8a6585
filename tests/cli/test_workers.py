"""The commands' worker pool in-process (``puma_pin.cli.workers``): no pool for 0 processes, the
work done by the workers, the signal handlers set for the pool and restored after it, and an
error in the body that ends the workers and goes on. Real signals and a killed main process are
``test_interrupts``' (out of the mutation loop: minutes of work each).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading

import pytest

from puma_pin.cli.workers import Terminated, _die_with_parent, _stop, process_pool


def _worker_view() -> tuple[int, int, object]:
    """(pid, parent pid, SIGINT's disposition) as a worker sees them."""
    return os.getpid(), os.getppid(), signal.getsignal(signal.SIGINT)


def _death_signal() -> int:
    """The signal this process gets when its parent ends (Linux ``PR_GET_PDEATHSIG``)."""
    value = ctypes.c_int()
    ctypes.CDLL(None).prctl(2, ctypes.byref(value), 0, 0, 0)
    return value.value


def test_no_processes_is_no_pool() -> None:
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with process_pool(0) as pool:
        assert pool is None
        assert signal.getsignal(signal.SIGINT) is handlers[signal.SIGINT]
    assert {s: signal.getsignal(s) for s in handlers} == handlers


def test_the_workers_do_the_work_ignoring_ctrl_c_and_the_handlers_come_back() -> None:
    others = set(multiprocessing.active_children())  # not the pool's
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with process_pool(2) as pool:
        assert pool is not None
        for s in before:  # the pool's own handlers while it runs
            assert signal.getsignal(s) not in (before[s], signal.SIG_IGN, signal.SIG_DFL)
        views = [pool.submit(_worker_view).result() for _ in range(4)]
        assert all(parent == os.getpid() and pid != os.getpid() for pid, parent, _ in views)
        assert {sigint for _, _, sigint in views} == {signal.SIG_IGN}
        if sys.platform.startswith("linux"):
            assert pool.submit(_death_signal).result() == signal.SIGKILL
    assert {s: signal.getsignal(s) for s in before} == before
    assert set(multiprocessing.active_children()) <= others


def test_an_error_in_the_body_ends_the_workers_and_goes_on() -> None:
    others = set(multiprocessing.active_children())  # not the pool's
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with pytest.raises(ValueError, match="in the body"), process_pool(2) as pool:
        assert pool is not None
        pool.submit(os.getpid).result()
        assert set(multiprocessing.active_children()) - others
        raise ValueError("in the body")
    assert set(multiprocessing.active_children()) <= others
    assert {s: signal.getsignal(s) for s in before} == before  # not a signal: restored


def test_a_stop_by_ctrl_c_leaves_the_signals_ignored() -> None:
    others = set(multiprocessing.active_children())  # not the pool's
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with pytest.raises(KeyboardInterrupt), process_pool(1) as pool:
            assert pool is not None
            pool.submit(os.getpid).result()
            raise KeyboardInterrupt
        assert set(multiprocessing.active_children()) <= others
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    finally:
        for s, h in before.items():
            signal.signal(s, h)


def test_sigterm_in_the_main_process_is_terminated_with_status_143() -> None:
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with pytest.raises(Terminated), process_pool(1) as pool:
            assert pool is not None
            handler = signal.getsignal(signal.SIGTERM)
            assert callable(handler)
            handler(signal.SIGTERM, None)
        assert Terminated.status == 128 + signal.SIGTERM
        with pytest.raises(KeyboardInterrupt) as exc, process_pool(1):
            handler = signal.getsignal(signal.SIGINT)
            assert callable(handler)
            handler(signal.SIGINT, None)
        assert type(exc.value) is KeyboardInterrupt
    finally:
        for s, h in before.items():
            signal.signal(s, h)


def test_a_pool_outside_the_main_thread_leaves_the_handlers_alone() -> None:
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    seen: list[object] = []

    def body() -> None:
        with process_pool(1) as pool:
            assert pool is not None
            seen.append(pool.submit(os.getpid).result())
            seen.append(signal.getsignal(signal.SIGINT))

    thread = threading.Thread(target=body)
    thread.start()
    thread.join()
    assert len(seen) == 2 and seen[1] is before[signal.SIGINT]
    assert {s: signal.getsignal(s) for s in before} == before


def test_stop_ends_only_the_pools_workers() -> None:
    from concurrent.futures import ProcessPoolExecutor

    other = multiprocessing.Process(target=signal.pause)
    other.start()
    try:
        before = set(multiprocessing.active_children())
        pool = ProcessPoolExecutor(2)
        pool.submit(os.getpid).result()
        assert set(multiprocessing.active_children()) > before
        _stop(pool, before)
        assert set(multiprocessing.active_children()) == before and other.is_alive()
    finally:
        other.kill()
        other.join()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_die_with_parent_arms_the_death_signal_in_a_child() -> None:
    with multiprocessing.get_context("fork").Pool(1) as pool:
        armed, value = pool.apply(_arm_and_read)
    assert armed is True and value == signal.SIGKILL


def _arm_and_read() -> tuple[bool, int]:
    return _die_with_parent(), _death_signal()
