"""The controller scheduled on the speed: the designs at the schedule speeds and the interpolation rule.

`Schedule` is public (`ActiveDesign.schedule`): its speeds, the gains or
controllers at each, the rule between them, the controller and the plant at
any speed of the designed range (outside it an `InputError`, unless the hold
of the end's design is asked for), and the closed loop. The rules:

- ``"linear"`` (LQG, continuous): the gains K, L linear in U between the
  schedule speeds (below the lowest positive speed, those of it); the
  observer carries the exact design model A(U), so the controller is an
  observer-based controller scheduled on U;
- ``"linear"`` (LQG, sampled): the controller's matrices linear in U between
  the schedule speeds, each built from the sampled model there (a look-up
  table, as a controller on board holds it); the states are the same
  physical estimate at every speed, so switching is bumpless;
- ``"nearest"`` (H-infinity): the controller of the nearest schedule speed;
- ``"constant"`` (fixed structure): one controller for the whole range.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg

from .._checks import real_scalar
from .._critical import eigensystem
from .._threads import thread_map
from ..errors import InputError, InputTypeError
from ..model import SpeedModel
from ..statespace import plant
from .design_model import DesignModel, design_model, sampled_model
from .disturbance import Disturbance
from .hinf import GeneralizedPlant, hinf_norm, hinf_synthesis
from .layout import DESIGN_SCALE, Layout, Weights
from .loops import Hardware, LoopPlant, PlantPolynomial, applied, decays, discretise, loop_plant
from .lqg import lqg_gains, noise_intensity, observer_controller, require_reachable, sampled_lqg_gains
from .mixsyn import MixsynWeights, augmented_plant, check_regular
from .reduction import balanced_truncation
from .statistics import crest_factor, loop_statistics

__all__ = ["Schedule"]

RULES = {"lqg": "linear", "hinf": "nearest", "skyhook": "constant"}
_LIMIT_SHARE = 0.97        # a design meets the limits with this share of them: the rule between speeds may add some
_SMALLEST_FACTOR = 1e-4    # the force scale is cut by at most this factor to meet the limits
_FACTOR_STEPS = 12


@dataclass(frozen=True, eq=False)
class Setting:
    """Everything a schedule's designs depend on (not public: `Schedule` holds it)."""

    method: str
    family: SpeedModel
    layout: Layout
    weights: Weights
    hardware: Hardware
    disturbance: Disturbance
    lowest: float  # the lowest positive design speed: below it the design model's disturbance is held
    design_plant: PlantPolynomial  # scaled units, the design's outputs
    loop_plant_polynomial: PlantPolynomial  # SI, the loop: the comfort cars' floor accelerations and the strokes
    analysis_plant: PlantPolynomial  # SI, with the comfort cars' W_d-weighted floor accelerations (statistics)
    fixed: tuple | None = None  # a fixed-structure controller (scaled units), for the "constant" rule
    limits: tuple | None = None  # (params, field, force limit N, saturation N, peak duration s): meet them per speed
    mixsyn: MixsynWeights | None = None  # H-infinity: mixed-sensitivity weights instead of the LQG's
    controller_order: int | None = None  # H-infinity: each controller cut to this order

    def design_model(self, U: float, weights: Weights | None = None) -> DesignModel:
        return design_model(self.design_plant(U), self.disturbance, U, self.lowest, self.layout,
                            self.weights if weights is None else weights)


