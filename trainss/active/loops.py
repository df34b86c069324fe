"""The realisable loop around the train: actuator and sensor dynamics, delay and sampling.

`Hardware` states what sits between the controller and the train: the
actuators' dynamics from the commanded to the applied force (e.g. a
first-order lag) and their force saturation, the sensors' dynamics, a pure
delay of the commands (computation and transport), and the sample rate of a
discrete-time controller. `LoopPlant` is the train with that hardware, one
state space whose inputs are the field's generalized forces and the commands
and whose outputs are the performance signals (with the applied forces) and
the measurements; `PlantPolynomial` is that plant as the quadratic polynomial
in U it is (the train's A(U) = A0 + U A1 + U^2 A2, the hardware constant).

In continuous time the delay is a Pade approximant of stated order in the
plant; a sampled loop takes it exactly (`discretise`): over a sample period
h the command of d + 1 periods ago acts for the fractional part tau' of the
delay and the command of d periods ago for the rest (tau = d h + tau'), the
zero-order hold's integrals split at tau' (Astrom and Wittenmark, *Computer-
Controlled Systems*, sect. 2.3).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
import scipy.linalg

from .._arguments import check_instance
from .._checks import positive_int, real_scalar
from .._critical import eigensystem, system_all_decaying
from ..errors import InputError, RunError

__all__ = ["Hardware"]

_DC_GAIN_RTOL = 1e-6
_MAX_PADE = 10
_POLYNOMIAL_RTOL = 1e-8  # the plant is exactly quadratic in U: a fourth speed checks it to round-off


def decays(eigenvalues: np.ndarray, dt: float | None = None) -> bool:
    """True when every eigenvalue of a loop decays (sampled, dt given: as rates ln z / dt).

    The one stability verdict of `trainss.active`: `trainss._critical`'s tolerance for any LTI system,
    eigenvalue by eigenvalue (a closed loop's poles span 1e-1 to 1e11 1/s, where the train's tolerance,
    relative to the fastest, would call a slowly decaying mode marginal).
    """
    eigenvalues = np.asarray(eigenvalues, dtype=complex)
    if not eigenvalues.size:
        return True
    if dt is not None:
        with np.errstate(divide="ignore"):
            eigenvalues = np.log(eigenvalues) / dt
        eigenvalues = np.where(np.isfinite(eigenvalues), eigenvalues, -1e300)   # z = 0: decays at once
    return system_all_decaying(eigenvalues)


def siso_realisation(name: str, sys: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of a stable, proper, continuous SISO system with DC gain 1, refused otherwise."""
    check_instance(name, sys, (control.StateSpace, control.TransferFunction))
    if not sys.issiso() or not sys.isctime():
        raise InputError(f"{name} must be a continuous-time SISO system; it has {sys.ninputs} input(s), "
                         f"{sys.noutputs} output(s) and dt = {sys.dt!r}")
    ss = control.ss(sys)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (ss.A, ss.B, ss.C, ss.D))
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise InputError(f"{name} has non-finite entries in its state space")
    if A.size and not decays(eigensystem(A)):
        raise InputError(f"{name} is not stable (a pole has Re(s) >= 0); allowed: stable systems")
    gain = float(np.real(D[0, 0] - (C @ np.linalg.solve(A, B))[0, 0])) if A.size else float(D[0, 0])
    if not abs(gain - 1.0) <= _DC_GAIN_RTOL:
        raise InputError(f"{name} has DC gain {gain:.6g}; allowed: 1 (to {_DC_GAIN_RTOL:g}), so that its output "
                         "is the signal it takes, in the same unit")
    if A.size:
        # a diagonal similarity that balances A (python-control's companion forms span decades)
        _, (scaling, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
        A, B, C = A * scaling[None, :] / scaling[:, None], B / scaling[:, None], C * scaling[None, :]
    return A, B, C, D


def _lag(corner_hz: float):
    w = 2 * math.pi * corner_hz
    return np.array([[-w]]), np.array([[w]]), np.array([[1.0]]), np.array([[0.0]])


def _pade(delay_s: float, order: int):
    """Pade approximant of exp(-s delay) realised for delay 1 (coefficients near one), then scaled in time."""
    num, den = control.pade(1.0, order)
    A, B, C, D = siso_realisation("the Pade approximant", control.tf(num, den))
    return A / delay_s, B / delay_s, C, D


def _series(first, second):
    """(A, B, C, D) of ``second`` after ``first`` (SISO chains)."""
    A1, B1, C1, D1 = first
    A2, B2, C2, D2 = second
    A = np.block([[A1, np.zeros((A1.shape[0], A2.shape[0]))], [B2 @ C1, A2]])
    return A, np.vstack([B1, B2 @ D1]), np.hstack([D2 @ C1, C2]), D2 @ D1


_IDENTITY = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1)))


