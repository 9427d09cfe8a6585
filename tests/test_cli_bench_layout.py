"""``puma-pin bench``'s tables and machine line, from rows given here: the headers, the
alignment, the speed-up and target cells, the ``--only`` refusal, and the CPU named as
``/proc/cpuinfo`` names it. Nothing is timed."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import pytest

from puma_pin.cli import bench
from puma_pin.dynamics import compiled


def test_table_headers_alignment_and_cells() -> None:
    text = bench._table("T", [("ours", 1e-6, "theirs", 3e-6)])
    assert text.splitlines() == [
        "## T",
        "",
        "| measured | time [us] | against | time [us] | speed-up |",
        "|---|---:|---|---:|---:|",
        "| ours | 1.000 | theirs | 3.000 | 3x |",
    ]


def test_table_with_targets_adds_the_target_and_met_columns() -> None:
    text = bench._table("T", [("a", 1e-3, "b", 2e-3, 1.5), ("c", 1e-3, "d", 1e-3, 1.5)], "ms")
    assert text.splitlines()[2:] == [
        "| measured | time [ms] | against | time [ms] | speed-up | target | met |",
        "|---|---:|---|---:|---:|---|---|",
        "| a | 1.000 | b | 2.000 | 2x | >= 1.5x | yes |",
        "| c | 1.000 | d | 1.000 | 1x | >= 1.5x | **no** |",
    ]


def test_targets_table() -> None:
    text = bench._targets([("rtf", "50x", "2 ms", ">= 40x", True)])
    assert text.splitlines() == [
        "## Issue 20's targets",
        "",
        "| target | measured | from | wanted | met |",
        "|---|---:|---|---|---|",
        "| rtf | 50x | 2 ms | >= 40x | yes |",
    ]


def test_only_refuses_an_unknown_or_repeated_section() -> None:
    with pytest.raises(argparse.ArgumentTypeError) as bad:
        bench._sections("nope")
    assert str(bad.value) == (
        f"expected section names from {', '.join(bench.SECTIONS)}, comma-separated, each once; "
        "got 'nope'"
    )
    first = bench.SECTIONS[0]
    with pytest.raises(argparse.ArgumentTypeError):
        bench._sections(f"{first},{first}")


@pytest.mark.skipif(not Path("/proc/cpuinfo").exists(), reason="needs /proc/cpuinfo")
def test_machine_names_the_cpu_the_load_and_numba() -> None:
    with open("/proc/cpuinfo", encoding="utf-8") as f:
        cpu = next(line.partition(":")[2].strip() for line in f if line.startswith("model name"))
    line = bench.machine()
    assert line.startswith(f"{cpu}, {os.cpu_count()} cores (load ")
    load = line.split("(load ", 1)[1].split(")", 1)[0].split(", ")
    assert len(load) == 3 and all(float(x) >= 0.0 for x in load)
    if not compiled.enabled():  # a mutation run: PUMA_PIN_COMPILED=0
        assert "numba off," in line
