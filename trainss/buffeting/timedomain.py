"""The field in the time domain: seeded realisations and the train's simulated response.

`buffeting_forces` is a realisation of the generalized forces by the spectral
representation on the record's own FFT grid (the frozen field's phasors, or a
factor of the Corcos field's cross-spectral matrix at every frequency, and a
wake load's own coefficients); `simulate_buffeting` integrates the train under
it (`trainss.solvers.integrate`) from rest through a lead-in, so that the
record is its periodic steady state; `BuffetingSimulation` holds the record and
its sample statistics.
"""

from __future__ import annotations

import math
import warnings as builtin_warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse.linalg as spla

from .._arguments import check_paper_car, check_params
from .._checks import equally_spaced_times, positive_int, real_scalar
from .._integrals import integrate as integrate_samples
from .._limits import BUFFETING_RECORD_VALUES, require_count
from .._threads import one_blas_thread
from ..comfort import apply_weighting, en12299_lateral_comfort, wd_weighting
from ..errors import InputError, InputTypeError
from ..model import assemble
from ..parameters import TrainParameters
from ..solvers import integrate
from .field import BuffetingForce, floor_points
from .forces import car_phasors, field_csd, wake_vector
from .grids import train_spectrum

__all__ = ["buffeting_forces", "BuffetingSimulation", "simulate_buffeting"]


NYQUIST_WARNING_FRACTION = 1e-3
"""A realisation that leaves more than this fraction of a load's variance above the record's
Nyquist frequency 1 / (2 dt) says so in its warnings (the simulated RMS values miss its response)."""

NYQUIST_REFUSAL_FRACTION = 0.5
"""Above this fraction lost the record is refused: most of the load would be missing."""

RESOLUTION_WARNING = 0.05
"""The realisation's variance sum_k S(f_k) / T on the record's bins k / T may differ from int S df
by this fraction before its warnings say the record does not resolve the spectrum."""


WARPING_WARNING = 0.01
"""The Newmark (trapezoidal) rule answers a load at f as the train would at the frequency
tan(pi f dt) / (pi dt); a simulation warns when that shifts f_99 (below which 99 % of a load's
variance lies) by more than this fraction."""


def _variance_above(f: np.ndarray, psd: np.ndarray, knots: np.ndarray, cut: float) -> float:
    """The fraction of int psd df that lies above ``cut`` (psd sampled on f, which holds ``cut``)."""
    total = integrate_samples(psd, f, knots)
    above = f >= cut
    return float(integrate_samples(psd[above], f[above], knots) / total) if total > 0 and above.sum() > 1 else \
        (1.0 if total > 0 and cut <= f[0] else 0.0)


