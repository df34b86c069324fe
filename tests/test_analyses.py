"""Every analysis of the paper runs, and every row keeps its committed verdict.

The suite runs all analyses once (`reproduce(..., fast=True)`: the analyses
that have a fast mode use coarser grids where no verdict changes) and compares
the verdict of every row, keyed by figure and quantity, with
``tests/expected_verdicts.json``. A verdict that changes (an agreement lost, a
contradiction gone), a row that disappears and a new row all fail the test
with the row's name.

Updating the expectations is a deliberate, reviewed edit:

    python tests/test_analyses.py --update

rewrites ``tests/expected_verdicts.json`` from a fresh fast run; review
``git diff tests/expected_verdicts.json`` and say in the commit message why each
verdict changed. ``python tests/test_analyses.py`` (no flag) prints the
differences without writing.
"""

from __future__ import annotations

import copy
import json
import re
import sys
import tempfile
from pathlib import Path

import pytest

from trainss.harness.report import KINDS, PAPER_NOTES, slug
from trainss.harness.reproduce import NOTES_PATH, find_analyses, reproduce

ROOT = Path(__file__).resolve().parent.parent
EXPECTED = Path(__file__).with_name("expected_verdicts.json")


def verdicts(rows: list[dict]) -> dict[str, dict[str, str]]:
    """{figure: {quantity: verdict}} of report rows."""
    found: dict[str, dict[str, str]] = {}
    for row in rows:
        found.setdefault(row["figure"], {})[row["quantity"]] = row["agreement"]
    return found


def compare_verdicts(rows: list[dict], expected: dict[str, dict[str, str]]) -> list[str]:
    """One line per row whose verdict differs from ``expected``, or that is missing or new."""
    found = verdicts(rows)
    problems = []
    for figure in sorted(set(expected) | set(found)):
        want, got = expected.get(figure, {}), found.get(figure, {})
        for quantity in sorted(set(want) | set(got)):
            if quantity not in got:
                problems.append(f"{figure} {quantity!r}: expected {want[quantity]!r}, but the row is missing")
            elif quantity not in want:
                problems.append(f"{figure} {quantity!r}: a new row ({got[quantity]!r}) not in {EXPECTED.name}")
            elif want[quantity] != got[quantity]:
                problems.append(f"{figure} {quantity!r}: verdict {got[quantity]!r}, expected {want[quantity]!r}")
    return problems


def _run(out_dir: Path):
    return reproduce(out_dir, progress=False, fast=True, jobs=2)  # the suite has two cores


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """All analyses, once for this module (fast mode)."""
    return _run(tmp_path_factory.mktemp("reproduce"))


@pytest.mark.slow
def test_every_analysis_runs_and_writes_its_figure(full_run):
    assert full_run.ok, "\n".join(f"{r.analysis.figure}: {r.error}" for r in full_run.failed)
    assert {run.analysis.figure for run in full_run.runs} == {a.figure for a in find_analyses()}
    for run in full_run.runs:
        assert f"{run.analysis.figure}.png" in run.files


@pytest.mark.slow
def test_verdicts_match_the_committed_expectations(full_run):
    problems = compare_verdicts(full_run.rows(), json.loads(EXPECTED.read_text()))
    assert not problems, ("verdicts changed (update deliberately with `python tests/test_analyses.py "
                          "--update`):\n" + "\n".join(problems))


@pytest.mark.slow
def test_the_comparison_names_a_changed_missing_or_new_row(full_run):
    rows = full_run.rows()
    expected = json.loads(EXPECTED.read_text())
    assert compare_verdicts(rows, expected) == []
    broken = copy.deepcopy(expected)
    broken["fig08"]["first onset u, k = 1 pi"] = "no"  # the paper's u ~ 104: a deliberately wrong expectation
    broken["fig17"]["a row that no analysis writes"] = "agrees"
    del broken["fig11"]["direction of each car's first lateral motion"]
    problems = compare_verdicts(rows, broken)
    assert problems == [
        "fig08 'first onset u, k = 1 pi': verdict 'yes', expected 'no'",
        ("fig11 \"direction of each car's first lateral motion\": a new row ('contradicts') not in "
        "expected_verdicts.json"),
        "fig17 'a row that no analysis writes': expected 'agrees', but the row is missing",
    ]


@pytest.mark.slow
def test_every_row_is_consistent_and_every_disagreement_explained(full_run):
    from test_reproduce import assert_row_parses

    rows = full_run.rows()
    for row in rows:
        assert_row_parses(row)
        if row["agreement"] in ("no", "contradicts", "fail", "not comparable"):
            assert row["note"].strip(), f"{row['figure']} {row['quantity']!r} has no note"
    counts = full_run.counts_by_kind()
    # the report says where the paper is not reproduced: no row hides as "not comparable" when it can be tested
    assert counts["not-comparable"]["not comparable"] <= 1
    assert counts["verification"]["fail"] == 0
    summary = full_run.report_md.read_text().splitlines()[2]
    for kind in KINDS:
        assert f" {kind}" in summary
    # the responses beyond the tunnel clearance say so in their rows
    flagged = {row["figure"] for row in rows if row["warning"]}
    assert {"fig17", "fig18"} <= flagged


def test_every_note_link_is_a_section_of_the_notes():
    headings = [line[3:].strip() for line in NOTES_PATH.read_text(encoding="utf-8").splitlines()
                if line.startswith("## ")]
    assert {slug(h) for h in headings} == set(PAPER_NOTES)
    assert [PAPER_NOTES[slug(h)].title for h in headings] == headings


def test_nothing_points_outside_the_repository():
    forbidden = re.compile("shared" + "/|" + "MODEL" + r"\.md|" + "PART1" + r"\.md")
    sources = [ROOT / "README.md", *ROOT.glob("trainss/**/*.py"), *ROOT.glob("docs/*.md"), *ROOT.glob("tests/*.py")]
    hits = [f"{path.relative_to(ROOT)}:{i}" for path in sources
            for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1) if forbidden.search(line)]
    assert not hits, hits


def test_analyses_leave_matplotlib_alone():
    # an analysis neither chooses a backend nor draws through pyplot's global state (it builds Figures)
    paths = sorted((ROOT / "trainss" / "harness" / "analyses").glob("*.py"))
    assert len(paths) > 20  # the analyses are where this test looks
    for path in paths:
        source = path.read_text(encoding="utf-8")
        assert "matplotlib.use(" not in source and "import matplotlib.pyplot" not in source, path.name


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        rep = _run(Path(tmp))
        if not rep.ok:
            print("\n".join(f"FAILED {r.analysis.figure}: {r.rows()[0]['note']}" for r in rep.failed))
            return 1
        found = verdicts(rep.rows())
    old = json.loads(EXPECTED.read_text()) if EXPECTED.is_file() else {}
    problems = compare_verdicts(rep.rows(), old)
    print("\n".join(problems) or "no verdict changed")
    if "--update" in argv:
        EXPECTED.write_text(json.dumps(found, indent=1, sort_keys=True, ensure_ascii=False) + "\n", encoding="utf-8")
        print(f"wrote {EXPECTED}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
