"""Benchmarks of the bogie vehicle: onsets of the 16-car train, and long trains' steady state.

- ``onsets`` of the 16-car `hs-bogie` train over 0:400:4 (goal: under 10 s),
  against the path `benchmarks/bench_long_onsets.py` times for the paper's car:
  a dense eigenvalue solve of the 224-state A(U) at every grid speed, then
  bisection of every rise of the unstable count to 1e-7 relative (all of them:
  the train has few onsets).
- The travelling force's steady state (`trainss.steady_state`) of `hs-bogie`
  trains of N = 100, 200, 1000 and 10000 cars at 200 force speeds (lambda_E =
  50 m, V_E = 1..100 m/s): the growth exponent of the time in N (goal <= 1.1).
  It checks first that the route is the banded one: the band the 7-coordinate
  cells give (9 sub- and super-diagonals: car j's y couples to car j + 1's
  roll through the coupler at its height) and `harmonic_response`'s choice of
  it. The baseline, a dense ``numpy.linalg.solve`` of the 7N x 7N dynamic
  stiffness per speed, runs where it fits (N <= 200, on as many speeds as fit
  in 5 s, scaled), and the two agree to the printed relative difference.
  200 speeds rather than the paper car's 1000 keep the 10000-car result
  (70000 coordinates) at 224 MB.

Both baselines run in the same process, in the default BLAS threading
(``onsets`` itself uses one thread for its loop of small solves).

Run ``python benchmarks/bench_bogie.py`` from the repository root (``--quick``
skips N = 10000). The machine is shared: the load average is printed with
the numbers.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_long_onsets
import bench_long_trains as long_trains

from trainss import TravellingForce, onsets, preset, steady_state
from trainss.forcing import generalized_forces
from trainss.model import assemble
from trainss.solvers import DENSE_MAX_DOF, _bandwidths, _is_narrow_band, dynamic_stiffness

ONSETS_GOAL_S = 10.0
EXPONENT_GOAL = 1.1
SPEEDS = np.arange(0.0, 401.0, 4.0)
WAVELENGTH = 50.0
FORCE_SPEEDS = (1.0, 100.0)


def measure_onsets(n_cars: int = 16, bisect_onsets: int | None = None) -> dict:
    """`trainss.onsets` of the hs-bogie train over 0:400:4 against the dense grid and bisection."""
    params = preset("hs-bogie", n_cars=n_cars)
    onsets(preset("hs-bogie", n_cars=2), SPEEDS[:3])     # warm-up (imports, caches)
    clock = time.perf_counter()
    ours = onsets(params, SPEEDS)
    ours_s = time.perf_counter() - clock
    base, grid_s, bisect_s = bench_long_onsets.baseline_onsets(params, SPEEDS, bisect_onsets)
    scaled = grid_s + bisect_s * len(ours) / max(1, len(base))
    difference = max((abs(o.U_mps - b) for o, b in zip(ours, base)), default=0.0)
    return {"n_cars": n_cars, "states": 2 * assemble(params).M.shape[0], "onsets": len(ours),
            "baseline_onsets": len(base), "ours_s": ours_s, "baseline_s": scaled, "baseline_grid_s": grid_s,
            "difference": difference, "first": (ours[0].type, ours[0].U_mps) if ours else None}


def banded_route(n_cars: int) -> dict:
    """The band of the assembled matrices and whether `harmonic_response` solves in it."""
    mats = assemble(preset("hs-bogie", n_cars=n_cars), sparse=True)
    lower, upper = _bandwidths(mats.M, mats.C, mats.K)
    n = mats.M.shape[0]
    return {"n_cars": n_cars, "ndof": n, "lower": lower, "upper": upper,
            "banded": n > DENSE_MAX_DOF and _is_narrow_band(n, lower, upper)}


def steady_state_row(n_cars: int, n_speeds: int = 200, *, dense_max_cars: int = 200,
                     subset_seconds: float = 5.0) -> dict:
    """`trainss.steady_state` of an hs-bogie train at ``n_speeds`` speeds, and the dense solve where it fits."""
    params, force = preset("hs-bogie", n_cars=n_cars), TravellingForce(wavelength=WAVELENGTH)
    v = np.linspace(*FORCE_SPEEDS, n_speeds)
    steady_state(params, force, v[:2])      # warm-up
    ours_s, ours = long_trains.timed(lambda: steady_state(params, force, v).q_hat, repeats=3 if n_cars <= 1000 else 1)
    row = dict(n_cars=n_cars, n_speeds=n_speeds, ours_s=ours_s,
               ours_peak_bytes=long_trains.peak_memory(lambda: steady_state(params, force, v)),
               dense_s=None, dense_note="does not fit (dense 7N x 7N per speed)", dense_difference=None)
    if n_cars <= dense_max_cars:
        mats = assemble(params)
        f = mats.B @ generalized_forces(params, force)

        def dense(speeds: np.ndarray) -> np.ndarray:
            return np.array([np.linalg.solve(dynamic_stiffness(mats, 2 * np.pi * x / WAVELENGTH), f) for x in speeds])

        one_s, _ = long_trains.timed(lambda: dense(v[:1]))
        share = n_speeds if one_s * n_speeds <= subset_seconds else max(2, int(subset_seconds / one_s))
        picked = np.linspace(0, n_speeds - 1, share).astype(int)
        base_s, base = long_trains.timed(lambda: dense(v[picked]))
        row.update(dense_s=base_s * n_speeds / share,
                   dense_note="" if share == n_speeds else f"timed on {share} speeds, scaled",
                   dense_difference=long_trains.relative_difference(ours[picked], base))
    return row


def measure_steady_state(cars=(100, 200, 1000, 10000), n_speeds: int = 200) -> dict:
    """The rows of `steady_state_row`, the growth exponent of the time over N >= 100 and the route's band."""
    rows = [steady_state_row(n, n_speeds) for n in cars]
    return {"rows": rows, "exponent": long_trains.growth_exponent(rows), "route": banded_route(max(cars))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 10000-car train")
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} at start (2 shared cores: times are noisy, ratios less so)")
    r = measure_onsets()
    first = f"first {r['first'][0]} at {r['first'][1]:.4f} m/s" if r["first"] else "no onset"
    print(f"onsets, {r['n_cars']}-car hs-bogie ({r['states']} states), 0:400:4: {r['ours_s']:.2f} s "
          f"(goal < {ONSETS_GOAL_S:g} s), {r['onsets']} onsets, {first}; baseline {r['baseline_s']:.1f} s "
          f"(grid {r['baseline_grid_s']:.1f} s + bisection of {r['baseline_onsets']} onsets) -> "
          f"{r['baseline_s'] / r['ours_s']:.1f}x; largest difference {r['difference']:.1e} m/s")
    s = measure_steady_state((100, 200, 1000) if args.quick else (100, 200, 1000, 10000))
    route = s["route"]
    print(f"steady state: {route['ndof']} coordinates at N = {route['n_cars']}, band {route['lower']} below and "
          f"{route['upper']} above the diagonal, banded route: {route['banded']}")
    for row in s["rows"]:
        dense = (f"dense per speed {row['dense_s']:.3g} s ({row['dense_s'] / row['ours_s']:.0f}x; {row['dense_note']}"
                 f"{'; ' if row['dense_note'] else ''}max rel. difference {row['dense_difference']:.0e})"
                 if row["dense_s"] is not None else row["dense_note"])
        print(f"  N = {row['n_cars']}: {row['ours_s']:.3g} s at {row['n_speeds']} speeds, peak memory "
              f"{row['ours_peak_bytes'] / 2**20:.0f} MB; {dense}")
    print(f"growth exponent of the time in N: {s['exponent']:.2f} (goal <= {EXPONENT_GOAL})")
    print(f"load average {os.getloadavg()[0]:.1f} at end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