def _record_coverage(params: TrainParameters, force: BuffetingForce, n_t: int, dt: float,
                     newmark: bool) -> list[str]:
    """What a record of n_t steps of dt leaves out of the loads: a refusal when most of a load's
    variance lies above its Nyquist frequency, warnings when some does, when the step is long for
    the Newmark rule (``newmark``: the record is simulated), or when its bins k / T do not resolve
    the spectrum."""
    nyquist, period = 1 / (2 * dt), n_t * dt
    lo, hi = force.band_hz(params)
    knots = force.knots_hz(params)
    f = np.unique(np.concatenate([np.geomspace(lo, hi, 4097), knots, [min(max(nyquist, lo), hi)]]))
    loads = [("field", force.psd(params, f))] + ([("wake load", force.wake_psd(params, f))] if force.has_wake else [])
    bins = np.arange(1, (n_t - 1) // 2 + 1) / period
    bins = bins[(bins >= lo) & (bins <= hi)]
    out = []
    for name, psd in loads:
        if not np.any(psd > 0):
            continue
        lost = _variance_above(f, psd, knots, nyquist)
        where = (f"the record's Nyquist frequency 1 / (2 dt) = {nyquist:.4g} Hz (timepts step dt = {dt:.4g} s; the "
                 f"{name}'s band reaches {hi:.4g} Hz)")
        if lost > NYQUIST_REFUSAL_FRACTION:
            raise InputError(f"timepts: {lost:.3g} of the {name}'s variance lies above {where}; allowed at most "
                             f"{NYQUIST_REFUSAL_FRACTION:g}: give a step dt <= {1 / (2 * hi):.3g} s")
        if lost > NYQUIST_WARNING_FRACTION:
            out.append(f"{lost:.3g} of the {name}'s variance lies above {where} and is left out of the realisation: "
                       f"the simulated RMS values miss its response (a step dt <= {1 / (2 * hi):.3g} s keeps it)")
        cumulative = np.concatenate([[0.0], np.cumsum(np.diff(f) * (psd[1:] + psd[:-1]) / 2)])
        f_99 = float(f[np.searchsorted(cumulative, 0.99 * cumulative[-1])])
        shift = math.tan(math.pi * f_99 * dt) / (math.pi * f_99 * dt) - 1 if math.pi * f_99 * dt < math.pi / 2 \
            else math.inf
        if newmark and shift > WARPING_WARNING:
            step = 0.344 / (2 * math.pi * f_99)      # tan(x / 2) / (x / 2) = 1.01 at x = 0.344
            out.append(f"the time step dt = {dt:.4g} s is long for the {name}: the Newmark rule answers a load at "
                       f"f_99 = {f_99:.4g} Hz (below which 99 % of its variance lies) as the train would at a "
                       f"frequency {shift:.2g} higher, so the simulated RMS values may be off by about that much "
                       f"(a step dt <= {step:.3g} s keeps it below {WARPING_WARNING:g})")
        sampled = float(np.sum(np.interp(bins, f, psd)) / period)
        total = float(integrate_samples(psd, f, knots))
        if lost <= NYQUIST_WARNING_FRACTION and abs(sampled / total - 1) > RESOLUTION_WARNING:
            out.append(f"the record's bins k / T (T = {period:.4g} s, 1 / T = {1 / period:.3g} Hz) hold "
                       f"{sampled / total:.3g} of the {name}'s variance: they do not resolve its spectrum "
                       "(a longer record does)")
    return out


def _realisation_spectrum(params: TrainParameters, force: BuffetingForce, n_t: int, dt: float):
    """FFT bins k = 1..(n_t - 1)//2 inside the band: frequencies (Hz) and S there."""
    period = n_t * dt
    bins = np.arange(1, (n_t - 1) // 2 + 1)
    f = bins / period
    lo, hi = force.band_hz(params)
    inside = (f >= lo) & (f <= hi)
    return bins[inside], f[inside], force.psd(params, f[inside])


@one_blas_thread      # a small Hermitian eigenproblem per frequency
def _correlated_coefficients(params: TrainParameters, force: BuffetingForce, f: np.ndarray, period: float,
                             rng: np.random.Generator) -> np.ndarray:
    """X_k (n_f, 2N) with E X_k X_k^H = 2 S_ff(f_k) / T: S_ff = L L^H (eigenvectors times the square
    roots of its eigenvalues) times independent complex Gaussians, in blocks of frequencies."""
    out = np.empty((f.size, 2 * params.n_cars), dtype=complex)
    block = max(1, 2**20 // (4 * params.n_cars**2))
    for start in range(0, f.size, block):
        cut = slice(start, start + block)
        values, vectors = np.linalg.eigh(field_csd(params, force, f[cut]))
        factor = vectors * np.sqrt(np.maximum(values, 0.0) / period)[:, None, :]
        normal = rng.standard_normal((2,) + out[cut].shape)
        out[cut] = np.einsum("kij,kj->ki", factor, normal[0] + 1j * normal[1])
    return out


def _realisation(params: TrainParameters, force: BuffetingForce, timepts: Any, seed: int, newmark: bool = False
                 ) -> tuple[np.ndarray, float, np.ndarray, list[str]]:
    """The checked times, their step, the generalized forces (n_t, 2N) and what the record leaves out
    (``newmark``: also what the simulation's time step does to it)."""
    check_params(params)
    if not isinstance(force, BuffetingForce):
        raise InputTypeError(f"force = {force!r} is not a BuffetingForce")
    timepts, dt = equally_spaced_times("timepts", timepts)
    seed = positive_int("seed", seed, minimum=0)
    n_t, n = timepts.size, params.n_cars
    require_count(f"timepts ({n_t} times for {2 * n} inputs)", n_t * 2 * n, BUFFETING_RECORD_VALUES, "values",
                  "shorten the record or lengthen the step")
    warnings = _record_coverage(params, force, n_t, dt, newmark)
    bins, f, spectrum = _realisation_spectrum(params, force, n_t, dt)
    rng = np.random.default_rng(seed)
    if force.coherence == "frozen":
        coefficients = np.sqrt(spectrum / (n_t * dt)) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
        columns = coefficients[:, None] * car_phasors(params, force, f).reshape(f.size, 2 * n) if f.size else \
            np.zeros((0, 2 * n), dtype=complex)
        if force.has_wake:
            wake = np.sqrt(force.wake_psd(params, f) / (n_t * dt)) * (rng.standard_normal(f.size)
                                                                       + 1j * rng.standard_normal(f.size))
            columns = columns + wake[:, None] * wake_vector(params, force).ravel()
    else:          # the wake's own part is in the cross-spectral matrix
        columns = _correlated_coefficients(params, force, f, n_t * dt, rng)
    out = np.empty((n_t, 2 * n))
    spectrum_row = np.zeros(n_t, dtype=complex)
    for column in range(2 * n):
        spectrum_row[:] = 0.0
        spectrum_row[bins] = columns[:, column]
        out[:, column] = (n_t * np.fft.ifft(spectrum_row)).real
    return timepts, dt, out, warnings


def buffeting_forces(params: TrainParameters, force: BuffetingForce, timepts: Any, *,
                     seed: int = 0) -> np.ndarray:
    """A seeded realisation of the field's generalized forces.

    The spectral representation on the record's own FFT grid, f_k = k / T
    (T = n_t dt, the record's length; bins below the Nyquist frequency and
    inside the force band; a step too long for the band loses the variance
    above the Nyquist frequency 1 / (2 dt): more than 1e-3 of it is a
    `RuntimeWarning`, more than half an `InputError`). For the frozen field
    the convected field is
    F(x, t) = Re sum_k X_k exp(i 2 pi f_k (t - t_0 - x / V_E)) with independent
    complex Gaussian X_k, E|X_k|^2 = 2 S(f_k) / T, so F is Gaussian,
    stationary and T-periodic with PSD S on the grid; each car's generalized
    forces are Re sum_k X_k a_j P_j(f_k) exp(i 2 pi f_k (t - t_0)) (P_j of
    Part 2 Eqs. 17 and 19 at lambda = V_E / f_k, a_j the field's amplitude on
    car j). For a Corcos field the vector of generalized forces at f_k is
    L_k xi_k with L_k L_k^H = S_ff(f_k) (`force_csd`) and xi_k independent
    complex Gaussians, E xi xi^H = 2 I / T. A wake load adds its own
    independent coefficients on the tail car. One inverse FFT per input.

    Parameters
    ----------
    params : TrainParameters
        The train (at its speed U).
    force : BuffetingForce
        The field (frozen or Corcos).
    timepts : array_like
        Equally spaced, increasing times, s.
    seed : int
        Seed of `numpy.random.default_rng`.

    Returns
    -------
    ndarray, shape (len(timepts), 2N)
        Fy_1, Mz_1, ..., Fy_N, Mz_N in N and N m.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, buffeting_forces, preset
    >>> p = preset("sakuma2008-table2")
    >>> u = buffeting_forces(p, BuffetingForce(), np.arange(0.0, 60.0, 0.01), seed=1)
    >>> u.shape, bool(np.array_equal(u, buffeting_forces(p, BuffetingForce(), np.arange(0.0, 60.0, 0.01), seed=1)))
    ((6000, 10), True)
    """
    _, _, out, warnings = _realisation(params, force, timepts, seed)
    for text in warnings:
        builtin_warnings.warn(f"buffeting_forces: {text}", RuntimeWarning, stacklevel=2)
    return out


@dataclass(frozen=True)
class BuffetingSimulation:
    """A simulated record of the train under a random field.

    ``timepts`` (n_t,), ``forces`` (n_t, 2N) the generalized forces,
    ``q``, ``qdot`` (n_t, 2N) the coordinates and their rates, and
    ``floor_accel_mps2`` (N, n_positions, n_t) the lateral floor acceleration
    at the points ``positions`` (zeta in ``position_zeta_m``). The record is
    one period of a T-periodic stationary realisation; the response is its
    periodic steady state to within ``transient_bound`` (the initial
    transient's decay e^{-sigma_min lead_in} after the lead-in ``lead_in_s``).

    Attributes
    ----------
    timepts : ndarray
        Times of the record, s, (n_t,).
    forces : ndarray
        Generalized forces Fy[j] (N), Mz[j] (N m), (n_t, 2N).
    q, qdot : ndarray
        Coordinates y_j (m), alpha_j (rad) and their rates (m/s, rad/s),
        (n_t, 2N).
    floor_accel_mps2 : ndarray
        Lateral floor acceleration at the floor points, m/s^2,
        (N, n_positions, n_t).
    positions : tuple of str
        Names of the floor points.
    position_zeta_m : ndarray
        Their positions zeta along each car from its centre, m,
        (n_positions, N).
    lead_in_s : float
        Time simulated from rest before ``timepts[0]``, s.
    transient_bound : float
        Bound e^{-sigma_min lead_in} on what is left of the initial transient
        (1).
    seed : int
        Seed of the random phases of the realisation.
    warnings : tuple of str
        What the record leaves out of the loads: the share of a load's
        variance above the Nyquist frequency 1 / (2 dt) (when above
        `NYQUIST_WARNING_FRACTION`), or bins k / T that do not resolve its
        spectrum.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, preset, simulate_buffeting
    >>> sim = simulate_buffeting(preset("sakuma2008-table2", n_cars=2), BuffetingForce(),
    ...                          np.arange(0.0, 30.0, 0.01), seed=3)
    >>> sim.floor_accel_mps2.shape, sim.transient_bound < 1e-3
    ((2, 3, 3000), True)
    """

    timepts: np.ndarray
    forces: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    floor_accel_mps2: np.ndarray
    positions: tuple[str, ...]
    position_zeta_m: np.ndarray
    lead_in_s: float
    transient_bound: float
    seed: int
    warnings: tuple[str, ...] = ()

    def y_rms(self) -> np.ndarray:
        """Sample RMS of each car's y over the record, m.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BuffetingForce, preset, simulate_buffeting
        >>> sim = simulate_buffeting(preset("sakuma2008-table2", n_cars=2), BuffetingForce(),
        ...                          np.arange(0.0, 20.0, 0.01))
        >>> sim.y_rms().shape
        (2,)
        """
        return np.sqrt(np.mean(self.q[:, 0::2] ** 2, axis=0))

    def a_wd_rms(self) -> np.ndarray:
        """Sample W_d-weighted RMS floor acceleration, m/s^2.

        Shape (N, n_positions).

        The record is one period of a periodic response, so W_d is applied
        as its periodic steady state (`trainss.apply_weighting` with
        ``periodic=True``): no filter transient.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BuffetingForce, preset, simulate_buffeting
        >>> sim = simulate_buffeting(preset("sakuma2008-table2", n_cars=2), BuffetingForce(),
        ...                          np.arange(0.0, 20.0, 0.01))
        >>> sim.a_wd_rms().shape
        (2, 3)
        """
        return np.sqrt(np.mean(apply_weighting(self.floor_accel_mps2, self.timepts, wd_weighting(),
                                               periodic=True) ** 2, axis=-1))

    def en12299(self, window_s: float = 5.0):
        """EN 12299 lateral comfort (a_YP95) of every car and floor point.

        Parameters
        ----------
        window_s : float
            RMS window, s (5 in EN 12299).

        Returns
        -------
        trainss.LateralComfort
            Arrays of shape (N, n_positions[, n_windows]).

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BuffetingForce, preset, simulate_buffeting
        >>> sim = simulate_buffeting(preset("sakuma2008-table2", n_cars=2), BuffetingForce(),
        ...                          np.arange(0.0, 60.0, 0.01))
        >>> sim.en12299().a_p95_mps2.shape
        (2, 3)
        """
        return en12299_lateral_comfort(self.floor_accel_mps2, self.timepts, window_s=window_s, periodic=True)


def simulate_buffeting(params: TrainParameters, force: BuffetingForce, timepts: Any, *, seed: int = 0,
                       positions: Mapping[str, Any] | None = None, lead_in_s: float | None = None,
                       without: Iterable[str] | str = ()) -> BuffetingSimulation:
    """Time response to a realisation of the field.

    The forces of `buffeting_forces` are T-periodic, so the train is started
    from rest ``lead_in_s`` before ``timepts[0]`` under the same periodic
    forces and integrated by `trainss.solvers.integrate` (Newmark average
    acceleration, banded: O(N) per step); the floor accelerations are
    M^{-1}(f - C q' - K q) at every step, which the Newmark rule satisfies.

    Parameters
    ----------
    params : TrainParameters
        The train (at its speed U).
    force : BuffetingForce
        The field (frozen or Corcos).
    timepts : array_like
        Equally spaced, increasing times of the record, s.
    seed : int
        Seed of the realisation.
    positions : mapping, optional
        Floor points as in `buffeting_response`.
    lead_in_s : float, optional
        Time integrated before the record (>= 0); default 8 / sigma_min
        (sigma_min the slowest decay rate of the modes), at most 4 T. Lead-in
        and record together hold at most 5e7 values (steps times 2N).
    without : iterable of str
        Term groups switched off.

    Returns
    -------
    BuffetingSimulation
        Its ``warnings`` say what the record leaves out: a step dt whose
        Nyquist frequency 1 / (2 dt) leaves more than 1e-3 of a load's
        variance above it (more than half is refused: `trainss.InputError`).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import BuffetingForce, preset, simulate_buffeting
    >>> sim = simulate_buffeting(preset("sakuma2008-table2"), BuffetingForce(), np.arange(0.0, 30.0, 0.01))
    >>> sim.q.shape
    (3000, 10)
    """
    check_paper_car(params, "simulate_buffeting", "its floor points are the paper car's body line")
    names, zeta = floor_points(params, positions)
    timepts, dt, forces, warnings = _realisation(params, force, timepts, seed, newmark=True)
    mats = assemble(params, without=without, sparse=True)
    period = timepts.size * dt
    spectrum = train_spectrum(params, mats, without)
    if not spectrum.stable:
        raise InputError(f"at U = {params.U:g} m/s {spectrum.no_response()}")
    slowest = -spectrum.abscissa
    longest = BUFFETING_RECORD_VALUES / (2 * params.n_cars) - timepts.size
    if lead_in_s is None:
        lead_in_s = min(8.0 / slowest, 4 * period, max(longest, 0.0) * dt)
    lead_in_s = real_scalar("lead_in_s", lead_in_s, low=0.0, high=max(longest, 0.0) * dt, unit="s")
    n_lead = int(math.ceil(lead_in_s / dt))
    order = np.arange(-n_lead, timepts.size) % timepts.size
    traj = integrate(mats, forces[order], timepts[0] + dt * np.arange(-n_lead, timepts.size))
    q, qdot = traj.q[n_lead:], traj.qdot[n_lead:]
    rhs = (mats.B @ forces.T) - mats.C @ qdot.T - mats.K @ q.T
    accel = spla.splu(mats.M.tocsc()).solve(np.ascontiguousarray(rhs))
    floor = accel[0::2][:, None, :] + zeta.T[:, :, None] * accel[1::2][:, None, :]
    return BuffetingSimulation(timepts=timepts, forces=forces, q=q, qdot=qdot, floor_accel_mps2=floor,
                               positions=names, position_zeta_m=zeta, lead_in_s=n_lead * dt,
                               transient_bound=float(math.exp(-slowest * n_lead * dt)), seed=int(seed),
                               warnings=tuple(warnings))
