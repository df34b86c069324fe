"""Random ride response: every car's motion and comfort under independent random sources.

`ride_response` takes a train (the paper's car or a bogie train) and any set of
independent random sources, each driving one input group of `trainss.plant`
with a known cross-spectral matrix (`RandomSource`): the buffeting field
(`trainss.BuffetingForce`, through the ``"forces"`` inputs by
`trainss.force_csd`; `BuffetingSource`) and the track's alignment
(`trainss.TrackIrregularity`, through the ``"track"`` inputs). At each train
speed the plant's state matrix is diagonalised once, the frequency response
of the outputs to each source's spectral factor L (S = L L^H; rank one for a
frozen field) is summed over the modes at every frequency of a grid that
resolves every lightly damped mode, and the PSDs H L L^H H^H of independent
sources add. The result (`RideResponse`) gives, per source and combined, the
PSDs and RMS values of every car's lateral displacement, yaw and roll, its
secondary suspension strokes, and at the floor points the acceleration a
body-fixed accelerometer reads, its W_d-weighted RMS and Sperling's Wz
(`trainss.comfort`). docs/ride.md gives the formulas and the checks.

One module per job: `sources` (`RandomSource`, `BuffetingSource`), `results`
(`RideStatistics`, `RideResponse`), `analysis` (`ride_response`,
`system_psds`), and the private `_factor` (a CSD's spectral factor), `_grid`
(the modal frequency grid) and `_modal` (the output PSDs by the modal sum).
"""

from .analysis import GRID_DENSITY_RANGE as GRID_DENSITY_RANGE, RIDE_OUTPUTS, ride_response, system_psds
from .results import COMBINED, RideResponse, RideStatistics
from .sources import BuffetingSource, RandomSource

__all__ = ["RandomSource", "BuffetingSource", "RideStatistics", "RideResponse", "ride_response", "system_psds",
           "COMBINED", "RIDE_OUTPUTS"]
