"""Benchmark pieces for long trains: each measures trainss and its baseline in this process.

`benchmarks/run.py` prints them as one table; run this file alone for the
steady-state rows only: ``python benchmarks/bench_long_trains.py``.

Every function returns plain dicts (times in s, memory in bytes) so the table
can be printed or saved. Baselines too slow to run in full are timed on a
subset of the speeds (or steps) and scaled linearly, which is exact for a
per-speed loop; such rows say so in their ``note``.
"""

from __future__ import annotations

import math
import time
import tracemalloc
from collections.abc import Callable

import control
import numpy as np

from trainss import TravellingForce, generalized_forces, plant, preset, steady_state
from trainss.model import assemble
from trainss.response import paper_time_step
from trainss.solvers import DENSE_MAX_DOF, dynamic_stiffness, eigenvalues_near, harmonic_response, integrate

WAVELENGTH = 30.0  # m: Part 2's lambda_E = 30 m case (Figs. 13-14)
SPEEDS = (1.0, 100.0)  # m/s, force speeds V_E


def train(n_cars: int):
    """Table 2's train (air, dampers, end terms) with ``n_cars`` cars."""
    return preset("sakuma2008-table2", n_cars=n_cars)


def speeds(count: int) -> np.ndarray:
    return np.linspace(*SPEEDS, count)


def timed(fn: Callable[[], object], repeats: int = 1) -> tuple[float, object]:
    """Best wall-clock time of ``repeats`` calls, and the last result."""
    best, result = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def peak_memory(fn: Callable[[], object]) -> int:
    """Peak bytes allocated (Python and numpy, via tracemalloc) during one call."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def dense_per_speed(params, force: TravellingForce):
    """Baseline: dense K - omega^2 M + i omega C and numpy.linalg.solve, one speed at a time.

    Returns the solve as a function of the speeds; the assembly is not timed.
    """
    mats = assemble(params)
    f = generalized_forces(params, force)

    def solve(v: np.ndarray) -> np.ndarray:
        return np.array([np.linalg.solve(dynamic_stiffness(mats, 2 * np.pi * x / WAVELENGTH), f) for x in v])

    return solve


def python_control(params, force: TravellingForce):
    """Baseline: control.frequency_response of trainss.plant with the force pattern as input.

    The complex force pattern enters as two real inputs (Re f, Im f) because
    python-control casts complex matrices to real; q_hat = G Re f + i G Im f.
    Returns the response as a function of the speeds; building the plant is
    not timed.
    """
    f = generalized_forces(params, force)
    pattern = control.ss([], [], [], np.column_stack([f.real, f.imag]))
    sys = plant(params) * pattern

    def solve(v: np.ndarray) -> np.ndarray:
        G = control.frequency_response(sys, 2 * np.pi * v / WAVELENGTH).complex  # (2N, 2, n_omega)
        return (G[:, 0, :] + 1j * G[:, 1, :]).T

    return solve


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1)))


def steady_state_row(n_cars: int, n_speeds: int = 1000, *, dense_max_cars: int = 1000,
                     control_max_cars: int = 1000, subset_seconds: float = 5.0) -> dict:
    """trainss.steady_state at ``n_speeds`` speeds against both baselines.

    A baseline runs on every speed when its first-speed time says it fits in
    ``subset_seconds``, otherwise on as many speeds as fit (at least 2) and is
    scaled to ``n_speeds``.
    """
    params, force = train(n_cars), TravellingForce(wavelength=WAVELENGTH)
    v = speeds(n_speeds)
    steady_state(params, force, v[:2])  # warm-up (imports, caches)
    ours_s, ours = timed(lambda: steady_state(params, force, v).q_hat, repeats=3 if n_cars <= 1000 else 1)
    memory = peak_memory(lambda: steady_state(params, force, v))
    row = dict(n_cars=n_cars, n_speeds=n_speeds, ours_s=ours_s, ours_peak_bytes=memory)
    for name, baseline, limit in (("dense", dense_per_speed, dense_max_cars),
                                  ("control", python_control, control_max_cars)):
        if n_cars > limit:
            row[f"{name}_s"], row[f"{name}_note"] = None, "does not fit (dense 2N x 2N or 4N x 4N)"
            continue
        solve = baseline(params, force)
        one_s, _ = timed(lambda solve=solve: solve(v[:1]))
        share = n_speeds if one_s * n_speeds <= subset_seconds else max(2, int(subset_seconds / one_s))
        picked = np.linspace(0, n_speeds - 1, share).astype(int)
        base_s, base = timed(lambda solve=solve, picked=picked: solve(v[picked]))
        row[f"{name}_s"] = base_s * n_speeds / share
        row[f"{name}_note"] = "" if share == n_speeds else f"timed on {share} speeds, scaled"
        row[f"{name}_difference"] = relative_difference(ours[picked], base)
    return row


def growth_exponent(rows: list[dict], min_cars: int = 100) -> float:
    """Least-squares slope of log(time) against log(N) over rows with N >= ``min_cars``."""
    picked = [r for r in rows if r["n_cars"] >= min_cars]
    n = np.log([r["n_cars"] for r in picked])
    t = np.log([r["ours_s"] for r in picked])
    return float(np.polyfit(n, t, 1)[0])


def block_thomas(mats, omega: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Alternative measured against the banded LU: block-Thomas over 2 x 2 blocks, all
    frequencies at once (vectorised over omega, a Python loop over cars, no pivoting)."""
    M, C, K = (np.asarray(m.toarray()) for m in (mats.M, mats.C, mats.K))
    n_cars = mats.n_cars
    w = omega[:, None, None]

    def block(i: int, j: int) -> np.ndarray:
        rows, cols = slice(2 * i, 2 * i + 2), slice(2 * j, 2 * j + 2)
        return K[None, rows, cols] - w**2 * M[None, rows, cols] + 1j * w * C[None, rows, cols]

    upper = np.empty((n_cars, omega.size, 2, 2), dtype=complex)
    y = np.empty((n_cars, omega.size, 2), dtype=complex)
    pivot, rhs = block(0, 0), np.broadcast_to(forces[0:2], (omega.size, 2))
    for j in range(n_cars):
        if j:
            lower = block(j, j - 1)
            pivot = block(j, j) - lower @ upper[j - 1]
            rhs = forces[2 * j:2 * j + 2] - (lower @ y[j - 1][..., None])[..., 0]
        inverse = np.linalg.inv(pivot)
        y[j] = (inverse @ rhs[..., None])[..., 0]
        if j < n_cars - 1:
            upper[j] = inverse @ block(j, j + 1)
    x = np.empty((omega.size, 2 * n_cars), dtype=complex)
    x[:, -2:] = y[-1]
    for j in range(n_cars - 2, -1, -1):
        x[:, 2 * j:2 * j + 2] = y[j] - (upper[j] @ x[:, 2 * j + 2:2 * j + 4][..., None])[..., 0]
    return x


