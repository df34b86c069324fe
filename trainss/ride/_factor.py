"""The spectral factor L of a source's cross-spectral matrix, L L^H = S (the sources without one of their own)."""

from __future__ import annotations

import numpy as np

__all__ = ["spectral_factor"]

_RANK_RTOL = 1e-10      # a CSD is rank one when its largest column reproduces it on a probe vector to this
_EIGEN_RTOL = 1e-12     # eigenvalues of a CSD below this fraction of its largest are dropped from its factor


def spectral_factor(csd: np.ndarray) -> np.ndarray:
    """L with L L^H = csd for stacked Hermitian positive semidefinite matrices, (n_f, n, rank).

    Rank one where the largest column l (scaled by the root of its diagonal entry) reproduces
    the matrix on a fixed random probe vector v, |S v - l (l^H v)| <= `_RANK_RTOL` |S| |v| (a
    frozen field); else the eigenvectors of the eigenvalues above `_EIGEN_RTOL` of the largest,
    scaled by their square roots (`BuffetingSource`, and the sources without a factor of their own).
    """
    csd = np.asarray(csd, dtype=complex)
    n_f, n, _ = csd.shape
    diagonal = np.real(np.diagonal(csd, axis1=1, axis2=2))
    pivot = np.argmax(diagonal, axis=1)
    peak = diagonal[np.arange(n_f), pivot]
    column = csd[np.arange(n_f), :, pivot]
    one = np.where(peak[:, None] > 0, column / np.sqrt(np.where(peak > 0, peak, 1.0))[:, None], 0.0)
    probe = np.random.default_rng(0).standard_normal(n) + 1j * np.random.default_rng(1).standard_normal(n)
    residual = np.abs(csd @ probe - one * (np.conj(one) @ probe)[:, None]).max(axis=1)
    if np.all(residual <= _RANK_RTOL * np.abs(csd).max(axis=(1, 2)) * np.abs(probe).sum()):
        return one[:, :, None]
    values, vectors = np.linalg.eigh(csd)
    kept = values > _EIGEN_RTOL * np.maximum(values[:, -1:], np.finfo(float).tiny)
    rank = max(1, int(kept.sum(axis=1).max()))
    values, vectors, kept = values[:, -rank:], vectors[:, :, -rank:], kept[:, -rank:]
    return vectors * np.sqrt(np.where(kept, values, 0.0))[:, None, :]
