"""``puma-pin study`` on two processes writes what it writes on one, byte for byte: the runs
dealt by batch, the identification beside them, the figures drawn on the pool."""

from __future__ import annotations

from pathlib import Path

from puma_pin.cli.main import main

# the convergence scenario (its identification), a thesis scenario and a case of the
# controller comparison, in two batches
ARGS = ["--scenario", "convergence", "--scenario", "no-load", "--scenario", "controllers",
        "--trials", "1", "--quiet"]  # fmt: skip


def _files(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


def test_two_processes_write_the_files_of_one(tmp_path: Path) -> None:
    one, two = tmp_path / "one", tmp_path / "two"
    assert main(["study", "--out", str(one), *ARGS, "--jobs", "1"]) == 0
    assert main(["study", "--out", str(two), *ARGS, "--jobs", "2"]) == 0
    a, b = _files(one), _files(two)
    assert "figures/identification.png" in a and "figures/controllers_no-load.png" in a
    assert a.keys() == b.keys()
    report = "REPORT.md"
    for name in a:
        if name in (report, "RANKING.md"):
            continue  # they quote the command (--out) and the measured cost of an update
        assert a[name] == b[name], name
    figures = [[x for x in f[report].decode().splitlines() if x.startswith("![")] for f in (a, b)]
    assert figures[0] == figures[1]  # in the report's order
    assert sorted(figures[0]) == [f"![{n[8:]}]({n})" for n in a if n.startswith("figures/")]
