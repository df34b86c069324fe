"""Critical speeds of the finite train: where it loses stability, found fast.

Private module, the supported internal API that `trainss.stability`,
`trainss.sweep`, `trainss.norms` and `trainss.active` share (its names carry no
underscore):

- the one instability tolerance of the train's spectra (`unstable_mask`,
  `unstable_count`; their mirror `decaying_mask`, `all_decaying`: asymptotic
  stability; `marginal_mask` and `stability_verdict` in words; `is_oscillatory`,
  flutter versus divergence) and the one dense
  eigen-solve (`eigensystem`), used by `onsets`, `first_onset`,
  `stability_map`, the loci and the continuation, and by the buffeting
  response; the stability of any LTI system (`system_decaying_mask`,
  `system_all_decaying`: a closed loop, a user's system, whose spectrum may
  span eleven decades), used by `norms`, `lti_response` and `active`;
- `Pencil`, the quadratic eigenvalue problem P(s, U) = s^2 M + s C(U) + K(U)
  of a speed model in mass-normalised coordinates, dense or banded;
- Newton's method on the crossing conditions (`refine_flutter`,
  `refine_divergence`) and on one eigenvalue (`refine_eigenvalue`), each a few
  bordered linear solves, and every divergence speed of an interval as the
  real roots of det K(U) (`divergence_speeds`);
- `scan_first_onset`, the scan of a speed grid from its lowest speed (with
  ``bisect=True`` the exhaustive scan-and-bisection, the reference route);
- `first_onset`, the first onset of one train continued from a neighbouring
  train's with a global check that no other branch crossed below it, and
  `first_onsets` along a sequence of trains (a stability map's columns);
- `losses`, every loss of stability on a grid (for `onsets`);
- `long_first_onset` (banded: shift-invert near predicted modes) and
  `first_loss`, the first loss of a train of any length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ._branches import companion_roots
from ._threads import blas_threads_for, one_blas_thread
from .errors import InputError
from .model import SpeedModel, bloch_blocks, speed_model
from .parameters import BogieTrainParameters
from .solvers import eigenvalues_near

# ---- the one instability tolerance ---------------------------------------------------------
#: An eigenvalue s (1/s) is unstable when Re s > INSTABILITY_RTOL * scale, where scale is
#: max(1 1/s, max |s|) over the spectrum. The eigen-solve's round-off on a simple eigenvalue
#: is about 1e-16 scale (measured on these trains), so 1e-11 is far above it, yet it moves a
#: located onset speed by less than 1e-6 relative (the contract of `onsets`).
INSTABILITY_RTOL = 1e-11
#: ... and when |s| > ZERO_RTOL * scale. A double zero eigenvalue (the rigid-body modes of a
#: train without support springs, at rest) is computed only to sqrt(eps |A|), about 1e-8 scale,
#: not eps |A|: eigenvalues that close to 0 are numerically zero, i.e. marginal, neither
#: growing nor decaying at a rate the solve can resolve. By the same measure an eigenvalue
#: with |Im s| <= ZERO_RTOL * scale is real: its onset is a divergence.
ZERO_RTOL = math.sqrt(np.finfo(float).eps)


def spectral_scale(eigs: np.ndarray) -> np.ndarray:
    """max(1, max |s|) over the last axis: the scale of the tolerances (1/s)."""
    return np.maximum(1.0, np.max(np.abs(eigs), axis=-1, initial=0.0))


def unstable_mask(eigs: np.ndarray, scale: float | np.ndarray | None = None) -> np.ndarray:
    """True for the eigenvalues (last axis: one spectrum) that grow, by the one tolerance."""
    eigs = np.asarray(eigs)
    size = np.abs(eigs)
    if scale is None:
        scale = np.maximum(1.0, np.max(size, axis=-1, initial=0.0))  # spectral_scale
    scale = np.asarray(scale)[..., None] if np.ndim(scale) else scale
    return (eigs.real > INSTABILITY_RTOL * scale) & (size > ZERO_RTOL * scale)


def unstable_count(eigs: np.ndarray) -> np.ndarray | int:
    """Number of unstable eigenvalues of one spectrum (or of each, stacked on the last axis)."""
    counts = np.count_nonzero(unstable_mask(eigs), axis=-1)
    return int(counts) if np.ndim(counts) == 0 else counts


def decaying_mask(eigs: np.ndarray, scale: float | np.ndarray | None = None) -> np.ndarray:
    """True for the eigenvalues (last axis: one spectrum) that decay, by the one tolerance.

    Re s < -INSTABILITY_RTOL * scale and |s| > ZERO_RTOL * scale: the mirror of
    `unstable_mask`; an eigenvalue that neither grows nor decays is marginal
    (within the tolerance of the imaginary axis, or numerically zero).
    """
    eigs = np.asarray(eigs)
    if scale is None:
        scale = spectral_scale(eigs)
    scale = np.asarray(scale)[..., None] if np.ndim(scale) else scale
    return (eigs.real < -INSTABILITY_RTOL * scale) & (np.abs(eigs) > ZERO_RTOL * scale)


def marginal_mask(eigs: np.ndarray) -> np.ndarray:
    """True for the eigenvalues that neither grow nor decay by the one tolerance: |Re s| within it
    (undamped, or rounding of zero), or numerically zero."""
    return ~unstable_mask(eigs) & ~decaying_mask(eigs)


def stability_verdict(eigs: np.ndarray) -> str:
    """'stable', 'marginal (...)' or 'unstable (...)' for one spectrum, by the one tolerance.

    An undamped train (the vacuum train, real parts of 1e-16 1/s that are rounding of zero) is
    marginal, not unstable and not stable.
    """
    eigs = np.asarray(eigs)
    if eigs.size == 0:
        return "stable"
    tolerance = INSTABILITY_RTOL * float(spectral_scale(eigs))
    grows = unstable_mask(eigs)
    if np.any(grows):
        return (f"unstable ({int(np.count_nonzero(grows))} growing eigenvalue(s), largest real part "
                f"{float(eigs.real.max()):.3g} 1/s)")
    marginal = int(np.count_nonzero(marginal_mask(eigs)))
    if marginal:
        return (f"marginal ({marginal} of {eigs.size} eigenvalues undamped: |Re s| <= {tolerance:.1e} 1/s, "
                "rounding of zero; they neither grow nor decay)")
    return f"stable (slowest decay Re s = {float(eigs.real.max()):.3g} 1/s)"


def all_decaying(eigs: np.ndarray) -> np.ndarray | bool:
    """True when every eigenvalue of a spectrum (last axis; one flag per stacked spectrum) decays.

    Asymptotic stability of the train by the one tolerance (`decaying_mask`), what its
    stationary response needs: a marginal eigenvalue is not enough.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._critical import all_decaying, unstable_count
    >>> undamped = np.array([-1.0, 2j, -2j])  # a mode without damping: not growing, not decaying
    >>> bool(all_decaying(undamped)), unstable_count(undamped)
    (False, 0)
    """
    flags = np.all(decaying_mask(eigs), axis=-1)
    return bool(flags) if np.ndim(flags) == 0 else flags


#: An eigenvalue s (1/s) of any LTI system decays when Re s < -SYSTEM_RTOL max(1 1/s, |s|): a damping
#: ratio above 1e-12 (or, for |s| < 1 1/s, a decay rate above 1e-12 1/s). The train's tolerance is
#: relative to its largest eigenvalue, which suits one train's spectrum (a few decades wide) but not a
#: closed loop's, whose controller poles reach 1e11 1/s: relative to those, Re s = -1 would be marginal.
#: Per eigenvalue, an undamped mode's round-off (about 1e-16 of the matrix's norm) stays below it.
SYSTEM_RTOL = 1e-12


def system_decaying_mask(eigs: np.ndarray) -> np.ndarray:
    """True for the eigenvalues of any LTI system that decay (`SYSTEM_RTOL`, eigenvalue by eigenvalue)."""
    eigs = np.asarray(eigs)
    return eigs.real < -SYSTEM_RTOL * np.maximum(1.0, np.abs(eigs))


def system_all_decaying(eigs: np.ndarray) -> bool:
    """Whether every eigenvalue of a system decays: a stationary response (RMS, H2 norm) exists.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._critical import all_decaying, system_all_decaying
    >>> loop = np.array([-1.0, -2e11, -1e11 + 1e11j, -1e11 - 1e11j])  # slow and fast poles of a closed loop
    >>> system_all_decaying(loop), bool(all_decaying(loop))  # relative to 1e11 1/s, -1 is marginal
    (True, False)
    >>> system_all_decaying(np.array([-1.0, -1e-15 + 2j, -1e-15 - 2j]))  # undamped, to round-off
    False
    """
    return bool(np.all(system_decaying_mask(eigs)))


def is_oscillatory(eigenvalue: complex, scale: float) -> bool:
    """True when the eigenvalue's imaginary part is resolved (a flutter, not a divergence)."""
    return abs(eigenvalue.imag) > ZERO_RTOL * scale


