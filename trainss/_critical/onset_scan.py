"""The first onset on a speed grid, scanned from its lowest speed (`scan_first_onset`, `FirstOnset`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .._threads import one_blas_thread
from ..model import SpeedModel
from .pencil import Crossing, Pencil, refine_divergence, refine_flutter
from .stiffness_roots import divergence_speeds, start_speed
from .tolerance import ZERO_RTOL, eigensystem, is_oscillatory, spectral_scale, unstable_count, unstable_mask


# ---- the first onset on a speed grid ----------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FirstOnset:
    """The first loss of stability of one train on a speed grid.

    ``kind`` is ``"none"`` (stable at every grid speed; ``U`` and ``f_hz`` NaN),
    ``"flutter"``, ``"divergence"`` or ``"unstable"`` (already unstable at the
    first speed, which is then ``U``; ``f_hz`` is the frequency of its
    fastest-growing mode). ``crossing`` is the located crossing (the seed for a
    neighbouring train). ``route`` says how it was found: ``"continued"``
    (Newton from a neighbour's onset, global check passed), ``"scan"`` (no
    neighbour), ``"switched"`` (the continuation found another branch unstable
    below it, whose crossing, found by Newton, passed the check instead),
    ``"newton failed"`` or ``"check failed"`` (a neighbour's onset could not be
    continued, or the global check failed, and the grid was scanned) and
    ``"rescanned"`` (scanned again after a later train found a branch its
    continuation had missed). ``humps`` are the grid indices of the local maxima
    of the largest real part below the onset that the global check of a
    neighbour watches; ``solves`` is the number of dense eigenvalue problems
    solved. ``fastest`` is the fastest-growing eigenvalue and its shape when the
    train is unstable at the first speed (the banded route only).
    """

    kind: str
    U: float
    f_hz: float
    crossing: Crossing | None = None
    route: str = "scan"
    humps: tuple[int, ...] = ()
    solves: int = 0
    fastest: tuple[complex, np.ndarray] | None = field(default=None, repr=False)


class Spectra:
    """Eigenvalues of one train at grid speeds, solved in stacked calls and kept."""

    def __init__(self, model: SpeedModel, speeds: np.ndarray, known: dict[int, np.ndarray] | None = None):
        self.model, self.speeds = model, speeds
        self.values: dict[int, np.ndarray] = dict(known or {})
        self.solves = 0

    def at(self, indices: Sequence[int]) -> list[np.ndarray]:
        missing = sorted({int(i) for i in indices} - set(self.values))
        if missing:
            for i, eigs in zip(missing, self.model.eigenvalues(self.speeds[missing])):
                self.values[i] = eigs
            self.solves += len(missing)
        return [self.values[int(i)] for i in indices]

    def count(self, index: int) -> int:
        return int(unstable_count(self.at([index])[0]))

    def abscissa(self, index: int) -> float:
        """Largest real part at a grid speed already solved."""
        return float(self.values[index].real.max())

    def humps(self, below: int) -> tuple[int, ...]:
        """The CHECK_HUMPS highest local maxima of the largest real part strictly inside (0, below),
        from a scan that solved every grid speed up to ``below``."""
        if below < 3:
            return ()
        alpha = np.array([self.abscissa(i) for i in range(below)])
        inner = np.arange(1, below - 1)
        peaks = inner[(alpha[inner] >= alpha[inner - 1]) & (alpha[inner] >= alpha[inner + 1])]
        return tuple(int(m) for m in peaks[np.argsort(-alpha[peaks])][:CHECK_HUMPS])


def _fastest_growing(eigs: np.ndarray) -> complex:
    unstable = np.flatnonzero(unstable_mask(eigs))
    pick = unstable[np.argmax(eigs.real[unstable])]
    chosen = eigs[pick]
    return complex(chosen.conjugate() if chosen.imag < 0 else chosen)


def unstable_at_start(spectra: Spectra) -> FirstOnset:
    s = _fastest_growing(spectra.at([0])[0])
    return FirstOnset("unstable", float(spectra.speeds[0]), abs(s.imag) / (2 * math.pi),
                      solves=spectra.solves)


def scan(spectra: Spectra, bisect: bool, route: str) -> FirstOnset:
    first = _first_unstable_index(spectra)
    if first is None:
        return FirstOnset("none", math.nan, math.nan, None, route, spectra.humps(spectra.speeds.size),
                          spectra.solves)
    if first == 0:
        return replace(unstable_at_start(spectra), route=route)
    pencil = Pencil(spectra.model)
    crossing = None if bisect else located(pencil, spectra, first)
    if crossing is None:
        U, kind, f_hz, crossing = _bisected(spectra, pencil, first)
    else:
        U, kind, f_hz = crossing.U, crossing.kind, crossing.omega / (2 * math.pi)
    return FirstOnset(kind, U, f_hz, crossing, route, spectra.humps(first), spectra.solves)


# The scan solves this many grid speeds per stacked call, from the lowest up.
_SCAN_BLOCK = 8


def _first_unstable_index(spectra: Spectra) -> int | None:
    """Lowest grid index with an unstable eigenvalue."""
    end = spectra.speeds.size
    for first in range(0, end, _SCAN_BLOCK):
        block = list(range(first, min(first + _SCAN_BLOCK, end)))
        for i, eigs in zip(block, spectra.at(block)):
            if unstable_count(eigs) > 0:
                return i
    return None


def crossing_from(pencil: Pencil, U: float, s: complex, q: np.ndarray, scale: float) -> Crossing | None:
    """Newton on the crossing condition from an eigenvalue s with shape q (model coordinates)."""
    v = pencil.scaled(np.asarray(q, dtype=complex))
    if is_oscillatory(s, scale):
        found = refine_flutter(pencil, U, abs(s.imag), v if s.imag >= 0 else v.conj())
        if found is not None and found.omega > ZERO_RTOL * scale:
            return found
    return refine_divergence(pencil, U, v.real if np.linalg.norm(v.real) >= np.linalg.norm(v.imag) else v.imag)


def crossings_below(pencil: Pencil, spectra: Spectra, hi: float, lo: float) -> Crossing | None:
    """The lowest up-crossing in (lo, hi] of the modes unstable at the speed ``hi``, by Newton from
    each of them (None when no Newton lands there)."""
    eigs, vecs = eigensystem(spectra.model.state_matrix(hi), vectors=True)
    spectra.solves += 1
    scale = float(spectral_scale(eigs))
    growing = unstable_mask(eigs, scale)
    oscillating = np.abs(eigs.imag) > ZERO_RTOL * scale
    found = []
    for i in np.flatnonzero(growing & oscillating & (eigs.imag > 0)):
        crossing = crossing_from(pencil, hi, complex(eigs[i]), vecs[:pencil.n, i], scale)
        if crossing is not None and lo < crossing.U <= hi * (1 + 1e-12) and crossing.slope.real > 0:
            found.append(crossing)
    if np.any(growing & ~oscillating) and not pencil.sparse:
        # divergences: the roots of det K(U) there (Newton from a mode jumps between the close
        # roots of a long train's band)
        found += [c for c in divergence_speeds(pencil, lo, hi) if c.slope.real > 0]
    return min(found, key=lambda c: c.U) if found else None


# The crossing in a grid interval is sought where the reference bisection of the unstable count
# goes: its first _GUIDE_STEPS halvings are taken (one solve each), so that a mode that crosses
# and restabilises inside the interval, and holds a midpoint, is not passed over; then Newton
# gives the lowest crossing of the modes unstable at the top of the remaining bracket.
_GUIDE_STEPS = 3


def located(pencil: Pencil, spectra: Spectra, index: int) -> Crossing | None:
    """The first up-crossing between grid speeds index - 1 and index (None if Newton misses it)."""
    lo, hi = float(spectra.speeds[index - 1]), float(spectra.speeds[index])
    for _ in range(_GUIDE_STEPS):
        mid = 0.5 * (lo + hi)
        spectra.solves += 1
        if unstable_count(eigensystem(spectra.model.state_matrix(mid))) > 0:
            hi = mid
        else:
            lo = mid
    return crossings_below(pencil, spectra, hi, lo)


def _bisected(spectra: Spectra, pencil: Pencil, index: int) -> tuple[float, str, float, Crossing | None]:
    """The old route: bisection of the unstable count in the bracket, then the mode just past."""
    model = spectra.model
    lo, hi = float(spectra.speeds[index - 1]), float(spectra.speeds[index])
    while hi - lo > max(BISECTION_RTOL * abs(hi), BISECTION_ATOL):
        mid = 0.5 * (lo + hi)
        spectra.solves += 1
        if unstable_count(eigensystem(model.state_matrix(mid))) > 0:
            hi = mid
        else:
            lo = mid
    eigs, vecs = eigensystem(model.state_matrix(hi), vectors=True)
    spectra.solves += 1
    scale = float(spectral_scale(eigs))
    unstable = np.flatnonzero(unstable_mask(eigs, scale))
    newest = unstable[np.argmin(eigs.real[unstable])]
    s = complex(eigs[newest])
    kind = "flutter" if is_oscillatory(s, scale) else "divergence"
    crossing = crossing_from(pencil, 0.5 * (lo + hi), s, vecs[:pencil.n, newest], scale)
    return 0.5 * (lo + hi), kind, abs(s.imag) / (2 * math.pi) if kind == "flutter" else 0.0, crossing


#: Bisection (the reference route) stops when the bracket is below this fraction of the speed.
BISECTION_RTOL = 1e-7
BISECTION_ATOL = 1e-9  # m/s, for onsets at (nearly) zero speed


@one_blas_thread
def scan_first_onset(model: SpeedModel, speeds: np.ndarray, *, bisect: bool = False) -> FirstOnset:
    """The first onset by scanning the grid from its lowest speed (no neighbour needed).

    The eigenvalues are solved at the grid speeds, lowest first, until one is
    unstable; the crossing in the interval below it is located by Newton from
    the unstable modes there, or by bisection of the unstable count (to 1e-7
    relative) when ``bisect`` is true or Newton does not land in the interval.
    With ``bisect`` this is the exhaustive scan-and-bisection route, the
    reference the continuation is tested against.
    """
    return from_start(scan(Spectra(model, speeds), bisect, "scan"), model, speeds)


def from_start(onset: FirstOnset, model: SpeedModel, speeds: np.ndarray) -> FirstOnset:
    """An onset within the rounding of a first speed with rigid-body modes is that speed (`start_speed`)."""
    if onset.kind in ("flutter", "divergence") and start_speed(model, speeds, onset.U) is not None:
        return replace(onset, kind="divergence", U=float(speeds[0]), f_hz=0.0)
    return onset


#: The global check watches the CHECK_HUMPS highest local maxima of the largest real part
#: below the onset, where a branch that comes close to the axis would cross first: it solves
#: the spectrum at each maximum's grid speed and its two neighbours, and moves the maximum to
#: the highest of the three for the next train.
CHECK_HUMPS = 2
