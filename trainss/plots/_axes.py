"""The Axes a plot draws on (``ax=``) and the `control.ControlPlot` it returns: the plotting contract."""

from ..errors import InputError, InputTypeError

__all__ = ["panels", "control_plot"]


def panels(ax, rows: int, *, figsize: tuple[float, float], **subplots):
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


def control_plot(grid, before):
    """The `control.ControlPlot` of what was drawn on ``grid`` since ``before`` (from `panels`)."""
    import control
    import numpy as np

    lines = np.empty(grid.shape, dtype=object)
    legend = np.empty(grid.shape, dtype=object)
    for index in np.ndindex(grid.shape):
        lines[index] = list(grid[index].lines[before[index]:])
        legend[index] = grid[index].get_legend()
    return control.ControlPlot(lines, grid, grid[0, 0].figure, legend=legend)
