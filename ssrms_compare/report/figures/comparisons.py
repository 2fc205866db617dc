"""Every method of a run side by side: distributions, errors over time, clearance."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ssrms_compare.report.figures.base import (
    LOG_FLOOR,
    axes_row,
    figure_of,
    legend_below,
    log_values,
    method_colors,
    readable_log_axis,
)


def distributions_figure(
    position_error_mm: Mapping[str, np.ndarray],
    orientation_error_deg: Mapping[str, np.ndarray],
    step_time_ms: Mapping[str, np.ndarray],
    *,
    colors: Mapping[str, str] | None = None,
    time_label: str = "time per step [ms]",
    axes=None,
) -> Figure:
    """Per-method distributions of position error, orientation error and step time.

    Box plots on log axes: box = 25-75 %, whiskers = 5-95 %, line = median. Values below
    :data:`LOG_FLOOR` (exact solutions) are drawn at the floor, which the axis label says.
    """
    methods = list(position_error_mm)
    axes = axes_row(axes, 3, 12.0, 4.6)
    colors = colors or method_colors(methods)
    panels = (
        (position_error_mm, "position error $|p_d - p_e|$ [mm]"),
        (orientation_error_deg, "orientation error [deg]"),
        (step_time_ms, time_label),
    )
    for ax, (data, label) in zip(axes, panels, strict=True):
        values, floored = [], False
        for m in methods:
            v, f = log_values(data.get(m, np.array([])))
            values.append(v if v.size else np.array([np.nan]))
            floored |= f
        boxes = ax.boxplot(
            values,
            whis=(5, 95),
            showfliers=False,
            patch_artist=True,
            medianprops={"color": "black"},
        )
        for patch, m in zip(boxes["boxes"], methods, strict=True):
            patch.set_facecolor(colors[m])
            patch.set_alpha(0.7)
        medians = [np.median(v) if np.isfinite(v).any() else np.nan for v in values]
        ax.scatter(
            range(1, len(methods) + 1),
            medians,
            color=[colors[m] for m in methods],
            edgecolors="black",
            s=45,
            zorder=3,
            label="median",
        )
        ax.set_xticks(range(1, len(methods) + 1), methods, rotation=30, ha="right")
        ax.set_yscale("log")
        readable_log_axis(ax, "y")
        ax.set_ylabel(
            label + (f"\n(values < {LOG_FLOOR:g} drawn at {LOG_FLOOR:g})" if floored else "")
        )
        ax.grid(alpha=0.3, axis="y")
    figure_of(axes[0]).suptitle("per-method distributions (box 25-75 %, whiskers 5-95 %)")
    return figure_of(axes[0])


def errors_time_all_figure(
    t_s: Mapping[str, np.ndarray],
    position_error_mm: Mapping[str, np.ndarray],
    orientation_error_deg: Mapping[str, np.ndarray],
    *,
    colors: Mapping[str, str] | None = None,
    axes=None,
) -> Figure:
    """Position and orientation error of every method over time, log scale."""
    methods = list(t_s)
    colors = colors or method_colors(methods)
    axes = axes_row(axes, 2, 11.0, 4.3, sharex=True)
    floored = [False, False]
    for m in methods:
        for i, data in enumerate((position_error_mm, orientation_error_deg)):
            values = np.asarray(data[m], dtype=float)
            floored[i] |= bool(np.any(values[np.isfinite(values)] < LOG_FLOOR))
            axes[i].plot(t_s[m], np.maximum(values, LOG_FLOOR), color=colors[m], lw=1.0, label=m)
    labels = ("position error $|p_d - p_e|$ [mm]", "orientation error [deg]")
    for ax, label, flo in zip(axes, labels, floored, strict=True):
        ax.set_yscale("log")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label + (f"\n(floored at {LOG_FLOOR:g})" if flo else ""))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="small")
    axes[0].set_title("position error, every method")
    axes[1].set_title("orientation error, every method")
    return figure_of(axes[0])


def clearance_figure(
    t_s: Mapping[str, np.ndarray],
    clearance_m: Mapping[str, np.ndarray],
    *,
    safety_margin_m: float | None = None,
    colors: Mapping[str, str] | None = None,
    ax=None,
) -> Figure:
    """Minimum clearance over time for every method, with the collision line at 0.

    The clearance is the coal distance between the link capsules (radius xi_0) and the
    obstacle spheres, so 0 is the paper's collision distance ``d = xi_0``.
    """
    methods = list(t_s)
    colors = colors or method_colors(methods)
    (ax,) = axes_row(None if ax is None else [ax], 1, 10.0, 4.3)
    for m in methods:
        ax.plot(t_s[m], 1e3 * np.asarray(clearance_m[m]), color=colors[m], lw=1.2, label=m)
    ax.axhline(0.0, color="black", lw=1.5, label="collision (clearance 0, i.e. $d = \\xi_0$)")
    if safety_margin_m is not None:
        ax.axhline(
            1e3 * safety_margin_m,
            color="black",
            ls="--",
            lw=1.0,
            label=f"safety margin $\\xi$ = {1e3 * safety_margin_m:g} mm",
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("minimum link-obstacle clearance [mm]")
    ax.set_title("minimum clearance, every method")
    handles, _ = ax.get_legend_handles_labels()
    legend_below(figure_of(ax), handles, where="right upper")  # beside the data, never on it
    ax.grid(alpha=0.3)
    return figure_of(ax)
