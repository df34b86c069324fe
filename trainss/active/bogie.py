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
and its two frames on kinematic wheelsets), in mm, mrad and kN, with

- the buffeting field's generalized forces on that car (``Fy``, ``Mz``) as
  `trainss.active.disturbance`'s band-pass noise (variance ~ U^4, centre ~ U);
- the track: each bogie's alignment as the exact rational shaping filter of
  the published spectrum S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)
  (Omega^2 + Omega_c^2)) met at speed U, y_t = K / ((s + U Omega_r) (s + U
  Omega_c)) w with K^2 = pi A Omega_c^2 U^3 (one-sided temporal PSD 2 |H|^2 =
  (2 pi / U) S(2 pi f / U)), and psi_t = -y_t' / U; the two wheelsets of a
  bogie see the same alignment and the two bogies independent ones (the
  design model neglects the wheelset delays; the check does not);
- the performance: the W_d-weighted floor accelerations (front, centre, rear)
  over ``acceleration_scale``, the secondary strokes over ``stroke_scale``
  and the commands over ``force_limit`` (Bryson).

LQG: LQR and Kalman filter on that model, poles shifted by ``sigma``; the
controller is designed at every schedule speed and its matrices are
interpolated linearly in U between them (held below the first and above the
last). Skyhook: u = -c w_r / (s + w_r) v, the body's absolute velocity at
the actuator fed back with the gain c (N s/m) through a roll-off, c tuned
(`tune_skyhook_bogie`) for the least worst-point W_d RMS with the RMS force
within the limit.

**Checks** use the true sources: the closed loop of the whole train (every
car, every wheelset) with the controller, driven by the buffeting field's
cross-spectra and the track's (every wheelset's delay, `trainss.TrackIrregularity`)
through `trainss.ride.system_psds` (the modal grid and modal sum of
`trainss.ride_response`), W_d by `trainss.comfort.weighted_rms_from_psd`, plus
the sensor noise's share by the closed loop's Lyapunov equation. Stability
between the check speeds is proved (`stability_certificate`: Gershgorin discs
of the closed loop's matrix, an exact polynomial in U on each piece).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field as dataclass_field
from typing import Any, Iterable

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from .._arguments import check_instance
from .._checks import car_list, increasing_grid, real_scalar
from .._critical import eigensystem
from .._integrals import integrate
from ..buffeting import BuffetingForce
from ..comfort import wd_weighting, weighted_rms_from_psd
from ..errors import InputError
from ..model import speed_model
from ..parameters import BogieTrainParameters
from ..ride import system_psds
from ..statespace import FLOOR_POINTS, plant
from ..track import GERMAN_SPECTRA, TrackIrregularity
from .disturbance import disturbance_model
from .layout import DESIGN_SCALE, sensor_noise as noise_densities

__all__ = ["BogieActiveDesign", "design_active_bogie", "tune_skyhook_bogie", "bogie_loop", "stability_certificate"]

BOGIE_METHODS = ("lqg", "skyhook")
_ENDS = ("front", "rear")
_MEASURED = (("ds", "secondary", "stroke"), ("v", "supports", "velocity"), ("a", "floor", "acceleration"))
_SKYHOOK_RANGE = (1e2, 1e7)      # N s/m
_ROLL_OFF_HZ = 20.0
_CERT_DEGREE = 3                 # the plant's A(U) quadratic, the controller's matrices linear in U
_MIN_STEP = 1e-3                 # m/s: below it an interval is not certified
_MAX_NODES = 4000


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
    """(A_t, B_t, C_t) in mm: y_t = K / ((s + a)(s + b)) w, w unit-intensity white; rows y_t and y_t'."""
    amplitude, omega_c, omega_r = spectrum
    a, b = U * omega_r, U * omega_c
    gain = math.sqrt(math.pi * amplitude * omega_c**2 * U**3) / DESIGN_SCALE.length
    A_t = np.array([[0.0, 1.0], [-a * b, -(a + b)]])
    B_t = np.array([[0.0], [gain]])
    C_t = np.array([[1.0, 0.0], [0.0, 1.0]])        # y_t and its rate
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
            # psi_t = -y_t' / U, in mrad from mm and m/s
            E_t[track_psi[w]] = -C_t[1] / U * DESIGN_SCALE.length / DESIGN_SCALE.angle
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


def _lqg(model: _DesignModel, noise_intensity: np.ndarray, sigma: float) -> tuple:
    """(A_k, B_k, C_k, D_k) of the LQG controller (scaled units), poles shifted by sigma."""
    shifted = model.A + sigma * np.eye(model.A.shape[0])
    Q, R, N = model.C_z.T @ model.C_z, model.D_z.T @ model.D_z, model.C_z.T @ model.D_z
    X = scipy.linalg.solve_continuous_are(shifted, model.B_u, Q, R, s=N)
    K = np.linalg.solve(R, model.B_u.T @ X + N.T)
    V = np.diag(noise_intensity)
    P = scipy.linalg.solve_continuous_are(shifted.T, model.C_m.T, model.G @ model.G.T, V)
    L = P @ model.C_m.T @ np.linalg.inv(V)
    A_k = model.A - model.B_u @ K - L @ (model.C_m - model.D_m @ K)
    return A_k, L, -K, np.zeros((K.shape[0], L.shape[1]))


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
    """The whole train with a controller on the secondary actuators of ``cars``, SI.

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
        Inputs: the track (``y_t[w]``, ``psi_t[w]``), the forces (``Fy[j]``,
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
    check_instance("params", params, BogieTrainParameters)
    cars = tuple(car_list("cars", list(cars), params.n_cars))
    shown = cars if comfort_cars is None else tuple(car_list("comfort_cars", list(comfort_cars), params.n_cars))
    U = float(params.U if U is None else real_scalar("U", U, low=0.0, unit="m/s"))
    family = speed_model(params) if family is None else family
    stroke_group = "secondary" if feedback == "measurements" else "secondary_rates"
    if feedback not in ("measurements", "secondary_rates"):
        raise InputError(f"feedback = {feedback!r}; allowed: 'measurements', 'secondary_rates'")
    groups = ("floor", "comfort", "secondary", "secondary_rates", "supports")
    train = plant(family, groups, U=U, inputs=("actuators", "track", "forces"), actuators=cars,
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
