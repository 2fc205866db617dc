"""A run in 3-D in the browser: meshcat through Pinocchio's ``MeshcatVisualizer``.

:func:`view` loads the robot's collision capsules (the geometry coal measures the clearance
on), the obstacles (a sphere of the obstacle's radius, at least 2 cm so that a point obstacle
shows, and a transparent sphere of radius r + xi, the safety margin), the desired tool path
(a grey line) and the tool path the method took (orange), and sets a meshcat animation of the
method's joint trajectory: one keyframe per step (at most ``max_frames``, evenly spaced), the
capsule placements of :meth:`MeshcatVisualizer.display` recorded into
``meshcat.animation.Animation`` frame by frame.

* Live (default): a meshcat server (started as a subprocess, or ``zmq_url``); the browser at
  its URL shows the scene and plays the animation (meshcat's Animations panel replays it).
* ``html=FILE``: one self-contained HTML file that opens in any browser without a server. The
  scene commands are recorded by a window object that stands in for meshcat's ZMQ connection
  (:class:`RecordingWindow`) and embedded, as meshcat's own static export does (the server's
  ``get_scene``), beside the viewer's bundled JavaScript (``main.min.js``). Meshcat's
  ``vis.static_html()`` of a live server carries the ``set_animation`` command too (checked by
  ``tests/test_viewer.py``); the recorder gives the same file without a server or a port.

meshcat is optional (``pip install 'ssrms_compare[viewer]'``).
"""

from __future__ import annotations

import base64
import importlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, SolverNotInstalledError
from ssrms_compare.rundir.read import RunData, load_run

__all__ = ["RecordingWindow", "import_meshcat", "scene_html", "view"]

_INSTALL = "pip install 'ssrms_compare[viewer]'"
#: Times the animation loops in the browser (meshcat's Animations panel replays it anyway).
_REPETITIONS = 1000


def import_meshcat() -> Any:
    """Import meshcat, or raise :class:`SolverNotInstalledError` naming the pip extra."""
    try:
        return importlib.import_module("meshcat")
    except ImportError as exc:
        raise SolverNotInstalledError(
            f"view: meshcat is not installed (cannot import 'meshcat'); install it with: {_INSTALL}"
        ) from exc


class RecordingWindow:
    """Stands in for meshcat's ``ViewerWindow``: keeps every command as the server gets it."""

    web_url: str | None = None

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command: Any) -> None:
        """Record one meshcat command (its msgpack bytes, as ``ViewerWindow.send`` sends them)."""
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))

    def open(self) -> None:
        """Nothing to open: there is no server."""

    def get_image(self, *args: Any, **kwargs: Any) -> None:
        """No images without a browser."""
        raise InvalidInputError("view: a recorded scene has no image")


def _overlay(title: str, times_s: list[float], fps: int) -> str:
    """A label over the scene: the case and method, and the run's time of the shown frame.

    The time follows meshcat's animation (``viewer.animator``: the largest time of its
    actions [s of the clip], ``fps`` keyframes a second, keyframe k = step ``times_s[k]``).
    """
    title_js = json.dumps(title)
    return (
        '<div id="ssrms-label" style="position: fixed; top: 8px; left: 8px; z-index: 10; '
        "padding: 4px 8px; background: rgba(255,255,255,0.85); font: 14px monospace; "
        'white-space: pre;"></div>\n<script>\n'
        f"var ssrmsTimes = {json.dumps([round(t, 3) for t in times_s])}, ssrmsFps = {fps};\n"
        'var ssrmsLabel = document.getElementById("ssrms-label");\n'
        "function ssrmsDraw() {\n"
        "  var a = viewer.animator, t = 0;\n"
        "  if (a && a.actions) { t = a.actions.reduce((m, x) => Math.max(m, x.time), 0); }\n"
        "  var k = Math.min(ssrmsTimes.length - 1, Math.max(0, Math.round(t * ssrmsFps)));\n"
        f"  ssrmsLabel.textContent = {title_js} + "
        '"\\nt = " + ssrmsTimes[k].toFixed(1) + " s";\n'
        "}\n"
        "ssrmsDraw(); setInterval(ssrmsDraw, 100);\n"
        "</script>\n"
    )


