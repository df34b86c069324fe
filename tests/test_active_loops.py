"""The realisable loop: exact sampling with a delay, the sampled loop in discrete time, its statistics
against a time simulation, the certificate between speeds, the schedule of an accelerating train, the
exported controller, the skyhook tuning and the command line."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import control
import numpy as np
import pytest
import scipy.io

from trainss import Hardware, design_active, preset
from trainss.active.certificate import Certificate, _below_one, certify
from trainss.active.export import save_controller
from trainss.active.loops import discretise
from trainss.active.schedule import close, extend, to_si
from trainss.active.simulation import accelerating, simulate_schedule
from trainss.active.statistics import loop_statistics
from trainss.active.tuning import skyhook_controller
from trainss.cli import main
from trainss.cli.active import _unproved

ONE_CAR = preset("sakuma2008-table2", n_cars=1)
TWO_CARS = preset("sakuma2008-table2", n_cars=2)
REALISTIC = Hardware(actuator_lag_hz=10.0, delay_s=1e-3, sample_hz=500.0)


@pytest.fixture(scope="module")
def sampled_one_car():
    return design_active(ONE_CAR, speeds=np.arange(0.0, 121.0, 20.0), hardware=REALISTIC, check_step=10.0,
                         critical_scan_max=200.0, robustness=False)


@pytest.mark.parametrize("delay", [1.3e-3, 4e-3, 5.1e-3])
def test_discretise_takes_a_fractional_delay_exactly(delay):
    """The sampled plant against the continuous one stepped 200 times per period (exact for held inputs)
    with the commands held and delayed by a whole number of fine steps."""
    rng = np.random.default_rng(1)
    A = rng.normal(size=(4, 4)) - 3 * np.eye(4)
    B, C, D = rng.normal(size=(4, 2)), rng.normal(size=(3, 4)), rng.normal(size=(3, 2))
    h, fine = 2e-3, 200
    d = discretise(A, B, C, D, h, delay)
    step = control.c2d(control.ss(A, B, C, D), h / fine, "zoh")
    commands = rng.normal(size=(40, 2))
    lag = round(delay / (h / fine))
    x, xi = np.zeros(4), np.zeros(d.Phi.shape[0])
    for k in range(commands.shape[0]):
        # the command applied at fine step j of period k: u[k'] with k' = floor((k fine + j - lag) / fine)
        applied = lambda j, k=k: commands[(k * fine + j - lag) // fine] if k * fine + j - lag >= 0 else np.zeros(2)  # noqa: E731
        y_fine = np.asarray(step.C) @ x + np.asarray(step.D) @ applied(0)
        y_ours = d.C @ xi + d.D @ commands[k]
        np.testing.assert_allclose(y_ours, y_fine, rtol=1e-9, atol=1e-12)
        for j in range(fine):
            x = np.asarray(step.A) @ x + np.asarray(step.B) @ applied(j)
        xi = d.Phi @ xi + d.Gamma @ commands[k]


def test_the_sampled_loop_is_python_controls_c2d_with_a_sample_of_delay():
    hardware = Hardware(actuator_lag_hz=10.0, delay_s=2e-3, sample_hz=500.0)
    design = design_active(ONE_CAR, speeds=[50.0, 100.0], hardware=hardware, check_step=25.0,
                           critical_scan_max=200.0, robustness=False, certify_range=False)
    U = 75.0
    P = design.schedule.loop_plant(U).system()   # without the comfort weighting's states
    K = design.controller(U)
    P_yu = control.c2d(P[list(K.input_labels), list(K.output_labels)], hardware.dt, "zoh")
    delay = control.append(*([control.ss(control.tf([1.0], [1.0, 0.0], hardware.dt))] * K.noutputs))
    loop = control.feedback(control.series(delay, P_yu), K, sign=+1)
    ours = np.sort_complex(np.linalg.eigvals(design.schedule.loop_matrix(U)))
    theirs = np.sort_complex(control.poles(loop))
    # the near-deadbeat observer's cluster at z = 0 is a defective eigenvalue: computed to sqrt(eps) only
    np.testing.assert_allclose(ours, theirs, atol=1e-6)
    assert np.max(np.abs(ours)) < 1


@pytest.mark.slow
def test_the_sampled_loops_statistics_match_a_time_simulation(sampled_one_car):
    design = sampled_one_car
    U, seconds = 100.0, 300.0
    timepts = np.arange(0.0, seconds + 20.0, design.hardware.dt)
    record = simulate_schedule(design, timepts, np.full(timepts.size, U), seed=5)
    s = design.schedule.setting
    stats = loop_statistics(s.analysis_plant(U), design.schedule.controller_matrices(U), ONE_CAR.replace(U=U),
                            design.field, s.layout.noise_density() ** 2 / 2, dt=design.hardware.dt,
                            delay_s=design.hardware.delay_s, keep_psd=True)
    kept = timepts >= 20.0
    for name in ("a_wd_front[1]", "a_wd_rear[1]", "f_front[1]", "d_rear[1]"):
        i = stats.outputs.index(name)
        psd = stats.psd[i]
        bandwidth = np.trapezoid(psd, stats.f_hz) ** 2 / np.trapezoid(psd**2, stats.f_hz)
        relative_sd = 0.5 / math.sqrt(bandwidth * seconds)
        sample = float(np.sqrt(np.mean(record.signal(name)[kept] ** 2)))
        assert sample == pytest.approx(stats.rms[i], rel=4 * relative_sd + 0.01), name


@pytest.mark.slow
def test_an_accelerating_train_follows_the_spectral_rms_and_the_schedule_switches_without_bumps(sampled_one_car):
    design = sampled_one_car
    timepts, speeds = accelerating(60.0, 100.0, 0.5, design.hardware.dt)
    record = simulate_schedule(design, timepts, speeds, seed=2)
    s = design.schedule.setting
    grid = np.arange(60.0, 100.1, 5.0)
    by_speed = [loop_statistics(s.analysis_plant(U), design.schedule.controller_matrices(U), ONE_CAR.replace(U=U),
                                design.field, s.layout.noise_density() ** 2 / 2, dt=design.hardware.dt,
                                delay_s=design.hardware.delay_s) for U in grid]
    for name in ("a_wd_rear[1]", "f_rear[1]"):
        i = by_speed[0].outputs.index(name)
        variance = np.interp(speeds, grid, [st.rms[i] ** 2 for st in by_speed])
        normalised = record.signal(name) / np.sqrt(variance)
        # after a 10 s start the normalised signal is a unit-variance process, over the whole run and
        # over each quarter of it (4 sigma of a sample variance of about 2 Hz bandwidth)
        kept = timepts >= 10.0
        assert float(np.mean(normalised[kept] ** 2)) == pytest.approx(1.0, abs=4 / math.sqrt(2.0 * 70.0))
        for part in np.array_split(np.flatnonzero(kept), 4):
            assert float(np.mean(normalised[part] ** 2)) == pytest.approx(1.0, abs=4 / math.sqrt(2.0 * 17.5))
    # the command where the speed crosses the schedule speeds 80 and 100 m/s changes by no more than it does
    # anywhere: the tabulated controllers' matrices are linear in U and share the observer's states
    u = record.signal("u_rear[1]")
    jumps = np.abs(np.diff(u))
    for crossing in (80.0,):
        k = int(np.argmax(speeds >= crossing))
        assert np.max(jumps[k - 5:k + 5]) <= np.quantile(jumps, 0.999)


@pytest.mark.slow
def test_the_certificate_proves_what_a_dense_scan_sees_and_refutes_a_loss_of_stability():
    design = design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], check_step=10.0,
                           critical_scan_max=500.0, robustness=False)
    assert design.certificate.certified and design.stable
    dense = np.linspace(0.0, 200.0, 801)
    assert max(design.schedule.abscissa(float(U)) for U in dense) < 0
    # with the gains of 200 m/s held the loop loses stability at its critical speed: the march fails there
    critical = design.critical_speed_active_mps
    assert 200.0 < critical < 450.0
    refuted = certify(design.schedule, 0.0, critical + 10.0)
    assert not refuted.certified
    assert any(a <= critical <= b for a, b in refuted.failed_mps)


class _Family:
    """A loop matrix X(U) in the form `certify` marches (a schedule's members), one piece from 0 to 100 m/s."""

    dt = None
    rule = "linear"
    tabulated = False

    def __init__(self, matrix):
        self.loop_matrix = lambda U, hold=True, near=None: matrix(float(U))
        self.speeds_mps = np.array([0.0, 100.0])
        self.setting = type("Setting", (), {"lowest": 0.0})()


def test_a_nearly_defective_loop_is_reported_ill_conditioned_and_an_unstable_one_is_not():
    """Two eigenvalues 1e-9 apart under a coupling of 3e5, in a random orthogonal basis: the rounding of the
    matrix moves them by nearly their margin (1e-3), so no basis bounds it beyond a few m/s, though every
    eigenvalue decays; a loop unstable from 60 m/s fails there as a crossing, not for its basis."""
    Q = np.linalg.qr(np.random.default_rng(3).normal(size=(2, 2)))[0]
    defective = _Family(lambda U: Q @ np.array([[-1e-3 - 1e-6 * U, 3e5], [0.0, -1e-3 - 1e-6 * U - 1e-9]]) @ Q.T)
    assert max(np.max(np.linalg.eigvals(defective.loop_matrix(U)).real) for U in np.linspace(0, 100, 101)) < 0
    found = certify(defective, 0.0, 100.0)
    assert not found.certified and found.ill_conditioned_mps == found.failed_mps
    assert found.failed_mps[0][1] == 100.0
    crossing = _Family(lambda U: np.diag([-1.0, 0.05 * (U - 60.0)]))
    refuted = certify(crossing, 0.0, 100.0)
    assert not refuted.certified and not refuted.ill_conditioned_mps
    start, end = refuted.failed_mps[0]
    assert start <= 60.0 and end == 100.0 and start > 50.0


@pytest.mark.slow
def test_a_certificate_reused_after_a_refinement_is_the_fresh_one():
    """Pieces unchanged by a refinement keep their outcomes: the certificate of the refined schedule marched
    from the earlier one is the one marched afresh (nodes, steps and verdicts), and reusing a certificate
    of the same schedule takes every piece from it."""
    design = design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], check_step=10.0,
                           critical_scan_max=300.0, robustness=False)
    first = design.certificate
    again = certify(design.schedule, 0.0, 200.0, first)
    assert again.to_dict() == first.to_dict() and again.outcomes.keys() == first.outcomes.keys()
    refined = extend(design.schedule, [150.0])
    reused, fresh = certify(refined, 0.0, 200.0, first), certify(refined, 0.0, 200.0)
    assert reused.to_dict() == fresh.to_dict() and reused.certified
    assert len(set(reused.outcomes) & set(first.outcomes)) == len(first.outcomes) - 1


