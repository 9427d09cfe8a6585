"""Where outputs may go: regular files and new names only, symbolic links followed, every
destination checked before any work (``puma_pin._io`` and the command line's ``--out``)."""

from __future__ import annotations

import errno
import os
import re
import socket
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from puma_pin._io import (
    OutputError,
    atomic_output,
    move_into_place,
    output_target,
    write_text_atomic,
)
from puma_pin.report import study as report
from puma_pin.study import robustness as robustness_module
from puma_pin.study import run as run_module
from puma_pin.study.run import StudyResult, run_study


def leftovers(*folders: Path) -> list[Path]:
    """Temporary files left behind."""
    return [p for f in folders for p in f.iterdir() if p.name.startswith(".")]


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe.urdf"
    os.mkfifo(path)
    return path


@pytest.fixture
def unix_socket(tmp_path: Path) -> Iterator[Path]:
    path = tmp_path / "s.urdf"  # short: a socket's path is limited to ~107 bytes
    if len(str(path)) > 100:  # pragma: no cover - a deep temporary folder
        path = Path(tempfile.mkdtemp(prefix="s")) / "s.urdf"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))
        yield path


@pytest.fixture
def nodes(
    fifo: Path, unix_socket: Path, tmp_path: Path
) -> dict[str, tuple[Path, str, Callable[[int], bool]]]:
    folder = tmp_path / "folder.urdf"
    folder.mkdir()
    return {
        "fifo": (fifo, "a FIFO (named pipe)", stat.S_ISFIFO),
        "socket": (unix_socket, "a socket", stat.S_ISSOCK),
        "folder": (folder, "a folder", stat.S_ISDIR),
    }


KINDS = ("fifo", "socket", "folder")


# --- the library's rule -------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_a_node_that_is_not_a_regular_file_is_refused_and_left_as_it_was(
    kind: str, nodes: dict[str, tuple[Path, str, Callable[[int], bool]]]
) -> None:
    path, words, is_kind = nodes[kind]
    with pytest.raises(
        OutputError, match=re.escape(f"cannot write {path}: it is {words}; expected")
    ) as e:
        write_text_atomic(path, "text")
    assert e.value.path == path
    assert is_kind(os.lstat(path).st_mode)  # still the same node, not a regular file
    assert leftovers(path.parent) == []


@pytest.mark.parametrize("kind", KINDS)
def test_a_link_to_a_node_that_is_not_a_regular_file_is_refused(
    kind: str, nodes: dict[str, tuple[Path, str, Callable[[int], bool]]], tmp_path: Path
) -> None:
    target, words, is_kind = nodes[kind]
    link = tmp_path / "link.urdf"
    link.symlink_to(target)
    with pytest.raises(OutputError, match=re.escape(f"it links to {target}, which is {words}")):
        write_text_atomic(link, "text")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert is_kind(os.lstat(target).st_mode)


def test_dev_full_is_refused_without_being_touched(monkeypatch: pytest.MonkeyPatch) -> None:
    dev = Path("/dev/full")
    if not (dev.exists() and stat.S_ISCHR(dev.stat().st_mode)):
        pytest.skip("no /dev/full character device here")
    before = dev.stat()

    def never(*args: object, **kwargs: object) -> None:  # a guard: nothing may write near /dev
        raise AssertionError(f"a write was attempted: {args}")

    monkeypatch.setattr(os, "replace", never)
    monkeypatch.setattr(tempfile, "mkstemp", never)
    with pytest.raises(OutputError, match="it is a character device"):
        output_target(dev)
    with pytest.raises(OutputError, match="cannot write /dev/full: it is a character device"):
        write_text_atomic(dev, "x")
    after = dev.stat()
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_a_link_to_a_file_writes_the_target_in_its_own_folder(tmp_path: Path) -> None:
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    target = there / "target.txt"
    target.write_text("old", encoding="utf-8")
    link = here / "link.txt"
    link.symlink_to(target)
    seen: list[Path] = []
    with atomic_output(link) as tmp:
        seen.append(tmp.parent)
        tmp.write_text("new", encoding="utf-8")
    assert seen == [there]  # the temporary file beside the target: the rename is on its disk
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text(encoding="utf-8") == "new"
    assert leftovers(here, there) == []


