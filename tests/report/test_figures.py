"""What each figure of the study draws, read back from the matplotlib figure before it is saved:
every curve's data against the runs it comes from (recomputed here), the reference lines
(truth, bounds, goal), titles, axis labels and scales. Small fixtures: one reduced run per
figure (1-2 trials).
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from puma_pin.cli.workers import process_pool
from puma_pin.report import figures
from puma_pin.report.study import write_study
from puma_pin.study import extensions
from puma_pin.study.run import ScenarioResult, StudyResult, run_study
from puma_pin.study.scenarios import CONVERGENCE, EXCITATION, LOAD_ESTIMATION, NO_LOAD, THESIS
from puma_pin.trajectory.paths import thesis_path


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[Any]]:
    """The figures drawn during a test, kept open instead of saved."""
    import matplotlib.pyplot as plt

    out: list[Any] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: out.append(fig) or path)
    yield out
    for fig in out:
        plt.close(fig)


def _study(*specs: tuple[str, str], trials: int = 2) -> StudyResult:
    return run_study(list(specs), trials=trials)


def _lines(ax: Any) -> dict[str, Any]:
    return {line.get_label(): line for line in ax.get_lines()}


def _hlines(ax: Any) -> list[float]:
    """The y of the horizontal reference lines (axhline: x in axes coordinates 0 -> 1)."""
    return [
        float(line.get_ydata()[0])
        for line in ax.get_lines()
        if list(line.get_xdata()) == [0, 1] and len(set(line.get_ydata())) == 1
    ]


def test_path_figure_draws_the_thesis_path_in_ms(drawn: list[Any], tmp_path: Path) -> None:
    assert figures.path_figure(tmp_path / "p.png") == tmp_path / "p.png"
    (fig,) = drawn
    p = thesis_path()
    t = np.linspace(0.0, p.duration, 501)
    q = p.evaluate(t)
    assert [ax.get_title() for ax in fig.axes] == [
        "position (fig. 6.2)",
        "velocity (fig. 6.3)",
        "acceleration (fig. 6.4)",
    ]
    for ax, y, unit in zip(fig.axes, q, ("rad", "rad/s", "rad/s$^2$"), strict=True):
        (line,) = ax.get_lines()
        np.testing.assert_allclose(line.get_xdata(), 1e3 * t)
        np.testing.assert_allclose(line.get_ydata(), y[:, 0])
        assert ax.get_xlabel() == "time (ms)" and ax.get_ylabel() == unit


def test_convergence_figure_lays_the_trials_end_to_end(drawn: list[Any], tmp_path: Path) -> None:
    r = _study((CONVERGENCE, "thesis")).results[0]
    figures.convergence_figure(r, tmp_path / "c.png")
    (fig,) = drawn
    length = r.adaptive[0].result.t[-1]
    assert len(fig.axes) == 3 and len(r.adaptive) == 2
    for k, ax in enumerate(fig.axes):
        assert ax.get_title() == f"{r.parameters[k]} (fig. 6.{5 + k})"
        curves = [line for line in ax.get_lines() if line.get_label() in ("estimate", "_child0")]
        estimates = [line for line in ax.get_lines() if len(line.get_xdata()) > 2]
        assert len(estimates) == len(r.adaptive) and curves
        for run, line in zip(r.adaptive, estimates, strict=True):
            shift = (run.trial - 1) * length
            np.testing.assert_allclose(line.get_xdata(), run.result.record_t + shift)
            np.testing.assert_allclose(line.get_ydata(), run.result.record[:, k])
        assert sorted(_hlines(ax)) == sorted([r.truth[k], r.lower[k], r.upper[k]])
        assert _lines(ax)["truth"].get_ydata()[0] == r.truth[k]
        assert _lines(ax)["bounds"].get_ydata()[0] == r.lower[k]
    assert fig.axes[0].get_ylabel() == "estimate (kg m$^2$)"
    assert tuple(fig.get_size_inches()) == (9.0, 2.6)
    first = next(line for line in fig.axes[0].get_lines() if len(line.get_xdata()) > 2)
    assert first.get_label() == "estimate"  # the first trial carries the legend's entry
    for k, ax in enumerate(fig.axes):
        refs = {float(ln.get_ydata()[0]): ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2}
        truth, low, high = refs[r.truth[k]], refs[r.lower[k]], refs[r.upper[k]]
        assert truth.get_color() == "k" and truth.get_linewidth() == 1
        assert {low.get_color(), high.get_color()} == {"0.6"}
        assert {low.get_linestyle(), high.get_linestyle()} == {":"}
        assert low.get_linewidth() == high.get_linewidth() == 1
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["estimate", "truth", "bounds"]
    assert fig.get_suptitle() == "convergence over 2 trials (variant thesis)"


def test_error_figure_draws_each_joints_error_in_degrees(drawn: list[Any], tmp_path: Path) -> None:
    r = _study((NO_LOAD, "thesis")).results[0]
    figures.error_figure(r, tmp_path / "e.png", joints=(0, 2))
    (fig,) = drawn
    assert [ax.get_title() for ax in fig.axes] == ["joint 1", "joint 3"]
    for ax, j in zip(fig.axes, (0, 2), strict=True):
        lines = _lines(ax)
        base = lines["computed torque"]
        assert base.get_linestyle() == "--"
        np.testing.assert_allclose(base.get_xdata(), 1e3 * r.baseline.result.t)
        np.testing.assert_allclose(base.get_ydata(), np.degrees(r.baseline.result.e[:, j]))
        for run in r.adaptive:
            line = lines[f"{run.controller} {run.trial}"]
            assert line.get_linestyle() == "-"
            np.testing.assert_allclose(line.get_ydata(), np.degrees(run.result.e[:, j]))
        assert ax.get_xlabel() == "time (ms)"
    assert fig.axes[0].get_ylabel() == "position error (deg)"
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["computed torque"] + [
        f"{run.controller} {run.trial}" for run in r.adaptive
    ]
    s = r.scenario
    assert fig.get_suptitle() == f"{s.name} ({s.variant}): {s.description}"
    colours = [_lines(fig.axes[0])[f"{x.controller} {x.trial}"].get_color() for x in r.adaptive]
    assert len({tuple(c) for c in colours}) == len(colours)  # one colour per trial


def test_estimates_figure_has_a_row_per_scenario(drawn: list[Any], tmp_path: Path) -> None:
    study = _study(("half-load", "thesis"), ("full-load", "thesis"))
    figures.estimates_figure(list(study.results), tmp_path / "s.png")
    (fig,) = drawn
    assert len(fig.axes) == 2 * 3
    for i, r in enumerate(study.results):
        est = r.estimates()
        for k in range(3):
            ax = fig.axes[3 * i + k]
            assert ax.get_title() == f"{r.scenario.name}: {r.parameters[k]}"
            (curve,) = [line for line in ax.get_lines() if line.get_marker() == "o"]
            np.testing.assert_array_equal(curve.get_xdata(), np.arange(len(est)))
            np.testing.assert_allclose(curve.get_ydata(), est[:, k])
            assert sorted(_hlines(ax)) == sorted([r.truth[k], r.lower[k], r.upper[k]])
        assert fig.axes[3 * i].get_ylabel() == "kg m$^2$"
    assert [ax.get_xlabel() for ax in fig.axes] == [""] * 3 + ["trial (0: initial)"] * 3


def test_load_estimation_figure_draws_the_worst_final_error_per_trial(
    drawn: list[Any], tmp_path: Path
) -> None:
    study = _study(("full-load", "thesis"), (LOAD_ESTIMATION, "full-load"), ("half-load", "thesis"))
    lines = extensions.load_estimation(study)
    assert lines
    figures.load_estimation_figure(lines, tmp_path / "l.png", 0.25)
    (fig,) = drawn
    cases = list(dict.fromkeys(x.case for x in lines))
    assert [ax.get_title() for ax in fig.axes] == cases
    for ax, case in zip(fig.axes, cases, strict=True):
        assert ax.get_yscale() == "log"
        drawn_lines = _lines(ax)
        group = [x for x in lines if x.case == case]
        for x, style in zip(group, ("--", "-"), strict=False):
            worst = [np.max(np.abs(run.final_deg)) for run in x.result.runs]
            line = drawn_lines[x.short]
            assert line.get_linestyle() == style
            np.testing.assert_allclose(line.get_ydata(), worst)
        assert drawn_lines["0.25 deg goal"].get_ydata()[0] == 0.25
    assert fig.axes[0].get_ylabel() == "largest |final e| over the 6 joints (deg)"
    assert fig.axes[-1].get_legend() is not None


def test_no_acceleration_figure_draws_max_error_of_joints_1_to_3(
    drawn: list[Any], tmp_path: Path
) -> None:
    from puma_pin.cli.study import specs

    todo = [*specs(["no-acceleration"], False)[:2], (NO_LOAD, "thesis")]
    groups = extensions.no_acceleration(_study(*todo, trials=1))
    figures.no_acceleration_figure(groups, tmp_path / "n.png")
    (fig,) = drawn
    assert [ax.get_title() for ax in fig.axes] == list(groups)
    for ax, group in zip(fig.axes, groups.values(), strict=True):
        for x in group:
            worst = [np.max(run.max_abs_deg[:3]) for run in x.result.runs]
            np.testing.assert_allclose(_lines(ax)[x.short].get_ydata(), worst)
    assert fig.axes[0].get_ylabel() == "max |e|, joints 1-3 (deg)"
    assert {ax.get_xlabel() for ax in fig.axes} == {"trial (0: computed torque)"}
    assert tuple(fig.get_size_inches()) == (3.0 * len(groups), 2.6)
    assert fig.axes[0].get_legend() is not None
    assert all(ax.get_legend() is None for ax in fig.axes[1:])
    assert {line.get_marker() for ax in fig.axes for line in ax.get_lines()} == {"o"}


def test_excitation_figure_draws_each_paths_excitation_and_errors(
    drawn: list[Any], tmp_path: Path
) -> None:
    from puma_pin.cli.study import specs

    paths = extensions.excitation(_study(*specs([EXCITATION], False)[:2], trials=1))
    assert len(paths) == 2
    figures.excitation_figure(paths, tmp_path / "x.png")
    (fig,) = drawn
    left, right = fig.axes
    assert left.get_yscale() == "log" and right.get_yscale() == "linear"
    for x in paths:
        v = x.result.scenario.variant
        np.testing.assert_allclose(_lines(right)[v].get_ydata(), x.errors_pct)
        point = _lines(left)[v]
        assert list(point.get_xdata()) == [x.result.scenario.path_duration]
        assert list(point.get_ydata()) == [x.smallest]
    assert left.get_title() == "path excitation" and right.get_title() == "estimates"
    assert right.get_ylabel() == "largest |error| of Im1-Im3 (%)"
    assert left.get_ylabel() == "smallest eigenvalue of int W'W dt (rad$^2$/s$^3$)"
    assert left.get_xlabel() == "path duration (s)" and right.get_xlabel() == "trial (0: initial)"
    assert tuple(fig.get_size_inches()) == (9.0, 2.8)
    assert {line.get_marker() for line in right.get_lines()} == {"o"}
    assert {line.get_markersize() for line in right.get_lines()} == {3}
    assert left.get_legend() is not None and right.get_legend() is not None


def test_comparison_figure_shares_a_log_axis_in_ms_and_names_the_diverged(
    drawn: list[Any], tmp_path: Path
) -> None:
    from dataclasses import replace

    import matplotlib

    from puma_pin.study.run import Divergence

    r = run_study([("controllers", "no-load")], trials=1).results[0]
    gone = (Divergence("mrac", 1, 0.2, 2, "x"), Divergence("str", 1, 0.3, 1, "y"))
    figures.comparison_figure(replace(r, diverged=gone), tmp_path / "c.png", floor=1e-2)
    (fig,) = drawn
    assert tuple(fig.get_size_inches()) == pytest.approx((3.6 * 3, 3.2))
    names = list(dict.fromkeys(run.controller for run in r.runs))
    assert len(names) > 5
    cmap = matplotlib.colormaps["tab10"]
    for ax in fig.axes:
        assert ax.get_ylim()[0] == pytest.approx(1e-2) and ax.get_xlabel() == "time (ms)"
        for k, name in enumerate(names):
            last = [run for run in r.runs if run.controller == name][-1]
            (line,) = [x for x in ax.get_lines() if x.get_label().startswith(f"{name} (trial")]
            np.testing.assert_allclose(line.get_xdata(), 1e3 * last.result.t)
            assert line.get_color() == cmap(k % 10)
            assert line.get_linestyle() == ("-" if k < 5 else "--")
    assert fig.axes[0].get_shared_y_axes().joined(fig.axes[0], fig.axes[2])
    assert fig.axes[0].get_ylabel() == "|position error| (deg, log)"
    assert fig.axes[-1].get_legend() is not None and fig.axes[0].get_legend() is None
    assert fig.get_suptitle() == (
        f"every controller of chapter 5, {r.scenario.variant}: last trial; "
        "diverged: mrac (trial 1), str (trial 1)"
    )
    figures.comparison_figure(r, tmp_path / "d.png")
    if not r.diverged:
        title = f"every controller of chapter 5, {r.scenario.variant}: last trial"
        assert drawn[1].get_suptitle() == title


def test_load_estimation_figure_style(drawn: list[Any], tmp_path: Path) -> None:
    study = _study(("full-load", "thesis"), (LOAD_ESTIMATION, "full-load"), trials=1)
    figures.load_estimation_figure(extensions.load_estimation(study), tmp_path / "l.png", 0.5)
    (fig,) = drawn
    (ax,) = fig.axes
    assert tuple(fig.get_size_inches()) == (4.5, 2.8)
    goal = next(x for x in ax.get_lines() if x.get_label() == "0.5 deg goal")
    assert (goal.get_linestyle(), goal.get_linewidth(), goal.get_color()) == (":", 0.8, "k")
    curves = [x for x in ax.get_lines() if x is not goal]
    assert {x.get_marker() for x in curves} == {"o"} and {x.get_markersize() for x in curves} == {3}
    assert fig.get_suptitle() == "load estimation through the Pinocchio regressor"
    assert ax.get_xlabel() == "trial (0: computed torque)"


# --- The study's figures drawn on a process pool: the same files as drawn serially, progress -----
# reported, and a failed figure leaving the output folder as it was.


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


# --- What the study's figures promise in their captions and files: a figure saved into folders ---
# that do not exist yet creates them; the estimates figure draws the truth solid and the bounds
# dotted, as its title says, one row per scenario even for one; the error figure's time axis is
# in milliseconds, as labelled.


@pytest.fixture(scope="module")
def no_load() -> ScenarioResult:
    (r,) = run_study([(NO_LOAD, THESIS)], trials=1).scenarios
    return r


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
