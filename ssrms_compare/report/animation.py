"""Animated GIFs of a run: the arm's link capsules, the obstacles, the tool path, per method.

:func:`write_animation` reads a run directory (the q of ``steps/<method>.csv``, the desired
path of ``waypoints.csv``, the obstacles and the safety margin of ``manifest.json``) and writes
one GIF with one panel per method, all in the same orthographic view (elevation and azimuth as
matplotlib's ``view_init``, drawn in 2-D: :func:`view_basis`):

* the arm: every collision capsule of the robot model (Pinocchio's collision model, the
  geometry coal measures the clearance on) as a stroke of the capsule's diameter with round
  ends between its two end points (the capsule's outline in an orthographic view);
* the obstacles: a dot at the centre, a disc of the obstacle's radius (radius 0: a point) and
  a transparent disc of radius r + xi, the safety margin: the capsule's surface stays out of
  it when the clearance is at least xi; nearer things are drawn over farther ones;
* the desired tool path (grey), the path the tool took so far (orange), the world axes;
* the time stamp of the frame and, per panel, the method and the step's position error.

Written frame by frame with Pillow (matplotlib's own dependency): each frame is the Agg
canvas after one draw, and all frames share one 255-colour palette, made by median cut from the
first, middle and last frames (the tool's orange path is complete only in the last), each
entry then the mean of the pixels mapped to it. Drawing in
2-D instead of matplotlib's 3-D axes (surfaces re-sorted and re-shaded every frame) takes about
a fifth of the time for the same picture; the shared palette takes about a quarter of the time
of a palette per frame (matplotlib's ``PillowWriter``) for a smaller file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from matplotlib.patches import Circle

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.rundir.read import RunData, load_run

__all__ = ["DEFAULT_METHODS", "arm_segments", "write_animation"]

#: Methods drawn when none are named (those present in the run).
DEFAULT_METHODS: tuple[str, ...] = ("ik-han", "jpi", "qp")
_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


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


def view_basis(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Rows: the screen's right and up axes and the direction to the viewer (unit vectors).

    The camera of matplotlib's ``view_init(elev, azim)``: it looks at the scene from the
    direction (cos e cos a, cos e sin a, sin e); a point p is drawn at (right . p, up . p),
    and a larger ``toward . p`` is nearer the viewer.
    """
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    toward = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    return np.vstack([right, np.cross(toward, right), toward])


