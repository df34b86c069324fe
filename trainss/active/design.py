"""`design_active`: an active lateral suspension scheduled on the speed, and its checks.

`design_active` puts actuators between the supports (bogies) and the bodies of
chosen cars (`trainss.plant`'s ``"actuators"`` inputs), measures the strokes,
the support velocities and the floor accelerations at the supports of chosen
cars through the stated `Hardware` (actuator and sensor dynamics, delay,
sampling), and designs a controller against the random tunnel buffeting at
every speed of a grid (`trainss.active.schedule` for the rules between them):

- ``method="lqg"``: LQR on the floor accelerations (front, centre, rear) of
  the comfort cars, the strokes of the actuated cars and the commands, with a
  Kalman filter (predictor, when sampled) on the measurements;
- ``method="hinf"``: H-infinity synthesis by a verified gamma-bisection
  (`trainss.active.hinf`) on the W_d-weighted floor accelerations, the
  strokes and the commands, or on mixed-sensitivity weights
  (`trainss.active.mixsyn`), its controller optionally reduced
  (`trainss.active.reduction`);
- ``method="skyhook"``: fixed-structure skyhook gains with a roll-off,
  tuned over the speed range by IPOPT (`trainss.active.tuning`).

Weights follow Bryson's rule, the design model of the field is
`trainss.active.disturbance`'s, the design is done in mm, mrad and kN, and
LQG and H-infinity place every closed-loop pole at Re(s) <= -``sigma`` at the
schedule speeds.

The result is checked by routes other than the design's: the closed loop's
eigenvalues at every check speed and a certificate between them
(`trainss.active.certificate`); the comfort, forces and strokes under the true
field's cross-spectra and the sensor noise at every speed of the range, each
against its limit (`trainss.active.statistics`); the margins at the actuators
and the sensors and under parameter uncertainty (`trainss.active.robustness`);
the first critical speed of the closed loop past the range, gains held.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import pathlib
from collections.abc import Iterable
from dataclasses import dataclass, field as dataclass_field
from typing import Any

import control
import numpy as np

from .._arguments import check_instance, check_paper_car
from .._checks import increasing_grid, one_of, positive_int, real_points, real_scalar
from .._critical import eigensystem, is_oscillatory
from .._limits import MAX_ACTIVE_STATES, MAX_CHECK_SPEEDS, require_at_most
from .._threads import one_blas_thread, thread_map
from ..buffeting import BuffetingForce
from ..errors import InputError
from ..lti import lti_response
from ..model import speed_model
from ..parameters import LARGEST_MAGNITUDE, TrainParameters
from ..plots import plot_active_design, plot_active_robustness
from ..stability import onsets
from ..statespace import FLOOR_POINTS, output_names, plant
from .certificate import Certificate, certify
from .disturbance import disturbance_model
from .export import save_controller
from .layout import DESIGN_SCALE, Layout, Weights, cars, sensor_noise as noise_densities, weight
from .loops import Hardware, PlantPolynomial, applied, decays, loop_plant
from .lqg import noise_intensity
from .mixsyn import MixsynWeights, check_poles
from .robustness import RobustnessReport, loop_response, margins_at
from .schedule import Schedule, design_schedule, extend, hinf_order, plant_builder, setting, spectrum, stable_at, uses
from .statistics import SpeedReport, crest_factor, gaussian_exceedance, loop_statistics
from .tuning import tune_skyhook

__all__ = ["METHODS", "ActiveDesign", "design_active"]

METHODS = ("lqg", "hinf", "skyhook")

_CRITICAL_RTOL = 1e-4
_MAX_REFINEMENTS = 12
_REFINE_BATCH = 4
_MAX_UNCERTAIN = 4
_SATURATION_FACTOR = 3.0


@dataclass(frozen=True, eq=False)
class ActiveDesign:
    """An active suspension scheduled on the speed, and its checks.

    Attributes
    ----------
    method : str
        ``"lqg"``, ``"hinf"`` or ``"skyhook"``.
    params : TrainParameters
        The train; its ``U`` is the speed at which comfort is reported.
    actuators, sensors, comfort_cars : tuple of int
        Cars with actuators, with sensors, and whose comfort is weighted.
    schedule_speeds_mps : ndarray
        Speeds at which the controller was designed, m/s.
    check_speeds_mps : ndarray
        Speeds at which the closed loop's eigenvalues were computed, m/s.
    force_limit_n, acceleration_scale_mps2, stroke_scale_m, sigma : float
        The weights (N, m/s^2, m) and the pole-placement margin (1/s).
    passive_wd_rms_mps2, active_wd_rms_mps2 : ndarray, shape (N, 3)
        W_d-weighted RMS floor acceleration (front, centre, rear support) of
        every car under the field at ``params.U``, without and with control
        (with the sensor noise); the passive ones are ``inf`` where the train
        alone is not asymptotically stable at ``params.U``.
    passive_stroke_rms_m, active_stroke_rms_m : ndarray, shape (N, 2)
        RMS stroke (front, rear) of every car.
    actuator_rms_n : ndarray, shape (len(actuators), 2)
        RMS applied force of the front and rear actuator of each actuated
        car at ``params.U``, N.
    open_loop_abscissa, closed_loop_abscissa : ndarray
        max Re(s) (1/s) of the train and of the closed loop at each check
        speed (sampled: ln|z| / h of the largest |z|).
    closed_loop_stable : ndarray of bool
        Every closed-loop eigenvalue decays at each check speed.
    critical_speed_passive_mps, critical_speed_active_mps : float
        First speed (m/s) at which the train (the closed loop) loses stability;
        NaN when it stays stable up to ``critical_scan_max_mps``.
    critical_type_passive, critical_type_active : str
        ``"flutter"``, ``"divergence"``, ``"unstable"`` or ``"none"``.
    critical_scan_max_mps : float
        Highest speed scanned for the critical speeds, m/s (the designs of
        the range's ends are held beyond it).
    field : BuffetingForce
        The random field the design is against.
    hardware : Hardware
        The actuators, sensors, delay and sampling of the loop.
    sensor_noise : dict
        The sensors' one-sided noise densities (SI per sqrt(Hz)).
    schedule : Schedule
        The controller's designs and the rule between them.
    per_speed : SpeedReport
        RMS force, peak force, stroke and comfort at every speed of the range,
        against their limits.
    robustness : RobustnessReport or None
        Margins at every speed of the range (None when not asked for).
    certificate : Certificate or None
        Where stability between the check speeds is proved (None when not
        asked for).
    tuning : dict or None
        The skyhook tuning's result (gains, roll-off, IPOPT's status).

    Examples
    --------
    >>> from trainss import design_active, preset
    >>> d = design_active(preset("sakuma2008-table2", n_cars=2), speeds=[0, 100, 200],
    ...                   critical_scan_max=300.0)
    >>> d.actuator_rms_n.shape, bool(d.stable)
    ((2, 2), True)
    """

    method: str
    params: TrainParameters
    actuators: tuple[int, ...]
    sensors: tuple[int, ...]
    comfort_cars: tuple[int, ...]
    schedule_speeds_mps: np.ndarray
    check_speeds_mps: np.ndarray
    force_limit_n: float
    acceleration_scale_mps2: float
    stroke_scale_m: float
    sigma: float
    passive_wd_rms_mps2: np.ndarray
    active_wd_rms_mps2: np.ndarray
    passive_stroke_rms_m: np.ndarray
    active_stroke_rms_m: np.ndarray
    actuator_rms_n: np.ndarray
    open_loop_abscissa: np.ndarray
    closed_loop_abscissa: np.ndarray
    critical_speed_passive_mps: float
    critical_type_passive: str
    critical_speed_active_mps: float
    critical_type_active: str
    critical_scan_max_mps: float
    field: BuffetingForce
    closed_loop_stable: np.ndarray = dataclass_field(repr=False)
    hardware: Hardware = dataclass_field(repr=False)
    sensor_noise: dict = dataclass_field(repr=False)
    schedule: Schedule = dataclass_field(repr=False)
    per_speed: SpeedReport = dataclass_field(repr=False)
    robustness: RobustnessReport | None = dataclass_field(repr=False)
    certificate: Certificate | None = dataclass_field(repr=False)
    tuning: dict | None = dataclass_field(default=None, repr=False)

    @property
    def stable(self) -> bool:
        """True when the closed loop is stable at every check speed (and certified between, when asked)."""
        certified = self.certificate is None or self.certificate.certified
        return bool(np.all(self.closed_loop_stable)) and certified

    @property
    def within_limits(self) -> bool:
        """True when the force RMS, peak force and stroke are within their limits at every speed."""
        return self.per_speed.within_limits

    @property
    def wd_ratio(self) -> np.ndarray:
        """active / passive W_d RMS, shape (N, 3)."""
        return self.active_wd_rms_mps2 / self.passive_wd_rms_mps2

    def controller(self, U: float, hold: bool = False) -> control.StateSpace:
        """The controller at speed U, SI units (`Schedule.controller`).

        Parameters
        ----------
        U : float
            Train speed, m/s, within the designed range ``schedule.range_mps``.
        hold : bool
            Beyond the range, hold the design of its nearer end instead of
            refusing.

        Returns
        -------
        control.StateSpace
            Inputs ``d_front[j]``, ``d_rear[j]`` (m), ``v_front[j]``,
            ``v_rear[j]`` (m/s), ``a_front[j]``, ``a_rear[j]`` (m/s^2) of the
            sensor cars; outputs ``u_front[j]``, ``u_rear[j]`` (N), the
            commands; discrete time for a sampled design.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> d.controller(75.0).output_labels
        ['u_front[1]', 'u_rear[1]']
        """
        return self.schedule.controller(U, hold)

    def closed_loop(self, U: float, outputs: Iterable[str] | str = ("comfort",), hold: bool = False
                    ) -> control.StateSpace:
        """The train, its hardware and the controller at U, SI.

        Continuous time.

        Parameters
        ----------
        U : float
            Train speed, m/s, within the designed range.
        outputs : str or iterable of str
            Output groups of the train (see `trainss.plant`), every car; the
            commands ``u_front[j]``, ``u_rear[j]`` (N) follow them, and the
            applied forces ``f_front[j]``, ``f_rear[j]`` when the actuators have
            dynamics or a delay.
        hold : bool
            Beyond the range, hold the design of its nearer end.

        Returns
        -------
        control.StateSpace
            Inputs ``Fy[j]``, ``Mz[j]`` (N, N m). A delay is its Pade
            approximant; a sampled design has no continuous closed loop
            (`Schedule.loop_matrix` is its sampled one, `simulate_schedule`
            simulates it): an `InputError`.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> d.closed_loop(100.0, "floor").output_labels[-1]
        'u_rear[1]'
        """
        if self.hardware.sampled:
            raise InputError(f"hardware.sample_hz = {self.hardware.sample_hz:g}: a sampled design has no continuous "
                             "closed loop; use schedule.loop_matrix(U) or trainss.simulate_schedule")
        A_k, B_k, C_k, _ = self.schedule.controller_matrices(U, hold)
        groups = [outputs] if isinstance(outputs, str) else list(outputs)
        layout = self.schedule.setting.layout
        wanted = output_names(self.params.n_cars, groups)
        train = plant(self.schedule.setting.family, tuple(dict.fromkeys(groups + ["strokes", "supports", "floor"])),
                      U=float(U), inputs=("forces", "actuators"), actuators=self.actuators)
        p = loop_plant(train, layout.forces, layout.actuator_names, wanted, layout.measurements, self.hardware,
                       self.hardware.delay_s)
        n_train = len(wanted)
        A = np.block([[p.A, p.B_u @ C_k], [B_k @ p.C_y, A_k + B_k @ p.D_yu @ C_k]])
        B = np.vstack([p.B_F, B_k @ p.D_yF])
        with_applied = not self.hardware.ideal
        C_rows = [np.hstack([p.C_z[:n_train], p.D_zu[:n_train] @ C_k]),
                  np.hstack([np.zeros((C_k.shape[0], p.A.shape[0])), C_k])]
        D_rows = [p.D_zF[:n_train], np.zeros((C_k.shape[0], p.B_F.shape[1]))]
        names = wanted + layout.actuator_names
        if with_applied:
            C_rows.append(np.hstack([p.C_z[n_train:], p.D_zu[n_train:] @ C_k]))
            D_rows.append(p.D_zF[n_train:])
            names += [applied(n) for n in layout.actuator_names]
        return control.ss(A, B, np.vstack(C_rows), np.vstack(D_rows), inputs=layout.forces, outputs=names,
                          name="closed loop", params={"U": float(U), "train": self.params})

    def to_dict(self) -> dict:
        """JSON-ready summary (SI; non-finite values left to the printer).

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> sorted(d.to_dict())[:3]
        ['actuators', 'cars', 'certificate']
        """
        cars_out = [{"car": j + 1,
                     "a_wd_rms_mps2": {
                         "passive": dict(zip(FLOOR_POINTS, self.passive_wd_rms_mps2[j].tolist())),
                         "active": dict(zip(FLOOR_POINTS, self.active_wd_rms_mps2[j].tolist()))},
                     "ratio": dict(zip(FLOOR_POINTS, self.wd_ratio[j].tolist())),
                     "stroke_rms_m": {"passive": self.passive_stroke_rms_m[j].tolist(),
                                      "active": self.active_stroke_rms_m[j].tolist()}}
                    for j in range(self.params.n_cars)]
        actuators = [{"car": car, "front_rms_n": float(f), "rear_rms_n": float(r)}
                     for car, (f, r) in zip(self.actuators, self.actuator_rms_n)]
        worst = int(np.argmax(self.closed_loop_abscissa))
        return {"method": self.method, "speed_mps": float(self.params.U),
                "actuators": actuators, "sensors": list(self.sensors), "comfort_cars": list(self.comfort_cars),
                "force_limit_n": self.force_limit_n,
                "within_force_limit": bool(np.all(self.actuator_rms_n <= self.force_limit_n))
                and bool(np.all(self.per_speed.force_ok)),
                "within_limits": self.within_limits,
                "weights": {"acceleration_scale_mps2": self.acceleration_scale_mps2,
                            "stroke_scale_m": self.stroke_scale_m, "sigma_per_s": self.sigma},
                "cars": cars_out,
                "closed_loop": {"stable": self.stable, "speeds_mps": [float(self.check_speeds_mps[0]),
                                                                     float(self.check_speeds_mps[-1])],
                                "max_real_part_per_s": float(self.closed_loop_abscissa[worst]),
                                "at_speed_mps": float(self.check_speeds_mps[worst]),
                                "schedule_speeds_mps": self.schedule_speeds_mps.tolist()},
                "critical_speed": {
                    "passive": {"U_mps": self.critical_speed_passive_mps, "type": self.critical_type_passive},
                    "active": {"U_mps": self.critical_speed_active_mps, "type": self.critical_type_active},
                    "scanned_up_to_mps": self.critical_scan_max_mps},
                "hardware": self.hardware.to_dict(), "sensor_noise": dict(self.sensor_noise),
                "schedule": self.schedule.to_dict(), "per_speed": self.per_speed.to_dict(),
                "margins": None if self.robustness is None else self.robustness.to_dict(),
                "certificate": None if self.certificate is None else self.certificate.to_dict(),
                "tuning": self.tuning}

    def plot(self, ax=None):
        """Comfort per car and closed-loop stability versus speed.

        Parameters
        ----------
        ax : sequence of two matplotlib.axes.Axes, optional
            Axes of the two panels (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_active_design`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> d.plot().axes.shape
        (2, 1)
        """
        return plot_active_design(self, ax=ax)

    def plot_robustness(self, U: float | None = None, ax=None):
        """Margins versus speed; the loop, S and T at one speed.

        Parameters
        ----------
        U : float, optional
            The speed of the loop panels, m/s (default ``params.U``).
        ax : sequence of three matplotlib.axes.Axes, optional
            Axes of the three panels (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_active_robustness`.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> d.plot_robustness().axes.shape
        (3, 1)
        """
        return plot_active_robustness(self, U, ax=ax)

    def loop_response(self, U: float, at: str, omega) -> np.ndarray:
        """The loop transfer L at frequencies omega, broken at ``at``.

        L(j w) (sampled: L(e^{j w h})), python-control's negative-feedback
        convention: S = (I + L)^-1.

        Parameters
        ----------
        U : float
            Train speed, m/s (the schedule's rule; its ends held beyond the range).
        at : {"actuators", "sensors"}
            Where the loop is broken.
        omega : array_like
            Frequencies, rad/s.

        Returns
        -------
        ndarray, complex, (n_w, n, n)

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.loop_response(100.0, "sensors", [1.0, 10.0]).shape
        (2, 6, 6)
        """
        at = one_of("at", at, ("actuators", "sensors"))
        omega = real_points("omega", omega, low=0.0, unit="rad/s")
        return loop_response(self.schedule, real_scalar("U", U, low=0.0, high=1e30, unit="m/s"), at, omega)

    def save_controller(self, path) -> pathlib.Path:
        """Write the controllers and plants per speed to a `.mat` file.

        See `trainss.active.export.save_controller`.

        Parameters
        ----------
        path : str or pathlib.Path
            The file (``.mat`` is appended when missing).

        Returns
        -------
        pathlib.Path

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.save_controller(pathlib.Path(tempfile.mkdtemp()) / "k").suffix
        '.mat'
        """
        return save_controller(self, path)


def _verdicts(schedule: Schedule, speeds: np.ndarray, hold: bool = False) -> list[tuple[bool, float]]:
    """`stable_at` at each speed (independent eigen-solves, on threads)."""
    return thread_map(lambda U: stable_at(schedule, float(U), hold), speeds)


def _first_loss(schedule: Schedule, speeds: np.ndarray, known: list) -> tuple[float, str]:
    """First speed at which the closed loop loses stability (bisected to 1e-4), and its type.

    ``known`` holds the verdict (`schedule.stable_at`) at ``speeds`` where already computed (None
    elsewhere). A loop unstable at the first speed gives that speed and type ``"unstable"``; the ends'
    designs are held.
    """
    previous = None
    for U, stable in zip(speeds, known):
        stable = stable_at(schedule, float(U), hold=True)[0] if stable is None else stable
        if not stable:
            if previous is None:
                return float(U), "unstable"
            lo, hi = previous, float(U)
            while hi - lo > _CRITICAL_RTOL * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if stable_at(schedule, mid, hold=True)[0] else (lo, mid)
            eigenvalues = spectrum(schedule, hi, hold=True)
            lead = eigenvalues[np.argmax(eigenvalues.real)]
            # flutter when the leading eigenvalue's own frequency is resolved (a closed loop's fast poles are
            # no scale for it)
            return hi, "flutter" if is_oscillatory(lead, max(1.0, abs(lead))) else "divergence"
        previous = float(U)
    return math.nan, "none"


def _uncertainty(value: Any) -> dict:
    if value is None:
        return {}
    check_instance("uncertainty", value, dict, "of TrainParameters fields and relative ranges")
    if len(value) > _MAX_UNCERTAIN:
        raise InputError(f"uncertainty names {len(value)} fields; allowed at most {_MAX_UNCERTAIN} "
                         f"(2^{_MAX_UNCERTAIN} corners per speed)")
    fields = set(TrainParameters.__dataclass_fields__)
    out = {}
    for name, spread in value.items():
        if name not in fields or name in ("n_cars", "U"):
            raise InputError(f"uncertainty has key {name!r}; allowed: TrainParameters fields other than n_cars and U")
        out[name] = real_scalar(f"uncertainty[{name!r}]", spread, low=0.0, high=0.9)
    return out


def _perturbed(params: TrainParameters, corner: dict) -> TrainParameters:
    changes = {}
    for name, factor in corner.items():
        value = getattr(params, name)
        changes[name] = (tuple(float(v) * factor for v in value) if isinstance(value, tuple)
                         else float(value) * factor)
    return params.replace(**changes)


def _report_speeds(schedule: Schedule) -> np.ndarray:
    """The schedule speeds within the range and the midpoints between them (positive speeds)."""
    lo, hi = schedule.range_mps
    grid = np.unique(np.concatenate([[lo, hi], schedule.speeds_mps]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    both = np.unique(np.concatenate([grid, 0.5 * (grid[:-1] + grid[1:])]))
    return both[both > 0]


def _statistics(schedule: Schedule, params: TrainParameters, field: BuffetingForce, U: float, plant_at,
                keep_psd: bool = False):
    """loop_statistics at U, or None where the loop is not asymptotically stable (unbounded RMS)."""
    if not stable_at(schedule, U, hold=True)[0]:
        return None
    hardware = schedule.setting.hardware
    return loop_statistics(plant_at(U), schedule.controller_matrices(U, hold=True), params.replace(U=U), field,
                           noise_intensity(schedule.setting.layout) * DESIGN_SCALE.length**2,
                           dt=hardware.dt, delay_s=hardware.delay_s, keep_psd=keep_psd)


def _per_speed(schedule: Schedule, params: TrainParameters, field: BuffetingForce, speeds: np.ndarray,
               force_limit: float, saturation: float, stroke_limit: float, duration: float) -> SpeedReport:
    layout = schedule.setting.layout
    n_a, n_c = len(layout.actuators), len(layout.comfort)
    shape = (speeds.size, n_a, 2)
    force, crest, stroke, stroke_crest = (np.full(shape, math.inf) for _ in range(4))
    comfort = np.full((speeds.size, n_c, 3), math.inf)
    share = np.full(speeds.size, math.nan)
    names = layout.accelerations(weighted=True) + layout.strokes + [applied(n) for n in layout.actuator_names]
    found = thread_map(lambda U: _statistics(schedule, params, field, float(U), schedule.setting.analysis_plant),
                       speeds)
    for i, stats in enumerate(found):
        if stats is None:
            continue
        index = [stats.outputs.index(name) for name in names]
        rms, crossings = stats.rms[index], stats.zero_crossing_hz[index]
        c = crest_factor(crossings, duration)
        n_acc = 3 * n_c
        comfort[i] = rms[:n_acc].reshape(n_c, 3)
        stroke[i] = rms[n_acc:n_acc + 2 * n_a].reshape(n_a, 2)
        stroke_crest[i] = c[n_acc:n_acc + 2 * n_a].reshape(n_a, 2)
        force[i], crest[i] = rms[n_acc + 2 * n_a:].reshape(n_a, 2), c[n_acc + 2 * n_a:].reshape(n_a, 2)
        forces = np.asarray(index[n_acc + 2 * n_a:])
        worst = forces[np.argmax(stats.rms[forces])]
        share[i] = stats.noise_rms[worst] ** 2 / max(stats.rms[worst] ** 2, np.finfo(float).tiny)
    return SpeedReport(speeds_mps=speeds, force_rms_n=force, peak_force_n=crest * force, crest_factor=crest,
                       saturation_fraction=gaussian_exceedance(saturation, force), stroke_rms_m=stroke,
                       peak_stroke_m=stroke_crest * stroke, wd_rms_mps2=comfort, noise_share=share,
                       force_limit_n=force_limit, saturation_n=saturation, stroke_limit_m=stroke_limit,
                       peak_duration_s=duration)


def _robustness(schedule: Schedule, params: TrainParameters, speeds: np.ndarray, uncertainty: dict) -> RobustnessReport:
    found = thread_map(lambda U: margins_at(schedule, float(U)), speeds)
    corners = [dict(zip(uncertainty, signs)) for signs in itertools.product(
        *[(1 - spread, 1 + spread) for spread in uncertainty.values()])] if uncertainty else []
    worst = np.full(speeds.size if corners else 0, -math.inf)
    stable = np.ones(speeds.size if corners else 0, dtype=bool)
    s = schedule.setting
    for corner in corners:
        family = speed_model(_perturbed(params, corner))
        loop = PlantPolynomial.from_builder(plant_builder(family, s.layout, s.hardware,
                                                          delay_s=0.0 if s.hardware.sampled else s.hardware.delay_s),
                                            max(float(speeds[-1]), 1.0))
        perturbed = Schedule(setting=dataclasses.replace(s, loop_plant_polynomial=loop), speeds_mps=schedule.speeds_mps,
                             designs=schedule.designs, range_mps=schedule.range_mps, tabulated=schedule.tabulated)
        verdicts = _verdicts(perturbed, speeds, hold=True)
        stable &= np.array([v[0] for v in verdicts])
        worst = np.maximum(worst, [v[1] for v in verdicts])
    return RobustnessReport(speeds_mps=speeds, actuators=tuple(f[0] for f in found),
                            sensors=tuple(f[1] for f in found), uncertainty=uncertainty,
                            uncertain_abscissa=worst, uncertain_stable=stable, corners=len(corners))


@one_blas_thread
def design_active(params: TrainParameters, speeds: Any = None, *, actuators: Iterable[int] | None = None,
                  sensors: Iterable[int] | None = None, comfort_cars: Iterable[int] | None = None,
                  method: str = "lqg", force_limit: float = 5e3, acceleration_scale: float = 0.1,
                  stroke_scale: float = 1e-3, sigma: float = 0.5, sensor_noise: dict | None = None,
                  field: BuffetingForce | None = None, check_step: float = 2.0,
                  critical_scan_max: float | None = None, hardware: Hardware | None = None,
                  stroke_limit: float | None = None, peak_duration_s: float = 600.0,
                  uncertainty: dict | None = None, robustness: bool = True, certify_range: bool = True,
                  meet_limits: bool = False, hinf_weights: MixsynWeights | None = None,
                  controller_order: int | None = None) -> ActiveDesign:
    """Design an active lateral suspension, scheduled on the speed.

    Parameters
    ----------
    params : TrainParameters
        The train; comfort and forces are reported at its speed ``params.U``
        (> 0), which is added to the grid.
    speeds : array_like, optional
        Increasing speeds (m/s, >= 0) at which the controller is designed and
        between which it is scheduled; the designed range is from the first
        to the last (and ``params.U``; default 0, 20, ..., 400 m/s). Gains
        below the first positive speed are those of that speed.
    actuators : iterable of int, optional
        Cars with actuators at both supports (default every car).
    sensors : iterable of int, optional
        Cars whose strokes, support velocities and floor accelerations at the
        supports are measured (default the actuated cars).
    comfort_cars : iterable of int, optional
        Cars whose floor accelerations (front, centre, rear) are weighted
        (default the actuated cars).
    method : {"lqg", "hinf", "skyhook"}
        LQG on the floor accelerations, H-infinity on the W_d-weighted ones,
        or skyhook gains tuned by IPOPT (`trainss.active.tuning`).
    force_limit : float
        Actuator force that weighs as much as ``acceleration_scale`` of floor
        acceleration, N (5e-3 to 5e9); also the RMS limit checked at every
        speed of the range.
    acceleration_scale : float
        Floor acceleration that weighs one, m/s^2 (1e-7 to 1e5).
    stroke_scale : float
        Stroke of an actuated support that weighs one, m (1e-9 to 1e3). Each
        weight lies within a factor 1e6 of its default: further apart, the
        Riccati equations lose their digits.
    sigma : float
        Every closed-loop pole at a schedule speed has Re(s) <= -sigma, 1/s (>= 0).
    sensor_noise : dict, optional
        One-sided noise densities ``{"stroke": m, "velocity": m/s,
        "acceleration": m/s^2}`` per sqrt(Hz) (default `DEFAULT_SENSOR_NOISE`;
        each within a factor 1e6 of its default). Every reported RMS includes
        the noise's share.
    field : BuffetingForce, optional
        The random field (default `trainss.BuffetingForce()`).
    check_step : float
        Spacing (m/s, > 0) of the speeds at which the closed loop's eigenvalues
        are checked, besides the schedule speeds.
    critical_scan_max : float, optional
        Highest speed (m/s) scanned for the critical speeds (default twice the
        last grid speed).
    hardware : Hardware, optional
        Actuator and sensor dynamics, delay, sampling and the force saturation
        (default: ideal actuators and sensors, continuous time).
    stroke_limit : float, optional
        Clearance of the actuated supports, m (> 0): the expected peak stroke
        is checked against it at every speed (default: not checked).
    peak_duration_s : float
        Duration over which the expected peaks (Davenport's crest factor of
        the Gaussian response) are taken, s (1 to 1e6; default 600).
    uncertainty : dict, optional
        Relative half-ranges of `TrainParameters` fields, e.g.
        ``{"rho_car": 0.1, "k_f": 0.2, "C_N": 0.3}`` (each 0 to 0.9, at most
        4 fields): the loop's stability with the nominal controller is checked
        at every corner of that box at every speed of the range.
    robustness : bool
        Compute the margins at every speed of the range (default True).
    certify_range : bool
        Prove stability between the check speeds (`trainss.active.certificate`;
        default True).
    meet_limits : bool
        LQG only: at each schedule speed where the design's actuator RMS
        force exceeds ``force_limit`` or its expected peak the saturation
        (true field and noise), weigh the force more (its scale cut by a
        bisected factor, down to 1e-4) until both hold, with 3 % to spare for
        the interpolation between speeds (default False: the limits are
        checked and reported, not met by design). The factors are in
        ``schedule.to_dict()``.
    hinf_weights : MixsynWeights, optional
        H-infinity only: design on the mixed-sensitivity problem of these
        S/KS/T weights (`trainss.active.mixsyn`; the plant from the commands
        to the measurements, design units) instead of on the LQG's weighted
        floor accelerations, strokes and commands (default). The weights
        used are in ``schedule.to_dict()["hinf"]``.
    controller_order : int, optional
        H-infinity only: cut each schedule speed's controller to this order
        (1 to its full order) by balanced truncation of its stable part
        (`trainss.active.reduction`; the unstable part kept whole; an order
        above the states of nonzero Hankel singular value, short of the
        full one, is refused). A reduced controller whose closed loop is
        unstable at its schedule speed is refused. The full and reduced
        order, the Hankel singular values, the bound 2 sum(dropped) and the
        measured ||K - K_r||_inf (SI: N per m, m/s, m/s^2 measured) and the
        closed loop's norm with each controller are in
        ``schedule.to_dict()["hinf"]`` (default: not reduced).

    Returns
    -------
    ActiveDesign

    Notes
    -----
    The design model of the field is a band-pass filter per generalized force
    (`trainss.active.disturbance`); sensor noise is white with
    ``sensor_noise``'s densities (at a sampled loop's samples: variance the
    intensity over the period). The actuators and sensors are ideal unless
    ``hardware`` says otherwise.

    Examples
    --------
    >>> from trainss import design_active, preset
    >>> d = design_active(preset("sakuma2008-table2", n_cars=2), speeds=[0, 100, 200],
    ...                   critical_scan_max=300.0)
    >>> bool((d.wd_ratio < 1).all()), bool(d.stable)
    (True, True)
    """
    check_paper_car(params, "design_active", "its actuators push against the track and its design plant is the "
                    "paper car's")
    method = one_of("method", method, METHODS)
    U_design = real_scalar("params.U", params.U, low=0.0, low_open=True, unit="m/s")
    grid = increasing_grid("speeds", np.arange(0.0, 401.0, 20.0) if speeds is None else speeds,
                           low=0.0, unit="m/s", min_size=1)
    n = params.n_cars
    every = tuple(range(1, n + 1))
    actuated = cars("actuators", actuators, n, every)
    layout = Layout(n_cars=n, actuators=actuated, sensors=cars("sensors", sensors, n, actuated),
                    comfort=cars("comfort_cars", comfort_cars, n, actuated), noise=noise_densities(sensor_noise))
    weights = Weights(acceleration=weight("acceleration_scale", acceleration_scale, 0.1, "m/s^2") / DESIGN_SCALE.length,
                      stroke=weight("stroke_scale", stroke_scale, 1e-3, "m") / DESIGN_SCALE.length,
                      force=weight("force_limit", force_limit, 5e3, "N") / DESIGN_SCALE.force,
                      sigma=real_scalar("sigma", sigma, low=0.0, unit="1/s"))
    step = real_scalar("check_step", check_step, low=0.0, low_open=True, high=LARGEST_MAGNITUDE, unit="m/s")
    lo, hi = min(float(grid[0]), U_design), max(float(grid[-1]), U_design)
    scan_max = (2 * hi if critical_scan_max is None
                else real_scalar("critical_scan_max", critical_scan_max, low=hi, unit="m/s"))
    field_ = BuffetingForce() if field is None else check_instance("field", field, BuffetingForce)
    hardware_ = Hardware() if hardware is None else check_instance("hardware", hardware, Hardware)
    clearance = math.inf if stroke_limit is None else real_scalar("stroke_limit", stroke_limit, low=0.0,
                                                                   low_open=True, high=1e3, unit="m")
    duration = real_scalar("peak_duration_s", peak_duration_s, low=1.0, high=1e6, unit="s")
    spreads = _uncertainty(uncertainty)
    if hinf_weights is not None:
        check_instance("hinf_weights", hinf_weights, MixsynWeights)
        if method != "hinf":
            raise InputError(f"hinf_weights is for method='hinf'; method = {method!r}")
        check_poles(hinf_weights, weights.sigma)
    if controller_order is not None:
        if method != "hinf":
            # the LQG schedule interpolates gains of an observer that carries A(U): there is no one controller to cut
            raise InputError(f"controller_order = {controller_order!r} is for method='hinf'; method = {method!r}")
        positive_int("controller_order", controller_order)
    if meet_limits and method != "lqg":
        raise InputError(f"meet_limits = True is for method='lqg'; method = {method!r} (skyhook meets the force "
                         "limit by its tuning)")
    check_count = (hi - lo) / step + grid.size + 1
    require_at_most(check_count, MAX_CHECK_SPEEDS,
                    f"check_step = {check_step!r} m/s gives {check_count:.3g} check speeds over "
                    f"{lo:g}-{hi:g} m/s; allowed at most {MAX_CHECK_SPEEDS}: use a larger check_step")
    scan_count = scan_max / (5 * step) + 1
    require_at_most(scan_count, MAX_CHECK_SPEEDS,
                    f"critical_scan_max = {scan_max!r} m/s is out of range: scanned every 5 check_step = "
                    f"{5 * step:g} m/s it gives {scan_count:.3g} speeds; allowed range [{hi:g}, "
                    f"{5 * step * (MAX_CHECK_SPEEDS - 1):g}] m/s at this check_step")
    filters = 18 * len(layout.comfort) if hinf_weights is None else hinf_weights.states(len(layout.measurements),
                                                                                         len(layout.actuator_names))
    states = 4 * n + 4 * n + (filters if method == "hinf" else 0)
    require_at_most(states, MAX_ACTIVE_STATES,
                    f"the design model would have {states} states (4N train + 4N disturbance"
                    f"{' + the H-infinity weights' if method == 'hinf' else ''}); allowed at most {MAX_ACTIVE_STATES}: "
                    "use fewer cars or comfort cars")

    family = speed_model(params)
    disturbance = disturbance_model(params, field_)
    positive = np.concatenate([grid[grid > 0], [U_design]])
    lowest = float(np.min(positive))
    s = setting(method, family, layout, weights, hardware_, disturbance, lowest, span=max(hi, 1.0),
                mixsyn=hinf_weights, controller_order=controller_order)
    if hinf_weights is not None or controller_order is not None:
        # the weights' rank test, and the controller's order (the generalized plant's, the same at every speed)
        full = hinf_order(s, lowest)
        if controller_order is not None:
            positive_int("controller_order", controller_order, maximum=full)
    saturation = hardware_.saturation_n or _SATURATION_FACTOR * float(force_limit)
    if meet_limits:
        s = dataclasses.replace(s, limits=(params, field_, float(force_limit), saturation, duration))
    tuning = None
    if method == "skyhook":
        fixed, tuning = tune_skyhook(s, params, field_, positive, force_limit)
        s = dataclasses.replace(s, fixed=fixed)
    schedule = design_schedule(s, positive, (lo, hi))

    # stability at every check speed, by direct eigenvalues of the loop; the schedule is refined where the
    # margin falls below sigma / 2, where the certificate cannot prove stability between the check speeds, and
    # (meet_limits) where a speed of the range breaks a limit between the schedule speeds
    check = np.unique(np.concatenate([grid, [lo, hi, U_design], np.arange(lo, hi, step)]))
    verdicts = _verdicts(schedule, check)
    flags, closed = np.array([v[0] for v in verdicts]), np.array([v[1] for v in verdicts])
    certificate = per_speed = earlier = None
    saturation_limits = (float(force_limit), saturation, clearance, duration)
    for _ in range(_MAX_REFINEMENTS if schedule.rule != "constant" else 1):
        if schedule.rule != "constant":
            weak = check[((closed >= -0.5 * weights.sigma) | ~flags) & ~np.isin(check, schedule.speeds_mps)
                         & (check > 0)]
            added = weak[np.argsort(closed[np.isin(check, weak)])[::-1][:_REFINE_BATCH]]
        else:
            added = np.zeros(0)
        if not added.size and np.all(flags) and certify_range:
            certificate = earlier = certify(schedule, lo, hi, earlier)
            # where the loop's own eigenbasis fails the test, a design there has the same basis: not refined
            refinable = [(a, b) for a, b in certificate.failed_mps
                         if not any(c <= a and b <= d for c, d in certificate.ill_conditioned_mps)]
            added = np.array([0.5 * (a + b) for a, b in refinable] + [a for a, _ in refinable])
        if not added.size and meet_limits:
            per_speed = _per_speed(schedule, params, field_, _report_speeds(schedule), *saturation_limits)
            broken = ~(per_speed.force_ok & per_speed.peak_ok)
            added = per_speed.speeds_mps[broken]
        added = np.unique(added[(added > 0) & ~np.isin(added, schedule.speeds_mps)]) if added.size else added
        if not added.size or schedule.rule == "constant":
            break
        schedule = extend(schedule, added)
        certificate = per_speed = None
        redo = np.flatnonzero(uses(schedule, check, added))
        for i, verdict in zip(redo, _verdicts(schedule, check[redo])):
            flags[i], closed[i] = verdict
    stable = bool(np.all(flags))
    if certificate is None and certify_range and stable:
        certificate = certify(schedule, lo, hi, earlier)
    opened = np.max(family.eigenvalues(check).real, axis=1)

    # statistics at the design speed under the true field (and the noise), every car
    stems = {"a": [f"a_wd_{p}[{j}]" for j in every for p in FLOOR_POINTS],
             "d": [f"d_{e}[{j}]" for j in every for e in ("front", "rear")]}
    passive = plant(params, ("comfort", "strokes"))
    # a train that is not asymptotically stable at U has no stationary response: unbounded RMS
    drifts = not decays(eigensystem(np.asarray(passive.A)))
    passive_rms = (np.full(len(stems["a"] + stems["d"]), math.inf) if drifts
                   else _rms_of(lti_response(passive, params, field_), stems["a"] + stems["d"]))
    every_car = plant_builder(family, layout, hardware_, weighted=True, every_car=True,
                              delay_s=0.0 if hardware_.sampled else hardware_.delay_s)
    stats = _statistics(schedule, params, field_, U_design, every_car)
    names = stems["a"] + stems["d"] + [applied(a) for a in layout.actuator_names]
    active_rms = np.full(len(names), math.inf) if stats is None else np.array([stats.value(m) for m in names])
    split = 3 * n

    report_speeds = _report_speeds(schedule)
    if per_speed is None:
        per_speed = _per_speed(schedule, params, field_, report_speeds, *saturation_limits)
    robust = _robustness(schedule, params, report_speeds, spreads) if robustness and stable else None

    # first losses of stability, the train's and the closed loop's (the ends' designs held past the range)
    scan = np.unique(np.append(np.arange(0.0, scan_max, 5 * step), scan_max))
    found = onsets(params, scan) if scan.size >= 2 else ()
    passive_critical = (found[0].U_mps, found[0].type) if found else (math.nan, "none")
    beyond = np.arange(check[-1] + 5 * step, scan_max + 0.5 * step, 5 * step)
    active_critical = _first_loss(schedule, np.concatenate([check, beyond]), list(flags) + [None] * beyond.size)

    return ActiveDesign(
        method=method, params=params, actuators=layout.actuators, sensors=layout.sensors,
        comfort_cars=layout.comfort, schedule_speeds_mps=schedule.speeds_mps, check_speeds_mps=check,
        force_limit_n=float(force_limit), acceleration_scale_mps2=float(acceleration_scale),
        stroke_scale_m=float(stroke_scale), sigma=weights.sigma,
        passive_wd_rms_mps2=passive_rms[:split].reshape(n, 3), active_wd_rms_mps2=active_rms[:split].reshape(n, 3),
        passive_stroke_rms_m=passive_rms[split:].reshape(n, 2),
        active_stroke_rms_m=active_rms[split:split + 2 * n].reshape(n, 2),
        actuator_rms_n=active_rms[split + 2 * n:].reshape(len(layout.actuators), 2),
        open_loop_abscissa=opened, closed_loop_abscissa=closed,
        critical_speed_passive_mps=float(passive_critical[0]), critical_type_passive=passive_critical[1],
        critical_speed_active_mps=active_critical[0], critical_type_active=active_critical[1],
        critical_scan_max_mps=float(scan_max), field=field_, closed_loop_stable=flags, hardware=hardware_,
        sensor_noise=dict(layout.noise), schedule=schedule, per_speed=per_speed, robustness=robust,
        certificate=certificate, tuning=tuning)


def _rms_of(response, names: list[str]) -> np.ndarray:
    rms = dict(zip(response.outputs, response.rms))
    return np.array([rms[name] for name in names])
