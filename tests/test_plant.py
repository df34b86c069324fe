import math

import control
import matplotlib
import numpy as np
import pytest
import scipy.linalg

from trainss import plant, preset
from trainss.model import assemble

matplotlib.use("Agg")


def _quadratic_eigenvalues(mats):
    """Eigenvalues of (s^2 M + s C + K) q = 0 from the generalized companion pencil."""
    n = mats.M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-mats.K, -mats.C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), mats.M]])
    return scipy.linalg.eigvals(A, B)


def _match(a, b):
    """Max distance from each eigenvalue of a to the nearest of b (and back)."""
    d = np.abs(a[:, None] - b[None, :])
    return max(d.min(axis=1).max(), d.min(axis=0).max())


def test_signal_names():
    sys = plant(preset("sakuma2008-table2", n_cars=3), outputs=("centre", "ends", "accelerations"))
    assert sys.state_labels[:4] == ["y[1]", "alpha[1]", "y[2]", "alpha[2]"]
    assert sys.state_labels[6:8] == ["ydot[1]", "alphadot[1]"]
    assert sys.input_labels == ["Fy[1]", "Mz[1]", "Fy[2]", "Mz[2]", "Fy[3]", "Mz[3]"]
    assert sys.output_labels[6:8] == ["y_front[1]", "y_rear[1]"]
    assert sys.output_labels[-2:] == ["yddot[3]", "alphaddot[3]"]
    with pytest.raises(ValueError, match="outputs"):
        plant(preset("sakuma2008-table2"), outputs="velocities")


@pytest.mark.parametrize("name", ["sakuma2008-table2", "sakuma2008-table3", "sakuma2008-table1-air"])
def test_plant_poles_equal_second_order_eigenvalues(name):
    params = preset(name, U=120.0, f_t=0.8, c_eta=1e3)
    poles = control.poles(plant(params))
    ref = _quadratic_eigenvalues(assemble(params))
    assert _match(poles, ref) < 1e-8 * np.abs(ref).max()
    wn, _zeta, p = control.damp(plant(params), doprint=False)
    np.testing.assert_allclose(np.sort(np.abs(p)), np.sort(wn))


def test_static_gain_of_a_centre_supported_car():
    # k_f = k_b: y and alpha decouple in vacuum, so y/Fy at DC is 1/(k_f + k_b), Mz/alpha is 2 beta^2 k_b l*^2
    params = preset("sakuma2008-table1-vacuum", n_cars=1, c_f=1e4, c_b=1e4)
    sys = plant(params)
    assert control.dcgain(sys["y[1]", "Fy[1]"]) == pytest.approx(1 / (2 * 3.53e5), rel=1e-12)
    assert control.dcgain(sys["y[1]", "Mz[1]"]) == pytest.approx(0.0, abs=1e-20)
    yaw_stiffness = 2 * params.beta**2 * params.k_b * (params.car_length / 2) ** 2
    assert control.dcgain(sys["alpha[1]", "Mz[1]"]) == pytest.approx(1 / yaw_stiffness, rel=1e-12)


def test_frequency_response_bode_and_forced_response_on_a_channel():
    params = preset("sakuma2008-table2")
    sys = plant(params, outputs=("centre", "accelerations"))
    siso = sys["y[3]", "Fy[3]"]
    omega = np.logspace(-1, 2, 50)
    resp = control.frequency_response(siso, omega)
    mats = assemble(params)
    direct = np.array([np.linalg.solve(mats.K - w**2 * mats.M + 1j * w * mats.C, np.eye(10)[:, 4])[4]
                       for w in omega])
    np.testing.assert_allclose(np.squeeze(resp.complex), direct, rtol=1e-9)
    control.bode_plot(resp)
    # a suddenly applied force: acceleration at t = 0+ is M^-1 F, displacement starts at zero
    t = np.linspace(0, 1, 201)
    out = control.forced_response(sys, t, np.outer(np.eye(10)[4], np.ones_like(t)))
    assert out.outputs[sys.output_labels.index("yddot[3]"), 0] == pytest.approx(1 / mats.M[4, 4], rel=1e-12)
    assert out.outputs[sys.output_labels.index("y[3]"), 0] == 0.0


def test_end_outputs_are_body_line_at_the_ends():
    params = preset("sakuma2008-table2", n_cars=2)
    sys = plant(params, outputs=("centre", "ends"))
    x = np.random.default_rng(0).normal(size=sys.nstates)
    y = sys.C @ x
    half = params.car_length / 2
    out = dict(zip(sys.output_labels, y))
    assert out["y_front[2]"] == pytest.approx(out["y[2]"] - half * out["alpha[2]"])
    assert out["y_rear[2]"] == pytest.approx(out["y[2]"] + half * out["alpha[2]"])


