"""Stability maps: physics agreement, netCDF, checkpoints/resume, and Dask (incl. a killed worker)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import xarray as xr

import trainss.sweep as sweep_module
from trainss import onsets, preset, stability_map
from trainss.model import assemble, first_order
from trainss.sweep import ONSET_CODES

TABLE1_AIR = preset("sakuma2008-table1-air")

# A map slow enough (about 0.1 s per chunk) that a kill lands while it runs: 12 columns of
# a 20-car train, one column per chunk.
SLOW_TRAIN = preset("sakuma2008-table1-air", n_cars=20)
SLOW_SWEEP = {"U": np.arange(0.0, 401.0, 20.0), "k_theta": np.linspace(0.0, 3.0e7, 12)}
SLOW_CHUNKS = 12


def small_map(**kwargs):
    kwargs.setdefault("scheduler", "serial")
    kwargs.setdefault("progress", False)
    return stability_map(TABLE1_AIR.replace(n_cars=3),
                         {"U": np.arange(0.0, 301.0, 20.0), "C_N": [0.0, 0.00644, 0.01288]}, **kwargs)


@pytest.fixture(scope="module")
def slow_reference():
    return stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False)


# ---- what the map says ----------------------------------------------------------------------
def test_map_agrees_with_onsets_and_eigenvalues():
    ds = small_map()
    speeds_fine = np.arange(0.0, 301.0, 7.0)  # another grid: the bisection makes the grid irrelevant
    for c_n in ds["C_N"].values:
        train = TABLE1_AIR.replace(n_cars=3, C_N=float(c_n))
        first = onsets(train, speeds_fine)[0]
        point = ds.sel(C_N=c_n)
        assert ONSET_CODES[first.type] == int(point["onset_type"])
        assert float(point["critical_speed"]) == pytest.approx(first.U_mps, rel=2e-6)
        assert float(point["critical_f_hz"]) == pytest.approx(first.f_hz, rel=1e-5)
        eigs = np.linalg.eigvals(first_order(assemble(train.replace(U=100.0)))[0])
        stored = point.sel(U=100.0)
        stored = stored["eigenvalue_real"].values + 1j * stored["eigenvalue_imag"].values
        assert np.abs(np.sort_complex(eigs) - np.sort_complex(stored)).max() < 1e-10
    np.testing.assert_array_equal(ds["max_real_part"], ds["eigenvalue_real"].max("mode"))
    # the map is stable below and unstable above the critical speed of its column
    critical = ds["critical_speed"]
    unstable = ds["max_real_part"] > 1e-9
    assert bool((unstable == (ds["U"] > critical)).all())


def test_map_critical_speeds_are_where_dense_eigenvalues_cross():
    # an independent route to each column's critical speed: dense eigenvalues of the assembled train
    # (no speed model, no bisection) just below it are stable and just above it are not
    ds = small_map()
    assert np.isfinite(ds["critical_speed"]).all()  # every column has an onset to check
    for c_n in ds["C_N"].values:
        train = TABLE1_AIR.replace(n_cars=3, C_N=float(c_n))
        critical = float(ds["critical_speed"].sel(C_N=c_n))
        growth = lambda U, train=train: np.linalg.eigvals(first_order(assemble(train.replace(U=U)))[0]).real.max()  # noqa: E731
        assert growth(critical * (1 - 1e-4)) < 0 < growth(critical * (1 + 1e-4)), f"C_N = {c_n}"


def test_lower_normal_friction_lowers_the_flutter_speed():
    # Part 1: the C_N/C_T ratio strongly affects stability (C_T fixed, C_N = C_T ... C_T/2)
    ds = stability_map(TABLE1_AIR, {"C_N": [0.00644, 0.0092, 0.01288]}, speeds=np.arange(0.0, 401.0, 10.0),
                       scheduler="serial", progress=False)
    critical = ds["critical_speed"].values
    assert np.all(np.diff(critical) > 0)
    assert critical[-1] / critical[0] > 1.15
    assert ds["max_real_part"].dims == ("C_N",) and "U" in ds.attrs


def test_stable_map_and_padded_modes():
    vacuum = preset("sakuma2008-table1-vacuum")
    ds = stability_map(vacuum, {"n_cars": [1, 2], "U": [0.0, 300.0]}, scheduler="serial", progress=False)
    assert ds["onset_type"].values.tolist() == [ONSET_CODES["none"]] * 2
    assert np.isnan(ds["critical_speed"]).all()
    assert ds.sizes["mode"] == 8
    one_car = ds["eigenvalue_real"].sel(n_cars=1)
    assert np.isnan(one_car.isel(mode=slice(4, None))).all() and np.isfinite(one_car.isel(mode=slice(0, 4))).all()


def test_netcdf_round_trip_is_lossless(tmp_path):
    out = tmp_path / "map.nc"
    ds = small_map(out=out)
    back = xr.load_dataset(out, engine="scipy")
    xr.testing.assert_identical(ds, back)
    assert not (tmp_path / "map.nc.parts").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.nc"]  # no temporary file left behind
    # a plain netCDF-3 reader sees real variables with units
    with scipy.io.netcdf_file(out, "r", mmap=False) as raw:
        assert raw.variables["eigenvalue_imag"].units == b"rad/s"
        assert raw.variables["critical_speed"].dimensions == ("C_N",)
        assert raw.variables["eigenvalue_real"].data.dtype.kind == "f"


@pytest.mark.slow
def test_processes_give_the_same_dataset_as_serial():
    xr.testing.assert_identical(small_map(scheduler="processes", workers=2), small_map())


@pytest.mark.slow
def test_a_continued_map_on_processes_equals_the_serial_one():
    # two chunks of whole k_theta rows, continued column to column: the calling process computes
    # one while the worker starts, the worker the other
    params = TABLE1_AIR.replace(n_cars=3)
    sweep = {"C_N": np.linspace(0.0, 0.02, 11), "k_theta": np.linspace(0.0, 6.0e7, 10)}
    assert sweep_module._chunk_columns(110, 10, False) == 100
    run = lambda **kw: stability_map(params, sweep, speeds=np.arange(0.0, 401.0, 10.0), progress=False,  # noqa: E731
                                     **kw)
    on_processes, serial = run(scheduler="processes", workers=2), run(scheduler="serial")
    xr.testing.assert_identical(on_processes, serial)
    assert np.isfinite(serial["critical_speed"].values).all()  # every column has an onset to agree on


# ---- checkpoints and resume -----------------------------------------------------------------
def _count_chunks(monkeypatch) -> list[int]:
    calls: list[int] = []
    original = sweep_module._compute_chunk

    def counting(task):
        calls.append(task["index"])
        return original(task)

    monkeypatch.setattr(sweep_module, "_compute_chunk", counting)
    return calls


@pytest.mark.slow
def test_interrupted_map_resumes_without_recomputing(tmp_path, monkeypatch, slow_reference):
    out = tmp_path / "map.nc"
    parts = tmp_path / "map.nc.parts"
    script = ("import numpy as np\nfrom trainss import preset, stability_map\n"
              f"stability_map(preset('sakuma2008-table1-air', n_cars=20), "
              f"{{'U': np.arange(0.0, 401.0, 20.0), 'k_theta': np.linspace(0.0, 3.0e7, 12)}}, "
              f"scheduler='serial', progress=False, out={str(out)!r})\n")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    child = subprocess.Popen([sys.executable, "-c", script], env=env)
    deadline = time.monotonic() + 60
    try:
        while len(list(parts.glob("chunk-*.npz"))) < 3:
            assert child.poll() is None, "the map finished before it could be interrupted"
            assert time.monotonic() < deadline
            time.sleep(0.01)
        os.kill(child.pid, signal.SIGKILL)  # a real crash: no cleanup runs
    finally:
        child.wait()
    finished = sorted(int(p.stem.split("-")[1]) for p in parts.glob("chunk-*.npz"))
    assert 3 <= len(finished) < SLOW_CHUNKS
    assert not out.exists()  # no half-written map
    calls = _count_chunks(monkeypatch)
    with pytest.warns(RuntimeWarning, match=f"took over the lock .* pid {child.pid} "):  # the killed run's
        resumed = stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False, out=out, resume=True)
    assert sorted(calls) == sorted(set(range(SLOW_CHUNKS)) - set(finished))  # nothing finished is recomputed
    xr.testing.assert_identical(resumed, slow_reference)
    xr.testing.assert_identical(xr.load_dataset(out, engine="scipy"), slow_reference)
    # resuming a finished map reads the file and computes nothing
    calls.clear()
    xr.testing.assert_identical(
        stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False, out=out, resume=True),
        slow_reference)
    assert calls == []


def test_resume_refuses_checkpoints_of_another_map(tmp_path):
    out = tmp_path / "map.nc"
    parts = tmp_path / "map.nc.parts"
    parts.mkdir()
    (parts / "manifest.json").write_text('{"fingerprint": "something else"}')
    with pytest.raises(ValueError, match="different map"):
        small_map(out=out, resume=True)
    assert not out.exists()


# ---- bad input fails fast and writes nothing --------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("sweep, kwargs, match", [
    ({"k_spring": [1.0, 2.0]}, {}, "k_spring"),
    ({"U": []}, {}, "non-empty"),
    ({"U": [0.0, 20.0, 10.0]}, {}, "monotonic"),
    ({"beta": [0.5, 1.5]}, {}, "beta"),
    ({}, {}, "one to three"),
    ({"U": [1.0], "beta": [0.5], "k_b": [1e5], "k_f": [1e5]}, {}, "one to three"),
    ({"U": [0.0, 10.0]}, {"scheduler": "threads"}, "scheduler"),
    ({"U": [0.0, 10.0]}, {"speeds": [5.0]}, "at least 2"),
    ({"U": [0.0, 10.0]}, {"resume": True, "out": None}, "needs out"),
])
def test_bad_input_fails_fast_and_writes_nothing(tmp_path, sweep, kwargs, match):
    kwargs = {"out": tmp_path / "map.nc", **kwargs}
    with pytest.raises(ValueError, match=match):
        stability_map(TABLE1_AIR, sweep, progress=False, **kwargs)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_unreachable_scheduler_fails_fast_and_writes_nothing(tmp_path):
    start = time.monotonic()
    with pytest.raises(ValueError, match="unreachable"):
        stability_map(TABLE1_AIR, {"U": [0.0, 10.0]}, scheduler=f"tcp://127.0.0.1:{_free_port()}",
                      out=tmp_path / "map.nc", progress=False)
    assert time.monotonic() - start < 15
    assert list(tmp_path.iterdir()) == []


# ---- Dask -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as local:
        yield local


@pytest.mark.slow
def test_dask_cluster_gives_the_same_dataset_as_serial(cluster, tmp_path, slow_reference):
    out = tmp_path / "map.nc"
    ds = stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler=cluster.scheduler_address, out=out, progress=False)
    xr.testing.assert_identical(ds, slow_reference)
    xr.testing.assert_identical(xr.load_dataset(out, engine="scipy"), slow_reference)


@pytest.mark.slow
def test_killed_worker_loses_no_points(cluster, tmp_path, slow_reference):
    import distributed

    out = tmp_path / "map.nc"
    parts = tmp_path / "map.nc.parts"
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        pids = list(client.run(os.getpid).values())
    killed: dict[str, object] = {}

    def kill_when_running():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            done = len(list(parts.glob("chunk-*.npz"))) if parts.exists() else 0
            if done >= 1:
                os.kill(pids[0], signal.SIGKILL)  # a real process kill of one worker
                killed["parts_at_kill"] = done
                return
            time.sleep(0.005)

    thread = threading.Thread(target=kill_when_running)
    thread.start()
    ds = stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler=cluster.scheduler_address, out=out, progress=False)
    thread.join()
    assert killed.get("parts_at_kill", SLOW_CHUNKS) < SLOW_CHUNKS, "the worker was not killed while the map ran"
    with pytest.raises(ProcessLookupError):
        os.kill(pids[0], 0)
    xr.testing.assert_identical(ds, slow_reference)
    xr.testing.assert_identical(xr.load_dataset(out, engine="scipy"), slow_reference)
    assert Path(out).exists() and not parts.exists()


# ---- command line ---------------------------------------------------------------------------
def test_cli_stability_map_writes_the_same_map(tmp_path, capsys):
    from trainss.cli import main

    out = tmp_path / "map.nc"
    status = main(["stability-map", "--preset", "sakuma2008-table1-air", "--set", "n_cars=3",
                   "--sweep", "U=0:300:20", "--sweep", "C_N=0:0.01288:0.00644", "--out", str(out),
                   "--scheduler", "serial", "--no-progress"])
    assert status == 0 and "flutter" in capsys.readouterr().out
    xr.testing.assert_identical(xr.load_dataset(out, engine="scipy"), small_map())
    # --resume of a finished map reads it back
    assert main(["stability-map", "--preset", "sakuma2008-table1-air", "--set", "n_cars=3",
                 "--sweep", "U=0:300:20", "--sweep", "C_N=0:0.01288:0.00644", "--out", str(out),
                 "--scheduler", "serial", "--no-progress", "--resume"]) == 0


@pytest.mark.parametrize("args, fragment", [
    (["--sweep", "kk=0:1:1"], "'kk' is not a TrainParameters field"),
    (["--sweep", "U=5:0:1"], "STOP >= START"),
    (["--sweep", "U=0:10:5", "--sweep", "U=0:20:5"], "given twice"),
    ([], "at least one --sweep"),
    (["--sweep", "U=0:10:5", "--scheduler", "udp://x"], "scheduler"),
])
def test_cli_stability_map_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, args, fragment):
    from trainss.cli import main

    status = main(["stability-map", "--preset", "sakuma2008-table1-air", "--out", str(tmp_path / "m.nc"),
                   "--no-progress", *args])
    err = capsys.readouterr().err
    assert status == 2 and fragment in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_three_field_map_keeps_the_sweep_order_and_the_values():
    p = TABLE1_AIR.replace(n_cars=2)
    ds = stability_map(p, {"k_theta": [0.0, 1e7], "U": [0.0, 100.0, 250.0], "beta": [0.5, 0.72, 1.0]},
                       scheduler="serial", progress=False)
    assert ds["eigenvalue_real"].dims == ("k_theta", "U", "beta", "mode")
    assert ds["critical_speed"].dims == ("k_theta", "beta")
    for point in ({"k_theta": 1e7, "U": 250.0, "beta": 0.5}, {"k_theta": 0.0, "U": 100.0, "beta": 1.0}):
        expected = np.linalg.eigvals(first_order(assemble(p.replace(**point)))[0])
        stored = ds.sel(**point)
        stored = stored["eigenvalue_real"].values + 1j * stored["eigenvalue_imag"].values
        assert np.abs(np.sort_complex(expected) - np.sort_complex(stored)).max() < 1e-10
    column = {"k_theta": 1e7, "beta": 0.72}
    first = onsets(p.replace(**column), [0.0, 100.0, 250.0])
    # both locate the crossing to 1e-6 relative or better (here Newton for the map, bisection for onsets)
    assert float(ds["critical_speed"].sel(**column)) == pytest.approx(first[0].U_mps, rel=1e-6)


@pytest.mark.slow
def test_map_plots():
    import matplotlib

    matplotlib.use("Agg")
    from trainss.plots import plot_stability_map

    ds = small_map()
    ax = plot_stability_map(ds).axes[0, 0]
    assert ax.get_ylabel() == "U [m/s]" and ax.get_xlabel() == "C_N [1]"
    line = ax.lines[0]  # the first critical speed over the map
    np.testing.assert_allclose(line.get_ydata(), ds["critical_speed"].values)
    curve = plot_stability_map(ds.isel(U=0), variable="max_real_part")
    assert len(curve.lines[0, 0][0].get_xdata()) == ds.sizes["C_N"]
    with pytest.raises(ValueError, match="not a map variable"):
        plot_stability_map(ds, variable="eigenvalue_real")
