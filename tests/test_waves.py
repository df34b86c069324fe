"""Waves in the infinite train (trainss.waves): physics checks against closed forms and cross-checks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg

from trainss import bands, dispersion, preset, transmission, wave_loci, wavenumbers
from trainss.cli import main
from trainss.model import assemble

VACUUM = preset("sakuma2008-table1-vacuum", k_theta=3.0e7)  # Fig. 4: all springs attached
AIR = preset("sakuma2008-table1-air")  # Figs. 6-8: k_theta = 0, C_N = C_T, no mechanical damping
K0_SECTION2 = 1.0e4  # N/m, Part 2's reference stiffness of Section 2


def _closed_form_edges(p):
    """Part 2's vacuum band edges at k = 0 and k = pi (closed forms, docs/paper-notes.md), in Hz."""
    M = p.car_mass
    l = p.car_length / 2
    J = M * (p.radius**2 / 4 + l**2 / 3)
    mode1 = (math.sqrt(2 * p.k_b / M), math.sqrt((2 * p.k_b + 4 * p.k_eta) / M))
    mode2 = (math.sqrt((2 * p.beta**2 * p.k_b + 4 * p.k_eta) * l**2 / J),
             math.sqrt((2 * p.beta**2 * p.k_b * l**2 + 4 * p.k_theta) / J))
    return [tuple(sorted(w / (2 * math.pi) for w in mode)) for mode in (mode1, mode2)]


def _speed(u, p=AIR):
    return u * p.dimensionless(K0_SECTION2).velocity_scale


# ---- Part 2 Eq. (7) with its OCR fixes (k_0 -> k_theta, B_z -> B_x): the cross-check ----
def _eq7_coefficients(p, k):
    g = p.dimensionless(K0_SECTION2)
    l, mu, chi, u = float(g.l[0]), g.mu, g.chi, g.u
    kb, ke, kt = float(g.k_b[0]), float(g.k_eta[0]), float(g.k_theta[0])
    B_x = 2 * mu * l / math.pi * (g.C_N * u + g.c)
    B_beta = 2 * chi * mu * l * u
    B_sigma = 2 * mu * l / math.pi * ((1 - g.gamma) * g.C_T - g.C_N)
    B_eps = 2 * mu * l**3 / (3 * math.pi) * (g.C_N * u + g.c)
    B_chi = 2 * p.beta**2 * kb * l**2 + 4 * ke * l**2 - 2 * chi * mu * l * u**2
    B_J = 2 * l * (0.25 + l**2 / 3 * (1 + chi * mu))
    c1, s = math.cos(k) - 1, math.sin(k)
    R = 2 * (-kt + ke * l**2) * c1 + B_chi
    T = ke * c1 - kb
    return g, [2 * B_J * (1 + chi * mu) * l,
               -1j * (B_J * B_x + 2 * B_eps * (1 + chi * mu) * l),
               -B_beta**2 - B_eps * B_x + 2 * B_J * T - 2 * (1 + chi * mu) * l * R,
               4 * B_beta * ke * l * s + 1j * (-B_beta * B_sigma * u**2 - 2 * B_eps * T + B_x * R),
               -4 * (ke * l * s) ** 2 - 2 * R * T + 1j * (2 * ke * l * B_sigma * u**2 * s)]


@pytest.mark.parametrize("beta", [0.72, 1.0])
def test_vacuum_band_edges_equal_closed_forms(beta):
    p = VACUUM.replace(beta=beta)
    for band, (lo, hi) in zip(bands(p).bands, _closed_form_edges(p)):
        assert band.f_min_hz == pytest.approx(lo, rel=1e-9)
        assert band.f_max_hz == pytest.approx(hi, rel=1e-9)
    # Mode 1's slowest wave is the antiphase one, lambda = 2 l_car: c_ph,min = 2 l_car f_max
    mode1 = bands(p).bands[0]
    assert mode1.cph_min_mps == pytest.approx(2 * p.car_length * mode1.f_max_hz, rel=1e-9)
    assert mode1.k_at_cph_min == pytest.approx(math.pi)


