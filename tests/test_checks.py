"""The shared input checks (trainss._checks): one behaviour per kind of input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trainss import _checks


def test_points_keep_their_order_and_repeats():
    np.testing.assert_array_equal(_checks.real_points("omega", [3.0, 1.0, 3.0]), [3.0, 1.0, 3.0])
    np.testing.assert_array_equal(_checks.real_points("k", 0.5), [0.5])


def test_grids_are_checked_not_sorted():
    np.testing.assert_array_equal(_checks.monotonic_grid("beta", [0.8, 0.5]), [0.8, 0.5])
    with pytest.raises(ValueError, match=r"strictly increasing; t\[2\] = 1.0 follows 1.0"):
        _checks.increasing_grid("t", [0.0, 1.0, 1.0])
    # the one normalisation: an onset scan runs upwards in speed
    np.testing.assert_array_equal(_checks.speed_scan("speeds", [20.0, 10.0, 0.0]), [0.0, 10.0, 20.0])


@pytest.mark.parametrize("call, error, match", [
    (lambda: _checks.real_scalar("dt", "0.1", low=0, low_open=True), TypeError, r"dt = '0.1' is not a real"),
    (lambda: _checks.real_scalar("dt", True), TypeError, "dt = True"),
    (lambda: _checks.real_scalar("dt", math.nan), ValueError, "dt = nan is out of range"),
    (lambda: _checks.real_scalar("dt", 0.0, low=0, low_open=True, unit="s"), ValueError,
     r"allowed range \(0, inf\) s"),
    (lambda: _checks.positive_int("every", 0), ValueError, "every = 0 .* integers >= 1"),
    (lambda: _checks.positive_int("every", 3.0), ValueError, "every = 3.0"),
    (lambda: _checks.positive_int("every", "3"), TypeError, "every = '3' is not a number"),
    (lambda: _checks.car_index("car", 0, 5), ValueError, r"car = 0 .* integers 1\.\.5"),
    (lambda: _checks.one_of("entry", "station", ("all", "tunnel")), ValueError, "entry = 'station'"),
    (lambda: _checks.real_points("k", [1 + 1j]), ValueError, "k must be real"),
    (lambda: _checks.real_points("k", ["a"]), TypeError, "k = \\['a'\\] is not an array of numbers"),
    (lambda: _checks.real_points("k", [[0.1]]), ValueError, "1-D"),
    (lambda: _checks.real_points("k", []), ValueError, "k is empty; give a non-empty"),
    (lambda: _checks.real_points("k", [0.1], min_size=2), ValueError, "at least 2 values"),
    (lambda: _checks.real_points("k", [0.1, np.inf]), ValueError, r"k\[1\] = inf is not finite"),
    (lambda: _checks.real_points("V", [5.0, 0.0], low=0, low_open=True, unit="m/s"), ValueError,
     r"V\[1\] = 0.0 is out of range; allowed range \(0, inf\) m/s"),
    (lambda: _checks.monotonic_grid("U", [0.0, 2.0, 1.0]), ValueError, "not strictly monotonic"),
    (lambda: _checks.monotonic_grid("n", [1.0, 2.5], integer=True), ValueError, "must be integers"),
    (lambda: _checks.speed_scan("speeds", [-1.0, 5.0]), ValueError, r"\[0, inf\) m/s"),
    (lambda: _checks.equally_spaced_times("t", [0.0, 0.1, 0.3]), ValueError, "equally spaced"),
])
def test_bad_input_names_the_argument_its_value_and_the_range(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_equal_spacing_allows_the_round_off_of_linspace():
    timepts, dt = _checks.equally_spaced_times("t", np.linspace(0.0, 1000.0, 10**5 + 1))
    assert dt == pytest.approx(0.01, rel=1e-12) and timepts.size == 10**5 + 1
