"""The value parsers of ``robustness --scheduler`` and ``animate --fps`` / ``--payload-com``
on both sides of each bound."""

from __future__ import annotations

import argparse

import pytest

from puma_pin.cli.animate import MAX_OFFSET, _offset, _positive
from puma_pin.cli.robustness import _address


@pytest.mark.parametrize(
    "text", ["localhost:8786", " tcp://10.0.0.2:1 ", "[::1]:65535", "tls://host-2.lan:443"]
)
def test_a_scheduler_address_is_kept_as_given(text: str) -> None:
    assert _address(text) == text.strip()


@pytest.mark.parametrize(
    "text", ["localhost", "host:0", "host:65536", "a b:80", "tcp://:80", "host:123456", ""]
)
def test_a_bad_scheduler_address_is_refused_by_value(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError) as exc:
        _address(text)
    assert str(exc.value) == (
        f"expected a Dask scheduler address HOST:PORT or SCHEME://HOST:PORT, got {text!r}"
    )


def test_positive_refuses_zero_and_below() -> None:
    assert _positive("0.5") == 0.5 and _positive("1e-300") == 1e-300
    for text in ("0", "-1", "nan", "inf", "x"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            _positive(text)
        assert str(exc.value) == f"expected a finite number > 0, got {text!r}"


def test_offset_accepts_its_bounds_and_refuses_beyond() -> None:
    assert _offset(str(MAX_OFFSET)) == MAX_OFFSET and _offset(f"-{MAX_OFFSET}") == -MAX_OFFSET
    assert _offset("0") == 0.0
    for text in (f"{MAX_OFFSET * 1.001}", "-11", "nan", "inf", "x"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            _offset(text)
        assert str(exc.value) == f"expected a finite number in [-10, 10] (m), got {text!r}"
