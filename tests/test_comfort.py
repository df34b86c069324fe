"""Comfort weightings and indices: ISO 2631-1 / EN 12299 W_d, weighted RMS, EN 12299, Sperling."""

from __future__ import annotations

import itertools
import math

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.stats

import trainss.comfort.en12299 as en12299_module
from trainss import (
    LateralComfort,
    apply_weighting,
    en12299_comfort_class,
    en12299_lateral_comfort,
    en12299_lateral_comfort_from_psd,
    frequency_weighting,
    sperling_comfort_class,
    sperling_lateral_factor,
    sperling_wz,
    sperling_wz_sinusoid,
    wd_weighting,
    weighted_rms_from_psd,
    weighted_rms_from_signal,
    weighting_gain,
    weighting_response,
)
from trainss.comfort import EN12299_COMFORT_SCALE, SPERLING_COMFORT_SCALE

# ISO 2631-1:1997 Table 3, weighting factors x 1000 at the nominal one-third-octave frequencies.
TABLE3_HZ = [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5,
             3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0]
TABLE3_WD = [62.4, 97.3, 158, 243, 365, 530, 713, 853, 944, 992, 1011, 1008, 968, 890, 776,
             642, 512, 409, 323, 253, 212, 161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1]
TABLE3_WK = [31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477, 482, 484, 494, 531, 631,
             804, 967, 1039, 1054, 1036, 988, 902, 768, 636, 513, 405, 314, 246, 186, 132]
# The 10 Hz W_d entry (212) is 5 % above both the standard's own Annex A filter and the smooth
# trend of its neighbours (253 at 8 Hz, 161 at 12.5 Hz: their geometric mean is 202); it is taken
# as a misprint and checked separately below.
WD_MISPRINT_HZ = 10.0
# three significant figures: half a unit in the last digit is up to 0.5 % of the value
TABLE_RTOL = 5e-3


def iso_product(f_hz, f1, f2, f3, f4, q4, f5=math.inf, q5=1.0, f6=math.inf, q6=1.0):
    """H_h H_l H_t H_s of ISO 2631-1 Annex A written out as printed, evaluated at p = 2 pi i f."""
    p = 2j * np.pi * np.asarray(f_hz, dtype=float)
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * f for f in (f1, f2, f3, f4, f5, f6))
    hh = 1 / (1 + math.sqrt(2) * w1 / p + (w1 / p) ** 2)
    hl = 1 / (1 + math.sqrt(2) * p / w2 + (p / w2) ** 2)
    ht = (1 + p / w3) / (1 + p / (q4 * w4) + (p / w4) ** 2)
    hs = 1.0 if math.isinf(f5) else \
        (1 + p / (q5 * w5) + (p / w5) ** 2) / (1 + p / (q6 * w6) + (p / w6) ** 2) * (w5 / w6) ** 2
    return hh * hl * ht * hs


def test_wd_matches_iso_2631_1_table_3():
    f = np.array(TABLE3_HZ)
    table = np.array(TABLE3_WD) / 1000
    gain = weighting_gain(f)
    kept = f != WD_MISPRINT_HZ
    np.testing.assert_allclose(gain[kept], table[kept], rtol=TABLE_RTOL)
    at_10 = gain[~kept][0]
    assert abs(at_10 / 0.212 - 1) < 0.06
    assert abs(at_10 / math.sqrt(0.253 * 0.161) - 1) < 0.01


def test_wk_with_upward_step_matches_table_3():
    wk = frequency_weighting(0.4, 100.0, f3_hz=12.5, f4_hz=12.5, q4=0.63, f5_hz=2.37, q5=0.91,
                             f6_hz=3.35, q6=0.91)
    np.testing.assert_allclose(weighting_gain(TABLE3_HZ, wk), np.array(TABLE3_WK) / 1000,
                               rtol=TABLE_RTOL)


