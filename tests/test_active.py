import math
import os
import subprocess
import sys

import control
import numpy as np
import pytest

from trainss import (
    BuffetingForce,
    TravellingForce,
    buffeting_forces,
    design_active,
    lti_response,
    plant,
    preset,
    speed_model,
    steady_state,
)

TWO_CARS = preset("sakuma2008-table2", n_cars=2)


@pytest.fixture(scope="module")
def lqg():
    """Actuators on the tail car of a two-car Table 2 train, scheduled 0-300 m/s."""
    return design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0, 300.0], actuators=[2], critical_scan_max=500.0)


def _closed_loop_by_hand(design, U):
    """x' = A x + B_u u + B_F F, y = C_y x + D_yu u (the sensors), x_k' = A_k x_k + B_k y, u = C_k x_k."""
    train = plant(speed_model(design.params), ("strokes", "supports", "floor"), U=U,
                  inputs=("forces", "actuators"), actuators=design.actuators)
    ctrl = design.controller(U)
    assert not np.any(ctrl.D)  # LQG: strictly proper
    rows = [train.output_labels.index(name) for name in ctrl.input_labels]
    n_f = 2 * design.params.n_cars
    A, B, C, D = (np.asarray(m) for m in (train.A, train.B, train.C, train.D))
    B_u, C_y, D_yu = B[:, n_f:], C[rows], D[rows][:, n_f:]
    A_k, B_k, C_k = (np.asarray(m) for m in (ctrl.A, ctrl.B, ctrl.C))
    return np.block([[A, B_u @ C_k], [B_k @ C_y, A_k + B_k @ D_yu @ C_k]])


@pytest.mark.slow
def test_closed_loop_meets_the_design_margin_at_grid_speeds_and_is_stable_between(lqg):
    # at every grid speed every pole has Re(s) <= -sigma (the sigma-shifted Riccati equations)
    for U in lqg.schedule_speeds_mps:
        poles = control.poles(lqg.closed_loop(float(U), "centre"))
        assert poles.real.max() <= -lqg.sigma + 1e-7
    assert lqg.stable and lqg.closed_loop_abscissa.max() < -0.25
    assert lqg.check_speeds_mps[0] == 0.0 and lqg.check_speeds_mps[-1] == 300.0
    # the interconnection (python-control) and the loop closed by hand have the same spectrum
    for U in (37.0, 102.3, 251.0):
        by_hand = np.sort_complex(np.linalg.eigvals(_closed_loop_by_hand(lqg, U)))
        linked = np.sort_complex(control.poles(lqg.closed_loop(U, "centre")))
        np.testing.assert_allclose(by_hand, linked, rtol=1e-8, atol=1e-8)


@pytest.mark.slow
def test_tail_comfort_improves_and_the_force_limit_is_checked_at_every_speed(lqg):
    assert np.all(lqg.wd_ratio[1] < 0.5)
    assert np.all(lqg.actuator_rms_n < lqg.force_limit_n)
    # the head car carries no actuator: the tail car's control barely touches it
    assert np.all(np.abs(lqg.wd_ratio[0] - 1) < 0.1)
    data = lqg.to_dict()
    assert data["closed_loop"]["stable"]
    assert data["cars"][1]["ratio"]["rear"] == pytest.approx(lqg.wd_ratio[1, 2])
    # the field's force variance grows as U^4: with one force weight the actuators need far more than the
    # limit at 300 m/s, and the design reports it (the limit was once checked at the design speed only)
    report = lqg.per_speed
    force = report.force_rms_n.max(axis=(1, 2))
    assert np.all(np.diff(force[report.speeds_mps >= 50]) > 0)
    assert force[report.speeds_mps == 300.0][0] > 4 * lqg.force_limit_n
    assert not data["within_force_limit"] and not data["within_limits"] and not lqg.within_limits
    assert any("actuator RMS force exceeds its limit 5000 N" in line and "300" in line
               for line in data["per_speed"]["violations"])
    # the report at the design speed is the per-speed report's value there
    at = list(report.speeds_mps).index(lqg.params.U) if lqg.params.U in report.speeds_mps else None
    if at is not None:
        np.testing.assert_allclose(report.force_rms_n[at, 0], lqg.actuator_rms_n[0], rtol=1e-9)


