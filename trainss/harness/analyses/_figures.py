"""Figures of the analyses: drawn off-screen with `matplotlib.figure.Figure`, saved as PNG.

No pyplot state and no backend choice: importing an analysis leaves the
caller's matplotlib session as it was.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure


def new_figure(rows: int = 1, cols: int = 1, *, figsize: tuple[float, float] = (7.0, 4.5),
               **subplots) -> tuple[Figure, Any]:
    """A figure with constrained layout (no clipped labels) and its axes (one Axes or an array of them)."""
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(rows, cols, **subplots)


def save(fig: Figure, path: Path, dpi: int = 110) -> None:
    """Write the PNG."""
    fig.savefig(path, dpi=dpi)
