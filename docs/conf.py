"""Sphinx configuration of the puma_pin site: user guide, API reference, executed gallery.

Build (warnings are errors, every cross-reference must resolve)::

    python -m sphinx -n -W --keep-going -b html docs docs/_build/html

Everything the site needs is local: the theme's assets ship with pydata-sphinx-theme and
MathJax 3 (the single-file SVG build, Apache-2.0) is vendored in ``_static/mathjax/``. The
examples of ``examples/`` and the study page's reduced study run at build time, so no figure
or number on the site is pasted.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import puma_pin

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))  # puma_pin_docs: the study page, the gallery's argv

project = "puma_pin"
author = "the puma_pin authors"
copyright = "the puma_pin authors, BSD-3-Clause"
release = version = puma_pin.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "puma_pin_docs",
]

root_doc = "index"
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
templates_path = ["_templates"]
exclude_patterns = ["_build", "guide/_study/*.md", "auto_examples/*.ipynb"]
nitpicky = True

# -- API reference (autosummary over numpydoc docstrings) --------------------------------------
autosummary_generate = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

# -- Markdown pages -----------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "substitution"]
myst_heading_anchors = 3  # [Timings](performance.md#timings), as on a code host

myst_substitutions = {"study_trials": "2"}  # the study page's reduced run (puma_pin_docs)

# -- Equations, offline -------------------------------------------------------------------------
mathjax_path = "mathjax/tex-svg.js"  # relative to _static: the vendored file, no CDN

# -- Settings the API reference brings (docs/api/conf_settings.py, plain assignments) -------------
_API_SETTINGS = DOCS / "api" / "conf_settings.py"
if _API_SETTINGS.exists():
    exec(compile(_API_SETTINGS.read_text(encoding="utf-8"), str(_API_SETTINGS), "exec"))

os.environ.setdefault("MPLBACKEND", "Agg")  # the gallery and the study page draw off screen

# -- HTML -------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_static_path = ["_static"]
html_title = f"puma_pin {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_context = {"default_mode": "auto"}  # the theme's light/dark mode before any choice
html_show_sourcelink = False
# The search lists its results without fetching each page for a snippet: a browser refuses
# fetch() on file:// pages, and the site is meant to be read from its folder, offline.
html_show_search_summary = False


# -- Gallery ----------------------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": str(DOCS.parent / "examples"),
    "gallery_dirs": str(DOCS / "auto_examples"),
    "filename_pattern": r"\.py$",  # every example runs at build time
    "reset_argv": "puma_pin_docs.gallery_argv",  # a name: the config stays picklable
    "download_all_examples": False,
    "show_memory": False,
    "within_subsection_order": "FileNameSortKey",
    "reference_url": {"puma_pin": None},
}
