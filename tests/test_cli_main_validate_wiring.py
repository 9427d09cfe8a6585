"""``puma-pin validate``'s progress bar (its total and unit) with the bar replaced, and a usage
error's line keeping a printable character as it is while escaping a control character."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import pytest

from puma_pin import cli
from puma_pin.cli import progress
from puma_pin.cli.arguments import UsageError
from puma_pin.dynamics.backends import BACKENDS


def test_validate_counts_states_on_its_bar(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    seen: list[tuple[int, str, dict[str, Any]]] = []

    @contextlib.contextmanager
    def fake_bar(total: int, desc: str, **kw: Any) -> Iterator[Any]:
        seen.append((total, desc, kw))
        yield lambda name, done: None

    monkeypatch.setattr(progress, "progress_bar", fake_bar)
    assert cli.main(["validate", "--samples", "2", "--quiet"]) == 0
    assert seen == [(2 * len(BACKENDS), "validate", {"quiet": True, "unit": "state"})]
    capsys.readouterr()


def test_usage_error_escapes_only_what_breaks_the_line() -> None:
    assert str(UsageError("--out", "a\\b é\tc")) == "--out: a\\b é\\tc"
