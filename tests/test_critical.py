"""The critical-speed engine: Newton on the crossing conditions, continuation with its global
check, against an exhaustive scan and bisection written here from scratch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainss import first_onset, onsets, preset, speed_model, stability_map
from trainss._critical import (
    INSTABILITY_RTOL,
    ZERO_RTOL,
    Pencil,
    first_onsets,
    long_first_onset,
    refine_divergence,
    refine_flutter,
    scan_first_onset,
)
from trainss.model import assemble, first_order
from trainss.sweep import ONSET_CODES

TABLE1_AIR = preset("sakuma2008-table1-air")


def _spectrum(params, U: float):
    eigs = np.linalg.eigvals(first_order(assemble(params.replace(U=float(U))))[0])
    scale = max(1.0, float(np.abs(eigs).max()))
    unstable = (eigs.real > INSTABILITY_RTOL * scale) & (np.abs(eigs) > ZERO_RTOL * scale)
    return eigs, scale, unstable


def reference_first_onset(params, speeds) -> tuple[str, float]:
    """Exhaustive scan of the grid and bisection to 1e-9 relative, by fresh assemblies and
    numpy's eigvals (none of the engine's code): the first onset's type and speed."""
    counts = [int(_spectrum(params, U)[2].sum()) for U in speeds]
    if counts[0]:
        return "unstable", float(speeds[0])
    rises = [i for i in range(1, len(speeds)) if counts[i] > 0]
    if not rises:
        return "none", math.nan
    lo, hi = float(speeds[rises[0] - 1]), float(speeds[rises[0]])
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _spectrum(params, mid)[2].any() else (mid, hi)
    eigs, scale, unstable = _spectrum(params, hi)
    newest = eigs[unstable][np.argmin(eigs[unstable].real)]
    return ("flutter" if abs(newest.imag) > ZERO_RTOL * scale else "divergence"), 0.5 * (lo + hi)


# ---- Newton on the crossing conditions ------------------------------------------------------------
def test_flutter_newton_solves_the_crossing_condition_and_its_slope():
    model = speed_model(TABLE1_AIR)
    pencil = Pencil(model)
    speeds = np.arange(0.0, 301.0, 10.0)
    scanned = scan_first_onset(model, speeds, bisect=True)
    assert scanned.kind == "flutter"
    # from a deliberately poor start (3 m/s and 2 % in frequency off)
    start = scanned.crossing
    found = refine_flutter(pencil, start.U + 3.0, 1.02 * start.omega, start.vector)
    assert found.U == pytest.approx(scanned.U, abs=1e-4)  # bisection's own tolerance is 2e-5 m/s
    mats = model.matrices(found.U)
    q = pencil.shape(found.vector)
    w = found.omega
    Z = mats.K - w**2 * mats.M + 1j * w * mats.C
    assert np.linalg.norm(Z @ q) < 1e-12 * np.linalg.norm(mats.K) * np.linalg.norm(q)
    # d(lambda)/dU against central differences of the eigenvalue on both sides
    h = 1e-3
    near = [np.linalg.eigvals(model.state_matrix(found.U + d)) for d in (-h, h)]
    moved = [e[np.argmin(np.abs(e - 1j * w))] for e in near]
    assert (moved[1] - moved[0]) / (2 * h) == pytest.approx(found.slope, rel=1e-5)
    assert found.slope.real > 0  # the pair enters the right half-plane


def test_divergence_newton_finds_the_singular_stiffness():
    p = TABLE1_AIR.replace(n_cars=1)
    model = speed_model(p, without="end_terms")
    # one car, k_f = k_b: the Munk moment balances the support springs' yaw stiffness
    half = p.car_length / 2
    closed = p.beta * math.sqrt(p.k_b * half / (p.confinement * p.fluid_mass_per_length))
    found = refine_divergence(Pencil(model), 0.9 * closed, np.array([0.0, 1.0]))
    assert found.kind == "divergence" and found.omega == 0.0
    assert found.U == pytest.approx(closed, rel=1e-12)
    assert np.linalg.svd(model.matrices(found.U).K, compute_uv=False).min() < 1e-9 * p.k_b
    assert found.slope.real > 0


