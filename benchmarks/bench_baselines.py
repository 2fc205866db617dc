"""Median time per tracking step of the baselines on the SSRMS arm (and Pink/QP on the Panda).

Run from the repository root::

    python benchmarks/bench_baselines.py            # about a minute on 2 cores
    python benchmarks/bench_baselines.py --repeats 1 --methods jpi qp-daqp
    python benchmarks/bench_baselines.py --repeats 5 --json paper_figs/bench_baselines.json

The SSRMS scenario is the paper's free-motion line from x_ini to x_t (350 waypoints, dt = 0.1 s,
4.9 mm per step) with the two obstacles of the static-obstacle case (x_b1, x_b2, radius 0.1 m),
from a configuration at x_ini (``dls`` from theta_ini, angles wrapped to (-pi, pi]). In the
paper frame the obstacles are near the arm's links along this path (the QP has up to 6 damper
rows, ``rows <= 6``) though never on the tool path; the ``sphere on path`` rows add a 5 cm
sphere on the tool path (40 waypoints), so that a damper row bends the path. The time is each
step's ``solve_time_s`` (the method's own work, as the base class measures it); rbf-nn's
training happens in ``prepare``, outside the clock, and is reported apart. ``call`` is the
median wall time of the public ``step`` and, in brackets, the median of what it adds to
``solve_time_s`` (the checks of ``methods/_guard.py``, the copies). Medians and 95th percentiles
are over all steps of all repeats. ``--json PATH`` writes every row's medians (call,
``solve_time_s``, the call's overhead, the QP's split) with the machine, the date and the load
average (benchmarks/_results.py).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pinocchio as pin
from _results import Results  # benchmarks/_results.py (the script's own directory)

from ssrms_compare import (
    SolverNotInstalledError,
    SphereObstacle,
    load_panda,
    load_ssrms,
    make_method,
    pose_from_paper,
)
from ssrms_compare.experiment.machine import machine_line
from ssrms_compare.model import paper

X_INI = list(paper.X_INI)
X_TARGET = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
THETA_INI = np.array(paper.THETA_INI)
OBSTACLES = (
    SphereObstacle((-1.2297, 0.1267, -1.205), 0.1, "b1"),
    SphereObstacle((-1.5297, 0.1067, -1.505), 0.1, "b2"),
)
DT_S = 0.1
#: The rows of ``--json`` (``None``: not asked for).
RESULTS: Results | None = None

#: name in the table -> (method, options, target median [us] or None)
SSRMS_METHODS: dict[str, tuple[str, dict, float | None]] = {
    "jpi": ("jpi", {}, 60.0),
    "qp-osqp": ("qp", {"solver": "osqp"}, 500.0),
    "qp-daqp": ("qp", {"solver": "daqp"}, 200.0),
    "qp-proxqp": ("qp", {"solver": "proxqp"}, None),
    "ik-clo": ("ik-clo", {}, 300.0),
    "dls": ("dls", {}, None),
    "rbf-nn": ("rbf-nn", {}, None),
    "pink-osqp": ("pink", {"solver": "osqp"}, None),
    "pink-daqp": ("pink", {"solver": "daqp"}, None),
    "pink-proxqp": ("pink", {"solver": "proxqp"}, None),
    "ik-han": ("ik-han", {}, None),
}


def machine() -> str:
    """The machine and the versions that shape the timings, in one line."""
    return machine_line("numpy", "pinocchio", "qpsolvers")


def interpolate(start: pin.SE3, end: pin.SE3, fraction: float) -> pin.SE3:
    rotation = start.rotation @ pin.exp3(fraction * pin.log3(start.rotation.T @ end.rotation))
    return pin.SE3(rotation, (1 - fraction) * start.translation + fraction * end.translation)


def ssrms_scenario() -> tuple[object, np.ndarray, list[pin.SE3], pin.SE3, pin.SE3]:
    robot = load_ssrms()
    x_ini = pose_from_paper(X_INI, normalize=True)
    x_t = pose_from_paper(X_TARGET, normalize=True)
    start = make_method("dls", robot).solve(x_ini, THETA_INI)
    assert start.found
    q0 = np.mod(start.q + np.pi, 2 * np.pi) - np.pi
    waypoints = [interpolate(x_ini, x_t, k / 350) for k in range(1, 351)]
    return robot, q0, waypoints, x_ini, x_t


def run(method, q0: np.ndarray, waypoints: list[pin.SE3], repeats: int) -> dict[str, np.ndarray]:
    """Track ``waypoints`` ``repeats`` times; per-step times and qp timings."""
    times, build, solve, rows, position_errors, rotation_errors = [], [], [], [], [], []
    walls, query, update = [], [], []
    robot = method.robot
    for _ in range(repeats):
        method.reset(q0)
        for target in waypoints:
            start = time.perf_counter()
            result = method.step(target, DT_S)
            walls.append(time.perf_counter() - start)
            times.append(result.solve_time_s)
            reached = robot.fk(result.q)  # outside the method's clock
            position_errors.append(np.linalg.norm(target.translation - reached.translation))
            rotation_errors.append(np.linalg.norm(pin.log3(target.rotation @ reached.rotation.T)))
            build.append(result.extras.get("qp_build_time_s", np.nan))
            solve.append(result.extras.get("qp_solve_time_s", np.nan))
            query.append(result.extras.get("qp_query_time_s", np.nan))
            update.append(result.extras.get("qp_update_time_s", np.nan))
            rows.append(result.extras.get("collision_rows", 0))
    return {
        "time": np.array(times),
        "wall": np.array(walls),
        "build": np.array(build),
        "solve": np.array(solve),
        "query": np.array(query),
        "update": np.array(update),
        "rows": np.array(rows),
        "position_error": np.array(position_errors),
        "rotation_error": np.array(rotation_errors),
    }


def build(name: str, robot, **options):
    """The method, or ``None`` (with a line saying why) when its back end is not installed."""
    try:
        return make_method(name, robot, **options)
    except SolverNotInstalledError as exc:
        print(f"  skipped: {exc}")
        return None


def report(
    label: str,
    stats: dict[str, np.ndarray],
    target_us: float | None,
    note: str = "",
    section: str = "",
) -> None:
    median = 1e6 * float(np.median(stats["time"]))
    p95 = 1e6 * float(np.percentile(stats["time"], 95))
    values: dict[str, float | int | None] = {"solve_time_us": median, "solve_time_p95_us": p95}
    verdict = ""
    if target_us is not None:
        verdict = f"target <= {target_us:.0f} us: {'ok' if median <= target_us else 'MISSED'}"
    qp = ""
    if np.any(np.isfinite(stats["build"])):
        qp = (
            f"build {1e6 * np.nanmedian(stats['build']):6.1f} us, "
            f"solve {1e6 * np.nanmedian(stats['solve']):6.1f} us, "
            f"rows <= {int(stats['rows'].max())}"
        )
        if "query" in stats and np.any(np.isfinite(stats["query"])):
            # The QP's own overhead: build minus the kinematics and clearance queries; the
            # step against the backend solve plus those queries (targets 30 us and 2x).
            overhead = 1e6 * np.nanmedian(stats["build"] - stats["query"])
            floor = np.nanmedian(stats["solve"] + stats["query"])
            values.update(
                qp_build_us=1e6 * float(np.nanmedian(stats["build"])),
                qp_solve_us=1e6 * float(np.nanmedian(stats["solve"])),
                qp_query_us=1e6 * float(np.nanmedian(stats["query"])),
                qp_update_us=1e6 * float(np.nanmedian(stats["update"])),
                qp_overhead_us=float(overhead),
                qp_step_over_solve_and_queries=float(np.median(stats["time"]) / floor),
                collision_rows_max=int(stats["rows"].max()),
            )
            qp += (
                f", queries {1e6 * np.nanmedian(stats['query']):6.1f} us, update "
                f"{1e6 * np.nanmedian(stats['update']):6.1f} us, overhead "
                f"{overhead:5.1f} us, step / (solve + queries) "
                f"{np.median(stats['time']) / floor:4.2f}"
            )
    call = ""
    if "wall" in stats:
        # The public call around the method's own work: the guard's checks, the copies.
        values["call_us"] = 1e6 * float(np.median(stats["wall"]))
        values["overhead_us"] = 1e6 * float(np.median(stats["wall"] - stats["time"]))
        call = f"call {values['call_us']:7.1f} us (+{values['overhead_us']:5.1f})"
    error = ""
    if "position_error" in stats:
        error = (
            f"max err {1e3 * stats['position_error'].max():8.4f} mm "
            f"{np.degrees(stats['rotation_error'].max()):7.4f} deg"
        )
    print(
        f"  {label:<34} median {median:7.1f} us  p95 {p95:7.1f} us  {call}  {error}  {qp} "
        f"{verdict} {note}"
    )
    if RESULTS is not None:
        RESULTS.add(section, label, steps=int(stats["time"].size), **values)


def bench_ssrms(names: list[str], repeats: int) -> None:
    robot, q0, waypoints, x_ini, x_t = ssrms_scenario()
    print(f"SSRMS, free-motion line, {len(waypoints)} steps x {repeats}, obstacles x_b1, x_b2:")
    for label in names:
        name, options, target = SSRMS_METHODS[label]
        method = build(name, robot, obstacles=OBSTACLES, **options)
        if method is None:
            continue
        note = ""
        if name == "rbf-nn":
            training = method.prepare(waypoints, q0)
            note = (
                f"(trained offline on {training['training_samples']} samples in "
                f"{training['training_time_s']:.2f} s, {training['centres']} centres)"
            )
        report(label, run(method, q0, waypoints, repeats), target, note, "ssrms_free_line")
    sphere = SphereObstacle(tuple(interpolate(x_ini, x_t, 0.15).translation), 0.05, "on_path")
    active = [interpolate(x_ini, x_t, 0.2 * k / 40) for k in range(1, 41)]
    print("SSRMS, 5 cm sphere on the tool path (collision rows active), 40 steps:")
    for label in names:
        name, options, target = SSRMS_METHODS[label]
        if name not in ("qp", "pink"):
            continue
        method = build(name, robot, obstacles=(sphere,), **options)
        if method is not None:
            report(label, run(method, q0, active, repeats), None, section="ssrms_sphere_on_path")


def bench_osqp_through_qpsolvers(repeats: int) -> None:
    """qp-osqp set up from scratch through qpsolvers every step (the path before the kept QP)."""
    robot, q0, waypoints, _, _ = ssrms_scenario()
    method = make_method("qp", robot, obstacles=OBSTACLES, solver="osqp")
    method._osqp_warm = False  # the reference path of tests/test_qp.py
    print("SSRMS, qp-osqp through qpsolvers (a new OSQP set-up per step, no warm start):")
    stats = run(method, q0, waypoints, repeats)
    report("qp-osqp (qpsolvers per step)", stats, None, section="ssrms_free_line")


def bench_osqp_algebra_lookup(repeats: int) -> None:
    """qp-osqp with osqp 1.x's per-QP lookup of its optional algebra back ends restored."""
    try:
        import osqp.interface
    except ImportError:
        return
    robot, q0, waypoints, _, _ = ssrms_scenario()
    method = make_method("qp", robot, obstacles=OBSTACLES, solver="osqp")
    method._osqp_warm = False  # the lookup is per OSQP(): per qpsolvers QP
    pinned = osqp.interface.OSQP_ALGEBRA_BACKEND
    osqp.interface.OSQP_ALGEBRA_BACKEND = os.environ.get("OSQP_ALGEBRA_BACKEND")
    try:
        stats = run(method, q0, waypoints, repeats)
    finally:
        osqp.interface.OSQP_ALGEBRA_BACKEND = pinned
    print("SSRMS, qp-osqp through qpsolvers without the algebra pin of methods/_qp_backends.py:")
    report("qp-osqp (algebra looked up per QP)", stats, None, section="ssrms_free_line")