def test_bands_match_a_fine_grid_and_the_paper():
    b = bands(VACUUM).bands
    grid = dispersion(VACUUM, np.linspace(0, math.pi, 4001))
    for band, branch in zip(b, (0, 2)):
        assert grid.f_hz[:, branch].max() <= band.f_max_hz * (1 + 1e-12)
        assert grid.f_hz[:, branch].min() >= band.f_min_hz * (1 - 1e-12)
        assert np.abs(grid.group_velocity[:, branch]).max() <= band.cgp_max_mps * (1 + 1e-9)
    # Part 2 Fig. 4(b) (beta = 0.72): Mode 1 0.69-0.71 Hz, Mode 2 0.91-1.52 Hz, read to 2 digits
    assert (round(b[0].f_min_hz, 2), round(b[0].f_max_hz, 2)) == (0.69, 0.71)
    assert b[1].f_min_hz == pytest.approx(0.91, abs=0.01) and b[1].f_max_hz == pytest.approx(1.52, abs=0.015)


def test_dispersion_is_symmetric_in_k_without_flow_and_not_with_it():
    k = np.linspace(0.05, math.pi, 40)
    for params in (VACUUM, AIR):
        forward, backward = dispersion(params, k), dispersion(params, -k)
        np.testing.assert_allclose(forward.omega, backward.omega, rtol=1e-10, atol=1e-12)
    moving = AIR.replace(U=166.0)
    forward, backward = dispersion(moving, k), dispersion(moving, -k)
    gap = np.abs(forward.f_hz - backward.f_hz).max()
    assert gap > 1e-3  # Hz: the flow breaks the forward/backward symmetry (Fig. 6)
    # the mirror symmetry D(omega, k)* = D(-omega*, -k) still holds exactly
    np.testing.assert_allclose(forward.omega[:, [0, 2]], -backward.omega[:, [1, 3]].conj(), rtol=1e-10)


def test_fluid_damping_alone_makes_the_flow_asymmetric():
    # Fig. 7: without all fluid damping (Coriolis pair included) the curves are symmetric again
    k = np.linspace(0.1, 3.0, 15)
    moving = AIR.replace(U=_speed(50))
    sym = [dispersion(moving, s * k, without="fluid_damping").f_hz for s in (1, -1)]
    np.testing.assert_allclose(sym[0], sym[1], rtol=1e-10)
    asym = [dispersion(moving, s * k).f_hz for s in (1, -1)]
    assert np.abs(asym[0] - asym[1]).max() > 1e-3


COUPLER_DAMPED = AIR.replace(U=_speed(50), c_eta=2.0e4, c_theta=1.0e6)


@pytest.mark.parametrize("params", [VACUUM, AIR.replace(U=_speed(50)), AIR.replace(U=_speed(50), C_N=0.0092),
                                    COUPLER_DAMPED])
def test_group_velocity_equals_finite_difference(params):
    k = np.linspace(-3.0, 3.0, 13)
    h = 1e-5
    d, plus, minus = dispersion(params, k), dispersion(params, k + h), dispersion(params, k - h)
    slope = params.car_length * (plus.omega.real - minus.omega.real) / (2 * h)
    np.testing.assert_allclose(d.group_velocity, slope, rtol=1e-5, atol=1e-6 * np.abs(slope).max())


