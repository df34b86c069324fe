"""Where the actuators, sensors and comfort weights sit, the sensor noise and the design weights.

The vehicle enters the active suspension through the names of `trainss.plant`'s
signals only: the ``"actuators"`` input group, the ``"strokes"``, ``"supports"``,
``"floor"`` and ``"comfort"`` output groups. `Layout` holds those names for a
design; every other module of `trainss.active` asks it for them.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arguments import check_instance
from .._checks import car_list, real_scalar
from ..errors import InputError
from ..statespace import FLOOR_POINTS, PlantScale, input_names

__all__ = ["DEFAULT_SENSOR_NOISE"]

DEFAULT_SENSOR_NOISE = {"stroke": 1e-5, "velocity": 1e-4, "acceleration": 1e-3}
"""One-sided noise densities of the sensors: m, m/s and m/s^2 per sqrt(Hz)."""

DESIGN_SCALE = PlantScale(length=1e-3, angle=1e-3, force=1e3)  # mm, mrad, kN: gains near one for the solvers
WEIGHT_SPAN = 1e6  # each weight within this factor of its default: beyond, Q / R spans > 1e24 and the
# Riccati equations lose their digits

# the measured signals, by the stem of the plant output, and the noise entry of each
_MEASURED = (("d", "stroke"), ("v", "velocity"), ("a", "acceleration"))
_ENDS = ("front", "rear")


@dataclass(frozen=True)
class Layout:
    """Which cars carry actuators, sensors and comfort weights, and the sensor noise.

    Attributes
    ----------
    n_cars : int
        Number of cars of the train.
    actuators, sensors, comfort : tuple of int
        Cars with actuators (at both supports), with sensors, and whose floor
        accelerations are weighted.
    noise : dict
        One-sided noise densities of the sensors (`DEFAULT_SENSOR_NOISE`'s keys).
    """

    n_cars: int
    actuators: tuple[int, ...]
    sensors: tuple[int, ...]
    comfort: tuple[int, ...]
    noise: dict

    @property
    def forces(self) -> list[str]:
        """The field's inputs: the generalized forces of `trainss.plant`'s ``"forces"`` group."""
        return input_names(self.n_cars, "forces")

    @property
    def actuator_names(self) -> list[str]:
        """The actuator inputs (`trainss.plant`'s ``"actuators"`` group), N."""
        return input_names(self.n_cars, "actuators", actuators=self.actuators)

    @property
    def measurements(self) -> list[str]:
        """The measured signals: strokes, support velocities and floor accelerations at the supports."""
        return [f"{stem}_{end}[{j}]" for stem, _ in _MEASURED for j in self.sensors for end in _ENDS]

    @property
    def strokes(self) -> list[str]:
        """The strokes of the actuated supports (weighted and limited), m."""
        return [f"d_{end}[{j}]" for j in self.actuators for end in _ENDS]

    def accelerations(self, weighted: bool = False, cars: Iterable[int] | None = None) -> list[str]:
        """Floor accelerations (front, centre, rear) of the comfort cars, or of ``cars``."""
        prefix = "a_wd_" if weighted else "a_"
        return [f"{prefix}{p}[{j}]" for j in (self.comfort if cars is None else cars) for p in FLOOR_POINTS]

    def output_cars(self, comfort: bool) -> dict[str, list[int]]:
        """The cars of each train output group that the design model needs."""
        cars = {"strokes": sorted(set(self.sensors) | set(self.actuators)), "supports": list(self.sensors),
                "floor": sorted(set(self.sensors) | set(self.comfort))}
        if comfort:
            cars["comfort"] = list(self.comfort)
        return cars

    def noise_density(self) -> np.ndarray:
        """One-sided noise density of each measurement, SI units per sqrt(Hz)."""
        kinds = dict(_MEASURED)
        return np.array([self.noise[kinds[name.split("_")[0]]] for name in self.measurements])


@dataclass(frozen=True)
class Weights:
    """Bryson weights of the design (scaled units) and the pole-placement margin sigma (1/s)."""

    acceleration: float
    stroke: float
    force: float
    sigma: float


def cars(argument: str, value: Any, n_cars: int, default: tuple[int, ...]) -> tuple[int, ...]:
    """The cars an argument names (1..N), or the default."""
    return default if value is None else tuple(car_list(argument, value, n_cars))


def sensor_noise(value: Any) -> dict:
    """The noise densities: `DEFAULT_SENSOR_NOISE` updated by a dict, each within `WEIGHT_SPAN` of its default."""
    noise = dict(DEFAULT_SENSOR_NOISE)
    if value is None:
        return noise
    check_instance("sensor_noise", value, dict, f"keys {sorted(DEFAULT_SENSOR_NOISE)}")
    unknown = sorted(set(value) - set(DEFAULT_SENSOR_NOISE))
    if unknown:
        raise InputError(f"sensor_noise has unknown key(s) {unknown}; allowed keys: {sorted(DEFAULT_SENSOR_NOISE)}")
    for key, density in value.items():
        default = DEFAULT_SENSOR_NOISE[key]
        noise[key] = real_scalar(f"sensor_noise[{key!r}]", density, low=default / WEIGHT_SPAN,
                                 high=default * WEIGHT_SPAN)
    return noise


def weight(name: str, value: Any, default: float, unit: str) -> float:
    """A design weight, within `WEIGHT_SPAN` of its default."""
    return real_scalar(name, value, low=default / WEIGHT_SPAN, high=default * WEIGHT_SPAN, unit=unit)

