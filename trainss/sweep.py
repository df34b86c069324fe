"""Stability maps over one to three parameters, run locally or on a Dask cluster.

`stability_map` evaluates the finite train on the grid of the swept fields:
the eigenvalues and the largest real part at every point, and the first
critical speed (with its type and frequency) of every combination of the
fields other than ``U``. The result is an `xarray.Dataset` that can be saved
as a netCDF-3 file (``engine="scipy"``, so any netCDF reader opens it).

The work is split into chunks of grid columns (a column is one combination of
the non-speed fields, with all its speeds). Chunks run serially, in local
processes, or on an existing Dask cluster, through the same pure function, so
the three give identical results. Without ``U`` swept, a chunk holds whole
rows of the last field and each column's first onset is continued from its
neighbour's within the chunk (Newton's method on the crossing condition and a
global check; `trainss._critical.first_onsets`). With ``out`` set, every finished chunk is
written atomically into ``<out>.parts/``; ``resume=True`` reuses those parts,
so an interrupted map recomputes nothing that had finished. The final file is
written to a temporary name and moved into place, so a crash never leaves a
half-written map.
"""

from __future__ import annotations

import collections
import concurrent.futures
import contextlib
import functools
import hashlib
import itertools
import json
import logging
import math
import os
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._arguments import check_params
from ._checkpoints import (
    Checkpoints,
    OutputLock,
    describe_differences,
    fingerprint_of,
    remove_stale_temporaries,
    temporary_path,
)
from ._checks import monotonic_grid, parameter_field, positive_int, speed_scan
from ._critical import first_onsets, unstable_count
from ._limits import require_memory, stability_map_bytes
from ._processes import (
    exit_with_parent,
    fresh_context,
    single_threaded_children,
    terminate_as_interrupt,
    terminate_workers,
    worker_deaths,
)
from ._threads import one_blas_thread
from .errors import InputError, InputTypeError, RunError
from .model import coordinate_layout, resolve_terms, speed_model
from .parameters import TrainParameters

__all__ = ["stability_map", "ONSET_CODES", "DEFAULT_SPEEDS"]

#: Codes of the ``onset_type`` variable (also in its ``flag_values``/``flag_meanings`` attrs).
ONSET_CODES = {"none": 0, "flutter": 1, "divergence": 2, "unstable": 3}

#: Speeds scanned for the first onset when ``U`` is not swept: 0 to 600 m/s in 1 m/s steps.
DEFAULT_SPEEDS = np.arange(0.0, 601.0, 1.0)

_FORMAT = "trainss-stability-map-2"  # 2: fingerprinted chunks, a lock
_TARGET_CHUNKS = 64  # chunks per map; fixed by the grid alone so a resumed run splits the same way
# Without U swept, a chunk holds whole rows of the last swept field when a row is at most
# this many times the target chunk: each row is then one continuation line, and each row
# after a chunk's first starts from the row above. A scan costs about ten continued columns,
# hence at least _MIN_CONTINUED_COLUMNS columns per chunk.
_ROW_CHUNK_FACTOR = 4
_MIN_CONTINUED_COLUMNS = 100
_CONNECT_TIMEOUT = "3s"


# ---- validation ---------------------------------------------------------------------------
def _check_sweep(params: TrainParameters, sweep: Mapping[str, Any]) -> dict[str, np.ndarray]:
    if not isinstance(sweep, Mapping) or not 1 <= len(sweep) <= 3:
        raise InputError(f"sweep = {sweep!r} must map one to three TrainParameters fields to values")
    axes: dict[str, np.ndarray] = {}
    for name, values in sweep.items():
        parameter_field("sweep field", name, params.field_names())
        array = monotonic_grid(f"sweep[{name!r}]", values, integer=name == "n_cars")
        for end in (array.min(), array.max()):  # every field's range is an interval: its ends validate it
            params.replace(**{name: int(end) if name == "n_cars" else float(end)})
        axes[name] = array.astype(np.int32) if name == "n_cars" else array
    return axes


