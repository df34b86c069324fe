"""Ride comfort: ISO 2631-1 frequency weightings, weighted RMS, EN 12299, Sperling's Wz.

- `frequency_weighting` builds any ISO 2631-1 (Annex A) weighting as a
  `control.TransferFunction` from its band-limiting, a-v transition and
  upward-step parameters; `wd_weighting` is W_d, the weighting of horizontal
  (x, y) acceleration for comfort (ISO 2631-1:1997 and EN 12299:2009).
  Input acceleration in m/s^2, output weighted acceleration in m/s^2, s in rad/s.
- `weighted_rms_from_psd` and `weighted_rms_from_signal`: a_w from a one-sided
  PSD or from a time series; `apply_weighting` filters a time series (by default
  with the weighting's exact frequency response on the record's FFT grid).
- `en12299_lateral_comfort`: the 95th percentile of the 5 s RMS values of the
  W_d-weighted lateral acceleration, a_YP95, the lateral term of EN 12299's mean
  comfort index N_MV, in the time domain; `en12299_lateral_comfort_from_psd`:
  the same percentile of a stationary Gaussian process from its PSD (the exact
  distribution of a window's mean square).
- `sperling_wz` (from a PSD, by Sperling's classic per-line method or the
  spectral form) and `sperling_wz_sinusoid` (Sperling's single-frequency
  formula) with the lateral frequency-correction factor `sperling_lateral_factor`.
- `en12299_comfort_class` and `sperling_comfort_class`: the words of the two
  comfort scales (`EN12299_COMFORT_SCALE`, `SPERLING_COMFORT_SCALE`).

The formulas, their sources and our choices are in docs/comfort.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.fft
import scipy.signal
import scipy.special
import scipy.stats

from .errors import InputError, InputTypeError
from ._threads import one_blas_thread
from ._checks import (equally_spaced_times, finite_values, float_array, increasing_grid, nonnegative_values,
                      one_of, real_points, real_scalar)
from ._integrals import integrate

__all__ = ["WD_PARAMETERS", "frequency_weighting", "wd_weighting", "weighting_gain", "weighting_response",
           "WEIGHTING_METHODS", "apply_weighting", "weighted_rms_from_psd", "weighted_rms_from_signal",
           "LateralComfort", "en12299_lateral_comfort", "EN12299_WINDOW_S", "SpectralLateralComfort",
           "en12299_lateral_comfort_from_psd", "sperling_lateral_factor", "sperling_wz", "sperling_wz_sinusoid",
           "SPERLING_WZ_CONSTANT", "SPERLING_METHODS", "SPERLING_RESOLUTION_HZ", "SPERLING_MAX_LINES", "EN12299_COMFORT_SCALE",
           "SPERLING_COMFORT_SCALE", "en12299_comfort_class", "sperling_comfort_class"]

_BUTTERWORTH_Q = 1 / math.sqrt(2)

WD_PARAMETERS = {"f1_hz": 0.4, "f2_hz": 100.0, "f3_hz": 2.0, "f4_hz": 2.0, "q4": 0.63}
"""ISO 2631-1 Annex A parameters of W_d (second-order Butterworth band limits, no upward step)."""

SPERLING_WZ_CONSTANT = 0.896
"""Wz = 0.896 (b^3 F(f) / f)^(1/10) with b the acceleration amplitude in cm/s^2 and f in Hz."""

WEIGHTING_METHODS = ("fft", "bilinear")
"""How `apply_weighting` filters a record: the exact frequency response on the FFT grid, or the
bilinear (Tustin) IIR filter."""

SPERLING_METHODS = ("classic", "spectral")
"""`sperling_wz`: Sperling's per-line tenth-power sum, or the spectral form C (int B^2 G df)^0.15."""

SPERLING_RESOLUTION_HZ = 0.2
"""Line spacing (Hz) of the classic Sperling method: 1 / 5 s, the analysis length of GB/T 5599-2019
(and of UIC 513's windows)."""

SPERLING_MAX_LINES = 10**6
"""Most lines of the classic Sperling method (`sperling_wz`): up to 200 kHz at 0.2 Hz."""

EN12299_WINDOW_S = 5.0
"""EN 12299's RMS window for the mean comfort index, s."""

EN12299_COMFORT_SCALE = ((0.0, 1.0, "very comfortable"), (1.0, 2.0, "comfortable"), (2.0, 4.0, "medium"),
                         (4.0, 5.0, "uncomfortable"), (5.0, math.inf, "very uncomfortable"))
"""EN 12299's scale of the mean comfort index N_MV: (from, below, words)."""

