"""The SSRMS literature's classic IK, one joint locked, as an outside analytical peer of IK-HAN.

``ik-locked``: q1 (or q7) is the redundancy's free parameter, the 6R rest is solved in closed
form by EAIK (``pip install 'ssrms_compare[eaik]'``) and the locked angle is chosen by IK-HAN's
search (:mod:`ssrms_compare.ik_han.search`: the same PSO, tasks, weights, random stream, limits
and continuity rules; options :class:`~ssrms_compare.ik_han.options.SearchOptions`).
``ik-locked-grid``: a dense grid refined by golden section. See docs/ik_locked.md.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import SolverNotInstalledError
from ssrms_compare.ik_han.forward import branch_of_frames, forward_frames
from ssrms_compare.ik_han.geometry import axis_frames, kinematic_constants, not_ssrms_reason
from ssrms_compare.ik_han.options import GridOptions, SearchOptions
from ssrms_compare.ik_han.pso import RandomStream, random_count, wrap_to_window
from ssrms_compare.ik_han.search import (
    FALLBACK_GRID_POINTS,
    GOLDEN,
    REFINE_BUDGET,
    golden_narrow,
    swarm_keep,
    swarm_move,
)
from ssrms_compare.ik_han.tasks import TASK_NAMES, capsule_array, obstacle_array
from ssrms_compare.methods import _locked_kernel as kernel
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.robot import Robot

__all__ = ["IkLocked", "IkLockedGrid", "IkLockedGridOptions", "IkLockedOptions", "import_eaik"]


def import_eaik() -> Any:
    """Import EAIK's ``HomogeneousRobot``, or raise :class:`SolverNotInstalledError`."""
    try:
        return importlib.import_module("eaik.IK_Homogeneous").HomogeneousRobot
    except ImportError as exc:
        raise SolverNotInstalledError(
            "ik-locked: EAIK is not installed (cannot import 'eaik'); install it with: "
            "pip install 'ssrms_compare[eaik]'"
        ) from exc


@dataclass(frozen=True)
class IkLockedOptions(SearchOptions):
    """Options of ``ik-locked``: IK-HAN's search (``SearchOptions``, same defaults), the lock.

    Attributes:
        locked_joint: The locked joint, 1 (shoulder roll) or 7 (wrist roll).
        obstacle_model: X2 distance model; only ``"exact"`` (link capsules).
    """

    locked_joint: Literal[1, 7] = 1
    obstacle_model: Literal["exact"] = "exact"


@dataclass(frozen=True)
class IkLockedGridOptions(GridOptions, IkLockedOptions):
    """Options of ``ik-locked-grid``: those of ``ik-locked`` plus the grid (``GridOptions``)."""


#: ``golden_narrow`` as Python (the same arithmetic: no fastmath), called from this Python loop
#: without the cost of a compiled call per step.
_narrow = getattr(golden_narrow, "py_func", golden_narrow)  # plain under NUMBA_DISABLE_JIT


