"""Random tunnel buffeting: limits, closed forms, spectral vs sample statistics, grids, bad input."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.integrate

import trainss.buffeting.grids as buffeting_grids
from trainss import (
    BuffetingForce,
    InputError,
    TooLargeError,
    TravellingForce,
    buffeting_forces,
    buffeting_response,
    comfort_quadrature,
    force_csd,
    generalized_forces,
    preset,
    response_csd,
    simulate_buffeting,
    steady_state,
    weighting_gain,
)
from trainss._critical import eigensystem, unstable_count
from trainss._integrals import integrate
from trainss.model import assemble, first_order
from trainss.solvers import harmonic_response, solve_block_tridiagonal, tridiagonal_blocks

TABLE2 = preset("sakuma2008-table2")
TABLE3 = preset("sakuma2008-table3")


def sinusoid_of(params, force):
    """The paper's travelling sinusoid at the field's centre frequency and speed."""
    return TravellingForce(speed=force.convection_speed(params), frequency=force.centre_frequency(params),
                           C_E=force.C_E)


@pytest.mark.parametrize("params", [TABLE2, TABLE3], ids=["table2", "table3"])
def test_narrow_band_limit_is_the_sinusoid_rms_for_every_car(params):
    speeds = [60.0, 102.3]
    force = BuffetingForce(log_width=1e-4)
    r = buffeting_response(params, force, speeds)
    for i, U in enumerate(speeds):
        p = params.replace(U=U)
        ss = steady_state(p, sinusoid_of(p, force))
        np.testing.assert_allclose(r.y_rms_m[i], ss.y_amplitude[0] / math.sqrt(2), rtol=1e-5)
        np.testing.assert_allclose(r.alpha_rms_rad[i], ss.alpha_amplitude[0] / math.sqrt(2), rtol=1e-5)
        # the floor acceleration at the centre: omega_E^2 |y| / sqrt(2)
        omega = 2 * math.pi * force.centre_frequency(p)
        np.testing.assert_allclose(r.accel_rms_mps2[i, :, 1], omega**2 * ss.y_amplitude[0] / math.sqrt(2),
                                   rtol=1e-5)


def test_narrow_band_error_falls_as_the_square_of_the_log_width():
    errors = []
    for s in (1e-2, 1e-3):
        force = BuffetingForce(log_width=s)
        r = buffeting_response(TABLE2, force)
        ss = steady_state(TABLE2, sinusoid_of(TABLE2, force))
        errors.append(np.abs(r.y_rms_m[0] / (ss.y_amplitude[0] / math.sqrt(2)) - 1).max())
    assert 0.005 < errors[1] / errors[0] < 0.02


def single_car(zeta):
    """One car in vacuum, equal supports: y and alpha decouple; y is m y'' + c y' + k y = Fy."""
    p = preset("sakuma2008-table1-vacuum", n_cars=1, U=50.0)
    k = p.k_f + p.k_b
    c = 2 * zeta * math.sqrt(k * p.car_mass)
    return p.replace(c_f=c / 2, c_b=c / 2), k, c


@pytest.mark.slow
@pytest.mark.parametrize("zeta", [1e-3, 1e-4])
def test_white_noise_on_a_lightly_damped_car_has_the_closed_form_rms(zeta):
    params, k, c = single_car(zeta)
    s0 = 1.0e3                      # (N/m)^2/Hz, flat from 1e-4 to 1e3 Hz
    # V_E = 5e6 m/s: k* l = 2 pi f l / V_E < 2e-2 even at 1 kHz, so Fy = 2 l F (white)
    force = BuffetingForce(table_f_hz=[1e-4, 1e3], table_psd=[s0, s0], speed_ratio=1e5)
    r = buffeting_response(params, force)
    g = s0 * params.car_length**2                 # one-sided PSD of Fy, N^2/Hz
    exact = math.sqrt(g / (4 * k * c))            # int_0^inf G |H|^2 df of the oscillator
    error = abs(r.y_rms_m[0, 0] / exact - 1)
    assert error < 5e-4
    # the reported half-grid change is a bound on the actual error
    assert error < r.grid_change[0] < 1e-2


