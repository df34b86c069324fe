"""Hostile input to every command and to the public functions: no traceback, no NaN
printed as a result, exit status 2 and one line for bad input, memory bounded by the size limits.

The command line runs in this process through `trainss.cli.main`, so an exception that escapes is a
traceback. Trains are small and examples few: each command gets a handful of hypothesis examples
over its numeric options (huge, tiny, negative, zero, NaN, inf, not a number), the same ones on every
run; ``TRAINSS_FUZZ_EXAMPLES=200 python -m pytest tests/test_fuzz.py`` explores further, at random.
The last section keeps each defect that exploring found as one direct call (each failed before its fix).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import resource

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import trainss
from trainss import BuffetingForce, InputError, TrainParameters, TravellingForce, preset
from trainss.cli import main

NUMBER_TEXTS = st.one_of(
    st.sampled_from(["1e300", "-1e300", "1e-300", "5e-324", "1e308", "0", "-0", "-1", "-2.5", "0.5", "1", "2", "3",
                     "30", "100", "1e6", "nan", "inf", "-inf", "abc", "", " ", "1,2", "0x10", "1e", "--1"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**20, 10**20).map(str))


def _slow_but_legal(text: str) -> bool:
    """A range of 1e3 to 1e7 points: legal (below the limit) and only slow, so left out here."""
    try:
        start, stop, step = (float(x) for x in text.split(":"))
        count = (stop - start) / step + 1
    except (ValueError, ZeroDivisionError):
        return False
    return 1e3 < count <= 1e7


RANGE_TEXTS = st.one_of(
    st.sampled_from(["0:1e9:1e-9", "0:400:50", "5", "0", "-5", "50:10:5", "0:10:0", "0:10:-1", "nan:1:1",
                     "0:inf:1", "1:2", "a:b:c", "", "1e300:1e301:1e299", "1e-300:2e-300:1e-300", "10:10:1",
                     "0:1e8:1", "100:101:1e-12"]),
    st.tuples(NUMBER_TEXTS, NUMBER_TEXTS, NUMBER_TEXTS).map(":".join).filter(lambda text: not _slow_but_legal(text)))
FIELDS = TrainParameters.field_names()
SET = st.tuples(st.sampled_from(FIELDS), NUMBER_TEXTS).map(lambda fv: ["--set", f"{fv[0]}={fv[1]}"])
SMALL = ["--set", "n_cars=2"]
DEEPER = os.environ.get("TRAINSS_FUZZ_EXAMPLES")
EXAMPLES = {"max_examples": int(DEEPER) if DEEPER else 12, "derandomize": not DEEPER, "deadline": None,
            "database": None, "suppress_health_check": [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]}


def _options(pairs: dict[str, st.SearchStrategy]) -> st.SearchStrategy:
    """A few of the given options, each with a hostile value, and maybe a hostile --set."""
    chosen = st.lists(st.sampled_from(sorted(pairs)), min_size=1, max_size=3, unique=True)
    return chosen.flatmap(lambda names: st.tuples(*[pairs[n].map(lambda v, n=n: [n, v]) for n in names])).map(
        lambda items: [x for item in items for x in item]) | SET


COMMANDS = {
    "modes": (["modes", *SMALL], {"--max-memory": NUMBER_TEXTS}),
    "bands": (["bands"], {"--max-memory": NUMBER_TEXTS}),
    "loci": (["loci", "--k", "1", "--speeds", "0:300:100", *SMALL],
             {"--k": NUMBER_TEXTS, "--speeds": RANGE_TEXTS, "--k0": NUMBER_TEXTS}),
    "response": (["response", "--wavelength", "30", *SMALL],
                 {"--wavelength": NUMBER_TEXTS, "--speed": NUMBER_TEXTS, "--C_E": NUMBER_TEXTS}),
    "response-strouhal": (["response", "--wavelength", "30", *SMALL], {"--strouhal": NUMBER_TEXTS}),
    "resonance": (["resonance", "--preset", "sakuma2008-table3", "--wavelength", "100", "--speeds", "60:80:5",
                   "--set", "n_cars=3", "--car", "2"],
                  {"--wavelength": NUMBER_TEXTS, "--speeds": RANGE_TEXTS, "--car": NUMBER_TEXTS,
                   "--C_E": NUMBER_TEXTS}),
    "onset": (["onset", "--preset", "sakuma2008-table1-air", "--speeds", "0:400:100", *SMALL],
              {"--speeds": RANGE_TEXTS}),
    "stability-map": (["stability-map", "--preset", "sakuma2008-table1-air", "--sweep", "C_N=0:0.02:0.01",
                       "--speeds", "0:300:100", "--scheduler", "serial", "--no-progress", *SMALL],
                      {"--speeds": RANGE_TEXTS, "--workers": NUMBER_TEXTS,
                       "--sweep": st.tuples(st.sampled_from(["U", "C_N", "k_theta", "n_cars", "beta"]),
                                            RANGE_TEXTS).map("=".join)}),
    "design-dampers": (["design-dampers", "--vars", "c_f", "--starts", "1", "--no-verify", "--n-speeds", "3",
                        *SMALL],
                       {"--budget": NUMBER_TEXTS, "--sigma": NUMBER_TEXTS, "--yaw-weight": NUMBER_TEXTS,
                        "--wavelength": NUMBER_TEXTS, "--C_E": NUMBER_TEXTS, "--speeds": RANGE_TEXTS,
                        "--band": NUMBER_TEXTS, "--n-speeds": NUMBER_TEXTS, "--seed": NUMBER_TEXTS}),
    "reproduce": (["reproduce", "--only", "no-such-analysis", "--no-progress"], {"--jobs": NUMBER_TEXTS}),
    "buffeting": (["buffeting", *SMALL],
                  {"--speeds": RANGE_TEXTS, "--strouhal": NUMBER_TEXTS, "--log-width": NUMBER_TEXTS,
                   "--speed-ratio": NUMBER_TEXTS, "--C_E": NUMBER_TEXTS, "--max-memory": NUMBER_TEXTS}),
    "buffeting-corcos": (["buffeting", "--coherence", "corcos", "--kappa", "2", *SMALL],
                         {"--kappa": NUMBER_TEXTS, "--speeds": RANGE_TEXTS, "--strouhal": NUMBER_TEXTS}),
    "design-active": (["design-active", "--speeds", "0:200:100", "--check-step", "20", "--critical-scan-max", "300",
                       *SMALL],
                      {"--speeds": RANGE_TEXTS, "--actuators": NUMBER_TEXTS, "--sensors": NUMBER_TEXTS,
                       "--comfort-cars": NUMBER_TEXTS, "--force-limit": NUMBER_TEXTS,
                       "--acceleration-scale": NUMBER_TEXTS, "--stroke-scale": NUMBER_TEXTS,
                       "--sigma": NUMBER_TEXTS, "--check-step": NUMBER_TEXTS, "--critical-scan-max": NUMBER_TEXTS}),
    "design-active-hinf": (["design-active", "--method", "hinf", "--speeds", "50:100:50", "--check-step", "25",
                            "--critical-scan-max", "200", "--set", "n_cars=1"],
                           {"--force-limit": NUMBER_TEXTS, "--acceleration-scale": NUMBER_TEXTS,
                            "--stroke-scale": NUMBER_TEXTS, "--sigma": NUMBER_TEXTS, "--C_E": NUMBER_TEXTS,
                            "--max-memory": NUMBER_TEXTS}),
    "design-dampers-comfort": (["design-dampers", "--objective", "comfort", "--vars", "c_f", "--starts", "1",
                                "--no-verify", "--speeds", "80:100:20", *SMALL],
                               {"--C_E": NUMBER_TEXTS, "--speeds": RANGE_TEXTS, "--car": NUMBER_TEXTS,
                                "--budget": NUMBER_TEXTS}),
    "ride": (["ride", "--preset", "hs-bogie", "--set", "n_cars=1", "--track", "german-low"],
             {"--speeds": RANGE_TEXTS, "--wavelengths": st.tuples(NUMBER_TEXTS, NUMBER_TEXTS).map(",".join),
              "--max-memory": NUMBER_TEXTS}),
    "design-active-field": (["design-active", "--speeds", "0:200:100", "--check-step", "20",
                             "--critical-scan-max", "300", *SMALL],
                            {"--strouhal": NUMBER_TEXTS, "--log-width": NUMBER_TEXTS,
                             "--speed-ratio": NUMBER_TEXTS, "--C_E": NUMBER_TEXTS}),
}

@pytest.fixture(autouse=True)
def bounded_memory(monkeypatch):
    monkeypatch.setenv("TRAINSS_MAX_MEMORY", "1G")


def _check_run(capsys, argv: list[str]) -> None:
    try:
        status = main(argv)
    except SystemExit as exc:  # --help only; argparse's errors are usage errors
        status = exc.code
    out, err = capsys.readouterr()
    assert status in (0, 1, 2), (argv, status, err)
    assert not re.search(r"\bnan\b", out, flags=re.IGNORECASE), (argv, out)
    if status == 2:
        lines = err.strip().splitlines()
        assert lines and all(line.startswith(("trainss", "error:")) for line in lines), (argv, err)
        assert sum(not line.startswith("trainss: warning:") for line in lines) == 1, (argv, err)
    if status == 1:  # a run that failed for a stated reason, or a design that was not verified
        assert "Traceback" not in err and err.strip(), (argv, err)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(COMMANDS))
def test_hostile_options_never_end_in_a_traceback(name, capsys, tmp_path, monkeypatch):
    base, options = COMMANDS[name]
    monkeypatch.chdir(tmp_path)
    if name == "stability-map":
        base = base + ["--out", str(tmp_path / "map.nc")]

    @settings(**EXAMPLES)
    @given(extra=_options(options))
    def run(extra):
        _check_run(capsys, base + extra)

    run()


def test_memory_stays_bounded_by_the_limit():
    # every example above ran under TRAINSS_MAX_MEMORY = 1G: this process never grew past a few GB
    peak_bytes = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    assert peak_bytes < 4 * 2**30


# ---- the Python API ---------------------------------------------------------------------------------
VALUES = st.one_of(
    st.sampled_from([1e300, -1e300, 1e-300, 5e-324, 0.0, -1.0, 0.5, 2.0, math.nan, math.inf, -math.inf, 3, -3, True,
                     None, "abc", [], [1.0, math.nan], [3.0, 2.0, 1.0], [[1.0]], {"a": 1}, 1j, np.array([0.5, 1.0])]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=4))
TRAIN = preset("sakuma2008-table2", n_cars=2)
AIR = preset("sakuma2008-table1-air", n_cars=2)
FORCE = TravellingForce(wavelength=30.0)
FORCE_FIELDS = ("wavelength", "speed", "frequency", "C_E", "strouhal", "speed_ratio")
FIELD = BuffetingForce()
BUFFETING_FIELDS = {"speed_ratio": 0.8, "strouhal": 0.1, "log_width": 0.25, "C_E": 0.06}
TABLE_FIELDS = {"table_f_hz": [1.0, 2.0, 3.0], "table_psd": [1.0, 2.0, 1.0], "table_speed_mps": 100.0}
WEIGHTING_FIELDS = {"f1_hz": 0.4, "f2_hz": 100.0, "f3_hz": 2.0, "f4_hz": 2.0, "q4": 0.63, "gain": 1.0}
TIMES = np.arange(50) * 0.01
F_HZ = np.array([0.5, 1.0, 2.0, 4.0])
ONE_CAR = preset("sakuma2008-table2", n_cars=1)
BOGIE = preset("hs-bogie", n_cars=1)
DESIGN = {"speeds": [50.0, 100.0], "check_step": 25.0, "critical_scan_max": 200.0}
DESIGN_FIELDS = {"speeds": [50.0, 100.0], "actuators": None, "sensors": None, "comfort_cars": None,
                 "force_limit": 5e3, "acceleration_scale": 0.1, "stroke_scale": 1e-3, "sigma": 0.5,
                 "check_step": 25.0, "critical_scan_max": 200.0, "sensor_noise": None, "method": "lqg"}


def _one(defaults: dict, field: str, value) -> dict:
    """``defaults`` with the entry that ``field`` picks (by its index) set to the hostile value."""
    names = list(defaults)
    return defaults | {names[FIELDS.index(field) % len(names)]: value}


_DESIGNS: list = []


def _active_design():
    if not _DESIGNS:
        _DESIGNS.append(trainss.design_active(ONE_CAR, **DESIGN))
    return _DESIGNS[0]


def _hostile_system(value, field: str):
    """A stable second-order system with the hostile value in one of its matrices' entries."""
    matrices = [np.array([[0.0, 1.0], [-1.0, -2.0]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]),
                np.zeros((1, 1))]
    which = FIELDS.index(field) % 4
    try:
        matrices[which][-1, -1] = value
        return control.ss(*matrices)
    except (TypeError, ValueError):  # python-control refuses it itself: the system itself is the value
        return value

