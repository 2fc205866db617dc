"""The closed form of IK-HAN (ik_han.closed_form, forward, limits, geometry; ik_han.queries).

Complete, exact, and without NaN where singular.

The independent references are the configurations the targets were made from (completeness),
Pinocchio's forward kinematics of the URDF (exactness) and a plain-numpy rebuild of the circle.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import InvalidInputError
from ssrms_compare.ik_han import closed_form as cf
from ssrms_compare.ik_han import forward, limits
from ssrms_compare.ik_han import geometry as geo
from ssrms_compare.ik_han import queries as analytic

TWO_PI = 2.0 * math.pi


def wrapped_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Largest joint difference modulo 2 pi [rad]."""
    return float(np.max(np.abs((a - b + math.pi) % TWO_PI - math.pi)))


def all_branches(
    constants, target: pin.SE3, e_o: np.ndarray
) -> list[tuple[np.ndarray | None, int]]:
    """The 8 branches through the compiled functions, the constants built once (fast loop).

    The kernels work in D-H frame 0: the world target and e_o are turned into it (``B^T``).
    """
    H = constants.to_frame0(target.homogeneous)
    e_o = np.ascontiguousarray(constants.base.T @ e_o)
    frames, origins, plane = np.empty((8, 3, 3)), np.empty((8, 3)), np.empty(17)
    cf.prepare_frames(H, constants.c, frames, origins)
    out = []
    for branch in range(8):
        status = int(cf.branch_frames(e_o, branch, H, constants.c, frames, origins, plane))
        if status:
            out.append((None, status))
            continue
        q = np.empty(7)
        cf.joint_angles(frames, constants.fixed, q)
        out.append((q, status))
    return out


def pose_error(robot, q: np.ndarray, target: pin.SE3) -> tuple[float, float]:
    reached = robot.fk(q)
    position = float(np.linalg.norm(reached.translation - target.translation))
    rotation = float(np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation)))
    return position, rotation


@pytest.fixture(scope="module", params=["ssrms", "ssrms-table1"])
def ssrms(request):
    """Both readings of Table 1: every test of this module runs on each."""
    from ssrms_compare.model.robot import load_ssrms, load_ssrms_table1

    return load_ssrms() if request.param == "ssrms" else load_ssrms_table1()


def params(robot) -> dict[str, float]:
    """c0..c8 of the robot [m]."""
    return {f"c{i}": robot.ssrms.c(i) for i in range(9)}


@pytest.fixture(scope="module")
def constants(ssrms):
    return geo.kinematic_constants(ssrms)


def test_completeness_one_branch_returns_the_configuration(ssrms, constants):
    """>= 2000 random q: with T = FK(q) and q's own e_o, one of the 8 branches returns q."""
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(2000):
        q = ssrms.random_q(rng)
        target = ssrms.fk(q)
        e_o = ssrms.elbow_orientation(q)
        solutions = all_branches(constants, target, e_o)
        gaps = [wrapped_gap(s, q) for s, _ in solutions if s is not None]
        best = min(gaps)
        worst = max(worst, best)
        # branch_of names the branch that returns q
        s_own, _ = solutions[geo.branch_of(ssrms, q)]
        assert s_own is not None and wrapped_gap(s_own, q) == best
    assert worst < 1e-9


def test_every_feasible_branch_and_azimuth_is_exact(ssrms, constants):
    """FK of every feasible (azimuth, branch) solution equals the target to 1e-9 m / rad."""
    rng = np.random.default_rng(4)
    worst_position = worst_rotation = 0.0
    feasible = 0
    for _ in range(120):
        target = ssrms.fk(ssrms.random_q(rng))
        circle = geo.elbow_circle(ssrms, target)
        assert circle is not None
        for azimuth in np.linspace(0.0, TWO_PI, 24, endpoint=False):
            e_o = circle.orientation(azimuth)
            for q, status in all_branches(constants, target, e_o):
                if q is None:
                    assert status in cf.STATUS_TEXT
                    continue
                feasible += 1
                position, rotation = pose_error(ssrms, q, target)
                worst_position = max(worst_position, position)
                worst_rotation = max(worst_rotation, rotation)
    assert feasible > 5000
    assert worst_position < 1e-9
    assert worst_rotation < 1e-9