def _interior_residual(params, omega, z):
    """Relative residual of the wave q_j = Q z^j, e^{i omega t}, in the interior rows of a finite train.

    Q is the null vector of the interior rows of car 4 of 7 assembled directly (not through
    the Bloch blocks), so this checks both the roots and the unit-cell blocks.
    """
    mats = assemble(params.replace(n_cars=7), without="end_terms")
    D = mats.K - omega**2 * mats.M + 1j * omega * mats.C
    rows = D[6:8, 4:10]  # car 4's rows reach cars 3, 4, 5
    wave = np.kron((z ** np.arange(-1, 2))[:, None], np.eye(2))  # (6, 2): q_{3,4,5} = z^{-1,0,1} Q
    reduced = rows @ wave
    return abs(np.linalg.det(reduced)) / (np.linalg.norm(rows, 2) ** 2 * max(abs(z), 1 / abs(z)) ** 2)


def test_coupler_dampers_enter_the_waves():
    k = np.array([-2.0, -0.4, 0.7, 3.0])
    d = dispersion(COUPLER_DAMPED, k)
    for row, kk in enumerate(k):
        for w in d.omega[row]:
            assert _interior_residual(COUPLER_DAMPED, w, np.exp(-1j * kk)) < 1e-12
    # the dampers stretch only when neighbouring cars move differently: more damping at k = pi than at 0
    undamped = dispersion(COUPLER_DAMPED.replace(c_eta=0.0, c_theta=0.0), k)
    assert np.all(d.omega.imag[-1] > undamped.omega.imag[-1] + 1e-3)
    w = wavenumbers(COUPLER_DAMPED, [3.0, 4.4, 8.0])
    for row, omega in enumerate(w.omega):
        found = w.k[row][np.isfinite(w.k[row])]
        assert found.size, f"no wavenumber at omega = {omega} rad/s"  # else the loop below checks nothing
        for kk in found:
            assert _interior_residual(COUPLER_DAMPED, omega, np.exp(-1j * kk)) < 1e-10


@pytest.mark.parametrize("params", [VACUUM, AIR.replace(U=166.0), COUPLER_DAMPED])
def test_a_symmetric_grid_mirrored_from_its_half_equals_solving_every_k(params):
    # linspace(-pi, pi) pairs k with -k to round-off; dispersion solves k >= 0 and mirrors the rest
    k = np.linspace(-math.pi, math.pi, 2001)
    assert not np.array_equal(k[:1000], -k[:1000:-1])  # pairs only to round-off
    full = dispersion(params, k)
    halves = [dispersion(params, part) for part in (k[:1000], k[1000:])]  # one-sided: solved at every k
    for name in ("omega", "group_velocity", "shapes"):
        direct = np.concatenate([getattr(h, name) for h in halves])
        scale = np.abs(direct).max()
        np.testing.assert_allclose(getattr(full, name), direct, rtol=0, atol=1e-12 * scale, err_msg=name)


def test_eq7_quartic_gives_the_same_frequencies():
    # in air with flow and C_N != C_T, so every term of Eq. (7) is non-zero
    p = AIR.replace(U=_speed(50), C_N=AIR.C_T / 1.4)
    k_values = [-2.5, -0.3, 0.2, 1.0, 3.0]
    d = dispersion(p, k_values)
    for row, k in enumerate(k_values):
        g, coeffs = _eq7_coefficients(p, k)
        expected = np.sort_complex(np.roots(coeffs))
        np.testing.assert_allclose(np.sort_complex(d.omega[row] / g.time_scale), expected, rtol=1e-9)


@pytest.mark.slow
def test_finite_train_frequencies_lie_in_the_bands_except_end_modes():
    p = VACUUM.replace(n_cars=200)
    mats = assemble(p)
    omega2, shapes = scipy.linalg.eigh(mats.K, mats.M)
    f_hz = np.sqrt(omega2) / (2 * math.pi)
    energy = np.abs(shapes) ** 2 * np.diag(mats.M)[:, None]
    per_car = energy[0::2] + energy[1::2]
    end_fraction = (per_car[:10].sum(0) + per_car[-10:].sum(0)) / per_car.sum(0)
    inside = bands(p).contains(f_hz, rtol=1e-9)
    localised = end_fraction > 0.5
    assert not np.any(localised & inside)  # every mode inside a band spreads along the train
    assert np.array_equal(~inside, localised)  # every mode outside is an end mode
    assert (~inside).sum() == 2  # a symmetric/antisymmetric pair of end modes in the gap
    gap = f_hz[~inside]
    b = bands(p).bands
    assert np.all((gap > b[0].f_max_hz) & (gap < b[1].f_min_hz))
    assert gap[1] - gap[0] < 1e-6 * gap[0]  # degenerate: the two ends are 200 cars apart


