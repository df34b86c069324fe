"""A controller's order cut by square-root balanced truncation of its stable part.

The controller's state matrix is split by an ordered real Schur form and a
Sylvester equation into its stable part (eigenvalues with Re(s) below
-STABLE_RTOL times its size) and the rest, which is kept whole; the stable
part's Gramians are factored and balanced (Laub's square-root method; Moore,
IEEE TAC 26, 1981) and its states with the smallest Hankel singular values
dropped. The error of the reduced stable part is bounded by twice the sum of
the dropped Hankel singular values (Glover, Int. J. Control 39, 1984;
Enns, 1984): ||K - K_r||_inf <= 2 sum(dropped). numpy and scipy only (no
slycot).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InputError

__all__ = []

STABLE_RTOL = 1e-9   # an eigenvalue with Re(s) above -STABLE_RTOL * |A| counts as unstable and is kept
_HSV_RTOL = 1e-13    # Hankel singular values below this fraction of the largest carry no state


@dataclass(frozen=True)
class Reduced:
    """(A, B, C) of the reduced controller, the stable part's Hankel singular values and what was kept.

    stable: (A, B, C) of the full controller's stable part; stable_reduced
    that of the reduced one (their difference is K - K_r).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    hsv: np.ndarray
    unstable: int
    tail_bound: float
    stable: tuple[np.ndarray, np.ndarray, np.ndarray]
    stable_reduced: tuple[np.ndarray, np.ndarray, np.ndarray]


def _gramian_factor(gramian: np.ndarray) -> np.ndarray:
    """L with L L' = the Gramian (its negative rounding dropped)."""
    values, vectors = np.linalg.eigh(0.5 * (gramian + gramian.T))
    return vectors * np.sqrt(np.clip(values, 0.0, None))[None, :]


def split(A: np.ndarray, B: np.ndarray, C: np.ndarray):
    """((A_s, B_s, C_s), (A_u, B_u, C_u)): the stable part and the rest, A block-diagonalised."""
    n = A.shape[0]
    threshold = -STABLE_RTOL * max(1.0, float(np.linalg.norm(A, 1)))
    T, Z, k = scipy.linalg.schur(A, output="real", sort=lambda re, im: re < threshold)
    # T = [[T11, T12], [0, T22]]; X with T11 X - X T22 = -T12 takes the coupling out
    X = scipy.linalg.solve_sylvester(T[:k, :k], -T[k:, k:], -T[:k, k:]) if 0 < k < n else np.zeros((k, n - k))
    S = np.eye(n)
    S[:k, k:] = X
    S_inv = np.eye(n)
    S_inv[:k, k:] = -X
    B_t, C_t = S_inv @ Z.T @ B, C @ Z @ S
    return (T[:k, :k], B_t[:k], C_t[:, :k]), (T[k:, k:], B_t[k:], C_t[:, k:])


def balanced_truncation(A: np.ndarray, B: np.ndarray, C: np.ndarray, order: int, name: str = "order") -> Reduced:
    """The controller (A, B, C) cut to ``order`` states; its unstable part kept whole.

    At the full order the controller is returned as it is. ``name`` names
    the order in the error raised when it is below the unstable part's
    size, above the controller's, or above the states that can be balanced
    (those of nonzero Hankel singular value, and the unstable ones).
    """
    n = A.shape[0]
    (A_s, B_s, C_s), (A_u, B_u, C_u) = split(A, B, C)
    n_u = A_u.shape[0]
    if not max(n_u, 1) <= order <= n:
        raise InputError(f"{name} = {order!r} is out of range; allowed range: integers {max(n_u, 1)}..{n} (the "
                         f"controller has {n} states, {n_u} of them unstable and kept whole)")
    P = scipy.linalg.solve_continuous_lyapunov(A_s, -B_s @ B_s.T)
    Q = scipy.linalg.solve_continuous_lyapunov(A_s.T, -C_s.T @ C_s)
    L_p, L_q = _gramian_factor(P), _gramian_factor(Q)
    U, hsv, Vt = np.linalg.svd(L_q.T @ L_p)
    if order == n:
        return Reduced(A=A, B=B, C=C, hsv=hsv, unstable=n_u, tail_bound=0.0, stable=(A_s, B_s, C_s),
                       stable_reduced=(A_s, B_s, C_s))
    # states of (numerically) zero Hankel value are neither reached nor seen, and cannot be balanced
    carried = int(np.sum(hsv > _HSV_RTOL * max(float(hsv.max(initial=0.0)), np.finfo(float).tiny)))
    r = order - n_u
    if r > carried:
        raise InputError(f"{name} = {order!r} is out of range; allowed range: integers {max(n_u, 1)}..{n_u + carried} "
                         f"or {n} (the controller's stable part has {A_s.shape[0] - carried} states of zero Hankel "
                         "singular value, which cannot be balanced; the full order keeps the controller as it is)")
    scale = hsv[:r] ** -0.5
    T_r = L_p @ Vt[:r].T * scale[None, :]
    T_l = (U[:, :r] * scale[None, :]).T @ L_q.T
    A_r, B_r, C_r = T_l @ A_s @ T_r, T_l @ B_s, C_s @ T_r
    return Reduced(A=scipy.linalg.block_diag(A_r, A_u), B=np.vstack([B_r, B_u]), C=np.hstack([C_r, C_u]),
                   hsv=hsv, unstable=n_u, tail_bound=2.0 * float(np.sum(hsv[r:])),
                   stable=(A_s, B_s, C_s), stable_reduced=(A_r, B_r, C_r))
