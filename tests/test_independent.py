"""The claims of the docs and the paper, each against a computation that is not the package's.

Issue 23: every quantity here is computed from first principles in the test (scipy's rotations,
Pinocchio's Jacobian axes, a hand-written segment distance, the paper's weights as printed) and
compared with the package at its natural scale:

* the orientation error (54) over angles up to pi, quaternion signs flipped;
* the found rule of ``methods/_guard.py`` on rotation-only and position-only misses;
* the fitness (41) with the paper's weights and the tasks X1, X3, X4 of eqs. (40), (49), (50);
* FK(theta_ini) - x_ini to the figures of docs/model.md (0.90 mm, 0.25 deg);
* the literal reading's nearest start (docs/experiments.md): first-order optimality;
* coal's penetration depths against the capsule-sphere distance;
* a seeded IK-HAN run bit for bit, and the static case's clearance >= xi (slow).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from ssrms_compare import load_ssrms, make_method
from ssrms_compare.methods._guard import checked_result
from ssrms_compare.methods.base import StepResult
from ssrms_compare.model.collision import ClearanceQuery, SphereObstacle
from ssrms_compare.model.paper import THETA_INI, X_INI
from ssrms_compare.model.poses import orientation_error, orientation_error_paper, pose_from_paper

REPO = Path(__file__).resolve().parents[1]
EXPERIMENTS = REPO / "experiments"


def _se3(rotation: Rotation, p=(0.0, 0.0, 0.0)) -> pin.SE3:
    return pin.SE3(rotation.as_matrix(), np.asarray(p, dtype=float))


# ----------------------------------------------------------------- orientation error (54)
def test_orientation_error_is_scipys_angle_on_random_pairs():
    """2,000 random pose pairs: the full angle of R_d R_e^T (scipy), in [0, pi]."""
    desired = Rotation.random(2000, random_state=1)
    actual = Rotation.random(2000, random_state=2)
    expected = (desired * actual.inv()).magnitude()
    pairs = [(_se3(d), _se3(a)) for d, a in zip(desired, actual, strict=True)]
    got = np.array([orientation_error(d, a) for d, a in pairs])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert expected.max() > 3.0  # the sample reaches near pi
    assert np.sum(expected > 2 * math.pi / 3) > 300  # where Eigen's quaternion has w < 0
    # The printed (54), arccos(dEta_0) with dEta_0 = w of eta_d (x) eta_e* >= 0: the half angle.
    w = np.abs((desired * actual.inv()).as_quat()[:, 3])
    paper = np.array([orientation_error_paper(d, a) for d, a in pairs])
    np.testing.assert_allclose(paper, np.arccos(np.minimum(w, 1.0)), rtol=0, atol=1e-7)


def test_orientation_error_over_the_full_range_of_angles():
    """A rotation of angle theta about a random axis is an error of theta, up to pi."""
    rng = np.random.default_rng(7)
    base = Rotation.random(random_state=3)
    for theta in np.linspace(0.0, math.pi, 181):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        turned = Rotation.from_rotvec(theta * axis) * base
        err = orientation_error(_se3(turned), _se3(base))
        assert err == pytest.approx(theta, abs=1e-9)
        assert orientation_error(_se3(base), _se3(turned)) == pytest.approx(theta, abs=1e-9)
        assert orientation_error_paper(_se3(turned), _se3(base)) == pytest.approx(
            theta / 2, abs=1e-9
        )


def test_orientation_error_ignores_the_quaternion_sign():
    """eta and -eta are one rotation: no error between them; pairs of flipped signs unchanged."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        a = rng.normal(size=4)
        b = rng.normal(size=4)
        a /= np.linalg.norm(a)
        b /= np.linalg.norm(b)
        pa, pa_flipped = pose_from_paper([0, 0, 0, *a]), pose_from_paper([0, 0, 0, *(-a)])
        pb_flipped = pose_from_paper([1, 2, 3, *(-b)])
        assert orientation_error(pa, pa_flipped) == pytest.approx(0.0, abs=1e-7)
        # scipy: scalar last; the angle of the relative rotation, whatever the signs
        ra, rb = Rotation.from_quat([*a[1:], a[0]]), Rotation.from_quat([*b[1:], b[0]])
        expected = (ra * rb.inv()).magnitude()
        assert orientation_error(pa_flipped, pb_flipped) == pytest.approx(expected, abs=1e-9)
        assert orientation_error(pa, pb_flipped) == pytest.approx(expected, abs=1e-9)