def scene_html(commands: list[bytes], overlay: str = "") -> str:
    """The self-contained HTML of meshcat's static export for recorded ``commands``.

    Args:
        commands: The recorded scene commands.
        overlay: HTML placed after the viewer (:func:`_overlay`: the method and time label).
    """
    from meshcat.servers.zmqserver import VIEWER_ROOT

    script = (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")
    # fetch() is asynchronous: one promise chain keeps the commands in order (the objects
    # before the animation that moves them).
    calls = "".join(
        'chain = chain.then(() => fetch("data:application/octet-binary;base64,'
        + base64.b64encode(data).decode("ascii")
        + '").then(res => res.arrayBuffer())'
        ".then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer))));\n"
        for data in commands
    )
    return (
        "<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8><title>ssrms_compare: meshcat</title>"
        "<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh; "
        'overflow: hidden;}</style></head>\n<body>\n<div id="meshcat-pane"></div>\n'
        f"<script>\n{script}\n</script>\n<script>\n"
        'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));\n'
        "var chain = Promise.resolve();\n"
        f"{calls}</script>\n{overlay}</body>\n</html>\n"
    )


def _robot_for(run: RunData):
    """The run's robot: the arm it keeps (``robot.urdf``), else by its name."""
    from ssrms_compare.experiment.robot_table import robot_of_run

    return robot_of_run(run.path, run.robot, default="ssrms")


def _trajectory(run: RunData, method: str | None) -> tuple[str, np.ndarray, np.ndarray]:
    if not run.steps:
        raise InvalidInputError(f"{run.path}: the run has no steps/<method>.csv to play")
    if method is None:
        method = "ik-han" if "ik-han" in run.steps else next(iter(run.steps))
    if method not in run.steps:
        raise InvalidInputError(
            f"{run.path}: no steps of method {method!r} in this run; it has {sorted(run.steps)}"
        )
    columns = run.steps[method]
    names = sorted(
        (c for c in columns if c[:1] == "q" and c[1:].isdigit()), key=lambda c: int(c[1:])
    )
    return (
        method,
        np.asarray(columns["t"], dtype=float),
        np.column_stack([columns[c] for c in names]),
    )


def _set_camera(vis: Any, points: np.ndarray) -> None:
    """Show the arm and the paths: the scene is shifted so that its centre is at the orbit centre.

    Meshcat's orbit controls turn about the world origin and its camera is
    ``/Cameras/default/rotated/<object>`` (three.js axes, y up); the scene root ``/meshcat``
    is translated instead (every placement inside it stays in world coordinates).
    """
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    centre[2] *= 0.5  # between the path and the base at the origin
    distance = 2.5 + 1.5 * float(np.max(points.max(axis=0) - points.min(axis=0)))
    offset = distance * np.array([0.55, -0.75, 0.35])  # world x, y, z
    vis.set_transform(pin.SE3(np.eye(3), -centre).homogeneous)
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )


def _load_scene(vis: Any, run: RunData, method: str | None, max_frames: int, fps: int) -> dict:
    """Load the model, obstacles and paths into ``vis`` and set the animation."""
    import meshcat.geometry as g
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer

    robot = _robot_for(run)
    method, times, qs = _trajectory(run, method)
    viz = MeshcatVisualizer(robot.model, robot.collision_model, pin.GeometryModel())
    viz.initViewer(viewer=vis, loadModel=False)
    viz.loadViewerModel(rootNodeName=robot.name, collision_color=[0.15, 0.45, 0.8, 1.0])
    viz.displayVisuals(False)
    viz.displayCollisions(True)
    margin = float((run.manifest.get("safety") or {}).get("safety_margin_m", 0.0))
    for ob in run.manifest.get("obstacles") or []:
        centre = np.asarray(ob["center_m"], dtype=float)
        radius = float(ob.get("radius_m", 0.0))
        node = vis["obstacles"][str(ob.get("name", "obstacle"))]
        node["body"].set_object(g.Sphere(max(radius, 0.02)), g.MeshLambertMaterial(color=0x333333))
        node["safety"].set_object(
            g.Sphere(radius + margin),
            g.MeshLambertMaterial(color=0xFF3030, opacity=0.3, transparent=True),
        )
        node.set_transform(pin.SE3(np.eye(3), centre).homogeneous)
    path = np.column_stack([run.waypoints[k] for k in ("x", "y", "z")]).T.astype(np.float32)
    vis["paths"]["desired"].set_object(
        g.Line(g.PointsGeometry(path), g.LineBasicMaterial(color=0x777777, linewidth=3))
    )
    tool = np.array([robot.fk(q).translation for q in qs]).T.astype(np.float32)
    vis["paths"][method].set_object(
        g.Line(g.PointsGeometry(tool), g.LineBasicMaterial(color=0xFF8C00, linewidth=2))
    )
    picks = np.unique(np.linspace(0, len(qs) - 1, min(max_frames, len(qs))).round().astype(int))
    viz.display(qs[0])
    animation = Animation(default_framerate=fps)
    live = viz.viewer
    try:
        for frame, step in enumerate(picks):
            with animation.at_frame(live, int(frame)) as recorder:
                viz.viewer = recorder  # display() writes the placements into the keyframe
                viz.display(qs[step])
    finally:
        viz.viewer = live
    vis.set_animation(animation, play=True, repetitions=_REPETITIONS)
    _set_camera(vis, np.vstack([path.T, tool.T, [robot.fk(q).translation for q in qs[:1]]]))
    return {
        "method": method,
        "frames": len(picks),
        "t_end_s": float(times[picks[-1]]),
        "frame_times_s": [float(times[k]) for k in picks],
    }


