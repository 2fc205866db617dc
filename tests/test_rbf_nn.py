"""RBF-NN (eq. (57)): the network formula, offline training on FK samples, tracking accuracy."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from baselines_helpers import (
    free_motion_poses,
    paper_segment,
    start_configuration,
    straight_segment,
    track,
)

from ssrms_compare import InvalidInputError, MethodNotApplicableError, make_method

#: Documented tracking tolerance of rbf-nn on the paper's 20-waypoint segment [m, rad].
RBF_TRACKING_TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def trained(ssrms):
    """A network trained on the paper's segment, and what prepare reported."""
    method = make_method("rbf-nn", ssrms)
    report = method.prepare(paper_segment(), start_configuration(ssrms))
    return method, report


def test_prepare_reports_training_size_and_time(trained):
    method, report = trained
    # 20 waypoints and the last once more, 11 batches of 16 each (<= 4000)
    assert report["training_samples"] == 21 * 11 * 16
    assert report["centres"] == 300
    assert 0 < report["training_time_s"] < 30
    assert report["coverage_max_m"] < 0.05
    assert report["trained_on"] == "20 waypoints"
    method.reset(start_configuration(method.robot))
    extras = method.step(paper_segment()[0], 0.1).extras
    assert extras == {
        "training_samples": report["training_samples"],
        "training_time_s": report["training_time_s"],
    }


def test_network_output_is_eq57_and_nothing_else(trained, ssrms, rng):
    """The step is the Gaussian sum of eq. (57) (+ bias), evaluated unit by unit; no polishing:
    the result does not depend on the previous configuration."""
    method, _ = trained
    network = method.network
    for target in paper_segment()[::5]:
        rotation = pin.log3(network.reference_rotation.T @ target.rotation)
        x = np.concatenate([target.translation, network.orientation_scale_m * rotation])
        expected = network.bias.copy()
        for centre, inverse_width_sq, weight in zip(
            network.centres, network.inverse_widths_sq, network.weights, strict=True
        ):
            sigma = 1.0 / np.sqrt(inverse_width_sq)
            expected += weight * np.exp(-0.5 * (np.linalg.norm(x - centre) / sigma) ** 2)
        expected = np.clip(expected, ssrms.lower_rad, ssrms.upper_rad)
        for _ in range(2):
            method.reset(ssrms.random_q(rng))
            np.testing.assert_allclose(method.step(target, 0.1).q, expected, atol=1e-10)


def test_rbf_tracks_the_paper_segment_within_its_tolerance(trained, ssrms):
    method, _ = trained
    _, position_errors, rotation_errors, _ = track(
        method, start_configuration(ssrms), paper_segment()
    )
    assert position_errors.max() < RBF_TRACKING_TOLERANCE
    assert rotation_errors.max() < RBF_TRACKING_TOLERANCE
    # a network, not an exact solver: its error is its own and well above rounding
    assert position_errors.mean() > 1e-5


def test_rbf_tracks_the_full_free_motion_line_within_5_mm(ssrms):
    """All 1.73 m of x_ini -> x_t in 350 waypoints, one network (docs/baselines.md: 5 mm)."""
    x_ini, x_t = free_motion_poses()
    waypoints = straight_segment(x_ini, x_t, 1.0, 350)
    method = make_method("rbf-nn", ssrms)
    q0 = start_configuration(ssrms)
    method.prepare(waypoints, q0)
    _, position_errors, rotation_errors, _ = track(method, q0, waypoints)
    assert position_errors.max() < 5e-3
    assert rotation_errors.max() < 5e-3
    assert position_errors.mean() < 1.5e-3


def test_grid_centres_also_track(ssrms):
    method = make_method("rbf-nn", ssrms, centre_placement="grid", training_samples=1600)
    report = method.prepare(paper_segment(), start_configuration(ssrms))
    assert report["centre_placement"] == "grid"
    assert 10 <= report["centres"] <= 300
    _, position_errors, _, _ = track(method, start_configuration(ssrms), paper_segment())
    assert position_errors.max() < 5e-3


