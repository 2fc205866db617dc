"""IK-CLO: the closed-form DARE and gain against scipy, the step's control, tracking."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from baselines_helpers import paper_segment, start_configuration, track

from ssrms_compare import InvalidInputError, UnknownOptionError, make_method
from ssrms_compare.methods.clo import riccati_gain, riccati_solution

#: Documented tracking tolerance of ik-clo on the paper's segment (docs/baselines.md) [m, rad].
CLO_TRACKING_TOLERANCE = 5e-5


def scipy_gain(jacobian, Q, R):
    """K = (R + B'PB)^-1 B'PA for A = I, B = -J, P from scipy's DARE."""
    A, B = np.eye(jacobian.shape[0]), -jacobian
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A), P


def random_spd(rng, n, low, high):
    basis, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return basis @ np.diag(rng.uniform(low, high, n)) @ basis.T


@pytest.mark.parametrize("weights", ["diagonal", "full"])
def test_gain_and_riccati_solution_equal_scipy_for_a_fixed_jacobian(rng, weights):
    for _ in range(20):
        jacobian = rng.normal(size=(6, 7))
        if weights == "diagonal":
            Q, R = np.diag(rng.uniform(0.1, 10, 6)), np.diag(rng.uniform(1e-4, 1e-1, 7))
        else:
            Q, R = random_spd(rng, 6, 0.1, 10), random_spd(rng, 7, 1e-4, 1e-1)
        expected_gain, expected_P = scipy_gain(jacobian, Q, R)
        P = riccati_solution(jacobian, Q, R)
        np.testing.assert_allclose(P, expected_P, rtol=1e-9, atol=1e-12 * np.abs(expected_P).max())
        # the DARE itself holds: P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q with A = I
        B = -jacobian
        residual = P - (P - P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P) + Q)
        assert np.abs(residual).max() < 1e-9 * np.abs(P).max()
        gain = riccati_gain(jacobian, Q, R)
        np.testing.assert_allclose(gain, expected_gain, atol=1e-9 * np.abs(expected_gain).max())


def test_gain_at_the_ssrms_jacobian_equals_scipy_and_the_step_applies_it(ssrms):
    """The step's U equals -K X with K from scipy's DARE at the same (tool-frame) Jacobian."""
    state_weights, input_weight = (2.0, 2.0, 2.0, 0.5, 0.5, 0.5), 1e-3
    method = make_method("ik-clo", ssrms, state_weights=state_weights, input_weight=input_weight)
    q = start_configuration(ssrms)
    target = ssrms.fk(q + 0.01)
    jacobian = pin.computeFrameJacobian(
        ssrms.model, ssrms.data, q, ssrms.tool_frame_id, pin.ReferenceFrame.LOCAL
    )
    Q, R = np.diag(state_weights), input_weight * np.eye(7)
    gain, _ = scipy_gain(jacobian, Q, R)
    np.testing.assert_allclose(riccati_gain(jacobian, Q, R), gain, atol=1e-10)
    method.reset(q)
    result = method.step(target, 0.1)
    error = pin.log6(ssrms.fk(q).actInv(target)).vector
    np.testing.assert_allclose(result.q, q - gain @ error, atol=1e-12)
    # the closed loop X(k+1) = (I - J K') X of the linearised system is stable
    closed_loop = np.eye(6) + (-jacobian) @ (-gain)
    assert np.max(np.abs(np.linalg.eigvals(closed_loop))) < 1.0


def test_scipy_dare_option_gives_the_same_steps(ssrms):
    q0 = start_configuration(ssrms)
    waypoints = paper_segment(n_steps=3)
    closed, _, _, _ = track(make_method("ik-clo", ssrms), q0, waypoints)
    reference, _, _, _ = track(make_method("ik-clo", ssrms, dare_solver="scipy"), q0, waypoints)
    np.testing.assert_allclose(closed, reference, atol=1e-10)


def test_gain_stays_finite_at_a_singular_jacobian(ssrms):
    """q = 0 is the SSRMS home, rank 3: no stabilising DARE solution; the floor keeps K finite."""
    jacobian = ssrms.jacobian(np.zeros(7))
    assert np.linalg.matrix_rank(jacobian, tol=1e-9) == 3
    gain = riccati_gain(jacobian, np.eye(6), 1e-4 * np.eye(7))
    assert np.all(np.isfinite(gain))
    assert np.abs(gain).max() < 1e4


def test_clo_tracks_the_paper_segment(ssrms):
    _, position_errors, rotation_errors, results = track(
        make_method("ik-clo", ssrms), start_configuration(ssrms), paper_segment()
    )
    assert all(result.found for result in results)
    assert position_errors.max() < CLO_TRACKING_TOLERANCE
    assert rotation_errors.max() < CLO_TRACKING_TOLERANCE


def test_weights_of_the_wrong_shape_are_clear_errors(ssrms):
    with pytest.raises(InvalidInputError, match="'state_weights' must be a list of 6 finite"):
        make_method("ik-clo", ssrms, state_weights=(1.0, 1.0))
    with pytest.raises(InvalidInputError, match="'input_weight' must be a finite number > 0"):
        make_method("ik-clo", ssrms, input_weight=0.0)
    with pytest.raises(UnknownOptionError, match="'dare_solver' must be one of"):
        make_method("ik-clo", ssrms, dare_solver="newton")
    with pytest.raises(InvalidInputError, match="Q must be 6x6 and R 7x7"):
        riccati_gain(np.ones((6, 7)), np.eye(5), np.eye(7))
