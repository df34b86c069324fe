"""Margins of the active suspension's loop: each equal to an independent route.

- disk margins: `control.disk_margins` of the loop built by python-control from the design's plant and
  controller (series and negative feedback), on a dense grid around the reported frequency;
- the delay margin of a continuous loop: the delay at which the loop with a Pade approximant of the delay
  (orders 8 and 12) in every command channel goes unstable, bisected on its eigenvalues;
- the delay margin of a sampled loop: the extra delay at which the sampled loop with the delay taken
  exactly (modified z-transform) goes unstable, bisected on its spectral radius;
- the loop transfers and the parametric check: the same loops by python-control.
"""

from __future__ import annotations

import importlib.util
import math

import control
import numpy as np
import pytest

from trainss import Hardware, design_active, plant, preset, speed_model
from trainss.active.loops import applied, discretise
from trainss.active.robustness import loop_response
from trainss.active.schedule import close

HAS_SLYCOT = importlib.util.find_spec("slycot") is not None
TWO_CARS = preset("sakuma2008-table2", n_cars=2)


@pytest.fixture(scope="module")
def continuous():
    return design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], critical_scan_max=300.0,
                         check_step=10.0, hardware=Hardware(actuator_lag_hz=30.0))


@pytest.fixture(scope="module")
def sampled():
    return design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], critical_scan_max=300.0,
                         check_step=10.0, hardware=Hardware(actuator_lag_hz=10.0, delay_s=1e-3, sample_hz=500.0))


@pytest.mark.slow
def test_the_closed_loop_with_lagged_actuators_outputs_the_applied_forces(continuous):
    # main: TypeError, a local bool named `applied` hid trainss.active.loops.applied (found by mypy)
    loop = continuous.closed_loop(100.0, "floor")
    commands = continuous.schedule.setting.layout.actuator_names
    assert loop.output_labels[-len(commands):] == [applied(name) for name in commands]
    assert control.poles(loop).real.max() < 0


def _loops_by_control(design, U):
    """L at the actuators and at the sensors, -K P and -P K, from python-control's series."""
    P = design.schedule.plant(U)
    K = design.controller(U)
    P_yu = P[list(K.input_labels), list(K.output_labels)]
    if design.schedule.dt is not None:
        d = design.schedule.discrete_plant(U)
        P_yu = control.ss(d.Phi, d.Gamma, d.C, d.D, design.schedule.dt)
    return {"actuators": -1 * control.series(P_yu, K), "sensors": -1 * control.series(K, P_yu)}


@pytest.mark.slow
@pytest.mark.skipif(not HAS_SLYCOT, reason="MIMO disk margins need slycot's mu bound")
@pytest.mark.parametrize("which", ["continuous", "sampled"])
def test_reported_disk_margins_equal_control_disk_margins(which, request):
    design = request.getfixturevalue(which)
    r = design.robustness
    for i in (0, r.speeds_mps.size - 1):
        U = float(r.speeds_mps[i])
        loops = _loops_by_control(design, U)
        for at in ("actuators", "sensors"):
            m = getattr(r, at)[i]
            w = 2 * np.pi * m.disk_frequency_hz
            top = 2 * np.pi * 1e4 if design.schedule.dt is None else np.pi / design.schedule.dt
            omega = np.concatenate([w * np.geomspace(0.8, 1.25, 201), np.geomspace(2 * np.pi * 1e-3, 0.999 * top, 300)])
            alpha, gain, phase = control.disk_margins(loops[at], np.sort(omega))
            assert m.disk_alpha == pytest.approx(alpha, rel=1e-4), (U, at)
            assert m.disk_gain_db == pytest.approx(gain, rel=1e-3), (U, at)
            assert m.disk_phase_deg == pytest.approx(phase, rel=1e-3), (U, at)


@pytest.mark.slow
def test_loop_transfers_equal_python_controls(continuous, sampled):
    for design in (continuous, sampled):
        U = 100.0
        loops = _loops_by_control(design, U)
        omega = 2 * np.pi * np.array([0.3, 2.0, 11.0, 70.0])
        for at, loop in loops.items():
            ours = loop_response(design.schedule, U, at, omega)
            theirs = np.moveaxis(loop.frequency_response(omega).complex, 2, 0)
            np.testing.assert_allclose(ours, theirs, rtol=2e-6, atol=1e-9 * np.abs(theirs).max())


def _pade_loop_abscissa(design, U, delay, order):
    """Largest Re(s) of the loop with a Pade delay of ``delay`` in every command channel."""
    P = design.schedule.plant(U)
    K = design.controller(U)
    P_yu = P[list(K.input_labels), list(K.output_labels)]
    pade = control.ss(control.tf(*control.pade(delay, order)))
    channels = control.append(*([pade] * K.noutputs))
    loop = control.feedback(control.series(channels, P_yu), K, sign=+1)
    return float(np.max(control.poles(loop).real))


