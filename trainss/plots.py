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
"""

from ._checks import car_index, one_of, positive_int, real_points
from ._validity import CLEARANCE, OUTSIDE
from .comfort import EN12299_COMFORT_SCALE, SPERLING_COMFORT_SCALE, weighting_gain
from .errors import InputError, InputTypeError

__all__: list[str] = []


def _panels(ax, rows: int, *, figsize: tuple[float, float], **subplots):
    """The (rows, 1) array of Axes to draw on, and how many lines each already holds.

    ``ax`` is checked (``rows`` Axes, in an array or sequence, or one Axes when
    ``rows`` is 1); None makes a new pyplot figure.
    """
    import numpy as np
    from matplotlib.axes import Axes

    if ax is None:
        import matplotlib.pyplot as plt

        _, grid = plt.subplots(rows, 1, squeeze=False, figsize=figsize, **subplots)
    else:
        given = [ax] if isinstance(ax, Axes) else list(np.ravel(np.asarray(ax, dtype=object)))
        if not all(isinstance(a, Axes) for a in given):
            raise InputTypeError(f"ax = {ax!r} is not a matplotlib Axes or an array of Axes")
        if len(given) != rows:
            raise InputError(f"ax has {len(given)} Axes; this plot draws {rows} panel(s): give {rows} Axes")
        grid = np.empty((rows, 1), dtype=object)
        grid[:, 0] = given
    return grid, np.array([[len(a.lines)] for a in grid[:, 0]])


def _control_plot(grid, before):
    """The `control.ControlPlot` of what was drawn on ``grid`` since ``before`` (from `_panels`)."""
    import control
    import numpy as np

    lines = np.empty(grid.shape, dtype=object)
    legend = np.empty(grid.shape, dtype=object)
    for index in np.ndindex(grid.shape):
        lines[index] = list(grid[index].lines[before[index]:])
        legend[index] = grid[index].get_legend()
    return control.ControlPlot(lines, grid, grid[0, 0].figure, legend=legend)


# ---- waves (trainss.waves) ------------------------------------------------------------------
def plot_dispersion(disp, *, abscissa: str = "k", ax=None):
    """Plot f, c_ph and c_gp of a `trainss.waves.Dispersion`.

    Parameters
    ----------
    disp : trainss.waves.Dispersion
        The curves.
    abscissa : {"k", "wavelength"}
        Phase change per car (rad) or wavelength 2 pi l_car/|k| (m, log axis).
    ax : array of 3 matplotlib.axes.Axes, optional
        The panels of f, c_ph and c_gp, top to bottom (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes`` (3, 1); ``lines[i, 0]`` the two curves of each mode (four
        for the paper's car, 2 d for a bogie car's cell of d coordinates).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import dispersion, preset
    >>> from trainss.plots import plot_dispersion
    >>> cplt = plot_dispersion(dispersion(preset("sakuma2008-table1-vacuum"), [0.5, 1.0]), abscissa="wavelength")
    >>> cplt.axes.shape, cplt.axes[2, 0].get_xscale()
    ((3, 1), 'log')
    """
    import numpy as np

    one_of("abscissa", abscissa, ("k", "wavelength"))
    grid, before = _panels(ax, 3, figsize=(6.4, 7.8), sharex=True)
    ax_f, ax_ph, ax_gp = grid[:, 0]
    order = np.argsort(disp.k)
    x = disp.k[order] if abscissa == "k" else disp.wavelength[order]
    for branch in range(disp.omega.shape[1]):
        style = dict(color=f"C{disp.mode[branch] - 1}", ls="-" if branch % 2 == 0 else "--",
                     label=f"Mode {disp.mode[branch]} ({disp.kind[branch]})" if branch % 2 == 0 else None)
        ax_f.plot(x, disp.f_hz[order, branch], **style)
        ax_ph.plot(x, disp.phase_velocity[order, branch], **style)
        ax_gp.plot(x, disp.group_velocity[order, branch], **style)
    ax_f.set_ylabel("Re f [Hz]")
    ax_ph.set_ylabel("c_ph [m/s]")
    ax_gp.set_ylabel("c_gp [m/s]")
    ax_ph.set_yscale("symlog", linthresh=10.0)
    ax_f.legend(loc="best", fontsize="small")
    ax_gp.set_xlabel("k [rad per car]" if abscissa == "k" else "wavelength [m]")
    if abscissa == "wavelength":
        ax_gp.set_xscale("log")
    for panel in (ax_f, ax_ph, ax_gp):
        panel.grid(True, alpha=0.3)
    return _control_plot(grid, before)


def plot_wave_loci(loci, *, dimensionless: bool = True, ax=None):
    """Plot Re and Im of omega versus speed (`waves.WaveLoci`).

    Parameters
    ----------
    loci : trainss.waves.WaveLoci
        The loci.
    dimensionless : bool
        Part 2's omega and u (on the loci's k0), else rad/s and m/s.
    ax : array of 2 matplotlib.axes.Axes, optional
        The panels of Re omega and Im omega, top to bottom (default: a new
        figure).

    Returns
    -------
    control.ControlPlot
        ``axes`` (2, 1).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import preset, wave_loci
    >>> from trainss.plots import plot_wave_loci
    >>> cplt = plot_wave_loci(wave_loci(preset("sakuma2008-table1-air"), 1.0, [0.0, 10.0]), dimensionless=False)
    >>> cplt.axes[1, 0].get_xlabel()
    'U [m/s]'
    """
    grid, before = _panels(ax, 2, figsize=(6.4, 5.4), sharex=True)
    ax_re, ax_im = grid[:, 0]
    x = loci.u if dimensionless else loci.speeds
    omega = loci.omega_dimensionless if dimensionless else loci.omega
    for branch in range(loci.omega.shape[1]):
        style = dict(color=f"C{loci.mode[branch] - 1}", ls="-" if branch % 2 == 0 else "--",
                     label=f"Mode {loci.mode[branch]}" if branch % 2 == 0 else None)
        ax_re.plot(x, omega[:, branch].real, **style)
        ax_im.plot(x, omega[:, branch].imag, **style)
    for onset in loci.onsets:
        for panel in (ax_re, ax_im):
            panel.axvline(onset.u if dimensionless else onset.U_mps, color="k", lw=0.8, ls=":")
        ax_re.annotate(f"{onset.type}\nu = {onset.u:.1f}", (onset.u if dimensionless else onset.U_mps, 0),
                       fontsize="small", xytext=(4, 4), textcoords="offset points")
    unit = "" if dimensionless else " [rad/s]"
    ax_re.set_ylabel("Re omega" + unit)
    ax_im.set_ylabel("Im omega" + unit + " (< 0 grows)")
    ax_im.set_xlabel("u" if dimensionless else "U [m/s]")
    ax_re.set_title(f"k = {loci.k:.4g} rad per car")
    ax_re.legend(loc="best", fontsize="small")
    for panel in (ax_re, ax_im):
        panel.grid(True, alpha=0.3)
    return _control_plot(grid, before)


def plot_transmission(trans, *, ax=None, floor_db: float = 120.0):
    """Bode-style plot of a `Transmission` (y_N over Fy[1]).

    Parameters
    ----------
    trans : trainss.response.Transmission
        The response.
    ax : array of 2 matplotlib.axes.Axes, optional
        The gain and phase panels, top to bottom (default: a new figure).
    floor_db : float
        The gain axis shows ``floor_db`` (dB) below the largest gain; deeper
        stop bands are clipped at the axis (they go on falling, by hundreds of
        dB, which no one reads off a plot).

    Returns
    -------
    control.ControlPlot
        ``axes`` (2, 1).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import preset, transmission
    >>> from trainss.plots import plot_transmission
    >>> cplt = plot_transmission(transmission(preset("sakuma2008-table1-vacuum", n_cars=3), [4.0, 5.0]))
    >>> cplt.axes[0, 0].get_ylabel()
    '|y_N / Fy_1| [dB re 1 m/N]'
    """
    import numpy as np

    if not (isinstance(floor_db, (int, float)) and np.isfinite(floor_db) and floor_db > 0):
        raise InputError(f"floor_db = {floor_db!r} is out of range; allowed range (0, inf) dB")
    grid, before = _panels(ax, 2, figsize=(6.4, 5.4), sharex=True)
    ax_mag, ax_phase = grid[:, 0]
    with np.errstate(divide="ignore"):
        gain_db = 20 * np.log10(trans.gain)
    top = float(np.nanmax(gain_db[np.isfinite(gain_db)])) if np.isfinite(gain_db).any() else 0.0
    ax_mag.plot(trans.f_hz, gain_db, color="C0")
    ax_mag.set_ylim(top - floor_db, top + 0.05 * floor_db)
    ax_phase.plot(trans.f_hz, np.degrees(trans.phase), color="C0")
    ax_mag.set_ylabel("|y_N / Fy_1| [dB re 1 m/N]")
    ax_phase.set_ylabel("phase [deg]")
    ax_phase.set_xlabel("f [Hz]")
    ax_mag.set_title(f"{trans.n_cars}-car train: last car's response to a force on the first")
    for panel in (ax_mag, ax_phase):
        panel.grid(True, alpha=0.3)
    return _control_plot(grid, before)


__all__ += ["plot_dispersion", "plot_wave_loci", "plot_transmission"]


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
    grid, before = _panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.plot(design.curve_speeds_mps, 1e3 * design.baseline_curve_m, "k--", label="baseline")
    ax.plot(design.curve_speeds_mps, 1e3 * design.optimum_curve_m, "C0-",
            label=f"optimum ({design.objective}): x{design.reduction_ratio:.3f}")
    ax.axvspan(*design.band_mps, color="0.9", zorder=0)
    ax.set_xlabel("force speed $V_E$ [m/s]")
    ax.set_ylabel("largest car amplitude [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _control_plot(grid, before)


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
    grid, before = _panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.plot(1e-3 * front.budgets, 1e3 * front.peak_response_m, "C0o-", label="optimum")
    ax.plot([1e-3 * front.baseline_budget], [1e3 * front.baseline_peak_m], "ks", label="baseline")
    ax.set_xlabel("damping budget [kN s/m]")
    ax.set_ylabel("peak response in the band [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _control_plot(grid, before)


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

    grid, _ = _panels(ax, 1, figsize=(6.4, 4.8))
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
    grid, _ = _panels(ax, 2, figsize=(6.4, 4.8), sharex=True, layout="constrained")
    cplt = control.bode_plot(responses, ax=grid, label=["before", "after"])
    channel = f"{before.output_labels[0]} / {before.input_labels[0]}"
    # on given axes python-control sets no figure title: the plot's title goes on its top panel
    grid[0, 0].set_title(f"{channel} before and after", fontsize="medium")
    grid[0, 0].set_ylabel(f"|{channel}| [m/N]")
    return cplt


__all__ += ["plot_damper_design", "plot_pareto_front", "plot_damper_locus", "plot_damper_bode"]


# ---- stability (trainss.stability, trainss.sweep) -----------------------------------------------
def _shade_stable(ax, x, stable) -> None:
    """Shade the stretches of x where ``stable`` is true."""
    import numpy as np

    stable = np.asarray(stable, dtype=bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], stable.astype(int), [0]])))
    for start, stop in zip(edges[::2], edges[1::2]):
        ax.axvspan(x[start], x[stop - 1], color="C2", alpha=0.12, lw=0, zorder=0)


def plot_eigen_loci(loci, *, ax=None):
    """Re(s) and Im(s) of eigenvalue loci, stable regions shaded.

    Parameters
    ----------
    loci : trainss.stability.EigenLoci
        The tracked eigenvalues; one colour per tracked mode.
    ax : array of 2 matplotlib.axes.Axes, optional
        The panels of Re(s) and Im(s), top to bottom (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes`` (2, 1); ``lines[i, 0]`` starts with one curve per mode.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import eigen_loci, preset
    >>> from trainss.plots import plot_eigen_loci
    >>> cplt = plot_eigen_loci(eigen_loci(preset("sakuma2008-table1-air", n_cars=1), [0, 50, 100]))
    >>> cplt.axes[1, 0].get_xlabel()
    'U [m/s]'
    """
    grid, before = _panels(ax, 2, figsize=(6.4, 5.4), sharex=True)
    ax_re, ax_im = grid[:, 0]
    x = loci.values
    for mode in range(loci.eigenvalues.shape[1]):
        style = dict(color=f"C{mode % 10}", lw=1.0)
        ax_re.plot(x, loci.eigenvalues[:, mode].real, **style)
        ax_im.plot(x, loci.eigenvalues[:, mode].imag / (2 * 3.141592653589793), **style)
    for panel in (ax_re, ax_im):
        _shade_stable(panel, x, loci.stable)
        panel.grid(True, alpha=0.3)
    ax_re.axhline(0.0, color="k", lw=0.8)
    ax_re.set_ylabel("Re s [1/s] (> 0 grows)")
    ax_im.set_ylabel("Im s / 2 pi [Hz]")
    ax_im.set_xlabel(f"{loci.parameter} [{loci.unit}]")
    ax_re.set_title("eigenvalues of the finite train (shaded: stable)")
    return _control_plot(grid, before)


def _damping_ratio_lines(ax, labels_at_most: int = 5) -> None:
    """Constant damping-ratio rays through the origin, labelled at the top edge without overlaps."""
    import numpy as np

    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    if y1 <= 0 or x0 >= 0:
        return
    # Re s = -zeta / sqrt(1 - zeta^2) Im s: the rays crossing the top edge inside the window
    slope_range = (-x0 / y1) if x0 < 0 else 0.0
    zeta_max = slope_range / np.hypot(1.0, slope_range)
    candidates = [z * 10.0**e for e in range(-5, 1) for z in (1, 2, 5) if z * 10.0**e < 0.99]
    chosen, last_x = [], 0.0  # the imaginary axis (zeta = 0) is drawn already
    for zeta in sorted(candidates):
        if zeta > zeta_max:
            break
        x_top = -zeta / np.sqrt(1 - zeta**2) * y1
        if abs(x_top - last_x) >= (x1 - x0) / (labels_at_most + 1):
            chosen.append((zeta, x_top))
            last_x = x_top
    for zeta, x_top in chosen:
        ax.plot([0.0, x_top], [0.0, y1], color="0.6", lw=0.6, ls=":", zorder=0)
        ax.annotate(f"zeta = {zeta:g}", (x_top, y1), xytext=(0, -3), textcoords="offset points", rotation=90,
                    ha="right", va="top", fontsize="x-small", color="0.35")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def plot_root_locus(loci, *, ax=None):
    """Eigenvalue loci in the upper s-plane, coloured by parameter.

    The window is zoomed on the eigenvalues (growth rates of 1e-3 1/s stay
    readable beside frequencies of several rad/s), the unstable half-plane is
    shaded, the parameter is the colour (with a colour bar) and a few rays of
    constant damping ratio are labelled along the top edge.

    Parameters
    ----------
    loci : trainss.stability.EigenLoci
        The tracked eigenvalues (already ordered by mode, so not re-sorted).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]`` starts with one line per mode in the upper half-plane.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import eigen_loci, preset
    >>> from trainss.plots import plot_root_locus
    >>> cplt = plot_root_locus(eigen_loci(preset("sakuma2008-table1-air", n_cars=1), [0, 50, 100]))
    >>> cplt.axes.shape, cplt.axes[0, 0].get_xlabel()
    ((1, 1), 'Re s [1/s]')
    """
    import numpy as np

    grid, before = _panels(ax, 1, figsize=(7.0, 5.0), layout="constrained")
    ax = grid[0, 0]
    eig = loci.eigenvalues
    upper = eig.imag >= 0
    shown = eig[upper] if upper.any() else eig.ravel()
    values = np.broadcast_to(loci.values[:, None], eig.shape)
    for mode in range(eig.shape[1]):
        keep = upper[:, mode]
        if keep.any():
            ax.plot(eig[keep, mode].real, eig[keep, mode].imag, color="0.75", lw=0.8, zorder=1)
    points = ax.scatter(shown.real, shown.imag, c=values[upper] if upper.any() else values.ravel(), s=6,
                        cmap="viridis", zorder=2)
    ax.figure.colorbar(points, ax=ax, label=f"{loci.parameter} [{loci.unit}]")
    re_span = max(float(np.ptp(shown.real)), 1e-12)
    im_span = max(float(np.ptp(shown.imag)), 1e-12)
    x0 = min(float(shown.real.min()), 0.0) - 0.08 * re_span
    x1 = max(float(shown.real.max()), 0.0) + 0.08 * re_span
    y0 = max(float(shown.imag.min()) - 0.08 * im_span, 0.0)
    y1 = float(shown.imag.max()) + 0.08 * im_span
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    if x1 > 0:
        ax.axvspan(0.0, x1, color="C3", alpha=0.08, lw=0, zorder=0)
    ax.axvline(0.0, color="k", lw=0.8)
    _damping_ratio_lines(ax)
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.secondary_yaxis("right", functions=(lambda w: w / (2 * np.pi), lambda f: 2 * np.pi * f)) \
        .set_ylabel("f [Hz]")
    ax.set_title(f"eigenvalue loci versus {loci.parameter} (shaded: unstable)", fontsize="medium")
    ax.grid(True, alpha=0.3)
    return _control_plot(grid, before)


def plot_stability_map(ds, *, variable: str = "max_real_part", ax=None):
    """A stability-map Dataset as a colour map (or a curve).

    Two swept fields give a colour map of ``variable`` (the largest real part
    on a symmetric log scale by default, > 0 unstable) with the first
    critical speed drawn over it when ``U`` is one of the fields; one field
    gives a curve. A third field is shown at its first value.

    Parameters
    ----------
    ds : xarray.Dataset
        From `trainss.stability_map`.
    variable : str
        A data variable of ``ds`` without the ``mode`` dimension.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the curve (one field) or the first critical speed
        (two fields with ``U``; empty otherwise).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import preset, stability_map
    >>> from trainss.plots import plot_stability_map
    >>> ds = stability_map(preset("sakuma2008-table1-air", n_cars=1), {"U": [0, 200, 400],
    ...                    "beta": [0.5, 0.72]}, scheduler="serial", progress=False)
    >>> plot_stability_map(ds).axes[0, 0].get_xlabel()
    'beta [1]'
    """
    import matplotlib.colors
    import numpy as np

    if variable not in ds.data_vars or "mode" in ds[variable].dims:
        names = [n for n in ds.data_vars if "mode" not in ds[n].dims]
        raise InputError(f"variable = {variable!r} is not a map variable; choose from {names}")
    data = ds[variable]
    data = data.isel(dict.fromkeys(data.dims[2:], 0))
    grid, before = _panels(ax, 1, figsize=(6.4, 4.4))
    ax = grid[0, 0]
    label = lambda name: f"{name} [{ds[name].attrs.get('units', '')}]"  # noqa: E731
    if data.ndim == 1:
        dim = data.dims[0]
        ax.plot(ds[dim].values, data.values, "C0.-")
        ax.set_xlabel(label(dim))
        ax.set_ylabel(f"{variable} [{data.attrs.get('units', '')}]")
        ax.grid(True, alpha=0.3)
        return _control_plot(grid, before)
    ydim = "U" if "U" in data.dims else data.dims[0]
    xdim = next(d for d in data.dims if d != ydim)
    values = data.transpose(ydim, xdim).values
    scale = float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 1.0
    if "flag_values" in data.attrs:  # categories (onset_type): one colour each, named on the colour bar
        codes = np.asarray(data.attrs["flag_values"]).ravel()
        names = str(data.attrs.get("flag_meanings", "")).split() or [str(c) for c in codes]
        cmap = matplotlib.colors.ListedColormap([f"C{i}" for i in range(len(codes))])
        edges = np.concatenate([codes - 0.5, [codes[-1] + 0.5]])
        mesh = ax.pcolormesh(ds[xdim].values, ds[ydim].values, values, shading="auto", cmap=cmap,
                             norm=matplotlib.colors.BoundaryNorm(edges, cmap.N))
        bar = ax.figure.colorbar(mesh, ax=ax, ticks=codes, label=variable)
        bar.ax.set_yticklabels(names)
    else:
        norm = None
        if variable == "max_real_part":
            norm = matplotlib.colors.SymLogNorm(linthresh=max(1e-6, 1e-4 * scale), vmin=-scale, vmax=scale)
        mesh = ax.pcolormesh(ds[xdim].values, ds[ydim].values, values, shading="auto",
                             cmap="RdBu_r" if variable == "max_real_part" else "viridis", norm=norm)
        ax.figure.colorbar(mesh, ax=ax, label=f"{variable} [{data.attrs.get('units', '')}]")
    if ydim == "U" and "critical_speed" in ds:
        critical = ds["critical_speed"].isel({d: 0 for d in ds["critical_speed"].dims if d != xdim})
        ax.plot(ds[xdim].values, critical.values, "k-", lw=1.5, label="first critical speed")
        ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel(label(xdim))
    ax.set_ylabel(label(ydim))
    return _control_plot(grid, before)


__all__ += ["plot_eigen_loci", "plot_root_locus", "plot_stability_map"]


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
    grid, before = _panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    ax.plot(amps.wavelength, lateral, "C0-", label=r"$\bar Q_y$ (lateral force)")
    ax.plot(amps.wavelength, yaw, "C3--", label=r"$\bar Q_\alpha$ (yaw moment)")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel(r"wavelength $\lambda_E$ [m]")
    ax.set_ylabel(f"amplitude / |amplitude at {reference_wavelength:g} m| [1]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _control_plot(grid, before)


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
    grid, before = _panels(ax, n, figsize=(6.4, 0.6 + 1.1 * n), sharex=True, sharey=True)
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
    return _control_plot(grid, before)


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

    grid, before = _panels(ax, 2, figsize=(6.4, 5.0))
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
    return _control_plot(grid, before)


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
    grid, before = _panels(ax, 1, figsize=(6.4, 3.6))
    ax = grid[0, 0]
    for b in range(cs.speeds.shape[1]):
        ax.plot(cs.wavelengths, cs.speeds[:, b], ".-", ms=3, label=f"branch {b + 1}")
    ax.set_xlabel(r"wavelength $\lambda_E$ [m]")
    ax.set_ylabel("resonance speed $V_E$ [m/s]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _control_plot(grid, before)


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

    grid, before = _panels(ax, 1, figsize=(6.4, 3.6))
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
    return _control_plot(grid, before)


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
    grid, before = _panels(ax, 1, figsize=(6.4, 3.6))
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
    return _control_plot(grid, before)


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
    grid, before = _panels(ax, len(signals), figsize=(6.4, 0.6 + 2.4 * len(signals)), sharex=True)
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
    return _control_plot(grid, before)


__all__ += ["plot_force_amplitudes", "plot_mode_shapes", "plot_steady_state", "plot_resonance_speeds",
            "plot_resonance_sweep", "plot_travelling_response", "mark_clearance"]


# ---- random buffeting (trainss.buffeting) -------------------------------------------------------
_QUANTITIES = {"a_wd": ("$a_{W_d}$ RMS [m/s$^2$]", "W_d-weighted RMS"),
               "a_yp95": ("$a_{YP95}$ [m/s$^2$]", "EN 12299 a_YP95"),
               "n_mv": ("lateral part of $N_{MV}$ (6 $a_{YP95}$)", "N_MV lateral"),
               "wz": ("Sperling $W_z$", "Sperling Wz")}
_SPEED_UNITS = {"mps": (1.0, "m/s"), "kmh": (3.6, "km/h")}


def _comfort_values(resp, quantity: str):
    """(n_speeds, N, n_positions) of the quantity drawn."""
    if quantity in ("a_yp95", "n_mv") and resp.a_yp95_mps2 is None:
        raise InputError(f"quantity = {quantity!r} needs a_YP95; call buffeting_response(..., en12299=True)")
    return {"a_wd": resp.a_wd_rms_mps2, "wz": resp.wz, "a_yp95": resp.a_yp95_mps2,
            "n_mv": resp.n_mv_lateral}[quantity]


def _comfort_bands(ax, quantity: str) -> None:
    """Shade the comfort scale's classes of the quantity (EN 12299 for a_YP95 and N_MV, Sperling for Wz)
    behind the lines, labelled at the right edge, without moving the axis limits."""
    import matplotlib.transforms

    scale = {"n_mv": (EN12299_COMFORT_SCALE, 1.0), "a_yp95": (EN12299_COMFORT_SCALE, 1 / 6),
             "wz": (SPERLING_COMFORT_SCALE, 1.0)}.get(quantity)
    if scale is None:
        return
    bands, factor = scale
    low, high = ax.get_ylim()
    blend = matplotlib.transforms.blended_transform_factory(ax.transAxes, ax.transData)
    for k, (start, stop, words) in enumerate(bands):
        start, stop = start * factor, min(stop * factor, 1e300)
        if stop <= low or start >= high:
            continue
        ax.axhspan(start, stop, color="0.5" if k % 2 else "0.8", alpha=0.12, lw=0, zorder=0)
        ax.text(0.995, (max(start, low) + min(stop, high)) / 2, words, transform=blend, ha="right", va="center",
                fontsize="x-small", color="0.3", zorder=1,
                bbox={"facecolor": "white", "alpha": 0.6, "edgecolor": "none", "pad": 1.0})
    ax.set_ylim(low, high)


def plot_buffeting_response(resp, kind: str = "cars", *, ax=None, position: str | None = None,
                            cars=None, speed_index: int | None = None, quantity: str = "a_wd",
                            units: str = "mps", bands: bool = True):
    """Comfort versus car or speed, or acceleration PSDs.

    Parameters
    ----------
    resp : trainss.buffeting.BuffetingResponse
        The response statistics.
    kind : {"cars", "speeds", "psd"}
        ``"cars"``: ``quantity`` versus car number, one line per speed (does
        the tail car stand out?); ``"speeds"``: versus train speed, one line
        per car; ``"psd"``: floor acceleration PSDs ((m/s^2)^2/Hz) versus
        frequency (Hz) at one speed, one line per car, the W_d-weighted PSD
        dotted, the modes (``resp.mode_f_hz``) and f_E marked.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).
    position : str, optional
        Floor point, one of ``resp.positions`` (default: each car's worst
        point, where its a_Wd RMS is largest at that speed).
    cars : iterable of int, optional
        Cars (1..N) to draw for ``"speeds"`` and ``"psd"`` (default head,
        middle, tail).
    speed_index : int, optional
        Index (0-based) into ``resp.speeds_mps`` of the speed of ``"psd"``
        (default the last).
    quantity : {"a_wd", "a_yp95", "n_mv", "wz"}
        W_d-weighted RMS, EN 12299's a_YP95, the lateral part of N_MV
        (6 a_YP95) or Sperling's Wz, for ``"cars"`` and ``"speeds"``.
    units : {"mps", "kmh"}
        Speed unit of the axis and labels.
    bands : bool
        Shade the comfort classes behind the lines (EN 12299's scale for
        a_YP95 and N_MV, Sperling's for Wz; a_Wd has none).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: one line per speed or car (and the markers).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import BuffetingForce, buffeting_response, preset
    >>> from trainss.plots import plot_buffeting_response
    >>> r = buffeting_response(preset("sakuma2008-table2"), BuffetingForce(), [80.0, 100.0])
    >>> len(plot_buffeting_response(r, "speeds").lines[0, 0])
    3
    """
    import matplotlib.ticker
    import numpy as np

    one_of("kind", kind, ("cars", "speeds", "psd"))
    one_of("quantity", quantity, tuple(_QUANTITIES))
    one_of("units", units, tuple(_SPEED_UNITS))
    if position is not None:
        one_of("position", position, resp.positions)
    scale, unit = _SPEED_UNITS[units]
    n = resp.n_cars
    chosen = sorted({1, (n + 1) // 2, n}) if cars is None else [car_index("cars", c, n) for c in cars]
    worst = resp.worst_position()
    if kind == "psd":
        if resp.psd_f_hz is None:
            raise InputError("this result holds no PSDs; call buffeting_response(..., keep_psd=True)")
        last = len(resp.speeds_mps) - 1
        i = last if speed_index is None else positive_int("speed_index", speed_index, minimum=0, maximum=last)
    grid, before = _panels(ax, 1, figsize=(6.4, 4.0), layout="constrained")
    ax = grid[0, 0]
    where = "worst floor point" if position is None else position
    if kind in ("cars", "speeds"):
        values = _comfort_values(resp, quantity)
        if position is None:
            drawn = np.take_along_axis(values, worst[..., None], axis=2)[..., 0]
        else:
            drawn = values[..., resp.positions.index(position)]
        label, _ = _QUANTITIES[quantity]
        if kind == "cars":
            for k, speed in enumerate(resp.speeds_mps):
                ax.plot(np.arange(1, n + 1), drawn[k], marker="o", label=f"U = {speed * scale:g} {unit}")
            ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
            ax.set_xlabel("car")
        else:
            # thinner and with other markers the later a line comes, so that lines that coincide stay visible
            for k, c in enumerate(chosen):
                ax.plot(resp.speeds_mps * scale, drawn[:, c - 1], marker="os^dv"[k % 5], ms=7 - 4 * k / len(chosen),
                        lw=3.0 - 2.0 * k / len(chosen), label=f"car {c}")
            ax.set_xlabel(f"train speed U [{unit}]")
        ax.set_ylabel(f"{label} at the {where}" if position is None else f"{label} at {where}")
        if bands:
            _comfort_bands(ax, quantity)
    else:
        f = resp.psd_f_hz[i]
        kept = np.isfinite(f)
        peak = 0.0
        for k, c in enumerate(chosen):
            p = int(worst[i, c - 1]) if position is None else resp.positions.index(position)
            psd = resp.psd_accel[i, c - 1, p, kept]
            peak = max(peak, float(np.max(psd, initial=0.0)))
            width = 3.0 - 2.0 * k / len(chosen)          # coinciding cars stay visible under the later ones
            line, = ax.loglog(f[kept], psd, lw=width, label=f"car {c}, {resp.positions[p]}")
            ax.loglog(f[kept], psd * weighting_gain(f[kept]) ** 2, ":", lw=width, color=line.get_color(),
                      label=f"car {c}, {resp.positions[p]}, $W_d$-weighted")
        if peak > 0:
            ax.set_ylim(1e-6 * peak, 3 * peak)
        if resp.mode_f_hz is not None:
            modes = resp.mode_f_hz[i][np.isfinite(resp.mode_f_hz[i]) & (resp.mode_f_hz[i] > 0)]
            for k, mode in enumerate(modes):
                ax.axvline(mode, color="0.6", lw=0.7, ls="--", label="modes (damped frequencies)" if k == 0 else None)
        ax.axvline(resp.f_E_hz[i], color="k", lw=0.8, ls="-.", label=f"f_E = {resp.f_E_hz[i]:.2f} Hz")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("floor acceleration PSD [(m/s$^2$)$^2$/Hz]")
        ax.set_title(f"U = {resp.speeds_mps[i] * scale:g} {unit}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return _control_plot(grid, before)


__all__ += ["plot_buffeting_response"]


# ---- active suspension (trainss.active) -------------------------------------------------------
def plot_active_design(design, *, ax=None):
    """W_d comfort per car and closed-loop stability versus speed.

    Parameters
    ----------
    design : trainss.active.ActiveDesign
        The design.
    ax : sequence of two matplotlib.axes.Axes, optional
        Axes of the two panels (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes[0, 0]``: W_d-weighted RMS floor acceleration of every car at
        the design speed, front, centre and rear support, without and with
        control (bars; ``lines[0, 0]`` is empty). ``axes[1, 0]``: max Re(s)
        of the train and of the closed loop versus speed.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import design_active, preset
    >>> from trainss.plots import plot_active_design
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0)
    >>> plot_active_design(d).axes[1, 0].get_xlabel()
    'train speed U [m/s]'
    """
    import numpy as np

    grid, before = _panels(ax, 2, figsize=(7.0, 6.4), layout="constrained")
    ax_c, ax_s = grid[0, 0], grid[1, 0]
    n = design.params.n_cars
    cars = np.arange(1, n + 1)
    width = 0.13
    for k, point in enumerate(("front", "centre", "rear")):
        offset = (k - 1) * 2 * width
        ax_c.bar(cars + offset - width / 2, design.passive_wd_rms_mps2[:, k], width, color=f"C{k}", alpha=0.35,
                 label=f"{point}, passive")
        ax_c.bar(cars + offset + width / 2, design.active_wd_rms_mps2[:, k], width, color=f"C{k}",
                 label=f"{point}, active")
    ax_c.set_xticks(cars)
    ax_c.set_xlabel("car (1 = head)")
    ax_c.set_ylabel(r"W$_d$-weighted RMS [m/s$^2$]")
    forces = ", ".join(f"car {c}: {f / 1e3:.2f}/{r / 1e3:.2f} kN" for c, (f, r) in
                       zip(design.actuators, design.actuator_rms_n))
    ax_c.set_title(f"{design.method.upper()} at U = {design.params.U:g} m/s; actuator RMS (front/rear) {forces}",
                   fontsize="small")
    top = max(float(np.max(design.passive_wd_rms_mps2)), float(np.max(design.active_wd_rms_mps2)))
    ax_c.set_ylim(0.0, 1.45 * top)
    ax_c.legend(fontsize="x-small", ncol=3, loc="upper center")
    ax_c.grid(True, axis="y", alpha=0.3)
    ax_s.plot(design.check_speeds_mps, design.open_loop_abscissa, "k--", label="passive train")
    ax_s.plot(design.check_speeds_mps, design.closed_loop_abscissa, "C0-", label="closed loop")
    ax_s.plot(design.schedule_speeds_mps, np.full(design.schedule_speeds_mps.size, -design.sigma), "C0|",
              ms=8, label=r"schedule speeds (design margin $-\sigma$)")
    ax_s.axhline(0.0, color="0.5", lw=0.8)
    for speed, kind, color, who in ((design.critical_speed_passive_mps, design.critical_type_passive, "k", "train"),
                                    (design.critical_speed_active_mps, design.critical_type_active, "C0",
                                     "closed loop")):
        if np.isfinite(speed) and speed <= design.check_speeds_mps[-1]:
            ax_s.axvline(speed, color=color, ls=":", label=f"{who}: {kind} at {speed:.1f} m/s")
    ax_s.set_xlabel("train speed U [m/s]")
    ax_s.set_ylabel("max Re(s) [1/s]")
    ax_s.legend(fontsize="x-small")
    ax_s.grid(True, alpha=0.3)
    return _control_plot(grid, before)


__all__ += ["plot_active_design"]


def plot_active_robustness(design, U: float | None = None, *, ax=None):
    """Margins of an active suspension; its loop at one speed.

    Parameters
    ----------
    design : trainss.active.ActiveDesign
        The design (with its robustness report).
    U : float, optional
        The speed of the loop panel, m/s (default ``design.params.U``).
    ax : sequence of three matplotlib.axes.Axes, optional
        Axes of the three panels (default: a new figure).

    Returns
    -------
    control.ControlPlot
        ``axes[0, 0]``: disk-based gain margin (dB) at the actuators and at
        the sensors, and the classical loop-at-a-time gain margin, versus
        speed; ``axes[1, 0]``: delay margin (ms; an infinite one, where the
        loop's gain stays below one, marked above the curve) and the
        disk-based phase margin (degrees / 10) versus speed; ``axes[2, 0]``: largest singular value
        of the loop L, of S = (I + L)^-1 and of T = L (I + L)^-1 at the
        actuators and at the sensors at ``U``.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import design_active, preset
    >>> from trainss.plots import plot_active_robustness
    >>> d = design_active(preset("sakuma2008-table2", n_cars=1), speeds=[50, 100], critical_scan_max=200.0)
    >>> plot_active_robustness(d).axes[2, 0].get_xlabel()
    'frequency [Hz]'
    """
    import numpy as np

    if design.robustness is None:
        raise InputError("design has no robustness report (design_active(..., robustness=True) computes it)")
    grid, before = _panels(ax, 3, figsize=(7.5, 9.0), layout="constrained")
    margins, delays, loops = grid[0, 0], grid[1, 0], grid[2, 0]
    r = design.robustness
    speeds = r.speeds_mps
    for k, at in enumerate(("actuators", "sensors")):
        margins.plot(speeds, r.values(at, "disk_gain_db"), f"C{k}o-", ms=3, label=f"disk gain margin, {at}")
        margins.plot(speeds, r.values(at, "gain_margin_db"), f"C{k}--", label=f"classical gain margin, {at}")
        delay = 1e3 * r.values(at, "delay_margin_s")
        delays.plot(speeds, np.where(np.isfinite(delay), delay, np.nan), f"C{k}o-", ms=3,
                    label=f"delay margin, {at} [ms]")
        if not np.all(np.isfinite(delay)):   # no eigenvalue of L reaches the unit circle: no delay destabilises
            top = np.nanmax(np.where(np.isfinite(delay), delay, np.nan)) if np.any(np.isfinite(delay)) else 1.0
            delays.plot(speeds[~np.isfinite(delay)], np.full(int(np.sum(~np.isfinite(delay))), 2 * top), f"C{k}^",
                        ms=5, label=f"delay margin infinite (|L| < 1), {at}")
        delays.plot(speeds, 0.1 * r.values(at, "disk_phase_deg"), f"C{k}:", label=f"disk phase margin / 10, {at} [deg]")
    margins.set_ylabel("margin [dB]")
    margins.set_yscale("log")
    margins.set_title(f"{design.method.upper()}: margins at every schedule speed and between")
    delays.set_ylabel("delay [ms], phase [deg / 10]")
    delays.set_yscale("log")
    for panel in (margins, delays):
        panel.set_xlabel("train speed U [m/s]")
        panel.grid(True, which="both", alpha=0.3)
        panel.legend(fontsize="x-small")
    speed = float(design.params.U if U is None else U)
    top = 1e3 if design.schedule.dt is None else 0.5 / design.schedule.dt
    f = np.geomspace(1e-2, top * (1 - 1e-6), 600)
    for k, at in enumerate(("actuators", "sensors")):
        L = design.loop_response(speed, at, 2 * np.pi * f)
        eye = np.eye(L.shape[1])[None]
        S = np.linalg.inv(eye + L)
        T = L @ S
        for values, style, name in ((L, "-", "L"), (S, "--", "S"), (T, ":", "T")):
            loops.loglog(f, np.linalg.norm(values, 2, axis=(1, 2)), f"C{k}{style}", label=f"{name}, {at}")
    loops.axhline(1.0, color="0.5", lw=0.8)
    loops.set_xlabel("frequency [Hz]")
    loops.set_ylabel("largest singular value")
    loops.set_title(f"loop broken at the actuators and at the sensors, U = {speed:g} m/s", fontsize="small")
    loops.grid(True, which="both", alpha=0.3)
    loops.legend(fontsize="x-small", ncol=2)
    return _control_plot(grid, before)


__all__ += ["plot_active_robustness"]


_RIDE_QUANTITIES = {"a_wd": ("a_wd_rms_mps2", "$W_d$-weighted RMS floor acceleration [m/s$^2$]", True),
                    "a_yp95": ("a_yp95_mps2", "EN 12299 $a_{YP95}$ [m/s$^2$]", True),
                    "n_mv": ("n_mv_lateral", "lateral part of N$_{MV}$, 6 $a_{YP95}$", True),
                    "wz": ("wz", "Sperling's Wz (lateral)", True),
                    "accel": ("accel_rms_mps2", "RMS floor acceleration [m/s$^2$]", True),
                    "y": ("y_rms_m", "RMS lateral displacement y [m]", False),
                    "roll": ("roll_rms_rad", "RMS roll [rad]", False),
                    "stroke": ("stroke_rms_m", "RMS secondary stroke, larger end [m]", False)}


def plot_ride_response(resp, kind: str = "cars", *, ax=None, quantity: str = "a_wd", car=None,
                       position: str | None = None, speed_index: int | None = None):
    """Each source's and the combined random response, drawn.

    Parameters
    ----------
    resp : trainss.ride.RideResponse
        The response.
    kind : {"cars", "speeds", "psd"}
        ``"cars"``: ``quantity`` versus car number at one speed;
        ``"speeds"``: versus train speed (m/s) for one car; ``"psd"``: the
        floor acceleration PSD ((m/s^2)^2/Hz) versus frequency (Hz) of one
        car at one speed. One line for the combined response, then one per
        source, labelled with the sources' names.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (default: a new figure).
    quantity : {"a_wd", "a_yp95", "n_mv", "wz", "accel", "y", "roll", "stroke"}
        What ``"cars"`` and ``"speeds"`` draw (floor quantities at the floor
        point ``position``; the stroke at the car end with the larger one).
    car : int, optional
        The car (1..N) of ``"speeds"`` and ``"psd"`` (default the car with
        the largest combined W_d RMS at any speed).
    position : str, optional
        One of ``resp.positions`` (default: each car's floor point with the
        largest combined W_d RMS, at each speed).
    speed_index : int, optional
        Index (0-based) into ``resp.speeds_mps`` for ``"cars"`` and
        ``"psd"`` (default the last).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]``: the combined line, then one per source.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from trainss import BuffetingForce, TrackIrregularity, preset, ride_response
    >>> from trainss.plots import plot_ride_response
    >>> r = ride_response(preset("hs-bogie", n_cars=2), [BuffetingForce(), TrackIrregularity()])
    >>> [line.get_label() for line in plot_ride_response(r, "speeds").lines[0, 0]][1:]
    ['buffeting (frozen, C_E = 0.06)', 'track: German low disturbance (ORE B176)']
    """
    import matplotlib.ticker
    import numpy as np

    one_of("kind", kind, ("cars", "speeds", "psd"))
    one_of("quantity", quantity, tuple(_RIDE_QUANTITIES))
    attribute, ylabel, at_floor = _RIDE_QUANTITIES[quantity]
    if quantity == "roll" and resp.combined.roll_rms_rad is None:
        raise InputError("quantity = 'roll': these cars do not roll (the paper's car, or roll=False)")
    if quantity in ("a_yp95", "n_mv") and resp.combined.a_yp95_mps2 is None:
        raise InputError(f"quantity = {quantity!r}: this result holds no a_YP95; call ride_response(..., en12299=True)")
    n, last = resp.n_cars, len(resp.speeds_mps) - 1
    i = last if speed_index is None else positive_int("speed_index", speed_index, minimum=0, maximum=last)
    worst = resp.combined.worst_position()                                   # (n_speeds, N)
    if position is not None:
        worst = np.full_like(worst, resp.positions.index(one_of("position", position, resp.positions)))
    if car is None:
        peaks = np.nanmax(np.where(np.isfinite(resp.combined.a_wd_rms_mps2), resp.combined.a_wd_rms_mps2, -np.inf),
                          axis=(0, 2))
        car = int(np.argmax(peaks)) + 1
    else:
        car = car_index("car", car, n)
    names = ("combined",) + tuple(resp.sources)
    labels = ("combined",) + tuple(resp.source_labels)

    def values(stats, speeds, cars):
        data = getattr(stats, attribute)[np.ix_(speeds, cars)] if not at_floor else None
        if at_floor:
            table = getattr(stats, attribute)
            point = worst[np.ix_(speeds, cars)]
            data = np.take_along_axis(table[np.ix_(speeds, cars)], np.maximum(point, 0)[..., None], axis=-1)[..., 0]
            data = np.where(point >= 0, data, np.nan)
        elif quantity == "stroke":
            data = data.max(axis=-1)
        return data

    if kind == "psd" and resp.psd_f_hz is None:
        raise InputError("this result holds no PSDs; call ride_response(..., keep_psd=True)")
    grid, before = _panels(ax, 1, figsize=(6.4, 4.0), layout="constrained")
    ax = grid[0, 0]
    styles = [dict(color="k", lw=2.0)] + [dict(lw=1.2, ls="--") for _ in resp.sources]
    for name, label, style in zip(names, labels, styles):
        stats = resp.statistics(name)
        if kind == "cars":
            ax.plot(np.arange(1, n + 1), values(stats, [i], range(n))[0], marker="o", label=label, **style)
        elif kind == "speeds":
            ax.plot(resp.speeds_mps, values(stats, range(last + 1), [car - 1])[:, 0], marker=".", label=label,
                    **style)
        else:
            f = resp.psd_f_hz[i]
            kept = np.isfinite(f)
            p = max(int(worst[i, car - 1]), 0)
            ax.loglog(f[kept], stats.psd_accel[i, car - 1, p, kept], label=label, **style)
    where = "worst floor point" if position is None else position
    if kind == "psd":
        # the log-normal band's tails fall below any useful scale: show eight decades under the peak
        peak = max((np.nanmax(line.get_ydata()) for line in ax.lines[before[0, 0]:]), default=1.0)
        ax.set_ylim(peak * 1e-8, peak * 3)
    if kind == "cars":
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        ax.set_xlabel("car")
        ax.set_ylabel(ylabel)
        ax.set_title(f"U = {resp.speeds_mps[i]:.4g} m/s ({3.6 * resp.speeds_mps[i]:.4g} km/h)"
                     + (f", {where}" if at_floor else ""))
    elif kind == "speeds":
        ax.set_xlabel("train speed U [m/s]")
        ax.set_ylabel(ylabel)
        ax.set_title(f"car {car}" + (f", {where}" if at_floor else ""))
    else:
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("floor acceleration PSD [(m/s$^2$)$^2$/Hz]")
        ax.set_title(f"car {car}, {resp.positions[max(int(worst[i, car - 1]), 0)]} floor point, "
                     f"U = {resp.speeds_mps[i]:.4g} m/s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return _control_plot(grid, before)


__all__ += ["plot_ride_response"]
