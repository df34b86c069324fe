"""Figures of the random responses and their comfort (`trainss.buffeting`, `trainss.ride`)."""

from .._checks import car_index, one_of, positive_int
from ..comfort import EN12299_COMFORT_SCALE, SPERLING_COMFORT_SCALE, weighting_gain
from ..errors import InputError
from ._axes import control_plot, panels

__all__ = ["plot_buffeting_response", "plot_ride_response"]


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
    grid, before = panels(ax, 1, figsize=(6.4, 4.0), layout="constrained")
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
    return control_plot(grid, before)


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
    grid, before = panels(ax, 1, figsize=(6.4, 4.0), layout="constrained")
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
    return control_plot(grid, before)
