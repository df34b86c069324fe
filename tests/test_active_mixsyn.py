"""Mixed-sensitivity H-infinity designs and reduced controllers, checked by routes other than the design's.

The augmented plant is compared with python-control's ``augw``; the closed loop is closed by its ``lft`` and
its norm computed by ``control.linfnorm`` (slycot) where installed, else by the Hamiltonian iteration; the
mixed-sensitivity bounds on S and K S are read on a frequency grid; the reduction's error is measured
against the balanced-truncation bound 2 sum(dropped Hankel singular values).
"""

from __future__ import annotations

import dataclasses
import importlib.util

import control
import numpy as np
import pytest
import scipy.linalg
from active_routes import hinf_closed_loop

from trainss import Hardware, design_active, preset
from trainss.active import MixsynWeights
from trainss.active.hinf import hinf_norm
from trainss.active.mixsyn import augmented_plant
from trainss.active.reduction import balanced_truncation
from trainss.errors import InputError

HAS_SLYCOT = importlib.util.find_spec("slycot") is not None
ONE_CAR = preset("sakuma2008-table2", n_cars=1)
TWO_CARS = preset("sakuma2008-table2", n_cars=2)
U = 100.0
W1 = control.tf([1.0], [1.0, 2.0])    # on S: large below about 0.3 Hz
W2 = control.tf([1.0], [1.0])          # on K S: 1 per kN and mm (and mm/s, mm/s^2) of the measurements
W3 = control.tf([0.5, 0.5], [1.0, 20.0])
QUICK = {"critical_scan_max": 150.0, "robustness": False, "certify_range": False, "method": "hinf"}
OMEGA = np.logspace(-2, 3, 500)
# python-control's augw builds on its own deprecated connect()
pytestmark = pytest.mark.filterwarnings(r"ignore:connect\(\) is deprecated:FutureWarning")


def _response(A, B, C, D, omega=OMEGA) -> np.ndarray:
    """(n_w, outputs, inputs) frequency response of a state-space system."""
    eye = np.eye(A.shape[0])
    return np.stack([C @ np.linalg.solve(1j * w * eye - A, B) + D for w in omega])


def _plant(design, U_mps: float) -> control.StateSpace:
    """The design plant from the commands to the measurements (design units), without the field's filters."""
    model = design.schedule.setting.design_model(U_mps)
    n = model.n_plant
    return control.ss(model.A[:n, :n], model.B_u[:n], model.C_m[:, :n], model.D_m)


def _mixsyn_loop(design, U_mps: float, weights) -> control.StateSpace:
    """[W1 S; W2 K S; W3 T] by augw and lft; augw's controller sees e = -y, the design's sees y."""
    P = control.augw(_plant(design, U_mps), *weights)
    A_k, B_k, C_k, D_k = design.schedule.designs[list(design.schedule.speeds_mps).index(U_mps)][:4]
    return P.lft(control.ss(A_k, -B_k, C_k, D_k), C_k.shape[0], B_k.shape[1])


@pytest.fixture(scope="module")
def mixsyn_design():
    # sigma = 0: the bounds then hold on the imaginary axis itself
    return design_active(ONE_CAR, speeds=[U], sigma=0.0, hinf_weights=MixsynWeights(W1=W1, W2=W2), **QUICK)


@pytest.fixture(scope="module")
def reduced_designs():
    # 26 states, 6 of them (the W_d filters') of zero Hankel singular value: 20 is the smallest exact order
    return {order: design_active(ONE_CAR, speeds=[U], controller_order=order, **QUICK) for order in (4, 6, 12, 20, 26)}


def test_the_augmented_plant_is_control_augw_s():
    rng = np.random.default_rng(7)
    A = rng.normal(size=(4, 4)) - 3 * np.eye(4)
    B, C, D = rng.normal(size=(4, 2)), rng.normal(size=(3, 4)), rng.normal(size=(3, 2))
    weights = MixsynWeights(W1=W1, W2=W2, W3=W3)
    g = augmented_plant(A, B, C, D, weights)
    ours = _response(g.A, np.hstack([g.B1, g.B2]), np.vstack([g.C1, g.C2]),
                     np.block([[np.zeros((g.C1.shape[0], 3)), g.D12], [g.D21, g.D22]]))
    P = control.augw(control.ss(A, B, C, D), W1, W2, W3)
    theirs = _response(*(np.asarray(m) for m in (P.A, P.B, P.C, P.D)))
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-12)


