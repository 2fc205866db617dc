"""Damped least-squares closed-loop IK, as in Pinocchio's classic inverse-kinematics example.

Each iteration takes the error ``err = log6(T_tool^-1 T_target)`` in the tool frame, the
Jacobian of that error ``J_err = -Jlog6(T_err^-1) J_local`` and the step
``v = -J_err^T (J_err J_err^T + damping I)^-1 err``, integrated as ``q <- q + step_size v``.
Unlike the example, joints are clipped to their limits after every iteration. The linear
algebra of the step runs compiled (:func:`~ssrms_compare.methods._linalg_kernel.dls_velocity`);
the numpy expression beside it is the reference.

Tracking (``step``) runs at most ``step_iterations`` iterations from the previous
configuration; ``solve`` runs at most ``max_iterations`` from the seed. Both stop when
``|err| < tolerance``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ssrms_compare.methods._linalg_kernel import all_finite, dls_velocity
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.options import MethodOptions, above, at_least, option, within


@dataclass(frozen=True)
class DlsOptions(MethodOptions):
    """Options of ``dls``.

    Attributes:
        damping: Damping added to J J^T [-] (Pinocchio's example uses 1e-12).
        step_size: Fraction of the Gauss-Newton step taken per iteration [-].
        tolerance: Stop when the 6-D error norm is below this [m, rad].
        step_iterations: Iteration budget of one tracking step.
        max_iterations: Iteration budget of ``solve``.
    """

    damping: float = option(1e-10, at_least(0))
    step_size: float = option(1.0, within(0, 1, "(]"))
    tolerance: float = option(1e-10, above(0), unit="m, rad")
    step_iterations: int = option(10, at_least(1))
    max_iterations: int = option(200, at_least(1))


@register
class DampedLeastSquares(IKMethod):
    """Damped least-squares closed-loop IK (Pinocchio's classic example)."""

    name = "dls"
    description = (
        "damped least-squares closed-loop IK (Pinocchio's classic example), limits clipped"
    )
    Options = DlsOptions

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        self._data = robot.new_data()
        self._eye6 = np.eye(6)
        self._compiled = True  # False: the numpy reference path (tests/test_linalg_kernel.py)

    def _iterate(self, target: pin.SE3, q: np.ndarray, budget: int) -> StepResult:
        model, data, opts = self.robot.model, self._data, self.options
        fid = self.robot.tool_frame_id
        lower, upper = model.lowerPositionLimit, model.upperPositionLimit
        err_norm = np.inf
        for iteration in range(budget + 1):
            pin.framesForwardKinematics(model, data, q)
            error_transform = data.oMf[fid].actInv(target)
            err = pin.log6(error_transform).vector
            err_norm = float(np.linalg.norm(err))
            if err_norm < opts.tolerance or iteration == budget:
                break
            J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
            v = self._velocity(pin.Jlog6(error_transform.inverse()), J, err)
            q = np.clip(pin.integrate(model, q, opts.step_size * v), lower, upper)
        return StepResult(
            q=q,
            found=err_norm < opts.tolerance,
            iterations=iteration,
            extras={"error_norm": err_norm},
        )

    def _velocity(self, jlog: np.ndarray, J: np.ndarray, err: np.ndarray) -> np.ndarray:
        """``-J_err' (J_err J_err' + damping I)^-1 err`` with ``J_err = -Jlog J``.

        Compiled on finite data; the numpy expression is the reference and the path of
        non-finite data.
        """
        damping = self.options.damping
        if self._compiled and all_finite(J) and all_finite(jlog) and all_finite(err):
            return dls_velocity(jlog, J, err, damping, self._eye6)
        J = -jlog @ J
        return -J.T @ np.linalg.solve(J @ J.T + damping * self._eye6, err)

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        del dt  # Unused: the step is position-level.
        result = self._iterate(target, q_prev, self.options.step_iterations)
        # A tracking step always returns its best configuration; found tells if it converged.
        return result

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        return self._iterate(target, q_seed, self.options.max_iterations)