def _point_params(params: TrainParameters, axes: dict[str, np.ndarray]) -> list[TrainParameters]:
    """Every column's parameters (U left at the base value), validated before any work."""
    others = [name for name in axes if name != "U"]
    columns = []
    for combo in itertools.product(*(axes[name] for name in others)):
        changes = {name: (int(v) if name == "n_cars" else float(v)) for name, v in zip(others, combo)}
        columns.append(params.replace(**changes) if changes else params)
    if "U" in axes:  # the allowed speeds are an interval: its ends validate every value
        params.replace(U=float(axes["U"].min()))
        params.replace(U=float(axes["U"].max()))
    return columns


def _connect(scheduler: str):
    try:
        import distributed
    except ImportError:  # pragma: no cover - an optional dependency
        raise InputError(f"scheduler = {scheduler!r} needs dask.distributed "
                         "(pip install 'trainss[distributed]')") from None
    try:
        return distributed.Client(scheduler, timeout=_CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"scheduler = {scheduler!r} is unreachable ({exc}); start a Dask scheduler "
                         "there or use scheduler='processes' or 'serial'") from None


def _close(client) -> None:
    """Close a Dask client; after a lost scheduler, without its logged reconnection tracebacks."""
    loggers = [logging.getLogger(name) for name in ("distributed", "distributed.client")]
    levels = [logger.level for logger in loggers]
    if client.status != "running":
        for logger in loggers:
            logger.setLevel(logging.CRITICAL)
    try:
        client.close()
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def _check_scheduler(scheduler: str | None) -> str:
    if scheduler is None:
        return "processes"
    if scheduler in ("processes", "serial"):
        return scheduler
    if isinstance(scheduler, str) and scheduler.startswith("tcp://") and scheduler.count(":") == 2:
        return scheduler
    raise InputError(f"scheduler = {scheduler!r} is not valid; use None, 'processes', 'serial' or "
                     "a Dask scheduler address 'tcp://host:port'")


# ---- the work of one chunk (a pure function, the same on every scheduler) -----------------
def _chunk_columns(n_columns: int, row_length: int, u_swept: bool) -> int:
    """Columns per chunk (fixed by the grid alone, so a resumed run splits the same way).

    With U swept every column's spectra are solved at every speed anyway:
    about n_columns / _TARGET_CHUNKS columns. Otherwise each column's onset is
    continued from its neighbour's and each chunk's first column is scanned,
    so chunks hold whole rows of the last swept field (at least
    _MIN_CONTINUED_COLUMNS columns), or even pieces of a longer row.
    """
    target = max(1, math.ceil(n_columns / _TARGET_CHUNKS))
    if u_swept:
        return target
    target = max(target, _MIN_CONTINUED_COLUMNS)
    if row_length <= _ROW_CHUNK_FACTOR * target:
        return row_length * max(1, round(target / row_length))
    return math.ceil(row_length / math.ceil(row_length / (_ROW_CHUNK_FACTOR * target)))


def _parents(first_column: int, count: int, row_length: int) -> list[int | None]:
    """The continuation neighbour of each column of a chunk: the one before it in its row, or
    for a row's first column the first column of the row above, when in the chunk."""
    parents: list[int | None] = []
    for i in range(count):
        if (first_column + i) % row_length:
            parents.append(i - 1 if i > 0 else None)
        else:
            parents.append(i - row_length if i >= row_length else None)
    return parents


