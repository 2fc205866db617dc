"""Phase 1 of a run: check everything, build one task per method, write nothing.

:func:`plan_experiment` validates the config, the methods (``methods = "all"`` skips - with a
warning recorded in the manifest - a method that does not apply to the robot or whose optional
backend is not installed; a method named explicitly must run, else it is an error), the start
configuration, the size of the run (:mod:`~.sizes`), the waypoints and the reachability of
every waypoint (:mod:`~.reach`; on unless ``check_reachability = false``). Any
problem is one :class:`~ssrms_compare.errors.SsrmsCompareError` line and no run directory.

The start configuration and the reachability check ask the SSRMS geometry
(:mod:`ssrms_compare.ik_han.queries`), never a method's internals. Phase 2 is
:func:`ssrms_compare.experiment.execute.execute_plan`.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import (
    ConfigError,
    InvalidInputError,
    MethodNotApplicableError,
    SolverNotInstalledError,
    SsrmsCompareError,
    UnreachableTargetError,
)
from ssrms_compare.experiment.parsing import load_config
from ssrms_compare.experiment.robot_table import URDF_PREFIX, load_urdf_robot, robot_key
from ssrms_compare.experiment.schema import SHARED_OPTIONS, ExperimentConfig
from ssrms_compare.experiment.sizes import check_size, size_warning
from ssrms_compare.experiment.start_checks import start_warnings
from ssrms_compare.experiment.trajectories import (
    Waypoints,
    base_axis,
    random_configurations,
    sample_trajectory,
)
from ssrms_compare.ik_han.queries import nearest_configuration
from ssrms_compare.ik_han.reach import unreachable_waypoint
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.poses import orientation_error, pose_from_paper, pose_to_paper
from ssrms_compare.model.robot import Robot, load_robot_named

__all__ = [
    "SHARED_OPTIONS",
    "START_POSE_TOLERANCE",
    "ExperimentPlan",
    "MethodJob",
    "load_robot",
    "plan_experiment",
]

#: FK(q0) and an explicit start pose must agree to this [m] and [rad].
START_POSE_TOLERANCE = 1e-6


# ---------------------------------------------------------------------- robots
_ROBOTS = threading.local()  # a Robot owns one pinocchio.Data: one per thread


def load_robot(name: str) -> Robot:
    """The robot of a config (``ssrms`` or ``panda``), built once per process and thread."""
    cache: dict[str, Robot] = getattr(_ROBOTS, "cache", None) or {}
    _ROBOTS.cache = cache
    if name not in cache and name.startswith(URDF_PREFIX):  # a [robot] table's arm
        cache[name] = load_urdf_robot(name)
    if name not in cache:
        cache[name] = load_robot_named(name)
    return cache[name]


# ---------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class MethodJob:
    """Everything one method's run needs; picklable, so it can go to another process.

    Attributes:
        robot: Robot name (rebuilt in the worker).
        method: Method name.
        options: Its ``Options`` dataclass, built once from the config (``make_method``'s
            ``options=``).
        obstacles: The obstacles.
        mode: ``track`` or ``solve``.
        times_s: Time (track) or pose index (solve) of every target, shape (N,).
        targets: The desired tool poses as 4x4 matrices, shape (N, 4, 4).
        q_start: q0 (track) or the seed of every solve (solve) [rad].
        dt_s: Time step [s] (track mode).
        solve_tolerances: ``(position [m], rotation [rad])`` of a success (solve mode).
    """

    robot: str
    method: str
    options: Any
    obstacles: tuple[SphereObstacle, ...]
    mode: str
    times_s: np.ndarray
    targets: np.ndarray
    q_start: np.ndarray
    dt_s: float | None
    solve_tolerances: tuple[float, float] | None = None


@dataclass(frozen=True)
class ExperimentPlan:
    """A validated experiment, ready to run (nothing written yet).

    Attributes:
        config: The config (seed and methods overrides applied).
        tasks: One task per method, in run order.
        method_options: Resolved options of every method (``dataclasses.asdict``).
        skipped: ``(method, reason)`` of the methods ``"all"`` skipped, and of those the
            caller left out with a reason (``exclude``).
        warnings: Messages for the user and the manifest.
        start: How the start configuration was obtained (for the manifest).
        waypoint_poses: The targets as ``[x, y, z, qw, qx, qy, qz]``, shape (N, 7).
    """

    config: ExperimentConfig
    tasks: tuple[MethodJob, ...]
    method_options: dict[str, dict[str, Any]]
    skipped: tuple[tuple[str, str], ...]
    warnings: tuple[str, ...]
    start: dict[str, Any]
    waypoint_poses: np.ndarray

    @property
    def methods(self) -> list[str]:
        """Method names in run order."""
        return [task.method for task in self.tasks]

    @property
    def n_steps(self) -> int:
        """Waypoints (or poses) per method."""
        return len(self.waypoint_poses)


def _resolve_start(config: ExperimentConfig, robot: Robot) -> tuple[np.ndarray, pin.SE3, dict]:
    """q0, the start pose and a record of how q0 was obtained."""
    start = config.start
    assert start is not None
    where = config.where
    pose = None if start.pose is None else pose_from_paper(start.pose, "start.pose", True)
    if start.q0 is not None:
        q0 = np.array(start.q0)
        if not robot.within_limits(q0):
            raise ConfigError(
                f"{where}: key 'start.q0' is outside the joint limits of {robot.name!r}: "
                f"{q0.tolist()}"
            )
        reached = robot.fk(q0)
        if pose is not None:
            gap_m = float(np.linalg.norm(reached.translation - pose.translation))
            gap_rad = orientation_error(pose, reached)
            if gap_m > START_POSE_TOLERANCE or gap_rad > START_POSE_TOLERANCE:
                raise ConfigError(
                    f"{where}: key 'start.q0' does not reach start.pose: FK(q0) is "
                    f"{gap_m:.3g} m and {gap_rad:.3g} rad away (tolerance "
                    f"{START_POSE_TOLERANCE:g}); q0 = {q0.tolist()}"
                )
        record = {"source": "start.q0", "q0": q0.tolist()}
        return q0, (pose if pose is not None else reached), record
    assert pose is not None and start.pose is not None and start.q_ref is not None
    if not robot.is_ssrms:
        raise ConfigError(
            f"{where}: key 'start.q0' is needed for robot {robot.name!r} (the nearest-solution "
            f"start uses IK-HAN, which applies to the SSRMS arm only)"
        )
    try:
        nearest = np.asarray(nearest_configuration(robot, pose, np.array(start.q_ref)), float)
    except UnreachableTargetError as exc:
        raise ConfigError(
            f"{where}: key 'start.pose' is unreachable: {exc}; pose {list(start.pose)}"
        ) from None
    q0 = nearest.copy()
    if start.wrap_to_pi:
        wrapped = np.remainder(nearest + math.pi, 2.0 * math.pi) - math.pi
        q0 = np.where((wrapped >= robot.lower_rad) & (wrapped <= robot.upper_rad), wrapped, nearest)
    record = {
        "source": "nearest_configuration(start.pose, start.q_ref)",
        "q_ref": list(start.q_ref),
        "nearest": nearest.tolist(),
        "wrap_to_pi": start.wrap_to_pi,
        "q0": q0.tolist(),
    }
    return q0, pose, record


def _segment_key(index: int) -> str:
    return f"trajectory.segments[{index}]"


def _check_reachability(config: ExperimentConfig, robot: Robot, waypoints: Waypoints) -> None:
    for k, (t, target) in enumerate(zip(waypoints.times_s, waypoints.poses, strict=True)):
        reason = unreachable_waypoint(robot, target)
        if reason is not None:
            segment = int(waypoints.segment_index[k])
            raise ConfigError(
                f"{config.where}: key '{_segment_key(segment)}': waypoint {k} at t = {t:.6g} s "
                f"is unreachable ({reason}); pose {np.round(pose_to_paper(target), 6).tolist()}"
            )


def _resolve_methods(
    config: ExperimentConfig,
    robot: Robot,
    override: Sequence[str] | None,
    exclude: tuple[str, ...] = (),
) -> tuple[list[tuple[str, Any]], list[tuple[str, str]]]:
    """``(name, options)`` per method (its ``Options`` dataclass), and the skipped."""
    from ssrms_compare.methods import get_method_class, make_method, method_names

    where = config.where
    explicit = override is not None or config.methods != "all"
    if override is not None:
        names = list(override)
        if not names:
            raise InvalidInputError("--methods: give at least one method name")
        if len(set(names)) != len(names):
            raise InvalidInputError(f"--methods lists a method twice: {names}")
        key = "--methods"
    elif config.methods == "all":
        names = method_names()
        key = "experiment.methods"
    else:
        names = list(config.methods)
        key = "experiment.methods"
    chosen: list[tuple[str, Any]] = []
    skipped: list[tuple[str, str]] = []
    for name in (n for n in names if n not in exclude):  # (the left out: recorded by the caller)
        label = key if key == "--methods" else f"{where}: key '{key}'"
        try:
            cls = get_method_class(name)
        except SsrmsCompareError as exc:
            raise type(exc)(f"{label}: {exc}") from None
        try:
            options = config.options_for(cls.name)
            make_method(name, robot, obstacles=config.obstacles, options=options)
        except (MethodNotApplicableError, SolverNotInstalledError) as exc:
            if explicit:
                raise type(exc)(f"{label}: {exc}") from None
            skipped.append((name, str(exc)))
            continue
        except SsrmsCompareError as exc:
            raise ConfigError(f"{where}: key 'options.{name}': {exc}") from None
        chosen.append((name, options))
    if not chosen:
        reasons = "; ".join(f"{name}: {reason}" for name, reason in skipped) or "none registered"
        raise ConfigError(f"{where}: no method can run on robot {robot.name!r} ({reasons})")
    return chosen, skipped


def plan_experiment(
    config: ExperimentConfig | str | Path,
    methods: Sequence[str] | None = None,
    seed: int | None = None,
    exclude: Sequence[str] | Mapping[str, str] = (),
) -> ExperimentPlan:
    """Validate an experiment completely and build its tasks; writes nothing.

    Args:
        config: An :class:`ExperimentConfig` or the path of a TOML config.
        methods: Run these methods instead of the config's (each must run).
        seed: Use this seed instead of the config's.
        exclude: Leave these methods out of the config's list (``reproduce`` leaves the
            slowest references out of its longest cases); a name the list lacks is ignored.
            A mapping gives the reason of each, which the plan's ``skipped`` (and so the
            run's manifest and report) records for the methods the list had.

    Raises:
        SsrmsCompareError: any problem, one line naming file, key and value.
    """
    if not isinstance(config, ExperimentConfig):
        config = load_config(config)
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InvalidInputError(f"--seed must be an integer >= 0, got {seed!r}")
        config = config.replace(seed=seed)
    if methods is not None:
        if isinstance(methods, str) or not all(isinstance(m, str) for m in methods):
            raise InvalidInputError(
                f"methods must be a list of method names, got {methods!r}"
                + (f" (a string: write [{methods!r}])" if isinstance(methods, str) else "")
            )
        config = config.replace(methods=tuple(methods))
    robot = load_robot(robot_key(config.robot, config.robot_table))
    chosen, skipped = _resolve_methods(config, robot, methods, tuple(exclude))
    warnings = [f"skipped method {name!r}: {reason}" for name, reason in skipped]
    if isinstance(exclude, Mapping):  # left out on purpose: recorded, not warned about
        from ssrms_compare.methods import get_method_class, method_names

        listed = methods if methods is not None else config.methods
        for name in method_names() if listed == "all" else listed:
            if name not in exclude:
                continue
            cls = get_method_class(name)  # a method that does not apply says that instead
            reason = cls.not_applicable_reason(robot) or str(exclude[name])
            skipped.append((name, reason))
    if config.mode == "track":
        assert config.trajectory is not None
        n_waypoints, size_key = config.trajectory.n_steps, "trajectory.dt_s"
    else:
        assert config.poses is not None
        n_waypoints, size_key = config.poses.count, "poses.count"
    check_size(n_waypoints, len(chosen), config.where, size_key)
    large = size_warning(n_waypoints, len(chosen))
    if large is not None:
        warnings.append(large)

    if config.mode == "track":
        assert config.trajectory is not None
        q_start, start_pose, start_record = _resolve_start(config, robot)
        solve_tolerances = None
        axis = base_axis(robot)
        segments = [segment.build(axis) for segment in config.trajectory.segments]
        try:
            waypoints = sample_trajectory(segments, start_pose, config.trajectory.dt_s)
        except (InvalidInputError, ArithmeticError, ValueError) as exc:
            raise ConfigError(f"{config.where}: key 'trajectory': {exc}") from None
        if config.check_reachability:
            _check_reachability(config, robot, waypoints)
        times = waypoints.times_s
        targets = waypoints.homogeneous()
        warnings += start_warnings(  # q0 in an obstacle, a first waypoint out of speed
            robot,
            q_start,
            robot.fk(q_start),
            waypoints.poses[0],
            float(times[0]),
            config.obstacles,
        )
        dt_s: float | None = config.trajectory.dt_s
    else:
        assert config.poses is not None
        q_start = np.array(config.poses.q_seed)
        if not robot.within_limits(q_start):
            raise ConfigError(
                f"{config.where}: key 'poses.q_seed' is outside the joint limits: "
                f"{q_start.tolist()}"
            )
        rng = np.random.default_rng(config.seed)
        configurations = random_configurations(
            robot, config.poses.count, rng, config.poses.margin_rad
        )
        targets = np.array([robot.fk(q).homogeneous for q in configurations])
        times = np.arange(len(targets), dtype=float)
        dt_s = None
        start_record = {"source": "poses.q_seed", "q_seed": q_start.tolist()}
        solve_tolerances = (config.poses.position_tolerance_m, config.poses.rotation_tolerance_rad)

    poses = np.array([pose_to_paper(pin.SE3(T)) for T in targets])
    if config.mode == "track":
        # Keep the quaternions of consecutive waypoints in one hemisphere, starting from the
        # sign of the start pose as written (the paper's eta0 = 0 makes the eta0 >= 0 rule of
        # pose_to_paper ambiguous: rows would flip sign at rounding noise).
        previous = (
            np.array(config.start.pose[3:])
            if config.start is not None and config.start.pose is not None
            else pose_to_paper(start_pose)[3:]
        )
        for row in poses:
            if float(row[3:] @ previous) < 0.0:
                row[3:] *= -1.0
            previous = row[3:]
    poses += 0.0  # no negative zeros in waypoints.csv
    tasks = tuple(
        MethodJob(
            robot=robot_key(config.robot, config.robot_table),
            method=name,
            options=options,
            obstacles=config.obstacles,
            mode=config.mode,
            times_s=times,
            targets=targets,
            q_start=q_start,
            dt_s=dt_s,
            solve_tolerances=None if config.mode == "track" else solve_tolerances,
        )
        for name, options in chosen
    )
    return ExperimentPlan(
        config=config,
        tasks=tasks,
        method_options={name: dataclasses.asdict(options) for name, options in chosen},
        skipped=tuple(skipped),
        warnings=tuple(warnings),
        start=start_record,
        waypoint_poses=poses,
    )
