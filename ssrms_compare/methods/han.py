"""IK-HAN (the paper's method) and its deterministic grid reference, as registered methods.

``ik-han`` chooses the elbow orientation's azimuth by the PSO of eq. (39) on the fitness (41),
the joints follow in closed form; ``ik-han-grid`` searches a dense grid refined by golden
section (the optimum the PSO is measured against). One compiled call per step
(:mod:`ssrms_compare.ik_han.solver`); :func:`solve_batch` solves many poses in one call. See
docs/ik_han.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar, Literal

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.ik_han import layout, solver
from ssrms_compare.ik_han.analytic import check_robot, failure_reason
from ssrms_compare.ik_han.counterfactual import X2Counterfactual
from ssrms_compare.ik_han.geometry import KinematicConstants, kinematic_constants, not_ssrms_reason
from ssrms_compare.ik_han.options import GridOptions, SearchOptions
from ssrms_compare.ik_han.pso import RandomStream, random_count
from ssrms_compare.ik_han.search import FALLBACK_GRID_POINTS
from ssrms_compare.ik_han.tasks import TASK_NAMES, capsule_array, obstacle_array
from ssrms_compare.methods.base import IKMethod, StepResult, build_options, register
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.options import at_least, option
from ssrms_compare.model.poses import check_pose
from ssrms_compare.model.robot import Robot

__all__ = [
    "BatchResult",
    "IkHan",
    "IkHanGrid",
    "IkHanGridOptions",
    "IkHanOptions",
    "solve_batch",
]


@dataclass(frozen=True)
class IkHanOptions(SearchOptions):
    """Options of ``ik-han``: IK-HAN's search (``ik_han.options.SearchOptions``) and these.

    Attributes:
        obstacle_model: Distance model of X2: ``"exact"`` (link capsules; xi_0 from a link
            axis) or ``"paper"`` (arm-plane box); see :mod:`ssrms_compare.ik_han.tasks`.
        x2_counterfactual: Also solve every step without X2 and report ``x2_binding`` (the
            X2-free optimum is inside d_s) and ``x2_free_distance_m``
            (:mod:`ssrms_compare.ik_han.counterfactual`); the re-solve is left out of the
            step's time.
        x2_start_s: X2 is switched on only from this time of a tracking run on [s] (the
            paper's "freely moves during 0 ~ t_s0", Fig. 17: t_s0 = 0.5 s); 0: from the start.
        hold_still: The hold rule: in tracking, at a target the arm is already at (the target
            holds still), the step keeps the configuration unless the search found a strictly
            lower fitness than staying put (extra ``held``; docs/ik_han.md section 3).
    """

    obstacle_model: Literal["paper", "exact"] = "exact"
    x2_counterfactual: bool = False
    x2_start_s: float = option(0.0, at_least(0), unit="s")
    hold_still: bool = True


@dataclass(frozen=True)
class IkHanGridOptions(GridOptions, IkHanOptions):
    """Options of ``ik-han-grid``: those of ``ik-han`` plus the grid (``GridOptions``).

    The PSO options are accepted and unused, so one option table can drive both.
    """


@dataclass(frozen=True)
class _Problem:
    """Everything the compiled solver needs for one robot, scene and option set."""

    kinematics: KinematicConstants
    constants: np.ndarray
    capsules: np.ndarray
    obstacles: np.ndarray
    particles: int
    iterations: int

    @property
    def random_count(self) -> int:
        return random_count(self.particles, self.iterations)


def _problem(
    robot: Robot, obstacles: tuple[SphereObstacle, ...], options: IkHanOptions
) -> _Problem:
    kinematics = kinematic_constants(robot)
    grid_points, tolerance_rad = FALLBACK_GRID_POINTS, 1e-9  # the PSO's fallback grid
    if isinstance(options, IkHanGridOptions):
        grid_points, tolerance_rad = options.grid_points, options.refine_tolerance_rad
    constants = layout.solver_constants(
        kinematics.c,
        weights=options.weights,
        tasks_on=tuple(task in options.tasks for task in TASK_NAMES),
        exact=options.obstacle_model == "exact",
        collision_distance_m=options.collision_distance_m,
        safety_margin_m=options.safety_margin_m,
        inertia=options.inertia,
        cognitive=options.cognitive,
        social=options.social,
        particles=options.particles,
        iterations=options.iterations,
        grid_points=grid_points,
        refine_tolerance_rad=tolerance_rad,
        x3_both_signs=options.x3 == "abs",
        hold_still=options.hold_still,
    )
    return _Problem(
        kinematics=kinematics,
        constants=constants,
        capsules=np.ascontiguousarray(capsule_array(robot)),
        obstacles=np.ascontiguousarray(
            obstacle_array(obstacles, kinematics.base, kinematics.base_origin)
        ),
        particles=options.particles,
        iterations=options.iterations,
    )


#: The counterfactual extras of a step that did not measure them (``solve``).
_NO_COUNTERFACTUAL: dict[str, Any] = {"x2_binding": False, "x2_free_distance_m": math.nan}


def _counterfactual(
    robot: Robot, obstacles: tuple[SphereObstacle, ...], options: IkHanOptions
) -> X2Counterfactual | None:
    """The X2-free re-solve of option ``x2_counterfactual`` (``None``: off or no X2)."""
    if not (options.x2_counterfactual and "X2" in options.tasks and obstacles):
        return None
    free = replace(options, tasks=tuple(t for t in options.tasks if t != "X2"))
    p = _problem(robot, obstacles, free)
    k = p.kinematics
    static = (p.constants, k.fixed, k.offsets, k.lower, k.upper, p.capsules, p.obstacles)
    safety = options.collision_distance_m + options.safety_margin_m
    return X2Counterfactual(static, safety, max(options.iterations + 1, 2))


class _IkHanBase(IKMethod):
    """The parts ``ik-han`` and ``ik-han-grid`` share (see the module docstring)."""

    mode: ClassVar[int] = layout.MODE_PSO
    TRACE_EXTRAS = ("fitness_history",)

    def __init__(
        self, robot: Robot, obstacles: Iterable[SphereObstacle] = (), **options: Any
    ) -> None:
        super().__init__(robot, obstacles, **options)
        self._problem = _problem(robot, self.obstacles, self.options)
        p = self._problem
        k = p.kinematics
        # The arguments of the compiled call that do not change from step to step.
        self._static = (p.constants, k.fixed, k.offsets, k.lower, k.upper, p.capsules, p.obstacles)
        self._with_x2 = self._static
        self._time_s = 0.0
        if self.options.x2_start_s > 0.0 and "X2" in self.options.tasks:  # X2 off until then
            free = _problem(
                robot,
                self.obstacles,
                replace(self.options, tasks=tuple(t for t in self.options.tasks if t != "X2")),
            )
            self._without_x2 = (
                free.constants,
                k.fixed,
                k.offsets,
                k.lower,
                k.upper,
                free.capsules,
                free.obstacles,
            )
        else:
            self._without_x2 = self._static
        self._stream = RandomStream(self.options.seed, p.random_count)
        # solve() is a pure function of its inputs: it always uses the first numbers.
        self._solve_rand = RandomStream(self.options.seed, p.random_count).next().copy()
        self._out_q = np.empty(7)
        self._info = np.empty(layout.INFO_COUNT)
        self._history = np.empty(max(self.options.iterations + 1, 2))
        self._azimuth = math.nan
        self._counterfactual = _counterfactual(robot, self.obstacles, self.options)
        self._free_stream = RandomStream(self.options.seed, p.random_count)
        self._free_extras: dict[str, Any] = (
            {} if self._counterfactual is None else _NO_COUNTERFACTUAL
        )
        # Compile (or load from the cache) outside every clock.
        q_warm = np.array([0.3, 1.0, -0.5, 1.2, 0.4, -0.8, 0.2])
        self._run(robot.fk(q_warm), q_warm, self._solve_rand, True)
        self._run(robot.fk(q_warm), q_warm, self._solve_rand, False)

    @classmethod
    def not_applicable_reason(cls, robot: Robot) -> str | None:
        """IK-HAN applies only to the paper's SSRMS-type arm."""
        return not_ssrms_reason(robot)

    # ------------------------------------------------------------------ the compiled call
    def _run(self, target: pin.SE3, q_prev: np.ndarray, rand: np.ndarray, continuous: bool) -> None:
        H = self._problem.kinematics.to_frame0(target.homogeneous)
        solver.solve_pose(
            H, q_prev, self.mode, continuous, *self._static, rand, self._out_q, self._info,
            self._history,
        )  # fmt: skip

    def _result(self, q_prev: np.ndarray, azimuth_prev: float) -> StepResult:
        info = self._info.tolist()  # one conversion; the dict below takes Python floats
        pso = self.mode == layout.MODE_PSO
        history = self._history[: self.options.iterations + 1 if pso else 2].copy()
        evaluations = info[layout.I_EVALUATIONS]
        evaluations = int(evaluations) if math.isfinite(evaluations) else 0
        iterations = self.options.iterations if pso else evaluations
        if info[layout.I_RESULT] != layout.RESULT_FOUND:
            nan = math.nan
            extras_failed: dict[str, Any] = {
                "azimuth_rad": nan,
                "branch": -1,
                "branch_switch": False,
                "x2_active": False,
                "X1": nan,
                "X2": nan,
                "X3": nan,
                "X4": nan,
                "fitness": nan,
                "fitness_history": history,
                "grid_fallback": pso and info[layout.I_GRID_FALLBACK] == 1.0,
                "reconfigured": info[layout.I_RECONFIGURED] == 1.0,
                "held": False,
                "evaluations": evaluations,
                "reason": failure_reason(self._info, self._problem.constants),
                **self._free_extras,
            }
            return StepResult(
                q=q_prev.copy(), found=False, iterations=iterations, extras=extras_failed
            )
        branch = int(info[layout.I_BRANCH])
        extras: dict[str, Any] = {
            "azimuth_rad": azimuth_prev + info[layout.I_DELTA],
            "branch": branch,
            "branch_switch": branch != info[layout.I_BRANCH_PREV],
            "x2_active": info[layout.I_X2_ACTIVE] != 0.0,
            "X1": info[layout.I_X],
            "X2": info[layout.I_X + 1],
            "X3": info[layout.I_X + 2],
            "X4": info[layout.I_X + 3],
            "fitness": info[layout.I_FITNESS],
            "fitness_history": history,
            "grid_fallback": pso and info[layout.I_GRID_FALLBACK] != 0.0,
            "reconfigured": info[layout.I_RECONFIGURED] != 0.0,
            "held": info[layout.I_HELD] == 1.0,
            "evaluations": evaluations,
            **self._free_extras,
        }
        return StepResult(q=self._out_q.copy(), found=True, iterations=iterations, extras=extras)

    # ------------------------------------------------------------------ IKMethod hooks
    def _reset(self, q0: np.ndarray) -> None:
        k = self._problem.kinematics
        azimuth = float(
            solver.configuration_azimuth(q0, self._problem.constants, k.fixed, k.offsets)
        )
        self._azimuth = azimuth if math.isfinite(azimuth) else 0.0
        self._stream.reset()
        self._free_stream.reset()
        self._time_s = 0.0
        self._static = self._with_x2

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        self._time_s += dt  # the time of this waypoint since reset
        free_phase = self._time_s < self.options.x2_start_s - 1e-9
        self._static = self._without_x2 if free_phase else self._with_x2
        rand = self._stream.next() if self.mode == layout.MODE_PSO else self._solve_rand
        if self._counterfactual is not None:  # the same target, q_prev and random numbers
            free_rand = self._free_stream.next() if self.mode == layout.MODE_PSO else rand
            H = self._problem.kinematics.to_frame0(target.homogeneous)
            inside, distance = self._counterfactual.measure(H, q_prev, self.mode, free_rand)
            self._free_extras = {"x2_binding": inside, "x2_free_distance_m": distance}
            start = time.perf_counter()  # the step's time leaves the re-solve out
        self._run(target, q_prev, rand, True)
        result = self._result(q_prev, self._azimuth)
        if self._counterfactual is not None:
            result = replace(result, solve_time_s=time.perf_counter() - start)
        if result.found:
            self._azimuth = result.extras["azimuth_rad"]
        return result

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        self._run(target, q_seed, self._solve_rand, False)
        if self._counterfactual is not None:
            self._free_extras = _NO_COUNTERFACTUAL  # measured in tracking steps only
        azimuth = float(self._info[layout.I_PREV_AZIMUTH])
        return self._result(q_seed, azimuth if math.isfinite(azimuth) else 0.0)


@register
class IkHan(_IkHanBase):
    """IK-HAN: elbow-orientation closed form + PSO on the azimuth (the paper's method)."""

    name = "ik-han"
    description = (
        "IK-HAN (the paper): exact elbow-orientation closed form, PSO on the azimuth, "
        "tasks X1-X4, branch continuity"
    )
    Options = IkHanOptions
    mode = layout.MODE_PSO


@register
class IkHanGrid(_IkHanBase):
    """IK-HAN with a dense azimuth grid + golden section: the global optimum of the fitness."""

    name = "ik-han-grid"
    description = (
        "IK-HAN fitness on a dense azimuth grid refined by golden section "
        "(deterministic reference of the PSO)"
    )
    Options = IkHanGridOptions
    mode = layout.MODE_GRID


# ---------------------------------------------------------------------- batch entry point
@dataclass(frozen=True)
class BatchResult:
    """Solutions of :func:`solve_batch`, one row per pose.

    Attributes:
        q: (N, 7) configurations [rad] (the seed where not found).
        found: (N,) whether a solution was found.
        branch: (N,) branch 0..7 (-1 where not found).
        branch_switch: (N,) whether the branch differs from the seed's.
        delta_rad: (N,) azimuth from the seed's e_o projected on the circle [rad].
        fitness: (N,) fitness at the solution (nan where not found).
        tasks: (N, 4) X1..X4 at the solution.
        reasons: Why each pose failed (``""`` where found).
        solve_time_s: Wall time of the one compiled call for all poses [s].
    """

    q: np.ndarray
    found: np.ndarray
    branch: np.ndarray
    branch_switch: np.ndarray
    delta_rad: np.ndarray
    fitness: np.ndarray
    tasks: np.ndarray
    reasons: tuple[str, ...]
    solve_time_s: float


def solve_batch(
    robot: Robot,
    targets: Sequence[pin.SE3] | np.ndarray,
    q_seeds: np.ndarray,
    method: str = "ik-han-grid",
    obstacles: Iterable[SphereObstacle] = (),
    **options: Any,
) -> BatchResult:
    """Solve many independent poses in one compiled call (workspace maps, random poses).

    Each pose is one ``solve`` of the method from its seed: branch and azimuth reference come
    from the seed. The PSO of pose i uses row i of a ``(N, random_count)`` block drawn from
    ``numpy.random.default_rng(seed)``, so a batch is reproducible.

    Args:
        robot: The SSRMS-type robot.
        targets: N ``pinocchio.SE3`` or an (N, 4, 4) array of homogeneous poses.
        q_seeds: (N, 7) seeds, or one (7,) seed for every pose [rad].
        method: ``"ik-han-grid"`` or ``"ik-han"``.
        obstacles: Sphere obstacles.
        **options: Options of the method.

    Raises:
        InvalidInputError: an unknown method, bad shapes or non-finite poses (named by index).
    """
    check_robot(robot)
    classes = {"ik-han": IkHan, "ik-han-grid": IkHanGrid}
    if method not in classes:
        raise InvalidInputError(
            f"solve_batch: method must be one of {sorted(classes)}, got {method!r}"
        )
    cls = classes[method]
    opts = build_options(cls.Options, options, method)
    obstacle_tuple = tuple(obstacles)
    for ob in obstacle_tuple:
        if not isinstance(ob, SphereObstacle):
            raise InvalidInputError(f"{method}: obstacles must be SphereObstacle, got {ob!r}")
    if isinstance(targets, np.ndarray):
        Hs = np.ascontiguousarray(targets, dtype=float)
        if Hs.ndim != 3 or Hs.shape[1:] != (4, 4):
            raise InvalidInputError(f"targets must be (N, 4, 4), got shape {Hs.shape}")
        for i, H in enumerate(Hs):
            check_pose(pin.SE3(H), f"targets[{i}]")
    else:
        Hs = np.ascontiguousarray(
            [check_pose(t, f"targets[{i}]").homogeneous for i, t in enumerate(targets)],
            dtype=float,
        ).reshape(-1, 4, 4)
    n = Hs.shape[0]
    seeds = np.asarray(q_seeds, dtype=float)
    if seeds.shape == (7,):
        seeds = np.broadcast_to(seeds, (n, 7))
    if seeds.shape != (n, 7):
        raise InvalidInputError(f"q_seeds must be (7,) or ({n}, 7), got shape {seeds.shape}")
    if not np.all(np.isfinite(seeds)):
        bad = int(np.argwhere(~np.isfinite(seeds))[0, 0])
        raise InvalidInputError(f"q_seeds[{bad}] has a non-finite entry: {seeds[bad].tolist()}")
    seeds = np.array(seeds, dtype=float, order="C")  # writable: one compiled signature
    problem = _problem(robot, obstacle_tuple, opts)
    k = problem.kinematics
    Hs = np.ascontiguousarray([k.to_frame0(H) for H in Hs], dtype=float).reshape(-1, 4, 4)
    rands = np.random.default_rng(opts.seed).random((n, problem.random_count))
    out_q = np.empty((n, 7))
    info = np.empty((n, layout.INFO_COUNT))
    history = np.empty((n, max(opts.iterations + 1, 2)))
    start = time.perf_counter()
    solver.solve_poses(
        Hs, seeds, cls.mode, False, problem.constants, k.fixed, k.offsets, k.lower, k.upper,
        problem.capsules, problem.obstacles, rands, out_q, info, history,
    )  # fmt: skip
    elapsed = time.perf_counter() - start
    found = info[:, layout.I_RESULT] == layout.RESULT_FOUND
    branch = np.where(found, info[:, layout.I_BRANCH], -1).astype(int)
    reasons = tuple(
        "" if ok else failure_reason(row, problem.constants)
        for ok, row in zip(found, info, strict=True)
    )
    return BatchResult(
        q=out_q,
        found=found,
        branch=branch,
        branch_switch=found & (branch != info[:, layout.I_BRANCH_PREV]),
        delta_rad=info[:, layout.I_DELTA].copy(),
        fitness=info[:, layout.I_FITNESS].copy(),
        tasks=info[:, layout.I_X : layout.I_X + 4].copy(),
        reasons=reasons,
        solve_time_s=elapsed,
    )