CALLS = {
    "TrainParameters": lambda v, f: TrainParameters(**{f: v}),
    "TravellingForce": lambda v, f: TravellingForce(**{"wavelength": 30.0, FORCE_FIELDS[FIELDS.index(f) % 6]: v}),
    "dispersion": lambda v, f: trainss.dispersion(TRAIN, v),
    "wavenumbers": lambda v, f: trainss.wavenumbers(TRAIN, v),
    "wave_loci": lambda v, f: trainss.wave_loci(AIR, 1.0, v, k0=1e4),
    "wave_loci k0": lambda v, f: trainss.wave_loci(AIR, 1.0, [0.0, 10.0], k0=v),
    "steady_state": lambda v, f: trainss.steady_state(TRAIN, FORCE, v),
    "resonance_sweep": lambda v, f: trainss.resonance_sweep(TRAIN, FORCE, v, car=1, refine=False),
    "resonance_sweep car": lambda v, f: trainss.resonance_sweep(TRAIN, FORCE, [30.0, 40.0], car=v, refine=False),
    "resonance_speeds": lambda v, f: trainss.resonance_speeds(TRAIN, v),
    "onsets": lambda v, f: trainss.onsets(AIR, v),
    "eigen_loci": lambda v, f: trainss.eigen_loci(AIR, v),
    "force_amplitudes": lambda v, f: trainss.force_amplitudes(TRAIN, v),
    "force_zero_wavelengths": lambda v, f: trainss.force_zero_wavelengths(v, "yaw", 2),
    "simulate": lambda v, f: trainss.simulate(TRAIN, FORCE, v),
    "paper_time_step": lambda v, f: trainss.response.paper_time_step(TRAIN, k0=v),
    "dimensionless": lambda v, f: TRAIN.dimensionless(k0=v),
    "stability_map": lambda v, f: trainss.stability_map(AIR, {f: v}, speeds=[0.0, 100.0], scheduler="serial",
                                                        progress=False),
    # random buffeting, comfort, active suspension, norms and plants
    "BuffetingForce": lambda v, f: BuffetingForce(**_one(BUFFETING_FIELDS, f, v)),
    "BuffetingForce corcos": lambda v, f: BuffetingForce(coherence="corcos", kappa=v),
    "BuffetingForce table": lambda v, f: BuffetingForce(**_one(TABLE_FIELDS, f, v)),
    "BuffetingForce wake": lambda v, f: trainss.buffeting_response(TRAIN, BuffetingForce(**_one(
        {"wake_C_W": 0.05, "wake_strouhal": 0.2, "wake_height_m": 3.0, "wake_log_width": 0.25, "wake_arm_m": 1.0},
        f, v)), [80.0]),
    "BuffetingForce intensity": lambda v, f: trainss.buffeting_response(TRAIN, BuffetingForce(intensity=v), [80.0]),
    "BuffetingForce.from_car_forces": lambda v, f: BuffetingForce.from_car_forces(TRAIN, *_one(
        {"f_hz": F_HZ, "car_psd": np.ones((TRAIN.n_cars, 4))}, f, v).values()),
    "en12299_lateral_comfort_from_psd": lambda v, f: trainss.en12299_lateral_comfort_from_psd(
        *_one({"f_hz": F_HZ, "psd": np.ones(4)}, f, v).values()),
    "en12299_lateral_comfort_from_psd options": lambda v, f: trainss.en12299_lateral_comfort_from_psd(
        F_HZ, np.ones(4), **_one({"window_s": 5.0, "percentile": 95.0}, f, v)),
    "en12299_comfort_class": lambda v, f: trainss.en12299_comfort_class(v),
    "sperling_wz classic": lambda v, f: trainss.sperling_wz(F_HZ, np.ones(4), resolution_hz=v),
    "buffeting_response": lambda v, f: trainss.buffeting_response(TRAIN, FIELD, v),
    "buffeting_response options": lambda v, f: trainss.buffeting_response(
        TRAIN, FIELD, [80.0], **_one({"grid_density": 1.0, "positions": None, "keep_psd": False}, f, v)),
    "buffeting_response field": lambda v, f: trainss.buffeting_response(
        TRAIN, BuffetingForce(**_one(BUFFETING_FIELDS | {"C_E": 0.06}, f, v)), [80.0]),
    "force_csd": lambda v, f: trainss.force_csd(TRAIN, FIELD, v),
    "response_csd": lambda v, f: trainss.response_csd(TRAIN, FIELD, v),
    "buffeting_forces": lambda v, f: trainss.buffeting_forces(TRAIN, FIELD, v),
    "simulate_buffeting": lambda v, f: trainss.simulate_buffeting(TRAIN, FIELD, v),
    "simulate_buffeting options": lambda v, f: trainss.simulate_buffeting(
        TRAIN, FIELD, np.arange(0.0, 2.0, 0.01), **_one({"seed": 0, "lead_in_s": 1.0, "positions": None}, f, v)),
    "comfort_quadrature": lambda v, f: trainss.comfort_quadrature(TRAIN, FIELD, v),
    "lti_response": lambda v, f: trainss.lti_response(trainss.plant(TRAIN, "floor"), TRAIN, FIELD, f_hz=v),
    "frequency_weighting": lambda v, f: trainss.frequency_weighting(**_one(WEIGHTING_FIELDS, f, v)),
    "weighting_gain": lambda v, f: trainss.weighting_gain(v),
    "apply_weighting": lambda v, f: trainss.apply_weighting(*_one({"signal": np.ones(50), "timepts": TIMES},
                                                                  f, v).values()),
    "weighted_rms_from_psd": lambda v, f: trainss.weighted_rms_from_psd(*_one({"f_hz": F_HZ, "psd": np.ones(4)},
                                                                              f, v).values()),
    "weighted_rms_from_signal": lambda v, f: trainss.weighted_rms_from_signal(
        *_one({"signal": np.ones(50), "timepts": TIMES}, f, v).values()),
    "en12299_lateral_comfort": lambda v, f: trainss.en12299_lateral_comfort(
        np.ones(50), TIMES, **_one({"window_s": 0.1, "percentile": 95.0, "settle_s": 0.0}, f, v)),
    "sperling_lateral_factor": lambda v, f: trainss.sperling_lateral_factor(v),
    "sperling_wz_sinusoid": lambda v, f: trainss.sperling_wz_sinusoid(*_one({"amplitude": 0.1, "f_hz": 2.0},
                                                                            f, v).values()),
    "sperling_wz": lambda v, f: trainss.sperling_wz(*_one({"f_hz": F_HZ, "psd": np.ones(4)}, f, v).values()),
    "design_active": lambda v, f: trainss.design_active(ONE_CAR, **DESIGN | _one(DESIGN_FIELDS, f, v)),
    "design_active field": lambda v, f: trainss.design_active(
        ONE_CAR, **DESIGN, field=BuffetingForce(**_one(BUFFETING_FIELDS | {"C_E": 0.06}, f, v))),
    "ActiveDesign.controller": lambda v, f: _active_design().controller(v),
    "ActiveDesign.closed_loop": lambda v, f: _active_design().closed_loop(v),
    "TrackIrregularity": lambda v, f: trainss.TrackIrregularity(wavelengths_m=(v, 200.0)),
    "TrackIrregularity.from_table": lambda v, f: trainss.TrackIrregularity.from_table(
        *_one({"x": [0.1, 1.0], "psd": [1e-6, 1e-8]}, f, v).values()),
    "TrackIrregularity.realisation": lambda v, f: trainss.TrackIrregularity().realisation(BOGIE, v),
    "TrackIrregularity.temporal_psd": lambda v, f: trainss.TrackIrregularity().temporal_psd(
        *_one({"U": 80.0, "f_hz": F_HZ}, f, v).values()),
    "ride_response": lambda v, f: trainss.ride_response(BOGIE, [FIELD, trainss.TrackIrregularity()], v,
                                                        en12299=False),
    "ride_response options": lambda v, f: trainss.ride_response(
        BOGIE, FIELD, [80.0], **_one({"grid_density": 1.0, "keep_psd": False, "wz_method": "classic",
                                      "en12299": False, "f_hz": None}, f, v)),
    "h2_norm": lambda v, f: trainss.h2_norm(v),
    "h2_norm system": lambda v, f: trainss.h2_norm(_hostile_system(v, f)),
    "plant": lambda v, f: trainss.plant(TRAIN, **_one({"outputs": "centre", "inputs": "forces", "scale": None,
                                                       "output_cars": None}, f, v)),
    "plant actuators": lambda v, f: trainss.plant(TRAIN, "floor", inputs=("forces", "actuators"), actuators=v),
    "plant scale": lambda v, f: trainss.plant(TRAIN, scale={("length", "angle", "force")[FIELDS.index(f) % 3]: v}),
}


