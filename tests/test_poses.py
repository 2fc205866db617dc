"""Pose conversions and the paper's error measures (53)-(54)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import (
    InvalidInputError,
    orientation_error,
    pose_from_paper,
    pose_to_paper,
    position_error,
)
from ssrms_compare.model.poses import orientation_error_paper


def test_round_trip_and_scalar_first(rng):
    for _ in range(50):
        T = pin.SE3.Random()
        vec = pose_to_paper(T)
        assert vec[3] >= 0
        back = pose_from_paper(vec)
        np.testing.assert_allclose(back.homogeneous, T.homogeneous, atol=1e-12)
    # a rotation of 90 deg about z, scalar first
    T = pose_from_paper([1, 2, 3, math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
    np.testing.assert_allclose(T.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)


def test_errors_53_54():
    desired = pose_from_paper([0.5969, 0.4214, -1.7, 0, 0.53, -0.848, 0], "x_ini", normalize=True)
    rotation = pin.exp3(np.array([0.0, 0.3, 0.0]))
    actual = pin.SE3(rotation @ desired.rotation, desired.translation + np.array([1e-3, 0, -2e-3]))
    np.testing.assert_allclose(position_error(desired, actual), [-1e-3, 0, 2e-3], atol=1e-15)
    assert orientation_error(desired, actual) == pytest.approx(0.3, abs=1e-12)
    assert orientation_error_paper(desired, actual) == pytest.approx(0.15, abs=1e-12)
    # the same rotation with a flipped quaternion sign is no error: -eta read as a pose
    eta = np.array([0, 0.53, -0.848, 0]) / np.linalg.norm([0, 0.53, -0.848, 0])
    flipped = pose_from_paper([0.5969, 0.4214, -1.7, *(-eta)], "x_ini flipped")
    np.testing.assert_array_equal(pose_from_paper([0, 0, 0, *eta]).rotation, flipped.rotation)
    assert orientation_error(desired, flipped) == pytest.approx(0.0, abs=1e-12)
    # ... and a rotation of 0.3 rad read from a quaternion with eta0 < 0 is still 0.3 rad
    turned = pose_from_paper([0, 0, 0, -math.cos(0.15), 0, -math.sin(0.15), 0])
    assert orientation_error(turned, pin.SE3.Identity()) == pytest.approx(0.3, abs=1e-12)
    # about every axis (each component of the quaternion's vector part counts), to 170 deg
    for axis in np.eye(3):
        for angle in (0.3, 2.5, math.radians(170)):
            actual = pin.SE3(pin.exp3(angle * axis) @ desired.rotation, desired.translation)
            assert orientation_error(desired, actual) == pytest.approx(angle, abs=1e-12)
            assert orientation_error_paper(desired, actual) == pytest.approx(angle / 2, abs=1e-12)


@pytest.mark.parametrize(
    ("pose", "message"),
    [
        ([0, 0, 0, 1, 0, 0], "7 numbers"),
        ([0, 0, np.inf, 1, 0, 0, 0], "non-finite"),
        ([0, 0, 0, 1, 0, 0, 2e-3], "norm 1.000002"),
        ([0, 0, 0, 0.9, 0, 0, 0], "norm 0.9"),
    ],
)
def test_bad_pose_is_a_clear_error(pose, message):
    with pytest.raises(InvalidInputError, match=message):
        pose_from_paper(pose)


def test_paper_quaternions_are_rounded_and_need_normalize():
    printed_target = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
    with pytest.raises(InvalidInputError, match="norm 0.999949"):
        pose_from_paper(printed_target)
    T = pose_from_paper(printed_target, normalize=True)
    np.testing.assert_allclose(T.rotation.T @ T.rotation, np.eye(3), atol=1e-15)
    with pytest.raises(InvalidInputError, match="tolerance 0.001"):
        pose_from_paper([0, 0, 0, 0.9, 0, 0, 0], normalize=True)


@pytest.mark.parametrize(
    ("rotation", "message"),
    [
        (np.diag([1.0, 1.0, -1.0]), "not orthonormal"),  # a reflection
        (np.diag([1.0, 1.0, 1.0 + 1e-5]), "not orthonormal"),
        (np.array([[1.0, 1e-5, 0], [0, 1.0, 0], [0, 0, 1.0]]), "not orthonormal"),
    ],
)
def test_check_pose_rejects_what_is_not_a_rotation(rotation, message):
    from ssrms_compare.model.poses import check_pose

    with pytest.raises(InvalidInputError, match=message):
        check_pose(pin.SE3(rotation, np.zeros(3)))


def test_check_pose_accepts_random_rotations_and_rejects_non_finite():
    from ssrms_compare.model.poses import check_pose

    for _ in range(100):
        T = pin.SE3.Random()
        assert check_pose(T) is T
    with pytest.raises(InvalidInputError, match="non-finite"):
        check_pose(pin.SE3(np.eye(3), np.array([0.0, -np.inf, 0.0])))


def test_pose_from_paper_accepts_a_row_and_integers_and_names_the_quaternion():
    T = pose_from_paper(np.array([[1, 2, 3, 1, 0, 0, 0]]))  # a (1, 7) row of integers
    np.testing.assert_array_equal(T.translation, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(T.rotation, np.eye(3))
    with pytest.raises(InvalidInputError, match=r"x: quaternion \[0.9, 0.0, 0.0, 0.0\] has norm"):
        pose_from_paper([0, 0, 0, 0.9, 0, 0, 0], "x")


@pytest.mark.parametrize(
    "entry",
    [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)],
    ids=["|c0|", "|c1|", "|c2|", "c0.c1", "c0.c2", "c1.c2"],
)
def test_check_pose_checks_every_column_norm_and_every_pair(entry):
    """Each of the six Gram conditions alone rejects a matrix 1e-5 off a rotation."""
    from ssrms_compare.model.poses import check_pose

    rotation = np.eye(3)
    rotation[entry] += 1e-5
    with pytest.raises(InvalidInputError, match="not orthonormal"):
        check_pose(pin.SE3(rotation, np.zeros(3)))


def test_check_pose_rejects_every_reflection_and_names_what_is_wrong():
    from ssrms_compare.model.poses import check_pose

    rng = np.random.default_rng(3)
    for _ in range(100):
        rotation = pin.exp3(rng.normal(size=3))
        column = rng.integers(3)
        reflection = rotation.copy()
        reflection[:, column] *= -1.0  # det = -1, orthonormal columns
        with pytest.raises(InvalidInputError, match="not orthonormal"):
            check_pose(pin.SE3(reflection, np.zeros(3)))
    # the reflection whose third column is y: only the y row of c0 x c1 sees it
    swapped = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    with pytest.raises(InvalidInputError, match="not orthonormal"):
        check_pose(pin.SE3(swapped, np.zeros(3)))
    with pytest.raises(InvalidInputError, match="target must be a pinocchio.SE3, got ndarray"):
        check_pose(np.eye(4))
    bad = pin.SE3(np.eye(3), np.array([0.0, np.nan, 0.0]))
    expected = str(bad.homogeneous[:3].tolist()).replace("[", r"\[").replace("]", r"\]")
    with pytest.raises(InvalidInputError, match=rf"goal has a non-finite entry: {expected}$"):
        check_pose(bad, "goal")


def test_default_names_in_the_messages():
    from ssrms_compare.model.poses import check_pose

    with pytest.raises(InvalidInputError, match=r"^pose must be \[x, y, z"):
        pose_from_paper([0, 0, 0, 1, 0, 0])
    with pytest.raises(InvalidInputError, match=r"^pose has a non-finite entry"):
        pose_from_paper([0, 0, np.nan, 1, 0, 0, 0])
    with pytest.raises(InvalidInputError, match=r"^pose: quaternion"):
        pose_from_paper([0, 0, 0, 2, 0, 0, 0])
    with pytest.raises(InvalidInputError, match=r"^target: rotation is not orthonormal"):
        check_pose(pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3)))
    with pytest.raises(InvalidInputError, match=r"^target has a non-finite entry"):
        check_pose(pin.SE3(np.eye(3), np.array([np.inf, 0.0, 0.0])))
