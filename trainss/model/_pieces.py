"""The pieces of M, C, K and B car by car: the paper's car, its fluid terms and the bogie car, in numpy or CasADi."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import InputError, InputTypeError
from ..parameters import BogieTrainParameters, TrainParameters
from .layout import layout_of, resolve_terms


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
        largest = sorted(sizes, key=sizes.__getitem__, reverse=True)[:3]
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
    layout = layout_of(params)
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



def pieces_for(params: TrainParameters, without: Iterable[str] | str, sparse: bool,
                overrides: Mapping[str, Any] | None) -> _Pieces:
    dropped = resolve_terms(without)
    values = _values(params, overrides)
    backend = _backend_for(values.values())
    if sparse and backend.symbolic:
        raise InputError("sparse=True needs numeric values, not CasADi symbols")
    with np.errstate(over="ignore", invalid="ignore"):  # `_Pieces.matrix` refuses what overflowed
        if isinstance(params, BogieTrainParameters):
            return _bogie_pieces(params, dropped, values, backend)
        return _train_pieces(params, dropped, values, backend)
