"""Run every analysis of the paper and write the side-by-side report.

An analysis is a module of the ``trainss.analyses`` package (the top-level
``analyses/`` directory) that defines ``FIGURE``, ``TITLE`` and
``run(out_dir) -> list[Check]`` (see `trainss.report`). `reproduce` runs the
selected ones and writes their PNGs, ``report.md``, a self-contained
``report.html`` (images embedded) and ``report.json`` (the rows).
"""

from __future__ import annotations

import ast
import base64
import contextlib
import html
import importlib
import importlib.util
import json
import math
import pkgutil
import shutil
import sys
import tempfile
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from .errors import InputError
from .report import Check

__all__ = ["Analysis", "AnalysisRun", "Reproduction", "find_analyses", "reproduce", "KNOWN_LIMITS"]

DEFAULT_PACKAGE = "trainss.analyses"
AGREEMENTS = ("yes", "no", "not comparable", "failed")

KNOWN_LIMITS: tuple[tuple[str, str], ...] = (
    ("Two reference stiffnesses k0",
     "Section 3 (Table 2) scales by k0 = k_b = 3.53e5 N/m (u = 5.0 is 102.3 m/s exactly). Section 2 "
     "(Table 1) and Section 3.5 (Table 3) use k0 = 1.0e4 N/m, which reproduces Fig. 8's dimensionless "
     "coalescence speeds, but then Section 2's footnote conversions (u = 50 -> 166 m/s, u = 90 -> "
     "300 m/s) are about 3.6 % low (k0 = 1e4 gives 172 and 310 m/s), and Figs. 3-5 fit yet another "
     "scaling (a heavier car, k_b/k0 of about 40). trainss carries k0 explicitly and compares in SI "
     "wherever the paper gives SI; Table 3's line 'U = 5.0 (= 102.3 m/s)' is copied from Table 2."),
    ("The lambda_E = 100 m case",
     "Section 3.5 places the resonance at V_E = c_ph,min (about 37 m/s), but the minimum phase velocity "
     "belongs to a wave of two car lengths (lambda = 50 m, k = pi per car), whereas Table 3 lists "
     "lambda_E = 100 m (k_E = pi/2 per car). A travelling force excites the free wave whose wavenumber "
     "(modulo 2pi per car) and frequency it matches, so for lambda_E = 100 m the model's resonance is "
     "near V_E = f(k = pi/2) x 100 m, about 70 m/s, and c_ph,min (35.3 m/s with Table 3 in air) is "
     "reached with lambda_E = 50 m; the fig17/fig18 rows give both wavelengths beside the paper's "
     "statement."),
    ("The 30 m phase-lag typo",
     "Section 3.3 says the front car leads by 2pi(2/3) for lambda_E = 30 m; the lag per car is "
     "2pi l_car/lambda_E = 2pi(25/30) = 2pi(5/6), which is also what the paper's own Fig. 14(b) shows "
     "(the rear car appears to lead by 1/6 cycle)."),
    ("Uncertain end-car terms",
     "Part 1's equations are not available. The interior-car terms are confirmed by Part 2, but the "
     "nose and tail inviscid terms (shape factors f_n, f_t), the base drag C_b and the form drag C_D "
     "are reconstructed (PART1.md section 4.1). Finite-train results that depend on them (flutter "
     "speeds, end-car mode shapes) are results of the reconstruction, not of the paper."),
    ("gamma = (epsilon - 1)/r_h",
     "The pressure-gradient correction to the C_T term is undefined in Part 2; trainss uses gamma = 0 "
     "(A'/A = 1). It does not change the dispersion relation or Fig. 8, but it moves the "
     "reconstructed finite-train flutter speed (u_cr about 65, 62.5 and 52 for gamma = 0, 0.25, 0.81, "
     "Table 1)."),
    ("c, the viscous damping without flow",
     "No value is printed anywhere; trainss uses c = 0 (an annular Stokes estimate gives about 0.02, "
     "against C_N u of about 0.3 at u = 50)."),
    ("Incompressible slender-body flow",
     "The fluid forces are Lighthill/Paidoussis slender-body forces of an incompressible potential "
     "flow with quasi-steady Taylor friction (C_N, C_T): no tunnel pressure waves or compressibility, "
     "no separated-flow or vortex dynamics beyond the prescribed travelling force, rigid cars, small "
     "linear motions and no wheel-rail (creep) dynamics."),
    ("The beta = 1 bands of Figs. 3-5",
     "In this model the Mode 1 band edges (pure translation at k = 0 and pi) cannot depend on beta, so "
     "the paper's beta = 1 bands (0.71-0.73 and 1.26-1.73 Hz) must come from slightly different data; "
     "the Table 1 values give 0.692-0.711 and 1.223-1.720 Hz."),
)


