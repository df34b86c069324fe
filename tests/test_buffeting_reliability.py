"""Buffeting: what a record or a grid cannot resolve is said or refused, a speed refused
alone leaves the others computed, the work's memory is estimated before it starts, undamped trains
are marginal, and messages name the argument the user gave."""

from __future__ import annotations

import json
import math
import re
import tracemalloc

import numpy as np
import pytest
import scipy.special

import trainss.buffeting.grids as buffeting_grids
import trainss.buffeting.spectra as buffeting_spectra
import trainss.design.problem as design_problem
from trainss import (
    BuffetingForce,
    InputError,
    InputTypeError,
    TooLargeError,
    buffeting_forces,
    buffeting_response,
    preset,
    simulate_buffeting,
)
from trainss._limits import memory_limit_override
from trainss.buffeting.spectra import GRID_CHANGE_WARNING
from trainss.cli import main

TABLE2 = preset("sakuma2008-table2")


def run(capsys, *words):
    status = main(list(words))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


# ---- 2. a record's Nyquist frequency ------------------------------------------------------------------
@pytest.mark.parametrize("dt, force, lost", [(0.2, BuffetingForce(), "0.719"), (0.5, BuffetingForce(), "1"),
                                             (0.01, BuffetingForce(strouhal=10.0), "1")])
def test_a_step_that_loses_most_of_the_field_is_refused(dt, force, lost):
    # main: 0.32 (dt 0.2), 0.003 (dt 0.5) and 0.0 (St 10 at dt 0.01) of the spectral RMS, without a word
    with pytest.raises(InputError, match=rf"timepts: {lost} of the field's variance lies above the record's Nyquist "
                                         rf"frequency .* dt = {dt:g} s"):
        simulate_buffeting(TABLE2, force, np.arange(0.0, 60.0, dt))


def test_a_step_longer_than_the_band_names_the_step_not_the_wavelengths():
    # main: "wavelengths is empty"
    with pytest.raises(InputError, match=r"timepts step dt = 10 s.*give a step dt <= 0.0234 s"):
        simulate_buffeting(TABLE2, BuffetingForce(), np.arange(0.0, 6000.0, 10.0))


def test_the_variance_above_nyquist_is_the_log_normal_tail():
    """dt = 0.1 s: f_N = 5 Hz; the log-normal band's share above it is erfc(ln(f_N/f_E)/(s sqrt 2))/2."""
    force = BuffetingForce()
    sim = simulate_buffeting(TABLE2, force, np.arange(0.0, 120.0, 0.1))
    found = [w for w in sim.warnings if "Nyquist" in w]
    share = float(re.match(r"([0-9.e-]+) of the field's variance", found[0]).group(1))
    f_e = force.centre_frequency(TABLE2)
    expected = 0.5 * scipy.special.erfc(math.log(5.0 / f_e) / (force.log_width * math.sqrt(2)))
    assert share == pytest.approx(expected, abs=5e-5)          # 3 digits printed
    with pytest.warns(RuntimeWarning, match="of the field's variance lies above the record's Nyquist"):
        buffeting_forces(TABLE2, force, np.arange(0.0, 120.0, 0.1))


@pytest.mark.slow
def test_a_step_long_for_the_newmark_rule_is_said_and_a_short_one_is_silent():
    # dt = 0.05 s: nothing above Nyquist, but the trapezoidal rule answers 5 Hz as 6.6 Hz: y RMS 7 % low
    spectral = buffeting_response(TABLE2, BuffetingForce(), en12299=False, modes=False)
    coarse = simulate_buffeting(TABLE2, BuffetingForce(), np.arange(0.0, 600.0, 0.05))
    fine = simulate_buffeting(TABLE2, BuffetingForce(), np.arange(0.0, 600.0, 0.01))
    shift = float(re.search(r"a frequency ([0-9.]+) higher", coarse.warnings[0]).group(1))
    low = 1 - coarse.y_rms() / spectral.y_rms_m[0]
    assert "Newmark" in coarse.warnings[0] and np.all(low > 0.03) and np.all(low < shift)
    assert fine.warnings == () and np.all(np.abs(fine.y_rms() / spectral.y_rms_m[0] - 1) < 0.02)