def test_frozen_generalized_forces_are_the_papers_travelling_force():
    params = TABLE2.replace(n_cars=3, car_length=(25.0, 21.0, 27.0))
    force = BuffetingForce()
    f = np.array([0.7, 2.9, 9.0])
    csd = force_csd(params, force, f)
    speed = force.convection_speed(params)
    for i, fi in enumerate(f):
        p = generalized_forces(params, TravellingForce(wavelength=speed / fi, speed=speed, C_E=force.C_E))
        p = p / TravellingForce(wavelength=1.0, speed=1.0, C_E=force.C_E).amplitude(params)
        expected = force.psd(params, fi) * np.outer(p, p.conj())
        np.testing.assert_allclose(csd[i], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def corcos_by_quadrature(params, force, f, row, col):
    """E[f_row f_col^*] of the Corcos field by brute-force double quadrature over the two cars."""
    half, centres = params.per_car("car_length") / 2, params.car_centres()
    k = 2 * np.pi * f / force.convection_speed(params)
    a = float(force.decay_rate(params, f))
    (i, m), (j, n) = divmod(row, 2), divmod(col, 2)

    def part(fun, below, above):
        return scipy.integrate.dblquad(
            lambda z2, z1: fun(np.exp(-1j * k * (centres[i] + z1 - centres[j] - z2)
                                      - a * abs(centres[i] + z1 - centres[j] - z2)) * z1**m * z2**n),
            -half[i], half[i], below, above, epsabs=1e-12, epsrel=1e-12)[0]

    # on one car the kernel has a kink along z1 = z2: integrate either side of it
    pieces = [(-half[j], half[j])] if i != j else [(-half[j], lambda z1: z1), (lambda z1: z1, half[j])]
    total = sum(part(np.real, *piece) + 1j * part(np.imag, *piece) for piece in pieces)
    return force.psd(params, f) * total


def test_corcos_cross_spectra_equal_double_quadrature():
    params = TABLE2.replace(n_cars=3, car_length=(25.0, 20.0, 25.0))
    force = BuffetingForce(coherence="corcos", kappa=0.7)
    f = 2.2
    csd = force_csd(params, force, [f])[0]
    for row, col in [(0, 0), (1, 1), (0, 1), (1, 0), (0, 2), (1, 3), (2, 5), (3, 4)]:
        expected = corcos_by_quadrature(params, force, f, row, col)
        assert csd[row, col] == pytest.approx(expected, rel=1e-9, abs=1e-10 * abs(csd).max())


def test_corcos_cross_spectral_matrix_is_a_covariance():
    params = TABLE2.replace(n_cars=4)
    csd = force_csd(params, BuffetingForce(coherence="corcos", kappa=0.5), [0.5, 3.0, 15.0])
    np.testing.assert_allclose(csd, np.conj(csd.transpose(0, 2, 1)), atol=1e-12 * np.abs(csd).max())
    for matrix in csd:
        eigenvalues = np.linalg.eigvalsh(matrix)
        assert eigenvalues.min() > -1e-9 * eigenvalues.max()


def test_frozen_equals_corcos_as_kappa_grows():
    f = np.array([0.6, 2.9, 12.0])
    frozen = force_csd(TABLE2, BuffetingForce(), f)
    near = force_csd(TABLE2, BuffetingForce(coherence="corcos", kappa=1e8), f)
    np.testing.assert_allclose(near, frozen, rtol=1e-6, atol=1e-6 * np.abs(frozen).max())
    exact = force_csd(TABLE2, BuffetingForce(coherence="corcos", kappa=math.inf), f)
    np.testing.assert_allclose(exact, frozen, rtol=1e-10, atol=1e-10 * np.abs(frozen).max())
    r_frozen = buffeting_response(TABLE2, BuffetingForce(), [90.0])
    r_corcos = buffeting_response(TABLE2, BuffetingForce(coherence="corcos", kappa=1e8), [90.0])
    for name in ("y_rms_m", "alpha_rms_rad", "stroke_rms_m", "a_wd_rms_mps2"):
        np.testing.assert_allclose(getattr(r_corcos, name), getattr(r_frozen, name), rtol=1e-6)
    # a finite kappa decorrelates the cars: the coherent sum over a car shrinks
    r_decay = buffeting_response(TABLE2, BuffetingForce(coherence="corcos", kappa=0.5), [90.0])
    assert np.all(r_decay.y_rms_m != r_frozen.y_rms_m)


def test_response_csd_matches_the_response_psds():
    r = buffeting_response(TABLE2, BuffetingForce(), [102.3], keep_psd=True)
    f = r.psd_f_hz[0, :40:7]
    csd = response_csd(TABLE2, BuffetingForce(), f)
    np.testing.assert_allclose(np.diagonal(csd, axis1=1, axis2=2)[:, 0::2].real.T, r.psd_y[0, :, :40:7],
                               rtol=1e-10)
    # the stroke of joint 2 from the full matrix on the whole grid: delta = y2 + l alpha2 - y3 + l alpha3
    grid = r.psd_f_hz[0][np.isfinite(r.psd_f_hz[0])]
    c = np.zeros(10)
    c[[2, 3, 4, 5]] = [1.0, 12.5, -1.0, 12.5]
    stroke_psd = np.einsum("i,fij,j->f", c, response_csd(TABLE2, BuffetingForce(), grid), c).real
    assert math.sqrt(integrate(stroke_psd, grid)) == pytest.approx(r.stroke_rms_m[0, 1], rel=1e-10)


def test_floor_points_and_car_ends():
    positions = {"centre": 0.0, "rear end": 12.5, "front end": -12.5}
    r = buffeting_response(TABLE2, BuffetingForce(), [102.3], positions=positions)
    np.testing.assert_allclose(r.floor_rms_m[0, :, 0], r.y_rms_m[0], rtol=1e-12)
    np.testing.assert_allclose(r.floor_rms_m[0, :, 1], r.end_rms_m[0, :, 1], rtol=1e-12)
    np.testing.assert_allclose(r.floor_rms_m[0, :, 2], r.end_rms_m[0, :, 0], rtol=1e-12)


def test_rms_is_grid_converged():
    params = TABLE3       # aerodynamic damping only: damping ratios 5e-5 .. 5e-4
    speeds = [60.0, 102.3]
    coarse = buffeting_response(params, BuffetingForce(), speeds)
    fine = buffeting_response(params, BuffetingForce(), speeds, grid_density=3.0)
    assert coarse.grid == "modal"
    for name in ("y_rms_m", "alpha_rms_rad", "a_wd_rms_mps2", "stroke_rms_m"):
        change = np.abs(getattr(coarse, name) / getattr(fine, name) - 1)
        assert change.max() < 2e-3
        assert change.max() <= coarse.grid_change.max()
    assert np.all(fine.grid_change < coarse.grid_change)


@pytest.mark.slow
def test_long_train_band_grid_equals_the_modal_grid(monkeypatch):
    params = TABLE2.replace(n_cars=70)
    bands = buffeting_response(params, BuffetingForce(), [102.3])
    assert bands.grid == "bands"
    monkeypatch.setattr(buffeting_grids, "MODAL_GRID_MAX_CARS", 100)
    modal = buffeting_response(params, BuffetingForce(), [102.3])
    assert modal.grid == "modal"
    np.testing.assert_allclose(bands.a_wd_rms_mps2, modal.a_wd_rms_mps2, rtol=1e-4)
    np.testing.assert_allclose(bands.y_rms_m, modal.y_rms_m, rtol=1e-4)
    assert bands.spectral_abscissa[0] < 0 and modal.spectral_abscissa[0] < 0


def test_block_thomas_equals_the_pivoted_banded_solve():
    mats = assemble(TABLE3.replace(n_cars=40), sparse=True)
    omega = 2 * np.pi * np.linspace(0.5, 1.6, 301)
    rhs = np.random.default_rng(1).standard_normal((omega.size, 80)) * (1 + 0.5j)
    expected = harmonic_response(mats, omega, rhs)
    w = omega[:, None, None, None]
    blocks = [k - w * w * m + 1j * w * c for k, m, c in zip(*(tridiagonal_blocks(x) for x in (mats.K, mats.M, mats.C)))]
    got = solve_block_tridiagonal(*blocks, rhs.reshape(omega.size, 40, 2)).reshape(omega.size, 80)
    assert np.abs(got - expected).max() < 1e-9 * np.abs(expected).max()
    # several right-hand sides at once
    many = solve_block_tridiagonal(*blocks, np.stack([rhs, 2 * rhs], axis=-1).reshape(omega.size, 40, 2, 2))
    np.testing.assert_allclose(many[..., 1], 2 * got.reshape(omega.size, 40, 2), rtol=1e-12, atol=0)


def spectral_std(f, psd, record_s):
    """Relative standard deviation of a sample variance over one period T of the spectral representation.

    With complex Gaussian coefficients on the bins f_k = k/T the sample variance is sum_k w_k e_k,
    e_k ~ Exp(1), w_k = G(f_k)/T, so its relative standard deviation is sqrt(sum w_k^2)/sum w_k
    = sqrt(int G^2 df / T) / int G df: one over the square root of bandwidth x record length.
    """
    var = scipy.integrate.simpson(psd, x=f, axis=-1)
    return np.sqrt(scipy.integrate.simpson(psd**2, x=f, axis=-1) / record_s) / var


@pytest.mark.slow
@pytest.mark.parametrize("n_cars, record_s", [(5, 300.0), (16, 120.0)])
def test_sample_rms_of_a_realisation_matches_the_spectral_rms(n_cars, record_s):
    params = TABLE2.replace(n_cars=n_cars)
    force = BuffetingForce()
    spectral = buffeting_response(params, force, keep_psd=True)
    sim = simulate_buffeting(params, force, np.arange(0.0, record_s, 0.01), seed=7)
    assert sim.transient_bound < 1e-3
    f, psd_y = spectral.psd_f_hz[0], spectral.psd_y[0]
    z_y = (sim.y_rms() ** 2 / spectral.y_rms_m[0] ** 2 - 1) / spectral_std(f, psd_y, record_s)
    weighted = spectral.psd_accel[0] * weighting_gain(f) ** 2
    z_a = (sim.a_wd_rms() ** 2 / spectral.a_wd_rms_mps2[0] ** 2 - 1) / spectral_std(f, weighted, record_s)
    assert np.abs(z_y).max() < 4 and np.abs(z_a).max() < 4
    # EN 12299: the 95th percentile of 5 s window RMS lies above the record's RMS
    assert np.all(sim.en12299().a_p95_mps2 > sim.a_wd_rms())


@pytest.mark.slow
def test_independent_seeds_scatter_as_the_spectral_estimate_says():
    # the other estimate of the statistical error: twelve independent records of 60 s
    force = BuffetingForce()
    spectral = buffeting_response(TABLE2, force, keep_psd=True)
    predicted = spectral_std(spectral.psd_f_hz[0], spectral.psd_y[0], 60.0)[0]
    errors = np.array([simulate_buffeting(TABLE2, force, np.arange(0.0, 60.0, 0.02), seed=seed).y_rms()[0] ** 2
                       / spectral.y_rms_m[0, 0] ** 2 - 1 for seed in range(12)])
    assert abs(errors.mean()) < 4 * predicted / math.sqrt(errors.size)
    assert 0.5 < errors.std(ddof=1) / predicted < 1.6


def test_realisation_of_the_force_has_the_spectral_variance():
    params = TABLE2.replace(n_cars=2)
    force = BuffetingForce()
    record = 200.0
    u = buffeting_forces(params, force, np.arange(0.0, record, 0.005), seed=11)
    f = np.geomspace(*force.band_hz(params), 20001)
    csd = force_csd(params, force, f)
    psd = np.diagonal(csd, axis1=1, axis2=2).real.T
    z = (u.var(axis=0) / scipy.integrate.simpson(psd, x=f, axis=-1) - 1) / spectral_std(f, psd, record)
    assert np.abs(z).max() < 4
    # car 2 sees car 1's force V_E / l_car later: the lag of the cross-correlation's peak
    # (the realisation is periodic, so the circular correlation by FFT is the exact one)
    spectra = np.fft.rfft(u, axis=0)
    correlation = np.fft.irfft(spectra[:, 2] * np.conj(spectra[:, 0]), n=u.shape[0])
    assert np.argmax(correlation) * 0.005 == pytest.approx(25.0 / force.convection_speed(params), abs=0.01)


def test_long_train_simulation_runs_banded():
    params = TABLE2.replace(n_cars=80)
    sim = simulate_buffeting(params, BuffetingForce(), np.arange(0.0, 10.0, 0.01), seed=2)
    assert sim.q.shape == (1000, 160) and np.all(np.isfinite(sim.floor_accel_mps2))


def test_unstable_speed_gives_nan_and_a_warning():
    r = buffeting_response(preset("sakuma2008-table1-air"), BuffetingForce(), [100.0, 250.0])
    assert r.stable.tolist() == [True, False]
    assert np.all(np.isfinite(r.y_rms_m[0])) and np.all(np.isnan(r.y_rms_m[1]))
    assert any("U = 250 m/s: the train is unstable" in w for w in r.warnings)
    assert r.to_dict()["cars"][0]["y_rms_m"][1] != r.to_dict()["cars"][0]["y_rms_m"][1]   # NaN (JSON null)


@pytest.mark.parametrize("n_cars", [1, 2, 3])
def test_an_undamped_train_has_no_stationary_response(n_cars):
    # no dampers and no air: every eigenvalue lies on the imaginary axis, on either side by round-off.
    # None grows (the train is not unstable), none decays: no route may report a finite statistic
    params = preset("sakuma2008-table1-vacuum", n_cars=n_cars, U=50.0)
    assert params.c_f == params.c_b == params.rho_f == 0
    eigs = eigensystem(first_order(assemble(params))[0])
    assert unstable_count(eigs) == 0 and np.abs(eigs.real).max() < 1e-12 * np.abs(eigs).max()
    force = BuffetingForce(table_f_hz=[0.1, 20.0], table_psd=[1.0, 1.0])
    r = buffeting_response(params, force)
    assert r.stable.tolist() == [False] and np.all(np.isnan(r.y_rms_m)) and np.all(np.isnan(r.a_wd_rms_mps2))
    assert r.warnings[0].startswith("U = 50 m/s: ") and "no stationary response" in r.warnings[0]
    with pytest.raises(InputError, match="no stationary response"):
        comfort_quadrature(params, force, [50.0])
    with pytest.raises(InputError, match="no stationary response"):
        simulate_buffeting(params, force, np.arange(0.0, 10.0, 0.01))


def test_work_beyond_the_size_limits_is_refused_naming_its_size():
    # the band f_E exp(+-8 s) at s = 3.5 spans e^56; at grid_density 100 its log step is 2e-4: 280 000 points
    # (the spectral Wz: the classic one's 0.2 Hz lines up to 4e12 Hz are refused first)
    with pytest.raises(TooLargeError, match=r"has 2.8e\+05 points; the limit is 200000 points \(lower grid_density"):
        buffeting_response(TABLE2, BuffetingForce(log_width=3.5), grid_density=100.0, wz_method="spectral")
    # 5 000 001 times of 10 generalized forces: one value past 5e7
    with pytest.raises(TooLargeError, match=r"5000001 times for 10 inputs\) has 5e\+07 values; the limit is 50000000"):
        buffeting_forces(TABLE2, BuffetingForce(), 0.01 * np.arange(5_000_001.0))


def test_clearance_warning():
    quiet = buffeting_response(TABLE2, BuffetingForce())
    assert quiet.warnings == ()
    loud = buffeting_response(TABLE2, BuffetingForce(C_E=200.0))
    # one line for each car whose 3 sigma end displacement passes the clearance, in trainss._validity's wording
    beyond = [j + 1 for j in range(TABLE2.n_cars) if 3 * loud.end_rms_m[0, j].max() > loud.clearance_m]
    assert beyond and len(loud.warnings) == len(beyond)
    for car, line in zip(beyond, loud.warnings):
        assert line.startswith(f"U = 102.3 m/s: outside the linear model: 3 sigma of car {car}'s end displacement ")
        assert "exceeds the tunnel clearance R* - a = 2.195 m" in line
    assert any("yaw" in w and "exceeds the small-angle limit 0.1 rad" in w for w in loud.warnings)
    # the response is linear in C_E
    np.testing.assert_allclose(loud.y_rms_m, quiet.y_rms_m * 200.0 / 0.06, rtol=1e-10)


def test_tabulated_spectrum_scales_by_strouhal_similarity():
    f0 = np.array([1.0, 2.0, 3.0, 4.0])
    s0 = np.array([0.0, 4.0e5, 2.0e5, 0.0])
    force = BuffetingForce(table_f_hz=f0, table_psd=s0, table_speed_mps=50.0)
    fast = TABLE2.replace(U=100.0)
    assert force.variance(fast) == pytest.approx(16 * force.variance(TABLE2.replace(U=50.0)))
    assert force.psd(fast, 4.0) == pytest.approx(8 * 4.0e5)
    assert force.band_hz(fast) == (2.0, 8.0)


def test_results_to_xarray_dict_and_plot():
    import matplotlib

    matplotlib.use("Agg")
    r = buffeting_response(TABLE2, BuffetingForce(), [80.0, 100.0], keep_psd=True)
    ds = r.to_xarray()
    assert ds["psd_accel"].dims == ("speed", "car", "position", "frequency")
    assert ds["y_rms"].attrs["units"] == "m" and ds["speed"].attrs["units"] == "m/s"
    d = r.to_dict()
    assert set(d["cars"][0]) >= {"car", "y_rms_m", "a_wd_rms_mps2", "wz"}
    assert d["cars"][4]["wz"] == np.max(r.wz[:, 4, :], axis=1).tolist()
    for kind in ("cars", "speeds", "psd"):
        cplot = r.plot(kind)
        assert isinstance(cplot, control.ControlPlot)
        assert cplot.axes[0, 0].get_legend() is not None


@pytest.mark.parametrize("make, match", [
    (lambda: BuffetingForce(log_width=0.0), r"log_width = 0.0 .*\[1e-06, 4\]"),
    (lambda: BuffetingForce(log_width=-1.0), r"log_width = -1.0"),
    (lambda: BuffetingForce(coherence="corcos", kappa=0.0), r"kappa = 0.0 .*\(0, inf\)"),
    (lambda: BuffetingForce(coherence="corcos", kappa=-2.0), r"kappa = -2.0"),
    (lambda: BuffetingForce(coherence="corcos"), r"needs kappa"),
    (lambda: BuffetingForce(kappa=1.0), r"kappa = 1.0 is for coherence = 'corcos'"),
    (lambda: BuffetingForce(coherence="partial"), r"coherence = 'partial' is not valid"),
    (lambda: BuffetingForce(table_f_hz=[1.0, 2.0], table_psd=[1.0, -3.0]), r"table_psd\[1\] = -3.0 .*\[0, inf\)"),
    (lambda: BuffetingForce(table_f_hz=[2.0, 1.0], table_psd=[1.0, 1.0]), r"table_f_hz must be strictly increasing"),
    (lambda: BuffetingForce(table_f_hz=[0.0, 1.0], table_psd=[1.0, 1.0]), r"table_f_hz\[0\] = 0.0 .*\(0, inf\)"),
    (lambda: BuffetingForce(table_f_hz=[1.0, 2.0], table_psd=[1.0]), r"table_psd has shape \(1,\)"),
    (lambda: BuffetingForce(table_f_hz=[1.0, 2.0]), r"give both"),
    (lambda: BuffetingForce(table_f_hz=[1.0, 2.0], table_psd=[0.0, 0.0]), r"zero everywhere"),
    (lambda: BuffetingForce(speed_ratio=0.0), r"speed_ratio = 0.0"),
    (lambda: BuffetingForce(C_E=-0.1), r"C_E = -0.1 .*\[0, inf\)"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(), positions={"seat": 13.0}),
     r"positions\['seat'\] = 13.0 m on car 1 is outside the car; allowed range \[-12.5, 12.5\] m"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(), [-5.0]), r"speeds\[0\] = -5.0 .* \(0, inf\) m/s"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(), grid_density=0.0), r"grid_density = 0.0"),
    (lambda: buffeting_response(TABLE2.replace(n_cars=65), BuffetingForce(coherence="corcos", kappa=1.0)),
     r"n_cars = 65 is out of range for coherence = 'corcos'; allowed range 1..64"),
    (lambda: BuffetingForce().psd(TABLE2.replace(U=0.0), 1.0), r"needs a moving train; U = 0.0"),
    (lambda: force_csd(TABLE2, BuffetingForce(), [0.0, 1.0]), r"f_hz\[0\] = 0.0 .* \(0, inf\) Hz"),
])
def test_bad_input_is_a_clear_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError, match="not a BuffetingForce"):
        buffeting_response(TABLE2, TravellingForce(wavelength=30.0))
    with pytest.raises(TypeError, match="not a real number"):
        BuffetingForce(strouhal="0.1")