def test_a_mixsyn_design_achieves_its_gamma_by_an_independent_norm(mixsyn_design):
    info = mixsyn_design.schedule.designs[0][4]
    assert info["weights"]["mixsyn"]["W1"] == {"num": [1.0], "den": [1.0, 2.0]}
    assert mixsyn_design.schedule.to_dict()["hinf"][0]["weights"]["mixsyn"]["W3"] is None
    loop = _mixsyn_loop(mixsyn_design, U, (W1, W2, None))
    assert np.max(control.poles(loop).real) < 0
    A, B, C = (np.asarray(m) for m in (loop.A, loop.B, loop.C))
    assert np.all(np.asarray(loop.D) == 0)
    norm = float(control.linfnorm(loop)[0]) if HAS_SLYCOT else hinf_norm(A, B, C)[0]
    assert norm <= info["gamma"] * (1 + 1e-3)
    assert norm == pytest.approx(info["achieved_norm"], rel=1e-5)
    assert info["gamma_optimal"] <= info["achieved_norm"] <= info["gamma"] < info["lqg_norm"]


@pytest.mark.parametrize("hardware", [Hardware(delay_s=1e-3), Hardware(actuator_lag_hz=10.0, delay_s=1e-3,
                                                                       sample_hz=500.0)],
                         ids=["delay", "lag-delay-sampled"])
def test_a_mixsyn_design_with_a_delay_or_sampling_is_verified_and_stable(hardware):
    """Where scipy's pencil solver refuses the Y equation (its solution 0), the Hamiltonian's Schur form
    solves it: the delayed design's norm, by augw and lft around its own plant (the Pade states in it), is
    within its gamma, the delay costs gamma (above the ideal loop's max|W1| = 0.5), and the loop, sampled
    or not, is stable at every check speed."""
    design = design_active(ONE_CAR, speeds=[U], sigma=0.0, hinf_weights=MixsynWeights(W1=W1, W2=W2),
                           hardware=hardware, **QUICK)
    info = design.schedule.designs[0][4]
    assert design.stable and 0.5 < info["gamma_optimal"] < info["lqg_norm"]
    if hardware.sampled:
        return  # the sampled controller is the ZOH of the continuous one; its loop is checked above
    loop = _mixsyn_loop(design, U, (W1, W2, None))
    norm = float(control.linfnorm(loop)[0]) if HAS_SLYCOT else hinf_norm(*(np.asarray(m) for m in
                                                                           (loop.A, loop.B, loop.C)))[0]
    assert norm <= info["gamma"] * (1 + 1e-3)


@pytest.mark.parametrize("seed", range(4))
def test_the_schur_route_solves_the_riccati_equation_scipy_solves(seed):
    """On random stabilizable problems, an LQ one (R > 0) and an H-infinity one (R indefinite, gamma
    large enough), the Hamiltonian's Schur form gives scipy's stabilizing solution."""
    from trainss.active.hinf import _riccati_by_schur

    rng = np.random.default_rng(seed)
    n, m1, m2 = 6, 2, 2
    A = rng.normal(size=(n, n)) - 2 * np.eye(n)
    B1, B2, C1 = rng.normal(size=(n, m1)), rng.normal(size=(n, m2)), rng.normal(size=(3, n))
    B = np.hstack([B1, B2])
    for R in (np.eye(m1 + m2), np.diag([-100.0] * m1 + [1.0] * m2)):
        S = 0.1 * rng.normal(size=(n, m1 + m2))
        expected = scipy.linalg.solve_continuous_are(A, B, C1.T @ C1, R, s=S)
        ours = _riccati_by_schur(A, B, C1.T @ C1, R, S)
        np.testing.assert_allclose(ours, expected, rtol=1e-8, atol=1e-10 * np.abs(expected).max())


