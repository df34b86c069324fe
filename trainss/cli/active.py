"""``trainss design-active``: an active lateral suspension against random tunnel buffeting."""

from __future__ import annotations

import argparse
import math
import sys

import control
import numpy as np

from ..active import METHODS, Hardware, MixsynWeights, design_active
from ..active.export import save_controller
from ..buffeting import BuffetingForce
from ._common import Command, UsageError, add_train_arguments, parse_range, print_json, train_from_args


def _cars(text: str | None, option: str) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise UsageError(f"{option} {text!r} is not a comma-separated list of car numbers") from None


def _pairs(text: str | None, option: str) -> dict | None:
    """KEY=VALUE,KEY=VALUE as a dict of floats."""
    if text is None:
        return None
    out = {}
    for item in (t.strip() for t in text.split(",") if t.strip()):
        key, sep, value = item.partition("=")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise UsageError(f"{option} {text!r}: {item!r} is not KEY=NUMBER") from None
        if not sep:
            raise UsageError(f"{option} {text!r}: {item!r} is not KEY=NUMBER")
    return out


def _weight(text: str | None, option: str) -> control.TransferFunction | None:
    """``K`` as the constant K, ``K,F_HZ`` as the low-pass K / (1 + s / (2 pi F_HZ))."""
    if text is None:
        return None
    try:
        numbers = [float(t) for t in text.split(",")]
    except ValueError:
        raise UsageError(f"{option} {text!r} is not K or K,F_HZ (numbers)") from None
    if len(numbers) == 1:
        return control.tf([numbers[0]], [1.0])
    if len(numbers) == 2 and numbers[1] > 0:
        return control.tf([numbers[0]], [1.0 / (2 * math.pi * numbers[1]), 1.0])
    raise UsageError(f"{option} {text!r} is not K or K,F_HZ (F_HZ > 0)")


def _mixsyn(args: argparse.Namespace) -> MixsynWeights | None:
    weights = {name: _weight(getattr(args, f"mixsyn_{name.lower()}"), f"--mixsyn-{name.lower()}")
               for name in ("W1", "W2", "W3")}
    return None if all(w is None for w in weights.values()) else MixsynWeights(**weights)


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--method", choices=METHODS, default="lqg",
                        help="LQG on the floor accelerations, H-infinity on the W_d-weighted ones, or skyhook "
                             "gains tuned by IPOPT")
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
    parser.add_argument("--sensor-noise", metavar="KEY=DENSITY,...",
                        help="sensor noise densities per sqrt(Hz): stroke [m], velocity [m/s], acceleration "
                             "[m/s^2] (default stroke=1e-5,velocity=1e-4,acceleration=1e-3)")
    parser.add_argument("--actuator-lag-hz", type=float, help="first-order lag of every actuator [Hz] (default none)")
    parser.add_argument("--sensor-lag-hz", type=float, help="first-order lag of every sensor [Hz] (default none)")
    parser.add_argument("--delay-s", type=float, default=0.0, help="delay of the commands [s] (default 0)")
    parser.add_argument("--sample-hz", type=float,
                        help="sample rate of a discrete-time controller [Hz] (default continuous)")
    parser.add_argument("--saturation", type=float,
                        help="actuator force saturation [N], checked against the peak force (default 3 x "
                             "--force-limit)")
    parser.add_argument("--stroke-limit", type=float, help="stroke clearance [m], checked against the peak stroke")
    parser.add_argument("--uncertainty", metavar="FIELD=SPREAD,...",
                        help="relative half-ranges of train fields for the robust-stability check, e.g. "
                             "rho_car=0.1,k_f=0.2,C_N=0.3")
    for name, on in (("w1", "S, the sensitivity at the measurements (strictly proper: K,F_HZ)"),
                     ("w2", "K S, the commands (a nonzero constant K makes the problem regular)"),
                     ("w3", "T, the complementary sensitivity")):
        parser.add_argument(f"--mixsyn-{name}", metavar="K[,F_HZ]",
                            help=f"H-infinity on mixed-sensitivity weights: the weight on {on}, the constant K or "
                                 "the low-pass K / (1 + s / (2 pi F_HZ)), design units (mm, mm/s, mm/s^2; kN)")
    parser.add_argument("--controller-order", type=int, metavar="N",
                        help="H-infinity: cut each controller to N states by balanced truncation (default: not cut)")
    parser.add_argument("--meet-limits", action="store_true",
                        help="LQG: weigh the force more where a speed would break the force RMS limit or the "
                             "saturation (default: check and report the limits)")
    parser.add_argument("--save-controller", metavar="FILE.mat",
                        help="write the controller and the plant per schedule speed to a .mat file")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _speed(value: float) -> str:
    return f"{value:.1f} m/s" if math.isfinite(value) else "none"


