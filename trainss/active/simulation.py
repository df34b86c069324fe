"""The scheduled loop of a train whose speed changes: a time simulation with the speed-dependent field.

The frozen field scales by Strouhal similarity: at speed U its generalized
forces have the spectrum (U / U0)^3 S0(f U0 / U) of those at a reference U0,
at the same wavelengths. So a realisation at varying speed is the reference
realisation F0 (`trainss.buffeting_forces` at U0) read at the field's own
time tau(t) = int U dt / U0 and scaled by the dynamic pressure:
F(t) = (U(t) / U0)^2 F0(tau(t)) — at constant U the stationary field at U,
and at every speed the field's wavelengths. `simulate_schedule` checks the
similarity on the field's cross-spectra first and refuses a field that does
not follow it.

The plant's A(U(t)) and the scheduled controller (its rule at each speed:
gains interpolated, tables interpolated, the nearest design) follow the speed.
A sampled loop is stepped at its period with the plant discretised exactly
(the delay too); a continuous one at ``dt`` with the loop discretised, both
with the speed held over chunks of ``speed_step_mps``. The field is held at
each step's midpoint and the sensor noise is white at the steps (variance
N / dt).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.interpolate
import scipy.linalg

from .._checks import equally_spaced_times, positive_int, real_scalar
from ..buffeting import buffeting_forces, force_csd
from ..errors import InputError
from .layout import DESIGN_SCALE
from .loops import discretise
from .lqg import noise_intensity

__all__ = ["ScheduleSimulation", "simulate_schedule", "accelerating"]

_SIMILARITY_RTOL = 1e-6


@dataclass(frozen=True)
class ScheduleSimulation:
    """A time record of the scheduled loop.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss.active.simulation import ScheduleSimulation
    >>> record = ScheduleSimulation(np.arange(3.0), np.full(3, 60.0), ["u_front[1]"], np.ones((1, 3)))
    >>> record.signal("u_front[1]").tolist()
    [1.0, 1.0, 1.0]

    Attributes
    ----------
    timepts : ndarray, (n_t,)
        Times, s.
    speeds_mps : ndarray, (n_t,)
        The train's speed at each time, m/s.
    outputs : list of str
        The recorded signals: the comfort cars' W_d-weighted floor
        accelerations, the actuated strokes, the applied forces
        (``f_front[j]``, ...), then the commands.
    values : ndarray, (n_outputs, n_t)
        The signals, SI.
    """

    timepts: np.ndarray
    speeds_mps: np.ndarray
    outputs: list
    values: np.ndarray

    def signal(self, name: str) -> np.ndarray:
        """One recorded signal.

        Parameters
        ----------
        name : str
            One of ``outputs``.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> import numpy as np
        >>> from trainss.active.simulation import ScheduleSimulation
        >>> ScheduleSimulation(np.arange(2.0), np.full(2, 60.0), ["f_rear[1]"], np.zeros((1, 2))).signal("f_rear[1]")
        array([0., 0.])
        """
        if name not in self.outputs:
            raise InputError(f"name = {name!r} is not a recorded signal; choose from {self.outputs}")
        return self.values[self.outputs.index(name)]


def accelerating(start_mps: float, end_mps: float, acceleration: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Times and speeds of a uniformly accelerating train.

    Parameters
    ----------
    start_mps, end_mps : float
        First and last speed, m/s (>= 0).
    acceleration : float
        m/s^2 (> 0).
    dt : float
        Time step, s (> 0).

    Returns
    -------
    tuple of ndarray

    Examples
    --------
    >>> from trainss.active.simulation import accelerating
    >>> t, U = accelerating(60.0, 100.0, 0.5, 0.01)
    >>> float(t[-1]), float(U[-1])
    (80.0, 100.0)
    """
    start = real_scalar("start_mps", start_mps, low=0.0, unit="m/s")
    end = real_scalar("end_mps", end_mps, low=start, unit="m/s")
    rate = real_scalar("acceleration", acceleration, low=0.0, low_open=True, unit="m/s^2")
    step = real_scalar("dt", dt, low=0.0, low_open=True, unit="s")
    duration = (end - start) / rate
    timepts = np.arange(0.0, duration + 0.5 * step, step)
    return timepts, np.minimum(start + rate * timepts, end)


