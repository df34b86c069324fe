"""Every loss of stability on a speed grid (`losses`, `Loss`), for `trainss.onsets`."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._threads import one_blas_thread
from ..model import SpeedModel
from .onset_scan import BISECTION_ATOL, BISECTION_RTOL
from .pencil import Crossing, Pencil, refine_eigenvalue, refine_flutter
from .stiffness_roots import divergence_speeds, start_speed
from .tolerance import ZERO_RTOL, eigensystem, is_oscillatory, spectral_scale, unstable_count, unstable_mask


# ---- every loss of stability on a grid (``onsets``) --------------------------------------------
@dataclass(frozen=True, eq=False)
class Loss:
    """One loss of stability found on a speed grid.

    ``kind`` is ``"flutter"``, ``"divergence"`` or ``"unstable"`` (already
    unstable at the grid's first speed ``U``, with the fastest-growing mode).
    ``eigenvalue`` is the critical eigenvalue just past the onset (1/s),
    ``omega`` its frequency (rad/s, 0 when it is real) and ``shape`` its mode
    shape q in the model's coordinates (m, rad).
    """

    kind: str
    U: float
    eigenvalue: complex
    omega: float
    shape: np.ndarray


# A located crossing is reported with its eigenvalue this far past it (relative), where the
# mode already grows: as the bisection's upper bracket did.
_PAST_RTOL = 1e-7


def loss_past(pencil: Pencil, crossing: Crossing) -> Loss:
    past = crossing.U * (1 + _PAST_RTOL) + BISECTION_ATOL
    predicted = crossing.eigenvalue + crossing.slope * (past - crossing.U)
    refined = refine_eigenvalue(pencil, past, predicted, crossing.vector)
    s, v = refined if refined is not None else (predicted, crossing.vector)
    if crossing.kind == "divergence":
        return Loss("divergence", crossing.U, complex(s.real), 0.0, pencil.shape(v.real.astype(complex)))
    return Loss("flutter", crossing.U, complex(s), abs(s.imag), pencil.shape(v))


def _crossings_in(pencil: Pencil, model: SpeedModel, lo: float, hi: float, upper: np.ndarray,
                  divergences: list[Crossing]) -> tuple[list[Crossing], float]:
    """Every crossing in (lo, hi]: flutters by Newton from the complex modes unstable at hi
    (``upper`` is the spectrum there; duplicates merged), divergences from
    ``divergence_speeds``."""
    eigs = upper
    scale = float(spectral_scale(eigs))
    found: list[Crossing] = [c for c in divergences if lo < c.U <= hi]
    oscillating = np.abs(eigs.imag) > ZERO_RTOL * scale
    if not np.any(unstable_mask(eigs, scale) & oscillating):  # no flutter here: no vectors needed
        return sorted(found, key=lambda c: c.U), scale
    eigs, vecs = eigensystem(model.state_matrix(hi), vectors=True)
    oscillating = np.abs(eigs.imag) > ZERO_RTOL * scale
    for i in np.flatnonzero(unstable_mask(eigs, scale) & oscillating & (eigs.imag > 0)):
        crossing = refine_flutter(pencil, hi, float(eigs[i].imag), pencil.scaled(vecs[:pencil.n, i]))
        if crossing is None or not lo < crossing.U <= hi * (1 + 1e-12):
            continue
        if not any(c.kind == crossing.kind and abs(c.U - crossing.U) <= 1e-8 * max(1.0, crossing.U)
                   and abs(c.omega - crossing.omega) <= 1e-8 * scale for c in found):
            found.append(crossing)
    return sorted(found, key=lambda c: c.U), scale


def bisected_losses(model: SpeedModel, lo: float, hi: float, count_lo: int, count_hi: int) -> list[Loss]:
    """The reference route: bisect for each rise of the unstable count in [lo, hi]."""
    out = []
    while count_hi > count_lo:
        a, b = lo, hi
        while b - a > max(BISECTION_RTOL * abs(b), BISECTION_ATOL):
            mid = 0.5 * (a + b)
            if unstable_count(eigensystem(model.state_matrix(mid))) > count_lo:
                b = mid
            else:
                a = mid
        eigs, vecs = eigensystem(model.state_matrix(b), vectors=True)
        scale = float(spectral_scale(eigs))
        unstable = np.flatnonzero(unstable_mask(eigs, scale))
        newest = unstable[np.argmin(eigs.real[unstable])]
        partner = unstable[np.argmin(np.abs(eigs[unstable] - eigs[newest].conjugate()))]
        chosen = newest if eigs[newest].imag >= 0 else partner
        s = complex(eigs[chosen])
        kind = "flutter" if is_oscillatory(s, scale) else "divergence"
        shape = vecs[:model.M.shape[0], chosen]
        if kind == "flutter":
            out.append(Loss(kind, 0.5 * (a + b), s, abs(s.imag), shape))
        else:
            out.append(Loss(kind, 0.5 * (a + b), complex(s.real), 0.0, shape.real.astype(complex)))
        lo, count_lo = b, int(unstable_count(eigs))
        if b >= hi:
            break
    return out


def unstable_loss(model: SpeedModel, U: float) -> Loss:
    eigs, vecs = eigensystem(model.state_matrix(U), vectors=True)
    scale = float(spectral_scale(eigs))
    unstable = np.flatnonzero(unstable_mask(eigs, scale) & (eigs.imag >= 0))
    pick = unstable[np.argmax(eigs.real[unstable])]
    s = complex(eigs[pick])
    return Loss("unstable", float(U), s, abs(s.imag) if is_oscillatory(s, scale) else 0.0,
                vecs[:model.M.shape[0], pick])


@one_blas_thread
def losses(model: SpeedModel, speeds: np.ndarray, *, bisect: bool = False) -> list[Loss]:
    """Every loss of stability on a sorted speed grid, in ascending speed.

    The unstable count is solved at every grid speed (stacked); in each
    interval where it rises, the crossings are located: flutters by Newton
    from the complex modes unstable at its upper end, divergences as the real
    roots of det K(U) (`divergence_speeds`). They are accepted when they are
    all losses (no mode restabilises there) and account for the whole rise (a
    flutter pair counts two); otherwise, or with ``bisect``, the rise is
    bisected (the reference route). A train unstable at the first
    speed gives a first loss of kind ``"unstable"``.
    """
    spectra = model.eigenvalues(speeds)
    counts = np.asarray(unstable_count(spectra))  # one count per grid speed
    out: list[Loss] = []
    if counts[0] > 0:
        out.append(unstable_loss(model, float(speeds[0])))
    pencil = Pencil(model)
    rising = np.flatnonzero(np.diff(counts) > 0)
    divergences = [] if bisect or rising.size == 0 else divergence_speeds(pencil, float(speeds[0]), float(speeds[-1]))
    for i in rising:
        lo, hi = float(speeds[i]), float(speeds[i + 1])
        rise = int(counts[i + 1] - counts[i])
        if not bisect:
            crossings, _scale = _crossings_in(pencil, model, lo, hi, spectra[i + 1], divergences)
            ups = [c for c in crossings if c.slope.real > 0]
            # accepted when the crossings are all losses and account for the whole rise
            if len(ups) == len(crossings) and sum(2 if c.kind == "flutter" else 1 for c in ups) == rise:
                out.extend(loss_past(pencil, c) for c in ups)
                continue
        out.extend(bisected_losses(model, lo, hi, int(counts[i]), int(counts[i + 1])))
    if counts[0] == 0 and out and start_speed(model, speeds, out[0].U) is not None:
        # the rigid-body modes' zero eigenvalues start growing at the first speed (`start_speed`)
        at_start = [loss for loss in out if start_speed(model, speeds, loss.U) is not None]
        first = min(at_start, key=lambda loss: abs(loss.eigenvalue.imag))
        out = [replace(first, kind="divergence", U=float(speeds[0]), omega=0.0,
                       eigenvalue=complex(first.eigenvalue.real))] + out[len(at_start):]
    return out
