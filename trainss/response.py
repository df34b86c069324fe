"""The train's response to the travelling force: steady state, time histories, resonance.

- `steady_state`: complex amplitudes from one batched harmonic solve
  (`trainss.solvers.harmonic_response`), per-car amplitude and phase, the phase
  lag between adjacent cars beside the force's l_car / lambda_E, and mode-shape
  snapshots (Part 2 Figs. 11d, 12d, 14, 16a).
- `simulate`: the response from rest, force on every car from t = 0 (Part 2)
  or on car j from t_j = L_j / U (``entry="tunnel"``), by the plant's matrix
  exponential (``"exact"``) or the paper's fixed-step RK4 (``"rk4"``).
- `resonance_sweep` and `resonance_speeds`: amplitude of one car versus V_E on
  a grid refined at the peaks, and the speeds at which the force's
  (omega_E, k_E) lies on a free-wave branch of the infinite train (Part 2
  Section 3.5, where they are called critical speeds; in trainss a critical
  speed is an onset of instability, `trainss.onsets`). `critical_speeds` and
  `CriticalSpeeds` are aliases of `resonance_speeds` and `ResonanceSpeeds`.
- `transmission`: the frequency response of every car to a harmonic lateral
  force on the first, beside the pass and stop bands of `trainss.waves`.

Phases follow q(t) = Re(q_hat exp(i omega_E t)): a car whose phase is smaller
lags. The force on car j has phase -k* L_j, so car j + 1 lags car j by
k* (L_{j+1} - L_j) = 2 pi l_car / lambda_E for equal cars.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable

import control
import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from ._arguments import check_instance, check_params
from ._checks import car_index, force_speeds, one_of, real_points, real_scalar, time_grid
from ._validity import end_excursion, tunnel_clearance, validity_warning
from ._limits import MAX_PHASE, require_points
from .errors import InputError
from .forcing import TravellingForce, entry_times, force_signals, generalized_forces
from .model import CoordinateLayout, assemble, coordinate_layout, first_order
from .parameters import TrainParameters
from .plots import plot_mode_shapes, plot_resonance_speeds, plot_resonance_sweep, plot_steady_state, plot_transmission
from .solvers import SINUSOIDAL_METHODS, harmonic_response, integrate, integrate_sinusoidal
from .statespace import input_names, plant, state_names
from .waves import dispersion

__all__ = ["SteadyState", "ModeShapes", "ResonanceSweep", "ResonanceSpeeds", "steady_state",
           "simulate", "resonance_sweep", "resonance_speeds", "paper_time_step",
           "SIMULATION_METHODS", "Transmission", "transmission"]

SIMULATION_METHODS = SINUSOIDAL_METHODS
"""The integrators of `simulate`: ``"exact"`` and ``"rk4"`` (`trainss.solvers.integrate_sinusoidal`)."""

BANDED_SIMULATION_CARS = 100
"""Above this many cars ``"exact"`` with ``entry="all"`` steps the banded Newmark rule
(`trainss.solvers.integrate`) at Part 2's step (or ``dt``) instead of a dense (4N + 2)-state
matrix exponential: O(N) per step, within 3e-5 of the peak (120 cars, measured). With
``entry="tunnel"`` each car's switch-on is a jump, which would cost the rule an O(dt) error
(2e-3 measured), so those runs stay exact."""

PAPER_DIMENSIONLESS_STEP = 0.01
"""Part 2's RK4 step in dimensionless time tau = Omega0 t."""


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
                "reason": _resonance_reason(float(self.speeds[i])) if self.infinite[i] else None}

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


def _resonant_response(mats, omega: np.ndarray, phasors: np.ndarray) -> np.ndarray:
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


def _check_window(omega: float, timepts: np.ndarray, dt: float | None) -> None:
    """Refuse a time window whose force phase omega_E t, or whose number of steps, is out of reach."""
    if not omega * float(timepts[-1]) < MAX_PHASE:
        raise InputError(f"timepts up to {float(timepts[-1])!r} s at omega_E = {omega:g} rad/s: the force's phase "
                         f"beyond {MAX_PHASE:g} rad keeps no digits; give a shorter window")
    if dt is not None:
        require_points("the integration steps", float(timepts[-1]) / dt)


def _force_omega(speeds: Any, wavelength: float) -> np.ndarray:
    """omega_E = 2 pi V_E / lambda_E (rad/s), refused where it leaves double precision."""
    speeds = np.asarray(speeds, dtype=float)
    with np.errstate(over="ignore"):
        omega = 2 * np.pi * speeds / wavelength
    if not np.all(np.isfinite(omega)):
        raise InputError(f"speeds up to {float(speeds.max())!r} m/s over lambda_E = {wavelength!r} m give a force "
                         "frequency beyond double precision")
    return omega