def test_decaying_waves_are_attenuated_exactly_in_the_stop_bands():
    b = bands(VACUUM)
    f_hz = np.linspace(0.01, 2.0, 797)
    edges = np.array([[x.f_min_hz, x.f_max_hz] for x in b.bands]).ravel()
    f_hz = f_hz[np.min(np.abs(f_hz[:, None] - edges[None]), axis=1) > 1e-6]
    w = wavenumbers(VACUUM, 2 * math.pi * f_hz)
    z = np.exp(-1j * w.k[:, 0])
    propagating = np.abs(np.abs(z) - 1) < 1e-9
    assert np.array_equal(propagating, b.contains(f_hz))
    assert np.all(w.attenuation_db_per_car[~propagating] > 1e-4)
    # a propagating wave's Re k lies on the dispersion curve: omega(Re k) is the frequency
    inband = np.flatnonzero(propagating)[::25]
    d = dispersion(VACUUM, np.abs(w.k[inband, 0].real))
    nearest = np.min(np.abs(d.f_hz - f_hz[inband, None]), axis=1)
    assert np.all(nearest < 1e-9)


def test_wavenumbers_handle_a_singular_coupler_matrix():
    # k_theta = 0: det K_+ = det K_- = k_eta k_theta = 0, so one pair of waves (z = 0, z = inf) vanishes
    # within one car; QZ returns z = inf exactly and z = 0 as round-off (> 30 neper per car)
    w = wavenumbers(preset("sakuma2008-table1-vacuum"), [4.4, 5.0])
    assert np.all((w.attenuation_constant > 30).sum(axis=1) == 2)
    assert np.all(np.isinf(w.attenuation_constant).sum(axis=1) >= 1)
    assert np.all(np.isfinite(w.attenuation_db_per_car))


def test_spring_effects_of_fig4b():
    base = bands(VACUUM).bands
    no_eta = bands(VACUUM.replace(k_eta=0.0)).bands
    assert no_eta[0].width_hz < 1e-9 * no_eta[0].f_max_hz  # no Mode 1 band without k_eta
    no_theta = bands(VACUUM.replace(k_theta=0.0)).bands
    assert 0 < no_theta[1].width_hz < 0.15 * base[1].width_hz  # a narrow Mode 2 band without k_theta
    no_b = bands(VACUUM.replace(k_f=0.0, k_b=0.0)).bands
    assert no_b[0].f_min_hz == pytest.approx(0.0, abs=1e-6)  # Mode 1 starts at 0 Hz without k_b
    assert no_b[0].width_hz > base[0].width_hz and no_b[1].width_hz > base[1].width_hz


