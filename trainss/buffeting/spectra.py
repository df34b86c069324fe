"""The train's response spectra under the field, and their statistics versus train speed.

`response_csd` is the cross-spectral matrix H S_ff H^H of the coordinates.
`buffeting_response` gives, at each train speed, the PSD and RMS of every car's
y, alpha, the coupler strokes, the car ends and the floor displacement and
acceleration at floor points, the W_d-weighted RMS, EN 12299's a_YP95 (from
the spectra) and Sperling's Wz, and each mode's share of the weighted variance,
on the grid of `trainss.buffeting.grids`: for the frozen field one batched
block-tridiagonal solve per chunk of frequencies, O(N) each; for a Corcos
field H S_ff H^H. `BuffetingResponse` holds the result.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from .._arguments import check_paper_car
from .._checks import force_speeds, real_points, real_scalar
from .._integrals import half_grid, integrate
from .._limits import (
    BUFFETING_CHUNK_POINTS,
    BUFFETING_PSD_VALUES,
    CORCOS_MAX_CARS,
    banded_bytes,
    buffeting_bytes,
    buffeting_result_bytes,
    require_cars,
    require_memory,
)
from .._threads import one_blas_thread
from .._validity import SMALL_ANGLE_RAD, speed_warning, tunnel_clearance, validity_warning
from ..comfort import (
    SPERLING_MAX_LINES,
    SPERLING_RESOLUTION_HZ,
    en12299_comfort_class,
    en12299_lateral_comfort_from_psd,
    sperling_comfort_class,
    sperling_wz,
    wd_weighting,
    weighted_rms_from_psd,
    wz_resolution,
)
from ..errors import InputError, InputTypeError, TooLargeError
from ..model import assemble
from ..parameters import TrainParameters
from ..plots import plot_buffeting_response
from ..solvers import solve_block_tridiagonal, tridiagonal_blocks
from .field import LOGNORMAL_SPAN, BuffetingForce, floor_points
from .forces import car_phasors, field_csd, force_csd, wake_vector
from .grids import GRID_DENSITY_RANGE, frequency_grid, train_spectrum
from .modal import mode_shares

__all__ = ["BuffetingResponse", "buffeting_response", "response_csd", "CORCOS_MAX_CARS", "SMALL_YAW_RAD",
           "GRID_CHANGE_WARNING"]

SMALL_YAW_RAD = SMALL_ANGLE_RAD
"""3 sigma of a car's yaw above this (about 6 degrees) leaves the small-angle model: the
linear model's limit (`trainss._validity`), which the response's warnings apply."""

GRID_CHANGE_WARNING = 1e-2
"""A speed whose ``grid_change`` (the largest relative change of an RMS value when every other
grid point is dropped) exceeds this is flagged in the warnings: its RMS values are converged to
about that much only (the default grids give 1e-5 to 1e-3)."""

_PROGRESS_DELAY_S = 2.0      # a progress bar appears only for a run longer than this
_STROKE_RESOLUTION = 1e-6    # sqrt(eps) of the stroke's variance, a difference of the ends' variances


def _progress(total: int):
    """A tqdm bar over the speeds on stderr (a terminal's), shown once the run has taken _PROGRESS_DELAY_S."""
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="speed", desc="buffeting", delay=_PROGRESS_DELAY_S, leave=False, disable=None)

def dynamic_blocks(parts, omega: np.ndarray) -> tuple[np.ndarray, ...]:
    """Blocks (n_f, rows, 2, 2) of K - omega^2 M + i omega C from the (lower, diagonal, upper)
    blocks of K, M and C; views of arrays laid out (rows, 2, 2, n_f), the solver's own layout.

    Package-internal (the spectra and the comfort quadrature use it)."""
    return tuple(np.moveaxis(_dynamic_rows(k, m, c, omega), -1, 0) for k, m, c in zip(*parts))


