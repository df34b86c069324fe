"""Run every analysis of the paper and write the side-by-side report.

An analysis is a module of the ``trainss.harness.analyses`` package that
defines ``FIGURE``, ``TITLE`` and ``run(out_dir) -> list[Check]`` (see
`trainss.harness.report`). `reproduce` runs the
selected ones and writes their PNGs, ``report.md``, a self-contained
``report.html`` (images embedded) and ``report.json`` (the rows).

The output directory is written as a stability map's output is: a lock
(``report.lock``) keeps a second run out while one runs; every file is
written to a temporary and renamed into place (never half a file, never
through a symbolic link); ``.trainss-reproduce.json`` lists the files trainss
wrote with their SHA-256, and a file of the directory that trainss did not
write (or that changed since) is never replaced: the run is refused before
any work. SIGTERM stops the run as Ctrl-C does: the workers are stopped and
the staging directory removed.
"""

from __future__ import annotations

import ast
import base64
import contextlib
import hashlib
import html
import importlib
import importlib.util
import json
import math
import pkgutil
import re
import shutil
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from .. import __version__
from .._checkpoints import OutputLock, atomic_write, pid_alive, remove_stale_temporaries, temporary_path
from .._processes import (exit_with_parent, fresh_context, single_threaded_children, terminate_as_interrupt,
                          terminate_workers, worker_deaths)
from ..errors import InputError
from .report import KINDS, NOTES_DOC, PAPER_NOTES, VERDICTS, Check, run_analysis, slug

__all__ = ["Analysis", "AnalysisRun", "Reproduction", "find_analyses", "reproduce", "KNOWN_LIMITS", "AGREEMENTS"]

DEFAULT_PACKAGE = "trainss.harness.analyses"
AGREEMENTS = tuple(verdict for kind in KINDS for verdict in VERDICTS[kind]) + ("failed",)
"""Every verdict a row can have, by kind, then "failed" (an analysis that did not run)."""

KNOWN_LIMITS: tuple[tuple[str, str], ...] = tuple(
    (note.title, f"{note.summary} ({note.link})") for note in PAPER_NOTES.values() if note.known_limit)
"""(title, gist) of the model's known limits; the full text is in ``docs/paper-notes.md``."""

NOTES_PATH = Path(__file__).resolve().parents[2] / NOTES_DOC
"""Where the report reads the notes' full text (a source checkout); absent, it lists their gists."""


@dataclass(frozen=True)
class Analysis:
    """One analysis module: its id, title and module name.

    Attributes
    ----------
    figure : str
        The analysis id (``FIGURE``), e.g. ``"fig08"``: the report rows' figure.
    title : str
        Its title (``TITLE``).
    module : str
        The module's import name.
    import_error : str or None
        The traceback when the module failed to import (it becomes a failed
        row); None otherwise.

    Examples
    --------
    >>> from trainss.harness.reproduce import Analysis
    >>> Analysis("fig08", "Coalescence speeds", "trainss.harness.analyses.fig08_coalescence").figure
    'fig08'
    """

    figure: str
    title: str
    module: str
    import_error: str | None = None


@dataclass(frozen=True)
class AnalysisRun:
    """What one analysis produced: checks, files, time, error.

    ``error`` is the traceback text when the analysis failed (its checks are
    then empty and its files discarded).

    Attributes
    ----------
    analysis : Analysis
        The analysis that ran.
    checks : tuple of trainss.harness.report.Check
        Its report rows.
    files : tuple of str
        The files it wrote, relative to the output directory.
    seconds : float
        Its wall time, s.
    error : str or None
        As above; None when it succeeded.

    Examples
    --------
    >>> from trainss.harness.reproduce import Analysis, AnalysisRun
    >>> run = AnalysisRun(Analysis("fig99", "A study", "m"), (), (), 0.5, "ValueError: x")
    >>> run.failed
    True
    """

    analysis: Analysis
    checks: tuple[Check, ...]
    files: tuple[str, ...]
    seconds: float
    error: str | None = None

    @property
    def failed(self) -> bool:
        """True when the analysis raised or broke the protocol."""
        return self.error is not None

    def rows(self) -> list[dict]:
        """Report rows of this analysis (one failed row if it failed).

        Examples
        --------
        >>> from trainss.harness.report import Check
        >>> from trainss.harness.reproduce import Analysis, AnalysisRun
        >>> run = AnalysisRun(Analysis("fig99", "A study", "m"),
        ...                   (Check("fig99", "f", 1.0, 1.001, "Hz", rtol=0.01),), ("fig99.png",), 0.1)
        >>> [(r["figure"], r["agreement"]) for r in run.rows()]
        [('fig99', 'yes')]
        """
        if self.failed:
            last = self.error.strip().splitlines()[-1] if self.error.strip() else "failed"
            return [{"figure": self.analysis.figure, "quantity": f"running {self.analysis.module}",
                     "paper": None, "value": None, "unit": "", "rtol": None,
                     "relative_difference": None, "agreement": "failed", "note": last, "kind": "failed",
                     "atol": None, "reference": None, "tolerance": None, "criterion": "", "see": "",
                     "warning": ""}]
        return [_json_ready(check.to_dict()) for check in self.checks]


