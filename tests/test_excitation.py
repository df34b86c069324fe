"""Excitation along the train: intensity profiles, per-car spectra, the tail car's wake load,
EN 12299's a_YP95 from the spectra against simulated records (frozen and Corcos), each mode's share of
the weighted variance, and the validity warning at high Mach number."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.stats

from trainss import (
    BuffetingForce,
    buffeting_forces,
    buffeting_response,
    force_csd,
    preset,
    simulate_buffeting,
    transmission,
    weighting_gain,
)
from trainss._integrals import integrate
from trainss.buffeting.modal import mode_shares
from trainss.model import assemble

TABLE2 = preset("sakuma2008-table2")
RESULT_FIELDS = ("y_rms_m", "alpha_rms_rad", "stroke_rms_m", "end_rms_m", "floor_rms_m", "accel_rms_mps2",
                 "a_wd_rms_mps2", "wz", "a_yp95_mps2", "psd_y", "psd_accel")


@pytest.mark.parametrize("coherence", ["frozen", "corcos"])
def test_an_intensity_profile_of_ones_reproduces_the_uniform_field_exactly(coherence):
    extra = {"coherence": "corcos", "kappa": 0.8} if coherence == "corcos" else {}
    speeds = [80.0, 102.3]
    uniform = buffeting_response(TABLE2, BuffetingForce(**extra), speeds, keep_psd=True)
    ones = buffeting_response(TABLE2, BuffetingForce(intensity=(1.0,) * 5, **extra), speeds, keep_psd=True)
    for name in RESULT_FIELDS:
        assert np.array_equal(getattr(ones, name), getattr(uniform, name), equal_nan=True), name
    t = np.arange(0.0, 20.0, 0.01)
    assert np.array_equal(buffeting_forces(TABLE2, BuffetingForce(intensity=(1.0,) * 5, **extra), t, seed=4),
                          buffeting_forces(TABLE2, BuffetingForce(**extra), t, seed=4))


@pytest.mark.parametrize("extra", [{}, {"coherence": "corcos", "kappa": 0.8}])
def test_intensity_scales_the_cross_spectra_car_by_car(extra):
    profile = np.array([1.0, 0.9, 1.1, 1.3, 2.0])
    f = np.array([0.7, 2.9, 6.0])
    base = force_csd(TABLE2, BuffetingForce(**extra), f)
    scaled = force_csd(TABLE2, BuffetingForce(intensity=tuple(profile), **extra), f)
    factors = np.repeat(profile, 2)
    np.testing.assert_allclose(scaled, base * np.outer(factors, factors), rtol=1e-13, atol=0)
    # twice the field everywhere is four times every variance
    double = buffeting_response(TABLE2, BuffetingForce(intensity=(2.0,) * 5, **extra), [102.3])
    single = buffeting_response(TABLE2, BuffetingForce(**extra), [102.3])
    np.testing.assert_allclose(double.a_wd_rms_mps2, 2 * single.a_wd_rms_mps2, rtol=1e-12)


def test_a_per_car_table_of_equal_rows_is_the_one_row_table():
    f, s = [0.5, 1.0, 3.0, 6.0, 12.0], [1e3, 2e4, 8e4, 1e4, 1e2]
    one = buffeting_response(TABLE2, BuffetingForce(table_f_hz=f, table_psd=s), [90.0])
    rows = buffeting_response(TABLE2, BuffetingForce(table_f_hz=f, table_psd=[s] * 5), [90.0])
    np.testing.assert_allclose(rows.a_wd_rms_mps2, one.a_wd_rms_mps2, rtol=1e-12)
    # a row per car is that car's own spectrum: doubling car 5's row is intensity sqrt(2) there
    louder = buffeting_response(TABLE2, BuffetingForce(table_f_hz=f, table_psd=[s] * 4 + [list(2 * np.array(s))]),
                                [90.0])
    profile = buffeting_response(TABLE2, BuffetingForce(table_f_hz=f, table_psd=[s] * 5,
                                                        intensity=(1, 1, 1, 1, math.sqrt(2))), [90.0])
    # the cross-spectra are sqrt(S_i S_j) times the unit field's either way (the reference S is the rows' mean)
    np.testing.assert_allclose(louder.a_wd_rms_mps2 ** 2, profile.a_wd_rms_mps2 ** 2, rtol=1e-9)


def test_the_wake_load_has_its_strouhal_frequency_and_rms():
    wake = BuffetingForce(wake_C_W=0.05)
    assert wake.wake_frequency(TABLE2) == pytest.approx(0.2 * 102.3 / (2 * TABLE2.radius), rel=1e-12)
    f = np.geomspace(*wake.band_hz(TABLE2), 20001)
    rms = 0.05 * 0.5 * TABLE2.rho_f * 102.3**2 * math.pi * TABLE2.radius**2
    assert math.sqrt(scipy.integrate.simpson(wake.wake_psd(TABLE2, f), x=f)) == pytest.approx(rms, rel=1e-9)
    assert wake.wake_arm(TABLE2) == 12.5                           # the tail car's rear end
    # its generalized forces: Fy_N = F_W, Mz_N = zeta_W F_W, nothing on the other cars
    csd = force_csd(TABLE2, BuffetingForce(C_E=0.0, wake_C_W=0.05), [wake.wake_frequency(TABLE2)])[0]
    s = wake.wake_psd(TABLE2, wake.wake_frequency(TABLE2))
    expected = np.zeros((10, 10))
    expected[8:, 8:] = s * np.array([[1.0, 12.5], [12.5, 12.5**2]])
    np.testing.assert_allclose(csd, expected, rtol=1e-12, atol=0)


def test_a_wake_load_alone_decays_along_the_train_as_its_transmission():
    train = TABLE2.replace(n_cars=8)
    wake = BuffetingForce(C_E=0.0, wake_C_W=0.05, wake_arm_m=0.0)     # a lateral force at the tail car's centre
    r = buffeting_response(train, wake, [111.1], keep_psd=True)
    f = r.psd_f_hz[0][np.isfinite(r.psd_f_hz[0])]
    t = transmission(train.replace(U=111.1), 2 * np.pi * f, car=8)
    expected = wake.wake_psd(train.replace(U=111.1), f)[:, None] * np.abs(t.response[:, 0::2]) ** 2
    np.testing.assert_allclose(r.psd_y[0, :, :f.size].T, expected, rtol=1e-9, atol=1e-12 * expected.max())
    # so the tail car moves most and the response falls car by car toward the head
    assert np.all(np.diff(r.y_rms_m[0]) > 0) and np.all(np.diff(r.a_wd_rms_mps2[0].max(axis=1)) > 0)


def test_the_wake_load_and_the_field_are_independent():
    both = buffeting_response(TABLE2, BuffetingForce(wake_C_W=0.1), [102.3])
    field = buffeting_response(TABLE2, BuffetingForce(), [102.3])
    wake = buffeting_response(TABLE2, BuffetingForce(C_E=0.0, wake_C_W=0.1), [102.3])
    for name in ("y_rms_m", "a_wd_rms_mps2", "stroke_rms_m"):
        np.testing.assert_allclose(getattr(both, name) ** 2, getattr(field, name) ** 2 + getattr(wake, name) ** 2,
                                   rtol=2e-4)       # the grids differ (the wake's band widens it)
    corcos = buffeting_response(TABLE2, BuffetingForce(C_E=0.0, wake_C_W=0.1, coherence="corcos", kappa=1.0),
                                [102.3])
    np.testing.assert_allclose(corcos.a_wd_rms_mps2, wake.a_wd_rms_mps2, rtol=1e-10)    # no field, same wake


def spectral_std(f, psd, record_s):
    """Relative standard deviation of a one-period sample mean square: sqrt(int G^2 df / T) / int G df."""
    return np.sqrt(scipy.integrate.simpson(psd**2, x=f, axis=-1) / record_s) / scipy.integrate.simpson(psd, x=f,
                                                                                                         axis=-1)


@pytest.mark.slow
@pytest.mark.parametrize("extra", [{}, {"coherence": "corcos", "kappa": 1.0, "wake_C_W": 0.2}],
                         ids=["frozen", "corcos-and-wake"])
def test_spectral_a_yp95_equals_the_simulated_within_its_statistical_error(extra):
    force = BuffetingForce(**extra)
    record = 1200.0                                  # 240 windows of 5 s
    spectral = buffeting_response(TABLE2, force, keep_psd=True)
    sim = simulate_buffeting(TABLE2, force, np.arange(0.0, record, 0.01), seed=23)
    assert sim.transient_bound < 1e-3
    f = spectral.psd_f_hz[0][np.isfinite(spectral.psd_f_hz[0])]
    weighted = spectral.psd_accel[0][..., :f.size] * weighting_gain(f) ** 2
    # the realisation has the spectral weighted variance (the Corcos one too)
    z = (sim.a_wd_rms() ** 2 / spectral.a_wd_rms_mps2[0] ** 2 - 1) / spectral_std(f, weighted, record)
    assert np.abs(z).max() < 4
    # distribution-free: below the true 95th percentile lie binomial(240, 0.95) of the windows
    windows = sim.en12299().window_rms_mps2
    below = (windows < spectral.a_yp95_mps2[0][..., None]).sum(axis=-1)
    n = windows.shape[-1]
    assert np.abs(below - 0.95 * n).max() < 4 * math.sqrt(n * 0.95 * 0.05)
    # and the windows' own 95th percentile agrees within a few per cent
    np.testing.assert_allclose(np.percentile(windows, 95, axis=-1), spectral.a_yp95_mps2[0], rtol=0.08)


def test_mode_shares_sum_to_one_and_the_modal_route_gives_the_spectra():
    for force in (BuffetingForce(), BuffetingForce(coherence="corcos", kappa=0.8, wake_C_W=0.1)):
        r = buffeting_response(TABLE2, force, [102.3], keep_psd=True)
        f = r.psd_f_hz[0][np.isfinite(r.psd_f_hz[0])]
        p = TABLE2.replace(U=102.3)
        shares = mode_shares(p, assemble(p), force, f, r.position_zeta_m)
        np.testing.assert_allclose(np.nansum(r.mode_share[0], axis=0), 1.0, rtol=1e-12)
        weighted = r.psd_accel[0][..., :f.size] * weighting_gain(f) ** 2
        np.testing.assert_allclose(shares.variance, integrate(weighted, f), rtol=1e-8)
        # 2N = 10 oscillating modes, each with its damping ratio from the eigenvalues
        assert r.mode_f_hz.shape == (1, 10) and np.all((r.mode_damping_ratio > 0) & (r.mode_damping_ratio < 1))


def test_a_narrow_band_on_one_mode_puts_the_variance_in_that_mode():
    # one car in vacuum with equal supports: y and alpha decouple; a narrow band at the sway mode's frequency
    train = preset("sakuma2008-table1-vacuum", n_cars=1, U=50.0).replace(c_f=2e3, c_b=2e3)
    eigs = np.linalg.eigvals(np.asarray(__import__("trainss").model.first_order(assemble(train))[0]))
    sway = np.sort(np.abs(eigs.imag))[::2] / (2 * np.pi)
    force = BuffetingForce(table_f_hz=[sway[0] * 0.999, sway[0] * 1.001], table_psd=[1.0, 1.0], speed_ratio=1e5)
    r = buffeting_response(train, force, keep_psd=True)
    lowest = int(np.nanargmin(np.abs(r.mode_f_hz[0] - sway[0])))
    assert r.mode_share[0, lowest, 0, 1] == pytest.approx(1.0, abs=1e-6)       # the centre: y alone


def test_speeds_above_the_models_mach_range_are_flagged():
    r = buffeting_response(TABLE2, BuffetingForce(), [102.3, 320.0])
    assert len(r.warnings) == 1 and r.warnings[0].startswith("U = 320 m/s is Mach 0.94")
    assert r.to_dict()["warnings"] == list(r.warnings)
    assert buffeting_response(TABLE2, BuffetingForce(), [300.0]).warnings == ()


@pytest.mark.parametrize("make, match", [
    (lambda: buffeting_response(TABLE2, BuffetingForce(intensity=(1.0, 1.0))), (r"intensity has 2 factor\(s\); "
                                                                               r"the train has n_cars = 5")),
    (lambda: BuffetingForce(intensity=(1.0, -1.0)), r"intensity\[1\] = -1.0"),
    (lambda: BuffetingForce(intensity=((1.0,),)), r"one factor per car"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(table_f_hz=[1.0, 2.0], table_psd=[[1.0, 1.0]] * 3)),
     r"table_psd has 3 rows .* n_cars = 5"),
    (lambda: BuffetingForce(table_f_hz=[1.0, 2.0], table_psd=[[1.0, 1.0, 1.0]]), r"table_psd has shape \(1, 3\)"),
    (lambda: BuffetingForce(wake_C_W=-0.1), r"wake_C_W = -0.1"),
    (lambda: BuffetingForce(wake_C_W=0.1, wake_strouhal=0.0), r"wake_strouhal = 0.0"),
    (lambda: BuffetingForce(wake_C_W=0.1, wake_height_m=-3.0), r"wake_height_m = -3.0"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(wake_C_W=0.1, wake_arm_m=13.0)),
     r"wake_arm_m = 13.0 m is outside the tail car"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(wake_C_W=1e300)), r"wake load's RMS force"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(), wz_method="per-line"), r"wz_method = 'per-line'"),
    (lambda: buffeting_response(TABLE2, BuffetingForce(), wz_method="spectral", wz_resolution_hz=0.1),
     r"wz_resolution_hz = 0.1 is for wz_method = 'classic'"),
])
def test_bad_excitation_input_is_a_clear_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.slow
def test_measured_car_forces_convert_back_to_the_field():
    f = np.linspace(0.4, 8.0, 400)
    shape = 5e4 * np.exp(-((f - 3.0) / 1.5) ** 2)
    for extra in ({}, {"coherence": "corcos", "kappa": 1.5}):
        truth = BuffetingForce(table_f_hz=f, table_psd=shape, intensity=(1, 1, 1, 1.2, 1.6), **extra)
        csd = force_csd(TABLE2, truth, f)
        sides = np.stack([csd[:, 2 * j, 2 * j].real for j in range(5)])
        coherence = None
        if extra:
            coherence = np.stack([np.abs(csd[:, 2 * j, 2 * j + 2]) ** 2 / (sides[j] * sides[j + 1]) for j in range(4)])
        back = BuffetingForce.from_car_forces(TABLE2, f, sides, neighbour_coherence=coherence)
        assert back.table_speed_mps == TABLE2.U and back.is_per_car
        exact = buffeting_response(TABLE2, truth, [102.3])
        converted = buffeting_response(TABLE2, back, [102.3])
        if extra:
            assert back.coherence == "corcos" and back.kappa == pytest.approx(1.5, rel=1e-5)
            np.testing.assert_allclose(converted.a_wd_rms_mps2, exact.a_wd_rms_mps2, rtol=1e-7)
        else:
            # frozen: a 25 m car's side force vanishes at f = n V_E / 25 m (3.27, 6.55 Hz), where S is interpolated
            np.testing.assert_allclose(converted.a_wd_rms_mps2, exact.a_wd_rms_mps2, rtol=1e-3)


def test_plots_default_to_the_worst_floor_point_and_name_what_they_draw():
    import matplotlib

    matplotlib.use("Agg")
    r = buffeting_response(TABLE2, BuffetingForce(), [60.0, 80.0, 100.0], keep_psd=True)
    cars = r.plot("cars")
    ax = cars.axes[0, 0]
    np.testing.assert_allclose(ax.lines[2].get_ydata(), r.a_wd_rms_mps2[2].max(axis=1), rtol=1e-12)
    assert "worst floor point" in ax.get_ylabel()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["U = 60 m/s", "U = 80 m/s", "U = 100 m/s"]
    speeds = r.plot("speeds", quantity="n_mv", units="kmh")
    ax = speeds.axes[0, 0]
    assert ax.get_xlabel() == "train speed U [km/h]"
    np.testing.assert_allclose(ax.lines[0].get_xdata(), 3.6 * r.speeds_mps)
    bands = [t.get_text() for t in ax.texts]
    assert "comfortable" in bands and len(ax.patches) >= 1            # EN 12299's classes behind the lines
    psd = r.plot("psd").axes[0, 0]
    labels = [t.get_text() for t in psd.get_legend().get_texts()]
    assert "modes (damped frequencies)" in labels and any(label.startswith("f_E") for label in labels)
    marked = [line.get_xdata()[0] for line in psd.lines if line.get_label() == "modes (damped frequencies)"]
    assert marked and min(np.abs(marked[0] - r.mode_f_hz[-1])) < 1e-12
    # every drawn line has a legend entry
    assert len(labels) == len([line for line in psd.lines if not line.get_label().startswith("_")])
