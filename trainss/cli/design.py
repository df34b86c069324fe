"""``trainss design-dampers``: optimal dampers against the force at c_ph,min, or for comfort."""

from __future__ import annotations

import argparse

import numpy as np

from ..buffeting import BuffetingForce
from ..design import BAND_CENTRES, BOGIE_DAMPERS, DAMPERS, LAYOUTS, OBJECTIVES, TIES, design_band, design_dampers
from ..forcing import TravellingForce
from ..track import GERMAN_SPECTRA, TrackIrregularity
from ._common import Command, UsageError, add_train_arguments, parse_range, print_json, train_from_args


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--vars", default=None,
                        help=f"comma-separated design variables from {', '.join(DAMPERS)} (the paper's car) or "
                             f"{', '.join(BOGIE_DAMPERS)} (a bogie train; c_yaw_sec its secondary yaw dampers); "
                             "default: all of the train's")
    parser.add_argument("--layout", default="uniform", choices=LAYOUTS,
                        help="one value for the train, or one per car/joint")
    parser.add_argument("--budget", default="baseline",
                        help="total damping budget in N s/m, 'baseline' (the train's own) or 'none'")
    parser.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI",
                        help="bounds of one design variable, SI (repeatable; default 0 and the whole budget, "
                             "or 10 x 7.66e4 N s/m with --budget none)")
    parser.add_argument("--ties", default="none", choices=TIES,
                        help="for trains that run both ways: c_f = c_b per car ('car') or symmetric about "
                             "the train's middle ('mirror')")
    parser.add_argument("--sigma", type=float, default=0.1,
                        help="stability margin: every eigenvalue has Re(s) <= -sigma [1/s]")
    parser.add_argument("--objective", default="peak", choices=OBJECTIVES,
                        help="peak sinusoid response, H2 norm, or W_d-weighted comfort under random buffeting")
    parser.add_argument("--car", type=int, help="comfort: the car to improve (default the worst car)")
    parser.add_argument("--track", choices=tuple(GERMAN_SPECTRA), metavar="SPECTRUM",
                        help=f"comfort on a bogie train: the track alignment spectrum ({', '.join(GERMAN_SPECTRA)}) "
                             "as a source beside the buffeting field (e.g. --preset hs-bogie)")
    parser.add_argument("--yaw-weight", type=float, default=0.0,
                        help="length [m] weighting yaw in each car's amplitude")
    parser.add_argument("--wavelength", type=float,
                        help="force wavelength lambda_E [m] (default 2 car lengths; not for comfort)")
    parser.add_argument("--C_E", "--C-E", type=float, default=0.06, dest="C_E",
                        help="force coefficient C_E (default 0.06)")
    parser.add_argument("--speeds", help="force speeds START:STOP:STEP [m/s] (default c_ph,min +- band); "
                                         "comfort: train speeds (default 0.6 U .. U)")
    parser.add_argument("--band", type=float, default=0.1, help="relative half-width of the speed band")
    parser.add_argument("--band-from", default="undamped", choices=BAND_CENTRES,
                        help="centre of the default band: c_ph,min without dampers, or the damped "
                             "train's own peak speed")
    parser.add_argument("--n-speeds", type=int, default=11, help="speeds in the band")
    parser.add_argument("--starts", type=int, default=3, help="IPOPT starting points")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random starting points")
    parser.add_argument("--no-verify", action="store_true", help="skip the verification")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _budget(text: str):
    if text.lower() == "none":
        return None
    if text == "baseline":
        return text
    try:
        return float(text)
    except ValueError:
        raise UsageError(f"--budget {text!r} is not a number, 'baseline' or 'none'") from None


def _bounds(items: list[str]) -> dict:
    bounds = {}
    for item in items:
        name, _, span = item.partition("=")
        parts = span.split(":")
        try:
            lo, hi = (float(v) for v in parts)
        except ValueError:
            raise UsageError(f"--bound {item!r} is not NAME=LO:HI (numbers in SI)") from None
        bounds[name.strip()] = (lo, hi)
    return bounds


