"""Trade-offs of a damper design: the Pareto front over budgets, and eigenvalue loci of one damper."""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._arguments import check_instance, check_params
from .._checks import monotonic_grid, one_of, real_points
from ..buffeting import BuffetingForce
from ..errors import DesignError, InputError, InputTypeError
from ..forcing import TravellingForce
from ..parameters import TrainParameters
from ..plots import plot_pareto_front
from ..stability import eigen_loci
from ._solve import fine_speeds
from .problem import damper_problem, dampers_of
from .results import DamperDesign, design_dampers

__all__ = ["ParetoFront", "pareto_front", "damper_locus"]


@dataclass(frozen=True, eq=False)
class ParetoFront:
    """Best peak response versus damping budget.

    ``peak_response_m`` is NaN where the design failed; ``statuses`` says why.

    Attributes
    ----------
    budgets : ndarray
        Damping budgets, N s/m, ascending.
    peak_response_m : ndarray
        Best peak car amplitude in the band at each budget, m.
    baseline_budget : float
        Equivalent total damping of the baseline train's dampers, N s/m.
    baseline_peak_m : float
        The baseline train's peak car amplitude in the band, m.
    statuses : tuple of str
        IPOPT's status of each budget's design (or the starts' statuses,
        joined, where the design failed).
    designs : tuple of DamperDesign or None
        Each budget's design (None where it failed).

    Examples
    --------
    >>> from trainss import TravellingForce, pareto_front, preset
    >>> front = pareto_front(preset("sakuma2008-table2", n_cars=2), [1e5, 2e5],
    ...                      TravellingForce(wavelength=50.0), ["c_f"], speeds=[34.0, 36.0], starts=1)
    >>> front.statuses
    ('Solve_Succeeded', 'Solve_Succeeded')
    """

    budgets: np.ndarray
    peak_response_m: np.ndarray
    baseline_budget: float
    baseline_peak_m: float
    statuses: tuple[str, ...]
    designs: tuple

    def plot(self, ax=None):
        """Peak response versus budget, with the baseline marked.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (default: a new figure).

        Returns
        -------
        control.ControlPlot
            See `trainss.plots.plot_pareto_front`.

        Examples
        --------
        >>> from trainss import TravellingForce, pareto_front, preset
        >>> front = pareto_front(preset("sakuma2008-table2", n_cars=2), [1e5, 2e5],
        ...                      TravellingForce(wavelength=50.0), ["c_f"], speeds=[34.0, 36.0], starts=1)
        >>> front.plot().axes[0, 0].get_xlabel()
        'damping budget [kN s/m]'
        """
        return plot_pareto_front(self, ax=ax)

    def to_xarray(self):
        """An ``xarray.Dataset`` with coordinate ``budget`` (N s/m).

        Examples
        --------
        >>> from trainss import TravellingForce, pareto_front, preset
        >>> front = pareto_front(preset("sakuma2008-table2", n_cars=2), [1e5, 2e5],
        ...                      TravellingForce(wavelength=50.0), ["c_f"], speeds=[34.0, 36.0], starts=1)
        >>> front.to_xarray().peak_response.dims
        ('budget',)
        """
        import xarray as xr

        return xr.Dataset({"peak_response": ("budget", self.peak_response_m, {"units": "m"})},
                          coords={"budget": ("budget", self.budgets, {"units": "N s/m"})},
                          attrs={"baseline_budget": self.baseline_budget,
                                 "baseline_peak_m": self.baseline_peak_m})


