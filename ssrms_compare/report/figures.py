"""The figures of the report: the paper's Section V figures and the comparisons it lacks.

Every function takes its data as arrays (no run directory, no file reading) and an ``ax`` (or a
sequence of axes) to draw on; without one it creates a figure. It returns the figure. No
function touches pyplot's global state: figures are :class:`matplotlib.figure.Figure` objects
with an Agg canvas, saved with :func:`save_figure`. Layout is matplotlib's constrained layout,
so labels are not clipped.

Units are in every axis label; errors are drawn in mm and deg, times in us or ms.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

__all__ = [
    "ObstacleSphere",
    "clearance_figure",
    "configurations_figure",
    "convergence_figure",
    "distributions_figure",
    "dof_scaling_figure",
    "eo_joints_figure",
    "error_histograms_figure",
    "errors_time_all_figure",
    "errors_time_figure",
    "manipulability_tasks_figure",
    "method_colors",
    "new_figure",
    "pearson_correlation",
    "plot_configurations",
    "readable_log_axis",
    "save_figure",
    "swarm_scaling_figure",
    "x2_active_figure",
]

#: Colour of obstacles in the 3-D views (the arm uses the viridis map: blue to yellow).
OBSTACLE_COLOR = "tab:red"
#: Values drawn on a log axis are floored here (an exact solver's error can be 0).
LOG_FLOOR = 1e-12
_DPI = 150


@dataclass(frozen=True)
class ObstacleSphere:
    """A sphere to draw.

    Attributes:
        center_m: Centre [m].
        radius_m: Radius [m].
        name: Legend name.
    """

    center_m: tuple[float, float, float]
    radius_m: float
    name: str = "obstacle"


# ---------------------------------------------------------------------- plumbing
def new_figure(width_in: float = 7.0, height_in: float = 4.5) -> Figure:
    """A figure with constrained layout and an Agg canvas (no pyplot)."""
    fig = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as PNG at a fixed resolution; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi="figure", format="png", metadata={"Software": None})
    return path


def _figure_of(ax) -> Figure:
    return ax.get_figure(root=True)


def _axes_row(axes, count: int, width_in: float, height_in: float, **kwargs) -> list:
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


def method_colors(methods: Sequence[str]) -> dict[str, str]:
    """A fixed colour per method, in run order (so every figure of a report agrees)."""
    palette = [colormaps["tab10"](i) for i in range(10)]
    return {m: palette[i % 10] for i, m in enumerate(methods)}


def _log_values(values: np.ndarray) -> tuple[np.ndarray, bool]:
    """Finite values floored at :data:`LOG_FLOOR` and whether any was floored."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    floored = bool(np.any(values < LOG_FLOOR))
    return np.maximum(values, LOG_FLOOR), floored