@pytest.mark.slow
def test_critical_speeds_bracket_the_loss_of_stability(lqg):
    passive = lqg.critical_speed_passive_mps
    active = lqg.critical_speed_active_mps
    assert lqg.critical_type_passive == "divergence" and 300 < passive < 400
    assert active > 300.0  # stable over the scheduled range, gains held above it
    for U, unstable in ((active * (1 - 1e-3), False), (active * (1 + 1e-3), True)):
        assert (control.poles(lqg.closed_loop(U, "centre", hold=True)).real.max() >= 0) == unstable
    # beyond the designed range the controller is refused unless its hold is asked for
    with pytest.raises(ValueError, match=r"U = 310.0 is out of range; allowed range \[0, 300\] m/s"):
        lqg.controller(310.0)
    assert lqg.controller(310.0, hold=True).nstates == lqg.controller(300.0).nstates
    assert np.max(speed_model(TWO_CARS).eigenvalues([passive * 1.001]).real) > 0


def test_a_prohibitive_force_weight_leaves_the_passive_train():
    design = design_active(TWO_CARS, speeds=[100.0], actuators=[2], force_limit=1e-2, critical_scan_max=200.0)
    np.testing.assert_allclose(design.active_wd_rms_mps2, design.passive_wd_rms_mps2, rtol=1e-3)
    # the force is O(force_limit^2): weighing a newton like 0.1 m/s^2 allows almost nothing
    assert design.actuator_rms_n.max() < 1.0


@pytest.mark.slow
def test_time_simulation_of_the_closed_loop_matches_the_spectral_rms(lqg):
    """A seeded realisation of the field through the closed loop: sample RMS vs spectral RMS."""
    U = lqg.params.U
    loop = lqg.closed_loop(U, "comfort")
    names = ["a_wd_front[2]", "a_wd_rear[2]", "u_front[2]", "u_rear[2]"]
    spectral = lti_response(loop, lqg.params)
    dt, T, settle = 0.01, 400.0, 20.0
    t = np.arange(0.0, T + settle, dt)
    forces = buffeting_forces(lqg.params, BuffetingForce(), t, seed=3)
    out = control.forced_response(loop, t, forces.T)
    kept = t >= settle
    for name in names:
        i = loop.output_labels.index(name)
        sample = np.sqrt(np.mean(out.outputs[i, kept] ** 2))
        psd = spectral.psd[i]
        # the variance of a Gaussian process's sample variance over T is (int S^2 df / (int S df)^2) / T
        bandwidth = np.trapezoid(psd, spectral.f_hz) ** 2 / np.trapezoid(psd**2, spectral.f_hz)
        relative_sd = 0.5 / math.sqrt(bandwidth * T)
        assert sample == pytest.approx(spectral.rms[i], rel=4 * relative_sd), name


@pytest.mark.slow
def test_reported_rms_is_the_field_and_the_sensor_noise_of_an_independent_loop(lqg):
    # python-control's interconnect of the plant, the controller and a noise input per measurement: the field's
    # RMS by lti_response, the noise's by its H2 norm; the two are independent, so their variances add
    from active_routes import field_and_noise_rms

    routes = field_and_noise_rms(lqg, lqg.params.U)
    for k, point in enumerate(("front", "centre", "rear")):
        assert np.hypot(*routes[f"a_wd_{point}[2]"]) == pytest.approx(lqg.active_wd_rms_mps2[1, k], rel=1e-6)
    for k, end in enumerate(("front", "rear")):
        assert np.hypot(*routes[f"f_{end}[2]"]) == pytest.approx(lqg.actuator_rms_n[0, k], rel=1e-6)
        assert np.hypot(*routes[f"d_{end}[2]"]) == pytest.approx(lqg.active_stroke_rms_m[1, k], rel=1e-6)
    # the noise is a visible part of the comfort (the design left it out)
    assert routes["a_wd_front[2]"][1] > 0.2 * routes["a_wd_front[2]"][0]