@dataclass(frozen=True)
class Reproduction:
    """The result of `reproduce`: rows, figures and report files.

    Attributes
    ----------
    out_dir : pathlib.Path
        The output directory (figures and report files).
    runs : tuple of AnalysisRun
        One run per analysis, in report order.
    report_md, report_html, report_json : pathlib.Path
        The report in Markdown, HTML and JSON.
    seconds : float
        Wall time of the whole reproduction, s.

    Examples
    --------
    >>> from pathlib import Path
    >>> from trainss.harness.reproduce import Reproduction
    >>> r = Reproduction(Path("out"), (), Path("out/report.md"), Path("out/report.html"),
    ...                  Path("out/report.json"), 0.0)
    >>> r.ok, r.counts()["yes"]
    (True, 0)
    """

    out_dir: Path
    runs: tuple[AnalysisRun, ...]
    report_md: Path
    report_html: Path
    report_json: Path
    seconds: float

    @property
    def checks(self) -> tuple[Check, ...]:
        """Every check of every analysis that ran."""
        return tuple(check for run in self.runs for check in run.checks)

    @property
    def figures(self) -> tuple[Path, ...]:
        """The PNG files written into ``out_dir``."""
        return tuple(self.out_dir / name for run in self.runs for name in run.files
                     if name.endswith(".png"))

    @property
    def failed(self) -> tuple[AnalysisRun, ...]:
        """The analyses that failed."""
        return tuple(run for run in self.runs if run.failed)

    @property
    def ok(self) -> bool:
        """True when every selected analysis ran."""
        return not self.failed

    def rows(self) -> list[dict]:
        """All report rows, in the order of the analyses.

        Examples
        --------
        >>> from pathlib import Path
        >>> from trainss.harness.reproduce import Reproduction
        >>> Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 0.0).rows()
        []
        """
        return [row for run in self.runs for row in run.rows()]

    def counts(self) -> dict[str, int]:
        """Number of rows per verdict (`AGREEMENTS`), "failed" last.

        Returns
        -------
        dict

        Examples
        --------
        >>> from pathlib import Path
        >>> from trainss.harness.reproduce import Reproduction
        >>> counts = Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 0.0).counts()
        >>> list(counts)[:4], counts["failed"]
        (['yes', 'no', 'agrees', 'contradicts'], 0)
        """
        rows = self.rows()
        return {verdict: sum(row["agreement"] == verdict for row in rows) for verdict in AGREEMENTS}

    def counts_by_kind(self) -> dict[str, dict[str, int]]:
        """Number of rows per kind and verdict (and failed analyses).

        Returns
        -------
        dict
            ``{kind: {verdict: n}}`` for every kind of `trainss.harness.report.KINDS`.

        Examples
        --------
        >>> from pathlib import Path
        >>> from trainss.harness.reproduce import Reproduction
        >>> Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 0.0).counts_by_kind()["verification"]
        {'pass': 0, 'fail': 0}
        """
        return _counts_by_kind(self.rows())

    def to_dict(self) -> dict:
        """JSON-ready rows, analyses, counts, limits and file paths.

        Returns
        -------
        dict

        Examples
        --------
        >>> from pathlib import Path
        >>> from trainss.harness.reproduce import Reproduction
        >>> d = Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 1.5).to_dict()
        >>> sorted(d)
        ['analyses', 'counts', 'counts_by_kind', 'known_limits', 'ok', 'reports', 'rows', 'seconds']
        """
        return {
            "ok": self.ok,
            "seconds": self.seconds,
            "counts": self.counts(),
            "counts_by_kind": self.counts_by_kind(),
            "rows": self.rows(),
            "analyses": [{"figure": run.analysis.figure, "title": run.analysis.title,
                          "module": run.analysis.module, "seconds": run.seconds,
                          "files": list(run.files), "error": run.error} for run in self.runs],
            "known_limits": [{"title": title, "text": text} for title, text in KNOWN_LIMITS],
            "reports": {"markdown": str(self.report_md), "html": str(self.report_html),
                        "json": str(self.report_json)},
        }


def _counts_by_kind(rows: list[dict]) -> dict[str, dict[str, int]]:
    counts = {kind: {verdict: 0 for verdict in VERDICTS[kind]} for kind in KINDS}
    counts["failed"] = {"failed": 0}
    for row in rows:
        counts[row["kind"]][row["agreement"]] += 1
    return counts


def _json_ready(obj):
    """Plain Python values; non-finite floats become None."""
    if isinstance(obj, dict):
        return {key: _json_ready(value) for key, value in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_ready(value) for value in obj]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalars
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _order(module_name: str) -> tuple[int, str]:
    """Figures first, then the stability studies, then the design study."""
    short = module_name.rsplit(".", 1)[-1]
    rank = next((i for i, prefix in enumerate(("fig", "stab", "design")) if short.startswith(prefix)), 3)
    return rank, short


