"""ISO 2631-1 frequency weightings (`frequency_weighting`, `wd_weighting`) and their frequency response
(`weighting_response`, `weighting_gain`)."""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

from .._checks import nonnegative_values, real_scalar
from ..errors import InputError, InputTypeError

__all__ = ["WD_PARAMETERS", "frequency_weighting", "wd_weighting", "weighting_gain", "weighting_response"]


_BUTTERWORTH_Q = 1 / math.sqrt(2)

WD_PARAMETERS = {"f1_hz": 0.4, "f2_hz": 100.0, "f3_hz": 2.0, "f4_hz": 2.0, "q4": 0.63}
"""ISO 2631-1 Annex A parameters of W_d (second-order Butterworth band limits, no upward step)."""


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


def siso(weighting: Any) -> control.LTI:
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
    system = control.tf(siso(weighting))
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
