"""The damper design problem: its decision vector, `DamperProblem` and `damper_problem`.

The decision variables are any subset of the train's dampers (`dampers_of`):
the support dampers ``c_f``, ``c_b`` and the coupler dampers ``c_eta``,
``c_theta`` of the paper's car; on a bogie train (`trainss.BogieTrainParameters`)
``c_f``, ``c_b`` are the secondary lateral dampers of each car's front and rear
bogie, ``c_yaw_sec`` its secondary yaw dampers (per bogie), and ``c_eta``,
``c_theta`` the inter-car dampers. Each is one value for the whole train
(``"uniform"``) or one per car or joint (``"individual"``), scaled by
`REFERENCE_DAMPING` (a rotational damper by its lever arm squared).

The budget is the equivalent total damping in N s/m of every designed damper
element: a lateral damper counts as its value (times its share of a Jacobs
bogie, 1/2); a rotational coupler damper as c_theta / l*^2 (the translational
damper at lever arm l*, the mean half-length of the two cars it joins, that
gives the same moment); a secondary yaw damper as c_yaw_sec s / zeta^2 at each
of the car's two bogies (the secondary lateral damper at the pivot zeta,
-/+ beta l*, that gives the body the same yaw damping; s its share of the
bogie). `damper_problem` validates the input and builds the CasADi functions
of the objective (`trainss.design._objectives`); the problem evaluates them,
and numpy's steady states (or `trainss.ride_response`) beside them, for any
values of the dampers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from .._arguments import check_instance, check_params
from .._checks import car_index, force_speeds, increasing_grid, one_of, positive_int, real_scalar
from .._critical import eigensystem
from .._limits import design_bytes, require_h2_cars, require_h2_states, require_memory, require_points
from ..buffeting import BuffetingForce, buffeting_response
from ..errors import InputError
from ..forcing import TravellingForce
from ..model import assemble, coordinate_layout, first_order
from ..parameters import LARGEST_MAGNITUDE, BogieTrainParameters, TrainParameters
from ..response import steady_state
from ..ride import ride_response
from ..track import TrackIrregularity
from ._objectives import (
    casadi_damping,
    comfort_functions,
    comfort_sources,
    h2_functions,
    output_groups,
    peak_functions,
)
from ._real_form import numpy_amplitudes
from .band import design_band

__all__ = ["DAMPERS", "BOGIE_DAMPERS", "LAYOUTS", "OBJECTIVES", "TIES", "REFERENCE_DAMPING", "DamperProblem",
           "damper_problem", "dampers_of"]

DAMPERS = ("c_f", "c_b", "c_eta", "c_theta")
"""Damper fields of the paper's car that can be design variables."""

BOGIE_DAMPERS = ("c_f", "c_b", "c_yaw_sec", "c_eta", "c_theta")
"""A bogie train's: secondary lateral (front, rear bogie), secondary yaw, inter-car lateral and yaw."""

LAYOUTS = ("uniform", "individual")
"""One value for the whole train, or one per car (c_f, c_b) or joint (c_eta, c_theta)."""

TIES = ("none", "car", "mirror")
"""Equal dampers for a train that runs both ways: none; c_f = c_b on every car; or the train
symmetric about its middle (c_f of car j = c_b of car N + 1 - j, c_yaw_sec of car j = that of
car N + 1 - j, joint j = joint N - j)."""

OBJECTIVES = ("peak", "h2", "comfort")

REFERENCE_DAMPING = 7.66e4
"""N s/m: Table 2's support damper, the scale of the decision variables."""


def dampers_of(params: TrainParameters) -> tuple[str, ...]:
    """The dampers of ``params`` that can be design variables.

    They are also `damper_problem`'s default ``variables``.

    Parameters
    ----------
    params : TrainParameters
        The train: `DAMPERS` for the paper's car, `BOGIE_DAMPERS` for a bogie train.

    Examples
    --------
    >>> from trainss import BogieTrainParameters, preset
    >>> from trainss.design import dampers_of
    >>> dampers_of(preset("sakuma2008-table2")), dampers_of(BogieTrainParameters())[2]
    (('c_f', 'c_b', 'c_eta', 'c_theta'), 'c_yaw_sec')
    """
    check_params(params)
    return BOGIE_DAMPERS if isinstance(params, BogieTrainParameters) else DAMPERS