@dataclass(frozen=True)
class Hardware:
    """Actuators, sensors, delay and sampling around the train.

    Parameters
    ----------
    actuator_lag_hz : float, optional
        Corner frequency f_a of a first-order lag 1 / (1 + s / (2 pi f_a))
        from the commanded to the applied force of every actuator, Hz
        (1e-3 to 1e6).
    actuator : control.TransferFunction or control.StateSpace, optional
        Any stable, proper, continuous SISO system with DC gain 1 as every
        actuator's dynamics, instead of ``actuator_lag_hz``.
    sensor_lag_hz : float, optional
        Corner frequency of a first-order lag on every measured signal, Hz
        (1e-3 to 1e6), e.g. an anti-aliasing filter.
    sensor : control.TransferFunction or control.StateSpace, optional
        Any stable, proper SISO system with DC gain 1 as every sensor's
        dynamics, instead of ``sensor_lag_hz``.
    delay_s : float
        Pure delay of every command (computation and transport), s (0 to 1).
    sample_hz : float, optional
        Sample rate of a discrete-time controller, Hz (1 to 1e6): its
        commands are held (zero-order hold) and the measurements sampled.
        None (default): a continuous-time controller.
    saturation_n : float, optional
        Force at which the actuators saturate, N (> 0): the peak force is
        checked against it, and the fraction of time beyond it is reported
        (default three times the design's ``force_limit``).
    pade_order : int
        Order of the Pade approximant of the delay in a continuous-time loop
        (1 to 10, default 4); a sampled loop takes the delay exactly.

    Examples
    --------
    >>> from trainss import Hardware
    >>> h = Hardware(actuator_lag_hz=10.0, delay_s=1e-3, sample_hz=500.0)
    >>> h.sampled, h.dt
    (True, 0.002)
    """

    actuator_lag_hz: float | None = None
    actuator: Any = None
    sensor_lag_hz: float | None = None
    sensor: Any = None
    delay_s: float = 0.0
    sample_hz: float | None = None
    saturation_n: float | None = None
    pade_order: int = 4
    _chains: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        chains = []
        for kind in ("actuator", "sensor"):
            lag, given = getattr(self, f"{kind}_lag_hz"), getattr(self, kind)
            if lag is not None and given is not None:
                raise InputError(f"{kind}_lag_hz = {lag!r} and {kind} = {given!r}: give one of them")
            if lag is not None:
                object.__setattr__(self, f"{kind}_lag_hz", real_scalar(f"{kind}_lag_hz", lag, low=1e-3, high=1e6,
                                                                        unit="Hz"))
                chains.append(_lag(getattr(self, f"{kind}_lag_hz")))
            else:
                chains.append(_IDENTITY if given is None else siso_realisation(kind, given))
        object.__setattr__(self, "delay_s", real_scalar("delay_s", self.delay_s, low=0.0, high=1.0, unit="s"))
        if self.sample_hz is not None:
            object.__setattr__(self, "sample_hz", real_scalar("sample_hz", self.sample_hz, low=1.0, high=1e6,
                                                              unit="Hz"))
        if self.saturation_n is not None:
            object.__setattr__(self, "saturation_n", real_scalar("saturation_n", self.saturation_n, low=0.0,
                                                                 low_open=True, high=1e12, unit="N"))
        object.__setattr__(self, "pade_order", positive_int("pade_order", self.pade_order, maximum=_MAX_PADE))
        object.__setattr__(self, "_chains", tuple(chains))

    @property
    def sampled(self) -> bool:
        """True for a discrete-time controller."""
        return self.sample_hz is not None

    @property
    def dt(self) -> float | None:
        """The sample period 1 / sample_hz, s (None when continuous)."""
        return None if self.sample_hz is None else 1.0 / self.sample_hz

    @property
    def ideal(self) -> bool:
        """True without actuator or sensor dynamics, delay or sampling (the paper's idealisation)."""
        return (not self.sampled and self.delay_s == 0 and self._chains[0][0].size == 0
                and self._chains[1][0].size == 0)

    def _command_chain(self, delay_s: float):
        """SISO (A, B, C, D) from a command to the applied force: a Pade delay of ``delay_s``, then the actuator."""
        actuator = self._chains[0]
        if delay_s == 0:
            return actuator
        return _series(_pade(delay_s, self.pade_order), actuator)

    def _sensor_chain(self):
        """SISO (A, B, C, D) of every sensor."""
        return self._chains[1]

    def to_dict(self) -> dict:
        """JSON-ready summary.

        Examples
        --------
        >>> from trainss import Hardware
        >>> Hardware(actuator_lag_hz=10.0).to_dict()["actuator_lag_hz"]
        10.0
        """
        def describe(given):
            return None if given is None else " ".join(str(control.tf(given)).split())

        return {"actuator_lag_hz": self.actuator_lag_hz, "actuator": describe(self.actuator),
                "sensor_lag_hz": self.sensor_lag_hz, "sensor": describe(self.sensor),
                "delay_s": self.delay_s, "sample_hz": self.sample_hz, "saturation_n": self.saturation_n,
                "pade_order": self.pade_order}


