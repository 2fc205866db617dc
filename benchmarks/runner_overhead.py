"""The runner's own cost per step: the one measurement (StepMeter) and writing steps/<method>.csv.

Run from the repository root::

    python benchmarks/runner_overhead.py

It measures, on the waypoints of the dynamic-obstacles case (2,000 waypoints, two obstacles)
and of the free motion (1,000, none), the time of StepMeter.measure and of the CSV writing
per step, over 5 repeats, and prints medians and the machine. The configurations measured are
those of dls from the start configuration of the paper cases (any method's would cost the same).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from ssrms_compare.experiment import load_config, load_robot, plan_experiment
from ssrms_compare.experiment.execute import run_method
from ssrms_compare.experiment.machine import machine_info
from ssrms_compare.experiment.metrics import StepMeter
from ssrms_compare.experiment.schema import StartConfig
from ssrms_compare.rundir.files import write_steps

REPO = Path(__file__).resolve().parents[1]
REPEATS = 5


def case(name: str):
    """The config with the explicit start of the smoke config (no nearest-solution start)."""
    config = load_config(REPO / "ssrms_compare" / "experiments" / f"{name}.toml")
    q0 = load_config(REPO / "ssrms_compare" / "experiments" / "smoke.toml").start.q0
    start = StartConfig(pose=config.start.pose, q0=q0)
    return config.replace(start=start, check_reachability=False, name=name)


def main() -> None:
    machine = machine_info()
    print(f"machine: {machine['cpu']}, {machine['cores']} cores, Python {machine['python']}")
    for name in ("free_motion", "dynamic_obstacles"):
        plan = plan_experiment(case(name), methods=["dls"])
        task = plan.tasks[0]
        outcome = run_method(task)
        robot = load_robot(task.robot)
        targets = [pin.SE3(T) for T in task.targets]
        n = len(targets)
        measure_s, write_s = [], []
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(REPEATS):
                meter = StepMeter(robot, task.obstacles)
                start = time.perf_counter()
                meter.measure(targets, outcome.qs, task.q_start)
                measure_s.append(time.perf_counter() - start)
                start = time.perf_counter()
                write_steps(Path(tmp) / "dls.csv", outcome, task, None)
                write_s.append(time.perf_counter() - start)
        dls_us = np.median(outcome.step_time_s) * 1e6
        print(
            f"{name:<18} {n:5d} steps, {len(task.obstacles)} obstacles: "
            f"measure {statistics.median(measure_s) / n * 1e6:6.1f} us/step, "
            f"steps CSV {statistics.median(write_s) / n * 1e6:6.1f} us/step "
            f"(dls's own step: median {dls_us:6.1f} us)"
        )


if __name__ == "__main__":
    main()