def _unproved(design) -> str:
    """Where the certificate failed: the loop's largest Re(s) on a scan of those intervals."""
    found = [(design.schedule.abscissa(float(U)), float(U)) for a, b in design.certificate.failed_mps
             for U in np.linspace(a, b, 41)]
    worst, at = max(found)
    where = ", ".join(f"{a:g}-{b:g}" for a, b in design.certificate.failed_mps)
    if worst >= 0:
        return (f"the closed loop is unstable at {at:g} m/s, between the check speeds (largest Re(s) "
                f"{worst:.3g} 1/s; the certificate fails on {where} m/s)")
    ill = design.certificate.ill_conditioned_mps
    why = ("; the loop's eigenvectors are too ill-conditioned there for any step (on "
           + ", ".join(f"{a:g}-{b:g}" for a, b in ill) + " m/s)") if ill else ""
    return f"the closed loop's stability between the check speeds could not be proved on {where} m/s{why}"


def _db(value: float) -> str:
    return f"{value:.2f} dB" if math.isfinite(value) else "inf"


def _rms(value: float) -> str:
    return f"{value:8.4f}" if math.isfinite(value) else f"{'unbounded':>9s}"


def _run(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    field = BuffetingForce(speed_ratio=args.speed_ratio, strouhal=args.strouhal, log_width=args.log_width,
                           C_E=args.C_E)
    hardware = Hardware(actuator_lag_hz=args.actuator_lag_hz, sensor_lag_hz=args.sensor_lag_hz,
                        delay_s=args.delay_s, sample_hz=args.sample_hz, saturation_n=args.saturation)
    design = design_active(params, parse_range(args.speeds, "--speeds"), actuators=_cars(args.actuators, "--actuators"),
                           sensors=_cars(args.sensors, "--sensors"),
                           comfort_cars=_cars(args.comfort_cars, "--comfort-cars"), method=args.method,
                           force_limit=args.force_limit, acceleration_scale=args.acceleration_scale,
                           stroke_scale=args.stroke_scale, sigma=args.sigma, field=field,
                           check_step=args.check_step, critical_scan_max=args.critical_scan_max,
                           sensor_noise=_pairs(args.sensor_noise, "--sensor-noise"), hardware=hardware,
                           stroke_limit=args.stroke_limit, uncertainty=_pairs(args.uncertainty, "--uncertainty"),
                           meet_limits=args.meet_limits, hinf_weights=_mixsyn(args),
                           controller_order=args.controller_order)
    data = design.to_dict()
    worst = data["closed_loop"]
    failures = []
    if not np.all(design.closed_loop_stable):  # a design that failed its own check: exit 1, saying where
        failures.append(f"the closed loop is unstable at {worst['at_speed_mps']:g} m/s (largest Re(s) "
                        f"{worst['max_real_part_per_s']:.3g} 1/s): the design failed its stability check")
    elif design.certificate is not None and not design.certificate.certified:
        failures.append(_unproved(design))
    failures += design.per_speed.violations()
    if design.robustness is not None and not design.robustness.robustly_stable:
        failures.append("the closed loop is unstable at a corner of the parameter uncertainty")
    if args.save_controller:
        save_controller(design, args.save_controller)
    if failures:
        print("trainss: " + "; ".join(failures), file=sys.stderr)
    status = 1 if failures else 0
    if args.json:
        print_json(data)
        return status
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
    report = design.per_speed
    print(f"over {report.speeds_mps[0]:g}-{report.speeds_mps[-1]:g} m/s: largest actuator RMS "
          f"{np.max(report.force_rms_n):.0f} N (limit {report.force_limit_n:g}), largest expected peak "
          f"{np.max(report.peak_force_n):.0f} N (saturation {report.saturation_n:g}), largest RMS stroke "
          f"{np.max(report.stroke_rms_m) * 1e3:.3f} mm: {'within' if report.within_limits else 'NOT within'} "
          "the limits")
    if design.robustness is not None:
        r = design.robustness
        for at in ("actuators", "sensors"):
            print(f"smallest margins at the {at}: disk {_db(np.nanmin(r.values(at, 'disk_gain_db')))} / "
                  f"{np.nanmin(r.values(at, 'disk_phase_deg')):.1f} deg, "
                  f"gain {_db(np.min(r.values(at, 'gain_margin_db')))}, "
                  f"phase {np.min(r.values(at, 'phase_margin_deg')):.1f} deg, delay "
                  f"{np.min(r.values(at, 'delay_margin_s')) * 1e3:.3g} ms")
    for U, info in zip(design.schedule_speeds_mps, data["schedule"].get("hinf", [])):
        cut = info.get("reduction")
        if cut is not None:
            print(f"H-infinity controller at {U:g} m/s: order {cut['full_order']} -> {cut['order']}, "
                  f"||K - K_r||_inf {cut['error_norm']:.3g} (bound {cut['error_bound']:.3g}) N per SI unit, "
                  f"||T_zw||_inf {cut['achieved_norm_full']:.4g} -> {cut['achieved_norm']:.4g}")
    if design.certificate is not None:
        c = design.certificate
        print(f"stability between check speeds: {'proved' if c.certified else 'NOT proved'} over "
              f"{c.range_mps[0]:g}-{c.range_mps[1]:g} m/s ({c.nodes} eigen-solves)")
    return status


COMMANDS = [Command("design-active", "active lateral suspension (LQG or H-infinity) against tunnel buffeting",
                    _add, _run)]
