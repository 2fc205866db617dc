"""The candidate score of ``ik_han/fitness.py`` (eqs. (40)-(50)), one call at a time, by hand.

Written for the mutants of ``ik_han/fitness.py`` that survived (scripts/mutation.py,
docs/testing.md): the fitness test of ``test_independent.py`` is a free motion, so the
obstacle task X2 (both distance models, the collision status, lambda2), the nearest-
configuration score and the joints-at-risk path were not run. Each test here calls
:func:`fitness.evaluate` directly (fast in pure Python, ``NUMBA_DISABLE_JIT=1``) and checks it
against a computation that is not the package's: the joint angles by the hand D-H chain of
``independent_fk.py``, X1, X3, X4 from Pinocchio's joint axes (``test_independent._hand_tasks``),
the exact-model distances by coal, the paper's box by hand from Pinocchio's frames, the
penalty (45)-(47) and the sum (41) with the paper's weights written out here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from independent_fk import ssrms_tool_pose
from test_independent import _hand_tasks

from ssrms_compare.ik_han import fitness, solver, tasks
from ssrms_compare.ik_han import geometry as geo
from ssrms_compare.ik_han.layout import (
    F_ANY_AT_RISK,
    F_AT_RISK,
    F_CHECK_LIMITS,
    F_CONTINUOUS,
    INFO_COUNT,
    KIND_FITNESS,
    KIND_NEAREST,
    STATUS_COLLISION,
    STATUS_JOINT_LIMITS,
    solver_constants,
)
from ssrms_compare.model.collision import ClearanceQuery, SphereObstacle
from ssrms_compare.model.dh import BOOM_RADIUS_M
from ssrms_compare.model.paper import THETA_INI

#: lambda1..lambda4 of Section V, as printed.
LAMBDA = (0.09, 0.89, 0.01, 0.009)
XI0 = BOOM_RADIUS_M  # collision distance [m]: the boom radius
XI = 0.05  # safety margin [m]
Q_PREV = np.array(THETA_INI)
#: The target is FK(theta_ini + STEP) [rad].
STEP = np.array([0.05, -0.04, 0.03, 0.02, -0.05, 0.04, 0.03])
C3, C4, C6 = 1.5, 0.2265, 0.24  # Section V [m]


def _penalty(d):
    """Eqs. (45)-(47): 0 beyond xi0 + xi, inf at contact, 1/(d - xi0)^2 - 1/xi^2 between."""
    if d >= XI0 + XI:
        return 0.0
    if d <= XI0:
        return math.inf
    return 1.0 / (d - XI0) ** 2 - 1.0 / XI**2


def _wrap(delta):
    """delta in [-pi, pi)."""
    return (delta + math.pi) % (2 * math.pi) - math.pi


class _Scene:
    """The arrays of a direct call of :func:`fitness.evaluate`, target FK(q_prev + STEP)."""

    def __init__(
        self,
        robot,
        obstacles=(),
        *,
        exact=True,
        x2=True,
        x3_abs=False,
        continuous=True,
        tasks_on=None,
        q_prev=Q_PREV,
        step=STEP,
    ):
        k = geo.kinematic_constants(robot)
        self.robot, self.base = robot, k.base
        self.pose = robot.fk(q_prev + step)
        constants = solver_constants(
            k.c,
            weights=LAMBDA,
            tasks_on=(True, x2, True, True) if tasks_on is None else tasks_on,
            exact=exact,
            collision_distance_m=XI0,
            safety_margin_m=XI,
            x3_both_signs=x3_abs,
        )
        self.lower, self.upper = k.lower.copy(), k.upper.copy()
        capsules = tasks.capsule_array(robot)
        array = tasks.obstacle_array(tuple(obstacles), k.base, k.base_origin)
        self.problem = (constants, k.fixed, k.offsets, self.lower, self.upper, capsules, array)
        self.work = fitness.workspace(array.shape[0], capsules.shape[0], 0)
        H = k.to_frame0(self.pose.homogeneous)
        self.target, self.branch, has_circle = solver._target(
            H, q_prev, continuous, self.problem, self.work, np.empty(INFO_COUNT)
        )
        assert has_circle

    def score(self, delta, branch=None, report=True, kind=KIND_FITNESS, target=None):
        branch = self.branch if branch is None else branch
        target = self.target if target is None else target
        f, status = fitness.evaluate(kind, delta, branch, report, target, self.problem, self.work)
        return float(f), int(status)

    @property
    def q(self):
        return self.work[5].copy()

    @property
    def tasks(self):
        return self.work[8].copy()

    @property
    def distances(self):
        return self.work[6].copy()

    def dirty(self):
        """Score another candidate on another branch: the scratch arrays then hold other values."""
        self.score(2.0, branch=self.branch ^ 7, report=True)


def _check_pose(q, pose):
    np.testing.assert_allclose(ssrms_tool_pose(q), pose.homogeneous, rtol=0, atol=1e-9)


def test_free_candidates_are_the_closed_form_and_eqs_40_49_50_by_hand(ssrms):
    """No obstacle, every branch and azimuths on both sides of the window (delta + 2 pi is the
    same candidate): the joints reproduce the target by the hand D-H chain and stay within pi
    of q_prev; X1 = wrap(delta)^2 is the turn of e_o about O6 - O1 from q_prev's; X3, X4 by
    hand; fitness = 0.09 X1 + 0.01 X3 + 0.009 X4; the score without the report is the same."""
    scene = _Scene(ssrms)
    for delta in (-2.5, -0.4, 0.3, 0.3 + 2 * math.pi, 3.0 - 2 * math.pi, 2.9):
        for branch in range(8):
            f, status = scene.score(delta, branch)
            assert status == 0  # this target: every branch feasible, within the limits
            q = scene.q
            _check_pose(q, scene.pose)
            assert np.all(np.abs(q - Q_PREV) <= math.pi + 1e-12)  # tracking: continuous
            x1, x3, x4 = _hand_tasks(ssrms, q, Q_PREV)
            assert x1 == pytest.approx(_wrap(delta) ** 2, rel=1e-9)
            np.testing.assert_allclose(scene.tasks, [x1, 0.0, x3, x4], rtol=1e-9, atol=1e-15)
            expected = LAMBDA[0] * x1 + LAMBDA[2] * x3 + LAMBDA[3] * x4
            assert f == pytest.approx(expected, rel=1e-12)
            scene.dirty()
            assert scene.score(delta, branch, report=False) == (f, 0)


def _boom(robot, q):
    """The first boom's axis (O3 to O3 + c3 x3, D-H frame 3), e_o and a unit normal to both."""
    frame3 = robot.joint_frames(q)[2]
    start, x3, e_o = frame3.translation, frame3.rotation[:, 0], frame3.rotation[:, 2]
    side = np.cross(x3, e_o)
    return start, start + C3 * x3, e_o, side / np.linalg.norm(side)


