"""Writing a run directory: staged, every file atomic, published only when complete.

The layout and the columns are those of ``docs/results_format.md``. :func:`staged` (from
:mod:`ssrms_compare.rundir.staging`, which has the rules) builds the directory in a hidden
staging directory beside ``out_dir`` (``summary.csv`` and ``manifest.json`` are written last)
and renames it to ``out_dir`` at the end: an interrupted or failed run leaves nothing
half-written, and a previous run in ``out_dir`` is replaced only by a complete one. The files
themselves are written by
:func:`ssrms_compare.rundir.atomic.write_csv` and ``write_json`` (temporary file, then
``os.replace``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ssrms_compare.rundir.atomic import write_csv, write_json
from ssrms_compare.rundir.format import (
    FORMAT_VERSION,
    SOLVE_SUMMARY_COLUMNS,
    SUMMARY_COLUMNS,
    TRACE_COLUMNS,
    WAYPOINT_COLUMNS,
    steps_columns,
)
from ssrms_compare.rundir.staging import check_out_dir, staged

if TYPE_CHECKING:
    from ssrms_compare.experiment.execute import MethodOutcome
    from ssrms_compare.experiment.plan import ExperimentPlan, MethodTask

__all__ = [
    "build_manifest",
    "check_out_dir",
    "staged",
    "write_manifest",
    "write_steps",
    "write_summary",
    "write_traces",
    "write_waypoints",
]


# ---------------------------------------------------------------------- the files
def write_waypoints(directory: Path, times_s: np.ndarray, poses: np.ndarray) -> None:
    """``waypoints.csv``: step, time [s] and ``[x, y, z, qw, qx, qy, qz]`` of every target."""
    write_csv(
        directory / "waypoints.csv",
        WAYPOINT_COLUMNS,
        (
            [k, t, *pose]
            for k, (t, pose) in enumerate(zip(times_s.tolist(), poses.tolist(), strict=True))
        ),
    )


def write_steps(
    path: Path,
    outcome: MethodOutcome,
    task: MethodTask,
    solve_tol: tuple[float, float] | None,
) -> None:
    """``steps/<method>.csv``: one row per step, measured columns then ``extra_<key>``."""
    from ssrms_compare.experiment.metrics import solve_success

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
    success = None
    if solve:
        assert solve_tol is not None
        success = solve_success(measured, solve_tol).tolist()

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


def write_traces(
    directory: Path,
    method: str,
    traces: Mapping[str, Sequence[tuple[int, int, float]]],
    times_s: np.ndarray,
) -> None:
    """``traces/<method>.csv``: the per-step arrays a method declared, in long format.

    Args:
        directory: The ``traces`` directory (created when there is something to write).
        method: The method's name.
        traces: Per declared key (``IKMethod.TRACE_EXTRAS``, in order): ``(step, index,
            value)`` rows. The first key goes to ``<method>.csv`` (columns ``step, t,
            generation, best_fitness``), any further key to ``<method>.<key>.csv``; a key
            without rows writes no file.
        times_s: The time of every step [s].
    """
    times = times_s.tolist()
    for position, (key, rows) in enumerate(traces.items()):
        if not rows:
            continue
        name = method if position == 0 else f"{method}.{key}"
        write_csv(
            directory / f"{name}.csv",
            TRACE_COLUMNS,
            ((step, times[step], index, value) for step, index, value in rows),
        )


def write_summary(directory: Path, rows: Sequence[Mapping[str, Any]], solve: bool) -> None:
    """``summary.csv``: one row per method (solve mode adds its two columns)."""
    columns = list(SUMMARY_COLUMNS) + (list(SOLVE_SUMMARY_COLUMNS) if solve else [])
    write_csv(directory / "summary.csv", columns, ([row.get(c) for c in columns] for row in rows))


def write_manifest(directory: Path, data: dict[str, Any]) -> None:
    """``manifest.json`` (written last: its presence marks a complete run)."""
    write_json(directory / "manifest.json", data)


def build_manifest(
    plan: ExperimentPlan,
    outcomes: Mapping[str, MethodOutcome],
    jobs: int,
    executor: Executor,
    started_utc: str,
    wall_clock: float,
) -> dict[str, Any]:
    """The content of ``manifest.json``: config, methods, start, machine, versions, times.

    Args:
        plan: The plan that ran.
        outcomes: Its outcome per method.
        jobs: The ``jobs`` asked for.
        executor: The executor the tasks ran on (its class name is recorded).
        started_utc: When the run started (ISO 8601, UTC).
        wall_clock: ``time.perf_counter()`` at the start (gives ``wall_time_s``).
    """
    from ssrms_compare.experiment.machine import git_commit, machine_info, package_versions
    from ssrms_compare.experiment.schema import config_to_dict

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
