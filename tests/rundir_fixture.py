"""Tiny run directories written exactly in the format of ``docs/results_format.md``.

The report tests use these small hand-built run directories instead of full runs (seconds,
and every column is known), written with the format's own column lists and writers from
physically meaningful data:

* the waypoints are FK of a real joint path of the SSRMS arm (so stick figures look like the
  arm), with two sphere obstacles placed beside the path;
* ``dls`` is the real registered method stepping along those waypoints;
* ``ik-han`` is *synthetic* (fast and fully controlled): the joint path plus a small seeded
  perturbation, with IK-HAN's scalar extras and a PSO-like trace of best fitness per
  generation. Every derived column (errors, clearance, manipulability, e_o...) is computed
  from its q with the toolkit's own functions, so the rows are self-consistent.

Only the tests use this module; it is not part of the package.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ssrms_compare import SphereObstacle, load_ssrms, make_method
from ssrms_compare.model.collision import ClearanceQuery
from ssrms_compare.model.paper import THETA_INI as PAPER_THETA_INI
from ssrms_compare.model.poses import (
    orientation_error,
    pose_from_paper,
    pose_to_paper,
    position_error,
)
from ssrms_compare.rundir.atomic import write_csv, write_json
from ssrms_compare.rundir.format import (
    SOLVE_SUMMARY_COLUMNS,
    SUMMARY_COLUMNS,
    TRACE_COLUMNS,
    WAYPOINT_COLUMNS,
    steps_columns,
)

THETA_INI = np.array(PAPER_THETA_INI)
JOINT_PATH_DELTA = np.array([0.35, -0.25, 0.3, 0.45, -0.25, 0.35, 0.15])
SAFETY_MARGIN_M = 0.05
COLLISION_DISTANCE_M = 0.11325

STEP_COLUMNS = tuple(steps_columns(7))
IK_HAN_EXTRA_KEYS = (
    "azimuth_rad",
    "branch",
    "branch_switch",
    "x2_active",
    "X1",
    "X2",
    "X3",
    "X4",
    "fitness",
)


def _write_csv(path: Path, columns: Sequence[str], rows: Sequence[dict]) -> None:
    """The rows (dicts; a missing key is an empty cell) through the package's CSV writer."""
    write_csv(path, columns, ([row.get(column) for column in columns] for row in rows))


def _joint_path(n_steps: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n_steps)
    smooth = 3 * s**2 - 2 * s**3  # rest to rest
    return THETA_INI + smooth[:, None] * JOINT_PATH_DELTA


