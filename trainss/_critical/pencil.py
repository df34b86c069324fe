"""The quadratic eigenvalue problem P(s, U) in mass-normalised coordinates (`Pencil`) and Newton's method
on its crossing conditions (`refine_flutter`, `refine_divergence`) and on one eigenvalue
(`refine_eigenvalue`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..model import SpeedModel


# ---- the quadratic eigenvalue problem in mass-normalised coordinates -----------------------
class Pencil:
    """P(s, U) = s^2 M + s (C0 + U C1) + K0 + U K1 + U^2 K2 of a speed model.

    When M is diagonal (it is, for this model) the coordinates are scaled by
    M^(-1/2), so the scaled M is the identity and the lateral and yaw rows,
    whose SI sizes differ by 1e2 to 1e3, are balanced for the Newton solves.
    Dense for a dense speed model, CSR (banded) for ``speed_model(...,
    sparse=True)``.
    """

    def __init__(self, model: SpeedModel):
        self.model = model
        self.sparse = sp.issparse(model.M)
        diagonal = (model.M.diagonal() if self.sparse else np.diag(model.M)).astype(float)
        off = model.M - (sp.diags(diagonal) if self.sparse else np.diag(diagonal))
        is_diagonal = (abs(off).max() if self.sparse else np.abs(off).max(initial=0.0)) == 0
        self.scale = 1.0 / np.sqrt(diagonal) if is_diagonal and np.all(diagonal > 0) else np.ones(diagonal.size)
        if self.sparse:
            D = sp.diags(self.scale)
            scaled = lambda X: (D @ X @ D).tocsr()  # noqa: E731
        else:
            scaled = lambda X: self.scale[:, None] * np.asarray(X, dtype=float) * self.scale[None, :]  # noqa: E731
        self.M, self.C0, self.C1, self.K0, self.K1, self.K2 = (
            scaled(X) for X in (model.M, model.C0, model.C1, model.K0, model.K1, model.K2))
        self.n = diagonal.size

    def damping(self, U: float):
        return self.C0 + U * self.C1

    def stiffness(self, U: float):
        return self.K0 + U * self.K1 + (U * U) * self.K2

    def stiffness_slope(self, U: float):
        """dK/dU = K1 + 2 U K2."""
        return self.K1 + (2.0 * U) * self.K2

    def at(self, s: complex, U: float):
        """P(s, U)."""
        return (s * s) * self.M + s * self.damping(U) + self.stiffness(U)

    def slope_s(self, s: complex, U: float):
        """dP/ds = 2 s M + C(U)."""
        return (2.0 * s) * self.M + self.damping(U)

    def slope_U(self, s: complex, U: float):
        """dP/dU = s C1 + K1 + 2 U K2."""
        return s * self.C1 + self.stiffness_slope(U)

    def shape(self, v: np.ndarray) -> np.ndarray:
        """A scaled null vector back in the model's coordinates (m, rad)."""
        return self.scale * v

    def scaled(self, q: np.ndarray) -> np.ndarray:
        """Model coordinates to the scaled ones."""
        return q / self.scale

def _solve(J, rhs: np.ndarray) -> np.ndarray | None:
    """Solve a bordered Newton system; None when it is singular."""
    try:
        # scipy-stubs narrow issparse to the empty SparseABC, not the sparse matrix it is
        out = spla.splu(J.tocsc()).solve(rhs) if sp.issparse(J) else np.linalg.solve(J, rhs)  # type: ignore[attr-defined]
    except (np.linalg.LinAlgError, RuntimeError):
        return None
    return out if np.all(np.isfinite(out)) else None


def _block(rows, sparse: bool):
    if sparse:
        return sp.bmat([[None if b is None else sp.csr_matrix(b) for b in row] for row in rows], format="csc")
    return np.block(rows)


def _bordered(P, column: np.ndarray, row: np.ndarray, sparse: bool):
    """[[P, column], [row, 0]] (filled in place when dense: np.block costs more than the solve)."""
    if sparse:
        return _block([[P, _column(column)], [row[None, :], np.zeros((1, 1))]], True)
    n = P.shape[0]
    B = np.zeros((n + 1, n + 1), dtype=np.result_type(P, column, row))
    B[:n, :n], B[:n, n], B[n, :n] = P, column, row
    return B


def _column(x: np.ndarray) -> np.ndarray:
    return np.asarray(x).reshape(-1, 1)