# ---- the decision vector ------------------------------------------------------------------
def _joint_arms(params: TrainParameters) -> np.ndarray:
    half = params.per_car("car_length") / 2
    return 0.5 * (half[:-1] + half[1:])


def _unit_weights(params: TrainParameters, name: str) -> np.ndarray:
    """Budget (N s/m) of one SI unit of each element of the damper ``name`` (the module docstring)."""
    layout = coordinate_layout(params)
    if name == "c_f":
        return np.array(layout.front_share, dtype=float)
    if name == "c_b":
        return np.array(layout.rear_share, dtype=float)
    if name == "c_yaw_sec":
        return layout.front_share / layout.front_zeta**2 + layout.rear_share / layout.rear_zeta**2
    if name == "c_theta":
        return 1.0 / _joint_arms(params) ** 2
    return np.ones(params.n_cars - 1)


@dataclass(frozen=True)
class _Block:
    """One design variable: its slice of the decision vector, scale and budget weight."""

    name: str
    layout: str
    start: int
    count: int
    scale: np.ndarray  # SI value of one unit of the scaled variable, per element
    weight: np.ndarray  # budget contribution (N s/m) of one SI unit, per element

    @property
    def stop(self) -> int:
        return self.start + self.count


def _design_blocks(params: TrainParameters, variables: Sequence[str] | str | None, layout) -> tuple[_Block, ...]:
    allowed = dampers_of(params)
    if variables is None:
        variables = allowed
    if isinstance(variables, str):
        variables = tuple(v.strip() for v in variables.split(","))
    variables = tuple(variables)
    if not variables:
        raise InputError(f"variables = {variables!r} is empty; choose from {allowed}")
    for name in variables:
        if name in BOGIE_DAMPERS and name not in allowed:
            raise InputError(f"variables: {name!r} is a bogie train's damper; the paper's car has {allowed}")
        if name not in allowed:
            raise InputError(f"variables: {name!r} is not a damper; choose from {allowed}")
    if len(set(variables)) != len(variables):
        raise InputError(f"variables = {variables!r} repeats a damper")
    layouts = dict(layout) if isinstance(layout, Mapping) else dict.fromkeys(variables, layout)
    unknown = set(layouts) - set(variables)
    if unknown:
        raise InputError(f"layout names {sorted(unknown)}, which are not design variables {variables}")
    n = params.n_cars
    blocks, start = [], 0
    for name in variables:
        kind = one_of(f"layout[{name!r}]", layouts.get(name, "uniform"), LAYOUTS)
        if n == 1 and name in ("c_eta", "c_theta"):
            raise InputError(f"variables: {name!r} is a coupler damper, but n_cars = 1 has no joint")
        unit_weight = _unit_weights(params, name)
        # a rotational damper is scaled by the lever arm squared of its equivalent lateral damper
        if name == "c_theta":
            arms = _joint_arms(params)
            scale = REFERENCE_DAMPING * (np.array([arms.mean() ** 2]) if kind == "uniform" else arms**2)
        elif name == "c_yaw_sec":
            scale = REFERENCE_DAMPING / (np.array([unit_weight.mean()]) if kind == "uniform" else unit_weight)
        else:
            scale = np.full(1 if kind == "uniform" else unit_weight.size, REFERENCE_DAMPING)
        weight = np.array([unit_weight.sum()]) if kind == "uniform" else unit_weight
        blocks.append(_Block(name, kind, start, scale.size, scale, weight))
        start += scale.size
    return tuple(blocks)


