"""Figures of the travelling force and the forced responses (`trainss.forcing`, `trainss.response`)."""

from .._checks import one_of
from .._validity import CLEARANCE, OUTSIDE
from ._axes import control_plot, panels

__all__ = ["plot_force_amplitudes", "plot_mode_shapes", "plot_steady_state", "plot_resonance_speeds",
           "plot_resonance_sweep", "plot_travelling_response", "mark_clearance"]


# ---- travelling force and response (trainss.forcing, trainss.response) -------------------------
def plot_force_amplitudes(amps, ax=None, reference_wavelength: float = 30.0):
    """Force and moment amplitudes versus wavelength (Fig. 10).

    Parameters
    ----------
    amps : trainss.forcing.ForceAmplitudes
        The generalized-force amplitudes of one car.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).
    reference_wavelength : float
        Wavelength (m) at which both curves are scaled to magnitude 1.

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the lateral force and the yaw moment, then the zero
        line.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import force_amplitudes, preset
    >>> cplt = force_amplitudes(preset("sakuma2008-table2"), [10.0, 20.0, 30.0]).plot()
    >>> len(cplt.legend[0, 0].get_texts())
    2
    """
    lateral, yaw = amps.scaled(reference_wavelength)
    grid, before = panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.plot(amps.wavelength, lateral, "C0-", label=r"$\bar Q_y$ (lateral force)")
    ax.plot(amps.wavelength, yaw, "C3--", label=r"$\bar Q_\alpha$ (yaw moment)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"wavelength $\lambda_E$ [m]")
    ax.set_ylabel(f"amplitude / |amplitude at {reference_wavelength:g} m| [1]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return control_plot(grid, before)


def plot_mode_shapes(shapes, ax=None):
    """Cars as line segments at snapshots of a period (Figs. 11d, 14).

    Parameters
    ----------
    shapes : trainss.response.ModeShapes
        The snapshots; one panel each, the cars' lateral positions in mm.
    ax : array of matplotlib.axes.Axes, optional
        One Axes per snapshot, top to bottom (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes`` (n_snapshots, 1); ``lines[i, 0]`` starts with one segment
        per car.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import TravellingForce, preset, steady_state
    >>> ss = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0))
    >>> ss.snapshots([0, 0.5]).plot().axes.shape
    (2, 1)
    """
    from fractions import Fraction

    import numpy as np

    lines = shapes.body_lines()
    n = lines.shape[0]
    grid, before = panels(ax, n, figsize=(6.4, 0.6 + 1.1 * n), sharex=True, sharey=True)
    scale = np.abs(lines[..., 1]).max() or 1.0
    for panel, frame, fraction in zip(grid[:, 0], lines, shapes.fractions):
        for j, car in enumerate(frame):
            panel.plot(car[:, 0], 1e3 * car[:, 1], "-", color=f"C{j}", lw=2.5)
        panel.set_ylim(-1.2e3 * scale, 1.2e3 * scale)
        panel.axhline(0.0, color="0.7", lw=0.6)
        panel.set_ylabel("w [mm]")
        when = Fraction(float(fraction)).limit_denominator(24)
        moment = panel.secondary_yaxis("right")  # the snapshot's time, beside the panel
        moment.set_yticks([])
        moment.set_ylabel(f"t = {when} T" if when else "t = 0", rotation=0, ha="left", va="center")
    grid[-1, 0].set_xlabel("distance from the head [m]")
    return control_plot(grid, before)


def plot_steady_state(ss, ax=None):
    """Per-car amplitude and phase (one speed) or |y| versus V_E.

    Parameters
    ----------
    ss : trainss.response.SteadyState
        The response. At one speed: amplitude (mm) and phase (deg) of every
        car; at several: |y| (m) and |alpha| (rad) of every car versus the
        force speed.
    ax : array of 2 matplotlib.axes.Axes, optional
        The two panels, top to bottom (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes`` (2, 1).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import TravellingForce, preset, steady_state
    >>> cplt = steady_state(preset("sakuma2008-table2"), TravellingForce(wavelength=30.0)).plot()
    >>> cplt.axes.shape, len(cplt.lines[0, 0])
    ((2, 1), 2)
    """
    import numpy as np

    grid, before = panels(ax, 2, figsize=(6.4, 5.0))
    top, bottom = grid[:, 0]
    cars = np.arange(1, ss.n_cars + 1)
    if len(ss.speeds) == 1:
        half = ss.car_length / 2
        top.plot(cars, 1e3 * ss.y_amplitude[0], "o-", label="|y| [mm]")
        top.plot(cars, 1e3 * half * ss.alpha_amplitude[0], "s--", label=r"$l^*|\alpha|$ [mm]")
        top.set_ylabel("amplitude [mm]")
        bottom.plot(cars, np.degrees(ss.y_phase[0]), "o-", label="arg y")
        bottom.plot(cars, np.degrees(ss.alpha_phase[0]), "s--", label=r"arg $\alpha$")
        bottom.set_ylabel("phase [deg]")
        bottom.set_xlabel("car")
    else:
        for j in range(ss.n_cars):
            top.semilogy(ss.speeds, ss.y_amplitude[:, j], label=f"car {j + 1}")
            bottom.semilogy(ss.speeds, ss.alpha_amplitude[:, j], label=f"car {j + 1}")
        top.set_ylabel("|y| [m]")
        bottom.set_ylabel(r"|$\alpha$| [rad]")
        bottom.set_xlabel("force speed $V_E$ [m/s]")
    for panel in (top, bottom):
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize="small")
    return control_plot(grid, before)


def plot_resonance_speeds(cs, ax=None):
    """Resonance speed of each free-wave branch versus wavelength.

    ``plot_critical_speeds`` is an alias (the paper's name).

    Parameters
    ----------
    cs : trainss.response.ResonanceSpeeds
        The resonance force speeds (m/s) of every branch.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: one curve per branch.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import preset, resonance_speeds
    >>> cplt = resonance_speeds(preset("sakuma2008-table3"), [30.0, 50.0, 100.0]).plot()
    >>> len(cplt.lines[0, 0]) >= 2
    True
    """
    grid, before = panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    for b in range(cs.speeds.shape[1]):
        ax.plot(cs.wavelengths, cs.speeds[:, b], ".-", ms=3, label=f"branch {b + 1}")
    ax.set_xlabel(r"wavelength $\lambda_E$ [m]")
    ax.set_ylabel("resonance speed $V_E$ [m/s]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return control_plot(grid, before)


plot_critical_speeds = plot_resonance_speeds
"""Alias of `plot_resonance_speeds`."""


def mark_clearance(ax, clearance_m: float, scale: float = 1.0, *, both_sides: bool = False):
    """Shade the region beyond the tunnel clearance (no linear model).

    Draws the clearance R* - a as a horizontal line (and its mirror when
    ``both_sides``) and shades the region beyond it, labelled for the legend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes already drawn, whose y axis shows a lateral displacement.
    clearance_m : float
        The tunnel clearance R* - a, m (inf draws nothing).
    scale : float
        Units of the y axis per metre (1e3 for mm).
    both_sides : bool
        Mark -clearance too (signed time histories).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the clearance line(s) drawn (none for inf).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from trainss.plots import mark_clearance
    >>> _, ax = plt.subplots()
    >>> _ = ax.plot([0, 1], [0, 3000])
    >>> cplt = mark_clearance(ax, 2.195, scale=1e3, both_sides=True)
    >>> len(cplt.lines[0, 0]), ax.get_legend_handles_labels()[1][-1]
    (2, 'beyond the tunnel clearance R* - a: outside the linear model')
    """
    import math

    grid, before = panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    if math.isfinite(clearance_m):
        level = clearance_m * scale
        low, high = ax.get_ylim()
        top = max(high, 1.05 * level)
        ax.axhline(level, color="C3", lw=0.9, ls="--")
        ax.axhspan(level, top, color="C3", alpha=0.08, lw=0,
                   label=f"beyond {CLEARANCE}: {OUTSIDE}")
        if both_sides:
            ax.axhline(-level, color="C3", lw=0.9, ls="--")
            ax.axhspan(min(low, -1.05 * level), -level, color="C3", alpha=0.08, lw=0)
            low = min(low, -1.05 * level)
        ax.set_ylim(low, top)
    return control_plot(grid, before)


def plot_resonance_sweep(sweep, ax=None):
    """Steady-state |y| of one car versus V_E, resonances marked.

    Parameters
    ----------
    sweep : trainss.response.ResonanceSweep
        The sweep: steady amplitude (m) versus force speed (m/s), the
        transient maxima where simulated, and the free-wave resonance speeds;
        the region beyond the tunnel clearance is shaded when the sweep
        reaches it.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]`` starts with the steady-state curve.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from trainss import TravellingForce, preset, resonance_sweep
    >>> s = resonance_sweep(preset("sakuma2008-table3"), TravellingForce(wavelength=50.0), np.arange(30, 40.0))
    >>> s.plot().lines[0, 0][0].get_label()
    'steady state, car 3'
    """
    grid, before = panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.semilogy(sweep.speeds, sweep.amplitude, "C0-", lw=1, label=f"steady state, car {sweep.car}")
    if sweep.transient_speeds.size:
        ax.semilogy(sweep.transient_speeds, sweep.transient_maximum, "C1.-", ms=3,
                    label=f"max over the simulated window, car {sweep.car}")
    for i, v in enumerate(sweep.resonance_speeds):
        ax.axvline(v, color="C3", ls=":", lw=1, label="free-wave resonance speed" if i == 0 else None)
    if sweep.warning:
        mark_clearance(ax, sweep.clearance_m)
    ax.set_xlabel("force speed $V_E$ [m/s]")
    ax.set_ylabel("lateral amplitude [m]")
    ax.set_title(rf"$\lambda_E$ = {sweep.wavelength:g} m")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize="small")
    return control_plot(grid, before)


def plot_travelling_response(resp, signals=("y", "alpha"), time_scale: float | None = None,
                             window=None, ax=None):
    """Time histories of y[j] and/or alpha[j] of every car.

    Parameters
    ----------
    resp : control.TimeResponseData
        From `trainss.simulate`, with outputs ``y[j]`` (m) and ``alpha[j]``
        (rad); drawn in mm and mrad.
    signals : sequence of {"y", "alpha"}
        The signal groups, one panel each, top to bottom.
    time_scale : float, optional
        Omega0 (1/s): draw against tau = Omega0 t, as Part 2 does (default:
        t in s).
    window : tuple of float, optional
        (start, stop) of the abscissa, in the drawn time unit (s, or tau).
    ax : array of matplotlib.axes.Axes, optional
        One Axes per signal group (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes`` (len(signals), 1); ``lines[i, 0]`` one curve per car.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> from trainss import TravellingForce, preset, simulate
    >>> from trainss.plots import plot_travelling_response
    >>> r = simulate(preset("sakuma2008-table2", n_cars=2), TravellingForce(wavelength=30.0), np.linspace(0, 1, 11))
    >>> cplt = plot_travelling_response(r)
    >>> cplt.axes.shape, len(cplt.lines[0, 0])
    ((2, 1), 2)
    """
    import numpy as np

    for name in signals:
        one_of("signals", name, ("y", "alpha"))
    grid, before = panels(ax, len(signals), figsize=(6.4, 0.6 + 2.4 * len(signals)), sharex=True)
    t = resp.time * (time_scale if time_scale else 1.0)
    labels = list(resp.output_labels)
    styles = ["-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1))]
    shown = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
    for panel, name in zip(grid[:, 0], signals):
        rows = [i for i, lab in enumerate(labels) if lab.startswith(name + "[")]
        for n, i in enumerate(rows):
            panel.plot(t[shown], 1e3 * np.asarray(resp.outputs)[i][shown], ls=styles[n % len(styles)],
                       label=f"j = {labels[i][len(name) + 1:-1]}")
        panel.set_ylabel("y [mm]" if name == "y" else r"$\alpha$ [mrad]")
        panel.grid(True, alpha=0.3)
        panel.legend(fontsize="small", ncol=5)
    grid[-1, 0].set_xlabel(r"$\tau = \Omega_0 t$" if time_scale else "t [s]")
    return control_plot(grid, before)
