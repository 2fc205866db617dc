"""The convergence index (52) per PSO generation (the paper's Figs. 15 and 18b)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ssrms_compare.report.figures.base import (
    LOG_FLOOR,
    axes_row,
    figure_of,
    legend_below,
)


def convergence_figure(
    groups: Mapping[str, np.ndarray],
    *,
    method: str = "",
    threshold: float | None = 0.002,
    axes=None,
) -> Figure:
    """Statistics of the convergence index (52) over PSO generations (Figs. 15 and 18b).

    Args:
        groups: Label -> (steps, generations) matrix of c_g (e.g. ``c_fm`` and ``c_oa``).
            NaN rows (undefined c) are ignored.
        method: Method name for the title.
        threshold: A level drawn on the log panel (the paper: 0.2 % after generation 12).
        axes: Two axes (linear and log scale).
    """
    axes = axes_row(axes, 2, 11.0, 4.8)
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    handles: list = []
    for (label, matrix), color in zip(groups.items(), colors, strict=False):
        matrix = np.asarray(matrix, dtype=float)
        matrix = matrix[np.all(np.isfinite(matrix), axis=1)]
        if matrix.size == 0:
            continue
        generations = np.arange(matrix.shape[1])
        p5, p25, p50, p75, p95 = np.percentile(matrix, [5, 25, 50, 75, 95], axis=0)
        name = f"{label} ({matrix.shape[0]} steps)"
        for ax, log in ((axes[0], False), (axes[1], True)):
            lo5, lo25, mid, hi75, hi95 = (
                (np.maximum(v, LOG_FLOOR) for v in (p5, p25, p50, p75, p95))
                if log
                else (p5, p25, p50, p75, p95)
            )
            ax.fill_between(generations, lo5, hi95, color=color, alpha=0.15, lw=0)
            ax.fill_between(generations, lo25, hi75, color=color, alpha=0.3, lw=0)
            (line,) = ax.plot(generations, mid, color=color, marker="o", ms=3)
        # the swatches are drawn as the bands are: the group's colour at the bands' alpha
        line.set_label(f"median, {name}")
        handles += [
            line,
            Patch(color=color, alpha=0.3, lw=0, label=f"25-75 %, {label}"),
            Patch(color=color, alpha=0.15, lw=0, label=f"5-95 %, {label}"),
        ]
    legend_below(figure_of(axes[0]), handles, ncol=max(1, len(handles) // 3))  # a column a group
    for ax in axes:
        ax.set_xlabel("PSO generation g [-]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("convergence index $c_g$ (eq. 52) [-]")
    axes[1].set_ylabel(f"$c_g$ [-] (log scale, floored at {LOG_FLOOR:g})")
    axes[1].set_yscale("log")
    if threshold is not None:
        axes[1].axhline(threshold, color="black", ls=":", lw=1.0)
        axes[1].annotate(
            f"{100 * threshold:g} %",
            (0, threshold),
            xytext=(2, 3),
            textcoords="offset points",
            fontsize="small",
        )
    prefix = f"{method}: " if method else ""
    axes[0].set_title(prefix + "convergence index per step")
    axes[1].set_title(prefix + "the same, log scale")
    return figure_of(axes[0])