def test_circle_satisfies_eq_31_and_the_paper_reference(ssrms):
    """Every e_o(phi) is unit with (O6 - O1) . e_o = c2 + c4 + c6 (numpy rebuild of O6)."""
    c = params(ssrms)
    B = ssrms.ssrms.base_rotation
    rng = np.random.default_rng(5)
    for _ in range(50):
        target = ssrms.fk(ssrms.random_q(rng))
        o6 = target.translation - c["c8"] * target.rotation[:, 2]
        p16 = o6 - c["c0"] * ssrms.ssrms.base_axis
        circle = geo.elbow_circle(ssrms, target)
        assert circle.wrist_distance_m == pytest.approx(np.linalg.norm(p16), abs=1e-14)
        # the paper's reference [p_y, -p_x, 0] (normalised) in frame 0, perpendicular to the axis
        p0 = B.T @ p16
        expected_reference = B @ np.array([p0[1], -p0[0], 0.0]) / np.hypot(p0[0], p0[1])
        np.testing.assert_allclose(circle.reference, expected_reference, atol=1e-14)
        for phi in rng.uniform(0, TWO_PI, 10):
            e_o = circle.orientation(phi)
            assert np.linalg.norm(e_o) == pytest.approx(1.0, abs=1e-14)
            assert p16 @ e_o == pytest.approx(c["c2"] + c["c4"] + c["c6"], abs=1e-13)
            assert circle.azimuth(e_o) == pytest.approx(phi, abs=1e-12)


def test_forward_frames_equal_pinocchio(ssrms, constants):
    rng = np.random.default_rng(6)
    frames, origins = np.empty((8, 3, 3)), np.empty((8, 3))
    B = constants.base  # the kernels' frames are in D-H frame 0
    for _ in range(100):
        q = ssrms.random_q(rng)
        forward.forward_frames(q, constants.fixed, constants.offsets, frames, origins)
        for i, pose in enumerate(ssrms.joint_frames(q)[:7], start=1):
            np.testing.assert_allclose(B @ frames[i], pose.rotation, atol=1e-14)
            np.testing.assert_allclose(B @ origins[i], pose.translation, atol=1e-14)


@pytest.mark.parametrize(
    ("joint", "value", "status"),
    [
        (1, 0.0, cf.STATUS_SHOULDER_SINGULAR),  # q2 = 0: e_o = e_b
        (1, math.pi, cf.STATUS_SHOULDER_SINGULAR),  # q2 = pi: e_o = -e_b
        (5, 0.0, cf.STATUS_WRIST_SINGULAR),  # q6 = 0: e_o = e_e
    ],
)
def test_singular_orientation_is_a_status_and_its_neighbours_are_exact(
    ssrms, constants, joint, value, status
):
    rng = np.random.default_rng(7)
    q = ssrms.random_q(rng)
    q[joint] = value
    target = ssrms.fk(q)
    e_o = ssrms.elbow_orientation(q)
    e_b = ssrms.ssrms.base_axis
    axis = e_b if status == cf.STATUS_SHOULDER_SINGULAR else target.rotation[:, 2]
    assert abs(abs(e_o @ axis) - 1.0) < 1e-12
    for solution, got in geo.solve_all_branches(ssrms, target, e_o):
        assert solution is None
        assert got == status
    # just off the singular point: feasible, finite and exact
    circle = geo.elbow_circle(ssrms, target)
    phi = circle.azimuth(e_o)
    checked = 0
    for offset in (1e-3, 1e-6, -1e-7):
        for q_sol, got in all_branches(constants, target, circle.orientation(phi + offset)):
            if q_sol is None:
                assert got in (cf.STATUS_OUT_OF_REACH, cf.STATUS_FOLDED)
                continue
            assert np.all(np.isfinite(q_sol))
            position, rotation = pose_error(ssrms, q_sol, target)
            assert position < 1e-9
            assert rotation < 1e-9
            checked += 1
    assert checked >= 3


