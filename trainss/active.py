"""Active lateral suspension: speed-scheduled LQG and H-infinity controllers.

`design_active` puts actuators between the supports (bogies) and the bodies of
chosen cars (`trainss.plant`'s ``u_front[j]``, ``u_rear[j]``), measures the
strokes, the support velocities and the floor accelerations at the supports
of chosen cars, and designs a controller against the random tunnel buffeting
at every speed of a grid:

- ``method="lqg"``: LQR on the floor accelerations (front, centre, rear) of
  the comfort cars, the strokes of the actuated cars and the actuator forces,
  with a Kalman filter on the measurements; the gains are interpolated
  linearly in U between the grid speeds and the controller carries the exact
  A(U) of `trainss.speed_model`, so it is an observer-based controller
  scheduled on the speed;
- ``method="hinf"``: H-infinity synthesis (slycot's SB10AD) on the W_d-weighted
  floor accelerations (`trainss.plant` outputs ``"comfort"``), the strokes and
  the forces; the controller of the nearest grid speed is used.

Weights follow Bryson's rule: each output is divided by its scale
(``acceleration_scale``, ``stroke_scale``) and each actuator force by the force
limit. The design model of the disturbance gives every generalized force
(``Fy[j]``, ``Mz[j]``) an independent second-order band-pass spectrum with the
centre, half-power bandwidth and variance of that force under the field; the
design is done in mm, mrad and kN (`trainss.PlantScale`), and both gains
place every closed-loop pole at Re(s) <= -``sigma`` at the grid speeds (the
Riccati equations are solved for A + sigma I).

The result is checked by routes other than the design's: the closed loop is
built by `control.interconnect` from the SI plant and the SI controller at
every check speed and its eigenvalues are computed directly; the comfort and
the actuator forces come from the true field's cross-spectra
(`trainss.lti_response`), not from the design model; the first
critical speed of the closed loop is found by scanning those eigenvalues past
the grid with the last gains held.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Iterable

import control
import numpy as np
import scipy.linalg

from ._arguments import check_instance, check_paper_car
from ._checks import car_list, increasing_grid, one_of, real_scalar
from ._critical import eigensystem, is_oscillatory, system_all_decaying, system_decaying_mask
from ._limits import MAX_ACTIVE_STATES, MAX_CHECK_SPEEDS, require_at_most
from .buffeting import BuffetingForce, force_csd
from .errors import InputError, InputTypeError
from .lti import lti_response
from .model import SpeedModel, speed_model
from .parameters import LARGEST_MAGNITUDE, TrainParameters
from .plots import plot_active_design
from .stability import onsets
from .statespace import FLOOR_POINTS, PlantScale, output_names, plant

__all__ = ["METHODS", "ActiveDesign", "design_active", "DEFAULT_SENSOR_NOISE"]

METHODS = ("lqg", "hinf")

DEFAULT_SENSOR_NOISE = {"stroke": 1e-5, "velocity": 1e-4, "acceleration": 1e-3}
"""One-sided noise densities of the sensors: m, m/s and m/s^2 per sqrt(Hz)."""

_DESIGN_SCALE = PlantScale(length=1e-3, angle=1e-3, force=1e3)  # mm, mrad, kN
_HALF_POWER = math.sqrt(2 * math.log(2))
_CRITICAL_RTOL = 1e-4
_SUBOPTIMAL = (1.1, 1.25, 1.5, 2.0, 4.0)
_GAMMA_RTOL = 0.01  # SB10AD's bisection stops within 1 % of the optimal gamma
_MAX_REFINEMENTS = 8
_REFINE_BATCH = 4
_WEIGHT_SPAN = 1e6  # each weight within this factor of its default: beyond, Q / R spans > 1e24 and the
# Riccati equations lose their digits


# ---- the design model -------------------------------------------------------------------------
@dataclass(frozen=True)
class _Disturbance:
    """Band-pass model of each generalized force at the reference speed U_ref."""

    rms: np.ndarray  # (2N,) N and N m at U_ref
    centre_hz: np.ndarray  # (2N,) at U_ref
    zeta: np.ndarray  # (2N,)
    U_ref: float

    def filters(self, U: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Block-diagonal (A_F, B_F, C_F) at U, scaled units, unit-intensity white noise in."""
        ratio = U / self.U_ref
        blocks_A, blocks_B, blocks_C = [], [], []
        for rms, f_c, zeta in zip(self.rms * ratio**2 / _DESIGN_SCALE.force, self.centre_hz * ratio, self.zeta):
            w = 2 * math.pi * f_c
            # 2 zeta w s / (s^2 + 2 zeta w s + w^2) has H2 norm sqrt(zeta w)
            gain = rms / math.sqrt(zeta * w)
            blocks_A.append(np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]]))
            blocks_B.append(np.array([[0.0], [gain]]))
            blocks_C.append(np.array([[0.0, 2 * zeta * w]]))
        return (scipy.linalg.block_diag(*blocks_A), scipy.linalg.block_diag(*blocks_B),
                scipy.linalg.block_diag(*blocks_C))


