"""Figure plumbing: Agg figures without pyplot, PNG saving, axes rows, log axes, colours."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.image import imsave
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

#: Colour of obstacles in the 3-D views (the arm uses the viridis map: blue to yellow).
OBSTACLE_COLOR = "tab:red"
#: Values drawn on a log axis are floored here (an exact solver's error can be 0).
LOG_FLOOR = 1e-12
_DPI = 150


def new_figure(width_in: float = 7.0, height_in: float = 4.5) -> Figure:
    """A figure with constrained layout and an Agg canvas (no pyplot)."""
    fig = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as PNG at its resolution; returns the path.

    The file of ``fig.savefig(path, dpi="figure", format="png", metadata={"Software": None})``
    with one draw instead of two: with a layout engine, ``savefig`` first draws the whole
    figure without output (the constrained layout runs in it), then draws it again into the
    file with the layout frozen. Here the Agg canvas draws once (the layout, then the
    artists) and its pixels are written as ``savefig`` writes them (tests compare the bytes).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    canvas = fig.canvas
    if type(canvas) is not FigureCanvasAgg or fig.canvas.device_pixel_ratio != 1:
        fig.savefig(path, dpi="figure", format="png", metadata={"Software": None})
        return path
    canvas.draw()
    metadata: dict[str, Any] = {"Software": None}  # no Software entry, as savefig writes it
    imsave(path, canvas.buffer_rgba(), format="png", origin="upper", dpi=fig.dpi, metadata=metadata)
    return path


def figure_of(ax) -> Figure:
    """The figure an axes belongs to (the root figure of a subfigure)."""
    return ax.get_figure(root=True)


def axes_row(axes, count: int, width_in: float, height_in: float, **kwargs) -> list:
    """The given axes, or ``count`` new axes in a row of a new figure."""
    if axes is not None:
        axes = list(axes)
        if len(axes) != count:
            raise ValueError(f"expected {count} axes, got {len(axes)}")
        return axes
    fig = new_figure(width_in, height_in)
    return list(np.atleast_1d(fig.subplots(1, count, **kwargs)))


def readable_log_axis(ax, which: str = "y") -> None:
    """Tick labels a reader can use on a log axis spanning less than two decades.

    Matplotlib labels only powers of ten, which leaves a short log axis with one or two labels
    (``9x10^1``); this puts ticks at 1, 2, 5 x 10^k with plain numbers.

    Args:
        ax: The axes (after its data is drawn).
        which: ``"x"`` or ``"y"``.
    """
    low, high = sorted(ax.get_xlim() if which == "x" else ax.get_ylim())
    axis = ax.xaxis if which == "x" else ax.yaxis
    if low <= 0 or high / low >= 100.0:
        return
    subs = (1.0, 2.0, 5.0) if high / low >= 10.0 else (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
    axis.set_major_locator(LogLocator(base=10.0, subs=subs))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_formatter(NullFormatter())


def legend_below(
    fig: Figure,
    handles: Sequence,
    ncol: int | None = None,
    where: Literal["lower center", "right upper"] = "lower center",
) -> None:
    """One legend for the whole figure, outside its axes and data (constrained layout).

    Args:
        fig: The figure (its constrained layout makes room for the legend).
        handles: The legend's artists (lines, patches), with their labels.
        ncol: Columns (default: up to 3 below, 1 on the right).
        where: ``"lower center"`` (below the axes) or ``"right upper"`` (beside them).
    """
    if not handles:
        return
    fig.legend(
        handles=list(handles),
        loc="outside lower center" if where == "lower center" else "outside right upper",
        ncol=ncol or (min(3, len(handles)) if where.startswith("lower") else 1),
        fontsize="small",
        frameon=False,
    )


def method_colors(methods: Sequence[str]) -> dict[str, str]:
    """A fixed colour per method, in run order (so every figure of a report agrees).

    The first ten are matplotlib's ``tab10``; past ten (a run of every method and peer) the
    darkest and a middle shade of each hue group of ``tab20b`` follow, so that no two of the
    first twenty methods share a colour.
    """
    palette = [to_hex(colormaps["tab10"](i)) for i in range(10)]
    palette += [to_hex(colormaps["tab20b"](i)) for i in (0, 4, 8, 12, 16, 2, 6, 10, 14, 18)]
    return {m: palette[i % len(palette)] for i, m in enumerate(methods)}


def log_values(values: np.ndarray) -> tuple[np.ndarray, bool]:
    """Finite values floored at :data:`LOG_FLOOR` and whether any was floored."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    floored = bool(np.any(values < LOG_FLOOR))
    return np.maximum(values, LOG_FLOOR), floored
