"""The column lists of ssrms_compare.rundir.format against docs/results_format.md, the contract.

The runner and the test run directories (tests/rundir_fixture.py) both take their columns from
ssrms_compare.rundir.format, so this is the check that those lists say what the document says.
"""

from __future__ import annotations

import re

from conftest import REPO

from ssrms_compare.rundir.format import (
    SOLVE_SUMMARY_COLUMNS,
    SUMMARY_COLUMNS,
    TRACE_COLUMNS,
    WAYPOINT_COLUMNS,
    steps_columns,
)

DOC = (REPO / "docs" / "results_format.md").read_text(encoding="utf-8")


def _documented_columns(heading: str) -> list[str]:
    """The first back-quoted list under ``## <heading>``, split at commas, q1..q7 expanded."""
    section = DOC.split(f"## {heading}", 1)[1]
    text = re.search(r"`([^`]+)`", section).group(1)
    columns = []
    for name in (part.strip() for part in text.split(",")):
        if name == "q1..q7":
            columns += [f"q{i}" for i in range(1, 8)]
        else:
            columns.append(name)
    return columns


def test_summary_columns_are_the_documented_ones():
    assert list(SUMMARY_COLUMNS) == _documented_columns("summary.csv")
    solve_note = DOC.split("## summary.csv", 1)[1].split("##", 1)[0]
    assert all(f"`{column}`" in solve_note for column in SOLVE_SUMMARY_COLUMNS)


def test_waypoint_trace_and_step_columns_are_the_documented_ones():
    assert list(WAYPOINT_COLUMNS) == _documented_columns("waypoints.csv")
    assert list(TRACE_COLUMNS) == _documented_columns("traces/<method>.csv")
    assert steps_columns(7) == _documented_columns("steps/<method>.csv")