@one_blas_thread
def _compute_chunk(task: dict) -> dict[str, np.ndarray]:
    """Results of a run of columns; the unit of work of every scheduler.

    Every column's eigenvalues at its U values (``U_values``, or its own U)
    and its first onset on ``speeds``: continued from its neighbour's within
    the chunk (`trainss._critical.first_onsets`), which depends only on the
    chunk's columns, so every scheduler gives the same numbers.
    """
    speeds, U_values, n_modes = task["speeds"], task["U_values"], task["n_modes"]
    models = [speed_model(p, without=task["without"]) for p in task["columns"]]
    eigs = np.full((len(models), 1 if U_values is None else U_values.size, n_modes), np.nan + 1j * np.nan)
    growing = np.zeros(eigs.shape[:2], dtype=np.int32)
    grid_index = {float(U): i for i, U in enumerate(speeds)}
    known = []  # the map's own spectra at grid speeds, reused by the onset search
    for c, (model, params) in enumerate(zip(models, task["columns"])):
        at = U_values if U_values is not None else np.array([params.U])
        values = model.eigenvalues(at)
        order = np.lexsort((values.real, values.imag), axis=-1)
        eigs[c, :, :values.shape[1]] = np.take_along_axis(values, order, axis=-1)
        growing[c] = unstable_count(values)
        known.append({grid_index[float(U)]: v for U, v in zip(at, values) if float(U) in grid_index})
    row = task["row_length"]
    above = [[i - row] if i >= row else [] for i in range(len(models))]
    found = first_onsets(models, speeds, _parents(task["first_column"], len(models), row), known=known,
                         neighbours=above)
    return {"eigenvalues": eigs,
            "critical_speed": np.array([r.U for r in found], dtype=np.float64),
            "onset_type": np.array([ONSET_CODES[r.kind] for r in found], dtype=np.int8),
            "critical_f_hz": np.array([r.f_hz for r in found], dtype=np.float64),
            "unstable_count": growing, "index": task["index"]}


# ---- checkpoints --------------------------------------------------------------------------
def _chunk_layout(n_columns: int, chunk_columns: int, points_per_column: int, n_modes: int,
                  index: int) -> dict[str, tuple[tuple[int, ...], str]]:
    """(shape, dtype kinds) of every array of chunk ``index`` (as `_compute_chunk` returns them)."""
    count = min(chunk_columns, n_columns - index * chunk_columns)
    return {"eigenvalues": ((count, points_per_column, n_modes), "c"), "critical_speed": ((count,), "f"),
            "onset_type": ((count,), "i"), "critical_f_hz": ((count,), "f"),
            "unstable_count": ((count, points_per_column), "i"), "index": ((), "iu")}


def source_digest(package: Path) -> str:
    """Digest of every Python source file of ``package`` (path and content).

    A map depends on modules that a list would miss when they change (the
    onset engine `_critical`, `solvers`, `_branches`, `waves`, whatever a
    future module moves where): the whole package is hashed, so checkpoints
    of any other code are never reused.
    """
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def _code_digest() -> str:
    """Digest of the source that computes a map (this trainss package)."""
    return source_digest(Path(__file__).resolve().parent)


def _grid_summary(values: np.ndarray) -> str:
    array = np.ascontiguousarray(values, dtype=float)
    digest = hashlib.sha256(array.tobytes()).hexdigest()[:12]
    return f"{array.size} values {array[0]:g}..{array[-1]:g} #{digest}"