# ---------------------------------------------------------------------- 3-D configurations
def _sphere_mesh(center: np.ndarray, radius: float, n: int = 24):
    u = np.linspace(0.0, 2.0 * np.pi, n)
    v = np.linspace(0.0, np.pi, n // 2)
    x = center[0] + radius * np.outer(np.cos(u), np.sin(v))
    y = center[1] + radius * np.outer(np.sin(u), np.sin(v))
    z = center[2] + radius * np.outer(np.ones_like(u), np.cos(v))
    return x, y, z


def _draw_configurations(
    ax,
    link_points_m: Sequence[np.ndarray],
    times_s: Sequence[float],
    obstacles: Sequence[ObstacleSphere] = (),
    *,
    target_path_m: np.ndarray | None = None,
    elevation_deg: float = 20.0,
    azimuth_deg: float = -60.0,
    title: str | None = None,
    link_width: float = 5.0,
) -> list:
    """Stick figures of arm configurations among sphere obstacles, on a 3-D axes.

    Args:
        ax: A 3-D axes (``projection="3d"``).
        link_points_m: One (k, 3) array per configuration: the base, every joint origin and
            the tool, in order [m].
        times_s: The time of each configuration [s] (legend and colour).
        obstacles: Spheres drawn with their radius.
        target_path_m: Desired tool positions (n, 3) [m], drawn dashed.
        elevation_deg: View elevation [deg].
        azimuth_deg: View azimuth [deg].
        title: Axes title.
        link_width: Line width of the links [pt].

    Returns:
        The legend handles.
    """
    cmap = colormaps["viridis"]
    count = len(link_points_m)
    handles = []
    all_points = [np.asarray(p, dtype=float) for p in link_points_m]
    for k, (points, t) in enumerate(zip(all_points, times_s, strict=True)):
        color = cmap(0.9 * k / max(count - 1, 1))
        ax.plot(
            points[:, 0],
            points[:, 1],
            points[:, 2],
            color=color,
            lw=link_width,
            solid_capstyle="round",
        )
        ax.scatter(
            points[1:-1, 0], points[1:-1, 1], points[1:-1, 2], color="black", s=8, depthshade=False
        )
        ax.scatter(*points[-1], color=color, marker="o", s=30, edgecolors="black", depthshade=False)
        handles.append(Line2D([], [], color=color, lw=link_width, label=f"arm at t = {t:.1f} s"))
    extents = [np.vstack(all_points)]
    for ob in obstacles:
        center = np.asarray(ob.center_m, dtype=float)
        ax.plot_surface(
            *_sphere_mesh(center, max(ob.radius_m, 0.02)),
            color=OBSTACLE_COLOR,
            alpha=0.55,
            linewidth=0,
            shade=True,
        )
        extents.append(np.vstack([center - ob.radius_m, center + ob.radius_m]))
    if obstacles:
        handles.append(
            Patch(
                color=OBSTACLE_COLOR,
                alpha=0.55,
                label="obstacle" + ("s" if len(obstacles) > 1 else ""),
            )
        )
    if target_path_m is not None and len(target_path_m):
        path = np.asarray(target_path_m, dtype=float)
        ax.plot(path[:, 0], path[:, 1], path[:, 2], color="black", ls="--", lw=1.2)
        handles.append(Line2D([], [], color="black", ls="--", lw=1.2, label="desired tool path"))
        extents.append(path)
    ax.scatter([0.0], [0.0], [0.0], color="black", marker="s", s=40, depthshade=False)
    handles.append(Line2D([], [], color="black", marker="s", ls="", label="base"))
    _equal_3d(ax, np.vstack(extents))
    ax.view_init(elev=elevation_deg, azim=azimuth_deg)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    if title:
        # Inside the axes area: a 3-D axes' own title sits at the very edge of its cell and
        # constrained layout does not always leave room for it.
        ax.text2D(0.5, 0.99, title, transform=ax.transAxes, ha="center", va="top", fontsize="large")
    return handles


def plot_configurations(
    ax,
    link_points_m: Sequence[np.ndarray],
    times_s: Sequence[float],
    obstacles: Sequence[ObstacleSphere] = (),
    **kwargs,
) -> Figure:
    """Stick figures of arm configurations among sphere obstacles on a 3-D axes, with a legend.

    Args:
        ax: A 3-D axes (``projection="3d"``).
        link_points_m: One (k, 3) array per configuration: the base, every joint origin and
            the tool, in order [m].
        times_s: The time of each configuration [s] (legend and colour).
        obstacles: Spheres drawn with their radius.
        **kwargs: ``target_path_m`` (desired tool positions, dashed), ``elevation_deg``,
            ``azimuth_deg`` (view [deg]), ``title``, ``link_width`` [pt].
    """
    handles = _draw_configurations(ax, link_points_m, times_s, obstacles, **kwargs)
    ax.legend(handles=handles, loc="upper left", fontsize="small")
    return _figure_of(ax)


def _equal_3d(ax, points: np.ndarray) -> None:
    lo, hi = points.min(axis=0), points.max(axis=0)
    center, half = (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0, 0.1) * 1.05
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


#: The two views of the configuration figures: (name, elevation [deg], azimuth [deg]).
CONFIGURATION_VIEWS: tuple[tuple[str, float, float], ...] = (
    ("front view", 15.0, -70.0),
    ("side view", 10.0, 20.0),
)


def configurations_figure(
    link_points_m: Sequence[np.ndarray],
    times_s: Sequence[float],
    obstacles: Sequence[ObstacleSphere] = (),
    *,
    target_path_m: np.ndarray | None = None,
    method: str = "",
    views: Sequence[tuple[str, float, float]] = CONFIGURATION_VIEWS,
) -> Figure:
    """Configurations in two views side by side (Figs. 14a-b and 17a-d)."""
    fig = new_figure(12.0, 6.6)
    axes = [fig.add_subplot(1, len(views), i + 1, projection="3d") for i in range(len(views))]
    for ax, (name, elevation, azimuth) in zip(axes, views, strict=True):
        handles = _draw_configurations(
            ax,
            link_points_m,
            times_s,
            obstacles,
            target_path_m=target_path_m,
            elevation_deg=elevation,
            azimuth_deg=azimuth,
            title=f"{method}: {name}" if method else name,
        )
    fig.legend(
        handles=handles, loc="outside lower center", ncols=min(len(handles), 5), fontsize="small"
    )
    return fig


# ---------------------------------------------------------------------- time series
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
    axes = _axes_row(axes, count, 11.0 if count == 2 else 6.5, 4.2)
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
    return _figure_of(axes[0])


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
    axes = _axes_row(axes, 2, 11.0, 4.2)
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
    return _figure_of(axes[0])


def error_histograms_figure(
    position_error_m: np.ndarray,
    orientation_error_rad: np.ndarray,
    *,
    method: str = "",
    bins: int = 40,
    axes=None,
) -> Figure:
    """Histograms of the position error components and the orientation error (Fig. 20)."""
    axes = _axes_row(axes, 4, 13.0, 3.8)
    for i, axis in enumerate("xyz"):
        axes[i].hist(1e3 * position_error_m[:, i], bins=bins, color=f"C{i}")
        axes[i].set_xlabel(f"$\\Delta e_{{p{axis}}}$ [mm]")
    axes[3].hist(np.degrees(orientation_error_rad), bins=bins, color="tab:purple")
    axes[3].set_xlabel("orientation error [deg]")
    for ax in axes:
        ax.set_ylabel("steps [-]")
        ax.grid(alpha=0.3)
        ax.tick_params(axis="x", labelrotation=30)
    fig = _figure_of(axes[0])
    if method:
        fig.suptitle(f"{method}: error distributions")
    return fig


def x2_active_figure(t_s: np.ndarray, active: np.ndarray, *, method: str = "", ax=None) -> Figure:
    """When the obstacle task X2 is active (Fig. 18a); 1 = active, 0 = free motion.

    The paper's Fig. 18a prints the opposite coding ("0" avoidance, "1" free motion); this
    figure uses 1 for "X2 active" and says so on the axis.
    """
    (ax,) = _axes_row(None if ax is None else [ax], 1, 7.0, 3.2)
    active = np.asarray(active, dtype=float)
    ax.step(t_s, active, where="post", color="tab:red", lw=1.2)
    ax.fill_between(t_s, 0, active, step="post", color="tab:red", alpha=0.2)
    ax.set_yticks([0, 1], ["0: free motion", "1: X2 active"])
    ax.set_ylim(-0.1, 1.1)
    ax.set_xlabel("t [s]")
    count = int(np.nansum(active))
    ax.set_title(
        f"{method + ': ' if method else ''}obstacle task X2 active in {count} of "
        f"{len(active)} steps"
    )
    ax.grid(alpha=0.3)
    return _figure_of(ax)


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
    return _figure_of(axes[0])


# ---------------------------------------------------------------------- convergence (52)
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
    axes = _axes_row(axes, 2, 11.0, 4.3)
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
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
            ax.plot(generations, mid, color=color, marker="o", ms=3, label=f"median, {name}")
    band = [
        Patch(color="grey", alpha=0.45, label="25-75 %"),
        Patch(color="grey", alpha=0.15, label="5-95 %"),
    ]
    for ax in axes:
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=handles + band, fontsize="small")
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
    return _figure_of(axes[0])


