"""A result is never NaN printed as a number.

The issue's commands printed "peak |y| = nan" (a single speed: no interior maximum; in vacuum: a
zero force) and all-NaN amplitudes (lambda_E = 1e300 m: k l* underflowed in the yaw moment). An
undamped resonance hit exactly has no steady state: it is reported as infinite, with the reason.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from trainss import TrainParameters, TravellingForce, preset, resonance_sweep, steady_state
from trainss.cli import main
from trainss.model import assemble
from trainss.solvers import harmonic_response


def run(capsys, *args):
    status = main(list(args))
    out = capsys.readouterr()
    assert not re.search(r"\bnan\b", out.out + out.err, flags=re.IGNORECASE), out
    return status, out.out, out.err


def test_a_single_speed_reports_its_amplitude_not_nan(capsys):
    status, out, _ = run(capsys, "resonance", "--preset", "sakuma2008-table3", "--wavelength", "100", "--speeds", "5")
    api = steady_state(preset("sakuma2008-table3"), TravellingForce(wavelength=100.0, speed=5.0))
    amplitude = float(api.y_amplitude[0, 2])  # car 3, by the steady-state route
    assert status == 0 and f"largest |y| = {amplitude:.5g} m at V_E = 5 m/s" in out and "no resonance peak" in out
    status, out, _ = run(capsys, "resonance", "--preset", "sakuma2008-table3", "--wavelength", "100", "--speeds", "5",
                         "--json")
    data = json.loads(out)
    assert data["peak_amplitude_m"] == pytest.approx(amplitude, rel=1e-12) and data["peak_speed_mps"] == 5.0
    assert data["peak_reason"].startswith("no resonance peak inside the range")


def test_a_zero_force_in_vacuum_says_so(capsys):
    status, out, _ = run(capsys, "resonance", "--preset", "sakuma2008-table1-vacuum", "--wavelength", "30",
                         "--speeds", "10:50:10")
    assert status == 0 and "|y| = 0 m at every speed (the force is zero" in out and "rho_f = 0 kg/m^3" in out


@pytest.mark.parametrize("wavelength", [1e20, 1e100, 1e300])
def test_very_long_waves_reach_the_uniform_force_limit(wavelength):
    # lambda_E -> inf: every car feels the same lateral force 2 F_E l* and no moment; solved here
    # from those phasors directly (not through the shape factors)
    train = preset("sakuma2008-table2")
    force = TravellingForce(wavelength=wavelength).resolve(preset("sakuma2008-table2"))
    ss = steady_state(train, force)
    assert np.all(np.isfinite(ss.q_hat))
    uniform = np.zeros(2 * train.n_cars, dtype=complex)
    uniform[0::2] = 2 * force.amplitude(train) * 12.5
    limit = harmonic_response(assemble(train, sparse=True), [force.omega], uniform)[0]
    np.testing.assert_allclose(ss.y_amplitude[0], np.abs(limit[0::2]), rtol=1e-9)
    np.testing.assert_allclose(ss.alpha_amplitude[0], np.abs(limit[1::2]), rtol=1e-6)


def test_cli_very_long_waves_print_numbers(capsys):
    status, out, _ = run(capsys, "response", "--preset", "sakuma2008-table2", "--wavelength", "1e300")
    assert status == 0 and "0.0014162" in out


# a car without damping whose lateral natural frequency is exactly omega = 2 rad/s in floating point:
# k_f + k_b = 4 m; a force of lambda_E = pi m at V_E = 1 m/s has omega_E = 2 pi / pi = 2 exactly
_CAR = TrainParameters(n_cars=1, rho_f=1.0, U=10.0, beta=1.0)
_MASS = float(assemble(_CAR, without="fluid").M[0, 0])
UNDAMPED = _CAR.replace(k_f=2 * _MASS, k_b=2 * _MASS)
FORCE = TravellingForce(wavelength=math.pi, speed=1.0)


def test_an_undamped_resonance_hit_exactly_is_infinite():
    ss = steady_state(UNDAMPED, FORCE, [0.5, 1.0, 1.5], without="fluid")
    assert ss.infinite.tolist() == [False, True, False]
    assert np.isinf(ss.y_amplitude[1]).all() and np.isfinite(ss.y_amplitude[[0, 2]]).all()
    entry = ss.to_dict()["speeds"][1]
    assert entry["reason"].startswith("infinite: undamped resonance at V_E = 1 m/s")
    assert json.loads(json.dumps(entry, default=float).replace("Infinity", "null").replace("NaN", "null"))
    sweep = resonance_sweep(UNDAMPED, FORCE, [0.5, 1.0, 1.5], car=1, without="fluid")
    assert sweep.peak_speed == 1.0 and math.isinf(sweep.peak_amplitude)
    assert sweep.peak_reason.startswith("infinite: undamped resonance at V_E = 1 m/s")


def test_cli_an_undamped_resonance_is_infinite_not_nan(capsys):
    train = ["--preset", "sakuma2008-table1-vacuum", "--set", "n_cars=1", "--set", "beta=1", "--set", "rho_f=1",
             "--set", "U=10", "--set", f"k_f={2 * _MASS!r}", "--set", f"k_b={2 * _MASS!r}", "--without", "fluid"]
    status, out, _ = run(capsys, "response", *train, "--wavelength", repr(math.pi), "--speed", "1")
    assert status == 0 and "every car: infinite: undamped resonance at V_E = 1 m/s" in out
    status, out, _ = run(capsys, "response", *train, "--wavelength", repr(math.pi), "--speed", "1", "--json")
    data = json.loads(out)
    assert data["cars"][0]["y_amp_m"] is None and data["reason"].startswith("infinite")
    status, out, _ = run(capsys, "resonance", *train, "--wavelength", repr(math.pi), "--speeds", "0.5:1.5:0.5",
                         "--car", "1")
    assert status == 0 and "peak |y| = infinite (undamped resonance at 1 m/s)" in out
    status, out, _ = run(capsys, "resonance", *train, "--wavelength", repr(math.pi), "--speeds", "0.5:1.5:0.5",
                         "--car", "1", "--json")
    data = json.loads(out)
    assert data["peak_amplitude_m"] is None and data["peak_reason"].startswith("infinite: undamped resonance")