# ---- what the eigen-solve resolves -----------------------------------------------------------
#: Fields whose contribution to the state matrix is measured by setting them to 0 (allowed for
#: each); the masses and inertias (radius, rho_car, car_length, beta) cannot be.
_ZEROABLE_FIELDS = ("k_f", "k_b", "c_f", "c_b", "k_eta", "c_eta", "k_theta", "c_theta", "rho_f", "C_N", "C_T",
                    "C_D", "C_b", "c_visc", "gamma", "U")
_MASS_FIELDS = "radius, rho_car, car_length, beta"
#: A growth or decay rate below this (1/s: an e-folding time of three years) decides nothing for a
#: train; an eigen-solve resolving no better than that is not flagged for its tiny eigenvalues.
_IRRELEVANT_RATE = 1e-8


def eigenvalue_resolution(A: np.ndarray) -> float:
    """eps ||A||_1 (1/s): the backward error of the dense eigen-solve, below which no eigenvalue's
    real part is known (a well-conditioned one's error; an ill-conditioned one's is larger)."""
    return float(np.finfo(float).eps * np.abs(A).sum(axis=0).max(initial=0.0))


def resolution_warning(model: SpeedModel, U: float, eigs: np.ndarray | None = None) -> str | None:
    """A warning when the eigen-solve at speed ``U`` cannot decide which eigenvalues grow, else None.

    The one instability tolerance (`unstable_mask`) decides at INSTABILITY_RTOL max(1, max|s|);
    when the solve's resolution eps ||A||_1 exceeds it, eigenvalues with |Re s| below the
    resolution are called stable or unstable by rounding alone (a passive train at rest with
    k_theta = 1e30 N m/rad showed Re s = +5e3 1/s). The fields whose terms make ||A|| that large
    are named (each set to 0 in turn; the masses when none of them is the cause).
    """
    A = model.state_matrix(U)
    bound = eigenvalue_resolution(A)
    if bound <= min(INSTABILITY_RTOL, _IRRELEVANT_RATE):  # below any spectrum's tolerance (scale >= 1)
        return None
    if eigs is None:
        eigs = eigensystem(A)
    tolerance = INSTABILITY_RTOL * float(spectral_scale(eigs))
    # an eigenvalue smaller than the resolution is not resolved at all; when the resolution
    # exceeds the tolerance, neither is the sign of any real part below it
    lost = (np.abs(eigs) <= bound) if bound > _IRRELEVANT_RATE else np.zeros(eigs.shape, dtype=bool)
    if bound > tolerance:
        lost |= np.abs(eigs.real) <= bound
    if not np.any(lost):
        return None
    return (f"at U = {U:g} m/s the eigen-solve resolves eigenvalues only to +-{bound:.1e} 1/s (eps ||A||_1; "
            f"the instability tolerance is {tolerance:.1e} 1/s): {int(np.count_nonzero(lost))} of the "
            f"{eigs.size} eigenvalues (|s| or |Re s| <= {bound:.1e} 1/s) are rounding, so whether they grow or "
            f"decay is not determined and the stability found there is not reliable; the state matrix is "
            f"dominated by {_dominant_fields(model, U, A)}")


def _dominant_fields(model: SpeedModel, U: float, A: np.ndarray) -> str:
    params = model.params
    size = float(np.abs(A).sum(axis=0).max())
    shares = {}
    for name in _ZEROABLE_FIELDS:
        if not hasattr(params, name) or not np.any(np.asarray(getattr(params, name), dtype=float)):
            continue
        try:
            rest = speed_model(params.replace(**{name: 0.0}), without=model.without)
        except InputError:  # a train that needs the field (c_visc > 0 needs k_b): not measured
            continue
        change = rest.state_matrix(0.0 if name == "U" else U) - A
        shares[name] = float(np.abs(change).sum(axis=0).max()) / size
    named = [f"{name} = {_shown(getattr(params, name))}" for name, share in
             sorted(shares.items(), key=lambda item: -item[1]) if share >= 0.1]
    if not named:
        return f"the small masses and inertias (fields {_MASS_FIELDS})"
    if len(named) >= 3:  # every spring and damper is large: against small masses and inertias
        return f"the terms of {', '.join(named)}, all large against the masses and inertias (fields {_MASS_FIELDS})"
    return "the terms of " + ", ".join(named)


def _shown(value) -> str:
    values = np.atleast_1d(np.asarray(value, dtype=float))
    return f"{values[0]:g}" if np.all(values == values[0]) else f"up to {np.abs(values).max():g}"


