"""The ride response's frequency grid: a log grid over the sources' bands, dense around every mode."""

from __future__ import annotations

import math

import numpy as np

from .._limits import BUFFETING_GRID_POINTS, require_count

__all__ = ["LOG_STEP", "modal_grid"]

LOG_STEP = 0.02         # largest step in ln f of the base grid
_SINH_STEP = 0.2        # step in u of the points f_d + sigma sinh(u) around a mode


def _log_grid(lo: float, hi: float, step: float) -> np.ndarray:
    steps = math.log(hi / lo) / step
    require_count(f"the log grid over {lo:.4g}-{hi:.4g} Hz", steps, BUFFETING_GRID_POINTS, "points",
                  "lower grid_density")
    return lo * np.exp(np.linspace(0.0, math.log(hi / lo), max(2, int(math.ceil(steps)) + 1)))


def modal_grid(band: tuple[float, float], eigenvalues: np.ndarray, spacings: list, points: list[np.ndarray],
                density: float) -> np.ndarray:
    """Frequencies over the band, spaced by the finest of every requirement at each frequency.

    The spacing h(f) is the least of: the base log step 0.02 f; sinh_step sqrt(sigma^2 +
    (f - f_d)^2) for every decaying mode (f_d its damped frequency, sigma its decay rate, Hz:
    the spacing of the points f_d + sigma sinh(u), u in steps of 0.2, as dense as a lightly
    damped mode's half-power band near f_d and geometric away from it); and each source's own
    (``spacings``: callables of f). All divided by ``density``. The grid equidistributes
    int df / h over the band (one step of h at a time) and holds ``points`` exactly (docs/ride.md).
    """
    lo, hi = band
    log_step = LOG_STEP / density
    sinh_step = _SINH_STEP / density
    upper = eigenvalues[(eigenvalues.imag > 0) & (eigenvalues.real < 0)]
    centres, widths = upper.imag / (2 * np.pi), -upper.real / (2 * np.pi)
    inside = (centres >= lo) & (centres <= hi)
    centres, widths = centres[inside], widths[inside]
    # abscissae fine enough to sample h: a log grid at half the base step, and each mode's points
    candidates = [_log_grid(lo, hi, log_step / 2)]
    for centre, width in zip(centres, widths):
        count = int(math.asinh(log_step * centre / sinh_step / width) / sinh_step)
        candidates.append(centre + width * np.sinh(sinh_step * np.arange(-count, count + 1)))
    x = np.unique(np.concatenate(candidates))
    x = x[(x >= lo) & (x <= hi)]
    h = log_step * x
    for start in range(0, centres.size, 64):
        near = sinh_step * np.hypot(widths[start:start + 64, None], x[None, :] - centres[start:start + 64, None])
        h = np.minimum(h, near.min(axis=0))
    for spacing in spacings:
        h = np.minimum(h, np.asarray(spacing(x), dtype=float) / density)
    # u(f) = int df / h counts the steps: the grid is u^-1 at equal steps of at most one
    u = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(x) * (1 / h[1:] + 1 / h[:-1]))])
    require_count("the ride response's frequency grid", u[-1], BUFFETING_GRID_POINTS, "points",
                  "lower grid_density")
    grid = np.interp(np.linspace(0.0, u[-1], max(5, int(math.ceil(u[-1])) + 1)), u, x)
    grid = np.unique(np.concatenate([grid] + [np.asarray(p, dtype=float) for p in points]))
    return grid[(grid >= lo) & (grid <= hi)]

