"""Shared pieces of the differential (velocity-level) baselines ``jpi``, ``qp`` and ``ik-clo``.

* :class:`ToolKinematics` runs Pinocchio once per step (``computeJointJacobians`` then
  ``updateFramePlacements``) in its own ``pinocchio.Data`` and hands out the tool pose, the tool
  Jacobian in the tool frame (``LOCAL``) and point Jacobians for collision constraints.
* :class:`TwistReference` keeps the previous waypoint and gives the two terms of the bracket of
  eq. (56), ``xdot_d`` and ``x_d - x``, as 6-D twists in the tool frame.
* :func:`pose_error_norms`: position error [m] and rotation angle [rad], the quantities of
  eqs. (53)-(54), the convergence test of every ``solve`` (the loop itself is
  :func:`ssrms_compare.methods._iterate.iterate_to_tolerance`);
* :func:`error_gain_per_s`, :func:`wrap_into_limits`, :func:`tracking_result`: the gain cap,
  the 2 pi wrap and the result of one tracking step.

Frames. Every 6-D vector here is ``[linear; angular]`` in the *tool* frame (Pinocchio's
``LOCAL``): the error ``log6(T_tool^-1 T_desired)`` is a body twist of the tool, so it pairs with
the ``LOCAL`` Jacobian. The minimum-norm joint velocity does not depend on this choice: the
``LOCAL`` and ``LOCAL_WORLD_ALIGNED`` Jacobians differ by an orthogonal 6x6 block rotation.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ssrms_compare.methods._linalg_kernel import all_finite
from ssrms_compare.methods.base import StepResult
from ssrms_compare.model.robot import Robot

__all__ = [
    "ToolKinematics",
    "TwistReference",
    "pose_error_norms",
]


class ToolKinematics:
    """Forward kinematics and Jacobians of one robot, computed once per configuration.

    Args:
        robot: The robot; a private ``pinocchio.Data`` is created for it.
    """

    def __init__(self, robot: Robot) -> None:
        self.model = robot.model
        self.data = robot.new_data()
        self.tool_frame_id = robot.tool_frame_id

    def update(self, q: np.ndarray) -> tuple[pin.SE3, np.ndarray]:
        """Run the kinematics at ``q`` [rad].

        Returns:
            ``transform_tool_to_world`` (a reference into the data, valid until the next update)
            and the 6xn tool Jacobian in the tool frame (``LOCAL``).
        """
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        jacobian = pin.getFrameJacobian(
            self.model, self.data, self.tool_frame_id, pin.ReferenceFrame.LOCAL
        )
        return self.data.oMf[self.tool_frame_id], jacobian

    def point_jacobian(self, joint_id: int, point_in_world: np.ndarray) -> np.ndarray:
        """3xn Jacobian of the velocity of a point rigidly attached to joint ``joint_id``.

        Valid after :meth:`update`. The point's velocity in world axes is
        ``v_joint + omega x (p - o_joint)``.

        Args:
            joint_id: Pinocchio joint carrying the point (0: the fixed world, zero Jacobian).
            point_in_world: The point, world frame [m].
        """
        if joint_id == 0:
            return np.zeros((3, self.model.nv))
        joint_jacobian = pin.getJointJacobian(
            self.model, self.data, joint_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        lever = point_in_world - self.data.oMi[joint_id].translation
        return joint_jacobian[:3] - pin.skew(lever) @ joint_jacobian[3:]


class TwistReference:
    """The bracket of eq. (56): desired tool twist ``xdot_d`` and pose error ``x_d - x``.

    The method keeps the previous waypoint ``T_prev`` (the desired pose at the time of the
    current configuration). For a new waypoint ``T_k`` reached ``dt`` later:

    * ``xdot_d = log6(T_prev^-1 T_k) / dt``, the constant body twist that carries ``T_prev`` to
      ``T_k`` in ``dt``, expressed in the frame of ``T_prev`` and moved to the tool frame with
      the adjoint of ``T_tool^-1 T_prev``;
    * ``x_d - x = log6(T_tool^-1 T_prev)``, the full 6-D pose error (eq. (56) writes a
      difference of positions; we read it as the SE(3) logarithm so that orientation is
      tracked too), in the tool frame.

    Before the first step the previous waypoint is the tool pose itself (no error, no lag).
    """

    def __init__(self) -> None:
        self.previous: pin.SE3 | None = None

    def reset(self) -> None:
        """Forget the previous waypoint (a new trajectory starts)."""
        self.previous = None

    def __call__(
        self, tool_pose: pin.SE3, target: pin.SE3, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Feed-forward twist [m/s, rad/s] and pose error [m, rad], both in the tool frame.

        Args:
            tool_pose: Current ``transform_tool_to_world``.
            target: The new waypoint ``T_k``.
            dt: Time from the previous waypoint [s].

        The new waypoint becomes the previous one.
        """
        previous = pin.SE3(tool_pose) if self.previous is None else self.previous
        tool_from_previous = tool_pose.actInv(previous)
        error = pin.log6(tool_from_previous).vector
        twist_in_previous = pin.log6(previous.actInv(target)).vector / dt
        feedforward = tool_from_previous.toActionMatrix() @ twist_in_previous
        self.previous = pin.SE3(target)
        return feedforward, error


