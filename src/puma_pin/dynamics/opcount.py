"""Floating-point operation counting by instrumentation.

:class:`CountingFloat` is a ``float`` that tallies every multiplication (and division) and addition
(and subtraction) it takes part in, in a :class:`OpCounter`. Running a generic-scalar algorithm
(:mod:`~puma_pin.dynamics.newton_euler`, :mod:`~puma_pin.dynamics.walker_orin`) on such numbers
counts the operations it really executes. Operations with an exact 0 or an exact +-1 (a
multiplication by 0 or +-1, an addition of 0) are tallied apart as *trivial*: code specialised to
the PUMA's kinematic structure (twists of 0 and +-90 degrees) would not perform them.

>>> c = OpCounter()
>>> x, y = c.wrap(2.0), c.wrap(3.0)
>>> z = x * y + 1.0 * x
>>> (c.mul, c.add, c.trivial_mul)
(2, 1, 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["CountingFloat", "OpCounter"]


def _is_trivial_factor(x: float) -> bool:
    return x == 0.0 or x == 1.0 or x == -1.0


@dataclass
class OpCounter:
    """Tallies of operations; ``mul`` and ``add`` include the trivial ones."""

    mul: int = 0
    add: int = 0
    trivial_mul: int = 0
    trivial_add: int = 0
    trig: int = 0
    sqrt: int = 0

    def wrap(self, x: float) -> CountingFloat:
        """``x`` as a number that reports to this counter."""
        return CountingFloat(x, self)

    def sincos(self, x: float) -> tuple[CountingFloat, CountingFloat]:
        """``(sin x, cos x)``, counted as two trigonometric evaluations."""
        self.trig += 2
        return self.wrap(math.sin(x)), self.wrap(math.cos(x))

    @property
    def nontrivial(self) -> int:
        """Multiplications and additions less the trivial ones."""
        return self.mul + self.add - self.trivial_mul - self.trivial_add

    def as_dict(self) -> dict[str, int]:
        """All tallies by name."""
        return {
            "mul": self.mul,
            "add": self.add,
            "total": self.mul + self.add,
            "trivial_mul": self.trivial_mul,
            "trivial_add": self.trivial_add,
            "nontrivial": self.nontrivial,
            "trig": self.trig,
            "sqrt": self.sqrt,
        }


class CountingFloat(float):
    """A float that counts the arithmetic it takes part in (see module docstring)."""

    counter: OpCounter

    def __new__(cls, value: float, counter: OpCounter) -> CountingFloat:
        self = super().__new__(cls, value)
        self.counter = counter
        return self

    def _mul(self, other: Any, result: float) -> CountingFloat:
        c = self.counter
        c.mul += 1
        if _is_trivial_factor(float(self)) or _is_trivial_factor(float(other)):
            c.trivial_mul += 1
        return CountingFloat(result, c)

    def _add(self, other: Any, result: float) -> CountingFloat:
        c = self.counter
        c.add += 1
        if float(self) == 0.0 or float(other) == 0.0:
            c.trivial_add += 1
        return CountingFloat(result, c)

    def __mul__(self, other: Any) -> CountingFloat:
        return self._mul(other, float(self) * float(other))

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> CountingFloat:
        return self._mul(other, float(self) / float(other))

    def __rtruediv__(self, other: Any) -> CountingFloat:
        return self._mul(other, float(other) / float(self))

    def __add__(self, other: Any) -> CountingFloat:
        return self._add(other, float(self) + float(other))

    __radd__ = __add__

    def __sub__(self, other: Any) -> CountingFloat:
        return self._add(other, float(self) - float(other))

    def __rsub__(self, other: Any) -> CountingFloat:
        return self._add(other, float(other) - float(self))

    def __neg__(self) -> CountingFloat:
        return CountingFloat(-float(self), self.counter)

    def sqrt(self) -> CountingFloat:
        """Square root, counted apart."""
        self.counter.sqrt += 1
        return CountingFloat(math.sqrt(float(self)), self.counter)
