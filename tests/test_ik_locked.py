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

from ssrms_compare import InvalidInputError, SolverNotInstalledError, make_method
from ssrms_compare.model.analytic import branch_of
from ssrms_compare.model.robot import Robot, SsrmsGeometry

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


def _fitness(robot, q, target, delta):
    """X1 + X3 + X4 of the paper's weights, recomputed from Pinocchio's frames."""
    e_o = robot.elbow_orientation(q)
    e_e = target.rotation[:, 2]
    e_b = np.array([0.0, 1.0, 0.0])
    x3 = 1.0 / min(np.linalg.norm(e_b - e_o), np.linalg.norm(e_b + e_o)) + 1.0 / min(
        np.linalg.norm(e_e - e_o), np.linalg.norm(e_e + e_o)
    )
    x4 = float(((e_b + e_e) @ e_o) ** 2)
    return 0.09 * delta**2 + 0.01 * x3 + 0.009 * x4


@requires_eaik
@pytest.mark.parametrize("locked_joint", [1, 7])
def test_solve_is_exact_within_limits_and_reports_its_fitness(ssrms, locked_joint):
    rng = np.random.default_rng(31 + locked_joint)
    methods = [make_method(name, ssrms, locked_joint=locked_joint) for name in NAMES]
    index = locked_joint - 1
    for _ in range(6):
        q = ssrms.random_q(rng)
        target = ssrms.fk(q)
        seed = q + rng.normal(0.0, 0.05, 7)
        for method in methods:
            result = method.solve(target, seed)
            assert result.found, result.extras.get("reason")
            position, rotation = _errors(ssrms, result.q, target)
            assert position < EXACT and rotation < EXACT
            assert ssrms.within_limits(result.q)
            extras = result.extras
            assert extras["locked_joint"] == locked_joint
            assert extras["locked_angle_rad"] == result.q[index]
            delta = _wrapped(result.q[index] - seed[index])
            assert extras["X1"] == pytest.approx(delta**2, abs=1e-12)
            expected = _fitness(ssrms, result.q, target, delta)
            assert extras["fitness"] == pytest.approx(expected, rel=1e-9)
            assert extras["branch"] == branch_of(ssrms, result.q)
            assert extras["branch_switch"] == (extras["branch"] != branch_of(ssrms, seed))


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
    branch0 = branch_of(ssrms, q0)
    for k, target in enumerate(paper_segment(12)):
        result = method.step(target, 0.1)
        assert result.found
        position, rotation = _errors(ssrms, result.q, target)
        assert position < EXACT and rotation < EXACT
        assert ssrms.within_limits(result.q)
        assert np.max(np.abs(result.q - q_prev)) < math.pi  # every joint continues
        if name == "ik-locked-grid" and k > 0:  # the optimum moves little for 4.3 mm a step
            assert np.max(np.abs(result.q - q_prev)) < 0.02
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
    return Robot(model, ssrms.collision_model, "tool", "ssrms-narrow", ssrms=SsrmsGeometry())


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
    with pytest.raises(InvalidInputError, match="locked_joint must be 1 or 7, got 3"):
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


def _branches_over_the_turn(robot, arm, target, points):
    """Python scan: the branches with an exact solution at some value of the locked joint."""
    H = np.ascontiguousarray(target.homogeneous)
    found: dict[int, int] = {}
    for t in np.linspace(-math.pi, math.pi, points, endpoint=False):
        solutions, exact = arm.solve(H, t)
        for q in solutions[exact]:
            q = q.copy()
            q[arm.locked_index] = t
            b = branch_of(robot, q)
            found[b] = found.get(b, 0) + 1
    return found


@requires_eaik
@pytest.mark.slow
def test_a_needed_branch_switch_is_reported(ssrms):
    from ssrms_compare.methods.ik_locked import Locked6R

    rng = np.random.default_rng(47)
    arm = Locked6R(ssrms, 0)
    method = make_method("ik-locked", ssrms)
    switched = kept = 0
    for _ in range(40):
        target = ssrms.fk(ssrms.random_q(rng))
        present = _branches_over_the_turn(ssrms, arm, target, 90)
        missing = sorted(set(range(8)) - set(present))
        if not missing and kept >= 2:
            continue
        wanted = missing[0] if missing else max(present, key=present.get)
        seed = ssrms.random_q(rng)
        while branch_of(ssrms, seed) != wanted:
            seed = ssrms.random_q(rng)
        result = method.solve(target, seed)
        assert result.found
        if result.extras["branch_switch"]:
            assert result.extras["reconfigured"] and result.extras["branch"] != wanted
            # Independently: no value of q1 on a 3,600-point turn has a solution on that branch.
            assert wanted not in _branches_over_the_turn(ssrms, arm, target, 3600)
            switched += 1
        else:
            assert result.extras["branch"] == wanted
            kept += 1
        if switched >= 2 and kept >= 2:
            break
    assert switched >= 2 and kept >= 2


@requires_eaik
def test_x2_keeps_the_capsules_out_of_the_safety_margin(ssrms):
    from ssrms_compare import ClearanceQuery, SphereObstacle

    q0 = start_configuration(ssrms)
    # An obstacle 0.08 m from the arm's surface at the start, beside the elbow.
    elbow = ssrms.joint_frames(q0)[3].translation
    direction = np.cross(ssrms.elbow_orientation(q0), [0.0, 0.0, 1.0])
    centre = elbow + (0.11325 + 0.12) * direction / np.linalg.norm(direction)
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
            expected = 0.0 if clearance >= 0.1 else 1.0 / clearance**2 - 1.0 / 0.1**2
            assert result.extras["X2"] == pytest.approx(expected, rel=1e-6, abs=1e-6)
    assert min(clearances[3]) < 0.1 - 1e-3  # without X2 the arm enters the margin
    assert min(clearances[4]) > 0.1 - 1e-6  # with X2 it stays out (the optimum sits on it)
