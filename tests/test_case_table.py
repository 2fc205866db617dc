"""``cases.csv`` (report/case_table.py): every case's summary rows with the methods' wall times."""

from __future__ import annotations

import json

from rundir_fixture import write_tiny_run

from ssrms_compare.report.case_table import CASE_TABLE_COLUMNS, write_case_table
from ssrms_compare.rundir.read import read_csv, read_summary


def test_cases_csv_copies_the_summaries_and_the_manifests_wall_times(tmp_path):
    runs = tmp_path / "runs"
    write_tiny_run(runs / "dynamic_obstacles", n_steps=12)
    write_tiny_run(runs / "free_motion", experiment="free_motion", n_steps=8, with_obstacles=False)
    manifest_path = runs / "free_motion" / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    walls = {m: 0.1234 + k for k, m in enumerate(manifest["methods"])}
    manifest_path.write_text(json.dumps({**manifest, "method_wall_time_s": walls}))
    pairs = [(case, runs / case) for case in ("dynamic_obstacles", "free_motion")]
    rows = read_csv(write_case_table(pairs, tmp_path / "cases.csv"))
    assert list(rows[0]) == list(CASE_TABLE_COLUMNS)
    expected = []
    for case in ("dynamic_obstacles", "free_motion"):
        expected += [(case, r["method"], r["pos_err_max_mm"]) for r in read_summary(runs / case)]
    assert [(r["case"], r["method"], r["pos_err_max_mm"]) for r in rows] == expected
    free = [r for r in rows if r["case"] == "free_motion"]
    assert [r["method_wall_time_s"] for r in free] == [f"{walls[r['method']]:.3f}" for r in free]
    assert {r["method_wall_time_s"] for r in rows if r["case"] == "dynamic_obstacles"} == {""}
