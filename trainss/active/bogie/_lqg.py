"""The LQG of each actuated car on its design model, scheduled on the speed (`LQGSchedule`)."""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.optimize

from ...buffeting import BuffetingForce
from ...errors import InputError
from ...parameters import BogieTrainParameters
from ...track import TrackIrregularity
from ..disturbance import disturbance_model
from ..layout import DESIGN_SCALE
from ._design_model import DISTURBANCE_ORDER, DesignModel, DesignPlant, car_alone, car_disturbance, design_model
from ._signals import (
    noise_density,
    track_spectrum,
)

__all__ = ["LQGSchedule", "lqg_schedule"]


def _to_si(controller: tuple) -> tuple:
    """Scaled (mm, mm/s, mm/s^2 in; kN out) to SI."""
    A_k, B_k, C_k, D_k = controller
    to_in, to_out = DESIGN_SCALE.length, DESIGN_SCALE.force
    return A_k, B_k / to_in, C_k * to_out, D_k * to_out / to_in


def _blocks(per_car: list[tuple]) -> tuple:
    """One controller of several cars' independent controllers (inputs and outputs grouped by kind)."""
    A = scipy.linalg.block_diag(*[c[0] for c in per_car])
    B = scipy.linalg.block_diag(*[c[1] for c in per_car])
    C = scipy.linalg.block_diag(*[c[2] for c in per_car])
    D = scipy.linalg.block_diag(*[c[3] for c in per_car])
    # per car the measurements are (ds f, ds r, v f, v r, a f, a r); reorder to kind-major over cars
    count = len(per_car)
    order = [car * 6 + kind * 2 + end for kind in range(3) for car in range(count) for end in range(2)]
    return A, B[:, order], C, D[:, order]


def _lqg(model: DesignModel, noise_intensity: np.ndarray, sigma: float, n_train: int) -> tuple:
    """(K, L): the LQR and Kalman gains (scaled units), the train's poles shifted by sigma.

    Only the train's block is shifted: the track filter's slow pole (-U Omega_r, 0.4 1/s at 20 m/s) is
    neither controllable nor worth estimating faster, and shifting it past the axis would leave the
    Riccati equations without a stabilizing solution.
    """
    shift = np.zeros(model.A.shape[0])
    shift[:n_train] = sigma
    shifted = model.A + np.diag(shift)
    Q, R, N = model.C_z.T @ model.C_z, model.D_z.T @ model.D_z, model.C_z.T @ model.D_z
    X = scipy.linalg.solve_continuous_are(shifted, model.B_u, Q, R, s=N)
    K = np.linalg.solve(R, model.B_u.T @ X + N.T)
    V = np.diag(noise_intensity)
    P = scipy.linalg.solve_continuous_are(shifted.T, model.C_m.T, model.G @ model.G.T, V)
    L = P @ model.C_m.T @ np.linalg.inv(V)
    return K, L


def _observer(model: DesignPlant, K: np.ndarray, L: np.ndarray) -> tuple:
    """(A_k, B_k, C_k, D_k), scaled units, of u = -K x_hat with the observer on ``model``."""
    A_k = model.A - model.B_u @ K - L @ (model.C_m - model.D_m @ K)
    return A_k, L, -K, np.zeros((K.shape[0], L.shape[1]))


