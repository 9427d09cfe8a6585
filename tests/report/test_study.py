"""The numbers of every output, cell by cell, against an independent computation.

A reduced study (no-load, full-load and the controller comparison's no-load case, 2 trials) is
run and written once; every number of ``table.csv``, ``estimates.csv``, ``results.json``,
``table.md``, ``SUMMARY.md`` and ``RANKING.md`` is then recomputed here with plain NumPy from
the runs' time series (``e = q_d - q``), never with the library's metrics, and from the arm's
parameters (truth, start, bounds). The robustness table is recomputed from the sweep's per-arm
errors. A printed number must be the recomputed one rounded as printed; a value computed with
another reduction, a cell showing another quantity or a column moved fails.

A scenario's plant and controller model keep every setting when several are set: a payload
with friction, and a model load beside them.
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants
from puma_pin.cli.main import main
from puma_pin.dynamics.pinocchio_backend import PinocchioDynamics
from puma_pin.report import study as report
from puma_pin.report.robustness import format_robustness
from puma_pin.study.robustness import RobustnessResult, RobustnessSettings, run_robustness
from puma_pin.study.run import ComparisonResult, Run, ScenarioResult, StudyResult, build, run_study
from puma_pin.study.scenarios import COMPARED, scenario
from puma_pin.trajectory.paths import thesis_path

SPECS = [("no-load", "thesis"), ("full-load", "thesis"), ("controllers", "no-load")]
TRIALS = 2
IM_TRUE = AKB86.motor_inertias[:3]  # the thesis's Im1..Im3: the adapted parameters' truth
REVIEWED = ("mrac", "str", "lpac", "lpac-pd")
ADAPTIVE = ("adaptive", "slotine-li", *REVIEWED)


# -- independent numbers --------------------------------------------------------------------
def _e_deg(run: Run) -> np.ndarray:
    """(N+1, 6) the run's error q_d - q, deg, from its time series."""
    return np.asarray(run.result.q_d - run.result.q) * (180.0 / math.pi)


def _max(run: Run) -> np.ndarray:
    return np.abs(_e_deg(run)).max(axis=0)


def _final(run: Run) -> np.ndarray:
    return _e_deg(run)[-1]


def _rms(run: Run) -> np.ndarray:
    e = _e_deg(run)
    return np.sqrt((e * e).sum(axis=0) / e.shape[0])


def _arm_max(run: Run) -> float:
    """The largest max |e| over joints 1-3, deg."""
    return float(_max(run)[:3].max())


def _last(r: ComparisonResult | ScenarioResult, controller: str) -> Run:
    """The controller's run with the highest trial number."""
    return max((x for x in r.runs if x.controller == controller), key=lambda x: x.trial)


def _shown(cell: str, value: float, decimals: int) -> None:
    """``cell`` is ``value`` printed with ``decimals`` decimals (half a unit of the last)."""
    assert abs(float(cell) - value) <= 0.5 * 10.0**-decimals + 1e-12, (cell, value)


def _shown_sig(cell: str, value: float, digits: int) -> None:
    """``cell`` is ``value`` printed with ``digits`` significant digits."""
    assert abs(float(cell) - value) <= 5.0 * 10.0**-digits * abs(value) + 1e-15, (cell, value)


def _csv_equal(cell: str, value: float) -> None:
    """A CSV number: ``value`` to 12 significant digits."""
    assert float(cell) == pytest.approx(value, rel=1e-11, abs=1e-13), (cell, value)


def _md_tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """Every Markdown table of ``text``: (header cells, body rows of cells)."""
    out: list[tuple[list[str], list[list[str]]]] = []
    block: list[list[str]] = []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            block.append(cells)
            continue
        if block:
            out.append((block[0], block[2:]))  # block[1]: the alignment row
            block = []
    return out


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


# -- the reduced study, run and written once -------------------------------------------------
@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[StudyResult, Path]:
    study = run_study(SPECS, trials=TRIALS)
    out = tmp_path_factory.mktemp("values")
    report.write_study(study, out, with_figures=False)
    return study, out


