"""The travelling aerodynamic force of Part 2 Section 3.1 and its generalized forces.

The force per unit length along the train is F(x, t) = F_E cos(k* x - omega_E t)
with x the distance from the head, k* = 2 pi / lambda_E, F_E = C_E rho_f a U^2 / 2
(Part 2 Eq. 10): a sinusoid convected from head to tail at V_E = omega_E / k*.
Its virtual work on car j, whose body line is y_j + zeta alpha_j for zeta in
[-l_j*, l_j*] around the centre at L_j (Part 2 Eq. 13), gives the lateral force
and yaw moment of Eqs. (14)-(15), exact for cars of unequal length.

As phasors, f(t) = Re(f_hat exp(i omega_E t)) with

    Fy_hat_j = (2 F_E / k*) sin(k* l_j*) exp(-i k* L_j)
    Mz_hat_j = i (2 F_E / k*) [l_j* cos(k* l_j*) - sin(k* l_j*) / k*] exp(-i k* L_j)

so adjacent equal cars see a phase lag k* l_car = 2 pi l_car / lambda_E.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from ._arguments import check_instance, check_params
from ._checks import car_index, force_speeds, one_of, positive_int, real_points, real_scalar
from ._limits import MAX_PHASE
from .errors import InputError
from .parameters import TrainParameters
from .plots import plot_force_amplitudes

__all__ = ["TravellingForce", "ForceAmplitudes", "generalized_forces", "force_amplitudes",
           "force_zero_wavelengths", "force_signals", "entry_times", "DEFAULT_STROUHAL",
           "DEFAULT_SPEED_RATIO", "ENTRY_MODES"]

DEFAULT_STROUHAL = 0.1
"""St = 2 a f_E / U of the running tests (Part 2 Section 3.1.1)."""

DEFAULT_SPEED_RATIO = 0.8
"""V_E / U: the coherent structures move at about 80 % of the train speed."""

ENTRY_MODES = ("all", "tunnel")

_CONSISTENCY_RTOL = 1e-9


@dataclass(frozen=True)
class TravellingForce:
    """A sinusoidal aerodynamic force travelling from head to tail.

    Any two of ``wavelength``, ``speed`` and ``frequency`` fix the third.
    ``strouhal`` stands for the frequency (f_E = St U / (2 a)) and
    ``speed_ratio`` for the speed (V_E = speed_ratio U). When fewer than two
    are given, the paper's running-test values fill in: first St = 0.1, then
    V_E = 0.8 U. `resolve` does this for a given train.

    Parameters
    ----------
    wavelength : float, optional
        lambda_E in m (> 0).
    speed : float, optional
        Travelling speed V_E in m/s (> 0, head toward tail).
    frequency : float, optional
        f_E in Hz (> 0).
    C_E : float
        Force coefficient, F_E = C_E rho_f a U^2 / 2 per unit length (>= 0).
    strouhal : float, optional
        St = 2 a f_E / U (> 0).
    speed_ratio : float, optional
        V_E / U (> 0).

    Examples
    --------
    >>> from trainss import TravellingForce, preset
    >>> force = TravellingForce(wavelength=30.0).resolve(preset("sakuma2008-table2"))
    >>> round(force.frequency, 4), round(force.speed, 2)
    (2.8898, 86.69)
    >>> TravellingForce(wavelength=50.0, speed=37.0).resolve(preset("sakuma2008-table3")).frequency
    0.74
    """

    wavelength: float | None = None
    speed: float | None = None
    frequency: float | None = None
    C_E: float = 0.06
    strouhal: float | None = None
    speed_ratio: float | None = None

    def __post_init__(self) -> None:
        units = {"wavelength": "m", "speed": "m/s", "frequency": "Hz", "strouhal": "",
                 "speed_ratio": ""}
        for name, unit in units.items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, real_scalar(name, value, low=0.0, low_open=True, unit=unit))
        object.__setattr__(self, "C_E", real_scalar("C_E", self.C_E, low=0.0))

    @property
    def is_resolved(self) -> bool:
        """True when wavelength, speed and frequency are all set."""
        return None not in (self.wavelength, self.speed, self.frequency)

    def resolve(self, params: TrainParameters) -> TravellingForce:
        """A copy with wavelength, speed and frequency all set.

        Raises ``ValueError`` naming the field when the given values are
        inconsistent, or when St or V_E/U is needed but the train speed is 0.

        Parameters
        ----------
        params : TrainParameters
            The train: its speed U (m/s) and radius a (m) turn ``strouhal`` and
            ``speed_ratio`` into a frequency and a speed.

        Examples
        --------
        >>> from trainss import TravellingForce, preset
        >>> f = TravellingForce(speed_ratio=0.8).resolve(preset("sakuma2008-table2"))
        >>> round(f.wavelength, 2)  # 0.8 * 2a / St
        28.32
        """
        U, a = params.U, params.radius

        def needs_speed(name: str) -> None:
            if U <= 0:
                raise InputError(f"{name} = {getattr(self, name)!r} needs a moving train; "
                                 f"U = {U!r} m/s, allowed range (0, inf)")

        speed, frequency = self.speed, self.frequency
        if self.speed_ratio is not None:
            needs_speed("speed_ratio")
            speed = _merge("speed", speed, "speed_ratio", self.speed_ratio * U)
        if self.strouhal is not None:
            needs_speed("strouhal")
            frequency = _merge("frequency", frequency, "strouhal", self.strouhal * U / (2 * a))
        wavelength = self.wavelength
        given = sum(v is not None for v in (wavelength, speed, frequency))
        if given < 2 and frequency is None:
            if U <= 0:
                raise InputError("the default St = 0.1 needs a moving train (U = 0): give two of "
                                 "wavelength, speed and frequency")
            frequency = DEFAULT_STROUHAL * U / (2 * a)
            given += 1
        if given < 2:
            if U <= 0:
                raise InputError("the default V_E = 0.8 U needs a moving train (U = 0): give two of "
                                 "wavelength, speed and frequency")
            speed = DEFAULT_SPEED_RATIO * U
        # at least two of the three are set by now
        if wavelength is None:
            assert speed is not None and frequency is not None
            wavelength = speed / frequency
        elif speed is None:
            assert frequency is not None
            speed = frequency * wavelength
        elif frequency is None:
            frequency = speed / wavelength
        else:
            _merge("speed", speed, "frequency * wavelength", frequency * wavelength)
        return dataclasses.replace(self, wavelength=wavelength, speed=speed, frequency=frequency)

    def _resolved_frequency(self) -> float:
        if self.wavelength is None or self.speed is None or self.frequency is None:
            raise InputError("this force is not fully specified; call force.resolve(params) first")
        return self.frequency

    @property
    def omega(self) -> float:
        """Angular frequency omega_E = 2 pi V_E / lambda_E, rad/s."""
        return 2 * math.pi * self._resolved_frequency()

    @property
    def wavenumber(self) -> float:
        """k* = 2 pi / lambda_E, rad/m."""
        if self.wavelength is None:
            raise InputError("wavelength is not set")
        return 2 * math.pi / self.wavelength

    @property
    def period(self) -> float:
        """1 / f_E, s."""
        return 1.0 / self._resolved_frequency()

    def amplitude(self, params: TrainParameters) -> float:
        """F_E = C_E rho_f a U^2 / 2, the force per unit length, N/m.

        Parameters
        ----------
        params : TrainParameters
            The train (its fluid density, radius and speed).

        Examples
        --------
        >>> from trainss import TravellingForce, preset
        >>> round(TravellingForce(wavelength=30.0).amplitude(preset("sakuma2008-table2")), 1)
        683.5
        """
        return 0.5 * self.C_E * params.rho_f * params.radius * params.U**2

    def phase_lag_cycles(self, car_length: float) -> float:
        """Lag l_car / lambda_E between adjacent cars, cycles mod 1.

        Parameters
        ----------
        car_length : float
            Car length l_car, m.

        Examples
        --------
        >>> from trainss import TravellingForce
        >>> round(TravellingForce(wavelength=30.0).phase_lag_cycles(25.0), 4)
        0.8333
        """
        if self.wavelength is None:
            raise InputError("wavelength is not set")
        return float(np.mod(car_length / self.wavelength, 1.0))

    def to_dict(self) -> dict:
        """Fields as a plain dict (SI).

        Examples
        --------
        >>> from trainss import TravellingForce
        >>> TravellingForce(wavelength=30.0).to_dict()["wavelength"]
        30.0
        """
        return dataclasses.asdict(self)


def _merge(name: str, value: float | None, source: str, derived: float) -> float:
    if value is None:
        return derived
    if not math.isclose(value, derived, rel_tol=_CONSISTENCY_RTOL):
        raise InputError(f"{name} = {value!r} is inconsistent with {source} (which gives {derived!r})")
    return value


def _car_shape_factors(half_lengths: np.ndarray, k: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Integrals of exp(-i k zeta) and zeta exp(-i k zeta) over [-l, l].

    Written in x = k l as 2 l sin(x)/x and 2i l^2 (x cos x - sin x)/x^2, so that
    no power of k divides: a wavelength of 1e300 m has x = 1e-298, whose k x
    underflowed to 0 (0/0 = NaN) in the form 2i l (x cos x - sin x)/(x k).
    """
    x = k * half_lengths
    lateral = 2 * half_lengths * np.sinc(x / np.pi)
    # (x cos x - sin x)/x^2 loses every digit to cancellation as x -> 0: its series there
    small = np.abs(x) < 0.05
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # each form is kept where it holds
        x2 = x * x
        series = -x * (1 / 3 - x2 * (1 / 30 - x2 * (1 / 840 - x2 / 45360)))
        direct = (np.cos(x) - np.sin(x) / x) / x
    yaw = 2j * half_lengths**2 * np.where(small, series, direct)
    return lateral, yaw


