"""The output PSDs of a plant under the sources' spectral factors, summed over its modes in real modal form."""

from __future__ import annotations

from typing import cast

import numpy as np
import scipy.linalg

__all__ = ["output_psds"]

_MODAL_CONDITION = 1e8  # above this condition number of the eigenvectors, solve per frequency instead
_BLOCK_VALUES = 2**22   # complex values of one block of modal responses (64 MB)


def _reciprocal_condition(lu: tuple) -> float:
    """1 / cond_1 of an LU-factored matrix (LAPACK's estimate)."""
    factor, _ = lu
    # one name in a tuple: a list of one function (the stubs type the return as either)
    gecon, = cast("list", scipy.linalg.get_lapack_funcs(("gecon",), (factor,)))
    norm = float(np.abs(factor).sum(axis=0).max()) if factor.size else 1.0
    rcond, _ = gecon(factor, norm, norm="1")
    return float(rcond)


def _real_modal_form(eigenvalues: np.ndarray, vectors: np.ndarray):
    """T with A T = T Lambda, Lambda block-diagonal and real, or None when the pairs are not LAPACK's.

    A real eigenvalue keeps its (real) vector; a pair s, conj(s) = sigma +- i omega with vectors
    v, conj(v) gives the columns Re v, Im v and the block [[sigma, omega], [-omega, sigma]]. The
    columns are ordered: every real vector, then every Re v, then every Im v (so that each kind is
    a slice). Returns (T, the real eigenvalues, the pairs' first eigenvalues s).
    """
    n = eigenvalues.size
    real = np.flatnonzero(eigenvalues.imag == 0)
    first = np.flatnonzero(eigenvalues.imag > 0)
    second = first + 1
    if (real.size + 2 * first.size != n or np.any(second >= n)
            or not np.array_equal(eigenvalues[second[second < n]], np.conj(eigenvalues[first]))
            or not np.array_equal(vectors[:, second], np.conj(vectors[:, first]))):
        return None
    T = np.hstack([vectors[:, real].real, vectors[:, first].real, vectors[:, first].imag])
    return T, eigenvalues[real].real, eigenvalues[first]


def output_psds(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, omega: np.ndarray,
                 eigenvalues: np.ndarray, vectors: np.ndarray, drives: list[tuple[slice, np.ndarray]]
                 ) -> np.ndarray:
    """PSD (n_sources, n_out, n_f) of every output under each source: diag(H L L^H H^H).

    H = C (i w - A)^-1 B + D; ``drives`` holds, per source, its input columns and its factor L
    (n_f, n_in, rank). In the real modal form x = T z (`_real_modal_form`),
    H L = C T (i w - Lambda)^-1 T^-1 B L + D L, with 1 x 1 and 2 x 2 blocks solved in closed form
    and the products by the real C T and T^-1 B done on the real and imaginary parts of L (half
    the work of complex ones): per block of frequencies one product per source and one for all of
    them. With eigenvectors worse conditioned than `_MODAL_CONDITION`, a dense solve per
    frequency instead.
    """
    n, n_out, n_f = A.shape[0], C.shape[0], omega.size
    form = _real_modal_form(eigenvalues, vectors) if n else None
    if form is not None:
        T, real_poles, pairs = form
        lu = scipy.linalg.lu_factor(T)
        if _reciprocal_condition(lu) > 1 / _MODAL_CONDITION:
            left, right = C @ T, scipy.linalg.lu_solve(lu, B)
            sigma, frequency = pairs.real[:, None], pairs.imag[:, None]
            # the slices of the real modes, of the pairs' Re v and of their Im v
            real = slice(0, real_poles.size)
            first = slice(real.stop, real.stop + pairs.size)
            second = slice(first.stop, first.stop + pairs.size)
        else:
            form = None
    ranks = [factor.shape[2] for _, factor in drives]
    # each source's columns of D (None where they vanish, as the track's do) and of T^-1 B
    direct = [D[:, columns] if np.any(D[:, columns]) else None for columns, _ in drives]
    driven = [np.ascontiguousarray(right[:, columns]) for columns, _ in drives] if form is not None else []
    out = np.empty((len(drives), n_out, n_f))
    block = max(1, _BLOCK_VALUES // max(1, sum(ranks) * max(n, n_out)))

    def product(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
        # a real matrix times complex values: one real product on their interleaved real and imaginary parts
        return (matrix @ np.ascontiguousarray(values).view(np.float64)).view(np.complex128)

    for start in range(0, n_f, block):
        cut = slice(start, min(n_f, start + block))
        size = cut.stop - cut.start
        # each source's inputs as (n_in, frequencies x rank), side by side
        inputs = [factor[cut].transpose(1, 0, 2).reshape(factor.shape[1], -1) for _, factor in drives]
        edges = np.cumsum([0] + [size * rank for rank in ranks])
        w = np.concatenate([np.repeat(omega[cut], rank) for rank in ranks])
        response = np.zeros((n_out, edges[-1]), dtype=complex)
        for k, (u, feed) in enumerate(zip(inputs, direct)):
            if feed is not None:
                response[:, edges[k]:edges[k + 1]] = product(feed, u)
        if form is not None:
            forced = np.empty((n, edges[-1]), dtype=complex)
            for k, u in enumerate(inputs):
                forced[:, edges[k]:edges[k + 1]] = product(driven[k], u)
            modes = np.empty_like(forced)
            modes[real] = forced[real] / (1j * w[None, :] - real_poles[:, None])
            s = 1j * w[None, :] - sigma
            inverse = 1 / (s * s + frequency * frequency)
            a, b = forced[first], forced[second]
            s *= inverse
            inverse *= frequency
            np.multiply(s, a, out=modes[first])
            modes[first] += inverse * b
            np.multiply(s, b, out=modes[second])
            modes[second] -= inverse * a
            response += product(left, modes)
        elif n:
            eye = np.eye(n)
            forced = np.hstack([B[:, columns] @ u for (columns, _), u in zip(drives, inputs)])
            response += np.stack([C @ np.linalg.solve(1j * wi * eye - A, forced[:, k]) for k, wi in enumerate(w)],
                                 axis=1)
        power = response.real ** 2 + response.imag ** 2
        for k, rank in enumerate(ranks):
            out[k, :, cut] = power[:, edges[k]:edges[k + 1]].reshape(n_out, size, rank).sum(axis=2)
    return out
