"""Benchmarks: stability maps, against the per-column paths they replace (same run).

Two maps:

- ``critical``: the first critical speed of the 16-car Table 1 train
  in air over 50 C_N values (0 to 0.02) x 50 k_theta values (0 to 6e7 N m/rad),
  speeds 0 to 400 m/s in 4 m/s steps, by `trainss.stability_map` (onsets
  continued from column to column, with the global check) on 2 worker
  processes and serially. The baseline is the path it replaced,
  `baseline_first_onset` below: the eigenvalues at every grid speed, then
  bisection of the first rise of the unstable count, column by column. It runs
  on every ``--share``-th column and is scaled up; its 2-core time is taken as
  half its serial time (a perfect parallel speed-up, in its favour). The run
  also reports how each column's onset was found (continued, or scanned after
  the continuation failed or its global check did) and the largest difference
  from the baseline's critical speeds.
- ``loci``: a 100 x 100 (U x k_theta) map of the 5-car train (eigenvalues at
  every point, first onsets on the U grid), against a per-point
  ``first_order(assemble(...))`` eigenvalue loop (no onsets).

Run: ``python benchmarks/bench_stability_map.py [--quick]``.
"""

from __future__ import annotations

import argparse
import collections
import math
import os
import time

import numpy as np
import scipy.linalg

from trainss import preset, speed_model, stability_map
from trainss.model import assemble, first_order
from trainss.sweep import ONSET_CODES

CRITICAL_GOAL_S = 30.0
CRITICAL_GOAL_RATIO = 20.0
LOCI_GOAL_S = 20.0


# ---- the baselines: the paths these maps replaced --------------------------------------------
def _baseline_unstable(eigs: np.ndarray) -> int:
    """The replaced code's instability test: Re s > 1e-11 max(1, max |s|)."""
    return int(np.count_nonzero(eigs.real > 1e-11 * max(1.0, float(np.abs(eigs).max()))))


def baseline_first_onset(params, speeds: np.ndarray) -> tuple[float, str, float]:
    """The first-onset path before continuation (critical speed, type, f_hz).

    One eigenvalue solve of A(U) per grid speed (all of them), then bisection
    of the first rise of the unstable count to 1e-7 relative, then the mode
    just past it; plus, as the map also stores them, the eigenvalues at the
    train's own U.
    """
    family = speed_model(params)
    scipy.linalg.eigvals(family.state_matrix(params.U), check_finite=False)
    counts = [_baseline_unstable(scipy.linalg.eigvals(family.state_matrix(U), check_finite=False))
              for U in speeds]
    if counts[0] > 0:
        return float(speeds[0]), "unstable", math.nan
    for i in range(speeds.size - 1):
        if counts[i + 1] > counts[i]:
            lo, hi = float(speeds[i]), float(speeds[i + 1])
            while hi - lo > max(1e-7 * abs(hi), 1e-9):
                mid = 0.5 * (lo + hi)
                count = _baseline_unstable(scipy.linalg.eigvals(family.state_matrix(mid), check_finite=False))
                lo, hi = (lo, mid) if count > counts[i] else (mid, hi)
            eigs = scipy.linalg.eig(family.state_matrix(hi), check_finite=False)[0]
            threshold = 1e-11 * max(1.0, float(np.abs(eigs).max()))
            unstable = np.flatnonzero(eigs.real > threshold)
            s = eigs[unstable[np.argmin(eigs.real[unstable])]]
            flutter = abs(s.imag) > 1e-11 * max(1.0, abs(s))
            f_hz = abs(s.imag) / (2 * math.pi) if flutter else 0.0
            return 0.5 * (lo + hi), "flutter" if flutter else "divergence", f_hz
    return math.nan, "none", math.nan


