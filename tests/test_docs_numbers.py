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


#: Blocks whose source the committed paper_figs/ may lack: a quick run's stage times (paper_figs
#: holds the full run's reproduce.json), the compile time and the CI times until their JSON is
#: committed (ssrms-compare compile --json, scripts/ci_times.py).
MAY_MISS = {"reproduce_quick", "compile_time", "ci_install", "ci_times"}


def test_every_block_is_checked_against_paper_figs_or_its_source_is_known_to_be_absent():
    status: dict[str, set[str]] = {}
    for path in docs_numbers.doc_files(REPO):
        _, outcomes = docs_numbers.process(path.read_text(encoding="utf-8"), path, PAPER_FIGS)
        for outcome in outcomes:
            status.setdefault(outcome.name, set()).add(outcome.status)
    assert set(status) == set(docs_numbers.BLOCKS)  # every block is used somewhere
    missing = {name for name, seen in status.items() if "missing" in seen}
    assert missing <= MAY_MISS, f"blocks without a source in paper_figs/: {missing - MAY_MISS}"
    for name in ("ik_han_steps", "ik_han_pso_grid", "ik_han_random_poses", "ik_han_cases"):
        assert status[name] == {"ok"}
    for name in MAY_MISS - missing:  # once its JSON is committed, it is checked like the rest
        assert status[name] == {"ok"}


def test_an_edited_ik_han_block_is_stale_and_an_older_bench_json_leaves_it(tmp_path, capsys):
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    text = (REPO / "docs" / "ik_han.md").read_text(encoding="utf-8")
    data = json.loads((REPO / "paper_figs" / "bench_ik_han.json").read_text())
    row = next(r for r in data["rows"] if r["label"] == "ik-han-grid X1+X3+X4")
    cell = f"| `ik-han-grid` X1+X3+X4 | **{docs_numbers._us(row['step_us'])}** |"
    assert cell in text
    (repo / "docs" / "ik_han.md").write_text(
        text.replace(cell, "| `ik-han-grid` X1+X3+X4 | **1** |")
    )
    code = docs_numbers.main(["--from", str(REPO / "paper_figs"), "--check", "--repo", str(repo)])
    assert code == 1
    assert "block 'ik_han_steps' disagrees with" in capsys.readouterr().out
    # an older bench_ik_han.json (step medians only) leaves the study blocks as they are
    old = {**data, "rows": [r for r in data["rows"] if r["section"] == "free_motion_step"]}
    for r in old["rows"]:
        del r["x2_active_rate"]
    (tmp_path / "bench_ik_han.json").write_text(json.dumps(old))
    for block in ("ik_han_steps", "ik_han_pso_grid", "ik_han_random_poses"):
        with pytest.raises(docs_numbers.MissingSourceError, match="an older file"):
            docs_numbers.BLOCKS[block](docs_numbers.Source(tmp_path))


def test_the_ik_han_step_block_reads_the_targets_and_x2_shares(tmp_path):
    def row(label, step, target, x2):
        return {
            "section": "free_motion_step", "label": label, "step_us": step, "p95_us": 2 * step,
            "call_us": step + 10, "target_us": target, "max_us": 3 * step, "found_rate": 1.0,
            "steps": 1050, "x2_active_rate": x2, "pos_err_max_m": 2e-15, "rot_err_max_rad": 1e-15,
        }  # fmt: skip

    data = {
        "benchmark": "bench_ik_han", "date_utc": "2026-12-18T01:00:00+00:00",
        "machine": {"cpu": "Test CPU", "cores": 2, "python": "3.11.7"},
        "versions": {"numba": "0.68.1"}, "load_average": {"start": [0.1, 0.1, 0.1]},
        "settings": {"repeats": 3},
        "rows": [row("ik-han X1+X3+X4", 43.0, 50.0, 0.0),
                 row("ik-han X1..X4 exact, 2 obstacles", 106.9, 100.0, 0.177)],
    }  # fmt: skip
    (tmp_path / "bench_ik_han.json").write_text(json.dumps(data))
    text = docs_numbers.ik_han_steps(docs_numbers.Source(tmp_path))
    assert "| `ik-han` X1+X3+X4 | **43.0** | 86.0 | 129 | 53.0 | <= 50: ok |" in text
    assert "| **107** | 214 | 321 | 117 | <= 100: **missed** by 7 us |" in text
    flat = text.replace("\n", " ")
    assert "X2 is active in 17.7 % (`ik-han` `exact`) of the steps; 0.0 % without X2" in flat
    assert "1 of the 5" not in flat and "1 of the 2 variants missed their target" in flat
    assert "Test CPU, 2 cores, 2026-12-18 (quiet: load average 0.1 at the start)" in flat
    assert "(1,050 steps)" in flat and "FK error <= 2.0e-15 m and 1.0e-15 rad" in flat


