"""The paper's train in SI units (`TrainParameters`): its fields, their ranges and units, their checks."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .._checks import outside
from .._limits import MAX_CARS, require_at_most
from ..errors import InputError, InputTypeError
from .dimensionless import DimensionlessGroups

__all__ = ["TrainParameters", "UnknownParameterError", "PER_CAR_FIELDS", "PER_JOINT_FIELDS", "LARGEST_MAGNITUDE"]


PER_CAR_FIELDS = ("car_length", "k_f", "k_b", "c_f", "c_b")
PER_JOINT_FIELDS = ("k_eta", "c_eta", "k_theta", "c_theta")

_INF = math.inf
LARGEST_MAGNITUDE = 1e30
"""Largest magnitude of a field (and smallest of a field that must be positive: its inverse).

Every product the model forms (masses, inertias, stiffnesses times speeds squared, their ratios)
then stays inside double precision; no train-like system comes near either end."""
_BIG, _SMALL = LARGEST_MAGNITUDE, 1 / LARGEST_MAGNITUDE

# (lower, upper, lower_open, upper_open, infinite_allowed) per float field.
_RANGES: dict[str, tuple[float, float, bool, bool, bool]] = {
    "car_length": (_SMALL, _BIG, False, False, False),
    "radius": (_SMALL, _BIG, False, False, False),
    "rho_car": (_SMALL, _BIG, False, False, False),
    "beta": (0.0, 1.0, False, False, False),
    "k_f": (0.0, _BIG, False, False, False),
    "k_b": (0.0, _BIG, False, False, False),
    "c_f": (0.0, _BIG, False, False, False),
    "c_b": (0.0, _BIG, False, False, False),
    "k_eta": (0.0, _BIG, False, False, False),
    "c_eta": (0.0, _BIG, False, False, False),
    "k_theta": (0.0, _BIG, False, False, False),
    "c_theta": (0.0, _BIG, False, False, False),
    "rho_f": (0.0, _BIG, False, False, False),
    "tunnel_radius_ratio": (1.0, _BIG, True, False, True),
    "C_N": (0.0, _BIG, False, False, False),
    "C_T": (0.0, _BIG, False, False, False),
    "C_D": (0.0, _BIG, False, False, False),
    "C_b": (0.0, _BIG, False, False, False),
    "f_n": (0.0, 1.0, False, False, False),
    "f_t": (0.0, 1.0, False, False, False),
    "gamma": (-_BIG, _BIG, False, False, False),
    "c_visc": (0.0, _BIG, False, False, False),
    "U": (0.0, _BIG, False, False, False),
    # the bogie vehicle (BogieTrainParameters); heights are above the rail top
    "body_mass": (_SMALL, _BIG, False, False, False),
    "body_yaw_inertia": (_SMALL, _BIG, False, False, False),
    "body_roll_inertia": (_SMALL, _BIG, False, False, False),
    "cg_height": (_SMALL, _BIG, False, False, False),
    "floor_height": (0.0, _BIG, False, False, False),
    "aero_height": (0.0, _BIG, False, False, False),
    "secondary_height": (0.0, _BIG, False, False, False),
    "secondary_damper_height": (0.0, _BIG, False, False, False),
    "air_spring_height": (0.0, _BIG, False, False, False),
    "k_yaw_sec": (0.0, _BIG, False, False, False),
    "c_yaw_sec": (0.0, _BIG, False, False, False),
    "k_roll_sec": (0.0, _BIG, False, False, False),
    "c_roll_sec": (0.0, _BIG, False, False, False),
    "bogie_mass": (_SMALL, _BIG, False, False, False),
    "bogie_yaw_inertia": (_SMALL, _BIG, False, False, False),
    "k_prim_lat": (0.0, _BIG, False, False, False),
    "c_prim_lat": (0.0, _BIG, False, False, False),
    "k_prim_yaw": (0.0, _BIG, False, False, False),
    "c_prim_yaw": (0.0, _BIG, False, False, False),
    "semi_wheelbase": (0.0, _BIG, False, False, False),
    "coupler_height": (0.0, _BIG, False, False, False),
    "k_roll_joint": (0.0, _BIG, False, False, False),
    "c_roll_joint": (0.0, _BIG, False, False, False),
    "actuator_height": (0.0, _BIG, False, False, False),
    "bump_stop_clearance": (_SMALL, _BIG, False, False, False),
    "gravity": (0.0, _BIG, False, False, False),
}

_UNITS = {
    "n_cars": "1", "car_length": "m", "radius": "m", "rho_car": "kg/m^3", "beta": "1",
    "k_f": "N/m", "k_b": "N/m", "c_f": "N s/m", "c_b": "N s/m",
    "k_eta": "N/m", "c_eta": "N s/m", "k_theta": "N m/rad", "c_theta": "N m s/rad",
    "rho_f": "kg/m^3", "tunnel_radius_ratio": "1", "C_N": "1", "C_T": "1", "C_D": "1",
    "C_b": "1", "f_n": "1", "f_t": "1", "gamma": "1", "c_visc": "1", "U": "m/s",
    "body_mass": "kg", "body_yaw_inertia": "kg m^2", "body_roll_inertia": "kg m^2", "cg_height": "m",
    "floor_height": "m", "aero_height": "m", "secondary_height": "m", "secondary_damper_height": "m",
    "air_spring_height": "m", "k_yaw_sec": "N m/rad", "c_yaw_sec": "N m s/rad", "k_roll_sec": "N m/rad",
    "c_roll_sec": "N m s/rad", "bogie_mass": "kg", "bogie_yaw_inertia": "kg m^2", "k_prim_lat": "N/m",
    "c_prim_lat": "N s/m", "k_prim_yaw": "N m/rad", "c_prim_yaw": "N m s/rad", "semi_wheelbase": "m",
    "coupler_height": "m", "k_roll_joint": "N m/rad", "c_roll_joint": "N m s/rad", "actuator_height": "m",
    "bump_stop_clearance": "m", "gravity": "m/s^2", "jacobs": "1", "bogies": "1", "roll": "1",
}


def _range_text(name: str) -> str:
    lo, hi, lo_open, hi_open, inf_ok = _RANGES[name]
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    text = f"{left}{lo:g}, {hi:g}{right}"
    if inf_ok:
        text += " (inf allowed)"
    return text


def _check_number(name: str, value: float, label: str | None = None) -> None:
    """Check ``value`` against field ``name``'s range; ``label`` names it in the message (name[i])."""
    lo, hi, lo_open, hi_open, inf_ok = _RANGES[name]
    label = label or name
    if math.isnan(value) or (math.isinf(value) and not inf_ok):
        raise InputError(f"{label} = {value!r} is not finite; allowed range {_range_text(name)}")
    if outside(value, lo, hi, lo_open, hi_open) and not (inf_ok and value == _INF):
        raise InputError(f"{label} = {value!r} is out of range; allowed range {_range_text(name)}")


