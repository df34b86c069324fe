"""Figures of the infinite train's waves (`trainss.waves`): dispersion, wave loci, transmission."""

from .._checks import one_of
from ..errors import InputError
from ._axes import control_plot, panels

__all__ = ["plot_dispersion", "plot_wave_loci", "plot_transmission"]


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
    grid, before = panels(ax, 3, figsize=(6.4, 7.8), sharex=True)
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
    return control_plot(grid, before)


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
    grid, before = panels(ax, 2, figsize=(6.4, 5.4), sharex=True)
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
    return control_plot(grid, before)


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
    grid, before = panels(ax, 2, figsize=(6.4, 5.4), sharex=True)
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
    return control_plot(grid, before)
