"""Figures of damper design (`trainss.design`): the design, the Pareto front, the locus, the Bode plot."""

from .._checks import real_points
from ..errors import InputError, InputTypeError
from ._axes import control_plot, panels

__all__ = ["plot_damper_design", "plot_pareto_front", "plot_damper_locus", "plot_damper_bode"]


# ---- damper design (trainss.design) -----------------------------------------------------------
def plot_damper_design(design, ax=None):
    """Largest car amplitude versus force speed, before and after.

    Parameters
    ----------
    design : trainss.design.DamperDesign
        The design; its fine-grid curves are drawn, the band shaded.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the baseline and the optimum curve.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import TravellingForce, design_dampers, preset
    >>> d = design_dampers(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=50.0),
    ...                    ["c_f"], speeds=[34.0, 36.0], starts=1, verify=False)
    >>> len(d.plot().lines[0, 0])
    2
    """
    grid, before = panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.plot(design.curve_speeds_mps, 1e3 * design.baseline_curve_m, "k--", label="baseline")
    ax.plot(design.curve_speeds_mps, 1e3 * design.optimum_curve_m, "C0-",
            label=f"optimum ({design.objective}): x{design.reduction_ratio:.3f}")
    ax.axvspan(*design.band_mps, color="0.9", zorder=0)
    ax.set_xlabel("force speed $V_E$ [m/s]")
    ax.set_ylabel("largest car amplitude [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return control_plot(grid, before)


def plot_pareto_front(front, ax=None):
    """Best peak response versus damping budget, baseline marked.

    Parameters
    ----------
    front : trainss.design.ParetoFront
        The front (failed budgets are left out).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the front and the baseline point.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import TravellingForce, pareto_front, preset
    >>> front = pareto_front(preset("sakuma2008-table2", n_cars=2), [1e5, 3e5],
    ...                      TravellingForce(wavelength=50.0), ["c_f"], speeds=[34.0, 36.0], starts=1)
    >>> len(front.plot().lines[0, 0])
    2
    """
    grid, before = panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.plot(1e-3 * front.budgets, 1e3 * front.peak_response_m, "C0o-", label="optimum")
    ax.plot([1e-3 * front.baseline_budget], [1e3 * front.baseline_peak_m], "ks", label="baseline")
    ax.set_xlabel("damping budget [kN s/m]")
    ax.set_ylabel("peak response in the band [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return control_plot(grid, before)


def plot_damper_locus(data, ax=None, **kwargs):
    """Root locus of the train versus one damper (python-control).

    Parameters
    ----------
    data : control.PoleZeroData
        From `trainss.design.damper_locus`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).
    **kwargs
        Keyword arguments of `control.pole_zero_plot` (e.g. ``grid``,
        ``xlim``, ``ylim``, ``title``); an unknown one is a ``TypeError``.

    Returns
    -------
    control.ControlPlot

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from trainss import damper_locus, preset
    >>> from trainss.plots import plot_damper_locus
    >>> cplt = plot_damper_locus(damper_locus(preset("sakuma2008-table2", n_cars=2), "c_f",
    ...                                       np.linspace(0, 2e5, 5)))
    >>> cplt.axes.shape
    (1, 1)
    """
    import control

    grid, _ = panels(ax, 1, figsize=(6.4, 4.8))
    kwargs.setdefault("title", f"root locus: {data.sysname}")
    return control.pole_zero_plot(data, ax=grid[0, 0], **kwargs)


def plot_damper_bode(before, after, omega=None, *, ax=None):
    """Bode plot of one channel before and after a design.

    Parameters
    ----------
    before, after : control.LTI or control.FrequencyResponseData
        The channel of the two trains to compare, a force to a displacement
        (the magnitude axis reads m/N), e.g.
        ``trainss.plant(params)["y[3]", "Fy[3]"]`` for the baseline and for
        ``design.params``; the title names the first one's output and input.
    omega : array_like, optional
        Angular frequencies, rad/s, for systems (default 400 points from 0.5
        to 30 rad/s); frequency responses are drawn at their own.
    ax : array of 2 matplotlib.axes.Axes, optional
        The magnitude and phase panels, top to bottom (default: a new figure).

    Returns
    -------
    control.ControlPlot
        From `control.bode_plot`: ``axes`` (2, 1), ``lines[0, 0]`` the two
        magnitude curves.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import plant, preset
    >>> from trainss.plots import plot_damper_bode
    >>> p = preset("sakuma2008-table2", n_cars=2)
    >>> cplt = plot_damper_bode(plant(p)["y[2]", "Fy[2]"], plant(p.replace(c_eta=5e4))["y[2]", "Fy[2]"])
    >>> cplt.axes.shape, len(cplt.lines[0, 0]), cplt.axes[0, 0].get_title()
    ((2, 1), 2, 'y[2] / Fy[2] before and after')
    """
    import control
    import numpy as np

    systems = (before, after)
    for name, system in zip(("before", "after"), systems):
        if not isinstance(system, control.LTI):
            raise InputTypeError(f"{name} = {system!r} is not a control.LTI system or "
                                 "control.FrequencyResponseData")
        if system.ninputs != 1 or system.noutputs != 1:
            raise InputError(f"{name} has {system.ninputs} input(s) and {system.noutputs} output(s); "
                             "give one channel, e.g. plant(params)['y[3]', 'Fy[3]']")
    given = [isinstance(system, control.FrequencyResponseData) for system in systems]
    if any(given) and omega is not None:
        raise InputError("omega is for systems; frequency responses are drawn at their own frequencies")
    omega = (np.logspace(np.log10(0.5), np.log10(30.0), 400) if omega is None
             else real_points("omega", omega, low=0.0, low_open=True, unit="rad/s"))
    responses = [system if is_response else control.frequency_response(system, omega)
                 for system, is_response in zip(systems, given)]
    grid, _ = panels(ax, 2, figsize=(6.4, 4.8), sharex=True, layout="constrained")
    cplt = control.bode_plot(responses, ax=grid, label=["before", "after"])
    channel = f"{before.output_labels[0]} / {before.input_labels[0]}"
    # on given axes python-control sets no figure title: the plot's title goes on its top panel
    grid[0, 0].set_title(f"{channel} before and after", fontsize="medium")
    grid[0, 0].set_ylabel(f"|{channel}| [m/N]")
    return cplt