def plant_builder(family: SpeedModel, layout: Layout, hardware: Hardware, *, weighted: bool = False, scale=None,
                  delay_s: float = 0.0, every_car: bool = False):
    """U -> the train with its hardware: performance the comfort cars' (or every car's) floor
    accelerations (W_d-weighted when ``weighted``), then the actuated (or every car's) strokes."""
    cars = layout.output_cars(weighted)
    chosen = list(range(1, layout.n_cars + 1)) if every_car else list(layout.comfort)
    if every_car:
        cars["strokes"] = chosen
        if weighted:
            cars["comfort"] = chosen
        else:
            cars["floor"] = sorted(set(cars["floor"]) | set(chosen))
    strokes = [f"d_{e}[{j}]" for j in chosen for e in ("front", "rear")] if every_car else layout.strokes
    performance = layout.accelerations(weighted, cars=chosen) + strokes
    groups = tuple(g for g in ("strokes", "supports", "floor", "comfort") if g in cars)

    def build(U: float) -> LoopPlant:
        train = plant(family, groups, U=U, inputs=("forces", "actuators"), actuators=layout.actuators,
                      output_cars=cars, scale=scale)
        return loop_plant(train, layout.forces, layout.actuator_names, performance, layout.measurements,
                          hardware, delay_s)

    return build


def setting(method: str, family: SpeedModel, layout: Layout, weights: Weights, hardware: Hardware,
            disturbance: Disturbance, lowest: float, span: float, mixsyn: MixsynWeights | None = None,
            controller_order: int | None = None) -> Setting:
    """The setting of a design over speeds up to about ``span`` (the plant polynomial's nodes)."""
    # a continuous loop takes the delay as its Pade approximant; a sampled LQG design takes it exactly, and a
    # sampled H-infinity design (continuous synthesis) adds the hold's half-period to it
    sampled, delay, dt = hardware.sampled, hardware.delay_s, hardware.dt
    design_delay = (delay + 0.5 * dt if method == "hinf" else 0.0) if dt is not None else delay
    # a mixed-sensitivity design's plant is from the commands to the measurements: no W_d filters in it
    weighted = method == "hinf" and mixsyn is None
    design = PlantPolynomial.from_builder(plant_builder(family, layout, hardware, weighted=weighted,
                                                        scale=DESIGN_SCALE, delay_s=design_delay), span)
    loop, analysis = (PlantPolynomial.from_builder(plant_builder(family, layout, hardware, weighted=weighted,
                                                                 delay_s=0.0 if sampled else delay), span)
                      for weighted in (False, True))
    return Setting(method=method, family=family, layout=layout, weights=weights, hardware=hardware,
                   disturbance=disturbance, lowest=lowest, design_plant=design, loop_plant_polynomial=loop,
                   analysis_plant=analysis, mixsyn=mixsyn, controller_order=controller_order)


def generalized_plant(model: DesignModel, layout: Layout, sigma: float) -> GeneralizedPlant:
    """The sigma-shifted H-infinity problem of a design model: w = (the filters' noise, the sensor noise)."""
    n, n_y = model.A.shape[0], model.C_m.shape[0]
    return GeneralizedPlant(A=model.A + sigma * np.eye(n), B1=np.hstack([model.G, np.zeros((n, n_y))]),
                            B2=model.B_u, C1=model.C_z, C2=model.C_m, D12=model.D_z,
                            D21=np.hstack([np.zeros((n_y, model.G.shape[1])),
                                           np.diag(np.sqrt(noise_intensity(layout)))]),
                            D22=model.D_m)


def hinf_problem(s: Setting, model: DesignModel, U: float) -> tuple[GeneralizedPlant, float]:
    """The H-infinity problem at U and the sign taking its measurement to the loop's.

    Mixed sensitivity sees e = -y (no reference), so its controller's input
    matrix changes sign in the loop.
    """
    if s.mixsyn is None:
        return generalized_plant(model, s.layout, s.weights.sigma), 1.0
    n = model.n_plant
    problem = augmented_plant(model.A[:n, :n], model.B_u[:n], model.C_m[:, :n], model.D_m, s.mixsyn,
                              s.weights.sigma)
    check_regular(problem, f"at U = {U:g} m/s")
    return problem, -1.0


def hinf_order(s: Setting, U: float) -> int:
    """The full H-infinity controller's order at U (the generalized plant's states)."""
    return hinf_problem(s, s.design_model(U), U)[0].A.shape[0]


