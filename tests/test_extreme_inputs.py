"""Extreme and malformed inputs: the right number in a safe scale, or one line naming the argument."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from trainss import (
    InputError,
    InputTypeError,
    TrainParameters,
    apply_weighting,
    en12299_lateral_comfort,
    plant,
    preset,
    weighted_rms_from_signal,
)
from trainss.cli import main

TIMES = np.arange(0.0, 60.0, 0.01)


def test_a_deeply_nested_toml_array_is_an_input_error(tmp_path, capsys):
    text = "k_f = " + "[" * 5000 + "]" * 5000 + "\n"
    with pytest.raises(InputError, match=r"nests arrays .* deeper"):
        TrainParameters.from_toml(text=text)
    config = tmp_path / "deep.toml"
    config.write_text(text)
    assert main(["modes", "--config", str(config)]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1


@pytest.mark.parametrize("value, element", [("1,,2,3,4", "k_f[1] = ''"), ("1,2,x,4,5", "k_f[2] = 'x'"),
                                            ("1,2,-3,4,5", "k_f[2] = -3.0")])
def test_the_message_names_the_element_at_fault(capsys, value, element):
    assert main(["modes", "--set", f"k_f={value}"]) == 2
    err = capsys.readouterr().err
    assert element in err and len(err.splitlines()) == 1


def test_plant_name_of_the_wrong_type_names_name():
    with pytest.raises(InputTypeError, match="name = 5 is not a str"):
        plant(preset("sakuma2008-table2"), name=5)


@pytest.mark.parametrize("scale", [{"force": 1e300, "length": 1e-300}, {"force": 1e-300, "length": 1e300}])
def test_units_that_leave_double_precision_are_refused_with_the_range(scale):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning on the way to the refusal
        with pytest.raises(InputError, match=r"scale = .*beyond double precision \(force / length = 1e[+-]600\)"):
            plant(preset("sakuma2008-table2"), scale=scale)


def test_units_far_from_si_but_representable_give_the_same_system():
    params = preset("sakuma2008-table2", n_cars=2)
    si, scaled = plant(params), plant(params, scale={"force": 1e100, "length": 1e-100})
    # y_s = y / 1e-100 m for Fy_s = Fy / 1e100 N: the gain from Fy_s to y_s is 1e200 times the SI one
    channel = (["y[1]", "y[2]"], ["Fy[1]", "Fy[2]"])
    np.testing.assert_allclose(scaled[channel].dcgain(), 1e200 * si[channel].dcgain(), rtol=1e-10)


def test_comfort_of_accelerations_near_the_largest_double_is_scale_free():
    """Linear in the signal: 1e308 times the unit signal's figures, not NaN."""
    unit = np.sin(2 * np.pi * 1.3 * TIMES)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        big = en12299_lateral_comfort(1e308 * unit, TIMES)
        rms = weighted_rms_from_signal(1e308 * unit, TIMES)
    small = en12299_lateral_comfort(unit, TIMES)
    np.testing.assert_allclose(big.window_rms_mps2, 1e308 * small.window_rms_mps2, rtol=1e-12)
    assert big.a_p95_mps2 == pytest.approx(1e308 * small.a_p95_mps2, rel=1e-12)
    assert rms == pytest.approx(1e308 * weighted_rms_from_signal(unit, TIMES), rel=1e-12)
    constant = en12299_lateral_comfort(np.full(TIMES.size, 1e308), TIMES)
    assert np.all(np.isfinite(constant.window_rms_mps2))


@pytest.mark.slow
def test_a_time_step_the_weighting_cannot_resolve_is_refused():
    signal = np.sin(np.arange(5.0))
    # the bilinear filter: the corner step underflows; the FFT filter (the default): its start-up
    # padding would be 2e301 samples; each says so with the time step, before any work
    with pytest.raises(InputError, match=r"dt = 1e-300 s, too small for the weighting.*allowed: dt >="):
        apply_weighting(signal, np.arange(5) * 1e-300, method="bilinear")
    with pytest.raises(InputError, match=r"dt = 1e-300 s pads the record with .* samples, allowed at most"):
        apply_weighting(signal, np.arange(5) * 1e-300)
    for method in ("bilinear", "fft"):
        apply_weighting(signal, np.arange(5) * 1e-6, method=method)  # a fast but resolvable sampling
