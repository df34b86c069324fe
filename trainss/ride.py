"""Random ride response: every car's motion and comfort under independent random sources.

`ride_response` takes a train (the paper's car or a bogie train) and any set of
independent random sources, each driving one input group of `trainss.plant`
with a known cross-spectral matrix (`RandomSource`): the buffeting field
(`trainss.BuffetingForce`, through the ``"forces"`` inputs by
`trainss.force_csd`; `BuffetingSource`) and the track's alignment
(`trainss.TrackIrregularity`, through the ``"track"`` inputs). At each train
speed the plant's state matrix is diagonalised once, the frequency response
of the outputs to each source's spectral factor L (S = L L^H; rank one for a
frozen field) is summed over the modes at every frequency of a grid that
resolves every lightly damped mode, and the PSDs H L L^H H^H of independent
sources add. The result (`RideResponse`) gives, per source and combined, the
PSDs and RMS values of every car's lateral displacement, yaw and roll, its
secondary suspension strokes, and at the floor points the acceleration a
body-fixed accelerometer reads, its W_d-weighted RMS and Sperling's Wz
(`trainss.comfort`). docs/ride.md gives the formulas and the checks.
"""

from __future__ import annotations

import abc
import functools
import math
import types
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import control
import numpy as np
import scipy.linalg

from ._arguments import check_params
from ._checks import force_speeds, increasing_grid, one_of, real_scalar
from ._critical import all_decaying, eigensystem
from ._integrals import half_grid, integrate
from ._limits import BUFFETING_GRID_POINTS, BUFFETING_PSD_VALUES, dense_state_bytes, require_count, require_memory
from ._threads import one_blas_thread
from ._validity import speed_warning, tunnel_clearance, validity_warning
from .buffeting import BuffetingForce, force_csd
from .comfort import (
    SPERLING_METHODS,
    SPERLING_RESOLUTION_HZ,
    en12299_comfort_class,
    en12299_lateral_comfort_from_psd,
    sperling_comfort_class,
    sperling_wz,
    wd_weighting,
    weighted_rms_from_psd,
)
from .errors import InputError, InputTypeError
from .model import coordinate_layout, speed_model
from .parameters import TrainParameters
from .plots import plot_ride_response
from .statespace import FLOOR_POINTS, input_names, output_names, plant

__all__ = ["RandomSource", "BuffetingSource", "RideStatistics", "RideResponse", "ride_response", "system_psds",
           "COMBINED", "RIDE_OUTPUTS"]

COMBINED = "combined"
"""The name of the sum of every source's PSD in a `RideResponse` (no source may take it)."""

RIDE_OUTPUTS = ("centre", "secondary", "floor")
"""The plant's output groups a ride response is computed for (`trainss.plant`)."""

GRID_DENSITY_RANGE = (1e-2, 1e2)
"""Allowed grid_density: a factor 100 coarser misses the modes, 100 finer changes no digit."""

_LOG_STEP = 0.02        # largest step in ln f of the base grid
_SINH_STEP = 0.2        # step in u of the points f_d + sigma sinh(u) around a mode
_RANK_RTOL = 1e-10      # a CSD is rank one when its largest column reproduces it on a probe vector to this
_EIGEN_RTOL = 1e-12     # eigenvalues of a CSD below this fraction of its largest are dropped from its factor
_MODAL_CONDITION = 1e8  # above this condition number of the eigenvectors, solve per frequency instead
_BLOCK_VALUES = 2**22   # complex values of one block of modal responses (64 MB)


class RandomSource(abc.ABC):
    """A stationary random source driving one input group.

    The interface `ride_response` takes: any object with an ``input_group``
    and the methods ``band_hz`` and ``input_csd`` is a source (a class that
    has them counts as a subclass; no need to inherit), and independent
    sources add in PSD. `trainss.TrackIrregularity` is one;
    `BuffetingSource` makes `trainss.BuffetingForce` one.

    Attributes
    ----------
    input_group : str
        The `trainss.plant` input group it drives (``"forces"``,
        ``"track"``, ...).

    Notes
    -----
    Optional members, with ``params`` the train at its speed U:

    - ``input_factor(params, f_hz) -> ndarray (n_f, n_in, rank)``: L with
      L L^H = ``input_csd`` (cheaper; without it the CSD is factored);
    - ``grid_spacing(params, f_hz) -> ndarray``: the largest grid step (Hz)
      its spectrum allows at each frequency (inf: no limit);
    - ``frequency_points(params) -> ndarray``: frequencies (Hz) the grid
      must hold (a table's points);
    - ``name`` and ``label`` (str): its key in the result and its legend.

    Examples
    --------
    >>> from trainss import BuffetingForce, TrackIrregularity
    >>> from trainss.ride import BuffetingSource, RandomSource
    >>> isinstance(TrackIrregularity(), RandomSource), isinstance(BuffetingSource(BuffetingForce()), RandomSource)
    (True, True)
    """

    input_group: ClassVar[str]

    @classmethod
    def __subclasshook__(cls, other: type) -> bool:
        if cls is RandomSource:
            members = ("input_group", "band_hz", "input_csd")
            if all(any(name in vars(base) for base in other.__mro__) for name in members):
                return True
        return NotImplemented

    @abc.abstractmethod
    def band_hz(self, params: TrainParameters) -> tuple[float, float]:
        """The frequencies (Hz) the source occupies at the train's speed.

        The response's grid covers them. The method checks the source
        against the train first (a `trainss.InputError` when it cannot act
        on it).

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U.

        Returns
        -------
        tuple of float
            (f_low, f_high), 0 < f_low < f_high < inf.

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> [round(f, 2) for f in TrackIrregularity(wavelengths_m=(1.0, 100.0)).band_hz(preset("hs-bogie"))]
        [0.83, 83.33]
        """

    @abc.abstractmethod
    def input_csd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """One-sided cross-spectral matrix of the inputs it drives.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U.
        f_hz : array_like
            Frequencies, Hz.

        Returns
        -------
        ndarray, shape (n_f, n_in, n_in)
            Hermitian positive semidefinite in its last two axes; in the
            plant's input order and SI units.

        Examples
        --------
        >>> from trainss import TrackIrregularity, preset
        >>> TrackIrregularity().input_csd(preset("hs-bogie", n_cars=1), [1.0]).shape
        (1, 8, 8)
        """


