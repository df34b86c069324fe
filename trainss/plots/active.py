"""Figures of the active suspension (`trainss.active`): the design and its robustness."""

from ..errors import InputError
from ._axes import control_plot, panels

__all__ = ["plot_active_design", "plot_active_robustness"]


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

    grid, before = panels(ax, 2, figsize=(7.0, 6.4), layout="constrained")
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
    return control_plot(grid, before)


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
    grid, before = panels(ax, 3, figsize=(7.5, 9.0), layout="constrained")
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
    return control_plot(grid, before)
