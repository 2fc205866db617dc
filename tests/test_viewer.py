"""The meshcat viewer: the self-contained HTML (geometry, obstacles, animation frames), live."""

from __future__ import annotations

import base64
import importlib
import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from rundir_fixture import write_tiny_run

from ssrms_compare import InvalidInputError, SolverNotInstalledError

REPO = Path(__file__).resolve().parents[1]
meshcat = pytest.importorskip(
    "meshcat", reason="meshcat is not installed: pip install 'ssrms_compare[viewer]'"
)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    return write_tiny_run(tmp_path_factory.mktemp("viewer") / "dyn", n_steps=30)


def _commands(html: str) -> list[dict]:
    import umsgpack

    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


def _check_scene(commands: list[dict], ssrms, run_dir: Path, frames: int) -> None:
    objects = {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1
    clips = {a["path"]: a["clip"] for a in animations[0]["animations"]}
    steps = np.genfromtxt(run_dir / "steps" / "ik-han.csv", delimiter=",", names=True)
    q_last = np.array([steps[f"q{i}"][-1] for i in range(1, 8)])
    data = ssrms.new_data()
    geometry_data = pin.GeometryData(ssrms.collision_model)
    pin.forwardKinematics(ssrms.model, data, q_last)
    pin.updateGeometryPlacements(ssrms.model, data, ssrms.collision_model, geometry_data)
    for k, obj in enumerate(ssrms.collision_model.geometryObjects):
        path = f"/meshcat/{ssrms.name}/collisions/{obj.name}"
        # The capsule's mesh spans 2 (halfLength + radius) along its axis (local z).
        attributes = objects[path]["geometries"][0]["data"]["attributes"]
        packed = attributes["position"]["array"]  # a msgpack extension: Float32Array
        vertices = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
        extent = vertices[:, 2].max() - vertices[:, 2].min()
        expected = 2.0 * (obj.geometry.halfLength + obj.geometry.radius)
        assert extent == pytest.approx(expected, abs=1e-5)
        tracks = {t["name"]: t["keys"] for t in clips[path]["tracks"]}
        assert len(tracks[".position"]) == len(tracks[".quaternion"]) == frames
        # The last keyframe is the capsule's placement at the method's last configuration.
        last = np.array(tracks[".position"][-1]["value"])
        assert np.allclose(last, geometry_data.oMg[k].translation, atol=1e-9)
    manifest = json.loads((run_dir / "manifest.json").read_text())
    for ob in manifest["obstacles"]:
        assert f"/meshcat/obstacles/{ob['name']}/safety" in objects
    assert "/meshcat/paths/desired" in objects


def test_html_carries_the_geometry_and_every_frame(tiny_run, tmp_path, ssrms):
    from ssrms_compare.report.viewer import view

    info = view(tiny_run, html=tmp_path / "scene.html")
    assert info["frames"] == 30 and info["method"] == "ik-han"
    html = (tmp_path / "scene.html").read_text()
    assert "new MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert "<script src=" not in html  # nothing fetched from a server
    _check_scene(_commands(html), ssrms, tiny_run, 30)
    info = view(tiny_run, html=tmp_path / "few.html", max_frames=7)
    assert info["frames"] == 7


def test_bad_input_and_a_missing_meshcat(tiny_run, tmp_path, monkeypatch):
    from ssrms_compare.report.viewer import view

    with pytest.raises(InvalidInputError, match="no steps of method 'nope'"):
        view(tiny_run, method="nope", html=tmp_path / "a.html")
    with pytest.raises(InvalidInputError, match="does not exist"):
        view(tmp_path / "missing", html=tmp_path / "b.html")
    real = importlib.import_module

    def no_meshcat(name, *args, **kwargs):
        if name.startswith("meshcat"):
            raise ImportError(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(importlib, "import_module", no_meshcat)
    with pytest.raises(SolverNotInstalledError, match=r"pip install 'ssrms_compare\[viewer\]'"):
        view(tiny_run, html=tmp_path / "c.html")
    assert not list(tmp_path.glob("*.html*"))


LIVE = textwrap.dedent(
    """
    import json, sys
    import meshcat
    from ssrms_compare.report.viewer import view
    vis = meshcat.Visualizer()  # meshcat's server as a subprocess (ZMQ)
    info = view(sys.argv[1], zmq_url=vis.window.zmq_url)
    scene = vis.static_html()  # the server's own static export of what it received
    open(sys.argv[2], "w").write(scene)
    print(json.dumps({"frames": info["frames"], "url": info["url"]}))
    """
)


@pytest.mark.slow
def test_live_viewer_starts_and_the_server_receives_the_model(tiny_run, tmp_path, ssrms):
    out = tmp_path / "server_scene.html"
    try:
        done = subprocess.run(
            [sys.executable, "-c", LIVE, str(tiny_run), str(out)],
            capture_output=True, text=True, timeout=90, cwd=REPO,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        pytest.skip("the meshcat server did not answer within 90 s on this machine")
    if done.returncode != 0 and "Address already in use" in done.stderr:
        pytest.skip("the meshcat server could not bind a port on this machine")
    assert done.returncode == 0, done.stderr[-2000:]
    info = json.loads(done.stdout.strip().splitlines()[-1])
    assert info["frames"] == 30 and info["url"].startswith("http")
    # meshcat's static_html() of the live server carries the scene and the animation.
    html = out.read_text()
    commands = [c for c in _commands(html) if c["type"] != "delete"]
    _check_scene(commands, ssrms, tiny_run, 30)


def test_cli_view_writes_the_html_and_refuses_bad_input_in_one_line(tiny_run, tmp_path, capsys):
    from ssrms_compare.cli import main

    out = tmp_path / "cli.html"
    assert main(["view", str(tiny_run), "--html", str(out)]) == 0
    assert "30 frames" in capsys.readouterr().out
    assert len([c for c in _commands(out.read_text()) if c["type"] == "set_animation"]) == 1
    for argv, text in (
        (["view", str(tmp_path / "missing"), "--html", str(out)], "run directory not found"),
        (
            ["view", str(tiny_run), "--method", "nope", "--html", str(out), "--overwrite"],
            "no steps of method",
        ),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and text in err


def test_html_labels_the_method_and_the_time_of_the_frame_shown(tiny_run, tmp_path):
    """The label's script, run by node with a stand-in viewer at keyframe 3 (fps 25)."""
    import re
    import shutil
    import subprocess

    from ssrms_compare.report.viewer import view

    info = view(tiny_run, html=tmp_path / "scene.html", max_frames=7, fps=25)
    html = (tmp_path / "scene.html").read_text()
    assert 'id="ssrms-label"' in html
    script = re.findall(r"<script>\n(.*?)</script>", html, flags=re.S)[-1]
    assert "ssrmsTimes" in script
    if shutil.which("node") is None:
        pytest.skip("node is not installed: the label's script is not run")
    stand_in = (
        "var label = {textContent: ''};\n"
        "var document = {getElementById: () => label};\n"
        "var viewer = {animator: {actions: [{time: 3 / 25 + 0.001}]}};\n"
        "var setInterval = () => 0;\n"
    )
    done = subprocess.run(
        ["node", "-e", stand_in + script + "\nconsole.log(label.textContent);"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    experiment = json.loads((tiny_run / "manifest.json").read_text())["experiment"]
    expected = f"{experiment}: {info['method']}\nt = {info['frame_times_s'][3]:.1f} s"
    assert done.stdout.rstrip("\n") == expected