def _check_option(name: str, value: Any, allowed: tuple[Any, ...]) -> None:
    """A field that is not a number: one of its allowed values (a bool field takes True or False only)."""
    if isinstance(allowed[0], bool):
        if not isinstance(value, (bool, np.bool_)):
            raise InputTypeError(f"{name} = {value!r} is not a bool; allowed values: True, False")
    elif value not in allowed or not isinstance(value, str):
        raise InputError(f"{name} = {value!r} is not one of the allowed values {list(allowed)}")


def _as_float(name: str, value: Any, label: str | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"{label or name} = {value!r} is not a number; allowed range {_range_text(name)}")
    return float(value)


def _reference_scale(name: str, value: Any, unit: str) -> float:
    allowed = f"allowed range [{_SMALL:g}, {_BIG:g}] {unit}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputTypeError(f"{name} = {value!r} is not a number; {allowed}")
    if not _SMALL <= value <= _BIG:
        raise InputError(f"{name} = {value!r} is out of range; {allowed}")
    return float(value)


class UnknownParameterError(InputTypeError):
    """A name that is not a `TrainParameters` field.

    Raised by `TrainParameters.replace`, `TrainParameters.from_dict` and
    `trainss.preset`. An unknown keyword is a ``TypeError`` (as Python's own
    calls raise) and bad input a ``ValueError``, so either catches it.

    Examples
    --------
    >>> from trainss import TrainParameters
    >>> TrainParameters().replace(speed=3.0)
    Traceback (most recent call last):
    ...
    trainss.parameters.train.UnknownParameterError: unknown parameter(s) ['speed']; valid fields: n_cars, ...
    """


