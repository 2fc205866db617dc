"""Property-based checks (hypothesis) of the pose conversions and the exact IK-HAN solution."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ssrms_compare import load_ssrms, make_method, pose_from_paper, pose_to_paper

ROBOT = load_ssrms()
LIMIT = math.radians(270.0)
joint_angles = st.lists(st.floats(-LIMIT, LIMIT), min_size=7, max_size=7).map(np.array)
unit = st.floats(-1.0, 1.0)


@given(st.tuples(unit, unit, unit, unit).filter(lambda v: np.linalg.norm(v) > 0.1), unit, unit)
@settings(max_examples=200, deadline=None)
def test_paper_pose_round_trip(quaternion, x, y):
    quaternion = np.array(quaternion) / np.linalg.norm(quaternion)
    pose = pose_from_paper([x, y, 0.5, *quaternion])
    back = pose_to_paper(pose)
    assert back[3] >= 0.0
    # q and -q are the same rotation
    assert min(np.abs(back[3:] - quaternion).max(), np.abs(back[3:] + quaternion).max()) < 1e-12
    np.testing.assert_allclose(pose_from_paper(back).homogeneous, pose.homogeneous, atol=1e-12)


@given(joint_angles, joint_angles)
@settings(max_examples=60, deadline=None)
def test_ik_han_grid_reaches_any_reachable_pose_exactly(q, seed):
    """FK of any q within the limits is solved to rounding from any seed within the limits.

    Except the stretched elbow q4 = 0 (mod 2 pi): |w| = c3 + c5 there, a documented singularity
    (closed_form: "|w| >= c3 + c5" is infeasible) whose side is decided by rounding; in the paper
    frame q = 0 rounds to |w| > c3 + c5 (literal reading: just below).
    """
    assume(abs((q[3] + math.pi) % (2.0 * math.pi) - math.pi) > 1e-6)
    method = make_method("ik-han-grid", ROBOT)
    target = ROBOT.fk(q)
    result = method.solve(target, seed)
    reached = ROBOT.fk(result.q)
    assert result.found
    assert ROBOT.within_limits(result.q)
    assert np.linalg.norm(reached.translation - target.translation) < 1e-9
    assert np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation)) < 1e-9
