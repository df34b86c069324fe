"""Linear solves for trains of any length: harmonic, eigenvalue and time.

The interleaved coordinates q = (y_1, alpha_1, ..., y_N, alpha_N) make M, C and
K block-tridiagonal with 2 x 2 blocks, i.e. banded with 3 sub- and 3
super-diagonals. The solvers of the matrices M, C, K use that band, so their
cost grows like N and no dense 2N x 2N (or 4N x 4N) matrix is formed for a long
train:

- `harmonic_response` solves the dynamic stiffness K - omega^2 M + i omega C
  with one banded LU (LAPACK ``zgbsv``) per frequency; small trains (2N <= 16)
  keep one batched dense solve over all frequencies, which is faster there.
  It is the one place where numeric harmonic (steady-state,
  frequency-response) solves are made; the damper design writes the same
  solve once more only as a CasADi expression, to differentiate it.
- `eigenvalues_near` finds eigenvalues of the quadratic pencil
  s^2 M + s C + K near a complex shift by shift-invert Arnoldi, with the 4N
  linearisation applied through one sparse LU of the 2N x 2N matrix
  P(sigma) = sigma^2 M + sigma C + K.
- `solve_block_tridiagonal` solves many block-tridiagonal systems with 2 x 2
  blocks at once (block Thomas elimination vectorised over a batch, e.g. all
  frequencies of all speeds; a Python loop over cars only), from the blocks
  that `tridiagonal_blocks` reads off M, C or K: O(N) per system with no
  Python loop over the batch.
- `integrate` steps M q'' + C q' + K q = B f(t) by the Newmark average
  acceleration rule (the trapezoidal rule on the first-order system), reusing
  one banded LU of K + (2/dt) C + (4/dt^2) M for all steps.
- `integrate_sinusoidal` integrates a dense first-order system x' = A x + B u
  from rest under sinusoidal inputs switched on at given times, exactly (matrix
  exponential) or by Part 2's fixed-step RK4, for many frequencies at once.

This module is the one home of the toolbox's time integrators. Inputs may be
dense arrays or ``scipy.sparse`` matrices (``assemble(..., sparse=True)``); all
of them accept SI or dimensionless matrices and return results on the same
scales.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike
from scipy.linalg import lapack

from ._checks import equally_spaced_times, one_of, positive_int, real_points, real_scalar, time_grid
from ._limits import banded_bytes, require_memory
from ._threads import blas_threads_for, one_blas_thread
from .errors import InputError
from .model import TrainMatrices

__all__ = ["harmonic_response", "dynamic_stiffness", "eigenvalues_near", "integrate",
           "integrate_sinusoidal", "Trajectory", "DENSE_MAX_DOF", "SINUSOIDAL_METHODS",
           "tridiagonal_blocks", "solve_block_tridiagonal"]

#: Integrators of `integrate_sinusoidal`: matrix exponential, or Part 2's fixed-step RK4.
SINUSOIDAL_METHODS = ("exact", "rk4")

#: Largest number of coordinates (2N) solved densely by `harmonic_response`:
#: below it one batched ``numpy.linalg.solve`` over all frequencies beats a
#: Python loop of banded solves (measured in benchmarks/bench_long_trains.py).
DENSE_MAX_DOF = 16

# Below this many first-order states the eigenvalues come from a dense QZ.
_DENSE_EIG_MAX_STATES = 64
# Restarts of the shift-invert Arnoldi iteration before giving up.
_ARNOLDI_MAX_RESTARTS = 2000
# Dense chunks of `harmonic_response` hold at most this many complex entries.
_DENSE_CHUNK_ENTRIES = 2**22
# Entries of a dynamic stiffness beyond this leave the LU no room (its pivots and norms overflow).
_LARGEST_ENTRY = 1e300


def _dense(m) -> np.ndarray:
    # scipy-stubs narrow issparse to the empty SparseABC, not the sparse matrix it is
    return np.asarray(m.toarray() if sp.issparse(m) else m)  # type: ignore[attr-defined]


def _sparse(m) -> sp.csr_matrix:
    return sp.csr_matrix(m)


def _bandwidths(*matrices) -> tuple[int, int]:
    """(lower, upper) bandwidth of the union of the matrices' non-zeros."""
    lower = upper = 0
    for m in matrices:
        coo = sp.coo_matrix(m)
        if coo.nnz:
            offsets = coo.col.astype(np.int64) - coo.row
            lower = max(lower, int(-offsets.min()))
            upper = max(upper, int(offsets.max()))
    return lower, upper


def _band_rows(m, lower: int, upper: int) -> np.ndarray:
    """LAPACK band storage: row ``upper + i - j`` of column ``j`` holds m[i, j]."""
    dia = sp.dia_matrix(m)
    ab = np.zeros((lower + upper + 1, m.shape[0]), dtype=dia.dtype)
    for offset, diagonal in zip(dia.offsets, dia.data):
        ab[upper - offset] = diagonal
    return ab