@dataclass(frozen=True)
class Analysis:
    """One analysis module: its id, title and module name.

    Examples
    --------
    >>> from trainss.reproduce import Analysis
    >>> Analysis("fig08", "Coalescence speeds", "trainss.analyses.fig08_coalescence").figure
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

    Examples
    --------
    >>> from trainss.reproduce import Analysis, AnalysisRun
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
        >>> from trainss.report import Check
        >>> from trainss.reproduce import Analysis, AnalysisRun
        >>> run = AnalysisRun(Analysis("fig99", "A study", "m"),
        ...                   (Check("fig99", "f", 1.0, 1.001, "Hz", rtol=0.01),), ("fig99.png",), 0.1)
        >>> [(r["figure"], r["agreement"]) for r in run.rows()]
        [('fig99', 'yes')]
        """
        if self.failed:
            last = self.error.strip().splitlines()[-1] if self.error.strip() else "failed"
            return [{"figure": self.analysis.figure, "quantity": f"running {self.analysis.module}",
                     "paper": None, "value": None, "unit": "", "rtol": None,
                     "relative_difference": None, "agreement": "failed", "note": last}]
        return [_json_ready(check.to_dict()) for check in self.checks]


@dataclass(frozen=True)
class Reproduction:
    """The result of `reproduce`: rows, figures and report files.

    Examples
    --------
    >>> from pathlib import Path
    >>> from trainss.reproduce import Reproduction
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
        >>> from trainss.reproduce import Reproduction
        >>> Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 0.0).rows()
        []
        """
        return [row for run in self.runs for row in run.rows()]

    def counts(self) -> dict[str, int]:
        """Number of rows per agreement (yes, no, not comparable, failed).

        Examples
        --------
        >>> from pathlib import Path
        >>> from trainss.reproduce import Reproduction
        >>> Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 0.0).counts()
        {'yes': 0, 'no': 0, 'not comparable': 0, 'failed': 0}
        """
        rows = self.rows()
        return {kind: sum(row["agreement"] == kind for row in rows) for kind in AGREEMENTS}

    def to_dict(self) -> dict:
        """JSON-ready rows, analyses, counts, limits and file paths.

        Examples
        --------
        >>> from pathlib import Path
        >>> from trainss.reproduce import Reproduction
        >>> d = Reproduction(Path("o"), (), Path("a"), Path("b"), Path("c"), 1.5).to_dict()
        >>> sorted(d)
        ['analyses', 'counts', 'known_limits', 'ok', 'reports', 'rows', 'seconds']
        """
        return {
            "ok": self.ok,
            "seconds": self.seconds,
            "counts": self.counts(),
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

    Examples
    --------
    >>> from trainss.reproduce import find_analyses
    >>> all(a.module.startswith("trainss.analyses.") for a in find_analyses())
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


def _run_analysis(analysis: Analysis, staging: str) -> tuple[tuple[Check, ...], str | None, float]:
    """Run one analysis into ``staging``; never raises (worker-process safe)."""
    start = time.perf_counter()
    if analysis.import_error is not None:
        return (), analysis.import_error, 0.0
    try:
        module = importlib.import_module(analysis.module)
        with contextlib.redirect_stdout(sys.stderr):  # keep stdout for the caller's own output (--json)
            checks = module.run(Path(staging))
        checks = tuple(checks) if checks is not None else None
        problem = _protocol_problem(analysis, checks, Path(staging))
        error = None if problem is None else f"protocol error: {problem}"
    except Exception:
        checks, error = (), traceback.format_exc()
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    return (checks if error is None else ()), error, time.perf_counter() - start


def _protocol_problem(analysis: Analysis, checks, staging: Path) -> str | None:
    """Why an analysis's result breaks the protocol, or None."""
    if not checks:
        return f"run() of {analysis.module} returned no checks"
    for i, check in enumerate(checks):
        if not isinstance(check, Check):
            return f"item {i} returned by run() is a {type(check).__name__}, not a Check"
        for name in ("paper", "value"):
            value = _json_ready(getattr(check, name))
            if value is not None and not isinstance(value, (int, float, str)):
                return f"check {check.quantity!r} has {name} of type {type(value).__name__}"
    if not (staging / f"{analysis.figure}.png").is_file():
        return f"{analysis.module} wrote no {analysis.figure}.png"
    return None


def _collect(staging: Path, out_dir: Path, taken: dict[str, str],
             module: str) -> tuple[tuple[str, ...], str | None]:
    """Move the files an analysis wrote into out_dir (no silent overwrites)."""
    names = sorted(p.name for p in staging.iterdir() if p.is_file())
    clashes = [name for name in names if name in taken]
    if clashes:
        return (), f"protocol error: {module} writes {', '.join(clashes)}, already written by " \
                   f"{', '.join(sorted({taken[n] for n in clashes}))}"
    for name in names:
        shutil.move(str(staging / name), str(out_dir / name))
        taken[name] = module
    return tuple(names), None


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
    if row["paper"] == 0:  # Check then compares the absolute difference with rtol
        return f"{rel:+.3g} (abs.)"
    return f"{100 * rel:+.2f} %"


def _md_cell(value) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def _summary_line(rep: Reproduction) -> str:
    counts = rep.counts()
    parts = ", ".join(f"{n} {kind}" for kind, n in counts.items())
    from . import __version__

    unexplained = sum(map(_unexplained, rep.rows()))
    return (f"trainss {__version__}: {len(rep.runs)} analyses, {sum(counts.values())} rows ({parts}"
            + (f"; {unexplained} disagreement{'s' * (unexplained > 1)} without a note"
               if unexplained else "")
            + f"); {rep.seconds:.1f} s wall time.")


_COLUMNS = ("figure", "quantity", "paper", "trainss", "unit", "rel. diff.", "agreement", "note")


UNEXPLAINED = "UNEXPLAINED: the analysis gives no note for this disagreement"


def _unexplained(row: dict) -> bool:
    return row["agreement"] == "no" and not str(row["note"]).strip()


def _row_cells(row: dict) -> list[str]:
    return [row["figure"], row["quantity"], _fmt(row["paper"]), _fmt(row["value"]), row["unit"],
            _rel_text(row), row["agreement"], UNEXPLAINED if _unexplained(row) else row["note"]]


_OVERVIEW = ("id", "title", "time", "yes", "no", "not comparable", "status")


def _overview_cells(run: AnalysisRun) -> list[str]:
    counts = {kind: sum(row["agreement"] == kind for row in run.rows()) for kind in AGREEMENTS[:3]}
    status = "FAILED: " + run.rows()[0]["note"] if run.failed else "ran"
    return [run.analysis.figure, run.analysis.title, f"{run.seconds:.1f} s",
            *(str(n) for n in counts.values()), status]


_AGREEMENT_TEXT = ("Agreement is \"yes\" when |trainss - paper|/|paper| (the absolute difference where the "
                   "paper's value is 0) is within the tolerance the paper's printed precision allows; the "
                   "note explains every disagreement.")


def _write_markdown(rep: Reproduction, path: Path) -> None:
    lines = ["# trainss reproduction of Sakuma, Paidoussis & Price (2008), Part 2", "",
             _summary_line(rep), "", "## Analyses", "",
             "| " + " | ".join(_OVERVIEW) + " |", "|" + "---|" * len(_OVERVIEW)]
    lines += ["| `" + _md_cell(cells[0]) + "` | " + " | ".join(_md_cell(c) for c in cells[1:]) + " |"
              for cells in map(_overview_cells, rep.runs)]
    lines += ["", "## Checks", "", _AGREEMENT_TEXT, "",
              "| " + " | ".join(_COLUMNS) + " |", "|" + "---|" * len(_COLUMNS)]
    lines += ["| " + " | ".join(_md_cell(c) for c in _row_cells(row)) + " |" for row in rep.rows()]
    lines += ["", "## Figures", ""]
    for run in rep.runs:
        a = run.analysis
        status = "FAILED" if run.failed else f"{len(run.checks)} checks"
        lines += [f"### {a.figure}: {a.title}", "", f"`{a.module}`, {run.seconds:.1f} s, {status}.", ""]
        if run.failed:
            lines += ["```", run.error.rstrip(), "```", ""]
        lines += [f"![{a.figure}]({name})" for name in run.files if name.endswith(".png")]
        lines.append("")
    lines += ["## Known limits of the model", ""]
    lines += [f"- **{title}.** {text}" for title, text in KNOWN_LIMITS]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


_CSS = """body{font-family:sans-serif;margin:2em;max-width:90em}table{border-collapse:collapse}
td,th{border:1px solid #ccc;padding:3px 6px;vertical-align:top;font-size:90%}th{background:#eee}
td.yes{background:#d8f5d8}td.no{background:#f8d8d8}td.failed{background:#f08080}
td.num{text-align:right;white-space:nowrap}img{max-width:100%}pre{background:#f4f4f4;padding:1em}"""


def _write_html(rep: Reproduction, path: Path) -> None:
    esc = html.escape

    def table(ident: str, header: Sequence[str], rows: Iterable[tuple[list[str], list[str]]]) -> str:
        head = "<tr>" + "".join(f"<th>{esc(c)}</th>" for c in header) + "</tr>"
        body = ["<tr>" + "".join(f"<td class='{k}'>{esc(str(c))}</td>" for k, c in zip(classes, cells))
                + "</tr>" for cells, classes in rows]
        return f"<table id='{ident}'>" + head + "".join(body) + "</table>"

    overview = [(cells, ["", "", "num", "num", "num", "num", "failed" if run.failed else ""])
                for run, cells in zip(rep.runs, map(_overview_cells, rep.runs))]
    checks = [(_row_cells(row), ["", "", "num", "num", "", "num", row["agreement"].replace(" ", "-"), ""])
              for row in rep.rows()]
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             "<title>trainss reproduction</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>trainss reproduction of Sakuma, Pa&iuml;doussis &amp; Price (2008), Part 2</h1>",
             f"<p>{esc(_summary_line(rep))}</p>", "<h2>Analyses</h2>", table("analyses", _OVERVIEW, overview),
             "<h2>Checks</h2>", f"<p>{esc(_AGREEMENT_TEXT)}</p>", table("checks", _COLUMNS, checks),
             "<h2>Figures</h2>"]
    for run in rep.runs:
        a = run.analysis
        status = "FAILED" if run.failed else f"{len(run.checks)} checks"
        parts.append(f"<h3>{esc(a.figure)}: {esc(a.title)}</h3><p><code>{esc(a.module)}</code>, "
                     f"{run.seconds:.1f} s, {status}.</p>")
        if run.failed:
            parts.append(f"<pre>{esc(run.error)}</pre>")
        for name in run.files:
            if name.endswith(".png"):
                data = base64.b64encode((rep.out_dir / name).read_bytes()).decode("ascii")
                parts.append(f"<p><img alt='{esc(name)}' src='data:image/png;base64,{data}'></p>")
    parts.append("<h2>Known limits of the model</h2><ul>")
    parts += [f"<li><b>{esc(title)}.</b> {esc(text)}</li>" for title, text in KNOWN_LIMITS]
    parts.append("</ul></body></html>")
    path.write_text("\n".join(parts) + "\n", encoding="utf-8")


