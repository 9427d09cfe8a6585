"""The study's figures drawn on a process pool: the same files as drawn serially, progress
reported, and a failed figure leaving the output folder as it was."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from puma_pin.cli.workers import process_pool
from puma_pin.report import figures
from puma_pin.report.study import write_study
from puma_pin.study.run import StudyResult, run_study

# a thesis scenario (its error figure), two loads (the estimates figure) and a case of the
# controller comparison (its figure on log axes): every kind of figure but the identification's
SPECS = [("no-load", "thesis"), ("full-load", "thesis"), ("controllers", "no-load")]


@pytest.fixture(scope="module")
def small() -> StudyResult:
    return run_study(SPECS, trials=1)


def _figures(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "figures").glob("*"))}


def test_figures_drawn_on_a_pool_are_the_serial_ones_byte_for_byte(
    small: StudyResult, tmp_path: Path
) -> None:
    serial = write_study(small, tmp_path / "serial")
    seen: list[tuple[int, int]] = []
    with process_pool(2) as pool:
        assert pool is not None
        pooled = write_study(
            small, tmp_path / "pool", executor=pool, progress=lambda d, n: seen.append((d, n))
        )
    a, b = _figures(tmp_path / "serial"), _figures(tmp_path / "pool")
    assert set(a) >= {"path.png", "error_no-load.png", "estimates_loads.png"}
    assert "controllers_no-load.png" in a
    assert a.keys() == b.keys()
    for name in a:
        assert a[name] == b[name], name
    assert [p.relative_to(tmp_path / "serial") for p in serial] == [
        p.relative_to(tmp_path / "pool") for p in pooled
    ]
    report = (tmp_path / "serial" / "REPORT.md").read_text(encoding="utf-8")
    assert report == (tmp_path / "pool" / "REPORT.md").read_text(encoding="utf-8")
    total = len(a)
    assert seen == [(d, total) for d in range(total + 1)]
    assert not [p for p in (tmp_path / "pool").iterdir() if p.name.startswith(".")]


def test_serial_progress_counts_every_figure(small: StudyResult, tmp_path: Path) -> None:
    seen: list[tuple[int, int]] = []
    write_study(small, tmp_path, progress=lambda d, n: seen.append((d, n)))
    total = len(list((tmp_path / "figures").glob("*.png")))
    assert total > 3
    assert seen == [(d, total) for d in range(total + 1)]


def _broken(*args: Any) -> Path:
    raise RuntimeError("cannot draw this figure")


def test_a_figure_that_fails_on_the_executor_leaves_the_folder_as_it_was(
    small: StudyResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "REPORT.md").write_text("the previous report\n", encoding="utf-8")
    monkeypatch.setattr(figures, "comparison_figure", _broken)  # before the workers exist
    with (
        pytest.raises(RuntimeError, match="cannot draw this figure"),
        process_pool(2) as pool,
    ):
        assert pool is not None
        write_study(small, tmp_path, executor=pool)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["REPORT.md"]
    assert (tmp_path / "REPORT.md").read_text(encoding="utf-8") == "the previous report\n"


def test_without_figures_nothing_is_drawn_and_no_progress_is_reported(
    small: StudyResult, tmp_path: Path
) -> None:
    seen: list[tuple[int, int]] = []
    with ThreadPoolExecutor(2) as pool:
        write_study(
            small,
            tmp_path,
            with_figures=False,
            executor=pool,
            progress=lambda d, n: seen.append((d, n)),
        )
    assert seen == []
    assert not (tmp_path / "figures").exists()