def _tie_pairs(params: TrainParameters, blocks: Sequence[_Block], ties: str) -> tuple:
    """(i, j, r): decision variables tied by x_i = r x_j (equal SI values)."""
    ties = one_of("ties", ties, TIES)
    if ties == "none":
        return ()
    named = {b.name: b for b in blocks}
    front, back = named.get("c_f"), named.get("c_b")
    if ties == "car" or front is not None or back is not None:
        if front is None or back is None:
            raise InputError(f"ties = {ties!r} ties c_f to c_b: both must be design variables, got "
                             f"{tuple(named)}")
        if front.layout != back.layout:
            raise InputError(f"ties = {ties!r} needs c_f and c_b in the same layout, got {front.layout!r} "
                             f"and {back.layout!r}")
    pairs = []
    if front is not None and back is not None:  # both or neither (checked above)
        mirrored = ties == "mirror" and front.layout == "individual"
        pairs += [(front.start + k, back.start + (front.count - 1 - k if mirrored else k))
                  for k in range(front.count)]
    if ties == "mirror":
        for name in ("c_yaw_sec", "c_eta", "c_theta"):
            b = named.get(name)
            if b is not None and b.layout == "individual":
                pairs += [(b.start + k, b.start + b.count - 1 - k) for k in range(b.count // 2)]
    scales = np.concatenate([b.scale for b in blocks])
    return tuple((i, j, float(scales[j] / scales[i])) for i, j in pairs)


def _budget_of(blocks: Sequence[_Block], values: Mapping[str, Any]) -> float:
    total = 0.0
    for b in blocks:
        v = np.atleast_1d(np.asarray(values[b.name], dtype=float))
        total += float(b.weight @ np.broadcast_to(v, b.weight.shape)) if b.layout == "individual" \
            else float(b.weight[0] * v.mean())
    return total


# ---- the problem ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class DamperProblem:
    """The damper design problem: variables, load and constraints.

    Build it with `damper_problem`. Values are dicts of SI damper values,
    ``{"c_f": 7.66e4}`` (uniform) or ``{"c_f": (..., ...)}`` (one per car or
    joint); dampers that are not design variables keep ``params``' values.

    Attributes
    ----------
    params : TrainParameters
        The baseline train.
    variables, layouts : tuple of str
        Design variables and their layouts.
    force : TravellingForce or BuffetingForce
        The travelling force (its wavelength and C_E; the speed is swept), or
        the buffeting field of ``"comfort"``.
    speeds_mps : ndarray
        Force speeds V_E of the design grid, m/s.
    band_mps : tuple of float
        The band of speeds that the design covers (lowest, highest), m/s.
    objective : str
        ``"peak"``, ``"h2"`` or ``"comfort"`` (then ``force`` is a
        `trainss.BuffetingForce` and ``speeds_mps`` are train speeds).
    yaw_weight : float
        Length (m) that weights yaw in a car's amplitude,
        sqrt(|y|^2 + (yaw_weight |alpha|)^2).
    bounds : dict
        Lower and upper bound (SI) of each variable's elements.
    budget : float or None
        Total damping budget, N s/m (`trainss.design.problem`).
    sigma : float
        Stability margin: every eigenvalue must have Re(s) <= -sigma, 1/s.
    h2_inputs, h2_outputs : tuple of str
        Plant input groups (``"Fy"``, ``"Mz"``) and output groups
        (``"y"``, ``"alpha"``; a bogie train's body also ``"phi"``) of the
        H2 objective.
    car : int or None
        The car whose comfort is minimised (None: the worst car).
    ties : str
        One of `TIES`; the tied decision variables are ``tie_pairs``.
    track : TrackIrregularity or None
        ``"comfort"`` on a bogie train: the track's alignment, a second
        source beside the buffeting field ``force``.
    blocks : tuple
        The decision vector's layout, one block per design variable: its
        ``name`` and ``layout``, its slice (``start``, ``count``), the SI
        value of one scaled unit (``scale``) and the budget weight of one SI
        unit (``weight``), per element.
    tie_pairs : tuple of (int, int, float)
        Scaled decision variables tied by x_i = r x_j (equal SI values).
    functions : mapping
        Read-only: the CasADi functions of the scaled decision vector the
        problem was built with (``"C"``, ``"amp2"``, ``"h2sq"`` ...), their
        reference scales and the numeric ``"M"``, ``"K"`` and ``"dC"``
        (dC/dx, the dampers' part of C).

    Examples
    --------
    >>> from trainss import TravellingForce, damper_problem, preset
    >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=3), TravellingForce(wavelength=50.0),
    ...                       ["c_f", "c_theta"], layout="individual", speeds=[34.0, 36.0])
    >>> prob.size, prob.layouts
    (5, ('individual', 'individual'))
    """

    params: TrainParameters
    variables: tuple[str, ...]
    layouts: tuple[str, ...]
    force: TravellingForce | BuffetingForce
    speeds_mps: np.ndarray
    band_mps: tuple[float, float]
    objective: str
    yaw_weight: float
    bounds: dict
    budget: float | None
    sigma: float
    h2_inputs: tuple[str, ...]
    h2_outputs: tuple[str, ...]
    car: int | None = None
    ties: str = "none"
    track: TrackIrregularity | None = None
    blocks: tuple[_Block, ...] = field(repr=False, compare=False, default=())
    tie_pairs: tuple[tuple[int, int, float], ...] = field(repr=False, compare=False, default=())
    functions: Mapping[str, Any] = field(repr=False, compare=False, default_factory=lambda: MappingProxyType({}))

    # -- conversions
    @property
    def size(self) -> int:
        """Number of scalar decision variables."""
        return sum(b.count for b in self.blocks)

    @property
    def omega(self) -> np.ndarray:
        """Force frequencies omega_E = 2 pi V_E / lambda_E of the grid, rad/s."""
        if not isinstance(self.force, TravellingForce):  # a comfort problem's field has no wavelength
            raise AttributeError(f"omega is a travelling force's; the problem's force is a {type(self.force).__name__}")
        return 2 * np.pi * self.speeds_mps / self.force.wavelength

    def baseline_values(self) -> dict:
        """The design variables' values in ``params``.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> prob.baseline_values()
        {'c_f': 76600.0, 'c_eta': 0.0}
        """
        return {b.name: self._from_field(b) for b in self.blocks}

    def _from_field(self, b: _Block):
        value = getattr(self.params, b.name)
        if b.layout == "uniform":
            if isinstance(value, tuple):
                return float(np.mean(value))
            return float(value)
        count = b.count
        return tuple(float(v) for v in np.broadcast_to(np.asarray(value, dtype=float), (count,)))

    def to_vector(self, values: Mapping[str, Any]) -> np.ndarray:
        """Scaled decision vector of a dict of SI values.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> prob.to_vector({"c_f": 7.66e4, "c_eta": 3.83e4}).tolist()
        [1.0, 0.5]
        """
        missing = [b.name for b in self.blocks if b.name not in values]
        if missing:
            raise InputError(f"values lack design variable(s) {missing}")
        x = np.empty(self.size)
        for b in self.blocks:
            v = np.asarray(values[b.name], dtype=float)
            if b.layout == "uniform" and v.size != 1:
                raise InputError(f"{b.name} is uniform: give one value, not {v.size}")
            x[b.start:b.stop] = np.broadcast_to(v, (b.count,)) / b.scale
        return x

    def to_values(self, x: Any) -> dict:
        """Dict of SI values of a scaled decision vector.

        Parameters
        ----------
        x : array_like
            The scaled decision vector (each element over its variable's scale).

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> prob.to_values([1.0, 0.5])
        {'c_f': 76600.0, 'c_eta': 38300.0}
        """
        x = np.asarray(x, dtype=float).ravel()
        values = {}
        for b in self.blocks:
            v = x[b.start:b.stop] * b.scale
            values[b.name] = float(v[0]) if b.layout == "uniform" else tuple(float(e) for e in v)
        return values

    def train(self, values: Mapping[str, Any]) -> TrainParameters:
        """``params`` with the dampers set to ``values`` (SI).

        Negative round-off is clipped to 0.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> prob.train({"c_f": 1e5, "c_eta": 2e4}).c_eta
        20000.0
        """
        clean = {k: (max(0.0, v) if np.ndim(v) == 0 else tuple(max(0.0, e) for e in v))
                 for k, v in values.items()}
        return self.params.replace(**clean)

    def budget_used(self, values: Mapping[str, Any]) -> float:
        """Equivalent total damping of ``values``, N s/m.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> prob.budget_used({"c_f": 1e5, "c_eta": 2e4})  # 2 cars, 1 joint
        220000.0
        """
        return _budget_of(self.blocks, values)

    # -- evaluation
    def amplitudes(self, values: Mapping[str, Any]) -> np.ndarray:
        """Car amplitudes (n_speeds, N), m, from the CasADi expressions.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> prob.amplitudes(prob.baseline_values()).shape
        (2, 2)
        """
        amp2 = np.asarray(self.functions["amp2"](self.to_vector(values))).ravel()
        return np.sqrt(np.maximum(amp2, 0.0)).reshape(self.speeds_mps.size, -1) * self.functions["amp_ref"]

    def amplitudes_numpy(self, values: Mapping[str, Any], speeds: Any = None) -> np.ndarray:
        """Car amplitudes (n_speeds, N), m, from numpy steady states.

        ``speeds`` (m/s) replaces the design grid. For ``"comfort"``: the
        W_d-weighted RMS floor accelerations (n_speeds, cars x points), m/s^2,
        of `trainss.buffeting_response` (the paper's car) or
        `trainss.ride_response` (a bogie train) on their own grids.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.
        speeds : array_like, optional
            Force speeds V_E, m/s (default: the design grid ``speeds_mps``).

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> import numpy as np
        >>> v = {"c_f": 5e4, "c_eta": 1e4}
        >>> bool(np.allclose(prob.amplitudes(v), prob.amplitudes_numpy(v), rtol=1e-10))
        True
        """
        speeds = self.speeds_mps if speeds is None else force_speeds("speeds", speeds)
        if isinstance(self.force, BuffetingForce):  # objective "comfort"
            train = self.train(values)
            if isinstance(train, BogieTrainParameters):
                a_wd = ride_response(train, comfort_sources(train, self.force, self.track), speeds, keep_psd=False,
                                     en12299=False).combined.a_wd_rms_mps2
            else:
                a_wd = buffeting_response(train, self.force, speeds, keep_psd=False, en12299=False,
                                          modes=False).a_wd_rms_mps2
            return a_wd[:, self.comfort_cars].reshape(speeds.size, -1)
        return numpy_amplitudes(self.train(values), self.force, speeds, self.yaw_weight)

    @property
    def comfort_cars(self) -> np.ndarray:
        """Indices (0-based) of the cars the comfort objective takes: every car, or ``car - 1``."""
        return np.arange(self.params.n_cars) if self.car is None else np.array([self.car - 1])

    def h2(self, values: Mapping[str, Any]) -> float:
        """H2 norm from the chosen inputs to the outputs (CasADi).

        In m / (N s^(1/2)) for forces to lateral displacements.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> import control
        >>> from trainss import plant
        >>> v = prob.baseline_values()
        >>> ref = control.system_norm(plant(prob.train(v))[["y[1]", "y[2]"], ["Fy[1]", "Fy[2]"]], 2)
        >>> bool(abs(prob.h2(v) / ref - 1) < 1e-8)
        True
        """
        functions = self.functions
        if "h2sq" not in functions:  # a problem of another objective: built for this call (it is frozen)
            _require_h2_size(self.params, "the H2 norm")
            functions = h2_functions(self)
        h2sq = float(functions["h2sq"](self.to_vector(values)))
        return math.sqrt(max(h2sq, 0.0)) * functions["h2_ref"]

    def spectral_abscissa(self, values: Mapping[str, Any]) -> float:
        """Largest real part of the eigenvalues, 1/s (numpy).

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f", "c_eta"], speeds=[34.0, 36.0])
        >>> round(prob.spectral_abscissa(prob.baseline_values()), 3)
        -2.034
        """
        return max(float(np.max(eigensystem(first_order(assemble(train))[0]).real))
                   for train in self.margin_trains(values))

    def margin_trains(self, values: Mapping[str, Any]) -> list[TrainParameters]:
        """The trains that must meet the stability margin.

        The train with ``values``; for ``"comfort"``, that train at every design speed.

        Parameters
        ----------
        values : mapping
            Damper values by design variable, SI (N s/m; N m s/rad for
            ``c_theta``, ``c_yaw_sec``): one number (uniform) or one per car or joint.

        Examples
        --------
        >>> from trainss import BuffetingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), BuffetingForce(), ["c_f"],
        ...                       objective="comfort", speeds=[40.0, 50.0])
        >>> [train.U for train in prob.margin_trains(prob.baseline_values())]
        [40.0, 50.0]
        """
        train = self.train(values)
        if self.objective != "comfort":
            return [train]
        return [train.replace(U=float(U)) for U in self.speeds_mps]

    def with_speeds(self, speeds: Any) -> DamperProblem:
        """The same problem on another grid of speeds.

        Force speeds, or train speeds for ``"comfort"``, m/s; the band
        `band_mps` stays the same.

        Parameters
        ----------
        speeds : array_like
            The new design grid, m/s, strictly increasing.

        Examples
        --------
        >>> from trainss import TravellingForce, damper_problem, preset
        >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                       ["c_f"], speeds=[34.0, 36.0])
        >>> finer = prob.with_speeds([34.0, 35.0, 36.0])
        >>> finer.amplitudes(finer.baseline_values()).shape, finer.band_mps
        ((3, 2), (34.0, 36.0))
        """
        return damper_problem(self.params, self.force, self.variables,
                              layout=dict(zip(self.variables, self.layouts)),
                              bounds=self.bounds, budget=self.budget, sigma=self.sigma,
                              objective=self.objective, yaw_weight=self.yaw_weight,
                              speeds=speeds, band_mps=self.band_mps,
                              h2_inputs=self.h2_inputs, h2_outputs=self.h2_outputs, car=self.car,
                              ties=self.ties, track=self.track)


def with_functions(problem: DamperProblem, functions: Mapping) -> DamperProblem:
    """A copy of the (frozen) problem whose CasADi functions include ``functions`` (package-internal)."""
    return dataclasses.replace(problem, functions=MappingProxyType({**problem.functions, **functions}))


def _require_h2_size(params: TrainParameters, what: str) -> None:
    """Refuse an H2 objective whose Kronecker-form Lyapunov solve is out of reach."""
    if isinstance(params, BogieTrainParameters):
        require_h2_states(2 * coordinate_layout(params).ndof, what)
    else:
        require_h2_cars(params.n_cars, what)


def damper_problem(params: TrainParameters, force: TravellingForce | BuffetingForce | None = None,
                   variables: Sequence[str] | str | None = None, *, layout: str | Mapping[str, str] = "uniform",
                   bounds: Mapping[str, tuple[float, float]] | None = None,
                   budget: float | str | None = "baseline", sigma: float = 0.1,
                   objective: str = "peak", yaw_weight: float = 0.0, speeds: Any = None,
                   band: float = 0.1, n_speeds: int = 11, band_mps: tuple[float, float] | None = None,
                   h2_inputs: Sequence[str] = ("Fy",), h2_outputs: Sequence[str] = ("y",),
                   car: int | None = None, ties: str = "none",
                   track: TrackIrregularity | None = None) -> DamperProblem:
    """Set up a damper design problem (validated, CasADi built).

    Parameters
    ----------
    params : TrainParameters
        The baseline train.
    force : TravellingForce or BuffetingForce, optional
        Wavelength and C_E of the force (default lambda_E = 2 l_car), or
        the buffeting field of ``"comfort"``.
    variables : sequence of str or str, optional
        Design variables, a subset of the train's dampers (`dampers_of`,
        the default).
    layout : str or mapping
        ``"uniform"`` or ``"individual"``, for all or per variable.
    bounds : mapping, optional
        ``{name: (lower, upper)}`` in SI.
    budget : float, "baseline" or None
        Total equivalent damping, N s/m.
    sigma : float
        Stability margin, 1/s.
    objective : {"peak", "h2", "comfort"}
        The objective.
    yaw_weight : float
        Length (m) weighting yaw in a car's amplitude.
    speeds : array_like, optional
        Force speeds of the design grid, m/s, strictly increasing.
    band, n_speeds : float, int
        The default grid, `design_band`.
    band_mps : tuple of float, optional
        The band (lowest, highest speed) that verification covers; by
        default it spans ``speeds``.
    h2_inputs, h2_outputs : sequence of str
        Input and output groups of the H2 objective.
    car : int, optional
        ``"comfort"`` only: the car (1..N) whose comfort is minimised
        (default: the worst car's).
    ties : {"none", "car", "mirror"}
        Tied dampers: c_f = c_b on every car, or a train symmetric about its
        middle.
    track : TrackIrregularity, optional
        ``"comfort"`` on a bogie train on wheelsets: the track's alignment,
        a source independent of the buffeting field.

    All are as in `design_dampers`, which explains them in full.

    Returns
    -------
    DamperProblem

    Examples
    --------
    >>> from trainss import TravellingForce, damper_problem, preset
    >>> prob = damper_problem(preset("sakuma2008-table2", n_cars=3), TravellingForce(wavelength=50.0),
    ...                       ["c_f", "c_eta"], speeds=[33.0, 36.0, 39.0])
    >>> prob.size, round(prob.budget)
    (2, 229800)
    >>> amps = prob.amplitudes(prob.baseline_values())
    >>> bool(abs(amps - prob.amplitudes_numpy(prob.baseline_values())).max() < 1e-12)
    True
    """
    check_params(params)
    if force is not None:
        check_instance("force", force, (TravellingForce, BuffetingForce),
                       "give a trainss.TravellingForce(wavelength=...) or a trainss.BuffetingForce")
    blocks = _design_blocks(params, variables, layout)
    variables = tuple(b.name for b in blocks)
    tie_pairs = _tie_pairs(params, blocks, ties)
    one_of("objective", objective, OBJECTIVES)
    layout_ = coordinate_layout(params)
    if objective == "h2":
        _require_h2_size(params, "objective='h2'")
    if track is not None:
        check_instance("track", track, TrackIrregularity, "give a trainss.TrackIrregularity(...) or None")
        if objective != "comfort" or not layout_.n_wheelsets:
            raise InputError(f"track = {track!r} is a source of objective = 'comfort' on a bogie train on wheelsets "
                             f"(BogieTrainParameters with bogies='free'); got objective = {objective!r} on "
                             f"{type(params).__name__}{'' if layout_.n_wheelsets else ' without wheelsets'}")
    for name, groups, valid in (("h2_inputs", h2_inputs, ("Fy", "Mz")),
                                ("h2_outputs", h2_outputs, output_groups(params))):
        if isinstance(groups, str) or not groups or any(g not in valid for g in groups) \
                or len(set(groups)) != len(groups):
            raise InputError(f"{name} = {groups!r} is not valid; choose a non-empty subset of {valid}")
    yaw_weight = real_scalar("yaw_weight", yaw_weight, low=0.0, high=LARGEST_MAGNITUDE, unit="m")
    sigma = real_scalar("sigma", sigma, low=0.0, unit="1/s")
    # the memory estimate is per car of the paper's (2 coordinates); a bogie car counts as ndof/2 of them
    equivalent_cars = math.ceil(layout_.ndof / 2)
    # the default band's arguments are checked for every objective (design_band's checks), and the
    # design's size before any steady state is solved on its grid
    band = real_scalar("band", band, low=0.0, high=1.0, low_open=True, high_open=True)
    n_speeds = positive_int("n_speeds", n_speeds, 2)
    require_points("n_speeds", n_speeds)
    if speeds is None and objective != "comfort":
        require_memory(f"a damper design of a {params.n_cars}-car train at n_speeds = {n_speeds} force speeds",
                       design_bytes(equivalent_cars, n_speeds))
    if car is not None:
        if objective != "comfort":
            raise InputError(f"car = {car!r} is for objective = 'comfort'; objective = {objective!r} takes none")
        car = car_index("car", car, params.n_cars)
    if objective == "comfort":
        force = BuffetingForce() if force is None else force
        if not isinstance(force, BuffetingForce) or force.coherence != "frozen":
            raise InputError(f"force = {force!r}: objective = 'comfort' needs a BuffetingForce with the "
                             "frozen field")
        speeds = params.U * np.linspace(0.6, 1.0, 5) if speeds is None else speeds
        speeds = increasing_grid("speeds", speeds, low=0.0, low_open=True, unit="m/s")
        if force.variance(params.replace(U=float(speeds[-1]))) == 0 and track is None:
            raise InputError(f"the buffeting field is zero (F_E = C_E rho_f a U^2/2 with C_E = {force.C_E:g}, "
                             f"rho_f = {params.rho_f:g} kg/m^3), so every design has a zero comfort RMS: give a "
                             "train in air (rho_f > 0) and C_E > 0")
        # the result's train runs at the highest design speed; the margin holds at every one
        params = params.replace(U=float(speeds[-1]))
    else:
        force = TravellingForce(wavelength=2 * float(np.mean(params.per_car("car_length")))) \
            if force is None else force
        if not isinstance(force, TravellingForce) or force.wavelength is None:
            raise InputError(f"force = {force!r} must be a TravellingForce with a wavelength")
        if objective == "peak" and force.amplitude(params) == 0:
            raise InputError(f"the travelling force is zero (F_E = C_E rho_f a U^2/2 with C_E = {force.C_E:g}, "
                             f"rho_f = {params.rho_f:g} kg/m^3, U = {params.U:g} m/s), so every design has a "
                             "zero peak: give a train in air (rho_f > 0) moving at U > 0, and C_E > 0")
        speeds = design_band(params, band, n_speeds) if speeds is None else speeds
        speeds = increasing_grid("speeds", speeds, low=0.0, low_open=True, unit="m/s")
        require_memory(f"a damper design of a {params.n_cars}-car train at {speeds.size} force speeds",
                       design_bytes(equivalent_cars, speeds.size))
        if objective == "peak":
            with np.errstate(over="ignore"):
                squares = steady_state(params, force, speeds).y_amplitude ** 2
            if not (np.all(np.isfinite(squares)) and np.all(squares > 0)):
                raise InputError(f"the force is out of reach of the design: the squared amplitudes of its "
                                 f"objective leave double precision (F_E = {force.amplitude(params):g} N/m)")
        force = dataclasses.replace(force, speed=float(speeds[0]), frequency=None, strouhal=None,
                                    speed_ratio=None)
    require_memory(f"a damper design of a {params.n_cars}-car train at {speeds.size} force speeds",
                   design_bytes(equivalent_cars, speeds.size))
    band_mps = (float(speeds[0]), float(speeds[-1])) if band_mps is None else \
        (float(band_mps[0]), float(band_mps[1]))

    bounds = dict(bounds or {})
    unknown = set(bounds) - set(variables)
    if unknown:
        raise InputError(f"bounds name {sorted(unknown)}, which are not design variables {variables}")
    if isinstance(budget, str):
        if budget != "baseline":
            raise InputError(f"budget = {budget!r} is not valid; give a number (N s/m), 'baseline' or None")
        budget = _budget_of(blocks, {b.name: getattr(params, b.name) for b in blocks})
        if budget <= 0:
            raise InputError(f"budget = 'baseline' is 0 N s/m for variables {variables}: the train has "
                             "none of these dampers; give a budget in (0, inf) N s/m")
    elif budget is not None:
        budget = real_scalar("budget", budget, low=0.0, low_open=True, unit="N s/m")
    resolved = {}
    for b in blocks:
        unit = "N m s/rad" if b.name == "c_theta" else "N s/m"
        default_upper = (budget / float(b.weight.min()) if budget is not None
                         else 10 * float(b.scale.max()))
        lo, hi = bounds.get(b.name, (0.0, default_upper))
        lo = real_scalar(f"bounds[{b.name!r}] lower", lo, low=0.0, unit=unit)
        hi = real_scalar(f"bounds[{b.name!r}] upper", hi, unit=unit)
        if lo > hi:
            raise InputError(f"bounds[{b.name!r}] = ({lo!r}, {hi!r}): the lower bound is above the upper bound")
        resolved[b.name] = (lo, hi)
    if budget is not None:
        least = sum(float(b.weight.sum()) * resolved[b.name][0] if b.layout == "individual"
                    else float(b.weight[0]) * resolved[b.name][0] for b in blocks)
        if least > budget * (1 + 1e-12):
            raise InputError(f"budget = {budget!r} N s/m is infeasible: the lower bounds alone use "
                             f"{least!r} N s/m; allowed range [{least!r}, inf)")

    problem = DamperProblem(params=params, variables=variables, layouts=tuple(b.layout for b in blocks),
                            force=force, speeds_mps=speeds, band_mps=band_mps, objective=objective,
                            yaw_weight=yaw_weight, bounds=resolved, budget=budget, sigma=sigma,
                            h2_inputs=tuple(h2_inputs), h2_outputs=tuple(h2_outputs), car=car,
                            ties=ties, track=track, blocks=blocks, tie_pairs=tie_pairs)
    C_fun, M, K, dC = casadi_damping(problem.params, problem.blocks)
    problem = with_functions(problem, {"C": C_fun, "M": M, "K": K, "dC": dC})
    if objective == "comfort":
        return with_functions(problem, comfort_functions(problem, problem.params))
    problem = with_functions(problem, peak_functions(problem, C_fun, M, K))
    if objective == "h2":
        problem = with_functions(problem, h2_functions(problem))
    return problem