def _reduced(s: Setting, problem: GeneralizedPlant, controller: tuple, achieved: float, U: float):
    """The controller (A_k, B_k, C_k, problem's frame, unshifted) cut to ``s.controller_order``, and the report."""
    assert s.controller_order is not None  # asked for by design_active
    sigma, n = s.weights.sigma, controller[0].shape[0]
    A_k, B_k, C_k = controller
    cut = balanced_truncation(A_k, B_k, C_k, s.controller_order, "controller_order")
    (A_s, B_s, C_s), (A_r, B_r, C_r) = cut.stable, cut.stable_reduced
    error = (hinf_norm(scipy.linalg.block_diag(A_s, A_r), np.vstack([B_s, B_r]), np.hstack([C_s, -C_r]))[0]
             if A_s.size else 0.0)
    loop = problem.closed_loop((cut.A + sigma * np.eye(cut.A.shape[0]), cut.B, cut.C))
    rates = eigensystem(loop[0]) - sigma
    if not decays(rates):
        raise InputError(f"controller_order = {s.controller_order}: the reduced H-infinity controller's closed loop "
                         f"at U = {U:g} m/s is unstable (largest Re(s) {float(np.max(rates.real)):.3g} 1/s); allowed: "
                         f"an order up to the full {n} that keeps it stable")
    # in SI: the controller's gain is force / length times the design's
    si = DESIGN_SCALE.force / DESIGN_SCALE.length
    report = {"full_order": n, "order": cut.A.shape[0], "unstable_kept": cut.unstable,
              "hankel_singular_values": (si * cut.hsv).tolist(), "error_bound": si * cut.tail_bound,
              "error_norm": si * error, "achieved_norm_full": achieved, "achieved_norm": hinf_norm(*loop)[0],
              "max_real_part_per_s": float(np.max(rates.real))}
    return (cut.A, cut.B, cut.C), report


def to_si(controller: tuple) -> tuple:
    """A controller in the design's units (mm, mm/s, mm/s^2 in; kN out) in SI (m, m/s, m/s^2 in; N out)."""
    A_k, B_k, C_k, D_k = controller[:4]
    return (A_k, B_k / DESIGN_SCALE.length, DESIGN_SCALE.force * C_k,
            DESIGN_SCALE.force / DESIGN_SCALE.length * D_k)


def _lqg_at(s: Setting, U: float, weights: Weights):
    """(K, L) and the controller (design units) of the LQG design at U."""
    model, dt = s.design_model(U, weights), s.hardware.dt
    if dt is not None:  # sampled
        sampled = sampled_model(model, dt, s.hardware.delay_s)
        K, L = sampled_lqg_gains(sampled, s.layout, weights)
        plant = sampled.plant
        return (K, L), observer_controller(plant.Phi, plant.Gamma, plant.C, plant.D, K, L)
    K, L = lqg_gains(model, s.layout, weights)
    return (K, L), observer_controller(model.A, model.B_u, model.C_m, model.D_m, K, L)


def _within_limits(s: Setting, U: float, controller: tuple) -> bool:
    """Every actuator's RMS force within the limit and its expected peak within the saturation, at U."""
    assert s.limits is not None  # _limited_lqg runs with the limits only (meet_limits)
    params, field, limit, saturation, duration = s.limits
    stats = loop_statistics(s.analysis_plant(U), to_si(controller), params.replace(U=U), field,
                            noise_intensity(s.layout) * DESIGN_SCALE.length**2, dt=s.hardware.dt,
                            delay_s=s.hardware.delay_s)
    rows = [stats.outputs.index(applied(name)) for name in s.layout.actuator_names]
    rms = stats.rms[rows]
    peaks = crest_factor(stats.zero_crossing_hz[rows], duration) * rms
    return bool(np.all(rms <= _LIMIT_SHARE * limit) and np.all(peaks <= _LIMIT_SHARE * saturation))


