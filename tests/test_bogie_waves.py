"""The infinite bogie train: its unit cell is a body with its frames.

Every expected value is computed here from the physics or by a second route: the paper car's
quartic against the eigenvalue route, exact reductions to the paper's car and to a decoupled roll,
the one-car spectrum when no coupler joins the cars, the finite train's spectrum filling the bands
as it grows, the interior rows of a directly assembled train solved by the decaying waves, the
harmonic response of a long train decaying at their rate, and the plant's frequency response.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from hypothesis import given, settings, strategies as st
from test_bogie import as_bogie_train

from trainss import (
    BogieTrainParameters,
    TravellingForce,
    bands,
    dispersion,
    plant,
    preset,
    resonance_speeds,
    resonance_sweep,
    transmission,
    wave_loci,
    wavenumbers,
)
from trainss.cli import main
from trainss.model import assemble, bloch_blocks, coordinate_layout, speed_model
from trainss.waves.dispersion_relation import _dispersion_from_blocks

HS = preset("hs-bogie")  # in the tunnel at 300 km/h, with its dampers
UNDAMPED = dict(c_f=0.0, c_b=0.0, c_yaw_sec=0.0, c_roll_sec=0.0, c_prim_lat=0.0, c_prim_yaw=0.0, c_eta=0.0,
                c_theta=0.0, c_roll_joint=0.0)
STILL = BogieTrainParameters(**UNDAMPED)  # in still air at rest, no damping: real frequencies
NO_COUPLERS = dict(k_eta=0.0, c_eta=0.0, k_theta=0.0, c_theta=0.0, k_roll_joint=0.0, c_roll_joint=0.0)
PAPER_CARS = [preset("sakuma2008-table1-vacuum", k_theta=3.0e7), preset("sakuma2008-table1-air", U=166.0),
              preset("sakuma2008-table2", c_eta=2.0e4, c_theta=1.0e6), preset("sakuma2008-table3")]


def matched(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance of two root sets matched one to one, relative to the largest root."""
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return float(cost[rows, cols].max() / np.abs(b).max())


# ---- the eigenvalue route and the quartic ------------------------------------------------------------
@pytest.mark.parametrize("params", PAPER_CARS, ids=["vacuum", "air 166 m/s", "coupler dampers", "table 3"])
def test_the_eigenvalue_route_gives_the_quartics_waves_on_the_paper_car(params):
    """A 2 x 2 cell through the companion eigenproblem, the MAC assignment and the pairing by character."""
    k = np.linspace(-math.pi, math.pi, 161)
    quartic = dispersion(params, k)
    general = _dispersion_from_blocks(bloch_blocks(params), k, params.car_length, general=True)
    scale = np.abs(quartic.omega).max()
    # a mode's two branches are ordered by Re(omega); where an overdamped pair ties (Re omega = 0 at
    # k = 0) either order is the convention's, and the pair is compared as a set
    real = quartic.omega.real.reshape(k.size, 2, 2)
    tie = np.repeat(np.abs(real[..., 0] - real[..., 1]) < 1e-12 * scale, 2, axis=1)
    order = np.where(tie, np.argsort(np.abs(quartic.omega.reshape(k.size, 2, 2)), -1).reshape(k.size, 4)
                     + np.array([0, 0, 2, 2]), np.arange(4))
    mine = np.where(tie, np.argsort(np.abs(general.omega.reshape(k.size, 2, 2)), -1).reshape(k.size, 4)
                    + np.array([0, 0, 2, 2]), np.arange(4))
    ours, theirs = (np.take_along_axis(d.omega, o, 1) for d, o in ((general, mine), (quartic, order)))
    assert np.abs(ours - theirs).max() <= 1e-12 * scale
    slopes = [np.take_along_axis(d.group_velocity, o, 1) for d, o in ((general, mine), (quartic, order))]
    assert np.abs(slopes[0] - slopes[1]).max() <= 1e-9 * np.abs(quartic.group_velocity).max()
    # the same shapes up to a phase (each route makes a different component real)
    M = bloch_blocks(params).M
    mac = np.abs(np.einsum("nbi,ij,nbj->nb", np.take_along_axis(quartic.shapes, order[..., None], 1).conj(), M,
                           np.take_along_axis(general.shapes, mine[..., None], 1)))
    assert np.abs(mac - 1).max() < 1e-12
    # translational is the general route's lateral, rotational its yaw
    assert general.kind == ("lateral", "lateral", "yaw", "yaw") and quartic.mode.tolist() == general.mode.tolist()


