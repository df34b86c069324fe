"""Benchmark: RMS response of every car to random buffeting at 100 train speeds.

Run ``python benchmarks/bench_buffeting.py`` (from the repository root). Times
`trainss.buffeting_response` (frozen field, Table 2's cars and dampers, 100
speeds from 20 to 120 m/s) for 16 and 200 cars, and two baselines on the same
frequency grids in the same run:

- "naive": per frequency, the generalized forces from
  `trainss.generalized_forces(TravellingForce(lambda = V_E / f))` and a dense
  `numpy.linalg.solve` of the dynamic stiffness;
- "harmonic_response": per speed, the phasors of every grid frequency and one
  call of `trainss.solvers.harmonic_response` (batched dense for 2N <= 16,
  a LAPACK zgbsv loop over the frequencies above).

A baseline too slow to run at all speeds is timed on as many speeds as fit in
its budget and scaled linearly (exact for a per-speed loop); the printed note
says so. Both baselines give y RMS equal to ours to the printed relative
difference. The goals: 16 cars < 2 s, 200 cars < 10 s.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

from trainss import BuffetingForce, TravellingForce, buffeting_response, generalized_forces, preset
from trainss._integrals import integrate  # the response's own rule: the baselines differ in the solves only
from trainss.model import assemble
from trainss.solvers import dynamic_stiffness, harmonic_response

GOALS = {16: 2.0, 200: 10.0}


def _phasors(params, force, f: np.ndarray) -> np.ndarray:
    """Unit-field generalized forces at every frequency, one TravellingForce each (the naive way)."""
    speed = force.convection_speed(params)
    unit = TravellingForce(wavelength=1.0, speed=1.0, C_E=force.C_E).amplitude(params)
    return np.array([generalized_forces(params, TravellingForce(wavelength=speed / fi, speed=speed, C_E=force.C_E))
                     for fi in f]) / unit


def _y_rms(params, force, f: np.ndarray, q: np.ndarray) -> np.ndarray:
    psd = force.psd(params, f)[:, None] * np.abs(q[:, 0::2]) ** 2
    return np.sqrt(integrate(psd, f, axis=0))


def naive(params, force, speed: float, f: np.ndarray) -> np.ndarray:
    """y RMS (N,) at one speed by a dense solve per frequency."""
    p = params.replace(U=speed)
    mats = assemble(p)
    phasors = _phasors(p, force, f)
    q = np.array([np.linalg.solve(dynamic_stiffness(mats, 2 * np.pi * fi), phasors[i]) for i, fi in enumerate(f)])
    return _y_rms(p, force, f, q)


def by_harmonic_response(params, force, speed: float, f: np.ndarray) -> np.ndarray:
    """y RMS (N,) at one speed through solvers.harmonic_response (banded above 2N = 16)."""
    p = params.replace(U=speed)
    q = harmonic_response(assemble(p, sparse=True), 2 * np.pi * f, _phasors(p, force, f))
    return _y_rms(p, force, f, q)


def _baseline(fn, params, force, speeds, grids, budget_s: float) -> tuple[float, int, np.ndarray]:
    """Time of fn at every speed (scaled from as many speeds as fit in budget_s) and its y RMS."""
    clock = time.perf_counter()
    results = []
    for speed, f in zip(speeds, grids):
        results.append(fn(params, force, speed, f))
        if time.perf_counter() - clock > budget_s:
            break
    elapsed = time.perf_counter() - clock
    return elapsed * len(speeds) / len(results), len(results), np.array(results)


def measure(n_cars: int = 16, n_speeds: int = 100, budget_s: float = 20.0, repeats: int = 3) -> dict:
    """Best-of-``repeats`` time of buffeting_response and of the two baselines, s, with the RMS differences."""
    params = preset("sakuma2008-table2", n_cars=n_cars)
    force = BuffetingForce()
    speeds = np.linspace(20.0, 120.0, n_speeds)
    buffeting_response(params, force, speeds[:2])   # warm-up
    ours = math.inf
    for _ in range(repeats):
        clock = time.perf_counter()
        result = buffeting_response(params, force, speeds, keep_psd=False)
        ours = min(ours, time.perf_counter() - clock)
    with_grid = buffeting_response(params, force, speeds, keep_psd=True)
    grids = [row[np.isfinite(row)] for row in with_grid.psd_f_hz]
    out = {"n_cars": n_cars, "n_speeds": n_speeds, "ours_s": ours, "grid": result.grid,
           "grid_points": float(result.grid_points.mean()), "grid_change": float(np.nanmax(result.grid_change))}
    for name, fn in (("naive", naive), ("harmonic", by_harmonic_response)):
        seconds, done, rms = _baseline(fn, params, force, speeds, grids, budget_s)
        out[f"{name}_s"], out[f"{name}_speeds"] = seconds, done
        out[f"{name}_difference"] = float(np.max(np.abs(rms / result.y_rms_m[:done] - 1)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", type=int, default=100, help="train speeds (default 100)")
    parser.add_argument("--budget", type=float, default=20.0, help="seconds per baseline before scaling")
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} (2 shared cores: absolute times are noisy, ratios less so)")
    print(f"{'cars':>5s} {'grid':>6s} {'freqs/speed':>11s} {'ours [s]':>9s} {'goal [s]':>8s} "
          f"{'naive [s]':>10s} {'ratio':>7s} {'harmonic_response [s]':>21s} {'ratio':>7s}  notes")
    for n_cars in (16, 200):
        r = measure(n_cars, args.speeds, args.budget)
        notes = []
        for name in ("naive", "harmonic"):
            if r[f"{name}_speeds"] < r["n_speeds"]:
                notes.append(f"{name} timed on {r[f'{name}_speeds']} speeds, scaled")
            notes.append(f"{name} y RMS differs by {r[f'{name}_difference']:.0e}")
        print(f"{n_cars:5d} {r['grid']:>6s} {r['grid_points']:11.0f} {r['ours_s']:9.3f} {GOALS[n_cars]:8.1f} "
              f"{r['naive_s']:10.3g} {r['naive_s'] / r['ours_s']:6.0f}x {r['harmonic_s']:21.3g} "
              f"{r['harmonic_s'] / r['ours_s']:6.1f}x  {'; '.join(notes)}; half-grid change {r['grid_change']:.0e}")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