def banded_alternatives_row(n_cars: int = 1000, n_speeds: int = 1000) -> dict:
    """The banded LU loop (trainss) against the vectorised block-Thomas alternative."""
    params, force = train(n_cars), TravellingForce(wavelength=WAVELENGTH)
    mats = assemble(params, sparse=True)
    omega = 2 * np.pi * speeds(n_speeds) / WAVELENGTH
    f = generalized_forces(params, force)
    ours_s, ours = timed(lambda: harmonic_response(mats, omega, f), repeats=3)
    thomas_s, thomas = timed(lambda: block_thomas(mats, omega, f))
    return dict(n_cars=n_cars, n_speeds=n_speeds, ours_s=ours_s, thomas_s=thomas_s,
                difference=relative_difference(thomas, ours))


def dense_crossover(n_cars=(2, 4, 6, 8, 10, 12, 16), n_speeds: int = 1000) -> list[dict]:
    """Banded loop against one batched dense solve, small trains (sets DENSE_MAX_DOF)."""
    from trainss.solvers import _harmonic_banded, _harmonic_dense

    rows = []
    for n in n_cars:
        mats = assemble(train(n), sparse=True)
        omega = 2 * np.pi * speeds(n_speeds) / WAVELENGTH
        f = np.ones(2 * n, dtype=complex)
        banded_s, _ = timed(lambda mats=mats, omega=omega, f=f: _harmonic_banded(mats, omega, f, 3, 3), repeats=3)
        dense_s, _ = timed(lambda mats=mats, omega=omega, f=f: _harmonic_dense(mats, omega, f), repeats=3)
        rows.append(dict(n_cars=n, dof=2 * n, banded_s=banded_s, dense_s=dense_s))
    return rows


