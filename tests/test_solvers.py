"""Tests of trainss.solvers: banded harmonic solves, shift-invert eigenvalues, Newmark and sinusoidal integration."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.linalg

from trainss import TravellingForce, dispersion, modes, plant, preset, simulate
from trainss.model import assemble, bloch_blocks
from trainss.response import BANDED_SIMULATION_CARS
from trainss.solvers import (
    DENSE_MAX_DOF,
    dynamic_stiffness,
    eigenvalues_near,
    harmonic_response,
    integrate,
    integrate_sinusoidal,
)


def _air_train(n_cars: int):
    """Table 2 in air with every end term and coupler damper switched on."""
    return preset("sakuma2008-table2", n_cars=n_cars, f_t=0.5, f_n=0.7, C_b=0.157, C_D=0.05,
                  c_eta=2.0e4, c_theta=1.0e5)


def _relative_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(a - b, axis=-1) / np.linalg.norm(b, axis=-1)))


# ---- harmonic_response ----------------------------------------------------------------------
@pytest.mark.parametrize("sparse", [True, False])
@pytest.mark.slow
def test_banded_equals_dense_in_air_with_dampers_and_end_terms(sparse):
    params = _air_train(50)
    mats = assemble(params, sparse=sparse)
    assert 2 * params.n_cars > DENSE_MAX_DOF  # the banded path is the one under test
    omega = np.linspace(0.0, 40.0, 61)
    rng = np.random.default_rng(1)
    forces = rng.standard_normal((omega.size, 100)) + 1j * rng.standard_normal((omega.size, 100))
    Z = np.array([dynamic_stiffness(mats, w) for w in omega])
    dense = np.linalg.solve(Z, forces[..., None])[..., 0]
    assert _relative_error(harmonic_response(mats, omega, forces), dense) < 1e-10
    shared = np.exp(-1j * 0.4 * np.arange(100))
    dense_shared = np.linalg.solve(Z, np.broadcast_to(shared, forces.shape)[..., None])[..., 0]
    assert _relative_error(harmonic_response(mats, omega, shared), dense_shared) < 1e-10


def test_static_limit_of_a_uniform_push():
    """omega = 0 and the same force on every car: couplers stay unstretched, y = F / (k_f + k_b)."""
    params = preset("sakuma2008-table1-vacuum", n_cars=40)
    force = 1.0e3
    q = harmonic_response(assemble(params, sparse=True), [0.0], np.tile([force, 0.0], 40))[0]
    np.testing.assert_allclose(q[0::2].real, force / (params.k_f + params.k_b), rtol=1e-12)
    np.testing.assert_allclose(q[1::2], 0.0, atol=1e-14)


def test_reciprocity_without_flow():
    """M, C, K symmetric (no flow): the receptance is symmetric, q_i(f_j) = q_j(f_i)."""
    params = preset("sakuma2008-table1-vacuum", n_cars=30, c_f=5.0e4, c_b=3.0e4, c_eta=1.0e4)
    mats = assemble(params, sparse=True)
    omega = np.array([2.0, 4.4, 9.0])
    i, j = 3, 48
    q_from_i = harmonic_response(mats, omega, np.eye(60)[i])
    q_from_j = harmonic_response(mats, omega, np.eye(60)[j])
    np.testing.assert_allclose(q_from_i[:, j], q_from_j[:, i], rtol=1e-10)


def test_power_balance_with_support_dampers():
    """Mean input power 1/2 Re(conj(f) . i omega q) equals the mean damper dissipation."""
    params = preset("sakuma2008-table1-vacuum", n_cars=25, c_f=7.66e4, c_b=7.66e4, c_theta=2.0e5)
    mats = assemble(params, sparse=True)
    omega = np.linspace(1.0, 12.0, 23)
    forces = np.exp(-1j * 0.9 * np.arange(50))
    q = harmonic_response(mats, omega, forces)
    qdot = 1j * omega[:, None] * q
    power_in = 0.5 * np.real(np.conj(forces) @ qdot.T)
    dissipated = 0.5 * np.real(np.einsum("wi,ij,wj->w", np.conj(qdot), mats.C.toarray(), qdot))
    np.testing.assert_allclose(power_in, dissipated, rtol=1e-9)


def test_small_trains_take_the_dense_path_with_the_same_answer():
    params = _air_train(3)
    mats = assemble(params)
    omega = np.linspace(0.5, 30.0, 7)
    expected = np.array([np.linalg.solve(dynamic_stiffness(mats, w), np.ones(6)) for w in omega])
    assert _relative_error(harmonic_response(mats, omega, np.ones(6)), expected) < 1e-12


@pytest.mark.parametrize("omega, forces, match", [
    ([1.0, np.nan], np.ones(40), "omega"),
    ([[1.0, 2.0]], np.ones(40), "omega"),
    ([1.0, 2.0], np.ones(39), "forces"),
    ([1.0, 2.0], np.ones((3, 40)), "forces"),
])
def test_harmonic_bad_input(omega, forces, match):
    mats = assemble(preset("sakuma2008-table2", n_cars=20), sparse=True)
    with pytest.raises(ValueError, match=match):
        harmonic_response(mats, omega, forces)


def test_singular_dynamic_stiffness_is_reported():
    """A train on no supports moves as a rigid body at omega = 0."""
    mats = assemble(preset("sakuma2008-table1-vacuum", n_cars=20, k_f=0.0, k_b=0.0), sparse=True)
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        harmonic_response(mats, [1.0, 0.0], np.ones(40))


# ---- eigenvalues_near -----------------------------------------------------------------------
def test_shift_invert_equals_dense_eigenvalues():
    """30 cars in air: the 8 eigenvalues nearest 1 Hz, against trainss.modes (dense QR)."""
    params = _air_train(30)
    sigma = -2.0 + 2j * np.pi * 1.0
    near = eigenvalues_near(assemble(params, sparse=True), sigma, count=8)
    every = modes(params).eigenvalues
    every = np.concatenate([every, every.conj()])
    expected = every[np.argsort(np.abs(every - sigma))[:8]]
    np.testing.assert_allclose(near, expected, rtol=1e-10)


def test_mode_shapes_satisfy_the_pencil():
    mats = assemble(_air_train(40), sparse=True)
    eigs, shapes = eigenvalues_near(mats, -3.0 + 7.0j, count=4, vectors=True)
    assert eigs.shape == (4,) and shapes.shape[1] == 4  # four pairs checked, not an empty zip
    for s, v in zip(eigs, shapes.T):
        residual = (s * s * mats.M + s * mats.C + mats.K) @ v
        assert np.linalg.norm(residual) < 1e-9 * np.linalg.norm(mats.K.toarray(), 2)


def _bloch_eigenvalues(blocks, k: float) -> np.ndarray:
    """s(k) of the infinite train: det(s^2 M + s C(k) + K(k)) = 0.

    As the eigenvalues of the first-order matrix with M^-1 applied: the pencil's entries, 1 against
    K ~ 5e7, would cost QZ some 1e-9 of relative accuracy.
    """
    inv_m = np.linalg.inv(blocks.M)
    return np.linalg.eigvals(np.block([[np.zeros((2, 2)), np.eye(2)],
                                       [-inv_m @ blocks.stiffness([k])[0], -inv_m @ blocks.damping([k])[0]]]))


@pytest.mark.slow
def test_long_train_in_vacuum_has_exactly_the_bloch_frequencies():
    """With k_theta = 0 a free end is a mirror (the ghost coupler is unstretched), so the N-car
    train's modes are standing Bloch waves at k = m pi / N exactly."""
    params = preset("sakuma2008-table1-vacuum", n_cars=400)
    near = eigenvalues_near(assemble(params, sparse=True), 2j * np.pi * 0.70, count=12)
    blocks = bloch_blocks(params)
    bloch = np.concatenate([_bloch_eigenvalues(blocks, m * np.pi / 400) for m in range(400)])
    nearest = np.array([bloch[np.argmin(np.abs(bloch - s))] for s in near])
    np.testing.assert_allclose(near, nearest, rtol=1e-10)
    waves = 1j * dispersion(params, np.arange(400) * np.pi / 400).omega.ravel()  # s = i omega
    np.testing.assert_allclose(near, [waves[np.argmin(np.abs(waves - s))] for s in near], rtol=1e-10)
    assert np.all((near.imag / (2 * np.pi) > 0.6923) & (near.imag / (2 * np.pi) < 0.7114))