def bench_panda(repeats: int) -> None:
    robot = load_panda()
    q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    start = robot.fk(q0)
    end = pin.SE3(
        start.rotation @ pin.exp3(np.array([0.0, 0.0, 0.2])),
        start.translation + np.array([0.1, 0.05, -0.05]),
    )
    waypoints = [interpolate(start, end, k / 100) for k in range(1, 101)]
    print(f"Panda, 12 cm line, {len(waypoints)} steps x {repeats}, no obstacle:")
    for label, (name, options) in {
        "jpi": ("jpi", {}),
        "qp-osqp": ("qp", {"solver": "osqp"}),
        "qp-daqp": ("qp", {"solver": "daqp"}),
        "ik-clo": ("ik-clo", {}),
        "pink-osqp": ("pink", {"solver": "osqp"}),
        "pink-daqp": ("pink", {"solver": "daqp"}),
        "pink-proxqp": ("pink", {"solver": "proxqp"}),
    }.items():
        method = build(name, robot, **options)
        if method is not None:
            report(label, run(method, q0, waypoints, repeats), None, section="panda_line")


def bench_bare_pseudo_inverse(repeats: int) -> None:
    """The floor: one computeFrameJacobian + numpy pinv step, no method machinery."""
    robot, q0, waypoints, _, _ = ssrms_scenario()
    model, data, frame = robot.model, robot.new_data(), robot.tool_frame_id
    times = []

    def step(q: np.ndarray, target: pin.SE3) -> np.ndarray:
        pin.framesForwardKinematics(model, data, q)
        error = pin.log6(data.oMf[frame].actInv(target)).vector
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.ReferenceFrame.LOCAL)
        return q + np.linalg.pinv(jacobian) @ error

    for _ in range(repeats):
        q = q0
        for target in waypoints:
            start = time.perf_counter()
            q = step(q, target)
            times.append(time.perf_counter() - start)
    print("SSRMS, reference floor:")
    report(
        "bare pinocchio + numpy pinv step",
        {"time": np.array(times), "build": np.array([np.nan]), "solve": np.array([np.nan])},
        None,
        section="ssrms_floor",
    )


