"""The documentation site: it builds clean and works offline in a real browser.

The build is the one the README gives (``python -m sphinx -n -W --keep-going -b html docs
OUT``: warnings are errors, every cross-reference resolves), run into a temporary folder; it
executes the gallery and the study page's reduced study. The built pages are then opened in
headless Chromium with the network switched off (Debian: ``apt-get install -y chromium``; the
test fails, not skips, without it), and every internal link of the HTML is followed in Python.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

from browser import Browser, find_chromium

pytestmark = pytest.mark.slow  # the docs build (gallery, a reduced study) and the browser

ROOT = Path(__file__).resolve().parents[1]


GENERATED = ("_build", "auto_examples", "generated", "_study", "__pycache__")
"""What a build writes into the sources (not in git): left out of the copy that is built."""


@pytest.fixture(scope="module")
def sources(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh copy of the site's sources (``docs/``, ``examples/`` and the files ``docs/``
    links outside itself), so the build runs every example and writes nothing into the tree."""
    tree = tmp_path_factory.mktemp("sources")
    for folder in ("docs", "examples"):
        shutil.copytree(ROOT / folder, tree / folder, ignore=shutil.ignore_patterns(*GENERATED))
    (tree / "benchmarks").mkdir()
    shutil.copy(ROOT / "benchmarks" / "RESULTS.md", tree / "benchmarks")
    return tree


