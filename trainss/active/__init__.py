"""Active lateral suspension: speed-scheduled LQG, H-infinity and fixed-structure controllers.

One module per job (docs/active.md):

- `layout`: where actuators, sensors and comfort weights sit; noise; weights;
- `disturbance`: the band-pass design model of the buffeting field;
- `loops`: the realisable loop's hardware (actuator and sensor dynamics,
  delay, sampling) and the train with it, as a polynomial in U;
- `design_model`: the augmented design model, continuous or sampled;
- `lqg`, `hinf`, `tuning`: the syntheses (LQG; verified H-infinity
  gamma-bisection; skyhook gains tuned by IPOPT);
- `mixsyn`: mixed-sensitivity (S/KS/T) weights and their generalized plant;
- `reduction`: the controller's order cut by balanced truncation;
- `schedule`: the public gain schedule (`Schedule`);
- `statistics`: RMS, peaks and limits per speed under the field and noise;
- `robustness`: loop transfers, disk, classical and delay margins,
  parameter uncertainty;
- `certificate`: stability between speeds, proved;
- `simulation`: the scheduled loop of an accelerating train;
- `export`: `.mat` files and python-control objects;
- `design`: `design_active` and its result `ActiveDesign`;
- `bogie`: `design_active_bogie`, LQG and skyhook on a bogie train's secondary
  suspension, checked on the whole train under the true sources.
"""

from .bogie import BogieActiveDesign, design_active_bogie
from .design import METHODS, ActiveDesign, design_active
from .export import save_controller
from .layout import DEFAULT_SENSOR_NOISE
from .loops import Hardware
from .mixsyn import MixsynWeights
from .schedule import Schedule
from .simulation import simulate_schedule

__all__ = ["METHODS", "ActiveDesign", "design_active", "DEFAULT_SENSOR_NOISE", "Hardware", "MixsynWeights", "Schedule",
           "simulate_schedule", "save_controller", "BogieActiveDesign", "design_active_bogie"]
