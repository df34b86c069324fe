"""Which modes carry the comfort: each mode's share of the W_d-weighted floor-acceleration variance.

With x = (q, q') and x' = A x + B f, A = V diag(lambda) V^-1, the response to a
generalized force f(omega) is q = sum_r V_q,r (V^-1 B f)_r / (i omega - lambda_r):
a sum over modes. The floor acceleration a_o at a floor point is then
sum_r a_o,r, and its weighted variance int |W_d|^2 E|a_o|^2 df splits exactly
into the mode terms int |W_d|^2 Re E[conj(a_o) a_o,r] df, which sum to it (a term
can be slightly negative where two modes interfere). A mode and its complex
conjugate are one mode here. The loads are the field's (and a wake's)
independent components: the frozen field's phasors, or the eigenvectors of a
Corcos field's cross-spectral matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._critical import eigensystem
from .._integrals import weights as quadrature_weights
from .._threads import one_blas_thread
from ..comfort import weighting_gain
from ..model import first_order
from ..parameters import TrainParameters
from .field import BuffetingForce
from .forces import car_phasors, field_csd, wake_vector

__all__ = ["ModeShares"]

_CHUNK = 2048


@dataclass(frozen=True)
class ModeShares:
    """Each mode's share of the weighted variance at one speed.

    Attributes
    ----------
    f_hz : ndarray, shape (n_modes,)
        Damped natural frequency |Im s| / (2 pi) of each mode, Hz (0 for a
        non-oscillating one), increasing.
    damping_ratio : ndarray, shape (n_modes,)
        -Re s / |s| of each mode.
    share : ndarray, shape (n_modes, N, n_positions)
        The mode's part of the W_d-weighted variance at each car's floor
        points (each (car, point) sums to 1 over the modes; NaN where the
        variance is 0).
    variance : ndarray, shape (N, n_positions)
        The W_d-weighted variance the shares divide, (m/s^2)^2 (by the rule of
        `trainss._integrals` on the grid): the modal route to what the
        block-tridiagonal solve gives.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, preset
    >>> from trainss.buffeting import default_positions
    >>> from trainss.buffeting.modal import mode_shares
    >>> from trainss.model import assemble
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> zeta = np.array(list(default_positions(p).values()))
    >>> m = mode_shares(p, assemble(p), BuffetingForce(), np.geomspace(0.4, 20, 3000), zeta)
    >>> m.share.shape, bool(np.allclose(m.share.sum(axis=0), 1))
    ((4, 2, 3), True)
    """

    f_hz: np.ndarray
    damping_ratio: np.ndarray
    share: np.ndarray
    variance: np.ndarray


def _loads(params: TrainParameters, force: BuffetingForce, f: np.ndarray) -> np.ndarray:
    """Independent load components (n_f, 2N, R): f(omega) = sum_R loads[..., R] xi_R, E|xi_R|^2 = 1 per Hz."""
    if force.coherence == "frozen":
        parts = [np.sqrt(force.psd(params, f))[:, None] * car_phasors(params, force, f).reshape(f.size, -1)]
        if force.has_wake:
            parts.append(np.sqrt(force.wake_psd(params, f))[:, None] * wake_vector(params, force).ravel())
        return np.stack(parts, axis=-1)
    values, vectors = np.linalg.eigh(field_csd(params, force, f))
    return vectors * np.sqrt(np.maximum(values, 0.0))[:, None, :]


@one_blas_thread      # small dense products in a loop over frequency chunks
def mode_shares(params: TrainParameters, mats, force: BuffetingForce, f_hz: np.ndarray,
                zeta: np.ndarray) -> ModeShares:
    """Each mode's share of the W_d-weighted variance (package-internal).

    Parameters
    ----------
    params : TrainParameters
        The train at its speed.
    mats : TrainMatrices
        Its matrices (`trainss.model.assemble`).
    force : BuffetingForce
        The field.
    f_hz : ndarray
        The response's frequency grid, Hz (increasing, > 0); the integrals
        take `trainss._integrals.weights` on it (as the response's RMS).
    zeta : ndarray, shape (n_positions, N)
        The floor points, m from each car's centre.

    Returns
    -------
    ModeShares
    """
    n = params.n_cars
    A, B = (np.asarray(m, dtype=float) for m in first_order(mats))
    values, vectors = eigensystem(A, vectors=True)
    modal_inputs = np.linalg.solve(vectors, B)                          # (4N, 2N)
    # floor acceleration per modal coordinate, before the -omega^2: y_j + zeta alpha_j of each mode shape
    shape = (vectors[0:2 * n:2][:, None, :] + zeta.T[:, :, None] * vectors[1:2 * n:2][:, None, :])
    gains = shape.reshape(-1, values.size)                              # (N P, 4N)
    weights = quadrature_weights(f_hz, force.knots_hz(params)) * weighting_gain(f_hz) ** 2
    terms = np.zeros((gains.shape[0], values.size))
    for start in range(0, f_hz.size, _CHUNK):
        f = f_hz[start:start + _CHUNK]
        omega = 2 * np.pi * f
        loads = _loads(params, force, f)
        for r in range(loads.shape[-1]):
            modal = (loads[..., r] @ modal_inputs.T) / (1j * omega[:, None] - values)     # (n_f, 4N)
            accel = -(omega**2)[:, None] * (modal @ gains.T)                              # (n_f, N P)
            scaled = -(omega**2 * weights[start:start + _CHUNK])[:, None] * modal
            terms += (gains * (np.conj(accel).T @ scaled)).real
    # a mode and its conjugate are one mode: add the terms of s with Im s < 0 to their partners'
    upper = np.flatnonzero(values.imag >= 0)
    lower = np.flatnonzero(values.imag < 0)
    combined = terms[:, upper].copy()
    for i in lower:
        combined[:, int(np.argmin(np.abs(values[upper] - np.conj(values[i]))))] += terms[:, i]
    total = combined.sum(axis=1, keepdims=True)
    share = np.where(total > 0, combined / np.where(total > 0, total, 1.0), np.nan)
    kept = values[upper]
    order = np.argsort(np.abs(kept.imag))
    return ModeShares(f_hz=np.abs(kept.imag[order]) / (2 * np.pi),
                      damping_ratio=-kept.real[order] / np.abs(kept[order]),
                      share=share[:, order].T.reshape(order.size, n, zeta.shape[0]),
                      variance=total.reshape(n, zeta.shape[0]))