def test_table2_train_is_stable_and_vacuum_train_undamped():
    assert np.all(control.poles(plant(preset("sakuma2008-table2"))).real < 0)
    poles = control.poles(plant(preset("sakuma2008-table1-vacuum")))
    assert np.abs(poles.real).max() < 1e-9 * np.abs(poles).max()
    assert math.isclose(np.abs(poles).min(), math.sqrt(2 * 3.53e5 / (151.6 * math.pi * 1.77**2 * 25)), rel_tol=1e-9)


# ---- the design plant: actuators, travelling-force inputs, support and floor outputs, scaling ----

from trainss import PlantScale, TravellingForce, plants, speed_model, steady_state  # noqa: E402
from trainss.model import first_order  # noqa: E402


def test_default_plant_is_the_first_order_form_of_the_assembled_matrices():
    params = preset("sakuma2008-table2", n_cars=3)
    sys = plant(params)
    A, B = first_order(assemble(params))
    assert np.array_equal(sys.A, A) and np.array_equal(sys.B, B)
    assert np.array_equal(sys.C, np.hstack([np.eye(6), np.zeros((6, 6))])) and not np.any(sys.D)
    assert sys.params["U"] == 102.3 and sys.params["train"] == params
    # the speed model's plant is built from matrices(U): the same system to rounding
    other = plant(speed_model(params), U=params.U)
    np.testing.assert_allclose(other.A, A, rtol=1e-12, atol=1e-12 * np.abs(A).max())
    assert other.input_labels == sys.input_labels and other.output_labels == sys.output_labels


def test_actuator_inputs_are_forces_at_the_supports():
    params = preset("sakuma2008-table2", n_cars=3, beta=0.6)
    sys = plant(params, inputs=("forces", "actuators"), actuators=[1, 3])
    assert sys.input_labels[6:] == ["u_front[1]", "u_rear[1]", "u_front[3]", "u_rear[3]"]
    arm = params.beta * params.car_length / 2
    B = np.asarray(sys.B)
    col = {name: B[:, i] for i, name in enumerate(sys.input_labels)}
    np.testing.assert_allclose(col["u_front[3]"], col["Fy[3]"] - arm * col["Mz[3]"], rtol=1e-13, atol=0)
    np.testing.assert_allclose(col["u_rear[1]"], col["Fy[1]"] + arm * col["Mz[1]"], rtol=1e-13, atol=0)


