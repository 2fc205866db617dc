"""Experiment configs: the shipped files, and one clear line for every kind of bad input."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from ssrms_compare import ConfigError, pose_from_paper
from ssrms_compare.experiment import load_config
from ssrms_compare.experiment.schema import CircleConfig, HoldConfig, LineConfig, config_to_dict
from ssrms_compare.model.paper import THETA_INI

REPO = Path(__file__).resolve().parents[1]
EXPERIMENTS = REPO / "ssrms_compare" / "experiments"
PAPER_CASES = ("free_motion", "dynamic_obstacles", "static_obstacles")


# ---------------------------------------------------------------------- shipped configs
def test_free_motion_config():
    config = load_config(EXPERIMENTS / "free_motion.toml")
    assert (config.name, config.robot, config.mode, config.methods) == (
        "free_motion",
        "ssrms",
        "track",
        "all",
    )
    assert config.check_reachability
    assert config.trajectory.dt_s == 0.1 and config.trajectory.n_steps == 1000
    line, hold = config.trajectory.segments
    assert isinstance(line, LineConfig) and line.end_s == 35.0
    assert isinstance(hold, HoldConfig) and hold.end_s == 100.0
    # The paper's start: theta_ini itself (the start pose is FK(theta_ini), 0.9 mm from x_ini).
    assert config.start.q0 == THETA_INI and config.start.pose is None
    # The printed quaternions are normalised: the same rotation, norm 1 to rounding.
    for printed, stored in (([0.625, 0.255, -3.422, 0.0, 0.5299, -0.848, 0.0], line.to),):
        assert np.linalg.norm(stored[3:]) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(stored[:3], printed[:3], rtol=0, atol=0)
        np.testing.assert_allclose(
            pose_from_paper(stored).rotation,
            pose_from_paper(printed, normalize=True).rotation,
            atol=1e-15,
        )
    assert config.obstacles == ()
    # Section V's 15 x 15, decided on Figs. 14c-d and 15 (docs/ik_han.md section 5); the
    # paper's counts (5 particles x 10 generations) are free_motion_swarm5x10_variant.toml.
    assert config.method_options["ik-han"].values() == {
        "tasks": ("X1", "X3", "X4"),
        "particles": 15,
        "iterations": 14,
    }
    options = config.options_for("ik-han")  # the typed options, [safety] filled in
    assert (options.particles, options.iterations, options.inertia) == (15, 14, 0.79)
    assert options.safety_margin_m == config.safety.safety_margin_m
    variant = load_config(EXPERIMENTS / "free_motion_swarm5x10_variant.toml")
    swarm = variant.options_for("ik-han")
    assert (swarm.particles, swarm.iterations) == (5, 9)
    assert variant.trajectory == config.trajectory


def test_dynamic_obstacles_config():
    config = load_config(EXPERIMENTS / "dynamic_obstacles.toml")
    assert config.trajectory.n_steps == 2000
    line, circle = config.trajectory.segments
    assert isinstance(line, LineConfig) and line.to is None and line.end_s == 24.9
    assert isinstance(circle, CircleConfig)
    assert (circle.center_m, circle.cos_axis_m, circle.sin_axis_m) == (
        (0.826, 0.0, -2.7398),
        (-0.176, 0.0, -0.0176),
        (0.0, -0.1769, 0.0),
    )
    assert circle.angular_rate_rad_s == 0.0088
    np.testing.assert_allclose(
        circle.normal, np.array([-0.0995, 0, -0.995]) / np.hypot(0.0995, 0.995), atol=1e-15
    )
    assert [(ob.name, ob.center_m, ob.radius_m) for ob in config.obstacles] == [
        ("b1", (-1.2297, 0.1267, -1.205), 0.0),
        ("b2", (-1.5297, 0.1067, -1.505), 0.0),
    ]
    assert config.safety.collision_distance_m == pytest.approx(0.2265 / 2, abs=1e-15)
    assert config.safety.safety_margin_m == 0.05
    assert config.options_for("ik-han").tasks == ("X1", "X2", "X3", "X4")


def test_solve_and_panda_configs():
    full = load_config(EXPERIMENTS / "random_poses.toml")
    quick = load_config(EXPERIMENTS / "quick/random_poses.toml")
    for config in (full, quick):
        assert config.mode == "solve" and config.start is None and config.trajectory is None
        assert config.poses.q_seed == THETA_INI
        assert config.poses.position_tolerance_m == 1e-6
        assert config.poses.rotation_tolerance_rad == 1e-6
    assert (full.poses.count, quick.poses.count) == (10000, 30)
    panda = load_config(EXPERIMENTS / "panda_generality.toml")
    assert panda.robot == "panda" and panda.methods == "all"
    assert panda.trajectory.n_steps == 200


@pytest.mark.parametrize(
    "name", ["free_motion", "static_obstacles", "dynamic_obstacles", "panda_generality"]
)
def test_quick_configs_differ_from_the_full_ones_only_in_dt(name):
    full = load_config(EXPERIMENTS / f"{name}.toml")
    quick = load_config(EXPERIMENTS / "quick" / f"{name}.toml")
    assert quick.name == full.name  # reproduce --quick reports them under the case's name
    assert quick.trajectory.dt_s > full.trajectory.dt_s
    assert quick.trajectory.duration_s == full.trajectory.duration_s
    assert quick.description.startswith(full.description)
    same = dataclasses.replace(
        quick,
        trajectory=dataclasses.replace(quick.trajectory, dt_s=full.trajectory.dt_s),
        description=full.description,
        path=full.path,
    )
    assert same == full


@pytest.mark.parametrize(
    ("path", "count"), [("quick/random_poses.toml", 30), ("random_poses_500.toml", 500)]
)
def test_smaller_random_poses_are_the_first_of_the_full_run(ssrms, path, count):
    from ssrms_compare.experiment.trajectories import random_configurations

    full = load_config(EXPERIMENTS / "random_poses.toml")
    small = load_config(EXPERIMENTS / path)
    assert (
        dataclasses.replace(
            small, poses=full.poses, description=full.description, path=full.path, name=full.name
        )
        == full
    )
    assert small.poses == dataclasses.replace(full.poses, count=count)
    first = random_configurations(ssrms, count, np.random.default_rng(small.seed))
    every = random_configurations(ssrms, 10000, np.random.default_rng(full.seed))
    np.testing.assert_array_equal(first, every[:count])


def test_every_shipped_config_loads():
    paths = sorted(EXPERIMENTS.glob("*.toml")) + sorted(EXPERIMENTS.glob("quick/*.toml"))
    cases = {*PAPER_CASES, "random_poses", "panda_generality"}
    assert {p.stem for p in paths if p.parent == EXPERIMENTS} >= cases
    assert {p.stem for p in paths if p.parent.name == "quick"} == cases
    for path in paths:
        config = load_config(path)
        assert config.description, path
        json.dumps(config_to_dict(config))  # the manifest's "config" is plain JSON


# ---------------------------------------------------------------------- bad input
MINIMAL = """
[experiment]
methods = ["dls"]