def _disturbance(params: TrainParameters, field_: BuffetingForce) -> _Disturbance:
    """Per-input variance, spectral centre and log-width of the field's generalized forces at U."""
    lo, hi = field_.band_hz(params)
    f = np.geomspace(lo, hi, 2001)
    spectra = np.real(np.diagonal(force_csd(params, field_, f), axis1=1, axis2=2))  # (n_f, 2N)
    variance = np.trapezoid(spectra, f, axis=0)
    if not np.all(variance > 0):
        raise InputError("the buffeting field gives a zero generalized force on some car; "
                         "the design model needs every force to be excited (check C_E, rho_f and U)")
    log_f = np.log(f)[:, None]
    mean = np.trapezoid(spectra * log_f, f, axis=0) / variance
    spread = np.sqrt(np.maximum(np.trapezoid(spectra * (log_f - mean) ** 2, f, axis=0) / variance, 1e-6))
    return _Disturbance(rms=np.sqrt(variance), centre_hz=np.exp(mean), zeta=np.sinh(_HALF_POWER * spread),
                        U_ref=float(params.U))


@dataclass(frozen=True)
class _Layout:
    """Which cars carry actuators, sensors and comfort weights, and the noise."""

    actuators: tuple[int, ...]
    sensors: tuple[int, ...]
    comfort: tuple[int, ...]
    noise: dict

    def plant(self, family: SpeedModel, U: float, comfort: bool):
        groups = ("strokes", "supports", "floor") + (("comfort",) if comfort else ())
        cars = {"strokes": sorted(set(self.sensors) | set(self.actuators)), "supports": list(self.sensors),
                "floor": sorted(set(self.sensors) | set(self.comfort))}
        if comfort:
            cars["comfort"] = list(self.comfort)
        return plant(family, groups, U=U, inputs=("forces", "actuators"), actuators=self.actuators,
                     output_cars=cars, scale=_DESIGN_SCALE)

    @property
    def measurements(self) -> list[str]:
        return ([f"d_{e}[{j}]" for j in self.sensors for e in ("front", "rear")]
                + [f"v_{e}[{j}]" for j in self.sensors for e in ("front", "rear")]
                + [f"a_{e}[{j}]" for j in self.sensors for e in ("front", "rear")])

    @property
    def actuator_names(self) -> list[str]:
        return [f"u_{e}[{j}]" for j in self.actuators for e in ("front", "rear")]

    def noise_intensity(self) -> np.ndarray:
        """Two-sided intensities (scaled units^2 s) of the measurement noises."""
        kinds = {"d": "stroke", "v": "velocity", "a": "acceleration"}
        density = np.array([self.noise[kinds[name[0]]] for name in self.measurements]) / _DESIGN_SCALE.length
        return density**2 / 2


@dataclass(frozen=True)
class _Model:
    """The augmented design model x_a = (train, disturbance filters) at one speed, scaled units."""

    A: np.ndarray
    B_u: np.ndarray
    G: np.ndarray  # unit white noise of the filters
    outputs: list[str]
    C: np.ndarray
    D_u: np.ndarray


def _model(family: SpeedModel, layout: _Layout, disturbance: _Disturbance, U: float, comfort: bool,
           lowest: float) -> _Model:
    """The design model at U; below ``lowest`` (the first grid speed) the disturbance is held at it."""
    sys = layout.plant(family, U, comfort)
    n_forces = 2 * family.n_cars
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    A_F, B_F, C_F = disturbance.filters(max(U, lowest))
    n, n_f = A.shape[0], A_F.shape[0]
    A_a = np.block([[A, B[:, :n_forces] @ C_F], [np.zeros((n_f, n)), A_F]])
    return _Model(A=A_a, B_u=np.vstack([B[:, n_forces:], np.zeros((n_f, B.shape[1] - n_forces))]),
                  G=np.vstack([np.zeros((n, B_F.shape[1])), B_F]), outputs=list(sys.output_labels),
                  C=np.hstack([C, D[:, :n_forces] @ C_F]), D_u=D[:, n_forces:])


@dataclass(frozen=True)
class _Weights:
    acceleration: float  # scaled units
    stroke: float
    force: float
    sigma: float


def _performance(model: _Model, layout: _Layout, weights: _Weights, comfort: bool):
    """C_z, D_z of z = (floor or W_d accelerations / scale, strokes / scale, forces / limit)."""
    prefix = "a_wd_" if comfort else "a_"
    accel = [model.outputs.index(f"{prefix}{p}[{j}]") for j in layout.comfort for p in FLOOR_POINTS]
    strokes = [model.outputs.index(f"d_{e}[{j}]") for j in layout.actuators for e in ("front", "rear")]
    n_u = model.B_u.shape[1]
    C_z = np.vstack([model.C[accel] / weights.acceleration, model.C[strokes] / weights.stroke,
                     np.zeros((n_u, model.A.shape[0]))])
    D_z = np.vstack([model.D_u[accel] / weights.acceleration, model.D_u[strokes] / weights.stroke,
                     np.eye(n_u) / weights.force])
    return C_z, D_z


def _measured(model: _Model, layout: _Layout) -> tuple[np.ndarray, np.ndarray]:
    rows = [model.outputs.index(name) for name in layout.measurements]
    return model.C[rows], model.D_u[rows]