# ----------------------------------------------------------------- the found rule
@pytest.mark.parametrize(
    ("rotation_rad", "offset_m", "found"),
    [
        (0.45, 0.0, True),  # rotation-only misses
        (0.55, 0.0, False),
        (1.5, 0.0, False),
        (0.0, 0.45, True),  # position-only misses
        (0.0, 0.55, False),
        (0.45, 0.45, True),
    ],
)
def test_found_means_within_half_a_metre_and_half_a_radian(rotation_rad, offset_m, found):
    """docs: found = within 0.5 m and 0.5 rad of the target (and the joint limits)."""
    robot = load_ssrms()
    q = np.array(THETA_INI)
    reached = robot.fk(q)
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    target = pin.SE3(
        Rotation.from_rotvec(rotation_rad * axis).as_matrix() @ reached.rotation,
        reached.translation + offset_m * np.array([0.6, 0.0, 0.8]),
    )
    claimed = StepResult(q=q.copy(), found=True, iterations=3)
    result = checked_result(robot, target, claimed, q - 0.1)
    assert result.found is found
    np.testing.assert_array_equal(result.q, q)  # the configuration is kept either way
    if not found:
        assert "misses the target" in result.extras["reason"]
        if offset_m:
            assert f"{offset_m:.3g} m" in result.extras["reason"]
        if rotation_rad:
            assert f"{rotation_rad:.3g} rad" in result.extras["reason"]


def test_found_is_refused_outside_the_joint_limits():
    robot = load_ssrms()
    q = np.array(THETA_INI)
    q[0] = robot.upper_rad[0] + 1e-6
    result = checked_result(robot, robot.fk(q), StepResult(q=q, found=True), np.array(THETA_INI))
    assert not result.found
    assert "outside their limits by 1e-06 rad" in result.extras["reason"]


# ----------------------------------------------------------------- the fitness (41)
#: Section V: lambda1..lambda4 as printed.
PAPER_LAMBDA = (0.09, 0.89, 0.01, 0.009)


def _joint_axes(robot, q):
    """Each joint's axis (unit, world) and a point on it, from the tool Jacobian's columns.

    A column of the LOCAL_WORLD_ALIGNED Jacobian is [w x (p_tool - p_j); w]: p_j = p_tool + w x v
    is the point of axis j nearest the tool.
    """
    J = robot.jacobian(q)
    tool = robot.fk(q).translation
    return [(J[3:, j], tool + np.cross(J[3:, j], J[:3, j])) for j in range(7)]


def _meet(line_a, line_b):
    """The point where two lines meet (midpoint of their closest points) and their gap [m]."""
    (u, p), (v, r) = line_a, line_b
    w0 = p - r
    a, b, c, d, e = u @ u, u @ v, v @ v, u @ w0, v @ w0
    s = (b * e - c * d) / (a * c - b * b)
    t = (a * e - b * d) / (a * c - b * b)
    return 0.5 * (p + s * u + r + t * v), float(np.linalg.norm(p + s * u - r - t * v))