# ---------------------------------------------------------------------- comparisons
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
    axes = _axes_row(axes, 3, 12.0, 4.6)
    colors = colors or method_colors(methods)
    panels = (
        (position_error_mm, "position error $|p_d - p_e|$ [mm]"),
        (orientation_error_deg, "orientation error [deg]"),
        (step_time_ms, time_label),
    )
    for ax, (data, label) in zip(axes, panels, strict=True):
        values, floored = [], False
        for m in methods:
            v, f = _log_values(data.get(m, np.array([])))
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
    _figure_of(axes[0]).suptitle("per-method distributions (box 25-75 %, whiskers 5-95 %)")
    return _figure_of(axes[0])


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
    axes = _axes_row(axes, 2, 11.0, 4.3, sharex=True)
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
    return _figure_of(axes[0])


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
    (ax,) = _axes_row(None if ax is None else [ax], 1, 8.0, 4.3)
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
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return _figure_of(ax)


# ---------------------------------------------------------------------- complexity study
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
    axes = _axes_row(axes, 2, 12.0, 4.8)
    evaluations = particles * iterations
    ax = axes[0]
    points = ax.scatter(
        evaluations, step_time_us, c=particles, cmap="viridis", norm=LogNorm(), s=30, zorder=3
    )
    bar = _figure_of(ax).colorbar(points, ax=ax, label="particles [-]")
    bar.set_ticks(np.unique(particles), labels=[f"{v:g}" for v in np.unique(particles)])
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
    bar = _figure_of(ax).colorbar(image, ax=ax, label="median time per step [ms]")
    bar.ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    bar.ax.yaxis.set_minor_formatter(NullFormatter())
    return _figure_of(axes[0])


def dof_scaling_figure(
    dof: Mapping[str, np.ndarray],
    step_time_us: Mapping[str, np.ndarray],
    fits: Mapping[str, tuple[float, float]],
    *,
    flop_counts: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
    colors: Mapping[str, str] | None = None,
    ax=None,
) -> Figure:
    """Step time against degrees of freedom on synthetic chains, log-log with fitted slopes.

    Args:
        dof: Method -> numbers of joints.
        step_time_us: Method -> median step time [us].
        fits: Method -> (slope, intercept) of the log-log fit.
        flop_counts: Label -> (n, flops) of eqs. (60)-(61), drawn on a second axis [flop].
        colors: Method colours.
        ax: The axes.
    """
    methods = list(dof)
    colors = colors or method_colors(methods)
    (ax,) = _axes_row(None if ax is None else [ax], 1, 8.0, 5.0)
    for m in methods:
        ax.plot(dof[m], step_time_us[m], "o", color=colors[m], ms=5, label=m)
        if m in fits:
            slope, intercept = fits[m]
            _fit_line(ax, dof[m], slope, intercept, colors[m], f"{m} fit: t ∝ n^{slope:.2f}")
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
    ax.legend(handles=handles, fontsize="small", loc="upper left")
    return _figure_of(ax)
