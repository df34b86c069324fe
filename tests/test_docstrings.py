"""Every public function, class and method has a numpydoc docstring with a runnable example.

The examples themselves run as doctests through pytest's ``--doctest-modules``
(pyproject.toml); this file checks that they exist.
"""

from __future__ import annotations

import dataclasses
import doctest
import importlib
import inspect
import pkgutil
import re
import sys
import textwrap
import tomllib
import types
from pathlib import Path

import pytest

import trainss

SUMMARY_LIMIT = 64
_SECTION = re.compile(r"^(?P<title>[A-Z][A-Za-z ]+)\n-{3,}\s*$", re.MULTILINE)
# the command line's public surface is the commands, not helpers; the analyses are scripts (FIGURE, TITLE, run)
_PRIVATE_SUBPACKAGES = ("trainss.cli", "trainss.harness.analyses")


def _defined_in(obj, prefix: str) -> bool:
    return (getattr(obj, "__module__", None) or "").split(".")[0] == prefix


def _public_names(module: types.ModuleType) -> list[str]:
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in vars(module) if not n.startswith("_")]
    return list(names)


def public_objects(package: types.ModuleType) -> dict[str, object]:
    """Public functions, classes and their methods, by qualified name.

    The public names are those of the package namespace (its ``__all__``
    where it has one) and the ``__all__`` of each of its modules; only objects
    defined in the package count (re-exports of numpy etc. do not).
    """
    root = package.__name__
    modules = [package]
    for info in pkgutil.walk_packages(package.__path__, prefix=f"{root}."):
        if any(info.name == p or info.name.startswith(p + ".") for p in _PRIVATE_SUBPACKAGES):
            continue
        if info.name.rsplit(".", 1)[-1].startswith("_"):
            continue
        modules.append(importlib.import_module(info.name))
    found: dict[str, object] = {}
    seen: set[int] = set()
    for module in modules:
        for name in _public_names(module):
            obj = getattr(module, name, None)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not _defined_in(obj, root.split(".")[0]):
                continue
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            found[f"{obj.__module__}.{obj.__qualname__}"] = obj
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    if isinstance(member, (staticmethod, classmethod)):
                        member = member.__func__
                    if inspect.isfunction(member):
                        found[f"{obj.__module__}.{obj.__qualname__}.{attr}"] = member
    return dict(sorted(found.items()))


def example_problem(obj) -> str | None:
    """Why obj's docstring has no numpydoc Examples section with a doctest."""
    doc = inspect.getdoc(obj)
    if not doc or not doc.strip():
        return "no docstring"
    sections = list(_SECTION.finditer(doc))
    examples = [i for i, m in enumerate(sections) if m.group("title") == "Examples"]
    if not examples:
        return "no 'Examples' section"
    start = sections[examples[0]].end()
    stop = sections[examples[0] + 1].start() if examples[0] + 1 < len(sections) else len(doc)
    if not doctest.DocTestParser().get_examples(doc[start:stop]):
        return "'Examples' section has no >>> example"
    return None


def summary_problem(obj) -> str | None:
    """Why obj's one-line summary breaks the numpydoc/STYLE rule (< 64 characters)."""
    doc = inspect.getdoc(obj)
    if not doc or not doc.strip():
        return "no docstring"
    summary = doc.strip().splitlines()[0]
    if len(summary) >= SUMMARY_LIMIT:
        return f"one-line summary has {len(summary)} characters (limit {SUMMARY_LIMIT - 1})"
    return None


_ENTRY = re.compile(r"^(?P<names>\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)\s*(?::.*)?$")
_PARAMETER_SECTIONS = ("Parameters", "Other Parameters")


def documented_parameters(obj, titles: tuple[str, ...] = _PARAMETER_SECTIONS) -> dict[str, bool]:
    """Names entered in the docstring's sections ``titles``, and whether each has a description.

    A numpydoc entry is a line at the section's indentation, ``name : type``
    or ``name1, name2 : type`` (``*args``, ``**kwargs`` with their stars),
    followed by its indented description.
    """
    doc = inspect.getdoc(obj) or ""
    sections = list(_SECTION.finditer(doc))
    found: dict[str, bool] = {}
    for i, match in enumerate(sections):
        if match.group("title") not in titles:
            continue
        stop = sections[i + 1].start() if i + 1 < len(sections) else len(doc)
        lines = doc[match.end():stop].strip("\n").splitlines()
        for j, line in enumerate(lines):
            entry = _ENTRY.match(line) if line and not line[0].isspace() else None
            if entry:
                described = j + 1 < len(lines) and lines[j + 1][:1].isspace() and bool(lines[j + 1].strip())
                for name in re.split(r"\s*,\s*", entry.group("names")):
                    found[name] = described
    return found