def test_training_is_reproducible_with_the_seed(ssrms):
    first = make_method("rbf-nn", ssrms, training_samples=320, centres=20)
    second = make_method("rbf-nn", ssrms, training_samples=320, centres=20)
    waypoints, q0 = paper_segment(), start_configuration(ssrms)
    first.prepare(waypoints, q0)
    second.prepare(waypoints, q0)
    np.testing.assert_array_equal(first.network.weights, second.network.weights)


def test_reset_without_prepare_trains_around_the_start(ssrms):
    method = make_method("rbf-nn", ssrms, training_samples=800, centres=100)
    q0 = start_configuration(ssrms)
    method.reset(q0)
    assert "start pose only" in method.training_report["trained_on"]
    result = method.step(ssrms.fk(q0), 0.1)
    assert np.linalg.norm(ssrms.fk(result.q).translation - ssrms.fk(q0).translation) < 1e-3


def test_solve_is_one_network_evaluation(trained, ssrms):
    method, _ = trained
    target = paper_segment()[10]
    result = method.solve(target, start_configuration(ssrms))
    assert result.iterations == 1
    assert not result.found  # 1e-6 is beyond a network
    assert result.extras["position_error_m"] < RBF_TRACKING_TOLERANCE
    untrained = make_method("rbf-nn", ssrms)
    with pytest.raises(InvalidInputError, match=r"not trained; call prepare"):
        untrained.solve(target, start_configuration(ssrms))


def test_not_applicable_to_the_panda(panda):
    with pytest.raises(MethodNotApplicableError, match="'rbf-nn' does not apply to robot 'panda'"):
        make_method("rbf-nn", panda)


def test_bad_prepare_input_is_a_clear_error(ssrms):
    method = make_method("rbf-nn", ssrms)
    q0 = start_configuration(ssrms)
    with pytest.raises(InvalidInputError, match="at least one waypoint"):
        method.prepare([], q0)
    bad = pin.SE3(np.eye(3), np.array([0.0, np.inf, 0.0]))
    with pytest.raises(InvalidInputError, match="waypoint 1 has a non-finite entry"):
        method.prepare([ssrms.fk(q0), bad], q0)
    with pytest.raises(InvalidInputError, match="q0 has a non-finite entry"):
        method.prepare([ssrms.fk(q0)], np.full(7, np.nan))
    with pytest.raises(InvalidInputError, match="'samples_per_waypoint' must be an integer >= 16"):
        make_method("rbf-nn", ssrms, samples_per_waypoint=4)


@pytest.mark.parametrize(
    ("n", "dims", "count", "seed"), [(3024, 9, 300, 0), (50, 2, 50, 7), (400, 3, 1, 3)]
)
def test_kmeans_pp_seeds_are_scipys_bit_for_bit(n, dims, count, seed):
    """The O(n k) seeding draws what scipy's kmeans2(minit="++") draws, and kmeans2 from those
    seeds ends where kmeans2 with its own seeding ends (exactly); the stream is left alike."""
    import scipy.cluster.vq

    from ssrms_compare.methods.rbf_nn import kmeans_pp_seeds

    data = np.random.default_rng(seed + 100).normal(size=(n, dims))
    data[: n // 10] = data[0]  # repeated points (zero distances) as the training data has
    ours_rng, scipy_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    seeds = kmeans_pp_seeds(data, count, ours_rng)
    reference = scipy.cluster.vq._kpp(data, count, scipy_rng, np)
    assert np.array_equal(seeds, reference)
    assert ours_rng.uniform() == scipy_rng.uniform()
    expected, _ = scipy.cluster.vq.kmeans2(
        data, count, minit="++", seed=np.random.default_rng(seed)
    )
    got, _ = scipy.cluster.vq.kmeans2(
        data, kmeans_pp_seeds(data, count, np.random.default_rng(seed)), minit="matrix"
    )
    assert np.array_equal(got, expected)
