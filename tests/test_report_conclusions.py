"""The report's conclusions: verdicts computed from the data by the rules of docs/report.md."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from rundir_fixture import write_tiny_run

from ssrms_compare.report.analysis import convergence_index
from ssrms_compare.report.sections_conclusions import (
    CLAIMS,
    ClaimContext,
    case_conclusions_table,
    claim_avoids_obstacles,
    claim_dynamic_position,
    claim_oa_slower,
    claims_table,
)
from ssrms_compare.rundir.read import load_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return write_tiny_run(tmp_path_factory.mktemp("runs") / "dyn", n_steps=30)


def _edit_summary(run_dir, method, column, value, tmp_path):
    """A copy of the run with one summary cell changed."""
    import shutil

    copy = tmp_path / "copy"
    tmp_path.mkdir(parents=True, exist_ok=True)
    shutil.copytree(run_dir, copy)
    path = copy / "summary.csv"
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        if row["method"] == method:
            row[column] = value
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return load_run(copy)


def test_the_best_method_per_criterion_is_the_summary_extreme(run_dir):
    run = load_run(run_dir)
    table = case_conclusions_table(run, "dyn")
    assert table is not None
    by_criterion = {row[0].text: row for row in table.rows}
    times = {r["method"]: float(r["step_time_median_us"]) for r in run.summary}
    best, other = sorted(times, key=times.get)
    row = by_criterion["time: median per step"]
    assert row[1].text == best
    assert row[3].text.startswith(f"{times[other] / times[best]:.3g}x smaller than {other}")
    clearance = {r["method"]: float(r["min_clearance_m"]) for r in run.summary}
    assert by_criterion["clearance: minimum"][1].text == max(clearance, key=clearance.get)
    assert "larger than" in by_criterion["clearance: minimum"][3].text
    assert not by_criterion["clearance: minimum"][3].text.startswith("-")


def test_errors_below_the_floor_tie_as_exact(run_dir, tmp_path):
    run = _edit_summary(run_dir, "ik-han", "pos_err_max_mm", "3e-12", tmp_path)
    run.summary[1]["pos_err_max_mm"] = "5e-12"  # dls too: both exact to rounding
    row = case_conclusions_table(run, "dyn").rows[0]
    assert row[1].text == "ik-han, dls" and row[3].text.startswith("2 exact to rounding")


def test_a_printed_bound_holds_or_not_by_the_measured_maximum(run_dir, tmp_path):
    run = load_run(run_dir)
    claim = claim_dynamic_position(ClaimContext({"dynamic_obstacles": run}))
    measured = float(next(r for r in run.summary if r["method"] == "ik-han")["pos_err_max_mm"])
    assert (claim.verdict == "holds") == (measured <= 0.731)
    worse = _edit_summary(run_dir, "ik-han", "pos_err_max_mm", "0.8", tmp_path)
    claim = claim_dynamic_position(ClaimContext({"dynamic_obstacles": worse}))
    assert claim.verdict == "does not hold" and claim.measured.startswith("0.8 mm")


def test_collisions_decide_the_avoidance_claim(run_dir, tmp_path):
    for count, verdict in (("0", "holds"), ("3", "does not hold")):
        run = _edit_summary(run_dir, "ik-han", "collisions", count, tmp_path / count)
        claim = claim_avoids_obstacles(ClaimContext({"dynamic_obstacles": run}))
        assert claim.verdict == verdict and claim.measured.startswith(f"{count} steps")


def _flag_steps(run_dir, tmp_path, flagged):
    """A copy of the run whose ik-han x2_active is 1 exactly on the steps ``flagged``."""
    import shutil

    copy = tmp_path / "flagged"
    shutil.copytree(run_dir, copy)
    path = copy / "steps" / "ik-han.csv"
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        row["extra_x2_active"] = "1" if int(row["step"]) in flagged else "0"
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return load_run(copy)


@pytest.mark.parametrize("slow_flagged", [True, False])
def test_the_convergence_split_compares_the_mean_median_curves(run_dir, tmp_path, slow_flagged):
    ci = convergence_index(load_run(run_dir).traces["ik-han"])
    defined = np.all(np.isfinite(ci.index), axis=1)
    steps, area = ci.steps[defined], ci.index[defined].mean(axis=1)
    order = np.argsort(area)  # fastest first
    half = order[len(order) // 2 :] if slow_flagged else order[: len(order) // 2]
    run = _flag_steps(run_dir, tmp_path, {int(s) for s in steps[half]})
    claim = claim_oa_slower(ClaimContext({"dynamic_obstacles": run}))
    assert claim.verdict == ("holds" if slow_flagged else "does not hold"), claim
    assert "split by x2_active" in claim.measured


def test_every_claim_says_why_when_its_data_is_missing():
    table = claims_table(ClaimContext({}))
    assert len(table.rows) == len(CLAIMS)
    assert set(table.column("verdict")) == {"cannot be tested"}
    assert all(text for text in table.column("rule / why"))
    assert np.all(
        [text.startswith("no ") or "machine" in text for text in table.column("rule / why")]
    )
