"""What a user reads: short defaults in ``help()``, public names in ``dir()``, CSV numbers
without binary noise, no references to files a user does not have, verdicts in part that say
which part failed."""

from __future__ import annotations

import csv
import io
import pydoc
import re
from dataclasses import replace
from pathlib import Path

import pytest

import puma_pin
from puma_pin import AKB86, AKB86_PHYSICAL, ArmParameters, Link, jacobian, straight_line, tool_pose
from puma_pin.report import study as report
from puma_pin.report import tables
from puma_pin.study.findings import AGREES, NO_LOAD_CHECK, PART, QUINTIC_CHECK
from puma_pin.study.run import StudyResult, run_study

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("function", [tool_pose, jacobian, straight_line])
def test_help_shows_the_default_parameter_set_by_name(function: object) -> None:
    signature = pydoc.render_doc(function, renderer=pydoc.plaintext).splitlines()[2]
    assert "params: 'ArmParameters' = AKB86," in signature
    assert "Link(" not in signature and len(signature) < 200


def test_named_sets_repr_by_name_others_field_by_field() -> None:
    assert (repr(AKB86), repr(AKB86_PHYSICAL)) == ("AKB86", "AKB86_PHYSICAL")
    copy = replace(AKB86)
    assert copy == AKB86 and copy is not AKB86 and repr(copy) == "AKB86"  # equal: the same set
    loaded = AKB86.with_payload(1.0)
    text = repr(loaded)
    assert text.startswith(f"ArmParameters(name={loaded.name!r}, links=(Link(")
    assert eval(text, {"ArmParameters": ArmParameters, "Link": Link}) == loaded  # faithful
    assert replace(AKB86, gravity=9.8) != AKB86 and repr(replace(AKB86, gravity=9.8)) != "AKB86"


def test_dir_lists_public_names_only() -> None:
    names = set(dir(puma_pin))
    packages = {p.parent.name for p in Path(puma_pin.__file__).parent.glob("*/__init__.py")}
    assert names == set(puma_pin.__all__) | packages
    assert not names & {"Any", "TYPE_CHECKING", "importlib", "metadata", "annotations"}
    assert not [n for n in names if n.startswith("_") and n != "__version__"]
    for name in names:
        getattr(puma_pin, name)  # each one is there


@pytest.fixture(scope="module")
def tiny() -> StudyResult:
    return run_study([("no-load", "thesis")], trials=1)


def test_csv_numbers_are_the_rounded_values_in_shortest_form(tiny: StudyResult) -> None:
    text = tables.estimates_csv(tiny) + tables.table_csv(tiny)
    assert "1.311," in text or "1.311\n" in text  # Im1's upper bound, 1.15 x 1.14
    assert "1.3109999999999997" not in text
    numbers = [
        v for row in csv.reader(io.StringIO(text)) for v in row if re.fullmatch(r"-?\d.*\.\d.*", v)
    ]
    assert numbers
    for v in numbers:
        digits = v.lstrip("-").split("e")[0].replace(".", "").strip("0")
        assert len(digits) <= tables.CSV_DIGITS, v
        assert repr(float(f"{float(v):.{tables.CSV_DIGITS}g}")) == v  # shortest, round trip


def test_no_reference_to_the_spec_a_user_does_not_have(tiny: StudyResult, tmp_path: Path) -> None:
    report.write_study(tiny, tmp_path, with_figures=False)
    sources = sorted((ROOT / "src" / "puma_pin").rglob("*.py"))  # docstrings: help() shows them
    for path in [ROOT / "README.md", *sorted(tmp_path.glob("*.md")), *sources]:
        assert "SPEC" not in path.read_text(encoding="utf-8"), path.name


def test_a_verdict_in_part_names_the_part_that_failed() -> None:
    f = QUINTIC_CHECK(StudyResult(()))  # the quintic's extremes are at (3 -+ sqrt 3) / 6 T
    assert f.verdict == PART and "0.2113 T and 0.7887 T" in f.measured
    assert f.reason.endswith("Not met: the extremes within 0.02 T of T/4 and 3T/4.")
    assert "equal magnitudes" not in f.reason  # the part that holds is not named


def test_a_verdict_that_agrees_names_nothing_as_failed() -> None:
    two = run_study([("no-load", "thesis")], trials=2)
    f = NO_LOAD_CHECK(two)
    assert (f.verdict == AGREES) == ("Not met" not in f.reason)
    assert (f.verdict == PART) == ("Not met" in f.reason)


def test_controller_figures_show_joints_1_to_3_as_magnitudes_on_a_log_axis(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import numpy as np

    from puma_pin.report import figures

    drawn: list[object] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: drawn.append(fig) or path)
    r = run_study([("controllers", "no-load")], trials=1).results[0]
    figures.comparison_figure(r, tmp_path / "c.png")
    (fig,) = drawn
    axes = fig.axes  # type: ignore[attr-defined]
    assert [ax.get_title() for ax in axes] == ["joint 1", "joint 2", "joint 3"]  # the ranking's
    for j, ax in enumerate(axes):
        assert ax.get_yscale() == "log"
        lines = {line.get_label(): line.get_ydata() for line in ax.get_lines()}
        for run in r.runs:
            y = lines[f"{run.controller} (trial {run.trial})"]
            e = np.abs(np.degrees(run.result.e[:, j]))
            np.testing.assert_array_equal(y, np.maximum(e, 1e-3))  # |e|: no sign flips to jump
    import matplotlib.pyplot as plt

    plt.close(fig)  # type: ignore[arg-type]


def _timings(text: str) -> tuple[str, str]:
    """(the Timings section of the performance page, the rest of that page)."""
    start = text.index("### Timings")
    end = text.find("\n## ", start)
    end = len(text) if end < 0 else end
    return text[start:end], text[:start] + text[end:]


def test_readme_wall_clock_times_are_in_one_table_with_machine_load_and_install() -> None:
    guide = ROOT / "docs" / "guide"
    timings, rest = _timings((guide / "performance.md").read_text(encoding="utf-8"))
    pages = [ROOT / "README.md", *sorted(p for p in guide.glob("*.md") if p.stem != "performance")]
    rest += "".join(p.read_text(encoding="utf-8") for p in pages)
    # outside the table: no wall-clock time (seconds there are simulated time: "0.5 s" paths)
    assert not re.findall(
        r"about \d+ ?s\b|\d ?(?:µs|us)\b|about a minute|\d+ minutes?|\d+ s to", rest
    )
    # the quick start, bench, robustness, CI, identify, the docs build point to the table
    assert rest.count("(performance.md#timings)") + rest.count("(#timings)") >= 4
    rows = [line.split("|")[1:-1] for line in timings.splitlines() if line.startswith("| `")]
    assert {r[0].split("`")[1] for r in rows} >= {
        "puma-pin study",
        "puma-pin robustness --samples 10000",
        "puma-pin bench",
    }
    for _, install, seconds, load in rows:
        assert install.strip() and re.fullmatch(r" \d+ s ", seconds) and re.search(r"\d", load)
    assert "2 cores" in timings and "load average" in timings and "PUMA_PIN_COMPILED=0" in timings
    for command in ("puma-pin study", "puma-pin robustness --samples 10000"):
        installs = {r[1].strip() for r in rows if r[0].split("`")[1] == command}
        assert len(installs) == 2 and "without numba" in installs  # with and without numba
    for page in (ROOT / "README.md", guide / "getting_started.md"):
        text = page.read_text(encoding="utf-8")
        quick = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
        assert "pip install -e '.[fast]'" in quick and "compiled" in quick  # the extra's effect
