"""Fuzzing of every method's ``solve`` and ``step`` with extreme targets and seeds (issue 12).

Whatever the target (near, far, absurdly far, any orientation) and the seed (inside or
outside the limits, huge), a method either raises one :class:`SsrmsCompareError` line or
returns finite joints; and ``found`` is never claimed outside the joint limits or far from the
target (checked here with FK, independently of the method's own bookkeeping).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from independent_fk import ssrms_tool_pose
from scipy.spatial.transform import Rotation

from ssrms_compare.errors import SsrmsCompareError
from ssrms_compare.methods import make_method, method_names
from ssrms_compare.methods._guard import (
    FOUND_POSITION_TOLERANCE_M,
    FOUND_ROTATION_TOLERANCE_RAD,
    LIMIT_TOLERANCE_RAD,
)
from ssrms_compare.model.poses import orientation_error

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "8"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=not os.environ.get("FUZZ_RANDOM"),
)
SEED = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])

NEAR = st.floats(-5.0, 5.0)  # the SSRMS reaches 4.4 m from its first joint
COORDINATE = st.one_of(
    NEAR,
    NEAR,
    NEAR,
    st.sampled_from([0.0, 40.7, -50.0, 1e3, -4e3, 1e6, 1e50, -1e200, 1e308]),
)
JOINT = st.one_of(
    st.floats(-5.0, 5.0), st.sampled_from([0.0, math.pi, -4.7123889, 7.0, -100.0, 1e6, 1e300])
)


@st.composite
def targets(draw) -> pin.SE3:
    xyz = np.array([draw(COORDINATE) for _ in range(3)])
    quat = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(4)])
    if np.linalg.norm(quat) < 1e-3:
        quat = np.array([1.0, 0.0, 0.0, 0.0])
    quat /= np.linalg.norm(quat)
    rotation = pin.Quaternion(quat[0], quat[1], quat[2], quat[3]).normalized().matrix()
    return pin.SE3(rotation, xyz)


#: What the fuzz tests saw, per test: examples run, results found, results not found.
COUNTS: dict[str, int] = {}


def _count(name: str) -> None:
    COUNTS[name] = COUNTS.get(name, 0) + 1


def _check(robot, target, result) -> None:
    q = np.asarray(result.q, dtype=float)
    assert q.shape == (robot.nq,) and np.all(np.isfinite(q)), q
    if result.found:
        _count("found")
        assert robot.within_limits(q, LIMIT_TOLERANCE_RAD)
        reached = robot.fk(q)
        if robot.name == "ssrms":  # the tool pose by the hand-written D-H chain, not the URDF
            by_hand = ssrms_tool_pose(q)
            np.testing.assert_allclose(reached.homogeneous, by_hand, atol=1e-9)
            reached = pin.SE3(by_hand[:3, :3], by_hand[:3, 3])
        assert np.linalg.norm(reached.translation - target.translation) <= (
            FOUND_POSITION_TOLERANCE_M
        )
        rotation = Rotation.from_matrix(target.rotation @ reached.rotation.T).magnitude()
        assert rotation <= FOUND_ROTATION_TOLERANCE_RAD
        assert orientation_error(target, reached) == pytest.approx(rotation, abs=1e-9)
    else:
        _count("not_found")
        assert result.extras.get("reason")


def _counted(run) -> dict[str, int]:
    before = dict(COUNTS)
    run()
    return {k: v - before.get(k, 0) for k, v in COUNTS.items()}


#: Targets the arm reaches: FK of a configuration within the limits (a share of every sample).
@st.composite
def reachable(draw) -> pin.SE3:
    q = [draw(st.floats(-3.0, 3.0)) for _ in range(7)]
    T = ssrms_tool_pose(q)
    return pin.SE3(T[:3, :3], T[:3, 3])


def _one_line(exc: SsrmsCompareError) -> None:
    assert str(exc) and "\n" not in str(exc)


def _methods(robot_name: str) -> list[str]:
    from ssrms_compare.methods import get_method_class

    robots = {"ssrms": "ssrms", "panda": "panda"}
    from ssrms_compare.experiment import load_robot

    robot = load_robot(robots[robot_name])
    return [n for n in method_names() if get_method_class(n).not_applicable_reason(robot) is None]


@pytest.mark.slow
@pytest.mark.parametrize("name", _methods("ssrms"))
def test_solve_and_step_with_extreme_targets_and_seeds(ssrms, name):
    method = make_method(name, ssrms)

    @FUZZ
    @given(
        target=st.one_of(targets(), reachable()),
        seed=st.one_of(st.lists(JOINT, min_size=7, max_size=7), st.just(list(SEED))),
    )
    def run(target, seed):
        _count("examples")
        seed = np.array(seed)
        if method.NEEDS_PREPARE:
            try:
                method.prepare([ssrms.fk(SEED)], SEED)
            except SsrmsCompareError as exc:
                _one_line(exc)
        try:
            _check(ssrms, target, method.solve(target, seed))
        except SsrmsCompareError as exc:
            _one_line(exc)
        try:
            method.reset(seed)
            _check(ssrms, target, method.step(target, 0.1))
        except SsrmsCompareError as exc:
            _one_line(exc)

    counts = _counted(run)
    assert counts["examples"] >= EXAMPLES
    # Every example ends in a checked result or a one-line error; some results are checked.
    assert counts.get("found", 0) + counts.get("not_found", 0) > 0


@pytest.mark.parametrize("name", _methods("panda"))
def test_panda_methods_with_extreme_targets(panda, name):
    method = make_method(name, panda)
    examples = max(EXAMPLES // 2, 3)

    @settings(FUZZ, max_examples=examples)
    @given(target=targets())
    def run(target):
        _count("examples")
        try:
            _check(panda, target, method.solve(target, np.zeros(7)))
        except SsrmsCompareError as exc:
            _one_line(exc)

    counts = _counted(run)
    assert counts["examples"] >= examples
    assert counts.get("found", 0) + counts.get("not_found", 0) > 0


def test_far_targets_are_invalid_for_every_method(ssrms):
    """> 1000 x the reach bound: InvalidInputError, before the method runs."""
    from ssrms_compare.errors import InvalidInputError
    from ssrms_compare.ik_han.reach import reach_bound_m

    limit = 1e3 * reach_bound_m(ssrms)
    base = ssrms.fk(np.zeros(7))  # any rotation
    for name in _methods("ssrms"):
        method = make_method(name, ssrms)
        with pytest.raises(InvalidInputError, match="times its reach"):
            method.solve(pin.SE3(base.rotation, np.array([1e308, 1e308, 1e308])), SEED)
        with pytest.raises(InvalidInputError, match="times its reach"):
            method.solve(pin.SE3(base.rotation, np.array([0.0, 0.0, 1.01 * limit])), SEED)


def test_the_reach_bound_holds(ssrms, panda, rng):
    """No configuration puts the tool farther from the first joint than the reach bound."""
    from ssrms_compare.ik_han.reach import reach_bound_m
    from ssrms_compare.study.chains import synthetic_chain

    for robot in (ssrms, panda, synthetic_chain(40)):
        data = robot.new_data()
        pin.forwardKinematics(robot.model, data, pin.neutral(robot.model))
        base = data.oMi[1].translation.copy()
        bound = reach_bound_m(robot)
        far = max(
            np.linalg.norm(
                robot.fk(rng.uniform(robot.lower_rad, robot.upper_rad)).translation - base
            )
            for _ in range(2000)
        )
        assert far <= bound
        if robot.name in ("ssrms", "panda"):  # and it is not a loose bound for a real arm
            assert far > 0.5 * bound
        # the base origin read from the placements is FK's of the neutral configuration
        from ssrms_compare.ik_han.reach import base_origin_m

        assert base_origin_m(robot) == tuple(float(v) for v in base)
