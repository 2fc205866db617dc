"""ik-locked (one joint locked, EAIK's 6R closed form) beside ik-han, in one run.

Run from the repository root::

    python benchmarks/bench_ik_locked.py            # about 3 minutes on 2 cores
    python benchmarks/bench_ik_locked.py --quick    # fewer poses
    python benchmarks/bench_ik_locked.py --json paper_figs/bench_ik_locked.json  # the medians

What is measured (both parametrisations of the redundancy with the same fitness, PSO and grid):

* **Time and accuracy on the free-motion path** (Section V-A, 350 waypoints, dt = 0.1 s, from
  the experiments' start): per-step ``solve_time_s`` median / p95 and the ``step()`` call, the
  worst FK error, the largest joint step, branch switches.
* **Random poses**: FK of uniform random q within the limits, ``solve`` from a seed 0.05 rad
  (normal, per joint) away: found fraction, worst FK error, time median.
* **Reachable fraction** on random poses: the fraction of a full turn of the locked joint where
  the 6R sub-arm has an exact solution within the limits, against the fraction of the azimuth
  circle of e_o where some branch of the closed form has one (both sampled at 360 points).
* **Joint jumps at 6R singularities**: for random poses, the redundancy parameter swept over a
  full turn in 1,440 steps (0.25 deg) while following one solution (the nearest to the
  previous; for ik-han the true configuration's branch): the largest joint change per sweep
  step where a solution exists on both sides. A jump > 0.5 rad is where the followed solution
  passes a singularity (solutions merge and the nearest one is on the other sheet).
"""

from __future__ import annotations

import argparse
import math
import time
from importlib import metadata

import numpy as np
import pinocchio as pin
from _results import Results  # benchmarks/_results.py (the script's own directory)

from ssrms_compare import load_ssrms, make_method, pose_from_paper
from ssrms_compare.experiment.machine import machine_line
from ssrms_compare.experiment.trajectories import interpolate_pose
from ssrms_compare.ik_han.geometry import branch_of, elbow_circle, solve_branch
from ssrms_compare.ik_han.queries import nearest_configuration
from ssrms_compare.methods.ik_locked import Locked6R
from ssrms_compare.model.paper import THETA_INI, X_INI

X_TARGET = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
DT_S = 0.1
TWO_PI = 2.0 * math.pi
VARIANTS = (
    ("ik-han", "ik-han", {}),
    ("ik-han-grid", "ik-han-grid", {}),
    ("ik-locked q1", "ik-locked", {"locked_joint": 1}),
    ("ik-locked-grid q1", "ik-locked-grid", {"locked_joint": 1}),
    ("ik-locked q7", "ik-locked", {"locked_joint": 7}),
    ("ik-locked-grid q7", "ik-locked-grid", {"locked_joint": 7}),
)


def wrapped(a):
    """Angles wrapped into [-pi, pi)."""
    return np.remainder(np.asarray(a) + math.pi, TWO_PI) - math.pi


def pose_errors(robot, q, target) -> tuple[float, float]:
    error = pin.log6(robot.fk(q).actInv(target)).vector
    return float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))


