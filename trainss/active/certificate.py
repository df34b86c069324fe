"""Stability of the scheduled loop between speeds, certified: no eigenvalue crossing can be missed.

On each piece [a, b] of the range where the rule is one formula (between
schedule or table speeds, either side of a nearest-rule switch or of the
design model's lowest speed) the closed loop's matrix is written as
X(U) = sum_k c_k T_k(tau) + e(U), tau = (2 U - a - b) / (b - a), the
Chebyshev interpolant of degree N plus a bounded error |e| <= eps:

- continuous loop: X is a polynomial in U of degree at most 4 (the train's
  A(U) quadratic, the gains linear, products of them), so N = 4 interpolates
  it exactly (eps = 0; a sixth speed checks the degree);
- sampled loop: X holds exp(M(U) t) (M = [[A, B], [0, 0]], t <= h) whose
  Taylor series truncated after K terms is a polynomial of degree 2K in U
  (4K + 1 with the delay's split period and the controller's linear table),
  and the rest is below r^(K+1) / (K+1)! / (1 - r / (K+2)) for r >= h ||M(U)||
  on the piece; interpolating at N + 1 >= that degree + 1 Chebyshev points
  reproduces the polynomial, so eps is the truncation's bound times
  (2 + Lebesgue's constant 2/pi ln(N + 1) + 1).

At a speed U of the piece, X(U) = V Lambda V^-1 (W the computed inverse of
V). For U' in [U, U + delta], every eigenvalue of X(U') lies in a Gershgorin
disc of W X(U') V = F + W (X(U') - X(U)) V: centre F_ii, radius
sum_{j != i} |F_ij| + the row sum of
sum_k |T_k(tau') - T_k(tau)| |W c_k V| + 2 eps |W| 1 |V|
(the products W c_k V exact for k <= 6, the rest bounded by |W| |c_k| |V|).
When every disc lies in Re(s) < 0 (sampled: |z| < 1), no eigenvalue of the
loop at any speed of [U, U + delta] is unstable: a proof, not a sample, up to
the rounding of the eigen-solve (W V = I to it). The march takes the largest
delta (halved from the piece's end) that passes, and reports where none does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev

from ..errors import RunError
from .loops import delay_split
from .schedule import Schedule

__all__ = ["Certificate", "certify"]

_CONTINUOUS_DEGREE = 4
_EXACT_TERMS = 6
_FIT_RTOL = 1e-7
_TAYLOR_RTOL = 1e-15
_MIN_STEP = 1e-6   # m/s: below it an interval is reported as not certified
_MAX_NODES = 20000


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
        Eigen-solves the march took.
    failed_mps : list of tuple
        Intervals that could not be certified (empty when ``certified``).
    smallest_step_mps : float
        The shortest certified interval.
    """

    range_mps: tuple[float, float]
    certified: bool
    nodes: int
    failed_mps: list
    smallest_step_mps: float

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {"range_mps": list(self.range_mps), "certified": self.certified, "nodes": self.nodes,
                "failed_mps": [list(f) for f in self.failed_mps], "smallest_step_mps": self.smallest_step_mps}


def _pieces(schedule: Schedule, lo: float, hi: float) -> np.ndarray:
    """Speeds where the loop's matrix changes formula."""
    speeds = [lo, hi, schedule.setting.lowest]
    if schedule.rule == "nearest":
        s = schedule.speeds_mps
        speeds += list(0.5 * (s[:-1] + s[1:]))
    elif schedule.rule == "linear":
        speeds += list(schedule.table_speeds() if schedule.tabulated else schedule.speeds_mps)
    return np.unique(np.clip(np.array(speeds, dtype=float), lo, hi))


def _taylor(schedule: Schedule, a: float, b: float) -> tuple[int, float]:
    """(degree in U of the truncated series, entrywise bound eps of the rest) for a sampled piece."""
    coefficients = schedule.setting.loop_plant_polynomial.coefficients
    top = max(abs(a), abs(b))
    norm = sum(top**k * (np.linalg.norm(coefficients["A"][k], 2) + np.linalg.norm(coefficients["B_u"][k], 2))
               for k in range(3))
    hardware = schedule.setting.hardware
    r = hardware.dt * norm
    _, frac = delay_split(hardware.delay_s, hardware.dt)
    K = 1
    while r ** (K + 1) / math.factorial(K + 1) / max(1 - r / (K + 2), 1e-300) > _TAYLOR_RTOL:
        K += 1
        if K > 60:
            raise RunError(f"the sampled plant's dt ||M|| = {r:.3g} is too large for the certificate's series")
    rest = r ** (K + 1) / math.factorial(K + 1) / (1 - r / (K + 2))
    A_k, B_k, C_k, _ = schedule.controller_matrices(a, hold=True)
    A_k2, B_k2, C_k2, _ = schedule.controller_matrices(b, hold=True)
    C_size = max(float(np.max(np.sum(np.abs(C_k), axis=1))), float(np.max(np.sum(np.abs(C_k2), axis=1))))
    # Phi = exp(A (h - tau')) exp(A tau'): each factor within rest, and each below exp(r)
    eps = 3 * math.exp(2 * r) * rest * max(1.0, C_size)
    degree = (4 * K + 1) if frac > 0 else (2 * K + 1)
    return degree, eps