def expected_parameters(obj) -> tuple[list[str], tuple[str, ...]]:
    """What obj's docstring must document, and in which sections.

    A function or method: every parameter of its signature but ``self`` and
    ``cls`` (keyword-only ones too; ``*args`` and ``**kwargs`` with their
    stars). A dataclass: every public field, in ``Attributes`` or
    ``Parameters``. Another class: the parameters of its own ``__init__``.
    """
    if inspect.isclass(obj):
        if dataclasses.is_dataclass(obj):
            return ([f.name for f in dataclasses.fields(obj) if not f.name.startswith("_")],
                    ("Attributes",) + _PARAMETER_SECTIONS)
        if "__init__" not in vars(obj):
            return [], _PARAMETER_SECTIONS
        obj = obj.__init__
    stars = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}
    names = [stars.get(p.kind, "") + p.name for p in inspect.signature(obj).parameters.values()
             if p.name not in ("self", "cls")]
    return names, _PARAMETER_SECTIONS


def parameter_problem(obj) -> str | None:
    """Which parameters obj's docstring leaves out, or enters without a description."""
    names, titles = expected_parameters(obj)
    documented = documented_parameters(obj, titles)
    missing = [n for n in names if n not in documented]
    bare = [n for n in names if documented.get(n) is False]
    problems = ([f"parameter(s) {missing} not documented in {' or '.join(titles)}"] if missing else []) \
        + ([f"parameter(s) {bare} have no description"] if bare else [])
    return "; ".join(problems) or None


PUBLIC = public_objects(trainss)


def test_public_api_is_found():
    # a guard against the walk silently finding nothing: the foundation's main names are there
    names = set(PUBLIC)
    for expected in ("trainss.parameters.TrainParameters", "trainss.model.assemble",
                     "trainss.parameter_sets.preset", "trainss.harness.reproduce.reproduce",
                     "trainss.harness.reproduce.Reproduction.to_dict"):
        assert expected in names
    assert not any(".cli." in name for name in names)


def assert_has_example(name: str, obj) -> None:
    problem = example_problem(obj)
    assert problem is None, f"{name}: {problem}"


@pytest.mark.parametrize("name", list(PUBLIC))
def test_public_name_has_numpydoc_example(name):
    assert_has_example(name, PUBLIC[name])


@pytest.mark.parametrize("name", list(PUBLIC))
def test_public_name_has_short_summary(name):
    problem = summary_problem(PUBLIC[name])
    assert problem is None, f"{name}: {problem}"


@pytest.mark.parametrize("name", list(PUBLIC))
def test_public_name_documents_every_parameter(name):
    problem = parameter_problem(PUBLIC[name])
    assert problem is None, f"{name}: {problem}"


def test_parameter_checker_finds_each_gap():
    import dataclasses as dc

    def good(a, b, *rest, c=1, **options):
        """Summary.

        Parameters
        ----------
        a, b : float
            Two numbers, m.
        *rest
            More numbers, m.
        c : int
            A count.
        **options
            Keyword arguments of something.
        """

    def no_stars(a, **options):
        """Summary.

        Parameters
        ----------
        a : float
            A number.
        options : dict
            Without its stars.
        """

    def keyword_only_left_out(a, *, scale=1.0):
        """Summary.

        Parameters
        ----------
        a : float
            A number.
        """

    def bare(a):
        """Summary.

        Parameters
        ----------
        a : float
        """

    @dc.dataclass(frozen=True)
    class Result:
        """A result.

        Attributes
        ----------
        x : float
            Position, m.
        """

        x: float
        y: float
        _cache: dict = dc.field(default_factory=dict)

    assert parameter_problem(good) is None
    assert parameter_problem(no_stars) == "parameter(s) ['**options'] not documented in Parameters or Other Parameters"
    assert parameter_problem(keyword_only_left_out) == \
        "parameter(s) ['scale'] not documented in Parameters or Other Parameters"
    assert parameter_problem(bare) == "parameter(s) ['a'] have no description"
    assert parameter_problem(Result) == \
        "parameter(s) ['y'] not documented in Attributes or Parameters or Other Parameters"


