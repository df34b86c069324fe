"""The bogie vehicle (BogieTrainParameters): exact reductions, closed forms and identities.

Every expected value is computed here from the physics (docs/model.md, The bogie vehicle), not
read off the code: the paper's car for the exact reduction, the two-degree-of-freedom sway
frequencies, base excitation through a spring, the wheelbase filter, the accelerometer's
specific force, and the secondary damper that velocity feedback of the actuators makes.
"""

import math

import casadi
import control
import numpy as np
import pytest
import scipy.optimize

from trainss import (
    BogieTrainParameters,
    BuffetingForce,
    InputError,
    TrainParameters,
    TravellingForce,
    eigen_loci,
    first_onset,
    lti_response,
    modes,
    onsets,
    plant,
    preset,
    simulate,
    speed_model,
    stability_map,
    steady_state,
)
from trainss.model import assemble, bloch_blocks, coordinate_layout, force_input, track_input

TUNNEL = dict(rho_f=1.23, tunnel_radius_ratio=2.24, C_N=0.00644, C_T=0.01288, C_b=0.157, f_t=0.8)
COEFFICIENTS = ("M", "C0", "C1", "K0", "K1", "K2")


def as_bogie_train(paper: TrainParameters, **changes) -> BogieTrainParameters:
    """The paper's car as a bogie vehicle: its cylinder's mass and inertia, no secondary yaw elements."""
    half = paper.per_car("car_length") / 2
    mass = 2 * half * paper.mass_per_length
    yaw = mass * (paper.radius**2 / 4 + half**2 / 3)
    fields = dict(paper.to_dict(), body_mass=tuple(mass), body_yaw_inertia=tuple(yaw), k_yaw_sec=0.0,
                  c_yaw_sec=0.0)
    return BogieTrainParameters(**dict(fields, **changes))


