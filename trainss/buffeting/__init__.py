"""Random tunnel buffeting: a random travelling force and the train's response statistics.

Part 2 Section 3.1 replaces the tunnel's excitation by one travelling sinusoid
(coherent structures convected at V_E = 0.8 U with St = 0.1, C_E = 0.06). Here
the excitation is a stationary Gaussian field of lateral force per unit
length F(x, t), x from the head, convected toward the tail at
V_E = speed_ratio U, with one-sided PSD S(f) ((N/m)^2/Hz). One module per job:

- `trainss.buffeting.field`: `BuffetingForce`, the field. Default spectrum (our
  modelling choice) a log-normal band around f_E = St U / (2 a),
  S(f) = sigma^2 exp(-ln^2(f/f_E) / (2 s^2)) / (f s sqrt(2 pi)) with
  sigma^2 = F_E^2 / 2 and F_E = C_E rho_f a U^2 / 2, so that s -> 0 is exactly
  the paper's sinusoid; or a user table. Coherence ``"frozen"`` (the field is a
  function of t - x/V_E: each frequency is the paper's travelling force at
  lambda = V_E / f) or ``"corcos"`` (coherence exp(-2 pi f |dx| / (kappa V_E)));
  `default_positions`, the floor points.
- `trainss.buffeting.forces`: the generalized forces, with the exact phasors of
  Part 2 Eqs. 17 and 19 from `trainss.forcing`; `force_csd`, their
  cross-spectral matrix.
- `trainss.buffeting.grids`: the frequency grid that resolves every lightly
  damped mode (`MODAL_GRID_MAX_CARS`).
- `trainss.buffeting.spectra`: `buffeting_response`, PSD and RMS of every car's
  y, alpha, the coupler strokes, the floor displacement and acceleration at
  floor points, W_d-weighted RMS and Sperling's Wz, versus train speed
  (`BuffetingResponse`); `response_csd`, the cross-spectral matrix of the
  coordinates.
- `trainss.buffeting.timedomain`: `buffeting_forces` and `simulate_buffeting`,
  a seeded realisation of the frozen field (spectral representation by FFT) and
  the train's response to it by `trainss.solvers.integrate`
  (`BuffetingSimulation`).
- `trainss.buffeting.quadrature`: `comfort_quadrature`, fixed nodes and weights
  of the W_d-weighted mean squares, for damper design (`ComfortQuadrature`).

Any LTI system under the field (a closed loop, an observer) is `trainss.lti`'s.
docs/comfort.md gives every formula, the grid and the statistics.
"""

from .field import COHERENCES, BuffetingForce, default_positions
from .forces import force_csd
from .grids import MODAL_GRID_MAX_CARS
from .quadrature import ComfortQuadrature, comfort_quadrature
from .spectra import CORCOS_MAX_CARS, SMALL_YAW_RAD, BuffetingResponse, buffeting_response, response_csd
from .timedomain import BuffetingSimulation, buffeting_forces, simulate_buffeting

__all__ = ["BuffetingForce", "BuffetingResponse", "BuffetingSimulation", "COHERENCES",
           "buffeting_response", "force_csd", "response_csd", "buffeting_forces",
           "simulate_buffeting", "default_positions", "ComfortQuadrature", "comfort_quadrature", "MODAL_GRID_MAX_CARS",
           "CORCOS_MAX_CARS", "SMALL_YAW_RAD"]
