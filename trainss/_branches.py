"""Roots of the infinite train's unit cell and their branches (private to trainss.waves).

For a batch of phase changes k, det D(omega, k) = 0 with
D = -omega^2 M + i omega C(k) + K(k) (the d x d Bloch blocks of
`trainss.model.bloch_blocks`) has 2 d roots omega.

- The paper's car (d = 2): det D is a quartic in s = i omega whose coefficients
  are the 2 x 2 determinant of the blocks; it is solved in closed form (Ferrari,
  one Newton step), vectorised, and any row whose roots fail Vieta's relations to
  1e-9 is solved again as the companion matrix's eigenvalue problem. Shapes are
  columns of adj D.
- Any other cell (a bogie car: a body with its frames, d = 3..7): the eigenvalues
  and eigenvectors of the 2d x 2d first-order matrix [[0, I], [-M^-1 K, -M^-1 C]],
  batched over k (`companion_roots` is the same matrix's eigenvalues alone); the
  left null vectors of D come from the inverse of the eigenvector matrix.

The group velocity is the eigenvector formula d omega/dk = -(w^T D_k v)/(w^T D_omega v)
with v and w^T the right and left null vectors of D.

Branches are followed from point to point (along k, or along the speed) by the
similarity of their eigenvectors (modal assurance criterion) less the relative
root distance: for d = 2 over the 24 permutations of the four roots, otherwise by
an optimal assignment (the one mode tracker's rule, `trainss.stability`).
`mode_order` names the paper car's pairs Mode 1 (translational) and Mode 2
(rotational) by their lateral kinetic-energy fraction; `pair_modes` pairs the
branches of any cell into modes (a forward and a backward branch of one
character) and orders them by frequency.

The supported names (used by `trainss.waves`): `Roots`, `solve_cells`, `cells_at`,
`follow`, `mode_order`, `lateral_fraction`, `energy_shares`, `pair_modes`, `gather`,
`reorder`; `companion_roots`, the unit cell's eigenvalues alone (also the predicted shifts of
`trainss._critical` and the second route of the Fig. 7 analysis).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .model import BlochBlocks

# points solved at a time: the complex temporaries of one block (some hundred of them) then stay in
# the processor's cache instead of streaming through memory, which is 1.4 times faster at 1e5 points
_CHUNK = 8192
_MIRROR_ATOL = 8 * np.finfo(float).eps * math.pi  # k and -k' pair up to this (rad), in `cells_at`


# ---- the unit cell --------------------------------------------------------------------------
def companion_roots(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The 2d omega of det(-omega^2 M + i omega C + K) = 0 by batched eigenvalues.

    With s = i omega the problem is s^2 M + s C + K = 0, linearised to the
    companion matrix [[0, I], [-M^-1 K, -M^-1 C]] of the state (Q, s Q).

    Parameters
    ----------
    M : ndarray, (d, d)
        The unit cell's mass block.
    C, K : ndarray, (n, d, d)
        Its damping and stiffness blocks at n points (phase changes k).

    Returns
    -------
    ndarray, (n, 2 d), complex
        omega (rad/s) at each point, in LAPACK's order.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._branches import companion_roots
    >>> omega = companion_roots(np.eye(2), np.zeros((1, 2, 2)), np.diag([1.0, 4.0])[None])
    >>> np.sort(omega.real.round(12)).tolist()
    [[-2.0, -1.0, 1.0, 2.0]]
    """
    return -1j * np.linalg.eigvals(_companion(M, C, K))