@pytest.mark.slow
def test_fig8_onsets_with_k0_1e4():
    speeds = np.arange(0.0, 601.0, 5.0)
    g = AIR.dimensionless(K0_SECTION2)
    l, mu, chi, kb = float(g.l[0]), g.mu, g.chi, float(g.k_b[0])
    at_pi = wave_loci(AIR, math.pi, speeds, k0=K0_SECTION2)
    assert [o.type for o in at_pi.onsets] == ["divergence"]
    # k = pi: det K = 0 when (beta^2 kb l^2 + 2 k_theta) = chi mu l u^2 (det K(pi) = 0), exact with damping
    assert at_pi.onsets[0].u == pytest.approx(AIR.beta * math.sqrt(l * kb / (chi * mu)), rel=1e-6)
    assert at_pi.onsets[0].u == pytest.approx(104, rel=0.01)  # the paper reads u ~ 104
    # an onset is where stability is lost as the speed rises, whichever way the grid is given
    backwards = wave_loci(AIR, math.pi, speeds[::-1], k0=K0_SECTION2)
    np.testing.assert_array_equal(backwards.speeds, speeds)
    assert backwards.onsets == at_pi.onsets
    near_zero = wave_loci(AIR, 0.1 * math.pi, speeds, k0=K0_SECTION2)
    assert [o.type for o in near_zero.onsets] == ["divergence"]
    assert near_zero.onsets[0].u == pytest.approx(109, rel=0.01)  # the paper reads u ~ 109
    # without the fluid damping the system is conservative and D(0, k) = K(k) is Hermitian (C_N = C_T):
    # the onset is exactly where det K(k) = 0
    k = 0.1 * math.pi
    ke = float(g.k_eta[0])
    K_yy = 2 * kb + 2 * ke * (1 - math.cos(k))
    K_aa0 = 2 * AIR.beta**2 * kb * l**2 + 4 * ke * l**2 + 2 * ke * l**2 * (math.cos(k) - 1)
    u_exact = math.sqrt((K_aa0 - (2 * ke * l * math.sin(k)) ** 2 / K_yy) / (2 * chi * mu * l))
    conservative = wave_loci(AIR, k, speeds, k0=K0_SECTION2, without="fluid_damping")
    assert conservative.onsets[0].type == "divergence"
    assert conservative.onsets[0].u == pytest.approx(u_exact, rel=1e-6)
    assert near_zero.onsets[0].u == pytest.approx(u_exact, rel=5e-3)
    # Part 2: no divergence or flutter of the infinite train for u <= 90; the branches themselves say so
    # (no Im omega < 0 there), not only the onsets found, which an empty list would pass
    for k in np.linspace(-math.pi, math.pi, 9):
        loci = wave_loci(AIR, k, np.arange(0, 320.0, 20.0), k0=K0_SECTION2)
        assert all(o.u > 90 for o in loci.onsets)
        slow = loci.omega[loci.u <= 90]
        assert slow.size and (slow.imag >= -1e-9 * np.abs(slow).max()).all()


def test_loci_follow_branches_through_an_avoided_crossing():
    # at k = pi Mode 2's frequency falls toward Mode 1's as the speed rises; the gyroscopic pair couples
    # them, so the curves veer: each followed branch stays smooth and the two never cross
    u = np.linspace(0, 102, 409)
    loci = wave_loci(AIR, math.pi, _speed(u), k0=K0_SECTION2)
    omega = loci.omega_dimensionless
    assert omega[0, 0].real == pytest.approx(2.2831, abs=1e-4)  # Mode 1 (translational) at u = 0
    assert omega[0, 2].real == pytest.approx(2.7510, abs=1e-4)  # Mode 2 (rotational) at u = 0
    assert np.all(np.abs(np.diff(omega, 2, axis=0)) < 5e-3)  # no kinks: nothing swapped
    assert np.min(omega[:, 2].real - omega[:, 0].real) > 0.1  # a veering, not a crossing
    assert omega[-1, 0].real < 0.5 and omega[-1, 2].real == pytest.approx(2.30, abs=0.01)
    # coarse and fine speed grids follow the same branches
    coarse = wave_loci(AIR, math.pi, _speed(u[::16]), k0=K0_SECTION2).omega_dimensionless
    np.testing.assert_allclose(coarse, omega[::16], rtol=1e-12, atol=1e-12)


