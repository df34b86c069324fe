"""Linear-validity warnings: amplitudes beyond the tunnel clearance, yaw beyond small angles."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from trainss import TravellingForce, preset, resonance_sweep, steady_state
from trainss._validity import SMALL_ANGLE_RAD, end_excursion, tunnel_clearance, validity_warning
from trainss.cli import main
from trainss.response import SteadyState

TABLE3 = preset("sakuma2008-table3")  # no mechanical damping: resonances of metres


def test_clearance_is_tube_radius_minus_car_radius():
    assert tunnel_clearance(TABLE3) == pytest.approx((2.24 - 1.0) * 1.77, rel=1e-12)
    assert math.isinf(tunnel_clearance(preset("sakuma2008-table1-vacuum")))  # open air: no wall


def test_end_excursion_is_the_largest_body_line_amplitude():
    # w(zeta) = y + zeta alpha is affine in zeta, so |w| is largest at an end: compare with a dense zeta grid
    rng = np.random.default_rng(3)
    y = rng.normal(size=6) + 1j * rng.normal(size=6)
    alpha = 0.1 * (rng.normal(size=6) + 1j * rng.normal(size=6))
    zeta = np.linspace(-12.5, 12.5, 2001)
    dense = np.abs(y[:, None] + zeta[None, :] * alpha[:, None]).max(axis=1)
    np.testing.assert_allclose(end_excursion(y, alpha, 12.5), dense, rtol=1e-12)


def test_warning_names_the_limit_it_breaks():
    assert validity_warning(2.0, 2.195, 0.05) == ""
    lateral = validity_warning(3.0, 2.195, 0.05)
    assert "3 m exceeds the tunnel clearance" in lateral and "yaw" not in lateral
    yaw = validity_warning(0.5, 2.195, 2 * SMALL_ANGLE_RAD)
    assert "yaw 0.2 rad exceeds the small-angle limit 0.1 rad" in yaw and "clearance" not in yaw
    assert validity_warning(10.0, math.inf) == ""  # open air
    assert validity_warning(float("nan"), 2.195) == ""  # not a number is not a warning (reported elsewhere)


def test_steady_state_warns_at_resonance_only():
    force = TravellingForce(wavelength=50.0)
    calm = steady_state(TABLE3, force, [20.0])
    assert calm.warning == "" and calm.to_dict()["warning"] is None
    sweep = steady_state(TABLE3, force, [20.0, 35.35])
    # the damping-free Table 3 train at its c_ph,min moves metres: the linear model no longer holds
    largest = end_excursion(sweep.y_hat[1], sweep.alpha_hat[1], 12.5).max()
    assert largest > tunnel_clearance(TABLE3)
    assert "exceeds the tunnel clearance" in sweep.warning and "(at 1 of 2 speeds)" in sweep.warning
    data = sweep.to_dict()
    assert data["speeds"][0]["warning"] is None and "clearance" in data["speeds"][1]["warning"]
    json.dumps(data)


def test_steady_state_warns_about_large_yaw():
    # a synthetic result with 0.2 rad of yaw and millimetres of lateral motion
    q_hat = np.zeros((1, 4), complex)
    q_hat[0, 1] = 0.2
    ss = SteadyState(speeds=np.array([50.0]), omega=np.array([1.0]), wavelength=50.0, q_hat=q_hat,
                     car_length=np.array([0.01, 0.01]), car_centres=np.array([0.005, 0.015]), clearance_m=2.0)
    assert "yaw 0.2 rad exceeds the small-angle limit" in ss.warning


def test_resonance_sweep_warns_and_says_so_in_json():
    sweep = resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), np.arange(30.0, 40.0, 1.0))
    assert sweep.peak_amplitude > tunnel_clearance(TABLE3)
    assert "car 3 amplitude" in sweep.warning and "clearance" in sweep.to_dict()["warning"]
    calm = resonance_sweep(TABLE3, TravellingForce(wavelength=50.0), [10.0, 12.0], refine=False)
    assert calm.warning == "" and calm.to_dict()["warning"] is None


@pytest.mark.parametrize("argv", [
    ["response", "--preset", "sakuma2008-table3", "--wavelength", "50", "--speed", "35.35"],
    ["resonance", "--preset", "sakuma2008-table3", "--wavelength", "50", "--speeds", "30:40:1", "--json"],
])
def test_cli_prints_one_warning_line_on_stderr(argv, capsys):
    assert main(argv) == 0
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("trainss: warning: outside the linear model")
    if "--json" in argv:
        assert "clearance" in json.loads(captured.out)["warning"]


def test_cli_is_quiet_within_range(capsys):
    assert main(["response", "--preset", "sakuma2008-table2", "--wavelength", "30"]) == 0
    assert capsys.readouterr().err == ""


def test_speed_warning_flags_mach_numbers_above_the_models_range():
    from trainss._validity import MACH_LIMIT, SPEED_OF_SOUND_MPS, speed_warning

    # the paper's "indicative only above u = 90" is 300-310 m/s (its footnote, k0 = 1e4): Mach 0.9 in air
    assert 300.0 <= MACH_LIMIT * SPEED_OF_SOUND_MPS <= 310.0
    assert speed_warning(102.3) == "" and speed_warning(300.0) == ""
    text = speed_warning(350.0)
    assert text.startswith("U = 350 m/s is Mach 1.03") and "Mach 0.9 (306.3 m/s)" in text
