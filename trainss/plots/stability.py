"""Figures of stability (`trainss.stability`, `trainss.sweep`): eigenvalue loci, root locus, maps."""

from ..errors import InputError
from ._axes import control_plot, panels

__all__ = ["plot_eigen_loci", "plot_root_locus", "plot_stability_map"]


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
    grid, before = panels(ax, 2, figsize=(6.4, 5.4), sharex=True)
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
    return control_plot(grid, before)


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

    grid, before = panels(ax, 1, figsize=(7.0, 5.0), layout="constrained")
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
    return control_plot(grid, before)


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
    grid, before = panels(ax, 1, figsize=(6.4, 4.4))
    ax = grid[0, 0]
    label = lambda name: f"{name} [{ds[name].attrs.get('units', '')}]"  # noqa: E731
    if data.ndim == 1:
        dim = data.dims[0]
        ax.plot(ds[dim].values, data.values, "C0.-")
        ax.set_xlabel(label(dim))
        ax.set_ylabel(f"{variable} [{data.attrs.get('units', '')}]")
        ax.grid(True, alpha=0.3)
        return control_plot(grid, before)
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
    return control_plot(grid, before)
