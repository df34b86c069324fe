"""Assembly of the train's mass, damping and stiffness matrices.

One code path builds every matrix of the toolbox: the finite N-car train (SI or
dimensionless, dense or sparse, numpy or CasADi symbols) and the Bloch unit-cell
blocks of the infinite train. Each matrix is a sum of *pieces*, outer products
``coeff * a b^T`` of short index/coefficient vectors, one piece per physical
term (docs/model.md lists them with their status and the switch that turns each
off):

========================  ======================================================
group                     terms
========================  ======================================================
``inertia``               car mass and yaw inertia (always on)
``supports``              k_f, k_b, c_f, c_b at zeta = -/+ beta l* (always on)
``couplers``              k_eta, c_eta, k_theta, c_theta at the joints (always on)
``added_mass``            chi M0 in the lateral and yaw inertia
``coriolis``              the gyroscopic pair +-2 chi M0 U l*
``friction_damping``      (2 mu l/pi)(C_N u + c) and (2 mu l^3/3 pi)(C_N u + c)
``friction_stiffness``    -(2 mu l/pi)[(1 - gamma) C_T - C_N] u^2 (y-alpha)
``munk``                  -2 chi mu l u^2 (alpha-alpha)
``nose``, ``tail``        end-car momentum-flux corrections (1 - f_n), (1 - f_t)
``base_drag``             tail base drag C_b, ``form_drag``: nose drag C_D
========================  ======================================================

Aliases: ``fluid_damping`` = coriolis + friction_damping (Part 2 Fig. 7's "all
fluid damping"), ``aero_stiffness`` = friction_stiffness + munk, ``end_terms`` =
nose + tail + base_drag + form_drag, ``fluid`` = every fluid term.

Coordinates are interleaved, q = (y_1, alpha_1, ..., y_N, alpha_N): the matrices
are block-tridiagonal with 2 x 2 blocks.

A bogie train (`trainss.BogieTrainParameters`) goes through the same pieces:
its bodies add roll phi and rest on bogie frames (y_b, psi_b) through the
secondary suspension, the frames on kinematic wheelsets through the primary;
`coordinate_layout` gives its coordinates (interleaved per car, so the blocks
stay tridiagonal), `force_input` the aerodynamic forces at their height and
`track_input` the track under each wheelset (docs/model.md, The bogie vehicle).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ._arguments import check_params
from ._checks import real_points, real_scalar
from ._limits import banded_bytes, dense_dof_bytes, dense_state_bytes, require_memory
from ._threads import blas_threads_for
from .errors import InputError, InputTypeError
from .parameters import BogieTrainParameters, DimensionlessGroups, TrainParameters

__all__ = ["TERM_GROUPS", "TERM_ALIASES", "TrainMatrices", "BlochBlocks", "SpeedModel", "CoordinateLayout",
           "assemble", "bloch_blocks", "coordinate_layout", "coordinate_names", "first_order", "resolve_terms",
           "force_input", "speed_model", "track_input"]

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


def coordinate_names(n_cars: "int | TrainParameters") -> list[str]:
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
    return _layout(params)


@functools.lru_cache(maxsize=16)
def _layout(params: TrainParameters) -> CoordinateLayout:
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

    def add(key: str, item: int, label: str) -> None:
        index[key][item] = len(names)
        names.append(label)

    def add_bogie(i: int) -> None:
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




@dataclass(frozen=True)
class TrainMatrices:
    """M q'' + C q' + K q = B f for the finite train.

    ``B`` maps the input vector f = (Fy_1, Mz_1, ..., Fy_N, Mz_N) (N, N m; or
    dimensionless forces when ``dimensionless`` is set) to the coordinates.

    Attributes
    ----------
    M, C, K : ndarray, scipy.sparse matrix or casadi matrix
        Mass (kg, kg m^2), damping (N s/m, N m s/rad) and stiffness (N/m,
        N m/rad) matrices, n x n over the coordinates of `layout` (2N for
        the paper's car, interleaved per car).
    B : ndarray or scipy.sparse matrix
        Input matrix, n x 2N: the identity for the paper's car (force and
        moment on each car); for a bogie train Fy_j acts at the aerodynamic
        height, so its column also holds (h_a - h_cg) on phi_j.
    n_cars : int
        Number of cars N.
    dimensionless : DimensionlessGroups or None
        The scales of a dimensionless assembly; None for SI matrices.
    layout : CoordinateLayout or None
        The coordinates (None: the paper's 2N).

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> mats = assemble(preset("sakuma2008-table2", n_cars=2))
    >>> mats.coordinates, mats.K.shape
    (['y[1]', 'alpha[1]', 'y[2]', 'alpha[2]'], (4, 4))
    """

    M: Any
    C: Any
    K: Any
    B: Any
    n_cars: int
    dimensionless: DimensionlessGroups | None = None
    layout: CoordinateLayout | None = None

    @property
    def coordinates(self) -> list[str]:
        return list(self.layout.names) if self.layout is not None else coordinate_names(self.n_cars)


@dataclass(frozen=True)
class BlochBlocks:
    """The d x d blocks of an interior cell of the infinite train.

    M q_j'' + C_- q_{j-1}' + C q_j' + C_+ q_{j+1}' + K_- q_{j-1} + K_0 q_j
    + K_+ q_{j+1} = 0. ``C`` is the cell's own damping block, ``C_minus`` and
    ``C_plus`` couple it to its neighbours through the coupler dampers
    (c_eta, c_theta). The cell is a car: d = 2 (y, alpha) for the paper's
    car; for a bogie train a body with its two bogie frames (d = 7, or fewer
    with ``roll=False`` or ``bogies="fixed"``), or with Jacobs bogies a body
    and the shared bogie behind it (d = 5), in the order of
    `CoordinateLayout.cells`.

    A wave q_j = Q exp(i(omega t - k j)) turns these into the d x d matrices
    C(k), K(k) and D(omega, k) = K(k) - omega^2 M + i omega C(k).

    Attributes
    ----------
    M : ndarray
        Mass block of a cell, d x d.
    C : ndarray
        The cell's own damping block, d x d.
    K_minus, K_0, K_plus : ndarray
        Stiffness blocks coupling the cell to the one ahead, to itself and to
        the one behind, d x d.
    dimensionless : DimensionlessGroups or None
        The scales of dimensionless blocks; None for SI blocks.
    C_minus, C_plus : ndarray
        Damping blocks coupling the cell to the one ahead and the one behind
        (coupler dampers), d x d (default zero).
    coordinates : tuple of str
        The cell's coordinates in order: ``("y", "alpha")`` for the paper's
        car (the default when d = 2); for a bogie car ``"y"``, ``"alpha"``,
        ``"phi"`` of the body and ``"y_b[front]"``, ``"psi_b[front]"``,
        ``"y_b[rear]"``, ``"psi_b[rear]"`` of its frames (a Jacobs cell holds
        the rear frame only), as far as the train has them.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset
    >>> from trainss.model import bloch_blocks
    >>> b = bloch_blocks(preset("sakuma2008-table1-vacuum"))
    >>> bool(np.allclose(b.K_minus, b.K_plus.T))
    True
    """

    M: np.ndarray
    C: np.ndarray
    K_minus: np.ndarray
    K_0: np.ndarray
    K_plus: np.ndarray
    dimensionless: DimensionlessGroups | None = None
    C_minus: np.ndarray | None = None
    C_plus: np.ndarray | None = None
    coordinates: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("C_minus", "C_plus"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.zeros_like(np.asarray(self.M, dtype=float)))
        if self.coordinates is None:
            if self.size != 2:
                raise InputError(f"a {self.size} x {self.size} cell needs the names of its coordinates")
            object.__setattr__(self, "coordinates", ("y", "alpha"))

    @property
    def size(self) -> int:
        """Coordinates per cell d."""
        return int(np.shape(self.M)[0])

    @property
    def has_coupled_damping(self) -> bool:
        """True when C(k) depends on k (coupler dampers).

        Examples
        --------
        >>> from trainss import preset
        >>> from trainss.model import bloch_blocks
        >>> bloch_blocks(preset("sakuma2008-table2", c_eta=1.0e4)).has_coupled_damping
        True
        """
        return bool(np.any(self.C_minus) or np.any(self.C_plus))

    def damping(self, k: ArrayLike, *, with_slope: bool = False):
        """C(k) = C + C_- e^{ik} + C_+ e^{-ik}, shape (n_k, d, d).

        With ``with_slope``, also dC/dk = i (C_- e^{ik} - C_+ e^{-ik}).

        Parameters
        ----------
        k : array_like
            Phase changes per car, rad.
        with_slope : bool
            Also return dC/dk.

        Examples
        --------
        >>> from trainss import preset
        >>> from trainss.model import bloch_blocks
        >>> import numpy as np
        >>> params = preset("sakuma2008-table2")
        >>> C = bloch_blocks(params.replace(c_eta=1.0e4)).damping([0.0])
        >>> # a uniform translation (k = 0) does not stretch the coupler dampers
        >>> bool(np.allclose(C[0, :, 0], bloch_blocks(params).C[:, 0]))
        True
        """
        return _periodic(self.C_minus, self.C, self.C_plus, k, with_slope)

    def stiffness(self, k: ArrayLike, *, with_slope: bool = False):
        """K(k) = K_0 + K_- e^{ik} + K_+ e^{-ik}, shape (n_k, d, d).

        With ``with_slope``, also dK/dk = i (K_- e^{ik} - K_+ e^{-ik}).

        Parameters
        ----------
        k : array_like
            Phase changes per car, rad.
        with_slope : bool
            Also return dK/dk.

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import preset
        >>> from trainss.model import bloch_blocks
        >>> K = bloch_blocks(preset("sakuma2008-table1-vacuum")).stiffness([0.5])
        >>> bool(np.allclose(K[0], K[0].conj().T))  # Hermitian without flow
        True
        """
        return _periodic(self.K_minus, self.K_0, self.K_plus, k, with_slope)

    def dynamic_stiffness(self, omega: ArrayLike, k: ArrayLike) -> np.ndarray:
        """D(omega, k) = K(k) - omega^2 M + i omega C(k), broadcast.

        Parameters
        ----------
        omega : array_like
            Angular frequencies, rad/s (complex allowed).
        k : array_like
            Phase changes per car, rad (complex allowed), broadcast with omega.

        Returns
        -------
        ndarray, shape (n, d, d), complex

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import dispersion, preset
        >>> from trainss.model import bloch_blocks
        >>> params = preset("sakuma2008-table2")
        >>> w = dispersion(params, [1.0]).omega[0, 0]
        >>> D = bloch_blocks(params).dynamic_stiffness(w, 1.0)
        >>> bool(abs(np.linalg.det(D[0])) < 1e-9 * np.linalg.norm(D[0]) ** 2)
        True
        """
        omega, k = np.broadcast_arrays(np.atleast_1d(np.asarray(omega, dtype=complex)),
                                       np.atleast_1d(np.asarray(k, dtype=complex)))
        w = omega[:, None, None]
        return self.stiffness(k) - w * w * self.M + 1j * w * self.damping(k)


def _periodic(minus: np.ndarray, middle: np.ndarray, plus: np.ndarray, k: ArrayLike, with_slope: bool):
    """minus e^{ik} + middle + plus e^{-ik}, stacked over k (n_k, d, d), and its k-derivative if asked."""
    phase = np.exp(1j * np.atleast_1d(np.asarray(k, dtype=complex)))[:, None, None]
    ahead, behind = minus[None] * phase, plus[None] * (1 / phase)
    value = middle[None] + ahead + behind
    return (value, 1j * (ahead - behind)) if with_slope else value


# ---- backends ------------------------------------------------------------------------------
class _NumpyBackend:
    symbolic = False

    @staticmethod
    def vec(x: Any, n: int) -> np.ndarray:
        values = np.asarray(x, dtype=float)
        if values.size == n:  # the common cases first: numpy.broadcast_to costs tens of microseconds
            return values.reshape(n).copy()
        if values.size == 1:
            return np.full(n, float(values.reshape(())))
        return np.broadcast_to(values.ravel(), (n,)).copy()

    @staticmethod
    def concat(parts: list) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(0)

    @staticmethod
    def build(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, n: int, sparse: bool):
        # entries at the same place are summed by bincount, in the same order for both kinds,
        # so sparse and dense matrices are bitwise equal (a COO -> CSR -> dense trip costs 3x)
        keys = rows.astype(np.int64) * n + cols
        if not sparse:
            return np.bincount(keys, weights=vals, minlength=n * n).reshape(n, n)
        places, which = np.unique(keys, return_inverse=True)
        sums = np.bincount(which, weights=vals, minlength=places.size)
        return sp.csr_matrix((sums, (places // n, places % n)), shape=(n, n))


class _CasadiBackend:
    symbolic = True

    def __init__(self, kind):
        self.kind = kind  # casadi.SX or casadi.MX

    def vec(self, x: Any, n: int):
        import casadi

        if isinstance(x, (casadi.SX, casadi.MX, casadi.DM)):
            if x.numel() == 1:
                return casadi.repmat(x, n, 1)
            if x.numel() != n:
                raise InputError(f"symbolic value has {x.numel()} entries; expected 1 or {n}")
            return casadi.reshape(x, n, 1)
        return casadi.DM(_NumpyBackend.vec(x, n))

    def concat(self, parts: list):
        import casadi

        return casadi.vertcat(*parts)

    def build(self, rows, cols, vals, n, sparse):
        mat = self.kind(n, n)
        for k, (r, c) in enumerate(zip(rows.tolist(), cols.tolist())):
            mat[r, c] = mat[r, c] + vals[k]
        return mat


def _backend_for(values: Iterable[Any]):
    try:
        import casadi
    except ImportError:  # pragma: no cover - casadi is a dependency
        return _NumpyBackend()
    kinds = {type(v) for v in values if isinstance(v, (casadi.SX, casadi.MX))}
    if not kinds:
        return _NumpyBackend()
    if len(kinds) > 1:
        raise InputTypeError("do not mix casadi.SX and casadi.MX values")
    return _CasadiBackend(kinds.pop())


class _Pieces:
    """Collects the (row, column, value, speed power) entries of M, C and K.

    A piece of power p contributes ``value * U**p`` to its matrix: the model's
    speed law is exact, term by term, with no differencing.
    """

    def __init__(self, backend, params: TrainParameters | None = None):
        self.backend, self.params = backend, params
        self.parts: dict[str, list[tuple[np.ndarray, np.ndarray, Any, int]]] = {"M": [], "C": [], "K": []}

    def outer(self, matrix: str, coeff: Any, a: Sequence[tuple[np.ndarray, Any]],
              b: Sequence[tuple[np.ndarray, Any]] | None = None, *, power: int = 0) -> None:
        """Add U**power * coeff * a b^T, with a and b lists of (indices, coefficients)."""
        for rows, ca in a:
            for cols, cb in (a if b is None else b):
                self.parts[matrix].append((rows, cols, coeff * ca * cb, power))

    def matrix(self, name: str, n: int, row_scale: np.ndarray, col_scale: np.ndarray, sparse: bool, *,
               speed: float | None = None, power: int | None = None):
        """The matrix at ``speed`` (every piece times speed**power), or the coefficient of U**power."""
        parts = [p for p in self.parts[name] if power is None or p[3] == power]
        be = self.backend
        if not parts:
            return be.build(np.zeros(0, dtype=int), np.zeros(0, dtype=int), be.concat([]), n, sparse)
        rows = np.concatenate([p[0] for p in parts]).astype(int)
        cols = np.concatenate([p[1] for p in parts]).astype(int)
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below
            vals = be.concat([be.vec(v if speed is None else v * np.float64(speed)**pw, len(r))
                              for r, _, v, pw in parts])
            vals = vals * be.vec(col_scale[cols] / row_scale[rows], len(rows))
        if not be.symbolic and not np.all(np.isfinite(vals)):
            raise InputError(f"the {name} matrix of this train is not finite: {self._too_large()} beyond double "
                             "precision (1.8e308) in its products; give values of physical size")
        return be.build(rows, cols, vals, n, sparse)

    def _too_large(self) -> str:
        """The fields (and speed) whose products overflowed, largest first, for the message."""
        if self.params is None:
            return "a value is"
        sizes = {name: float(np.max(np.abs(np.atleast_1d(value)))) for name, value in self.params.to_dict().items()
                 if name != "n_cars" and np.all(np.isfinite(np.atleast_1d(value)))}
        largest = sorted(sizes, key=sizes.get, reverse=True)[:3]
        return ", ".join(f"{name} = {sizes[name]:g}" for name in largest) + " take the entries"


def _values(params: TrainParameters, overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    overrides = dict(overrides or {})
    per_car, per_joint = params.PER_CAR_FIELDS, params.PER_JOINT_FIELDS
    # the springs and dampers (k_..., c_...), not the lengths, masses and heights
    allowed = {name for name in per_car + per_joint if name[:2] in ("k_", "c_")}
    unknown = set(overrides) - allowed
    if unknown:
        raise InputError(f"overrides take per-car/per-joint springs and dampers {sorted(allowed)}, "
                         f"not {sorted(unknown)}")
    values = {name: overrides.get(name, params.per_car(name)) for name in per_car if name in allowed}
    values.update({name: overrides.get(name, params.per_joint(name)) for name in per_joint if name in allowed})
    return values


def _train_pieces(params: TrainParameters, dropped: frozenset[str], values: Mapping[str, Any],
                  backend) -> _Pieces:
    """Every term of M, C and K, each with the power of U it scales with (0, 1 or 2)."""
    n = params.n_cars
    be = backend
    iy = 2 * np.arange(n)
    ia = iy + 1
    l = params.per_car("car_length") / 2.0
    kf, kb, cf, cb = (be.vec(values[k], n) for k in ("k_f", "k_b", "c_f", "c_b"))
    keta, ceta, kth, cth = (be.vec(values[k], n - 1) for k in ("k_eta", "c_eta", "k_theta", "c_theta"))

    a = params.radius
    m0 = params.mass_per_length

    pieces = _Pieces(backend, params)

    # inertia and added mass
    added = params.confinement * params.fluid_mass_per_length if "added_mass" not in dropped else 0.0
    pieces.outer("M", 2 * l * (m0 + added), [(iy, 1.0)])
    pieces.outer("M", 2 * l * (m0 * a * a / 4 + (m0 + added) * l * l / 3), [(ia, 1.0)])

    # supports at zeta = -beta l* (front) and +beta l* (back)
    s_front = [(iy, 1.0), (ia, -params.beta * l)]
    s_back = [(iy, 1.0), (ia, params.beta * l)]
    for matrix, front, back in (("K", kf, kb), ("C", cf, cb)):
        pieces.outer(matrix, front, s_front)
        pieces.outer(matrix, back, s_back)

    # couplers: delta = (y_j + l_j alpha_j) - (y_{j+1} - l_{j+1} alpha_{j+1}), phi = alpha_{j+1} - alpha_j
    if n > 1:
        g = [(iy[:-1], 1.0), (ia[:-1], l[:-1]), (iy[1:], -1.0), (ia[1:], l[1:])]
        h = [(ia[1:], 1.0), (ia[:-1], -1.0)]
        for matrix, translational, rotational in (("K", keta, kth), ("C", ceta, cth)):
            pieces.outer(matrix, translational, g)
            pieces.outer(matrix, rotational, h)

    _fluid_pieces(pieces, params, dropped, l, [(iy, 1.0)], [(ia, 1.0)])
    return pieces


def _fluid_pieces(pieces: _Pieces, params: TrainParameters, dropped: frozenset[str], half: np.ndarray,
                  lateral: list[tuple[np.ndarray, Any]], yaw: list[tuple[np.ndarray, Any]]) -> None:
    """The fluid terms of every car but the added mass (docs/model.md), each with its power of U.

    Every fluid load is lateral and distributed along the cylinder's axis. ``lateral`` is the
    index/coefficient vector of each car's axis displacement: y_j for the paper's car, and
    y_j + (h_a - h_cg) phi_j for a body that rolls (where a load acts and where the
    displacement it depends on is read alike); ``yaw`` is that of alpha_j.
    """
    n = params.n_cars
    l = half
    ia = yaw[0][0]
    a = params.radius
    M0 = params.fluid_mass_per_length
    chi = params.confinement
    rho_a = params.rho_f * a
    still_air = params.still_air_velocity()
    on = lambda group: group not in dropped  # noqa: E731

    # distributed fluid forces on every car; the friction speed is C_N U + c V0
    if on("friction_damping"):
        for power, speed in ((1, params.C_N), (0, still_air)):
            if speed:
                pieces.outer("C", 2 * l * rho_a * speed, lateral, power=power)
                pieces.outer("C", (2 * l**3 / 3) * rho_a * speed, yaw, power=power)
    if on("coriolis"):
        pieces.outer("C", 2 * chi * M0 * l, lateral, yaw, power=1)
        pieces.outer("C", -2 * chi * M0 * l, yaw, lateral, power=1)
    if on("friction_stiffness"):
        pieces.outer("K", -2 * l * rho_a * ((1 - params.gamma) * params.C_T - params.C_N),
                     lateral, yaw, power=2)
    if on("munk"):
        pieces.outer("K", -2 * chi * M0 * l, yaw, power=2)

    # end cars: momentum-flux corrections at the nose (zeta = -l*) and tail (zeta = +l*)
    head, tail = np.array([0]), np.array([n - 1])
    nose_vec = _of_cars(lateral, head) + [(ia[head], -l[head])]
    tail_vec = _of_cars(lateral, tail) + [(ia[tail], l[tail])]
    if on("nose"):
        coeff = (1 - params.f_n) * chi * M0
        pieces.outer("C", -coeff, nose_vec, power=1)
        pieces.outer("K", -coeff, nose_vec, [(ia[head], 1.0)], power=2)
    if on("tail"):
        coeff = (1 - params.f_t) * chi * M0
        pieces.outer("C", coeff, tail_vec, power=1)
        pieces.outer("K", coeff, tail_vec, [(ia[tail], 1.0)], power=2)
    half_density_area = 0.5 * params.rho_f * math.pi * a * a  # times U^2: the dynamic pressure force
    if on("base_drag"):
        pieces.outer("K", -half_density_area * params.C_b, _of_cars(lateral, tail), [(ia[tail], 1.0)], power=2)
    if on("form_drag"):
        pieces.outer("K", -half_density_area * params.C_D, _of_cars(lateral, head), [(ia[head], 1.0)], power=2)


def _of_cars(vector: list[tuple[np.ndarray, Any]], cars: np.ndarray) -> list[tuple[np.ndarray, Any]]:
    """The entries of a per-car index/coefficient vector that belong to ``cars``."""
    return [(indices[cars], coeff if np.ndim(coeff) == 0 else coeff[cars]) for indices, coeff in vector]


def _bogie_pieces(params: BogieTrainParameters, dropped: frozenset[str], values: Mapping[str, Any],
                  backend) -> _Pieces:
    """Every term of a bogie train's M, C and K (docs/model.md, The bogie vehicle)."""
    layout = _layout(params)
    n = params.n_cars
    be = backend
    cars = np.arange(n)
    iy, ia, ip = layout.y, layout.alpha, layout.phi
    jy, jpsi = layout.bogie_y, layout.bogie_psi
    free = layout.n_bogies > 0
    l = params.per_car("car_length") / 2.0
    h_cg = layout.cg_height
    m_c = params.per_car("body_mass")
    per_car = {k: be.vec(values[k], n) for k in ("k_f", "k_b", "c_f", "c_b", "k_yaw_sec", "c_yaw_sec",
                                                 "k_roll_sec", "c_roll_sec")}
    per_joint = {k: be.vec(values[k], n - 1) for k in ("k_eta", "c_eta", "k_theta", "c_theta",
                                                       "k_roll_joint", "c_roll_joint")}
    pieces = _Pieces(backend, params)

    # inertia of the bodies and frames, and the fluid's added mass on the cylinder's axis
    aero = [(iy, 1.0)] + ([(ip, params.aero_height - h_cg)] if ip is not None else [])
    pieces.outer("M", m_c, [(iy, 1.0)])
    pieces.outer("M", params.per_car("body_yaw_inertia"), [(ia, 1.0)])
    if ip is not None:
        pieces.outer("M", params.per_car("body_roll_inertia"), [(ip, 1.0)])
        # the weight on the air springs (at h_sz) tips a rolled body: an inverted pendulum
        pieces.outer("K", -m_c * params.gravity * (h_cg - params.air_spring_height), [(ip, 1.0)])
    if free:
        pieces.outer("M", params.bogie_mass, [(jy, 1.0)])
        pieces.outer("M", params.bogie_yaw_inertia, [(jpsi, 1.0)])
    if "added_mass" not in dropped:
        added = params.confinement * params.fluid_mass_per_length
        pieces.outer("M", 2 * l * added, aero)
        pieces.outer("M", 2 * l * added * l * l / 3, [(ia, 1.0)])

    # secondary suspension between each body end and its bogie frame (a held frame: the ground)
    for side, bogie, _, share in layout.attachments():
        k_lat, c_lat = (per_car["k_f"], per_car["c_f"]) if side == "front" else (per_car["k_b"], per_car["c_b"])
        pieces.outer("K", share * k_lat, layout.secondary(side, params.secondary_height))
        pieces.outer("C", share * c_lat, layout.secondary(side, params.secondary_damper_height))
        relative_yaw = [(ia, 1.0)] + ([(jpsi[bogie], -1.0)] if free else [])
        pieces.outer("K", share * per_car["k_yaw_sec"], relative_yaw)
        pieces.outer("C", share * per_car["c_yaw_sec"], relative_yaw)
        if ip is not None:  # bogie frames do not roll: the roll elements act on phi alone
            pieces.outer("K", share * per_car["k_roll_sec"], [(ip, 1.0)])
            pieces.outer("C", share * per_car["c_roll_sec"], [(ip, 1.0)])

    # primary suspension from each frame to its kinematic wheelsets (the track is the input)
    if free:
        wheelset = layout.wheelset_bogie
        lateral = [(jy[wheelset], 1.0), (jpsi[wheelset], layout.wheelset_xi)]
        pieces.outer("K", params.k_prim_lat, lateral)
        pieces.outer("C", params.c_prim_lat, lateral)
        pieces.outer("K", params.k_prim_yaw, [(jpsi[wheelset], 1.0)])
        pieces.outer("C", params.c_prim_yaw, [(jpsi[wheelset], 1.0)])

    # couplers at h_c: delta = w_j(+l*_j, h_c) - w_{j+1}(-l*_{j+1}, h_c), yaw and roll differences
    if n > 1:
        ahead, behind = cars[:-1], cars[1:]
        g = layout.body_point(ahead, l[:-1], params.coupler_height) + [
            (indices, -coeff) for indices, coeff in layout.body_point(behind, -l[1:], params.coupler_height)]
        h = [(ia[1:], 1.0), (ia[:-1], -1.0)]
        for matrix, lateral_k, yaw_k, roll_k in (("K", "k_eta", "k_theta", "k_roll_joint"),
                                                 ("C", "c_eta", "c_theta", "c_roll_joint")):
            pieces.outer(matrix, per_joint[lateral_k], g)
            pieces.outer(matrix, per_joint[yaw_k], h)
            if ip is not None:
                pieces.outer(matrix, per_joint[roll_k], [(ip[1:], 1.0), (ip[:-1], -1.0)])

    _fluid_pieces(pieces, params, dropped, l, aero, [(ia, 1.0)])
    return pieces



def _pieces_for(params: TrainParameters, without: Iterable[str] | str, sparse: bool,
                overrides: Mapping[str, Any] | None) -> _Pieces:
    dropped = resolve_terms(without)
    values = _values(params, overrides)
    backend = _backend_for(values.values())
    if sparse and backend.symbolic:
        raise InputError("sparse=True needs numeric values, not CasADi symbols")
    build = _bogie_pieces if isinstance(params, BogieTrainParameters) else _train_pieces
    with np.errstate(over="ignore", invalid="ignore"):  # `_Pieces.matrix` refuses what overflowed
        return build(params, dropped, values, backend)


def _require_assembly_memory(params: TrainParameters, sparse: bool, states: bool = False) -> int:
    """The number of coordinates, once the train's matrices are known to fit in memory."""
    check_params(params)
    n = params.n_cars
    ndof = _ndof(params)
    if sparse:
        # the estimate is per car of the paper's (2 coordinates); a bogie car counts as ndof/2 of them
        require_memory(f"the sparse matrices of a {n}-car train", banded_bytes(math.ceil(ndof / 2)))
    elif states:
        require_memory(f"the dense {2 * ndof}-state model of a {n}-car train", dense_state_bytes(2 * ndof))
    else:
        require_memory(f"the dense {ndof} x {ndof} matrices of a {n}-car train", dense_dof_bytes(ndof))
    return ndof


def _ndof(params: TrainParameters) -> int:
    """The number of coordinates (before any layout is built: a long train's is large)."""
    n = params.n_cars
    if not isinstance(params, BogieTrainParameters):
        return 2 * n
    bogies = 0 if params.bogies == "fixed" else (n + 1 if params.jacobs else 2 * n)
    return (3 if params.roll else 2) * n + 2 * bogies


def force_input(params: TrainParameters, sparse: bool = False) -> Any:
    """The input matrix B of the generalized forces Fy, Mz.

    B maps f = (Fy_1, Mz_1, ..., Fy_N, Mz_N) to the coordinates: ndof x 2N.

    The identity for the paper's car. A bogie train's Fy_j acts on the
    cylinder's axis at the height h_a (``aero_height``), so it also rolls the
    body: its column is e_y + (h_a - h_cg) e_phi; Mz_j's is e_alpha.

    Parameters
    ----------
    params : TrainParameters
        The train.
    sparse : bool
        A ``scipy.sparse`` CSR matrix instead of an ndarray.

    Returns
    -------
    ndarray or scipy.sparse matrix

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.model import force_input
    >>> force_input(BogieTrainParameters(n_cars=1, bogies="fixed")).round(3).tolist()
    [[1.0, 0.0], [0.0, 1.0], [0.408, 0.0]]
    """
    check_params(params)
    n = params.n_cars
    if not isinstance(params, BogieTrainParameters):
        return sp.identity(2 * n, format="csr") if sparse else np.eye(2 * n)
    layout = _layout(params)
    cars = np.arange(n)
    rows = [layout.y, layout.alpha]
    cols = [2 * cars, 2 * cars + 1]
    vals = [np.ones(n), np.ones(n)]
    if layout.phi is not None:
        rows.append(layout.phi)
        cols.append(2 * cars)
        vals.append(params.aero_height - layout.cg_height)
    B = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(layout.ndof, 2 * n))
    return B if sparse else B.toarray()


