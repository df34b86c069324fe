"""The ride response's computation: `ride_response` over speeds, and `system_psds` of any stable system."""

from __future__ import annotations

import functools
import math
import types
from collections.abc import Iterable, Mapping
from typing import Any

import control
import numpy as np

from .._arguments import check_params
from .._checks import force_speeds, increasing_grid, real_scalar
from .._critical import all_decaying, eigensystem
from .._integrals import half_grid, integrate
from .._limits import BUFFETING_PSD_VALUES, dense_state_bytes, require_memory
from .._threads import LARGE_DENSE_STATES, one_blas_thread, thread_map
from .._validity import speed_warning, tunnel_clearance, validity_warning
from ..buffeting import BuffetingForce
from ..comfort import (
    en12299_lateral_comfort_from_psd,
    sperling_wz,
    wd_weighting,
    weighted_rms_from_psd,
    wz_resolution,
)
from ..errors import InputError, InputTypeError
from ..model import coordinate_layout, speed_model
from ..parameters import TrainParameters
from ..statespace import FLOOR_POINTS, input_names, output_names, plant
from ._factor import spectral_factor
from ._grid import modal_grid
from ._modal import output_psds
from .results import COMBINED, RideResponse, RideStatistics
from .sources import BuffetingSource

__all__ = ["ride_response", "system_psds", "RIDE_OUTPUTS"]

RIDE_OUTPUTS = ("centre", "secondary", "floor")
"""The plant's output groups a ride response is computed for (`trainss.plant`)."""

GRID_DENSITY_RANGE = (1e-2, 1e2)
"""Allowed grid_density: a factor 100 coarser misses the modes, 100 finer changes no digit."""



def _named_sources(sources: Any) -> list[tuple[str, Any]]:
    """(name, source) pairs; a BuffetingForce becomes a BuffetingSource; names unique."""
    if isinstance(sources, Mapping):
        pairs = [(name, source) for name, source in sources.items()]
        for name, _ in pairs:
            if not isinstance(name, str) or not name:
                raise InputTypeError(f"sources has the key {name!r}; name each source with a non-empty string")
    else:
        if isinstance(sources, BuffetingForce) or hasattr(sources, "input_group"):
            sources = [sources]
        if isinstance(sources, (str, bytes)) or not isinstance(sources, Iterable):
            raise InputTypeError(f"sources = {sources!r:.80} is not a source, a sequence of sources or a mapping "
                                 "of names to sources (BuffetingForce, TrackIrregularity or any RandomSource)")
        pairs = [(None, source) for source in sources]
    if not pairs:
        raise InputError("sources is empty; give at least one source (BuffetingForce, TrackIrregularity, ...)")
    named: list[tuple[str, Any]] = []
    seen: dict[str, int] = {}
    for name, source in pairs:
        if isinstance(source, BuffetingForce):
            source = BuffetingSource(source)
        if not all(hasattr(source, member) for member in ("input_group", "band_hz", "input_csd")):
            raise InputTypeError(f"source {source!r:.80} is not a RandomSource: it needs input_group, band_hz(params) "
                                 "and input_csd(params, f_hz) (or give a BuffetingForce or TrackIrregularity)")
        if name is None:
            base = str(getattr(source, "name", type(source).__name__.lower()))
            seen[base] = seen.get(base, 0) + 1
            name = base if seen[base] == 1 else f"{base} {seen[base]}"
        named.append((name, source))
    names = [name for name, _ in named]
    if len(set(names)) != len(names) or COMBINED in names:
        raise InputError(f"source names {names!r} repeat a name or use {COMBINED!r} (the sum's name)")
    return named


