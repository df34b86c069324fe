"""The one assembly path of M, C, K, B (`assemble`) and the input matrices (`force_input`, `track_input`)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._arguments import check_params
from .._limits import banded_bytes, dense_dof_bytes, dense_state_bytes, require_memory
from ..errors import InputError
from ..parameters import BogieTrainParameters, DimensionlessGroups, TrainParameters
from ._pieces import pieces_for
from .layout import layout_of
from .matrices import TrainMatrices

__all__ = ["assemble", "force_input", "track_input"]


def require_assembly_memory(params: TrainParameters, sparse: bool, states: bool = False) -> int:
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
    layout = layout_of(params)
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
    layout = layout_of(params)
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
    ndof = require_assembly_memory(params, sparse)
    if dimensionless is True:
        dimensionless = params.dimensionless()
    elif dimensionless is False:
        dimensionless = None
    pieces = pieces_for(params, without, sparse, overrides)

    # scaling to Part 2's dimensionless form: q = S_q qbar, t = tau/Omega0, forces / S_f
    n = params.n_cars
    B = force_input(params, sparse)
    if dimensionless is None:
        q_scale = f_scale = np.ones(ndof)
        omega0 = 1.0
    else:
        g0 = dimensionless
        # lengths (y, y_b) over a, angles as they are; a length's equation is a force's, an angle's a moment's
        layout = layout_of(params)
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
                         layout=layout_of(params) if isinstance(params, BogieTrainParameters) else None)


def _scaled(B: Any, row_scale: np.ndarray, col_scale: np.ndarray) -> Any:
    """diag(1/row_scale) B diag(col_scale), dense or sparse: an input matrix on dimensionless scales."""
    if sp.issparse(B):
        # scipy-stubs narrow issparse to the empty SparseABC, not the sparse matrix it is
        B = B.tocoo()  # type: ignore[attr-defined]
        return sp.csr_matrix((B.data * col_scale[B.col] / row_scale[B.row], (B.row, B.col)), shape=B.shape)
    return B * col_scale[None, :] / row_scale[:, None]
