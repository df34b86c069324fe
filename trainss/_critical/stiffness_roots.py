"""The speeds where K(U) is singular: every divergence speed of an interval (`divergence_speeds`) and an
onset at the grid's first speed (`start_speed`)."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ..model import SpeedModel
from .pencil import Crossing, Pencil, norm1, refine_divergence


def divergence_speeds(pencil: Pencil, lo: float, hi: float) -> list[Crossing]:
    """Every speed in (lo, hi] where K(U) = K0 + U K1 + U^2 K2 is singular (a real eigenvalue
    is zero), with its slope: the real eigenvalues of the quadratic eigenvalue problem in U,
    each polished by Newton. Dense pencils only (one QZ of size 2 (2N))."""
    n = pencil.n
    K0, K1, K2 = (np.asarray(X) for X in (pencil.K0, pencil.K1, pencil.K2))
    eye, zero = np.eye(n), np.zeros((n, n))
    roots, vectors = scipy.linalg.eig(np.block([[zero, eye], [-K0, -K1]]), np.block([[eye, zero], [zero, K2]]),
                                      check_finite=False)
    found: list[Crossing] = []
    span = max(1.0, abs(hi))
    for i in np.flatnonzero(np.isfinite(roots) & (np.abs(roots.imag) <= 1e-6 * span)
                            & (roots.real > lo - 1e-6 * span) & (roots.real <= hi + 1e-6 * span)):
        v = vectors[:n, i]
        v = v.real if np.linalg.norm(v.real) >= np.linalg.norm(v.imag) else v.imag
        crossing = refine_divergence(pencil, float(roots[i].real), v)
        if crossing is not None and lo < crossing.U <= hi * (1 + 1e-12) and not any(
                abs(c.U - crossing.U) <= 1e-9 * span and abs(np.dot(c.vector.real, crossing.vector.real))
                > 0.99 * np.linalg.norm(c.vector) * np.linalg.norm(crossing.vector) for c in found):
            found.append(crossing)
    return found


#: A root of det K(U) is the speed lo itself, where K(lo) is singular, when it lies within this
#: many times the speed resolution of the speed terms at lo (`_singular_at`).
_ROOT_RESOLUTIONS = 1e3


def _singular_at(pencil: Pencil, U: float) -> float | None:
    """The speed resolution of det K at ``U`` when K(U) is singular to rounding, else None.

    K(U) is singular to rounding when its smallest singular value is below n eps |K(U)|_1: a
    train without support springs at rest, whose rigid-body modes have zero stiffness. The
    roots of det K near U are then computed only to the speed at which the speed terms change
    K by its rounding, sqrt(eps |K(U)| / |K2|) (eps |K(U)| / |K1| for a linear term), and
    `_ROOT_RESOLUTIONS` times that is returned: any root as close is U itself."""
    if pencil.sparse:
        return None
    K = np.asarray(pencil.stiffness(U), dtype=float)
    size = norm1(K)
    eps = np.finfo(float).eps
    if size == 0 or np.linalg.svd(K, compute_uv=False)[-1] > K.shape[0] * eps * size:
        return None
    linear, quadratic = (float(np.abs(np.asarray(X)).sum(axis=0).max()) for X in (pencil.K1, pencil.K2))
    resolution = max(math.sqrt(eps * size / quadratic) if quadratic else 0.0,
                     eps * size / linear if linear else 0.0)
    return _ROOT_RESOLUTIONS * resolution


#: An onset is at the grid's first speed U0, where K(U0) is singular, when it lies within this
#: many times the speed resolution of det K there (`start_speed`).
_ROOT_RESOLUTIONS = 1e3


def start_speed(model: SpeedModel, speeds: np.ndarray, U: float) -> float | None:
    """The first grid speed U0 when an onset found at ``U`` is U0 itself, else None.

    A train whose stiffness K(U0) is singular to rounding (its smallest singular
    value below n eps |K(U0)|_1: rigid-body modes, as without support springs at
    rest) has zero eigenvalues at U0 that neither grow nor decay; when they grow
    for every speed above it, the train diverges from U0 on. The crossing speeds
    near U0 are then computed only to the speed at which the speed terms change K
    by its rounding, sqrt(eps |K(U0)| / |K2|) (eps |K(U0)| / |K1| for a linear
    term): an onset within `_ROOT_RESOLUTIONS` times that of U0 is at U0,
    exactly, whichever route found it.
    """
    U0 = float(speeds[0])
    if not U0 <= U or model.M.shape[0] > DENSE_CHECK_STATES // 2:
        return None
    K = model.K0 + U0 * model.K1 + (U0 * U0) * model.K2
    K = np.asarray(K.toarray() if hasattr(K, "toarray") else K, dtype=float)
    size = norm1(K)
    eps = np.finfo(float).eps
    if size == 0 or np.linalg.svd(K, compute_uv=False)[-1] > K.shape[0] * eps * size:
        return None
    linear, quadratic = (norm1(np.asarray(X.toarray() if hasattr(X, "toarray") else X)) for X in (model.K1, model.K2))
    resolution = max(math.sqrt(eps * size / quadratic) if quadratic else 0.0,
                     eps * size / linear if linear else 0.0)
    return U0 if U - U0 <= _ROOT_RESOLUTIONS * resolution else None


#: A long train's spectra are checked densely (at the grid speeds around its onset) up to this
#: many first-order states; beyond it a dense solve of 4N x 4N costs more than the whole search.
DENSE_CHECK_STATES = 1000
