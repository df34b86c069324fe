"""The damper design's results: `design_dampers`, `DamperDesign` and its `Verification`.

`design_dampers` sets up the problem (`damper_problem`), solves it from
several starts with the stability margin as cutting planes, refines the
design grid until it holds the band's worst case, and checks the optimum
independently (`verify_design`): numpy steady states (for ``"comfort"``
`trainss.buffeting_response`, or `trainss.ride_response` on a bogie train)
against the CasADi expressions, a fine grid of the band, a time simulation
(for ``"comfort"`` a simulated record's sample RMS: the buffeting field, and
on a bogie train the track, through the plant) and the eigenvalues.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from .._arguments import check_instance, check_params
from .._checks import positive_int
from ..buffeting import BuffetingForce, buffeting_forces, buffeting_response, simulate_buffeting
from ..comfort import weighting_gain
from ..errors import InputError
from ..forcing import TravellingForce
from ..model import coordinate_layout
from ..parameters import BogieTrainParameters, TrainParameters
from ..plots import plot_damper_design
from ..response import simulate
from ..ride import ride_response
from ..statespace import plant
from ..track import TrackIrregularity
from ._objectives import comfort_sources
from ._solve import fine_speeds, refined, solve, starting_points
from .problem import DamperProblem, damper_problem

__all__ = ["DamperDesign", "Verification", "design_dampers", "verify_design"]

FORMULATIONS = ("auto", "reduced", "simultaneous")
"""How the peak objective's steady states enter the NLP (`design_dampers`' ``formulation``)."""

_VERIFY_RTOL = 1e-2
_COMFORT_RECORD_S = 600.0
_BOGIE_RECORD_S = 300.0


@dataclass(frozen=True)
class Verification:
    """Independent checks of a design.

    Attributes
    ----------
    casadi_vs_numpy : float
        Largest relative difference between the CasADi amplitudes and numpy
        steady-state solves on the design grid.
    fine_grid_excess : float
        Peak over a fine grid of the band over the peak on the design grid,
        minus 1.
    simulation_vs_steady_state : float
        Relative difference between the amplitude fitted to the last cycles of
        a time simulation from rest and the steady-state amplitude, at the
        speed of the peak, for the car of the peak.
    simulated_duration_s : float
        Length of that simulation, s.
    spectral_abscissa : float
        Largest real part of the eigenvalues, 1/s.
    sigma : float
        The required margin, 1/s.
    simulation_tolerance : float
        The allowed ``simulation_vs_steady_state``: 1 % for a sinusoid; for
        ``"comfort"`` four standard deviations of a sample RMS over the
        simulated record (docs/comfort.md).

    Examples
    --------
    >>> from trainss import TravellingForce, design_dampers, preset
    >>> d = design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
    ...                    ["c_f"], speeds=[34.0, 36.0], starts=1)
    >>> d.verification.verified, d.verification.simulation_vs_steady_state < 1e-6
    (True, True)
    """

    casadi_vs_numpy: float
    fine_grid_excess: float
    simulation_vs_steady_state: float
    simulated_duration_s: float
    spectral_abscissa: float
    sigma: float
    simulation_tolerance: float = _VERIFY_RTOL

    @property
    def verified(self) -> bool:
        """All checks within tolerance (1e-8, 1 %, the simulation's, margin met)."""
        return bool(self.casadi_vs_numpy < 1e-8 and self.fine_grid_excess < _VERIFY_RTOL
                    and self.simulation_vs_steady_state < self.simulation_tolerance
                    and self.spectral_abscissa <= -self.sigma + 1e-9)

    def to_dict(self) -> dict:
        """The checks and ``verified`` as a JSON-ready dict.

        Examples
        --------
        >>> from trainss import Verification
        >>> Verification(1e-15, 0.0, 1e-12, 40.0, -2.0, 0.1).to_dict()["verified"]
        True
        """
        return dict(dataclasses.asdict(self), verified=self.verified)


@dataclass(frozen=True, eq=False)
class DamperDesign:
    """An optimal damper set beside the baseline.

    Attributes
    ----------
    baseline, optimum : dict
        SI damper values of the design variables.
    baseline_peak_m, peak_response_m : float
        Largest car amplitude over the band (fine grid), m.
    reduction_ratio : float
        ``peak_response_m / baseline_peak_m`` (< 1 is an improvement).
    objective : str
        ``"peak"`` or ``"h2"``.
    baseline_h2, optimum_h2 : float or None
        H2 norms (objective ``"h2"`` only).
    band_mps : tuple of float
        The band (lowest, highest force speed), m/s, as
        `DamperProblem.band_mps` (``speeds_mps`` is an alias).
    design_speeds_mps : ndarray
        The grid the NLP used (after refinement), m/s.
    curve_speeds_mps, baseline_curve_m, optimum_curve_m : ndarray
        Largest car amplitude versus force speed before and after (fine grid).
    budget, budget_used : float or None
        Damping budget and the optimum's use of it, N s/m.
    sigma, spectral_abscissa, baseline_spectral_abscissa : float
        The margin and the largest eigenvalue real parts, 1/s.
    status : str
        IPOPT's return status of the chosen start.
    start_statuses : tuple of str
        Status of every start (before any refinement of the speed grid).
    iterations, cuts, refinements : int
        IPOPT iterations of the chosen start, stability cuts it needed and
        speeds added to the grid.
    solve_time_s : float
        Wall time of the optimisation, s.
    params : TrainParameters
        The train with the optimum dampers.
    verification : Verification or None
        The independent checks of `verify_design` (numpy solves, a time
        simulation, the eigenvalues); None when ``verify=False``.
    bounds : dict
        The (lower, upper) bounds (SI) of every design variable that the NLP
        used (with ``budget=None`` the default upper bound is 10 x 7.66e4 N s/m).

    Examples
    --------
    >>> from trainss import TravellingForce, design_dampers, preset
    >>> d = design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
    ...                    ["c_f", "c_eta"], speeds=[34.0, 36.0], starts=1)
    >>> d.verified, d.reduction_ratio < 1, round(d.budget_used / d.budget, 6)
    (True, True, 1.0)
    """

    baseline: dict
    optimum: dict
    baseline_peak_m: float
    peak_response_m: float
    reduction_ratio: float
    objective: str
    baseline_h2: float | None
    optimum_h2: float | None
    band_mps: tuple[float, float]
    design_speeds_mps: np.ndarray
    curve_speeds_mps: np.ndarray
    baseline_curve_m: np.ndarray
    optimum_curve_m: np.ndarray
    budget: float | None
    budget_used: float
    sigma: float
    spectral_abscissa: float
    baseline_spectral_abscissa: float
    status: str
    start_statuses: tuple[str, ...]
    iterations: int
    cuts: int
    refinements: int
    solve_time_s: float
    params: TrainParameters
    verification: Verification | None = None
    bounds: dict = field(default_factory=dict)

    @property
    def speeds_mps(self) -> tuple[float, float]:
        """Alias of `band_mps` (the band, not a grid; ``"speeds_mps"`` in `to_dict`), m/s."""
        return self.band_mps

    @property
    def verified(self) -> bool:
        """True when the design has passed `verify_design`."""
        return self.verification is not None and self.verification.verified

    def to_dict(self) -> dict:
        """The CLI's JSON form (SI).

        Examples
        --------
        >>> from trainss import TravellingForce, design_dampers, preset
        >>> d = design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                    ["c_f"], speeds=[34.0, 36.0], starts=1, verify=False)
        >>> list(d.to_dict())[:5]
        ['baseline', 'optimum', 'reduction_ratio', 'speeds_mps', 'verified']
        """
        return {"baseline": dict(self.baseline, peak_response_m=self.baseline_peak_m),
                "optimum": dict(self.optimum, peak_response_m=self.peak_response_m),
                "reduction_ratio": self.reduction_ratio, "speeds_mps": list(self.band_mps),
                "verified": self.verified, "objective": self.objective,
                "baseline_h2": self.baseline_h2, "optimum_h2": self.optimum_h2,
                "budget_n_s_per_m": self.budget, "budget_used_n_s_per_m": self.budget_used,
                "sigma_per_s": self.sigma, "spectral_abscissa_per_s": self.spectral_abscissa,
                "ipopt_status": self.status, "start_statuses": list(self.start_statuses),
                "bounds": {name: list(b) for name, b in self.bounds.items()},
                "verification": None if self.verification is None else self.verification.to_dict()}

    def to_xarray(self):
        """The response curves as an ``xarray.Dataset`` over speed.

        Examples
        --------
        >>> from trainss import TravellingForce, design_dampers, preset
        >>> d = design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                    ["c_f"], speeds=[34.0, 36.0], starts=1, verify=False)
        >>> sorted(d.to_xarray().data_vars)
        ['baseline_peak', 'optimum_peak']
        """
        import xarray as xr

        return xr.Dataset(
            {"baseline_peak": ("speed", self.baseline_curve_m, {"units": "m"}),
             "optimum_peak": ("speed", self.optimum_curve_m, {"units": "m"})},
            coords={"speed": ("speed", self.curve_speeds_mps, {"units": "m/s"})},
            attrs={"objective": self.objective, "reduction_ratio": self.reduction_ratio,
                   "ipopt_status": self.status, "verified": int(self.verified)})

    def plot(self, ax=None):
        """Largest car amplitude versus force speed, before and after.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_damper_design`.

        Examples
        --------
        >>> from trainss import TravellingForce, design_dampers, preset
        >>> d = design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
        ...                    ["c_f"], speeds=[34.0, 36.0], starts=1, verify=False)
        >>> d.plot().axes[0, 0].get_ylabel()
        'largest car amplitude [mm]'
        """
        return plot_damper_design(self, ax=ax)



def design_dampers(params: TrainParameters, force: TravellingForce | BuffetingForce | None = None,
                   variables: Sequence[str] | str | None = None, *, layout: str | Mapping[str, str] = "uniform",
                   bounds: Mapping[str, tuple[float, float]] | None = None,
                   budget: float | str | None = "baseline", sigma: float = 0.1,
                   objective: str = "peak", yaw_weight: float = 0.0, speeds: Any = None,
                   band: float = 0.1, n_speeds: int = 11, starts: int = 3, seed: int = 0,
                   max_iter: int = 500, initial: Sequence[Mapping[str, Any]] = (),
                   h2_inputs: Sequence[str] = ("Fy",), h2_outputs: Sequence[str] = ("y",),
                   formulation: str = "auto", verify: bool = True, car: int | None = None,
                   ties: str = "none", track: TrackIrregularity | None = None) -> DamperDesign:
    """Optimal dampers against the travelling force near c_ph,min.

    On a bogie train (`trainss.BogieTrainParameters`) the design variables
    are its secondary lateral dampers ``c_f``, ``c_b`` (front and rear bogie
    of each car), its secondary yaw dampers ``c_yaw_sec`` and its inter-car
    dampers ``c_eta``, ``c_theta``; a car's amplitude is its body's (y and
    alpha at the centre of gravity), and ``"comfort"`` weighs the floor
    accelerometers (with g phi) under the buffeting field and, given
    ``track``, the track's alignment (docs/vehicles.md).

    Parameters
    ----------
    params : TrainParameters
        The baseline train (e.g. ``preset("sakuma2008-table2")`` or
        ``preset("hs-bogie", n_cars=3)``).
    force : TravellingForce or BuffetingForce, optional
        Wavelength and C_E of the force; default lambda_E = 2 l_car,
        C_E = 0.06. Its speed is replaced by the band's speeds. The
        buffeting field of ``"comfort"``.
    variables : sequence of str or str, optional
        Design variables, a subset of the train's dampers (or
        ``"c_f,c_eta"``): `DAMPERS` for the paper's car, `BOGIE_DAMPERS` for
        a bogie train (`dampers_of`; the default is all of them).
    layout : str or mapping
        ``"uniform"`` or ``"individual"``, for all or per variable.
    bounds : mapping, optional
        ``{name: (lower, upper)}`` in SI for every element of a variable;
        default lower 0 and upper the whole budget.
    budget : float, "baseline" or None
        Total equivalent damping, N s/m (`trainss.design.problem`: a
        rotational damper counts as the lateral damper of the same moment
        at its lever arm, l* for c_theta and the bogie pivot for
        c_yaw_sec); ``"baseline"`` is ``params``' own total of the design
        variables.
    sigma : float
        Stability margin, 1/s: every eigenvalue must have Re(s) <= -sigma.
    objective : {"peak", "h2", "comfort"}
        Largest car amplitude over the speeds (epigraph form), the H2 norm
        from ``h2_inputs`` to ``h2_outputs`` (short trains), or the largest
        W_d-weighted RMS floor acceleration (m/s^2) under random buffeting
        (and ``track``) over the train speeds ``speeds`` (``force`` a
        `trainss.BuffetingForce`, default `BuffetingForce()`; default speeds
        0.6 U .. U); the ``*_peak_m`` and curve fields of the result then
        hold m/s^2.
    yaw_weight : float
        Length (m) that adds yaw to the amplitude, sqrt(|y|^2 + (w |alpha|)^2).
    speeds : array_like, optional
        Force speeds V_E (m/s) of the design grid, strictly increasing;
        default `design_band` (``band`` and ``n_speeds``) around c_ph,min.
    band : float
        Relative half-width of the default band, in (0, 1).
    n_speeds : int
        Speeds in the default band (>= 2).
    starts : int
        Starting points: the baseline, an even split of the budget, then
        seeded random splits (``seed``); ``initial`` adds more.
    seed : int
        Seed of the random starting points.
    max_iter : int
        IPOPT iteration limit per solve.
    initial : sequence of mapping
        Further starting points, as dicts of SI damper values.
    h2_inputs, h2_outputs : sequence of str
        Input groups (``"Fy"``, ``"Mz"``) and output groups (``"y"``,
        ``"alpha"``) of the H2 objective.
    formulation : {"auto", "reduced", "simultaneous"}
        How the peak objective's steady states enter the NLP: ``"reduced"``
        solves the real form with `casadi.solve` inside the constraints;
        ``"simultaneous"`` makes the responses NLP unknowns and the real-form
        equations equality constraints (sparse exact Hessian: much faster
        for many variables). ``"auto"``: reduced up to 20 variables. Both
        give the same optimum (IPOPT's tolerance); H2 is always reduced.
    verify : bool
        Run `verify_design` on the result.
    car : int, optional
        ``"comfort"`` only: minimise this car's comfort (1..N) instead of the
        worst car's.
    ties : {"none", "car", "mirror"}
        For trains that run both ways: ``"car"`` keeps c_f = c_b on every
        car; ``"mirror"`` keeps the train symmetric about its middle
        (c_f of car j = c_b of car N + 1 - j, c_yaw_sec of car j = that of
        car N + 1 - j, coupler j = coupler N - j).
    track : TrackIrregularity, optional
        ``"comfort"`` on a bogie train on wheelsets: the track's alignment
        as a second source, independent of the buffeting field (their PSDs
        add, `trainss.ride_response`). With it, a zero buffeting field
        (C_E = 0) designs against the track alone.

    Returns
    -------
    DamperDesign

    Raises
    ------
    trainss.InputError
        Bad input (before any work).
    trainss.DesignError
        No start converged to a point that meets the stability margin (a
        `trainss.RunError`); it carries every start's status.

    Examples
    --------
    >>> from trainss import TravellingForce, design_dampers, preset
    >>> d = design_dampers(preset("sakuma2008-table2", n_cars=3), TravellingForce(wavelength=50.0),
    ...                    ["c_f"], speeds=[33.0, 36.0, 39.0], budget=None,
    ...                    bounds={"c_f": (0.0, 1.0e5)}, starts=1, verify=False)
    >>> d.status, round(d.optimum["c_f"])
    ('Solve_Succeeded', 100000)
    >>> d.reduction_ratio < 1
    True
    """
    check_params(params)
    if force is not None:
        check_instance("force", force, (TravellingForce, BuffetingForce),
                       "give a trainss.TravellingForce(wavelength=...) or a trainss.BuffetingForce")
    starts = positive_int("starts", starts)
    max_iter = positive_int("max_iter", max_iter)
    seed = positive_int("seed", seed, 0)
    if formulation not in FORMULATIONS or (formulation == "simultaneous" and objective != "peak"):
        raise InputError(f"formulation = {formulation!r} is not valid for objective = {objective!r}; "
                         f"choose from {FORMULATIONS} ('simultaneous' is for the peak objective)")
    clock = time.perf_counter()
    problem = damper_problem(params, force, variables, layout=layout, bounds=bounds, budget=budget,
                             sigma=sigma, objective=objective, yaw_weight=yaw_weight, speeds=speeds,
                             band=band, n_speeds=n_speeds, h2_inputs=h2_inputs, h2_outputs=h2_outputs,
                             car=car, ties=ties, track=track)
    if formulation == "auto":
        formulation = "simultaneous" if problem.objective == "peak" and problem.size > 20 else "reduced"
    points = [problem.to_vector(values) for values in initial] + starting_points(problem, starts, seed)
    best, statuses = solve(problem, points, max_iter, formulation)
    fine = fine_speeds(problem)
    problem, best, refinements = refined(problem, best, fine, max_iter, formulation)
    solve_time = time.perf_counter() - clock

    baseline, optimum = problem.baseline_values(), problem.to_values(best.x)
    baseline_curve = problem.amplitudes_numpy(baseline, fine).max(axis=1)
    optimum_curve = problem.amplitudes_numpy(optimum, fine).max(axis=1)
    design = DamperDesign(
        baseline=baseline, optimum=optimum,
        baseline_peak_m=float(baseline_curve.max()), peak_response_m=float(optimum_curve.max()),
        reduction_ratio=float(optimum_curve.max() / baseline_curve.max()),
        objective=problem.objective,
        baseline_h2=problem.h2(baseline) if problem.objective == "h2" else None,
        optimum_h2=problem.h2(optimum) if problem.objective == "h2" else None,
        band_mps=problem.band_mps, design_speeds_mps=problem.speeds_mps,
        curve_speeds_mps=fine, baseline_curve_m=baseline_curve, optimum_curve_m=optimum_curve,
        budget=problem.budget, budget_used=problem.budget_used(optimum), sigma=problem.sigma,
        spectral_abscissa=problem.spectral_abscissa(optimum),
        baseline_spectral_abscissa=problem.spectral_abscissa(baseline),
        status=best.status, start_statuses=statuses, iterations=best.iterations, cuts=best.cuts,
        refinements=refinements, solve_time_s=solve_time, params=problem.train(optimum),
        bounds=dict(problem.bounds))
    if verify:
        design = dataclasses.replace(design, verification=verify_design(design, problem))
    return design


def _simulated_amplitude(params: TrainParameters, force: TravellingForce, car: int,
                         yaw_weight: float, decay_rate: float) -> tuple[float, float]:
    """Amplitude fitted to the last two cycles of a simulation from rest, and its duration."""
    force = force.resolve(params)
    period = force.period
    # long enough for the slowest transient to fall below 1e-6 of itself
    duration = max(30 * period, 14.0 / max(decay_rate, 1e-3))
    timepts = np.arange(0.0, duration + period, period / 64)
    response = simulate(params, force, timepts)
    last = timepts >= timepts[-1] - 2 * period
    basis = np.column_stack([np.cos(force.omega * timepts[last]), np.sin(force.omega * timepts[last])])
    layout = coordinate_layout(params)
    y = response.outputs[layout.y[car], last]
    a = response.outputs[layout.alpha[car], last]
    cy = np.linalg.lstsq(basis, y, rcond=None)[0]
    ca_ = np.linalg.lstsq(basis, a, rcond=None)[0]
    return float(math.sqrt(cy @ cy + yaw_weight**2 * (ca_ @ ca_))), float(timepts[-1])


def _relative(difference: float, reference: float) -> float:
    """difference / reference, with 0 / 0 = 0 (a zero response reproduced exactly)."""
    difference, reference = float(difference), float(reference)
    if reference == 0:
        return 0.0 if difference == 0 else math.inf
    return difference / reference


def verify_design(design: DamperDesign, problem: DamperProblem) -> Verification:
    """Check a design: numpy solves, simulation, eigenvalues.

    Parameters
    ----------
    design : DamperDesign
        The design to check.
    problem : DamperProblem
        The problem it solved (`damper_problem` with the same arguments).

    Examples
    --------
    >>> from trainss import TravellingForce, damper_problem, design_dampers, preset, verify_design
    >>> p, force = preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0)
    >>> d = design_dampers(p, force, ["c_f"], speeds=[34.0, 36.0], starts=1, verify=False)
    >>> v = verify_design(d, damper_problem(p, force, ["c_f"], speeds=[34.0, 36.0]))
    >>> v.verified, v.casadi_vs_numpy < 1e-10
    (True, True)
    """
    if isinstance(problem.force, BuffetingForce):  # objective "comfort"
        return _verify_comfort(design, problem, problem.force)
    optimum = design.optimum
    grid = problem.amplitudes_numpy(optimum)
    casadi = problem.amplitudes(optimum)
    casadi_vs_numpy = _relative(np.max(np.abs(casadi - grid)), np.max(np.abs(grid)))
    fine_curve = problem.amplitudes_numpy(optimum, design.curve_speeds_mps)
    fine_grid_excess = _relative(fine_curve.max() - grid.max(), grid.max())
    worst_speed, worst_car = np.unravel_index(np.argmax(fine_curve), fine_curve.shape)
    speed = float(design.curve_speeds_mps[worst_speed])
    force = dataclasses.replace(problem.force, speed=speed, frequency=None)
    abscissa = problem.spectral_abscissa(optimum)
    simulated, duration = _simulated_amplitude(design.params, force, int(worst_car), problem.yaw_weight,
                                               -abscissa)
    steady = float(fine_curve[worst_speed, worst_car])
    return Verification(casadi_vs_numpy=casadi_vs_numpy, fine_grid_excess=fine_grid_excess,
                        simulation_vs_steady_state=_relative(abs(simulated - steady), steady),
                        simulated_duration_s=duration, spectral_abscissa=abscissa, sigma=problem.sigma)


def _spectral_comfort(train: TrainParameters, problem: DamperProblem, force: BuffetingForce, car: int) -> tuple:
    """W_d-weighted RMS (3,) of car ``car``'s floor points, their weighted PSDs (3, n_f) and the grid (Hz):
    `trainss.buffeting_response` for the paper's car, `trainss.ride_response` for a bogie train."""
    if isinstance(train, BogieTrainParameters):
        response = ride_response(train, comfort_sources(train, force, problem.track), keep_psd=True,
                                 en12299=False)
        stats = response.combined
        assert response.psd_f_hz is not None and stats.psd_accel is not None  # kept: keep_psd=True
        f = response.psd_f_hz[0][np.isfinite(response.psd_f_hz[0])]
        return stats.a_wd_rms_mps2[0, car], stats.psd_accel[0, car][:, :f.size] * weighting_gain(f) ** 2, f
    response = buffeting_response(train, force, keep_psd=True, en12299=False, modes=False)
    assert response.psd_f_hz is not None and response.psd_accel is not None  # kept: keep_psd=True
    f = response.psd_f_hz[0]
    return response.a_wd_rms_mps2[0, car], response.psd_accel[0, car] * weighting_gain(f) ** 2, f


def _simulated_comfort(train: TrainParameters, problem: DamperProblem, force: BuffetingForce, car: int,
                       seed: int = 0) -> tuple:
    """Sample RMS (3,) of car ``car``'s W_d-weighted floor accelerations over a seeded record, and its length (s).

    The paper's car: `trainss.simulate_buffeting`. A bogie train: the plant's ``comfort`` outputs driven
    by seeded records of the buffeting forces (`trainss.buffeting_forces`) and of the track
    (`trainss.TrackIrregularity.realisation`) through `control.forced_response`.
    """
    if not isinstance(train, BogieTrainParameters):
        dt = min(0.01, 1 / (4 * force.band_hz(train)[1]))      # Nyquist twice the band's top
        sim = simulate_buffeting(train, force, np.arange(0.0, _COMFORT_RECORD_S, dt), seed=seed)
        return sim.a_wd_rms()[car], _COMFORT_RECORD_S
    sources = comfort_sources(train, force, problem.track)
    # the track's alignment reaches U / (1 m) (83 Hz at 300 km/h): a 2 ms step resolves it
    dt, settle = 0.002, 20.0
    timepts = np.arange(0.0, settle + _BOGIE_RECORD_S, dt)
    groups = ["forces" if isinstance(source, BuffetingForce) else "track" for source in sources.values()]
    sys = plant(train, "comfort", inputs=groups, output_cars={"comfort": [car + 1]})
    records = [buffeting_forces(train, source, timepts, seed=seed) if isinstance(source, BuffetingForce)
               else source.realisation(train, timepts, seed=seed + 1).inputs for source in sources.values()]
    outputs = control.forced_response(sys, timepts, np.hstack(records).T).outputs[:, timepts >= settle]
    return np.sqrt(np.mean(outputs**2, axis=1)), _BOGIE_RECORD_S


def _verify_comfort(design: DamperDesign, problem: DamperProblem, force: BuffetingForce) -> Verification:
    """CasADi against the numeric route on the same nodes; the quadrature against the converged response
    over the fine speeds; a simulated record's sample RMS against the spectral one (statistical tolerance)."""
    optimum = design.optimum
    cars = problem.comfort_cars
    quad = problem.functions["quadrature"]
    on_nodes = quad.a_wd_rms(design.params)[:, cars].reshape(problem.speeds_mps.size, -1)
    casadi = problem.amplitudes(optimum)
    casadi_vs_numpy = float(np.max(np.abs(casadi - on_nodes)) / np.max(on_nodes))
    fine_curve = problem.amplitudes_numpy(optimum, design.curve_speeds_mps).reshape(
        design.curve_speeds_mps.size, cars.size, -1)
    fine_grid_excess = float(fine_curve.max() / casadi.max() - 1)
    worst = np.unravel_index(np.argmax(fine_curve), fine_curve.shape)
    train = design.params.replace(U=float(design.curve_speeds_mps[worst[0]]))
    car, position = int(cars[worst[1]]), int(worst[2])
    expected, weighted, f = _spectral_comfort(train, problem, force, car)
    sampled, record = _simulated_comfort(train, problem, force, car)
    # the relative standard deviation of a sample RMS over one period T: 1 / (2 sqrt(B_eff T)),
    # B_eff = (int G df)^2 / int G^2 df of the weighted PSD G (a Gaussian record)
    bandwidth = np.trapezoid(weighted[position], f) ** 2 / np.trapezoid(weighted[position] ** 2, f)
    tolerance = 4 / (2 * math.sqrt(bandwidth * record))
    abscissa = problem.spectral_abscissa(optimum)
    return Verification(casadi_vs_numpy=casadi_vs_numpy, fine_grid_excess=fine_grid_excess,
                        simulation_vs_steady_state=abs(float(sampled[position]) / float(expected[position]) - 1),
                        simulated_duration_s=record, spectral_abscissa=abscissa, sigma=problem.sigma,
                        simulation_tolerance=tolerance)