def _limited_lqg(s: Setting, U: float):
    """The LQG design at U with the force weight raised (bisected in log) until the limits are met."""
    gains, controller = _lqg_at(s, U, s.weights)
    if _within_limits(s, U, controller):
        return gains, 1.0
    lo, hi = _SMALLEST_FACTOR, 1.0     # factor on the force scale: lo meets the limits, hi does not
    low_gains, low_controller = _lqg_at(s, U, dataclasses.replace(s.weights, force=s.weights.force * lo))
    if not _within_limits(s, U, low_controller):
        return low_gains, lo           # the limits cannot be met here: the report says so
    for _ in range(_FACTOR_STEPS):
        mid = math.sqrt(lo * hi)
        trial = _lqg_at(s, U, dataclasses.replace(s.weights, force=s.weights.force * mid))
        if _within_limits(s, U, trial[1]):
            lo, low_gains = mid, trial[0]
        else:
            hi = mid
    return low_gains, lo


def _designed(s: Setting, U: float):
    """The design at one schedule speed, scaled units: (K, L) for LQG, (A_k, B_k, C_k, D_k, info) for H-inf;
    and the factor its force scale was multiplied by to meet the limits (1 without)."""
    model = s.design_model(U)
    require_reachable(model, s.layout, s.weights.sigma, U)
    try:
        if s.method == "lqg":
            return _limited_lqg(s, U) if s.limits is not None else (_lqg_at(s, U, s.weights)[0], 1.0)
        K, L = lqg_gains(model, s.layout, s.weights)
        generalized, sign = hinf_problem(s, model, U)
        # the LQG loop (stabilizing for the shifted plant too) gives a gamma known to be reachable
        A_k, B_k, C_k, _ = observer_controller(model.A, model.B_u, model.C_m, model.D_m, K, L)
        start = hinf_norm(*generalized.closed_loop((A_k + s.weights.sigma * np.eye(A_k.shape[0]), sign * B_k,
                                                    C_k)))[0]
        solution = hinf_synthesis(generalized, 1.01 * start, f"at U = {U:g} m/s")
    except InputError:
        raise
    except (np.linalg.LinAlgError, ValueError, control.ControlArgument) as exc:  # ill-conditioned Riccati equations
        magnitudes = np.abs(model.A[model.A != 0])
        raise InputError(f"params: the design's Riccati equations at U = {U:g} m/s have no accurate solution for "
                         f"this train and these weights (scipy: {str(exc).split(';')[0]}); the entries of its state "
                         f"matrix span {magnitudes.max() / magnitudes.min():.1e} in magnitude") from None
    info = {"gamma_optimal": solution.gamma_opt, "gamma": solution.gamma, "achieved_norm": solution.achieved,
            "lqg_norm": start, "bracket": solution.bracket, "riccati_tests": solution.steps,
            "weights": "bryson" if s.mixsyn is None else {"mixsyn": s.mixsyn.to_dict()}}
    A_k, B_k, C_k = solution.A_k - s.weights.sigma * np.eye(solution.A_k.shape[0]), solution.B_k, solution.C_k
    if s.controller_order is not None:
        (A_k, B_k, C_k), info["reduction"] = _reduced(s, generalized, (A_k, B_k, C_k), solution.achieved, U)
    controller = (A_k, sign * B_k, C_k, np.zeros((C_k.shape[0], B_k.shape[1])))
    if (dt := s.hardware.dt) is not None:  # sampled
        A_d, B_d = _zoh_controller(controller, dt)
        controller = (A_d, B_d) + controller[2:]
    return controller + (info,), 1.0


def _zoh_controller(controller, dt: float):
    A_k, B_k = controller[:2]
    n, m = A_k.shape[0], B_k.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A_k * dt, B_k * dt
    E = scipy.linalg.expm(block)
    return E[:n, :n], E[:n, n:]


