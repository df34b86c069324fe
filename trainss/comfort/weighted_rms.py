"""Weighted accelerations: a record filtered by a weighting (`apply_weighting`) and the weighted RMS
from a PSD or a record (`weighted_rms_from_psd`, `weighted_rms_from_signal`)."""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np
import scipy.fft
import scipy.signal

from .._checks import (
    equally_spaced_times,
    finite_values,
    increasing_grid,
    nonnegative_values,
    one_of,
    real_points,
    real_scalar,
)
from .._integrals import integrate
from ..errors import InputError, InputTypeError
from .weightings import siso, weighting_gain, weighting_response

__all__ = ["WEIGHTING_METHODS", "apply_weighting", "weighted_rms_from_psd", "weighted_rms_from_signal"]


WEIGHTING_METHODS = ("fft", "bilinear")
"""How `apply_weighting` filters a record: the exact frequency response on the FFT grid, or the
bilinear (Tustin) IIR filter."""

_FFT_SETTLING = 37.0        # e^-37 = 1e-16: the zero padding outlasts the slowest pole's decay
_MAX_FFT_SAMPLES = 10**8


def sample_rms(samples: np.ndarray) -> np.ndarray:
    """sqrt(mean(x^2)) over the last axis, on the samples scaled by their largest (1e308 cannot overflow)."""
    peak = np.abs(samples).max(axis=-1, initial=0.0)
    unit = np.where(peak > 0, peak, 1.0)
    return peak * np.sqrt(np.mean((samples / unit[..., None]) ** 2, axis=-1))


# the bilinear transform resolves a pole or zero s of the weighting only for |s| dt above this
# (z = 1 + s dt to rounding: the pole's place is then known to 2e-6 relative)
_SMALLEST_CORNER_STEP = 1e-10