def _require_reachable(model: _Model, layout: _Layout, sigma: float, U: float) -> None:
    """Refuse a sigma that no controller reaches: a mode with Re(s) > -sigma that the actuators
    cannot move or the sensors cannot see (the Hautus test: [A - s I, B_u] or [A - s I; C_m]
    loses rank, to 1e-9 of its norm; the Riccati equations of A + sigma I would have no
    stabilizing solution). Singular values, not eigenvectors, so a repeated root is tested too."""
    A = model.A
    n = A.shape[0]
    n_train = n - model.G.shape[0]
    C_m, _ = _measured(model, layout)
    eigenvalues = eigensystem(A)
    # a mode that does not decay (undamped to round-off) counts as reaching Re(s) = 0 > -sigma
    decays = system_decaying_mask(eigenvalues)
    slow = (eigenvalues.real >= -sigma - 1e-9 * np.abs(eigenvalues)) | ~decays
    for i in np.flatnonzero(slow)[np.argsort(-eigenvalues[slow].real)]:
        s = eigenvalues[i]
        shifted = A - s * np.eye(n)
        for pencil, cannot in ((np.hstack([shifted, model.B_u]), "the actuators cannot move"),
                               (np.vstack([shifted, C_m]).conj().T, "the sensors cannot see")):
            values = np.linalg.svd(pencil, compute_uv=False)
            if values[-1] > 1e-9 * max(values[0], np.finfo(float).tiny):
                continue
            share = np.linalg.norm(np.linalg.svd(pencil)[0][n_train:, -1])  # where the blocked mode lives
            # the disturbance's band-pass filters are stable by construction: an undamped mode is the train's
            damped = bool(decays[i])
            owner = ("the design model's disturbance (its band-pass filters, slowest at the lowest positive grid "
                     "speed)" if share > 0.5 and damped else "the train")
            mode = f"{cannot} a mode of {owner} at s = {s:.3g} 1/s"
            if not damped:
                raise InputError(f"params: at U = {U:g} m/s {mode}, which is not damped: no controller with actuators "
                                 f"on cars {list(layout.actuators)} and sensors on cars {list(layout.sensors)} "
                                 "makes the train asymptotically stable, whatever sigma")
            raise InputError(f"sigma = {sigma:g} 1/s is out of range at U = {U:g} m/s: {mode}, so no controller puts "
                             f"it at Re(s) <= -sigma; allowed range [0, {-s.real:.3g}) 1/s here")


def _lqg_gains(model: _Model, layout: _Layout, weights: _Weights) -> tuple[np.ndarray, np.ndarray]:
    C_z, D_z = _performance(model, layout, weights, comfort=False)
    C_m, _ = _measured(model, layout)
    shifted = model.A + weights.sigma * np.eye(model.A.shape[0])
    K, _, _ = control.lqr(shifted, model.B_u, C_z.T @ C_z, D_z.T @ D_z, C_z.T @ D_z, method="scipy")
    L, _, _ = control.lqe(shifted, model.G, C_m, np.eye(model.G.shape[1]), np.diag(layout.noise_intensity()),
                          method="scipy")
    return np.asarray(K), np.asarray(L)


def _lqg_controller(model: _Model, layout: _Layout, K: np.ndarray, L: np.ndarray):
    """(A_k, B_k, C_k, D_k) of the observer-based controller, scaled units."""
    C_m, D_m = _measured(model, layout)
    A_k = model.A - model.B_u @ K - L @ (C_m - D_m @ K)
    return A_k, L, -K, np.zeros((K.shape[0], L.shape[1]))


def _hinf_controller(model: _Model, layout: _Layout, weights: _Weights, lqg, U: float):
    """SB10AD on the sigma-shifted generalized plant; gamma started from the LQG loop's."""
    try:
        from slycot import sb10ad
        from slycot.exceptions import SlycotArithmeticError
    except ImportError:  # pragma: no cover - exercised only without the control extra
        raise ImportError("method='hinf' needs slycot: pip install 'trainss[control]'") from None
    C_z, D_z = _performance(model, layout, weights, comfort=True)
    C_m, D_m = _measured(model, layout)
    n, n_w, n_u, n_y = model.A.shape[0], model.G.shape[1], model.B_u.shape[1], C_m.shape[0]
    noise = np.diag(np.sqrt(layout.noise_intensity()))
    A = model.A + weights.sigma * np.eye(n)
    B = np.hstack([model.G, np.zeros((n, n_y)), model.B_u])
    C = np.vstack([C_z, C_m])
    D = np.block([[np.zeros((C_z.shape[0], n_w + n_y)), D_z], [np.zeros((n_y, n_w)), noise, D_m]])
    generalized = control.ss(A, B, C, D)
    # a gamma the LQG controller (stabilizing for the shifted plant too) already achieves
    A_k, B_k, C_k, D_k = lqg
    start = generalized.lft(control.ss(A_k + weights.sigma * np.eye(A_k.shape[0]), B_k, C_k, D_k), n_u, n_y)
    gamma0 = 1.01 * float(control.norm(start, "inf"))
    failed = (f"method = 'hinf': SB10AD (slycot) finds no stabilizing H-infinity controller at U = {U:g} m/s for "
              f"these weights and this field, though the LQG controller reaches gamma = {gamma0:.4g}; use "
              "method='lqg' or weights and field nearer the defaults")
    try:
        gamma_opt = sb10ad(n, n_w + n_y + n_u, C.shape[0], n_u, n_y, gamma0, A, B, C, D, job=1, gtol=_GAMMA_RTOL)[0]
    except SlycotArithmeticError:
        raise InputError(failed) from None
    # the controller of a suboptimal gamma: the optimal one is near-singular, and SB10AD's
    # bisection can stop just below the gamma its own stability test accepts
    for factor in _SUBOPTIMAL:
        gamma = min(factor * gamma_opt, gamma0)
        try:
            out = sb10ad(n, n_w + n_y + n_u, C.shape[0], n_u, n_y, gamma, A, B, C, D, job=4)
        except SlycotArithmeticError:
            continue
        A_k, B_k, C_k, D_k = out[1:5]
        return A_k - weights.sigma * np.eye(A_k.shape[0]), B_k, C_k, D_k
    raise InputError(failed)