def generalized_forces(params: TrainParameters, force: TravellingForce,
                       speeds: Any = None) -> np.ndarray:
    """Input phasors f_hat = (Fy_1, Mz_1, ..., Fy_N, Mz_N), N and N m.

    f(t) = Re(f_hat exp(i omega_E t)) with omega_E = 2 pi V_E / lambda_E;
    Part 2 Eqs. (14)-(15), exact for unequal car lengths.

    Parameters
    ----------
    params : TrainParameters
        The train (car lengths, radius, fluid density, speed U).
    force : TravellingForce
        The force (resolved against ``params`` here).
    speeds : array_like, optional
        Force speeds V_E in m/s that override ``force.speed``. The phasors do
        not depend on V_E (only omega_E does), so each row is the same.

    Returns
    -------
    ndarray, complex, shape (2N,) or (n_speeds, 2N)

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TravellingForce, generalized_forces, preset
    >>> f = generalized_forces(preset("sakuma2008-table2"), TravellingForce(wavelength=25.0))
    >>> f.shape, bool(np.allclose(f[0::2], 0, atol=1e-9))
    ((10,), True)
    >>> round(float(abs(f[1])))  # yaw moment amplitude, N m
    67991
    """
    check_params(params)
    check_instance("force", force, TravellingForce, "give a trainss.TravellingForce(wavelength=...)")
    force = force.resolve(params)
    if speeds is not None:
        speeds = force_speeds("speeds", speeds)
    half = params.per_car("car_length") / 2
    k = force.wavenumber
    amplitude, centres = force.amplitude(params), params.car_centres()
    if not math.isfinite(amplitude):
        raise InputError(f"the force per length F_E = C_E rho_f a U^2/2 overflows (C_E = {force.C_E:g}, "
                         f"rho_f = {params.rho_f:g} kg/m^3, a = {params.radius:g} m, U = {params.U:g} m/s)")
    if not k * float(centres[-1] + half[-1]) < MAX_PHASE:
        raise InputError(f"wavelength = {force.wavelength!r} m is too short for a {params.train_length:g} m train: "
                         f"its phase k* L along the train (> {MAX_PHASE:g} rad) keeps no digits")
    lateral, yaw = _car_shape_factors(half, k)
    travel = amplitude * np.exp(-1j * k * centres)
    phasors = np.empty(2 * params.n_cars, dtype=complex)
    phasors[0::2] = lateral * travel
    phasors[1::2] = yaw * travel
    if speeds is None:
        return phasors
    return np.broadcast_to(phasors, (speeds.size, phasors.size)).copy()


