"""Active secondary suspension on the bogie vehicle (trainss.active.bogie): identities, the must-show, stability.

The identities are exact (eigenvalues to 1e-9): an ideal skyhook on frames held still is a damper from
the body to the ground, a force fed back from the secondary elongation rate is a larger secondary
damper, and a zero controller leaves the passive train. The must-show is the issue's: on the 16-car
hs-bogie train at 300 km/h, under buffeting and the German low-disturbance track, LQG and skyhook on
the tail car cut its worst floor point's W_d RMS by at least 30 % with at most 5 kN RMS per actuator
and the strokes within the bump stops (docs/active.md, "Active suspension on the bogie vehicle").
"""

from __future__ import annotations

import numpy as np
import pytest

import trainss
from trainss.active import BogieActiveDesign, design_active_bogie
from trainss.active.bogie import (
    LoopMatrix,
    bogie_loop,
    loop_rms,
    measurement_names,
    skyhook_controller,
    stability_check,
)
from trainss.errors import InputError
from trainss.model import speed_model

SOURCES = {"buffeting": trainss.BuffetingForce(), "track": trainss.TrackIrregularity("german-low")}
TAIL_SKYHOOK_GAIN = 1.6e6      # N s/m: the tuned gain of the 16-car train at 300 km/h, rounded down


def _same_spectrum(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance from an eigenvalue of either set to the other set, over the spectral radius."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    gap = max(np.max(np.min(np.abs(a[:, None] - b[None, :]), axis=1)),
              np.max(np.min(np.abs(b[:, None] - a[None, :]), axis=1)))
    return float(gap / np.max(np.abs(a)))


@pytest.mark.parametrize("U", [0.0, 83.3, 300.0])
def test_ideal_skyhook_on_fixed_frames_is_a_damper_to_the_ground(U):
    # frames held still are the ground: the secondary damper (at the actuator's height) then damps the
    # body's absolute velocity, exactly what the ideal skyhook u = -c v does
    train = trainss.preset("hs-bogie", n_cars=2).replace(bogies="fixed")
    assert train.actuator_height == train.secondary_damper_height
    c = 2.5e5
    loop = LoopMatrix(train, (2,)).matrix(U, skyhook_controller(c, (2,), roll_off_hz=None))
    damped = train.replace(c_f=(train.c_f, train.c_f + c), c_b=(train.c_b, train.c_b + c))
    assert _same_spectrum(np.linalg.eigvals(loop), np.linalg.eigvals(speed_model(damped).state_matrix(U))) < 1e-9


@pytest.mark.parametrize("U", [0.0, 83.3, 300.0])
def test_force_fed_back_from_the_secondary_rate_is_a_larger_secondary_damper(U):
    # free frames: the actuator pushes the body and takes its reaction from the frame, so u = -c times
    # the elongation rate at its height is a damper between body and frame (the secondary damper + c)
    train = trainss.preset("hs-bogie", n_cars=2)
    c = 4e4
    loop = bogie_loop(train, skyhook_controller(c, (2,), roll_off_hz=None, signal="vs"), [2], U=U,
                      feedback="secondary_rates")
    # the loop's own states: the train's and its W_d filters' (poles that do not move)
    damped = train.replace(c_f=(train.c_f, train.c_f + c), c_b=(train.c_b, train.c_b + c))
    passive = bogie_loop(damped, skyhook_controller(0.0, (2,), roll_off_hz=None), [2], U=U)
    assert _same_spectrum(np.linalg.eigvals(loop.A), np.linalg.eigvals(passive.A)) < 1e-9


def test_ideal_skyhook_on_free_frames_is_a_damper_to_the_ground_reacting_on_the_frame():
    # with the reaction on the frame the skyhook is a damper c from the body to the ground plus the
    # equal and opposite force on the frame: M q'' + (C + c g g_b^T) q' + K q = 0 with g_b the body
    # point's rows and g = g_b - g_frame the actuator's (the elongation at its height)
    train = trainss.preset("hs-bogie", n_cars=2)
    U, c = 83.3, 2e5
    model = speed_model(train)
    m = model.matrices(U)
    rates = trainss.plant(train, ("supports", "secondary_rates"), output_cars=[2])
    n = m.M.shape[0]
    body = np.asarray(rates.C)[:2, n:]              # body velocity at the actuators' height, front and rear
    elongation = np.asarray(rates.C)[2:, n:]        # body minus frame there
    M, C, K = (np.asarray(x.toarray() if hasattr(x, "toarray") else x, dtype=float) for x in (m.M, m.C, m.K))
    C = C + c * elongation.T @ body
    Minv = np.linalg.inv(M)
    second_order = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    loop = LoopMatrix(train, (2,)).matrix(U, skyhook_controller(c, (2,), roll_off_hz=None))
    assert _same_spectrum(np.linalg.eigvals(loop), np.linalg.eigvals(second_order)) < 1e-9


def test_zero_controller_is_the_passive_train():
    train = trainss.preset("hs-bogie", n_cars=2)
    loop = bogie_loop(train, skyhook_controller(0.0, (2,), roll_off_hz=None), [2], comfort_cars=[1, 2])
    rms = loop_rms(loop, train, SOURCES, np.full(len(measurement_names([2])), 1e-3))
    ride = trainss.ride_response(train, SOURCES, en12299=False)
    for source, stats in [(None, ride.combined)] + [(s, ride.statistics(s)) for s in SOURCES]:
        for j in (1, 2):
            for k, point in enumerate(("front", "centre", "rear")):
                expected = stats.a_wd_rms_mps2[0, j - 1, k]
                assert rms.value(f"a_wd_{point}[{j}]", source) == pytest.approx(expected, rel=1e-9)
        for k, end in enumerate(("front", "rear")):
            assert rms.value(f"ds_{end}[2]", source) == pytest.approx(stats.stroke_rms_m[0, 1, k], rel=1e-9)
    assert np.all(rms.by_source["noise"] == 0.0)       # no controller: the noise reaches nothing


