"""What the study's figures promise in their captions and files: a figure saved into folders
that do not exist yet creates them; the estimates figure draws the truth solid and the bounds
dotted, as its title says, one row per scenario even for one; the error figure's time axis is
in milliseconds, as labelled."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from puma_pin.report import figures
from puma_pin.study.run import ScenarioResult, run_study
from puma_pin.study.scenarios import NO_LOAD, THESIS


@pytest.fixture(scope="module")
def no_load() -> ScenarioResult:
    (r,) = run_study([(NO_LOAD, THESIS)], trials=1).scenarios
    return r


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[Any]]:
    import matplotlib.pyplot as plt

    out: list[Any] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: out.append(fig) or path)
    yield out
    for fig in out:
        plt.close(fig)


def test_a_figure_creates_its_folders(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "path.png"
    assert figures.path_figure(path) == path and path.stat().st_size > 0


def test_estimates_figure_truth_solid_bounds_dotted(
    no_load: ScenarioResult, drawn: list[Any], tmp_path: Path
) -> None:
    figures.estimates_figure([no_load], tmp_path / "e.png")
    (fig,) = drawn
    assert "truth (solid) and bounds (dotted)" in fig._suptitle.get_text()
    assert len(fig.axes) == 3
    for k, ax in enumerate(fig.axes):
        est, truth, lower, upper = ax.get_lines()
        np.testing.assert_allclose(est.get_ydata(), no_load.estimates()[:, k])
        assert [truth.get_ydata()[0], lower.get_ydata()[0], upper.get_ydata()[0]] == [
            no_load.truth[k], no_load.lower[k], no_load.upper[k],
        ]  # fmt: skip
        assert truth.get_linestyle() == "-"
        assert lower.get_linestyle() == upper.get_linestyle() == ":"
        assert lower.get_linewidth() == upper.get_linewidth() == truth.get_linewidth()


def test_error_figure_time_in_ms(no_load: ScenarioResult, drawn: list[Any], tmp_path: Path) -> None:
    figures.error_figure(no_load, tmp_path / "err.png")
    (fig,) = drawn
    for ax in fig.axes:
        assert ax.get_xlabel() == "time (ms)"
        for line in ax.get_lines():
            np.testing.assert_allclose(line.get_xdata(), no_load.runs[0].result.t * 1e3)