def test_s_and_ks_are_below_gamma_over_their_weights(mixsyn_design):
    # the defining property of mixed sensitivity: |W1| sigma_max(S) <= gamma and |W2| sigma_max(K S) <= gamma
    gamma = mixsyn_design.schedule.designs[0][4]["gamma"]
    G = _plant(mixsyn_design, U)
    A_k, B_k, C_k, D_k = mixsyn_design.schedule.designs[0][:4]
    G_w = _response(*(np.asarray(m) for m in (G.A, G.B, G.C, G.D)))
    K_w = -_response(A_k, B_k, C_k, D_k)  # u = K y is u = -K e
    eye = np.eye(G_w.shape[1])
    S = np.linalg.inv(eye[None] + G_w @ K_w)
    s_max = np.linalg.norm(S, 2, axis=(1, 2))
    ks_max = np.linalg.norm(K_w @ S, 2, axis=(1, 2))
    w1, w2 = (np.abs(control.frequency_response(w, OMEGA).magnitude).ravel() for w in (W1, W2))
    assert np.all(s_max <= gamma / w1 * (1 + 1e-6))
    assert np.all(ks_max <= gamma / w2 * (1 + 1e-6))
    # six measurements and two commands: G K has rank 2, so S keeps a unit singular value at every frequency
    # and no controller gets below max |W1|, which the bisected optimum reaches
    assert np.all(s_max >= 1 - 1e-9)
    optimum = mixsyn_design.schedule.designs[0][4]["gamma_optimal"]
    assert np.max(w1) * (1 - 1e-6) <= optimum <= np.max(w1) * (1 + 1e-3)


def test_a_mixsyn_design_of_two_cars_with_the_sigma_shift_is_stable():
    weights = MixsynWeights(W1=W1, W2=W2, W3=control.tf([0.1], [1.0]))
    d = design_active(TWO_CARS, speeds=[U], actuators=[2], hinf_weights=weights, **QUICK)
    assert d.stable and np.all(d.closed_loop_abscissa < 0)
    # the sigma shift: every closed-loop pole at the schedule speed left of -sigma
    assert d.schedule.abscissa(U) <= -d.sigma * (1 - 1e-6)
    info = d.schedule.to_dict()["hinf"][0]
    assert info["achieved_norm"] <= info["gamma"] * (1 + 1e-3)


def test_mixsyn_weights_are_checked_before_any_work():
    with pytest.raises(InputError, match=r"hinf_weights is for method='hinf'; method = 'lqg'"):
        design_active(ONE_CAR, speeds=[U], hinf_weights=MixsynWeights(W1=W1, W2=W2), method="lqg")
    with pytest.raises(InputError, match=r"MixsynWeights.W1 has feedthrough 1.0; allowed: 0"):
        MixsynWeights(W1=control.tf([1.0, 1.0], [1.0, 2.0]))
    with pytest.raises(InputError, match=r"all None"):
        MixsynWeights()
    with pytest.raises(InputError, match=r"MixsynWeights.W2 has 2 outputs"):
        MixsynWeights(W2=control.ss([], [], [], np.eye(2)))
    with pytest.raises(InputError, match=r"hinf_weights.W1 has a pole at Re\(s\) = -0.1 1/s; allowed: every pole "
                                         r"at Re\(s\) < -sigma = -0.5"):
        design_active(ONE_CAR, speeds=[U], hinf_weights=MixsynWeights(W1=control.tf([1.0], [1.0, 0.1]), W2=W2),
                      **QUICK)
    # W1 alone, strictly proper, leaves D12 = 0
    with pytest.raises(InputError, match=r"hinf_weights: D12 .* has rank 0, below the 2 commands"):
        design_active(ONE_CAR, speeds=[U], hinf_weights=MixsynWeights(W1=W1), **QUICK)


def test_the_reduced_controller_error_is_within_twice_the_dropped_hankel_values(reduced_designs):
    for order, d in reduced_designs.items():
        for design in d.schedule.designs:
            r = design[4]["reduction"]
            hsv = np.asarray(r["hankel_singular_values"])
            assert r["error_bound"] == pytest.approx(2 * np.sum(hsv[r["order"] - r["unstable_kept"]:]), rel=1e-12)
            # a theorem; rounding adds a floor far below the largest Hankel value
            assert r["error_norm"] <= r["error_bound"] * (1 + 1e-6) + 1e-12 * hsv[0], order
            assert r["order"] == order and r["full_order"] == 26


