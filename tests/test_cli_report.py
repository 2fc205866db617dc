"""``ssrms-compare table`` and ``reproduce --paper-figs``: the report's renderer, one command line.

``table`` prints the per-case table the report writes (``<case>_summary.md/.csv/.tex``): the
same bytes, checked against a report of the same run, and the same numbers as summary.csv.
"""

from __future__ import annotations

import csv
import shutil
import sys
import types
from pathlib import Path

import pytest
from rundir_fixture import write_tiny_solve_run

from ssrms_compare.cli import main
from ssrms_compare.report import write_report


def run_cli(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse: bad arguments
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def solve_run(tmp_path_factory):
    """A small solve-mode run (the real ``dls`` on 6 random poses) and its report."""
    root = tmp_path_factory.mktemp("table")
    run = write_tiny_solve_run(root / "random_poses", n_poses=6)
    report = write_report([run], root / "report")
    return run, report.parent


@pytest.mark.parametrize(("fmt", "ext"), [("md", "md"), ("csv", "csv"), ("latex", "tex")])
def test_table_prints_the_reports_case_table(capsys, solve_run, fmt, ext):
    run, report_dir = solve_run
    code, out, err = run_cli(capsys, "table", str(run), "--format", fmt)
    assert code == 0, err
    assert out == (report_dir / f"random_poses_summary.{ext}").read_text(encoding="utf-8")


def test_table_numbers_are_those_of_summary_csv(capsys, solve_run):
    run, _ = solve_run
    with open(run / "summary.csv", newline="") as stream:
        summary = {row["method"]: row for row in csv.DictReader(stream)}
    code, out, _ = run_cli(capsys, "table", str(run), "--format", "csv")
    assert code == 0
    rows = list(csv.DictReader(out.splitlines()))
    assert [row["method"] for row in rows] == list(summary)
    for row in rows:
        written = summary[row["method"]]
        # 4 significant digits of the written maximum errors; a rate as a percentage.
        for title, key in (
            ("pos. max [mm]", "pos_err_max_mm"),
            ("rot. max [deg]", "rot_err_max_deg"),
        ):
            assert float(row[title]) == pytest.approx(float(written[key]), rel=5e-4)
        assert row["success"] == f"{100 * float(written['success_rate']):.1f}%"
        assert float(row["iterations median"]) == pytest.approx(
            float(written["iterations_median"]), abs=0.05
        )
        assert row["min. clearance [mm]"] == written["min_clearance_m"] == ""  # no obstacles


def test_table_of_a_bad_directory_is_one_line_exit_2(capsys, solve_run, tmp_path):
    code, _, err = run_cli(capsys, "table", str(tmp_path / "nope"))
    assert code == 2 and err.count("\n") == 1 and "run directory not found" in err
    interrupted = shutil.copytree(solve_run[0], tmp_path / "interrupted")
    (interrupted / "summary.csv").unlink()
    code, _, err = run_cli(capsys, "table", str(interrupted))
    assert code == 2 and err.count("\n") == 1 and "has no summary.csv" in err


def test_reproduce_paper_figs_reaches_reproduce(capsys, monkeypatch, tmp_path):
    calls = []
    fake = types.ModuleType("ssrms_compare.report.reproduce")
    fake.reproduce = lambda out, quick, **kwargs: calls.append((out, quick, kwargs)) or out
    monkeypatch.setitem(sys.modules, "ssrms_compare.report.reproduce", fake)
    code, _, _ = run_cli(
        capsys, "reproduce", "--out", str(tmp_path), "--paper-figs", "figs", "--no-progress"
    )
    assert code == 0
    assert calls[-1] == (tmp_path, False, {"progress": False, "paper_figs_dir": Path("figs")})
    code, _, _ = run_cli(capsys, "reproduce", "--out", str(tmp_path), "--quick", "--no-progress")
    assert code == 0 and calls[-1] == (tmp_path, True, {"progress": False})