@pytest.fixture(scope="module")
def site(sources: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The built site's folder (``index.html`` at its top)."""
    out = tmp_path_factory.mktemp("site")
    path = [str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in path if p)}
    command = [sys.executable, "-m", "sphinx", "-n", "-W", "--keep-going", "-b", "html"]
    done = subprocess.run(
        [*command, "-d", str(out / "doctrees"), str(sources / "docs"), str(out / "html")],
        cwd=sources,
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, f"the docs build failed:\n{done.stdout[-3000:]}{done.stderr}"
    assert "WARNING" not in done.stderr, done.stderr
    return out / "html"


# -- the crawl --------------------------------------------------------------------------------
class _Page(HTMLParser):
    """The ids a page defines and the links (href, src) it holds."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key):
                self.ids.add(str(a[key]))
        for key in ("href", "src"):
            if a.get(key) and not (tag == "a" and key == "src"):
                self.links.append(str(a[key]))


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _internal(link: str) -> bool:
    scheme = urlsplit(link).scheme
    return scheme in ("", "file") and not link.startswith("//")


def _broken_links(site: Path) -> Iterator[str]:
    pages: dict[Path, _Page] = {}

    def parsed(path: Path) -> _Page:
        if path not in pages:
            pages[path] = _parse(path)
        return pages[path]

    for html in sorted(site.rglob("*.html")):
        if {"_downloads", "_static"} & set(html.parts):  # the animation page, theme templates
            continue
        for link in parsed(html).links:
            if not _internal(link):
                continue
            parts = urlsplit(link)
            target = (html.parent / unquote(parts.path)).resolve() if parts.path else html
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                yield f"{html.relative_to(site)}: {link} (no such file)"
            elif parts.fragment and target.suffix == ".html":
                if unquote(parts.fragment) not in parsed(target).ids:
                    yield f"{html.relative_to(site)}: {link} (no such anchor)"


def test_every_internal_link_resolves(site: Path) -> None:
    pages = list(site.rglob("*.html"))
    assert len(pages) > 20  # the guide, the gallery, the API: a crawl of a real site
    assert list(_broken_links(site)) == []


def test_the_crawl_finds_a_broken_link(tmp_path: Path) -> None:
    (tmp_path / "a.html").write_text(
        '<a href="b.html#here">b</a><a href="b.html#gone">x</a><img src="c.png">'
        '<a href="https://example.org/x">out</a>',
        encoding="utf-8",
    )
    (tmp_path / "b.html").write_text('<h1 id="here">b</h1>', encoding="utf-8")
    assert list(_broken_links(tmp_path)) == [
        "a.html: b.html#gone (no such anchor)",
        "a.html: c.png (no such file)",
    ]


def test_the_gallery_ran_and_links_the_animation_page(site: Path) -> None:
    gallery = site / "auto_examples"
    for name in (
        "closed_loop",
        "study_full_load",
        "load_estimation",
        "monte_carlo",
        "ik_branches",
        "mujoco_check",
        "animation",
    ):
        page = (gallery / f"{name}.html").read_text(encoding="utf-8")
        assert ".ipynb" in page and f"{name}.py" in page, name  # script and notebook downloads
        if name != "animation":
            assert "sphx_glr_" in page and ".png" in page, f"{name} drew no figure"
    page = _parse(gallery / "animation.html")
    (link,) = [x for x in page.links if x.endswith("arm_animation.html") and "_downloads" in x]
    assert "puma-pin-scene" in (gallery / link).resolve().read_text(encoding="utf-8")


def test_the_study_page_shows_a_run_of_this_build(site: Path, sources: Path) -> None:
    page = (site / "guide" / "study.html").read_text(encoding="utf-8")
    assert "reduced" in page
    for table in ("SUMMARY.md", "RANKING.md", "FINDINGS.md", "OPEN_SETTINGS.md"):
        first = (
            (sources / "docs" / "guide" / "_study" / table)
            .read_text(encoding="utf-8")
            .splitlines()[2]
        )
        cell = first.split("|")[1].strip()  # the first row's first cell, e.g. "convergence"
        assert f"<td><p>{cell}</p></td>" in page, table
    for figure in ("error_full-load", "convergence", "load_estimation", "controllers_full-load"):
        assert f"{figure}.png" in page


# -- in a real browser, offline ---------------------------------------------------------------
@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    exe = find_chromium()
    if exe is None:
        pytest.fail(
            "the site's browser test needs headless Chromium and found none: install it "
            "(Debian: apt-get install -y chromium) or set PUMA_PIN_CHROMIUM to its path"
        )
    with Browser(exe, width=1200, height=900) as b:
        b.call(
            "Network.emulateNetworkConditions",
            offline=True,
            latency=0,
            downloadThroughput=-1,
            uploadThroughput=-1,
        )
        yield b


def _visit(browser: Browser, url: str) -> None:
    """Open ``url`` with a fresh event log (so the load event and the errors are this page's)."""
    browser.events.clear()
    browser.open(url)


def _offline(browser: Browser) -> list[str]:
    return [u for u in browser.requested_urls() if not u.startswith(("file:", "data:"))]


def test_the_front_page_renders_offline_with_its_equation(browser: Browser, site: Path) -> None:
    _visit(browser, (site / "index.html").as_uri())
    svgs = browser.evaluate(
        "(async () => { await MathJax.startup.promise;"
        " return document.querySelectorAll('mjx-container svg').length; })()"
    )
    assert svgs >= 1, "MathJax drew no equation"
    assert browser.evaluate("document.querySelector('h1').textContent").startswith("puma_pin")
    assert browser.console_errors() == []
    assert _offline(browser) == []


def test_an_api_page_renders_offline(browser: Browser, site: Path) -> None:
    pages = sorted((site / "api").rglob("*.html"), key=lambda p: "PinocchioDynamics" not in p.name)
    _visit(browser, pages[0].as_uri())
    assert browser.evaluate("document.querySelector('h1') !== null") is True
    assert browser.console_errors() == []
    assert _offline(browser) == []


def test_the_search_finds_inverse_dynamics(browser: Browser, site: Path) -> None:
    _visit(browser, (site / "search.html").as_uri() + "?q=inverse_dynamics")
    found = browser.evaluate(
        "(async () => { for (let i = 0; i < 150; i++) {"
        " const hits = document.querySelectorAll('#search-results li a');"
        " if (hits.length) return Array.from(hits, a => a.getAttribute('href'));"
        " await new Promise(r => setTimeout(r, 100)); } return []; })()",
        timeout=30,
    )
    assert found, "the search page listed no result for inverse_dynamics"
    assert browser.console_errors() == []
    assert _offline(browser) == []
