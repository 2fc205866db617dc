"""QP differential IK: twist tracking under joint, velocity and collision constraints.

Each step solves, through :func:`qpsolvers.solve_problem`, ``min 1/2 |J v - V|_W^2 +
1/2 lambda |v|^2`` in the joint velocity v under the joint position and velocity limits and a
velocity damper per link-obstacle pair closer than ``influence_distance_m`` (coal, through
:class:`~ssrms_compare.model.collision.ClearanceQuery`); no solution: ``found=False``, the
configuration kept. OSQP's instance is set up once per trajectory (per number of collision
rows) and then updated and warm-started (:mod:`~ssrms_compare.methods._qp_osqp`); the other
back ends go through qpsolvers. ``solve`` iterates it toward a fixed pose. Formulation and the
time split of the extras: docs/baselines.md.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import qpsolvers
import scipy.sparse as sparse

from ssrms_compare.methods._differential import (
    ToolKinematics,
    TwistReference,
    error_gain_per_s,
)
from ssrms_compare.methods._iterate import iterate_to_tolerance
from ssrms_compare.methods._linalg_kernel import all_finite, qp_assemble
from ssrms_compare.methods._qp_backends import (
    QpSolverName,
    require_qp_solver,
    solution_status,
    solve_problem,
)
from ssrms_compare.methods._qp_osqp import WarmOsqp
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.collision import ClearanceQuery
from ssrms_compare.model.options import MethodOptions, above, at_least, option

__all__ = ["QpOptions", "QuadraticProgramIK"]

_clock = time.perf_counter


@dataclass(frozen=True)
class QpOptions(MethodOptions):
    """Options of ``qp``.

    Attributes:
        solver: QP back end through qpsolvers: ``osqp`` (core dependency), ``daqp`` or
            ``proxqp`` (extras ``ssrms_compare[daqp]``, ``ssrms_compare[proxqp]``).
        kp_per_s: Pose-error gain Kp of the desired twist [1/s] (``Kp dt = 1`` corrects the
            whole error of the previous step; the applied gain is capped at ``1 / dt``).
        position_weight: Weight of the linear rows of the twist error [(s/m)^2].
        orientation_weight: Weight of the angular rows of the twist error [(s/rad)^2].
        regularization: Tikhonov weight lambda on |v|^2 [(s/rad)^2]. With 1e-6 the Hessian's
            condition number (~1e7: J'J is singular along the self-motion) made OSQP stop
            "solved inaccurate" after 20000 iterations on 2 of 100 solve-mode targets; 1e-4
            costs nothing measurable in tracking.
        safety_margin_m: d_s, the clearance the damper keeps [m]: coal distance between the
            link surface and the obstacle surface (the SSRMS capsules already carry the paper's
            xi_0 = a4/2, so this is the paper's margin xi). The runner fills it from the
            experiment's ``[safety] safety_margin_m``, as for IK-HAN.
        influence_distance_m: d_i, pairs closer than this get a constraint row [m].
        damper_gain_m_s: xi, the largest approach speed allowed at d_i [m/s].
        position_tolerance_m: ``solve`` stops when the position error is below this [m] ...
        orientation_tolerance_rad: ... and the rotation angle below this [rad].
        max_iterations: Iteration budget of ``solve``.
        solve_time_step_s: The dt of one ``solve`` iteration [s] (it scales the velocity and
            collision rows; the position limits hold at every iterate).
    """

    solver: QpSolverName = "osqp"
    kp_per_s: float = option(10.0, above(0), unit="1/s")
    position_weight: float = option(1.0, above(0), unit="(s/m)^2")
    orientation_weight: float = option(1.0, above(0), unit="(s/rad)^2")
    regularization: float = option(1e-4, above(0), unit="(s/rad)^2")
    safety_margin_m: float = option(0.05, at_least(0), unit="m")
    influence_distance_m: float = option(0.3, above(0), unit="m")
    damper_gain_m_s: float = option(0.5, above(0), unit="m/s")
    position_tolerance_m: float = option(1e-6, above(0), unit="m")
    orientation_tolerance_rad: float = option(1e-6, above(0), unit="rad")
    max_iterations: int = option(100, at_least(1))
    solve_time_step_s: float = option(0.1, above(0), unit="s")

    def check(self) -> None:
        """``safety_margin_m < influence_distance_m``."""
        if not self.safety_margin_m < self.influence_distance_m:
            raise ValueError(
                "need safety_margin_m < influence_distance_m, got "
                f"{self.safety_margin_m} and {self.influence_distance_m} [m]"
            )


class _VelocitySolution:
    """One QP: the velocity (``None`` if not found) and what the step reports.

    Attributes:
        velocity: The joint velocity [rad/s], or ``None``.
        status: ``"solved"`` or the back end's status.
        build_time_s: From the start of the step to the solver call, and after it [s] ...
        solve_time_s: ... and the back end's solve [s].
        collision_rows: Damper rows in the QP.
        query_time_s: Of ``build_time_s``: the kinematics and clearance queries [s] ...
        update_time_s: ... and the back end's own set-up (qpsolvers) or value update (OSQP
            kept) [s].
    """

    __slots__ = (
        "build_time_s",
        "collision_rows",
        "query_time_s",
        "solve_time_s",
        "status",
        "update_time_s",
        "velocity",
    )

    def __init__(
        self,
        velocity: np.ndarray | None,
        status: str,
        build_time_s: float,
        solve_time_s: float,
        collision_rows: int,
        query_time_s: float = 0.0,
        update_time_s: float = 0.0,
    ) -> None:
        self.velocity = velocity
        self.status = status
        self.build_time_s = build_time_s
        self.solve_time_s = solve_time_s
        self.collision_rows = collision_rows
        self.query_time_s = query_time_s
        self.update_time_s = update_time_s


@register
class QuadraticProgramIK(IKMethod):
    """Differential IK as a QP with joint, velocity and velocity-damper collision constraints."""

    name = "qp"
    description = (
        "QP differential IK (qpsolvers): twist tracking, joint/velocity limits, "
        "velocity-damper collision constraints"
    )
    Options = QpOptions

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        opts = self.options
        require_qp_solver(opts.solver, self.name)
        self._kinematics = ToolKinematics(robot)
        self._reference = TwistReference()
        model = robot.model
        self._n = model.nv
        self._lower = model.lowerPositionLimit.copy()
        self._upper = model.upperPositionLimit.copy()
        self._velocity_limit = model.velocityLimit.copy()
        self._limits = np.vstack([self._lower, self._upper, self._velocity_limit])
        self._regularization = float(opts.regularization)
        weights = np.array([opts.position_weight] * 3 + [opts.orientation_weight] * 3)
        self._task_weights = weights
        self._eye_regularization = opts.regularization * np.eye(self._n)
        self._no_rows = np.empty((0, self._n))
        self._no_bounds = np.empty(0)
        # Collision pairs: the geometry model of the clearance query (links + obstacle spheres).
        self._clearance = ClearanceQuery(robot, self.obstacles) if self.obstacles else None
        if self._clearance is not None:
            geometry = self._clearance.geometry_model
            self._pair_joint = [
                int(geometry.geometryObjects[pair.first].parentJoint)
                for pair in geometry.collisionPairs
            ]
        # Sparsity pattern of the upper triangle of P for OSQP (column-major).
        columns = [np.arange(j + 1) for j in range(self._n)]
        self._triu_rows = np.concatenate(columns).astype(np.int32)
        self._triu_cols = np.concatenate([np.full(j + 1, j) for j in range(self._n)]).astype(
            np.int32
        )
        triu_indptr = np.concatenate([[0], np.cumsum([j + 1 for j in range(self._n)])])
        self._hessian_csc = sparse.csc_matrix(
            (np.zeros(self._triu_rows.shape[0]), self._triu_rows, triu_indptr.astype(np.int32)),
            shape=(self._n, self._n),
        )
        self._inequality_by_rows: dict[int, sparse.csc_matrix] = {}
        # OSQP set up once per trajectory and updated in place (methods/_qp_osqp.py); the
        # position-level solve has its own instances, set up anew by every solve() so that
        # its result does not depend on the tracking history. ``_osqp_warm = False`` sends
        # OSQP through qpsolvers too (the reference of the tests).
        self._osqp_warm = opts.solver == "osqp"
        self._warm_track = WarmOsqp(self._n, self._triu_rows, triu_indptr.astype(np.int32))
        self._warm_solve = WarmOsqp(self._n, self._triu_rows, triu_indptr.astype(np.int32))

    # ------------------------------------------------------------------ the QP
    def _collision_rows(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Velocity-damper rows ``G v <= h`` of the pairs within the influence distance.

        Must run before :meth:`ToolKinematics.update` at the same ``q`` (both share one data).
        """
        opts = self.options
        clearance = self._clearance
        if clearance is None:
            return self._no_rows, self._no_bounds
        kinematics = self._kinematics
        pin.computeDistances(
            kinematics.model, kinematics.data, clearance.geometry_model, clearance.geometry_data, q
        )
        results = clearance.geometry_data.distanceResults
        distances = [result.min_distance for result in results]
        near = [k for k, d in enumerate(distances) if d < opts.influence_distance_m]
        if not near:
            return self._no_rows, self._no_bounds
        pin.computeJointJacobians(kinematics.model, kinematics.data, q)
        span = opts.influence_distance_m - opts.safety_margin_m
        gain = min(opts.damper_gain_m_s, span / dt)
        rows = np.empty((len(near), self._n))
        bounds = np.empty(len(near))
        for row, k in enumerate(near):
            result = results[k]
            normal = np.asarray(result.normal)
            point_jacobian = kinematics.point_jacobian(
                self._pair_joint[k], np.asarray(result.getNearestPoint1())
            )
            rows[row] = normal @ point_jacobian
            bounds[row] = gain * (distances[k] - opts.safety_margin_m) / span
        return rows, bounds

    def _problem(
        self,
        jacobian: np.ndarray,
        twist: np.ndarray,
        q: np.ndarray,
        dt: float,
        rows: np.ndarray,
        bounds: np.ndarray,
    ) -> qpsolvers.Problem:
        weighted = jacobian.T * self._task_weights
        hessian = weighted @ jacobian + self._eye_regularization
        linear = -(weighted @ twist)
        lower = np.maximum(-self._velocity_limit, (self._lower - q) / dt)
        upper = np.minimum(self._velocity_limit, (self._upper - q) / dt)
        if self.options.solver != "osqp":
            if rows.shape[0] == 0:
                return qpsolvers.Problem(hessian, linear, lb=lower, ub=upper)
            return qpsolvers.Problem(hessian, linear, rows, bounds, lb=lower, ub=upper)
        # OSQP takes sparse matrices. They are built once per shape and their values
        # overwritten (no conversion warning, no scipy.sparse constructor per step, which
        # costs ~25 us each); P as its upper triangle (OSQP's own format), and the bounds as rows
        # of G, which saves qpsolvers the stacking of an identity block (~0.1 ms per QP). Each
        # solve copies the matrices into a new OSQP instance, so reusing them is safe.
        self._hessian_csc.data[:] = hessian[self._triu_rows, self._triu_cols]
        inequality = self._inequality_csc(rows.shape[0])
        inequality.data.reshape(self._n, -1)[:, 2:] = rows.T
        return qpsolvers.Problem(
            self._hessian_csc, linear, inequality, np.concatenate([upper, -lower, bounds])
        )

    def _inequality_csc(self, collision_rows: int) -> sparse.csc_matrix:
        """The sparse ``[I; -I; C]`` of OSQP for ``collision_rows`` rows in C (values to fill)."""
        matrix = self._inequality_by_rows.get(collision_rows)
        if matrix is None:
            n, m = self._n, collision_rows
            per_column = 2 + m
            indices = np.empty((n, per_column), dtype=np.int32)
            indices[:, 0] = np.arange(n)
            indices[:, 1] = np.arange(n, 2 * n)
            indices[:, 2:] = np.arange(2 * n, 2 * n + m)
            values = np.zeros((n, per_column))
            values[:, 0] = 1.0
            values[:, 1] = -1.0
            indptr = np.arange(0, n * per_column + 1, per_column, dtype=np.int32)
            matrix = sparse.csc_matrix(
                (values.ravel(), indices.ravel(), indptr), shape=(2 * n + m, n)
            )
            self._inequality_by_rows[collision_rows] = matrix
        return matrix

    def _solve_qp(
        self,
        jacobian: np.ndarray,
        twist: np.ndarray,
        q: np.ndarray,
        dt: float,
        rows: np.ndarray,
        bounds: np.ndarray,
        start_s: float,
        warm: WarmOsqp | None = None,
    ) -> _VelocitySolution:
        """Build and solve the QP; ``start_s`` is when the step's own work began.

        ``warm``: the OSQP instances to update (the OSQP back end), else qpsolvers.
        """
        queried = _clock()
        if warm is not None and self._osqp_warm:
            m = rows.shape[0]
            instance = warm.instance(m)
            qp_assemble(
                jacobian,
                self._task_weights,
                twist,
                q,
                dt,
                self._limits,
                self._regularization,
                instance.p_values,
                instance.linear,
                instance.joint_lower,
                instance.joint_upper,
            )
            kept = warm.solve(instance, rows, bounds)
            velocity = kept.x
            if velocity is not None and not all_finite(velocity):
                velocity = None
            return _VelocitySolution(
                velocity,
                "solved" if velocity is not None else kept.status,
                (_clock() - start_s) - kept.solve_time_s,
                kept.solve_time_s,
                m,
                queried - start_s,
                kept.update_time_s,
            )
        problem = self._problem(jacobian, twist, q, dt, rows, bounds)
        assembled = time.perf_counter()
        solution = solve_problem(problem, self.options.solver)
        velocity = solution.x if solution.found else None
        if velocity is not None and not np.all(np.isfinite(velocity)):
            velocity = None
        return _VelocitySolution(
            velocity=velocity,
            status="solved"
            if velocity is not None
            else solution_status(solution, self.options.solver),
            build_time_s=(assembled - start_s) + float(solution.build_time or 0.0),
            solve_time_s=float(solution.solve_time or 0.0),
            collision_rows=int(rows.shape[0]),
            query_time_s=queried - start_s,
            update_time_s=float(solution.build_time or 0.0),
        )

    def _integrate(self, q: np.ndarray, velocity: np.ndarray, dt: float) -> np.ndarray:
        return np.clip(q + dt * velocity, self._lower, self._upper)

    # ------------------------------------------------------------------ interface
    def _reset(self, q0: np.ndarray) -> None:
        del q0  # Unused: only the previous waypoint and the QP instances are state.
        self._reference.reset()
        self._warm_track.reset()

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        start = time.perf_counter()
        rows, bounds = self._collision_rows(q_prev, dt)
        tool_pose, jacobian = self._kinematics.update(q_prev)
        feedforward, error = self._reference(tool_pose, target, dt)
        twist = feedforward + error_gain_per_s(self.options.kp_per_s, dt) * error
        qp = self._solve_qp(jacobian, twist, q_prev, dt, rows, bounds, start, self._warm_track)
        extras: dict[str, Any] = {
            "qp_build_time_s": qp.build_time_s,
            "qp_solve_time_s": qp.solve_time_s,
            "qp_query_time_s": qp.query_time_s,
            "qp_update_time_s": qp.update_time_s,
            "collision_rows": qp.collision_rows,
        }
        if qp.velocity is None:
            extras.update(status=qp.status, reason=f"QP not solved: {qp.status}")
            return StepResult(q=q_prev, found=False, iterations=1, extras=extras)
        return StepResult(
            q=self._integrate(q_prev, qp.velocity, dt), found=True, iterations=1, extras=extras
        )

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        dt = self.options.solve_time_step_s
        times = {"qp_build_time_s": 0.0, "qp_solve_time_s": 0.0}
        self._warm_solve.reset()
        Context = tuple[float, np.ndarray, np.ndarray, np.ndarray]

        def evaluate(q: np.ndarray) -> tuple[pin.SE3, Context]:
            start = time.perf_counter()
            rows, bounds = self._collision_rows(q, dt)
            tool_pose, jacobian = self._kinematics.update(q)
            return tool_pose, (start, rows, bounds, jacobian)

        def advance(q: np.ndarray, tool_pose: pin.SE3, context: Context) -> np.ndarray | str:
            start, rows, bounds, jacobian = context
            twist = pin.log6(tool_pose.actInv(target)).vector / dt
            qp = self._solve_qp(jacobian, twist, q, dt, rows, bounds, start, self._warm_solve)
            times["qp_build_time_s"] += qp.build_time_s
            times["qp_solve_time_s"] += qp.solve_time_s
            if qp.velocity is None:
                return f"QP not solved: {qp.status}"
            return self._integrate(q, qp.velocity, dt)

        done = iterate_to_tolerance(target, q_seed, self.options, evaluate, advance)
        extras: dict[str, Any] = {**times, **done.error_extras()}
        if not done.converged:
            status = done.failure or "iteration budget spent"
            extras.update(status=status, reason=f"not converged: {status}")
        return StepResult(q=done.q, found=done.converged, iterations=done.iterations, extras=extras)
