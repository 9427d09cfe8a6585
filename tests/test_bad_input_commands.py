"""Every option of every ``puma-pin`` command given hostile values.

The commands and their options are read from the parser itself (``build_parser``), so a new
option is walked without being listed here. Each run ends in one of three ways, never in a
traceback:

* a usage error: status 2, one line on stderr that names the option;
* a correct run (status 0, or 1 for a validation that disagrees) whose tables hold no ``nan`` or
  ``inf``;
* for the long commands, the run is reached (the runner is replaced by one that stops there) and
  every number parsed from the command line is finite.

Runs are in-process (``puma_pin.cli.main``), each in a fresh empty working folder, so that an
accepted relative ``--out`` is written there.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import re
import tempfile
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from puma_pin import AKB86, ComputedTorque, ExplicitDynamics, Gains, Quintic, simulate
from puma_pin.cli import bench, main
from puma_pin.cli.main import DESCRIPTION, build_parser
from puma_pin.dynamics import validate as validate_module
from puma_pin.identify import pipeline as identify_module
from puma_pin.report import animation as animation_module
from puma_pin.study import robustness as robustness_module
from puma_pin.study import run as run_module

HOSTILE = (
    "abc",
    "true",
    "yes",
    "1+2j",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "2147483647",
    "99999999999999999999",
    "-1",
    "-5",
    "",
    "a\nb",
)
"""Text, bool-ish words, complex, NaN, +-inf, a huge real, the largest C ``int`` and a whole
number beyond any machine integer (``--jobs 2147483647`` once overflowed the process pool's
semaphore), negative sizes, empty, a line break."""

NOT_A_NUMBER = re.compile(r"(?<![\w.])[-+]?(nan|inf|infinity)(?![\w])", re.IGNORECASE)


class Reached(Exception):
    """Raised by a replaced runner: the command got past its checks to the work."""


def _reached(*args: object, **kwargs: object) -> None:
    raise Reached


RUNNERS = (  # the work of the long commands, replaced by _reached
    (run_module, "run_study"),
    (robustness_module, "run_robustness"),
    (validate_module, "validate"),
    (animation_module, "animate"),
    (bench, "explicit_rows"),
    (identify_module, "identify"),
)


def commands() -> dict[str, argparse.ArgumentParser]:
    """``puma-pin``'s sub-commands by name, from the parser."""
    (sub,) = (a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    """The options and positional arguments of a command (not --help)."""
    return [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]


def name(action: argparse.Action) -> str:
    """How a usage error names the argument."""
    return action.option_strings[-1] if action.option_strings else str(action.metavar)


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real saved result, so that animate's other options are reached."""
    dyn = ExplicitDynamics.from_parameters(AKB86)
    path = Quintic.between([0.0] * 6, [0.1] * 6, 0.05)
    result = simulate(dyn, ComputedTorque(dyn, Gains.thesis()), path)
    return result.save(tmp_path_factory.mktemp("saved") / "run.npz")


def base(command: str, saved: Path) -> list[tuple[str | None, list[str]]]:
    """A fast, valid command line as (option or None for a positional, values)."""
    return {
        "validate": [("--samples", ["1"]), ("--quiet", [])],
        "study": [("--jobs", ["1"]), ("--quiet", []), ("--out", ["study"])],
        "animate": [(None, [str(saved)]), ("--out", ["page.html"])],
        "robustness": [("--workers", ["0"]), ("--quiet", []), ("--out", ["sweep"])],
        "identify": [("--simulate", []), ("--quiet", []), ("--out", ["id"])],
    }.get(command, [])


def argv_with(command: str, action: argparse.Action, value: str, saved: Path) -> list[str]:
    """``command``'s base line with ``action`` given ``value`` (in place of its base value)."""
    argv = [command]
    for opt, values in base(command, saved):
        if opt not in action.option_strings and (opt or action.option_strings):
            argv += ([opt] if opt else []) + values
    if not action.option_strings:  # a positional: the value in place of the base's
        return [*argv, value]
    key = action.option_strings[-1]
    if action.nargs == 0:  # a flag: --flag=value is refused, not silently ignored
        return [*argv, f"{key}={value}"]
    n = action.nargs if isinstance(action.nargs, int) else 1
    return [*argv, key, *[value] * n]


@dataclass
class Outcome:
    status: int | None  # None: the run was reached
    out: str
    err: str


@contextlib.contextmanager
def isolated() -> Iterator[None]:
    """A fresh empty working folder and the long commands' runners replaced."""
    with tempfile.TemporaryDirectory() as folder, pytest.MonkeyPatch.context() as mp:
        mp.chdir(folder)
        for module, attr in RUNNERS:
            mp.setattr(module, attr, _reached)
        yield


def attempt(argv: list[str]) -> Outcome:
    """Run ``puma-pin argv`` in-process; a Python exception other than Reached fails the test."""
    out, err = io.StringIO(), io.StringIO()
    status: int | None
    with isolated(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = int(exc.code or 0) if not isinstance(exc.code, str) else 2
        except Reached:
            status = None
        except Exception:  # a traceback a user would see
            pytest.fail(f"puma-pin {' '.join(argv)!r} raised:\n{traceback.format_exc()}")
    return Outcome(status, out.getvalue(), err.getvalue())


def numbers(value: object) -> Iterator[float]:
    if isinstance(value, float):
        yield value
    elif isinstance(value, list | tuple):
        for v in value:
            yield from numbers(v)


def check(argv: list[str], action: argparse.Action, value: str) -> None:
    """Run one case and check how it ended (see the module's docstring)."""
    result = attempt(argv)
    where = f"puma-pin {' '.join(map(repr, argv))}"
    assert "Traceback" not in result.err, (where, result.err)
    if result.status == 2:
        lines = result.err.splitlines()
        assert len(lines) == 1 and ": error: " in lines[0], (where, result.err)
        assert name(action) in lines[0], (where, lines[0])
        return
    assert result.status in (None, 0, 1), (where, result.status, result.err)
    parsed = build_parser().parse_args(argv)
    assert all(math.isfinite(x) for v in vars(parsed).values() for x in numbers(v)), (
        where,
        parsed,
    )
    shown = result.out.replace(value, "") if value else result.out  # a name the user chose
    assert not NOT_A_NUMBER.search(shown), (where, NOT_A_NUMBER.search(shown))


def _cases() -> list[tuple[str, str, str]]:
    return [
        (command, name(action), value)
        for command, parser in commands().items()
        for action in options(parser)
        for value in HOSTILE
    ]


CASES = _cases()


def _action(command: str, option: str) -> argparse.Action:
    return next(a for a in options(commands()[command]) if name(a) == option)


@pytest.mark.parametrize(("command", "option", "value"), CASES)
def test_a_hostile_value_ends_cleanly(command: str, option: str, value: str, saved: Path) -> None:
    action = _action(command, option)
    check(argv_with(command, action, value, saved), action, value)


# animate's RESULTs and identify's DATA take a word: their hostile values are walked above
@pytest.mark.parametrize("command", sorted(set(commands()) - {"animate", "identify"}))
@pytest.mark.parametrize("value", HOSTILE)
def test_a_stray_argument_is_a_usage_error_of_the_command(command: str, value: str) -> None:
    result = attempt([command, value] if value else [command, "--", value])
    assert result.status == 2 and "Traceback" not in result.err
    assert result.err.startswith(f"puma-pin {command}: error: unrecognized arguments")


def test_the_walk_covers_every_command_and_option() -> None:
    listed = set(re.findall(r"^  (\w+) ", DESCRIPTION.split("commands:")[1], re.MULTILINE))
    assert set(commands()) == listed  # every command in the help is walked
    walked = {(c, o) for c, o, _ in CASES}
    for command, parser in commands().items():
        usage = set(re.findall(r"(--[\w-]+)", parser.format_usage())) - {"--help"}
        assert usage == {o for c, o in walked if c == command and o.startswith("--")}, command
        assert usage or command == "constants", command  # only constants takes no option
    assert len(CASES) == len(walked) * len(HOSTILE)


def test_accepted_values_reach_the_run_with_what_was_given(saved: Path) -> None:
    # The walk's "reached" must mean something: a valid line gets to the replaced runner.
    for command in ("study", "robustness", "validate", "animate", "bench", "identify"):
        argv = [command] + [
            x for opt, v in base(command, saved) for x in ([opt] if opt else []) + v
        ]
        assert attempt(argv).status is None, command
    assert attempt(["describe", "--payload", "100"]).status == 0  # the bound itself is accepted


# --- the same with Hypothesis: values drawn, not listed -----------------------------------------

_TEXT = st.text(
    st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=12
).filter(lambda s: not s.startswith("/") and ".." not in s)  # never a path outside the folder
VALUES = st.one_of(
    st.sampled_from(HOSTILE),
    _TEXT,
    st.floats().map(repr),
    st.complex_numbers().map(str),
    st.integers(-(10**30), 10**30).map(str),
    st.booleans().map(str),
    st.floats(allow_nan=False).map(lambda x: f"{x:.3e}"),
)
ACTIONS = [(c, a) for c, p in commands().items() for a in options(p)]


@given(pick=st.sampled_from(ACTIONS), value=VALUES)
def test_drawn_values_end_cleanly(
    pick: tuple[str, argparse.Action], value: str, saved: Path
) -> None:
    command, action = pick
    check(argv_with(command, action, value, saved), action, value)