def test_wd_is_the_annex_a_product_and_a_transfer_function():
    wd = wd_weighting()
    assert isinstance(wd, control.TransferFunction)
    assert wd.ninputs == wd.noutputs == 1 and wd.isctime()
    assert len(wd.poles()) == 6
    f = np.logspace(-2, 3, 301)
    np.testing.assert_allclose(wd(2j * np.pi * f), iso_product(f, 0.4, 100.0, 2.0, 2.0, 0.63),
                               rtol=1e-12)
    # Butterworth band limits: 40 dB/decade below 0.4 Hz, the low-pass -3 dB at 100 Hz
    low = weighting_gain([1e-3, 1e-2])
    assert low[1] / low[0] == pytest.approx(100.0, rel=1e-3)
    hp_only = frequency_weighting(0.4)
    assert weighting_gain(0.4, hp_only) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert weighting_gain(100.0, frequency_weighting(0.0, 100.0)) == pytest.approx(1 / math.sqrt(2))


def test_weighted_rms_from_psd_equals_quadrature():
    f = np.linspace(0.0, 20.0, 40001)
    psd = 0.02 * np.exp(-((f - 2.5) / 0.8) ** 2)
    expected = math.sqrt(scipy.integrate.quad(
        lambda x: abs(iso_product(x, 0.4, 100.0, 2.0, 2.0, 0.63)) ** 2 * 0.02 * math.exp(-((x - 2.5) / 0.8) ** 2),
        1e-9, 20.0, points=[2.5], limit=200)[0])
    assert float(weighted_rms_from_psd(f, psd)) == pytest.approx(expected, rel=1e-6)
    # several channels at once
    both = weighted_rms_from_psd(f, np.stack([psd, 4 * psd]))
    np.testing.assert_allclose(both, [expected, 2 * expected], rtol=1e-6)


def test_weighted_rms_of_sinusoids_in_time_equals_the_gains():
    dt = 1e-3
    t = np.arange(0.0, 120.0, dt)
    freqs, amps = np.array([0.7, 2.0, 6.3]), np.array([0.3, 0.2, 0.1])
    signal = (amps[:, None] * np.sin(2 * np.pi * freqs[:, None] * t + [[0.1], [1.3], [2.2]])).sum(0)
    # the record after the 20 s settling spans whole periods of every component only approximately:
    # the cross terms average to O(1 / (f T)), below 1e-3 here
    expected = math.sqrt(np.sum((amps * np.abs(iso_product(freqs, 0.4, 100.0, 2.0, 2.0, 0.63))) ** 2) / 2)
    got = float(weighted_rms_from_signal(signal, t, settle_s=20.0))
    assert got == pytest.approx(expected, rel=2e-3)


def test_weighting_from_rest_settles_to_the_steady_amplitude():
    t = np.arange(0.0, 40.0, 1e-3)
    aw = apply_weighting(np.stack([np.sin(2 * np.pi * 1.0 * t), np.zeros_like(t)]), t)
    assert aw.shape == (2, t.size)
    assert np.all(aw[1] == 0)
    late = t > 20
    assert math.sqrt(2 * np.mean(aw[0, late] ** 2)) == pytest.approx(
        abs(iso_product(1.0, 0.4, 100.0, 2.0, 2.0, 0.63)), rel=1e-3)


def test_en12299_percentile_of_window_rms():
    # a unit weighting so that each window's RMS is known exactly: amplitude A_k in window k
    dt, window = 0.01, 5.0
    amplitudes = np.linspace(0.05, 1.0, 20)
    per = int(round(window / dt))
    t = np.arange(per * amplitudes.size) * dt
    envelope = np.repeat(amplitudes, per)
    signal = envelope * np.sin(2 * np.pi * 2.0 * t)   # 10 whole cycles per window
    unit = control.tf([1.0], [1.0])
    comfort = en12299_lateral_comfort(signal, t, weighting=unit)
    assert isinstance(comfort, LateralComfort)
    np.testing.assert_allclose(comfort.window_rms_mps2, amplitudes / math.sqrt(2), rtol=1e-9)
    assert float(comfort.a_p95_mps2) == pytest.approx(np.percentile(amplitudes / math.sqrt(2), 95))
    np.testing.assert_allclose(comfort.window_end_s, window * np.arange(1, 21))
    assert float(comfort.n_mv_lateral) == pytest.approx(6 * float(comfort.a_p95_mps2))


