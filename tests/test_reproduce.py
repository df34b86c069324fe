"""`trainss reproduce`: discovery, failure rows, report files, CLI."""

from __future__ import annotations

import functools
import json
import math
import re
import textwrap
import uuid

import pytest

from trainss.cli import main, reproduce as cli_reproduce
from trainss.harness.report import KINDS, PAPER_NOTES, VERDICTS, Check, printed_tolerance
from trainss.harness.reproduce import AGREEMENTS, KNOWN_LIMITS, find_analyses, reproduce

ROW_KEYS = {"figure", "quantity", "paper", "value", "unit", "rtol", "relative_difference", "agreement",
            "note", "kind", "atol", "reference", "tolerance", "criterion", "see", "warning"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

_WRITE_PNG = """
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

def _png(path):
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(path)
"""

# module name -> source; a small package exercising every branch of the protocol
FAKE_MODULES = {
    "__init__": '"""Fake analyses."""',
    "_shared": "VALUE = 1.004  # a helper module: not an analysis",
    "fig01_good": _WRITE_PNG + """
from trainss.harness.report import Check
FIGURE = "fig01"
TITLE = "A good analysis"
def run(out_dir):
    print("fig01 talks on stdout")
    _png(out_dir / "fig01.png")
    _png(out_dir / "fig01b.png")
    from . import _shared
    return [Check("fig01", "frequency", 1.0, _shared.VALUE, "Hz", rtol=0.01, note="within 1 %"),
            Check("fig01", "speed | with a pipe", 37.0, 35.6, "m/s", rtol=0.01, note="paper rounds",
                  see="the-minimum-phase-velocity"),
            Check("fig01", "shape", "in phase", "in phase", "", note="a legacy text row"),
            Check("fig01", "unexplained", 10.0, 12.0, "m", rtol=0.01),
            Check.qualitative("fig01", "growth", "greatly increases", 0.97, False,
                              criterion="last/first >= 2", note="it beats"),
            Check.verification("fig01", "two routes", 1e-12, 0.0, "1", atol=1e-9),
            Check.context("fig01", "a speed", 50.5, "m/s", warning="outside the linear model"),
            Check.not_comparable("fig01", "agreement with Manabe", "agree very well",
                                 "Manabe's data are not available")]
""",
    "fig02_broken": _WRITE_PNG + """
FIGURE = "fig02"
TITLE = "Raises"
def run(out_dir):
    _png(out_dir / "fig02.png")
    raise RuntimeError("boom in fig02")
""",
    "fig03_noimport": "FIGURE = 'fig03'\nTITLE = 'Cannot import'\nraise ImportError('fig03 cannot import')",
    "fig09_syntax": "FIGURE = 'fig09'\ndef run(out_dir) return []",
    "stab_computed": """
import numpy as np
FIGURE = "stab_" + "computed"
TITLE = "An id computed at import"
def run(out_dir):
    raise RuntimeError("not run in these tests")
""",
    "fig04_nopng": """
from trainss.harness.report import Check
FIGURE = "fig04"
TITLE = "Writes no figure"
def run(out_dir):
    return [Check("fig04", "x", 1.0, 1.0, "", rtol=0.1)]
""",
    "fig05_nochecks": _WRITE_PNG + """
FIGURE = "fig05"
TITLE = "Returns no checks"
def run(out_dir):
    _png(out_dir / "fig05.png")
    return []
""",
    "stab_good": _WRITE_PNG + """
import numpy as np
from trainss.harness.report import Check
FIGURE = "stab_speed"
TITLE = "Another good analysis"
def run(out_dir):
    _png(out_dir / "stab_speed.png")
    return [Check("stab_speed", "critical speed", 0.0, np.float64(0.0), "m/s", rtol=0.0),
            Check("stab_speed", "nan value", 2.0, float("nan"), "m/s", rtol=0.1)]
""",
    "stab_clash": _WRITE_PNG + """
from trainss.harness.report import Check
FIGURE = "stab_clash"
TITLE = "Writes a file another analysis wrote"
def run(out_dir):
    _png(out_dir / "stab_clash.png")
    _png(out_dir / "stab_speed.png")
    return [Check("stab_clash", "x", 1.0, 1.0, "", rtol=0.1)]
""",
}


@pytest.fixture(scope="module")
def fake_package(tmp_path_factory) -> str:
    root = tmp_path_factory.mktemp("pkgs")
    name = f"fake_analyses_{uuid.uuid4().hex[:8]}"
    (root / name).mkdir()
    for module, source in FAKE_MODULES.items():
        (root / name / f"{module}.py").write_text(textwrap.dedent(source))
    mp = pytest.MonkeyPatch()
    mp.syspath_prepend(str(root))
    yield name
    mp.undo()


def assert_row_parses(row: dict) -> None:
    """A report row is complete and self-consistent: its verdict follows from its own numbers."""
    assert set(row) == ROW_KEYS
    assert row["agreement"] in AGREEMENTS
    if row["kind"] == "failed":
        assert row["agreement"] == "failed"
        return
    assert row["agreement"] in VERDICTS[row["kind"]]
    assert isinstance(row["figure"], str) and row["figure"]
    assert isinstance(row["quantity"], str) and row["quantity"]
    for key in ("paper", "value", "reference"):
        assert row[key] is None or isinstance(row[key], (int, float, str))
    target = row["reference"] if row["kind"] == "verification" else row["paper"]
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (target, row["value"]))
    if row["kind"] == "paper-quantitative" or (row["kind"] == "verification" and row["tolerance"] is not None):
        tolerance = (row["atol"] if row["atol"] is not None else (row["rtol"] if target == 0 else 0.0)) \
            + (row["rtol"] or 0.0) * abs(target)
        assert math.isclose(row["tolerance"], tolerance, rel_tol=1e-12, abs_tol=1e-300)
        if not numeric:  # trainss gives no value: the paper's number is not reproduced
            assert row["agreement"] == "no" and row["relative_difference"] is None
            return
        expected = row["value"] if target == 0 else (row["value"] - target) / abs(target)
        assert math.isclose(row["relative_difference"], expected, rel_tol=1e-12, abs_tol=1e-15)
        assert (abs(row["value"] - target) <= tolerance) == (row["agreement"] in ("yes", "pass"))
    else:
        assert row["relative_difference"] is None
    if row["kind"] == "paper-qualitative":
        assert isinstance(row["paper"], str) and row["criterion"]
    if row["kind"] == "not-comparable":
        assert row["note"].strip()  # it says why
    if row["see"]:
        assert row["see"].partition("#")[2] in PAPER_NOTES


