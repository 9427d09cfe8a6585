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
