"""Free waves in the infinite train: dispersion, bands, decaying waves, loci.

The infinite train is periodic with one car per cell. With the Bloch form
q_j = Q exp(i(omega t - k j)) of the unit-cell blocks of `trainss.model.bloch_blocks`
(k: phase change per car, rad; omega in rad/s), free waves satisfy

    D(omega, k) Q = [-omega^2 M + i omega C + K_0 + K_- e^{ik} + K_+ e^{-ik}] Q = 0.

A wave with Re(omega) > 0 and k > 0 travels in +x, from the head toward the tail
(the direction in which the air flows relative to the train). Velocities use the
dimensional wavenumber kappa = k / l_car: c_ph = Re(omega)/kappa and
c_gp = d Re(omega)/d kappa, in m/s. Nothing here re-types the equations of
motion: every matrix comes from `bloch_blocks` (infinite train) or
`trainss.model.assemble` (finite train).

The unit cell is a car: the paper's (d = 2 coordinates y, alpha) or a bogie
car's body with its frames (`trainss.BogieTrainParameters`: d = 7, a body's y,
alpha, phi and two frames' y_b, psi_b; 5 with Jacobs bogies, a body and the
shared frame behind it; fewer with ``roll=False`` or ``bogies="fixed"``). The
cell has 2 d branches, two per mode (the wave travelling either way).

Branch order, shared by every result of this module: branches 2n - 2 and 2n - 1
are Mode n. Branches are followed continuously along k (or along the speed in
`wave_loci`) by the similarity of their eigenvectors (modal assurance
criterion). For the paper's car Mode 1 is translational and Mode 2 rotational
(yaw): a pair is Mode 1 when its lateral kinetic-energy fraction, averaged along
the curve (at the lowest speed for `wave_loci`), exceeds that of the other pair.
For any other cell each mode is named after the coordinates that hold most of its
kinetic energy (`COORDINATE_KINDS`: lateral, yaw, bogie lateral, bogie yaw), and
the modes are numbered by kind in that order, then by frequency (the forward
branch's Re(omega) averaged along the curve, or at the lowest speed).

Numerics: for the paper's car det D = 0 is a quartic in s = i omega, solved in
closed form for a batch of k at once; any other cell is solved as the
eigenvalues of its 2d x 2d first-order matrix, batched over k. The branches are
followed by eigenvector similarity, in the private module `trainss._branches`.
Part 2's Eq. (7) is the same quartic (a test compares them), and the
eigenvalue route gives the quartic's roots on the paper's car (a test).
"""

from __future__ import annotations

from .decaying_waves import NEPER_DB as NEPER_DB, Wavenumbers, wavenumbers
from .dispersion_relation import (
    BODY_COORDINATES as BODY_COORDINATES,
    BRANCH_KINDS as BRANCH_KINDS,
    BRANCH_MODES as BRANCH_MODES,
    COORDINATE_KINDS as COORDINATE_KINDS,
    MODE_KINDS as MODE_KINDS,
    Band,
    Bands,
    Dispersion,
    bands,
    dispersion,
)
from .speed_loci import (
    DIVERGENCE_FREQUENCY_FRACTION as DIVERGENCE_FREQUENCY_FRACTION,
    GROWTH_ROUND_OFF as GROWTH_ROUND_OFF,
    WaveLoci,
    WaveOnset,
    wave_loci,
)

__all__ = ["Dispersion", "dispersion", "Band", "Bands", "bands", "Wavenumbers", "wavenumbers",
           "WaveOnset", "WaveLoci", "wave_loci"]
