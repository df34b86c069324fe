"""The documentation site (docs/): every public name has a page, the gallery shows the analyses' figures.

The site is built by ``.ci/run`` (``python3 -m sphinx -W --keep-going -b html docs docs/_build/html``),
which sets ``TRAINSS_DOCS_BUILD`` to the output directory; the test of the built inventory reads it
there (and is skipped when that variable is not set, as in a developer's quick loop). The other tests
run the site's generator and checks without building.
"""

from __future__ import annotations

import inspect
import os
import sys
import types
import zlib
from pathlib import Path

import pytest

import trainss

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import trainss_api  # noqa: E402
import trainss_gallery  # noqa: E402
import trainss_pages  # noqa: E402

# trainss.__all__ (while the package has none, the public names `from trainss import *` gives)
PUBLIC = trainss_api.exported_names(trainss)


def inventory_names(objects_inv: Path) -> dict[str, str]:
    """Object name -> page URI of a Sphinx ``objects.inv`` (version 2: four header lines, zlib body)."""
    with objects_inv.open("rb") as f:
        header = [f.readline() for _ in range(4)]
        assert header[0].startswith(b"# Sphinx inventory version 2"), header[0]
        body = zlib.decompress(f.read()).decode("utf-8")
    names = {}
    for line in body.splitlines():
        name, domain_role, _priority, uri, _title = line.split(" ", 4)
        if domain_role.startswith("py:"):
            names[name] = uri.replace("$", name)
    return names


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> tuple[Path, dict[str, trainss_api.Entry]]:
    """The API pages as the build generates them, in a temporary docs directory."""
    docs = tmp_path_factory.mktemp("docs")
    return docs, {entry.qualname: entry for entry in trainss_api.write_api(docs)}


def test_every_public_name_gets_its_own_page(generated):
    docs, found = generated
    pages = {qualname: docs / trainss_api.API_DIR / f"{entry.page}.rst" for qualname, entry in found.items()}
    index = (docs / trainss_api.API_DIR / "index.rst").read_text(encoding="utf-8")
    assert PUBLIC
    for name in PUBLIC:
        page = pages[f"trainss.{name}"]
        text = page.read_text(encoding="utf-8")
        assert ".. currentmodule:: trainss\n" in text and f":: {name}\n" in text, page.name
        assert f"\n   {name}\n" in index, f"{name} is not in the API index's tables"
        obj = getattr(trainss, name)
        if callable(obj):  # functions and classes; a constant's page shows its value and comment
            assert inspect.getdoc(obj), f"trainss.{name} has no docstring"


def test_names_only_in_a_module_get_a_page_under_that_module(generated):
    docs, found = generated
    for module in trainss_api.public_modules()[1:]:
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if name in PUBLIC and getattr(trainss, name) is obj:
                assert f"trainss.{name}" in found
            else:
                # under the shortest public path that exports it (this module or a package above it)
                homes = [q for q in found if q.rpartition(".")[2] == name and module.__name__.startswith(
                    q.rpartition(".")[0])]
                assert homes, f"{module.__name__}.{name} has no page"
        assert (docs / trainss_api.API_DIR / f"{module.__name__}.rst").is_file()


def test_the_check_reports_a_public_name_without_a_page(monkeypatch):
    fake = types.ModuleType("fake_docs_root")
    fake.__all__ = ["documented", "forgotten"]
    monkeypatch.setitem(sys.modules, "fake_docs_root", fake)
    assert trainss_api.missing_names({"fake_docs_root.documented"}, "fake_docs_root") == ["forgotten"]
    assert trainss_api.missing_names({"fake_docs_root.documented", "fake_docs_root.forgotten"},
                                     "fake_docs_root") == []


@pytest.mark.skipif("TRAINSS_DOCS_BUILD" not in os.environ,
                    reason="the site is built by .ci/run, which sets TRAINSS_DOCS_BUILD")
def test_the_built_site_has_a_page_for_every_public_name():
    names = inventory_names(Path(os.environ["TRAINSS_DOCS_BUILD"]) / "objects.inv")
    missing = [name for name in PUBLIC if f"trainss.{name}" not in names]
    assert not missing, f"no page in the built site for {missing}"
    for name in PUBLIC:
        assert names[f"trainss.{name}"].startswith(f"api/generated/trainss.{name}.html"), name


def test_docstrings_render_as_the_plain_text_they_are():
    lines = ["|y| and C_- and ``|x|`` and `C_+`, lambda_E", "", "    >>> abs(-1) | 0", "    ... y_",
             "    1", "", "Formula::", "", "    |z| = C_", "after |z|"]
    assert trainss_api.plain_text_lines(lines) == [
        r"\|y\| and C\_- and ``|x|`` and `C_+`, lambda_E", "", "    >>> abs(-1) | 0", "    ... y_",
        "    1", "", "Formula::", "", "    |z| = C_", r"after \|z\|"]


def test_the_gallery_shows_every_figure_in_docs_img_and_each_is_drawn_by_an_analysis():
    assert trainss_gallery.problems(DOCS, ROOT) == []
    shown = trainss_gallery.gallery_images(DOCS)
    assert len(shown) == len(list((DOCS / "img").glob("*.png"))) >= 10
    assert trainss_gallery.analysis_writing("fig14b.png", ROOT).endswith("fig13_response_30m.py")


def test_the_gallery_check_finds_a_figure_left_out_or_drawn_by_hand(tmp_path):
    docs = tmp_path / "docs"
    (docs / "img").mkdir(parents=True)
    (tmp_path / "analyses").mkdir()
    (tmp_path / "analyses" / "figure_a.py").write_text('save(fig, out / "a.png")\n')
    for name in ("a.png", "b.png", "hand.png"):
        (docs / "img" / name).write_bytes(b"")
    (docs / "gallery.md").write_text("![A](img/a.png) ![hand](img/hand.png) ![C](img/c.png)\n")
    assert trainss_gallery.problems(docs, tmp_path) == [
        "img/b.png is not in gallery.md",
        "gallery.md shows img/c.png, which does not exist",
        "gallery.md shows img/hand.png, which no analysis writes",
    ]


def test_a_page_that_no_toctree_lists_joins_the_user_guide(tmp_path):
    (tmp_path / "index.md").write_text("```{toctree}\n:hidden:\n\nguide\n```\n")
    (tmp_path / "guide.md").write_text("# Guide\n\n```{toctree}\n:maxdepth: 2\n\nmodel\n```\n")
    for name in ("model", "new-page", "another"):
        (tmp_path / f"{name}.md").write_text(f"# {name}\n")
    assert trainss_pages.unlisted_pages(tmp_path) == ["another", "new-page"]
    guide = trainss_pages.extend_guide(tmp_path, (tmp_path / "guide.md").read_text())
    assert trainss_pages.listed_pages(guide) == ["model", "another", "new-page"]
