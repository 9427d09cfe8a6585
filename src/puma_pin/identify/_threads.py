"""One BLAS thread for identification's dense algebra.

Identification factors tall, thin matrices (thousands of rows, tens of columns). On a loaded
machine OpenBLAS's worker threads then spin against each other: a 600 x 78 pivoted QR measured
1.2 s with two threads against 7 ms with one. :func:`one_blas_thread` sets every loaded
OpenBLAS (NumPy's and SciPy's each bundle one) to one thread for the call and restores the
previous count after; where no OpenBLAS is found it does nothing.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

__all__ = ["blas_threads", "one_blas_thread"]

F = TypeVar("F", bound=Callable[..., Any])

_SUFFIXES = ("64_", "")
_PREFIXES = ("scipy_openblas", "openblas")


def _libraries() -> list[tuple[Any, Any]]:
    """(get, set) thread-count functions of every OpenBLAS mapped into this process."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower()})
    except OSError:  # not Linux: leave the threads alone
        return []
    found = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    found.append((get, put))
                    break
            else:
                continue
            break
    return found


@functools.cache
def _cached() -> tuple[tuple[Any, Any], ...]:
    return tuple(_libraries())


@contextmanager
def blas_threads(count: int) -> Iterator[None]:
    """Run the block with ``count`` OpenBLAS threads, then restore the previous counts."""
    libs = _cached()
    before = [int(get()) for get, _ in libs]
    for _, put in libs:
        put(count)
    try:
        yield
    finally:
        for (_, put), n in zip(libs, before, strict=True):
            put(n)


def one_blas_thread(func: F) -> F:
    """Decorator: ``func`` runs under :func:`blas_threads` ``(1)``."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with blas_threads(1):
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
