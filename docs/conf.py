"""Sphinx configuration of the trainss documentation site.

Build: ``python3 -m sphinx -W --keep-going -b html docs docs/_build/html`` (``.ci/run`` does). The API
reference is generated from the docstrings and the ``__all__`` lists (``_ext/trainss_api.py``); the
gallery shows the figures in ``img/`` that the analyses wrote (``_ext/trainss_gallery.py``); no
analysis runs during the build.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(Path(__file__).parent / "_ext"))

import trainss

project = "trainss"
author = "the trainss developers"
copyright = "the trainss developers, MIT licence"
release = version = trainss.__version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "trainss_api",
    "trainss_gallery",
    "trainss_pages",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "**.ipynb_checkpoints"]
root_doc = "index"

# Markdown pages: GitHub-style heading anchors, so that links like paper-notes.md#the-minimum-phase-velocity
# work both on the site and in the repository's files
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# the docstrings are numpydoc; their types are in the Parameters sections, so signatures stay short
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_default_options = {"exclude-members": "__init__, __new__"}
autosummary_generate = False  # trainss_api writes the pages (one per public name)
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
default_role = "py:obj"

html_theme = "pydata_sphinx_theme"
html_title = f"trainss {version}"
html_static_path = ["_static"]
html_css_files = ["trainss.css"]
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 4,
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"index": [], "gallery": []}
html_show_sourcelink = False