def _stats_at_speed(f: np.ndarray, psd: np.ndarray, rows: dict, wz: dict | None, en12299: bool,
                    knots: np.ndarray) -> dict:
    """RMS values, W_d RMS, Wz (None: left out) and a_YP95 at one speed from the PSDs (n_sources, n_out, n_f).

    Every integral is `trainss._integrals`' (as `trainss.buffeting_response`'s), its breaks the sources' knots.
    """
    def rms(values: np.ndarray) -> np.ndarray:
        return np.sqrt(integrate(values, f, knots))

    accel = psd[:, rows["floor"]]                      # (n_sources, N, P, n_f)
    out = {"y": rms(psd[:, rows["y"]]), "alpha": rms(psd[:, rows["alpha"]]),
           "roll": None if rows["roll"] is None else rms(psd[:, rows["roll"]]),
           "stroke": rms(psd[:, rows["stroke"]]), "accel": rms(accel),
           "a_wd": weighted_rms_from_psd(f, accel, wd_weighting(), breaks_hz=knots),
           "wz": None if wz is None else sperling_wz(f, accel, **wz, breaks_hz=knots),
           "a_yp95": en12299_lateral_comfort_from_psd(f, accel).a_p95_mps2 if en12299 else None}
    return out


_CONVERGED = ("y", "alpha", "roll", "stroke", "accel", "a_wd")


def _grid_change(f: np.ndarray, psd: np.ndarray, rows: dict, full: dict, knots: np.ndarray) -> float:
    """Largest relative change of the RMS values when every other grid point (but the knots) is dropped."""
    kept = half_grid(f, knots)
    coarse = _stats_at_speed(f[kept], psd[..., kept], rows, None, False, knots)
    changes = [np.abs(coarse[k] / full[k] - 1)[full[k] > 0] for k in _CONVERGED if full[k] is not None]
    return max((float(c.max()) for c in changes if c.size), default=0.0)