FAKE_SOURCE = '''
"""A fake module: one good function, and each way of missing the example."""
__all__ = ["good", "no_docstring", "no_examples", "empty_examples", "Thing", "long_summary"]

def good(x):
    """Double x.

    Examples
    --------
    >>> good(2)
    4
    """
    return 2 * x

def no_docstring(x):
    return x

def no_examples(x):
    """Return x.

    Parameters
    ----------
    x : float
        A number.
    """
    return x

def empty_examples(x):
    """Return x.

    Examples
    --------
    Call it with a number.

    Notes
    -----
    >>> this_is_in_notes()
    """
    return x

def long_summary(x):
    """Return x, unchanged, after a summary line that is far too long to read.

    Examples
    --------
    >>> long_summary(1)
    1
    """
    return x

class Thing:
    """A thing.

    Examples
    --------
    >>> Thing().size()
    1
    """

    def size(self):
        """One.

        Examples
        --------
        >>> Thing().size()
        1
        """
        return 1

    def undocumented(self):
        return 2

    @staticmethod
    def make():
        """A Thing, without an example."""
        return Thing()

    @property
    def area(self):
        return 1.0

    def _private(self):
        return 3
'''


@pytest.fixture
def fake_package(tmp_path, monkeypatch):
    name = "fake_docs_pkg"
    (tmp_path / name).mkdir()
    (tmp_path / name / "__init__.py").write_text("from .mod import *\n")
    (tmp_path / name / "mod.py").write_text(textwrap.dedent(FAKE_SOURCE))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield importlib.import_module(name)
    for key in [k for k in sys.modules if k == name or k.startswith(name + ".")]:
        del sys.modules[key]


def test_checker_fails_on_missing_examples(fake_package):
    found = public_objects(fake_package)
    short = {name: name.removeprefix("fake_docs_pkg.mod.") for name in found}
    bad = {short[name]: example_problem(obj) for name, obj in found.items() if example_problem(obj)}
    long = {short[name]: summary_problem(obj) for name, obj in found.items() if summary_problem(obj)}
    assert set(found) == {f"fake_docs_pkg.mod.{n}" for n in (
        "good", "no_docstring", "no_examples", "empty_examples", "long_summary",
        "Thing", "Thing.size", "Thing.undocumented", "Thing.make")}
    assert bad == {
        "no_docstring": "no docstring",
        "no_examples": "no 'Examples' section",
        "empty_examples": "'Examples' section has no >>> example",
        "Thing.undocumented": "no docstring",
        "Thing.make": "no 'Examples' section",
    }
    assert long == {
        "no_docstring": "no docstring",
        "long_summary": "one-line summary has 71 characters (limit 63)",
        "Thing.undocumented": "no docstring",
    }
    # and the test itself fails for such a name
    assert_has_example("good", found["fake_docs_pkg.mod.good"])
    with pytest.raises(AssertionError, match="no_examples: no 'Examples' section"):
        assert_has_example("no_examples", found["fake_docs_pkg.mod.no_examples"])


def test_doctests_run_in_the_suite():
    config = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    options = config["tool"]["pytest"]["ini_options"]
    assert "--doctest-modules" in options["addopts"].split()
    assert "trainss" in options["testpaths"]


README = Path(__file__).parents[1] / "README.md"


@pytest.mark.slow
def test_readme_python_example_runs_and_prints_what_it_says(capsys):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "README has no python example"
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
        plt.close("all")
        # "#> " lines are the output the block prints
        expected = [line[3:] for line in code.splitlines() if line.startswith("#> ")]
        assert capsys.readouterr().out.splitlines() == expected


@pytest.mark.slow
def test_readme_cli_examples_run(capsys, tmp_path):
    from trainss.cli import build_parser, main

    rows = re.findall(r"^\| `([a-z-]+)` \|.*\| `trainss ([^`]+)` \|$", README.read_text(), re.M)
    assert len(rows) >= 2
    parser = build_parser()
    for name, example in rows:
        assert parser.parse_args(example.split()).command == name
        words = example.split()
        if "--out" in words:  # write into the test's directory, not the working tree
            at = words.index("--out") + 1
            words[at] = str(tmp_path / Path(words[at]).name)
        if name == "stability-map":
            words += ["--scheduler", "serial", "--no-progress"]
        if name != "reproduce":  # its example runs real analyses: tests/test_reproduce.py covers it
            assert main(words) == 0, example
            assert capsys.readouterr().out.strip(), example