def _interpolate(speeds: np.ndarray, values: list, U: float):
    """Linear interpolation of the values at ``speeds``; the ends' values beyond them."""
    if U <= speeds[0]:
        return values[0]
    if U >= speeds[-1]:
        return values[-1]
    i = int(np.searchsorted(speeds, U)) - 1
    t = (U - speeds[i]) / (speeds[i + 1] - speeds[i])
    if isinstance(values[0], tuple):
        return tuple((1 - t) * a + t * b for a, b in zip(values[i], values[i + 1]))
    return (1 - t) * values[i] + t * values[i + 1]


@dataclass(frozen=True, eq=False)
class Schedule:
    """The controller of an active suspension, scheduled on the speed.

    Attributes
    ----------
    setting : Setting
        What the designs depend on: the train, the layout, the weights, the
        hardware, the disturbance model and the plants.
    speeds_mps : ndarray
        The schedule speeds, m/s: where the controller was designed (and,
        for a sampled LQG, where its matrices are tabulated).
    designs : tuple
        The design at each schedule speed, in the design's units (mm, mrad,
        kN): LQG gains (K, L), or an H-infinity controller with its gamma.
    range_mps : tuple of float
        The designed range of speeds, m/s.
    tabulated : tuple
        A sampled LQG's controller matrices at each table speed.
    force_factors : tuple of float
        The factor on the force scale at each schedule speed (1 unless
        ``meet_limits`` raised the force weight there).

    Examples
    --------
    >>> from trainss import design_active, preset
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
    ...                   robustness=False, certify_range=False)
    >>> d.schedule.rule, d.schedule.range_mps
    ('linear', (50.0, 102.3))
    """

    setting: Setting
    speeds_mps: np.ndarray
    designs: tuple
    range_mps: tuple[float, float]
    tabulated: tuple = ()  # sampled LQG: the controller matrices at each schedule speed (scaled units)
    force_factors: tuple = ()  # the factor on the force scale at each schedule speed (limits met; else 1)

    @property
    def method(self) -> str:
        return self.setting.method

    @property
    def rule(self) -> str:
        return RULES[self.method]

    @property
    def dt(self) -> float | None:
        return self.setting.hardware.dt

    @property
    def measurements(self) -> list[str]:
        return self.setting.layout.measurements

    @property
    def commands(self) -> list[str]:
        return self.setting.layout.actuator_names

    # ---- the controller ------------------------------------------------------------------------
    def _check(self, U: Any, hold: bool) -> float:
        if hold:
            return real_scalar("U", U, low=0.0, high=1e30, unit="m/s")
        lo, hi = self.range_mps
        return real_scalar("U", U, low=lo, high=hi, unit="m/s")

    def _scaled(self, U: float, near: float | None = None) -> tuple:
        """(A_k, B_k, C_k, D_k) at U in the design's units (U already checked; the ends held beyond).

        ``near``: for the nearest rule, the design nearest to this speed (a piece's own, at its ends).
        """
        if self.rule == "constant":
            assert self.setting.fixed is not None  # the constant rule's controller is set with it (skyhook)
            return self.setting.fixed
        if self.rule == "nearest":
            return self.designs[int(np.argmin(np.abs(self.speeds_mps - (U if near is None else near))))][:4]
        if self.tabulated:
            return _interpolate(table_speeds(self), list(self.tabulated), U)
        K, L = _interpolate(self.speeds_mps, list(self.designs), U)
        model = self.setting.design_model(U)
        return observer_controller(model.A, model.B_u, model.C_m, model.D_m, K, L)

    def controller_matrices(self, U: float, hold: bool = False, near: float | None = None) -> tuple:
        """The controller's matrices at U, SI (m, m/s, m/s^2 in; N out).

        Parameters
        ----------
        U : float
            Train speed, m/s, within ``range_mps`` (unless ``hold``).
        hold : bool
            Beyond the range, hold the design of its nearer end.
        near : float, optional
            For the nearest rule, take the design nearest to this speed
            instead of U (a piece's own design at a switch).

        Returns
        -------
        tuple of ndarray
            (A_k, B_k, C_k, D_k); discrete time for a sampled design.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> [m.shape for m in d.schedule.controller_matrices(75.0)][1:3]
        [(8, 6), (2, 8)]
        """
        return to_si(self._scaled(self._check(U, hold), near))

    def controller(self, U: float, hold: bool = False) -> control.StateSpace:
        """The controller at speed U, SI units.

        Parameters
        ----------
        U : float
            Train speed, m/s, within ``range_mps``.
        hold : bool
            Beyond the range, hold the design of its nearer end instead of
            refusing (as the critical-speed scan does).

        Returns
        -------
        control.StateSpace
            Inputs ``measurements``, outputs ``commands``; discrete time
            (``dt``) for a sampled design.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.schedule.controller(75.0).output_labels
        ['u_front[1]', 'u_rear[1]']
        """
        A_k, B_k, C_k, D_k = self.controller_matrices(U, hold)
        return control.ss(A_k, B_k, C_k, D_k, *(() if self.dt is None else (self.dt,)),
                          inputs=self.measurements, outputs=self.commands,
                          states=[f"xk[{i}]" for i in range(A_k.shape[0])], name="controller",
                          params={"U": float(U), "method": self.method})

    def controllers(self) -> list[control.StateSpace]:
        """The controller at every schedule speed.

        Returns
        -------
        list of control.StateSpace

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> len(d.schedule.controllers()) == d.schedule.speeds_mps.size
        True
        """
        return [self.controller(float(U)) for U in self.speeds_mps]

    def gains(self) -> dict:
        """The LQG gains at the schedule speeds, SI at the ports.

        u = -K x_hat, x_hat' = ... + L y.

        Returns
        -------
        dict
            ``speeds_mps`` (n,), ``K`` (n, commands, states) in N per state
            unit and ``L`` (n, states, measurements) per SI measurement unit;
            the states are the design model's (mm, mrad, kN: the train's,
            the hardware's, then the disturbance filters'). Empty for other
            methods (see `controllers`).

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.schedule.gains()["K"].shape[:2]
        (3, 2)
        """
        if self.method != "lqg":
            return {}
        return {"speeds_mps": self.speeds_mps.copy(),
                "K": np.stack([DESIGN_SCALE.force * K for K, _ in self.designs]),
                "L": np.stack([L / DESIGN_SCALE.length for _, L in self.designs])}

    # ---- the plant and the closed loop ---------------------------------------------------------
    def loop_plant(self, U: float) -> LoopPlant:
        """The train with its hardware at U, SI, without W_d states.

        Parameters
        ----------
        U : float
            Train speed, m/s.

        Returns
        -------
        LoopPlant
            Its matrices A, B_F, B_u, C_z, D_zF, D_zu, C_y, D_yF, D_yu.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.schedule.loop_plant(75.0).B_u.shape
        (4, 2)
        """
        return self.setting.loop_plant_polynomial(U)

    def plant(self, U: float) -> control.StateSpace:
        """The train with its hardware at speed U, SI, continuous time.

        Parameters
        ----------
        U : float
            Train speed, m/s (>= 0).

        Returns
        -------
        control.StateSpace
            Inputs: the generalized forces ``Fy[j]``, ``Mz[j]`` and the
            commands; outputs: the comfort cars' W_d-weighted floor accelerations, the
            actuated strokes, the applied forces (``f_front[j]``, ...) and the
            measurements (after the sensors). With a delay, its Pade
            approximant (a sampled loop takes it exactly, `discretise`).

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.schedule.plant(75.0).input_labels[-2:]
        ['u_front[1]', 'u_rear[1]']
        """
        U = real_scalar("U", U, low=0.0, high=1e30, unit="m/s")
        return self.setting.analysis_plant(U).system(U=U)

    def discrete_plant(self, U: float):
        """The sampled plant at U, SI, the delay taken exactly.

        From the commands to the measurements (`loops.discretise`); needs a
        sampled design.

        Parameters
        ----------
        U : float
            Train speed, m/s.

        Returns
        -------
        DiscretePlant
            Phi, Gamma, C, D of xi[k+1] = Phi xi + Gamma u, y = C xi + D u.

        Examples
        --------
        >>> from trainss import Hardware, design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   hardware=Hardware(sample_hz=500.0), robustness=False, certify_range=False)
        >>> d.schedule.discrete_plant(75.0).dt
        0.002
        """
        if self.dt is None:
            raise InputTypeError("discrete_plant needs a sampled design (Hardware(sample_hz=...)); this one is "
                                 "continuous")
        p = self.loop_plant(U)
        return discretise(p.A, p.B_u, p.C_y, p.D_yu, self.dt, self.setting.hardware.delay_s)

    def loop_matrix(self, U: float, hold: bool = False, near: float | None = None) -> np.ndarray:
        """The closed loop's state (or transition) matrix at U, SI.

        Parameters
        ----------
        U : float
            Train speed, m/s, within ``range_mps`` (unless ``hold``).
        hold : bool
            Beyond the range, hold the design of its nearer end.
        near : float, optional
            See `controller_matrices`.

        Returns
        -------
        ndarray
            The plant's states, then the controller's.

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.schedule.loop_matrix(75.0).shape
        (12, 12)
        """
        A_k, B_k, C_k, _D_k = self.controller_matrices(U, hold, near)
        if self.dt is None:
            p = self.loop_plant(U)
            return close(p.A, p.B_u, p.C_y, p.D_yu, A_k, B_k, C_k)
        d = self.discrete_plant(U)
        return close(d.Phi, d.Gamma, d.C, d.D, A_k, B_k, C_k)

    def abscissa(self, U: float, hold: bool = False) -> float:
        """Largest Re(s) of the closed loop at U, 1/s.

        Sampled: ln|z| / dt of the largest |z|.

        Parameters
        ----------
        U : float
            Train speed, m/s, within ``range_mps`` (unless ``hold``).
        hold : bool
            Beyond the range, hold the design of its nearer end.

        Returns
        -------
        float

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> bool(d.schedule.abscissa(75.0) < -0.5)
        True
        """
        return stable_at(self, U, hold)[1]

    def to_dict(self) -> dict:
        """JSON-ready summary (no matrices: `export` writes them).

        Examples
        --------
        >>> from trainss import design_active, preset
        >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0,
        ...                   robustness=False, certify_range=False)
        >>> d.schedule.to_dict()["rule"]
        'linear'
        """
        out = {"method": self.method, "rule": self.rule, "speeds_mps": self.speeds_mps.tolist(),
               "range_mps": list(self.range_mps), "dt_s": self.dt, "measurements": self.measurements,
               "commands": self.commands}
        if any(factor != 1.0 for factor in self.force_factors):
            out["force_scale_factors"] = list(self.force_factors)
        if self.method == "hinf":
            out["hinf"] = [{key: (list(value) if isinstance(value, tuple) else value)
                            for key, value in design[4].items()} for design in self.designs]
        return out


