"""EN 12299's lateral comfort a_YP95, from a record (`en12299_lateral_comfort`) or from a PSD
(`en12299_lateral_comfort_from_psd`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.stats

from .._checks import equally_spaced_times, increasing_grid, nonnegative_values, real_scalar
from .._threads import one_blas_thread
from ..errors import InputError
from .weighted_rms import apply_weighting, sample_rms
from .weightings import siso, weighting_gain

__all__ = ["LateralComfort", "en12299_lateral_comfort", "EN12299_WINDOW_S", "SpectralLateralComfort",
           "en12299_lateral_comfort_from_psd"]


EN12299_WINDOW_S = 5.0
"""EN 12299's RMS window for the mean comfort index, s."""

_TAIL_FRACTION = 1e-9       # weighted variance left above the window sampling's top frequency
_OVERSAMPLING = 2.0         # window samples per period of that top frequency (4: a_p95 changes by 1e-6)
_MAX_WINDOW_SAMPLES = 4096
_MAX_TAIL = 1e-4            # largest fraction of the weighted variance above the sampled band (a constant)
_TALBOT_NODES = 32          # Abate-Valko fixed Talbot: CDF error <= 1e-12 on chi-square checks, k <= 50
_TALBOT_MAX_SPREAD = 30.0   # sum (lambda / max)^2 up to which the Talbot inversion is used


@dataclass(frozen=True)
class LateralComfort:
    """EN 12299's lateral comfort component from a time series.

    ``window_rms_mps2`` (..., n_windows) holds the RMS of the W_d-weighted
    lateral acceleration over consecutive ``window_s`` windows (5 s);
    ``a_p95_mps2`` (...) is their ``percentile``-th percentile (95),
    a_YP95 of EN 12299. ``window_end_s`` gives each window's end time.

    Attributes
    ----------
    window_s : float
        Length of each RMS window, s.
    percentile : float
        The percentile of the window RMS values that is reported, %.
    window_end_s : ndarray
        End time of each window, s.
    window_rms_mps2 : ndarray
        RMS of the W_d-weighted lateral acceleration in each window, m/s^2.
    a_p95_mps2 : ndarray
        The ``percentile``-th percentile of ``window_rms_mps2``, m/s^2.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import en12299_lateral_comfort
    >>> t = np.arange(0.0, 300.0, 0.01)
    >>> c = en12299_lateral_comfort(0.1 * np.sin(2 * np.pi * 1.0 * t), t)
    >>> c.window_rms_mps2.shape, round(float(c.a_p95_mps2), 4)    # 0.1 * 1.011 / sqrt(2)
    ((60,), 0.0715)
    """

    window_s: float
    percentile: float
    window_end_s: np.ndarray
    window_rms_mps2: np.ndarray
    a_p95_mps2: np.ndarray

    @property
    def n_mv_lateral(self) -> np.ndarray:
        """6 a_YP95: EN 12299's N_MV when only lateral motion is present.

        N_MV = 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2) (W_d on x and y, W_b
        on z); 1 to 2 "comfortable", 2 to 4 "medium", above 4 "uncomfortable".

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import en12299_lateral_comfort
        >>> t = np.arange(0.0, 60.0, 0.01)
        >>> round(float(en12299_lateral_comfort(0.1 * np.sin(2 * np.pi * t), t).n_mv_lateral), 2)
        0.43
        """
        return 6.0 * self.a_p95_mps2