@dataclass(frozen=True)
class LoopPlant:
    """The train with its hardware, continuous time.

    x' = A x + B_F F + B_u u, z = C_z x + D_zF F + D_zu u,
    y = C_y x + D_yF F + D_yu u: F the field's generalized forces, u the
    commands, z the performance signals (train outputs, then the applied
    forces ``f_front[j]``, ... named by `applied`), y the measurements after the sensors.
    """

    A: np.ndarray
    B_F: np.ndarray
    B_u: np.ndarray
    C_z: np.ndarray
    D_zF: np.ndarray
    D_zu: np.ndarray
    C_y: np.ndarray
    D_yF: np.ndarray
    D_yu: np.ndarray
    performance: tuple[str, ...]
    measurements: tuple[str, ...]
    forces: tuple[str, ...]
    commands: tuple[str, ...]

    MATRICES = ("A", "B_F", "B_u", "C_z", "D_zF", "D_zu", "C_y", "D_yF", "D_yu")

    def system(self, name: str = "train with hardware", U: float | None = None) -> control.StateSpace:
        """The plant as one `control.StateSpace` (inputs F then u; outputs z then y; z's measured signals
        only once, as measurements).

        Parameters
        ----------
        name : str
            System name.
        U : float, optional
            The speed, kept in ``params``.

        Returns
        -------
        control.StateSpace
        """
        # a performance signal that is also measured (a stroke) is given once, as the measurement
        kept = [i for i, z in enumerate(self.performance) if z not in self.measurements]
        B = np.hstack([self.B_F, self.B_u])
        C = np.vstack([self.C_z[kept], self.C_y])
        D = np.block([[self.D_zF[kept], self.D_zu[kept]], [self.D_yF, self.D_yu]])
        return control.ss(self.A, B, C, D, inputs=list(self.forces + self.commands),
                          outputs=[self.performance[i] for i in kept] + list(self.measurements), name=name,
                          params={} if U is None else {"U": float(U)})


def applied(command: str) -> str:
    """The name of the force an actuator applies for the command ``u_<end>[j]``: ``f_<end>[j]``."""
    return "f" + command[1:] if command.startswith("u") else f"f_{command}"