def _scenarios(study: StudyResult) -> list[ScenarioResult]:
    assert [r.key for r in study.scenarios] == SPECS[:2]
    return list(study.scenarios)


def _case(study: StudyResult) -> ComparisonResult:
    (case,) = study.comparisons
    assert case.key == SPECS[2]
    return case


def test_table_csv_cells_are_the_runs_errors(written: tuple[StudyResult, Path]) -> None:
    study, out = written
    rows = _rows(out / "table.csv")
    want = [
        (r.scenario.name, r.scenario.variant, run.controller, str(run.trial), str(j + 1))
        for r in study.results
        for run in r.runs
        for j in range(6)
    ]
    keys = [(x["scenario"], x["variant"], x["controller"], x["trial"], x["joint"]) for x in rows]
    assert keys == want  # every run and joint once, in the study's order
    runs = {(r.key, run.controller, run.trial): run for r in study.results for run in r.runs}
    for x in rows:
        run = runs[(x["scenario"], x["variant"]), x["controller"], int(x["trial"])]
        j = int(x["joint"]) - 1
        _csv_equal(x["max_abs_e_deg"], _max(run)[j])
        _csv_equal(x["final_e_deg"], _final(run)[j])
        _csv_equal(x["rms_e_deg"], _rms(run)[j])


def _truth_start_bounds() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Im1..Im3: the truth, the thesis's start (+10 %) and bounds (-10 %, +15 %)."""
    return IM_TRUE, 1.1 * IM_TRUE, 0.9 * IM_TRUE, 1.15 * IM_TRUE


def _estimates(r: ScenarioResult) -> np.ndarray:
    """(trials + 1, 3): the start, then each adaptive trial's last recorded estimates."""
    _, start, _, _ = _truth_start_bounds()
    adaptive = sorted((x for x in r.runs if x.controller == "adaptive"), key=lambda x: x.trial)
    assert [x.trial for x in adaptive] == list(range(1, TRIALS + 1))
    names = ("Im1", "Im2", "Im3")
    picked = [
        [x.result.record[-1, x.result.record_names.index(p)] for p in names] for x in adaptive
    ]
    return np.array([start, *picked])


def test_estimates_csv_cells_are_the_recorded_estimates(written: tuple[StudyResult, Path]) -> None:
    study, out = written
    rows = _rows(out / "estimates.csv")
    _, _, lower, upper = _truth_start_bounds()
    want = []
    for r in _scenarios(study):
        est = _estimates(r)
        for trial in range(TRIALS + 1):
            for k, p in enumerate(("Im1", "Im2", "Im3")):
                want.append((r.scenario.name, r.scenario.variant, str(trial), p, est[trial, k]))
    assert len(rows) == len(want)  # the comparison case records no shared estimates
    for x, (name, variant, trial, p, value) in zip(rows, want, strict=True):
        key = (name, variant, trial, p)
        assert (x["scenario"], x["variant"], x["trial"], x["parameter"]) == key
        k = int(p[-1]) - 1
        _csv_equal(x["value"], value)
        _csv_equal(x["lower"], lower[k])
        _csv_equal(x["upper"], upper[k])


