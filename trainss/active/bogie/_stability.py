"""Stability of a bogie loop over a range of speeds: a grid, the first crossing, a certificate between."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._critical import eigensystem, system_all_decaying
from ..._threads import one_blas_thread
from ...errors import InputError
from ...model import speed_model
from ...parameters import BogieTrainParameters
from ...statespace import plant
from ..certificate import certify
from ._signals import (
    measurement_names,
)

__all__ = ["StabilityCheck", "LoopMatrix", "stability_check"]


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
        family: Any = _LoopFamily(matrix, np.array(breaks, dtype=float), lo)  # duck-typed: a Schedule's members
        certificate = certify(family, lo, top)
    return StabilityCheck((lo, hi), speeds, abscissa, critical, certificate)