def en12299_lateral_comfort(accel: Any, timepts: Any, *, window_s: float = EN12299_WINDOW_S,
                            percentile: float = 95.0, weighting: control.LTI | None = None,
                            settle_s: float = 0.0, method: str = "fft", periodic: bool = False) -> LateralComfort:
    """a_YP95: 95th percentile of 5 s RMS of W_d-weighted a_y.

    The lateral floor acceleration is weighted with W_d in the time domain
    (`apply_weighting`, filter started at ``timepts[0]``), cut into
    consecutive non-overlapping windows of ``window_s`` (a trailing partial
    window is dropped), the RMS taken in each, and the percentile taken over
    the windows (linear interpolation between order statistics). EN 12299's
    mean comfort method uses 60 windows (5 minutes).

    Parameters
    ----------
    accel : array_like, shape (..., n_t)
        Lateral acceleration, m/s^2, time along the last axis.
    timepts : array_like, shape (n_t,)
        Equally spaced, increasing times, s.
    window_s : float
        Window length, s (> 0; at least one window must fit).
    percentile : float
        Percentile of the window RMS values, [0, 100].
    weighting : control.LTI, optional
        Continuous SISO weighting (default `wd_weighting`).
    settle_s : float
        The windows start this long after ``timepts[0]`` (>= 0), while the
        filter, started from rest, settles.
    method : {"fft", "bilinear"}
        How the weighting is applied (`apply_weighting`).
    periodic : bool
        The record is one period of a periodic signal: weighted as its
        periodic steady state (`apply_weighting`), no settling needed.

    Returns
    -------
    LateralComfort

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import en12299_lateral_comfort
    >>> t = np.arange(0.0, 30.0, 0.01)
    >>> en12299_lateral_comfort(np.zeros(t.size), t).window_rms_mps2.tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    timepts, dt = equally_spaced_times("timepts", timepts)
    settle_s = real_scalar("settle_s", settle_s, low=0.0, high=float(timepts[-1] - timepts[0]), high_open=True,
                           unit="s")
    first = int(round(settle_s / dt))
    duration = float(timepts[-1] - timepts[0]) + dt - first * dt
    window_s = real_scalar("window_s", window_s, low=0.0, low_open=True, unit="s")
    if window_s > duration * (1 + 1e-12):
        raise InputError(f"window_s = {window_s!r} is out of range; allowed range (0, {duration:g}] s "
                         "(the record's length)")
    percentile = real_scalar("percentile", percentile, low=0.0, high=100.0)
    per_window = max(1, int(round(window_s / dt)))
    weighted = apply_weighting(accel, timepts, weighting, method=method, periodic=periodic)[..., first:]
    n_windows = weighted.shape[-1] // per_window
    blocks = weighted[..., :n_windows * per_window].reshape(weighted.shape[:-1] + (n_windows, per_window))
    window_rms = sample_rms(blocks)
    ends = timepts[first] + dt * per_window * np.arange(1, n_windows + 1)
    return LateralComfort(window_s=per_window * dt, percentile=percentile, window_end_s=ends,
                          window_rms_mps2=window_rms,
                          a_p95_mps2=np.percentile(window_rms, percentile, axis=-1))


# ---- a_YP95 from a spectrum --------------------------------------------------------------------
def _phase_moments(theta: np.ndarray, rotated: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """int_0^1 e^{i theta t} dt and int_0^1 t e^{i theta t} dt, given e^{i theta}
    (power series for |theta| < 1/2, where the closed forms lose digits)."""
    small = np.abs(theta) < 0.5
    safe = 1j * np.where(small, 1.0, theta)
    zeroth, first = (rotated - 1) / safe, rotated / safe - (rotated - 1) / (safe * safe)
    x = 1j * theta[small]
    term, series0, series1 = np.ones_like(x), np.zeros_like(x), np.zeros_like(x)
    for n in range(14):                          # term = x^n / n!
        series0 += term / (n + 1)
        series1 += term / (n + 2)
        term = term * x / (n + 1)
    zeroth[small], first[small] = series0, series1
    return zeroth, first


def _covariance(f: np.ndarray, psd: np.ndarray, dt: float, n_lags: int) -> np.ndarray:
    """R(m dt) = int G(f) cos(2 pi f m dt) df, m = 0..n_lags-1, G linear between its points: (..., n_lags).

    Each interval's integral is in closed form (a Filon rule), so the lags may be long beside
    the grid's steps; the phases e^{i 2 pi f m dt} are powers, one product per lag."""
    h = np.diff(f)
    start_phase, step_phase = np.exp(2j * np.pi * dt * f[:-1]), np.exp(2j * np.pi * dt * h)
    phase, rotated = np.ones(h.size, dtype=complex), np.ones(h.size, dtype=complex)
    left_psd, right_psd = psd[..., :-1], psd[..., 1:]
    out = np.empty(psd.shape[:-1] + (n_lags,))
    for m in range(n_lags):
        zeroth, first = _phase_moments(2 * np.pi * dt * m * h, rotated)
        weighted = phase * h
        # hat functions of the interval's two points
        out[..., m] = left_psd @ (weighted * (zeroth - first)).real + right_psd @ (weighted * first).real
        phase, rotated = phase * start_phase, rotated * step_phase
    return out


