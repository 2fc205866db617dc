"""Quantities over time of one method: e_o and joints, errors, X2 activity, manipulability.

The paper's Figs. 14c-d, 16, 17e, 18a, 19, 20 and 21.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ssrms_compare.report.figures.base import (
    axes_row,
    figure_of,
    new_figure,
)


def eo_joints_figure(
    t_s: np.ndarray,
    elbow_orientation: np.ndarray | None,
    q_rad: np.ndarray,
    *,
    method: str = "",
    axes=None,
) -> Figure:
    """e_o components and joint trajectories over time (Figs. 14c-d and 17e).

    Args:
        t_s: Times [s].
        elbow_orientation: (n, 3) unit e_o in the world, or ``None`` (not SSRMS): then only
            the joints are drawn.
        q_rad: (n, k) joint angles [rad].
        method: Method name for the titles.
        axes: Two axes (one if ``elbow_orientation`` is ``None``).
    """
    count = 1 if elbow_orientation is None else 2
    axes = axes_row(axes, count, 11.0 if count == 2 else 6.5, 4.2)
    prefix = f"{method}: " if method else ""
    if elbow_orientation is not None:
        ax = axes[0]
        for i, axis in enumerate("xyz"):
            ax.plot(t_s, elbow_orientation[:, i], label=f"$e_{{o,{axis}}}$")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("elbow orientation $e_o$ [-] (unit vector)")
        ax.set_title(prefix + "elbow orientation")
        ax.legend(fontsize="small")
        ax.grid(alpha=0.3)
    ax = axes[-1]
    for i in range(q_rad.shape[1]):
        ax.plot(t_s, q_rad[:, i], label=f"$q_{i + 1}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.set_title(prefix + "joint trajectories")
    ax.legend(fontsize="small", ncols=2)
    ax.grid(alpha=0.3)
    return figure_of(axes[0])


def errors_time_figure(
    t_s: np.ndarray,
    position_error_m: np.ndarray,
    orientation_error_rad: np.ndarray,
    *,
    method: str = "",
    axes=None,
) -> Figure:
    """Position error components and orientation error over time (Figs. 16 and 19).

    Args:
        t_s: Times [s].
        position_error_m: (n, 3) eq. (53), ``p_d - p_e`` [m]; drawn in mm.
        orientation_error_rad: (n,) rotation angle [rad]; drawn in deg.
        method: Method name for the titles.
        axes: Two axes.
    """
    axes = axes_row(axes, 2, 11.0, 4.2)
    prefix = f"{method}: " if method else ""
    for i, axis in enumerate("xyz"):
        axes[0].plot(t_s, 1e3 * position_error_m[:, i], label=f"$\\Delta e_{{p{axis}}}$", lw=1.0)
    axes[0].set_xlabel("t [s]")
    axes[0].set_ylabel("position error $p_d - p_e$ [mm]")
    axes[0].set_title(prefix + "(a) position error components")
    axes[0].legend(fontsize="small")
    axes[1].plot(t_s, np.degrees(orientation_error_rad), color="tab:purple", lw=1.0)
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("orientation error [deg]")
    axes[1].set_title(prefix + "(b) orientation error (rotation angle)")
    for ax in axes:
        ax.grid(alpha=0.3)
    return figure_of(axes[0])


def error_histograms_figure(
    position_error_m: np.ndarray,
    orientation_error_rad: np.ndarray,
    *,
    method: str = "",
    bins: int = 40,
    axes=None,
) -> Figure:
    """Histograms of the position error components and the orientation error (Fig. 20)."""
    axes = axes_row(axes, 4, 13.0, 3.8)
    for i, axis in enumerate("xyz"):
        axes[i].hist(1e3 * position_error_m[:, i], bins=bins, color=f"C{i}")
        axes[i].set_xlabel(f"$\\Delta e_{{p{axis}}}$ [mm]")
    axes[3].hist(np.degrees(orientation_error_rad), bins=bins, color="tab:purple")
    axes[3].set_xlabel("orientation error [deg]")
    for ax in axes:
        ax.set_ylabel("steps [-]")
        ax.grid(alpha=0.3)
        ax.tick_params(axis="x", labelrotation=30)
    fig = figure_of(axes[0])
    if method:
        fig.suptitle(f"{method}: error distributions")
    return fig


def x2_active_figure(
    t_s: np.ndarray,
    active: np.ndarray,
    *,
    binding: np.ndarray | None = None,
    method: str = "",
    axes=None,
) -> Figure:
    """When the obstacle task X2 is active (Fig. 18a); 1 = active, 0 = free motion.

    The paper's Fig. 18a prints the opposite coding ("0" avoidance, "1" free motion); this
    figure uses 1 for "X2 active" and says so on the axis. Each binary series has a panel of
    its own (one 0/1 axis each, the panels share the time axis).

    Args:
        t_s: Step times [s].
        active: ``x2_active`` per step (0/1): the arm keeping its elbow orientation, or the
            solution, is inside d_s.
        binding: ``x2_binding`` per step (0/1), when recorded: the X2-free optimum of the same
            step is inside d_s (X2 changed the solution); drawn in a second panel below.
        method: Method name for the title.
        axes: One axes (``active`` only) or two (with ``binding``) to draw on.
    """
    series = [("x2_active", np.asarray(active, dtype=float), "tab:red", "X2 active")]
    if binding is not None:
        series.append(("x2_binding", np.asarray(binding, dtype=float), "tab:blue", "X2 binding"))
    if axes is None:
        fig = new_figure(7.0, 2.2 + 1.3 * len(series))
        axes = list(np.atleast_1d(fig.subplots(len(series), 1, sharex=True)))
    else:
        axes = list(np.atleast_1d(axes))
        if len(axes) != len(series):
            raise ValueError(f"expected {len(series)} axes, got {len(axes)}")
    n = len(series[0][1])
    for ax, (name, values, color, words) in zip(axes, series, strict=True):
        ax.step(t_s, values, where="post", color=color, lw=1.2)
        ax.fill_between(t_s, 0, values, step="post", color=color, alpha=0.2)
        ax.set_yticks([0.0, 1.0], ["0", f"1: {words}"])
        ax.set_ylim(-0.1, 1.1)
        ax.set_ylabel(f"{name} [-]")
        ax.set_title(f"{name} = 1 in {int(np.nansum(values))} of {n} steps", fontsize="medium")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    figure_of(axes[0]).suptitle(
        f"{method + ': ' if method else ''}when the obstacle task X2 acts (Fig. 18a)"
    )
    return figure_of(axes[0])


def pearson_correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two series over their finite pairs (NaN if undefined)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return math.nan
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def manipulability_tasks_figure(
    t_s: np.ndarray,
    manipulability: np.ndarray,
    x3: np.ndarray,
    x4: np.ndarray,
    *,
    method: str = "",
    axes=None,
) -> Figure:
    """Manipulability with the task values X3 and X4 over time, and their correlations (Fig. 21).

    The Pearson correlation of manipulability with X3 and with X4 is printed in the titles.
    """
    if axes is None:
        fig = new_figure(7.5, 6.5)
        axes = list(fig.subplots(3, 1, sharex=True))
    r3 = pearson_correlation(manipulability, x3)
    r4 = pearson_correlation(manipulability, x4)

    axes[0].plot(t_s, manipulability, color="black")
    axes[0].set_ylabel("manipulability\n$\\sqrt{\\det(J J^T)}$ [-]")
    axes[0].set_title(f"{method + ': ' if method else ''}manipulability and tasks X3, X4")
    axes[1].plot(t_s, x3, color="tab:blue")
    axes[1].set_ylabel("X3 [-]")
    axes[1].set_title(
        f"X3 (eq. 49); correlation with manipulability r = {r3:.2f}", fontsize="medium"
    )
    axes[2].plot(t_s, x4, color="tab:orange")
    axes[2].set_ylabel("X4 [-]")
    axes[2].set_title(
        f"X4 (eq. 50); correlation with manipulability r = {r4:.2f}", fontsize="medium"
    )
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    return figure_of(axes[0])
