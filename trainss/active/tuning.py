"""Fixed-structure tuning: skyhook gains with a roll-off, tuned over the speed range by IPOPT.

The controller feeds each actuator the measured absolute body velocity at its
own support through a first-order roll-off,
u_i = -c_i w_r / (s + w_r) v_i (sampled: its zero-order-hold equivalent
(1 - a) / (z - a), a = exp(-w_r h)): a damper to the sky, its gains c_i
(N s/m) and the corner f_r = w_r / 2 pi are the tuned parameters. On a car
whose supports are fixed to the track (the paper's) it is a passive damper to
the ground in the band below f_r; the tuner does not know that: it sees the
plant only through its frequency responses (`statistics.loop_pieces`), so it
applies unchanged to actuators between a body and its bogie.

The problem, solved by IPOPT through CasADi (exact derivatives of the
frequency-domain closed loop): minimise the mean over the tuning speeds of
the comfort cars' W_d-weighted floor-acceleration variance, over the
acceleration scale squared, subject to every actuator's RMS force (field and
sensor noise) within 0.99 of the force limit at every tuning speed. The field's
cross-spectra are factored S_F = Q Q^H once per speed, so each output's
variance is a sum of |H Q|^2 over a frequency grid (coarser than the check's:
the tuned design is then checked like any other).
"""

from __future__ import annotations

import math

import numpy as np

from ..buffeting import BuffetingForce, force_csd
from ..errors import InputError
from ..parameters import TrainParameters
from .layout import DESIGN_SCALE
from .lqg import noise_intensity
from .statistics import field_grid, loop_pieces, noise_grid

__all__ = []

_FIELD_POINTS = 241
_NOISE_POINTS = 241
_MAX_GAIN = 1e7          # N s/m
_ROLL_OFF_HZ = (0.1, 1e3)
_START = (3e4, 30.0)     # N s/m and Hz: a support damper's size, a corner above the body modes
_FORCE_SHARE = 0.99      # of the limit: the check's finer frequency grid then finds the force within it


def _pairs(layout) -> list[int]:
    """For each actuator, the index of the measured velocity at its own support."""
    measured = layout.measurements
    pairs = []
    for name in layout.actuator_names:
        velocity = "v" + name[1:]   # u_front[j] -> v_front[j]
        if velocity not in measured:
            raise InputError(f"method = 'skyhook' feeds back the body velocity at each actuator's support, but "
                             f"{velocity} is not measured: sensors must include the actuated cars "
                             f"{list(layout.actuators)}")
        pairs.append(measured.index(velocity))
    return pairs


def skyhook_controller(gains: np.ndarray, roll_off_hz: float, layout, dt: float | None) -> tuple:
    """(A_k, B_k, C_k, D_k) of the skyhook controller in the design's units (mm/s in, kN out)."""
    pairs = _pairs(layout)
    n_u, n_y = len(pairs), len(layout.measurements)
    w = 2 * math.pi * roll_off_hz
    B = np.zeros((n_u, n_y))
    B[np.arange(n_u), pairs] = 1.0
    # N s/m on m/s, in kN per mm/s
    C = -np.diag(gains) * DESIGN_SCALE.length / DESIGN_SCALE.force
    if dt is None:
        return -w * np.eye(n_u), w * B, C, np.zeros((n_u, n_y))
    a = math.exp(-w * dt)
    return a * np.eye(n_u), (1 - a) * B, C, np.zeros((n_u, n_y))


def _factor(csd: np.ndarray) -> np.ndarray:
    """Q with Q Q^H = S_F per frequency, from its eigendecomposition (rank-deficient: the frozen field's is 1)."""
    values, vectors = np.linalg.eigh(csd)
    keep = values > 1e-12 * np.max(values, axis=1, keepdims=True)
    count = max(1, int(np.max(np.sum(keep, axis=1))))
    values, vectors = values[:, -count:], vectors[:, :, -count:]
    return vectors * np.sqrt(np.maximum(values, 0.0))[:, None, :]


