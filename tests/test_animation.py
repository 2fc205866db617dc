"""The animated GIF of a run: frame count, size bound, motion, bad input (on a tiny run)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from rundir_fixture import write_tiny_run, write_tiny_solve_run

from ssrms_compare import InvalidInputError
from ssrms_compare.report.animation import arm_segments, write_animation

Image = pytest.importorskip(
    "PIL.Image", reason="Pillow is not installed: pip install 'ssrms_compare[gif]'"
)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    return write_tiny_run(tmp_path_factory.mktemp("anim") / "dyn", n_steps=45)


@pytest.mark.slow
def test_gif_has_the_frames_asked_for_under_3_mb_and_the_arm_moves(tiny_run, tmp_path):
    out = write_animation(tiny_run, tmp_path / "dyn.gif", methods=("ik-han", "dls"), frames=40)
    assert out.stat().st_size < 3_000_000
    with Image.open(out) as gif:
        assert gif.n_frames == 40
        gif.seek(0)
        first = np.asarray(gif.convert("L"), dtype=float)
        gif.seek(39)
        last = np.asarray(gif.convert("L"), dtype=float)
    assert first.shape == last.shape and first.shape[1] > first.shape[0]  # two panels side by side
    assert np.mean(np.abs(first - last) > 30) > 0.002  # the arm and the time stamp moved
    assert not list(tmp_path.glob("*.partial*"))


def test_gif_frames_are_the_canvas_pictures_to_palette_rounding(tmp_path):
    """_write_gif's one palette: white stays white, the fills exact, the rest within rounding."""
    from ssrms_compare.report.animation import _write_gif

    rng = np.random.default_rng(0)
    frames = []
    for k in range(12):
        frame = np.full((60, 90, 3), 255, dtype=np.uint8)
        frame[10:30, 5 + 5 * k : 20 + 5 * k] = (31, 119, 180)  # a moving blue block
        frame[40:50, 10:80] = (214, 39, 40)
        frame[52:56, : 6 * (k + 1)] = (255, 165, 0)  # an orange path that grows
        noise = rng.integers(0, 255, size=(4, 90, 3), dtype=np.uint8)  # antialiasing stand-in
        frame[0:4] = noise
        frames.append(frame)
    _write_gif(frames, tmp_path / "f.gif", fps=10)
    with Image.open(tmp_path / "f.gif") as gif:
        assert gif.n_frames == 12 and gif.info["loop"] == 0 and gif.info["duration"] == 100
        for k, frame in enumerate(frames):
            gif.seek(k)
            decoded = np.asarray(gif.convert("RGB"), dtype=int)
            body = frame[4:].astype(int)
            assert np.abs(decoded[4:] - body).max() <= 2, k  # background, fills, path
            assert (decoded[8:] == 255).all(axis=2).sum() == (body[4:] == 255).all(axis=2).sum()
            assert np.abs(decoded[:4] - frame[:4].astype(int)).mean() < 16


def test_capsules_are_the_collision_model_at_q(ssrms):
    q = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    segments = arm_segments(ssrms, q)
    assert len(segments) == len(ssrms.collision_model.geometryObjects)
    # Each segment is its capsule's axis: placement -+ halfLength along the placement's z
    # (Pinocchio's geometry placements, not the animation's code).
    data = ssrms.new_data()
    geometry = pin.GeometryData(ssrms.collision_model)
    pin.framesForwardKinematics(ssrms.model, data, q)
    pin.updateGeometryPlacements(ssrms.model, data, ssrms.collision_model, geometry)
    for k, (start, end, radius) in enumerate(segments):
        placement = geometry.oMg[k]
        capsule = ssrms.collision_model.geometryObjects[k].geometry
        half = capsule.halfLength * placement.rotation[:, 2]
        np.testing.assert_allclose(start, placement.translation - half, atol=1e-12)
        np.testing.assert_allclose(end, placement.translation + half, atol=1e-12)
        assert radius == pytest.approx(capsule.radius, abs=1e-15)
    # The capsules chain from the base to the tool: each starts where the previous one ends,
    # and the last ends at FK's tool point (a distance of exactly 0, to rounding).
    for (_, end, _), (start, _, _) in itertools.pairwise(segments):
        np.testing.assert_allclose(start, end, atol=1e-12)
    tool = ssrms.fk(q).translation
    assert np.linalg.norm(segments[-1][1] - tool) < 1e-12
    assert all(abs(r - 0.11325) < 1e-12 for _, _, r in segments)


