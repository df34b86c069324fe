"""Figures of the toolbox's results (matplotlib and python-control).

Each function draws one kind of result: the waves (dispersion, wave loci,
transmission), damper designs, eigenvalue loci and stability maps, the force
amplitudes and the forced responses; the results' ``.plot()`` methods call
them. matplotlib is imported inside the functions, so ``import trainss`` does
not import it.

The plotting contract (python-control's)
-----------------------------------------
Every plot function, and every result's ``.plot()``, takes ``ax=``: one
`matplotlib.axes.Axes` where it draws one panel, or an array (or sequence) of
Axes, one per panel, where it draws several (``plot_dispersion`` three,
``plot_wave_loci`` two, ...; the docstring says how many). Without ``ax`` it
draws on a new pyplot figure. It returns a `control.ControlPlot`:
``axes`` is the 2-D array of the Axes drawn on (one column, a row per panel),
``lines[i, j]`` the list of `matplotlib.lines.Line2D` this call drew on
``axes[i, j]`` (curves and reference lines, in drawing order), ``figure`` the
figure, and ``legend[i, j]`` the legend of ``axes[i, j]`` (None where there is
none). ``mark_clearance`` adds to axes already drawn, so its ``ax`` is
required; it returns the same kind of object.

One module per family of results: `waves`, `dampers`, `stability`,
`responses` (the travelling force and the forced responses),
`random_responses` (buffeting and ride comfort) and `active`; the private
`_axes` checks ``ax=`` and builds the `control.ControlPlot`.
"""

from .active import plot_active_design, plot_active_robustness
from .dampers import plot_damper_bode, plot_damper_design, plot_damper_locus, plot_pareto_front
from .random_responses import plot_buffeting_response, plot_ride_response
from .responses import (
    mark_clearance,
    plot_critical_speeds as plot_critical_speeds,
    plot_force_amplitudes,
    plot_mode_shapes,
    plot_resonance_speeds,
    plot_resonance_sweep,
    plot_steady_state,
    plot_travelling_response,
)
from .stability import plot_eigen_loci, plot_root_locus, plot_stability_map
from .waves import plot_dispersion, plot_transmission, plot_wave_loci

__all__ = ["plot_dispersion", "plot_wave_loci", "plot_transmission",
           "plot_damper_design", "plot_pareto_front", "plot_damper_locus", "plot_damper_bode",
           "plot_eigen_loci", "plot_root_locus", "plot_stability_map",
           "plot_force_amplitudes", "plot_mode_shapes", "plot_steady_state", "plot_resonance_speeds",
           "plot_resonance_sweep", "plot_travelling_response", "mark_clearance",
           "plot_buffeting_response", "plot_active_design", "plot_active_robustness", "plot_ride_response"]
