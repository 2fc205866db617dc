"""The methods ik-han and ik-han-grid: the paper's path, PSO against the grid, limits, branches.

References: Pinocchio FK (exactness), independent Python scans of the closed form (that a
reported switch was needed, that the nearest configuration is nearest), a 20000-point grid
(the grid's optimum), the same seed twice (determinism; compiled against pure Python is
tests/test_ik_han_jit.py), coal (via the tasks tests).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ssrms_compare import (
    InvalidInputError,
    MethodNotApplicableError,
    UnknownOptionError,
    UnreachableTargetError,
    make_method,
    pose_from_paper,
)
from ssrms_compare.ik_han import geometry as geo
from ssrms_compare.ik_han import limits
from ssrms_compare.ik_han.queries import nearest_configuration, unreachable_reason
from ssrms_compare.methods.han import solve_batch
from ssrms_compare.model.robot import Robot, SsrmsGeometry

REPO = Path(__file__).resolve().parents[1]
X_INI = [0.5969, 0.4214, -1.7, 0, 0.53, -0.848, 0]
X_TARGET = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
THETA_INI = np.array([0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45])
TWO_PI = 2.0 * math.pi
EXTRAS = (
    "azimuth_rad", "branch", "branch_switch", "x2_active", "X1", "X2", "X3", "X4", "fitness",
    "fitness_history",
)  # fmt: skip


def free_motion_path(duration_s: float = 35.0, dt_s: float = 0.1) -> list[pin.SE3]:
    """Section V-A: x_ini to x_t, linear in position, slerp in orientation."""
    start = pose_from_paper(X_INI, normalize=True)
    end = pose_from_paper(X_TARGET, normalize=True)
    q_start, q_end = pin.Quaternion(start.rotation), pin.Quaternion(end.rotation)
    n = round(duration_s / dt_s)
    path = []
    for k in range(n + 1):
        s = k / n
        rotation = q_start.slerp(s, q_end).toRotationMatrix()
        path.append(pin.SE3(rotation, (1 - s) * start.translation + s * end.translation))
    return path


def pose_error(robot, q, target) -> tuple[float, float]:
    reached = robot.fk(q)
    return (
        float(np.linalg.norm(reached.translation - target.translation)),
        float(np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation))),
    )


def feasible_continuations(robot, target, q_prev, branch, points=3600, continuous=True):
    """Python scan: the azimuths where ``branch`` has every joint allowed (limits, continuity)."""
    circle = geo.elbow_circle(robot, target)
    lower, upper = robot.lower_rad, robot.upper_rad
    found = []
    for phi in np.linspace(0.0, TWO_PI, points, endpoint=False):
        q, _ = geo.solve_branch(robot, target, circle.orientation(phi), branch)
        if q is None:
            continue
        values = [
            limits.representation(q[i], q_prev[i], lower[i], upper[i], continuous) for i in range(7)
        ]
        if not any(math.isnan(v) for v in values):
            found.append(phi)
    return found


@pytest.fixture(scope="module")
def path():
    return free_motion_path()


@pytest.fixture(scope="module")
def paper_start(ssrms):
    return nearest_configuration(ssrms, pose_from_paper(X_INI, normalize=True), THETA_INI)


@pytest.fixture(scope="module")
def literal_start(ssrms_table1):
    """The start the literal reading needed: the x_ini solution nearest theta_ini."""
    return nearest_configuration(ssrms_table1, pose_from_paper(X_INI, normalize=True), THETA_INI)


def track(method, q0, waypoints):
    method.reset(q0)
    results = []
    for target in waypoints:
        results.append(method.step(target, 0.1))
    return results


# ---------------------------------------------------------------------------- start and path
def test_nearest_configuration_is_exact_within_limits_and_nearest(ssrms, paper_start):
    x_ini = pose_from_paper(X_INI, normalize=True)
    position, rotation = pose_error(ssrms, paper_start, x_ini)
    assert position < 1e-9 and rotation < 1e-9
    assert ssrms.within_limits(paper_start)
    # in the paper frame theta_ini is x_ini to 0.9 mm, and the nearest exact solution is
    # theta_ini to its rounding (2 decimals); under the literal reading it is 2.81 m away
    assert np.linalg.norm(ssrms.fk(THETA_INI).translation - x_ini.translation) < 2e-3
    assert np.max(np.abs(paper_start - THETA_INI)) < 5e-3
    best = np.linalg.norm(paper_start - THETA_INI)
    circle = geo.elbow_circle(ssrms, x_ini)
    lower, upper = ssrms.lower_rad, ssrms.upper_rad
    for phi in np.linspace(0.0, TWO_PI, 720, endpoint=False):
        for q, _ in geo.solve_all_branches(ssrms, x_ini, circle.orientation(phi)):
            if q is None:
                continue
            q = np.array([limits.representation(q[i], THETA_INI[i], lower[i], upper[i], False)
                          for i in range(7)])  # fmt: skip
            assert np.linalg.norm(q - THETA_INI) >= best - 1e-9


@pytest.mark.parametrize("name", ["ik-han", "ik-han-grid"])
def test_free_motion_path_keeps_the_branch_and_is_exact(ssrms, paper_start, path, name):
    """From the paper's start taken in (-pi, pi]: no switch, small joint steps, exact poses."""
    q0 = (paper_start + math.pi) % TWO_PI - math.pi
    results = track(make_method(name, ssrms), q0, path)
    q_prev = q0
    azimuth_prev = None
    for target, result in zip(path, results, strict=True):
        assert result.found
        assert set(EXTRAS) <= set(result.extras)
        assert not result.extras["branch_switch"] and not result.extras["reconfigured"]
        assert result.extras["branch"] == geo.branch_of(ssrms, q0)
        position, rotation = pose_error(ssrms, result.q, target)
        assert position < 1e-9 and rotation < 1e-9
        assert ssrms.within_limits(result.q)
        assert np.max(np.abs(result.q - q_prev)) < 0.15  # rad per 0.1 s step
        azimuth = result.extras["azimuth_rad"]
        if azimuth_prev is not None:  # continuous azimuth; X1 is the square of its step
            assert abs(azimuth - azimuth_prev) < 0.15
            assert result.extras["X1"] == pytest.approx((azimuth - azimuth_prev) ** 2, abs=1e-15)
        q_prev, azimuth_prev = result.q, azimuth


