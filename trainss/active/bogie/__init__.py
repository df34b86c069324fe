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
and its two frames on kinematic wheelsets, no couplers), in mm, mrad and kN,
with

- the buffeting field's generalized forces on that car (``Fy``, ``Mz``) as
  `trainss.active.disturbance`'s band-pass noise (variance ~ U^4, centre ~ U),
  fitted to that car's forces in the whole train's field;
- the track: each bogie's alignment as the exact rational shaping filter of
  the published spectrum S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)
  (Omega^2 + Omega_c^2)) met at speed U, y_t = K / ((s + U Omega_r) (s + U
  Omega_c)) w with K^2 = pi A Omega_c^2 U^3 (one-sided temporal PSD 2 |H|^2 =
  (2 pi / U) S(2 pi f / U)), its states y_t and the slope dy_t/ds (so that
  the filter is linear in U) and psi_t = -dy_t/ds; the two wheelsets of a
  bogie see the same alignment and the two bogies independent ones (the
  design model neglects the wheelset delays and the neighbours; the check
  does not);
- the performance: the W_d-weighted floor accelerations (front, centre, rear)
  over ``acceleration_scale``, the secondary strokes over ``stroke_scale``
  and the commands over ``force_limit`` (Bryson).

LQG: LQR and Kalman filter on that model, the train's poles shifted by
``sigma``, at every schedule speed; between them the gains are interpolated
linearly in U and the observer's model is the design model at U (held below
the first and above the last). Interpolating the controller's matrices
instead left the 16-car loop unstable between most schedule speeds below
90 m/s. Skyhook: u = -c w_r / (s + w_r) v, the body's absolute velocity at
the actuator fed back with the gain c (N s/m) through a roll-off, c tuned
(`tune_skyhook_bogie`) on the whole train for the least worst-point W_d RMS
with the RMS force within the limit.

**Checks** use the true sources: the closed loop of the whole train (every
car, every wheelset) with the controller, driven by the buffeting field's
cross-spectra and the track's (every wheelset's delay, `trainss.TrackIrregularity`)
through `trainss.ride.system_psds` (the modal grid and modal sum of
`trainss.ride_response`), W_d by `trainss.comfort.weighted_rms_from_psd`, plus
the sensor noise's share by the closed loop's Lyapunov equation. Stability
over a speed range (`stability_check`): the loop's eigenvalues on a grid, the
first crossing bisected, and stability between the grid speeds proved below
it by `trainss.active.certificate` (the loop's matrix is a polynomial of
degree at most 3 in U between schedule speeds, `LoopMatrix`).

One module per job: `loop` (`bogie_loop`, the whole train with a controller)
and `design` (`design_active_bogie`, `BogieActiveDesign`), and the private
`_signals` (the train check, the measured signals, the track's spectrum),
`_design_model` (one car alone), `_lqg` (the LQG schedule), `_skyhook` (the
skyhook and its tuned gain), `_loop_rms` (RMS under the true sources and the
noise) and `_stability` (the stability check over a range of speeds).
"""

from ._loop_rms import LoopRMS as LoopRMS, loop_rms as loop_rms
from ._lqg import LQGSchedule as LQGSchedule, lqg_schedule as lqg_schedule
from ._signals import BOGIE_METHODS as BOGIE_METHODS, measurement_names as measurement_names
from ._skyhook import skyhook_controller as skyhook_controller, tune_skyhook_bogie as tune_skyhook_bogie
from ._stability import (
    LoopMatrix as LoopMatrix,
    StabilityCheck as StabilityCheck,
    stability_check as stability_check,
)
from .design import BogieActiveDesign, design_active_bogie
from .loop import bogie_loop

__all__ = ["BogieActiveDesign", "design_active_bogie", "bogie_loop"]