def _check_html_out(out: Path, overwrite: bool) -> None:
    """Raise unless the HTML file ``out`` may be written (the run's overwrite rule)."""
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidInputError(f"--html {str(out)!r}: {str(parent)!r} is a file")
            break
    if out.is_dir():
        raise InvalidInputError(f"--html {str(out)!r} is a directory: give a file name")
    if out.exists() and not overwrite:
        raise InvalidInputError(
            f"--html {str(out)!r} already exists; give --overwrite to replace it, or another name"
        )


def view(
    run_dir: str | Path | RunData,
    method: str | None = None,
    html: str | Path | None = None,
    *,
    zmq_url: str | None = None,
    max_frames: int = 500,
    fps: int = 25,
    open_browser: bool = False,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Show a run in meshcat, live or as one self-contained HTML file.

    Args:
        run_dir: The run directory (a tracking run), or the run already read (:func:`load_run`).
        method: The method whose joint trajectory is played (default ``ik-han``, else the
            first method of the run).
        html: Write this HTML file instead of starting a live viewer (written to a temporary
            name, then moved).
        zmq_url: Connect to this running meshcat server (live only); default: start one.
        max_frames: At most this many keyframes (steps evenly spaced).
        fps: Keyframes per second of the animation.
        open_browser: Live only: open the viewer's URL in the browser.
        overwrite: Replace an existing ``html`` file (else refused, like a previous run).

    Returns:
        ``method``, ``frames`` (keyframes), ``t_end_s``, and ``path`` (the HTML) or ``url``
        and ``visualizer`` (the live ``meshcat.Visualizer``; keep the process alive while
        you watch: the server is its subprocess).

    Raises:
        SolverNotInstalledError: meshcat is not installed (the message says what to install).
        InvalidInputError: a missing run directory, an unknown method, or a solve run.
    """
    if html is not None:
        _check_html_out(Path(html), overwrite)
    run = run_dir if isinstance(run_dir, RunData) else load_run(run_dir)
    if run.mode != "track":
        raise InvalidInputError(f"{run.path}: only tracking runs can be played, not {run.mode!r}")
    if max_frames < 2 or fps < 1:
        raise InvalidInputError(f"max_frames must be >= 2 and fps >= 1, got {max_frames}, {fps}")
    meshcat = import_meshcat()
    if html is not None:
        window = RecordingWindow()
        info = _load_scene(meshcat.Visualizer(window=window), run, method, max_frames, fps)
        out = Path(html)
        _check_html_out(out, overwrite)
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(out.name + ".partial")
        try:
            title = f"{run.experiment}: {info['method']}"
            overlay = _overlay(title, info["frame_times_s"], fps)
            partial.write_text(scene_html(window.commands, overlay), encoding="utf-8")
            partial.replace(out)
        finally:
            partial.unlink(missing_ok=True)
        return {**info, "path": out}
    vis = meshcat.Visualizer(zmq_url=zmq_url)
    info = _load_scene(vis, run, method, max_frames, fps)
    if open_browser:
        vis.open()
    return {**info, "url": vis.url(), "visualizer": vis}
