"""The study: settings read back against SPEC section 8, a reduced run of every scenario writing
every file, the tables recomputed from the saved trajectories, determinism, interruption.

``run_study`` on an executor deals the scenarios out and puts the results back in the order
asked, the same numbers as serially; progress sees each result once; a reduced run keeps a
scenario's own smaller trial count. Threads stand in for processes (same dealing, no spawn).

The study's controller models: the link parameters of a biased model are the arm's with
masses, inertias and motor inertias times ``1 + bias`` and gravity divided by it, so that
their explicit constants are the arm's constants ``scaled(bias)``.
"""

from __future__ import annotations

import csv
import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants, SimulationResult, cli
from puma_pin.cli.study import specs
from puma_pin.control.base import Gains
from puma_pin.report import markdown, tables
from puma_pin.report import study as report
from puma_pin.report.tables import estimates_csv, table_csv
from puma_pin.study import run as run_module
from puma_pin.study.controllers import CASES, ranking
from puma_pin.study.findings import CHECKS, check_all
from puma_pin.study.run import (
    Result,
    StudyResult,
    _batch_key,
    _biased,
    _deal,
    build,
    compared_controllers,
    run_scenario,
    run_study,
)
from puma_pin.study.scenarios import (
    COMPARED,
    CONTROLLERS,
    CONVERGENCE,
    FULL_LOAD,
    LINK_INERTIAS,
    LOAD_ESTIMATION,
    NO_LOAD,
    SCENARIOS,
    THESIS,
    THESIS_SCENARIOS,
    VARIANTS,
    Scenario,
    scenario,
)

TRUE_IM = np.array([1.14, 4.71, 0.827])

# SPEC section 8: (plant payload kg, plant friction, model payload kg, inertia bias, Gamma, trials)
SPEC_8 = {
    "convergence": (0.0, False, 0.0, 0.0, (2.0, 2.0, 0.2), 10),
    "no-load": (0.0, False, 0.0, 0.1, (2.0, 2.0, 0.2), 5),
    "half-load": (1.15, False, 0.0, 0.1, (0.5, 0.5, 0.05), 5),
    "full-load": (2.3, False, 0.0, 0.1, (0.5, 0.5, 0.05), 5),
    "friction": (0.0, True, 0.0, 0.1, (2.0, 2.0, 0.2), 5),
    "inaccurate-load": (1.15, False, 1.0, 0.1, (2.0, 2.0, 0.2), 5),
}


@pytest.mark.parametrize("name", list(SPEC_8))
def test_thesis_settings_read_back(name: str) -> None:
    s = scenario(name)
    payload, friction, model_payload, bias, gamma, trials = SPEC_8[name]
    assert (s.payload, s.friction, s.model_payload, s.inertia_bias, s.gamma, s.trials) == (
        payload, friction, model_payload, bias, gamma, trials,
    )  # fmt: skip
    assert (s.psi, s.bounds, s.period, s.integrator, s.path_duration) == (
        8.0, (-0.10, 0.15), 0.005, "thesis", 0.5,
    )  # fmt: skip
    setup = build(s)
    np.testing.assert_allclose(setup.initial, [1.254, 5.181, 0.9097], atol=1e-12)
    np.testing.assert_allclose(setup.truth, TRUE_IM, atol=1e-15)
    np.testing.assert_allclose(setup.lower, 0.9 * TRUE_IM)
    np.testing.assert_allclose(setup.upper, 1.15 * TRUE_IM)
    assert setup.settings.dt == 0.001 and setup.adaptive.period == 0.005
    q_d = setup.path.evaluate(np.array([0.0, 0.5]))[0]
    np.testing.assert_allclose(q_d, [[0.1] * 6, [1.1] * 6], atol=1e-15)
    np.testing.assert_array_equal(setup.adaptive.gains.kp, 100.0)
    np.testing.assert_array_equal(setup.adaptive.gains.kv, 20.0)
    # the plant: AKB86 + payload (+ friction 0.1 Im, viscous = Coulomb) by the explicit model
    plant_c = ExplicitConstants.from_parameters(AKB86.with_payload(payload))
    np.testing.assert_allclose(setup.plant.parameters()[:33], plant_c.vector)
    im = AKB86.motor_inertias
    np.testing.assert_allclose(setup.plant.unchecked.viscous, 0.1 * im if friction else 0.0)
    np.testing.assert_allclose(setup.plant.unchecked.coulomb, 0.1 * im if friction else 0.0)
    # the controller's model: the model load's constants, inertial ones +bias, Im1-3 initial
    model_c = ExplicitConstants.from_parameters(AKB86.with_payload(model_payload)).scaled(bias)
    want = model_c.replace(Im1=1.254, Im2=5.181, Im3=1.1 * 0.827).vector
    np.testing.assert_allclose(setup.baseline.model.parameters()[:33], want, rtol=1e-14)
    assert not setup.baseline.model.unchecked.has_friction  # no friction in the controller


