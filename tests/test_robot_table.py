"""SSRMS-type arms from a ``[robot]`` parameter table (issue 21): parsing, the generated URDF,
the run directory keeps it, and the table route gives the URDF route's solutions."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ssrms_compare import ConfigError, load_urdf
from ssrms_compare.experiment.parsing import parse_config
from ssrms_compare.experiment.robot_table import (
    RUN_URDF,
    URDF_PREFIX,
    parse_robot_table,
    robot_key,
    run_robot,
)
from ssrms_compare.ik_han.queries import all_branch_solutions
from ssrms_compare.model.dh import BASE_ROTATION, SSRMS_PARAMS_M

sys.path.insert(0, str(Path(__file__).parent))
from ssrms_arms import ArmSpec, random_arm, write_arm

REPO = Path(__file__).resolve().parents[1]


def _wrapped(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def test_defaults_are_the_paper_frame_arm_and_a_key_changes_one_parameter():
    spec = parse_robot_table({"name": "mine", "c1": 0.3}, "f.toml")
    robot = load_urdf(robot_key("mine", spec)[len(URDF_PREFIX) :], tool_frame="tool")
    assert robot.ssrms is not None
    c = {f"c{i}": robot.ssrms.c(i) for i in range(9)}
    expected = {**SSRMS_PARAMS_M, "c1": 0.3}
    assert c == pytest.approx(expected, abs=1e-12)
    np.testing.assert_allclose(robot.ssrms.base_rotation, BASE_ROTATION, atol=1e-12)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"c3": 0.0}, "key 'robot.c3' (a boom) must be > 0"),
        ({"name": "ssrms"}, "key 'robot.name' must be a new name"),
        ({"c9": 1.0}, "unknown key 'robot.c9'"),
        ({"home": "up"}, "key 'robot.home' must be"),
        ({"base_rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, "det -1"),
        ({"c2": "x"}, "key 'robot.c2' must be a finite number"),
        (
            {
                "dh": [
                    [0, -90, 0.2, 0],
                    [0, 90, 0.2, 0],
                    [0, -90, 0.2, 0],
                    [1.5, 10, 0.2, 0],
                    [1.5, 0, 0.2, 0],
                    [0, -90, 0.2, 0],
                    [0, 90, 0.2, 0],
                ]
            },
            "row 4: twist 10 deg, Table 1's layout needs 0 deg",
        ),
        ({"dh": [[0, -90, 0, 0]] * 7, "c1": 0.2}, "cannot be given with 'robot.dh'"),
    ],
)
def test_bad_tables_are_one_line_errors(table, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_robot_table(table, "f.toml")


def _dh_rows(spec: ArmSpec) -> list[list[float]]:
    return [
        [row.a_m, math.degrees(row.alpha_rad), row.d_m, math.degrees(row.theta_home_rad)]
        for row in spec.table
    ]


def test_table_route_and_urdf_route_give_identical_solutions(tmp_path):
    """The same arm as a [robot] D-H table and as a URDF in other conventions: branch by branch
    the closed form gives the same joint angles (to rounding) at the same elbow orientation."""
    for k in range(5):
        rng = np.random.default_rng(40 + k)
        arm = random_arm(rng, reversed_joints=False)
        base = np.eye(4)
        base[:3, :3] = arm.base[:3, :3]  # the table route places frame 0 at the world origin
        arm = ArmSpec(arm.table, base, np.eye(4), arm.signs)
        table = parse_robot_table(
            {"name": "arm", "dh": _dh_rows(arm), "base_rotation": base[:3, :3].tolist()}, "t"
        )
        by_table = load_urdf(robot_key("arm", table)[len(URDF_PREFIX) :], tool_frame="tool")
        by_urdf = load_urdf(write_arm(tmp_path / f"a{k}.urdf", arm, rng), tool_frame="tool")
        assert by_table.ssrms is not None and by_urdf.ssrms is not None
        for _ in range(30):
            q = by_urdf.random_q(rng)
            target = by_urdf.fk(q)
            assert np.abs(by_table.fk(q).homogeneous - target.homogeneous).max() < 1e-12
            e_o = by_urdf.elbow_orientation(q)
            np.testing.assert_allclose(by_table.elbow_orientation(q), e_o, atol=1e-12)
            pairs = zip(
                all_branch_solutions(by_table, target, e_o),
                all_branch_solutions(by_urdf, target, e_o),
                strict=True,
            )
            for (qa, sa), (qb, sb) in pairs:
                assert sa == sb
                if qa is not None:
                    assert np.abs(_wrapped(qa - qb)).max() < 1e-10


CONFIG = """
[robot]
name = "short-offsets"
c1 = 0.1
c7 = 0.1