def design_schedule(s: Setting, speeds: Iterable[float], range_mps: tuple[float, float]) -> Schedule:
    """A schedule designed at ``speeds`` (positive) for the range ``range_mps``."""
    speeds, start = [float(U) for U in speeds], float(range_mps[0])
    if s.method != "skyhook" and start not in speeds:
        # the range's start holds the lowest design's gains: a mode undamped there that they cannot
        # reach is refused now, not found unstable by the check (sigma 0: only undamped modes count)
        require_reachable(s.design_model(start), s.layout, 0.0, start)
    return extend(Schedule(setting=s, speeds_mps=np.zeros(0), designs=(), range_mps=range_mps), speeds)


def extend(schedule: Schedule, speeds: Iterable[float]) -> Schedule:
    """The schedule with designs at further speeds."""
    if schedule.method == "skyhook":  # one controller: the speeds are those it was tuned at
        found = np.unique(np.concatenate([schedule.speeds_mps, np.asarray(list(speeds), dtype=float)]))
        return dataclasses.replace(schedule, speeds_mps=found)
    new = [float(U) for U in np.unique(np.asarray(list(speeds), dtype=float)) if U not in schedule.speeds_mps]
    merged = dict(zip(schedule.speeds_mps.tolist(), zip(schedule.designs, schedule.force_factors)))
    merged.update(zip(new, thread_map(lambda U: _designed(schedule.setting, U), new)))
    order = sorted(merged)
    out = dataclasses.replace(schedule, speeds_mps=np.array(order), designs=tuple(merged[U][0] for U in order),
                              force_factors=tuple(merged[U][1] for U in order))
    if schedule.method == "lqg" and schedule.setting.hardware.sampled:
        # the table's entries at design speeds do not change; the range's start holds the lowest design's
        known = dict(zip(table_speeds(schedule).tolist(), schedule.tabulated)) if schedule.tabulated else {}
        start = schedule.range_mps[0]
        table = tuple(known[U] if U in known and U != start and U not in new else _sampled_lqg(out, U)
                      for U in table_speeds(out).tolist())
        out = dataclasses.replace(out, tabulated=table)
    return out