def _laplace_cdf(scaled: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CDF and density at x of Q = sum_j lambda_j Z_j^2 (rows of ``scaled``, max lambda = 1).

    The inverse Laplace transforms of prod (1 + 2 lambda s)^(-1/2) / s and of the product
    itself, along Abate and Valko's fixed Talbot contour (the branch points lie on the
    negative real axis)."""
    k = np.arange(1, _TALBOT_NODES)
    angle = k * np.pi / _TALBOT_NODES
    cot = 1 / np.tan(angle)
    r = 2 * _TALBOT_NODES / (5 * x[:, None])                             # (B, 1)
    s = np.concatenate([r, r * angle * (cot + 1j)], axis=1)              # (B, M): theta = 0 first
    slope = np.concatenate([[0.0], angle + (angle * cot - 1) * cot])
    log_mgf = -0.5 * np.log1p(2 * scaled[:, None, :] * s[..., None]).sum(axis=-1)
    terms = np.exp(x[:, None] * s + log_mgf) * (1 + 1j * slope)
    terms[:, 0] *= 0.5
    scale = r[:, 0] / _TALBOT_NODES
    return scale * (terms / s).real.sum(axis=1), scale * terms.real.sum(axis=1)


def _saddlepoint_cdf(scaled: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CDF (Lugannani-Rice with Daniels' second-order terms) and saddlepoint density at x of
    Q = sum_j lambda_j Z_j^2 (rows of ``scaled``, max lambda = 1), for many comparable terms.

    K(s) = -1/2 sum log(1 - 2 lambda s), K'(s) = x solved by Newton's method kept inside a
    bracket; within 0.01 of a standard deviation of the mean, where the saddlepoint terms
    cancel, the Edgeworth series of the same cumulants takes over."""

    def cumulant(order: int, s: np.ndarray) -> np.ndarray:     # K^(order)(s), order >= 1
        ratio = 2 * scaled / (1 - 2 * scaled * s[:, None])
        return 0.5 * math.factorial(order - 1) * (ratio**order).sum(axis=1)

    low, high = np.full(x.shape, -1.0), np.full(x.shape, 0.5)
    for _ in range(1100):                        # K'(s) -> 0 as s -> -inf: find K'(low) < x
        above = cumulant(1, low) > x
        if not above.any():
            break
        low = np.where(above, 2 * low, low)
    s = np.zeros(x.shape)
    for _ in range(200):
        gap = cumulant(1, s) - x
        low, high = np.where(gap < 0, s, low), np.where(gap > 0, s, high)
        step = s - gap / cumulant(2, s)
        inside = (step > low) & (step < high)
        new = np.where(inside, step, (low + high) / 2)
        if np.all(np.abs(new - s) <= 1e-15 * (1 + np.abs(s))):
            s = new
            break
        s = new
    log_mgf = -0.5 * np.log1p(-2 * scaled * s[:, None]).sum(axis=1)
    k2, k3, k4 = (cumulant(order, s) for order in (2, 3, 4))
    w = np.sign(s) * np.sqrt(np.maximum(2 * (s * x - log_mgf), 0.0))
    u = s * np.sqrt(k2)
    skew, kurt = k3 / k2**1.5, k4 / k2**2
    normal = scipy.stats.norm
    near = np.abs(w) < 1e-2
    w_safe, u_safe = np.where(near, 1.0, w), np.where(near, 1.0, u)
    saddle = (normal.cdf(w) + normal.pdf(w) * (1 / w_safe - 1 / u_safe)
              - normal.pdf(w) * ((kurt / 8 - 5 * skew**2 / 24) / u_safe - skew / (2 * u_safe**2) - 1 / u_safe**3
                                 + 1 / w_safe**3))
    mean_s = np.zeros(x.shape)
    c1, c2, c3, c4 = (cumulant(order, mean_s) for order in (1, 2, 3, 4))
    z = (x - c1) / np.sqrt(c2)
    g3, g4 = c3 / c2**1.5, c4 / c2**2
    edgeworth = normal.cdf(z) - normal.pdf(z) * (g3 / 6 * (z * z - 1) + g4 / 24 * (z**3 - 3 * z)
                                                  + g3 * g3 / 72 * (z**5 - 10 * z**3 + 15 * z))
    density = np.exp(log_mgf - s * x) / np.sqrt(2 * np.pi * k2)
    return np.where(near, edgeworth, saddle), density