def test_roll_decoupled_at_the_centre_of_gravity_adds_its_own_flat_branch_to_todays_waves():
    """A d = 3 cell (held frames, roll): every height at h_cg leaves the paper's waves and J phi'' + ..."""
    paper = preset("sakuma2008-table2", c_eta=2.0e4, c_theta=1.0e6)
    h = 1.6
    bogie = as_bogie_train(paper, bogies="fixed", cg_height=h, secondary_height=h, secondary_damper_height=h,
                           air_spring_height=h, aero_height=h, coupler_height=h)
    assert bloch_blocks(bogie).size == 3
    k = np.linspace(-math.pi, math.pi, 41)
    cell, reference = dispersion(bogie, k), dispersion(paper, k)
    roll = -1j * np.roots([bogie.body_roll_inertia, 2 * bogie.c_roll_sec, 2 * bogie.k_roll_sec])  # omega = -i s
    for row in range(k.size):
        assert matched(cell.omega[row], np.concatenate([reference.omega[row], roll])) < 1e-12
    lateral = [i for i, kind in enumerate(cell.kind) if kind == "lateral"]
    roll_branches = [i for i in lateral if cell.energy_fraction[0, i, 2] > 0.99]
    np.testing.assert_allclose(cell.group_velocity[:, roll_branches], 0.0, atol=1e-9)


@pytest.mark.parametrize("paper", [preset("sakuma2008-table2", c_eta=2.0e4, c_theta=1.0e6, c_visc=0.02),
                                   preset("sakuma2008-table1-air", U=166.0)], ids=["table 2", "air"])
def test_held_frames_without_roll_are_todays_infinite_train(paper):
    """The exact reduction of tests/test_bogie.py gives today's dispersion, bands, waves and loci."""
    bogie = as_bogie_train(paper, bogies="fixed", roll=False)
    k = np.linspace(-math.pi, math.pi, 81)
    ours, today = dispersion(bogie, k), dispersion(paper, k)
    assert np.abs(ours.omega - today.omega).max() <= 1e-9 * np.abs(today.omega).max()
    assert np.abs(ours.group_velocity - today.group_velocity).max() <= 1e-9 * np.abs(today.group_velocity).max()
    for mine, theirs in zip(bands(bogie).bands, bands(paper).bands):
        for name in ("f_min_hz", "f_max_hz", "cph_min_mps", "cgp_max_mps", "cph_min_backward_mps"):
            assert getattr(mine, name) == pytest.approx(getattr(theirs, name), rel=1e-9), name
        assert mine.kind == theirs.kind
    omega = np.linspace(0.5, 12.0, 24)
    # without k_theta one pair of waves vanishes within a car (z = 0 as round-off, z = inf): not compared
    today = wavenumbers(paper, omega).k
    seen = np.abs(today.imag) < 25
    assert seen.sum() >= 2 * omega.size
    np.testing.assert_allclose(wavenumbers(bogie, omega).k[seen], today[seen], rtol=1e-9)
    loci = [wave_loci(p, 2.0, np.arange(0.0, 300.0, 25.0)) for p in (bogie, paper)]
    assert np.abs(loci[0].omega - loci[1].omega).max() <= 1e-9 * np.abs(loci[1].omega).max()


# ---- the bogie car's own waves -----------------------------------------------------------------------
@pytest.mark.parametrize("changes", [{}, {"roll": False}, {"U": 0.0, "rho_f": 0.0}],
                         ids=["tunnel", "no roll", "still air"])
def test_without_couplers_the_waves_stand_still_at_the_one_car_frequencies(changes):
    """No coupler joins the cars: omega(k) is flat and is the spectrum of one car (ends off).

    (A Jacobs train's bodies share their frames, so its waves propagate without couplers too.)
    """
    params = HS.replace(**NO_COUPLERS, **changes)
    k = np.linspace(-math.pi, math.pi, 25)
    d = dispersion(params, k)
    assert np.abs(d.omega - d.omega[0]).max() <= 1e-12 * np.abs(d.omega).max()
    np.testing.assert_allclose(d.group_velocity, 0.0, atol=1e-9)
    one = speed_model(params.replace(n_cars=1), without="end_terms").eigenvalues([params.U])[0]
    assert matched(1j * d.omega[0], one) < 1e-12
    assert np.ptp(dispersion(HS.replace(**NO_COUPLERS, jacobs=True), [0.0, math.pi]).f_hz, axis=0).max() > 0.01