def free_motion(robot, methods, results: Results) -> None:
    start = pose_from_paper(X_INI, normalize=True)
    end = pose_from_paper(X_TARGET, normalize=True)
    n = round(35.0 / DT_S)
    path = [interpolate_pose(start, end, k / n) for k in range(1, n + 1)]
    q0 = wrapped(nearest_configuration(robot, start, np.array(THETA_INI)))
    print(f"\nFree-motion path: {len(path)} waypoints, dt = {DT_S} s (one timed pass)")
    print(
        f"{'variant':20s} {'found':>6s} {'median us':>10s} {'p95 us':>9s} {'step() us':>10s} "
        f"{'pos err m':>9s} {'rot err':>9s} {'max step rad':>12s} {'switches':>8s}"
    )
    for label, method in methods.items():
        method.reset(q0)
        for target in path[:20]:  # warm-up
            method.step(target, DT_S)
        method.reset(q0)
        times, wall, steps, found, switches = [], [], [], 0, 0
        worst = [0.0, 0.0]
        q_prev = q0
        for target in path:
            clock = time.perf_counter()
            result = method.step(target, DT_S)
            wall.append(time.perf_counter() - clock)
            times.append(result.solve_time_s)
            found += result.found
            switches += bool(result.extras.get("branch_switch"))
            worst = [
                max(w, e) for w, e in zip(worst, pose_errors(robot, result.q, target), strict=True)
            ]
            steps.append(float(np.max(np.abs(result.q - q_prev))))
            q_prev = result.q
        t_us = np.asarray(times) * 1e6
        results.add(
            "free_motion_step", label, step_us=float(np.median(t_us)),
            p95_us=float(np.percentile(t_us, 95)), call_us=float(np.median(wall) * 1e6),
            found_rate=found / len(path), max_step_rad=max(steps),
        )  # fmt: skip
        print(
            f"{label:20s} {found / len(path):6.3f} {np.median(t_us):10.1f} "
            f"{np.percentile(t_us, 95):9.1f} {np.median(wall) * 1e6:10.1f} {worst[0]:9.1e} "
            f"{worst[1]:9.1e} {max(steps):12.4f} {switches:8d}"
        )


def random_poses(robot, methods, n: int, rng, results: Results) -> None:
    qs = [robot.random_q(rng) for _ in range(n)]
    seeds = [q + rng.normal(0.0, 0.05, 7) for q in qs]
    print(f"\nRandom poses: {n}, solve() from seeds 0.05 rad away")
    print(f"{'variant':20s} {'found':>7s} {'pos err m':>9s} {'rot err':>9s} {'median us':>10s}")
    for label, method in methods.items():
        found, times, worst = 0, [], [0.0, 0.0]
        for q, seed in zip(qs, seeds, strict=True):
            target = robot.fk(q)
            result = method.solve(target, seed)
            times.append(result.solve_time_s)
            if result.found:
                errors = pose_errors(robot, result.q, target)
                worst = [max(w, e) for w, e in zip(worst, errors, strict=True)]
                found += max(errors) < 1e-9
        results.add(
            "random_solve", label, solve_us=float(np.median(times) * 1e6), found_rate=found / n
        )
        print(
            f"{label:20s} {found / n:7.4f} {worst[0]:9.1e} {worst[1]:9.1e} "
            f"{np.median(times) * 1e6:10.1f}"
        )


def _within_limits(robot, q) -> bool:
    """Some representation of every angle within the limits."""
    lo, hi = robot.lower_rad, robot.upper_rad
    base = wrapped(q)
    return all(any(lo[i] <= base[i] + k * TWO_PI <= hi[i] for k in (-1, 0, 1)) for i in range(7))


def reachable_fractions(robot, n: int, rng, samples: int = 360) -> None:
    arms = {1: Locked6R(robot, 0), 7: Locked6R(robot, 6)}
    grid = -math.pi + TWO_PI * np.arange(samples) / samples
    fractions: dict[str, list[float]] = {"q1 locked": [], "q7 locked": [], "azimuth": []}
    for _ in range(n):
        target = robot.fk(robot.random_q(rng))
        H = np.ascontiguousarray(target.homogeneous)
        for joint, arm in arms.items():
            ok = 0
            for t in grid:
                solutions, exact = arm.solve(H, t)
                ok += any(
                    _within_limits(robot, np.where(np.arange(7) == joint - 1, t, q))
                    for q in solutions[exact]
                )
            fractions[f"q{joint} locked"].append(ok / samples)
        circle = elbow_circle(robot, target)
        ok = 0
        for phi in grid:
            e_o = circle.orientation(phi)
            ok += any(
                q is not None and _within_limits(robot, q)
                for q, _ in (solve_branch(robot, target, e_o, b) for b in range(8))
            )
        fractions["azimuth"].append(ok / samples)
    print(f"\nReachable fraction of the redundancy parameter, {n} random poses, {samples} samples")
    print(f"{'parameter':12s} {'mean':>6s} {'median':>7s} {'min':>6s} {'= 1':>6s}")
    for name, values in fractions.items():
        v = np.asarray(values)
        print(
            f"{name:12s} {v.mean():6.3f} {np.median(v):7.3f} {v.min():6.3f} "
            f"{np.mean(v == 1.0):6.3f}"
        )


