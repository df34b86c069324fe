"""The one first-order form of the model (`first_order`: numpy, sparse or CasADi)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg

from .._limits import dense_state_bytes, require_memory
from .matrices import TrainMatrices

__all__ = ["first_order"]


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
    solve = mass_solver(M)
    return state_form(solve, C, K), np.vstack([np.zeros_like(Bq), solve(Bq)])


def mass_solver(M: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """X -> M^-1 X for a numeric M, factorized once."""
    diagonal = np.diag(M)
    if np.array_equal(M, np.diag(diagonal)) and np.all(diagonal != 0):
        # no term couples two coordinates' accelerations: M^-1 X scales the rows of X
        return lambda X: X / diagonal[:, None]
    lu = scipy.linalg.lu_factor(M)
    return lambda X: scipy.linalg.lu_solve(lu, X)


def state_form(solve: Callable[[Any], Any], C: Any, K: Any, *, velocities: bool = True,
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
        M = np.array(casadi.evalf(M))  # (casadi.DM takes an SX but not an MX)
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
    return state_form(solve, C, K, eye=eye), _block([[np.zeros(lower.shape)], [lower]])