def test_the_compile_block_comes_from_compile_json(tmp_path):
    source = docs_numbers.Source(tmp_path)
    with pytest.raises(docs_numbers.MissingSourceError):
        docs_numbers.compile_time(source)
    base = {"cpu_s": 14.0, "machine": {"cpu": "Test CPU", "cores": 2}, "date_utc": "2026-12-18"}
    (tmp_path / "compile.json").write_text(json.dumps({**base, "wall_s": 12.25, "cold": True}))
    text = docs_numbers.compile_time(source).replace("\n", " ")
    assert text.startswith(
        "With an empty cache `ssrms-compare compile` took 12.2 s on one process (14.0 s of CPU"
    )
    assert "Test CPU, 2 cores, 2026-12-18): within issue 22's budget of 20 s" in text
    (tmp_path / "compile.json").write_text(
        json.dumps({**base, "wall_s": 75.0, "cold": True, "jobs": 2, "compilations": 60})
    )
    flat = docs_numbers.compile_time(source).replace("\n", " ")
    assert "took 1 min 15 s on 2 processes (60 specialisations, 14.0 s of CPU" in flat
    assert "over issue 22's budget" in docs_numbers.compile_time(source).replace("\n", " ")
    machine = {**base, "machine": "AMD EPYC, 2 cores"}  # a machine given as one string
    (tmp_path / "compile.json").write_text(json.dumps({**machine, "wall_s": 1.4, "cold": False}))
    text = docs_numbers.compile_time(source).replace("\n", " ")
    assert "From a filled cache" in text and "AMD EPYC, 2 cores, 2026-12-18" in text


spec_ci = importlib.util.spec_from_file_location("ci_times", REPO / "scripts" / "ci_times.py")
ci_times = importlib.util.module_from_spec(spec_ci)
spec_ci.loader.exec_module(ci_times)


def _ci_log(start: float, cpu: str, date: str, passed: int, seconds: float) -> str:
    """A log as ``scripts/ci_times.py --run`` writes it (traces of sourced .ci/run: ``++``)."""
    return "\n".join(
        [
            f"# ci_times: cpu {cpu}; cores 2; date {date}",
            f"+ {start:.6f} . .ci/run",
            f"++ {start + 0.01:.6f} set -euo pipefail",
            f"++ {start + 0.1:.6f} rm -rf .venv",
            f"++ {start + 0.2:.6f} python3 -m venv .venv",
            f"+++ {start + 3.0:.6f} deactivate nondestructive",
            f"++ {start + 4.0:.6f} pip install -q -e '.[test]'",
            f"++ {start + 60.1:.6f} ruff check ssrms_compare tests benchmarks scripts",
            "All checks passed!",
            f"++ {start + 62.1:.6f} ruff format --check ssrms_compare tests benchmarks scripts",
            f"++ {start + 63.1:.6f} mypy",
            "Success: no issues found in 119 source files",
            f"++ {start + 120.1:.6f} python scripts/mutation.py --ci",
            "5 passed in 1.00s",  # a pytest of the mutation sample: not the suite
            f"++ {start + 170.1:.6f} pip install -e '.[test]'",
            f"++ {start + 180.1:.6f} ssrms-compare compile",
            "compiled kernels ready in 40.2 s (39.9 s of CPU; cached from now on)",
            f"++ {start + 220.6:.6f} python -m pytest -q",
            f"{passed} passed, 1 skipped in {seconds:.2f}s (0:08:12)",
            f"# ci_times: end {start + 220.6 + seconds + 0.5:.6f} exit 0",
        ]
    )


