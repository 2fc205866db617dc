"""The motion of a paper case in the report: its animated GIF and its 3-D viewer file.

:func:`media_lines` renders, for one tracking run, into the report's directory

* ``<label>_motion.gif``: :func:`ssrms_compare.report.animation.write_animation`, one panel
  per method (``ik-han``, ``jpi``, ``qp`` when the run has them, else its first three), the
  arm's capsules, the obstacles with their safety spheres, the desired and the taken tool path
  and the time stamp;
* ``<label>_viewer.html``: :func:`ssrms_compare.report.viewer.view` with ``html=``, one
  self-contained file (meshcat's scene and the animation of ``ik-han``'s joint trajectory)
  that opens in any browser without a server;

and returns the Markdown lines that link both (links relative to the report directory).
:func:`media_section` does the same on a :class:`~ssrms_compare.report.document.Document`
(the lines, the ``index.json`` entries, and a skip note when meshcat is not installed) for
the cases of :data:`MEDIA_CASES`.
"""

from __future__ import annotations

import time
from pathlib import Path

from ssrms_compare.errors import SolverNotInstalledError
from ssrms_compare.report.animation import DEFAULT_METHODS, write_animation
from ssrms_compare.report.document import Document
from ssrms_compare.report.tables import case_label
from ssrms_compare.report.viewer import view
from ssrms_compare.rundir.read import RunData

__all__ = [
    "GIF_FRAMES",
    "MEDIA_CASES",
    "VIEWER_METHOD",
    "has_media",
    "media_lines",
    "media_section",
]

#: The experiments whose motion the report shows (the paper's tracking cases).
MEDIA_CASES: tuple[str, ...] = ("free_motion", "static_obstacles", "dynamic_obstacles")
#: Frames of each GIF (steps evenly spaced over the run, first and last included).
GIF_FRAMES = 40
#: The method the HTML viewer plays.
VIEWER_METHOD = "ik-han"


def _size(path: Path) -> str:
    return f"{path.stat().st_size / 1e6:.1f} MB"


def media_lines(
    run: RunData, out_dir: str | Path, label: str | None = None, *, frames: int = GIF_FRAMES
) -> list[str]:
    """Render a tracking run's GIF and HTML viewer into ``out_dir``; Markdown that links them.

    Args:
        run: The run (a tracking run).
        out_dir: The report's directory (the files go there; the links are relative to it).
        label: The run's label in the report (file names); :func:`case_label` by default.
        frames: Frames of the GIF.

    Returns:
        The Markdown lines. Without meshcat the HTML is left out and the lines say why.

    Raises:
        InvalidInputError: not a tracking run (from the renderers).
    """
    label = case_label(run.experiment) if label is None else label
    return _render(run, Path(out_dir), label, frames)[0]


def _render(
    run: RunData, out: Path, label: str, frames: int
) -> tuple[list[str], list[dict[str, object]]]:
    """The files, the Markdown lines and the ``index.json`` items of :func:`media_lines`."""
    lines: list[str] = []
    items: list[dict[str, object]] = []
    start = time.perf_counter()
    gif = write_animation(run, out / f"{label}_motion.gif", frames=frames)
    gif_s = time.perf_counter() - start
    shown = [m for m in DEFAULT_METHODS if m in run.steps] or list(run.steps)[:3]
    caption = (
        f"The motion of `{label}`, one panel per method ({', '.join(shown)}): the arm's link "
        "capsules, the obstacles (grey) with their safety spheres r + xi (red), the desired "
        f"tool path (dark) and the path taken so far (orange); {frames} frames, {_size(gif)}."
    )
    lines += [f"![{caption}]({gif.name})", "", caption, ""]
    items.append(
        {"kind": "animation", "name": gif.stem, "file": gif.name, "caption": caption,
         "frames": frames, "render_s": round(gif_s, 2)}
    )  # fmt: skip
    method = VIEWER_METHOD if VIEWER_METHOD in run.steps else next(iter(run.steps))
    html = out / f"{label}_viewer.html"
    try:
        start = time.perf_counter()
        info = view(run, method=method, html=html)
        html_s = time.perf_counter() - start
    except SolverNotInstalledError as exc:
        lines += [f"*3-D viewer of `{label}`: skipped, {exc}.*", ""]
        return lines, items
    text = (
        f"3-D viewer: [{html.name}]({html.name}) ({_size(html)}, opens in any browser without "
        f"a server): meshcat's scene of the arm, the obstacles and the tool path, playing "
        f"`{info['method']}`'s joint trajectory in {info['frames']} keyframes to "
        f"t = {info['t_end_s']:.1f} s (drag to turn, scroll to zoom; live: `ssrms-compare view "
        f"RUN --method {info['method']}`)."
    )
    lines += [text, ""]
    items.append(
        {"kind": "viewer", "name": html.stem, "file": html.name, "method": info["method"],
         "frames": info["frames"], "render_s": round(html_s, 2)}
    )  # fmt: skip
    return lines, items


def has_media(run: RunData) -> bool:
    """Whether :func:`media_section` renders anything for ``run`` (a run of :data:`MEDIA_CASES`)."""
    return run.mode == "track" and run.experiment in MEDIA_CASES and bool(run.steps)


def media_section(w: Document, run: RunData, label: str, frames: int = GIF_FRAMES) -> None:
    """:func:`media_lines` into the report, for the runs of :data:`MEDIA_CASES` only."""
    if not has_media(run):
        return
    lines, items = _render(run, w.out, label, frames)
    w.add("### Motion", "", *lines)
    w.index.extend(items)
