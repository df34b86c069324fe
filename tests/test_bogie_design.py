"""Damper design on the bogie vehicle: the exact reduction, identities with independent numpy, physics.

Every expected value is computed here: the paper car's design for the exact reduction (held frames,
no roll, the paper's masses), the steady state by a dense solve of the assembled matrices with the
generalized forces of Part 2 Eqs. (14)-(15) put on the body as docs/model.md states (Fy at the
aerodynamic height, so it also rolls the body), the H2 norm by python-control, the comfort by
`ride_response` on the same nodes and the budget from its rule written out.
"""

import math

import control
import numpy as np
import pytest
from test_bogie import as_bogie_train
from test_design import _eq14_15_phasors

from trainss import (
    BuffetingForce,
    InputError,
    TooLargeError,
    TrackIrregularity,
    TravellingForce,
    damper_problem,
    design_band,
    design_dampers,
    dispersion,
    plant,
    preset,
    ride_response,
)
from trainss.cli import main
from trainss.design import BOGIE_DAMPERS, DAMPERS
from trainss.model import assemble, coordinate_layout

WAVELENGTH = 50.0   # 2 l_car of both cars: the force pattern of the k = pi wave
FORCE = TravellingForce(wavelength=WAVELENGTH)
PAPER_BAND = 35.35 * np.linspace(0.9, 1.1, 9)
BOGIE_BAND = np.linspace(35.0, 43.0, 5)   # around the hs-bogie's c_ph,min, 38.99 m/s
TRACK = TrackIrregularity("german-low")


def body_amplitudes(params, speeds, yaw_weight=0.0):
    """|y| and |alpha| of every body by a dense solve of (K - w^2 M + i w C) q = B f, B written from the docs."""
    layout = coordinate_layout(params)
    mats = assemble(params)
    car_forces = _eq14_15_phasors(params, WAVELENGTH)
    f = np.zeros(layout.ndof, dtype=complex)
    f[layout.y] = car_forces[0::2]
    f[layout.alpha] = car_forces[1::2]
    if layout.phi is not None:   # Fy acts on the cylinder's axis at h_a: it rolls the body by (h_a - h_cg) Fy
        f[layout.phi] = (params.aero_height - params.per_car("cg_height")) * car_forces[0::2]
    out = []
    for w in 2 * np.pi * np.asarray(speeds) / WAVELENGTH:
        q = np.linalg.solve(mats.K - w**2 * mats.M + 1j * w * mats.C, f)
        out.append(np.sqrt(np.abs(q[layout.y]) ** 2 + yaw_weight**2 * np.abs(q[layout.alpha]) ** 2))
    return np.array(out)


def relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


# ---- the exact reduction: held frames, no roll, the paper's masses are the paper's car ----------------
@pytest.mark.parametrize("objective, layout", [("peak", "individual"), ("h2", "uniform")])
def test_the_reduced_bogie_car_gives_todays_design(objective, layout):
    paper = preset("sakuma2008-table2", n_cars=3)
    reduced = as_bogie_train(paper, bogies="fixed", roll=False)
    kwargs = dict(variables=DAMPERS, layout=layout, objective=objective, speeds=PAPER_BAND, starts=1, verify=False)
    today, bogie = design_dampers(paper, FORCE, **kwargs), design_dampers(reduced, FORCE, **kwargs)
    assert bogie.status == today.status == "Solve_Succeeded"
    for name in DAMPERS:   # the same NLP: the same optimum to round-off, far inside IPOPT's tolerance
        np.testing.assert_allclose(bogie.optimum[name], today.optimum[name], rtol=1e-9, atol=1e-6)
    assert bogie.peak_response_m == pytest.approx(today.peak_response_m, rel=1e-12)
    assert bogie.budget == pytest.approx(today.budget, rel=1e-15)
    if objective == "h2":
        assert bogie.optimum_h2 == pytest.approx(today.optimum_h2, rel=1e-12)
    np.testing.assert_allclose(design_band(reduced), design_band(paper), rtol=1e-12)