def _near_arm_obstacles(robot, q):
    """Spheres beside the first boom on either side, and one far away (world) [m]."""
    start, end, e_o, side = _boom(robot, q)
    middle = 0.5 * (start + end)
    return (
        SphereObstacle(tuple(middle + 0.27 * side), 0.12, "beside"),  # d = 0.15: active
        SphereObstacle(tuple(middle - 0.40 * side), 0.10, "other side"),  # d = 0.30: inactive
        SphereObstacle(tuple(end + 3.0 * e_o), 0.2, "far"),
    )


def test_exact_x2_is_eq_47_of_the_coal_distances_with_lambda2(ssrms):
    """The exact model: each d_i is coal's capsule-sphere clearance + xi0 (the capsule
    radius), X2 = sum of (45)-(47), fitness (41) = 0.09 X1 + 0.89 X2 + 0.01 X3 + 0.009 X4; the
    fast score (frames only up to the points) is the same."""
    q_star = _solution(ssrms, 0.3)
    obstacles = _near_arm_obstacles(ssrms, q_star)
    scene = _Scene(ssrms, obstacles)
    f, status = scene.score(0.3)
    assert status == 0
    np.testing.assert_allclose(scene.q, q_star, rtol=0, atol=1e-12)
    clearance = ClearanceQuery(ssrms, obstacles)(q_star)
    d = [
        min(p.distance_m for p in clearance.pairs if p.obstacle == ob.name) + XI0
        for ob in obstacles
    ]
    np.testing.assert_allclose(scene.distances, d, rtol=0, atol=1e-9)
    x2 = sum(_penalty(v) for v in d)
    assert 0.0 < x2 < math.inf and _penalty(d[1]) == 0.0 == _penalty(d[2])
    x1, x3, x4 = _hand_tasks(ssrms, q_star, Q_PREV)
    np.testing.assert_allclose(scene.tasks, [x1, x2, x3, x4], rtol=1e-9)
    expected = LAMBDA[0] * x1 + LAMBDA[1] * x2 + LAMBDA[2] * x3 + LAMBDA[3] * x4
    assert f == pytest.approx(expected, rel=1e-9)
    assert LAMBDA[1] * x2 > 10 * (LAMBDA[0] * x1 + LAMBDA[2] * x3)  # X2 dominates: lambda2 shows
    scene.dirty()
    assert scene.score(0.3, report=False) == pytest.approx((f, 0), rel=1e-12)


