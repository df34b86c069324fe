"""Every path the command line writes: checked before any work, never through a link, never over a
file trainss did not write, always through a temporary and a rename, locked against a second run,
cleaned up after SIGTERM.

The commands that write files are found from the parser (every option ``--out``); each is run on
small inputs (a fake analysis package for ``reproduce``).
"""

from __future__ import annotations

import builtins
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
import uuid
from pathlib import Path

import pytest

from trainss import InputError, RunError
from trainss._checkpoints import OutputLock
from trainss.cli import build_parser, main
from trainss.harness.reproduce import OWNED, reproduce

ANALYSIS = '''
import time
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from trainss.harness.report import Check
FIGURE = "{figure}"
TITLE = "A small analysis"
def run(out_dir):
    time.sleep({sleep})
    fig, ax = plt.subplots(figsize=(1, 1))
    fig.savefig(out_dir / "{figure}.png")
    (out_dir / "{figure}.csv").write_text("x\\n1\\n")
    return [Check("{figure}", "one", 1.0, 1.0, "", rtol=0.1)]
'''


def _package(root: Path, sleep: float = 0.0) -> str:
    name = f"outputs_analyses_{uuid.uuid4().hex[:8]}"
    (root / name).mkdir(parents=True)
    (root / name / "__init__.py").write_text('"""Fake analyses."""\n')
    for figure in ("figA", "figB"):
        (root / name / f"{figure}.py").write_text(textwrap.dedent(ANALYSIS.format(figure=figure, sleep=sleep)))
    return name


@pytest.fixture
def package(tmp_path, monkeypatch) -> str:
    root = tmp_path / "pkgs"
    name = _package(root)
    monkeypatch.syspath_prepend(str(root))
    return name


def _commands(package: str, out: Path) -> dict[str, list[str]]:
    """A small run of every command that has an --out option, writing to ``out``."""
    map_args = ["stability-map", "--preset", "sakuma2008-table1-air", "--set", "n_cars=1", "--sweep",
                "C_N=0:0.01:0.01", "--speeds", "0:200:100", "--scheduler", "serial", "--no-progress"]
    return {"stability-map": map_args + ["--out", str(out / "map.nc")],
            "reproduce": ["reproduce", "--only", "figA,figB", "--no-progress", "--out", str(out / "rp")]}


def test_every_command_that_writes_files_is_covered(package, tmp_path):
    parser = build_parser()
    sub = next(action for action in parser._actions if action.dest == "command")
    writers = {name for name, p in sub.choices.items()
               if any("--out" in action.option_strings for action in p._actions)}
    assert writers == set(_commands(package, tmp_path)), "a new command writes files: add it to _commands"


@pytest.fixture
def reproduce_package(package, monkeypatch):
    import functools

    from trainss.cli import reproduce as cli_reproduce

    monkeypatch.setattr(cli_reproduce, "reproduce", functools.partial(reproduce, package=package))
    return package


def _outputs_of(command: str, out: Path) -> list[Path]:
    """The final files a command writes (known after one run)."""
    if command == "stability-map":
        return [out / "map.nc"]
    return [out / "rp" / name for name in ("report.md", "report.html", "report.json", "figA.png", "figA.csv",
                                           "figB.png", "figB.csv", OWNED)]


@pytest.mark.parametrize("command", ["stability-map", "reproduce"])
def test_every_file_is_written_through_a_temporary_and_a_rename(reproduce_package, tmp_path, monkeypatch,
                                                                capsys, command):
    """No output file is ever opened for writing under its own name: a crash leaves the old file
    or the new one, never half of one."""
    out = tmp_path / "out"
    out.mkdir()
    opened: list[str] = []
    real_open, real_os_open = builtins.open, os.open

    def spy_open(file, mode="r", *args, **kwargs):
        if isinstance(file, (str, os.PathLike)) and any(c in mode for c in "wax+"):
            opened.append(os.fspath(file))
        return real_open(file, mode, *args, **kwargs)

    def spy_os_open(path, flags, *args, **kwargs):
        if flags & (os.O_WRONLY | os.O_RDWR):
            opened.append(os.fspath(path))
        return real_os_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", spy_open)
    monkeypatch.setattr(os, "open", spy_os_open)
    for _ in range(2):  # a first run, and a second over its own files
        assert main(_commands(reproduce_package, out)[command]) == 0
    monkeypatch.undo()
    capsys.readouterr()
    finals = {str(p) for p in _outputs_of(command, out)}
    assert all(Path(p).exists() for p in finals)
    inside = [p for p in opened if Path(p).resolve().is_relative_to(out.resolve())]
    assert inside and not set(inside) & finals
    temporary = re.compile(r"\.[^/]+\.\d+\.tmp$")
    for path in inside:  # only temporaries (.NAME.PID.tmp, in staging directories too) and the lock
        assert temporary.search(path) or path.endswith(".lock") or ".staging." in path, path