def _check_similarity(params, field, speeds: np.ndarray) -> float:
    """The reference speed U0 (the lowest), after checking that the field at the others is its similar."""
    reference = float(np.min(speeds))
    p0 = params.replace(U=reference)
    lo, hi = field.band_hz(p0)
    f0 = np.geomspace(lo, hi, 7)
    base = force_csd(p0, field, f0)
    for U in (float(np.max(speeds)), float(np.median(speeds))):
        ratio = U / reference
        scaled = ratio**3 * base
        there = force_csd(params.replace(U=U), field, f0 * ratio)
        if np.max(np.abs(there - scaled)) > _SIMILARITY_RTOL * np.max(np.abs(scaled)):
            raise InputError("field: its cross-spectra do not scale by Strouhal similarity between "
                             f"{reference:g} and {U:g} m/s (a fixed-frequency or tabulated field without a table "
                             "speed); the time simulation at varying speed needs a field that does")
    return reference


def _field_record(params, field, timepts: np.ndarray, speeds: np.ndarray, seed: int) -> np.ndarray:
    """F(t) = (U / U0)^2 F0(tau(t)) at the midpoints of the steps, (n_t, inputs)."""
    reference = _check_similarity(params, field, speeds)
    dt = float(timepts[1] - timepts[0])
    middle = speeds  # the speed over step k is speeds[k]
    tau = np.concatenate([[0.0], np.cumsum(middle[:-1] * dt / reference)]) + 0.5 * dt * middle / reference
    # the reference realisation on a grid four times finer than the steps, read by cubic interpolation
    fine = np.arange(0.0, tau[-1] + 4 * dt, dt / 4)
    forces = buffeting_forces(params.replace(U=reference), field, fine, seed=seed)
    spline = scipy.interpolate.CubicSpline(fine, forces, axis=0)
    return (middle / reference)[:, None] ** 2 * spline(tau)


