"""H-infinity synthesis by a verified gamma-bisection, and the H-infinity norm by Hamiltonian tests.

The generalized plant (design model, sigma-shifted, scaled units) has
w = (the filters' white noise, the sensor noise), z the weighted performance,
D11 = 0, D12 of full column rank (the force weight) and D21 of full row rank
(the noise). After normalising D12' D12 = I and D21 D21' = I, a controller
with ||T_zw||_inf < gamma exists if and only if the two Riccati equations of
the H-infinity problem have stabilizing solutions X, Y >= 0 with
rho(X Y) < gamma^2 (Doyle, Glover, Khargonekar and Francis, IEEE TAC 34, 1989;
Zhou, Doyle and Glover, *Robust and Optimal Control*, 1996, ch. 17, for the
cross terms D12' C1 and B1 D21'). That test is monotone in gamma, so gamma is
bisected on it; at every gamma it passes, the central controller is built and
the closed loop's norm is checked independently (stable, and its Hamiltonian
at gamma has no eigenvalue on the imaginary axis), and a gamma whose
controller fails the check counts as infeasible. The controller returned is
that of gamma = (1 + BACKOFF) gamma_opt: at the optimum itself the central
controller is singular.

`hinf_norm` is the Boyd-Balakrishnan-Bruinsma-Steinbuch iteration: the
imaginary-axis eigenvalues of the Hamiltonian at a lower bound give the
frequency intervals where the gain exceeds it, whose midpoints raise the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .._critical import eigensystem
from ..errors import InputError
from .loops import decays

__all__ = []

BACKOFF = 0.01          # the returned controller's gamma is 1 % above the bisected optimum
GAMMA_RTOL = 1e-4       # the bisection stops when hi / lo < 1 + GAMMA_RTOL
_IMAGINARY_RTOL = 1e-8  # an eigenvalue of a Hamiltonian with |Re| below this fraction of its size is imaginary
_PSD_RTOL = 1e-9
_NORM_RTOL = 1e-7
_LOWER_BOUND_POLES = 12
_RESIDUAL_RTOL = 1e-9   # a Riccati solution from the Schur route must satisfy its equation to this


@dataclass(frozen=True)
class GeneralizedPlant:
    """x' = A x + B1 w + B2 u, z = C1 x + D12 u, y = C2 x + D21 w + D22 u (D11 = 0)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    def closed_loop(self, controller) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C) of T_zw with a strictly proper controller (A_k, B_k, C_k)."""
        A_k, B_k, C_k = controller[:3]
        A = np.block([[self.A, self.B2 @ C_k], [B_k @ self.C2, A_k + B_k @ self.D22 @ C_k]])
        return A, np.vstack([self.B1, B_k @ self.D21]), np.hstack([self.C1, self.D12 @ C_k])


@dataclass(frozen=True)
class HinfSolution:
    """A verified H-infinity controller (strictly proper, in the generalized plant's frame).

    gamma_opt: the bisected optimum (within GAMMA_RTOL); gamma: that of the
    returned controller; achieved: its closed loop's ||T_zw||_inf (BBBS);
    bracket: the gamma range the bisection searched; steps: its Riccati tests.
    """

    A_k: np.ndarray
    B_k: np.ndarray
    C_k: np.ndarray
    gamma_opt: float
    gamma: float
    achieved: float
    bracket: tuple[float, float]
    steps: int


def _inverse_sqrt(R: np.ndarray) -> np.ndarray:
    values, vectors = np.linalg.eigh(0.5 * (R + R.T))
    return vectors @ np.diag(values ** -0.5) @ vectors.T