def _obstacles(robot, path: np.ndarray) -> tuple[SphereObstacle, ...]:
    """Two spheres 0.3-0.4 m from the elbow at mid path, so the clearance varies and stays > 0."""
    mid = path[len(path) // 2]
    frames = robot.joint_frames(mid)
    elbow = frames[3].translation
    boom = frames[4].translation - frames[3].translation
    side = np.cross(boom, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    return (
        SphereObstacle(tuple(elbow + 0.45 * side), 0.1, "b1"),
        SphereObstacle(tuple(elbow + 0.5 * boom / np.linalg.norm(boom) + 0.5 * side), 0.1, "b2"),
    )


def _step_row(robot, query, k, t, q, q_prev, target, step_time_s, iterations, found) -> dict:
    reached = robot.fk(q)
    err = position_error(target, reached)
    row = {"step": k, "t": t, "step_time_s": step_time_s, "iterations": iterations}
    row.update({f"q{i + 1}": q[i] for i in range(7)})
    row.update({"pos_err_x_m": err[0], "pos_err_y_m": err[1], "pos_err_z_m": err[2]})
    row["pos_err_m"] = float(np.linalg.norm(err))
    row["rot_err_rad"] = orientation_error(target, reached)
    row["found"] = bool(found)
    row["min_clearance_m"] = query.min_distance(q) if query.obstacles else None
    row["manipulability"] = robot.manipulability(q)
    row["limit_margin_rad"] = robot.limit_margin_rad(q)
    row["joint_jump_rad"] = float(np.linalg.norm(q - q_prev))
    eo = robot.elbow_orientation(q)
    row.update({"eo_x": eo[0], "eo_y": eo[1], "eo_z": eo[2]})
    return row


def _summary(method: str, rows: list[dict], has_branches: bool) -> dict:
    pos_mm = np.array([r["pos_err_m"] for r in rows]) * 1e3
    rot_deg = np.degrees([r["rot_err_rad"] for r in rows])
    times_us = np.array([r["step_time_s"] for r in rows]) * 1e6
    clearance = [r["min_clearance_m"] for r in rows if r["min_clearance_m"] is not None]
    return {
        "method": method,
        "n_steps": len(rows),
        "found_rate": float(np.mean([r["found"] for r in rows])),
        "pos_err_max_mm": float(pos_mm.max()),
        "pos_err_mean_mm": float(pos_mm.mean()),
        "pos_err_rms_mm": float(np.sqrt(np.mean(pos_mm**2))),
        "rot_err_max_deg": float(rot_deg.max()),
        "rot_err_mean_deg": float(rot_deg.mean()),
        "step_time_median_us": float(np.median(times_us)),
        "step_time_p95_us": float(np.percentile(times_us, 95)),
        "step_time_max_us": float(times_us.max()),
        "collisions": int(sum(c <= 0.0 for c in clearance)),
        "min_clearance_m": min(clearance) if clearance else None,
        "max_joint_jump_rad": max(r["joint_jump_rad"] for r in rows),
        "manipulability_min": min(r["manipulability"] for r in rows),
        "limit_margin_min_rad": min(r["limit_margin_rad"] for r in rows),
        "branch_switches": (
            int(sum(r.get("extra_branch_switch", 0) for r in rows)) if has_branches else None
        ),
    }


def _manifest(experiment, mode, methods, obstacles, q0, dt, seed, method_options=None) -> dict:
    return {
        "format": 1,
        "experiment": experiment,
        "mode": mode,
        "robot": "ssrms",
        "config": {"name": experiment, "dt_s": dt, "note": "tiny test run"},
        "config_path": f"experiments/{experiment}.toml",
        "seed": seed,
        "methods": list(methods),
        "method_options": method_options or {m: {} for m in methods},
        "dt_s": dt,
        "q0": None if q0 is None else [float(v) for v in q0],
        "obstacles": [
            {"name": ob.name, "center_m": list(ob.center_m), "radius_m": ob.radius_m}
            for ob in obstacles
        ],
        "safety": {
            "collision_distance_m": COLLISION_DISTANCE_M,
            "safety_margin_m": SAFETY_MARGIN_M,
        },
        "machine": {
            "cpu": "Test CPU @ 1.00GHz",
            "cores": 2,
            "python": "3.11.7",
            "platform": "Linux-test",
        },
        "versions": {"ssrms_compare": "0.1.0", "pinocchio": pin.__version__, "numpy": "2.4.6"},
        "git_commit": "0123456789abcdef0123456789abcdef01234567",
        "started_utc": "2025-01-01T00:00:00Z",
        "wall_time_s": 1.0,
    }


def write_tiny_run(
    run_dir: Path,
    *,
    experiment: str = "dynamic_obstacles",
    n_steps: int = 40,
    dt_s: float = 0.1,
    with_ik_han: bool = True,
    with_obstacles: bool = True,
    seed: int = 7,
) -> Path:
    """Write a small tracking run directory (``dls`` real, ``ik-han`` synthetic) and return it."""
    robot = load_ssrms()
    rng = np.random.default_rng(seed)
    path = _joint_path(n_steps + 1)
    q0, path = path[0], path[1:]
    obstacles = _obstacles(robot, path) if with_obstacles else ()
    query = ClearanceQuery(robot, obstacles)
    targets = [robot.fk(q) for q in path]
    times = dt_s * np.arange(1, n_steps + 1)
    waypoint_rows = []
    for k, (t, target) in enumerate(zip(times, targets, strict=True)):
        pose = pose_to_paper(target)
        waypoint_rows.append(
            {
                "step": k,
                "t": t,
                **dict(zip(("x", "y", "z", "qw", "qx", "qy", "qz"), pose, strict=True)),
            }
        )
    _write_csv(
        run_dir / "waypoints.csv",
        WAYPOINT_COLUMNS,
        waypoint_rows,
    )

    methods = ["ik-han", "dls"] if with_ik_han else ["dls"]
    summaries = []
    if with_ik_han:
        rows, trace_rows = [], []
        q_prev = q0
        for k, (t, target, q_true) in enumerate(zip(times, targets, path, strict=True)):
            q = q_true + rng.normal(0.0, 2e-6, 7)
            row = _step_row(
                robot,
                query,
                k,
                t,
                q,
                q_prev,
                target,
                float(rng.lognormal(math.log(2.5e-3), 0.2)),
                15,
                True,
            )
            clearance = row["min_clearance_m"]
            active = clearance is not None and clearance < 0.3
            manip = row["manipulability"]
            x3 = 0.4 * manip + rng.normal(0.0, 0.01)
            x4 = 1.0 / (1.0 + manip) + rng.normal(0.0, 0.01)
            x1 = row["pos_err_m"] + row["rot_err_rad"]
            x2 = (0.3 - clearance) if active else 0.0
            fitness = 0.09 * x1 + 0.89 * x2 + 0.01 * x3 + 0.009 * x4
            row.update(
                {
                    "extra_azimuth_rad": 1.0 + 0.2 * t,
                    "extra_branch": 0,
                    "extra_branch_switch": 0,
                    "extra_x2_active": active,
                    "extra_X1": x1,
                    "extra_X2": x2,
                    "extra_X3": x3,
                    "extra_X4": x4,
                    "extra_fitness": fitness,
                }
            )
            rows.append(row)
            # PSO-like history: best fitness non-increasing over 16 generations; some steps
            # already at their final value in generation 0 (F_0 == F_last).
            rate = rng.uniform(0.25, 0.6) if not active else rng.uniform(0.1, 0.3)
            spread = 0.0 if k % 10 == 3 else rng.uniform(0.05, 0.5)
            for g in range(16):
                value = fitness + spread * math.exp(-rate * g) * (g < 15)
                trace_rows.append({"step": k, "t": t, "generation": g, "best_fitness": value})
            q_prev = q
        _write_csv(run_dir / "steps" / "ik-han.csv", steps_columns(7, IK_HAN_EXTRA_KEYS), rows)
        _write_csv(
            run_dir / "traces" / "ik-han.csv",
            TRACE_COLUMNS,
            trace_rows,
        )
        summaries.append(_summary("ik-han", rows, has_branches=True))

    dls = make_method("dls", robot, obstacles=obstacles)
    dls.reset(q0)
    rows, q_prev = [], q0
    for k, (t, target) in enumerate(zip(times, targets, strict=True)):
        result = dls.step(target, dt_s)
        rows.append(
            _step_row(
                robot,
                query,
                k,
                t,
                result.q,
                q_prev,
                target,
                result.solve_time_s,
                result.iterations,
                result.found,
            )
        )
        q_prev = result.q
    _write_csv(run_dir / "steps" / "dls.csv", STEP_COLUMNS, rows)
    summaries.append(_summary("dls", rows, has_branches=False))

    _write_csv(run_dir / "summary.csv", SUMMARY_COLUMNS, summaries)
    manifest = _manifest(experiment, "track", methods, obstacles, q0, dt_s, seed)
    write_json(run_dir / "manifest.json", manifest)
    return run_dir


def write_tiny_solve_run(run_dir: Path, *, n_poses: int = 12, seed: int = 3) -> Path:
    """Write a small solve-mode (random poses) run directory with the real ``dls``."""
    robot = load_ssrms()
    rng = np.random.default_rng(seed)
    query = ClearanceQuery(robot, ())
    dls = make_method("dls", robot)
    rows, waypoint_rows = [], []
    for k in range(n_poses):
        q_true = robot.random_q(rng, margin_rad=0.2)
        target = robot.fk(q_true)
        pose = pose_to_paper(target)
        waypoint_rows.append(
            {
                "step": k,
                "t": float(k),
                **dict(zip(("x", "y", "z", "qw", "qx", "qy", "qz"), pose, strict=True)),
            }
        )
        result = dls.solve(pose_from_paper(pose), THETA_INI)
        rows.append(
            _step_row(
                robot,
                query,
                k,
                float(k),
                result.q,
                THETA_INI,
                target,
                result.solve_time_s,
                result.iterations,
                result.found,
            )
        )
    _write_csv(
        run_dir / "waypoints.csv",
        WAYPOINT_COLUMNS,
        waypoint_rows,
    )
    _write_csv(run_dir / "steps" / "dls.csv", STEP_COLUMNS, rows)
    summary = _summary("dls", rows, has_branches=False)
    summary["success_rate"] = float(
        np.mean([r["pos_err_m"] <= 1e-6 and r["rot_err_rad"] <= 1e-6 for r in rows])
    )
    summary["iterations_median"] = float(np.median([r["iterations"] for r in rows]))
    _write_csv(run_dir / "summary.csv", (*SUMMARY_COLUMNS, *SOLVE_SUMMARY_COLUMNS), [summary])
    manifest = _manifest("random_poses", "solve", ["dls"], (), None, 0.0, seed)
    write_json(run_dir / "manifest.json", manifest)
    return run_dir