def test_discovery_order_ids_and_helpers(fake_package):
    found = find_analyses(fake_package)
    ids = [a.figure for a in found]
    # figures first (by module name), then stability studies; helpers are skipped
    assert ids == ["fig01", "fig02", "fig03", "fig04", "fig05", "fig09_syntax", "stab_clash", "stab_computed",
                   "stab_speed"]
    by_id = {a.figure: a for a in found}
    # ids are read from the source: a module that fails to import keeps its id and fails when run
    assert by_id["fig03"].title == "Cannot import" and by_id["fig03"].import_error is None
    assert "SyntaxError" in by_id["fig09_syntax"].import_error


def test_only_two_analyses_rows_parse(fake_package, tmp_path):
    rep = reproduce(tmp_path, only="fig01,stab_speed", progress=False, package=fake_package)
    assert rep.ok
    assert [run.analysis.figure for run in rep.runs] == ["fig01", "stab_speed"]
    assert sorted(p.name for p in rep.figures) == ["fig01.png", "fig01b.png", "stab_speed.png"]
    for png in rep.figures:
        assert png.read_bytes().startswith(PNG_MAGIC)

    data = json.loads(rep.report_json.read_text())
    assert len(data["rows"]) == 10
    for row in data["rows"]:
        assert_row_parses(row)
    agreements = [row["agreement"] for row in data["rows"]]
    # 1.004 vs 1.0 within 1 %; 35.6 vs 37 is 3.8 % off; legacy text; 12 vs 10; the four constructors;
    # 0 == 0 exactly; NaN: trainss gives no value, so the paper's number is not reproduced
    assert agreements == ["yes", "no", "not comparable", "no", "contradicts", "pass", "no verdict",
                          "not comparable", "yes", "no"]
    assert [row["kind"] for row in data["rows"]] == [
        "paper-quantitative", "paper-quantitative", "not-comparable", "paper-quantitative", "paper-qualitative",
        "verification", "context", "not-comparable", "paper-quantitative", "paper-quantitative"]
    assert data["rows"][9]["value"] is None  # NaN is written as null, so the file is strict JSON
    assert data["rows"][1]["see"] == "docs/paper-notes.md#the-minimum-phase-velocity"
    assert data["counts"]["yes"] == 2 and data["counts"]["no"] == 3 and data["counts"]["failed"] == 0
    assert data["counts_by_kind"]["paper-quantitative"] == {"yes": 2, "no": 3}
    assert data["counts_by_kind"]["paper-qualitative"] == {"agrees": 0, "contradicts": 1}
    assert data["counts_by_kind"]["not-comparable"] == {"not comparable": 2}
    assert [lim["title"] for lim in data["known_limits"]] == [title for title, _ in KNOWN_LIMITS]

    md = rep.report_md.read_text()
    # the summary counts every kind
    assert ("10 rows: 5 paper-quantitative (2 yes, 3 no); 1 paper-qualitative (0 agrees, 1 contradicts); "
            "1 verification (1 pass, 0 fail); 1 context; 2 not-comparable; 0 failed; "
            "2 disagreements without a note.") in md
    table = [line for line in md.splitlines() if line.startswith(("| fig01", "| stab"))]
    # 4 disagreements listed first, then each row once in its kind's section
    assert len(table) == 4 + 10
    assert sum("UNEXPLAINED" in line for line in table) == 2 * 2  # 12 vs 10 and NaN, in both tables
    numbers = md[md.index("## The paper's numbers"):md.index("## The paper's claims")]
    number_lines = [line for line in numbers.splitlines() if line.startswith(("| fig01", "| stab"))]
    assert len(number_lines) == 5
    # 9 columns in every line: the pipe in a quantity is escaped
    assert all(len(re.split(r"(?<!\\)\|", line)) == 9 + 2 for line in number_lines)
    assert "| +0 (abs.) |" in md  # paper value 0: the absolute difference
    assert "| -3.78 % |" in md
    assert "([The minimum phase velocity](#the-minimum-phase-velocity))" in md
    assert '<a id="the-minimum-phase-velocity"></a>' in md  # the link's target is in the report
    assert "**outside the linear model**" in md
    assert "![fig01](fig01.png)" in md
    assert "| `fig01` | A good analysis |" in md and "| `stab_speed` | Another good analysis |" in md
    sections = ["## Where trainss and the paper disagree", "## The paper's numbers", "## The paper's claims",
                "## Statements that cannot be tested", "## Context", "## Verification",
                "## Known limits of the model", "## Notes on the paper and the model"]
    assert [md.index(h) for h in sections] == sorted(md.index(h) for h in sections)

    page = rep.report_html.read_text()
    assert page.count("src='data:image/png;base64,") == 3
    assert not re.search(r"src='(?!data:)", page)  # nothing outside the file
    numbers = page[page.index("<table id='paper-quantitative'>"):]
    numbers = numbers[:numbers.index("</table>")]
    assert numbers.count("<tr>") == 1 + 5
    assert page.count("<table id='analyses'>") == 1 and page.count("<table id='verification'>") == 1
    assert "<td class='contradicts'>contradicts</td>" in page
    assert "30 m phase-lag typo" in page and "100 m wavelength of Table 3" in page
    assert "<h3 id='the-minimum-phase-velocity'>" in page and "href='#the-minimum-phase-velocity'" in page
    assert not any(p.name.startswith(".staging") for p in tmp_path.iterdir())


