"""``puma-pin identify``: on AKB86 (simulated or recorded data, bad data refused before the work)
and, with ``--urdf PATH``, on any URDF's arm, the UR5 of example-robot-data here."""

from __future__ import annotations

import csv
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from experiments import Experiment
from puma_pin import PinocchioDynamics, cli
from puma_pin.cli import animate, identify
from puma_pin.cli.arguments import UsageError
from puma_pin.cli.identify import FILES, MODEL_BIAS
from puma_pin.dynamics.pinocchio_backend import example_robot_urdf
from puma_pin.identify import base_parameters, optimise_excitation, simulate_measurements

UR5 = str(example_robot_urdf())


@pytest.mark.slow
def test_simulated_ur5_is_identified_against_its_truth(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    out = tmp_path / "ur5"
    argv = ["--urdf", UR5, "--simulate", "--period", "4", "--iterations", "3", "--out", str(out)]
    status, text, err = cli_run("identify", *argv)
    assert status == 0, err
    arm = PinocchioDynamics.from_urdf(UR5)
    count = base_parameters(arm).count
    assert f"{count} base parameters" in text
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)
    report = (out / "IDENTIFICATION.md").read_text(encoding="utf-8")
    assert f"--urdf {UR5}" in report and "AKB86" not in report
    rows = list(csv.reader((out / "parameters.csv").open(encoding="utf-8")))
    head = rows[0]
    label = f"URDF +{100 * MODEL_BIAS:g} %"
    assert len(rows) == count + 1 and "truth" in head and label in head
    truth = np.array([float(r[head.index("truth")]) for r in rows[1:]])
    model = np.array([float(r[head.index(label)]) for r in rows[1:]])
    np.testing.assert_allclose(truth, base_parameters(arm).of(arm.parameters()), rtol=1e-9)
    np.testing.assert_allclose(model, (1 + MODEL_BIAS) * truth, rtol=1e-9, atol=1e-12)
    # the well-identified estimates lie near the truth (the UR5 as written has no friction)
    est = np.array([float(r[head.index("estimate")]) for r in rows[1:]])
    std = np.array([float(r[head.index("std")]) for r in rows[1:]])
    well = np.array([r[head.index("well identified")] == "True" for r in rows[1:]])
    assert well.sum() >= 10
    assert np.all(np.abs(est - truth)[well] <= 4 * std[well])


@pytest.mark.slow
def test_a_ur5_record_is_identified_with_the_urdf_as_the_model(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    plant = PinocchioDynamics.from_urdf(UR5, armature=[0.2] * 6, viscous=[1.0] * 6)
    bp = base_parameters(plant)
    path = optimise_excitation(plant, bp, period=4.0, harmonics=3, samples=30, maxiter=3)
    measured, _ = simulate_measurements(plant, plant, path)
    measured.save(tmp_path / "ur5.npz")
    argv = [str(tmp_path / "ur5.npz"), "--urdf", UR5, "--quiet", "--out", str(tmp_path / "o")]
    status, _, err = cli_run("identify", *argv)
    assert status == 0, err
    report = (tmp_path / "o" / "IDENTIFICATION.md").read_text(encoding="utf-8")
    assert "URDF" in report and "truth" not in report and "AKB86" not in report


@pytest.mark.parametrize("kind", ["missing", "folder", "not xml", "not a robot"])
def test_bad_urdf_refused_by_name_in_one_line_before_the_work(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], kind: str
) -> None:
    bad = tmp_path / "arm.urdf"
    if kind == "folder":
        bad.mkdir()
    elif kind == "not xml":
        bad.write_text("<robot", encoding="utf-8")
    elif kind == "not a robot":
        bad.write_text("<robot name='x'><link name='a'/><joint/></robot>", encoding="utf-8")
    status = cli.main(["identify", "--urdf", str(bad), "--simulate", "--out", str(tmp_path / "o")])
    err = capfd.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and "--urdf" in err and str(bad) in err, err
    assert not (tmp_path / "o").exists()


