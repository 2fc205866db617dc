"""Phase 2 of a run: every method on exactly the same work, measured by one function.

:func:`execute_plan` runs each :class:`~.plan.MethodJob` (:func:`run_method`: ``prepare``,
``reset``, then one ``step`` per waypoint or ``solve`` per pose, timed by the method's own
``solve_time_s`` and measured afterwards by :class:`~.metrics.StepMeter`) on an executor, then
writes the run directory (docs/results_format.md). :func:`run_experiment` is plan + execute.
"""

from __future__ import annotations

import concurrent.futures
import concurrent.futures.process
import contextlib
import datetime
import math
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, Future
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, SsrmsCompareError, WorkerDiedError
from ssrms_compare.experiment import record
from ssrms_compare.experiment.metrics import StepMeter, summarize
from ssrms_compare.experiment.plan import ExperimentPlan, MethodJob, load_robot, plan_experiment
from ssrms_compare.experiment.pool import LocalPool
from ssrms_compare.experiment.progress import Progress
from ssrms_compare.experiment.robot_table import RUN_URDF
from ssrms_compare.experiment.schema import ExperimentConfig
from ssrms_compare.rundir import files as write

__all__ = [
    "MethodOutcome",
    "SerialExecutor",
    "execute_plan",
    "run_experiment",
    "run_method",
]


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
        traces: Per key of the method's ``TRACE_EXTRAS``: ``(step, index, value)`` rows, the
            per-step arrays of that extra in long format (``fitness_history``: generation and
            best fitness).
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
    traces: dict[str, list[tuple[int, int, float]]]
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


def run_method(task: MethodJob, progress: ProgressCallback | None = None) -> MethodOutcome:
    """Run one method on its task and measure the result (the unit of work of an executor).

    Args:
        task: The task.
        progress: Called as ``progress(method, steps_done)`` now and then (same process only).
    """
    from ssrms_compare.methods import make_method

    robot = load_robot(task.robot)
    targets = [pin.SE3(np.array(T)) for T in task.targets]
    q_start = np.array(task.q_start, dtype=float)
    method = make_method(task.method, robot, obstacles=task.obstacles, options=task.options)
    trace_keys = type(method).TRACE_EXTRAS
    clock = time.perf_counter()
    prepared = method.prepare(targets, q_start.copy()) or {}
    prepare_time_s = time.perf_counter() - clock

    n = len(targets)
    qs = np.empty((n, robot.nq))
    found = np.zeros(n, dtype=bool)
    step_time_s = np.empty(n)
    iterations = np.zeros(n, dtype=int)
    extras: dict[str, list[Any]] = {}
    traces: dict[str, list[tuple[int, int, float]]] = {key: [] for key in trace_keys}
    tracking = task.mode == "track"
    dt_s = task.dt_s if task.dt_s is not None else math.nan  # set in track mode
    clock = time.perf_counter()
    if tracking:
        method.reset(q_start.copy())
    for k, target in enumerate(targets):
        try:
            result = method.step(target, dt_s) if tracking else method.solve(target, q_start)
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
            if key in traces:
                history = np.asarray(value, dtype=float).reshape(-1)
                traces[key].extend((k, g, float(v)) for g, v in enumerate(history))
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
        """Run ``fn(*args, **kwargs)`` now; its result or exception is in the future."""
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:
            if not isinstance(exc, Exception):
                raise  # KeyboardInterrupt, SystemExit: stop now.
            future.set_exception(exc)
        return future


