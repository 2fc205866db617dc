"""The coal clearance query against closed-form capsule-sphere distances."""

from __future__ import annotations

import numpy as np
import pytest

from ssrms_compare import ClearanceQuery, InvalidInputError, SphereObstacle
from ssrms_compare.model.collision import capsule_sphere_distance, segment_point_distance
from ssrms_compare.model.dh import BOOM_RADIUS_M, ssrms_capsules


def closed_form_distances(robot, q, obstacles):
    frames = robot.joint_frames(q)
    base = robot.ssrms.base_rotation  # frame 0 in the world
    out = {}
    for cap in ssrms_capsules():
        T = frames[cap.frame_index - 1] if cap.frame_index > 0 else None
        if T is None:
            start, end = base @ np.array(cap.start_m), base @ np.array(cap.end_m)
        else:
            start, end = T.act(np.array(cap.start_m)), T.act(np.array(cap.end_m))
        for ob in obstacles:
            out[(cap.name, ob.name)] = capsule_sphere_distance(
                start, end, cap.radius_m, ob.center, ob.radius_m
            )
    return out


def test_coal_clearance_equals_closed_form(ssrms, rng):
    obstacles = [
        SphereObstacle((-1.2297, 0.1267, -1.205), 0.1, "b1"),
        SphereObstacle((-1.5297, 0.1067, -1.505), 0.05, "b2"),
        SphereObstacle((0.8, 0.5, 1.0), 0.3, "b3"),
    ]
    query = ClearanceQuery(ssrms, obstacles)
    worst = 0.0
    for _ in range(100):
        q = rng.uniform(-3, 3, 7)
        clearance = query(q)
        expected = closed_form_distances(ssrms, q, obstacles)
        assert len(clearance.pairs) == len(expected) == 9 * 3
        for pair in clearance.pairs:
            d = expected[(pair.link, pair.obstacle)]
            if d > 0:  # coal reports penetration depth differently; compare separation only
                worst = max(worst, abs(pair.distance_m - d))
                # witness points are on the surfaces and the normal joins them
                gap = pair.point_on_obstacle_m - pair.point_on_link_m
                assert np.linalg.norm(gap) == pytest.approx(pair.distance_m, abs=1e-9)
                np.testing.assert_allclose(pair.normal * pair.distance_m, gap, atol=1e-9)
        assert clearance.min_distance_m == pytest.approx(min(expected.values()), abs=1e-9)
    assert worst < 1e-9


def test_capsule_radius_is_half_c4():
    assert pytest.approx(0.2265 / 2) == BOOM_RADIUS_M
    booms = [c for c in ssrms_capsules() if c.name.endswith("_boom")]
    assert [c.length_m for c in booms] == [1.5, 1.5]


def test_segment_point_distance_cases():
    assert segment_point_distance([0, 0, 0], [1, 0, 0], [0.5, 2, 0]) == pytest.approx(2.0)
    assert segment_point_distance([0, 0, 0], [1, 0, 0], [3, 0, 4]) == pytest.approx(np.hypot(2, 4))
    assert segment_point_distance([0, 0, 0], [0, 0, 0], [0, 3, 4]) == pytest.approx(5.0)


def test_no_obstacles_gives_infinite_clearance(ssrms):
    assert ClearanceQuery(ssrms, []).min_distance(np.zeros(7)) == np.inf


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"center_m": (0, 0, 0), "radius_m": -0.1}, "radius must be finite and >= 0"),
        ({"center_m": (0, np.nan, 0), "radius_m": 0.1}, "center must be 3 finite numbers"),
        ({"center_m": (0, 0), "radius_m": 0.1}, "center must be 3 finite numbers"),
    ],
)
def test_bad_obstacle_is_a_clear_error(kwargs, message):
    with pytest.raises(InvalidInputError, match=message):
        SphereObstacle(**kwargs)


def test_min_distance_equals_the_full_query(ssrms, rng):
    obstacles = [
        SphereObstacle((-1.2297, 0.1267, -1.205), 0.0, "b1"),
        SphereObstacle((0.8, 0.5, 1.0), 0.3, "b3"),
    ]
    query = ClearanceQuery(ssrms, obstacles)
    for _ in range(50):
        q = rng.uniform(-3, 3, 7)
        assert query.min_distance(q) == query(q).min_distance_m
    assert ClearanceQuery(ssrms, ()).min_distance(np.zeros(7)) == np.inf