@pytest.mark.slow
def test_continuous_delay_margin_equals_a_pade_sweep(continuous):
    r = continuous.robustness
    for i in (1, r.speeds_mps.size - 1):
        U = float(r.speeds_mps[i])
        margin = r.actuators[i].delay_margin_s
        assert math.isfinite(margin) and margin == pytest.approx(r.sensors[i].delay_margin_s, rel=1e-9)
        found = []
        for order in (8, 12):
            lo, hi = 0.5 * margin, 1.5 * margin
            assert _pade_loop_abscissa(continuous, U, lo, order) < 0 < _pade_loop_abscissa(continuous, U, hi, order)
            while hi - lo > 1e-6 * margin:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if _pade_loop_abscissa(continuous, U, mid, order) < 0 else (lo, mid)
            found.append(0.5 * (lo + hi))
        assert found[0] == pytest.approx(found[1], rel=1e-4)   # the Pade approximants have converged
        assert margin == pytest.approx(found[1], rel=1e-4)


def _sampled_radius(design, U, extra):
    """Spectral radius of the sampled loop with the delay + ``extra``, taken exactly."""
    p = design.schedule.loop_plant(U)
    hardware = design.hardware
    d = discretise(p.A, p.B_u, p.C_y, p.D_yu, hardware.dt, hardware.delay_s + extra)
    A_k, B_k, C_k, _ = design.schedule.controller_matrices(U)
    return float(np.max(np.abs(np.linalg.eigvals(close(d.Phi, d.Gamma, d.C, d.D, A_k, B_k, C_k)))))


@pytest.mark.slow
def test_sampled_delay_margin_is_an_exact_discrete_delay_sweep(sampled):
    """The reported margin is exact for whole samples of extra delay (z^-k); for a fractional one the
    sampled plant's modified z-transform differs from e^{-j w tau} by the hold's images, a small share when
    the actuator's lag filters them: the exact sweep agrees to 1 %."""
    r = sampled.robustness
    for i in (1, r.speeds_mps.size - 1):
        U = float(r.speeds_mps[i])
        margin = r.actuators[i].delay_margin_s
        lo, hi = 0.0, 2 * margin
        assert _sampled_radius(sampled, U, lo) < 1 < _sampled_radius(sampled, U, hi)
        # a scan first (the radius is continuous in the delay), then bisection of the first crossing
        grid = np.linspace(0.0, hi, 41)
        radii = np.array([_sampled_radius(sampled, U, t) for t in grid])
        k = int(np.argmax(radii >= 1))
        lo, hi = grid[k - 1], grid[k]
        while hi - lo > 1e-7:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _sampled_radius(sampled, U, mid) < 1 else (lo, mid)
        assert margin == pytest.approx(0.5 * (lo + hi), rel=1e-2)


@pytest.mark.slow
def test_a_stable_sampled_design_with_lag_delay_and_sampling_has_positive_margins(sampled):
    r = sampled.robustness
    assert sampled.stable and sampled.certificate.certified and r.positive
    for at in ("actuators", "sensors"):
        assert np.all(r.values(at, "delay_margin_s") > 1e-3)
        assert np.all(r.values(at, "gain_margin_db") > 1.0)


@pytest.mark.slow
def test_parametric_uncertainty_is_the_worst_corner_of_independent_plants():
    spreads = {"rho_car": 0.1, "C_N": 0.2}
    design = design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], critical_scan_max=300.0,
                           check_step=10.0, uncertainty=spreads)
    r = design.robustness
    assert r.corners == 4
    i = r.speeds_mps.size - 1
    U = float(r.speeds_mps[i])
    A_k, B_k, C_k, _ = design.schedule.controller_matrices(U)
    worst = -math.inf
    for rho in (1 - 0.1, 1 + 0.1):
        for cn in (1 - 0.2, 1 + 0.2):
            params = TWO_CARS.replace(rho_car=TWO_CARS.rho_car * rho, C_N=TWO_CARS.C_N * cn)
            train = plant(speed_model(params), ("strokes", "supports", "floor"), U=U, inputs="actuators",
                          actuators=[2])
            y = [train.output_labels.index(name) for name in design.schedule.measurements]
            A, B, C, D = (np.asarray(m) for m in (train.A, train.B, train.C, train.D))
            worst = max(worst, float(np.max(np.linalg.eigvals(close(A, B, C[y], D[y], A_k, B_k, C_k)).real)))
    assert r.uncertain_abscissa[i] == pytest.approx(worst, rel=1e-9, abs=1e-12)