SPERLING_COMFORT_SCALE = ((0.0, 1.0, "below just noticeable"), (1.0, 2.0, "just noticeable"),
                          (2.0, 2.5, "clearly noticeable"), (2.5, 3.0, "more pronounced but not unpleasant"),
                          (3.0, 3.25, "strong, irregular, but still tolerable"), (3.25, 3.5, "very irregular"),
                          (3.5, 4.0, "extremely irregular, unpleasant"),
                          (4.0, math.inf, "extremely unpleasant, prolonged exposure harmful"))
"""Sperling's comfort scale, each published value the lower edge of its band: (from, below, words)."""

_FFT_SETTLING = 37.0        # e^-37 = 1e-16: the zero padding outlasts the slowest pole's decay
_MAX_FFT_SAMPLES = 10**8
_TAIL_FRACTION = 1e-9       # weighted variance left above the window sampling's top frequency
_OVERSAMPLING = 2.0         # window samples per period of that top frequency (4: a_p95 changes by 1e-6)
_MAX_WINDOW_SAMPLES = 4096
_MAX_TAIL = 1e-4            # largest fraction of the weighted variance above the sampled band (a constant)
_TALBOT_NODES = 32          # Abate-Valko fixed Talbot: CDF error <= 1e-12 on chi-square checks, k <= 50
_TALBOT_MAX_SPREAD = 30.0   # sum (lambda / max)^2 up to which the Talbot inversion is used


def _quadratic(omega: float, q: float) -> np.ndarray:
    """s^2 + (omega / q) s + omega^2."""
    return np.array([1.0, omega / q, omega * omega])


def frequency_weighting(f1_hz: float = 0.0, f2_hz: float = math.inf, *, q1: float = _BUTTERWORTH_Q,
                        q2: float = _BUTTERWORTH_Q, f3_hz: float = math.inf, f4_hz: float = math.inf,
                        q4: float = 1.0, f5_hz: float = math.inf, q5: float = 1.0,
                        f6_hz: float = math.inf, q6: float = 1.0, gain: float = 1.0,
                        name: str = "W") -> control.TransferFunction:
    """An ISO 2631-1 frequency weighting as a transfer function.

    The product H_h H_l H_t H_s K of ISO 2631-1:1997 Annex A (also ISO 8041),
    with p = s (rad/s) and omega_i = 2 pi f_i:

    - high-pass H_h = p^2 / (p^2 + p omega1/Q1 + omega1^2) (none when f1 = 0);
    - low-pass H_l = omega2^2 / (p^2 + p omega2/Q2 + omega2^2) (none when f2 = inf);
    - a-v transition H_t = (1 + p/omega3) / (1 + p/(Q4 omega4) + p^2/omega4^2);
    - upward step H_s = (p^2 + p omega5/Q5 + omega5^2) / (p^2 + p omega6/Q6 + omega6^2)
      (ISO's (omega5/omega6)^2 (1 + p/(Q5 omega5) + p^2/omega5^2) / (...));
    - gain K.

    Parameters
    ----------
    f1_hz : float
        High-pass band limit, Hz (0: none).
    f2_hz : float
        Low-pass band limit, Hz (inf: none); above ``f1_hz``.
    q1, q2 : float
        Quality factors of the band limits (1/sqrt(2): Butterworth).
    f3_hz, f4_hz : float
        a-v transition frequencies, Hz (inf: none; f3 finite needs f4 finite).
    q4 : float
        Quality factor of the a-v transition.
    f5_hz, f6_hz : float
        Upward-step frequencies, Hz (both inf: no step).
    q5, q6 : float
        Quality factors of the upward step.
    gain : float
        K, > 0.
    name : str
        System name of the transfer function.

    Returns
    -------
    control.TransferFunction
        SISO, input ``a`` (m/s^2), output ``a_w`` (m/s^2).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import frequency_weighting
    >>> wk = frequency_weighting(0.4, 100.0, f3_hz=12.5, f4_hz=12.5, q4=0.63, f5_hz=2.37,
    ...                          q5=0.91, f6_hz=3.35, q6=0.91, name="W_k")
    >>> round(float(abs(wk(2j * np.pi * 5.0))), 3)   # ISO 2631-1 Table 3: 1.039
    1.039
    """
    for label, value in (("q1", q1), ("q2", q2), ("q4", q4), ("q5", q5), ("q6", q6),
                         ("gain", gain)):
        real_scalar(label, value, low=0.0, low_open=True)
    f1 = real_scalar("f1_hz", f1_hz, low=0.0, unit="Hz")
    f2 = real_scalar("f2_hz", f2_hz, low=f1, low_open=True, unit="Hz", allow_inf=True)
    f3, f4, f5, f6 = (real_scalar(label, value, low=0.0, low_open=True, unit="Hz", allow_inf=True)
                      for label, value in (("f3_hz", f3_hz), ("f4_hz", f4_hz), ("f5_hz", f5_hz),
                                           ("f6_hz", f6_hz)))
    if math.isfinite(f3) and not math.isfinite(f4):
        raise InputError(f"f3_hz = {f3!r} needs a finite f4_hz (got inf): H_t would be improper")
    if math.isfinite(f5) != math.isfinite(f6):
        raise InputError(f"f5_hz = {f5!r} and f6_hz = {f6!r}: give both (an upward step) or neither")
    w1, w2, w3, w4, w5, w6 = (2 * math.pi * f for f in (f1, f2, f3, f4, f5, f6))
    num, den = np.array([float(gain)]), np.array([1.0])
    if f1 > 0:
        num, den = np.polymul(num, [1.0, 0.0, 0.0]), np.polymul(den, _quadratic(w1, q1))
    if math.isfinite(f2):
        num, den = np.polymul(num, [w2 * w2]), np.polymul(den, _quadratic(w2, q2))
    if math.isfinite(f4):
        # (1 + p/omega3) omega4^2 / (p^2 + p omega4/Q4 + omega4^2)
        lead = [w4 * w4 / w3, w4 * w4] if math.isfinite(f3) else [w4 * w4]
        num, den = np.polymul(num, lead), np.polymul(den, _quadratic(w4, q4))
    if math.isfinite(f5):
        num, den = np.polymul(num, _quadratic(w5, q5)), np.polymul(den, _quadratic(w6, q6))
    return control.tf(num, den, inputs="a", outputs="a_w", name=name)