def test_results_json_holds_the_runs_settings_and_estimates(
    written: tuple[StudyResult, Path],
) -> None:
    study, out = written
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert data["units"] == {"errors": "deg", "estimates": "SI (kg m^2, kg, kg m)"}
    entries = data["scenarios"]
    assert [(e["scenario"], e["variant"]) for e in entries] == SPECS
    truth, start, lower, upper = _truth_start_bounds()
    for entry, r in zip(entries, study.results, strict=True):
        s = scenario(entry["scenario"], entry["variant"], trials=TRIALS)
        assert entry["settings"] == json.loads(json.dumps(s.settings()))
        if isinstance(r, ComparisonResult):
            adapted = ("parameters", "truth", "initial", "lower", "upper")
            assert all(entry[k] == [] for k in adapted)  # each controller records its own
            assert entry["diverged"] == []
        else:
            assert entry["parameters"] == ["Im1", "Im2", "Im3"]
            for key, want in (("truth", truth), ("initial", start), ("lower", lower),
                              ("upper", upper)):  # fmt: skip
                np.testing.assert_allclose(entry[key], want, rtol=1e-14, err_msg=key)
        assert [(x["controller"], x["trial"]) for x in entry["runs"]] == [
            (run.controller, run.trial) for run in r.runs
        ]
        for x, run in zip(entry["runs"], r.runs, strict=True):
            np.testing.assert_allclose(x["max_abs_e_deg"], _max(run), rtol=1e-13)
            np.testing.assert_allclose(x["final_e_deg"], _final(run), rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(x["rms_e_deg"], _rms(run), rtol=1e-12)
            if run.trial == 0:
                assert x["estimates"] is None
            else:
                assert x["estimates"] == run.result.record[-1].tolist()


def _triples(text: str) -> np.ndarray:
    """Every ``(a, b, c)`` of numbers in ``text``."""
    found = re.findall(r"\((-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\)", text)
    return np.array(found, dtype=float)


def test_results_json_findings_state_the_runs_numbers(written: tuple[StudyResult, Path]) -> None:
    study, out = written
    found = {
        f["key"]: f for f in json.loads((out / "results.json").read_text())["findings"]["thesis"]
    }
    no_load, full = _scenarios(study)
    # finding 2: max |e| j1-3 per trial (trial 0: computed torque), and Im1^ on its lower bound
    measured = found["2 no load"]["measured"]
    per_trial = np.array([_max(run)[:3] for run in sorted(no_load.runs, key=lambda x: x.trial)])
    shown = _triples(measured.split(" deg")[0])
    assert shown.shape == per_trial.shape
    for cell, value in zip(shown.ravel(), per_trial.ravel(), strict=True):
        _shown(str(cell), value, 2)
    im1 = _estimates(no_load)[-1, 0]
    if "Im1^ on its lower bound" in measured:
        assert im1 == pytest.approx(0.9 * IM_TRUE[0], rel=1e-6)
        hit = re.search(r"Im1\^ on its lower bound \(([\d.]+)\)", measured)
        assert hit is not None
        _shown(hit[1], im1, 3)
    else:
        assert im1 != pytest.approx(0.9 * IM_TRUE[0], rel=1e-6)
    # finding 11: full load per trial, then the growth of D11, D22, D33 at q = 0.6 rad (Pinocchio)
    measured = found["11 joint 1 under load"]["measured"]
    shown = _triples(measured)
    per_trial = np.array([_max(run)[:3] for run in sorted(full.runs, key=lambda x: x.trial)])
    assert shown.shape == (len(per_trial) + 1, 3)
    for cell, value in zip(shown[:-1].ravel(), per_trial.ravel(), strict=True):
        _shown(str(cell), value, 2)
    q = np.full(6, 0.6)
    d0 = np.diag(PinocchioDynamics(AKB86).mass_matrix(q))[:3]
    d1 = np.diag(PinocchioDynamics(AKB86.with_payload(2.3)).mass_matrix(q))[:3]
    for cell, value in zip(shown[-1], 100.0 * (d1 / d0 - 1.0), strict=True):
        _shown(str(cell), value, 1)
    # finding 7: the quintic's acceleration extremes, (3 -+ sqrt 3) / 6 T, +-10 sqrt(3) / 3 / T^2
    measured = found["7 quintic extremes"]["measured"]
    peak = 10.0 * math.sqrt(3.0) / 3.0 * 1.0 / 0.5**2
    t = np.linspace(0.0, 0.5, 50001)
    qdd = thesis_path(0.5).evaluate(t)[2][:, 0]
    assert np.max(qdd) == pytest.approx(peak, rel=1e-6)  # the path is the one the claim reads
    peaks = re.search(r"([\d.]+) and (-[\d.]+) rad/s\^2", measured)
    assert peaks is not None
    a, b = peaks.groups()
    _shown(a, peak, 3)
    _shown(b, -peak, 3)


def test_table_md_cells_are_the_runs_errors_and_estimates(
    written: tuple[StudyResult, Path],
) -> None:
    study, out = written
    text = (out / "table.md").read_text(encoding="utf-8")
    sections = re.split(r"^## ", text, flags=re.M)[1:]
    assert [s.splitlines()[0] for s in sections] == [f"{n} / {v}" for n, v in SPECS]
    truth, _, lower, upper = _truth_start_bounds()
    for section, r in zip(sections, study.results, strict=True):
        tables = _md_tables(section)
        (head, rows), *rest = tables
        assert head[:2] == ["controller", "trial"] and len(head) == 8
        assert [(x[0], int(x[1])) for x in rows] == [(run.controller, run.trial) for run in r.runs]
        for x, run in zip(rows, r.runs, strict=True):
            for j, cell in enumerate(x[2:]):
                mx, fi, rm = cell.split(" / ")
                _shown(mx, _max(run)[j], 3)
                _shown(fi, _final(run)[j], 3)
                assert fi[0] in "+-"  # signed
                _shown(rm, _rms(run)[j], 3)
        if isinstance(r, ComparisonResult):
            assert rest == []
            continue
        ((est_head, est_rows),) = rest
        assert est_head == ["trial", "Im1", "Im2", "Im3"]
        est = _estimates(r)
        assert [x[0] for x in est_rows] == [*map(str, range(TRIALS + 1)), "truth", "bounds"]
        for x, values in zip(est_rows, [*est, truth], strict=False):
            for cell, v in zip(x[1:], values, strict=True):
                _shown_sig(cell, v, 5)
        for k, cell in enumerate(est_rows[-1][1:]):
            lo, hi = cell.strip("[]").split(", ")
            _shown_sig(lo, lower[k], 4)
            _shown_sig(hi, upper[k], 4)


def test_summary_md_cells_are_the_runs_errors_and_estimates(
    written: tuple[StudyResult, Path],
) -> None:
    study, out = written
    (head, rows), (vhead, verdicts) = _md_tables((out / "SUMMARY.md").read_text(encoding="utf-8"))
    assert head[0] == "scenario" and "computed torque" in head[1] and "last trial" in head[2]
    assert [x[0] for x in rows] == [n for n, _ in SPECS[:2]]
    for x, r in zip(rows, _scenarios(study), strict=True):
        ct, last = _last(r, "computed-torque"), _last(r, "adaptive")
        assert ct.trial == 0 and last.trial == TRIALS
        for cell, v in zip(x[1].split(", "), _max(ct)[:3], strict=True):
            _shown(cell, v, 2)
        trial, errors = x[2].split(": ")
        assert int(trial) == last.trial
        for cell, v in zip(errors.split(", "), _max(last)[:3], strict=True):
            _shown(cell, v, 2)
        a, b = x[3].split(" / ")
        _shown(a, _final(ct)[2], 2)
        _shown(b, _final(last)[2], 2)
        assert a[0] in "+-" and b[0] in "+-"
        for cell, v in zip(x[4].split(", "), _estimates(r)[-1], strict=True):
            _shown(cell, v, 3)
    found = json.loads((out / "results.json").read_text())["findings"]["thesis"]
    assert vhead == ["finding", "verdict"]
    assert verdicts == [[f["key"], f["verdict"]] for f in found]


def _verdict(parts: list[bool]) -> str:
    return "agrees" if all(parts) else ("agrees in part" if any(parts) else "disagrees")


def test_ranking_md_orders_the_last_trials_and_judges_them(
    written: tuple[StudyResult, Path],
) -> None:
    study, out = written
    case = _case(study)
    assert not case.diverged
    (head, rows), (chead, claims) = _md_tables((out / "RANKING.md").read_text(encoding="utf-8"))
    assert head == ["case", "controllers, best first: last trial's max |e| j1-3 [deg]"]
    assert [x[0] for x in rows] == ["no-load", "mean rank"]
    errors = {name: _arm_max(_last(case, name)) for name in COMPARED}
    order = sorted(COMPARED, key=lambda n: errors[n])
    shown = [item.rsplit(" ", 1) for item in rows[0][1].split(", ")]
    assert [name for name, _ in shown] == order
    for name, cell in shown:
        _shown(cell, errors[name], 2)
    ranks = [item.rsplit(" ", 1) for item in rows[1][1].split(", ")]
    assert ranks == [[name, f"{k + 1:.2f}"] for k, name in enumerate(order)]  # one case
    # chapter 5's claims that rest on no timing, judged again from the runs
    ct = _arm_max(_last(case, "computed-torque"))
    craig = [_arm_max(x) for x in case.runs if x.controller == "adaptive"]
    slotine = _arm_max(_last(case, "slotine-li"))

    def first_last(name: str) -> tuple[float, float]:
        runs = sorted((x for x in case.runs if x.controller == name), key=lambda x: x.trial)
        return _arm_max(runs[0]), _arm_max(runs[-1])

    degrade = [b > 1.25 * a for a, b in map(first_last, REVIEWED)]
    craig_degrades = first_last("adaptive")[1] > 1.25 * first_last("adaptive")[0]
    want = {
        "C1 Craig globally stable": _verdict([max(craig) <= 2.0 * ct]),
        "C2 proofs only for linear models": (
            "disagrees" if not any(degrade) else _verdict([True, not craig_degrades])
        ),
        "C3 Slotine & Li like Craig": _verdict([1 / 1.5 <= slotine / craig[-1] <= 1.5]),
        "C5 real-time rates": _verdict(
            [_arm_max(_last(case, name)) <= 2.0 * ct for name in ADAPTIVE]
        ),
    }
    assert chead == ["chapter 5 claim", "verdict"]
    assert {key: v for key, v in claims} == want


# -- the robustness table --------------------------------------------------------------------
ROBUST = RobustnessSettings(
    samples=10, spread=0.2, seed=5, trials=2, chunk=10, controllers=("computed-torque", "adaptive")
)


STATS = ("max |e| median", "max |e| p95", "max |e| worst", "final e p5", "final e median",
         "final e p95")  # fmt: skip


def _check_robustness_table(text: str, result: RobustnessResult) -> None:
    """Every number of ``format_robustness``'s text, from the arms' errors with NumPy."""
    ok = np.ones(result.settings.samples, dtype=bool)
    for run in result.runs:
        ok &= run.status == 0
    stopped = ", ".join(f"{run.name} {int((run.status != 0).sum())}" for run in result.runs)
    assert f"; {int(ok.sum())} of {result.settings.samples} arms ran to the end" in text
    assert f"(stopped: {stopped})." in text
    (phead, p95rows), (dhead, detail) = _md_tables(text)
    names = [run.name for run in result.runs]
    assert phead == ["joint", *names]
    assert dhead[:2] == ["controller", "joint"] and len(dhead) == 8
    assert dhead[2:] == [f"{a} [deg]" for a in STATS]  # the columns in the order checked below
    assert [x[0] for x in p95rows] == [str(j) for j in range(1, 7)]
    want = []
    for run in result.runs:
        for j in range(6):
            m = np.asarray(run.max_e)[ok, j] * (180.0 / math.pi)
            f = np.asarray(run.final_e)[ok, j] * (180.0 / math.pi)
            want.append(
                (run.name, j + 1, np.median(m), np.quantile(m, 0.95), m.max(),
                 np.quantile(f, 0.05), np.median(f), np.quantile(f, 0.95))
            )  # fmt: skip
    for x in p95rows:
        for name, cell in zip(names, x[1:], strict=True):
            row = next(w for w in want if w[0] == name and w[1] == int(x[0]))
            _shown(cell, row[3], 4)
    assert [(x[0], int(x[1])) for x in detail] == [(w[0], w[1]) for w in want]
    for x, w in zip(detail, want, strict=True):
        for cell, v in zip(x[2:], w[2:], strict=True):
            _shown(cell, v, 4)
        assert all(c[0] in "+-" for c in x[5:])  # final e: signed
    adaptive = result["adaptive"]
    medians = np.median(np.asarray(adaptive.record)[ok], axis=0)
    shown = re.search(r"adaptive Im1 (\S+), Im2 (\S+), Im3 (\S+)$", text.rstrip())
    assert shown is not None
    for cell, v in zip(shown.groups(), medians, strict=True):
        _shown(cell, v, 4)


def test_robustness_table_is_the_arms_percentiles() -> None:
    result = run_robustness(ROBUST)
    assert result.ok.all()
    _check_robustness_table(format_robustness(result), result)
    # an arm that stopped under one controller leaves every column: its errors are not read
    lost = 3
    runs = list(result.runs)
    a = runs[1]
    max_e, status = np.array(a.max_e), np.array(a.status)
    max_e[lost], status[lost] = 100.0, 1
    runs[1] = replace(a, max_e=max_e, status=status)
    broken = replace(result, runs=tuple(runs))
    text = format_robustness(broken)
    assert "9 of 10 arms" in text and "(stopped: computed-torque 0, adaptive 1)" in text
    _check_robustness_table(text, broken)


@pytest.mark.slow
def test_robustness_command_table_md_is_the_arms_percentiles(tmp_path: Path) -> None:
    argv = ["--samples", "10", "--spread", "0.2", "--seed", "5", "--trials", "2", "--chunk", "10"]
    code = main(["robustness", *argv, "--workers", "0", "--quiet", "--out", str(tmp_path)])
    assert code == 0
    _check_robustness_table(
        (tmp_path / "table.md").read_text(encoding="utf-8"), run_robustness(ROBUST)
    )


# -- a plant and a model with several settings at once --------------------------------------
def _check_plant(setup: Any, payload: float) -> None:
    """The plant carries the payload's constants and the thesis's friction together."""
    want = AKB86.with_payload(payload).with_thesis_friction()
    plant = setup.plant
    np.testing.assert_allclose(
        plant.parameters()[:33], ExplicitConstants.from_parameters(want).vector, rtol=1e-14
    )
    bare = ExplicitConstants.from_parameters(AKB86).vector
    assert not np.allclose(plant.parameters()[:33], bare)  # the payload is there
    np.testing.assert_allclose(plant.unchecked.viscous, want.viscous, rtol=1e-15)
    np.testing.assert_allclose(plant.unchecked.coulomb, want.coulomb, rtol=1e-15)
    np.testing.assert_allclose(want.viscous, 0.1 * AKB86.motor_inertias)  # nonzero: friction is on


@pytest.mark.parametrize("model_payload", [0.0, 1.0])
def test_a_payload_with_friction_keeps_both_in_plant_and_model(model_payload: float) -> None:
    s = scenario("half-load", "friction-load", model_payload=model_payload)
    assert (s.payload, s.friction, s.model_payload) == (1.15, True, model_payload)
    setup = build(s)
    _check_plant(setup, 1.15)
    # the controller's model: its own load, inertial constants +10 %, Im1..Im3 at their start,
    # no friction
    _, start, _, _ = _truth_start_bounds()
    loaded = ExplicitConstants.from_parameters(AKB86.with_payload(model_payload)).scaled(0.1)
    want = loaded.replace(**dict(zip(("Im1", "Im2", "Im3"), start.tolist(), strict=True)))
    for model in (setup.baseline.model, setup.adaptive.model):
        np.testing.assert_allclose(model.parameters()[:33], want.vector, rtol=1e-14)
        assert not model.unchecked.has_friction
    np.testing.assert_allclose(setup.truth, IM_TRUE, rtol=1e-15)


def test_a_payload_with_friction_keeps_the_load_estimation_truth() -> None:
    s = scenario("load-estimation", "full-load", friction=True)
    setup = build(s)
    _check_plant(setup, 2.3)
    link6 = AKB86.links[5]
    m6 = link6.mass + 2.3  # the load sits at link 6's centre of mass
    want = {"m6": m6, "MZ6": m6 * link6.com[2]}
    for p, v in want.items():
        assert setup.truth[setup.parameters.index(p)] == pytest.approx(v, rel=1e-12)
    np.testing.assert_allclose(setup.truth[:6], AKB86.motor_inertias, rtol=1e-15)