def test_the_reduction_bound_holds_on_a_random_controller_with_an_unstable_part():
    rng = np.random.default_rng(3)
    stable = rng.normal(size=(10, 10))
    stable -= (np.max(np.linalg.eigvals(stable).real) + 0.2) * np.eye(10)
    # a pair at 0.5 +- 2j, coupled to the stable part, in random coordinates
    A = np.block([[stable, rng.normal(size=(10, 2))], [np.zeros((2, 10)), np.array([[0.5, 2.0], [-2.0, 0.5]])]])
    T = rng.normal(size=(12, 12))
    A = T @ A @ np.linalg.inv(T)
    B, C = rng.normal(size=(12, 3)), rng.normal(size=(2, 12))
    for order in (6, 8, 10):
        cut = balanced_truncation(A, B, C, order)
        assert cut.A.shape[0] == order and cut.unstable == 2
        (A_s, B_s, C_s), (A_r, B_r, C_r) = cut.stable, cut.stable_reduced
        # the whole controllers' difference, on a grid: the unstable part is kept, so it cancels
        error = np.max(np.linalg.norm(_response(A, B, C, 0) - _response(cut.A, cut.B, cut.C, 0), 2, axis=(1, 2)))
        assert error <= cut.tail_bound * (1 + 1e-6)
        measured = hinf_norm(np.block([[A_s, np.zeros((A_s.shape[0], A_r.shape[0]))],
                                       [np.zeros((A_r.shape[0], A_s.shape[0])), A_r]]),
                             np.vstack([B_s, B_r]), np.hstack([C_s, -C_r]))[0]
        assert error <= measured * (1 + 1e-6) and measured <= cut.tail_bound * (1 + 1e-6)
    with pytest.raises(InputError, match=r"order = 1 is out of range; allowed range: integers 2\.\.12 \(the "
                                         r"controller has 12 states, 2 of them unstable"):
        balanced_truncation(A, B, C, 1)


def test_reducing_to_the_full_order_or_dropping_only_zero_hankel_values_changes_nothing(reduced_designs):
    full = design_active(ONE_CAR, speeds=[U], **QUICK)
    for order in (20, 26):
        d = reduced_designs[order]
        for speed in d.schedule.speeds_mps:
            K_full, K_cut = (np.asarray(control.frequency_response(x.controller(float(speed)), OMEGA).complex)
                             for x in (full, d))
            np.testing.assert_allclose(K_cut, K_full, rtol=1e-6, atol=1e-9 * np.max(np.abs(K_full)))
        info = d.schedule.designs[0][4]["reduction"]
        assert info["order"] == order
        assert info["achieved_norm"] == pytest.approx(info["achieved_norm_full"], rel=1e-7)
        np.testing.assert_allclose(d.wd_ratio, full.wd_ratio, rtol=1e-6)
    # between them the states left would have zero Hankel value: they cannot be balanced
    with pytest.raises(InputError, match=r"controller_order = 23 is out of range; allowed range: integers 1\.\.20 "
                                         r"or 26 \(the controller's stable part has 6 states of zero Hankel"):
        design_active(ONE_CAR, speeds=[U], controller_order=23, **QUICK)


def test_a_reduced_design_is_stable_and_its_norm_is_independently_computed(reduced_designs):
    d = reduced_designs[12]
    assert d.stable and np.all(d.closed_loop_abscissa < 0)
    for speed, design in zip(d.schedule.speeds_mps, d.schedule.designs):
        r = design[4]["reduction"]
        loop = hinf_closed_loop(d, float(speed))
        assert loop.nstates == 26 + 12
        A, B, C = (np.asarray(m) for m in (loop.A, loop.B, loop.C))
        norm = float(control.linfnorm(loop)[0]) if HAS_SLYCOT else hinf_norm(A, B, C)[0]
        assert norm == pytest.approx(r["achieved_norm"], rel=1e-5)
        # no controller beats the bisected optimum (to its tolerance); this one comes within 1 % of the full one
        assert design[4]["gamma_optimal"] * (1 - 2e-4) <= r["achieved_norm"] <= 1.01 * r["achieved_norm_full"]
        assert r["max_real_part_per_s"] < -d.sigma
    # cut to 6 states the loop stays stable but not left of -sigma: its shifted norm is reported unbounded
    r = reduced_designs[6].schedule.designs[0][4]["reduction"]
    assert -reduced_designs[6].sigma < r["max_real_part_per_s"] < 0 and r["achieved_norm"] == np.inf


