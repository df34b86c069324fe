"""The train's response to the travelling force: steady state, time histories, resonance.

- `steady_state`: complex amplitudes from one batched harmonic solve
  (`trainss.solvers.harmonic_response`), per-car amplitude and phase, the phase
  lag between adjacent cars beside the force's l_car / lambda_E, and mode-shape
  snapshots (Part 2 Figs. 11d, 12d, 14, 16a).
- `simulate`: the response from rest, force on every car from t = 0 (Part 2)
  or on car j from t_j = L_j / U (``entry="tunnel"``), by the plant's matrix
  exponential (``"exact"``) or the paper's fixed-step RK4 (``"rk4"``).
- `resonance_sweep` and `resonance_speeds`: amplitude of one car versus V_E on
  a grid refined at the peaks, and the speeds at which the force's
  (omega_E, k_E) lies on a free-wave branch of the infinite train (Part 2
  Section 3.5, where they are called critical speeds; in trainss a critical
  speed is an onset of instability, `trainss.onsets`). `critical_speeds` and
  `CriticalSpeeds` are aliases of `resonance_speeds` and `ResonanceSpeeds`.
- `transmission`: the frequency response of every car to a harmonic lateral
  force on the first, beside the pass and stop bands of `trainss.waves`.

Phases follow q(t) = Re(q_hat exp(i omega_E t)): a car whose phase is smaller
lags. The force on car j has phase -k* L_j, so car j + 1 lags car j by
k* (L_{j+1} - L_j) = 2 pi l_car / lambda_E for equal cars.
"""

from __future__ import annotations

from .resonance import (
    CriticalSpeeds as CriticalSpeeds,
    ResonanceSpeeds,
    ResonanceSweep,
    critical_speeds as critical_speeds,
    resonance_speeds,
    resonance_sweep,
)
from .simulation import (
    BANDED_SIMULATION_CARS as BANDED_SIMULATION_CARS,
    PAPER_DIMENSIONLESS_STEP as PAPER_DIMENSIONLESS_STEP,
    SIMULATION_METHODS,
    paper_time_step,
    simulate,
)
from .steady import ModeShapes, SteadyState, steady_state
from .train_transmission import Transmission, transmission

__all__ = ["SteadyState", "ModeShapes", "ResonanceSweep", "ResonanceSpeeds", "steady_state",
           "simulate", "resonance_sweep", "resonance_speeds", "paper_time_step",
           "SIMULATION_METHODS", "Transmission", "transmission"]