def test_the_frames_bands_are_flat_and_hold_almost_none_of_the_bodys_energy():
    """Frames touch their neighbours only through the body: their waves barely propagate."""
    found = bands(HS).bands
    assert [b.kind for b in found] == ["lateral", "lateral", "yaw", "bogie lateral", "bogie lateral", "bogie yaw",
                                       "bogie yaw"]
    body, frames = found[:3], found[3:]
    assert all(b.body_energy_fraction > 0.999 for b in body)
    assert all(b.body_energy_fraction < 0.01 for b in frames)
    assert all(math.isclose(sum(b.energy_fractions), 1.0, rel_tol=1e-9) for b in found)
    assert max(b.width_hz / b.f_max_hz for b in frames) < 1e-4 < min(b.width_hz / b.f_max_hz for b in body)
    assert max(b.cgp_max_mps for b in frames) < 1e-2 * min(b.cgp_max_mps for b in body)
    # the sways are the body's lateral and roll together, the yaw its alpha
    for b in body:
        shares = dict(zip(b.coordinates, b.energy_fractions))
        assert (shares["y"] + shares["phi"] > 0.9) if b.kind == "lateral" else shares["alpha"] > 0.9


def _finite_spectrum(params):
    """Undamped natural frequencies (Hz) of the finite train and each mode's kinetic energy per car."""
    mats = assemble(params)
    omega2, shapes = scipy.linalg.eigh(mats.K, mats.M)
    layout = coordinate_layout(params)
    energy = shapes * (mats.M @ shapes)
    per_car = np.array([energy[layout.cell(j)].sum(0) for j in range(params.n_cars)])
    return np.sqrt(omega2) / (2 * math.pi), per_car


@pytest.mark.slow
def test_the_finite_trains_spectrum_fills_the_bands_and_reaches_their_edges():
    """Every natural frequency of an N-car train lies in a band; the edges are approached like 1/N^2."""
    found = bands(STILL).bands
    gaps = []
    for n_cars in (10, 20, 40, 80):
        f_hz, _ = _finite_spectrum(STILL.replace(n_cars=n_cars))
        assert bands(STILL).contains(f_hz, rtol=1e-9).all(), n_cars
        gaps.append([np.abs(f_hz - edge).min() for b in found[:3] for edge in (b.f_min_hz, b.f_max_hz)])
    gaps = np.array(gaps)
    edges = np.array([edge for b in found[:3] for edge in (b.f_min_hz, b.f_max_hz)])
    # an edge a finite train has exactly (k = 0: the couplers unstretched; a yaw at k = pi stretches none)
    exact = gaps[0] < 1e-10 * edges
    assert exact.sum() == 3 and np.all(gaps[:, exact] < 1e-10 * edges[exact])
    # the others: the modes of k = n pi / N close in on the edge like (pi / N)^2
    ratio = gaps[-2, ~exact] / gaps[-1, ~exact]
    assert np.all((3.8 < ratio) & (ratio < 4.2)), ratio


@pytest.mark.slow
def test_a_jacobs_trains_frequencies_outside_the_bands_are_its_end_modes():
    """The end bodies of a Jacobs train rest on unshared frames: their modes lie outside the bands."""
    params = STILL.replace(jacobs=True, n_cars=80)
    f_hz, per_car = _finite_spectrum(params)
    inside = bands(params).contains(f_hz, rtol=1e-9)
    at_ends = (per_car[:10].sum(0) + per_car[-10:].sum(0)) / per_car.sum(0)
    assert (~inside).sum() == 6  # a lateral pair, a sway pair and a frame pair, one of each at either end
    assert np.all(at_ends[~inside] > 0.8)
    assert np.all(at_ends[~inside & (f_hz < 10.0)] > 0.99)  # the frames' end modes lie just off their band
    body_modes = inside & (f_hz < 10.0)  # the frames' flat bands hold clusters of near-equal frequencies
    assert np.all(at_ends[body_modes] < 0.75)


