"""Critical speeds of the finite train: where it loses stability, found fast.

Private module, the supported internal API that `trainss.stability`,
`trainss.sweep`, `trainss.norms` and `trainss.active` share (its names carry no
underscore):

- the one instability tolerance of the train's spectra (`unstable_mask`,
  `unstable_count`; their mirror `decaying_mask`, `all_decaying`: asymptotic
  stability; `marginal_mask` and `stability_verdict` in words; `is_oscillatory`,
  flutter versus divergence) and the one dense
  eigen-solve (`eigensystem`), used by `onsets`, `first_onset`,
  `stability_map`, the loci and the continuation, and by the buffeting
  response; the stability of any LTI system (`system_decaying_mask`,
  `system_all_decaying`: a closed loop, a user's system, whose spectrum may
  span eleven decades), used by `norms`, `lti_response` and `active`;
- `Pencil`, the quadratic eigenvalue problem P(s, U) = s^2 M + s C(U) + K(U)
  of a speed model in mass-normalised coordinates, dense or banded;
- Newton's method on the crossing conditions (`refine_flutter`,
  `refine_divergence`) and on one eigenvalue (`refine_eigenvalue`), each a few
  bordered linear solves, and every divergence speed of an interval as the
  real roots of det K(U) (`divergence_speeds`);
- `scan_first_onset`, the scan of a speed grid from its lowest speed (with
  ``bisect=True`` the exhaustive scan-and-bisection, the reference route);
- `first_onset`, the first onset of one train continued from a neighbouring
  train's with a global check that no other branch crossed below it, and
  `first_onsets` along a sequence of trains (a stability map's columns);
- `losses`, every loss of stability on a grid (for `onsets`);
- `long_first_onset` (banded: shift-invert near predicted modes) and
  `first_loss`, the first loss of a train of any length.
"""

from __future__ import annotations

from .continuation import first_onset as first_onset, first_onsets as first_onsets
from .grid_losses import Loss as Loss, losses as losses
from .long_trains import (
    DENSE_ONSET_STATES as DENSE_ONSET_STATES,
    PREDICTOR_CARS as PREDICTOR_CARS,
    first_loss as first_loss,
    long_first_onset as long_first_onset,
)
from .onset_scan import (
    BISECTION_ATOL as BISECTION_ATOL,
    BISECTION_RTOL as BISECTION_RTOL,
    CHECK_HUMPS as CHECK_HUMPS,
    FirstOnset as FirstOnset,
    scan_first_onset as scan_first_onset,
)
from .pencil import (
    Crossing as Crossing,
    Pencil as Pencil,
    refine_divergence as refine_divergence,
    refine_eigenvalue as refine_eigenvalue,
    refine_flutter as refine_flutter,
)
from .stiffness_roots import (
    DENSE_CHECK_STATES as DENSE_CHECK_STATES,
    divergence_speeds as divergence_speeds,
    start_speed as start_speed,
)
from .tolerance import (
    INSTABILITY_RTOL as INSTABILITY_RTOL,
    SYSTEM_RTOL as SYSTEM_RTOL,
    ZERO_RTOL as ZERO_RTOL,
    all_decaying as all_decaying,
    decaying_mask as decaying_mask,
    eigensystem as eigensystem,
    eigenvalue_resolution as eigenvalue_resolution,
    is_oscillatory as is_oscillatory,
    marginal_mask as marginal_mask,
    resolution_warning as resolution_warning,
    spectral_scale as spectral_scale,
    stability_verdict as stability_verdict,
    system_all_decaying as system_all_decaying,
    system_decaying_mask as system_decaying_mask,
    unstable_count as unstable_count,
    unstable_mask as unstable_mask,
)
