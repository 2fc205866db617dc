"""What a run records: the rows of ``steps/<method>.csv`` and the content of ``manifest.json``.

Built here, in the runner's layer, as plain data; :mod:`ssrms_compare.rundir.files` writes it.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from concurrent.futures import Executor
from typing import TYPE_CHECKING, Any

from ssrms_compare.experiment.machine import git_commit, machine_info, package_versions
from ssrms_compare.experiment.metrics import solve_success
from ssrms_compare.experiment.plan import ExperimentPlan, MethodJob
from ssrms_compare.experiment.schema import config_to_dict
from ssrms_compare.rundir.format import FORMAT_VERSION, steps_columns

if TYPE_CHECKING:
    from ssrms_compare.experiment.execute import MethodOutcome

__all__ = ["build_manifest", "steps_table"]


def steps_table(
    outcome: MethodOutcome,
    task: MethodJob,
    solve_tol: tuple[float, float] | None,
) -> tuple[list[str], Iterator[list[Any]]]:
    """The columns and rows of ``steps/<method>.csv``: measured columns then ``extra_<key>``."""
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
    success: list[Any] = []
    if solve:
        assert solve_tol is not None
        success = solve_success(measured, solve_tol).tolist()

    def rows() -> Iterator[list[Any]]:
        for k in range(len(times)):
            row = [k, times[k], *qs[k], *pos_xyz[k], pos[k], rot[k], step_time[k]]
            row += [iterations[k], found[k], clearance[k], manipulability[k], margin[k], jump[k]]
            row += eo[k]
            if solve:
                row.append(success[k])
            row += [column[k] for column in extras]
            yield row

    return columns, rows()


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