def _hand_tasks(robot, q, q_prev):
    """X1 (40), X3 (49), X4 (50) from the geometry of q and q_prev alone.

    e_o is the elbow axis, e_b joint 1's, e_e the tool's z; the circle of e_o (eq. 31) is
    ``e_o . (O6 - O1) = D`` with O1 where the axes of joints 1 and 2 meet and O6 where those of
    6 and 7 meet; X1 = delta^2, delta the turn about O6 - O1 from the previous e_o.
    """
    axes = _joint_axes(robot, q)
    e_b, e_o = axes[0][0], axes[2][0]
    e_e = robot.fk(q).rotation[:, 2]
    o1, gap1 = _meet(axes[0], axes[1])
    o6, gap6 = _meet(axes[5], axes[6])
    assert max(gap1, gap6) < 1e-9  # the axes do meet
    assert (o6 - o1) @ e_o == pytest.approx(0.24 + 0.2265 + 0.24, abs=1e-9)  # D = c2 + c4 + c6
    np.testing.assert_allclose(axes[3][0], e_o, atol=1e-12)  # joints 3, 4, 5 are parallel
    p = (o6 - o1) / np.linalg.norm(o6 - o1)
    e_prev = _joint_axes(robot, q_prev)[2][0]
    a, b = e_prev - (e_prev @ p) * p, e_o - (e_o @ p) * p
    delta = math.atan2(np.cross(a, b) @ p, a @ b)
    x1 = delta**2
    x3 = 1.0 / np.linalg.norm(e_b - e_o) + 1.0 / np.linalg.norm(e_e - e_o)
    x4 = float(((e_b + e_e) @ e_o) ** 2)
    return x1, x3, x4


def test_fitness_41_with_the_papers_weights_by_hand(ssrms):
    """Three IK-HAN steps of a free motion: X1, X3, X4 and the fitness
    0.09 X1 + 0.01 X3 + 0.009 X4 (no obstacle: X2 = 0) from the joint axes alone."""
    method = make_method("ik-han", ssrms, seed=3)
    q_prev = np.array(THETA_INI)
    method.reset(q_prev)
    start = ssrms.fk(q_prev)
    for k in (1, 2, 3):
        target = pin.SE3(
            pin.exp3(np.array([0.0, 0.05, 0.02]) * k) @ start.rotation,
            start.translation + np.array([0.05, -0.03, 0.04]) * k,
        )
        result = method.step(target, 0.1)
        assert result.found
        x1, x3, x4 = _hand_tasks(ssrms, result.q, q_prev)
        extras = result.extras
        assert extras["X1"] == pytest.approx(x1, rel=1e-9, abs=1e-15)
        assert extras["X2"] == 0.0
        assert extras["X3"] == pytest.approx(x3, rel=1e-12)
        assert extras["X4"] == pytest.approx(x4, rel=1e-9, abs=1e-15)
        l1, _, l3, l4 = PAPER_LAMBDA
        assert extras["fitness"] == pytest.approx(l1 * x1 + l3 * x3 + l4 * x4, rel=1e-12)
        # lambda3 and lambda4 swapped would be 0.001 (X3 - X4) away: far outside the tolerance
        assert abs(0.001 * (x3 - x4)) > 1e3 * 1e-12 * extras["fitness"]
        q_prev = result.q


# ----------------------------------------------------------------- FK(theta_ini) vs x_ini
def test_fk_of_theta_ini_is_x_ini_to_the_documented_figures(ssrms):
    """docs/model.md, c8 = 0.40: FK(theta_ini) - x_ini = (-0.04, +0.86, +0.26) mm, |.| = 0.90 mm,
    0.25 deg (the 2-decimal rounding of theta_ini)."""
    reached = ssrms.fk(np.array(THETA_INI))
    eta = np.array(X_INI[3:]) / np.linalg.norm(X_INI[3:])
    error_mm = (reached.translation - np.array(X_INI[:3])) * 1e3
    np.testing.assert_allclose(error_mm, [-0.04, 0.86, 0.26], atol=0.005)
    assert np.linalg.norm(error_mm) == pytest.approx(0.90, abs=0.005)
    x_ini = Rotation.from_quat([*eta[1:], eta[0]])
    angle_deg = math.degrees((x_ini * Rotation.from_matrix(reached.rotation).inv()).magnitude())
    assert angle_deg == pytest.approx(0.25, abs=0.005)