@dataclass(frozen=True)
class BuffetingSource(RandomSource):
    """The buffeting field as a source of the ``"forces"`` inputs.

    The generalized forces ``Fy[j]``, ``Mz[j]`` of every car have the
    cross-spectral matrix `trainss.force_csd`; `ride_response` wraps a
    `trainss.BuffetingForce` in this by itself.

    Parameters
    ----------
    force : BuffetingForce
        The field.

    Examples
    --------
    >>> from trainss import BuffetingForce, preset
    >>> from trainss.ride import BuffetingSource
    >>> source = BuffetingSource(BuffetingForce())
    >>> source.input_factor(preset("sakuma2008-table2"), [2.0, 3.0]).shape   # rank one: a frozen field
    (2, 10, 1)
    """

    force: BuffetingForce = field(default_factory=BuffetingForce)

    input_group: ClassVar[str] = "forces"
    name: ClassVar[str] = "buffeting"

    def __post_init__(self) -> None:
        if not isinstance(self.force, BuffetingForce):
            raise InputTypeError(f"force = {self.force!r} is not a trainss.BuffetingForce")

    @property
    def label(self) -> str:
        """Legend text: the field's coherence and force coefficient.

        Examples
        --------
        >>> from trainss import BuffetingForce
        >>> from trainss.ride import BuffetingSource
        >>> BuffetingSource(BuffetingForce()).label
        'buffeting (frozen, C_E = 0.06)'
        """
        return f"buffeting ({self.force.coherence}, C_E = {self.force.C_E:g})"

    def band_hz(self, params: TrainParameters) -> tuple[float, float]:
        """The field's band at the train's speed, Hz.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.

        Returns
        -------
        tuple of float

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> [round(f, 3) for f in BuffetingSource(BuffetingForce()).band_hz(preset("sakuma2008-table2"))]
        [0.391, 21.353]
        """
        check_params(params)
        return self.force.band_hz(params)

    def grid_spacing(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """The largest grid step (Hz) the field allows at each f.

        Within its band, a step in ln f of at most 0.02 and an eighth of the
        log-normal band's width s (0.02 for a table); unlimited outside.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (>= 0).

        Returns
        -------
        ndarray
            Same shape as ``f_hz``; inf outside the band.

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> narrow = BuffetingSource(BuffetingForce(log_width=0.08))
        >>> narrow.grid_spacing(preset("sakuma2008-table2"), [2.89, 100.0]).round(4).tolist()
        [0.0289, inf]
        """
        lo, hi = self.band_hz(params)
        f = np.asarray(f_hz, dtype=float)
        step = _LOG_STEP if self.force.is_tabulated else min(_LOG_STEP, self.force.log_width / 8)
        return np.where((f >= lo) & (f <= hi), step * f, np.inf)

    def frequency_points(self, params: TrainParameters) -> np.ndarray:
        """A table's frequencies at the train's speed, Hz.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> table = BuffetingSource(BuffetingForce(table_f_hz=[1.0, 3.0], table_psd=[2.0, 2.0]))
        >>> table.frequency_points(preset("sakuma2008-table2")).tolist()
        [1.0, 3.0]
        """
        self.band_hz(params)
        if not self.force.is_tabulated:
            return np.zeros(0)
        return np.asarray(self.force.table_f_hz) * self.force.similarity_scale(params)

    def input_csd(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """`trainss.force_csd`: the generalized forces' CSD.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (> 0).

        Returns
        -------
        ndarray, complex

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> BuffetingSource(BuffetingForce()).input_csd(preset("sakuma2008-table2", n_cars=2), [2.0]).shape
        (1, 4, 4)
        """
        return force_csd(params, self.force, f_hz)

    def input_factor(self, params: TrainParameters, f_hz: Any) -> np.ndarray:
        """L with L L^H = `input_csd`, (n_f, 2N, rank).

        Rank one for the frozen field (its CSD's largest column, scaled);
        otherwise the CSD's eigenvectors, scaled.

        Parameters
        ----------
        params : TrainParameters
            The train, at its speed U > 0.
        f_hz : array_like
            Frequencies, Hz (> 0).

        Returns
        -------
        ndarray, complex

        Examples
        --------
        >>> from trainss import BuffetingForce, preset
        >>> from trainss.ride import BuffetingSource
        >>> corcos = BuffetingSource(BuffetingForce(coherence="corcos", kappa=1.0))
        >>> corcos.input_factor(preset("sakuma2008-table2", n_cars=2), [2.0, 3.0]).shape[2] > 1
        True
        """
        return _spectral_factor(self.input_csd(params, f_hz))


def _spectral_factor(csd: np.ndarray) -> np.ndarray:
    """L with L L^H = csd for stacked Hermitian positive semidefinite matrices, (n_f, n, rank).

    Rank one where the largest column l (scaled by the root of its diagonal entry) reproduces
    the matrix on a fixed random probe vector v, |S v - l (l^H v)| <= `_RANK_RTOL` |S| |v| (a
    frozen field); else the eigenvectors of the eigenvalues above `_EIGEN_RTOL` of the largest,
    scaled by their square roots (`BuffetingSource`, and the sources without a factor of their own).
    """
    csd = np.asarray(csd, dtype=complex)
    n_f, n, _ = csd.shape
    diagonal = np.real(np.diagonal(csd, axis1=1, axis2=2))
    pivot = np.argmax(diagonal, axis=1)
    peak = diagonal[np.arange(n_f), pivot]
    column = csd[np.arange(n_f), :, pivot]
    one = np.where(peak[:, None] > 0, column / np.sqrt(np.where(peak > 0, peak, 1.0))[:, None], 0.0)
    probe = np.random.default_rng(0).standard_normal(n) + 1j * np.random.default_rng(1).standard_normal(n)
    residual = np.abs(csd @ probe - one * (np.conj(one) @ probe)[:, None]).max(axis=1)
    if np.all(residual <= _RANK_RTOL * np.abs(csd).max(axis=(1, 2)) * np.abs(probe).sum()):
        return one[:, :, None]
    values, vectors = np.linalg.eigh(csd)
    kept = values > _EIGEN_RTOL * np.maximum(values[:, -1:], np.finfo(float).tiny)
    rank = max(1, int(kept.sum(axis=1).max()))
    values, vectors, kept = values[:, -rank:], vectors[:, :, -rank:], kept[:, -rank:]
    return vectors * np.sqrt(np.where(kept, values, 0.0))[:, None, :]


# ---- the frequency grid --------------------------------------------------------------------------
def _log_grid(lo: float, hi: float, step: float) -> np.ndarray:
    steps = math.log(hi / lo) / step
    require_count(f"the log grid over {lo:.4g}-{hi:.4g} Hz", steps, BUFFETING_GRID_POINTS, "points",
                  "lower grid_density")
    return lo * np.exp(np.linspace(0.0, math.log(hi / lo), max(2, int(math.ceil(steps)) + 1)))


def _modal_grid(band: tuple[float, float], eigenvalues: np.ndarray, spacings: list, points: list[np.ndarray],
                density: float) -> np.ndarray:
    """Frequencies over the band, spaced by the finest of every requirement at each frequency.

    The spacing h(f) is the least of: the base log step 0.02 f; sinh_step sqrt(sigma^2 +
    (f - f_d)^2) for every decaying mode (f_d its damped frequency, sigma its decay rate, Hz:
    the spacing of the points f_d + sigma sinh(u), u in steps of 0.2, as dense as a lightly
    damped mode's half-power band near f_d and geometric away from it); and each source's own
    (``spacings``: callables of f). All divided by ``density``. The grid equidistributes
    int df / h over the band (one step of h at a time) and holds ``points`` exactly (docs/ride.md).
    """
    lo, hi = band
    log_step = _LOG_STEP / density
    sinh_step = _SINH_STEP / density
    upper = eigenvalues[(eigenvalues.imag > 0) & (eigenvalues.real < 0)]
    centres, widths = upper.imag / (2 * np.pi), -upper.real / (2 * np.pi)
    inside = (centres >= lo) & (centres <= hi)
    centres, widths = centres[inside], widths[inside]
    # abscissae fine enough to sample h: a log grid at half the base step, and each mode's points
    candidates = [_log_grid(lo, hi, log_step / 2)]
    for centre, width in zip(centres, widths):
        count = int(math.asinh(log_step * centre / sinh_step / width) / sinh_step)
        candidates.append(centre + width * np.sinh(sinh_step * np.arange(-count, count + 1)))
    x = np.unique(np.concatenate(candidates))
    x = x[(x >= lo) & (x <= hi)]
    h = log_step * x
    for start in range(0, centres.size, 64):
        near = sinh_step * np.hypot(widths[start:start + 64, None], x[None, :] - centres[start:start + 64, None])
        h = np.minimum(h, near.min(axis=0))
    for spacing in spacings:
        h = np.minimum(h, np.asarray(spacing(x), dtype=float) / density)
    # u(f) = int df / h counts the steps: the grid is u^-1 at equal steps of at most one
    u = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(x) * (1 / h[1:] + 1 / h[:-1]))])
    require_count("the ride response's frequency grid", u[-1], BUFFETING_GRID_POINTS, "points",
                  "lower grid_density")
    grid = np.interp(np.linspace(0.0, u[-1], max(5, int(math.ceil(u[-1])) + 1)), u, x)
    grid = np.unique(np.concatenate([grid] + [np.asarray(p, dtype=float) for p in points]))
    return grid[(grid >= lo) & (grid <= hi)]


