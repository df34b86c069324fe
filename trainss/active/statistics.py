"""Spectra and RMS of the closed loop under the field and the sensor noise, per speed.

With the plant's responses P_zF, P_zu, P_yF, P_yu (performance z and
measurements y from the field's forces F and the commands u) and the
controller's K, the loop is closed per frequency: G = (I - K P_yu)^-1 K,
z = (P_zF + P_zu G P_yF) F + P_zu G n. The outputs' spectrum is
H S_F H^H (S_F the field's cross-spectra, `trainss.force_csd`) plus the
noise's; only the outputs asked for are formed, from one eigendecomposition
of the plant's and one of the controller's state matrix per speed.

A sampled loop (period h, delay tau) is closed on the exact pulse transfer
P_d(z) of the held, delayed commands to the sampled measurements, and its
continuous outputs are the baseband response
z = (P_zF + P_zu e^{-j w tau} R G_d P_yF / h) F, R(w) = (1 - e^{-j w h}) / (j w)
the hold's transform. The images of the held commands beyond the Nyquist
frequency are left out: their share of a signal at f is of order
(f / f_s)^2 |P_zu(f_s)|^2 / |P_zu(f)|^2, below 1e-5 for the field's band and
a 500 Hz sample rate, and a time simulation of the sampled loop checks it
(tests). The sensor noise of a sampled loop is white at the samples, of
variance N / h (intensity N after an ideal anti-aliasing filter).

The noise of a continuous loop is integrated exactly, by the loop's Lyapunov
equation; that of a sampled loop over frequency up to 100 f_s, with the tail
beyond taken to fall as 1 / f^2 (an upper bound: the hold's R falls so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.special

from ..buffeting import BuffetingForce, force_csd
from ..parameters import TrainParameters
from .loops import LoopPlant, discretise

__all__ = ["SpeedReport"]

FIELD_POINTS = 2049
_NOISE_POINTS = 4000
_BLOCK = 256
_EULER_GAMMA = 0.5772156649015329


class Modal:
    """C (s I - A)^-1 B + D at many s, from one eigendecomposition of A.

    Direct solves at every s where the eigenvectors are ill-conditioned
    (cond > 1e8), as `trainss.lti_response` does.
    """

    def __init__(self, A: np.ndarray):
        self.A = A
        self.n = A.shape[0]
        if self.n:
            self.eigenvalues, self.vectors = np.linalg.eig(A)
            self.modal = bool(np.linalg.cond(self.vectors) < 1e8)
            if self.modal:
                self.inverse = np.linalg.inv(self.vectors)

    def response(self, B: np.ndarray, C: np.ndarray, D: np.ndarray, s: np.ndarray) -> np.ndarray:
        """(n_s, outputs, inputs) complex."""
        out = np.empty((s.size, C.shape[0], B.shape[1]), dtype=complex)
        out[:] = D[None]
        if not self.n or not B.shape[1] or not C.shape[0]:
            return out
        if self.modal:
            left, right = C @ self.vectors, self.inverse @ B
            for start in range(0, s.size, _BLOCK):
                weights = 1.0 / (s[start:start + _BLOCK, None] - self.eigenvalues[None, :])
                out[start:start + _BLOCK] += (left[None] * weights[:, None, :]) @ right
            return out
        eye = np.eye(self.n)
        for i, point in enumerate(s):
            out[i] += C @ np.linalg.solve(point * eye - self.A, B)
        return out


@dataclass(frozen=True)
class LoopStatistics:
    """RMS of the closed loop's outputs at one speed: field and noise parts and their sum.

    ``zero_crossing_hz`` is the field part's mean up-crossing rate
    sqrt(int f^2 S df / int S df), which sets the crest factor.
    """

    outputs: tuple[str, ...]
    field_rms: np.ndarray
    noise_rms: np.ndarray
    zero_crossing_hz: np.ndarray
    f_hz: np.ndarray
    psd: np.ndarray  # the field part, one-sided

    @property
    def rms(self) -> np.ndarray:
        """sqrt(field^2 + noise^2): the two are independent."""
        return np.hypot(self.field_rms, self.noise_rms)

    def value(self, name: str) -> float:
        """The total RMS of one output."""
        return float(self.rms[self.outputs.index(name)])


def crest_factor(zero_crossing_hz: np.ndarray, duration_s: float) -> np.ndarray:
    """Expected largest value / RMS of a stationary Gaussian process over ``duration_s`` (Davenport).

    sqrt(2 ln(nu0 T)) + gamma_E / sqrt(2 ln(nu0 T)) (A. G. Davenport, Proc. ICE 28, 1964), nu0 the
    mean up-crossing rate; at least 1 (nu0 T <= e).
    """
    count = np.maximum(np.asarray(zero_crossing_hz, dtype=float) * duration_s, math.e)
    root = np.sqrt(2 * np.log(count))
    return root + _EULER_GAMMA / root


def gaussian_exceedance(limit: float, rms: np.ndarray) -> np.ndarray:
    """Fraction of time a zero-mean Gaussian signal of this RMS spends beyond +-limit."""
    with np.errstate(divide="ignore"):
        return scipy.special.erfc(limit / (math.sqrt(2) * np.asarray(rms, dtype=float)))


def _controller_response(controller, s: np.ndarray) -> np.ndarray:
    A_k, B_k, C_k, D_k = controller
    return Modal(A_k).response(B_k, C_k, D_k, s)


def _closed(P_zu, P_yu, K):
    """P_zu G with G = (I - K P_yu)^-1 K, per frequency (the loop at the actuators: n_u x n_u)."""
    eye = np.eye(K.shape[1])
    G = np.linalg.solve(eye[None] - K @ P_yu, K)
    return P_zu @ G


@dataclass(frozen=True)
class LoopPieces:
    """The plant's responses that close the loop, at frequencies ``f_hz``.

    z = (P_zF + P_zu G P_yF) F + P_zu G n with G = (I - K P_yu)^-1 K, K the
    controller at ``point`` (j w, or e^{j w h} when sampled); for a sampled
    loop P_zu carries the hold and delay e^{-j w tau} R(w) and P_yF the 1 / h
    of sampling, and P_yu is the sampled plant's pulse transfer.
    """

    f_hz: np.ndarray
    point: np.ndarray
    P_zF: np.ndarray
    P_zu: np.ndarray
    P_yF: np.ndarray
    P_yu: np.ndarray


def loop_pieces(plant: LoopPlant, f_hz: np.ndarray, dt: float | None, delay_s: float,
                with_field: bool = True) -> LoopPieces:
    """The pieces at ``f_hz`` from one eigendecomposition of the plant (and of the sampled plant)."""
    s = 2j * np.pi * f_hz
    modal = Modal(plant.A)
    if dt is None:
        point, hold, factor = s, np.ones(f_hz.size), 1.0
        P_yu = modal.response(plant.B_u, plant.C_y, plant.D_yu, s)
    else:
        point = np.exp(s * dt)
        d = discretise(plant.A, plant.B_u, plant.C_y, plant.D_yu, dt, delay_s)
        P_yu = Modal(d.Phi).response(d.Gamma, d.C, d.D, point)
        hold, factor = np.exp(-s * delay_s) * (1 - np.exp(-s * dt)) / s, 1.0 / dt
    P_zu = modal.response(plant.B_u, plant.C_z, plant.D_zu, s) * hold[:, None, None]
    if with_field:
        P_zF = modal.response(plant.B_F, plant.C_z, plant.D_zF, s)
        P_yF = factor * modal.response(plant.B_F, plant.C_y, plant.D_yF, s)
    else:
        P_zF = P_yF = np.zeros((f_hz.size, 0, 0))
    return LoopPieces(f_hz=f_hz, point=point, P_zF=P_zF, P_zu=P_zu, P_yF=P_yF, P_yu=P_yu)


def field_grid(params: TrainParameters, field: BuffetingForce, points: int = FIELD_POINTS) -> np.ndarray:
    """The frequencies of the field's band (as `trainss.lti_response`), Hz."""
    return np.geomspace(*field.band_hz(params), points)