# Newton stops when the step in U is below this fraction of the speed (and the other steps
# likewise); it gives up after _NEWTON_ITERATIONS steps (quadratic convergence from a
# continuation predictor needs 3 to 5).
_NEWTON_RTOL = 1e-11
_NEWTON_ITERATIONS = 12
# ... or when the residual is at round-off: |P v| <= _RESIDUAL_RTOL |P|_1 |v|, a backward
# error no solve can improve (near U = 0, or in a sparse solve, the steps in U can stall at
# 1e-10 m/s while the residual is already there).
_RESIDUAL_RTOL = 1e-13


def norm1(P) -> float:
    # scipy-stubs narrow issparse to the empty SparseABC, not the sparse matrix it is
    return float(abs(P).sum(axis=0).max()) if sp.issparse(P) else float(np.abs(P).sum(axis=0).max())  # type: ignore[arg-type]


def _at_round_off(P, r: np.ndarray, v: np.ndarray) -> bool:
    return bool(np.linalg.norm(r) <= _RESIDUAL_RTOL * norm1(P) * np.linalg.norm(v))


@dataclass(frozen=True, eq=False)
class Crossing:
    """An eigenvalue of P(s, U) on the imaginary axis: a flutter or divergence point.

    ``vector`` is the right null vector of P(i omega, U) in the pencil's scaled
    coordinates; ``slope`` is d(lambda)/dU of the crossing eigenvalue there
    (1/s per m/s): the crossing is a loss of stability when its real part is
    positive.
    """

    kind: str
    U: float
    omega: float
    vector: np.ndarray
    slope: complex

    @property
    def eigenvalue(self) -> complex:
        return 1j * self.omega


def refine_flutter(pencil: Pencil, U: float, omega: float, v: np.ndarray) -> Crossing | None:
    """Newton on P(i omega, U) v = 0, c^H v = 1 for (U, omega, v); None if it fails.

    Unknowns: the speed U, the frequency omega (both real) and the complex
    null vector v; c is the starting vector, so the normalisation fixes the
    phase and the size of v. Each step is one real bordered solve of size
    2 (2N) + 2.
    """
    n = pencil.n
    v = np.asarray(v, dtype=complex)
    c = v / np.vdot(v, v)
    zero = np.zeros((1, 1))
    if not pencil.sparse:  # the dense Jacobian is filled in place: np.block costs more than the solve
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[2 * n, :n], J[2 * n, n:2 * n] = c.real, c.imag
        J[2 * n + 1, :n], J[2 * n + 1, n:2 * n] = -c.imag, c.real
    for iteration in range(_NEWTON_ITERATIONS):
        s = 1j * omega
        C = pencil.damping(U)
        P = (s * s) * pencil.M + s * C + pencil.stiffness(U)
        r = P @ v
        if iteration and _at_round_off(P, r, v):
            break
        # the columns dP/d(omega) v = i (2 s M + C) v and dP/dU v = (s C1 + K1 + 2 U K2) v, from
        # matrix-vector products (forming the matrices costs more at these sizes)
        a = 1j * ((2.0 * s) * (pencil.M @ v) + C @ v)
        b = s * (pencil.C1 @ v) + pencil.K1 @ v + (2.0 * U) * (pencil.K2 @ v)
        if pencil.sparse:
            Pr, Pi = P.real.tocsr(), P.imag.tocsr()
            J = _block([[Pr, -Pi, _column(a.real), _column(b.real)],
                        [Pi, Pr, _column(a.imag), _column(b.imag)],
                        [c.real[None, :], c.imag[None, :], zero, zero],
                        [-c.imag[None, :], c.real[None, :], zero, zero]], True)
        else:
            J[:n, :n] = J[n:2 * n, n:2 * n] = P.real
            J[n:2 * n, :n] = P.imag
            J[:n, n:2 * n] = -P.imag
            J[:n, 2 * n], J[n:2 * n, 2 * n] = a.real, a.imag
            J[:n, 2 * n + 1], J[n:2 * n, 2 * n + 1] = b.real, b.imag
        gap = 1.0 - np.vdot(c, v)
        step = _solve(J, np.concatenate([-r.real, -r.imag, [gap.real, gap.imag]]))
        if step is None:
            return None
        v = v + step[:n] + 1j * step[n:2 * n]
        omega, U = omega + step[2 * n], U + step[2 * n + 1]
        if not (math.isfinite(U) and math.isfinite(omega)):
            return None
        if (abs(step[2 * n + 1]) <= _NEWTON_RTOL * max(1.0, abs(U))
                and abs(step[2 * n]) <= _NEWTON_RTOL * max(1.0, abs(omega))
                and np.linalg.norm(step[:2 * n]) <= 1e3 * _NEWTON_RTOL * np.linalg.norm(v)):
            break
    else:
        return None
    if omega < 0:
        omega, v = -omega, v.conj()
    slope = _flutter_slope(pencil, U, omega, v)
    return None if slope is None else Crossing("flutter", float(U), float(omega), v, slope)


