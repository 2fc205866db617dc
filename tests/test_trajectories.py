"""Trajectories: line + slerp, hold, the circle of eq. (55), the target orientation, random q."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation, Slerp

from ssrms_compare import InvalidInputError, pose_from_paper
from ssrms_compare.experiment import load_config
from ssrms_compare.experiment.catalog import SHIPPED_EXPERIMENTS as SHIPPED
from ssrms_compare.experiment.trajectories import (
    CircleSegment,
    HoldSegment,
    LineSegment,
    base_axis,
    interpolate_pose,
    normal_orientation,
    random_configurations,
    sample_trajectory,
)
from ssrms_compare.model.dh import BASE_ROTATION, SSRMS_DH, dh_transform
from ssrms_compare.model.paper import X_INI

X_T = [0.625, 0.255, -3.422, 0.0, 0.5299, -0.848, 0.0]
N_TC = [-0.0995, 0.0, -0.9950]


def scipy_rotation(pose: pin.SE3) -> Rotation:
    return Rotation.from_matrix(pose.rotation)


def test_interpolate_pose_is_linear_and_slerp_as_scipy():
    start = pin.SE3(Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix(), np.array([1, 2, 3.0]))
    end = pin.SE3(Rotation.from_euler("xyz", [-0.5, 0.4, -2.5]).as_matrix(), np.array([0, -1, 5.0]))
    slerp = Slerp([0.0, 1.0], Rotation.concatenate([scipy_rotation(start), scipy_rotation(end)]))
    for s in np.linspace(0.0, 1.0, 11):
        pose = interpolate_pose(start, end, s)
        np.testing.assert_allclose(
            pose.translation,
            start.translation + s * (end.translation - start.translation),
            atol=1e-15,
        )
        np.testing.assert_allclose(pose.rotation, slerp([s]).as_matrix()[0], atol=1e-12)


def test_free_motion_waypoints():
    """1,000 waypoints at t = k dt; constant speed until t_s = 35 s, then x_t exactly."""
    x_ini = pose_from_paper(X_INI, normalize=True)
    x_t = pose_from_paper(X_T, normalize=True)
    waypoints = sample_trajectory([LineSegment(35.0, x_t), HoldSegment(100.0)], x_ini, 0.1)
    assert len(waypoints) == 1000
    np.testing.assert_allclose(waypoints.times_s, 0.1 * np.arange(1, 1001), rtol=0, atol=1e-12)
    positions = np.array([p.translation for p in waypoints.poses])
    steps = np.linalg.norm(np.diff(np.vstack([x_ini.translation, positions[:350]]), axis=0), axis=1)
    distance = np.linalg.norm(x_t.translation - x_ini.translation)
    np.testing.assert_allclose(steps, distance * 0.1 / 35.0, rtol=1e-9)
    for pose in waypoints.poses[349:]:  # t = 35.0 s (the arrival) and the hold
        np.testing.assert_allclose(pose.homogeneous, x_t.homogeneous, atol=1e-15)
    assert list(waypoints.segment_index[348:351]) == [0, 0, 1]


def test_normal_orientation_is_the_papers_dcm():
    """Columns x = e_b x n / |e_b x n|, y = n x x, z = n; here with e_b = +y, written out."""
    n = np.array(N_TC) / np.linalg.norm(N_TC)
    rotation = normal_orientation(N_TC, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-15)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(rotation[:, 2], n, atol=1e-15)
    # +y x n = (n_z, 0, -n_x): the x axis lies in the world x-z plane, y is the base axis.
    expected_x = np.array([n[2], 0.0, -n[0]]) / math.hypot(n[2], n[0])
    np.testing.assert_allclose(rotation[:, 0], expected_x, atol=1e-15)
    np.testing.assert_allclose(rotation[:, 1], [0.0, 1.0, 0.0], atol=1e-15)
    with pytest.raises(InvalidInputError, match="parallel to the base axis"):
        normal_orientation([0.0, 2.0, 0.0], [0.0, 1.0, 0.0])


def test_base_axis_is_z1_from_table_1(ssrms, rng):
    """e_b = z axis of frame 1 by Table 1 (independent of the URDF), whatever q1 is: +y of
    frame 0, -x of the paper's world (world = W frame 0)."""
    z1 = BASE_ROTATION @ dh_transform(SSRMS_DH[0], 0.0)[:3, 2]
    np.testing.assert_allclose(base_axis(ssrms), z1, atol=1e-15)
    np.testing.assert_allclose(z1, [-1.0, 0.0, 0.0], atol=1e-15)
    for _ in range(5):
        frame1 = ssrms.joint_frames(ssrms.random_q(rng))[0]
        np.testing.assert_allclose(frame1.rotation[:, 2], z1, atol=1e-12)


def paper_circle() -> CircleSegment:
    return CircleSegment(
        200.0,
        (0.8260, 0.0, -2.7398),
        (-0.1760, 0.0, -0.0176),
        (0.0, -0.1769, 0.0),
        0.0088,
        normal_orientation(N_TC, [0.0, 1.0, 0.0]),
    )