def test_a_record_of_other_joints_refused_naming_data(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    short = tmp_path / "short.csv"
    short.write_text("t,q1,tau1\n0,0,0\n0.001,0,0\n0.002,0,0\n", encoding="utf-8")
    status, _, err = cli_run("identify", str(short), "--urdf", UR5, "--out", str(tmp_path / "o"))
    assert status == 2 and "DATA" in err and UR5 in err and "has 6" in err


# --- The command on AKB86: simulated or recorded data, and bad data refused before the work.


@pytest.mark.slow
def test_command_simulates_identifies_and_writes_every_file(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    out = tmp_path / "id"
    argv = ["--simulate", "--period", "4", "--iterations", "4", "--out", str(out)]
    status, text, err = cli_run("identify", *argv)
    assert status == 0, err
    assert "52 base parameters" in text and "validation RMS / noise" in text
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)
    report = (out / "IDENTIFICATION.md").read_text(encoding="utf-8")
    for heading in ("## Base parameters", "## Estimates", "## Validation", "truth", "AKB86"):
        assert heading in report
    rows = list(csv.reader((out / "parameters.csv").open(encoding="utf-8")))
    assert rows[0][:6] == [
        "name",
        "combination",
        "estimate",
        "std",
        "relative %",
        "well identified",
    ]
    assert len(rows) == 53 and "truth" in rows[0]
    base = list(csv.reader((out / "base_parameters.csv").open(encoding="utf-8")))
    assert base[1][0] == "ZZ1R" and base[1][2].startswith("ZZ1 + ")


@pytest.mark.slow
def test_command_identifies_a_record_file(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]], puma: Experiment
) -> None:
    puma.measured.save(tmp_path / "record.npz")
    status, _, err = cli_run(
        "identify", str(tmp_path / "record.npz"), "--quiet", "--out", str(tmp_path / "o")
    )
    assert status == 0, err
    report = (tmp_path / "o" / "IDENTIFICATION.md").read_text(encoding="utf-8")
    assert "truth" not in report and "AKB86" in report
    assert not (tmp_path / "o" / "path.png").exists()


def test_command_refuses_bad_data_by_name_before_the_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,tau1\n0,0,0\n0.001,x,0\n", encoding="utf-8")
    status, _, err = cli_run("identify", str(bad), "--out", str(tmp_path / "o"))
    assert status == 2 and "DATA" in err and "column q1, row 2" in err
    status, _, err = cli_run("identify", str(bad), "--simulate", "--out", str(tmp_path / "o"))
    assert status == 2 and "not both" in err
    status, _, err = cli_run("identify", "--out", str(tmp_path / "o"))
    assert status == 2 and "DATA" in err
    blocker = tmp_path / "file"
    blocker.write_text("", encoding="utf-8")
    status, _, err = cli_run("identify", "--simulate", "--out", str(blocker))
    assert status == 2 and "--out" in err and "not a folder" in err
    short = tmp_path / "short.csv"
    short.write_text("t,q1,tau1\n0,0,0\n0.001,0,0\n0.002,0,0\n", encoding="utf-8")
    status, _, err = cli_run("identify", str(short), "--out", str(tmp_path / "o"))
    assert status == 2 and "6" in err
    with pytest.raises(SystemExit):
        cli.main(["identify", "-record.csv", "--out", str(tmp_path / "o")])
    assert "DATA is a file name" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# --- Two small formatters of the command line: ``animate``'s refusal of a zip that is not a saved
# result (a usage error naming it, exit 2), and ``identify``'s table value (a float to ten
# significant digits, anything else as it prints).


def test_a_zip_that_is_no_result_is_a_usage_error(tmp_path: Path) -> None:
    path = tmp_path / "other.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("x.txt", "not an array")
    with pytest.raises(UsageError) as err:
        animate._load(path)
    assert str(err.value).startswith(f"RESULT: {path} is not a saved result (")
    assert str(err.value).endswith(f"); expected {animate.SAVED}")


def test_identify_values() -> None:
    assert identify._value(0.1 + 0.2) == "0.3"
    assert identify._value(3) == "3" and identify._value("Im1") == "Im1"