# ---- continuation against the exhaustive scan -----------------------------------------------------
# Ranges the random trains are drawn from (SI), around Part 2's tables (f_n stays 1: a nose
# recovering less than the full momentum flux feeds the nose car from the lowest speeds on).
BASE_RANGES = {"C_N": (0.003, 0.02), "C_T": (0.006, 0.02), "gamma": (0.0, 0.8), "beta": (0.4, 0.95),
               "k_theta": (0.0, 6.0e7), "k_eta": (2.0e3, 3.0e4), "tunnel_radius_ratio": (1.6, 3.0),
               "f_t": (0.6, 1.0), "C_b": (0.0, 0.3)}
SWEPT = ("C_N", "k_theta", "gamma", "beta", "k_eta", "f_t", "tunnel_radius_ratio")
SPEEDS = np.arange(0.0, 401.0, 10.0)


def _random_map(seed: int):
    rng = np.random.default_rng(seed)
    changes = {name: float(rng.uniform(*span)) for name, span in BASE_RANGES.items()}
    if rng.uniform() < 0.5:  # half of the trains with support dampers (Table 2 has 7.66e4 N s/m)
        changes["c_f"] = changes["c_b"] = float(rng.uniform(0.0, 8.0e4))
    params = preset("sakuma2008-table1-air", n_cars=int(rng.integers(5, 31)), **changes)
    sweep = {}
    for name in rng.choice(SWEPT, size=2, replace=False):
        lo, hi = BASE_RANGES[name]
        start = rng.uniform(lo, lo + 0.7 * (hi - lo))
        sweep[str(name)] = np.linspace(start, start + 0.3 * (hi - lo), 3 if not sweep else 4)
    return params, sweep


MAP_SEEDS = range(5)


@pytest.fixture(scope="module")
def random_maps():
    """Five random maps (3 x 4 columns, 5 to 30 cars): the map's onsets, the engine's routes on
    the map's rows, and the exhaustive reference at every column."""
    out = []
    for seed in MAP_SEEDS:
        params, sweep = _random_map(seed)
        ds = stability_map(params, sweep, speeds=SPEEDS, scheduler="serial", progress=False)
        (first, row), (last, column) = sweep.items()
        trains = [params.replace(**{first: float(a), last: float(b)}) for a in row for b in column]
        row = column.size
        parents = [None if k == 0 else (k - 1 if k % row else k - row) for k in range(len(trains))]
        above = [[k - row] if k >= row else [] for k in range(len(trains))]
        found = first_onsets([speed_model(t) for t in trains], SPEEDS, parents, neighbours=above)
        out.append((params, ds, found, [reference_first_onset(t, SPEEDS) for t in trains]))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(MAP_SEEDS)))
def test_continued_map_equals_the_exhaustive_scan(random_maps, index):
    params, ds, found, reference = random_maps[index]
    codes = {code: name for name, code in ONSET_CODES.items()}
    kinds = [codes[int(c)] for c in ds["onset_type"].values.ravel()]
    assert kinds == [kind for kind, _ in reference], params
    for U, (_, expected) in zip(ds["critical_speed"].values.ravel(), reference):
        assert (math.isnan(U) and math.isnan(expected)) or U == pytest.approx(expected, abs=0.01)
    # the engine on the map's rows is what the map ran
    assert [r.kind for r in found] == kinds
    np.testing.assert_array_equal([r.U for r in found], ds["critical_speed"].values.ravel())


@pytest.mark.slow
def test_random_maps_were_mostly_continued(random_maps):
    # columns whose onset is not in the first speed interval (where nothing is left to continue)
    routes = [r.route for _, _, found, _ in random_maps for r in found if r.U > SPEEDS[1]]
    continued = sum(route in ("continued", "switched") for route in routes)
    assert len(routes) >= 20 and continued >= 0.6 * len(routes)


