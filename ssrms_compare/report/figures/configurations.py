"""Stick figures of the arm among sphere obstacles in 3-D (the paper's Figs. 14a-b, 17a-d)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib import colormaps
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.report.figures.base import (
    OBSTACLE_COLOR,
    figure_of,
    new_figure,
)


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
    times_s: Sequence[float] | np.ndarray,
    obstacles: Sequence[SphereObstacle] = (),
    *,
    target_path_m: np.ndarray | None = None,
    elevation_deg: float = 20.0,
    azimuth_deg: float = -60.0,
    title: str | None = None,
    link_width: float = 5.0,
    collision_distance_m: float = 0.0,
    safety_margin_m: float = 0.0,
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
        collision_distance_m: xi_0, the link capsules' radius [m]: a link axis (the lines
            drawn) within ``r + xi_0`` of an obstacle's centre is in collision; drawn as a
            translucent sphere.
        safety_margin_m: xi [m]: the safety sphere ``r + xi_0 + xi`` is drawn as a wire frame.
            An obstacle smaller than a pixel (radius 0) is a dot at its centre, so these
            spheres show where it is and what it does.

    Returns:
        The legend handles.
    """
    cmap = colormaps["viridis"]
    count = len(link_points_m)
    handles: list[Artist] = []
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
    span = float(np.ptp(np.vstack(all_points), axis=0).max()) if all_points else 1.0
    pixel = span / 400.0  # about one pixel of a 3-D panel of the figure
    for ob in obstacles:
        center = np.asarray(ob.center_m, dtype=float)
        if ob.radius_m > pixel:
            ax.plot_surface(
                *_sphere_mesh(center, ob.radius_m),
                color=OBSTACLE_COLOR,
                alpha=0.55,
                linewidth=0,
                shade=True,
            )
        ax.scatter(*center, color=OBSTACLE_COLOR, marker="o", s=14, depthshade=False)
        if collision_distance_m > 0:
            ax.plot_surface(
                *_sphere_mesh(center, ob.radius_m + collision_distance_m),
                color=OBSTACLE_COLOR,
                alpha=0.2,
                linewidth=0,
                shade=False,
            )
        outer = ob.radius_m + collision_distance_m + safety_margin_m
        if safety_margin_m > 0:
            ax.plot_wireframe(
                *_sphere_mesh(center, outer, 16), color=OBSTACLE_COLOR, alpha=0.35, lw=0.4
            )
        extents.append(np.vstack([center - outer, center + outer]))
    if obstacles:
        plural = "s" if len(obstacles) > 1 else ""
        radii = sorted({f"{ob.radius_m:g}" for ob in obstacles})
        handles.append(
            Line2D(
                [], [], color=OBSTACLE_COLOR, marker="o", ls="",
                label=f"obstacle{plural} (radius {', '.join(radii)} m)",
            )
        )  # fmt: skip
        if collision_distance_m > 0:
            handles.append(
                Patch(
                    color=OBSTACLE_COLOR,
                    alpha=0.2,
                    label="collision: a link axis within r + xi_0 "
                    f"(xi_0 = {collision_distance_m:g} m)",
                )
            )
        if safety_margin_m > 0:
            handles.append(
                Patch(
                    facecolor="none",
                    edgecolor=OBSTACLE_COLOR,
                    alpha=0.6,
                    label=f"safety sphere r + xi_0 + xi (xi = {safety_margin_m:g} m)",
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
    times_s: Sequence[float] | np.ndarray,
    obstacles: Sequence[SphereObstacle] = (),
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
    return figure_of(ax)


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
    times_s: Sequence[float] | np.ndarray,
    obstacles: Sequence[SphereObstacle] = (),
    *,
    target_path_m: np.ndarray | None = None,
    method: str = "",
    views: Sequence[tuple[str, float, float]] = CONFIGURATION_VIEWS,
    collision_distance_m: float = 0.0,
    safety_margin_m: float = 0.0,
) -> Figure:
    """Configurations in two views side by side (Figs. 14a-b and 17a-d).

    ``collision_distance_m`` and ``safety_margin_m``: see :func:`_draw_configurations`.
    """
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
            collision_distance_m=collision_distance_m,
            safety_margin_m=safety_margin_m,
        )
    fig.legend(
        handles=handles, loc="outside lower center", ncols=min(len(handles), 5), fontsize="small"
    )
    return fig