@pytest.mark.filterwarnings("ignore:Unused output")
@pytest.mark.parametrize("actuated", [None, [2]])
def test_velocity_feedback_of_the_actuators_is_a_support_damper(actuated):
    """u_front = -c v_front, u_rear = -c v_rear is exactly the plant with c_f + c, c_b + c."""
    params = preset("sakuma2008-table2", n_cars=3, c_eta=2e3)
    c = 3.1e4
    open_loop = plant(params, ("centre", "supports"), inputs=("forces", "actuators"), actuators=actuated)
    cars = actuated or [1, 2, 3]
    gain = control.ss([], [], [], -c * np.eye(2 * len(cars)),
                      inputs=[f"v_{e}[{j}]" for j in cars for e in ("front", "rear")],
                      outputs=[f"u_{e}[{j}]" for j in cars for e in ("front", "rear")], name="dampers")
    closed = control.interconnect([open_loop, gain], inplist=open_loop.input_labels[:6],
                                  outlist=open_loop.output_labels[:6])
    added = np.array([c if j in cars else 0.0 for j in (1, 2, 3)])
    damped = plant(params.replace(c_f=tuple(params.c_f + added), c_b=tuple(params.c_b + added)))
    scale = np.abs(damped.A).max()
    np.testing.assert_allclose(closed.A, damped.A, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(closed.B, damped.B, rtol=0, atol=1e-13 * np.abs(damped.B).max())
    np.testing.assert_array_equal(closed.C, damped.C)
    assert closed.params["U"] == params.U  # interconnect keeps the plant's parameters


def test_support_and_floor_outputs_are_the_body_line_at_the_supports():
    params = preset("sakuma2008-table2", n_cars=2)
    sys = plant(params, ("centre", "strokes", "supports", "accelerations", "floor"))
    x = np.random.default_rng(1).normal(size=sys.nstates)
    out = dict(zip(sys.output_labels, sys.C @ x))
    state = dict(zip(sys.state_labels, x))
    arm = params.beta * params.car_length / 2
    assert out["d_rear[2]"] == pytest.approx(state["y[2]"] + arm * state["alpha[2]"], rel=1e-14)
    assert out["v_front[1]"] == pytest.approx(state["ydot[1]"] - arm * state["alphadot[1]"], rel=1e-14)
    assert out["a_front[2]"] == pytest.approx(out["yddot[2]"] - arm * out["alphaddot[2]"], rel=1e-12)
    assert out["a_centre[1]"] == pytest.approx(out["yddot[1]"], rel=1e-14)


def test_floor_acceleration_is_the_second_derivative_of_the_floor_displacement():
    params = preset("sakuma2008-table2", n_cars=3)
    sys = plant(params, ("strokes", "centre", "floor"), inputs=("forces", "actuators"), actuators=[3])
    t = np.linspace(0.0, 4.0, 8001)
    dt = t[1] - t[0]
    u = np.zeros((sys.ninputs, t.size))
    # smooth, broadband inputs: a force on car 1 and an actuator on car 3
    u[sys.input_labels.index("Fy[1]")] = 2e4 * np.sin(np.pi * t / 4) ** 2 * np.sin(9.0 * t)
    u[sys.input_labels.index("u_rear[3]")] = 5e3 * np.sin(np.pi * t / 4) ** 3 * np.cos(23.0 * t)
    out = control.forced_response(sys, t, u)
    y = dict(zip(sys.output_labels, out.outputs))
    for disp, accel in (("d_front[1]", "a_front[1]"), ("y[2]", "a_centre[2]"), ("d_rear[3]", "a_rear[3]")):
        second = (y[disp][2:] - 2 * y[disp][1:-1] + y[disp][:-2]) / dt**2
        scale = np.abs(y[accel]).max()
        assert scale > 0
        # central differences: error ~ dt^2/12 * fourth derivative (23 rad/s: ~2e-5 relative)
        np.testing.assert_allclose(second, y[accel][1:-1], rtol=0, atol=1e-4 * scale)


def test_travelling_force_inputs_driven_at_omega_E_reproduce_the_steady_state():
    params = preset("sakuma2008-table2")
    force = TravellingForce(wavelength=33.3).resolve(params)
    F_E = force.amplitude(params)
    ref = steady_state(params, force)
    sys = plant(params, inputs="travelling_force", force=force)
    assert sys.input_labels == ["w_cos", "w_sin"]
    # w_cos = F_E cos(w t) = Re(F_E e^{iwt}), w_sin = F_E sin(w t) = Re(-i F_E e^{iwt})
    G = np.asarray(control.frequency_response(sys, [force.omega]).complex)[:, :, 0]
    np.testing.assert_allclose(G @ (F_E * np.array([1.0, -1.0j])), ref.q_hat[0], rtol=1e-9)
    # and in time, from rest: after the transient (slowest decay 2 1/s) the motion is the steady state
    # forced_response holds the input linearly between samples: error ~ (omega dt)^2 / 12 = 5e-6
    t = np.linspace(0.0, 12.0, 24001)
    out = control.forced_response(sys, t, F_E * np.vstack([np.cos(force.omega * t), np.sin(force.omega * t)]))
    late = t > 10.0
    steady = (ref.q_hat[0][:, None] * np.exp(1j * force.omega * t[late])[None, :]).real
    np.testing.assert_allclose(out.outputs[:, late], steady, rtol=0, atol=2e-5 * np.abs(steady).max())


def test_travelling_force_patterns_do_not_depend_on_speed_or_flow():
    force = TravellingForce(wavelength=40.0, speed=30.0)
    vacuum = plant(preset("sakuma2008-table1-vacuum", n_cars=2), inputs="travelling_force", force=force)
    air = plant(preset("sakuma2008-table1-vacuum", n_cars=2, rho_f=1.23, U=50.0),
                inputs="travelling_force", force=force)
    M = assemble(preset("sakuma2008-table1-vacuum", n_cars=2)).M
    # per unit F_E the lateral pattern of car 1 (centred at 12.5 m) is the integral of cos(k x) over it
    k = 2 * np.pi / 40.0
    expected = (np.sin(k * 25.0) - np.sin(0.0)) / k
    assert vacuum.B[4, 0] * M[0, 0] == pytest.approx(expected, rel=1e-12)
    # the added mass differs between the two trains; the generalized forces do not
    M_air = assemble(preset("sakuma2008-table1-vacuum", n_cars=2, rho_f=1.23, U=50.0)).M
    np.testing.assert_allclose(air.B[4:] * np.diag(M_air)[:, None], vacuum.B[4:] * np.diag(M)[:, None],
                               rtol=1e-12)


def test_scaled_plant_has_the_same_poles_and_scaled_gains():
    params = preset("sakuma2008-table2", n_cars=3)
    groups = ("centre", "supports", "floor")
    si = plant(params, groups, inputs=("forces", "actuators"))
    mm = plant(params, groups, inputs=("forces", "actuators"),
               scale={"length": 1e-3, "angle": 1e-3, "force": 1e3})
    assert mm.params["scale"] == PlantScale(1e-3, 1e-3, 1e3)
    np.testing.assert_allclose(np.sort_complex(control.poles(mm)), np.sort_complex(control.poles(si)),
                               rtol=1e-10)
    omega = [0.0, 3.0, 18.2, 80.0]
    G_si = np.asarray(control.frequency_response(si, omega).complex)
    G_mm = np.asarray(control.frequency_response(mm, omega).complex)
    # every output is a length or an angle (1e-3 each); every input a force or moment (1e3)
    np.testing.assert_allclose(G_mm, G_si * 1e3 / 1e-3, rtol=1e-9, atol=1e-12 * np.abs(G_si).max() * 1e6)
    # the scaled numbers are O(1): the receptance in mm/kN of one car is ~1e-3 m/kN... = ~1
    assert 1e-2 < abs(control.dcgain(mm["y[2]", "Fy[2]"])) < 1e1


def test_design_plant_rejects_bad_input_before_work():
    params = preset("sakuma2008-table2")
    with pytest.raises(ValueError, match="inputs"):
        plant(params, inputs="pressures")
    with pytest.raises(ValueError, match="outputs"):
        plant(params, outputs=("floor", "velocities"))
    with pytest.raises(ValueError, match=r"actuators entry = 6 is out of range; allowed range: integers 1..5"):
        plant(params, inputs="actuators", actuators=[6])
    with pytest.raises(ValueError, match=r"actuators entry = 1.5"):
        plant(params, inputs="actuators", actuators=[1.5])
    with pytest.raises(TypeError, match="actuators"):
        plant(params, inputs="actuators", actuators=5)
    with pytest.raises(ValueError, match="actuators"):
        plant(params, actuators=[1])  # no actuator group
    with pytest.raises(ValueError, match="output_cars"):
        plant(params, output_cars=[0])
    with pytest.raises(ValueError, match="travelling_force"):
        plant(params, inputs="travelling_force")
    with pytest.raises(ValueError, match="scale has unknown key"):
        plant(params, scale={"lenght": 1e-3})
    with pytest.raises(ValueError, match="scale force"):
        plant(params, scale={"force": -1.0})
    with pytest.raises(ValueError, match=r"U = -1.0 is out of range"):
        plant(speed_model(params), U=-1.0)
    with pytest.raises(ValueError, match=r"U = -1.0 is out of range"):
        plant(params, U=-1.0)
    with pytest.raises(TypeError, match="needs its speed"):
        plant(speed_model(params))
    with pytest.raises(TypeError, match="without"):
        plant(speed_model(params), U=50.0, without="munk")
    with pytest.raises(TypeError, match="not U="):
        plants(params, [50.0], U=50.0)
    with pytest.raises(TypeError, match="params = 'x' is not a TrainParameters or SpeedModel"):
        plants("x", [50.0])


def test_comfort_outputs_are_the_floor_accelerations_through_wd():
    from trainss import wd_weighting

    params = preset("sakuma2008-table2", n_cars=3)
    sys = plant(params, ("floor", "comfort"), inputs=("forces", "actuators"), actuators=[3],
                output_cars={"comfort": [1, 3]}, scale={"length": 1e-3, "force": 1e3})
    assert sys.nstates == 12 + 2 * 3 * 6
    assert sys.state_labels[12:14] == ["wd_front[1].x0", "wd_front[1].x1"]
    assert sys.output_labels[9:] == ["a_wd_front[1]", "a_wd_centre[1]", "a_wd_rear[1]",
                                     "a_wd_front[3]", "a_wd_centre[3]", "a_wd_rear[3]"]
    omega = 2 * np.pi * np.array([0.3, 1.0, 2.9, 8.0, 40.0])
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    # direct solves (control.frequency_response of this 48-state system is good to ~3e-9 only)
    G = np.stack([C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D for w in omega], axis=-1)
    wd = np.asarray(wd_weighting()(1j * omega))
    out = sys.output_labels
    for point in ("a_front[3]", "a_centre[1]", "a_rear[3]"):
        weighted = point.replace("a_", "a_wd_")
        expected = G[out.index(point)] * wd[None, :]
        np.testing.assert_allclose(G[out.index(weighted)], expected, rtol=1e-9, atol=1e-11 * np.abs(expected).max())
    # the weighting has no direct term: comfort outputs are not moved by a force at once
    assert not np.any(np.asarray(sys.D)[9:])
