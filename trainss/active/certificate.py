"""Stability of the scheduled loop between speeds, certified: no eigenvalue crossing can be missed.

On each piece [a, b] of the range where the rule is one formula (between
schedule or table speeds, either side of a nearest-rule switch or of the
design model's lowest speed) the closed loop's matrix is written as
X(U) = sum_k c_k T_k(tau) + e(U), tau = (2 U - a - b) / (b - a), the
Chebyshev interpolant of degree N plus a bounded error |e| <= E entrywise:

- continuous loop: X is a polynomial in U of degree at most 4 (the train's
  A(U) quadratic, the gains linear, products of them), so N = 4 interpolates
  it exactly (E = 0; a sixth speed checks the degree);
- sampled loop: X holds exp(M(U) t) (M = [[A, B], [0, 0]], t <= h) whose
  Taylor series truncated after K terms is a polynomial of degree 2K in U
  (4K + 1 with the delay's split period and the controller's linear table),
  and the rest is below r^(K+1) / (K+1)! / (1 - r / (K+2)) for r >= h ||M(U)||
  on the piece; interpolating at N + 1 >= that degree + 1 Chebyshev points
  reproduces the polynomial, so the error is the truncation's bound (in the
  plant's rows, and times |C_k| where the hold feeds the commands) times
  1 + Lebesgue's constant 2/pi ln(N + 1) + 1.

At a speed U of the piece, X(U) = V Lambda V^-1 (W the computed inverse of
V). For U' in [U, U + delta], W X(U') V = F + W (X(U') - X(U)) V, whose
entries off Lambda are bounded by R = |F - Lambda| +
sum_k |T_k(tau') - T_k(tau)| |W c_k V| + 2 |W| E |V| (E the entrywise error
bound; for a sampled loop in the coordinates of a diagonal balancing of X),
each term inflated for W being V^-1 only to rounding: X(U') is similar to
(I + E)^-1 W X(U') V, E = W V - I, and |(I + E)^-1 M| is bounded by a
Neumann series in |E| (a basis with ||E||_inf >= 1/2 proves nothing).
For any positive d, every eigenvalue of X(U') lies in a Gershgorin disc of
D^-1 W X(U') V D: centre lambda_i, radius (R d)_i / d_i. With m_i the margin
of lambda_i (-Re lambda_i, or 1 - |lambda_i| sampled), all discs lie in the
stable region when R d < M d, and such a d exists if and only if
rho(M^-1 R) < 1 (Perron-Frobenius). So that test is a proof, not a sample,
that no eigenvalue of the loop at any speed of [U, U + delta] is unstable, up
to the rounding of the products that form F and E. The march takes the
largest delta that passes, halved from twice the last certified step (or
from the piece's end), and reports where none does. The bound only grows with
delta, so a node that fails at delta = 0 (its eigenvectors too ill-conditioned
for the rounding of W X V to be bounded below its margins, though every
eigenvalue decays) fails at once, and is reported as such: a finer schedule
gives the same basis there. The pieces are marched on threads (each its own
eigen-solves), and a piece whose matrix is bit for bit that of a piece an
earlier certificate marched (a schedule refined elsewhere) keeps its outcome.
"""

from __future__ import annotations

import hashlib
import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numpy.polynomial import chebyshev

from .._threads import thread_map
from ..errors import RunError
from .loops import delay_split
from .schedule import Schedule, table_speeds

__all__ = ["Certificate"]

_CONTINUOUS_DEGREE = 4
_FIT_RTOL = 1e-7
_TAYLOR_RTOL = 1e-22  # far below the rounding of X itself: the series then adds nothing to the bound
_MIN_STEP = 1e-6   # m/s: below it an interval is reported as not certified
_MAX_NODES = 20000
_FAST_RANGE = (0.2, 0.8)  # the sampled loop's fast cluster is split off in the widest gap of |z| here
_CIRCLE_POINTS = 512
_POWER_STEPS = 8
_INVERSE_LIMIT = 0.5  # the largest row sum of |Ti Tr - I| a node's basis may have


