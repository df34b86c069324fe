"""The trainss benchmark table: every row against its baseline, measured in this run.

Run from the repository root: ``python benchmarks/run.py`` (a few minutes on
2 cores; ``--quick`` skips the 10000- and 1000-car rows and the stability maps).
Rows:

- steady-state travelling-force response (`trainss.steady_state`, banded
  solves) for N = 10, 100, 200, 1000, 10000 cars at 1000 force speeds, against
  a dense numpy solve per speed and `control.frequency_response` on
  `trainss.plant` (where they fit in memory), and the fitted growth exponent
  of our time in N;
- the banded LU loop against a vectorised block-Thomas alternative;
- dispersion of the infinite train at 1e5 k (benchmarks/bench_dispersion.py);
- eigenvalues of a 16-car train at 1000 speeds from the speed model
  (benchmarks/bench_speed_model.py);
- `onsets` of a 100-car train and `first_onset` of 100, 200 and 1000 cars
  (benchmarks/bench_long_onsets.py), and the same `onsets` in the default
  environment against ``OPENBLAS_NUM_THREADS=1`` (fresh interpreters);
- the 100 x 100 (U x k_theta) stability map of 5 cars and the 50 x 50
  (C_N x k_theta) first-critical-speed map of 16 cars
  (benchmarks/bench_stability_map.py);
- random-buffeting RMS of every car at 100 speeds (`trainss.buffeting_response`)
  for 16 and 200 cars against per-frequency baselines (benchmarks/bench_buffeting.py);
- the ride response of the 16-car bogie train under buffeting and the track at 100
  speeds (`trainss.ride_response`) against a dense solve per frequency
  (benchmarks/bench_ride.py);
- `onsets` of the 16-car bogie train `hs-bogie` over 0:400:4 and its steady
  state for N = 100, 200, 1000 (and 10000) cars at 200 force speeds with the
  growth exponent in N (benchmarks/bench_bogie.py);
- an active suspension for 16 cars, LQG on the tail car, 21 schedule speeds, with its margins,
  limits and certificate, against the replaced path (benchmarks/bench_active.py);
- a 1000-car, 1e4-step time response (`trainss.solvers.integrate`) and
  `control.forced_response` on a 200-car train;
- peak memory (tracemalloc: Python and numpy allocations of this process) of
  each of our runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_long_trains as long_trains

MB = 1024.0**2
GOALS = {"n1000_s": 2.0, "control_ratio_n200": 100.0, "exponent": 1.1, "n10000_bytes": 1024 * MB}


def _fmt_s(seconds) -> str:
    if seconds is None:
        return "-"
    return f"{seconds:.3g}"


def _ratio(base, ours) -> str:
    return "-" if base is None else f"{base / ours:,.0f}x"


def _row(task: str, ours_s: float, memory: float | None, baseline: str, base_s, note: str) -> str:
    mem = "-" if memory is None else f"{memory / MB:.0f}"
    return (f"| {task} | {_fmt_s(ours_s)} | {mem} | {baseline} | {_fmt_s(base_s)} | "
            f"{_ratio(base_s, ours_s)} | {note} |")


def _dispersion_rows() -> list[str]:
    import math

    import bench_dispersion

    from trainss import dispersion, preset

    r = bench_dispersion.measure()
    k = np.linspace(-math.pi, math.pi, r["points"])
    memory = long_trains.peak_memory(lambda: dispersion(preset("sakuma2008-table1-air", U=166.0), k))
    return [_row("dispersion, 1e5 k in [-pi, pi], both modes (`trainss.dispersion`)", r["ours_s"], memory,
                 "per-k `numpy.roots` loop", r["loop_s"],
                 f"best of {r['repeats']}; baseline best of {r['loop_repeats']} on {r['loop_points']} k, scaled; "
                 f"max rel. difference {r['difference']:.0e}; the k < 0 half mirrored from k > 0"),
            _row("dispersion, 1e5 k in [0, pi] (every k solved)", r["one_sided_s"], None,
                 "per-k `numpy.roots` loop", r["loop_s"], "same baseline")]


def _stability_map_rows(points: int = 100) -> list[str]:
    import bench_stability_map

    r = bench_stability_map.measure_loci(points)
    return [
        _row(f"stability map {points} x {points} (U x k_theta), 5 cars, 2 worker processes", r["two_workers_s"],
             None, "per-point eigvals loop (no onsets)", r["baseline_s"],
             f"baseline on 1/{r['share']} of the columns, scaled; memory: workers not traced"),
        _row(f"stability map {points} x {points}, serial in this process", r["serial_s"], None,
             "per-point eigvals loop (no onsets)", r["baseline_s"], "same baseline"),
    ]


def _critical_map_rows(points: int = 50) -> list[str]:
    import bench_stability_map

    r = bench_stability_map.measure_critical(points)
    routes = ", ".join(f"{name} {count}" for name, count in sorted(r["routes"].items(), key=lambda x: -x[1]))
    agreement = (f"baseline on {r['baseline_columns']} of {r['columns']} columns, scaled; critical speeds equal "
                 f"to {r['max_difference']:.0e} m/s, {r['type_mismatches']} type mismatches")
    task = (f"first critical speed, 16 cars, {points} C_N x {points} k_theta, speeds 0:400:4 "
            f"(`trainss.stability_map`)")
    return [
        _row(f"{task}, 2 worker processes", r["two_workers_s"], None,
             "per column: eigvals at every speed + bisection (the replaced path), 2 cores",
             0.5 * r["baseline_serial_s"],
             f"{agreement}; its 2-core time taken as half its serial time; goal < "
             f"{bench_stability_map.CRITICAL_GOAL_S:.0f} s and >= {bench_stability_map.CRITICAL_GOAL_RATIO:.0f}x"),
        _row(f"{task}, serial", r["serial_s"], None, "the same, serial", r["baseline_serial_s"],
             f"routes of the {r['columns']} columns: {routes}"),
    ]


def _long_onset_rows(with_1000: bool) -> list[str]:
    import bench_long_onsets

    r = bench_long_onsets.measure_onsets()
    t = bench_long_onsets.measure_threads()
    rows = [_row(f"onsets, N = {r['n_cars']}, 0:400:10 (`trainss.onsets`, {r['onsets']} onsets)", r["ours_s"], None,
                 "eigvals at every speed + bisection of every rise (the replaced path)", r["baseline_s"],
                 f"baseline grid timed in full, {r['bisected']} of {r['rises']} bisections timed and scaled; "
                 f"largest difference {r['difference']:.0e} m/s; goal < {bench_long_onsets.ONSETS_GOAL_S:.0f} s"),
            _row(f"onsets, N = {t['n_cars']}, 0:400:10, default BLAS threads (fresh interpreter)", min(t["default_s"]),
                 None, "the same with `OPENBLAS_NUM_THREADS=1`", min(t["single_s"]),
                 f"best of {len(t['default_s'])} each, alternately: default "
                 f"{', '.join(f'{x:.1f}' for x in t['default_s'])} s, one thread "
                 f"{', '.join(f'{x:.1f}' for x in t['single_s'])} s; default / one thread = {t['ratio']:.2f} "
                 f"(goal <= {bench_long_onsets.THREADS_GOAL_RATIO})")]
    for n in (100, 200) + ((1000,) if with_1000 else ()):
        f = bench_long_onsets.measure_first(n, dense=n <= 200)
        if f.get("dense_estimated"):
            note = (f"{f['type']} at {f['U']:.4f} m/s; dense scan estimated from one 400-car solve scaled as "
                    f"(4N)^3 ({f['dense_solve_s']:.0f} s a solve); goal < {bench_long_onsets.LONG_GOAL_S:.0f} s")
        else:
            note = (f"{f['type']} at {f['U']:.4f} m/s, dense {f['dense_type']} at {f['dense_U']:.4f} m/s; "
                    "includes the dense check at the two grid speeds around the onset")
        rows.append(_row(f"first onset, N = {n}, 0:400:10 (`trainss.first_onset`, banded)", f["ours_s"], None,
                         "dense scan (4N x 4N eigvals per speed, Newton in the interval)", f["dense_s"], note))
    return rows


def _speed_model_row() -> str:
    import bench_speed_model

    r = bench_speed_model.measure()
    return _row(f"eigenvalues at {r['n_speeds']} speeds, N = {r['n_cars']} (`SpeedModel.eigenvalues`)", r["ours_s"],
                None, "re-assemble + `scipy.linalg.eigvals` per speed", r["baseline_s"],
                f"best of 3; largest spectral mismatch {r['mismatch']:.0e} of the spectral radius")


def _buffeting_rows(n_speeds: int = 100) -> list[str]:
    import bench_buffeting

    rows = []
    for n_cars in (16, 200):
        r = bench_buffeting.measure(n_cars, n_speeds)
        task = (f"buffeting RMS of every car, N = {n_cars}, {n_speeds} speeds (`trainss.buffeting_response`, "
                f"{r['grid']} grid, {r['grid_points']:.0f} frequencies per speed)")
        for name, label in (("naive", "per frequency: `generalized_forces` + dense `numpy.linalg.solve`"),
                            ("harmonic", "per speed: `solvers.harmonic_response` on the same grid (y only)")):
            scaled = (f"timed on {r[f'{name}_speeds']} speeds, scaled; "
                      if r[f"{name}_speeds"] < n_speeds else "")
            rows.append(_row(task, r["ours_s"], None, label, r[f"{name}_s"],
                             f"{scaled}max rel. difference of y RMS {r[f'{name}_difference']:.0e}; "
                             f"goal < {bench_buffeting.GOALS[n_cars]:g} s"))
    return rows


def _ride_rows(n_speeds: int = 100) -> list[str]:
    import bench_ride

    r = bench_ride.measure(16, n_speeds)
    scaled = f"timed on {r['dense_speeds']} speeds, scaled; " if r["dense_speeds"] < n_speeds else ""
    return [_row(f"ride response, 16-car hs-bogie, buffeting + track, {n_speeds} speeds (`trainss.ride_response`, "
                 f"{r['grid_points']:.0f} frequencies per speed, without a_YP95)", r["ours_s"], None,
                 "per speed the plant, per frequency a dense solve of (i w - A) X = B L", r["dense_s"],
                 f"{scaled}max rel. difference of the combined W_d RMS {r['difference']:.0e}; "
                 f"CPU {r['ours_cpu_s']:.1f} s; goal < "
                 f"{bench_ride.GOAL_S:g} s; one speed with EN 12299's a_YP95: {r['en12299_one_speed_s']:.1f} s")]


def _bogie_rows(with_10000: bool) -> list[str]:
    import bench_bogie

    r = bench_bogie.measure_onsets()
    rows = [_row(f"onsets, {r['n_cars']}-car hs-bogie ({r['states']} states), 0:400:4 (`trainss.onsets`, "
                 f"{r['onsets']} onsets)", r["ours_s"], None,
                 "eigvals at every speed + bisection of every rise (the replaced path)", r["baseline_s"],
                 f"largest difference {r['difference']:.0e} m/s; goal < {bench_bogie.ONSETS_GOAL_S:g} s")]
    s = bench_bogie.measure_steady_state((100, 200, 1000, 10000) if with_10000 else (100, 200, 1000))
    for row in s["rows"]:
        note = row["dense_note"]
        if row["dense_difference"] is not None:
            note = f"{note}; max rel. difference {row['dense_difference']:.0e}".lstrip("; ")
        rows.append(_row(f"steady state, hs-bogie N = {row['n_cars']}, {row['n_speeds']} speeds "
                         "(`trainss.steady_state`, banded)", row["ours_s"], row["ours_peak_bytes"],
                         "dense `numpy.linalg.solve` of the 7N x 7N dynamic stiffness per speed", row["dense_s"],
                         note))
    rows[-1] = rows[-1][:-2] + (f"; growth exponent in N {s['exponent']:.2f} "
                                f"(goal <= {bench_bogie.EXPONENT_GOAL}) |")
    return rows


def _active_rows() -> list[str]:
    import bench_active

    r = bench_active.measure()
    scaled = f"eigen loop timed on {r['baseline_eigen_speeds']} of {r['check_speeds']} check speeds, scaled; "
    return [_row(f"active suspension, N = {r['n_cars']}, LQG on the tail car, {r['n_speeds']} schedule speeds "
                 f"(`trainss.design_active`: margins, limits per speed, certificate)", r["ours_s"], None,
                 "the replaced path: `control.interconnect` + eigvals per check speed, every car's statistics with "
                 "W_d states", r["baseline_s"],
                 f"{scaled}largest Re(s) differs by {r['abscissa_difference']:.0e} 1/s; certified {r['certified']}; "
                 f"goal < {bench_active.GOAL_S:g} s")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="skip N = 10000 (paper car and bogie), the 1000-car onset and the stability maps")
    parser.add_argument("--speeds", type=int, default=1000, help="force speeds per steady-state row")
    args = parser.parse_args()
    started = time.perf_counter()
    load_before = os.getloadavg()[0]

    cars = (10, 100, 200, 1000) if args.quick else (10, 100, 200, 1000, 10000)
    steady = [long_trains.steady_state_row(n, args.speeds) for n in cars]
    lines = ["| task | ours (s) | ours peak memory (MB) | baseline | baseline (s) | speed-up | note |",
             "|---|---|---|---|---|---|---|"]
    for r in steady:
        task = f"steady state, N = {r['n_cars']}, {r['n_speeds']} speeds (`trainss.steady_state`)"
        for name, label in (("dense", "dense `numpy.linalg.solve` per speed"),
                            ("control", "`control.frequency_response(trainss.plant)`")):
            note = r[f"{name}_note"]
            if f"{name}_difference" in r:
                note = f"{note}; max rel. difference {r[f'{name}_difference']:.0e}".lstrip("; ")
            lines.append(_row(task, r["ours_s"], r["ours_peak_bytes"], label, r[f"{name}_s"], note))
    exponent = long_trains.growth_exponent(steady)
    alt = long_trains.banded_alternatives_row(1000, args.speeds)
    lines.append(_row(f"banded LU loop, N = 1000, {args.speeds} speeds (`harmonic_response`)", alt["ours_s"],
                      None, "block-Thomas, vectorised over speeds", alt["thomas_s"],
                      f"max rel. difference {alt['difference']:.0e}"))
    for n in (200, 1000) if args.quick else (200, 1000, 10000):
        eig = long_trains.eigenvalues_row(n)
        note = ("dense 4N x 4N eigvals does not fit in the time budget" if eig["difference"] is None
                else f"max difference {eig['difference']:.0e} relative to abs(sigma)")
        lines.append(_row(f"{eig['count']} eigenvalues near {eig['sigma'].imag / (2 * np.pi):.3f} Hz, "
                          f"N = {n} (`solvers.eigenvalues_near`)", eig["ours_s"], eig["ours_peak_bytes"],
                          "`scipy.linalg.eigvals(first_order)` (all)", eig["dense_s"], note))
    lines += _dispersion_rows()
    lines.append(_speed_model_row())
    lines += _long_onset_rows(with_1000=not args.quick)
    if not args.quick:
        lines += _stability_map_rows()
        lines += _critical_map_rows()
    lines += _buffeting_rows()
    lines += _ride_rows()
    lines += _bogie_rows(with_10000=not args.quick)
    lines += _active_rows()
    resp = long_trains.time_response_row()
    task = (f"time response, N = {resp['n_cars']}, {resp['steps']} steps of {resp['dt'] * 1e3:.3f} ms "
            "(`solvers.integrate`)")
    lines.append(_row(task, resp["ours_s"], resp["ours_peak_bytes"], "-", None,
                      f"memory: q and q' at every step, 2 x {resp['forcing_bytes'] / MB:.0f} MB; "
                      "the force array (same size) is the caller's and not counted"))
    lines.append(_row(f"time response, N = {resp['control_cars']}, {resp['control_steps']} steps",
                      resp["small_ours_s"], None, "`control.forced_response(trainss.plant)`",
                      resp["control_s"],
                      f"max rel. difference {resp['difference']:.0e} (Newmark vs exact)"))

    by_cars = {r["n_cars"]: r for r in steady}
    print(f"trainss benchmarks: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}; load average {load_before:.1f} "
          f"at start, {os.getloadavg()[0]:.1f} at end (shared machine: timings are noisy, ratios less so)")
    print()
    print("\n".join(lines))
    print()
    print(f"growth exponent of our steady-state time in N (fit over N >= 100): {exponent:.2f} "
          f"(goal <= {GOALS['exponent']})")
    if 1000 in by_cars:
        print(f"N = 1000 at {args.speeds} speeds: {by_cars[1000]['ours_s']:.3f} s "
              f"(goal < {GOALS['n1000_s']} s)")
    if 200 in by_cars and by_cars[200]["control_s"]:
        ratio = by_cars[200]["control_s"] / by_cars[200]["ours_s"]
        print(f"speed-up over control.frequency_response at N = 200: {ratio:,.0f}x "
              f"(goal >= {GOALS['control_ratio_n200']:.0f}x)")
    if 10000 in by_cars:
        print(f"N = 10000 peak memory: {by_cars[10000]['ours_peak_bytes'] / MB:.0f} MB "
              f"(goal < {GOALS['n10000_bytes'] / MB:.0f} MB; the result alone is "
              f"{args.speeds * 20000 * 16 / MB:.0f} MB)")
    print(f"total benchmark time: {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
