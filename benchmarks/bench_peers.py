"""Median time per tracking step and per solve of the outside peers beside ik-han and jpi.

Run from the repository root::

    python benchmarks/bench_peers.py                 # about a minute on 2 cores
    python benchmarks/bench_peers.py --poses 20 --methods rtb-lm ik-han
    python benchmarks/bench_peers.py --repeats 3 --json paper_figs/bench_peers.json

Two workloads, in one process, every method on the same data:

* **tracking**: the paper's free-motion line x_ini -> x_t (350 waypoints, dt = 0.1 s) from a
  configuration at x_ini (``dls`` from theta_ini, angles wrapped to (-pi, pi]), one ``step`` per
  waypoint, ``repeats`` times;
* **solve**: ``--poses`` random reachable poses (FK of uniform random in-limit configurations,
  seed 0), one ``solve`` each from theta_ini, success at 1e-6 m / 1e-6 rad by our FK.

What each time contains: the ``solve_time_s`` of the result, the method's own work as the base
class measures it (validation and the guard's checks are outside). For the peers it is the
library's calls and the restart draws only (the toolkit's FK judgement between searches is
outside the clock); for ik-han its closed form and PSO; for jpi its SVD and update (and, in
``solve``, its iterations). The URDF loading of the peers and the import of their libraries
happen at construction, outside every clock, and are printed apart. The row ``rtb-lm tol=1e-6``
is rtb-lm with the library's own default residual tolerance: its "successes" that miss
1e-6 m / 1e-6 rad are counted as rejected (and restarted). ``call`` is the median wall time of
the public ``step`` / ``solve`` and, in brackets, what it adds to ``solve_time_s`` (the checks of
``methods/_guard.py``; for a peer also its found-rule after every search and the building of
its answer: the last section prints the found-rule and the guard apart, and what the code
after a library call pays for running cold).
``--json PATH`` writes the medians with the machine, the date and the
load average (benchmarks/_results.py).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from _results import Results  # benchmarks/_results.py (the script's own directory)

from ssrms_compare import SolverNotInstalledError, load_ssrms, make_method, pose_from_paper
from ssrms_compare.experiment.machine import machine_line
from ssrms_compare.model import paper
from ssrms_compare.model.poses import orientation_error

X_TARGET = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
THETA_INI = np.array(paper.THETA_INI)
DT_S = 0.1
TOLERANCE = 1e-6
PEERS = ("rtb-lm", "rtb-gn", "rtb-nr", "ikpy")
METHODS = ("ik-han", "jpi", *PEERS)
#: ik-han on the free-motion path runs the paper's tasks of that case.
OPTIONS = {"ik-han": {"tasks": ("X1", "X3", "X4")}}


def interpolate(start: pin.SE3, end: pin.SE3, fraction: float) -> pin.SE3:
    rotation = start.rotation @ pin.exp3(fraction * pin.log3(start.rotation.T @ end.rotation))
    return pin.SE3(rotation, (1 - fraction) * start.translation + fraction * end.translation)


def scenario(n_poses: int):
    robot = load_ssrms()
    x_ini = pose_from_paper(list(paper.X_INI), normalize=True)
    x_t = pose_from_paper(X_TARGET, normalize=True)
    start = make_method("dls", robot).solve(x_ini, THETA_INI)
    assert start.found
    q0 = np.mod(start.q + np.pi, 2 * np.pi) - np.pi
    waypoints = [interpolate(x_ini, x_t, k / 350) for k in range(1, 351)]
    rng = np.random.default_rng(0)
    poses = [robot.fk(robot.random_q(rng)) for _ in range(n_poses)]
    return robot, q0, waypoints, poses


def errors(robot, target: pin.SE3, q: np.ndarray) -> tuple[float, float]:
    reached = robot.fk(q)
    return float(np.linalg.norm(target.translation - reached.translation)), orientation_error(
        target, reached
    )


def line(label: str, times: np.ndarray, walls: np.ndarray, extra: str) -> dict[str, float | int]:
    """Print one row; its medians [us]."""
    median, p95 = 1e6 * float(np.median(times)), 1e6 * float(np.percentile(times, 95))
    call = 1e6 * float(np.median(walls))
    overhead = 1e6 * float(np.median(walls - times))
    print(
        f"  {label:<15} median {median:9.1f} us  p95 {p95:9.1f} us  call {call:9.1f} us "
        f"(+{overhead:5.1f})  {extra}"
    )
    return {
        "steps": int(times.size),
        "solve_time_us": median,
        "solve_time_p95_us": p95,
        "call_us": call,
        "overhead_us": overhead,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1, help="passes over the 350 waypoints")
    parser.add_argument("--poses", type=int, default=100, help="random poses of the solve bench")
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    parser.add_argument("--json", metavar="PATH", help="write the medians, machine and date")
    args = parser.parse_args()
    results = Results(
        "bench_peers", {"repeats": args.repeats, "poses": args.poses, "methods": args.methods}
    )
    print(machine_line("numpy", "scipy", "pinocchio", "roboticstoolbox", "ikpy"))
    robot, q0, waypoints, poses = scenario(args.poses)
    methods = {}
    extra_rows = {}
    for name in args.methods:
        started = time.perf_counter()
        try:
            methods[name] = make_method(name, robot, **OPTIONS.get(name, {}))
        except SolverNotInstalledError as exc:
            print(f"  {name}: skipped: {exc}")
            continue
        print(f"  {name}: built in {time.perf_counter() - started:.2f} s (outside the clocks)")
        if name == "rtb-lm":
            # The library's own default tol (E < 1e-6): how many of its successes miss 1e-6 m.
            extra_rows["rtb-lm tol=1e-6"] = make_method(name, robot, tol=1e-6)
    print(f"tracking, free-motion line, {len(waypoints)} steps x {args.repeats}, per step:")
    for name, method in methods.items():
        times, walls, found, worst, jump = [], [], 0, 0.0, 0.0
        for _ in range(args.repeats):
            method.reset(q0)
            previous = q0
            for target in waypoints:
                start = time.perf_counter()
                result = method.step(target, DT_S)
                walls.append(time.perf_counter() - start)
                times.append(result.solve_time_s)
                found += bool(result.found)
                worst = max(worst, errors(robot, target, result.q)[0])
                jump = max(jump, float(np.max(np.abs(result.q - previous))))
                previous = result.q
        n = len(times)
        values = line(
            name,
            np.array(times),
            np.array(walls),
            f"found {found}/{n}, max pos. err {1e3 * worst:.3g} mm, max joint jump {jump:.3g} rad",
        )
        results.add("tracking", name, found=found, **values)
    print(f"solve, {len(poses)} random reachable poses from theta_ini, per solve:")
    for name, method in {**methods, **extra_rows}.items():
        times, walls, success, rejected, restarts = [], [], 0, 0, 0
        for target in poses:
            start = time.perf_counter()
            result = method.solve(target, THETA_INI)
            walls.append(time.perf_counter() - start)
            times.append(result.solve_time_s)
            success += bool(result.found) and max(errors(robot, target, result.q)) < TOLERANCE
            rejected += int(result.extras.get("lib_success_rejected", 0))
            restarts += int(result.extras.get("restarts", 0))
        note = ""
        if name in PEERS or name in extra_rows:
            flag = "no flag (ikpy)" if name == "ikpy" else str(rejected)
            note = f", restarts {restarts}, library successes rejected {flag}"
        values = line(
            name, np.array(times), np.array(walls), f"success {success}/{len(poses)}{note}"
        )
        results.add("solve", name, success=int(success), restarts=restarts, **values)
    call_parts(methods, q0, waypoints, results)
    solve_parts(methods, poses, results)
    if args.json:
        results.write(args.json)


def call_parts(methods: dict, q0: np.ndarray, waypoints: list, results: Results) -> None:
    """Print where a peer's tracking call spends its time outside the library's clock.

    One more pass over the line per peer, with timers around the toolkit's found-rule
    (``_judge.answer``: the answer measured, after every library call) and the
    guard's checks of the call (the target's before the search; the result's, made only when
    the found-rule did not find it), and a compiled call of nothing (``all_finite`` of 7
    numbers) made twice right after the library's call: its first median against its second
    shows what the code after a library call pays for running cold (caches and predictors
    filled by the library's own work); and, in a pass of its own, the first thing the guard
    does with a target (Pinocchio's SE3 to a 4x4) right after the library's call and again.
    """
    from ssrms_compare.methods._guard_kernel import all_finite

    peers = {name: method for name, method in methods.items() if hasattr(method, "_judge")}
    if not peers:
        return
    print("tracking, where a peer's call goes outside the library's clock (medians per step):")
    for name, method in peers.items():
        parts: dict[str, list[float]] = {"judge": [], "cold": [], "warm": []}
        guard_s = [0.0]
        judge, guard = method._judge, method._guard
        answer, guard_target, guard_result = judge.answer, guard.target, guard.result

        def timed_answer(target, q, *rest, answer=answer, parts=parts):
            started = time.perf_counter()
            all_finite(q)
            parts["cold"].append(time.perf_counter() - started)
            started = time.perf_counter()
            all_finite(q)
            parts["warm"].append(time.perf_counter() - started)
            started = time.perf_counter()
            verdict = answer(target, q, *rest)
            parts["judge"].append(time.perf_counter() - started)
            return verdict

        def timed_target(*arguments, guard_target=guard_target, guard_s=guard_s):
            started = time.perf_counter()
            homogeneous = guard_target(*arguments)
            guard_s[0] += time.perf_counter() - started
            return homogeneous

        def timed_result(*arguments, guard_result=guard_result, guard_s=guard_s):
            started = time.perf_counter()
            result = guard_result(*arguments)
            guard_s[0] += time.perf_counter() - started
            return result

        judge.answer, guard.target, guard.result = timed_answer, timed_target, timed_result
        guards = []
        try:
            method.reset(q0)
            for target in waypoints:
                guard_s[0] = 0.0
                method.step(target, DT_S)
                guards.append(guard_s[0])
        finally:
            del judge.answer, guard.target, guard.result  # the class's methods again
        us = {key: 1e6 * float(np.median(value)) for key, value in parts.items()}
        us["guard"] = 1e6 * float(np.median(guards))
        us["se3_cold"], us["se3_warm"] = _se3_after_library(method, q0, waypoints)
        print(
            f"  {name:<15} found-rule {us['judge']:6.1f} us  guard {us['guard']:6.1f} us  "
            f"a compiled no-op right after the library {us['cold']:6.2f} us, "
            f"then again {us['warm']:6.2f} us; the target's 4x4 from Pinocchio right after "
            f"the library {us['se3_cold']:6.2f} us, then again {us['se3_warm']:6.2f} us"
        )
        results.add(
            "call_parts",
            name,
            judge_us=us["judge"],
            guard_us=us["guard"],
            cold_noop_us=us["cold"],
            warm_noop_us=us["warm"],
            cold_se3_us=us["se3_cold"],
            warm_se3_us=us["se3_warm"],
        )


def solve_parts(methods: dict, poses: list, results: Results) -> None:
    """Print what a peer's ``solve`` spends outside the library's clock on its checks.

    One more pass over the poses per peer, with timers around the found-rule (summed over the
    solve's searches) and the guard's checks (the target and seed's in one compiled call before
    the search; the result's, made only when the found-rule did not find it).
    """
    peers = {name: method for name, method in methods.items() if hasattr(method, "_judge")}
    if not peers:
        return
    print("solve, what a peer's checks take outside the library's clock (medians per solve):")
    for name, method in peers.items():
        spent = {"judge": 0.0, "guard": 0.0}
        judge, guard = method._judge, method._guard
        originals = {"answer": judge.answer}
        originals.update(target_and_seed=guard.target_and_seed, result=guard.result)

        def timer(function, key, spent=spent):
            def timed(*arguments):
                started = time.perf_counter()
                value = function(*arguments)
                spent[key] += time.perf_counter() - started
                return value

            return timed

        judge.answer = timer(originals["answer"], "judge")
        guard.target_and_seed = timer(originals["target_and_seed"], "guard")
        guard.result = timer(originals["result"], "guard")
        overheads, judges, guards = [], [], []
        try:
            for target in poses:
                spent["judge"] = spent["guard"] = 0.0
                started = time.perf_counter()
                result = method.solve(target, THETA_INI)
                overheads.append(time.perf_counter() - started - result.solve_time_s)
                judges.append(spent["judge"])
                guards.append(spent["guard"])
        finally:
            del judge.answer, guard.target_and_seed, guard.result  # the class's methods again
        us = {
            key: 1e6 * float(np.median(values))
            for key, values in (("call", overheads), ("judge", judges), ("guard", guards))
        }
        print(
            f"  {name:<15} call - solve {us['call']:6.1f} us  found-rule {us['judge']:6.1f} us  "
            f"guard {us['guard']:6.1f} us  (the timers' own cost included)"
        )
        results.add(
            "call_parts_solve",
            name,
            overhead_us=us["call"],
            judge_us=us["judge"],
            guard_us=us["guard"],
        )


def _se3_after_library(method, q0: np.ndarray, waypoints: list) -> tuple[float, float]:
    """Medians [us] of ``target.homogeneous`` right after the library's call, then at once.

    The first thing the guard does with a target (Pinocchio's SE3 to a numpy 4x4, through
    eigenpy), timed in a pass of its own so that nothing else runs before it.
    """
    judge = method._judge
    answer = judge.answer
    cold: list[float] = []
    warm: list[float] = []

    def timed(target, q, *rest):
        started = time.perf_counter()
        _ = target.homogeneous
        cold.append(time.perf_counter() - started)
        started = time.perf_counter()
        _ = target.homogeneous
        warm.append(time.perf_counter() - started)
        return answer(target, q, *rest)

    judge.answer = timed
    try:
        method.reset(q0)
        for target in waypoints:
            method.step(target, DT_S)
    finally:
        del judge.answer
    return 1e6 * float(np.median(cold)), 1e6 * float(np.median(warm))


if __name__ == "__main__":
    main()
