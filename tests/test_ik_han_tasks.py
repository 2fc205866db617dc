"""The IK-HAN tasks: X2 "exact" against coal, X2 "paper" against scipy, X1/X3/X4 and (47)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import lsq_linear

from ssrms_compare import ClearanceQuery, SphereObstacle, make_method
from ssrms_compare.ik_han import closed_form as cf
from ssrms_compare.ik_han import forward
from ssrms_compare.ik_han import geometry as geo
from ssrms_compare.ik_han import tasks as tasks
from ssrms_compare.model.dh import BOOM_RADIUS_M, SSRMS_PARAMS_M

XI0 = BOOM_RADIUS_M
XI = 0.05


def frames_of(ssrms, q):
    """The kernel's D-H frames of q (in frame 0), turned into the world (``B``)."""
    constants = geo.kinematic_constants(ssrms)
    frames, origins = np.empty((8, 3, 3)), np.empty((8, 3))
    forward.forward_frames(q, constants.fixed, constants.offsets, frames, origins)
    B = constants.base
    return np.ascontiguousarray(B @ frames), np.ascontiguousarray(origins @ B.T)


def random_obstacles(rng, n):
    return tuple(
        SphereObstacle(tuple(rng.uniform(-2.5, 2.5, 3)), float(rng.uniform(0.0, 0.3)), f"o{k}")
        for k in range(n)
    )


def test_exact_model_equals_the_coal_clearance(ssrms):
    """d_i - capsule radius is the coal clearance of obstacle i, to 1e-9 m."""
    rng = np.random.default_rng(11)
    capsules = tasks.capsule_array(ssrms)
    assert capsules.shape == (9, 7)
    compared = 0
    worst = 0.0
    for _ in range(150):
        q = ssrms.random_q(rng)
        obstacles = random_obstacles(rng, 3)
        frames, origins = frames_of(ssrms, q)
        distances = np.empty(3)
        tasks.exact_distances(
            frames, origins, capsules, tasks.obstacle_array(obstacles), np.empty((9, 6)), distances
        )
        clearance = ClearanceQuery(ssrms, obstacles)(q)
        for k, ob in enumerate(obstacles):
            coal_min = min(p.distance_m for p in clearance.pairs if p.obstacle == ob.name)
            if coal_min > 0.0:  # coal reports penetration differently; compare separation
                worst = max(worst, abs((distances[k] - XI0) - coal_min))
                compared += 1
    assert compared > 300
    assert worst < 1e-9


