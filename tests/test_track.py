"""Track irregularity (trainss.TrackIrregularity): published constants, conventions, the frozen field at speed U.

Expected values come from outside the code: GENSYS's tabulated ORE B176 high-level lateral
spectrum, quadrature of the spectra's formula, the frozen field's delays written out here, and
the statistics of a long sample.
"""

import math

import numpy as np
import pytest
import scipy.integrate

from trainss import InputError, InputTypeError, TrackIrregularity, preset
from trainss.model import coordinate_layout

# GENSYS TRC_IPSD reference manual, "ORE B176 high level", PSD_LAT: (cycles/m, m^2/(cycle/m)), one-sided
GENSYS_HIGH = [(0.00318, 4.6657e-3), (0.0200, 2.3194e-4), (0.1000, 6.1608e-6), (0.2000, 7.3333e-7),
               (100.0, 1.6790e-17)]


def test_the_high_disturbance_spectrum_is_gensys_tabulated_ore_b176():
    n = np.array([row[0] for row in GENSYS_HIGH])
    table = np.array([row[1] for row in GENSYS_HIGH])
    # S_n = 2 pi S_Omega between two one-sided densities (variance preserved)
    ours = 2 * np.pi * TrackIrregularity("german-high").spatial_psd(2 * np.pi * n)
    np.testing.assert_allclose(ours, table, rtol=1e-3)    # the table's five significant digits


def test_the_same_table_read_in_any_convention_is_the_same_field():
    formula = TrackIrregularity("german-high")
    n = np.geomspace(0.005, 0.5, 12)
    per_cycle = 2 * np.pi * formula.spatial_psd(2 * np.pi * n)
    by_frequency = TrackIrregularity.from_table(n, per_cycle, x_kind="frequency", per="frequency")
    by_wavelength = TrackIrregularity.from_table(1 / n, per_cycle, x_kind="wavelength", per="frequency")
    two_sided = TrackIrregularity.from_table(2 * np.pi * n, formula.spatial_psd(2 * np.pi * n) / 2, two_sided=True)
    for table in (by_frequency, by_wavelength, two_sided):
        np.testing.assert_allclose(table.spatial_psd(2 * np.pi * n), formula.spatial_psd(2 * np.pi * n), rtol=1e-13)
    # between its points a table is a power law: exact for S = c Omega^-4 anywhere in its range
    power = TrackIrregularity.from_table([0.1, 1.0, 10.0], [1e-6, 1e-10, 1e-14])
    omega = np.geomspace(0.1, 10.0, 7)
    np.testing.assert_allclose(power.spatial_psd(omega), 1e-10 * omega**-4.0, rtol=1e-12)
    assert power.spatial_psd([0.05, 20.0]).tolist() == [0.0, 0.0]


@pytest.mark.parametrize("band", [None, (3.0, 25.0), (25.0, 70.0), (1.0, 120.0)])
def test_the_variance_in_closed_form_is_the_spectrum_integrated(band):
    track = TrackIrregularity("german-low", wavelengths_m=band)
    low, high = track.wavenumber_band()
    # quad on log(Omega): the spectrum spans decades
    quad, _ = scipy.integrate.quad(lambda x: math.exp(x) * float(track.spatial_psd(math.exp(x))),
                                   math.log(low), math.log(high), epsabs=0, epsrel=1e-12, limit=200)
    assert track.variance() == pytest.approx(quad, rel=1e-10)
    table = TrackIrregularity.from_table([0.05, 0.3, 1.0, 4.0], [3e-4, 2e-6, 1e-7, 4e-10], wavelengths_m=band)
    low, high = table.wavenumber_band()
    quad, _ = scipy.integrate.quad(lambda x: math.exp(x) * float(table.spatial_psd(math.exp(x))),
                                   math.log(low), math.log(high), epsabs=0, epsrel=1e-12, limit=200,
                                   points=[math.log(w) for w in (0.3, 1.0) if low < w < high])
    assert table.variance() == pytest.approx(quad, rel=1e-10)