def _stabilizing_riccati(A, B1, B2, C1, D12, gamma) -> np.ndarray | None:
    """The stabilizing X >= 0 of the H-infinity X-equation (D12' D12 = I), or None when there is none."""
    n, m1, m2 = A.shape[0], B1.shape[1], B2.shape[1]
    B = np.hstack([B1, B2])
    R = scipy.linalg.block_diag(-gamma * gamma * np.eye(m1), np.eye(m2))
    S = np.hstack([np.zeros((n, m1)), C1.T @ D12])
    found: np.ndarray | None
    try:
        found = scipy.linalg.solve_continuous_are(A, B, C1.T @ C1, R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        # scipy's pencil solver refuses some well-posed equations (a solution X = 0, where its own test of
        # the pencil's eigenvalues misfires); the Hamiltonian's ordered Schur form solves them, and the
        # checks below judge its answer as scipy's
        found = _riccati_by_schur(A, B, C1.T @ C1, R, S)
    if found is None:
        return None
    X = 0.5 * (found + found.T)
    if not np.all(np.isfinite(X)):
        return None
    closed = A - B2 @ D12.T @ C1 + (B1 @ B1.T / gamma**2 - B2 @ B2.T) @ X
    # stabilizing: the closed Riccati matrix's spectrum off the imaginary axis, to the Hamiltonian's tolerance
    eigenvalues = eigensystem(closed)
    if not decays(eigenvalues + _IMAGINARY_RTOL * max(1.0, float(np.max(np.abs(eigenvalues))))):
        return None
    values = np.linalg.eigvalsh(X)
    if values.min() < -_PSD_RTOL * max(1.0, values.max()):
        return None
    return X


def _riccati_by_schur(A, B, Q, R, S) -> np.ndarray | None:
    """X of A'X + XA - (XB + S) R^-1 (B'X + S') + Q = 0 from the stable invariant subspace of its
    Hamiltonian (real Schur form, left half-plane first); None when it has no n-dimensional one."""
    n = A.shape[0]
    try:
        R_inv = np.linalg.inv(R)
        A_bar = A - B @ R_inv @ S.T
        H = np.block([[A_bar, -B @ R_inv @ B.T], [-(Q - S @ R_inv @ S.T), -A_bar.T]])
        _T, Z, stable = scipy.linalg.schur(H, output="real", sort="lhp")
        if stable != n:
            return None
        X = np.linalg.solve(Z[:n, :n].T, Z[n:, :n].T).T
    except (np.linalg.LinAlgError, ValueError):
        return None
    gain = X @ B + S
    quadratic = gain @ R_inv @ gain.T
    residual = A.T @ X + X @ A - quadratic + Q
    size = 2 * np.linalg.norm(A.T @ X) + np.linalg.norm(quadratic) + np.linalg.norm(Q)
    return X if np.linalg.norm(residual) <= _RESIDUAL_RTOL * max(size, np.finfo(float).tiny) else None


def _normalised(plant: GeneralizedPlant):
    iu, iy = _inverse_sqrt(plant.D12.T @ plant.D12), _inverse_sqrt(plant.D21 @ plant.D21.T)
    return (plant.A, plant.B1, plant.B2 @ iu, plant.C1, iy @ plant.C2, plant.D12 @ iu, iy @ plant.D21,
            iy @ plant.D22 @ iu, iu, iy)


def _central(normalised, gamma: float):
    """The central controller at gamma (in the original u, y), or None when the Riccati test fails."""
    A, B1, B2, C1, C2, D12, D21, D22, iu, iy = normalised
    X = _stabilizing_riccati(A, B1, B2, C1, D12, gamma)
    if X is None:
        return None
    Y = _stabilizing_riccati(A.T, C1.T, C2.T, B1.T, D21.T, gamma)
    if Y is None:
        return None
    if np.max(np.abs(np.linalg.eigvals(X @ Y))) >= gamma * gamma * (1 - 1e-12):
        return None
    F = -(D12.T @ C1 + B2.T @ X)
    L = -(B1 @ D21.T + Y @ C2.T)
    Z = np.linalg.inv(np.eye(A.shape[0]) - Y @ X / gamma**2)
    A_k = A + B1 @ B1.T @ X / gamma**2 + B2 @ F + Z @ L @ (C2 + D21 @ B1.T @ X / gamma**2)
    B_k = -Z @ L
    # the measurement's direct term D22 u, known to the controller, is taken out: u = K0 (y - D22 u)
    A_k = A_k - B_k @ D22 @ F
    return A_k, B_k @ iy, iu @ F


def _hamiltonian(A, B, C, gamma):
    return np.block([[A, B @ B.T / gamma**2], [-C.T @ C, -A.T]])


def _imaginary(eigenvalues: np.ndarray) -> np.ndarray:
    scale = max(1.0, float(np.max(np.abs(eigenvalues), initial=0.0)))
    return np.sort(np.abs(eigenvalues[np.abs(eigenvalues.real) <= _IMAGINARY_RTOL * scale].imag))


def is_below(A: np.ndarray, B: np.ndarray, C: np.ndarray, gamma: float) -> bool:
    """True when C (sI - A)^-1 B (A stable) has H-infinity norm below gamma: no imaginary Hamiltonian eigenvalue."""
    if not decays(eigensystem(A)):
        return False
    return _imaginary(np.linalg.eigvals(_hamiltonian(A, B, C, gamma))).size == 0


def _gain(A, B, C, omega: float) -> float:
    return float(np.linalg.norm(C @ np.linalg.solve(1j * omega * np.eye(A.shape[0]) - A, B), 2))


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[float, float]:
    """(||C (sI - A)^-1 B||_inf, the frequency of the peak in rad/s) of a stable strictly proper system."""
    eigenvalues = eigensystem(A)
    if not decays(eigenvalues):
        return math.inf, math.nan
    # a lower bound from the gain at rest and at the least damped poles' frequencies; BBBS raises it
    damping = np.abs(eigenvalues.real) / np.maximum(np.abs(eigenvalues), np.finfo(float).tiny)
    candidates = [0.0] + [abs(float(eigenvalues[i].imag)) for i in np.argsort(damping)[:_LOWER_BOUND_POLES]]
    gains = [_gain(A, B, C, w) for w in candidates]
    best = int(np.argmax(gains))
    bound, peak = gains[best], candidates[best]
    for _ in range(100):
        if bound == 0:
            return 0.0, 0.0
        crossings = _imaginary(np.linalg.eigvals(_hamiltonian(A, B, C, bound * (1 + 2 * _NORM_RTOL))))
        if crossings.size < 2:
            return bound, peak
        mids = 0.5 * (crossings[:-1] + crossings[1:])
        gains = [_gain(A, B, C, w) for w in mids]
        best = int(np.argmax(gains))
        if gains[best] <= bound * (1 + _NORM_RTOL):
            return bound, peak
        bound, peak = gains[best], float(mids[best])
    return bound, peak


def _verified(plant: GeneralizedPlant, normalised, gamma: float):
    controller = _central(normalised, gamma)
    if controller is None:
        return None
    A, B, C = plant.closed_loop(controller)
    return controller if is_below(A, B, C, gamma) else None


def hinf_synthesis(plant: GeneralizedPlant, gamma_start: float, where: str) -> HinfSolution:
    """Bisect gamma in (gamma_start / 1e4, gamma_start] (raised up to 1e3 gamma_start if needed).

    ``gamma_start`` is a gamma known to be achievable (e.g. the LQG loop's
    norm); ``where`` names the problem in the error raised when no gamma in
    the range gives a verified controller.
    """
    normalised = _normalised(plant)
    hi, lo = gamma_start, gamma_start * 1e-4
    steps, found = 0, None
    while found is None and hi <= 1e3 * gamma_start:
        found = _verified(plant, normalised, hi)
        steps += 1
        if found is None:
            lo, hi = hi, 2 * hi
    if found is None:
        raise InputError(f"method = 'hinf': no gamma in [{gamma_start:.4g}, {1e3 * gamma_start:.4g}] gives a "
                         f"verified H-infinity controller {where} (the Riccati test or the closed loop's norm "
                         "check fails at each, though the LQG loop reaches the lowest); use method='lqg' or "
                         "weights and field nearer the defaults")
    searched = (lo, hi)
    while hi / lo > 1 + GAMMA_RTOL:
        mid = math.sqrt(lo * hi)
        steps += 1
        if _verified(plant, normalised, mid) is None:
            lo = mid
        else:
            hi = mid
    gamma = hi * (1 + BACKOFF)
    controller = _verified(plant, normalised, gamma)
    steps += 1
    if controller is None:  # pragma: no cover - the test is monotone; a controller above a verified one is verified
        gamma, controller = hi, _verified(plant, normalised, hi)
    achieved, _ = hinf_norm(*plant.closed_loop(controller))
    return HinfSolution(A_k=controller[0], B_k=controller[1], C_k=controller[2], gamma_opt=hi, gamma=gamma,
                        achieved=achieved, bracket=searched, steps=steps)