def _declared(path: Path) -> dict[str, str | bool]:
    """FIGURE, TITLE (string literals) and whether ``run`` is defined, read without importing."""
    declared: dict[str, str | bool] = {}
    for node in ast.parse(path.read_text(encoding="utf-8"), filename=str(path)).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == "run":
            declared["run"] = True
        target = node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 else \
            node.target if isinstance(node, ast.AnnAssign) else None
        if (isinstance(target, ast.Name) and target.id in ("FIGURE", "TITLE")
                and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)):
            declared[target.id] = node.value.value
    return declared


def find_analyses(package: str = DEFAULT_PACKAGE) -> list[Analysis]:
    """The analysis modules of a package, in report order.

    ``FIGURE`` and ``TITLE`` are read from the source without importing it, so
    a module that fails to import still becomes a failed row under its own id
    (one that cannot even be parsed is listed under its module name).

    Parameters
    ----------
    package : str
        Import name of the package whose modules are the analyses (default
        ``"trainss.harness.analyses"``).

    Examples
    --------
    >>> from trainss.harness.reproduce import find_analyses
    >>> all(a.module.startswith("trainss.harness.analyses.") for a in find_analyses())
    True
    """
    pkg = importlib.import_module(package)
    found = []
    infos = {f"{package}.{info.name}": info for info in pkgutil.iter_modules(pkg.__path__)
             if not info.name.startswith("_")}
    for name in sorted(infos, key=_order):
        short = name.rsplit(".", 1)[-1]
        spec = importlib.util.find_spec(name)
        try:
            declared = _declared(Path(spec.origin))
        except (SyntaxError, UnicodeDecodeError, OSError, TypeError):
            found.append(Analysis(short, short, name, import_error=traceback.format_exc()))
            continue
        if "run" not in declared and "FIGURE" not in declared:
            continue  # a helper module of the package, not an analysis
        if "FIGURE" in declared:
            found.append(Analysis(str(declared["FIGURE"]), str(declared.get("TITLE", short)), name))
            continue
        try:  # FIGURE is computed: import the module to read it
            module = importlib.import_module(name)
        except Exception:  # a broken analysis must become a failed row, not stop the run
            found.append(Analysis(short, short, name, import_error=traceback.format_exc()))
            continue
        found.append(Analysis(str(getattr(module, "FIGURE", short)), str(getattr(module, "TITLE", short)),
                              name))
    return found


def _select(available: list[Analysis], only: Iterable[str] | str | None) -> list[Analysis]:
    if only is None:
        return available
    wanted = [item.strip() for item in (only.split(",") if isinstance(only, str) else only)]
    wanted = [item for item in wanted if item]
    if not wanted:
        raise InputError("only = [] selects nothing; allowed: a comma-separated list of "
                         + ", ".join(sorted({a.figure for a in available})))
    known = {a.figure for a in available} | {a.module.rsplit(".", 1)[-1] for a in available}
    unknown = [item for item in wanted if item not in known]
    if unknown:
        valid = ", ".join(sorted({a.figure for a in available})) or "(none found)"
        raise InputError(f"only = {','.join(unknown)!r} names no analysis; valid ids: {valid}")
    return [a for a in available if a.figure in wanted or a.module.rsplit(".", 1)[-1] in wanted]


def _run_analysis(analysis: Analysis, staging: str,
                  fast: bool = False) -> tuple[tuple[Check, ...], str | None, float]:
    """Run one analysis into ``staging``; never raises (worker-process safe)."""
    start = time.perf_counter()
    if analysis.import_error is not None:
        return (), analysis.import_error, 0.0
    try:
        module = importlib.import_module(analysis.module)
        with contextlib.redirect_stdout(sys.stderr):  # keep stdout for the caller's own output (--json)
            checks = run_analysis(module.run, Path(staging), fast=fast)
        checks = tuple(checks) if checks is not None else None
        problem = _protocol_problem(analysis, checks, Path(staging))
        error = None if problem is None else f"protocol error: {problem}"
    except Exception:
        checks, error = (), traceback.format_exc()
    finally:
        if "matplotlib.pyplot" in sys.modules:  # figures an analysis left open through pyplot
            sys.modules["matplotlib.pyplot"].close("all")
    return (checks if error is None else ()), error, time.perf_counter() - start


def _worker_init(parent: int) -> None:
    """Worker processes end with their parent and draw off-screen (they never show a figure)."""
    exit_with_parent(parent)
    import matplotlib

    matplotlib.use("Agg")


def _protocol_problem(analysis: Analysis, checks, staging: Path) -> str | None:
    """Why an analysis's result breaks the protocol, or None."""
    if not checks:
        return f"run() of {analysis.module} returned no checks"
    for i, check in enumerate(checks):
        if not isinstance(check, Check):
            return f"item {i} returned by run() is a {type(check).__name__}, not a Check"
        for name in ("paper", "value", "reference"):
            value = _json_ready(getattr(check, name))
            if value is not None and not isinstance(value, (int, float, str)):
                return f"check {check.quantity!r} has {name} of type {type(value).__name__}"
    keys = [(check.figure, check.quantity) for check in checks]
    repeated = sorted({f"{f} {q!r}" for f, q in keys if keys.count((f, q)) > 1})
    if repeated:
        return "rows must be unique by figure and quantity; repeated: " + ", ".join(repeated)
    if not (staging / f"{analysis.figure}.png").is_file():
        return f"{analysis.module} wrote no {analysis.figure}.png"
    return None