@pytest.mark.parametrize("command", ["stability-map", "reproduce"])
def test_a_link_at_an_output_name_is_never_written_through(reproduce_package, tmp_path, capsys, command):
    out = tmp_path / "out"
    out.mkdir()
    (out / "rp").mkdir()
    outside = tmp_path / "outside.txt"
    for final in _outputs_of(command, out)[:3]:
        outside.write_text("precious")
        final.unlink(missing_ok=True)
        final.symlink_to(outside)
        status = main(_commands(reproduce_package, out)[command])
        err = capsys.readouterr().err
        assert outside.read_text() == "precious"
        if command == "reproduce":  # refused before any work
            assert status == 2 and "symbolic link" in err and len(err.splitlines()) == 1
            assert sorted(p.name for p in (out / "rp").iterdir()) == sorted(
                p.name for p in _outputs_of(command, out)[:3] if p.is_symlink())
        else:  # the map replaces the name (a rename), the link's target is untouched
            assert status == 0 and not final.is_symlink()
        final.unlink()


def test_a_users_report_is_never_replaced_and_our_own_is(reproduce_package, tmp_path, capsys):
    out = tmp_path / "rp"
    out.mkdir()
    (out / "report.md").write_text("my notes")
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "report.md exists and was not written by trainss" in err and len(err.splitlines()) == 1
    assert (out / "report.md").read_text() == "my notes" and sorted(p.name for p in out.iterdir()) == ["report.md"]
    (out / "report.md").unlink()
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", str(out)]) == 0
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", str(out)]) == 0  # ours: replaced
    (out / "figA.png").write_bytes(b"edited by the user")
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", str(out)]) == 2
    assert "figA.png was changed since trainss wrote it" in capsys.readouterr().err
    assert (out / "figA.png").read_bytes() == b"edited by the user"


def test_a_report_directory_of_an_earlier_version_is_recognised(reproduce_package, tmp_path, capsys):
    out = tmp_path / "rp"
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", str(out)]) == 0
    (out / OWNED).unlink()  # as written before the list existed: its report.json lists its files
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", str(out)]) == 0
    capsys.readouterr()


def test_a_second_run_on_one_folder_is_refused_while_the_first_runs(package, tmp_path):
    out = tmp_path / "rp"
    out.mkdir()
    with (OutputLock(out, "trainss.reproduce", out / "report.lock"),  # a live run (this process)
          pytest.raises(RunError, match="being written by another run")):
        reproduce(out, only="figA", progress=False, package=package)
    assert sorted(p.name for p in out.iterdir()) == []


@pytest.mark.parametrize("where", ["afile/sub", "/proc/rp", "/sys/rp"])
def test_an_output_directory_that_cannot_be_made_is_one_line(reproduce_package, tmp_path, capsys, monkeypatch,
                                                             where):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("a file")
    assert main(["reproduce", "--only", "figA", "--no-progress", "--out", where]) == 2
    err = capsys.readouterr().err
    assert "cannot be created" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("where", ["/proc/m.nc", "/sys/m.nc"])
def test_a_map_output_on_a_pseudo_file_system_is_one_line(capsys, where):
    assert main(["stability-map", "--sweep", "C_N=0:0.01:0.01", "--speeds", "0:100:50", "--scheduler", "serial",
                 "--no-progress", "--out", where]) == 2
    err = capsys.readouterr().err
    assert "cannot be written" in err and len(err.splitlines()) == 1


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            children.setdefault(int(stat[stat.rindex(")") + 2:].split()[1]), []).append(int(entry.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
def test_sigterm_stops_reproduce_workers_and_removes_the_staging(tmp_path):
    root = tmp_path / "pkgs"
    name = _package(root, sleep=60.0)
    out = tmp_path / "rp"
    script = (f"from trainss.harness.reproduce import reproduce\n"
              f"reproduce({str(out)!r}, jobs=2, progress=False, package={name!r})\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root)] + sys.path), MPLBACKEND="Agg")
    child = subprocess.Popen([sys.executable, "-c", script], env=env, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while len(_descendants(child.pid)) < 3:  # fork server, resource tracker, workers
            assert child.poll() is None, child.stderr.read()
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.05)
        time.sleep(1.0)  # the workers are inside the analyses
        helpers = _descendants(child.pid)
        os.kill(child.pid, signal.SIGTERM)
        child.wait(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    deadline = time.monotonic() + 20
    while any(Path(f"/proc/{pid}").exists() for pid in helpers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in helpers if Path(f"/proc/{pid}").exists()]
    assert sorted(p.name for p in out.iterdir()) == []  # no staging, no lock, no report


def test_a_figure_that_is_not_ours_is_refused_before_any_work(package, tmp_path):
    out = tmp_path / "rp"
    out.mkdir()
    (out / "figB.png").write_text("not ours")
    with pytest.raises(InputError, match=r"figB.png exists and was not written by trainss"):
        reproduce(out, only="figA,figB", progress=False, package=package)
    assert sorted(p.name for p in out.iterdir()) == ["figB.png"]