def apply_weighting(signal: Any, timepts: Any, weighting: control.LTI | None = None, *,
                    method: str = "fft", periodic: bool = False) -> np.ndarray:
    """Filter acceleration time series through a weighting, from rest.

    ``method="fft"`` (default) multiplies the record's discrete Fourier
    transform by the weighting's exact frequency response W(2 pi i f_k) on
    its own grid f_k = k / (L dt) up to the Nyquist frequency, after zero
    padding the record by the time the slowest pole takes to decay by e^-37
    (so the result is the linear, not circular, convolution: the filter from
    rest, band-limited to the Nyquist frequency); the gain is exact on the FFT
    grid and between its points to the decay of the padded impulse response
    (within 1.1e-9 from 0.4 to 20 Hz at 100 samples/s, docs/comfort.md).
    ``periodic=True`` takes the record as one period of a periodic signal
    (no padding: the periodic steady state). ``method="bilinear"`` is the
    causal IIR filter of the bilinear (Tustin) transform, as second-order
    sections; its frequency map f_a = tan(pi f dt) / (pi dt) gives -2.2 % at
    8 Hz and 100 samples/s.

    Parameters
    ----------
    signal : array_like, shape (..., n_t)
        Acceleration samples (m/s^2), time along the last axis.
    timepts : array_like, shape (n_t,)
        Equally spaced, increasing times, s.
    weighting : control.LTI, optional
        Continuous SISO weighting (default `wd_weighting`); stable (every
        pole with Re s < 0) for ``"fft"``.
    method : {"fft", "bilinear"}
        Frequency-domain (exact) or bilinear IIR filtering.
    periodic : bool
        The record is one period of a periodic signal (``"fft"`` only).

    Returns
    -------
    ndarray, shape (..., n_t)
        Weighted acceleration, m/s^2.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import apply_weighting
    >>> t = np.arange(0.0, 60.0, 0.01)
    >>> aw = apply_weighting(np.sin(2 * np.pi * 8.0 * t), t)
    >>> round(float(np.sqrt(2 * np.mean(aw[t > 30] ** 2))), 4)   # |W_d(8 Hz)| = 0.2530
    0.253
    """
    timepts, dt = equally_spaced_times("timepts", timepts)
    signal = finite_values("signal", signal, unit="m/s^2")
    if signal.shape[-1:] != timepts.shape:
        raise InputError(f"signal has shape {signal.shape}; expected (..., {timepts.size}) like timepts")
    one_of("method", method, WEIGHTING_METHODS)
    if not isinstance(periodic, (bool, np.bool_)):
        raise InputTypeError(f"periodic = {periodic!r:.60} is not True or False")
    if periodic and method != "fft":
        raise InputError(f"periodic = True is for method = 'fft'; method = {method!r} filters causally from rest")
    system = control.tf(siso(weighting))
    num, den = np.asarray(system.num[0][0], dtype=float), np.asarray(system.den[0][0], dtype=float)
    zeros, poles = np.roots(num), np.roots(den)
    # the filters are linear: run on the signal scaled to unit size, so that no intermediate overflows
    size = float(np.abs(signal).max(initial=0.0))
    if method == "bilinear":
        corners = np.abs(np.concatenate([zeros, poles]))
        corners = corners[corners > 0]
        if corners.size and float(corners.min()) * dt < _SMALLEST_CORNER_STEP:
            # the bilinear map puts a pole s at z = (1 + s dt/2) / (1 - s dt/2): when |s| dt is near
            # eps, z rounds to 1 and the filter is lost (dt = 1e-300 gave NaN)
            slowest = float(corners.min())
            raise InputError(f"timepts has step dt = {dt:g} s, too small for the weighting: its slowest pole or zero "
                             f"(|s| = {slowest:.3g} rad/s) is resolved by the bilinear transform only for |s| dt >= "
                             f"{_SMALLEST_CORNER_STEP:g}; allowed: dt >= {_SMALLEST_CORNER_STEP / slowest:.1g} s")
        z, p, k = scipy.signal.bilinear_zpk(zeros, poles, num[0] / den[0], 1.0 / dt)
        # scipy-stubs types zpk2sos's z and p as real arrays; SciPy takes (and pairs) complex zeros and poles
        sections = scipy.signal.zpk2sos(z, p, float(k))  # type: ignore[arg-type]
        if size == 0:
            return np.zeros_like(signal, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):
            weighted = scipy.signal.sosfilt(sections, signal / size, axis=-1) * size
    else:
        if np.any(poles.real >= 0):
            raise InputError(f"the weighting has a pole at s = {complex(poles[np.argmax(poles.real)]):.4g} "
                             "(Re s >= 0); method = 'fft' needs a stable weighting, whose impulse response decays")
        n = timepts.size
        if periodic:
            length = n
        else:
            slowest = float(np.min(-poles.real)) if poles.size else math.inf
            pad = 0 if math.isinf(slowest) else math.ceil(_FFT_SETTLING / (slowest * dt))
            if n + pad > _MAX_FFT_SAMPLES:
                raise InputError(f"the weighting's slowest pole decays at {slowest:.3g} 1/s: filtering from rest at "
                                 f"dt = {dt:g} s pads the record with {pad:.3g} samples, allowed at most "
                                 f"{_MAX_FFT_SAMPLES} in all; use method = 'bilinear' or a longer time step")
            length = scipy.fft.next_fast_len(n + int(pad), real=True)
        if size == 0:
            return np.zeros_like(signal, dtype=float)
        response = weighting_response(np.fft.rfftfreq(length, dt), system)
        with np.errstate(over="ignore", invalid="ignore"):
            spectrum = scipy.fft.rfft(signal / size, n=length, axis=-1) * response
            weighted = scipy.fft.irfft(spectrum, n=length, axis=-1)[..., :n] * size
    if not np.all(np.isfinite(weighted)):
        raise InputError(f"signal reaches {size:.3g} m/s^2: the weighted signal exceeds the floating-point range; "
                         "allowed: accelerations whose weighted values stay below 1.8e308 m/s^2")
    return weighted