def test_bad_input_is_refused_and_nothing_is_written(tiny_run, tmp_path):
    with pytest.raises(InvalidInputError, match=r"no steps of method\(s\) \['nope'\]"):
        write_animation(tiny_run, tmp_path / "a.gif", methods=("nope",))
    solve = write_tiny_solve_run(tmp_path / "solve")
    with pytest.raises(InvalidInputError, match="only tracking runs"):
        write_animation(solve, tmp_path / "b.gif")
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_animation(tmp_path / "missing", tmp_path / "c.gif")
    assert not list(tmp_path.glob("*.gif"))


@pytest.mark.slow
def test_the_report_media_are_written_and_linked_relative(tiny_run, tmp_path):
    """sections_media: the GIF and the HTML in the report directory, linked by file name."""
    import dataclasses
    import importlib.util
    import re

    from ssrms_compare.report.document import Document
    from ssrms_compare.report.sections_media import GIF_FRAMES, media_section
    from ssrms_compare.rundir.read import load_run

    run = load_run(tiny_run)
    w = Document(tmp_path)
    media_section(w, run, "dyn")
    text = "\n".join(w.lines)
    gif = tmp_path / "dyn_motion.gif"
    with Image.open(gif) as image:
        assert image.n_frames == min(GIF_FRAMES, 45) >= 40
    assert gif.stat().st_size < 3_000_000
    links = re.findall(r"\]\(([^)]+)\)", text)
    assert "dyn_motion.gif" in links
    assert {item["file"] for item in w.index} >= {"dyn_motion.gif"}
    if importlib.util.find_spec("meshcat") is None:
        assert "skipped" in text and "dyn_viewer.html" not in links
    else:
        html = tmp_path / "dyn_viewer.html"
        assert "dyn_viewer.html" in links
        # ik-han's trajectory, one keyframe per step of the 45 of the test run.
        assert "`ik-han`" in text and "45 keyframes" in text
        assert html.stat().st_size > 500_000  # the bundled main.min.js is inside
    assert all(not Path(link).is_absolute() and (tmp_path / link).is_file() for link in links)
    # Only the paper's tracking cases get media.
    other = Document(tmp_path / "other")
    manifest = {**run.manifest, "experiment": "panda_generality"}
    media_section(other, dataclasses.replace(run, manifest=manifest), "p")
    assert other.lines == [] and not (tmp_path / "other").exists()


@pytest.mark.parametrize("view", [(25.0, 35.0), (0.0, 0.0), (60.0, -120.0), (-20.0, 200.0)])
def test_the_gif_view_is_matplotlibs_orthographic_3d_view(view):
    """view_basis against mplot3d's own projection (ortho, equal box): the same picture up to
    a scale and a shift; the third row (toward the viewer) is fixed by the first two."""
    from matplotlib.figure import Figure

    from ssrms_compare.report.animation import view_basis

    basis = view_basis(*view)
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(np.cross(basis[0], basis[1]), basis[2], atol=1e-15)
    ax = Figure().add_subplot(projection="3d", proj_type="ortho")
    ax.set_xlim(-1, 1), ax.set_ylim(-1, 1), ax.set_zlim(-1, 1)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=view[0], azim=view[1])
    from mpl_toolkits.mplot3d import proj3d

    points = np.random.default_rng(2).uniform(-1, 1, size=(50, 3))
    x, y, _ = proj3d.proj_transform(*points.T, ax.get_proj())
    ours = points @ basis[:2].T
    for k, theirs in enumerate((x, y)):  # theirs = scale * ours + shift, scale > 0
        design = np.column_stack([ours[:, k], np.ones(len(points))])
        (scale, _), residual, *_ = np.linalg.lstsq(design, theirs, rcond=None)
        assert scale > 0 and residual[0] < 1e-20


def test_the_report_takes_the_gif_frames_it_is_given(tiny_run, tmp_path):
    """reproduce --quick asks for fewer frames: the GIF has them and its caption says so; a
    count below 2 is refused before anything is written."""
    from ssrms_compare import InvalidInputError
    from ssrms_compare.report import write_report
    from ssrms_compare.report.document import Document
    from ssrms_compare.report.sections_media import media_section
    from ssrms_compare.rundir.read import load_run

    w = Document(tmp_path)
    media_section(w, load_run(tiny_run), "dyn", 7)
    with Image.open(tmp_path / "dyn_motion.gif") as image:
        assert image.n_frames == 7
    assert "; 7 frames," in "\n".join(w.lines)
    for bad in (1, 2.5, True):
        with pytest.raises(InvalidInputError, match="gif_frames must be an integer >= 2"):
            write_report([tiny_run], tmp_path / "report", gif_frames=bad)
    assert not (tmp_path / "report").exists()
