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

from .comfort_scales import EN12299_COMFORT_SCALE, SPERLING_COMFORT_SCALE, en12299_comfort_class, sperling_comfort_class
from .en12299 import (
    EN12299_WINDOW_S,
    LateralComfort,
    SpectralLateralComfort,
    en12299_lateral_comfort,
    en12299_lateral_comfort_from_psd,
)
from .sperling import (
    SPERLING_MAX_LINES,
    SPERLING_METHODS,
    SPERLING_RESOLUTION_HZ,
    SPERLING_WZ_CONSTANT,
    sperling_lateral_factor,
    sperling_wz,
    sperling_wz_sinusoid,
    wz_resolution,
)
from .weighted_rms import WEIGHTING_METHODS, apply_weighting, weighted_rms_from_psd, weighted_rms_from_signal
from .weightings import WD_PARAMETERS, frequency_weighting, wd_weighting, weighting_gain, weighting_response

__all__ = ["WD_PARAMETERS", "frequency_weighting", "wd_weighting", "weighting_gain", "weighting_response",
           "WEIGHTING_METHODS", "apply_weighting", "weighted_rms_from_psd", "weighted_rms_from_signal",
           "LateralComfort", "en12299_lateral_comfort", "EN12299_WINDOW_S", "SpectralLateralComfort",
           "en12299_lateral_comfort_from_psd", "sperling_lateral_factor", "sperling_wz", "sperling_wz_sinusoid",
           "SPERLING_WZ_CONSTANT", "SPERLING_METHODS", "SPERLING_RESOLUTION_HZ", "SPERLING_MAX_LINES",
           "wz_resolution", "EN12299_COMFORT_SCALE", "SPERLING_COMFORT_SCALE", "en12299_comfort_class",
           "sperling_comfort_class"]