def _execute(selected: Sequence[Analysis], stage_root: Path, jobs: int, progress: bool):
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
                checks, error, seconds = _run_analysis(a, str(stagings[a.module]))
                bar.update()
                yield a, checks, error, seconds, stagings[a.module]
            return
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_run_analysis, a, str(stagings[a.module])): a for a in selected}
            for future in as_completed(futures):
                a = futures[future]
                try:
                    checks, error, seconds = future.result()
                except BrokenProcessPool:
                    checks, error, seconds = (), "worker process died (BrokenProcessPool)", 0.0
                bar.set_postfix_str(a.figure)
                bar.update()
                yield a, checks, error, seconds, stagings[a.module]
    finally:
        bar.close()


def reproduce(out_dir: str | Path, only: Iterable[str] | str | None = None, progress: bool = True, *,
              jobs: int = 1, package: str = DEFAULT_PACKAGE) -> Reproduction:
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

    Returns
    -------
    Reproduction
        Rows, figures and report paths. A failing analysis is a "failed" row;
        check ``.ok``.

    Examples
    --------
    >>> import tempfile
    >>> from trainss.reproduce import reproduce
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
    out_dir.mkdir(parents=True, exist_ok=True)
    stage_root = Path(tempfile.mkdtemp(prefix=".staging-", dir=out_dir))
    reports = ("report.md", "report.html", "report.json")
    taken: dict[str, str] = {name: "trainss.reproduce" for name in reports}
    finished: dict[str, AnalysisRun] = {}
    try:
        outcomes = _execute(selected, stage_root, min(jobs, len(selected)), progress)
        for a, checks, error, seconds, staging in outcomes:
            files: tuple[str, ...] = ()
            if error is None:
                files, error = _collect(staging, out_dir, taken, a.module)
            finished[a.module] = AnalysisRun(a, checks if error is None else (), files, seconds, error)
    finally:
        shutil.rmtree(stage_root, ignore_errors=True)
    rep = Reproduction(out_dir, tuple(finished[a.module] for a in selected), out_dir / "report.md",
                       out_dir / "report.html", out_dir / "report.json", time.perf_counter() - start)
    _write_markdown(rep, rep.report_md)
    _write_html(rep, rep.report_html)
    rep.report_json.write_text(json.dumps(rep.to_dict(), indent=2) + "\n", encoding="utf-8")
    return rep
