"""``trainss design-active``: an active lateral suspension against random tunnel buffeting."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..active import METHODS, design_active
from ..buffeting import BuffetingForce
from ._common import Command, UsageError, add_train_arguments, parse_range, print_json, train_from_args


def _cars(text: str | None, option: str) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise UsageError(f"{option} {text!r} is not a comma-separated list of car numbers") from None


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--method", choices=METHODS, default="lqg",
                        help="LQG on the floor accelerations, or H-infinity on the W_d-weighted ones (slycot)")
    parser.add_argument("--speeds", default="0:400:20", metavar="START:STOP:STEP",
                        help="speeds [m/s] the controller is scheduled on and checked over (default 0:400:20)")
    parser.add_argument("--actuators", metavar="CARS", help="cars with actuators, e.g. 5 or 1,5 (default all)")
    parser.add_argument("--sensors", metavar="CARS", help="cars with sensors (default the actuated cars)")
    parser.add_argument("--comfort-cars", metavar="CARS", help="cars whose comfort is weighted (default the "
                        "actuated cars)")
    parser.add_argument("--force-limit", type=float, default=5e3,
                        help="actuator force weighed like --acceleration-scale [N] (default 5000)")
    parser.add_argument("--acceleration-scale", type=float, default=0.1,
                        help="floor acceleration that weighs one [m/s^2] (default 0.1)")
    parser.add_argument("--stroke-scale", type=float, default=1e-3,
                        help="stroke that weighs one [m] (default 0.001)")
    parser.add_argument("--sigma", type=float, default=0.5,
                        help="closed-loop poles at grid speeds have Re(s) <= -sigma [1/s] (default 0.5)")
    parser.add_argument("--check-step", type=float, default=2.0,
                        help="spacing of the speeds at which stability is checked [m/s] (default 2)")
    parser.add_argument("--critical-scan-max", type=float,
                        help="highest speed scanned for critical speeds [m/s] (default twice the last)")
    parser.add_argument("--strouhal", type=float, default=0.1, help="St of the field (default 0.1)")
    parser.add_argument("--log-width", type=float, default=0.25, help="log-width s of the field (default 0.25)")
    parser.add_argument("--speed-ratio", type=float, default=0.8, help="V_E / U of the field (default 0.8)")
    parser.add_argument("--C_E", "--C-E", type=float, default=0.06, dest="C_E",
                        help="force coefficient C_E (default 0.06)")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _speed(value: float) -> str:
    return f"{value:.1f} m/s" if math.isfinite(value) else "none"


def _rms(value: float) -> str:
    return f"{value:8.4f}" if math.isfinite(value) else f"{'unbounded':>9s}"


def _run(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    field = BuffetingForce(speed_ratio=args.speed_ratio, strouhal=args.strouhal, log_width=args.log_width,
                           C_E=args.C_E)
    design = design_active(params, parse_range(args.speeds, "--speeds"), actuators=_cars(args.actuators, "--actuators"),
                           sensors=_cars(args.sensors, "--sensors"),
                           comfort_cars=_cars(args.comfort_cars, "--comfort-cars"), method=args.method,
                           force_limit=args.force_limit, acceleration_scale=args.acceleration_scale,
                           stroke_scale=args.stroke_scale, sigma=args.sigma, field=field,
                           check_step=args.check_step, critical_scan_max=args.critical_scan_max)
    data = design.to_dict()
    worst = data["closed_loop"]
    if not design.stable:  # a design that failed its own check: exit 1, saying where
        print(f"trainss: the closed loop is unstable at {worst['at_speed_mps']:g} m/s (largest Re(s) "
              f"{worst['max_real_part_per_s']:.3g} 1/s): the design failed its stability check", file=sys.stderr)
    if args.json:
        print_json(data)
        return 0 if design.stable else 1
    print(f"{design.method.upper()} at U = {params.U:g} m/s; actuators on car(s) "
          f"{', '.join(map(str, design.actuators))}; scheduled on {design.schedule_speeds_mps.size} speeds")
    print("W_d-weighted RMS floor acceleration [m/s^2], passive -> active (ratio)")
    if not np.all(np.isfinite(design.passive_wd_rms_mps2)):
        print(f"(passive: unbounded, the train alone is not asymptotically stable at U = {params.U:g} m/s)")
    print(f"{'car':>4s} " + " ".join(f"{p:>26s}" for p in ("front", "centre", "rear")))
    for j in range(params.n_cars):
        cells = " ".join(f"{_rms(design.passive_wd_rms_mps2[j, k])} -> {design.active_wd_rms_mps2[j, k]:7.4f} "
                         f"({design.wd_ratio[j, k]:5.3f})" for k in range(3))
        print(f"{j + 1:4d} {cells}")
    for car, (front, rear) in zip(design.actuators, design.actuator_rms_n):
        print(f"actuator RMS force, car {car}: front {front:.0f} N, rear {rear:.0f} N "
              f"(limit {design.force_limit_n:g} N)")
    print(f"closed loop {'stable' if design.stable else 'UNSTABLE'} over {worst['speeds_mps'][0]:g}-"
          f"{worst['speeds_mps'][1]:g} m/s: largest Re(s) {worst['max_real_part_per_s']:.3f} 1/s at "
          f"{worst['at_speed_mps']:g} m/s")
    print(f"first critical speed: passive {_speed(design.critical_speed_passive_mps)} "
          f"({design.critical_type_passive}), active {_speed(design.critical_speed_active_mps)} "
          f"({design.critical_type_active}; scanned up to {design.critical_scan_max_mps:g} m/s)")
    return 0 if design.stable else 1


COMMANDS = [Command("design-active", "active lateral suspension (LQG or H-infinity) against tunnel buffeting",
                    _add, _run)]