def tune_skyhook(s, params: TrainParameters, field: BuffetingForce, speeds: np.ndarray,
                 force_limit: float) -> tuple[tuple, dict]:
    """Tune the skyhook gains and roll-off over ``speeds``; returns the controller (design units) and a summary."""
    import casadi

    layout, hardware = s.layout, s.hardware
    pairs = _pairs(layout)
    n_u = len(pairs)
    dt, delay = hardware.dt, hardware.delay_s
    intensity = noise_intensity(layout)[pairs] * DESIGN_SCALE.length**2
    x = casadi.MX.sym("x", n_u + 1)            # gains / 1e5 N s/m, log10 of the corner in Hz
    gains, corner = 1e5 * x[:n_u], 10 ** x[n_u]
    w = 2 * math.pi * corner
    comfort_rows = list(range(3 * len(layout.comfort)))
    start = 3 * len(layout.comfort) + len(layout.strokes)
    force_rows = list(range(start, start + n_u))
    cost, constraints = 0, []
    for U in (float(U) for U in speeds):
        p = params.replace(U=U)
        plant = s.analysis_plant(U)
        f = field_grid(p, field, _FIELD_POINTS)
        weights = np.gradient(f)  # trapezoid-like weights on the geometric grid
        pieces = loop_pieces(plant, f, dt, delay)
        Q = _factor(force_csd(p, field, f))
        zF = pieces.P_zF @ Q                       # (n_f, outputs, rank)
        yF = (pieces.P_yF @ Q)[:, pairs]           # the velocities the controller takes
        variance_field = _variances(zF, pieces.P_zu, pieces.P_yu[:, pairs][:, :, :], yF, pieces.point, gains, w, dt,
                                    weights)
        f_n = noise_grid(f[0], dt, _NOISE_POINTS) if dt is not None else np.geomspace(1e-3 * f[0], 1e4, _NOISE_POINTS)
        noise = loop_pieces(plant, f_n, dt, delay, with_field=False)
        eye = np.repeat(np.eye(n_u)[None], f_n.size, axis=0).astype(complex)
        # the noise enters where the measurements do: unit inputs scaled by the intensity's density
        scale = (2 * intensity / dt**2) if dt is not None else 2 * intensity
        variance_noise = _variances(np.zeros((f_n.size, plant.C_z.shape[0], n_u)), noise.P_zu,
                                    noise.P_yu[:, pairs], eye * np.sqrt(scale)[None, None, :], noise.point, gains,
                                    w, dt, np.gradient(f_n))
        comfort = sum(variance_field[i] + variance_noise[i] for i in comfort_rows)
        cost = cost + comfort / (s.weights.acceleration * DESIGN_SCALE.length) ** 2 / len(speeds)
        constraints += [(variance_field[i] + variance_noise[i]) / force_limit**2 for i in force_rows]
    x0 = np.array([_START[0] / 1e5] * n_u + [math.log10(_START[1])])
    lower = np.array([0.0] * n_u + [math.log10(_ROLL_OFF_HZ[0])])
    upper = np.array([_MAX_GAIN / 1e5] * n_u + [math.log10(min(_ROLL_OFF_HZ[1], 0.25 / dt if dt else _ROLL_OFF_HZ[1]))])
    solver = casadi.nlpsol("skyhook", "ipopt", {"x": x, "f": cost, "g": casadi.vertcat(*constraints)},
                           {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-8,
                            "ipopt.max_iter": 300})
    solution = solver(x0=x0, lbx=lower, ubx=upper, lbg=0.0, ubg=_FORCE_SHARE**2)
    status = solver.stats()["return_status"]
    values = np.asarray(solution["x"]).ravel()
    tuned_gains, tuned_corner = 1e5 * values[:n_u], 10 ** values[n_u]
    summary = {"structure": "skyhook with a first-order roll-off", "gains_n_s_per_m": tuned_gains.tolist(),
               "roll_off_hz": float(tuned_corner), "tuning_speeds_mps": [float(U) for U in speeds],
               "ipopt_status": status, "mean_weighted_comfort_variance": float(solution["f"])}
    return skyhook_controller(tuned_gains, tuned_corner, layout, dt), summary


