"""Sphinx extension: the API reference of trainss, generated from the ``__all__`` lists.

Nothing here lists a public name by hand. Before autodoc reads anything, the extension writes
into ``docs/api/`` (generated, not committed):

- ``index.rst``: every name of ``trainss.__all__`` in autosummary tables, grouped by the module
  that exports it, then the list of module pages;
- one page per public module (every module of the package whose dotted name has no ``_`` part):
  its docstring and a table of its ``__all__``;
- one page per documented object in ``generated/``: each name of ``trainss.__all__`` as
  ``trainss.NAME``, and each name of a module's ``__all__`` that ``trainss`` does not export under
  the shortest public module path that exports it.

When the build has read every page, :func:`missing_names` compares ``trainss.__all__`` with the
objects the Python domain holds and reports each missing one as a warning (an error under
``-W``). ``tests/test_docs.py`` runs the same generator and reads the built inventory.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import shutil
import sys
import types
from pathlib import Path

PACKAGE = "trainss"
API_DIR = "api"
STUB_DIR = "generated"


@dataclasses.dataclass(frozen=True)
class Entry:
    """One documented object: the name users write, its page and its autodoc directive."""

    qualname: str  # e.g. "trainss.plant" or "trainss.harness.report.Check"
    directive: str  # autofunction, autoclass, autoexception or autodata
    module: str  # the public module whose ``__all__`` exports it

    @property
    def page(self) -> str:
        return f"{STUB_DIR}/{self.qualname}"


def public_modules(package: str = PACKAGE) -> list[types.ModuleType]:
    """Every importable module of `package` whose dotted name has no private (``_``) part."""
    root = importlib.import_module(package)
    found = [root]
    for info in pkgutil.walk_packages(root.__path__, prefix=f"{package}."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        found.append(importlib.import_module(info.name))
    return sorted(found, key=lambda module: module.__name__)


def _directive(obj: object) -> str:
    if inspect.isclass(obj):
        return "autoexception" if issubclass(obj, BaseException) else "autoclass"
    if callable(obj):
        return "autofunction"
    return "autodata"


def exported_names(module: types.ModuleType) -> list[str]:
    """A module's ``__all__``; for a package without one, the public names ``import *`` gives."""
    if hasattr(module, "__all__"):
        return list(module.__all__)
    if not hasattr(module, "__path__"):
        return []
    return sorted(name for name, obj in vars(module).items()
                  if not name.startswith("_") and not isinstance(obj, types.ModuleType))


def entries(package: str = PACKAGE) -> tuple[list[Entry], list[types.ModuleType]]:
    """The documented objects (the package's ``__all__`` first) and the public modules."""
    modules = public_modules(package)
    root, submodules = modules[0], modules[1:]
    # a submodule that exports a name of the package's __all__ is where that name is listed
    top = [m for m in submodules if m.__name__.count(".") == 1]
    documented: dict[tuple[str, int], Entry] = {}
    for name in exported_names(root):
        obj = getattr(root, name)
        home = next((m.__name__ for m in top if name in exported_names(m) and getattr(m, name) is obj), package)
        documented[name, id(obj)] = Entry(f"{package}.{name}", _directive(obj), home)
    # the rest under the shortest module path that exports them (a package before its modules)
    for module in sorted(submodules, key=lambda m: (m.__name__.count("."), m.__name__)):
        for name in exported_names(module):
            obj = getattr(module, name)
            if isinstance(obj, types.ModuleType):  # a submodule has its own module page
                continue
            documented.setdefault((name, id(obj)),
                                  Entry(f"{module.__name__}.{name}", _directive(obj), module.__name__))
    return list(documented.values()), modules


def _title(text: str) -> str:
    return f"{text}\n{'=' * len(text)}\n"


def _first_line(module: types.ModuleType) -> str:
    doc = inspect.getdoc(module) or ""
    return doc.splitlines()[0].rstrip(".") if doc else ""


def _stub(entry: Entry) -> str:
    module, _, name = entry.qualname.rpartition(".")
    options = {"autoclass": "   :members:\n", "autoexception": "   :members:\n   :show-inheritance:\n"}.get(
        entry.directive, "")
    return f"{_title(entry.qualname)}\n.. currentmodule:: {module}\n\n.. {entry.directive}:: {name}\n{options}"


def _table(names: list[str], toctree: bool) -> str:
    if not names:
        return ""
    lines = [".. autosummary::", "   :nosignatures:"]
    if toctree:
        lines.append(f"   :toctree: {STUB_DIR}")
    lines.append("")
    lines += [f"   {name}" for name in names]
    return "\n".join(lines) + "\n"


def _module_page(module: types.ModuleType, by_name: dict[tuple[str, int], Entry], shadowed: set[str]) -> str:
    # a module whose dotted name is also a public name (a function named like its module) is
    # described without an index entry, so that the name keeps one meaning in the inventory
    options = "   :no-index:\n" if module.__name__ in shadowed else ""
    names = [by_name[name, id(getattr(module, name))].qualname for name in exported_names(module)
             if not isinstance(getattr(module, name), types.ModuleType)]
    own = [q for q in names if q.rpartition(".")[0] == module.__name__]
    others = [q for q in names if q.rpartition(".")[0] != module.__name__]
    text = f"{_title(module.__name__)}\n.. automodule:: {module.__name__}\n{options}\n"
    if names:
        text += f".. currentmodule:: {module.__name__}\n\n"
        text += _table([f"~{q}" for q in others], toctree=False) + "\n"
        text += _table([q.rpartition(".")[2] for q in own], toctree=True)
    return text