def _resonance_reason(speed: float) -> str:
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
    speeds = np.array([force.speed]) if speeds is None else force_speeds("speeds", speeds)
    omega = _force_omega(speeds, force.wavelength)
    mats = assemble(params, without=without, sparse=True)
    q_hat = _resonant_response(mats, omega, generalized_forces(params, force))
    return SteadyState(speeds=speeds, omega=omega, wavelength=force.wavelength, q_hat=q_hat,
                       car_length=params.per_car("car_length"), car_centres=params.car_centres(),
                       clearance_m=tunnel_clearance(params), layout=mats.layout)


def paper_time_step(params: TrainParameters, k0: float | None = None) -> float:
    """Part 2's RK4 step, 0.01 in tau = Omega0 t, in seconds.

    ``k0`` (N/m) sets Omega0 = sqrt(k0 / (m0 a)); default k0 = k_b.

    Parameters
    ----------
    params : TrainParameters
        The train (its radius and mass per length set Omega0).
    k0 : float, optional
        Reference stiffness, N/m (default ``k_b``).

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.response import paper_time_step
    >>> round(paper_time_step(preset("sakuma2008-table2")) * 1e3, 4)  # ms
    0.865
    """
    check_params(params)
    return PAPER_DIMENSIONLESS_STEP / params.dimensionless(k0=k0).time_scale


def _banded_states(params: TrainParameters, force: TravellingForce, timepts: np.ndarray,
                   step: float, without: Iterable[str] | str) -> np.ndarray:
    """States (q, q') (4N, n_t) of a long train from rest by `trainss.solvers.integrate`.

    The force is on every car from t = 0; equal steps <= ``step`` land on
    every output time.
    """
    mats = assemble(params, without=without, sparse=True)
    phasors = generalized_forces(params, force)

    def forces(t: float) -> np.ndarray:
        return (phasors * np.exp(1j * force.omega * t)).real

    n = mats.M.shape[0]
    q, qdot = np.zeros(n), np.zeros(n)
    if timepts[0] > 0:
        lead_in = np.linspace(0.0, timepts[0], math.ceil(timepts[0] / step) + 1)
        to_start = integrate(mats, forces, lead_in, every=lead_in.size - 1)
        q, qdot = to_start.q[-1], to_start.qdot[-1]
    per_output = math.ceil((timepts[1] - timepts[0]) / step)
    fine = np.linspace(timepts[0], timepts[-1], (timepts.size - 1) * per_output + 1)
    traj = integrate(mats, forces, fine, q0=q, qdot0=qdot, every=per_output)
    return np.hstack([traj.q, traj.qdot]).T


