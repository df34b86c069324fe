"""Sperling's ride index Wz, from a PSD (`sperling_wz`) or a sinusoid (`sperling_wz_sinusoid`), with its
lateral frequency correction (`sperling_lateral_factor`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.special

from .._checks import increasing_grid, nonnegative_values, one_of, real_points, real_scalar
from ..errors import InputError
from .weighted_rms import integrate_weighted

__all__ = ["sperling_lateral_factor", "sperling_wz", "sperling_wz_sinusoid", "SPERLING_WZ_CONSTANT", "SPERLING_METHODS",
           "SPERLING_RESOLUTION_HZ", "SPERLING_MAX_LINES", "wz_resolution"]


SPERLING_WZ_CONSTANT = 0.896
"""Wz = 0.896 (b^3 F(f) / f)^(1/10) with b the acceleration amplitude in cm/s^2 and f in Hz."""

SPERLING_METHODS = ("classic", "spectral")
"""`sperling_wz`: Sperling's per-line tenth-power sum, or the spectral form C (int B^2 G df)^0.15."""

SPERLING_RESOLUTION_HZ = 0.2
"""Line spacing (Hz) of the classic Sperling method: 1 / 5 s, the analysis length of GB/T 5599-2019
(and of UIC 513's windows)."""

SPERLING_MAX_LINES = 10**6
"""Most lines of the classic Sperling method (`sperling_wz`): up to 200 kHz at 0.2 Hz."""


def sperling_lateral_factor(f_hz: Any) -> np.ndarray:
    """Sperling's frequency-correction factor F(f) for lateral motion.

    F = 0.8 f^2 for f < 5.4 Hz, 650 / f^2 for 5.4 <= f < 26 Hz, 1 above
    (f in Hz). Sperling gives the first branch from 0.5 Hz; below 0.5 Hz
    we continue it (our choice).

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (>= 0).

    Returns
    -------
    ndarray
        F(f), same shape as ``f_hz``.

    Examples
    --------
    >>> from trainss import sperling_lateral_factor
    >>> sperling_lateral_factor([1.0, 10.0, 30.0]).tolist()
    [0.8, 6.5, 1.0]
    """
    f = nonnegative_values("f_hz", f_hz, unit="Hz")
    low, middle = np.minimum(f, 5.4), np.clip(f, 5.4, 26.0)  # each branch on its own range: no overflow
    return np.where(f < 5.4, 0.8 * low**2, np.where(f < 26.0, 650.0 / middle**2, 1.0))


def sperling_wz_sinusoid(amplitude_mps2: Any, f_hz: Any) -> np.ndarray:
    """Sperling's classic Wz of a lateral sinusoid.

    Wz = 0.896 (b^3 F(f) / f)^(1/10), b the acceleration amplitude in cm/s^2
    (100 x ``amplitude_mps2``), F = `sperling_lateral_factor`.

    Parameters
    ----------
    amplitude_mps2 : array_like
        Acceleration amplitude (peak), m/s^2 (>= 0).
    f_hz : array_like
        Frequency, Hz (> 0); broadcast against ``amplitude_mps2``.

    Returns
    -------
    ndarray

    Examples
    --------
    >>> from trainss import sperling_wz_sinusoid
    >>> round(float(sperling_wz_sinusoid(0.5, 1.0)), 3)
    2.833
    """
    b = nonnegative_values("amplitude_mps2", amplitude_mps2, unit="m/s^2")
    f = nonnegative_values("f_hz", f_hz, unit="Hz")
    if np.any(f == 0):
        raise InputError(f"f_hz = {f_hz!r} is out of range; allowed range (0, inf) Hz")
    # in logs: (100 b)^3 overflows for b above 1e100 m/s^2 while Wz itself does not
    with np.errstate(divide="ignore"):  # b = 0: log 0 = -inf, Wz = 0
        return SPERLING_WZ_CONSTANT * np.exp(0.1 * (3 * np.log(100.0 * b) + np.log(sperling_lateral_factor(f) / f)))