def _bloch_root_gap(blocks, s: complex) -> float:
    """log|z_3| - log|z_2| of the four roots z = e^{-ik} of D(s, k) = 0, sorted by modulus."""
    A0 = s * s * blocks.M + s * blocks.C + blocks.K_0
    zero, eye = np.zeros((2, 2)), np.eye(2)
    z = scipy.linalg.eigvals(np.block([[zero, eye], [-(blocks.K_minus + s * blocks.C_minus), -A0]]),
                             np.block([[eye, zero], [zero, blocks.K_plus + s * blocks.C_plus]]))
    log_mod = np.sort(np.log(np.abs(z)))
    return float(log_mod[2] - log_mod[1])


@pytest.mark.slow
@pytest.mark.parametrize("branch", [0, 1])
def test_long_train_in_air_tends_to_the_infinite_train(branch):
    """In air the flow breaks k -> -k symmetry, so the N -> infinity limit of the finite-train
    spectrum is where the two middle Bloch roots have equal modulus, |z_2| = |z_3| (not
    |z| = 1): the gap closes like 1/N."""
    params = preset("sakuma2008-table2")
    blocks = bloch_blocks(params)
    bloch = _bloch_eigenvalues(blocks, np.pi / 2)
    sigma = np.sort_complex(bloch[bloch.imag > 0])[branch]
    gaps = []
    for n_cars in (50, 200, 800):
        near = eigenvalues_near(assemble(params.replace(n_cars=n_cars), sparse=True), sigma, count=4)
        gaps.append(max(_bloch_root_gap(blocks, s) for s in near))
    assert gaps[1] < gaps[0] / 2.5 and gaps[2] < gaps[1] / 2.5
    assert gaps[2] < 1e-3


