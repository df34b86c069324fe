"""The first onset continued from a neighbouring train's, with a global check (`first_onset`,
`first_onsets`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from .._threads import one_blas_thread
from ..errors import InputError
from ..model import SpeedModel
from .onset_scan import (
    FirstOnset,
    Spectra,
    crossings_below,
    from_start,
    located,
    scan,
    scan_first_onset,
    unstable_at_start,
)
from .pencil import Crossing, Pencil, refine_divergence, refine_flutter
from .tolerance import ZERO_RTOL, eigensystem, spectral_scale, unstable_count


# ---- continuation from a neighbouring train -------------------------------------------------
def _watched(humps: Sequence[int], below: int) -> list[int]:
    return sorted({j for m in humps for j in (m - 1, m, m + 1) if 0 < j < below})


def _moved(humps: Sequence[int], spectra: Spectra, below: int) -> tuple[int, ...]:
    out = []
    for m in humps:
        window = [j for j in (m - 1, m, m + 1) if 0 < j < below]
        if window:
            top = max(window, key=spectra.abscissa)
            if top not in out:
                out.append(top)
    return tuple(out)


def _refined(pencil: Pencil, seed: Crossing) -> Crossing | None:
    if seed.kind == "flutter":
        return refine_flutter(pencil, seed.U, seed.omega, seed.vector)
    return refine_divergence(pencil, seed.U, seed.vector.real)


# A continued crossing that fails the global check because another branch is unstable below
# it is replaced by that branch's crossing (Newton from its modes), and checked again, at most
# this many times before the grid is scanned.
_MAX_SWITCHES = 3


def _checked(pencil: Pencil, spectra: Spectra, found: Crossing, humps: Sequence[int], known_below: float,
             guided: bool = False) -> FirstOnset | int | str:
    """The global check of a candidate crossing.

    Checked are the first grid speed, every grid speed from two below the
    neighbour's onset ``known_below`` (below which the neighbour was stable)
    up to the candidate's interval, the watched humps below that, and the grid
    speed above the candidate. Returns the onset when it passes; the lowest
    checked grid index where the train is already unstable, when another
    branch crosses first; or why else it fails. ``guided``: the crossing in the
    candidate's grid interval is located as a scan would (`located`), not
    taken from the candidate.
    """
    speeds = spectra.speeds
    k = int(np.searchsorted(speeds, found.U))  # speeds[k - 1] < U <= speeds[k]
    # the neighbour was stable below its own onset; above it (a candidate that rose) is new ground
    start = max(1, min(k - 2, int(np.searchsorted(speeds, known_below)) - 2))
    check = sorted({0, *range(start, k + 1), *_watched(humps, start)})
    eigs = dict(zip(check, spectra.at(check)))
    below = [i for i in check if i < k and unstable_count(eigs[i]) > 0]
    if below:
        return below[0]
    count = unstable_count(eigs[k])
    if count == 0:  # a window between two grid speeds, which the grid scan does not see
        return "check failed"
    scale = float(spectral_scale(eigs[k]))
    if found.kind == "flutter" and found.omega <= ZERO_RTOL * scale:
        return "newton failed"
    middle = 0.5 * (speeds[k - 1] + speeds[k])
    if not guided and count == (2 if found.kind == "flutter" else 1) and found.U > middle:
        # the scan's bisection looks at the interval's middle first: a mode unstable there, below
        # the candidate, crossed and restabilised inside the interval, and the bisection takes it
        spectra.solves += 1
        guided = bool(unstable_count(eigensystem(spectra.model.state_matrix(float(middle)))) > 0)
    if guided or count != (2 if found.kind == "flutter" else 1):
        # other modes cross in the same interval: locate the crossing there as the scan does
        lowest = located(pencil, spectra, k)
        if lowest is None:
            return "newton failed"
        found = lowest
    return FirstOnset(found.kind, found.U, found.omega / (2 * math.pi), found, "continued",
                      _moved(humps, spectra, start), spectra.solves)


def _continued(model: SpeedModel, speeds: np.ndarray, seeds: Sequence[Crossing], humps: Sequence[int],
               spectra: Spectra, known_below: float) -> FirstOnset | str:
    """A seed's crossing continued to this train, or why not ("newton failed", "check failed").

    The seeds are tried in turn until Newton converges to an up-crossing in
    the speed range. When the check finds another branch unstable below it,
    that branch's crossing is taken instead (route ``"switched"``) and checked.
    """
    pencil = Pencil(model)
    for seed in seeds:
        found = _refined(pencil, seed)
        if found is not None and found.slope.real > 0 and speeds[0] < found.U <= speeds[-1]:
            break
    else:
        return "newton failed"
    result = _checked(pencil, spectra, found, humps, known_below)
    for _ in range(_MAX_SWITCHES):
        if not isinstance(result, int):
            break
        found = crossings_below(pencil, spectra, float(speeds[result]), float(speeds[0]))
        if found is None:
            return "check failed"
        # a branch found unstable below is no continuation: its interval is searched as a scan would
        result = _checked(pencil, spectra, found, humps, known_below, guided=True)
        if isinstance(result, FirstOnset):
            result = replace(result, route="switched")
    if isinstance(result, int):
        return "check failed"
    return result


@one_blas_thread
def first_onset(model: SpeedModel, speeds: np.ndarray, *, seed: Crossing | Sequence[Crossing] | None = None,
                humps: Sequence[int] = (), known: dict[int, np.ndarray] | None = None,
                known_below: float | None = None) -> FirstOnset:
    """The first onset of a train on a sorted speed grid, continued from a neighbour's when given.

    With a ``seed`` (a neighbouring train's crossing) Newton's method on the
    crossing condition gives this train's crossing from it in a few solves;
    it is accepted when the global check passes: the train is stable at the
    first grid speed, at the grid speed just below the crossing and around
    the neighbour's ``humps`` below it (where another branch would cross
    first), and unstable at the grid speed just above (so the grid scan would
    report the same interval, where the lowest crossing is taken). Otherwise,
    or without a seed, the grid is scanned (`scan_first_onset`). ``seed`` may
    be a sequence of crossings, tried in turn. ``known_below`` is the lowest
    onset of the neighbours (default the last seed's): every grid speed from
    two below it up to the crossing is checked. ``known`` holds spectra already
    solved at grid indices (a map's eigenvalues); when they cover the grid the
    scan costs nothing more and is taken directly.
    """
    return from_start(_first_onset(model, speeds, seed, humps, known, known_below), model, speeds)


def _first_onset(model: SpeedModel, speeds: np.ndarray, seed, humps, known, known_below) -> FirstOnset:
    spectra = Spectra(model, speeds, known)
    if spectra.count(0) > 0:
        return unstable_at_start(spectra)
    route = "scan"
    seeds = [seed] if isinstance(seed, Crossing) else list(seed or ())
    if seeds and len(spectra.values) < speeds.size:
        below = seeds[-1].U if known_below is None else known_below
        found = _continued(model, speeds, seeds, humps, spectra, below)
        if isinstance(found, FirstOnset):
            return found
        route = found
    return scan(spectra, False, route)


@one_blas_thread
def first_onsets(models: Sequence[SpeedModel], speeds: np.ndarray, parents: Sequence[int | None], *,
                 known: Sequence[dict[int, np.ndarray]] | None = None,
                 neighbours: Sequence[Sequence[int]] | None = None) -> list[FirstOnset]:
    """First onsets of a sequence of trains, each continued from a neighbour's.

    ``parents[i]`` is the index (< i) of the train whose onset seeds train
    ``i`` (a grid neighbour in a map), or None to scan. ``neighbours[i]`` are
    further earlier trains next to it (in a map, the one in the row above):
    their crossings are further seeds, their humps are watched too, and the
    check covers every grid speed from two below the lowest of their onsets.
    When a train's check finds an instability below its continued onset
    (another branch now crosses first), its ancestors, which were continued on
    the old branch, are scanned again, nearest first, until one whose result
    stands. ``known[i]`` are spectra of train ``i`` already solved at grid
    indices.
    """
    results: list[FirstOnset] = []
    for i, model in enumerate(models):
        parent = parents[i]
        if parent is not None and not 0 <= parent < i:
            raise InputError(f"parents[{i}] = {parent!r} must be an earlier index or None")
        given = None if known is None else known[i]
        # a train of another length (n_cars swept) is no neighbour
        if parent is not None and models[parent].M.shape != model.M.shape:
            parent = None
        others = [j for j in (() if neighbours is None else neighbours[i])
                  if 0 <= j < i and j != parent and models[j].M.shape == model.M.shape]
        if parent is None:
            result = first_onset(model, speeds, known=given)
        else:
            grandparent = parents[parent]
            seeds = _predicted(results[parent], None if grandparent is None else results[grandparent])
            seeds += [c for c in (results[j].crossing for j in others) if c is not None]
            onsets_near = [results[j].U for j in (parent, *others) if math.isfinite(results[j].U)]
            humps = tuple(dict.fromkeys(m for j in (parent, *others) for m in results[j].humps))
            result = first_onset(model, speeds, seed=seeds, humps=humps, known=given,
                                 known_below=min(onsets_near) if onsets_near else None)
        results.append(result)
        if (result.route in ("check failed", "switched") and parent is not None
                and _below(result, results[parent], speeds)):
            _backtrack(models, speeds, parents, results, parent)
    return results


def _predicted(parent: FirstOnset, grandparent: FirstOnset | None) -> list[Crossing]:
    """Seeds for a train from its parent's crossing: the secant extrapolation through the
    grandparent's first (a second-order predictor), then the parent's crossing itself."""
    if parent.crossing is None:
        return []
    seeds = [parent.crossing]
    before = None if grandparent is None else grandparent.crossing
    if before is not None and before.kind == parent.crossing.kind:
        U = 2 * parent.crossing.U - before.U
        omega = 2 * parent.crossing.omega - before.omega
        if U > 0 and omega >= 0:
            seeds.insert(0, replace(parent.crossing, U=U, omega=omega))
    return seeds


def _below(result: FirstOnset, parent: FirstOnset, speeds: np.ndarray) -> bool:
    """True when a train's onset lies below the grid speeds its parent's check covered (the two
    under the parent's onset): a branch there could have been unstable in the parent too."""
    if not math.isfinite(result.U):
        return False
    if not math.isfinite(parent.U):
        return True
    return int(np.searchsorted(speeds, result.U)) < int(np.searchsorted(speeds, parent.U)) - 2


def _backtrack(models, speeds, parents, results, index) -> None:
    """Scan again the continued ancestors of the last train, whose check found a lower branch,
    nearest first, until one whose result stands."""
    while index is not None and results[index].route in ("continued", "switched"):
        rescanned = scan_first_onset(models[index], speeds)
        same = (rescanned.kind == results[index].kind
                and abs(rescanned.U - results[index].U) <= 1e-6 * max(1.0, abs(rescanned.U)))
        results[index] = replace(rescanned, route="rescanned", solves=rescanned.solves + results[index].solves)
        if same:
            return
        index = parents[index]
