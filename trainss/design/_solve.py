"""Solving a damper design: starting points, IPOPT with cutting planes, and the refined grid.

The stability margin max Re(s) <= -sigma is not smooth, so it is handled by
cutting planes: the NLP is solved, the eigenvalues are checked with the one
eigen-solver (`trainss._critical.eigensystem`), and every eigenvalue that
violates the margin adds the linearisation of its real part (first-order
eigenvalue perturbation, w^H dA v / w^H v) as a linear constraint before the
next solve. A start whose cuts do not bring it into the margin is discarded;
when no start succeeds, `trainss.DesignError` is raised with IPOPT's and the
margin's status: a violating point is never returned as an optimum.

The peak objective covers a band of speeds from a grid (semi-infinite): the
fine grid's worst speed is added to the design grid until the grid's peak is
the band's. The comfort objective's quadrature nodes come from the baseline's
modes; they are checked against the converged response at the optimum and
rebuilt there until the two agree.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._critical import eigensystem
from ..errors import DesignError
from ..model import TrainMatrices, assemble, coordinate_layout, first_order
from ..solvers import harmonic_response
from ._objectives import comfort_functions
from ._real_form import real_form, real_form_rows, squared_amplitudes
from .problem import REFERENCE_DAMPING, DamperProblem, with_functions

_ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
_MAX_CUT_ROUNDS = 8
_MAX_REFINEMENTS = 4
_REFINE_RTOL = 1e-3
_FINE_SPEEDS = 201
_COMFORT_FINE_SPEEDS = 41


@dataclass(frozen=True)
class Attempt:
    """One start's outcome: the point, its objective, IPOPT's status and the cuts it took."""

    x: np.ndarray
    objective: float
    status: str
    iterations: int
    cuts: int
    margin_ok: bool

    @property
    def accepted(self) -> bool:
        """IPOPT accepted the point and it meets the stability margin."""
        return self.status in _ACCEPTED and self.margin_ok


def _scaled_bounds(problem: DamperProblem) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the scaled decision vector."""
    lower = np.concatenate([np.full(b.count, problem.bounds[b.name][0]) / b.scale for b in problem.blocks])
    upper = np.concatenate([np.full(b.count, problem.bounds[b.name][1]) / b.scale for b in problem.blocks])
    return lower, upper


def _budget_weights(problem: DamperProblem) -> np.ndarray:
    """N s/m of the budget per unit of each scaled decision variable."""
    return np.concatenate([b.weight * b.scale for b in problem.blocks])


def _margin_cuts(problem: DamperProblem, x: np.ndarray, target: float):
    """Linearised constraints Re s(x_k) + g (x - x_k) <= target for violating eigenvalues."""
    M_inv = np.linalg.inv(problem.functions["M"])
    dC = problem.functions["dC"]   # the dampers' part of C: the same at every train speed
    n = M_inv.shape[0]
    cuts = []
    for train in problem.margin_trains(problem.to_values(x)):
        A, _ = first_order(assemble(train))
        eigs, left, right = eigensystem(A, left=True)
        for k in np.flatnonzero((eigs.real > target) & (eigs.imag >= 0)):
            v, w = right[:, k], left[:, k]
            # dA/dx_e has only the block -M^-1 dC_e in the (velocity, velocity) position
            dA_v = -np.einsum("ij,jke,k->ie", M_inv, dC, v[n:])
            grad = (w[n:].conj() @ dA_v / (w.conj() @ v)).real
            cuts.append((float(eigs[k].real), grad, x.copy()))
    return cuts