def pareto_front(params: TrainParameters, budgets: Any, force: TravellingForce | BuffetingForce | None = None,
                 variables: Sequence[str] | str | None = None, **options: Any) -> ParetoFront:
    """Optimal peak response for each damping budget (N s/m).

    Each budget's design also starts from the previous budget's optimum.

    Parameters
    ----------
    params : TrainParameters
        The baseline train.
    budgets : array_like
        Damping budgets, N s/m (> 0; designed, and returned, in ascending order).
    force : TravellingForce or BuffetingForce, optional
        As in `design_dampers`.
    variables : sequence of str or str, optional
        Design variables, as in `design_dampers` (default: the train's dampers).
    **options
        Keyword arguments of `design_dampers` other than ``budget`` and
        ``initial``, which the front sets (``verify`` defaults to False).

    Returns
    -------
    ParetoFront

    Raises
    ------
    TypeError
        For ``budget``, ``initial`` or a keyword `design_dampers` does not take.

    Examples
    --------
    >>> from trainss import TravellingForce, pareto_front, preset
    >>> front = pareto_front(preset("sakuma2008-table2", n_cars=2), [1e5, 3e5],
    ...                      TravellingForce(wavelength=50.0), ["c_f", "c_b"],
    ...                      speeds=[34.0, 36.0], starts=1)
    >>> bool(front.peak_response_m[1] < front.peak_response_m[0])
    True
    """
    check_params(params)
    if force is not None:
        check_instance("force", force, (TravellingForce, BuffetingForce),
                       "give a trainss.TravellingForce(wavelength=...) or a trainss.BuffetingForce")
    allowed = set(inspect.signature(design_dampers).parameters) - {"params", "force", "variables", "budget",
                                                                    "initial"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise InputTypeError(f"pareto_front() got unexpected keyword argument(s) {unknown}; it takes those of "
                        f"design_dampers except budget (set from budgets) and initial: {sorted(allowed)}")
    budgets = np.sort(real_points("budgets", budgets, low=0.0, low_open=True, unit="N s/m"))
    options.setdefault("verify", False)
    peaks: list[float] = []
    statuses: list[str] = []
    designs: list[DamperDesign | None] = []
    initial: list = []
    for budget in budgets:
        try:
            design = design_dampers(params, force, variables, budget=float(budget),
                                    initial=initial, **options)
        except DesignError as exc:
            peaks.append(math.nan)
            statuses.append("; ".join(exc.statuses))
            designs.append(None)
            continue
        peaks.append(design.peak_response_m)
        statuses.append(design.status)
        designs.append(design)
        initial = [design.optimum]
    reference = damper_problem(params, force, variables, budget=None,
                               **{k: v for k, v in options.items()
                                  if k in ("layout", "speeds", "band", "n_speeds", "yaw_weight", "objective",
                                           "car", "track")})
    baseline = reference.baseline_values()
    baseline_peak = float(reference.amplitudes_numpy(baseline, fine_speeds(reference)).max())
    return ParetoFront(budgets=budgets, peak_response_m=np.array(peaks),
                       baseline_budget=reference.budget_used(baseline), baseline_peak_m=baseline_peak,
                       statuses=tuple(statuses), designs=tuple(designs))


def damper_locus(params: TrainParameters, name: str, values: Any):
    """Eigenvalue loci of the train versus one uniform damper.

    The loci of `trainss.eigen_loci` with ``parameter=name``, as a
    `control.PoleZeroData` (`EigenLoci.to_pole_zero_data`): ``gains`` are the
    damper values (SI) and ``loci`` (n_values, 4N) the eigenvalues (1/s), each
    column one branch, followed from value to value by eigenvector similarity;
    draw it with `control.pole_zero_plot` or `trainss.plots.plot_damper_locus`.

    Parameters
    ----------
    params : TrainParameters
        The train.
    name : str
        The damper, one of the train's (`dampers_of`).
    values : array_like
        Its values (N s/m, or N m s/rad for ``c_theta``, ``c_yaw_sec``), >= 0 and strictly
        monotonic.

    Returns
    -------
    control.PoleZeroData

    Examples
    --------
    >>> import numpy as np
    >>> from trainss import damper_locus, preset
    >>> data = damper_locus(preset("sakuma2008-table2", n_cars=2), "c_eta", np.linspace(0, 1e5, 3))
    >>> data.loci.shape
    (3, 8)
    """
    check_params(params)
    one_of("name", name, dampers_of(params))
    if name in ("c_eta", "c_theta") and params.n_cars < 2:
        raise InputError(f"name = {name!r} is a coupler damper, but n_cars = 1 has no joint")
    values = monotonic_grid("values", values, low=0.0, unit=params.unit(name))
    return eigen_loci(params, parameter=name, values=values).to_pole_zero_data()