def execute_plan(
    plan: ExperimentPlan,
    out_dir: str | Path,
    jobs: int = 1,
    progress: bool = False,
    executor: Executor | None = None,
    progress_stream: TextIO | None = None,
    overwrite: bool = True,
) -> Path:
    """Run a plan and write its run directory.

    The run directory is built in a hidden staging directory beside ``out_dir`` and renamed to
    ``out_dir`` at the end (:func:`ssrms_compare.rundir.files.staged`): an interrupted or
    failed run leaves nothing half-written, and a previous run in ``out_dir`` is replaced only
    by a complete one.

    Args:
        plan: From :func:`~ssrms_compare.experiment.plan.plan_experiment`.
        out_dir: The run directory to write (replaced if it holds a previous run and
            ``overwrite``).
        jobs: Methods run at once in a process pool (1: one after the other, here).
        progress: Show progress on stderr (a bar on a terminal, else a line per method).
        executor: Run the tasks on this executor instead (``jobs`` is then ignored).
        progress_stream: Where the progress goes (stderr by default).
        overwrite: Whether a previous run in ``out_dir`` may be replaced (the ``run``
            command's ``--overwrite``; files no run writes are never deleted:
            :mod:`ssrms_compare.rundir.staging`).

    Returns:
        ``out_dir`` as a path.
    """
    out_dir = Path(out_dir)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"--jobs must be an integer >= 1, got {jobs!r}")
    before = write.snapshot(out_dir)  # published only if out_dir still holds this
    write.check_out_dir(out_dir, overwrite)
    config = plan.config
    solve_tol = plan.tasks[0].solve_tolerances
    started_utc = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    wall_clock = time.perf_counter()

    own_executor = executor is None
    if executor is None:
        # jobs > 1: a LocalPool, started by spawn (the reason is in experiment/pool.py)
        executor = SerialExecutor() if jobs == 1 else LocalPool(min(jobs, len(plan.tasks)))
        if isinstance(executor, LocalPool):  # an empty numba cache: compile on every worker
            from ssrms_compare.experiment.warmup import precompile

            with contextlib.suppress(BrokenProcessPool):  # the run below reports a dead worker
                precompile(executor.submit, executor.workers, when_cold=True)
    serial = isinstance(executor, SerialExecutor)
    bar = (
        Progress(plan.n_steps * len(plan.tasks), config.name, "steps", progress_stream)
        if progress
        else None
    )
    callback = bar.item_at if (bar is not None and serial) else None

    try:
        with write.staged(
            out_dir, expected=before, check=lambda path: write.check_out_dir(path, overwrite)
        ) as staging:
            write.write_waypoints(staging, plan.tasks[0].times_s, plan.waypoint_poses)
            if config.robot_table is not None:  # the run keeps its arm (docs/own_arm.md)
                (staging / RUN_URDF).write_text(config.robot_table.urdf(), encoding="utf-8")
            completed: Iterable[tuple[Future, MethodJob]]
            if serial:  # one method after the other, each written as soon as it is done
                completed = (
                    (executor.submit(run_method, task, callback), task) for task in plan.tasks
                )
            else:
                try:
                    futures = {executor.submit(run_method, task): task for task in plan.tasks}
                except concurrent.futures.process.BrokenProcessPool:  # broken before we came
                    raise WorkerDiedError(
                        "a worker process of the pool died before this run's methods were "
                        "queued (killed, or out of memory); nothing was written"
                    ) from None
                completed = ((f, futures[f]) for f in concurrent.futures.as_completed(futures))
            outcomes: dict[str, MethodOutcome] = {}
            for future, task in completed:
                try:
                    outcome = future.result()
                except concurrent.futures.process.BrokenProcessPool:
                    raise WorkerDiedError(
                        f"a worker process died while running method {task.method!r} "
                        f"(killed, or out of memory); nothing was written"
                    ) from None
                outcomes[task.method] = outcome
                steps = staging / "steps" / f"{task.method}.csv"
                write.write_steps(steps, *record.steps_table(outcome, task, solve_tol))
                write.write_traces(staging / "traces", task.method, outcome.traces, task.times_s)
                if bar is not None:
                    bar.finish(task.method, plan.n_steps)
            if bar is not None:
                bar.close()
            write.write_summary(
                staging, [outcomes[name].summary for name in plan.methods], solve_tol is not None
            )
            manifest = record.build_manifest(
                plan, outcomes, jobs, executor, started_utc, wall_clock
            )
            write.write_manifest(staging, manifest)
    except BaseException:
        if bar is not None:
            bar.abort()
        if own_executor and isinstance(executor, LocalPool):
            executor.terminate()  # an interrupt or a failure: stop the workers now
        raise
    finally:
        if own_executor:
            executor.shutdown(wait=True, cancel_futures=True)
    return out_dir


def run_experiment(
    config: ExperimentConfig | str | Path,
    out_dir: str | Path,
    methods: Sequence[str] | None = None,
    seed: int | None = None,
    jobs: int = 1,
    progress: bool = False,
    executor: Executor | None = None,
    overwrite: bool = True,
    exclude: Sequence[str] = (),
) -> Path:
    """Run an experiment and write its run directory (``docs/results_format.md``).

    Args:
        config: An :class:`ExperimentConfig` or the path of a TOML config.
        out_dir: The run directory (replaced if it holds a previous run and ``overwrite``; an
            error if it holds anything else).
        methods: Run these methods instead of the config's; each must be able to run.
        seed: Use this seed instead of the config's.
        jobs: Methods run at once in a process pool (1: one after the other).
        progress: Show progress on stderr (a bar on a terminal, else a line per method).
        executor: Run on this :class:`concurrent.futures.Executor` (``jobs`` is then ignored).
        overwrite: Whether a previous run in ``out_dir`` may be replaced (files no run
            writes are never deleted).
        exclude: Leave these methods out of the config's list (see :func:`plan_experiment`).

    Returns:
        The run directory.

    Raises:
        SsrmsCompareError: a config, method or start problem (nothing is written).
    """
    plan = plan_experiment(config, methods=methods, seed=seed, exclude=exclude)
    return execute_plan(
        plan, out_dir, jobs=jobs, progress=progress, executor=executor, overwrite=overwrite
    )