def _simultaneous_squares(opti, problem: DamperProblem, x, x0: np.ndarray):
    """Squared amplitudes with the responses as NLP unknowns and the real-form solve as constraints."""
    import casadi as ca

    M, K = problem.functions["M"], problem.functions["K"]
    n = M.shape[0]
    layout = coordinate_layout(problem.params)
    C = problem.functions["C"](x)
    C_start = np.asarray(problem.functions["C"](x0))
    phasors = problem.functions["phasors"]
    # the start: the steady states at x0, from the one harmonic solver
    start = real_form_rows(harmonic_response(
        TrainMatrices(M=M, C=C_start, K=K, B=np.eye(n), n_cars=problem.params.n_cars), problem.omega, phasors))
    squares = []
    for omega, f, q_start in zip(problem.omega, phasors, start.T):
        Z = K - omega**2 * M
        # equilibrate the rows (N vs N m) by their largest entry at the start
        rows = np.tile(1.0 / np.maximum(np.abs(Z).max(axis=1), omega * np.abs(C_start).max(axis=1)), 2)
        q = opti.variable(2 * n)
        opti.subject_to(ca.mtimes(ca.diag(ca.DM(rows)), ca.mtimes(real_form(ca.DM(Z), omega, C), q))
                        == ca.DM(rows * np.concatenate([f.real, f.imag])))
        opti.set_initial(q, q_start)
        squares.append(squared_amplitudes(q, layout, problem.yaw_weight))
    return ca.vertcat(*squares), float(np.max(squared_amplitudes(start, layout, problem.yaw_weight)))


