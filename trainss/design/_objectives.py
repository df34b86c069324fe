"""The damper design's CasADi functions of the scaled decision vector x.

- `casadi_damping`: C(x) from `trainss.model.assemble` with symbolic dampers
  (the equations exist once), the numeric M and K, and dC/dx.
- `peak_functions`: squared car amplitudes at every force speed, one real-form
  solve each (`_real_form`), the generalized forces put on the coordinates by
  `trainss.model.force_input` (a bogie train's Fy also rolls its body).
- `h2_functions`: the squared H2 norm from the Lyapunov equation
  A P + P A^T + B B^T = 0 solved as one linear system (Kronecker form), A and
  B from `trainss.model.first_order`, the output channels the layout's.
- `comfort_functions`: squared W_d-weighted RMS floor accelerations at every
  train speed: for the paper's car by the quadrature of
  `trainss.comfort_quadrature`; for a bogie train by `RideQuadrature`, fixed
  nodes of `trainss.ride_response`'s grid under independent sources (the
  buffeting field, the track).

Each takes a `DamperProblem` and returns a dict that
`trainss.design.problem.with_functions` adds to the problem's read-only
``functions``. The problem is built from these functions (``problem`` imports
this module), so they read it through `DesignProblem`, the part of
`DamperProblem` they need, and this module imports nothing of ``problem``.
"""

from __future__ import annotations

import functools
import math
import operator
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
import scipy.integrate

from ..buffeting import BuffetingForce, comfort_quadrature
from ..comfort import weighting_gain
from ..errors import InputError
from ..forcing import TravellingForce, generalized_forces
from ..model import TrainMatrices, assemble, coordinate_layout, first_order, force_input, track_input
from ..parameters import BogieTrainParameters, TrainParameters
from ..ride import BuffetingSource, ride_response
from ..track import TrackIrregularity
from ._real_form import LINEAR_SOLVER, numpy_amplitudes, real_form, squared_amplitudes


class DesignBlock(Protocol):
    """One design variable's slice of the decision vector (`trainss.design.problem`'s blocks)."""

    @property
    def name(self) -> str: ...

    @property
    def start(self) -> int: ...

    @property
    def count(self) -> int: ...

    @property
    def stop(self) -> int: ...

    @property
    def scale(self) -> np.ndarray: ...


class DesignProblem(Protocol):
    """What the objective functions read of a damper problem: `trainss.design.problem.DamperProblem` is one.

    Package-internal: the problem is built from these functions, so they name it by its shape.
    """

    @property
    def params(self) -> TrainParameters: ...

    @property
    def force(self) -> TravellingForce | BuffetingForce: ...

    @property
    def speeds_mps(self) -> np.ndarray: ...

    @property
    def yaw_weight(self) -> float: ...

    @property
    def h2_inputs(self) -> tuple[str, ...]: ...

    @property
    def h2_outputs(self) -> tuple[str, ...]: ...

    @property
    def track(self) -> TrackIrregularity | None: ...

    @property
    def blocks(self) -> Sequence[DesignBlock]: ...

    @property
    def functions(self) -> Mapping[str, Any]: ...

    @property
    def size(self) -> int: ...

    @property
    def omega(self) -> np.ndarray: ...

    @property
    def comfort_cars(self) -> np.ndarray: ...

    def baseline_values(self) -> dict[str, Any]: ...

    def to_vector(self, values: Mapping[str, Any]) -> np.ndarray: ...


COMFORT_GRID_DENSITY = 0.5
"""Frequency-grid density of the comfort quadrature at the baseline's modes (1.0 once refined)."""