def _sweep_jumps(solutions_at, q_start, samples: int) -> tuple[float, int]:
    """Follow the nearest solution over a sweep; the largest jump and the count > 0.5 rad."""
    q = q_start
    worst, jumps = 0.0, 0
    for k in range(1, samples + 1):
        candidates = solutions_at(k)
        if not candidates:
            return worst, jumps  # the solution set ends: no jump to measure across the gap
        gaps = [float(np.max(np.abs(wrapped(c - q)))) for c in candidates]
        j = int(np.argmin(gaps))
        worst = max(worst, gaps[j])
        jumps += gaps[j] > 0.5
        q = candidates[j]
    return worst, jumps


def singular_jumps(robot, n: int, rng, samples: int = 1440) -> None:
    step = TWO_PI / samples
    results: dict[str, list[tuple[float, int]]] = {"q1 locked": [], "q7 locked": [], "azimuth": []}
    arms = {1: Locked6R(robot, 0), 7: Locked6R(robot, 6)}
    for _ in range(n):
        q_true = robot.random_q(rng)
        target = robot.fk(q_true)
        H = np.ascontiguousarray(target.homogeneous)
        for joint, arm in arms.items():
            i = joint - 1

            def at(k, arm=arm, i=i, q_true=q_true, H=H):
                t = q_true[i] + k * step
                solutions, exact = arm.solve(H, t)
                return [np.where(np.arange(7) == i, t, q) for q in solutions[exact]]

            results[f"q{joint} locked"].append(_sweep_jumps(at, q_true, samples))
        circle = elbow_circle(robot, target)
        branch = branch_of(robot, q_true)
        phi0 = circle.azimuth(robot.elbow_orientation(q_true))

        def on_branch(k, circle=circle, branch=branch, phi0=phi0, target=target):
            q, _ = solve_branch(robot, target, circle.orientation(phi0 + k * step), branch)
            return [] if q is None else [q]

        results["azimuth"].append(_sweep_jumps(on_branch, q_true, samples))
    print(f"\nJoint jumps while sweeping the parameter ({n} random poses, {samples} steps/turn)")
    print(
        f"{'parameter':12s} {'poses with a jump > 0.5 rad':>28s} {'jumps':>6s} {'largest rad':>11s}"
    )
    for name, rows in results.items():
        worst = np.array([r[0] for r in rows])
        counts = np.array([r[1] for r in rows])
        print(f"{name:12s} {np.mean(counts > 0):28.3f} {counts.sum():6d} {worst.max():11.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer poses")
    parser.add_argument("--json", metavar="PATH", help="write the medians, machine and date")
    args = parser.parse_args()
    results = Results("bench_ik_locked", {"quick": args.quick})
    robot = load_ssrms()
    print(f"{machine_line('numpy', 'numba', 'pinocchio')}, eaik {metadata.version('eaik')}")
    methods = {label: make_method(name, robot, **opts) for label, name, opts in VARIANTS}
    rng = np.random.default_rng(2026)
    free_motion(robot, methods, results)
    random_poses(robot, methods, 60 if args.quick else 300, rng, results)
    if args.json:  # the timings; the studies below print only
        results.write(args.json)
    reachable_fractions(robot, 20 if args.quick else 100, rng)
    singular_jumps(robot, 10 if args.quick else 50, rng)


if __name__ == "__main__":
    main()
