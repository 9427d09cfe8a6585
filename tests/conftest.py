"""Settings and fixtures every test folder shares (the strategies are in ``strategies.py``)."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import pytest
from hypothesis import HealthCheck, settings

if TYPE_CHECKING:
    from experiments import Experiment

# The default is derandomised: the README's command, and CI, see the same examples on every
# run, so a verdict never depends on the draw (a red CI is reproducible and a green one is not
# luck). "explore" and "thorough" draw new examples each run, to look for what the fixed ones miss.
_COMMON = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("default", max_examples=40, derandomize=True, **_COMMON)
settings.register_profile("ci", max_examples=40, derandomize=True, **_COMMON)
settings.register_profile("explore", max_examples=40, **_COMMON)
settings.register_profile("thorough", max_examples=500, **_COMMON)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "default")
)


@pytest.fixture
def cli_run(capsys: pytest.CaptureFixture[str]) -> Callable[..., tuple[int, str, str]]:
    """``puma-pin argv`` in-process, as a function of the arguments: it returns (exit status,
    stdout, stderr); argparse's own exits (errors, ``--help``, ``--version``) give their status."""
    from puma_pin import cli

    def run(*argv: str) -> tuple[int, str, str]:
        try:
            status = cli.main(list(argv))
        except SystemExit as exc:
            status = int(exc.code or 0)
        out, err = capsys.readouterr()
        return status, out, err

    return run


@pytest.fixture(scope="session")
def puma() -> Experiment:
    """The identification experiment on AKB86 (``experiments.puma_experiment``), built once for
    the tests of the library's identification and of its command."""
    from experiments import puma_experiment

    return puma_experiment()
