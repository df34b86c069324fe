"""Sphinx extension: every Markdown page of docs/ is on the site, new ones in the user guide.

A page that no toctree lists would be a build warning (an error under ``-W``). Pages are added by
whoever writes them, so the user guide's toctree (``guide.md``) is extended at build time with every
top-level ``docs/*.md`` page that no toctree of the other pages names, in file-name order.
"""

from __future__ import annotations

import re
from pathlib import Path

GUIDE = "guide"
ROOT = "index"
_TOCTREE = re.compile(r"^```\{toctree\}\n(.*?)^```", re.M | re.S)


def listed_pages(text: str) -> list[str]:
    """The page names the toctrees of a Markdown text list (options and blank lines skipped)."""
    return [line.strip() for block in _TOCTREE.findall(text) for line in block.splitlines()
            if line.strip() and not line.strip().startswith(":")]


def unlisted_pages(docs_dir: Path) -> list[str]:
    """Top-level Markdown pages of `docs_dir` that no toctree names (besides the root page)."""
    pages = {path.stem: path.read_text(encoding="utf-8") for path in sorted(docs_dir.glob("*.md"))}
    listed = {name for text in pages.values() for name in listed_pages(text)}
    return [name for name in pages if name not in listed and name != ROOT]


def extend_guide(docs_dir: Path, text: str) -> str:
    """The guide's Markdown `text` with the unlisted pages of `docs_dir` at the end of its toctree."""
    extra = unlisted_pages(docs_dir)
    match = _TOCTREE.search(text)
    if match is None:
        raise ValueError(f"{GUIDE}.md has no toctree to add {extra} to")
    end = match.end() - len("```")
    return text[:end] + "".join(f"{name}\n" for name in extra) + text[end:]


def _extend_guide(app, docname: str, source: list[str]) -> None:
    if docname == GUIDE:
        source[0] = extend_guide(Path(app.srcdir), source[0])


def _read_guide_again(app, env, added, changed, removed) -> list[str]:
    # the guide's toctree depends on which pages exist, so an incremental build reads it every time
    return [GUIDE]


def setup(app):
    app.connect("source-read", _extend_guide)
    app.connect("env-get-outdated", _read_guide_again)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
