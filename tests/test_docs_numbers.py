"""The generated number blocks of README.md and docs/ agree with the committed paper_figs/."""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys

import pytest
from conftest import REPO

spec = importlib.util.spec_from_file_location("docs_numbers", REPO / "scripts" / "docs_numbers.py")
docs_numbers = importlib.util.module_from_spec(spec)
sys.modules["docs_numbers"] = docs_numbers  # dataclasses look their module up
spec.loader.exec_module(docs_numbers)

PAPER_FIGS = docs_numbers.Source(REPO / "paper_figs")


def test_every_block_agrees_with_the_committed_paper_figs():
    checked = []
    for path in docs_numbers.doc_files(REPO):
        _, outcomes = docs_numbers.process(path.read_text(encoding="utf-8"), path, PAPER_FIGS)
        for outcome in outcomes:
            assert outcome.status != "stale", (
                f"{path.relative_to(REPO)}: numbers block {outcome.name!r} disagrees with "
                "paper_figs/; run: python scripts/docs_numbers.py --from paper_figs --write"
            )
            checked += [outcome.name] if outcome.status == "ok" else []
    assert "table2_ik_han" in checked  # the README's Table 2 numbers are checked


def test_an_edited_block_is_reported_stale(tmp_path, capsys):
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert "is 2.154e-12 mm" in text
    (repo / "README.md").write_text(text.replace("is 2.154e-12 mm", "is 2.155e-12 mm"))
    code = docs_numbers.main(["--from", str(REPO / "paper_figs"), "--check", "--repo", str(repo)])
    out = capsys.readouterr().out
    assert code == 1
    assert f"{repo / 'README.md'}: block 'table2_ik_han' disagrees with" in out
    assert (
        docs_numbers.main(["--from", str(REPO / "paper_figs"), "--write", "--repo", str(repo)]) == 0
    )
    assert "is 2.154e-12 mm" in (repo / "README.md").read_text()


def test_blocks_are_written_from_a_reproduce_directory_with_machine_and_date(tmp_path):
    out = tmp_path / "reproduce"
    (out / "report").mkdir(parents=True)
    shutil.copyfile(REPO / "paper_figs" / "table2.csv", out / "report" / "table2.csv")
    times = {"free_motion": 10.0, "complexity": 2.0, "sweep_seeds": 5.0, "report": 20.0}
    (out / "reproduce.json").write_text(
        json.dumps(
            {
                "quick": True,
                "wall_time_s": {**times, "total": 37.0},
                "machine": {"cpu": "Test CPU", "cores": 2},
                "date_utc": "2026-12-17T10:00:00+00:00",
            }
        )
    )
    source = docs_numbers.Source(out)
    text = docs_numbers.reproduce_quick(source).replace("\n", " ")
    assert text.startswith("`reproduce --quick` took 37.0 s")
    assert "cases 10.0 s, complexity study 2.0 s, sweeps 5.0 s, report 20.0 s" in text
    assert "Test CPU, 2 cores, 2026-12-17" in text
    with pytest.raises(docs_numbers.MissingSourceError):
        docs_numbers.reproduce_full(source)  # a quick run does not write the full run's block
    assert "Test CPU, 2 cores, 2026-12-17" in docs_numbers.table2_ik_han(source).replace("\n", " ")


def test_an_unknown_block_name_is_an_error(tmp_path):
    with pytest.raises(KeyError, match="unknown numbers block 'nope'"):
        docs_numbers.process("<!-- numbers:nope -->\nx\n<!-- /numbers -->\n", tmp_path, PAPER_FIGS)