def simulate(params: TrainParameters, force: TravellingForce, timepts: Any, method: str = "exact",
             entry: str = "all", dt: float | None = None, *, k0: float | None = None,
             without: Iterable[str] | str = ()) -> control.TimeResponseData:
    """Time response from rest at t = 0 to a travelling force.

    Parameters
    ----------
    params : TrainParameters
        The train.
    force : TravellingForce
        The force (resolved against ``params``).
    timepts : array_like
        Output times in s, increasing, >= 0 (equally spaced for ``"exact"``).
    method : {"exact", "rk4"}
        ``"exact"``: the plant plus a sinusoid generator, integrated by its
        matrix exponential with `control.forced_response` (no interpolation
        of the input); with ``entry="all"`` and more than
        `BANDED_SIMULATION_CARS` cars, the banded Newmark rule of
        `trainss.solvers.integrate` instead (same result to about 1e-5, O(N)
        per step). ``"rk4"``: Part 2's fixed-step
        fourth-order Runge-Kutta on Eq. (24); steps land on every output time.
    entry : {"all", "tunnel"}
        ``"all"``: force on every car from t = 0 (as in Part 2). ``"tunnel"``:
        on car j from t_j = L_j / U, once the head is L_j into the tunnel.
    dt : float, optional
        Largest RK4 (or banded Newmark) step in s. Default: the paper's 0.01
        in tau = Omega0 t, with Omega0 = sqrt(k0 / (m0 a)) and k0 = k_b
        unless ``k0`` is given.
    k0 : float, optional
        Reference stiffness (N/m) for the default step.
    without : iterable of str
        Term groups switched off in the matrices (see `trainss.model`).

    Returns
    -------
    control.TimeResponseData
        Outputs ``y[j]`` (m), ``alpha[j]`` (rad) (a bogie train's outputs are
        all its coordinates: also ``phi[j]``, ``y_b[i]``, ``psi_b[i]``); states
        as `trainss.plant`; inputs ``Fy[j]`` (N), ``Mz[j]`` (N m).

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import TravellingForce, preset, simulate
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> t = np.linspace(0, 1, 101)
    >>> exact = simulate(p, TravellingForce(wavelength=30.0), t)
    >>> rk4 = simulate(p, TravellingForce(wavelength=30.0), t, method="rk4")
    >>> exact.outputs.shape
    (4, 101)
    >>> bool(np.allclose(exact.outputs, rk4.outputs, rtol=0, atol=1e-9 * abs(exact.outputs).max()))
    True
    """
    check_params(params)
    check_instance("force", force, TravellingForce, "give a trainss.TravellingForce(wavelength=...)")
    one_of("method", method, SIMULATION_METHODS)
    timepts = time_grid("timepts", timepts, equally_spaced=method == "exact")
    if dt is not None:
        dt = real_scalar("dt", dt, low=0.0, low_open=True, unit="s")
    elif method == "rk4":
        dt = paper_time_step(params, k0)
    force = force.resolve(params)
    stepped = method == "rk4" or (entry == "all" and params.n_cars > BANDED_SIMULATION_CARS)
    _check_window(force.omega, timepts, (dt or paper_time_step(params, k0)) if stepped else None)
    starts = np.repeat(entry_times(params, entry), 2)
    if method == "exact" and entry == "all" and params.n_cars > BANDED_SIMULATION_CARS:
        states = _banded_states(params, force, timepts, dt or paper_time_step(params, k0), without)
    else:
        sys = plant(params, without=without)
        states = integrate_sinusoidal(sys.A, sys.B, generalized_forces(params, force), [force.omega], timepts,
                                      starts=starts, method=method, dt=dt)[0]
    names = state_names(params)
    ndof = len(names) // 2
    return control.TimeResponseData(
        timepts, states[:ndof], states=states, inputs=force_signals(params, force, timepts, entry),
        output_labels=names[:ndof], state_labels=names, input_labels=input_names(params.n_cars),
        title=f"travelling force, lambda_E = {force.wavelength:g} m, V_E = {force.speed:g} m/s "
              f"({method}, entry={entry})", sysname="train")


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
            return _resonance_reason(speed)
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
    lo, hi = float(speeds.min()), float(speeds.max())
    # the free-wave prediction exists for a periodic train only
    resonant = (resonance_speeds(params, [force.wavelength], without=without).within(lo, hi)
                if params.is_uniform else np.zeros(0))
    mats = assemble(params, without=without, sparse=True)
    phasors = generalized_forces(params, force)
    index = int(coordinate_layout(params).y[car - 1])

    def amplitude(v: np.ndarray) -> np.ndarray:
        return np.abs(_resonant_response(mats, _force_omega(v, force.wavelength), phasors)[:, index])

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
        _check_window(float(_force_omega(speeds, force.wavelength).max()), timepts, dt)
        states = integrate_sinusoidal(A, B, phasors, 2 * np.pi * speeds / force.wavelength, timepts,
                                      method=method, dt=dt)
        transient_speeds = speeds
        transient_max = np.abs(states[:, index, :]).max(axis=1)
    return ResonanceSweep(car=car, wavelength=force.wavelength, speeds=grid, amplitude=amp,
                          peak_speeds=peak_v, peak_amplitudes=peak_a, resonance_speeds=resonant,
                          transient_speeds=transient_speeds, transient_maximum=transient_max,
                          clearance_m=tunnel_clearance(params))


