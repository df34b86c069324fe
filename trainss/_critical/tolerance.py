"""The one instability tolerance of the train's spectra, what the eigen-solve resolves, and the one dense
eigen-solve (`eigensystem`)."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from .._threads import blas_threads_for
from ..errors import InputError
from ..model import SpeedModel, speed_model

# ---- the one instability tolerance ---------------------------------------------------------
#: An eigenvalue s (1/s) is unstable when Re s > INSTABILITY_RTOL * scale, where scale is
#: max(1 1/s, max |s|) over the spectrum. The eigen-solve's round-off on a simple eigenvalue
#: is about 1e-16 scale (measured on these trains), so 1e-11 is far above it, yet it moves a
#: located onset speed by less than 1e-6 relative (the contract of `onsets`).
INSTABILITY_RTOL = 1e-11
#: ... and when |s| > ZERO_RTOL * scale. A double zero eigenvalue (the rigid-body modes of a
#: train without support springs, at rest) is computed only to sqrt(eps |A|), about 1e-8 scale,
#: not eps |A|: eigenvalues that close to 0 are numerically zero, i.e. marginal, neither
#: growing nor decaying at a rate the solve can resolve. By the same measure an eigenvalue
#: with |Im s| <= ZERO_RTOL * scale is real: its onset is a divergence.
ZERO_RTOL = math.sqrt(np.finfo(float).eps)


def spectral_scale(eigs: np.ndarray) -> np.ndarray:
    """max(1, max |s|) over the last axis: the scale of the tolerances (1/s)."""
    return np.maximum(1.0, np.max(np.abs(eigs), axis=-1, initial=0.0))


def unstable_mask(eigs: np.ndarray, scale: float | np.ndarray | None = None) -> np.ndarray:
    """True for the eigenvalues (last axis: one spectrum) that grow, by the one tolerance."""
    eigs = np.asarray(eigs)
    size = np.abs(eigs)
    if scale is None:
        scale = np.maximum(1.0, np.max(size, axis=-1, initial=0.0))  # spectral_scale
    scale = np.asarray(scale)[..., None] if np.ndim(scale) else scale
    return (eigs.real > INSTABILITY_RTOL * scale) & (size > ZERO_RTOL * scale)


def unstable_count(eigs: np.ndarray) -> np.ndarray | int:
    """Number of unstable eigenvalues of one spectrum (or of each, stacked on the last axis)."""
    counts = np.count_nonzero(unstable_mask(eigs), axis=-1)
    return int(counts) if np.ndim(counts) == 0 else counts


def decaying_mask(eigs: np.ndarray, scale: float | np.ndarray | None = None) -> np.ndarray:
    """True for the eigenvalues (last axis: one spectrum) that decay, by the one tolerance.

    Re s < -INSTABILITY_RTOL * scale and |s| > ZERO_RTOL * scale: the mirror of
    `unstable_mask`; an eigenvalue that neither grows nor decays is marginal
    (within the tolerance of the imaginary axis, or numerically zero).
    """
    eigs = np.asarray(eigs)
    if scale is None:
        scale = spectral_scale(eigs)
    scale = np.asarray(scale)[..., None] if np.ndim(scale) else scale
    return (eigs.real < -INSTABILITY_RTOL * scale) & (np.abs(eigs) > ZERO_RTOL * scale)


def marginal_mask(eigs: np.ndarray) -> np.ndarray:
    """True for the eigenvalues that neither grow nor decay by the one tolerance: |Re s| within it
    (undamped, or rounding of zero), or numerically zero."""
    return ~unstable_mask(eigs) & ~decaying_mask(eigs)


def stability_verdict(eigs: np.ndarray) -> str:
    """'stable', 'marginal (...)' or 'unstable (...)' for one spectrum, by the one tolerance.

    An undamped train (the vacuum train, real parts of 1e-16 1/s that are rounding of zero) is
    marginal, not unstable and not stable.
    """
    eigs = np.asarray(eigs)
    if eigs.size == 0:
        return "stable"
    tolerance = INSTABILITY_RTOL * float(spectral_scale(eigs))
    grows = unstable_mask(eigs)
    if np.any(grows):
        return (f"unstable ({int(np.count_nonzero(grows))} growing eigenvalue(s), largest real part "
                f"{float(eigs.real.max()):.3g} 1/s)")
    marginal = int(np.count_nonzero(marginal_mask(eigs)))
    if marginal:
        return (f"marginal ({marginal} of {eigs.size} eigenvalues undamped: |Re s| <= {tolerance:.1e} 1/s, "
                "rounding of zero; they neither grow nor decay)")
    return f"stable (slowest decay Re s = {float(eigs.real.max()):.3g} 1/s)"


def all_decaying(eigs: np.ndarray) -> np.ndarray | bool:
    """True when every eigenvalue of a spectrum (last axis; one flag per stacked spectrum) decays.

    Asymptotic stability of the train by the one tolerance (`decaying_mask`), what its
    stationary response needs: a marginal eigenvalue is not enough.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._critical import all_decaying, unstable_count
    >>> undamped = np.array([-1.0, 2j, -2j])  # a mode without damping: not growing, not decaying
    >>> bool(all_decaying(undamped)), unstable_count(undamped)
    (False, 0)
    """
    flags = np.all(decaying_mask(eigs), axis=-1)
    return bool(flags) if np.ndim(flags) == 0 else flags


#: An eigenvalue s (1/s) of any LTI system decays when Re s < -SYSTEM_RTOL max(1 1/s, |s|): a damping
#: ratio above 1e-12 (or, for |s| < 1 1/s, a decay rate above 1e-12 1/s). The train's tolerance is
#: relative to its largest eigenvalue, which suits one train's spectrum (a few decades wide) but not a
#: closed loop's, whose controller poles reach 1e11 1/s: relative to those, Re s = -1 would be marginal.
#: Per eigenvalue, an undamped mode's round-off (about 1e-16 of the matrix's norm) stays below it.
SYSTEM_RTOL = 1e-12


def system_decaying_mask(eigs: np.ndarray) -> np.ndarray:
    """True for the eigenvalues of any LTI system that decay (`SYSTEM_RTOL`, eigenvalue by eigenvalue)."""
    eigs = np.asarray(eigs)
    return eigs.real < -SYSTEM_RTOL * np.maximum(1.0, np.abs(eigs))


def system_all_decaying(eigs: np.ndarray) -> bool:
    """Whether every eigenvalue of a system decays: a stationary response (RMS, H2 norm) exists.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss._critical import all_decaying, system_all_decaying
    >>> loop = np.array([-1.0, -2e11, -1e11 + 1e11j, -1e11 - 1e11j])  # slow and fast poles of a closed loop
    >>> system_all_decaying(loop), bool(all_decaying(loop))  # relative to 1e11 1/s, -1 is marginal
    (True, False)
    >>> system_all_decaying(np.array([-1.0, -1e-15 + 2j, -1e-15 - 2j]))  # undamped, to round-off
    False
    """
    return bool(np.all(system_decaying_mask(eigs)))


def is_oscillatory(eigenvalue: complex, scale: float) -> bool:
    """True when the eigenvalue's imaginary part is resolved (a flutter, not a divergence)."""
    return abs(eigenvalue.imag) > ZERO_RTOL * scale


