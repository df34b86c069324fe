"""Integrals of sampled spectra on uneven grids: a rule whose weights are never negative.

Simpson's rule on two steps h0, h1 has end weights (h0 + h1)(2 - h1/h0)/6 and
(h0 + h1)(2 - h0/h1)/6: negative once one step is more than twice the other, so
on a grid that merges a log grid, points around modes and a table's knots (steps
of 1e-6 Hz beside steps of 0.02 Hz) it can return a negative mean square, or a
positive one that is badly wrong. Across a kink or a step of the integrand (a
tabulated spectrum's knots) its parabola is wrong too: a triangle resolved by
its three knots comes out 4/3 too large.

`weights` is the composite rule used everywhere a PSD is integrated: Simpson's
rule on each pair of steps whose lengths are within a factor `SIMPSON_STEP_RATIO`
of each other and whose middle point is not a break, the trapezoidal rule on
every other step. All its weights are >= 0 (so a mean square is never negative),
it is exact for every function linear between the breaks and the grid's points,
and of Simpson's order on the smooth, evenly refined parts of a grid (a run of an odd number of
steps ends with the parabola through its last three points, as `scipy.integrate.simpson`).
`half_grid` picks every other point but keeps the breaks, for a convergence
estimate that does not move a table's knots.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SIMPSON_STEP_RATIO", "weights", "integrate", "half_grid"]

SIMPSON_STEP_RATIO = 1.5
"""Largest ratio of two neighbouring steps that Simpson's rule takes together (its end weights
stay >= (2 - 1.5) (h0 + h1) / 6 > 0); beyond it each step is a trapezoid."""


def weights(x: np.ndarray, breaks: Any = ()) -> np.ndarray:
    """Non-negative quadrature weights on the increasing points ``x``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Strictly increasing abscissae (n >= 1; one point has weight 0).
    breaks : array_like
        Abscissae where the integrand may have a kink or a step: no Simpson
        pair of steps spans one inside it.

    Returns
    -------
    ndarray, shape (n,)
        w >= 0 with sum(w) = x[-1] - x[0].

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._integrals import weights
    >>> weights(np.array([0.0, 1.0, 2.0])).tolist()                  # Simpson
    [0.3333333333333333, 1.3333333333333333, 0.3333333333333333]
    >>> weights(np.array([0.0, 1.0, 2.0]), breaks=[1.0]).tolist()    # a kink at 1: trapezoids
    [0.5, 1.0, 0.5]
    >>> bool((weights(np.array([0.5, 1.0, 1.000001, 3.0])) >= 0).all())
    True
    """
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.size)
    if x.size < 2:
        return out
    h = np.diff(x)
    m = h.size
    # a pair of steps (i, i + 1) may be Simpson's: near-equal steps and no break strictly inside (x_i, x_{i+2})
    pairable = np.zeros(m, dtype=bool)
    if m >= 2:
        ratio = h[1:] / h[:-1]
        pairable[:-1] = (ratio <= SIMPSON_STEP_RATIO) & (ratio >= 1 / SIMPSON_STEP_RATIO)
        cuts = np.unique(np.asarray(breaks, dtype=float).ravel())
        if cuts.size:
            inside = np.searchsorted(cuts, x[2:], side="left") - np.searchsorted(cuts, x[:-2], side="right")
            pairable[:-1] &= inside == 0
    # taken from the left: in each run of pairable starts, every other one (a pair uses two steps)
    index = np.arange(m)
    run_start = np.maximum.accumulate(np.where(pairable & ~np.r_[False, pairable[:-1]], index, 0))
    paired = pairable & ((index - run_start) % 2 == 0)
    covered = paired | np.r_[False, paired[:-1]]
    single = ~covered
    out[:-1] += np.where(single, h / 2, 0.0)
    out[1:] += np.where(single, h / 2, 0.0)
    i = np.flatnonzero(paired)
    h0, h1 = h[i], h[i + 1]
    total = h0 + h1
    out[i] += total * (2 - h1 / h0) / 6
    out[i + 1] += total**3 / (6 * h0 * h1)
    out[i + 2] += total * (2 - h0 / h1) / 6
    # a run of an odd number of steps leaves its last step alone: the parabola through its three last
    # points integrated over that step (Cartwright's end step, as scipy's simpson), where the weight it
    # takes from the third-last point leaves that point's weight >= 0
    j = np.flatnonzero(single & np.r_[False, pairable[:-1]])
    h0, h1 = h[j - 1], h[j]
    eta = h1**3 / (6 * h0 * (h0 + h1))
    fits = out[j - 1] >= eta
    j, h0, h1, eta = j[fits], h0[fits], h1[fits], eta[fits]
    out[j - 1] -= eta
    out[j] += (h1 * h1 + 3 * h0 * h1) / (6 * h0) - h1 / 2
    out[j + 1] += (2 * h1 * h1 + 3 * h0 * h1) / (6 * (h0 + h1)) - h1 / 2
    return out


def integrate(values: Any, x: np.ndarray, breaks: Any = (), axis: int = -1) -> np.ndarray:
    """The integral of samples ``values`` over ``x`` by `weights` (along ``axis``).

    Parameters
    ----------
    values : array_like
        Samples, ``x.size`` of them along ``axis``.
    x : ndarray, shape (n,)
        Strictly increasing abscissae.
    breaks : array_like
        Kinks or steps of the integrand (`weights`).
    axis : int
        The axis of the samples.

    Returns
    -------
    ndarray
        ``values`` with ``axis`` integrated out (>= 0 when the samples are).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._integrals import integrate
    >>> x = np.array([0.5, 1.0, 1.000001, 3.0])
    >>> round(float(integrate([0.0, 0.0, 1.0, 1.0], x)), 9)     # a step at 1 Hz, sampled at its knots
    1.9999995
    """
    samples = np.moveaxis(np.asarray(values), axis, -1)
    return samples @ weights(x, breaks)


def half_grid(x: np.ndarray, keep: Any = ()) -> np.ndarray:
    """Indices of every other point of ``x``, its ends and the points in ``keep``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Strictly increasing abscissae.
    keep : array_like
        Abscissae to keep (a table's knots).

    Returns
    -------
    ndarray of int

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._integrals import half_grid
    >>> half_grid(np.arange(6.0), keep=[3.0]).tolist()
    [0, 2, 3, 4, 5]
    """
    x = np.asarray(x, dtype=float)
    chosen = np.zeros(x.size, dtype=bool)
    chosen[::2] = True
    chosen[-1:] = True
    chosen |= np.isin(x, np.asarray(keep, dtype=float))
    return np.flatnonzero(chosen)