def test_en12299_of_a_steady_sinusoid_is_its_weighted_rms():
    t = np.arange(0.0, 300.0, 5e-3)
    comfort = en12299_lateral_comfort(0.4 * np.sin(2 * np.pi * 3.0 * t), t)
    assert comfort.window_rms_mps2.shape == (60,)
    steady = 0.4 * abs(iso_product(3.0, 0.4, 100.0, 2.0, 2.0, 0.63)) / math.sqrt(2)
    # after the first window (filter settling) every window is the steady RMS; bilinear warp 0.1 %
    np.testing.assert_allclose(comfort.window_rms_mps2[1:], steady, rtol=3e-3)
    assert float(comfort.a_p95_mps2) == pytest.approx(steady, rel=3e-3)


def test_sperling_correction_factor_branches_and_continuity():
    f = np.array([0.5, 2.0, 5.39999, 5.4, 10.0, 25.9999, 26.0, 40.0])
    F = sperling_lateral_factor(f)
    np.testing.assert_allclose(F, [0.2, 3.2, 0.8 * 5.39999**2, 650 / 5.4**2, 6.5, 650 / 25.9999**2, 1, 1])
    # the published branches nearly meet: within 5 % at 5.4 Hz and at 26 Hz
    assert abs(0.8 * 5.4**2 / (650 / 5.4**2) - 1) < 0.05
    assert abs(650 / 26**2 - 1) < 0.05


def test_sperling_classic_values_and_scaling():
    # Wz = 0.896 (b^3 F / f)^(1/10), b in cm/s^2: 0.5 m/s^2 at 1 Hz is b = 50, F = 0.8
    assert float(sperling_wz_sinusoid(0.5, 1.0)) == pytest.approx(0.896 * (50**3 * 0.8) ** 0.1)
    # Wz goes as b^0.3
    ratio = sperling_wz_sinusoid([0.2, 0.4], 3.0)
    assert ratio[1] / ratio[0] == pytest.approx(2**0.3)


@pytest.mark.parametrize("f0", [0.8, 3.0, 8.0, 30.0])
def test_sperling_spectral_form_of_a_narrow_band_is_the_classic_formula(f0):
    # a Gaussian band of relative width 1e-4 carrying the variance b^2 / 2 of a sinusoid
    b, width = 0.3, 1e-4 * f0
    f = np.linspace(f0 - 8 * width, f0 + 8 * width, 4001)
    psd = (b**2 / 2) * np.exp(-0.5 * ((f - f0) / width) ** 2) / (width * math.sqrt(2 * math.pi))
    assert float(sperling_wz(f, psd, "spectral")) == pytest.approx(float(sperling_wz_sinusoid(b, f0)), rel=1e-4)


def test_sperling_spectral_form_adds_powers():
    f = np.linspace(0.0, 40.0, 8001)
    a = np.exp(-((f - 1.0) / 0.2) ** 2)
    c = 0.3 * np.exp(-((f - 7.0) / 0.5) ** 2)
    wa, wc, both = (float(sperling_wz(f, g, method="spectral")) for g in (a, c, a + c))
    assert both ** (1 / 0.15) == pytest.approx(wa ** (1 / 0.15) + wc ** (1 / 0.15), rel=1e-9)


def narrow_band(f, f0, amplitude, width=1e-3):
    """A Gaussian band of the given width (Hz) holding a sinusoid's variance amplitude^2 / 2."""
    return (amplitude**2 / 2) * np.exp(-0.5 * ((f - f0) / width) ** 2) / (width * math.sqrt(2 * math.pi))


def sperling_closed_form(amplitude_mps2, f_hz):
    """Sperling's single-frequency Wz written out: 0.896 (b^3 F / f)^0.1, b in cm/s^2, lateral F."""
    factor = 0.8 * f_hz**2 if f_hz < 5.4 else (650 / f_hz**2 if f_hz < 26 else 1.0)
    return 0.896 * ((100 * amplitude_mps2) ** 3 * factor / f_hz) ** 0.1


# one frequency in each branch of F, on a line (1.0, 4.0 Hz) and between lines of 0.2 Hz (0.73, 7.77, 31.37 Hz)
@pytest.mark.parametrize("f0", [0.73, 1.0, 4.0, 7.77, 31.37])
def test_classic_sperling_of_a_sinusoid_is_the_closed_form(f0):
    f = np.linspace(f0 - 0.01, f0 + 0.01, 2001)
    wz = float(sperling_wz(f, narrow_band(f, f0, 0.3, width=1e-4)))
    assert wz == pytest.approx(sperling_closed_form(0.3, f0), rel=1e-9)
    assert float(sperling_wz(f, narrow_band(f, f0, 0.3, width=1e-4), "classic")) == wz


