"""Animated GIFs of a run: the arm's link capsules, the obstacles, the tool path, per method.

:func:`write_animation` reads a run directory (the q of ``steps/<method>.csv``, the desired
path of ``waypoints.csv``, the obstacles and the safety margin of ``manifest.json``) and writes
one GIF with one 3-D panel per method, all on the same axes and view:

* the arm: every collision capsule of the robot model (Pinocchio's collision model, the
  geometry coal measures the clearance on) as a low-polygon cylinder of the capsule's radius
  between its two end points (the hemispherical caps are left out);
* the obstacles: a dot at the centre, a solid sphere of the obstacle's radius (radius 0: a
  point) and a transparent sphere of radius r + xi, the safety margin: the capsule's surface
  stays out of it when the clearance is at least xi;
* the desired tool path (grey), the path the tool took so far (the method's colour);
* the time stamp of the frame and, per panel, the step's position error.

Built with ``matplotlib.animation.FuncAnimation`` and the ``PillowWriter`` (pip extra ``[gif]``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.rundir.read import RunData, load_run

__all__ = ["DEFAULT_METHODS", "arm_segments", "write_animation"]

#: Methods drawn when none are named (those present in the run).
DEFAULT_METHODS: tuple[str, ...] = ("ik-han", "jpi", "qp")
_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
_CYLINDER_SIDES = 10


def _robot_for(run: RunData):
    """The run's robot: the arm it keeps (``robot.urdf``), else by its name."""
    from ssrms_compare.experiment.robot_table import robot_of_run

    return robot_of_run(run.path, run.robot, default="ssrms")


