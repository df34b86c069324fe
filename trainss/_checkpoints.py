"""What a long computation keeps on disk: a lock on its output, checkpoints, atomic files.

A computation that writes ``out`` (a file) owns, beside it:

- ``out.lock``: a small JSON record (program, pid, host, start time, a random token)
  created atomically (``O_EXCL``), so two runs never write the same output at once.
  A lock whose process is no longer running on this host is stale: the next run
  takes it over and says so. A lock held by a live process, or by another host, is
  never broken; the message says whose it is.
- ``out.parts/``: the checkpoints, marked as ours by ``manifest.json`` (the problem's
  description and fingerprint). Every chunk file carries the fingerprint too, so a
  chunk of another problem is refused, never mixed in. A directory of that name
  without our manifest is not ours and is never touched.
- temporaries ``.NAME.PID.tmp``, written and then renamed into place, so a crash
  leaves either the old file or the new one. A run holding the lock removes the
  temporaries that dead runs left behind.

Only files we created (by name pattern, inside a directory we marked) are ever removed.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import io
import json
import os
import re
import secrets
import socket
import warnings
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError, RunError

__all__ = ["OutputLock", "Checkpoints", "atomic_write", "temporary_path", "remove_stale_temporaries",
           "pid_alive", "fingerprint_of", "describe_differences"]

MANIFEST = "manifest.json"
_NO_FOLLOW = getattr(os, "O_NOFOLLOW", 0)
_LARGEST_PID = 2**22  # Linux's pid_max limit (PID_MAX_LIMIT); a larger pid is no process's
_CHUNK = re.compile(r"chunk-(\d{6})\.npz")
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.(?P<pid>\d+)\.tmp")


def pid_alive(pid: int) -> bool:
    """True when process ``pid`` exists on this host and is not a zombie.

    Examples
    --------
    >>> import os
    >>> from trainss._checkpoints import pid_alive
    >>> pid_alive(os.getpid())
    True
    """
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    try:  # a killed process that its parent has not reaped yet is dead
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat[stat.rindex(")") + 2] != "Z"
    except (OSError, ValueError, IndexError):
        return True


def temporary_path(path: Path) -> Path:
    """The temporary beside ``path`` that this process writes before renaming it into place."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary and a rename (never half a file)."""
    tmp = temporary_path(path)
    try:
        tmp.unlink(missing_ok=True)  # never write through a link planted at the temporary's name
        with open(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY | _NO_FOLLOW, 0o644), "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def remove_stale_temporaries(directory: Path, name: str | None = None) -> list[Path]:
    """Remove our temporaries (``.NAME.PID.tmp``, of ``name`` only if given) whose process is dead.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from trainss._checkpoints import remove_stale_temporaries
    >>> folder = Path(tempfile.mkdtemp())
    >>> _ = (folder / ".map.nc.999999999.tmp").write_bytes(b"half")
    >>> _ = (folder / "notes.tmp").write_bytes(b"the user's")
    >>> [p.name for p in remove_stale_temporaries(folder, "map.nc")], sorted(p.name for p in folder.iterdir())
    (['.map.nc.999999999.tmp'], ['notes.tmp'])
    """
    removed: list[Path] = []
    if not directory.is_dir():
        return removed
    for path in directory.iterdir():
        match = _TEMPORARY.fullmatch(path.name)
        if not match or (name is not None and match["name"] != name):
            continue
        pid = int(match["pid"])
        if pid == os.getpid() or pid_alive(pid):
            continue
        if path.is_file():
            path.unlink(missing_ok=True)
            removed.append(path)
        elif path.is_dir() and _remove_staging_directory(path):
            removed.append(path)
    return removed


def _remove_staging_directory(path: Path) -> bool:
    """Remove a dead run's staging directory if it holds nothing but our manifest."""
    if {p.name for p in path.iterdir()} <= {MANIFEST}:
        (path / MANIFEST).unlink(missing_ok=True)
        path.rmdir()
        return True
    return False