def wd_weighting() -> control.TransferFunction:
    """ISO 2631-1 / EN 12299 W_d: horizontal comfort weighting.

    Second-order Butterworth band limits at 0.4 Hz and 100 Hz, a-v transition
    f3 = f4 = 2 Hz with Q4 = 0.63, no upward step, K = 1 (`WD_PARAMETERS`).
    Input acceleration (m/s^2), output W_d-weighted acceleration (m/s^2).

    Returns
    -------
    control.TransferFunction
        Sixth order, input ``a``, output ``a_w``, name ``W_d``.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import wd_weighting
    >>> wd = wd_weighting()
    >>> [round(float(abs(wd(2j * np.pi * f))), 3) for f in (1.0, 2.0, 8.0)]   # Table 3: 1.011, 0.890, 0.253
    [1.011, 0.89, 0.253]
    """
    return frequency_weighting(**WD_PARAMETERS, name="W_d")


def _siso(weighting: Any) -> control.LTI:
    if weighting is None:
        return wd_weighting()
    if not isinstance(weighting, control.LTI):
        raise InputTypeError(f"weighting = {weighting!r} is not a control.LTI system; give a "
                        "control.TransferFunction such as trainss.wd_weighting()")
    if weighting.ninputs != 1 or weighting.noutputs != 1 or not weighting.isctime():
        raise InputError(f"weighting has {weighting.ninputs} input(s), {weighting.noutputs} "
                         "output(s); allowed: a continuous-time SISO system")
    return weighting


def weighting_response(f_hz: Any, weighting: control.LTI | None = None) -> np.ndarray:
    """W(2 pi i f) of a weighting at frequencies f (Hz), complex.

    Evaluated from its gain, zeros and poles as
    k prod (s - z) / prod (s - p), summed in logarithms: the polynomials
    themselves overflow above ~1e50 Hz.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (>= 0).
    weighting : control.LTI, optional
        A continuous SISO weighting (default `wd_weighting`).

    Returns
    -------
    ndarray, complex
        Same shape as ``f_hz``.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import weighting_response, wd_weighting
    >>> w = weighting_response([2.0])
    >>> bool(np.isclose(w[0], wd_weighting()(2j * np.pi * 2.0)))
    True
    """
    f = nonnegative_values("f_hz", f_hz, unit="Hz")
    system = control.tf(_siso(weighting))
    num, den = (np.trim_zeros(np.asarray(c[0][0], dtype=float), "f") for c in (system.num, system.den))
    s = 2j * np.pi * f.reshape(-1, 1)
    with np.errstate(divide="ignore"):  # s = z at a zero on the axis: log 0 = -inf, the response 0
        logs = (np.log(complex(num[0] / den[0])) + np.log(s - np.roots(num)).sum(axis=1)
                - np.log(s - np.roots(den)).sum(axis=1))
    return np.exp(logs).reshape(f.shape)