def eigensystem(A: np.ndarray, vectors: bool = False, left: bool = False):
    """Eigenvalues (and right eigenvectors, columns) of one dense state matrix ``A``, complex.

    numpy's LAPACK driver, as `SpeedModel.eigenvalues`: at 64 states scipy's
    wrapper (its workspace query) costs 10-20 % more a solve. ``left=True``
    returns (values, left vectors, right vectors), the left ones w with
    w^H A = s w^H (the first-order sensitivity of an eigenvalue,
    w^H dA v / w^H v), from scipy's driver: numpy's has no left vectors.
    """
    with blas_threads_for(A.shape[0]):
        if left:
            values, lefts, rights = scipy.linalg.eig(A, left=True, right=True)
            return (values.astype(complex, copy=False), lefts.astype(complex, copy=False),
                    rights.astype(complex, copy=False))
        if vectors:
            values, vecs = np.linalg.eig(A)
            return values.astype(complex, copy=False), vecs.astype(complex, copy=False)
        return np.linalg.eigvals(A).astype(complex, copy=False)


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
        if sp.issparse(J):
            out = spla.splu(J.tocsc()).solve(rhs)
        else:
            out = np.linalg.solve(J, rhs)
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


def _norm1(P) -> float:
    return float(abs(P).sum(axis=0).max()) if sp.issparse(P) else float(np.abs(P).sum(axis=0).max())


def _at_round_off(P, r: np.ndarray, v: np.ndarray) -> bool:
    return bool(np.linalg.norm(r) <= _RESIDUAL_RTOL * _norm1(P) * np.linalg.norm(v))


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


# ---- the first onset on a speed grid ----------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FirstOnset:
    """The first loss of stability of one train on a speed grid.

    ``kind`` is ``"none"`` (stable at every grid speed; ``U`` and ``f_hz`` NaN),
    ``"flutter"``, ``"divergence"`` or ``"unstable"`` (already unstable at the
    first speed, which is then ``U``; ``f_hz`` is the frequency of its
    fastest-growing mode). ``crossing`` is the located crossing (the seed for a
    neighbouring train). ``route`` says how it was found: ``"continued"``
    (Newton from a neighbour's onset, global check passed), ``"scan"`` (no
    neighbour), ``"switched"`` (the continuation found another branch unstable
    below it, whose crossing, found by Newton, passed the check instead),
    ``"newton failed"`` or ``"check failed"`` (a neighbour's onset could not be
    continued, or the global check failed, and the grid was scanned) and
    ``"rescanned"`` (scanned again after a later train found a branch its
    continuation had missed). ``humps`` are the grid indices of the local maxima
    of the largest real part below the onset that the global check of a
    neighbour watches; ``solves`` is the number of dense eigenvalue problems
    solved. ``fastest`` is the fastest-growing eigenvalue and its shape when the
    train is unstable at the first speed (the banded route only).
    """

    kind: str
    U: float
    f_hz: float
    crossing: Crossing | None = None
    route: str = "scan"
    humps: tuple[int, ...] = ()
    solves: int = 0
    fastest: tuple[complex, np.ndarray] | None = field(default=None, repr=False)


class _Spectra:
    """Eigenvalues of one train at grid speeds, solved in stacked calls and kept."""

    def __init__(self, model: SpeedModel, speeds: np.ndarray, known: dict[int, np.ndarray] | None = None):
        self.model, self.speeds = model, speeds
        self.values: dict[int, np.ndarray] = dict(known or {})
        self.solves = 0

    def at(self, indices: Sequence[int]) -> list[np.ndarray]:
        missing = sorted({int(i) for i in indices} - set(self.values))
        if missing:
            for i, eigs in zip(missing, self.model.eigenvalues(self.speeds[missing])):
                self.values[i] = eigs
            self.solves += len(missing)
        return [self.values[int(i)] for i in indices]

    def count(self, index: int) -> int:
        return unstable_count(self.at([index])[0])

    def abscissa(self, index: int) -> float:
        """Largest real part at a grid speed already solved."""
        return float(self.values[index].real.max())

    def humps(self, below: int) -> tuple[int, ...]:
        """The CHECK_HUMPS highest local maxima of the largest real part strictly inside (0, below),
        from a scan that solved every grid speed up to ``below``."""
        if below < 3:
            return ()
        alpha = np.array([self.abscissa(i) for i in range(below)])
        inner = np.arange(1, below - 1)
        peaks = inner[(alpha[inner] >= alpha[inner - 1]) & (alpha[inner] >= alpha[inner + 1])]
        return tuple(int(m) for m in peaks[np.argsort(-alpha[peaks])][:CHECK_HUMPS])


def _fastest_growing(eigs: np.ndarray) -> complex:
    unstable = np.flatnonzero(unstable_mask(eigs))
    pick = unstable[np.argmax(eigs.real[unstable])]
    chosen = eigs[pick]
    return complex(chosen.conjugate() if chosen.imag < 0 else chosen)


def _unstable_at_start(spectra: _Spectra) -> FirstOnset:
    s = _fastest_growing(spectra.at([0])[0])
    return FirstOnset("unstable", float(spectra.speeds[0]), abs(s.imag) / (2 * math.pi),
                      solves=spectra.solves)


def _scan(spectra: _Spectra, bisect: bool, route: str) -> FirstOnset:
    first = _first_unstable_index(spectra)
    if first is None:
        return FirstOnset("none", math.nan, math.nan, None, route, spectra.humps(spectra.speeds.size),
                          spectra.solves)
    if first == 0:
        return replace(_unstable_at_start(spectra), route=route)
    pencil = Pencil(spectra.model)
    crossing = None if bisect else _located(pencil, spectra, first)
    if crossing is None:
        U, kind, f_hz, crossing = _bisected(spectra, pencil, first)
    else:
        U, kind, f_hz = crossing.U, crossing.kind, crossing.omega / (2 * math.pi)
    return FirstOnset(kind, U, f_hz, crossing, route, spectra.humps(first), spectra.solves)


# The scan solves this many grid speeds per stacked call, from the lowest up.
_SCAN_BLOCK = 8


def _first_unstable_index(spectra: _Spectra) -> int | None:
    """Lowest grid index with an unstable eigenvalue."""
    end = spectra.speeds.size
    for first in range(0, end, _SCAN_BLOCK):
        block = list(range(first, min(first + _SCAN_BLOCK, end)))
        for i, eigs in zip(block, spectra.at(block)):
            if unstable_count(eigs) > 0:
                return i
    return None


def _crossing_from(pencil: Pencil, U: float, s: complex, q: np.ndarray, scale: float) -> Crossing | None:
    """Newton on the crossing condition from an eigenvalue s with shape q (model coordinates)."""
    v = pencil.scaled(np.asarray(q, dtype=complex))
    if is_oscillatory(s, scale):
        found = refine_flutter(pencil, U, abs(s.imag), v if s.imag >= 0 else v.conj())
        if found is not None and found.omega > ZERO_RTOL * scale:
            return found
    return refine_divergence(pencil, U, v.real if np.linalg.norm(v.real) >= np.linalg.norm(v.imag) else v.imag)