# ---- the result ---------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ActiveDesign:
    """An active suspension scheduled on the speed, and its checks.

    Attributes
    ----------
    method : str
        ``"lqg"`` or ``"hinf"``.
    params : TrainParameters
        The train; its ``U`` is the speed at which comfort is reported.
    actuators, sensors, comfort_cars : tuple of int
        Cars with actuators, with sensors, and whose comfort is weighted.
    schedule_speeds_mps : ndarray
        Grid speeds at which the controller was designed, m/s.
    check_speeds_mps : ndarray
        Speeds at which the closed loop's eigenvalues were computed, m/s.
    force_limit_n, acceleration_scale_mps2, stroke_scale_m, sigma : float
        The weights (N, m/s^2, m) and the pole-placement margin (1/s).
    passive_wd_rms_mps2, active_wd_rms_mps2 : ndarray, shape (N, 3)
        W_d-weighted RMS floor acceleration (front, centre, rear support) of
        every car under the field at ``params.U``, without and with control;
        the passive ones are ``inf`` where the train alone is not
        asymptotically stable at ``params.U`` (its response is unbounded).
    passive_stroke_rms_m, active_stroke_rms_m : ndarray, shape (N, 2)
        RMS stroke (front, rear) of every car.
    actuator_rms_n : ndarray, shape (len(actuators), 2)
        RMS force of the front and rear actuator of each actuated car, N.
    open_loop_abscissa, closed_loop_abscissa : ndarray
        max Re(s) (1/s) of the train and of the closed loop at each check speed.
    closed_loop_stable : ndarray of bool
        Whether every closed-loop eigenvalue decays at each check speed:
        Re(s) < -1e-12 max(1, |s|), eigenvalue by eigenvalue (a closed loop's
        fast controller poles are no scale for its slow modes).
    critical_speed_passive_mps, critical_speed_active_mps : float
        First speed (m/s) at which the train (the closed loop) loses stability;
        NaN when it stays stable up to ``critical_scan_max_mps``.
    critical_type_passive, critical_type_active : str
        ``"flutter"``, ``"divergence"`` or ``"none"``.
    critical_scan_max_mps : float
        Highest speed scanned for the critical speeds, m/s (the gains of the
        last grid speed are held beyond it).
    field : BuffetingForce
        The random field the design is against.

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
    closed_loop_stable: np.ndarray
    critical_speed_passive_mps: float
    critical_type_passive: str
    critical_speed_active_mps: float
    critical_type_active: str
    critical_scan_max_mps: float
    field: BuffetingForce
    _schedule: Any = field(repr=False)

    @property
    def stable(self) -> bool:
        """True when the closed loop is asymptotically stable at every check speed."""
        return bool(np.all(self.closed_loop_stable))

    @property
    def wd_ratio(self) -> np.ndarray:
        """active / passive W_d RMS, shape (N, 3)."""
        return self.active_wd_rms_mps2 / self.passive_wd_rms_mps2

    def controller(self, U: float) -> control.StateSpace:
        """The controller at speed U, SI units.

        Parameters
        ----------
        U : float
            Train speed, m/s (0 to 1e30).

        Returns
        -------
        control.StateSpace
            Inputs ``d_front[j]``, ``d_rear[j]`` (m), ``v_front[j]``,
            ``v_rear[j]`` (m/s), ``a_front[j]``, ``a_rear[j]`` (m/s^2) of the
            sensor cars; outputs ``u_front[j]``, ``u_rear[j]`` (N).

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> d.controller(75.0).output_labels
        ['u_front[1]', 'u_rear[1]']
        """
        return self._schedule.controller(real_scalar("U", U, low=0.0, high=LARGEST_MAGNITUDE, unit="m/s"))

    def closed_loop(self, U: float, outputs: Iterable[str] | str = ("comfort",)) -> control.StateSpace:
        """The train with the controller at speed U, SI units.

        Parameters
        ----------
        U : float
            Train speed, m/s (0 to 1e30).
        outputs : str or iterable of str
            Output groups of the train (see `trainss.plant`), every car; the
            actuator forces ``u_front[j]``, ``u_rear[j]`` (N) follow them.

        Returns
        -------
        control.StateSpace
            Inputs ``Fy[j]``, ``Mz[j]`` (N, N m); built by `control.interconnect`.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> d.closed_loop(100.0, "floor").output_labels[-1]
        'u_rear[1]'
        """
        return self._schedule.closed_loop(real_scalar("U", U, low=0.0, high=LARGEST_MAGNITUDE, unit="m/s"), outputs)

    def to_dict(self) -> dict:
        """JSON-ready summary (SI; NaN as None is left to the printer).

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100],
        ...                   critical_scan_max=200.0)
        >>> sorted(d.to_dict())[:3]
        ['actuators', 'cars', 'closed_loop']
        """
        cars = []
        for j in range(self.params.n_cars):
            cars.append({"car": j + 1,
                         "a_wd_rms_mps2": {
                             "passive": dict(zip(FLOOR_POINTS, self.passive_wd_rms_mps2[j].tolist())),
                             "active": dict(zip(FLOOR_POINTS, self.active_wd_rms_mps2[j].tolist()))},
                         "ratio": dict(zip(FLOOR_POINTS, self.wd_ratio[j].tolist())),
                         "stroke_rms_m": {"passive": self.passive_stroke_rms_m[j].tolist(),
                                          "active": self.active_stroke_rms_m[j].tolist()}})
        actuators = [{"car": car, "front_rms_n": float(f), "rear_rms_n": float(r)}
                     for car, (f, r) in zip(self.actuators, self.actuator_rms_n)]
        worst = int(np.argmax(self.closed_loop_abscissa))
        return {"method": self.method, "speed_mps": float(self.params.U),
                "actuators": actuators, "sensors": list(self.sensors), "comfort_cars": list(self.comfort_cars),
                "force_limit_n": self.force_limit_n, "within_force_limit": bool(
                    np.all(self.actuator_rms_n <= self.force_limit_n)),
                "weights": {"acceleration_scale_mps2": self.acceleration_scale_mps2,
                            "stroke_scale_m": self.stroke_scale_m, "sigma_per_s": self.sigma},
                "cars": cars,
                "closed_loop": {"stable": self.stable, "speeds_mps": [float(self.check_speeds_mps[0]),
                                                                     float(self.check_speeds_mps[-1])],
                                "max_real_part_per_s": float(self.closed_loop_abscissa[worst]),
                                "at_speed_mps": float(self.check_speeds_mps[worst]),
                                "schedule_speeds_mps": self.schedule_speeds_mps.tolist()},
                "critical_speed": {
                    "passive": {"U_mps": self.critical_speed_passive_mps, "type": self.critical_type_passive},
                    "active": {"U_mps": self.critical_speed_active_mps, "type": self.critical_type_active},
                    "scanned_up_to_mps": self.critical_scan_max_mps}}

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


# ---- scheduling ---------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Schedule:
    method: str
    family: SpeedModel
    layout: _Layout
    disturbance: _Disturbance
    weights: _Weights
    lowest: float  # below it the design model's disturbance is held
    speeds: np.ndarray
    gains: tuple  # lqg: (K, L) per speed; hinf: (A_k, B_k, C_k, D_k) per speed

    def _design(self, U: float):
        model = _model(self.family, self.layout, self.disturbance, U, comfort=self.method == "hinf",
                       lowest=self.lowest)
        _require_reachable(model, self.layout, self.weights.sigma, U)
        try:
            K, L = _lqg_gains(model, self.layout, self.weights)
            if self.method == "lqg":
                return K, L
            return _hinf_controller(model, self.layout, self.weights, _lqg_controller(model, self.layout, K, L), U)
        except InputError:
            raise
        except (np.linalg.LinAlgError, ValueError, control.ControlArgument) as exc:  # ill-conditioned Riccati equations
            magnitudes = np.abs(model.A[model.A != 0])
            raise InputError(f"params: the design's Riccati equations at U = {U:g} m/s have no accurate solution for "
                             f"this train and these weights (scipy: {str(exc).split(';')[0]}); the entries of its state "
                             f"matrix span {magnitudes.max() / magnitudes.min():.1e} in magnitude") from None

    def extended(self, speeds: Iterable[float]) -> "_Schedule":
        """The schedule with designs at further speeds."""
        new = [float(U) for U in np.unique(np.asarray(list(speeds), dtype=float)) if U not in self.speeds]
        merged = dict(zip(self.speeds.tolist(), self.gains))
        merged.update({U: self._design(U) for U in new})
        order = sorted(merged)
        return dataclasses.replace(self, speeds=np.array(order), gains=tuple(merged[U] for U in order))

    def uses(self, speeds: np.ndarray, designs: np.ndarray) -> np.ndarray:
        """Which of ``speeds`` have a controller made from any of the grid speeds ``designs``."""
        grid = self.speeds
        if self.method == "hinf":
            nearest = grid[np.argmin(np.abs(speeds[:, None] - grid[None, :]), axis=1)]
            return np.isin(nearest, designs)
        upper = np.clip(np.searchsorted(grid, speeds), 0, grid.size - 1)
        lower = np.clip(upper - 1, 0, grid.size - 1)
        return np.isin(grid[upper], designs) | np.isin(grid[lower], designs)

    def _scaled_controller(self, U: float):
        if self.method == "hinf":
            return self.gains[int(np.argmin(np.abs(self.speeds - U)))]
        # linear interpolation of the gains, held outside the grid; the model is exact at U
        K = _interpolate(self.speeds, [g[0] for g in self.gains], U)
        L = _interpolate(self.speeds, [g[1] for g in self.gains], U)
        model = _model(self.family, self.layout, self.disturbance, U, comfort=False, lowest=self.lowest)
        return _lqg_controller(model, self.layout, K, L)

    def controller(self, U: float) -> control.StateSpace:
        A_k, B_k, C_k, D_k = self._scaled_controller(U)
        # measurements in m (m/s, m/s^2) -> mm; forces kN -> N
        factor = _DESIGN_SCALE.force / _DESIGN_SCALE.length
        return control.ss(A_k, B_k / _DESIGN_SCALE.length, _DESIGN_SCALE.force * C_k, factor * D_k,
                          inputs=self.layout.measurements, outputs=self.layout.actuator_names,
                          states=[f"xk[{i}]" for i in range(A_k.shape[0])], name="controller",
                          params={"U": float(U), "method": self.method})

    def closed_loop(self, U: float, outputs: Iterable[str] | str) -> control.StateSpace:
        groups = [outputs] if isinstance(outputs, str) else list(outputs)
        train = plant(self.family, tuple(dict.fromkeys(groups + ["strokes", "supports", "floor"])), U=U,
                      inputs=("forces", "actuators"), actuators=self.layout.actuators, name="train")
        shown = [name for name in train.output_labels if name.split("[")[0] in _group_stems(groups)]
        names = shown + self.layout.actuator_names
        return control.interconnect([train, self.controller(U)], inplist=train.input_labels[:2 * self.family.n_cars],
                                    inputs=train.input_labels[:2 * self.family.n_cars], outlist=names,
                                    outputs=names, check_unused=False, name="closed loop")

    def eigenvalues(self, U: float) -> np.ndarray:
        """The closed loop's eigenvalues at U, 1/s."""
        return eigensystem(np.asarray(self.closed_loop(U, "centre").A))

    def stable(self, U: float) -> bool:
        """Whether the closed loop is asymptotically stable at U (`_critical.system_all_decaying`)."""
        return system_all_decaying(self.eigenvalues(U))