def _json_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_json_value(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


def _problem(params: TrainParameters, axes: dict[str, np.ndarray], speeds: np.ndarray,
             without: tuple[str, ...], chunk_columns: int, n_modes: int) -> dict[str, Any]:
    """Everything a map's values depend on, as JSON: the fields not swept, the grids, the code."""
    fixed = {name: _json_value(value) for name, value in params.to_dict().items() if name not in axes}
    grids = {f"sweep {name}": _grid_summary(values) for name, values in axes.items()}
    return {"format": _FORMAT, "code": _code_digest(), **fixed, "swept": list(axes), **grids,
            "speeds": _grid_summary(speeds), "without": list(without), "chunk_columns": chunk_columns,
            "n_modes": n_modes}


# ---- execution ----------------------------------------------------------------------------
def _run_chunks(tasks: list[dict], scheduler: str, workers: int | None, client, on_done,
                hint: str) -> None:
    if not tasks:
        return
    if scheduler == "serial":
        for task in tasks:
            on_done(_compute_chunk(task))
    elif scheduler == "processes":
        _run_local(tasks, workers, on_done, hint)
    else:
        _run_dask(tasks, scheduler, client, on_done, hint)


def _run_local(tasks: list[dict], workers: int | None, on_done, hint: str) -> None:
    count = min(workers or os.cpu_count() or 1, len(tasks))
    with single_threaded_children():
        pool = concurrent.futures.ProcessPoolExecutor(max_workers=count, mp_context=fresh_context(),
                                                      initializer=exit_with_parent, initargs=(os.getpid(),))
        try:
            # two chunks in flight per worker, the rest queued here (a cancelled future in the
            # pool's queue breaks its error handling when a worker dies: CPython 3.11); at first
            # at least one is kept for this process
            queued = collections.deque(tasks)
            running: set = set()

            def top_up(limit: int) -> None:
                while queued and len(running) < limit:
                    running.add(pool.submit(_compute_chunk, queued.popleft()))

            top_up(min(2 * count, len(tasks) - 1))
            # the workers' fresh interpreters take 1-2 s to import trainss: until one of them has
            # finished a chunk, this process computes chunks from the end of the queue (the same
            # pure function, so the map is the same)
            while queued and not any(future.done() for future in running):
                on_done(_compute_chunk(queued.pop()))
            while running:
                done, running = concurrent.futures.wait(running, return_when=concurrent.futures.FIRST_COMPLETED)
                for future in done:
                    on_done(future.result())
                top_up(2 * count)
        except concurrent.futures.process.BrokenProcessPool:
            cause = worker_deaths(pool)
            raise RunError(f"a worker process of scheduler='processes' died ({cause}); {hint}") from None
        except BaseException:  # an interrupt, or an error in this process: stop the workers now
            terminate_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(tasks: list[dict], scheduler: str, client, on_done, hint: str) -> None:
    import distributed

    lost = (OSError, TimeoutError, concurrent.futures.CancelledError, distributed.comm.CommClosedError,
            distributed.scheduler.KilledWorker)
    try:
        futures = [client.submit(_compute_chunk, task, pure=False) for task in tasks]
        for future in distributed.as_completed(futures, loop=client.loop):  # client is not the default
            on_done(future.result())
    except lost as exc:
        what = ("a chunk killed every worker that ran it" if isinstance(exc, distributed.scheduler.KilledWorker)
                else f"lost the connection to the Dask scheduler {scheduler}")
        raise RunError(f"{what} ({type(exc).__name__}); {hint}") from None
    finally:
        with contextlib.suppress(Exception):  # the scheduler may be gone
            client.cancel(futures)


class MapTerminated(KeyboardInterrupt):
    """SIGTERM during a map: raised like Ctrl-C, so that the workers, lock and temporaries are cleaned up."""


def _netcdf_attrs(params: TrainParameters, axes: dict[str, np.ndarray], speeds: np.ndarray,
                  without: tuple[str, ...], fingerprint: str, description: dict[str, Any]) -> dict[str, Any]:
    attrs: dict[str, Any] = {"title": "trainss stability map", "source": "trainss.stability_map",
                             "format": _FORMAT, "fingerprint": fingerprint,
                             "problem": json.dumps(description, sort_keys=True),
                             "without": ",".join(without), "swept": ",".join(axes),
                             "onset_speeds": np.asarray(speeds, dtype=float)}
    for name, value in params.to_dict().items():
        if name in axes:
            continue
        attrs[name] = value if isinstance(value, str) else np.asarray(value, dtype=np.int32 if name == "n_cars"
                                                                      else float)
        attrs[f"{name}_units"] = params.unit(name)
    return attrs


def _dataset(params: TrainParameters, axes: dict[str, np.ndarray], results: dict[int, dict],
             speeds: np.ndarray, without: tuple[str, ...], description: dict[str, Any],
             n_modes: int):
    import xarray as xr

    others = [name for name in axes if name != "U"]
    column_shape = tuple(axes[name].size for name in others)
    merged = {key: np.concatenate([results[i][key] for i in sorted(results)])
              for key in ("eigenvalues", "critical_speed", "onset_type", "critical_f_hz", "unstable_count")}
    n_u = axes["U"].size if "U" in axes else 1
    eigs = merged["eigenvalues"].reshape(column_shape + (n_u, n_modes))
    order = list(axes)  # the Dataset's dimension order is the sweep's
    position = others + (["U"] if "U" in axes else [])
    growing = merged["unstable_count"].reshape(column_shape + (n_u,))
    if "U" in axes:
        eigs = np.moveaxis(eigs, list(range(len(position))), [order.index(n) for n in position])
        growing = np.moveaxis(growing, list(range(len(position))), [order.index(n) for n in position])
    else:
        eigs, growing = eigs[..., 0, :], growing[..., 0]
    dims = tuple(order)
    onset_dims = tuple(others)
    coords = {name: (name, axes[name], {"units": params.unit(name)}) for name in axes}
    coords["mode"] = ("mode", np.arange(n_modes, dtype=np.int32), {"long_name": "eigenvalue index"})
    codes = sorted(ONSET_CODES.items(), key=lambda item: item[1])
    data = {
        "critical_speed": (onset_dims, merged["critical_speed"].reshape(column_shape),
                           {"units": "m/s", "long_name": "first critical speed in onset_speeds"}),
        "onset_type": (onset_dims, merged["onset_type"].reshape(column_shape).astype(np.int8),
                       {"long_name": "type of the first onset",
                        "flag_values": np.array([c for _, c in codes], dtype=np.int8),
                        "flag_meanings": " ".join(name for name, _ in codes)}),
        "critical_f_hz": (onset_dims, merged["critical_f_hz"].reshape(column_shape),
                          {"units": "Hz", "long_name": "frequency of the critical mode"}),
        "max_real_part": (dims, np.nanmax(eigs.real, axis=-1),
                          {"units": "1/s", "long_name": "largest real part of the eigenvalues",
                           "comment": "a positive value at rounding level is an undamped (marginal) mode, not "
                                      "an instability: unstable_count applies the instability tolerance"}),
        "unstable_count": (dims, growing.astype(np.int32),
                           {"units": "1", "long_name": "number of growing eigenvalues (the tolerance of "
                                                       "critical_speed: Re s > 1e-11 max(1, max|s|))"}),
        "eigenvalue_real": (dims + ("mode",), eigs.real,
                            {"units": "1/s", "long_name": "real part of the eigenvalues"}),
        "eigenvalue_imag": (dims + ("mode",), eigs.imag,
                            {"units": "rad/s", "long_name": "imaginary part of the eigenvalues"}),
    }
    return xr.Dataset(data, coords=coords,
                      attrs=_netcdf_attrs(params, axes, speeds, without, fingerprint_of(description), description))


def _write_netcdf(ds, out: Path) -> None:
    tmp = temporary_path(out)
    try:
        ds.to_netcdf(tmp, engine="scipy", format="NETCDF3_64BIT")
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()


def _check_out(out: Any, resume: bool) -> Path | None:
    if out is None:
        if resume:
            raise InputError("resume=True needs out (the file whose checkpoints are resumed)")
        return None
    if not isinstance(out, (str, os.PathLike)):
        raise InputTypeError(f"out = {out!r} is not a file name (str or pathlib.Path)")
    out = Path(out)
    if out.is_dir():
        raise InputError(f"out = {str(out)!r} is a directory; give a file name, e.g. {str(out / 'map.nc')!r}")
    if not out.parent.is_dir():
        raise InputError(f"out = {str(out)!r}: directory {str(out.parent)!r} does not exist")
    if not os.access(out.parent, os.W_OK | os.X_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise InputError(f"out = {str(out)!r} cannot be written (permission denied)")
    return out


def _finished_map(out: Path, description: dict[str, Any]):
    """The map already in ``out`` if it is this problem's; None for a damaged file (noted).

    A finished map of another problem is never replaced by a resume: refused, naming what
    differs.
    """
    import xarray as xr

    try:
        finished = xr.load_dataset(out, engine="scipy")
    except Exception as exc:
        warnings.warn(f"{out} is damaged or not a netCDF-3 map ({type(exc).__name__}); it is computed "
                      "again from the checkpoints and replaced", RuntimeWarning, stacklevel=3)
        return None
    if finished.attrs.get("fingerprint") == fingerprint_of(description):
        return finished
    try:
        stored = json.loads(str(finished.attrs.get("problem", "")))
    except ValueError:
        stored = None
    detail = (describe_differences(stored, description).replace("in the checkpoints", "in the file")
              if isinstance(stored, dict) else "a map of another problem or of another trainss version")
    raise InputError(f"resume: {out} is a finished map of a different problem: {detail}; it is left as it is: "
                     "run without resume to replace it, or choose another output")


def stability_map(params: TrainParameters, sweep: Mapping[str, Iterable[float]], *,
                  speeds: Any = None, without: Iterable[str] | str = (),
                  scheduler: str | None = None, workers: int | None = None,
                  out: str | os.PathLike | None = None, resume: bool = False,
                  progress: bool = True):
    """Stability of the train over a grid of one to three parameters.

    Parameters
    ----------
    params : TrainParameters
        The train; the swept fields are replaced at every grid point.
    sweep : mapping of str to array_like
        One to three `TrainParameters` fields (``U`` included) and their
        values in SI units, each strictly monotonic.
    speeds : array_like, optional
        Speeds (m/s) scanned for the first onset of every combination of the
        other fields; with ``U`` swept they are the ``U`` values (other speeds
        are refused: the onsets and ``max_real_part`` describe one grid),
        otherwise default `DEFAULT_SPEEDS` (0 to 600 m/s, 1 m/s steps). The onset is located
        to 1e-6 relative in the first grid interval where the train is
        unstable; without ``U`` swept each column's onset is continued from
        its neighbour's, with a global check (`trainss._critical.first_onsets`;
        docs/performance.md).
    without : iterable of str
        Term groups to switch off (see `trainss.model`).
    scheduler : None, "processes", "serial" or "tcp://host:port"
        Local processes (default, all cores), this process only, or an
        existing Dask cluster; all give identical results.
    workers : int, optional
        Number of local worker processes (``"processes"`` only; default all
        cores). While they start (a fresh interpreter each, 1-2 s), this
        process computes chunks too.
    out : path, optional
        netCDF file to write (atomically). While the map runs, ``<out>.lock``
        holds it (a second run on the same file is refused), and finished
        chunks are checkpointed in ``<out>.parts/``, each with the
        fingerprint of the problem (parameters, grids, terms, code).
    resume : bool
        Reuse the checkpoints of an interrupted run of the same problem (or
        return the finished file) instead of starting again; checkpoints of
        another problem are refused, never mixed in.
    progress : bool
        Show a progress bar (tqdm, on stderr).

    Returns
    -------
    xarray.Dataset
        Coordinates named after the swept fields (units in attrs) and
        ``mode``; variables ``max_real_part`` (1/s; a positive value at
        rounding level is an undamped, marginal mode), ``unstable_count``
        (growing eigenvalues by the instability tolerance of the onsets) and
        ``eigenvalue_real``/``eigenvalue_imag`` (1/s, rad/s; all 4 N
        eigenvalues per point sorted by imaginary part, NaN-padded when
        ``n_cars`` is swept) at every point, and ``critical_speed`` (m/s, NaN
        if stable on all ``speeds``), ``onset_type`` (codes `ONSET_CODES`:
        ``unstable`` means unstable at the first speed) and ``critical_f_hz``
        over the fields other than ``U``. The fixed parameters are attrs.

    Raises
    ------
    trainss.InputError
        Bad input, a map too large for this machine's memory, checkpoints (or,
        with ``resume``, a finished map) of another problem, or an output that
        is a directory, cannot be written or is not ours to use.
    trainss.RunError
        The output is locked by a live run, or a worker or the Dask
        scheduler died (the finished chunks are kept for ``resume=True``).

    Examples
    --------
    >>> from trainss import preset, stability_map
    >>> ds = stability_map(preset("sakuma2008-table1-air", n_cars=2),
    ...                    {"U": [0, 150, 300], "C_N": [0.0, 0.01288]},
    ...                    scheduler="serial", progress=False)
    >>> ds["max_real_part"].dims
    ('U', 'C_N')
    >>> ds["onset_type"].values.tolist(), ds["critical_speed"].attrs["units"]
    ([1, 1], 'm/s')
    """
    check_params(params)
    axes = _check_sweep(params, sweep)
    without = tuple(sorted(resolve_terms(without)))
    if speeds is None:
        speeds = axes.get("U", DEFAULT_SPEEDS)
    speeds = speed_scan("speeds", speeds)
    if "U" in axes and not (speeds.shape == axes["U"].shape and np.array_equal(speeds, axes["U"])):
        # the onsets must be those of the grid whose max_real_part the map holds, or the file
        # contradicts itself (no critical speed where max_real_part grows)
        raise InputError(f"speeds = {_grid_summary(speeds)} m/s differ from the swept U ({_grid_summary(axes['U'])} "
                         "m/s); with U swept the first onsets are found on the U values: omit speeds (--speeds)")
    scheduler = _check_scheduler(scheduler)
    if workers is not None:
        workers = positive_int("workers", workers)
    out = _check_out(out, resume)
    longest = int(max(axes["n_cars"].max(), 1) if "n_cars" in axes else params.n_cars)
    n_modes = 2 * coordinate_layout(params.replace(n_cars=longest)).ndof
    U_values = axes.get("U")
    points_per_column = 1 if U_values is None else U_values.size
    n_points = math.prod(values.size for values in axes.values())
    local = (workers or os.cpu_count() or 1) if scheduler == "processes" else 1
    require_memory(f"a stability map of {n_points} points with {n_modes} eigenvalues each",
                   stability_map_bytes(n_points, n_modes, local))
    columns = _point_params(params, axes)
    others = [name for name in axes if name != "U"]
    row_length = int(axes[others[-1]].size) if others else 1
    chunk_columns = _chunk_columns(len(columns), row_length, "U" in axes)
    n_chunks = math.ceil(len(columns) / chunk_columns)
    description = _problem(params, axes, speeds, without, chunk_columns, n_modes)

    with contextlib.ExitStack() as stack:
        client = _connect(scheduler) if scheduler.startswith("tcp://") else None
        if client is not None:
            stack.callback(_close, client)
        results: dict[int, dict] = {}
        store = None
        if out is not None:
            store = Checkpoints(out, description)
            stack.enter_context(OutputLock(out, "trainss.stability_map"))
            store.check_ownership()
            remove_stale_temporaries(out.parent, out.name)
            if resume and out.exists():
                finished = _finished_map(out, description)
                if finished is not None:
                    store.remove()
                    return finished
            store.start(resume)
            if resume:
                results = store.load(n_chunks, functools.partial(_chunk_layout, len(columns), chunk_columns,
                                                                 points_per_column, n_modes))
            hint = (f"the finished chunks are checkpointed in {store.directory}: run again with "
                    "resume=True (--resume) to compute only the rest")
        else:
            hint = "run again (with out= the finished chunks are checkpointed and resumed)"
        stack.enter_context(terminate_as_interrupt(MapTerminated))

        tasks = [{"index": i, "columns": columns[i * chunk_columns:(i + 1) * chunk_columns],
                  "first_column": i * chunk_columns, "row_length": row_length,
                  "U_values": U_values, "speeds": speeds, "without": without, "n_modes": n_modes}
                 for i in range(n_chunks) if i not in results]

        from tqdm.auto import tqdm

        with tqdm(total=n_points, unit="point", disable=not progress, desc="stability map") as bar:
            bar.update(sum(len(r["critical_speed"]) for r in results.values()) * points_per_column)

            def on_done(result: dict) -> None:
                if store is not None:
                    store.save(int(result["index"]), result)
                results[int(result["index"])] = result
                bar.update(len(result["critical_speed"]) * points_per_column)

            _run_chunks(tasks, scheduler, workers, client, on_done, hint)

        ds = _dataset(params, axes, results, speeds, without, description, n_modes)
        if out is not None:
            _write_netcdf(ds, out)
            assert store is not None  # made with out
            store.remove()
    return ds
