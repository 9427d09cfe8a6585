"""The ``puma-pin`` command line (top layer; the only place that prints)."""

from .main import main

__all__ = ["main"]
