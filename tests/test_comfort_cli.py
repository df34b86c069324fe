"""``trainss buffeting`` as a ride-comfort engineer drives it: measured spectra from a TOML
config or a CSV file, speed lists in any order, km/h display, the worst floor point of every car."""

from __future__ import annotations

import json

import numpy as np
import pytest

from trainss import BuffetingForce, buffeting_response, preset
from trainss.cli import main

TABLE2 = preset("sakuma2008-table2")
F_HZ = [0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0]
PSD = [1.0e3, 2.0e4, 8.0e4, 6.0e4, 2.0e4, 4.0e3, 1.0e2]
MEASURED = BuffetingForce(table_f_hz=F_HZ, table_psd=PSD, table_speed_mps=97.2)


def run(capsys, *words):
    status = main(["buffeting", *words])
    out = capsys.readouterr()
    return status, (json.loads(out.out) if "--json" in words and status == 0 else out.out), out.err


@pytest.fixture
def measured_toml(tmp_path):
    path = tmp_path / "measured.toml"
    path.write_text(f"[buffeting]\ntable_f_hz = {F_HZ}\ntable_psd = {PSD}\ntable_speed_mps = 97.2\n")
    return path


def test_tabulated_spectrum_from_toml_with_a_speed_list(capsys, measured_toml):
    status, data, err = run(capsys, "--config", str(measured_toml), "--speeds", "83.3,97.2,111.1", "--json")
    assert status == 0 and err == ""
    assert data["speeds_mps"] == [83.3, 97.2, 111.1]
    expected = buffeting_response(TABLE2, MEASURED, [83.3, 97.2, 111.1])
    np.testing.assert_allclose(data["cars"][4]["a_wd_rms_mps2"]["rear"], expected.a_wd_rms_mps2[:, 4, 2],
                               rtol=1e-12)
    # Strouhal similarity of the table: the force RMS goes as U^2
    assert data["force_rms_npm"][2] / data["force_rms_npm"][0] == pytest.approx((111.1 / 83.3) ** 2, rel=1e-12)


def test_the_config_keeps_train_fields_beside_its_buffeting_table(capsys, tmp_path):
    path = tmp_path / "both.toml"
    path.write_text("n_cars = 3\n[buffeting]\nC_E = 0.03\n")
    _, data, _ = run(capsys, "--config", str(path), "--json")
    assert len(data["cars"]) == 3
    expected = buffeting_response(TABLE2.replace(n_cars=3), BuffetingForce(C_E=0.03))
    assert data["cars"][0]["y_rms_m"][0] == pytest.approx(expected.y_rms_m[0, 0], rel=1e-12)
    # a flag is applied after the table
    _, flagged, _ = run(capsys, "--config", str(path), "--C_E", "0.06", "--json")
    assert flagged["cars"][0]["y_rms_m"][0] == pytest.approx(2 * data["cars"][0]["y_rms_m"][0], rel=1e-12)


def test_spectrum_from_a_csv_file_equals_the_toml_table(capsys, tmp_path, measured_toml):
    csv = tmp_path / "spectrum.csv"
    csv.write_text("frequency_hz,psd\n" + "".join(f"{f},{s}\n" for f, s in zip(F_HZ, PSD)))
    toml = tmp_path / "by_path.toml"
    toml.write_text("[buffeting]\ntable_csv = \"spectrum.csv\"\ntable_speed_mps = 97.2\n")   # relative to the TOML
    _, from_table, _ = run(capsys, "--config", str(measured_toml), "--speeds", "90", "--json")
    _, from_csv, _ = run(capsys, "--config", str(toml), "--speeds", "90", "--json")
    assert from_csv == from_table
    _, from_flag, _ = run(capsys, "--table-csv", str(csv), "--speeds", "90", "--json")
    expected = buffeting_response(TABLE2, BuffetingForce(table_f_hz=F_HZ, table_psd=PSD), [90.0])
    assert from_flag["cars"][1]["y_rms_m"][0] == pytest.approx(expected.y_rms_m[0, 1], rel=1e-12)


@pytest.mark.slow
def test_descending_ranges_and_km_per_hour_display(capsys):
    _, down, _ = run(capsys, "--speeds", "120:80:-20", "--json")
    _, up, _ = run(capsys, "--speeds", "80:120:20", "--json")
    assert down["speeds_mps"] == [120.0, 100.0, 80.0]
    assert down["cars"][2]["y_rms_m"] == up["cars"][2]["y_rms_m"][::-1]
    _, kmh, _ = run(capsys, "--speeds", "120:80:-20", "--units", "kmh", "--json")
    assert kmh == down                                            # JSON stays SI
    status, text, _ = run(capsys, "--speeds", "100", "--units", "kmh")
    assert status == 0 and "U [km/h]" in text and "  360.00 " in text


def test_text_table_names_each_cars_worst_floor_point(capsys):
    status, text, _ = run(capsys, "--speeds", "102.3")
    assert status == 0
    r = buffeting_response(TABLE2, BuffetingForce(), [102.3])
    row = next(line for line in text.splitlines() if line.strip().startswith("102.30"))
    for j in range(5):
        p = int(np.argmax(r.a_wd_rms_mps2[0, j]))
        assert f"{r.a_wd_rms_mps2[0, j, p]:.4f} {r.positions[p]}" in row
    # the worst point of Table 2's cars is a support, three times the centre's 0.077 m/s^2
    assert "centre" not in row and "0.2618 rear" in row


