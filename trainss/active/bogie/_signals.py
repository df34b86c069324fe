"""The bogie train's actuated cars: the train check, the measured signals and their noise, the track's spectrum."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from ..._arguments import check_params
from ...errors import InputError
from ...parameters import BogieTrainParameters
from ...track import GERMAN_SPECTRA, TrackIrregularity

__all__ = ["BOGIE_METHODS", "ENDS", "MEASURED", "SKYHOOK_RANGE", "ROLL_OFF_HZ",
           "bogie_train", "measurement_names", "noise_density", "track_spectrum"]


BOGIE_METHODS = ("lqg", "skyhook")
ENDS = ("front", "rear")
MEASURED = (("ds", "secondary", "stroke"), ("v", "supports", "velocity"), ("a", "floor", "acceleration"))
SKYHOOK_RANGE = (1e2, 1e7)      # N s/m
ROLL_OFF_HZ = 20.0


def bogie_train(params: Any) -> BogieTrainParameters:
    """``params`` if it is a bogie train: a train at all first (`check_params`), then one on bogies."""
    check_params(params)
    if not isinstance(params, BogieTrainParameters):
        raise InputError(f"params is a {type(params).__name__}; the secondary actuators need a "
                         "BogieTrainParameters train (e.g. trainss.preset('hs-bogie'))")
    return params


# ---- the signals ----------------------------------------------------------------------------------
def measurement_names(cars: Iterable[int]) -> list[str]:
    """The measured signals of the actuated cars: secondary strokes, body velocities, floor accelerations."""
    return [f"{stem}_{end}[{j}]" for stem, _, _ in MEASURED for j in cars for end in ENDS]


def noise_density(cars: tuple[int, ...], noise: dict) -> np.ndarray:
    return np.array([noise[kind] for _, _, kind in MEASURED for _ in cars for _ in ENDS])


def track_spectrum(track: TrackIrregularity) -> tuple[float, float, float]:
    """(A, Omega_c, Omega_r) of a published spectrum (the design model's filter needs its rational form)."""
    spectrum = getattr(track, "spectrum", None)
    if spectrum not in GERMAN_SPECTRA:
        raise InputError(f"track = {track!r:.80}: the design model's shaping filter needs one of the published "
                         f"rational spectra {sorted(GERMAN_SPECTRA)}")
    return GERMAN_SPECTRA[spectrum]
