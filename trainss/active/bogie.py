"""Active secondary suspension of a bogie train: LQG and skyhook on chosen cars, checked on the real train.

The actuators are the secondary lateral actuators of the chosen cars
(`trainss.plant`'s ``"actuators"`` group on a `trainss.BogieTrainParameters`:
between body, at ``actuator_height``, and bogie frame, the reaction on the
frame). The sensors are what a real system has: the secondary strokes
(``"secondary"``: ``ds_front[j]``, ``ds_rear[j]``), the body's absolute lateral
velocity at the actuator height (``"supports"``: ``v_front[j]``, ``v_rear[j]``,
in practice an integrated accelerometer) and the body-fixed floor
accelerometers over the pivots (``"floor"``: ``a_front[j]``, ``a_rear[j]``,
with the -g phi a real accelerometer reads), each with white noise of
`DEFAULT_SENSOR_NOISE`'s densities.

**Design model.** Each actuated car alone (a one-car bogie train: its body
and its two frames on kinematic wheelsets, no couplers), in mm, mrad and kN,
with

- the buffeting field's generalized forces on that car (``Fy``, ``Mz``) as
  `trainss.active.disturbance`'s band-pass noise (variance ~ U^4, centre ~ U),
  fitted to that car's forces in the whole train's field;
- the track: each bogie's alignment as the exact rational shaping filter of
  the published spectrum S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)
  (Omega^2 + Omega_c^2)) met at speed U, y_t = K / ((s + U Omega_r) (s + U
  Omega_c)) w with K^2 = pi A Omega_c^2 U^3 (one-sided temporal PSD 2 |H|^2 =
  (2 pi / U) S(2 pi f / U)), its states y_t and the slope dy_t/ds (so that
  the filter is linear in U) and psi_t = -dy_t/ds; the two wheelsets of a
  bogie see the same alignment and the two bogies independent ones (the
  design model neglects the wheelset delays and the neighbours; the check
  does not);
- the performance: the W_d-weighted floor accelerations (front, centre, rear)
  over ``acceleration_scale``, the secondary strokes over ``stroke_scale``
  and the commands over ``force_limit`` (Bryson).

LQG: LQR and Kalman filter on that model, the train's poles shifted by
``sigma``, at every schedule speed; between them the gains are interpolated
linearly in U and the observer's model is the design model at U (held below
the first and above the last). Interpolating the controller's matrices
instead left the 16-car loop unstable between most schedule speeds below
90 m/s. Skyhook: u = -c w_r / (s + w_r) v, the body's absolute velocity at
the actuator fed back with the gain c (N s/m) through a roll-off, c tuned
(`tune_skyhook_bogie`) on the whole train for the least worst-point W_d RMS
with the RMS force within the limit.

**Checks** use the true sources: the closed loop of the whole train (every
car, every wheelset) with the controller, driven by the buffeting field's
cross-spectra and the track's (every wheelset's delay, `trainss.TrackIrregularity`)
through `trainss.ride.system_psds` (the modal grid and modal sum of
`trainss.ride_response`), W_d by `trainss.comfort.weighted_rms_from_psd`, plus
the sensor noise's share by the closed loop's Lyapunov equation. Stability
over a speed range (`stability_check`): the loop's eigenvalues on a grid, the
first crossing bisected, and stability between the grid speeds proved below
it by `trainss.active.certificate` (the loop's matrix is a polynomial of
degree at most 3 in U between schedule speeds, `LoopMatrix`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field as dataclass_field
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from .._arguments import check_instance, check_params
from .._checks import car_list, increasing_grid, real_scalar
from .._critical import eigensystem, system_all_decaying
from .._integrals import integrate
from .._threads import one_blas_thread
from ..buffeting import BuffetingForce
from ..comfort import wd_weighting, weighted_rms_from_psd
from ..errors import InputError
from ..model import coordinate_layout, speed_model
from ..parameters import BogieTrainParameters
from ..ride import system_psds
from ..statespace import FLOOR_POINTS, plant
from ..track import GERMAN_SPECTRA, TrackIrregularity
from .certificate import certify
from .disturbance import disturbance_model
from .layout import DESIGN_SCALE, sensor_noise as noise_densities

__all__ = ["BogieActiveDesign", "design_active_bogie", "bogie_loop"]

BOGIE_METHODS = ("lqg", "skyhook")
_ENDS = ("front", "rear")
_MEASURED = (("ds", "secondary", "stroke"), ("v", "supports", "velocity"), ("a", "floor", "acceleration"))
_SKYHOOK_RANGE = (1e2, 1e7)      # N s/m
_ROLL_OFF_HZ = 20.0


def _bogie_train(params: Any) -> BogieTrainParameters:
    """``params`` if it is a bogie train: a train at all first (`check_params`), then one on bogies."""
    check_params(params)
    if not isinstance(params, BogieTrainParameters):
        raise InputError(f"params is a {type(params).__name__}; the secondary actuators need a "
                         "BogieTrainParameters train (e.g. trainss.preset('hs-bogie'))")
    return params


# ---- the signals ----------------------------------------------------------------------------------
def measurement_names(cars: Iterable[int]) -> list[str]:
    """The measured signals of the actuated cars: secondary strokes, body velocities, floor accelerations."""
    return [f"{stem}_{end}[{j}]" for stem, _, _ in _MEASURED for j in cars for end in _ENDS]


def _noise_density(cars: tuple[int, ...], noise: dict) -> np.ndarray:
    return np.array([noise[kind] for _, _, kind in _MEASURED for _ in cars for _ in _ENDS])


def _track_spectrum(track: TrackIrregularity) -> tuple[float, float, float]:
    """(A, Omega_c, Omega_r) of a published spectrum (the design model's filter needs its rational form)."""
    spectrum = getattr(track, "spectrum", None)
    if spectrum not in GERMAN_SPECTRA:
        raise InputError(f"track = {track!r:.80}: the design model's shaping filter needs one of the published "
                         f"rational spectra {sorted(GERMAN_SPECTRA)}")
    return GERMAN_SPECTRA[spectrum]


# ---- the design model ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _DesignModel:
    A: np.ndarray
    B_u: np.ndarray
    G: np.ndarray
    C_z: np.ndarray
    D_z: np.ndarray
    C_m: np.ndarray
    D_m: np.ndarray


def _track_filter(U: float, spectrum: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_t, B_t, C_t): y_t = K / ((s + a)(s + b)) w, w unit-intensity white, a = U Omega_r, b = U Omega_c.

    The states are y_t (mm) and its slope along the track dy_t/ds = y_t' / U (mm/m = mrad), so that
    psi_t = -dy_t/ds is a state and A_t = [[0, U], [-U Omega_r Omega_c, -U (Omega_r + Omega_c)]] is linear
    in U: the controller built on this model stays a polynomial in U (the certificate needs it).
    Rows of C_t: y_t (mm), psi_t (mrad).
    """
    amplitude, omega_c, omega_r = spectrum
    # y_t'' = -a b y_t - (a + b) y_t' + K w, K^2 = pi A Omega_c^2 U^3; the slope takes (K / U) w
    gain = math.sqrt(math.pi * amplitude * omega_c**2 * U) / DESIGN_SCALE.length
    A_t = np.array([[0.0, U], [-U * omega_r * omega_c, -U * (omega_r + omega_c)]])
    B_t = np.array([[0.0], [gain]])
    C_t = np.array([[1.0, 0.0], [0.0, -DESIGN_SCALE.length / DESIGN_SCALE.angle]])
    return A_t, B_t, C_t


def _design_model(car: BogieTrainParameters, U: float, buffeting, spectrum, weights: dict) -> _DesignModel:
    """The one-car design model at U (scaled units); ``buffeting`` the band-pass model of its two forces."""
    train = plant(car, ("comfort", "secondary", "supports", "floor"), U=U,
                  inputs=("actuators", "track", "forces"), scale=DESIGN_SCALE)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (train.A, train.B, train.C, train.D))
    outputs = list(train.output_labels)
    inputs = list(train.input_labels)
    n = A.shape[0]
    cols_u = [inputs.index(f"u_{e}[1]") for e in _ENDS]
    track_y = [inputs.index(f"y_t[{w}]") for w in range(1, 5)]
    track_psi = [inputs.index(f"psi_t[{w}]") for w in range(1, 5)]
    cols_f = [inputs.index("Fy[1]"), inputs.index("Mz[1]")]
    # disturbance states: buffeting band-pass (Fy, Mz), then the front and rear bogies' track filters
    A_F, B_F, C_F = buffeting.filters(U)
    blocks_A, blocks_B = [A_F], [B_F]
    E = np.zeros((B.shape[1], 0))     # plant inputs as a function of the disturbance states
    E_f = np.zeros((B.shape[1], A_F.shape[0]))
    E_f[cols_f] = C_F
    parts = [E_f]
    for bogie in range(2):
        A_t, B_t, C_t = _track_filter(U, spectrum)
        blocks_A.append(A_t)
        blocks_B.append(B_t)
        E_t = np.zeros((B.shape[1], 2))
        for w in (2 * bogie, 2 * bogie + 1):
            E_t[track_y[w]] = C_t[0]
            E_t[track_psi[w]] = C_t[1]          # psi_t = -dy_t/ds
        parts.append(E_t)
    E = np.hstack(parts)
    A_d = scipy.linalg.block_diag(*blocks_A)
    B_d = scipy.linalg.block_diag(*blocks_B)
    n_d = A_d.shape[0]
    A_aug = np.block([[A, B @ E], [np.zeros((n_d, n)), A_d]])
    B_u = np.vstack([B[:, cols_u], np.zeros((n_d, 2))])
    G = np.vstack([np.zeros((n, B_d.shape[1])), B_d])
    C_full = np.hstack([C, D @ E])
    rows_z = [outputs.index(f"a_wd_{p}[1]") for p in FLOOR_POINTS] + [outputs.index(f"ds_{e}[1]") for e in _ENDS]
    scale = np.array([weights["acceleration"]] * 3 + [weights["stroke"]] * 2)
    C_z = np.vstack([C_full[rows_z] / scale[:, None], np.zeros((2, A_aug.shape[0]))])
    D_z = np.vstack([D[rows_z][:, cols_u] / scale[:, None], np.eye(2) / weights["force"]])
    rows_m = [outputs.index(name) for name in measurement_names([1])]
    return _DesignModel(A=A_aug, B_u=B_u, G=G, C_z=C_z, D_z=D_z, C_m=C_full[rows_m], D_m=D[rows_m][:, cols_u])


def _to_si(controller: tuple) -> tuple:
    """Scaled (mm, mm/s, mm/s^2 in; kN out) to SI."""
    A_k, B_k, C_k, D_k = controller
    to_in, to_out = DESIGN_SCALE.length, DESIGN_SCALE.force
    return A_k, B_k / to_in, C_k * to_out, D_k * to_out / to_in


def _blocks(per_car: list[tuple]) -> tuple:
    """One controller of several cars' independent controllers (inputs and outputs grouped by kind)."""
    A = scipy.linalg.block_diag(*[c[0] for c in per_car])
    B = scipy.linalg.block_diag(*[c[1] for c in per_car])
    C = scipy.linalg.block_diag(*[c[2] for c in per_car])
    D = scipy.linalg.block_diag(*[c[3] for c in per_car])
    # per car the measurements are (ds f, ds r, v f, v r, a f, a r); reorder to kind-major over cars
    count = len(per_car)
    order = [car * 6 + kind * 2 + end for kind in range(3) for car in range(count) for end in range(2)]
    return A, B[:, order], C, D[:, order]


def skyhook_controller(gain: float, cars: tuple[int, ...], roll_off_hz: float | None = _ROLL_OFF_HZ,
                       signal: str = "v") -> tuple:
    """(A_k, B_k, C_k, D_k), SI, of u = -c w_r / (s + w_r) v at each actuator (no roll-off: u = -c v).

    ``signal`` ``"v"`` feeds back the measured absolute body velocity; ``"vs"`` the secondary
    elongation rate at the actuator (not a measurement of `measurement_names`: the identity's
    passive damper, used by `bogie_loop` with ``feedback="secondary_rates"``).
    """
    n_u = 2 * len(cars)
    stems = [stem for stem, _, _ in _MEASURED]
    B = np.zeros((n_u, 3 * n_u))
    at = stems.index("v") if signal == "v" else 0
    B[np.arange(n_u), at * n_u + np.arange(n_u)] = 1.0
    if roll_off_hz is None:
        return np.zeros((0, 0)), np.zeros((0, 3 * n_u)), np.zeros((n_u, 0)), -gain * B
    w = 2 * math.pi * roll_off_hz
    return -w * np.eye(n_u), w * B, -gain * np.eye(n_u), np.zeros((n_u, 3 * n_u))


# ---- the loop on the whole train --------------------------------------------------------------
def bogie_loop(params: BogieTrainParameters, controller: tuple, cars: Iterable[int], *, U: float | None = None,
               comfort_cars: Iterable[int] | None = None, feedback: str = "measurements",
               family=None) -> control.StateSpace:
    """The whole train with a controller on cars' actuators, SI.

    The controller acts on the secondary actuators of ``cars``.

    Parameters
    ----------
    params : BogieTrainParameters
        The train (at its speed, or ``U``).
    controller : tuple of ndarray
        (A_k, B_k, C_k, D_k), SI: inputs `measurement_names` of ``cars``
        (or, with ``feedback="secondary_rates"``, the secondary elongation
        rates ``vs_front[j]``, ``vs_rear[j]`` in place of the strokes), outputs
        the commands ``u_front[j]``, ``u_rear[j]`` (N).
    cars : iterable of int
        The actuated cars.
    U : float, optional
        Speed, m/s (default ``params.U``).
    comfort_cars : iterable of int, optional
        Cars whose floor accelerations are outputs (default ``cars``).
    feedback : {"measurements", "secondary_rates"}
        What the controller's stroke inputs read (the identity test's damper).
    family : SpeedModel, optional
        The train's speed polynomial (built when not given).

    Returns
    -------
    control.StateSpace
        Inputs: the track (``y_t[w]``, ``psi_t[w]``; not on fixed frames), the forces (``Fy[j]``,
        ``Mz[j]``) and one noise per measurement (``n:<name>``, in its unit);
        outputs: ``a_<point>[j]`` and ``a_wd_<point>[j]`` of the comfort cars,
        ``ds_<end>[j]`` and the commands ``u_<end>[j]`` of the actuated cars.

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.active.bogie import bogie_loop, skyhook_controller
    >>> train = preset("hs-bogie", n_cars=2)
    >>> loop = bogie_loop(train, skyhook_controller(3e4, (2,)), [2])
    >>> loop.output_labels[-2:]
    ['u_front[2]', 'u_rear[2]']
    """
    _bogie_train(params)
    cars = tuple(car_list("cars", list(cars), params.n_cars))
    shown = cars if comfort_cars is None else tuple(car_list("comfort_cars", list(comfort_cars), params.n_cars))
    U = float(params.U if U is None else real_scalar("U", U, low=0.0, unit="m/s"))
    family = speed_model(params) if family is None else family
    stroke_group = "secondary" if feedback == "measurements" else "secondary_rates"
    if feedback not in ("measurements", "secondary_rates"):
        raise InputError(f"feedback = {feedback!r}; allowed: 'measurements', 'secondary_rates'")
    groups = ("floor", "comfort", "secondary", "secondary_rates", "supports")
    # frames held still (bogies="fixed") have no wheelsets and so no track input
    driven = ("actuators", "track", "forces") if coordinate_layout(params).n_wheelsets else ("actuators", "forces")
    train = plant(family, groups, U=U, inputs=driven, actuators=cars,
                  output_cars={"floor": sorted(set(shown) | set(cars)), "comfort": list(shown),
                               "secondary": list(cars), "secondary_rates": list(cars), "supports": list(cars)})
    A, B, C, D = (np.asarray(m, dtype=float) for m in (train.A, train.B, train.C, train.D))
    outputs, inputs = list(train.output_labels), list(train.input_labels)
    n_u = 2 * len(cars)
    B_u, B_w = B[:, :n_u], B[:, n_u:]
    names = measurement_names(cars)
    if stroke_group == "secondary_rates":
        names = [name.replace("ds_", "vs_", 1) if name.startswith("ds_") else name for name in names]
    rows_y = [outputs.index(name) for name in names]
    z_names = ([f"a_{p}[{j}]" for j in shown for p in FLOOR_POINTS] + [f"a_wd_{p}[{j}]" for j in shown
                                                                         for p in FLOOR_POINTS]
               + [f"ds_{e}[{j}]" for j in cars for e in _ENDS])
    rows_z = [outputs.index(name) for name in z_names]
    A_k, B_k, C_k, D_k = (np.asarray(m, dtype=float) for m in controller)
    C_y, D_yu, D_yw = C[rows_y], D[rows_y, :n_u], D[rows_y, n_u:]
    n_y = len(rows_y)
    # u = C_k x_k + D_k (y + v), y = C_y x + D_yu u + D_yw w: solve the algebraic loop once
    M = np.linalg.inv(np.eye(n_u) - D_k @ D_yu)
    u_x, u_k = M @ D_k @ C_y, M @ C_k
    u_w, u_v = M @ D_k @ D_yw, M @ D_k
    y_x, y_k = C_y + D_yu @ u_x, D_yu @ u_k
    y_w, y_v = D_yw + D_yu @ u_w, np.eye(n_y) + D_yu @ u_v
    A_cl = np.block([[A + B_u @ u_x, B_u @ u_k], [B_k @ y_x, A_k + B_k @ y_k]])
    B_cl = np.block([[B_w + B_u @ u_w, B_u @ u_v], [B_k @ y_w, B_k @ y_v]])
    C_z, D_zu, D_zw = C[rows_z], D[rows_z, :n_u], D[rows_z, n_u:]
    C_cl = np.vstack([np.hstack([C_z + D_zu @ u_x, D_zu @ u_k]), np.hstack([u_x, u_k])])
    D_cl = np.vstack([np.hstack([D_zw + D_zu @ u_w, D_zu @ u_v]), np.hstack([u_w, u_v])])
    u_names = [f"u_{e}[{j}]" for j in cars for e in _ENDS]
    return control.ss(A_cl, B_cl, C_cl, D_cl, inputs=inputs[n_u:] + [f"n:{name}" for name in names],
                      outputs=z_names + u_names, name="bogie loop", params={"U": U})


# ---- statistics under the true sources --------------------------------------------------------
@dataclass(frozen=True)
class LoopRMS:
    """RMS values of a loop at one speed: per source, the noise's share, and all together (SI).

    Attributes
    ----------
    names : list of str
        The loop's outputs.
    by_source : dict
        RMS of every output per source (and ``"noise"``), keyed by the source's name.
    total : ndarray
        RMS of every output under all sources and the noise together.
    """

    names: list
    by_source: dict
    total: np.ndarray

    def value(self, name: str, source: str | None = None) -> float:
        """RMS of the output ``name`` (all sources, or one)."""
        i = self.names.index(name)
        return float(self.total[i] if source is None else self.by_source[source][i])


def loop_rms(loop: control.StateSpace, params: BogieTrainParameters, sources: dict, noise: np.ndarray,
             grid_density: float = 1.0) -> LoopRMS:
    """RMS of every output of a `bogie_loop` under the sources (ride's machinery) and the sensor noise.

    The accelerations' W_d-weighted RMS under the sources is taken from their
    unweighted PSD by `trainss.comfort.weighted_rms_from_psd` (as
    `trainss.ride_response` does), under the noise from the loop's W_d states
    (Lyapunov). ``noise`` holds the one-sided densities of the measurements.
    """
    names = list(loop.output_labels)
    f, knots, psds = system_psds(loop, params, sources, grid_density=grid_density)
    accel = [i for i, n in enumerate(names) if n.startswith("a_") and not n.startswith("a_wd_")]
    weighted = [names.index("a_wd_" + names[i][2:]) for i in accel]
    by_source = {}
    for name, psd in psds.items():
        variance = integrate(psd, f, knots)
        variance[weighted] = weighted_rms_from_psd(f, psd[accel], wd_weighting(), breaks_hz=knots) ** 2
        by_source[name] = variance
    # white measurement noise: two-sided intensity density^2 / 2 (a strictly proper path to every output)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (loop.A, loop.B, loop.C, loop.D))
    first = len(loop.input_labels) - noise.size
    B_n, D_n = B[:, first:], D[:, first:]
    if np.any(D_n):
        raise InputError("the controller passes the sensor noise straight to the commands (infinite RMS force); "
                         "give the skyhook a roll-off")
    W = np.diag(noise**2 / 2)
    X = scipy.linalg.solve_continuous_lyapunov(A, -B_n @ W @ B_n.T)
    noise_var = np.einsum("ij,jk,ik->i", C, X, C)
    by_source["noise"] = noise_var
    total = sum(by_source.values())
    return LoopRMS(names=names, by_source={k: np.sqrt(v) for k, v in by_source.items()}, total=np.sqrt(total))


# ---- the designs ------------------------------------------------------------------------------------
def _car_alone(params: BogieTrainParameters, car: int) -> BogieTrainParameters:
    """Car ``car`` of the train on its own (its per-car values; no couplers): the design model's vehicle."""
    values = {name: float(params.per_car(name)[car - 1]) for name in params.PER_CAR_FIELDS}
    # a one-car train has no joints: its per-joint fields take one value (unused)
    joints = {name: float(params.per_joint(name)[0]) if params.n_cars > 1 else getattr(params, name)
              for name in params.PER_JOINT_FIELDS}
    return params.replace(n_cars=1, **values, **joints)


def _car_disturbance(whole, car: int):
    """The band-pass model of car ``car``'s two generalized forces (of ``whole``, the train's model)."""
    pick = [2 * (car - 1), 2 * (car - 1) + 1]
    return type(whole)(rms=whole.rms[pick], centre_hz=whole.centre_hz[pick], zeta=whole.zeta[pick],
                       U_ref=whole.U_ref)


def _lqg(model: _DesignModel, noise_intensity: np.ndarray, sigma: float, n_train: int) -> tuple:
    """(K, L): the LQR and Kalman gains (scaled units), the train's poles shifted by sigma.

    Only the train's block is shifted: the track filter's slow pole (-U Omega_r, 0.4 1/s at 20 m/s) is
    neither controllable nor worth estimating faster, and shifting it past the axis would leave the
    Riccati equations without a stabilizing solution.
    """
    shift = np.zeros(model.A.shape[0])
    shift[:n_train] = sigma
    shifted = model.A + np.diag(shift)
    Q, R, N = model.C_z.T @ model.C_z, model.D_z.T @ model.D_z, model.C_z.T @ model.D_z
    X = scipy.linalg.solve_continuous_are(shifted, model.B_u, Q, R, s=N)
    K = np.linalg.solve(R, model.B_u.T @ X + N.T)
    V = np.diag(noise_intensity)
    P = scipy.linalg.solve_continuous_are(shifted.T, model.C_m.T, model.G @ model.G.T, V)
    L = P @ model.C_m.T @ np.linalg.inv(V)
    return K, L


def _observer(model: _DesignModel, K: np.ndarray, L: np.ndarray) -> tuple:
    """(A_k, B_k, C_k, D_k), scaled units, of u = -K x_hat with the observer on ``model``."""
    A_k = model.A - model.B_u @ K - L @ (model.C_m - model.D_m @ K)
    return A_k, L, -K, np.zeros((K.shape[0], L.shape[1]))


class LQGSchedule:
    """LQG controllers of the actuated cars designed at schedule speeds (SI in, N out).

    Between the schedule speeds the gains K and L are interpolated linearly
    in U and the observer's model is the design model at U itself (exact),
    so the controller's matrices are polynomials in U on each interval (the
    design model's A(U) is quadratic, its track filter linear in U); below
    the first and above the last schedule speed its controller is held.
    ``controller(U)`` gives (A_k, B_k, C_k, D_k), inputs `measurement_names`
    of the cars, outputs the commands u_front[j], u_rear[j] (N).
    """

    def __init__(self, speeds: np.ndarray, gains: list, models: list):
        self.speeds_mps = np.asarray(speeds, dtype=float)
        self._gains = gains            # per speed: per car (K, L)
        self._models = models          # per car: U -> _DesignModel
        self._ends = [self._at(0, 0.0), self._at(self.speeds_mps.size - 1, 0.0)]

    def _at(self, k: int, t: float, U: float | None = None) -> tuple:
        s = self.speeds_mps
        U = s[k] + t * (s[min(k + 1, s.size - 1)] - s[k]) if U is None else U
        per_car = []
        for car, model in enumerate(self._models):
            K0, L0 = self._gains[k][car]
            K1, L1 = self._gains[min(k + 1, s.size - 1)][car]
            per_car.append(_to_si(_observer(model(U), (1 - t) * K0 + t * K1, (1 - t) * L0 + t * L1)))
        return _blocks(per_car)

    def controller(self, U: float) -> tuple:
        s = self.speeds_mps
        if U <= s[0]:
            return self._ends[0]
        if U >= s[-1]:
            return self._ends[1]
        k = int(np.searchsorted(s, U)) - 1
        return self._at(k, (U - s[k]) / (s[k + 1] - s[k]), U)


class _ModelPolynomial:
    """The design model's A, B_u, C_m, D_m at any U from three speeds (Lagrange; they are quadratic in U).

    The train's A(U) and its floor rows are quadratic, the field's filters (w ~ U) and the track's
    (linear in U) at most quadratic; the noise input G is not a polynomial and is not needed between the
    schedule speeds. A fourth speed checks the fit.
    """

    NODES = (100.0, 200.0, 300.0)

    def __init__(self, model):
        built = [model(U) for U in self.NODES]
        self.parts = {name: [getattr(m, name) for m in built] for name in ("A", "B_u", "C_m", "D_m")}
        probe = model(137.0)
        for name, values in self.parts.items():
            direct = getattr(probe, name)
            if np.max(np.abs(self._value(values, 137.0) - direct)) > 1e-9 * max(np.max(np.abs(direct)), 1.0):
                raise InputError(f"the design model's {name} is not quadratic in U: the schedule's rule fails")

    def _value(self, values: list, U: float) -> np.ndarray:
        u = self.NODES
        weights = [(U - u[1]) * (U - u[2]) / ((u[0] - u[1]) * (u[0] - u[2])),
                   (U - u[0]) * (U - u[2]) / ((u[1] - u[0]) * (u[1] - u[2])),
                   (U - u[0]) * (U - u[1]) / ((u[2] - u[0]) * (u[2] - u[1]))]
        return sum(w * v for w, v in zip(weights, values))

    def __call__(self, U: float) -> _DesignModel:
        values = {name: self._value(parts, U) for name, parts in self.parts.items()}
        return _DesignModel(G=None, C_z=None, D_z=None, **values)


def lqg_schedule(params: BogieTrainParameters, cars: tuple[int, ...], speeds: np.ndarray, field: BuffetingForce,
                 track: TrackIrregularity, weights: dict, noise: dict, sigma: float) -> LQGSchedule:
    """One LQG per actuated car (its design model alone) at every schedule speed."""
    spectrum = _track_spectrum(track)
    intensity = (_noise_density((1,), noise) / DESIGN_SCALE.length) ** 2 / 2   # two-sided, scaled units
    whole = disturbance_model(params, field)
    models = []
    for car in cars:
        alone, buffeting = _car_alone(params, car), _car_disturbance(whole, car)
        models.append(lambda U, alone=alone, buffeting=buffeting: _design_model(alone, float(U), buffeting,
                                                                                 spectrum, weights))
    gains = []
    for U in speeds:
        per_car = []
        for model in models:
            # the gains from the model itself (its noise input G is needed here)
            m = model(U)
            # the disturbance states follow the train's (and its W_d filters') states
            per_car.append(_lqg(m, intensity, sigma, m.A.shape[0] - _DISTURBANCE_ORDER))
        gains.append(per_car)
    return LQGSchedule(speeds, gains, [_ModelPolynomial(model) for model in models])


_DISTURBANCE_ORDER = 2 * 2 + 2 * 2
"""States of a car's design-model disturbance: the field's two band-pass filters, its two bogies' track filters."""


# ---- stability over a range of speeds -------------------------------------------------------------
class _LoopFamily:
    """The closed loop's matrix as a function of U, in the form `trainss.active.certificate.certify` marches.

    On each piece between schedule speeds it is a polynomial in U of degree at most 3 (the train's A(U)
    quadratic, the floor accelerations' rows of it times gains linear in U), within the certificate's 4.
    """

    dt = None
    rule = "linear"
    tabulated = False

    def __init__(self, matrix, speeds: np.ndarray, lowest: float):
        self._matrix = matrix
        self.speeds_mps = np.asarray(speeds, dtype=float)
        self.setting = _Lowest(lowest)

    def loop_matrix(self, U: float, hold: bool = True, near: float | None = None) -> np.ndarray:
        return self._matrix(float(U))


@dataclass(frozen=True)
class _Lowest:
    lowest: float


def _spectrum(A: np.ndarray) -> tuple[float, bool]:
    """(largest real part, 1/s; asymptotically stable) of a loop matrix, by `trainss._critical`'s verdict."""
    eigenvalues = eigensystem(A)
    return float(np.max(eigenvalues.real)), bool(system_all_decaying(eigenvalues))


def _first_crossing(decays, lo: float, hi: float, tol: float = 1e-3) -> float:
    """The speed in (lo, hi] where the loop stops decaying (stable at lo, not at hi), bisected to ``tol``."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if decays(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class StabilityCheck:
    """Stability of a loop over a range of speeds: a grid, the crossing found, a certificate between.

    Attributes
    ----------
    range_mps : tuple of float
        The range checked, m/s.
    speeds_mps : ndarray
        The grid speeds, m/s.
    abscissa : ndarray
        The closed loop's largest eigenvalue real part at each grid speed, 1/s.
    critical_speed_mps : float or None
        The first speed of the range where the loop loses stability (bisected to 1e-3 m/s), or None.
    certificate : Certificate or None
        The proof of stability from the range's start to the last stable grid speed before any crossing.
    """

    range_mps: tuple
    speeds_mps: np.ndarray
    abscissa: np.ndarray
    critical_speed_mps: float | None
    certificate: Any

    @property
    def stable(self) -> bool:
        """True when no grid speed is unstable and the certificate covers the whole range."""
        return bool(self.critical_speed_mps is None and self.certificate is not None
                    and self.certificate.certified and self.certificate.range_mps[1] >= self.range_mps[1])


class LoopMatrix:
    """The closed loop's state matrix at any U, fast: the train's measured plant as its exact quadratic in U.

    The plant from the actuators to the measurements (`measurement_names`) has A(U) = A0 + U A1 + U^2 A2
    and floor-acceleration rows C(U) quadratic too (they are rows of A), B and D constant: three speeds
    give the coefficients, a fourth checks them. ``matrix(U, controller)`` closes the loop as
    `bogie_loop` does (train states, then the controller's), without the performance outputs.
    """

    def __init__(self, params: BogieTrainParameters, cars: tuple[int, ...], family=None):
        family = speed_model(params) if family is None else family
        names = measurement_names(cars)

        def at(U: float):
            sys = plant(family, ("secondary", "supports", "floor"), U=U, inputs="actuators", actuators=cars,
                        output_cars={"secondary": list(cars), "supports": list(cars), "floor": list(cars)})
            rows = [list(sys.output_labels).index(name) for name in names]
            return (np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float),
                    np.asarray(sys.C, dtype=float)[rows], np.asarray(sys.D, dtype=float)[rows])
        (A0, B, C0, D), (A1, _, C1, _), (A2, _, C2, _) = at(0.0), at(1.0), at(2.0)
        self.A = (A0, (4 * A1 - 3 * A0 - A2) / 2, (A2 - 2 * A1 + A0) / 2)
        self.C = (C0, (4 * C1 - 3 * C0 - C2) / 2, (C2 - 2 * C1 + C0) / 2)
        self.B, self.D = B, D
        probe = 317.0
        A_p, _, C_p, _ = at(probe)
        for fitted, direct in ((self.state(probe), A_p), (self.output(probe), C_p)):
            if np.max(np.abs(fitted - direct)) > 1e-9 * max(np.max(np.abs(direct)), 1.0):
                raise InputError("the train's plant is not quadratic in U (a fourth speed differs): "
                                 "the loop's polynomial does not hold")

    def state(self, U: float) -> np.ndarray:
        return self.A[0] + U * self.A[1] + U * U * self.A[2]

    def output(self, U: float) -> np.ndarray:
        return self.C[0] + U * self.C[1] + U * U * self.C[2]

    def matrix(self, U: float, controller: tuple) -> np.ndarray:
        A_k, B_k, C_k, D_k = (np.asarray(m, dtype=float) for m in controller)
        C_y, D_yu = self.output(U), self.D
        M = np.linalg.inv(np.eye(D_k.shape[0]) - D_k @ D_yu)
        u_x, u_k = M @ D_k @ C_y, M @ C_k
        return np.block([[self.state(U) + self.B @ u_x, self.B @ u_k],
                         [B_k @ (C_y + D_yu @ u_x), A_k + B_k @ D_yu @ u_k]])


@one_blas_thread
def stability_check(matrix, speed_range: tuple[float, float], step: float, breaks: Iterable[float] = (),
                    certify_range: bool = True) -> StabilityCheck:
    """Eigenvalues of ``matrix(U)`` on a grid of ``step`` m/s (and ``breaks``), the first crossing, a proof.

    ``breaks`` are the speeds where ``matrix`` changes formula (schedule speeds).
    """
    lo, hi = speed_range
    breaks = [b for b in breaks if lo <= b <= hi]
    speeds = np.unique(np.concatenate([np.arange(lo, hi, step), [hi], breaks]))
    spectra = [_spectrum(matrix(float(U))) for U in speeds]
    abscissa = np.array([a for a, _ in spectra])
    unstable = np.flatnonzero([not stable for _, stable in spectra])
    critical = None
    top = hi
    if unstable.size:
        first = int(unstable[0])
        if first == 0:
            return StabilityCheck((lo, hi), speeds, abscissa, float(lo), None)
        critical = _first_crossing(lambda U: _spectrum(matrix(U))[1], float(speeds[first - 1]),
                                   float(speeds[first]))
        top = float(speeds[first - 1])
    certificate = None
    if certify_range and top > lo:
        certificate = certify(_LoopFamily(matrix, np.array(breaks, dtype=float), lo), lo, top)
    return StabilityCheck((lo, hi), speeds, abscissa, critical, certificate)


# ---- the skyhook gain -------------------------------------------------------------------------------
def _worst(rms: LoopRMS, car: int, source: str | None = None) -> tuple[str, float]:
    """(floor point, W_d RMS) of the worst floor point of ``car`` (all sources, or one)."""
    values = [rms.value(f"a_wd_{p}[{car}]", source) for p in FLOOR_POINTS]
    i = int(np.argmax(values))
    return FLOOR_POINTS[i], float(values[i])


@one_blas_thread
def tune_skyhook_bogie(params: BogieTrainParameters, cars: tuple[int, ...], comfort_car: int, sources: dict,
                       noise: dict, force_limit: float, roll_off_hz: float | None = _ROLL_OFF_HZ,
                       grid_density: float = 1.0) -> float:
    """The skyhook gain c (N s/m) with the least worst-point W_d RMS of ``comfort_car`` and every
    actuator's RMS force within 0.99 ``force_limit``, at ``params.U`` on the whole train (true sources).

    A coarse log grid over `_SKYHOOK_RANGE` (stable, within the force) and a bounded search in ln c around
    its best point; the force grows with c, so the search stays inside the feasible bracket.
    """
    density = _noise_density(cars, noise)
    family = speed_model(params)

    def evaluate(c: float) -> tuple[float, float]:
        loop = bogie_loop(params, skyhook_controller(c, cars, roll_off_hz), cars, comfort_cars=[comfort_car],
                          family=family)
        try:
            rms = loop_rms(loop, params, sources, density, grid_density)
        except InputError:          # unstable at this gain
            return math.inf, math.inf
        force = max(rms.value(f"u_{e}[{j}]") for j in cars for e in _ENDS)
        return _worst(rms, comfort_car)[1], force

    grid = np.geomspace(*_SKYHOOK_RANGE, 21)
    values = [evaluate(c) for c in grid]
    feasible = [i for i, (w, f) in enumerate(values) if f <= 0.99 * force_limit]
    if not feasible:
        raise InputError(f"force_limit = {force_limit:g} N: no skyhook gain from {_SKYHOOK_RANGE[0]:g} N s/m "
                         "keeps the RMS force within it")
    best = min(feasible, key=lambda i: values[i][0])
    lo, hi = math.log(grid[max(best - 1, 0)]), math.log(grid[min(best + 1, grid.size - 1)])

    def objective(log_c: float) -> float:
        w, f = evaluate(math.exp(log_c))
        # outside the force limit the objective rises with the excess: the minimum stays feasible
        return w if f <= 0.99 * force_limit else w + (f / (0.99 * force_limit) - 1.0) * 1e3
    found = scipy.optimize.minimize_scalar(objective, bounds=(lo, hi), method="bounded",
                                           options={"xatol": 1e-3})
    c = math.exp(found.x)
    w, f = evaluate(c)
    return c if (f <= 0.99 * force_limit and w <= values[best][0]) else float(grid[best])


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
                        roll_off_hz: float | None = _ROLL_OFF_HZ, sensor_noise: dict | None = None,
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
    ``params.U``. The check (module docstring) is the whole train under the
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
    _bogie_train(params)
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
             else real_scalar("gain", gain, low=_SKYHOOK_RANGE[0], high=_SKYHOOK_RANGE[1], unit="N s/m"))
        fixed = skyhook_controller(c, cars, roll_off_hz)
        controller = lambda U: fixed  # noqa: E731
        breaks = []
    density_noise = _noise_density(cars, noise)
    loop = bogie_loop(params, controller(U), cars, comfort_cars=[comfort], family=family)
    rms = loop_rms(loop, params, sources, density_noise, density)
    passive_loop = bogie_loop(params, skyhook_controller(0.0, cars, None), cars, comfort_cars=[comfort],
                              family=family)
    passive = loop_rms(passive_loop, params, sources, np.zeros_like(density_noise), density)
    point, active_worst = _worst(rms, comfort)
    _, passive_worst = _worst(passive, comfort)
    passive_point = _worst(passive, comfort)[0]
    forces = np.array([rms.value(f"u_{e}[{j}]") for j in cars for e in _ENDS])
    strokes = np.array([rms.value(f"ds_{e}[{j}]") for j in cars for e in _ENDS])
    passive_strokes = np.array([passive.value(f"ds_{e}[{j}]") for j in cars for e in _ENDS])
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