@dataclass(frozen=True)
class Certificate:
    """Where the scheduled loop is proved stable.

    Attributes
    ----------
    range_mps : tuple of float
        The range marched over, m/s.
    certified : bool
        True when every speed of the range is covered by a passed test.
    nodes : int
        Eigen-solves the march took (a piece kept from an earlier
        certificate counts those it took there).
    failed_mps : list of tuple
        Intervals that could not be certified (empty when ``certified``).
    smallest_step_mps : float
        The shortest certified interval.
    ill_conditioned_mps : list of tuple
        Those of ``failed_mps`` that start at a speed where the loop's
        eigenvectors are too ill-conditioned for the test at any step (every
        eigenvalue decaying there), or could not be formed: a finer schedule
        does not help there.
    outcomes : dict
        Each marched piece's outcome (failed intervals, those failed for
        the basis, eigen-solves, smallest step) by the fingerprint of its
        matrix: a later `certify` of a refined schedule keeps those of
        unchanged pieces.

    Examples
    --------
    >>> from trainss.active.certificate import Certificate
    >>> Certificate((0.0, 400.0), True, 120, [], 0.2).to_dict()["certified"]
    True
    """

    range_mps: tuple[float, float]
    certified: bool
    nodes: int
    failed_mps: list
    smallest_step_mps: float
    ill_conditioned_mps: list = field(default_factory=list)
    # each marched piece's outcome by the fingerprint of its matrix, for a later certificate to reuse
    outcomes: dict = field(default_factory=dict, repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready summary.

        Examples
        --------
        >>> from trainss.active.certificate import Certificate
        >>> Certificate((0.0, 400.0), False, 9, [(390.0, 400.0)], 0.2).to_dict()["failed_mps"]
        [[390.0, 400.0]]
        """
        return {"range_mps": list(self.range_mps), "certified": self.certified, "nodes": self.nodes,
                "failed_mps": [list(f) for f in self.failed_mps], "smallest_step_mps": self.smallest_step_mps,
                "ill_conditioned_mps": [list(f) for f in self.ill_conditioned_mps]}


def _pieces(schedule: Schedule, lo: float, hi: float) -> np.ndarray:
    """Speeds where the loop's matrix changes formula."""
    speeds = [lo, hi, schedule.setting.lowest]
    if schedule.rule == "nearest":
        s = schedule.speeds_mps
        speeds += list(0.5 * (s[:-1] + s[1:]))
    elif schedule.rule == "linear":
        speeds += list(table_speeds(schedule) if schedule.tabulated else schedule.speeds_mps)
    return np.unique(np.clip(np.array(speeds, dtype=float), lo, hi))


def _taylor(schedule: Schedule, a: float, b: float, near: float) -> tuple[int, np.ndarray]:
    """(degree in U of the truncated series, entrywise bound of the rest) for a sampled piece."""
    coefficients = schedule.setting.loop_plant_polynomial.coefficients
    top = max(abs(a), abs(b))
    norm = sum(top**k * (np.linalg.norm(coefficients["A"][k], 2) + np.linalg.norm(coefficients["B_u"][k], 2))
               for k in range(3))
    hardware, dt = schedule.setting.hardware, schedule.setting.hardware.dt
    assert dt is not None  # a sampled piece
    r = dt * norm
    d, frac = delay_split(hardware.delay_s, dt)
    K = 1
    while r ** (K + 1) / math.factorial(K + 1) / max(1 - r / (K + 2), 1e-300) > _TAYLOR_RTOL:
        K += 1
        if K > 60:
            raise RunError(f"the sampled plant's dt ||M|| = {r:.3g} is too large for the certificate's series")
    rest = r ** (K + 1) / math.factorial(K + 1) / (1 - r / (K + 2))
    # Phi = exp(A (h - tau')) exp(A tau') and the hold integrals: each factor within rest of its series
    # and below exp(r), so each entry of the plant's blocks within 3 exp(2 r) rest
    eps = 3 * math.exp(2 * r) * rest
    n = coefficients["A"].shape[1]
    m = coefficients["B_u"].shape[2]
    stored = d + (1 if frac > 0 else 0)
    n_d = n + stored * m
    C_k = np.maximum(np.abs(schedule.controller_matrices(a, hold=True, near=near)[2]),
                     np.abs(schedule.controller_matrices(b, hold=True, near=near)[2]))
    size = n_d + C_k.shape[1]
    bound = np.zeros((size, size))
    bound[:n, :n_d] = eps                       # exp(A h) and the hold integrals in the plant's rows
    bound[:n, n_d:] = eps * np.sum(C_k, axis=0)[None, :] if d == 0 else 0.0   # Gamma C_k with Gamma in them
    degree = (4 * K + 1) if frac > 0 else (2 * K + 1)
    return degree, bound


class _Piece:
    """X on [a, b] as its Chebyshev interpolant plus an entrywise error bound, in balanced coordinates."""

    def __init__(self, schedule: Schedule, a: float, b: float):
        self.a, self.b = a, b
        self.schedule = schedule
        sampled = schedule.dt is not None
        middle = schedule.loop_matrix(0.5 * (a + b), hold=True, near=0.5 * (a + b))
        # a sampled loop's matrix is balanced by a diagonal similarity (its plant rows hold exp(A h) near I,
        # its controller rows gains in SI): the bounds in its eigenbasis are tighter; a continuous loop's are not
        self.scaling = (scipy.linalg.matrix_balance(middle, permute=False, separate=True)[1][0] if sampled
                        else np.ones(middle.shape[0]))
        taylor = _taylor(schedule, a, b, 0.5 * (a + b)) if sampled else None   # (degree, error bound)
        degree = _CONTINUOUS_DEGREE if taylor is None else taylor[0]
        nodes = np.cos(np.pi * np.arange(degree + 1) / degree)
        values = np.stack([self.matrix(self.speed(t)) for t in nodes])
        shape = values.shape[1:]
        self.coefficients = chebyshev.chebfit(nodes, values.reshape(degree + 1, -1), degree).reshape((degree + 1,)
                                                                                                    + shape)
        digest = hashlib.sha1(self.coefficients.tobytes())
        if taylor is not None:  # sampled
            lebesgue = 2 / math.pi * math.log(degree + 1) + 1
            self.error = (1 + lebesgue) * taylor[1] * self.scaling[None, :] / self.scaling[:, None]
            digest.update(self.error.tobytes())
        else:
            self.error = None
            probe = 0.37
            direct = self.matrix(self.speed(probe))
            fitted = chebyshev.chebval(probe, self.coefficients)
            scale = np.max(np.abs(direct))
            if np.max(np.abs(direct - fitted)) > _FIT_RTOL * scale:
                raise RunError(f"the closed loop's matrix is not a polynomial of degree <= {_CONTINUOUS_DEGREE} in "
                               f"U on [{a:g}, {b:g}] m/s (a sixth speed differs by "
                               f"{np.max(np.abs(direct - fitted)) / scale:.1e}): the certificate does not hold")
        self.fingerprint = (a, b, digest.hexdigest())

    def matrix(self, U: float) -> np.ndarray:
        """X(U) by the piece's own formula (at a nearest-rule switch, the piece's design), balanced."""
        X = self.schedule.loop_matrix(U, hold=True, near=0.5 * (self.a + self.b))
        return X * self.scaling[None, :] / self.scaling[:, None]

    def speed(self, tau: float) -> float:
        # the ends exactly: a rounded end would be read by the next piece's formula
        if abs(tau) == 1.0:
            return self.b if tau > 0 else self.a
        return 0.5 * (self.a + self.b) + 0.5 * (self.b - self.a) * tau

    def tau(self, U: float) -> float:
        return float(np.clip((2 * U - self.a - self.b) / (self.b - self.a), -1.0, 1.0))


class _Node:
    """X(U) in a basis that splits off the sampled loop's fast cluster (|z| < FAST_RADIUS) as one
    Schur block and diagonalises the rest, and the piece's coefficients transformed into it.

    A cluster of eigenvalues near z = 0 (near-deadbeat observer modes) is close to defective: its
    eigenvectors are ill-conditioned, but as a block it needs only that no eigenvalue of the
    perturbed block leaves the unit disc: by the block Gershgorin theorem (Feingold and Varga,
    Pacific J. Math. 12, 1962) that holds when min_{|z| = 1} sigma_min(T11 - z I), less the block's
    own perturbation, exceeds the norm of its couplings.
    """

    def __init__(self, piece: _Piece, U: float, sampled: bool):
        X = piece.matrix(U)
        self.ok = False
        eigenvalues = np.linalg.eigvals(X) if sampled else np.zeros(0)
        radius = _split_radius(eigenvalues) if sampled else 0.0
        fast = lambda z: abs(z) < radius  # noqa: E731
        n = X.shape[0]
        try:
            if np.any(np.abs(eigenvalues) < radius):
                # scipy-stubs types a callable sort as (re, im) -> bool; for output="complex" SciPy calls it
                # with the one complex eigenvalue (scipy.linalg.schur's docs)
                T, Z, k = scipy.linalg.schur(X.astype(complex), output="complex",  # type: ignore[call-overload]
                                             sort=fast)
                T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
                Y = scipy.linalg.solve_sylvester(T11, -T22, -T12) if k else np.zeros((0, T22.shape[0]))
                _values, V2 = np.linalg.eig(T22)
                W2 = np.linalg.inv(V2)
                # X = Tr diag(T11, Lambda) Tr^-1, Tr = Z [[I, Y], [0, I]] diag(I, V2)
                right = np.zeros((n, n), dtype=complex)
                right[:k, :k] = np.eye(k)
                right[:k, k:] = Y @ V2
                right[k:, k:] = V2
                left = np.zeros((n, n), dtype=complex)
                left[:k, :k] = np.eye(k)
                left[:k, k:] = -Y
                left[k:, k:] = W2
                Tr, Ti = Z @ right, left @ Z.conj().T
            else:
                # no fast cluster: X's own eigenvectors diagonalise it (a third of the Schur route's time; the
                # couplings below bound whatever the basis leaves off the diagonal, so any basis proves)
                k = 0
                _values, Tr = np.linalg.eig(X)
                Ti = np.linalg.inv(Tr)
        except (np.linalg.LinAlgError, ValueError):
            return
        if not (np.all(np.isfinite(Tr)) and np.all(np.isfinite(Ti))):
            return
        # Ti is Tr^-1 only to the inversion's rounding, E = Ti Tr - I: the loop is similar to
        # G = (I + E)^-1 Ti X Tr, and |(I + E)^-1 M| <= (I - |E|)^-1 |M| <= M + r colmax(M) / (1 - e) for
        # r the row sums of |E| and e their largest (a Neumann series); a basis with e >= 1/2 proves nothing
        inverse_error = np.abs(Ti @ Tr - np.eye(n))
        self.rows = np.sum(inverse_error, axis=1)
        self.spread = float(np.max(self.rows))
        if not self.spread < _INVERSE_LIMIT:
            return
        self.ok = True
        self.k = k
        F = Ti @ X @ Tr
        self.centres = np.diag(F)[k:].copy()
        self.margins = (1.0 - np.abs(self.centres)) if sampled else -self.centres.real
        off = np.abs(F)
        off[k:, k:][np.diag_indices(n - k)] = 0.0
        off[:k, :k] = 0.0
        # the decomposition's rounding and couplings, and G - F = -(I + E)^-1 E F
        self.coupling = off + self._inflated(inverse_error @ np.abs(F))
        self.block = F[:k, :k]
        if k:
            circle = np.exp(2j * np.pi * np.arange(_CIRCLE_POINTS) / _CIRCLE_POINTS)
            shifted = self.block[None] - circle[:, None, None] * np.eye(k)[None]
            smallest = float(np.min(np.linalg.svd(shifted, compute_uv=False)[:, -1]))
            # sigma_min(T11 - z I) is 1-Lipschitz in z: between samples it falls by at most half a chord
            self.gap = smallest - math.sin(math.pi / _CIRCLE_POINTS)
        self.piece, self.tau = piece, piece.tau(U)
        # |Ti c_k Tr| for k >= 1; X(U') - X(U) = sum_k c_k (T_k(tau') - T_k(tau)) + (the fit's error twice)
        self.terms = np.array([self._inflated(np.abs(Ti @ c @ Tr)) for c in piece.coefficients[1:]])
        self.error = (self._inflated(2 * np.abs(Ti) @ piece.error @ np.abs(Tr)) if piece.error is not None
                      else np.zeros((n, n)))
        self.degrees = np.arange(1, piece.coefficients.shape[0])

    def _inflated(self, M: np.ndarray) -> np.ndarray:
        """An entrywise bound on (I + E)^-1 M's modulus from that of M (nonnegative)."""
        return M + np.outer(self.rows, np.max(M, axis=0)) / (1.0 - self.spread)

    def perturbation(self, U: float) -> np.ndarray:
        """Entrywise bound on the couplings and perturbation at U, in the node's basis."""
        t0, t1 = self.tau, self.piece.tau(U)
        # T_k(cos theta) = cos(k theta)
        change = np.abs(np.cos(self.degrees * math.acos(t1)) - np.cos(self.degrees * math.acos(t0)))
        return self.coupling + self.error + np.tensordot(change, self.terms, axes=1)

    def passes(self, U: float) -> bool:
        """The scaled Gershgorin test: margins m > 0 and rho(M^-1 R) < 1 for the couplings R (below)."""
        P = self.perturbation(U)
        k = self.k
        margins = self.margins
        R = P[k:, k:]
        if k:
            own = np.linalg.norm(P[:k, :k], 2)
            margins = np.concatenate([[self.gap - own], margins])
            R = np.block([[np.zeros((1, 1)), np.linalg.norm(P[:k, k:], axis=0)[None, :]],
                          [np.linalg.norm(P[k:, :k], axis=1)[:, None], R]])
        if not np.all(margins > 0):
            return False
        return _below_one(R / margins[:, None])


def _split_radius(eigenvalues: np.ndarray) -> float:
    """A radius between 0.2 and 0.8 in the widest gap of the moduli: the fast cluster inside, well apart."""
    moduli = np.sort(np.abs(eigenvalues))
    inside = moduli[(moduli > _FAST_RANGE[0]) & (moduli < _FAST_RANGE[1])]
    edges = np.concatenate([[_FAST_RANGE[0]], inside, [_FAST_RANGE[1]]])
    widest = int(np.argmax(np.diff(edges)))
    return float(0.5 * (edges[widest] + edges[widest + 1]))


def _below_one(R: np.ndarray) -> bool:
    """rho(R) < 1 for a nonnegative R: a positive d with R d < d exists iff it holds (Perron-Frobenius), so
    that the discs of D^-1 (X + E) D, D = diag(d), have radii below their margins.

    For any positive x, min_i (R x)_i / x_i <= rho(R) <= max_i (R x)_i / x_i (Collatz-Wielandt): from
    x = 1 (the row sums) a few steps of the power iteration decide most tests without an eigen-solve."""
    if not R.size:
        return True
    if np.max(np.diag(R)) >= 1.0:
        return False
    x = np.ones(R.shape[0])
    for _ in range(_POWER_STEPS):
        y = R @ x
        ratios = y / x
        if np.max(ratios) < 1.0:
            return True
        if np.min(ratios) >= 1.0:
            return False
        # the shift keeps x positive where a row of R is zero; R + c I has R's Perron vector
        x = y + 1e-3 * np.max(ratios) * x
        x /= np.max(x)
    return float(np.max(np.abs(np.linalg.eigvals(R)))) < 1.0


def _march(piece: _Piece, sampled: bool) -> tuple[list, list, int, float]:
    """(failed intervals, those failed for the basis, eigen-solves, smallest certified step) on one piece."""
    a, b = piece.a, piece.b
    failed: list[tuple[float, float]] = []
    ill: list[tuple[float, float]] = []
    nodes, smallest = 0, math.inf
    U, step = a, b - a
    while U < b:
        nodes += 1
        if nodes > _MAX_NODES:
            failed.append((U, b))
            break
        node = _Node(piece, U, sampled)
        # from twice the last certified step: the steps change slowly along a piece, and each halving
        # from the piece's end costs a test
        delta = min(b - U, 2.0 * step)
        if node.ok and not node.passes(U + delta):
            if node.passes(U):
                delta *= 0.5
                while delta >= _MIN_STEP and not node.passes(U + delta):
                    delta *= 0.5
            else:   # the bound grows with delta: no step passes
                if np.all(node.margins > 0):
                    ill.append((U, b))
                delta = 0.0
        if not node.ok:
            ill.append((U, b))      # no eigenbasis could be formed
        if not node.ok or delta < _MIN_STEP:
            failed.append((U, b))   # the rest of the piece is not certified (its speeds were checked)
            break
        smallest, step = min(smallest, delta), delta
        U = b if b - (U + delta) < 1e-12 * max(1.0, b) else U + delta
    return failed, ill, nodes, smallest


def _merged(intervals: list) -> list[tuple[float, float]]:
    merged: list[tuple[float, float]] = []
    for start, end in intervals:
        if merged and start <= merged[-1][1] + 1e-9:
            merged[-1] = (merged[-1][0], end)
        else:
            merged.append((start, end))
    return merged


def certify(schedule: Schedule, lo: float, hi: float, earlier: Certificate | None = None) -> Certificate:
    """March the Gershgorin test from ``lo`` to ``hi`` (m/s) over the schedule's loop.

    ``earlier``: a certificate of the same setting (the schedule before a refinement); its pieces whose
    matrices are unchanged keep their outcomes.
    """
    sampled = schedule.dt is not None
    pieces = _pieces(schedule, lo, hi)
    known = {} if earlier is None else earlier.outcomes

    def outcome(bounds: tuple[float, float]) -> tuple[tuple, tuple]:
        piece = _Piece(schedule, *bounds)
        found = known.get(piece.fingerprint)
        return piece.fingerprint, found if found is not None else _march(piece, sampled)

    results = thread_map(outcome, [(a, b) for a, b in itertools.pairwise(pieces) if b > a])
    failed = [f for _, (piece_failed, _, _, _) in results for f in piece_failed]
    ill = [f for _, (_, piece_ill, _, _) in results for f in piece_ill]
    nodes = sum(r[2] for _, r in results)
    smallest = min((r[3] for _, r in results), default=math.inf)
    merged = _merged(failed)
    return Certificate(range_mps=(lo, hi), certified=not merged, nodes=nodes, failed_mps=merged,
                       smallest_step_mps=smallest if math.isfinite(smallest) else 0.0,
                       ill_conditioned_mps=_merged(ill), outcomes=dict(results))
