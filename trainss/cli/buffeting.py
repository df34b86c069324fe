"""``trainss buffeting``: RMS and comfort of every car under random tunnel buffeting."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
from pathlib import Path

import numpy as np

from .._limits import buffeting_report_bytes, require_memory
from .._validity import speed_footnote, speed_warning
from ..buffeting import COHERENCES, BuffetingForce, buffeting_response
from ..comfort import en12299_comfort_class, sperling_comfort_class
from ._common import Command, UsageError, add_train_arguments, config_table, parse_values, print_json, train_from_args

_UNITS = {"mps": (1.0, "m/s"), "kmh": (3.6, "km/h")}
_FLAGS = {"strouhal": "strouhal", "log_width": "log_width", "speed_ratio": "speed_ratio", "C_E": "C_E",
          "coherence": "coherence", "kappa": "kappa"}


def _add(parser: argparse.ArgumentParser) -> None:
    add_train_arguments(parser)
    parser.add_argument("--speeds", metavar="LIST",
                        help="train speeds U [m/s]: numbers and START:STOP:STEP ranges separated by commas, in "
                             "any order (e.g. 83.3,97.2,111.1 or 140:40:-20; default: the preset's U alone)")
    parser.add_argument("--units", choices=tuple(_UNITS), default="mps",
                        help="speed unit of the text table (mps or kmh; --speeds and --json stay m/s)")
    parser.add_argument("--strouhal", type=float, help="St = 2 a f_E / U (default 0.1)")
    parser.add_argument("--log-width", type=float, help="log-width s of the force spectrum around f_E (default 0.25)")
    parser.add_argument("--speed-ratio", type=float, help="convection speed V_E / U (default 0.8)")
    parser.add_argument("--C_E", "--C-E", type=float, dest="C_E", help="force coefficient C_E (default 0.06)")
    parser.add_argument("--coherence", choices=COHERENCES,
                        help="frozen field (default) or Corcos coherence decay (needs --kappa)")
    parser.add_argument("--kappa", type=float, help="Corcos decay parameter kappa (> 0)")
    parser.add_argument("--table-csv", metavar="PATH",
                        help="the field's spectrum as a CSV file with columns frequency_hz, psd [(N/m)^2/Hz] "
                             "(as table_csv in the config's [buffeting] table)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--no-progress", action="store_true",
                        help="hide the progress bar (shown on a terminal once a run has taken 2 s)")


def _read_csv(path: Path, what: str, columns: tuple[str, ...], optional: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """The named columns (and those of ``optional`` it has) of a CSV file with a header, as float arrays."""
    try:
        with open(path, newline="") as handle:
            rows = list(csv.DictReader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read the {what} CSV {str(path)!r}: {getattr(exc, 'strerror', None) or exc}") \
            from None
    found = set(rows[0]) if rows else set()
    if not set(columns) <= found:
        raise UsageError(f"the {what} CSV {str(path)!r} needs a header with columns {', '.join(columns)}; "
                         f"found {sorted(found)}")
    try:
        return {name: np.array([float(row[name]) for row in rows]) for name in columns + optional if name in found}
    except (TypeError, ValueError):
        raise UsageError(f"the {what} CSV {str(path)!r} has a value that is not a number") from None


def _read_spectrum(path: Path) -> dict:
    """table_f_hz and table_psd from a CSV file with columns frequency_hz, psd."""
    data = _read_csv(path, "spectrum", ("frequency_hz", "psd"))
    return {"table_f_hz": tuple(data["frequency_hz"]), "table_psd": tuple(data["psd"])}


def _read_car_forces(path: Path, n_cars: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Frequencies, car side-force PSDs (N, n_f) and the optional coherence of car j with car j + 1
    from a CSV with rows frequency_hz, car, psd[, coherence]."""
    data = _read_csv(path, "car force", ("frequency_hz", "car", "psd"), optional=("coherence",))
    cars = data["car"]
    if not np.all(np.isin(cars, np.arange(1, n_cars + 1))) or set(cars.astype(int)) != set(range(1, n_cars + 1)):
        raise UsageError(f"the car force CSV {str(path)!r} must give every car 1..{n_cars} (and no other); "
                         f"found cars {sorted(set(cars.tolist()))}")
    order = np.lexsort((data["frequency_hz"], cars))
    f = data["frequency_hz"][order].reshape(n_cars, -1) if order.size % n_cars == 0 else None
    if f is None or not np.all(f == f[0]):
        raise UsageError(f"the car force CSV {str(path)!r} must give every car at the same frequencies")
    psd = data["psd"][order].reshape(n_cars, -1)
    coherence = data["coherence"][order].reshape(n_cars, -1)[:-1] if "coherence" in data else None
    return f[0], psd, coherence


