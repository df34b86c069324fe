"""Failure and recovery of stability maps, with real processes and real signals.

Checkpoints of different maps never mix (a lock on the output, a fingerprint in every chunk);
what we did not create is never deleted; damaged checkpoints, killed workers, a killed Dask
scheduler and signals end with one line that says what to do; nothing is left running or
half-written on disk.
"""

from __future__ import annotations

import json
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
import xarray as xr

import trainss.sweep as sweep_module
from trainss import InputError, RunError, preset, stability_map
from trainss.cli import main

# 12 chunks of one column of a 20-car train (about 0.1 s each): slow enough to be interrupted
SLOW_TRAIN = preset("sakuma2008-table1-air", n_cars=20)
SLOW_SWEEP = {"U": np.arange(0.0, 401.0, 20.0), "k_theta": np.linspace(0.0, 3.0e7, 12)}
SMALL_TRAIN = preset("sakuma2008-table1-air", n_cars=3)
SMALL_SWEEP = {"U": np.arange(0.0, 301.0, 50.0), "C_N": [0.0, 0.00644, 0.01288, 0.02]}
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")


def small_map(**kwargs):
    return stability_map(SMALL_TRAIN, SMALL_SWEEP, scheduler="serial", progress=False, **kwargs)


@pytest.fixture(scope="module")
def small_reference():
    return small_map()


@pytest.fixture(scope="module")
def slow_reference():
    return stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False)


def _map_script(out: Path, changes: str = "", scheduler: str = "serial", prelude: str = "") -> str:
    return ("import numpy as np\nfrom trainss import preset, stability_map\n" + prelude
            + f"stability_map(preset('sakuma2008-table1-air', n_cars=20{changes}), "
            "{'U': np.arange(0.0, 401.0, 20.0), 'k_theta': np.linspace(0.0, 3.0e7, 12)}, "
            f"scheduler={scheduler!r}, workers=2, progress=False, out={str(out)!r})\n")