def _solve_once(problem: DamperProblem, x0: np.ndarray, cuts: list, max_iter: int, formulation: str):
    """One IPOPT solve from ``x0`` with the cuts so far: (x, objective, status, iterations)."""
    import casadi as ca

    opti = ca.Opti()
    x = opti.variable(problem.size)
    lower, upper = _scaled_bounds(problem)
    x0 = np.clip(x0, lower, upper)
    if problem.objective in ("peak", "comfort"):
        t = opti.variable()
        opti.minimize(t)
        if formulation == "simultaneous":
            squares, t_start = _simultaneous_squares(opti, problem, x, x0)
        else:
            squares = problem.functions["amp2"](x)
            t_start = float(np.max(np.asarray(problem.functions["amp2"](x0))))
        opti.subject_to(squares <= t)
        opti.set_initial(t, t_start)
        value = t
    else:
        value = problem.functions["h2sq"](x)
        opti.minimize(value)
    opti.subject_to(opti.bounded(lower, x, upper))
    for i, j, ratio in problem.tie_pairs:
        opti.subject_to(x[i] == ratio * x[j])
    if problem.budget is not None:
        weights = _budget_weights(problem) / REFERENCE_DAMPING
        opti.subject_to(ca.dot(ca.DM(weights), x) <= problem.budget / REFERENCE_DAMPING)
    for s0, grad, xk in cuts:
        opti.subject_to(s0 + ca.dot(ca.DM(grad), x - ca.DM(xk)) <= -problem.sigma * (1 + 1e-3) - 1e-6)
    opti.set_initial(x, x0)
    opti.solver("ipopt", {"print_time": False},
                {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": 1e-10})
    try:
        sol = opti.solve()
        stats, found = sol.stats(), sol.value
    except RuntimeError:
        stats, found = opti.stats(), opti.debug.value
    # IPOPT may relax bounds by round-off; the design is the point inside them
    x_found = np.clip(np.atleast_1d(np.asarray(found(x), dtype=float)).ravel(), lower, upper)
    return (x_found, float(found(value)), stats.get("return_status", "unknown failure"),
            int(stats.get("iter_count", 0)))


def _attempt(problem: DamperProblem, x0: np.ndarray, max_iter: int, formulation: str) -> Attempt:
    """Solve from ``x0``, adding margin cuts until the optimum meets the margin (or rounds run out)."""
    cuts: list = []
    iterations = 0
    target = -problem.sigma
    for _ in range(_MAX_CUT_ROUNDS):
        x, value, status, iters = _solve_once(problem, x0, cuts, max_iter, formulation)
        iterations += iters
        if status not in _ACCEPTED:
            return Attempt(x, value, status, iterations, len(cuts), False)
        new = _margin_cuts(problem, x, target)
        if not new:
            return Attempt(x, value, status, iterations, len(cuts), True)
        cuts += new
        x0 = x
    return Attempt(x, value, "stability margin violated", iterations, len(cuts), False)


def starting_points(problem: DamperProblem, starts: int, seed: int) -> list[np.ndarray]:
    """The baseline, an even split of the budget, then seeded random splits."""
    rng = np.random.default_rng(seed)
    points = [problem.to_vector(problem.baseline_values())]
    lower, upper = _scaled_bounds(problem)
    weights = _budget_weights(problem)
    share = np.ones(problem.size)
    while len(points) < starts:
        if problem.budget is None:
            x = lower + (upper - lower) * (0.5 if len(points) == 1 else rng.uniform(size=problem.size))
        else:
            # spend 95 % of what the lower bounds leave of the budget: evenly, then at random
            spare = problem.budget - weights @ lower
            x = np.minimum(lower + 0.95 * spare * share / (weights * share.sum()), upper)
            share = rng.dirichlet(np.ones(problem.size))
        points.append(x)
    return points


def solve(problem: DamperProblem, points: Sequence[np.ndarray], max_iter: int,
          formulation: str) -> tuple[Attempt, tuple[str, ...]]:
    """The best accepted attempt from ``points`` and every start's status; `DesignError` if none is."""
    attempts = [_attempt(problem, x0, max_iter, formulation) for x0 in points]
    statuses = tuple(a.status for a in attempts)
    accepted = [a for a in attempts if a.accepted]
    if not accepted:
        raise DesignError(f"no start gave an accepted optimum that meets the stability margin "
                          f"sigma = {problem.sigma} 1/s; statuses: {', '.join(statuses)}; more starts, a "
                          "smaller sigma or a larger budget may give one", statuses)
    return min(accepted, key=lambda a: a.objective), statuses


def fine_speeds(problem: DamperProblem) -> np.ndarray:
    """The fine grid over the problem's band that checks the design grid (and draws the curves)."""
    lo, hi = problem.band_mps
    count = _COMFORT_FINE_SPEEDS if problem.objective == "comfort" else _FINE_SPEEDS
    return np.linspace(lo, hi, count) if hi > lo else np.array([lo])


def refined(problem: DamperProblem, best: Attempt, fine: np.ndarray, max_iter: int,
            formulation: str) -> tuple[DamperProblem, Attempt, int]:
    """The problem, its optimum and the number of refinements once the grid holds the band's worst case."""
    refinements = 0
    # semi-infinite band: add the fine grid's worst speed until the grid's peak is the band's
    while problem.objective == "peak" and refinements < _MAX_REFINEMENTS:
        values = problem.to_values(best.x)
        fine_peak = problem.amplitudes_numpy(values, fine).max(axis=1)
        grid_peak = problem.amplitudes(values).max()
        if fine_peak.max() <= grid_peak * (1 + _REFINE_RTOL):
            break
        # the refined grid stays strictly increasing
        problem = problem.with_speeds(np.unique(np.append(problem.speeds_mps, fine[np.argmax(fine_peak)])))
        best, _ = solve(problem, [best.x], max_iter, formulation)
        refinements += 1
    # comfort: the quadrature's nodes come from the baseline's modes; check them against the converged
    # response at the optimum and rebuild them there (and add the worst speed) until they agree
    while problem.objective == "comfort" and refinements < _MAX_REFINEMENTS:
        rebuilt = _comfort_refined(problem, problem.to_values(best.x), fine)
        if rebuilt is None:
            break
        problem = rebuilt
        best, _ = solve(problem, [best.x], max_iter, formulation)
        refinements += 1
    return problem, best, refinements


def _comfort_refined(problem: DamperProblem, values: Mapping[str, Any], fine: np.ndarray):
    """The comfort problem with nodes for ``values``' train and the fine grid's worst speed added,
    or None when the quadrature and the design speeds already give the converged worst case."""
    exact_fine = problem.amplitudes_numpy(values, fine).max(axis=1)
    exact_grid = problem.amplitudes_numpy(values).max()
    approx = problem.amplitudes(values).max()
    if abs(approx / exact_grid - 1) <= _REFINE_RTOL * 5 and exact_fine.max() <= exact_grid * (1 + _REFINE_RTOL):
        return None
    speeds = problem.speeds_mps
    if exact_fine.max() > exact_grid * (1 + _REFINE_RTOL):
        speeds = np.unique(np.append(speeds, fine[np.argmax(exact_fine)]))
    rebuilt = problem.with_speeds(speeds)
    return with_functions(rebuilt, comfort_functions(rebuilt, problem.train(values), density=1.0))

