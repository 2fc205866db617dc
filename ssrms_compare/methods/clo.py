"""IK-CLO: the optimal controller of the linearised task-error dynamics, DARE at every step.

Stands in for ref. [1]'s neural critic (eq. 58) with the exact optimal control ``U = -K X`` of
``X(k+1) = X(k) - J U(k)`` (X the 6-D tool-frame pose error), the DARE with ``A = I`` solved in
closed form (:func:`riccati_gain`; ``dare_solver="scipy"`` as a check) at every step. No
joint-limit or collision term. Derivation: docs/baselines.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin
import scipy.linalg

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.methods._differential import (
    ToolKinematics,
    tracking_result,
    wrap_into_limits,
)
from ssrms_compare.methods._iterate import iterate_to_tolerance
from ssrms_compare.methods._linalg_kernel import all_finite, clo_control
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.options import MethodOptions, above, at_least, option, within

__all__ = ["CloOptions", "ClosedLoopOptimalIK", "riccati_gain", "riccati_solution"]


@dataclass(frozen=True)
class CloOptions(MethodOptions):
    """Options of ``ik-clo``.

    Attributes:
        state_weights: Diagonal of Q, the weight of the pose error [1/m^2 x3, 1/rad^2 x3].
        input_weight: R = r I, the weight of the joint increment [1/rad^2]; small values make
            the controller close to a full Gauss-Newton step.
        dare_solver: ``closed-form`` (the A = I solution above) or ``scipy``.
        singular_floor: Relative floor of the eigenvalues of L'JR^-1J'L [-].
        position_tolerance_m: ``solve`` stops when the position error is below this [m] ...
        orientation_tolerance_rad: ... and the rotation angle below this [rad].
        max_iterations: Iteration budget of ``solve``.
    """

    state_weights: tuple[float, ...] = option((1.0,) * 6, above(0), length=6)
    input_weight: float = option(1e-4, above(0), unit="1/rad^2")
    dare_solver: Literal["closed-form", "scipy"] = "closed-form"
    singular_floor: float = option(1e-12, within(0, 1, "()"))
    position_tolerance_m: float = option(1e-6, above(0), unit="m")
    orientation_tolerance_rad: float = option(1e-6, above(0), unit="rad")
    max_iterations: int = option(100, at_least(1))


def _dare_eigen(scaled: np.ndarray, singular_floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvectors V and ``p - 1`` of the closed-form DARE, from ``M = L' J S^-T``.

    ``M M' = L' J R^-1 J' L = V diag(g) V'`` and ``p - 1 = sqrt(1/4 + 1/g) - 1/2``.
    """
    eigenvalues, eigenvectors = np.linalg.eigh(scaled @ scaled.T)
    floor = max(singular_floor * float(eigenvalues[-1]), np.finfo(float).tiny)
    eigenvalues = np.maximum(eigenvalues, floor)
    # sqrt(1/4 + 1/g) - 1/2 written without cancellation for large g.
    p_minus_one = 1.0 / (np.sqrt(0.25 * eigenvalues**2 + eigenvalues) + 0.5 * eigenvalues)
    return eigenvectors, p_minus_one


def _closed_form(
    jacobian: np.ndarray, Q: np.ndarray, R: np.ndarray, singular_floor: float
) -> tuple[np.ndarray, np.ndarray]:
    """``L V`` and ``p - 1`` of the closed-form DARE for general SPD Q and R."""
    q_chol = np.linalg.cholesky(Q)
    r_chol = np.linalg.cholesky(R)
    # M = L' J S^-T = L' (S^-1 J')'
    scaled = q_chol.T @ scipy.linalg.solve_triangular(r_chol, jacobian.T, lower=True).T
    eigenvectors, p_minus_one = _dare_eigen(scaled, singular_floor)
    return q_chol @ eigenvectors, p_minus_one


def _check_weights(jacobian: np.ndarray, Q: np.ndarray, R: np.ndarray) -> None:
    m, n = jacobian.shape
    if Q.shape != (m, m) or R.shape != (n, n):
        raise InvalidInputError(
            f"ik-clo: Q must be {m}x{m} and R {n}x{n} for a {m}x{n} Jacobian, "
            f"got {Q.shape} and {R.shape}"
        )


def riccati_solution(
    jacobian: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    solver: Literal["closed-form", "scipy"] = "closed-form",
    singular_floor: float = 1e-12,
) -> np.ndarray:
    """The stabilising solution P of the DARE with ``A = I``, ``B = -J``.

    Args:
        jacobian: J, m x n.
        Q: State weight, m x m, symmetric positive definite.
        R: Input weight, n x n, symmetric positive definite.
        solver: ``closed-form`` or ``scipy`` (:func:`scipy.linalg.solve_discrete_are`).
        singular_floor: Relative eigenvalue floor of the closed form.
    """
    _check_weights(jacobian, Q, R)
    if solver == "scipy":
        return scipy.linalg.solve_discrete_are(np.eye(Q.shape[0]), -jacobian, Q, R)
    basis, p_minus_one = _closed_form(jacobian, Q, R, singular_floor)
    return Q + (basis * p_minus_one) @ basis.T


