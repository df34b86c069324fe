"""Train parameters in SI units, their validation and the dimensionless groups.

`TrainParameters` is a frozen dataclass: the paper's car, a rigid cylinder on
supports fixed to the track. `BogieTrainParameters` is its subclass for the
railway vehicle (a car body that yaws and rolls, on two bogie frames with
secondary and primary suspensions; docs/vehicles.md), so every function that
takes a train takes either. Per-car quantities (``car_length``, ``k_f``,
``k_b``, ``c_f``, ``c_b``, and the bogie vehicle's body masses, heights and
secondary yaw and roll elements) and per-joint quantities (``k_eta``,
``c_eta``, ``k_theta``, ``c_theta``, and the bogie vehicle's inter-car roll
elements) are either one number, uniform along the train, or a tuple with one
value per car (``n_cars`` values) or per joint (``n_cars - 1`` values); each
class lists them in its ``PER_CAR_FIELDS`` and ``PER_JOINT_FIELDS``.
"""

from __future__ import annotations

from .bogie import BOGIE_MODES, BogieTrainParameters
from .dimensionless import DimensionlessGroups
from .train import LARGEST_MAGNITUDE, PER_CAR_FIELDS, PER_JOINT_FIELDS, TrainParameters, UnknownParameterError

__all__ = ["TrainParameters", "BogieTrainParameters", "DimensionlessGroups", "UnknownParameterError",
           "PER_CAR_FIELDS", "PER_JOINT_FIELDS", "LARGEST_MAGNITUDE", "BOGIE_MODES"]