def _field(args: argparse.Namespace, params) -> BuffetingForce:
    """The field of the config's [buffeting] table, then of the command's flags (applied last)."""
    allowed = [f.name for f in dataclasses.fields(BuffetingForce)]
    files = ("table_csv", "car_force_csv")
    values: dict = {}
    table: dict = {}
    if args.config:
        table = config_table(args.config, "buffeting")
        unknown = sorted(set(table) - set(allowed) - set(files))
        if unknown:
            raise UsageError(f"[buffeting] in {args.config} has unknown key(s) {unknown}; allowed: "
                             f"{', '.join(allowed + list(files))}")
    paths = {key: Path(str(table.pop(key))) for key in files if key in table}
    paths = {key: path if path.is_absolute() else Path(args.config).parent / path for key, path in paths.items()}
    if args.table_csv:
        paths["table_csv"] = Path(args.table_csv)
    if "table_csv" in paths:
        values.update(_read_spectrum(paths["table_csv"]))
    values.update({k: tuple(v) if isinstance(v, list) else v for k, v in table.items()})
    values.update({field: getattr(args, flag) for flag, field in _FLAGS.items() if getattr(args, flag) is not None})
    if values.get("kappa") is not None and values.get("coherence", "frozen") != "corcos":
        raise UsageError(f"--kappa {values['kappa']!r} needs --coherence corcos")
    if "car_force_csv" not in paths:
        return BuffetingForce(**values)
    if "table_speed_mps" not in values or "table_csv" in paths:
        raise UsageError("car_force_csv needs table_speed_mps (the train speed of the measurement) and no table_csv")
    speed = values.pop("table_speed_mps")
    f, psd, coherence = _read_car_forces(paths["car_force_csv"], params.n_cars)
    return BuffetingForce.from_car_forces(params.replace(U=float(speed)), f, psd, neighbour_coherence=coherence,
                                          **values)


def _run(args: argparse.Namespace) -> int:
    params = train_from_args(args, other_tables=("buffeting",))
    speeds = parse_values(args.speeds, "--speeds") if args.speeds else None
    if speeds is not None and np.any(speeds <= 0):
        raise UsageError(f"--speeds = {args.speeds!r}: train speeds must be > 0 m/s")
    force = _field(args, params)
    if args.json:         # the report itself: lists of Python numbers, then their text
        count = 1 if speeds is None else speeds.size
        require_memory(f"the JSON report of {count} speeds of a {params.n_cars}-car train",
                       buffeting_report_bytes(count, params.n_cars))
    result = buffeting_response(params, force, speeds, keep_psd=False, progress=not args.no_progress)
    if result.warnings:
        more = len(result.warnings) - 1
        print(f"trainss: note: {result.warnings[0]}" + (f" (and {more} more warning(s); see 'warnings' "
              "in --json)" if more else ""), file=sys.stderr)
    if args.json:
        print_json(result.to_dict())
        return 0
    scale, unit = _UNITS[args.units]
    # the grid's convergence exists only where there is a stationary response
    computed = np.isfinite(result.grid_change)
    change = (f"largest half-grid change {np.max(result.grid_change[computed]):.2g}" if computed.any()
              else "no speed computed (none has a stationary response), so nothing to converge")
    spectrum = (f"tabulated spectrum, V_E/U = {force.speed_ratio:g}" if force.is_tabulated else
                f"St = {force.strouhal:g}, s = {force.log_width:g}, V_E/U = {force.speed_ratio:g}, C_E = {force.C_E:g}")
    extras = ([f"intensity {', '.join(f'{v:g}' for v in force.intensity)}"] if force.intensity else []) + \
        ([f"wake load C_W = {force.wake_C_W:g} at St_W = {force.wake_strouhal:g}"] if force.has_wake else [])
    print(f"{params.n_cars} cars, {force.coherence} field: {spectrum}{''.join('; ' + e for e in extras)}; "
          f"grid: {result.grid}, {change}")
    method = (f"classic, {result.wz_resolution_hz:g} Hz lines" if result.wz_method == "classic" else "spectral")
    print("W_d-weighted RMS floor acceleration [m/s^2] of each car at its worst floor point (named); the largest "
          f"lateral part of N_MV (6 a_YP95) and Sperling Wz ({method}) of any car and point, with their classes")
    header = f"{'U [' + unit + ']':>9s} {'f_E [Hz]':>9s} " + " ".join(f"{'car ' + str(j + 1):>13s}"
                                                                      for j in range(result.n_cars))
    print(header + f" {'N_MV lat':>8s} {'EN 12299':<18s} {'max Wz':>7s} Sperling")
    flagged = {float(U) for U, w in ((U, speed_warning(U)) for U in result.speeds_mps) if w}
    n_mv_lateral = result.n_mv_lateral
    assert n_mv_lateral is not None  # EN 12299's statistics are computed by default (en12299=True)
    for i, speed in enumerate(result.speeds_mps):
        mark = "*" if float(speed) in flagged else " "
        if not result.stable[i]:
            why = ("marginal (undamped): no stationary response, it grows without bound"
                   if result.stability[i] == "marginal" else "unstable: no stationary response")
            print(f"{speed * scale:9.2f}{mark}{result.f_E_hz[i]:8.4f}  {why}")
            continue
        if result.not_computed[i]:
            print(f"{speed * scale:9.2f}{mark}{result.f_E_hz[i]:8.4f}  not computed: {result.not_computed[i]}")
            continue
        worst = result.worst_position()[i]
        cells = " ".join(f"{result.a_wd_rms_mps2[i, j, p]:7.4f} {result.positions[p]:<5.5s}"
                         for j, p in enumerate(worst))
        n_mv = float(np.max(n_mv_lateral[i]))
        wz = float(np.max(result.wz[i]))
        print(f"{speed * scale:9.2f}{mark}{result.f_E_hz[i]:8.4f} {cells} {n_mv:8.2f} "
              f"{en12299_comfort_class(n_mv):<18s} {wz:7.3f} {sperling_comfort_class(wz)}")
    if flagged:
        print(speed_footnote(scale, unit))
    return 0


COMMANDS = [Command("buffeting", "RMS and ride comfort of every car under random tunnel buffeting", _add, _run)]
