"""Sphinx extension: check that the gallery page shows the analyses' figures and only them.

The gallery (``gallery.md``) is a Markdown table of the PNGs in ``img/`` with their captions. The
figures are written by the analyses (``trainss reproduce`` runs them; the build does not): every PNG
in ``img/`` must appear in the gallery, every image the gallery shows must be in ``img/``, and an
analysis must write a file of that name. Each violation is a warning (an error under ``-W``);
``tests/test_docs.py`` runs the same check.
"""

from __future__ import annotations

import re
from pathlib import Path

GALLERY = "gallery.md"
IMAGES = "img"
FIGURE_ID = re.compile(r'^FIGURE = "([^"]+)"', re.M)
IMAGE = re.compile(r"!\[[^\]]*\]\((?:\./)?" + IMAGES + r"/([^)\s]+\.png)\)")


def gallery_images(docs_dir: Path) -> list[str]:
    """The PNG file names the gallery page shows, in its order."""
    return IMAGE.findall((docs_dir / GALLERY).read_text(encoding="utf-8"))


NOT_ANALYSES = {"docs", "tests", "benchmarks", "build"}


def analysis_writing(png: str, root: Path) -> str | None:
    """The analysis script (path from `root`) that names `png` or its stem as a string, or None.

    Analyses are the Python files of the repository outside docs/, tests/ and benchmarks/, wherever
    the package keeps them; ``f"{FIGURE}.png"`` names the stem.
    """
    stem = png.removesuffix(".png")
    quoted = re.compile("[\"'](?:" + re.escape(png) + "|" + re.escape(stem) + ")[\"']")
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root).parts
        if NOT_ANALYSES.isdisjoint(parts) and not any(p.startswith(".") for p in parts) \
                and quoted.search(path.read_text(encoding="utf-8")):
            return path.relative_to(root).as_posix()
    return None


def problems(docs_dir: Path, root: Path) -> list[str]:
    """What is wrong with the gallery: figures missing from it, or not made by an analysis."""
    shown = gallery_images(docs_dir)
    present = sorted(p.name for p in (docs_dir / IMAGES).glob("*.png"))
    found = [f"{IMAGES}/{name} is not in {GALLERY}" for name in present if name not in shown]
    found += [f"{GALLERY} shows {IMAGES}/{name}, which does not exist" for name in shown if name not in present]
    found += [f"{GALLERY} shows {IMAGES}/{name}, which no analysis writes"
              for name in shown if name in present and analysis_writing(name, root) is None]
    found += [f"{GALLERY} shows {IMAGES}/{name} twice" for name in sorted(set(shown)) if shown.count(name) > 1]
    return found


def _check(app) -> None:
    from sphinx.util import logging

    docs_dir = Path(app.srcdir)
    for problem in problems(docs_dir, docs_dir.parent):
        logging.getLogger(__name__).warning(problem)


def _append_sources(app, docname: str, source: list[str]) -> None:
    """On the site, end the gallery with the analysis that draws each figure."""
    if docname != GALLERY.removesuffix(".md"):
        return
    root = Path(app.srcdir).parent
    rows = []
    for name in gallery_images(Path(app.srcdir)):
        script = analysis_writing(name, root)
        ids = FIGURE_ID.findall((root / script).read_text(encoding="utf-8")) if script else []
        rows.append(f"| `{IMAGES}/{name}` | `{script}` | {', '.join(f'`{i}`' for i in ids)} |")
    source[0] += ("\n\n## Which analysis draws each figure\n\n"
                  "`trainss reproduce --only ID` runs one analysis and writes its figures and rows "
                  "(see [Reproducing the paper](reproduce.md)).\n\n"
                  "| figure | analysis | ID |\n|---|---|---|\n" + "\n".join(rows) + "\n")


def setup(app):
    app.connect("builder-inited", _check)
    app.connect("source-read", _append_sources)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
