"""Benchmark: dispersion of the infinite train at 10^5 k-points in air, both modes.

Prints the time of `trainss.dispersion` (vectorised: closed-form quartic roots,
eigenvector tracking, closed-form group velocities) and of the baseline measured
in the same run: a per-k Python loop of `numpy.roots` on the quartic det D(omega, k)
(frequencies only, no tracking). The grid is ``linspace(-pi, pi)``, whose k < 0
half `trainss.dispersion` mirrors from k > 0; the same number of points on
[0, pi], solved at every k, is timed too. Run: ``python benchmarks/bench_dispersion.py``.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from trainss import dispersion, preset
from trainss.model import bloch_blocks


def _quartic(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Coefficients in s = i omega of det(s^2 M + s C + K), for one k."""
    entry = [[np.array([M[i, j], C[i, j], K[i, j]]) for j in range(2)] for i in range(2)]
    return np.convolve(entry[0][0], entry[1][1]) - np.convolve(entry[0][1], entry[1][0])


def baseline(params, k: np.ndarray) -> np.ndarray:
    """Per-k loop of numpy.roots: omega (n_k, 4), rad/s, unsorted.

    C(k) and K(k) are formed for all k at once, so the loop times the quartic and its roots only.
    """
    blocks = bloch_blocks(params)
    C, K = blocks.damping(k), blocks.stiffness(k)
    return np.array([-1j * np.roots(_quartic(blocks.M, C_k, K_k)) for C_k, K_k in zip(C, K)])


def _best_of(fn, repeats: int) -> tuple[float, float]:
    """Best wall-clock and best CPU (process) time of ``repeats`` runs, s."""
    wall = cpu = math.inf
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return wall, cpu


def measure(points: int = 100_000, repeats: int = 5) -> dict:
    """Times (wall and CPU, s) of `trainss.dispersion` and of the loop, and their largest difference."""
    params = preset("sakuma2008-table1-air", U=166.0)
    k = np.linspace(-math.pi, math.pi, points)
    dispersion(params, k[:1000])  # warm-up
    ours, ours_cpu = _best_of(lambda: dispersion(params, k), repeats)
    # a one-sided grid, solved at every k (a grid symmetric about 0 is solved on one half and mirrored)
    one_sided = np.linspace(0.0, math.pi, points)
    one_sided_s, one_sided_cpu = _best_of(lambda: dispersion(params, one_sided), repeats)
    loop_points = min(points, 20_000)
    loop_repeats = max(1, repeats // 2)
    loop, loop_cpu = (t * points / loop_points
                      for t in _best_of(lambda: baseline(params, k[:loop_points]), loop_repeats))
    # the two agree (sorted roots of the same quartic)
    sample = k[:: max(1, points // 2000)]
    ours_omega = np.sort_complex(dispersion(params, sample).omega)
    loop_omega = np.sort_complex(baseline(params, sample))
    return dict(points=points, repeats=repeats, ours_s=ours, ours_cpu_s=ours_cpu, loop_s=loop, loop_cpu_s=loop_cpu,
                one_sided_s=one_sided_s, one_sided_cpu_s=one_sided_cpu, loop_points=loop_points,
                loop_repeats=loop_repeats,
                difference=float(np.max(np.abs(ours_omega - loop_omega)) / np.max(np.abs(loop_omega))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=100_000, help="number of k-points (default 1e5)")
    parser.add_argument("--repeats", type=int, default=5, help="best of this many runs (the loop: half as many)")
    args = parser.parse_args()
    r = measure(args.points, args.repeats)
    print(f"k-points                     : {r['points']}")
    print(f"trainss.dispersion           : {r['ours_s']:.3f} s wall, {r['ours_cpu_s']:.3f} s CPU  "
          f"(best of {r['repeats']})")
    print(f"per-k numpy.roots loop       : {r['loop_s']:.3f} s wall, {r['loop_cpu_s']:.3f} s CPU  "
          f"(best of {r['loop_repeats']} on {r['loop_points']} points, scaled)")
    print(f"speed-up                     : {r['loop_s'] / r['ours_s']:.1f}x wall, "
          f"{r['loop_cpu_s'] / r['ours_cpu_s']:.1f}x CPU  (goal >= 20x, and < 0.5 s)")
    print(f"one-sided grid, k in [0, pi] : {r['one_sided_s']:.3f} s wall, {r['loop_s'] / r['one_sided_s']:.1f}x wall, "
          f"{r['loop_cpu_s'] / r['one_sided_cpu_s']:.1f}x CPU  (no mirroring: every k solved)")
    print(f"largest relative difference  : {r['difference']:.1e}")
    print(f"load average (1 min)         : {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores "
          "(timings of a shared machine; the ratio is the robust number)")


if __name__ == "__main__":
    main()
