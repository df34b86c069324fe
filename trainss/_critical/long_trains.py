"""Long trains: shift-invert where the critical modes are predicted (`long_first_onset`), and the first
loss of a train of any length (`first_loss`)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .._branches import companion_roots
from .._threads import one_blas_thread
from ..model import SpeedModel, bloch_blocks, speed_model
from ..parameters import BogieTrainParameters
from ..solvers import eigenvalues_near
from .grid_losses import Loss, bisected_losses, loss_past, unstable_loss
from .onset_scan import FirstOnset, crossing_from, scan_first_onset
from .pencil import Pencil, refine_eigenvalue
from .stiffness_roots import DENSE_CHECK_STATES, start_speed
from .tolerance import ZERO_RTOL, spectral_scale, unstable_count, unstable_mask

# ---- long trains: shift-invert where the critical modes are predicted --------------------------
#: The short train whose dense spectrum predicts the long train's critical modes: its end-car
#: modes are those of the long train to exponential accuracy in the length, and its band modes
#: sample the same bands.
PREDICTOR_CARS = 40
# Shifts per grid speed: the short train's rightmost modes and those nearest s = 0 (a
# divergence is preceded by a mode whose frequency falls to zero) and the infinite train's
# rightmost Bloch waves; eigenvalues found near each shift. (The long train's own rightmost
# mode at the previous speed is no good shift: inside a band its modes differ in real part
# by less than their spacing, and Arnoldi there takes 30x longer.)
_SHIFTS_RIGHTMOST = 3
_SHIFTS_NEAR_ZERO = 2
_SHIFTS_BLOCH = 2
_EIGENVALUES_PER_SHIFT = 6
_BLOCH_K = np.linspace(0.0, math.pi, 61)


def _bloch_eigenvalues(params, without, U: float) -> np.ndarray:
    """Eigenvalues s of the infinite train's unit cell, s^2 M + s C(k) + K(k), over k in [0, pi]."""
    blocks = bloch_blocks(params.replace(U=U), without=without)
    return (1j * companion_roots(blocks.M, blocks.damping(_BLOCH_K), blocks.stiffness(_BLOCH_K))).ravel()


def _predicted_shifts(params, without, short: SpeedModel, U: float) -> tuple[list[complex], float]:
    eigs = short.eigenvalues([U])[0]
    scale = float(spectral_scale(eigs))
    upper = eigs[eigs.imag >= 0]
    shifts = list(upper[np.argsort(-upper.real)][:_SHIFTS_RIGHTMOST])
    shifts += list(upper[np.argsort(np.abs(upper))][:_SHIFTS_NEAR_ZERO])
    bloch = _bloch_eigenvalues(params, without, U)
    bloch = bloch[bloch.imag >= 0]
    shifts += list(bloch[np.argsort(-bloch.real)][:_SHIFTS_BLOCH])
    distinct: list[complex] = []
    for s in shifts:
        if all(abs(s - t) > 1e-6 * scale for t in distinct):
            distinct.append(complex(s))
    return distinct, scale


def _near_shifts(model: SpeedModel, U: float, shifts: list[complex]) -> tuple[np.ndarray, np.ndarray]:
    """The long train's eigenvalues (and q-shapes) near each shift, by shift-invert Arnoldi."""
    mats = model.matrices(U)
    value_parts: list[np.ndarray] = []
    shape_parts: list[np.ndarray] = []
    for sigma in shifts:
        # a shift on an eigenvalue of the long train itself would make P(sigma) singular
        for nudge in (0.0, 1e-7, 1e-5):
            try:
                s, q = eigenvalues_near(mats, sigma * (1 + nudge) + nudge, _EIGENVALUES_PER_SHIFT, vectors=True)
                break
            except (RuntimeError, np.linalg.LinAlgError):
                continue
        else:
            raise RuntimeError(f"shift-invert found no eigenvalues near the predicted mode {sigma!r} "
                               f"at U = {U} m/s")
        value_parts.append(s)
        shape_parts.append(q)
    values, shapes = np.concatenate(value_parts), np.concatenate(shape_parts, axis=1)
    # the same eigenvalue found near two shifts counts once: the same value and the same shape
    # (a train's nearly double eigenvalues, as of modes symmetric and antisymmetric about its
    # middle, differ in shape)
    keep: list[int] = []
    unit = shapes / np.linalg.norm(shapes, axis=0)
    for i in np.argsort(values.real):
        if all(abs(values[i] - values[j]) > 1e-9 * max(1.0, abs(values[i]))
               or abs(np.vdot(unit[:, i], unit[:, j])) < 0.99 for j in keep):
            keep.append(int(i))
    return values[keep], shapes[:, keep]


