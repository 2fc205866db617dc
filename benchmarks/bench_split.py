"""Each method's tracking step split into kinematics, collision, linear algebra, search, rest.

Run from the repository root::

    python benchmarks/bench_split.py                 # prints the table, writes step_split.png
    python benchmarks/bench_split.py --steps 50 --png /tmp/split.png

The SSRMS free-motion line with the obstacles of the static case
(:func:`ssrms_compare.study.split.measure_split`); every method in its numpy reference
implementation and with its compiled kernels (``qp``: qpsolvers per step against the kept
OSQP instance), so the two rows of a method show what the implementation effort changes.
"""

from __future__ import annotations

import argparse

from ssrms_compare.experiment.machine import machine_line
from ssrms_compare.report.figures import step_split_figure
from ssrms_compare.report.figures.base import save_figure
from ssrms_compare.study.split import SPLIT_CATEGORIES, measure_split


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=150, help="timed steps per row")
    parser.add_argument("--png", default="step_split.png", help="the stacked-bar figure")
    args = parser.parse_args()
    print(f"machine: {machine_line('numpy', 'pinocchio', 'numba')}")
    rows = measure_split(steps=args.steps)
    print(f"  {'method':<20} {'mean':>8} " + " ".join(f"{c:>11}" for c in SPLIT_CATEGORIES))
    for row in rows:
        parts = " ".join(f"{1e6 * row[f'{c}_mean_s']:8.1f} us" for c in SPLIT_CATEGORIES)
        label = f"{row['method']} ({row['variant']})"
        print(f"  {label:<20} {1e6 * row['step_time_mean_s']:6.1f} us {parts}")
    han = next(r for r in rows if r["method"] == "ik-han")
    jpi = next(r for r in rows if r["method"] == "jpi" and r["variant"] == "compiled")
    print(
        f"IK-HAN : IK-JPI per step at equal effort: "
        f"{han['step_time_median_s'] / jpi['step_time_median_s']:.2f} "
        f"(paper: 2.917 : 3.6 ms = {2.917 / 3.6:.2f})"
    )
    save_figure(step_split_figure(rows), args.png)
    print(f"figure: {args.png}")


if __name__ == "__main__":
    main()
