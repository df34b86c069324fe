"""LQG gains of the design model, continuous or sampled, and the observer-based controller.

Both Riccati equations are solved for the model with its poles shifted by
sigma (continuous: A + sigma I; sampled: Phi / exp(-sigma dt)), so every pole
of the closed loop at a design speed has Re(s) <= -sigma (|z| <= exp(-sigma dt)).
A sampled controller is the Kalman *predictor* x[k+1] = Phi x + Gamma u +
L (y - C x - D u), u = -K x: strictly proper, so it computes u[k] from the
measurements up to k - 1 and never closes an algebraic loop.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from .._critical import eigensystem, system_decaying_mask
from ..errors import InputError
from .design_model import DesignModel, SampledModel
from .layout import DESIGN_SCALE, Layout, Weights

__all__ = []


def noise_intensity(layout: Layout) -> np.ndarray:
    """Two-sided intensities (scaled units^2 s) of the measurement noises: density^2 / 2."""
    return (layout.noise_density() / DESIGN_SCALE.length) ** 2 / 2


def require_reachable(model: DesignModel, layout: Layout, sigma: float, U: float) -> None:
    """Refuse a sigma that no controller reaches: a mode with Re(s) > -sigma that the actuators
    cannot move or the sensors cannot see (the Hautus test: [A - s I, B_u] or [A - s I; C_m]
    loses rank, to 1e-9 of its norm; the Riccati equations of A + sigma I would have no
    stabilizing solution). Singular values, not eigenvectors, so a repeated root is tested too."""
    A = model.A
    n = A.shape[0]
    eigenvalues = eigensystem(A)
    # a mode that does not decay (undamped to round-off) counts as reaching Re(s) = 0 > -sigma
    decays = system_decaying_mask(eigenvalues)
    slow = (eigenvalues.real >= -sigma - 1e-9 * np.abs(eigenvalues)) | ~decays
    for i in np.flatnonzero(slow)[np.argsort(-eigenvalues[slow].real)]:
        s = eigenvalues[i]
        shifted = A - s * np.eye(n)
        for pencil, cannot in ((np.hstack([shifted, model.B_u]), "the actuators cannot move"),
                               (np.vstack([shifted, model.C_m]).conj().T, "the sensors cannot see")):
            values = np.linalg.svd(pencil, compute_uv=False)
            if values[-1] > 1e-9 * max(values[0], np.finfo(float).tiny):
                continue
            share = np.linalg.norm(np.linalg.svd(pencil)[0][model.n_plant:, -1])  # where the blocked mode lives
            # the disturbance's band-pass filters are stable by construction: an undamped mode is the train's
            damped = bool(decays[i])
            owner = ("the design model's disturbance (its band-pass filters, slowest at the lowest positive grid "
                     "speed)" if share > 0.5 and damped else "the train")
            mode = f"{cannot} a mode of {owner} at s = {s:.3g} 1/s"
            if not damped:
                raise InputError(f"params: at U = {U:g} m/s {mode}, which is not damped: no controller with actuators "
                                 f"on cars {list(layout.actuators)} and sensors on cars {list(layout.sensors)} "
                                 "makes the train asymptotically stable, whatever sigma")
            raise InputError(f"sigma = {sigma:g} 1/s is out of range at U = {U:g} m/s: {mode}, so no controller puts "
                             f"it at Re(s) <= -sigma; allowed range [0, {-s.real:.3g}) 1/s here")


def lqg_gains(model: DesignModel, layout: Layout, weights: Weights) -> tuple[np.ndarray, np.ndarray]:
    """(K, L) of the continuous design model, u = -K x_hat."""
    shifted = model.A + weights.sigma * np.eye(model.A.shape[0])
    K, _, _ = control.lqr(shifted, model.B_u, model.C_z.T @ model.C_z, model.D_z.T @ model.D_z,
                          model.C_z.T @ model.D_z, method="scipy")
    L, _, _ = control.lqe(shifted, model.G, model.C_m, np.eye(model.G.shape[1]), np.diag(noise_intensity(layout)),
                          method="scipy")
    return np.asarray(K), np.asarray(L)


def sampled_lqg_gains(model: SampledModel, layout: Layout, weights: Weights) -> tuple[np.ndarray, np.ndarray]:
    """(K, L) of the sampled design model: the LQ regulator and the Kalman predictor, |z| <= exp(-sigma dt)."""
    plant = model.plant
    radius = math.exp(-weights.sigma * plant.dt)
    Phi, Gamma = plant.Phi / radius, plant.Gamma / radius
    Q, R, N = model.C_z.T @ model.C_z, model.D_z.T @ model.D_z, model.C_z.T @ model.D_z
    X = scipy.linalg.solve_discrete_are(Phi, Gamma, Q, R, s=N)
    K = np.linalg.solve(R + Gamma.T @ X @ Gamma, Gamma.T @ X @ Phi + N.T)
    # white measurement noise of intensity N0 sampled after an ideal anti-aliasing filter: variance N0 / dt
    R_v = np.diag(noise_intensity(layout) / plant.dt)
    P = scipy.linalg.solve_discrete_are(Phi.T, plant.C.T, model.Q, R_v)
    L = plant.Phi @ P @ plant.C.T @ np.linalg.inv(plant.C @ P @ plant.C.T + R_v)
    return K, L


def observer_controller(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, K: np.ndarray,
                        L: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A_k, B_k, C_k, D_k) of x_k' = A x_k + B u + L (y - C x_k - D u), u = -K x_k (either time domain)."""
    return A - B @ K - L @ (C - D @ K), L, -K, np.zeros((K.shape[0], L.shape[1]))