def pose_error_norms(current: pin.SE3, target: pin.SE3) -> tuple[float, float]:
    """Position error [m] and rotation angle [rad] between two poses.

    Returns:
        ``|p_target - p_current|`` (eq. (53)) and the angle of ``R_target R_current^T`` (the
        full angle reading of eq. (54)).
    """
    position = float(np.linalg.norm(target.translation - current.translation))
    angle = float(np.linalg.norm(pin.log3(target.rotation @ current.rotation.T)))
    return position, angle


def error_gain_per_s(kp_per_s: float, dt: float) -> float:
    """The pose-error gain actually applied over a step of ``dt`` [s]: ``min(Kp, 1 / dt)`` [1/s].

    The discrete loop ``e_{k+1} = (1 - Kp dt) e_k`` diverges for ``Kp dt > 2`` and overshoots
    for ``Kp dt > 1``; capping ``Kp dt`` at 1 (dead-beat: the whole error of the last step is
    corrected) keeps a method stable at any waypoint spacing (the paper's dt = 0.1 s gives
    exactly ``Kp dt = 1`` with the default Kp = 10/s; the quick configs use dt = 0.5 s).
    """
    return min(kp_per_s, 1.0 / dt)


def wrap_into_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Move each joint outside its limits by a multiple of 2 pi into them, where possible [rad].

    A revolute joint at ``q + 2 pi k`` gives the same pose, so a position-level iteration that
    drifted out of range (``jpi`` and ``ik-clo`` have no hard limit) keeps its pose and comes
    back within limits whenever the range allows (the SSRMS's +-270 deg always does); a joint
    that cannot be brought in stays as it is and the result fails the limit check.
    """
    wrapped = q.copy()
    outside = (q < lower) | (q > upper)
    for i in np.flatnonzero(outside):
        candidate = q[i] - 2.0 * np.pi * np.round(
            (q[i] - 0.5 * (lower[i] + upper[i])) / (2.0 * np.pi)
        )
        if lower[i] <= candidate <= upper[i]:
            wrapped[i] = candidate
    return wrapped


def tracking_result(q: np.ndarray, error: np.ndarray) -> StepResult:
    """The result of one tracking step of a differential method (jpi, ik-clo).

    Args:
        q: The integrated joints [rad].
        error: The 6-D pose error the step corrected [m, rad].
    """
    return StepResult(
        q=q,
        found=all_finite(q),
        iterations=1,
        extras={"error_norm": math.sqrt(float(error @ error))},
    )
