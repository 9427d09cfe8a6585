"""The Python examples of the README and of the user guide (``docs/guide/*.md``, the README's
former sections) run as written, each block on its own."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs" / "guide").glob("*.md"))]
BLOCKS = [
    (page, k, block)
    for page in PAGES
    for k, block in enumerate(re.findall(r"```python\n(.*?)```", page.read_text("utf-8"), re.S))
]


def test_readme_has_examples() -> None:
    assert any(page == README for page, _, _ in BLOCKS)
    assert len(BLOCKS) >= 12  # the README's eleven former examples, on the guide pages, and one


@pytest.mark.parametrize("index", range(len(BLOCKS)), ids=[f"{p.stem}-{k}" for p, k, _ in BLOCKS])
def test_readme_block_runs_alone(index: int) -> None:
    page, k, block = BLOCKS[index]
    namespace: dict[str, object] = {"__name__": f"{page.stem}_block_{k}"}  # nothing preloaded
    exec(compile(block, f"{page}:block{k}", "exec"), namespace)


def test_ci_runs_the_readme_test_command() -> None:
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8").strip().splitlines()[-1]
    quick = README.read_text(encoding="utf-8").split("## Quick start", 1)[1].split("```bash")[1]
    commands = [line.split("#")[0].strip() for line in quick.split("```")[0].strip().splitlines()]
    assert len(commands) == 2 and "study" in commands[0]
    assert commands[1] == ci
    assert "'.[test,docs]'" in ci  # the docs extra: the tests build the site