@pytest.mark.slow
def test_global_check_catches_flutter_overtaken_by_divergence():
    # C_N = 0.004: the tail-driven flutter speed rises with k_theta and passes the divergence
    # speed (which k_theta barely moves); the flutter crossing still exists above it
    p = TABLE1_AIR.replace(C_N=0.004)
    k_theta = np.linspace(8.0e7, 1.3e8, 6)
    models = [speed_model(p.replace(k_theta=float(k))) for k in k_theta]
    found = first_onsets(models, SPEEDS, [None, 0, 1, 2, 3, 4])
    reference = [reference_first_onset(p.replace(k_theta=float(k)), SPEEDS) for k in k_theta]
    assert [r.kind for r in found] == [kind for kind, _ in reference]
    np.testing.assert_allclose([r.U for r in found], [U for _, U in reference], atol=0.01)
    switch = next(i for i, (kind, _) in enumerate(reference) if kind == "divergence")
    assert switch > 0 and reference[switch - 1][0] == "flutter"
    # the flutter branch continued into the switching train lies above its divergence ...
    flutter = refine_flutter(Pencil(models[switch]), found[switch - 1].crossing.U,
                             found[switch - 1].crossing.omega, found[switch - 1].crossing.vector)
    assert flutter is not None and flutter.U > found[switch].U + 1.0
    # ... and the global check saw the divergence below it
    assert found[switch].route in ("switched", "check failed")
    assert all(r.route == "continued" for r in found[1:switch])


# ---- long trains ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name, n_cars, speeds", [
    ("sakuma2008-table1-air", 100, np.arange(300.0, 401.0, 20.0)),   # divergence near the Bloch one
    ("sakuma2008-table3", 100, np.arange(140.0, 201.0, 10.0)),       # flutter of a damped train
    ("sakuma2008-table1-air", 200, np.arange(300.0, 401.0, 20.0)),
])
@pytest.mark.slow
def test_banded_first_onset_equals_the_dense_scan(name, n_cars, speeds):
    params = preset(name, n_cars=n_cars)
    banded = long_first_onset(params, speeds, dense_check=False)
    dense = scan_first_onset(speed_model(params), speeds)
    assert banded.route == "long" and banded.kind == dense.kind
    assert banded.U == pytest.approx(dense.U, rel=1e-9)
    assert banded.f_hz == pytest.approx(dense.f_hz, rel=1e-9, abs=1e-12)


@pytest.mark.slow
def test_first_onset_of_short_and_long_trains():
    speeds = np.arange(0.0, 301.0, 10.0)
    # a short train: the first of `onsets`
    short = first_onset(TABLE1_AIR, speeds)
    every = onsets(TABLE1_AIR, speeds)[0]
    assert (short.type, short.f_hz) == (every.type, pytest.approx(every.f_hz, rel=1e-9))
    assert short.U_mps == pytest.approx(every.U_mps, rel=1e-12)
    assert first_onset(TABLE1_AIR, [250.0, 300.0]).type == "unstable"
    assert first_onset(preset("sakuma2008-table1-vacuum"), [0.0, 300.0]) is None
    # a long one, unstable at the first speed: its fastest-growing mode
    long = first_onset(TABLE1_AIR.replace(n_cars=120), [360.0, 380.0])
    eigs = np.linalg.eigvals(first_order(assemble(TABLE1_AIR.replace(n_cars=120, U=360.0)))[0])
    assert long.type == "unstable" and long.eigenvalue.real == pytest.approx(eigs.real.max(), rel=1e-8)
    # the energy balance of a long train's divergence: fed by the Munk moment, zero in total
    onset = first_onset(TABLE1_AIR.replace(n_cars=120), np.arange(300.0, 401.0, 20.0))
    energy = onset.energy_per_cycle
    assert onset.type == "divergence" and energy["munk"] > 0
    assert abs(sum(energy.values())) < 1e-6 * energy["munk"]


