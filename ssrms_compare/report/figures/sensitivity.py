"""Sensitivity of a sweep: a metric against a parameter, median and [5 %, 95 %] over seeds."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from ssrms_compare.report.figures.base import figure_of, method_colors, new_figure

__all__ = ["Spread", "sensitivity_plot"]


@dataclass(frozen=True)
class Spread:
    """One line of a sensitivity plot: median and [5 %, 95 %] at every x position.

    Attributes:
        median: Median over the seeds at each x (``nan`` where missing).
        p5: 5th percentile.
        p95: 95th percentile.
    """

    median: Sequence[float]
    p5: Sequence[float]
    p95: Sequence[float]


def sensitivity_plot(
    x: Sequence[float] | Sequence[str],
    lines: Mapping[str, Spread],
    *,
    xlabel: str,
    ylabel: str,
    title: str = "",
    log_y: bool = False,
    colors: Mapping[str, str] | None = None,
    legend: bool = True,
    ax=None,
) -> Figure:
    """A metric against a parameter, one line per method, the seed range as error bars.

    On a numeric axis the medians are joined by lines; on a categorical one (labels of a zip
    group, bases) they are markers only, shifted a little per line so the bars stay apart.

    Args:
        x: The parameter's values (numbers: a numeric axis; strings: categories in order).
        lines: ``{line label: Spread}``, each with one value per ``x``.
        xlabel: Axis label of the parameter (with its unit).
        ylabel: Axis label of the metric (with its unit).
        title: Axes title.
        log_y: Log y axis (non-positive values are not drawn).
        colors: A colour per line label (by default :func:`method_colors` in order).
        legend: Draw the legend in the axes (``False``: the caller draws one for the figure).
        ax: The axes to draw on; a new figure without one.

    Returns:
        The figure.
    """
    if ax is None:
        ax = new_figure(6.0, 4.0).subplots()
    categorical = any(isinstance(v, str) for v in x)
    positions = np.arange(len(x), dtype=float) if categorical else np.asarray(x, dtype=float)
    colors = colors or method_colors(list(lines))
    n = max(len(lines), 1)
    span = float(np.min(np.diff(np.sort(positions)))) if len(positions) > 1 else 1.0
    for i, (label, spread) in enumerate(lines.items()):
        med, lo, hi = (np.asarray(a, dtype=float) for a in (spread.median, spread.p5, spread.p95))
        if len(med) != len(positions):
            raise ValueError(f"line {label!r}: {len(med)} values for {len(positions)} x positions")
        # Lines of several methods at one x are shifted a little so the bars do not hide
        # each other (categorical axes only; a numeric axis keeps its true positions).
        shift = (i - (n - 1) / 2) * 0.08 * span if categorical else 0.0
        keep = np.isfinite(med) & (med > 0 if log_y else True)
        ax.errorbar(
            positions[keep] + shift,
            med[keep],
            yerr=np.vstack([med[keep] - lo[keep], hi[keep] - med[keep]]),
            marker="o",
            markersize=4,
            capsize=3,
            linewidth=1.2,
            linestyle="none" if categorical else "-",
            color=colors.get(label),
            label=label,
        )
    if categorical:
        ax.set_xticks(positions, [str(v) for v in x], rotation=30, ha="right")
        ax.set_xlim(-0.5, len(x) - 0.5)
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    if lines and legend:
        ax.legend(fontsize=7)
    return figure_of(ax)