def _crossings_below(pencil: Pencil, spectra: _Spectra, hi: float, lo: float) -> Crossing | None:
    """The lowest up-crossing in (lo, hi] of the modes unstable at the speed ``hi``, by Newton from
    each of them (None when no Newton lands there)."""
    eigs, vecs = eigensystem(spectra.model.state_matrix(hi), vectors=True)
    spectra.solves += 1
    scale = float(spectral_scale(eigs))
    growing = unstable_mask(eigs, scale)
    oscillating = np.abs(eigs.imag) > ZERO_RTOL * scale
    found = []
    for i in np.flatnonzero(growing & oscillating & (eigs.imag > 0)):
        crossing = _crossing_from(pencil, hi, complex(eigs[i]), vecs[:pencil.n, i], scale)
        if crossing is not None and lo < crossing.U <= hi * (1 + 1e-12) and crossing.slope.real > 0:
            found.append(crossing)
    if np.any(growing & ~oscillating) and not pencil.sparse:
        # divergences: the roots of det K(U) there (Newton from a mode jumps between the close
        # roots of a long train's band)
        found += [c for c in divergence_speeds(pencil, lo, hi) if c.slope.real > 0]
    return min(found, key=lambda c: c.U) if found else None


# The crossing in a grid interval is sought where the reference bisection of the unstable count
# goes: its first _GUIDE_STEPS halvings are taken (one solve each), so that a mode that crosses
# and restabilises inside the interval, and holds a midpoint, is not passed over; then Newton
# gives the lowest crossing of the modes unstable at the top of the remaining bracket.
_GUIDE_STEPS = 3


def _located(pencil: Pencil, spectra: _Spectra, index: int) -> Crossing | None:
    """The first up-crossing between grid speeds index - 1 and index (None if Newton misses it)."""
    lo, hi = float(spectra.speeds[index - 1]), float(spectra.speeds[index])
    for _ in range(_GUIDE_STEPS):
        mid = 0.5 * (lo + hi)
        spectra.solves += 1
        if unstable_count(eigensystem(spectra.model.state_matrix(mid))) > 0:
            hi = mid
        else:
            lo = mid
    return _crossings_below(pencil, spectra, hi, lo)


def _bisected(spectra: _Spectra, pencil: Pencil, index: int) -> tuple[float, str, float, Crossing | None]:
    """The old route: bisection of the unstable count in the bracket, then the mode just past."""
    model = spectra.model
    lo, hi = float(spectra.speeds[index - 1]), float(spectra.speeds[index])
    while hi - lo > max(BISECTION_RTOL * abs(hi), BISECTION_ATOL):
        mid = 0.5 * (lo + hi)
        spectra.solves += 1
        if unstable_count(eigensystem(model.state_matrix(mid))) > 0:
            hi = mid
        else:
            lo = mid
    eigs, vecs = eigensystem(model.state_matrix(hi), vectors=True)
    spectra.solves += 1
    scale = float(spectral_scale(eigs))
    unstable = np.flatnonzero(unstable_mask(eigs, scale))
    newest = unstable[np.argmin(eigs.real[unstable])]
    s = complex(eigs[newest])
    kind = "flutter" if is_oscillatory(s, scale) else "divergence"
    crossing = _crossing_from(pencil, 0.5 * (lo + hi), s, vecs[:pencil.n, newest], scale)
    return 0.5 * (lo + hi), kind, abs(s.imag) / (2 * math.pi) if kind == "flutter" else 0.0, crossing


#: Bisection (the reference route) stops when the bracket is below this fraction of the speed.
BISECTION_RTOL = 1e-7
BISECTION_ATOL = 1e-9  # m/s, for onsets at (nearly) zero speed


@one_blas_thread
def scan_first_onset(model: SpeedModel, speeds: np.ndarray, *, bisect: bool = False) -> FirstOnset:
    """The first onset by scanning the grid from its lowest speed (no neighbour needed).

    The eigenvalues are solved at the grid speeds, lowest first, until one is
    unstable; the crossing in the interval below it is located by Newton from
    the unstable modes there, or by bisection of the unstable count (to 1e-7
    relative) when ``bisect`` is true or Newton does not land in the interval.
    With ``bisect`` this is the exhaustive scan-and-bisection route, the
    reference the continuation is tested against.
    """
    return _from_start(_scan(_Spectra(model, speeds), bisect, "scan"), model, speeds)


def _from_start(onset: FirstOnset, model: SpeedModel, speeds: np.ndarray) -> FirstOnset:
    """An onset within the rounding of a first speed with rigid-body modes is that speed (`start_speed`)."""
    if onset.kind in ("flutter", "divergence") and start_speed(model, speeds, onset.U) is not None:
        return replace(onset, kind="divergence", U=float(speeds[0]), f_hz=0.0)
    return onset


# ---- continuation from a neighbouring train -------------------------------------------------
#: The global check watches the CHECK_HUMPS highest local maxima of the largest real part
#: below the onset, where a branch that comes close to the axis would cross first: it solves
#: the spectrum at each maximum's grid speed and its two neighbours, and moves the maximum to
#: the highest of the three for the next train.
CHECK_HUMPS = 2


def _watched(humps: Sequence[int], below: int) -> list[int]:
    return sorted({j for m in humps for j in (m - 1, m, m + 1) if 0 < j < below})


def _moved(humps: Sequence[int], spectra: _Spectra, below: int) -> tuple[int, ...]:
    out = []
    for m in humps:
        window = [j for j in (m - 1, m, m + 1) if 0 < j < below]
        if window:
            top = max(window, key=spectra.abscissa)
            if top not in out:
                out.append(top)
    return tuple(out)


def _refined(pencil: Pencil, seed: Crossing) -> Crossing | None:
    if seed.kind == "flutter":
        return refine_flutter(pencil, seed.U, seed.omega, seed.vector)
    return refine_divergence(pencil, seed.U, seed.vector.real)


# A continued crossing that fails the global check because another branch is unstable below
# it is replaced by that branch's crossing (Newton from its modes), and checked again, at most
# this many times before the grid is scanned.
_MAX_SWITCHES = 3