def _companion(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The first-order matrices [[0, I], [-M^-1 K, -M^-1 C]], stacked (n, 2d, 2d)."""
    n, d = K.shape[0], K.shape[-1]
    inv_m = np.linalg.inv(M)
    A = np.zeros((n, 2 * d, 2 * d), dtype=complex)
    A[:, :d, d:] = np.eye(d)
    A[:, d:, :d] = -inv_m @ K
    A[:, d:, d:] = -inv_m @ C
    return A


def _power(z: np.ndarray) -> np.ndarray:
    """|z|^2, real."""
    return z.real * z.real + z.imag * z.imag


def _cube_root(z: np.ndarray) -> np.ndarray:
    """Principal cube root, from |z| and arg z (three times faster than ``z ** (1/3)``)."""
    size, angle = np.cbrt(np.abs(z)), np.angle(z) * (1 / 3)
    root = np.empty_like(z)
    root.real, root.imag = size * np.cos(angle), size * np.sin(angle)
    return root


def _safe_divide(top, bottom) -> np.ndarray:
    """top / bottom, and 0 where bottom = 0."""
    bottom = np.asarray(bottom)
    out = np.zeros(np.broadcast_shapes(np.shape(top), bottom.shape), dtype=np.result_type(top, bottom))
    return np.divide(top, bottom, out=out, where=bottom != 0)


_CUBE_ROOTS_OF_UNITY = np.exp(2j * math.pi / 3 * np.arange(3))


def _cubic_largest_root(B, C, D) -> np.ndarray:
    """Largest-magnitude root of y^3 + B y^2 + C y + D (Cardano, then a Newton step).

    The coefficients broadcast (scalars or arrays); so do the quartic's below,
    since M, and in a dispersion sweep C, are the same at every k.
    """
    P = C - (1 / 3) * B * B
    Q = ((2 / 27) * B * B - (1 / 3) * C) * B + D
    disc = np.sqrt(0.25 * Q * Q + (1 / 27) * P * P * P)
    plus, minus = -0.5 * Q + disc, -0.5 * Q - disc
    u = _cube_root(np.where(_power(plus) >= _power(minus), plus, minus))
    # the roots u w - P/(3 u w) - B/3 over the cube roots of unity w (u = 0: the triple root -B/3)
    v = _safe_divide((1 / 3) * P, u)
    y0, y1, y2 = (u * w - v * w.conjugate() - (1 / 3) * B for w in _CUBE_ROOTS_OF_UNITY)
    size0, size1, size2 = _power(y0), _power(y1), _power(y2)
    y = np.where(size2 > np.maximum(size0, size1), y2, np.where(size1 > size0, y1, y0))
    slope = (3 * y + 2 * B) * y + C
    return y - _safe_divide(((y + B) * y + C) * y + D, slope)


def _quartic_roots(coeffs: tuple) -> np.ndarray:
    """Roots (n, 4) of c0 s^4 + c1 s^3 + ... + c4, by Ferrari's method and Newton polishing.

    ``coeffs`` holds (c0, ..., c4), scalars or arrays (n,) that broadcast.
    """
    c0, c1, c2, c3, c4 = coeffs
    lead = 1 / c0
    a, b, c, d = c1 * lead, c2 * lead, c3 * lead, c4 * lead
    aa = a * a
    p = b - 0.375 * aa
    q = c - 0.5 * a * b + 0.125 * aa * a
    r = d - 0.25 * a * c + 0.0625 * aa * b - (3 / 256) * aa * aa
    # t^4 + p t^2 + q t + r = (t^2 + p/2 + m)^2 - (sigma t - q/(2 sigma))^2 with sigma^2 = 2m,
    # m a root of the resolvent cubic; the largest one keeps sigma away from zero
    m = _cubic_largest_root(p, 0.25 * p * p - r, -0.125 * q * q)
    sigma = np.sqrt(2 * m)
    h = _safe_divide(q, sigma)
    half_d1, half_d2 = 0.5 * np.sqrt(-2 * (m + p + h)), 0.5 * np.sqrt(-2 * (m + p - h))
    # s = (+-sigma + d)/2 - a/4, written column by column
    s = np.empty(np.shape(m) + (4,), dtype=complex)
    for column, (centre, half_d) in enumerate(((0.5 * sigma - 0.25 * a, half_d1), (-0.5 * sigma - 0.25 * a, half_d2))):
        np.add(centre, half_d, out=s[:, 2 * column])
        np.subtract(centre, half_d, out=s[:, 2 * column + 1])
    # one Newton step on the original polynomial restores the digits the shifts cost
    c0, c1, c2, c3, c4 = (np.asarray(x)[..., None] for x in coeffs)
    slope = ((4 * c0 * s + 3 * c1) * s + 2 * c2) * s + c3
    value = (((c0 * s + c1) * s + c2) * s + c3) * s + c4
    return s - _safe_divide(value, slope)


def _is_complete_root_set(s: np.ndarray, coeffs: tuple, rtol: float = 1e-9) -> np.ndarray:
    """True where four roots reproduce the quartic's coefficients (Vieta), per row."""
    # written out over the four columns: reductions along a length-4 axis are slow
    # and in squared magnitudes (no square roots): |e| <= rtol S^j as |e|^2 <= rtol^2 (S^2)^j
    s0, s1, s2, s3 = (s[:, i] for i in range(4))
    size2 = np.maximum(np.maximum(_power(s0), _power(s1)), np.maximum(_power(s2), _power(s3)))
    e1 = (s0 + s1) + (s2 + s3)
    e2 = 0.5 * (e1 * e1 - ((s0 * s0 + s1 * s1) + (s2 * s2 + s3 * s3)))
    e4 = (s0 * s1) * (s2 * s3)
    lead, tol2 = 1 / coeffs[0], rtol * rtol
    size4 = size2 * size2
    return ((_power(e1 + coeffs[1] * lead) <= tol2 * size2)
            & (_power(e2 - coeffs[2] * lead) <= tol2 * size4)
            & (_power(e4 - coeffs[4] * lead) <= tol2 * (size4 * size4)))


def _roots(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The four omega of det(-omega^2 M + i omega C + K) = 0 for stacked K (n, 2, 2).

    ``C`` is one 2 x 2 matrix or one per row.

    det(s^2 M + s C + K) (s = i omega) is expanded into a quartic and solved in
    closed form, vectorised; rows whose roots do not reproduce the quartic's
    coefficients to 1e-9 (near multiple roots) are solved again through the
    companion matrix's eigenvalues.
    """
    m = [[M[i, j] for j in range(2)] for i in range(2)]
    c = [[C[..., i, j] for j in range(2)] for i in range(2)]
    k = [[K[:, i, j] for j in range(2)] for i in range(2)]
    # det of [[m s^2 + c s + k]] for a 2 x 2 matrix polynomial, highest power first
    coeffs = (m[0][0] * m[1][1] - m[0][1] * m[1][0],
              m[0][0] * c[1][1] + c[0][0] * m[1][1] - m[0][1] * c[1][0] - c[0][1] * m[1][0],
              (m[0][0] * k[1][1] + c[0][0] * c[1][1] + k[0][0] * m[1][1]
               - m[0][1] * k[1][0] - c[0][1] * c[1][0] - k[0][1] * m[1][0]),
              c[0][0] * k[1][1] + k[0][0] * c[1][1] - c[0][1] * k[1][0] - k[0][1] * c[1][0],
              k[0][0] * k[1][1] - k[0][1] * k[1][0])
    # the closed form may overflow for extreme coefficients (a speed of 1e28 m/s); such rows fail
    # the Vieta check and are solved again below
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        s = _quartic_roots(coeffs)
        bad = ~_is_complete_root_set(s, coeffs)
    omega = -1j * s
    if bad.any():
        omega[bad] = companion_roots(M, np.broadcast_to(C, K.shape)[bad], K[bad])
    return omega


def _shapes_and_slopes(M, C, K, dK_dk, dC_dk, omega):
    """Right null vectors of D(omega) at the roots (n, 4, 2), and d omega/dk (n, 4).

    The columns of adj(D) are right null vectors when det D = 0; the one of
    larger norm is the better conditioned (an exactly zero D, a double root
    with two independent shapes, takes (1, 0)). At a simple root adj(D) = v w^T
    with w the left null vector, so the eigenvector formula
    d omega/dk = -(w^T dD/dk v)/(w^T dD/d omega v) is
    -tr(adj D dD/dk)/tr(adj D dD/d omega), written out for 2 x 2 matrices,
    with dD/dk = dK/dk + i omega dC/dk (``dC_dk`` None: C does not depend on k).
    """
    minus_w2, iw = -(omega * omega), 1j * omega
    pairs = ((0, 0), (0, 1), (1, 0), (1, 1))
    # (M is diagonal in this model, and its zero entries are skipped)
    a, b, c, d = (K[:, i, j, None] + iw * C[..., i, j, None] + (minus_w2 * M[i, j] if M[i, j] else 0)
                  for i, j in pairs)
    first_power = _power(d) + _power(c)
    second_power = _power(b) + _power(a)
    first_col = first_power >= second_power
    right = np.empty(omega.shape + (2,), dtype=complex)
    np.negative(b, out=right[..., 0])
    np.copyto(right[..., 0], d, where=first_col)
    np.negative(c, out=right[..., 1])
    np.copyto(right[..., 1], a, where=~first_col)
    # a sum of squares is zero only when every term is
    right[np.where(first_col, first_power, second_power) == 0] = (1.0, 0.0)
    if dK_dk is None:
        return right, np.full_like(omega, np.nan)
    minus_2w = -2 * omega
    a_w, b_w, c_w, d_w = (1j * C[..., i, j, None] + (minus_2w * M[i, j] if M[i, j] else 0) for i, j in pairs)
    a_k, b_k, c_k, d_k = (dK_dk[:, i, j, None] if dC_dk is None else dK_dk[:, i, j, None] + iw * dC_dk[:, i, j, None]
                          for i, j in pairs)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (b_k * c + b * c_k - a_k * d - a * d_k) / (a_w * d + a * d_w - b_w * c - b * c_w)
    return right, slope


def _normalised_shapes(v: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Mode shapes (Y, A) scaled to unit kinetic-energy norm, the larger component real > 0."""
    power_y, power_a = _power(v[..., 0]), _power(v[..., 1])
    pivot = np.where(power_y >= power_a, v[..., 0], v[..., 1])
    # v / (norm pivot/|pivot|) = v conj(pivot) / (norm |pivot|), with one real reciprocal; v = 0 stays 0
    size = np.sqrt((M[0, 0] * power_y + M[1, 1] * power_a) * np.maximum(power_y, power_a))
    inverse = _safe_divide(1.0, size)
    return v * (pivot.conj() * inverse)[..., None]


def gather(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``np.take_along_axis(values, index, 1)`` for index (n, m) into values (n, m, ...).

    Gathers whole rows of the flattened array (much faster than the broadcast
    fancy indexing of `numpy.take_along_axis` for trailing axes).
    """
    n, m = values.shape[:2]
    rows = (index + m * np.arange(n)[:, None]).ravel()
    return np.take(values.reshape(m * n, -1), rows, axis=0).reshape(values.shape)


# ---- following branches ---------------------------------------------------------------------
_PERMUTATIONS = np.array(list(itertools.permutations(range(4))))
_PERMUTATION_SELECT = np.zeros((16, len(_PERMUTATIONS)))  # score of a permutation = sum of its 4 entries
for _p, _perm in enumerate(_PERMUTATIONS):
    _PERMUTATION_SELECT[4 * np.arange(4) + _perm, _p] = 1.0
# a step is taken as the sorted order only when that beats every other permutation by this much;
# the scores are sums of terms of order one, whose round-off is some 1e-15
_STEP_MARGIN = 1e-9


def _similarity(omega0: np.ndarray, shapes0: np.ndarray, omega1: np.ndarray, shapes1: np.ndarray,
                M: np.ndarray) -> np.ndarray:
    """MAC of roots (omega0, shapes0) with roots (omega1, shapes1), broadcast.

    ``shapes0`` and ``shapes1`` carry the shape (Y, A) in their last axis.
    The roots are compared as unit state vectors (u, e^{i arg s} u)/sqrt(2),
    u = M^(1/2) Q (shapes of unit kinetic-energy norm), s = i omega: the phase
    factor makes a forward and a backward wave of the same shape orthogonal,
    so the similarity also separates the two directions.
    """
    root_m = np.sqrt(np.diag(M))
    u0, u1 = root_m * shapes0, root_m * shapes1
    phase0, phase1 = (np.where(size > 0, 1j * w / np.where(size > 0, size, 1.0), 1.0)
                      for w, size in ((omega0, np.abs(omega0)), (omega1, np.abs(omega1))))
    overlap = u0[..., 0].conj() * u1[..., 0] + u0[..., 1].conj() * u1[..., 1]
    # |1 + conj(p) p'|^2 / 4 = (1 + Re(conj(p) p'))/2 for unit phases p, p'
    agreement = (1 + phase0.real * phase1.real + phase0.imag * phase1.imag) / 2
    return (overlap.real**2 + overlap.imag**2) * agreement


def _best_steps(omega0: np.ndarray, shapes0: np.ndarray, omega1: np.ndarray, shapes1: np.ndarray,
                M: np.ndarray) -> np.ndarray:
    """Permutations (m, 4) of largest similarity less relative root distance, from m points to the next."""
    size0, size1 = np.abs(omega0), np.abs(omega1)
    scale = np.maximum(size0.max(-1), size1.max(-1))[:, None, None]
    distance = np.abs(omega0[:, :, None] - omega1[:, None, :]) / np.where(scale > 0, scale, 1.0)
    similarity = _similarity(omega0[:, :, None], shapes0[:, :, None], omega1[:, None, :], shapes1[:, None, :], M)
    score = (similarity - distance).reshape(-1, 16) @ _PERMUTATION_SELECT  # (m, 24)
    return _PERMUTATIONS[np.argmax(score, axis=1)]


def _compose(later: np.ndarray, earlier: np.ndarray) -> np.ndarray:
    """Stacked permutations (m, 4): apply ``earlier``, then ``later``."""
    return np.take_along_axis(later, earlier, 1)


def follow(omega: np.ndarray, shapes: np.ndarray, M: np.ndarray, *, general: bool = False) -> np.ndarray:
    """Index array (n, m) that reorders the roots of every point into continuous branches.

    A cell of more than two coordinates, or any with ``general``, is followed
    by `_follow_assigned`. For the paper's car (four roots), consecutive
    points are matched by the permutation of largest eigenvector
    similarity (modal assurance criterion) less the relative root distance;
    the step permutations are then composed by a vectorised prefix scan.

    Only the steps where that permutation is in doubt are scored in full: the
    roots of every point are sorted by Re(omega), and where the sorted order's
    score beats a bound on every other permutation's (similarities are at most
    1, and a permutation that moves roots moves at least two, each to a root
    no nearer than the roots' separation less the step) by `_STEP_MARGIN`, it
    is the best permutation; the rest, usually a handful of steps near
    crossings and coalescences, are scored in full.
    """
    n, m = omega.shape
    if n == 1:
        return np.arange(m)[None]
    if general or M.shape != (2, 2):
        return _follow_assigned(omega, shapes, M)
    order, doubtful = np.empty((n, 4), dtype=np.intp), np.empty(n - 1, dtype=bool)
    for start in range(0, n - 1, _CHUNK):
        rows = slice(start, min(start + _CHUNK, n - 1) + 1)
        order[rows], doubtful[rows.start:rows.stop - 1] = _sorted_steps(omega[rows], shapes[rows], M)
    doubtful = np.flatnonzero(doubtful)
    # the doubtful steps are scored on the roots as solved, then written between sorted orders
    step = _best_steps(omega[doubtful], shapes[doubtful], omega[doubtful + 1], shapes[doubtful + 1], M)
    prefix = _compose(np.argsort(order[doubtful + 1], axis=1), _compose(step, order[doubtful]))
    width = 1
    while width < len(prefix):  # Hillis-Steele scan: prefix[i] = step_i o ... o step_0
        prefix = np.concatenate([prefix[:width], _compose(prefix[width:], prefix[:-width])])
        width *= 2
    # between doubtful steps the sorted order is kept
    passed = np.zeros(n, dtype=int)
    passed[doubtful + 1] = 1
    sorted_index = np.concatenate([np.arange(4)[None], prefix])[np.cumsum(passed)]
    # branches are labelled by the roots' order as solved at the first point
    return gather(order, sorted_index[:, np.argsort(order[0])])


def _sorted_steps(omega: np.ndarray, shapes: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Order of each point's roots by Re(omega) (n, 4), and whether each step to the next is in doubt (n - 1,).

    A step is certain when keeping the sorted order beats the bound on every
    other permutation's score by `_STEP_MARGIN` (see `follow`).
    """
    order = np.argsort(omega.real, axis=1, kind="stable")
    sorted_omega, sorted_shapes = gather(omega, order), gather(shapes, order)
    # (reductions along the length-4 axis are written out over its columns: numpy is slow at them)
    size = np.abs(sorted_omega)
    largest = np.maximum(np.maximum(size[:, 0], size[:, 1]), np.maximum(size[:, 2], size[:, 3]))
    scale = np.maximum(largest[:-1], largest[1:])
    inverse_scale = 1 / np.where(scale > 0, scale, 1.0)
    stay = np.abs(sorted_omega[1:] - sorted_omega[:-1]) * inverse_scale[:, None]
    re, im = sorted_omega.real[:-1], sorted_omega.imag[:-1]
    separation = math.inf
    for i, j in itertools.combinations(range(4), 2):
        separation = np.minimum(separation, (re[:, i] - re[:, j])**2 + (im[:, i] - im[:, j])**2)
    nearest = np.maximum(np.sqrt(separation) * inverse_scale
                         - np.maximum(np.maximum(stay[:, 0], stay[:, 1]), np.maximum(stay[:, 2], stay[:, 3])), 0)
    # the similarity of each root with the same one at the next point, in real arithmetic (a zero
    # root gives nan, and its step is scored in full)
    y, a = sorted_shapes[..., 0], sorted_shapes[..., 1]
    overlap = M[0, 0] * (y[:-1].conj() * y[1:]) + M[1, 1] * (a[:-1].conj() * a[1:])
    with np.errstate(divide="ignore", invalid="ignore"):
        agreement = 0.5 + 0.5 * (sorted_omega.real[:-1] * sorted_omega.real[1:] + sorted_omega.imag[:-1]
                                 * sorted_omega.imag[1:]) / (size[:-1] * size[1:])
    kept = _power(overlap) * agreement - stay
    kept = (kept[:, 0] + kept[:, 1]) + (kept[:, 2] + kept[:, 3])
    return order, ~(kept - (4 - 2 * nearest) > _STEP_MARGIN)


def _follow_assigned(omega: np.ndarray, shapes: np.ndarray, M: np.ndarray) -> np.ndarray:
    """`follow` for any number of roots: an optimal assignment at every step.

    The score of root a at one point against root b at the next is their
    similarity (`_similarity`'s, in the M inner product, shapes of unit
    kinetic-energy norm) less their relative distance; where every root's best
    partner is a different one that is the assignment, elsewhere
    `scipy.optimize.linear_sum_assignment` finds it.
    """
    n, m = omega.shape
    overlap = np.einsum("nai,ij,nbj->nab", shapes[:-1].conj(), M, shapes[1:], optimize=True)
    size = np.abs(omega)
    phase = np.where(size > 0, 1j * omega / np.where(size > 0, size, 1.0), 1.0)
    agreement = 0.5 * (1 + (phase[:-1, :, None].conj() * phase[1:, None, :]).real)
    scale = np.maximum(size[:-1].max(-1), size[1:].max(-1))[:, None, None]
    distance = np.abs(omega[:-1, :, None] - omega[1:, None, :]) / np.where(scale > 0, scale, 1.0)
    score = _power(overlap) * agreement - distance
    step = np.argmax(score, axis=2)
    for i in np.flatnonzero(np.any(np.sort(step, axis=1) != np.arange(m), axis=1)):
        rows, cols = scipy.optimize.linear_sum_assignment(score[i], maximize=True)
        step[i, rows] = cols
    index = np.empty((n, m), dtype=np.intp)
    index[0] = np.arange(m)
    for j in range(n - 1):
        index[j + 1] = step[j, index[j]]
    return index


def energy_shares(shapes: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Each coordinate's share Re(conj(Q_i) (M Q)_i) of the kinetic energy, shape (..., d).

    The shares of a shape of unit kinetic-energy norm add up to 1; with a
    diagonal M they are M_ii |Q_i|^2 (the paper car's `lateral_fraction` is
    the first). An added mass that couples two coordinates (the fluid's, on a
    bogie car's y and phi) splits its part between them.
    """
    return (shapes.conj() * (shapes @ M.T)).real


def pair_modes(omega: np.ndarray, shares: np.ndarray, at_first: bool) -> np.ndarray:
    """Order (m,) of followed branches of any cell: the modes' pairs, lowest frequency first.

    ``shares`` (n, m, d) are the branches' kinetic-energy shares
    (`energy_shares`). The m/2 branches of largest Re(omega) (averaged along
    the curves, or at the first point when ``at_first``) are the forward
    waves; each is paired with the backward branch nearest to it in character
    (the distance of the shares plus the relative distance of |Re omega|) by an
    optimal assignment, and the pairs are numbered by the forward branch's
    Re(omega), ascending. In each pair the forward branch comes first.
    """
    m = omega.shape[1]
    centre = omega.real[0] if at_first else omega.real.mean(0)
    character = shares[0] if at_first else shares.mean(0)
    by_centre = np.argsort(-centre, kind="stable")
    forward, backward = by_centre[:m // 2], by_centre[m // 2:]
    size = max(float(np.abs(centre).max()), 1e-300)
    cost = (np.abs(character[forward][:, None] - character[backward][None]).sum(-1)
            + np.abs(np.abs(centre[forward])[:, None] - np.abs(centre[backward])[None]) / size)
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    partner = backward[cols[np.argsort(rows)]]
    ascending = np.argsort(centre[forward], kind="stable")
    return np.stack([forward[ascending], partner[ascending]], axis=1).ravel()


def lateral_fraction(shapes: np.ndarray, M: np.ndarray) -> np.ndarray:
    """The lateral share M_yy |Y|^2 of the kinetic energy of shapes of unit kinetic-energy norm."""
    return M[0, 0] * _power(shapes[..., 0])


def mode_order(omega: np.ndarray, fraction: np.ndarray, at_first: bool) -> np.ndarray:
    """Order of the followed branches: Mode 1 pair, then Mode 2, each by Re(omega) at the first point.

    ``fraction`` (n, 4) is each branch's lateral kinetic-energy fraction; Mode 1
    is the pair of larger fraction, averaged along the curves, or at the first
    point only when ``at_first``.
    """
    translational = fraction[0] if at_first else fraction.mean(0)
    by_mode = np.argsort(-translational, kind="stable")
    pairs = [by_mode[:2], by_mode[2:]]
    return np.concatenate([pair[np.argsort(-omega[0, pair].real, kind="stable")] for pair in pairs])


@dataclass(frozen=True, eq=False)
class Roots:
    omega: np.ndarray  # (n, 2d)
    shapes: np.ndarray  # (n, 2d, d)
    domega_dk: np.ndarray  # (n, 2d), rad/s per rad


# an eigenvector formula whose denominator w^T D_omega v is below this fraction of |w| |v| |D_omega|
# is at (or within round-off of) a multiple root: its slope is left to `trainss.waves`' differences
_MULTIPLE_ROOT = 1e-8


def _eigen_cells(M, C, K, dK_dk=None, dC_dk=None) -> Roots:
    """`solve_cells` for a cell of any size: eigenvalues and eigenvectors of the companion matrices.

    The right eigenvectors' upper halves are the shapes Q; the rows of the
    inverse eigenvector matrix are the left eigenvectors (y_1, y_2), and
    y_2 M^-1 is the left null vector of D (y_2 M^-1 (s^2 M + s C + K) = 0).
    """
    d = K.shape[-1]
    C = np.broadcast_to(C, K.shape)
    A = _companion(M, C, K)
    s, vectors = np.linalg.eig(A)
    omega = -1j * s
    right = np.swapaxes(vectors[:, :d, :], 1, 2)  # (n, 2d, d): the shape of each root
    try:
        inverse = np.linalg.inv(vectors)
    except np.linalg.LinAlgError:  # an exactly defective point (a free train's rigid modes)
        inverse = np.linalg.pinv(vectors)
    left = inverse[:, :, d:] @ np.linalg.inv(M)
    if dK_dk is None:
        return Roots(omega=omega, shapes=_unit_energy(right, M), domega_dk=np.full_like(omega, np.nan))
    w = omega[..., None]
    d_omega = -2 * w * (right @ M.T) + 1j * np.einsum("nij,nrj->nri", C, right)
    d_k = np.einsum("nij,nrj->nri", dK_dk, right)
    if dC_dk is not None:
        d_k = d_k + 1j * w * np.einsum("nij,nrj->nri", dC_dk, right)
    # (at a defective point the left vectors are huge: their products may overflow, and the slope is nan)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        bottom = np.einsum("nri,nri->nr", left, d_omega)
        size = (np.sqrt(_power(left).sum(-1) * _power(right).sum(-1))
                * (2 * np.abs(omega) * np.linalg.norm(M) + np.sqrt(_power(C).sum(axis=(1, 2)))[:, None]))
        slope = np.where(np.abs(bottom) > _MULTIPLE_ROOT * size, -np.einsum("nri,nri->nr", left, d_k) / bottom,
                         np.nan)
    return Roots(omega=omega, shapes=_unit_energy(right, M), domega_dk=slope)


def _unit_energy(v: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Shapes of any cell scaled to unit kinetic-energy norm, the component of most energy real > 0."""
    energy = np.einsum("...i,...i->...", v.conj(), v @ M.T).real
    pivot = np.take_along_axis(v, np.argmax(_power(v) * np.diag(M), axis=-1)[..., None], -1)[..., 0]
    scale = _safe_divide(pivot.conj(), np.abs(pivot) * np.sqrt(energy))
    return v * scale[..., None]


def solve_cells(M, C, K, dK_dk=None, dC_dk=None, *, general: bool = False) -> Roots:
    """Roots, shapes and d omega/dk (complex) for stacked K (and C).

    The paper's 2 x 2 cell is solved in closed form (the quartic), any other
    cell, or this one with ``general``, through the companion matrices.
    """
    if general or M.shape != (2, 2):
        return _eigen_cells(M, C, K, dK_dk, dC_dk)
    omega = _roots(M, C, K)
    right, slope = _shapes_and_slopes(M, C, K, dK_dk, dC_dk, omega)
    return Roots(omega=omega, shapes=_normalised_shapes(right, M), domega_dk=slope)


def cells_at(blocks: BlochBlocks, k: np.ndarray, *, general: bool = False) -> Roots:
    """Roots, shapes and d omega/dk at real k, in blocks of `_CHUNK` points.

    The blocks are real, so D(-conj(omega), -k) = conj(D(omega, k)): the roots
    at -k are -conj of those at k, with shapes conj(Q) and slopes
    conj(d omega/dk). A grid whose i-th points from either end are k and -k,
    as ``numpy.linspace(-pi, pi, n)``, is therefore solved on its second half
    and mirrored. Its pairs need only agree to `_MIRROR_ATOL` (a few ulp): a
    shift of k that small moves the roots less than their own round-off.
    ``general`` solves a 2 x 2 cell through its companion matrices too
    (`solve_cells`).
    """
    n = k.size
    half = n // 2
    if half and np.all(np.abs(k[:half] + k[:n - half - 1:-1]) <= _MIRROR_ATOL):
        upper = cells_at(blocks, k[half:], general=general)
        partners = slice(n - 2 * half, None)  # of k[i], i < half: k[n - 1 - i], in reverse order
        return Roots(np.concatenate([-upper.omega[partners][::-1].conj(), upper.omega]),
                      np.concatenate([upper.shapes[partners][::-1].conj(), upper.shapes]),
                      np.concatenate([upper.domega_dk[partners][::-1].conj(), upper.domega_dk]))
    d = blocks.size
    # a 2d x 2d eigenproblem per point holds (2d)^2 complex entries and its eigenvectors
    chunk = _CHUNK if d == 2 and not general else max(64, _CHUNK * 4 // (d * d))
    if n <= chunk:
        return _cells_in_cache(blocks, k, general)
    roots = Roots(np.empty((n, 2 * d), dtype=complex), np.empty((n, 2 * d, d), dtype=complex),
                   np.empty((n, 2 * d), dtype=complex))
    for start in range(0, n, chunk):
        part = _cells_in_cache(blocks, k[start:start + chunk], general)
        for name in ("omega", "shapes", "domega_dk"):
            getattr(roots, name)[start:start + chunk] = getattr(part, name)
    return roots


def _cells_in_cache(blocks: BlochBlocks, k: np.ndarray, general: bool) -> Roots:
    K, dK_dk = blocks.stiffness(k, with_slope=True)
    if not blocks.has_coupled_damping:
        return solve_cells(blocks.M, blocks.C, K, dK_dk, general=general)
    C, dC_dk = blocks.damping(k, with_slope=True)
    return solve_cells(blocks.M, C, K, dK_dk, dC_dk, general=general)


def reorder(roots: Roots, index: np.ndarray) -> Roots:
    index = np.broadcast_to(index, roots.omega.shape)
    return Roots(gather(roots.omega, index), gather(roots.shapes, index), gather(roots.domega_dk, index))
