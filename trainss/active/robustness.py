"""Robustness of the loop at one speed: loop transfers, sensitivities and stability margins.

The loop is broken at the actuators (the commands: L_a = -K P_yu, n_u x n_u)
and at the sensors (L_s = -P_yu K, n_y x n_y), python-control's negative-
feedback convention (S = (I + L)^-1, T = L (I + L)^-1). For each:

- the disk margin alpha and its gain (dB) and phase (deg) margins, by
  python-control's definition (`control.disk_margins`: 1 / mu of
  S + (skew - 1) / 2 I, mu's upper bound by slycot's AB13MD for MIMO loops,
  balanced skew 0), minimised over frequency and refined at the minimum;
- the classical loop-at-a-time gain and phase margins (each channel with the
  others closed) and their crossover frequencies;
- the delay margin: the smallest extra delay, equal in every channel, that
  destabilises the loop. It is exact for that perturbation: with delay tau,
  det(I + e^{-j w tau} L(j w)) = 0 when an eigenvalue lambda of L(j w) has
  |lambda| = 1 and w tau = arg(lambda) + pi (mod 2 pi); so the margin is the
  least (arg(lambda) + pi) / w over the frequencies where an eigenvalue of
  L crosses the unit circle (found on a grid of the sorted eigenvalue moduli,
  which are continuous in w, and bisected). For a sampled loop the extra delay
  is of the commands' sequence, e^{-j w tau} on L(e^{j w h}) (exact for whole
  samples; `trainss.active.loops.discretise` takes a fractional one exactly,
  and the tests compare the two).

Sampled loops are evaluated at z = e^{j w h} up to the Nyquist frequency.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .statistics import Modal

__all__ = ["Margins", "RobustnessReport"]

try:
    from slycot import ab13md
    HAS_MU = True
except ImportError:  # pragma: no cover - exercised only without the control extra
    ab13md = None
    HAS_MU = False

_GRID_POINTS = 600
_OSBORNE_SWEEPS = 8


@dataclass(frozen=True)
class LoopTransfer:
    """The loop broken at the actuators or at the sensors: (A, B, C) strictly proper, dt for sampled."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    dt: float | None
    at: str

    @property
    def size(self) -> int:
        return self.B.shape[1]

    def system(self, names: list[str]):
        """As a `control.StateSpace` (inputs and outputs named)."""
        import control

        return control.ss(self.A, self.B, self.C, np.zeros((self.C.shape[0], self.B.shape[1])),
                          *(() if self.dt is None else (self.dt,)), inputs=names, outputs=names,
                          name=f"loop at the {self.at}")


def loop_transfer(at: str, A: np.ndarray, B_u: np.ndarray, C_y: np.ndarray, D_yu: np.ndarray, controller,
                  dt: float | None) -> LoopTransfer:
    """L_a = -K P (``at="actuators"``) or L_s = -P K (``at="sensors"``) of plant (A, B_u, C_y, D_yu), controller."""
    A_k, B_k, C_k, _ = controller
    n, n_k = A.shape[0], A_k.shape[0]
    if at == "actuators":
        A_L = np.block([[A, np.zeros((n, n_k))], [B_k @ C_y, A_k]])
        return LoopTransfer(A=A_L, B=np.vstack([B_u, B_k @ D_yu]), C=np.hstack([np.zeros((C_k.shape[0], n)), -C_k]),
                            dt=dt, at=at)
    A_L = np.block([[A_k, np.zeros((n_k, n))], [B_u @ C_k, A]])
    return LoopTransfer(A=A_L, B=np.vstack([B_k, np.zeros((n, B_k.shape[1]))]), C=np.hstack([-D_yu @ C_k, -C_y]),
                        dt=dt, at=at)


class _Evaluator:
    """L at any frequency from one eigendecomposition of the loop's A (its modal factors kept)."""

    def __init__(self, loop: LoopTransfer):
        self.loop = loop
        modal = Modal(loop.A)
        self.modal = modal
        if modal.n and modal.modal:
            self.left, self.right, self.eigenvalues = loop.C @ modal.vectors, modal.inverse @ loop.B, modal.eigenvalues
        self.D = np.zeros((loop.C.shape[0], loop.B.shape[1]))

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        point = 1j * omega if self.loop.dt is None else np.exp(1j * omega * self.loop.dt)
        if self.modal.n and self.modal.modal:
            weights = 1.0 / (point[:, None] - self.eigenvalues[None, :])
            return (self.left[None] * weights[:, None, :]) @ self.right
        return self.modal.response(self.loop.B, self.loop.C, self.D, point)


