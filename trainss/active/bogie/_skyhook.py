"""The skyhook controller of the actuated cars and its gain, tuned on the whole train."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

from ..._threads import one_blas_thread
from ...errors import InputError
from ...model import speed_model
from ...parameters import BogieTrainParameters
from ...statespace import FLOOR_POINTS
from ._loop_rms import LoopRMS, loop_rms
from ._signals import (
    ENDS,
    MEASURED,
    ROLL_OFF_HZ,
    SKYHOOK_RANGE,
    noise_density,
)
from .loop import bogie_loop

__all__ = ["skyhook_controller", "tune_skyhook_bogie", "worst"]


def skyhook_controller(gain: float, cars: tuple[int, ...], roll_off_hz: float | None = ROLL_OFF_HZ,
                       signal: str = "v") -> tuple:
    """(A_k, B_k, C_k, D_k), SI, of u = -c w_r / (s + w_r) v at each actuator (no roll-off: u = -c v).

    ``signal`` ``"v"`` feeds back the measured absolute body velocity; ``"vs"`` the secondary
    elongation rate at the actuator (not a measurement of `measurement_names`: the identity's
    passive damper, used by `bogie_loop` with ``feedback="secondary_rates"``).
    """
    n_u = 2 * len(cars)
    stems = [stem for stem, _, _ in MEASURED]
    B = np.zeros((n_u, 3 * n_u))
    at = stems.index("v") if signal == "v" else 0
    B[np.arange(n_u), at * n_u + np.arange(n_u)] = 1.0
    if roll_off_hz is None:
        return np.zeros((0, 0)), np.zeros((0, 3 * n_u)), np.zeros((n_u, 0)), -gain * B
    w = 2 * math.pi * roll_off_hz
    return -w * np.eye(n_u), w * B, -gain * np.eye(n_u), np.zeros((n_u, 3 * n_u))


# ---- the skyhook gain -------------------------------------------------------------------------------
def worst(rms: LoopRMS, car: int, source: str | None = None) -> tuple[str, float]:
    """(floor point, W_d RMS) of the worst floor point of ``car`` (all sources, or one)."""
    values = [rms.value(f"a_wd_{p}[{car}]", source) for p in FLOOR_POINTS]
    i = int(np.argmax(values))
    return FLOOR_POINTS[i], float(values[i])


@one_blas_thread
def tune_skyhook_bogie(params: BogieTrainParameters, cars: tuple[int, ...], comfort_car: int, sources: dict,
                       noise: dict, force_limit: float, roll_off_hz: float | None = ROLL_OFF_HZ,
                       grid_density: float = 1.0) -> float:
    """The skyhook gain c (N s/m) with the least worst-point W_d RMS of ``comfort_car`` and every
    actuator's RMS force within 0.99 ``force_limit``, at ``params.U`` on the whole train (true sources).

    A coarse log grid over `SKYHOOK_RANGE` (stable, within the force) and a bounded search in ln c around
    its best point; the force grows with c, so the search stays inside the feasible bracket.
    """
    density = noise_density(cars, noise)
    family = speed_model(params)

    def evaluate(c: float) -> tuple[float, float]:
        loop = bogie_loop(params, skyhook_controller(c, cars, roll_off_hz), cars, comfort_cars=[comfort_car],
                          family=family)
        try:
            rms = loop_rms(loop, params, sources, density, grid_density)
        except InputError:          # unstable at this gain
            return math.inf, math.inf
        force = max(rms.value(f"u_{e}[{j}]") for j in cars for e in ENDS)
        return worst(rms, comfort_car)[1], force

    grid = np.geomspace(*SKYHOOK_RANGE, 21)
    values = [evaluate(c) for c in grid]
    feasible = [i for i, (w, f) in enumerate(values) if f <= 0.99 * force_limit]
    if not feasible:
        raise InputError(f"force_limit = {force_limit:g} N: no skyhook gain from {SKYHOOK_RANGE[0]:g} N s/m "
                         "keeps the RMS force within it")
    best = min(feasible, key=lambda i: values[i][0])
    lo, hi = math.log(grid[max(best - 1, 0)]), math.log(grid[min(best + 1, grid.size - 1)])

    def objective(log_c: float) -> float:
        w, f = evaluate(math.exp(log_c))
        # outside the force limit the objective rises with the excess: the minimum stays feasible
        return w if f <= 0.99 * force_limit else w + (f / (0.99 * force_limit) - 1.0) * 1e3
    found = scipy.optimize.minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                                           options={"xatol": 1e-3})
    c = math.exp(found.x)
    w, f = evaluate(c)
    return c if (f <= 0.99 * force_limit and w <= values[best][0]) else float(grid[best])