@dataclass(frozen=True)
class ForceAmplitudes:
    """Signed force and moment amplitudes of a car versus wavelength.

    ``lateral`` (N) multiplies cos(k* L_j - omega_E t) and ``yaw`` (N m)
    multiplies sin(k* L_j - omega_E t), as Part 2 Eqs. (17) and (19).

    Attributes
    ----------
    wavelength : ndarray
        Force wavelengths lambda_E, m.
    lateral : ndarray
        Lateral force amplitude of the car at each wavelength, N.
    yaw : ndarray
        Yaw moment amplitude of the car at each wavelength, N m.
    car_length : float
        Length of the car, m.
    force_per_length : float
        F_E, the force per unit length the amplitudes are for, N/m.

    Examples
    --------
    >>> from trainss import force_amplitudes, preset
    >>> amp = force_amplitudes(preset("sakuma2008-table2"), [25.0, 30.0])
    >>> round(float(abs(amp.lateral[0])), 6), round(float(amp.yaw[1]))
    (0.0, -86241)
    """

    wavelength: np.ndarray
    lateral: np.ndarray
    yaw: np.ndarray
    car_length: float
    force_per_length: float

    def scaled(self, reference_wavelength: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
        """Both amplitudes over their magnitudes at a reference length.

        Part 2 Fig. 10 scales its axes so, with 30 m as the reference.

        Parameters
        ----------
        reference_wavelength : float
            Wavelength (m) at which both amplitudes are scaled to magnitude 1.

        Examples
        --------
        >>> from trainss import force_amplitudes, preset
        >>> lateral, yaw = force_amplitudes(preset("sakuma2008-table2"), [30.0]).scaled(30.0)
        >>> float(lateral[0]), float(yaw[0])
        (1.0, -1.0)
        """
        ref = _amplitudes_for_length(self.car_length, np.array([reference_wavelength]),
                                     self.force_per_length)
        return self.lateral / abs(ref[0][0]), self.yaw / abs(ref[1][0])

    def plot(self, ax=None, reference_wavelength: float = 30.0):
        """Draw Fig. 10: both amplitudes scaled to their values at 30 m.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).
        reference_wavelength : float
            Wavelength (m) at which both curves are scaled to magnitude 1.

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_force_amplitudes`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import force_amplitudes, preset
        >>> cplt = force_amplitudes(preset("sakuma2008-table2"), [20.0, 30.0]).plot()
        >>> len(cplt.legend[0, 0].get_texts())
        2
        """
        return plot_force_amplitudes(self, ax=ax, reference_wavelength=reference_wavelength)


def _amplitudes_for_length(car_length: float, wavelengths: np.ndarray,
                                force_per_length: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (17) and (19) in SI for a car of length ``car_length`` and F_E."""
    short = wavelengths < np.pi * car_length / MAX_PHASE
    if np.any(short):
        raise InputError(f"wavelengths = {float(wavelengths[short][0])!r} m is too short for a {car_length:g} m car: "
                         f"k* l* beyond {MAX_PHASE:g} rad keeps no digits")
    k = 2 * np.pi / wavelengths
    lateral, yaw = _car_shape_factors(np.full_like(k, car_length / 2), k)
    return force_per_length * lateral.real, force_per_length * yaw.imag


def force_amplitudes(params: TrainParameters, wavelengths: Any, *, C_E: float = 0.06,
                     car: int = 1) -> ForceAmplitudes:
    """Lateral force and yaw moment amplitudes versus lambda_E.

    Parameters
    ----------
    params : TrainParameters
        The train (its radius, fluid density, speed and car lengths).
    wavelengths : array_like
        Force wavelengths lambda_E, m (> 0).
    C_E : float
        Force coefficient (>= 0).
    car : int
        The car whose length is used, 1..N.

    Returns
    -------
    ForceAmplitudes

    Examples
    --------
    >>> from trainss import force_amplitudes, preset
    >>> amp = force_amplitudes(preset("sakuma2008-table2"), [25.0, 30.0])
    >>> [round(abs(float(v))) for v in amp.lateral]
    [0, 3264]
    """
    check_params(params)
    wavelengths = real_points("wavelengths", wavelengths, low=0.0, low_open=True, unit="m")
    car = car_index("car", car, params.n_cars)
    length = float(params.per_car("car_length")[car - 1])
    f_e = TravellingForce(wavelength=1.0, speed=1.0, C_E=C_E).amplitude(params)
    lateral, yaw = _amplitudes_for_length(length, wavelengths, f_e)
    return ForceAmplitudes(wavelength=wavelengths, lateral=lateral, yaw=yaw, car_length=length,
                           force_per_length=f_e)


def force_zero_wavelengths(car_length: float, component: str = "lateral", count: int = 3) -> np.ndarray:
    """Longest wavelengths (m) where a car's force or moment vanishes.

    Found by root finding on Eqs. (17) and (19) in x = 2 pi l* / lambda_E:
    sin x = 0 (lambda_E = l_car / n) and tan x = x (about 17.5 m for 25 m cars).

    Parameters
    ----------
    car_length : float
        l_car, m (> 0).
    component : {"lateral", "yaw"}
        The lateral force or the yaw moment.
    count : int
        How many wavelengths, longest first (>= 1).

    Returns
    -------
    ndarray, shape (count,)
        Wavelengths, m.

    Examples
    --------
    >>> from trainss import force_zero_wavelengths
    >>> [round(float(v), 3) for v in force_zero_wavelengths(25.0, "yaw", 2)]
    [17.48, 10.167]
    >>> [round(float(v), 3) for v in force_zero_wavelengths(25.0, "lateral", 3)]
    [25.0, 12.5, 8.333]
    """
    car_length = real_scalar("car_length", car_length, low=0.0, low_open=True, unit="m")
    one_of("component", component, ("lateral", "yaw"))
    count = positive_int("count", count)
    shape: Callable[[float], float]
    if component == "lateral":
        shape, brackets = np.sin, [(n * np.pi - 1.0, n * np.pi + 1.0) for n in range(1, count + 1)]
    else:
        # x cos x - sin x changes sign once in (n pi, n pi + pi/2) for n >= 1
        shape = lambda x: x * np.cos(x) - np.sin(x)  # noqa: E731
        brackets = [(n * np.pi, n * np.pi + np.pi / 2) for n in range(1, count + 1)]
    roots = np.array([scipy.optimize.brentq(shape, lo, hi, xtol=1e-14) for lo, hi in brackets])
    return np.pi * car_length / roots


def entry_times(params: TrainParameters, entry: str = "all") -> np.ndarray:
    """Time (s) at which the force starts on each car.

    ``"all"``: every car from t = 0 (Part 2). ``"tunnel"``: car j once the
    head has travelled L_j into the tunnel, t_j = L_j / U.

    Parameters
    ----------
    params : TrainParameters
        The train (its car centres L_j and speed U).
    entry : {"all", "tunnel"}
        When the force reaches each car.

    Returns
    -------
    ndarray, shape (N,)
        Start times, s.

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.forcing import entry_times
    >>> [round(float(t), 4) for t in entry_times(preset("sakuma2008-table2", n_cars=2), "tunnel")]
    [0.1222, 0.3666]
    """
    check_params(params)
    if one_of("entry", entry, ENTRY_MODES) == "all":
        return np.zeros(params.n_cars)
    if params.U <= 0:
        raise InputError(f"entry = 'tunnel' needs a moving train; U = {params.U!r} m/s, "
                         "allowed range (0, inf)")
    return params.car_centres() / params.U


def force_signals(params: TrainParameters, force: TravellingForce, timepts: Any,
                  entry: str = "all") -> np.ndarray:
    """The plant inputs Fy[j](t), Mz[j](t), shape (2N, n_t).

    Parameters
    ----------
    params : TrainParameters
        The train.
    force : TravellingForce
        The force (resolved on ``params``).
    timepts : array_like
        Times, s.
    entry : {"all", "tunnel"}
        When the force reaches each car (see `entry_times`); before that a
        car's inputs are 0.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TravellingForce, generalized_forces, preset
    >>> from trainss.forcing import force_signals
    >>> p, force = preset("sakuma2008-table2"), TravellingForce(wavelength=30.0)
    >>> u = force_signals(p, force, [0.0])
    >>> bool(np.allclose(u[:, 0], generalized_forces(p, force).real))
    True
    """
    check_params(params)
    check_instance("force", force, TravellingForce, "give a trainss.TravellingForce(wavelength=...)")
    timepts = np.atleast_1d(np.asarray(timepts, dtype=float))
    force = force.resolve(params)
    phasors = generalized_forces(params, force)
    starts = np.repeat(entry_times(params, entry), 2)
    signals = (phasors[:, None] * np.exp(1j * force.omega * timepts)[None, :]).real
    return np.where(timepts[None, :] >= starts[:, None], signals, 0.0)