def test_controller_order_is_checked_before_any_work():
    for order in (0, 27, -3):
        with pytest.raises(InputError, match=rf"controller_order = {order} is out of range; allowed range: integers"):
            design_active(ONE_CAR, speeds=[U], controller_order=order, **QUICK)
    with pytest.raises(InputError, match=r"controller_order = 27 is out of range; allowed range: integers 1\.\.26"):
        design_active(ONE_CAR, speeds=[U], controller_order=27, **QUICK)
    with pytest.raises(InputError, match=r"controller_order = 4 is for method='hinf'; method = 'lqg'"):
        design_active(ONE_CAR, speeds=[U], controller_order=4)
    with pytest.raises(InputError, match=r"controller_order = 2.0 is out of range"):
        design_active(ONE_CAR, speeds=[U], controller_order=2.0, **QUICK)


@pytest.mark.skipif(not HAS_SLYCOT, reason="control.balred needs slycot")
def test_balanced_truncation_agrees_with_control_balred():
    rng = np.random.default_rng(5)
    A = rng.normal(size=(10, 10))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.3) * np.eye(10)
    B, C = rng.normal(size=(10, 2)), rng.normal(size=(2, 10))
    cut = balanced_truncation(A, B, C, 5)
    theirs = control.balred(control.ss(A, B, C, 0), 5, method="truncate")
    np.testing.assert_allclose(_response(cut.A, cut.B, cut.C, 0),
                               _response(*(np.asarray(m) for m in (theirs.A, theirs.B, theirs.C, theirs.D))),
                               rtol=1e-6, atol=1e-9)


def test_the_cli_takes_mixsyn_weights_and_a_controller_order(capsys):
    import json

    from trainss.cli import main

    argv = ["design-active", "--set", "n_cars=1", "--speeds", "100:100:1", "--critical-scan-max", "150",
            "--method", "hinf", "--mixsyn-w1", "1,0.3", "--mixsyn-w2", "1", "--controller-order", "6", "--json"]
    assert main(argv) == 0
    info = json.loads(capsys.readouterr().out)["schedule"]["hinf"][0]
    assert info["weights"]["mixsyn"]["W2"] == {"num": [1.0], "den": [1.0]} and info["weights"]["mixsyn"]["W3"] is None
    assert info["reduction"]["full_order"] == 10 and info["reduction"]["order"] == 6
    assert info["reduction"]["error_norm"] <= info["reduction"]["error_bound"]
    assert main(argv[:-3] + ["--controller-order", "11"]) == 2
    assert "controller_order = 11 is out of range; allowed range: integers 1..10" in capsys.readouterr().err
    assert main(argv[:9] + ["--mixsyn-w1", "1,0"]) == 2
    assert "--mixsyn-w1 '1,0' is not K or K,F_HZ (F_HZ > 0)" in capsys.readouterr().err


def test_a_reduced_controller_that_destabilises_its_loop_is_refused(monkeypatch):
    from trainss.active import schedule

    def destabilising(*args, **kwargs):
        cut = balanced_truncation(*args, **kwargs)
        # the reduced controller with its feedback's sign turned: a loop the check must catch
        return dataclasses.replace(cut, B=-10 * cut.B)

    monkeypatch.setattr(schedule, "balanced_truncation", destabilising)
    with pytest.raises(InputError, match=r"controller_order = 12: the reduced H-infinity controller's closed loop at "
                                         r"U = 100 m/s is unstable \(largest Re\(s\) [0-9.e+-]+ 1/s\)"):
        design_active(ONE_CAR, speeds=[U], controller_order=12, **QUICK)