# ---- the response of the plant to the sources ------------------------------------------------------
def _reciprocal_condition(lu: tuple) -> float:
    """1 / cond_1 of an LU-factored matrix (LAPACK's estimate)."""
    factor, _ = lu
    gecon, = scipy.linalg.get_lapack_funcs(("gecon",), (factor,))
    norm = float(np.abs(factor).sum(axis=0).max()) if factor.size else 1.0
    rcond, _ = gecon(factor, norm, norm="1")
    return float(rcond)


def _real_modal_form(eigenvalues: np.ndarray, vectors: np.ndarray):
    """T with A T = T Lambda, Lambda block-diagonal and real, or None when the pairs are not LAPACK's.

    A real eigenvalue keeps its (real) vector; a pair s, conj(s) = sigma +- i omega with vectors
    v, conj(v) gives the columns Re v, Im v and the block [[sigma, omega], [-omega, sigma]]. The
    columns are ordered: every real vector, then every Re v, then every Im v (so that each kind is
    a slice). Returns (T, the real eigenvalues, the pairs' first eigenvalues s).
    """
    n = eigenvalues.size
    real = np.flatnonzero(eigenvalues.imag == 0)
    first = np.flatnonzero(eigenvalues.imag > 0)
    second = first + 1
    if (real.size + 2 * first.size != n or np.any(second >= n)
            or not np.array_equal(eigenvalues[second[second < n]], np.conj(eigenvalues[first]))
            or not np.array_equal(vectors[:, second], np.conj(vectors[:, first]))):
        return None
    T = np.hstack([vectors[:, real].real, vectors[:, first].real, vectors[:, first].imag])
    return T, eigenvalues[real].real, eigenvalues[first]