@one_blas_thread
def ride_response(params: TrainParameters, sources: Any, speeds: Any = None, *, f_hz: Any = None,
                  grid_density: float = 1.0, keep_psd: bool | None = None, without: Iterable[str] | str = (),
                  wz_method: str = "classic", wz_resolution_hz: float | None = None,
                  en12299: bool = True) -> RideResponse:
    """Random response and comfort under independent sources.

    At each train speed U: the plant (`trainss.plant`, outputs
    `RIDE_OUTPUTS`, inputs the sources' groups) is diagonalised once
    (x = V z, A = V diag(s) V^-1); each source's inputs have the
    cross-spectral matrix L L^H (`RandomSource`); the outputs' PSDs are
    diag(H L L^H H^H) with H L = C V diag(1 / (i omega - s)) V^-1 B L + D L
    on a frequency grid that merges a log grid over the sources' bands with
    points around every mode (as dense as a mode's half-power band); the
    PSDs of independent sources add, and the RMS values are their integrals
    by Simpson's rule on near-even pairs of steps (docs/ride.md).

    Parameters
    ----------
    params : TrainParameters
        The train (the paper's car or a `trainss.BogieTrainParameters`); its
        U is replaced by each speed.
    sources : source, sequence of sources or mapping of str to source
        Independent random sources: `trainss.BuffetingForce` (through the
        ``"forces"`` inputs), `trainss.TrackIrregularity` (through
        ``"track"``; needs a train on wheelsets) or any `RandomSource`. A
        mapping names them; otherwise each is named by its ``name``
        (``"buffeting"``, ``"track"``).
    speeds : array_like, optional
        Train speeds U, m/s (> 0; default ``params.U``).
    f_hz : array_like, optional
        One increasing frequency grid for every speed, Hz (> 0, at least 5
        points; default the modal grid of each speed).
    grid_density : float
        Multiplies the density of every part of the modal grid (0.01 to 100).
    keep_psd : bool, optional
        Keep the PSDs (default: when they hold at most 2e7 values).
    without : iterable of str
        Term groups switched off (`trainss.model`).
    wz_method : {"classic", "spectral"}
        Sperling's Wz by the per-line method or the spectral form
        (`trainss.sperling_wz`).
    wz_resolution_hz : float, optional
        Line spacing of the classic Wz (default
        `trainss.SPERLING_RESOLUTION_HZ`, 0.2 Hz).
    en12299 : bool
        Compute EN 12299's a_YP95 (and N_MV's lateral part) from the spectra
        (`trainss.en12299_lateral_comfort_from_psd`; the costliest index: its
        window covariances sample the weighted spectrum up to where all but
        1e-9 of its variance lies, some 80 Hz under the track).

    Returns
    -------
    RideResponse

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, TrackIrregularity, preset, ride_response
    >>> train = preset("hs-bogie", n_cars=3)
    >>> r = ride_response(train, [BuffetingForce(), TrackIrregularity("german-low")])
    >>> np.round(r.statistics("track").a_wd_rms_mps2[0], 3)      # W_d RMS, m/s^2: front, centre, rear per car
    array([[0.124, 0.065, 0.146],
           [0.133, 0.07 , 0.149],
           [0.135, 0.07 , 0.153]])
    >>> np.round(r.combined.a_wd_rms_mps2[0], 3)                  # with the buffeting field
    array([[0.256, 0.117, 0.345],
           [0.3  , 0.12 , 0.364],
           [0.317, 0.111, 0.36 ]])
    >>> total = sum(r.statistics(s).a_wd_rms_mps2 ** 2 for s in r.sources)   # sources add in variance
    >>> bool(np.allclose(total, r.combined.a_wd_rms_mps2 ** 2, rtol=1e-12))
    True
    """
    check_params(params)
    named = _named_sources(sources)
    speeds = force_speeds("speeds", [params.U] if speeds is None else speeds)
    density = real_scalar("grid_density", grid_density, low=GRID_DENSITY_RANGE[0], high=GRID_DENSITY_RANGE[1])
    if keep_psd is not None and not isinstance(keep_psd, (bool, np.bool_)):
        raise InputTypeError(f"keep_psd = {keep_psd!r:.60} is not True, False or None")
    if not isinstance(en12299, (bool, np.bool_)):
        raise InputTypeError(f"en12299 = {en12299!r:.60} is not True or False")
    resolution = wz_resolution(wz_method, wz_resolution_hz)
    wz = {"method": wz_method} if wz_method == "spectral" else {"method": wz_method, "resolution_hz": resolution}
    given = None if f_hz is None else increasing_grid("f_hz", f_hz, low=0.0, low_open=True, unit="Hz", min_size=5)
    # every source against the train at the slowest and fastest speed, before any work
    for U in (speeds.min(), speeds.max()):
        p = params.replace(U=float(U))
        for name, source in named:
            lo, hi = source.band_hz(p)
            if not 0 < lo < hi < math.inf:
                raise InputError(f"source {name!r} gives the band {lo!r}-{hi!r} Hz at U = {U:g} m/s; a band needs "
                                 "0 < low < high < inf")
    groups = list(dict.fromkeys(source.input_group for _, source in named))
    widths = [len(input_names(params, [group])) for group in groups]      # refuses a group the train lacks
    edges = np.cumsum([0] + widths)
    group_columns = {group: slice(int(a), int(b)) for group, a, b in zip(groups, edges[:-1], edges[1:])}
    layout = coordinate_layout(params)
    n, n_pos = params.n_cars, len(FLOOR_POINTS)
    n_states = 2 * layout.ndof
    require_memory(f"the ride response of a {n}-car train ({n_states} states)", dense_state_bytes(n_states))
    model = speed_model(params, without=without)
    model.state_matrix(float(speeds.max()))        # refuses a speed at which A(U) leaves double range
    rows = _output_rows(params, layout)

    n_src = len(named)
    shape = (speeds.size, n)
    keys = ("y", "alpha", "roll", "stroke", "accel", "a_wd", "wz", "a_yp95")
    sizes = {"y": shape, "alpha": shape, "roll": shape, "stroke": shape + (2,),
             "accel": shape + (n_pos,), "a_wd": shape + (n_pos,), "wz": shape + (n_pos,),
             "a_yp95": shape + (n_pos,)}
    tables = [{k: np.full(sizes[k], np.nan) for k in keys} for _ in range(n_src + 1)]   # the sum last
    band = np.full((speeds.size, 2), np.nan)
    points = np.zeros(speeds.size, dtype=int)
    change = np.full(speeds.size, np.nan)
    abscissa = np.full(speeds.size, np.nan)
    stable = np.zeros(speeds.size, dtype=bool)
    kept: list = [None] * speeds.size
    warnings: list[str] = [text for text in (speed_warning(U) for U in speeds) if text]
    clearance = tunnel_clearance(params)
    half = params.per_car("car_length") / 2

    def at_speed(U: float) -> dict:
        """Everything of one speed (no shared state: the speeds run on `thread_map`'s threads)."""
        p = params.replace(U=float(U))
        sys = plant(model, RIDE_OUTPUTS, U=float(U), inputs=groups)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
        eigenvalues, vectors = eigensystem(A, vectors=True)
        out: dict[str, Any] = {"abscissa": float(eigenvalues.real.max()), "stable": bool(all_decaying(eigenvalues))}
        if not out["stable"]:
            return out
        bands = [source.band_hz(p) for _, source in named]
        lo, hi = min(b[0] for b in bands), max(b[1] for b in bands)
        if given is None:
            spacings = [functools.partial(source.grid_spacing, p) for _, source in named
                        if hasattr(source, "grid_spacing")]
            nodes = [source.frequency_points(p) for _, source in named if hasattr(source, "frequency_points")]
            f = modal_grid((lo, hi), eigenvalues, spacings, nodes, density)
        else:
            f = given
        drives = []
        for name, source in named:
            factor = source.input_factor(p, f) if hasattr(source, "input_factor") \
                else spectral_factor(source.input_csd(p, f))
            columns = group_columns[source.input_group]
            expected = columns.stop - columns.start
            if factor.ndim != 3 or factor.shape[:2] != (f.size, expected):
                raise InputError(f"source {name!r} gives an input factor of shape {factor.shape}; the "
                                 f"{source.input_group!r} inputs need (n_f, {expected}, rank) at {f.size} frequencies")
            drives.append((columns, factor))
        psds = output_psds(A, B, C, D, 2 * np.pi * f, eigenvalues, vectors, drives)
        psds = np.concatenate([psds, psds.sum(axis=0, keepdims=True)])     # the sum last
        knots = np.concatenate([np.zeros(0)] + [source.frequency_points(p) for _, source in named
                                                if hasattr(source, "frequency_points")])
        stats = _stats_at_speed(f, psds, rows, wz, bool(en12299), knots)
        out.update(f=f, stats=stats, change=_grid_change(f, psds, rows, stats, knots),
                   kept=None if keep_psd is False
                   else (f, [(psd[rows["y"]], psd[rows["stroke"]], psd[rows["floor"]]) for psd in psds]))
        return out

    # the speeds on a few threads (one BLAS thread each); a train of LARGE_DENSE_STATES states or more
    # runs them in turn, its eigen-solves with BLAS's threads (and one speed's memory at a time)
    threads = 1 if n_states >= LARGE_DENSE_STATES else None
    for i, (U, at) in enumerate(zip(speeds, thread_map(at_speed, speeds, threads))):
        abscissa[i], stable[i] = at["abscissa"], at["stable"]
        if not stable[i]:
            warnings.append(f"U = {U:g} m/s: the train is unstable (largest real part {abscissa[i]:.3g} 1/s); "
                            "no stationary response, RMS values are NaN")
            continue
        f, stats = at["f"], at["stats"]
        band[i] = f[0], f[-1]
        points[i] = f.size
        for s, table in enumerate(tables):
            for k in keys:
                if stats[k] is not None:
                    table[k][i] = stats[k][s]
        change[i] = at["change"]
        kept[i] = at["kept"]
        total = tables[-1]
        for j in range(n):
            # sigma(y + zeta alpha) <= sigma(y) + |zeta| sigma(alpha): a bound on either end's displacement
            end = 3 * float(total["y"][i, j] + half[j] * total["alpha"][i, j])
            outside = validity_warning(end, clearance, 3 * float(total["alpha"][i, j]),
                                       f"3 sigma of car {j + 1}'s end displacement",
                                       yaw_what=f"3 sigma of car {j + 1}'s yaw")
            if outside:
                warnings.append(f"U = {U:g} m/s: {outside}")
    psd_f, kept_psd = _padded_psds(kept, keep_psd, n, n_pos, n_src + 1)
    rolls = layout.phi is not None
    statistics = [RideStatistics(y_rms_m=t["y"], alpha_rms_rad=t["alpha"], roll_rms_rad=t["roll"] if rolls else None,
                                 stroke_rms_m=t["stroke"], accel_rms_mps2=t["accel"],
                                 a_wd_rms_mps2=t["a_wd"], wz=t["wz"], a_yp95_mps2=t["a_yp95"] if en12299 else None,
                                 **kept_psd[s])
                  for s, t in enumerate(tables)]
    names = tuple(name for name, _ in named)
    return RideResponse(
        speeds_mps=speeds, sources=names,
        source_labels=tuple(str(getattr(source, "label", name)) for name, source in named),
        positions=FLOOR_POINTS, position_zeta_m=np.array([layout.front_zeta, np.zeros(n), layout.rear_zeta]),
        combined=statistics[-1], by_source=types.MappingProxyType(dict(zip(names, statistics[:-1]))),
        band_hz=band, grid="modal" if given is None else "given", grid_points=points, grid_change=change,
        spectral_abscissa=abscissa, stable=stable, clearance_m=float(clearance), wz_method=wz_method,
        wz_resolution_hz=resolution, warnings=tuple(warnings),
        psd_f_hz=psd_f)


