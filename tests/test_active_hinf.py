"""The verified H-infinity synthesis: gamma continuous in the problem, every controller's norm checked.

The three problems are the issue's: Table 2 at 102.3 m/s, actuators on the tail car, and the same with
acceleration_scale * (1 + 1e-6) and sigma * (1 + 1e-9), on which SB10AD's "optimal" gamma was 0.114, 0.031
and 0.198 and its controllers no better than the LQG loop. The closed loop T_zw is built here by
python-control's lft from the generalized plant and the controller, and its norm computed by
control.linfnorm (slycot's AB13DD) where slycot is installed, else by the Hamiltonian test of ours.
"""

from __future__ import annotations

import importlib.util

import control
import numpy as np
import pytest
from active_routes import hinf_closed_loop

from trainss import design_active, preset
from trainss.active.hinf import GeneralizedPlant, hinf_norm, hinf_synthesis, is_below
from trainss.active.schedule import generalized_plant

HAS_SLYCOT = importlib.util.find_spec("slycot") is not None
TABLE2 = preset("sakuma2008-table2")
PROBLEMS = {"issue": {}, "acceleration_scale": {"acceleration_scale": 0.1 * (1 + 1e-6)},
            "sigma": {"sigma": 0.5 * (1 + 1e-9)}}


@pytest.fixture(scope="module")
def designs():
    return {name: design_active(TABLE2, speeds=[TABLE2.U], critical_scan_max=TABLE2.U, actuators=[5],
                                method="hinf", robustness=False, certify_range=False, **change)
            for name, change in PROBLEMS.items()}


@pytest.mark.slow
def test_gamma_is_continuous_in_the_problem(designs):
    gammas = {name: d.schedule.designs[0][4]["gamma_optimal"] for name, d in designs.items()}
    reference = gammas["issue"]
    for name, gamma in gammas.items():
        assert gamma == pytest.approx(reference, rel=1e-3), name
    # and so are the comfort and the forces the controllers give
    for d in designs.values():
        np.testing.assert_allclose(d.wd_ratio[4], designs["issue"].wd_ratio[4], rtol=1e-3)


@pytest.mark.slow
def test_every_returned_controller_achieves_its_gamma_by_an_independent_norm(designs):
    for name, d in designs.items():
        info = d.schedule.designs[0][4]
        loop = hinf_closed_loop(d, TABLE2.U)
        assert np.max(control.poles(loop).real) < 0, name
        if HAS_SLYCOT:
            norm = float(control.linfnorm(loop)[0])
            assert norm <= info["gamma"] * (1 + 1e-3), name
            assert norm == pytest.approx(info["achieved_norm"], rel=1e-5), name
        A, B, C = (np.asarray(m) for m in (loop.A, loop.B, loop.C))
        assert np.all(np.asarray(loop.D) == 0) and is_below(A, B, C, info["gamma"] * (1 + 1e-3)), name
        # the optimum is a full-information bound here: the controller at 1 % above it reaches it, and the
        # LQG loop comes within 1 % of it
        assert info["gamma_optimal"] <= info["achieved_norm"] <= info["gamma"]
        assert info["lqg_norm"] == pytest.approx(info["gamma_optimal"], rel=0.01)


@pytest.mark.slow
def test_below_the_bisected_gamma_no_controller_is_verified(designs):
    d = designs["issue"]
    s = d.schedule.setting
    g = generalized_plant(s.design_model(TABLE2.U), s.layout, s.weights.sigma)
    info = d.schedule.designs[0][4]
    solution = hinf_synthesis(g, info["gamma"], "here")
    assert solution.gamma_opt == pytest.approx(info["gamma_optimal"], rel=2e-4)
    # the test the bisection rests on: at gamma 1 % below the optimum the Riccati conditions fail
    from trainss.active import hinf

    assert hinf._verified(g, hinf._normalised(g), 0.99 * info["gamma_optimal"]) is None
    assert hinf._verified(g, hinf._normalised(g), 1.01 * info["gamma_optimal"]) is not None


@pytest.mark.skipif(not HAS_SLYCOT, reason="control.linfnorm needs slycot")
def test_hinf_norm_equals_linfnorm_on_random_stable_systems():
    rng = np.random.default_rng(4)
    for n, m, p in ((4, 1, 1), (12, 3, 2), (30, 4, 5)):
        A = rng.normal(size=(n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + 0.05) * np.eye(n)   # lightly damped: a sharp peak
        B, C = rng.normal(size=(n, m)), rng.normal(size=(p, n))
        ours, _ = hinf_norm(A, B, C)
        assert ours == pytest.approx(float(control.linfnorm(control.ss(A, B, C, 0))[0]), rel=1e-6)


def test_a_problem_without_a_verified_controller_is_a_clear_error_with_the_gamma_range():
    # an unstabilisable generalized plant: a mode at s = +1 that neither input moves
    A = np.diag([1.0, -1.0])
    g = GeneralizedPlant(A=A, B1=np.array([[0.0], [1.0]]), B2=np.array([[0.0], [1.0]]),
                         C1=np.array([[1.0, 1.0], [0, 0]]), C2=np.array([[1.0, 1.0]]), D12=np.array([[0.0], [1.0]]),
                         D21=np.array([[1.0]]), D22=np.zeros((1, 1)))
    with pytest.raises(ValueError, match=r"method = 'hinf': no gamma in \[1, 1000\] gives a verified"):
        hinf_synthesis(g, 1.0, "here")