def _is_narrow_band(n: int, lower: int, upper: int) -> bool:
    return n > DENSE_MAX_DOF and lower + upper + 1 <= n // 2


def _check_square(mats: TrainMatrices) -> int:
    n = mats.M.shape[0]
    for name in ("M", "C", "K"):
        shape = getattr(mats, name).shape
        if shape != (n, n):
            raise InputError(f"mats.{name} has shape {shape}; expected ({n}, {n}) like mats.M")
    if mats.B.shape[0] != n:
        raise InputError(f"mats.B has shape {mats.B.shape}; expected {n} rows like mats.M")
    return n


def dynamic_stiffness(mats: TrainMatrices, omega: complex) -> np.ndarray:
    """K - omega^2 M + i omega C (dense), for real or complex omega.

    Parameters
    ----------
    mats : trainss.model.TrainMatrices
        Numeric M, C, K (dense or sparse).
    omega : complex
        Angular frequency, rad/s (complex for a growing or decaying motion).

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> from trainss.solvers import dynamic_stiffness
    >>> Z = dynamic_stiffness(assemble(preset("sakuma2008-table2", n_cars=2)), 3.0)
    >>> Z.shape, Z.dtype
    ((4, 4), dtype('complex128'))
    """
    return _dense(mats.K) - omega**2 * _dense(mats.M) + 1j * omega * _dense(mats.C)