def _solution(robot, delta):
    """The joints of candidate (delta, q_prev's branch) of the free scene (checked by the hand
    chain in the free-candidate test)."""
    scene = _Scene(robot)
    assert scene.score(delta)[1] == 0
    return scene.q


def test_a_sphere_on_the_boom_is_a_collision_only_when_x2_is_a_task(ssrms):
    """A sphere cutting into the first boom (d < xi0): with X2 on, the candidate scores inf
    with the collision status (report or not); with X2 off the score is the free fitness and the
    report still gives X2 = inf and the distance."""
    q_star = _solution(ssrms, 0.3)
    start, end, e_o, _ = _boom(ssrms, q_star)
    obstacles = (SphereObstacle(tuple(0.5 * (start + end) + 0.1 * e_o), 0.05, "cut"),)
    d = ClearanceQuery(ssrms, obstacles)(q_star).min_distance_m + XI0
    assert d < XI0
    on = _Scene(ssrms, obstacles)
    assert on.score(0.3) == (math.inf, STATUS_COLLISION)
    assert on.tasks[1] == math.inf
    on.dirty()
    assert on.score(0.3, report=False) == (math.inf, STATUS_COLLISION)
    off = _Scene(ssrms, obstacles, x2=False)
    f, status = off.score(0.3)
    x1, x3, x4 = _hand_tasks(ssrms, q_star, Q_PREV)
    assert status == 0
    assert f == pytest.approx(LAMBDA[0] * x1 + LAMBDA[2] * x3 + LAMBDA[3] * x4, rel=1e-12)
    assert off.tasks[1] == math.inf and off.distances[0] == pytest.approx(d, abs=1e-9)
    off.dirty()
    assert off.score(0.3, report=False) == (f, 0)


def _box_distance(robot, q, centre):
    """Distance from a point to the paper's arm-plane box, by hand from Pinocchio's frames: the
    box O3 + u w_hat + v m_hat + t e_o, 0 <= u <= |w|, 0 <= v <= h, 0 <= t <= c4, with the
    triangle O3 - O4' - O5' (O4' = O3 + c3 x3, O5' = O5 - (c4 + c6) e_o) [m]."""
    frames = robot.joint_frames(q)
    e_o = frames[3].rotation[:, 2]
    o3 = frames[2].translation
    o4 = o3 + C3 * frames[2].rotation[:, 0]
    w = frames[4].translation - (C4 + C6) * e_o - o3
    w_hat = w / np.linalg.norm(w)
    m = (o4 - o3) - ((o4 - o3) @ w_hat) * w_hat
    axes = np.column_stack([w_hat, m / np.linalg.norm(m), e_o])
    upper = np.array([np.linalg.norm(w), np.linalg.norm(m), C4])
    local = axes.T @ (np.asarray(centre) - o3)
    return float(np.linalg.norm(local - np.clip(local, 0.0, upper))), axes, o3, upper


