"""``ik_han/tasks.py``'s capsule array against the URDF's collision cylinders, and its refusals.

The mutation run of ``tasks.py`` (scripts/mutation.py, pure Python) runs this file: every test
calls the tasks' functions directly and takes well under a second without numba.
"""

from __future__ import annotations

import dataclasses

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