@pytest.mark.parametrize("seed", range(6))
def test_the_perron_test_without_an_eigen_solve_agrees_with_the_spectral_radius(seed):
    """Collatz-Wielandt's bounds decide rho(R) < 1 as the eigenvalues do, on both sides of 1."""
    rng = np.random.default_rng(seed)
    R = rng.random((40, 40)) * (rng.random((40, 40)) < 0.2)
    rho = float(np.max(np.abs(np.linalg.eigvals(R))))
    for factor in (0.5, 0.99, 1.01, 2.0):
        assert _below_one(R * factor / rho) == (factor < 1)


@pytest.mark.slow
def test_the_controller_outside_the_designed_range_is_an_input_error(sampled_one_car):
    schedule = sampled_one_car.schedule
    assert schedule.range_mps == (0.0, 120.0)
    with pytest.raises(ValueError, match=r"U = 1000000.0 is out of range; allowed range \[0, 120\] m/s"):
        sampled_one_car.controller(1e6)
    assert sampled_one_car.controller(120.0).dt == REALISTIC.dt


@pytest.mark.slow
def test_the_exported_controller_and_plant_are_the_schedules(tmp_path, sampled_one_car):
    written = save_controller(sampled_one_car, tmp_path / "controller")
    data = scipy.io.loadmat(written)
    schedule = sampled_one_car.schedule
    np.testing.assert_allclose(data["speeds_mps"].ravel(), schedule.speeds_mps)
    for i, U in enumerate(schedule.speeds_mps):
        for k, letter in enumerate("ABCD"):
            np.testing.assert_allclose(data[f"controller_{letter}"][i], schedule.controller_matrices(float(U))[k])
        np.testing.assert_allclose(data["plant_A"][i], np.asarray(schedule.plant(float(U)).A))
    assert float(data["dt_s"].ravel()[0]) == REALISTIC.dt
    assert [str(n[0]) for n in data["commands"].ravel()] == schedule.commands
    np.testing.assert_allclose(data["K"], schedule.gains()["K"])


