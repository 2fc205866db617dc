"""``cases.csv``: one row per case and method of a ``reproduce``, for the docs' number blocks.

``reproduce`` writes it beside ``reproduce.json`` and ``reproduce --paper-figs`` copies it into
``paper_figs/``; ``scripts/docs_numbers.py`` builds the docs' per-case tables from it, so those
tables name the run they come from and cannot drift from it. Long format, one row per (case,
method), the columns of each run's ``summary.csv`` that the docs quote plus the method's wall
time from the run's manifest (``method_wall_time_s``).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path

from ssrms_compare.rundir.read import read_manifest, read_summary

__all__ = ["CASE_TABLE_COLUMNS", "case_table_rows", "write_case_table"]

#: The columns of ``cases.csv``: the run's name, then ``summary.csv``'s (as written), then the
#: method's wall time [s] (the manifest's ``method_wall_time_s``; empty when not recorded).
CASE_TABLE_COLUMNS: tuple[str, ...] = (
    "case",
    "method",
    "n_steps",
    "found_rate",
    "pos_err_max_mm",
    "rot_err_max_deg",
    "step_time_median_us",
    "max_joint_jump_rad",
    "min_clearance_m",
    "collisions",
    "method_wall_time_s",
)


def case_table_rows(runs: Sequence[tuple[str, Path]]) -> list[dict[str, str]]:
    """The rows of ``cases.csv``: every summary row of every ``(case name, run directory)``."""
    rows: list[dict[str, str]] = []
    for case, run_dir in runs:
        walls = read_manifest(run_dir).get("method_wall_time_s") or {}
        for summary in read_summary(run_dir):
            row = {"case": case} | {c: summary.get(c, "") for c in CASE_TABLE_COLUMNS[1:-1]}
            wall = walls.get(summary["method"])
            row["method_wall_time_s"] = "" if wall is None else f"{float(wall):.3f}"
            rows.append(row)
    return rows


def write_case_table(runs: Sequence[tuple[str, Path]], path: str | Path) -> Path:
    """Write ``cases.csv`` of ``(case name, run directory)`` pairs to ``path``; returns it."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CASE_TABLE_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(case_table_rows(runs))
    path = Path(path)
    path.write_text(buffer.getvalue(), encoding="utf-8")
    return path