def _dynamic_rows(k: np.ndarray, m: np.ndarray, c: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """K - omega^2 M + i omega C of one block diagonal, laid out (rows, 2, 2, n_f)."""
    return k[..., None] - (omega * omega) * m[..., None] + (1j * omega) * c[..., None]


def matrix_blocks(mats) -> list:
    """The (lower, diagonal, upper) 2 x 2 blocks of K, M and C (package-internal, as `dynamic_blocks`)."""
    return [tridiagonal_blocks(m) for m in (mats.K, mats.M, mats.C)]



@one_blas_thread      # (2N x 2N) products at every frequency
def response_csd(params: TrainParameters, force: BuffetingForce, f_hz: Any, *,
                 without: Iterable[str] | str = ()) -> np.ndarray:
    """Cross-spectral matrix of the coordinates q, (n_f, 2N, 2N).

    S_qq = H S_ff H^H with H = (K - omega^2 M + i omega C)^{-1} and S_ff from
    `force_csd`; m^2/Hz, m rad/Hz, rad^2/Hz, one-sided.

    Parameters
    ----------
    params : TrainParameters
        The train (at its speed U).
    force : BuffetingForce
        The field.
    f_hz : array_like
        Frequencies, Hz (> 0).
    without : iterable of str
        Term groups switched off (`trainss.model`).

    Returns
    -------
    ndarray, complex, Hermitian in its last two axes

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, preset, response_csd
    >>> S = response_csd(preset("sakuma2008-table2"), BuffetingForce(), [0.7, 2.9])
    >>> S.shape, bool(np.all(np.diagonal(S, axis1=1, axis2=2).real >= 0))
    ((2, 10, 10), True)
    """
    check_paper_car(params, "response_csd", "its block solves hold the paper car's 2 x 2 blocks; use lti_response "
                    "on a trainss.plant")
    f = real_points("f_hz", f_hz, low=0.0, low_open=True, unit="Hz")
    sff = force_csd(params, force, f)      # first: it checks the field and the wavelengths V_E / f
    mats = assemble(params, without=without, sparse=True)
    n = params.n_cars
    blocks = dynamic_blocks(matrix_blocks(mats), 2 * np.pi * f)
    identity = np.broadcast_to(np.eye(2 * n).reshape(n, 2, 2 * n), (f.size, n, 2, 2 * n))
    h = solve_block_tridiagonal(*blocks, identity).reshape(f.size, 2 * n, 2 * n)
    return h @ sff @ np.conj(h.transpose(0, 2, 1))


# ---- response statistics ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Spectra:
    """Displacement PSDs of one speed on its grid: (n_f, ...) arrays."""

    y: np.ndarray
    alpha: np.ndarray
    stroke: np.ndarray
    ends: np.ndarray
    floor: np.ndarray


def _frozen_moments(spectrum: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """E[q_j q_j^H] and E[q_j q_{j+1}^H] per Hz of the rank-one frozen response S(f) q q^H."""
    s = spectrum[:, None, None, None]
    return s * q[..., :, None] * np.conj(q[..., None, :]), s * q[:, :-1, :, None] * np.conj(q[:, 1:, None, :])


def _sum_moments(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The moments of independent loads add."""
    return a[0] + b[0], a[1] + b[1]


@one_blas_thread      # (2N x 2N) products at every frequency: BLAS threads only spin (trainss._threads)
def _corcos_moments(params, parts, force, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """E[q_j q_j^H] (n_f, N, 2, 2) and E[q_j q_{j+1}^H] (n_f, N-1, 2, 2) per Hz of H S_ff H^H."""
    n = params.n_cars
    blocks = dynamic_blocks(parts, 2 * np.pi * f)
    identity = np.broadcast_to(np.eye(2 * n).reshape(n, 2, 2 * n), (f.size, n, 2, 2 * n))
    h = solve_block_tridiagonal(*blocks, identity).reshape(f.size, 2 * n, 2 * n)
    full = h @ field_csd(params, force, f) @ np.conj(h.transpose(0, 2, 1))
    cars = full.reshape(f.size, n, 2, n, 2)
    j = np.arange(n)
    same = cars[:, j, :, j, :].transpose(1, 0, 2, 3)
    nxt = cars[:, j[:-1], :, j[1:], :].transpose(1, 0, 2, 3)
    return same, nxt


@dataclass
class _Speed:
    """One stable speed's train, grid and the PSD pieces computed so far."""

    index: int
    params: TrainParameters
    parts: list
    f: np.ndarray
    pieces: list = field(default_factory=list)
    mats: Any = None


def _chunks(speeds: list[_Speed], size: int):
    """Consecutive pieces (speed, slice) of at most ``size`` frequencies in all."""
    chunk, room = [], size
    for speed in speeds:
        start = 0
        while start < speed.f.size:
            stop = min(speed.f.size, start + room)
            chunk.append((speed, slice(start, stop)))
            room -= stop - start
            start = stop
            if room == 0:
                yield chunk
                chunk, room = [], size
    if chunk:
        yield chunk


def _completed_spectra(speeds: list[_Speed], force: BuffetingForce, zeta: np.ndarray):
    """Each speed with its PSD pieces, as soon as they are complete: one batched
    block-tridiagonal solve per chunk of frequencies (frozen field)."""
    for chunk in _chunks(speeds, BUFFETING_CHUNK_POINTS):
        if force.coherence == "frozen":
            # each block diagonal of K - omega^2 M + i omega C, filled in place, in the solver's row layout
            size = sum(cut.stop - cut.start for _, cut in chunk)
            layout = [np.empty(part.shape + (size,), dtype=complex) for part in chunk[0][0].parts[0]]
            start = 0
            for s, cut in chunk:
                omega = 2 * np.pi * s.f[cut]
                for out, k, m, c in zip(layout, *s.parts):
                    view = out[..., start:start + omega.size]
                    view.real = k[..., None] - (omega * omega) * m[..., None]
                    view.imag = omega * c[..., None]
                start += omega.size
            blocks = [np.moveaxis(out, -1, 0) for out in layout]
            rhs = np.concatenate([car_phasors(s.params, force, s.f[cut]) for s, cut in chunk])
            q = solve_block_tridiagonal(*blocks, rhs)
            if force.has_wake:     # the wake's unit force, the same right-hand side at every frequency
                q_wake = solve_block_tridiagonal(*blocks, np.broadcast_to(wake_vector(chunk[0][0].params, force),
                                                                          rhs.shape))
            start = 0
            for s, cut in chunk:
                count, f = cut.stop - cut.start, s.f[cut]
                moments = _frozen_moments(force.psd(s.params, f), q[start:start + count])
                if force.has_wake:
                    moments = _sum_moments(moments, _frozen_moments(force.wake_psd(s.params, f),
                                                                    q_wake[start:start + count]))
                s.pieces.append(_spectra(s.params, *moments, zeta))
                start += count
        else:
            for s, cut in chunk:
                same, nxt = _corcos_moments(s.params, s.parts, force, s.f[cut])
                s.pieces.append(_spectra(s.params, same, nxt, zeta))
        for s, cut in chunk:
            if cut.stop == s.f.size:
                yield s


def _quadratic_form(block: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Re(a B b^T) for real coefficient vectors a = (a0, a1), b = (b0, b1) (broadcast)."""
    return (a[0] * b[0] * block[..., 0, 0] + a[0] * b[1] * block[..., 0, 1]
            + a[1] * b[0] * block[..., 1, 0] + a[1] * b[1] * block[..., 1, 1]).real


def _spectra(params: TrainParameters, same: np.ndarray, nxt: np.ndarray, zeta: np.ndarray) -> _Spectra:
    half = params.per_car("car_length") / 2
    one = np.ones_like(half)
    y = same[..., 0, 0].real
    alpha = same[..., 1, 1].real
    cross = same[..., 0, 1].real

    def body(z: np.ndarray) -> np.ndarray:     # PSD of y + z alpha, z (..., N)
        return y[:, None] + z**2 * alpha[:, None] + 2 * z * cross[:, None]

    floor = body(zeta[None]).transpose(0, 2, 1)                         # (n_f, N, P)
    ends = body(np.stack([-half, half])[None]).transpose(0, 2, 1)      # (n_f, N, 2)
    rear_end = np.stack([one[:-1], half[:-1]])                          # y_j + l_j alpha_j
    front_end = np.stack([-one[1:], half[1:]])                          # -(y_{j+1} - l_{j+1} alpha_{j+1})
    stroke = (_quadratic_form(same[:, :-1], rear_end, rear_end) + _quadratic_form(same[:, 1:], front_end, front_end)
              + 2 * _quadratic_form(nxt, rear_end, front_end))
    return _Spectra(y=y, alpha=alpha, stroke=np.maximum(stroke, 0.0), ends=np.maximum(ends, 0.0),
                    floor=np.maximum(floor, 0.0))


def _rms(f: np.ndarray, psds: list[np.ndarray], knots: np.ndarray) -> list[np.ndarray]:
    """RMS of each PSD (n_f, ...) by one integral over the stacked arrays (`trainss._integrals`:
    weights >= 0, no Simpson pair across the field's knots)."""
    flat = np.concatenate([p.reshape(f.size, -1) for p in psds], axis=1)
    rms = np.sqrt(integrate(flat, f, knots, axis=0))
    sizes = np.cumsum([int(np.prod(p.shape[1:])) for p in psds])[:-1]
    return [r.reshape(p.shape[1:]) for r, p in zip(np.split(rms, sizes), psds)]


def _check_sperling_lines(params: TrainParameters, force: BuffetingForce, resolution: float) -> None:
    """The classic Wz's lines up to the band's top (at the fastest speed, where it is highest) within
    `trainss.SPERLING_MAX_LINES`, or a refusal that names the field's parameter that sets the top."""
    _lo, hi = force.band_hz(params)
    lines = hi / resolution + 0.5
    if lines <= SPERLING_MAX_LINES:
        return
    top = SPERLING_MAX_LINES * resolution
    if force.has_wake and hi > (force.table_f_hz[-1] * force.similarity_scale(params)
                                if force.table_f_hz is not None else
                                force.centre_frequency(params) * math.exp(LOGNORMAL_SPAN * force.log_width)):
        source = f"the wake load's band (wake_log_width = {force.wake_log_width!r})"
    elif force.table_f_hz is not None:
        source = f"the table (table_f_hz[-1] = {force.table_f_hz[-1]!r} Hz)"
    else:
        widest = max(math.log(top / force.centre_frequency(params)) / LOGNORMAL_SPAN, 0.0)
        source = f"the band f_E exp(8 s) (log_width = {force.log_width!r}; at most {widest:.3g} at this speed)"
    raise InputError(f"wz_method = 'classic' at wz_resolution_hz = {resolution!r} Hz: {source} reaches {hi:.3g} Hz at "
                     f"U = {params.U:g} m/s, {lines:.3g} lines; allowed at most {SPERLING_MAX_LINES:.0e} lines (up to "
                     f"{top:.3g} Hz): a narrower band, a coarser wz_resolution_hz, or wz_method = 'spectral'")


def _finite(values: np.ndarray) -> list:
    """The finite entries of a NaN-padded row, as floats."""
    return [float(v) for v in values if np.isfinite(v)]


@dataclass(frozen=True)
class BuffetingResponse:
    """Response statistics of the train to a random buffeting field.

    RMS values over train speed (one-sided PSDs integrated over the grid):
    ``y_rms_m``, ``alpha_rms_rad`` (n_speeds, N); ``stroke_rms_m`` (n_speeds,
    N - 1) of the coupler strokes delta_j; ``end_rms_m`` (n_speeds, N, 2) of
    the car ends zeta = -+l*; ``floor_rms_m``, ``accel_rms_mps2``,
    ``a_wd_rms_mps2`` (W_d-weighted), ``a_yp95_mps2`` (EN 12299's 95th
    percentile of 5 s RMS values, from the spectra) and ``wz`` (Sperling,
    lateral, by ``wz_method``) (n_speeds, N, n_positions) at the floor
    points ``positions`` (zeta in ``position_zeta_m``, (n_positions, N));
    ``n_mv_lateral`` = 6 a_YP95 is the lateral part of EN 12299's N_MV.
    ``mode_f_hz``, ``mode_damping_ratio`` (n_speeds, n_modes) and
    ``mode_share`` (n_speeds, n_modes, N, n_positions) say which modes carry
    the weighted variance (NaN-padded; empty for the ``"bands"`` grid).

    ``grid_points`` and ``grid_change`` (n_speeds,) tell how converged each
    speed is: the largest relative change of any RMS when every other grid
    point is dropped (the full grid's own error is smaller; Simpson's rule).
    ``grid`` is ``"modal"`` or ``"bands"`` (docs/comfort.md).
    ``spectral_abscissa`` (1/s) is the largest real part of the eigenvalues
    (of the infinite train's waves for ``"bands"``); at a speed where not
    every eigenvalue decays (``stable`` False, by the one instability
    tolerance of `trainss.onsets`) the train has no stationary response and its
    RMS values are NaN. ``warnings`` says
    where the linear model leaves its range (3 sigma beyond the tunnel
    clearance ``clearance_m`` or beyond small yaw).

    With ``psd_f_hz`` (n_speeds, n_f, NaN-padded), ``psd_y`` (n_speeds, N, n_f,
    m^2/Hz) and ``psd_accel`` (n_speeds, N, n_positions, n_f, (m/s^2)^2/Hz)
    the PSDs themselves are kept.

    Attributes
    ----------
    speeds_mps : ndarray
        Train speeds U, m/s.
    f_E_hz : ndarray
        Centre frequency f_E of the field's spectrum at each speed, Hz.
    convection_speed_mps : ndarray
        Convection speed V_E of the field at each speed, m/s.
    force_rms_npm : ndarray
        RMS of the force per unit length at each speed, N/m.
    positions : tuple of str
        Names of the floor points.
    position_zeta_m : ndarray
        Their positions zeta along each car from its centre, m,
        (n_positions, N).
    y_rms_m, alpha_rms_rad : ndarray
        RMS lateral displacement (m) and yaw (rad) of each car,
        (n_speeds, N).
    stroke_rms_m : ndarray
        RMS coupler strokes, m, (n_speeds, N - 1).
    end_rms_m : ndarray
        RMS lateral displacement of each car's front and rear end, m,
        (n_speeds, N, 2).
    floor_rms_m, accel_rms_mps2, a_wd_rms_mps2 : ndarray
        RMS lateral displacement (m), acceleration (m/s^2) and W_d-weighted
        acceleration (m/s^2) at the floor points, (n_speeds, N, n_positions).
    wz : ndarray
        Sperling's lateral ride index Wz at the floor points (1),
        (n_speeds, N, n_positions).
    a_yp95_mps2 : ndarray or None
        EN 12299's a_YP95 of the W_d-weighted lateral floor acceleration at
        the floor points, m/s^2, (n_speeds, N, n_positions)
        (`trainss.en12299_lateral_comfort_from_psd`; None when not asked for).
    wz_method : str
        How Wz was computed (`trainss.sperling_wz`: ``"classic"`` or
        ``"spectral"``).
    wz_resolution_hz : float or None
        Line spacing of the classic Wz, Hz (None for the spectral form).
    mode_f_hz, mode_damping_ratio : ndarray or None
        Damped natural frequency (Hz) and damping ratio of each mode at each
        speed, (n_speeds, n_modes), NaN-padded.
    mode_share : ndarray or None
        Each mode's share of the W_d-weighted floor-acceleration variance,
        (n_speeds, n_modes, N, n_positions), summing to 1 over the modes.
    grid : str
        ``"modal"`` or ``"bands"``: how the frequency grid was built.
    grid_points : ndarray
        Number of frequency points at each speed.
    grid_change : ndarray
        Largest relative change of any RMS when every other grid point is
        dropped, at each speed (1).
    spectral_abscissa : ndarray
        Largest real part of the eigenvalues at each speed, 1/s.
    stable : ndarray
        True at the speeds where the train is asymptotically stable (every
        eigenvalue decays), so that its statistics exist.
    clearance_m : float
        Tunnel clearance R* - a, m (inf in open air).
    coherence : str
        The field's coherence, ``"frozen"`` or ``"corcos"``.
    warnings : tuple of str
        Where the linear model leaves its range, speeds without a stationary
        response (unstable, or undamped: marginal), speeds not computed, and
        speeds whose ``grid_change`` exceeds `GRID_CHANGE_WARNING`.
    not_computed : tuple of (str or None)
        Per speed, why a stable speed's response was not computed (a size
        refused at that speed: its values are NaN), or None.
    stability : tuple of str
        Per speed, ``"stable"``, ``"marginal"`` (undamped modes: no
        stationary response, it grows without bound) or ``"unstable"``
        (`trainss._critical.stability_verdict`).
    psd_f_hz : ndarray or None
        Frequencies of the kept PSDs, Hz, (n_speeds, n_f), NaN-padded.
    psd_y : ndarray or None
        One-sided PSD of each car's y, m^2/Hz, (n_speeds, N, n_f).
    psd_accel : ndarray or None
        One-sided PSD of the floor accelerations, (m/s^2)^2/Hz,
        (n_speeds, N, n_positions, n_f).

    Examples
    --------
    >>> from trainss import BuffetingForce, buffeting_response, preset
    >>> r = buffeting_response(preset("sakuma2008-table2"), BuffetingForce(), [80.0, 100.0])
    >>> r.a_wd_rms_mps2.shape, r.positions
    ((2, 5, 3), ('front', 'centre', 'rear'))
    >>> bool(r.grid_change.max() < 1e-3)
    True
    """

    speeds_mps: np.ndarray
    f_E_hz: np.ndarray
    convection_speed_mps: np.ndarray
    force_rms_npm: np.ndarray
    positions: tuple[str, ...]
    position_zeta_m: np.ndarray
    y_rms_m: np.ndarray
    alpha_rms_rad: np.ndarray
    stroke_rms_m: np.ndarray
    end_rms_m: np.ndarray
    floor_rms_m: np.ndarray
    accel_rms_mps2: np.ndarray
    a_wd_rms_mps2: np.ndarray
    wz: np.ndarray
    grid: str
    grid_points: np.ndarray
    grid_change: np.ndarray
    spectral_abscissa: np.ndarray
    stable: np.ndarray
    clearance_m: float
    coherence: str
    warnings: tuple[str, ...] = ()
    psd_f_hz: np.ndarray | None = field(default=None, repr=False)
    psd_y: np.ndarray | None = field(default=None, repr=False)
    psd_accel: np.ndarray | None = field(default=None, repr=False)
    a_yp95_mps2: np.ndarray | None = None
    wz_method: str = "classic"
    wz_resolution_hz: float | None = SPERLING_RESOLUTION_HZ
    mode_f_hz: np.ndarray | None = field(default=None, repr=False)
    mode_damping_ratio: np.ndarray | None = field(default=None, repr=False)
    mode_share: np.ndarray | None = field(default=None, repr=False)
    not_computed: tuple = ()
    stability: tuple = ()

    @property
    def n_cars(self) -> int:
        """Number of cars."""
        return self.y_rms_m.shape[1]

    @property
    def n_mv_lateral(self) -> np.ndarray | None:
        """6 a_YP95: the lateral part of EN 12299's N_MV, (n_speeds, N, n_positions).

        Examples
        --------
        >>> from trainss import BuffetingForce, buffeting_response, preset
        >>> r = buffeting_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce())
        >>> bool((r.n_mv_lateral == 6 * r.a_yp95_mps2).all())
        True
        """
        return None if self.a_yp95_mps2 is None else 6.0 * self.a_yp95_mps2

    def worst_position(self) -> np.ndarray:
        """Index of each car's worst floor point, (n_speeds, N).

        The index into ``positions`` of the largest a_Wd RMS (0 where NaN).

        Examples
        --------
        >>> from trainss import BuffetingForce, buffeting_response, preset
        >>> r = buffeting_response(preset("sakuma2008-table2"), BuffetingForce(), [102.3])
        >>> [r.positions[p] for p in r.worst_position()[0]]
        ['rear', 'rear', 'rear', 'rear', 'rear']
        """
        return np.argmax(np.nan_to_num(self.a_wd_rms_mps2, nan=-np.inf), axis=2)

    def to_dict(self) -> dict:
        """JSON-ready dict, one list entry per speed (SI).

        ``wz`` is the largest Wz of the car's floor points; ``wz_by_position``
        gives each; ``wz_class`` Sperling's words for ``wz``. ``a_yp95`` (m/s^2)
        and ``n_mv_lateral`` (6 a_YP95, the lateral part of N_MV) are by floor
        point, ``n_mv_class`` EN 12299's words for it; ``worst_position``
        names the floor point of the largest a_Wd RMS. ``modes`` gives, per
        speed, each mode's frequency, damping ratio and share of the weighted
        variance summed over every car and floor point; ``mode_share_worst``
        (per car, per speed, per mode) the share at the car's worst point.

        Examples
        --------
        >>> from trainss import BuffetingForce, buffeting_response, preset
        >>> d = buffeting_response(preset("sakuma2008-table2", n_cars=2), BuffetingForce()).to_dict()
        >>> sorted(d["cars"][0]["a_wd_rms_mps2"]), len(d["speeds_mps"])
        (['centre', 'front', 'rear'], 1)
        """
        cars = []
        worst = self.worst_position()
        for j in range(self.n_cars):
            entry = {"car": j + 1, "y_rms_m": self.y_rms_m[:, j].tolist(),
                     "alpha_rms_rad": self.alpha_rms_rad[:, j].tolist(),
                     "a_wd_rms_mps2": {name: self.a_wd_rms_mps2[:, j, p].tolist()
                                       for p, name in enumerate(self.positions)},
                     "accel_rms_mps2": {name: self.accel_rms_mps2[:, j, p].tolist()
                                        for p, name in enumerate(self.positions)},
                     "wz": np.max(self.wz[:, j, :], axis=1).tolist(),
                     "wz_by_position": {name: self.wz[:, j, p].tolist()
                                        for p, name in enumerate(self.positions)}}
            entry["wz_class"] = list(sperling_comfort_class(np.max(self.wz[:, j, :], axis=1)))
            entry["worst_position"] = [self.positions[p] for p in worst[:, j]]
            if self.a_yp95_mps2 is not None and (n_mv := self.n_mv_lateral) is not None:   # 6 a_yp95
                entry["a_yp95"] = {name: self.a_yp95_mps2[:, j, p].tolist() for p, name in enumerate(self.positions)}
                entry["n_mv_lateral"] = {name: n_mv[:, j, p].tolist()
                                         for p, name in enumerate(self.positions)}
                entry["n_mv_class"] = {name: list(en12299_comfort_class(n_mv[:, j, p]))
                                       for p, name in enumerate(self.positions)}
            if self.mode_share is not None:
                entry["mode_share_worst"] = [_finite(self.mode_share[i, :, j, worst[i, j]])
                                             for i in range(self.speeds_mps.size)]
            if j < self.n_cars - 1:
                entry["stroke_rms_m"] = self.stroke_rms_m[:, j].tolist()
            cars.append(entry)
        data = {"speeds_mps": self.speeds_mps.tolist(), "f_E_hz": self.f_E_hz.tolist(),
                "convection_speed_mps": self.convection_speed_mps.tolist(),
                "force_rms_npm": self.force_rms_npm.tolist(), "coherence": self.coherence,
                "grid": self.grid, "grid_points": self.grid_points.tolist(),
                "grid_change": self.grid_change.tolist(), "clearance_m": self.clearance_m,
                "stable": self.stable.tolist(), "warnings": list(self.warnings),
                "not_computed": list(self.not_computed) if self.not_computed else [None] * self.speeds_mps.size,
                "stability": list(self.stability),
                "wz_method": self.wz_method, "wz_resolution_hz": self.wz_resolution_hz, "cars": cars}
        if self.mode_share is not None:
            data["modes"] = [self._speed_modes(i) for i in range(self.speeds_mps.size)]
        return data

    def _speed_modes(self, i: int) -> list[dict]:
        """The modes of speed i: frequency, damping ratio and share of the summed weighted variance."""
        mode_f, mode_d, mode_s = self.mode_f_hz, self.mode_damping_ratio, self.mode_share
        assert mode_f is not None and mode_d is not None and mode_s is not None  # the modes are kept together
        weights = self.a_wd_rms_mps2[i] ** 2                                  # each point's weighted variance
        total = float(np.nansum(weights))
        out = []
        for m in range(mode_f.shape[1]):
            if not np.isfinite(mode_f[i, m]):
                continue
            share = float(np.nansum(mode_s[i, m] * weights) / total) if total > 0 else None
            out.append({"f_hz": float(mode_f[i, m]), "damping_ratio": float(mode_d[i, m]),
                        "share": share})
        return out

    def to_xarray(self):
        """`xarray.Dataset` over (speed, car, position[, frequency]).

        Examples
        --------
        >>> from trainss import BuffetingForce, buffeting_response, preset
        >>> ds = buffeting_response(preset("sakuma2008-table2"), BuffetingForce(), [90.0]).to_xarray()
        >>> ds["a_wd_rms"].dims, ds["a_wd_rms"].attrs["units"]
        (('speed', 'car', 'position'), 'm/s^2')
        """
        import xarray as xr

        sc, scp = ("speed", "car"), ("speed", "car", "position")
        data = {
            "f_E": (("speed",), self.f_E_hz, {"units": "Hz"}),
            "convection_speed": (("speed",), self.convection_speed_mps, {"units": "m/s"}),
            "force_rms": (("speed",), self.force_rms_npm, {"units": "N/m"}),
            "y_rms": (sc, self.y_rms_m, {"units": "m"}),
            "alpha_rms": (sc, self.alpha_rms_rad, {"units": "rad"}),
            "stroke_rms": (("speed", "joint"), self.stroke_rms_m, {"units": "m"}),
            "end_rms": (("speed", "car", "end"), self.end_rms_m, {"units": "m"}),
            "floor_rms": (scp, self.floor_rms_m, {"units": "m"}),
            "accel_rms": (scp, self.accel_rms_mps2, {"units": "m/s^2"}),
            "a_wd_rms": (scp, self.a_wd_rms_mps2, {"units": "m/s^2", "weighting": "ISO 2631-1 W_d"}),
            "wz": (scp, self.wz, {"units": "1", "index": f"Sperling Wz, lateral, {self.wz_method}"}),
            "zeta": (("position", "car"), self.position_zeta_m, {"units": "m"}),
            "grid_points": (("speed",), self.grid_points, {"units": "1"}),
            "grid_change": (("speed",), self.grid_change, {"units": "1"}),
            "spectral_abscissa": (("speed",), self.spectral_abscissa, {"units": "1/s"}),
        }
        coords = {"speed": ("speed", self.speeds_mps, {"units": "m/s"}),
                  "car": np.arange(1, self.n_cars + 1), "joint": np.arange(1, self.n_cars),
                  "position": list(self.positions), "end": ["front", "rear"]}
        if self.a_yp95_mps2 is not None:
            data["a_yp95"] = (scp, self.a_yp95_mps2, {"units": "m/s^2", "index": "EN 12299 a_YP95, W_d"})
            data["n_mv_lateral"] = (scp, self.n_mv_lateral, {"units": "1", "index": "6 a_YP95"})
        if self.mode_share is not None:
            data["mode_f"] = (("speed", "mode"), self.mode_f_hz, {"units": "Hz", "padding": "NaN"})
            data["mode_damping_ratio"] = (("speed", "mode"), self.mode_damping_ratio, {"units": "1"})
            data["mode_share"] = (("speed", "mode", "car", "position"), self.mode_share, {"units": "1"})
        if self.psd_f_hz is not None:
            data["f"] = (("speed", "frequency"), self.psd_f_hz, {"units": "Hz", "padding": "NaN"})
            data["psd_y"] = (("speed", "car", "frequency"), self.psd_y, {"units": "m^2/Hz"})
            data["psd_accel"] = (("speed", "car", "position", "frequency"), self.psd_accel,
                                 {"units": "(m/s^2)^2/Hz"})
        return xr.Dataset(data, coords=coords, attrs={
            "coherence": self.coherence, "grid": self.grid, "clearance_m": self.clearance_m,
            "psd": "one-sided", "warnings": "; ".join(self.warnings),
            "not_computed": "; ".join(f"U = {U:g} m/s: {why}" for U, why in zip(self.speeds_mps, self.not_computed)
                                      if why)})

    def plot(self, kind: str = "cars", *, ax=None, position: str | None = None,
             cars: Iterable[int] | None = None, speed_index: int | None = None, quantity: str = "a_wd",
             units: str = "mps", bands: bool = True) -> control.ControlPlot:
        """Comfort versus car or speed, or acceleration PSDs.

        Parameters
        ----------
        kind : {"cars", "speeds", "psd"}
            ``"cars"``: ``quantity`` versus car number, one line per speed
            (does the tail car stand out?); ``"speeds"``: versus train
            speed, one line per car; ``"psd"``: floor acceleration PSDs at one
            speed, one line per car, with the modes marked.
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).
        position : str, optional
            Floor point (default: each car's worst, where its a_Wd RMS is largest).
        cars : iterable of int, optional
            Cars to draw for ``"speeds"`` and ``"psd"`` (default head, middle, tail).
        speed_index : int, optional
            Speed of ``"psd"`` (default the last).
        quantity : {"a_wd", "a_yp95", "n_mv", "wz"}
            What ``"cars"`` and ``"speeds"`` draw.
        units : {"mps", "kmh"}
            Unit of the speed axis and labels.
        bands : bool
            Shade the comfort scale's classes behind the lines.

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_buffeting_response`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import BuffetingForce, buffeting_response, preset
        >>> r = buffeting_response(preset("sakuma2008-table2"), BuffetingForce(), [80.0, 100.0])
        >>> r.plot("cars").axes[0, 0].get_xlabel()
        'car'
        """
        return plot_buffeting_response(self, kind, ax=ax, position=position, cars=cars, speed_index=speed_index,
                                       quantity=quantity, units=units, bands=bands)


def buffeting_response(params: TrainParameters, force: BuffetingForce | None = None, speeds: Any = None, *,
                       positions: Mapping[str, Any] | None = None, grid_density: float = 1.0,
                       keep_psd: bool | None = None, without: Iterable[str] | str = (),
                       wz_method: str = "classic", wz_resolution_hz: float | None = None,
                       en12299: bool = True, modes: bool = True, progress: bool = False) -> BuffetingResponse:
    """RMS response of every car to random buffeting versus speed.

    At each train speed U the matrices, the field (f_E, V_E, F_E scale with
    U) and a frequency grid are built; the coordinates' PSDs follow from one
    banded (block-tridiagonal) solve per frequency for the frozen field,
    O(N) each, or from H S_ff H^H for a Corcos field; the RMS values are
    Simpson integrals over the grid. The grid merges a log grid over the
    force band with points f_d + sigma sinh(u) around every mode
    (``"modal"``, up to `MODAL_GRID_MAX_CARS` cars) or a uniform grid at half
    the smallest wave decay rate over each pass band of a long periodic
    train (``"bands"``); docs/comfort.md. EN 12299's a_YP95 follows from each
    floor acceleration's PSD (`trainss.en12299_lateral_comfort_from_psd`), and
    each mode's share of the weighted variance from the modal expansion of the
    response (modal grid only). A speed above the flow model's Mach range
    (`trainss._validity.MACH_LIMIT`) is flagged in ``warnings``.

    Parameters
    ----------
    params : TrainParameters
        The train; its U is replaced by each speed.
    force : BuffetingForce, optional
        The field (default `BuffetingForce()`).
    speeds : array_like, optional
        Train speeds U, m/s (> 0; default ``params.U``).
    positions : mapping, optional
        Floor points, name -> zeta in m from the car centre (one value for
        every car, or one per car; |zeta| <= l*); default `default_positions`.
    grid_density : float
        Multiplies the density of every part of the grid (0.01 to 100).
    keep_psd : bool, optional
        Keep the PSDs in the result (default: when they hold at most 2e7 values).
    without : iterable of str
        Term groups switched off (`trainss.model`).
    wz_method : {"classic", "spectral"}
        Sperling's Wz by the per-line method or the spectral form (`trainss.sperling_wz`).
    wz_resolution_hz : float, optional
        Line spacing of the classic Wz (default `trainss.comfort.SPERLING_RESOLUTION_HZ`, 0.2 Hz).
    en12299 : bool
        Compute a_YP95 (and N_MV's lateral part) from the spectra.
    modes : bool
        Compute each mode's share of the weighted variance (modal grid only).
    progress : bool
        Show a progress bar over the speeds (tqdm, on stderr when it is a
        terminal) once the run has taken 2 s.

    Returns
    -------
    BuffetingResponse
        Its ``warnings`` also name every speed that could not be computed
        (a grid or memory size refused at that speed alone, e.g. decay rates
        near 0 just below an onset: NaN values, the reason in
        ``not_computed``) and every speed whose ``grid_change`` exceeds
        `GRID_CHANGE_WARNING`. When no speed can be computed the refusal is
        raised (`trainss.TooLargeError`).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, buffeting_response, preset
    >>> r = buffeting_response(preset("sakuma2008-table2"), BuffetingForce(), [102.3])
    >>> np.round(r.a_wd_rms_mps2[0, :, 1], 3)         # centre of each car, m/s^2
    array([0.077, 0.078, 0.078, 0.078, 0.077])
    """
    check_paper_car(params, "buffeting_response",
                    "its block solves hold the paper car's 2 x 2 blocks; use lti_response on a trainss.plant")
    force = BuffetingForce() if force is None else force
    if not isinstance(force, BuffetingForce):
        raise InputTypeError(f"force = {force!r} is not a BuffetingForce")
    speeds = force_speeds("speeds", [params.U] if speeds is None else speeds)
    density = real_scalar("grid_density", grid_density, low=GRID_DENSITY_RANGE[0], high=GRID_DENSITY_RANGE[1])
    for name, flag in (("keep_psd", keep_psd), ("en12299", en12299), ("modes", modes), ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)) and not (name == "keep_psd" and flag is None):
            raise InputTypeError(f"{name} = {flag!r:.60} is not True or False"
                                 + (" or None" if name == "keep_psd" else ""))
    resolution = wz_resolution(wz_method, wz_resolution_hz)
    names, zeta = floor_points(params, positions)
    if force.coherence == "corcos":
        require_cars(params.n_cars, CORCOS_MAX_CARS, "coherence = 'corcos'",
                     "it couples every pair of cars: dense (2N)^3 work per frequency")
    n, n_pos = params.n_cars, len(names)
    require_memory(f"the matrices of a {n}-car train", banded_bytes(n))
    for U in (speeds.min(), speeds.max()):       # the field is within range at every speed between
        force.check(params.replace(U=float(U)))
    if resolution is not None:
        _check_sperling_lines(params.replace(U=float(speeds.max())), force, resolution)
    clearance = tunnel_clearance(params)
    wd = wd_weighting()

    shape = (speeds.size, n)
    require_memory(f"the results of a buffeting response at {speeds.size} speeds of a {n}-car train",
                   buffeting_result_bytes(speeds.size, n, n_pos, modes))
    out = {name: np.full(s, np.nan) for name, s in (
        ("y", shape), ("alpha", shape), ("stroke", (speeds.size, n - 1)), ("ends", shape + (2,)),
        ("floor", shape + (n_pos,)), ("accel", shape + (n_pos,)), ("a_wd", shape + (n_pos,)),
        ("wz", shape + (n_pos,)), ("a_yp95", shape + (n_pos,)))}
    f_e, v_e, f_rms = (np.empty(speeds.size) for _ in range(3))
    points, change, abscissa = np.zeros(speeds.size, dtype=int), np.full(speeds.size, np.nan), np.empty(speeds.size)
    warnings: list[str] = [text for text in (speed_warning(U) for U in speeds) if text]
    stable = np.zeros(speeds.size, dtype=bool)
    stability = ["stable"] * speeds.size
    skipped: list[str | None] = [None] * speeds.size
    refusals: list[TooLargeError] = []
    kind = "modal"

    def speeds_to_solve():
        """Each stable speed with its grid, one at a time (a speed's matrices live while it is solved)."""
        nonlocal kind
        for i, U in enumerate(speeds):
            p = params.replace(U=float(U))
            f_e[i], v_e[i] = force.centre_frequency(p), force.convection_speed(p)
            f_rms[i] = math.sqrt(force.variance(p))
            mats = assemble(p, without=without, sparse=True)
            spectrum = train_spectrum(p, mats, without)
            abscissa[i], stable[i], kind = spectrum.abscissa, spectrum.stable, spectrum.kind
            stability[i] = spectrum.verdict().split(" ", 1)[0]
            if not stable[i]:
                warnings.append(f"U = {U:g} m/s: {spectrum.no_response()}; RMS values are NaN")
                continue
            try:      # a size refused at one speed (a decay rate near 0 before an onset) is that speed's alone
                f = frequency_grid(p, force, density, spectrum)
                require_memory(f"the buffeting response of a {n}-car train on {f.size} frequencies",
                               buffeting_bytes(n, f.size))
            except TooLargeError as exc:
                refusals.append(exc)
                skipped[i] = str(exc)
                warnings.append(f"U = {U:g} m/s: not computed: {exc}")
                continue
            points[i] = f.size
            yield _Speed(i, p, matrix_blocks(mats), f, mats=mats)
            if bar is not None:
                bar.update(1)

    kept_psd: list = [None] * speeds.size
    kept_values = 0          # keep_psd None: the PSDs are kept while they hold at most BUFFETING_PSD_VALUES
    shares: list = [None] * speeds.size
    bar = _progress(speeds.size) if progress else None
    for speed in _completed_spectra(speeds_to_solve(), force, zeta):
        i, U, f = speed.index, speeds[speed.index], speed.f
        spectra = _Spectra(*(np.concatenate([getattr(c, k) for c in speed.pieces])
                             for k in _Spectra.__dataclass_fields__))
        speed.pieces.clear()
        accel = spectra.floor * ((2 * np.pi * f) ** 4)[:, None, None]
        accel_last = np.moveaxis(accel, 0, -1)
        names_psd = ("y", "alpha", "stroke", "ends", "floor", "accel")
        psds = [spectra.y, spectra.alpha, spectra.stroke, spectra.ends, spectra.floor, accel]
        knots = force.knots_hz(speed.params)
        half = half_grid(f, knots)
        results = dict(zip(names_psd, _rms(f, psds, knots)))
        coarse = dict(zip(names_psd, _rms(f[half], [p[half] for p in psds], knots)))
        results["a_wd"] = weighted_rms_from_psd(f, accel_last, wd, breaks_hz=knots)
        coarse["a_wd"] = weighted_rms_from_psd(f[half], accel_last[..., half], wd, breaks_hz=knots)
        results["wz"] = (sperling_wz(f, accel_last, "spectral", breaks_hz=knots) if resolution is None
                         else sperling_wz(f, accel_last, resolution_hz=resolution))
        if en12299:
            results["a_yp95"] = en12299_lateral_comfort_from_psd(f, accel_last).a_p95_mps2
        for name, value in results.items():
            out[name][i] = value
        if modes and kind == "modal":
            shares[i] = mode_shares(speed.params, speed.mats, force, f, zeta)
        # a stroke is a difference of two ends' motions: one below _STROKE_RESOLUTION of the ends' RMS is
        # rounding of their cancellation (a quasi-static uniform field), not a value a grid converges
        counted = {k: results[k] > (_STROKE_RESOLUTION * results["ends"].max() if k == "stroke" else 0.0)
                   for k in coarse}
        ratios = [np.abs(coarse[k][counted[k]] / results[k][counted[k]] - 1) for k in coarse]
        change[i] = max((float(r.max()) for r in ratios if r.size), default=0.0)
        if keep_psd or (keep_psd is None and kept_values <= BUFFETING_PSD_VALUES):
            kept_psd[i] = (f, spectra.y, accel)
            kept_values += n * (n_pos + 1) * f.size
        for j in range(n):
            outside = validity_warning(3 * float(out["ends"][i, j].max()), clearance, 3 * float(out["alpha"][i, j]),
                                       f"3 sigma of car {j + 1}'s end displacement",
                                       yaw_what=f"3 sigma of car {j + 1}'s yaw")
            if outside:
                warnings.append(f"U = {U:g} m/s: {outside}")
    if bar is not None:
        bar.close()
    if refusals and len(refusals) == speeds.size:
        raise refusals[0]                # nothing could be computed: the first speed's refusal
    unconverged = [f"U = {U:g} m/s: the RMS values change by up to {c:.2g} when every other grid point is "
                   f"dropped (above {GRID_CHANGE_WARNING:g}): they are converged to about that much only; raise "
                   "grid_density" for U, c in zip(speeds, change) if c > GRID_CHANGE_WARNING]
    warnings.extend(unconverged)
    zero_field = not np.any(f_rms > 0) or (force.intensity is not None and not any(force.intensity))
    if zero_field and not force.has_wake and np.any(np.isfinite(change)):
        why = ("intensity is 0 on every car" if force.intensity is not None and not any(force.intensity) else
               f"F_E = C_E rho_f a U^2 / 2 = 0: C_E = {force.C_E:g}, rho_f = {params.rho_f:g} kg/m^3")
        warnings.append(f"the field is zero ({why}): every response is exactly 0")
    n_f = max((k[0].size for k in kept_psd if k is not None), default=0)
    if keep_psd is None:
        keep_psd = kept_values <= BUFFETING_PSD_VALUES and speeds.size * n * (n_pos + 1) * n_f <= BUFFETING_PSD_VALUES
    psd_f = psd_y = psd_a = None
    if keep_psd:
        psd_f = np.full((speeds.size, n_f), np.nan)
        psd_y = np.full((speeds.size, n, n_f), np.nan)
        psd_a = np.full((speeds.size, n, n_pos, n_f), np.nan)
        for i, kept in enumerate(kept_psd):
            if kept is None:
                continue
            f, y, a = kept
            psd_f[i, :f.size] = f
            psd_y[i, :, :f.size] = y.T
            psd_a[i, :, :, :f.size] = np.moveaxis(a, 0, -1)
    mode_f = mode_d = mode_s = None
    if modes and kind == "modal":
        n_modes = max((m.f_hz.size for m in shares if m is not None), default=0)
        mode_f, mode_d = np.full((speeds.size, n_modes), np.nan), np.full((speeds.size, n_modes), np.nan)
        mode_s = np.full((speeds.size, n_modes, n, n_pos), np.nan)
        for i, m in enumerate(shares):
            if m is not None:
                mode_f[i, :m.f_hz.size], mode_d[i, :m.f_hz.size], mode_s[i, :m.f_hz.size] = \
                    m.f_hz, m.damping_ratio, m.share
    return BuffetingResponse(
        speeds_mps=speeds, f_E_hz=f_e, convection_speed_mps=v_e, force_rms_npm=f_rms, positions=names,
        position_zeta_m=zeta, y_rms_m=out["y"], alpha_rms_rad=out["alpha"], stroke_rms_m=out["stroke"],
        end_rms_m=out["ends"], floor_rms_m=out["floor"], accel_rms_mps2=out["accel"],
        a_wd_rms_mps2=out["a_wd"], wz=out["wz"], grid=kind, grid_points=points, grid_change=change,
        spectral_abscissa=abscissa, stable=stable, clearance_m=float(clearance), coherence=force.coherence,
        warnings=tuple(warnings), not_computed=tuple(skipped), stability=tuple(stability), psd_f_hz=psd_f, psd_y=psd_y,
        psd_accel=psd_a,
        a_yp95_mps2=out["a_yp95"] if en12299 else None, wz_method=wz_method, wz_resolution_hz=resolution,
        mode_f_hz=mode_f, mode_damping_ratio=mode_d, mode_share=mode_s)