def _group_stems(groups: list[str]) -> set[str]:
    return {name.split("[")[0] for name in output_names(1, groups)}


def _interpolate(speeds: np.ndarray, values: list, U: float) -> np.ndarray:
    if U <= speeds[0]:
        return values[0]
    if U >= speeds[-1]:
        return values[-1]
    i = int(np.searchsorted(speeds, U)) - 1
    t = (U - speeds[i]) / (speeds[i + 1] - speeds[i])
    return (1 - t) * values[i] + t * values[i + 1]


# ---- checks and statistics ----------------------------------------------------------------------
def _cars(argument: str, value: Any, n_cars: int, default: tuple[int, ...]) -> tuple[int, ...]:
    return default if value is None else tuple(car_list(argument, value, n_cars))


def _noise(value: Any) -> dict:
    noise = dict(DEFAULT_SENSOR_NOISE)
    if value is None:
        return noise
    if not isinstance(value, dict):
        check_instance("sensor_noise", value, dict, f"keys {sorted(DEFAULT_SENSOR_NOISE)}")
    unknown = sorted(set(value) - set(DEFAULT_SENSOR_NOISE))
    if unknown:
        raise InputError(f"sensor_noise has unknown key(s) {unknown}; allowed keys: {sorted(DEFAULT_SENSOR_NOISE)}")
    for key, density in value.items():
        default = DEFAULT_SENSOR_NOISE[key]
        noise[key] = real_scalar(f"sensor_noise[{key!r}]", density, low=default / _WEIGHT_SPAN,
                                 high=default * _WEIGHT_SPAN)
    return noise