def test_decay_is_the_mirror_of_growth_and_marginal_is_neither():
    from trainss._critical import all_decaying, decaying_mask, unstable_mask

    rng = np.random.default_rng(5)
    eigs = rng.normal(size=(6, 40)) + 1j * rng.normal(size=(6, 40))
    eigs[:, :4] = [1e-13, -1e-13, 1e-9j, 0.0]  # within the tolerance of zero, and numerically zero
    np.testing.assert_array_equal(decaying_mask(eigs), unstable_mask(-eigs.conj()))
    assert not (decaying_mask(eigs) & unstable_mask(eigs)).any()
    assert not decaying_mask(eigs)[:, :4].any() and not unstable_mask(eigs)[:, :4].any()
    # a train in vacuum without damping: nothing grows, nothing decays
    vacuum = np.linalg.eigvals(first_order(assemble(preset("sakuma2008-table1-vacuum", n_cars=3)))[0])
    assert not unstable_mask(vacuum).any() and not all_decaying(vacuum)
    damped = np.linalg.eigvals(first_order(assemble(preset("sakuma2008-table2")))[0])
    assert all_decaying(damped) and all_decaying(np.stack([damped, damped])).tolist() == [True, True]


def test_every_eigenvalue_grows_decays_or_is_marginal_by_the_one_tolerance():
    from trainss._critical import all_decaying, unstable_mask

    omega, tiny = 3.0, 1e-16 * 3.0          # round-off of an undamped pair at |s| = 3
    damped = np.array([-0.1 + omega * 1j, -0.1 - omega * 1j, -2.0])
    assert all_decaying(damped) and not unstable_mask(damped).any()
    for marginal in ([tiny + omega * 1j, tiny - omega * 1j], [-tiny + omega * 1j, -tiny - omega * 1j],
                     [0.0, 0.0], [-1e-12, -2.0]):  # undamped pairs on either side, a double zero, a zero root
        spectrum = np.concatenate([damped, marginal])
        assert not all_decaying(spectrum) and not unstable_mask(spectrum).any()
    growing = np.concatenate([damped, [0.5 + omega * 1j]])
    assert not all_decaying(growing) and unstable_mask(growing).sum() == 1
    # stacked spectra give one flag each; no eigenvalue at all is vacuously decaying
    assert all_decaying(np.stack([damped, growing[:3]])).tolist() == [True, True]
    assert all_decaying(np.zeros(0)) is True


def test_any_systems_stability_is_judged_pole_by_pole():
    from trainss._critical import all_decaying, system_all_decaying, system_decaying_mask

    # a closed loop's slow modes beside controller poles at 1e11 1/s: the train's tolerance, relative to
    # the largest eigenvalue, calls Re s = -1 marginal; pole by pole it decays
    slow = np.array([-1.0 + 2j, -1.0 - 2j, -0.3])
    loop = np.concatenate([slow, [-2e11, -1e11 + 1e11j, -1e11 - 1e11j]])
    assert system_all_decaying(loop) and not all_decaying(loop)
    # undamped to round-off (either sign), a zero root or growth: not stable, whatever the other poles
    for bad in (-1e-15 + 2j, 1e-15 + 2j, 0.0, 1e-3):
        assert not system_all_decaying(np.append(loop, bad)) and not system_all_decaying(np.append(slow, bad))
    # the tolerance is 1e-12 of each pole's size: just inside and just outside it
    s = np.array([-0.9e-12 * 5 + 5j, -1.1e-12 * 5 + 5j])
    assert system_decaying_mask(s).tolist() == [False, True]
    # on one train's spectrum the two judgements agree
    damped = np.linalg.eigvals(first_order(assemble(preset("sakuma2008-table2")))[0])
    assert system_all_decaying(damped) and all_decaying(damped)
