import json
import subprocess
import sys

import numpy as np
import pytest

from trainss import modes, preset
from trainss.cli import main

MODE1_BAND_HZ = (0.6924, 0.7114)  # closed forms, Table 1 in vacuum, beta = 0.72, k_theta = 3e7 (docs/paper-notes.md)
MODE2_BAND_HZ = (0.9018, 1.5086)


def run_cli(capsys, *args):
    status = main(list(args))
    out = capsys.readouterr()
    return status, out.out, out.err


def test_modes_json_agrees_with_the_api(capsys):
    status, out, _ = run_cli(capsys, "modes", "--preset", "sakuma2008-table2", "--set", "U=80", "--json")
    assert status == 0
    rows = json.loads(out)["modes"]
    api = modes(preset("sakuma2008-table2", U=80.0))
    np.testing.assert_allclose([r["f_hz"] for r in rows], api.f_hz, rtol=1e-12)
    np.testing.assert_allclose([r["eigenvalue_re"] for r in rows], api.eigenvalues.real, rtol=1e-12)
    assert [r["f_hz"] for r in rows] == sorted(r["f_hz"] for r in rows)


def test_issue_example_ten_undamped_modes_in_the_vacuum_bands(capsys):
    status, out, _ = run_cli(capsys, "modes", "--preset", "sakuma2008-table1-vacuum", "--set", "n_cars=5",
                             "--set", "k_theta=3e7", "--json")
    rows = json.loads(out)["modes"]
    assert status == 0 and len(rows) == 10
    assert all(abs(r["damping_ratio"]) < 1e-12 for r in rows)
    f = np.array([r["f_hz"] for r in rows])
    in_mode1 = (f >= MODE1_BAND_HZ[0] - 1e-4) & (f <= MODE1_BAND_HZ[1])
    in_mode2 = (f >= MODE2_BAND_HZ[0]) & (f <= MODE2_BAND_HZ[1])
    assert in_mode1.sum() == 5  # the five translational modes
    # Four yaw modes lie in the Mode 2 band; the lowest is pulled below it by the free ends (each end car
    # has one coupler instead of two), bounded below by the single car's yaw frequency.
    assert in_mode2.sum() == 4
    outside = f[~in_mode1 & ~in_mode2]
    single_car_yaw = modes(preset("sakuma2008-table1-vacuum", n_cars=1, k_theta=3e7)).f_hz[1]
    assert outside.size == 1 and single_car_yaw < outside[0] < MODE2_BAND_HZ[0]


def test_config_file_and_set_order(tmp_path, capsys):
    config = tmp_path / "train.toml"
    config.write_text("n_cars = 2\nU = 10.0\n")
    status, out, _ = run_cli(capsys, "modes", "--config", str(config), "--set", "U=20", "--json")
    assert status == 0
    api = modes(preset("sakuma2008-table2", n_cars=2, U=20.0))
    np.testing.assert_allclose([r["f_hz"] for r in json.loads(out)["modes"]], api.f_hz, rtol=1e-12)


@pytest.mark.parametrize("args, fragment", [
    (["modes", "--preset", "nope"], "unknown preset 'nope'"),
    (["modes", "--set", "beta=2"], "beta = 2.0 is out of range"),
    (["modes", "--set", "n_cars=__import__('os').system('echo hi')"], "n_cars"),
    (["modes", "--set", "speed=3"], "unknown parameter"),
    (["modes", "--set", "U"], "not FIELD=VALUE"),
    (["modes", "--config", "/nonexistent.toml"], "nonexistent"),
    (["modes", "--bogus"], "unrecognized arguments"),
])
def test_bad_input_exits_2_with_one_line(capsys, args, fragment):
    status, out, err = run_cli(capsys, *args)
    assert status == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err
    assert "Traceback" not in err


@pytest.mark.slow
def test_console_script_runs():
    done = subprocess.run([sys.executable, "-m", "trainss.cli", "modes", "--preset", "sakuma2008-table3"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "f [Hz]" in done.stdout


@pytest.mark.parametrize("command", [
    ["response", "--wavelength", "30"],
    ["resonance", "--wavelength", "50", "--speeds", "30:40:1"],
    ["design-dampers"],
])
def test_force_coefficient_is_spelled_C_E_or_C_dash_E(command):
    from trainss.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(command + ["--C_E", "0.12"]).C_E == 0.12
    assert parser.parse_args(command + ["--C-E", "0.12"]).C_E == 0.12
    assert parser.parse_args(command).C_E == 0.06


def test_response_amplitudes_are_linear_in_C_E_under_either_spelling(capsys):
    base = ["response", "--preset", "sakuma2008-table2", "--wavelength", "30", "--json"]
    amplitudes = []
    for extra in ([], ["--C_E", "0.12"], ["--C-E", "0.12"]):
        assert main(base + extra) == 0
        amplitudes.append([car["y_amp_m"] for car in json.loads(capsys.readouterr().out)["cars"]])
    np.testing.assert_allclose(amplitudes[1], 2 * np.array(amplitudes[0]), rtol=1e-12)
    assert amplitudes[2] == amplitudes[1]
