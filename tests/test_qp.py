"""The QP baseline: tracking, joint limits, velocity-damper collision constraints, solvers."""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest
from baselines_helpers import (
    QP_SOLVERS,
    free_motion_poses,
    interpolate,
    paper_segment,
    requires_solver,
    start_configuration,
    track,
)

from ssrms_compare import (
    ClearanceQuery,
    InvalidInputError,
    SolverNotInstalledError,
    SphereObstacle,
    UnknownOptionError,
    make_method,
)

SOLVERS = QP_SOLVERS
#: Documented tracking tolerance of qp on the paper's segment (docs/baselines.md) [m, rad].
QP_TRACKING_TOLERANCE = 5e-5


@pytest.mark.parametrize("solver", SOLVERS)
def test_qp_tracks_the_paper_segment(ssrms, solver):
    obstacles = [
        SphereObstacle((-1.2297, 0.1267, -1.205), 0.1, "b1"),
        SphereObstacle((-1.5297, 0.1067, -1.505), 0.1, "b2"),
    ]
    method = make_method("qp", ssrms, obstacles=obstacles, solver=solver)
    _, position_errors, rotation_errors, results = track(
        method, start_configuration(ssrms), paper_segment()
    )
    assert all(result.found for result in results)
    assert position_errors.max() < QP_TRACKING_TOLERANCE
    assert rotation_errors.max() < QP_TRACKING_TOLERANCE
    for result in results:  # qpsolvers-style timings, apart, inside the method's own time
        build, solve = result.extras["qp_build_time_s"], result.extras["qp_solve_time_s"]
        assert build > 0 and solve > 0
        assert build + solve <= result.solve_time_s


@requires_solver("daqp")
def test_unconstrained_qp_equals_the_regularised_least_squares(ssrms, rng):
    """Far from limits and obstacles the QP is  min |J v - V|^2 + lambda |v|^2  in closed form."""
    regularization = 1e-3
    method = make_method("qp", ssrms, solver="daqp", regularization=regularization)
    q = start_configuration(ssrms)
    target = ssrms.fk(q + rng.normal(0, 1e-3, 7))
    method.reset(q)
    result = method.step(target, 0.1)
    jacobian = pin.computeFrameJacobian(
        ssrms.model, ssrms.data, q, ssrms.tool_frame_id, pin.ReferenceFrame.LOCAL
    )
    # First step: the previous waypoint is the tool pose, so V = xdot_d = log6(T^-1 T_k) / dt.
    twist = pin.log6(ssrms.fk(q).actInv(target)).vector / 0.1
    velocity = np.linalg.solve(
        jacobian.T @ jacobian + regularization * np.eye(7), jacobian.T @ twist
    )
    np.testing.assert_allclose(result.q, q + 0.1 * velocity, atol=1e-10)


def test_collision_row_is_the_derivative_of_the_coal_distance(ssrms, rng):
    """n^T J_p(p): finite differences of the exact clearance along every joint direction."""
    obstacle = SphereObstacle((0.4, 0.9, 1.2), 0.2, "ball")
    method = make_method("qp", ssrms, obstacles=[obstacle], influence_distance_m=10.0)
    query = ClearanceQuery(ssrms, [obstacle])
    checked = 0
    for _ in range(10):
        q = ssrms.random_q(rng)
        rows, _ = method._collision_rows(q, 0.1)
        pairs = query(q).pairs
        assert rows.shape == (len(pairs), 7)
        step = 1e-6
        for k, (row, pair) in enumerate(zip(rows, pairs, strict=True)):
            if pair.distance_m < 0.01:  # finite differences need a smooth distance
                continue
            numeric = [
                (query(q + step * e).pairs[k].distance_m - query(q - step * e).pairs[k].distance_m)
                / (2 * step)
                for e in np.eye(7)
            ]
            # d_dot = -n^T J_p v, so the row n^T J_p is minus the gradient of d
            np.testing.assert_allclose(row, -np.array(numeric), atol=1e-6)
            checked += 1
    assert checked > 50


@pytest.fixture(scope="module")
def sphere_on_the_path():
    """A 5 cm sphere on the tool path, 26 cm along the free-motion line from x_ini."""
    x_ini, x_t = free_motion_poses()
    centre = interpolate(x_ini, x_t, 0.15).translation
    return SphereObstacle(tuple(centre), 0.05, "on_path")