def test_paper_x2_is_the_distance_to_the_arm_plane_box(ssrms):
    """The paper model: spheres beyond each face of the box (both ends of u, v, t) are at the
    hand distance minus their radius; X2 and the fitness follow by (45)-(47) and (41)."""
    q_star = _solution(ssrms, 0.3)
    _, axes, o3, upper = _box_distance(ssrms, q_star, np.zeros(3))
    local_points = [
        (-0.20, 0.3, 0.1), (upper[0] + 0.15, 0.2, 0.1),  # beyond u = 0 and u = |w|
        (1.0, -0.25, 0.1), (1.0, upper[1] + 0.30, 0.05),  # beyond v = 0 and v = h
        (1.0, 0.2, -0.14), (1.2, 0.3, C4 + 0.5),  # beyond t = 0 and t = c4
        (1.0, 0.2, 0.1),  # inside
    ]  # fmt: skip
    centres = [o3 + axes @ np.array(p) for p in local_points]
    obstacles = tuple(SphereObstacle(tuple(c), 0.01, f"s{k}") for k, c in enumerate(centres))
    scene = _Scene(ssrms, obstacles, exact=False)
    f, status = scene.score(0.3)
    d = [_box_distance(ssrms, q_star, c)[0] - 0.01 for c in centres]
    assert status == STATUS_COLLISION and f == math.inf  # the one inside the box
    np.testing.assert_allclose(scene.distances, d, rtol=0, atol=1e-9)
    assert d[-1] == -0.01 and min(d[:-1]) > XI0
    without = _Scene(ssrms, obstacles[:-1], exact=False)
    f, status = without.score(0.3)
    x2 = sum(_penalty(v) for v in d[:-1])
    x1, x3, x4 = _hand_tasks(ssrms, q_star, Q_PREV)
    assert status == 0 and 0.0 < x2 < math.inf
    assert sum(_penalty(v) > 0.0 for v in d[:-1]) == 2  # the faces u = |w| and t = 0
    assert f == pytest.approx(
        LAMBDA[0] * x1 + LAMBDA[1] * x2 + LAMBDA[2] * x3 + LAMBDA[3] * x4, rel=1e-9
    )
    without.dirty()
    assert without.score(0.3, report=False) == pytest.approx((f, 0), rel=1e-12)


def test_x3_with_both_signs_of_e_o_by_hand(ssrms):
    """Option x3 = "abs": X3 = 1/min|e_b -+ e_o| + 1/min|e_e -+ e_o| from Pinocchio's axes."""
    scene = _Scene(ssrms, x3_abs=True)
    checked_minus = 0
    for delta in (-2.5, 0.3, 2.9):
        f, status = scene.score(delta)
        assert status == 0
        q = scene.q
        J = ssrms.jacobian(q)
        e_b, e_o = J[3:, 0], J[3:, 2]
        e_e = ssrms.fk(q).rotation[:, 2]
        near = [min(np.linalg.norm(a - e_o), np.linalg.norm(a + e_o)) for a in (e_b, e_e)]
        checked_minus += sum(np.linalg.norm(a + e_o) < np.linalg.norm(a - e_o) for a in (e_b, e_e))
        x1, _, x4 = _hand_tasks(ssrms, q, Q_PREV)
        x3 = 1.0 / near[0] + 1.0 / near[1]
        np.testing.assert_allclose(scene.tasks, [x1, 0.0, x3, x4], rtol=1e-9, atol=1e-15)
        assert f == pytest.approx(LAMBDA[0] * x1 + LAMBDA[2] * x3 + LAMBDA[3] * x4, rel=1e-12)
    assert checked_minus >= 1  # the + sign is the nearer one somewhere


def test_nearest_configuration_score_is_the_joint_distance_by_hand(ssrms):
    """KIND_NEAREST: the score is |q - q_ref| for the representation of every joint within the
    limits nearest q_ref (by hand: q_i + 2 pi k), with or without the report."""
    q_star = _solution(ssrms, 0.3)
    scene = _Scene(ssrms, continuous=False)
    H, circle, basis, _, flags = scene.target
    offsets = (
        [0.3, -0.2, 2 * math.pi - 0.1, 0.0, -2 * math.pi + 0.4, 0.1, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-3.0, 3.0, 1.0, -2.0, 0.5, 6.0, -6.0],
    )
    for offset in offsets:
        q_ref = q_star + np.array(offset)
        target = (H, circle, basis, q_ref, flags)
        expected = []
        for qi, ri in zip(q_star, q_ref, strict=True):
            turns = [qi + 2 * math.pi * k for k in range(-3, 4)]
            allowed = [t for t in turns if abs(t) <= 1.5 * math.pi]
            expected.append(min(allowed, key=lambda t, r=ri: abs(t - r)))
        cost, status = scene.score(0.3, kind=KIND_NEAREST, target=target)
        assert status == 0
        np.testing.assert_allclose(scene.q, expected, rtol=0, atol=1e-12)
        assert cost == pytest.approx(np.linalg.norm(np.array(expected) - q_ref), rel=1e-12)
        scene.dirty()
        assert scene.score(0.3, report=False, kind=KIND_NEAREST, target=target) == (cost, 0)
    _check_pose(q_star, scene.pose)