def test_skyhook_identity_with_roll_off_tends_to_the_ideal():
    # the roll-off's corner far above the modes: the loop's train eigenvalues approach the ideal skyhook's
    train = trainss.preset("hs-bogie", n_cars=1)
    family = LoopMatrix(train, (1,))
    ideal = np.linalg.eigvals(family.matrix(83.3, skyhook_controller(1e5, (1,), roll_off_hz=None)))
    slow = np.linalg.eigvals(family.matrix(83.3, skyhook_controller(1e5, (1,), roll_off_hz=1e5)))
    kept = slow[np.abs(slow) < 1e4]
    assert _same_spectrum(np.sort_complex(kept), np.sort_complex(ideal)) < 1e-3


@pytest.fixture(scope="module")
def tail_lqg() -> BogieActiveDesign:
    return design_active_bogie(trainss.preset("hs-bogie", n_cars=16), "lqg", schedule_speeds=[250 / 3],
                               stability_range=None)


@pytest.fixture(scope="module")
def tail_skyhook() -> BogieActiveDesign:
    return design_active_bogie(trainss.preset("hs-bogie", n_cars=16), "skyhook", gain=TAIL_SKYHOOK_GAIN,
                               stability_range=None)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["tail_lqg", "tail_skyhook"])
def test_tail_car_comfort_force_and_stroke_must_show(which, request):
    d = request.getfixturevalue(which)
    assert d.cars == (16,) and d.comfort_car == 16 and d.U_mps == pytest.approx(83.333, abs=1e-3)
    # the passive tail car as ride_response gives it (docs/ride.md: 0.360 m/s^2, the rear pivot)
    assert d.passive_wd_rms_mps2 == pytest.approx(0.3602, abs=5e-4)
    assert d.reduction >= 0.30
    assert np.all(d.force_rms_n <= 5e3)
    assert np.all(3 * d.stroke_rms_m <= d.clearance_m) and d.clearance_m == 0.04
    assert d.within_limits
    # the noise is in the total: sources and noise add in variance
    parts = d.wd_rms_by_source_mps2
    assert set(parts) == {"buffeting", "track", "noise"} and parts["noise"] > 0
    assert d.wd_rms_mps2 == pytest.approx(np.sqrt(sum(v**2 for v in parts.values())), rel=1e-12)


def test_stability_check_finds_the_passive_divergence_and_certifies_below_it():
    # the 2-car train diverges near 355 m/s; skyhook on the tail car neither causes nor cures it
    train = trainss.preset("hs-bogie", n_cars=2)
    loop = LoopMatrix(train, (2,))
    controller = skyhook_controller(3e5, (2,))
    check = stability_check(lambda U: loop.matrix(U, controller), (0.0, 400.0), 5.0)
    passive = stability_check(speed_model(train).state_matrix, (0.0, 400.0), 5.0, certify_range=False)
    assert 350.0 < passive.critical_speed_mps < 360.0
    assert check.critical_speed_mps == pytest.approx(passive.critical_speed_mps, abs=0.5)
    assert check.certificate.certified and check.certificate.range_mps == (0.0, check.speeds_mps[
        np.searchsorted(check.speeds_mps, check.critical_speed_mps) - 1])
    assert not check.stable


@pytest.mark.slow
@pytest.mark.parametrize("method", ["lqg", "skyhook"])
def test_tail_car_designs_over_the_speed_range(method):
    # the full designs: LQG scheduled on 10..400 m/s, skyhook tuned; stability on a 2 m/s grid and proved
    # between. The passive 16-car train diverges at 347.1 m/s (the head car's yaw): the tail car's
    # actuators do not move it, so the loops are stable exactly up to it, not to 400 m/s
    d = design_active_bogie(trainss.preset("hs-bogie", n_cars=16), method)
    assert d.reduction >= 0.30 and d.within_limits
    assert d.passive_critical_speed_mps == pytest.approx(347.12, abs=0.05)
    assert d.stability.critical_speed_mps == pytest.approx(d.passive_critical_speed_mps, abs=0.1)
    assert d.stability.certificate.certified and d.stability.certificate.range_mps[1] >= 346.0
    assert not d.stable


def test_bad_input_names_the_argument():
    train = trainss.preset("hs-bogie", n_cars=2)
    cases = [({"method": "pid"}, "method = 'pid'"), ({"cars": [3]}, "cars entry = 3"),
             ({"force_limit": 0.0}, "force_limit = 0.0"), ({"check_step": 0.0}, "check_step = 0.0"),
             ({"gain": 1e9, "method": "skyhook"}, "gain = 1000000000.0"),
             ({"stability_range": (10.0, 5.0)}, "stability_range[1] = 5.0")]
    for kwargs, text in cases:
        with pytest.raises(InputError, match=text.replace("[", r"\[").replace("]", r"\]")):
            design_active_bogie(train, **kwargs)
    with pytest.raises(InputError, match=r"params\.U = 0\.0"):
        design_active_bogie(train.replace(U=0.0))
    with pytest.raises(InputError, match="jacobs"):
        design_active_bogie(train.replace(jacobs=True))
    with pytest.raises(InputError, match="params is a TrainParameters; the secondary actuators need a Bogie"):
        design_active_bogie(trainss.preset("sakuma2008-table2"))
    with pytest.raises(TypeError, match="params = 'x' is not a TrainParameters"):
        design_active_bogie("x")