def test_failures_are_rows_and_do_not_stop_the_run(fake_package, tmp_path):
    rep = reproduce(tmp_path, progress=False, package=fake_package)
    assert not rep.ok
    by_id = {run.analysis.figure: run for run in rep.runs}
    assert {run.analysis.figure for run in rep.failed} == {"fig02", "fig03", "fig04", "fig05", "fig09_syntax",
                                                           "stab_computed", "stab_speed"}
    assert "ImportError: fig03 cannot import" in by_id["fig03"].error
    # analyses after a failure still ran
    assert not by_id["stab_clash"].failed and not by_id["fig01"].failed
    assert "boom in fig02" in by_id["fig02"].error
    assert "no fig04.png" in by_id["fig04"].error
    assert "no checks" in by_id["fig05"].error
    # stab_clash runs first (module order) and writes stab_speed.png; stab_speed may not overwrite it
    assert "already written by" in by_id["stab_speed"].error
    # a failed analysis leaves no files behind
    assert not (tmp_path / "fig02.png").exists() and not (tmp_path / "fig05.png").exists()
    data = json.loads(rep.report_json.read_text())
    for row in data["rows"]:
        assert_row_parses(row)
    failed_rows = [row for row in data["rows"] if row["agreement"] == "failed"]
    assert sorted(row["figure"] for row in failed_rows) == sorted(by_id[k].analysis.figure
                                                                   for k in by_id if by_id[k].failed)
    assert "RuntimeError: boom in fig02" in [row["note"] for row in failed_rows]
    md, page = rep.report_md.read_text(), rep.report_html.read_text()
    assert "| `fig02` | Raises |" in md and "| FAILED: RuntimeError: boom in fig02 |" in md
    assert "Traceback" in md and "boom in fig02" in page and "<td class='failed'>" in page