@pytest.mark.slow
def test_ten_times_the_sensor_noise_changes_the_reported_rms_as_the_independent_loop_predicts(lqg):
    from active_routes import field_and_noise_rms

    noise = {"stroke": 1e-4, "velocity": 1e-3, "acceleration": 1e-2}
    loud = design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], sensor_noise=noise,
                         critical_scan_max=300.0, check_step=10.0, robustness=False)
    quiet, noisy = field_and_noise_rms(lqg, TWO_CARS.U), field_and_noise_rms(loud, TWO_CARS.U)
    for k, point in enumerate(("front", "centre", "rear")):
        name = f"a_wd_{point}[2]"
        assert np.hypot(*noisy[name]) == pytest.approx(loud.active_wd_rms_mps2[1, k], rel=1e-6)
        # the reported comfort grows with the noise as the independent loops' does (a factor near 3 here)
        predicted = np.hypot(*noisy[name]) / np.hypot(*quiet[name])
        assert loud.active_wd_rms_mps2[1, k] / lqg.active_wd_rms_mps2[1, k] == pytest.approx(predicted, rel=1e-6)
        assert predicted > 1.5
    # tenfold noise: the noise is now as large as the field's share of the tail car's comfort
    assert noisy["a_wd_rear[2]"][1] > 0.8 * noisy["a_wd_rear[2]"][0]


@pytest.mark.slow
def test_hinf_design_is_stable_and_improves_comfort():
    params = preset("sakuma2008-table2", n_cars=1)
    design = design_active(params, speeds=[50.0, 150.0], method="hinf", critical_scan_max=300.0)
    assert design.method == "hinf" and design.stable
    for U in design.schedule_speeds_mps:
        assert control.poles(design.closed_loop(float(U), "centre")).real.max() <= -design.sigma + 1e-6
    assert np.all(design.wd_ratio < 0.5) and np.all(design.actuator_rms_n < 5e3)


def test_lti_response_of_a_narrow_band_field_is_the_sinusoids_steady_state():
    # log-width s -> 0: the field is the paper's travelling sinusoid, RMS = amplitude / sqrt(2),
    # approached as s^2 (the response's curvature in ln f over the band)
    params = preset("sakuma2008-table2", n_cars=3)
    errors = []
    for width in (1e-3, 5e-4):
        field = BuffetingForce(log_width=width)
        response = lti_response(plant(params), params, field, f_hz=np.geomspace(*field.band_hz(params), 801))
        speed = field.convection_speed(params)
        sinusoid = TravellingForce(wavelength=speed / field.centre_frequency(params), speed=speed)
        amplitude = np.abs(steady_state(params, sinusoid).q_hat[0])
        errors.append(np.abs(response.rms / (amplitude / math.sqrt(2)) - 1).max())
        assert response.relative_change < 1e-6
    assert errors[1] < 3e-5
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="method = 'pid' is not valid"):
        design_active(TWO_CARS, method="pid")
    with pytest.raises(ValueError, match=r"actuators entry = 3 is out of range; allowed range: integers 1..2"):
        design_active(TWO_CARS, actuators=[3])
    with pytest.raises(ValueError, match=r"params.U = 0.0 is out of range"):
        design_active(TWO_CARS.replace(U=0.0))
    with pytest.raises(ValueError, match="speeds"):
        design_active(TWO_CARS, speeds=[100.0, 50.0])
    with pytest.raises(ValueError, match="speeds"):
        design_active(TWO_CARS, speeds=[-10.0, 50.0])
    with pytest.raises(ValueError, match="force_limit"):
        design_active(TWO_CARS, force_limit=0.0)
    with pytest.raises(ValueError, match="sensor_noise has unknown key"):
        design_active(TWO_CARS, sensor_noise={"strain": 1e-6})
    with pytest.raises(TypeError, match="field"):
        design_active(TWO_CARS, field=TravellingForce(wavelength=30.0))
    with pytest.raises(ValueError, match=r"U = -1.0 is out of range"):
        design_active(TWO_CARS, speeds=[100.0], critical_scan_max=200.0, robustness=False).controller(-1.0)
    with pytest.raises(ValueError, match="inputs must include Fy"):
        lti_response(plant(TWO_CARS, inputs="actuators"), TWO_CARS)
    with pytest.raises(ValueError, match="not stable"):
        lti_response(plant(TWO_CARS.replace(U=450.0)), TWO_CARS)


