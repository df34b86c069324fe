"""Any LTI system driven by the buffeting field: its output spectra and RMS.

`lti_response` takes a `control.StateSpace` whose inputs include the field's
generalized forces ``Fy[j]``, ``Mz[j]`` (a closed loop with a controller, an
observer, a plant in any units) and gives the PSD of every output,
H S_F H^H with S_F from `trainss.force_csd`, and its RMS; `trainss.active`
scores its suspensions with it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from ._checks import increasing_grid
from ._critical import eigensystem, system_all_decaying
from ._integrals import half_grid, integrate
from ._threads import one_blas_thread
from .buffeting import BuffetingForce, force_csd
from .errors import InputError, InputTypeError
from .parameters import TrainParameters

__all__ = ["LTIResponse", "lti_response"]


@dataclass(frozen=True)
class LTIResponse:
    """Output spectra and RMS of an LTI system under the field.

    Attributes
    ----------
    outputs : list of str
        The system's output names.
    f_hz : ndarray, shape (n_f,)
        The frequency grid, Hz.
    psd : ndarray, shape (n_outputs, n_f)
        One-sided PSD of every output on the grid, output unit^2/Hz.
    rms : ndarray, shape (n_outputs,)
        Square root of the PSD's integral, output unit (Simpson's rule on
        near-even pairs of steps that span none of the field's knots, the
        trapezoidal rule elsewhere: every weight >= 0, `trainss._integrals`).
    relative_change : float
        Largest relative change of an RMS between the grid and its
        every-other-point half, the field's knots kept (a convergence figure).

    Examples
    --------
    >>> from trainss import BuffetingForce, lti_response, plant, preset
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> r = lti_response(plant(p, "floor"), p, BuffetingForce())
    >>> r.outputs[:2], bool(r.relative_change < 1e-4)
    (['a_front[1]', 'a_centre[1]'], True)
    """

    outputs: list
    f_hz: np.ndarray
    psd: np.ndarray
    rms: np.ndarray
    relative_change: float


@one_blas_thread      # products of small blocks per frequency: BLAS threads only spin (trainss._threads)
def _frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                        omega: np.ndarray) -> np.ndarray:
    """C (i omega - A)^-1 B + D, (n_f, n_out, n_in): modal when the eigenvectors are well conditioned."""
    eigenvalues, vectors = eigensystem(A, vectors=True)
    if A.shape[0] and np.linalg.cond(vectors) < 1e8:
        left = C @ vectors
        right = np.linalg.solve(vectors, B)
        weights = 1.0 / (1j * omega[:, None] - eigenvalues[None, :])
        # batched matrix products (BLAS) on blocks of frequencies: numpy's einsum of the three factors
        # ran an unblocked loop (11 s of a 16 s 15-car design), and one batch of all frequencies would
        # hold n_f x n_out x n_states numbers at once
        response = np.empty((omega.size, C.shape[0], B.shape[1]), dtype=complex)
        block = max(1, int(2**21 // max(1, left.size)))
        for start in range(0, omega.size, block):
            scaled = left[None, :, :] * weights[start:start + block, None, :]
            response[start:start + block] = scaled @ right + D[None]
        return response
    eye = np.eye(A.shape[0])
    return np.stack([C @ np.linalg.solve(1j * w * eye - A, B) + D for w in omega])


def lti_response(sys: control.StateSpace, params: TrainParameters, force: BuffetingForce | None = None,
                 f_hz: Any = None) -> LTIResponse:
    """PSD and RMS of the outputs of an LTI system under the field.

    The system's inputs named ``Fy[j]``, ``Mz[j]`` (j = 1..N, N and N m) are
    the field's generalized forces; its other inputs are held at zero. With
    H(f) the frequency response from those inputs, the outputs' cross-spectral
    matrix is H S_F H^H (S_F from `force_csd`), whose diagonal is the PSD. For
    a closed loop (a train with a controller), an observer, or a plant in any
    units.

    Parameters
    ----------
    sys : control.StateSpace
        A stable continuous-time system with inputs ``Fy[1]``, ``Mz[1]``, ...,
        ``Fy[N]``, ``Mz[N]``.
    params : TrainParameters
        The train the field acts on (its speed U > 0).
    force : BuffetingForce, optional
        The field (default `BuffetingForce()`).
    f_hz : array_like, optional
        Increasing frequency grid, Hz (> 0; default 2049 points geometric over
        ``force.band_hz(params)``).

    Returns
    -------
    LTIResponse

    Examples
    --------
    >>> from trainss import lti_response, plant, preset
    >>> p = preset("sakuma2008-table2")
    >>> tail = plant(p, "comfort", output_cars=[5])       # W_d-weighted floor accelerations
    >>> [round(float(v), 4) for v in lti_response(tail, p).rms]   # front, centre, rear, m/s^2
    [0.1944, 0.0772, 0.2322]
    """
    if not isinstance(sys, control.StateSpace):
        raise InputTypeError(f"sys = {sys!r} is not a control.StateSpace")
    if not sys.isctime():
        raise InputError(f"sys has dt = {sys.dt!r}; lti_response is for continuous-time systems")
    force = BuffetingForce() if force is None else force
    if not isinstance(force, BuffetingForce):
        raise InputTypeError(f"force = {force!r} is not a trainss.BuffetingForce")
    n = params.n_cars
    names = [f"{s}[{j}]" for j in range(1, n + 1) for s in ("Fy", "Mz")]
    missing = [name for name in names if name not in sys.input_labels]
    if missing:
        raise InputError(f"sys has no input(s) {missing[:4]}{'...' if len(missing) > 4 else ''}; its inputs "
                         f"must include Fy[j], Mz[j] for j = 1..{n} (the generalized forces)")
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    # any system's test, pole by pole (a closed loop's fast poles are no scale for its slow ones);
    # design_active decides which loops to score by the same one
    if not system_all_decaying(eigensystem(A)):
        raise InputError("sys is not stable (an eigenvalue has Re(s) >= -1e-12 max(1, |s|): unstable, or "
                         "undamped to round-off): its response to the stationary field has no finite RMS")
    columns = [sys.input_labels.index(name) for name in names]
    if f_hz is None:
        f = np.geomspace(*force.band_hz(params), 2049)
    else:
        f = increasing_grid("f_hz", f_hz, low=0.0, low_open=True, unit="Hz", min_size=5)
    H = _frequency_response(A, B[:, columns], C, D[:, columns], 2 * np.pi * f)
    csd = force_csd(params, force, f)
    with one_blas_thread():
        psd = np.real(np.sum((H @ csd) * np.conj(H), axis=2)).T   # diag(H S_F H^H), small products a frequency
    psd = np.maximum(psd, 0.0)
    knots = force.knots_hz(params)
    full = integrate(psd, f, knots)
    half = half_grid(f, knots)
    coarse = integrate(psd[:, half], f[half], knots)
    scale = np.maximum(full, np.finfo(float).tiny)
    change = float(np.max(np.abs(np.sqrt(coarse) - np.sqrt(full)) / np.sqrt(scale))) if full.size else 0.0
    return LTIResponse(outputs=list(sys.output_labels), f_hz=f, psd=psd, rms=np.sqrt(full),
                       relative_change=change)