def _collect(staging: Path, out_dir: Path, taken: dict[str, str], module: str,
             owned: "_Owned") -> tuple[tuple[str, ...], str | None]:
    """Move the files an analysis wrote into out_dir (no silent overwrites, none of a file not ours)."""
    names = sorted(p.name for p in staging.iterdir() if p.is_file())
    clashes = [name for name in names if name in taken]
    if clashes:
        return (), f"protocol error: {module} writes {', '.join(clashes)}, already written by " \
                   f"{', '.join(sorted({taken[n] for n in clashes}))}"
    foreign = [reason for reason in map(owned.refusal, names) if reason]
    if foreign:
        return (), f"{foreign[0]}; the analysis's files were not written"
    for name in names:
        owned.record(name, (staging / name).read_bytes())
        os.replace(staging / name, out_dir / name)  # a rename: replaces a name, never writes through it
        taken[name] = module
    return tuple(names), None


# ---- what the output directory holds of ours --------------------------------------------------
OWNED = ".trainss-reproduce.json"
"""The list of the files trainss wrote into an output directory, with their SHA-256."""
_STAGING_MARK = ".trainss-staging"


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class _Owned:
    """The files of ``out_dir`` that trainss wrote: listed in `OWNED` with the hash they have now.

    A directory written before that list existed is recognised by its ``report.json`` (our
    layout), which lists the files of its run.
    """

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self.hashes: dict[str, list[str]] = {}
        self.legacy: set[str] = set()
        try:
            record = json.loads((out_dir / OWNED).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            record = None
        if isinstance(record, dict) and record.get("program") == "trainss.reproduce" \
                and isinstance(record.get("files"), dict):
            self.hashes = {str(k): [str(h) for h in v] for k, v in record["files"].items() if isinstance(v, list)}
        elif not (out_dir / OWNED).exists():
            self.legacy = self._legacy_files()

    def _legacy_files(self) -> set[str]:
        path = self.out_dir / "report.json"
        try:
            if path.is_symlink():
                return set()
            data = json.loads(path.read_text(encoding="utf-8"))
            files = {name for run in data["analyses"] for name in run["files"]}
            reports = {Path(p).name for p in data["reports"].values()}
        except (OSError, ValueError, KeyError, TypeError):
            return set()
        if not {"rows", "counts", "known_limits"} <= set(data) or reports != set(_REPORTS):
            return set()
        return {str(name) for name in files | reports}

    def refusal(self, name: str) -> str | None:
        """Why ``out_dir/name`` must not be replaced, or None (absent, or ours and unchanged)."""
        path = self.out_dir / name
        if path.is_symlink():
            return f"{path} is a symbolic link, not a file trainss wrote; it is left as it is"
        if not path.exists():
            return None
        if not path.is_file():
            return f"{path} exists and is not a file; it is left as it is"
        if name in self.legacy:
            return None
        if name not in self.hashes:
            return f"{path} exists and was not written by trainss reproduce; it is left as it is"
        if _digest(path.read_bytes()) not in self.hashes[name]:
            return f"{path} was changed since trainss wrote it; it is left as it is"
        return None

    def record(self, name: str, data: bytes) -> None:
        """Accept ``data`` as the next content of ``name`` (its old content stays accepted until `save`)."""
        self.hashes.setdefault(name, [])
        self.hashes[name] = [h for h in self.hashes[name] if (self.out_dir / name).exists()] + [_digest(data)]
        self.save()

    def save(self, final: bool = False) -> None:
        """Write the list (``final``: only each file's present content)."""
        files = {}
        for name, hashes in self.hashes.items():
            path = self.out_dir / name
            if not path.is_file() or path.is_symlink():
                continue
            files[name] = [_digest(path.read_bytes())] if final else hashes
        atomic_write(self.out_dir / OWNED, (json.dumps({"program": "trainss.reproduce", "files": files},
                                                       indent=1, sort_keys=True) + "\n").encode())


def _remove_dead_stagings(out_dir: Path) -> None:
    """Staging directories of runs that were killed outright (SIGKILL): ours by their mark."""
    for path in out_dir.glob(".staging.*.tmp"):
        pid = path.name.split(".")[2]
        if path.is_dir() and not path.is_symlink() and (path / _STAGING_MARK).is_file() \
                and pid.isdigit() and int(pid) != os.getpid() and not pid_alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)


def _fmt(value, digits: int = 5) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _rel_text(row: dict) -> str:
    rel = row["relative_difference"]
    if rel is None:
        return "-"
    target = row["reference"] if row["kind"] == "verification" else row["paper"]
    if target == 0:  # the absolute difference is compared with the tolerance
        return f"{rel:+.3g} (abs.)"
    return f"{100 * rel:+.2f} %"