def _checked(pencil: Pencil, spectra: _Spectra, found: Crossing, humps: Sequence[int], known_below: float,
             guided: bool = False) -> FirstOnset | int | str:
    """The global check of a candidate crossing.

    Checked are the first grid speed, every grid speed from two below the
    neighbour's onset ``known_below`` (below which the neighbour was stable)
    up to the candidate's interval, the watched humps below that, and the grid
    speed above the candidate. Returns the onset when it passes; the lowest
    checked grid index where the train is already unstable, when another
    branch crosses first; or why else it fails. ``guided``: the crossing in the
    candidate's grid interval is located as a scan would (`_located`), not
    taken from the candidate.
    """
    speeds = spectra.speeds
    k = int(np.searchsorted(speeds, found.U))  # speeds[k - 1] < U <= speeds[k]
    # the neighbour was stable below its own onset; above it (a candidate that rose) is new ground
    start = max(1, min(k - 2, int(np.searchsorted(speeds, known_below)) - 2))
    check = sorted({0, *range(start, k + 1), *_watched(humps, start)})
    eigs = dict(zip(check, spectra.at(check)))
    below = [i for i in check if i < k and unstable_count(eigs[i]) > 0]
    if below:
        return below[0]
    count = unstable_count(eigs[k])
    if count == 0:  # a window between two grid speeds, which the grid scan does not see
        return "check failed"
    scale = float(spectral_scale(eigs[k]))
    if found.kind == "flutter" and found.omega <= ZERO_RTOL * scale:
        return "newton failed"
    middle = 0.5 * (speeds[k - 1] + speeds[k])
    if not guided and count == (2 if found.kind == "flutter" else 1) and found.U > middle:
        # the scan's bisection looks at the interval's middle first: a mode unstable there, below
        # the candidate, crossed and restabilised inside the interval, and the bisection takes it
        spectra.solves += 1
        guided = unstable_count(eigensystem(spectra.model.state_matrix(float(middle)))) > 0
    if guided or count != (2 if found.kind == "flutter" else 1):
        # other modes cross in the same interval: locate the crossing there as the scan does
        lowest = _located(pencil, spectra, k)
        if lowest is None:
            return "newton failed"
        found = lowest
    return FirstOnset(found.kind, found.U, found.omega / (2 * math.pi), found, "continued",
                      _moved(humps, spectra, start), spectra.solves)


def _continued(model: SpeedModel, speeds: np.ndarray, seeds: Sequence[Crossing], humps: Sequence[int],
               spectra: _Spectra, known_below: float) -> FirstOnset | str:
    """A seed's crossing continued to this train, or why not ("newton failed", "check failed").

    The seeds are tried in turn until Newton converges to an up-crossing in
    the speed range. When the check finds another branch unstable below it,
    that branch's crossing is taken instead (route ``"switched"``) and checked.
    """
    pencil = Pencil(model)
    for seed in seeds:
        found = _refined(pencil, seed)
        if found is not None and found.slope.real > 0 and speeds[0] < found.U <= speeds[-1]:
            break
    else:
        return "newton failed"
    result = _checked(pencil, spectra, found, humps, known_below)
    for _ in range(_MAX_SWITCHES):
        if not isinstance(result, int):
            break
        found = _crossings_below(pencil, spectra, float(speeds[result]), float(speeds[0]))
        if found is None:
            return "check failed"
        # a branch found unstable below is no continuation: its interval is searched as a scan would
        result = _checked(pencil, spectra, found, humps, known_below, guided=True)
        if isinstance(result, FirstOnset):
            result = replace(result, route="switched")
    if isinstance(result, int):
        return "check failed"
    return result


@one_blas_thread
def first_onset(model: SpeedModel, speeds: np.ndarray, *, seed: Crossing | Sequence[Crossing] | None = None,
                humps: Sequence[int] = (), known: dict[int, np.ndarray] | None = None,
                known_below: float | None = None) -> FirstOnset:
    """The first onset of a train on a sorted speed grid, continued from a neighbour's when given.

    With a ``seed`` (a neighbouring train's crossing) Newton's method on the
    crossing condition gives this train's crossing from it in a few solves;
    it is accepted when the global check passes: the train is stable at the
    first grid speed, at the grid speed just below the crossing and around
    the neighbour's ``humps`` below it (where another branch would cross
    first), and unstable at the grid speed just above (so the grid scan would
    report the same interval, where the lowest crossing is taken). Otherwise,
    or without a seed, the grid is scanned (`scan_first_onset`). ``seed`` may
    be a sequence of crossings, tried in turn. ``known_below`` is the lowest
    onset of the neighbours (default the last seed's): every grid speed from
    two below it up to the crossing is checked. ``known`` holds spectra already
    solved at grid indices (a map's eigenvalues); when they cover the grid the
    scan costs nothing more and is taken directly.
    """
    return _from_start(_first_onset(model, speeds, seed, humps, known, known_below), model, speeds)


def _first_onset(model: SpeedModel, speeds: np.ndarray, seed, humps, known, known_below) -> FirstOnset:
    spectra = _Spectra(model, speeds, known)
    if spectra.count(0) > 0:
        return _unstable_at_start(spectra)
    route = "scan"
    seeds = [seed] if isinstance(seed, Crossing) else list(seed or ())
    if seeds and len(spectra.values) < speeds.size:
        below = seeds[-1].U if known_below is None else known_below
        found = _continued(model, speeds, seeds, humps, spectra, below)
        if isinstance(found, FirstOnset):
            return found
        route = found
    return _scan(spectra, False, route)


@one_blas_thread
def first_onsets(models: Sequence[SpeedModel], speeds: np.ndarray, parents: Sequence[int | None], *,
                 known: Sequence[dict[int, np.ndarray]] | None = None,
                 neighbours: Sequence[Sequence[int]] | None = None) -> list[FirstOnset]:
    """First onsets of a sequence of trains, each continued from a neighbour's.

    ``parents[i]`` is the index (< i) of the train whose onset seeds train
    ``i`` (a grid neighbour in a map), or None to scan. ``neighbours[i]`` are
    further earlier trains next to it (in a map, the one in the row above):
    their crossings are further seeds, their humps are watched too, and the
    check covers every grid speed from two below the lowest of their onsets.
    When a train's check finds an instability below its continued onset
    (another branch now crosses first), its ancestors, which were continued on
    the old branch, are scanned again, nearest first, until one whose result
    stands. ``known[i]`` are spectra of train ``i`` already solved at grid
    indices.
    """
    results: list[FirstOnset] = []
    for i, model in enumerate(models):
        parent = parents[i]
        if parent is not None and not 0 <= parent < i:
            raise InputError(f"parents[{i}] = {parent!r} must be an earlier index or None")
        given = None if known is None else known[i]
        # a train of another length (n_cars swept) is no neighbour
        if parent is not None and models[parent].M.shape != model.M.shape:
            parent = None
        others = [j for j in (() if neighbours is None else neighbours[i])
                  if 0 <= j < i and j != parent and models[j].M.shape == model.M.shape]
        if parent is None:
            result = first_onset(model, speeds, known=given)
        else:
            grandparent = parents[parent]
            seeds = _predicted(results[parent], None if grandparent is None else results[grandparent])
            seeds += [results[j].crossing for j in others if results[j].crossing is not None]
            onsets_near = [results[j].U for j in (parent, *others) if math.isfinite(results[j].U)]
            humps = tuple(dict.fromkeys(m for j in (parent, *others) for m in results[j].humps))
            result = first_onset(model, speeds, seed=seeds, humps=humps, known=given,
                                 known_below=min(onsets_near) if onsets_near else None)
        results.append(result)
        if (result.route in ("check failed", "switched") and parent is not None
                and _below(result, results[parent], speeds)):
            _backtrack(models, speeds, parents, results, parent)
    return results