def _interior_residual(params, omega: float, k: complex) -> float:
    """Smallest singular value, relative, of the interior rows of a directly assembled train on the wave.

    q_j = Q z^j with z = e^{-ik}: car 4 of 7 reaches cars 3, 4 and 5, so its rows times
    (z^-1, 1, z) Q must vanish for some Q: the check does not go through the Bloch blocks.
    """
    seven = params.replace(n_cars=7)
    mats = assemble(seven, without="end_terms")
    D = mats.K - omega**2 * mats.M + 1j * omega * mats.C
    layout = coordinate_layout(seven)
    rows = layout.cell(3)
    z = np.exp(-1j * k)
    reduced = sum(D[np.ix_(rows, layout.cell(car))] * z ** (car - 3) for car in (2, 3, 4))
    singular = np.linalg.svd(reduced, compute_uv=False)
    return float(singular[-1] / (np.linalg.norm(D[rows], 2) * max(abs(z), 1 / abs(z))))


@pytest.mark.parametrize("changes", [{}, {"jacobs": True}, {"roll": False}, {"c_roll_joint": 2.0e4}],
                         ids=["conventional", "jacobs", "no roll", "roll joint"])
def test_a_decaying_wave_solves_the_interior_rows_of_a_bogie_train(changes):
    params = HS.replace(**changes)
    body = 2 if changes.get("roll") is False else 3
    omega = 2 * math.pi * np.array([0.3, 0.76, 1.3, 5.0, 22.35, 60.0])
    w = wavenumbers(params, omega)
    assert w.k.shape == (omega.size, 2 * body)
    checked = 0
    for row, frequency in enumerate(omega):
        for k in w.k[row][np.abs(w.k[row].imag) < 25]:  # a wave that a train's length still sees
            assert _interior_residual(params, frequency, k) < 1e-11
            checked += 1
    assert checked >= 4 * omega.size  # at least two waves each way at every frequency


def test_a_long_bogie_trains_response_decays_at_the_evanescent_rate_outside_the_bands():
    """Behind a harmonic force on car 1, outside the pass bands, each car sees e^{Im k} of the one ahead."""
    params = HS.replace(n_cars=40)
    f_hz = np.array([0.3, 0.5, 2.0, 5.0, 10.0, 40.0])
    assert not bands(params).contains(f_hz).any()
    omega = 2 * math.pi * f_hz
    decay = transmission(params, omega).decay_db_per_car(10, 30)
    waves = wavenumbers(params, omega)
    np.testing.assert_allclose(decay, waves.attenuation_toward_tail_db_per_car, rtol=1e-4)
    # with flow, toward the head the waves decay at another rate (a force on the tail would see it)
    assert np.max(np.abs(waves.attenuation_toward_head_db_per_car - decay) / decay) > 5e-3


def test_transmission_of_a_bogie_train_is_its_plants_frequency_response_and_the_exact_solve():
    params = HS.replace(n_cars=4)
    omega = np.linspace(0.5, 40.0, 30)
    t = transmission(params, omega)
    last = int(coordinate_layout(params).y[-1])
    response = control.frequency_response(plant(params)["y[4]", "Fy[1]"], omega).complex.ravel()
    # the state-space route keeps fewer digits beside the stiff frames (1e-9 at the peaks, 1e-7 at 40 Hz)
    np.testing.assert_allclose(t.response[:, last], response, rtol=1e-6)
    assert t.n_cars == 4 and t.car_amplitude.shape == (omega.size, 4)
    # the harmonic solve itself is exact to round-off: against 40 digits
    mpmath = pytest.importorskip("mpmath")
    mats = assemble(params)
    for row in (3, 15, 29):
        w = omega[row]
        with mpmath.workdps(40):
            exact = complex(mpmath.lu_solve(mpmath.matrix((mats.K - w * w * mats.M + 1j * w * mats.C).tolist()),
                                            mpmath.matrix(mats.B[:, 0].tolist()))[last])
        assert abs(t.response[row, last] - exact) < 1e-14 * abs(exact)