# ---- what the eigen-solve resolves -----------------------------------------------------------
#: Fields whose contribution to the state matrix is measured by setting them to 0 (allowed for
#: each); the masses and inertias (radius, rho_car, car_length, beta) cannot be.
_ZEROABLE_FIELDS = ("k_f", "k_b", "c_f", "c_b", "k_eta", "c_eta", "k_theta", "c_theta", "rho_f", "C_N", "C_T",
                    "C_D", "C_b", "c_visc", "gamma", "U")
_MASS_FIELDS = "radius, rho_car, car_length, beta"
#: A growth or decay rate below this (1/s: an e-folding time of three years) decides nothing for a
#: train; an eigen-solve resolving no better than that is not flagged for its tiny eigenvalues.
_IRRELEVANT_RATE = 1e-8


def eigenvalue_resolution(A: np.ndarray) -> float:
    """eps ||A||_1 (1/s): the backward error of the dense eigen-solve, below which no eigenvalue's
    real part is known (a well-conditioned one's error; an ill-conditioned one's is larger)."""
    return float(np.finfo(float).eps * np.abs(A).sum(axis=0).max(initial=0.0))


def resolution_warning(model: SpeedModel, U: float, eigs: np.ndarray | None = None) -> str | None:
    """A warning when the eigen-solve at speed ``U`` cannot decide which eigenvalues grow, else None.

    The one instability tolerance (`unstable_mask`) decides at INSTABILITY_RTOL max(1, max|s|);
    when the solve's resolution eps ||A||_1 exceeds it, eigenvalues with |Re s| below the
    resolution are called stable or unstable by rounding alone (a passive train at rest with
    k_theta = 1e30 N m/rad showed Re s = +5e3 1/s). The fields whose terms make ||A|| that large
    are named (each set to 0 in turn; the masses when none of them is the cause).
    """
    A = model.state_matrix(U)
    bound = eigenvalue_resolution(A)
    if bound <= min(INSTABILITY_RTOL, _IRRELEVANT_RATE):  # below any spectrum's tolerance (scale >= 1)
        return None
    if eigs is None:
        eigs = eigensystem(A)
    tolerance = INSTABILITY_RTOL * float(spectral_scale(eigs))
    # an eigenvalue smaller than the resolution is not resolved at all; when the resolution
    # exceeds the tolerance, neither is the sign of any real part below it
    lost = (np.abs(eigs) <= bound) if bound > _IRRELEVANT_RATE else np.zeros(eigs.shape, dtype=bool)
    if bound > tolerance:
        lost |= np.abs(eigs.real) <= bound
    if not np.any(lost):
        return None
    return (f"at U = {U:g} m/s the eigen-solve resolves eigenvalues only to +-{bound:.1e} 1/s (eps ||A||_1; "
            f"the instability tolerance is {tolerance:.1e} 1/s): {int(np.count_nonzero(lost))} of the "
            f"{eigs.size} eigenvalues (|s| or |Re s| <= {bound:.1e} 1/s) are rounding, so whether they grow or "
            f"decay is not determined and the stability found there is not reliable; the state matrix is "
            f"dominated by {_dominant_fields(model, U, A)}")