def test_from_the_contract_start_the_limits_force_one_reported_reconfiguration(
    ssrms_table1, literal_start, path
):
    """Literal reading: nearest_configuration(x_ini, theta_ini) has joint 4 at -4.11 rad:
    along the path joints 3 and 4 reach +-270 deg, and the branch switch is reported where it
    is needed."""
    ssrms = ssrms_table1
    results = track(make_method("ik-han", ssrms), literal_start, path)
    q_prev = literal_start
    reconfigured = []
    for k, (target, result) in enumerate(zip(path, results, strict=True)):
        assert result.found
        position, rotation = pose_error(ssrms, result.q, target)
        assert position < 1e-9 and rotation < 1e-9
        assert ssrms.within_limits(result.q)
        if result.extras["reconfigured"]:
            reconfigured.append(k)
            assert result.extras["branch_switch"]
            branch_prev = geo.branch_of(ssrms, q_prev)
            assert result.extras["branch"] != branch_prev
            # independently: the previous branch has no continuous, within-limits azimuth
            assert feasible_continuations(ssrms, target, q_prev, branch_prev) == []
        else:
            assert not result.extras["branch_switch"]
            assert np.max(np.abs(result.q - q_prev)) < math.pi  # continuous joints
        q_prev = result.q
    assert len(reconfigured) == 1


# ---------------------------------------------------------------------------- PSO and grid
def test_pso_against_the_grid_optimum_along_the_path(ssrms, paper_start, path):
    """Same problem (target, q_prev) for both: the grid is never worse; the PSO misses little."""
    q0 = (paper_start + math.pi) % TWO_PI - math.pi
    pso = make_method("ik-han", ssrms)
    grid = make_method("ik-han-grid", ssrms)
    pso.reset(q0)
    relative_miss = []
    for target in path[::3]:
        q_prev = pso.q
        result = pso.step(target, 0.1)
        grid.reset(q_prev)
        reference = grid.step(target, 0.1)
        assert reference.extras["fitness"] <= result.extras["fitness"] + 1e-12
        relative_miss.append(
            (result.extras["fitness"] - reference.extras["fitness"]) / reference.extras["fitness"]
        )
        history = result.extras["fitness_history"]
        assert history.shape == (16,)
        assert np.all(np.diff(history) <= 0.0)  # the swarm best never gets worse
        assert history[-1] == pytest.approx(result.extras["fitness"], rel=1e-12)
    relative_miss = np.array(relative_miss)
    assert np.median(relative_miss) < 1e-3
    assert np.mean(relative_miss > 1e-2) < 0.1


