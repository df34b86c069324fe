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
import contextlib
import hashlib
import importlib
import importlib.util
import json
import math
import os
import pkgutil
import shutil
import sys
import time
import traceback
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from importlib.machinery import ModuleSpec
from pathlib import Path

from .._checkpoints import OutputLock, atomic_write, pid_alive, remove_stale_temporaries, temporary_path
from .._processes import (
    exit_with_parent,
    fresh_context,
    single_threaded_children,
    terminate_as_interrupt,
    terminate_workers,
    worker_deaths,
)
from ..errors import InputError
from ._report_pages import (  # the constants: still importable here
    NOTES_PATH as NOTES_PATH,
    UNEXPLAINED as UNEXPLAINED,
    html_page,
    markdown_page,
    verdict_counts,
)
from .report import KINDS, PAPER_NOTES, VERDICTS, Check, run_analysis

__all__ = ["Analysis", "AnalysisRun", "Reproduction", "find_analyses", "reproduce", "KNOWN_LIMITS", "AGREEMENTS"]


DEFAULT_PACKAGE = "trainss.harness.analyses"
AGREEMENTS = tuple(verdict for kind in KINDS for verdict in VERDICTS[kind]) + ("failed",)
"""Every verdict a row can have, by kind, then "failed" (an analysis that did not run)."""

KNOWN_LIMITS: tuple[tuple[str, str], ...] = tuple(
    (note.title, f"{note.summary} ({note.link})") for note in PAPER_NOTES.values() if note.known_limit)
"""(title, gist) of the model's known limits; the full text is in ``docs/paper-notes.md``."""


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
        if self.error is not None:  # failed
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
        return verdict_counts(self.rows())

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
        value: ast.expr | None
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
        elif isinstance(node, ast.AnnAssign):
            target, value = node.target, node.value
        else:
            continue
        if (isinstance(target, ast.Name) and target.id in ("FIGURE", "TITLE")
                and isinstance(value, ast.Constant) and isinstance(value.value, str)):
            declared[target.id] = value.value
    return declared


def _source(name: str, spec: ModuleSpec | None) -> Path:
    """The source file of a module found on the path."""
    if spec is None or spec.origin is None:
        raise FileNotFoundError(f"{name} has no source file")
    return Path(spec.origin)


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
            declared = _declared(_source(name, spec))
        except (SyntaxError, UnicodeDecodeError, OSError):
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
            returned = run_analysis(module.run, Path(staging), fast=fast)
        checks = tuple(returned) if returned is not None else ()  # None, as (), is "returned no checks"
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


def _protocol_problem(analysis: Analysis, checks: Sequence[Check], staging: Path) -> str | None:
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
             owned: _Owned) -> tuple[tuple[str, ...], str | None]:
    """Move the files an analysis wrote into out_dir (no silent overwrites, none of a file not ours)."""
    names = sorted(p.name for p in staging.iterdir() if p.is_file())
    clashes = [name for name in names if name in taken]
    if clashes:
        return (), (f"protocol error: {module} writes {', '.join(clashes)}, already written by "
                    f"{', '.join(sorted({taken[n] for n in clashes}))}")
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
    taken: dict[str, str] = dict.fromkeys(_REPORTS, "trainss.reproduce")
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
    for path, text in ((rep.report_md, markdown_page(rep)), (rep.report_html, html_page(rep)),
                       (rep.report_json, json.dumps(rep.to_dict(), indent=2) + "\n")):
        data = text.encode("utf-8")
        owned.record(path.name, data)
        atomic_write(path, data)
    return rep