def noise_grid(f_low: float, dt: float, points: int = _NOISE_POINTS) -> np.ndarray:
    """The frequencies over which a sampled loop's noise is integrated, up to 100 f_s, Hz."""
    return np.geomspace(1e-3 * f_low, 100.0 / dt, points)


def loop_statistics(plant: LoopPlant, controller: tuple, params: TrainParameters, field: BuffetingForce,
                    noise_intensity: np.ndarray, *, dt: float | None = None, delay_s: float = 0.0,
                    keep_psd: bool = False) -> LoopStatistics:
    """RMS of ``plant``'s performance outputs with ``controller`` (SI, strictly proper) under the field and noise.

    ``noise_intensity``: two-sided intensity of each measurement's white noise (SI^2 s);
    ``dt``: a discrete-time controller's sample period (None: continuous).
    """
    f = field_grid(params, field)
    csd = force_csd(params, field, f)
    pieces = loop_pieces(plant, f, dt, delay_s)
    K = _controller_response(controller, pieces.point)
    H = pieces.P_zF + _closed(pieces.P_zu, pieces.P_yu, K) @ pieces.P_yF
    psd = np.maximum(np.real(np.sum((H @ csd) * np.conj(H), axis=2)).T, 0.0)   # diag(H S_F H^H), (outputs, n_f)
    variance = scipy.integrate.simpson(psd, x=f, axis=1)
    second = scipy.integrate.simpson(psd * f**2, x=f, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        crossings = np.where(variance > 0, np.sqrt(second / variance), 0.0)
    noise = (_continuous_noise(plant, controller, noise_intensity) if dt is None
             else _sampled_noise(plant, controller, noise_intensity, dt, delay_s, f[0]))
    return LoopStatistics(outputs=plant.performance, field_rms=np.sqrt(variance), noise_rms=np.sqrt(noise),
                          zero_crossing_hz=crossings, f_hz=f if keep_psd else np.zeros(0),
                          psd=psd if keep_psd else np.zeros((psd.shape[0], 0)))


def _continuous_noise(plant: LoopPlant, controller: tuple, intensity: np.ndarray) -> np.ndarray:
    """Variance of each output from the white measurement noise: the closed loop's Lyapunov equation."""
    A_k, B_k, C_k, _ = controller
    A = np.block([[plant.A, plant.B_u @ C_k], [B_k @ plant.C_y, A_k + B_k @ plant.D_yu @ C_k]])
    B = np.vstack([np.zeros((plant.A.shape[0], B_k.shape[1])), B_k]) * np.sqrt(intensity)[None, :]
    C = np.hstack([plant.C_z, plant.D_zu @ C_k])
    # x = T x_b with a diagonal T that balances A: the variances do not change, the solve is better posed
    _, (scaling, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    A_b, B_b, C_b = A * scaling[None, :] / scaling[:, None], B / scaling[:, None], C * scaling[None, :]
    gramian = scipy.linalg.solve_continuous_lyapunov(A_b, -B_b @ B_b.T)
    return np.maximum(np.einsum("ij,jk,ik->i", C_b, gramian, C_b), 0.0)


def sampled_noise_psd(Q: np.ndarray, intensity: np.ndarray, dt: float) -> np.ndarray:
    """One-sided time-averaged PSD per Hz of the continuous outputs Q n of sampled white noise n
    (variance N / dt per sample): 2 |Q|^2 (N / dt) / dt, (outputs, n_f)."""
    return 2 * np.real(np.sum(np.abs(Q) ** 2 * (intensity / dt)[None, None, :], axis=2)).T / dt


def _sampled_noise(plant: LoopPlant, controller: tuple, intensity: np.ndarray, dt: float, delay_s: float,
                   f_low: float) -> np.ndarray:
    """Variance of each continuous output from sampled white noise of variance N / dt, over frequency."""
    f = noise_grid(f_low, dt)
    pieces = loop_pieces(plant, f, dt, delay_s, with_field=False)
    Q = _closed(pieces.P_zu, pieces.P_yu, _controller_response(controller, pieces.point))
    psd = sampled_noise_psd(Q, intensity, dt)
    variance = np.trapezoid(psd, f, axis=1)
    return variance + psd[:, -1] * f[-1]   # the tail beyond f[-1], falling as 1 / f^2 at most


@dataclass(frozen=True)
class SpeedReport:
    """The loop's RMS, peaks and limits at each speed of the range.

    Attributes
    ----------
    speeds_mps : ndarray, (n,)
        The speeds, m/s: the schedule speeds and the midpoints between them.
    force_rms_n, peak_force_n : ndarray, (n, actuated cars, 2)
        RMS force of each actuator (front, rear; field and sensor noise) and
        its expected peak, crest factor times RMS, N.
    crest_factor : ndarray, (n, actuated cars, 2)
        Davenport's expected largest value over ``peak_duration_s`` / RMS.
    saturation_fraction : ndarray, (n, actuated cars, 2)
        Fraction of time beyond the saturation force (Gaussian).
    stroke_rms_m, peak_stroke_m : ndarray, (n, actuated cars, 2)
        RMS and expected peak stroke of each actuated support, m.
    wd_rms_mps2 : ndarray, (n, comfort cars, 3)
        W_d-weighted RMS floor acceleration of the comfort cars (front,
        centre, rear), m/s^2.
    noise_share : ndarray, (n,)
        The sensor noise's share of the largest actuator's variance.
    force_limit_n, saturation_n, stroke_limit_m : float
        The limits: RMS force, saturation (checked against the peak force)
        and stroke clearance (against the peak stroke; inf when none given).
    peak_duration_s : float
        The duration the peaks are expected over, s.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss.active.statistics import SpeedReport
    >>> r = SpeedReport(np.array([100.0]), *([np.full((1, 1, 2), 3e3)] * 2), np.full((1, 1, 2), 3.8),
    ...                  np.zeros((1, 1, 2)), *([np.full((1, 1, 2), 1e-3)] * 2), np.full((1, 1, 3), 0.01),
    ...                  np.zeros(1), 5e3, 15e3, np.inf, 600.0)
    >>> r.within_limits
    True
    """

    speeds_mps: np.ndarray
    force_rms_n: np.ndarray
    peak_force_n: np.ndarray
    crest_factor: np.ndarray
    saturation_fraction: np.ndarray
    stroke_rms_m: np.ndarray
    peak_stroke_m: np.ndarray
    wd_rms_mps2: np.ndarray
    noise_share: np.ndarray
    force_limit_n: float
    saturation_n: float
    stroke_limit_m: float
    peak_duration_s: float

    @property
    def force_ok(self) -> np.ndarray:
        """Per speed: every actuator's RMS within the force limit."""
        return np.all(self.force_rms_n <= self.force_limit_n, axis=(1, 2))

    @property
    def peak_ok(self) -> np.ndarray:
        """Per speed: every expected peak force within the saturation."""
        return np.all(self.peak_force_n <= self.saturation_n, axis=(1, 2))

    @property
    def stroke_ok(self) -> np.ndarray:
        """Per speed: every expected peak stroke within the clearance."""
        return np.all(self.peak_stroke_m <= self.stroke_limit_m, axis=(1, 2))

    @property
    def within_limits(self) -> bool:
        """Every limit met at every speed."""
        return bool(np.all(self.force_ok & self.peak_ok & self.stroke_ok))

    def violations(self) -> list[str]:
        """One line per limit not met: the speeds and the worst value.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss.active.statistics import SpeedReport
        >>> r = SpeedReport(np.array([100.0]), *([np.full((1, 1, 2), 6e3)] * 2), np.full((1, 1, 2), 3.8),
        ...                  np.zeros((1, 1, 2)), *([np.full((1, 1, 2), 1e-3)] * 2), np.full((1, 1, 3), 0.01),
        ...                  np.zeros(1), 5e3, 15e3, np.inf, 600.0)
        >>> r.violations()[0][:40]
        'actuator RMS force exceeds its limit 500'
        """
        lines = []
        for ok, values, limit, what, unit in (
                (self.force_ok, self.force_rms_n, self.force_limit_n, "actuator RMS force", "N"),
                (self.peak_ok, self.peak_force_n, self.saturation_n, "expected peak actuator force", "N"),
                (self.stroke_ok, self.peak_stroke_m, self.stroke_limit_m, "expected peak stroke", "m")):
            if not np.all(ok):
                worst = int(np.argmax(np.max(values, axis=(1, 2))))
                speeds = ", ".join(f"{U:g}" for U in self.speeds_mps[~ok])
                largest = float(np.max(values[worst]))
                text = (f"{largest:.4g} {unit}" if math.isfinite(largest)
                        else "unbounded: the loop is unstable")
                lines.append(f"{what} exceeds its limit {limit:g} {unit} at {speeds} m/s "
                             f"(worst {text} at {self.speeds_mps[worst]:g} m/s)")
        return lines

    def to_dict(self) -> dict:
        """JSON-ready arrays (non-finite as None), limits, verdicts.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss.active.statistics import SpeedReport
        >>> r = SpeedReport(np.array([100.0]), *([np.full((1, 1, 2), 3e3)] * 2), np.full((1, 1, 2), 3.8),
        ...                  np.zeros((1, 1, 2)), *([np.full((1, 1, 2), 1e-3)] * 2), np.full((1, 1, 3), 0.01),
        ...                  np.zeros(1), 5e3, 15e3, np.inf, 600.0)
        >>> r.to_dict()["limits"]["stroke_clearance_m"] is None
        True
        """
        def listed(a):
            return np.where(np.isfinite(a), a, None).tolist() if isinstance(a, np.ndarray) else a

        return {"speeds_mps": self.speeds_mps.tolist(), "force_rms_n": listed(self.force_rms_n),
                "peak_force_n": listed(self.peak_force_n), "crest_factor": listed(self.crest_factor),
                "saturation_fraction": listed(self.saturation_fraction), "stroke_rms_m": listed(self.stroke_rms_m),
                "peak_stroke_m": listed(self.peak_stroke_m), "wd_rms_mps2": listed(self.wd_rms_mps2),
                "noise_share": listed(self.noise_share),
                "limits": {"force_rms_n": self.force_limit_n, "saturation_n": self.saturation_n,
                           "stroke_clearance_m": None if math.isinf(self.stroke_limit_m) else self.stroke_limit_m,
                           "peak_duration_s": self.peak_duration_s},
                "within": {"force_rms": self.force_ok.tolist(), "peak_force": self.peak_ok.tolist(),
                           "stroke": self.stroke_ok.tolist()},
                "within_limits": self.within_limits, "violations": self.violations()}
