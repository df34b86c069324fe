"""``trainss reproduce``: run the paper's analyses and write the report."""

from __future__ import annotations

import argparse
import sys

from ..harness.reproduce import reproduce
from ._common import Command, UsageError, print_json


def _add(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="reproduce-out", metavar="DIR",
                        help="directory for the PNGs and report.md/.html/.json (default: reproduce-out)")
    parser.add_argument("--only", metavar="IDS", help="comma-separated analysis ids, e.g. fig08,fig18")
    parser.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (default 1)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--fast", action="store_true",
                        help="coarser grids where no verdict changes (what the test suite runs)")


def _run(args: argparse.Namespace) -> int:
    if args.only is not None and not args.only.strip(","):
        raise UsageError("--only '' selects nothing; give ids such as fig08,fig18")
    import matplotlib

    matplotlib.use("Agg")  # this command only writes figures to files
    result = reproduce(args.out, only=args.only, progress=not args.no_progress, jobs=args.jobs,
                       fast=args.fast)
    if args.json:
        print_json(result.to_dict())
    else:
        counts = result.counts_by_kind()
        print("; ".join(f"{kind}: " + ", ".join(f"{n} {verdict}" for verdict, n in by_verdict.items())
                        for kind, by_verdict in counts.items()) + f" in {result.seconds:.1f} s")
        for run in result.failed:
            print(f"FAILED {run.analysis.figure} ({run.analysis.module}): {run.rows()[0]['note']}")
        print(f"report: {result.report_md}, {result.report_html}, {result.report_json}")
    if not result.ok:
        print(f"trainss: {len(result.failed)} analysis(es) failed: "
              + ", ".join(run.analysis.figure for run in result.failed), file=sys.stderr)
        return 1
    return 0


COMMANDS = [Command("reproduce", "run the paper's analyses; write PNGs and a side-by-side report",
                    _add, _run)]
