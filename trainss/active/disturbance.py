"""The design model of the buffeting field: one band-pass filter per generalized force.

The controllers are designed against a finite-dimensional stand-in for the
field (the checks use the field itself): each generalized force is independent
band-pass noise 2 zeta w s / (s^2 + 2 zeta w s + w^2), w = 2 pi f_c, with the
variance of that force under the field, its geometric-mean frequency f_c and
the half-power width of a log-normal band of the same log-spread s,
zeta = sinh(sqrt(2 ln 2) s). Variance ~ U^4 and f_c ~ U, as the field scales.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..buffeting import BuffetingForce, force_csd
from ..errors import InputError
from ..parameters import TrainParameters
from .layout import DESIGN_SCALE

__all__ = []

_HALF_POWER = math.sqrt(2 * math.log(2))


@dataclass(frozen=True)
class Disturbance:
    """Band-pass model of each generalized force at the reference speed ``U_ref``.

    Attributes
    ----------
    rms : ndarray
        RMS of each force at ``U_ref``, N (N m for moments).
    centre_hz : ndarray
        Geometric-mean frequency of each force at ``U_ref``, Hz.
    zeta : ndarray
        Damping ratio of each band-pass filter.
    U_ref : float
        The reference speed, m/s.
    """

    rms: np.ndarray
    centre_hz: np.ndarray
    zeta: np.ndarray
    U_ref: float

    def filters(self, U: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Block-diagonal (A_F, B_F, C_F) at U, scaled units, unit-intensity white noise in."""
        ratio = U / self.U_ref
        w = 2 * math.pi * self.centre_hz * ratio
        # 2 zeta w s / (s^2 + 2 zeta w s + w^2) has H2 norm sqrt(zeta w)
        gain = self.rms * ratio**2 / DESIGN_SCALE.force / np.sqrt(self.zeta * w)
        count = w.size
        first, second = 2 * np.arange(count), 2 * np.arange(count) + 1
        A_F = np.zeros((2 * count, 2 * count))
        A_F[first, second] = 1.0
        A_F[second, first] = -w * w
        A_F[second, second] = -2 * self.zeta * w
        B_F = np.zeros((2 * count, count))
        B_F[second, np.arange(count)] = gain
        C_F = np.zeros((count, 2 * count))
        C_F[np.arange(count), second] = 2 * self.zeta * w
        return A_F, B_F, C_F


def disturbance_model(params: TrainParameters, field: BuffetingForce) -> Disturbance:
    """Per-input variance, spectral centre and log-width of the field's generalized forces at ``params.U``."""
    lo, hi = field.band_hz(params)
    f = np.geomspace(lo, hi, 2001)
    spectra = np.real(np.diagonal(force_csd(params, field, f), axis1=1, axis2=2))  # (n_f, inputs)
    variance = np.trapezoid(spectra, f, axis=0)
    if not np.all(variance > 0):
        raise InputError("the buffeting field gives a zero generalized force on some car; "
                         "the design model needs every force to be excited (check C_E, rho_f and U)")
    log_f = np.log(f)[:, None]
    mean = np.trapezoid(spectra * log_f, f, axis=0) / variance
    spread = np.sqrt(np.maximum(np.trapezoid(spectra * (log_f - mean) ** 2, f, axis=0) / variance, 1e-6))
    return Disturbance(rms=np.sqrt(variance), centre_hz=np.exp(mean), zeta=np.sinh(_HALF_POWER * spread),
                       U_ref=float(params.U))