def test_x2_in_the_solver_uses_the_coal_distances(ssrms):
    """The X2 an ``ik-han`` step reports equals eqs. (45)-(47) of the coal clearances."""
    rng = np.random.default_rng(12)
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    # obstacles within the safety distance of the elbow (along e_o, beyond the boom offsets),
    # X2 weighted lightly so that the solutions stay near them
    elbow = ssrms.joint_frames(q0)[3]
    e_o = elbow.rotation[:, 2]
    obstacles = (
        SphereObstacle(tuple(elbow.translation + 0.16 * e_o), 0.01, "b1"),
        SphereObstacle(
            tuple(elbow.translation + 0.155 * e_o + 0.5 * elbow.rotation[:, 0]), 0, "b2"
        ),
    )
    method = make_method(
        "ik-han",
        ssrms,
        obstacles=obstacles,
        tasks=("X1", "X2", "X3", "X4"),
        weights=(0.09, 1e-7, 0.01, 0.009),
    )
    query = ClearanceQuery(ssrms, obstacles)
    active = 0
    for _ in range(20):
        target = ssrms.fk(q0 + rng.normal(0, 0.02, 7))
        result = method.solve(target, q0)
        assert result.found
        clearance = query(result.q)
        expected = 0.0
        for ob in obstacles:
            d = min(p.distance_m for p in clearance.pairs if p.obstacle == ob.name) + XI0
            expected += tasks.obstacle_penalty(d, XI0, XI)
        assert result.extras["X2"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        active += result.extras["x2_active"]
    assert active > 0


def test_paper_model_is_the_distance_to_the_arm_plane_box(ssrms):
    """Against scipy's bounded least squares on the box O3 + [w_hat, m_hat, e_o] t."""
    rng = np.random.default_rng(13)
    c = SSRMS_PARAMS_M
    constants = geo.kinematic_constants(ssrms)
    for _ in range(60):
        q = ssrms.random_q(rng)
        target = ssrms.fk(q)
        frames, origins, plane = np.empty((8, 3, 3)), np.empty((8, 3)), np.empty(17)
        H = constants.to_frame0(target.homogeneous)  # the kernels work in frame 0
        cf.prepare_frames(H, constants.c, frames, origins)
        e_o = ssrms.elbow_orientation(q)
        e_o0 = np.ascontiguousarray(constants.base.T @ e_o)
        branch = geo.branch_of(ssrms, q)
        assert cf.branch_frames(e_o0, branch, H, constants.c, frames, origins, plane) == 0
        plane[0:3] = constants.base @ plane[0:3]  # w_hat, m_hat into the world
        plane[3:6] = constants.base @ plane[3:6]
        # the triangle O3 - O4' - O5' from Pinocchio's frames, independently
        poses = ssrms.joint_frames(q)
        o3 = poses[2].translation
        o4_prime = o3 + c["c3"] * poses[2].rotation[:, 0]
        o5_prime = poses[4].translation - (c["c4"] + c["c6"]) * e_o
        w = o5_prime - o3
        w_hat = w / np.linalg.norm(w)
        height_vector = (o4_prime - o3) - ((o4_prime - o3) @ w_hat) * w_hat
        height = np.linalg.norm(height_vector)
        axes = np.column_stack([w_hat, height_vector / height, e_o])
        upper = np.array([np.linalg.norm(w), height, c["c4"]])
        obstacles = random_obstacles(rng, 4)
        distances = np.empty(4)
        tasks.paper_distances(o3, e_o, plane, c["c4"], tasks.obstacle_array(obstacles), distances)
        for k, ob in enumerate(obstacles):
            fit = lsq_linear(axes, ob.center - o3, bounds=(np.zeros(3), upper), tol=1e-14)
            box_distance = np.linalg.norm(axes @ fit.x - (ob.center - o3))
            assert distances[k] == pytest.approx(box_distance - ob.radius_m, abs=1e-9)


def test_obstacle_penalty_eqs_45_to_47():
    d_s = XI0 + XI
    assert tasks.obstacle_penalty(d_s, XI0, XI) == 0.0
    assert tasks.obstacle_penalty(d_s + 1.0, XI0, XI) == 0.0
    assert tasks.obstacle_penalty(XI0, XI0, XI) == math.inf
    assert tasks.obstacle_penalty(XI0 - 0.1, XI0, XI) == math.inf
    # continuous at d_s (the printed constant 1/(xi - xi_0)^2 is not)
    assert 0.0 < tasks.obstacle_penalty(d_s - 1e-11, XI0, XI) < 1e-6
    d = XI0 + 0.02
    assert tasks.obstacle_penalty(d, XI0, XI) == pytest.approx(1 / 0.02**2 - 1 / XI**2)
    values = [tasks.obstacle_penalty(XI0 + g, XI0, XI) for g in np.linspace(1e-3, XI, 50)]
    assert np.all(np.diff(values) < 0)  # decreasing toward the safety distance


def test_x3_and_x4_formulas():
    rng = np.random.default_rng(14)
    e_b = np.array([0.0, 1.0, 0.0])
    for _ in range(200):
        e_o = rng.normal(size=3)
        e_o /= np.linalg.norm(e_o)
        e_e = rng.normal(size=3)
        e_e /= np.linalg.norm(e_e)
        # eq. (49) as printed: the default
        printed = 1 / np.linalg.norm(e_b - e_o) + 1 / np.linalg.norm(e_e - e_o)
        assert tasks.x3_singularity(e_o, e_e) == pytest.approx(printed, rel=1e-14)
        assert tasks.x3_singularity(e_o, e_e, False) == pytest.approx(printed, rel=1e-14)
        # x3 = "abs": each term with the nearer of +-e_o
        x3 = tasks.x3_singularity(e_o, e_e, True)
        expected = 1 / min(np.linalg.norm(e_b - e_o), np.linalg.norm(e_b + e_o)) + 1 / min(
            np.linalg.norm(e_e - e_o), np.linalg.norm(e_e + e_o)
        )
        assert x3 == pytest.approx(expected, rel=1e-14)
        assert tasks.x3_singularity(-e_o, e_e, True) == pytest.approx(x3, rel=1e-14)
        if e_o @ e_b >= 0 and e_o @ e_e >= 0:  # the two forms agree
            assert x3 == pytest.approx(printed, rel=1e-14)
        else:  # the printed one is smaller: it does not see the anti-parallel singularity
            assert printed < x3
        x4 = tasks.x4_manipulability(e_o, e_e)
        assert x4 == pytest.approx(((e_b + e_e) @ e_o) ** 2, rel=1e-13, abs=1e-15)
    assert tasks.x3_singularity(e_b, np.array([1.0, 0.0, 0.0])) == math.inf
    # anti-parallel: infinite only for "abs"; as printed the term is 1/2
    assert tasks.x3_singularity(-e_b, np.array([1.0, 0.0, 0.0]), True) == math.inf
    assert tasks.x3_singularity(-e_b, np.array([1.0, 0.0, 0.0])) == pytest.approx(
        0.5 + 1 / math.sqrt(2), rel=1e-14
    )


def test_capsules_come_from_the_dh_capsules(ssrms):
    """Every row of capsule_array reproduces its CapsuleSpec segment in the world."""
    from ssrms_compare.model.dh import ssrms_capsules

    rng = np.random.default_rng(15)
    q = ssrms.random_q(rng)
    frames, origins = frames_of(ssrms, q)
    segments = np.empty((9, 6))
    capsules = tasks.capsule_array(ssrms)
    tasks.capsule_segments(frames, origins, capsules, segments)
    poses = [pin.SE3(ssrms.ssrms.base_rotation, np.zeros(3)), *ssrms.joint_frames(q)]
    for k, cap in enumerate(ssrms_capsules()):
        start = poses[cap.frame_index].act(np.array(cap.start_m))
        end = poses[cap.frame_index].act(np.array(cap.end_m))
        np.testing.assert_allclose(segments[k, :3], start, atol=1e-14)
        np.testing.assert_allclose(segments[k, 3:], end - start, atol=1e-14)
        assert capsules[k, 6] == pytest.approx(1 / cap.length_m**2)


def test_x2_counterfactual_is_the_x2_free_run_inside_the_safety_distance(ssrms):
    """x2_binding of a step: the same step without X2 (same q_prev, same random numbers: the
    first block after a reset) ends inside d_s, by coal's clearance of that solution (< xi).
    The option does not change the X2 run itself."""
    q0 = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
    o5 = ssrms.joint_frames(q0)[4]  # near O5: the X2-free optimum passes on both sides
    centre = tuple(o5.translation + 0.1 * o5.rotation[:, 2])
    obstacles = (SphereObstacle(centre, 0.0, "b1"),)
    options = {"particles": 6, "iterations": 4}
    x2 = ("X1", "X2", "X3", "X4")
    with_cf = make_method(
        "ik-han", ssrms, obstacles=obstacles, tasks=x2, x2_counterfactual=True, **options
    )
    plain = make_method("ik-han", ssrms, obstacles=obstacles, tasks=x2, **options)
    free = make_method("ik-han", ssrms, obstacles=obstacles, tasks=("X1", "X3", "X4"), **options)
    query = ClearanceQuery(ssrms, obstacles)
    rng = np.random.default_rng(16)
    binding = 0
    for _ in range(25):
        q_prev = q0 + rng.normal(0, 0.03, 7)
        target = ssrms.fk(q_prev + rng.normal(0, 0.03, 7))
        for method in (with_cf, plain, free):
            method.reset(q_prev)
        result, reference, alone = (m.step(target, 0.1) for m in (with_cf, plain, free))
        np.testing.assert_array_equal(result.q, reference.q)
        assert "x2_binding" not in reference.extras
        clearance = query.min_distance(alone.q)  # coal: capsule surface to the point
        assert result.extras["x2_free_distance_m"] == pytest.approx(clearance + XI0, abs=1e-9)
        assert result.extras["x2_binding"] == (clearance < XI)
        binding += result.extras["x2_binding"]
    assert 0 < binding < 25
