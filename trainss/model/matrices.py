"""The assembled matrices of a finite train (`TrainMatrices`) and of its periodic unit cell (`BlochBlocks`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..parameters import DimensionlessGroups
from .layout import CoordinateLayout, coordinate_names

__all__ = ["TrainMatrices", "BlochBlocks"]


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
        C_minus, C_plus = self.C_minus, self.C_plus
        assert C_minus is not None and C_plus is not None  # __post_init__ fills them in
        return _periodic(C_minus, self.C, C_plus, k, with_slope)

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