def arm_segments(robot, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The collision capsules at ``q``: (start [m], end [m], radius [m]) in the world."""
    data = robot.new_data()
    geometry_data = pin.GeometryData(robot.collision_model)
    pin.forwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, geometry_data)
    segments = []
    for k, obj in enumerate(robot.collision_model.geometryObjects):
        shape = obj.geometry
        radius = float(getattr(shape, "radius", 0.05))
        half = float(getattr(shape, "halfLength", 0.0))
        placement = geometry_data.oMg[k]
        axis = placement.rotation[:, 2]
        centre = placement.translation
        segments.append((centre - half * axis, centre + half * axis, radius))
    return segments


def _cylinder(start: np.ndarray, end: np.ndarray, radius: float):
    axis = end - start
    length = float(np.linalg.norm(axis))
    w = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(w, helper)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    angles = np.linspace(0.0, 2.0 * math.pi, _CYLINDER_SIDES + 1)
    ring = radius * (np.outer(np.cos(angles), u) + np.outer(np.sin(angles), v))
    points = np.stack([start + ring, end + ring])  # (2, sides + 1, 3)
    return points[..., 0], points[..., 1], points[..., 2]


def _sphere(centre: np.ndarray, radius: float, n: int = 12):
    u, v = np.meshgrid(np.linspace(0, 2 * math.pi, n), np.linspace(0, math.pi, n // 2 + 1))
    return (
        centre[0] + radius * np.cos(u) * np.sin(v),
        centre[1] + radius * np.sin(u) * np.sin(v),
        centre[2] + radius * np.cos(v),
    )


def _joint_trajectory(run: RunData, method: str) -> tuple[np.ndarray, np.ndarray]:
    columns = run.steps[method]
    names = sorted(
        (c for c in columns if c[:1] == "q" and c[1:].isdigit()), key=lambda c: int(c[1:])
    )
    return np.asarray(columns["t"], dtype=float), np.column_stack([columns[c] for c in names])


def _choose_methods(run: RunData, methods: Sequence[str] | None) -> list[str]:
    if methods is None:
        chosen = [m for m in DEFAULT_METHODS if m in run.steps] or list(run.steps)[:3]
    else:
        chosen = list(methods)
    unknown = [m for m in chosen if m not in run.steps]
    if unknown:
        raise InvalidInputError(
            f"{run.path}: no steps of method(s) {unknown} in this run; it has {sorted(run.steps)}"
        )
    if not chosen:
        raise InvalidInputError(f"{run.path}: the run has no steps/<method>.csv to animate")
    return chosen


def write_animation(
    run_dir: str | Path,
    out_path: str | Path,
    methods: Sequence[str] | None = None,
    frames: int = 60,
    fps: int = 12,
    dpi: int = 80,
    view: tuple[float, float] = (25.0, 35.0),
) -> Path:
    """Write the GIF of a tracking run (see the module docstring).

    Args:
        run_dir: The run directory.
        out_path: The GIF to write (written to a temporary name, then moved: nothing
            half-written is left on an error).
        methods: Methods, one panel each; default :data:`DEFAULT_METHODS` present in the run.
        frames: Number of frames (steps evenly spaced over the run, first and last included).
        fps: Frames per second of the GIF.
        dpi: Resolution [dots per inch] of the 3.8 in high panels.
        view: Camera elevation and azimuth [deg] (matplotlib's ``view_init``).

    Returns:
        The GIF's path.

    Raises:
        InvalidInputError: not a tracking run, an unknown method, fewer than 2 frames.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import PillowWriter

    run = load_run(run_dir)
    if run.mode != "track":
        raise InvalidInputError(f"{run.path}: only tracking runs can be animated, not {run.mode!r}")
    if frames < 2:
        raise InvalidInputError(f"frames must be >= 2, got {frames}")
    chosen = _choose_methods(run, methods)
    robot = _robot_for(run)
    trajectories = {m: _joint_trajectory(run, m) for m in chosen}
    n_steps = min(len(t) for t, _ in trajectories.values())
    picks = np.unique(np.linspace(0, n_steps - 1, frames).round().astype(int))
    path = np.column_stack([run.waypoints[k] for k in ("x", "y", "z")])
    obstacles = run.manifest.get("obstacles") or []
    margin = float((run.manifest.get("safety") or {}).get("safety_margin_m", 0.0))
    # Tool positions (every step) and arm geometry (the frames) of every method.
    arms = {m: [arm_segments(robot, trajectories[m][1][i]) for i in picks] for m in chosen}
    tools = {m: np.array([robot.fk(q).translation for q in trajectories[m][1]]) for m in chosen}
    points = [path] + [
        np.array([p for seg in a for s in seg for p in s[:2]]) for a in arms.values()
    ]
    points += [np.array([ob["center_m"]]) for ob in obstacles]
    cloud = np.vstack(points)
    centre = 0.5 * (cloud.min(axis=0) + cloud.max(axis=0))
    half = 0.5 * float(np.max(cloud.max(axis=0) - cloud.min(axis=0))) + 0.15

    fig = plt.figure(figsize=(3.4 * len(chosen), 3.8), dpi=dpi)
    axes = [fig.add_subplot(1, len(chosen), k + 1, projection="3d") for k in range(len(chosen))]
    stamp = fig.suptitle("", fontsize=10)
    errors = {m: run.steps[m].get("pos_err_m", np.full(n_steps, np.nan)) for m in chosen}

    # What does not move is drawn once; a frame replaces the arm's surfaces, extends the tool's
    # path and rewrites the titles (clearing and redrawing everything costs 3x the time).
    tool_lines: dict[str, Any] = {}
    arm_surfaces: dict[str, list] = {m: [] for m in chosen}
    titles: dict[str, Any] = {}
    for ax, method in zip(axes, chosen, strict=True):
        ax.plot(*path.T, color="0.2", lw=3.0, zorder=10)
        (tool_lines[method],) = ax.plot([], [], [], color="orange", lw=1.2, zorder=11)
        for ob in obstacles:
            c = np.asarray(ob["center_m"], dtype=float)
            r = float(ob.get("radius_m", 0.0))
            ax.scatter(*c, color="k", s=10, depthshade=False)
            if r > 0:
                ax.plot_surface(*_sphere(c, r), color="0.3", alpha=0.6, linewidth=0)
            if r + margin > 0:
                ax.plot_surface(*_sphere(c, r + margin), color="red", alpha=0.3, lw=0)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=view[0], azim=view[1])
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_zticks([])
        titles[method] = ax.set_title("", fontsize=8)

    def draw(frame: int) -> None:
        step = int(picks[frame])
        for k, (ax, method) in enumerate(zip(axes, chosen, strict=True)):
            colour = _COLOURS[k % len(_COLOURS)]
            for surface in arm_surfaces[method]:
                surface.remove()
            arm_surfaces[method] = [
                ax.plot_surface(*_cylinder(start, end, radius), color=colour, alpha=0.85, lw=0)
                for start, end, radius in arms[method][frame]
            ]
            tool = tools[method][: step + 1]
            tool_lines[method].set_data_3d(tool[:, 0], tool[:, 1], tool[:, 2])
            error_mm = 1e3 * float(errors[method][step])
            titles[method].set_text(f"{method}\n|e_p| = {error_mm:.2g} mm")
        stamp.set_text(f"{run.experiment}   t = {trajectories[chosen[0]][0][step]:.1f} s")

    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.84, wspace=0.0)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial.gif")
    writer = PillowWriter(fps=fps)
    try:
        # matplotlib's Pillow writer frame by frame: one draw a frame (FuncAnimation.save
        # draws every frame twice, 2x the time for the same GIF).
        with writer.saving(fig, str(partial), dpi):
            for frame in range(len(picks)):
                draw(frame)
                writer.grab_frame()
        partial.replace(out)
    finally:
        plt.close(fig)
        partial.unlink(missing_ok=True)
    return out
