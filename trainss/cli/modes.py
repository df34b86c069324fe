"""``trainss modes``: eigenvalues of the finite train."""

from __future__ import annotations

import argparse
import sys

from ..stability import modes
from ._common import Command, add_train_arguments, print_json, train_from_args


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")


def _run(args: argparse.Namespace) -> int:
    result = modes(train_from_args(args))
    if result.warning:
        print(f"trainss: warning: {result.warning}", file=sys.stderr)
    if args.json:
        print_json(result.to_dict())
        return 0
    print(f"{'f [Hz]':>10s} {'damping ratio':>14s} {'Re s [1/s]':>12s} {'Im s [rad/s]':>13s}")
    for row in result.to_dict()["modes"]:
        print(f"{row['f_hz']:10.5f} {row['damping_ratio']:14.6f} {row['eigenvalue_re']:12.5g} "
              f"{row['eigenvalue_im']:13.6g}")
    print(f"stability: {result.stability}")
    return 0


COMMANDS = [Command("modes", "eigenvalues of the finite train, sorted by frequency", _add, _run)]
