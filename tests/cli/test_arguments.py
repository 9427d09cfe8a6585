"""The command line's shared option checks (``puma_pin.cli.arguments``) at their boundaries:
the integer and real parsers on both sides of each bound, the one-line error of the innermost
sub-command, the help width, and the output paths refused before any work.

The value parsers of ``robustness --scheduler`` and ``animate --fps`` / ``--payload-com``
on both sides of each bound.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

import pytest

from puma_pin.cli.animate import MAX_OFFSET, _offset, _positive
from puma_pin.cli.arguments import (
    WIDTH,
    Parser,
    UsageError,
    count,
    nonnegative_real,
    writable_destination,
    writable_folder,
)
from puma_pin.cli.robustness import _address


def test_count_accepts_its_bound_and_refuses_below_it_by_value() -> None:
    parse = count(3)
    assert parse("3") == 3 and parse("4") == 4
    assert parse.__name__ == "integer >= 3"
    for text in ("2", "-3", "x", "3.0"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            parse(text)
        assert str(exc.value) == f"expected an integer >= 3, got {text!r}"


def test_nonnegative_real_accepts_zero_and_the_bound_and_refuses_beyond() -> None:
    parse = nonnegative_real("kg", 100.0)
    assert parse("0") == 0.0 and parse("100") == 100.0 and parse("2.5") == 2.5
    assert parse.__name__ == "number >= 0 and <= 100 (kg)"
    for text in ("100.5", "-0.1", "nan", "inf", "-inf", "abc"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            parse(text)
        assert str(exc.value) == f"expected a finite number >= 0 and <= 100 (kg), got {text!r}"
    unbounded = nonnegative_real("s")
    assert unbounded("1e300") == 1e300
    assert unbounded.__name__ == "number >= 0 (s)"
    with pytest.raises(argparse.ArgumentTypeError, match=r"^expected a finite number >= 0 \(s\)"):
        unbounded("-1")


def test_usage_error_is_one_line_with_characters_escaped() -> None:
    assert str(UsageError("--out", "cannot write a\nb\tc")) == "--out: cannot write a\\nb\\tc"
    assert str(UsageError("RESULT", "plain")) == "RESULT: plain"


def test_an_error_is_one_line_naming_the_program_and_its_help(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exc:
        Parser(prog="tool").error("bad value")
    assert exc.value.code == 2
    assert capsys.readouterr().err == "tool: error: bad value (see tool --help)\n"


def test_leftover_arguments_are_the_innermost_sub_commands_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    parser = Parser(prog="tool")
    outer = parser.add_subparsers(dest="command")
    first = outer.add_parser("first")
    outer.add_parser("other")
    first.add_subparsers(dest="inner").add_parser("second")
    assert parser.parse_args(["first", "second"]).inner == "second"
    for argv, prog in (
        (["first", "second", "--zzz", "y"], "tool first second"),
        (["other", "--zzz", "y"], "tool other"),
        (["--zzz", "y"], None),
    ):
        with pytest.raises(SystemExit) as exc:
            parser.parse_args(argv if prog else argv[:1])
        assert exc.value.code == 2
        err = capsys.readouterr().err
        left = "--zzz y" if prog else "--zzz"
        prog = prog or "tool"
        assert err == f"{prog}: error: unrecognized arguments: {left} (see {prog} --help)\n"


@pytest.mark.parametrize("columns", [60, 100, 240])
def test_help_fits_the_terminal_and_at_most_100_columns(
    columns: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    size = os.terminal_size((columns, 24))
    monkeypatch.setattr(shutil, "get_terminal_size", lambda fallback=(0, 0): size)
    description = "A description\n  laid out by hand, kept as written."
    parser = Parser(prog="tool", description=description)
    parser.add_argument("--option", help="a long help text " * 20)
    text = parser.format_help()
    assert description in text  # raw: not re-wrapped
    lines = [line for line in text.splitlines() if line.startswith(" ")]
    width = min(WIDTH, columns)
    assert max(len(line) for line in lines) <= width
    assert max(len(line) for line in lines) > width - 20  # the space is used
    option = next(line for line in lines if line.startswith("  --option OPTION"))
    assert option.index("a long") <= 32  # help starts by column 32 (max_help_position)


def test_writable_destination_resolves_a_folder_to_the_default_name(tmp_path: Path) -> None:
    assert writable_destination(tmp_path, "x.json") == tmp_path / "x.json"
    assert writable_destination(f"{tmp_path}/new/", "x.json") == tmp_path / "new" / "x.json"
    assert writable_destination(tmp_path / "f.txt", "x.json") == tmp_path / "f.txt"
    assert writable_destination(tmp_path / "a" / "b.txt", "x.json") == tmp_path / "a" / "b.txt"


def test_writable_destination_refusals_name_the_option(tmp_path: Path) -> None:
    for empty in ("", "  "):
        with pytest.raises(UsageError, match=r"^--dest: expected a file or folder name, got ''$"):
            writable_destination(empty, "x.json", "--dest")
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(UsageError) as exc:
        writable_destination(blocker / "x.txt", "x.json", "--dest")
    assert str(exc.value) == f"--dest: cannot write {blocker / 'x.txt'}: {blocker} is not a folder"
    (tmp_path / "d" / "x.json").mkdir(parents=True)  # a folder where the file goes
    with pytest.raises(UsageError, match=r"^--dest: "):
        writable_destination(tmp_path / "d", "x.json", "--dest")


def test_writable_folder_accepts_a_new_name_and_refuses_what_is_in_the_way(
    tmp_path: Path,
) -> None:
    assert writable_folder(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert writable_folder(tmp_path, files=["a.md"], folders=["figs"]) == tmp_path
    with pytest.raises(UsageError, match=r"^--to: expected a folder name, got ''$"):
        writable_folder(" ", "--to")
    dangling = tmp_path / "link"
    dangling.symlink_to(tmp_path / "missing")
    with pytest.raises(UsageError) as exc:
        writable_folder(dangling, "--to")
    assert str(exc.value) == f"--to: {dangling} is a dangling symbolic link; expected a folder"
    plain = tmp_path / "plain"
    plain.write_text("")
    with pytest.raises(UsageError) as exc:
        writable_folder(plain, "--to")
    assert str(exc.value) == f"--to: {plain} exists and is not a folder"
    with pytest.raises(UsageError) as exc:
        writable_folder(tmp_path, "--to", folders=["plain"])
    assert str(exc.value) == f"--to: cannot write into {plain}: it is not a folder"
    (tmp_path / "sub").mkdir()
    assert writable_folder(tmp_path, "--to", folders=["sub"]) == tmp_path
    with pytest.raises(UsageError, match=r"^--to: "):
        writable_folder(tmp_path, "--to", files=["sub"])  # a folder where a file goes
    with pytest.raises(UsageError, match=r"^--to: cannot write .*: .* is not a folder$"):
        writable_folder(plain / "inside", "--to")


# --- The value parsers of ``robustness --scheduler`` and ``animate --fps`` / ``--payload-com`` on
# both sides of each bound.


@pytest.mark.parametrize(
    "text", ["localhost:8786", " tcp://10.0.0.2:1 ", "[::1]:65535", "tls://host-2.lan:443"]
)
def test_a_scheduler_address_is_kept_as_given(text: str) -> None:
    assert _address(text) == text.strip()


@pytest.mark.parametrize(
    "text", ["localhost", "host:0", "host:65536", "a b:80", "tcp://:80", "host:123456", ""]
)
def test_a_bad_scheduler_address_is_refused_by_value(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError) as exc:
        _address(text)
    assert str(exc.value) == (
        f"expected a Dask scheduler address HOST:PORT or SCHEME://HOST:PORT, got {text!r}"
    )


def test_positive_refuses_zero_and_below() -> None:
    assert _positive("0.5") == 0.5 and _positive("1e-300") == 1e-300
    for text in ("0", "-1", "nan", "inf", "x"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            _positive(text)
        assert str(exc.value) == f"expected a finite number > 0, got {text!r}"


def test_offset_accepts_its_bounds_and_refuses_beyond() -> None:
    assert _offset(str(MAX_OFFSET)) == MAX_OFFSET and _offset(f"-{MAX_OFFSET}") == -MAX_OFFSET
    assert _offset("0") == 0.0
    for text in (f"{MAX_OFFSET * 1.001}", "-11", "nan", "inf", "x"):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            _offset(text)
        assert str(exc.value) == f"expected a finite number in [-10, 10] (m), got {text!r}"