def _variances(zF, P_zu, P_yu, yF, point, gains, w, dt, weights):
    """Integrated one-sided variance of each output of z = zF + P_zu G yF, G = (I - K P_yu)^-1 K, symbolic in
    the skyhook's gains and corner (K diagonal); every quantity a column over the frequencies, real and
    imaginary parts carried apart."""
    import casadi

    def column(values):
        return casadi.DM(np.ascontiguousarray(values, dtype=float).reshape(-1, 1))

    _n_f, n_z, rank = zF.shape
    n_u = P_zu.shape[2]
    if dt is None:
        omega = column(point.imag)
        lag_re, lag_im = w * w / (omega**2 + w * w), -w * omega / (omega**2 + w * w)   # w / (j omega + w)
    else:
        a = casadi.exp(-w * dt)
        z_re, z_im = column(point.real), column(point.imag)
        lag_re, lag_im = _divide(1 - a, 0.0, z_re - a, z_im)                          # (1 - a) / (z - a)
    # K = -diag(c) lag (N per m/s), and M = I - K P_yu
    k_re = [-gains[j] * lag_re for j in range(n_u)]
    k_im = [-gains[j] * lag_im for j in range(n_u)]
    P = [[(column(P_yu[:, r, c].real), column(P_yu[:, r, c].imag)) for c in range(n_u)] for r in range(n_u)]
    M_re = [[(1.0 if r == c else 0.0) - (k_re[r] * P[r][c][0] - k_im[r] * P[r][c][1]) for c in range(n_u)]
            for r in range(n_u)]
    M_im = [[-(k_re[r] * P[r][c][1] + k_im[r] * P[r][c][0]) for c in range(n_u)] for r in range(n_u)]
    weights = column(weights)
    totals = [0] * n_z
    for q in range(rank):
        rhs_re = [k_re[r] * column(yF[:, r, q].real) - k_im[r] * column(yF[:, r, q].imag) for r in range(n_u)]
        rhs_im = [k_re[r] * column(yF[:, r, q].imag) + k_im[r] * column(yF[:, r, q].real) for r in range(n_u)]
        v_re, v_im = _solve(M_re, M_im, rhs_re, rhs_im)
        for o in range(n_z):
            re, im = column(zF[:, o, q].real), column(zF[:, o, q].imag)
            for c in range(n_u):
                a_re, a_im = column(P_zu[:, o, c].real), column(P_zu[:, o, c].imag)
                re = re + a_re * v_re[c] - a_im * v_im[c]
                im = im + a_re * v_im[c] + a_im * v_re[c]
            totals[o] = totals[o] + casadi.dot(weights, re * re + im * im)
    return totals


def _divide(a_re, a_im, b_re, b_im):
    denominator = b_re * b_re + b_im * b_im
    return (a_re * b_re + a_im * b_im) / denominator, (a_im * b_re - a_re * b_im) / denominator


def _solve(M_re, M_im, b_re, b_im):
    """M^-1 b for a small complex M by Gaussian elimination in real and imaginary parts (symbolic)."""
    n = len(b_re)
    M_re = [row[:] for row in M_re]
    M_im = [row[:] for row in M_im]
    b_re, b_im = b_re[:], b_im[:]
    for k in range(n):
        for r in range(k + 1, n):
            f_re, f_im = _divide(M_re[r][k], M_im[r][k], M_re[k][k], M_im[k][k])
            for c in range(k, n):
                M_re[r][c], M_im[r][c] = (M_re[r][c] - (f_re * M_re[k][c] - f_im * M_im[k][c]),
                                          M_im[r][c] - (f_re * M_im[k][c] + f_im * M_re[k][c]))
            b_re[r], b_im[r] = b_re[r] - (f_re * b_re[k] - f_im * b_im[k]), b_im[r] - (f_re * b_im[k] + f_im * b_re[k])
    x_re, x_im = [0] * n, [0] * n
    for k in reversed(range(n)):
        s_re, s_im = b_re[k], b_im[k]
        for c in range(k + 1, n):
            s_re = s_re - (M_re[k][c] * x_re[c] - M_im[k][c] * x_im[c])
            s_im = s_im - (M_re[k][c] * x_im[c] + M_im[k][c] * x_re[c])
        x_re[k], x_im[k] = _divide(s_re, s_im, M_re[k][k], M_im[k][k])
    return x_re, x_im