def test_dynamic_case_follows_eq_55_as_printed():
    x_ini = pose_from_paper(X_INI, normalize=True)
    circle = paper_circle()
    waypoints = sample_trajectory([LineSegment(24.9, None), circle], x_ini, 0.1)
    assert len(waypoints) == 2000
    # The line ends at the circle's start c + a at t_s = 24.9 s.
    np.testing.assert_allclose(waypoints.poses[248].translation, [0.65, 0.0, -2.7574], atol=1e-12)
    np.testing.assert_allclose(waypoints.poses[248].rotation, circle.rotation, atol=1e-12)
    # Eq. (55) with tau = t - 24.9 s, written out from the paper.
    for k in range(249, 2000, 97):
        tau = waypoints.times_s[k] - 24.9
        expected = [
            -0.1760 * math.cos(0.0088 * tau) + 0.8260,
            -0.1769 * math.sin(0.0088 * tau),
            -0.0176 * math.cos(0.0088 * tau) - 2.7398,
        ]
        np.testing.assert_allclose(waypoints.poses[k].translation, expected, atol=1e-12)
        np.testing.assert_allclose(waypoints.poses[k].rotation, circle.rotation, atol=1e-15)
    # The slerp of the approach turns the tool monotonically to the circle's orientation.
    angles = [
        np.linalg.norm(pin.log3(p.rotation.T @ circle.rotation)) for p in waypoints.poses[:249]
    ]
    assert np.all(np.diff(angles) < 0)


def test_the_shipped_dynamic_case_is_what_docs_say_about_eq_55(ssrms):
    """docs/experiments.md: the waypoints of the shipped case lie on a circle (radius 0.1769 m
    to 1e-4) whose plane is 11.4 deg off the tool z axis n^tc the waypoints are given."""
    config = load_config(SHIPPED / "dynamic_obstacles.toml")
    assert config.start is not None and config.start.q0 is not None
    assert config.trajectory is not None
    segments = [segment.build(base_axis(ssrms)) for segment in config.trajectory.segments]
    x_ini = ssrms.fk(np.array(config.start.q0))  # the start pose: FK(theta_ini)
    waypoints = sample_trajectory(segments, x_ini, config.trajectory.dt_s)
    on_circle = [p for p, s in zip(waypoints.poses, waypoints.segment_index, strict=True) if s == 1]
    points = np.array([p.translation for p in on_circle])
    # The plane through the points, fitted by SVD (independent of the config's two axes).
    centroid = points.mean(axis=0)
    plane_normal = np.linalg.svd(points - centroid)[2][-1]
    assert np.abs((points - centroid) @ plane_normal).max() < 1e-9  # planar
    tool_z = on_circle[0].rotation[:, 2]
    angle_deg = math.degrees(math.acos(abs(float(plane_normal @ tool_z))))
    assert angle_deg == pytest.approx(11.4, abs=0.05)
    center = np.array(segments[1].center_m)
    radii = np.linalg.norm(points - center, axis=1)
    assert radii.max() - radii.min() < 1e-4 and radii.mean() == pytest.approx(0.1769, abs=1e-4)


def test_junctions_and_times_are_checked():
    x_ini = pose_from_paper(X_INI, normalize=True)
    x_t = pose_from_paper(X_T, normalize=True)
    with pytest.raises(InvalidInputError, match=r"segments\[1\] \(circle\) starts .* away"):
        sample_trajectory([LineSegment(10.0, x_t), paper_circle()], x_ini, 0.1)
    with pytest.raises(InvalidInputError, match=r"segments\[0\] \(line\) has no 'to'"):
        sample_trajectory([LineSegment(10.0, None), HoldSegment(20.0)], x_ini, 0.1)
    with pytest.raises(InvalidInputError, match="multiple of dt_s"):
        sample_trajectory([LineSegment(10.05, x_t)], x_ini, 0.1)
    with pytest.raises(InvalidInputError, match=r"segments\[1\]\.end_s must be > 10"):
        sample_trajectory([LineSegment(10.0, x_t), HoldSegment(5.0)], x_ini, 0.1)
    with pytest.raises(InvalidInputError, match="no segment"):
        sample_trajectory([], x_ini, 0.1)


def test_random_configurations_are_uniform_within_the_limits(ssrms):
    qs = random_configurations(ssrms, 4000, np.random.default_rng(7))
    again = random_configurations(ssrms, 4000, np.random.default_rng(7))
    np.testing.assert_array_equal(qs, again)
    assert qs.shape == (4000, 7)
    assert np.all(qs >= ssrms.lower_rad) and np.all(qs <= ssrms.upper_rad)
    for j in range(7):  # Kolmogorov-Smirnov against the uniform law on [lower, upper]
        lo, hi = ssrms.lower_rad[j], ssrms.upper_rad[j]
        assert stats.kstest(qs[:, j], "uniform", args=(lo, hi - lo)).pvalue > 1e-3
    shrunk = random_configurations(ssrms, 500, np.random.default_rng(1), margin_rad=1.0)
    assert np.all(shrunk >= ssrms.lower_rad + 1.0) and np.all(shrunk <= ssrms.upper_rad - 1.0)
    with pytest.raises(InvalidInputError, match="no range"):
        random_configurations(ssrms, 5, np.random.default_rng(1), margin_rad=10.0)