def test_no_circle_and_open_triangle_are_reported_not_nan(ssrms, constants):
    c = params(ssrms)
    # wrist point O6 on the shoulder point O1: no elbow orientation satisfies eq. (31)
    o1 = c["c0"] * ssrms.ssrms.base_axis
    at_shoulder = pin.SE3(np.eye(3), o1 + np.array([0.0, 0.0, c["c8"]]))
    assert geo.elbow_circle(ssrms, at_shoulder) is None
    # 10 m away: a circle, but the elbow triangle never closes
    far = pin.SE3(np.eye(3), np.array([10.0, 0.0, 0.0]))
    circle = geo.elbow_circle(ssrms, far)
    assert circle is not None
    for phi in np.linspace(0, TWO_PI, 36, endpoint=False):
        for q, status in all_branches(constants, far, circle.orientation(phi)):
            assert q is None
            assert status in (cf.STATUS_OUT_OF_REACH, cf.STATUS_SHOULDER_SINGULAR)


def test_branch_signs_and_bad_branch(ssrms):
    assert geo.branch_signs(0) == (1, 1, 1)
    assert geo.branch_signs(5) == (-1, 1, -1)
    with pytest.raises(InvalidInputError, match="branch must be in 0..7, got 8"):
        geo.branch_signs(8)
    target = ssrms.fk(np.full(7, 0.4))
    with pytest.raises(InvalidInputError, match="e_o must be a finite unit 3-vector"):
        geo.solve_branch(ssrms, target, np.array([1.0, 1.0, 0.0]), 0)


def test_representation_rules():
    lower, upper = -1.5 * math.pi, 1.5 * math.pi
    # relaxed: the representation within limits nearest the reference
    assert limits.representation(3.0, -3.0, lower, upper, False) == pytest.approx(3.0 - TWO_PI)
    # continuous: within pi of the reference, else not allowed (nan)
    assert limits.representation(3.0, -3.0, lower, upper, True) == pytest.approx(3.0 - TWO_PI)
    assert math.isnan(limits.representation(1.4, -4.6, lower, upper, True))  # -4.88 < lower
    assert limits.representation(1.4, -4.6, lower, upper, False) == pytest.approx(1.4)


def test_model_analytic_answers_what_the_configuration_was(ssrms):
    """ik_han.queries on T = FK(q): e_o(q) is on the circle, q's branch returns q, q is nearest."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = ssrms.random_q(rng)
        target = ssrms.fk(q)
        e_o = ssrms.elbow_orientation(q)
        circle = analytic.elbow_circle(ssrms, target)
        assert circle is not None
        assert np.linalg.norm(circle.orientation(circle.azimuth(e_o)) - e_o) < 1e-12
        solutions = analytic.all_branch_solutions(ssrms, target, e_o)
        assert len(solutions) == 8
        own, status = solutions[analytic.branch_of(ssrms, q)]
        assert status == cf.STATUS_FEASIBLE and own is not None
        assert wrapped_gap(own, q) < 1e-9
        for solution, _ in solutions:
            if solution is not None:
                assert max(pose_error(ssrms, solution, target)) < 1e-9
        assert analytic.unreachable_reason(ssrms, target) is None
        assert np.max(np.abs(analytic.nearest_configuration(ssrms, target, q) - q)) < 1e-7
    far = pin.SE3(np.eye(3), np.array([10.0, 0.0, 0.0]))
    reason = analytic.unreachable_reason(ssrms, far)
    assert reason is not None and "no feasible elbow orientation" in reason