def weighting_gain(f_hz: Any, weighting: control.LTI | None = None) -> np.ndarray:
    """|W(2 pi i f)| of a weighting at frequencies f (Hz).

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (>= 0).
    weighting : control.LTI, optional
        A continuous SISO weighting (default `wd_weighting`).

    Returns
    -------
    ndarray
        Same shape as ``f_hz``.

    Examples
    --------
    >>> from trainss import weighting_gain
    >>> weighting_gain([0.5, 4.0]).round(3).tolist()   # Table 3: 0.853, 0.512
    [0.853, 0.512]
    """
    return np.abs(weighting_response(f_hz, weighting))


def _rms(samples: np.ndarray) -> np.ndarray:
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
    system = control.tf(_siso(weighting))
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
        digital = scipy.signal.bilinear_zpk(zeros, poles, num[0] / den[0], 1.0 / dt)
        sections = scipy.signal.zpk2sos(*digital)
        if size == 0:
            return np.zeros_like(signal, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):
            weighted = scipy.signal.sosfilt(sections, signal / size, axis=-1) * size
    else:
        if np.any(poles.real >= 0):
            raise InputError(f"the weighting has a pole at s = {complex(poles[np.argmax(poles.real)]):.4g} (Re s >= 0); "
                             "method = 'fft' needs a stable weighting, whose impulse response decays")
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


def _integrate_weighted(f_hz: Any, psd: Any, gain_squared, breaks_hz: Any) -> np.ndarray:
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
    system = _siso(weighting)
    return np.sqrt(_integrate_weighted(f_hz, psd, lambda f: weighting_gain(f, system) ** 2, breaks_hz))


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
    return _rms(weighted[..., kept])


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
    window_rms = _rms(blocks)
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
    for method, chosen in ((_laplace_cdf, second <= _TALBOT_MAX_SPREAD), (_saddlepoint_cdf, second > _TALBOT_MAX_SPREAD)):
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
    weighted = weighting_gain(f, _siso(weighting)) ** 2 * psd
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

        return constant * _integrate_weighted(f, psd, weight, breaks_hz) ** 0.15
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


# ---- comfort scales --------------------------------------------------------------------------------
def _scale_words(name: str, values: Any, scale: tuple) -> Any:
    """The words of ``scale`` for each value (None for NaN): a str for a number, else an object array."""
    array = float_array(name, values)
    if np.any(array < 0) or np.any(np.isinf(array)):
        bad = array[(array < 0) | np.isinf(array)].flat[0]
        raise InputError(f"{name} = {float(bad)!r} is out of range; allowed range [0, inf) (or NaN: no value)")
    edges = np.array([low for low, _, _ in scale[1:]])
    words = np.array([w for _, _, w in scale] + [None], dtype=object)
    index = np.where(np.isnan(array), len(scale), np.searchsorted(edges, np.nan_to_num(array), side="right"))
    return words[int(index)] if array.ndim == 0 else words[index]


def en12299_comfort_class(n_mv: Any) -> Any:
    """EN 12299's words for a mean comfort index N_MV.

    N_MV < 1 very comfortable, 1-2 comfortable, 2-4 medium, 4-5 uncomfortable,
    >= 5 very uncomfortable (`EN12299_COMFORT_SCALE`).

    Parameters
    ----------
    n_mv : float or array_like
        N_MV (>= 0; NaN gives None).

    Returns
    -------
    str, None, or ndarray of object
        A str for a number, an array of str (None where NaN) for an array.

    Examples
    --------
    >>> from trainss import en12299_comfort_class
    >>> en12299_comfort_class(1.7), en12299_comfort_class([0.5, 4.0]).tolist()
    ('comfortable', ['very comfortable', 'uncomfortable'])
    """
    return _scale_words("n_mv", n_mv, EN12299_COMFORT_SCALE)


def sperling_comfort_class(wz: Any) -> Any:
    """Sperling's words for a ride index Wz (comfort scale).

    Sperling's scale names points: 1 just noticeable, 2 clearly noticeable,
    2.5 more pronounced but not unpleasant, 3 strong, irregular, but still
    tolerable, 3.25 very irregular, 3.5 extremely irregular, unpleasant, 4
    extremely unpleasant, prolonged exposure harmful; each point is taken as
    the lower edge of its band (`SPERLING_COMFORT_SCALE`).

    Parameters
    ----------
    wz : float or array_like
        Wz (>= 0; NaN gives None).

    Returns
    -------
    str, None, or ndarray of object

    Examples
    --------
    >>> from trainss import sperling_comfort_class
    >>> sperling_comfort_class(2.26)
    'clearly noticeable'
    """
    return _scale_words("wz", wz, SPERLING_COMFORT_SCALE)
