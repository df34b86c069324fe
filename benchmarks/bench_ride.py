"""Benchmark: ride response of a 16-car bogie train under buffeting and the track at 100 speeds.

Run ``python benchmarks/bench_ride.py`` (from the repository root). Times
`trainss.ride_response` (the `hs-bogie` train, `BuffetingForce()` and
`TrackIrregularity("german-low")`, 100 speeds from 40 to 100 m/s; RMS values,
W_d-weighted RMS and the classic Wz, without EN 12299's a_YP95, which is timed
in a row of its own) and, in the same run on the same frequency grids, the
straightforward route: per speed the plant, and per frequency a dense solve of
(i omega I - A) X = B L for both sources' spectral factors L, then the same
statistics. The baseline is timed on as many speeds as fit in its budget and
scaled linearly (exact for a per-speed loop); both give the combined W_d RMS to
the printed relative difference, and both run with one BLAS thread. The goal
(issue 21): under 5 s. On the shared machine the CPU time of the process is
printed too: with one thread it is close to the wall time of an idle core.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from trainss import BuffetingForce, TrackIrregularity, preset, ride_response, weighted_rms_from_psd
from trainss._threads import one_blas_thread
from trainss.model import speed_model
from trainss.ride import RIDE_OUTPUTS, BuffetingSource
from trainss.statespace import output_names, plant

GOAL_S = 5.0


def _sources() -> dict:
    return {"buffeting": BuffetingForce(), "track": TrackIrregularity("german-low")}


def dense_route(params, speed: float, f: np.ndarray) -> np.ndarray:
    """Combined W_d RMS (N, 3) at one speed by a dense solve per frequency."""
    p = params.replace(U=speed)
    sys_ = plant(speed_model(params), RIDE_OUTPUTS, U=speed, inputs=("forces", "track"))
    A, B, C, D = (np.asarray(m) for m in (sys_.A, sys_.B, sys_.C, sys_.D))
    n_forces = 2 * params.n_cars
    factors = [BuffetingSource(BuffetingForce()).input_factor(p, f)[:, :, 0],
               TrackIrregularity("german-low").input_factor(p, f)[:, :, 0]]
    columns = [slice(0, n_forces), slice(n_forces, B.shape[1])]
    psd = np.zeros((C.shape[0], f.size))
    eye = np.eye(A.shape[0])
    for k, fk in enumerate(f):
        drive = np.stack([B[:, c] @ L[k] for c, L in zip(columns, factors)], axis=1)
        direct = np.stack([D[:, c] @ L[k] for c, L in zip(columns, factors)], axis=1)
        response = C @ np.linalg.solve(2j * np.pi * fk * eye - A, drive) + direct
        psd[:, k] = np.sum(np.abs(response) ** 2, axis=1)
    at = {name: i for i, name in enumerate(output_names(params, RIDE_OUTPUTS))}
    rows = [[at[f"a_{point}[{j}]"] for point in ("front", "centre", "rear")] for j in range(1, params.n_cars + 1)]
    return weighted_rms_from_psd(f, psd[np.array(rows)])


def measure(n_cars: int = 16, n_speeds: int = 100, budget_s: float = 20.0, repeats: int = 2) -> dict:
    """Best-of-``repeats`` time of ride_response and of the dense route, s, with their difference."""
    params = preset("hs-bogie", n_cars=n_cars)
    speeds = np.linspace(40.0, 100.0, n_speeds)
    ride_response(params, _sources(), speeds[:1], en12299=False)       # warm-up
    ours = ours_cpu = float("inf")
    for _ in range(repeats):
        clock, cpu = time.perf_counter(), time.process_time()
        result = ride_response(params, _sources(), speeds, keep_psd=False, en12299=False)
        ours = min(ours, time.perf_counter() - clock)
        ours_cpu = min(ours_cpu, time.process_time() - cpu)
    clock = time.perf_counter()
    one = ride_response(params, _sources(), speeds[-1:], keep_psd=False)
    en12299_s = time.perf_counter() - clock
    grids = ride_response(params, _sources(), speeds, keep_psd=True, en12299=False)
    f_rows = [row[np.isfinite(row)] for row in grids.psd_f_hz]
    clock = time.perf_counter()
    done = []
    with one_blas_thread():          # as ride_response: one BLAS thread for a loop of small solves
        for speed, f in zip(speeds, f_rows):
            done.append(dense_route(params, float(speed), f))
            if time.perf_counter() - clock > budget_s:
                break
    dense_s = (time.perf_counter() - clock) * n_speeds / len(done)
    difference = float(np.max(np.abs(np.array(done) / result.combined.a_wd_rms_mps2[:len(done)] - 1)))
    return {"n_cars": n_cars, "n_speeds": n_speeds, "ours_s": ours, "ours_cpu_s": ours_cpu,
            "grid_points": float(result.grid_points.mean()), "grid_change": float(result.grid_change.max()),
            "dense_s": dense_s, "dense_speeds": len(done), "difference": difference, "en12299_one_speed_s": en12299_s,
            "a_yp95_max": float(np.nanmax(one.combined.a_yp95_mps2))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", type=int, default=100, help="train speeds (default 100)")
    parser.add_argument("--budget", type=float, default=20.0, help="seconds of the dense route before scaling")
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} (2 shared cores: absolute times are noisy, ratios less so)")
    r = measure(16, args.speeds, args.budget)
    note = f"dense route timed on {r['dense_speeds']} speeds, scaled" if r["dense_speeds"] < r["n_speeds"] else ""
    print(f"{r['n_cars']} cars, {r['n_speeds']} speeds, {r['grid_points']:.0f} frequencies per speed: ride_response "
          f"{r['ours_s']:.2f} s (CPU {r['ours_cpu_s']:.2f} s; goal < {GOAL_S:g} s), dense per-frequency solve "
          f"{r['dense_s']:.1f} s "
          f"({r['dense_s'] / r['ours_s']:.0f}x); {note}; combined W_d RMS differs by {r['difference']:.0e}; half-grid "
          f"change {r['grid_change']:.0e}; one speed with EN 12299's a_YP95 {r['en12299_one_speed_s']:.1f} s")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
