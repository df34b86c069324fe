"""The steady response to the travelling force (`steady_state`, `SteadyState`) and its mode shapes
(`ModeShapes`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arguments import check_instance, check_params
from .._checks import force_speeds, real_points
from .._limits import MAX_PHASE, require_points
from .._validity import end_excursion, tunnel_clearance, validity_warning
from ..errors import InputError
from ..forcing import TravellingForce, generalized_forces
from ..model import CoordinateLayout, assemble
from ..parameters import TrainParameters
from ..plots import plot_mode_shapes, plot_steady_state
from ..solvers import harmonic_response

__all__ = ["SteadyState", "ModeShapes", "steady_state"]


def _wrap_cycles(cycles: np.ndarray) -> np.ndarray:
    """Cycles mod 1 in [0, 1)."""
    wrapped = np.mod(cycles, 1.0)
    return np.where(np.isclose(wrapped, 1.0, rtol=0, atol=1e-12), 0.0, wrapped)


@dataclass(frozen=True)
class ModeShapes:
    """Snapshots of the steady motion at fractions of the period.

    ``y`` (m) and ``alpha`` (rad) have shape (n_fractions, N); car j's body
    line at a snapshot runs from (L_j - l_j*, y_j - l_j* alpha_j) to
    (L_j + l_j*, y_j + l_j* alpha_j).

    Attributes
    ----------
    fractions : ndarray
        The snapshots' times as fractions of the period T = 2 pi / omega.
    y : ndarray
        Lateral displacement of every car's centre, m, (n_fractions, N).
    alpha : ndarray
        Yaw of every car, rad, (n_fractions, N).
    car_centres : ndarray
        Distance of each car's centre from the head, m.
    car_length : ndarray
        Length of each car, m.

    Examples
    --------
    >>> from trainss import TravellingForce, preset, steady_state
    >>> shapes = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=25.0)).snapshots([0.0])
    >>> shapes.alpha.shape
    (1, 5)
    """

    fractions: np.ndarray
    y: np.ndarray
    alpha: np.ndarray
    car_centres: np.ndarray
    car_length: np.ndarray

    def body_lines(self) -> np.ndarray:
        """End points (x, w) of every car, m.

        Shape (n_fractions, N, 2 ends, 2 coordinates).

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0))
        >>> ss.snapshots([0.0, 0.5]).body_lines().shape
        (2, 5, 2, 2)
        """
        half = self.car_length / 2
        x = np.stack([self.car_centres - half, self.car_centres + half], axis=-1)
        w = np.stack([self.y - half * self.alpha, self.y + half * self.alpha], axis=-1)
        return np.stack([np.broadcast_to(x, w.shape), w], axis=-1)

    def plot(self, ax=None):
        """One panel per snapshot, cars as line segments (Part 2 Fig. 14).

        Parameters
        ----------
        ax : array of matplotlib.axes.Axes, optional
            One Axes per snapshot, top to bottom (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_mode_shapes`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import TravellingForce, preset, steady_state
        >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0))
        >>> ss.snapshots([0.0, 0.25, 0.5]).plot().axes.shape
        (3, 1)
        """
        return plot_mode_shapes(self, ax=ax)


@dataclass(frozen=True)
class SteadyState:
    """Steady-state response to a travelling force at speeds V_E.

    ``q_hat`` (n_speeds, 2N) holds the complex amplitudes of
    (y_1, alpha_1, ..., y_N, alpha_N) in m and rad, with
    q(t) = Re(q_hat exp(i omega t)); for a bogie train, of every coordinate
    of its ``layout`` (`trainss.model.CoordinateLayout`: roll, bogie frames). ``clearance_m`` is the tunnel clearance
    R* - a (inf in open air); `warning` says when the motion leaves the
    linear model's range (larger than the clearance, or a yaw beyond
    `trainss._validity.SMALL_ANGLE_RAD`).

    Attributes
    ----------
    speeds : ndarray
        Force speeds V_E, m/s.
    omega : ndarray
        Force frequencies omega_E = 2 pi V_E / lambda_E, rad/s.
    wavelength : float
        Force wavelength lambda_E, m.
    q_hat : ndarray
        Complex amplitudes (n_speeds, n coordinates), m and rad.
    car_length : ndarray
        Length of each car, m.
    car_centres : ndarray
        Distance of each car's centre from the head, m.
    clearance_m : float
        Tunnel clearance R* - a, m (inf in open air).
    layout : CoordinateLayout or None
        The coordinates of ``q_hat`` (None: the paper's (y_j, alpha_j)).

    Examples
    --------
    >>> from trainss import TravellingForce, preset, steady_state
    >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=33.3))
    >>> [round(float(c), 3) for c in ss.phase_lag_cycles["y"][0, 1:3]]
    [0.751, 0.751]
    >>> round(ss.expected_phase_lag_cycles, 3)
    0.751
    """

    speeds: np.ndarray
    omega: np.ndarray
    wavelength: float
    q_hat: np.ndarray
    car_length: np.ndarray
    car_centres: np.ndarray
    clearance_m: float = math.inf
    layout: CoordinateLayout | None = None

    @property
    def n_cars(self) -> int:
        return self.q_hat.shape[1] // 2 if self.layout is None else self.layout.n_cars

    @property
    def y_hat(self) -> np.ndarray:
        """Complex lateral amplitudes of the cars' centres of gravity, m, shape (n_speeds, N)."""
        return self.q_hat[:, 0::2] if self.layout is None else self.q_hat[:, self.layout.y]

    @property
    def alpha_hat(self) -> np.ndarray:
        """Complex yaw amplitudes, rad, shape (n_speeds, N)."""
        return self.q_hat[:, 1::2] if self.layout is None else self.q_hat[:, self.layout.alpha]

    @property
    def phi_hat(self) -> np.ndarray:
        """Complex roll amplitudes, rad, shape (n_speeds, N) (zero without roll: the paper's car).

        Examples
        --------
        >>> from trainss import BogieTrainParameters, TravellingForce, steady_state
        >>> ss = steady_state(BogieTrainParameters(n_cars=2, U=50.0, rho_f=1.23), TravellingForce(wavelength=40.0))
        >>> bool(abs(ss.phi_hat).max() > 0), ss.q_hat.shape
        (True, (1, 14))
        """
        if self.layout is None or self.layout.phi is None:
            return np.zeros_like(self.y_hat)
        return self.q_hat[:, self.layout.phi]

    @property
    def y_amplitude(self) -> np.ndarray:
        return np.abs(self.y_hat)

    @property
    def alpha_amplitude(self) -> np.ndarray:
        return np.abs(self.alpha_hat)

    @property
    def y_phase(self) -> np.ndarray:
        """Phase of y_j, rad, in (-pi, pi]."""
        return np.angle(self.y_hat)

    @property
    def alpha_phase(self) -> np.ndarray:
        return np.angle(self.alpha_hat)

    @property
    def f_hz(self) -> np.ndarray:
        """Force frequency omega / (2 pi) at each speed, Hz."""
        return self.omega / (2 * np.pi)

    @property
    def frequency_hz(self) -> np.ndarray:
        """Alias of `f_hz` (the toolbox's name for frequencies in Hz)."""
        return self.f_hz

    @property
    def phase_lag_cycles(self) -> dict[str, np.ndarray]:
        """How far car j + 1 lags car j, in cycles mod 1, shape (n_speeds, N - 1) each."""
        return {name: _wrap_cycles(-np.diff(np.angle(amp), axis=1) / (2 * np.pi))
                for name, amp in (("y", self.y_hat), ("alpha", self.alpha_hat))}

    @property
    def expected_phase_lags(self) -> np.ndarray:
        """The force's lag k* (L_{j+1} - L_j) / 2 pi between adjacent cars, cycles mod 1, (N - 1,)."""
        return _wrap_cycles(np.diff(self.car_centres) / self.wavelength)

    @property
    def expected_phase_lag_cycles(self) -> float:
        """l_car / lambda_E mod 1 for the first pair of cars (all pairs when the cars are equal)."""
        lags = self.expected_phase_lags
        return float(lags[0]) if lags.size else 0.0

    @property
    def y_leads_alpha_cycles(self) -> np.ndarray:
        """Phase of y minus phase of alpha, cycles mod 1, shape (n_speeds, N)."""
        return _wrap_cycles((np.angle(self.y_hat) - np.angle(self.alpha_hat)) / (2 * np.pi))

    @property
    def infinite(self) -> np.ndarray:
        """True at the speeds of an undamped resonance hit exactly (no steady state), shape (n_speeds,).

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0)).infinite.tolist()
        [False]
        """
        return ~np.all(np.isfinite(self.q_hat), axis=1)

    def speed_warning(self, index: int) -> str:
        """The linear-validity warning at one speed ("" within range).

        Parameters
        ----------
        index : int
            Index into ``speeds``.

        Returns
        -------
        str

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0)).speed_warning(0)
        ''
        """
        if self.infinite[index]:
            return ""  # said by the result's reason instead
        lateral = end_excursion(self.y_hat[index], self.alpha_hat[index], self.car_length / 2)
        return validity_warning(float(lateral.max()), self.clearance_m,
                                float(self.alpha_amplitude[index].max()), "steady-state amplitude")

    @property
    def warning(self) -> str:
        """Where the response leaves the linear model ("" within range).

        With several speeds: the warning at the speed of the largest motion,
        and at how many speeds the range is left.

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> p = preset("sakuma2008-table3")  # no mechanical damping: the resonance is huge
        >>> steady_state(p, TravellingForce(wavelength=50.0), [35.35]).warning[:26]
        'outside the linear model: '
        """
        flagged = [i for i in range(len(self.speeds)) if self.speed_warning(i)]
        if not flagged:
            return ""
        with np.errstate(invalid="ignore"):
            lateral = end_excursion(self.y_hat, self.alpha_hat, self.car_length / 2).max(axis=1)
        worst = self.speed_warning(max(flagged, key=lambda i: lateral[i]))
        return worst if len(self.speeds) == 1 else f"{worst} (at {len(flagged)} of {len(self.speeds)} speeds)"

    def snapshots(self, fractions: Iterable[float], index: int = 0) -> ModeShapes:
        """Real displacements at t = fraction * period (speed ``index``).

        Parameters
        ----------
        fractions : iterable of float
            Times as fractions of the force's period.
        index : int
            Which speed of `speeds`.

        Returns
        -------
        ModeShapes

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0))
        >>> ss.snapshots([0, 0.25, 0.5]).y.shape
        (3, 5)
        """
        fractions = real_points("fractions", fractions)
        if not -len(self.speeds) <= index < len(self.speeds):
            raise InputError(f"index = {index!r} is out of range; allowed range 0..{len(self.speeds) - 1}")
        rotation = np.exp(2j * np.pi * fractions)[:, None]
        return ModeShapes(fractions=fractions, y=(self.y_hat[index] * rotation).real,
                          alpha=(self.alpha_hat[index] * rotation).real,
                          car_centres=self.car_centres, car_length=self.car_length)

    def _one(self, i: int) -> dict:
        lags = {k: v[i].tolist() for k, v in self.phase_lag_cycles.items()}
        cars = [{"car": j + 1, "y_amp_m": float(self.y_amplitude[i, j]),
                 "y_phase_rad": float(self.y_phase[i, j]),
                 "alpha_amp_rad": float(self.alpha_amplitude[i, j]),
                 "alpha_phase_rad": float(self.alpha_phase[i, j])} for j in range(self.n_cars)]
        return {"speed_mps": float(self.speeds[i]), "frequency_hz": float(self.frequency_hz[i]),
                "wavelength_m": float(self.wavelength), "cars": cars, "phase_lag_cycles": lags,
                "expected_phase_lag_cycles": self.expected_phase_lag_cycles,
                "warning": self.speed_warning(i) or None,
                "reason": resonance_reason(float(self.speeds[i])) if self.infinite[i] else None}

    def to_dict(self) -> dict:
        """JSON-ready dict of the amplitudes, phases and lags.

        One speed gives a flat dict (``cars``, ``phase_lag_cycles``, ...);
        several give one such dict per speed under ``"speeds"``.

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> d = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0)).to_dict()
        >>> d["cars"][0]["car"], round(d["expected_phase_lag_cycles"], 4)
        (1, 0.8333)
        """
        if len(self.speeds) == 1:
            return self._one(0)
        return {"wavelength_m": float(self.wavelength), "warning": self.warning or None,
                "speeds": [self._one(i) for i in range(len(self.speeds))]}

    def to_xarray(self):
        """`xarray.Dataset` over (speed, car).

        Complex amplitudes are stored as real and imaginary parts.

        Examples
        --------
        >>> from trainss import TravellingForce, preset, steady_state
        >>> ds = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0)).to_xarray()
        >>> sorted(ds.sizes.items())
        [('car', 5), ('speed', 1)]
        """
        import xarray as xr

        dims = ("speed", "car")
        data = {"y_re": (dims, self.y_hat.real, {"units": "m"}),
                "y_im": (dims, self.y_hat.imag, {"units": "m"}),
                "alpha_re": (dims, self.alpha_hat.real, {"units": "rad"}),
                "alpha_im": (dims, self.alpha_hat.imag, {"units": "rad"}),
                "y_amplitude": (dims, self.y_amplitude, {"units": "m"}),
                "alpha_amplitude": (dims, self.alpha_amplitude, {"units": "rad"}),
                "omega": (("speed",), self.omega, {"units": "rad/s"})}
        return xr.Dataset(data, coords={"speed": ("speed", self.speeds, {"units": "m/s"}),
                                        "car": np.arange(1, self.n_cars + 1)},
                          attrs={"wavelength_m": float(self.wavelength),
                                 "convention": "q(t) = Re(q_hat exp(i omega t))"})

    def plot(self, ax=None):
        """Per-car amplitude and phase, or amplitude versus V_E.

        Parameters
        ----------
        ax : array of 2 matplotlib.axes.Axes, optional
            The two panels, top to bottom (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_steady_state`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import TravellingForce, preset, steady_state
        >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0), [50.0, 60.0])
        >>> ss.plot().axes[1, 0].get_xlabel()
        'force speed $V_E$ [m/s]'
        """
        return plot_steady_state(self, ax=ax)


def resonant_response(mats, omega: np.ndarray, phasors: np.ndarray) -> np.ndarray:
    """`harmonic_response`, with a frequency where the dynamic stiffness is singular as infinite.

    That is an undamped resonance hit exactly: no steady state exists and the
    amplitude grows without bound, so its row is inf (phase undefined, NaN).
    """
    try:
        return harmonic_response(mats, omega, phasors)
    except np.linalg.LinAlgError:
        pass
    rows = []
    for w in omega:
        try:
            rows.append(harmonic_response(mats, [w], phasors)[0])
        except np.linalg.LinAlgError:
            rows.append(np.full(mats.M.shape[0], complex(math.inf, math.nan)))
    return np.array(rows)


def check_window(omega: float, timepts: np.ndarray, dt: float | None) -> None:
    """Refuse a time window whose force phase omega_E t, or whose number of steps, is out of reach."""
    if not omega * float(timepts[-1]) < MAX_PHASE:
        raise InputError(f"timepts up to {float(timepts[-1])!r} s at omega_E = {omega:g} rad/s: the force's phase "
                         f"beyond {MAX_PHASE:g} rad keeps no digits; give a shorter window")
    if dt is not None:
        require_points("the integration steps", float(timepts[-1]) / dt)


def force_omega(speeds: Any, wavelength: float) -> np.ndarray:
    """omega_E = 2 pi V_E / lambda_E (rad/s), refused where it leaves double precision."""
    speeds = np.asarray(speeds, dtype=float)
    with np.errstate(over="ignore"):
        omega = 2 * np.pi * speeds / wavelength
    if not np.all(np.isfinite(omega)):
        raise InputError(f"speeds up to {float(speeds.max())!r} m/s over lambda_E = {wavelength!r} m give a force "
                         "frequency beyond double precision")
    return omega


def resonance_reason(speed: float) -> str:
    return (f"infinite: undamped resonance at V_E = {speed:.6g} m/s (the force's frequency is a natural "
            "frequency of a train without damping)")


def steady_state(params: TrainParameters, force: TravellingForce, speeds: Any = None, *,
                 without: Iterable[str] | str = ()) -> SteadyState:
    """Steady-state amplitudes of every car under a travelling force.

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train (the force's generalized forces Fy, Mz act on a bogie
        train's bodies through `trainss.model.force_input`).
    force : TravellingForce
        The force; its wavelength is used with every speed.
    speeds : array_like, optional
        Force speeds V_E (m/s) overriding ``force.speed``.
    without : iterable of str
        Term groups switched off in the matrices (see `trainss.model`).

    Examples
    --------
    >>> from trainss import TravellingForce, preset, steady_state
    >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=17.5))
    >>> bool(ss.alpha_amplitude.max() * 12.5 < 0.01 * ss.y_amplitude.max())
    True
    """
    check_params(params)
    check_instance("force", force, TravellingForce, "give a trainss.TravellingForce(wavelength=...)")
    force = force.resolve(params)
    wavelength = force.wavelength
    assert wavelength is not None  # resolve sets wavelength, speed and frequency
    speeds = np.array([force.speed]) if speeds is None else force_speeds("speeds", speeds)
    omega = force_omega(speeds, wavelength)
    mats = assemble(params, without=without, sparse=True)
    q_hat = resonant_response(mats, omega, generalized_forces(params, force))
    return SteadyState(speeds=speeds, omega=omega, wavelength=wavelength, q_hat=q_hat,
                       car_length=params.per_car("car_length"), car_centres=params.car_centres(),
                       clearance_m=tunnel_clearance(params), layout=mats.layout)