def _quadratic_form_quantile(eigenvalues: np.ndarray, p: float) -> np.ndarray:
    """The p-quantile of sum_j lambda_j Z_j^2 (Z_j independent standard normal), per row.

    Newton's method on the CDF, started from the scaled chi-square with the same mean and
    variance. The CDF is the exact inverse Laplace transform (`_laplace_cdf`) while
    sum (lambda / max lambda)^2 <= 30; above, where many comparable terms make the transform
    too steep for double precision on the Talbot contour and the distribution is close to
    normal, the second-order saddlepoint approximation (`_saddlepoint_cdf`)."""
    top = eigenvalues.max(axis=1)
    out = np.zeros(top.shape)
    rows = top > 0
    if not np.any(rows):
        return out
    scaled = eigenvalues[rows] / top[rows, None]
    mean, second = scaled.sum(axis=1), (scaled * scaled).sum(axis=1)
    start = second / mean * scipy.stats.chi2.ppf(p, mean * mean / second)
    for method, chosen in ((_laplace_cdf, second <= _TALBOT_MAX_SPREAD),
                           (_saddlepoint_cdf, second > _TALBOT_MAX_SPREAD)):
        if not chosen.any():
            continue
        x, block = start[chosen], scaled[chosen]
        low, high = np.zeros(x.shape), np.full(x.shape, np.inf)
        for _ in range(200):
            cdf, density = method(block, x)
            above = cdf > p                         # keep a bracket: bisect where Newton leaves it
            high, low = np.where(above, np.minimum(high, x), high), np.where(above, low, np.maximum(low, x))
            with np.errstate(divide="ignore", invalid="ignore"):
                newton = x - (cdf - p) / density
            inside = np.isfinite(newton) & (newton > low) & (newton < high)
            new = np.where(inside, newton, np.where(np.isfinite(high), (low + high) / 2, 2 * x))
            done = np.all(np.abs(new - x) <= 1e-12 * x)
            x = new
            if done:
                break
        start[chosen] = x
    out[rows] = start * top[rows]
    return out


