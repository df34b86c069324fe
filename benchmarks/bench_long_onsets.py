"""Benchmarks: onsets and first onsets of long trains, against the paths they replaced (same run).

- ``onsets`` of the 100-car Table 1 train in air over 0:400:10 (every loss of
  stability: one divergence, then 99 more as the k = pi band diverges). The
  baseline, `baseline_onsets` below, is the replaced path: one eigenvalue solve
  per grid speed, then bisection of every rise of the unstable count to 1e-7
  relative, each located mode solved again just past its onset. It runs the
  grid in full and bisects the first ``bisect_onsets`` onsets; its time for
  all of them is the grid time plus the bisection time scaled by the number
  of onsets (which are ours: same counts, same rule; exact for a loop whose
  every bisection is the same work).
- ``first_onset`` of trains of 100, 200 and 1000 cars over 0:400:10: the
  banded route (shift-invert near predicted modes, Newton on the banded
  crossing condition) against the dense scan of the same grid (one 4N x 4N
  eigenvalue solve per speed up to the onset, Newton in its interval); for
  1000 cars the dense scan is estimated from one timed dense solve at 400
  cars, scaled as (4N)^3 and by the number of speeds it would solve.

- BLAS threads: the same 100-car ``onsets`` in two fresh interpreters, one in
  the environment as it is (default BLAS threads: one per core) and one with
  ``OPENBLAS_NUM_THREADS=1``, each run twice, alternately; the ratio of the
  default's best time to the single thread's (goal <= 1.5: the library limits
  its own loops of small solves, `trainss._threads`, so users need not set
  the variable).

Run: ``python benchmarks/bench_long_onsets.py`` (``--threads-only`` for the
BLAS-thread comparison alone).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

from trainss import first_onset, onsets, preset, speed_model
from trainss._critical import long_first_onset, scan_first_onset

ONSETS_GOAL_S = 5.0
LONG_GOAL_S = 60.0
THREADS_GOAL_RATIO = 1.5
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_TIMED_ONSETS = """
import json, sys, time
import numpy as np
from trainss import onsets, preset
params = preset("sakuma2008-table1-air", n_cars=int(sys.argv[1]))
start = time.perf_counter()
found = onsets(params, np.arange(0.0, 401.0, 10.0))
print(json.dumps({"seconds": time.perf_counter() - start, "onsets": len(found)}))
"""
SPEEDS = np.arange(0.0, 401.0, 10.0)


def _baseline_unstable(eigs: np.ndarray) -> int:
    """The replaced code's instability test: Re s > 1e-11 max(1, max |s|)."""
    return int(np.count_nonzero(eigs.real > 1e-11 * max(1.0, float(np.abs(eigs).max()))))


def baseline_onsets(params, speeds: np.ndarray, bisect_onsets: int | None = None):
    """The replaced `onsets` path; returns (onset speeds, grid seconds, bisection seconds).

    Bisects at most ``bisect_onsets`` onsets (all when None).
    """
    family = speed_model(params)
    count_at = lambda U: _baseline_unstable(scipy.linalg.eigvals(family.state_matrix(U),  # noqa: E731
                                                                 check_finite=False))
    start = time.perf_counter()
    counts = [count_at(U) for U in speeds]
    grid_s = time.perf_counter() - start
    found: list[float] = []
    start = time.perf_counter()
    for i in range(len(speeds) - 1):
        lo, hi, count_lo = float(speeds[i]), float(speeds[i + 1]), counts[i]
        while counts[i + 1] > count_lo and (bisect_onsets is None or len(found) < bisect_onsets):
            a, b = lo, hi
            while b - a > max(1e-7 * abs(b), 1e-9):
                mid = 0.5 * (a + b)
                a, b = (a, mid) if count_at(mid) > count_lo else (mid, b)
            scipy.linalg.eig(family.state_matrix(b), check_finite=False)  # the mode just past
            found.append(0.5 * (a + b))
            lo, count_lo = b, count_at(b)
            if b >= hi:
                break
    return found, grid_s, time.perf_counter() - start


def measure_onsets(n_cars: int = 100, bisect_onsets: int = 3) -> dict:
    params = preset("sakuma2008-table1-air", n_cars=n_cars)
    start = time.perf_counter()
    ours = onsets(params, SPEEDS)
    ours_s = time.perf_counter() - start
    base, grid_s, bisect_s = baseline_onsets(params, SPEEDS, bisect_onsets)
    # the full path bisects once per onset, and finds the same onsets (same counts, same rule)
    scaled = grid_s + bisect_s * len(ours) / max(1, len(base))
    difference = max(abs(o.U_mps - b) for o, b in zip(ours, base))
    return {"n_cars": n_cars, "onsets": len(ours), "rises": len(ours), "ours_s": ours_s, "baseline_s": scaled,
            "baseline_grid_s": grid_s, "bisected": len(base), "difference": difference,
            "first": (ours[0].type, ours[0].U_mps)}