def test_ci_times_parses_a_traced_log_and_the_blocks_give_ranges(tmp_path):
    run = ci_times.parse(_ci_log(1000.0, "Test CPU", "2026-12-18T01:00:00+00:00", 1196, 492.31))
    assert run["machine"] == {"cpu": "Test CPU", "cores": 2}
    assert run["pytest"] == {"passed": 1196, "skipped": 1, "seconds": 492.31}
    assert run["compile"] == {"wall_s": 40.2, "cpu_s": 39.9}
    assert run["parts_s"] == {
        "venv_install": 60.0, "ruff": 3.0, "mypy": 57.0, "mutation": 50.0, "reinstall": 10.0,
        "compile": 40.5, "pytest": 492.8,
    }  # fmt: skip
    assert run["total_s"] == 713.3 and run["exit_code"] == 0
    path = tmp_path / "ci_times.json"
    path.write_text(json.dumps(ci_times.add_run(path, run)))
    source = docs_numbers.Source(tmp_path)
    text = docs_numbers.ci_times(source).replace("\n", " ")
    assert text.startswith("CI's `bash .ci/run` (one run on Test CPU, 2 cores, 2026-12-18) took 11")
    assert "took 11 min 53 s in all, of which the venv and" in text
    assert "the suite (`python -m pytest -q`, slow tests included) 8 min 12 s by pytest's" in text
    assert "(1,196 passed, 1 skipped)" in text and "the mutation sample 50.0 s" in text
    install = docs_numbers.ci_install(source).replace("\n", " ")
    assert "`pip install -e '.[test]'` took 1 min 00 s in CI" in install
    assert "(`scripts/ci_times.py`, one run on Test CPU, 2 cores, 2026-12-18; the" in install
    assert "`[test]` holds every optional backend of `[all]`" in install
    # a second machine: ranges, both CPUs named; the same log again replaces its run
    other = ci_times.parse(_ci_log(5000.0, "Other CPU", "2026-12-18T02:00:00+00:00", 1195, 600))
    path.write_text(json.dumps(ci_times.add_run(path, other)))
    path.write_text(json.dumps(ci_times.add_run(path, other)))
    assert len(json.loads(path.read_text())["runs"]) == 2
    text = docs_numbers.ci_times(source).replace("\n", " ")
    assert (
        "(ranges over 2 runs: 1 on Test CPU, 2 cores, 2026-12-18; "
        "1 on Other CPU, 2 cores, 2026-12-18)" in text
    )
    assert "took 11 min 53 s to 13 min 41 s in all" in text
    assert "8 min 12 s to 10 min 00 s by pytest's clock (1,195 / 1,196 passed, 1 skipped)" in text