# ---- 3. a long train near its divergence, and a speed refused alone ---------------------------------
@pytest.mark.parametrize("U", [320.0, 370.0])
def test_a_long_train_below_its_onset_is_computed_and_agrees_with_the_modal_grid(U, monkeypatch):
    # main: "pass band of Mode 2 (3.9e-32-1.16 Hz) ... needs 2e33 frequencies" for 65 cars and more, though
    # the 100-car train is stable to 372.8 m/s
    p = preset("sakuma2008-table2", n_cars=65)
    bands = buffeting_response(p, BuffetingForce(), [U], en12299=False, modes=False)
    assert bands.grid == "bands" and bands.not_computed == (None,) and bands.grid_points[0] < 1000
    monkeypatch.setattr(buffeting_grids, "MODAL_GRID_MAX_CARS", 65)        # the same train, every eigenvalue
    modal = buffeting_response(p, BuffetingForce(), [U], en12299=False, modes=False)
    assert modal.grid == "modal"
    np.testing.assert_allclose(bands.a_wd_rms_mps2, modal.a_wd_rms_mps2, rtol=1e-6)
    np.testing.assert_allclose(bands.y_rms_m, modal.y_rms_m, rtol=1e-6)


@pytest.mark.slow
def test_the_100_car_train_is_computed_at_every_speed_up_to_its_onset(capsys):
    status, out, _err = run(capsys, "buffeting", "--set", "n_cars=100", "--speeds", "320,340:365:5,372")
    rows = [line for line in out.splitlines() if re.match(r"\s+3[0-9]{2}\.00", line)]
    assert status == 0 and len(rows) == 8 and "nan" not in out and "not computed" not in out


@pytest.mark.slow
def test_a_speed_refused_alone_leaves_the_others_computed(monkeypatch, capsys):
    p = preset("sakuma2008-table2", n_cars=65)
    speeds = [320.0, 350.0, 370.0]
    full = buffeting_response(p, BuffetingForce(), speeds, en12299=False, modes=False)
    # a grid limit between the speeds' grids: 320 m/s needs more points than the others
    limit = int(full.grid_points[0]) - 1
    assert full.grid_points[1:].max() <= limit
    monkeypatch.setattr(buffeting_grids, "BUFFETING_GRID_POINTS", limit)
    r = buffeting_response(p, BuffetingForce(), speeds, en12299=False, modes=False)
    assert r.not_computed[0] and "the limit is" in r.not_computed[0] and r.not_computed[1:] == (None, None)
    assert np.all(np.isnan(r.a_wd_rms_mps2[0])) and r.stable[0] and r.stability[0] == "stable"
    np.testing.assert_array_equal(r.a_wd_rms_mps2[1:], full.a_wd_rms_mps2[1:])
    assert any(w.startswith("U = 320 m/s: not computed:") for w in r.warnings)
    assert r.to_dict()["not_computed"][0] == r.not_computed[0]
    status, out, _err = run(capsys, "buffeting", "--set", "n_cars=65", "--speeds", "320,350,370")
    assert status == 0 and "not computed:" in out and out.count("rear") >= 2 * 65 and "nan" not in out
    with pytest.raises(TooLargeError, match="the limit is"):       # nothing computable: the refusal itself
        buffeting_response(p, BuffetingForce(), [320.0])


# ---- 4. memory before the work ------------------------------------------------------------------------
def _no_work(*args, **kwargs):
    raise AssertionError("the work started before the refusal")


def test_the_memory_of_many_speeds_is_refused_before_any_work(capsys, monkeypatch):
    # the work begins with the first speed's matrices: none is assembled before the refusal
    monkeypatch.setattr(buffeting_spectra, "assemble", _no_work)
    with memory_limit_override(100e6), pytest.raises(TooLargeError, match=r"399001 speeds .* would need about"):
        buffeting_response(TABLE2, BuffetingForce(), np.arange(1.0, 400.0005, 0.001))
    # main: 1:400:0.001 still growing at 180 s; the JSON report alone is estimated before the run
    status, _, err = run(capsys, "buffeting", "--speeds", "1:400:0.001", "--json", "--max-memory", "4G")
    assert status == 2 and "the JSON report of 399001 speeds" in err and "would need about" in err


@pytest.mark.slow
def test_a_speed_keeps_no_spectra_after_it_is_done():
    """The memory held grows by kilobytes a speed (main kept every speed's PSDs: 50 kB for 5 cars)."""
    def peak(n_speeds):
        tracemalloc.start()
        buffeting_response(TABLE2, BuffetingForce(), np.linspace(60.0, 120.0, n_speeds), keep_psd=False,
                           en12299=False)
        size = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return size

    per_speed = (peak(240) - peak(60)) / 180
    assert per_speed < 8_000