def _tolerance_text(row: dict) -> str:
    if row["criterion"]:
        return row["criterion"]
    if row["tolerance"] is None:
        return "-"
    return f"±{row['tolerance']:.3g} {row['unit']}".rstrip() + (f" (rel. {row['rtol']:g})" if row["rtol"] else "")


UNEXPLAINED = "UNEXPLAINED: the analysis gives no note for this disagreement"
_DISAGREEMENTS = ("no", "contradicts", "fail")


def _unexplained(row: dict) -> bool:
    return row["agreement"] in _DISAGREEMENTS and not str(row["note"]).strip()


@dataclass(frozen=True)
class _Cell:
    """One table cell; ``anchor`` links a note after the text, ``css`` colours it in HTML."""

    text: str
    css: str = ""
    anchor: str = ""
    warning: str = ""
    code: bool = False


def _note_cell(row: dict) -> _Cell:
    anchor = row["see"].partition("#")[2]
    return _Cell(UNEXPLAINED if _unexplained(row) else str(row["note"]), anchor=anchor,
                 warning=row["warning"])


def _verdict_cell(row: dict) -> _Cell:
    return _Cell(row["agreement"], css=row["agreement"].replace(" ", "-"))


def _num(text: str) -> _Cell:
    return _Cell(text, css="num")


_SECTIONS = (
    ("paper-quantitative", "The paper's numbers",
     "A number the paper prints beside trainss's. The tolerance is the paper's printed precision: half a "
     "unit of the last digit, one unit where the paper says the value is approximate (\"~ 104\"), or the "
     "stated reason; the verdict is \"yes\" when |trainss - paper| is within it.",
     ("figure", "quantity", "paper", "trainss", "unit", "rel. diff.", "tolerance", "verdict", "note"),
     lambda r: [_Cell(r["figure"]), _Cell(r["quantity"]), _num(_fmt(r["paper"])), _num(_fmt(r["value"])),
                _Cell(r["unit"]), _num(_rel_text(r)), _Cell(_tolerance_text(r)), _verdict_cell(r),
                _note_cell(r)]),
    ("paper-qualitative", "The paper's claims",
     "A claim in the paper's words, what trainss finds and the criterion that turns the evidence into a "
     "verdict: \"agrees\" or \"contradicts\".",
     ("figure", "quantity", "the paper says", "trainss finds", "unit", "criterion", "verdict", "note"),
     lambda r: [_Cell(r["figure"]), _Cell(r["quantity"]), _Cell(str(r["paper"])), _num(_fmt(r["value"])),
                _Cell(r["unit"]), _Cell(r["criterion"]), _verdict_cell(r), _note_cell(r)]),
    ("not-comparable", "Statements that cannot be tested",
     "Statements of the paper that no computation of this model can test, and why.",
     ("figure", "quantity", "the paper says", "why it cannot be tested"),
     lambda r: [_Cell(r["figure"]), _Cell(r["quantity"]), _Cell(str(r["paper"])), _note_cell(r)]),
    ("context", "Context: numbers the paper does not give",
     "Results of the model that the paper does not state (no verdict).",
     ("figure", "quantity", "trainss", "unit", "note"),
     lambda r: [_Cell(r["figure"]), _Cell(r["quantity"]), _num(_fmt(r["value"])), _Cell(r["unit"]),
                _note_cell(r)]),
    ("verification", "Verification: internal checks of trainss",
     "Checks of the software against an independent route (a closed form, a second solver, a file read "
     "back), with their tolerances. They are not comparisons with the paper.",
     ("figure", "quantity", "reference", "trainss", "unit", "rel. diff.", "tolerance", "verdict", "note"),
     lambda r: [_Cell(r["figure"]), _Cell(r["quantity"]), _num(_fmt(r["reference"])), _num(_fmt(r["value"])),
                _Cell(r["unit"]), _num(_rel_text(r)), _Cell(_tolerance_text(r)), _verdict_cell(r),
                _note_cell(r)]),
)

_DISAGREEMENT_COLUMNS = ("figure", "quantity", "kind", "paper", "trainss", "unit", "verdict", "note")


def _disagreement_cells(row: dict) -> list[_Cell]:
    target = row["reference"] if row["kind"] == "verification" else row["paper"]
    return [_Cell(row["figure"]), _Cell(row["quantity"]), _Cell(row["kind"]), _Cell(_fmt(target)),
            _num(_fmt(row["value"])), _Cell(row["unit"]), _verdict_cell(row), _note_cell(row)]


_OVERVIEW = ("id", "title", "time", "numbers yes/no", "claims agree/contradict", "verification pass/fail",
             "context", "not comparable", "status")


def _overview_cells(run: AnalysisRun) -> list[_Cell]:
    counts = _counts_by_kind(run.rows())
    pair = lambda kind: "/".join(str(n) for n in counts[kind].values())  # noqa: E731
    status = _Cell("FAILED: " + run.rows()[0]["note"], css="failed") if run.failed else _Cell("ran")
    return [_Cell(run.analysis.figure, code=True), _Cell(run.analysis.title), _num(f"{run.seconds:.1f} s"),
            _num(pair("paper-quantitative")), _num(pair("paper-qualitative")), _num(pair("verification")),
            _num(pair("context")), _num(pair("not-comparable")), status]


