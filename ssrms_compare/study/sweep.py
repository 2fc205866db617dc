"""Sweeps: many runs of the runner over seeds and overrides, resumable, local or on Dask.

:func:`run_sweep` is the whole job::

    from ssrms_compare.study.sweep import run_sweep
    result = run_sweep("experiments/sweeps/quick/seeds.toml", "sweeps/seeds", workers=2)

1. :func:`plan_sweep` expands the spec (:mod:`ssrms_compare.study.sweep_spec`) into runs,
   one per point x seed, each with its validated config. A run's id is the SHA-256 of its
   resolved config (``config_to_dict``, canonical JSON), so it is the same on every rerun and
   on every machine; ``point`` is the same hash without the seed (the seeds of one point).
2. The runs whose ``DIR/points/<id>/`` is an intact run directory of the same config (every
   file read and checked, checksums included) are skipped; the others are submitted, one
   task per run (all its methods, one after the other, in the worker: :func:`run_point`).
3. **The client writes every result.** A worker runs the experiment into a temporary
   directory of its own machine and returns the files' contents; the client writes them into
   a staging directory beside ``DIR/points/<id>`` (every file atomically) and renames it
   into place (:func:`ssrms_compare.rundir.staging.staged`: only if the point's directory
   still holds what it held when the sweep started). Workers need no shared file system, a
   lost or killed worker leaves nothing half-written, and only one process writes in ``DIR``.
4. A run that raises is recorded (manifest ``failed``, with its reason) and the others go on;
   a worker that dies fails only the run it held (the local pool is rebuilt for the rest);
   an interrupted sweep (Ctrl-C, SIGTERM) loses only the runs in flight. After every
   finished run ``manifest.json`` is rewritten; at the end (or on an interrupt) ``sweep.csv``.

``sweep.csv`` is long: one row per run x method, the point's columns (``point``, ``base``,
``label``, every override key), then ``seed``, ``run``, ``method``, ``status`` (``done``,
``failed``, ``missing``), ``reason``, the columns of the run's ``summary.csv`` and the fitness
columns of :func:`ssrms_compare.study.sweep_stats.fitness_columns`.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import datetime
import hashlib
import json
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from ssrms_compare.errors import (
    ConfigError,
    InvalidInputError,
    SsrmsCompareError,
    WorkerDiedError,
)
from ssrms_compare.experiment.execute import SerialExecutor, execute_plan
from ssrms_compare.experiment.machine import git_commit, machine_info, package_versions
from ssrms_compare.experiment.parsing import parse_config
from ssrms_compare.experiment.plan import plan_experiment
from ssrms_compare.experiment.pool import LocalPool
from ssrms_compare.experiment.progress import Progress
from ssrms_compare.experiment.schema import config_to_dict
from ssrms_compare.rundir.atomic import format_cell, write_csv, write_json, write_text_atomic
from ssrms_compare.rundir.format import SOLVE_SUMMARY_COLUMNS, SUMMARY_COLUMNS
from ssrms_compare.rundir.read import read_csv, validate_run
from ssrms_compare.rundir.staging import Snapshot, foreign_entries, snapshot, staged
from ssrms_compare.study.sweep_executors import open_executor
from ssrms_compare.study.sweep_spec import (
    SweepSpec,
    expand_points,
    load_spec,
    resolve_point,
    too_many_runs,
)
from ssrms_compare.study.sweep_stats import fitness_columns

__all__ = [
    "MAX_RUNS_WITHOUT_YES",
    "SWEEP_FORMAT",
    "SweepPlan",
    "SweepResult",
    "SweepRun",
    "config_hash",
    "plan_sweep",
    "run_point",
    "run_sweep",
    "run_sweeps",
]

#: A plan of more runs than this needs ``yes=True`` (``--yes``).
MAX_RUNS_WITHOUT_YES = 200
#: ``format`` of a sweep's manifest.json.
SWEEP_FORMAT = 1
#: Characters of the hash in a run id.
_ID_LENGTH = 16


def _canonical(data: Any) -> str:
    """JSON with sorted keys, as written to (and read back from) manifest.json."""
    plain = json.loads(json.dumps(data, default=list))
    return json.dumps(plain, sort_keys=True, separators=(",", ":"), allow_nan=True)


def config_hash(config_dict: dict[str, Any]) -> str:
    """SHA-256 (hex) of a resolved config (``config_to_dict``, or a manifest's ``config``)."""
    return hashlib.sha256(_canonical(config_dict).encode()).hexdigest()


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: a point at a seed.

    Attributes:
        run_id: ``DIR/points/<run_id>``: the first characters of :attr:`config_hash`.
        config_hash: :func:`config_hash` of the resolved config.
        point_id: The hash of the resolved config without its seed.
        base: The base experiment's name as written in the spec.
        overrides: ``(key, value)`` of the point.
        label: The zip row's label.
        seed: The seed.
        data: The config's TOML dict (overrides, methods and seed applied).
        where: The base config file (named in errors and the run's manifest).
        stem: Its stem (the experiment's default name).
    """

    run_id: str
    config_hash: str
    point_id: str
    base: str
    overrides: tuple[tuple[str, Any], ...]
    label: str | None
    seed: int
    data: dict[str, Any]
    where: str
    stem: str


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: its spec and its runs (nothing run or written)."""

    spec: SweepSpec
    runs: tuple[SweepRun, ...]

    @property
    def n_points(self) -> int:
        """Points (override combinations x bases); each runs once per seed."""
        return len({run.point_id for run in self.runs})


@dataclass
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes:
        out_dir: The sweep directory.
        done: Runs run now.
        skipped: Runs already complete.
        failed: ``(run_id, reason)`` of the runs that raised.
        wall_time_s: Wall time of the sweep [s].
    """

    out_dir: Path
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)
    wall_time_s: float = 0.0


def plan_sweep(spec: SweepSpec | str | Path, max_runs: int | None = None) -> SweepPlan:
    """Expand a spec into its runs (a spec path is read with :func:`load_spec`).

    Args:
        spec: The spec or its path.
        max_runs: Refuse a spec of more runs, counted from its shape before it is expanded.

    Raises:
        ConfigError: a bad spec; two runs that resolve to the same config.
        InvalidInputError: more than ``max_runs`` runs.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec, max_runs)
    elif max_runs is not None and spec.n_runs > max_runs:
        raise too_many_runs(spec.path, spec.n_runs, len(spec.seeds), max_runs)
    runs: list[SweepRun] = []
    seen: dict[str, SweepRun] = {}
    for point in expand_points(spec):
        for seed in spec.seeds:
            data, config = resolve_point(point, spec.methods, seed)
            resolved = config_to_dict(config)
            full = config_hash(resolved)
            resolved.pop("seed")
            run = SweepRun(
                run_id=full[:_ID_LENGTH],
                config_hash=full,
                point_id=config_hash(resolved)[:12],
                base=point.base.name,
                overrides=point.overrides,
                label=point.label,
                seed=seed,
                data=data,
                where=str(point.base.path),
                stem=point.base.path.stem,
            )
            if run.run_id in seen:
                other = seen[run.run_id]
                raise ConfigError(
                    f"{spec.path}: two points resolve to the same config: "
                    f"{_describe(other)} and {_describe(run)}"
                )
            seen[run.run_id] = run
            runs.append(run)
    return SweepPlan(spec=spec, runs=tuple(runs))


def _describe(run: SweepRun) -> str:
    shown = ", ".join(f"{k} = {json.dumps(v)}" for k, v in run.overrides)
    return f"[base {run.base}{', ' + shown if shown else ''}, seed {run.seed}]"


# ---------------------------------------------------------------------- the task
def run_point(data: dict[str, Any], where: str, stem: str) -> dict[str, str]:
    """Run one point at one seed (every method, one after the other); the unit of work.

    Runs where it is called (a worker), into a temporary directory removed afterwards.

    Returns:
        ``{relative path: text}`` of every file of the run directory.
    """
    config = parse_config(data, where, stem)
    plan = plan_experiment(config)
    with tempfile.TemporaryDirectory(prefix="ssrms-sweep-") as tmp:
        out = execute_plan(plan, Path(tmp) / "run", executor=SerialExecutor())
        return {
            path.relative_to(out).as_posix(): path.read_text(encoding="utf-8")
            for path in sorted(out.rglob("*"))
            if path.is_file()
        }


# ---------------------------------------------------------------------- on disk
def _complete(run_dir: Path, full_hash: str) -> bool:
    """An intact run directory whose manifest holds the config of ``full_hash``.

    Intact: every file read and checked (:func:`ssrms_compare.rundir.read.validate_run`:
    every row every column, every number parses, one summary row per method, the step
    count, the manifest's types and checksums). Anything less is run again.
    """
    try:
        manifest = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(manifest, dict) or not isinstance(manifest.get("config"), dict):
        return False
    if config_hash(manifest["config"]) != full_hash:
        return False
    return validate_run(run_dir) is None


def _check_point_dir(path: Path) -> None:
    if path.is_dir() and foreign_entries(path):
        raise InvalidInputError(
            f"sweep point {str(path)!r} holds files a run did not write "
            f"({', '.join(foreign_entries(path)[:3])}); it is not replaced"
        )


def _publish(points_dir: Path, run_id: str, files: dict[str, str], expected: Snapshot) -> None:
    """Write a run's files into staging, then rename it to ``points/<run_id>``.

    Published only if ``points/<run_id>`` still holds ``expected`` (its state when the sweep
    started: :func:`ssrms_compare.rundir.staging.staged`).
    """
    with staged(
        points_dir / run_id, expected=expected, check=_check_point_dir, what="sweep point"
    ) as staging:
        for relative, text in files.items():
            path = Path(relative)
            if path.is_absolute() or ".." in path.parts:
                raise InvalidInputError(f"a worker returned a file outside its run: {relative!r}")
            write_text_atomic(staging / path, text)


def _check_out_dir(out_dir: Path) -> None:
    if not out_dir.exists():
        return
    if not out_dir.is_dir():
        raise InvalidInputError(f"output {str(out_dir)!r} exists and is not a directory")
    if not any(out_dir.iterdir()):
        return
    try:
        manifest = json.loads((out_dir / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        manifest = None
    if not (isinstance(manifest, dict) and manifest.get("kind") == "sweep"):
        raise InvalidInputError(
            f"output directory {str(out_dir)!r} exists and is not a sweep directory "
            f"(no manifest.json of a sweep); choose another --out"
        )


def _cell(value: Any) -> str:
    if isinstance(value, list | dict | tuple):
        return json.dumps(value)
    return format_cell(value)


def _write_sweep_csv(
    out_dir: Path, plan: SweepPlan, status: dict[str, str], reasons: dict[str, str]
) -> None:
    summaries = {
        run.run_id: read_csv(out_dir / "points" / run.run_id / "summary.csv")
        for run in plan.runs
        if status.get(run.run_id) == "done"
    }
    solve = any("success_rate" in row for rows in summaries.values() for row in rows)
    metric_columns = [c for c in SUMMARY_COLUMNS if c != "method"]
    metric_columns += list(SOLVE_SUMMARY_COLUMNS) if solve else []
    columns = ["point", "base", "label", *plan.spec.override_keys, "seed", "run", "method"]
    columns += ["status", "reason", *metric_columns, "fitness_mean", "fitness_gap"]
    rows: list[list[Any]] = []
    for run in plan.runs:
        head: list[Any] = [run.point_id, run.base, run.label]
        head += [_cell(v) for _, v in run.overrides] + [run.seed, run.run_id]
        if run.run_id in summaries:
            summary = summaries[run.run_id]
            fitness = fitness_columns(
                out_dir / "points" / run.run_id, [row["method"] for row in summary]
            )
            for cells in summary:
                extra = fitness[cells["method"]]
                rows.append(
                    [*head, cells["method"], "done", ""]
                    + [cells.get(c, "") for c in metric_columns]
                    + [extra["fitness_mean"], extra["fitness_gap"]]
                )
        else:
            state = status.get(run.run_id, "missing")
            for method in plan.spec.methods or ("",):
                row: list[Any] = [*head, method, state, reasons.get(run.run_id, "")]
                rows.append(row + [None] * (len(columns) - len(row)))
    write_csv(out_dir / "sweep.csv", columns, rows)


# ---------------------------------------------------------------------- the pool
#: A local pool that lost workers more often than this stops the sweep (finished runs kept).
MAX_POOL_REBUILDS = 3


def _reason(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".replace("\n", " ")


@dataclass(frozen=True)
class _Task:
    """A run in the queue of :func:`run_sweeps`.

    ``key`` is unique in the queue (two sweeps can hold a run of the same config, hence of the
    same id); ``sweep`` is the index of its sweep.
    """

    key: str
    sweep: int
    run: SweepRun


def _outcomes(
    pool: Executor, todo: list[_Task]
) -> Iterator[tuple[_Task, dict[str, str] | None, str]]:
    """Run ``todo`` on ``pool``; yields ``(task, files or None, failure reason)`` as they end.

    On a :class:`LocalPool` at most one run per worker is in flight. When a worker dies, only
    the run it held fails; the other runs in flight are run again on a rebuilt pool (a run in
    flight at two deaths fails). After :data:`MAX_POOL_REBUILDS` rebuilds, or when another
    executor's process pool breaks, :class:`WorkerDiedError` stops the sweep.
    """

    def submit(task: _Task) -> concurrent.futures.Future:
        run = task.run
        return pool.submit(run_point, run.data, run.where, run.stem)

    if isinstance(pool, SerialExecutor):
        for task in todo:
            future = submit(task)
            exc = future.exception()
            yield (task, None, _reason(exc)) if exc is not None else (task, future.result(), "")
        return
    if not isinstance(pool, LocalPool):
        futures = {submit(task): task for task in todo}
        for future in concurrent.futures.as_completed(futures):
            exc = future.exception()
            if isinstance(exc, BrokenProcessPool):
                raise WorkerDiedError(
                    "a worker process of the executor died while running "
                    f"{futures[future].run.run_id}; the sweep stopped (finished runs are kept: "
                    "run the same command again)"
                )
            task = futures[future]
            yield (task, None, _reason(exc)) if exc is not None else (task, future.result(), "")
        return
    queue = list(todo)
    running: dict[concurrent.futures.Future, _Task] = {}
    strikes: dict[str, int] = {}
    while queue or running:
        # A worker may die between two waits: the pool then refuses the next submit at once
        # (BrokenProcessPool from submit itself), handled like a broken future below.
        refused = False
        try:
            while queue and len(running) < pool.workers:
                task = queue[0]
                run = task.run
                future = pool.submit_tracked(task.key, run_point, run.data, run.where, run.stem)
                running[future] = queue.pop(0)
        except BrokenProcessPool:
            refused = True
        if refused:
            done, _ = concurrent.futures.wait(running, timeout=5.0)
        else:
            done, _ = concurrent.futures.wait(
                running, return_when=concurrent.futures.FIRST_COMPLETED
            )
        broken = [f for f in done if isinstance(f.exception(), BrokenProcessPool)]
        for future in done:
            if future in broken:
                continue
            task = running.pop(future)
            exc = future.exception()
            yield (task, None, _reason(exc)) if exc is not None else (task, future.result(), "")
        if not broken and not refused:
            continue
        # a worker died: every run still in flight is lost with the pool
        concurrent.futures.wait(running, timeout=5.0)
        lost = list(running.values())
        running.clear()
        culprits = pool.culprits([task.key for task in lost])
        again = []
        for task in lost:
            strikes[task.key] = strikes.get(task.key, 0) + 1
            if task.key in culprits or strikes[task.key] > 1:
                how = culprits.get(task.key, "died")
                yield task, None, f"WorkerDied: its worker process {how} while running it"
            else:
                again.append(task)
        queue[:0] = again
        if not queue:
            break
        if pool.rebuilds >= MAX_POOL_REBUILDS:
            raise WorkerDiedError(
                f"worker processes died {pool.rebuilds + 1} times; the sweep stopped with "
                f"{len(queue)} runs not done (finished runs are kept: run the same command "
                f"again to resume)"
            )
        pool.rebuild()


# ---------------------------------------------------------------------- the sweep
def run_sweep(
    spec: SweepSpec | str | Path,
    out_dir: str | Path,
    executor: str | Executor = "local",
    workers: int = 1,
    scheduler: str | None = None,
    yes: bool = False,
    progress: bool = False,
    progress_stream: TextIO | None = None,
) -> SweepResult:
    """Run (or resume) a sweep into ``out_dir``; see the module docstring.

    Args:
        spec: A :class:`SweepSpec` or the path of a spec.
        out_dir: The sweep directory (created; a previous sweep in it is resumed).
        executor: ``local`` (a process pool), ``dask``, or an open
            :class:`~concurrent.futures.Executor` (used as it is and left open: several sweeps
            can share one pool or cluster; ``workers`` is then only recorded).
        workers: Processes of the pool or of the Dask ``LocalCluster``.
        scheduler: Address of an existing Dask scheduler (``executor="dask"``).
        yes: Start a plan of more than :data:`MAX_RUNS_WITHOUT_YES` runs.
        progress: Show progress on stderr (a bar counting runs on a terminal, else a line
            per finished run).
        progress_stream: Where the bar goes (stderr by default).

    Raises:
        SsrmsCompareError: a bad spec, too many runs without ``yes``, a bad ``out_dir`` or
            executor; nothing is written then.
    """
    (result,) = run_sweeps(
        [(spec, out_dir)],
        executor,
        workers,
        scheduler,
        yes=yes,
        progress=progress,
        progress_stream=progress_stream,
    )
    return result


class _Sweep:
    """One sweep of :func:`run_sweeps`: its plan, what is done, and its manifest writer."""

    def __init__(self, plan: SweepPlan, out_dir: Path) -> None:
        self.plan = plan
        self.out_dir = out_dir
        self.points_dir = out_dir / "points"
        self.clock = time.perf_counter()
        self.started_utc = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        self.result = SweepResult(out_dir=out_dir)
        self.status: dict[str, str] = {}
        self.reasons: dict[str, str] = {}
        self.todo: list[SweepRun] = []
        self.before: dict[str, Snapshot] = {}
        self.header: dict[str, Any] = {}
        self.bar: Progress | None = None
        self.left = 0
        for run in plan.runs:
            if _complete(self.points_dir / run.run_id, run.config_hash):
                self.status[run.run_id] = "done"
                self.result.skipped.append(run.run_id)
            else:
                self.todo.append(run)
                self.before[run.run_id] = snapshot(self.points_dir / run.run_id)

    def start(self, record: dict[str, Any], progress: bool, stream: TextIO | None) -> None:
        """Write the ``running`` manifest (and open the progress bar)."""
        plan = self.plan
        self.points_dir.mkdir(parents=True, exist_ok=True)
        self.header = {
            "format": SWEEP_FORMAT,
            "kind": "sweep",
            "name": plan.spec.name,
            "description": plan.spec.description,
            "spec_path": plan.spec.path,
            "spec": plan.spec.raw,
            "bases": {base.name: str(base.path) for base in plan.spec.bases},
            "seeds": list(plan.spec.seeds),
            "n_points": plan.n_points,
            "n_runs": len(plan.runs),
            **record,
            "machine": machine_info(),
            "versions": package_versions(),
            "git_commit": git_commit(),
            "started_utc": self.started_utc,
        }
        self.left = len(self.todo)
        self.manifest("running")
        if progress and self.todo:
            self.bar = Progress(len(self.todo), f"sweep {plan.spec.name}", "runs", stream)

    def manifest(self, state: str) -> None:
        result = self.result
        result.wall_time_s = time.perf_counter() - self.clock
        write_json(
            self.out_dir / "manifest.json",
            {
                **self.header,
                "status": state,
                "wall_time_s": result.wall_time_s,
                "done": result.done,
                "skipped": result.skipped,
                "failed": [{"run": r, "reason": why} for r, why in result.failed],
                "runs": [
                    {
                        "run": run.run_id,
                        "point": run.point_id,
                        "base": run.base,
                        "label": run.label,
                        "overrides": dict(run.overrides),
                        "seed": run.seed,
                        "status": self.status.get(run.run_id, "missing"),
                    }
                    for run in self.plan.runs
                ],
            },
        )

    def record(self, run: SweepRun, files: dict[str, str] | None, reason: str) -> None:
        """Publish a finished run (or record its failure) and rewrite the manifest."""
        result, status, reasons = self.result, self.status, self.reasons
        if files is None:  # a failed run is recorded; the others go on
            result.failed.append((run.run_id, reason))
            status[run.run_id], reasons[run.run_id] = "failed", reason
        else:
            try:
                _publish(self.points_dir, run.run_id, files, self.before[run.run_id])
            except SsrmsCompareError as exc:  # its place changed: kept, not replaced
                result.failed.append((run.run_id, str(exc)))
                status[run.run_id], reasons[run.run_id] = "failed", str(exc)
            else:
                result.done.append(run.run_id)
                status[run.run_id] = "done"
        self.left -= 1
        if self.bar is not None:
            self.bar.finish(run.run_id, 1, failed=status[run.run_id] == "failed")
        self.manifest("running")

    def end(self, state: str | None = None) -> None:
        """Close the bar, write ``sweep.csv`` and the final manifest."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        _write_sweep_csv(self.out_dir, self.plan, self.status, self.reasons)
        self.manifest(state or ("complete" if not self.result.failed else "failed"))


def run_sweeps(
    sweeps: Sequence[tuple[SweepSpec | str | Path, str | Path]],
    executor: str | Executor = "local",
    workers: int = 1,
    scheduler: str | None = None,
    *,
    yes: bool = False,
    progress: bool = False,
    progress_stream: TextIO | None = None,
    on_end: Callable[[int, SweepResult], None] | None = None,
) -> list[SweepResult]:
    """Run (or resume) several sweeps on one queue; each as :func:`run_sweep` would.

    The runs of every sweep go into one queue, in the order of ``sweeps``: a worker that is
    done with the last runs of one sweep starts on the next sweep's while the other worker
    still runs, so no core waits at the end of each sweep. Every sweep is planned and its
    directory checked before anything runs or is written; each sweep's ``sweep.csv`` and
    final manifest are written as soon as its last run ends.

    Args:
        sweeps: ``(spec, out_dir)`` of every sweep (the directories must differ).
        executor: As for :func:`run_sweep`.
        workers: As for :func:`run_sweep`.
        scheduler: As for :func:`run_sweep`.
        yes: As for :func:`run_sweep` (the limit holds for each sweep).
        progress: As for :func:`run_sweep` (one bar or line series per sweep).
        progress_stream: As for :func:`run_sweep`.
        on_end: Called with ``(index in sweeps, result)`` when a sweep has ended.

    Returns:
        The result of every sweep, in the order of ``sweeps``.

    Raises:
        SsrmsCompareError: as :func:`run_sweep`; nothing is written then.
    """
    states: list[_Sweep] = []
    seen: set[Path] = set()
    for spec, out_dir in sweeps:
        plan = plan_sweep(spec, None if yes else MAX_RUNS_WITHOUT_YES)
        out = Path(out_dir)
        _check_out_dir(out)
        if out.resolve() in seen:
            raise InvalidInputError(f"run_sweeps: two sweeps write to {str(out)!r}")
        seen.add(out.resolve())
        states.append(_Sweep(plan, out))
    opened = (
        contextlib.nullcontext(
            (executor, {"executor": type(executor).__name__, "workers": workers})
        )
        if isinstance(executor, Executor)
        else open_executor(executor, workers, scheduler)
    )
    with opened as (pool, record):
        ended: set[int] = set()

        def end(index: int) -> None:
            ended.add(index)
            states[index].end()
            if on_end is not None:
                on_end(index, states[index].result)

        for state in states:
            state.start(record, progress, progress_stream)
        queue = [
            _Task(f"{index}/{run.run_id}", index, run)
            for index, state in enumerate(states)
            for run in state.todo
        ]
        try:
            for index, state in enumerate(states):
                if not state.todo:
                    end(index)
            for task, files, reason in _outcomes(pool, queue):
                state = states[task.sweep]
                state.record(task.run, files, reason)
                if state.left == 0:
                    end(task.sweep)
        except BaseException:
            if isinstance(pool, LocalPool):
                pool.terminate()  # stop the workers now, do not wait for their runs
            for index, state in enumerate(states):
                if index not in ended:
                    if state.bar is not None:
                        state.bar.close()
                        state.bar = None
                    _write_sweep_csv(state.out_dir, state.plan, state.status, state.reasons)
                    state.manifest("interrupted")
            raise
        for index in range(len(states)):
            if index not in ended:  # runs lost at a worker's death are yielded as failed
                end(index)
    return [state.result for state in states]