def casadi_damping(params: TrainParameters, blocks: Sequence[DesignBlock]):
    """C(x) as a CasADi function of the scaled decision vector, the numeric M, K and dC/dx.

    ``blocks`` are the problem's (`DamperProblem.blocks`); dC (ndof, ndof, size)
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
    n = coordinate_layout(params).ndof
    dC = np.asarray(jac(np.zeros(size))).reshape(n, n, size, order="F")
    return C_fun, np.asarray(ca.DM(mats.M)), np.asarray(ca.DM(mats.K)), dC


def peak_functions(problem: DesignProblem, C_fun: Any, M: np.ndarray, K: np.ndarray) -> dict:
    """``amp2``: the squared car amplitudes at every force speed (over ``amp_ref``^2), and the phasors.

    The ``phasors`` are the generalized forces on the coordinates (n_speeds, ndof).
    """
    import casadi as ca

    params, force = problem.params, problem.force
    assert isinstance(force, TravellingForce)  # the peak and H2 objectives' force (damper_problem checks it)
    layout = coordinate_layout(params)
    forces = generalized_forces(params, force, speeds=problem.speeds_mps)
    phasors = forces @ force_input(params).T
    baseline = numpy_amplitudes(params, force, problem.speeds_mps, problem.yaw_weight)
    amp_ref = float(baseline.max()) or 1.0
    x = ca.MX.sym("x", problem.size)
    C = C_fun(x)
    squares = []
    for omega, f in zip(problem.omega, phasors / amp_ref):
        q = ca.solve(real_form(ca.DM(K - omega**2 * M), omega, C), ca.DM(np.concatenate([f.real, f.imag])),
                     LINEAR_SOLVER)
        squares.append(squared_amplitudes(q, layout, problem.yaw_weight))
    return {"amp2": ca.Function("amp2", [x], [ca.vertcat(*squares)]), "amp_ref": amp_ref,
            "phasors": phasors / amp_ref}


def output_groups(params: TrainParameters) -> tuple[str, ...]:
    """The H2 objective's output groups of the train: its bodies' y, alpha (and a rolling body's phi).

    Examples
    --------
    >>> from trainss import BogieTrainParameters, preset
    >>> from trainss.design._objectives import output_groups
    >>> output_groups(preset("sakuma2008-table2")), output_groups(BogieTrainParameters())
    (('y', 'alpha'), ('y', 'alpha', 'phi'))
    """
    return ("y", "alpha") if coordinate_layout(params).phi is None else ("y", "alpha", "phi")


def channel_indices(n_cars: int, groups: Sequence[str], names: Sequence[str]) -> np.ndarray:
    """Indices of the signal groups ``groups`` (of ``names``, interleaved per car) on every car."""
    offsets = {name: i for i, name in enumerate(names)}
    return np.sort(np.concatenate([len(names) * np.arange(n_cars) + offsets[g] for g in groups]))


def h2_functions(problem: DesignProblem) -> dict:
    """``h2sq``: the squared H2 norm from ``h2_inputs`` to ``h2_outputs`` (over ``h2_ref``^2)."""
    import casadi as ca

    functions = problem.functions
    M, K = functions["M"], functions["K"]
    n = M.shape[0]
    params = problem.params
    layout = coordinate_layout(params)
    inputs = channel_indices(params.n_cars, problem.h2_inputs, ("Fy", "Mz"))
    # the outputs are coordinates read by name from the layout (a bogie car's body among its frames)
    outputs = np.sort(np.concatenate([getattr(layout, group) for group in problem.h2_outputs]))
    x = ca.MX.sym("x", problem.size)
    A, B = first_order(TrainMatrices(M=M, C=functions["C"](x), K=K, B=force_input(params)[:, inputs],
                                     n_cars=params.n_cars))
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


def comfort_sources(params: TrainParameters, force: BuffetingForce, track: TrackIrregularity | None) -> dict:
    """The independent random sources of a bogie train's comfort objective, by name.

    The buffeting field (unless it is zero, e.g. in vacuum) and the track (when given).
    """
    sources: dict = {}
    if force.variance(params) > 0:
        sources["buffeting"] = force
    if track is not None:
        sources["track"] = track
    return sources


@dataclass(frozen=True, eq=False)
class RideQuadrature:
    """Fixed nodes of a bogie train's W_d-weighted floor accelerations under independent sources.

    At each train speed U: the frequency grid f_k (Hz) that `trainss.ride_response`
    chose for the train the nodes were built for (around its modes and over the
    sources' bands); the generalized forces F_k (n_f, ndof, columns) of every
    source's spectral factor L (S = L L^H, one column per rank of each source:
    `trainss.model.force_input` L for the buffeting field, (B_K + i omega B_C) L
    for the track, `trainss.model.track_input`); and the weights w_k (n_f,):
    Simpson's rule on the grid times |W_d(f_k)|^2. The W_d-weighted mean square
    of the floor point P is sum_k w_k sum_columns |R(omega_k) Z(omega_k)^-1 F_k|^2,
    Z = K - omega^2 M + i omega C, R = -omega^2 P - g e_phi the accelerometer's
    reading (docs/model.md). On these nodes it equals `trainss.ride_response`
    given ``f_hz`` = the nodes (the same Simpson rule on the same PSD values).

    Attributes
    ----------
    speeds_mps : ndarray
        Train speeds U, m/s.
    f_hz : tuple of ndarray
        The nodes at each speed, Hz.
    forces : tuple of ndarray
        Generalized forces (n_f, ndof, columns) at each speed, complex.
    weights : tuple of ndarray
        Weights (n_f,) at each speed, Hz (Simpson's on a graded grid; a few
        may be slightly negative where the spacing changes fast, as in the
        integral `trainss.ride_response` takes).
    sources : mapping
        The sources by name (`comfort_sources`).
    position_zeta_m : ndarray
        The floor points zeta along each car, m, (3, N): front pivot, centre, rear pivot.
    """

    speeds_mps: np.ndarray
    f_hz: tuple
    forces: tuple
    weights: tuple
    sources: Mapping
    position_zeta_m: np.ndarray

    def a_wd_rms(self, params: TrainParameters) -> np.ndarray:
        """W_d-weighted RMS on these nodes by `trainss.ride_response`, m/s^2 (speed, car, position).

        Parameters
        ----------
        params : BogieTrainParameters
            The train (its dampers may differ from the one the nodes came from).
        """
        return np.array([ride_response(params, dict(self.sources), [float(U)], f_hz=f, keep_psd=False,
                                       en12299=False).combined.a_wd_rms_mps2[0]
                         for U, f in zip(self.speeds_mps, self.f_hz)])


def ride_quadrature(params: BogieTrainParameters, sources: Mapping, speeds: np.ndarray,
                    density: float) -> RideQuadrature:
    """Nodes, generalized forces and weights of ``params``' ride response grid at each speed."""
    grids = ride_response(params, dict(sources), speeds, grid_density=density, keep_psd=True, en12299=False)
    layout = coordinate_layout(params)
    B_f = force_input(params)
    track_rows = track_input(params) if layout.n_wheelsets else None
    assert grids.psd_f_hz is not None  # kept: keep_psd=True
    nodes, forces, weights = [], [], []
    for U, row, stable in zip(speeds, grids.psd_f_hz, grids.stable):
        if not stable:
            raise InputError(f"the train is unstable at U = {U:g} m/s (largest real part "
                             f"{float(np.max(grids.spectral_abscissa)):.3g} 1/s): no stationary response to weight")
        f = row[np.isfinite(row)]
        p = params.replace(U=float(U))
        omega = 2 * np.pi * f
        columns = []
        for source in sources.values():
            if isinstance(source, BuffetingForce):
                columns.append(np.einsum("ij,fjr->fir", B_f, BuffetingSource(source).input_factor(p, f)))
            else:
                assert track_rows is not None  # a track source needs wheelsets (damper_problem checks it)
                B_K, B_C = track_rows
                rate = B_K[None] + 1j * omega[:, None, None] * B_C[None]
                columns.append(rate @ source.input_factor(p, f))
        # Simpson's rule is linear in the values: its weights are its integrals of the unit vectors
        simpson = scipy.integrate.simpson(np.eye(f.size), x=f, axis=-1)
        nodes.append(f)
        forces.append(np.concatenate(columns, axis=2))
        weights.append(simpson * weighting_gain(f) ** 2)
    zeta = np.array([layout.front_zeta, np.zeros(params.n_cars), layout.rear_zeta])
    return RideQuadrature(speeds_mps=np.asarray(speeds, dtype=float), f_hz=tuple(nodes), forces=tuple(forces),
                          weights=tuple(weights), sources=MappingProxyType(dict(sources)), position_zeta_m=zeta)


def _floor_rows(params: BogieTrainParameters, cars: np.ndarray, zeta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P (displacement at the floor points) and G (-g phi) rows, car-major over (car, point)."""
    layout = coordinate_layout(params)
    P = np.stack([layout.rows(layout.body_point(cars, zeta[p, cars], params.floor_height))
                  for p in range(zeta.shape[0])], axis=1).reshape(-1, layout.ndof)
    G = np.zeros_like(P)
    if layout.phi is not None:
        G[np.arange(P.shape[0]), np.repeat(layout.phi[cars], zeta.shape[0])] = -params.gravity
    return P, G


def _ride_comfort_functions(problem: DesignProblem, params: BogieTrainParameters, force: BuffetingForce,
                            nodes_from: BogieTrainParameters, density: float) -> dict:
    """`comfort_functions` of a bogie train ``params`` (the problem's) under the field ``force`` (its)."""
    import casadi as ca

    sources = comfort_sources(params, force, problem.track)
    quad = ride_quadrature(nodes_from, sources, problem.speeds_mps, density)
    cars = problem.comfort_cars
    ref = float(quad.a_wd_rms(params)[:, cars].max()) or 1.0
    P, G = _floor_rows(params, cars, quad.position_zeta_m)
    n = P.shape[1]
    x = ca.MX.sym("x", problem.size)
    squares = []
    for U, f, forces, weights in zip(quad.speeds_mps, quad.f_hz, quad.forces, quad.weights):
        C_fun, M, K, _ = casadi_damping(problem.params.replace(U=float(U)), problem.blocks)
        C = C_fun(x)
        total = 0
        for w, F, weight in zip(2 * np.pi * f, forces, weights / ref**2):
            q = ca.solve(real_form(ca.DM(K - w**2 * M), w, C), ca.DM(np.concatenate([F.real, F.imag])),
                         LINEAR_SOLVER)
            reading = ca.DM(-w**2 * P + G)
            a_r, a_i = ca.mtimes(reading, q[:n, :]), ca.mtimes(reading, q[n:, :])
            total = total + weight * ca.sum2(a_r**2 + a_i**2)
        squares.append(total)
    return {"amp2": ca.Function("amp2", [x], [ca.vertcat(*squares)]), "amp_ref": ref, "quadrature": quad}


def comfort_functions(problem: DesignProblem, nodes_from: TrainParameters,
                      density: float = COMFORT_GRID_DENSITY) -> dict:
    """Squared W_d-weighted RMS of the chosen cars' floor points at every train speed (CasADi),
    on the quadrature nodes of ``nodes_from``'s modes (`comfort_quadrature` for the paper's car,
    `ride_quadrature` for a bogie train)."""
    import casadi as ca

    force = problem.force
    assert isinstance(force, BuffetingForce)  # the comfort objective's field (damper_problem checks it)
    if isinstance(problem.params, BogieTrainParameters):
        assert isinstance(nodes_from, BogieTrainParameters)  # the problem's train with other dampers
        return _ride_comfort_functions(problem, problem.params, force, nodes_from, density)
    quad = comfort_quadrature(nodes_from, force, problem.speeds_mps, grid_density=density)
    cars = problem.comfort_cars
    ref = float(quad.a_wd_rms(problem.params)[:, cars].max()) or 1.0
    n = 2 * problem.params.n_cars
    zeta = quad.position_zeta_m[:, cars]                     # (P, n_chosen)
    x = ca.MX.sym("x", problem.size)
    squares = []
    for U, omega, phasors, weights in zip(quad.speeds_mps, quad.omega, quad.phasors, quad.weights):
        C_fun, M, K, _ = casadi_damping(problem.params.replace(U=float(U)), problem.blocks)
        C = C_fun(x)
        terms = []
        for w, f, weight in zip(omega, phasors, weights / ref**2):
            q = ca.solve(real_form(ca.DM(K - w**2 * M), w, C), ca.DM(np.concatenate([f.real, f.imag])),
                         LINEAR_SOLVER)
            y_r, a_r, y_i, a_i = (q[start:stop:2][cars.tolist()]
                                  for start, stop in ((0, n), (1, n), (n, 2 * n), (n + 1, 2 * n)))
            floor = [(y_r + ca.DM(z) * a_r) ** 2 + (y_i + ca.DM(z) * a_i) ** 2 for z in zeta]
            terms.append(weight * ca.horzcat(*floor))         # (n_chosen, P): car-major like numpy
        total = functools.reduce(operator.add, terms)
        squares.append(ca.vec(total.T))
    return {"amp2": ca.Function("amp2", [x], [ca.vertcat(*squares)]), "amp_ref": ref, "quadrature": quad}

