"""Assembly of the train's mass, damping and stiffness matrices.

One code path builds every matrix of the toolbox: the finite N-car train (SI or
dimensionless, dense or sparse, numpy or CasADi symbols) and the Bloch unit-cell
blocks of the infinite train. Each matrix is a sum of *pieces*, outer products
``coeff * a b^T`` of short index/coefficient vectors, one piece per physical
term (docs/model.md lists them with their status and the switch that turns each
off):

========================  ======================================================
group                     terms
========================  ======================================================
``inertia``               car mass and yaw inertia (always on)
``supports``              k_f, k_b, c_f, c_b at zeta = -/+ beta l* (always on)
``couplers``              k_eta, c_eta, k_theta, c_theta at the joints (always on)
``added_mass``            chi M0 in the lateral and yaw inertia
``coriolis``              the gyroscopic pair +-2 chi M0 U l*
``friction_damping``      (2 mu l/pi)(C_N u + c) and (2 mu l^3/3 pi)(C_N u + c)
``friction_stiffness``    -(2 mu l/pi)[(1 - gamma) C_T - C_N] u^2 (y-alpha)
``munk``                  -2 chi mu l u^2 (alpha-alpha)
``nose``, ``tail``        end-car momentum-flux corrections (1 - f_n), (1 - f_t)
``base_drag``             tail base drag C_b, ``form_drag``: nose drag C_D
========================  ======================================================

Aliases: ``fluid_damping`` = coriolis + friction_damping (Part 2 Fig. 7's "all
fluid damping"), ``aero_stiffness`` = friction_stiffness + munk, ``end_terms`` =
nose + tail + base_drag + form_drag, ``fluid`` = every fluid term.

Coordinates are interleaved, q = (y_1, alpha_1, ..., y_N, alpha_N): the matrices
are block-tridiagonal with 2 x 2 blocks.

A bogie train (`trainss.BogieTrainParameters`) goes through the same pieces:
its bodies add roll phi and rest on bogie frames (y_b, psi_b) through the
secondary suspension, the frames on kinematic wheelsets through the primary;
`coordinate_layout` gives its coordinates (interleaved per car, so the blocks
stay tridiagonal), `force_input` the aerodynamic forces at their height and
`track_input` the track under each wheelset (docs/model.md, The bogie vehicle).
"""

from __future__ import annotations

from .assembly import (
    assemble,
    force_input,
    track_input,
)
from .first_order_form import (
    first_order,
)
from .layout import (
    TERM_ALIASES,
    TERM_GROUPS,
    CoordinateLayout,
    coordinate_layout,
    coordinate_names,
    resolve_terms,
)
from .matrices import (
    BlochBlocks,
    TrainMatrices,
)
from .speed import (
    SpeedModel,
    bloch_blocks,
    speed_model,
)

__all__ = ["TERM_GROUPS", "TERM_ALIASES", "TrainMatrices", "BlochBlocks", "SpeedModel", "CoordinateLayout",
           "assemble", "bloch_blocks", "coordinate_layout", "coordinate_names", "first_order", "resolve_terms",
           "force_input", "speed_model", "track_input"]
