"""The term groups of the model (`resolve_terms`) and the coordinates of a train (`coordinate_layout`)."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arguments import check_params
from ..errors import InputError, InputTypeError
from ..parameters import BogieTrainParameters, TrainParameters

__all__ = ["TERM_GROUPS", "TERM_ALIASES", "CoordinateLayout", "coordinate_layout", "coordinate_names", "resolve_terms"]


TERM_GROUPS = ("added_mass", "coriolis", "friction_damping", "friction_stiffness", "munk",
               "nose", "tail", "base_drag", "form_drag")
TERM_ALIASES = {
    "fluid_damping": ("coriolis", "friction_damping"),
    "aero_stiffness": ("friction_stiffness", "munk"),
    "end_terms": ("nose", "tail", "base_drag", "form_drag"),
    "fluid": TERM_GROUPS,
}


def resolve_terms(without: Iterable[str] | str = ()) -> frozenset[str]:
    """Expand term-group names and aliases into groups to drop.

    Parameters
    ----------
    without : iterable of str or str
        Term groups (`TERM_GROUPS`) and aliases (`TERM_ALIASES`: e.g.
        ``"end_terms"``, ``"fluid"``); an unknown name is a ``ValueError``.

    Examples
    --------
    >>> from trainss.model import resolve_terms
    >>> sorted(resolve_terms(["fluid_damping"]))
    ['coriolis', 'friction_damping']
    """
    valid = ", ".join(TERM_GROUPS + tuple(TERM_ALIASES))
    if isinstance(without, str):
        without = (without,)
    if isinstance(without, Iterable) and not isinstance(without, Mapping):
        without = tuple(without)
    if not isinstance(without, tuple) or not all(isinstance(name, str) for name in without):
        raise InputTypeError(f"without = {without!r} is not a term group or a list of them; valid groups: {valid}")
    dropped: set[str] = set()
    for name in without:
        if name in TERM_ALIASES:
            dropped.update(TERM_ALIASES[name])
        elif name in TERM_GROUPS:
            dropped.add(name)
        else:
            raise InputError(f"unknown term group {name!r}; valid groups: {valid}")
    return frozenset(dropped)


def coordinate_names(n_cars: int | TrainParameters) -> list[str]:
    """Names of the generalized coordinates, interleaved per car.

    Parameters
    ----------
    n_cars : int or TrainParameters
        Number of cars N of the paper's car (y, alpha per car), or a train
        (a `trainss.BogieTrainParameters` adds roll and the bogie frames; see
        `CoordinateLayout`).

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.model import coordinate_names
    >>> coordinate_names(2)
    ['y[1]', 'alpha[1]', 'y[2]', 'alpha[2]']
    >>> coordinate_names(BogieTrainParameters(n_cars=1, bogies="fixed"))
    ['y[1]', 'alpha[1]', 'phi[1]']
    """
    if isinstance(n_cars, TrainParameters):
        return list(coordinate_layout(n_cars).names)
    return [f"{s}[{j}]" for j in range(1, n_cars + 1) for s in ("y", "alpha")]


# ---- coordinates -----------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class CoordinateLayout:
    """Where each coordinate, bogie and wheelset of a train is.

    The paper's car has q = (y_1, alpha_1, ..., y_N, alpha_N). A bogie train
    (`trainss.BogieTrainParameters`) interleaves its cars so that the
    matrices stay block-tridiagonal: car j contributes (y[j], alpha[j],
    phi[j], y_b[i], psi_b[i], y_b[i+1], psi_b[i+1]) with its front and rear
    bogies i = 2j - 1, 2j; with Jacobs bogies the order is (bogie 1, body 1,
    bogie 2, body 2, ..., body N, bogie N + 1), body j resting on bogies j and
    j + 1. Bogies are numbered 1, 2, ... from the head, wheelsets w = 2i - 1
    (front) and 2i (rear) of bogie i. ``roll=False`` leaves out phi and
    ``bogies="fixed"`` the bogie coordinates (and the wheelsets).

    Every body end rests on an *attachment*: the secondary suspension (the
    paper's support) at zeta = ``front_zeta[j]`` or ``rear_zeta[j]`` of car
    j, on bogie ``front_bogie[j]`` / ``rear_bogie[j]`` (0-based; -1 is a frame
    held still, the paper's ground) with the share ``front_share[j]`` /
    ``rear_share[j]`` of that bogie's secondary elements (1/2 at a Jacobs
    bogie, else 1). The arrays are read-only: a layout is shared by every
    assembly of its train.

    Attributes
    ----------
    names : tuple of str
        Coordinate names in q order (m for y, y_b; rad for alpha, phi, psi_b).
    y, alpha : ndarray of int, shape (N,)
        Indices of y_j and alpha_j.
    phi : ndarray of int, shape (N,), or None
        Indices of the roll angles (None without roll, and for the paper's car).
    bogie_y, bogie_psi : ndarray of int, shape (n_bogies,)
        Indices of the bogie frames' lateral and yaw coordinates.
    bogie_x : ndarray, shape (n_bogies,)
        Distance of each bogie pivot behind the head, m.
    front_bogie, rear_bogie : ndarray of int, shape (N,)
        The bogie (0-based, -1 held still) under each body's front and rear.
    front_zeta, rear_zeta : ndarray, shape (N,)
        Body coordinate zeta of those attachments, m.
    front_share, rear_share : ndarray, shape (N,)
        Share of the bogie's secondary elements each attachment carries.
    wheelset_bogie : ndarray of int, shape (n_wheelsets,)
        The bogie (0-based) of each wheelset.
    wheelset_xi : ndarray, shape (n_wheelsets,)
        Wheelset position on its bogie (toward the tail), m: -/+ semi-wheelbase.
    wheelset_x : ndarray, shape (n_wheelsets,)
        Distance of each wheelset behind the head, m.
    cg_height : ndarray, shape (N,)
        Height of each body's centre of gravity, m (0 for the paper's car,
        whose coordinates have no height).
    cell_bounds : ndarray of int, shape (N + 1,)
        Car j's Bloch unit cell is q[cell_bounds[j]:cell_bounds[j + 1]]
        (`cell`): a body with its two bogies, or a body and the (Jacobs)
        bogie behind it (the first cell also holds the first bogie).

    Examples
    --------
    >>> from trainss import BogieTrainParameters, preset
    >>> from trainss.model import coordinate_layout
    >>> coordinate_layout(BogieTrainParameters(n_cars=1)).names
    ('y[1]', 'alpha[1]', 'phi[1]', 'y_b[1]', 'psi_b[1]', 'y_b[2]', 'psi_b[2]')
    >>> coordinate_layout(BogieTrainParameters(n_cars=2, jacobs=True, roll=False)).names
    ('y_b[1]', 'psi_b[1]', 'y[1]', 'alpha[1]', 'y_b[2]', 'psi_b[2]', 'y[2]', 'alpha[2]', 'y_b[3]', 'psi_b[3]')
    >>> coordinate_layout(preset("sakuma2008-table2", n_cars=2)).alpha.tolist()
    [1, 3]
    """

    names: tuple[str, ...]
    y: np.ndarray
    alpha: np.ndarray
    phi: np.ndarray | None
    bogie_y: np.ndarray
    bogie_psi: np.ndarray
    bogie_x: np.ndarray
    front_bogie: np.ndarray
    rear_bogie: np.ndarray
    front_zeta: np.ndarray
    rear_zeta: np.ndarray
    front_share: np.ndarray
    rear_share: np.ndarray
    wheelset_bogie: np.ndarray
    wheelset_xi: np.ndarray
    wheelset_x: np.ndarray
    cg_height: np.ndarray
    cell_bounds: np.ndarray

    @property
    def ndof(self) -> int:
        """Number of coordinates."""
        return len(self.names)

    @property
    def n_cars(self) -> int:
        """Number of car bodies N."""
        return int(self.y.size)

    @property
    def n_bogies(self) -> int:
        """Number of bogie frames with coordinates."""
        return int(self.bogie_y.size)

    @property
    def n_wheelsets(self) -> int:
        """Number of (kinematic) wheelsets: two per bogie frame."""
        return int(self.wheelset_bogie.size)

    @property
    def is_paper_car(self) -> bool:
        """True for the paper's two coordinates per car (y, alpha)."""
        return self.ndof == 2 * self.n_cars and self.phi is None and self.n_bogies == 0

    def cell(self, car: int) -> np.ndarray:
        """Indices of the unit cell of car ``car`` (0-based).

        Parameters
        ----------
        car : int
            The car, 0..N-1.

        Examples
        --------
        >>> from trainss import BogieTrainParameters
        >>> from trainss.model import coordinate_layout
        >>> coordinate_layout(BogieTrainParameters(n_cars=2)).cell(1).tolist()
        [7, 8, 9, 10, 11, 12, 13]
        """
        return np.arange(self.cell_bounds[car], self.cell_bounds[car + 1])

    def attachments(self) -> tuple[tuple[str, np.ndarray, np.ndarray, np.ndarray], ...]:
        """(side, bogie, zeta, share) of the front and rear supports.

        Each of bogie, zeta and share is an array with one entry per car.

        Examples
        --------
        >>> from trainss import BogieTrainParameters
        >>> from trainss.model import coordinate_layout
        >>> side, bogie, zeta, share = coordinate_layout(BogieTrainParameters(n_cars=2, jacobs=True)).attachments()[1]
        >>> side, bogie.tolist(), zeta.tolist(), share.tolist()
        ('rear', [1, 2], [12.5, 8.75], [0.5, 1.0])
        """
        return (("front", self.front_bogie, self.front_zeta, self.front_share),
                ("rear", self.rear_bogie, self.rear_zeta, self.rear_share))

    def body_point(self, cars: np.ndarray, zeta: Any, height: Any = None) -> list[tuple[np.ndarray, Any]]:
        """Index/coefficient pairs of a body point's lateral displacement.

        w = y + zeta alpha + (h - h_cg) phi of each body in ``cars``.

        Parameters
        ----------
        cars : ndarray of int
            The bodies, 0-based.
        zeta : float or ndarray
            The point's body coordinate, m (one, or one per body).
        height : float, optional
            The point's height above the rail, m; None is each body's centre
            of gravity (no roll term).

        Returns
        -------
        list of (ndarray of int, float or ndarray)

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import BogieTrainParameters
        >>> from trainss.model import coordinate_layout
        >>> layout = coordinate_layout(BogieTrainParameters(n_cars=1))
        >>> layout.rows(layout.body_point(np.array([0]), -8.75, 1.3)).round(3).tolist()
        [[1.0, -8.75, -0.292, 0.0, 0.0, 0.0, 0.0]]
        """
        vector = [(self.y[cars], 1.0), (self.alpha[cars], zeta)]
        if self.phi is not None and height is not None:
            vector.append((self.phi[cars], height - self.cg_height[cars]))
        return vector

    def secondary(self, side: str, height: Any) -> list[tuple[np.ndarray, Any]]:
        """Elongation of the front or rear secondary lateral elements.

        The body's lateral displacement at (zeta, height) minus the bogie frame's
        at its pivot (nothing for a frame held still), as index/coefficient pairs.

        Parameters
        ----------
        side : {"front", "rear"}
            The attachment.
        height : float or None
            The element's height above the rail, m (None: the centre of gravity).

        Returns
        -------
        list of (ndarray of int, float or ndarray)

        Examples
        --------
        >>> from trainss import BogieTrainParameters
        >>> from trainss.model import coordinate_layout
        >>> layout = coordinate_layout(BogieTrainParameters(n_cars=1, roll=False))
        >>> layout.rows(layout.secondary("rear", 0.74)).tolist()
        [[1.0, 8.75, 0.0, 0.0, -1.0, 0.0]]
        """
        _, bogie, zeta, _ = self.attachments()[0 if side == "front" else 1]
        cars = np.arange(self.n_cars)
        vector = self.body_point(cars, zeta, height)
        if self.n_bogies:
            vector.append((self.bogie_y[bogie], -1.0))
        return vector

    def rows(self, vector: Sequence[tuple[np.ndarray, Any]]) -> np.ndarray:
        """Dense rows of an index/coefficient vector.

        Parameters
        ----------
        vector : sequence of (ndarray of int, float or ndarray)
            Index/coefficient pairs with index arrays of one length n (as
            `body_point` and `secondary` give).

        Returns
        -------
        ndarray, shape (n, ndof)

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import preset
        >>> from trainss.model import coordinate_layout
        >>> coordinate_layout(preset("sakuma2008-table2", n_cars=1)).rows([(np.array([0]), 1.0)]).tolist()
        [[1.0, 0.0]]
        """
        count = len(vector[0][0])
        out = np.zeros((count, self.ndof))
        for indices, coeff in vector:
            np.add.at(out, (np.arange(count), indices), np.broadcast_to(coeff, (count,)))
        return out

    def index(self, name: str) -> int:
        """Position of the coordinate ``name`` (e.g. ``"phi[2]"``) in q.

        Parameters
        ----------
        name : str
            A coordinate name of `names`.

        Examples
        --------
        >>> from trainss import BogieTrainParameters
        >>> from trainss.model import coordinate_layout
        >>> coordinate_layout(BogieTrainParameters(n_cars=2)).index("y_b[3]")
        10
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise InputError(f"{name!r} is not a coordinate of this train; coordinates: "
                             f"{', '.join(self.names[:8])}{', ...' if self.ndof > 8 else ''}") from None


def coordinate_layout(params: TrainParameters) -> CoordinateLayout:
    """The coordinates, bogies, wheelsets and Bloch cells of a train.

    Parameters
    ----------
    params : TrainParameters or BogieTrainParameters
        The train.

    Returns
    -------
    CoordinateLayout

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.model import coordinate_layout
    >>> layout = coordinate_layout(BogieTrainParameters(n_cars=3, jacobs=True))
    >>> layout.ndof, layout.n_bogies, layout.wheelset_x[:2].tolist()
    (17, 4, [2.5, 5.0])
    """
    check_params(params)
    return layout_of(params)


@functools.lru_cache(maxsize=16)
def layout_of(params: TrainParameters) -> CoordinateLayout:
    """The layout, kept for the last few trains (every assembly asks for it); its arrays are read-only."""
    layout = _build_layout(params)
    for value in vars(layout).values():
        if isinstance(value, np.ndarray):
            value.flags.writeable = False  # shared by every caller of the cache
    return layout


def _build_layout(params: TrainParameters) -> CoordinateLayout:
    n = params.n_cars
    half = params.per_car("car_length") / 2.0
    centres = params.car_centres()
    cars = np.arange(n)
    if not isinstance(params, BogieTrainParameters):
        y = 2 * cars
        return CoordinateLayout(
            names=tuple(coordinate_names(n)), y=y, alpha=y + 1, phi=None, bogie_y=_NONE, bogie_psi=_NONE,
            bogie_x=np.zeros(0), front_bogie=np.full(n, -1), rear_bogie=np.full(n, -1),
            front_zeta=-params.beta * half, rear_zeta=params.beta * half, front_share=np.ones(n),
            rear_share=np.ones(n), wheelset_bogie=_NONE, wheelset_xi=np.zeros(0), wheelset_x=np.zeros(0),
            cg_height=np.zeros(n), cell_bounds=2 * np.arange(n + 1))
    jacobs, free = params.jacobs, params.bogies == "free"
    pivot = params.beta * half
    front_zeta, rear_zeta = -pivot, pivot.copy()
    front_share, rear_share = np.ones(n), np.ones(n)
    if jacobs:
        # the shared bogies sit under the body ends, each end carrying half of its elements
        front_zeta[1:], rear_zeta[:-1] = -half[1:], half[:-1]
        front_share[1:], rear_share[:-1] = 0.5, 0.5
        front_bogie, rear_bogie = cars.copy(), cars + 1
    else:
        front_bogie, rear_bogie = 2 * cars, 2 * cars + 1
    n_bogies = (n + 1 if jacobs else 2 * n) if free else 0
    names: list[str] = []
    index = {key: np.zeros(size, dtype=int) for key, size in
             (("y", n), ("alpha", n), ("phi", n), ("bogie_y", n_bogies), ("bogie_psi", n_bogies))}
    bounds = [0]

    # the items come from np.arange: numpy integers
    def add(key: str, item: int | np.integer, label: str) -> None:
        index[key][item] = len(names)
        names.append(label)

    def add_bogie(i: int | np.integer) -> None:
        add("bogie_y", i, f"y_b[{i + 1}]")
        add("bogie_psi", i, f"psi_b[{i + 1}]")

    if free and jacobs:
        add_bogie(0)
    for j in cars:
        add("y", j, f"y[{j + 1}]")
        add("alpha", j, f"alpha[{j + 1}]")
        if params.roll:
            add("phi", j, f"phi[{j + 1}]")
        if free:
            for i in ((j + 1,) if jacobs else (2 * j, 2 * j + 1)):
                add_bogie(i)
        bounds.append(len(names))  # a Jacobs train's first bogie is in the first cell
    if free:
        bogie_x = np.zeros(n_bogies)
        bogie_x[front_bogie] = centres + front_zeta
        bogie_x[rear_bogie] = centres + rear_zeta
        a = params.semi_wheelbase
        wheelset_bogie = np.repeat(np.arange(n_bogies), 2)
        wheelset_xi = np.tile([-a, a], n_bogies)
        wheelset_x = bogie_x[wheelset_bogie] + wheelset_xi
    else:
        bogie_x, wheelset_bogie, wheelset_xi, wheelset_x = np.zeros(0), _NONE, np.zeros(0), np.zeros(0)
        front_bogie, rear_bogie = np.full(n, -1), np.full(n, -1)
    return CoordinateLayout(
        names=tuple(names), y=index["y"], alpha=index["alpha"], phi=index["phi"] if params.roll else None,
        bogie_y=index["bogie_y"], bogie_psi=index["bogie_psi"], bogie_x=bogie_x, front_bogie=front_bogie,
        rear_bogie=rear_bogie, front_zeta=front_zeta, rear_zeta=rear_zeta, front_share=front_share,
        rear_share=rear_share, wheelset_bogie=wheelset_bogie, wheelset_xi=wheelset_xi, wheelset_x=wheelset_x,
        cg_height=params.per_car("cg_height"), cell_bounds=np.array(bounds))


_NONE = np.zeros(0, dtype=int)
