import importlib.util
import math
import warnings

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from hypothesis import given, settings, strategies as st

from trainss import h2_norm, plant, preset

HAS_SLYCOT = importlib.util.find_spec("slycot") is not None


def _observability_route(sys):
    """trace(B^T Q B), A^T Q + Q A + C^T C = 0: the other Gramian, unbalanced."""
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    Q = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    return math.sqrt(np.trace(B.T @ Q @ B))


def _frequency_route(sys, omega_max=2e3):
    """(1/pi) int_0^inf ||G(i w)||_F^2 dw by adaptive quadrature (tail beyond omega_max ~ 1/w^3)."""
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    eye = np.eye(A.shape[0])

    def integrand(w):
        G = C @ np.linalg.solve(1j * w * eye - A, B)
        return float(np.sum(np.abs(G) ** 2))

    poles = np.abs(np.linalg.eigvals(A).imag)
    points = np.unique(np.round(poles[(poles > 0) & (poles < omega_max)], 6))
    value, _ = scipy.integrate.quad(integrand, 0.0, omega_max, points=points, limit=500,
                                    epsabs=0, epsrel=1e-10)
    return math.sqrt(value / math.pi)


def test_single_car_equals_the_closed_form():
    # k_f = k_b, c_f = c_b, vacuum: y/Fy = 1 / (m s^2 + c s + k), ||.||_2^2 = 1 / (2 c k)
    params = preset("sakuma2008-table1-vacuum", n_cars=1, c_f=1.2e4, c_b=1.2e4)
    channel = plant(params)["y[1]", "Fy[1]"]
    c, k = 2 * 1.2e4, 2 * 3.53e5
    assert h2_norm(channel) == pytest.approx(1 / math.sqrt(2 * c * k), rel=1e-12)


def test_table2_channels_agree_with_the_other_gramian_and_the_frequency_integral():
    sys = plant(preset("sakuma2008-table2"))
    for name in ("y[3]", "y[5]"):
        channel = sys[name, name.replace("y", "Fy")]
        value = h2_norm(channel)
        assert value == pytest.approx(_observability_route(channel), rel=1e-9)
        assert value == pytest.approx(_frequency_route(channel), rel=1e-6)
    assert h2_norm(sys["y[3]", "Fy[3]"]) == pytest.approx(2.1204e-6, rel=1e-4)  # the 2.12e-6
    assert h2_norm(sys) == pytest.approx(_observability_route(sys), rel=1e-9)


@pytest.mark.skipif(not HAS_SLYCOT, reason="slycot (the control extra) is not installed")
def test_agrees_with_slycot():
    sys = plant(preset("sakuma2008-table2"))
    for channel in (sys, sys["y[5]", "Fy[5]"], sys["alpha[1]", "Mz[1]"]):
        assert h2_norm(channel) == pytest.approx(control.norm(channel, 2, method="slycot"), rel=1e-9)


@pytest.mark.skipif(not HAS_SLYCOT, reason="slycot (the control extra) is not installed")
@pytest.mark.parametrize("n_cars", range(1, 11))
def test_along_the_train_agrees_with_slycot_across_n(n_cars):
    """Head-to-tail and tail channels of trains of 1 to 10 cars, where slycot itself is accurate
    (it drifts from the frequency integral beyond: 1e-8 at 12 cars, 7e-8 at 15, 6e-5 at 20, 1e3x at 30)."""
    sys = plant(preset("sakuma2008-table2", n_cars=n_cars))
    for output, force in ((f"y[{n_cars}]", "Fy[1]"), (f"alpha[{n_cars}]", "Mz[1]"), (f"y[{n_cars}]", "Mz[1]"),
                          ("y[1]", f"Fy[{n_cars}]")):
        channel = sys[output, force]
        assert h2_norm(channel) == pytest.approx(control.norm(channel, 2, method="slycot"), rel=1e-8, abs=0)


def _banded_frequency_route(n_cars: int) -> float:
    """||y[N] / Fy[1]||_2 of Table 2's train as (1/pi) int_0^inf |G(i w)|^2 dw, each G(i w) by the
    banded harmonic solve, which resolves the tail car's tiny amplitude relative to itself."""
    from trainss import speed_model
    from trainss.model import assemble
    from trainss.solvers import harmonic_response

    params = preset("sakuma2008-table2", n_cars=n_cars)
    mats = assemble(params, sparse=True)
    force = np.zeros(mats.B.shape[1])
    force[0] = 1.0  # Fy[1]
    poles = np.abs(speed_model(params).eigenvalues([params.U])[0].imag)
    points = np.unique(np.round(poles[(poles > 0) & (poles < 2e3)], 6))
    value, _ = scipy.integrate.quad(lambda w: abs(harmonic_response(mats, [w], force)[0, 2 * n_cars - 2]) ** 2,
                                    0.0, 2e3, points=points, limit=2000, epsabs=0, epsrel=1e-10)
    return math.sqrt(value / math.pi)


@pytest.mark.slow
@pytest.mark.parametrize("n_cars", [15, 20])
def test_head_to_tail_of_a_long_train_equals_the_frequency_integral(n_cars):
    """The issue's channel: 0.0 at 15 and 20 cars before the states were rescaled (true 2.50e-16
    and 5.91e-19); the Gramian's diagonal spans 2 x 0.7 N decades."""
    channel = plant(preset("sakuma2008-table2", n_cars=n_cars))[f"y[{n_cars}]", "Fy[1]"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        value = h2_norm(channel)
    assert value == pytest.approx(_banded_frequency_route(n_cars), rel=1e-7, abs=0)


def test_a_norm_below_the_solves_resolution_is_said_to_be_so():
    # the output reads a state the input never reaches: the norm is 0, known only to rounding
    sys = control.ss([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [0.0]], [[0.0, 1.0]], [[0.0]])
    with pytest.warns(RuntimeWarning, match="below the resolution"):
        assert h2_norm(sys) == 0.0


@st.composite
def _stable_systems(draw):
    n = draw(st.integers(1, 8))
    m, p = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    skew = rng.standard_normal((n, n))
    G = rng.standard_normal((n, n))
    A = (skew - skew.T) - (G @ G.T + 0.1 * np.eye(n))  # A + A^T < 0: stable
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), np.zeros((p, m)))


@pytest.mark.skipif(not HAS_SLYCOT, reason="slycot (the control extra) is not installed")
@settings(max_examples=60, deadline=None)
@given(_stable_systems())
def test_random_stable_systems_agree_with_slycot(sys):
    assert h2_norm(sys) == pytest.approx(control.norm(sys, 2, method="slycot"), rel=1e-8, abs=0)


def test_scaling_scales_the_norm_and_infinite_cases():
    params = preset("sakuma2008-table2", n_cars=2)
    si = plant(params)["y[2]", "Fy[2]"]
    mm = plant(params, scale={"length": 1e-3, "force": 1e3})["y[2]", "Fy[2]"]
    assert h2_norm(mm) == pytest.approx(1e6 * h2_norm(si), rel=1e-10)
    assert h2_norm(plant(params, "floor")) == math.inf  # a force moves the acceleration at once (D != 0)
    assert h2_norm(plant(preset("sakuma2008-table1-vacuum", n_cars=2))) == math.inf  # undamped
    assert h2_norm(plant(params.replace(U=400.0))) == math.inf  # past divergence (373 m/s)
    assert h2_norm(control.ss([], [], [], np.zeros((1, 1)))) == 0.0


def test_bad_input():
    with pytest.raises(TypeError, match="sys"):
        h2_norm(np.eye(2))
    with pytest.raises(ValueError, match="continuous-time"):
        h2_norm(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1))
