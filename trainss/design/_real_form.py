"""The steady state in real arithmetic: the design's one amplitude formula, numpy and CasADi.

CasADi has no complex type, so the steady-state response at a force frequency
omega is the real solve

    [[K - omega^2 M, -omega C], [omega C, K - omega^2 M]] [q_r; q_i] = [f_r; f_i]

and a car's squared amplitude is |y|^2 + (yaw_weight |alpha|)^2 from
q_r^2 + q_i^2. The numpy route (`numpy_amplitudes`) takes the same formula on
the steady states of `trainss.steady_state`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..forcing import TravellingForce
from ..parameters import TrainParameters
from ..response import steady_state

LINEAR_SOLVER = "qr"
"""CasADi's linear solver of the real form (and of the H2 objective's Lyapunov equation)."""


def squared_amplitudes(q: Any, n: int, yaw_weight: float) -> Any:
    """|y_j|^2 + (yaw_weight |alpha_j|)^2 of every car from the real form q = (Re q_hat, Im q_hat).

    ``q`` has 2n rows (n = 2N coordinates), a CasADi column or a numpy array
    with one column per speed: the design's one amplitude formula.
    """
    return q[0:n:2] ** 2 + q[n::2] ** 2 + yaw_weight**2 * (q[1:n:2] ** 2 + q[n + 1::2] ** 2)


def real_form_rows(q_hat: np.ndarray) -> np.ndarray:
    """(Re q_hat, Im q_hat) stacked, one column per speed, from q_hat (n_speeds, n)."""
    return np.concatenate([q_hat.real, q_hat.imag], axis=1).T


def real_form(Z: Any, omega: float, C: Any) -> Any:
    """[[Z, -omega C], [omega C, Z]]: Z + i omega C in real arithmetic (CasADi has no complex type)."""
    import casadi as ca

    return ca.vertcat(ca.horzcat(Z, -omega * C), ca.horzcat(omega * C, Z))


def numpy_amplitudes(params: TrainParameters, force: TravellingForce, speeds: np.ndarray,
                     yaw_weight: float) -> np.ndarray:
    """Car amplitudes (n_speeds, N), m, of numpy steady states under ``force`` at ``speeds``."""
    q_hat = steady_state(params, force, speeds).q_hat
    return np.sqrt(squared_amplitudes(real_form_rows(q_hat), q_hat.shape[1], yaw_weight)).T