def _summary_line(rep: Reproduction) -> str:
    counts = rep.counts_by_kind()
    rows = rep.rows()
    parts = []
    for kind in KINDS:
        total = sum(counts[kind].values())
        detail = ", ".join(f"{n} {verdict}" for verdict, n in counts[kind].items())
        parts.append(f"{total} {kind}" + (f" ({detail})" if len(counts[kind]) > 1 else ""))
    parts.append(f"{counts['failed']['failed']} failed")
    unexplained = sum(map(_unexplained, rows))
    return (f"trainss {__version__}: {len(rep.runs)} analyses, {len(rows)} rows: " + "; ".join(parts)
            + (f"; {unexplained} disagreement{'s' * (unexplained > 1)} without a note" if unexplained else "")
            + f". {rep.seconds:.1f} s wall time.")


def _note_sections() -> dict[str, str]:
    """Markdown body of each section of docs/paper-notes.md by anchor ({} without the file)."""
    if not NOTES_PATH.is_file():
        return {}
    sections: dict[str, list[str]] = {}
    current = None
    for line in NOTES_PATH.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            current = slug(line[3:])
            sections[current] = []
        elif current is not None:
            sections[current].append(line)
    return {anchor: "\n".join(lines).strip() for anchor, lines in sections.items()}


_NOTES_INTRO = (f"The paper's inconsistencies, the model's reconstructions and its known limits, from "
                f"`{NOTES_DOC}` in the trainss repository.")


# ---- Markdown ---------------------------------------------------------------------------------
def _md_text(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _md_cell(cell: _Cell) -> str:
    text = f"`{_md_text(cell.text)}`" if cell.code else _md_text(cell.text)
    if cell.warning:
        text = f"**{_md_text(cell.warning)}** " + text
    if cell.anchor:
        text += f" ([{_md_text(PAPER_NOTES[cell.anchor].title)}](#{cell.anchor}))"
    return text


def _md_table(header: Sequence[str], rows: Iterable[list[_Cell]]) -> list[str]:
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(_md_cell(c) for c in cells) + " |" for cells in rows])


def _markdown(rep: Reproduction) -> str:
    rows = rep.rows()
    lines = ["# trainss reproduction of Sakuma, Paidoussis & Price (2008), Part 2", "", _summary_line(rep), ""]
    disagreements = [row for row in rows if row["agreement"] in _DISAGREEMENTS]
    lines += ["## Where trainss and the paper disagree", ""]
    lines += (_md_table(_DISAGREEMENT_COLUMNS, map(_disagreement_cells, disagreements)) if disagreements
              else ["None."])
    lines += ["", "## Analyses", ""] + _md_table(_OVERVIEW, map(_overview_cells, rep.runs))
    for kind, title, intro, header, cells in _SECTIONS:
        chosen = [row for row in rows if row["kind"] == kind]
        lines += ["", f"## {title}", "", intro, ""]
        lines += _md_table(header, map(cells, chosen)) if chosen else ["None."]
    lines += ["", "## Figures", ""]
    for run in rep.runs:
        a = run.analysis
        status = "FAILED" if run.failed else f"{len(run.checks)} rows"
        lines += [f"### {a.figure}: {a.title}", "", f"`{a.module}`, {run.seconds:.1f} s, {status}.", ""]
        if run.failed:
            lines += ["```", run.error.rstrip(), "```", ""]
        lines += [f"![{a.figure}]({name})" for name in run.files if name.endswith(".png")]
        lines.append("")
    lines += ["## Known limits of the model", ""]
    lines += [f"- **[{note.title}](#{note.anchor}).** {note.summary}" for note in PAPER_NOTES.values()
              if note.known_limit]
    bodies = _note_sections()
    lines += ["", "## Notes on the paper and the model", "", _NOTES_INTRO, ""]
    for note in PAPER_NOTES.values():
        lines += [f'<a id="{note.anchor}"></a>', "", f"### {note.title}", "",
                  bodies.get(note.anchor) or f"{note.summary} ({note.link})", ""]
    return "\n".join(lines) + "\n"


# ---- HTML -------------------------------------------------------------------------------------
_CSS = """body{font-family:sans-serif;margin:2em;max-width:90em}table{border-collapse:collapse}
td,th{border:1px solid #ccc;padding:3px 6px;vertical-align:top;font-size:90%}th{background:#eee}
td.yes,td.agrees,td.pass{background:#d8f5d8}td.no,td.contradicts,td.fail{background:#f8d8d8}
td.failed{background:#f08080}td.num{text-align:right;white-space:nowrap}b.warning{color:#a00}
img{max-width:100%}pre{background:#f4f4f4;padding:1em}"""


def _html_inline(text: str) -> str:
    """Escaped text with Markdown's `code`, **bold** and [links](#x)."""
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    out = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", out)
    return re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r"<a href='\2'>\1</a>", out)


