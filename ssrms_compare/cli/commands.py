"""The subcommands: one ``_cmd_<name>(args) -> exit code`` each (the parser is in ``parser``)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.cli._common import PANDA_Q0, PROG
from ssrms_compare.errors import InvalidInputError, MethodNotApplicableError, WorkerDiedError
from ssrms_compare.experiment.catalog import (
    configs_in,
    default_run_dir,
    default_sweep_dir,
    describe,
    experiment_dirs,
    experiment_name,
    find_experiment,
    find_sweep_spec,
    sweep_specs_in,
)
from ssrms_compare.model.paper import THETA_INI


def _cmd_list(args: argparse.Namespace) -> int:
    from ssrms_compare.methods import method_descriptions

    del args  # Unused: no options.
    print("methods:")
    for name, description in method_descriptions().items():
        print(f"  {name:<14} {description}")
    for directory in experiment_dirs():
        print(f"experiments ({directory}):")
        for path in configs_in(directory):
            print(f"  {experiment_name(path, directory):<24} {describe(path)}")
        specs = sweep_specs_in(directory)
        if specs:
            print(f"sweeps ({directory / 'sweeps'}; ssrms-compare sweep NAME):")
        for path in specs:
            name = path.relative_to(directory / "sweeps").with_suffix("").as_posix()
            print(f"  {name:<24} {describe(path, 'sweep')}")
    return 0


def _cmd_compile(args: argparse.Namespace) -> int:
    from datetime import UTC, datetime

    from ssrms_compare.experiment.machine import machine_info
    from ssrms_compare.experiment.warmup import compile_kernels
    from ssrms_compare.rundir.atomic import write_json

    result = compile_kernels(args.jobs)
    plan = result["plan"]
    where = "" if plan is None else f" on {args.jobs} processes"
    print(
        f"compiled kernels ready in {result['wall_s']:.1f} s ({result['cpu_s']:.1f} s of CPU; "
        f"{result['compilations']} specialisations compiled{where}, cached from now on)"
    )
    if args.json is not None:
        write_json(
            args.json,
            {
                "wall_s": round(result["wall_s"], 3),
                "cpu_s": round(result["cpu_s"], 3),
                "jobs": args.jobs,
                "cold": result["compilations"] > 0,
                "compilations": result["compilations"],
                "plan": plan,
                "machine": machine_info(),
                "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
            },
        )
    return 0


def _robot(name: str, args: argparse.Namespace | None = None):
    urdf = getattr(args, "urdf", None)
    if urdf is not None:
        from ssrms_compare.model.robot import load_urdf

        return load_urdf(urdf, tool_frame=args.tool_frame)  # type: ignore[union-attr]
    from ssrms_compare.experiment import load_robot

    return load_robot(name)


def _cmd_arm(args: argparse.Namespace) -> int:
    from ssrms_compare.model.robot import load_urdf
    from ssrms_compare.model.ssrms_type import DEFAULT_TOLERANCES, SsrmsTolerances

    tolerances = SsrmsTolerances(
        angle_deg=args.angle_tol_deg or DEFAULT_TOLERANCES.angle_deg,
        distance_m=args.distance_tol_m or DEFAULT_TOLERANCES.distance_m,
    )
    robot = load_urdf(
        args.urdf,
        tool_frame=args.tool_frame,
        locked_joints=args.lock or None,
        package_dirs=args.package_dir or None,
        tolerances=tolerances,
    )
    geometry = robot.ssrms
    if geometry is None:
        raise MethodNotApplicableError(
            f"{args.urdf}: not SSRMS-type: {robot.not_ssrms_reason} (docs/own_arm.md)"
        )
    record = {
        "robot": robot.name,
        "ssrms_type": True,
        "c_m": [geometry.c(i) for i in range(9)],
        "home_deg": [math.degrees(row.theta_home_rad) for row in geometry.table],
        "joint_signs": list(geometry.signs),
        "base_rotation": np.asarray(geometry.base_rotation).tolist(),
        "base_origin_m": np.asarray(geometry.base_origin_m).tolist(),
        "tool": np.asarray(geometry.tool).tolist(),
        "deviation": {"angle_deg": geometry.deviation[0], "distance_m": geometry.deviation[1]},
    }
    if args.json:
        print(json.dumps(record))
        return 0
    print(f"{args.urdf}: SSRMS-type (robot {robot.name!r}); IK-HAN and ik-locked apply")
    print("c0..c8 [m]:        " + " ".join(f"{v:.6g}" for v in record["c_m"]))
    print(
        "home angles [deg]: "
        + " ".join(f"{0.0 if abs(v) < 1e-9 else v:.6g}" for v in record["home_deg"])
    )
    print("joint senses:      " + " ".join(f"{v:+d}" for v in geometry.signs))
    print(
        f"largest deviation: {geometry.deviation[0]:.3g} deg, {geometry.deviation[1]:.3g} m "
        f"(tolerances {tolerances.angle_deg:g} deg, {tolerances.distance_m:g} m)"
    )
    return 0


def _cmd_fk(args: argparse.Namespace) -> int:
    from ssrms_compare.model.poses import pose_to_paper

    robot = _robot(args.robot, args)
    if len(args.q) != robot.nq:
        raise InvalidInputError(
            f"fk: robot {robot.name!r} has {robot.nq} joints: give {robot.nq} angles "
            f"q1..q{robot.nq} [rad], got {len(args.q)}"
        )
    q = robot.check_q(np.array(args.q, dtype=float), "q")
    pose = pose_to_paper(robot.fk(q))
    if args.json:
        print(json.dumps({"robot": robot.name, "q": q.tolist(), "pose": pose.tolist()}))
    else:
        print("position [m]:         " + " ".join(f"{v:.9f}" for v in pose[:3]))
        print("quaternion (w x y z): " + " ".join(f"{v:.9f}" for v in pose[3:]))
    return 0


def _cmd_ik(args: argparse.Namespace) -> int:
    from ssrms_compare.ik_han.reach import explain_unreachable
    from ssrms_compare.methods import make_method
    from ssrms_compare.model.poses import orientation_error, pose_from_paper, position_error

    robot = _robot(args.robot, args)
    method_name = args.method
    if method_name is None:
        method_name = "ik-han" if robot.is_ssrms else "dls"
    target = pose_from_paper(args.pose, "--pose", normalize=True)
    default_seed = THETA_INI if robot.is_ssrms else PANDA_Q0
    seed = robot.check_q(np.array(args.seed_q or default_seed, dtype=float), "--seed-q")
    method = make_method(method_name, robot)
    if type(method).NEEDS_PREPARE:
        raise InvalidInputError(
            f"ik: method {method_name!r} learns from the waypoints of an experiment and cannot "
            f"solve a lone pose; run it in one: ssrms-compare run smoke --methods {method_name}"
        )
    result = method.solve(target, seed)
    reason = None
    if not result.found:
        reason = explain_unreachable(robot, target, result.extras.get("reason"))
    reached = robot.fk(result.q)
    pos_err = position_error(target, reached)
    rot_err = orientation_error(target, reached)
    if args.json:
        print(
            json.dumps(
                {
                    "method": method_name,
                    "robot": robot.name,
                    "found": bool(result.found),
                    "q": np.asarray(result.q).tolist(),
                    "iterations": int(result.iterations),
                    "solve_time_s": float(result.solve_time_s),
                    "pos_err_xyz_m": pos_err.tolist(),
                    "pos_err_m": float(np.linalg.norm(pos_err)),
                    "rot_err_rad": float(rot_err),
                    "reason": reason,
                }
            )
        )
    else:
        print(f"method:            {method_name} ({robot.name})")
        print(
            f"found:             {'yes' if result.found else 'no'} "
            f"({result.iterations} iterations, {result.solve_time_s * 1e6:.0f} us)"
        )
        if reason is not None:
            print(f"reason:            {reason}")
        print("q [rad]:           " + " ".join(f"{v:.9f}" for v in result.q))
        print(
            f"position error:    {np.linalg.norm(pos_err):.3e} m  "
            f"(x y z: {' '.join(f'{v:.3e}' for v in pos_err)})"
        )
        print(f"orientation error: {rot_err:.3e} rad ({math.degrees(rot_err):.3e} deg)")
    return 0 if result.found else 1


def _cmd_run(args: argparse.Namespace) -> int:
    from ssrms_compare.experiment import execute_plan, plan_experiment
    from ssrms_compare.report.tables import run_table
    from ssrms_compare.rundir.read import load_run

    path = find_experiment(args.config)
    methods = None
    if args.methods is not None:
        methods = [name.strip() for name in args.methods.split(",") if name.strip()]
    plan = plan_experiment(path, methods=methods, seed=args.seed)
    for warning in plan.warnings:
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    out = Path(args.out) if args.out is not None else default_run_dir(path, plan.config.name)
    progress = args.progress is not False
    run_dir = execute_plan(plan, out, jobs=args.jobs, progress=progress, overwrite=args.overwrite)
    print(run_table(load_run(run_dir, steps=False)).render("md"), end="")
    print(f"run directory: {run_dir}")
    return 0


def _cmd_table(args: argparse.Namespace) -> int:
    from ssrms_compare.report.sweep_tables import is_sweep_dir, load_sweep, sweep_table
    from ssrms_compare.report.tables import run_table
    from ssrms_compare.rundir.read import load_run

    if is_sweep_dir(args.run):
        sweep = load_sweep(args.run)
        table = sweep_table(f"sweep_{sweep.name}", f"sweep {sweep.name}", sweep.rows)
    else:
        table = run_table(load_run(Path(args.run), steps=False))
    print(table.render(args.format), end="")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from ssrms_compare.report.write import write_report

    for run in args.runs:
        if not Path(run).is_dir():
            raise InvalidInputError(f"run directory not found: {run!r}")
    print(write_report([Path(run) for run in args.runs], Path(args.out)))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ssrms_compare.report.reproduce import reproduce

    progress = args.progress is not False
    paper_figs: dict[str, Any] = (
        {} if args.paper_figs is None else {"paper_figs_dir": Path(args.paper_figs)}
    )
    print(reproduce(Path(args.out), args.quick, progress=progress, **paper_figs))
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from ssrms_compare.report.viewer import view

    if not Path(args.run).is_dir():
        raise InvalidInputError(f"run directory not found: {args.run!r}")
    if args.html is not None:
        info = view(args.run, method=args.method, html=Path(args.html), overwrite=args.overwrite)
        print(f"{info['path']}: {info['method']}, {info['frames']} frames")
        return 0
    info = view(args.run, method=args.method, open_browser=args.open)
    print(f"meshcat: {info['url']}  ({info['method']}, {info['frames']} frames; Ctrl-C to stop)")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ssrms_compare.study.sweep import run_sweep

    progress = args.progress is not False
    spec = find_sweep_spec(args.spec)
    out = Path(args.out) if args.out is not None else default_sweep_dir(spec)
    try:
        result = run_sweep(
            spec,
            out,
            executor=args.executor,
            workers=args.workers,
            scheduler=args.scheduler,
            yes=args.yes,
            progress=progress,
        )
    except WorkerDiedError as exc:  # the sweep stopped; its finished runs are kept
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 1
    for run_id, reason in result.failed:
        print(f"{PROG}: warning: run {run_id} failed: {reason}", file=sys.stderr)
    print(
        f"sweep directory: {result.out_dir} ({len(result.done)} runs done, "
        f"{len(result.skipped)} already complete, {len(result.failed)} failed; "
        f"{result.wall_time_s:.1f} s)"
    )
    return 1 if result.failed else 0