# ----------------------------------------------------------------- the literal start
#: docs/experiments.md: the literal reading's solution of x_ini nearest theta_ini (q4 = -4.11).
LITERAL_NEAREST = (-1.354663861070, 2.073489358900, 1.669355089743, 2.173115884125 - 2 * math.pi,
                   -0.273274507401, -0.543506316171, 0.081694318235)  # fmt: skip


def _project_to_pose(robot, q, target, iterations=30):
    """Gauss-Newton (pseudo-inverse) from q onto the pose target."""
    q = q.copy()
    for _ in range(iterations):
        reached = robot.fk(q)
        linear = target.translation - reached.translation
        error = np.concatenate([linear, pin.log3(target.rotation @ reached.rotation.T)])
        q += np.linalg.pinv(robot.jacobian(q)) @ error
    return q


def test_literal_nearest_start_is_first_order_optimal(ssrms_table1):
    """At the nearest solution q* of x_ini, q* - theta_ini has no component along the self-motion
    (the Jacobian's null space), |q* - theta_ini| = 2.766 rad, and moving along the self-motion
    either way lands farther from theta_ini."""
    robot = ssrms_table1
    q_star = np.array(LITERAL_NEAREST)
    theta = np.array(THETA_INI)
    x_ini = pose_from_paper(X_INI, normalize=True)
    reached = robot.fk(q_star)
    assert np.linalg.norm(reached.translation - x_ini.translation) < 1e-9
    assert orientation_error(x_ini, reached) < 1e-9
    gradient = q_star - theta
    assert np.linalg.norm(gradient) == pytest.approx(2.766, abs=5e-4)
    null = np.linalg.svd(robot.jacobian(q_star))[2][-1]
    assert abs(null @ gradient) < 1e-6 * np.linalg.norm(gradient)
    for step in (-0.05, 0.05):
        moved = _project_to_pose(robot, q_star + step * null, x_ini)
        assert np.linalg.norm(robot.fk(moved).translation - x_ini.translation) < 1e-10
        assert np.linalg.norm(moved - theta) > np.linalg.norm(gradient) + 1e-5


# ----------------------------------------------------------------- penetration depths
def _capsules(query, q):
    """Each link capsule's axis segment (world) and radius, from the geometry placements."""
    query(q)  # updates the placements
    out = []
    for gid in query.link_geometry_ids:
        geometry = query.geometry_model.geometryObjects[gid].geometry
        placement = query.geometry_data.oMg[gid]
        half = geometry.halfLength * placement.rotation[:, 2]
        out.append((placement.translation - half, placement.translation + half, geometry.radius))
    return out


def _segment_distance(a, b, p):
    length2 = (b - a) @ (b - a)
    t = 0.0 if length2 == 0.0 else np.clip((p - a) @ (b - a) / length2, 0.0, 1.0)
    return float(np.linalg.norm(p - a - t * (b - a)))


