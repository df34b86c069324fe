"""The train's response to the travelling force: steady state, time response, resonance (Part 2 Section 3)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.integrate

from trainss import (
    TravellingForce,
    generalized_forces,
    preset,
    resonance_speeds,
    resonance_sweep,
    simulate,
    steady_state,
)
from trainss.cli import main as cli_main
from trainss.model import assemble
from trainss.response import paper_time_step

TABLE2 = preset("sakuma2008-table2")
TABLE3 = preset("sakuma2008-table3")
HALF = 12.5  # l*, m: alpha * l* is the lateral motion of a car's ends due to yaw


def circular_distance(a, b):
    d = np.mod(np.asarray(a) - np.asarray(b), 1.0)
    return np.minimum(d, 1.0 - d)


def test_yaw_free_at_17_5_m_and_lateral_free_at_25_m():
    yaw_free = steady_state(TABLE2, TravellingForce(wavelength=17.5))
    assert np.all(yaw_free.alpha_amplitude * HALF < 0.01 * yaw_free.y_amplitude)
    lateral_free = steady_state(TABLE2, TravellingForce(wavelength=25.0))
    assert np.all(lateral_free.y_amplitude < 0.01 * lateral_free.alpha_amplitude * HALF)


@pytest.mark.parametrize("wavelength, expected, components", [
    (17.5, 25 / 17.5 - 1, ("y",)),  # 2 pi (1.43): yaw is not excited
    (25.0, 0.0, ("alpha",)),  # 2 pi: lateral motion is not excited
    (30.0, 5 / 6, ("y", "alpha")),  # 2 pi (5/6), not the text's 2/3
    (33.3, 25 / 33.3, ("y", "alpha")),  # 2 pi (3/4)
])
def test_interior_phase_lags_equal_l_car_over_lambda(wavelength, expected, components):
    ss = steady_state(TABLE2, TravellingForce(wavelength=wavelength))
    assert circular_distance(ss.expected_phase_lag_cycles, expected) < 1e-12
    for name in components:
        interior = ss.phase_lag_cycles[name][0, 1:-1]  # pairs (2,3) and (3,4): no end car
        assert np.all(circular_distance(interior, expected) < 0.01), (name, interior)


@pytest.mark.parametrize("wavelength", [17.5, 30.0, 33.3])
def test_middle_car_of_a_long_damped_train_moves_as_the_infinite_train(wavelength):
    # Bloch: q_j = Q exp(-i k* L_j) with D(omega_E, k_E) Q = the car's own force phasor; the end
    # effects die out along a damped train, so the finite solve must converge to it
    from trainss.model import bloch_blocks

    params = TABLE2.replace(n_cars=21)
    force = TravellingForce(wavelength=wavelength).resolve(params)
    blocks = bloch_blocks(params)
    k, w = 2 * np.pi * 25.0 / wavelength, force.omega
    D = blocks.dynamic_stiffness(w, k)[0]
    middle = slice(20, 22)
    bloch = np.linalg.solve(D, generalized_forces(params, force)[middle])
    finite = steady_state(params, force).q_hat[0][middle]
    np.testing.assert_allclose(finite, bloch, rtol=1e-9)


def test_lags_for_unequal_cars_follow_centre_spacing():
    params = TABLE2.replace(car_length=(25.0, 25.0, 20.0, 25.0, 25.0))
    ss = steady_state(params, TravellingForce(wavelength=33.3))
    np.testing.assert_allclose(ss.expected_phase_lags, np.mod(np.diff(params.car_centres()) / 33.3, 1))


def test_steady_state_satisfies_the_equations_of_motion():
    force = TravellingForce(wavelength=30.0)
    ss = steady_state(TABLE2, force, speeds=[40.0, 86.0])
    mats = assemble(TABLE2)
    f = generalized_forces(TABLE2, force)
    for q, w in zip(ss.q_hat, ss.omega):
        residual = (mats.K - w**2 * mats.M + 1j * w * mats.C) @ q - f
        assert np.abs(residual).max() < 1e-9 * np.abs(f).max()


def test_speeds_override_equals_one_force_per_speed():
    many = steady_state(TABLE2, TravellingForce(wavelength=30.0), speeds=[40.0, 86.0])
    for i, v in enumerate((40.0, 86.0)):
        one = steady_state(TABLE2, TravellingForce(wavelength=30.0, speed=v))
        np.testing.assert_allclose(many.q_hat[i], one.q_hat[0], rtol=1e-12)
    assert len(many.to_dict()["speeds"]) == 2


def test_unequal_cars_sweep_without_a_free_wave_prediction():
    params = TABLE3.replace(car_length=(25.0, 25.0, 20.0, 25.0, 25.0))
    sweep = resonance_sweep(params, TravellingForce(wavelength=50.0), np.arange(30.0, 40.0, 0.5))
    assert sweep.resonance_speeds.size == 0 and 30 < sweep.peak_speed < 40


def test_steady_state_is_linear_in_the_force_coefficient():
    a = steady_state(TABLE2, TravellingForce(wavelength=30.0, C_E=0.06)).q_hat
    b = steady_state(TABLE2, TravellingForce(wavelength=30.0, C_E=0.03)).q_hat
    np.testing.assert_allclose(a, 2 * b, rtol=1e-12)


def test_snapshots_are_the_real_part_at_each_fraction():
    ss = steady_state(TABLE2, TravellingForce(wavelength=30.0))
    shapes = ss.snapshots([0.0, 0.25, 1.0])
    np.testing.assert_allclose(shapes.y[0], ss.y_hat[0].real)
    np.testing.assert_allclose(shapes.y[1], -ss.y_hat[0].imag, atol=1e-18)
    np.testing.assert_allclose(shapes.y[2], shapes.y[0], atol=1e-15)
    lines = shapes.body_lines()
    assert lines.shape == (3, 5, 2, 2)
    np.testing.assert_allclose(lines[0, :, 1, 0] - lines[0, :, 0, 0], 25.0)


def test_time_response_reaches_the_steady_state():
    force = TravellingForce(wavelength=30.0).resolve(TABLE2)
    t = np.linspace(0, 12, 6001)  # support damping decays the transient in ~0.5 s
    sim = simulate(TABLE2, force, t)
    q_ss = (steady_state(TABLE2, force).q_hat[0][:, None] * np.exp(1j * force.omega * t)).real
    late = t > 10
    scale = np.abs(q_ss).max(axis=1, keepdims=True)
    assert np.abs(sim.outputs[:, late] - q_ss[:, late]).max() < 1e-6 * scale.max()
    per_coordinate = np.abs(sim.outputs[:, late] - q_ss[:, late]).max(axis=1) / scale[:, 0]
    assert per_coordinate.max() < 1e-6
    # early on the transient dominates: Part 2 reports it an order of magnitude above the steady state
    assert np.abs(sim.outputs[0::2, t < 2]).max() > 2 * np.abs(q_ss[0::2]).max()


@pytest.mark.slow
def test_tunnel_entry_starts_each_car_late_but_ends_at_the_same_steady_state():
    force = TravellingForce(wavelength=33.3).resolve(TABLE2)
    t = np.linspace(0, 12, 4801)
    sim = simulate(TABLE2, force, t, entry="tunnel")
    t_1 = TABLE2.car_centres()[0] / TABLE2.U
    assert np.all(sim.outputs[:, t < t_1] == 0)
    assert np.all(sim.inputs[8:, t < TABLE2.car_centres()[4] / TABLE2.U] == 0)
    q_ss = (steady_state(TABLE2, force).q_hat[0][:, None] * np.exp(1j * force.omega * t)).real
    late = t > 10
    assert np.abs(sim.outputs[:, late] - q_ss[:, late]).max() < 1e-6 * np.abs(q_ss).max()
    rk4 = simulate(TABLE2, force, t[:1201], method="rk4", entry="tunnel")
    # the RK4 steps land on the switch-on instants, so it keeps its accuracy
    assert np.abs(rk4.outputs - sim.outputs[:, :1201]).max() < 1e-6 * np.abs(sim.outputs).max()


def test_rk4_at_the_paper_step_matches_the_exact_response():
    force = TravellingForce(wavelength=30.0)
    dt = paper_time_step(TABLE2)
    assert dt * TABLE2.dimensionless().time_scale == pytest.approx(0.01)
    t = np.arange(0, 3001) * dt  # tau = 0..30, as in Part 2 Figs. 11-15
    exact = simulate(TABLE2, force, t)
    rk4 = simulate(TABLE2, force, t, method="rk4")
    assert np.abs(rk4.outputs - exact.outputs).max() < 1e-3 * np.abs(exact.outputs).max()
    assert rk4.outputs.shape == exact.outputs.shape == (10, 3001)
    assert list(rk4.output_labels[:2]) == ["y[1]", "alpha[1]"]


def test_rk4_converges_at_fourth_order():
    force = TravellingForce(wavelength=33.3)
    omega0 = TABLE2.dimensionless().time_scale
    t = np.linspace(0, 20 / omega0, 11)  # outputs every tau = 2
    exact = simulate(TABLE2, force, t).states
    errors = []
    for tau_step in (0.4, 0.2, 0.1):
        rk4 = simulate(TABLE2, force, t, method="rk4", dt=tau_step / omega0).states
        errors.append(np.abs(rk4 - exact).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.3)), orders


def test_energy_balance_closes_in_vacuum_without_damping():
    # The force needs rho_f > 0 (F_E = C_E rho_f a U^2 / 2), so keep rho_f and switch every fluid
    # term off in the matrices: then M, K are symmetric and nothing dissipates.
    params = TABLE2.replace(c_f=0.0, c_b=0.0)
    force = TravellingForce(wavelength=30.0).resolve(params)
    t = np.linspace(0, 6, 12001)
    sim = simulate(params, force, t, without="fluid")
    mats = assemble(params, without="fluid")
    assert np.allclose(mats.K, mats.K.T) and np.allclose(mats.C, 0)
    n = 2 * params.n_cars
    q, v = sim.states[:n], sim.states[n:]
    energy = 0.5 * np.einsum("it,ij,jt->t", v, mats.M, v) + 0.5 * np.einsum("it,ij,jt->t", q, mats.K, q)
    power = np.einsum("it,it->t", sim.inputs, v)
    work = scipy.integrate.cumulative_simpson(power, x=t, initial=0.0)
    assert energy.max() > 0
    assert np.abs(work - energy).max() < 1e-6 * energy.max()


def test_response_of_an_undamped_train_grows_at_its_resonant_speed():
    # Part 2 Fig. 17: at the resonant V_E the response of car 3 keeps growing (damping ~1e-4)
    force = TravellingForce(wavelength=50.0)
    v_peak = resonance_sweep(TABLE3, force, np.arange(30.0, 40.0, 0.1)).peak_speed
    t = np.linspace(0, 120, 2401)
    y3 = simulate(TABLE3, TravellingForce(wavelength=50.0, speed=v_peak), t).outputs[4]
    early, late = np.abs(y3[t < 30]).max(), np.abs(y3[t > 90]).max()
    assert late > 2.5 * early
    away = simulate(TABLE3, TravellingForce(wavelength=50.0, speed=90.0), t).outputs[4]
    assert np.abs(away).max() < 0.01 * np.abs(y3).max()


@pytest.mark.parametrize("wavelength", [50.0, 100.0, 30.0])
def test_resonance_peaks_sit_at_the_critical_speeds(wavelength):
    # Five cars: the highest peak of car 3 is at a natural frequency of the finite train, the one
    # nearest the free wave of the force's k_E; Mode 1's band is only 3 % wide, so the finite
    # train's peak lies within 1 % of the infinite-train critical speed.
    crit = resonance_speeds(TABLE3, [wavelength]).within(0.01, 100.0)
    assert crit.size >= 1
    sweep = resonance_sweep(TABLE3, TravellingForce(wavelength=wavelength), np.arange(1.0, 100.0, 0.5))
    assert abs(sweep.peak_speed - crit[0]) < 0.01 * crit[0], (sweep.peak_speed, crit)
    assert crit[0] in sweep.resonance_speeds


@pytest.mark.parametrize("wavelength", [50.0, 100.0])
def test_resonance_converges_to_the_critical_speed_for_long_trains(wavelength):
    # the peak of the middle car tends to the Bloch (infinite-train) speed as N grows
    crit = resonance_speeds(TABLE3, [wavelength]).speeds[0, 0]
    gaps = []
    for n_cars in (5, 41):
        params = TABLE3.replace(n_cars=n_cars)
        sweep = resonance_sweep(params, TravellingForce(wavelength=wavelength),
                                np.linspace(0.95 * crit, 1.03 * crit, 120), car=(n_cars + 1) // 2)
        gaps.append(abs(sweep.peak_speed - crit) / crit)
    assert gaps[1] < gaps[0] / 5
    assert gaps[1] < 1e-3


def test_refined_peak_is_a_true_local_maximum():
    sweep = resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), np.arange(30.02, 40.0, 0.05))
    v, a = sweep.peak_speed, sweep.peak_amplitude
    around = steady_state(TABLE3, TravellingForce(wavelength=50.0), [v * (1 - 1e-6), v * (1 + 1e-6)])
    assert np.all(around.y_amplitude[:, 2] <= a * (1 + 1e-12))
    coarse = steady_state(TABLE3, TravellingForce(wavelength=50.0), np.arange(30.02, 40.0, 0.05))
    assert a > 2 * coarse.y_amplitude[:, 2].max()  # the uniform grid misses most of the peak


def test_transient_maximum_over_a_window_peaks_near_the_steady_peak():
    force = TravellingForce(wavelength=50.0)
    speeds = np.arange(30.0, 41.0, 0.5)
    sweep = resonance_sweep(TABLE3, force, speeds, timepts=np.linspace(0, 60, 601))
    assert sweep.transient_maximum.shape == speeds.shape
    best = speeds[np.argmax(sweep.transient_maximum)]
    assert abs(best - sweep.peak_speed) <= 1.0


@pytest.mark.parametrize("call, field", [
    (lambda: resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), [10.0, 20.0], car=0), "car"),
    (lambda: resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), [10.0, 20.0], car=6), "car"),
    (lambda: resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), [0.0, 20.0]), "speeds"),
    (lambda: steady_state(TABLE2, TravellingForce(wavelength=30.0), speeds=[-5.0]), "speeds"),
    (lambda: simulate(TABLE2, TravellingForce(wavelength=30.0), [0, 1], method="euler"), "method"),
    (lambda: simulate(TABLE2, TravellingForce(wavelength=30.0), [0, 1], entry="x"), "entry"),
    (lambda: simulate(TABLE2, TravellingForce(wavelength=30.0), [0, 0.1, 0.3]), "equally spaced"),
    (lambda: simulate(TABLE2, TravellingForce(wavelength=30.0), [-1, 0, 1]), "timepts"),
    (lambda: simulate(TABLE2, TravellingForce(wavelength=30.0), [0, 1], method="rk4", dt=0.0), "dt"),
    (lambda: resonance_speeds(TABLE3, [-50.0]), "wavelengths"),
    (lambda: resonance_speeds(TABLE3.replace(car_length=(25, 25, 20, 25, 25)), [50.0]), "identical"),
])
def test_bad_input_is_a_clear_error(call, field):
    with pytest.raises(ValueError, match=field):
        call()


def test_cli_response_json(capsys):
    status = cli_main(["response", "--preset", "sakuma2008-table2", "--wavelength", "30", "--json"])
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert [c["car"] for c in data["cars"]] == [1, 2, 3, 4, 5]
    assert set(data["cars"][0]) >= {"y_amp_m", "y_phase_rad", "alpha_amp_rad", "alpha_phase_rad"}
    assert data["expected_phase_lag_cycles"] == pytest.approx(5 / 6)
    assert circular_distance(data["phase_lag_cycles"]["y"][1], 5 / 6) < 0.01
    status = cli_main(["response", "--wavelength", "30", "--speed", "50", "--json"])
    assert status == 0 and json.loads(capsys.readouterr().out)["speed_mps"] == 50.0
    status = cli_main(["response", "--wavelength", "30", "--strouhal", "0.2", "--json"])
    assert status == 0
    assert json.loads(capsys.readouterr().out)["frequency_hz"] == pytest.approx(0.2 * 102.3 / 3.54)


def test_cli_resonance_json(capsys):
    status = cli_main(["resonance", "--preset", "sakuma2008-table3", "--wavelength", "50",
                       "--speeds", "1:100:0.5", "--car", "3", "--json"])
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert any(abs(data["peak_speed_mps"] - c) < 0.03 * c for c in data["critical_speeds_mps"])
    curve = np.array(data["curve"])
    assert curve.shape[1] == 2 and np.all(np.diff(curve[:, 0]) >= 0)
    assert data["peak_amplitude_m"] == pytest.approx(curve[:, 1].max())


@pytest.mark.parametrize("argv, text", [
    (["response", "--wavelength", "-30"], "wavelength"),
    (["response", "--wavelength", "30", "--speed", "0"], "speed"),
    (["resonance", "--wavelength", "50", "--speeds", "1:10:1", "--car", "9"], "car"),
])
def test_cli_bad_input_exits_2_with_one_line(argv, text, capsys):
    assert cli_main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert text in err and "\n" not in err


def test_transmission_has_one_home():
    # a frequency response of the finite train: trainss.response (re-exported by trainss), not waves
    import trainss
    import trainss.response
    import trainss.waves

    assert trainss.transmission is trainss.response.transmission
    assert trainss.Transmission is trainss.response.Transmission
    assert not hasattr(trainss.waves, "transmission") and not hasattr(trainss.waves, "Transmission")


def test_frequencies_in_hz_are_f_hz_with_frequency_hz_as_alias():
    ss = steady_state(TABLE2, TravellingForce(wavelength=30.0), [50.0, 60.0])
    np.testing.assert_allclose(ss.f_hz, np.array([50.0, 60.0]) / 30.0, rtol=1e-15)  # f_E = V_E / lambda_E
    np.testing.assert_array_equal(ss.frequency_hz, ss.f_hz)
    cs = resonance_speeds(TABLE3, [50.0])
    assert cs.frequency_hz is cs.f_hz
    # V_E = lambda_E f on every branch
    np.testing.assert_allclose(cs.speeds, 50.0 * cs.f_hz, rtol=1e-12)


def test_resonance_speeds_keep_the_papers_name_as_an_alias():
    # "critical speed" means an onset of instability in trainss; the paper's resonance speeds keep
    # their first names as aliases of the same objects
    import trainss
    from trainss import plots, response

    assert trainss.critical_speeds is response.critical_speeds is trainss.resonance_speeds
    assert trainss.CriticalSpeeds is response.CriticalSpeeds is trainss.ResonanceSpeeds
    assert plots.plot_critical_speeds is plots.plot_resonance_speeds
    assert "critical_speeds" not in trainss.__all__ and "resonance_speeds" in trainss.__all__
    sweep = resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), [34.0, 36.0])
    assert sweep.critical_speeds is sweep.resonance_speeds and sweep.resonance_speeds.size == 1
    data = sweep.to_dict()
    assert data["critical_speeds_mps"] == data["resonance_speeds_mps"] == sweep.resonance_speeds.tolist()