def loop_plant(train: control.StateSpace, forces: list[str], actuators: list[str], performance: list[str],
               measurements: list[str], hardware: Hardware, delay_s: float) -> LoopPlant:
    """The train (inputs ``forces`` then ``actuators``) with the actuators' and sensors' dynamics.

    ``performance`` names train outputs; the applied forces follow them.
    ``delay_s``: a delay of the commands realised by its Pade approximant (0: none).
    """
    A_t, B_t, C_t, D_t = (np.asarray(m, dtype=float) for m in (train.A, train.B, train.C, train.D))
    labels = list(train.output_labels)
    inputs = list(train.input_labels)
    F_cols, u_cols = [inputs.index(n) for n in forces], [inputs.index(n) for n in actuators]
    z_rows, y_rows = [labels.index(n) for n in performance], [labels.index(n) for n in measurements]
    n_u, n_y, n_t = len(actuators), len(measurements), A_t.shape[0]
    a_i, b_i, c_i, d_i = hardware._command_chain(delay_s)
    a_s, b_s, c_s, d_s = hardware._sensor_chain()
    eye_u, eye_y = np.eye(n_u), np.eye(n_y)
    A_in, B_in, C_in, D_in = (np.kron(eye_u, m) for m in (a_i, b_i, c_i, d_i))
    A_s, B_s, C_s, D_s = (np.kron(eye_y, m) for m in (a_s, b_s, c_s, d_s))
    n_in, n_s = A_in.shape[0], A_s.shape[0]
    B_tF, B_tu = B_t[:, F_cols], B_t[:, u_cols]
    C_m, D_mF, D_mu = C_t[y_rows], D_t[y_rows][:, F_cols], D_t[y_rows][:, u_cols]
    C_p, D_pF, D_pu = C_t[z_rows], D_t[z_rows][:, F_cols], D_t[z_rows][:, u_cols]
    zeros = np.zeros
    A = np.block([[A_t, B_tu @ C_in, zeros((n_t, n_s))],
                  [zeros((n_in, n_t)), A_in, zeros((n_in, n_s))],
                  [B_s @ C_m, B_s @ D_mu @ C_in, A_s]])
    B_F = np.vstack([B_tF, zeros((n_in, len(F_cols))), B_s @ D_mF])
    B_u = np.vstack([B_tu @ D_in, B_in, B_s @ D_mu @ D_in])
    C_z = np.vstack([np.hstack([C_p, D_pu @ C_in, zeros((len(z_rows), n_s))]),
                     np.hstack([zeros((n_u, n_t)), C_in, zeros((n_u, n_s))])])
    D_zF = np.vstack([D_pF, zeros((n_u, len(F_cols)))])
    D_zu = np.vstack([D_pu @ D_in, D_in])
    C_y = np.hstack([D_s @ C_m, D_s @ D_mu @ C_in, C_s])
    return LoopPlant(A=A, B_F=B_F, B_u=B_u, C_z=C_z, D_zF=D_zF, D_zu=D_zu, C_y=C_y, D_yF=D_s @ D_mF,
                     D_yu=D_s @ D_mu @ D_in, performance=tuple(performance) + tuple(applied(n) for n in actuators),
                     measurements=tuple(measurements), forces=tuple(forces), commands=tuple(actuators))


@dataclass(frozen=True)
class PlantPolynomial:
    """A `LoopPlant` as the quadratic polynomial in U it is: matrices c0 + U c1 + U^2 c2.

    Built from the plant at three speeds, and checked at a fourth to round-off
    (the train's matrices are quadratic in U, the hardware constant).
    """

    coefficients: dict  # matrix name -> (3, ...) array
    template: LoopPlant

    @classmethod
    def from_builder(cls, build: Callable[[float], LoopPlant], span: float) -> PlantPolynomial:
        """Interpolate ``build(U)`` at U = 0, span / 2 and span; check at 0.3 span."""
        nodes = np.array([0.0, 0.5 * span, span])
        plants = [build(float(U)) for U in nodes]
        vandermonde = np.vander(nodes, 3, increasing=True)
        inverse = np.linalg.inv(vandermonde)
        coefficients = {name: np.tensordot(inverse, np.stack([getattr(p, name) for p in plants]), axes=1)
                        for name in LoopPlant.MATRICES}
        polynomial = cls(coefficients=coefficients, template=plants[0])
        probe = 0.3 * span
        direct, evaluated = build(probe), polynomial(probe)
        for name in LoopPlant.MATRICES:
            a, b = getattr(direct, name), getattr(evaluated, name)
            scale = max(float(np.max(np.abs(a), initial=0.0)), 1e-300)
            if a.size and np.max(np.abs(a - b)) > _POLYNOMIAL_RTOL * scale:
                raise RunError(f"the plant's {name} is not quadratic in U (a fourth speed differs by "
                               f"{np.max(np.abs(a - b)) / scale:.1e} relative): the active suspension's plant "
                               "polynomial does not hold for this vehicle")
        return polynomial

    def __call__(self, U: float) -> LoopPlant:
        """The plant at speed U."""
        powers = np.array([1.0, U, U * U])
        values = {name: np.tensordot(powers, c, axes=1) for name, c in self.coefficients.items()}
        t = self.template
        return LoopPlant(**values, performance=t.performance, measurements=t.measurements, forces=t.forces,
                         commands=t.commands)

    def derivative_bound(self, name: str, U: float, delta: float) -> np.ndarray:
        """Entrywise bound on |X(U + t) - X(U)| for 0 <= t <= delta: delta |c1 + 2 U c2| + delta^2 |c2|."""
        c = self.coefficients[name]
        return delta * np.abs(c[1] + 2 * U * c[2]) + delta * delta * np.abs(c[2])


