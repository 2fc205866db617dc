"""The runner: every method on exactly the same work, measured by one function, saved to disk.

:func:`run_experiment` is the whole job::

    from ssrms_compare.experiment.runner import run_experiment
    run_dir = run_experiment("experiments/free_motion.toml", "runs/free_motion")

It runs in two phases:

1. :func:`plan_experiment` checks everything and writes nothing: the config, the methods
   (``methods = "all"`` skips - with a warning recorded in the manifest - a method that does
   not apply to the robot or whose optional backend is not installed; a method named
   explicitly must run, else it is an error), the start configuration, the waypoints and, for
   the paper cases, the reachability of every waypoint. Any problem is one
   :class:`~ssrms_compare.errors.SsrmsCompareError` line and no run directory.
2. :func:`execute_plan` runs one task per method on a :class:`concurrent.futures.Executor`
   (in this process, one method after the other, by default; a process pool with
   ``jobs > 1``; any other executor, e.g. a cluster's, through ``executor=``), then writes the
   run directory of ``docs/results_format.md``.

Every method gets the same waypoints (rebuilt from the same 4x4 matrices in every process),
``dt``, start configuration and obstacles. Per method: ``prepare(waypoints, q0)`` (untimed,
its return is recorded in the manifest), ``reset(q0)``, then ``step(target, dt)`` per waypoint
(track mode) or ``solve(target, q_seed)`` per pose (solve mode). The time of a step is the
method's own ``StepResult.solve_time_s``; the runner measures every configuration afterwards,
outside every clock, with :class:`ssrms_compare.experiment.metrics.StepMeter`.

The run directory is built in a hidden staging directory beside ``out_dir`` (every file
written atomically, ``summary.csv`` and ``manifest.json`` last) and renamed to ``out_dir`` at
the end: an interrupted or failed run leaves nothing half-written, and a previous run in
``out_dir`` is replaced only by a complete one. The same config and seed reproduce every
number except the times.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import datetime
import importlib
import math
import multiprocessing
import os
import shutil
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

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
from ssrms_compare.experiment.config import ExperimentConfig, config_to_dict, load_config
from ssrms_compare.experiment.machine import git_commit, machine_info, package_versions
from ssrms_compare.experiment.metrics import StepMeter, solve_success, summarize
from ssrms_compare.experiment.trajectories import (
    base_axis,
    random_configurations,
    sample_trajectory,
)
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.poses import orientation_error, pose_from_paper, pose_to_paper
from ssrms_compare.model.robot import Robot
from ssrms_compare.rundir.atomic import write_csv, write_json
from ssrms_compare.rundir.format import (
    FORMAT_VERSION,
    SOLVE_SUMMARY_COLUMNS,
    SUMMARY_COLUMNS,
    TRACE_COLUMNS,
    WAYPOINT_COLUMNS,
    steps_columns,
)
from ssrms_compare.rundir.read import is_run_directory

__all__ = [
    "ExperimentPlan",
    "MethodOutcome",
    "MethodTask",
    "ProgressBar",
    "SerialExecutor",
    "execute_plan",
    "load_robot",
    "plan_experiment",
    "run_experiment",
    "run_method",
]

#: FK(q0) and an explicit start pose must agree to this [m] and [rad].
START_POSE_TOLERANCE = 1e-6
#: Options the runner fills from ``[safety]`` and the run seed when a method has them and the
#: config does not set them: every method then avoids the same obstacles with the same margins.
SHARED_OPTIONS = ("collision_distance_m", "safety_margin_m", "seed")


# ---------------------------------------------------------------------- robots
_ROBOTS = threading.local()  # a Robot owns one pinocchio.Data: one per thread


def load_robot(name: str) -> Robot:
    """The robot of a config (``ssrms`` or ``panda``), built once per process and thread."""
    cache: dict[str, Robot] = getattr(_ROBOTS, "cache", None) or {}
    _ROBOTS.cache = cache
    if name not in cache:
        from ssrms_compare.model.robot import load_panda, load_ssrms

        loaders = {"ssrms": load_ssrms, "panda": load_panda}
        if name not in loaders:
            raise InvalidInputError(f"unknown robot {name!r}; known robots: ssrms, panda")
        cache[name] = loaders[name]()
    return cache[name]


def _ik_han(function: str, where: str, key: str) -> Callable[..., Any]:
    """A function of the IK-HAN module, or a clear error when IK-HAN is not installed."""
    try:
        module = importlib.import_module("ssrms_compare.methods.ik_han")
    except ModuleNotFoundError as exc:
        if exc.name != "ssrms_compare.methods.ik_han":
            raise
        module = None
    found = getattr(module, function, None)
    if found is None:
        raise ConfigError(
            f"{where}: key '{key}' needs IK-HAN's {function}() (ssrms_compare.methods.ik_han), "
            f"which is not available in this installation; give an explicit [start] q0"
            if key.startswith("start")
            else f"{where}: key '{key}' needs IK-HAN's {function}() "
            f"(ssrms_compare.methods.ik_han), which is not available; set it to false"
        )
    return found


# ---------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class MethodTask:
    """Everything one method's run needs; picklable, so it can go to another process.

    Attributes:
        robot: Robot name (rebuilt in the worker).
        method: Method name.
        options: Its options (as passed to ``make_method``).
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
    options: dict[str, Any]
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
        skipped: ``(method, reason)`` of the methods ``"all"`` skipped.
        warnings: Messages for the user and the manifest.
        start: How the start configuration was obtained (for the manifest).
        waypoint_poses: The targets as ``[x, y, z, qw, qx, qy, qz]``, shape (N, 7).
    """

    config: ExperimentConfig
    tasks: tuple[MethodTask, ...]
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
    assert pose is not None and start.q_ref is not None
    if not robot.is_ssrms:
        raise ConfigError(
            f"{where}: key 'start.q0' is needed for robot {robot.name!r} (the nearest-solution "
            f"start uses IK-HAN, which applies to the SSRMS arm only)"
        )
    nearest_configuration = _ik_han("nearest_configuration", where, "start.q_ref")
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


def _check_reachability(config: ExperimentConfig, robot: Robot, waypoints: Any) -> None:
    key = "experiment.check_reachability"
    unreachable_reason = _ik_han("unreachable_reason", config.where, key)
    for k, (t, target) in enumerate(zip(waypoints.times_s, waypoints.poses, strict=True)):
        reason = unreachable_reason(robot, target)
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
) -> tuple[list[tuple[str, dict[str, Any], dict[str, Any]]], list[tuple[str, str]]]:
    """``(name, options given to make_method, resolved options)`` per method, and the skipped."""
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
    chosen: list[tuple[str, dict[str, Any], dict[str, Any]]] = []
    skipped: list[tuple[str, str]] = []
    for name in names:
        label = key if key == "--methods" else f"{where}: key '{key}'"
        try:
            cls = get_method_class(name)
        except SsrmsCompareError as exc:
            raise type(exc)(f"{label}: {exc}") from None
        fields = {f.name for f in dataclasses.fields(cls.Options)}
        options = config.options_for(name)
        shared = {
            "collision_distance_m": config.safety.collision_distance_m,
            "safety_margin_m": config.safety.safety_margin_m,
            "seed": config.seed,
        }
        for option in SHARED_OPTIONS:
            if option in fields and option not in options:
                options[option] = shared[option]
        try:
            method = make_method(name, robot, obstacles=config.obstacles, **options)
        except (MethodNotApplicableError, SolverNotInstalledError) as exc:
            if explicit:
                raise type(exc)(f"{label}: {exc}") from None
            skipped.append((name, str(exc)))
            continue
        except SsrmsCompareError as exc:
            raise ConfigError(f"{where}: key 'options.{name}': {exc}") from None
        resolved = dataclasses.asdict(method.options)
        chosen.append((name, options, resolved))
    if not chosen:
        reasons = "; ".join(f"{name}: {reason}" for name, reason in skipped) or "none registered"
        raise ConfigError(f"{where}: no method can run on robot {robot.name!r} ({reasons})")
    return chosen, skipped


def plan_experiment(
    config: ExperimentConfig | str | Path,
    methods: Sequence[str] | None = None,
    seed: int | None = None,
) -> ExperimentPlan:
    """Validate an experiment completely and build its tasks; writes nothing.

    Args:
        config: An :class:`ExperimentConfig` or the path of a TOML config.
        methods: Run these methods instead of the config's (each must run).
        seed: Use this seed instead of the config's.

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
        config = config.replace(methods=tuple(methods))
    robot = load_robot(config.robot)
    chosen, skipped = _resolve_methods(config, robot, methods)
    warnings = [f"skipped method {name!r}: {reason}" for name, reason in skipped]

    if config.mode == "track":
        assert config.trajectory is not None
        q_start, start_pose, start_record = _resolve_start(config, robot)
        solve_tolerances = None
        axis = base_axis(robot)
        segments = [segment.build(axis) for segment in config.trajectory.segments]
        try:
            waypoints = sample_trajectory(segments, start_pose, config.trajectory.dt_s)
        except InvalidInputError as exc:
            raise ConfigError(f"{config.where}: key 'trajectory': {exc}") from None
        if config.check_reachability:
            _check_reachability(config, robot, waypoints)
        times = waypoints.times_s
        targets = waypoints.homogeneous()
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
        MethodTask(
            robot=config.robot,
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
        for name, options, _ in chosen
    )
    return ExperimentPlan(
        config=config,
        tasks=tasks,
        method_options={name: resolved for name, _, resolved in chosen},
        skipped=tuple(skipped),
        warnings=tuple(warnings),
        start=start_record,
        waypoint_poses=poses,
    )


