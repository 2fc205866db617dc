"""Pink (PyPI ``pin-pink``) as an outside peer: the library used as its users use it.

One :func:`pink.solve_ik` per step: a ``FrameTask`` on the tool, a small ``PostureTask`` toward
the start, Pink's configuration and velocity limits and, with obstacles, its collision barrier
on the link-obstacle pairs. Optional (``pip install 'ssrms_compare[pink]'``). Set-up and
choices: docs/baselines.md.
"""

from __future__ import annotations

import importlib
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import SolverNotInstalledError
from ssrms_compare.methods._iterate import iterate_to_tolerance
from ssrms_compare.methods._qp_backends import QpSolverName, require_qp_solver, solver_settings
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.collision import ClearanceQuery
from ssrms_compare.model.options import MethodOptions, above, at_least, option, within

__all__ = ["PinkOptions", "PinkPeer", "import_pink"]


def import_pink() -> Any:
    """Import Pink, or raise :class:`SolverNotInstalledError` naming the pip extra."""
    try:
        return importlib.import_module("pink")
    except ImportError as exc:
        raise SolverNotInstalledError(
            "pink: the Pink library is not installed (cannot import 'pink'); install it with: "
            "pip install 'ssrms_compare[pink]'"
        ) from exc


@dataclass(frozen=True)
class PinkOptions(MethodOptions):
    """Options of ``pink``.

    Attributes:
        solver: QP back end through qpsolvers (``osqp``, ``daqp``, ``proxqp``).
        position_cost: FrameTask position cost [cost/m].
        orientation_cost: FrameTask orientation cost [cost/rad].
        frame_gain: FrameTask gain in (0, 1] [-].
        lm_damping: FrameTask Levenberg-Marquardt damping [-].
        posture_cost: PostureTask cost [cost/rad].
        damping: Tikhonov damping of ``solve_ik`` [cost^2 s^2/rad^2].
        configuration_limit_gain: ConfigurationLimit gain in (0, 1] [-].
        safety_margin_m: d_min of the obstacle barrier [m] (coal distance between surfaces;
            the runner fills it from ``[safety] safety_margin_m``).
        barrier_gain: Barrier gain [1/s].
        safe_displacement_gain: Pink's safe-displacement cost of the barrier [-] (0: off).
        barrier_pairs: How many of the closest link-obstacle pairs the barrier constrains
            (Pink's ``n_collision_pairs``); ``None``: every pair.
        position_tolerance_m: ``solve`` stops when the position error is below this [m] ...
        orientation_tolerance_rad: ... and the rotation angle below this [rad].
        max_iterations: Iteration budget of ``solve``.
        solve_time_step_s: The dt of one ``solve`` iteration [s].
    """

    solver: QpSolverName = "osqp"
    position_cost: float = option(1.0, above(0), unit="cost/m")
    orientation_cost: float = option(1.0, above(0), unit="cost/rad")
    frame_gain: float = option(1.0, within(0, 1, "(]"))
    lm_damping: float = option(0.0, at_least(0))
    posture_cost: float = option(1e-4, at_least(0), unit="cost/rad")
    damping: float = option(1e-12, at_least(0))
    configuration_limit_gain: float = option(0.5, within(0, 1, "(]"))
    safety_margin_m: float = option(0.05, at_least(0), unit="m")
    barrier_gain: float = option(1.0, above(0), unit="1/s")
    safe_displacement_gain: float = option(0.0, at_least(0))
    barrier_pairs: int | None = option(None, at_least(1))
    position_tolerance_m: float = option(1e-6, above(0), unit="m")
    orientation_tolerance_rad: float = option(1e-6, above(0), unit="rad")
    max_iterations: int = option(100, at_least(1))
    solve_time_step_s: float = option(0.1, above(0), unit="s")


