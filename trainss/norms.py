"""System norms that do not depend on slycot.

python-control 0.10.2 without slycot returns ``inf`` for the H2 norm of every
channel of a train plant: it solves the Lyapunov equation with scipy and then
rejects the Gramian when any eigenvalue is negative, which rounding makes true
for a Gramian whose eigenvalues span twenty decades (Table 2's y[3]/Fy[3] has
H2 norm 2.12e-6 m/(N s^0.5)). With slycot it returns a number, but one that is
wrong when the channel runs along the train: a force on the head car reaches
the tail car attenuated by about a factor 5 per car, so the Gramian's
diagonal spans 2 x 0.7 N decades and a Lyapunov solve, accurate to rounding
relative to the Gramian's largest entry, cannot resolve the tail car's entry
(y[30]/Fy[1]: slycot 3.4e-21, the frequency integral 3.86e-24). `h2_norm`
rescales the states until the Gramian's diagonal is flat, so that every entry
is resolved to rounding relative to itself, and checks the value on two
scalings.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.linalg

from ._critical import eigensystem, system_all_decaying
from ._threads import blas_threads_for
from .errors import InputError, InputTypeError

__all__ = ["h2_norm"]

# the Gramian's diagonal (relative to its largest entry) is flat enough above this: every entry
# is then resolved to eps / _FLAT_DIAGONAL relative to itself
_FLAT_DIAGONAL = 1e-3
# two successive scalings must agree to this; at most _MAX_RESCALINGS rescalings (each resolves
# about 16 more decades of the diagonal), and no state scaled below _MIN_SCALING of the largest
_AGREEMENT_RTOL = 1e-9
_MAX_RESCALINGS = 12
_MIN_SCALING = 1e-150
_EPS = float(np.finfo(float).eps)


def h2_norm(sys: control.LTI) -> float:
    """H2 norm of a continuous-time LTI system, by Lyapunov solves.

    ||G||_2^2 = trace(C P C^T) with A P + P A^T + B B^T = 0 (P the
    controllability Gramian), solved by scipy (Bartels-Stewart) in diagonally
    rescaled coordinates x = T x_b, which leave the norm unchanged: first a
    balancing of A, then, while the Gramian's diagonal spans more than three
    decades, T is multiplied by the square root of that diagonal and the
    equation solved again, so that every diagonal entry, also the tiny one of
    a car at the far end of a long train, is computed to rounding relative to
    itself. The value is accepted when two successive scalings agree to
    1e-9; otherwise a `RuntimeWarning` says how far they differ. It is the RMS
    of the outputs when every input is unit-intensity white noise.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A continuous-time system.

    Returns
    -------
    float
        The norm, in the system's output units times s^-1/2 per input unit;
        ``inf`` when the system has a direct term (D != 0) or a pole that does
        not decay (Re(s) >= -1e-12 max(1, |s|), pole by pole: unstable or
        undamped to round-off, the response to white noise grows without
        bound).

    Warns
    -----
    RuntimeWarning
        When the rescaled solves do not agree to 1e-9 (the relative difference
        is in the message: the norm is not known better than that).

    Examples
    --------
    >>> import control
    >>> from trainss import h2_norm, plant, preset
    >>> round(h2_norm(control.tf([1], [1, 2, 1])), 6)   # sqrt(1 / (2 c k)), c = 2, k = 1
    0.5
    >>> f"{h2_norm(plant(preset('sakuma2008-table2'))['y[3]', 'Fy[3]']):.3e}"
    '2.120e-06'

    A force on the head car of a 30-car train, seen at the tail car:

    >>> f"{h2_norm(plant(preset('sakuma2008-table2', n_cars=30))['y[30]', 'Fy[1]']):.3e}"
    '3.857e-24'
    """
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise InputTypeError(f"sys = {sys!r} is not a control.StateSpace or control.TransferFunction")
    if not sys.isctime():
        raise InputError(f"sys has dt = {sys.dt!r}; h2_norm is for continuous-time systems (dt = 0 or None)")
    G = control.ss(sys)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (G.A, G.B, G.C, G.D))
    for label, matrix in zip("ABCD", (A, B, C, D)):
        if not np.all(np.isfinite(matrix)):
            raise InputError(f"sys has non-finite entries in its {label} matrix; allowed: finite matrices")
    if np.any(D != 0):
        return math.inf
    if A.shape[0] == 0:
        return 0.0
    with blas_threads_for(A.shape[0]):
        if not system_all_decaying(eigensystem(A)):
            return math.inf
        if not np.any(B) or not np.any(C):
            return 0.0
        return _rescaled_h2(A, B, C)


def _scaled_h2(A: np.ndarray, B: np.ndarray, C: np.ndarray,
               scaling: np.ndarray) -> tuple[float, float, np.ndarray]:
    """The norm (nan when below the solve's resolution), that resolution, and the Gramian's
    diagonal, in the coordinates x = diag(scaling) x_b.

    The norm is linear in B and in C: the solve is for unit-sized ones, so that
    B B^T cannot overflow.
    """
    A_b = A * scaling[None, :] / scaling[:, None]
    B_b, C_b = B / scaling[:, None], C * scaling[None, :]
    gain_B, gain_C = float(np.abs(B_b).max()), float(np.abs(C_b).max())
    B_b, C_b = B_b / gain_B, C_b / gain_C
    gramian = scipy.linalg.solve_continuous_lyapunov(A_b, -B_b @ B_b.T)
    trace = float(np.trace(C_b @ gramian @ C_b.T))
    # the solve is accurate to about eps |P| per entry: a trace below that (C_b of unit size) is rounding
    resolution = _EPS * C_b.shape[0] * float(np.abs(gramian).max())
    value = gain_B * gain_C * math.sqrt(trace) if trace > resolution else math.nan
    return value, gain_B * gain_C * math.sqrt(resolution), np.diag(gramian)


def _rescaled_h2(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> float:
    _, (scaling, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    scaling = scaling.astype(float)
    value, resolution, diagonal = _scaled_h2(A, B, C, scaling)
    change = math.nan
    for _ in range(_MAX_RESCALINGS):
        relative = diagonal / diagonal.max()
        if (relative.min() >= _FLAT_DIAGONAL and not math.isnan(value)) or change <= _AGREEMENT_RTOL:
            return value
        # entries below the solve's resolution (eps relative) are raised to it: the next solve
        # resolves them a further 16 decades down
        step = np.sqrt(np.clip(relative, _EPS, 1.0))
        if step.min() > 0.5 or float((scaling * step).min()) <= _MIN_SCALING * float(scaling.max()):
            break  # nothing more to flatten, or the scaling would leave the floating-point range
        scaling = scaling * step
        previous = value
        value, resolution, diagonal = _scaled_h2(A, B, C, scaling)
        change = abs(value - previous) / max(value, previous)  # nan while either is unresolved
    if math.isnan(value):
        warnings.warn(f"h2_norm: the norm is below the resolution of the Lyapunov solves, even on rescaled "
                      f"states; returned as 0.0, but it is only known to be at most {resolution:.1e}",
                      RuntimeWarning, stacklevel=3)
        return 0.0
    if not change <= _AGREEMENT_RTOL:
        warnings.warn(f"h2_norm: the Lyapunov solves on the last two scalings of the states differ by "
                      f"{change:.1e} relative (the Gramian's diagonal spans more decades than the solves "
                      f"resolve); the norm {value:.6e} is not known better than that", RuntimeWarning,
                      stacklevel=3)
    return value