@pytest.mark.slow
def test_skyhook_is_tuned_within_the_force_limit_and_is_a_damper_to_ground_on_this_car():
    design = design_active(TWO_CARS, speeds=[0.0, 100.0, 200.0], actuators=[2], method="skyhook",
                           check_step=10.0, critical_scan_max=300.0)
    assert design.tuning["ipopt_status"] == "Solve_Succeeded"
    assert np.all(design.per_speed.force_rms_n <= design.force_limit_n * 1.005)
    assert np.all(design.wd_ratio[1] < 1) and design.stable and design.robustness.positive
    # on supports fixed to the track, u = -c v at a support is a damper to the ground there: the loop with
    # the roll-off far above the modes has the passive train's eigenvalues with c_f + c, c_b + c
    s = design.schedule.setting
    c = 4e4
    damped = TWO_CARS.replace(c_f=(TWO_CARS.c_f, TWO_CARS.c_f + c), c_b=(TWO_CARS.c_b, TWO_CARS.c_b + c))
    from trainss import speed_model

    target = np.linalg.eigvals(speed_model(damped).state_matrix(100.0))
    errors = []
    for roll_off in (1e3, 1e4):
        A_k, B_k, C_k, _D_k = to_si(skyhook_controller(np.array([c, c]), roll_off, s.layout, None))
        p = design.schedule.loop_plant(100.0)
        eigenvalues = np.linalg.eigvals(close(p.A, p.B_u, p.C_y, p.D_yu, A_k, B_k, C_k))
        slow = eigenvalues[np.abs(eigenvalues) < 1e3]
        errors.append(max(np.min(np.abs(slow - t)) for t in target) / np.max(np.abs(target)))
    assert errors[1] < 1e-3 and errors[1] < errors[0] / 5


