"""The one progress facility of the command line: a tqdm bar on a terminal, silent otherwise.

The numerics never print; they take a callback (``progress(name, done)``, as
:func:`puma_pin.dynamics.validate.validate`). :func:`progress_bar` turns such callbacks into one
bar on stderr, shown only when stderr is a terminal and ``--quiet`` is not given.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TextIO

from tqdm import tqdm

from .arguments import WIDTH

__all__ = ["progress_bar"]


@contextmanager
def progress_bar(
    total: int, desc: str, quiet: bool = False, unit: str = "it", file: TextIO | None = None
) -> Iterator[Callable[[str, int], None]]:
    """A bar of ``total`` steps; yields the callback ``progress(name, done)``.

    ``done`` counts the steps of the part ``name`` (a backend, a scenario); the bar adds them up
    and shows the current part. Shown on ``file`` (default stderr) only if it is a terminal and
    ``quiet`` is false.
    """
    stream = sys.stderr if file is None else file
    bar = tqdm(
        total=total,
        desc=desc,
        unit=unit,
        file=stream,
        disable=True if quiet else None,  # None: tqdm shows it only on a terminal
        ncols=min(WIDTH, shutil.get_terminal_size((WIDTH, 24)).columns),
        leave=False,
    )
    last: dict[str, int] = {}

    def progress(name: str, done: int) -> None:
        step = done - last.get(name, 0)
        last[name] = done
        bar.set_postfix_str(name, refresh=False)
        bar.update(step)

    try:
        yield progress
    finally:
        bar.close()
