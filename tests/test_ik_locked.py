"""The methods ik-locked and ik-locked-grid: exactness, limits, continuity, grid vs PSO, install.

References: Pinocchio FK (exactness), the tasks recomputed from Pinocchio's e_o and the target
(the fitness), the toolkit's ``branch_of`` (branch continuity), the robot's limits.
"""

from __future__ import annotations

import importlib
import importlib.util
import math

import numpy as np
import pinocchio as pin
import pytest
from baselines_helpers import paper_segment, start_configuration

from ssrms_compare import SolverNotInstalledError, make_method
from ssrms_compare.errors import UnknownOptionError
from ssrms_compare.ik_han.queries import branch_of
from ssrms_compare.model.robot import Robot

requires_eaik = pytest.mark.skipif(
    importlib.util.find_spec("eaik") is None,
    reason="EAIK is not installed: pip install 'ssrms_compare[eaik]'",
)
NAMES = ("ik-locked", "ik-locked-grid")
EXACT = 1e-9  # [m, rad]


def _errors(robot, q, target) -> tuple[float, float]:
    error = pin.log6(robot.fk(q).actInv(target)).vector
    return float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))


def _wrapped(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _fitness(robot, q, target, delta, x3_form="printed"):
    """X1 + X3 + X4 of the paper's weights, recomputed from Pinocchio's world frames.

    e_b is the joint-1 axis (z of D-H frame 1 in the world: -x in the paper frame, +y in the
    literal one), e_o the z axis of frame 4, e_e the target's z axis. X3 as eq. (49) prints
    it (``printed``) or each term with the nearer of +-e_o (``abs``).
    """
    e_b = robot.joint_frames(q)[0].rotation[:, 2]
    e_o = robot.elbow_orientation(q)
    e_e = target.rotation[:, 2]
    if x3_form == "printed":
        x3 = 1.0 / np.linalg.norm(e_b - e_o) + 1.0 / np.linalg.norm(e_e - e_o)
    else:
        x3 = 1.0 / min(np.linalg.norm(e_b - e_o), np.linalg.norm(e_b + e_o)) + 1.0 / min(
            np.linalg.norm(e_e - e_o), np.linalg.norm(e_e + e_o)
        )
    x4 = float(((e_b + e_e) @ e_o) ** 2)
    return 0.09 * delta**2 + 0.01 * x3 + 0.009 * x4


@requires_eaik
@pytest.mark.parametrize(("locked_joint", "x3_form"), [(1, "printed"), (7, "printed"), (1, "abs")])
def test_solve_is_exact_within_limits_and_reports_its_fitness(ssrms_any, locked_joint, x3_form):
    robot = ssrms_any
    rng = np.random.default_rng(31 + locked_joint)
    methods = [make_method(name, robot, locked_joint=locked_joint, x3=x3_form) for name in NAMES]
    index = locked_joint - 1
    for _ in range(6):
        q = robot.random_q(rng)
        target = robot.fk(q)
        seed = q + rng.normal(0.0, 0.05, 7)
        for method in methods:
            result = method.solve(target, seed)
            assert result.found, result.extras.get("reason")
            position, rotation = _errors(robot, result.q, target)
            assert position < EXACT and rotation < EXACT
            assert robot.within_limits(result.q)
            extras = result.extras
            assert extras["locked_joint"] == locked_joint
            assert extras["locked_angle_rad"] == result.q[index]
            delta = _wrapped(result.q[index] - seed[index])
            assert extras["X1"] == pytest.approx(delta**2, abs=1e-12)
            expected = _fitness(robot, result.q, target, delta, x3_form)
            assert extras["fitness"] == pytest.approx(expected, rel=1e-9)
            assert extras["branch"] == branch_of(robot, result.q)
            assert extras["branch_switch"] == (extras["branch"] != branch_of(robot, seed))


@requires_eaik
def test_grid_is_never_worse_than_the_pso(ssrms):
    rng = np.random.default_rng(41)
    pso = make_method("ik-locked", ssrms)
    grid = make_method("ik-locked-grid", ssrms)
    compared = 0
    for _ in range(8):
        q = ssrms.random_q(rng)
        target = ssrms.fk(q)
        seed = q + rng.normal(0.0, 0.2, 7)
        a, b = pso.solve(target, seed), grid.solve(target, seed)
        assert a.found and b.found
        if a.extras["reconfigured"] or b.extras["reconfigured"]:
            continue
        compared += 1
        assert b.extras["fitness"] <= a.extras["fitness"] + 1e-12
    assert compared >= 6


@requires_eaik
@pytest.mark.parametrize("name", NAMES)
def test_tracking_is_exact_continuous_and_keeps_the_branch(ssrms, name):
    method = make_method(name, ssrms)
    q0 = start_configuration(ssrms)
    method.reset(q0)
    q_prev = q0
    previous_change = math.inf
    branch0 = branch_of(ssrms, q0)
    for k, target in enumerate(paper_segment(12)):
        result = method.step(target, 0.1)
        assert result.found
        position, rotation = _errors(ssrms, result.q, target)
        assert position < EXACT and rotation < EXACT
        assert ssrms.within_limits(result.q)
        assert np.max(np.abs(result.q - q_prev)) < math.pi  # every joint continues
        # The start is not the fitness optimum: the grid's path approaches the optimum in steps
        # that shrink (X1 holds it back), then moves little for 7 mm a step.
        change = float(np.max(np.abs(result.q - q_prev)))
        if name == "ik-locked-grid":
            assert change < (0.15 if k < 6 else 0.01)
            assert change <= previous_change + 1e-3
        previous_change = change
        assert not result.extras["branch_switch"] and result.extras["branch"] == branch0
        assert result.solve_time_s > 0.0
        assert np.array_equal(method.q, result.q)
        q_prev = result.q


@requires_eaik
def test_same_seed_same_steps(ssrms):
    runs = []
    for _ in range(2):
        method = make_method("ik-locked", ssrms, seed=5)
        method.reset(start_configuration(ssrms))
        runs.append([method.step(t, 0.1).q for t in paper_segment(4)])
    assert all(np.array_equal(a, b) for a, b in zip(*runs, strict=True))


def _narrowed(ssrms, lower, upper) -> Robot:
    model = pin.Model(ssrms.model)
    model.lowerPositionLimit = np.asarray(lower, dtype=float)
    model.upperPositionLimit = np.asarray(upper, dtype=float)
    return Robot(model, ssrms.collision_model, "tool", "ssrms-narrow", ssrms=ssrms.ssrms)


@requires_eaik
def test_joint_limits_are_a_hard_rule(ssrms):
    robot = _narrowed(ssrms, np.full(7, -2.0), np.full(7, 2.0))
    method = make_method("ik-locked", robot)
    rng = np.random.default_rng(43)
    for _ in range(8):
        q = rng.uniform(-1.9, 1.9, 7)
        target = robot.fk(q)
        result = method.solve(target, q + rng.normal(0.0, 0.05, 7))
        assert result.found
        assert robot.within_limits(result.q)
        assert max(_errors(robot, result.q, target)) < EXACT


@requires_eaik
def test_unreachable_and_excluded_targets_fail_with_a_reason(ssrms):
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    method = make_method("ik-locked", ssrms)
    method.reset(q0)
    far = pin.SE3(np.eye(3), np.array([10.0, 0.0, 0.0]))
    result = method.step(far, 0.1)
    assert not result.found
    assert "no admissible value of the locked joint q1" in result.extras["reason"]
    assert "no exact 6R solution" in result.extras["reason"]
    assert np.array_equal(result.q, q0) and np.array_equal(method.q, q0)
    lower, upper = np.full(7, -4.7), np.full(7, 4.7)
    lower[3], upper[3] = -0.01, 0.01  # the elbow locked straight
    robot = _narrowed(ssrms, lower, upper)
    result = make_method("ik-locked-grid", robot).solve(
        ssrms.fk(np.array([0.3, 1.0, -0.5, 1.5, 0.4, -0.8, 0.2])), np.zeros(7)
    )
    assert not result.found and "joint outside its limits" in result.extras["reason"]


@requires_eaik
def test_bad_options(ssrms):
    with pytest.raises(UnknownOptionError, match=r"'locked_joint' must be one of \[1, 7\], got 3"):
        make_method("ik-locked", ssrms, locked_joint=3)


def test_without_eaik_the_method_says_what_to_install(ssrms, monkeypatch):
    real = importlib.import_module

    def no_eaik(name, *args, **kwargs):
        if name.startswith("eaik"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(importlib, "import_module", no_eaik)
    for name in NAMES:
        with pytest.raises(SolverNotInstalledError, match=r"pip install 'ssrms_compare\[eaik\]'"):
            make_method(name, ssrms)


def _admissible(robot, q) -> bool:
    """Every joint has a representation q_i + 2 pi k within its limits."""
    shifts = 2.0 * math.pi * np.arange(-3, 4)[:, None]
    values = q[None, :] + shifts
    inside = (values >= robot.lower_rad) & (values <= robot.upper_rad)
    return bool(np.all(inside.any(axis=0)))


def _branches_over_the_turn(robot, arm, target, points):
    """Python scan: the branches with an admissible exact solution at some locked value."""
    H = np.ascontiguousarray(target.homogeneous)
    found: dict[int, int] = {}
    for t in np.linspace(-math.pi, math.pi, points, endpoint=False):
        solutions, exact = arm.solve(H, t)
        for q in solutions[exact]:
            q = q.copy()
            q[arm.locked_index] = t
            if _admissible(robot, q):
                b = branch_of(robot, q)
                found[b] = found.get(b, 0) + 1
    return found


@requires_eaik
@pytest.mark.slow
def test_a_needed_branch_switch_is_reported(ssrms_any):
    """The elbow joint limited to (0.05, 3.09) rad: the branches of sin q4 < 0 are gone.

    (The elbow sign of IK-HAN's branch is the sign of sin q4, checked below.) A seed on such a
    branch must be reconfigured to a present one and report the switch; a seed on a present
    branch keeps it.
    """
    from ssrms_compare.methods.ik_locked import Locked6R

    lower, upper = np.full(7, -4.7), np.full(7, 4.7)
    lower[3], upper[3] = 0.05, 3.09
    robot = _narrowed(ssrms_any, lower, upper)
    rng = np.random.default_rng(47)
    arm = Locked6R(robot, 0)
    method = make_method("ik-locked", robot)
    switched = kept = 0
    for _ in range(4):
        target = robot.fk(robot.random_q(rng))
        present = _branches_over_the_turn(robot, arm, target, 90)
        assert present and all(b & 2 for b in present)  # elbow bit: sin q4 > 0
        wanted = int(rng.choice([b for b in range(8) if not b & 2]))  # a branch not present
        for seed_branch in (wanted, max(present, key=present.get)):
            seed = ssrms_any.random_q(rng)
            while branch_of(robot, seed) != seed_branch:
                seed = ssrms_any.random_q(rng)
            result = method.solve(target, seed)
            assert result.found
            assert max(_errors(robot, result.q, target)) < EXACT
            assert robot.within_limits(result.q)
            if seed_branch == wanted:
                assert result.extras["branch_switch"] and result.extras["reconfigured"]
                assert result.extras["branch"] in present
                # Independently: no value of q1 on a 1,440-point turn has one on that branch.
                assert wanted not in _branches_over_the_turn(robot, arm, target, 1440)
                switched += 1
            else:
                assert not result.extras["branch_switch"] and not result.extras["reconfigured"]
                assert result.extras["branch"] == seed_branch == branch_of(robot, result.q)
                kept += 1
    assert switched == 4 and kept == 4


@requires_eaik
def test_x2_keeps_the_capsules_out_of_the_safety_margin(ssrms):
    from ssrms_compare import ClearanceQuery, SphereObstacle

    q0 = start_configuration(ssrms)
    # An obstacle 0.08 m from the elbow's surface at the start, in the direction the elbow O4
    # moves along the segment without X2.
    free = make_method("ik-locked-grid", ssrms)
    free.reset(q0)
    for target in paper_segment(10):
        q_end = free.step(target, 0.1).q
    elbow = ssrms.joint_frames(q0)[3].translation
    direction = ssrms.joint_frames(q_end)[3].translation - elbow
    centre = elbow + (0.11325 + 0.04 + 0.08) * direction / np.linalg.norm(direction)
    sphere = SphereObstacle(tuple(centre), 0.04, "near_elbow")
    query = ClearanceQuery(ssrms, [sphere])  # coal: capsule surface to sphere surface
    assert 0.0 < query.min_distance(q0) < 0.1
    clearances = {}
    for tasks in (("X1", "X3", "X4"), ("X1", "X2", "X3", "X4")):
        method = make_method(
            "ik-locked-grid", ssrms, obstacles=[sphere], tasks=list(tasks), safety_margin_m=0.1
        )
        method.reset(q0)
        clearances[len(tasks)] = []
        for target in paper_segment(10):
            result = method.step(target, 0.1)
            assert result.found
            clearance = query.min_distance(result.q)
            clearances[len(tasks)].append(clearance)
            # X2 of eqs. (45-47) from coal's clearance (d - xi_0 = clearance), whatever the tasks.
            if clearance >= 0.1:
                expected = 0.0
            elif clearance <= 0.0:  # contact: X2 is infinite (the run without X2 may collide)
                expected = math.inf
            else:
                expected = 1.0 / clearance**2 - 1.0 / 0.1**2
            assert result.extras["X2"] == pytest.approx(expected, rel=1e-6, abs=1e-6)
    assert min(clearances[3]) < 0.1 - 1e-3  # without X2 the arm enters the margin
    assert min(clearances[4]) > 0.1 - 1e-6  # with X2 it stays out (the optimum sits on it)


@requires_eaik
@pytest.mark.parametrize("locked_index", [0, 6])
def test_batched_targets_and_solutions_are_the_single_calls_bit_for_bit(ssrms, locked_index):
    """The grid and each PSO generation use one batched EAIK call: the same numbers."""
    from ssrms_compare.methods.ik_locked import Locked6R

    arm = Locked6R(ssrms, locked_index)
    q = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
    H = ssrms.fk(q).homogeneous
    angles = [q[locked_index] + (-math.pi + j * math.tau / 97) for j in range(97)]
    targets = arm.targets(H, angles)
    assert all(np.array_equal(targets[k], arm.target(H, a)) for k, a in enumerate(angles))
    many = arm.solve_many(H, angles)
    for (q_many, exact_many), angle in zip(many, angles, strict=True):
        q_one, exact_one = arm.solve(H, angle)
        assert np.array_equal(q_many, q_one) and np.array_equal(exact_many, exact_one)
    # and they are solutions: the exact ones reach H with the locked joint at its angle
    q_many, exact_many = many[40]
    assert exact_many.any()
    for row in q_many[exact_many]:
        row = row.copy()
        row[locked_index] = angles[40]
        assert np.allclose(ssrms.fk(row).homogeneous, H, atol=1e-9)
