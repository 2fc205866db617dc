"""The run-directory format: ``FORMAT_VERSION`` and the columns of every file.

The layout and every column are fixed by ``docs/results_format.md`` (the contract between the
runner and the report); ``tests/test_results_format.py`` checks these lists against it.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "FORMAT_VERSION",
    "SOLVE_SUMMARY_COLUMNS",
    "SUMMARY_COLUMNS",
    "TRACE_COLUMNS",
    "WAYPOINT_COLUMNS",
    "steps_columns",
]

#: ``format`` of manifest.json.
FORMAT_VERSION = 1

#: Columns of summary.csv, in order (solve mode appends ``success_rate, iterations_median``).
SUMMARY_COLUMNS: tuple[str, ...] = (
    "method",
    "n_steps",
    "found_rate",
    "pos_err_max_mm",
    "pos_err_mean_mm",
    "pos_err_rms_mm",
    "rot_err_max_deg",
    "rot_err_mean_deg",
    "step_time_median_us",
    "step_time_p95_us",
    "step_time_max_us",
    "collisions",
    "min_clearance_m",
    "max_joint_jump_rad",
    "manipulability_min",
    "limit_margin_min_rad",
    "branch_switches",
)
SOLVE_SUMMARY_COLUMNS: tuple[str, ...] = ("success_rate", "iterations_median")

WAYPOINT_COLUMNS: tuple[str, ...] = ("step", "t", "x", "y", "z", "qw", "qx", "qy", "qz")
TRACE_COLUMNS: tuple[str, ...] = ("step", "t", "generation", "best_fitness")


def steps_columns(n_joints: int, extras: Sequence[str] = (), solve: bool = False) -> list[str]:
    """Columns of ``steps/<method>.csv``: the fixed ones, ``success`` in solve mode, extras."""
    return [
        "step",
        "t",
        *(f"q{i}" for i in range(1, n_joints + 1)),
        "pos_err_x_m",
        "pos_err_y_m",
        "pos_err_z_m",
        "pos_err_m",
        "rot_err_rad",
        "step_time_s",
        "iterations",
        "found",
        "min_clearance_m",
        "manipulability",
        "limit_margin_rad",
        "joint_jump_rad",
        "eo_x",
        "eo_y",
        "eo_z",
        *(["success"] if solve else []),
        *(f"extra_{key}" for key in extras),
    ]
