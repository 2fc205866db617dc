"""IK-CLO: the optimal controller of the linearised task-error dynamics, DARE at every step.

The paper's closed-loop optimisation family (ref. [1], eq. (58)) writes the task error as a
discrete-time system ``X(k+1) = h(X(k)) + g(X(k)) U(k)`` and drives it with the optimal control
of ``f = 1/2 sum_k X'QX + U'RU``, ``U(k) = -R^-1 g' lambda*(k+1)``. Ref. [1] learns the costate
``lambda*`` with a single-network adaptive critic (SNAC) over a Takagi-Sugeno fuzzy model. We
cannot reproduce that network (its structure, training data and weights are not given), so
``ik-clo`` **stands in for the neural critic with the exact optimal controller of the
linearised system**: with the 6-D pose error ``X = log6(T_tool^-1 T_desired)`` (tool frame)
and the joint increment ``U`` [rad]::

    X(k+1) = X(k) - J U(k)            (h(X) = X, g = -J, J the tool-frame Jacobian)

the infinite-horizon cost is minimised by ``U = -K X`` with ``P`` the stabilising solution of
the discrete algebraic Riccati equation (DARE) for ``A = I, B = -J`` and
``K = (R + B'PB)^-1 B'PA``. ``J`` changes with the configuration, so the DARE is solved again
at every step (the costate of the paper is ``lambda*(k+1) = P X(k+1)``).

The DARE with ``A = I`` has a closed form, used by default (``dare_solver="closed-form"``):
with ``Q = L L'`` (Cholesky), ``R = S S'`` and the eigen-decomposition
``L' J R^-1 J' L = V diag(g) V'``, every eigen-direction is a scalar DARE
``p = p / (1 + g p) + 1``, whose positive root is ``p = 1/2 + sqrt(1/4 + 1/g)``, and
``P = L V diag(p) V' L'``. By the push-through identity and the DARE itself,
``(R + J'PJ)^-1 J'P = R^-1 J' (P^-1 + J R^-1 J')^-1 = R^-1 J' (P - Q)``, so the control is
``U = R^-1 J' L V diag(p - 1) V' L' X`` from one 6x6 symmetric eigen-decomposition.
``dare_solver="scipy"`` calls :func:`scipy.linalg.solve_discrete_are` instead (slower; the tests
check that both agree). At a singular J (an eigenvalue ``g = 0``) the DARE has no stabilising
solution; eigenvalues below ``singular_floor * max(g)`` are raised to it, which keeps the gain
finite (it then barely moves along the lost direction).

Tracking runs one controller update per waypoint (``q_k = q_{k-1} + U``, X measured against the
new waypoint); ``solve`` repeats it toward a fixed pose until the tolerances are met. There is
no joint-limit or collision term, as in [1]; nothing clips the result.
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
from ssrms_compare.methods._iterate import check_solve_options, iterate_to_tolerance
from ssrms_compare.methods._linalg_kernel import all_finite, clo_control
from ssrms_compare.methods.base import IKMethod, StepResult, register

__all__ = ["CloOptions", "ClosedLoopOptimalIK", "riccati_gain", "riccati_solution"]


@dataclass(frozen=True)
class CloOptions:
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

    state_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    input_weight: float = 1e-4
    dare_solver: Literal["closed-form", "scipy"] = "closed-form"
    singular_floor: float = 1e-12
    position_tolerance_m: float = 1e-6
    orientation_tolerance_rad: float = 1e-6
    max_iterations: int = 100

    def __post_init__(self) -> None:
        if len(self.state_weights) != 6 or not all(w > 0 for w in self.state_weights):
            raise ValueError(f"state_weights must be 6 numbers > 0, got {self.state_weights}")
        if not self.input_weight > 0:
            raise ValueError(f"input_weight must be > 0, got {self.input_weight}")
        if not 0 < self.singular_floor < 1:
            raise ValueError(f"singular_floor must be in (0, 1), got {self.singular_floor}")
        check_solve_options(self)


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
