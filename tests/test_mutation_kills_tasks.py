"""``ik_han/tasks.py``'s capsule array against the URDF's collision cylinders, and its refusals.

The mutation run of ``tasks.py`` (scripts/mutation.py, pure Python) runs this file: every test
calls the tasks' functions directly and takes well under a second without numba. The URDFs
here are generated from D-H tables: ``capsule_array`` reads the table, not the URDF's cylinders.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare.errors import ModelError
from ssrms_compare.ik_han import tasks
from ssrms_compare.model.dh import SSRMS_PARAMS_M, dh_table, ssrms_capsules, ssrms_urdf
from ssrms_compare.model.robot import load_urdf


def _urdf_cylinders(robot, q):
    """Each collision cylinder of the URDF as its two end points and length, in the world."""
    geom_data = pin.GeometryData(robot.collision_model)
    pin.updateGeometryPlacements(robot.model, robot.data, robot.collision_model, geom_data, q)
    out = []
    for k, obj in enumerate(robot.collision_model.geometryObjects):
        half = obj.geometry.halfLength
        placement = geom_data.oMg[k]
        axis = placement.rotation[:, 2]
        centre = placement.translation
        out.append((centre - half * axis, centre + half * axis, 2.0 * half))
    return out


def _world_segments(robot, q):
    """capsule_array's capsules placed by Pinocchio's D-H frames 0..7 (not the kernel's FK)."""
    geometry = robot.ssrms
    poses = [pin.SE3(geometry.base_rotation, geometry.base_origin_m), *robot.joint_frames(q)[:7]]
    frames = np.ascontiguousarray([p.rotation for p in poses])
    origins = np.ascontiguousarray([p.translation for p in poses])
    capsules = tasks.capsule_array(robot)
    segments = np.empty((capsules.shape[0], 6))
    tasks.capsule_segments(frames, origins, capsules, segments)
    return capsules, segments


@pytest.fixture(scope="module")
def small_arm(tmp_path_factory):
    """An SSRMS-type arm with booms and offsets under 1 m (corner points within 1 m of the
    origins), read back from its URDF file by the structural check."""
    params = {**SSRMS_PARAMS_M, "c3": 0.5, "c4": 0.3, "c5": 0.7, "c6": 0.2}
    path = tmp_path_factory.mktemp("small") / "small.urdf"
    path.write_text(ssrms_urdf(dh_table(params)))
    robot = load_urdf(path, "tool")
    assert robot.ssrms is not None, robot.not_ssrms_reason
    return robot


@pytest.mark.parametrize("which", ["ssrms", "ssrms-table1", "small"])
def test_capsule_array_is_the_urdfs_collision_cylinders(which, ssrms, ssrms_table1, small_arm):
    """Placed by Pinocchio's frames, every row of capsule_array is one collision cylinder of the
    URDF (ends to 1e-12 m, last column 1 / length^2), each cylinder exactly once."""
    robot = {"ssrms": ssrms, "ssrms-table1": ssrms_table1, "small": small_arm}[which]
    rng = np.random.default_rng(23)
    for q in (np.zeros(7), robot.random_q(rng), robot.random_q(rng)):
        capsules, segments = _world_segments(robot, q)
        cylinders = _urdf_cylinders(robot, q)
        assert capsules.shape == (len(cylinders), 7)
        matched = []
        for k in range(capsules.shape[0]):
            start, end = segments[k, :3], segments[k, :3] + segments[k, 3:]
            hits = [
                i
                for i, (p0, p1, _) in enumerate(cylinders)
                if max(np.abs(start - p0).max(), np.abs(end - p1).max()) < 1e-12
                or max(np.abs(start - p1).max(), np.abs(end - p0).max()) < 1e-12
            ]
            assert len(hits) == 1, (which, k, start, end)
            matched += hits
            assert capsules[k, 6] == pytest.approx(1.0 / cylinders[hits[0]][2] ** 2, rel=1e-12)
        assert sorted(matched) == list(range(len(cylinders)))


def _moved(cap, which_end, offset):
    """The capsule with one end moved by ``offset`` [m] in its link frame."""
    field = "start_m" if which_end == 0 else "end_m"
    point = tuple(float(v) for v in np.add(getattr(cap, field), offset))
    return dataclasses.replace(cap, **{field: point})


@pytest.mark.parametrize(
    ("name", "which_end", "offset"),
    [
        ("link3_boom", 0, (0.0, 0.3, 0.0)),  # 0.3 m from O_3, off x_3
        ("link3_boom", 0, (0.0, 0.0, 1e-3)),  # 1 mm from O_3
        ("link3_boom", 1, (0.0, 0.2, 0.0)),  # 0.2 m off the corner (a_3, 0, 0), beside x_3
        ("link3_offset", 1, (0.0, 0.0, 0.3)),  # 0.3 m beyond O_4
        ("link4_offset", 1, (0.1, 0.2, 0.0)),  # 0.22 m from O_5
        ("link4_offset", 1, (0.0, 1e-3, 0.0)),  # 1 mm from O_5
    ],
)
def test_capsule_array_refuses_an_end_that_is_not_a_dh_point(
    ssrms, monkeypatch, name, which_end, offset
):
    """A capsule whose end is not O_f, O_f + a x_f or O_{f+1} (here within a metre of one of
    them) is an error naming the capsule and its frame, not a capsule at the nearby point."""
    assert tasks.capsule_array(ssrms).shape == (9, 7)  # the unmoved capsules are D-H points
    capsules = tuple(
        _moved(cap, which_end, offset) if cap.name == name else cap for cap in ssrms_capsules()
    )
    assert sum(cap.name == name for cap in capsules) == 1
    monkeypatch.setattr(tasks, "ssrms_capsules", lambda table: capsules)
    frame = {"link3": 3, "link4": 4}[name.split("_")[0]]
    message = rf"capsule '{name}': end .* is not a D-H point of frame {frame}"
    with pytest.raises(ModelError, match=message):
        tasks.capsule_array(ssrms)


def test_capsule_array_refuses_ends_a_nanometre_off_or_at_one_one_one(ssrms, monkeypatch):
    """The D-H points are matched to 1e-15 m where the point's coordinate is 0 (numpy's default
    tolerance would take 1e-9 m for 0), and (1, 1, 1) is no D-H point of the SSRMS link 3."""
    for name, which_end, point in (
        ("link3_boom", 0, (0.0, 1e-9, 0.0)),  # beside O_3
        ("link4_offset", 1, None),  # 1e-9 m beside O_5 along y_4 (O_5's y is 0)
        ("link3_boom", 0, (1.0, 1.0, 1.0)),
    ):
        capsules = []
        for cap in ssrms_capsules():
            if cap.name == name:
                if point is None:
                    cap = _moved(cap, which_end, (0.0, 1e-9, 0.0))
                else:
                    cap = dataclasses.replace(cap, start_m=point)
            capsules.append(cap)
        monkeypatch.setattr(tasks, "ssrms_capsules", lambda table, c=tuple(capsules): c)
        with pytest.raises(ModelError, match=rf"capsule '{name}': end .* is not a D-H point"):
            tasks.capsule_array(ssrms)


def _pinocchio_frames(robot, q):
    geometry = robot.ssrms
    poses = [pin.SE3(geometry.base_rotation, geometry.base_origin_m), *robot.joint_frames(q)[:7]]
    frames = np.ascontiguousarray([p.rotation for p in poses])
    origins = np.ascontiguousarray([p.translation for p in poses])
    return poses, frames, origins


def test_capsule_array_takes_ends_in_either_order(ssrms, monkeypatch):
    """Every capsule written end first (O_f last for the booms): each row, placed by Pinocchio's
    frames, joins the spec's two points placed by Pinocchio, in the spec's order."""
    reversed_caps = tuple(
        dataclasses.replace(c, start_m=c.end_m, end_m=c.start_m) for c in ssrms_capsules()
    )
    monkeypatch.setattr(tasks, "ssrms_capsules", lambda table: reversed_caps)
    capsules = tasks.capsule_array(ssrms)
    assert capsules.shape == (9, 7)
    q = ssrms.random_q(np.random.default_rng(5))
    poses, frames, origins = _pinocchio_frames(ssrms, q)
    segments = np.empty((9, 6))
    tasks.capsule_segments(frames, origins, capsules, segments)
    for k, cap in enumerate(reversed_caps):
        start = poses[cap.frame_index].act(np.array(cap.start_m))
        end = poses[cap.frame_index].act(np.array(cap.end_m))
        np.testing.assert_allclose(segments[k, :3], start, atol=1e-12)
        np.testing.assert_allclose(segments[k, :3] + segments[k, 3:], end, atol=1e-12)
        assert capsules[k, 6] == pytest.approx(1.0 / cap.length_m**2, rel=1e-12)


def test_a_zero_length_capsule_is_its_point(ssrms, monkeypatch):
    """A capsule from the corner O_3 + a_3 x_3 to itself: last column 0 (no 1/0), and the
    exact model's distance is the distance to that point less the radius, by hand."""
    boom = next(c for c in ssrms_capsules() if c.name == "link3_boom")
    point = dataclasses.replace(boom, start_m=boom.end_m)
    assert point.length_m == 0.0
    monkeypatch.setattr(tasks, "ssrms_capsules", lambda table: (point,))
    capsules = tasks.capsule_array(ssrms)
    assert capsules.shape == (1, 7) and capsules[0, 6] == 0.0
    q = ssrms.random_q(np.random.default_rng(6))
    poses, frames, origins = _pinocchio_frames(ssrms, q)
    corner = poses[3].act(np.array(boom.end_m))  # in the world
    centre = corner + np.array([0.3, -0.4, 1.2])  # |.| = 1.3 m
    obstacles = np.array([[*centre, 0.25]])
    out = np.empty(1)
    tasks.exact_distances(frames, origins, capsules, obstacles, np.empty((1, 6)), out)
    assert out[0] == pytest.approx(1.3 - 0.25, abs=1e-12)


def test_a_robot_without_ssrms_geometry_gets_the_papers_capsules(panda, ssrms):
    """No D-H table on the robot: the capsules of SSRMS_DH (those of the paper's arm)."""
    from ssrms_compare.model.dh import SSRMS_DH

    assert panda.ssrms is None and ssrms.ssrms.table == SSRMS_DH
    np.testing.assert_array_equal(tasks.capsule_array(panda), tasks.capsule_array(ssrms))


def test_obstacle_array_in_frame_0_by_hand():
    """Frame 0 turned 90 deg about z and moved to (1, 2, 3): a centre (2, 2, 3) in the world is
    (0, -1, 0) in frame 0 (R^T (c - o)); integer inputs give floats."""
    from ssrms_compare.model.collision import SphereObstacle

    rotation = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # columns: x0 = y, y0 = -x, z0 = z
    obstacles = (SphereObstacle((2, 2, 3), 0.5, "a"), SphereObstacle((1, 2, 5), 0, "b"))
    array = tasks.obstacle_array(obstacles, rotation, [1, 2, 3])
    assert array.dtype == np.float64
    np.testing.assert_allclose(array, [[0.0, -1.0, 0.0, 0.5], [0.0, 0.0, 2.0, 0.0]], atol=1e-15)
    moved = tasks.obstacle_array(obstacles, None, (1.0, 2.0, 3.0))  # no rotation
    np.testing.assert_array_equal(moved, [[1.0, 0.0, 0.0, 0.5], [0.0, 0.0, 2.0, 0.0]])
    np.testing.assert_array_equal(
        tasks.obstacle_array(obstacles), [[2.0, 2.0, 3.0, 0.5], [1.0, 2.0, 5.0, 0.0]]
    )


def test_obstacle_penalty_is_zero_at_the_safety_distance():
    """Eq. (45): 0 for d >= xi_0 + xi, exactly, where 1/(d - xi_0)^2 - 1/xi^2 rounds to
    -5.7e-14 (xi_0 = 0.3, xi = 0.1); inf at contact; positive just inside."""
    assert (0.4 - 0.3) != 0.1  # the gap rounds: the formula would not give 0
    assert tasks.obstacle_penalty(0.4, 0.3, 0.1) == 0.0
    assert tasks.obstacle_penalty(0.3, 0.3, 0.1) == math.inf
    assert tasks.obstacle_penalty(0.35, 0.3, 0.1) == pytest.approx(1 / 0.05**2 - 1 / 0.1**2)


def test_paper_distances_of_one_and_six_obstacles_by_hand():
    """The arm-plane box [0, 2] x [0, 1] x [0, 0.5] (O3 = 0, w = x, m = y, e_o = z): distances
    of six centres by hand (inside: - radius), and of one alone; thickness -0.5 mirrors it."""
    o3, e_o = np.zeros(3), np.array([0.0, 0.0, 1.0])
    plane = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 1.0])
    centres = [
        ((1.0, 0.5, 0.25), -0.1),  # inside
        ((3.0, 0.5, 0.25), 1.0 - 0.1),  # 1 beyond |w|
        ((1.0, 2.0, 0.25), 1.0 - 0.1),  # 1 beyond h
        ((1.0, 0.5, 1.5), 1.0 - 0.1),  # 1 above the thickness
        ((-1.0, -1.0, -1.0), math.sqrt(3.0) - 0.1),  # off the corner O3
        ((3.0, 2.0, 0.25), math.sqrt(2.0) - 0.1),  # off an edge
    ]
    obstacles = np.array([[*c, 0.1] for c, _ in centres])
    out = np.full(6, np.nan)
    tasks.paper_distances(o3, e_o, plane, 0.5, obstacles, out)
    np.testing.assert_allclose(out, [d for _, d in centres], atol=1e-15)
    one = np.full(1, np.nan)
    tasks.paper_distances(o3, e_o, plane, 0.5, obstacles[4:5].copy(), one)
    assert one[0] == pytest.approx(math.sqrt(3.0) - 0.1, abs=1e-15)
    mirrored = obstacles * np.array([1.0, 1.0, -1.0, 1.0])
    tasks.paper_distances(o3, e_o, plane, -0.5, mirrored, out)
    np.testing.assert_allclose(out, [d for _, d in centres], atol=1e-15)


def test_x1_is_the_square_of_the_azimuth_change():
    """Eq. (40): X1 = delta^2."""
    assert tasks.x1_smoothness(0.3) == pytest.approx(0.09, rel=1e-15)
    assert tasks.x1_smoothness(-math.pi) == pytest.approx(math.pi**2, rel=1e-15)
    assert tasks.x1_smoothness(0.0) == 0.0


def test_x3_is_inf_when_the_tool_axis_is_the_elbow_orientation():
    """Eq. (49): 1/|e_e - e_o| is infinite for e_e = e_o (and 1/|e_b - e_o| for e_o = e_b)."""
    e_o = np.array([0.6, 0.0, 0.8])
    assert tasks.x3_singularity(e_o, e_o.copy()) == math.inf
    assert tasks.x3_singularity(e_o, -e_o, True) == math.inf
    assert tasks.x3_singularity(np.array([0.0, 1.0, 0.0]), e_o) == math.inf
    # e_e = -e_o as printed: 1/|e_b - e_o| + 1/2, |e_b - e_o| = sqrt(0.36 + 1 + 0.64)
    assert tasks.x3_singularity(e_o, -e_o) == pytest.approx(1 / math.sqrt(2.0) + 0.5, rel=1e-15)