def test_the_default_band_leaves_out_the_stated_variance():
    """Without limits a published spectrum is integrated up to where LONG_WAVE_TAIL of its variance is left."""
    from trainss.track import LONG_WAVE_TAIL, SHORTEST_WAVELENGTH_M

    track = TrackIrregularity("german-high")
    A, c, r = 6.125e-7, 0.8246, 0.0206
    total = A * math.pi * c / (2 * r * (r + c))           # all wavelengths, the partial fractions' limit
    low, high = track.wavenumber_band()
    assert 2 * math.pi / high == pytest.approx(SHORTEST_WAVELENGTH_M)
    left_long, _ = scipy.integrate.quad(lambda w: float(track.spatial_psd(w)), 0.0, low, epsabs=0, epsrel=1e-12)
    assert left_long / total == pytest.approx(LONG_WAVE_TAIL, rel=1e-9)
    assert math.sqrt(total) == pytest.approx(6.75e-3, rel=1e-3)


def test_the_temporal_psd_keeps_the_variance_at_every_speed():
    track = TrackIrregularity("german-low", wavelengths_m=(1.0, 200.0))
    for U in (30.0, 83.3, 120.0):
        lo, hi = U / 200.0, U / 1.0
        quad, _ = scipy.integrate.quad(lambda x, U=U: math.exp(x) * float(track.temporal_psd(U, math.exp(x))),
                                       math.log(lo), math.log(hi), epsabs=0, epsrel=1e-12, limit=200)
        assert quad == pytest.approx(track.variance(), rel=1e-10)


def test_the_wheelsets_meet_one_field_delayed_by_their_distance():
    train = preset("hs-bogie", n_cars=2, U=70.0)
    layout = coordinate_layout(train)
    track = TrackIrregularity("german-low")
    f = np.array([0.3, 1.7, 9.0])
    S = track.input_csd(train, f)
    w = 2 * np.pi * f
    for v in range(layout.n_wheelsets):
        for u in range(layout.n_wheelsets):
            delay = np.exp(-1j * w * (layout.wheelset_x[v] - layout.wheelset_x[u]) / train.U)
            base = track.temporal_psd(train.U, f) * delay
            np.testing.assert_allclose(S[:, 2 * v, 2 * u], base, rtol=1e-13)
            # psi_t = -y_t' / U: -(i w / U) on the left, its conjugate on the right
            np.testing.assert_allclose(S[:, 2 * v + 1, 2 * u], -1j * w / train.U * base, rtol=1e-13)
            np.testing.assert_allclose(S[:, 2 * v + 1, 2 * u + 1], (w / train.U) ** 2 * base, rtol=1e-13)
    assert np.allclose(S, np.conj(S.transpose(0, 2, 1)), rtol=0, atol=1e-15 * np.abs(S).max())
    singular = np.linalg.svd(S, compute_uv=False)
    assert np.all(singular[:, 1] <= 1e-12 * singular[:, 0])         # rank one


def test_a_bogies_two_wheelsets_filter_the_field_by_the_wheelbase():
    """The summed input of one bogie's two wheelsets is 2 |cos(pi f 2a / U)| times one wheelset's."""
    train = preset("hs-bogie", n_cars=1, U=83.0)
    layout = coordinate_layout(train)
    a, U = train.semi_wheelbase, train.U
    f = np.linspace(0.5, 120.0, 997)          # through the zeros at U / (4 a) (2k + 1)
    L = TrackIrregularity("german-low", wavelengths_m=(0.5, 300.0)).input_factor(train, f)[:, :, 0]
    for bogie in range(layout.n_bogies):
        front, rear = np.flatnonzero(layout.wheelset_bogie == bogie)
        summed = np.abs(L[:, 2 * front] + L[:, 2 * rear])
        np.testing.assert_allclose(summed, 2 * np.abs(np.cos(np.pi * f * 2 * a / U)) * np.abs(L[:, 2 * front]),
                                   rtol=0, atol=1e-12 * np.abs(L[:, 2 * front]).max())
        # the difference carries the sine: the bogie's yaw input
        np.testing.assert_allclose(np.abs(L[:, 2 * rear] - L[:, 2 * front]),
                                   2 * np.abs(np.sin(np.pi * f * 2 * a / U)) * np.abs(L[:, 2 * front]),
                                   rtol=0, atol=1e-12 * np.abs(L[:, 2 * front]).max())


