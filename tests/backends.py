"""The backends the shared property tests run over: the library's own registry."""

from puma_pin.dynamics.backends import BACKENDS

__all__ = ["BACKENDS"]
