"""Benchmark: the complexity study (paper Section V-C-2), printed as medians with the machine.

Usage (from the repository root)::

    PYTHONPATH=$PWD python benchmarks/complexity_study.py [--quick] [--out DIR] [--dofs N ...]

``--dofs 7 50 400 800`` measures other chain sizes than the study's (beyond 400 joints a
chain's ``pinocchio.Data`` needs n^3 x 8 x 4 bytes: 16 GB at n = 800; mind the memory).

Writes the study to DIR (default ``runs/complexity``) and prints the median time per step of
every measured point, the fitted log-log slopes and one verdict per method; for IK-HAN also
the fitness evaluations and floating-point operations of a step counted on its code path
(the study's ``han_counts.csv``).
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile

from ssrms_compare.experiment.machine import machine_info
from ssrms_compare.study import (
    ComplexitySettings,
    agreement_sentences,
    load_complexity,
    run_complexity_study,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the small grid of reproduce --quick")
    parser.add_argument("--out", default=None, help="results directory (default: a temp dir)")
    parser.add_argument("--dofs", type=int, nargs="+", help="numbers of joints of the chains")
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="complexity-")
    machine = machine_info()
    print(f"machine: {machine['cpu']}, {machine['cores']} cores, Python {machine['python']}")
    settings = ComplexitySettings.quick() if args.quick else ComplexitySettings()
    if args.dofs:
        settings = dataclasses.replace(settings, dofs=tuple(args.dofs))
    results = load_complexity(run_complexity_study(out, settings))
    for note in results.notes:
        print(f"note: {note}")
    if results.swarm:
        print(
            "\nIK-HAN, median time per step [us] (particles x iterations), the evaluations and "
            "operations counted on its code path (study/opcount.py), eq. (59):"
        )
        for row in results.swarm:
            count = results.han_count(row["particles"], row["iterations"])  # han_counts.csv
            if count is None:
                continue
            print(
                f"  {int(row['particles']):3d} x {int(row['iterations']):3d}: "
                f"{1e6 * row['step_time_median_s']:10.1f}  ({int(row['n_steps'])} steps)  "
                f"{count['evaluations']:6.0f} evaluations x {count['ops_per_evaluation']:5.1f} "
                f"op (closed form {count['closed_form_per_evaluation']:5.1f}), step "
                f"{count['step_ops']:9,.0f} op; eq. (59) {row['flops_eq59']:8.1f} flop"
            )
    for method in results.dof_methods():
        print(f"\n{method}, median time per step [us] against DOF:")
        for row in results.dof:
            if row["method"] == method:
                print(
                    f"  n = {int(row['dof']):3d}: {1e6 * row['step_time_median_s']:8.1f}  "
                    f"(p25 {1e6 * row['step_time_p25_s']:.1f}, p75 "
                    f"{1e6 * row['step_time_p75_s']:.1f}, iterations "
                    f"{row['iterations_median']:g})"
                )
    print()
    for sentence in agreement_sentences(results).values():
        print(sentence)
    print(f"\nresults in {out}")


if __name__ == "__main__":
    main()