def write_api(docs_dir: Path, package: str = PACKAGE) -> list[Entry]:
    """Write the API pages under ``docs_dir/api`` afresh; return the documented objects."""
    found, modules = entries(package)
    api = docs_dir / API_DIR
    shutil.rmtree(api, ignore_errors=True)
    (api / STUB_DIR).mkdir(parents=True)
    for entry in found:
        (api / f"{entry.page}.rst").write_text(_stub(entry), encoding="utf-8")
    by_name = {(e.qualname.rpartition(".")[2], id(_resolve(e.qualname))): e for e in found}
    shadowed = {e.qualname for e in found}
    for module in modules[1:]:
        (api / f"{module.__name__}.rst").write_text(_module_page(module, by_name, shadowed), encoding="utf-8")
    root = modules[0]
    groups: dict[str, list[str]] = {}
    for entry in found:
        if entry.qualname.rpartition(".")[0] == package:
            groups.setdefault(entry.module, []).append(entry.qualname)
    index = [_title("API reference"),
             (f"Everything ``import {package}`` gives (``{package}.__all__``: {len(exported_names(root))} names), "
             "grouped by the module that defines it, then every public module with its own names. "
             "Each page is generated from the docstrings.\n")]
    for home, names in groups.items():
        about = "" if home == package else \
            plain_text_lines([_first_line(importlib.import_module(home))])[0] + f" (:doc:`{home}`).\n"
        index += [f"{home}\n{'-' * len(home)}\n", about, f".. currentmodule:: {package}\n",
                  _table([q.rpartition(".")[2] for q in names], toctree=True)]
    index += ["Modules\n-------\n", ".. toctree::\n   :maxdepth: 1\n\n"
              + "\n".join(f"   {m.__name__}" for m in modules[1:]) + "\n"]
    (api / "index.rst").write_text("\n".join(index), encoding="utf-8")
    return found


def _resolve(qualname: str) -> object:
    module, _, name = qualname.rpartition(".")
    return getattr(importlib.import_module(module), name)


def missing_names(documented: set[str], package: str = PACKAGE) -> list[str]:
    """The names of ``package.__all__`` that are not among the `documented` objects' full names."""
    root = importlib.import_module(package)
    return [name for name in exported_names(root) if f"{package}.{name}" not in documented]


# the docstrings are plain text for help(): |x| is an absolute value and C_- a block's name, not
# reST substitutions and references; escape them outside literals, doctests and literal blocks
_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")
_PLAIN = re.compile(r"\||(?<=\w)_(?![\w`])")


def plain_text_lines(lines: list[str]) -> list[str]:
    """`lines` of a docstring with ``|`` and a word-final ``_`` escaped where reST would read them."""
    out, literal_indent, in_doctest = [], None, False
    for line in lines:
        stripped = line.lstrip()
        indent = len(line) - len(stripped)
        if literal_indent is not None and stripped and indent <= literal_indent:
            literal_indent = None
        in_doctest = stripped.startswith(">>>") or (in_doctest and bool(stripped))
        if literal_indent is None and not in_doctest:
            parts = _LITERAL.split(line)
            line = "".join(part if i % 2 else _PLAIN.sub(lambda m: "\\" + m.group(), part)
                           for i, part in enumerate(parts))
        if stripped.endswith("::") and literal_indent is None and not in_doctest:
            literal_indent = indent
        out.append(line)
    return out


def _comment_doc(qualname: str, obj: object) -> list[str]:
    """The ``#:`` comment above the assignment of a re-exported constant, in the module that defines it."""
    from sphinx.pycode import ModuleAnalyzer, PycodeError

    package, name = qualname.partition(".")[0], qualname.rpartition(".")[2]
    loaded = [module for key, module in sorted(sys.modules.items()) if key.startswith(f"{package}.")]
    for module in loaded:
        if vars(module).get(name) is obj:
            try:
                docs = ModuleAnalyzer.for_module(module.__name__).find_attr_docs()
            except PycodeError:
                continue
            if ("", name) in docs:
                return list(docs["", name])
    return []


def _process_docstring(app, what, name, obj, options, lines) -> None:
    if what in ("data", "attribute") and not inspect.isroutine(obj) and not inspect.isclass(obj):
        # a constant has no docstring of its own: drop the one of its type (ndarray's, dict's)
        # (an instance reads its type's raw __doc__, which may still hold the C signature)
        inherited = [doc for cls in type(obj).__mro__ for doc in (cls.__doc__, vars(cls).get("__doc__"))
                     if isinstance(doc, str)]
        if " ".join(lines).split() in [doc.split() for doc in inherited]:
            lines[:] = _comment_doc(name, obj)
    lines[:] = plain_text_lines(lines)


def _generate(app) -> None:
    write_api(Path(app.srcdir))


def _check(app, env) -> None:
    from sphinx.util import logging

    documented = set(env.get_domain("py").objects)
    for name in missing_names(documented):
        logging.getLogger(__name__).warning(f"{PACKAGE}.{name} is in {PACKAGE}.__all__ but has no API page")


def setup(app):
    # before autosummary looks for its stub pages
    app.connect("builder-inited", _generate, priority=100)
    app.connect("env-check-consistency", _check)
    # before numpydoc parses the sections
    app.connect("autodoc-process-docstring", _process_docstring, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