def bench_solve(names: list[str], count: int) -> None:
    """Solve mode: random reachable targets from a seed 0.05 rad (per joint, s.d.) away."""
    robot = load_ssrms()
    rng = np.random.default_rng(0)
    cases = []
    for _ in range(count):
        q = rng.uniform(robot.lower_rad + 0.3, robot.upper_rad - 0.3)
        cases.append((robot.fk(q), q + rng.normal(0.0, 0.05, robot.nq)))
    print(f"SSRMS, solve mode, {count} random targets from nearby seeds (1e-6 m, 1e-6 rad):")
    for label in names:
        name, options, _ = SSRMS_METHODS[label]
        if name == "rbf-nn":
            continue  # one network evaluation, no iteration: see docs/baselines.md
        method = build(name, robot, **options)
        if method is None:
            continue
        results, walls = [], []
        for target, seed in cases:
            start = time.perf_counter()
            results.append(method.solve(target, seed))
            walls.append(time.perf_counter() - start)
        found = sum(result.found for result in results)
        iterations = np.median([result.iterations for result in results])
        median = 1e6 * np.median([result.solve_time_s for result in results])
        times = np.array([result.solve_time_s for result in results])
        call = 1e6 * float(np.median(walls))
        overhead = 1e6 * float(np.median(np.array(walls) - times))
        print(
            f"  {label:<34} found {found}/{count}  median {iterations:4.1f} iterations, "
            f"{median:8.1f} us per solve, call {call:8.1f} us (+{overhead:5.1f})"
        )
        if RESULTS is not None:
            RESULTS.add(
                "ssrms_solve",
                label,
                steps=count,
                found=int(found),
                iterations_median=float(iterations),
                solve_time_us=float(median),
                call_us=call,
                overhead_us=overhead,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs of each trajectory")
    parser.add_argument(
        "--methods", nargs="+", default=list(SSRMS_METHODS), choices=list(SSRMS_METHODS)
    )
    parser.add_argument("--no-panda", action="store_true", help="skip the Panda rows")
    parser.add_argument("--solve-targets", type=int, default=100, help="targets of solve mode")
    parser.add_argument("--json", metavar="PATH", help="write the medians, machine and date")
    args = parser.parse_args()
    global RESULTS
    if args.json:
        RESULTS = Results("bench_baselines", {"repeats": args.repeats, "methods": args.methods,
                                              "solve_targets": args.solve_targets,
                                              "panda": not args.no_panda})  # fmt: skip
    print(f"machine: {machine()}")
    bench_ssrms(args.methods, args.repeats)
    bench_osqp_through_qpsolvers(args.repeats)
    bench_osqp_algebra_lookup(args.repeats)
    bench_bare_pseudo_inverse(args.repeats)
    bench_solve(args.methods, args.solve_targets)
    if not args.no_panda:
        bench_panda(args.repeats)
    if RESULTS is not None:
        RESULTS.write(args.json)


if __name__ == "__main__":
    main()
