"""The damper design's CasADi functions of the scaled decision vector x.

- `casadi_damping`: C(x) from `trainss.model.assemble` with symbolic dampers
  (the equations exist once), the numeric M and K, and dC/dx.
- `peak_functions`: squared car amplitudes at every force speed, one real-form
  solve each (`_real_form`).
- `h2_functions`: the squared H2 norm from the Lyapunov equation
  A P + P A^T + B B^T = 0 solved as one linear system (Kronecker form), A and
  B from `trainss.model.first_order`.
- `comfort_functions`: squared W_d-weighted RMS floor accelerations at every
  train speed, by the quadrature of `trainss.comfort_quadrature`.

Each takes a `DamperProblem` and returns a dict that `with_functions` adds to
the problem's read-only ``functions``.
"""

from __future__ import annotations

import dataclasses
import math
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..buffeting import comfort_quadrature
from ..forcing import generalized_forces
from ..model import TrainMatrices, assemble, first_order
from ..parameters import TrainParameters
from ._real_form import LINEAR_SOLVER, numpy_amplitudes, real_form, squared_amplitudes

if TYPE_CHECKING:  # the problem is built from these functions (problem.py imports this module)
    from .problem import DamperProblem

COMFORT_GRID_DENSITY = 0.5
"""Frequency-grid density of the comfort quadrature at the baseline's modes (1.0 once refined)."""


def casadi_damping(params: TrainParameters, blocks: Sequence[Any]):
    """C(x) as a CasADi function of the scaled decision vector, the numeric M, K and dC/dx.

    ``blocks`` are the problem's (`DamperProblem.blocks`); dC (2N, 2N, size)
    is the dampers' part of C, the same at every train speed.
    """
    import casadi as ca

    size = sum(b.count for b in blocks)
    xs = ca.SX.sym("x", size)
    overrides = {b.name: xs[b.start:b.stop] * ca.DM(b.scale) for b in blocks}
    overrides = {k: (v[0] if v.numel() == 1 else v) for k, v in overrides.items()}
    mats = assemble(params, overrides=overrides)
    C_fun = ca.Function("C", [xs], [mats.C])
    jac = ca.Function("dC", [xs], [ca.jacobian(ca.vec(mats.C), xs)])
    n = 2 * params.n_cars
    dC = np.asarray(jac(np.zeros(size))).reshape(n, n, size, order="F")
    return C_fun, np.asarray(ca.DM(mats.M)), np.asarray(ca.DM(mats.K)), dC


def peak_functions(problem: DamperProblem, C_fun: Any, M: np.ndarray, K: np.ndarray) -> dict:
    """``amp2``: the squared car amplitudes at every force speed (over ``amp_ref``^2), and the phasors."""
    import casadi as ca

    params = problem.params
    n = 2 * params.n_cars
    phasors = generalized_forces(params, problem.force, speeds=problem.speeds_mps)
    baseline = numpy_amplitudes(params, problem.force, problem.speeds_mps, problem.yaw_weight)
    amp_ref = float(baseline.max()) or 1.0
    x = ca.MX.sym("x", problem.size)
    C = C_fun(x)
    squares = []
    for omega, f in zip(problem.omega, phasors / amp_ref):
        q = ca.solve(real_form(ca.DM(K - omega**2 * M), omega, C), ca.DM(np.concatenate([f.real, f.imag])),
                     LINEAR_SOLVER)
        squares.append(squared_amplitudes(q, n, problem.yaw_weight))
    return {"amp2": ca.Function("amp2", [x], [ca.vertcat(*squares)]), "amp_ref": amp_ref,
            "phasors": phasors / amp_ref}


def channel_indices(n_cars: int, groups: Sequence[str], names: Sequence[str]) -> np.ndarray:
    """Indices of the signal groups ``groups`` (of ``names``, interleaved per car) on every car."""
    offsets = {name: i for i, name in enumerate(names)}
    return np.sort(np.concatenate([2 * np.arange(n_cars) + offsets[g] for g in groups]))


