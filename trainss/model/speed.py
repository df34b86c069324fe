"""The speed polynomial of a train (`speed_model`, `SpeedModel`) and its Bloch blocks (`bloch_blocks`)."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._arguments import check_params
from .._checks import real_points, real_scalar
from .._threads import blas_threads_for
from ..errors import InputError, InputTypeError
from ..parameters import BogieTrainParameters, DimensionlessGroups, TrainParameters
from ._pieces import pieces_for
from .assembly import assemble, force_input, require_assembly_memory
from .first_order_form import mass_solver, state_form
from .layout import TERM_ALIASES, CoordinateLayout, coordinate_layout, layout_of, resolve_terms
from .matrices import BlochBlocks, TrainMatrices

__all__ = ["SpeedModel", "bloch_blocks", "speed_model"]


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
        return layout_of(self.params)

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
        solve = mass_solver(M)
        return (state_form(solve, C0, K0), state_form(solve, C1, K1, velocities=False),
                state_form(solve, None, K2, velocities=False))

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
    ndof = require_assembly_memory(params, sparse, states=not sparse)
    pieces = pieces_for(params, without, sparse, overrides)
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