def track_input(params: BogieTrainParameters) -> tuple[np.ndarray, np.ndarray]:
    """The track's input matrices B_K, B_C on a bogie train.

    The track's generalized force is B_K u + B_C u'.

    Every wheelset is kinematic: it follows the track, u_w = (y_t, psi_t), its
    lateral position (m) and yaw (rad; the track's direction dy/dx). The
    primary suspension then pushes its bogie frame with k_prim_lat and
    c_prim_lat on (y_t, y_t') laterally (and xi times that in yaw, xi = -/+ a
    the wheelset's place on the frame), and with k_prim_yaw and c_prim_yaw on
    (psi_t, psi_t') in yaw. The matrices act on bogie rows only and do not
    depend on the speed.

    Parameters
    ----------
    params : BogieTrainParameters
        A train with ``bogies="free"``.

    Returns
    -------
    B_K, B_C : ndarray, shape (ndof, 2 n_wheelsets)
        Columns (y_t[1], psi_t[1], y_t[2], psi_t[2], ...), wheelsets from the
        head (`CoordinateLayout.wheelset_x`).

    Examples
    --------
    >>> from trainss import BogieTrainParameters
    >>> from trainss.model import track_input
    >>> B_K, B_C = track_input(BogieTrainParameters(n_cars=1))
    >>> B_K.shape, float(B_K[3, 0]), float(B_C[3, 0])   # y_b[1] feels k_prim_lat and c_prim_lat of y_t[1]
    ((7, 8), 30000000.0, 20000.0)
    """
    check_params(params)
    if not isinstance(params, BogieTrainParameters) or params.bogies != "free":
        raise InputError("track_input needs a BogieTrainParameters train with bogies='free' (wheelsets on bogie "
                         "frames); the paper's car and held frames (bogies='fixed') have no track input")
    layout = _layout(params)
    bogie, xi = layout.wheelset_bogie, layout.wheelset_xi
    columns = np.arange(layout.n_wheelsets)
    matrices = []
    for lateral, yaw in ((params.k_prim_lat, params.k_prim_yaw), (params.c_prim_lat, params.c_prim_yaw)):
        B = np.zeros((layout.ndof, 2 * layout.n_wheelsets))
        B[layout.bogie_y[bogie], 2 * columns] = lateral
        B[layout.bogie_psi[bogie], 2 * columns] = xi * lateral
        B[layout.bogie_psi[bogie], 2 * columns + 1] = yaw
        matrices.append(B)
    return matrices[0], matrices[1]


