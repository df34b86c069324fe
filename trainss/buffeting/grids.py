"""The frequency grid of a buffeting response: fine where the train's lightly damped modes are.

At each train speed the grid merges a log grid over the force band (for a
table, one between each two of its knots) with points f_d + sigma sinh(u)
around every mode of the finite train (``"modal"``, up to
`MODAL_GRID_MAX_CARS` cars), or, for a longer periodic train, a uniform grid
at half the smallest decay rate of the waves whose frequencies lie in the
force band, over that part of each pass band of the infinite train
(``"bands"``); docs/comfort.md. The same eigenvalues (`TrainSpectrum`) tell
whether the train has a stationary response at all.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._critical import all_decaying, eigensystem, stability_verdict, unstable_mask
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
_KNOT_INTERVAL_POINTS = 5   # fewest points between two knots of a table: two Simpson pairs of even steps


def _log_grid(lo: float, hi: float, step: float, fewest: int = 2) -> np.ndarray:
    steps = math.log(hi / lo) / step
    require_count(f"the log grid over the band {lo:.4g}-{hi:.4g} Hz", steps, BUFFETING_GRID_POINTS, "points",
                  "lower grid_density or log_width")
    count = max(fewest, int(math.ceil(steps)) + 1)
    grid = lo * np.exp(np.linspace(0.0, math.log(hi / lo), count))
    grid[[0, -1]] = lo, hi         # exactly: a last point rounded above hi would be cut with its step
    return grid


def _base_grid(lo: float, hi: float, step: float, knots: np.ndarray) -> np.ndarray:
    """The log grid over the band; for a table, one between each two of its knots (at least
    `_KNOT_INTERVAL_POINTS` points each), so that every interval where S is linear has even steps
    of its own, however close its knots (a step or a spike of 1e-6 Hz)."""
    inside = knots[(knots > lo) & (knots < hi)]
    edges = np.concatenate([[lo], inside, [hi]])
    require_count(f"the table's {inside.size + 1} intervals in the band {lo:.4g}-{hi:.4g} Hz",
                  (inside.size + 1) * _KNOT_INTERVAL_POINTS, BUFFETING_GRID_POINTS, "points", "a shorter table")
    fewest = _KNOT_INTERVAL_POINTS if knots.size else 2
    return np.concatenate([_log_grid(a, b, step, fewest) for a, b in itertools.pairwise(edges)])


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


@dataclass(frozen=True)
class TrainSpectrum:
    """The eigenvalues (1/s) of the finite train, or of the infinite train's waves for a long periodic
    train (as s = i omega, with the waves kept), and which: ``kind`` ``"modal"`` or ``"bands"``.

    Package-internal (the grid, whether a stationary response exists, and the decay rate of a
    simulation's lead-in)."""

    eigs: np.ndarray
    waves: Any
    kind: str

    @property
    def abscissa(self) -> float:
        """The largest real part, 1/s."""
        return float(self.eigs.real.max())

    @property
    def stable(self) -> bool:
        """Every eigenvalue decays (`trainss._critical.all_decaying`): a stationary response exists."""
        return bool(all_decaying(self.eigs.ravel()))

    def verdict(self) -> str:
        """The one wording of this spectrum's stability (`trainss._critical.stability_verdict`)."""
        return stability_verdict(self.eigs.ravel())

    def no_response(self) -> str:
        """Why there is no stationary response (for a spectrum that is not `stable`)."""
        if np.any(unstable_mask(self.eigs.ravel())):
            return f"the train is {self.verdict()}: no stationary response"
        return (f"the train is {self.verdict()}: undamped modes answer a stationary field with a response that "
                "grows without bound, so there is no stationary response")


def train_spectrum(params: TrainParameters, mats, without) -> TrainSpectrum:
    """The train's `TrainSpectrum` at its speed (package-internal)."""
    if params.n_cars <= MODAL_GRID_MAX_CARS or not params.is_uniform:
        A, _ = first_order(mats)
        return TrainSpectrum(eigensystem(A), None, "modal")
    waves = dispersion(params, np.linspace(0.0, np.pi, 257), without=without)
    return TrainSpectrum(1j * waves.omega, waves, "bands")


def frequency_grid(params: TrainParameters, force: BuffetingForce, density: float,
                   spectrum: TrainSpectrum) -> np.ndarray:
    """Frequency grid (Hz) for one speed of a stable train (package-internal: the spectra and the
    comfort quadrature use it).

    A refused size (`trainss.TooLargeError`) is that speed's alone: a long train's decay rates
    near its onset need too fine a band grid."""
    lo, hi = force.band_hz(params)
    width = force.narrowest_log_width          # a narrow band (the field's or a wake's) needs a finer log grid
    log_step = (_LOG_STEP if width is None else min(_LOG_STEP, width / 8)) / density
    parts = [_base_grid(lo, hi, log_step, force.knots_hz(params))]
    eigs, waves = spectrum.eigs, spectrum.waves
    if spectrum.kind == "modal":
        upper = eigs[(eigs.imag > 0) & (eigs.real < 0)]
        parts.append(_modal_points(upper.imag / (2 * np.pi), -upper.real / (2 * np.pi), log_step,
                                   _SINH_STEP / density))
    else:
        for mode in (1, 2):
            branch = waves.omega[:, waves.mode == mode]
            branch = branch[branch.real > 0]
            if branch.size == 0:
                continue
            f_band = branch.real / (2 * np.pi)
            margin = 10 * log_step * f_band.max()
            # only the waves whose peaks lie in (or near) the force band shape the integrand there: a
            # wave near 0 Hz (a divergence approaching, Re omega -> 0) is a smooth tail above lo
            near = (f_band >= lo - margin) & (f_band <= hi + margin)
            if not np.any(near):
                continue
            f_near, decay = f_band[near], float(branch.imag[near].min()) / (2 * np.pi)
            step = min(_BAND_STEP * decay / density, log_step * max(lo, float(f_near.min())))
            first, last = max(lo, float(f_near.min()) - margin), min(hi, float(f_near.max()) + margin)
            count = int(math.ceil((last - first) / step)) + 1
            require_count(f"the pass band of Mode {mode} ({f_near.min():.4g}-{f_near.max():.4g} Hz in the force "
                          f"band) at U = {params.U:g} m/s, with decay rates down to {decay:.3g} Hz,", count,
                          BUFFETING_GRID_POINTS, "frequencies", "add damping or a shorter train")
            parts.append(np.linspace(first, last, max(count, 2)))
    grid = np.unique(np.concatenate(parts))
    grid = grid[(grid >= lo) & (grid <= hi)]
    require_count(f"the frequency grid at U = {params.U:g} m/s", grid.size, BUFFETING_GRID_POINTS, "points",
                  "lower grid_density")
    return grid
