"""The complexity study: step time against swarm work and against degrees of freedom."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from ssrms_compare.report.figures.base import (
    axes_row,
    figure_of,
    legend_below,
    method_colors,
    readable_log_axis,
)


def _fit_line(ax, x, slope, intercept, color, label):
    xs = np.array([np.min(x), np.max(x)], dtype=float)
    ax.plot(xs, np.exp(intercept) * xs**slope, color=color, ls="-", lw=1.0, alpha=0.8, label=label)


def swarm_scaling_figure(
    particles: np.ndarray,
    iterations: np.ndarray,
    step_time_us: np.ndarray,
    *,
    slope: float,
    intercept: float,
    flops_eq59: np.ndarray | None = None,
    method: str = "ik-han",
    axes=None,
) -> Figure:
    """IK-HAN step time against particles x iterations: log-log with fit, and the grid.

    Args:
        particles: Swarm size per point.
        iterations: Iteration count per point.
        step_time_us: Median step time per point [us].
        slope: Fitted log-log slope against particles x iterations.
        intercept: Fitted intercept (natural log).
        flops_eq59: Eq. (59) per point, drawn scaled to the measured median at the largest
            swarm (only its shape is meaningful: the paper leaves N_H1, N_H2 open).
        method: Method name.
        axes: Two axes.
    """
    axes = axes_row(axes, 2, 12.0, 4.8)
    evaluations = particles * iterations
    ax = axes[0]
    points = ax.scatter(
        evaluations, step_time_us, c=particles, cmap="viridis", norm=LogNorm(), s=30, zorder=3
    )
    bar = figure_of(ax).colorbar(points, ax=ax, label="particles [-]")
    bar.set_ticks(np.unique(particles).tolist(), labels=[f"{v:g}" for v in np.unique(particles)])
    bar.minorticks_off()
    _fit_line(
        ax, evaluations, slope, intercept, "black", f"fit: t ∝ (particles·iterations)^{slope:.2f}"
    )
    if flops_eq59 is not None:
        order = np.argsort(evaluations)
        anchor = order[-1]
        scale = step_time_us[anchor] / flops_eq59[anchor]
        ax.plot(
            evaluations[order],
            scale * flops_eq59[order],
            color="tab:red",
            ls="--",
            label="eq. (59), scaled to the largest swarm",
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    readable_log_axis(ax, "y")
    ax.set_xlabel("particles × iterations [-]")
    ax.set_ylabel("median time per step [us]")
    ax.set_title(f"{method}: step time against swarm work")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    ax = axes[1]
    p_values, i_values = np.unique(particles), np.unique(iterations)
    grid_ms = np.full((len(p_values), len(i_values)), np.nan)
    for p, i, t in zip(particles, iterations, step_time_us, strict=True):
        grid_ms[np.searchsorted(p_values, p), np.searchsorted(i_values, i)] = t / 1e3
    image = ax.imshow(grid_ms, origin="lower", cmap="magma", norm=LogNorm(), aspect="auto")
    bright = np.exp(0.5 * (np.log(np.nanmin(grid_ms)) + np.log(np.nanmax(grid_ms))))
    for (r, c), value in np.ndenumerate(grid_ms):
        if np.isfinite(value):
            ax.text(
                c,
                r,
                f"{value:.2g}",
                ha="center",
                va="center",
                fontsize="small",
                color="white" if value < bright else "black",
            )
    ax.set_xticks(range(len(i_values)), [f"{v:g}" for v in i_values])
    ax.set_yticks(range(len(p_values)), [f"{v:g}" for v in p_values])
    ax.set_xlabel("iterations [-]")
    ax.set_ylabel("particles [-]")
    ax.set_title(f"{method}: median time per step [ms]")
    bar = figure_of(ax).colorbar(image, ax=ax, label="median time per step [ms]")
    bar.ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    bar.ax.yaxis.set_minor_formatter(NullFormatter())
    return figure_of(axes[0])


def dof_scaling_figure(
    dof: Mapping[str, np.ndarray],
    step_time_us: Mapping[str, np.ndarray],
    fits: Mapping[str, tuple[float, float]],
    *,
    flop_counts: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
    colors: Mapping[str, str] | None = None,
    overhead_fits: Mapping[str, tuple[float, float, float, float]] | None = None,
    ax=None,
) -> Figure:
    """Step time against degrees of freedom on synthetic chains, log-log with fitted slopes.

    Args:
        dof: Method -> numbers of joints.
        step_time_us: Method -> median step time [us].
        fits: Method -> (slope, intercept) of the log-log fit.
        flop_counts: Label -> (n, flops) of eqs. (60)-(61), drawn on a second axis [flop].
        colors: Method colours.
        overhead_fits: Method -> (a [us], b, k, crossover n) of ``t = a + b n^k``: drawn dotted,
            the crossover (where the n-dependent part overtakes the overhead) marked.
        ax: The axes.
    """
    methods = list(dof)
    colors = colors or method_colors(methods)
    (ax,) = axes_row(None if ax is None else [ax], 1, 8.0, 5.0)
    for m in methods:
        ax.plot(dof[m], step_time_us[m], "o", color=colors[m], ms=5, label=m)
        if m in fits:
            slope, intercept = fits[m]
            _fit_line(ax, dof[m], slope, intercept, colors[m], f"{m} fit: t ∝ n^{slope:.2f}")
        if overhead_fits and m in overhead_fits:
            a, b, k, crossover = overhead_fits[m]
            ns = np.geomspace(np.min(dof[m]), np.max(dof[m]), 60)
            ax.plot(ns, a + b * ns**k, color=colors[m], ls=":", lw=1.5)
            if np.min(dof[m]) <= crossover <= np.max(dof[m]):
                ax.plot(
                    [crossover], [2.0 * a], marker="v", color=colors[m], ms=9, ls="none",
                    label=f"{m}: a + b n^{k:.2f}, overhead ends at n = {crossover:.0f}",
                )  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    readable_log_axis(ax, "x")
    readable_log_axis(ax, "y")
    ax.set_xlabel("degrees of freedom n [-]")
    ax.set_ylabel("median time per step [us]")
    ax.set_title("step time against degrees of freedom (synthetic serial chains)")
    ax.grid(alpha=0.3, which="both")
    handles, _ = ax.get_legend_handles_labels()
    if flop_counts:
        twin = ax.twinx()
        for (label, (n, flops)), ls in zip(flop_counts.items(), ("--", ":", "-."), strict=False):
            (line,) = twin.plot(n, flops, color="grey", ls=ls, lw=1.5, label=label)
            handles.append(line)
        twin.set_yscale("log")
        twin.set_ylabel("flop count of the paper's formula [flop]")
    # below the axes: the data fill them; two columns, the fits' labels are long
    legend_below(figure_of(ax), handles, ncol=2)
    return figure_of(ax)


#: Colours of the parts of a step (kinematics, collision, linear algebra, search, rest).
SPLIT_COLORS: dict[str, str] = {
    "kinematics": "tab:blue",
    "collision": "tab:orange",
    "linalg": "tab:green",
    "search": "tab:purple",
    "rest": "lightgrey",
}
SPLIT_LABELS: dict[str, str] = {
    "kinematics": "kinematics (Pinocchio)",
    "collision": "collision (coal)",
    "linalg": "linear algebra / QP solver",
    "search": "search (IK-HAN's compiled call)",
    "rest": "rest (Python glue, small numpy)",
}


def step_split_figure(rows, ax=None) -> Figure:
    """Each method's step time split into its parts: stacked horizontal bars.

    Args:
        rows: Rows of the split (``method``, ``variant``, ``step_time_mean_s`` and
            ``<part>_mean_s`` for every part of :data:`SPLIT_COLORS`), one bar each, top to
            bottom.
        ax: The axes.
    """
    (ax,) = axes_row(None if ax is None else [ax], 1, 10.0, 0.45 * len(rows) + 2.4)
    labels = [f"{r['method']} ({r['variant']})" for r in rows]
    positions = np.arange(len(rows))[::-1]
    left = np.zeros(len(rows))
    for part, color in SPLIT_COLORS.items():
        widths = np.array([max(1e6 * float(r[f"{part}_mean_s"]), 0.0) for r in rows])
        ax.barh(positions, widths, left=left, color=color, label=SPLIT_LABELS[part], height=0.7)
        left += widths
    for y, total, r in zip(positions, left, rows, strict=True):
        label = ax.text(
            total, y, f" {1e6 * float(r['step_time_mean_s']):.0f} us", va="center", fontsize=8
        )
        label.set_in_layout(False)
        label.set_clip_on(True)
    ax.set_yticks(positions, labels)
    # A linear axis (stacked parts); a bar far longer than the others is cut at the edge,
    # its total printed.
    ordered = np.sort(left)
    edge = 1.3 * ordered[-2] if len(ordered) > 1 and ordered[-1] > 3 * ordered[-2] else None
    if edge:
        ax.set_xlim(0.0, edge)
        for y, total, r in zip(positions, left, rows, strict=True):
            if total > edge:
                ax.text(
                    0.98 * edge,
                    y,
                    f"{1e6 * float(r['step_time_mean_s']):.0f} us →",
                    va="center",
                    ha="right",
                    fontsize=8,
                    color="white",
                ).set_in_layout(False)
    ax.set_xlabel("time per step [us] (trimmed means, parts stacked)")
    ax.set_title("where a tracking step's time goes (SSRMS, free-motion line)")
    figure_of(ax).legend(fontsize="small", loc="outside lower center", ncols=3, frameon=False)
    ax.grid(alpha=0.3, axis="x", which="both")
    return figure_of(ax)