def _predicted(parent: FirstOnset, grandparent: FirstOnset | None) -> list[Crossing]:
    """Seeds for a train from its parent's crossing: the secant extrapolation through the
    grandparent's first (a second-order predictor), then the parent's crossing itself."""
    if parent.crossing is None:
        return []
    seeds = [parent.crossing]
    before = None if grandparent is None else grandparent.crossing
    if before is not None and before.kind == parent.crossing.kind:
        U = 2 * parent.crossing.U - before.U
        omega = 2 * parent.crossing.omega - before.omega
        if U > 0 and omega >= 0:
            seeds.insert(0, replace(parent.crossing, U=U, omega=omega))
    return seeds


def _below(result: FirstOnset, parent: FirstOnset, speeds: np.ndarray) -> bool:
    """True when a train's onset lies below the grid speeds its parent's check covered (the two
    under the parent's onset): a branch there could have been unstable in the parent too."""
    if not math.isfinite(result.U):
        return False
    if not math.isfinite(parent.U):
        return True
    return int(np.searchsorted(speeds, result.U)) < int(np.searchsorted(speeds, parent.U)) - 2


def _backtrack(models, speeds, parents, results, index) -> None:
    """Scan again the continued ancestors of the last train, whose check found a lower branch,
    nearest first, until one whose result stands."""
    while index is not None and results[index].route in ("continued", "switched"):
        rescanned = scan_first_onset(models[index], speeds)
        same = (rescanned.kind == results[index].kind
                and abs(rescanned.U - results[index].U) <= 1e-6 * max(1.0, abs(rescanned.U)))
        results[index] = replace(rescanned, route="rescanned", solves=rescanned.solves + results[index].solves)
        if same:
            return
        index = parents[index]


# ---- every loss of stability on a grid (``onsets``) --------------------------------------------
@dataclass(frozen=True, eq=False)
class Loss:
    """One loss of stability found on a speed grid.

    ``kind`` is ``"flutter"``, ``"divergence"`` or ``"unstable"`` (already
    unstable at the grid's first speed ``U``, with the fastest-growing mode).
    ``eigenvalue`` is the critical eigenvalue just past the onset (1/s),
    ``omega`` its frequency (rad/s, 0 when it is real) and ``shape`` its mode
    shape q in the model's coordinates (m, rad).
    """

    kind: str
    U: float
    eigenvalue: complex
    omega: float
    shape: np.ndarray


# A located crossing is reported with its eigenvalue this far past it (relative), where the
# mode already grows: as the bisection's upper bracket did.
_PAST_RTOL = 1e-7


def _loss_past(pencil: Pencil, crossing: Crossing) -> Loss:
    past = crossing.U * (1 + _PAST_RTOL) + BISECTION_ATOL
    predicted = crossing.eigenvalue + crossing.slope * (past - crossing.U)
    refined = refine_eigenvalue(pencil, past, predicted, crossing.vector)
    s, v = refined if refined is not None else (predicted, crossing.vector)
    if crossing.kind == "divergence":
        return Loss("divergence", crossing.U, complex(s.real), 0.0, pencil.shape(v.real.astype(complex)))
    return Loss("flutter", crossing.U, complex(s), abs(s.imag), pencil.shape(v))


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
    size = _norm1(K)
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
    size = _norm1(K)
    eps = np.finfo(float).eps
    if size == 0 or np.linalg.svd(K, compute_uv=False)[-1] > K.shape[0] * eps * size:
        return None
    linear, quadratic = (_norm1(np.asarray(X.toarray() if hasattr(X, "toarray") else X)) for X in (model.K1, model.K2))
    resolution = max(math.sqrt(eps * size / quadratic) if quadratic else 0.0,
                     eps * size / linear if linear else 0.0)
    return U0 if U - U0 <= _ROOT_RESOLUTIONS * resolution else None


def _crossings_in(pencil: Pencil, model: SpeedModel, lo: float, hi: float, upper: np.ndarray,
                  divergences: list[Crossing]) -> tuple[list[Crossing], float]:
    """Every crossing in (lo, hi]: flutters by Newton from the complex modes unstable at hi
    (``upper`` is the spectrum there; duplicates merged), divergences from
    ``divergence_speeds``."""
    eigs = upper
    scale = float(spectral_scale(eigs))
    found: list[Crossing] = [c for c in divergences if lo < c.U <= hi]
    oscillating = np.abs(eigs.imag) > ZERO_RTOL * scale
    if not np.any(unstable_mask(eigs, scale) & oscillating):  # no flutter here: no vectors needed
        return sorted(found, key=lambda c: c.U), scale
    eigs, vecs = eigensystem(model.state_matrix(hi), vectors=True)
    oscillating = np.abs(eigs.imag) > ZERO_RTOL * scale
    for i in np.flatnonzero(unstable_mask(eigs, scale) & oscillating & (eigs.imag > 0)):
        crossing = refine_flutter(pencil, hi, float(eigs[i].imag), pencil.scaled(vecs[:pencil.n, i]))
        if crossing is None or not lo < crossing.U <= hi * (1 + 1e-12):
            continue
        if not any(c.kind == crossing.kind and abs(c.U - crossing.U) <= 1e-8 * max(1.0, crossing.U)
                   and abs(c.omega - crossing.omega) <= 1e-8 * scale for c in found):
            found.append(crossing)
    return sorted(found, key=lambda c: c.U), scale


def _bisected_losses(model: SpeedModel, lo: float, hi: float, count_lo: int, count_hi: int) -> list[Loss]:
    """The reference route: bisect for each rise of the unstable count in [lo, hi]."""
    out = []
    while count_hi > count_lo:
        a, b = lo, hi
        while b - a > max(BISECTION_RTOL * abs(b), BISECTION_ATOL):
            mid = 0.5 * (a + b)
            if unstable_count(eigensystem(model.state_matrix(mid))) > count_lo:
                b = mid
            else:
                a = mid
        eigs, vecs = eigensystem(model.state_matrix(b), vectors=True)
        scale = float(spectral_scale(eigs))
        unstable = np.flatnonzero(unstable_mask(eigs, scale))
        newest = unstable[np.argmin(eigs.real[unstable])]
        partner = unstable[np.argmin(np.abs(eigs[unstable] - eigs[newest].conjugate()))]
        chosen = newest if eigs[newest].imag >= 0 else partner
        s = complex(eigs[chosen])
        kind = "flutter" if is_oscillatory(s, scale) else "divergence"
        shape = vecs[:model.M.shape[0], chosen]
        if kind == "flutter":
            out.append(Loss(kind, 0.5 * (a + b), s, abs(s.imag), shape))
        else:
            out.append(Loss(kind, 0.5 * (a + b), complex(s.real), 0.0, shape.real.astype(complex)))
        lo, count_lo = b, unstable_count(eigs)
        if b >= hi:
            break
    return out


