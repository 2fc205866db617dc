"""What every baseline shares: solve mode to 1e-6, the Panda, and clear errors on bad input."""

from __future__ import annotations

import importlib.util

import numpy as np
import pinocchio as pin
import pytest
from baselines_helpers import (
    paper_segment,
    requires_solver,
    start_configuration,
    straight_segment,
    track,
)

from ssrms_compare import (
    ClearanceQuery,
    InvalidInputError,
    MethodNotApplicableError,
    SphereObstacle,
    UnknownOptionError,
    make_method,
    method_names,
)
from ssrms_compare.methods._differential import pose_error_norms
from ssrms_compare.model.paper import THETA_INI

HAVE_PINK = importlib.util.find_spec("pink") is not None
NO_PINK = "Pink (PyPI pin-pink) is not installed: pip install 'ssrms_compare[pink]'"

#: (method, options) run in solve mode; the issue asks dls, jpi and qp to reach 1e-6.
SOLVERS = [
    ("dls", {}),
    ("jpi", {}),
    ("qp", {"solver": "osqp"}),
    pytest.param("qp", {"solver": "daqp"}, marks=requires_solver("daqp")),
    pytest.param("qp", {"solver": "proxqp"}, marks=requires_solver("proxqp")),
    ("ik-clo", {}),
    pytest.param("pink", {}, marks=pytest.mark.skipif(not HAVE_PINK, reason=NO_PINK)),
]
BASELINES = ["jpi", "qp", "ik-clo", "rbf-nn", "pink"]


def test_every_baseline_is_registered():
    assert set(BASELINES) <= set(method_names())


@pytest.mark.parametrize(("name", "options"), SOLVERS)
def test_solve_reaches_random_targets_from_a_nearby_seed(ssrms, rng, name, options):
    method = make_method(name, ssrms, **options)
    for _ in range(30):
        q = rng.uniform(ssrms.lower_rad + 0.3, ssrms.upper_rad - 0.3)
        target = ssrms.fk(q)
        result = method.solve(target, q + rng.normal(0, 0.05, 7))
        position, rotation = pose_error_norms(ssrms.fk(result.q), target)
        assert result.found, result.extras
        assert position <= 1e-6 and rotation <= 1e-6
        assert 1 <= result.iterations <= 100


def test_dls_tracks_the_paper_segment_to_its_iteration_tolerance(ssrms):
    """dls (the foundation's method) on the same segment: it iterates each step to 1e-10."""
    _, position_errors, rotation_errors, results = track(
        make_method("dls", ssrms), start_configuration(ssrms), paper_segment()
    )
    assert all(result.found for result in results)
    assert position_errors.max() < 1e-9 and rotation_errors.max() < 1e-9


@pytest.fixture(scope="module")
def panda_trajectory(panda):
    """A short motion of the Panda: 12 cm and 0.2 rad about the tool axis in 20 steps."""
    q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    start = panda.fk(q0)
    end = pin.SE3(
        start.rotation @ pin.exp3(np.array([0.0, 0.0, 0.2])),
        start.translation + np.array([0.1, 0.05, -0.05]),
    )
    return q0, straight_segment(start, end, 1.0, 20)


@pytest.mark.parametrize(
    ("name", "options"),
    [
        ("dls", {}),
        ("jpi", {}),
        ("qp", {}),
        pytest.param("qp", {"solver": "daqp"}, marks=requires_solver("daqp")),
        ("ik-clo", {}),
        pytest.param("pink", {}, marks=pytest.mark.skipif(not HAVE_PINK, reason=NO_PINK)),
    ],
)
def test_numerical_methods_run_on_the_panda(panda, panda_trajectory, name, options):
    q0, waypoints = panda_trajectory
    qs, position_errors, rotation_errors, results = track(
        make_method(name, panda, **options), q0, waypoints
    )
    assert all(result.found for result in results)
    assert position_errors.max() < 1e-4  # 6 mm per step, one update each
    assert rotation_errors.max() < 1e-4
    assert all(panda.within_limits(q, 1e-9) for q in qs)