def test_dispersion_branches_are_labelled_by_their_shape():
    d = dispersion(VACUUM, np.linspace(-math.pi, math.pi, 41))
    ratio = d.amplitude_ratio
    finite = np.isfinite(ratio)
    # Fig. 4(a): l|alpha|/|y| is small in Mode 1 and large in Mode 2
    assert np.all(ratio[:, :2][finite[:, :2]] < 0.1) and np.all(ratio[:, 2:] > 10)
    assert np.all(d.omega[:, 0].real >= d.omega[:, 1].real) and np.all(d.omega[:, 2].real >= d.omega[:, 3].real)
    assert d.mode.tolist() == [1, 1, 2, 2]


def test_transmission_bands_and_decay_match_the_infinite_train():
    p = VACUUM.replace(n_cars=40, c_f=200.0, c_b=200.0)
    f_hz = np.linspace(0.5, 1.8, 400)
    t = transmission(p, 2 * math.pi * f_hz)
    inside = bands(p).contains(f_hz, rtol=1e-3)
    # waves reach the last car only in the pass bands
    assert np.median(t.gain[inside]) > 1e6 * np.median(t.gain[~inside])
    # in a stop band the response decays per car as the least attenuated wave
    stop = f_hz[(~inside) & (np.abs(f_hz - 0.8) < 0.05)]
    decay = transmission(p, 2 * math.pi * stop).decay_db_per_car(5, 25)
    expected = wavenumbers(p, 2 * math.pi * stop).attenuation_db_per_car
    np.testing.assert_allclose(decay, expected, rtol=1e-3)


def test_transmission_from_the_tail_mirrors_the_head_in_vacuum():
    # without flow the uniform train is symmetric under j -> N + 1 - j, zeta -> -zeta: a force on the tail
    # moves car N + 1 - j as a force on the head moves car j, with the yaw reversed
    p = VACUUM.replace(n_cars=6, c_f=500.0, c_b=500.0)
    omega = 2 * math.pi * np.array([0.6, 0.71, 1.1, 1.4])
    head, tail = transmission(p, omega), transmission(p, omega, car=6)
    assert tail.car == 6 and head.car == 1
    mirrored = head.response.reshape(4, 6, 2)[:, ::-1] * np.array([1.0, -1.0])
    np.testing.assert_allclose(tail.response.reshape(4, 6, 2), mirrored, rtol=1e-9, atol=1e-12 * np.abs(mirrored).max())
    with pytest.raises(ValueError, match="car = 7 is out of range"):
        transmission(p, omega, car=7)


def test_coupler_dampers_attenuate_pass_band_waves_as_in_a_finite_train():
    # Mode 2's pass band: undamped waves propagate; coupler dampers make them decay, and a 40-car
    # train's response decays per car (away from its ends) by the infinite train's attenuation
    p = VACUUM.replace(n_cars=40, c_eta=5.0e4, c_theta=5.0e6)
    omega = 2 * math.pi * np.array([1.0, 1.2, 1.4])
    assert np.all(wavenumbers(p.replace(c_eta=0.0, c_theta=0.0), omega).attenuation_db_per_car == 0)
    expected = wavenumbers(p, omega).attenuation_db_per_car
    assert np.all(expected > 5)
    np.testing.assert_allclose(transmission(p, omega).decay_db_per_car(5, 25), expected, rtol=2e-3)


def test_results_have_xarray_views():
    ds = dispersion(AIR.replace(U=100.0), np.linspace(-1, 1, 5)).to_xarray()
    assert ds["group_velocity"].attrs["units"] == "m/s" and ds.sizes["branch"] == 4
    loci = wave_loci(AIR, 1.0, [0.0, 50.0]).to_xarray()
    assert loci["omega_re"].dims == ("U", "branch")


@pytest.mark.parametrize("k, message", [([4.0], "out of range"), ([], "empty"), ([np.nan], "not finite"),
                                        ([1 + 1j], "must be real"), ([[0.1, 0.2]], "1-D")])
def test_bad_k_is_a_clear_error(k, message):
    with pytest.raises(ValueError, match=message):
        dispersion(VACUUM, k)