def _refuse_unknown(cls: type[TrainParameters], names) -> None:
    unknown = set(names) - set(cls.field_names())
    if unknown:
        raise UnknownParameterError(f"unknown parameter(s) {sorted(unknown)}; valid fields: "
                                    f"{', '.join(cls.field_names())}")


@dataclass(frozen=True)
class TrainParameters:
    """Parameters of an N-car train in SI units.

    Every value is validated when the parameters are built, with a message
    naming the field, its value and its allowed range. No field exceeds
    `LARGEST_MAGNITUDE` (1e30) in magnitude, and a field that must be positive
    is at least 1e-30, so that the model's products stay inside double
    precision; ``n_cars`` is at most 1 000 000.

    Parameters
    ----------
    n_cars : int
        Number of cars N (>= 1).
    car_length : float or tuple of float
        Car length l_car = 2 l* in m (one value, or one per car).
    radius : float
        Car radius a in m.
    rho_car : float
        Car density in kg/m^3; the mass per unit length is rho_car*pi*a**2.
    beta : float
        Support half-spacing over the car half-length, in [0, 1]
        (0.72 bogie car, 1 articulated car).
    k_f, k_b : float or tuple of float
        Front (head side, zeta = -beta l*) and back support springs, N/m.
    c_f, c_b : float or tuple of float
        Front and back support dampers, N s/m.
    k_eta, c_eta : float or tuple of float
        Translational coupler spring (N/m) and damper (N s/m), per joint.
    k_theta, c_theta : float or tuple of float
        Rotational coupler spring (N m/rad) and damper (N m s/rad), per joint.
    rho_f : float
        Fluid density in kg/m^3 (0 is vacuum).
    tunnel_radius_ratio : float
        Tunnel radius over car radius R*/a (> 1; ``inf`` is open air).
    C_N, C_T : float
        Normal and tangential friction coefficients (on the diameter 2a).
    C_D, C_b : float
        Nose form-drag and tail base-drag coefficients.
    f_n, f_t : float
        Nose and tail shape factors in [0, 1] (1 = fully streamlined).
    gamma : float
        The pressure-gradient group (eps - 1)/r_h of Part 2 Eq. (1).
    c_visc : float
        The paper's dimensionless still-air damping c, on the reference scales
        k0 = k_b and m0 = rho_car*pi*a**2.
    U : float
        Train speed (speed of the air relative to the train) in m/s.

    Examples
    --------
    >>> from trainss import TrainParameters
    >>> p = TrainParameters(n_cars=3, k_theta=3.0e7)
    >>> p.replace(U=50.0).U
    50.0
    >>> round(p.car_mass, 1)
    37302.4
    """

    PER_CAR_FIELDS: ClassVar[tuple[str, ...]] = PER_CAR_FIELDS
    PER_JOINT_FIELDS: ClassVar[tuple[str, ...]] = PER_JOINT_FIELDS
    OPTION_FIELDS: ClassVar[dict[str, tuple[Any, ...]]] = {}
    """Fields that are not numbers, with their allowed values (none for the paper's car)."""

    n_cars: int = 5
    car_length: float | tuple[float, ...] = 25.0
    radius: float = 1.77
    rho_car: float = 151.6
    beta: float = 0.72
    k_f: float | tuple[float, ...] = 3.53e5
    k_b: float | tuple[float, ...] = 3.53e5
    c_f: float | tuple[float, ...] = 0.0
    c_b: float | tuple[float, ...] = 0.0
    k_eta: float | tuple[float, ...] = 9.8e3
    c_eta: float | tuple[float, ...] = 0.0
    k_theta: float | tuple[float, ...] = 0.0
    c_theta: float | tuple[float, ...] = 0.0
    rho_f: float = 0.0
    tunnel_radius_ratio: float = _INF
    C_N: float = 0.0
    C_T: float = 0.0
    C_D: float = 0.0
    C_b: float = 0.0
    f_n: float = 1.0
    f_t: float = 1.0
    gamma: float = 0.0
    c_visc: float = 0.0
    U: float = 0.0

    def __post_init__(self) -> None:
        n = self.n_cars
        allowed = f"allowed range: integers 1..{MAX_CARS}"
        if isinstance(n, bool) or not isinstance(n, (int, float, np.integer, np.floating)):
            raise InputTypeError(f"n_cars = {n!r} is not an integer; {allowed}")
        if not math.isfinite(float(n)) or float(n) != int(n) or int(n) < 1:
            raise InputError(f"n_cars = {n!r} is not an integer >= 1; {allowed}")
        require_at_most(int(n), MAX_CARS, f"n_cars = {n!r} is out of range; {allowed} (a longer train does not "
                        "fit any machine this code runs on)")
        object.__setattr__(self, "n_cars", int(n))
        for f in dataclasses.fields(self):
            name = f.name
            if name == "n_cars":
                continue
            value = getattr(self, name)
            if name in self.OPTION_FIELDS:
                _check_option(name, value, self.OPTION_FIELDS[name])
                continue
            if name in self.PER_CAR_FIELDS or name in self.PER_JOINT_FIELDS:
                count = self.n_cars if name in self.PER_CAR_FIELDS else self.n_cars - 1
                what = "car" if name in self.PER_CAR_FIELDS else "joint"
                if isinstance(value, (list, tuple, np.ndarray)):
                    items = value.ravel().tolist() if isinstance(value, np.ndarray) else list(value)
                    # each element by itself, so that the message names the one at fault
                    values = tuple(_as_float(name, v, f"{name}[{i}]") for i, v in enumerate(items))
                    if len(values) != count:
                        raise InputError(
                            f"{name} has {len(values)} values; expected one number or "
                            f"{count} values (one per {what})")
                    for i, v in enumerate(values):
                        _check_number(name, v, f"{name}[{i}]")
                    stored: float | tuple[float, ...] = values
                    if len(set(values)) == 1 and count > 0:
                        stored = values[0]
                    elif count == 0:
                        stored = 0.0
                    object.__setattr__(self, name, stored)
                    continue
            number = _as_float(name, value)
            _check_number(name, number)
            object.__setattr__(self, name, number)
        if self.c_visc > 0 and self.k_b == 0:
            raise InputError(f"c_visc = {self.c_visc!r} needs k_b > 0: c is referred to k0 = k_b")

    # ---- construction and serialisation -------------------------------------------------
    def replace(self, **changes: Any) -> TrainParameters:
        """Return a copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            New values of fields, by field name (SI units, as the fields'); a
            name that is not a field raises `UnknownParameterError` (a
            ``TypeError`` and a ``ValueError``).

        Returns
        -------
        TrainParameters

        Examples
        --------
        >>> from trainss import preset
        >>> preset("sakuma2008-table2").replace(n_cars=10).n_cars
        10
        """
        _refuse_unknown(type(self), changes)
        return dataclasses.replace(self, **changes)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of this class's fields, in declaration order.

        Examples
        --------
        >>> from trainss import BogieTrainParameters, TrainParameters
        >>> TrainParameters.field_names()[:3]
        ('n_cars', 'car_length', 'radius')
        >>> "body_mass" in BogieTrainParameters.field_names(), "body_mass" in TrainParameters.field_names()
        (True, False)
        """
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def unit(cls, name: str) -> str:
        """SI unit of a field (``"1"`` for dimensionless ones).

        Parameters
        ----------
        name : str
            A field name of this class (`field_names`); another name raises
            `UnknownParameterError`.

        Examples
        --------
        >>> from trainss import BogieTrainParameters, TrainParameters
        >>> TrainParameters.unit("k_theta"), TrainParameters.unit("beta")
        ('N m/rad', '1')
        >>> BogieTrainParameters.unit("body_roll_inertia")
        'kg m^2'
        """
        _refuse_unknown(cls, [name])
        return _UNITS[name]

    def to_dict(self) -> dict[str, Any]:
        """Fields as a plain dict (tuples for per-car/per-joint values).

        Examples
        --------
        >>> from trainss import TrainParameters
        >>> TrainParameters(n_cars=2).to_dict()["n_cars"]
        2
        """
        return {name: getattr(self, name) for name in self.field_names()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainParameters:
        """Build from a dict of fields; unknown keys are an error.

        Parameters
        ----------
        data : dict
            Field values by field name (SI); missing fields take the defaults, an
            unknown name raises `UnknownParameterError`.

        Examples
        --------
        >>> from trainss import TrainParameters
        >>> TrainParameters.from_dict({"n_cars": 2, "U": 30.0}).U
        30.0
        """
        _refuse_unknown(cls, data)
        return cls(**data)

    def to_toml(self, path: str | Path | None = None) -> str:
        """Write the parameters as TOML; return the text.

        Parameters
        ----------
        path : str or pathlib.Path, optional
            File to write (atomically, through a ``.partial`` file); None only
            returns the text.

        Examples
        --------
        >>> from trainss import TrainParameters
        >>> p = TrainParameters(tunnel_radius_ratio=2.24)
        >>> TrainParameters.from_toml(text=p.to_toml()) == p
        True
        """
        lines = []
        for name, value in self.to_dict().items():
            lines.append(f"{name} = {_toml_value(value)}")
        text = "\n".join(lines) + "\n"
        if path is not None:
            path = Path(path)
            tmp = path.with_name(path.name + ".partial")
            tmp.write_text(text)
            tmp.replace(path)
        return text

    @classmethod
    def from_toml(cls, path: str | Path | None = None, *, text: str | None = None,
                  base: TrainParameters | None = None,
                  other_tables: tuple[str, ...] = ()) -> TrainParameters:
        """Read parameters from a TOML file or text.

        The fields are top-level keys, or all in one ``[train]`` table; any
        other key or table is an error (a misspelt table is never ignored),
        except the tables named in ``other_tables``, which belong to other
        readers (e.g. ``[buffeting]``, read by ``trainss buffeting``).

        Parameters
        ----------
        path : str or path, optional
            The TOML file.
        text : str, optional
            TOML text instead of a file (give exactly one of the two).
        base : TrainParameters, optional
            Values of the fields the file does not give (default: the
            `TrainParameters` defaults).
        other_tables : tuple of str
            Names of tables left for other readers (each must be a table).

        Returns
        -------
        TrainParameters

        Examples
        --------
        >>> from trainss import TrainParameters, preset
        >>> p = TrainParameters.from_toml(text="U = 80.0\\n", base=preset("sakuma2008-table2"))
        >>> p.U, p.n_cars
        (80.0, 5)
        >>> TrainParameters.from_toml(text="[train]\\nU = 80.0\\n[trian]\\nn_cars = 3\\n")
        Traceback (most recent call last):
        ...
        trainss.errors.InputError: TOML in text has keys beside its [train] table: ['trian']; put every field in [train], or give them all at the top level
        """  # noqa: E501 - a doctest's output: the message is one line
        if (path is None) == (text is None):
            raise InputError("give exactly one of path and text")
        if base is not None and not isinstance(base, cls):
            raise InputTypeError(f"base = {base!r} is not a {cls.__name__}")
        if path is not None:
            if not isinstance(path, (str, Path)):
                raise InputTypeError(f"path = {path!r} is not a file name (str or pathlib.Path)")
            try:
                text = Path(path).read_text()
            except (OSError, UnicodeDecodeError) as exc:
                raise InputError(f"cannot read the TOML file {str(path)!r}: "
                                 f"{getattr(exc, 'strerror', None) or exc}") from None
        elif not isinstance(text, str):
            raise InputTypeError(f"text = {text!r} is not a str")
        where = str(path) if path is not None else "text"
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"invalid TOML in {where}: {exc}") from None
        except RecursionError:  # tomllib parses nested arrays and tables recursively
            raise InputError(f"TOML in {where} nests arrays or inline tables deeper than the parser can read "
                             "(Python's recursion limit); allowed: a table of fields, each a number or a "
                             "flat array of numbers") from None
        for name in other_tables:
            if name in data and not isinstance(data[name], dict):
                raise InputError(f"TOML in {where}: {name} = {data[name]!r} is not a table ([{name}])")
            data.pop(name, None)
        if "train" in data:
            others = sorted(set(data) - {"train"})
            if others:
                raise InputError(f"TOML in {where} has keys beside its [train] table: {others}; put every "
                                 "field in [train], or give them all at the top level")
            data = data["train"]
            if not isinstance(data, dict):
                raise InputError(f"TOML in {where}: train = {data!r} is not a table of fields")
        if base is None:
            return cls.from_dict(data)
        return base.replace(**data)

    # ---- derived quantities ---------------------------------------------------------------
    def per_car(self, name: str) -> np.ndarray:
        """Values of a per-car field as an array of length ``n_cars``.

        Parameters
        ----------
        name : str
            A per-car field (`PER_CAR_FIELDS`).

        Examples
        --------
        >>> from trainss import TrainParameters
        >>> TrainParameters(n_cars=3).per_car("k_b").tolist()
        [353000.0, 353000.0, 353000.0]
        """
        if name not in self.PER_CAR_FIELDS:
            raise InputError(f"{name!r} is not a per-car field; per-car fields: {self.PER_CAR_FIELDS}")
        return np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (self.n_cars,)).copy()

    def per_joint(self, name: str) -> np.ndarray:
        """Values of a per-joint field (``n_cars - 1`` values).

        Parameters
        ----------
        name : str
            A per-joint field (`PER_JOINT_FIELDS`).

        Examples
        --------
        >>> from trainss import TrainParameters
        >>> TrainParameters(n_cars=3, k_eta=(1e3, 2e3)).per_joint("k_eta").tolist()
        [1000.0, 2000.0]
        """
        if name not in self.PER_JOINT_FIELDS:
            raise InputError(f"{name!r} is not a per-joint field; per-joint fields: {self.PER_JOINT_FIELDS}")
        return np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (self.n_cars - 1,)).copy()

    @property
    def is_uniform(self) -> bool:
        """True when every car and joint has the same values (a periodic train)."""
        return all(not isinstance(getattr(self, n), tuple) for n in self.PER_CAR_FIELDS + self.PER_JOINT_FIELDS)

    @property
    def mass_per_length(self) -> float:
        """Structural mass per unit length m0 = rho_car*pi*a**2, kg/m."""
        return self.rho_car * math.pi * self.radius**2

    @property
    def fluid_mass_per_length(self) -> float:
        """Fluid mass per unit length M0 = rho_f*pi*a**2, kg/m."""
        return self.rho_f * math.pi * self.radius**2

    @property
    def car_mass(self) -> float:
        """Mass of one car (of the first car when lengths differ), kg."""
        return self.mass_per_length * float(self.per_car("car_length")[0])

    @property
    def confinement(self) -> float:
        """Confinement factor chi = (R*^2 + a^2)/(R*^2 - a^2); 1 in open air."""
        r = self.tunnel_radius_ratio
        return 1.0 if math.isinf(r) else (r * r + 1.0) / (r * r - 1.0)

    @property
    def train_length(self) -> float:
        """Total train length L_A, m."""
        return float(self.per_car("car_length").sum())

    def car_centres(self) -> np.ndarray:
        """Distance L_j from the head to each car's centre, m.

        Part 2 Eq. (11): L_j = sum of the lengths of the cars ahead + half its own.

        Examples
        --------
        >>> from trainss import TrainParameters
        >>> TrainParameters(n_cars=3).car_centres().tolist()
        [12.5, 37.5, 62.5]
        """
        lengths = self.per_car("car_length")
        return np.cumsum(lengths) - 0.5 * lengths

    def dimensionless(self, k0: float | None = None, m0: float | None = None) -> DimensionlessGroups:
        """The dimensionless groups for reference scales k0 and m0.

        Parameters
        ----------
        k0 : float, optional
            Reference stiffness in N/m; default ``k_b`` (Part 2, Section 3).
            Part 2 Section 2 uses 1.0e4 N/m.
        m0 : float, optional
            Reference mass per unit length in kg/m; default rho_car*pi*a**2.

        Examples
        --------
        >>> from trainss import preset
        >>> g = preset("sakuma2008-table2").dimensionless()
        >>> round(g.u, 3), round(float(g.l[0]), 4)
        (5.0, 7.0621)
        >>> round(preset("sakuma2008-table1-air").dimensionless(k0=1e4).velocity_scale, 4)
        3.4442
        """
        if k0 is None:
            k_b = self.per_car("k_b")
            if not np.all(k_b == k_b[0]) or k_b[0] <= 0:
                raise InputError(f"k0 must be given: the default k0 = k_b needs one positive k_b (k_b = {self.k_b!r})")
            k0 = float(k_b[0])
        if m0 is None:
            m0 = self.mass_per_length
        k0, m0 = _reference_scale("k0", k0, "N/m"), _reference_scale("m0", m0, "kg/m")
        a = self.radius
        omega0 = math.sqrt(k0 / (m0 * a))
        v0 = a * omega0
        c_scale = math.sqrt(k0 * m0 * a)
        if not all(0 < s < math.inf for s in (omega0, v0, c_scale)):
            raise InputError(f"k0 = {k0!r} N/m and m0 = {m0!r} kg/m give reference scales outside double "
                             f"precision (Omega0 = {omega0:g} 1/s, V0 = {v0:g} m/s); give scales of physical size")
        return DimensionlessGroups(
            k0=k0, m0=m0, a=a, time_scale=omega0, velocity_scale=v0,
            l=self.per_car("car_length") / (2 * a),
            mu=self.fluid_mass_per_length / m0,
            chi=self.confinement,
            u=self.U / v0,
            k_f=self.per_car("k_f") / k0, k_b=self.per_car("k_b") / k0,
            c_f=self.per_car("c_f") / c_scale, c_b=self.per_car("c_b") / c_scale,
            k_eta=self.per_joint("k_eta") / k0, c_eta=self.per_joint("c_eta") / c_scale,
            k_theta=self.per_joint("k_theta") / (k0 * a * a),
            c_theta=self.per_joint("c_theta") / (a * a * c_scale),
            C_N=self.C_N, C_T=self.C_T, gamma=self.gamma,
            c=self.still_air_velocity() / v0,
        )

    def still_air_velocity(self) -> float:
        """The still-air friction speed c*V0, m/s.

        ``c_visc`` is dimensionless on k0 = k_b, m0 = rho_car*pi*a**2, so the
        dimensional still-air friction per unit length is rho_f*a*c_visc*V0*dw/dt
        (it stands beside C_N*U in the friction damping).

        Examples
        --------
        >>> from trainss import preset
        >>> round(preset("sakuma2008-table2", c_visc=0.1).still_air_velocity(), 4)
        2.0463
        """
        if self.c_visc == 0:
            return 0.0
        k_b = float(self.per_car("k_b")[0])
        return self.c_visc * math.sqrt(k_b * self.radius / self.mass_per_length)


def _toml_value(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    return '"' + str(value).replace("\\", "\\\\").replace('"', '\\"') + '"'