@dataclass(frozen=True)
class DiscretePlant:
    """The sampled plant with the delay taken exactly: xi = (x, u[k-1], ..., u[k-m]).

    xi[k+1] = Phi xi[k] + Gamma u[k], y[k] = C xi[k] + D u[k] (+ the field,
    which the analysis takes in continuous time).
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    stored: int  # number of past commands in the state


def _zoh(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """exp(A t) and int_0^t exp(A s) ds B, from one matrix exponential."""
    n, m = A.shape[0], B.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A * t, B * t
    E = scipy.linalg.expm(block)
    return E[:n, :n], E[:n, n:]


def delay_split(delay_s: float, dt: float) -> tuple[int, float]:
    """(d, tau') with delay = d dt + tau', 0 <= tau' < dt (a delay within 1e-12 dt of a multiple is one)."""
    whole = delay_s / dt
    d = int(math.floor(whole + 1e-12))
    return d, max(delay_s - d * dt, 0.0) if abs(whole - round(whole)) > 1e-12 else 0.0


def discretise(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt: float,
               delay_s: float) -> DiscretePlant:
    """Zero-order-hold discretisation of x' = A x + B u(t - delay), y = C x + D u(t - delay), exact.

    The command u[k] is applied over [k dt + delay, (k + 1) dt + delay); y[k]
    is sampled at k dt, so it sees the command applied then.
    """
    d, frac = delay_split(delay_s, dt)
    Phi, Gamma_new, Gamma_old = hold_integrals(A, B, dt, frac)
    return place(Phi, Gamma_new, Gamma_old, C, D, dt, d, frac)


def hold_integrals(A: np.ndarray, B: np.ndarray, dt: float, frac: float):
    """exp(A dt), and the hold integrals of the newer command (over the period's last dt - tau') and
    of the older one (over its first tau')."""
    Phi_late, Gamma_new = _zoh(A, B, dt - frac)
    if frac == 0:
        return Phi_late, Gamma_new, np.zeros_like(Gamma_new)
    Phi_early, Gamma_early = _zoh(A, B, frac)
    return Phi_late @ Phi_early, Gamma_new, Phi_late @ Gamma_early


def place(Phi: np.ndarray, Gamma_new: np.ndarray, Gamma_old: np.ndarray, C: np.ndarray, D: np.ndarray,
          dt: float, d: int, frac: float) -> DiscretePlant:
    """The sampled plant's matrices from the hold integrals (and the shift register of past commands)."""
    n, m = Gamma_new.shape
    stored = d + (1 if frac > 0 else 0)
    size = n + stored * m
    Phi_d = np.zeros((size, size))
    Gamma_d = np.zeros((size, m))
    Phi_d[:n, :n] = Phi
    C_d = np.zeros((C.shape[0], size))
    C_d[:, :n] = C
    D_d = np.zeros((C.shape[0], m))

    def stored_block(i: int) -> slice:  # u[k - i], i = 1..stored
        return slice(n + (i - 1) * m, n + i * m)

    # the newer command: u[k - d] (u[k] itself when d = 0)
    if d == 0:
        Gamma_d[:n] = Gamma_new
    else:
        Phi_d[:n, stored_block(d)] = Gamma_new
    if frac > 0:
        Phi_d[:n, stored_block(d + 1)] = Gamma_old
    # what acts at the sampling instant: the older command while tau' > 0, else the newer one
    if frac > 0:
        C_d[:, stored_block(d + 1)] = D
    elif d == 0:
        D_d = D.copy()
    else:
        C_d[:, stored_block(d)] = D
    if stored:
        Gamma_d[stored_block(1)] = np.eye(m)
        for i in range(2, stored + 1):
            Phi_d[stored_block(i), stored_block(i - 1)] = np.eye(m)
    return DiscretePlant(Phi=Phi_d, Gamma=Gamma_d, C=C_d, D=D_d, dt=dt, stored=stored)