def _piecewise_linear_integrals(f: np.ndarray, psd: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """int G df and int f G df from f[0] to each edge, G linear between its points and 0 outside."""
    h = np.diff(f)
    slope = np.diff(psd, axis=-1)
    power = np.concatenate([np.zeros(psd.shape[:-1] + (1,)),
                            np.cumsum(h * (psd[..., :-1] + slope / 2), axis=-1)], axis=-1)
    moment = np.concatenate([np.zeros(psd.shape[:-1] + (1,)), np.cumsum(
        h * (f[:-1] * psd[..., :-1] + (f[:-1] * slope + h * psd[..., :-1]) / 2 + h * slope / 3), axis=-1)], axis=-1)
    k = np.clip(np.searchsorted(f, edges, side="right") - 1, 0, f.size - 2)
    t = np.clip((edges - f[k]) / h[k], 0.0, 1.0)
    g0, d, fk, hk = psd[..., k], slope[..., k], f[k], h[k]
    power_at = power[..., k] + hk * (g0 * t + d * t * t / 2)
    moment_at = moment[..., k] + hk * (fk * g0 * t + (fk * d + hk * g0) * t * t / 2 + hk * d * t**3 / 3)
    return power_at, moment_at


def wz_resolution(wz_method: str, wz_resolution_hz: float | None) -> float | None:
    """The Wz line spacing a response's Wz arguments ask for.

    The one check of a response's ``wz_method`` and ``wz_resolution_hz``.

    Parameters
    ----------
    wz_method : {"classic", "spectral"}
        See `sperling_wz`'s ``method``.
    wz_resolution_hz : float or None
        Line spacing of the classic method, Hz (> 0; default
        `SPERLING_RESOLUTION_HZ`); refused with the spectral one.

    Returns
    -------
    float or None
        The classic method's spacing, Hz; None for the spectral one.

    Examples
    --------
    >>> from trainss.comfort import wz_resolution
    >>> wz_resolution("classic", None), wz_resolution("spectral", None)
    (0.2, None)
    """
    one_of("wz_method", wz_method, SPERLING_METHODS)
    if wz_method == "spectral":
        if wz_resolution_hz is not None:
            raise InputError(f"wz_resolution_hz = {wz_resolution_hz!r} is for wz_method = 'classic'")
        return None
    return (SPERLING_RESOLUTION_HZ if wz_resolution_hz is None
            else real_scalar("wz_resolution_hz", wz_resolution_hz, low=0.0, low_open=True, unit="Hz"))


def sperling_wz(f_hz: Any, psd: Any, method: str = "classic", *,
                resolution_hz: float | None = None, breaks_hz: Any = None) -> np.ndarray:
    """Sperling's Wz for lateral motion from an acceleration PSD.

    ``method="classic"`` (default) is Sperling's own combination of a
    discrete spectrum, Wz = (sum_i Wz_i^10)^(1/10), Wz_i the single-frequency
    formula (`sperling_wz_sinusoid`) of line i. The PSD becomes lines
    ``resolution_hz`` apart (default `SPERLING_RESOLUTION_HZ`, 0.2 Hz: the 5 s
    analysis length of GB/T 5599-2019): line i (i >= 1) carries the variance
    P_i of the band (i -+ 1/2) resolution_hz, so its amplitude is
    a_i = sqrt(2 P_i), and it sits at the band's power centroid (a sinusoid's
    own frequency; the band's centre for a flat spectrum). The band
    [0, resolution_hz / 2) is the DC line and is left out. G is taken as linear
    between its points. The result depends on the resolution (for a smooth
    spectrum Wz grows as resolution_hz^0.05): it is part of the method.

    ``method="spectral"`` is the spectral form Wz = C (int B(f)^2 G(f) df)^0.15,
    with B(f)^2 = (F(f) / f)^(2/3) and C = 0.896 2^0.15 100^0.3 for G in
    (m/s^2)^2/Hz: a sinusoid gives the classic formula exactly, and it
    converges as the grid is refined; several sinusoids add their powers
    (the rule of `weighted_rms_from_psd`, with its ``breaks_hz``).

    Parameters
    ----------
    f_hz : array_like, shape (n_f,)
        Increasing frequencies, Hz (>= 0).
    psd : array_like, shape (..., n_f)
        One-sided lateral acceleration PSD, (m/s^2)^2/Hz (>= 0).
    method : {"classic", "spectral"}
        Per-line tenth-power sum, or the spectral form.
    resolution_hz : float, optional
        Line spacing of the classic method, Hz (> 0; default 0.2).
    breaks_hz : array_like, optional
        Frequencies where G may have a kink or a step, Hz (the spectral
        form's integral spans none with a parabola; the classic method takes
        G linear between its points and needs none).

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import sperling_wz, sperling_wz_sinusoid
    >>> f = np.linspace(0.5, 5.0, 45001)          # 0.2 m/s^2 at 1 Hz and at 4 Hz, narrow bands
    >>> psd = sum(0.02 * np.exp(-0.5 * ((f - f0) / 1e-3) ** 2) / (1e-3 * np.sqrt(2 * np.pi)) for f0 in (1.0, 4.0))
    >>> round(float(sperling_wz(f, psd)), 3), round(float(sperling_wz(f, psd, "spectral")), 3)
    (2.528, 2.6)
    >>> round(float((sperling_wz_sinusoid(0.2, 1.0) ** 10 + sperling_wz_sinusoid(0.2, 4.0) ** 10) ** 0.1), 3)
    2.528
    """
    one_of("method", method, SPERLING_METHODS)
    f = increasing_grid("f_hz", f_hz, low=0.0, unit="Hz", min_size=2)
    psd = nonnegative_values("psd", psd, unit="(m/s^2)^2/Hz")
    if psd.shape[-1:] != f.shape:
        raise InputError(f"psd has shape {psd.shape}; expected (..., {f.size}) like f_hz")
    if method == "spectral":
        if resolution_hz is not None:
            raise InputError(f"resolution_hz = {resolution_hz!r} is for method = 'classic'; the spectral form "
                             "integrates the PSD on its own grid")
        constant = SPERLING_WZ_CONSTANT * 2.0**0.15 * 100.0**0.3

        def weight(x: np.ndarray) -> np.ndarray:
            safe = np.where(x > 0, x, 1.0)
            return np.where(x > 0, (sperling_lateral_factor(x) / safe) ** (2.0 / 3.0), 0.0)

        return constant * integrate_weighted(f, psd, weight, breaks_hz) ** 0.15
    if breaks_hz is not None:
        real_points("breaks_hz", breaks_hz, low=0.0, unit="Hz", min_size=0)
    step = SPERLING_RESOLUTION_HZ if resolution_hz is None else real_scalar(
        "resolution_hz", resolution_hz, low=0.0, low_open=True, unit="Hz")
    n_lines = int(math.ceil(f[-1] / step + 0.5))
    if n_lines > SPERLING_MAX_LINES:
        raise InputError(f"resolution_hz = {step!r} Hz splits 0-{f[-1]:g} Hz into {n_lines} lines; allowed at most "
                         f"{SPERLING_MAX_LINES:.0e} (a coarser resolution)")
    power, moment = _piecewise_linear_integrals(f, psd, (np.arange(n_lines + 1) + 0.5) * step)
    band, first = np.maximum(np.diff(power, axis=-1), 0.0), np.diff(moment, axis=-1)
    filled = band > 0
    centroid = np.where(filled, first / np.where(filled, band, 1.0), 1.0)
    centroid = np.clip(centroid, step * (np.arange(1, n_lines + 1) - 0.5), step * (np.arange(1, n_lines + 1) + 0.5))
    # sum_i Wz_i^10 = 0.896^10 1e6 sum_i (2 P_i)^1.5 F(f_i) / f_i, summed in logs (P_i up to 1e60)
    with np.errstate(divide="ignore"):
        logs = np.where(filled, 1.5 * np.log(2 * np.where(filled, band, 1.0))
                        + np.log(sperling_lateral_factor(centroid) / centroid), -np.inf)
    total = scipy.special.logsumexp(logs, axis=-1)
    return SPERLING_WZ_CONSTANT * np.exp(0.1 * (math.log(1e6) + total))
