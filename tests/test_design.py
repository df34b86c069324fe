"""Damper design: the CasADi objective against independent numpy physics, optimality, constraints."""

import json
import math

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from trainss import (
    DesignError,
    RunError,
    TooLargeError,
    TravellingForce,
    damper_locus,
    damper_problem,
    design_dampers,
    eigen_loci,
    pareto_front,
    plant,
    preset,
)
from trainss.cli import main
from trainss.model import assemble
from trainss.solvers import harmonic_response

WAVELENGTH = 50.0  # 2 l_car: the force pattern of the k = pi (c_ph,min) wave
FORCE = TravellingForce(wavelength=WAVELENGTH)
BAND = 35.35 * np.linspace(0.9, 1.1, 9)


def _eq14_15_phasors(params, wavelength, C_E=0.06):
    """Part 2 Eqs. (14)-(15) written out in the test, as phasors of Re(f e^{i w t})."""
    k = 2 * np.pi / wavelength
    half = params.per_car("car_length") / 2
    centres = np.cumsum(params.per_car("car_length")) - half
    F_E = 0.5 * C_E * params.rho_f * params.radius * params.U**2
    f = np.empty(2 * params.n_cars, complex)
    # cos(k L - w t) = Re(e^{-ikL} e^{iwt});  sin(k L - w t) = Re(i e^{-ikL} e^{iwt})
    f[0::2] = (wavelength * F_E / np.pi) * np.sin(k * half) * np.exp(-1j * k * centres)
    f[1::2] = 1j * (wavelength * F_E / np.pi) * (half * np.cos(k * half)
                                                 - np.sin(k * half) / k) * np.exp(-1j * k * centres)
    return f


def _amplitudes(params, speeds, yaw_weight=0.0, wavelength=WAVELENGTH):
    """Numpy steady state, independent of trainss.design and trainss.forcing."""
    q = harmonic_response(assemble(params), 2 * np.pi * np.asarray(speeds) / wavelength,
                          _eq14_15_phasors(params, wavelength))
    return np.sqrt(np.abs(q[:, 0::2]) ** 2 + yaw_weight**2 * np.abs(q[:, 1::2]) ** 2)


def _abscissa(params):
    return float(np.max(control.poles(plant(params)).real))


@pytest.mark.parametrize("layout, yaw_weight", [("uniform", 0.0), ("individual", 12.5)])
def test_casadi_objective_equals_numpy_steady_state(layout, yaw_weight):
    params = preset("sakuma2008-table2", n_cars=4)
    prob = damper_problem(params, FORCE, layout=layout, yaw_weight=yaw_weight, speeds=BAND)
    rng = np.random.default_rng(1)
    for _ in range(4):
        x = rng.uniform(0.0, 2.0, prob.size)
        values = prob.to_values(x)
        expected = _amplitudes(prob.train(values), BAND, yaw_weight)
        np.testing.assert_allclose(prob.amplitudes(values), expected, rtol=1e-10, atol=0)


@pytest.mark.parametrize("inputs, outputs", [(("Fy",), ("y",)), (("Fy", "Mz"), ("y", "alpha"))])
def test_h2_equals_control_system_norm(inputs, outputs):
    params = preset("sakuma2008-table2", n_cars=3)
    prob = damper_problem(params, FORCE, objective="h2", speeds=BAND, h2_inputs=inputs, h2_outputs=outputs)
    sys = plant(params)
    in_names = [s for s in sys.input_labels if s.split("[")[0] in inputs]
    out_names = [s for s in sys.output_labels if s.split("[")[0] in outputs]
    rng = np.random.default_rng(2)
    for _ in range(3):
        values = prob.to_values(rng.uniform(0.05, 2.0, prob.size))
        ref = control.system_norm(plant(prob.train(values))[out_names, in_names], p=2)
        assert prob.h2(values) == pytest.approx(ref, rel=1e-8)


def test_response_is_linear_in_the_force_so_the_optimum_does_not_depend_on_C_E():
    params = preset("sakuma2008-table2", n_cars=3)
    kwargs = dict(variables=["c_f", "c_eta"], speeds=BAND, starts=1, verify=False)
    one = design_dampers(params, TravellingForce(wavelength=WAVELENGTH, C_E=0.06), **kwargs)
    two = design_dampers(params, TravellingForce(wavelength=WAVELENGTH, C_E=0.12), **kwargs)
    assert two.peak_response_m == pytest.approx(2 * one.peak_response_m, rel=1e-6)
    for name in one.optimum:
        assert two.optimum[name] == pytest.approx(one.optimum[name], rel=1e-4, abs=1.0)


