"""The site's own Sphinx extension: the study page's reduced run and the gallery's arguments.

``write_study_page`` runs before the pages are read (``builder-inited``), so the study page
includes tables and figures computed in this build, never pasted ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

DOCS = Path(__file__).resolve().parents[1]
STUDY = DOCS / "guide" / "_study"
"""Where the study page's generated files go (not in git)."""


def gallery_argv(gallery_conf: dict[str, Any], script_vars: dict[str, Any]) -> list[str]:
    """``sys.argv[1:]`` of a gallery example: the animation example writes its page into the
    gallery, beside the example's page that links it; the others take no argument."""
    if Path(str(script_vars["src_file"])).name == "animation.py":
        return [str(DOCS / "auto_examples" / "arm_animation.html")]  # conf.py's gallery_dirs
    return []


def _table(header: tuple[str, ...], rows: Any) -> str:
    """A Markdown table; ``|`` in a cell escaped, line breaks joined."""

    def cell(x: object) -> str:
        return " ".join(str(x).split()).replace("|", "\\|")

    lines = [header, tuple("---" for _ in header), *rows]
    return "".join("| " + " | ".join(cell(c) for c in line) + " |\n" for line in lines)


def write_study_page(folder: Path, trials: int) -> None:
    """Run the study (the thesis's scenarios, the extensions, chapter 5's comparison; no
    sensitivity variants) with at most ``trials`` adaptive trials each, and write what
    ``guide/study.md`` includes: ``SUMMARY.md`` and ``RANKING.md`` as ``puma-pin study`` writes
    them, the findings and the open settings as tables, and five of its figures (each file
    written atomically)."""
    from puma_pin._io import write_text_atomic
    from puma_pin.cli.study import specs
    from puma_pin.report import figures
    from puma_pin.report.tables import ranking_markdown, summary_markdown
    from puma_pin.study import extensions
    from puma_pin.study.findings import all_findings, check_all
    from puma_pin.study.run import run_study
    from puma_pin.study.scenarios import OPEN_SETTINGS

    study = run_study(specs(None, False), trials=trials)
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(folder / "SUMMARY.md", summary_markdown(study, check_all(study)))
    write_text_atomic(folder / "RANKING.md", ranking_markdown(study))
    thesis = all_findings(study)["thesis"]
    rows = [(f.key, f.claim, f.verdict, f.measured) for f in thesis]
    write_text_atomic(
        folder / "FINDINGS.md",
        _table(("finding", "the thesis says", "verdict here", "measured here"), rows),
    )
    header = ("setting", "chosen", "the thesis's words", "variant measuring the other")
    write_text_atomic(folder / "OPEN_SETTINGS.md", _table(header, OPEN_SETTINGS))
    full = study.get("full-load")
    conv = study.get("convergence")
    comparison = study.comparison("controllers", "full-load")
    assert full is not None and conv is not None and comparison is not None
    figures.error_figure(full, folder / "error_full-load.png")
    figures.convergence_figure(conv, folder / "convergence.png")
    lines = extensions.load_estimation(study)
    figures.load_estimation_figure(lines, folder / "load_estimation.png", extensions.GOAL_DEG)
    figures.comparison_figure(comparison, folder / "controllers_full-load.png")
    groups = extensions.no_acceleration(study)
    figures.no_acceleration_figure(groups, folder / "no_acceleration.png")


def _study_page(app: Any) -> None:
    write_study_page(STUDY, int(app.config.myst_substitutions["study_trials"]))


def setup(app: Any) -> dict[str, Any]:
    app.connect("builder-inited", _study_page)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
