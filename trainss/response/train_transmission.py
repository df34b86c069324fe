"""The frequency response of every car to a harmonic force on the first (`transmission`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._arguments import check_params
from .._checks import car_index, real_points
from ..errors import InputError
from ..model import CoordinateLayout, assemble
from ..parameters import TrainParameters
from ..plots import plot_transmission
from ..solvers import harmonic_response

__all__ = ["Transmission", "transmission"]


# ---- transmission along the train ----------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Transmission:
    """Harmonic response of every car to a lateral force on one car.

    Attributes
    ----------
    omega : ndarray, shape (n_omega,)
        Angular frequencies, rad/s.
    response : ndarray, shape (n_omega, n), complex
        q_hat = (y_1, alpha_1, ..., y_N, alpha_N) per newton of Fy[car]
        (m/N and rad/N); a bogie train's coordinates in the order of its
        ``layout`` (its bodies' y, alpha, phi and its frames').
    car_length : float
        l_car, m.
    car : int
        The car the force acts on (1..N; 1, the head, by default).
    layout : CoordinateLayout or None
        The coordinates of a bogie train (`trainss.model.coordinate_layout`);
        None for the paper's car.

    Examples
    --------
    >>> from trainss import preset, transmission
    >>> t = transmission(preset("sakuma2008-table1-vacuum", n_cars=20, c_f=1e3, c_b=1e3), [4.4, 5.0])
    >>> bool(t.gain[0] > 1e3 * t.gain[1])  # 0.70 Hz is in Mode 1's band, 0.80 Hz is not
    True
    """

    omega: np.ndarray
    response: np.ndarray
    car_length: float
    car: int = 1
    layout: CoordinateLayout | None = None

    @property
    def n_cars(self) -> int:
        """Number of cars N."""
        return self.response.shape[1] // 2 if self.layout is None else self.layout.n_cars

    def _body(self, name: str) -> np.ndarray:
        """The responses of every body's ``name`` ("y" or "alpha"), shape (n_omega, N)."""
        if self.layout is None:
            start = 0 if name == "y" else 1
            return self.response[:, start::2]
        return self.response[:, getattr(self.layout, name)]

    @property
    def f_hz(self) -> np.ndarray:
        """omega/(2 pi), Hz."""
        return self.omega / (2 * math.pi)

    @property
    def gain(self) -> np.ndarray:
        """|y_N / Fy_car|, m/N: the last car's lateral response (a bogie car's at its centre of gravity)."""
        return np.abs(self._body("y")[:, -1])

    @property
    def phase(self) -> np.ndarray:
        """Phase of y_N / Fy_car, rad (unwrapped along omega)."""
        return np.unwrap(np.angle(self._body("y")[:, -1]))

    @property
    def car_amplitude(self) -> np.ndarray:
        """sqrt(|y_j|^2 + (l* |alpha_j|)^2) per car, m/N, shape (n_omega, N).

        The car body's y and alpha (a bogie car's at its centre of gravity).
        """
        y, alpha = self._body("y"), self._body("alpha")
        return np.sqrt(np.abs(y) ** 2 + (0.5 * self.car_length * np.abs(alpha)) ** 2)

    def decay_db_per_car(self, first: int, last: int) -> np.ndarray:
        """Mean decay of `car_amplitude` between two cars, dB per car.

        Parameters
        ----------
        first, last : int
            Car numbers 1..N, first < last.

        Returns
        -------
        ndarray, shape (n_omega,)

        Examples
        --------
        >>> from trainss import preset, transmission
        >>> t = transmission(preset("sakuma2008-table1-vacuum", n_cars=30), [5.0])
        >>> t.decay_db_per_car(5, 15).round(2)  # wavenumbers() gives 14.48 dB/car
        array([14.48])
        """
        first, last = car_index("first", first, self.n_cars), car_index("last", last, self.n_cars)
        if first >= last:
            raise InputError(f"cars ({first}, {last}) must satisfy first < last")
        amp = self.car_amplitude
        return 20 * np.log10(amp[:, first - 1] / amp[:, last - 1]) / (last - first)

    def plot(self, **kwargs: Any):
        """Bode-style plot of y_N/Fy_1 (`plots.plot_transmission`).

        Parameters
        ----------
        **kwargs
            Keyword arguments of `trainss.plots.plot_transmission` (``ax``,
            ``floor_db``); an unknown one is a ``TypeError``.

        Returns
        -------
        control.ControlPlot
            ``axes`` (2, 1): gain and phase.

        Examples
        --------
        >>> import matplotlib
        >>> matplotlib.use("Agg")
        >>> from trainss import preset, transmission
        >>> transmission(preset("sakuma2008-table1-vacuum", n_cars=3), [4.0, 5.0]).plot().axes.shape
        (2, 1)
        """
        return plot_transmission(self, **kwargs)


def transmission(params: TrainParameters, omega: ArrayLike, *, without: Iterable[str] | str = (),
                 car: int = 1) -> Transmission:
    """Response of a finite train to a harmonic force on one car.

    Solved through `trainss.solvers.harmonic_response`. Inside the pass bands
    of `trainss.waves.bands` the waves reach the other end; in the stop bands the response
    decays along the train at the rate of `trainss.waves.wavenumbers`.
    The force is the generalized force Fy[car] (`trainss.model.force_input`:
    on a bogie train at the aerodynamic height, so it also rolls the body).

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The finite train (``n_cars`` cars).
    omega : array_like
        Angular frequencies, rad/s.
    without : str or iterable of str
        Term groups to switch off (`trainss.model`).
    car : int
        The car (1..N) the unit lateral force Fy acts on (default 1, the head;
        N, the tail, for a load behind the train such as its wake).

    Returns
    -------
    Transmission

    Examples
    --------
    >>> from trainss import preset, transmission
    >>> t = transmission(preset("sakuma2008-table1-vacuum", n_cars=5), [0.0])
    >>> t.response.shape
    (1, 10)
    >>> t = transmission(preset("hs-bogie", n_cars=5), [0.0])  # 5 bodies and 10 frames
    >>> t.response.shape, t.car_amplitude.shape
    ((1, 35), (1, 5))
    """
    check_params(params)
    omega = real_points("omega", omega, unit="rad/s")
    car = car_index("car", car, params.n_cars)
    mats = assemble(params, without=without, sparse=True)
    force = np.zeros(2 * params.n_cars)
    force[2 * (car - 1)] = 1.0
    response = harmonic_response(mats, omega, force)
    return Transmission(omega=omega, response=np.asarray(response), car_length=float(params.per_car("car_length")[0]),
                        car=car, layout=mats.layout)
