"""``trainss response`` and ``trainss resonance``: the train under a travelling force."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..forcing import TravellingForce
from ..response import resonance_sweep, steady_state
from ._common import (
    Command,
    UsageError,
    add_train_arguments,
    add_without_argument,
    parse_range,
    print_json,
    train_from_args,
)


def _add_force_arguments(parser: argparse.ArgumentParser, with_speed: bool) -> None:
    parser.add_argument("--wavelength", type=float, required=True, help="lambda_E, m")
    if with_speed:
        group = parser.add_mutually_exclusive_group()
        group.add_argument("--speed", type=float, help="V_E, m/s")
        group.add_argument("--strouhal", type=float, help="St = 2 a f_E / U (default 0.1)")
    parser.add_argument("--C_E", "--C-E", type=float, default=0.06, dest="C_E",
                        help="force coefficient C_E (default 0.06)")
    add_without_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")


def _warn(warning: str | None) -> None:
    """The linear-validity warning of a result, one line on stderr."""
    if warning:
        print(f"trainss: warning: {warning}", file=sys.stderr)


def _add_response(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    _add_force_arguments(parser, with_speed=True)


def _run_response(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    force = TravellingForce(wavelength=args.wavelength, speed=args.speed, strouhal=args.strouhal,
                            C_E=args.C_E)
    data = steady_state(params, force, without=args.without).to_dict()
    _warn(data["warning"])
    if args.json:
        print_json(data)
        return 0
    print(f"lambda_E = {data['wavelength_m']:g} m, V_E = {data['speed_mps']:.4g} m/s, "
          f"f_E = {data['frequency_hz']:.4g} Hz; expected lag {data['expected_phase_lag_cycles']:.4f} cycle")
    if data["reason"]:
        print(f"every car: {data['reason']}")
        return 0
    print(f"{'car':>4s} {'|y| [m]':>12s} {'arg y [rad]':>12s} {'|alpha| [rad]':>14s} "
          f"{'arg alpha [rad]':>16s}")
    for car in data["cars"]:
        print(f"{car['car']:4d} {car['y_amp_m']:12.5g} {_number(car['y_phase_rad'], '12.5f')} "
              f"{car['alpha_amp_rad']:14.5g} {_number(car['alpha_phase_rad'], '16.5f')}")
    for name, lags in data["phase_lag_cycles"].items():
        print(f"lag of car j+1 behind car j ({name}), cycles: " + " ".join(_number(x, ".4f") for x in lags))
    return 0


def _number(value: float, spec: str) -> str:
    """A value, or "-" where it is undefined (the phase of a zero amplitude); never "nan"."""
    width = "".join(c for c in spec.split(".")[0] if c.isdigit())
    return format(value, spec) if math.isfinite(value) else "-".rjust(int(width or 1))


def _add_resonance(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    _add_force_arguments(parser, with_speed=False)
    parser.add_argument("--speeds", required=True, metavar="START:STOP:STEP", help="V_E grid, m/s")
    parser.add_argument("--car", type=int, default=3, help="car whose |y| is swept (default 3)")


def _run_resonance(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    speeds = parse_range(args.speeds, "--speeds")
    if speeds.min() <= 0:
        raise UsageError(f"--speeds = {args.speeds!r}: speeds must be > 0 m/s")
    force = TravellingForce(wavelength=args.wavelength, speed=float(speeds[0]), C_E=args.C_E)
    sweep = resonance_sweep(params, force, speeds, car=args.car, without=args.without)
    data = sweep.to_dict()
    _warn(data["warning"])
    if args.json:
        print_json(data)
        return 0
    head = f"car {sweep.car}, lambda_E = {sweep.wavelength:g} m:"
    if math.isinf(sweep.peak_amplitude):
        print(f"{head} peak |y| = infinite (undamped resonance at {sweep.peak_speed:.6g} m/s)")
    elif sweep.peak_reason and not np.any(sweep.amplitude > 0):
        cause = (f" (the force is zero: F_E = C_E rho_f a U^2/2 with rho_f = {params.rho_f:g} kg/m^3, "
                 f"U = {params.U:g} m/s, C_E = {args.C_E:g})") if force.amplitude(params) == 0 else ""
        print(f"{head} |y| = 0 m at every speed{cause}")
    elif sweep.peak_reason:
        print(f"{head} largest |y| = {sweep.peak_amplitude:.5g} m at V_E = {sweep.peak_speed:.6g} m/s, "
              "at an end of the range (no resonance peak inside it)")
    else:
        print(f"{head} peak |y| = {sweep.peak_amplitude:.5g} m at V_E = {sweep.peak_speed:.6g} m/s")
    print("resonance speeds (free waves), m/s: " + " ".join(f"{v:.6g}" for v in sweep.resonance_speeds))
    print("peaks (V_E m/s, |y| m): " + ", ".join(f"({v:.6g}, {a:.4g})" if math.isfinite(a) else f"({v:.6g}, infinite)"
                                                for v, a in zip(sweep.peak_speeds, sweep.peak_amplitudes)))
    return 0


COMMANDS = [
    Command("response", "steady-state response of every car to a travelling force", _add_response,
            _run_response),
    Command("resonance", "amplitude of one car versus force speed, peaks refined", _add_resonance,
            _run_resonance),
]