@pytest.mark.parametrize("solver", SOLVERS)
def test_qp_keeps_the_safety_distance_where_jpi_goes_through(ssrms, sphere_on_the_path, solver):
    waypoints = paper_segment(n_steps=40, length_fraction=0.2)
    q0 = start_configuration(ssrms)
    query = ClearanceQuery(ssrms, [sphere_on_the_path])
    assert query.min_distance(q0) > 0.09  # the start is clear of the sphere
    safety = 0.05
    qp = make_method(
        "qp", ssrms, obstacles=[sphere_on_the_path], solver=solver, safety_margin_m=safety
    )
    qs, position_errors, _, results = track(qp, q0, waypoints)
    clearances = [query.min_distance(q) for q in qs]
    assert all(result.found for result in results)
    assert min(clearances) >= safety - 1e-3
    assert max(result.extras["collision_rows"] for result in results) >= 1
    assert position_errors.max() > 0.1  # it had to leave the path to keep clear
    jpi_qs, _, _, _ = track(
        make_method("jpi", ssrms, obstacles=[sphere_on_the_path]), q0, waypoints
    )
    jpi_clearance = min(query.min_distance(q) for q in jpi_qs)
    assert jpi_clearance < 0.0  # jpi has no collision term: it goes through the sphere
    assert jpi_clearance < min(clearances) - 0.1


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("joint", [0, 3, 6])
def test_qp_never_leaves_the_joint_limits(ssrms, solver, joint):
    """Waypoints from a joint path that crosses the upper limit of ``joint`` by 0.1 rad."""
    q0 = start_configuration(ssrms)
    q0[joint] = ssrms.upper_rad[joint] - 0.05
    waypoints = [ssrms.fk(q0 + np.eye(7)[joint] * 0.15 * k / 30) for k in range(1, 31)]
    qs, _, _, results = track(make_method("qp", ssrms, solver=solver), q0, waypoints)
    assert all(result.found for result in results)
    assert np.all(qs >= ssrms.lower_rad) and np.all(qs <= ssrms.upper_rad)
    # the target does ask for the crossing: an unconstrained tracker crosses it
    free, _, _, _ = track(make_method("jpi", ssrms, null_space_gain=0.0), q0, waypoints)
    assert free[:, joint].max() > ssrms.upper_rad[joint] + 0.02


@pytest.mark.parametrize("solver", SOLVERS)
def test_infeasible_qp_keeps_q_and_reports_the_status(ssrms, solver):
    """A sphere within d_s of the base capsule, which no joint can move: no feasible v."""
    base = next(g for g in ssrms.collision_model.geometryObjects if g.parentJoint == 0)
    assert base.name == "base_link_offset"
    sphere = SphereObstacle((0.0, 0.0, 0.0), 0.05, "at_base")  # inside the base capsule
    q0 = start_configuration(ssrms)
    method = make_method("qp", ssrms, obstacles=[sphere], solver=solver)
    method.reset(q0)
    result = method.step(ssrms.fk(q0), 0.1)
    assert not result.found
    np.testing.assert_array_equal(result.q, q0)
    np.testing.assert_array_equal(method.q, q0)
    expected = {"osqp": "primal infeasible", "proxqp": "primal infeasible", "daqp": "daqp"}
    assert expected[solver] in result.extras["status"]
    assert result.extras["reason"].startswith("QP not solved")
    solved = method.solve(ssrms.fk(q0 + 0.01), q0)
    assert not solved.found and "QP not solved" in solved.extras["reason"]


def test_unknown_solver_name_lists_the_valid_ones(ssrms):
    with pytest.raises(
        UnknownOptionError, match=r"option 'solver' must be one of \['osqp', 'daqp', 'proxqp'\]"
    ):
        make_method("qp", ssrms, solver="gurobi")


@pytest.mark.parametrize(
    ("solver", "module", "extra"), [("daqp", "daqp", "daqp"), ("proxqp", "proxsuite", "proxqp")]
)
def test_missing_solver_names_the_pip_extra(ssrms, monkeypatch, solver, module, extra):
    monkeypatch.setitem(sys.modules, module, None)  # makes `import module` fail
    with pytest.raises(SolverNotInstalledError, match=rf"pip install 'ssrms_compare\[{extra}\]'"):
        make_method("qp", ssrms, solver=solver)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"safety_margin_m": 0.3, "influence_distance_m": 0.2}, "safety_margin_m < influence"),
        ({"regularization": 0.0}, "option 'regularization' must be a finite number > 0"),
        ({"damper_gain_m_s": -1.0}, "option 'damper_gain_m_s' must be a finite number > 0"),
    ],
)
def test_bad_options_are_clear_errors(ssrms, options, message):
    with pytest.raises(InvalidInputError, match=message):
        make_method("qp", ssrms, **options)