def _dominant_fields(model: SpeedModel, U: float, A: np.ndarray) -> str:
    params = model.params
    size = float(np.abs(A).sum(axis=0).max())
    shares = {}
    for name in _ZEROABLE_FIELDS:
        if not hasattr(params, name) or not np.any(np.asarray(getattr(params, name), dtype=float)):
            continue
        try:
            rest = speed_model(params.replace(**{name: 0.0}), without=model.without)
        except InputError:  # a train that needs the field (c_visc > 0 needs k_b): not measured
            continue
        change = rest.state_matrix(0.0 if name == "U" else U) - A
        shares[name] = float(np.abs(change).sum(axis=0).max()) / size
    named = [f"{name} = {_shown(getattr(params, name))}" for name, share in
             sorted(shares.items(), key=lambda item: -item[1]) if share >= 0.1]
    if not named:
        return f"the small masses and inertias (fields {_MASS_FIELDS})"
    if len(named) >= 3:  # every spring and damper is large: against small masses and inertias
        return f"the terms of {', '.join(named)}, all large against the masses and inertias (fields {_MASS_FIELDS})"
    return "the terms of " + ", ".join(named)


def _shown(value) -> str:
    values = np.atleast_1d(np.asarray(value, dtype=float))
    return f"{values[0]:g}" if np.all(values == values[0]) else f"up to {np.abs(values).max():g}"


def eigensystem(A: np.ndarray, vectors: bool = False, left: bool = False):
    """Eigenvalues (and right eigenvectors, columns) of one dense state matrix ``A``, complex.

    numpy's LAPACK driver, as `SpeedModel.eigenvalues`: at 64 states scipy's
    wrapper (its workspace query) costs 10-20 % more a solve. ``left=True``
    returns (values, left vectors, right vectors), the left ones w with
    w^H A = s w^H (the first-order sensitivity of an eigenvalue,
    w^H dA v / w^H v), from scipy's driver: numpy's has no left vectors.
    """
    with blas_threads_for(A.shape[0]):
        if left:
            values, lefts, rights = scipy.linalg.eig(A, left=True, right=True)
            return (values.astype(complex, copy=False), lefts.astype(complex, copy=False),
                    rights.astype(complex, copy=False))
        if vectors:
            values, vecs = np.linalg.eig(A)
            return values.astype(complex, copy=False), vecs.astype(complex, copy=False)
        return np.linalg.eigvals(A).astype(complex, copy=False)
