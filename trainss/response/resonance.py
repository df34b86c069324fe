"""Resonance: the speeds where the force meets a free wave (`resonance_speeds`) and one car's amplitude
over speed (`resonance_sweep`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from .._arguments import check_instance, check_params
from .._checks import car_index, force_speeds, one_of, real_points, time_grid
from .._limits import MAX_PHASE
from .._validity import tunnel_clearance, validity_warning
from ..errors import InputError
from ..forcing import TravellingForce, generalized_forces
from ..model import assemble, coordinate_layout, first_order
from ..parameters import TrainParameters
from ..plots import plot_resonance_speeds, plot_resonance_sweep
from ..solvers import integrate_sinusoidal
from ..waves import dispersion
from .simulation import SIMULATION_METHODS, paper_time_step
from .steady import check_window, force_omega, resonance_reason, resonant_response

__all__ = ["ResonanceSweep", "ResonanceSpeeds", "resonance_sweep", "resonance_speeds"]


@dataclass(frozen=True)
class ResonanceSpeeds:
    """Speeds V_E at which a force of a wavelength hits a free wave.

    The paper calls them critical speeds; `CriticalSpeeds` is an alias.

    Attributes
    ----------
    wavelengths : ndarray, shape (n_wavelengths,)
        Force wavelengths lambda_E, m.
    wavenumber : ndarray, shape (n_wavelengths,)
        k_E = 2 pi l_car / lambda_E folded into (-pi, pi] (the aliasing of a
        sampled wave), rad per car.
    speeds : ndarray, shape (n_wavelengths, n_branches)
        V_E = lambda_E Re(omega_n(k_E)) / 2 pi of every branch with
        Re(omega_n) > 0, ascending, NaN-padded, m/s (the paper's car has two
        such branches, a bogie car one per mode of its cell).
    f_hz : ndarray, shape (n_wavelengths, n_branches)
        The same branches' Re(omega_n)/2 pi, Hz (``frequency_hz`` is an alias).

    Examples
    --------
    >>> from trainss import preset, resonance_speeds
    >>> cs = resonance_speeds(preset("sakuma2008-table3"), [50.0, 100.0])
    >>> [round(float(v), 1) for v in cs.speeds[:, 0]]
    [35.3, 69.8]
    """

    wavelengths: np.ndarray
    wavenumber: np.ndarray
    speeds: np.ndarray
    f_hz: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        """Alias of `f_hz`, Hz."""
        return self.f_hz

    def within(self, lo: float, hi: float, index: int = 0) -> np.ndarray:
        """Resonance speeds of wavelength ``index`` in [lo, hi], m/s.

        Parameters
        ----------
        lo, hi : float
            The speed range, m/s (both ends included).
        index : int
            Index of the wavelength in `wavelengths` (0-based).

        Examples
        --------
        >>> from trainss import preset, resonance_speeds
        >>> resonance_speeds(preset("sakuma2008-table3"), [50.0]).within(0, 50).round(2)
        array([35.35])
        """
        v = self.speeds[index]
        return v[np.isfinite(v) & (v >= lo) & (v <= hi)]

    def plot(self, ax=None):
        """Resonance speed of every branch versus wavelength.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_resonance_speeds`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import preset, resonance_speeds
        >>> resonance_speeds(preset("sakuma2008-table3"), [40.0, 50.0]).plot().axes[0, 0].get_ylabel()
        'resonance speed $V_E$ [m/s]'
        """
        return plot_resonance_speeds(self, ax=ax)


def resonance_speeds(params: TrainParameters, wavelengths: Any, *,
                     without: Iterable[str] | str = ()) -> ResonanceSpeeds:
    """Resonant force speeds V_E (m/s): (omega_E, k_E) on a free wave.

    The force on car j goes as exp(i(omega_E t - k* L_j)), a Bloch wave of
    k_E = k* l_car per car; it resonates with branch n when
    omega_E = Re omega_n(k_E) (`trainss.waves.dispersion`), i.e.
    V_E = lambda_E Re omega_n(k_E) / 2 pi: where the line omega = c k
    (c = V_E / l_car per car) meets a branch. Needs equal cars. A bogie
    train has a branch per mode of its cell (a body with its frames); the
    frames' branches lie at their own, far higher, frequencies. The paper calls
    them critical speeds; `critical_speeds` is an alias.

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (identical cars and joints).
    wavelengths : array_like
        Force wavelengths lambda_E, m (> 0).
    without : iterable of str
        Term groups switched off (see `trainss.model`).

    Returns
    -------
    ResonanceSpeeds

    Examples
    --------
    >>> from trainss import preset, resonance_speeds
    >>> cs = resonance_speeds(preset("sakuma2008-table1-vacuum", k_theta=3.0e7), [50.0])
    >>> [round(float(v), 2) for v in cs.speeds[0]]  # 2 l_car f at k = pi
    [35.57, 75.43]
    """
    check_params(params)
    if not params.is_uniform:
        raise InputError("resonance_speeds needs identical cars and joints (a periodic train); "
                         "per-car or per-joint tuples were given")
    wavelengths = real_points("wavelengths", wavelengths, low=0.0, low_open=True, unit="m")
    car_length = float(params.per_car("car_length")[0])
    with np.errstate(over="ignore"):
        cycles = car_length / wavelengths
    if not np.all(2 * np.pi * cycles < MAX_PHASE):
        raise InputError(f"wavelengths = {float(wavelengths[~(2 * np.pi * cycles < MAX_PHASE)][0])!r} m is too "
                         f"short: a phase per car beyond {MAX_PHASE:g} rad keeps no digits")
    k = np.angle(np.exp(2j * np.pi * cycles))
    kwargs = {"without": without} if without else {}
    omega = np.asarray(dispersion(params, k, **kwargs).omega)
    real = np.where(omega.real > 0, omega.real, np.nan)
    real = np.sort(real, axis=1)
    keep = np.any(np.isfinite(real), axis=0)
    real = real[:, keep]
    with np.errstate(over="ignore", invalid="ignore"):
        speeds = real * wavelengths[:, None] / (2 * np.pi)
    if np.any(np.isinf(speeds)):
        raise InputError(f"wavelengths up to {float(wavelengths.max())!r} m give resonance speeds beyond double "
                         "precision")
    return ResonanceSpeeds(wavelengths=wavelengths, wavenumber=k, speeds=speeds, f_hz=real / (2 * np.pi))


CriticalSpeeds = ResonanceSpeeds
"""Alias of `ResonanceSpeeds` (the paper's name, "critical speeds")."""
critical_speeds = resonance_speeds
"""Alias of `resonance_speeds` (the paper's name, "critical speeds")."""


@dataclass(frozen=True)
class ResonanceSweep:
    """Amplitude of one car versus V_E on a peak-refined grid.

    ``speeds`` (m/s) is the union of the requested grid, clusters around the
    resonance speeds, and the refined peaks; ``amplitude`` is |y_car| (m) there.
    ``peak_speeds`` / ``peak_amplitudes`` are the refined local maxima, largest
    first. ``transient_speeds`` / ``transient_maximum`` hold max_t |y_car(t)|
    over a simulated window (Part 2 Fig. 18) when one was asked for.
    ``clearance_m`` is the tunnel clearance R* - a; `warning` says when an
    amplitude exceeds it (outside the linear model).

    Attributes
    ----------
    car : int
        The car whose amplitude is swept (1..N).
    wavelength : float
        Force wavelength lambda_E, m.
    speeds : ndarray
        Force speeds V_E of the refined grid, m/s.
    amplitude : ndarray
        Steady-state |y_car| at ``speeds``, m.
    peak_speeds, peak_amplitudes : ndarray
        Refined local maxima: their speeds (m/s) and amplitudes (m), largest
        first.
    resonance_speeds : ndarray
        Free-wave resonance speeds within the grid's range, m/s
        (`resonance_speeds`; ``critical_speeds`` is an alias).
    transient_speeds, transient_maximum : ndarray
        Speeds (m/s) of the simulated window and max_t |y_car(t)| there (m);
        empty when no window was simulated.
    clearance_m : float
        Tunnel clearance R* - a, m (inf in open air).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TravellingForce, preset, resonance_sweep
    >>> s = resonance_sweep(preset("sakuma2008-table3"), TravellingForce(wavelength=100.0),
    ...                     np.arange(60.0, 80.0, 1.0))
    >>> round(s.peak_speed, 1), [round(float(v), 1) for v in s.resonance_speeds]
    (69.4, [69.8])
    """

    car: int
    wavelength: float
    speeds: np.ndarray
    amplitude: np.ndarray
    peak_speeds: np.ndarray
    peak_amplitudes: np.ndarray
    resonance_speeds: np.ndarray
    transient_speeds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    transient_maximum: np.ndarray = field(default_factory=lambda: np.zeros(0))
    clearance_m: float = math.inf

    @property
    def critical_speeds(self) -> np.ndarray:
        """Alias of `resonance_speeds`, m/s."""
        return self.resonance_speeds

    @property
    def warning(self) -> str:
        """Where the amplitude leaves the linear model ("" within range).

        Examples
        --------
        >>> from trainss import TravellingForce, preset, resonance_sweep
        >>> p = preset("sakuma2008-table3")
        >>> resonance_sweep(p, TravellingForce(wavelength=50.0), [20.0, 25.0], refine=False).warning
        ''
        >>> resonance_sweep(p, TravellingForce(wavelength=50.0), [34.0, 36.0]).warning[:26]
        'outside the linear model: '
        """
        largest = np.concatenate([self.amplitude, self.transient_maximum])
        largest = largest[np.isfinite(largest)]
        if not largest.size:
            return ""
        return validity_warning(float(largest.max()), self.clearance_m, what=f"car {self.car} amplitude")

    def _peak(self) -> tuple[float, float]:
        if self.peak_speeds.size:
            return float(self.peak_speeds[0]), float(self.peak_amplitudes[0])
        i = int(np.argmax(self.amplitude))  # no maximum inside the range: the largest on it
        return float(self.speeds[i]), float(self.amplitude[i])

    @property
    def peak_speed(self) -> float:
        """V_E of the largest peak (m/s); without a peak inside the range, of the largest amplitude."""
        return self._peak()[0]

    @property
    def peak_amplitude(self) -> float:
        """|y_car| at `peak_speed`, m (inf at an undamped resonance hit exactly)."""
        return self._peak()[1]

    @property
    def peak_reason(self) -> str:
        """What the peak is when it is not a finite maximum inside the range ("" when it is).

        Examples
        --------
        >>> from trainss import TravellingForce, preset, resonance_sweep
        >>> resonance_sweep(preset("sakuma2008-table3"), TravellingForce(wavelength=100.0), [5.0]).peak_reason
        'no resonance peak inside the range: the largest amplitude on it, at V_E = 5 m/s'
        """
        speed, amplitude = self._peak()
        if math.isinf(amplitude):
            return resonance_reason(speed)
        if not np.any(self.amplitude > 0):
            return "the amplitude is zero at every speed of the range"
        if not self.peak_speeds.size:
            return f"no resonance peak inside the range: the largest amplitude on it, at V_E = {speed:.6g} m/s"
        return ""

    def to_dict(self) -> dict:
        """JSON-ready dict: peak, resonance speeds and the curve.

        ``curve`` is ``[[V_E, amplitude], ...]`` in m/s and m; the resonance
        speeds are ``resonance_speeds_mps`` (``critical_speeds_mps``, their
        first spelling, is kept beside it).

        Examples
        --------
        >>> from trainss import TravellingForce, preset, resonance_sweep
        >>> s = resonance_sweep(preset("sakuma2008-table3"), TravellingForce(wavelength=50.0),
        ...                     [34.0, 35.0, 36.0])
        >>> sorted(s.to_dict())[:4]
        ['car', 'critical_speeds_mps', 'curve', 'peak_amplitude_m']
        """
        data = {"car": self.car, "wavelength_m": self.wavelength,
                "peak_speed_mps": self.peak_speed, "peak_amplitude_m": self.peak_amplitude,
                "peak_reason": self.peak_reason or None,
                "peaks": [[float(v), float(a)] for v, a in zip(self.peak_speeds, self.peak_amplitudes)],
                "resonance_speeds_mps": self.resonance_speeds.tolist(),
                "critical_speeds_mps": self.resonance_speeds.tolist(),
                "curve": np.column_stack([self.speeds, self.amplitude]).tolist(),
                "warning": self.warning or None}
        if self.transient_speeds.size:
            data["transient_maximum"] = np.column_stack(
                [self.transient_speeds, self.transient_maximum]).tolist()
        return data

    def to_xarray(self):
        """`xarray.Dataset` of the amplitude over speed.

        Examples
        --------
        >>> from trainss import TravellingForce, preset, resonance_sweep
        >>> s = resonance_sweep(preset("sakuma2008-table3"), TravellingForce(wavelength=50.0), [34.0, 36.0],
        ...                     refine=False)
        >>> s.to_xarray().sizes["speed"]
        2
        """
        import xarray as xr

        return xr.Dataset({"amplitude": (("speed",), self.amplitude, {"units": "m"})},
                          coords={"speed": ("speed", self.speeds, {"units": "m/s"})},
                          attrs={"car": self.car, "wavelength_m": self.wavelength,
                                 "peak_speed_mps": self.peak_speed,
                                 "resonance_speeds_mps": self.resonance_speeds.tolist(),
                                 "critical_speeds_mps": self.resonance_speeds.tolist()})

    def plot(self, ax=None):
        """|y_car| versus V_E (log scale) with the resonances marked.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_resonance_sweep`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import TravellingForce, preset, resonance_sweep
        >>> s = resonance_sweep(preset("sakuma2008-table3"), TravellingForce(wavelength=50.0),
        ...                     [34.0, 35.0, 36.0])
        >>> s.plot().axes[0, 0].get_xlabel()
        'force speed $V_E$ [m/s]'
        """
        return plot_resonance_sweep(self, ax=ax)


def _peak_clusters(centres: np.ndarray, lo: float, hi: float, half_width: float = 0.02,
                   count: int = 81) -> np.ndarray:
    """Speeds clustered geometrically around each centre (fine near it)."""
    offsets = np.sinh(np.linspace(-6, 6, count)) / np.sinh(6) * half_width
    grid = (centres[:, None] * (1 + offsets[None, :])).ravel()
    return grid[(grid >= lo) & (grid <= hi)]


def resonance_sweep(params: TrainParameters, force: TravellingForce, speeds: Any, car: int = 3, *,
                    refine: bool = True, timepts: Any = None, method: str = "exact",
                    without: Iterable[str] | str = ()) -> ResonanceSweep:
    """Amplitude of one car versus force speed V_E, peaks refined.

    The aerodynamic damping of an undamped train is ~1e-4, so a peak is a few
    1e-4 of its speed wide: the grid gets clusters around the resonance speeds
    (`resonance_speeds`) and around every local maximum, and each maximum is
    refined by bounded scalar optimisation of |y_car(V_E)|.

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (a bogie train: |y| of the body's centre of gravity).
    force : TravellingForce
        The force; only its wavelength and C_E matter here.
    speeds : array_like
        Requested grid of V_E, m/s (> 0).
    car : int
        Car index, 1..N.
    refine : bool
        Add the cluster points and refine peaks.
    timepts : array_like, optional
        A simulation window (s): also compute max_t |y_car(t)| from rest at
        every requested speed, as Part 2 Fig. 18.
    method : {"exact", "rk4"}
        Integrator for the simulated window (see `simulate`).
    without : iterable of str
        Term groups switched off in the matrices.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TravellingForce, preset, resonance_sweep
    >>> p = preset("sakuma2008-table3")
    >>> sweep = resonance_sweep(p, TravellingForce(wavelength=50.0), np.arange(20, 50, 0.5))
    >>> 34 < sweep.peak_speed < 36
    True
    """
    check_params(params)
    check_instance("force", force, TravellingForce, "give a trainss.TravellingForce(wavelength=...)")
    speeds = force_speeds("speeds", speeds)
    car = car_index("car", car, params.n_cars)
    one_of("method", method, SIMULATION_METHODS)
    force = force.resolve(params)
    wavelength = force.wavelength
    assert wavelength is not None  # resolve sets wavelength, speed and frequency
    lo, hi = float(speeds.min()), float(speeds.max())
    # the free-wave prediction exists for a periodic train only
    resonant = (resonance_speeds(params, [wavelength], without=without).within(lo, hi)
                if params.is_uniform else np.zeros(0))
    mats = assemble(params, without=without, sparse=True)
    phasors = generalized_forces(params, force)
    index = int(coordinate_layout(params).y[car - 1])

    def amplitude(v: ArrayLike) -> np.ndarray:
        return np.abs(resonant_response(mats, force_omega(v, wavelength), phasors)[:, index])

    grid = np.unique(np.concatenate([speeds, _peak_clusters(resonant, lo, hi)])) if refine else speeds
    amp = amplitude(grid)
    peaks = []
    if grid.size >= 3:
        interior = np.nonzero((amp[1:-1] > amp[:-2]) & (amp[1:-1] >= amp[2:]))[0] + 1
        for i in interior:
            if refine and np.isfinite(amp[i]):
                best = scipy.optimize.minimize_scalar(
                    lambda v: -amplitude([v])[0], bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                    options={"xatol": 1e-10 * grid[i]})
                v_peak, a_peak = float(best.x), float(-best.fun)
                if a_peak < amp[i]:
                    v_peak, a_peak = float(grid[i]), float(amp[i])
            else:
                v_peak, a_peak = float(grid[i]), float(amp[i])
            peaks.append((v_peak, a_peak))
    peaks.sort(key=lambda pa: -pa[1])
    peak_v = np.array([p[0] for p in peaks])
    peak_a = np.array([p[1] for p in peaks])
    if refine and peak_v.size:
        grid = np.concatenate([grid, peak_v])
        amp = np.concatenate([amp, peak_a])
        order = np.argsort(grid)
        grid, amp = grid[order], amp[order]
    transient_max = np.zeros(0)
    transient_speeds = np.zeros(0)
    if timepts is not None:
        timepts = time_grid("timepts", timepts, equally_spaced=method == "exact")
        A, B = first_order(mats)
        dt = paper_time_step(params) if method == "rk4" else None
        check_window(float(force_omega(speeds, wavelength).max()), timepts, dt)
        states = integrate_sinusoidal(A, B, phasors, 2 * np.pi * speeds / wavelength, timepts,
                                      method=method, dt=dt)
        transient_speeds = speeds
        transient_max = np.abs(states[:, index, :]).max(axis=1)
    return ResonanceSweep(car=car, wavelength=wavelength, speeds=grid, amplitude=amp,
                          peak_speeds=peak_v, peak_amplitudes=peak_a, resonance_speeds=resonant,
                          transient_speeds=transient_speeds, transient_maximum=transient_max,
                          clearance_m=tunnel_clearance(params))