@pytest.mark.parametrize("kwargs, match", [
    (dict(sigma=np.inf), "sigma"),
    (dict(sigma=1j, count=0), "count"),
    (dict(sigma=1j, count=400), "count"),
    (dict(sigma=1j, count=2.5), "count"),
    (dict(sigma=1j, tol=-1.0), "tol"),
])
def test_eigenvalues_near_bad_input(kwargs, match):
    mats = assemble(preset("sakuma2008-table2", n_cars=50), sparse=True)
    with pytest.raises(ValueError, match=match):
        eigenvalues_near(mats, **kwargs)


# ---- integrate ------------------------------------------------------------------------------
def test_newmark_converges_at_second_order_to_the_exact_response():
    """Against control.forced_response (exact for a force linear between samples) on 3 cars."""
    params = _air_train(3)
    coarse = np.linspace(0.0, 4.0, 81)
    drive = np.zeros((coarse.size, 6))
    drive[:, 0] = 1.0e4 * np.sin(2 * np.pi * 0.8 * coarse)
    drive[:, 5] = 3.0e4 * np.cos(2 * np.pi * 1.3 * coarse) * (coarse < 2.0)

    def on(refine: int):
        timepts = np.linspace(0.0, 4.0, 80 * refine + 1)
        forces = np.column_stack([np.interp(timepts, coarse, d) for d in drive.T])
        return timepts, forces

    timepts, forces = on(64)
    exact = control.forced_response(plant(params), timepts, forces.T).outputs.T[::64]
    mats = assemble(params, sparse=True)
    errors = []
    for refine in (4, 8, 16):
        timepts, forces = on(refine)
        q = integrate(mats, forces, timepts).q[::refine]
        errors.append(np.max(np.abs(q - exact)) / np.max(np.abs(exact)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.1)
    assert errors[-1] < 1e-3


def test_newmark_keeps_the_energy_of_an_undamped_train():
    """Trapezoidal rule, undamped symmetric system: 1/2 v'Mv + 1/2 q'Kq is conserved exactly."""
    params = preset("sakuma2008-table1-vacuum", n_cars=100, k_theta=3.0e7)
    mats = assemble(params, sparse=True)
    q0 = np.zeros(200)
    q0[0], q0[101] = 0.01, 0.002
    traj = integrate(mats, None, np.linspace(0.0, 20.0, 2001), q0=q0)
    energy = 0.5 * (np.einsum("ti,ti->t", traj.qdot, (mats.M @ traj.qdot.T).T)
                    + np.einsum("ti,ti->t", traj.q, (mats.K @ traj.q.T).T))
    np.testing.assert_allclose(energy, energy[0], rtol=1e-11)
    assert np.max(np.abs(traj.q[:, 100:])) > 1e-4  # the wave reached the middle of the train


def test_dense_and_sparse_matrices_integrate_alike():
    params = _air_train(12)
    timepts = np.linspace(0.0, 2.0, 201)
    forces = np.outer(np.sin(3.0 * timepts), np.ones(24))
    a = integrate(assemble(params), forces, timepts, qdot0=np.full(24, 0.01))
    b = integrate(assemble(params, sparse=True), forces, timepts, qdot0=np.full(24, 0.01))
    np.testing.assert_allclose(a.q, b.q, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(a.qdot, b.qdot, rtol=1e-12, atol=1e-15)


def test_force_function_and_thinning_match_the_full_record():
    params = _air_train(20)
    mats = assemble(params, sparse=True)
    timepts = np.linspace(0.0, 3.0, 301)
    pattern = np.cos(0.3 * np.arange(40))

    def forces(t: float) -> np.ndarray:
        return 1.0e3 * np.sin(4.0 * t) * pattern

    full = integrate(mats, np.array([forces(t) for t in timepts]), timepts)
    thinned = integrate(mats, forces, timepts, every=7)
    np.testing.assert_array_equal(thinned.timepts, timepts[::7])
    np.testing.assert_allclose(thinned.q, full.q[::7], rtol=0, atol=1e-15)
    np.testing.assert_allclose(thinned.qdot, full.qdot[::7], rtol=0, atol=1e-15)


@pytest.mark.parametrize("forces, timepts, kwargs, match", [
    (None, [0.0, 0.1, 0.2], {"every": 0}, "every"),
    (lambda t: np.ones(3), [0.0, 0.1, 0.2], {}, "forces"),
    (None, [0.0, 0.1, 0.3], {}, "equally spaced"),
    (None, [0.0, -0.1, -0.2], {}, "increasing"),
    (None, [0.0], {}, "timepts"),
    (np.ones((3, 5)), [0.0, 0.1, 0.2], {}, "forces"),
    (None, [0.0, 0.1, 0.2], {"q0": np.ones(5)}, "q0"),
    (None, [0.0, 0.1, 0.2], {"qdot0": np.full(20, np.nan)}, "qdot0"),
])
def test_integrate_bad_input(forces, timepts, kwargs, match):
    mats = assemble(preset("sakuma2008-table2", n_cars=10), sparse=True)
    with pytest.raises(ValueError, match=match):
        integrate(mats, forces, timepts, **kwargs)


@pytest.mark.slow
def test_simulate_takes_the_banded_path_for_long_trains_with_the_same_result():
    """120 cars: simulate's "exact" steps solvers.integrate; Part 2's RK4 (4th order) is the check."""
    params = preset("sakuma2008-table2", n_cars=120)
    assert params.n_cars > BANDED_SIMULATION_CARS
    timepts = np.linspace(0.5, 2.5, 101)
    force = TravellingForce(wavelength=30.0)
    banded = simulate(params, force, timepts)
    rk4 = simulate(params, force, timepts, method="rk4")
    assert banded.states.shape == rk4.states.shape == (480, 101)
    assert np.max(np.abs(banded.states - rk4.states)) < 1e-4 * np.max(np.abs(rk4.states))


# ---- integrate_sinusoidal ------------------------------------------------------------------
def _oscillator_from(t0: float, omega: float, timepts: np.ndarray) -> np.ndarray:
    """x'' + 0.4 x' + 4 x = cos(omega t) switched on at t0, from rest, by scipy's adaptive RK."""
    import scipy.integrate

    def rate(t, x):
        return [x[1], (math.cos(omega * t) if t >= t0 else 0.0) - 0.4 * x[1] - 4.0 * x[0]]

    late = timepts[timepts >= t0]
    sol = scipy.integrate.solve_ivp(rate, (t0, timepts[-1]), [0.0, 0.0], t_eval=late, rtol=1e-12, atol=1e-14)
    return np.concatenate([np.zeros(timepts.size - late.size), sol.y[0]])


def test_sinusoidal_integration_exact_and_rk4_agree_with_an_adaptive_solver():
    A, B = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0, 0.0], [1.0, 1.0]])
    timepts = np.linspace(0.0, 6.0, 61)
    # input 1 starts at t = 1.3 (between output times), input 2 never gets a phasor
    phasors, starts = np.array([1.0, 0.0]), np.array([1.3, 0.0])
    reference = np.array([_oscillator_from(1.3, w, timepts) for w in (1.0, 3.0)])
    exact = integrate_sinusoidal(A, B, phasors, [1.0, 3.0], timepts, starts=starts)
    np.testing.assert_allclose(exact[:, 0], reference, rtol=0, atol=1e-9)
    errors = [np.abs(integrate_sinusoidal(A, B, phasors, [1.0, 3.0], timepts, starts=starts, method="rk4",
                                          dt=dt)[:, 0] - reference).max() for dt in (0.05, 0.025)]
    assert errors[0] < 1e-5 and 12 < errors[0] / errors[1] < 20  # fourth order: 16x per halving


@pytest.mark.parametrize("kwargs, match", [
    (dict(method="euler"), "method"),
    (dict(method="rk4"), "needs dt"),
    (dict(timepts=[0.0, 0.1, 0.3]), "equally spaced"),
    (dict(timepts=[-0.1, 0.0]), "timepts"),
    (dict(phasors=[1.0, 2.0]), "phasors"),
    (dict(starts=[-1.0]), "starts"),
    (dict(A=np.ones((2, 3))), "square"),
])
def test_sinusoidal_integration_bad_input(kwargs, match):
    args = dict(A=-np.eye(2), B=np.ones((2, 1)), phasors=[1.0], omega=[1.0], timepts=[0.0, 0.1])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        integrate_sinusoidal(args.pop("A"), args.pop("B"), args.pop("phasors"), args.pop("omega"),
                             args.pop("timepts"), **args)