def _balanced(L: np.ndarray, skew: float) -> np.ndarray:
    """S + (skew - 1) / 2 I per frequency."""
    eye = np.eye(L.shape[1])
    return np.linalg.inv(eye[None] + L) + 0.5 * (skew - 1) * eye[None]


def _mu(M: np.ndarray) -> float:
    """Upper bound of mu of M for n complex scalar blocks (AB13MD, as `control.disk_margins`); |M| for n = 1."""
    n = M.shape[0]
    if n == 1:
        return float(abs(M[0, 0]))
    if not HAS_MU:  # pragma: no cover - exercised only without the control extra
        return math.nan
    return float(ab13md(M, np.ones(n, dtype=int), 2 * np.ones(n, dtype=int))[0])


def _intercepts(alpha: np.ndarray, skew: float) -> tuple[np.ndarray, np.ndarray]:
    """(gain margin dB, phase margin deg) of disk margins alpha, as `control.disk_margins` defines them."""
    alpha = np.asarray(alpha, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        low = (1 - 0.5 * alpha * (1 - skew)) / (1 + 0.5 * alpha * (1 + skew))
        high = (1 + 0.5 * alpha * (1 - skew)) / (1 - 0.5 * alpha * (1 + skew))
        gain = 20 * np.log10(np.minimum(1 / low, high))
        gain = np.where(np.isnan(gain), np.inf, gain)
        cosine = (1 + low * high) / (low + high)
        phase = np.where(np.isinf(high), 90.0, np.where(np.abs(cosine) >= 1, np.inf,
                                                         np.degrees(np.arccos(np.clip(cosine, -1, 1)))))
    return gain, phase


def disk_margin_values(L: np.ndarray, skew: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(alpha, gain margin dB, phase margin deg) per frequency of L (n_w, n, n), as `control.disk_margins`."""
    alpha = np.array([1.0 / _mu(m) for m in _balanced(L, skew)])
    return (alpha,) + _intercepts(alpha, skew)


def _scaled_upper(M: np.ndarray) -> np.ndarray:
    """sigma_max(D M D^-1) per frequency with D from Osborne's balancing of |M|: an upper bound of mu."""
    d = np.ones(M.shape[:2])
    magnitude = np.abs(M)
    for _ in range(_OSBORNE_SWEEPS):
        scaled = magnitude * d[:, :, None] / d[:, None, :]
        rows = np.sum(scaled, axis=2) - np.abs(np.diagonal(scaled, axis1=1, axis2=2))
        columns = np.sum(scaled, axis=1) - np.abs(np.diagonal(scaled, axis1=1, axis2=2))
        both = (rows > 0) & (columns > 0)   # an uncoupled index keeps its scale
        d = d * np.sqrt(np.where(both, columns / np.where(both, rows, 1.0), 1.0))
    return np.linalg.norm(M * d[:, :, None] / d[:, None, :], 2, axis=(1, 2))


def _smallest_alpha(evaluate, omega: np.ndarray, L: np.ndarray) -> tuple[float, float]:
    """(min alpha, its frequency): mu bounded by rho(M) <= mu <= sigma_max(D M D^-1), so AB13MD runs only
    where the upper bound can exceed the largest mu found (branch and bound), then a bounded refinement."""
    if L.shape[1] > 1 and not HAS_MU:  # pragma: no cover - exercised only without the control extra
        return math.nan, math.nan
    M = _balanced(L, 0.0)
    upper = _scaled_upper(M) if L.shape[1] > 1 else np.abs(M[:, 0, 0])
    mu = np.full(omega.size, -np.inf)
    best = float(np.max(np.max(np.abs(np.linalg.eigvals(M)), axis=1)))
    for i in np.argsort(-upper):
        if upper[i] <= best * (1 + 1e-12) and np.isfinite(mu).any():
            break
        mu[i] = _mu(M[i])
        best = max(best, mu[i])
    i = int(np.argmax(mu))
    lo, hi = math.log(omega[max(i - 1, 0)]), math.log(omega[min(i + 1, omega.size - 1)])
    found = scipy.optimize.minimize_scalar(lambda x: -_mu(_balanced(evaluate(math.exp(x)), 0.0)[0]),
                                           bounds=(lo, hi), method="bounded", options={"xatol": 1e-7})
    if -found.fun > mu[i]:
        return float(1.0 / -found.fun), math.exp(found.x)
    return float(1.0 / mu[i]), float(omega[i])


@dataclass(frozen=True)
class Margins:
    """Stability margins of the loop broken at one place, one speed.

    Attributes
    ----------
    at : str
        ``"actuators"`` or ``"sensors"``.
    disk_alpha, disk_gain_db, disk_phase_deg : float
        The disk margin (balanced, skew 0) and its gain and phase margins;
        NaN for a MIMO loop without slycot (its mu bound).
    disk_frequency_hz : float
        Where the disk margin is smallest.
    gain_margin_db, phase_margin_deg : float
        Classical loop-at-a-time margins, smallest over the channels (gain:
        the smaller of the upward and downward margins; inf without a phase
        crossover).
    gain_crossover_hz : float
        The highest gain crossover over the channels.
    delay_margin_s : float
        Extra delay, equal in every channel, that destabilises the loop (inf
        when no eigenvalue of L reaches the unit circle).
    delay_frequency_hz : float
        Where the loop goes unstable under that delay.

    Examples
    --------
    >>> from trainss.active.robustness import Margins
    >>> Margins("actuators", 1.2, 9.8, 54.0, 55.3, 11.5, 71.8, 18.2, 0.0097, 20.2).delay_margin_s
    0.0097
    """

    at: str
    disk_alpha: float
    disk_gain_db: float
    disk_phase_deg: float
    disk_frequency_hz: float
    gain_margin_db: float
    phase_margin_deg: float
    gain_crossover_hz: float
    delay_margin_s: float
    delay_frequency_hz: float

    def to_dict(self) -> dict:
        """JSON-ready fields (NaN as None).

        Examples
        --------
        >>> from trainss.active.robustness import Margins
        >>> Margins("actuators", 1.2, 9.8, 54.0, 55.3, 11.5, 71.8, 18.2, 0.0097, 20.2).to_dict()["at"]
        'actuators'
        """
        return {key: (None if isinstance(value, float) and math.isnan(value) else value)
                for key, value in self.__dict__.items()}


def _grid(dt: float | None) -> np.ndarray:
    top = 2 * math.pi * 1e4 if dt is None else math.pi / dt * (1 - 1e-9)
    return np.geomspace(2 * math.pi * 1e-3, top, _GRID_POINTS)


def _root(fn, lo: float, hi: float) -> float:
    """A root of fn between grid frequencies lo and hi (a sign change), by Brent's method on log w."""
    return math.exp(scipy.optimize.brentq(lambda x: fn(math.exp(x)), math.log(lo), math.log(hi), xtol=1e-10))


def _channel_loops(L: np.ndarray) -> np.ndarray:
    """l_i = L_ii - L_io (I + L_oo)^-1 L_oi: channel i's loop with the others closed, (n_w, n)."""
    n = L.shape[1]
    out = np.empty((L.shape[0], n), dtype=complex)
    for i in range(n):
        others = [j for j in range(n) if j != i]
        if not others:
            out[:, i] = L[:, 0, 0]
            continue
        L_oo = L[:, others][:, :, others]
        solved = np.linalg.solve(np.eye(n - 1)[None] + L_oo, L[:, others, i][..., None])[..., 0]
        out[:, i] = L[:, i, i] - np.einsum("wk,wk->w", L[:, i, others], solved)
    return out


def _classical(evaluate, omega: np.ndarray, L: np.ndarray) -> tuple[float, float, float]:
    """(gain margin dB, phase margin deg, highest gain crossover rad/s), loop-at-a-time."""
    channels = _channel_loops(L)
    gain_margin, phase_margin, crossover = math.inf, math.inf, math.nan
    for i in range(channels.shape[1]):
        def channel(w, i=i):
            return _channel_loops(evaluate(w))[0, i]
        l = channels[:, i]
        magnitude = np.abs(l) - 1
        for k in np.flatnonzero(np.sign(magnitude[:-1]) != np.sign(magnitude[1:])):
            w = _root(lambda x: abs(channel(x)) - 1, omega[k], omega[k + 1])
            value = channel(w)
            # the phase change that takes l to -1, either way
            phase_margin = min(phase_margin, 180.0 - abs(math.degrees(math.atan2(value.imag, value.real))))
            crossover = w if math.isnan(crossover) else max(crossover, w)
        imaginary = l.imag
        for k in np.flatnonzero((np.sign(imaginary[:-1]) != np.sign(imaginary[1:])) & (l.real[:-1] < 0)):
            w = _root(lambda x: channel(x).imag, omega[k], omega[k + 1])
            value = channel(w)
            if value.real < 0:
                gain = 1.0 / abs(value.real)
                gain_margin = min(gain_margin, abs(20 * math.log10(gain)))
    return gain_margin, phase_margin, crossover


def _delay_margin(evaluate, omega: np.ndarray, L: np.ndarray, dt: float | None) -> tuple[float, float]:
    """(seconds, rad/s) of the least destabilising equal delay, from the unit-circle crossings of eig L."""
    def moduli(w):
        return np.sort(np.abs(np.linalg.eigvals(evaluate(w)[0])))

    sorted_moduli = np.sort(np.abs(np.linalg.eigvals(L)), axis=1) - 1
    best, where = math.inf, math.nan
    for column in range(sorted_moduli.shape[1]):
        values = sorted_moduli[:, column]
        for k in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:])):
            w = _root(lambda x, c=column: moduli(x)[c] - 1, omega[k], omega[k + 1])
            eigenvalues = np.linalg.eigvals(evaluate(w)[0])
            on_circle = eigenvalues[np.argmin(np.abs(np.abs(eigenvalues) - 1))]
            angle = (math.atan2(on_circle.imag, on_circle.real) + math.pi) % (2 * math.pi)
            tau = angle / w
            if tau < best:
                best, where = tau, w
    return best, where