@pytest.mark.slow
def test_the_reduced_bogie_car_gives_todays_comfort_design_to_the_grids_accuracy():
    """The bogie route puts its nodes on ride_response's grid, the paper's on buffeting_response's."""
    paper = preset("sakuma2008-table2", n_cars=3)
    reduced = as_bogie_train(paper, bogies="fixed", roll=False)
    kwargs = dict(variables=DAMPERS, objective="comfort", speeds=[80.0, 100.0], starts=1, verify=False)
    today, bogie = (design_dampers(p, BuffetingForce(), **kwargs) for p in (paper, reduced))
    assert bogie.peak_response_m == pytest.approx(today.peak_response_m, rel=1e-4)
    for name in DAMPERS:
        assert bogie.optimum[name] == pytest.approx(today.optimum[name], rel=1e-3, abs=10.0)


# ---- the CasADi objectives are identities with independent numpy ------------------------------------
def test_the_peak_objective_equals_a_dense_solve_at_random_dampers():
    params = preset("hs-bogie", n_cars=3)
    prob = damper_problem(params, FORCE, layout="individual", yaw_weight=12.5, speeds=BOGIE_BAND)
    assert prob.variables == BOGIE_DAMPERS and prob.size == 3 + 3 + 3 + 2 + 2
    rng = np.random.default_rng(3)
    for _ in range(4):
        values = prob.to_values(rng.uniform(0.0, 2.0, prob.size))
        expected = body_amplitudes(prob.train(values), BOGIE_BAND, 12.5)
        np.testing.assert_allclose(prob.amplitudes(values), expected, rtol=1e-10, atol=0)
        np.testing.assert_allclose(prob.amplitudes_numpy(values), expected, rtol=1e-10, atol=0)


@pytest.mark.slow
@pytest.mark.parametrize("inputs, outputs", [(("Fy",), ("y",)), (("Fy", "Mz"), ("y", "alpha", "phi"))])
def test_the_h2_objective_equals_control_system_norm_on_the_bodys_channels(inputs, outputs):
    params = preset("hs-bogie", n_cars=2)
    prob = damper_problem(params, FORCE, objective="h2", speeds=BOGIE_BAND, h2_inputs=inputs, h2_outputs=outputs)
    rng = np.random.default_rng(4)
    for _ in range(3):
        values = prob.to_values(rng.uniform(0.05, 2.0, prob.size))
        sys = plant(prob.train(values))   # "centre": y, alpha, phi of every body
        in_names = [s for s in sys.input_labels if s.split("[")[0] in inputs]
        out_names = [s for s in sys.output_labels if s.split("[")[0] in outputs]
        assert prob.h2(values) == pytest.approx(control.system_norm(sys[out_names, in_names], p=2), rel=1e-8)


@pytest.mark.slow
def test_the_comfort_objective_equals_ride_response_on_its_nodes():
    params = preset("hs-bogie", n_cars=2)
    speeds = [70.0, 83.33]
    prob = damper_problem(params, BuffetingForce(), ["c_f", "c_b", "c_yaw_sec", "c_eta"], layout="individual",
                          objective="comfort", speeds=speeds, track=TRACK)
    quad = prob.functions["quadrature"]
    rng = np.random.default_rng(5)
    for _ in range(3):
        values = prob.to_values(rng.uniform(0.1, 2.0, prob.size))
        train = prob.train(values)
        expected = np.array([ride_response(train, {"buffeting": BuffetingForce(), "track": TRACK}, [U], f_hz=f,
                                           keep_psd=False, en12299=False).combined.a_wd_rms_mps2[0]
                             for U, f in zip(speeds, quad.f_hz)])
        np.testing.assert_allclose(prob.amplitudes(values), expected.reshape(2, -1), rtol=1e-9, atol=0)
    # and the nodes are converged: ride_response on its own (denser) grid differs by the grid's accuracy
    converged = prob.amplitudes_numpy(prob.baseline_values())
    assert relative(prob.amplitudes(prob.baseline_values()), converged) < 1e-4


