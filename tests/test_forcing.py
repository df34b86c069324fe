"""The travelling force: its definition, generalized forces and their zeros (Part 2 Section 3.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from trainss import TravellingForce, force_amplitudes, force_zero_wavelengths, generalized_forces, preset
from trainss.forcing import entry_times, force_signals

TABLE2 = preset("sakuma2008-table2")


def virtual_work_by_quadrature(params, force, t):
    """Fy_j and Mz_j at time t by integrating F_E cos(k (L_j + zeta) - omega t) over each car."""
    force = force.resolve(params)
    k, w, f_e = 2 * np.pi / force.wavelength, 2 * np.pi * force.frequency, force.amplitude(params)
    out = []
    for centre, length in zip(params.car_centres(), params.per_car("car_length")):
        def load(zeta, centre=centre):
            return f_e * math.cos(k * (centre + zeta) - w * t)
        half = length / 2
        fy = scipy.integrate.quad(load, -half, half, epsabs=1e-10 * f_e * half**2, epsrel=1e-12, limit=200)[0]
        mz = scipy.integrate.quad(lambda z: z * load(z), -half, half, epsabs=1e-10 * f_e * half**2,
                                  epsrel=1e-12, limit=200)[0]
        out += [fy, mz]
    return np.array(out)


@pytest.mark.parametrize("wavelength", [7.3, 17.5, 30.0, 100.0])
def test_closed_forms_equal_quadrature_of_virtual_work_unequal_cars(wavelength):
    params = TABLE2.replace(n_cars=4, car_length=(25.0, 18.0, 27.5, 21.0))
    force = TravellingForce(wavelength=wavelength, speed=60.0)
    for t in (0.0, 0.137, 1.9):
        expected = virtual_work_by_quadrature(params, force, t)
        got = force_signals(params, force, [t])[:, 0]
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_equal_cars_match_part2_eqs_16_and_18():
    # Part 2 Eqs. (14)-(15): (lambda F/pi) sin(2 pi l/lambda) cos(2 pi L/lambda - w t) and
    # (lambda F/pi)(l cos(2 pi l/lambda) - lambda/2pi sin(2 pi l/lambda)) sin(2 pi L/lambda - w t)
    force = TravellingForce(wavelength=33.3).resolve(TABLE2)
    lam, l_half, w = force.wavelength, 12.5, 2 * np.pi * force.frequency
    L = TABLE2.car_centres()
    pre = lam * force.amplitude(TABLE2) / np.pi
    t = np.linspace(0, 1, 7)
    fy = pre * np.sin(2 * np.pi * l_half / lam) * np.cos(2 * np.pi * L[:, None] / lam - w * t)
    x = 2 * np.pi * l_half / lam
    phase = 2 * np.pi * L[:, None] / lam - w * t
    mz = pre * (l_half * np.cos(x) - lam / (2 * np.pi) * np.sin(x)) * np.sin(phase)
    got = force_signals(TABLE2, force, t)
    np.testing.assert_allclose(got[0::2], fy, atol=1e-9 * abs(fy).max())
    np.testing.assert_allclose(got[1::2], mz, atol=1e-9 * abs(mz).max())


def test_dimensionless_amplitudes_of_table2():
    # Eqs. (17), (19) evaluated by hand: Qy = 5.22e-3, Qa = -7.80e-2 (30 m); 8.18e-3, -8.26e-2 (33.3 m);
    # 0, -6.15e-2 (25 m)
    g = TABLE2.dimensionless()
    amp = force_amplitudes(TABLE2, [30.0, 33.3, 25.0])
    qy = amp.lateral / (g.k0 * g.a)
    qa = amp.yaw / (g.k0 * g.a**2)
    np.testing.assert_allclose(qy[:2], [5.22e-3, 8.18e-3], rtol=2e-3)
    assert abs(qy[2]) < 1e-15
    np.testing.assert_allclose(qa, [-7.80e-2, -8.26e-2, -6.15e-2], rtol=2e-3)


def test_lateral_zeros_are_car_length_over_n():
    zeros = force_zero_wavelengths(25.0, "lateral", 4)
    np.testing.assert_allclose(zeros, 25.0 / np.arange(1, 5), rtol=1e-12)
    amp = force_amplitudes(TABLE2, zeros)
    assert np.all(np.abs(amp.lateral) < 1e-9 * np.abs(force_amplitudes(TABLE2, [30.0]).lateral))


def test_yaw_zeros_solve_tan_x_equals_x():
    zeros = force_zero_wavelengths(25.0, "yaw", 3)
    x = 2 * np.pi * 12.5 / zeros
    np.testing.assert_allclose(np.tan(x), x, rtol=1e-9)
    assert zeros[0] == pytest.approx(17.5, abs=0.05)  # Part 2 Fig. 10: 17.5 m
    # first root of tan x = x is 4.4934094579 (a classical constant)
    assert zeros[0] == pytest.approx(np.pi * 25.0 / 4.4934094579, rel=1e-9)
    amp = force_amplitudes(TABLE2, zeros)
    assert np.all(np.abs(amp.yaw) < 1e-9 * np.abs(force_amplitudes(TABLE2, [30.0]).yaw))
    # and there is no other zero between the first two of them (sign change once)
    between = force_amplitudes(TABLE2, np.linspace(zeros[1] * 1.001, zeros[0] * 0.999, 400)).yaw
    assert np.all(np.sign(between) == np.sign(between[0]))


def test_envelope_grows_with_wavelength():
    # the prefactor lambda F_E / pi: at long wavelength Fy -> F_E l_car (whole car in phase)
    amp = force_amplitudes(TABLE2, [1e6])
    f_e = TravellingForce(wavelength=1.0, speed=1.0).amplitude(TABLE2)
    assert amp.lateral[0] == pytest.approx(f_e * 25.0, rel=1e-8)
    # Mz -> -(2/3) F_E l*^3 k: the load's linear gradient along the car
    for wavelength in (1e4, 1e6, 1e9):
        yaw = force_amplitudes(TABLE2, [wavelength]).yaw[0]
        assert yaw == pytest.approx(-2 / 3 * f_e * 12.5**3 * 2 * np.pi / wavelength, rel=1e-5)


def test_adjacent_car_phase_lag_is_two_pi_l_car_over_lambda():
    force = TravellingForce(wavelength=30.0)
    f = generalized_forces(TABLE2, force)
    ratio = f[2::2] / f[0:-2:2]
    np.testing.assert_allclose(ratio, np.exp(-2j * np.pi * 25.0 / 30.0), rtol=1e-12)
    # the lateral force leads the yaw moment by a quarter cycle (Part 2 Section 3.1.3)
    lead = np.mod(np.angle(f[0::2]) - np.angle(f[1::2]), 2 * np.pi) / (2 * np.pi)
    np.testing.assert_allclose(lead, 0.25, atol=1e-12)
    assert force.phase_lag_cycles(25.0) == pytest.approx(5 / 6)


def test_strouhal_and_speed_defaults():
    f = TravellingForce(wavelength=30.0).resolve(TABLE2)
    assert f.frequency == pytest.approx(0.1 * 102.3 / (2 * 1.77))  # St = 2 a f / U = 0.1
    assert f.speed == pytest.approx(f.frequency * 30.0)
    assert f.omega == pytest.approx(2 * np.pi * f.speed / 30.0)
    both = TravellingForce().resolve(TABLE2)
    assert both.speed == pytest.approx(0.8 * 102.3)
    assert both.frequency == pytest.approx(0.1 * 102.3 / 3.54)
    ratio = TravellingForce(wavelength=30.0, speed_ratio=0.8).resolve(TABLE2)
    assert ratio.speed == pytest.approx(81.84)
    assert TravellingForce(speed=37.0, frequency=0.74).resolve(TABLE2).wavelength == pytest.approx(50.0)
    assert TravellingForce(wavelength=50.0, speed=40.0, frequency=0.8).resolve(TABLE2).is_resolved


def test_amplitude_is_half_c_e_rho_a_u_squared():
    f = TravellingForce(wavelength=30.0, C_E=0.06)
    assert f.amplitude(TABLE2) == pytest.approx(0.5 * 0.06 * 1.23 * 1.77 * 102.3**2)
    doubled = generalized_forces(TABLE2, TravellingForce(wavelength=30.0, C_E=0.12))
    np.testing.assert_allclose(doubled, 2 * generalized_forces(TABLE2, f))


def test_speeds_override_gives_one_row_per_speed():
    f = generalized_forces(TABLE2, TravellingForce(wavelength=30.0), speeds=[10.0, 20.0, 30.0])
    assert f.shape == (3, 10)
    np.testing.assert_allclose(f[0], f[2])


def test_tunnel_entry_switches_each_car_on_at_l_j_over_u():
    starts = entry_times(TABLE2, "tunnel")
    np.testing.assert_allclose(starts, TABLE2.car_centres() / 102.3)
    t = np.linspace(0, 1.5, 301)
    signals = force_signals(TABLE2, TravellingForce(wavelength=30.0), t, entry="tunnel")
    full = force_signals(TABLE2, TravellingForce(wavelength=30.0), t)
    for j, t_j in enumerate(starts):
        assert np.all(signals[2 * j:2 * j + 2, t < t_j] == 0)
        np.testing.assert_array_equal(signals[2 * j:2 * j + 2, t >= t_j], full[2 * j:2 * j + 2, t >= t_j])
    np.testing.assert_array_equal(entry_times(TABLE2, "all"), 0.0)


@pytest.mark.parametrize("kwargs, field", [
    (dict(wavelength=-30.0), "wavelength"), (dict(wavelength=0.0), "wavelength"),
    (dict(wavelength=float("nan")), "wavelength"), (dict(speed=0.0), "speed"),
    (dict(speed=-1.0), "speed"), (dict(frequency=0.0), "frequency"), (dict(C_E=-0.1), "C_E"),
    (dict(strouhal=0.0), "strouhal"),
])
def test_non_physical_values_are_errors(kwargs, field):
    with pytest.raises(ValueError, match=field):
        TravellingForce(**kwargs)
    with pytest.raises(TypeError, match="wavelength = '30' is not a real number"):
        TravellingForce(wavelength="30")


@pytest.mark.parametrize("kwargs, field", [
    (dict(wavelength=30.0, speed=40.0, frequency=2.0), "speed"),
    (dict(wavelength=30.0, frequency=2.0, strouhal=0.1), "frequency"),
    (dict(wavelength=30.0, speed=40.0, speed_ratio=0.8), "speed"),
])
def test_inconsistent_values_are_errors(kwargs, field):
    with pytest.raises(ValueError, match=field):
        TravellingForce(**kwargs).resolve(TABLE2)


def test_defaults_need_a_moving_train():
    still = TABLE2.replace(U=0.0)
    with pytest.raises(ValueError, match="St"):
        TravellingForce(wavelength=30.0).resolve(still)
    with pytest.raises(ValueError, match="strouhal"):
        TravellingForce(wavelength=30.0, strouhal=0.1).resolve(still)
    with pytest.raises(ValueError, match="tunnel"):
        entry_times(still, "tunnel")
    assert TravellingForce(wavelength=30.0, speed=10.0).resolve(still).frequency == pytest.approx(1 / 3)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="speeds"):
        generalized_forces(TABLE2, TravellingForce(wavelength=30.0), speeds=[10.0, 0.0])
    with pytest.raises(ValueError, match="car"):
        force_amplitudes(TABLE2, [30.0], car=6)
    with pytest.raises(ValueError, match="wavelengths"):
        force_amplitudes(TABLE2, [-1.0])
    with pytest.raises(ValueError, match="component"):
        force_zero_wavelengths(25.0, "pitch")
    with pytest.raises(ValueError, match="entry"):
        entry_times(TABLE2, "station")