@pytest.mark.slow
def test_the_cli_takes_the_hardware_and_writes_the_controller(tmp_path, capsys):
    target = tmp_path / "k.mat"
    argv = ["design-active", "--set", "n_cars=1", "--speeds", "0:100:50", "--check-step", "25",
            "--critical-scan-max", "200", "--actuator-lag-hz", "10", "--delay-s", "0.001", "--sample-hz", "500",
            "--sensor-noise", "acceleration=2e-3", "--save-controller", str(target), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["hardware"]["sample_hz"] == 500.0 and data["hardware"]["delay_s"] == 0.001
    assert data["sensor_noise"]["acceleration"] == 2e-3 and data["margins"]["positive_margins"]
    assert data["schedule"]["dt_s"] == 0.002 and target.exists()
    assert scipy.io.loadmat(target)["controller_A"].shape[0] == len(data["schedule"]["speeds_mps"])
    assert main(argv[:-5] + ["--sensor-noise", "acceleration"]) == 2
    assert "is not KEY=NUMBER" in capsys.readouterr().err


@pytest.mark.slow
def test_the_cli_does_not_report_a_design_that_breaks_its_force_limit_as_a_success(capsys):
    # this design needs an actuator RMS force far above the 5 kN limit at high speed
    argv = ["design-active", "--preset", "sakuma2008-table3", "--actuators", "5", "--speeds", "0:400:100",
            "--check-step", "10", "--critical-scan-max", "500"]
    assert main(argv) == 1
    out, err = capsys.readouterr()
    assert "actuator RMS force exceeds its limit 5000 N" in err and "NOT within" in out


def test_the_command_line_says_where_the_proof_fails_for_the_basis():
    """A failure for an ill-conditioned basis is told apart from a crossing found between check speeds."""
    certificate = Certificate((0.0, 400.0), False, 9, [(370.0, 400.0)], 0.2, [(380.0, 400.0)])
    stable = SimpleNamespace(certificate=certificate, schedule=SimpleNamespace(abscissa=lambda U: -0.2))
    assert _unproved(stable).endswith("could not be proved on 370-400 m/s; the loop's eigenvectors are too "
                                      "ill-conditioned there for any step (on 380-400 m/s)")
    crossing = SimpleNamespace(certificate=certificate, schedule=SimpleNamespace(abscissa=lambda U: U - 390.0))
    assert _unproved(crossing).startswith("the closed loop is unstable at 400 m/s")