@one_blas_thread
def long_first_onset(params, speeds: np.ndarray, without: tuple[str, ...] = (), *,
                     dense_check: bool = True) -> FirstOnset:
    """The first onset of a long train (identical cars) with banded solves only.

    At each grid speed, lowest first, the long train's eigenvalues are found
    by shift-invert Arnoldi (`trainss.solvers.eigenvalues_near`) near the
    modes where an instability is predicted (`_predicted_shifts`); the first
    speed where one grows brackets the onset, which Newton's method locates
    on the banded crossing condition. Up to `DENSE_CHECK_STATES` states the
    result is checked by dense spectra at the grid speeds around it, and the
    grid is scanned densely if the check fails (route ``"dense"``);
    ``dense_check=False`` leaves the banded result as it is (for testing it).
    """
    model = speed_model(params, without=without, sparse=True)
    short = speed_model(params.replace(n_cars=min(PREDICTOR_CARS, params.n_cars)), without=without)
    pencil = Pencil(model)
    found_at = None
    for j, U in enumerate(speeds):
        shifts, scale = _predicted_shifts(params, without, short, float(U))
        values, shapes = _near_shifts(model, float(U), shifts)
        growing = unstable_mask(values, scale)
        for i in np.flatnonzero(growing):
            # Arnoldi's values carry more round-off than a dense solve: polish the suspects by Newton
            polished = refine_eigenvalue(pencil, float(U), complex(values[i]), pencil.scaled(shapes[:, i]))
            if polished is not None and abs(polished[0] - values[i]) <= 1e-6 * scale:
                values[i], shapes[:, i] = polished[0], pencil.shape(polished[1])
        growing = unstable_mask(values, scale)
        if growing.any():
            found_at = j
            break
    if found_at is None:
        result = FirstOnset("none", math.nan, math.nan)
    elif found_at == 0:
        pick = np.flatnonzero(growing)[np.argmax(values[growing].real)]
        s = complex(values[pick])
        result = FirstOnset("unstable", float(speeds[0]), abs(s.imag) / (2 * math.pi), route="long",
                            fastest=(s, shapes[:, pick]))
    else:
        lo, hi = float(speeds[found_at - 1]), float(speeds[found_at])
        crossings = []
        for i in np.flatnonzero(growing & (values.imag >= -ZERO_RTOL * scale)):
            crossing = crossing_from(pencil, hi, complex(values[i]), shapes[:, i], scale)
            if crossing is not None and lo < crossing.U <= hi * (1 + 1e-12) and crossing.slope.real > 0:
                crossings.append(crossing)
        if not crossings:
            raise RuntimeError(f"Newton did not locate the onset between {lo} and {hi} m/s")
        c = min(crossings, key=lambda c: c.U)
        result = FirstOnset(c.kind, c.U, c.omega / (2 * math.pi), c, "long")
    if dense_check and 4 * params.n_cars <= DENSE_CHECK_STATES:
        result = _dense_checked(params, speeds, without, result)
    return result


def _dense_checked(params, speeds: np.ndarray, without, result: FirstOnset) -> FirstOnset:
    """Dense spectra at the grid speeds around a long train's onset, and just below it.

    The train must be stable at the grid speed below the onset and just below
    the onset itself (no other mode crossed first in the same interval), and
    unstable at the grid speed above; otherwise the grid is scanned densely
    (route ``"dense"``).
    """
    dense = speed_model(params, without=without)
    if result.kind == "none":
        points, expected = speeds[-1:], [False]
    elif result.kind == "unstable":
        points, expected = speeds[:1], [True]
    else:
        k = int(np.searchsorted(speeds, result.U))
        points = np.array([speeds[k - 1], result.U * (1 - 1e-7), speeds[k]])
        expected = [False, False, True]
    unstable = [unstable_count(e) > 0 for e in dense.eigenvalues(points)]
    if unstable == expected:
        return replace(result, solves=len(points))
    return replace(scan_first_onset(dense, speeds), route="dense")


@one_blas_thread
def first_loss(params, speeds: np.ndarray, without: tuple[str, ...] = ()) -> Loss | None:
    """The first loss of stability of a train of any length on a sorted grid (None: stable).

    Up to DENSE_ONSET_STATES first-order states, or for cars that differ, the
    grid is scanned with dense spectra (`scan_first_onset`); longer trains of
    identical cars take the banded route (`long_first_onset`).
    """
    # the banded route's predictions (end-car and band modes) are the paper car's; a bogie train is
    # scanned densely at any length
    dense_route = (4 * params.n_cars <= DENSE_ONSET_STATES or not params.is_uniform
                   or isinstance(params, BogieTrainParameters))
    if dense_route:
        model = speed_model(params, without=without)
        found = scan_first_onset(model, speeds)
    else:
        model = speed_model(params, without=without, sparse=True)
        found = long_first_onset(params, speeds, without)
    if found.kind == "none":
        return None
    if found.kind == "unstable":
        if found.fastest is None:
            return unstable_loss(speed_model(params, without=without), float(speeds[0]))
        s, q = found.fastest
        return Loss("unstable", float(speeds[0]), s, abs(s.imag) if found.f_hz > 0 else 0.0, q)
    if found.route == "dense" or dense_route or found.crossing is None:
        model = speed_model(params, without=without)
    if found.crossing is None:  # bisected without a Newton crossing: the mode just past it
        loss = bisected_losses(model, float(speeds[np.searchsorted(speeds, found.U) - 1]),
                                float(speeds[np.searchsorted(speeds, found.U)]), 0, 1)[0]
    else:
        loss = loss_past(Pencil(model), found.crossing)
    if start_speed(model, speeds, loss.U) is not None:
        return replace(loss, kind="divergence", U=float(speeds[0]), omega=0.0,
                       eigenvalue=complex(loss.eigenvalue.real))
    return loss


#: `first_loss` scans densely up to this many first-order states (4N); a dense scan of a
#: 50-car train costs about as much as the banded route.
DENSE_ONSET_STATES = 200