def riccati_gain(
    jacobian: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    solver: Literal["closed-form", "scipy"] = "closed-form",
    singular_floor: float = 1e-12,
) -> np.ndarray:
    """The optimal gain ``K = (R + B'PB)^-1 B'PA`` of ``X(k+1) = X(k) - J U(k)``; ``U = -K X``.

    With ``solver="closed-form"`` it is computed as ``K = -R^-1 J' (P - Q)``, the form the
    method uses at every step; with ``"scipy"`` from :func:`scipy.linalg.solve_discrete_are`
    and the textbook formula.
    """
    _check_weights(jacobian, Q, R)
    if solver == "scipy":
        P = riccati_solution(jacobian, Q, R, "scipy")
        B = -jacobian
        return np.linalg.solve(R + B.T @ P @ B, B.T @ P)
    basis, p_minus_one = _closed_form(jacobian, Q, R, singular_floor)
    return -np.linalg.solve(R, jacobian.T @ ((basis * p_minus_one) @ basis.T))


@register
class ClosedLoopOptimalIK(IKMethod):
    """IK-CLO: LQ-optimal control of the linearised task error, DARE solved every step."""

    name = "ik-clo"
    description = (
        "IK-CLO (ref. [1], eq. 58): optimal controller of X(k+1) = X(k) - J U(k), DARE per step "
        "(stands in for the neural critic)"
    )
    Options = CloOptions

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        self._kinematics = ToolKinematics(robot)
        self._lower = robot.model.lowerPositionLimit.copy()
        self._upper = robot.model.upperPositionLimit.copy()
        self._Q = np.diag(np.array(self.options.state_weights, dtype=float))
        self._r = self.options.input_weight
        self._R = self._r * np.eye(robot.nq)
        # M = L' J S^-T with the Cholesky factors L = diag(sqrt(Q_ii)) and S = sqrt(r) I.
        self._sqrt_q = np.sqrt(np.array(self.options.state_weights, dtype=float))
        self._scale_rows = self._sqrt_q[:, None] / math.sqrt(self._r)
        self._sqrt_q_column = np.ascontiguousarray(self._sqrt_q[:, None])
        self._compiled = True  # False: the numpy reference path (tests/test_linalg_kernel.py)

    def _control(self, jacobian: np.ndarray, error: np.ndarray) -> np.ndarray:
        """U = -K X from the DARE at this Jacobian [rad].

        The closed form runs compiled (:func:`~ssrms_compare.methods._linalg_kernel.clo_control`)
        on finite data; :meth:`_control_numpy` is the reference and the path of non-finite data.
        """
        if (
            self._compiled
            and self.options.dare_solver == "closed-form"
            and all_finite(jacobian)
            and all_finite(error)
        ):
            return clo_control(
                jacobian,
                error,
                self._scale_rows,
                self._sqrt_q_column,
                self.options.singular_floor,
                self._r,
            )
        return self._control_numpy(jacobian, error)

    def _control_numpy(self, jacobian: np.ndarray, error: np.ndarray) -> np.ndarray:
        """:meth:`_control` in numpy calls (the reference of the kernel)."""
        if self.options.dare_solver == "scipy":
            return -riccati_gain(jacobian, self._Q, self._R, "scipy") @ error
        eigenvectors, p_minus_one = _dare_eigen(
            self._scale_rows * jacobian, self.options.singular_floor
        )
        # U = R^-1 J' (P - Q) X = J' L V diag(p - 1) V' L' X / r.
        basis = self._sqrt_q[:, None] * eigenvectors
        return (jacobian.T @ (basis @ (p_minus_one * (error @ basis)))) / self._r

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        del dt  # Unused: the controller acts on the position-level error.
        tool_pose, jacobian = self._kinematics.update(q_prev)
        error = pin.log6(tool_pose.actInv(target)).vector
        q = q_prev + self._control(jacobian, error)
        return tracking_result(q, error)

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        def advance(q: np.ndarray, tool_pose: pin.SE3, jacobian: np.ndarray) -> np.ndarray:
            return q + self._control(jacobian, pin.log6(tool_pose.actInv(target)).vector)

        done = iterate_to_tolerance(target, q_seed, self.options, self._kinematics.update, advance)
        return StepResult(
            q=wrap_into_limits(done.q, self._lower, self._upper),
            found=done.converged,
            iterations=done.iterations,
            extras=done.error_extras(),
        )
