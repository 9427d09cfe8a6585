"""The site's sources: nothing of the old README lost, the README a front door, MathJax local.

The README once held every section below; each now lives on a page of the user guide (or the
site's front page), under the same heading, and the README links into ``docs/``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"

MOVED = {
    "Quick start": "guide/getting_started.md",
    "Using it": "guide/getting_started.md",
    "Command line": "guide/getting_started.md",
    "Packages and layers": "guide/development.md",
    "Dynamics backends": "guide/dynamics.md",
    "Kinematics and paths": "guide/kinematics.md",
    "Control and simulation": "guide/control.md",
    "Watching a run": "guide/control.md",
    "The study": "guide/study.md",
    "Every controller of chapter 5 on the same study": "guide/study.md",
    "Identification": "guide/identification.md",
    "Models for other engines": "guide/parameters.md",
    "The thesis's routines here": "guide/toolbox.md",
    "Coming from the Robotics Toolbox or Pinocchio": "guide/toolbox.md",
    "The consensus set: the toolbox's own arm": "guide/toolbox.md",
    "Speed: a compiled model, many arms in lockstep, sweeps on a cluster": "guide/speed.md",
    "Benchmarks": "guide/performance.md",
    "Timings": "guide/performance.md",
    "Hand-written on purpose": "guide/development.md",
    "Parameter decisions": "guide/parameters.md",
    "Dependencies": "guide/getting_started.md",
    "Development": "guide/development.md",
    "References": "guide/references.md",
}
"""Each heading of the README before the site (2026-12-17, 23 of them) -> its page now."""


def _headings(page: Path) -> set[str]:
    return {m.group(1).strip() for m in re.finditer(r"(?m)^#+ (.*)$", page.read_text("utf-8"))}


@pytest.mark.parametrize("heading", MOVED)
def test_every_former_readme_section_has_a_page(heading: str) -> None:
    page = DOCS / MOVED[heading]
    assert heading in _headings(page), f"{heading!r} is not a heading of {MOVED[heading]}"


def test_every_guide_page_is_in_the_guide() -> None:
    toc = (DOCS / "guide" / "index.md").read_text(encoding="utf-8")
    block = re.search(r"```\{toctree\}\n(.*?)```", toc, re.S)
    assert block is not None
    listed = set(block.group(1).split())
    pages = {p.stem for p in (DOCS / "guide").glob("*.md")} - {"index"}
    assert pages <= listed


def test_the_readme_is_a_front_door() -> None:
    text = README.read_text(encoding="utf-8")
    assert len(text.encode("utf-8")) <= 10 * 1024
    assert text.count("```python") == 1 and text.count("![") == 1
    for marker in ("study-summary", "controllers-ranking"):  # study/test_summary.py checks them
        assert f"<!-- {marker}:begin -->" in text
    assert "python3 -m sphinx -n -W --keep-going -b html docs docs/_build/html" in text


def test_the_readme_links_resolve_in_the_repository() -> None:
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README.read_text(encoding="utf-8"))
    local = [x for x in links if not x.startswith("http")]
    assert sum(x.startswith("docs/") for x in local) >= 5  # links into the site's pages
    for link in local:
        assert (ROOT / link).is_file(), link


def test_mathjax_is_vendored_with_its_licence() -> None:
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    (path,) = re.findall(r'^mathjax_path = "([^"]+)"', conf, re.M)
    script = DOCS / "_static" / path
    assert not path.startswith(("http:", "https:", "//")) and script.is_file()
    assert script.stat().st_size > 1_000_000  # the single-file build, fonts included
    assert "Apache License" in (script.parent / "LICENSE").read_text(encoding="utf-8")
    assert "intersphinx" not in conf  # no inventory fetched over the network


def test_the_guide_gives_the_readme_quick_start() -> None:
    def commands(page: Path) -> str:
        quick = page.read_text(encoding="utf-8").split("## Quick start", 1)[1]
        return quick.split("```bash\n", 1)[1].split("```", 1)[0]

    assert commands(DOCS / "guide" / "getting_started.md") == commands(README)
