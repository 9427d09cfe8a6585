"""The README's study summary and controllers ranking are what the study computes (the full
thesis settings).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from puma_pin.report.tables import summary_markdown
from puma_pin.study.findings import check_all
from puma_pin.study.run import run_study
from puma_pin.study.scenarios import EXTENSIONS, THESIS_SCENARIOS

README = Path(__file__).resolve().parents[2] / "README.md"

# what the 13 checks need besides the six thesis scenarios
NEEDED = [
    ("convergence", "hold-1ms"),
    ("no-load", "newton-euler"),
    ("no-load", "link-inertias"),
    ("half-load", "wide-bounds"),
    ("full-load", "wide-bounds"),
    ("full-load", "large-gamma"),
    ("half-load", "friction-load"),
    ("full-load", "friction-load"),
    *((s.name, s.variant) for s in EXTENSIONS if s.name == "excitation"),
]


@pytest.mark.slow
def test_readme_summary_is_computed() -> None:
    study = run_study([(s.name, s.variant) for s in THESIS_SCENARIOS] + NEEDED)
    text = README.read_text(encoding="utf-8")
    block = re.search(r"<!-- study-summary:begin -->\n(.*?)<!-- study-summary:end -->", text, re.S)
    assert block, "README lacks the study summary markers"
    assert block.group(1) == summary_markdown(study, check_all(study)), (
        "README's study summary is stale: run `puma-pin study` and copy results/SUMMARY.md"
    )


@pytest.mark.slow
def test_readme_ranking_is_computed() -> None:
    from puma_pin.report.tables import ranking_markdown
    from puma_pin.study.scenarios import COMPARISON

    study = run_study([(s.name, s.variant) for s in COMPARISON])
    text = README.read_text(encoding="utf-8")
    block = re.search(
        r"<!-- controllers-ranking:begin -->\n(.*?)<!-- controllers-ranking:end -->", text, re.S
    )
    assert block, "README lacks the controllers ranking markers"
    assert block.group(1) == ranking_markdown(study), (
        "README's controllers ranking is stale: run `puma-pin study` and copy results/RANKING.md"
    )
