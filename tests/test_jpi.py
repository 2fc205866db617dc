"""IK-JPI (eq. (56)): the update against an independent implementation, the null-space sign,
tracking of the paper's segment and the joint-limit gradient against finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from baselines_helpers import paper_segment, start_configuration, track

from ssrms_compare import InvalidInputError, make_method
from ssrms_compare.methods.jpi import joint_limit_gradient

#: Documented tracking tolerance of jpi on the paper's segment (docs/baselines.md) [m, rad].
JPI_TRACKING_TOLERANCE = 5e-5


def vartheta(q, lower, upper, order):
    return np.sum(np.abs((q - 0.5 * (upper + lower)) / (upper - lower)) ** order) ** (1 / order)


@pytest.mark.parametrize("order", [2.0, 3.0, 1.5])
def test_joint_limit_gradient_equals_finite_differences(ssrms, rng, order):
    lower, upper = ssrms.lower_rad, ssrms.upper_rad
    for _ in range(20):
        q = ssrms.random_q(rng, margin_rad=0.1)
        gradient = joint_limit_gradient(q, lower, upper, order)
        step = 1e-6
        numeric = np.array(
            [
                (
                    vartheta(q + step * e, lower, upper, order)
                    - vartheta(q - step * e, lower, upper, order)
                )
                / (2 * step)
                for e in np.eye(7)
            ]
        )
        np.testing.assert_allclose(gradient, numeric, atol=1e-8)


def test_joint_limit_gradient_is_zero_at_the_middle(ssrms):
    middle = 0.5 * (ssrms.lower_rad + ssrms.upper_rad)
    assert np.all(joint_limit_gradient(middle, ssrms.lower_rad, ssrms.upper_rad) == 0.0)


def test_step_equals_an_independent_eq56(ssrms, rng):
    """One step against numpy's pinv, the world-frame Jacobian and an explicit projector."""
    gain, k0, dt = 7.0, 0.3, 0.1
    method = make_method("jpi", ssrms, kp_per_s=gain, null_space_gain=k0)
    for _ in range(10):
        q = ssrms.random_q(rng, margin_rad=0.3)
        previous = ssrms.fk(q + rng.normal(0, 0.01, 7))  # last waypoint, off the tool pose
        target = ssrms.fk(q + rng.normal(0, 0.01, 7))
        method.reset(q)
        method._reference.previous = previous  # the state one step into a trajectory
        result = method.step(target, dt)

        tool = ssrms.fk(q)
        # Everything in world axes (LOCAL_WORLD_ALIGNED) this time.
        jacobian = ssrms.jacobian(q)
        rotation = np.kron(np.eye(2), tool.rotation)
        error = rotation @ pin.log6(tool.actInv(previous)).vector
        desired_body = pin.log6(previous.actInv(target)).vector / dt  # in the previous frame
        feedforward = rotation @ (tool.actInv(previous).toActionMatrix() @ desired_body)
        pinv = np.linalg.pinv(jacobian)
        mid, span = 0.5 * (ssrms.upper_rad + ssrms.lower_rad), ssrms.upper_rad - ssrms.lower_rad
        u = (q - mid) / span
        dtheta_0 = -k0 * u / (np.linalg.norm(u) * span)
        velocity = pinv @ (feedforward + gain * error) + (np.eye(7) - pinv @ jacobian) @ dtheta_0
        np.testing.assert_allclose(result.q, q + dt * velocity, atol=1e-12)


def test_null_space_motion_moves_joints_toward_the_middle_without_moving_the_tool(ssrms_table1):
    """The sign read in eq. (56): vartheta decreases at a fixed target, the tool stays put.

    On the literal reading, where q0 was chosen (in the paper frame the same q0 is another
    configuration: vartheta falls by 0.008 there).
    """
    ssrms = ssrms_table1
    q0 = np.array([3.9, -1.0, 0.8, 2.2, 0.5, -1.1, 0.3])  # joint 1 near +270 deg
    target = ssrms.fk(q0)
    lower, upper = ssrms.lower_rad, ssrms.upper_rad
    method = make_method("jpi", ssrms, null_space_gain=1.0)
    method.reset(q0)
    for _ in range(100):
        result = method.step(target, 0.1)
    assert vartheta(result.q, lower, upper, 2) < vartheta(q0, lower, upper, 2) - 0.01
    assert ssrms.limit_margin_rad(result.q) > ssrms.limit_margin_rad(q0) + 0.05
    assert np.linalg.norm(ssrms.fk(result.q).translation - target.translation) < 1e-4
    # Without the null-space term nothing moves.
    still = make_method("jpi", ssrms, null_space_gain=0.0)
    still.reset(q0)
    for _ in range(10):
        unchanged = still.step(target, 0.1)
    np.testing.assert_allclose(unchanged.q, q0, atol=1e-12)


def test_jpi_tracks_the_paper_segment(ssrms):
    q0 = start_configuration(ssrms)
    _, position_errors, rotation_errors, results = track(
        make_method("jpi", ssrms), q0, paper_segment()
    )
    assert all(result.found for result in results)
    assert position_errors.max() < JPI_TRACKING_TOLERANCE
    assert rotation_errors.max() < JPI_TRACKING_TOLERANCE


def test_jpi_has_no_hard_joint_limit(ssrms):
    """A joint driven past its limit goes past it: the gradient is jpi's only protection."""
    q0 = start_configuration(ssrms)
    q0[0] = ssrms.upper_rad[0] - 0.05
    waypoints = [ssrms.fk(q0 + np.eye(7)[0] * 0.15 * k / 30) for k in range(1, 31)]
    qs, position_errors, _, _ = track(make_method("jpi", ssrms), q0, waypoints)
    assert qs[:, 0].max() > ssrms.upper_rad[0] + 0.05
    assert position_errors.max() < 1e-5


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"kp_per_s": 0.0}, "option 'kp_per_s' must be a finite number > 0"),
        ({"null_space_gain": -1.0}, "option 'null_space_gain' must be a finite number >= 0"),
        ({"limit_norm_order": 0.5}, "option 'limit_norm_order' must be a finite number >= 1"),
    ],
)
def test_bad_options_are_clear_errors(ssrms, options, message):
    with pytest.raises(InvalidInputError, match=message):
        make_method("jpi", ssrms, **options)
