"""Atomic output to regular files: nothing is left half-written, nothing else is replaced.

Every file the package writes goes through :func:`atomic_output` (or :func:`write_text_atomic`,
:func:`write_bytes_atomic` built on it): a temporary file beside the destination (so the final
rename stays on one file system), given the mode an ordinary ``open`` would give (``0o666``
less the umask; ``mkstemp`` alone gives ``0o600``), then renamed over the destination. A failure
names the destination, never the hidden temporary file.

What a destination may be:

* a regular file, or a name not yet taken: written as above;
* a symbolic link to a regular file or to a name not yet taken (a dangling link): the link is
  followed, to the end of a chain, and its *target* is written the same way (the temporary file
  in the target's folder, renamed onto the target), so the link stays a link;
* anything else (a folder, a device such as ``/dev/null``, a FIFO, a socket, a link loop) is
  refused with :class:`OutputError` before anything is written: a rename over it would replace
  the node itself.

:func:`output_target` applies that rule alone, so that callers can check a destination before
any work is done.
"""

from __future__ import annotations

import errno
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = [
    "OutputError",
    "atomic_output",
    "destination",
    "move_into_place",
    "output_target",
    "write_bytes_atomic",
    "write_text_atomic",
]


class OutputError(OSError):
    """A file could not be written; ``str()`` names the destination and the reason."""

    def __init__(self, path: Path, reason: str) -> None:
        super().__init__(f"cannot write {path}: {reason}")
        self.path = path
        self.reason = reason


def _umask() -> int:
    mask = os.umask(0)  # the only way to read it; set straight back
    os.umask(mask)
    return mask


def _kind(mode: int) -> str:
    """What a file that is not a regular file is, in words."""
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def destination(path: Path | str, default_name: str) -> Path:
    """``path`` itself, or ``path / default_name`` when ``path`` is an existing folder.

    >>> destination(Path("/"), "x.json")
    PosixPath('/x.json')
    >>> destination(Path("/no/such/out.json"), "x.json")
    PosixPath('/no/such/out.json')
    """
    path = Path(path)
    return path / default_name if path.is_dir() else path


def output_target(path: Path | str) -> Path:
    """The file a write to ``path`` replaces: ``path``, or the end of its chain of links.

    Nothing is written. ``path`` may name a regular file, a name not yet taken, or a symbolic
    link to either.

    >>> output_target("/no/such/out.json")
    PosixPath('/no/such/out.json')
    >>> output_target("/dev/null")
    Traceback (most recent call last):
    ...
    puma_pin._io.OutputError: cannot write /dev/null: it is a character device; expected ...

    Raises
    ------
    OutputError
        Naming ``path`` if it is (or links to) anything but a regular file, or a link loop.
    """
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    try:
        mode = os.stat(target).st_mode
    except (FileNotFoundError, NotADirectoryError):  # a new name (or under a file: the write
        return target  # itself then fails, naming path)
    except OSError as exc:  # a link loop (ELOOP), a name too long, ...
        raise OutputError(path, exc.strerror or str(exc)) from exc
    if not stat.S_ISREG(mode):
        via = f"it links to {target}, which is" if target != path else "it is"
        raise OutputError(path, f"{via} {_kind(mode)}; expected a regular file or a new file name")
    return target


@contextmanager
def atomic_output(path: Path | str) -> Iterator[Path]:
    """A temporary file to write in place of ``path``; moved onto it when the block succeeds.

    The temporary file is in the folder of :func:`output_target` ``(path)`` (created if missing)
    and ends in ``path``'s suffix, so writers that go by the suffix (``savefig``) still work.
    If the block raises, the temporary file is removed and ``path`` is left as it was.

    Raises
    ------
    OutputError
        Naming ``path``, when it may not be written (see the module's rules), or when the folder
        or the file cannot be written (an ``OSError`` inside the block is turned into one).
    """
    path = Path(path)
    target = output_target(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=f".tmp{target.suffix}", dir=target.parent
        )
        os.close(fd)
    except OSError as exc:
        raise OutputError(path, exc.strerror or str(exc)) from exc
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, output_target(path))  # checked again: the name may have changed since
    except OutputError:
        tmp.unlink(missing_ok=True)
        raise
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(path, exc.strerror or str(exc)) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder, then rename.

    Missing parent folders are created. Returns ``path``.

    Raises
    ------
    OutputError
        When ``path`` may not be written (a folder, a device, a FIFO, a socket, see the module's
        rules), or the folder or the file cannot be written (naming ``path``); nothing is left
        behind.
    """
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: Path | str, data: bytes) -> Path:
    """Write ``data`` to ``path`` as :func:`write_text_atomic` writes text; returns ``path``."""
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def move_into_place(source: Path | str, path: Path | str) -> Path:
    """Move the finished file ``source`` onto ``path`` by the module's rules; returns ``path``.

    A rename when ``source`` is on the target's file system (the usual case: ``source`` was
    written beside it); otherwise a copy into a temporary file beside the target, then a rename.

    Raises
    ------
    OutputError
        Naming ``path``, as :func:`atomic_output`.
    """
    path = Path(path)
    target = output_target(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(source, target)
    except OSError as exc:
        if exc.errno != errno.EXDEV:  # a link to another file system: copy there first
            raise OutputError(path, exc.strerror or str(exc)) from exc
        with atomic_output(path) as tmp:
            shutil.copyfile(source, tmp)
        Path(source).unlink()
    return path