def test_ci_times_refuses_a_log_without_a_summary_and_reads_an_untraced_one(tmp_path, capsys):
    with pytest.raises(ci_times.LogError, match="no pytest summary line"):
        ci_times.parse("ruff check\nAll checks passed!\n")
    log = tmp_path / "ci.log"
    log.write_text(
        "compiled kernels ready in 40.2 s (39.9 s of CPU; cached)\n1 failed, 9 passed in 3.5s\n"
    )
    assert ci_times.main([str(log), "--json", str(tmp_path / "ci_times.json")]) == 0
    (run,) = json.loads((tmp_path / "ci_times.json").read_text())["runs"]
    assert run["pytest"] == {"failed": 1, "passed": 9, "seconds": 3.5}
    assert "parts_s" not in run and "total_s" not in run  # no traces: no parts
    assert run["machine"]["cpu"]  # this machine, the log's date: its file time
    text = docs_numbers.ci_times(docs_numbers.Source(tmp_path)).replace("\n", " ")
    assert text.startswith("CI's `bash .ci/run`") and "(total not recorded)" in text
    with pytest.raises(docs_numbers.MissingSourceError):
        docs_numbers.ci_install(docs_numbers.Source(tmp_path))  # no timed install
    # time's total and the mutation modules' own times (time bash .ci/run > ci.log 2>&1)
    log.write_text(
        "poses          ssrms_compare/model/poses.py        37/40   killed  92.5 %  (17 s)\n"
        "    survived: ssrms_compare.model.poses.x_check_pose__mutmut_10\n"
        "guard          ssrms_compare/methods/_guard.py     58/61   killed  95.1 %  (41 s)\n"
        "compiled kernels ready in 43.0 s (43.0 s of CPU; cached from now on)\n"
        "1196 passed in 427.27s (0:07:07)\n\nreal\t11m51.522s\nuser\t11m28.816s\n"
    )
    (tmp_path / "ci_times.json").unlink()
    assert ci_times.main([str(log), "--json", str(tmp_path / "ci_times.json")]) == 0
    (run,) = json.loads((tmp_path / "ci_times.json").read_text())["runs"]
    assert run["total_s"] == 711.5 and run["mutation_modules_s"] == 58.0 and run["log"] == "ci.log"
    text = docs_numbers.ci_times(docs_numbers.Source(tmp_path)).replace("\n", " ")
    assert (
        "took 11 min 52 s in all, of which the mutation sample (its modules' own times) 58.0 s"
        in text
    )
    assert "compile` (an empty numba cache) 43.0 s, the suite" in text
    assert ci_times.main([str(tmp_path / "nope.log")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_the_sweep_table_blocks_recompute_the_committed_csvs(tmp_path):
    """hold_swarms, avoidance_count, fig21_phases, printed_errors: cells recomputed here."""
    import csv

    def rows(name):
        with (REPO / "paper_figs" / f"{name}.csv").open(newline="") as handle:
            return list(csv.reader(handle))

    header, *hold = rows("paper_hold_swarms")
    worse = header.index("hold moves not better than staying")
    off = [int(r[worse]) for r in hold if r[0] == "10 x 5" and r[1] == "false"]
    text = docs_numbers.hold_swarms(PAPER_FIGS)
    row = next(line for line in text.splitlines() if line.startswith("| 10 x 5 | off |"))
    assert row.endswith(f"| {min(off)}-{max(off)} |")
    all_off = [int(r[worse]) for r in hold if r[1] == "false"]
    assert f"and {min(all_off)}-{max(all_off)} of those moves" in text.replace("\n", " ")

    header, *counts = rows("paper_avoidance_count")
    binding = next(
        r for r in counts if r[1:5] == ["exact", "0.15", "0.0", "x2_binding"]
    )  # reading, model, radius, t_s0, count, steps, last
    assert f"| exact | 0 | 0.15 | 8 | {binding[5]} ({binding[6]}) | 0 | 0.050 |" in (
        docs_numbers.avoidance_count(PAPER_FIGS)
    )
    assert f"0.15 m with t_s0 = 0 s, {binding[5]} steps ({int(binding[5]) - 182:+d})" in (
        docs_numbers.avoidance_count(PAPER_FIGS).replace("\n", " ")
    )

    header, *phases = rows("paper_fig21_phases")  # min, max twice: read by position
    tracking = next(r for r in phases if r[:2] == ["dynamic_obstacles", "after t_s"])
    x3, x4 = [float(v) for v in tracking[3:6]], [float(v) for v in tracking[6:9]]
    expected = (
        f"| dynamic obstacles | after t_s | **{x3[0]:+.2f} [{x3[1]:+.2f}, {x3[2]:+.2f}]** | "
        f"**{x4[0]:+.2f} [{x4[1]:+.2f}, {x4[2]:+.2f}]** | **the paper's** |"
    )
    assert expected in docs_numbers.fig21_phases(PAPER_FIGS)

    header, *printed = rows("paper_errors_printed")
    stale = {
        r[4]: dict(zip(header, r, strict=True))
        for r in printed
        if r[:2] == ["dynamic_obstacles", "stale"]
    }
    approach, after = stale["approach"], stale["after t_s"]
    xyz = ", ".join(f"{float(approach[f'max |e_{a}| [mm]']):.3g}" for a in "xyz")
    assert (
        f"| dynamic obstacles | stale | 15 x 15 | 0 | {float(approach['max |e_p| [mm]']):.3g} "
        f"({xyz}) | {float(approach['mean |e_p| [mm]']):.3g} | "
        f"{float(after['max |e_p| [mm]']):.3g} | {float(stale['whole']['max rot. [deg]']):.3g} |"
    ) in docs_numbers.printed_errors(PAPER_FIGS)

    # a changed value in a copy of paper_figs makes the ik_han.md block stale
    figs = tmp_path / "figs"
    shutil.copytree(REPO / "paper_figs", figs)
    text = (figs / "paper_hold_swarms.csv").read_text()
    (figs / "paper_hold_swarms.csv").write_text(text.replace(",472,", ",471,"))
    path = REPO / "docs" / "ik_han.md"
    _, outcomes = docs_numbers.process(path.read_text(), path, docs_numbers.Source(figs))
    assert {o.name: o.status for o in outcomes}["hold_swarms"] == "stale"
    (figs / "paper_fig21_phases.csv").write_text("case,window,seeds,r\nx,y,1,2\n")
    with pytest.raises(docs_numbers.MissingSourceError):
        docs_numbers.fig21_phases(docs_numbers.Source(figs))


def test_ci_times_run_traces_every_command_of_a_ci_script(tmp_path, capsys):
    """--run on a stand-in .ci/run: real bash traces, the parts and the end line are read."""
    repo = tmp_path / "repo"
    (repo / ".ci").mkdir(parents=True)
    (repo / ".ci" / "run").write_text(
        'set -euo pipefail\ncd "$(dirname "$0")/.."\nrm -rf .venv\nsleep 0.2\n'
        "echo 'compiled kernels ready in 0.1 s (0.1 s of CPU; cached from now on)'\n"
        "true ssrms-compare compile\nssrms() { :; }\n"
        "python -m pytest --version > /dev/null 2>&1 || true\necho '3 passed in 0.05s'\n"
    )
    log = tmp_path / "ci.log"
    assert ci_times.run_ci(log, repo) == 0
    run = ci_times.parse(log.read_text())
    assert run["exit_code"] == 0 and run["pytest"] == {"passed": 3, "seconds": 0.05}
    assert set(run["parts_s"]) == {"venv_install", "pytest"}
    assert run["parts_s"]["venv_install"] >= 0.2  # rm -rf .venv to the pytest line: the sleep
    assert run["total_s"] >= run["parts_s"]["venv_install"]
    assert run["machine"]["cpu"] and run["date_utc"].startswith("20")


def test_the_baselines_peers_and_locked_blocks_recompute_the_benchmarks_json(tmp_path):
    """baselines_notes, peers_bench, ik_locked_ratio: values recomputed here from the JSON."""
    data = json.loads((REPO / "paper_figs" / "bench_baselines.json").read_text())
    line = {r["label"]: r for r in data["rows"] if r["section"] == "ssrms_free_line"}
    per_step = line["qp-osqp (qpsolvers per step)"]["solve_time_us"]
    lookup = line["qp-osqp (algebra looked up per QP)"]["solve_time_us"]
    notes = docs_numbers.baselines_notes(PAPER_FIGS).replace("\n  ", " ")
    assert f"takes {docs_numbers._us(lookup)} us a step, " in notes
    assert f"{docs_numbers._us(lookup - per_step)} us more than without" in notes
    kept = line["qp-osqp"]
    assert f"{kept['qp_step_over_solve_and_queries']:.2f} x (solve + queries)" in notes
    assert data["machine"]["cpu"] in notes.replace("\n", " ")
    # a call over issue 17's 15 us outside Pink is a missed target
    for row in data["rows"]:
        if row["section"] == "ssrms_free_line" and row["label"] == "dls":
            row["overhead_us"] = 15.5
    (tmp_path / "bench_baselines.json").write_text(json.dumps(data))
    flat = docs_numbers.baselines_notes(docs_numbers.Source(tmp_path)).replace("\n  ", " ")
    assert "the call adds at most 15.5 us outside Pink (`dls`; target <= 15 us: **missed**" in flat
    data["rows"] = [r for r in data["rows"] if not r["label"].startswith("qp-osqp (")]
    (tmp_path / "bench_baselines.json").write_text(json.dumps(data))
    with pytest.raises(docs_numbers.MissingSourceError, match="qpsolvers per step"):
        docs_numbers.baselines_notes(docs_numbers.Source(tmp_path))

    peers = json.loads((REPO / "paper_figs" / "bench_peers.json").read_text())
    ikpy = {r["section"]: r for r in peers["rows"] if r["label"] == "ikpy"}
    table = docs_numbers.peers_bench(PAPER_FIGS)
    assert (
        f"| `ikpy` | {docs_numbers._us(ikpy['tracking']['solve_time_us'])} | "
        f"{docs_numbers._us(ikpy['tracking']['solve_time_p95_us'])} | "
        f"{docs_numbers._us(ikpy['tracking']['overhead_us'])} | "
        f"{docs_numbers._us(ikpy['solve']['solve_time_us'])} | "
    ) in table
    assert f"| {ikpy['solve']['success']}/{ikpy['solve']['steps']} |" in table
    parts = {r["label"]: r for r in peers["rows"] if r["section"] == "call_parts"}
    call = docs_numbers.peers_call(PAPER_FIGS)
    assert (
        f"| `ikpy` | {docs_numbers._us(ikpy['tracking']['overhead_us'])} | "
        f"{docs_numbers._us(parts['ikpy']['judge_us'])} | "
        f"{docs_numbers._us(parts['ikpy']['guard_us'])} | {parts['ikpy']['cold_noop_us']:.2f} | "
        f"{parts['ikpy']['warm_noop_us']:.2f} | {parts['ikpy']['cold_se3_us']:.2f} | "
        f"{parts['ikpy']['warm_se3_us']:.2f} |"
    ) in call
    solve_parts = {r["label"]: r for r in peers["rows"] if r["section"] == "call_parts_solve"}
    assert (
        f"| `ikpy` | {docs_numbers._us(solve_parts['ikpy']['overhead_us'])} | "
        f"{docs_numbers._us(solve_parts['ikpy']['judge_us'])} | "
        f"{docs_numbers._us(solve_parts['ikpy']['guard_us'])} |"
    ) in docs_numbers.peers_call_solve(PAPER_FIGS)

    locked = json.loads((REPO / "paper_figs" / "bench_ik_locked.json").read_text())
    step = {r["label"]: r["step_us"] for r in locked["rows"] if r["section"] == "free_motion_step"}
    ratio = step["ik-locked q1"] / step["ik-han"]
    assert f"`ik-locked q1` {ratio:.0f} x `ik-han`" in docs_numbers.ik_locked_ratio(
        PAPER_FIGS
    ).replace("\n", " ")


def test_the_case_and_ci_blocks_of_the_other_docs(tmp_path):
    """random_poses_cost and ikpy_cases from cases.csv, ci_mutation from ci_times.json."""
    source = docs_numbers.Source(tmp_path)
    for block in ("random_poses_cost", "ikpy_cases", "ci_mutation"):
        with pytest.raises(docs_numbers.MissingSourceError):
            docs_numbers.BLOCKS[block](source)
    (tmp_path / "reproduce.json").write_text(
        json.dumps(
            {
                "quick": False, "wall_time_s": {"total": 99.0},
                "machine": {"cpu": "Test CPU", "cores": 2}, "date_utc": "2026-12-18T10:00:00",
            }
        )
    )  # fmt: skip
    header = "case,method,n_steps,found_rate,pos_err_max_mm,rot_err_max_deg,step_time_median_us,"
    header += "max_joint_jump_rad,min_clearance_m,collisions,method_wall_time_s\n"
    (tmp_path / "cases.csv").write_text(
        header
        + "random_poses,pink,500,1.0,1e-9,1e-9,150000,5,,0,80.0\n"
        + "random_poses,ikpy,500,0.99,1e-9,1e-9,20000,5,,0,10.5\n"
        + "random_poses,jpi,500,0.98,1e-9,1e-9,900,5,,0,0.5\n"
        + "random_poses,dls,500,0.7,1e-9,1e-9,700,5,,0,1.0\n"
        + "free_motion,ikpy,1000,1.0,1e-9,1e-9,3000,0.1,,0,4.25\n"
    )
    text = docs_numbers.random_poses_cost(source).replace("\n", " ")
    assert "Test CPU, 2 cores, 2026-12-18" in text
    assert "the 500 random poses took 1 min 32 s of method runs in all" in text
    assert "`pink` 150.0 ms, `ikpy` 20.0 ms, `jpi` 0.9 ms." in text  # the three slowest
    assert "take about 30 min 40 s of method runs, of which `pink` alone 26 min 40 s" in text
    text = docs_numbers.ikpy_cases(source).replace("\n", " ")
    assert "random_poses 10.5 s, free_motion 4.2 s." in text
    run = {"machine": {"cpu": "Test CPU", "cores": 2}, "date_utc": "2026-12-18", "pytest": {}}
    (tmp_path / "ci_times.json").write_text(
        json.dumps(
            {"runs": [run | {"mutation_modules_s": 46.0}, run | {"parts_s": {"mutation": 50}}]}
        )
    )
    text = docs_numbers.ci_mutation(source).replace("\n", " ")
    assert "took 46.0 s to 50.0 s (`scripts/ci_times.py`, 2 runs on Test CPU, 2 cores" in text
