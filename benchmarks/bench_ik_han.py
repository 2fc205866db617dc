"""IK-HAN: time per step, PSO against the grid optimum, accuracy, and 10,000 random poses.

Run from the repository root::

    python benchmarks/bench_ik_han.py                      # about a minute on 2 cores
    python benchmarks/bench_ik_han.py --figures docs/figures   # also the PNGs of docs/ik_han.md
    python benchmarks/bench_ik_han.py --quick              # fewer repeats and poses
    python benchmarks/bench_ik_han.py --json paper_figs/bench_ik_han.json  # and every figure

What is measured:

* **Time per step**: the paper's free-motion path (Section V-A: x_ini to x_t, position linear,
  orientation by slerp, 35 s at dt = 0.1 s, 350 waypoints) from the exact solution of x_ini
  nearest theta_ini (3.5e-3 rad from theta_ini in the paper frame; the experiments start at
  theta_ini itself, whose FK is 0.9 mm from x_ini), tracked
  ``--repeats`` times after one untimed warm-up pass (>= 1000 timed steps). The time is each
  step's ``solve_time_s``, the method's own work as the base class measures it with
  ``time.perf_counter`` (the random numbers, the compiled search, building the result).
  X2 rows add two spheres: ``s1`` of the static-obstacle case (on the elbow's path) and
  ``b1`` of the paper, both r = 0.1 m.
* **PSO against the grid**: at every step of the PSO's own run, the grid solves the same
  problem (same target, previous configuration, branch and azimuth reference); the relative
  miss is ``(F_pso - F_grid) / F_grid``. Also on 2,000 random poses solved from nearby seeds.
  The convergence index of eq. (52) uses the grid optimum as Gamma^opt.
* **Random poses**: 10,000 FK of uniform random configurations within limits, solved by
  :func:`ssrms_compare.methods.han.solve_batch` from independent random seeds; success is
  ``found`` with FK within 1e-9 m and 1e-9 rad.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pinocchio as pin
from _results import Results  # benchmarks/_results.py (the script's own directory)

from ssrms_compare import SphereObstacle, load_ssrms, make_method, pose_from_paper
from ssrms_compare.experiment.machine import machine_line
from ssrms_compare.experiment.trajectories import interpolate_pose
from ssrms_compare.ik_han.queries import nearest_configuration
from ssrms_compare.methods.han import solve_batch
from ssrms_compare.model.paper import THETA_INI as PAPER_THETA_INI
from ssrms_compare.model.paper import X_INI

X_TARGET = [0.625, 0.255, -3.422, 0, 0.5299, -0.848, 0]
THETA_INI = np.array(PAPER_THETA_INI)
DT_S = 0.1
OBSTACLES = (
    SphereObstacle((-0.714, 0.129, -1.725), 0.1, "s1"),
    SphereObstacle((-1.2297, 0.1267, -1.205), 0.1, "b1"),
)
ALL_TASKS = ("X1", "X2", "X3", "X4")

#: row -> (method, options, obstacles?, target median [us])
VARIANTS: dict[str, tuple[str, dict, bool, float]] = {
    "ik-han X1+X3+X4": ("ik-han", {}, False, 50.0),
    "ik-han X1..X4 exact, 2 obstacles": ("ik-han", {"tasks": ALL_TASKS}, True, 100.0),
    "ik-han X1..X4 paper, 2 obstacles": (
        "ik-han",
        {"tasks": ALL_TASKS, "obstacle_model": "paper"},
        True,
        100.0,
    ),
    "ik-han-grid X1+X3+X4": ("ik-han-grid", {}, False, 500.0),
    "ik-han-grid X1..X4 exact, 2 obstacles": ("ik-han-grid", {"tasks": ALL_TASKS}, True, 500.0),
}


def machine() -> str:
    """The machine and the versions that shape the timings, in one line."""
    return machine_line("numpy", "numba", "pinocchio")


def free_motion_path() -> list[pin.SE3]:
    start = pose_from_paper(X_INI, normalize=True)
    end = pose_from_paper(X_TARGET, normalize=True)
    n = round(35.0 / DT_S)
    return [interpolate_pose(start, end, k / n) for k in range(1, n + 1)]


def experiment_start(robot) -> np.ndarray:
    """The exact x_ini solution nearest theta_ini, wrapped to [-pi, pi)."""
    nearest = nearest_configuration(robot, pose_from_paper(X_INI, normalize=True), THETA_INI)
    return np.remainder(nearest + math.pi, 2.0 * math.pi) - math.pi


def pose_errors(robot, q: np.ndarray, target: pin.SE3) -> tuple[float, float]:
    reached = robot.fk(q)
    return (
        float(np.linalg.norm(reached.translation - target.translation)),
        float(np.linalg.norm(pin.log3(reached.rotation.T @ target.rotation))),
    )


# ---------------------------------------------------------------------------- timing
def time_variants(robot, q0, path, repeats: int) -> dict[str, dict]:
    rows = {}
    for label, (name, options, with_obstacles, target_us) in VARIANTS.items():
        method = make_method(name, robot, obstacles=OBSTACLES if with_obstacles else (), **options)
        method.reset(q0)
        for target in path:  # warm-up pass, untimed
            method.step(target, DT_S)
        times, wall, active, found = [], [], 0, 0
        worst_position = worst_rotation = 0.0
        for _ in range(repeats):
            method.reset(q0)
            for target in path:
                clock = time.perf_counter()
                result = method.step(target, DT_S)
                wall.append(time.perf_counter() - clock)
                times.append(result.solve_time_s)
                found += result.found
                active += bool(result.extras.get("x2_active"))
                position, rotation = pose_errors(robot, result.q, target)
                worst_position = max(worst_position, position)
                worst_rotation = max(worst_rotation, rotation)
        times_us = np.asarray(times) * 1e6
        rows[label] = {
            "steps": len(times),
            "median_us": float(np.median(times_us)),
            "p95_us": float(np.percentile(times_us, 95)),
            "max_us": float(np.max(times_us)),
            "step_call_median_us": float(np.median(wall) * 1e6),
            "target_us": target_us,
            "found_rate": found / len(times),
            "x2_active_rate": active / len(times),
            "pos_err_max_m": worst_position,
            "rot_err_max_rad": worst_rotation,
            "times_us": times_us,
        }
    return rows


# ---------------------------------------------------------------------------- PSO vs grid
def pso_against_grid_on_path(robot, q0, path) -> dict:
    pso = make_method("ik-han", robot)
    grid = make_method("ik-han-grid", robot)
    pso.reset(q0)
    misses, histories, optima, joint_gaps = [], [], [], []
    for target in path:
        q_prev = pso.q
        result = pso.step(target, DT_S)
        grid.reset(q_prev)  # the same problem: target, q_prev (branch, reference, X1)
        reference = grid.step(target, DT_S)
        f_pso, f_grid = result.extras["fitness"], reference.extras["fitness"]
        misses.append((f_pso - f_grid) / f_grid)
        histories.append(result.extras["fitness_history"])
        optima.append(f_grid)
        joint_gaps.append(float(np.max(np.abs(result.q - reference.q))))
    return {
        "relative_miss": np.asarray(misses),
        "histories": np.asarray(histories),
        "optima": np.asarray(optima),
        "joint_gap_rad": np.asarray(joint_gaps),
    }


def pso_against_grid_on_random_poses(robot, count: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower_rad, robot.upper_rad, (count, 7))
    seeds = qs + rng.normal(0.0, 0.05, qs.shape)
    targets = np.array([robot.fk(q).homogeneous for q in qs])
    grid = solve_batch(robot, targets, seeds, method="ik-han-grid")
    pso = solve_batch(robot, targets, seeds, method="ik-han")
    both = grid.found & pso.found
    return {"relative_miss": (pso.fitness[both] - grid.fitness[both]) / grid.fitness[both]}


def miss_summary(relative_miss: np.ndarray) -> str:
    m = relative_miss
    return (
        f"n = {m.size}: miss > 1e-6 in {np.mean(m > 1e-6):.1%}, > 1e-3 in {np.mean(m > 1e-3):.1%}, "
        f"> 1e-2 in {np.mean(m > 1e-2):.1%}; median {np.median(m):.2e}, "
        f"p95 {np.percentile(m, 95):.2e}, max {np.max(m):.2e}; "
        f"grid never worse: {bool(np.all(m >= -1e-12))}"
    )


def add_row(results: Results, section: str, label: str, **values) -> None:
    """A ``--json`` row: times [us] as :meth:`Results.add` rounds them (to 1e-3 us), every other
    float to 4 significant figures (errors of 1e-15 m, fractions, relative misses)."""
    results.add(section, label, **{k: v for k, v in values.items() if k.endswith("_us")})
    for key, value in values.items():
        if not key.endswith("_us"):
            results.rows[-1][key] = float(f"{value:.4g}") if isinstance(value, float) else value


def miss_fields(relative_miss: np.ndarray) -> dict[str, float | int | bool]:
    """:func:`miss_summary` as ``--json`` fields (fractions [-], relative misses [-])."""
    m = relative_miss
    return {
        "solves": int(m.size),
        "miss_above_1e-6": float(np.mean(m > 1e-6)),
        "miss_above_1e-3": float(np.mean(m > 1e-3)),
        "miss_above_1e-2": float(np.mean(m > 1e-2)),
        "miss_median": float(np.median(m)),
        "miss_p95": float(np.percentile(m, 95)),
        "miss_max": float(np.max(m)),
        "grid_never_worse": bool(np.all(m >= -1e-12)),
    }


def convergence_index(histories: np.ndarray, optima: np.ndarray) -> np.ndarray:
    """Eq. (52), c_g = (F_g - F_opt) / (F_0 - F_opt), with the grid optimum as F_opt."""
    span = histories[:, :1] - optima[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        c = (histories - optima[:, None]) / span
    return c[np.all(np.isfinite(histories), axis=1) & (span[:, 0] > 0)]


# ---------------------------------------------------------------------------- random poses
def random_poses(robot, count: int, seed: int) -> dict[str, dict]:
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower_rad, robot.upper_rad, (count, 7))
    seeds = rng.uniform(robot.lower_rad, robot.upper_rad, (count, 7))
    targets = np.array([robot.fk(q).homogeneous for q in qs])
    out = {}
    for method in ("ik-han-grid", "ik-han"):
        solve_batch(robot, targets[:10], seeds[:10], method=method)  # compile / load, untimed
        batch = solve_batch(robot, targets, seeds, method=method)
        position = np.full(count, np.inf)
        rotation = np.full(count, np.inf)
        for i in np.flatnonzero(batch.found):
            position[i], rotation[i] = pose_errors(robot, batch.q[i], pin.SE3(targets[i]))
        success = batch.found & (position <= 1e-9) & (rotation <= 1e-9)
        out[method] = {
            "success_rate": float(np.mean(success)),
            "pos_err_max_m": float(np.max(position[batch.found])),
            "rot_err_max_rad": float(np.max(rotation[batch.found])),
            "branch_switch_rate": float(np.mean(batch.branch_switch)),
            "time_per_pose_us": batch.solve_time_s / count * 1e6,
        }
    return out


# ---------------------------------------------------------------------------- figures
def write_figures(directory: str, timing: dict, on_path: dict, on_random: dict) -> None:
    from ssrms_compare.report.figures import new_figure, readable_log_axis, save_figure

    fig = new_figure(7.0, 3.6)
    ax = fig.subplots()
    for label, row in timing.items():
        values = np.sort(row["times_us"])
        ax.plot(values, np.arange(1, values.size + 1) / values.size, label=label)
    ax.set_xscale("log")
    readable_log_axis(ax, "x")
    ax.set_xlabel("time per step [us] (solve_time_s)")
    ax.set_ylabel("fraction of steps [-]")
    ax.set_title("IK-HAN step time, free-motion path")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    print("  wrote", save_figure(fig, f"{directory}/ik_han_step_time.png"))

    c = convergence_index(on_path["histories"], on_path["optima"])
    generations = np.arange(c.shape[1])
    fig = new_figure(7.0, 3.6)
    ax = fig.subplots()
    ax.fill_between(
        generations,
        np.percentile(c, 5, axis=0),
        np.percentile(c, 95, axis=0),
        alpha=0.3,
        label="5-95 %",
    )
    ax.plot(generations, np.median(c, axis=0), "o-", label="median")
    ax.axhline(0.002, color="k", lw=0.8, ls="--", label="0.2 % (the paper's claim after g = 12)")
    ax.set_yscale("symlog", linthresh=1e-4)
    ax.set_ylim(0.0, 1.5)
    ax.set_xlabel("generation g [-]")
    ax.set_ylabel("convergence index c_g, eq. (52) [-]")
    ax.set_title(f"PSO convergence on the free-motion path ({c.shape[0]} steps)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    print("  wrote", save_figure(fig, f"{directory}/ik_han_convergence.png"))

    fig = new_figure(7.0, 3.6)
    ax = fig.subplots()
    for label, misses in (
        ("free-motion path (tracking)", on_path["relative_miss"]),
        ("random poses, seeds 0.05 rad away", on_random["relative_miss"]),
    ):
        values = np.sort(np.maximum(misses, 1e-16))
        ax.plot(values, np.arange(1, values.size + 1) / values.size, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("relative miss of the PSO, (F_pso - F_grid) / F_grid [-]")
    ax.set_ylabel("fraction of solves [-]")
    ax.set_title("PSO (15 x 15) against the grid optimum, tasks X1+X3+X4")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    print("  wrote", save_figure(fig, f"{directory}/ik_han_pso_vs_grid.png"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed passes of the path")
    parser.add_argument("--poses", type=int, default=10_000, help="random reachable poses")
    parser.add_argument("--quick", action="store_true", help="1 repeat, 1000 poses")
    parser.add_argument("--figures", default=None, help="directory for the PNG figures")
    parser.add_argument("--json", metavar="PATH", help="write the figures, machine and date")
    args = parser.parse_args()
    repeats = 1 if args.quick else args.repeats
    poses = 1000 if args.quick else args.poses
    results = Results("bench_ik_han", {"repeats": repeats, "poses": poses, "quick": args.quick})

    print("machine:", machine())
    robot = load_ssrms()
    path = free_motion_path()
    q0 = experiment_start(robot)
    print(f"free-motion path: {len(path)} waypoints, start {np.round(q0, 6).tolist()}")

    print(f"\ntime per step ({repeats} x {len(path)} timed steps after a warm-up pass)")
    print(f"  {'variant':<40} {'median':>8} {'p95':>8} {'max':>8} {'step()':>8}  target")
    timing = time_variants(robot, q0, path, repeats)
    for label, row in timing.items():
        verdict = "ok" if row["median_us"] <= row["target_us"] else "MISSED"
        add_row(
            results, "free_motion_step", label, step_us=row["median_us"], p95_us=row["p95_us"],
            call_us=row["step_call_median_us"], target_us=row["target_us"],
            found_rate=row["found_rate"], max_us=row["max_us"], steps=row["steps"],
            x2_active_rate=row["x2_active_rate"], pos_err_max_m=row["pos_err_max_m"],
            rot_err_max_rad=row["rot_err_max_rad"],
        )  # fmt: skip
        print(
            f"  {label:<40} {row['median_us']:8.1f} {row['p95_us']:8.1f} {row['max_us']:8.1f} "
            f"{row['step_call_median_us']:8.1f}  <= {row['target_us']:.0f} us {verdict}"
        )
    print("  [us]; step() is the whole call (input checks included) by the caller's clock")
    if args.json:  # the step times first; rewritten with the studies' rows at the end
        results.write(args.json)
    for label, row in timing.items():
        print(
            f"  {label:<40} found {row['found_rate']:.1%}, X2 active {row['x2_active_rate']:.1%}, "
            f"max errors {row['pos_err_max_m']:.1e} m {row['rot_err_max_rad']:.1e} rad"
        )

    print("\nPSO (15 particles x 15 iterations) against the grid optimum, tasks X1+X3+X4")
    on_path = pso_against_grid_on_path(robot, q0, path)
    print("  free-motion path:", miss_summary(on_path["relative_miss"]))
    gaps = on_path["joint_gap_rad"]
    print(
        f"  largest joint difference PSO vs grid: median {np.median(gaps):.2e} rad, "
        f"p95 {np.percentile(gaps, 95):.2e}, max {np.max(gaps):.2e}"
    )
    c = convergence_index(on_path["histories"], on_path["optima"])
    print(
        f"  convergence index (52) at g = 12: median {np.median(c[:, 12]):.2e}, "
        f"<= 0.2 % in {np.mean(c[:, 12] <= 0.002):.1%} of {c.shape[0]} steps; "
        f"at g = 15: median {np.median(c[:, 15]):.2e}"
    )
    on_random = pso_against_grid_on_random_poses(robot, 2000, seed=2)
    print("  random poses:", miss_summary(on_random["relative_miss"]))
    add_row(results, "pso_vs_grid", "free-motion path", **miss_fields(on_path["relative_miss"]),
        joint_gap_median_rad=float(np.median(gaps)),
        joint_gap_p95_rad=float(np.percentile(gaps, 95)), joint_gap_max_rad=float(np.max(gaps)),
        convergence_g12_median=float(np.median(c[:, 12])),
        convergence_g12_within_0p2pct=float(np.mean(c[:, 12] <= 0.002)),
        convergence_g15_median=float(np.median(c[:, 15])), convergence_steps=int(c.shape[0]),
    )  # fmt: skip
    add_row(results, "pso_vs_grid", "random poses", **miss_fields(on_random["relative_miss"]))

    print(f"\n{poses} random reachable poses, independent random seeds (solve_batch)")
    for method, row in random_poses(robot, poses, seed=1).items():
        add_row(results, "random_poses", method, poses=poses, **row)
        print(
            f"  {method:<12} solved to 1e-9: {row['success_rate']:.2%}, max errors "
            f"{row['pos_err_max_m']:.1e} m {row['rot_err_max_rad']:.1e} rad, branch switches "
            f"{row['branch_switch_rate']:.2%}, {row['time_per_pose_us']:.1f} us per pose"
        )

    if args.json:  # the step times and the studies' rows
        results.write(args.json)
    if args.figures:
        print("\nfigures")
        write_figures(args.figures, timing, on_path, on_random)


if __name__ == "__main__":
    main()