def h2_functions(problem: DamperProblem) -> dict:
    """``h2sq``: the squared H2 norm from ``h2_inputs`` to ``h2_outputs`` (over ``h2_ref``^2)."""
    import casadi as ca

    functions = problem.functions
    M, K = functions["M"], functions["K"]
    n = M.shape[0]
    inputs = channel_indices(problem.params.n_cars, problem.h2_inputs, ("Fy", "Mz"))
    outputs = channel_indices(problem.params.n_cars, problem.h2_outputs, ("y", "alpha"))
    x = ca.MX.sym("x", problem.size)
    A, B = first_order(TrainMatrices(M=M, C=functions["C"](x), K=K, B=np.eye(n)[:, inputs],
                                     n_cars=problem.params.n_cars))
    Cy = np.zeros((outputs.size, 2 * n))
    Cy[np.arange(outputs.size), outputs] = 1.0
    eye = ca.DM.eye(2 * n)
    lyapunov = ca.kron(eye, A) + ca.kron(A, eye)  # vec(A P + P A^T) for column-major vec(P)
    p = ca.solve(lyapunov, ca.DM(-(B @ B.T).ravel(order="F")), LINEAR_SOLVER)
    h2sq = ca.dot(ca.DM((Cy.T @ Cy).ravel(order="F")), p)
    h2sq_fun = ca.Function("h2sq", [x], [h2sq])
    baseline = float(h2sq_fun(problem.to_vector(problem.baseline_values())))
    ref = math.sqrt(baseline) if baseline > 0 else 1.0
    return {"h2sq": ca.Function("h2sq", [x], [h2sq / ref**2]), "h2_ref": ref}


def comfort_functions(problem: DamperProblem, nodes_from: TrainParameters,
                      density: float = COMFORT_GRID_DENSITY) -> dict:
    """Squared W_d-weighted RMS of the chosen cars' floor points at every train speed (CasADi),
    on the quadrature nodes of ``nodes_from``'s modes."""
    import casadi as ca

    quad = comfort_quadrature(nodes_from, problem.force, problem.speeds_mps, grid_density=density)
    cars = problem.comfort_cars
    ref = float(quad.a_wd_rms(problem.params)[:, cars].max()) or 1.0
    n = 2 * problem.params.n_cars
    zeta = quad.position_zeta_m[:, cars]                     # (P, n_chosen)
    x = ca.MX.sym("x", problem.size)
    squares = []
    for U, omega, phasors, weights in zip(quad.speeds_mps, quad.omega, quad.phasors, quad.weights):
        C_fun, M, K, _ = casadi_damping(problem.params.replace(U=float(U)), problem.blocks)
        C = C_fun(x)
        total = 0
        for w, f, weight in zip(omega, phasors, weights / ref**2):
            q = ca.solve(real_form(ca.DM(K - w**2 * M), w, C), ca.DM(np.concatenate([f.real, f.imag])),
                         LINEAR_SOLVER)
            y_r, a_r, y_i, a_i = (q[start:stop:2][cars.tolist()]
                                  for start, stop in ((0, n), (1, n), (n, 2 * n), (n + 1, 2 * n)))
            floor = [(y_r + ca.DM(z) * a_r) ** 2 + (y_i + ca.DM(z) * a_i) ** 2 for z in zeta]
            total = total + weight * ca.horzcat(*floor)       # (n_chosen, P): car-major like numpy
        squares.append(ca.vec(total.T))
    return {"amp2": ca.Function("amp2", [x], [ca.vertcat(*squares)]), "amp_ref": ref, "quadrature": quad}


def with_functions(problem: DamperProblem, functions: Mapping) -> DamperProblem:
    """A copy of the (frozen) problem whose CasADi functions include ``functions``."""
    return dataclasses.replace(problem, functions=MappingProxyType({**problem.functions, **functions}))