def test_the_budget_counts_a_yaw_damper_as_the_lateral_damper_of_the_same_moment_at_the_pivot():
    for params in (preset("hs-bogie", n_cars=3), preset("hs-bogie", n_cars=3, jacobs=True)):
        layout = coordinate_layout(params)
        prob = damper_problem(params, FORCE, ["c_f", "c_yaw_sec"], layout="individual", speeds=BOGIE_BAND)
        c_f, c_yaw = np.array([5e4, 6e4, 7e4]), np.array([1e6, 2e6, 3e6])
        pivot = params.beta * params.car_length / 2
        if params.jacobs:   # inner ends on shared bogies at +-l*, with half of their elements each
            half = params.car_length / 2
            front_share, rear_share = np.array([1, 0.5, 0.5]), np.array([0.5, 0.5, 1])
            front_arm, rear_arm = np.array([pivot, half, half]), np.array([half, half, pivot])
        else:
            front_share = rear_share = np.ones(3)
            front_arm = rear_arm = np.full(3, pivot)
        expected = c_f @ front_share + c_yaw @ (front_share / front_arm**2 + rear_share / rear_arm**2)
        assert prob.budget_used({"c_f": tuple(c_f), "c_yaw_sec": tuple(c_yaw)}) == pytest.approx(expected, rel=1e-14)
        np.testing.assert_array_equal(layout.front_share, front_share)


# ---- designs on the hs-bogie train ---------------------------------------------------------------------
def test_the_design_band_of_a_bogie_train_is_where_the_force_meets_the_body_wave_at_k_pi():
    params = preset("hs-bogie", n_cars=4)
    centre = float(design_band(params, n_speeds=3)[1])
    # without its dampers, the force of lambda_E = 2 l_car at V_E = centre resonates with a body wave at k = pi
    undamped = params.replace(c_f=0.0, c_b=0.0, c_eta=0.0, c_theta=0.0, c_yaw_sec=0.0, c_roll_sec=0.0,
                              c_prim_lat=0.0)
    omega_E = 2 * np.pi * centre / WAVELENGTH
    roots = dispersion(undamped, [math.pi]).omega[0]
    assert np.min(np.abs(roots.real - omega_E)) < 1e-9 * omega_E
    assert 35.0 < centre < 43.0   # the lower sway's, not a frame's (beyond 1000 m/s)


def test_a_peak_design_of_the_hs_bogie_train_lowers_its_peak_and_verifies():
    params = preset("hs-bogie", n_cars=3)
    design = design_dampers(params, FORCE, speeds=BOGIE_BAND, starts=2)
    assert design.verified and design.status == "Solve_Succeeded"
    assert design.reduction_ratio < 0.8
    assert design.optimum != design.baseline
    assert design.budget_used == pytest.approx(design.budget, rel=1e-6)   # more damping helps: the budget binds
    check = design.verification
    assert check.casadi_vs_numpy < 1e-10 and check.simulation_vs_steady_state < 1e-6
    # the independent dense solve of the optimum train over the fine band gives the reported peak
    independent = body_amplitudes(design.params, design.curve_speeds_mps).max()
    assert design.peak_response_m == pytest.approx(independent, rel=1e-10)
    assert body_amplitudes(params, design.curve_speeds_mps).max() == pytest.approx(design.baseline_peak_m, rel=1e-10)