def test_a_dangling_link_creates_its_target_and_stays_a_link(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "new.txt"  # neither the file nor its folder exists yet
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    assert output_target(link) == target
    assert write_text_atomic(link, "made") == link
    assert link.is_symlink() and target.read_text(encoding="utf-8") == "made"


def test_a_chain_of_links_is_followed_to_its_end_and_a_loop_refused(tmp_path: Path) -> None:
    target = tmp_path / "end.txt"
    target.write_text("old", encoding="utf-8")
    (tmp_path / "b").symlink_to(target)
    (tmp_path / "a").symlink_to(tmp_path / "b")
    write_text_atomic(tmp_path / "a", "new")
    assert target.read_text(encoding="utf-8") == "new" and (tmp_path / "b").is_symlink()
    (tmp_path / "x").symlink_to(tmp_path / "y")
    (tmp_path / "y").symlink_to(tmp_path / "x")
    with pytest.raises(OutputError, match=f"^cannot write {re.escape(str(tmp_path / 'x'))}: "):
        write_text_atomic(tmp_path / "x", "loop")
    assert (tmp_path / "x").is_symlink() and (tmp_path / "y").is_symlink()


def test_a_regular_file_is_replaced_not_written_through(tmp_path: Path) -> None:
    path = tmp_path / "out.txt"
    path.write_text("old", encoding="utf-8")
    (tmp_path / "hard").hardlink_to(path)  # a rename gives path a new inode; the old one stays
    write_text_atomic(path, "new")
    assert path.read_text(encoding="utf-8") == "new"
    assert (tmp_path / "hard").read_text(encoding="utf-8") == "old"


def test_a_failing_writer_leaves_the_destination_and_no_temporary_file(tmp_path: Path) -> None:
    path = tmp_path / "figure.png"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_output(path) as tmp:
        assert tmp.suffix == ".png"  # writers that go by the suffix (savefig) still work
        tmp.write_bytes(b"half")
        raise RuntimeError("the writer failed")
    with pytest.raises(OutputError, match=f"cannot write {path}: No space"), atomic_output(path):
        raise OSError(errno.ENOSPC, "No space left on device")
    assert path.read_bytes() == b"old" and leftovers(tmp_path) == []


def test_a_move_across_file_systems_copies_beside_the_target(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source, dest = tmp_path / "staged.txt", tmp_path / "dest.txt"
    source.write_text("staged", encoding="utf-8")
    real = os.replace
    calls: list[tuple[str, str]] = []

    def cross_device(src: str, dst: str) -> None:
        calls.append((str(src), str(dst)))
        if len(calls) == 1:
            raise OSError(errno.EXDEV, "Invalid cross-device link")
        real(src, dst)

    monkeypatch.setattr(os, "replace", cross_device)
    assert move_into_place(source, dest) == dest
    assert dest.read_text(encoding="utf-8") == "staged" and not source.exists()
    assert Path(calls[1][0]).parent == tmp_path and calls[1][1] == str(dest)
    assert leftovers(tmp_path) == []


# --- write_study -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_study() -> StudyResult:
    return run_study([("no-load", "thesis")], trials=1)


def test_the_study_writes_only_the_names_the_command_checks(
    small_study: StudyResult, tmp_path: Path
) -> None:
    report.write_study(small_study, tmp_path, with_figures=False, save_runs=True)
    names = {p.name for p in tmp_path.iterdir()}
    assert "REPORT.md" in names and "runs" in names
    assert names <= set(report.FILES) | set(report.FOLDERS)


def test_a_fifo_among_the_study_files_is_refused_before_any_file_moves(
    small_study: StudyResult, tmp_path: Path
) -> None:
    os.mkfifo(tmp_path / "table.md")
    with pytest.raises(OutputError, match=r"table\.md: it is a FIFO"):
        report.write_study(small_study, tmp_path, with_figures=False)
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]  # nothing else moved in
    assert stat.S_ISFIFO(os.lstat(tmp_path / "table.md").st_mode)


# --- the command line: file outputs -------------------------------------------------------------

FILE_COMMANDS = {
    "urdf": [],
    "mjcf": [],
    "validate": ["--samples", "1", "--quiet"],
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("command", sorted(FILE_COMMANDS))
def test_out_that_is_not_a_regular_file_is_refused_by_name(
    command: str,
    kind: str,
    nodes: dict[str, tuple[Path, str, Callable[[int], bool]]],
    cli_run: Callable[..., tuple[int, str, str]],
) -> None:
    path, words, is_kind = nodes[kind]
    out = path
    if kind == "folder":  # --out names a folder: the file in it is a folder too
        path = out / {"urdf": "puma560.urdf", "mjcf": "puma560.xml"}.get(command, "validation.json")
        path.mkdir()
    status, stdout, err = cli_run(command, *FILE_COMMANDS[command], "--out", str(out))
    assert status == 2 and stdout == ""  # refused before the work: no table printed
    assert err.startswith(f"puma-pin {command}: error: --out: cannot write {path}: it is {words}")
    assert len(err.splitlines()) == 1 and is_kind(os.lstat(path).st_mode)


def test_urdf_out_dev_full_is_refused_and_the_device_kept(
    cli_run: Callable[..., tuple[int, str, str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    dev = Path("/dev/full")
    if not (dev.exists() and stat.S_ISCHR(dev.stat().st_mode)):
        pytest.skip("no /dev/full character device here")

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError(f"a write was attempted: {args}")

    monkeypatch.setattr(os, "replace", never)
    monkeypatch.setattr(tempfile, "mkstemp", never)
    status, out, err = cli_run("urdf", "--out", str(dev))
    assert status == 2 and out == ""
    assert "--out: cannot write /dev/full: it is a character device" in err
    assert stat.S_ISCHR(dev.stat().st_mode)


def test_out_through_a_link_writes_the_target(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    target = tmp_path / "kept" / "arm.urdf"
    link = tmp_path / "link.urdf"
    link.symlink_to(target)  # dangling: the command makes the target
    status, out, _ = cli_run("urdf", "--out", str(link))
    assert status == 0 and out.strip() == str(link)
    assert link.is_symlink() and target.read_text(encoding="utf-8").startswith("<?xml")


# --- the command line: folder outputs, refused before the work -----------------------------------


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any study or sweep started fails the test: refusals must come first."""

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started before --out was checked")

    monkeypatch.setattr(run_module, "run_study", never)
    monkeypatch.setattr(robustness_module, "run_robustness", never)


FOLDER_COMMANDS = {
    "study": ["--trials", "1", "--jobs", "1", "--quiet"],
    "robustness": ["--samples", "2", "--workers", "0", "--quiet"],
}


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize("command", sorted(FOLDER_COMMANDS))
def test_an_impossible_folder_is_refused_at_once(
    command: str, tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    wall = tmp_path / "some_file.txt"
    wall.write_text("a file", encoding="utf-8")
    status, out, err = cli_run(command, *FOLDER_COMMANDS[command], "--out", f"{wall}/sub")
    assert status == 2 and out == ""
    assert (
        err
        == f"puma-pin {command}: error: --out: cannot write {wall}/sub: {wall} is not a folder\n"
    )


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize("command", sorted(FOLDER_COMMANDS))
@pytest.mark.parametrize("value", ["", " "])
def test_an_empty_folder_name_is_refused(
    command: str, value: str, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    status, _, err = cli_run(command, *FOLDER_COMMANDS[command], "--out", value)
    assert status == 2
    assert err == f"puma-pin {command}: error: --out: expected a folder name, got ''\n"


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize(
    ("command", "name"),
    [
        ("study", "REPORT.md"),
        ("study", "table.csv"),
        ("robustness", "table.md"),
        ("robustness", "histograms.png"),
    ],
)
def test_a_fifo_where_a_file_goes_is_refused_before_the_work(
    command: str, name: str, tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    os.mkfifo(tmp_path / name)
    status, _, err = cli_run(command, *FOLDER_COMMANDS[command], "--out", str(tmp_path))
    assert status == 2
    assert f"--out: cannot write {tmp_path / name}: it is a FIFO" in err
    assert stat.S_ISFIFO(os.lstat(tmp_path / name).st_mode)


@pytest.mark.usefixtures("no_work")
@pytest.mark.parametrize("folder", report.FOLDERS)
def test_a_file_where_the_study_makes_a_folder_is_refused_before_the_work(
    folder: str, tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    (tmp_path / folder).write_text("in the way", encoding="utf-8")
    status, _, err = cli_run("study", *FOLDER_COMMANDS["study"], "--out", str(tmp_path))
    assert status == 2
    assert f"--out: cannot write into {tmp_path / folder}: it is not a folder" in err


@pytest.mark.usefixtures("no_work")
def test_a_dangling_link_as_the_folder_is_refused(
    tmp_path: Path, cli_run: Callable[..., tuple[int, str, str]]
) -> None:
    (tmp_path / "out").symlink_to(tmp_path / "nowhere")
    status, _, err = cli_run("study", *FOLDER_COMMANDS["study"], "--out", str(tmp_path / "out"))
    assert status == 2 and "dangling symbolic link; expected a folder" in err
