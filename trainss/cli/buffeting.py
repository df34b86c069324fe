"""``trainss buffeting``: RMS and comfort of every car under random tunnel buffeting."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..buffeting import COHERENCES, BuffetingForce, buffeting_response
from ._common import Command, UsageError, add_train_arguments, parse_range, print_json, train_from_args


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--speeds", metavar="START:STOP:STEP",
                        help="train speeds U [m/s] (default: the preset's U alone)")
    parser.add_argument("--strouhal", type=float, default=0.1, help="St = 2 a f_E / U (default 0.1)")
    parser.add_argument("--log-width", type=float, default=0.25,
                        help="log-width s of the force spectrum around f_E (default 0.25)")
    parser.add_argument("--speed-ratio", type=float, default=0.8,
                        help="convection speed V_E / U (default 0.8)")
    parser.add_argument("--C_E", "--C-E", type=float, default=0.06, dest="C_E",
                        help="force coefficient C_E (default 0.06)")
    parser.add_argument("--coherence", choices=COHERENCES, default="frozen",
                        help="frozen field or Corcos coherence decay (needs --kappa)")
    parser.add_argument("--kappa", type=float, help="Corcos decay parameter kappa (> 0)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _run(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    speeds = parse_range(args.speeds, "--speeds") if args.speeds else None
    if speeds is not None and np.any(speeds <= 0):
        raise UsageError(f"--speeds = {args.speeds!r}: train speeds must be > 0 m/s")
    if args.kappa is not None and args.coherence != "corcos":
        raise UsageError(f"--kappa {args.kappa!r} needs --coherence corcos")
    force = BuffetingForce(speed_ratio=args.speed_ratio, strouhal=args.strouhal, log_width=args.log_width,
                           C_E=args.C_E, coherence=args.coherence, kappa=args.kappa)
    result = buffeting_response(params, force, speeds, keep_psd=False)
    if result.warnings:
        more = len(result.warnings) - 1
        print(f"trainss: note: {result.warnings[0]}" + (f" (and {more} more warning(s); see 'warnings' "
              "in --json)" if more else ""), file=sys.stderr)
    data = result.to_dict()
    if args.json:
        print_json(data)
        return 0
    centre = result.positions.index("centre")
    # the grid's convergence exists only where there is a stationary response
    change = (f"largest half-grid change {np.max(result.grid_change[result.stable]):.2g}" if result.stable.any()
              else "no stable speed, so no response to converge")
    print(f"{params.n_cars} cars, {args.coherence} field: St = {args.strouhal:g}, s = {args.log_width:g}, "
          f"V_E/U = {args.speed_ratio:g}, C_E = {args.C_E:g}; grid: {result.grid}, {change}")
    print("W_d-weighted RMS floor acceleration at each car's centre [m/s^2]; Wz = largest of the floor points")
    header = f"{'U [m/s]':>8s} {'f_E [Hz]':>9s} " + " ".join(f"{'car ' + str(j + 1):>9s}"
                                                            for j in range(result.n_cars))
    print(header + f" {'max Wz':>7s}")
    for i, speed in enumerate(result.speeds_mps):
        if not result.stable[i]:
            print(f"{speed:8.2f} {result.f_E_hz[i]:9.4f}  unstable: no stationary response")
            continue
        cells = " ".join(f"{v:9.4g}" for v in result.a_wd_rms_mps2[i, :, centre])
        print(f"{speed:8.2f} {result.f_E_hz[i]:9.4f} {cells} {np.max(result.wz[i]):7.3f}")
    return 0


COMMANDS = [Command("buffeting", "RMS and ride comfort of every car under random tunnel buffeting", _add, _run)]
