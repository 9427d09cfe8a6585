"""The README's Python examples run as written, each block on its own."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)


def test_readme_has_examples() -> None:
    assert len(BLOCKS) >= 4


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_block_runs_alone(index: int) -> None:
    namespace: dict[str, object] = {"__name__": f"readme_block_{index}"}  # fresh, nothing preloaded
    exec(compile(BLOCKS[index], f"{README}:block{index}", "exec"), namespace)


def test_ci_runs_the_readme_test_command() -> None:
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    quick = README.read_text(encoding="utf-8").split("## Quick start", 1)[1].split("```bash")[1]
    commands = [line.split("#")[0].strip() for line in quick.split("```")[0].strip().splitlines()]
    assert len(commands) == 2 and "study" in commands[0]
    assert commands[1] == ci