def _output_psds(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, omega: np.ndarray,
                 eigenvalues: np.ndarray, vectors: np.ndarray, drives: list[tuple[slice, np.ndarray]]
                 ) -> np.ndarray:
    """PSD (n_sources, n_out, n_f) of every output under each source: diag(H L L^H H^H).

    H = C (i w - A)^-1 B + D; ``drives`` holds, per source, its input columns and its factor L
    (n_f, n_in, rank). In the real modal form x = T z (`_real_modal_form`),
    H L = C T (i w - Lambda)^-1 T^-1 B L + D L, with 1 x 1 and 2 x 2 blocks solved in closed form
    and the products by the real C T and T^-1 B done on the real and imaginary parts of L (half
    the work of complex ones): per block of frequencies one product per source and one for all of
    them. With eigenvectors worse conditioned than `_MODAL_CONDITION`, a dense solve per
    frequency instead.
    """
    n, n_out, n_f = A.shape[0], C.shape[0], omega.size
    form = _real_modal_form(eigenvalues, vectors) if n else None
    if form is not None:
        T, real_poles, pairs = form
        lu = scipy.linalg.lu_factor(T)
        if _reciprocal_condition(lu) > 1 / _MODAL_CONDITION:
            left, right = C @ T, scipy.linalg.lu_solve(lu, B)
            sigma, frequency = pairs.real[:, None], pairs.imag[:, None]
            # the slices of the real modes, of the pairs' Re v and of their Im v
            real = slice(0, real_poles.size)
            first = slice(real.stop, real.stop + pairs.size)
            second = slice(first.stop, first.stop + pairs.size)
        else:
            form = None
    ranks = [factor.shape[2] for _, factor in drives]
    # each source's columns of D (None where they vanish, as the track's do) and of T^-1 B
    direct = [D[:, columns] if np.any(D[:, columns]) else None for columns, _ in drives]
    driven = [np.ascontiguousarray(right[:, columns]) for columns, _ in drives] if form is not None else None
    out = np.empty((len(drives), n_out, n_f))
    block = max(1, _BLOCK_VALUES // max(1, sum(ranks) * max(n, n_out)))

    def product(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
        # a real matrix times complex values: one real product on their interleaved real and imaginary parts
        return (matrix @ np.ascontiguousarray(values).view(np.float64)).view(np.complex128)

    for start in range(0, n_f, block):
        cut = slice(start, min(n_f, start + block))
        size = cut.stop - cut.start
        # each source's inputs as (n_in, frequencies x rank), side by side
        inputs = [factor[cut].transpose(1, 0, 2).reshape(factor.shape[1], -1) for _, factor in drives]
        edges = np.cumsum([0] + [size * rank for rank in ranks])
        w = np.concatenate([np.repeat(omega[cut], rank) for rank in ranks])
        response = np.zeros((n_out, edges[-1]), dtype=complex)
        for k, (u, feed) in enumerate(zip(inputs, direct)):
            if feed is not None:
                response[:, edges[k]:edges[k + 1]] = product(feed, u)
        if form is not None:
            forced = np.empty((n, edges[-1]), dtype=complex)
            for k, u in enumerate(inputs):
                forced[:, edges[k]:edges[k + 1]] = product(driven[k], u)
            modes = np.empty_like(forced)
            modes[real] = forced[real] / (1j * w[None, :] - real_poles[:, None])
            s = 1j * w[None, :] - sigma
            inverse = 1 / (s * s + frequency * frequency)
            a, b = forced[first], forced[second]
            s *= inverse
            inverse *= frequency
            np.multiply(s, a, out=modes[first])
            modes[first] += inverse * b
            np.multiply(s, b, out=modes[second])
            modes[second] -= inverse * a
            response += product(left, modes)
        elif n:
            eye = np.eye(n)
            forced = np.hstack([B[:, columns] @ u for (columns, _), u in zip(drives, inputs)])
            response += np.stack([C @ np.linalg.solve(1j * wi * eye - A, forced[:, k]) for k, wi in enumerate(w)],
                                 axis=1)
        power = response.real ** 2 + response.imag ** 2
        for k, rank in enumerate(ranks):
            out[k, :, cut] = power[:, edges[k]:edges[k + 1]].reshape(n_out, size, rank).sum(axis=2)
    return out


# ---- results --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RideStatistics:
    """One source's (or the sum's) statistics versus speed.

    RMS values are the square roots of the one-sided PSDs' integrals over
    each speed's grid (Simpson's rule on near-even pairs of steps, with
    non-negative weights, as `trainss.buffeting_response`); NaN at a speed where the train has no stationary
    response. Floor quantities are at the result's ``positions`` (front
    pivot, centre, rear pivot at floor height).

    Attributes
    ----------
    y_rms_m : ndarray
        Lateral displacement of each car's centre of gravity, m,
        (n_speeds, N).
    alpha_rms_rad : ndarray
        Yaw of each car, rad, (n_speeds, N).
    roll_rms_rad : ndarray or None
        Roll of each car, rad, (n_speeds, N); None for a body that does not
        roll (the paper's car, ``roll=False``).
    stroke_rms_m : ndarray
        Secondary lateral stroke (body minus bogie frame at the air-spring
        height; the paper's car: the body at the supports), front and rear,
        m, (n_speeds, N, 2).
    accel_rms_mps2 : ndarray
        Floor acceleration a body-fixed accelerometer reads (with -g phi on a
        rolling body), m/s^2, (n_speeds, N, n_positions).
    a_wd_rms_mps2 : ndarray
        Its ISO 2631-1 / EN 12299 W_d-weighted RMS, m/s^2, (n_speeds, N,
        n_positions).
    wz : ndarray
        Sperling's lateral ride index Wz of it (`trainss.sperling_wz`, by the
        result's ``wz_method``), 1, (n_speeds, N, n_positions).
    a_yp95_mps2 : ndarray or None
        EN 12299's a_YP95 of it, the 95th percentile of the 5 s RMS values
        of the W_d-weighted acceleration, from its PSD
        (`trainss.en12299_lateral_comfort_from_psd`), m/s^2, (n_speeds, N,
        n_positions); None without ``en12299``.
    psd_y : ndarray or None
        PSD of y, m^2/Hz, (n_speeds, N, n_f), on the result's ``psd_f_hz``.
    psd_stroke : ndarray or None
        PSD of the secondary strokes, m^2/Hz, (n_speeds, N, 2, n_f).
    psd_accel : ndarray or None
        PSD of the floor accelerations, (m/s^2)^2/Hz, (n_speeds, N,
        n_positions, n_f).

    Examples
    --------
    >>> from trainss import BuffetingForce, preset, ride_response
    >>> stats = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).combined
    >>> stats.a_wd_rms_mps2.shape, stats.roll_rms_rad is None
    ((1, 2, 3), True)
    """

    y_rms_m: np.ndarray
    alpha_rms_rad: np.ndarray
    roll_rms_rad: np.ndarray | None
    stroke_rms_m: np.ndarray
    accel_rms_mps2: np.ndarray
    a_wd_rms_mps2: np.ndarray
    wz: np.ndarray
    a_yp95_mps2: np.ndarray | None = None
    psd_y: np.ndarray | None = field(default=None, repr=False)
    psd_stroke: np.ndarray | None = field(default=None, repr=False)
    psd_accel: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_mv_lateral(self) -> np.ndarray | None:
        """6 a_YP95: the lateral part of EN 12299's mean comfort index N_MV.

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> stats = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).combined
        >>> bool((stats.n_mv_lateral == 6 * stats.a_yp95_mps2).all())
        True
        """
        return None if self.a_yp95_mps2 is None else 6.0 * self.a_yp95_mps2

    def worst_position(self) -> np.ndarray:
        """Each car's floor point with the largest W_d RMS.

        Returns
        -------
        ndarray of int, shape (n_speeds, N)
            Indices into the floor points; -1 where the RMS is NaN (an
            unstable speed).

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> r = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce())
        >>> r.positions[r.combined.worst_position()[0, 0]]
        'rear'
        """
        values = self.a_wd_rms_mps2
        finite = np.all(np.isfinite(values), axis=-1)
        return np.where(finite, np.argmax(np.where(np.isfinite(values), values, -np.inf), axis=-1), -1)

    def _to_dict(self, j: int, positions: tuple[str, ...]) -> dict:
        """One car's statistics per speed, JSON-ready (the result's ``to_dict``)."""
        def points(values: np.ndarray) -> dict:
            return {name: values[:, j, p].tolist() for p, name in enumerate(positions)}

        worst = self.worst_position()[:, j]
        out = {"y_rms_m": self.y_rms_m[:, j].tolist(), "alpha_rms_rad": self.alpha_rms_rad[:, j].tolist(),
               "roll_rms_rad": None if self.roll_rms_rad is None else self.roll_rms_rad[:, j].tolist(),
               "secondary_stroke_rms_m": {"front": self.stroke_rms_m[:, j, 0].tolist(),
                                          "rear": self.stroke_rms_m[:, j, 1].tolist()},
               "accel_rms_mps2": points(self.accel_rms_mps2), "a_wd_rms_mps2": points(self.a_wd_rms_mps2),
               "wz": points(self.wz),
               "worst_position": [positions[p] if p >= 0 else None for p in worst],
               "a_wd_rms_worst_mps2": np.max(self.a_wd_rms_mps2[:, j], axis=1).tolist(),
               "wz_worst": np.max(self.wz[:, j], axis=1).tolist(),
               "wz_class": list(sperling_comfort_class(np.max(self.wz[:, j], axis=1)))}
        if self.a_yp95_mps2 is not None:
            out["a_yp95_mps2"] = points(self.a_yp95_mps2)
            out["n_mv_lateral"] = points(self.n_mv_lateral)
            out["n_mv_class"] = {name: list(en12299_comfort_class(self.n_mv_lateral[:, j, p]))
                                 for p, name in enumerate(positions)}
        return out


@dataclass(frozen=True)
class RideResponse:
    """A train's random response, per source and combined.

    ``combined`` holds the statistics of the sum of every source's PSD
    (independent sources add in PSD, so every mean square of it is the sum
    of the sources'; Wz, a power of a weighted mean square, is not);
    ``by_source`` each source's alone, by name (`sources`). Every source
    and the sum are on the same grid at each speed.

    Attributes
    ----------
    speeds_mps : ndarray
        Train speeds U, m/s.
    sources : tuple of str
        The sources' names, in the order given.
    source_labels : tuple of str
        Their legend texts.
    positions : tuple of str
        The floor points (`trainss.plant.FLOOR_POINTS`).
    position_zeta_m : ndarray
        Their zeta along each car from its centre, m, (n_positions, N).
    combined : RideStatistics
        The sum of the sources.
    by_source : mapping of str to RideStatistics
        Each source alone.
    band_hz : ndarray
        The band each speed's grid spans, Hz, (n_speeds, 2).
    grid : str
        ``"modal"`` (built around the modes at each speed) or ``"given"``.
    grid_points : ndarray
        Frequencies at each speed.
    grid_change : ndarray
        Largest relative change of any RMS (every source and the sum) when
        every other grid point is dropped, at each speed.
    spectral_abscissa : ndarray
        Largest real part of the plant's eigenvalues at each speed, 1/s.
    stable : ndarray
        True where every eigenvalue decays, so that a stationary response
        exists.
    clearance_m : float
        Tunnel clearance R* - a, m.
    wz_method : str
        How Wz was computed (`trainss.sperling_wz`: ``"classic"`` or
        ``"spectral"``).
    wz_resolution_hz : float or None
        The classic method's line spacing, Hz.
    warnings : tuple of str
        Where the linear model leaves its range, and unstable speeds.
    psd_f_hz : ndarray or None
        Frequencies of the kept PSDs, Hz, (n_speeds, n_f), NaN-padded.

    Examples
    --------
    >>> from trainss import BuffetingForce, TrackIrregularity, preset, ride_response
    >>> r = ride_response(preset("hs-bogie", n_cars=2), [BuffetingForce(), TrackIrregularity("german-low")])
    >>> r.sources, r.combined.a_wd_rms_mps2.shape
    (('buffeting', 'track'), (1, 2, 3))
    """

    speeds_mps: np.ndarray
    sources: tuple[str, ...]
    source_labels: tuple[str, ...]
    positions: tuple[str, ...]
    position_zeta_m: np.ndarray
    combined: RideStatistics
    by_source: Mapping[str, RideStatistics]
    band_hz: np.ndarray
    grid: str
    grid_points: np.ndarray
    grid_change: np.ndarray
    spectral_abscissa: np.ndarray
    stable: np.ndarray
    clearance_m: float
    wz_method: str = "classic"
    wz_resolution_hz: float | None = SPERLING_RESOLUTION_HZ
    warnings: tuple[str, ...] = ()
    psd_f_hz: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_cars(self) -> int:
        """Number of cars."""
        return self.combined.y_rms_m.shape[1]

    def statistics(self, source: str = COMBINED) -> RideStatistics:
        """One source's statistics, or the sum's (``"combined"``).

        Parameters
        ----------
        source : str
            A name of `sources`, or ``"combined"``.

        Returns
        -------
        RideStatistics

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> r = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce())
        >>> bool((r.statistics("buffeting").y_rms_m == r.combined.y_rms_m).all())
        True
        """
        one_of("source", source, (COMBINED,) + self.sources)
        return self.combined if source == COMBINED else self.by_source[source]

    def to_dict(self) -> dict:
        """JSON-ready dict: per car, source and speed (SI).

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> d = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).to_dict()
        >>> sorted(d["cars"][0]), sorted(d["cars"][0]["combined"]["a_wd_rms_mps2"])
        (['buffeting', 'car', 'combined'], ['centre', 'front', 'rear'])
        """
        cars = []
        for j in range(self.n_cars):
            entry = {"car": j + 1, COMBINED: self.combined._to_dict(j, self.positions)}
            for name in self.sources:
                entry[name] = self.by_source[name]._to_dict(j, self.positions)
            cars.append(entry)
        return {"speeds_mps": self.speeds_mps.tolist(), "sources": list(self.sources),
                "source_labels": list(self.source_labels), "positions": list(self.positions),
                "position_zeta_m": self.position_zeta_m.tolist(), "band_hz": self.band_hz.tolist(),
                "grid": self.grid, "grid_points": self.grid_points.tolist(),
                "grid_change": self.grid_change.tolist(), "stable": self.stable.tolist(),
                "clearance_m": self.clearance_m, "wz_method": self.wz_method,
                "wz_resolution_hz": self.wz_resolution_hz, "warnings": list(self.warnings), "cars": cars}

    def to_xarray(self):
        """`xarray.Dataset` over source, speed, car and position.

        The ``source`` coordinate is ``"combined"`` and then the sources.

        Examples
        --------
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> ds = ride_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).to_xarray()
        >>> ds["a_wd_rms"].dims, ds["a_wd_rms"].attrs["units"], ds["source"].values.tolist()
        (('source', 'speed', 'car', 'position'), 'm/s^2', ['combined', 'buffeting'])
        """
        import xarray as xr

        names = (COMBINED,) + self.sources
        stats = [self.statistics(name) for name in names]

        def stacked(attr: str) -> np.ndarray:
            return np.stack([getattr(s, attr) for s in stats])

        scs, scsp = ("source", "speed", "car"), ("source", "speed", "car", "position")
        data = {
            "y_rms": (scs, stacked("y_rms_m"), {"units": "m"}),
            "alpha_rms": (scs, stacked("alpha_rms_rad"), {"units": "rad"}),
            "stroke_rms": (scs + ("end",), stacked("stroke_rms_m"),
                           {"units": "m", "what": "secondary lateral stroke"}),
            "accel_rms": (scsp, stacked("accel_rms_mps2"),
                          {"units": "m/s^2", "what": "body-fixed floor accelerometer (with -g phi)"}),
            "a_wd_rms": (scsp, stacked("a_wd_rms_mps2"), {"units": "m/s^2", "weighting": "ISO 2631-1 W_d"}),
            "wz": (scsp, stacked("wz"), {"units": "1", "index": f"Sperling Wz, lateral, {self.wz_method}"}),
            "zeta": (("position", "car"), self.position_zeta_m, {"units": "m"}),
            "band": (("speed", "edge"), self.band_hz, {"units": "Hz"}),
            "grid_points": (("speed",), self.grid_points, {"units": "1"}),
            "grid_change": (("speed",), self.grid_change, {"units": "1"}),
            "spectral_abscissa": (("speed",), self.spectral_abscissa, {"units": "1/s"}),
        }
        if self.combined.a_yp95_mps2 is not None:
            data["a_yp95"] = (scsp, stacked("a_yp95_mps2"), {"units": "m/s^2", "index": "EN 12299 a_YP95, W_d"})
            data["n_mv_lateral"] = (scsp, 6.0 * stacked("a_yp95_mps2"), {"units": "1", "index": "6 a_YP95"})
        if self.combined.roll_rms_rad is not None:
            data["roll_rms"] = (scs, stacked("roll_rms_rad"), {"units": "rad"})
        coords = {"source": list(names), "speed": ("speed", self.speeds_mps, {"units": "m/s"}),
                  "car": np.arange(1, self.n_cars + 1), "position": list(self.positions),
                  "end": ["front", "rear"], "edge": ["low", "high"]}
        if self.psd_f_hz is not None:
            data["f"] = (("speed", "frequency"), self.psd_f_hz, {"units": "Hz", "padding": "NaN"})
            data["psd_y"] = (scs + ("frequency",), stacked("psd_y"), {"units": "m^2/Hz"})
            data["psd_stroke"] = (scs + ("end", "frequency"), stacked("psd_stroke"), {"units": "m^2/Hz"})
            data["psd_accel"] = (scsp + ("frequency",), stacked("psd_accel"), {"units": "(m/s^2)^2/Hz"})
        return xr.Dataset(data, coords=coords, attrs={
            "grid": self.grid, "clearance_m": self.clearance_m, "psd": "one-sided",
            "source_labels": "; ".join(self.source_labels), "warnings": "; ".join(self.warnings)})

    def plot(self, kind: str = "cars", *, ax=None, quantity: str = "a_wd", car: int | None = None,
             position: str | None = None, speed_index: int | None = None) -> control.ControlPlot:
        """Each source's and the combined response, drawn.

        Parameters
        ----------
        kind : {"cars", "speeds", "psd"}
            ``"cars"``: ``quantity`` versus car at one speed; ``"speeds"``:
            versus speed for one car; ``"psd"``: the floor acceleration PSD
            of one car at one speed. One line per source and one for the sum.
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).
        quantity : {"a_wd", "a_yp95", "n_mv", "wz", "accel", "y", "roll", "stroke"}
            What ``"cars"`` and ``"speeds"`` draw.
        car : int, optional
            The car of ``"speeds"`` and ``"psd"`` (default the one with the
            largest combined W_d RMS).
        position : str, optional
            Floor point (default each car's worst under the combined response).
        speed_index : int, optional
            Index into ``speeds_mps`` for ``"cars"`` and ``"psd"`` (default the
            last).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_ride_response`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import BuffetingForce, preset, ride_response
        >>> r = ride_response(preset("sakuma2008-table2", n_cars=3), BuffetingForce())
        >>> [line.get_label() for line in r.plot().lines[0, 0]]
        ['combined', 'buffeting (frozen, C_E = 0.06)']
        """
        return plot_ride_response(self, kind, ax=ax, quantity=quantity, car=car, position=position,
                                  speed_index=speed_index)


# ---- the entry point --------------------------------------------------------------------------------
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
    one_of("wz_method", wz_method, SPERLING_METHODS)
    if wz_method == "spectral" and wz_resolution_hz is not None:
        raise InputError(f"wz_resolution_hz = {wz_resolution_hz!r} is for wz_method = 'classic'")
    resolution = None if wz_method == "spectral" else (
        SPERLING_RESOLUTION_HZ if wz_resolution_hz is None
        else real_scalar("wz_resolution_hz", wz_resolution_hz, low=0.0, low_open=True, unit="Hz"))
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
    for i, U in enumerate(speeds):
        p = params.replace(U=float(U))
        sys = plant(model, RIDE_OUTPUTS, U=float(U), inputs=groups)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
        eigenvalues, vectors = eigensystem(A, vectors=True)
        abscissa[i] = float(eigenvalues.real.max())
        stable[i] = bool(all_decaying(eigenvalues))
        if not stable[i]:
            warnings.append(f"U = {U:g} m/s: the train is unstable (largest real part {abscissa[i]:.3g} 1/s); "
                            "no stationary response, RMS values are NaN")
            continue
        bands = [source.band_hz(p) for _, source in named]
        lo, hi = min(b[0] for b in bands), max(b[1] for b in bands)
        if given is None:
            spacings = [functools.partial(source.grid_spacing, p) for _, source in named
                        if hasattr(source, "grid_spacing")]
            nodes = [source.frequency_points(p) for _, source in named if hasattr(source, "frequency_points")]
            f = _modal_grid((lo, hi), eigenvalues, spacings, nodes, density)
        else:
            f = given
        band[i] = f[0], f[-1]
        points[i] = f.size
        drives = []
        for name, source in named:
            factor = source.input_factor(p, f) if hasattr(source, "input_factor") \
                else _spectral_factor(source.input_csd(p, f))
            columns = group_columns[source.input_group]
            expected = columns.stop - columns.start
            if factor.ndim != 3 or factor.shape[:2] != (f.size, expected):
                raise InputError(f"source {name!r} gives an input factor of shape {factor.shape}; the "
                                 f"{source.input_group!r} inputs need (n_f, {expected}, rank) at {f.size} frequencies")
            drives.append((columns, factor))
        psds = _output_psds(A, B, C, D, 2 * np.pi * f, eigenvalues, vectors, drives)
        psds = np.concatenate([psds, psds.sum(axis=0, keepdims=True)])     # the sum last
        knots = np.concatenate([np.zeros(0)] + [source.frequency_points(p) for _, source in named
                                                if hasattr(source, "frequency_points")])
        stats = _stats_at_speed(f, psds, rows, wz, bool(en12299), knots)
        for s, table in enumerate(tables):
            for k in keys:
                if stats[k] is not None:
                    table[k][i] = stats[k][s]
        change[i] = _grid_change(f, psds, rows, stats, knots)
        if keep_psd is not False:
            kept[i] = (f, [(psd[rows["y"]], psd[rows["stroke"]], psd[rows["floor"]]) for psd in psds])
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
    f = _modal_grid((min(b[0] for b in bands), max(b[1] for b in bands)), eigenvalues, spacings, nodes, density)
    drives = []
    for (_, source), columns in zip(named, drives_at):
        factor = source.input_factor(params, f) if hasattr(source, "input_factor") \
            else _spectral_factor(source.input_csd(params, f))
        drives.append((columns, factor))
    psds = _output_psds(A, B, C, D, 2 * np.pi * f, eigenvalues, vectors, drives)
    knots = np.concatenate([np.zeros(0)] + [np.asarray(p, dtype=float) for p in nodes])
    return f, knots, {name: psd for (name, _), psd in zip(named, psds)}