def assemble(params: TrainParameters, *, without: Iterable[str] | str = (),
             dimensionless: DimensionlessGroups | bool | None = None, sparse: bool = False,
             overrides: Mapping[str, Any] | None = None) -> TrainMatrices:
    """Assemble M, C, K and the input matrix B of the finite train.

    Parameters
    ----------
    params : TrainParameters
        The train.
    without : iterable of str
        Term groups (or aliases) to switch off; see the module docstring.
    dimensionless : DimensionlessGroups or bool, optional
        Return the matrices of Part 2's dimensionless equations, on the scales
        of the given groups (``True``: ``params.dimensionless()``): lengths
        (y, and a bogie train's frame y_b) over a, angles (alpha, phi, psi_b)
        as they are, time tau = Omega0 t, force rows and inputs Fy over
        k0 a, moment rows and inputs Mz over k0 a^2 (docs/model.md).
    sparse : bool
        Return ``scipy.sparse`` CSR matrices (numpy values only).
    overrides : mapping, optional
        Per-car or per-joint values that replace the fields of ``params``,
        e.g. CasADi symbols ``{"c_f": casadi.SX.sym("c_f", N)}``; the matrices
        are then CasADi matrices of the same kind.

    Returns
    -------
    TrainMatrices
        M, C, K and B at the speed ``params.U``.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset
    >>> from trainss.model import assemble
    >>> mats = assemble(preset("sakuma2008-table1-vacuum", n_cars=3))
    >>> mats.M.shape, bool(np.allclose(mats.K, mats.K.T))
    ((6, 6), True)
    """
    ndof = _require_assembly_memory(params, sparse)
    if dimensionless is True:
        dimensionless = params.dimensionless()
    elif dimensionless is False:
        dimensionless = None
    pieces = _pieces_for(params, without, sparse, overrides)

    # scaling to Part 2's dimensionless form: q = S_q qbar, t = tau/Omega0, forces / S_f
    n = params.n_cars
    B = force_input(params, sparse)
    if dimensionless is None:
        q_scale = f_scale = np.ones(ndof)
        omega0 = 1.0
    else:
        g0 = dimensionless
        # lengths (y, y_b) over a, angles as they are; a length's equation is a force's, an angle's a moment's
        layout = _layout(params)
        length = np.zeros(ndof, dtype=bool)
        length[np.concatenate([layout.y, layout.bogie_y])] = True
        q_scale = np.where(length, g0.a, 1.0)
        f_scale = np.where(length, g0.k0 * g0.a, g0.k0 * g0.a**2)
        B = _scaled(B, f_scale, np.tile([g0.k0 * g0.a, g0.k0 * g0.a**2], n))
        omega0 = g0.time_scale
    U = params.U
    M = pieces.matrix("M", ndof, f_scale, q_scale * omega0**2, sparse, speed=U)
    C = pieces.matrix("C", ndof, f_scale, q_scale * omega0, sparse, speed=U)
    K = pieces.matrix("K", ndof, f_scale, q_scale, sparse, speed=U)
    return TrainMatrices(M=M, C=C, K=K, B=B, n_cars=n, dimensionless=dimensionless,
                         layout=_layout(params) if isinstance(params, BogieTrainParameters) else None)


