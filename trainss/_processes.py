"""Worker processes for the toolbox's parallel jobs (stability maps, the reproduction).

`exit_with_parent` is the workers' initializer that ends them with their parent;
`terminate_as_interrupt` turns SIGTERM into an interrupt of the parent, so that it
stops its workers (`terminate_workers`) and cleans up as after Ctrl-C;
`worker_deaths` says how the workers of a broken pool died.

Workers start from a fresh interpreter — a fork server that has imported
trainss once (a fast start), else spawn — with one BLAS thread each. The
matrices here are small (4N x 4N eigenproblems, 2 x 2 blocks), and with as
many processes as cores a threaded BLAS only adds contention: OpenBLAS threads
spin on cores the other workers need (measured: the active-suspension analysis
takes 17 s with one BLAS thread and 119 s with the default threads on a loaded
2-core machine). A plain fork would inherit this process's BLAS thread pool,
hence the fresh interpreter.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import select
import signal
import threading
import time
from collections.abc import Iterator

SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def fresh_context():
    """The multiprocessing context of worker processes (fork server preloading trainss, else spawn)."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["trainss"])
        return context
    return multiprocessing.get_context("spawn")


def exit_with_parent(parent: int) -> None:
    """Initializer of a worker: ignore Ctrl-C and exit as soon as process ``parent`` is gone.

    The parent stops its workers on Ctrl-C or SIGTERM; when it is killed outright (SIGKILL, the
    out-of-memory killer) nothing reaches them, since their parent is the fork server, so each
    watches the parent itself (a pidfd on Linux, else polling) and exits with it, which also
    lets the fork server and the resource tracker end.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with, args=(parent,), daemon=True, name="trainss-parent-watch").start()


def _exit_with(parent: int) -> None:
    try:
        handle = os.pidfd_open(parent)
    except (AttributeError, OSError):  # not Linux >= 5.3: poll
        while _alive(parent):
            time.sleep(0.5)
    else:
        select.select([handle], [], [])  # readable once the parent has exited
    os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def single_threaded_children():
    """Environment in which worker processes (and the fork server) start: one BLAS thread each."""
    saved = {key: os.environ.get(key) for key in SINGLE_THREAD_ENV}
    os.environ.update(SINGLE_THREAD_ENV)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def worker_processes(pool) -> list:
    """The worker processes of a `concurrent.futures.ProcessPoolExecutor`."""
    # the executor keeps its processes in this attribute (CPython 3.8-3.13); Python 3.14 has
    # terminate_workers(), which is what this and `terminate_workers` stand in for
    return list((getattr(pool, "_processes", None) or {}).values())


def worker_deaths(pool) -> str:
    """How the workers of a broken pool died ("killed by SIGKILL (possibly ...)", "exit status 3")."""
    codes = {p.exitcode for p in worker_processes(pool) if p.exitcode not in (None, 0)}
    if len(codes) > 1:  # the executor terminates the others once one has died: that is not the cause
        codes.discard(-signal.SIGTERM)
    if not codes:
        return "cause unknown"
    texts = [f"killed by {signal.Signals(-c).name}" if c < 0 and -c in signal.valid_signals()
             else f"exit status {c}" for c in sorted(codes)]
    oom = " (possibly the system running out of memory)" if -signal.SIGKILL in codes else ""
    return ", ".join(texts) + oom


def terminate_workers(pool) -> None:
    """Stop a pool's workers now (SIGTERM, then wait up to 5 s each)."""
    for process in worker_processes(pool):
        if process.is_alive():
            process.terminate()
    for process in worker_processes(pool):
        process.join(timeout=5)


@contextlib.contextmanager
def terminate_as_interrupt(interrupt: type[KeyboardInterrupt]) -> Iterator[None]:
    """Turn SIGTERM into ``interrupt`` (a `KeyboardInterrupt`) inside the block.

    Only in the main thread and when SIGTERM has its default handler (a caller's own handler
    is left alone); the default comes back on exit.
    """
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def terminated(signum, frame):
        raise interrupt("terminated (SIGTERM)")

    signal.signal(signal.SIGTERM, terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