def _html_blocks(markdown: str) -> str:
    """Paragraphs and bullet lists of a note's Markdown, as HTML."""
    parts = []
    for block in re.split(r"\n\s*\n", markdown.strip()):
        lines = block.splitlines()
        if all(line.lstrip().startswith("- ") or line.startswith("  ") for line in lines):
            items = re.split(r"\n(?=- )", block.strip())
            parts.append("<ul>" + "".join(f"<li>{_html_inline(' '.join(i[2:].split()))}</li>" for i in items)
                         + "</ul>")
        else:
            parts.append(f"<p>{_html_inline(' '.join(block.split()))}</p>")
    return "\n".join(parts)


def _html_cell(cell: _Cell) -> str:
    text = f"<code>{html.escape(cell.text)}</code>" if cell.code else html.escape(cell.text)
    if cell.warning:
        text = f"<b class='warning'>{html.escape(cell.warning)}</b> " + text
    if cell.anchor:
        text += f" (<a href='#{cell.anchor}'>{html.escape(PAPER_NOTES[cell.anchor].title)}</a>)"
    css = f" class='{cell.css}'" if cell.css else ""
    return f"<td{css}>{text}</td>"


def _html_table(ident: str, header: Sequence[str], rows: Iterable[list[_Cell]]) -> str:
    head = "<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in header) + "</tr>"
    body = ["<tr>" + "".join(map(_html_cell, cells)) + "</tr>" for cells in rows]
    return f"<table id='{ident}'>" + head + "".join(body) + "</table>"


def _html(rep: Reproduction) -> str:
    esc = html.escape
    rows = rep.rows()
    disagreements = [row for row in rows if row["agreement"] in _DISAGREEMENTS]
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             "<title>trainss reproduction</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>trainss reproduction of Sakuma, Pa&iuml;doussis &amp; Price (2008), Part 2</h1>",
             f"<p>{esc(_summary_line(rep))}</p>", "<h2>Where trainss and the paper disagree</h2>",
             _html_table("disagreements", _DISAGREEMENT_COLUMNS, map(_disagreement_cells, disagreements))
             if disagreements else "<p>None.</p>",
             "<h2>Analyses</h2>", _html_table("analyses", _OVERVIEW, map(_overview_cells, rep.runs))]
    for kind, title, intro, header, cells in _SECTIONS:
        chosen = [row for row in rows if row["kind"] == kind]
        parts += [f"<h2>{esc(title)}</h2>", f"<p>{esc(intro)}</p>",
                  _html_table(kind, header, map(cells, chosen)) if chosen else "<p>None.</p>"]
    parts.append("<h2>Figures</h2>")
    for run in rep.runs:
        a = run.analysis
        status = "FAILED" if run.failed else f"{len(run.checks)} rows"
        parts.append(f"<h3>{esc(a.figure)}: {esc(a.title)}</h3><p><code>{esc(a.module)}</code>, "
                     f"{run.seconds:.1f} s, {status}.</p>")
        if run.failed:
            parts.append(f"<pre>{esc(run.error)}</pre>")
        for name in run.files:
            if name.endswith(".png"):
                data = base64.b64encode((rep.out_dir / name).read_bytes()).decode("ascii")
                parts.append(f"<p><img alt='{esc(name)}' src='data:image/png;base64,{data}'></p>")
    parts.append("<h2>Known limits of the model</h2><ul>")
    parts += [f"<li><b><a href='#{note.anchor}'>{esc(note.title)}</a>.</b> {esc(note.summary)}</li>"
              for note in PAPER_NOTES.values() if note.known_limit]
    parts.append("</ul>")
    bodies = _note_sections()
    parts += ["<h2>Notes on the paper and the model</h2>", f"<p>{_html_inline(_NOTES_INTRO)}</p>"]
    for note in PAPER_NOTES.values():
        parts += [f"<h3 id='{note.anchor}'>{esc(note.title)}</h3>",
                  _html_blocks(bodies.get(note.anchor) or f"{note.summary} ({note.link})")]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _execute(selected: Sequence[Analysis], stage_root: Path, jobs: int, progress: bool, fast: bool):
    """Yield (analysis, checks, error, seconds, staging dir) as analyses finish."""
    from tqdm import tqdm

    stagings = {a.module: stage_root / a.module.rsplit(".", 1)[-1] for a in selected}
    for directory in stagings.values():
        directory.mkdir()
    bar = tqdm(total=len(selected), desc="reproduce", unit="analysis", disable=not progress)
    try:
        if jobs == 1:
            for a in selected:
                bar.set_postfix_str(a.figure)
                checks, error, seconds = _run_analysis(a, str(stagings[a.module]), fast)
                bar.update()
                yield a, checks, error, seconds, stagings[a.module]
            return
        with single_threaded_children():
            pool = ProcessPoolExecutor(max_workers=jobs, mp_context=fresh_context(), initializer=_worker_init,
                                       initargs=(os.getpid(),))
        try:
            futures = {pool.submit(_run_analysis, a, str(stagings[a.module]), fast): a for a in selected}
            for future in as_completed(futures):
                a = futures[future]
                try:
                    checks, error, seconds = future.result()
                except BrokenProcessPool:
                    checks, error, seconds = (), f"worker process died ({worker_deaths(pool)})", 0.0
                bar.set_postfix_str(a.figure)
                bar.update()
                yield a, checks, error, seconds, stagings[a.module]
        except BaseException:  # an interrupt (Ctrl-C, SIGTERM) or an error here: stop the workers now
            terminate_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    finally:
        bar.close()