def fingerprint_of(description: dict[str, Any]) -> str:
    """SHA-256 of a problem's JSON description (keys sorted)."""
    return hashlib.sha256(json.dumps(description, sort_keys=True).encode()).hexdigest()


def describe_differences(stored: dict[str, Any], current: dict[str, Any]) -> str:
    """The keys of two problem descriptions that differ, for a message.

    Examples
    --------
    >>> from trainss._checkpoints import describe_differences
    >>> describe_differences({"k_eta": 9800.0, "U": 1.0}, {"k_eta": 20000.0, "U": 1.0})
    'k_eta (9800.0 in the checkpoints, 20000.0 now)'
    """
    keys = sorted(set(stored) | set(current))
    differ = [key for key in keys if stored.get(key) != current.get(key)]

    def short(value: Any) -> str:
        text = json.dumps(value) if not isinstance(value, str) else value
        return text if len(text) <= 40 else text[:37] + "..."

    return ", ".join(f"{key} ({short(stored.get(key))} in the checkpoints, {short(current.get(key))} now)"
                     for key in differ[:4]) + (", ..." if len(differ) > 4 else "")


class OutputLock:
    """An exclusive lock on an output file, as the file ``<out>.lock``.

    Use as a context manager; ``path`` is the lock file (default ``<out>.lock``;
    an output directory names one inside itself). `acquire` raises
    `trainss.RunError` when a live process holds the lock, and takes over (with a `RuntimeWarning`) a lock
    whose process has died on this host.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from trainss._checkpoints import OutputLock
    >>> out = Path(tempfile.mkdtemp()) / "map.nc"
    >>> with OutputLock(out, "example"):
    ...     OutputLock(out, "example").acquire()
    Traceback (most recent call last):
    ...
    trainss.errors.RunError: ...map.nc is being written by another run (example, pid ... on ..., started ...); wait for it to finish, or choose another output
    >>> out.with_name("map.nc.lock").exists()
    False
    """  # noqa: E501 - a doctest's output: the message is one line

    def __init__(self, out: Path, program: str, path: Path | None = None):
        self.out = out
        self.path = out.with_name(out.name + ".lock") if path is None else path
        self.record = {"program": program, "pid": os.getpid(), "host": socket.gethostname(),
                       "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                       "token": secrets.token_hex(8)}
        self.held = False

    def _read(self, path: Path) -> dict[str, Any] | None:
        try:
            record = json.loads(path.read_text())
        except FileNotFoundError:
            raise
        except (OSError, ValueError):
            return None
        if not isinstance(record, dict) or not {"pid", "host", "token"} <= set(record):
            return None
        pid = record["pid"]
        if (isinstance(pid, bool) or not isinstance(pid, int) or not 0 < pid <= _LARGEST_PID
                or not isinstance(record["host"], str) or not isinstance(record["token"], str)):
            return None  # a record we never write (pid "abc", 1e30): not a lock of ours
        return record

    def _owner(self, record: dict[str, Any]) -> str:
        return (f"{record.get('program', 'trainss')}, pid {record['pid']} on {record['host']}, "
                f"started {record.get('started', '?')}")

    def acquire(self) -> OutputLock:
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY | _NO_FOLLOW, 0o644)
            except FileExistsError:
                pass
            except OSError as exc:  # /proc, /sys, a read-only or full file system: before any work
                raise InputError(f"{self.out} cannot be written: its lock {self.path} cannot be created "
                                 f"({exc.strerror or type(exc).__name__}); choose another output") from None
            else:
                with os.fdopen(fd, "w") as handle:
                    json.dump(self.record, handle)
                self.held = True
                return self
            try:
                owner = self._read(self.path)
            except FileNotFoundError:  # released meanwhile: try again
                continue
            if owner is None:
                raise InputError(f"{self.path} exists and is not a trainss lock (a JSON record with an integer "
                                 "pid, a host and a token); if no run is writing "
                                 f"{self.out}, delete it, or choose another output")
            if owner["host"] != self.record["host"]:
                raise RunError(f"{self.out} is locked by a run on another host ({self._owner(owner)}); "
                               f"if that run is gone, delete {self.path}")
            if pid_alive(int(owner["pid"])):
                raise RunError(f"{self.out} is being written by another run ({self._owner(owner)}); "
                               "wait for it to finish, or choose another output")
            self._take_over(owner)
        raise RunError(f"could not lock {self.out}: other runs keep taking {self.path}; try again")

    def _take_over(self, owner: dict[str, Any]) -> None:
        """Move a dead run's lock aside, unless another run took it over first."""
        aside = self.path.with_name(f".{self.path.name}.{os.getpid()}.stale")
        try:
            os.replace(self.path, aside)
        except FileNotFoundError:
            return
        moved = self._read(aside)
        if moved is not None and moved["token"] != owner["token"]:
            # a live run's fresh lock: put it back (link fails if yet another run holds one)
            with contextlib.suppress(FileExistsError):
                os.link(aside, self.path)
            aside.unlink(missing_ok=True)
            return
        aside.unlink(missing_ok=True)
        warnings.warn(f"took over the lock of {self.out}: the run that held it ({self._owner(owner)}) "
                      "is no longer running", RuntimeWarning, stacklevel=2)

    def release(self) -> None:
        if not self.held:
            return
        self.held = False
        try:
            record = self._read(self.path)
        except FileNotFoundError:
            return
        if record is not None and record["token"] == self.record["token"]:
            self.path.unlink(missing_ok=True)

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def _check_layout(chunk: dict[str, np.ndarray], expected: dict[str, tuple[tuple[int, ...], str]]) -> None:
    """ValueError naming the first array of ``chunk`` whose shape or kind is not the expected one."""
    missing = sorted(set(expected) - set(chunk))
    if missing:
        raise InputError(f"no array {missing[0]!r}")
    for key, (shape, kinds) in expected.items():
        array = chunk[key]
        if array.shape != shape or array.dtype.kind not in kinds:
            raise InputError(f"{key} has shape {array.shape} and dtype {array.dtype}, expected shape {shape} "
                             f"of kind {kinds!r}")


