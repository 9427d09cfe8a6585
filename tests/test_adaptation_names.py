"""Adaptation's parameter names against its per-parameter settings (found by Hypothesis in
tests/test_bad_input.py: a mismatch was named by gamma alone, and an empty name was accepted)."""

import pytest

from puma_pin import Adaptation


def test_an_empty_name_is_refused_by_parameters() -> None:
    with pytest.raises(ValueError, match=r"^parameters must be a non-empty sequence of names"):
        Adaptation(["Im1", ""], [1.0, 1.0], [0.0, 0.0], [2.0, 2.0])


@pytest.mark.parametrize("field", ["gamma", "lower", "upper"])
def test_a_setting_of_another_length_names_itself_and_parameters(field: str) -> None:
    kw = {"gamma": [1.0, 1.0], "lower": [0.0, 0.0], "upper": [2.0, 2.0]}
    kw[field] = kw[field] + [kw[field][0]]
    with pytest.raises(ValueError, match=rf"^{field} must have shape \(2,\), one entry per name "
                       r"of parameters \('Im1', 'Im2'\), got \(3,\)"):  # fmt: skip
        Adaptation(["Im1", "Im2"], **kw)


def test_matching_lengths_are_accepted() -> None:
    a = Adaptation(["Im1", "Im2"], [1.0, 2.0], [0.0, 0.5], [2.0, 3.0])
    assert a.parameters == ("Im1", "Im2")
    assert a.gamma.tolist() == [1.0, 2.0] and a.lower.tolist() == [0.0, 0.5]
