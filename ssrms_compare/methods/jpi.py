"""IK-JPI: Jacobian pseudo-inverse with joint-limit avoidance in the null space, eq. (56).

``dtheta = J^+ (xdot_d + Kp (x_d - x)) - k0 (I - J^+ J) d vartheta / d theta`` with the 6-D
tool-frame pose error, integrated once per waypoint (``q_k = q_{k-1} + dt dtheta``); no
collision term, no hard limit. ``solve`` iterates it toward a fixed pose. The sign of the
null-space term and the other readings: docs/baselines.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesdd as _gesdd

from ssrms_compare.methods._differential import (
    ToolKinematics,
    TwistReference,
    error_gain_per_s,
    tracking_result,
    wrap_into_limits,
)
from ssrms_compare.methods._iterate import iterate_to_tolerance
from ssrms_compare.methods._linalg_kernel import all_finite, jpi_velocity
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.options import MethodOptions, above, at_least, option, within

__all__ = ["JacobianPseudoInverse", "JpiOptions", "joint_limit_gradient"]


@dataclass(frozen=True)
class JpiOptions(MethodOptions):
    """Options of ``jpi``.

    Attributes:
        kp_per_s: Pose-error gain Kp of eq. (56) [1/s]; ``Kp dt = 1`` corrects the whole error
            of the previous step (10 at the paper's dt = 0.1 s). The applied gain is capped at
            ``1 / dt`` (see ``_differential.error_gain_per_s``) so the loop is stable at any dt.
        null_space_gain: k0 in ``dtheta_0 = -k0 d vartheta / d theta`` [rad^2/s] (vartheta is
            dimensionless, its gradient is in [1/rad]); 0 turns the null-space term off.
        limit_norm_order: The p of the p-norm in vartheta [-] (>= 1; 2 is the Euclidean norm).
        rcond: Relative cut-off of small singular values in the pseudo-inverse [-].
        position_tolerance_m: ``solve`` stops when the position error is below this [m] ...
        orientation_tolerance_rad: ... and the rotation angle below this [rad].
        max_iterations: Iteration budget of ``solve``.
        solve_time_step_s: The time step that scales the null-space motion in ``solve`` [s].
        null_space_fade_error: 6-D error norm below which ``solve`` scales the null-space motion
            down in proportion [m, rad].
    """

    kp_per_s: float = option(10.0, above(0), unit="1/s")
    null_space_gain: float = option(0.1, at_least(0), unit="rad^2/s")
    limit_norm_order: float = option(2.0, at_least(1))
    rcond: float = option(1e-10, within(0, 1, "()"))
    position_tolerance_m: float = option(1e-6, above(0), unit="m")
    orientation_tolerance_rad: float = option(1e-6, above(0), unit="rad")
    max_iterations: int = option(100, at_least(1))
    solve_time_step_s: float = option(0.1, above(0), unit="s")
    null_space_fade_error: float = option(1e-2, above(0))


def joint_limit_gradient(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, order: float = 2.0
) -> np.ndarray:
    """Gradient of ``vartheta = ||(q - q_mid) / (q_max - q_min)||_p`` [1/rad].

    ``d vartheta / d q_i = sign(u_i) |u_i|^(p-1) / vartheta^(p-1) / (q_max - q_min)_i`` with
    ``u = (q - q_mid) / (q_max - q_min)``; zero at the middle of every range (where the p-norm
    has no gradient).

    Args:
        q: Joint angles [rad].
        lower: Lower limits [rad].
        upper: Upper limits [rad].
        order: The p of the norm (>= 1).
    """
    span = upper - lower
    normalized = (q - 0.5 * (upper + lower)) / span
    if order == 2.0:
        with np.errstate(over="ignore"):  # a seed of 1e200 rad: the norm is inf, the gradient 0
            norm = float(np.sqrt(normalized @ normalized))
        if norm == 0.0:
            return np.zeros_like(q)
        return normalized / (norm * span)
    magnitude = np.abs(normalized)
    norm = float(np.sum(magnitude**order) ** (1.0 / order))
    if norm == 0.0:
        return np.zeros_like(q)
    return np.sign(normalized) * (magnitude / norm) ** (order - 1.0) / span


@register
class JacobianPseudoInverse(IKMethod):
    """IK-JPI, eq. (56): pseudo-inverse tracking plus joint-limit avoidance in the null space."""

    name = "jpi"
    description = (
        "IK-JPI, eq. (56): Jacobian pseudo-inverse with joint-limit gradient in the null space"
    )
    Options = JpiOptions

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        self._kinematics = ToolKinematics(robot)
        self._reference = TwistReference()
        self._lower = robot.model.lowerPositionLimit.copy()
        self._upper = robot.model.upperPositionLimit.copy()
        self._compiled = True  # False: the numpy reference path (tests/test_linalg_kernel.py)

    def _reset(self, q0: np.ndarray) -> None:
        del q0  # Unused: only the previous waypoint is state.
        self._reference.reset()

    def _velocity(
        self, jacobian: np.ndarray, task_twist: np.ndarray, q: np.ndarray, null_scale: float
    ) -> np.ndarray:
        """Eq. (56): ``J^+ task_twist + (I - J^+ J) dtheta_0`` with ``dtheta_0`` scaled.

        Compiled (:func:`~ssrms_compare.methods._linalg_kernel.jpi_velocity`) on finite data;
        :meth:`_velocity_numpy` is the reference and the path of non-finite data.
        """
        if self._compiled and all_finite(jacobian) and all_finite(task_twist):
            opts = self.options
            return jpi_velocity(
                jacobian,
                task_twist,
                q,
                self._lower,
                self._upper,
                opts.rcond,
                opts.null_space_gain * null_scale,
                opts.limit_norm_order,
            )
        return self._velocity_numpy(jacobian, task_twist, q, null_scale)

    def _velocity_numpy(
        self, jacobian: np.ndarray, task_twist: np.ndarray, q: np.ndarray, null_scale: float
    ) -> np.ndarray:
        """:meth:`_velocity` in numpy and LAPACK calls (the reference of the kernel)."""
        # LAPACK's divide-and-conquer SVD directly: numpy's wrapper costs 6 us more per call.
        u, singular, vt, info = _gesdd(jacobian, full_matrices=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"{self.name}: the SVD of the Jacobian did not converge")
        rank = int(np.count_nonzero(singular > self.options.rcond * singular[0]))
        if rank < singular.shape[0]:
            u, singular, vt = u[:, :rank], singular[:rank], vt[:rank]
        velocity = vt.T @ ((task_twist @ u) / singular)
        gain = self.options.null_space_gain * null_scale
        if gain > 0.0:
            dtheta_0 = -gain * joint_limit_gradient(
                q, self._lower, self._upper, self.options.limit_norm_order
            )
            velocity += dtheta_0 - (vt @ dtheta_0) @ vt
        return velocity

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        tool_pose, jacobian = self._kinematics.update(q_prev)
        feedforward, error = self._reference(tool_pose, target, dt)
        gain = error_gain_per_s(self.options.kp_per_s, dt)
        velocity = self._velocity(jacobian, feedforward + gain * error, q_prev, 1.0)
        # No clipping: the null-space gradient is eq. (56)'s only joint-limit protection, and
        # the tests show qp keeping limits that jpi crosses.
        q = q_prev + dt * velocity
        return tracking_result(q, error)

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        opts = self.options

        def advance(q: np.ndarray, tool_pose: pin.SE3, jacobian: np.ndarray) -> np.ndarray:
            error = pin.log6(tool_pose.actInv(target)).vector
            fade = min(1.0, float(np.linalg.norm(error)) / opts.null_space_fade_error)
            # Kp dt = 1: the task term is the full error; dtheta_0 acts over solve_time_step_s.
            return q + self._velocity(jacobian, error, q, fade * opts.solve_time_step_s)

        done = iterate_to_tolerance(target, q_seed, opts, self._kinematics.update, advance)
        return StepResult(
            q=wrap_into_limits(done.q, self._lower, self._upper),
            found=done.converged,
            iterations=done.iterations,
            extras=done.error_extras(),
        )