def test_grid_reaches_the_optimum_of_a_20000_point_grid(ssrms):
    rng = np.random.default_rng(21)
    n = 60
    qs = np.array([ssrms.random_q(rng) for _ in range(n)])
    seeds = qs + rng.normal(0.0, 0.1, qs.shape)
    targets = np.array([ssrms.fk(q).homogeneous for q in qs])
    grid = solve_batch(ssrms, targets, seeds)
    fine = solve_batch(ssrms, targets, seeds, grid_points=20000)
    assert grid.found.all() and fine.found.all()
    assert np.all(grid.fitness <= fine.fitness + 1e-9)


def reference_pso(fitness, rand, particles, generations, w, h1, h2):
    """Eq. (39) in plain numpy, with the choices documented in ssrms_compare.ik_han.pso."""
    width = TWO_PI

    def wrap(x):
        y = x - width * math.floor((x + math.pi) / width)
        return y - width if y >= math.pi else y

    x = [-math.pi + width * r for r in rand[:particles]]
    v = [0.0] * particles
    own, own_f = list(x), [fitness(xi) for xi in x]
    best_f = min(own_f)
    best = own[own_f.index(best_f)]
    history, k = [best_f], particles
    for _ in range(generations):
        swarm_best = best
        for p in range(particles):
            r1, r2 = rand[k], rand[k + 1]
            k += 2
            v[p] = w * v[p] + h1 * r1 * (own[p] - x[p]) + h2 * r2 * (swarm_best - x[p])
            v[p] = min(width, max(-width, v[p]))
            x[p] = wrap(x[p] + v[p])
            f = fitness(x[p])
            if f < own_f[p]:
                own_f[p], own[p] = f, x[p]
            if f < best_f:
                best_f, best = f, x[p]
        history.append(best_f)
    return np.array(history), best


def test_pso_follows_eq_39(ssrms):
    """With X1 alone (fitness 0.09 delta^2) on a branch feasible on the whole circle, the
    swarm history equals a plain-numpy PSO fed the same random numbers, bit for bit."""
    q0 = np.array([0.55, -0.92, -1.84, 2.0, 1.25, 1.65, 0.43])
    target = ssrms.fk(q0)
    circle = geo.elbow_circle(ssrms, target)
    branch = geo.branch_of(ssrms, q0)
    for phi in np.linspace(0, TWO_PI, 720, endpoint=False):  # feasible everywhere
        assert geo.solve_branch(ssrms, target, circle.orientation(phi), branch)[0] is not None
    for particles, iterations in ((15, 15), (7, 30)):
        method = make_method("ik-han", ssrms, tasks=["X1"], particles=particles,
                             iterations=iterations, seed=3)  # fmt: skip
        result = method.solve(target, q0)
        expected, best = reference_pso(
            lambda d: 0.09 * (d * d), method._solve_rand, particles, iterations, 0.79, 1.532, 1.49
        )
        assert np.array_equal(result.extras["fitness_history"], expected)
        assert result.extras["X1"] == best * best


def test_random_stream_does_not_depend_on_how_it_is_cut():
    from ssrms_compare.ik_han.pso import RandomStream

    count = 31
    reference = np.random.default_rng(5).random(10 * count).reshape(10, count)
    for block in (1, 3, 10):
        stream = RandomStream(5, count, block=block)
        rows = [stream.next().copy() for _ in range(10)]
        assert np.array_equal(np.array(rows), reference)
        stream.reset()
        assert np.array_equal(stream.next(), reference[0])


# ---------------------------------------------------------------------------- determinism
def test_same_seed_same_result_bit_for_bit(ssrms):
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    target0 = ssrms.fk(q0)
    waypoints = [pin.SE3(target0.rotation, target0.translation + 0.01 * k * np.array([1, 0, 1]))
                 for k in range(40)]  # fmt: skip
    runs = [track(make_method("ik-han", ssrms, seed=s), q0, waypoints) for s in (7, 7, 8)]
    for a, b in zip(runs[0], runs[1], strict=True):
        assert np.array_equal(a.q, b.q)
        assert np.array_equal(a.extras["fitness_history"], b.extras["fitness_history"])
    assert any(
        not np.array_equal(a.extras["fitness_history"], c.extras["fitness_history"])
        for a, c in zip(runs[0], runs[2], strict=True)
    )
    # solve() is a pure function of its inputs
    method = make_method("ik-han", ssrms, seed=7)
    first, second = method.solve(waypoints[5], q0), method.solve(waypoints[5], q0)
    assert np.array_equal(first.q, second.q)


# ---------------------------------------------------------------------------- limits, branches
def narrowed(ssrms, lower, upper) -> Robot:
    model = pin.Model(ssrms.model)
    model.lowerPositionLimit = np.asarray(lower, dtype=float)
    model.upperPositionLimit = np.asarray(upper, dtype=float)
    return Robot(model, ssrms.collision_model, "tool", "ssrms-narrow", ssrms=SsrmsGeometry())