class _Piece:
    """X on [a, b] as its Chebyshev interpolant plus an entrywise error bound."""

    def __init__(self, schedule: Schedule, a: float, b: float):
        self.a, self.b = a, b
        sampled = schedule.dt is not None
        degree, self.eps = _taylor(schedule, a, b) if sampled else (_CONTINUOUS_DEGREE, 0.0)
        nodes = np.cos(np.pi * np.arange(degree + 1) / degree)
        values = np.stack([schedule.loop_matrix(self.speed(t), hold=True) for t in nodes])
        shape = values.shape[1:]
        self.coefficients = chebyshev.chebfit(nodes, values.reshape(degree + 1, -1), degree).reshape((degree + 1,)
                                                                                                    + shape)
        if sampled:
            lebesgue = 2 / math.pi * math.log(degree + 1) + 1
            self.eps *= 2 + lebesgue
        else:
            probe = 0.37
            direct = schedule.loop_matrix(self.speed(probe), hold=True)
            fitted = chebyshev.chebval(probe, self.coefficients)
            scale = np.max(np.abs(direct))
            if np.max(np.abs(direct - fitted)) > _FIT_RTOL * scale:
                raise RunError(f"the closed loop's matrix is not a polynomial of degree <= {_CONTINUOUS_DEGREE} in "
                               f"U on [{a:g}, {b:g}] m/s (a sixth speed differs by "
                               f"{np.max(np.abs(direct - fitted)) / scale:.1e}): the certificate does not hold")
        self.magnitudes = np.abs(self.coefficients)

    def speed(self, tau: float) -> float:
        return 0.5 * (self.a + self.b) + 0.5 * (self.b - self.a) * tau

    def tau(self, U: float) -> float:
        return float(np.clip((2 * U - self.a - self.b) / (self.b - self.a), -1.0, 1.0))


class _Node:
    """The eigenbasis of X(U) and the piece's coefficients transformed into it."""

    def __init__(self, piece: _Piece, X: np.ndarray, U: float):
        _, V = np.linalg.eig(X)
        self.ok = bool(np.all(np.isfinite(V)))
        if not self.ok:
            return
        try:
            W = np.linalg.inv(V)
        except np.linalg.LinAlgError:
            self.ok = False
            return
        F = W @ X @ V
        self.centres = np.diag(F).copy()
        self.radii = np.sum(np.abs(F), axis=1) - np.abs(self.centres)
        self.piece, self.tau = piece, piece.tau(U)
        count = piece.coefficients.shape[0]
        exact = range(1, min(count, _EXACT_TERMS + 1))
        self.exact = [np.sum(np.abs(W @ piece.coefficients[k] @ V), axis=1) for k in exact]
        absW, absV = np.abs(W), np.abs(V)
        self.tail = [np.sum(absW @ piece.magnitudes[k] @ absV, axis=1) for k in range(len(self.exact) + 1, count)]
        self.error = 2 * piece.eps * np.sum(absW @ np.ones_like(X) @ absV, axis=1) if piece.eps else 0.0

    def spread(self, U: float) -> np.ndarray:
        t1 = self.piece.tau(U)
        change = [abs(float(chebyshev.chebval(t1, np.eye(k + 1)[k]) - chebyshev.chebval(self.tau, np.eye(k + 1)[k])))
                  for k in range(1, len(self.exact) + len(self.tail) + 1)]
        total = self.radii + self.error
        for k, rows in enumerate(self.exact + self.tail):
            total = total + change[k] * rows
        return total

    def passes(self, U: float, sampled: bool) -> bool:
        spread = self.spread(U)
        if sampled:
            return bool(np.all(np.abs(self.centres) + spread < 1.0))
        return bool(np.all(self.centres.real + spread < 0.0))


def certify(schedule: Schedule, lo: float, hi: float) -> Certificate:
    """March the Gershgorin test from ``lo`` to ``hi`` (m/s) over the schedule's loop."""
    sampled = schedule.dt is not None
    pieces = _pieces(schedule, lo, hi)
    failed, nodes, smallest = [], 0, math.inf
    for a, b in zip(pieces[:-1], pieces[1:]):
        if b <= a:
            continue
        piece = _Piece(schedule, a, b)
        U = a
        while U < b:
            nodes += 1
            if nodes > _MAX_NODES:
                failed.append((U, b))
                break
            node = _Node(piece, schedule.loop_matrix(U, hold=True), U)
            delta = b - U
            while node.ok and delta >= _MIN_STEP and not node.passes(U + delta, sampled):
                delta *= 0.5
            if not node.ok or delta < _MIN_STEP:
                failed.append((U, min(U + _MIN_STEP, b)))
                delta = _MIN_STEP
            else:
                smallest = min(smallest, delta)
            U = b if b - (U + delta) < 1e-12 * max(1.0, b) else U + delta
    merged = []
    for start, end in failed:
        if merged and start <= merged[-1][1] + 1e-9:
            merged[-1] = (merged[-1][0], end)
        else:
            merged.append((start, end))
    return Certificate(range_mps=(lo, hi), certified=not merged, nodes=nodes, failed_mps=merged,
                       smallest_step_mps=smallest if math.isfinite(smallest) else 0.0)