def test_classic_sperling_of_two_sinusoids_is_the_per_line_tenth_power_sum():
    # 0.2 m/s^2 at 1 Hz and at 4 Hz
    f = np.linspace(0.5, 5.0, 45001)
    psd = narrow_band(f, 1.0, 0.2) + narrow_band(f, 4.0, 0.2)
    per_line = (sperling_closed_form(0.2, 1.0) ** 10 + sperling_closed_form(0.2, 4.0) ** 10) ** 0.1
    assert per_line == pytest.approx(2.528, abs=5e-4)
    assert float(sperling_wz(f, psd)) == pytest.approx(per_line, rel=1e-9)
    # the spectral form adds the sinusoids' powers of B-weighted acceleration instead: C (sum b^2/2 B^2)^0.15
    spectral = 0.896 * 2**0.15 * 100**0.3 * (0.02 * (0.8 ** (2 / 3) + (0.8 * 16 / 4) ** (2 / 3))) ** 0.15
    assert spectral == pytest.approx(2.600, abs=5e-4)
    assert float(sperling_wz(f, psd, "spectral")) == pytest.approx(spectral, rel=1e-6)


def test_classic_sperling_adds_tenth_powers_of_separate_lines():
    f = np.linspace(0.0, 40.0, 40001)
    a = np.exp(-((f - 1.0) / 0.2) ** 2)
    c = 0.3 * np.exp(-((f - 12.0) / 0.5) ** 2)
    wa, wc, both = (float(sperling_wz(f, g)) for g in (a, c, a + c))
    assert both**10 == pytest.approx(wa**10 + wc**10, rel=1e-9)


def test_classic_sperling_of_a_flat_spectrum_grows_as_the_resolution_to_the_0_05():
    # each line carries 2 G df of squared amplitude, so sum a_i^3 F_i / f_i ~ df^1.5 / df = df^0.5 and
    # Wz ~ df^0.05: the classic method's known dependence on the analysis length
    f = np.linspace(0.0, 20.0, 20001)
    flat = np.full(f.size, 0.01)
    coarse, fine = (float(sperling_wz(f, flat, resolution_hz=df)) for df in (0.2, 0.05))
    assert coarse / fine == pytest.approx(4**0.05, rel=2e-3)
    assert float(sperling_wz(f, flat)) == coarse          # 0.2 Hz is the default


def test_fft_weighting_has_the_continuous_gain_to_0_1_percent_up_to_20_hz():
    dt = 0.01                                      # 100 samples/s
    t = np.arange(0.0, 120.0, dt)
    frequencies = np.geomspace(0.4, 20.0, 17) * 1.003          # off the FFT grid of the padded record
    signals = np.sin(2 * np.pi * frequencies[:, None] * t)
    late = (t > 40) & (t < 80)
    basis = np.stack([np.sin(2 * np.pi * frequencies[:, None] * t[late]),
                      np.cos(2 * np.pi * frequencies[:, None] * t[late])], axis=-1)
    for method, bound in (("fft", 1e-6), ("bilinear", None)):   # the issue asks 1e-3; measured 1.1e-9
        out = apply_weighting(signals, t, method=method)[:, late]
        coefficients = [np.linalg.lstsq(b, y, rcond=None)[0] for b, y in zip(basis, out)]
        gain = np.hypot(*np.array(coefficients).T)
        expected = np.abs(iso_product(frequencies, 0.4, 100.0, 2.0, 2.0, 0.63))
        error = gain / expected - 1
        if bound:
            assert np.abs(error).max() < bound
        else:
            # the bilinear map puts the analogue response at tan(pi f dt) / (pi dt): -2.2 % near 8 Hz
            warped = np.tan(np.pi * frequencies * dt) / (np.pi * dt)
            bilinear = np.abs(iso_product(warped, 0.4, 100.0, 2.0, 2.0, 0.63))
            np.testing.assert_allclose(gain, bilinear, rtol=1e-3)
            i8 = np.argmin(np.abs(frequencies - 8.0))
            assert -0.03 < error[i8] < -0.015


