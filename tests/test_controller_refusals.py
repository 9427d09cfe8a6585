"""Gains or an adaptation of the wrong type are refused by name, before any of their attributes
is read (found by the controller mutation tests, issue 14)."""

from typing import Any

import pytest

from puma_pin import AKB86, Adaptation, CraigAdaptive, Gains, PinocchioDynamics, SlotineLi

MODEL = PinocchioDynamics(AKB86)
A = Adaptation(("Im1",), [1.0], [0.5], [2.0])
BAD: Any = "not gains"


def test_craig_refuses_gains_of_the_wrong_type_by_name() -> None:
    with pytest.raises(TypeError, match="gains must be Gains"):
        CraigAdaptive(MODEL, BAD, A)  # AttributeError: 'str' object has no attribute 'n'


def test_slotine_li_refuses_gains_of_the_wrong_type_by_name() -> None:
    with pytest.raises(TypeError, match="gains must be Gains"):
        SlotineLi(MODEL, BAD, A)  # AttributeError: 'str' object has no attribute 'n'


def test_slotine_li_refuses_an_adaptation_of_the_wrong_type_by_name() -> None:
    with pytest.raises(TypeError, match="adaptation an Adaptation"):
        SlotineLi(MODEL, Gains.thesis(), BAD)  # AttributeError: ... 'parameters'
