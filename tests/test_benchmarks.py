"""The benchmarks still run, and each compares like with like: its route and its baseline agree.

Small sizes; the timings are not asserted (benchmarks report ratios, the tests
do not time anything). Each test asserts the comparison its benchmark prints.
``bench_design`` has no baseline of its own (it times the design against train
length); tests/test_design.py checks the designs.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name: str):
    if str(BENCHMARKS) not in sys.path:  # run.py and the benchmarks import each other by name
        sys.path.insert(0, str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_bench_dispersion_baseline_solves_the_same_quartic():
    r = _load("bench_dispersion").measure(points=3000, repeats=1)
    assert r["difference"] < 1e-12


def test_bench_speed_model_baseline_gives_the_same_spectra():
    r = _load("bench_speed_model").measure(n_cars=3, n_speeds=20, repeats=1)
    assert r["mismatch"] < 1e-12


def test_bench_long_trains_baselines_give_the_same_responses():
    bench = _load("bench_long_trains")
    # 10 cars (20 dof) is above DENSE_MAX_DOF: the banded solve against a dense one and python-control
    row = bench.steady_state_row(10, n_speeds=20)
    assert row["dense_difference"] < 1e-10 and row["control_difference"] < 1e-10
    assert bench.banded_alternatives_row(n_cars=20, n_speeds=20)["difference"] < 1e-10
    assert bench.eigenvalues_row(6, count=4)["difference"] < 1e-10
    # Newmark (average acceleration) against the matrix exponential: its O((omega dt)^2) error at
    # the paper's step, not round-off
    assert bench.time_response_row(n_cars=5, steps=200, control_cars=3, control_steps=200)["difference"] < 1e-4


def test_bench_stability_map_baseline_gives_the_same_growth_rates():
    from trainss import preset, stability_map

    bench = _load("bench_stability_map")
    params = preset("sakuma2008-table1-air", n_cars=2)
    sweep = {"U": np.linspace(0.0, 400.0, 5), "k_theta": np.linspace(0.0, 6.0e7, 3)}
    ds = stability_map(params, sweep, scheduler="serial", progress=False)
    np.testing.assert_allclose(ds["max_real_part"].transpose("U", "k_theta").values, bench.baseline_loci(params, sweep),
                               rtol=0, atol=1e-9)


def test_bench_buffeting_baselines_give_the_same_rms():
    r = _load("bench_buffeting").measure(n_cars=3, n_speeds=3, budget_s=5.0, repeats=1)
    assert r["naive_speeds"] == r["harmonic_speeds"] == 3
    assert r["naive_difference"] < 1e-9 and r["harmonic_difference"] < 1e-9


@pytest.mark.slow
def test_bench_ride_dense_route_gives_the_same_comfort():
    r = _load("bench_ride").measure(n_cars=2, n_speeds=2, budget_s=5.0, repeats=1)
    assert r["dense_speeds"] == 2 and r["difference"] < 1e-9


def test_bench_stability_map_baseline_finds_the_maps_onsets():
    bench = _load("bench_stability_map")
    from trainss import preset, stability_map

    params = preset("sakuma2008-table1-air", n_cars=4)
    sweep = {"C_N": [0.004, 0.008], "k_theta": [0.0, 2.0e7, 4.0e7]}
    speeds = bench.np.arange(0.0, 401.0, 20.0)
    ds = stability_map(params, sweep, speeds=speeds, scheduler="serial", progress=False)
    for i, c_n in enumerate(sweep["C_N"]):
        for j, k_theta in enumerate(sweep["k_theta"]):
            U, kind, _ = bench.baseline_first_onset(params.replace(C_N=c_n, k_theta=k_theta), speeds)
            assert kind in ("flutter", "divergence")
            assert abs(float(ds["critical_speed"].values[i, j]) - U) < 0.01
    found, solves_per_column = bench.routes(params, sweep, speeds)
    assert sum(found.values()) == 6
    assert 1 < solves_per_column < speeds.size + 30  # the stored spectrum and at least one more


def test_bench_long_onsets_baseline_finds_the_same_onsets():
    bench = _load("bench_long_onsets")
    from trainss import onsets, preset

    params = preset("sakuma2008-table1-air", n_cars=3)
    speeds = bench.np.arange(0.0, 401.0, 20.0)
    found, _, _ = bench.baseline_onsets(params, speeds)
    ours = onsets(params, speeds)
    assert len(found) == len(ours)
    assert max(abs(o.U_mps - b) for o, b in zip(ours, found)) < 1e-4


@pytest.mark.slow
def test_bench_long_onsets_threads_compares_the_same_run():
    """The default-threads and one-thread runs are the same onsets in fresh interpreters."""
    r = _load("bench_long_onsets").measure_threads(n_cars=2, repeats=1)
    assert r["same_onsets"] and len(r["default_s"]) == len(r["single_s"]) == 1
    assert all(t > 0 for t in r["default_s"] + r["single_s"])


def test_bench_bogie_baselines_give_the_same_onsets_and_responses():
    """The bogie train's onsets equal the replaced path's; its banded steady state equals a dense solve."""
    bench = _load("bench_bogie")
    r = bench.measure_onsets(n_cars=3)
    assert r["onsets"] == r["baseline_onsets"] > 0
    assert r["difference"] < 1e-4          # the baseline bisects to 1e-7 relative of ~300 m/s
    route = bench.banded_route(10)        # 70 coordinates: above DENSE_MAX_DOF, band 9 + 9 + 1 <= 35
    assert route["banded"] and route["lower"] == route["upper"] == 9
    row = bench.steady_state_row(10, n_speeds=20)
    assert row["dense_difference"] < 1e-10


@pytest.mark.slow
def test_bench_active_baseline_sees_the_same_loop():
    r = _load("bench_active").measure(n_cars=2, budget_s=2.0, speed_step=100.0)
    assert r["abscissa_difference"] < 1e-8 and r["stable"] and r["certified"]
    # the replaced path's statistics leave the sensor noise out: ours includes it, so it is larger
    assert r["tail_reported_rms"] > r["tail_field_rms"]