def baseline_loci(params, sweep) -> np.ndarray:
    """Per-point loop: the largest real part at every (U, k_theta), no onsets."""
    out = np.empty((sweep["U"].size, sweep["k_theta"].size))
    for j, k_theta in enumerate(sweep["k_theta"]):
        for i, U in enumerate(sweep["U"]):
            A = first_order(assemble(params.replace(U=float(U), k_theta=float(k_theta))))[0]
            out[i, j] = scipy.linalg.eigvals(A).real.max()
    return out


def _timed(fn, repeats: int = 1):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


# ---- the issue-16 map ------------------------------------------------------------------------
def critical_map_problem(points: int = 50):
    params = preset("sakuma2008-table1-air", n_cars=16)
    sweep = {"C_N": np.linspace(0.0, 0.02, points), "k_theta": np.linspace(0.0, 6.0e7, points)}
    return params, sweep, np.arange(0.0, 401.0, 4.0)


def routes(params, sweep, speeds) -> tuple[collections.Counter, float]:
    """How each column's onset was found, by the map's own engine on the map's own chunks.

    Repeats, serially, what `stability_map` runs for this sweep (its chunking
    and continuation neighbours: the sweep module's internals, used here on
    purpose) and counts the routes of `trainss._critical.FirstOnset`; also the
    dense eigenvalue solves per column (``FirstOnset.solves``, plus the
    spectrum at the train's own U that the map stores).
    """
    import trainss.sweep as sweep_module
    from trainss._critical import first_onsets

    first, last = sweep
    columns = [params.replace(**{first: float(a), last: float(b)}) for a in sweep[first] for b in sweep[last]]
    row = len(sweep[last])
    size = sweep_module._chunk_columns(len(columns), row, False)
    counter: collections.Counter = collections.Counter()
    solves = 0
    for start in range(0, len(columns), size):
        chunk = columns[start:start + size]
        models = [speed_model(p) for p in chunk]
        known = [{0: m.eigenvalues([speeds[0]])[0]} for m in models]
        above = [[i - row] if i >= row else [] for i in range(len(chunk))]
        found = first_onsets(models, speeds, sweep_module._parents(start, len(chunk), row), known=known,
                             neighbours=above)
        counter.update(r.route for r in found)
        solves += sum(r.solves + 1 for r in found)
    return counter, solves / len(columns)


def solve_ms(params, speeds) -> float:
    """Time (ms) of one dense eigenvalue solve of the map's size (numpy's driver, as the engine)."""
    family = speed_model(params)
    matrices = [family.state_matrix(float(U)) for U in speeds]
    best, _ = _timed(lambda: [np.linalg.eigvals(A) for A in matrices], repeats=3)
    return 1e3 * best / len(matrices)


def measure_critical(points: int = 50, share: int = 10, with_routes: bool = True) -> dict:
    """Times of the issue-16 map (2 workers, serial) and of the baseline, and the agreement."""
    params, sweep, speeds = critical_map_problem(points)
    run = lambda **kw: stability_map(params, sweep, speeds=speeds, progress=False, **kw)  # noqa: E731
    two_s, ds = _timed(lambda: run(scheduler="processes", workers=2))
    serial_s, ds_serial = _timed(lambda: run(scheduler="serial"))
    assert ds.identical(ds_serial)
    columns = [(i, j) for i in range(points) for j in range(points)][::share]
    start = time.perf_counter()
    base = [baseline_first_onset(params.replace(C_N=float(sweep["C_N"][i]), k_theta=float(sweep["k_theta"][j])),
                                 speeds) for i, j in columns]
    base_serial_s = (time.perf_counter() - start) * points * points / len(columns)
    ours = [(float(ds["critical_speed"].values[i, j]), int(ds["onset_type"].values[i, j])) for i, j in columns]
    differences = [abs(u - b[0]) for (u, _), b in zip(ours, base) if math.isfinite(b[0])]
    type_mismatches = sum(code != ONSET_CODES[b[1]] for (_, code), b in zip(ours, base))
    out = {"points": points, "columns": points * points, "speeds": speeds.size, "two_workers_s": two_s,
           "serial_s": serial_s, "baseline_serial_s": base_serial_s, "baseline_columns": len(columns),
           "ratio_serial": base_serial_s / serial_s, "ratio_two_cores": 0.5 * base_serial_s / two_s,
           "max_difference": max(differences), "type_mismatches": type_mismatches}
    if with_routes:
        out["routes"], out["solves_per_column"] = routes(params, sweep, speeds)
        out["solve_ms"] = solve_ms(params, speeds)
    return out