@pytest.mark.slow
def test_optimum_beats_table2_and_no_independent_search_beats_it():
    """Two variables (c_f, c_eta), Table 2 budget: a fine grid plus Nelder-Mead finds nothing better."""
    params = preset("sakuma2008-table2")
    design = design_dampers(params, None, ["c_f", "c_eta"], sigma=0.1)
    assert design.verified
    lo, hi = design.band_mps
    assert design.speeds_mps == design.band_mps  # the old name is an alias
    speeds = np.linspace(lo, hi, 81)
    baseline = _amplitudes(params, speeds).max()
    assert design.baseline_peak_m == pytest.approx(baseline, rel=1e-3)
    assert design.peak_response_m < 0.99 * baseline
    budget = 5 * 7.66e4  # c_b stays at Table 2's value; c_f takes the other half of the supports

    def peak(c_f, c_eta):
        train = params.replace(c_f=float(c_f), c_eta=float(c_eta))
        if _abscissa(train) > -0.1:
            return math.inf
        return float(_amplitudes(train, speeds).max())

    # on the budget line c_eta = (budget - 5 c_f) / 4, and inside the triangle below it
    grid = [(c_f, (budget - 5 * c_f) / 4 * s) for c_f in np.linspace(0, budget / 5, 41)
            for s in (1.0, 0.75, 0.5)]
    values = [peak(*p) for p in grid]
    best = grid[int(np.argmin(values))]

    def on_budget_line(z):
        c_f = float(np.clip(z[0], 0, budget / 5))
        return peak(c_f, (budget - 5 * c_f) / 4)

    polished = scipy.optimize.minimize(on_budget_line, [best[0]], method="Nelder-Mead",
                                       options={"xatol": 1.0, "fatol": 1e-12})
    independent = min(min(values), polished.fun)
    assert design.peak_response_m <= independent * 1.01
    # and the optimum is not far inside: the independent search agrees with it to 1 %
    assert independent <= design.peak_response_m * 1.01


def test_stability_margin_holds_at_the_optimum_and_is_active():
    params = preset("sakuma2008-table2", n_cars=4)
    free = design_dampers(params, FORCE, layout="individual", speeds=BAND, sigma=0.0, starts=1, verify=False)
    sigma = 0.5 * (-free.spectral_abscissa) + 0.5  # tighter than the unconstrained optimum meets
    assert _abscissa(free.params) > -sigma
    design = design_dampers(params, FORCE, layout="individual", speeds=BAND, sigma=sigma, starts=1)
    assert design.cuts > 0
    assert _abscissa(design.params) <= -sigma + 1e-9
    assert design.peak_response_m >= free.peak_response_m * (1 - 1e-9)  # the margin costs response
    assert design.verified


def test_simultaneous_and_reduced_formulations_find_the_same_optimum():
    params = preset("sakuma2008-table2", n_cars=4)
    kwargs = dict(layout="individual", speeds=BAND, starts=1, verify=False)
    reduced = design_dampers(params, FORCE, formulation="reduced", **kwargs)
    simultaneous = design_dampers(params, FORCE, formulation="simultaneous", **kwargs)
    assert simultaneous.peak_response_m == pytest.approx(reduced.peak_response_m, rel=1e-6)
    with pytest.raises(ValueError, match="formulation"):
        design_dampers(params, FORCE, objective="h2", formulation="simultaneous", speeds=BAND)


def test_an_unreachable_margin_is_an_error_not_an_optimum():
    with pytest.raises(DesignError, match="stability margin") as info:
        design_dampers(preset("sakuma2008-table2", n_cars=3), FORCE, ["c_f"], speeds=BAND,
                       sigma=20.0, starts=2)
    assert len(info.value.statuses) == 2
    # a RunError: the command line prints one line and exits with status 1, as for every failed run
    assert isinstance(info.value, RunError)


