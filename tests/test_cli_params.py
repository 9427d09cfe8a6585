"""``--params akb86|consensus`` on describe, validate, urdf and mjcf."""

from __future__ import annotations

import pytest

from puma_pin import AKB86, CONSENSUS, cli
from puma_pin.model.mjcf import mjcf_string
from puma_pin.model.urdf import urdf_string


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """``puma-pin argv`` in-process: (exit status, stdout, stderr)."""
    try:
        status = cli.main(list(argv))
    except SystemExit as exc:
        status = int(exc.code or 0)
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("command", ["describe", "validate", "urdf", "mjcf"])
def test_every_arm_command_takes_the_set_by_name(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    _, text, _ = run(capsys, command, "--help")
    assert "--params {akb86,consensus}" in text


def test_urdf_and_mjcf_of_each_set(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "urdf", "--params", "consensus")[1] == urdf_string(CONSENSUS)
    assert run(capsys, "urdf")[1] == run(capsys, "urdf", "--params", "akb86")[1]
    assert run(capsys, "urdf")[1] == urdf_string(AKB86)
    assert run(capsys, "mjcf", "--params", "consensus")[1] == mjcf_string(CONSENSUS.physical())
    assert run(capsys, "urdf", "--params", "consensus", "--payload", "1")[1] == urdf_string(
        CONSENSUS.with_payload(1.0)
    )


def test_describe_and_validate_name_the_set(capsys: pytest.CaptureFixture[str]) -> None:
    status, text, _ = run(capsys, "describe", "--params", "consensus")
    assert status == 0 and CONSENSUS.name in text and "Coulomb (-, +)" in text
    status, text, _ = run(capsys, "validate", "--params", "consensus", "--samples", "3", "--quiet")
    assert status == 0 and CONSENSUS.name in text and "PASSED" in text
    assert AKB86.name in run(capsys, "describe")[1]


@pytest.mark.parametrize("command", ["describe", "validate", "urdf", "mjcf"])
def test_thesis_friction_on_a_set_with_its_own_is_a_usage_error(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    status, _, err = run(capsys, command, "--params", "consensus", "--friction")
    assert status == 2
    assert "--friction: --params consensus has its own friction" in err
    assert len(err.splitlines()) == 1


def test_unknown_set_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = run(capsys, "describe", "--params", "akb")
    assert status == 2 and "invalid choice: 'akb'" in err and "consensus" in err