def _scaled(B: Any, row_scale: np.ndarray, col_scale: np.ndarray) -> Any:
    """diag(1/row_scale) B diag(col_scale), dense or sparse: an input matrix on dimensionless scales."""
    if sp.issparse(B):
        B = B.tocoo()
        return sp.csr_matrix((B.data * col_scale[B.col] / row_scale[B.row], (B.row, B.col)), shape=B.shape)
    return B * col_scale[None, :] / row_scale[:, None]


# ---- the first-order form ------------------------------------------------------------------
def first_order(mats: TrainMatrices) -> tuple[Any, Any]:
    """State matrices (A, B) of x = (q, q'): x' = A x + B f.

    A = [[0, I], [-M^-1 K, -M^-1 C]] and B = [[0], [M^-1 B]]: the one
    first-order form of the toolbox (`SpeedModel.state_coefficients` writes
    A(U) through the same helper).

    Parameters
    ----------
    mats : TrainMatrices
        M, C, K, B of M q'' + C q' + K q = B f, e.g. from `assemble`: numpy
        or ``scipy.sparse`` (A and B are then dense ndarrays), or CasADi
        matrices for any of them (e.g. ``C`` a function of design
        variables). With CasADi, a numeric M is inverted once and a symbolic
        M solved by ``casadi.solve``; A (or B) is a CasADi matrix when a
        matrix it depends on is one, else an ndarray.

    Returns
    -------
    A : ndarray or casadi matrix, (4N, 4N)
    B : ndarray or casadi matrix, (4N, number of inputs)

    Examples
    --------
    >>> import casadi
    >>> from trainss import preset
    >>> from trainss.model import assemble, first_order
    >>> A, B = first_order(assemble(preset("sakuma2008-table2", n_cars=2)))
    >>> A.shape, B.shape
    ((8, 8), (8, 4))
    >>> mats = assemble(preset("sakuma2008-table2", n_cars=2),
    ...                 overrides={"c_f": casadi.SX.sym("c_f", 2)})
    >>> A_sym, B_num = first_order(mats)
    >>> type(A_sym).__name__, A_sym.shape, type(B_num).__name__
    ('SX', (8, 8), 'ndarray')
    """
    if _symbolic(mats.M, mats.C, mats.K, mats.B):
        return _symbolic_first_order(mats)
    n = mats.M.shape[0]
    require_memory(f"the dense {2 * n}-state model of a {n // 2}-car train", dense_state_bytes(2 * n))
    M, C, K, Bq = (np.asarray(m.toarray() if hasattr(m, "toarray") else m, dtype=float)
                   for m in (mats.M, mats.C, mats.K, mats.B))
    solve = _mass_solver(M)
    return _state_form(solve, C, K), np.vstack([np.zeros_like(Bq), solve(Bq)])


