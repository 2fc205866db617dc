"""Jacobian, manipulability, elbow orientation and input checks of the robot model."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from independent_fk import ssrms_tool_pose

from ssrms_compare import InvalidInputError, ModelError, load_ssrms, load_urdf


def test_jacobian_matches_finite_differences(ssrms, rng):
    eps = 1e-6
    for _ in range(20):
        q = rng.uniform(-3, 3, 7)
        J = ssrms.jacobian(q)
        T0 = ssrms.fk(q)
        J_fd = np.zeros((6, 7))
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = eps
            Tp, Tm = ssrms.fk(q + dq), ssrms.fk(q - dq)
            J_fd[:3, k] = (Tp.translation - Tm.translation) / (2 * eps)
            # angular velocity in world axes: log3(R(q+) R(q-)^T) / (2 eps)
            J_fd[3:, k] = pin.log3(Tp.rotation @ Tm.rotation.T) / (2 * eps)
        assert np.max(np.abs(J - J_fd)) < 1e-7
        # FK itself against the modified D-H chain of Table 1 written out here (paper frame).
        np.testing.assert_allclose(T0.homogeneous, ssrms_tool_pose(q), atol=1e-12)


def test_manipulability_is_sqrt_det_and_zero_at_home(ssrms, rng):
    J0 = ssrms.jacobian(np.zeros(7))
    assert np.linalg.matrix_rank(J0, tol=1e-9) == 3
    assert ssrms.manipulability(np.zeros(7)) < 1e-12
    for _ in range(50):
        q = rng.uniform(-3, 3, 7)
        J = ssrms.jacobian(q)
        assert ssrms.manipulability(q) == pytest.approx(
            math.sqrt(np.linalg.det(J @ J.T)), rel=1e-12
        )
        assert ssrms.manipulability(q) > 0.0
    # theta_4 = 0 alone is not singular: the redundancy makes up for it.
    q = np.array([0.4, 1.0, -0.3, 0.0, 0.5, -1.2, 0.3])
    assert ssrms.manipulability(q) > 1e-3


def test_elbow_orientation_is_common_axis_of_joints_3_to_5(ssrms, rng):
    for _ in range(20):
        q = rng.uniform(-3, 3, 7)
        frames = ssrms.joint_frames(q)
        e_o = ssrms.elbow_orientation(q)
        for k in (2, 3, 4):  # frames 3, 4, 5
            np.testing.assert_allclose(frames[k].rotation[:, 2], e_o, atol=1e-14)
        assert np.linalg.norm(e_o) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("q", "message"),
    [
        (np.zeros(6), "must have 7 entries"),
        (np.array([0, 0, np.nan, 0, 0, 0, 0.0]), "non-finite"),
    ],
)
def test_bad_q_is_a_clear_error(ssrms, q, message):
    with pytest.raises(InvalidInputError, match=message):
        ssrms.fk(q)


def test_missing_urdf_is_a_clear_error(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ModelError, match="URDF file not found: .*nope.urdf"):
        load_ssrms(missing)
    with pytest.raises(ModelError, match="not found"):
        load_urdf(missing, "tool")


def test_unknown_frame_is_a_clear_error(ssrms):
    with pytest.raises(InvalidInputError, match="no frame named 'hand'"):
        ssrms.fk(np.zeros(7), frame="hand")


def test_panda_loads_with_fingers_locked(panda):
    assert panda.nq == 7
    assert not panda.is_ssrms
    J = panda.jacobian(np.array([0, -0.5, 0, -2.0, 0, 1.5, 0.8]))
    assert J.shape == (6, 7)
    with pytest.raises(ModelError, match="no elbow orientation"):
        panda.elbow_orientation(np.zeros(7))
