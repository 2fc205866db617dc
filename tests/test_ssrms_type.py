"""SSRMS-type arms from a URDF (issue 21): the structural check and the closed form on the class.

The arms are random SSRMS-type parameter sets written as URDFs in other frame conventions
(:mod:`ssrms_arms`): every link frame turned and shifted along its axis, axes along -z, x, -y
or anywhere, a mount joint and a tool transform, joints 3 and 5 of either sense. Only Pinocchio
reads the files, so the closed form is checked against the URDF's own FK; the solution sets
against EAIK's (built here from Pinocchio's joint axes, not from the extracted geometry).
"""

from __future__ import annotations

import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import MethodNotApplicableError, load_urdf, make_method
from ssrms_compare.ik_han.queries import all_branch_solutions, elbow_circle
from ssrms_compare.model.robot import load_ssrms, load_ssrms_table1
from ssrms_compare.model.ssrms_type import SsrmsTolerances

sys.path.insert(0, str(Path(__file__).parent))
from ssrms_arms import random_arm, write_arm

REPO = Path(__file__).resolve().parents[1]
HAS_EAIK = importlib.util.find_spec("eaik") is not None


def _wrapped(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _pose_gap(a: pin.SE3, b: pin.SE3) -> float:
    return float(
        max(np.linalg.norm(a.translation - b.translation), np.abs(a.rotation - b.rotation).max())
    )


# ----------------------------------------------------------------------------- verdicts
@pytest.mark.parametrize("file", ["ssrms.urdf", "ssrms_table1.urdf"])
def test_our_urdfs_are_ssrms_type_with_the_table_parameters(file):
    robot = load_urdf(REPO / "robots" / file, tool_frame="tool")
    builtin = load_ssrms() if file == "ssrms.urdf" else load_ssrms_table1()
    assert robot.ssrms is not None and robot.not_ssrms_reason is None
    assert builtin.ssrms is not None
    for i in range(9):
        assert robot.ssrms.c(i) == pytest.approx(builtin.ssrms.c(i), abs=1e-12)
    for row, ref in zip(robot.ssrms.table, builtin.ssrms.table, strict=True):
        assert row.alpha_rad == ref.alpha_rad
        assert _wrapped(np.array(row.theta_home_rad - ref.theta_home_rad)) == pytest.approx(
            0.0, abs=1e-12
        )
    np.testing.assert_allclose(robot.ssrms.base_rotation, builtin.ssrms.base_rotation, atol=1e-12)
    assert robot.ssrms.signs == (1,) * 7


def test_the_issue_example_runs_ik_han_on_the_urdf():
    robot = load_urdf(REPO / "robots" / "ssrms.urdf", tool_frame="tool")
    method = make_method("ik-han", robot)
    rng = np.random.default_rng(21)
    for _ in range(10):
        q = robot.random_q(rng)
        result = method.solve(robot.fk(q), q + 0.05)
        assert result.found
        assert _pose_gap(robot.fk(result.q), robot.fk(q)) < 1e-12


def test_panda_is_not_ssrms_type_and_says_why(panda):
    assert panda.ssrms is None
    assert panda.not_ssrms_reason.startswith("joints 3 and 4 are not parallel: 90°")
    with pytest.raises(MethodNotApplicableError, match="joints 3 and 4 are not parallel: 90°"):
        make_method("ik-han", panda)
    with pytest.raises(MethodNotApplicableError, match="not parallel"):
        make_method("ik-locked", panda)


def test_loading_and_checking_a_urdf_is_fast():
    path = REPO / "robots" / "ssrms.urdf"
    load_urdf(path, tool_frame="tool")
    start = time.perf_counter()
    for _ in range(5):
        load_urdf(path, tool_frame="tool")
    assert (time.perf_counter() - start) / 5 < 0.5  # a few ms on a quiet machine


@pytest.mark.parametrize(
    ("tilt", "message"),
    [
        ((4, 12.0), "joints 3 and 4 are not parallel: 12°"),
        ((2, 3.0), "joints 1 and 2 are not perpendicular: 87°"),
        ((6, 0.01), "joints 5 and 6 are not perpendicular: 89.99°"),
    ],
)
def test_a_tilted_axis_is_named_with_its_angle(tmp_path, tilt, message):
    rng = np.random.default_rng(3)
    spec = random_arm(rng, reversed_joints=False)
    robot = load_urdf(write_arm(tmp_path / "a.urdf", spec, rng, tilt=tilt), tool_frame="tool")
    assert robot.ssrms is None
    assert robot.not_ssrms_reason.startswith(message), robot.not_ssrms_reason
    with pytest.raises(MethodNotApplicableError, match=message):
        make_method("ik-han", robot)


def test_six_joints_and_offset_axes_are_named(tmp_path):
    text = (REPO / "robots" / "ssrms.urdf").read_text()
    six = text.replace(
        '<joint name="joint7" type="revolute">', '<joint name="joint7" type="fixed">'
    )
    path = tmp_path / "six.urdf"
    path.write_text(six)
    robot = load_urdf(path, tool_frame="tool")
    assert robot.not_ssrms_reason.startswith("7 revolute joints needed, found 6")
    # Joint 2 moved 5 cm off axis 1 (sideways, along x of link1): the axes no longer meet.
    moved = text.replace(
        '<origin xyz="0.0 -0.2515 0.0" rpy="1.5707963267948966 0.0 0.0"/>',
        '<origin xyz="0.05 -0.2515 0.0" rpy="1.5707963267948966 0.0 0.0"/>',
    )
    assert moved != text
    path.write_text(moved)
    robot = load_urdf(path, tool_frame="tool")
    assert robot.not_ssrms_reason == (
        "the axes of joints 1 and 2 do not intersect: 0.05 m apart (tolerance 1e-05 m)"
    )
    with pytest.raises(MethodNotApplicableError, match="1 and 2 do not intersect: 0.05 m"):
        make_method("ik-han", robot)


def test_tolerances_are_options(tmp_path):
    rng = np.random.default_rng(5)
    spec = random_arm(rng, reversed_joints=False)
    path = write_arm(tmp_path / "a.urdf", spec, rng, tilt=(4, 0.01))
    assert load_urdf(path, tool_frame="tool").ssrms is None
    loose = load_urdf(path, tool_frame="tool", tolerances=SsrmsTolerances(angle_deg=0.02))
    assert loose.ssrms is not None
    assert loose.ssrms.deviation[0] == pytest.approx(0.01, rel=1e-6)
    with pytest.raises(Exception, match="angle_deg must be finite and > 0"):
        SsrmsTolerances(angle_deg=0.0)


def test_within_tolerance_the_error_on_the_files_fk_is_bounded(tmp_path):
    """A tilt of 1e-4 deg (inside the default): the idealised closed form misses by ~tilt reach."""
    rng = np.random.default_rng(8)
    spec = random_arm(rng)
    robot = load_urdf(write_arm(tmp_path / "a.urdf", spec, rng, tilt=(4, 1e-4)), tool_frame="tool")
    assert robot.ssrms is not None
    reach = sum(abs(robot.ssrms.c(i)) for i in range(9))
    worst = 0.0
    for _ in range(50):
        q = robot.random_q(rng)
        target = robot.fk(q)
        for qs, _ in all_branch_solutions(robot, target, robot.elbow_orientation(q)):
            if qs is not None:
                worst = max(worst, _pose_gap(robot.fk(qs), target))
    assert 0.0 < worst < 4.0 * math.radians(1e-4) * max(reach, 1.0)


# ----------------------------------------------------------------------------- the class
def _random_robots(tmp_path: Path, count: int, seed: int):
    for k in range(count):
        rng = np.random.default_rng(seed + k)
        spec = random_arm(rng)
        robot = load_urdf(write_arm(tmp_path / f"arm{k}.urdf", spec, rng), tool_frame="tool")
        yield spec, robot, rng


def test_random_arms_in_other_conventions_are_recognised(tmp_path):
    for spec, robot, _ in _random_robots(tmp_path, 20, 100):
        assert robot.ssrms is not None, robot.not_ssrms_reason
        c, ref = robot.ssrms.params_m, spec.c()
        assert robot.ssrms.signs == spec.signs
        # The invariants of the class (c0, c8 and the split of D depend on the file's origins).
        for key in ("c1", "c3", "c5", "c7"):
            assert c[key] == pytest.approx(ref[key], abs=1e-12)
        assert c["c2"] + c["c4"] + c["c6"] == pytest.approx(
            ref["c2"] + ref["c4"] + ref["c6"], abs=1e-12
        )


def test_closed_form_is_exact_on_the_files_fk_and_finds_the_configuration(tmp_path):
    """Every feasible branch at the true e_o reproduces the target; one is the configuration."""
    for _, robot, rng in _random_robots(tmp_path, 10, 200):
        for _ in range(40):
            q = robot.random_q(rng)
            target = robot.fk(q)
            solutions = [
                s for s, _ in all_branch_solutions(robot, target, robot.elbow_orientation(q))
            ]
            feasible = [s for s in solutions if s is not None]
            assert any(np.max(np.abs(_wrapped(s - q))) < 1e-9 for s in feasible)
            for s in feasible:
                assert _pose_gap(robot.fk(s), target) < 1e-11


def test_every_method_runs_on_a_random_arm(tmp_path):
    """On an arm with joint 3 or 5 reversed (the case EAIK gets wrong unless turned)."""
    _, robot, rng = next(
        (s, r, g) for s, r, g in _random_robots(tmp_path, 20, 300) if -1 in s.signs
    )
    q0 = robot.random_q(rng, margin_rad=0.5)
    target = robot.fk(q0 + 0.05)
    names = ["ik-han", "ik-han-grid", "dls"]
    if HAS_EAIK:
        names.append("ik-locked")
    for name in names:
        method = make_method(name, robot)
        method.reset(q0)
        result = method.step(target, 0.1)
        assert result.found, (name, result.extras.get("reason"))
        assert _pose_gap(robot.fk(result.q), target) < 1e-6, name


# ----------------------------------------------------------------------------- EAIK
def _axis_stack(robot) -> tuple[np.ndarray, np.ndarray]:
    """Joint frames for EAIK from Pinocchio alone: z = the joint axis, origin on it; the tool.

    EAIK's exact solutions are wrong when joint 3 or 5 turns against joint 4 (anti-parallel
    axes; its own FK disagrees), so such an axis is given along joint 4's and the angle
    negated back: the second return value, the signs.
    """
    model, data = robot.model, robot.new_data()
    q0 = np.zeros(robot.nq)
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    stack = []
    axes = np.array([data.J[3:, model.joints[j].idx_v] for j in range(1, model.njoints)])
    signs = np.ones(7)
    for j in (2, 4):
        signs[j] = 1.0 if axes[j] @ axes[3] > 0.0 else -1.0
    for j in range(1, model.njoints):
        z = signs[j - 1] * axes[j - 1]
        helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        H = np.eye(4)
        H[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        H[:3, 3] = data.oMi[j].translation
        stack.append(H)
    stack.append(data.oMf[robot.tool_frame_id].homogeneous)
    return np.array(stack), signs


def _azimuths(circle, axis: np.ndarray) -> list[float]:
    a = circle.radius * float(circle.reference @ axis)
    b = circle.radius * float(circle.binormal @ axis)
    c = circle.d * float(circle.axis @ axis)
    r = math.hypot(a, b)
    if r < abs(c):
        return []
    base = math.atan2(b, a)
    spread = math.acos(max(-1.0, min(1.0, -c / r)))
    return [base + spread, base - spread]


def _matched(a, b, tol):
    hits, worst = 0, 0.0
    for q in a:
        gap = min((float(np.max(np.abs(_wrapped(q - p)))) for p in b), default=math.inf)
        worst = max(worst, gap if math.isfinite(gap) else 0.0)
        hits += gap < tol
    return hits, worst


def eaik_set_equality(robot, rng, poses: int, tol: float = 1e-6) -> dict[str, float]:
    """Lock q1 at its true value; EAIK's exact set of the 6R rest vs the closed form's.

    Two solutions are the same within ``tol`` [rad] (EAIK's own error reaches 1e-7 rad near
    singular poses, where the closed form stays exact: ``worst_fk_*`` are the pose residuals of
    each set on the URDF's FK).
    """
    from eaik.IK_Homogeneous import HomogeneousRobot

    stack, signs = _axis_stack(robot)
    eaik = HomogeneousRobot(stack, fixed_axes=[(0, 0.0)])
    family = str(eaik.getKinematicFamily())
    F1 = stack[0]
    counts = {
        "poses": 0,
        "eaik": 0,
        "toolkit": 0,
        "equal_sets": 0,
        "worst_rad": 0.0,
        "worst_fk_toolkit": 0.0,
        "worst_fk_eaik": 0.0,
    }
    data = robot.new_data()
    for _ in range(poses):
        q = robot.random_q(rng)
        target = robot.fk(q)
        pin.computeJointJacobians(robot.model, data, q)
        z2 = np.array(data.J[3:, robot.model.joints[2].idx_v])
        circle = elbow_circle(robot, target)
        toolkit = []
        for phi in _azimuths(circle, z2):
            for s, _ in all_branch_solutions(robot, target, circle.orientation(phi)):
                if s is not None and abs(_wrapped(np.array(s[0] - q[0]))) < 1e-7:
                    toolkit.append(s)
        c, s_ = math.cos(q[0]), math.sin(q[0])
        rot = np.eye(4)
        rot[:2, :2] = [[c, s_], [-s_, c]]
        solution = eaik.IK(F1 @ rot @ np.linalg.inv(F1) @ target.homogeneous)
        Q = np.asarray(solution.Q, dtype=float).reshape(-1, 7) * signs
        exact = ~np.asarray(solution.is_LS, dtype=bool).reshape(-1)
        found = [np.where(np.arange(7) == 0, q[0], p) for p in Q[exact]]
        hits_e, worst_e = _matched(found, toolkit, tol)
        hits_t, worst_t = _matched(toolkit, found, tol)
        counts["poses"] += 1
        counts["eaik"] += len(found)
        counts["toolkit"] += len(toolkit)
        counts["equal_sets"] += hits_e == len(found) and hits_t == len(toolkit)
        counts["worst_rad"] = max(counts["worst_rad"], worst_e, worst_t)
        for key, qs in (("worst_fk_toolkit", toolkit), ("worst_fk_eaik", found)):
            for s in qs:
                counts[key] = max(counts[key], _pose_gap(robot.fk(s), target))
    counts["family"] = family  # type: ignore[assignment]
    return counts


@pytest.mark.slow
@pytest.mark.skipif(not HAS_EAIK, reason="EAIK is not installed: pip install 'ssrms_compare[eaik]'")
def test_closed_form_sets_equal_eaiks_on_10_random_arms(tmp_path):
    arms, poses = 10, 150  # the first 10 of the study's 20 arms (docs/own_arm.md); CI's budget
    total = {"eaik": 0, "toolkit": 0, "equal_sets": 0}
    worst = worst_fk = 0.0
    for k, (_, robot, rng) in enumerate(_random_robots(tmp_path, arms, 1000)):
        counts = eaik_set_equality(robot, rng, poses)
        assert counts["family"] == "6R-THREE_INNER_PARALLEL", (k, counts["family"])
        assert counts["equal_sets"] == poses, (k, counts)
        for key in total:
            total[key] += int(counts[key])
        worst = max(worst, counts["worst_rad"])
        worst_fk = max(worst_fk, counts["worst_fk_toolkit"])
    print(
        f"{arms} arms x {poses} poses: {total}, worst gap {worst:.2e} rad, worst closed-form "
        f"FK residual {worst_fk:.2e}"
    )
    assert worst_fk < 1e-11
    assert total["eaik"] == total["toolkit"] >= 2 * arms * poses