def _statistics(sys: control.StateSpace, params: TrainParameters, field_: BuffetingForce, names: list[str]):
    response = lti_response(sys, params, field_)
    rms = dict(zip(response.outputs, response.rms))
    return np.array([rms[name] for name in names])


def _first_loss(schedule: "_Schedule", speeds: np.ndarray, known: list[bool | None]) -> tuple[float, str]:
    """First speed at which the closed loop stops being asymptotically stable (bisected to 1e-4), and its type.

    ``known`` holds the stability at ``speeds`` where already computed (None elsewhere). A loop
    unstable at the first speed gives that speed and type ``"unstable"``.
    """
    previous = None
    for U, stable in zip(speeds, known):
        if not (schedule.stable(float(U)) if stable is None else stable):
            if previous is None:
                return float(U), "unstable"
            lo, hi = previous, float(U)
            while hi - lo > _CRITICAL_RTOL * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if schedule.stable(mid) else (lo, mid)
            eigenvalues = schedule.eigenvalues(hi)
            lead = eigenvalues[np.argmax(eigenvalues.real)]
            # flutter when the leading eigenvalue's own frequency is resolved (a closed loop's fast
            # poles are no scale for it)
            return hi, "flutter" if is_oscillatory(lead, max(1.0, abs(lead))) else "divergence"
        previous = float(U)
    return math.nan, "none"