def test_other_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="omega"):
        wavenumbers(VACUUM, [np.inf])
    with pytest.raises(ValueError, match="monotonic"):
        wave_loci(AIR, 1.0, [5.0, 10.0, 7.0])
    with pytest.raises(ValueError, match=r"speeds\[0\] = -1.0 is out of range; allowed range \[0, inf\) m/s"):
        wave_loci(AIR, 1.0, [-1.0, 5.0])
    with pytest.raises(ValueError, match="one number"):
        wave_loci(AIR, [1.0, 2.0], [0.0, 5.0])
    with pytest.raises(ValueError, match="identical cars"):
        dispersion(VACUUM.replace(n_cars=2, k_b=(1e5, 2e5)), [0.0])
    with pytest.raises(ValueError, match="unknown term group"):
        bands(VACUUM, without="nonsense")


def test_cli_bands_and_loci_json(capsys):
    assert main(["bands", "--preset", "sakuma2008-table1-vacuum", "--set", "k_theta=3e7", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [b["mode"] for b in out["bands"]] == [1, 2]
    (lo, _hi), _ = _closed_form_edges(VACUUM)
    assert out["bands"][0]["f_min_hz"] == pytest.approx(lo, rel=1e-9)
    assert set(out["bands"][0]) >= {"kind", "f_max_hz", "cph_min_mps", "cgp_max_mps"}
    assert main(["loci", "--preset", "sakuma2008-table1-air", "--k", "3.14159", "--speeds", "0:600:5",
                 "--k0", "1e4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["k"] == 3.14159 and out["onsets"][0]["type"] == "divergence"
    assert out["onsets"][0]["u"] == pytest.approx(103.1, abs=0.1)


@pytest.mark.parametrize("argv", [["loci", "--k", "4", "--speeds", "0:10:1"],
                                  ["loci", "--k", "1", "--speeds", "10:0:1"],
                                  ["loci", "--k", "1", "--speeds", "0:10:1", "--k0", "-1"]])
def test_cli_bad_input_exits_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_transmission_equals_the_plant_frequency_response():
    import control

    from trainss import plant

    p = VACUUM.replace(n_cars=4, c_f=5e3, c_b=5e3, rho_f=1.23, tunnel_radius_ratio=2.24, U=80.0,
                       C_N=0.01288, C_T=0.01288)
    omega = np.linspace(0.5, 12.0, 40)
    t = transmission(p, omega)
    response = control.frequency_response(plant(p)["y[4]", "Fy[1]"], omega)
    np.testing.assert_allclose(t.response[:, -2], response.complex.ravel(), rtol=1e-9)


def test_flutter_onset_is_where_a_root_crosses_into_growth():
    # Table 1's alternative C_N = C_T/1.4 makes the static friction term circulatory (B_sigma != 0):
    # at k = pi Modes 1 and 2 then flutter near their veering, well before the divergence
    p = AIR.replace(C_N=AIR.C_T / 1.4)
    loci = wave_loci(p, math.pi, _speed(np.arange(0.0, 121.0, 2.0)), k0=K0_SECTION2)
    assert [o.type for o in loci.onsets] == ["flutter", "divergence"]
    onset = loci.onsets[0]
    assert onset.f_hz > 0.3  # oscillatory
    below = dispersion(p.replace(U=onset.U_mps * (1 - 1e-6)), [math.pi]).omega
    above = dispersion(p.replace(U=onset.U_mps * (1 + 1e-6)), [math.pi]).omega
    assert below.imag.min() > 0 > above.imag.min()
    assert loci.onsets[1].u == pytest.approx(AIR.beta * math.sqrt(
        float(p.dimensionless(K0_SECTION2).l[0]) * float(p.dimensionless(K0_SECTION2).k_b[0])
        / (p.confinement * p.dimensionless(K0_SECTION2).mu)), rel=1e-6)