@pytest.mark.slow
def test_a_comfort_design_against_track_and_buffeting_lowers_the_worst_floor_and_verifies():
    params = preset("hs-bogie", n_cars=2)
    speeds = [70.0, 83.33]
    variables = ["c_f", "c_b", "c_yaw_sec"]
    design = design_dampers(params, BuffetingForce(), variables, objective="comfort", speeds=speeds, track=TRACK,
                            starts=1)
    assert design.verified, design.verification
    assert design.reduction_ratio < 0.97
    sources = {"buffeting": BuffetingForce(), "track": TRACK}
    # ride_response on its own grid, at the optimum and at the start: the reported worst W_d RMS
    optimum = ride_response(design.params, sources, speeds, en12299=False).combined.a_wd_rms_mps2.max()
    baseline = ride_response(params, sources, speeds, en12299=False).combined.a_wd_rms_mps2.max()
    assert design.peak_response_m == pytest.approx(optimum, rel=1e-3)
    assert design.baseline_peak_m == pytest.approx(baseline, rel=1e-3)
    # optimal on the budget line: moving damping from one variable to another (same budget) does not help
    prob = damper_problem(params, BuffetingForce(), variables, objective="comfort", speeds=speeds, track=TRACK)
    weights = {"c_f": 1.0, "c_b": 1.0, "c_yaw_sec": 2 / (params.beta * params.car_length / 2) ** 2}
    for give, take in (("c_f", "c_b"), ("c_b", "c_f"), ("c_yaw_sec", "c_b"), ("c_b", "c_yaw_sec")):
        moved = dict(design.optimum)
        step = 0.02 * design.budget
        if moved[give] < step / weights[give]:
            continue   # at its lower bound: nothing to give
        moved[give] -= step / weights[give]
        moved[take] += step / weights[take]
        assert prob.budget_used(moved) == pytest.approx(design.budget_used, rel=1e-12)
        worse = ride_response(prob.train(moved), sources, speeds, en12299=False).combined.a_wd_rms_mps2.max()
        assert worse >= optimum * (1 - 1e-4), (give, take)


@pytest.mark.slow
def test_the_command_line_designs_a_bogie_trains_comfort_against_the_track(capsys):
    status = main(["design-dampers", "--preset", "hs-bogie", "--set", "n_cars=2", "--objective", "comfort",
                   "--track", "german-low", "--vars", "c_f,c_b", "--speeds", "70:83:13", "--starts", "1",
                   "--no-verify", "--json"])
    out = __import__("json").loads(capsys.readouterr().out)
    assert status == 0
    assert set(out["baseline"]) == {"c_f", "c_b", "peak_response_m"}
    assert out["optimum"]["peak_response_m"] < out["baseline"]["peak_response_m"]


# ---- what a bogie design refuses, before any work ------------------------------------------------------
@pytest.mark.parametrize("train, kwargs, error, match", [
    ("paper", dict(variables=["c_f", "c_yaw_sec"]), InputError, "bogie train's damper"),
    ("bogie", dict(variables=["c_f", "c_roll_sec"]), InputError, "not a damper"),
    ("bogie", dict(variables=["c_f"], track=TRACK), InputError, "track"),
    ("fixed", dict(variables=["c_f"], objective="comfort", force=BuffetingForce(), speeds=[80.0], track=TRACK),
     InputError, "without wheelsets"),
    ("bogie", dict(variables=["c_f"], objective="h2", n_cars=3), TooLargeError, "42 states"),
    ("bogie", dict(variables=["c_f"], h2_outputs=("y", "y_b")), InputError, "h2_outputs"),
])
def test_bogie_design_input_is_refused_up_front(train, kwargs, error, match):
    n_cars = kwargs.pop("n_cars", 2)
    params = {"paper": preset("sakuma2008-table2", n_cars=n_cars), "bogie": preset("hs-bogie", n_cars=n_cars),
              "fixed": preset("hs-bogie", n_cars=n_cars, bogies="fixed")}[train]
    force = kwargs.pop("force", FORCE)
    kwargs.setdefault("speeds", BOGIE_BAND)
    with pytest.raises(error, match=match):
        damper_problem(params, force, **kwargs)