@requires_solver("daqp")
def test_qp_with_an_obstacle_runs_on_the_panda_meshes(panda, panda_trajectory):
    """The Panda's collision geometry is triangle meshes: the damper still keeps the sphere
    out, but its linearisation holds only to about a centimetre there (the witness point jumps
    between triangles; see docs/baselines.md), against 1e-5 m on the SSRMS capsules."""
    q0, waypoints = panda_trajectory
    sphere = SphereObstacle((0.45, 0.12, 0.62), 0.05, "beside")
    query = ClearanceQuery(panda, [sphere])
    pairs = query(q0).pairs
    # one pair per link geometry, none of the model's self-collision pairs
    assert len(pairs) == panda.collision_model.ngeoms
    assert {pair.obstacle for pair in pairs} == {"beside"}
    method = make_method("qp", panda, obstacles=[sphere], solver="daqp")
    qs, _, _, results = track(method, q0, waypoints)
    assert all(result.found for result in results)
    assert max(result.extras["collision_rows"] for result in results) >= 1
    qp_clearance = min(query.min_distance(q) for q in qs)
    jpi_qs, _, _, _ = track(make_method("jpi", panda), q0, waypoints)
    assert min(query.min_distance(q) for q in jpi_qs) < 0.0  # jpi touches the sphere
    assert 0.03 < qp_clearance < 0.05  # the 5 cm safety distance, minus the mesh effect


def test_rbf_nn_declares_itself_not_applicable_to_the_panda(panda):
    with pytest.raises(MethodNotApplicableError, match="SSRMS"):
        make_method("rbf-nn", panda)


@pytest.mark.parametrize("name", BASELINES)
def test_unknown_options_are_named(ssrms, name):
    if name == "pink" and not HAVE_PINK:
        pytest.skip(NO_PINK)
    with pytest.raises(UnknownOptionError, match=r"unknown option\(s\) \['gian'\]; valid options"):
        make_method(name, ssrms, gian=1.0)


@pytest.mark.parametrize("name", ["jpi", "qp", "ik-clo", "rbf-nn", "pink"])
def test_non_finite_targets_and_dt_are_clear_errors(ssrms, name):
    if name == "pink" and not HAVE_PINK:
        pytest.skip(NO_PINK)
    method = make_method(name, ssrms)
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    method.reset(q0)
    rotation = np.eye(3)
    rotation[0, 0] = np.nan
    with pytest.raises(InvalidInputError, match="non-finite"):
        method.step(pin.SE3(rotation, np.zeros(3)), 0.1)
    with pytest.raises(InvalidInputError, match="dt must be finite and > 0"):
        method.step(ssrms.fk(q0), float("nan"))
    with pytest.raises(InvalidInputError, match="q_seed has a non-finite entry"):
        method.solve(ssrms.fk(q0), np.full(7, np.inf))


@pytest.mark.parametrize("name", ["jpi", "qp", "ik-clo"])
def test_velocity_level_methods_stay_stable_with_coarse_waypoints(ssrms, name):
    """dt = 0.5 s (the quick configs): Kp dt = 5 would diverge; the gain is capped at 1/dt."""
    from baselines_helpers import free_motion_poses, start_configuration, straight_segment

    x_ini, x_t = free_motion_poses()
    method = make_method(name, ssrms)
    method.reset(start_configuration(ssrms))
    worst = 0.0
    for target in straight_segment(x_ini, x_t, 0.2, 14):  # 0.34 m in 14 steps of 0.5 s
        result = method.step(target, 0.5)
        worst = max(worst, np.linalg.norm(target.translation - ssrms.fk(result.q).translation))
        assert ssrms.within_limits(result.q)
    assert worst < 5e-3


@pytest.mark.parametrize("name", ["jpi", "ik-clo"])
def test_position_level_solutions_come_back_within_limits(ssrms, rng, name):
    """jpi and ik-clo iterate without limits; solve wraps drifted joints by 2 pi into them."""
    from ssrms_compare.methods._differential import wrap_into_limits

    lower, upper = ssrms.lower_rad, ssrms.upper_rad
    q = np.array([100.0, -0.5, 7.0, -9.0, 0.1, 4.0, -4.0])
    wrapped = wrap_into_limits(q, lower, upper)
    assert ssrms.within_limits(wrapped)
    np.testing.assert_allclose(ssrms.fk(wrapped).homogeneous, ssrms.fk(q).homogeneous, atol=1e-12)
    np.testing.assert_array_equal(wrapped[[1, 4, 5, 6]], q[[1, 4, 5, 6]])  # inside: untouched
    seed = np.array(THETA_INI)
    method = make_method(name, ssrms)
    for _ in range(30):
        result = method.solve(ssrms.fk(ssrms.random_q(rng)), seed)
        assert ssrms.within_limits(result.q)
