"""The compiled fast path of the result contract (methods._guard.Guard) against the Python checks.

For targets and results on both sides of every threshold (non-finite, far, not orthonormal,
outside the limits, near and beyond the found tolerances), :class:`Guard` must raise the same
error or return a result with the same joints, ``found`` and ``reason`` as
:func:`check_target` / :func:`checked_result`.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.ik_han.reach import FAR_POSE_FACTOR, base_origin_m, reach_bound_m
from ssrms_compare.methods import _guard
from ssrms_compare.methods._guard import Guard, check_target, checked_result
from ssrms_compare.methods.base import StepResult
from ssrms_compare.model.robot import load_ssrms


@pytest.fixture(scope="module")
def ssrms():
    return load_ssrms()


def _targets(robot, rng) -> list[pin.SE3]:
    base = np.array(base_origin_m(robot))
    far = FAR_POSE_FACTOR * reach_bound_m(robot)
    poses = [robot.fk(rng.uniform(robot.lower_rad, robot.upper_rad)) for _ in range(20)]
    direction = np.array([0.6, 0.0, 0.8])
    for distance in (far * (1 - 1e-13), far * (1 + 1e-13), far * 2, 1e308):
        poses.append(pin.SE3(np.eye(3), base + distance * direction))
    bad = pin.SE3.Identity()
    bad.rotation = np.diag([1.0, 1.0, -1.0])  # left-handed
    poses.append(bad)
    for scale in (1 + 5e-7, 1 + 2e-6):  # Gram error either side of 1e-6
        skew = pin.SE3.Identity()
        skew.rotation = np.diag([scale, 1.0, 1.0])
        poses.append(skew)
    nan = pin.SE3.Identity()
    nan.translation = np.array([np.nan, 0.0, 0.0])
    poses.append(nan)
    return poses


def _outcome(call):
    try:
        return ("ok", call())
    except InvalidInputError as exc:
        return ("error", str(exc))


def test_target_fast_path_decides_as_check_target(ssrms) -> None:
    guard = Guard(ssrms)
    for target in _targets(ssrms, np.random.default_rng(0)):
        fast = _outcome(lambda target=target: guard.target("m", target))
        slow = _outcome(lambda target=target: check_target("m", ssrms, target))
        assert fast[0] == slow[0]
        if fast[0] == "error":
            assert fast[1] == slow[1]
        else:
            np.testing.assert_array_equal(fast[1], target.homogeneous)


def test_target_and_seed_decides_as_target_then_finite_q(ssrms) -> None:
    """One compiled call for a solve's target and seed: the same errors, the target's first."""
    guard = Guard(ssrms)
    good = ssrms.random_q(np.random.default_rng(1))
    seeds = [good, np.r_[good[:-1], np.nan], np.r_[good[:-1], np.inf], good[:-1], list(good)]
    seeds += [good.astype(np.float32), good.reshape(1, -1)]
    for target in _targets(ssrms, np.random.default_rng(0)):
        for seed in seeds:
            fast = _outcome(
                lambda target=target, seed=seed: guard.target_and_seed("m", target, seed)
            )
            target_alone = _outcome(lambda target=target: check_target("m", ssrms, target))
            seed_alone = _outcome(lambda seed=seed: ssrms.check_q(seed, "q_seed"))
            expected = target_alone if target_alone[0] == "error" else seed_alone
            assert fast[0] == expected[0], (target, seed)
            if fast[0] == "error":
                assert fast[1] == expected[1]
            else:
                homogeneous, returned = fast[1]
                np.testing.assert_array_equal(homogeneous, target.homogeneous)
                np.testing.assert_array_equal(returned, np.asarray(seed, dtype=float).ravel())


def _results(robot, rng) -> list[tuple[pin.SE3, StepResult]]:
    cases = []
    for _ in range(40):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        reached = robot.fk(q)
        for offset_m, angle_rad in ((0.0, 0.0), (0.1, 0.1), (0.5 - 1e-12, 0.0), (0.6, 0.0)):
            for axis_angle in (angle_rad, 0.5 - 1e-12, 0.5 + 1e-9, 2.0):
                rotation = reached.rotation @ pin.exp3(np.array([0.0, axis_angle, 0.0]))
                target = pin.SE3(rotation, reached.translation + np.array([offset_m, 0, 0]))
                cases.append((target, StepResult(q=q.copy(), found=True, iterations=1)))
        outside = q.copy()
        outside[2] = robot.upper_rad[2] + rng.choice([5e-10, 2e-9, 1.0])
        cases.append((reached, StepResult(q=outside, found=True, iterations=1)))
        nonfinite = q.copy()
        nonfinite[rng.integers(robot.nq)] = rng.choice([np.nan, np.inf])
        cases.append((reached, StepResult(q=nonfinite, found=True, iterations=1)))
        cases.append((reached, StepResult(q=nonfinite, found=False, extras={"reason": "x"})))
        cases.append((reached, StepResult(q=q.copy(), found=False, iterations=3)))
        cases.append((reached, StepResult(q=q.copy(), found=False, extras={"reason": "own"})))
        cases.append((reached, StepResult(q=list(q), found=True)))  # a list, not an array
    return cases


def test_result_fast_path_decides_as_checked_result(ssrms) -> None:
    guard = Guard(ssrms)
    q_before = np.zeros(ssrms.nq)
    decided_fast = 0
    for target, result in _results(ssrms, np.random.default_rng(1)):
        fast = guard.result(target, target.homogeneous, result, q_before)
        slow = checked_result(ssrms, target, result, q_before)
        np.testing.assert_array_equal(np.asarray(fast.q, dtype=float), slow.q)
        assert fast.found == slow.found
        assert fast.extras.get("reason") == slow.extras.get("reason")
        decided_fast += fast is result and result.found
    assert decided_fast > 40  # the fast path did decide most found cases


def test_kernel_angle_matches_orientation_error(ssrms) -> None:
    """The kernel's trace-based angle against the quaternion angle of the Python check."""
    from ssrms_compare.methods._guard_kernel import RESULT_FAR, RESULT_OK, result_code
    from ssrms_compare.model.poses import orientation_error

    rng = np.random.default_rng(2)
    bounds = np.vstack([ssrms.lower_rad, ssrms.upper_rad, np.zeros(ssrms.nq)])
    for _ in range(200):
        q = rng.uniform(ssrms.lower_rad, ssrms.upper_rad)
        reached = ssrms.fk(q)
        axis = rng.normal(size=3)
        target = pin.SE3(
            reached.rotation @ pin.exp3(rng.uniform(0, math.pi) * axis / np.linalg.norm(axis)),
            reached.translation,
        )
        angle = orientation_error(target, reached)
        for tolerance in (angle - 1e-5, angle + 1e-5):
            bounds[2, :2] = (1.0, tolerance)
            code = result_code(q, bounds, reached.homogeneous, target.homogeneous)
            assert code == (RESULT_OK if tolerance > angle else RESULT_FAR)