def test_joint_limits_are_a_hard_rule(ssrms):
    robot = narrowed(ssrms, np.full(7, -2.0), np.full(7, 2.0))
    rng = np.random.default_rng(22)
    for name in ("ik-han", "ik-han-grid"):
        method = make_method(name, robot)
        for _ in range(30):
            q = rng.uniform(-1.9, 1.9, 7)
            target = robot.fk(q)
            result = method.solve(target, q + rng.normal(0, 0.05, 7))
            assert result.found
            assert robot.within_limits(result.q)
            position, rotation = pose_error(robot, result.q, target)
            assert position < 1e-9 and rotation < 1e-9


def test_limits_that_exclude_every_solution_give_a_reason(ssrms):
    # joint 4 (elbow) locked near 0: the arm is stretched, a target 1 m from the base is out
    lower = np.full(7, -4.7)
    upper = np.full(7, 4.7)
    lower[3], upper[3] = -0.01, 0.01
    robot = narrowed(ssrms, lower, upper)
    q = np.array([0.3, 1.0, -0.5, 1.5, 0.4, -0.8, 0.2])
    target = ssrms.fk(q)
    method = make_method("ik-han-grid", robot)
    result = method.solve(target, np.zeros(7))
    assert not result.found
    assert "joint outside its limits" in result.extras["reason"]
    assert np.array_equal(result.q, np.zeros(7))
    assert "joint outside its limits" in unreachable_reason(robot, target)


def test_a_needed_branch_switch_is_reported(ssrms):
    rng = np.random.default_rng(23)
    n = 1500
    qs = np.array([ssrms.random_q(rng) for _ in range(n)])
    seeds = np.array([ssrms.random_q(rng) for _ in range(n)])
    targets = np.array([ssrms.fk(q).homogeneous for q in qs])
    batch = solve_batch(ssrms, targets, seeds)
    assert batch.found.all()
    switched = np.flatnonzero(batch.branch_switch)
    assert 0 < len(switched) < 0.05 * n  # the seed's branch rarely fails for a random target
    method = make_method("ik-han", ssrms)
    for i in switched[:2]:
        target = pin.SE3(targets[i])
        result = method.solve(target, seeds[i])
        assert result.found and result.extras["branch_switch"] and result.extras["reconfigured"]
        branch_prev = geo.branch_of(ssrms, seeds[i])
        assert result.extras["branch"] != branch_prev
        assert feasible_continuations(ssrms, target, seeds[i], branch_prev, continuous=False) == []


# ---------------------------------------------------------------------------- unreachable
def test_unreachable_targets_fail_with_a_reason_and_no_nan(ssrms):
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    # O6 = O7 - c8 e_e on O1 = c0 e_b (e_e = z of the identity rotation)
    o1 = ssrms.ssrms.c(0) * ssrms.ssrms.base_axis
    at_shoulder = pin.SE3(np.eye(3), o1 + np.array([0.0, 0.0, ssrms.ssrms.c(8)]))
    far = pin.SE3(np.eye(3), np.array([10.0, 0.0, 0.0]))
    for name in ("ik-han", "ik-han-grid"):
        method = make_method(name, ssrms)
        method.reset(q0)
        for target, text in ((at_shoulder, "target out of reach"), (far, "no feasible elbow")):
            result = method.step(target, 0.1)
            assert not result.found
            assert text in result.extras["reason"]
            assert np.array_equal(result.q, q0)
            assert np.array_equal(method.q, q0)
    assert "not more than |D| = |c2 + c4 + c6|" in unreachable_reason(ssrms, at_shoulder)
    assert "elbow triangle open" in unreachable_reason(ssrms, far)
    assert unreachable_reason(ssrms, ssrms.fk(q0)) is None
    with pytest.raises(UnreachableTargetError, match="elbow triangle open"):
        nearest_configuration(ssrms, far, q0)