def table_speeds(schedule: Schedule) -> np.ndarray:
    """Where a sampled LQG's matrices are tabulated: the schedule speeds and the range's start."""
    return np.unique(np.concatenate([[schedule.range_mps[0]], schedule.speeds_mps]))


def _sampled_lqg(schedule: Schedule, U: float):
    K, L = _interpolate(schedule.speeds_mps, list(schedule.designs), U)
    assert schedule.dt is not None  # a sampled LQG's table
    plant = sampled_model(schedule.setting.design_model(U), schedule.dt, schedule.setting.hardware.delay_s).plant
    return observer_controller(plant.Phi, plant.Gamma, plant.C, plant.D, K, L)


def uses(schedule: Schedule, speeds: np.ndarray, designs: np.ndarray) -> np.ndarray:
    """Which of ``speeds`` have a controller made from any of the schedule speeds ``designs``."""
    grid = schedule.speeds_mps
    if schedule.rule == "constant":
        return np.zeros(speeds.size, dtype=bool)
    if schedule.rule == "nearest":
        nearest = grid[np.argmin(np.abs(speeds[:, None] - grid[None, :]), axis=1)]
        return np.isin(nearest, designs)
    grid = table_speeds(schedule) if schedule.tabulated else grid
    upper = np.clip(np.searchsorted(grid, speeds), 0, grid.size - 1)
    lower = np.clip(upper - 1, 0, grid.size - 1)
    return np.isin(grid[upper], designs) | np.isin(grid[lower], designs)


def spectrum(schedule: Schedule, U: float, hold: bool = False) -> np.ndarray:
    """The closed loop's eigenvalues at U, as rates s (1/s; sampled: ln z / dt)."""
    eigenvalues = eigensystem(schedule.loop_matrix(U, hold))
    if schedule.dt is None:
        return eigenvalues
    with np.errstate(divide="ignore"):
        return np.log(eigenvalues) / schedule.dt


def stable_at(schedule: Schedule, U: float, hold: bool = False) -> tuple[bool, float]:
    """(every eigenvalue decays, the largest Re(s) in 1/s) of the closed loop at U (`loops.decays`)."""
    rates = spectrum(schedule, U, hold)
    return decays(rates), float(np.max(rates.real))


def close(A: np.ndarray, B_u: np.ndarray, C_y: np.ndarray, D_yu: np.ndarray, A_k: np.ndarray, B_k: np.ndarray,
          C_k: np.ndarray) -> np.ndarray:
    """State (or transition) matrix of the plant with a strictly proper controller u = C_k x_k."""
    return np.block([[A, B_u @ C_k], [B_k @ C_y, A_k + B_k @ D_yu @ C_k]])
