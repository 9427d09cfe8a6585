"""The study as data: the sensitivity variants' findings say what their own numbers say, a
scenario added to the data shows in every output with no edit to ``report/``, the report names
no scenario, and the schemes come from a registry.

The study's consensus-arm variant: the consensus set as the true arm, the model from it.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from puma_pin import CONSENSUS, ExplicitConstants, ExplicitDynamics
from puma_pin.cli.study import specs
from puma_pin.report import study as report
from puma_pin.study import findings as f
from puma_pin.study import scenarios
from puma_pin.study.run import SCHEMES, StudyResult, build, run_study
from puma_pin.study.scenarios import CONSENSUS_ARM, INACCURATE_LOAD, SCENARIOS, Scenario, scenario

REPORT = Path(report.__file__).parent


@pytest.fixture(scope="module")
def variants() -> tuple[StudyResult, dict[str, list[f.Finding]]]:
    """The thesis scenarios and every sensitivity variant, 2 trials each."""
    todo = [
        k for k in specs(None, True) if k[1] in {"thesis", *(v.name for v in scenarios.VARIANTS)}
    ]
    todo = [k for k in todo if k[0] in {s.name for s in scenarios.THESIS_SCENARIOS}]
    study = run_study(todo, trials=2)
    return study, f.all_findings(study)


def test_each_variant_text_is_what_its_numbers_give(
    variants: tuple[StudyResult, dict[str, list[f.Finding]]],
) -> None:
    _, found = variants
    assert len(found) > 10  # the thesis and the sensitivity variants
    checks = {c.key: c for c in f.CHECKS}
    for variant, fs in found.items():
        for x in fs:
            if x.verdict == f.NOT_RUN:
                continue
            check = checks[x.key]
            numbers = dict(x.numbers)
            assert check.judge(numbers) == x, (variant, x.key)  # the words come from the numbers
            failed = [k for k, ok in check.parts(numbers, check.thresholds).items() if not ok]
            if x.verdict == f.PART:
                assert x.reason.endswith("Not met: " + "; ".join(failed) + ".")
            else:
                assert "Not met" not in x.reason
            said = [
                say.text
                for say in check.narrative
                if all(
                    not x.outcome[c[1:]] if c.startswith("!") else x.outcome[c] for c in say.when
                )
            ]
            for say in check.narrative:
                # a fragment whose conditions fail never shows, by its longest fixed words
                longest = max(re.split(r"\{[^}]*\}", say.text), key=len).strip()
                if say.text not in said and not any(longest in t for t in said):
                    assert longest not in x.reason, (variant, x.key, longest)


def test_inaccurate_load_words_follow_each_variant_numbers(
    variants: tuple[StudyResult, dict[str, list[f.Finding]]],
) -> None:
    _, found = variants
    seen = set()
    for variant, fs in found.items():
        x = next(y for y in fs if y.key == f.INACCURATE_LOAD_CHECK.key)
        n = x.numbers
        falls, half = n["final3_last"] < n["final3_ct"], n["final3_last"] < 0.5 * n["final3_ct"]
        assert ("maximum error falls" in x.reason) == (n["max3_last"] < n["max3_ct"]), variant
        assert ("past the rule's half" in x.reason) == half, variant
        assert ("short of the rule's half" in x.reason) == (falls and not half), variant
        assert ("does not fall" in x.reason) == (not falls), variant
        seen.add((falls, half))
    assert len(seen) >= 2  # the variants do reach different outcomes


def test_no_load_blames_only_the_estimates_on_a_bound(
    variants: tuple[StudyResult, dict[str, list[f.Finding]]],
) -> None:
    study, found = variants
    for variant, fs in found.items():
        x = next(y for y in fs if y.key == f.NO_LOAD_CHECK.key)
        r = study.get("no-load", variant) or study.get("no-load")
        assert r is not None
        est, lower = r.estimates()[-1], r.lower
        im1_lower = "Im1" in r.parameters and np.isclose(est[0], lower[0], rtol=1e-9)
        assert ("Im1^ goes as far down" in x.reason) == bool(im1_lower), variant


def test_a_scenario_added_to_the_data_shows_everywhere(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    new = Scenario("heavy-load", "plant + 3 kg on link 6, model without load", payload=3.0)
    monkeypatch.setattr(scenarios, "THESIS_SCENARIOS", (*scenarios.THESIS_SCENARIOS, new))
    monkeypatch.setitem(SCENARIOS, (new.name, new.variant), new)
    study = run_study([(new.name, "thesis"), (INACCURATE_LOAD, "thesis")], trials=1)
    report.write_study(study, tmp_path, with_figures=True)
    with (tmp_path / "table.csv").open(encoding="utf-8", newline="") as fh:
        rows = [row for row in csv.DictReader(fh) if row["scenario"] == new.name]
    assert len(rows) == 2 * 6  # computed torque and one adaptive trial, six joints
    r = study.get(new.name)
    assert r is not None
    assert float(rows[0]["max_abs_e_deg"]) == pytest.approx(r.baseline.max_abs_deg[0], rel=1e-11)
    with (tmp_path / "estimates.csv").open(encoding="utf-8", newline="") as fh:
        assert sum(row["scenario"] == new.name for row in csv.DictReader(fh)) == 2 * 3
    assert f"## {new.name} / thesis" in (tmp_path / "table.md").read_text(encoding="utf-8")
    text = (tmp_path / "REPORT.md").read_text(encoding="utf-8")
    est_table = text.split("## Estimates after the last trial")[1].split("\n## ")[0]
    assert f"| {new.name} | " in est_table
    assert f"| {new.name} | " in (tmp_path / "SUMMARY.md").read_text(encoding="utf-8")
    assert (tmp_path / "figures" / f"error_{new.name}.png").is_file()
    names = [p.name for p in (tmp_path / "figures").iterdir()]
    assert "estimates_loads.png" in names  # it carries a load: among the loads' estimates


def test_report_names_no_scenario() -> None:
    names = (
        {n for n, _ in SCENARIOS} | {v for _, v in SCENARIOS} | {v.name for v in scenarios.VARIANTS}
    )
    names -= {"thesis"}  # also an ordinary word of the report's prose ("the thesis's")
    for path in sorted(REPORT.glob("*.py")):
        literals = set(re.findall(r"\"([^\"\n]*)\"", path.read_text(encoding="utf-8")))
        assert not literals & names, (path.name, literals & names)


def test_every_scheme_has_a_builder() -> None:
    assert tuple(SCHEMES) == scenarios.SCHEME_NAMES
    with pytest.raises(ValueError, match=r"Scenario\.scheme"):
        scenarios.scenario("no-load").with_(scheme="nope")


def test_csv_headers_are_the_contract_literally(tmp_path: Path) -> None:
    report.write_study(run_study([("no-load", "thesis")], trials=1), tmp_path, with_figures=False)
    table = (tmp_path / "table.csv").read_text(encoding="utf-8").splitlines()[0]
    estimates = (tmp_path / "estimates.csv").read_text(encoding="utf-8").splitlines()[0]
    assert table == "scenario,variant,controller,trial,joint,max_abs_e_deg,final_e_deg,rms_e_deg"
    assert estimates == "scenario,variant,trial,parameter,value,lower,upper"


# --- The study's consensus-arm variant: the consensus set as the true arm, the model from it.


def test_the_plant_is_the_consensus_arm_with_its_friction_and_the_model_is_derived_from_it() -> (
    None
):
    s = scenario("full-load", CONSENSUS_ARM)
    assert s.arm == "consensus" and s.payload == 2.3
    setup = build(s)
    truth = ExplicitDynamics.from_parameters(CONSENSUS.with_payload(2.3), compiled=False)
    rng = np.random.default_rng(4)
    q, qd, qdd = rng.uniform(-1, 1, (3, 6))
    np.testing.assert_array_equal(
        setup.plant.inverse_dynamics(q, qd, qdd), truth.inverse_dynamics(q, qd, qdd)
    )
    up, down = setup.plant.friction(np.full(6, 0.5)), setup.plant.friction(np.full(6, -0.5))
    assert up[0] != -down[0]  # joint 1's Coulomb levels differ by direction (asymmetric)
    model = ExplicitConstants.from_parameters(CONSENSUS).scaled(0.1)
    k = setup.baseline.model.constants
    for name in ("I1", "I2", "g1"):  # the model: the consensus arm's constants +10 % (no load)
        assert k[name] == pytest.approx(model[name], rel=1e-15)
    np.testing.assert_allclose(setup.truth, truth.parameters()[[22, 23, 24]], rtol=1e-15)


def test_a_set_with_its_own_friction_refuses_the_thesis_friction_and_quoted_constants() -> None:
    base = scenario("no-load")
    with pytest.raises(ValueError, match=r"Scenario\.arm 'consensus' carries its own friction"):
        base.with_(arm="consensus", friction=True)
    with pytest.raises(ValueError, match=r"Scenario\.arm 'consensus'"):
        base.with_(arm="consensus", constants="quoted")
    with pytest.raises(ValueError, match=r"Scenario\.arm must be one of"):
        base.with_(arm="toolbox")
