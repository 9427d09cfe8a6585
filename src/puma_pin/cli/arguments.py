"""Shared pieces of the command line: the parser and the value checks of its options.

Every user error ends in one line on stderr, ``puma-pin COMMAND: error: ...`` naming the option
and what it expects, and exit status 2 (argparse's convention for usage errors); a validation
that finds a disagreement exits 1.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

__all__ = ["Parser", "UsageError", "count", "nonnegative_real", "writable_destination"]

WIDTH = 100
"""Help texts and tables fit this many columns."""


class UsageError(Exception):
    """A user error found after parsing (an unwritable ``--out``): one line, exit status 2."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(f"{option}: {message}")


def _formatter(prog: str) -> argparse.HelpFormatter:
    width = min(WIDTH, shutil.get_terminal_size((WIDTH, 24)).columns)
    return argparse.RawDescriptionHelpFormatter(prog, width=width, max_help_position=32)


class Parser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors are one line (no usage block) and whose help fits 100
    columns; sub-command parsers are of the same class."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        kwargs.setdefault("formatter_class", _formatter)
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def count(low: int) -> Callable[[str], int]:
    """Parser of an integer option ``>= low``.

    >>> count(1)("5")
    5
    >>> count(0)("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected an integer >= 0, got '-1'
    """

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def nonnegative_real(unit: str) -> Callable[[str], float]:
    """Parser of a finite real option ``>= 0`` in ``unit``.

    >>> nonnegative_real("kg")("2.3")
    2.3
    >>> nonnegative_real("kg")("-2")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a finite number >= 0 (kg), got '-2'
    """

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = -1.0
        if not math.isfinite(value) or value < 0.0:
            raise argparse.ArgumentTypeError(
                f"expected a finite number >= 0 ({unit}), got {text!r}"
            )
        return value

    parse.__name__ = f"number >= 0 ({unit})"
    return parse


def writable_destination(path: Path | str, default_name: str) -> Path:
    """The file ``--out`` names, checked before any work is done.

    ``path`` itself, or ``path / default_name`` when ``path`` is an existing folder or ends in
    ``/`` (a folder to create). Raises :class:`UsageError` naming the file if it is a folder or
    its nearest existing ancestor is not a writable folder.
    """
    if not str(path).strip():
        raise UsageError("--out", "expected a file or folder name, got ''")
    folder = Path(path).is_dir() or str(path).endswith(
        ("/", os.sep)
    )  # "new/" names a folder to make
    out = Path(path) / default_name if folder else Path(path)
    if out.is_dir():
        raise UsageError("--out", f"cannot write {out}: it is a folder")
    parent = out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError("--out", f"cannot write {out}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError("--out", f"cannot write {out}: {parent} is not writable")
    return out
