"""The finite train as a `control.StateSpace` plant with named signals.

`plant` gives the analysis plant of the generalized forces (``inputs="forces"``)
and, for control design, actuators at the supports (on a bogie train: between
body and bogie frame), the travelling force's two spatial patterns and, for a
bogie train, the track under every wheelset as further input groups; the
outputs add the lateral velocity and stroke at the supports, the secondary
suspension's strokes and rates, the floor accelerations (as a body-fixed
accelerometer reads them) and their ISO 2631-1 W_d-weighted values.
`PlantScale` changes the units of the signals (e.g. mm and kN) so that the
numbers suit python-control's tolerances.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.signal

from ._arguments import check_instance, check_params
from ._checks import car_list, one_of, real_points, real_scalar
from .comfort import wd_weighting
from .errors import InputError, InputTypeError
from .forcing import TravellingForce, generalized_forces
from .model import (
    CoordinateLayout,
    SpeedModel,
    TrainMatrices,
    assemble,
    coordinate_layout,
    first_order,
    force_input,
    speed_model,
    track_input,
)
from .parameters import BogieTrainParameters, TrainParameters

__all__ = ["plant", "plants", "plant_from_matrices", "state_names", "input_names", "output_names",
           "PlantScale", "OUTPUT_GROUPS", "INPUT_GROUPS", "FLOOR_POINTS"]

OUTPUT_GROUPS = ("centre", "ends", "accelerations", "supports", "strokes", "floor", "comfort", "secondary",
                 "secondary_rates")
INPUT_GROUPS = ("forces", "actuators", "travelling_force", "track")
FLOOR_POINTS = ("front", "centre", "rear")
"""Floor points of the ``floor`` and ``comfort`` outputs: the front support (bogie pivot), zeta = 0, the rear one."""

# signal-name stems of each group, per car, in the plant's order
_OUTPUT_STEMS = {"centre": ("y", "alpha"), "ends": ("y_front", "y_rear"),
                 "accelerations": ("yddot", "alphaddot"), "supports": ("v_front", "v_rear"),
                 "strokes": ("d_front", "d_rear"), "floor": ("a_front", "a_centre", "a_rear"),
                 "comfort": ("a_wd_front", "a_wd_centre", "a_wd_rear"), "secondary": ("ds_front", "ds_rear"),
                 "secondary_rates": ("vs_front", "vs_rear")}
_ROLL_STEMS = {"centre": ("phi",), "accelerations": ("phiddot",)}
_ANGLE_STEMS = ("alpha", "alphaddot", "phi", "phiddot")


@dataclass(frozen=True)
class PlantScale:
    """Units of a scaled plant's signals, in SI units per plant unit.

    Parameters
    ----------
    length : float
        Metres per unit of every length signal: displacements, strokes,
        velocities and accelerations (outputs and states), and the track's
        ``y_t`` inputs. ``1e-3`` gives mm, mm/s and mm/s^2.
    angle : float
        Radians per unit of every yaw and roll signal (``alpha``,
        ``alphaddot``, ``phi``, ``phiddot``, the yaw, roll and bogie-yaw
        states, and the track's ``psi_t`` inputs). ``1e-3`` gives mrad.
    force : float
        Newtons per unit of every force input (``Fy``, ``u_front``,
        ``u_rear``); N m per unit of ``Mz`` and N/m per unit of ``w_cos``,
        ``w_sin``. ``1e3`` gives kN, kN m and kN/m.

    Examples
    --------
    >>> from trainss import PlantScale
    >>> PlantScale.from_value({"length": 1e-3, "force": 1e3})
    PlantScale(length=0.001, angle=1.0, force=1000.0)
    """

    length: float = 1.0
    angle: float = 1.0
    force: float = 1.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, real_scalar(f"scale {f.name}", getattr(self, f.name),
                                                         low=0.0, low_open=True))

    @classmethod
    def from_value(cls, scale: PlantScale | Mapping[str, float] | None) -> PlantScale:
        """A `PlantScale` from itself, a mapping of its fields or None.

        Parameters
        ----------
        scale : PlantScale, mapping or None
            ``None`` is SI (every factor 1).

        Returns
        -------
        PlantScale

        Examples
        --------
        >>> from trainss import PlantScale
        >>> PlantScale.from_value(None).is_si
        True
        """
        if scale is None:
            return cls()
        if isinstance(scale, cls):
            return scale
        if not isinstance(scale, Mapping):
            raise InputTypeError(f"scale = {scale!r} is not a PlantScale or a mapping of "
                            f"{[f.name for f in dataclasses.fields(cls)]}")
        allowed = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(scale) - set(allowed))
        if unknown:
            raise InputError(f"scale has unknown key(s) {unknown}; allowed keys: {allowed}")
        return cls(**scale)

    @property
    def is_si(self) -> bool:
        """True when every factor is 1."""
        return self.length == self.angle == self.force == 1.0

    def to_dict(self) -> dict:
        """Fields as a plain dict.

        Examples
        --------
        >>> from trainss import PlantScale
        >>> PlantScale(force=1e3).to_dict()["force"]
        1000.0
        """
        return dataclasses.asdict(self)


def _layout_of(train: int | TrainParameters) -> CoordinateLayout | int:
    """The layout of a train, or the number of cars of the paper's car given as an int."""
    if isinstance(train, TrainParameters):
        return coordinate_layout(train)
    return train


def _velocity_name(name: str) -> str:
    """y[1] -> ydot[1], psi_b[2] -> psidot_b[2]."""
    stem, _, rest = name.partition("[")
    base, _, suffix = stem.partition("_")
    return f"{base}dot{'_' + suffix if suffix else ''}[{rest}"


def state_names(n_cars: int | TrainParameters) -> list[str]:
    """State names: every coordinate, then its velocity.

    Parameters
    ----------
    n_cars : int or TrainParameters
        Number of cars N of the paper's car, or the train (a bogie train's
        states are those of `trainss.model.CoordinateLayout`: ``phi[j]``,
        ``y_b[i]``, ``psi_b[i]``, ...; velocities ``phidot[j]``,
        ``ydot_b[i]``, ``psidot_b[i]``).

    Returns
    -------
    list of str

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.statespace import state_names
    >>> state_names(1)
    ['y[1]', 'alpha[1]', 'ydot[1]', 'alphadot[1]']
    >>> state_names(BogieTrainParameters(n_cars=1))[7:10]
    ['ydot[1]', 'alphadot[1]', 'phidot[1]']
    """
    layout = _layout_of(n_cars)
    if isinstance(layout, CoordinateLayout):
        return list(layout.names) + [_velocity_name(name) for name in layout.names]
    cars = range(1, layout + 1)
    return ([f"{s}[{j}]" for j in cars for s in ("y", "alpha")]
            + [f"{s}[{j}]" for j in cars for s in ("ydot", "alphadot")])


def input_names(n_cars: int | TrainParameters, inputs: Iterable[str] | str = ("forces",), *,
                actuators: Iterable[int] | None = None) -> list[str]:
    """Input names of the chosen input groups, in the plant's order.

    Parameters
    ----------
    n_cars : int or TrainParameters
        Number of cars N of the paper's car, or the train (needed for the
        ``"track"`` group: one ``y_t[w]``, ``psi_t[w]`` per wheelset).
    inputs : str or iterable of str
        Input groups, see `plant`.
    actuators : iterable of int, optional
        Cars (1..N) with actuators (default every car).

    Returns
    -------
    list of str

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.statespace import input_names
    >>> input_names(2)
    ['Fy[1]', 'Mz[1]', 'Fy[2]', 'Mz[2]']
    >>> input_names(2, ("actuators", "travelling_force"), actuators=[2])
    ['u_front[2]', 'u_rear[2]', 'w_cos', 'w_sin']
    >>> input_names(BogieTrainParameters(n_cars=1), "track")[:4]
    ['y_t[1]', 'psi_t[1]', 'y_t[2]', 'psi_t[2]']
    """
    layout = _layout_of(n_cars)
    n = layout.n_cars if isinstance(layout, CoordinateLayout) else layout
    groups = _groups("inputs", inputs, INPUT_GROUPS)
    cars = car_list("actuators", actuators, n)
    names: list[str] = []
    for group in groups:
        if group == "forces":
            names += [f"{s}[{j}]" for j in range(1, n + 1) for s in ("Fy", "Mz")]
        elif group == "actuators":
            names += [f"{s}[{j}]" for j in cars for s in ("u_front", "u_rear")]
        elif group == "track":
            wheelsets = layout.n_wheelsets if isinstance(layout, CoordinateLayout) else 0
            if not wheelsets:
                raise InputError(_NO_TRACK)
            names += [f"{s}[{w}]" for w in range(1, wheelsets + 1) for s in ("y_t", "psi_t")]
        else:
            names += ["w_cos", "w_sin"]
    return names


_NO_TRACK = ("the 'track' inputs need wheelsets: a BogieTrainParameters train with bogies='free' (the paper's "
             "car and held bogie frames stand on a still track)")


def _stems(group: str, layout: CoordinateLayout | int) -> tuple[str, ...]:
    """The per-car signal stems of an output group (a body that rolls adds phi)."""
    rolls = isinstance(layout, CoordinateLayout) and layout.phi is not None
    return _OUTPUT_STEMS[group] + (_ROLL_STEMS.get(group, ()) if rolls else ())


def output_names(n_cars: int | TrainParameters, outputs: Iterable[str] | str = ("centre",), *,
                 cars: Iterable[int] | Mapping[str, Iterable[int]] | None = None) -> list[str]:
    """Signal names of the chosen output groups, in the plant's order.

    Parameters
    ----------
    n_cars : int or TrainParameters
        Number of cars N of the paper's car, or the train (a body that rolls
        adds ``phi[j]`` to ``"centre"`` and ``phiddot[j]`` to
        ``"accelerations"``).
    outputs : str or iterable of str
        Output groups, see `plant`.
    cars : iterable of int or mapping, optional
        Cars (1..N) whose outputs are given (default every car), or a mapping
        from output group to its cars (groups not named: every car).

    Returns
    -------
    list of str

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.statespace import output_names
    >>> output_names(1, ("centre", "ends"))
    ['y[1]', 'alpha[1]', 'y_front[1]', 'y_rear[1]']
    >>> output_names(2, ("strokes", "floor"), cars={"floor": [2]})
    ['d_front[1]', 'd_rear[1]', 'd_front[2]', 'd_rear[2]', 'a_front[2]', 'a_centre[2]', 'a_rear[2]']
    >>> output_names(BogieTrainParameters(n_cars=1), ("centre", "secondary"))
    ['y[1]', 'alpha[1]', 'phi[1]', 'ds_front[1]', 'ds_rear[1]']
    """
    layout = _layout_of(n_cars)
    n = layout.n_cars if isinstance(layout, CoordinateLayout) else layout
    groups = _groups("outputs", outputs, OUTPUT_GROUPS)
    chosen = _output_cars("cars", cars, groups, n)
    return [f"{s}[{j}]" for group in groups for j in chosen[group] for s in _stems(group, layout)]


def _output_cars(argument: str, value: Iterable[int] | Mapping[str, Iterable[int]] | None,
                 groups: list[str], n_cars: int) -> dict[str, list[int]]:
    """The cars of each output group, from one list for all or a mapping per group."""
    if not isinstance(value, Mapping):
        cars = car_list(argument, value, n_cars)
        return dict.fromkeys(groups, cars)
    unknown = sorted(set(value) - set(groups))
    if unknown:
        raise InputError(f"{argument} names group(s) {unknown} that are not among the outputs {groups}")
    return {group: car_list(f"{argument}[{group!r}]", value.get(group), n_cars) for group in groups}


def _groups(argument: str, value: Iterable[str] | str, allowed: tuple[str, ...]) -> list[str]:
    if not isinstance(value, str) and not hasattr(value, "__iter__"):
        raise InputTypeError(f"{argument} = {value!r} is not a group name or an iterable of them; "
                             f"choose from {allowed}")
    groups = [value] if isinstance(value, str) else list(value)
    if not groups:
        raise InputError(f"{argument} = {value!r} is empty; choose from {allowed}")
    for group in groups:
        one_of(argument, group, allowed)
    if len(set(groups)) != len(groups):
        raise InputError(f"{argument} = {groups!r} repeats a group; choose each of {allowed} at most once")
    return groups


def _point_rows(layout: CoordinateLayout, cars: list[int], zetas: Iterable[np.ndarray],
                height: float | None = None) -> np.ndarray:
    """Rows mapping q to the lateral displacement of body points, per car (1-based) and point.

    ``zetas`` gives each point's body coordinate per car (arrays of length N); ``height`` None
    is each body's centre of gravity (the paper's body line y_j + zeta alpha_j).
    """
    chosen = np.asarray(cars, dtype=int) - 1
    zetas = list(zetas)
    rows = np.zeros((len(cars), len(zetas), layout.ndof))
    for p, zeta in enumerate(zetas):
        rows[:, p] = layout.rows(layout.body_point(chosen, np.asarray(zeta)[chosen], height))
    return rows.reshape(-1, layout.ndof)


def _secondary_rows(layout: CoordinateLayout, cars: list[int], height: float | None) -> np.ndarray:
    """Rows of the secondary lateral elongation (body minus bogie frame) at the front and rear of each car."""
    chosen = np.asarray(cars, dtype=int) - 1
    rows = np.stack([layout.rows(layout.secondary(side, height))[chosen] for side in ("front", "rear")], axis=1)
    return rows.reshape(-1, layout.ndof)


def _track_at_pivots(layout: CoordinateLayout, cars: list[int]) -> np.ndarray:
    """Rows mapping the track inputs (y_t, psi_t per wheelset) to the alignment under each support's pivot.

    The mean of the bogie's two wheelsets' y_t: the track at the pivot, to within its
    curvature over the semi-wheelbase.
    """
    rows = np.zeros((len(cars), 2, 2 * layout.n_wheelsets))
    for i, j in enumerate(cars):
        for side, (_, bogie, _, _) in enumerate(layout.attachments()):
            wheelsets = np.flatnonzero(layout.wheelset_bogie == bogie[j - 1])
            rows[i, side, 2 * wheelsets] = 1.0 / wheelsets.size
    return rows.reshape(-1, 2 * layout.n_wheelsets)


def _travelling_patterns(params: TrainParameters, force) -> np.ndarray:
    """Generalized forces (2N, 2) of the patterns cos(k* x) and sin(k* x) per unit F_E."""
    if not isinstance(force, TravellingForce):
        raise InputTypeError(f"force = {force!r} is not a trainss.TravellingForce")
    wavelength = force.resolve(params).wavelength
    # the patterns depend on the wavelength and the cars only; a reference flow with
    # F_E > 0 divides F_E out even for a train in vacuum or at rest
    reference = params.replace(U=1.0, rho_f=1.0)
    unit = TravellingForce(wavelength=wavelength, speed=1.0, C_E=1.0)
    phasor = generalized_forces(reference, unit) / unit.amplitude(reference)
    # F_E cos(k x - w t) = F_E [cos(k x) cos(w t) + sin(k x) sin(w t)]: the sin pattern is
    # the phasor's value a quarter period later, Re(i phasor)
    patterns = np.column_stack([phasor.real, -phasor.imag])
    return patterns if not isinstance(params, BogieTrainParameters) else force_input(params) @ patterns


def _weighting_bank(count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal state space of ``count`` copies of ISO 2631-1 W_d."""
    weighting = wd_weighting()
    # one realization with or without slycot: scipy's companion form, diagonally balanced
    # (condition number of A 6e8 -> 4e3)
    A, B, C, D = scipy.signal.tf2ss(np.asarray(weighting.num[0][0], dtype=float),
                                    np.asarray(weighting.den[0][0], dtype=float))
    _, (balance, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Aw, Bw, Cw, Dw = A * balance[None, :] / balance[:, None], B / balance[:, None], C * balance[None, :], D
    eye = np.eye(count)
    return np.kron(eye, Aw), np.kron(eye, Bw), np.kron(eye, Cw), np.kron(eye, Dw)


def _check_scaled(units: PlantScale, si: tuple[np.ndarray, ...], scaled: tuple[np.ndarray, ...]) -> None:
    """Refuse units in which an entry of A, B, C or D overflows or a nonzero one underflows to 0."""
    for label, before, after in zip("ABCD", si, scaled):
        lost = ~np.isfinite(after) | ((after == 0) & (before != 0))
        if np.any(lost):
            decades = {f"{a} / {b}": math.log10(getattr(units, a)) - math.log10(getattr(units, b))
                       for a, b in (("force", "length"), ("force", "angle"), ("length", "angle"))}
            worst = max(decades.items(), key=lambda item: abs(item[1]))
            raise InputError(f"scale = {dataclasses.asdict(units)}: in these units the plant's {label} matrix has "
                             f"entries beyond double precision ({worst[0]} = 1e{worst[1]:+.0f}); allowed: units "
                             "whose ratios keep every entry between 1e-300 and 1e+300 (ratios within about "
                             "1e+-250 of one another)")


def plant_from_matrices(matrices: TrainMatrices, params: TrainParameters,
                        outputs: Iterable[str] | str = ("centre",), *,
                        inputs: Iterable[str] | str = ("forces",), actuators: Iterable[int] | None = None,
                        output_cars: Iterable[int] | Mapping[str, Iterable[int]] | None = None,
                        force: Any = None,
                        scale: PlantScale | Mapping[str, float] | None = None,
                        name: str | None = None) -> control.StateSpace:
    """The plant of already assembled matrices M, C(U), K(U).

    The building step of `plant` and `plants`: the same signals and options
    as `plant`, for matrices assembled at the speed ``params.U``.

    Parameters
    ----------
    matrices : TrainMatrices
        M, C and K at ``params.U`` in SI units (their ``B`` is not used).
    params : TrainParameters
        The train the matrices belong to (geometry, and the speed U).
    outputs : str or iterable of str
        Output groups, see `plant`.
    inputs : str or iterable of str
        Input groups, see `plant`.
    actuators : iterable of int, optional
        Cars with actuators, see `plant`.
    output_cars : iterable of int or mapping, optional
        Cars whose outputs are given, see `plant`.
    force : TravellingForce, optional
        The travelling force of the ``travelling_force`` inputs.
    scale : PlantScale or mapping, optional
        Signal units, see `plant`.
    name : str, optional
        System name (default ``"train"``).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import plant, preset
    >>> from trainss.model import assemble
    >>> from trainss.statespace import plant_from_matrices
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> bool(np.allclose(plant_from_matrices(assemble(p), p).A, plant(p).A))
    True
    """
    check_params(params)
    if name is not None and not isinstance(name, str):
        raise InputTypeError(f"name = {name!r} is not a str; allowed: a system name (str) or None")
    n = params.n_cars
    in_groups = _groups("inputs", inputs, INPUT_GROUPS)
    out_groups = _groups("outputs", outputs, OUTPUT_GROUPS)
    if actuators is not None and "actuators" not in in_groups:
        raise InputError(f"actuators = {actuators!r} needs the 'actuators' input group; inputs = {in_groups}")
    if (force is not None) != ("travelling_force" in in_groups):
        raise InputError("the 'travelling_force' inputs need force=TravellingForce(...), and force= needs "
                         f"them; inputs = {in_groups}, force = {force!r}")
    actuated = car_list("actuators", actuators, n)
    shown_by_group = _output_cars("output_cars", output_cars, out_groups, n)
    units = PlantScale.from_value(scale)
    layout = coordinate_layout(params)
    if "track" in in_groups and not layout.n_wheelsets:
        raise InputError(_NO_TRACK)
    ndof = layout.ndof
    bogie_train = isinstance(params, BogieTrainParameters)
    # heights of the signals; the paper's car has none (its coordinates do not roll)
    h_actuator: float | None = None
    h_spring: float | None = None
    h_floor: float | None = None
    gravity = 0.0
    if isinstance(params, BogieTrainParameters):
        h_actuator, h_spring, h_floor = params.actuator_height, params.secondary_height, params.floor_height
        if layout.phi is not None:
            gravity = params.gravity

    # generalized-force matrix G (ndof x inputs) of every input group; the track's is B_K
    # (its force is B_K u + B_C u', and the rate-free states take B_C below)
    columns, input_scale = [], []
    track = slice(0, 0)
    for group in in_groups:
        if group == "forces":
            columns.append(force_input(params))
            input_scale.append(np.full(2 * n, units.force))
        elif group == "actuators":
            # an actuator pushes the body at its support with the force it takes from the
            # frame: its generalized force is the elongation vector of the secondary element
            # at its height (power = force x elongation rate)
            columns.append(_secondary_rows(layout, actuated, h_actuator).T)
            input_scale.append(np.full(2 * len(actuated), units.force))
        elif group == "travelling_force":
            columns.append(_travelling_patterns(params, force))
            input_scale.append(np.full(2, units.force))
        else:
            assert isinstance(params, BogieTrainParameters)  # the only trains with wheelsets (checked above)
            B_K, B_C = track_input(params)
            at = sum(c.shape[1] for c in columns)
            track = slice(at, at + B_K.shape[1])
            columns.append(B_K)
            input_scale.append(np.tile([units.length, units.angle], layout.n_wheelsets))
    G = np.hstack(columns)
    rate_feed = np.zeros((ndof, G.shape[1]))
    # with the track, B_C rides along as extra columns of the first-order form: they give M^-1 B_C
    A, B = first_order(dataclasses.replace(matrices, B=np.hstack([G, B_C]) if "track" in in_groups else G))
    if "track" in in_groups:
        # rate-free states x = (q, q' - M^-1 B_C u): x1' = x2 + M^-1 B_C u and
        # x2' = -M^-1 K x1 - M^-1 C x2 + M^-1 (B_K - C M^-1 B_C) u, with no input rate
        inverse_B_C = B[ndof:, -2 * layout.n_wheelsets:]
        B = B[:, :-2 * layout.n_wheelsets]
        B[:ndof, track] = inverse_B_C
        B[ndof:, track] += A[ndof:, ndof:] @ inverse_B_C
        rate_feed[:, track] = inverse_B_C
    state_scale = np.concatenate([_coordinate_scale(layout, units)] * 2)

    rows_C, rows_D, output_scale, floor_rows = [], [], [], None
    for group in out_groups:
        shown = shown_by_group[group]
        shown_index = np.asarray(shown, dtype=int) - 1
        no_feed = np.zeros((len(shown) * len(_stems(group, layout)), B.shape[1]))
        if group in ("centre", "accelerations"):
            picks = [layout.y, layout.alpha] + ([layout.phi] if layout.phi is not None else [])
            point = np.eye(ndof)[np.stack([c[shown_index] for c in picks], axis=1).ravel()]
        elif group == "ends":
            half = params.per_car("car_length") / 2
            point = _point_rows(layout, shown, (-half, half))
        elif group == "supports":
            point = _point_rows(layout, shown, (layout.front_zeta, layout.rear_zeta), h_actuator)
        elif group == "strokes":
            point = _point_rows(layout, shown, (layout.front_zeta, layout.rear_zeta), h_spring)
        elif group == "secondary":
            point = _secondary_rows(layout, shown, h_spring)
        elif group == "secondary_rates":
            point = _secondary_rows(layout, shown, h_actuator)
        else:
            point = _point_rows(layout, shown, (layout.front_zeta, np.zeros(n), layout.rear_zeta), h_floor)
        if group in ("centre", "ends", "strokes", "secondary"):
            C_g, D_g = np.hstack([point, np.zeros_like(point)]), no_feed
            if group == "strokes" and "track" in in_groups:
                # the stroke is taken from the track under the pivot
                D_g = no_feed.copy()
                D_g[:, track] = -_track_at_pivots(layout, shown)
        elif group in ("supports", "secondary_rates"):
            # q' = x2 + M^-1 B_C u: the frames' velocities follow the track's rate at once
            C_g, D_g = np.hstack([np.zeros_like(point), point]), no_feed + point @ rate_feed
        else:
            # accelerations carry the direct term: a force moves the acceleration at once; a body's
            # acceleration has no feedthrough of the track's rate (its rows of M^-1 B_C vanish)
            assert not np.any(point @ rate_feed)
            C_g, D_g = point @ A[ndof:], point @ B[ndof:]
            if group in ("floor", "comfort") and gravity:
                # a body-fixed accelerometer reads the specific force: -g phi on a rolled body
                assert layout.phi is not None  # gravity is kept for a rolling body only
                rolled = np.zeros((point.shape[0], A.shape[0]))
                rolled[np.arange(point.shape[0]), np.repeat(layout.phi[shown_index], 3)] = -gravity
                C_g = C_g + rolled
            if group == "comfort":
                floor_rows = (C_g, D_g)
                # placeholders, both replaced with the weighting filters' rows below
                C_g, D_g = np.zeros((point.shape[0], 0)), np.zeros((point.shape[0], 0))
        rows_C.append(C_g)
        rows_D.append(D_g)
        output_scale += [units.angle if s in _ANGLE_STEMS else units.length for _ in shown
                         for s in _stems(group, layout)]

    states = state_names(params if bogie_train else n)
    if floor_rows is not None:
        # W_d filters driven by the floor accelerations, appended to the state
        count = floor_rows[0].shape[0]
        Aw, Bw, Cw, Dw = _weighting_bank(count)
        order = Aw.shape[0] // count
        A = np.block([[A, np.zeros((A.shape[0], Aw.shape[0]))], [Bw @ floor_rows[0], Aw]])
        B = np.vstack([B, Bw @ floor_rows[1]])
        points = [f"wd_{point}[{j}]" for j in shown_by_group["comfort"] for point in FLOOR_POINTS]
        states = states + [f"{p}.x{i}" for p in points for i in range(order)]
        state_scale = np.concatenate([state_scale, np.full(Aw.shape[0], units.length)])
        for i, group in enumerate(out_groups):
            if group == "comfort":
                rows_C[i] = np.hstack([Dw @ floor_rows[0], Cw])
                rows_D[i] = Dw @ floor_rows[1]
            else:
                rows_C[i] = np.hstack([rows_C[i], np.zeros((rows_C[i].shape[0], Aw.shape[0]))])
    C = np.vstack(rows_C)
    D = np.vstack(rows_D)
    if not units.is_si:
        # x = T x_s, u = S_u u_s, y = S_y y_s
        T, Su, Sy = state_scale, np.concatenate(input_scale), np.asarray(output_scale)
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            scaled = (A * T[None, :] / T[:, None], B * Su[None, :] / T[:, None], C * T[None, :] / Sy[:, None],
                      D * Su[None, :] / Sy[:, None])
        _check_scaled(units, (A, B, C, D), scaled)
        A, B, C, D = scaled
    train = params if bogie_train else n
    return control.ss(A, B, C, D, states=states,
                      inputs=input_names(train, in_groups, actuators=actuated if "actuators" in in_groups else None),
                      outputs=output_names(train, out_groups, cars=shown_by_group), name=name or "train",
                      params={"U": float(params.U), "train": params, "scale": units,
                              "actuators": tuple(actuated) if "actuators" in in_groups else (),
                              "travelling_force": force})


def _coordinate_scale(layout: CoordinateLayout, units: PlantScale) -> np.ndarray:
    """Plant units of each coordinate: lengths for y and y_b, angles for alpha, phi and psi_b."""
    scale = np.full(layout.ndof, units.length)
    for angles in (layout.alpha, layout.phi, layout.bogie_psi):
        if angles is not None:
            scale[angles] = units.angle
    return scale


def plant(params: TrainParameters | SpeedModel, outputs: Iterable[str] | str = ("centre",), *,
          U: float | None = None, inputs: Iterable[str] | str = ("forces",),
          actuators: Iterable[int] | None = None,
          output_cars: Iterable[int] | Mapping[str, Iterable[int]] | None = None, force: Any = None,
          scale: PlantScale | Mapping[str, float] | None = None,
          without: Iterable[str] | str = (), name: str | None = None) -> control.StateSpace:
    """The N-car train as a `control.StateSpace` in SI units.

    For the paper's car (`trainss.TrainParameters`) the supports are fixed to
    the track; for a bogie train (`trainss.BogieTrainParameters`) the
    supports are the secondary suspension on bogie frames, the body rolls,
    and the signals below are taken at the heights the docstring of each
    group gives (docs/model.md, The bogie vehicle). Roll phi is positive when
    the roof moves toward +y.

    Parameters
    ----------
    params : TrainParameters, BogieTrainParameters or SpeedModel
        The train, at its speed ``params.U`` (or ``U``), or its speed
        polynomial (`trainss.speed_model`, whose term groups it keeps).
    outputs : str or iterable of str
        Output groups, per car j (in this order within each group):

        - ``"centre"``: ``y[j]`` (m) and ``alpha[j]`` (rad) at the car's centre
          (a bogie train adds the roll ``phi[j]``, rad);
        - ``"ends"``: ``y_front[j]``, ``y_rear[j]``, lateral displacement of
          the car's ends zeta = -/+ l* (at the centre of gravity's height), m;
        - ``"accelerations"``: ``yddot[j]`` (m/s^2), ``alphaddot[j]``
          (rad/s^2) (and ``phiddot[j]``, rad/s^2);
        - ``"supports"``: ``v_front[j]``, ``v_rear[j]``, lateral body velocity
          at the supports zeta = -/+ beta l*, m/s (a bogie train: the
          absolute velocity at the actuator height, the skyhook's signal; at
          a Jacobs bogie, the body end);
        - ``"strokes"``: ``d_front[j]``, ``d_rear[j]``, lateral body
          displacement at the supports (the suspension stroke), m; for a
          bogie train, at the air-spring height and relative to the track
          under the pivot (the mean of its two wheelsets' ``y_t``), i.e. the
          secondary and primary strokes together;
        - ``"floor"``: ``a_front[j]``, ``a_centre[j]``, ``a_rear[j]``, lateral
          floor acceleration at zeta = -beta l*, 0, +beta l*, m/s^2 (with the
          direct term of the inputs). On a bogie train it is what a
          body-fixed accelerometer at the floor height h_f reads:
          y'' + zeta alpha'' + (h_f - h_cg) phi'' - g phi;
        - ``"comfort"``: ``a_wd_front[j]``, ``a_wd_centre[j]``,
          ``a_wd_rear[j]``, the floor accelerations through the ISO 2631-1 /
          EN 12299 W_d weighting (`trainss.wd_weighting`), m/s^2. Each adds
          the weighting's states ``wd_front[j].x0``, ... after the train's;
        - ``"secondary"``: ``ds_front[j]``, ``ds_rear[j]``, the secondary
          lateral stroke, body minus bogie frame at the air-spring height, m
          (compare with ``bump_stop_clearance``); for the paper's car the
          body at the supports;
        - ``"secondary_rates"``: ``vs_front[j]``, ``vs_rear[j]``, the rate of
          the secondary lateral elongation at the actuator height, m/s (an
          actuator's force times it is the actuator's power).
    U : float, optional
        Train speed, m/s (>= 0): required for a `SpeedModel`; for a
        `TrainParameters` the default is its ``U``.
    inputs : str or iterable of str
        Input groups:

        - ``"forces"``: ``Fy[j]`` (N) and ``Mz[j]`` (N m), the generalized
          forces conjugate to y_j and alpha_j (a bogie train's Fy acts at the
          aerodynamic height h_a, so it also rolls the body; see
          `trainss.model.force_input`);
        - ``"actuators"``: ``u_front[j]``, ``u_rear[j]`` (N), lateral forces
          of actuators at zeta = -/+ beta l* pushing the body toward +y. On the
          paper's car the support is fixed to the track, so the reaction is
          not represented; on a bogie train the actuator sits between body
          (at the actuator height) and bogie frame and the frame takes the
          reaction (with ``bogies="fixed"`` the held frame);
        - ``"travelling_force"``: ``w_cos``, ``w_sin`` (N/m), the force per
          unit length w_cos(t) cos(k* x) + w_sin(t) sin(k* x) of the
          wavelength 2 pi / k* of ``force`` (x from the head). The paper's
          travelling force is w_cos = F_E cos(omega_E t),
          w_sin = F_E sin(omega_E t); any time signal or random process can
          drive them;
        - ``"track"`` (bogie trains with ``bogies="free"``): ``y_t[w]`` (m)
          and ``psi_t[w]`` (rad), the track's lateral alignment and direction
          under wheelset w (numbered from the head, two per bogie); a frozen
          irregularity eta(s) met at speed U gives y_t[w](t) = eta(U t - x_w)
          and psi_t[w] = -y_t[w]'/U. The states are then (q, q' - M^-1 B_C u)
          (`trainss.model.track_input`), so no input rate is needed: the
          velocity states of the bogie frames are offset by M^-1 B_C u (the
          body's are not), and the velocity outputs carry that feedthrough.
    actuators : iterable of int, optional
        Cars (1..N) that carry actuators (default every car); needs the
        ``"actuators"`` group.
    output_cars : iterable of int or mapping, optional
        Cars (1..N) whose outputs are given (default every car), or a mapping
        from output group to its cars, e.g. ``{"comfort": [5]}`` (groups not
        named: every car).
    force : TravellingForce, optional
        The force whose wavelength the ``"travelling_force"`` inputs have
        (resolved against the train at ``U``; only its wavelength is used).
        Required by that group and allowed only with it.
    scale : PlantScale or mapping, optional
        Signal units, e.g. ``{"length": 1e-3, "force": 1e3}`` for outputs and
        states in mm (mm/s, mm/s^2) and inputs in kN (kN m, kN/m); the track
        inputs ``y_t`` take the length unit and ``psi_t`` the angle unit. The
        poles do not change; the gains become S_y^-1 G S_u. Default SI.
    without : iterable of str
        Term groups to switch off (see `trainss.model`); a `SpeedModel` has
        its own, so it takes none.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace
        States: the coordinates (``y[j], alpha[j]``; a bogie train's
        `trainss.model.CoordinateLayout` adds ``phi[j]``, ``y_b[i]``,
        ``psi_b[i]``), then their velocities (``ydot[j]``, ``alphadot[j]``,
        ``phidot[j]``, ``ydot_b[i]``, ``psidot_b[i]``), then any W_d states.
        ``sys.params`` holds ``U`` (m/s), ``train`` (the parameters),
        ``scale`` (a `PlantScale`), ``actuators`` and ``travelling_force``;
        python-control 0.10.2 keeps them through `control.interconnect`, not
        through `control.feedback`, series or indexing.

    See Also
    --------
    plants : one plant per speed.

    Examples
    --------
    >>> import control
    >>> from trainss import BogieTrainParameters, plant, preset, speed_model
    >>> sys = plant(preset("sakuma2008-table2"))
    >>> sys.ninputs, sys.noutputs, sys.nstates
    (10, 10, 20)
    >>> siso = sys['y[3]', 'Fy[3]']
    >>> bool(abs(control.dcgain(siso)) > 0)
    True
    >>> design = plant(preset("sakuma2008-table2"), ("supports", "floor"), inputs="actuators",
    ...                actuators=[5], scale={"length": 1e-3, "force": 1e3})
    >>> design.input_labels, design.params["U"]
    (['u_front[5]', 'u_rear[5]'], 102.3)
    >>> plant(speed_model(preset("sakuma2008-table2", n_cars=2)), U=80.0).params["U"]
    80.0
    >>> ride = plant(BogieTrainParameters(n_cars=1, U=80.0), ("floor", "secondary"), inputs="track")
    >>> ride.ninputs, ride.output_labels[3:]
    (8, ['ds_front[1]', 'ds_rear[1]'])
    """
    options = dict(inputs=inputs, actuators=actuators, output_cars=output_cars, force=force, scale=scale,
                   name=name)
    check_instance("params", params, (TrainParameters, SpeedModel), _TRAIN_HINT)
    if isinstance(params, SpeedModel):
        if U is None:
            raise InputTypeError("plant of a SpeedModel needs its speed: give U= (m/s)")
        if isinstance(without, str) or without:
            raise InputTypeError(f"without = {without!r} is not accepted with a SpeedModel: its term groups are "
                                 f"fixed when it is built (this one drops {list(params.without)})")
        U = real_scalar("U", U, low=0.0, unit="m/s")
        return plant_from_matrices(params.matrices(U), params.params.replace(U=U), outputs, **options)
    if U is not None:
        params = params.replace(U=real_scalar("U", U, low=0.0, unit="m/s"))
    return plant_from_matrices(assemble(params, without=without), params, outputs, **options)


_TRAIN_HINT = "build one with trainss.preset(...), trainss.TrainParameters(...) or trainss.speed_model(...)"


def plants(params: TrainParameters | SpeedModel, speeds: Any, outputs: Iterable[str] | str = ("centre",),
           **options: Any) -> list[control.StateSpace]:
    """One plant per speed: a speed-scheduled family.

    The matrices come from the train's exact speed polynomial
    (`trainss.speed_model`, assembled once), so the plants are those of
    `plant` at each speed to rounding.

    Parameters
    ----------
    params : TrainParameters or SpeedModel
        The train (its ``U`` is not used), or its speed polynomial.
    speeds : array_like
        Speeds, m/s (>= 0).
    outputs : str or iterable of str
        Output groups, as `plant`.
    **options
        Further keyword arguments of `plant` (``inputs=``, ``actuators=``,
        ``output_cars=``, ``force=``, ``scale=``, ``name=``; ``without=``
        for a `TrainParameters`).

    Returns
    -------
    list of control.StateSpace
        ``sys.params["U"]`` is each plant's speed.

    Examples
    --------
    >>> from trainss import plants, preset
    >>> [(sys.nstates, sys.params["U"]) for sys in plants(preset("sakuma2008-table2", n_cars=1), [0.0, 50.0])]
    [(4, 0.0), (4, 50.0)]
    """
    check_instance("params", params, (TrainParameters, SpeedModel), _TRAIN_HINT)
    if "U" in options:
        raise InputTypeError("plants takes its speeds as the second argument, not U=")
    grid = real_points("speeds", speeds, low=0.0, unit="m/s")
    if isinstance(params, TrainParameters):
        params = speed_model(params, without=options.pop("without", ()))
    return [plant(params, outputs, U=float(U), **options) for U in grid]