class Locked6R:
    """EAIK's closed form of the 6R sub-arm, built once with the locked joint at 0.

    Args:
        robot: The 7-DOF arm.
        locked_index: Index 0 (q1) or 6 (q7) of the locked joint.
    """

    def __init__(self, robot: Robot, locked_index: int) -> None:
        homogeneous_robot = import_eaik()
        # z along each joint axis at q = 0, then the tool. A joint 3 or 5 whose axis is
        # reversed against joint 4's is given to EAIK along joint 4's (EAIK's solutions are
        # wrong for anti-parallel inner axes) and its angle negated back (``_signs``).
        stack = axis_frames(robot)
        signs = np.array(kinematic_constants(robot).offsets[:, 3], dtype=float)
        for i in np.flatnonzero(signs < 0.0):
            stack[i][:3, 1:3] *= -1.0
        self._signs = signs
        self._flipped = bool(np.any(signs < 0.0))
        self.locked_index = locked_index
        self.eaik = homogeneous_robot(stack, fixed_axes=[(locked_index, 0.0)])
        self.family = str(self.eaik.getKinematicFamily())
        axis = stack[locked_index]  # the locked joint turns about z of its frame at q = 0
        if locked_index == 0:
            self._left, self._right = axis, np.linalg.inv(axis)
        else:
            tool = stack[-1]
            self._left = np.linalg.inv(tool) @ axis
            self._right = np.linalg.inv(axis) @ tool
        self._rot = np.eye(4)

    def target(self, H: np.ndarray, angle_rad: float) -> np.ndarray:
        """The 6R target of pose ``H`` with the locked joint at ``angle_rad`` [rad]."""
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        rot = self._rot
        rot[0, 0] = c
        rot[0, 1] = s
        rot[1, 0] = -s
        rot[1, 1] = c  # RotZ(-angle)
        if self.locked_index == 0:
            return self._left @ rot @ self._right @ H
        return H @ self._left @ rot @ self._right

    def targets(self, H: np.ndarray, angles_rad: Sequence[float]) -> np.ndarray:
        """The 6R targets (n, 4, 4) of pose ``H`` for many locked angles [rad].

        :meth:`target`'s operations on a stack (the cosines by ``math``, the products in the
        same order): bit for bit :meth:`target` of each angle (tested).
        """
        n = len(angles_rad)
        rot = np.zeros((n, 4, 4))
        rot[:, 2, 2] = rot[:, 3, 3] = 1.0
        c = np.array([math.cos(a) for a in angles_rad])
        s = np.array([math.sin(a) for a in angles_rad])
        rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1] = c, s, -s, c
        if self.locked_index == 0:
            return ((self._left @ rot) @ self._right) @ H
        return ((H @ self._left) @ rot) @ self._right

    def solve(self, H: np.ndarray, angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """EAIK's solutions (n, 7) (locked joint 0) and which are exact (not ``is_LS``)."""
        return self._solutions(self.eaik.IK(self.target(H, angle_rad)))

    def solve_many(
        self, H: np.ndarray, angles_rad: Sequence[float]
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """:meth:`solve` of each angle, through EAIK's batched call.

        One worker thread: the same solutions, bit for bit, without a Python call per angle.
        """
        batch = self.eaik.IK_batched(self.targets(H, angles_rad), num_worker_threads=1)
        return [self._solutions(solution) for solution in batch]

    def _solutions(self, solution: Any) -> tuple[np.ndarray, np.ndarray]:
        q = np.ascontiguousarray(solution.Q, dtype=float).reshape(-1, 7)
        if self._flipped:
            q = np.ascontiguousarray(q * self._signs)
        exact = np.ascontiguousarray(~np.asarray(solution.is_LS, dtype=bool)).reshape(-1)
        return q, exact


class _IkLockedBase(IKMethod):
    """What ``ik-locked`` and ``ik-locked-grid`` share (see the module docstring)."""

    grid_mode: ClassVar[bool] = False

    def __init__(
        self, robot: Robot, obstacles: Iterable[SphereObstacle] = (), **options: Any
    ) -> None:
        super().__init__(robot, obstacles, **options)
        opts = self.options
        self._lock = 0 if opts.locked_joint == 1 else 6
        self._arm = Locked6R(robot, self._lock)
        k = kinematic_constants(robot)
        self._k = k
        settings = np.zeros(kernel.SETTINGS_COUNT)
        for i, task in enumerate(TASK_NAMES):
            settings[kernel.S_WEIGHT + i] = opts.weights[i] if task in opts.tasks else 0.0
        settings[kernel.S_X2_ON] = 1.0 if "X2" in opts.tasks else 0.0
        settings[kernel.S_XI0] = opts.collision_distance_m
        settings[kernel.S_XI] = opts.safety_margin_m
        settings[kernel.S_X3_ABS] = 1.0 if opts.x3 == "abs" else 0.0
        capsules = np.ascontiguousarray(capsule_array(robot))
        # The compiled frames are D-H frame 0's (forward_frames), so are the obstacles.
        obstacle_rows = np.ascontiguousarray(obstacle_array(self.obstacles, k.base, k.base_origin))
        self._static = (k.fixed, k.offsets, k.c, k.lower, k.upper, capsules, obstacle_rows)
        self._settings = settings
        self._scratch = (
            np.empty((8, 3, 3)),
            np.empty((8, 3)),
            np.empty((capsules.shape[0], 6)),
            np.empty(max(obstacle_rows.shape[0], 1)),
            np.empty(7),
        )
        self._out_q = np.empty(7)
        self._out = np.empty(kernel.OUT_COUNT)
        count = random_count(opts.particles, opts.iterations)
        self._stream = RandomStream(opts.seed, count)
        self._solve_rand = RandomStream(opts.seed, count).next().copy()
        grid = opts.grid_points if isinstance(opts, IkLockedGridOptions) else FALLBACK_GRID_POINTS
        self._grid_points = grid
        tolerance = opts.refine_tolerance_rad if isinstance(opts, IkLockedGridOptions) else 1e-9
        self._tolerance = tolerance
        self._evaluations = 0
        q_warm = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])  # compile outside the clocks
        self._evaluate(robot.fk(q_warm).homogeneous, q_warm, 0.0, True, 0)
        swarm = np.zeros((5, 1))
        for generation in (0, 1):
            swarm_move(swarm, generation, np.full(3, 0.5), 0.0, 0.7, 1.5, 1.5)
            swarm_keep(swarm, generation, 0.0, math.inf)

    @classmethod
    def not_applicable_reason(cls, robot: Robot) -> str | None:
        """The tasks X3, X4 and the branches are those of the SSRMS-type arm."""
        reason = not_ssrms_reason(robot)
        return None if reason is None else f"ik-locked uses IK-HAN's tasks and branches: {reason}"

    # ------------------------------------------------------------------ one locked angle
    def _evaluate(
        self,
        H: np.ndarray,
        q_prev: np.ndarray,
        delta: float,
        continuous: bool,
        branch: int,
        solved: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> float:
        """Fitness of the locked angle ``q_prev[lock] + delta`` (fills ``_out``, ``_out_q``).

        ``solved``: the 6R solutions of that angle when already computed (:meth:`_solve_all`).
        """
        self._evaluations += 1
        angle = q_prev[self._lock] + delta
        solutions, exact = self._arm.solve(H, angle) if solved is None else solved
        return float(
            kernel.score_solutions(
                solutions, exact, self._lock, angle, delta, q_prev, continuous, branch,
                *self._static, self._settings, *self._scratch, self._out_q, self._out,
            )
        )  # fmt: skip

    def _solve_all(self, ctx: tuple, deltas: Sequence[float]) -> list:
        """The 6R solutions of the locked angles ``q_prev[lock] + delta`` (one batched call)."""
        base = ctx[1][self._lock]
        return self._arm.solve_many(ctx[0], [base + delta for delta in deltas])

    def _pso(self, ctx: tuple, rand: np.ndarray, history: np.ndarray) -> tuple[float, float]:
        """IK-HAN's PSO (``search.swarm_move``, ``swarm_keep``) on the locked angle's change."""
        opts = self.options
        swarm = np.empty((5, opts.particles))
        best, best_f = 0.0, math.inf
        for g in range(opts.iterations + 1):
            swarm_move(swarm, g, rand, best, opts.inertia, opts.cognitive, opts.social)
            solved = self._solve_all(ctx, swarm[0])  # a generation's particles at once
            for p, delta in enumerate(swarm[0]):
                swarm[4, p] = self._evaluate(ctx[0], ctx[1], delta, ctx[2], ctx[3], solved[p])
            best, best_f = swarm_keep(swarm, g, best, best_f)
            history[g] = best_f
        return best, best_f

    def _golden(self, ctx: tuple, a: float, b: float) -> tuple[float, float]:
        """IK-HAN's golden section (``search.golden_narrow``) on the locked angle's change."""
        c1 = b - GOLDEN * (b - a)
        c2 = a + GOLDEN * (b - a)
        f1 = self._evaluate(ctx[0], ctx[1], c1, ctx[2], ctx[3])
        f2 = self._evaluate(ctx[0], ctx[1], c2, ctx[2], ctx[3])
        used = 2
        while b - a > self._tolerance and used < REFINE_BUDGET:
            a, b, c1, c2, f1, f2, left = _narrow(a, b, c1, c2, f1, f2)
            if left:
                f1 = self._evaluate(ctx[0], ctx[1], c1, ctx[2], ctx[3])
            else:
                f2 = self._evaluate(ctx[0], ctx[1], c2, ctx[2], ctx[3])
            used += 1
        return (c1, f1) if f1 <= f2 else (c2, f2)

    def _scan(self, ctx: tuple, counts: np.ndarray) -> tuple[float, float, float]:
        """Grid over delta in [-pi, pi), golden section around every local minimum."""
        points = self._grid_points
        step = math.tau / points
        values = np.empty(points)
        best, best_f = 0.0, math.inf
        deltas = [-math.pi + j * step for j in range(points)]
        solved = self._solve_all(ctx, deltas)  # the whole grid at once
        for j, delta in enumerate(deltas):
            values[j] = f = self._evaluate(ctx[0], ctx[1], delta, ctx[2], ctx[3], solved[j])
            counts[int(self._out[kernel.O_STATUS])] += 1
            if f < best_f:
                best, best_f = delta, f
        grid_f = best_f
        if best_f == math.inf:
            return best, best_f, grid_f
        for j in range(points):
            f = values[j]
            if f == math.inf or f > values[j - 1] or f > values[(j + 1) % points]:
                continue
            delta = -math.pi + j * step
            x, fx = self._golden(ctx, delta - step, delta + step)
            if fx < best_f:
                best, best_f = x, fx
        return wrap_to_window(best, -math.pi, math.tau), best_f, grid_f

    # ------------------------------------------------------------------ one step
    def _branch_of(self, q: np.ndarray) -> int:
        frames, origins = self._scratch[0], self._scratch[1]
        forward_frames(q, self._k.fixed, self._k.offsets, frames, origins)
        return int(branch_of_frames(frames, origins, self._k.c))

    def _solve_one(
        self, target: pin.SE3, q_prev: np.ndarray, continuous: bool, rand: np.ndarray
    ) -> StepResult:
        H = np.ascontiguousarray(target.homogeneous)
        self._evaluations = 0
        branch_prev = self._branch_of(q_prev)
        opts = self.options
        history = np.full(opts.iterations + 1 if not self.grid_mode else 2, math.nan)
        counts = np.zeros(8)
        ctx = (H, q_prev, continuous, branch_prev)
        grid_fallback = reconfigured = False
        best, best_f = 0.0, math.inf
        if not self.grid_mode:
            best, best_f = self._pso(ctx, rand, history)
        if best_f == math.inf:
            grid_fallback = not self.grid_mode
            best, best_f, grid_f = self._scan(ctx, counts)
            if self.grid_mode:
                history[:] = (grid_f, best_f)
        branch = branch_prev
        if best_f == math.inf:  # reconfigure: any branch and representation
            reconfigured = True
            ctx = (H, q_prev, False, -1)
            best, best_f, _ = self._scan(ctx, counts)
        evaluations = self._evaluations
        iterations = opts.iterations if not self.grid_mode else evaluations
        if best_f == math.inf:
            return StepResult(
                q=q_prev.copy(),
                found=False,
                iterations=iterations,
                extras=self._failed_extras(q_prev, history, grid_fallback, counts, evaluations),
            )
        # x2_active as ik-han: the arm keeping its locked angle (delta = 0) would be inside d_s.
        safety = opts.collision_distance_m + opts.safety_margin_m
        kept_inside = False
        x2_on = "X2" in opts.tasks and len(self.obstacles) > 0
        if x2_on:
            self._evaluate(H, q_prev, 0.0, continuous, branch_prev)
            status = int(self._out[kernel.O_STATUS])
            kept_inside = status == kernel.STATUS_COLLISION or (
                status == kernel.STATUS_FEASIBLE and self._out[kernel.O_MIN_DISTANCE] < safety
            )
        fitness = self._evaluate(ctx[0], ctx[1], best, ctx[2], ctx[3])
        out = self._out.tolist()
        branch = int(out[kernel.O_BRANCH])
        q = self._out_q.copy()
        extras: dict[str, Any] = {
            "locked_joint": opts.locked_joint,
            "locked_angle_rad": float(q[self._lock]),
            "branch": branch,
            "branch_switch": branch != branch_prev,
            "x2_active": x2_on and (kept_inside or out[kernel.O_MIN_DISTANCE] < safety),
            "X1": out[kernel.O_X],
            "X2": out[kernel.O_X + 1],
            "X3": out[kernel.O_X + 2],
            "X4": out[kernel.O_X + 3],
            "fitness": fitness,
            "fitness_history": history,
            "grid_fallback": grid_fallback,
            "reconfigured": reconfigured,
            "evaluations": evaluations,
        }
        return StepResult(q=q, found=True, iterations=iterations, extras=extras)

    def _failed_extras(
        self,
        q_prev: np.ndarray,
        history: np.ndarray,
        grid_fallback: bool,
        counts: np.ndarray,
        evaluations: int,
    ) -> dict[str, Any]:
        nan = math.nan
        parts = [
            f"{int(n)} {kernel.STATUS_TEXT[s]}" for s, n in enumerate(counts) if n > 0 and s != 0
        ]
        reason = (
            f"no admissible value of the locked joint q{self.options.locked_joint} on any "
            f"branch: of {int(counts.sum())} samples, " + ", ".join(parts)
        )
        return {
            "locked_joint": self.options.locked_joint,
            "locked_angle_rad": nan,
            "branch": -1,
            "branch_switch": False,
            "x2_active": False,
            "X1": nan,
            "X2": nan,
            "X3": nan,
            "X4": nan,
            "fitness": nan,
            "fitness_history": history,
            "grid_fallback": grid_fallback,
            "reconfigured": True,
            "evaluations": evaluations,
            "reason": reason,
        }

    # ------------------------------------------------------------------ IKMethod hooks
    def _reset(self, q0: np.ndarray) -> None:
        self._stream.reset()

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        del dt  # Unused: position-level.
        rand = self._solve_rand if self.grid_mode else self._stream.next()
        return self._solve_one(target, q_prev, True, rand)

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        return self._solve_one(target, q_seed, False, self._solve_rand)


@register
class IkLocked(_IkLockedBase):
    """One joint locked (q1 or q7), the 6R rest in closed form by EAIK, PSO on the lock."""

    name = "ik-locked"
    description = (
        "classic SSRMS IK: q1 (or q7) locked, 6R closed form by EAIK, IK-HAN's PSO and "
        "tasks on the locked angle (needs eaik)"
    )
    Options = IkLockedOptions
    grid_mode = False


@register
class IkLockedGrid(_IkLockedBase):
    """``ik-locked`` with a dense grid + golden section: the deterministic optimum."""

    name = "ik-locked-grid"
    description = (
        "ik-locked's fitness on a dense grid of the locked angle refined by golden section "
        "(deterministic reference; needs eaik)"
    )
    Options = IkLockedGridOptions
    grid_mode = True
