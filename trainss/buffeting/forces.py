"""The field's generalized forces on the cars: phasors of the frozen field and cross-spectra.

Each car's generalized forces are f = (Fy_j, Mz_j). For the frozen field every
frequency is the paper's travelling force at lambda = V_E / f, with the exact
phasors of Part 2 Eqs. 17 and 19 (`trainss.forcing.force_amplitudes`), scaled
per car by the field's intensity; for the Corcos coherence the double integrals
over each pair of cars are in closed form. A wake load adds an independent
force on the tail car. `force_csd` gives their cross-spectral matrix.

This module stands below `trainss.buffeting.field` (whose `BuffetingForce.from_car_forces` fits a
field with `force_csd` and `corcos_csd`): it reads a field through `CarField`, the part of
`BuffetingForce` it needs, and imports nothing of ``field``.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .._arguments import check_params
from .._checks import real_points
from ..forcing import force_amplitudes
from ..parameters import TrainParameters

__all__ = ["force_csd"]


class CarField(Protocol):
    """What the generalized forces read of a buffeting field: `trainss.buffeting.BuffetingForce` is one.

    Package-internal (the type of ``force`` here, so that this module needs no import of ``field``).
    """

    @property
    def coherence(self) -> str: ...

    @property
    def has_wake(self) -> bool: ...

    def convection_speed(self, params: TrainParameters) -> float: ...

    def psd(self, params: TrainParameters, f_hz: Any) -> np.ndarray: ...

    def car_factors(self, params: TrainParameters, f_hz: Any) -> np.ndarray: ...

    def decay_rate(self, params: TrainParameters, f_hz: Any) -> np.ndarray: ...

    def wake_psd(self, params: TrainParameters, f_hz: Any) -> np.ndarray: ...

    def wake_arm(self, params: TrainParameters) -> float: ...


def unit_phasors(params: TrainParameters, f_hz: np.ndarray, speed: float) -> np.ndarray:
    """Generalized-force phasors (n_f, N, 2) of the travelling sinusoid of 1 N/m at lambda = V_E / f.

    Package-internal (the frozen field's spectra, realisations and quadrature use it).

    Part 2 Eqs. (17) and (19) come from `trainss.forcing.force_amplitudes` (one call per car
    length, vectorised over wavelength): Fy_j = A_y e^{-i k L_j}, Mz_j = i A_a e^{-i k L_j}.
    """
    # a unit force per length: F_E = C_E rho_f a U^2 / 2 = 1 N/m for rho_f = U = 1, C_E = 2 / a
    unit = params.replace(rho_f=1.0, U=1.0)
    wavelengths = speed / f_hz
    lengths = params.per_car("car_length")
    phasors = np.empty((f_hz.size, params.n_cars, 2), dtype=complex)
    for length in np.unique(lengths):
        car = int(np.argmax(lengths == length)) + 1
        amp = force_amplitudes(unit, wavelengths, C_E=2.0 / params.radius, car=car)
        cars = lengths == length
        phasors[:, cars, 0] = amp.lateral[:, None]
        phasors[:, cars, 1] = 1j * amp.yaw[:, None]
    k = 2 * np.pi * f_hz / speed
    return phasors * np.exp(-1j * np.outer(k, params.car_centres()))[..., None]


def car_phasors(params: TrainParameters, force: CarField, f_hz: np.ndarray) -> np.ndarray:
    """`unit_phasors` scaled by the field's amplitude on each car, a_j (`BuffetingForce.car_factors`):
    (n_f, N, 2), so that the frozen field's CSD is S(f) P P^H (package-internal)."""
    return (unit_phasors(params, f_hz, force.convection_speed(params))
            * force.car_factors(params, f_hz)[:, :, None])


def wake_vector(params: TrainParameters, force: CarField) -> np.ndarray:
    """Generalized forces (N, 2) of a unit wake force: Fy_N = 1, Mz_N = zeta_W (package-internal)."""
    vector = np.zeros((params.n_cars, 2))
    vector[-1] = (1.0, force.wake_arm(params))
    return vector


def field_csd(params: TrainParameters, force: CarField, f: np.ndarray) -> np.ndarray:
    """S_ff (n_f, 2N, 2N) for checked frequencies f (package-internal: `force_csd` and the spectra)."""
    spectrum = force.psd(params, f)[:, None, None]
    if force.coherence == "frozen":
        p = car_phasors(params, force, f).reshape(f.size, -1)
        csd = spectrum * p[:, :, None] * np.conj(p[:, None, :])
    else:
        factors = np.repeat(force.car_factors(params, f), 2, axis=1)
        csd = (spectrum * corcos_csd(params, f, force.convection_speed(params), force.decay_rate(params, f))
               * factors[:, :, None] * factors[:, None, :])
    if force.has_wake:
        w = wake_vector(params, force).ravel()
        csd = csd + force.wake_psd(params, f)[:, None, None] * np.outer(w, w)
    return csd


def frozen_factor(params: TrainParameters, force: CarField, f_hz: Any) -> np.ndarray | None:
    """L (n_f, 2N, 1) with L L^H = `force_csd` for a frozen field without a wake load, else None.

    The frozen field's CSD is S(f) P P^H (`field_csd`): its factor is sqrt(S) P, with no CSD formed
    (package-internal: `trainss.ride.BuffetingSource`).
    """
    check_params(params)
    if force.coherence != "frozen" or force.has_wake:
        return None
    f = real_points("f_hz", f_hz, low=0.0, low_open=True, unit="Hz")
    p = car_phasors(params, force, f).reshape(f.size, -1)
    return (np.sqrt(np.maximum(force.psd(params, f), 0.0))[:, None] * p)[:, :, None]


def _exp_moments(c: ArrayLike, length: ArrayLike) -> list[np.ndarray]:
    """int_0^L u^p e^{-c u} du for p = 0..3, Re c >= 0 (series for |c| L < 1, recurrence above)."""
    c, length = np.broadcast_arrays(np.asarray(c, dtype=complex), np.asarray(length, dtype=float))
    x = c * length
    small = np.abs(x) < 1.0
    moments: list[np.ndarray] = []
    # series: sum_n (-x)^n / n! / (n + p + 1) times L^(p+1)
    terms = np.ones_like(x)
    series = [np.zeros_like(x) for _ in range(4)]
    for n in range(30):
        for p in range(4):
            series[p] = series[p] + terms / (n + p + 1)
        terms = terms * (-x) / (n + 1)
    safe_c = np.where(small, 1.0, c)
    decay = np.exp(-np.where(small, 0.0, x))
    previous = (1 - decay) / safe_c
    for p in range(4):
        if p:
            previous = (p * previous - length**p * decay) / safe_c
        moments.append(np.where(small, series[p] * length ** (p + 1), previous))
    return moments


def _car_exponential_integrals(c: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    """E_m = int_{-l}^{l} zeta^m e^{c (zeta - l)} dzeta, m = 0, 1 (Re c >= 0), = int_0^{2l} (l - u)^m e^{-c u} du."""
    j0, j1, _, _ = _exp_moments(c, 2 * half)
    return j0, half * j0 - j1


def corcos_csd(params: TrainParameters, f_hz: np.ndarray, speed: float, decay: np.ndarray) -> np.ndarray:
    """Generalized-force CSD (n_f, 2N, 2N) of a unit-PSD field with coherence e^{-a|dx|} e^{-ik dx}.

    Distinct cars (i ahead of j): e^{-a|x_p - x_q|} = e^{-a (x_q - x_p)} separates, so the double
    integral is a product of two single closed-form integrals. Same car: the lag u = zeta_1 - zeta_2
    reduces it to int_0^{2l} e^{-(a -+ ik) u} w(u) du with the overlap polynomials w, in closed form.
    Package-internal (`force_csd` and the Corcos field's spectra use it).
    """
    n = params.n_cars
    half = params.per_car("car_length") / 2
    centres = params.car_centres()
    k = 2 * np.pi * f_hz / speed
    c = decay - 1j * k                       # rate of e^{c x} for the car ahead
    csd = np.zeros((f_hz.size, 2 * n, 2 * n), dtype=complex)
    ahead = [np.stack(_car_exponential_integrals(c, h), axis=-1) for h in half]       # a_i (n_f, 2)
    # b_j = int zeta^n e^{-c (zeta + l_j)} = (-1)^n E_n(c, l_j)
    behind = [a * np.array([1.0, -1.0]) for a in ahead]
    for i in range(n):
        for j in range(i + 1, n):
            gap = (centres[j] - half[j]) - (centres[i] + half[i])
            factor = np.exp(-c * gap)
            block = factor[:, None, None] * ahead[i][:, :, None] * behind[j][:, None, :]
            csd[:, 2 * i:2 * i + 2, 2 * j:2 * j + 2] = block
            csd[:, 2 * j:2 * j + 2, 2 * i:2 * i + 2] = np.conj(block.transpose(0, 2, 1))
    for i in range(n):
        l = half[i]
        plus = _exp_moments(decay + 1j * k, 2 * l)     # e^{-(a + ik) u}
        minus = _exp_moments(decay - 1j * k, 2 * l)    # e^{-(a - ik) u}
        # overlap polynomials for u >= 0: w_00 = 2l - u, w_10 = l u - u^2/2, w_01 = -w_10,
        # w_11 = 2 l^3/3 - l^2 u + u^3/6; and w_mn(-u) = w_nm(u)
        w = {(0, 0): (2 * l, -1.0, 0.0, 0.0), (1, 0): (0.0, l, -0.5, 0.0),
             (0, 1): (0.0, -l, 0.5, 0.0), (1, 1): (2 * l**3 / 3, -l * l, 0.0, 1 / 6)}
        for (m, nn), coeffs in w.items():
            swapped = w[(nn, m)]
            value = sum(a * plus[p] + b * minus[p] for p, (a, b) in enumerate(zip(coeffs, swapped)))
            csd[:, 2 * i + m, 2 * i + nn] = value
    return csd


def force_csd(params: TrainParameters, force: CarField, f_hz: Any) -> np.ndarray:
    """Cross-spectral matrix of the generalized forces, (n_f, 2N, 2N).

    Entry (r, c) is the one-sided CSD of inputs r and c of f =
    (Fy_1, Mz_1, ..., Fy_N, Mz_N) in N^2/Hz (N^2 m/Hz, N^2 m^2/Hz for
    moments): S(f) P P^H for the frozen field (P the phasors of the paper's
    travelling force at lambda = V_E / f, times the field's amplitude a_j on
    each car), the closed-form double integral of the Corcos coherence over
    each pair of cars otherwise (docs/comfort.md), plus S_W(f) w w^T of a wake
    load, w = (0, ..., 0, 1, zeta_W) (docs/excitation.md).

    Parameters
    ----------
    params : TrainParameters
        The train (at its speed U).
    force : BuffetingForce
        The field.
    f_hz : array_like
        Frequencies, Hz (> 0).

    Returns
    -------
    ndarray, complex, Hermitian in its last two axes

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, force_csd, preset
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> frozen = force_csd(p, BuffetingForce(), [2.0, 3.0])
    >>> corcos = force_csd(p, BuffetingForce(coherence="corcos", kappa=1e9), [2.0, 3.0])
    >>> frozen.shape, bool(np.allclose(frozen, corcos, rtol=1e-6))
    ((2, 4, 4), True)
    """
    check_params(params)
    f = real_points("f_hz", f_hz, low=0.0, low_open=True, unit="Hz")
    return field_csd(params, force, f)
