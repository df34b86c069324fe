"""Decaying waves: the complex wavenumbers k at real omega (`wavenumbers`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._arguments import check_params
from .._checks import real_points
from ..errors import InputError
from ..model import bloch_blocks
from ..parameters import TrainParameters
from .dispersion_relation import BODY_COORDINATES, coordinate_family, uniform_car_length

__all__ = ["Wavenumbers", "wavenumbers"]


NEPER_DB = 20.0 / math.log(10.0)  # dB per neper (amplitude)


# ---- decaying waves -------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Wavenumbers:
    """Complex phase changes per car of the waves at real omega.

    A wave q_j = Q exp(i(omega t - k j)) changes by z = e^{-ik} from car to
    car: Re(k) is the propagation constant (rad/car) and |Im(k)| = |ln|z||
    the attenuation constant (neper/car). Im(k) = +-inf marks a wave that
    vanishes within one car (z = 0 or infinity), as when k_theta = 0.

    The couplers act on the bodies only, so a cell has 2 b waves, b the
    body's coordinates (2 for the paper's car, 3 for a bogie car with roll):
    a bogie frame has no neighbour of its own.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Angular frequencies, rad/s.
    k : ndarray, shape (n_omega, 2 b), complex
        The 2 b k at each omega, least attenuated first.
    car_length : float
        l_car, m.

    Examples
    --------
    >>> from trainss import preset, wavenumbers
    >>> w = wavenumbers(preset("sakuma2008-table1-vacuum"), [4.4, 5.0])  # 0.70 and 0.80 Hz
    >>> w.attenuation_db_per_car.round(2)
    array([ 0.  , 14.48])
    """

    omega: np.ndarray
    k: np.ndarray
    car_length: float

    @property
    def f_hz(self) -> np.ndarray:
        """omega/(2 pi), Hz."""
        return self.omega / (2 * math.pi)

    @property
    def propagation_constant(self) -> np.ndarray:
        """Re(k), rad per car, shape (n_omega, 2 b)."""
        return self.k.real

    @property
    def attenuation_constant(self) -> np.ndarray:
        """|Im(k)|, neper per car, shape (n_omega, 2 b)."""
        return np.abs(self.k.imag)

    @property
    def attenuation_db_per_car(self) -> np.ndarray:
        """Attenuation of the least attenuated wave, dB per car, shape (n_omega,).

        0 inside a pass band of an undamped train; the decay per car, far from
        the excitation, of the response of a long train in a stop band (without
        flow; with flow the two directions differ, `attenuation_toward_tail_db_per_car`).
        """
        return NEPER_DB * self.attenuation_constant.min(-1)

    @property
    def attenuation_toward_tail_db_per_car(self) -> np.ndarray:
        """Attenuation of the least attenuated wave that decays toward the tail, dB per car, shape (n_omega,).

        The waves with |z| <= 1 (Im k <= 0): far behind a force, toward the
        tail, a long train's response decays per car at this rate. With flow
        it differs from the rate toward the head
        (`attenuation_toward_head_db_per_car`); without, the two are equal.

        Examples
        --------
        >>> from trainss import preset, wavenumbers
        >>> w = wavenumbers(preset("hs-bogie"), [12.6])  # 2 Hz, at 300 km/h
        >>> w.attenuation_toward_tail_db_per_car.round(2), w.attenuation_toward_head_db_per_car.round(2)
        (array([24.07]), array([23.79]))
        """
        return self._attenuation_toward(-1)

    @property
    def attenuation_toward_head_db_per_car(self) -> np.ndarray:
        """Attenuation of the least attenuated wave that decays toward the head (|z| >= 1), dB per car."""
        return self._attenuation_toward(1)

    def _attenuation_toward(self, sign: int) -> np.ndarray:
        toward = np.where(sign * self.k.imag >= 0, self.attenuation_constant, np.inf)
        return NEPER_DB * toward.min(-1)


def wavenumbers(params: TrainParameters, omega: ArrayLike, *, without: Iterable[str] | str = ()) -> Wavenumbers:
    """Complex k of the waves at real omega (decaying waves).

    With z = e^{-ik}, z D(omega, k) = z^2 (K_+ + i omega C_+) + z (K_0 - omega^2 M
    + i omega C) + K_- + i omega C_- is a quadratic matrix polynomial in z; its roots are found as
    a generalised eigenproblem (QZ), which also handles a singular K_+
    (k_theta = 0 or k_eta = 0). Part 2 Eq. (8) is the same relation.

    For a bogie car the couplers reach only the b body coordinates of the
    neighbours, so the pencil is linearised in (Q_body, z Q) (size b + d, not
    2 d): its d - b infinite roots, a frame's lack of any neighbour, are
    structural and dropped, and the 2 b waves remain (with Jacobs bogies the
    shared frame also reaches the car behind, and the pencil is written in 1/z).

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (identical cars).
    omega : array_like
        Real angular frequencies, rad/s.
    without : str or iterable of str
        Term groups to switch off (`trainss.model`).

    Returns
    -------
    Wavenumbers

    Examples
    --------
    >>> from trainss import preset, wavenumbers
    >>> w = wavenumbers(preset("sakuma2008-table1-vacuum"), [4.4])
    >>> round(float(w.propagation_constant[0, 0]), 4) != 0, float(w.attenuation_db_per_car[0])
    (True, 0.0)
    >>> wavenumbers(preset("hs-bogie"), [4.4]).k.shape  # a body's y, alpha, phi: six waves
    (1, 6)
    """
    check_params(params)
    omega = real_points("omega", omega, unit="rad/s")
    car_length = uniform_car_length(params)
    blocks = bloch_blocks(params, without=without)
    coordinates = blocks.coordinates
    assert coordinates is not None  # BlochBlocks.__post_init__ fills it in
    body = np.array([coordinate_family(name) in BODY_COORDINATES for name in coordinates])
    # balance: unknowns (lengths, l* angles) and rows (forces, moments / l*), coefficients of order one
    half = 0.5 * car_length
    T = np.diag(np.where([coordinate_family(name).startswith("y") for name in coordinates], 1.0, 1.0 / half))
    size = np.abs(T @ blocks.K_0 @ T).max()
    scale = 1.0 / size if size > 0 else 1.0  # (no spring at all holds a free train)
    M, C, C_minus, C_plus, K_0, K_minus, K_plus = (
        scale * T @ m @ T for m in (blocks.M, blocks.C, blocks.C_minus, blocks.C_plus, blocks.K_0,
                                    blocks.K_minus, blocks.K_plus))
    # the coefficient that reaches only the body's columns is the z^0 one: in z, or (Jacobs) in 1/z;
    # a cell whose neighbours reach its frames either way is linearised in (Q, z Q)
    reaches_frames = [bool(np.any((K != 0) | (C != 0), axis=0)[~body].any())
                      for K, C in ((K_minus, C_minus), (K_plus, C_plus))]
    reversed_z = reaches_frames[0] and not reaches_frames[1]
    if reversed_z:
        K_minus, K_plus, C_minus, C_plus = K_plus, K_minus, C_plus, C_minus
    interface = np.flatnonzero(body if not all(reaches_frames) else np.ones_like(body))
    d, b = blocks.size, interface.size
    select = np.eye(d)[interface]  # Q -> Q_body
    k = np.empty((omega.size, 2 * b), dtype=complex)
    for n, w in enumerate(omega):
        with np.errstate(over="ignore", invalid="ignore"):
            middle = K_0 - w**2 * M + 1j * w * C
        if not np.all(np.isfinite(middle)):
            raise InputError(f"omega[{n}] = {w!r} rad/s is too large: omega^2 M overflows double precision")
        # (Q_body, z Q): z (Q_body) = select (z Q); z (K_+ + i w C_+)(z Q) = -(K_- + i w C_-) Q_body - middle (z Q)
        lhs = np.block([[np.zeros((b, b)), select], [-(K_minus + 1j * w * C_minus)[:, interface], -middle]])
        rhs = np.block([[np.eye(b), np.zeros((b, d))], [np.zeros((d, b)), K_plus + 1j * w * C_plus]])
        (alpha, beta) = scipy.linalg.eig(lhs, rhs, right=False, homogeneous_eigvals=True)
        if reversed_z:
            alpha, beta = beta, alpha
        with np.errstate(divide="ignore", invalid="ignore"):
            log_abs = np.log(np.abs(alpha)) - np.log(np.abs(beta))
        if d > b:  # a frame has no neighbour: d - b roots at z = infinity (in 1/z: at z = 0) whatever omega is
            kept = np.argsort(-log_abs if reversed_z else log_abs, kind="stable")[:2 * b]
            alpha, beta, log_abs = alpha[kept], beta[kept], log_abs[kept]
        angle = np.where((np.abs(alpha) > 0) & (np.abs(beta) > 0), -np.angle(alpha * np.conj(beta)), np.nan)
        # round-off of an undamped pass band leaves |z| = 1 +- 1e-15; that is a propagating wave
        log_abs = np.where(np.abs(log_abs) < 1e-12, 0.0, log_abs)
        row = np.empty(2 * b, dtype=complex)
        row.real, row.imag = angle, log_abs
        k[n] = row[np.lexsort((row.real, np.abs(log_abs)))]
    return Wavenumbers(omega=omega, k=k, car_length=car_length)