@pytest.mark.parametrize("name", list(CALLS))
def test_public_functions_refuse_hostile_values_with_input_errors(name, monkeypatch):
    @settings(**(EXAMPLES | {"max_examples": 2 * EXAMPLES["max_examples"]}))
    @given(value=VALUES, field=st.sampled_from(FIELDS))
    def call(value, field):
        with contextlib.suppress(InputError):
            CALLS[name](value, field)

    call()


# ---- the defects the fuzz of buffeting and design-active found, one call each -----------------------
@pytest.mark.parametrize("call, names", [
    # the field's force, frequencies or convection speed beyond double range at this train
    (lambda: trainss.buffeting_response(TRAIN, BuffetingForce(C_E=1e300)), ("C_E", "F_E")),
    (lambda: trainss.buffeting_response(TRAIN, BuffetingForce(strouhal=1e308)), ("strouhal", "f_E")),
    (lambda: trainss.buffeting_response(TRAIN, BuffetingForce(strouhal=5e-324)), ("strouhal", "f_E")),
    (lambda: trainss.buffeting_response(TRAIN, BuffetingForce(speed_ratio=5e-324)), ("speed_ratio", "V_E")),
    (lambda: trainss.buffeting_response(TRAIN, FIELD, [1e30]), ("F_E", "1e+30")),
    (lambda: trainss.design_active(ONE_CAR.replace(rho_f=1.8e-160), **DESIGN), ("F_E", "C_E")),   # 0/0 ratios
    (lambda: trainss.buffeting_response(TRAIN.replace(rho_f=1e-160), FIELD), ("F_E", "C_E")),
    (lambda: trainss.buffeting_response(TRAIN, BuffetingForce(table_f_hz=[1.0, 2.0], table_psd=[1e-320, 1e-320])),
     ("table_psd", "variance")),
    (lambda: BuffetingForce(log_width=1e300), ("log_width", "1e+300")),
    (lambda: BuffetingForce(log_width=5e-324), ("log_width", "5e-324")),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN, field=BuffetingForce(C_E=1e300)), ("C_E", "F_E")),
    # arrays of the wrong type or shape
    (lambda: trainss.buffeting_response(TRAIN, FIELD, "abc"), ("speeds",)),
    (lambda: trainss.buffeting_response(TRAIN, FIELD, 1j), ("speeds",)),
    (lambda: trainss.force_csd(TRAIN, FIELD, {"a": 1}), ("f_hz",)),
    (lambda: trainss.response_csd(TRAIN, FIELD, "abc"), ("f_hz",)),
    (lambda: trainss.buffeting_forces(TRAIN, FIELD, 1j), ("timepts",)),
    (lambda: BuffetingForce(table_f_hz=[1.0, 2.0, 3.0], table_psd={"a": 1}), ("table_psd",)),
    (lambda: trainss.weighting_gain("abc"), ("f_hz",)),
    (lambda: trainss.apply_weighting("abc", TIMES), ("signal",)),
    (lambda: trainss.weighted_rms_from_signal(np.ones(50), "abc"), ("timepts",)),
    (lambda: trainss.sperling_lateral_factor(1j), ("f_hz",)),
    (lambda: trainss.plant(TRAIN, 1e300), ("outputs",)),
    (lambda: trainss.h2_norm(control.ss([[0.0, 1.0], [-1.0, math.nan]], [[0.0], [1.0]], [[1.0, 0.0]], 0.0)),
     ("sys", "finite")),
    (lambda: trainss.simulate_buffeting(TRAIN, FIELD, np.arange(0.0, 2.0, 0.01), seed=-3), ("seed",)),
    (lambda: trainss.en12299_lateral_comfort(np.ones(50), TIMES, settle_s=1.7976931348623157e308), ("settle_s",)),
    (lambda: trainss.design_dampers(TRAIN.replace(rho_f=0.0), BuffetingForce(), ["c_f"], objective="comfort",
                                    speeds=[80.0, 100.0], starts=1, verify=False), ("rho_f", "zero")),
    # work too large, refused before it starts
    (lambda: trainss.buffeting_response(TRAIN, FIELD, [80.0], grid_density=1e300), ("grid_density",)),
    (lambda: trainss.simulate_buffeting(TRAIN, FIELD, np.arange(0.0, 2.0, 0.01), lead_in_s=6.6e16),
     ("lead_in_s",)),
    pytest.param(lambda: trainss.buffeting_response(preset("sakuma2008-table2", n_cars=200_000), FIELD),
                 ("memory",), marks=pytest.mark.slow),  # a 200000-car train is built before the refusal
    (lambda: trainss.design_active(ONE_CAR, **DESIGN | {"critical_scan_max": 1e300}), ("critical_scan_max",)),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN | {"check_step": 1.7976931348623157e308}), ("check_step",)),
    (lambda: trainss.buffeting_response(TRAIN, FIELD, [80.0], keep_psd=np.array([0.5, 1.0])), ("keep_psd",)),
    # designs the Riccati equations cannot give: refused with the reason
    (lambda: trainss.design_active(ONE_CAR, **DESIGN, sensor_noise={"stroke": 1e-300}), ("sensor_noise['stroke']",)),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN, sensor_noise={"acceleration": 1e300}),
     ("sensor_noise['acceleration']",)),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN | {"acceleration_scale": 1e-300}), ("acceleration_scale",)),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN | {"force_limit": 1e300}), ("force_limit",)),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN | {"speeds": [0.6]}), ("sigma", "disturbance")),
    (lambda: trainss.design_active(ONE_CAR, **DESIGN | {"sigma": 3.0}), ("sigma", "disturbance")),
    (lambda: trainss.design_active(TRAIN.replace(C_b=7e16), **DESIGN), ("params", "U = 50 m/s")),
    (lambda: trainss.design_active(TRAIN.replace(c_visc=1.7e16), **DESIGN), ("params", "U = 50 m/s")),
])
def test_fuzz_findings_are_input_errors_naming_the_argument(call, names):
    with pytest.raises(InputError) as caught:
        call()
    assert all(name in str(caught.value) for name in names), str(caught.value)