def _harmonic_inputs(mats: TrainMatrices, omega_in: ArrayLike,
                     forces_in: ArrayLike) -> tuple[int, np.ndarray, np.ndarray]:
    n = _check_square(mats)
    omega = real_points("omega", omega_in)
    forces = np.asarray(forces_in, dtype=complex)
    n_inputs = mats.B.shape[1]
    if forces.shape not in ((n_inputs,), (omega.size, n_inputs)):
        raise InputError(f"forces has shape {forces.shape}; expected ({n_inputs},) or "
                         f"(len(omega), {n_inputs}) = ({omega.size}, {n_inputs})")
    if not np.all(np.isfinite(forces)):
        raise InputError("forces are not finite; allowed: finite complex phasors")
    sizes = [float(abs(m).max()) if m.shape[0] else 0.0 for m in (mats.M, mats.C, mats.K)]
    with np.errstate(over="ignore"):
        too_fast = ~(omega * omega * sizes[0] + np.abs(omega) * sizes[1] + sizes[2] < _LARGEST_ENTRY)
    if too_fast.any():
        raise InputError(f"omega = {float(omega[too_fast][0])!r} rad/s is too large for these matrices: "
                         "K - omega^2 M + i omega C overflows double precision")
    require_memory(f"a harmonic solve of {n} coordinates at {omega.size} frequencies",
                   banded_bytes(n // 2, omega.size))
    return n, omega, forces


@one_blas_thread
def harmonic_response(mats: TrainMatrices, omega: ArrayLike, forces: ArrayLike) -> np.ndarray:
    """Steady harmonic amplitudes q_hat at each frequency omega.

    For M q'' + C q' + K q = B Re(f_hat e^{i omega t}), solves
    (K - omega^2 M + i omega C) q_hat = B f_hat at every frequency: banded
    (O(N) each, no dense matrix formed) when 2N > `DENSE_MAX_DOF`, one
    batched dense solve otherwise; both give the same result to rounding.

    Parameters
    ----------
    mats : TrainMatrices
        From `trainss.model.assemble`, dense or ``sparse=True``.
    omega : array_like, shape (n_omega,)
        Angular frequencies (rad/s, or dimensionless on ``mats``' scales).
    forces : array_like, shape (n_inputs,) or (n_omega, n_inputs)
        Input phasors f_hat (one set for all frequencies, or one per frequency).

    Returns
    -------
    ndarray, shape (n_omega, 2N), complex

    Raises
    ------
    ValueError
        If shapes do not match or ``omega`` is not finite.
    numpy.linalg.LinAlgError
        If the dynamic stiffness is singular at one of the frequencies.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> from trainss.solvers import harmonic_response
    >>> mats = assemble(preset("sakuma2008-table2", n_cars=1))
    >>> q = harmonic_response(mats, [0.0], [1.0, 0.0])
    >>> round(float(q[0, 0].real) * 2 * 3.53e5, 12)
    1.0

    A 2000-car train is solved in its band, never as a dense matrix:

    >>> long = assemble(preset("sakuma2008-table2", n_cars=2000), sparse=True)
    >>> q = harmonic_response(long, np.linspace(1.0, 10.0, 5), np.ones(4000))
    >>> q.shape
    (5, 4000)
    """
    n, points, phasors = _harmonic_inputs(mats, omega, forces)
    lower, upper = _bandwidths(mats.M, mats.C, mats.K)
    if _is_narrow_band(n, lower, upper):
        return _harmonic_banded(mats, points, phasors, lower, upper)
    return _harmonic_dense(mats, points, phasors)


def _harmonic_dense(mats: TrainMatrices, omega: np.ndarray, forces: np.ndarray) -> np.ndarray:
    M, C, K, B = (_dense(m) for m in (mats.M, mats.C, mats.K, mats.B))
    n = M.shape[0]
    rhs = np.broadcast_to(forces, (omega.size, forces.shape[-1])) @ B.T.astype(complex)
    out = np.empty((omega.size, n), dtype=complex)
    chunk = max(1, _DENSE_CHUNK_ENTRIES // (n * n))
    for start in range(0, omega.size, chunk):
        w = omega[start:start + chunk, None, None]
        Z = K[None] - w**2 * M[None] + 1j * w * C[None]
        out[start:start + chunk] = np.linalg.solve(Z, rhs[start:start + chunk, :, None])[..., 0]
    return out


def _harmonic_banded(mats: TrainMatrices, omega: np.ndarray, forces: np.ndarray,
                     lower: int, upper: int) -> np.ndarray:
    K_band, M_band, C_band = (_band_rows(m, lower, upper) for m in (mats.K, mats.M, mats.C))
    B = _sparse(mats.B)
    n = K_band.shape[1]
    # zgbsv keeps the LU's fill-in in ``lower`` extra leading rows; it need not be set on entry.
    work = np.zeros((2 * lower + upper + 1, n), dtype=complex, order="F")
    band = work[lower:]
    shared_rhs = B @ forces if forces.ndim == 1 else None
    out = np.empty((omega.size, n), dtype=complex)
    for i, w in enumerate(omega):
        np.multiply(K_band, 1.0, out=band)
        band -= (w * w) * M_band
        band += (1j * w) * C_band
        rhs = shared_rhs if shared_rhs is not None else B @ forces[i]
        _, _, x, info = lapack.zgbsv(lower, upper, work, rhs, overwrite_ab=1, overwrite_b=0)
        if info > 0:
            raise np.linalg.LinAlgError(f"dynamic stiffness is singular at omega = {w!r}")
        out[i] = x
    return out


@one_blas_thread
def eigenvalues_near(mats: TrainMatrices, sigma: complex, count: int = 6, *,
                     vectors: bool = False, tol: float = 0.0):
    """Eigenvalues of s^2 M + s C + K nearest to ``sigma``.

    Shift-invert Arnoldi (``scipy.sparse.linalg.eigs``) on the first-order
    linearisation x = (q, s q); each Arnoldi step costs one solve with the
    banded 2N x 2N matrix P(sigma) = sigma^2 M + sigma C + K, factorised once
    by a sparse LU, so long trains cost O(N) per step. Small trains (4N <= 64)
    use a dense QZ instead.

    Parameters
    ----------
    mats : TrainMatrices
        From `trainss.model.assemble`, dense or ``sparse=True``.
    sigma : complex
        Shift, rad/s (or dimensionless on ``mats``' scales); e.g.
        ``2j * np.pi * f_hz`` looks near the frequency ``f_hz``. It must not be
        an eigenvalue itself.
    count : int
        Number of eigenvalues, 1 <= count <= 4N - 2 (4N for small trains).
    vectors : bool
        Also return the mode shapes (the q part of each eigenvector, unit
        2-norm, as columns).
    tol : float
        Relative accuracy passed to ARPACK (0: machine precision).

    Returns
    -------
    eigenvalues : ndarray, shape (count,), complex
        Sorted by distance from ``sigma``, nearest first.
    shapes : ndarray, shape (2N, count), complex
        Only when ``vectors`` is true.

    Raises
    ------
    RuntimeError
        If Arnoldi does not converge: inside a dense cluster of eigenvalues
        (a long train puts about N of them in each narrow band) a shift far
        from the cluster sees them all at almost the same distance; put
        ``sigma`` close to the eigenvalues wanted, real part included.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> from trainss.solvers import eigenvalues_near
    >>> mats = assemble(preset("sakuma2008-table1-vacuum", n_cars=500), sparse=True)
    >>> s = eigenvalues_near(mats, 2j * np.pi * 0.70, count=3)
    >>> [round(float(x.imag / (2 * np.pi)), 3) for x in s]
    [0.7, 0.7, 0.7]
    """
    n = _check_square(mats)
    sigma = complex(sigma)
    if not np.isfinite(sigma):
        raise InputError(f"sigma = {sigma!r} is not finite; allowed range: finite complex numbers")
    n_states = 2 * n
    dense = n_states <= _DENSE_EIG_MAX_STATES
    largest = n_states if dense else n_states - 2
    count = positive_int("count", count, 1, largest)
    tol = real_scalar("tol", tol, low=0.0)
    if dense:
        eigs, states = _pencil_eig_dense(mats)
    else:
        eigs, states = _pencil_eig_shift_invert(mats, sigma, count, tol)
    order = np.argsort(np.abs(eigs - sigma), kind="stable")[:count]
    eigs = eigs[order]
    if not vectors:
        return eigs
    shapes = states[:n, order]
    return eigs, shapes / np.linalg.norm(shapes, axis=0)


def _pencil_eig_dense(mats: TrainMatrices) -> tuple[np.ndarray, np.ndarray]:
    M, C, K = (_dense(m) for m in (mats.M, mats.C, mats.K))
    n = M.shape[0]
    eye, zero = np.eye(n), np.zeros((n, n))
    A = np.block([[zero, eye], [-K, -C]])
    E = np.block([[eye, zero], [zero, M]])
    # scipy-stubs type eig(a, b) (right=True by default) as returning w alone; it returns (w, vr)
    return scipy.linalg.eig(A, E)  # type: ignore[return-value]


def _pencil_eig_shift_invert(mats: TrainMatrices, sigma: complex, count: int,
                             tol: float) -> tuple[np.ndarray, np.ndarray]:
    M, C, K = (_sparse(m).astype(complex) for m in (mats.M, mats.C, mats.K))
    n = M.shape[0]
    lu = spla.splu((sigma * sigma * M + sigma * C + K).tocsc())
    damping_shift = C + sigma * M

    # (A - sigma E)^{-1} E of A = [[0, I], [-K, -C]], E = diag(I, M), by block elimination:
    # the first-order eigenvalue s maps to 1 / (s - sigma).
    def apply(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x).ravel()
        q, p = x[:n], x[n:]
        y1 = -lu.solve(M @ p + damping_shift @ q)
        return np.concatenate([y1, q + sigma * y1])

    operator = spla.LinearOperator((2 * n, 2 * n), matvec=apply, dtype=complex)
    start = np.random.default_rng(0).standard_normal(2 * n).astype(complex)
    # A long train packs ~N eigenvalues into each narrow band; a wider Krylov basis than
    # ARPACK's default 2 count + 1 keeps the restarts converging inside such clusters.
    basis = min(2 * n - 1, max(2 * count + 1, 20))
    try:
        mu, states = spla.eigs(operator, k=count, ncv=basis, which="LM", v0=start, tol=tol,
                               maxiter=_ARNOLDI_MAX_RESTARTS)
    except spla.ArpackNoConvergence:
        raise RuntimeError(
            f"shift-invert Arnoldi found no {count} converged eigenvalues near sigma = {sigma!r}: "
            "the eigenvalues there are too tightly clustered relative to their distance from sigma; "
            "move sigma closer to them (give it their expected real part) or ask for more") from None
    return sigma + 1.0 / mu, states


@dataclass(frozen=True)
class Trajectory:
    """Time history q(t), q'(t) of the train at ``timepts``.

    ``q`` and ``qdot`` have shape (len(timepts), 2N), coordinates interleaved
    as in `trainss.model`; SI (m, rad, m/s, rad/s) for SI matrices.

    Attributes
    ----------
    timepts : ndarray
        Times, s.
    q : ndarray
        Coordinates (len(timepts), 2N): y_j (m), alpha_j (rad).
    qdot : ndarray
        Their time derivatives, m/s and rad/s.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss.solvers import Trajectory
    >>> traj = Trajectory(np.array([0.0, 0.1]), np.zeros((2, 4)), np.zeros((2, 4)))
    >>> traj.q.shape
    (2, 4)
    """

    timepts: np.ndarray
    q: np.ndarray
    qdot: np.ndarray


def _time_inputs(mats: TrainMatrices, forces, timepts, q0, qdot0, every
                 ) -> tuple[int, np.ndarray, float, Callable[[int], np.ndarray] | None, list[np.ndarray]]:
    n = _check_square(mats)
    timepts, dt = equally_spaced_times("timepts", timepts)
    every = positive_int("every", every)
    n_inputs = mats.B.shape[1]
    if forces is None:
        sample = None
    elif callable(forces):
        first = np.asarray(forces(float(timepts[0])), dtype=float)
        if first.shape != (n_inputs,):
            raise InputError(f"forces(t) returns shape {first.shape}; expected (n_inputs,) = ({n_inputs},)")

        def sample(k: int) -> np.ndarray:
            return np.asarray(forces(float(timepts[k])), dtype=float)
    else:
        samples = np.asarray(forces, dtype=float)
        if samples.shape != (timepts.size, n_inputs):
            raise InputError(f"forces has shape {samples.shape}; expected (len(timepts), n_inputs) = "
                             f"({timepts.size}, {n_inputs})")

        def sample(k: int) -> np.ndarray:
            return samples[k]
    initial = []
    for name, value in (("q0", q0), ("qdot0", qdot0)):
        value = np.zeros(n) if value is None else np.asarray(value, dtype=float)
        if value.shape != (n,) or not np.all(np.isfinite(value)):
            raise InputError(f"{name} has shape {value.shape}; expected ({n},) finite values")
        initial.append(value)
    return n, timepts, dt, sample, initial


@one_blas_thread
def integrate(mats: TrainMatrices, forces: ArrayLike | Callable[[float], ArrayLike] | None,
              timepts: ArrayLike, *, q0: ArrayLike | None = None, qdot0: ArrayLike | None = None,
              every: int = 1) -> Trajectory:
    """Time response of the train by a banded implicit rule.

    Integrates M q'' + C q' + K q = B f(t) with the Newmark
    average-acceleration rule (beta = 1/4, gamma = 1/2), which is the
    trapezoidal rule applied to the first-order system: unconditionally
    stable, no numerical damping, second-order accurate; a mode of frequency
    omega has its period lengthened by about (omega dt)^2 / 12 of itself and
    its amplitude kept exactly. The force is taken as linear between samples.
    One banded LU of K + (2/dt) C + (4/dt^2) M serves every step, so a step
    costs O(N) and no 4N x 4N matrix (or its exponential) is formed.

    Parameters
    ----------
    mats : TrainMatrices
        From `trainss.model.assemble`, dense or ``sparse=True``.
    forces : array_like, shape (len(timepts), n_inputs), callable, or None
        Input f at each time (N, N m for SI matrices), or a function
        ``forces(t)`` returning it (no large array for long runs);
        ``None``: free response.
    timepts : array_like
        Equally spaced, increasing step times (s), at least two.
    q0, qdot0 : array_like, shape (2N,), optional
        Initial displacements and velocities (default zero).
    every : int
        Keep every ``every``-th step only (steps 0, every, 2 every, ...).

    Returns
    -------
    Trajectory
        At ``timepts[::every]``.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> from trainss.solvers import integrate
    >>> mats = assemble(preset("sakuma2008-table2", n_cars=1), sparse=True)
    >>> timepts = np.linspace(0.0, 20.0, 2001)
    >>> traj = integrate(mats, np.tile([1.0e3, 0.0], (2001, 1)), timepts)
    >>> round(float(traj.q[-1, 0]) * 2 * 3.53e5 / 1.0e3, 6)  # static deflection
    1.0
    """
    n, times, dt, sample, (q, v) = _time_inputs(mats, forces, timepts, q0, qdot0, every)
    M, C, K = (_sparse(m) for m in (mats.M, mats.C, mats.K))
    B = _sparse(mats.B)

    def load(k: int) -> np.ndarray:
        return np.zeros(n) if sample is None else B @ sample(k)

    lower, upper = _bandwidths(M, C, K)
    stepper = (K + (2.0 / dt) * C + (4.0 / dt**2) * M).astype(float)
    work = np.zeros((2 * lower + upper + 1, n), order="F")
    work[lower:] = _band_rows(stepper, lower, upper)
    lu_band, pivots, info = lapack.dgbtrf(work, lower, upper, overwrite_ab=1)
    if info > 0:
        raise np.linalg.LinAlgError(f"K + (2/dt) C + (4/dt^2) M is singular for dt = {dt!r}")
    mass_lu = spla.splu(M.tocsc())
    a = mass_lu.solve(load(0) - C @ v - K @ q)

    kept = times[::every]
    q_out = np.empty((kept.size, n))
    v_out = np.empty((kept.size, n))
    q_out[0], v_out[0] = q, v
    for k in range(1, times.size):
        rhs = load(k) + M @ ((4.0 / dt**2) * q + (4.0 / dt) * v + a) + C @ ((2.0 / dt) * q + v)
        q_next, _ = lapack.dgbtrs(lu_band, lower, upper, rhs, pivots)
        v_next = (2.0 / dt) * (q_next - q) - v
        a = (4.0 / dt**2) * (q_next - q) - (4.0 / dt) * v - a
        q, v = q_next, v_next
        if k % every == 0:
            q_out[k // every], v_out[k // every] = q, v
    return Trajectory(timepts=kept, q=q_out, qdot=v_out)


# ---- sinusoidal inputs from rest: exact or RK4 -------------------------------------------------
def _step_schedule(timepts: np.ndarray, dt: float,
                   breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 steps (start, size), each <= dt, landing on every output time and break.

    The third array gives, for each step, the output index its end lands on (-1: none).
    """
    inner = breaks[(breaks > 0) & (breaks < timepts[-1])]
    edges = np.unique(np.concatenate([[0.0], timepts, inner]))
    spans = np.diff(edges)
    counts = np.maximum(1, np.ceil(spans / dt - 1e-9).astype(int))
    sizes = np.repeat(spans / counts, counts)
    first = np.cumsum(counts) - counts
    within = np.arange(counts.sum()) - np.repeat(first, counts)
    starts = np.repeat(edges[:-1], counts) + within * sizes
    output = np.searchsorted(timepts, edges[1:])
    is_output = (output < timepts.size) & (timepts[np.minimum(output, timepts.size - 1)] == edges[1:])
    lands = np.full(starts.size, -1)
    lands[(first + counts - 1)[is_output]] = output[is_output]
    return starts, sizes, lands


def integrate_sinusoidal(A: ArrayLike, B: ArrayLike, phasors: ArrayLike, omega: ArrayLike,
                         timepts: ArrayLike, *, starts: ArrayLike | None = None, method: str = "exact",
                         dt: float | None = None) -> np.ndarray:
    """States from rest under sinusoidal inputs, exactly or by RK4.

    Integrates x' = A x + B u(t) from x(0) = 0, where input j is
    u_j(t) = Re(f_hat_j exp(i omega t)) from its start time t_j on (0 before),
    for every frequency omega at once. ``"exact"`` appends the sinusoid
    generator w = (cos omega t, sin omega t) to the state, which makes the
    system autonomous, and integrates it by its matrix exponential
    (`control.forced_response`): no interpolation of the input, no step
    error. ``"rk4"`` takes classical fourth-order Runge-Kutta steps of at most
    ``dt`` that land on every output time and every start time (Part 2's
    integrator). Both are dense in the n states; `integrate` is the banded
    rule for long trains.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (e.g. `trainss.model.first_order`), 1/s.
    B : array_like, shape (n, m)
        Input matrix.
    phasors : array_like, shape (m,), complex
        Input phasors f_hat (N, N m for the train's inputs).
    omega : array_like, shape (n_omega,)
        Angular frequencies, rad/s.
    timepts : array_like, shape (n_t,)
        Output times t >= 0, s, strictly increasing (equally spaced for
        ``"exact"``).
    starts : array_like, shape (m,), optional
        Start time t_j >= 0 of each input, s (default: all at t = 0).
    method : {"exact", "rk4"}
        The integrator.
    dt : float, optional
        Largest RK4 step, s (needed for ``"rk4"``).

    Returns
    -------
    ndarray, shape (n_omega, n, n_t)
        The states at ``timepts`` for each frequency.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss.solvers import integrate_sinusoidal
    >>> A, B = np.array([[0.0, 1.0], [-4.0, 0.0]]), np.array([[0.0], [1.0]])  # x'' + 4 x = u
    >>> t = np.linspace(0.0, 3.0, 31)
    >>> x = integrate_sinusoidal(A, B, [1.0], [1.0], t)[0, 0]
    >>> bool(np.allclose(x, (np.cos(t) - np.cos(2 * t)) / 3))  # from rest: both frequencies
    True
    >>> rk4 = integrate_sinusoidal(A, B, [1.0], [1.0], t, method="rk4", dt=1e-3)[0, 0]
    >>> bool(np.allclose(rk4, x, rtol=0, atol=1e-12))
    True
    """
    method = one_of("method", method, SINUSOIDAL_METHODS)
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise InputError(f"A has shape {A.shape}; expected a square (n, n) matrix")
    if B.ndim != 2 or B.shape[0] != A.shape[0]:
        raise InputError(f"B has shape {B.shape}; expected (n, m) = ({A.shape[0]}, m) like A")
    phasors = np.asarray(phasors, dtype=complex)
    if phasors.shape != (B.shape[1],):
        raise InputError(f"phasors has shape {phasors.shape}; expected (m,) = ({B.shape[1]},) like B")
    omega = real_points("omega", omega, unit="rad/s")
    timepts = time_grid("timepts", timepts, equally_spaced=method == "exact")
    starts = np.zeros(B.shape[1]) if starts is None else real_points("starts", starts, low=0.0, unit="s")
    if starts.shape != (B.shape[1],):
        raise InputError(f"starts has shape {starts.shape}; expected (m,) = ({B.shape[1]},) like B")
    if method == "rk4":
        if dt is None:
            raise InputError("method = 'rk4' needs dt, the largest step in s; allowed range (0, inf) s")
        dt = real_scalar("dt", dt, low=0.0, low_open=True, unit="s")
    n = A.shape[0]
    with blas_threads_for(n):  # a loop of products with A, or matrix exponentials of A
        out = np.zeros((omega.size, n, timepts.size))
        if method == "rk4":
            P = B * phasors[None, :]  # column i: B e_i f_hat_i
            assert dt is not None  # refused above when rk4 has none
            step_starts, sizes, lands = _step_schedule(timepts, dt, np.unique(starts))

            def rate(x_now, t, drive):
                return x_now @ A.T + (drive[None, :] * np.exp(1j * omega * t)[:, None]).real

            x = np.zeros((omega.size, n))
            for t, h, land in zip(step_starts, sizes, lands):
                drive = P @ (starts <= t + 0.5 * h)  # steps never straddle a switch-on time
                k1 = rate(x, t, drive)
                k2 = rate(x + 0.5 * h * k1, t + 0.5 * h, drive)
                k3 = rate(x + 0.5 * h * k2, t + 0.5 * h, drive)
                k4 = rate(x + h * k3, t + h, drive)
                x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
                if land >= 0:
                    out[:, :, land] = x
            return out
        # exact: the plant driven by a sinusoid generator w = (cos omega t, sin omega t) is an
        # autonomous linear system, which control.forced_response integrates by its matrix exponential
        for group_start in np.unique(starts):
            columns = starts == group_start
            shown = timepts >= group_start
            if not np.any(shown):
                continue
            times = timepts[shown]
            Bf = B[:, columns] @ np.stack([phasors[columns].real, -phasors[columns].imag], axis=1)
            for i, w in enumerate(omega):
                A_aug = np.block([[A, Bf], [np.zeros((2, n)), np.array([[0.0, -w], [w, 0.0]])]])
                sys = control.ss(A_aug, np.zeros((n + 2, 1)), np.eye(n + 2), np.zeros((n + 2, 1)))
                x0 = np.concatenate([np.zeros(n), [math.cos(w * group_start), math.sin(w * group_start)]])
                if times[0] > group_start:
                    x0 = control.forced_response(sys, [group_start, times[0]], 0.0,
                                                 initial_state=x0).states[:, -1]
                if times.size == 1:
                    states = x0[:, None]
                else:
                    states = control.forced_response(sys, times, 0.0, initial_state=x0).states
                out[i, :, shown] += states[:n].T
        return out


# ---- block-tridiagonal systems in batches ------------------------------------------------------
def tridiagonal_blocks(matrix, block: int = 2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 2 x 2 blocks (lower, diagonal, upper) of a train matrix.

    For a block-tridiagonal matrix A with blocks A[j, j] (diagonal),
    A[j + 1, j] (lower) and A[j, j + 1] (upper), as M, C and K are with the
    interleaved coordinates.

    Parameters
    ----------
    matrix : array_like or scipy.sparse matrix, shape (2N, 2N)
        The matrix; entries outside the three block diagonals must be zero.
    block : int
        Block size (2 for the trains' (y, alpha) coordinates).

    Returns
    -------
    lower : ndarray, shape (N - 1, 2, 2)
    diagonal : ndarray, shape (N, 2, 2)
    upper : ndarray, shape (N - 1, 2, 2)

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> from trainss.solvers import tridiagonal_blocks
    >>> lower, diagonal, upper = tridiagonal_blocks(assemble(preset("sakuma2008-table2", n_cars=3)).K)
    >>> lower.shape, diagonal.shape, bool((lower == upper.transpose(0, 2, 1)).all())
    ((2, 2, 2), (3, 2, 2), True)
    """
    block = positive_int("block", block)
    coo = sp.coo_matrix(matrix)
    size = coo.shape[0]
    if coo.shape[1] != size or size % block:
        raise InputError(f"matrix has shape {coo.shape}; expected a square matrix whose size is a "
                         f"multiple of block = {block}")
    n = size // block
    row_block, col_block = coo.row // block, coo.col // block
    offset = col_block.astype(np.int64) - row_block
    if np.any(np.abs(offset) > 1):
        raise InputError("matrix is not block-tridiagonal: it has entries outside the three block diagonals")
    parts = []
    for wanted, count in ((-1, n - 1), (0, n), (1, n - 1)):
        out = np.zeros((count, block, block), dtype=coo.dtype)
        keep = offset == wanted
        np.add.at(out, (np.minimum(row_block, col_block)[keep], coo.row[keep] % block, coo.col[keep] % block),
                  coo.data[keep])
        parts.append(out)
    lower, diagonal, upper = parts
    return lower, diagonal, upper


def _by_row(blocks: np.ndarray, batch: tuple[int, ...]) -> np.ndarray:
    """(..., rows, 2, c) -> contiguous (rows, 2, c, *batch): each entry of a row's block a vector."""
    full = np.broadcast_to(blocks, batch + blocks.shape[-3:])
    return np.ascontiguousarray(np.moveaxis(full, (-3, -2, -1), (0, 1, 2)))


@one_blas_thread
def solve_block_tridiagonal(lower: ArrayLike, diagonal: ArrayLike, upper: ArrayLike,
                            rhs: ArrayLike) -> np.ndarray:
    """Solve a batch of block-tridiagonal systems with 2 x 2 blocks.

    Block Thomas elimination (block LU without pivoting between blocks):
    with S_0 = D_0 and S_j = D_j - L_{j-1} S_{j-1}^{-1} U_{j-1}, forward
    elimination of the right-hand side and back substitution. Each step works
    on the whole batch at once with closed-form 2 x 2 inverses, so the only
    Python loop is over the N block rows. It needs every Schur complement S_j
    to be regular, which holds for the trains' dynamic stiffness at real
    frequencies off the exact undamped resonances (tests compare it with the
    pivoted banded LU of `harmonic_response`).

    Parameters
    ----------
    lower : array_like, shape (..., N - 1, 2, 2)
        Blocks A[j + 1, j].
    diagonal : array_like, shape (..., N, 2, 2)
        Blocks A[j, j].
    upper : array_like, shape (..., N - 1, 2, 2)
        Blocks A[j, j + 1].
    rhs : array_like, shape (..., N, 2) or (..., N, 2, m)
        Right-hand sides (the leading dimensions broadcast with the blocks').

    Returns
    -------
    ndarray
        The solution, shaped like the broadcast ``rhs``.

    Raises
    ------
    numpy.linalg.LinAlgError
        If a Schur complement is singular (a zero pivot block).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> from trainss.solvers import harmonic_response, solve_block_tridiagonal, tridiagonal_blocks
    >>> mats = assemble(preset("sakuma2008-table2", n_cars=4))
    >>> omega = np.array([2.0, 5.0, 9.0])[:, None, None, None]
    >>> blocks = [k - omega**2 * m + 1j * omega * c for k, m, c in
    ...           zip(*(tridiagonal_blocks(x) for x in (mats.K, mats.M, mats.C)))]
    >>> f = np.ones(8)
    >>> q = solve_block_tridiagonal(*blocks, f.reshape(4, 2)).reshape(3, 8)
    >>> bool(np.allclose(q, harmonic_response(mats, [2.0, 5.0, 9.0], f), rtol=1e-12, atol=0))
    True
    """
    lower, diagonal, upper = (np.asarray(x) for x in (lower, diagonal, upper))
    rhs = np.asarray(rhs)
    n = diagonal.shape[-3] if diagonal.ndim >= 3 else 0
    if diagonal.ndim < 3 or diagonal.shape[-2:] != (2, 2) or n < 1:
        raise InputError(f"diagonal has shape {diagonal.shape}; expected (..., N, 2, 2)")
    for name, part in (("lower", lower), ("upper", upper)):
        if part.ndim < 3 or part.shape[-3:] != (n - 1, 2, 2):
            raise InputError(f"{name} has shape {part.shape}; expected (..., {n - 1}, 2, 2)")
    vector = rhs.ndim >= 2 and rhs.shape[-2:] == (n, 2)
    if not vector and not (rhs.ndim >= 3 and rhs.shape[-3:-1] == (n, 2)):
        raise InputError(f"rhs has shape {rhs.shape}; expected (..., {n}, 2) or (..., {n}, 2, m)")
    if vector:
        rhs = rhs[..., None]
    batch = np.broadcast_shapes(diagonal.shape[:-3], lower.shape[:-3], upper.shape[:-3], rhs.shape[:-3])
    dtype = np.result_type(lower, diagonal, upper, rhs, 1.0)
    # entry (a, b) of block row j is the contiguous vector X[j, a, b] over the batch (and columns)
    L, D, U = (_by_row(x.astype(dtype, copy=False), batch) for x in (lower, diagonal, upper))
    R = _by_row(rhs.astype(dtype, copy=False), batch)           # (N, 2, m, *batch)
    inv = np.empty((n, 2, 2) + batch, dtype=dtype)
    W = np.empty_like(R)
    s00, s01, s10, s11 = D[0, 0, 0], D[0, 0, 1], D[0, 1, 0], D[0, 1, 1]
    W[0] = R[0]
    for j in range(n):
        if j:
            # F = L_{j-1} S_{j-1}^{-1}; S_j = D_j - F U_{j-1}; W_j = R_j - F W_{j-1}
            l, i = L[j - 1], inv[j - 1]
            f00 = l[0, 0] * i[0, 0] + l[0, 1] * i[1, 0]
            f01 = l[0, 0] * i[0, 1] + l[0, 1] * i[1, 1]
            f10 = l[1, 0] * i[0, 0] + l[1, 1] * i[1, 0]
            f11 = l[1, 0] * i[0, 1] + l[1, 1] * i[1, 1]
            u = U[j - 1]
            s00 = D[j, 0, 0] - (f00 * u[0, 0] + f01 * u[1, 0])
            s01 = D[j, 0, 1] - (f00 * u[0, 1] + f01 * u[1, 1])
            s10 = D[j, 1, 0] - (f10 * u[0, 0] + f11 * u[1, 0])
            s11 = D[j, 1, 1] - (f10 * u[0, 1] + f11 * u[1, 1])
            w = W[j - 1]
            W[j, 0] = R[j, 0] - (f00[None] * w[0] + f01[None] * w[1])
            W[j, 1] = R[j, 1] - (f10[None] * w[0] + f11[None] * w[1])
        det = s00 * s11 - s01 * s10
        if np.any(det == 0):
            raise np.linalg.LinAlgError(f"block-tridiagonal system has a singular pivot block at row {j}")
        inv[j, 0, 0], inv[j, 0, 1], inv[j, 1, 0], inv[j, 1, 1] = s11 / det, -s01 / det, -s10 / det, s00 / det
    X = np.empty_like(W)
    for j in range(n - 1, -1, -1):
        if j == n - 1:
            v0, v1 = W[j, 0], W[j, 1]
        else:
            u, x = U[j], X[j + 1]
            v0 = W[j, 0] - (u[0, 0][None] * x[0] + u[0, 1][None] * x[1])
            v1 = W[j, 1] - (u[1, 0][None] * x[0] + u[1, 1][None] * x[1])
        i = inv[j]
        X[j, 0] = i[0, 0][None] * v0 + i[0, 1][None] * v1
        X[j, 1] = i[1, 0][None] * v0 + i[1, 1][None] * v1
    solution = np.moveaxis(X, (0, 1, 2), (-3, -2, -1))
    return solution[..., 0] if vector else solution
