"""The frequency grid of a buffeting response: fine where the train's lightly damped modes are.

At each train speed the grid merges a log grid over the force band (and a
table's own frequencies) with points f_d + sigma sinh(u) around every mode of
the finite train (``"modal"``, up to `MODAL_GRID_MAX_CARS` cars), or, for a
longer periodic train, a uniform grid at half the smallest wave decay rate
over each pass band of the infinite train (``"bands"``); docs/comfort.md.
The same eigenvalues tell whether the train has a stationary response at all.
"""

from __future__ import annotations

import math

import numpy as np

from .._critical import all_decaying, eigensystem
from .._limits import BUFFETING_GRID_POINTS, require_count
from ..model import first_order
from ..parameters import TrainParameters
from ..waves import dispersion
from .field import BuffetingForce

__all__ = ["MODAL_GRID_MAX_CARS"]

MODAL_GRID_MAX_CARS = 64
"""Up to this many cars the grid is built around every eigenvalue (dense QZ of 4N states);
longer periodic trains take their lightly damped modes' band and damping from the infinite
train's waves (`trainss.waves.dispersion`)."""

GRID_DENSITY_RANGE = (1e-2, 1e2)
"""Allowed grid_density: a factor 100 coarser misses the modes, 100 finer changes no digit."""

_LOG_STEP = 0.02        # largest step in ln f of the base grid
_SINH_STEP = 0.2        # step in u of the points f_d + sigma sinh(u) around a mode
_BAND_STEP = 0.5        # spacing / smallest decay rate (Hz) of the grid in a long train's pass band


def _log_grid(lo: float, hi: float, step: float) -> np.ndarray:
    steps = math.log(hi / lo) / step
    require_count(f"the log grid over the band {lo:.4g}-{hi:.4g} Hz", steps, BUFFETING_GRID_POINTS, "points",
                  "lower grid_density or log_width")
    count = max(2, int(math.ceil(steps)) + 1)
    return lo * np.exp(np.linspace(0.0, math.log(hi / lo), count))


def _modal_points(f_d: np.ndarray, sigma: np.ndarray, log_step: float, sinh_step: float) -> np.ndarray:
    """f_d + sigma sinh(u), u = 0, +-du, ...: linear in the half-power band, geometric outside,
    until the spacing reaches the base grid's (log_step f_d)."""
    points = []
    for centre, width in zip(f_d, sigma):
        reach = log_step * centre / sinh_step
        count = int(math.asinh(reach / width) / sinh_step)
        u = sinh_step * np.arange(-count, count + 1)
        points.append(centre + width * np.sinh(u))
    return np.concatenate(points) if points else np.zeros(0)


def modes(params: TrainParameters, mats, without):
    """The eigenvalues (1/s) of the finite train, or of the infinite train's waves for a long
    periodic train (as s = i omega), and which: ``"modal"`` or ``"bands"``.

    Package-internal (the grid, and the decay rate of a simulation's lead-in)."""
    if params.n_cars <= MODAL_GRID_MAX_CARS or not params.is_uniform:
        A, _ = first_order(mats)
        return eigensystem(A), None, "modal"
    waves = dispersion(params, np.linspace(0.0, np.pi, 257), without=without)
    return 1j * waves.omega, waves, "bands"


def frequency_grid(params: TrainParameters, mats, force: BuffetingForce, density: float,
                   without) -> tuple[np.ndarray, float, bool, str]:
    """Frequency grid (Hz) for one speed, the spectral abscissa (1/s), whether every mode decays
    (`trainss._critical.all_decaying`: a stationary response exists) and the grid's kind.

    Package-internal (the spectra and the comfort quadrature use it)."""
    lo, hi = force.band_hz(params)
    width = force.narrowest_log_width          # a narrow band (the field's or a wake's) needs a finer log grid
    log_step = (_LOG_STEP if width is None else min(_LOG_STEP, width / 8)) / density
    parts = [_log_grid(lo, hi, log_step)]
    if force.is_tabulated:
        parts.append(np.asarray(force.table_f_hz) * force.similarity_scale(params))
    eigs, waves, kind = modes(params, mats, without)
    abscissa = float(eigs.real.max())
    stable = all_decaying(eigs.ravel())
    if kind == "modal":
        upper = eigs[(eigs.imag > 0) & (eigs.real < 0)]
        parts.append(_modal_points(upper.imag / (2 * np.pi), -upper.real / (2 * np.pi), log_step,
                                   _SINH_STEP / density))
    else:
        for mode in (1, 2):
            branch = waves.omega[:, waves.mode == mode]
            branch = branch[branch.real > 0]
            if branch.size == 0 or not stable:
                continue
            f_band = branch.real / (2 * np.pi)
            decay = branch.imag.min() / (2 * np.pi)
            step = min(_BAND_STEP * decay, log_step * f_band.min()) / density
            margin = 10 * log_step * f_band.max()
            count = int(math.ceil((np.ptp(f_band) + 2 * margin) / step)) + 1
            require_count(f"the pass band of Mode {mode} ({f_band.min():.4g}-{f_band.max():.4g} Hz) at U = "
                          f"{params.U:g} m/s, with decay rates down to {decay:.3g} Hz,", count,
                          BUFFETING_GRID_POINTS, "frequencies", "add damping or a shorter train")
            parts.append(np.linspace(f_band.min() - margin, f_band.max() + margin, count))
    grid = np.unique(np.concatenate(parts))
    grid = grid[(grid >= lo) & (grid <= hi)]
    require_count(f"the frequency grid at U = {params.U:g} m/s", grid.size, BUFFETING_GRID_POINTS, "points",
                  "lower grid_density")
    return grid, abscissa, stable, kind