@pytest.mark.parametrize("gain", [8e210, 1e-300])
def test_h2_norm_is_linear_in_a_huge_or_tiny_input_gain(gain):
    # 1 / (s + 1)^2 has ||G||_2^2 = int |G|^2 dw / 2 pi = 1/4: its B times gain gives 0.5 gain, not an overflow
    sys = control.ss([[0.0, 1.0], [-1.0, -2.0]], [[0.0], [gain]], [[1.0, 0.0]], 0.0)
    assert trainss.h2_norm(sys) == pytest.approx(0.5 * gain, rel=1e-12)


@pytest.mark.parametrize("argv", [
    ["buffeting", *SMALL, "--set", "beta=0"],          # unstable at its only speed: no grid change to report
    ["buffeting", *SMALL, "--set", "k_f=0", "--coherence", "corcos", "--kappa", "2"],
])
def test_buffeting_of_an_unstable_train_prints_no_nan(argv, capsys):
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert "unstable" in out and not re.search(r"\bnan\b", out, flags=re.IGNORECASE), out
    assert "All-NaN" not in err, err


@pytest.mark.slow
def test_active_design_of_a_train_without_support_springs_reports_an_unbounded_passive_rms(capsys):
    # k_f = k_b = 0: the passive train drifts (a rigid-body mode at s = 0), so its RMS under the
    # stationary field is unbounded; the active suspension holds it, so the design is worth reporting
    free = ONE_CAR.replace(k_f=0.0, k_b=0.0)
    design = trainss.design_active(free, **DESIGN)
    assert np.all(np.isinf(design.passive_wd_rms_mps2)) and np.all(np.isfinite(design.active_wd_rms_mps2))
    assert design.stable and np.all(design.wd_ratio == 0)
    argv = ["design-active", "--set", "n_cars=1", "--set", "k_f=0", "--set", "k_b=0", "--speeds", "50:100:50",
            "--check-step", "25", "--critical-scan-max", "200"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "unbounded" in out and not re.search(r"\bnan\b", out, flags=re.IGNORECASE), out


def test_an_undamped_mode_no_actuator_reaches_is_refused_whatever_sigma():
    # beta = 0 puts both supports, and so both actuators, at the car's centre: they exert no yaw moment,
    # and the yaw mode of the train at rest is undamped
    with pytest.raises(InputError, match=r"params: .* not damped: .* whatever sigma"):
        trainss.design_active(ONE_CAR.replace(beta=0.0), speeds=[0.0, 100.0], check_step=25.0,
                              critical_scan_max=200.0, sigma=0.0)


def test_huge_frequencies_and_amplitudes_give_the_asymptotes_not_nan():
    # |W_d| falls as a power of f above its band: at 1e300 Hz it is 0 to double precision, not inf / inf
    gains = trainss.weighting_gain([1e6, 1e300])
    assert np.all(np.isfinite(gains)) and gains[1] <= gains[0]
    np.testing.assert_allclose(trainss.weighting_gain([0.5, 4.0]), [0.853, 0.512], atol=5e-4)  # ISO 2631-1 Table 3
    # Wz = 0.896 (b^3 F(f) / f)^(1/10) grows as b^0.3: 1e300 m/s^2 gives 1e90 times Wz(1 m/s^2)
    ratio = trainss.sperling_wz_sinusoid(1e300, 2.0) / trainss.sperling_wz_sinusoid(1.0, 2.0)
    assert ratio == pytest.approx(1e90, rel=1e-12)
    assert float(trainss.sperling_lateral_factor(1e300)) == 1.0



@pytest.mark.slow
@pytest.mark.parametrize("change", [{"force_limit": 1e9}, {"field": BuffetingForce(strouhal=10.0)}])
def test_weights_and_fields_slycots_sb10ad_could_not_finish_get_a_verified_h_infinity_controller(change):
    # SB10AD found no stabilizing controller for these weights or this field (the LQG loop reached a
    # finite gamma); the gamma bisection finds one, and its T_zw norm, computed by control.linfnorm,
    # is within the gamma it reports at every schedule speed
    from active_routes import hinf_closed_loop

    design = trainss.design_active(ONE_CAR, method="hinf", robustness=False, **DESIGN | change)
    for U, controller in zip(design.schedule.speeds_mps, design.schedule.designs):
        loop = hinf_closed_loop(design, float(U))
        assert np.max(control.poles(loop).real) < 0, U
        assert float(control.linfnorm(loop)[0]) <= controller[4]["gamma"] * (1 + 1e-3), U


@pytest.mark.slow
@pytest.mark.parametrize("json", [[], ["--json"]])
def test_an_unstable_active_design_exits_1_saying_why_on_stderr(json, capsys):
    # C_E = 7.2e6 makes the design model's disturbance so large that the scheduled loop is unstable
    # at some check speed: a design that failed its check, exit 1 with one line (and the same with --json)
    argv = ["design-active", "--speeds", "0:200:100", "--check-step", "20", "--critical-scan-max", "300",
            *SMALL, "--C_E", "7196186", *json]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("trainss: ") and "unstable" in err[0], err
