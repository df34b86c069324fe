"""Damper design with CasADi: minimise the train's response near c_ph,min, or its ride comfort.

The decision variables are any subset of the support dampers ``c_f``, ``c_b``
and the coupler dampers ``c_eta``, ``c_theta`` (`DAMPERS`), either one value
for the whole train (``"uniform"``) or one per car or joint
(``"individual"``). On a bogie train (`trainss.BogieTrainParameters`,
`BOGIE_DAMPERS`) ``c_f``, ``c_b`` are the secondary lateral dampers of each
car's front and rear bogie, ``c_yaw_sec`` its secondary yaw dampers and
``c_eta``, ``c_theta`` the inter-car dampers; every objective reads the body's
coordinates from the train's layout (`trainss.model.coordinate_layout`). The
CasADi damping matrix comes from `trainss.model.assemble` with symbolic
overrides, so the equations exist once. Because CasADi has no complex type, the steady-state
response at each force frequency is the real solve

    [[K - w^2 M, -w C], [w C, K - w^2 M]] [q_r; q_i] = [f_r; f_i]

and |q|^2 = q_r^2 + q_i^2. The default objective is the largest amplitude of any
car over a band of force speeds, in epigraph form (minimise t subject to
amplitude^2 <= t for every car and speed). The alternative is the H2 norm from
the aerodynamic inputs to the displacements, from the Lyapunov equation
A P + P A^T + B B^T = 0 solved as one linear system (Kronecker form).

Constraints: bounds, a total damping budget and a stability margin
max Re(s) <= -sigma, the margin by cutting planes (`trainss.design._solve`):
a violating point is never returned as an optimum; when no start meets it,
`DesignError` (a `trainss.RunError`) carries every start's status.

Budget: the sum of every designed damper in N s/m, a rotational coupler damper
counting as c_theta / l*^2 (the translational damper at lever arm l*, the mean
half-length of the two cars it joins, that gives the same moment) and a
secondary yaw damper as c_yaw_sec / zeta^2 at each of its car's two bogies
(the secondary lateral damper at the pivot zeta = -/+ beta l* that gives the
body the same yaw damping; at a shared Jacobs bogie each element counts with
its share, 1/2).

Comfort: ``objective="comfort"`` minimises, in the same epigraph form, the
largest W_d-weighted RMS floor acceleration (m/s^2) of every car (or of one
``car``) at its floor points under random buffeting (`trainss.BuffetingForce`,
frozen field) over a range of *train* speeds. Each speed's mean square is the
quadrature of `trainss.comfort_quadrature` (the frequency grid of
`trainss.buffeting_response`), one real-form solve per node; the optimum is
checked against `buffeting_response` itself (the numpy path) and, where the two
differ, the nodes are rebuilt for the optimum's train and the NLP solved again.
On a bogie train the nodes are `trainss.ride_response`'s grid (`RideQuadrature`
in `_objectives`), the floor accelerometers read y'' + zeta alpha'' +
(h_f - h_cg) phi'' - g phi, and the sources are the buffeting field and,
given ``track=``, the track's alignment (a `trainss.TrackIrregularity`),
independent, so their mean squares add; the optimum is checked against
`ride_response` on its own grid. The stability margin is imposed at every
design speed.

The package, one job a module (everything public is re-exported here):

- `trainss.design.band`: the band of force speeds (`design_band`).
- `trainss.design.problem`: the decision vector, `DamperProblem` and
  `damper_problem`; its CasADi functions are built by the private
  `_objectives` (peak, H2, comfort) on the real form of `_real_form`.
- `trainss.design.results`: `design_dampers` (solved by the private `_solve`:
  starting points, IPOPT with cutting planes, the refined grid),
  `DamperDesign`, `verify_design` and `Verification`.
- `trainss.design.tradeoffs`: `pareto_front` (`ParetoFront`) and
  `damper_locus`.
"""

from ..errors import DesignError
from .band import BAND_CENTRES, design_band
from .problem import (
    BOGIE_DAMPERS,
    DAMPERS,
    LAYOUTS,
    OBJECTIVES,
    REFERENCE_DAMPING,
    TIES,
    DamperProblem,
    damper_problem,
    dampers_of,
)
from .results import DamperDesign, Verification, design_dampers, verify_design
from .tradeoffs import ParetoFront, damper_locus, pareto_front

__all__ = ["DAMPERS", "BOGIE_DAMPERS", "dampers_of", "LAYOUTS", "OBJECTIVES", "TIES", "BAND_CENTRES",
           "REFERENCE_DAMPING", "DesignError", "DamperProblem", "DamperDesign", "Verification", "ParetoFront",
           "damper_problem",
           "design_dampers", "verify_design", "pareto_front", "damper_locus", "design_band"]