@dataclass(frozen=True)
class SpectralLateralComfort:
    """EN 12299's lateral comfort of a stationary Gaussian process.

    ``a_p95_mps2`` is the ``percentile``-th percentile of the distribution of
    the RMS over a window of ``window_s`` of the W_d-weighted lateral
    acceleration, a_YP95 of EN 12299 in its limit of many windows;
    ``rms_mps2`` is the weighted RMS itself. A window's mean square is
    sum_j lambda_j Z_j^2 with lambda_j the eigenvalues of the weighted
    covariance over the window, sampled at ``sample_step_s``
    (docs/comfort.md).

    Attributes
    ----------
    window_s : float
        Length of the RMS window, s.
    percentile : float
        The percentile of the window RMS values that is reported, %.
    sample_step_s : float
        Time step of the window's covariance matrix, s.
    rms_mps2 : ndarray
        W_d-weighted RMS of the process, m/s^2.
    a_p95_mps2 : ndarray
        The ``percentile``-th percentile of the window RMS, m/s^2.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import en12299_lateral_comfort_from_psd
    >>> f = np.linspace(0.5, 3.0, 501)
    >>> c = en12299_lateral_comfort_from_psd(f, np.full(f.size, 0.01))
    >>> bool(c.a_p95_mps2 > c.rms_mps2), round(float(c.n_mv_lateral / c.a_p95_mps2), 1)
    (True, 6.0)
    """

    window_s: float
    percentile: float
    sample_step_s: float
    rms_mps2: np.ndarray
    a_p95_mps2: np.ndarray

    @property
    def n_mv_lateral(self) -> np.ndarray:
        """6 a_YP95: N_MV's lateral term (N_MV of lateral motion alone).

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import en12299_lateral_comfort_from_psd
        >>> f = np.linspace(0.5, 3.0, 501)
        >>> round(float(en12299_lateral_comfort_from_psd(f, np.full(f.size, 0.01)).n_mv_lateral), 2)
        1.05
        """
        return 6.0 * self.a_p95_mps2