def test_the_case_blocks_come_from_cases_csv_and_an_edit_is_stale(tmp_path):
    source = docs_numbers.Source(tmp_path)
    with pytest.raises(docs_numbers.MissingSourceError):
        docs_numbers.ik_locked_cases(source)  # no cases.csv: the block is left as it is
    (tmp_path / "reproduce.json").write_text(
        json.dumps(
            {
                "quick": False,
                "wall_time_s": {"sweep_seeds": 4.25, "sweep_printed": 10.0, "total": 99.0},
                "machine": {"cpu": "Test CPU", "cores": 2},
                "date_utc": "2026-12-17T10:00:00+00:00",
            }
        )
    )
    header = "case,method,n_steps,found_rate,pos_err_max_mm,rot_err_max_deg,step_time_median_us,"
    header += "max_joint_jump_rad,min_clearance_m,collisions,method_wall_time_s\n"
    (tmp_path / "cases.csv").write_text(
        header
        + "static_obstacles,ik-han,1000,1.0,1.8e-12,1e-13,61.6,0.0951,0.050009,0,0.452\n"
        + "static_obstacles,jpi,1000,1.0,1e-6,1e-7,40,0.2,0.01,3,0.2\n"
        + "static_obstacles,ik-locked,1000,0.999,1.9e-12,1e-13,4220.4,0.2391,0.05,0,4.43\n"
    )
    lines = docs_numbers.ik_locked_cases(source).splitlines()
    rows = [line for line in lines if line.startswith("| ")][1:]
    assert rows == [
        "| static_obstacles (1,000) | `ik-han` | 1.000 | 1.8e-12 | 62 | 0.095 | 0.0500 | 0 | 0.5 |",
        "|  | `ik-locked` | 0.999 | 1.9e-12 | 4,220 | 0.239 | 0.0500 | 0 | 4.4 |",
    ]  # jpi is not in this table
    text = docs_numbers.sweeps_reproduce(source).replace("\n", " ")
    assert "the sweeps took 14.2 s: `seeds` 4.2 s, `printed` 10.0 s" in text
    assert "Test CPU, 2 cores, 2026-12-17" in text and "took 1 min 39 s" in text
    with pytest.raises(docs_numbers.MissingSourceError):  # no cases stage, no CPU time
        docs_numbers.reproduce_breakdown(source)
    data = json.loads((tmp_path / "reproduce.json").read_text())
    data["wall_time_s"]["cases"] = 12.25
    data |= {"cpu_time_s": 180.4, "case_wall_time_s": {"static_obstacles": 11.5}}
    (tmp_path / "reproduce.json").write_text(json.dumps(data))
    text = docs_numbers.reproduce_breakdown(source).replace("\n", " ")
    assert "used 180 s of CPU in 1 min 39 s: on 2 cores no schedule takes less than 90 s" in text
    assert "ran at once in 12.2 s (each case's own time: static_obstacles 11.5 s)" in text
    assert "Of the 5 s of method runs in the cases, the five longest: `ik-locked` on " in text
    assert text.index("`ik-locked` on") < text.index("`ik-han` on") < text.index("`jpi` on")
    block = "<!-- numbers:ik_locked_cases -->\n" + "\n".join(lines) + "\n<!-- /numbers -->\n"
    _, (outcome,) = docs_numbers.process(block, tmp_path / "x.md", source)
    assert outcome.status == "ok"
    edited = block.replace("4,220", "4,221")
    _, (outcome,) = docs_numbers.process(edited, tmp_path / "x.md", source)
    assert outcome.status == "stale"


def test_benchmark_blocks_come_from_the_benchmarks_json(tmp_path):
    """The README's and baselines.md's timing blocks: from paper_figs/bench_*.json, else left."""
    for name, doc in (("bench_methods", "README.md"), ("bench_baselines", "docs/baselines.md")):
        path = REPO / doc
        _, outcomes = docs_numbers.process(path.read_text(encoding="utf-8"), path, PAPER_FIGS)
        assert [o.status for o in outcomes if o.name == name] == ["ok"]
        _, outcomes = docs_numbers.process(
            path.read_text(encoding="utf-8"), path, docs_numbers.Source(tmp_path)
        )
        assert [o.status for o in outcomes if o.name == name] == ["missing"]
    data = json.loads((REPO / "paper_figs" / "bench_baselines.json").read_text())
    jpi = next(r for r in data["rows"] if r["section"] == "ssrms_free_line" and r["label"] == "jpi")
    text = docs_numbers.bench_methods(PAPER_FIGS)
    assert f"| `jpi` | {docs_numbers._us(jpi['solve_time_us'])} |" in text
    assert data["machine"]["cpu"] in text and data["date_utc"][:10] in text