# ---------------------------------------------------------------------- one method
@dataclass
class MethodOutcome:
    """What one method's run produced, measured.

    Attributes:
        method: Its name.
        qs: Configurations, shape (N, nq) [rad].
        found: The method's ``found`` per step.
        step_time_s: ``StepResult.solve_time_s`` per step [s].
        iterations: ``StepResult.iterations`` per step.
        measured: The columns of :meth:`ssrms_compare.experiment.metrics.StepMeter.measure`.
        extras: Scalar extras per key (``None`` where a step did not return the key).
        traces: ``(step, generation, best_fitness)`` rows from the ``fitness_history`` extra.
        prepare: What ``prepare`` returned.
        prepare_time_s: Wall time of ``prepare`` [s].
        run_time_s: Wall time of the step/solve loop [s].
        summary: The row of ``summary.csv``.
    """

    method: str
    qs: np.ndarray
    found: np.ndarray
    step_time_s: np.ndarray
    iterations: np.ndarray
    measured: dict[str, np.ndarray]
    extras: dict[str, list[Any]]
    traces: list[tuple[int, int, float]]
    prepare: dict[str, Any]
    prepare_time_s: float
    run_time_s: float
    summary: dict[str, Any] = field(default_factory=dict)


def _is_scalar(value: Any) -> bool:
    if isinstance(value, bool | int | float | np.bool_ | np.integer | np.floating):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "biuf"