def test_scenario_errors_are_named() -> None:
    with pytest.raises(ValueError, match="no scenario 'nope'"):
        scenario("nope")
    with pytest.raises(ValueError, match="variant 'load-bias-exact'"):
        scenario("no-load", "load-bias-exact")  # that variant only changes the inaccurate load
    for field, value, match in (
        ("scheme", "magic", "Scenario.scheme"),
        ("trials", 0, "Scenario.trials"),
        ("bounds", (0.1, 0.2), "Scenario.bounds"),
        ("payload", -1.0, "Scenario.payload"),
        ("period", 0.0, "Scenario.period"),
    ):
        with pytest.raises(ValueError, match=match):
            scenario("no-load").with_(**{field: value})


def test_variants_change_only_what_they_say() -> None:
    base = scenario("inaccurate-load")
    for v in VARIANTS:
        for name in v.scenarios:
            s = scenario(name, v.name)
            changed = {k for k, val in s.settings().items() if val != scenario(name).settings()[k]}
            assert changed <= {"variant", *v.changes}, (v.name, name, changed)
    assert scenario("inaccurate-load", "load-gamma").gamma == (0.5, 0.5, 0.05) != base.gamma


@pytest.fixture(scope="module")
def reduced(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    """Every scenario and variant, at most 2 trials, written with figures and saved runs."""
    study = run_study(specs(None, True), trials=2)
    assert {r.key for r in study.results} == set(specs(None, True))
    out = tmp_path_factory.mktemp("study")
    (out / "notes.txt").write_text("mine", encoding="utf-8")
    return out, report.write_study(study, out, save_runs=True)


@pytest.mark.slow
def test_reduced_run_writes_every_file(reduced: tuple[Path, list[Path]]) -> None:
    out, written = reduced
    for name in ("REPORT.md", "table.md", "table.csv", "estimates.csv", "results.json"):
        assert (out / name).is_file() and (out / name) in written
    figures = {p.name for p in (out / "figures").iterdir()}
    assert {"path.png", "convergence.png", "error_full-load.png", "load_estimation.png"} <= figures
    assert {"no_acceleration.png", "excitation.png", "estimates_loads.png"} <= figures
    assert {f"controllers_{case}.png" for case in CASES} <= figures
    assert (out / "notes.txt").read_text(encoding="utf-8") == "mine"  # not the study's: kept
    assert not list(out.glob(".puma-pin-study-*"))  # no staging folder left
    text = (out / "REPORT.md").read_text(encoding="utf-8")
    headings = [line for line in text.splitlines() if line.startswith("### ")]
    assert len([h for h in headings if h[4].isdigit()]) == len(CHECKS)  # one per finding
    assert "## Sensitivity" in text and "## Beyond the thesis" in text
    assert "## The thesis's chapter 5, tested" in text
    assert all(f"### {case}" in text for case in CASES)
    assert (out / "RANKING.md").read_text(encoding="utf-8").startswith("| case |")


@pytest.mark.slow
def test_the_controllers_family_has_rows_for_every_controller_and_case(
    reduced: tuple[Path, list[Path]],
) -> None:
    out, _ = reduced
    rows = [r for r in _rows(out / "table.csv") if r["scenario"] == "controllers"]
    seen = {(r["variant"], r["controller"], r["trial"]) for r in rows}
    fixed = {"pd", "pid", "computed-torque"}  # learn nothing: one run, trial 0 (SPEC section 10)
    want = {
        (case, name, str(t))
        for case in CASES
        for name in COMPARED
        for t in ((0,) if name in fixed else (1, 2))
    }
    assert seen == want  # nothing diverged in the reduced run, so nothing is missing
    assert len(rows) == 6 * len(want)
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    family = [s for s in data["scenarios"] if s["scenario"] == "controllers"]
    assert [s["variant"] for s in family] == list(CASES)
    assert all(s["diverged"] == [] for s in family)
    assert "update_us" not in json.dumps(family)  # timings vary: never in results.json


class _Exploding:
    """A controller that pushes joint 2 ever harder: the simulator must stop it."""

    name, n, period, record_names = "pd", 6, 0.005, ()

    def update(self, t: float, sensed: object, ref: object) -> np.ndarray:
        return np.array([0.0, 1e6, 0.0, 0.0, 0.0, 0.0])

    def begin_trial(self) -> None: ...
    def reset(self) -> None: ...
    def snapshot(self) -> object:
        from puma_pin import ControllerState

        return ControllerState({})

    def restore(self, state: object) -> None: ...
    def record(self) -> np.ndarray:
        return np.empty(0)


@pytest.mark.slow
def test_a_diverging_controller_is_reported_not_dropped(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    original = run_module.compared_controllers

    def with_a_bad_pd(s: Scenario) -> dict[str, object]:
        out: dict[str, object] = dict(original(s))
        out["pd"] = _Exploding()
        return out

    monkeypatch.setattr(run_module, "compared_controllers", with_a_bad_pd)
    r = run_scenario("controllers", "no-load", trials=2)
    (div,) = r.diverged
    # the exploding PD learns nothing, so it runs once, as trial 0
    assert (div.controller, div.trial, div.joint) == ("pd", 0, 2) and 0.0 < div.t < 0.5
    assert not [run for run in r.runs if run.controller == "pd"]
    ranked = ranking(r)
    assert ranked[-1].controller == "pd" and ranked[-1].status.startswith("diverged in trial 0")
    report.write_study(StudyResult((r,)), tmp_path, with_figures=False)
    text = (tmp_path / "REPORT.md").read_text(encoding="utf-8")
    assert f"diverged in trial 0 at t = {div.t:.3f} s (joint 2)" in text
    data = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert data["scenarios"][0]["diverged"][0]["controller"] == "pd"


def _rounded(x: float) -> float:
    """What the CSV files hold: 12 significant digits."""
    return float(f"{x:.12g}")


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_table_equals_what_the_saved_trajectories_give(reduced: tuple[Path, list[Path]]) -> None:
    out, _ = reduced
    rows = _rows(out / "table.csv")
    assert list(rows[0]) == list(tables.TABLE_COLUMNS)
    runs: dict[str, SimulationResult] = {}
    for row in rows:
        variant = row["variant"].replace("/", "--")
        name = f"{row['scenario']}--{variant}--{row['controller']}-{row['trial']}.npz"
        if name not in runs:
            runs[name] = SimulationResult.load(out / "runs" / name)
        res, j = runs[name], int(row["joint"]) - 1
        e = np.degrees(res.q_d[:, j] - res.q[:, j])
        assert float(row["max_abs_e_deg"]) == _rounded(np.max(np.abs(e)))
        assert float(row["final_e_deg"]) == _rounded(e[-1])
        assert float(row["rms_e_deg"]) == pytest.approx(np.sqrt(np.mean(e * e)), rel=1e-11)
    est = _rows(out / "estimates.csv")
    assert list(est[0]) == list(tables.ESTIMATE_COLUMNS)
    for row in est:
        if row["trial"] == "0":
            continue
        controller = (
            "adaptive" if row["scenario"] not in ("load-estimation", "no-acceleration") else None
        )
        matches = [
            r for n, r in runs.items()
            if n.startswith(f"{row['scenario']}--{row['variant'].replace('/', '--')}--")
            and n.endswith(f"-{row['trial']}.npz") and "computed-torque" not in n
            and (controller is None or f"--{controller}-" in n)
        ]  # fmt: skip
        assert len(matches) == 1
        k = matches[0].record_names.index(row["parameter"])
        assert float(row["value"]) == _rounded(matches[0].record[-1, k])
        assert float(row["lower"]) <= float(row["value"]) <= float(row["upper"])


def test_results_json_is_deterministic(tmp_path: Path) -> None:
    todo = [
        ("no-load", "thesis"),
        ("full-load", "thesis"),
        ("no-acceleration", "no-load/slotine-li"),
    ]
    a = report.write_study(run_study(todo, trials=1), tmp_path / "a", with_figures=False)
    b = report.write_study(
        run_study(todo, ThreadPoolExecutor(2), trials=1), tmp_path / "b", with_figures=False
    )
    assert [p.name for p in a] == [p.name for p in b]
    for name in ("results.json", "table.csv", "estimates.csv", "REPORT.md", "table.md"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    data = json.loads((tmp_path / "a" / "results.json").read_text(encoding="utf-8"))
    assert [s["scenario"] for s in data["scenarios"]] == ["no-load", "full-load", "no-acceleration"]


def test_a_failure_while_writing_leaves_the_previous_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    study = run_study([("no-load", "thesis")], trials=1)
    report.write_study(study, tmp_path, with_figures=False)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}

    def broken(*args: object) -> str:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(markdown, "report_markdown", broken)
    with pytest.raises(OSError, match="No space left"):
        report.write_study(
            run_study([("full-load", "thesis")], trials=1), tmp_path, with_figures=False
        )
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert after == before
    assert not list(tmp_path.glob(".puma-pin-study-*"))


def test_findings_not_run_without_their_scenarios() -> None:
    study = run_study([("no-load", "thesis")], trials=2)
    verdicts = {f.key: f.verdict for f in check_all(study)}
    assert verdicts["1 convergence"] == "not run" and verdicts["3 loads"] == "not run"
    assert verdicts["2 no load"] in ("agrees", "agrees in part", "disagrees")
    assert verdicts["7 quintic extremes"] == "agrees in part"  # (3 -+ sqrt 3) / 6, not 1/4
    one = {f.key: f for f in check_all(run_study([("no-load", "thesis")], trials=1))}
    assert one["2 no load"].verdict == "not run"  # "trial after trial" needs two trials
    assert one["2 no load"].measured == "needs two adaptive trials"


def test_a_reduced_run_says_so(tmp_path: Path) -> None:
    study = run_study([("no-load", "thesis")], trials=1)
    report.write_study(study, tmp_path, with_figures=False, command="puma-pin study --trials 1")
    text = (tmp_path / "REPORT.md").read_text(encoding="utf-8")
    assert "`puma-pin study --trials 1`: 1 scenario runs; **reduced**" in text
    assert "No sensitivity variant was run" in text
    assert "Verdicts no variant changes" not in text
    assert "    puma-pin study --trials 1" in text  # the Reproduce section quotes the command


def test_run_scenario_accepts_a_scenario_and_overrides() -> None:
    s = Scenario("custom", "a test", payload=0.5, trials=3)
    r = run_scenario(s, trials=1)
    assert [(x.controller, x.trial) for x in r.runs] == [("computed-torque", 0), ("adaptive", 1)]
    assert r.scenario.payload == 0.5 and r.key == ("custom", "thesis")
    assert len(SCENARIOS) >= len(THESIS_SCENARIOS)


def test_cli_study(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "res"
    args = ["study", "--scenario", "no-load", "--trials", "1", "--no-sensitivity", "--jobs", "1"]
    assert cli.main([*args, "--out", str(out), "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "2 no load" in text and "REPORT.md" in text
    assert (out / "REPORT.md").is_file() and (out / "table.csv").is_file()
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    assert cli.main([*args, "--out", str(blocker), "--quiet"]) == 2
    assert "--out" in capsys.readouterr().err


def test_cli_study_animate_writes_a_page_per_scenario(tmp_path: Path) -> None:
    out = tmp_path / "res"
    argv = ["study", "--scenario", "half-load", "--trials", "1", "--no-sensitivity", "--jobs", "1"]
    assert cli.main([*argv, "--no-figures", "--animate", "--quiet", "--out", str(out)]) == 0
    pages = sorted(p.name for p in (out / "animations").iterdir())
    assert pages == ["half-load--thesis.html"]
    page = (out / "animations" / pages[0]).read_text(encoding="utf-8")
    assert "computed torque" in page and "adaptive, trial 1" in page
    assert "(animations/half-load--thesis.html)" in (out / "REPORT.md").read_text(encoding="utf-8")


def test_the_controllers_family_is_deterministic_but_for_its_timings(tmp_path: Path) -> None:
    todo = [("controllers", "no-load"), ("controllers", "full-load")]
    a = run_study(todo, trials=1)
    b = run_study(todo, ThreadPoolExecutor(2), trials=1)
    report.write_study(a, tmp_path / "a", with_figures=False)
    report.write_study(b, tmp_path / "b", with_figures=False)
    for name in ("results.json", "table.csv", "table.md", "RANKING.md"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    costs = dict(a.results[0].update_us)
    assert set(costs) == set(COMPARED) and all(np.isfinite(list(costs.values())))  # measured


def test_chapter5_claims_not_run_without_the_family() -> None:
    from puma_pin.study.controllers import chapter5_claims

    claims = chapter5_claims(run_study([("no-load", "thesis")], trials=1))
    assert [f.verdict for f in claims] == ["not run"] * 5
    assert markdown.controllers_markdown(StudyResult(())) == []


# --- ``run_study`` on an executor deals the scenarios out and puts the results back in the order
# asked, the same numbers as serially; progress sees each result once; a reduced run keeps a
# scenario's own smaller trial count. Threads stand in for processes (same dealing, no spawn).


SPECS = [(NO_LOAD, THESIS), (FULL_LOAD, THESIS), (CONVERGENCE, THESIS)]


@pytest.mark.parametrize("workers", [2, 3, 5])
def test_an_executor_gives_the_serial_results_in_order(workers: int) -> None:
    serial = run_study(SPECS, trials=1)
    seen: list[Result] = []
    with ThreadPoolExecutor(workers) as pool:
        dealt = run_study(SPECS, pool, seen.append, trials=1)
    assert [r.key for r in dealt.results] == SPECS
    assert table_csv(dealt) == table_csv(serial)
    assert estimates_csv(dealt) == estimates_csv(serial)
    assert sorted(r.key for r in seen) == sorted(SPECS)
    assert all(any(r is d for d in dealt.results) for r in seen)


def test_serial_progress_sees_each_result_in_order() -> None:
    seen: list[Result] = []
    study = run_study(SPECS[:2], progress=seen.append, trials=1)
    assert [r.key for r in seen] == SPECS[:2]
    assert all(a is b for a, b in zip(seen, study.results, strict=True))


def test_a_reduced_run_keeps_a_scenarios_smaller_trial_count() -> None:
    assert scenario(NO_LOAD).trials < scenario(CONVERGENCE).trials
    wanted = scenario(NO_LOAD).trials + 1
    study = run_study([(NO_LOAD, THESIS)], trials=wanted)
    assert len(study.results[0].adaptive) == scenario(NO_LOAD).trials
    assert len(run_study([(NO_LOAD, THESIS)], trials=2).results[0].adaptive) == 2


# --- The study's controller models: the link parameters of a biased model are the arm's with
# masses, inertias and motor inertias times ``1 + bias`` and gravity divided by it, so that their
# explicit constants are the arm's constants ``scaled(bias)``.


@pytest.mark.parametrize("bias", [0.1, -0.2])
def test_a_biased_model_scales_every_link_and_divides_gravity(bias: float) -> None:
    f = 1.0 + bias
    out = _biased(AKB86, bias)
    assert out.gravity == pytest.approx(AKB86.gravity / f)
    assert out.name == f"{AKB86.name} inertia x {f:g}"
    for a, b in zip(AKB86.links, out.links, strict=True):
        assert b.mass == pytest.approx(f * a.mass)
        np.testing.assert_allclose(b.inertia, f * np.asarray(a.inertia))
        assert b.motor_inertia == pytest.approx(f * a.motor_inertia)
        assert (b.com, b.alpha, b.a, b.d, b.viscous, b.coulomb) == (
            a.com, a.alpha, a.a, a.d, a.viscous, a.coulomb,
        )  # fmt: skip
    np.testing.assert_allclose(
        ExplicitConstants.from_parameters(out).vector,
        ExplicitConstants.from_parameters(AKB86).scaled(bias).vector,
        rtol=1e-12,
        atol=1e-15,
    )


# --- How run_study deals scenarios to an executor: one task per batch (runs sharing path, trial ---
# length, period, integrator, sensing and arm), the costliest first; the results are the serial
# run's exactly.


def _tasks(specs: list[tuple[str, str]]) -> list[tuple[str, str, dict[str, int]]]:
    return [(name, variant, {}) for name, variant in specs]


def test_each_batch_is_one_task_the_costliest_first() -> None:
    specs = [
        ("no-load", "rk4"),
        ("no-load", "thesis"),
        ("controllers", "no-load"),
        ("excitation", "T=2s"),
        ("full-load", "rk4"),
        ("full-load", "thesis"),
    ]
    dealt = _deal(_tasks(specs))
    assert sorted(i for t in dealt for i in t) == list(range(len(specs)))
    keys = [{_batch_key(scenario(*specs[i])) for i in t} for t in dealt]
    assert all(len(k) == 1 for k in keys)  # a task holds one batch
    assert len({next(iter(k)) for k in keys}) == len(dealt)  # a batch is in one task
    assert dealt[0] == [1, 2, 5]  # the thesis settings: two scenarios and nine controllers
    assert sorted(dealt[1:]) == [[0, 4], [3]]


def _numbers(r: Result) -> list[np.ndarray]:
    return [np.concatenate([run.result.q.ravel(), run.result.tau.ravel()]) for run in r.runs]


def test_dealt_tasks_give_the_serial_results_exactly_and_report_each_scenario() -> None:
    specs = [
        ("no-load", "thesis"),
        ("no-load", "rk4"),
        ("load-estimation", "half-load"),
        ("load-estimation", "full-load"),
    ]
    serial = run_study(specs, trials=1)
    seen: list[tuple[str, str]] = []
    with ThreadPoolExecutor(2) as pool:
        dealt = run_study(specs, pool, lambda r: seen.append(r.key), trials=1)
    assert [r.key for r in dealt.results] == specs
    assert sorted(seen) == sorted(specs)
    for a, b in zip(serial.results, dealt.results, strict=True):
        for x, y in zip(_numbers(a), _numbers(b), strict=True):
            np.testing.assert_array_equal(x, y)


# --- What the study builds, read off the objects before any run: the compared controllers' gains
# and update period by the rules ``compared_controllers`` states, the Slotine & Li and the
# load-estimation schemes' start, truth, name and period, and the variant a run keeps.


def test_compared_controllers_follow_the_stated_rules() -> None:
    s = scenario(CONTROLLERS, NO_LOAD)
    out = compared_controllers(s)
    assert tuple(out) == COMPARED
    thesis = Gains.thesis()
    model = build(s.with_(scheme="craig")).baseline.model
    d = np.diag(model.mass_matrix(np.full(6, 0.1)))
    w = np.sqrt(thesis.kp)
    pd, pid = out["pd"], out["pid"]
    np.testing.assert_allclose(pd.gains.kp, thesis.kp * d)
    np.testing.assert_allclose(pd.gains.kv, thesis.kv * d)
    np.testing.assert_allclose(pid.gains.kp, 3 * w**2 * d)
    np.testing.assert_allclose(pid.gains.kv, 3 * w * d)
    np.testing.assert_allclose(pid.gains.ki, w**3 * d)
    np.testing.assert_array_equal(pid.integral_limit, 20.0)
    assert {name: c.period for name, c in out.items()} == dict.fromkeys(COMPARED, s.period)
    assert s.period != 0.001  # the default of the controllers' modules is not the case's


def test_slotine_li_starts_off_the_truth_by_the_initial_bias() -> None:
    s = scenario(NO_LOAD, THESIS).with_(scheme="slotine-li")
    setup = build(s)
    assert setup.adaptive_name == "slotine-li"
    assert setup.truth is not None and setup.truth.shape == (3,)
    np.testing.assert_allclose(setup.initial, setup.truth * (1.0 + s.initial_bias))
    assert s.initial_bias != 0.0


def test_load_estimation_updates_at_the_scenarios_period() -> None:
    s = scenario(LOAD_ESTIMATION, FULL_LOAD)
    setup = build(s)
    assert setup.adaptive.period == s.period != 0.001


def test_a_run_keeps_its_variant() -> None:
    r = run_scenario(NO_LOAD, LINK_INERTIAS, trials=1)
    assert r.scenario.variant == LINK_INERTIAS
    assert r.parameters != run_scenario(NO_LOAD, THESIS, trials=1).parameters


def test_every_controller_updates_at_another_period_too() -> None:
    s = scenario(CONTROLLERS, NO_LOAD).with_(period=0.002)  # not the modules' default, 5 ms
    out = compared_controllers(s)
    assert {name: c.period for name, c in out.items()} == dict.fromkeys(COMPARED, 0.002)
    load = scenario(LOAD_ESTIMATION, FULL_LOAD).with_(period=0.002)
    assert build(load).adaptive.period == 0.002