@pytest.mark.parametrize("config, words, message", [
    ("[buffeting]\ntable_fhz = [1.0, 2.0]\n", (), "unknown key(s) ['table_fhz']"),
    ("[buffeting]\ntable_f_hz = [1.0, 2.0]\n", (), "give both table_f_hz and table_psd"),
    ("buffeting = 3\n", (), "is not a table"),
    ("[buffeting]\ntable_csv = \"missing.csv\"\n", (), "cannot read the spectrum CSV"),
    ("", ("--speeds", "100:200:-10"), "STEP must be nonzero and point from START to STOP"),
    ("", ("--speeds", "80,-5"), "train speeds must be > 0"),
])
def test_bad_config_and_speeds_are_one_line_errors(capsys, tmp_path, config, words, message):
    path = tmp_path / "bad.toml"
    path.write_text(config)
    status, _, err = run(capsys, "--config", str(path), *words)
    assert status == 2 and message in err and err.count("\n") == 1


def test_the_issues_command_gives_the_comfort_keys(capsys, measured_toml):
    status, data, _ = run(capsys, "--config", str(measured_toml), "--speeds", "83.3,97.2,111.1", "--json")
    assert status == 0
    expected = buffeting_response(TABLE2, MEASURED, [83.3, 97.2, 111.1])
    car = data["cars"][4]
    np.testing.assert_allclose(car["a_yp95"]["rear"], expected.a_yp95_mps2[:, 4, 2], rtol=1e-12)
    np.testing.assert_allclose(car["n_mv_lateral"]["rear"], 6 * np.array(car["a_yp95"]["rear"]), rtol=1e-12)
    assert car["n_mv_class"]["rear"][0] in ("comfortable", "medium")
    assert data["wz_method"] == "classic" and data["wz_resolution_hz"] == 0.2
    assert len(data["modes"]) == 3 and {"f_hz", "damping_ratio", "share"} <= set(data["modes"][0][0])
    assert sum(m["share"] for m in data["modes"][1]) == pytest.approx(1.0, rel=1e-9)
    assert len(car["mode_share_worst"][0]) == len(data["modes"][0])
    # the keys that were there stay
    assert {"y_rms_m", "alpha_rms_rad", "a_wd_rms_mps2", "accel_rms_mps2", "wz", "wz_by_position"} <= set(car)


def test_intensity_profile_and_wake_load_from_toml(capsys, tmp_path):
    path = tmp_path / "tail.toml"
    path.write_text("n_cars = 8\n[buffeting]\nintensity = [1, 1, 1, 1, 1, 1, 1.2, 1.5]\nwake_C_W = 0.05\n"
                    "wake_strouhal = 0.15\n")
    _, data, _ = run(capsys, "--config", str(path), "--speeds", "111.1", "--json")
    force = BuffetingForce(intensity=(1, 1, 1, 1, 1, 1, 1.2, 1.5), wake_C_W=0.05, wake_strouhal=0.15)
    expected = buffeting_response(TABLE2.replace(n_cars=8), force, [111.1])
    np.testing.assert_allclose([c["a_wd_rms_mps2"]["rear"][0] for c in data["cars"]], expected.a_wd_rms_mps2[0, :, 2],
                               rtol=1e-12)
    status, text, _ = run(capsys, "--config", str(path), "--speeds", "111.1")
    assert status == 0 and "intensity 1, 1, 1, 1, 1, 1, 1.2, 1.5; wake load C_W = 0.05 at St_W = 0.15" in text


def test_measured_car_forces_from_csv(capsys, tmp_path):
    f = np.linspace(0.5, 8.0, 61)
    truth = BuffetingForce(table_f_hz=f, table_psd=4e4 * np.exp(-((f - 3.0) / 1.5) ** 2), intensity=(1, 1, 1, 1.2, 1.6))
    from trainss import force_csd

    csd = force_csd(TABLE2.replace(U=97.2), truth, f)
    rows = "".join(f"{fk},{j + 1},{csd[k, 2 * j, 2 * j].real}\n" for j in range(5) for k, fk in enumerate(f))
    (tmp_path / "forces.csv").write_text("frequency_hz,car,psd\n" + rows)
    path = tmp_path / "forces.toml"
    path.write_text("[buffeting]\ncar_force_csv = \"forces.csv\"\ntable_speed_mps = 97.2\n")
    status, data, _ = run(capsys, "--config", str(path), "--speeds", "97.2", "--json")
    assert status == 0
    expected = buffeting_response(TABLE2, truth, [97.2])
    # the conversion is exact away from the frequencies where a 25 m car holds whole wavelengths (interpolated)
    np.testing.assert_allclose([c["a_wd_rms_mps2"]["rear"][0] for c in data["cars"]], expected.a_wd_rms_mps2[0, :, 2],
                               rtol=2e-3)


def test_speeds_beyond_the_mach_range_are_flagged_in_text_and_json(capsys):
    status, text, err = run(capsys, "--speeds", "250,320")
    assert status == 0 and "320.00*" in text and "250.00 " in text and "* above the model's range Mach 0.9" in text
    assert "Mach 0.94" in err
    _, data, _ = run(capsys, "--speeds", "250,320", "--json")
    assert any(w.startswith("U = 320 m/s is Mach 0.94") for w in data["warnings"])