def _start(script: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", script], env=ENV, stderr=subprocess.PIPE, text=True)


def _wait_for(condition, child: subprocess.Popen | None = None, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert child is None or child.poll() is None, f"the map ended early: {child.stderr.read()}"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def _chunks(out: Path) -> list[Path]:
    return sorted(out.with_name(out.name + ".parts").glob("chunk-*.npz"))


def _interrupt_after(monkeypatch, count: int) -> None:
    """Make the map stop (as Ctrl-C would) once ``count`` chunks are done."""
    original = sweep_module._compute_chunk
    done = []

    def compute(task):
        if len(done) == count:
            raise KeyboardInterrupt
        done.append(task["index"])
        return original(task)

    monkeypatch.setattr(sweep_module, "_compute_chunk", compute)


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parent = int(stat[stat.rindex(")") + 2:].split()[1])
            children.setdefault(parent, []).append(int(entry.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def _alive(pids: set[int]) -> set[int]:
    from trainss._checkpoints import pid_alive

    return {pid for pid in pids if pid_alive(pid)}


# ---- item 1: checkpoints of different maps cannot mix ------------------------------------------
@pytest.mark.slow
def test_two_maps_on_one_output_cannot_mix(tmp_path, slow_reference):
    # the scenario: map A runs, map B (another k_eta) starts on the same output, both are
    # interrupted, B is resumed. B must be refused while A runs, and its resume must refuse A's chunks.
    out = tmp_path / "mix.nc"
    # map A holds before its third chunk until the interrupt arrives, so that it cannot finish before the
    # refusal and the interrupt, however loaded the machine (with each chunk only 0.2 s slower, it once did)
    gated = ("import time, trainss.sweep\ncompute = trainss.sweep._compute_chunk\ncalls = []\n"
             "def held(task):\n    calls.append(task)\n    while len(calls) > 2:\n        time.sleep(0.05)\n"
             "    return compute(task)\n"
             "trainss.sweep._compute_chunk = held\n")
    first = _start(_map_script(out, prelude=gated))
    try:
        _wait_for(lambda: len(_chunks(out)) >= 2, first)
        lock = json.loads(out.with_name("mix.nc.lock").read_text())
        assert lock["pid"] == first.pid and lock["host"] == socket.gethostname()
        with pytest.raises(RunError, match=rf"being written by another run \(trainss.stability_map, pid {first.pid}"):
            stability_map(SLOW_TRAIN.replace(k_eta=2e4), SLOW_SWEEP, scheduler="serial", progress=False, out=out)
        first.send_signal(signal.SIGINT)
    finally:
        first.wait(timeout=60)
    assert not out.with_name("mix.nc.lock").exists()  # released on the interrupt
    done = len(_chunks(out))
    assert 2 <= done < 12
    with pytest.raises(InputError, match=r"different map: k_eta \(9800.0 in the checkpoints, 20000.0 now\)"):
        stability_map(SLOW_TRAIN.replace(k_eta=2e4), SLOW_SWEEP, scheduler="serial", progress=False, out=out,
                      resume=True)
    assert len(_chunks(out)) == done  # the refused resume touched nothing
    resumed = stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False, out=out, resume=True)
    xr.testing.assert_identical(resumed, slow_reference)


def test_a_chunk_of_another_map_is_refused_not_mixed(tmp_path, monkeypatch):
    # the old race: map A's worker wrote its chunk into map B's directory
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    for out, train in ((a, SMALL_TRAIN), (b, SMALL_TRAIN.replace(k_eta=2e4))):
        _interrupt_after(monkeypatch, 3)
        with pytest.raises(KeyboardInterrupt):
            stability_map(train, SMALL_SWEEP, scheduler="serial", progress=False, out=out)
    monkeypatch.undo()
    foreign = _chunks(a)[1]
    (b.with_name("b.nc.parts") / foreign.name).write_bytes(foreign.read_bytes())
    with pytest.raises(InputError, match=rf"checkpoints in .*{foreign.name} belong to a different map: k_eta"):
        stability_map(SMALL_TRAIN.replace(k_eta=2e4), SMALL_SWEEP, scheduler="serial", progress=False, out=b,
                      resume=True)


def test_a_stale_lock_is_taken_over_and_a_live_one_is_not(tmp_path, small_reference):
    out = tmp_path / "map.nc"
    lock = tmp_path / "map.nc.lock"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    record = {"program": "trainss.stability_map", "pid": dead.pid, "host": socket.gethostname(),
              "started": "2026-01-01T00:00:00+00:00", "token": "0123456789abcdef"}
    lock.write_text(json.dumps(record))
    with pytest.warns(RuntimeWarning, match=rf"took over the lock .* pid {dead.pid} .* is no longer running"):
        xr.testing.assert_identical(small_map(out=out), small_reference)
    assert not lock.exists()
    # a live owner (here: this test's own process) is never broken
    lock.write_text(json.dumps(record | {"pid": os.getpid()}))
    with pytest.raises(RunError, match=rf"pid {os.getpid()} on {socket.gethostname()}, started 2026-01-01"):
        small_map(out=out, resume=True)
    assert json.loads(lock.read_text())["pid"] == os.getpid()
    # nor is a file of that name that is not a trainss lock
    lock.write_text("my notes")
    with pytest.raises(InputError, match="is not a trainss lock"):
        small_map(out=out)
    assert lock.read_text() == "my notes"


# ---- item 2: never delete what we did not create ------------------------------------------------
def test_a_users_folder_named_like_the_checkpoints_survives(tmp_path, capsys):
    # the scenario: mkdir victim.parts; echo x > victim.parts/important.txt;
    # trainss stability-map ... --out victim
    victim = tmp_path / "victim.parts"
    victim.mkdir()
    (victim / "important.txt").write_text("x\n")
    status = main(["stability-map", "--preset", "sakuma2008-table1-air", "--sweep", "C_N=0:0.01:0.005",
                   "--speeds", "0:400:50", "--out", str(tmp_path / "victim"), "--scheduler", "serial",
                   "--no-progress"])
    err = capsys.readouterr().err
    assert status == 2 and "is not a trainss checkpoint directory" in err and err.count("\n") == 1
    assert (victim / "important.txt").read_text() == "x\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["victim.parts"]


def test_a_users_file_inside_our_checkpoints_survives(tmp_path, monkeypatch, small_reference):
    out = tmp_path / "map.nc"
    _interrupt_after(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt):
        small_map(out=out)
    monkeypatch.undo()
    (tmp_path / "map.nc.parts" / "notes.txt").write_text("mine")
    xr.testing.assert_identical(small_map(out=out, resume=True), small_reference)
    assert [p.name for p in (tmp_path / "map.nc.parts").iterdir()] == ["notes.txt"]


# ---- item 7: outputs checked before computing; our temporaries cleaned --------------------------
def test_an_output_that_is_a_directory_fails_before_computing(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(sweep_module, "_compute_chunk", lambda task: calls.append(task) or None)
    (tmp_path / "maps").mkdir()
    with pytest.raises(InputError, match="is a directory; give a file name"):
        small_map(out=tmp_path / "maps")
    assert calls == [] and sorted(p.name for p in tmp_path.iterdir()) == ["maps"]


@pytest.mark.slow
def test_a_kill_during_the_final_write_leaves_no_temporary_after_the_resume(tmp_path, small_reference):
    out = tmp_path / "map.nc"
    flag = tmp_path / "writing"
    slow_write = ("import time, xarray\n_write = xarray.Dataset.to_netcdf\n"
                  "def write(self, *args, **kwargs):\n    _write(self, *args, **kwargs)\n"
                  f"    open({str(flag)!r}, 'w').close()\n    time.sleep(60)\n"
                  "xarray.Dataset.to_netcdf = write\n")
    script = ("import numpy as np\nfrom trainss import preset, stability_map\n" + slow_write
              + "stability_map(preset('sakuma2008-table1-air', n_cars=3), {'U': np.arange(0.0, 301.0, 50.0), "
              "'C_N': [0.0, 0.00644, 0.01288, 0.02]}, scheduler='serial', progress=False, "
              f"out={str(out)!r})\n")
    child = _start(script)
    try:
        _wait_for(flag.exists, child)
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=60)
    left = f".map.nc.{child.pid}.tmp"
    assert (tmp_path / left).exists() and not out.exists()
    with pytest.warns(RuntimeWarning, match="took over the lock"):
        xr.testing.assert_identical(small_map(out=out, resume=True), small_reference)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.nc", "writing"]


# ---- item 6: damaged files and dead helpers end with one line ------------------------------------
def test_a_truncated_chunk_is_computed_again_on_resume(tmp_path, monkeypatch, small_reference):
    out = tmp_path / "map.nc"
    _interrupt_after(monkeypatch, 3)
    with pytest.raises(KeyboardInterrupt):
        small_map(out=out)
    monkeypatch.undo()
    damaged = _chunks(out)[1]
    damaged.write_bytes(damaged.read_bytes()[:100])
    with pytest.warns(RuntimeWarning, match=rf"{damaged.name} is damaged .* computed again"):
        xr.testing.assert_identical(small_map(out=out, resume=True), small_reference)


def test_a_truncated_map_is_computed_again_on_resume(tmp_path, small_reference):
    out = tmp_path / "map.nc"
    small_map(out=out)
    out.write_bytes(out.read_bytes()[:300])
    with pytest.warns(RuntimeWarning, match="is damaged or not a netCDF-3 map"):
        xr.testing.assert_identical(small_map(out=out, resume=True), small_reference)
    xr.testing.assert_identical(xr.load_dataset(out, engine="scipy"), small_reference)


@pytest.mark.slow
def test_cli_second_map_on_a_busy_output_is_one_line(tmp_path, capsys):
    out = tmp_path / "map.nc"
    child = _start(_map_script(out))
    try:
        _wait_for(lambda: len(_chunks(out)) >= 1, child)
        status = main(["stability-map", "--preset", "sakuma2008-table1-air", "--sweep", "C_N=0:0.01:0.005",
                       "--out", str(out), "--scheduler", "serial", "--no-progress"])
    finally:
        child.kill()
        child.wait(timeout=60)
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1 and "is being written by another run" in err


@pytest.mark.slow
@needs_proc
def test_a_killed_local_worker_is_one_line_and_the_map_resumes(tmp_path, slow_reference):
    out = tmp_path / "map.nc"
    killed = []

    def workers() -> list[int]:
        # the workers are the fork server's children (this process's grandchildren)
        return [pid for pid in _descendants(os.getpid()) if _parent(pid) != os.getpid()]

    def kill_a_worker():
        # a chunk is checkpointed (this process computes chunks while the workers start) and a
        # worker has started
        _wait_for(lambda: len(_chunks(out)) >= 1 and workers())
        worker = max(workers())
        os.kill(worker, signal.SIGKILL)
        killed.append(worker)

    thread = threading.Thread(target=kill_a_worker)
    thread.start()
    with pytest.raises(RunError, match=r"a worker process of scheduler='processes' died \(killed by SIGKILL.*"
                                       r"run again with resume=True \(--resume\)"):
        stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="processes", workers=2, progress=False, out=out)
    thread.join()
    assert killed and 1 <= len(_chunks(out)) < 12
    resumed = stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False, out=out, resume=True)
    xr.testing.assert_identical(resumed, slow_reference)


def _parent(pid: int) -> int:
    stat = Path(f"/proc/{pid}/stat").read_text()
    return int(stat[stat.rindex(")") + 2:].split()[1])


@pytest.mark.slow
@needs_proc
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM])
def test_nothing_stays_running_after_a_map_is_killed(tmp_path, signum, slow_reference):
    out = tmp_path / "map.nc"
    child = _start(_map_script(out, scheduler="processes"))
    try:
        _wait_for(lambda: len(_chunks(out)) >= 1, child)
        helpers = _descendants(child.pid)  # fork server, resource tracker, workers
        assert len(helpers) >= 3
        os.kill(child.pid, signum)
    finally:
        child.wait(timeout=60)
    deadline = time.monotonic() + 20
    while _alive(helpers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _alive(helpers) == set()
    assert not out.exists()
    if signum == signal.SIGTERM:  # handled like Ctrl-C: the lock is released
        assert not (tmp_path / "map.nc.lock").exists()
    with pytest.warns() if signum == signal.SIGKILL else _no_warning():
        resumed = stability_map(SLOW_TRAIN, SLOW_SWEEP, scheduler="serial", progress=False, out=out, resume=True)
    xr.testing.assert_identical(resumed, slow_reference)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["map.nc"]  # no lock, checkpoint or temporary left


def _no_warning():
    import warnings

    context = warnings.catch_warnings()
    context.__enter__()
    warnings.simplefilter("error")
    return _Exit(context)


class _Exit:
    def __init__(self, context):
        self.context = context

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.context.__exit__(*exc)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_killed_dask_scheduler_is_one_line(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{_free_port()}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": ENV}
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", address.rsplit(":", 1)[1], "--no-dashboard"], **quiet)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                               "--nthreads", "1", "--no-dashboard"], **quiet)
    out = tmp_path / "map.nc"
    try:
        def ready():
            try:
                with distributed.Client(address, timeout="1s", set_as_default=False) as client:
                    return len(client.scheduler_info()["workers"]) >= 1
            except (OSError, TimeoutError):
                return False

        _wait_for(ready, timeout=60)
        thread = threading.Thread(target=lambda: (_wait_for(lambda: len(_chunks(out)) >= 1), scheduler.kill()))
        thread.start()
        args = ["stability-map", "--preset", "sakuma2008-table1-air", "--set", "n_cars=20", "--sweep", "U=0:400:20",
                "--sweep", "k_theta=0:3e7:2.5e6", "--out", str(out), "--scheduler", address, "--no-progress"]
        status = main(args)
        thread.join()
    finally:
        for process in (worker, scheduler):
            process.kill()
            process.wait(timeout=30)
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1, err
    assert f"lost the connection to the Dask scheduler {address}" in err and "--resume" in err
    assert main(args[:-3] + ["--scheduler", "serial", "--no-progress", "--resume"]) == 0


# ---- a finished map, the code fingerprint, foreign locks, wrong-shaped chunks ---------
def test_a_finished_map_of_another_problem_is_not_replaced_by_a_resume(tmp_path, capsys):
    out = tmp_path / "fin.nc"
    common = ["stability-map", "--preset", "sakuma2008-table1-air", "--set", "n_cars=2", "--speeds", "0:400:50",
              "--scheduler", "serial", "--no-progress", "--out", str(out)]
    assert main(common + ["--sweep", "C_N=0:0.02:0.005"]) == 0
    first = out.read_bytes()
    capsys.readouterr()
    assert main(common + ["--sweep", "C_N=0:0.01:0.005", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "finished map of a different problem" in err and "sweep C_N" in err and len(err.splitlines()) == 1
    assert out.read_bytes() == first
    # the same problem resumed returns the finished map untouched
    assert main(common + ["--sweep", "C_N=0:0.02:0.005", "--resume"]) == 0
    assert out.read_bytes() == first


def test_the_code_fingerprint_covers_every_module_of_the_package(tmp_path):
    """A change to the onset engine (or solvers, _branches, waves, any module) is another code:
    its checkpoints are never mixed with this code's."""
    import shutil

    package = Path(sweep_module.__file__).resolve().parent
    copy = tmp_path / "trainss"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert sweep_module.source_digest(copy) == sweep_module._code_digest()
    for module in ("_critical/onset_scan.py", "solvers.py", "_branches.py", "waves/dispersion_relation.py",
                   "cli/_common.py"):
        changed = copy / module
        original = changed.read_text()
        changed.write_text(original + "\n# changed\n")
        assert sweep_module.source_digest(copy) != sweep_module._code_digest(), module
        changed.write_text(original)


@pytest.mark.parametrize("pid", ['"abc"', "1e30", "-5", "true", "99999999999"])
def test_a_lock_whose_pid_is_no_process_id_is_one_line(tmp_path, capsys, pid):
    out = tmp_path / "map.nc"
    lock = tmp_path / "map.nc.lock"
    text = f'{{"pid": {pid}, "host": "{socket.gethostname()}", "token": "0"}}'
    lock.write_text(text)
    status = main(["stability-map", "--preset", "sakuma2008-table1-air", "--set", "n_cars=1", "--sweep",
                   "C_N=0:0.01:0.01", "--speeds", "0:100:50", "--scheduler", "serial", "--no-progress",
                   "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and "is not a trainss lock" in err and len(err.splitlines()) == 1
    assert lock.read_text() == text and not out.exists()


def test_a_chunk_of_the_right_problem_with_wrong_shapes_is_found_before_computing(tmp_path, monkeypatch,
                                                                                   small_reference):
    out = tmp_path / "map.nc"
    _interrupt_after(monkeypatch, 3)
    with pytest.raises(KeyboardInterrupt):
        small_map(out=out)
    monkeypatch.undo()
    bad = _chunks(out)[1]
    with np.load(bad) as data:
        arrays = {key: data[key] for key in data.files}
    arrays["eigenvalues"] = arrays["eigenvalues"][:, :2]  # the fingerprint stays right
    np.savez(bad, **arrays)
    computed = []
    original = sweep_module._compute_chunk

    def compute(task):
        computed.append(task["index"])
        return original(task)

    monkeypatch.setattr(sweep_module, "_compute_chunk", compute)
    with pytest.warns(RuntimeWarning, match=rf"{bad.name} is damaged .*eigenvalues has shape .* computed again"):
        xr.testing.assert_identical(small_map(out=out, resume=True), small_reference)
    assert computed[0] == 1  # the bad chunk is known before any other chunk is computed


def test_a_map_with_U_swept_holds_onsets_of_its_own_U_grid(capsys, tmp_path):
    """critical_speed and max_real_part of one file describe the same grid: other speeds are refused."""
    with pytest.raises(InputError, match="differ from the swept U"):
        stability_map(SMALL_TRAIN, {"U": np.arange(0.0, 401.0, 50.0)}, speeds=np.arange(0.0, 11.0, 1.0),
                      scheduler="serial", progress=False)
    ds = stability_map(SMALL_TRAIN, {"U": np.arange(0.0, 401.0, 50.0)}, scheduler="serial", progress=False)
    growing = ds["unstable_count"].values > 0
    assert growing.any() and not growing[0]  # at rest the undamped modes are marginal, not growing
    first = float(ds["U"].values[np.argmax(growing)])
    assert float(ds["critical_speed"]) <= first
    assert float(ds["critical_speed"]) > float(ds["U"].values[np.argmax(growing) - 1])