def test_penetration_depths_are_the_capsule_sphere_distance(ssrms):
    """Spheres placed into, across and outside each link capsule: coal's signed distance is
    |centre - axis segment| - r_capsule - r_sphere to 1e-9 m, penetrations included."""
    q = np.array(THETA_INI)
    probe = ClearanceQuery(ssrms, [SphereObstacle((9.0, 9.0, 9.0), 0.1, "probe")])
    rng = np.random.default_rng(5)
    checked = penetrating = 0
    for link_index, (a, b, r_cap) in enumerate(_capsules(probe, q)):
        if np.linalg.norm(b - a) < 1e-6:
            continue
        for depth_fraction in (-0.5, 0.3, 0.9, 1.5):
            t = rng.uniform(0.2, 0.8)
            normal = np.cross(b - a, rng.normal(size=3))
            normal /= np.linalg.norm(normal)
            r_sphere = 0.08
            axis_distance = (r_cap + r_sphere) * depth_fraction
            if axis_distance < 0:  # a sphere centre on the other side
                axis_distance = -axis_distance
            centre = a + t * (b - a) + axis_distance * normal
            query = ClearanceQuery(ssrms, [SphereObstacle(tuple(centre), r_sphere, "s")])
            pair = query(q).pairs[link_index]
            expected = _segment_distance(a, b, centre) - r_cap - r_sphere
            assert pair.distance_m == pytest.approx(expected, abs=1e-9)
            checked += 1
            penetrating += expected < -0.01
    assert checked >= 20 and penetrating >= 10


# ----------------------------------------------------------------- run-level determinism
def _rows(path: Path) -> list[list[str]]:
    with open(path, newline="") as stream:
        return list(csv.reader(stream))


TIME_COLUMNS = {"step_time_s", "step_time_median_us", "step_time_p95_us", "step_time_max_us"}


def _cells(path: Path) -> list[list[str]]:
    header, *rows = _rows(path)
    keep = [i for i, name in enumerate(header) if name not in TIME_COLUMNS]
    return [[header[i] for i in keep]] + [[row[i] for i in keep] for row in rows]


@pytest.mark.slow
def test_seeded_ik_han_run_is_reproduced_bit_for_bit(tmp_path):
    """The smoke case with ik-han (PSO) twice with seed 7: every CSV cell but the times equal as
    text; seed 8 changes the swarm's numbers."""
    from ssrms_compare.experiment import run_experiment

    smoke = EXPERIMENTS / "smoke.toml"
    runs = [
        run_experiment(smoke, tmp_path / name, methods=["ik-han"], seed=seed)
        for name, seed in (("a", 7), ("b", 7), ("c", 8))
    ]
    files = sorted(p.relative_to(runs[0]) for p in runs[0].rglob("*.csv"))
    assert Path("steps/ik-han.csv") in files
    for rel in files:
        assert _cells(runs[0] / rel) == _cells(runs[1] / rel), rel
    steps_a, steps_c = (_cells(r / "steps" / "ik-han.csv") for r in (runs[0], runs[2]))
    assert len(steps_a) == 51  # header + 50 waypoints
    assert steps_a != steps_c


# ----------------------------------------------------------------- the static case
@pytest.mark.slow
def test_static_case_ik_han_keeps_the_safety_margin(tmp_path, ssrms):
    """docs/experiments.md: ik-han with X2 keeps clearance >= xi = 0.05 m (- 1e-9) in every step
    of the static case; the clearance column is the capsule-sphere distance by hand."""
    from ssrms_compare.experiment import run_experiment

    run = run_experiment(
        EXPERIMENTS / "quick" / "static_obstacles.toml", tmp_path / "run", methods=["ik-han"]
    )
    header, *rows = _rows(run / "steps" / "ik-han.csv")
    column = {name: i for i, name in enumerate(header)}
    clearance = np.array([float(r[column["min_clearance_m"]]) for r in rows])
    assert len(rows) == 200
    assert clearance.min() >= 0.05 - 1e-9
    assert clearance.min() < 0.06  # the margin is reached: X2 does the work
    obstacle = np.array([-0.714, 0.129, -1.725])
    probe = ClearanceQuery(ssrms, [SphereObstacle(tuple(obstacle), 0.1, "s1")])
    for row in rows[::37]:
        q = np.array([float(row[column[f"q{i}"]]) for i in range(1, 8)])
        by_hand = min(_segment_distance(a, b, obstacle) - r for a, b, r in _capsules(probe, q))
        assert float(row[column["min_clearance_m"]]) == pytest.approx(by_hand - 0.1, abs=1e-9)