def test_cli_reports_a_design_without_a_stable_optimum_in_one_line(capsys):
    assert main(["design-dampers", "--set", "n_cars=2", "--sigma", "50", "--starts", "1", "--json"]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert captured.err.startswith("trainss: failed: ") and "stability margin sigma = 50.0 1/s" in captured.err


def test_h2_objective_refuses_a_train_longer_than_its_lyapunov_solve_allows():
    nine = preset("sakuma2008-table2", n_cars=9)
    with pytest.raises(TooLargeError, match=r"n_cars = 9 .* allowed range 1\.\.8"):
        damper_problem(nine, FORCE, ["c_f"], objective="h2", speeds=BAND[:2])
    peak = damper_problem(nine, FORCE, ["c_f"], speeds=BAND[:2])
    with pytest.raises(TooLargeError, match=r"n_cars = 9 .* the H2 norm"):
        peak.h2(peak.baseline_values())


def test_failed_ipopt_run_reports_its_status():
    with pytest.raises(DesignError) as info:
        design_dampers(preset("sakuma2008-table2", n_cars=3), FORCE, speeds=BAND, max_iter=2, starts=2)
    assert info.value.statuses == ("Maximum_Iterations_Exceeded",) * 2
    assert "Maximum_Iterations_Exceeded" in str(info.value)


def test_time_simulation_settles_on_the_steady_state_of_the_optimum():
    params = preset("sakuma2008-table2", n_cars=3)
    design = design_dampers(params, FORCE, ["c_f", "c_b", "c_eta"], speeds=BAND, starts=1)
    check = design.verification
    assert check.verified
    assert check.casadi_vs_numpy < 1e-10
    assert check.simulation_vs_steady_state < 1e-6
    assert check.simulated_duration_s * -check.spectral_abscissa > 13  # transients decayed


@pytest.mark.parametrize("options", [dict(budget=1e5), dict(initial=()), dict(budgte=1e5)])
def test_pareto_front_refuses_keywords_it_would_drop(options):
    with pytest.raises(TypeError, match="pareto_front\\(\\) got unexpected keyword"):
        pareto_front(preset("sakuma2008-table2", n_cars=2), [1e5], FORCE, ["c_f"], speeds=BAND, **options)


@pytest.mark.slow
def test_pareto_front_does_not_rise_with_budget():
    params = preset("sakuma2008-table2", n_cars=3)
    front = pareto_front(params, [1e5, 2e5, 4e5, 8e5], FORCE, ["c_f", "c_b", "c_eta"], speeds=BAND,
                         starts=2)
    peaks = front.peak_response_m
    assert np.all(np.isfinite(peaks))
    assert np.all(np.diff(peaks) <= 1e-6 * peaks[:-1])
    # a budget above Table 2's (3 cars x 2 x 7.66e4 = 4.6e5) beats Table 2
    assert front.baseline_budget == pytest.approx(4.596e5)
    assert peaks[-1] < front.baseline_peak_m


def test_damper_locus_matches_eigenvalues_and_moves_continuously():
    params = preset("sakuma2008-table2", n_cars=3)
    values = np.linspace(0.0, 2e5, 41)
    data = damper_locus(params, "c_f", values)
    assert data.loci.shape == (41, 12)
    for i in (0, 20, 40):
        eigs = scipy.linalg.eigvals(np.asarray(control.ss(plant(params.replace(c_f=values[i]))).A))
        np.testing.assert_allclose(np.sort_complex(data.loci[i]), np.sort_complex(eigs), rtol=1e-9, atol=1e-9)
    # more support damping moves the least damped branch left at first
    assert data.loci[1].real.max() < data.loci[0].real.max()


@pytest.mark.slow
def test_damper_locus_labels_are_eigen_loci_and_do_not_depend_on_the_grid():
    """Table 2's 3-car train, c_f from 0 to 2e5 N s/m: two complex pairs reach the real axis and split
    (near 1.43e5 and 1.93e5). There the two real roots leave one point with one eigenvector, so no
    similarity tells the pair's members apart: the labels are a convention, which must not depend
    on the grid. (The former copy of the tracker in damper_locus and eigen_loci labelled these
    branches differently from 1.45e5 on, and eigen_loci's labels changed with the step.)"""
    params = preset("sakuma2008-table2", n_cars=3)
    coarse = np.linspace(0.0, 2e5, 41)
    data = damper_locus(params, "c_f", coarse)
    np.testing.assert_array_equal(data.loci, eigen_loci(params, parameter="c_f", values=coarse).eigenvalues)
    np.testing.assert_array_equal(data.gains, coarse)
    finer = {points: damper_locus(params, "c_f", np.linspace(0.0, 2e5, points)).loci for points in (81, 401)}
    for points, loci in finer.items():
        np.testing.assert_allclose(loci[::(points - 1) // 40], data.loci, rtol=0, atol=1e-9)
    # the convention: the member with Im s > 0 continues as the larger real eigenvalue
    before, after = data.loci[28], data.loci[29]  # c_f = 1.40e5 and 1.45e5
    upper = np.flatnonzero((before.imag > 0) & (after.imag == 0))
    assert upper.size == 1
    lower = np.flatnonzero(before == before[upper[0]].conjugate())
    assert after[upper[0]].real > after[lower[0]].real


@pytest.mark.parametrize("kwargs, match", [
    (dict(variables=["c_f", "k_b"]), "not a damper"),
    (dict(variables=["c_f", "c_f"]), "repeats"),
    (dict(bounds={"c_f": (2e5, 1e5)}), "lower bound is above the upper bound"),
    (dict(bounds={"c_eta": (0, 1e5)}, variables=["c_f"]), "not design variables"),
    (dict(budget=1e4, bounds={"c_f": (1e4, 1e5)}), "infeasible"),
    (dict(budget=-1.0), "budget"),
    (dict(variables=["c_eta"]), "budget = 'baseline' is 0"),
    (dict(layout="zigzag"), "layout"),
    (dict(objective="hinf"), "objective"),
    (dict(sigma=-0.1), "sigma"),
    (dict(speeds=[30.0, -1.0]), "speeds"),
])
def test_bad_input_is_a_clear_error(kwargs, match):
    kwargs.setdefault("speeds", BAND)
    with pytest.raises(ValueError, match=match):
        design_dampers(preset("sakuma2008-table2", n_cars=3), FORCE, **kwargs)


def test_bad_input_needing_the_train():
    with pytest.raises(ValueError, match="no joint"):
        design_dampers(preset("sakuma2008-table2", n_cars=1), FORCE, ["c_eta"], speeds=BAND, budget=1e5)
    with pytest.raises(ValueError, match="objective='h2'"):
        design_dampers(preset("sakuma2008-table2", n_cars=12), FORCE, objective="h2", speeds=BAND)


def test_cli_design_dampers_json(capsys):
    status = main(["design-dampers", "--preset", "sakuma2008-table2", "--vars", "c_f,c_b,c_eta,c_theta",
                   "--n-speeds", "7", "--starts", "2", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert status == 0
    assert set(out["baseline"]) == {"c_f", "c_b", "c_eta", "c_theta", "peak_response_m"}
    assert out["baseline"]["c_f"] == 7.66e4 and out["baseline"]["c_eta"] == 0.0
    assert out["optimum"]["peak_response_m"] < out["baseline"]["peak_response_m"]
    assert out["reduction_ratio"] == pytest.approx(
        out["optimum"]["peak_response_m"] / out["baseline"]["peak_response_m"])
    lo, hi = out["speeds_mps"]
    assert hi / lo == pytest.approx(1.1 / 0.9)
    assert out["verified"] is True


def test_cli_design_dampers_bad_input(capsys):
    assert main(["design-dampers", "--vars", "c_f,k_eta"]) == 2
    assert "not a damper" in capsys.readouterr().err
    assert main(["design-dampers", "--budget", "lots"]) == 2


def test_damper_problem_is_frozen_and_its_functions_read_only():
    import dataclasses

    prob = damper_problem(preset("sakuma2008-table2", n_cars=2), FORCE, ["c_f"], speeds=BAND[:2])
    with pytest.raises(dataclasses.FrozenInstanceError):
        prob.sigma = 0.0
    with pytest.raises(TypeError):  # the CasADi functions cannot be swapped behind the fields' back
        prob.functions["amp2"] = None
    # an H2 norm of a peak problem is built for the call, and leaves the problem as it was
    keys = set(prob.functions)
    values = prob.baseline_values()
    ref = control.system_norm(plant(prob.train(values))[["y[1]", "y[2]"], ["Fy[1]", "Fy[2]"]], 2)
    assert prob.h2(values) == pytest.approx(ref, rel=1e-8)
    assert set(prob.functions) == keys and "h2sq" not in keys