def test_transmission_from_the_tail_of_a_bogie_train_mirrors_the_head_at_rest():
    """At rest the train is symmetric under j -> N + 1 - j, zeta -> -zeta: yaw reverses, sway and roll do not."""
    params = HS.replace(n_cars=5, U=0.0)
    omega = 2 * math.pi * np.array([0.5, 0.75, 1.1, 1.4, 22.3])
    head, tail = transmission(params, omega), transmission(params, omega, car=5)
    layout = coordinate_layout(params)
    for name, sign in (("y", 1.0), ("alpha", -1.0), ("phi", 1.0)):
        index = getattr(layout, name)
        mirrored = sign * head.response[:, index[::-1]]
        np.testing.assert_allclose(tail.response[:, index], mirrored, rtol=1e-9, atol=1e-12 * np.abs(mirrored).max())
    assert tail.car == 5 and np.all(tail.gain > head.gain)  # the force now acts on the car whose y is read


def test_a_travelling_forces_resonance_is_where_its_line_meets_a_branch():
    """omega_E = 2 pi V_E / lambda_E on a branch at k_E: the force is a free wave there (det D = 0)."""
    params = HS.replace(U=0.0, rho_f=0.0, **UNDAMPED)
    wavelength = 40.0
    cs = resonance_speeds(params, [wavelength])
    speeds = cs.speeds[0][np.isfinite(cs.speeds[0])]
    assert speeds.size == 7  # one per mode of the cell
    blocks = bloch_blocks(params)
    for speed in speeds:
        D = blocks.dynamic_stiffness(2 * math.pi * speed / wavelength, cs.wavenumber[0])[0]
        singular = np.linalg.svd(D, compute_uv=False)
        assert singular[-1] < 1e-12 * singular[0]
    # a lightly damped 20-car train's steady state peaks next to the body's first critical speed
    light = HS.replace(n_cars=20, c_f=2.0e3, c_b=2.0e3, c_yaw_sec=2.0e4)
    first = resonance_speeds(light, [wavelength]).speeds[0, 0]
    sweep = resonance_sweep(light, TravellingForce(wavelength=wavelength), np.linspace(15.0, 70.0, 111), car=10)
    assert sweep.peak_speed == pytest.approx(first, rel=0.01)
    assert sweep.resonance_speeds[0] == first


def test_the_infinite_trains_divergence_is_where_its_stiffness_loses_definiteness():
    """At k = pi the Munk moment wins over the yaw stiffness: det K(pi, U) = 0, a static loss."""
    loci = wave_loci(HS, math.pi, np.arange(0.0, 401.0, 10.0))
    assert [o.type for o in loci.onsets] == ["divergence"]
    at_rest, moving = bloch_blocks(HS.replace(U=0.0)), bloch_blocks(HS.replace(U=1.0))
    K0, K2 = at_rest.stiffness(math.pi)[0], moving.stiffness(math.pi)[0] - at_rest.stiffness(math.pi)[0]
    speed2 = scipy.linalg.eigvals(K0, -K2)
    speed2 = speed2[np.isfinite(speed2) & (np.abs(speed2.imag) < 1e-9 * np.abs(speed2)) & (speed2.real > 0)].real
    assert loci.onsets[0].U_mps == pytest.approx(math.sqrt(speed2.min()), rel=1e-8)


def _log_uniform(low: float, high: float):
    return st.floats(math.log10(low), math.log10(high)).map(lambda e: 10.0 ** e)


def _or_zero(strategy):
    return st.one_of(st.just(0.0), strategy)


bogie_trains = st.builds(
    lambda **changes: HS.replace(**changes), k_f=_or_zero(_log_uniform(1e4, 1e7)), k_b=_log_uniform(1e4, 1e7),
    c_f=_or_zero(_log_uniform(1e2, 1e6)), c_b=_or_zero(_log_uniform(1e2, 1e6)), k_eta=_or_zero(_log_uniform(1e2, 1e7)),
    c_eta=_or_zero(_log_uniform(1e2, 1e5)), k_theta=_or_zero(_log_uniform(1e4, 1e9)),
    c_theta=_or_zero(_log_uniform(1e2, 1e6)), k_yaw_sec=_or_zero(_log_uniform(1e4, 1e7)),
    c_yaw_sec=_or_zero(_log_uniform(1e3, 1e7)), k_roll_sec=_or_zero(_log_uniform(1e5, 1e7)),
    k_roll_joint=_or_zero(_log_uniform(1e3, 1e7)), U=_or_zero(_log_uniform(1.0, 500.0)), jacobs=st.booleans(),
    roll=st.booleans(), bogies=st.sampled_from(["free", "fixed"]))