def margins(loop: LoopTransfer) -> Margins:
    """Disk, classical and delay margins of one loop."""
    evaluate = _Evaluator(loop)
    omega = _grid(loop.dt)
    L = evaluate(omega)
    value, w = _smallest_alpha(evaluate, omega, L)
    gain, phase = _intercepts(np.array([value]), 0.0)
    disk = (value, float(gain[0]), float(phase[0]), w / (2 * math.pi))
    gain_margin, phase_margin, crossover = _classical(evaluate, omega, L)
    delay, w_delay = _delay_margin(evaluate, omega, L, loop.dt)
    return Margins(at=loop.at, disk_alpha=disk[0], disk_gain_db=disk[1], disk_phase_deg=disk[2],
                   disk_frequency_hz=disk[3], gain_margin_db=gain_margin, phase_margin_deg=phase_margin,
                   gain_crossover_hz=crossover / (2 * math.pi), delay_margin_s=delay,
                   delay_frequency_hz=w_delay / (2 * math.pi))


@dataclass(frozen=True)
class RobustnessReport:
    """Margins at each speed, and stability under uncertainty.

    Attributes
    ----------
    speeds_mps : ndarray, (n,)
        The speeds: the schedule speeds and the midpoints between them.
    actuators, sensors : tuple of Margins
        The margins of the loop broken at the actuators and at the sensors,
        per speed.
    uncertainty : dict
        Relative half-range of each uncertain `TrainParameters` field.
    uncertain_abscissa : ndarray, (n,)
        Largest Re(s) (sampled: ln|z| / h) of the loop over the corners of
        the uncertainty box with the nominal controller, 1/s (empty without
        uncertainty).
    uncertain_stable : ndarray of bool, (n,)
        The loop stable at every corner, per speed.
    corners : int
        The corners tried at each speed.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss.active.robustness import Margins, RobustnessReport
    >>> m = Margins("actuators", 1.2, 9.8, 54.0, 55.3, 11.5, 71.8, 18.2, 0.0097, 20.2)
    >>> r = RobustnessReport(np.array([100.0]), (m,), (m,), {}, np.zeros(0), np.ones(0, bool), 0)
    >>> r.positive, r.robustly_stable
    (True, True)
    """

    speeds_mps: np.ndarray
    actuators: tuple
    sensors: tuple
    uncertainty: dict
    uncertain_abscissa: np.ndarray
    uncertain_stable: np.ndarray
    corners: int

    def values(self, at: str, name: str) -> np.ndarray:
        """One margin (a `Margins` field) per speed.

        Parameters
        ----------
        at : {"actuators", "sensors"}
            Where the loop is broken.
        name : str
            A `Margins` field, e.g. ``"disk_gain_db"``.

        Returns
        -------
        ndarray

        Examples
        --------
        >>> import numpy as np
        >>> from trainss.active.robustness import Margins, RobustnessReport
        >>> m = Margins("actuators", 1.2, 9.8, 54.0, 55.3, 11.5, 71.8, 18.2, 0.0097, 20.2)
        >>> RobustnessReport(np.array([100.0]), (m,), (m,), {}, np.zeros(0), np.ones(0, bool), 0).values(
        ...     "sensors", "phase_margin_deg")
        array([71.8])
        """
        return np.array([getattr(m, name) for m in getattr(self, at)], dtype=float)

    @property
    def positive(self) -> bool:
        """Every disk, gain, phase and delay margin > 0 at every speed (NaN disk margins aside)."""
        for at in ("actuators", "sensors"):
            for name in ("disk_alpha", "gain_margin_db", "phase_margin_deg", "delay_margin_s"):
                values = self.values(at, name)
                if np.any(values[~np.isnan(values)] <= 0):
                    return False
        return True

    @property
    def robustly_stable(self) -> bool:
        """The loop stable at every corner of the uncertainty box at every speed (True without uncertainty)."""
        return bool(np.all(self.uncertain_stable))

    def to_dict(self) -> dict:
        """JSON-ready summary.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss.active.robustness import Margins, RobustnessReport
        >>> m = Margins("actuators", 1.2, 9.8, 54.0, 55.3, 11.5, 71.8, 18.2, 0.0097, 20.2)
        >>> RobustnessReport(np.array([100.0]), (m,), (m,), {}, np.zeros(0), np.ones(0, bool), 0).to_dict()[
        ...     "positive_margins"]
        True
        """
        return {"speeds_mps": self.speeds_mps.tolist(),
                "actuators": [m.to_dict() for m in self.actuators], "sensors": [m.to_dict() for m in self.sensors],
                "positive_margins": self.positive,
                "uncertainty": {"relative_ranges": dict(self.uncertainty), "corners": self.corners,
                                "max_real_part_per_s": self.uncertain_abscissa.tolist(),
                                "stable": self.robustly_stable}}


