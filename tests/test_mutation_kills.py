"""Tests written for the mutants that survived (scripts/mutation.py, docs/testing.md).

Each test pins a number or a message a plausible one-line bug would change, computed here
from the documented rule, not from the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import load_ssrms
from ssrms_compare.errors import InvalidInputError, SolverError
from ssrms_compare.methods._guard import check_target, checked_result, run_solver
from ssrms_compare.methods.base import StepResult
from ssrms_compare.model.paper import THETA_INI

Q = np.array(THETA_INI)


@pytest.fixture(scope="module")
def robot():
    return load_ssrms()


# ----------------------------------------------------------------- methods/_guard.py
def test_guard_run_solver_names_third_party_failures():
    class OSQPException(Exception):  # noqa: N818 (the name osqp gives it)
        pass

    OSQPException.__module__ = "osqp"

    def fail(exc):
        def call():
            raise exc

        return call

    with pytest.raises(SolverError, match=r"^qp: the solver failed \(osqp.OSQPException: bad\)$"):
        run_solver("qp", fail(OSQPException("bad\nsecond line")))
    with pytest.raises(SolverError, match=r"^m: the solver failed \(OverflowError: big\)$"):
        run_solver("m", fail(OverflowError("  big  ")))
    with pytest.raises(SolverError, match=r"\(RuntimeError: \(no message\)\)$"):
        run_solver("m", fail(RuntimeError("   ")))
    for bug in (TypeError("t"), KeyError("k"), IndexError("i"), AssertionError("a")):
        with pytest.raises(type(bug)):
            run_solver("m", fail(bug))  # a programming error keeps its traceback
    with pytest.raises(InvalidInputError, match="^mine$"):
        run_solver("m", fail(InvalidInputError("mine")))
    assert run_solver("m", lambda: 42) == 42


def test_guard_check_target_refuses_non_rotations_and_far_targets(robot):
    good = robot.fk(Q)
    assert check_target("dls", robot, good) is None
    scaled = pin.SE3(good.rotation * (1.0 + 2e-6), good.translation)
    with pytest.raises(InvalidInputError, match=r"^dls: target rotation is not orthonormal"):
        check_target("dls", robot, scaled)
    nearly = pin.SE3(good.rotation * (1.0 + 5e-7), good.translation)  # within 1e-6: check_pose
    with pytest.raises(InvalidInputError, match="not orthonormal"):
        check_target("dls", robot, nearly)
    far = pin.SE3(good.rotation, np.array([1e9, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match=r"^jpi: .*times its reach"):
        check_target("jpi", robot, far)
    with pytest.raises(InvalidInputError, match="non-finite"):
        check_target("dls", robot, pin.SE3(good.rotation, np.array([np.nan, 0.0, 0.0])))


def test_guard_non_finite_or_misshapen_joints_return_the_previous_configuration(robot):
    target = robot.fk(Q)
    before = Q - 0.2
    for q in (np.full(7, np.nan), np.r_[Q[:6], np.inf], Q[:6]):
        result = checked_result(robot, target, StepResult(q=q, found=True, extras={"a": 1}), before)
        assert not result.found
        np.testing.assert_array_equal(result.q, before)
        assert result.q is not before
        assert result.extras == {"a": 1, "reason": "the method returned non-finite joints"}


def test_guard_not_found_reason_says_how_far_and_keeps_a_given_reason(robot):
    q_off = Q + np.array([0.1, 0, 0, 0, 0, 0, 0])
    target = robot.fk(Q)
    reached = robot.fk(q_off)
    miss_m = float(np.linalg.norm(target.translation - reached.translation))
    miss_rad = float(np.linalg.norm(pin.log3(target.rotation @ reached.rotation.T)))
    result = checked_result(
        robot, target, StepResult(q=list(q_off), found=False, iterations=17), Q.copy()
    )
    assert isinstance(result.q, np.ndarray)
    np.testing.assert_array_equal(result.q, q_off)
    assert result.extras["reason"] == (
        f"not converged in 17 iterations: {miss_m:.3g} m and {miss_rad:.3g} rad from the target"
    )
    own = StepResult(q=q_off, found=False, extras={"reason": "my own"})
    kept_own = checked_result(robot, target, own, Q.copy())
    assert not kept_own.found and kept_own.extras == {"reason": "my own"}
    np.testing.assert_array_equal(kept_own.q, q_off)
    # a found result within every bound is returned as it is, its extras untouched
    fine = StepResult(q=Q.copy(), found=True, extras={"x": 2})
    kept = checked_result(robot, target, fine, Q - 0.1)
    assert kept.found and kept.extras == {"x": 2} and kept.iterations == 0
    np.testing.assert_array_equal(kept.q, Q)


def test_guard_found_at_the_limit_tolerance(robot):
    """Joints 1e-9 rad outside a limit are still within it; 1e-8 rad are not (the reason gives
    the excess)."""
    for excess, found in ((5e-10, True), (1e-8, False)):
        q = Q.copy()
        q[2] = robot.lower_rad[2] - excess
        result = checked_result(robot, robot.fk(q), StepResult(q=q, found=True), Q.copy())
        assert result.found is found
        if not found:
            assert result.extras["reason"] == f"joints outside their limits by {excess:.3g} rad"
    assert math.isclose(robot.lower_rad[2], -math.radians(270.0)) or robot.lower_rad[2] < 0