def _padded_psds(kept: list, keep_psd: bool | None, n: int, n_pos: int, n_sets: int) -> tuple:
    """The kept PSDs as NaN-padded arrays over speeds: (f, one dict of psd_y, psd_stroke, psd_accel per set).

    ``kept`` holds per speed None (unstable) or (f, [(y, stroke, floor) per set]); without
    ``keep_psd`` (None: when they hold at most `BUFFETING_PSD_VALUES` values) every PSD is None.
    """
    n_f = max((k[0].size for k in kept if k is not None), default=0)
    if keep_psd is None:
        keep_psd = len(kept) * n * (n_pos + 3) * n_f * n_sets <= BUFFETING_PSD_VALUES
    if not keep_psd:
        return None, [dict(psd_y=None, psd_stroke=None, psd_accel=None) for _ in range(n_sets)]
    psd_f = np.full((len(kept), n_f), np.nan)
    out = [dict(psd_y=np.full((len(kept), n, n_f), np.nan), psd_stroke=np.full((len(kept), n, 2, n_f), np.nan),
                psd_accel=np.full((len(kept), n, n_pos, n_f), np.nan)) for _ in range(n_sets)]
    for i, item in enumerate(kept):
        if item is None:
            continue
        f, per_set = item
        psd_f[i, :f.size] = f
        for arrays, (y, stroke, accel) in zip(out, per_set):
            arrays["psd_y"][i, :, :f.size] = y
            arrays["psd_stroke"][i, :, :, :f.size] = stroke
            arrays["psd_accel"][i, :, :, :f.size] = accel
    return psd_f, out