def test_tolerances_are_the_guard_constants(ssrms) -> None:
    guard = Guard(ssrms)
    assert guard._bounds[2, 0] == _guard.FOUND_POSITION_TOLERANCE_M
    assert guard._bounds[2, 1] == _guard.FOUND_ROTATION_TOLERANCE_RAD


def _rotation(axis: int, angle: float) -> np.ndarray:
    vector = np.zeros(3)
    vector[axis] = angle
    return pin.exp3(vector)


def test_chain_pose_is_pinocchios_fk() -> None:
    """The guard's compiled tool pose against Pinocchio's FK, on the arms and on x/y/z axes."""
    from ssrms_compare.methods._guard_kernel import chain_pose
    from ssrms_compare.model.robot import load_panda

    model = pin.Model()
    parent = 0
    rng = np.random.default_rng(3)
    for k, joint in enumerate([pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ()] * 2):
        axis = rng.normal(size=3)
        placement = pin.SE3(pin.exp3(axis), rng.normal(size=3))
        parent = model.addJoint(parent, joint, placement, f"j{k}")
    model.addFrame(
        pin.Frame(
            "tool",
            parent,
            0,
            pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    tool = model.getFrameId("tool")
    chains = [(model, data, tool)]
    for robot in (load_ssrms(), load_panda()):
        chains.append((robot.model, robot.new_data(), robot.tool_frame_id))
    for model_k, data_k, frame in chains:
        placements, axes = _guard.revolute_chain(model_k, frame)
        pose = np.zeros((4, 4))
        for _ in range(100):
            q = rng.uniform(-7.0, 7.0, model_k.nq)
            chain_pose(q, placements, axes, pose)
            pin.framesForwardKinematics(model_k, data_k, q)
            np.testing.assert_allclose(pose, data_k.oMf[frame].homogeneous, rtol=0, atol=1e-13)


def test_chain_needs_single_axis_revolute_joints() -> None:
    """A prismatic or unaligned joint: no compiled chain, the guard asks Pinocchio."""
    for joint in (pin.JointModelPZ(), pin.JointModelRevoluteUnaligned(np.array([0.6, 0.8, 0.0]))):
        model = pin.Model()
        first = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
        second = model.addJoint(first, joint, pin.SE3.Identity(), "b")
        model.addFrame(pin.Frame("tool", second, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        assert _guard.revolute_chain(model, model.getFrameId("tool")) is None


def test_step_keeps_its_own_copy_of_the_joints(ssrms) -> None:
    """The result's joints are not the method's state: changing them changes nothing."""
    from ssrms_compare.methods.base import make_method

    method = make_method("jpi", ssrms)
    q0 = np.zeros(ssrms.nq) + 0.1
    method.reset(q0)
    result = method.step(ssrms.fk(q0), 0.1)
    kept = method.q
    result.q[:] = 5.0
    np.testing.assert_array_equal(method.q, kept)