def _zoh(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = A.shape[0], B.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A * t, B * t
    E = scipy.linalg.expm(block)
    return E[:n, :n], E[:n, n:]


def simulate_schedule(design, timepts: Any, speeds: Any, *, seed: int = 0, noise: bool = True,
                      speed_step_mps: float = 0.02) -> ScheduleSimulation:
    """Simulate the scheduled loop of a train of varying speed.

    Parameters
    ----------
    design : ActiveDesign
        The design (its schedule, hardware, field and train).
    timepts : array_like
        Equally spaced times, s; a sampled design needs its sample period
        as the spacing.
    speeds : array_like
        The speed at each time, m/s, within the design's range.
    seed : int
        Seed of the field's realisation (and of the noise, seed + 1).
    noise : bool
        Include the sensor noise (default True).
    speed_step_mps : float
        The speed is held over chunks of this size for the plant's and
        the loop's matrices, m/s (1e-4 to 10; default 0.02).

    Returns
    -------
    ScheduleSimulation

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import design_active, preset
    >>> from trainss.active.simulation import accelerating, simulate_schedule
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50.0, 100.0], critical_scan_max=200.0,
    ...                   robustness=False)
    >>> t, U = accelerating(60.0, 62.0, 0.5, 0.005)
    >>> simulate_schedule(d, t, U).values.shape[1] == t.size
    True
    """
    timepts, dt = equally_spaced_times("timepts", timepts)
    speeds = np.asarray(speeds, dtype=float)
    if speeds.shape != timepts.shape:
        raise InputError(f"speeds has shape {speeds.shape}; allowed: the shape of timepts, {timepts.shape}")
    schedule = design.schedule
    lo, hi = schedule.range_mps
    if not (np.all(np.isfinite(speeds)) and speeds.min() >= lo and speeds.max() <= hi and speeds.min() > 0):
        raise InputError(f"speeds span [{np.nanmin(speeds):g}, {np.nanmax(speeds):g}] m/s; allowed: within the "
                         f"designed range [{lo:g}, {hi:g}] m/s and > 0")
    seed = positive_int("seed", seed, minimum=0)
    chunk = real_scalar("speed_step_mps", speed_step_mps, low=1e-4, high=10.0, unit="m/s")
    hardware = schedule.setting.hardware
    if hardware.sampled and abs(dt - hardware.dt) > 1e-9 * hardware.dt:
        raise InputError(f"timepts has spacing {dt:g} s; a sampled design steps at its period {hardware.dt:g} s")
    forces = _field_record(design.params, design.field, timepts, speeds, seed)
    intensity = noise_intensity(schedule.setting.layout) * DESIGN_SCALE.length**2
    rng = np.random.default_rng(seed + 1)
    n_t = timepts.size
    measured = rng.standard_normal((n_t, intensity.size)) * np.sqrt(intensity / dt)[None, :] * noise
    polynomial = schedule.setting.analysis_plant
    names = list(polynomial.template.performance) + schedule.commands
    step = _sampled if hardware.sampled else _continuous
    values = step(schedule, polynomial, speeds, dt, forces, measured, chunk)
    return ScheduleSimulation(timepts=timepts, speeds_mps=speeds, outputs=names, values=values)


def _sampled(schedule, polynomial, speeds, dt, forces, measured, chunk) -> np.ndarray:
    """The sampled loop: the plant exact per speed chunk, the controller's rule at every sample."""
    hardware = schedule.setting.hardware
    keys = np.round(speeds / chunk).astype(np.int64)
    out = None
    cached_key, state, x_k = None, None, None
    for k in range(speeds.size):
        if keys[k] != cached_key:
            cached_key = keys[k]
            p = polynomial(float(cached_key * chunk))
            d = discretise(p.A, p.B_u, p.C_y, p.D_yu, dt, hardware.delay_s)
            z = discretise(p.A, p.B_u, p.C_z, p.D_zu, dt, hardware.delay_s)
            _, field_in = _zoh(p.A, p.B_F, dt)
            field_in = np.vstack([field_in, np.zeros((d.Phi.shape[0] - p.A.shape[0], field_in.shape[1]))])
        A_k, B_k, C_k, _ = schedule.controller_matrices(float(speeds[k]), hold=True)
        if out is None:  # the first step
            state, x_k = np.zeros(d.Phi.shape[0]), np.zeros(A_k.shape[0])
            out = np.zeros((z.C.shape[0] + C_k.shape[0], speeds.size))
        u = C_k @ x_k
        y = d.C @ state + d.D @ u + p.D_yF @ forces[k] + measured[k]
        out[:, k] = np.concatenate([z.C @ state + z.D @ u + p.D_zF @ forces[k], u])
        state = d.Phi @ state + d.Gamma @ u + field_in @ forces[k]
        x_k = A_k @ x_k + B_k @ y
    assert out is not None  # timepts holds at least two times (equally_spaced_times)
    return out


def _continuous(schedule, polynomial, speeds, dt, forces, measured, chunk) -> np.ndarray:
    """The continuous loop discretised per speed chunk (exact for inputs held over a step)."""
    keys = np.round(speeds / chunk).astype(np.int64)
    out, cached_key, state = None, None, None
    for k in range(speeds.size):
        if keys[k] != cached_key:
            cached_key = keys[k]
            U = float(cached_key * chunk)
            p = polynomial(U)
            A_k, B_k, C_k, _ = schedule.controller_matrices(U, hold=True)
            n, n_k = p.A.shape[0], A_k.shape[0]
            A = np.block([[p.A, p.B_u @ C_k], [B_k @ p.C_y, A_k + B_k @ p.D_yu @ C_k]])
            B = np.block([[p.B_F, np.zeros((n, B_k.shape[1]))], [B_k @ p.D_yF, B_k]])
            C = np.vstack([np.hstack([p.C_z, p.D_zu @ C_k]), np.hstack([np.zeros((C_k.shape[0], n)), C_k])])
            D = np.vstack([np.hstack([p.D_zF, np.zeros((p.D_zF.shape[0], B_k.shape[1]))]),
                           np.zeros((C_k.shape[0], B.shape[1]))])
            Phi, Gamma = _zoh(A, B, dt)
        if out is None:  # the first step (a new chunk's key: the loop is built above)
            state = np.zeros(n + n_k)
            out = np.zeros((C.shape[0], speeds.size))
        inputs = np.concatenate([forces[k], measured[k]])
        out[:, k] = C @ state + D @ inputs
        state = Phi @ state + Gamma @ inputs
    assert out is not None  # timepts holds at least two times (equally_spaced_times)
    return out