def test_fft_weighting_is_the_linear_filter_from_rest():
    dt = 0.005
    t = np.arange(0.0, 40.0, dt)
    burst = np.where(t > 30, np.sin(2 * np.pi * 1.3 * t) * np.sin(np.pi * (t - 30) / 10) ** 2, 0.0)
    out = apply_weighting(burst, t)
    # causal: nothing before the burst (a circular convolution would wrap its tail to the start)
    assert np.abs(out[t < 29]).max() < 1e-6 * np.abs(out).max()
    # the same as the bilinear filter at a rate where its frequency warp is negligible (1 kHz: 3e-5 at 1.3 Hz)
    fine = np.arange(0.0, 40.0, 0.001)
    reference = apply_weighting(np.interp(fine, t, burst), fine, method="bilinear")
    np.testing.assert_allclose(out, np.interp(t, fine, reference), atol=2e-3 * np.abs(out).max())


def test_fft_weighting_of_a_periodic_record_is_the_steady_state():
    t = np.arange(0.0, 10.0, 0.01)            # 30 whole periods of 3 Hz
    out = apply_weighting(np.cos(2 * np.pi * 3.0 * t), t, periodic=True)
    w = iso_product(3.0, 0.4, 100.0, 2.0, 2.0, 0.63)
    np.testing.assert_allclose(out, np.abs(w) * np.cos(2 * np.pi * 3.0 * t + np.angle(w)), atol=1e-12)
    np.testing.assert_allclose(weighting_response([3.0]), [w], rtol=1e-12)


def gaussian_record(psd, record_s, dt, seed):
    """One period of a stationary Gaussian process with one-sided PSD psd(f) (spectral representation)."""
    n = int(round(record_s / dt))
    f = np.fft.rfftfreq(n, dt)
    g = np.zeros(f.size)
    g[1:] = psd(f[1:])
    rng = np.random.default_rng(seed)
    coefficients = np.sqrt(g / record_s) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    return np.arange(n) * dt, np.fft.irfft(coefficients * n / 2, n=n)


def oscillator_acceleration(f):
    """A lightly damped mode at 1.2 Hz driven by a band around 3 Hz: a floor acceleration PSD."""
    ratio = f / 1.2
    return 0.01 * ratio**4 * np.exp(-((f - 3.0) / 3.0) ** 2) / np.abs(1 - ratio**2 + 0.1j * ratio) ** 2


@pytest.mark.slow
def test_spectral_a_yp95_equals_the_simulated_percentile_within_its_statistical_error():
    f = np.geomspace(0.2, 20.0, 20001)
    spectral = en12299_lateral_comfort_from_psd(f, oscillator_acceleration(f))
    assert float(spectral.rms_mps2) == pytest.approx(float(weighted_rms_from_psd(f, oscillator_acceleration(f))),
                                                     rel=1e-4)
    t, record = gaussian_record(oscillator_acceleration, 20000.0, 0.01, seed=23)
    weighted = apply_weighting(record, t, periodic=True)
    window_ms = np.sort((weighted.reshape(-1, 500) ** 2).mean(axis=1))         # 4000 windows of 5 s
    # distribution-free: the number of windows below the true 95th percentile is binomial(4000, 0.95)
    below = int(np.sum(window_ms < float(spectral.a_p95_mps2) ** 2))
    assert abs(below - 0.95 * window_ms.size) < 4 * math.sqrt(window_ms.size * 0.95 * 0.05)
    simulated = math.sqrt(np.quantile(window_ms, 0.95))
    assert simulated == pytest.approx(float(spectral.a_p95_mps2), rel=0.03)


