"""The augmented design model at one speed: the train with its hardware and the disturbance filters.

Scaled units (`layout.DESIGN_SCALE`: mm, mrad, kN). The performance signals
are z = (floor or W_d-weighted accelerations of the comfort cars / their
scale, strokes of the actuated supports / their scale, commands / the force
limit); the measurements are those of `Layout.measurements` after the
sensors. A sampled design discretises the model with the delay taken exactly
and the filters' white noise by Van Loan's integral.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .disturbance import Disturbance
from .layout import Layout, Weights
from .loops import DiscretePlant, LoopPlant, discretise

__all__ = []


@dataclass(frozen=True)
class DesignModel:
    """x_a' = A x_a + B_u u + G w (w unit-intensity white), z = C_z x_a + D_z u, y = C_m x_a + D_m u."""

    A: np.ndarray
    B_u: np.ndarray
    G: np.ndarray
    C_z: np.ndarray
    D_z: np.ndarray
    C_m: np.ndarray
    D_m: np.ndarray
    n_plant: int  # states of the train with its hardware, before the filters


def design_model(plant: LoopPlant, disturbance: Disturbance, U: float, lowest: float, layout: Layout,
                 weights: Weights) -> DesignModel:
    """The design model at U from the scaled plant; below ``lowest`` the disturbance is that of ``lowest``."""
    A_F, B_F, C_F = disturbance.filters(max(U, lowest))
    n, n_f = plant.A.shape[0], A_F.shape[0]
    A = np.block([[plant.A, plant.B_F @ C_F], [np.zeros((n_f, n)), A_F]])
    B_u = np.vstack([plant.B_u, np.zeros((n_f, plant.B_u.shape[1]))])
    G = np.vstack([np.zeros((n, B_F.shape[1])), B_F])
    n_accel = 3 * len(layout.comfort)
    n_u = plant.B_u.shape[1]
    # the plant's performance rows: accelerations, strokes, then the applied forces (not weighted here)
    rows = slice(0, n_accel + len(layout.strokes))
    C_p = np.hstack([plant.C_z[rows], plant.D_zF[rows] @ C_F])
    scale = np.concatenate([np.full(n_accel, weights.acceleration), np.full(len(layout.strokes), weights.stroke)])
    C_z = np.vstack([C_p / scale[:, None], np.zeros((n_u, A.shape[0]))])
    D_z = np.vstack([plant.D_zu[rows] / scale[:, None], np.eye(n_u) / weights.force])
    C_m = np.hstack([plant.C_y, plant.D_yF @ C_F])
    return DesignModel(A=A, B_u=B_u, G=G, C_z=C_z, D_z=D_z, C_m=C_m, D_m=plant.D_yu, n_plant=n)


@dataclass(frozen=True)
class SampledModel:
    """The design model sampled at dt: xi[k+1] = Phi xi + Gamma u + w_d (covariance Q), y = C xi + D u + v,
    z = C_z xi + D_z u (the performance at the sampling instants)."""

    plant: DiscretePlant
    Q: np.ndarray
    C_z: np.ndarray
    D_z: np.ndarray


def sampled_model(model: DesignModel, dt: float, delay_s: float) -> SampledModel:
    """The design model discretised (zero-order hold, exact delay; Van Loan for the noise)."""
    plant = discretise(model.A, model.B_u, model.C_m, model.D_m, dt, delay_s)
    # the performance sees the same command as the measurements do at the sampling instant
    performance = discretise(model.A, model.B_u, model.C_z, model.D_z, dt, delay_s)
    n = model.A.shape[0]
    # Van Loan: exp([[-A, G G^T], [0, A^T]] dt) gives int_0^dt exp(A s) G G^T exp(A^T s) ds
    block = np.block([[-model.A, model.G @ model.G.T], [np.zeros((n, n)), model.A.T]]) * dt
    E = scipy.linalg.expm(block)
    Phi = E[n:, n:].T
    Q_x = Phi @ E[:n, n:]
    size = plant.Phi.shape[0]
    Q = np.zeros((size, size))
    Q[:n, :n] = 0.5 * (Q_x + Q_x.T)
    # the command part of the performance is weighted at the instant it is issued
    D_z = performance.D.copy()
    D_z[-model.B_u.shape[1]:] = model.D_z[-model.B_u.shape[1]:]
    C_z = performance.C.copy()
    C_z[-model.B_u.shape[1]:] = 0.0
    return SampledModel(plant=plant, Q=Q, C_z=C_z, D_z=D_z)
