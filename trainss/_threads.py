"""BLAS threads where the toolbox runs many small dense solves.

OpenBLAS starts one thread per core and wakes all of them for every call above
a tiny size, also for the 400 x 400 eigenproblem of a 100-car train or a
200-vector product; there the threads cost more than they bring, and on a
machine whose cores are busy they spin for cores that other work needs.
Measured on a shared 2-core machine: `trainss.onsets` of the 100-car Table 1
train over 0:400:10 took 59 s with the default threads and 4.7 s with one.
Setting ``OPENBLAS_NUM_THREADS`` is the user's business; the toolbox instead
limits its own loops, so the default environment is as fast as a single
thread. Only a dense solve of at least `LARGE_DENSE_STATES` rows gets the
threads back (there they can pay: a 1200 x 1200 eigenproblem, 2 threads on an
idle machine).

`one_blas_thread` (a context manager and a decorator) wraps a loop of small
solves; `blas_threads_for` wraps one dense solve and decides by its size, also
inside `one_blas_thread`. `thread_map` runs such a loop's independent items
(the speeds of `trainss.ride_response`) on a few Python threads instead, each
with one BLAS thread: LAPACK, BLAS and numpy's loops release the GIL, so two
threads use two cores where the per-item solves are too small for BLAS's own.
`one_blas_thread` and `blas_threads_for` never raise the thread count above the
one in force when the outermost of them was entered (the user's own limit, e.g.
from ``threadpoolctl`` or the variable, stays in force). Worker processes
already start with one thread (`trainss._processes`); there both are no-ops.
"""

from __future__ import annotations

import concurrent.futures
import functools
import os
import threading
from collections.abc import Callable, Iterable
from typing import Any, TypedDict, TypeVar

from threadpoolctl import ThreadpoolController

__all__ = ["LARGE_DENSE_STATES", "MAX_WORKER_THREADS", "blas_threads_for", "one_blas_thread", "thread_map"]

#: A dense solve with at least this many rows (states) keeps the threads in force: below it a
#: second thread was never faster on this kind of machine (eigvals, LU; 40 to 800 rows timed).
LARGE_DENSE_STATES = 1000

#: At most this many Python threads in `thread_map`: about a third of a ride speed's time holds the GIL
#: (py-spy --gil, 16-car train), so more threads than this bring little.
MAX_WORKER_THREADS = 4

_F = TypeVar("_F", bound=Callable)
_lock = threading.RLock()


class _State(TypedDict):
    controller: ThreadpoolController | None
    depth: int  # of nesting
    outer: int | None  # the count in force at the outermost entry (the cap); None before the first
    now: int | None  # the count set now; None before the first entry


_state: _State = {"controller": None, "depth": 0, "outer": None, "now": None}


def _controller() -> ThreadpoolController:
    """The BLAS libraries loaded (found once, on first use: numpy's and scipy's are loaded by then)."""
    if _state["controller"] is None:
        _state["controller"] = ThreadpoolController().select(user_api="blas")
    return _state["controller"]


def _threads_now() -> int:
    counts = [entry["num_threads"] for entry in _controller().info()]
    return max(counts, default=1)


class _Limited:
    """BLAS limited to ``threads`` inside (nested: the count in force at the outermost entry is the cap).

    A class, not a generator: nested entries at the count already set cost about a microsecond,
    which matters around the eigen-solve of a small train (tens of microseconds).
    """

    __slots__ = ("before", "limiter", "threads")

    def __init__(self, threads: int):
        self.threads = threads

    def __enter__(self) -> None:
        with _lock:
            if _state["depth"] == 0:
                _state["outer"] = _state["now"] = _threads_now()
            outer, now = _state["outer"], _state["now"]
            assert outer is not None and now is not None  # both set at the outermost entry
            wanted, self.before = min(self.threads, outer), now
            _state["depth"] += 1
        self.limiter = None
        if wanted != self.before:
            self.limiter = _controller().limit(limits=wanted)
            _state["now"] = wanted

    def __exit__(self, *exc) -> None:
        if self.limiter is not None:
            self.limiter.restore_original_limits()
            _state["now"] = self.before
        with _lock:
            _state["depth"] -= 1


def _limited(threads: int) -> _Limited:
    return _Limited(threads)


def one_blas_thread(function: _F | None = None):
    """One BLAS thread for a loop of small solves: ``with one_blas_thread():`` or ``@one_blas_thread``.

    Parameters
    ----------
    function : callable, optional
        The function to decorate; without it, a context manager.

    Returns
    -------
    context manager or callable
        The context manager, or ``function`` running with one BLAS thread.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._threads import one_blas_thread
    >>> with one_blas_thread():
    ...     s = np.linalg.eigvals(np.diag([1.0, 2.0]))
    >>> sorted(s.tolist())
    [1.0, 2.0]
    """
    if function is None:
        return _limited(1)

    @functools.wraps(function)
    def with_one_thread(*args, **kwargs):
        with _limited(1):
            return function(*args, **kwargs)

    return with_one_thread


def blas_threads_for(states: int) -> _Limited:
    """BLAS threads for one dense solve of ``states`` rows: one below `LARGE_DENSE_STATES`, else all in force.

    Parameters
    ----------
    states : int
        Rows of the matrix about to be solved (or factorised).

    Returns
    -------
    context manager

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._threads import blas_threads_for
    >>> A = np.eye(3)
    >>> with blas_threads_for(A.shape[0]):
    ...     float(np.linalg.det(A))
    1.0
    """
    return _Limited(1 if states < LARGE_DENSE_STATES else 1 << 30)


def _usable_cores() -> int:
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def thread_map(function: Callable[[Any], Any], items: Iterable[Any], threads: int | None = None) -> list:
    """``[function(item) for item in items]`` on up to ``threads`` Python threads, each with one BLAS thread.

    The items must be independent (each result depends on its item alone), so the results are the
    serial loop's, in the items' order; an exception is raised as the serial loop would raise the
    first (in order) that fails. One thread (or one item) runs the loop in the calling thread.

    Parameters
    ----------
    function : callable
        Called once per item.
    items : iterable
        The loop's items.
    threads : int, optional
        Threads (default the usable cores, at most `MAX_WORKER_THREADS` and at most the BLAS
        threads in force when the outermost `one_blas_thread` was entered: one in a worker
        process or under a user's limit of one; never more than one per item).

    Returns
    -------
    list
        ``function(item)`` per item.

    Examples
    --------
    >>> from trainss._threads import thread_map
    >>> thread_map(lambda x: x * x, range(5), threads=2)
    [0, 1, 4, 9, 16]
    """
    items = list(items)
    # BLAS's thread count is the process's: set once here for every worker
    with _limited(1):
        # never more threads than BLAS had when the toolbox was entered: a worker process's one
        # thread, or the user's limit, also keeps this loop on one core
        outer = _state["outer"] or 1
        count = min(_usable_cores(), MAX_WORKER_THREADS, outer) if threads is None else int(threads)
        count = max(1, min(count, len(items)))
        if count == 1:
            return [function(item) for item in items]
        with concurrent.futures.ThreadPoolExecutor(max_workers=count, thread_name_prefix="trainss") as pool:
            futures = [pool.submit(function, item) for item in items]
            try:
                return [future.result() for future in futures]
            finally:
                for future in futures:
                    future.cancel()
