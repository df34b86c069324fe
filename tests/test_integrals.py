"""Integrals of sampled spectra on uneven grids and of discontinuous tables.

Simpson's rule on very uneven steps has negative weights: a tabulated spectrum with a step
gave y RMS exactly 0 (clamped) or -45 %, `weighted_rms_from_psd` 559 for 1, `lti_response`
NaN. Every number here is checked against an independent dense trapezoid of the same
integrand, or against a closed form.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from trainss import (
    BuffetingForce,
    buffeting_response,
    lti_response,
    plant,
    preset,
    response_csd,
    sperling_wz,
    weighted_rms_from_psd,
    weighting_gain,
)
from trainss._integrals import SIMPSON_STEP_RATIO, half_grid, integrate, weights
from trainss.comfort import SPERLING_WZ_CONSTANT, sperling_lateral_factor

TABLE2 = preset("sakuma2008-table2")
UNIT = control.tf(1, 1)

# (frequencies, PSD) of the tables: steps 1e-6 and 1e-4 Hz wide, ramps that start or stop
# at a knot, triangles resolved by three knots 1e-6 and 1e-3 Hz apart
TABLES = {
    "step 1e-6 Hz": ([0.5, 1.0, 1.000001, 3.0], [0.0, 0.0, 1e4, 1e4]),
    "step 1e-4 Hz": ([0.5, 1.0, 1.0001, 3.0], [0.0, 0.0, 1e4, 1e4]),
    "ramp from a kink": ([0.5, 1.0, 1.0001, 3.0], [0.0, 0.0, 0.0, 1e4]),
    "step down": ([0.5, 2.0, 2.00001, 3.0], [1e4, 1e4, 0.0, 0.0]),
    "spike 1e-6 Hz": ([0.5, 1.0, 1.000001, 1.000002, 3.0], [0.0, 0.0, 1e4, 0.0, 0.0]),
    "spike 1e-3 Hz": ([0.5, 2.0, 2.001, 2.002, 3.0], [0.0, 0.0, 1e4, 0.0, 0.0]),
}


def _dense_reference(params, force, zeta=0.0, dense=100_001):
    """y RMS (N,) and W_d-weighted RMS floor acceleration at zeta (N,) by a trapezoid of
    response_csd on a dense uniform grid that holds the table's knots."""
    lo, hi = force.band_hz(params)
    f = np.unique(np.concatenate([np.linspace(lo, hi, dense), force.knots_hz(params)]))
    S = response_csd(params, force, f)
    y, alpha, cross = S[:, 0::2, 0::2], S[:, 1::2, 1::2], S[:, 0::2, 1::2]
    diag = np.arange(params.n_cars)
    floor = (y[:, diag, diag] + zeta**2 * alpha[:, diag, diag] + 2 * zeta * cross[:, diag, diag]).real
    weighted = floor * ((2 * np.pi * f) ** 4 * weighting_gain(f) ** 2)[:, None]
    return (np.sqrt(np.trapezoid(y[:, diag, diag].real, f, axis=0)),
            np.sqrt(np.trapezoid(weighted, f, axis=0)))


# ---- the rule itself ---------------------------------------------------------------------------------
def _random_grid(rng, n):
    """Steps spread over six decades, in random order: the grids that broke Simpson's rule."""
    steps = 10 ** rng.uniform(-6, 0, size=n - 1)
    return np.concatenate([[0.5], 0.5 + np.cumsum(steps)])


def test_weights_are_nonnegative_sum_to_the_length_and_integrate_broken_lines_exactly():
    rng = np.random.default_rng(25)
    for _ in range(500):
        x = _random_grid(rng, int(rng.integers(2, 40)))
        kinks = rng.choice(x, size=min(3, x.size), replace=False)
        w = weights(x, kinks)
        assert np.all(w >= 0) and w.sum() == pytest.approx(x[-1] - x[0], rel=1e-12)
        # a broken line with its kinks at the breaks: exact (Simpson's pairs and trapezoids both are)
        slopes = rng.normal(size=kinks.size + 1)
        g = np.interp(x, np.sort(kinks), rng.normal(size=kinks.size)) + slopes[0] * x
        exact = np.sum(np.diff(x) * (g[1:] + g[:-1]) / 2)
        assert integrate(g, x, kinks) == pytest.approx(exact, rel=1e-10, abs=1e-12)


def test_weights_are_simpsons_on_even_grids_and_never_pair_across_a_break():
    x = np.linspace(0.0, 1.0, 101)
    assert integrate(x**3, x) == pytest.approx(0.25, abs=1e-15)          # Simpson is exact for cubics
    odd = x[:100] / x[99]                                               # 99 steps: the parabola's end step
    assert integrate(odd**3, odd) == pytest.approx(0.25, rel=1e-7)
    # a triangle on its three knots: the trapezoids' h, not a parabola's 4/3 h
    tri = np.array([0.0, 1.0, 0.0])
    assert integrate(tri, np.array([0.0, 1.0, 2.0]), breaks=[1.0]) == pytest.approx(1.0, rel=1e-15)
    # steps more than SIMPSON_STEP_RATIO apart are trapezoids: weight h/2 at each end
    w = weights(np.array([0.0, 1.0, 1.0 + 1.01 * SIMPSON_STEP_RATIO]))
    assert w.tolist() == pytest.approx([0.5, 0.5 + 0.505 * SIMPSON_STEP_RATIO, 0.505 * SIMPSON_STEP_RATIO])


def test_half_grid_keeps_the_ends_and_the_knots():
    x = np.linspace(0.0, 1.0, 10)
    kept = half_grid(x, keep=x[[3, 5]])
    assert kept.tolist() == [0, 2, 3, 4, 5, 6, 8, 9]