@pytest.mark.slow
@settings(max_examples=10, deadline=None)
@given(train=bogie_trains)
def test_the_bands_and_waves_of_any_legal_bogie_train_are_numbers(train):
    """No NaN: every band edge and velocity is finite, every attenuation a number (inf: within one car)."""
    found = bands(train).bands
    assert len(found) == bloch_blocks(train).size
    for band in found:
        values = [v for v in band.to_dict().values() if isinstance(v, float)]
        assert all(math.isfinite(v) for v in values), band
    assert not np.isnan(wavenumbers(train, [1.0, 30.0, 300.0]).attenuation_db_per_car).any()


# ---- dimensionless matrices ----------------------------------------------------------------------------
def test_dimensionless_bogie_matrices_keep_the_eigenvalues_in_time_tau():
    params = HS.replace(n_cars=3)
    groups = params.dimensionless()
    reference = speed_model(params).eigenvalues([params.U])[0]
    mats = assemble(params, dimensionless=True)
    A = np.block([[np.zeros_like(mats.M), np.eye(len(mats.M))],
                  [-np.linalg.solve(mats.M, mats.K), -np.linalg.solve(mats.M, mats.C)]])
    assert matched(scipy.linalg.eigvals(A) * groups.time_scale, reference) < 1e-12
    # the force Fy acts at h_a: its dimensionless roll moment arm is (h_a - h_cg) / a
    layout = coordinate_layout(params)
    assert mats.B[layout.phi[0], 0] == pytest.approx((params.aero_height - params.cg_height) / params.radius)
    assert mats.B[layout.y[0], 0] == pytest.approx(1.0) and mats.B[layout.alpha[0], 1] == pytest.approx(1.0)


def test_dimensionless_matrices_of_the_reduced_bogie_car_are_part_2s():
    paper = preset("sakuma2008-table2", n_cars=3, c_eta=1.0e4, c_theta=2.0e5)
    bogie = as_bogie_train(paper, bogies="fixed", roll=False)
    groups = paper.dimensionless()
    ours, theirs = assemble(bogie, dimensionless=groups), assemble(paper, dimensionless=groups)
    for name in ("M", "C", "K", "B"):
        reference = np.asarray(getattr(theirs, name))
        assert np.abs(np.asarray(getattr(ours, name)) - reference).max() <= 1e-12 * np.abs(reference).max(), name
    blocks = bloch_blocks(bogie, dimensionless=groups)
    np.testing.assert_allclose(blocks.K_plus, bloch_blocks(paper, dimensionless=groups).K_plus, rtol=1e-12)


# ---- the command line and the plots ---------------------------------------------------------------------
@pytest.mark.slow
def test_cli_bands_of_the_bogie_train(capsys):
    assert main(["bands", "--preset", "hs-bogie", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["bands"]
    assert [b["mode"] for b in out] == list(range(1, 8))
    assert out[3]["kind"] == "bogie lateral" and out[3]["body_energy_fraction"] < 0.01
    assert sum(out[0]["energy_fractions"].values()) == pytest.approx(1.0)
    assert set(out[0]["energy_fractions"]) == {"y", "alpha", "phi", "y_b[front]", "psi_b[front]", "y_b[rear]",
                                              "psi_b[rear]"}
    assert main(["bands", "--preset", "hs-bogie"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 8 and "in body" in lines[0] and lines[4].split()[1:3] == ["bogie", "lateral"]


def test_the_bogie_trains_waves_plot_every_branch():
    import matplotlib

    matplotlib.use("Agg")
    d = dispersion(HS, np.linspace(-math.pi, math.pi, 21))
    cplt = d.plot()
    assert cplt.axes.shape == (3, 1) and len(cplt.lines[0, 0]) == 14
    loci = wave_loci(HS, 1.0, [0.0, 50.0, 100.0])
    assert len(loci.plot().lines[0, 0]) == 14
    ds = d.to_xarray()
    assert ds.sizes["branch"] == 14 and ds["energy_fraction"].sum("coordinate").values == pytest.approx(1.0)
    assert transmission(HS.replace(n_cars=3), [1.0, 2.0]).plot().axes.shape == (2, 1)