def test_at_the_workspace_boundary_solve_agrees_with_unreachable_reason(ssrms):
    """Issue 12: points bisected to the boundary along random directions (the feasible arc
    there is far narrower than any grid step): reachable iff every solver finds a solution,
    and each solution is exact and within the limits."""
    rng = np.random.default_rng(7)
    methods = [make_method(name, ssrms) for name in ("ik-han", "ik-han-grid")]
    checked = 0
    for _ in range(4):
        q = rng.uniform(ssrms.lower_rad, ssrms.upper_rad)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        start = ssrms.fk(q)

        def along(s: float, start: pin.SE3 = start, d: np.ndarray = d) -> pin.SE3:
            return pin.SE3(start.rotation, start.translation + s * d)

        lo, hi = 0.0, 8.0  # the arm reaches about 7 m: hi is outside
        assert unreachable_reason(ssrms, along(lo)) is None
        assert unreachable_reason(ssrms, along(hi)) is not None
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if unreachable_reason(ssrms, along(mid)) is None else (lo, mid)
        for relative in (-1e-7, -1e-9, 0.0, 1e-12, 1e-9, 1e-7):  # > 0: inside
            target = along(lo * (1.0 - relative))
            reachable = unreachable_reason(ssrms, target) is None
            assert reachable == (relative >= 0.0)
            solutions = [m.solve(target, THETA_INI) for m in methods]
            assert [r.found for r in solutions] == [reachable] * 2
            qs = [r.q for r in solutions if r.found]
            if reachable:
                qs.append(nearest_configuration(ssrms, target, THETA_INI))
            else:
                with pytest.raises(UnreachableTargetError, match="elbow triangle open"):
                    nearest_configuration(ssrms, target, THETA_INI)
            for q_found in qs:
                position, rotation = pose_error(ssrms, q_found, target)
                assert position < 1e-12 and rotation < 1e-12
                assert np.all(q_found >= ssrms.lower_rad) and np.all(q_found <= ssrms.upper_rad)
                checked += 1
    assert checked == 4 * 4 * 3


# ---------------------------------------------------------------------------- batch
def test_batch_solves_random_reachable_poses_exactly(ssrms):
    rng = np.random.default_rng(24)
    n = 300
    qs = np.array([ssrms.random_q(rng) for _ in range(n)])
    seeds = np.array([ssrms.random_q(rng) for _ in range(n)])
    targets = [ssrms.fk(q) for q in qs]
    batch = solve_batch(ssrms, targets, seeds)
    assert batch.found.all()
    method = make_method("ik-han-grid", ssrms)
    for i, target in enumerate(targets):
        position, rotation = pose_error(ssrms, batch.q[i], target)
        assert position < 1e-9 and rotation < 1e-9
        if i < 20:  # one compiled call for all = the method's solve, bit for bit
            assert np.array_equal(method.solve(target, seeds[i]).q, batch.q[i])
    pso = solve_batch(ssrms, targets[:5], seeds[:5], method="ik-han")
    assert np.array_equal(pso.q[0], make_method("ik-han", ssrms).solve(targets[0], seeds[0]).q)


# ---------------------------------------------------------------------------- bad input
def test_bad_input_gets_a_clear_error(ssrms, panda):
    with pytest.raises(InvalidInputError, match=r"quaternion .* has norm 1\.00005"):
        pose_from_paper([0.5969, 0.4214, -1.7, 0, 0.53, -0.848, 0.01])
    nan_target = pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match="non-finite"):
        nearest_configuration(ssrms, nan_target, THETA_INI)
    with pytest.raises(InvalidInputError, match="non-finite"):
        unreachable_reason(ssrms, nan_target)
    with pytest.raises(InvalidInputError, match=r"targets\[1\] has a non-finite entry"):
        solve_batch(ssrms, [ssrms.fk(THETA_INI), nan_target], THETA_INI)
    with pytest.raises(InvalidInputError, match=r"q_seeds must be \(7,\) or \(1, 7\)"):
        solve_batch(ssrms, [ssrms.fk(THETA_INI)], np.zeros(6))
    with pytest.raises(InvalidInputError, match="method must be one of"):
        solve_batch(ssrms, [ssrms.fk(THETA_INI)], THETA_INI, method="dls")
    with pytest.raises(UnknownOptionError, match=r"unknown option\(s\) \['particle'\]"):
        make_method("ik-han", ssrms, particle=15)
    with pytest.raises(UnknownOptionError, match=r"'tasks' must be a list, each one of"):
        make_method("ik-han", ssrms, tasks=["X1", "X5"])
    with pytest.raises(UnknownOptionError, match="'obstacle_model' must be one of"):
        make_method("ik-han", ssrms, obstacle_model="box")
    with pytest.raises(InvalidInputError, match="'weights' must be a list of 4 finite numbers"):
        make_method("ik-han", ssrms, weights=[0.1, 0.2])
    with pytest.raises(InvalidInputError, match="'particles' must be an integer >= 1, got 0"):
        make_method("ik-han", ssrms, particles=0)
    with pytest.raises(InvalidInputError, match="'grid_points' must be an integer >= 8"):
        make_method("ik-han-grid", ssrms, grid_points=4)
    for name in ("ik-han", "ik-han-grid"):
        with pytest.raises(MethodNotApplicableError, match="not SSRMS-type"):
            make_method(name, panda)
