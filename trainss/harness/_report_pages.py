"""The report's pages: its tables and their cells, the Markdown report and the self-contained HTML page
(`markdown_page`, `html_page`), for `trainss.harness.reproduce`."""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from .. import __version__
from .report import KINDS, NOTES_DOC, PAPER_NOTES, VERDICTS, Check, slug


# What the pages read of `trainss.harness.reproduce`'s results, as protocols: reproduce imports this
# module, so this one does not import it back.
class _Analysis(Protocol):
    """An analysis's id, title and module (`trainss.harness.reproduce.Analysis`)."""

    @property
    def figure(self) -> str: ...
    @property
    def title(self) -> str: ...
    @property
    def module(self) -> str: ...


class _Run(Protocol):
    """One analysis's result (`trainss.harness.reproduce.AnalysisRun`); failed means error is not None."""

    @property
    def analysis(self) -> _Analysis: ...
    @property
    def checks(self) -> Sequence[Check]: ...
    @property
    def files(self) -> Sequence[str]: ...
    @property
    def seconds(self) -> float: ...
    @property
    def error(self) -> str | None: ...
    @property
    def failed(self) -> bool: ...
    def rows(self) -> list[dict]: ...


class _Reproduction(Protocol):
    """A whole reproduction (`trainss.harness.reproduce.Reproduction`)."""

    @property
    def out_dir(self) -> Path: ...
    @property
    def runs(self) -> Sequence[_Run]: ...
    @property
    def seconds(self) -> float: ...
    def rows(self) -> list[dict]: ...
    def counts_by_kind(self) -> dict[str, dict[str, int]]: ...


NOTES_PATH = Path(__file__).resolve().parents[2] / NOTES_DOC
"""Where the report reads the notes' full text (a source checkout); absent, it lists their gists."""


def verdict_counts(rows: list[dict]) -> dict[str, dict[str, int]]:
    counts = {kind: dict.fromkeys(VERDICTS[kind], 0) for kind in KINDS}
    counts["failed"] = {"failed": 0}
    for row in rows:
        counts[row["kind"]][row["agreement"]] += 1
    return counts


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
     ("A number the paper prints beside trainss's. The tolerance is the paper's printed precision: half a "
     "unit of the last digit, one unit where the paper says the value is approximate (\"~ 104\"), or the "
     "stated reason; the verdict is \"yes\" when |trainss - paper| is within it."),
     ("figure", "quantity", "paper", "trainss", "unit", "rel. diff.", "tolerance", "verdict", "note"),
     lambda r: [_Cell(r["figure"]), _Cell(r["quantity"]), _num(_fmt(r["paper"])), _num(_fmt(r["value"])),
                _Cell(r["unit"]), _num(_rel_text(r)), _Cell(_tolerance_text(r)), _verdict_cell(r),
                _note_cell(r)]),
    ("paper-qualitative", "The paper's claims",
     ("A claim in the paper's words, what trainss finds and the criterion that turns the evidence into a "
     "verdict: \"agrees\" or \"contradicts\"."),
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
     ("Checks of the software against an independent route (a closed form, a second solver, a file read "
     "back), with their tolerances. They are not comparisons with the paper."),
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


def _overview_cells(run: _Run) -> list[_Cell]:
    counts = verdict_counts(run.rows())
    pair = lambda kind: "/".join(str(n) for n in counts[kind].values())  # noqa: E731
    status = _Cell("FAILED: " + run.rows()[0]["note"], css="failed") if run.failed else _Cell("ran")
    return [_Cell(run.analysis.figure, code=True), _Cell(run.analysis.title), _num(f"{run.seconds:.1f} s"),
            _num(pair("paper-quantitative")), _num(pair("paper-qualitative")), _num(pair("verification")),
            _num(pair("context")), _num(pair("not-comparable")), status]


def _summary_line(rep: _Reproduction) -> str:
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


def markdown_page(rep: _Reproduction) -> str:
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
        if run.error is not None:  # failed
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


def html_page(rep: _Reproduction) -> str:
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
        if run.error is not None:  # failed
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