def _unstable_loss(model: SpeedModel, U: float) -> Loss:
    eigs, vecs = eigensystem(model.state_matrix(U), vectors=True)
    scale = float(spectral_scale(eigs))
    unstable = np.flatnonzero(unstable_mask(eigs, scale) & (eigs.imag >= 0))
    pick = unstable[np.argmax(eigs.real[unstable])]
    s = complex(eigs[pick])
    return Loss("unstable", float(U), s, abs(s.imag) if is_oscillatory(s, scale) else 0.0,
                vecs[:model.M.shape[0], pick])


@one_blas_thread
def losses(model: SpeedModel, speeds: np.ndarray, *, bisect: bool = False) -> list[Loss]:
    """Every loss of stability on a sorted speed grid, in ascending speed.

    The unstable count is solved at every grid speed (stacked); in each
    interval where it rises, the crossings are located: flutters by Newton
    from the complex modes unstable at its upper end, divergences as the real
    roots of det K(U) (`divergence_speeds`). They are accepted when they are
    all losses (no mode restabilises there) and account for the whole rise (a
    flutter pair counts two); otherwise, or with ``bisect``, the rise is
    bisected (the reference route). A train unstable at the first
    speed gives a first loss of kind ``"unstable"``.
    """
    spectra = model.eigenvalues(speeds)
    counts = unstable_count(spectra)
    out: list[Loss] = []
    if counts[0] > 0:
        out.append(_unstable_loss(model, float(speeds[0])))
    pencil = Pencil(model)
    rising = np.flatnonzero(np.diff(counts) > 0)
    divergences = [] if bisect or rising.size == 0 else divergence_speeds(pencil, float(speeds[0]), float(speeds[-1]))
    for i in rising:
        lo, hi = float(speeds[i]), float(speeds[i + 1])
        rise = int(counts[i + 1] - counts[i])
        if not bisect:
            crossings, scale = _crossings_in(pencil, model, lo, hi, spectra[i + 1], divergences)
            ups = [c for c in crossings if c.slope.real > 0]
            # accepted when the crossings are all losses and account for the whole rise
            if len(ups) == len(crossings) and sum(2 if c.kind == "flutter" else 1 for c in ups) == rise:
                out.extend(_loss_past(pencil, c) for c in ups)
                continue
        out.extend(_bisected_losses(model, lo, hi, int(counts[i]), int(counts[i + 1])))
    if counts[0] == 0 and out and start_speed(model, speeds, out[0].U) is not None:
        # the rigid-body modes' zero eigenvalues start growing at the first speed (`start_speed`)
        at_start = [loss for loss in out if start_speed(model, speeds, loss.U) is not None]
        first = min(at_start, key=lambda loss: abs(loss.eigenvalue.imag))
        out = [replace(first, kind="divergence", U=float(speeds[0]), omega=0.0,
                       eigenvalue=complex(first.eigenvalue.real))] + out[len(at_start):]
    return out


# ---- long trains: shift-invert where the critical modes are predicted --------------------------
#: A long train's spectra are checked densely (at the grid speeds around its onset) up to this
#: many first-order states; beyond it a dense solve of 4N x 4N costs more than the whole search.
DENSE_CHECK_STATES = 1000
#: The short train whose dense spectrum predicts the long train's critical modes: its end-car
#: modes are those of the long train to exponential accuracy in the length, and its band modes
#: sample the same bands.
PREDICTOR_CARS = 40
# Shifts per grid speed: the short train's rightmost modes and those nearest s = 0 (a
# divergence is preceded by a mode whose frequency falls to zero) and the infinite train's
# rightmost Bloch waves; eigenvalues found near each shift. (The long train's own rightmost
# mode at the previous speed is no good shift: inside a band its modes differ in real part
# by less than their spacing, and Arnoldi there takes 30x longer.)
_SHIFTS_RIGHTMOST = 3
_SHIFTS_NEAR_ZERO = 2
_SHIFTS_BLOCH = 2
_EIGENVALUES_PER_SHIFT = 6
_BLOCH_K = np.linspace(0.0, math.pi, 61)


def _bloch_eigenvalues(params, without, U: float) -> np.ndarray:
    """Eigenvalues s of the infinite train's unit cell, s^2 M + s C(k) + K(k), over k in [0, pi]."""
    blocks = bloch_blocks(params.replace(U=U), without=without)
    return (1j * companion_roots(blocks.M, blocks.damping(_BLOCH_K), blocks.stiffness(_BLOCH_K))).ravel()


def _predicted_shifts(params, without, short: SpeedModel, U: float) -> tuple[list[complex], float]:
    eigs = short.eigenvalues([U])[0]
    scale = float(spectral_scale(eigs))
    upper = eigs[eigs.imag >= 0]
    shifts = list(upper[np.argsort(-upper.real)][:_SHIFTS_RIGHTMOST])
    shifts += list(upper[np.argsort(np.abs(upper))][:_SHIFTS_NEAR_ZERO])
    bloch = _bloch_eigenvalues(params, without, U)
    bloch = bloch[bloch.imag >= 0]
    shifts += list(bloch[np.argsort(-bloch.real)][:_SHIFTS_BLOCH])
    distinct: list[complex] = []
    for s in shifts:
        if all(abs(s - t) > 1e-6 * scale for t in distinct):
            distinct.append(complex(s))
    return distinct, scale