# ---- the defects, each against a dense reference -----------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", list(TABLES))
def test_discontinuous_tables_give_the_dense_rms(name):
    # main gave y RMS 0 (steps 1e-6 Hz wide, spikes), -45 % (1e-4 Hz) and +15 % (a 1e-3 Hz spike)
    f, s = TABLES[name]
    force = BuffetingForce(table_f_hz=f, table_psd=s)
    r = buffeting_response(TABLE2, force, [TABLE2.U], en12299=False, modes=False)
    y, a_wd = _dense_reference(TABLE2, force)
    np.testing.assert_allclose(r.y_rms_m[0], y, rtol=2e-4)
    np.testing.assert_allclose(r.a_wd_rms_mps2[0, :, 1], a_wd, rtol=2e-4)
    assert r.grid_change[0] < 1e-3


def test_weighted_rms_from_psd_on_a_step_sampled_at_uneven_knots():
    # 0.5 (m/s^2)^2/Hz from 1.000001 to 3 Hz and the 1e-6 Hz ramp up to it: variance 1 - 2.5e-7; main gave 559
    f = [0.5, 1.0, 1.000001, 3.0]
    variance = 0.5 * (3.0 - 1.000001) + 0.5 * 1e-6 / 2
    assert float(weighted_rms_from_psd(f, [0.0, 0.0, 0.5, 0.5], UNIT)) == pytest.approx(math.sqrt(variance),
                                                                                      rel=1e-12)
    # W_d on a finer uneven grid against a dense trapezoid of the same broken line
    grid = np.unique(np.concatenate([np.geomspace(0.5, 3.0, 60), [1.0, 1.000001]]))
    psd = np.where(grid > 1.0000005, 0.5, 0.0)
    dense = np.unique(np.concatenate([np.linspace(0.5, 3.0, 400_001), grid]))
    line = np.interp(dense, grid, psd)
    reference = math.sqrt(np.trapezoid(line * weighting_gain(dense) ** 2, dense))
    assert float(weighted_rms_from_psd(grid, psd, breaks_hz=[1.0, 1.000001])) == pytest.approx(reference, rel=2e-4)


def test_sperling_spectral_form_spans_no_break():
    # a triangle on three knots: Simpson's parabola gave 4/3 of its power, so Wz (1/3)^0.15 too large
    f = np.array([1.0, 1.001, 1.002])
    psd = np.array([0.0, 100.0, 0.0])
    power = 100.0 * 0.001 * (sperling_lateral_factor(1.001) / 1.001) ** (2 / 3)
    expected = SPERLING_WZ_CONSTANT * 2**0.15 * 100**0.3 * power**0.15
    assert float(sperling_wz(f, psd, "spectral", breaks_hz=f)) == pytest.approx(float(expected), rel=1e-6)


def test_lti_response_on_an_uneven_grid_is_finite_and_converges():
    # main: NaN (a negative Simpson integral under the square root)
    p = preset("sakuma2008-table2", n_cars=2)
    force = BuffetingForce(table_f_hz=[0.5, 1.0, 1.000001, 3.0], table_psd=[0.0, 0.0, 1e4, 1e4])
    coarse = np.concatenate([np.linspace(0.5, 1.0, 20), [1.000001], np.linspace(1.1, 3.0, 5)])
    fine = np.unique(np.concatenate([np.linspace(0.5, 3.0, 100_001), [1.000001]]))
    sys = plant(p, "floor")
    rough, dense = lti_response(sys, p, force, coarse), lti_response(sys, p, force, fine)
    assert np.all(np.isfinite(rough.rms)) and np.all(rough.rms > 0)
    # the coarse grid's error is within its own convergence figure; the dense one's is tiny
    assert np.max(np.abs(rough.rms / dense.rms - 1)) < max(rough.relative_change, 1e-3) * 3
    assert dense.relative_change < 1e-5


# ---- fuzz: random uneven and discontinuous tables ----------------------------------------------------
def _random_table(rng):
    """3-8 knots in 0.3-6 Hz, a third of them doubled 1e-7 to 1e-3 Hz apart (a step or a spike), values
    spread over four decades with zeros."""
    base = np.sort(rng.uniform(0.3, 6.0, size=int(rng.integers(3, 9))))
    doubled = base[rng.uniform(size=base.size) < 0.35] + 10 ** rng.uniform(-7, -3)
    f = np.unique(np.concatenate([base, doubled]))
    s = 10 ** rng.uniform(0, 4, size=f.size) * (rng.uniform(size=f.size) > 0.3)
    if not np.any(s > 0):
        s[rng.integers(f.size)] = 1e3
    return f, s


@pytest.mark.parametrize("seed", range(12))
def test_fuzz_random_uneven_discontinuous_tables_against_a_dense_reference(seed):
    """y RMS and a_Wd at the car centres within 1e-3 of a 1e5-point trapezoid (the stated tolerance),
    and within the response's own convergence figure (grid_change bounds the error)."""
    rng = np.random.default_rng(1000 + seed)
    p = preset("sakuma2008-table2", n_cars=2)
    f, s = _random_table(rng)
    force = BuffetingForce(table_f_hz=f, table_psd=s)
    r = buffeting_response(p, force, [p.U], en12299=False, modes=False)
    y, a_wd = _dense_reference(p, force)
    errors = np.concatenate([r.y_rms_m[0] / y - 1, r.a_wd_rms_mps2[0, :, 1] / a_wd - 1])
    assert np.abs(errors).max() < 1e-3
    assert np.abs(errors).max() <= max(r.grid_change[0], 2e-5)
