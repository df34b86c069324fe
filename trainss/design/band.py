"""The band of force speeds a damper design covers, around c_ph,min or the damped train's peak."""

from __future__ import annotations

import numpy as np

from .._arguments import check_params
from .._checks import one_of, positive_int, real_scalar
from .._limits import require_points
from ..forcing import TravellingForce
from ..parameters import BogieTrainParameters, TrainParameters
from ..waves import bands
from ._real_form import numpy_amplitudes

__all__ = ["BAND_CENTRES", "design_band"]

BAND_CENTRES = ("undamped", "damped")
"""Where `design_band` centres the band: c_ph,min without dampers, or the damped train's peak."""


def design_band(params: TrainParameters, band: float = 0.1, n_speeds: int = 11, *,
                around: str = "undamped", force: TravellingForce | None = None) -> np.ndarray:
    """Force speeds centre (1 - band) ... centre (1 + band), m/s.

    ``around="undamped"`` (default): the centre is c_ph,min, the least
    minimum phase velocity (waves toward the tail, `trainss.waves.bands`) of
    the car body's modes of the infinite train with these cars and flow but
    without mechanical dampers (every ``c_...`` damper field zero): the free
    waves the force resonates with, a centre that does not move with the
    dampers being designed. For the paper's car that is Mode 1's; for a bogie
    train the body's modes are those with at least half of their kinetic
    energy in the body (`Band.body_energy_fraction`: its sways and yaw, not the
    bogie frames' local modes, whose c_ph,min lie beyond 1000 m/s). A damped train's largest response can lie
    well away from it (Table 2, lambda_E = 50 m: 26.3 m/s against the band
    31.8-38.9 m/s); ``around="damped"`` centres the band on the speed of the
    largest car amplitude of ``params`` itself (with its dampers) under
    ``force`` (default lambda_E = 2 l_car), found on a grid of 2001 speeds
    from 0.2 to 2 c_ph,min.

    Parameters
    ----------
    params : TrainParameters
        The train (the paper's car or a `trainss.BogieTrainParameters`).
    band : float
        Relative half-width of the band, in (0, 1).
    n_speeds : int
        Number of equally spaced speeds (>= 2).
    around : {"undamped", "damped"}
        The band's centre (see above).
    force : TravellingForce, optional
        The force of ``"damped"`` (its wavelength and C_E).

    Returns
    -------
    ndarray, shape (n_speeds,)
        Force speeds, m/s, increasing.

    Examples
    --------
    >>> from trainss import TravellingForce, design_band, preset
    >>> speeds = design_band(preset("sakuma2008-table2"), n_speeds=3)
    >>> [round(float(v), 2) for v in speeds]
    [31.81, 35.35, 38.88]
    >>> damped = design_band(preset("sakuma2008-table2"), n_speeds=3, around="damped",
    ...                      force=TravellingForce(wavelength=50.0))
    >>> round(float(damped[1]), 1)
    26.3
    >>> [round(float(v), 2) for v in design_band(preset("hs-bogie", n_cars=4), n_speeds=3)]
    [35.09, 38.99, 42.88]
    """
    check_params(params)
    band = real_scalar("band", band, low=0.0, high=1.0, low_open=True, high_open=True)
    n_speeds = positive_int("n_speeds", n_speeds, 2)
    around = one_of("around", around, BAND_CENTRES)
    require_points("n_speeds", n_speeds)
    centre = min(b.cph_min_mps for b in bands(_undamped(params)).bands if b.body_energy_fraction >= 0.5)
    if around == "damped":
        force = TravellingForce(wavelength=2 * float(np.mean(params.per_car("car_length")))) \
            if force is None else force
        scan = centre * np.linspace(0.2, 2.0, 2001)
        centre = float(scan[np.argmax(numpy_amplitudes(params, force, scan, 0.0).max(axis=1))])
    return centre * np.linspace(1 - band, 1 + band, n_speeds)


def _undamped(params: TrainParameters) -> TrainParameters:
    """The train without mechanical dampers: every per-car and per-joint ``c_...`` field (and a bogie
    train's primary dampers) zero; the fluid's damping stays."""
    names = [name for name in params.PER_CAR_FIELDS + params.PER_JOINT_FIELDS if name.startswith("c_")]
    if isinstance(params, BogieTrainParameters):
        names += ["c_prim_lat", "c_prim_yaw"]
    return params.replace(**dict.fromkeys(names, 0.0))
