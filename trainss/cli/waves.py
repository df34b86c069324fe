"""``trainss bands`` and ``trainss loci``: free waves of the infinite train."""

from __future__ import annotations

import argparse
import math

from ..waves import bands, wave_loci
from ._common import Command, UsageError, add_train_arguments, parse_range, print_json, train_from_args


def _add_bands(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")


def _run_bands(args: argparse.Namespace) -> int:
    result = bands(train_from_args(args))
    if args.json:
        print_json(result.to_dict())
        return 0
    print(f"{'mode':>4s} {'kind':>13s} {'f_min [Hz]':>11s} {'f_max [Hz]':>11s} {'c_ph,min [m/s]':>15s} "
          f"{'at k [rad]':>10s} {'c_gp,max [m/s]':>15s} {'in body':>8s}")
    for b in result.bands:
        print(f"{b.mode:4d} {b.kind:>13s} {b.f_min_hz:11.5f} {b.f_max_hz:11.5f} {b.cph_min_mps:15.4f} "
              f"{b.k_at_cph_min:10.4f} {b.cgp_max_mps:15.4f} {b.body_energy_fraction:8.1%}")
    return 0


def _add_loci(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--k", type=float, required=True, help="phase change per car, rad, in [-pi, pi]")
    parser.add_argument("--speeds", required=True, metavar="START:STOP:STEP", help="train speeds U, m/s")
    parser.add_argument("--k0", type=float, default=None,
                        help="reference stiffness (N/m) of the reported u; default k_b (Part 2 Fig. 8: 1e4)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _run_loci(args: argparse.Namespace) -> int:
    speeds = parse_range(args.speeds, "--speeds")
    if args.k0 is not None and not (math.isfinite(args.k0) and args.k0 > 0):
        raise UsageError(f"--k0 = {args.k0!r} is out of range; allowed range (0, inf) N/m")
    result = wave_loci(train_from_args(args), args.k, speeds, k0=args.k0)
    if args.json:
        print_json(result.to_dict())
        return 0
    print(f"k = {result.k:.6g} rad per car, k0 = {result.k0:.6g} N/m, "
          f"speeds {speeds[0]:g}..{speeds[-1]:g} m/s")
    if not result.onsets:
        print("no onset of instability in this speed range")
    for onset in result.onsets:
        print(f"{onset.type:>10s}  U = {onset.U_mps:.6f} m/s  u = {onset.u:.6f}  f = {onset.f_hz:.5f} Hz")
    return 0


COMMANDS = [
    Command("bands", "pass bands of the infinite train, with c_ph,min and c_gp,max", _add_bands, _run_bands),
    Command("loci", "wave frequencies versus speed at one k, with divergence/flutter onsets", _add_loci,
            _run_loci),
]