@pytest.mark.slow
def test_spectral_a_yp95_limits_narrow_and_broad_band():
    unit = control.tf([1.0], [1.0])
    # a band much narrower than 1 / 5 s: each window sees one sinusoid of Rayleigh amplitude, the mean square
    # is sigma^2 Exp(1) and its 95th percentile sigma^2 ln 20
    f = np.linspace(0.999, 1.001, 201)
    narrow = en12299_lateral_comfort_from_psd(f, np.full(f.size, 500.0), weighting=unit)
    assert float(narrow.a_p95_mps2 / narrow.rms_mps2) == pytest.approx(math.sqrt(math.log(20)), rel=1e-4)
    # a band of B = 20 Hz over T = 5 s: about 2 B T = 200 equal eigenvalues, the chi-square with 200 degrees
    f = np.linspace(1.0, 21.0, 4001)
    broad = en12299_lateral_comfort_from_psd(f, np.full(f.size, 0.05), weighting=unit)
    chi_square = math.sqrt(scipy.stats.chi2.ppf(0.95, 200) / 200)
    assert float(broad.a_p95_mps2 / broad.rms_mps2) == pytest.approx(chi_square, rel=1e-3)
    # more windows in a second: a longer window averages more, so the percentile falls toward the RMS
    longer = en12299_lateral_comfort_from_psd(f, np.full(f.size, 0.05), weighting=unit, window_s=20.0)
    assert 1 < float(longer.a_p95_mps2 / longer.rms_mps2) < float(broad.a_p95_mps2 / broad.rms_mps2)


def test_spectral_a_yp95_is_converged_in_its_sample_step(monkeypatch):
    f = np.geomspace(0.2, 20.0, 4001)
    psd = np.stack([oscillator_acceleration(f), 3 * oscillator_acceleration(f)])
    base = en12299_lateral_comfort_from_psd(f, psd)
    np.testing.assert_allclose(base.a_p95_mps2[1], math.sqrt(3) * base.a_p95_mps2[0], rtol=1e-10)
    monkeypatch.setattr(en12299_module, "_OVERSAMPLING", 4.0)
    finer = en12299_lateral_comfort_from_psd(f, psd)
    assert finer.sample_step_s < base.sample_step_s
    np.testing.assert_allclose(finer.a_p95_mps2, base.a_p95_mps2, rtol=1e-5)


@pytest.mark.parametrize("k", [1, 2, 7, 30, 31, 120, 2000])
def test_quadratic_form_quantile_of_equal_terms_is_chi_square(k):
    # both branches: the Talbot inversion up to sum (lambda / max)^2 = 30, the saddlepoint above
    for p in (0.001, 0.5, 0.95, 0.999):               # the ends of the allowed percentiles too
        q = en12299_module._quadratic_form_quantile(np.full((1, k), 0.7), p)[0]
        assert q == pytest.approx(0.7 * scipy.stats.chi2.ppf(p, k), rel=3e-6 if k > 30 else 2e-9)


def test_comfort_classes_follow_the_scales():
    assert [en12299_comfort_class(v) for v in (0.0, 0.99, 1.0, 1.99, 2.0, 3.99, 4.0, 4.99, 5.0, 30.0)] == [
        "very comfortable", "very comfortable", "comfortable", "comfortable", "medium", "medium",
        "uncomfortable", "uncomfortable", "very uncomfortable", "very uncomfortable"]
    assert sperling_comfort_class([0.5, 1.0, 2.26, 2.5, 3.1, 3.25, 3.6, 4.7]).tolist() == [
        "below just noticeable", "just noticeable", "clearly noticeable", "more pronounced but not unpleasant",
        "strong, irregular, but still tolerable", "very irregular", "extremely irregular, unpleasant",
        "extremely unpleasant, prolonged exposure harmful"]
    assert en12299_comfort_class(math.nan) is None
    assert en12299_comfort_class([1.5, math.nan]).tolist() == ["comfortable", None]
    for scale in (EN12299_COMFORT_SCALE, SPERLING_COMFORT_SCALE):       # bands that tile [0, inf)
        assert scale[0][0] == 0 and scale[-1][1] == math.inf
        assert all(a[1] == b[0] for a, b in itertools.pairwise(scale))