def _near_shifts(model: SpeedModel, U: float, shifts: list[complex]) -> tuple[np.ndarray, np.ndarray]:
    """The long train's eigenvalues (and q-shapes) near each shift, by shift-invert Arnoldi."""
    mats = model.matrices(U)
    values, shapes = [], []
    for sigma in shifts:
        # a shift on an eigenvalue of the long train itself would make P(sigma) singular
        for nudge in (0.0, 1e-7, 1e-5):
            try:
                s, q = eigenvalues_near(mats, sigma * (1 + nudge) + nudge, _EIGENVALUES_PER_SHIFT, vectors=True)
                break
            except (RuntimeError, np.linalg.LinAlgError):
                continue
        else:
            raise RuntimeError(f"shift-invert found no eigenvalues near the predicted mode {sigma!r} "
                               f"at U = {U} m/s")
        values.append(s)
        shapes.append(q)
    values, shapes = np.concatenate(values), np.concatenate(shapes, axis=1)
    # the same eigenvalue found near two shifts counts once: the same value and the same shape
    # (a train's nearly double eigenvalues, as of modes symmetric and antisymmetric about its
    # middle, differ in shape)
    keep: list[int] = []
    unit = shapes / np.linalg.norm(shapes, axis=0)
    for i in np.argsort(values.real):
        if all(abs(values[i] - values[j]) > 1e-9 * max(1.0, abs(values[i]))
               or abs(np.vdot(unit[:, i], unit[:, j])) < 0.99 for j in keep):
            keep.append(int(i))
    return values[keep], shapes[:, keep]


@one_blas_thread
def long_first_onset(params, speeds: np.ndarray, without: tuple[str, ...] = (), *,
                     dense_check: bool = True) -> FirstOnset:
    """The first onset of a long train (identical cars) with banded solves only.

    At each grid speed, lowest first, the long train's eigenvalues are found
    by shift-invert Arnoldi (`trainss.solvers.eigenvalues_near`) near the
    modes where an instability is predicted (`_predicted_shifts`); the first
    speed where one grows brackets the onset, which Newton's method locates
    on the banded crossing condition. Up to `DENSE_CHECK_STATES` states the
    result is checked by dense spectra at the grid speeds around it, and the
    grid is scanned densely if the check fails (route ``"dense"``);
    ``dense_check=False`` leaves the banded result as it is (for testing it).
    """
    model = speed_model(params, without=without, sparse=True)
    short = speed_model(params.replace(n_cars=min(PREDICTOR_CARS, params.n_cars)), without=without)
    pencil = Pencil(model)
    found_at = None
    for j, U in enumerate(speeds):
        shifts, scale = _predicted_shifts(params, without, short, float(U))
        values, shapes = _near_shifts(model, float(U), shifts)
        growing = unstable_mask(values, scale)
        for i in np.flatnonzero(growing):
            # Arnoldi's values carry more round-off than a dense solve: polish the suspects by Newton
            polished = refine_eigenvalue(pencil, float(U), complex(values[i]), pencil.scaled(shapes[:, i]))
            if polished is not None and abs(polished[0] - values[i]) <= 1e-6 * scale:
                values[i], shapes[:, i] = polished[0], pencil.shape(polished[1])
        growing = unstable_mask(values, scale)
        if growing.any():
            found_at = j
            break
    if found_at is None:
        result = FirstOnset("none", math.nan, math.nan)
    elif found_at == 0:
        pick = np.flatnonzero(growing)[np.argmax(values[growing].real)]
        s = complex(values[pick])
        result = FirstOnset("unstable", float(speeds[0]), abs(s.imag) / (2 * math.pi), route="long",
                            fastest=(s, shapes[:, pick]))
    else:
        lo, hi = float(speeds[found_at - 1]), float(speeds[found_at])
        crossings = []
        for i in np.flatnonzero(growing & (values.imag >= -ZERO_RTOL * scale)):
            crossing = _crossing_from(pencil, hi, complex(values[i]), shapes[:, i], scale)
            if crossing is not None and lo < crossing.U <= hi * (1 + 1e-12) and crossing.slope.real > 0:
                crossings.append(crossing)
        if not crossings:
            raise RuntimeError(f"Newton did not locate the onset between {lo} and {hi} m/s")
        c = min(crossings, key=lambda c: c.U)
        result = FirstOnset(c.kind, c.U, c.omega / (2 * math.pi), c, "long")
    if dense_check and 4 * params.n_cars <= DENSE_CHECK_STATES:
        result = _dense_checked(params, speeds, without, result)
    return result


def _dense_checked(params, speeds: np.ndarray, without, result: FirstOnset) -> FirstOnset:
    """Dense spectra at the grid speeds around a long train's onset, and just below it.

    The train must be stable at the grid speed below the onset and just below
    the onset itself (no other mode crossed first in the same interval), and
    unstable at the grid speed above; otherwise the grid is scanned densely
    (route ``"dense"``).
    """
    dense = speed_model(params, without=without)
    if result.kind == "none":
        points, expected = speeds[-1:], [False]
    elif result.kind == "unstable":
        points, expected = speeds[:1], [True]
    else:
        k = int(np.searchsorted(speeds, result.U))
        points = np.array([speeds[k - 1], result.U * (1 - 1e-7), speeds[k]])
        expected = [False, False, True]
    unstable = [unstable_count(e) > 0 for e in dense.eigenvalues(points)]
    if unstable == expected:
        return replace(result, solves=len(points))
    return replace(scan_first_onset(dense, speeds), route="dense")


@one_blas_thread
def first_loss(params, speeds: np.ndarray, without: tuple[str, ...] = ()) -> Loss | None:
    """The first loss of stability of a train of any length on a sorted grid (None: stable).

    Up to DENSE_ONSET_STATES first-order states, or for cars that differ, the
    grid is scanned with dense spectra (`scan_first_onset`); longer trains of
    identical cars take the banded route (`long_first_onset`).
    """
    # the banded route's predictions (end-car and band modes) are the paper car's; a bogie train is
    # scanned densely at any length
    dense_route = (4 * params.n_cars <= DENSE_ONSET_STATES or not params.is_uniform
                   or isinstance(params, BogieTrainParameters))
    if dense_route:
        model = speed_model(params, without=without)
        found = scan_first_onset(model, speeds)
    else:
        model = speed_model(params, without=without, sparse=True)
        found = long_first_onset(params, speeds, without)
    if found.kind == "none":
        return None
    if found.kind == "unstable":
        if found.fastest is None:
            return _unstable_loss(speed_model(params, without=without), float(speeds[0]))
        s, q = found.fastest
        return Loss("unstable", float(speeds[0]), s, abs(s.imag) if found.f_hz > 0 else 0.0, q)
    if found.route == "dense" or dense_route or found.crossing is None:
        model = speed_model(params, without=without)
    if found.crossing is None:  # bisected without a Newton crossing: the mode just past it
        loss = _bisected_losses(model, float(speeds[np.searchsorted(speeds, found.U) - 1]),
                                float(speeds[np.searchsorted(speeds, found.U)]), 0, 1)[0]
    else:
        loss = _loss_past(Pencil(model), found.crossing)
    if start_speed(model, speeds, loss.U) is not None:
        return replace(loss, kind="divergence", U=float(speeds[0]), omega=0.0,
                       eigenvalue=complex(loss.eigenvalue.real))
    return loss


#: `first_loss` scans densely up to this many first-order states (4N); a dense scan of a
#: 50-car train costs about as much as the banded route.
DENSE_ONSET_STATES = 200