def _scalar(value: Any) -> bool | int | float:
    if isinstance(value, np.ndarray):
        value = value.item()
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    return float(value)


ProgressCallback = Callable[[str, int], None]


def run_method(task: MethodTask, progress: ProgressCallback | None = None) -> MethodOutcome:
    """Run one method on its task and measure the result (the unit of work of an executor).

    Args:
        task: The task.
        progress: Called as ``progress(method, steps_done)`` now and then (same process only).
    """
    from ssrms_compare.methods import make_method

    robot = load_robot(task.robot)
    targets = [pin.SE3(np.array(T)) for T in task.targets]
    q_start = np.array(task.q_start, dtype=float)
    method = make_method(task.method, robot, obstacles=task.obstacles, **task.options)
    clock = time.perf_counter()
    prepared = method.prepare(targets, q_start.copy()) or {}
    prepare_time_s = time.perf_counter() - clock

    n = len(targets)
    qs = np.empty((n, robot.nq))
    found = np.zeros(n, dtype=bool)
    step_time_s = np.empty(n)
    iterations = np.zeros(n, dtype=int)
    extras: dict[str, list[Any]] = {}
    traces: list[tuple[int, int, float]] = []
    tracking = task.mode == "track"
    clock = time.perf_counter()
    if tracking:
        method.reset(q_start.copy())
    for k, target in enumerate(targets):
        try:
            result = method.step(target, task.dt_s) if tracking else method.solve(target, q_start)
        except SsrmsCompareError as exc:
            raise type(exc)(
                f"method {task.method!r} failed at step {k} (t = {task.times_s[k]:.6g}): {exc}"
            ) from exc
        except Exception as exc:
            exc.add_note(f"while running method {task.method!r} at step {k}")
            raise
        qs[k] = result.q
        found[k] = bool(result.found)
        step_time_s[k] = result.solve_time_s
        iterations[k] = int(result.iterations)
        for key, value in result.extras.items():
            if key == "fitness_history":
                history = np.asarray(value, dtype=float).reshape(-1)
                traces.extend((k, g, float(v)) for g, v in enumerate(history))
            elif _is_scalar(value):
                column = extras.setdefault(key, [None] * n)
                column[k] = _scalar(value)
        if progress is not None and (k % 16 == 15 or k == n - 1):
            progress(task.method, k + 1)
    run_time_s = time.perf_counter() - clock

    measured = StepMeter(robot, task.obstacles).measure(targets, qs, q_start, chained=tracking)
    outcome = MethodOutcome(
        method=task.method,
        qs=qs,
        found=found,
        step_time_s=step_time_s,
        iterations=iterations,
        measured=measured,
        extras=extras,
        traces=traces,
        prepare=dict(prepared),
        prepare_time_s=prepare_time_s,
        run_time_s=run_time_s,
    )
    columns = dict(measured)
    columns.update(found=found, step_time_s=step_time_s, iterations=iterations)
    for key, values in extras.items():
        columns[f"extra_{key}"] = np.array(
            [np.nan if v is None else float(v) for v in values], dtype=float
        )
    outcome.summary = summarize(task.method, columns, task.solve_tolerances)
    return outcome