[start]
q0 = [0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2]

[trajectory]
dt_s = 0.1

[[trajectory.segments]]
kind = "hold"
end_s = 1.0
"""


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def error_of(tmp_path, text) -> str:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: "), message
    return message


def test_minimal_config_and_its_defaults(tmp_path):
    config = load_config(write(tmp_path, MINIMAL, "my_case.toml"))
    assert config.name == "my_case"
    assert config.methods == ("dls",)
    assert config.seed == 0 and config.check_reachability  # on by default (issue 12)
    assert config.safety.collision_distance_m == pytest.approx(0.11325)
    assert config.start.wrap_to_pi


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (("dt_s = 0.1", "dt_s = 0.1\ndtt = 3"), r"unknown key 'trajectory\.dtt' \(valid keys"),
        (
            ("dt_s = 0.1", "dtt = 0.1"),
            r"key 'trajectory\.dt_s' is missing \(found unknown key 'trajectory\.dtt': a typo\?\)",
        ),
        (("[experiment]", "[experiment]\nrobt = 1"), r"unknown key 'experiment\.robt'"),
        (("[experiment]", "[extra]\n[experiment]"), r"unknown key 'extra'"),
        (
            ('kind = "hold"', 'kind = "hold"\nto = 3'),
            r"unknown key 'trajectory\.segments\[0\]\.to'",
        ),
        (
            ("dt_s = 0.1", 'dt_s = "fast"'),
            r"key 'trajectory\.dt_s' must be a number > 0 \[s\], got \"fast\"",
        ),
        (
            ("dt_s = 0.1", "dt_s = -0.1"),
            r"key 'trajectory\.dt_s' must be a number > 0 \[s\], got -0\.1",
        ),
        (("dt_s = 0.1", "dt_s = true"), r"key 'trajectory\.dt_s' must be a number .* got true"),
        (
            ('methods = ["dls"]', 'methods = ["dls", "foo"]'),
            r"key 'experiment\.methods': unknown method 'foo'; known methods: .*dls",
        ),
        (
            ('methods = ["dls"]', 'methods = "some"'),
            r"key 'experiment\.methods' must be \"all\" or a non-empty list",
        ),
        (
            ('methods = ["dls"]', 'methods = ["dls"]\nseed = -1'),
            r"key 'experiment\.seed' must be an integer >= 0, got -1",
        ),
        (
            ('methods = ["dls"]', 'methods = ["dls"]\nmode = "walk"'),
            r"key 'experiment\.mode' must be one of track, solve, got \"walk\"",
        ),
        (
            ('methods = ["dls"]', 'methods = ["dls"]\nrobot = "ur5"'),
            r"key 'experiment\.robot' must be one of ssrms, ssrms-table1, panda, got \"ur5\"",
        ),
        (
            ("end_s = 1.0", "end_s = 1.05"),
            r"key 'trajectory\.segments\[0\]\.end_s' must be a multiple of dt_s",
        ),
        (
            ('kind = "hold"', 'kind = "spiral"'),
            r"key 'trajectory\.segments\[0\]\.kind' must be one of line, hold, circle, "
            r"got \"spiral\"",
        ),
        (
            ("q0 = [0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2]", "q0 = [0.3, 1.0]"),
            r"key 'start\.q0' must be a list of 7 numbers \[rad\], got \[0\.3, 1\.0\]",
        ),
        (
            (
                "q0 = [0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2]",
                "pose = [0, 0, 0, 1.1, 0, 0, 0]\nq0 = [0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2]",
            ),
            r"key 'start\.pose' must be a pose .* got \[0, 0, 0, 1\.1, 0, 0, 0\] \(.*norm 1\.1",
        ),
        (
            ("q0 = [0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2]", "pose = [0, 0, 0, 1, 0, 0, 0]"),
            r"key 'start\.q_ref' has 'pose' but neither 'q0' nor 'q_ref'",
        ),
        (
            ("q0 = [0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2]", "wrap_to_pi = false"),
            r"key 'start' needs 'q0', or 'pose' and 'q_ref'",
        ),
        (
            ("[trajectory]", "[poses]\ncount = 3\n[trajectory]"),
            r"key 'poses' is not used in track mode",
        ),
        (
            ("[start]", "[options.dls]\ndampng = 1e-3\n[start]"),
            r"key 'options\.dls': dls: unknown option\(s\) \['dampng'\]; valid options",
        ),
        (
            ("[start]", "[options.dls]\nmax_iterations = 'ten'\n[start]"),
            r"key 'options\.dls\.max_iterations' must be an integer, got \"ten\"$",
        ),
        (
            ("[start]", "[options.dls]\nstep_size = 3.0\n[start]"),
            r"key 'options\.dls\.step_size' must be a finite number in \(0, 1\], got 3\.0$",
        ),
        (
            ("[start]", "[options.dls]\ndamping = nan\n[start]"),
            r"key 'options\.dls\.damping' must be a finite number >= 0, got nan$",
        ),
        (
            ("[start]", "[options.jpi]\nkp_per_s = inf\n[start]"),
            r"key 'options\.jpi\.kp_per_s' must be a finite number > 0 \[1/s\], got inf$",
        ),
        (
            ("[start]", "[options.ik-han]\nweights = [0.1, 0.2, nan, 0.3]\n[start]"),
            r"key 'options\.ik-han\.weights' must be a list of 4 finite numbers >= 0, got "
            r"\[0\.1, 0\.2, nan, 0\.3\]$",
        ),
        (
            ("[start]", "[options.ik-han]\ntasks = ['X1', 'X5']\n[start]"),
            r"key 'options\.ik-han\.tasks' must be a list, each one of \['X1', 'X2', 'X3', "
            r"'X4'\], got \[\"X1\", \"X5\"\]$",
        ),
        (
            ("[start]", "[options.qp]\nsafety_margin_m = 0.5\n[start]"),
            r"key 'options\.qp': qp: need safety_margin_m < influence_distance_m, got 0\.5 and "
            r"0\.3 \[m\]$",
        ),
        (
            ("[start]", "[options.nope]\nx = 1\n[start]"),
            r"key 'options\.nope': unknown method 'nope'",
        ),
        (
            ("[start]", "[[obstacles]]\ncenter_m = [0, 0, 0]\nradius_m = -1.0\n[start]"),
            r"key 'obstacles\[0\]\.radius_m' must be a number >= 0 \[m\], got -1\.0",
        ),
        (
            ("[start]", "[[obstacles]]\ncenter_m = [0, 0]\nradius_m = 1.0\n[start]"),
            r"key 'obstacles\[0\]\.center_m' must be a list of 3 numbers \[m\], got \[0, 0\]",
        ),
        (
            (
                "[start]",
                '[[obstacles]]\nname = "a"\ncenter_m = [0, 0, 0]\nradius_m = 1.0\n'
                '[[obstacles]]\nname = "a"\ncenter_m = [1, 0, 0]\nradius_m = 1.0\n[start]',
            ),
            r"key 'obstacles\[1\]\.name' must be unique, got \"a\"",
        ),
        (
            ("[start]", "[safety]\nsafety_margin_m = 'x'\n[start]"),
            r"key 'safety\.safety_margin_m' must be a number >= 0 \[m\], got \"x\"",
        ),
        (
            ('[[trajectory.segments]]\nkind = "hold"\nend_s = 1.0\n', "segments = []\n"),
            r"key 'trajectory\.segments' must be a non-empty array of tables",
        ),
    ],
)
def test_bad_input_is_one_line_naming_file_key_and_value(tmp_path, edit, expected):
    old, new = edit
    assert old in MINIMAL
    message = error_of(tmp_path, MINIMAL.replace(old, new, 1))
    assert re.search(expected, message), message


def test_malformed_toml_names_the_line(tmp_path):
    message = error_of(tmp_path, MINIMAL.replace("dt_s = 0.1", "dt_s = = 0.1"))
    assert "malformed TOML" in message and "line 9" in message


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match=r"nothere\.toml: config file not found"):
        load_config(tmp_path / "nothere.toml")


def test_segment_checks(tmp_path):
    two_segments = MINIMAL + '\n[[trajectory.segments]]\nkind = "hold"\nend_s = 0.5\n'
    message = error_of(tmp_path, two_segments)
    assert "key 'trajectory.segments[1].end_s' must be later than the previous" in message
    line_without_to = MINIMAL.replace('kind = "hold"', 'kind = "line"')
    message = error_of(tmp_path, line_without_to)
    assert "key 'trajectory.segments[0].to' is missing" in message
    circle = MINIMAL.replace(
        'kind = "hold"',
        'kind = "circle"\ncenter_m = [0, 0, 0]\ncos_axis_m = [1, 0, 0]\nsin_axis_m = [0, 1, 0]\n'
        "angular_rate_rad_s = 0.1\nnormal = [0, 0, 1]\norientation = [1, 0, 0, 0]",
    )
    assert "has both 'normal' and 'orientation'" in error_of(tmp_path, circle)


# ---------------------------------------------------------------------- issue 12: sizes, reach
EXPERIMENTS = Path(__file__).resolve().parents[1] / "ssrms_compare" / "experiments"


@pytest.mark.parametrize(
    ("old", "new", "fragment"),
    [
        ("dt_s = 0.1", "dt_s = 1e-9", "key 'trajectory.dt_s' gives 1e+09 waypoints"),
        ("dt_s = 0.1", "dt_s = 5e-7", "key 'trajectory.dt_s' gives 2e+06 waypoints"),
        ("dt_s = 0.1", "dt_s = 5e-324", "key 'trajectory.dt_s' gives infinitely many waypoints"),
        ("end_s = 1.0", "end_s = 1e300", "key 'trajectory.segments[0].end_s' must be a number"),
    ],
)
def test_sizes_beyond_the_bound_are_one_line(tmp_path, old, new, fragment):
    message = error_of(tmp_path, MINIMAL.replace(old, new))
    assert fragment in message
    if "waypoints" in fragment:
        assert "more than the 1,000,000 allowed" in message


def test_the_bound_itself_passes_and_count_is_bounded_too(tmp_path):
    """1e6 waypoints exactly load (what the bound says); 1e6 + 1 poses do not."""
    config = load_config(write(tmp_path, MINIMAL.replace("end_s = 1.0", "end_s = 100000.0")))
    assert config.trajectory.n_steps == 1_000_000
    text = (EXPERIMENTS / "quick" / "random_poses.toml").read_text()
    message = error_of(tmp_path, text.replace("count = 30", "count = 1000000001"))
    assert "key 'poses.count' gives 1e+09 poses, more than the 1,000,000 allowed" in message


def test_large_runs_warn_and_runs_beyond_memory_are_refused(tmp_path, monkeypatch):
    from ssrms_compare.experiment import plan_experiment, sizes

    path = write(tmp_path, MINIMAL)  # 10 waypoints, one method
    monkeypatch.setattr(sizes, "LARGE_WAYPOINTS", 9)
    (warning,) = plan_experiment(path).warnings
    assert warning.startswith("a large run: 10 waypoints x 1 method(s)")
    monkeypatch.setattr(sizes, "available_bytes", lambda: 10 * 4_000 - 1)
    with pytest.raises(ConfigError, match=r"key 'trajectory.dt_s' gives 10 waypoints for 1 "):
        plan_experiment(path)
    monkeypatch.setattr(sizes, "available_bytes", lambda: 10 * 4_000)
    assert plan_experiment(path).n_steps == 10


def test_unreachable_waypoints_are_refused_on_every_robot(tmp_path):
    """On by default: 50 m on the SSRMS (smoke), 40.7 m on the Panda (reach bound)."""
    from ssrms_compare.experiment import plan_experiment

    smoke = (EXPERIMENTS / "smoke.toml").read_text()
    far = re.sub(r"^to = .*$", "to = [50, 50, 50, 0.0, 0.5299, -0.848, 0.0]", smoke, flags=re.M)
    with pytest.raises(ConfigError, match=r"segments\[0\]': waypoint \d+ .* is unreachable"):
        plan_experiment(write(tmp_path, far))
    panda = (EXPERIMENTS / "quick" / "panda_generality.toml").read_text()
    far = panda.replace("center_m = [0.407", "center_m = [40.7")
    with pytest.raises(ConfigError, match=r"beyond the arm's reach of 1\.09 m"):
        plan_experiment(write(tmp_path, far))
    off = far.replace("seed = 0", "seed = 0\ncheck_reachability = false")
    assert plan_experiment(write(tmp_path, off), methods=["dls"]).n_steps == 40


def test_values_are_bounded(tmp_path):
    circle = MINIMAL.replace(
        'kind = "hold"\nend_s = 1.0',
        'kind = "circle"\nend_s = 1.0\ncenter_m = [0.5, 0, 1.0]\ncos_axis_m = [0.1, 0, 0]\n'
        "sin_axis_m = [0, 0.1, 0]\nangular_rate_rad_s = 1e308",
    )
    assert (
        "key 'trajectory.segments[0].angular_rate_rad_s' must be a number [rad/s], got 1e+308"
        " (magnitude above 1e+06)" in error_of(tmp_path, circle)
    )
    huge = circle.replace("angular_rate_rad_s = 1e308", "angular_rate_rad_s = 1.0").replace(
        "center_m = [0.5, 0, 1.0]", "center_m = [0.5, 0, 1e7]"
    )
    assert "center_m' must be a list of 3 numbers [m]" in error_of(tmp_path, huge)


def test_dynamic_radius_variant_differs_only_in_the_radius():
    """The variant closest to the paper's 182 X2 steps (docs/ik_han.md section 5)."""
    base = load_config(EXPERIMENTS / "dynamic_obstacles.toml")
    variant = load_config(EXPERIMENTS / "dynamic_obstacles_radius015_variant.toml")
    assert [ob.radius_m for ob in variant.obstacles] == [0.15, 0.15]
    assert [ob.center_m for ob in variant.obstacles] == [ob.center_m for ob in base.obstacles]
    assert variant.trajectory == base.trajectory
    assert variant.options_for("ik-han") == base.options_for("ik-han")