def _band_note(params, force: TravellingForce, speeds: np.ndarray, band: float, n_speeds: int) -> tuple:
    """The damped train's own peak speed, and a note when the design band misses it."""
    damped = design_band(params, band, n_speeds, around="damped", force=force)
    peak = float(damped[n_speeds // 2]) if n_speeds % 2 else float(damped.mean())
    if speeds.min() <= peak <= speeds.max():
        return peak, None
    return peak, (f"the baseline train's largest response is at V_E = {peak:.1f} m/s, outside the design band "
                  f"{speeds.min():.1f}-{speeds.max():.1f} m/s (c_ph,min of the train without dampers); "
                  "--band-from damped centres the band on it")


def _run(args: argparse.Namespace) -> int:
    params = train_from_args(args)
    variables = None if args.vars is None else [v.strip() for v in args.vars.split(",") if v.strip()]
    if args.track and args.objective != "comfort":
        raise UsageError("--track is a source of --objective comfort")
    track = TrackIrregularity(args.track) if args.track else None
    speeds = parse_range(args.speeds, "--speeds") if args.speeds else None
    notes = []
    peak_speed = None
    force: TravellingForce | BuffetingForce
    if args.objective == "comfort":
        if args.wavelength is not None:
            raise UsageError("--wavelength is for the travelling sinusoid; --objective comfort uses the "
                             "random buffeting field")
        force = BuffetingForce(C_E=args.C_E)
    else:
        if args.car is not None:
            raise UsageError("--car is for --objective comfort")
        wavelength = args.wavelength if args.wavelength is not None else \
            2 * float(params.per_car("car_length").mean())
        force = TravellingForce(wavelength=wavelength, C_E=args.C_E)
        if speeds is None:
            speeds = design_band(params, args.band, args.n_speeds, around=args.band_from, force=force)
            peak_speed, note = _band_note(params, force, speeds, args.band, args.n_speeds)
            if note:
                notes.append(note)
    # a design without a stable optimum is a trainss.DesignError, a RunError: main prints it, status 1
    design = design_dampers(params, force, variables, layout=args.layout, budget=_budget(args.budget),
                            bounds=_bounds(args.bound), sigma=args.sigma, objective=args.objective,
                            yaw_weight=args.yaw_weight, speeds=speeds, band=args.band,
                            n_speeds=args.n_speeds, starts=args.starts, seed=args.seed,
                            verify=not args.no_verify, car=args.car, ties=args.ties, track=track)
    status = 0 if design.verified or args.no_verify else 1
    if args.json:
        data = design.to_dict()
        data["notes"] = notes
        data["damped_peak_speed_mps"] = peak_speed
        print_json(data)
        return status
    comfort = args.objective == "comfort"
    unit = "m/s^2" if comfort else "m"
    what = "train speeds" if comfort else "force speeds"
    described = f"lambda_E = {force.wavelength:g} m" if isinstance(force, TravellingForce) \
        else "random buffeting" + (f" and the {args.track} track" if args.track else "")
    print(f"{what} {design.band_mps[0]:.2f} .. {design.band_mps[1]:.2f} m/s, {described}; "
          f"IPOPT: {design.status}")
    for note in notes:
        print(f"note: {note}")
    print(f"{'':16s} {'baseline':>14s} {'optimum':>14s}   bounds (lower, upper)")
    for name in design.optimum:
        before, after = design.baseline[name], design.optimum[name]
        lo, hi = design.bounds[name]
        limits = f"   ({lo:.6g}, {hi:.6g})"
        if isinstance(after, tuple):
            for j, (b, a) in enumerate(zip(before, after), start=1):
                at = " at a bound" if min(abs(a - lo), abs(a - hi)) <= 1e-6 * max(hi, 1.0) else ""
                print(f"{name + f'[{j}]':16s} {b:14.6g} {a:14.6g}{limits}{at}")
        else:
            at = " at a bound" if min(abs(after - lo), abs(after - hi)) <= 1e-6 * max(hi, 1.0) else ""
            print(f"{name:16s} {before:14.6g} {after:14.6g}{limits}{at}")
    label = "a_Wd RMS" if comfort else "peak"
    print(f"{label + ' [' + unit + ']':16s} {design.baseline_peak_m:14.6g} {design.peak_response_m:14.6g}")
    budget = "none" if design.budget is None else f"{design.budget:.6g} N s/m"
    print(f"reduction ratio {design.reduction_ratio:.4f}; budget {budget} (used {design.budget_used:.6g}); "
          f"ties {args.ties}; spectral abscissa {design.spectral_abscissa:.4g} 1/s (margin {design.sigma:g}); "
          f"verified: {design.verified}")
    return status


COMMANDS = [Command("design-dampers", "optimal dampers against the travelling force at c_ph,min, or for comfort",
                    _add, _run)]