# ---- the 5-car loci map ------------------------------------------------------------------------
def measure_loci(points: int = 100, share: int = 10, repeats: int = 1) -> dict:
    params = preset("sakuma2008-table1-air")
    sweep = {"U": np.linspace(0.0, 400.0, points), "k_theta": np.linspace(0.0, 6.0e7, points)}
    run = lambda **kw: stability_map(params, sweep, progress=False, **kw)  # noqa: E731
    two_s, ds = _timed(lambda: run(scheduler="processes", workers=2), repeats)
    serial_s, ds_serial = _timed(lambda: run(scheduler="serial"), repeats)
    share_sweep = {"U": sweep["U"], "k_theta": sweep["k_theta"][::share]}
    base_s, base = _timed(lambda: baseline_loci(params, share_sweep))
    base_s *= sweep["k_theta"].size / share_sweep["k_theta"].size
    assert ds.identical(ds_serial)
    np.testing.assert_allclose(ds["max_real_part"].transpose("U", "k_theta").values[:, ::share], base,
                               rtol=0, atol=1e-9)
    return {"points": points, "two_workers_s": two_s, "serial_s": serial_s, "baseline_s": base_s, "share": share}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20 x 20 critical map, 30 x 30 loci map")
    parser.add_argument("--share", type=int, default=10, help="baseline on every n-th column (default 10)")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} at start (2 cores shared: times are noisy, ratios less so)")
    r = measure_critical(20 if args.quick else 50, args.share)
    print(f"16-car Table 1 map, {r['points']} C_N x {r['points']} k_theta, speeds 0:400:4 ({r['speeds']}):")
    print(f"  ours, 2 worker processes : {r['two_workers_s']:7.2f} s  (goal < {CRITICAL_GOAL_S:.0f} s)")
    print(f"  ours, serial             : {r['serial_s']:7.2f} s")
    print(f"  baseline, serial         : {r['baseline_serial_s']:7.2f} s  (on {r['baseline_columns']} columns, "
          f"scaled)  -> {r['ratio_serial']:.1f}x serial, {r['ratio_two_cores']:.1f}x on 2 cores "
          f"(goal >= {CRITICAL_GOAL_RATIO:.0f}x)")
    print(f"  largest |critical speed - baseline's|: {r['max_difference']:.1e} m/s, "
          f"type mismatches: {r['type_mismatches']}")
    print(f"  routes: {dict(r['routes'])}")
    budget_ms = 1e3 * r["baseline_serial_s"] / r["columns"] / CRITICAL_GOAL_RATIO
    print(f"  dense eigenvalue solves per column: {r['solves_per_column']:.1f} at {r['solve_ms']:.2f} ms each = "
          f"{r['solves_per_column'] * r['solve_ms']:.2f} ms a column; {CRITICAL_GOAL_RATIO:.0f}x the baseline "
          f"allows {budget_ms:.2f} ms a column for everything")
    lo = measure_loci(30 if args.quick else 100)
    print(f"5-car {lo['points']} x {lo['points']} (U x k_theta) map: 2 workers {lo['two_workers_s']:.2f} s, "
          f"serial {lo['serial_s']:.2f} s, baseline eigenvalue loop {lo['baseline_s']:.2f} s "
          f"(scaled from 1/{lo['share']}) -> {lo['baseline_s'] / lo['two_workers_s']:.1f}x on 2 workers")
    print(f"load average {os.getloadavg()[0]:.1f} at end")


if __name__ == "__main__":
    main()