# ---- command line ------------------------------------------------------------------------------------
def run_cli(capsys, *words):
    import json

    from trainss.cli import main

    status = main(["buffeting", *words])
    captured = capsys.readouterr()
    return status, (json.loads(captured.out) if "--json" in words and status == 0 else captured.out), captured.err


def test_cli_json_has_the_issue_shape(capsys):
    status, data, err = run_cli(capsys, "--preset", "sakuma2008-table2", "--speeds", "90:110:10", "--json")
    assert status == 0 and err == ""
    assert data["speeds_mps"] == [90.0, 100.0, 110.0] and len(data["f_E_hz"]) == 3
    assert [c["car"] for c in data["cars"]] == [1, 2, 3, 4, 5]
    car = data["cars"][4]
    assert len(car["y_rms_m"]) == 3 and len(car["wz"]) == 3
    assert set(car["a_wd_rms_mps2"]) == {"front", "centre", "rear"}
    assert all(len(v) == 3 for v in car["a_wd_rms_mps2"].values())
    expected = buffeting_response(TABLE2, BuffetingForce(), [90.0, 100.0, 110.0])
    np.testing.assert_allclose(car["a_wd_rms_mps2"]["centre"], expected.a_wd_rms_mps2[:, 4, 1], rtol=1e-12)
    assert data["warnings"] == []


