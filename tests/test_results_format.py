"""The column lists of ssrms_compare.rundir.format against docs/results_format.md, the contract.

The runner and the test run directories (tests/rundir_fixture.py) both take their columns from
ssrms_compare.rundir.format, so this is the check that those lists say what the document says.
"""

from __future__ import annotations

import re

import pytest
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


def test_the_complexity_studys_count_columns_are_the_documented_ones():
    from ssrms_compare.study.complexity import HAN_COUNT_COLUMNS

    assert list(HAN_COUNT_COLUMNS) == _documented_columns("complexity/han_counts.csv")


def _named_on_the_page() -> set[str]:
    """Every name the page writes in back quotes (lists split at commas and spaces)."""
    names: set[str] = set()
    prose = re.sub(r"```.*?```", "", DOC, flags=re.S)  # code blocks are examples
    for span in re.findall(r"`([^`]+)`", prose):
        for part in re.split(r"[,\s]+", span):
            if part == "q1..q7":
                names |= {f"q{i}" for i in range(1, 8)}
            elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", part):
                names.add(part)
    return names


@pytest.mark.slow
def test_every_column_of_a_run_of_every_method_is_documented(tmp_path):
    """A short run of every method (tracking, and solve mode) writes no undocumented column."""
    from ssrms_compare.experiment import run_experiment

    smoke = (REPO / "experiments" / "smoke.toml").read_text()
    track = smoke.replace("end_s = 3.5", "end_s = 0.3").replace("end_s = 5.0", "end_s = 0.4")
    track += '\n[options.ik-han]\ntasks = ["X1", "X2", "X3", "X4"]\nx2_counterfactual = true\n'
    track += "\n[options.rbf-nn]\ntraining_samples = 200\ncentres = 20\n"
    (tmp_path / "track.toml").write_text(track)
    solve = (REPO / "experiments" / "quick" / "random_poses.toml").read_text()
    solve = re.sub(r"count = \d+", "count = 3", solve)
    (tmp_path / "solve.toml").write_text(solve)
    documented = _named_on_the_page()
    seen: set[str] = set()
    for name in ("track", "solve"):
        run = run_experiment(tmp_path / f"{name}.toml", tmp_path / f"run_{name}")
        for path in sorted(run.rglob("*.csv")):
            header = path.read_text().splitlines()[0].split(",")
            missing = sorted(set(header) - documented)
            assert not missing, f"{path.relative_to(run)}: undocumented columns {missing}"
            seen |= set(header)
    # the run did write the extras the page lists (so the check saw them)
    assert {"extra_x2_binding", "extra_x2_free_distance_m", "extra_qp_solve_time_s"} <= seen
