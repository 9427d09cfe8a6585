"""Atomic output: nothing is ever left half-written.

Every file the package writes goes through :func:`write_text_atomic`: a temporary file beside the
destination (so the final rename stays on one file system), given the mode an ordinary ``open``
would give (``0o666`` less the umask; ``mkstemp`` alone gives ``0o600``), then renamed over the
destination. A failure names the destination, never the hidden temporary file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["OutputError", "destination", "write_bytes_atomic", "write_text_atomic"]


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


def destination(path: Path | str, default_name: str) -> Path:
    """``path`` itself, or ``path / default_name`` when ``path`` is an existing folder.

    >>> destination(Path("/"), "x.json")
    PosixPath('/x.json')
    >>> destination(Path("/no/such/out.json"), "x.json")
    PosixPath('/no/such/out.json')
    """
    path = Path(path)
    return path / default_name if path.is_dir() else path


def write_text_atomic(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder, then rename.

    Missing parent folders are created. Returns the path written.

    Raises
    ------
    OutputError
        When the folder or the file cannot be written (naming ``path``); nothing is left behind.
    """
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: Path | str, data: bytes) -> Path:
    """Write ``data`` to ``path`` as :func:`write_text_atomic` writes text; returns the path."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(path, exc.strerror or str(exc)) from exc
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(path, exc.strerror or str(exc)) from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
