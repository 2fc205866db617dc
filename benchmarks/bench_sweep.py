"""Sweep scaling: the same sweep on 1 and 2 workers, local process pool and Dask LocalCluster.

The sweep: the paper's dynamic-obstacles case (2,000 waypoints) with ``ik-han`` and
``ik-han-grid``, IK-HAN's swarm size over {5, 10, 15, 25} x 4 seeds: 16 runs of about 1 s
(``--quick``: the quick case, 8 runs). Every configuration runs the whole sweep into a fresh
directory. Printed per configuration (median over ``--repeat``):

* ``wall``: the whole :func:`run_sweep`, starting the pool or cluster included;
* ``start``: starting the pool or cluster and loading the kernels in every worker
  (manifest ``executor_start_s``; ``local`` with 1 worker runs in this process);
* ``runs``: ``wall - start``, the time the runs took;

and the speedups of 2 workers over 1 of the same executor. The load average before and after
is printed: other processes on the machine distort every figure.

Usage::

    python benchmarks/bench_sweep.py [--quick] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from ssrms_compare.experiment.machine import machine_line
from ssrms_compare.study.sweep import run_sweep

SPEC = """
[sweep]
description = "bench_sweep: IK-HAN swarm size x seeds"
base = "{base}"
methods = ["ik-han", "ik-han-grid"]
seeds = {seeds}

[grid]
"options.ik-han.particles" = [5, 10, 15, 25]
"""


def measure(spec: Path, executor: str, workers: int, work: Path) -> tuple[float, float]:
    """``(wall, start)`` [s] of one sweep into a new directory."""
    out = work / f"{executor}-{workers}-{time.monotonic_ns()}"
    clock = time.perf_counter()
    result = run_sweep(spec, out, executor=executor, workers=workers)
    wall = time.perf_counter() - clock
    assert len(result.done) > 0 and not result.failed, result.failed
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    return wall, float(manifest["executor_start_s"])


def main() -> None:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the quick case, 2 seeds (8 runs)")
    parser.add_argument("--repeat", type=int, default=1, help="repeat every configuration")
    args = parser.parse_args()
    base = "quick/dynamic_obstacles" if args.quick else "dynamic_obstacles"
    seeds = 2 if args.quick else 4
    try:
        from importlib.metadata import version

        dask = f", distributed {version('distributed')}"
    except ImportError:
        dask = ", distributed not installed"
    print(machine_line("numpy", "numba", "pinocchio") + dask)
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        work = Path(tmp)
        spec = work / "bench.toml"
        spec.write_text(SPEC.format(base=base, seeds=seeds), encoding="utf-8")
        n_runs = 4 * seeds
        print(f"sweep: {base}, ik-han + ik-han-grid, particles 5/10/15/25 x {seeds} seeds")
        print(f"       = {n_runs} runs; median of {args.repeat} repeat(s)")
        results: dict[tuple[str, int], tuple[float, float]] = {}
        for executor in ("local", "dask"):
            for workers in (1, 2):
                walls, starts = [], []
                for _ in range(args.repeat):
                    wall, start = measure(spec, executor, workers, work)
                    walls.append(wall)
                    starts.append(start)
                results[executor, workers] = (statistics.median(walls), statistics.median(starts))
        print()
        print("| executor | workers | wall [s] | start [s] | runs [s] | per run [s] |")
        print("|---|---:|---:|---:|---:|---:|")
        for (executor, workers), (wall, start) in results.items():
            runs = wall - start
            print(
                f"| {executor} | {workers} | {wall:.2f} | {start:.2f} | {runs:.2f} | "
                f"{runs / n_runs * workers:.3f} |"
            )
        print()
        for executor in ("local", "dask"):
            (wall1, start1), (wall2, start2) = results[executor, 1], results[executor, 2]
            runs_speedup = (wall1 - start1) / (wall2 - start2)
            print(
                f"{executor}: speedup 2 vs 1 workers: runs {runs_speedup:.2f}x, "
                f"wall (start included) {wall1 / wall2:.2f}x"
            )
    print(f"load average after:  {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