def _draw_world_axes(ax, right_up: np.ndarray, corner: tuple[float, float], half: float) -> None:
    """The world's x, y, z as short strokes from a corner of the panel, each with its name."""
    length = 0.15 * half
    for k, name in enumerate("xyz"):
        d = right_up[:, k] * length
        ax.plot([corner[0], corner[0] + d[0]], [corner[1], corner[1] + d[1]], color="0.4",
                lw=1.0, zorder=6)  # fmt: skip
        if np.hypot(*d) > 0.2 * length:  # an axis seen end-on gets no label
            ax.text(corner[0] + 1.3 * d[0], corner[1] + 1.3 * d[1], name, fontsize=6,
                    color="0.3", ha="center", va="center", zorder=6)  # fmt: skip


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
    run_dir: str | Path | RunData,
    out_path: str | Path,
    methods: Sequence[str] | None = None,
    frames: int = 60,
    fps: int = 12,
    dpi: int = 80,
    view: tuple[float, float] = (25.0, 35.0),
) -> Path:
    """Write the GIF of a tracking run (see the module docstring).

    Args:
        run_dir: The run directory, or the run already read (:func:`load_run`).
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
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    run = run_dir if isinstance(run_dir, RunData) else load_run(run_dir)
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
    basis = view_basis(*view)
    right_up, toward = basis[:2], basis[2]
    screen = cloud @ right_up.T  # the square panel holds everything, with a border
    centre2 = 0.5 * (screen.min(axis=0) + screen.max(axis=0))
    reach = max([float(ob.get("radius_m", 0.0)) + margin for ob in obstacles] + [0.0])
    half = 0.5 * float(np.max(np.ptp(screen, axis=0))) + max(0.15, reach)
    depth_span = max(float(np.ptp(cloud @ toward)), 1e-9)

    def zorder(point: np.ndarray) -> float:
        """Nearer the viewer: drawn later (2 .. 3 for the scene, 5 for the paths)."""
        return 2.0 + float((point - centre) @ toward) / depth_span + 0.5

    fig = plt.figure(figsize=(3.4 * len(chosen), 3.8), dpi=dpi)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.84, wspace=0.0)
    axes = [fig.add_subplot(1, len(chosen), k + 1) for k in range(len(chosen))]
    stamp = fig.suptitle("", fontsize=10)
    errors = {m: run.steps[m].get("pos_err_m", np.full(n_steps, np.nan)) for m in chosen}
    # Points per metre of the panels (equal aspect, square limits): a capsule's stroke is its
    # diameter on the screen.
    box = axes[0].get_position()
    panel_in = min(box.width * fig.get_figwidth(), box.height * fig.get_figheight())
    points_per_m = panel_in * 72.0 / (2.0 * half)

    # What does not move is drawn once; a frame moves the arm's strokes (and their depth
    # order), extends the tool's path and rewrites the titles.
    tool_lines: dict[str, Any] = {}
    arm_lines: dict[str, list] = {}
    titles: dict[str, Any] = {}
    for k, (ax, method) in enumerate(zip(axes, chosen, strict=True)):
        colour = _COLOURS[k % len(_COLOURS)]
        screen = path @ right_up.T
        ax.plot(*screen.T, color="0.2", lw=2.0, zorder=5)
        (tool_lines[method],) = ax.plot([], [], color="orange", lw=1.2, zorder=5.1)
        for ob in obstacles:
            c = np.asarray(ob["center_m"], dtype=float)
            r = float(ob.get("radius_m", 0.0))
            c2, z = right_up @ c, zorder(c)
            if r + margin > 0:
                disc = Circle(c2, r + margin, color="red", alpha=0.3, lw=0, zorder=z)
                ax.add_patch(disc)
            if r > 0:
                ax.add_patch(Circle(c2, r, color="0.3", alpha=0.6, lw=0, zorder=z + 1e-3))
            ax.plot(*c2, "o", color="k", ms=2.5, zorder=z + 2e-3)
        # each capsule: a dark outline under a stroke of its colour (links that overlap on
        # the screen stay apart)
        arm_lines[method] = [
            (
                ax.plot([], [], color="0.15", lw=2.0 * radius * points_per_m + 1.2,
                        solid_capstyle="round")[0],
                ax.plot([], [], color=colour, lw=2.0 * radius * points_per_m,
                        solid_capstyle="round")[0],
            )
            for _, _, radius in arms[method][0]
        ]  # fmt: skip
        ax.set_xlim(centre2[0] - half, centre2[0] + half)
        ax.set_ylim(centre2[1] - half, centre2[1] + half)
        ax.set_aspect("equal")
        ax.set_axis_off()
        _draw_world_axes(ax, right_up, (centre2[0] - 0.8 * half, centre2[1] - 0.8 * half), half)
        # a text at a fixed place, not ax.set_title (which re-measures the axes every frame)
        titles[method] = ax.text(
            0.5, 1.0, "", transform=ax.transAxes, ha="center", va="bottom", fontsize=8
        )

    def draw(frame: int) -> None:
        step = int(picks[frame])
        for method in chosen:
            for lines, (start, end, _) in zip(arm_lines[method], arms[method][frame], strict=True):
                ends = np.vstack([start, end]) @ right_up.T
                z = zorder(0.5 * (start + end))
                for k, line in enumerate(lines):
                    line.set_data(ends[:, 0], ends[:, 1])
                    line.set_zorder(z + 1e-4 * k)
            tool = tools[method][: step + 1] @ right_up.T
            tool_lines[method].set_data(tool[:, 0], tool[:, 1])
            error_mm = 1e3 * float(errors[method][step])
            titles[method].set_text(f"{method}\n|e_p| = {error_mm:.2g} mm")
        stamp.set_text(f"{run.experiment}   t = {trajectories[chosen[0]][0][step]:.1f} s")

    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial.gif")
    try:
        # one draw a frame (FuncAnimation.save draws every frame twice, 2x the time)
        canvas = fig.canvas
        assert isinstance(canvas, FigureCanvasAgg)  # matplotlib.use("Agg") above
        pictures = []
        for frame in range(len(picks)):
            draw(frame)
            canvas.draw()
            pictures.append(np.array(canvas.buffer_rgba())[:, :, :3])
        _write_gif(pictures, partial, fps)
        partial.replace(out)
    finally:
        plt.close(fig)
        partial.unlink(missing_ok=True)
    return out


def _write_gif(frames: Sequence[np.ndarray], path: Path, fps: int) -> None:
    """The RGB frames (h, w, 3 uint8) as a looping GIF with one palette for all of them."""
    from PIL import Image

    images = [Image.fromarray(frame, "RGB") for frame in frames]
    picked = [images[0], images[len(images) // 2], images[-1]]
    width, height = images[0].size
    mosaic = Image.new("RGB", (width, height * len(picked)))
    for k, image in enumerate(picked):
        mosaic.paste(image, (0, k * height))
    palette = mosaic.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    indexed = [image.quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    # Median cut gives each box its mean colour over the three frames, and Pillow maps a pixel
    # through a coarse cache, not always to the nearest entry: the white background could be
    # drawn (251, 251, 251). Each entry becomes the mean of the pixels of every frame that were
    # mapped to it (one exact least-squares step for that mapping), so an entry holding only
    # background pixels is exactly white.
    counts = np.zeros(256)
    sums = np.zeros((256, 3))
    for image, frame in zip(indexed, frames, strict=True):
        codes = np.asarray(image).reshape(-1)
        counts += np.bincount(codes, minlength=256)[:256]
        for channel in range(3):
            weights = frame[:, :, channel].reshape(-1)
            sums[:, channel] += np.bincount(codes, weights=weights, minlength=256)[:256]
    table = np.array(palette.getpalette() or [], dtype=float).reshape(-1, 3)
    table = np.vstack([table, np.zeros((max(256 - table.shape[0], 0), 3))])[:256]
    used = counts > 0
    table[used] = sums[used] / counts[used, None]
    entries = [int(v) for v in np.clip(np.rint(table), 0, 255).reshape(-1)]
    for image in indexed:
        image.putpalette(entries)
    indexed[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=indexed[1:],
        duration=int(1000 / fps),
        loop=0,
    )
