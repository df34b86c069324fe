"""The design model of one actuated car alone: its plant, the field's and the track's filters, the weights."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np
import scipy.linalg
import scipy.optimize

from ...parameters import BogieTrainParameters
from ...statespace import FLOOR_POINTS, plant
from ..layout import DESIGN_SCALE
from ._signals import (
    ENDS,
    measurement_names,
)

__all__ = ["DesignPlant", "DesignModel", "design_model", "car_alone", "car_disturbance", "DISTURBANCE_ORDER"]


# ---- the design model ---------------------------------------------------------------------------
@dataclass(frozen=True)
class DesignPlant:
    """What the observer needs of a design model: its state, command and measurement matrices."""

    A: np.ndarray
    B_u: np.ndarray
    C_m: np.ndarray
    D_m: np.ndarray


@dataclass(frozen=True)
class DesignModel(DesignPlant):
    """A design model: the plant, its noise input G and its weighted performance C_z, D_z (the LQG's)."""

    G: np.ndarray
    C_z: np.ndarray
    D_z: np.ndarray


def _track_filter(U: float, spectrum: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_t, B_t, C_t): y_t = K / ((s + a)(s + b)) w, w unit-intensity white, a = U Omega_r, b = U Omega_c.

    The states are y_t (mm) and its slope along the track dy_t/ds = y_t' / U (mm/m = mrad), so that
    psi_t = -dy_t/ds is a state and A_t = [[0, U], [-U Omega_r Omega_c, -U (Omega_r + Omega_c)]] is linear
    in U: the controller built on this model stays a polynomial in U (the certificate needs it).
    Rows of C_t: y_t (mm), psi_t (mrad).
    """
    amplitude, omega_c, omega_r = spectrum
    # y_t'' = -a b y_t - (a + b) y_t' + K w, K^2 = pi A Omega_c^2 U^3; the slope takes (K / U) w
    gain = math.sqrt(math.pi * amplitude * omega_c**2 * U) / DESIGN_SCALE.length
    A_t = np.array([[0.0, U], [-U * omega_r * omega_c, -U * (omega_r + omega_c)]])
    B_t = np.array([[0.0], [gain]])
    C_t = np.array([[1.0, 0.0], [0.0, -DESIGN_SCALE.length / DESIGN_SCALE.angle]])
    return A_t, B_t, C_t


def design_model(car: BogieTrainParameters, U: float, buffeting, spectrum, weights: dict) -> DesignModel:
    """The one-car design model at U (scaled units); ``buffeting`` the band-pass model of its two forces."""
    train = plant(car, ("comfort", "secondary", "supports", "floor"), U=U,
                  inputs=("actuators", "track", "forces"), scale=DESIGN_SCALE)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (train.A, train.B, train.C, train.D))
    outputs = list(train.output_labels)
    inputs = list(train.input_labels)
    n = A.shape[0]
    cols_u = [inputs.index(f"u_{e}[1]") for e in ENDS]
    track_y = [inputs.index(f"y_t[{w}]") for w in range(1, 5)]
    track_psi = [inputs.index(f"psi_t[{w}]") for w in range(1, 5)]
    cols_f = [inputs.index("Fy[1]"), inputs.index("Mz[1]")]
    # disturbance states: buffeting band-pass (Fy, Mz), then the front and rear bogies' track filters
    A_F, B_F, C_F = buffeting.filters(U)
    blocks_A, blocks_B = [A_F], [B_F]
    E = np.zeros((B.shape[1], 0))     # plant inputs as a function of the disturbance states
    E_f = np.zeros((B.shape[1], A_F.shape[0]))
    E_f[cols_f] = C_F
    parts = [E_f]
    for bogie in range(2):
        A_t, B_t, C_t = _track_filter(U, spectrum)
        blocks_A.append(A_t)
        blocks_B.append(B_t)
        E_t = np.zeros((B.shape[1], 2))
        for w in (2 * bogie, 2 * bogie + 1):
            E_t[track_y[w]] = C_t[0]
            E_t[track_psi[w]] = C_t[1]          # psi_t = -dy_t/ds
        parts.append(E_t)
    E = np.hstack(parts)
    A_d = scipy.linalg.block_diag(*blocks_A)
    B_d = scipy.linalg.block_diag(*blocks_B)
    n_d = A_d.shape[0]
    A_aug = np.block([[A, B @ E], [np.zeros((n_d, n)), A_d]])
    B_u = np.vstack([B[:, cols_u], np.zeros((n_d, 2))])
    G = np.vstack([np.zeros((n, B_d.shape[1])), B_d])
    C_full = np.hstack([C, D @ E])
    rows_z = [outputs.index(f"a_wd_{p}[1]") for p in FLOOR_POINTS] + [outputs.index(f"ds_{e}[1]") for e in ENDS]
    scale = np.array([weights["acceleration"]] * 3 + [weights["stroke"]] * 2)
    C_z = np.vstack([C_full[rows_z] / scale[:, None], np.zeros((2, A_aug.shape[0]))])
    D_z = np.vstack([D[rows_z][:, cols_u] / scale[:, None], np.eye(2) / weights["force"]])
    rows_m = [outputs.index(name) for name in measurement_names([1])]
    return DesignModel(A=A_aug, B_u=B_u, G=G, C_z=C_z, D_z=D_z, C_m=C_full[rows_m], D_m=D[rows_m][:, cols_u])


def car_alone(params: BogieTrainParameters, car: int) -> BogieTrainParameters:
    """Car ``car`` of the train on its own (its per-car values; no couplers): the design model's vehicle."""
    values = {name: float(params.per_car(name)[car - 1]) for name in params.PER_CAR_FIELDS}
    # a one-car train has no joints: its per-joint fields take one value (unused)
    joints = {name: float(params.per_joint(name)[0]) if params.n_cars > 1 else getattr(params, name)
              for name in params.PER_JOINT_FIELDS}
    return cast(BogieTrainParameters, params.replace(n_cars=1, **values, **joints))  # replace keeps the class


def car_disturbance(whole, car: int):
    """The band-pass model of car ``car``'s two generalized forces (of ``whole``, the train's model)."""
    pick = [2 * (car - 1), 2 * (car - 1) + 1]
    return type(whole)(rms=whole.rms[pick], centre_hz=whole.centre_hz[pick], zeta=whole.zeta[pick],
                       U_ref=whole.U_ref)


DISTURBANCE_ORDER = 2 * 2 + 2 * 2
"""States of a car's design-model disturbance: the field's two band-pass filters, its two bogies' track filters."""
