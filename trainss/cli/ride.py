"""``trainss ride``: every car's random response and comfort under buffeting and the track, per source."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..buffeting import BuffetingForce
from ..ride import ride_response
from ..track import GERMAN_SPECTRA, TrackIrregularity
from ._common import Command, UsageError, add_train_arguments, parse_values, print_json, train_from_args


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--track", choices=tuple(GERMAN_SPECTRA), metavar="SPECTRUM",
                        help=f"track alignment spectrum: {', '.join(GERMAN_SPECTRA)} (ORE B176); needs a train on "
                             "wheelsets, e.g. --preset hs-bogie (default: no track source)")
    parser.add_argument("--wavelengths", metavar="SHORTEST,LONGEST",
                        help="wavelength band of the track spectrum, m (default: all, integrated from 1 m)")
    parser.add_argument("--no-buffeting", action="store_true", help="leave out the random buffeting field")
    parser.add_argument("--speeds", metavar="LIST",
                        help="train speeds U [m/s]: numbers and START:STOP:STEP ranges in any order, "
                             "comma-separated, e.g. 83.3,97.2 or 100:60:-20 (default: the preset's U)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _band(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        shortest, longest = (float(p) for p in parts)
    except ValueError:
        raise UsageError(f"--wavelengths = {text!r} is not SHORTEST,LONGEST in m (e.g. 1,120)") from None
    if not 0 < shortest < longest < float("inf"):
        raise UsageError(f"--wavelengths = {text!r} needs 0 < SHORTEST < LONGEST (finite, m)")
    return shortest, longest


def _run(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    speeds = parse_values(args.speeds, "--speeds") if args.speeds else None
    if speeds is not None and np.any(speeds <= 0):
        raise UsageError(f"--speeds = {args.speeds!r}: train speeds must be > 0 m/s")
    if args.wavelengths and not args.track:
        raise UsageError("--wavelengths needs --track SPECTRUM")
    sources: dict[str, BuffetingForce | TrackIrregularity] = {}
    if not args.no_buffeting:
        sources["buffeting"] = BuffetingForce()
    if args.track:
        sources["track"] = TrackIrregularity(args.track, _band(args.wavelengths) if args.wavelengths else None)
    if not sources:
        raise UsageError("--no-buffeting without --track leaves no source; give --track SPECTRUM")
    result = ride_response(params, sources, speeds, keep_psd=False)
    if result.warnings:
        more = len(result.warnings) - 1
        print(f"trainss: note: {result.warnings[0]}" + (f" (and {more} more warning(s); see 'warnings' "
              "in --json)" if more else ""), file=sys.stderr)
    if args.json:
        print_json(result.to_dict())
        return 0
    change = (f"largest half-grid change {np.max(result.grid_change[result.stable]):.2g}" if result.stable.any()
              else "no stable speed, so no response to converge")
    print(f"{params.n_cars} cars; sources: {'; '.join(result.source_labels)}; grid: {result.grid}, {change}")
    print("per car at its worst floor point (largest combined W_d RMS): W_d-weighted RMS [m/s^2] combined and "
          f"per source; combined: Sperling's Wz ({result.wz_method}), EN 12299's N_MV lateral part (6 a_YP95), "
          "RMS y [mm], roll [mrad] and larger secondary stroke [mm]")
    total = result.combined
    names = result.sources
    worst = total.worst_position()
    for i, speed in enumerate(result.speeds_mps):
        print(f"U = {speed:g} m/s ({3.6 * speed:.1f} km/h)")
        if not result.stable[i]:
            print("  unstable: no stationary response")
            continue
        header = f"{'car':>4s} {'point':>7s} {'a_Wd':>7s} " + " ".join(f"{n[:10]:>10s}" for n in names)
        print(header + f" {'Wz':>5s} {'N_MV':>5s} {'y':>6s} {'roll':>6s} {'stroke':>6s}")
        for j in range(result.n_cars):
            p = worst[i, j]
            parts = " ".join(f"{result.statistics(n).a_wd_rms_mps2[i, j, p]:10.4f}" for n in names)
            roll = "-" if total.roll_rms_rad is None else f"{1e3 * total.roll_rms_rad[i, j]:.3f}"
            print(f"{j + 1:4d} {result.positions[p]:>7s} {total.a_wd_rms_mps2[i, j, p]:7.4f} {parts} "
                  f"{total.wz[i, j, p]:5.2f} {total.n_mv_lateral[i, j, p]:5.2f} {1e3 * total.y_rms_m[i, j]:6.3f} "
                  f"{roll:>6s} {1e3 * total.stroke_rms_m[i, j].max():6.3f}")
    return 0


COMMANDS = [Command("ride", "random response and ride comfort of every car under buffeting and track irregularity, "
                            "per source and combined", _add, _run)]