def integrate_weighted(f_hz: Any, psd: Any, gain_squared, breaks_hz: Any) -> np.ndarray:
    """int gain_squared(f) psd(f) df on the (non-uniform) grid by `trainss._integrals.integrate`
    (weights >= 0: Simpson's rule on near-even pairs of steps that span no break, trapezoids elsewhere)."""
    f = increasing_grid("f_hz", f_hz, low=0.0, unit="Hz", min_size=2)
    psd = nonnegative_values("psd", psd, unit="(m/s^2)^2/Hz")
    if psd.shape[-1:] != f.shape:
        raise InputError(f"psd has shape {psd.shape}; expected (..., {f.size}) like f_hz")
    breaks = () if breaks_hz is None else real_points("breaks_hz", breaks_hz, low=0.0, unit="Hz", min_size=0)
    return integrate(gain_squared(f) * psd, f, breaks)


def weighted_rms_from_psd(f_hz: Any, psd: Any, weighting: control.LTI | None = None, *,
                          breaks_hz: Any = None) -> np.ndarray:
    """Weighted RMS a_w = sqrt(int |W|^2 G df) from a one-sided PSD.

    The integral is Simpson's rule on each pair of near-equal steps of the
    given (possibly non-uniform) grid and the trapezoidal rule on the other
    steps, so that every weight is >= 0 (Simpson's rule on very uneven steps
    is not); the grid must resolve every peak of G (`trainss.buffeting`
    builds such grids). Where G has a kink or a step (a tabulated
    spectrum's knots, ``breaks_hz``) no Simpson pair spans it.

    Parameters
    ----------
    f_hz : array_like, shape (n_f,)
        Increasing frequencies, Hz (>= 0).
    psd : array_like, shape (..., n_f)
        One-sided acceleration PSD G(f), (m/s^2)^2/Hz (>= 0), so that
        int_0^inf G df is the variance.
    weighting : control.LTI, optional
        Continuous SISO weighting (default `wd_weighting`).
    breaks_hz : array_like, optional
        Frequencies where G may have a kink or a step, Hz (>= 0).

    Returns
    -------
    ndarray, shape (...)
        a_w, m/s^2.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import weighted_rms_from_psd
    >>> f = np.linspace(1.0, 3.0, 2001)
    >>> psd = np.full_like(f, 0.5)          # 1 (m/s^2)^2 between 1 and 3 Hz
    >>> round(float(weighted_rms_from_psd(f, psd)), 3)
    0.882
    >>> f, step = [0.5, 1.0, 1.000001, 3.0], [0.0, 0.0, 0.5, 0.5]   # 0.5 (m/s^2)^2/Hz from 1 Hz: uneven steps
    >>> round(float(weighted_rms_from_psd(f, step, control.tf(1, 1))), 6)
    1.0
    """
    system = siso(weighting)
    return np.sqrt(integrate_weighted(f_hz, psd, lambda f: weighting_gain(f, system) ** 2, breaks_hz))


def weighted_rms_from_signal(signal: Any, timepts: Any, weighting: control.LTI | None = None,
                             *, settle_s: float = 0.0, method: str = "fft") -> np.ndarray:
    """Weighted RMS of acceleration time series (`apply_weighting`).

    Parameters
    ----------
    signal : array_like, shape (..., n_t)
        Acceleration samples, m/s^2, time along the last axis.
    timepts : array_like, shape (n_t,)
        Equally spaced, increasing times, s.
    weighting : control.LTI, optional
        Continuous SISO weighting (default `wd_weighting`).
    settle_s : float
        Time (s) after ``timepts[0]`` left out of the mean, while the filter,
        started from rest, settles (>= 0, shorter than the record).
    method : {"fft", "bilinear"}
        How the weighting is applied (`apply_weighting`).

    Returns
    -------
    ndarray, shape (...)
        sqrt(mean(a_w^2)) over the kept samples, m/s^2.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import weighted_rms_from_signal
    >>> t = np.arange(0.0, 100.0, 0.005)
    >>> rms = weighted_rms_from_signal(np.sin(2 * np.pi * 2.0 * t), t, settle_s=10.0)
    >>> round(float(rms), 3)      # 0.890 / sqrt(2)
    0.629
    """
    timepts, _ = equally_spaced_times("timepts", timepts)
    real_scalar("settle_s", settle_s, low=0.0, high=float(timepts[-1] - timepts[0]), high_open=True,
                unit="s")
    weighted = apply_weighting(signal, timepts, weighting, method=method)
    kept = timepts >= timepts[0] + settle_s
    return sample_rms(weighted[..., kept])