def relative(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def spectrum_distance(a, b) -> float:
    """Largest distance between two spectra matched one to one (repeated eigenvalues do not sort stably)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return float(cost[rows, cols].max() / np.abs(b).max())


def dense(X) -> np.ndarray:
    return np.asarray(X.toarray() if hasattr(X, "toarray") else X, dtype=float)


def paper_trains():
    three = preset("sakuma2008-table2", n_cars=3, car_length=(24.0, 25.0, 26.5), c_eta=1.0e4, c_theta=2.0e5,
                   k_f=(3.0e5, 3.53e5, 4.0e5), C_D=0.1, c_visc=0.02)
    return [preset("sakuma2008-table2", n_cars=1), three]


# ---- the exact reduction to the paper's car ------------------------------------------------------
@pytest.mark.parametrize("paper", paper_trains(), ids=["1 car", "3 cars"])
def test_held_bogies_without_roll_are_the_paper_car(paper):
    """bogies="fixed", roll=False deletes every coordinate but (y, alpha): the paper's matrices exactly."""
    bogie = as_bogie_train(paper, bogies="fixed", roll=False)
    assert coordinate_layout(bogie).names == coordinate_layout(paper).names
    reduced, reference = speed_model(bogie), speed_model(paper)
    for name in COEFFICIENTS:
        scale = max(np.abs(getattr(reference, name)).max(), 1e-300)
        assert np.abs(getattr(reduced, name) - getattr(reference, name)).max() <= 1e-12 * scale, name
    assert spectrum_distance(reduced.eigenvalues([paper.U])[0], reference.eigenvalues([paper.U])[0]) < 1e-12
    force = TravellingForce(wavelength=31.0)
    speeds = [20.0, 55.0, 90.0]
    assert relative(steady_state(bogie, force, speeds).q_hat, steady_state(paper, force, speeds).q_hat) < 1e-12
    # buffeting RMS of the floor and the strokes through the plant (the roll-free floor is the body line)
    field = BuffetingForce()
    rms = [lti_response(plant(p, ("comfort", "strokes")), p, field).rms for p in (bogie, paper)]
    assert relative(rms[0], rms[1]) < 1e-9


@pytest.mark.parametrize("paper", paper_trains(), ids=["1 car", "3 cars"])
def test_every_height_at_the_centre_of_gravity_decouples_roll_exactly(paper):
    h = 1.6
    heights = dict(cg_height=h, secondary_height=h, secondary_damper_height=h, air_spring_height=h, aero_height=h,
                   coupler_height=h)
    bogie = as_bogie_train(paper, bogies="fixed", **heights)
    layout = coordinate_layout(bogie)
    lateral = np.sort(np.concatenate([layout.y, layout.alpha]))
    model, reference = speed_model(bogie), speed_model(paper)
    for name in COEFFICIENTS:
        X = getattr(model, name)
        assert not np.any(X[np.ix_(lateral, layout.phi)]) and not np.any(X[np.ix_(layout.phi, lateral)])
        scale = max(np.abs(getattr(reference, name)).max(), 1e-300)
        assert np.abs(X[np.ix_(lateral, lateral)] - getattr(reference, name)).max() <= 1e-12 * scale
    # the roll of each body: J phi'' + 2 c_roll phi' + 2 k_roll phi = 0 (no pendulum term: h_sz = h_cg)
    roll = np.roots([bogie.body_roll_inertia, 2 * bogie.c_roll_sec, 2 * bogie.k_roll_sec])
    expected = np.concatenate([reference.eigenvalues([paper.U])[0], np.tile(roll, paper.n_cars)])
    assert spectrum_distance(model.eigenvalues([paper.U])[0], expected) < 1e-12


# ---- closed forms ----------------------------------------------------------------------------------
def test_sway_frequencies_of_a_body_on_its_secondary_equal_the_two_dof_closed_form():
    car = preset("hs-bogie", n_cars=1, bogies="fixed", rho_f=0.0, U=0.0, c_f=0.0, c_b=0.0, c_yaw_sec=0.0,
                 c_roll_sec=0.0)
    m, J_x, J_z = car.body_mass, car.body_roll_inertia, car.body_yaw_inertia
    K_y = car.k_f + car.k_b
    e = car.cg_height - car.secondary_height
    K_phi = 2 * car.k_roll_sec - m * car.gravity * (car.cg_height - car.air_spring_height)
    B = m * (K_y * e * e + K_phi) + J_x * K_y
    root = math.sqrt(B * B - 4 * m * J_x * K_y * K_phi)
    lower, upper = (math.sqrt((B + sign * root) / (2 * m * J_x)) / (2 * math.pi) for sign in (-1, 1))
    pivot = car.beta * car.car_length / 2
    yaw = math.sqrt((2 * car.k_f * pivot**2 + 2 * car.k_yaw_sec) / J_z) / (2 * math.pi)
    found = modes(car)
    assert np.abs(found.damping_ratio).max() < 1e-12
    assert relative(found.f_hz, np.sort([lower, upper, yaw])) < 1e-12
    # lower sway rolls about a centre below the centre of gravity, upper sway about one above it
    mats = assemble(car)
    w2, vectors = np.linalg.eig(np.linalg.solve(mats.M, mats.K))
    layout = coordinate_layout(car)
    for omega2, v in zip(w2, vectors.T):
        if abs(v[layout.phi[0]]) > 1e-6:
            centre = car.cg_height - v[layout.y[0]] / v[layout.phi[0]]
            is_lower = math.isclose(math.sqrt(omega2) / (2 * math.pi), lower, rel_tol=1e-9)
            assert (centre < car.cg_height) == is_lower


def frozen_field(layout, omega: float, U: float) -> np.ndarray:
    """u per unit alignment amplitude: y_t = exp(-i omega x_w / U), psi_t = -(i omega / U) y_t."""
    y = np.exp(-1j * omega * layout.wheelset_x / U)
    u = np.empty(2 * layout.n_wheelsets, dtype=complex)
    u[0::2], u[1::2] = y, -1j * omega / U * y
    return u


def track_response(params: BogieTrainParameters, omega: np.ndarray, keep: list[int] | None = None):
    """q per unit alignment amplitude by direct solves of (K - w^2 M + i w C) q = (B_K + i w B_C) u."""
    mats = assemble(params)
    B_K, B_C = track_input(params)
    layout = coordinate_layout(params)
    keep = np.arange(layout.ndof) if keep is None else np.asarray(keep)
    out = []
    for w in omega:
        Z = (mats.K - w * w * mats.M + 1j * w * mats.C)[np.ix_(keep, keep)]
        out.append(np.linalg.solve(Z, ((B_K + 1j * w * B_C) @ frozen_field(layout, w, params.U))[keep]))
    return np.array(out)


def test_a_wheelset_through_its_spring_is_base_excitation():
    # both wheelsets at the pivot (a = 0) act as one wheelset through 2 k_prim_lat, 2 c_prim_lat;
    # with the secondary removed the frame feels the track alone
    car = BogieTrainParameters(n_cars=1, U=50.0, semi_wheelbase=0.0, k_f=0.0, k_b=0.0, c_f=0.0, c_b=0.0,
                               k_yaw_sec=0.0, c_yaw_sec=0.0)
    omega = 2 * np.pi * np.geomspace(0.1, 60.0, 40)
    layout = coordinate_layout(car)
    y_b = track_response(car, omega)[:, layout.bogie_y[0]] * np.exp(1j * omega * layout.bogie_x[0] / car.U)
    k, c, m = 2 * car.k_prim_lat, 2 * car.c_prim_lat, car.bogie_mass
    closed = np.sqrt((k**2 + (omega * c) ** 2) / ((k - omega**2 * m) ** 2 + (omega * c) ** 2))
    assert relative(np.abs(y_b), closed) < 1e-12


def test_two_wheelsets_a_wheelbase_apart_give_the_wheelbase_filter():
    """Body held, bogie 1 alone: its lateral and (k_prim_yaw = 0) yaw responses carry |cos| and |sin| of pi f 2a/U."""
    car = BogieTrainParameters(n_cars=1, U=83.0, k_prim_yaw=0.0, c_prim_yaw=0.0)
    layout = coordinate_layout(car)
    f = np.geomspace(0.1, 50.0, 300)
    omega = 2 * np.pi * f
    a, U = car.semi_wheelbase, car.U
    frame = [layout.bogie_y[0], layout.bogie_psi[0]]
    q = track_response(car, omega, keep=frame)
    primary = np.abs(car.k_prim_lat + 1j * omega * car.c_prim_lat)
    lateral = 2 * np.abs(np.cos(np.pi * f * 2 * a / U)) * primary / np.abs(
        car.k_f + 2 * car.k_prim_lat - omega**2 * car.bogie_mass + 1j * omega * (car.c_f + 2 * car.c_prim_lat))
    yaw = 2 * a * np.abs(np.sin(np.pi * f * 2 * a / U)) * primary / np.abs(
        car.k_yaw_sec + 2 * a * a * car.k_prim_lat - omega**2 * car.bogie_yaw_inertia
        + 1j * omega * (car.c_yaw_sec + 2 * a * a * car.c_prim_lat))
    assert relative(np.abs(q[:, 0]), lateral) < 1e-12
    assert relative(np.abs(q[:, 1]), yaw) < 1e-12
    # and the two primary forces on a held frame add up to 2 |k + i w c| |cos(pi f 2a / U)|
    B_K, B_C = track_input(car)
    force = np.array([((B_K + 1j * w * B_C) @ frozen_field(layout, w, U))[frame[0]] for w in omega])
    assert relative(np.abs(force), 2 * primary * np.abs(np.cos(np.pi * f * 2 * a / U))) < 1e-12


def test_three_cars_without_couplers_are_three_single_cars():
    free = dict(k_eta=0.0, c_eta=0.0, k_theta=0.0, c_theta=0.0, k_roll_joint=0.0, c_roll_joint=0.0)
    one = speed_model(BogieTrainParameters(n_cars=1, **free)).eigenvalues([0.0])[0]
    three = speed_model(BogieTrainParameters(n_cars=3, **free)).eigenvalues([0.0])[0]
    assert spectrum_distance(three, np.repeat(one, 3)) < 1e-12


@pytest.mark.parametrize("changes", [{}, {"jacobs": True}, {"roll": False}, {"bogies": "fixed"},
                                     {"jacobs": True, "bogies": "fixed"}])
@pytest.mark.parametrize("n_cars", [1, 3])
def test_at_rest_mass_and_stiffness_are_symmetric_positive_definite(changes, n_cars):
    model = speed_model(preset("hs-bogie", n_cars=n_cars, **changes))
    for X in (model.M, model.K0, model.C0):  # to rounding: a Jacobs frame sums its two halves in either order
        assert np.abs(X - X.T).max() <= 1e-15 * np.abs(X).max()
    assert np.linalg.eigvalsh(model.M).min() > 0 and np.linalg.eigvalsh(model.K0).min() > 0
    assert np.linalg.eigvalsh(model.C0).min() > -1e-12 * np.abs(model.C0).max()


def test_a_one_car_jacobs_train_is_the_conventional_car():
    conventional, jacobs = (speed_model(BogieTrainParameters(n_cars=1, jacobs=j, **TUNNEL)) for j in (False, True))
    names = coordinate_layout(jacobs.params).names
    order = [names.index(name) for name in coordinate_layout(conventional.params).names]
    for name in COEFFICIENTS:
        np.testing.assert_array_equal(getattr(jacobs, name)[np.ix_(order, order)], getattr(conventional, name))


def test_gravity_tips_the_body_as_an_inverted_pendulum():
    """K[phi, phi] loses m g (h_cg - h_sz): the weight on the air springs; zero with g = 0 or h_sz = h_cg."""
    car = BogieTrainParameters(n_cars=1, bogies="fixed")
    phi = coordinate_layout(car).phi[0]
    weightless = assemble(car.replace(gravity=0.0)).K[phi, phi]
    tipped = assemble(car).K[phi, phi]
    assert tipped - weightless == pytest.approx(-car.body_mass * car.gravity * (car.cg_height - car.air_spring_height),
                                                rel=1e-12)
    level = car.replace(air_spring_height=car.cg_height)
    assert assemble(level).K[phi, phi] == assemble(level.replace(gravity=0.0)).K[phi, phi]


# ---- the infinite train and the one assembly path ------------------------------------------------
@pytest.mark.parametrize("changes", [{}, {"jacobs": True}, {"roll": False}])
def test_bloch_blocks_are_the_interior_rows_of_a_long_train(changes):
    params = preset("hs-bogie", **changes, c_eta=3.0e4, c_roll_joint=1.0e4)
    blocks = bloch_blocks(params)
    seven = assemble(params.replace(n_cars=7), without="end_terms")
    layout = coordinate_layout(params.replace(n_cars=7))
    rows, ahead, behind = layout.cell(3), layout.cell(2), layout.cell(4)
    assert blocks.size == rows.size == (5 if changes.get("jacobs") else 6 if changes else 7)
    for X, parts in ((seven.K, (blocks.K_minus, blocks.K_0, blocks.K_plus)),
                     (seven.C, (blocks.C_minus, blocks.C, blocks.C_plus))):
        for cols, part in zip((ahead, rows, behind), parts):
            np.testing.assert_allclose(X[np.ix_(rows, cols)], part, rtol=1e-13, atol=1e-13 * np.abs(X).max())
        others = np.setdiff1d(np.arange(layout.ndof), np.concatenate([ahead, rows, behind]))
        assert not np.any(X[np.ix_(rows, others)])
    np.testing.assert_array_equal(seven.M[np.ix_(rows, rows)], blocks.M)


def test_casadi_assembly_equals_numpy():
    rng = np.random.default_rng(7)
    params = preset("hs-bogie", n_cars=3)
    symbols = {"c_f": casadi.SX.sym("c_f", 3), "c_b": casadi.SX.sym("c_b"), "c_yaw_sec": casadi.SX.sym("c_yaw", 3),
               "c_eta": casadi.SX.sym("c_eta", 2), "c_theta": casadi.SX.sym("c_theta")}
    sym = assemble(params, overrides=symbols)
    fn = casadi.Function("mck", list(symbols.values()), [sym.M, sym.C, sym.K])
    values = [rng.uniform(1e4, 1e5, 3), rng.uniform(1e4, 1e5), rng.uniform(1e5, 2e6, 3), rng.uniform(0, 1e4, 2),
              rng.uniform(0, 3e5)]
    numeric = assemble(params.replace(**{k: tuple(v) if np.ndim(v) else float(v) for k, v in zip(symbols, values)}))
    for s, ref in zip(fn(*values), (numeric.M, numeric.C, numeric.K)):
        np.testing.assert_allclose(np.array(s), ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())
    # the dampers enter C0 only: no spring or damper depends on the speed
    family = speed_model(params, overrides=symbols)
    reference = speed_model(params)
    for name in ("M", "C1", "K0", "K1", "K2"):
        np.testing.assert_array_equal(np.array(casadi.DM(getattr(family, name))), getattr(reference, name))


def test_the_speed_model_is_the_assembly_at_each_speed():
    params = preset("hs-bogie", n_cars=3, jacobs=True, c_visc=0.03, C_D=0.1)
    family = speed_model(params)
    for U in (0.0, 60.0, 140.0):
        direct = assemble(params.replace(U=U))
        at = family.matrices(U)
        for X, Y in ((at.C, direct.C), (at.K, direct.K)):
            np.testing.assert_allclose(X, Y, rtol=1e-14, atol=1e-14 * np.abs(Y).max())
    sparse = assemble(params, sparse=True)
    for X, Y in ((sparse.M, assemble(params).M), (sparse.K, assemble(params).K), (sparse.B, assemble(params).B)):
        np.testing.assert_array_equal(dense(X), dense(Y))


def test_the_aerodynamic_force_acts_at_its_height_and_rolls_the_body():
    params = BogieTrainParameters(n_cars=2, cg_height=(1.5, 1.7))
    B = force_input(params)
    layout = coordinate_layout(params)
    np.testing.assert_array_equal(B[layout.phi, 0::2], np.diag(params.aero_height - np.array([1.5, 1.7])))
    np.testing.assert_array_equal(B[layout.alpha, 1::2], np.eye(2))
    assert not np.any(B[np.concatenate([layout.bogie_y, layout.bogie_psi])])


# ---- the plant ----------------------------------------------------------------------------------
def frequency_response(sys, omega: float) -> np.ndarray:
    return sys.C @ np.linalg.solve(1j * omega * np.eye(sys.nstates) - sys.A, sys.B) + sys.D


def body_point_row(layout, car: int, zeta: float, height: float, cg_height: float) -> np.ndarray:
    row = np.zeros(layout.ndof)
    row[layout.y[car]], row[layout.alpha[car]], row[layout.phi[car]] = 1.0, zeta, height - cg_height
    return row


def test_the_floor_accelerometer_reads_the_floor_acceleration_minus_g_phi():
    """Two routes: the plant's floor output against (i w)^2 of the floor displacement, minus g phi, at w = 0 too."""
    params = preset("hs-bogie", n_cars=2)
    sys = plant(params, ("floor",), inputs=("forces", "actuators"))
    states = plant(params, ("centre",), inputs=("forces", "actuators"))  # the same A and B
    np.testing.assert_array_equal(sys.A, states.A)
    layout = coordinate_layout(params)
    pivot = params.beta * params.car_length / 2
    for omega in (0.0, 2 * np.pi * 0.7, 2 * np.pi * 3.0, 2 * np.pi * 25.0):
        x = np.linalg.solve(1j * omega * np.eye(sys.nstates) - sys.A, sys.B)
        q = x[:layout.ndof]
        expected = []
        for j in range(2):
            for zeta in (-pivot, 0.0, pivot):
                row = body_point_row(layout, j, zeta, params.floor_height, params.cg_height)
                expected.append(-omega**2 * row @ q - params.gravity * q[layout.phi[j]])
        assert relative(frequency_response(sys, omega), np.array(expected)) < 1e-11


def test_velocity_feedback_of_the_actuators_on_the_secondary_rates_is_a_secondary_damper():
    """u = -c (secondary elongation rate at the actuator height) is a secondary damper at that height: the frame
    takes the reaction, so the closed loop equals the plant with c_f + c and c_b + c."""
    params = preset("hs-bogie", n_cars=3, actuator_height=0.622, secondary_damper_height=0.622)
    c = 2.5e4
    open_loop = plant(params, ("centre", "secondary_rates"), inputs=("forces", "actuators"))
    cars = [1, 2, 3]
    gain = control.ss([], [], [], -c * np.eye(6), inputs=[f"vs_{e}[{j}]" for j in cars for e in ("front", "rear")],
                      outputs=[f"u_{e}[{j}]" for j in cars for e in ("front", "rear")], name="dampers")
    closed = control.interconnect([open_loop, gain], inplist=open_loop.input_labels[:6],
                                  outlist=open_loop.output_labels[:9])
    damped = plant(params.replace(c_f=params.c_f + c, c_b=params.c_b + c))
    np.testing.assert_allclose(closed.A, damped.A, rtol=0, atol=1e-12 * np.abs(damped.A).max())
    np.testing.assert_allclose(closed.B, damped.B, rtol=0, atol=1e-12 * np.abs(damped.B).max())
    # without the frame's reaction the loop would not be a damper: the actuators' columns act on the frames
    B = plant(params, inputs="actuators").B
    frames = coordinate_layout(params).ndof + coordinate_layout(params).bogie_y
    assert np.all(B[frames].sum(axis=1) < 0)


@pytest.mark.parametrize("changes", [{}, {"jacobs": True}])
def test_the_plant_track_input_is_the_frozen_fields_direct_response(changes):
    params = preset("hs-bogie", n_cars=2, **changes)
    groups = ("centre", "floor", "secondary", "secondary_rates", "strokes", "supports")
    sys = plant(params, groups, inputs="track")
    layout = coordinate_layout(params)
    assert sys.input_labels[:2] == ["y_t[1]", "psi_t[1]"] and sys.ninputs == 2 * layout.n_wheelsets
    mats = assemble(params)
    B_K, B_C = track_input(params)
    for f in (0.3, 1.1, 4.0, 17.0):
        w = 2 * np.pi * f
        u = frozen_field(layout, w, params.U)
        q = np.linalg.solve(mats.K - w * w * mats.M + 1j * w * mats.C, (B_K + 1j * w * B_C) @ u)
        expected = []
        for j in range(2):
            expected += [q[layout.y[j]], q[layout.alpha[j]], q[layout.phi[j]]]
        floor = (layout.front_zeta, np.zeros(2), layout.rear_zeta)
        for j in range(2):
            for zeta in floor:
                row = body_point_row(layout, j, zeta[j], params.floor_height, params.cg_height)
                expected.append(-w * w * row @ q - params.gravity * q[layout.phi[j]])
        pivots = []
        for height, rate in ((params.secondary_height, False), (params.actuator_height, True)):
            for j in range(2):
                for bogie, zeta in ((layout.front_bogie[j], layout.front_zeta[j]),
                                    (layout.rear_bogie[j], layout.rear_zeta[j])):
                    body = body_point_row(layout, j, zeta, height, params.cg_height) @ q
                    stroke = body - q[layout.bogie_y[bogie]]
                    expected.append(1j * w * stroke if rate else stroke)
                    if not rate:
                        pivots.append((body, bogie))
        for body, bogie in pivots:  # the stroke against the track under the pivot
            wheelsets = np.flatnonzero(layout.wheelset_bogie == bogie)
            expected.append(body - u[2 * wheelsets].mean())
        for j in range(2):
            for zeta in (layout.front_zeta[j], layout.rear_zeta[j]):
                expected.append(1j * w * body_point_row(layout, j, zeta, params.actuator_height, params.cg_height) @ q)
        assert relative(frequency_response(sys, w) @ u, np.array(expected)) < 1e-10
    # long waves: the frames follow the track, y_b -> y_t at the pivot and psi_b -> its slope
    w = 2 * np.pi * 0.005
    q = np.linalg.solve(mats.K - w * w * mats.M + 1j * w * mats.C, (B_K + 1j * w * B_C) @ frozen_field(layout, w,
                                                                                                       params.U))
    track = np.exp(-1j * w * layout.bogie_x / params.U)
    assert relative(q[layout.bogie_y], track) < 1e-5
    assert relative(q[layout.bogie_psi], -1j * w / params.U * track) < 1e-4


def test_a_body_acceleration_has_no_track_rate_feedthrough():
    """M is block-diagonal between bodies and frames and B_C acts on frames only: M^-1 B_C has no body rows."""
    params = preset("hs-bogie", n_cars=3)
    mats = assemble(params)
    layout = coordinate_layout(params)
    body = np.concatenate([layout.y, layout.alpha, layout.phi])
    assert not np.any(np.linalg.solve(mats.M, track_input(params)[1])[body])


def test_plant_signal_names_and_units():
    params = preset("hs-bogie", n_cars=2)
    sys = plant(params, ("centre", "accelerations"), inputs=("forces", "track"), scale={"length": 1e-3, "angle": 1e-3,
                                                                                        "force": 1e3})
    assert sys.state_labels[:7] == ["y[1]", "alpha[1]", "phi[1]", "y_b[1]", "psi_b[1]", "y_b[2]", "psi_b[2]"]
    assert sys.state_labels[14:17] == ["ydot[1]", "alphadot[1]", "phidot[1]"]
    assert sys.state_labels[17] == "ydot_b[1]" and sys.state_labels[18] == "psidot_b[1]"
    assert sys.output_labels[:3] == ["y[1]", "alpha[1]", "phi[1]"] and sys.output_labels[-1] == "phiddot[2]"
    # scaled: mm, mrad, kN; the poles stay and the track inputs take the length and angle units
    si = plant(params, ("centre", "accelerations"), inputs=("forces", "track"))
    assert spectrum_distance(np.linalg.eigvals(sys.A), np.linalg.eigvals(si.A)) < 1e-10
    w = 2 * np.pi * 1.3
    inputs = np.concatenate([np.full(4, 1e3), np.full(16, 1e-3)])  # kN (kN m); mm and mrad
    np.testing.assert_allclose(frequency_response(sys, w), frequency_response(si, w) * inputs[None, :] / 1e-3,
                               rtol=1e-9, atol=1e-12 * np.abs(frequency_response(si, w) * 1e6).max())


def test_the_plant_refuses_track_inputs_without_wheelsets():
    for params in (preset("sakuma2008-table2"), preset("hs-bogie", bogies="fixed")):
        with pytest.raises(InputError, match="'track' inputs need wheelsets"):
            plant(params, inputs="track")


# ---- parameters and presets --------------------------------------------------------------------
def test_the_preset_is_the_published_vehicle_per_bogie_and_per_wheelset():
    """Per-side table values (per air spring, damper, axle box) times two and their arms (docs/vehicles.md)."""
    train = preset("hs-bogie", n_cars=16)
    assert isinstance(train, BogieTrainParameters) and train.n_cars == 16 and train.U == pytest.approx(300 / 3.6)
    assert preset("hs-bogie").n_cars == 8
    r0, frame, secondary, body = 0.43, 0.148, 0.162, 0.852
    assert train.secondary_height == pytest.approx(r0 + frame + secondary)
    assert train.cg_height == pytest.approx(r0 + frame + secondary + body)
    assert train.secondary_damper_height == pytest.approx(train.cg_height - 0.97)
    assert (train.k_f, train.c_f) == (2 * 0.2e6, 2 * 30e3)
    assert train.k_yaw_sec == pytest.approx(2 * 0.2e6 * 1.23**2)
    assert train.c_yaw_sec == pytest.approx(2 * 300e3 * 1.35**2)
    assert train.k_roll_sec == pytest.approx(2 * 0.2e6 * 1.23**2 + 1.0e6)
    assert train.c_roll_sec == pytest.approx(2 * 10e3 * 1.323**2)
    assert (train.k_prim_lat, train.c_prim_lat) == (2 * 15e6, 2 * 10e3)
    assert train.k_prim_yaw == pytest.approx(2 * 85e6 * 1.0**2)
    assert train.beta * train.car_length / 2 == pytest.approx(8.75)
    assert math.pi * train.radius**2 == pytest.approx(11.2, rel=1e-3)


def test_bogie_parameters_validate_name_the_field_and_round_trip(tmp_path):
    for changes, fragment in (({"body_mass": 0.0}, "body_mass = 0.0 is out of range"),
                              ({"cg_height": -1.0}, "cg_height = -1.0 is out of range"),
                              ({"k_prim_lat": math.nan}, "k_prim_lat = nan is not finite"),
                              ({"bogies": "rigid"}, "bogies = 'rigid' is not one of the allowed values"),
                              ({"roll": 1}, "roll = 1 is not a bool"),
                              ({"n_cars": 3, "body_mass": (1.0, 2.0)}, "body_mass has 2 values"),
                              ({"n_cars": 3, "k_roll_joint": (1.0, 2.0, 3.0)}, "k_roll_joint has 3 values")):
        with pytest.raises(ValueError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
            BogieTrainParameters(**changes)
    train = BogieTrainParameters(n_cars=3, jacobs=True, bogies="fixed", roll=False, cg_height=(1.5, 1.6, 1.7),
                                 c_roll_joint=(1.0, 2.0))
    path = tmp_path / "train.toml"
    train.to_toml(path)
    assert BogieTrainParameters.from_toml(path) == train
    assert BogieTrainParameters.from_dict(train.to_dict()) == train
    assert type(train.replace(U=3.0)) is BogieTrainParameters
    assert train.per_car("cg_height").tolist() == [1.5, 1.6, 1.7] and not train.is_uniform
    assert BogieTrainParameters.unit("k_yaw_sec") == "N m/rad" and BogieTrainParameters.unit("bogies") == "1"
    with pytest.raises(ValueError, match="unknown parameter"):
        TrainParameters.unit("body_mass")
    with pytest.raises(ValueError, match="unknown parameter"):
        TrainParameters.from_dict(train.to_dict())
    assert "body_mass" not in TrainParameters().to_toml()  # the paper's car writes what it always wrote


# ---- the analyses: those that work, and those that refuse up front ---------------------------------
def test_the_stability_analyses_run_on_the_bogie_train():
    params = preset("hs-bogie", n_cars=3)
    speeds = np.arange(0.0, 401.0, 8.0)
    found = onsets(params, speeds)
    first = first_onset(params, speeds)
    assert found and first.U_mps == pytest.approx(found[0].U_mps, rel=1e-9) and first.type == found[0].type
    # the onset is a root of the speed polynomial: an eigenvalue of A(U) crosses zero there
    s = speed_model(params).eigenvalues([first.U_mps])[0]
    assert np.min(np.abs(s)) < 1e-6 * np.abs(s).max()
    assert sum(found[0].energy_per_cycle.values()) == pytest.approx(0.0, abs=1e-6 * max(
        abs(v) for v in found[0].energy_per_cycle.values()))
    loci = eigen_loci(params, [0.0, 100.0])
    assert loci.shapes.shape == (2, 2 * coordinate_layout(params).ndof, coordinate_layout(params).ndof)
    grid = stability_map(params, {"c_f": [3.0e4, 6.0e4]}, speeds=speeds, progress=False)
    assert grid["critical_speed"].values[1] == pytest.approx(first.U_mps, rel=1e-9)


def test_the_travelling_force_moves_a_bogie_train_as_its_plant_does():
    params = preset("hs-bogie", n_cars=2)
    force = TravellingForce(wavelength=35.0)
    ss = steady_state(params, force, [40.0])
    t = np.linspace(0.0, 2.0, 201)
    run = simulate(params, force, t)
    assert run.output_labels == list(coordinate_layout(params).names)
    assert ss.q_hat.shape == (1, coordinate_layout(params).ndof) and ss.n_cars == 2
    np.testing.assert_array_equal(ss.phi_hat, ss.q_hat[:, coordinate_layout(params).phi])


REFUSED = [
    ("response_csd", lambda p: __import__("trainss").response_csd(p, BuffetingForce(), [1.0])),
    ("buffeting_response", lambda p: __import__("trainss").buffeting_response(p)),
    ("simulate_buffeting", lambda p: __import__("trainss").simulate_buffeting(p, BuffetingForce(), [0.0, 1.0])),
    ("comfort_quadrature", lambda p: __import__("trainss").comfort_quadrature(p, BuffetingForce(), [80.0])),
    ("design_active", lambda p: __import__("trainss").design_active(p)),
]


@pytest.mark.parametrize("name, call", REFUSED, ids=[name for name, _ in REFUSED])
def test_analyses_of_the_paper_car_refuse_a_bogie_train_up_front(name, call):
    with pytest.raises(InputError, match=f"^{name} is not yet available for BogieTrainParameters"):
        call(preset("hs-bogie", n_cars=2))
