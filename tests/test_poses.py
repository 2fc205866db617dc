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
    # the same rotation with a flipped quaternion sign is no error
    assert orientation_error(desired, desired) == pytest.approx(0.0, abs=1e-12)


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