# ---- transmission along the train ----------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Transmission:
    """Harmonic response of every car to a lateral force on one car.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Angular frequencies, rad/s.
    response : ndarray, shape (n_omega, n), complex
        q_hat = (y_1, alpha_1, ..., y_N, alpha_N) per newton of Fy[car]
        (m/N and rad/N); a bogie train's coordinates in the order of its
        ``layout`` (its bodies' y, alpha, phi and its frames').
    car_length : float
        l_car, m.
    car : int
        The car the force acts on (1..N; 1, the head, by default).
    layout : CoordinateLayout or None
        The coordinates of a bogie train (`trainss.model.coordinate_layout`);
        None for the paper's car.

    Examples
    --------
    >>> from trainss import preset, transmission
    >>> t = transmission(preset("sakuma2008-table1-vacuum", n_cars=20, c_f=1e3, c_b=1e3), [4.4, 5.0])
    >>> bool(t.gain[0] > 1e3 * t.gain[1])  # 0.70 Hz is in Mode 1's band, 0.80 Hz is not
    True
    """

    omega: np.ndarray
    response: np.ndarray
    car_length: float
    car: int = 1
    layout: CoordinateLayout | None = None

    @property
    def n_cars(self) -> int:
        """Number of cars N."""
        return self.response.shape[1] // 2 if self.layout is None else self.layout.n_cars

    def _body(self, name: str) -> np.ndarray:
        """The responses of every body's ``name`` ("y" or "alpha"), shape (n_omega, N)."""
        if self.layout is None:
            start = 0 if name == "y" else 1
            return self.response[:, start::2]
        return self.response[:, getattr(self.layout, name)]

    @property
    def f_hz(self) -> np.ndarray:
        """omega/(2 pi), Hz."""
        return self.omega / (2 * math.pi)

    @property
    def gain(self) -> np.ndarray:
        """|y_N / Fy_car|, m/N: the last car's lateral response (a bogie car's at its centre of gravity)."""
        return np.abs(self._body("y")[:, -1])

    @property
    def phase(self) -> np.ndarray:
        """Phase of y_N / Fy_car, rad (unwrapped along omega)."""
        return np.unwrap(np.angle(self._body("y")[:, -1]))

    @property
    def car_amplitude(self) -> np.ndarray:
        """sqrt(|y_j|^2 + (l* |alpha_j|)^2) per car, m/N, shape (n_omega, N).

        The car body's y and alpha (a bogie car's at its centre of gravity).
        """
        y, alpha = self._body("y"), self._body("alpha")
        return np.sqrt(np.abs(y) ** 2 + (0.5 * self.car_length * np.abs(alpha)) ** 2)

    def decay_db_per_car(self, first: int, last: int) -> np.ndarray:
        """Mean decay of `car_amplitude` between two cars, dB per car.

        Parameters
        ----------
        first, last : int
            Car numbers 1..N, first < last.

        Returns
        -------
        ndarray, shape (n_omega,)

        Examples
        --------
        >>> from trainss import preset, transmission
        >>> t = transmission(preset("sakuma2008-table1-vacuum", n_cars=30), [5.0])
        >>> t.decay_db_per_car(5, 15).round(2)  # wavenumbers() gives 14.48 dB/car
        array([14.48])
        """
        first, last = car_index("first", first, self.n_cars), car_index("last", last, self.n_cars)
        if first >= last:
            raise InputError(f"cars ({first}, {last}) must satisfy first < last")
        amp = self.car_amplitude
        return 20 * np.log10(amp[:, first - 1] / amp[:, last - 1]) / (last - first)

    def plot(self, **kwargs: Any):
        """Bode-style plot of y_N/Fy_1 (`plots.plot_transmission`).

        Parameters
        ----------
        **kwargs
            Keyword arguments of `trainss.plots.plot_transmission` (``ax``,
            ``floor_db``); an unknown one is a ``TypeError``.

        Returns
        -------
        control.ControlPlot
            ``axes`` (2, 1): gain and phase.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import preset, transmission
        >>> transmission(preset("sakuma2008-table1-vacuum", n_cars=3), [4.0, 5.0]).plot().axes.shape
        (2, 1)
        """
        return plot_transmission(self, **kwargs)


def transmission(params: TrainParameters, omega: ArrayLike, *, without: Iterable[str] | str = (),
                 car: int = 1) -> Transmission:
    """Response of a finite train to a harmonic force on one car.

    Solved through `trainss.solvers.harmonic_response`. Inside the pass bands
    of `trainss.waves.bands` the waves reach the other end; in the stop bands the response
    decays along the train at the rate of `trainss.waves.wavenumbers`.
    The force is the generalized force Fy[car] (`trainss.model.force_input`:
    on a bogie train at the aerodynamic height, so it also rolls the body).

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The finite train (``n_cars`` cars).
    omega : array_like
        Angular frequencies, rad/s.
    without : str or iterable of str
        Term groups to switch off (`trainss.model`).
    car : int
        The car (1..N) the unit lateral force Fy acts on (default 1, the head;
        N, the tail, for a load behind the train such as its wake).

    Returns
    -------
    Transmission

    Examples
    --------
    >>> from trainss import preset, transmission
    >>> t = transmission(preset("sakuma2008-table1-vacuum", n_cars=5), [0.0])
    >>> t.response.shape
    (1, 10)
    >>> t = transmission(preset("hs-bogie", n_cars=5), [0.0])  # 5 bodies and 10 frames
    >>> t.response.shape, t.car_amplitude.shape
    ((1, 35), (1, 5))
    """
    check_params(params)
    omega = real_points("omega", omega, unit="rad/s")
    car = car_index("car", car, params.n_cars)
    mats = assemble(params, without=without, sparse=True)
    force = np.zeros(2 * params.n_cars)
    force[2 * (car - 1)] = 1.0
    response = harmonic_response(mats, omega, force)
    return Transmission(omega=omega, response=np.asarray(response), car_length=float(params.per_car("car_length")[0]),
                        car=car, layout=mats.layout)
