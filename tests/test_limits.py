"""Work too large for the machine is refused up front, naming the size and the limit.

The estimates are checked against the peak memory the jobs really take (traced in a fresh
process), so "refused" means "would not have fitted", and the limit does not refuse jobs that would.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import trainss.sweep as sweep_module
from trainss import TooLargeError, TrainParameters, modes, preset, stability_map
from trainss.cli import main

ALL_RANGES = [  # every command option parsed as START:STOP:STEP
    ["onset", "--speeds"],
    ["loci", "--k", "1", "--speeds"],
    ["resonance", "--wavelength", "30", "--speeds"],
    ["stability-map", "--out", "never.nc", "--sweep", "C_N=0:0.01:0.01", "--speeds"],
    ["stability-map", "--out", "never.nc", "--sweep"],
    ["design-dampers", "--speeds"],
]


def test_a_train_has_a_representable_number_of_cars():
    for n in (1e300, 10**7, 2**63):
        with pytest.raises(TooLargeError, match=r"n_cars = .* is out of range; allowed range: integers 1\.\.1000000"):
            TrainParameters(n_cars=n)
    assert TrainParameters(n_cars=1_000_000).n_cars == 1_000_000


@pytest.mark.parametrize("command", ALL_RANGES)
def test_a_range_of_1e18_points_is_refused_on_every_command(command, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    value = "U=0:1e9:1e-9" if command[-1] == "--sweep" else "0:1e9:1e-9"
    assert main(command + [value]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has 1e+18 points; the limit is 10000000 points" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, fragment", [
    (["response", "--wavelength", "30", "--set", "n_cars=10000000"], "integers 1..1000000"),
    (["response", "--wavelength", "30", "--set", "n_cars=500000", "--max-memory", "500M"],
     ("the sparse matrices of a 500000-car train would need about 2.53 GB of memory; the limit is 524 MB "
     "(set by --max-memory)")),
    (["modes", "--set", "n_cars=20000", "--max-memory", "8G"],
     "the dense 40000 x 40000 matrices of a 20000-car train would need about 51.2 GB"),
    (["onset", "--speeds", "0:10:5", "--set", "n_cars=5000", "--max-memory", "8G"],
     "the dense 20000-state model of a 5000-car train would need about 32 GB"),
    (["modes", "--max-memory", "lots"], "memory size 'lots' is not valid"),
    # found by tests/test_fuzz.py: the CasADi problem of 5 million force speeds took 24 GB before the OOM killer
    pytest.param(["design-dampers", "--vars", "c_f", "--set", "n_cars=2", "--n-speeds", "5000000"],
                 "a damper design of a 2-car train at 5000000 force speeds would need about 360 GB",
                 marks=pytest.mark.slow),  # damper_problem solves two steady states at 5e6 speeds before it refuses
])
def test_cli_refuses_what_does_not_fit_naming_size_and_limit(capsys, args, fragment):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_the_environment_sets_the_limit_for_the_api(monkeypatch):
    monkeypatch.setenv("TRAINSS_MAX_MEMORY", "1G")
    with pytest.raises(TooLargeError, match=r"the limit is 1.07 GB \(set by TRAINSS_MAX_MEMORY\)"):
        modes(preset("sakuma2008-table2", n_cars=5000))
    monkeypatch.setenv("TRAINSS_MAX_MEMORY", "none")  # no limit: a small job runs as ever
    assert modes(preset("sakuma2008-table2", n_cars=2)).eigenvalues.size == 4


def test_a_stability_map_too_large_is_refused_before_any_work(monkeypatch):
    monkeypatch.setenv("TRAINSS_MAX_MEMORY", "4G")
    monkeypatch.setattr(sweep_module, "_compute_chunk", lambda task: pytest.fail("the map started"))
    with pytest.raises(TooLargeError, match=r"a stability map of 400000000 points with 20 eigenvalues each"):
        stability_map(preset("sakuma2008-table1-air"), {"U": np.arange(0.0, 4e5), "C_N": np.linspace(0, 0.02, 1000)},
                      scheduler="serial", progress=False)


PEAK = """
import json, sys, tracemalloc
import numpy as np
from trainss import TravellingForce, eigen_loci, modes, onsets, plant, preset, steady_state
from trainss import _limits
kind, n = sys.argv[1], int(sys.argv[2])
speeds = np.linspace(50.0, 100.0, 10)
jobs = {"banded": (lambda t: steady_state(t, TravellingForce(wavelength=30.0), speeds), _limits.banded_bytes(n, 10)),
        "modes": (modes, _limits.dense_state_bytes(4 * n)),
        "plant": (plant, _limits.dense_state_bytes(4 * n)),
        "onsets": (lambda t: onsets(t, [100.0, 110.0]), _limits.dense_state_bytes(4 * n)),
        "loci": (lambda t: eigen_loci(t, [100.0, 105.0, 110.0]), _limits.locus_bytes(4 * n, 3))}
job, estimate = jobs[kind]
job(preset("sakuma2008-table2", n_cars=2))  # imports and caches: not part of the job's memory
tracemalloc.start()  # numpy's arrays (LAPACK's work arrays included) are traced
job(preset("sakuma2008-table2", n_cars=n))
print(json.dumps({"used": tracemalloc.get_traced_memory()[1], "estimate": estimate}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("kind, n", [("banded", 30_000), ("modes", 150), ("plant", 150), ("onsets", 150),
                                     ("loci", 150)])
def test_the_estimates_bound_the_memory_really_used(kind, n):
    done = subprocess.run([sys.executable, "-c", PEAK, kind, str(n)], capture_output=True, text=True, timeout=300,
                          env={"OPENBLAS_NUM_THREADS": "1", "PATH": ""}, check=True)
    measured = json.loads(done.stdout)
    # an upper bound, and not so loose that it refuses jobs that would fit (within 4x)
    assert measured["used"] <= measured["estimate"] <= 4 * measured["used"], measured