def _output_rows(params: TrainParameters, layout) -> dict:
    """Index arrays (per car, per stem) into the outputs of `RIDE_OUTPUTS`, found by signal name."""
    at = {name: i for i, name in enumerate(output_names(params, RIDE_OUTPUTS))}
    cars = range(1, params.n_cars + 1)

    def rows(*stems: str) -> np.ndarray:
        return np.array([[at[f"{stem}[{j}]"] for stem in stems] for j in cars])

    return {"y": rows("y")[:, 0], "alpha": rows("alpha")[:, 0],
            "roll": rows("phi")[:, 0] if layout.phi is not None else None,
            "stroke": rows("ds_front", "ds_rear"),
            "floor": rows(*(f"a_{point}" for point in FLOOR_POINTS))}


@one_blas_thread
def system_psds(sys: control.StateSpace, params: TrainParameters, sources: Any, *,
                grid_density: float = 1.0) -> tuple[np.ndarray, np.ndarray, dict]:
    """Output PSDs of any stable system under the ride sources.

    By `ride_response`'s machinery.

    The system (a closed loop, say) must have every input of each source's
    group (`trainss.statespace.input_names`), side by side in their order;
    its other inputs are not driven. The grid is `ride_response`'s modal grid
    for the system's own eigenvalues, the factors the sources' own, and the
    response the same modal sum.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time, asymptotically stable system.
    params : TrainParameters
        The train at the speed of the response (the sources' spectra).
    sources : source, sequence of sources or mapping of str to source
        As `ride_response`.
    grid_density : float
        Multiplies the density of the modal grid (0.01 to 100).

    Returns
    -------
    f_hz : ndarray
        The frequency grid, Hz.
    knots_hz : ndarray
        The sources' frequency points (breaks of `trainss.comfort`'s integrals).
    psds : dict
        One-sided PSD (n_out, n_f) of every output, per source name.

    Examples
    --------
    >>> from trainss import TrackIrregularity, plant, preset
    >>> from trainss.ride import system_psds
    >>> train = preset("hs-bogie", n_cars=1)
    >>> f, knots, psds = system_psds(plant(train, "floor", inputs="track"), train, TrackIrregularity("german-low"))
    >>> psds["track"].shape == (3, f.size)
    True
    """
    check_params(params)
    named = _named_sources(sources)
    density = real_scalar("grid_density", grid_density, low=GRID_DENSITY_RANGE[0], high=GRID_DENSITY_RANGE[1])
    if not isinstance(sys, control.StateSpace) or not sys.isctime():
        raise InputTypeError(f"sys = {sys!r:.60} is not a continuous-time control.StateSpace")
    labels = list(sys.input_labels)
    drives_at = []
    for name, source in named:
        wanted = input_names(params, [source.input_group])
        if wanted[0] not in labels or labels[labels.index(wanted[0]):labels.index(wanted[0]) + len(wanted)] != wanted:
            raise InputError(f"sys lacks the inputs {wanted[0]}..{wanted[-1]} of source {name!r} side by side")
        start = labels.index(wanted[0])
        drives_at.append(slice(start, start + len(wanted)))
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    eigenvalues, vectors = eigensystem(A, vectors=True)
    if not all_decaying(eigenvalues):
        raise InputError(f"sys is not asymptotically stable (largest real part {eigenvalues.real.max():.3g} 1/s): "
                         "no stationary response")
    bands = [source.band_hz(params) for _, source in named]
    spacings = [functools.partial(source.grid_spacing, params) for _, source in named
                if hasattr(source, "grid_spacing")]
    nodes = [source.frequency_points(params) for _, source in named if hasattr(source, "frequency_points")]
    f = modal_grid((min(b[0] for b in bands), max(b[1] for b in bands)), eigenvalues, spacings, nodes, density)
    drives = []
    for (_, source), columns in zip(named, drives_at):
        factor = source.input_factor(params, f) if hasattr(source, "input_factor") \
            else spectral_factor(source.input_csd(params, f))
        drives.append((columns, factor))
    psds = output_psds(A, B, C, D, 2 * np.pi * f, eigenvalues, vectors, drives)
    knots = np.concatenate([np.zeros(0)] + [np.asarray(p, dtype=float) for p in nodes])
    return f, knots, {name: psd for (name, _), psd in zip(named, psds)}