def test_joints_at_risk_are_checked_only_when_flagged(ssrms):
    """The fast score checks the joints flagged at risk (when limits are checked at all):
    joint 3's limits moved to a window 2 pi above its solution refuse the candidate while
    tracking (its continuation is outside), allow it without continuity (+2 pi is inside), and
    do not matter when joint 3 is not flagged or limits are not checked."""
    q_star = _solution(ssrms, 0.3)
    scene = _Scene(ssrms)
    free_f, _ = scene.score(0.3, report=False)
    scene.lower[2] = q_star[2] + 2 * math.pi - 0.01
    scene.upper[2] = q_star[2] + 2 * math.pi + 0.01
    H, circle, basis, q_prev, _ = scene.target

    def flags(*, continuous=True, any_at_risk=True, check=True, at_risk=(2,)):
        out = np.zeros(10)
        out[F_CONTINUOUS] = float(continuous)
        out[F_ANY_AT_RISK] = float(any_at_risk)
        out[F_CHECK_LIMITS] = float(check)
        for i in at_risk:
            out[F_AT_RISK + i] = 1.0
        return (H, circle, basis, q_prev, out)

    assert scene.score(0.3, report=False, target=flags()) == (math.inf, STATUS_JOINT_LIMITS)
    assert scene.score(0.3, report=True, target=flags(at_risk=())) == (
        math.inf,
        STATUS_JOINT_LIMITS,
    )  # the report computes every joint
    for fine in (
        flags(continuous=False),
        flags(at_risk=(0, 1, 3, 4, 5, 6)),
        flags(check=False),
        flags(any_at_risk=False),
    ):
        scene.dirty()
        assert scene.score(0.3, report=False, target=fine) == (free_f, 0)
    f, status = scene.score(0.3, report=True, target=flags(continuous=False))
    assert (f, status) == (free_f, 0)
    assert scene.q[2] == pytest.approx(q_star[2] + 2 * math.pi, abs=1e-12)


@pytest.mark.parametrize(
    "tasks_on",
    [(True, False, True, False), (True, False, False, True), (True, False, False, False)],
)
def test_only_the_tasks_switched_on_enter_the_fitness(ssrms, tasks_on):
    """With X3 or X4 (or both) off the fitness (41) is the sum over the tasks that are on, with
    or without the report; the report still gives every X."""
    scene = _Scene(ssrms, tasks_on=tasks_on)
    for delta in (-2.5, 0.3, 2.9):
        f, status = scene.score(delta)
        assert status == 0
        x = _hand_tasks(ssrms, scene.q, Q_PREV)
        np.testing.assert_allclose(scene.tasks, [x[0], 0.0, x[1], x[2]], rtol=1e-9, atol=1e-15)
        on = [(LAMBDA[0], x[0])] + [
            (LAMBDA[k], value) for k, value in ((2, x[1]), (3, x[2])) if tasks_on[k]
        ]
        expected = sum(weight * value for weight, value in on)
        assert f == pytest.approx(expected, rel=1e-12)
        scene.dirty()
        assert scene.score(delta, report=False) == pytest.approx((expected, 0), rel=1e-12)


def test_the_fast_feasibility_is_the_full_closed_forms_near_the_reach(ssrms):
    """A target with the arm nearly straight (joint 4 at 0.15 rad): part of the circle is out of
    reach. The score without the report (the first half of the closed form only, from the wrist
    point O6) has the status of the full closed form for every azimuth and branch."""
    q_far = Q_PREV.copy()
    q_far[3] = 0.15
    scene = _Scene(ssrms, q_prev=q_far, step=np.zeros(7))
    statuses = set()
    for delta in np.linspace(-math.pi, math.pi, 24, endpoint=False):
        for branch in range(8):
            full = scene.score(delta, branch)
            scene.dirty()
            assert scene.score(delta, branch, report=False) == pytest.approx(full, rel=1e-12)
            assert (full[0] == math.inf) == (full[1] != 0)
            statuses.add(full[1])
    assert {0, 3} <= statuses  # feasible and out of reach both occur
