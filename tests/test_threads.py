"""BLAS threads: the library's loops of small solves run on one thread whatever the environment says.

The default OpenBLAS threads (one per core) made `onsets` of the 100-car
train 10x slower than one thread on a busy 2-core machine; the
benchmark `benchmarks/bench_long_onsets.py` times that, these tests check the
mechanism: the thread count in force inside the hot solves, not a time.
"""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import trainss
from trainss import _threads
from trainss._threads import LARGE_DENSE_STATES, blas_threads_for, one_blas_thread


def _blas_threads() -> int:
    return max(entry["num_threads"] for entry in threadpool_info() if entry["user_api"] == "blas")


@pytest.fixture
def two_threads():
    """At least two BLAS threads in force outside (as the default is on a multi-core machine)."""
    with threadpool_limits(2, user_api="blas"):
        if _blas_threads() < 2:
            pytest.skip("this BLAS runs one thread only")
        yield


def test_one_blas_thread_limits_and_restores(two_threads):
    with one_blas_thread():
        assert _blas_threads() == 1
        with blas_threads_for(LARGE_DENSE_STATES):  # a large dense solve gets the threads back
            assert _blas_threads() == 2
        with blas_threads_for(LARGE_DENSE_STATES - 1):
            assert _blas_threads() == 1
        assert _blas_threads() == 1
    assert _blas_threads() == 2

    @one_blas_thread
    def inside():
        return _blas_threads()

    assert inside() == 1 and _blas_threads() == 2


def test_never_more_threads_than_the_user_allowed(two_threads):
    with threadpool_limits(1, user_api="blas"):
        with blas_threads_for(10 * LARGE_DENSE_STATES):
            assert _blas_threads() == 1
        with one_blas_thread(), blas_threads_for(10 * LARGE_DENSE_STATES):
            assert _blas_threads() == 1
    assert _blas_threads() == 2


def test_the_limit_is_restored_after_an_exception(two_threads):
    with pytest.raises(ZeroDivisionError), one_blas_thread():
        _ = 1 / 0
    assert _blas_threads() == 2 and _threads._state["depth"] == 0


def _spy(monkeypatch, name: str) -> list[int]:
    """Record the BLAS threads in force at every call of numpy.linalg.<name>."""
    seen: list[int] = []
    original = getattr(np.linalg, name)

    def spied(*args, **kwargs):
        seen.append(_blas_threads())
        return original(*args, **kwargs)

    monkeypatch.setattr(np.linalg, name, spied)
    return seen


def test_hot_loops_of_small_solves_run_on_one_thread(two_threads, monkeypatch):
    """`onsets`, `first_onset`, a stability map, `SpeedModel.eigenvalues`, the loci and the
    harmonic solves of a small train: every eigen-solve and every bordered Newton solve on one thread."""
    eigvals, eig, solve = (_spy(monkeypatch, name) for name in ("eigvals", "eig", "solve"))
    params = trainss.preset("sakuma2008-table1-air", n_cars=3)
    speeds = np.arange(0.0, 401.0, 20.0)
    trainss.onsets(params, speeds)
    trainss.first_onset(params, speeds)
    trainss.speed_model(params).eigenvalues(speeds)
    trainss.eigen_loci(params, speeds)
    trainss.stability_map(params, {"C_N": [0.0, 0.01]}, speeds=speeds, scheduler="serial", progress=False)
    trainss.steady_state(trainss.preset("sakuma2008-table2", n_cars=3), trainss.TravellingForce(), [50.0, 60.0])
    assert eigvals and eig and solve
    assert set(eigvals + eig + solve) == {1}
    assert _blas_threads() == 2
