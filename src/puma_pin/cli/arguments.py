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
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from .._io import OutputError, output_target

__all__ = [
    "MAX_PAYLOAD",
    "MAX_PROCESSES",
    "Parser",
    "UsageError",
    "count",
    "nonnegative_real",
    "payload",
    "writable_destination",
    "writable_folder",
]

WIDTH = 100
"""Help texts and tables fit this many columns."""


class UsageError(Exception):
    """A user error found after parsing (an unwritable ``--out``): one line, exit status 2.

    Characters that would break the line (a newline in a file name) are shown escaped.

    >>> print(UsageError("RESULT", "no such file: a\\nb"))
    RESULT: no such file: a\\nb
    """

    def __init__(self, option: str, message: str) -> None:
        text = f"{option}: {message}"
        super().__init__("".join(c if c.isprintable() else repr(c)[1:-1] for c in text))


def _formatter(prog: str) -> argparse.HelpFormatter:
    width = min(WIDTH, shutil.get_terminal_size((WIDTH, 24)).columns)
    return argparse.RawDescriptionHelpFormatter(prog, width=width, max_help_position=32)


class Parser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors are one line (no usage block) and whose help fits 100
    columns; sub-command parsers are of the same class.

    An unrecognized option is reported by the sub-command that was given it
    (``puma-pin mjcf: error: unrecognized arguments: --physical``), not by ``puma-pin``.
    """

    def __init__(self, *args: object, **kwargs: object) -> None:
        kwargs.setdefault("formatter_class", _formatter)
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> argparse.Namespace:
        """Parse ``args``; leftovers are an error of the innermost sub-command given."""
        parsed, extra = self.parse_known_args(args, namespace)
        if extra:
            _command_parser(self, parsed).error(f"unrecognized arguments: {' '.join(extra)}")
        return parsed


def _command_parser(
    parser: argparse.ArgumentParser, args: argparse.Namespace
) -> argparse.ArgumentParser:
    """The (sub-)parser of the innermost sub-command named in ``args``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            chosen = action.choices.get(str(getattr(args, action.dest, "")))
            if chosen is not None:
                return _command_parser(chosen, args)
    return parser


def count(low: int, high: int | None = None) -> Callable[[str], int]:
    """Parser of an integer option ``>= low`` (and ``<= high`` if given).

    >>> count(1)("5")
    5
    >>> count(0)("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected an integer >= 0, got '-1'
    >>> count(1, 4)("5")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected an integer >= 1 and <= 4, got '5'
    """
    expected = f"an integer >= {low}" + ("" if high is None else f" and <= {high}")

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    parse.__name__ = expected.removeprefix("an ")
    return parse


MAX_PROCESSES = 256
"""The most parallel processes ``study --jobs`` and ``robustness --workers`` start. The pool
sizes an operating-system semaphore from it, which overflows beyond a C ``int``
(``--jobs 2147483647`` was a traceback); and each worker loads Pinocchio (about 100 MB), so
even 256 asks for more memory than most machines have. More processes than CPUs only contend."""


MAX_PAYLOAD = 100.0
"""The largest ``--payload`` accepted, kg: 40 times the PUMA 560's rated 2.5 kg and about four
times the arm's own moving mass (AKB86: 23.5 kg in links 2 to 6). The load's gravity torque at
joint 2 is then about 800 N m, several times what the arm's drives deliver, so no question about
this arm needs more; a mass far beyond it (``1e308``) only overflows the dynamics to ``inf``."""


def nonnegative_real(unit: str, high: float | None = None) -> Callable[[str], float]:
    """Parser of a finite real option ``>= 0`` (and ``<= high`` if given) in ``unit``.

    >>> nonnegative_real("kg")("2.3")
    2.3
    >>> nonnegative_real("kg")("-2")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a finite number >= 0 (kg), got '-2'
    >>> nonnegative_real("kg", 100.0)("1e308")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a finite number >= 0 and <= 100 (kg), got '1e308'
    """
    bound = "" if high is None else f" and <= {high:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = -1.0
        if not math.isfinite(value) or value < 0.0 or (high is not None and value > high):
            raise argparse.ArgumentTypeError(
                f"expected a finite number >= 0{bound} ({unit}), got {text!r}"
            )
        return value

    parse.__name__ = f"number >= 0{bound} ({unit})"
    return parse


payload = nonnegative_real("kg", MAX_PAYLOAD)
"""Parser of ``--payload``: a mass in kg, in ``[0, MAX_PAYLOAD]``."""


def _writable_ancestor(path: Path, option: str, what: Path) -> None:
    """Refuse ``what`` unless the nearest existing folder on the way to ``path`` is writable."""
    parent = path
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(option, f"cannot write {what}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(option, f"cannot write {what}: {parent} is not writable")


def writable_destination(path: Path | str, default_name: str, option: str = "--out") -> Path:
    """The file ``option`` names, checked before any work is done.

    ``path`` itself, or ``path / default_name`` when ``path`` is an existing folder or ends in
    ``/`` (a folder to create). Raises :class:`UsageError` naming ``option`` and the file if
    :func:`~puma_pin._io.output_target` refuses it (a folder, a device, a FIFO, a socket) or its
    nearest existing ancestor is not a writable folder.
    """
    if not str(path).strip():
        raise UsageError(option, "expected a file or folder name, got ''")
    folder = Path(path).is_dir() or str(path).endswith(("/", os.sep))  # "new/": a folder to make
    out = Path(path) / default_name if folder else Path(path)
    try:
        target = output_target(out)
    except OutputError as exc:
        raise UsageError(option, str(exc)) from exc
    _writable_ancestor(target.parent, option, out)
    return out


def writable_folder(
    path: Path | str,
    option: str = "--out",
    files: Sequence[str] = (),
    folders: Sequence[str] = (),
) -> Path:
    """The output folder ``option`` names, checked before any work is done.

    ``path`` must be a folder, or a name that can be made one (its nearest existing ancestor a
    writable folder). ``files`` and ``folders`` are the names the command writes inside it:
    each existing one must be what :func:`~puma_pin._io.output_target` accepts, or a folder.
    Raises :class:`UsageError` naming ``option`` and the path.
    """
    if not str(path).strip():
        raise UsageError(option, "expected a folder name, got ''")
    out = Path(path)
    if out.is_symlink() and not out.exists():
        raise UsageError(option, f"{out} is a dangling symbolic link; expected a folder")
    if out.exists() and not out.is_dir():
        raise UsageError(option, f"{out} exists and is not a folder")
    _writable_ancestor(out, option, out)
    for name in files:
        try:
            output_target(out / name)
        except OutputError as exc:
            raise UsageError(option, str(exc)) from exc
    for name in folders:
        sub = out / name
        if (sub.exists() or sub.is_symlink()) and not sub.is_dir():
            raise UsageError(option, f"cannot write into {sub}: it is not a folder")
    return out
