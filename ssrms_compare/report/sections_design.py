"""The offsets design study in a sweep's report section (``experiments/sweeps/offsets.toml``).

A sweep whose grid has ``robot.offset_scale`` gets the table and the four-panel figure of
:mod:`ssrms_compare.study.design` (reachable fraction of the elbow-orientation circle, found
rates, step time, joint jumps against the offset scale).
"""

from __future__ import annotations

import math
from typing import Any

from ssrms_compare.report.document import Document
from ssrms_compare.study.design import SCALE_KEY, plot_design_study, study_rows

__all__ = ["design_section", "is_design_sweep"]

_COLUMNS = (
    ("offset_scale", "offset scale", "{:g}"),
    ("method", "method", "{}"),
    ("reach_fraction", "reachable circle (path)", "{:.3f}"),
    ("reach_fraction_reachable", "reachable circle (reachable waypoints)", "{:.3f}"),
    ("found_random", "found, random poses", "{:.3f}"),
    ("found_path", "found, free motion", "{:.3f}"),
    ("step_time_median_us", "step time median [us]", "{:.0f}"),
    ("joint_jump_median_rad", "joint jump median [rad]", "{:.4f}"),
    ("joint_jump_p95_rad", "joint jump p95 [rad]", "{:.4f}"),
    ("joint_jump_max_rad", "joint jump max [rad]", "{:.4f}"),
)


def is_design_sweep(rows: list[dict[str, Any]]) -> bool:
    """Whether the sweep's rows vary ``robot.offset_scale``."""
    return bool(rows) and SCALE_KEY in rows[0]


def _cell(value: Any, fmt: str) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "–"
    return fmt.format(value)


def design_table_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The study's rows as a markdown table."""
    lines = [
        "| " + " | ".join(title for _, title, _ in _COLUMNS) + " |",
        "|" + "---|" * len(_COLUMNS),
    ]
    for row in rows:
        cells = [_cell(row.get(key, math.nan), fmt) for key, _, fmt in _COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def design_section(w: Document, sweep_dir: Any, name: str) -> None:
    """The design study's table and figure for the sweep directory ``sweep_dir``."""
    rows = study_rows(sweep_dir)
    w.add(
        "The offsets design study (docs/own_arm.md): the shoulder, elbow and wrist offsets c1, "
        "c2, c4, c6, c7 of the paper's arm scaled together; the reachable fraction of the "
        "elbow-orientation circle is the share of 180 azimuths with a feasible closed-form "
        "branch, on the run's own arm (robot.urdf).",
        "",
        *design_table_lines(rows),
        "",
    )
    fig = plot_design_study(rows)
    w.figure(
        fig,
        f"sweep_{name}_design",
        "IK-HAN against the offset scale: reachable fraction of the e_o circle on the "
        "free-motion path, found rates, step time of the found steps, joint jumps per step.",
    )