def test_cli_defaults_to_the_presets_speed_and_takes_both_C_E_spellings(capsys):
    _, default, _ = run_cli(capsys, "--json")
    assert default["speeds_mps"] == [102.3]
    _, underscore, _ = run_cli(capsys, "--C_E", "0.03", "--json")
    _, dash, _ = run_cli(capsys, "--C-E", "0.03", "--json")
    assert underscore == dash
    assert underscore["cars"][0]["y_rms_m"][0] == pytest.approx(default["cars"][0]["y_rms_m"][0] / 2, rel=1e-12)


def test_cli_notes_the_clearance_on_stderr(capsys):
    status, data, err = run_cli(capsys, "--C_E", "300", "--json")
    assert status == 0
    assert data["warnings"] and err.count("\n") == 1 and "tunnel clearance" in err


def test_cli_options_and_bad_input(capsys):
    status, text, _ = run_cli(capsys, "--speeds", "100", "--coherence", "corcos", "--kappa", "2",
                              "--strouhal", "0.12", "--log-width", "0.3", "--speed-ratio", "0.7")
    assert status == 0 and "corcos field: St = 0.12, s = 0.3, V_E/U = 0.7" in text
    assert run_cli(capsys, "--kappa", "2")[0] == 2
    assert run_cli(capsys, "--coherence", "corcos")[0] == 2
    status, _, err = run_cli(capsys, "--log-width", "-1")
    assert status == 2 and "log_width = -1.0" in err