@pytest.mark.slow
def test_parallel_run_matches_serial(fake_package, tmp_path):
    serial = reproduce(tmp_path / "a", only=["fig01", "fig02", "stab_speed"], progress=False,
                       package=fake_package)
    parallel = reproduce(tmp_path / "b", only=["fig01", "fig02", "stab_speed"], progress=False, jobs=2,
                         package=fake_package)
    assert parallel.rows() == serial.rows()
    assert [p.name for p in parallel.figures] == [p.name for p in serial.figures]


@pytest.mark.parametrize("only, fragment", [("fig01,nope", "'nope' names no analysis; valid ids: fig01, "),
                                            (",", "selects nothing")])
def test_bad_only_raises_before_any_work(fake_package, tmp_path, only, fragment):
    out = tmp_path / "never"
    with pytest.raises(ValueError, match=re.escape(fragment)):
        reproduce(out, only=only, progress=False, package=fake_package)
    assert not out.exists()


@pytest.mark.parametrize("kwargs, fragment", [({"jobs": 0}, "jobs = 0"), ({"jobs": 1.5}, "jobs = 1.5")])
def test_bad_jobs(fake_package, tmp_path, kwargs, fragment):
    with pytest.raises(ValueError, match=re.escape(fragment)):
        reproduce(tmp_path / "never", progress=False, package=fake_package, **kwargs)
    assert not (tmp_path / "never").exists()