def test_unknown_option_is_named(ssrms):
    with pytest.raises(UnknownOptionError, match=r"unknown option\(s\) \['safety_distance_m'\]"):
        make_method("qp", ssrms, safety_distance_m=0.1)


def _per_step_against_references(robot, obstacles, waypoints, q0):
    """Largest joint difference per step of the kept OSQP instance against, from the same state,
    OSQP through qpsolvers (a fresh set-up) and DAQP (an exact active-set solver)."""
    warm = make_method("qp", robot, obstacles=obstacles, solver="osqp")
    cold = make_method("qp", robot, obstacles=obstacles, solver="osqp")
    cold._osqp_warm = False
    exact = make_method("qp", robot, obstacles=obstacles, solver="daqp")
    warm.reset(q0)
    previous = None
    to_cold, to_exact, cold_to_exact, rows = [], [], [], 0
    for target in waypoints:
        for reference in (cold, exact):
            reference.reset(warm.q)
            reference._reference.previous = None if previous is None else pin.SE3(previous)
        kept, fresh, active_set = (m.step(target, 0.1) for m in (warm, cold, exact))
        assert kept.found and fresh.found and active_set.found
        to_cold.append(np.abs(kept.q - fresh.q).max())
        to_exact.append(np.abs(kept.q - active_set.q).max())
        cold_to_exact.append(np.abs(fresh.q - active_set.q).max())
        rows = max(rows, kept.extras["collision_rows"])
        previous = target
    return max(to_cold), max(to_exact), max(cold_to_exact), rows


@requires_solver("daqp")
def test_kept_osqp_instance_solves_the_same_qp_on_the_paper_cases(ssrms, sphere_on_the_path):
    """Free motion (static obstacles, no row active) and a sphere on the path (rows active):
    the updated, warm-started OSQP gives the qpsolvers solution to the solver's tolerance
    (OSQP's eps_abs = 1e-8 on a Hessian whose smallest eigenvalue is lambda = 1e-4 bounds the
    velocity error by ~1e-4 rad/s, 1e-5 rad per step), and is as near DAQP's exact solution."""
    q0 = start_configuration(ssrms)
    obstacles = [
        SphereObstacle((-1.2297, 0.1267, -1.205), 0.1, "b1"),
        SphereObstacle((-1.5297, 0.1067, -1.505), 0.1, "b2"),
    ]
    to_cold, to_exact, cold_to_exact, _ = _per_step_against_references(
        ssrms, obstacles, paper_segment(), q0
    )
    assert to_cold < 1e-9 and to_exact < 1e-9
    to_cold, to_exact, cold_to_exact, rows = _per_step_against_references(
        ssrms, [sphere_on_the_path], paper_segment(n_steps=40, length_fraction=0.2), q0
    )
    assert rows >= 1
    assert to_cold < 3e-5 and to_exact < 3e-5
    assert to_exact < 2.0 * cold_to_exact + 1e-9  # no farther from exact than a fresh set-up


def test_kept_osqp_instance_does_not_carry_history(ssrms, sphere_on_the_path):
    """reset() sets the QP up anew, and solve() does not see the tracking's warm start: the
    same calls give the same numbers, bit for bit, whatever ran before."""
    q0 = start_configuration(ssrms)
    waypoints = paper_segment(n_steps=10, length_fraction=0.2)
    method = make_method("qp", ssrms, obstacles=[sphere_on_the_path], solver="osqp")
    first, _, _, _ = track(method, q0, waypoints)
    target = waypoints[-1]
    solved_first = method.solve(target, q0)
    second, _, _, _ = track(method, q0, waypoints)
    np.testing.assert_array_equal(first, second)
    fresh = make_method("qp", ssrms, obstacles=[sphere_on_the_path], solver="osqp")
    np.testing.assert_array_equal(fresh.solve(target, q0).q, solved_first.q)
    np.testing.assert_array_equal(method.solve(target, q0).q, solved_first.q)