@pytest.mark.slow
def test_cli_design_active_prints_json_and_rejects_bad_cars(capsys):
    import json

    from trainss.cli import main

    assert main(["design-active", "--set", "n_cars=2", "--actuators", "2", "--speeds", "0:100:50",
                 "--critical-scan-max", "300", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["actuators"][0]["car"] == 2 and data["closed_loop"]["stable"]
    assert data["cars"][1]["ratio"]["rear"] < 0.5 and data["within_force_limit"] and data["within_limits"]
    assert data["margins"]["positive_margins"] and data["certificate"]["certified"]
    # up to 200 m/s the actuators need more than the limit: exit 1, saying where, with the JSON still printed
    assert main(["design-active", "--set", "n_cars=2", "--actuators", "2", "--speeds", "0:200:100",
                 "--critical-scan-max", "300", "--json"]) == 1
    out, err = capsys.readouterr()
    assert not json.loads(out)["within_force_limit"]
    assert err.startswith("trainss: actuator RMS force exceeds its limit 5000 N at ") and "200" in err
    assert main(["design-active", "--set", "n_cars=2", "--actuators", "3"]) == 2
    assert "actuators entry = 3 is out of range" in capsys.readouterr().err
    assert main(["design-active", "--actuators", "one"]) == 2


def test_too_much_work_is_refused_up_front():
    with pytest.raises(ValueError, match=r"check_step = 0.01 m/s gives"):
        design_active(TWO_CARS, speeds=[0.0, 400.0], check_step=0.01)
    with pytest.raises(ValueError, match="states"):
        design_active(preset("sakuma2008-table2", n_cars=60), speeds=[100.0])


def test_lti_response_agrees_with_buffeting_response_for_the_train():
    # two routes to the same statistics: a state-space frequency response here, block-tridiagonal
    # solves of the dynamic stiffness (on the buffeting module's modal grid) there
    from trainss import buffeting_response

    params = preset("sakuma2008-table2", n_cars=3)
    for field in (BuffetingForce(), BuffetingForce(coherence="corcos", kappa=3.0)):
        ours = lti_response(plant(params, ("centre", "comfort")), params, field)
        theirs = buffeting_response(params, field, [params.U])
        np.testing.assert_allclose(ours.rms[0:6:2], theirs.y_rms_m[0], rtol=1e-6)
        np.testing.assert_allclose(ours.rms[6:].reshape(3, 3), theirs.a_wd_rms_mps2[0], rtol=1e-6)


@pytest.mark.slow
def test_the_active_analysis_runs_on_the_base_install_without_slycot(tmp_path):
    """`trainss reproduce` must pass on `pip install -e .` alone: the H-infinity synthesis no longer needs
    slycot (its own Riccati tests), the MIMO disk margins do (mu's bound), and say so."""
    script = ("import sys; sys.modules['slycot'] = None\n"
              "from trainss.harness.analyses import active_table2\n"
              f"rows = active_table2.run({str(tmp_path)!r}, fast=True)\n"
              "print('|'.join(f'{r.quantity}={r.value}' for r in rows if r.quantity.startswith('H-inf')))\n"
              "print(all(r.agreement != 'fail' for r in rows))\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=900,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"})
    assert done.returncode == 0, done.stderr[-2000:]
    hinf, verdicts = done.stdout.strip().splitlines()[-2:]
    assert "H-inf, tail car: largest actuator RMS force=" in hinf and "not run" not in hinf
    assert verdicts == "True"
    assert (tmp_path / "active.png").stat().st_size > 0


@pytest.mark.slow
def test_the_modal_frequency_response_equals_direct_solves_across_frequency_blocks():
    # 80 outputs x 300 states: the modal products run on blocks of 87 frequencies, so 100 frequencies
    # take two blocks; every frequency must equal C (i omega - A)^-1 B + D solved directly
    from trainss.lti import _frequency_response
    rng = np.random.default_rng(3)
    n, n_out, n_in = 300, 80, 4
    A = rng.normal(size=(n, n)) / np.sqrt(n) - 2.0 * np.eye(n)
    B, C, D = rng.normal(size=(n, n_in)), rng.normal(size=(n_out, n)), rng.normal(size=(n_out, n_in))
    omega = np.linspace(0.0, 20.0, 100)
    direct = np.stack([C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D for w in omega])
    assert np.max(np.abs(_frequency_response(A, B, C, D, omega) - direct)) < 1e-10 * np.max(np.abs(direct))