def reproduce(out_dir: str | Path, only: Iterable[str] | str | None = None, progress: bool = True, *,
              jobs: int = 1, package: str = DEFAULT_PACKAGE, fast: bool = False) -> Reproduction:
    """Run the analyses and write the PNGs and the report.

    Parameters
    ----------
    out_dir : str or Path
        Directory for the PNGs, ``report.md``, ``report.html`` and
        ``report.json`` (created if missing).
    only : str or iterable of str, optional
        Analysis ids (``FIGURE``, e.g. ``"fig08,fig18"``) or module names to
        run; default all. Unknown ids raise `ValueError` before any work.
    progress : bool
        Show a tqdm progress bar on stderr.
    jobs : int
        Number of worker processes (1 runs everything in this process).
    package : str
        Package holding the analysis modules.
    fast : bool
        Ask every analysis that has a fast mode (``run(out_dir, fast=True)``)
        for coarser grids that leave every verdict unchanged (the test suite
        runs this way; the numbers of context rows may move).

    Returns
    -------
    Reproduction
        Rows, figures and report paths. A failing analysis is a "failed" row;
        check ``.ok``.

    Examples
    --------
    >>> import tempfile
    >>> from trainss.harness.reproduce import reproduce
    >>> reproduce(tempfile.mkdtemp(), only="no-such-figure")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: only = 'no-such-figure' names no analysis; valid ids: ...
    """
    out_dir = Path(out_dir)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs = {jobs!r} is out of range; allowed range: integers >= 1")
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"out_dir = {str(out_dir)!r} is a file; allowed: a directory (existing or new)")
    available = find_analyses(package)
    if not available:
        raise InputError(f"package = {package!r} holds no analysis modules; allowed: a package of "
                         "modules defining FIGURE, TITLE and run(out_dir)")
    selected = _select(available, only)
    start = time.perf_counter()
    _make_directory(out_dir)
    with OutputLock(out_dir, "trainss.reproduce", out_dir / "report.lock"), \
            terminate_as_interrupt(ReproductionTerminated):
        owned = _Owned(out_dir)
        refusals = [reason for reason in map(owned.refusal, _REPORTS + tuple(f"{a.figure}.png" for a in selected))
                    if reason]
        if refusals:
            raise InputError(f"out_dir: {refusals[0]} (trainss never replaces a file it did not write); move it "
                             "away or choose another output directory")
        remove_stale_temporaries(out_dir)
        _remove_dead_stagings(out_dir)
        rep = _reproduce_into(out_dir, selected, owned, jobs, progress, bool(fast), start)
        owned.save(final=True)
    return rep


_REPORTS = ("report.md", "report.html", "report.json")


class ReproductionTerminated(KeyboardInterrupt):
    """SIGTERM during `reproduce`: raised like Ctrl-C, so that the workers and the staging are cleaned up."""


def _make_directory(out_dir: Path) -> None:
    """Create ``out_dir`` (and its parents), or refuse with the reason: before any work."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"out_dir = {str(out_dir)!r} cannot be created or written "
                         f"({exc.strerror or type(exc).__name__}); allowed: a writable directory") from None


def _reproduce_into(out_dir: Path, selected: Sequence[Analysis], owned: _Owned, jobs: int, progress: bool,
                    fast: bool, start: float) -> Reproduction:
    stage_root = temporary_path(out_dir / "staging")
    stage_root.mkdir()
    (stage_root / _STAGING_MARK).write_text("trainss.reproduce\n")
    taken: dict[str, str] = {name: "trainss.reproduce" for name in _REPORTS}
    finished: dict[str, AnalysisRun] = {}
    try:
        outcomes = _execute(selected, stage_root, min(jobs, len(selected)), progress, fast)
        for a, checks, error, seconds, staging in outcomes:
            files: tuple[str, ...] = ()
            if error is None:
                files, error = _collect(staging, out_dir, taken, a.module, owned)
            finished[a.module] = AnalysisRun(a, checks if error is None else (), files, seconds, error)
    finally:
        shutil.rmtree(stage_root, ignore_errors=True)
    rep = Reproduction(out_dir, tuple(finished[a.module] for a in selected), out_dir / "report.md",
                       out_dir / "report.html", out_dir / "report.json", time.perf_counter() - start)
    for path, text in ((rep.report_md, _markdown(rep)), (rep.report_html, _html(rep)),
                       (rep.report_json, json.dumps(rep.to_dict(), indent=2) + "\n")):
        data = text.encode("utf-8")
        owned.record(path.name, data)
        atomic_write(path, data)
    return rep