def _flutter_slope(pencil: Pencil, U: float, omega: float, v: np.ndarray) -> complex | None:
    """d(lambda)/dU = -(w^H P_U v) / (w^H P_s v) at a crossing, w the left null vector.

    w solves the adjoint of the bordered matrix [[P, P_s v], [v^H, 0]], which
    is regular at a simple eigenvalue, so no singular solve is needed.
    """
    s = 1j * omega
    Ps_v = pencil.slope_s(s, U) @ v
    B = _bordered(pencil.at(s, U), Ps_v, v.conj(), pencil.sparse)
    rhs = np.zeros(pencil.n + 1, dtype=complex)
    rhs[-1] = 1.0
    wm = _solve(B.conj().T, rhs)
    if wm is None:
        return None
    w = wm[:-1]
    denominator = np.vdot(w, Ps_v)  # = 1 by construction
    if abs(denominator) < 1e-6:
        return None
    return complex(-np.vdot(w, pencil.slope_U(s, U) @ v) / denominator)


def refine_divergence(pencil: Pencil, U: float, v: np.ndarray) -> Crossing | None:
    """Newton on K(U) v = 0, c^T v = 1 for the real (U, v); None if it fails."""
    n = pencil.n
    v = np.real(np.asarray(v)).astype(float)
    if not np.any(v):
        return None
    c = v / np.dot(v, v)
    for iteration in range(_NEWTON_ITERATIONS):
        K = pencil.stiffness(U)
        r = K @ v
        if iteration and _at_round_off(K, r, v):
            break
        J = _bordered(K, pencil.stiffness_slope(U) @ v, c, pencil.sparse)
        step = _solve(J, np.concatenate([-r, [1.0 - np.dot(c, v)]]))
        if step is None:
            return None
        v, U = v + step[:n], U + step[n]
        if not math.isfinite(U):
            return None
        if (abs(step[n]) <= _NEWTON_RTOL * max(1.0, abs(U))
                and np.linalg.norm(step[:n]) <= 1e3 * _NEWTON_RTOL * np.linalg.norm(v)):
            break
    else:
        return None
    # lambda'(U) at s = 0: P_s = C(U), P_U = dK/dU; the adjoint of [[K, C v], [v^T, 0]]
    Cv = pencil.damping(U) @ v
    B = _bordered(pencil.stiffness(U), Cv, v, pencil.sparse)
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    wm = _solve(B.T, rhs)
    if wm is None:
        return None
    w = wm[:-1]
    denominator = float(np.dot(w, Cv))
    if abs(denominator) < 1e-6:
        return None
    slope = -float(np.dot(w, pencil.stiffness_slope(U) @ v)) / denominator
    return Crossing("divergence", float(U), 0.0, v.astype(complex), complex(slope))


def refine_eigenvalue(pencil: Pencil, U: float, s: complex, v: np.ndarray) -> tuple[complex, np.ndarray] | None:
    """Newton on P(s, U) v = 0, c^H v = 1 for the complex (s, v) at a fixed speed."""
    n = pencil.n
    v = np.asarray(v, dtype=complex)
    c = v / np.vdot(v, v)
    for iteration in range(_NEWTON_ITERATIONS):
        P = pencil.at(s, U)
        r = P @ v
        if iteration and _at_round_off(P, r, v):
            return complex(s), v
        J = _bordered(P, pencil.slope_s(s, U) @ v, c.conj(), pencil.sparse)
        step = _solve(J, np.concatenate([-r, [1.0 - np.vdot(c, v)]]))
        if step is None:
            return None
        v, s = v + step[:n], s + step[n]
        if not np.isfinite(s):
            return None
        if (abs(step[n]) <= _NEWTON_RTOL * max(1.0, abs(s))
                and np.linalg.norm(step[:n]) <= 1e3 * _NEWTON_RTOL * np.linalg.norm(v)):
            return complex(s), v
    return None