def time_response_row(n_cars: int = 1000, steps: int = 10_000, *, control_cars: int = 200,
                      control_steps: int = 2_000) -> dict:
    """solvers.integrate of a train from rest under the travelling force, and python-control.

    Step: Part 2's 0.01 in tau (0.865 ms for Table 2). The baseline is
    control.forced_response (matrix exponential) on a ``control_cars`` train
    for ``control_steps`` steps; ours is run on the same problem, and the two
    are compared (the force is linear between samples in both).
    """
    force = TravellingForce(wavelength=WAVELENGTH)

    def problem(n: int, count: int):
        params = train(n)
        timepts = np.arange(count + 1) * paper_time_step(params)
        resolved = force.resolve(params)
        f = generalized_forces(params, resolved)
        forces = (f[None, :] * np.exp(1j * resolved.omega * timepts)[:, None]).real
        return params, timepts, forces

    params, timepts, forces = problem(n_cars, steps)
    mats = assemble(params, sparse=True)
    integrate(mats, forces[:10], timepts[:10])  # warm-up
    ours_s, _ = timed(lambda: integrate(mats, forces, timepts))
    memory = peak_memory(lambda: integrate(mats, forces, timepts))
    small, small_t, small_f = problem(control_cars, control_steps)
    small_mats = assemble(small, sparse=True)
    small_ours_s, small_ours = timed(lambda: integrate(small_mats, small_f, small_t))
    control_s, exact = timed(lambda: control.forced_response(plant(small), small_t, small_f.T))
    difference = float(np.max(np.abs(small_ours.q - exact.outputs.T)) / np.max(np.abs(exact.outputs)))
    return dict(n_cars=n_cars, steps=steps, dt=float(timepts[1]), ours_s=ours_s, ours_peak_bytes=memory,
                forcing_bytes=forces.nbytes, control_cars=control_cars, control_steps=control_steps,
                small_ours_s=small_ours_s, control_s=control_s, difference=difference,
                dense_max_dof=DENSE_MAX_DOF)


def eigenvalues_row(n_cars: int, count: int = 6, *, dense_max_cars: int = 200) -> dict:
    """solvers.eigenvalues_near (shift-invert) at a Mode-2 Bloch eigenvalue, and dense eigvals.

    The shift is the infinite train's Mode-2 eigenvalue at k = pi / 2 (about
    1.1 Hz), real part included, so the wanted cluster is near it.
    """
    import scipy.linalg

    from trainss.model import bloch_blocks, first_order

    params = train(n_cars)
    blocks = bloch_blocks(params)
    zero, eye = np.zeros((2, 2)), np.eye(2)  # k = pi/2
    bloch = scipy.linalg.eigvals(np.block([[zero, eye], [-blocks.stiffness([np.pi / 2])[0],
                                                        -blocks.damping([np.pi / 2])[0]]]),
                                 np.block([[eye, zero], [zero, blocks.M]]))
    upper = bloch[bloch.imag > 0]
    sigma = complex(upper[np.argmax(upper.imag)])
    mats = assemble(params, sparse=True)
    ours_s, ours = timed(lambda: eigenvalues_near(mats, sigma, count))
    memory = peak_memory(lambda: eigenvalues_near(mats, sigma, count))
    row = dict(n_cars=n_cars, count=count, sigma=sigma, ours_s=ours_s, ours_peak_bytes=memory,
               dense_s=None, difference=None)
    if n_cars <= dense_max_cars:
        dense_s, every = timed(lambda: scipy.linalg.eigvals(first_order(assemble(params))[0]))
        nearest = every[np.argsort(np.abs(every - sigma))[:count]]
        row.update(dense_s=dense_s, difference=float(np.max(np.abs(ours - nearest)) / abs(sigma)))
    return row


def main() -> None:
    for n in (10, 100, 1000):
        row = steady_state_row(n)
        print({k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in row.items()})


if __name__ == "__main__":
    main()