def _closed_loop_spectra(schedule: "_Schedule", speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The closed loop's abscissa max Re(s) (1/s) and its asymptotic stability at each speed."""
    spectra = [schedule.eigenvalues(float(U)) for U in speeds]
    return (np.array([float(np.max(e.real)) for e in spectra]),
            np.array([system_all_decaying(e) for e in spectra], dtype=bool))


def design_active(params: TrainParameters, speeds: Any = None, *, actuators: Iterable[int] | None = None,
                  sensors: Iterable[int] | None = None, comfort_cars: Iterable[int] | None = None,
                  method: str = "lqg", force_limit: float = 5e3, acceleration_scale: float = 0.1,
                  stroke_scale: float = 1e-3, sigma: float = 0.5, sensor_noise: dict | None = None,
                  field: BuffetingForce | None = None, check_step: float = 2.0,
                  critical_scan_max: float | None = None) -> ActiveDesign:
    """Design an active lateral suspension, scheduled on the speed.

    Parameters
    ----------
    params : TrainParameters
        The train; comfort and forces are reported at its speed ``params.U``
        (> 0), which is added to the grid.
    speeds : array_like, optional
        Increasing speeds (m/s, >= 0) at which the controller is designed and
        between which it is scheduled; the closed loop is checked from the
        first to the last (default 0, 20, ..., 400 m/s). Gains below the first
        positive speed are those of that speed.
    actuators : iterable of int, optional
        Cars with actuators at both supports (default every car).
    sensors : iterable of int, optional
        Cars whose strokes, support velocities and floor accelerations at the
        supports are measured (default the actuated cars).
    comfort_cars : iterable of int, optional
        Cars whose floor accelerations (front, centre, rear) are weighted
        (default the actuated cars).
    method : {"lqg", "hinf"}
        LQG on the floor accelerations, or H-infinity on the W_d-weighted ones
        (needs slycot, ``pip install 'trainss[control]'``).
    force_limit : float
        Actuator force that weighs as much as ``acceleration_scale`` of floor
        acceleration, N (5e-3 to 5e9); also the RMS limit that ``to_dict`` reports on.
    acceleration_scale : float
        Floor acceleration that weighs one, m/s^2 (1e-7 to 1e5).
    stroke_scale : float
        Stroke of an actuated support that weighs one, m (1e-9 to 1e3). Each
        weight lies within a factor 1e6 of its default: further apart, the
        Riccati equations lose their digits.
    sigma : float
        Every closed-loop pole at a grid speed has Re(s) <= -sigma, 1/s (>= 0).
    sensor_noise : dict, optional
        One-sided noise densities ``{"stroke": m, "velocity": m/s,
        "acceleration": m/s^2}`` per sqrt(Hz) (default `DEFAULT_SENSOR_NOISE`;
        each within a factor 1e6 of its default, like the weights).
    field : BuffetingForce, optional
        The random field (default `trainss.BuffetingForce()`: St = 0.1,
        log-width 0.25, V_E = 0.8 U, C_E = 0.06, frozen).
    check_step : float
        Spacing (m/s, > 0) of the speeds at which the closed loop's eigenvalues
        are checked, besides the grid speeds.
    critical_scan_max : float, optional
        Highest speed (m/s) scanned for the critical speeds (default twice the
        last grid speed).

    Returns
    -------
    ActiveDesign

    Notes
    -----
    Modelling choices of the design (not of the checks, which use the true
    field): each generalized force is independent band-pass noise
    2 zeta w s / (s^2 + 2 zeta w s + w^2) with the centre w = 2 pi f_c (the
    geometric mean frequency of that force's spectrum under the field), the
    half-power width of a log-normal band of the same log-spread
    (zeta = sinh(sqrt(2 ln 2) s)) and the same variance, all scaled with the
    speed as the field is (variance ~ U^4, f_c ~ U); sensor noise is white
    with ``sensor_noise``'s densities. The actuators are ideal force sources
    (no dynamics, no delay) and the sensors have no dynamics: the comfort
    reached is the model's ideal.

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
    actuated = _cars("actuators", actuators, n, every)
    layout = _Layout(actuators=actuated, sensors=_cars("sensors", sensors, n, actuated),
                     comfort=_cars("comfort_cars", comfort_cars, n, actuated), noise=_noise(sensor_noise))
    def weight(name: str, value: Any, default: float, unit: str) -> float:
        return real_scalar(name, value, low=default / _WEIGHT_SPAN, high=default * _WEIGHT_SPAN, unit=unit)

    weights = _Weights(acceleration=weight("acceleration_scale", acceleration_scale, 0.1, "m/s^2") / _DESIGN_SCALE.length,
                       stroke=weight("stroke_scale", stroke_scale, 1e-3, "m") / _DESIGN_SCALE.length,
                       force=weight("force_limit", force_limit, 5e3, "N") / _DESIGN_SCALE.force,
                       sigma=real_scalar("sigma", sigma, low=0.0, unit="1/s"))
    step = real_scalar("check_step", check_step, low=0.0, low_open=True, high=LARGEST_MAGNITUDE, unit="m/s")
    scan_max = (2 * float(grid[-1]) if critical_scan_max is None
                else real_scalar("critical_scan_max", critical_scan_max, low=float(grid[-1]), unit="m/s"))
    field_ = BuffetingForce() if field is None else field
    if not isinstance(field_, BuffetingForce):
        raise InputTypeError(f"field = {field!r} is not a trainss.BuffetingForce")
    check_count = (grid[-1] - grid[0]) / step + grid.size + 1
    require_at_most(check_count, MAX_CHECK_SPEEDS,
                    f"check_step = {check_step!r} m/s gives {check_count:.3g} check speeds over "
                    f"{grid[0]:g}-{grid[-1]:g} m/s; allowed at most {MAX_CHECK_SPEEDS}: use a larger check_step")
    scan_count = scan_max / (5 * step) + 1
    require_at_most(scan_count, MAX_CHECK_SPEEDS,
                    f"critical_scan_max = {scan_max!r} m/s is out of range: scanned every 5 check_step = "
                    f"{5 * step:g} m/s it gives {scan_count:.3g} speeds; allowed range [{grid[-1]:g}, "
                    f"{5 * step * (MAX_CHECK_SPEEDS - 1):g}] m/s at this check_step")
    states = 4 * n + 4 * n + (18 * len(layout.comfort) if method == "hinf" else 0)
    require_at_most(states, MAX_ACTIVE_STATES,
                    f"the design model would have {states} states (4N train + 4N disturbance"
                    f"{' + 18 per comfort car' if method == 'hinf' else ''}); allowed at most {MAX_ACTIVE_STATES}: "
                    "use fewer cars or comfort cars")

    family = speed_model(params)
    disturbance = _disturbance(params, field_)
    lowest = float(np.min(np.concatenate([grid[grid > 0], [U_design]])))
    schedule = _Schedule(method=method, family=family, layout=layout, disturbance=disturbance, weights=weights,
                         lowest=lowest, speeds=np.zeros(0), gains=())
    schedule = schedule.extended(np.concatenate([grid[grid > 0], [U_design]]))

    # stability at every check speed, by direct eigenvalues of the interconnection; where the
    # margin falls below sigma / 2 between grid speeds, the grid is refined there
    check = np.unique(np.concatenate([grid, np.arange(grid[0], grid[-1], step), [min(U_design, grid[-1])]]))
    closed, closed_stable = _closed_loop_spectra(schedule, check)
    threshold = -0.5 * weights.sigma if weights.sigma > 0 else 0.0
    for _ in range(_MAX_REFINEMENTS):
        weak = check[(closed >= threshold) & ~np.isin(check, schedule.speeds)]
        if not weak.size:
            break
        added = weak[np.argsort(closed[np.isin(check, weak)])[::-1][:_REFINE_BATCH]]
        schedule = schedule.extended(added)
        changed = schedule.uses(check, added)
        closed[changed], closed_stable[changed] = _closed_loop_spectra(schedule, check[changed])
    opened = np.max(family.eigenvalues(check).real, axis=1)

    # statistics at the design speed under the true field, without and with control
    stems = {"a": [f"a_wd_{p}[{j}]" for j in every for p in FLOOR_POINTS],
             "d": [f"d_{e}[{j}]" for j in every for e in ("front", "rear")]}
    passive = plant(params, ("comfort", "strokes"))
    # a train that is not asymptotically stable at U has no stationary response: unbounded RMS
    passive_rms = (_statistics(passive, params, field_, stems["a"] + stems["d"])
                   if system_all_decaying(eigensystem(np.asarray(passive.A)))
                   else np.full(len(stems["a"] + stems["d"]), math.inf))
    loop = schedule.closed_loop(U_design, ("comfort", "strokes"))
    active_names = stems["a"] + stems["d"] + layout.actuator_names
    # a closed loop that is not asymptotically stable at the design speed fails its check below
    # (`ActiveDesign.stable`); its RMS is unbounded, never a number
    active_rms = (_statistics(loop, params, field_, active_names) if schedule.stable(U_design)
                  else np.full(len(active_names), math.inf))
    split = 3 * n

    # first losses of stability, the train's and the closed loop's (gains held past the grid)
    scan = np.unique(np.append(np.arange(0.0, scan_max, 5 * step), scan_max))
    found = onsets(params, scan) if scan.size >= 2 else ()
    passive_critical = (found[0].U_mps, found[0].type) if found else (math.nan, "none")
    beyond = np.arange(check[-1] + 5 * step, scan_max + 0.5 * step, 5 * step)
    active_critical = _first_loss(schedule, np.concatenate([check, beyond]),
                                  list(closed_stable) + [None] * beyond.size)

    return ActiveDesign(
        method=method, params=params, actuators=layout.actuators, sensors=layout.sensors,
        comfort_cars=layout.comfort, schedule_speeds_mps=schedule.speeds, check_speeds_mps=check,
        force_limit_n=float(force_limit), acceleration_scale_mps2=float(acceleration_scale),
        stroke_scale_m=float(stroke_scale), sigma=weights.sigma,
        passive_wd_rms_mps2=passive_rms[:split].reshape(n, 3), active_wd_rms_mps2=active_rms[:split].reshape(n, 3),
        passive_stroke_rms_m=passive_rms[split:].reshape(n, 2),
        active_stroke_rms_m=active_rms[split:split + 2 * n].reshape(n, 2),
        actuator_rms_n=active_rms[split + 2 * n:].reshape(len(layout.actuators), 2),
        open_loop_abscissa=opened, closed_loop_abscissa=closed, closed_loop_stable=closed_stable,
        critical_speed_passive_mps=float(passive_critical[0]), critical_type_passive=passive_critical[1],
        critical_speed_active_mps=active_critical[0], critical_type_active=active_critical[1],
        critical_scan_max_mps=float(scan_max), field=field_, _schedule=schedule)
