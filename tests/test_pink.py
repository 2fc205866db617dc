"""Pink as an outside peer: tracking, limits, the obstacle barrier, and a missing install."""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
from baselines_helpers import (
    QP_SOLVERS,
    free_motion_poses,
    interpolate,
    paper_segment,
    start_configuration,
    track,
)

from ssrms_compare import ClearanceQuery, SolverNotInstalledError, SphereObstacle, make_method

#: Documented tracking tolerance of pink on the paper's segment (docs/baselines.md) [m, rad].
PINK_TRACKING_TOLERANCE = 5e-5

requires_pink = pytest.mark.skipif(
    importlib.util.find_spec("pink") is None,
    reason="Pink (PyPI pin-pink) is not installed: pip install 'ssrms_compare[pink]'",
)


@requires_pink
@pytest.mark.parametrize("solver", QP_SOLVERS)
def test_pink_tracks_the_paper_segment(ssrms, solver):
    _, position_errors, rotation_errors, results = track(
        make_method("pink", ssrms, solver=solver), start_configuration(ssrms), paper_segment()
    )
    assert all(result.found for result in results)
    assert position_errors.max() < PINK_TRACKING_TOLERANCE
    assert rotation_errors.max() < PINK_TRACKING_TOLERANCE


@requires_pink
def test_pink_barrier_keeps_the_obstacle_away(ssrms):
    x_ini, x_t = free_motion_poses()
    sphere = SphereObstacle(tuple(interpolate(x_ini, x_t, 0.15).translation), 0.05, "on_path")
    query = ClearanceQuery(ssrms, [sphere])
    safety = 0.05
    method = make_method("pink", ssrms, obstacles=[sphere], safety_margin_m=safety)
    qs, _, _, results = track(method, start_configuration(ssrms), paper_segment(40, 0.2))
    assert all(result.found for result in results)
    assert min(query.min_distance(q) for q in qs) >= safety - 1e-3


@requires_pink
def test_pink_stays_within_the_joint_limits(ssrms):
    q0 = start_configuration(ssrms)
    q0[0] = ssrms.upper_rad[0] - 0.05
    waypoints = [ssrms.fk(q0 + np.eye(7)[0] * 0.15 * k / 30) for k in range(1, 31)]
    qs, _, _, results = track(make_method("pink", ssrms), q0, waypoints)
    assert all(result.found for result in results)
    assert np.all(qs <= ssrms.upper_rad) and np.all(qs >= ssrms.lower_rad)


@requires_pink
def test_pink_outside_the_limits_is_not_found_and_keeps_q(ssrms):
    method = make_method("pink", ssrms)
    q0 = start_configuration(ssrms)
    q0[0] = ssrms.upper_rad[0] + 0.1
    method.reset(q0)
    result = method.step(ssrms.fk(q0), 0.1)
    assert not result.found
    assert "NotWithinConfigurationLimits" in result.extras["reason"]
    np.testing.assert_array_equal(result.q, q0)


def test_missing_pink_names_the_pip_extra(ssrms, monkeypatch):
    monkeypatch.setitem(sys.modules, "pink", None)  # makes `import pink` fail
    with pytest.raises(SolverNotInstalledError, match=r"pip install 'ssrms_compare\[pink\]'"):
        make_method("pink", ssrms)