def test_out_dir_that_is_a_file(fake_package, tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        reproduce(target, only="fig01", progress=False, package=fake_package)


def test_cli_exit_status_and_json(fake_package, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli_reproduce, "reproduce", functools.partial(reproduce, package=fake_package))
    assert main(["reproduce", "--out", str(tmp_path / "ok"), "--only", "fig01", "--json",
                 "--no-progress"]) == 0
    captured = capsys.readouterr()
    printed = json.loads(captured.out)  # what the analysis prints goes to stderr, not into the JSON
    assert printed["ok"] and len(printed["rows"]) == 8
    assert "fig01 talks on stdout" in captured.err

    assert main(["reproduce", "--out", str(tmp_path / "bad"), "--only", "fig01,fig02", "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert "FAILED fig02" in captured.out and "fig02" in captured.err
    assert (tmp_path / "bad" / "report.json").is_file()  # the report is written even when one fails

    assert main(["reproduce", "--out", str(tmp_path / "never"), "--only", "figXX"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "figXX" in err[0] and "valid ids: fig01" in err[0]
    assert not (tmp_path / "never").exists()


REAL_FAST = ("fig07", "fig10")  # two of the paper's analyses that run in about a second


def test_real_analyses_are_discovered_with_unique_ids():
    found = find_analyses()
    ids = [a.figure for a in found]
    assert set(REAL_FAST) <= set(ids)
    assert not [a.module for a in found if a.import_error], "an analysis module does not import"
    assert len(ids) == len(set(ids))


@pytest.mark.slow
def test_cli_on_two_real_figures(tmp_path, capsys):
    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out), "--only", ",".join(REAL_FAST), "--json",
                 "--no-progress"]) == 0
    printed = json.loads(capsys.readouterr().out)
    data = json.loads((out / "report.json").read_text())
    assert printed["rows"] == data["rows"] and data["ok"]
    assert {row["figure"] for row in data["rows"]} == set(REAL_FAST)
    for row in data["rows"]:
        assert_row_parses(row)
    for figure in REAL_FAST:
        assert (out / f"{figure}.png").read_bytes().startswith(PNG_MAGIC)
        assert any(row["figure"] == figure for row in data["rows"])
    # every disagreement is explained
    assert all(row["note"].strip() for row in data["rows"] if row["agreement"] == "no")
    page = (out / "report.html").read_text()
    pngs = [name for a in data["analyses"] for name in a["files"] if name.endswith(".png")]
    assert page.count("data:image/png;base64,") == len(pngs) >= len(REAL_FAST)


# ---- the row kinds ------------------------------------------------------------------------------
def test_printed_precision_gives_the_tolerance():
    assert printed_tolerance("0.91") == (0.91, 0.005)
    assert printed_tolerance("104", approximate=True) == (104.0, 1.0)
    assert printed_tolerance("1.0e3") == (1000.0, 50.0)
    assert printed_tolerance("8.33") == (8.33, 0.005)
    row = Check.quantitative("fig04b", "Mode 2 lower edge", "0.91", 0.9018, "Hz")
    # 0.9018 Hz would be printed 0.90: outside 0.905..0.915
    assert (row.atol, row.agreement, row.criterion) == (0.005, "no", "printed 0.91: ±0.005 Hz")
    assert Check.quantitative("fig04b", "Mode 1 lower edge", "0.69", 0.6924, "Hz").agreement == "yes"
    edge = Check.quantitative("fig08", "u", "104", 103.05, "1", approximate=True)
    assert edge.agreement == "yes" and Check.quantitative("fig08", "u", "104", 103.05, "1").agreement == "no"


def test_each_kind_has_its_verdicts_and_the_legacy_constructor_infers_them():
    claim = Check.qualitative("fig17", "growth", "greatly increases", 0.97, False, criterion=">= 2")
    assert (claim.kind, claim.agreement) == ("paper-qualitative", "contradicts")
    assert Check.qualitative("fig08", "type", "divergence", "divergence", True, criterion="==").agreement == "agrees"
    assert Check.verification("x", "two routes", 1.0 + 2e-9, 1.0, rtol=1e-9).agreement == "fail"
    assert Check.verification("x", "file read back", "identical", passed=True).agreement == "pass"
    assert Check.context("x", "a speed", 1.0, "m/s").agreement == "no verdict"
    assert Check.not_comparable("x", "Manabe", "agree very well", "no data").agreement == "not comparable"
    for kind in KINDS:
        assert kind in VERDICTS
    # the seven positional fields of the first Check still work
    assert Check("f", "q", 1.0, 1.005, "Hz", 0.01, "n").kind == "paper-quantitative"
    assert Check("f", "q", None, 3.0).kind == "context"
    assert Check("f", "q", "in phase", "in phase").kind == "not-comparable"
    assert Check("f", "q", 2.0, float("nan"), "m", rtol=0.1).agreement == "no"  # no value: not reproduced


@pytest.mark.parametrize("make, fragment", [
    (lambda: Check.quantitative("f", "q", "0.9x", 1.0), "paper = '0.9x'"),
    (lambda: Check.quantitative("f", "q", 1.0, 1.0), "needs a finite numeric paper value and rtol or atol"),
    (lambda: Check.quantitative("f", "q", "0.91", 1.0, rtol=0.1), "derived from a printed paper value"),
    (lambda: Check.qualitative("f", "q", "claim", 1.0, True, criterion=""), "needs a criterion"),
    (lambda: Check.verification("f", "q", 1.0, None), "needs a numeric reference"),
    (lambda: Check.not_comparable("f", "q", "statement", " "), "must say why"),
    (lambda: Check.context("f", "q", 1.0, see="no-such-note"), "see = 'no-such-note'"),
    (lambda: Check("f", "q", 1.0, 1.0, rtol=-0.1), "rtol = -0.1"),
    (lambda: Check("f", "q", 1.0, 1.0, kind="paper"), "kind = 'paper'"),
    (lambda: Check("", "q", 1.0, 1.0), "figure = ''"),
])
def test_bad_rows_are_refused_naming_the_field(make, fragment):
    with pytest.raises((ValueError, TypeError), match=re.escape(fragment)):
        make()