[experiment]
mode = "solve"
methods = ["ik-han", "dls"]

[poses]
count = 4
q_seed = [0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45]
"""


def test_a_config_with_a_robot_table_runs_and_keeps_its_arm(tmp_path):
    from ssrms_compare import run_experiment
    from ssrms_compare.experiment.parsing import read_toml

    path = tmp_path / "mine.toml"
    path.write_text(CONFIG)
    config = parse_config(read_toml(path, "config file"), str(path), "mine")
    assert config.robot == "short-offsets" and config.robot_table is not None
    out = run_experiment(config, tmp_path / "run")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["robot"] == "short-offsets"
    assert (out / RUN_URDF).read_text() == config.robot_table.urdf()
    kept = run_robot(out)
    assert kept is not None and kept.name == "short-offsets"
    assert kept.ssrms is not None and kept.ssrms.c(1) == pytest.approx(0.1, abs=1e-12)
    summary = (out / "summary.csv").read_text().splitlines()
    assert summary[1].startswith("ik-han,4,1.0")


def test_config_robot_must_name_the_table():
    data = {"robot": {"name": "a"}, "experiment": {"robot": "ssrms", "mode": "solve"}}
    with pytest.raises(ConfigError, match="key 'experiment.robot' must be the \\[robot\\] table"):
        parse_config(data, "f.toml", "f")


def test_cli_arm_check_exit_codes(tmp_path):
    ok = subprocess.run(
        [sys.executable, "-m", "ssrms_compare.cli", "arm", str(REPO / "robots" / "ssrms.urdf")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert ok.returncode == 0 and "SSRMS-type" in ok.stdout
    rng = np.random.default_rng(3)
    bad = write_arm(tmp_path / "bad.urdf", random_arm(rng), rng, tilt=(4, 12.0))
    result = subprocess.run(
        [sys.executable, "-m", "ssrms_compare.cli", "arm", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2
    assert "joints 3 and 4 are not parallel: 12°" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    ik = subprocess.run(
        [
            sys.executable,
            "-m",
            "ssrms_compare.cli",
            "ik",
            "--urdf",
            str(bad),
            "--method",
            "ik-han",
            "--pose",
            "0.5",
            "0",
            "-1.5",
            "1",
            "0",
            "0",
            "0",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert ik.returncode == 2 and "not parallel: 12°" in ik.stderr


def test_offset_scale_multiplies_the_shoulder_elbow_and_wrist_offsets():
    spec = parse_robot_table({"offset_scale": 0.5}, "f.toml")
    d = [row.d_m for row in spec.table]
    assert d == pytest.approx(
        [0.21, 0.2515 / 2, 0.24 / 2, 0.2265 / 2, 0.24 / 2, 0.2515 / 2, 0.40], abs=1e-15
    )
    assert [row.a_m for row in spec.table][3:5] == [1.5, 1.5]
    with pytest.raises(ConfigError, match="offset_scale' must be >= 0"):
        parse_robot_table({"offset_scale": -1.0}, "f.toml")


def test_reach_fraction_of_the_circle():
    """x_ini: some azimuths feasible (theta_ini's among them); 10 m away: none."""
    from ssrms_compare import load_ssrms
    from ssrms_compare.study.design import reach_fractions

    robot = load_ssrms()
    far = [10.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    x_ini = [0.5969, 0.4214, -1.7, 0.0, 0.53, -0.848, 0.0]
    shares = reach_fractions(robot, np.array([x_ini, far]), azimuths=36)
    assert 0.0 < shares[0] <= 1.0
    assert shares[1] == 0.0