class LQGSchedule:
    """LQG controllers of the actuated cars designed at schedule speeds (SI in, N out).

    Between the schedule speeds the gains K and L are interpolated linearly
    in U and the observer's model is the design model at U itself (exact),
    so the controller's matrices are polynomials in U on each interval (the
    design model's A(U) is quadratic, its track filter linear in U); below
    the first and above the last schedule speed its controller is held.
    ``controller(U)`` gives (A_k, B_k, C_k, D_k), inputs `measurement_names`
    of the cars, outputs the commands u_front[j], u_rear[j] (N).
    """

    def __init__(self, speeds: np.ndarray, gains: list, models: list):
        self.speeds_mps = np.asarray(speeds, dtype=float)
        self._gains = gains            # per speed: per car (K, L)
        self._models = models          # per car: U -> DesignPlant
        self._ends = [self._at(0, 0.0), self._at(self.speeds_mps.size - 1, 0.0)]

    def _at(self, k: int, t: float, U: float | None = None) -> tuple:
        s = self.speeds_mps
        U = s[k] + t * (s[min(k + 1, s.size - 1)] - s[k]) if U is None else U
        per_car = []
        for car, model in enumerate(self._models):
            K0, L0 = self._gains[k][car]
            K1, L1 = self._gains[min(k + 1, s.size - 1)][car]
            per_car.append(_to_si(_observer(model(U), (1 - t) * K0 + t * K1, (1 - t) * L0 + t * L1)))
        return _blocks(per_car)

    def controller(self, U: float) -> tuple:
        s = self.speeds_mps
        if U <= s[0]:
            return self._ends[0]
        if U >= s[-1]:
            return self._ends[1]
        k = int(np.searchsorted(s, U)) - 1
        return self._at(k, (U - s[k]) / (s[k + 1] - s[k]), U)


class _ModelPolynomial:
    """The design model's A, B_u, C_m, D_m at any U from three speeds (Lagrange; they are quadratic in U).

    The train's A(U) and its floor rows are quadratic, the field's filters (w ~ U) and the track's
    (linear in U) at most quadratic; the noise input G is not a polynomial and is not needed between the
    schedule speeds. A fourth speed checks the fit.
    """

    NODES = (100.0, 200.0, 300.0)

    def __init__(self, model):
        built = [model(U) for U in self.NODES]
        self.parts = {name: [getattr(m, name) for m in built] for name in ("A", "B_u", "C_m", "D_m")}
        probe = model(137.0)
        for name, values in self.parts.items():
            direct = getattr(probe, name)
            if np.max(np.abs(self._value(values, 137.0) - direct)) > 1e-9 * max(np.max(np.abs(direct)), 1.0):
                raise InputError(f"the design model's {name} is not quadratic in U: the schedule's rule fails")

    def _value(self, values: list, U: float) -> np.ndarray:
        u = self.NODES
        weights = [(U - u[1]) * (U - u[2]) / ((u[0] - u[1]) * (u[0] - u[2])),
                   (U - u[0]) * (U - u[2]) / ((u[1] - u[0]) * (u[1] - u[2])),
                   (U - u[0]) * (U - u[1]) / ((u[2] - u[0]) * (u[2] - u[1]))]
        return np.asarray(sum(w * v for w, v in zip(weights, values)))

    def __call__(self, U: float) -> DesignPlant:
        values = {name: self._value(parts, U) for name, parts in self.parts.items()}
        return DesignPlant(**values)


def lqg_schedule(params: BogieTrainParameters, cars: tuple[int, ...], speeds: np.ndarray, field: BuffetingForce,
                 track: TrackIrregularity, weights: dict, noise: dict, sigma: float) -> LQGSchedule:
    """One LQG per actuated car (its design model alone) at every schedule speed."""
    spectrum = track_spectrum(track)
    intensity = (noise_density((1,), noise) / DESIGN_SCALE.length) ** 2 / 2   # two-sided, scaled units
    whole = disturbance_model(params, field)
    models = []
    for car in cars:
        alone, buffeting = car_alone(params, car), car_disturbance(whole, car)
        models.append(lambda U, alone=alone, buffeting=buffeting: design_model(alone, float(U), buffeting,
                                                                                 spectrum, weights))
    gains = []
    for U in speeds:
        per_car = []
        for model in models:
            # the gains from the model itself (its noise input G is needed here)
            m = model(U)
            # the disturbance states follow the train's (and its W_d filters') states
            per_car.append(_lqg(m, intensity, sigma, m.A.shape[0] - DISTURBANCE_ORDER))
        gains.append(per_car)
    return LQGSchedule(speeds, gains, [_ModelPolynomial(model) for model in models])