class Checkpoints:
    """The chunk files of one problem in ``<out>.parts/``, marked by our manifest.

    ``description`` is a JSON-ready dict of everything the results depend on
    (its fingerprint is stored in the manifest and in every chunk).

    Examples
    --------
    >>> import tempfile
    >>> import numpy as np
    >>> from pathlib import Path
    >>> from trainss._checkpoints import Checkpoints
    >>> out = Path(tempfile.mkdtemp()) / "map.nc"
    >>> store = Checkpoints(out, {"n_cars": 3})
    >>> store.start(resume=False)
    >>> store.save(0, {"critical_speed": np.array([223.9])})
    >>> Checkpoints(out, {"n_cars": 3}).load(1)[0]["critical_speed"].tolist()
    [223.9]
    >>> Checkpoints(out, {"n_cars": 4}).load(1)
    Traceback (most recent call last):
    ...
    trainss.errors.InputError: resume: the checkpoints in ...map.nc.parts belong to a different map: n_cars (3 in the checkpoints, 4 now); run without resume to start again, or choose another output
    >>> store.remove()
    >>> sorted(p.name for p in out.parent.iterdir())
    []
    """  # noqa: E501 - a doctest's output: the message is one line

    def __init__(self, out: Path, description: dict[str, Any]):
        self.out, self.directory = out, out.with_name(out.name + ".parts")
        self.description, self.fingerprint = description, fingerprint_of(description)

    # ---- ownership ------------------------------------------------------------------------
    def _manifest(self) -> dict[str, Any] | None:
        try:
            manifest = json.loads((self.directory / MANIFEST).read_text())
        except (OSError, ValueError):
            return None
        return manifest if isinstance(manifest, dict) and "fingerprint" in manifest else None

    def check_ownership(self) -> None:
        """Refuse a ``<out>.parts`` that exists but is not a checkpoint directory of ours."""
        if self.directory.exists() and (not self.directory.is_dir() or self._manifest() is None):
            raise InputError(f"{self.directory} exists and is not a trainss checkpoint directory; it is "
                             "left as it is: move it away or choose another output")

    def _check_problem(self, record: dict[str, Any], found: str, where: str) -> None:
        if found != self.fingerprint:
            stored = record.get("problem")
            detail = describe_differences(stored, self.description) if isinstance(stored, dict) else "another map"
            raise InputError(f"resume: the checkpoints in {where} belong to a different map: {detail}; "
                             "run without resume to start again, or choose another output")

    # ---- life cycle -----------------------------------------------------------------------
    def start(self, resume: bool) -> None:
        """Create (or, without ``resume``, empty) the directory and write the manifest."""
        self.check_ownership()
        if self.directory.exists():
            if resume:
                # check_ownership has just read this manifest: a directory without one is refused there
                found = self._manifest()
                assert found is not None
                self._check_problem(found, found["fingerprint"], str(self.directory))
            else:
                self._remove_ours()
        remove_stale_temporaries(self.out.parent, self.directory.name)
        manifest = json.dumps({"fingerprint": self.fingerprint, "problem": self.description,
                               "program": "trainss"}, sort_keys=True).encode()
        if self.directory.exists():
            remove_stale_temporaries(self.directory)
            atomic_write(self.directory / MANIFEST, manifest)
            return
        # a new directory appears with its manifest in it, so one without a manifest is never ours
        staging = temporary_path(self.directory)
        staging.mkdir()
        atomic_write(staging / MANIFEST, manifest)
        os.rename(staging, self.directory)

    def path(self, index: int) -> Path:
        return self.directory / f"chunk-{index:06d}.npz"

    def save(self, index: int, result: dict[str, np.ndarray]) -> None:
        buffer = io.BytesIO()
        # the stub's savez has NumPy 2's allow_pickle: bool, which mypy matches **result against too;
        # the keys are array names, and passing allow_pickle would store one more array on NumPy 1.x
        np.savez(buffer, **result, fingerprint=np.array(self.fingerprint),  # type: ignore[arg-type]
                 problem=np.array(json.dumps(self.description, sort_keys=True)))
        atomic_write(self.path(index), buffer.getvalue())

    def load(self, n_chunks: int,
             layout: Callable[[int], dict[str, tuple[tuple[int, ...], str]]] | None = None
             ) -> dict[int, dict[str, np.ndarray]]:
        """The finished chunks; a damaged one is recomputed (with a warning), a foreign one refused.

        ``layout(index)`` gives each array's expected (shape, dtype kind) in chunk ``index``;
        a chunk whose arrays differ (its fingerprint right, its content not) is damaged too,
        found here, before any chunk is computed.
        """
        manifest = self._manifest()
        if manifest is None:
            return {}
        self._check_problem(manifest, manifest["fingerprint"], str(self.directory))
        done = {}
        for index in range(n_chunks):
            path = self.path(index)
            if not path.exists():
                continue
            try:
                with np.load(path, allow_pickle=False) as data:
                    chunk = {key: data[key] for key in data.files}
                found = str(chunk.pop("fingerprint"))
                problem = json.loads(str(chunk.pop("problem")))
                if layout is not None and found == self.fingerprint:
                    _check_layout(chunk, layout(index))
            except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
                warnings.warn(f"checkpoint {path} is damaged ({type(exc).__name__}: {exc}); it is computed "
                              "again", RuntimeWarning, stacklevel=3)
                path.unlink()
                continue
            self._check_problem({"problem": problem}, found, str(path))
            done[index] = chunk
        return done

    def _remove_ours(self) -> None:
        for path in self.directory.iterdir():
            if _CHUNK.fullmatch(path.name) or path.name == MANIFEST or _TEMPORARY.fullmatch(path.name):
                path.unlink(missing_ok=True)

    def remove(self) -> None:
        """Remove our files, and the directory if nothing else is left in it."""
        if not self.directory.is_dir() or self._manifest() is None:
            return
        self._remove_ours()
        with contextlib.suppress(OSError):  # a file of someone else's: leave it and the directory
            self.directory.rmdir()