def test_a_realisation_is_the_frozen_field_under_every_wheelset():
    train = preset("hs-bogie", n_cars=1, U=50.0)
    layout = coordinate_layout(train)
    dt = 0.005                                # U dt = 0.25 m divides every wheelset distance (2.5, 17.5, 20 m)
    timepts = np.arange(0.0, 100.0, dt)
    track = TrackIrregularity("german-low", wavelengths_m=(2.0, 150.0))
    sample = track.realisation(train, timepts, seed=4)
    assert np.array_equal(sample.inputs, track.realisation(train, timepts, seed=4).inputs)
    y = sample.y_t
    for w in range(1, layout.n_wheelsets):
        lag = int(round((layout.wheelset_x[w] - layout.wheelset_x[0]) / (train.U * dt)))
        np.testing.assert_allclose(y[lag:, w], y[:-lag, 0], rtol=0, atol=1e-12 * np.abs(y).max())
    # psi_t = -y_t' / U, against a centred difference on a fine step (its error, (w dt)^2 / 6, is 1e-3 at 25 Hz)
    fine = track.realisation(train, np.arange(0.0, 5.0, 5e-4), seed=4)
    rate = (fine.y_t[2:, 0] - fine.y_t[:-2, 0]) / 1e-3
    np.testing.assert_allclose(fine.psi_t[1:-1, 0], -rate / train.U, rtol=0, atol=2e-3 * np.abs(fine.psi_t).max())
    # the sample's variance against the field's: within four standard deviations of a Gaussian record
    variance = track.variance()
    length = train.U * timepts[-1]
    low, high = track.wavenumber_band()
    omega = np.linspace(low, high, 20001)
    spread = math.sqrt(2 * math.pi * scipy.integrate.simpson(track.spatial_psd(omega) ** 2, x=omega) / length)
    assert abs(np.var(y[:, 0]) / variance - 1) < 4 * spread / variance


def test_bad_input_is_refused_with_the_argument_named():
    with pytest.raises(InputError, match="spectrum"):
        TrackIrregularity("fra-6")             # FRA classes: constants not verified against a reprint, not shipped
    with pytest.raises(InputError, match="table_wavenumber_radpm"):
        TrackIrregularity("german-low", table_wavenumber_radpm=(0.1, 1.0), table_psd=(1e-6, 1e-8))
    with pytest.raises(InputError, match="table_psd"):
        TrackIrregularity.from_table([0.1, 1.0], [1e-6, 0.0])
    with pytest.raises(InputError, match=r"wavelengths_m\[1\]"):
        TrackIrregularity(wavelengths_m=(10.0, 5.0))
    with pytest.raises(InputTypeError, match="wavelengths_m"):
        TrackIrregularity(wavelengths_m=3.0)
    with pytest.raises(InputError, match="repeats"):
        TrackIrregularity.from_table([0.1, 0.1, 1.0], [1e-6, 1e-6, 1e-8])
    with pytest.raises(InputError, match="does not overlap"):
        TrackIrregularity.from_table([0.1, 1.0], [1e-6, 1e-8], wavelengths_m=(100.0, 200.0))
    track = TrackIrregularity()
    for train in (preset("sakuma2008-table2"), preset("hs-bogie", bogies="fixed")):
        with pytest.raises(InputError, match="needs a train on wheelsets"):
            track.input_factor(train, [1.0])
    with pytest.raises(InputError, match="moving train"):
        track.band_hz(preset("hs-bogie", U=0.0))
    with pytest.raises(InputError, match="U = "):
        track.temporal_psd(-1.0, 1.0)