def _timed_in_fresh_interpreter(n_cars: int, single_thread: bool) -> dict:
    """``onsets`` of the Table 1 train timed in a new interpreter (this checkout's trainss)."""
    env = {key: value for key, value in os.environ.items() if key not in _THREAD_VARIABLES}
    if single_thread:
        env["OPENBLAS_NUM_THREADS"] = "1"
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    done = subprocess.run([sys.executable, "-c", _TIMED_ONSETS, str(n_cars)], env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure_threads(n_cars: int = 100, repeats: int = 2) -> dict:
    """The default BLAS threads against one thread, same ``onsets`` run, alternately ``repeats`` times."""
    default, single = [], []
    for _ in range(repeats):
        default.append(_timed_in_fresh_interpreter(n_cars, single_thread=False))
        single.append(_timed_in_fresh_interpreter(n_cars, single_thread=True))
    default_s = [r["seconds"] for r in default]
    single_s = [r["seconds"] for r in single]
    return {"n_cars": n_cars, "default_s": default_s, "single_s": single_s,
            "ratio": min(default_s) / min(single_s),
            "same_onsets": len({r["onsets"] for r in default + single}) == 1}


def measure_first(n_cars: int, dense: bool = True) -> dict:
    """The banded first onset (with its dense check where it applies) against the dense scan."""
    params = preset("sakuma2008-table1-air", n_cars=n_cars)
    start = time.perf_counter()
    ours = first_onset(params, SPEEDS)
    ours_s = time.perf_counter() - start
    banded = long_first_onset(params, SPEEDS, dense_check=False)
    out = {"n_cars": n_cars, "ours_s": ours_s, "type": ours.type, "U": ours.U_mps, "banded_U": banded.U}
    if dense:
        start = time.perf_counter()
        reference = scan_first_onset(speed_model(params), SPEEDS)
        out.update(dense_s=time.perf_counter() - start, dense_U=reference.U, dense_type=reference.kind)
    else:
        # one dense solve at 400 cars, scaled as (4N)^3, times the speeds the dense scan solves
        probe = speed_model(preset("sakuma2008-table1-air", n_cars=400)).state_matrix(300.0)
        start = time.perf_counter()
        scipy.linalg.eigvals(probe, check_finite=False)
        per_solve = (time.perf_counter() - start) * (n_cars / 400) ** 3
        solves = int(np.searchsorted(SPEEDS, ours.U_mps)) + 2  # the scan to the onset, the located mode
        out.update(dense_s=per_solve * solves, dense_estimated=True, dense_solve_s=per_solve)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-1000", action="store_true", help="skip the 1000-car train")
    parser.add_argument("--threads-only", action="store_true", help="only the default against one BLAS thread")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} at start (2 cores shared: times are noisy, ratios less so)")
    t = measure_threads()
    print(f"onsets, {t['n_cars']} cars, 0:400:10, default BLAS threads: "
          f"{', '.join(f'{x:.2f}' for x in t['default_s'])} s; OPENBLAS_NUM_THREADS=1: "
          f"{', '.join(f'{x:.2f}' for x in t['single_s'])} s -> ratio of the best {t['ratio']:.2f} "
          f"(goal <= {THREADS_GOAL_RATIO}){'' if t['same_onsets'] else '; THE ONSET COUNTS DIFFER'}")
    if args.threads_only:
        return
    r = measure_onsets()
    print(f"onsets, {r['n_cars']} cars, 0:400:10: {r['ours_s']:.2f} s (goal < {ONSETS_GOAL_S:.0f} s), "
          f"{r['onsets']} onsets, first {r['first'][0]} at {r['first'][1]:.4f} m/s; baseline {r['baseline_s']:.1f} s "
          f"(grid {r['baseline_grid_s']:.1f} s + {r['bisected']} of {r['rises']} bisections, scaled) -> "
          f"{r['baseline_s'] / r['ours_s']:.0f}x; largest difference {r['difference']:.1e} m/s")
    for n in (100, 200) + (() if args.no_1000 else (1000,)):
        f = measure_first(n, dense=n <= 200)
        note = (f"dense scan {f['dense_s']:.1f} s, {f['dense_type']} at {f['dense_U']:.6f} m/s"
                if not f.get("dense_estimated") else
                f"dense scan estimated {f['dense_s']:.0f} s ({f['dense_solve_s']:.0f} s per 4N x 4N solve)")
        goal = f" (goal < {LONG_GOAL_S:.0f} s)" if n == 1000 else ""
        print(f"first onset, {n} cars: {f['ours_s']:.1f} s{goal}, {f['type']} at {f['U']:.6f} m/s "
              f"(banded alone {f['banded_U']:.6f}); {note} -> {f['dense_s'] / f['ours_s']:.1f}x")
    print(f"load average {os.getloadavg()[0]:.1f} at end")


if __name__ == "__main__":
    main()
