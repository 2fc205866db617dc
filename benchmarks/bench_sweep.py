"""Sweep scaling: the same sweep on 1 and 2 workers, local process pool and Dask LocalCluster.

The sweep: the paper's dynamic-obstacles case (2,000 waypoints) with ``ik-han`` and
``ik-han-grid``, IK-HAN's swarm size over {5, 10, 15, 25} x ``--seeds`` (2): 8 runs of about
1.3 s (``--quick``: the quick case, 0.3 s a run). Every configuration runs the whole sweep into
a fresh directory; the repeats go through all configurations in turn, so that a burst of other
work on the machine hits them alike. Printed per configuration, the median and the minimum
over ``--repeat`` (3) (the minimum is the least disturbed by other processes):

* ``wall``: the whole :func:`run_sweep`, starting the pool or cluster included;
* ``start``: starting the pool or cluster and loading the kernels in every worker
  (manifest ``executor_start_s``; ``local`` with 1 worker runs in this process);
* ``runs``: ``wall - start``, the time the runs took (median and minimum);
* ``per run``: ``runs x workers / number of runs``, the time of one run on one worker;

and the speedups of 2 workers over 1 of the same executor, on ``runs``. The load average
before and after is printed: other processes on the machine distort every figure.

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
    parser.add_argument("--quick", action="store_true", help="the quick case (dt = 0.5 s)")
    parser.add_argument("--seeds", type=int, default=2, help="seeds per point (default 2)")
    parser.add_argument("--repeat", type=int, default=3, help="repeats of every configuration")
    args = parser.parse_args()
    base = "quick/dynamic_obstacles" if args.quick else "dynamic_obstacles"
    seeds = args.seeds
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
        configurations = [
            (executor, workers) for executor in ("local", "dask") for workers in (1, 2)
        ]
        measured: dict[tuple[str, int], list[tuple[float, float]]] = {c: [] for c in configurations}
        for _ in range(args.repeat):
            for executor, workers in configurations:
                measured[executor, workers].append(measure(spec, executor, workers, work))
        print()
        print(
            "| executor | workers | wall [s] | start [s] | runs [s] | runs, min [s] | per run [s] |"
        )
        print("|---|---:|---:|---:|---:|---:|---:|")
        runs: dict[tuple[str, int], tuple[float, float]] = {}
        for (executor, workers), values in measured.items():
            wall = statistics.median(w for w, _ in values)
            start = statistics.median(s for _, s in values)
            runs[executor, workers] = (
                statistics.median(w - s for w, s in values),
                min(w - s for w, s in values),
            )
            median, best = runs[executor, workers]
            print(
                f"| {executor} | {workers} | {wall:.2f} | {start:.2f} | {median:.2f} | "
                f"{best:.2f} | {median / n_runs * workers:.3f} |"
            )
        print()
        for executor in ("local", "dask"):
            (median1, best1), (median2, best2) = runs[executor, 1], runs[executor, 2]
            print(
                f"{executor}: speedup of 2 workers over 1 (runs): median {median1 / median2:.2f}x, "
                f"min {best1 / best2:.2f}x"
            )
    print(f"load average after:  {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