@one_blas_thread   # many small symmetric eigenproblems: BLAS threads would only spin (trainss._threads)
def en12299_lateral_comfort_from_psd(f_hz: Any, psd: Any, *, window_s: float = EN12299_WINDOW_S,
                                     percentile: float = 95.0,
                                     weighting: control.LTI | None = None) -> SpectralLateralComfort:
    """a_YP95 of a stationary Gaussian acceleration from its PSD.

    The window's mean square of the weighted acceleration x is a quadratic
    form of Gaussian variables, (1/n) x^T x with x ~ N(0, R) sampled n times
    over the window: its distribution is that of sum_j lambda_j Z_j^2 with
    lambda_j the eigenvalues of R / n (Imhof 1961). R(tau) = int |W|^2 G
    cos(2 pi f tau) df is integrated in closed form for G linear between the
    grid's points; the step samples the weighted spectrum twice per period
    of the frequency below which all but 1e-9 of its variance lies (at most
    4096 samples a window; a remainder above, up to 1e-4 of the variance, is
    added to every window's mean square as a constant). The CDF of the quadratic form is the inverse
    Laplace transform of prod (1 + 2 lambda s)^(-1/2) / s (fixed Talbot
    contour, exact to ~1e-13), and its percentile is found by Newton's method.

    Parameters
    ----------
    f_hz : array_like, shape (n_f,)
        Increasing frequencies, Hz (>= 0), resolving every peak of the PSD.
    psd : array_like, shape (..., n_f)
        One-sided lateral acceleration PSD, (m/s^2)^2/Hz (>= 0).
    window_s : float
        RMS window, s (> 0; EN 12299: 5).
    percentile : float
        Percentile of the window RMS values, [0.1, 99.9] (EN 12299: 95, and
        50 for some of its indices).
    weighting : control.LTI, optional
        Continuous SISO weighting (default `wd_weighting`).

    Returns
    -------
    SpectralLateralComfort
        Arrays of shape (...).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import en12299_lateral_comfort_from_psd
    >>> f = np.linspace(0.99, 1.01, 201)           # a band much narrower than 1 / 5 s
    >>> c = en12299_lateral_comfort_from_psd(f, np.full(f.size, 50.0), weighting=control.tf(1, 1))
    >>> round(float(c.a_p95_mps2 / c.rms_mps2), 2)  # sqrt(ln 20) = 1.73 for a mean square ~ Exp(1)
    1.73
    """
    f = increasing_grid("f_hz", f_hz, low=0.0, unit="Hz", min_size=2)
    psd = nonnegative_values("psd", psd, unit="(m/s^2)^2/Hz")
    if psd.shape[-1:] != f.shape:
        raise InputError(f"psd has shape {psd.shape}; expected (..., {f.size}) like f_hz")
    window_s = real_scalar("window_s", window_s, low=0.0, low_open=True, unit="s")
    percentile = real_scalar("percentile", percentile, low=0.1, high=99.9)
    weighted = weighting_gain(f, siso(weighting)) ** 2 * psd
    flat = weighted.reshape(-1, f.size)
    step = np.diff(f)
    cumulative = np.concatenate([np.zeros((flat.shape[0], 1)),
                                 np.cumsum(0.5 * (flat[:, 1:] + flat[:, :-1]) * step, axis=1)], axis=1)
    total = cumulative[:, -1]
    # the window is sampled up to the frequency below which all but 1e-9 of every spectrum's variance lies (at
    # most 4096 samples); the rest, up to 1e-4 of it, is a constant of every window's mean square: its own
    # fluctuation over 5 s is of the order of its square
    below = cumulative >= (1 - _TAIL_FRACTION) * total[:, None]
    reach = np.where(total > 0, f[np.argmax(below, axis=1)], 0.0).max(initial=0.0)
    top = min(reach, _MAX_WINDOW_SAMPLES / (_OVERSAMPLING * window_s))
    kept = f < top
    f_low = np.append(f[kept], top)
    flat_low = np.concatenate([flat[:, kept], np.array([np.interp(top, f, row) for row in flat])[:, None]], axis=1)
    low_total = np.array([np.interp(top, f, row) for row in cumulative])
    tail = np.maximum(total - low_total, 0.0)
    if np.any(tail > _MAX_TAIL * total):
        worst = float(np.max(tail / np.where(total > 0, total, 1.0)))
        raise InputError(f"window_s = {window_s!r} s: sampling it {_MAX_WINDOW_SAMPLES} times reaches {top:.3g} Hz, "
                         f"above which {worst:.2g} of the weighted variance lies; allowed at most {_MAX_TAIL:g} "
                         "(a shorter window, or a spectrum cut at lower frequencies)")
    n = 2 * int(max(16.0, _OVERSAMPLING * top * window_s) // 2 + 1)
    dt = window_s / n
    covariance = _covariance(f_low, flat_low, dt, n) / n if f_low.size > 1 else np.zeros((flat.shape[0], n))
    # a symmetric Toeplitz matrix is centrosymmetric: its eigenvalues are those of A + J C and A - J C,
    # A its leading half and J C the Hankel matrix r[n - 1 - i - j] (Cantoni and Butler, 1976)
    half = n // 2
    i, j = np.indices((half, half))
    quantiles = np.zeros(flat.shape[0])
    batch = max(1, 2**22 // (half * half))
    for start in range(0, flat.shape[0], batch):
        rows = covariance[start:start + batch]
        leading, hankel = rows[:, np.abs(i - j)], rows[:, n - 1 - i - j]
        eigenvalues = np.concatenate([np.linalg.eigvalsh(leading + hankel), np.linalg.eigvalsh(leading - hankel)],
                                     axis=1)
        quantiles[start:start + batch] = _quadratic_form_quantile(np.maximum(eigenvalues, 0.0), percentile / 100)
    quantiles += tail
    shape = psd.shape[:-1]
    return SpectralLateralComfort(window_s=window_s, percentile=percentile, sample_step_s=dt,
                                  rms_mps2=np.sqrt(np.maximum(total, 0.0)).reshape(shape),
                                  a_p95_mps2=np.sqrt(quantiles).reshape(shape))