@register
class PinkPeer(IKMethod):
    """Pink's differential IK (FrameTask, PostureTask, limits, collision barrier) as a peer."""

    name = "pink"
    description = (
        "Pink (pin-pink) as an outside peer: FrameTask + PostureTask, configuration and "
        "velocity limits, collision barrier"
    )
    Options = PinkOptions

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        pink = import_pink()
        opts = self.options
        require_qp_solver(opts.solver, self.name)
        self._pink = pink
        # Pink stores helpers on the model object: give it a copy, not the robot's model.
        self._model = pin.Model(robot.model)
        self._collision_model = None
        self._barriers: list[Any] = []
        if self.obstacles:
            self._collision_model = ClearanceQuery(robot, self.obstacles).geometry_model
            n_pairs = len(self._collision_model.collisionPairs)
            self._barriers.append(
                pink.barriers.SelfCollisionBarrier(
                    n_collision_pairs=min(n_pairs, opts.barrier_pairs or n_pairs),
                    gain=opts.barrier_gain,
                    safe_displacement_gain=opts.safe_displacement_gain,
                    d_min=opts.safety_margin_m,
                )
            )
        self._frame_task = pink.tasks.FrameTask(
            robot.tool_frame,
            position_cost=opts.position_cost,
            orientation_cost=opts.orientation_cost,
            lm_damping=opts.lm_damping,
            gain=opts.frame_gain,
        )
        self._posture_task = pink.tasks.PostureTask(cost=opts.posture_cost)
        self._tasks = [self._frame_task, self._posture_task]
        self._limits = [
            pink.limits.ConfigurationLimit(self._model, opts.configuration_limit_gain),
            pink.limits.VelocityLimit(self._model),
        ]
        self._settings = solver_settings(opts.solver)
        self._configuration = self._new_configuration(pin.neutral(self._model))

    def _new_configuration(self, q: np.ndarray) -> Any:
        return self._pink.Configuration(
            self._model,
            self._model.createData(),
            q,
            copy_data=False,
            collision_model=self._collision_model,
        )

    def _reset(self, q0: np.ndarray) -> None:
        self._posture_task.set_target(q0)

    def _pink_step(self, q: np.ndarray, target: pin.SE3, dt: float) -> tuple[np.ndarray, str]:
        """One ``solve_ik`` from ``q``; the new q and ``""``, or q and Pink's message."""
        configuration = self._configuration
        configuration.update(q)
        self._frame_task.set_target(target)
        try:
            with warnings.catch_warnings():
                # Pink builds dense matrices (qpsolvers warns for OSQP) and a failed solve is
                # reported through NoSolutionFound below.
                warnings.simplefilter("ignore")
                velocity = self._pink.solve_ik(
                    configuration,
                    self._tasks,
                    dt,
                    solver=self.options.solver,
                    damping=self.options.damping,
                    limits=self._limits,
                    barriers=self._barriers,
                    **self._settings,
                )
        except self._pink.exceptions.PinkError as exc:
            return q, f"{type(exc).__name__}: {exc}"
        if not np.all(np.isfinite(velocity)):
            return q, "Pink returned a non-finite velocity"
        return configuration.integrate(velocity, dt), ""

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        q, reason = self._pink_step(q_prev, target, dt)
        if reason:
            return StepResult(q=q_prev, found=False, iterations=1, extras={"reason": reason})
        return StepResult(q=q, found=True, iterations=1)

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        opts = self.options
        previous_posture = self._posture_task.target_q
        self._posture_task.set_target(q_seed)
        data = self._configuration.data
        frame_id = self.robot.tool_frame_id

        def evaluate(q: np.ndarray) -> tuple[pin.SE3, None]:
            pin.framesForwardKinematics(self._model, data, q)
            return data.oMf[frame_id], None

        def advance(q: np.ndarray, tool_pose: pin.SE3, context: None) -> np.ndarray | str:
            del tool_pose, context  # Unused: Pink reads its own configuration.
            q_next, failure = self._pink_step(q, target, opts.solve_time_step_s)
            return failure if failure else q_next

        try:
            done = iterate_to_tolerance(target, q_seed, opts, evaluate, advance)
        finally:
            if previous_posture is not None:
                self._posture_task.set_target(previous_posture)
        extras: dict[str, Any] = done.error_extras()
        if not done.converged:
            extras["reason"] = f"not converged: {done.failure or 'iteration budget spent'}"
        return StepResult(q=done.q, found=done.converged, iterations=done.iterations, extras=extras)