# ---- 5. messages ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("words, named", [
    (("--log-width", "4"), r"log_width = 4.0; log_width <= 3.61 keeps it"),
    (("--speed-ratio", "1e-30"), r"speed_ratio = 1e-30 .* speed_ratio >= 1.64e-12"),
    (("--log-width", "3"), r"log_width = 3.0; at most 1.39 at this speed"),
])
def test_a_band_the_train_cannot_resolve_names_the_argument_given(capsys, words, named):
    # main: "wavelengths = 7.8e-13 m is too short" for both
    status, _out, err = run(capsys, "buffeting", *words)
    assert status == 2 and re.search(named, err) and "wavelengths =" not in err


@pytest.mark.parametrize("words", [("--C_E", "0"), ("--set", "rho_f=0"), ("--strouhal", "1e-30")])
def test_no_raw_numpy_warning_and_a_zero_field_is_said(capsys, words):
    # main: "trainss: warning: invalid value encountered in divide" for each
    status, _out, err = run(capsys, "buffeting", *words)
    assert status == 0 and "invalid value" not in err and "encountered" not in err
    if words[0] != "--strouhal":
        assert "the field is zero" in err and "every response is exactly 0" in err


def test_the_quasi_static_field_is_converged_and_a_coarse_grid_says_it_is_not():
    # main: St = 1e-30 printed a half-grid change of 0.37 (the strokes' rounding) without a note
    quiet = buffeting_response(TABLE2, BuffetingForce(strouhal=1e-30))
    assert quiet.grid_change[0] < 1e-5 and quiet.warnings == ()
    coarse = buffeting_response(TABLE2, BuffetingForce(), grid_density=0.03, en12299=False, modes=False)
    fine = buffeting_response(TABLE2, BuffetingForce(), grid_density=4.0, en12299=False, modes=False)
    error = np.abs(coarse.a_wd_rms_mps2 / fine.a_wd_rms_mps2 - 1).max()
    assert coarse.grid_change[0] > GRID_CHANGE_WARNING and error > 0.1
    assert error <= coarse.grid_change[0]           # the warning's figure bounds the error
    assert any("converged to about that much only" in w for w in coarse.warnings)


@pytest.mark.parametrize("field, value", [("table_f_hz", ["1", "2"]), ("table_f_hz", [True, 2.0]),
                                          ("table_psd", [1.0, False]), ("intensity", (1, 1, 1, 1, True)),
                                          ("speed_ratio", "0.8"), ("speed_ratio", True)])
def test_numbers_only_one_type_rule(field, value):
    # main accepted the strings and the bools inside the arrays, and refused speed_ratio = "0.8"
    kwargs = {"table_f_hz": [1.0, 2.0], "table_psd": [1.0, 1.0]} if field.startswith("table") else {}
    kwargs[field] = value
    with pytest.raises(InputTypeError, match=field):
        BuffetingForce(**kwargs)


@pytest.mark.parametrize("words, named", [
    (("--objective", "comfort", "--n-speeds", "0"), "n_speeds = 0 is out of range"),
    (("--objective", "comfort", "--band", "-0.1"), "band = -0.1 is out of range"),
    (("--n-speeds", "5000000"), "at 5000000 force speeds would need about"),
])
def test_design_refuses_its_band_before_any_work(capsys, monkeypatch, words, named):
    # main: the comfort objective accepted both; 5 million speeds solved two steady states (16 s) first:
    # now neither the band's grid nor a steady state is computed before the refusal
    monkeypatch.setattr(design_problem, "design_band", _no_work)
    monkeypatch.setattr(design_problem, "steady_state", _no_work)
    status, _out, err = run(capsys, "design-dampers", *words)
    assert status == 2 and named in err


# ---- 6. undamped trains ---------------------------------------------------------------------------------
def test_the_undamped_train_is_marginal_and_its_response_unbounded(capsys):
    # main: "unstable (largest real part 3.86e-16)" for the vacuum train at 100 m/s
    status, out, err = run(capsys, "buffeting", "--preset", "sakuma2008-table1-vacuum", "--speeds", "100")
    assert status == 0 and "marginal (undamped)" in out and "grows without bound" in out
    assert "unstable" not in out + err and "marginal" in err
    status, out, _ = run(capsys, "buffeting", "--preset", "sakuma2008-table1-vacuum", "--speeds", "100", "--json")
    data = json.loads(out)
    assert data["stability"] == ["marginal"] and data["stable"] == [False]
    with pytest.raises(InputError, match=r"marginal .* grows without bound"):
        simulate_buffeting(preset("sakuma2008-table1-vacuum", U=100.0), BuffetingForce(),
                           np.arange(0.0, 10.0, 0.01))