# ---------------------------------------------------------------------- executors
class SerialExecutor(Executor):
    """An :class:`~concurrent.futures.Executor` that runs every task at once, in this process.

    The default of the runner: methods run one after the other, so their timings do not
    disturb each other.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:
            if not isinstance(exc, Exception):
                raise  # KeyboardInterrupt, SystemExit: stop now.
            future.set_exception(exc)
        return future


class ProgressBar:
    """A one-line progress bar on a stream (stderr), redrawn at most 10 times a second.

    Args:
        total: Total units of work (steps over every method).
        stream: Where to draw.
        label: Text before the bar.
    """

    def __init__(self, total: int, stream: TextIO | None = None, label: str = "") -> None:
        self.total = max(int(total), 1)
        self.stream = stream if stream is not None else sys.stderr
        self.label = label
        self.done = 0
        self._base: dict[str, int] = {}
        self._current: dict[str, int] = {}
        self._last_draw = 0.0
        self._started = time.monotonic()
        self._lock = threading.Lock()

    def method_progress(self, method: str, steps_done: int) -> None:
        """A method has done ``steps_done`` steps."""
        with self._lock:
            self._current[method] = steps_done
            self.done = sum(self._current.values())
            self._draw(method)

    def _draw(self, method: str, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_draw < 0.1:
            return
        self._last_draw = now
        fraction = min(self.done / self.total, 1.0)
        width = 30
        filled = round(fraction * width)
        elapsed = now - self._started
        line = (
            f"\r{self.label}[{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}% "
            f"{self.done}/{self.total} steps  {elapsed:6.1f} s  {method:<12}"
        )
        self.stream.write(line)
        self.stream.flush()

    def abort(self) -> None:
        """End the line without drawing (an error message follows)."""
        with self._lock:
            self.stream.write("\n")
            self.stream.flush()

    def close(self) -> None:
        """Draw the final state and end the line."""
        with self._lock:
            self._draw("done", force=True)
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------- writing
def _write_steps(path: Path, outcome: MethodOutcome, task: MethodTask, solve_tol) -> None:
    measured = outcome.measured
    extra_keys = list(outcome.extras)
    solve = task.mode == "solve"
    columns = steps_columns(outcome.qs.shape[1], extra_keys, solve=solve)
    times = task.times_s.tolist()
    qs = outcome.qs.tolist()
    pos_xyz = measured["pos_err_xyz_m"].tolist()
    pos = measured["pos_err_m"].tolist()
    rot = measured["rot_err_rad"].tolist()
    step_time = outcome.step_time_s.tolist()
    iterations = outcome.iterations.tolist()
    found = outcome.found.tolist()
    clearance = measured["min_clearance_m"].tolist()
    manipulability = measured["manipulability"].tolist()
    margin = measured["limit_margin_rad"].tolist()
    jump = measured["joint_jump_rad"].tolist()
    eo = measured["eo"].tolist()
    extras = [outcome.extras[key] for key in extra_keys]
    success = solve_success(measured, solve_tol).tolist() if solve else None

    def rows():
        for k in range(len(times)):
            row = [k, times[k], *qs[k], *pos_xyz[k], pos[k], rot[k], step_time[k]]
            row += [iterations[k], found[k], clearance[k], manipulability[k], margin[k], jump[k]]
            row += eo[k]
            if solve:
                row.append(success[k])
            row += [column[k] for column in extras]
            yield row

    write_csv(path, columns, rows())


def _write_traces(path: Path, outcome: MethodOutcome, task: MethodTask) -> None:
    times = task.times_s.tolist()
    write_csv(
        path,
        TRACE_COLUMNS,
        ((step, times[step], generation, best) for step, generation, best in outcome.traces),
    )


def _staging_dir(out_dir: Path) -> Path:
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    stamp = f"{os.getpid()}-{time.monotonic_ns()}"
    staging = out_dir.parent / f".{out_dir.name}.partial-{stamp}"
    staging.mkdir()
    return staging


def _check_out_dir(out_dir: Path) -> None:
    if out_dir.exists():
        if not out_dir.is_dir():
            raise InvalidInputError(f"output {str(out_dir)!r} exists and is not a directory")
        if any(out_dir.iterdir()) and not is_run_directory(out_dir):
            raise InvalidInputError(
                f"output directory {str(out_dir)!r} exists and is not a run directory "
                f"(no manifest.json or summary.csv); choose another --out"
            )


def _publish(staging: Path, out_dir: Path) -> None:
    """Rename the finished staging directory to ``out_dir`` (replacing a previous run)."""
    if out_dir.exists():
        old = out_dir.parent / f".{out_dir.name}.old-{os.getpid()}-{time.monotonic_ns()}"
        os.replace(out_dir, old)
        os.replace(staging, out_dir)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(staging, out_dir)


def execute_plan(
    plan: ExperimentPlan,
    out_dir: str | Path,
    jobs: int = 1,
    progress: bool = False,
    executor: Executor | None = None,
    progress_stream: TextIO | None = None,
) -> Path:
    """Run a plan and write its run directory.

    Args:
        plan: From :func:`plan_experiment`.
        out_dir: The run directory to write (replaced if it holds a previous run).
        jobs: Methods run at once in a process pool (1: one after the other, here).
        progress: Draw a progress bar on stderr.
        executor: Run the tasks on this executor instead (``jobs`` is then ignored).
        progress_stream: Where the progress bar goes (stderr by default).

    Returns:
        ``out_dir`` as a path.
    """
    out_dir = Path(out_dir)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"--jobs must be an integer >= 1, got {jobs!r}")
    _check_out_dir(out_dir)
    config = plan.config
    solve_tol = plan.tasks[0].solve_tolerances
    started_utc = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    wall_clock = time.perf_counter()

    own_executor = executor is None
    if executor is None:
        if jobs == 1:
            executor = SerialExecutor()
        else:
            executor = concurrent.futures.ProcessPoolExecutor(
                max_workers=min(jobs, len(plan.tasks)),
                mp_context=multiprocessing.get_context("spawn"),
            )
    serial = isinstance(executor, SerialExecutor)
    bar = (
        ProgressBar(plan.n_steps * len(plan.tasks), progress_stream, f"{config.name} ")
        if progress
        else None
    )
    callback = bar.method_progress if (bar is not None and serial) else None

    staging = _staging_dir(out_dir)
    try:
        write_csv(
            staging / "waypoints.csv",
            WAYPOINT_COLUMNS,
            (
                [k, t, *pose]
                for k, (t, pose) in enumerate(
                    zip(plan.tasks[0].times_s.tolist(), plan.waypoint_poses.tolist(), strict=True)
                )
            ),
        )
        completed: Iterable[tuple[Future, MethodTask]]
        if serial:  # one method after the other, each written as soon as it is done
            completed = ((executor.submit(run_method, task, callback), task) for task in plan.tasks)
        else:
            futures = {executor.submit(run_method, task): task for task in plan.tasks}
            completed = ((f, futures[f]) for f in concurrent.futures.as_completed(futures))
        outcomes: dict[str, MethodOutcome] = {}
        for future, task in completed:
            outcome = future.result()
            outcomes[task.method] = outcome
            _write_steps(staging / "steps" / f"{task.method}.csv", outcome, task, solve_tol)
            if outcome.traces:
                _write_traces(staging / "traces" / f"{task.method}.csv", outcome, task)
            if bar is not None and not serial:
                bar.method_progress(task.method, plan.n_steps)
        if bar is not None:
            bar.close()
        columns = list(SUMMARY_COLUMNS) + (list(SOLVE_SUMMARY_COLUMNS) if solve_tol else [])
        write_csv(
            staging / "summary.csv",
            columns,
            ([outcomes[name].summary.get(c) for c in columns] for name in plan.methods),
        )
        manifest = _manifest(plan, outcomes, jobs, executor, started_utc, wall_clock)
        write_json(staging / "manifest.json", manifest)
        _publish(staging, out_dir)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        if bar is not None:
            bar.abort()
        raise
    finally:
        if own_executor:
            executor.shutdown(wait=True, cancel_futures=True)
    return out_dir


def _manifest(
    plan: ExperimentPlan,
    outcomes: dict[str, MethodOutcome],
    jobs: int,
    executor: Executor,
    started_utc: str,
    wall_clock: float,
) -> dict[str, Any]:
    config = plan.config
    manifest: dict[str, Any] = {
        "format": FORMAT_VERSION,
        "experiment": config.name,
        "description": config.description,
        "mode": config.mode,
        "robot": config.robot,
        "config": config_to_dict(config),
        "config_path": config.path,
        "seed": config.seed,
        "methods": plan.methods,
        "method_options": plan.method_options,
        "skipped_methods": [{"method": name, "reason": reason} for name, reason in plan.skipped],
        "warnings": list(plan.warnings),
        "prepare": {
            name: {"result": outcomes[name].prepare, "time_s": outcomes[name].prepare_time_s}
            for name in plan.methods
        },
        "method_wall_time_s": {name: outcomes[name].run_time_s for name in plan.methods},
        "n_steps": plan.n_steps,
        "dt_s": plan.tasks[0].dt_s,
        "start": plan.start,
        "obstacles": [
            {"name": ob.name, "center_m": list(ob.center_m), "radius_m": ob.radius_m}
            for ob in config.obstacles
        ],
        "safety": {
            "collision_distance_m": config.safety.collision_distance_m,
            "safety_margin_m": config.safety.safety_margin_m,
        },
        "jobs": jobs,
        "executor": type(executor).__name__,
        "machine": machine_info(),
        "versions": package_versions(),
        "git_commit": git_commit(),
        "started_utc": started_utc,
    }
    if config.mode == "track":
        manifest["q0"] = plan.tasks[0].q_start.tolist()
    else:
        assert config.poses is not None
        manifest["q_seed"] = plan.tasks[0].q_start.tolist()
        manifest["solve_tolerances"] = {
            "position_m": config.poses.position_tolerance_m,
            "rotation_rad": config.poses.rotation_tolerance_rad,
        }
    manifest["wall_time_s"] = time.perf_counter() - wall_clock
    return manifest


def run_experiment(
    config: ExperimentConfig | str | Path,
    out_dir: str | Path,
    methods: Sequence[str] | None = None,
    seed: int | None = None,
    jobs: int = 1,
    progress: bool = False,
    executor: Executor | None = None,
) -> Path:
    """Run an experiment and write its run directory (``docs/results_format.md``).

    Args:
        config: An :class:`ExperimentConfig` or the path of a TOML config.
        out_dir: The run directory (replaced if it holds a previous run; an error if it holds
            anything else).
        methods: Run these methods instead of the config's; each must be able to run.
        seed: Use this seed instead of the config's.
        jobs: Methods run at once in a process pool (1: one after the other).
        progress: Draw a progress bar on stderr.
        executor: Run on this :class:`concurrent.futures.Executor` (``jobs`` is then ignored).

    Returns:
        The run directory.

    Raises:
        SsrmsCompareError: a config, method or start problem (nothing is written).
    """
    plan = plan_experiment(config, methods=methods, seed=seed)
    return execute_plan(plan, out_dir, jobs=jobs, progress=progress, executor=executor)
