"""The fast path of ``methods._guard.Guard`` decides the clear cases itself (issue 17's contract).

Written for the mutants of ``methods/_guard.py`` that survived (scripts/mutation.py,
docs/testing.md): a fast path broken into "always hand over to the Python check" returns the
same answers, only slower, so these tests count the hand-overs. A clearly fine target, joint
vector or result must not reach :func:`check_target`, :meth:`Robot.check_q` or
:func:`checked_result`; everything else must, and then gives their answer.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.methods import _guard
from ssrms_compare.methods._guard import Guard
from ssrms_compare.methods.base import StepResult
from ssrms_compare.model.paper import THETA_INI
from ssrms_compare.model.robot import load_ssrms

Q = np.array(THETA_INI)


@pytest.fixture(scope="module")
def ssrms():
    return load_ssrms()


class _Count:
    """A wrapper of a function that counts its calls."""

    def __init__(self, function) -> None:
        self.function = function
        self.calls = 0

    def __call__(self, *args, **kwargs):
        self.calls += 1
        return self.function(*args, **kwargs)


def test_guard_target_decides_reachable_targets_without_the_python_check(ssrms, monkeypatch):
    """Targets 0.5 m to 4,000 m from the base (within FAR_POSE_FACTOR = 1000 reaches of 4.179 m)
    are accepted by the compiled check; a target 1e4 m away is handed to check_target and
    refused. (A bound of 1000 / reach would be 239 m: the 1,000 and 4,000 m targets tell.)"""
    count = _Count(_guard.check_target)
    monkeypatch.setattr(_guard, "check_target", count)
    guard = Guard(ssrms)
    start = ssrms.fk(Q)
    base = ssrms.joint_frames(np.zeros(7))[0].translation  # joint 1's origin
    for distance in (0.5, 3.0, 1000.0, 4000.0):
        target = pin.SE3(start.rotation, base + distance * np.array([0.0, 0.6, 0.8]))
        np.testing.assert_array_equal(guard.target("m", target), target.homogeneous)
    assert count.calls == 0
    far = pin.SE3(start.rotation, base + np.array([0.0, 0.0, 1e4]))
    with pytest.raises(
        InvalidInputError,
        match=r"is 1e\+04 m from the base of 'ssrms', more than 1000 times its reach",
    ):
        guard.target("m", far)
    assert count.calls == 1


def test_guard_finite_q_passes_a_float_vector_through_and_hands_the_rest_over(ssrms, monkeypatch):
    """A finite float64 vector of 7 is returned as is (the same object, no check_q call); a list,
    a wrong length, an integer vector or a non-finite entry go through Robot.check_q, with its
    message naming the argument."""
    guard = Guard(ssrms)
    count = _Count(ssrms.check_q)
    monkeypatch.setattr(ssrms, "check_q", count)
    q = Q.copy()
    assert guard.finite_q(q, "q_seed") is q
    assert count.calls == 0
    np.testing.assert_array_equal(guard.finite_q(list(Q), "q_seed"), Q)
    np.testing.assert_array_equal(guard.finite_q(np.arange(7), "q_seed"), np.arange(7.0))
    assert count.calls == 2
    with pytest.raises(InvalidInputError, match=r"^q_seed must have 7 entries .* got 6$"):
        guard.finite_q(Q[:6].copy(), "q_seed")
    bad = Q.copy()
    bad[2] = np.nan
    with pytest.raises(InvalidInputError, match=r"^q_seed has a non-finite entry"):
        guard.finite_q(bad, "q_seed")
    assert count.calls == 4


def test_guard_result_decides_found_and_reasoned_results_without_the_python_check(
    ssrms, monkeypatch
):
    """A found result at the target and a not-found result that gives its reason come back
    unchanged without checked_result; a not-found result without a reason is handed over and
    gets checked_result's reason."""
    count = _Count(_guard.checked_result)
    monkeypatch.setattr(_guard, "checked_result", count)
    guard = Guard(ssrms)
    target = ssrms.fk(Q)
    homogeneous = target.homogeneous
    found = StepResult(Q.copy(), True, iterations=3, extras={"note": 1.0})
    assert guard.result(target, homogeneous, found, Q) is found
    refused = StepResult(Q + 0.1, False, iterations=9, extras={"reason": "solver gave up"})
    assert guard.result(target, homogeneous, refused, Q) is refused
    assert count.calls == 0
    silent = StepResult(Q + 0.1, False, iterations=9, extras={})
    checked = guard.result(target, homogeneous, silent, Q)
    assert count.calls == 1
    assert not checked.found
    assert checked.extras["reason"].startswith("not converged in 9 iterations: ")


def test_guard_result_accepts_joints_within_the_limit_tolerance_itself(ssrms, monkeypatch):
    """Joints 0.5 LIMIT_TOLERANCE_RAD (1e-9 rad) beyond the lower and the upper limit are within
    the contract (Robot.within_limits(q, 1e-9)): the fast path accepts them itself; 2e-9 rad
    beyond is handed over and refused with the limits' reason (the amount beyond the limit)."""
    count = _Count(_guard.checked_result)
    monkeypatch.setattr(_guard, "checked_result", count)
    guard = Guard(ssrms)
    q = Q.copy()
    q[1] = ssrms.lower_rad[1] - 0.5 * _guard.LIMIT_TOLERANCE_RAD
    q[4] = ssrms.upper_rad[4] + 0.5 * _guard.LIMIT_TOLERANCE_RAD
    target = ssrms.fk(q)
    edge = StepResult(q, True, iterations=2)
    assert guard.result(target, target.homogeneous, edge, Q) is edge
    assert count.calls == 0
    q_out = q.copy()
    q_out[4] = ssrms.upper_rad[4] + 2e-9
    outside = guard.result(target, target.homogeneous, StepResult(q_out, True, iterations=2), Q)
    assert count.calls == 1
    assert not outside.found
    assert outside.extras["reason"] == "joints outside their limits by 2e-09 rad"


def test_guard_result_through_pinocchio_when_the_arm_is_not_a_revolute_chain(ssrms, monkeypatch):
    """An arm whose joints are not all single-axis revolute ones (``_chain`` is None) has its
    found results judged on Pinocchio's FK: at the target, unchanged and without the Python
    check; 0.6 m off, handed over and refused; a joint vector of the wrong size handed over."""
    count = _Count(_guard.checked_result)
    monkeypatch.setattr(_guard, "checked_result", count)
    guard = Guard(ssrms)
    guard._chain = None  # what revolute_chain gives for such an arm
    target = ssrms.fk(Q)
    homogeneous = target.homogeneous
    found = StepResult(Q.copy(), True, iterations=3)
    assert guard.result(target, homogeneous, found, Q) is found
    assert count.calls == 0
    elsewhere = ssrms.fk(Q + np.array([0.0, 0.0, 0.0, 0.6, 0.0, 0.0, 0.0]))
    assert np.linalg.norm(elsewhere.translation - target.translation) > 0.5
    wrong = guard.result(elsewhere, elsewhere.homogeneous, StepResult(Q.copy(), True), Q)
    assert count.calls == 1 and not wrong.found
    assert wrong.extras["reason"].startswith("misses the target by 1.02 m")
    short = guard.result(target, homogeneous, StepResult(Q[:6].copy(), True, iterations=3), Q)
    assert count.calls == 2  # refused by checked_result, which keeps the joints before
    assert not short.found and np.array_equal(short.q, Q)
    assert short.extras["reason"] == "the method returned 6 joints for an arm of 7"