def loop_response(schedule, U: float, at: str, omega: np.ndarray) -> np.ndarray:
    """L(j w) (sampled: L(e^{j w h})) of the loop broken at ``at`` at speed U, (n_w, n, n).

    Parameters
    ----------
    schedule : Schedule
        The design's schedule.
    U : float
        Speed, m/s (the schedule's rule; its ends held beyond the range).
    at : {"actuators", "sensors"}
        Where the loop is broken.
    omega : ndarray
        Frequencies, rad/s.

    Returns
    -------
    ndarray, complex
    """
    return _Evaluator(_loop_of(schedule, U, at))(omega)


def margins_at(schedule, U: float) -> tuple[Margins, Margins]:
    """The margins at the actuators and at the sensors at speed U."""
    return margins(_loop_of(schedule, U, "actuators")), margins(_loop_of(schedule, U, "sensors"))


def _loop_of(schedule, U: float, at: str) -> LoopTransfer:
    """The loop at U broken at ``at``: the continuous plant, or the sampled one with the delay exact."""
    controller = schedule.controller_matrices(U, hold=True)
    if schedule.dt is None:
        p = schedule.loop_plant(U)
        matrices = (p.A, p.B_u, p.C_y, p.D_yu)
    else:
        d = schedule.discrete_plant(U)
        matrices = (d.Phi, d.Gamma, d.C, d.D)
    return loop_transfer(at, *matrices, controller, schedule.dt)