def test_benchmark_baselines_give_the_same_rms():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_buffeting.py"
    spec = importlib.util.spec_from_file_location("bench_buffeting", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    r = bench.measure(n_cars=3, n_speeds=3, budget_s=5.0, repeats=1)
    assert r["naive_difference"] < 1e-10 and r["harmonic_difference"] < 1e-10
    assert r["naive_speeds"] == r["harmonic_speeds"] == 3


# ---- design against comfort -------------------------------------------------------------------------
@pytest.mark.slow
def test_comfort_design_is_a_verified_optimum_of_the_numpy_response():
    from trainss import design_dampers

    params = TABLE2.replace(n_cars=3)
    speeds = [80.0, 100.0]
    design = design_dampers(params, BuffetingForce(), ["c_f", "c_b"], objective="comfort", speeds=speeds,
                            starts=1)
    assert design.objective == "comfort" and design.verified
    assert design.verification.casadi_vs_numpy < 1e-10
    assert design.reduction_ratio < 0.95
    total = design.optimum["c_f"] + design.optimum["c_b"]
    assert total == pytest.approx(2 * 7.66e4, rel=1e-6)           # the budget binds

    def worst(c_f):
        train = params.replace(c_f=c_f, c_b=total - c_f)
        return buffeting_response(train, BuffetingForce(), speeds).a_wd_rms_mps2.max()

    best = worst(design.optimum["c_f"])
    assert best == pytest.approx(design.peak_response_m, rel=1e-3)
    # along the budget line the numpy response is worse on either side of the CasADi optimum
    for step in (-0.05, 0.05):
        assert worst(design.optimum["c_f"] * (1 + step)) > best


@pytest.mark.slow
def test_comfort_design_of_a_chosen_car_and_ties():
    from trainss import design_dampers

    params = TABLE2.replace(n_cars=3)
    kwargs = dict(objective="comfort", speeds=[100.0], starts=1, verify=False)
    worst = design_dampers(params, BuffetingForce(), ["c_f", "c_b"], **kwargs)
    head = design_dampers(params, BuffetingForce(), ["c_f", "c_b"], car=1, **kwargs)
    car1 = [buffeting_response(d.params, BuffetingForce(), [100.0]).a_wd_rms_mps2[0, 0].max()
            for d in (worst, head)]
    assert car1[1] <= car1[0] * (1 + 1e-6)
    tied = design_dampers(params, BuffetingForce(), ["c_f", "c_b"], ties="car", budget=None,
                          bounds={"c_f": (0.0, 2e5), "c_b": (0.0, 2e5)}, **kwargs)
    assert tied.optimum["c_f"] == pytest.approx(tied.optimum["c_b"], rel=1e-9)
    mirrored = design_dampers(params, TravellingForce(wavelength=50.0), ["c_f", "c_b"], layout="individual",
                              ties="mirror", speeds=[34.0, 36.0], starts=1, verify=False)
    np.testing.assert_allclose(mirrored.optimum["c_f"], mirrored.optimum["c_b"][::-1], rtol=1e-9)


def test_damped_design_band_finds_the_damped_peak():
    from trainss import design_band

    force = TravellingForce(wavelength=50.0)
    undamped = design_band(TABLE2, n_speeds=3)
    damped = design_band(TABLE2, n_speeds=3, around="damped", force=force)
    assert undamped[0] == pytest.approx(31.81, abs=0.01) and undamped[-1] == pytest.approx(38.88, abs=0.01)
    # Table 2's own dampers move the largest response well below the band (about 26 m/s)
    assert damped[1] == pytest.approx(26.3, abs=0.1)
    scan = np.linspace(10.0, 60.0, 501)
    amplitude = np.abs(steady_state(TABLE2, force, scan).y_hat).max(axis=1)
    assert abs(scan[np.argmax(amplitude)] - damped[1]) < 0.2


@pytest.mark.slow
def test_design_cli_notes_the_band_prints_bounds_and_takes_ties(capsys):
    import json

    from trainss.cli import main

    status = main(["design-dampers", "--vars", "c_f,c_b", "--wavelength", "50", "--starts", "1", "--no-verify",
                   "--json"])
    data = json.loads(capsys.readouterr().out)
    assert status == 0 and "outside the design band 31.8-38.9 m/s" in data["notes"][0]
    assert data["damped_peak_speed_mps"] == pytest.approx(26.3, abs=0.1)
    assert data["bounds"]["c_f"] == [0.0, 153200.0]
    status = main(["design-dampers", "--vars", "c_f,c_b", "--wavelength", "50", "--starts", "1", "--no-verify",
                   "--budget", "none", "--bound", "c_f=0:2e5", "--bound", "c_b=1e4:2e5", "--ties", "car",
                   "--band-from", "damped"])
    text = capsys.readouterr().out
    assert status == 0 and "note:" not in text
    assert "(0, 200000)" in text and "(10000, 200000)" in text and "ties car" in text
    assert main(["design-dampers", "--car", "2"]) == 2
    assert main(["design-dampers", "--bound", "c_f=1:x"]) == 2
    assert main(["design-dampers", "--objective", "comfort", "--wavelength", "50"]) == 2