def _mass_solver(M: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """X -> M^-1 X for a numeric M, factorized once."""
    diagonal = np.diag(M)
    if np.array_equal(M, np.diag(diagonal)) and np.all(diagonal != 0):
        # no term couples two coordinates' accelerations: M^-1 X scales the rows of X
        return lambda X: X / diagonal[:, None]
    lu = scipy.linalg.lu_factor(M)
    return lambda X: scipy.linalg.lu_solve(lu, X)


def _state_form(solve: Callable[[Any], Any], C: Any, K: Any, *, velocities: bool = True,
                eye: Callable[[int], Any] = np.eye) -> Any:
    """[[0, I], [-M^-1 K, -M^-1 C]] (without the velocity identity: [[0, 0], ...]); C None is zero."""
    n = K.shape[0]
    zero = np.zeros((n, n))
    return _block([[zero, eye(n) if velocities else zero],
                   [-solve(K), zero if C is None else -solve(C)]])


def _block(rows: list[list[Any]]) -> Any:
    """`numpy.block`, or its CasADi form when an entry is a CasADi matrix."""
    if not any(_symbolic(entry) for row in rows for entry in row):
        return np.block(rows)
    import casadi

    return casadi.vertcat(*(casadi.horzcat(*row) for row in rows))


def _symbolic(*matrices: Any) -> bool:
    """Whether any of the matrices is a CasADi matrix (SX, MX or DM)."""
    return any(type(m).__module__.startswith("casadi") for m in matrices)


def _symbolic_first_order(mats: TrainMatrices) -> tuple[Any, Any]:
    import casadi

    M, C, K, Bq = (m.toarray() if hasattr(m, "toarray") and not _symbolic(m) else m
                   for m in (mats.M, mats.C, mats.K, mats.B))
    if isinstance(M, (casadi.SX, casadi.MX)) and M.is_constant():  # e.g. assembled with symbolic dampers
        M = np.array(casadi.DM(M))
    if isinstance(M, (casadi.SX, casadi.MX)):
        def solve(X: Any) -> Any:
            return casadi.solve(M, X if _symbolic(X) else casadi.DM(X))
    else:
        inverse = np.linalg.inv(np.asarray(M, dtype=float))

        def solve(X: Any) -> Any:
            return casadi.mtimes(casadi.DM(inverse), X) if _symbolic(X) else inverse @ np.asarray(X, dtype=float)
    lower = solve(Bq)
    # a CasADi identity is sparse: a dense one would fill, e.g., the Kronecker form of a Lyapunov equation
    eye = casadi.DM.eye if _symbolic(C, K) else np.eye
    return _state_form(solve, C, K, eye=eye), _block([[np.zeros(lower.shape)], [lower]])


_LARGEST_ENTRY = 1e300  # a state-matrix entry beyond this leaves LAPACK no room (its norms overflow)


@dataclass(frozen=True, eq=False)
class SpeedModel:
    """The exact speed polynomial of the train's M, C and K.

    C(U) = C0 + U C1 and K(U) = K0 + U K1 + U^2 K2 (SI: N s/m and N/m per
    coordinate pair; the coefficients of U carry one more 1/(m/s) each). Every
    coefficient is assembled term by term by the same code as `assemble`, so
    ``matrices(U)`` equals ``assemble(params.replace(U=U))`` to rounding.

    Attributes
    ----------
    M, C0, C1, K0, K1, K2, B : ndarray or scipy.sparse matrix (2N x 2N)
        The speed polynomial's coefficients and the input matrix.
    params : TrainParameters
        The train (its ``U`` is not used).
    without : tuple of str
        The term groups switched off.

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import preset, speed_model
    >>> from trainss.model import assemble
    >>> params = preset("sakuma2008-table2")
    >>> family = speed_model(params)
    >>> bool(np.allclose(family.matrices(150.0).K, assemble(params.replace(U=150.0)).K))
    True
    >>> family.eigenvalues([0.0, 100.0, 200.0]).shape
    (3, 20)
    """

    M: Any
    C0: Any
    C1: Any
    K0: Any
    K1: Any
    K2: Any
    B: Any
    params: TrainParameters
    without: tuple[str, ...] = ()

    @property
    def n_cars(self) -> int:
        """Number of cars N."""
        return self.params.n_cars

    @property
    def layout(self) -> CoordinateLayout:
        """The coordinates of the matrices (`coordinate_layout` of ``params``)."""
        return _layout(self.params)

    def matrices(self, U: float) -> TrainMatrices:
        """M, C(U), K(U) and B at the speed ``U`` (m/s, >= 0).

        Parameters
        ----------
        U : float
            Train speed, m/s.

        Returns
        -------
        TrainMatrices

        Examples
        --------
        >>> from trainss import preset, speed_model
        >>> mats = speed_model(preset("sakuma2008-table2", n_cars=2)).matrices(50.0)
        >>> mats.C.shape
        (4, 4)
        """
        U = real_scalar("U", U, low=0.0, unit="m/s")
        return TrainMatrices(M=self.M, C=self.C0 + U * self.C1, K=self.K0 + U * self.K1 + (U * U) * self.K2,
                             B=self.B, n_cars=self.n_cars,
                             layout=self.layout if isinstance(self.params, BogieTrainParameters) else None)

    def state_coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """First-order coefficients A0, A1, A2 of A(U).

        A(U) = A0 + U A1 + U^2 A2 is the state matrix of x = (q, q'), computed
        once per speed model and kept.

        Returns
        -------
        tuple of ndarray, each (4N, 4N)

        Examples
        --------
        >>> from trainss import preset, speed_model
        >>> A0, A1, A2 = speed_model(preset("sakuma2008-table2", n_cars=1)).state_coefficients()
        >>> A0.shape, bool((A2[:, 2:] == 0).all())
        ((4, 4), True)
        """
        return self._state_coefficients

    @functools.cached_property
    def _state_coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        M, C0, C1, K0, K1, K2 = (_dense_float(m, "state_coefficients") for m in
                                 (self.M, self.C0, self.C1, self.K0, self.K1, self.K2))
        # A(U) is linear in C(U) and K(U): the same first-order form of each coefficient, with the
        # velocity identity in A0 only (one factorization of M for all three)
        solve = _mass_solver(M)
        return (_state_form(solve, C0, K0), _state_form(solve, C1, K1, velocities=False),
                _state_form(solve, None, K2, velocities=False))

    @functools.cached_property
    def _coefficient_sizes(self) -> tuple[float, ...]:
        """The largest entries of A0, A1 and A2 (a map's global check asks at every solve)."""
        return tuple(float(np.max(np.abs(A), initial=0.0)) for A in self._state_coefficients)

    def _representable(self, name: str, speeds: Any) -> np.ndarray:
        """The speeds, refused (`trainss.InputError`) where A(U) would overflow double precision."""
        grid = np.atleast_1d(np.asarray(speeds, dtype=float))
        sizes = self._coefficient_sizes
        with np.errstate(over="ignore"):
            bound = sizes[0] + grid * sizes[1] + grid * grid * sizes[2]
        too_fast = ~(bound < _LARGEST_ENTRY)
        if too_fast.any():
            raise InputError(f"{name} = {float(grid[too_fast][0])!r} m/s is too fast for this train: its state "
                             "matrix A(U) = A0 + U A1 + U^2 A2 overflows double precision")
        return grid

    def state_matrix(self, U: float) -> np.ndarray:
        """A(U) = A0 + U A1 + U^2 A2, shape (4N, 4N), at one speed.

        Parameters
        ----------
        U : float
            Train speed, m/s (>= 0).

        Returns
        -------
        ndarray

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import preset, speed_model
        >>> from trainss.model import assemble, first_order
        >>> params = preset("sakuma2008-table2", n_cars=2)
        >>> A = speed_model(params).state_matrix(60.0)
        >>> bool(np.allclose(A, first_order(assemble(params.replace(U=60.0)))[0]))
        True
        """
        U = float(self._representable("U", real_scalar("U", U, low=0.0, unit="m/s"))[0])
        A0, A1, A2 = self._state_coefficients
        return A0 + U * A1 + (U * U) * A2

    def state_matrices(self, speeds: ArrayLike) -> np.ndarray:
        """A(U) stacked over speeds, shape (n_speeds, 4N, 4N).

        Parameters
        ----------
        speeds : array_like
            Speeds, m/s (>= 0).

        Returns
        -------
        ndarray

        Examples
        --------
        >>> from trainss import preset, speed_model
        >>> speed_model(preset("sakuma2008-table2", n_cars=1)).state_matrices([0.0, 10.0]).shape
        (2, 4, 4)
        """
        grid = self._representable("speeds", real_points("speeds", speeds, low=0.0, unit="m/s"))
        A0, A1, A2 = self._state_coefficients
        u = grid[:, None, None]
        return A0[None] + u * A1[None] + (u * u) * A2[None]

    def eigenvalues(self, speeds: ArrayLike) -> np.ndarray:
        """Eigenvalues of A(U) at every speed, by stacked LAPACK calls.

        Parameters
        ----------
        speeds : array_like
            Speeds, m/s (>= 0).

        Returns
        -------
        ndarray, shape (n_speeds, 4N), complex
            Eigenvalues s (1/s) at each speed, in LAPACK's order (no tracking;
            see `trainss.eigen_loci` for mode-tracked loci).

        Examples
        --------
        >>> import numpy as np
        >>> from trainss import preset, speed_model
        >>> s = speed_model(preset("sakuma2008-table2", n_cars=1)).eigenvalues([102.3])
        >>> bool(np.all(s.real < 0))
        True
        """
        grid = self._representable("speeds", real_points("speeds", speeds, low=0.0, unit="m/s"))
        A0, A1, A2 = self._state_coefficients
        size = A0.shape[0]
        out = np.empty((grid.size, size), dtype=complex)
        chunk = max(1, _STACK_ENTRIES // (size * size))
        with blas_threads_for(size):
            for start in range(0, grid.size, chunk):
                u = grid[start:start + chunk, None, None]
                out[start:start + chunk] = np.linalg.eigvals(A0[None] + u * A1[None] + (u * u) * A2[None])
        return out


# Stacked eigen-solves hold at most this many float entries of A(U) at once (32 MB).
_STACK_ENTRIES = 2**22


def _dense_float(m: Any, what: str) -> np.ndarray:
    if hasattr(m, "toarray"):
        m = m.toarray()
    try:
        return np.asarray(m, dtype=float)
    except (TypeError, ValueError):
        raise InputTypeError(f"{what} needs numeric matrices; this speed model holds symbols "
                        "(built with CasADi overrides)") from None


def speed_model(params: TrainParameters, *, without: Iterable[str] | str = (), sparse: bool = False,
                overrides: Mapping[str, Any] | None = None) -> SpeedModel:
    """The exact speed polynomial of the train's matrices.

    Parameters
    ----------
    params : TrainParameters
        The train (its ``U`` is not used).
    without : iterable of str
        Term groups (or aliases) to switch off; see `trainss.model`.
    sparse : bool
        Hold the coefficients as ``scipy.sparse`` CSR matrices (long trains).
    overrides : mapping, optional
        Per-car or per-joint values replacing fields of ``params``, as in
        `assemble` (CasADi symbols give CasADi coefficients; those enter only
        C0 and K0, since no spring or damper depends on the speed).

    Returns
    -------
    SpeedModel

    Examples
    --------
    >>> from trainss import preset, speed_model
    >>> family = speed_model(preset("sakuma2008-table1-air", n_cars=3))
    >>> float(abs(family.K1).max())  # no stiffness term is linear in U in this model
    0.0
    """
    ndof = _require_assembly_memory(params, sparse, states=not sparse)
    pieces = _pieces_for(params, without, sparse, overrides)
    ones = np.ones(ndof)
    coeff = {f"{name}{power}": pieces.matrix(name, ndof, ones, ones, sparse, power=power)
             for name, power in (("C", 0), ("C", 1), ("K", 0), ("K", 1), ("K", 2))}
    return SpeedModel(M=pieces.matrix("M", ndof, ones, ones, sparse, power=0), B=force_input(params, sparse),
                      params=params, without=tuple(sorted(resolve_terms(without))), **coeff)


def bloch_blocks(params: TrainParameters, *, without: Iterable[str] | str = (),
                 dimensionless: DimensionlessGroups | bool | None = None) -> BlochBlocks:
    """The unit-cell blocks of the infinite train.

    Built from the same pieces as `assemble`.

    They are read off the middle car of a three-car train with the end-car terms
    off, so the infinite and finite models cannot drift apart.

    Parameters
    ----------
    params : TrainParameters
        A uniform train (identical cars and joints); ``n_cars`` is ignored.
    without : iterable of str or str
        Term groups to drop (see `resolve_terms`).
    dimensionless : DimensionlessGroups or bool, optional
        Blocks of the dimensionless equations on these scales (``True``:
        ``params.dimensionless()``), as in `assemble`.

    Examples
    --------
    >>> from trainss import preset
    >>> from trainss.model import bloch_blocks
    >>> blocks = bloch_blocks(preset("sakuma2008-table1-vacuum"))
    >>> float(blocks.K_plus[0, 0]) == -9.8e3
    True
    """
    check_params(params)
    if not params.is_uniform:
        raise InputError("the Bloch (infinite-train) blocks need identical cars and joints; "
                         "per-car or per-joint tuples were given")
    three = params.replace(n_cars=3)
    mats = assemble(three, without=tuple(resolve_terms(without) | set(TERM_ALIASES["end_terms"])),
                    dimensionless=dimensionless)
    first, middle, last = (coordinate_layout(three).cell(j) for j in range(3))
    # a Jacobs train's first cell also holds the leading bogie, which the middle cell does not touch
    assert not np.any(mats.K[np.ix_(middle, first[:-middle.size])])
    first = first[-middle.size:]
    # no term couples the accelerations of neighbouring cells
    assert not np.any(mats.M[np.ix_(middle, first)]) and not np.any(mats.M[np.ix_(middle, last)])

    def block(X: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return X[np.ix_(middle, cols)]

    return BlochBlocks(M=block(mats.M, middle), C=block(mats.C, middle), K_minus=block(mats.K, first),
                       K_0=block(mats.K, middle), K_plus=block(mats.K, last), dimensionless=mats.dimensionless,
                       C_minus=block(mats.C, first), C_plus=block(mats.C, last),
                       coordinates=_cell_coordinates(coordinate_layout(three), middle))


def _cell_coordinates(layout: CoordinateLayout, cell: np.ndarray) -> tuple[str, ...]:
    """Names of the middle car's cell coordinates without their car or bogie numbers (`BlochBlocks`)."""
    side = {}
    for name, bogies in (("front", layout.front_bogie), ("rear", layout.rear_bogie)):
        if layout.n_bogies:
            side[int(layout.bogie_y[bogies[1]])] = side[int(layout.bogie_psi[bogies[1]])] = name
    return tuple(f"{layout.names[i].split('[')[0]}[{side[i]}]" if i in side else layout.names[i].split("[")[0]
                 for i in cell)
