"""``trainss onset`` and ``trainss stability-map``: finite-train stability versus speed."""

from __future__ import annotations

import argparse
import warnings

from ..stability import modes, onsets
from ..sweep import ONSET_CODES, stability_map
from ._common import (
    Command,
    UsageError,
    add_train_arguments,
    add_without_argument,
    parse_range,
    print_json,
    train_from_args,
)


def _add_onset(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--speeds", default="0:600:1", metavar="START:STOP:STEP",
                        help="speed grid in m/s scanned for onsets (STOP included; default 0:600:1)")
    add_without_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")


def _run_onset(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = onsets(params, parse_range(args.speeds, "--speeds"), without=args.without)
    for warning in caught:  # on stderr as every warning of a run, and in the JSON
        warnings.showwarning(warning.message, warning.category, warning.filename, warning.lineno)
    unstable_at_start = bool(found) and found[0].type == "unstable"
    speeds = parse_range(args.speeds, "--speeds")
    # an undamped train loses no stability, but it is not stable either: said at the range's ends
    ends = {float(U): modes(params.replace(U=float(U)), without=args.without).stability
            for U in (speeds[0], speeds[-1])} if not found else {}
    if args.json:
        print_json({"onsets": [o.to_dict() for o in found], "unstable_at_start": unstable_at_start,
                    "stability_at_range_ends": [{"U_mps": U, "stability": text} for U, text in ends.items()],
                    "warnings": [str(w.message) for w in caught]})
        return 0
    marginal = {U: text for U, text in ends.items() if text.startswith("marginal")}
    if not found and marginal:
        print("no loss of stability in the speed range, but the train is not stable: "
              + "; ".join(f"at U = {U:g} m/s {text}" for U, text in marginal.items()))
    elif not found:
        print("stable over the whole speed range")
    for onset in found:
        fed = sorted(onset.energy_per_cycle.items(), key=lambda item: -item[1])
        floor = 1e-9 * max(abs(v) for _, v in fed)  # round-off of the terms that do no work
        energy = ", ".join(f"{k} {v:+.4g}" for k, v in fed if abs(v) > floor)
        if onset.type == "unstable":
            print(f"unstable   at the range's first speed U = {onset.U_mps:.4f} m/s: fastest-growing mode "
                  f"Re s = {onset.eigenvalue.real:+.4g} 1/s, f = {onset.f_hz:8.5f} Hz  energy per cycle [J]: "
                  + energy)
            continue
        print(f"{onset.type:10s} U = {onset.U_mps:10.4f} m/s  f = {onset.f_hz:8.5f} Hz  "
              f"energy per cycle [J]: " + energy)
    return 0


def _parse_sweep(items: list[str]) -> dict:
    if not items:
        raise UsageError("give at least one --sweep FIELD=START:STOP:STEP")
    sweep = {}
    for item in items:
        if "=" not in item:
            raise UsageError(f"--sweep {item!r} is not FIELD=START:STOP:STEP")
        name, text = (part.strip() for part in item.split("=", 1))
        if name in sweep:
            raise UsageError(f"--sweep {name} is given twice")
        sweep[name] = parse_range(text, f"--sweep {name}")
    return sweep


def _add_map(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--sweep", action="append", default=[], metavar="FIELD=START:STOP:STEP",
                        help="a swept field and its range (one to three; STOP included)")
    parser.add_argument("--speeds", metavar="START:STOP:STEP",
                        help="speeds scanned for the first onset (default: the U sweep, else 0:600:1)")
    add_without_argument(parser)
    parser.add_argument("--out", required=True, help="netCDF file to write (atomically)")
    parser.add_argument("--scheduler", default="processes",
                        help="'processes' (default, all cores), 'serial' or a Dask address tcp://host:port")
    parser.add_argument("--workers", type=int, help="number of local processes")
    parser.add_argument("--resume", action="store_true", help="resume an interrupted map from its checkpoints")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def _run_map(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    sweep = _parse_sweep(args.sweep)
    speeds = None if args.speeds is None else parse_range(args.speeds, "--speeds")
    ds = stability_map(params, sweep, speeds=speeds, without=args.without, scheduler=args.scheduler,
                       workers=args.workers, out=args.out, resume=args.resume,
                       progress=not args.no_progress)
    names = {code: name for name, code in ONSET_CODES.items()}
    kinds = {names[int(c)] for c in ds["onset_type"].values.ravel()}
    print(f"wrote {args.out}: {', '.join(f'{k} {v}' for k, v in ds.sizes.items())}; "
          f"first onsets: {', '.join(sorted(kinds))}")
    return 0


COMMANDS = [
    Command("onset", "every loss of stability of the finite train in a speed range", _add_onset, _run_onset),
    Command("stability-map", "stability map over one to three parameters (netCDF)", _add_map, _run_map),
]