@pytest.mark.parametrize("call, match", [
    (lambda: weighted_rms_from_psd([1.0, 2.0], [0.1, -0.2]), r"psd\[1\] = -0.2 .*\[0, inf\)"),
    (lambda: weighted_rms_from_psd([2.0, 1.0], [0.1, 0.2]), r"f_hz must be strictly increasing"),
    (lambda: weighted_rms_from_psd([-1.0, 1.0], [0.1, 0.2]), r"f_hz\[0\] = -1.0 .*\[0, inf\)"),
    (lambda: weighted_rms_from_psd([1.0, 2.0], [0.1, 0.2, 0.3]), r"psd has shape \(3,\)"),
    (lambda: frequency_weighting(0.4, 100.0, q4=0.0, f3_hz=2, f4_hz=2), r"q4 = 0.0 .*\(0, inf\)"),
    (lambda: frequency_weighting(10.0, 5.0), r"f2_hz = 5.0 .*\(10, inf\)"),
    (lambda: frequency_weighting(0.4, 100.0, f3_hz=2.0), r"f3_hz = 2.0 needs a finite f4_hz"),
    (lambda: frequency_weighting(0.4, 100.0, f5_hz=2.0), r"give both"),
    (lambda: en12299_lateral_comfort(np.zeros(100), np.arange(100) * 0.01), r"window_s = 5.0 .*\(0, 1\] s"),
    (lambda: en12299_lateral_comfort(np.zeros(10), np.arange(10) * 1.0, percentile=101),
     r"percentile = 101.0 .*\[0, 100\]"),
    (lambda: apply_weighting(np.zeros(5), [0.0, 0.1, 0.3, 0.4, 0.5]), r"equally spaced"),
    (lambda: apply_weighting(np.zeros(4), [0.0, 0.1, 0.2]), r"signal has shape \(4,\)"),
    (lambda: sperling_wz_sinusoid(0.1, 0.0), r"f_hz = .* \(0, inf\) Hz"),
    (lambda: sperling_lateral_factor(-1.0), r"\[0, inf\) Hz"),
    (lambda: weighted_rms_from_signal(np.zeros(4), [0, 1, 2, 3], settle_s=5.0), r"settle_s = 5.0"),
    (lambda: sperling_wz([1.0, 2.0], [0.1, 0.2], method="per-line"), r"method = 'per-line' is not valid"),
    (lambda: sperling_wz([1.0, 2.0], [0.1, 0.2], resolution_hz=0.0), r"resolution_hz = 0.0 .*\(0, inf\) Hz"),
    (lambda: sperling_wz([1.0, 2.0], [0.1, 0.2], "spectral", resolution_hz=0.1), r"resolution_hz .* 'classic'"),
    (lambda: apply_weighting(np.zeros(4), [0.0, 0.1, 0.2, 0.3], method="tustin"), r"method = 'tustin'"),
    (lambda: apply_weighting(np.zeros(4), [0.0, 0.1, 0.2, 0.3], method="bilinear", periodic=True),
     r"periodic = True is for method = 'fft'"),
    (lambda: apply_weighting(np.zeros(4), [0.0, 0.1, 0.2, 0.3], control.tf([1.0], [1.0, -1.0])),
     r"pole at s = 1.* needs a stable weighting"),
    (lambda: en12299_lateral_comfort_from_psd([1.0, 2.0], [0.1, 0.2], percentile=100.0),
     r"percentile = 100.0 .*\[0.1, 99.9\]"),
    (lambda: en12299_lateral_comfort_from_psd([1.0, 2.0], [0.1, 0.2], window_s=-5.0), r"window_s = -5.0"),
    (lambda: en12299_lateral_comfort_from_psd([1.0, 500.0], [0.1, 0.2], window_s=60.0,
                                              weighting=control.tf([1.0], [1.0])),
     r"window_s = 60.0 s: sampling it 4096 times reaches"),
    (lambda: en12299_comfort_class(-1.0), r"n_mv = -1.0 is out of range"),
    (lambda: sperling_comfort_class(math.inf), r"wz = inf is out of range"),
])
def test_bad_input_is_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_weighting_must_be_a_siso_lti():
    with pytest.raises(TypeError, match=r"not a control.LTI"):
        weighting_gain(1.0, weighting=[1.0, 2.0])
    with pytest.raises(ValueError, match="SISO"):
        weighting_gain(1.0, weighting=control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]]))
    with pytest.raises(TypeError, match="not a real number"):
        frequency_weighting("0.4")
    with pytest.raises(TypeError, match="not an array of real numbers"):
        en12299_comfort_class("medium")
    with pytest.raises(TypeError, match="periodic"):
        apply_weighting(np.zeros(4), [0.0, 0.1, 0.2, 0.3], periodic="yes")
