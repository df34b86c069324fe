"""`design_active_bogie` and its result `BogieActiveDesign`: a design checked on the whole train."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field as dataclass_field
from typing import Any

import numpy as np

from ..._arguments import check_instance
from ..._checks import car_list, increasing_grid, real_scalar
from ..._threads import one_blas_thread
from ...buffeting import BuffetingForce
from ...errors import InputError
from ...model import speed_model
from ...parameters import BogieTrainParameters
from ...statespace import FLOOR_POINTS
from ...track import TrackIrregularity
from ..layout import DESIGN_SCALE, sensor_noise as noise_densities
from ._loop_rms import loop_rms
from ._lqg import LQGSchedule, lqg_schedule
from ._signals import (
    BOGIE_METHODS,
    ENDS,
    ROLL_OFF_HZ,
    SKYHOOK_RANGE,
    bogie_train,
    noise_density,
)
from ._skyhook import skyhook_controller, tune_skyhook_bogie, worst
from ._stability import LoopMatrix, StabilityCheck, stability_check
from .loop import bogie_loop

__all__ = ["BogieActiveDesign", "design_active_bogie"]


# ---- the result ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BogieActiveDesign:
    """An active secondary suspension checked on the whole train.

    SI units throughout.

    Every RMS value is taken on the whole train under the true sources (the
    buffeting field's cross-spectra, the track under every wheelset with its
    delay) at the check speed ``U_mps``, with the sensor noise's share; the
    passive values are the same train without the controller.

    Attributes
    ----------
    method : str
        ``"lqg"`` or ``"skyhook"``.
    cars : tuple of int
        The actuated cars (two actuators each: front and rear bogie).
    comfort_car : int
        The car whose floor comfort is reported.
    U_mps : float
        The check speed, m/s.
    worst_point : str
        The comfort car's worst floor point under control (``"front"``, ``"centre"`` or ``"rear"``).
    passive_wd_rms_mps2, wd_rms_mps2 : float
        The comfort car's worst floor point W_d-weighted RMS acceleration,
        passive (its own worst point) and active (all sources and the noise),
        m/s^2.
    reduction : float
        1 - wd_rms_mps2 / passive_wd_rms_mps2.
    wd_rms_points_mps2, passive_wd_rms_points_mps2 : ndarray
        W_d RMS at the floor points front, centre, rear, active and passive, m/s^2.
    wd_rms_by_source_mps2, passive_wd_rms_by_source_mps2 : dict
        The worst point's W_d RMS per source (and ``"noise"``), m/s^2.
    force_rms_n : ndarray
        RMS command of every actuator (``u_front[j]``, ``u_rear[j]`` per car), N.
    force_limit_n : float
        The RMS force limit, N.
    stroke_rms_m, passive_stroke_rms_m : ndarray
        RMS secondary stroke (body minus frame at the air springs) of the
        actuated cars' bogies, active and passive, m.
    clearance_m : float
        The bump-stop clearance (``bump_stop_clearance``), m.
    within_limits : bool
        Every RMS force within the limit and 3 sigma of every stroke within
        the clearance.
    stability : StabilityCheck
        The closed loop over the stability range (grid, first crossing,
        certificate).
    passive_critical_speed_mps : float or None
        The passive train's first loss of stability in the range, m/s.
    gain : float or None
        The skyhook gain c, N s/m (None for LQG).
    schedule : LQGSchedule or None
        The LQG controllers per schedule speed (None for skyhook).
    roll_off_hz : float or None
        The skyhook's roll-off corner, Hz (None: ideal, or LQG).

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.active import design_active_bogie
    >>> d = design_active_bogie(preset("hs-bogie", n_cars=1), "skyhook", gain=1e5, stability_range=None)
    >>> d.method, d.cars, round(d.passive_wd_rms_mps2, 3)
    ('skyhook', (1,), 0.341)
    """

    method: str
    cars: tuple
    comfort_car: int
    U_mps: float
    worst_point: str
    passive_wd_rms_mps2: float
    wd_rms_mps2: float
    reduction: float
    wd_rms_points_mps2: np.ndarray
    passive_wd_rms_points_mps2: np.ndarray
    wd_rms_by_source_mps2: dict
    passive_wd_rms_by_source_mps2: dict
    force_rms_n: np.ndarray
    force_limit_n: float
    stroke_rms_m: np.ndarray
    passive_stroke_rms_m: np.ndarray
    clearance_m: float
    within_limits: bool
    stability: StabilityCheck | None
    passive_critical_speed_mps: float | None
    gain: float | None = None
    schedule: LQGSchedule | None = dataclass_field(default=None, repr=False)
    roll_off_hz: float | None = None

    @property
    def stable(self) -> bool:
        """True when the closed loop is stable over the whole stability range (grid and certificate)."""
        return bool(self.stability is not None and self.stability.stable)

    def controller(self, U: float | None = None) -> tuple:
        """The controller's (A_k, B_k, C_k, D_k) at U, SI.

        Inputs `measurement_names` of the cars, outputs the commands (N).

        Parameters
        ----------
        U : float, optional
            Train speed, m/s (default the check speed).

        Returns
        -------
        tuple of ndarray

        Examples
        --------
        >>> from trainss import preset
        >>> from trainss.active import design_active_bogie
        >>> d = design_active_bogie(preset("hs-bogie", n_cars=1), "skyhook", gain=1e5, stability_range=None)
        >>> [m.shape for m in d.controller()]
        [(2, 2), (2, 6), (2, 2), (2, 6)]
        """
        U = self.U_mps if U is None else real_scalar("U", U, low=0.0, unit="m/s")
        if self.schedule is not None:
            return self.schedule.controller(U)
        if self.gain is None:
            raise InputError("this design has neither an LQG schedule nor a skyhook gain")
        return skyhook_controller(self.gain, self.cars, self.roll_off_hz)

    def to_dict(self) -> dict:
        """JSON-ready summary (SI).

        Examples
        --------
        >>> from trainss import preset
        >>> from trainss.active import design_active_bogie
        >>> d = design_active_bogie(preset("hs-bogie", n_cars=1), "skyhook", gain=1e5, stability_range=None)
        >>> d.to_dict()["within_limits"]
        True
        """
        stability = self.stability
        return {"method": self.method, "cars": list(self.cars), "comfort_car": self.comfort_car,
                "U_mps": self.U_mps, "worst_point": self.worst_point,
                "passive_wd_rms_mps2": self.passive_wd_rms_mps2, "wd_rms_mps2": self.wd_rms_mps2,
                "reduction": self.reduction, "force_rms_n": self.force_rms_n.tolist(),
                "force_limit_n": self.force_limit_n, "stroke_rms_m": self.stroke_rms_m.tolist(),
                "clearance_m": self.clearance_m, "within_limits": self.within_limits, "stable": self.stable,
                "critical_speed_mps": None if stability is None else stability.critical_speed_mps,
                "passive_critical_speed_mps": self.passive_critical_speed_mps, "gain": self.gain}


_STABILITY_RANGE = (0.0, 400.0)
_MAX_SPEED = 1000.0


@one_blas_thread
def design_active_bogie(params: BogieTrainParameters, method: str = "lqg", *, cars: Iterable[int] | None = None,
                        comfort_car: int | None = None, field: BuffetingForce | None = None,
                        track: TrackIrregularity | None = None, acceleration_scale: float = 0.1,
                        stroke_scale: float = 1e-3, force_limit: float = 5e3, sigma: float = 0.5,
                        schedule_speeds: Any = None, gain: float | None = None,
                        roll_off_hz: float | None = ROLL_OFF_HZ, sensor_noise: dict | None = None,
                        stability_range: tuple[float, float] | None = _STABILITY_RANGE, check_step: float = 2.0,
                        certify_range: bool = True, grid_density: float = 1.0) -> BogieActiveDesign:
    """LQG or skyhook on a bogie train's secondary actuators.

    The design is checked on the whole train.

    The actuators are the secondary lateral actuators of ``cars`` (between
    body and bogie frame, the reaction on the frame; `trainss.plant`'s
    ``"actuators"``). ``"lqg"``: one LQG per actuated car on its design model
    (the car alone, the buffeting field as band-pass noise, the track as the
    spectrum's exact rational shaping filter, W_d-weighted floor
    accelerations, strokes and forces weighted by Bryson's rule), scheduled
    on U. ``"skyhook"``: u = -c w_r / (s + w_r) v, the body's absolute
    lateral velocity at each actuator, c tuned on the whole train at
    ``params.U``. The check (`trainss.active.bogie`) is the whole train under the
    true sources and the sensor noise at ``params.U``, and its stability over
    ``stability_range``.

    Parameters
    ----------
    params : BogieTrainParameters
        The train, at the check speed ``params.U`` (> 0), m/s.
    method : {"lqg", "skyhook"}
        The controller.
    cars : iterable of int, optional
        The actuated cars (default the tail car, ``params.n_cars``).
    comfort_car : int, optional
        The car whose comfort is reported and tuned for (default the last actuated car).
    field : BuffetingForce, optional
        The buffeting field (default `trainss.BuffetingForce()`).
    track : TrackIrregularity, optional
        The track (default ``TrackIrregularity("german-low")``; the LQG needs a published spectrum).
    acceleration_scale : float
        LQG weight: W_d floor acceleration scale, m/s^2 (1e-4 to 1e3).
    stroke_scale : float
        LQG weight: secondary stroke scale, m (1e-9 to 1e3).
    force_limit : float
        RMS force limit of every actuator, N (1 to 1e9); the LQG's force scale.
    sigma : float
        LQG: the design model's train poles are shifted by sigma, 1/s (0 to 10).
    schedule_speeds : array_like, optional
        LQG design speeds, m/s (> 0; default 10, 20, ..., 400 and ``params.U``).
    gain : float, optional
        Skyhook gain c, N s/m (1e2 to 1e7; default tuned, `tune_skyhook_bogie`).
    roll_off_hz : float or None
        Skyhook roll-off corner, Hz (0.1 to 1e4; None: ideal, u = -c v, which
        passes the velocity noise to the force and has no finite RMS force).
    sensor_noise : dict, optional
        Noise densities (`trainss.active.DEFAULT_SENSOR_NOISE`'s keys).
    stability_range : tuple of float or None
        Speeds over which the loop's stability is checked, m/s (None: not checked).
    check_step : float
        Grid step of the stability check, m/s (0.01 to 100).
    certify_range : bool
        Prove stability between the grid speeds (`trainss.active.certificate`).
    grid_density : float
        Density of the response's frequency grid (`trainss.ride_response`).

    Returns
    -------
    BogieActiveDesign

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.active import design_active_bogie
    >>> d = design_active_bogie(preset("hs-bogie", n_cars=1), "skyhook", gain=1e5, stability_range=None)
    >>> d.worst_point, round(d.reduction, 2), bool(d.force_rms_n.max() < 5e3)
    ('rear', 0.41, True)
    """
    bogie_train(params)
    if params.jacobs or params.bogies != "free":
        raise InputError(f"params: jacobs = {params.jacobs!r}, bogies = {params.bogies!r}; the design model is "
                         "a car on its own two free bogies (jacobs = False, bogies = 'free')")
    U = real_scalar("params.U", params.U, low=0.0, low_open=True, high=_MAX_SPEED, unit="m/s")
    if method not in BOGIE_METHODS:
        raise InputError(f"method = {method!r}; allowed: {', '.join(repr(m) for m in BOGIE_METHODS)}")
    cars = (params.n_cars,) if cars is None else tuple(car_list("cars", cars, params.n_cars))
    comfort = cars[-1] if comfort_car is None else car_list("comfort_car", [comfort_car], params.n_cars)[0]
    field = BuffetingForce() if field is None else check_instance("field", field, BuffetingForce)
    track = TrackIrregularity("german-low") if track is None else check_instance("track", track, TrackIrregularity)
    weights = {"acceleration": real_scalar("acceleration_scale", acceleration_scale, low=1e-4, high=1e3,
                                           unit="m/s^2") / DESIGN_SCALE.length,
               "stroke": real_scalar("stroke_scale", stroke_scale, low=1e-9, high=1e3, unit="m")
               / DESIGN_SCALE.length,
               "force": real_scalar("force_limit", force_limit, low=1.0, high=1e9, unit="N") / DESIGN_SCALE.force}
    sigma = real_scalar("sigma", sigma, low=0.0, high=10.0, unit="1/s")
    noise = noise_densities(sensor_noise)
    if roll_off_hz is not None:
        roll_off_hz = real_scalar("roll_off_hz", roll_off_hz, low=0.1, high=1e4, unit="Hz")
    step = real_scalar("check_step", check_step, low=0.01, high=100.0, unit="m/s")
    density = real_scalar("grid_density", grid_density, low=1e-2, high=1e2)
    if stability_range is not None:
        if not hasattr(stability_range, "__len__") or len(stability_range) != 2:
            raise InputError(f"stability_range = {stability_range!r} is not a pair (low, high) of speeds in m/s")
        low = real_scalar("stability_range[0]", stability_range[0], low=0.0, high=_MAX_SPEED, unit="m/s")
        high = real_scalar("stability_range[1]", stability_range[1], low=low, low_open=True, high=_MAX_SPEED,
                           unit="m/s")
        stability_range = (low, high)
    sources = {"buffeting": field, "track": track}
    family = speed_model(params)
    schedule, c = None, None
    if method == "lqg":
        if schedule_speeds is None:
            speeds = np.unique(np.concatenate([np.arange(10.0, 401.0, 10.0), [U]]))
        else:
            speeds = increasing_grid("schedule_speeds", schedule_speeds, low=0.0, low_open=True, unit="m/s")
        schedule = lqg_schedule(params, cars, speeds, field, track, weights, noise, sigma)
        controller = schedule.controller
        breaks = list(speeds)
    else:
        c = (tune_skyhook_bogie(params, cars, comfort, sources, noise, weights["force"] * DESIGN_SCALE.force,
                                roll_off_hz, density) if gain is None
             else real_scalar("gain", gain, low=SKYHOOK_RANGE[0], high=SKYHOOK_RANGE[1], unit="N s/m"))
        fixed = skyhook_controller(c, cars, roll_off_hz)
        controller = lambda U: fixed  # noqa: E731
        breaks = []
    density_noise = noise_density(cars, noise)
    loop = bogie_loop(params, controller(U), cars, comfort_cars=[comfort], family=family)
    rms = loop_rms(loop, params, sources, density_noise, density)
    passive_loop = bogie_loop(params, skyhook_controller(0.0, cars, None), cars, comfort_cars=[comfort],
                              family=family)
    passive = loop_rms(passive_loop, params, sources, np.zeros_like(density_noise), density)
    point, active_worst = worst(rms, comfort)
    _, passive_worst = worst(passive, comfort)
    passive_point = worst(passive, comfort)[0]
    forces = np.array([rms.value(f"u_{e}[{j}]") for j in cars for e in ENDS])
    strokes = np.array([rms.value(f"ds_{e}[{j}]") for j in cars for e in ENDS])
    passive_strokes = np.array([passive.value(f"ds_{e}[{j}]") for j in cars for e in ENDS])
    clearance = float(params.bump_stop_clearance)
    limit = weights["force"] * DESIGN_SCALE.force
    stability, passive_critical = None, None
    if stability_range is not None:
        loop_matrix = LoopMatrix(params, cars, family)

        def matrix(speed: float) -> np.ndarray:
            return loop_matrix.matrix(speed, controller(speed))
        stability = stability_check(matrix, stability_range, step, breaks, bool(certify_range))
        passive_check = stability_check(family.state_matrix, stability_range, step, (), False)
        passive_critical = passive_check.critical_speed_mps
    return BogieActiveDesign(
        method=method, cars=cars, comfort_car=comfort, U_mps=U, worst_point=point,
        passive_wd_rms_mps2=passive_worst, wd_rms_mps2=active_worst, reduction=1.0 - active_worst / passive_worst,
        wd_rms_points_mps2=np.array([rms.value(f"a_wd_{p}[{comfort}]") for p in FLOOR_POINTS]),
        passive_wd_rms_points_mps2=np.array([passive.value(f"a_wd_{p}[{comfort}]") for p in FLOOR_POINTS]),
        wd_rms_by_source_mps2={s: rms.value(f"a_wd_{point}[{comfort}]", s) for s in rms.by_source},
        passive_wd_rms_by_source_mps2={s: passive.value(f"a_wd_{passive_point}[{comfort}]", s)
                                       for s in passive.by_source if s != "noise"},
        force_rms_n=forces, force_limit_n=limit, stroke_rms_m=strokes, passive_stroke_rms_m=passive_strokes,
        clearance_m=clearance, within_limits=bool(np.all(forces <= limit) and np.all(3 * strokes <= clearance)),
        stability=stability, passive_critical_speed_mps=passive_critical, gain=c, schedule=schedule,
        roll_off_hz=roll_off_hz if method == "skyhook" else None)
