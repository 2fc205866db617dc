"""The report: generated from tiny run directories written in the results format.

The run directories come from ``tests/rundir_fixture.py`` (the real ``dls`` on FK of a real joint
path, plus a synthetic ``ik-han`` with the IK-HAN columns and a PSO trace).
"""

from __future__ import annotations

import csv
import json
import math
import re
import shutil

import numpy as np
import pytest
from rundir_fixture import write_tiny_run, write_tiny_solve_run

from ssrms_compare import InvalidInputError
from ssrms_compare.report import write_report
from ssrms_compare.report.analysis import convergence_index
from ssrms_compare.report.tables import number_cell
from ssrms_compare.rundir.read import load_run
from ssrms_compare.study import ComplexitySettings, run_complexity_study

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: Every figure and table the report promises for the fixture's runs.
EXPECTED_FIGURES = {
    "dynamic_obstacles_configurations",
    "dynamic_obstacles_eo_joints",
    "dynamic_obstacles_errors_time",
    "dynamic_obstacles_error_histograms",
    "dynamic_obstacles_convergence",
    "dynamic_obstacles_x2_active",
    "dynamic_obstacles_manipulability_tasks",
    "dynamic_obstacles_distributions",
    "dynamic_obstacles_errors_time_all",
    "dynamic_obstacles_clearance",
    "random_poses_distributions",
    "complexity_dof",
}
EXPECTED_TABLES = {"table2", "dynamic_obstacles_summary", "random_poses_summary", "complexity_dof"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    track = write_tiny_run(root / "dyn")
    solve = write_tiny_solve_run(root / "solve")
    settings = ComplexitySettings(
        particles=(5, 10),
        iterations=(5, 10),
        dof_methods=("dls",),
        dofs=(7, 12, 20),
        split_steps=5,
        timed_steps=8,
        warmup_steps=2,
        min_timed_steps=4,
    )
    complexity = run_complexity_study(root / "complexity", settings)
    return {"track": track, "solve": solve, "complexity": complexity}


@pytest.fixture(scope="module")
def report(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return write_report([runs["track"], runs["solve"], runs["complexity"]], out)


def _read_csv(path):
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_report_on_a_tiny_run_has_header_tables_and_figures(report, runs):
    text = report.read_text(encoding="utf-8")
    manifest = json.loads((runs["track"] / "manifest.json").read_text())
    # The header names the machine, the commit, the seed and the versions of every run.
    assert manifest["machine"]["cpu"] in text
    assert manifest["git_commit"] in text
    assert "| dynamic_obstacles | dyn | track | ssrms | ik-han, dls | 7 |" in text
    assert f"| pinocchio | {manifest['versions']['pinocchio']} |" in text
    # No timestamp of the manifest leaks into the report (two reports must diff cleanly).
    assert manifest["started_utc"] not in text
    # Table 2 says which run it is measured on, and why.
    assert "Measured on run `dynamic_obstacles`" in text
    for section in ("## Case `dynamic_obstacles`", "## Case `random_poses`", "## Complexity"):
        assert section in text
    # Every image the report links exists beside it.
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (report.parent / link).is_file(), link


def test_every_promised_figure_and_table_file_exists_and_is_non_empty(report):
    out = report.parent
    for name in EXPECTED_FIGURES:
        data = (out / f"{name}.png").read_bytes()
        assert data.startswith(PNG_SIGNATURE), name
        assert len(data) > 10_000, f"{name}.png is suspiciously small ({len(data)} bytes)"
    for name in EXPECTED_TABLES:
        for ext in ("csv", "tex", "md"):
            path = out / f"{name}.{ext}"
            assert path.stat().st_size > 0, path
        latex = (out / f"{name}.tex").read_text()
        assert "\\begin{tabular}" in latex and latex.rstrip().endswith("\\end{tabular}")
    index = json.loads((out / "index.json").read_text())
    listed = {item["name"] for item in index["items"]}
    assert listed >= EXPECTED_FIGURES | EXPECTED_TABLES
    figures = {i["name"]: i for i in index["items"] if i["kind"] == "figure"}
    assert figures["dynamic_obstacles_convergence"]["paper_figure"] == "18b"
    assert figures["dynamic_obstacles_manipulability_tasks"]["paper_figure"] == "21"


def test_tables_are_the_summary_numbers_in_a_fixed_format(report, runs):
    """Every number of the per-case table is the summary's, to the printed precision."""
    summary = _read_csv(runs["track"] / "summary.csv")
    table = _read_csv(report.parent / "dynamic_obstacles_summary.csv")
    assert [row["method"] for row in table] == [row["method"] for row in summary]
    # (summary column, scale, tolerance of the printed rule): 4 or 3 significant digits are
    # half a unit of the last digit relative (values of 1e-8 to 1e-2 mm keep their digits),
    # one decimal is 0.05 absolute.
    sig4, sig3, f1 = (
        {"rel": 5.0001e-4, "abs": 0.0},
        {"rel": 5.0001e-3, "abs": 0.0},
        {"abs": 0.05001},
    )
    pairs = {
        "pos. max [mm]": ("pos_err_max_mm", 1.0, sig4),
        "rot. mean [deg]": ("rot_err_mean_deg", 1.0, sig4),
        "time median [us]": ("step_time_median_us", 1.0, f1),
        "min. clearance [mm]": ("min_clearance_m", 1e3, f1),
        "min. manipulability": ("manipulability_min", 1.0, sig3),
    }
    for printed, source in zip(table, summary, strict=True):
        for title, (key, scale, tolerance) in pairs.items():
            expected = float(source[key]) * scale
            assert float(printed[title]) == pytest.approx(expected, **tolerance), title
        assert printed["found"] == f"{100 * float(source['found_rate']):.1f}%"
    table2 = {row["method"]: row for row in _read_csv(report.parent / "table2.csv")}
    ik_han = table2["IK-HAN (ik-han)"]
    assert ik_han["position [mm] paper"] == "0.731"
    assert ik_han["time/step [ms] paper"] == "2.917"
    assert float(ik_han["position [mm] measured"]) == pytest.approx(
        float(summary[0]["pos_err_max_mm"]), rel=1e-3
    )
    # The mean time per step comes from the steps file, checked against numpy here.
    steps = load_run(runs["track"]).steps["ik-han"]
    assert float(ik_han["time/step mean [ms] measured"]) == pytest.approx(
        1e3 * float(np.mean(steps["step_time_s"])), rel=1e-3
    )
    assert table2["IK-JPI (jpi)"]["position [mm] measured"] == "not run"
    assert table2["dls"]["complexity measured"].startswith("n^")
    # The paper's sources: own experiment vs quoted from refs. [11], [3], [10]; ik-clo
    # implements ref. [1], whose quoted figures (25 mm) sit in their own row.
    assert table2["IK-HAN (ik-han)"]["paper's source"].startswith("own experiment")
    assert "ref. [11]" in table2["IK-JPI (jpi)"]["paper's source"]
    assert "ref. [10]" in table2["RBF-NN (rbf-nn)"]["paper's source"]
    assert table2["IK-CLO"]["position [mm] measured"] == "not implemented"
    assert "ref. [3]" in table2["IK-CLO"]["paper's source"]
    clo1 = next(row for name, row in table2.items() if name.startswith("IK-CLO of ref. [1]"))
    assert clo1["position [mm] paper"] == "25" and "75 %" in clo1["time/step [ms] paper"]
    text = report.read_text()
    assert "case dynamic_obstacles, seed " in text and " cores)" in text


@pytest.mark.slow
def test_a_number_changed_in_summary_csv_changes_the_tables(runs, tmp_path):
    run = shutil.copytree(runs["track"], tmp_path / "run")
    rows = _read_csv(run / "summary.csv")
    rows[1]["pos_err_max_mm"] = "123.456789"  # dls
    rows[0]["step_time_median_us"] = "98765.4321"  # ik-han
    with (run / "summary.csv").open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    report = write_report([run], tmp_path / "report")
    table2 = {row["method"]: row for row in _read_csv(report.parent / "table2.csv")}
    assert table2["dls"]["position [mm] measured"] == "123.5"
    assert table2["IK-HAN (ik-han)"]["time/step median [ms] measured"] == "98.77"
    summary = {
        row["method"]: row for row in _read_csv(report.parent / "dynamic_obstacles_summary.csv")
    }
    assert summary["dls"]["pos. max [mm]"] == "123.5"
    assert summary["ik-han"]["time median [us]"] == "98765.4"
    text = report.read_text()
    assert "| dls | – | – | 123.5 |" in text  # no paper source, no paper value
    assert "123.5" in (report.parent / "table2.tex").read_text()


@pytest.mark.slow
def test_a_run_without_ik_han_skips_its_figures_with_a_line(tmp_path):
    run = write_tiny_run(
        tmp_path / "run",
        experiment="free_motion",
        with_ik_han=False,
        with_obstacles=False,
        n_steps=12,
    )
    report = write_report([run], tmp_path / "report")
    text = report.read_text()
    for line in (
        "free_motion: convergence index (52) (paper Fig. 15): skipped",
        "free_motion: X2 activity: skipped",
        "free_motion: manipulability with X3 and X4: skipped",
        "free_motion: minimum clearance over time: skipped, the run has no obstacles",
    ):
        assert line in text
    # the list at the end names the case of every skipped figure
    listed = text.split("## Skipped figures", 1)[1].strip().splitlines()
    assert listed and all(line.startswith("- free_motion: ") for line in listed)
    assert not (report.parent / "free_motion_convergence.png").exists()
    assert (report.parent / "free_motion_configurations.png").stat().st_size > 10_000
    table2 = {row["method"]: row for row in _read_csv(report.parent / "table2.csv")}
    assert table2["IK-HAN (ik-han)"]["position [mm] measured"] == "not run"
    assert "no dynamic-obstacles run was given" in text


@pytest.mark.slow
def test_two_reports_of_the_same_runs_are_identical(runs, report, tmp_path):
    again = write_report([runs["track"], runs["solve"], runs["complexity"]], tmp_path / "again")
    assert again.read_text() == report.read_text()
    for name in EXPECTED_TABLES:
        for ext in ("csv", "tex"):
            assert (again.parent / f"{name}.{ext}").read_text() == (
                report.parent / f"{name}.{ext}"
            ).read_text()


def test_incomplete_run_directories_are_refused_by_name(runs, tmp_path):
    run = shutil.copytree(runs["track"], tmp_path / "interrupted")
    (run / "summary.csv").unlink()
    with pytest.raises(InvalidInputError, match="has no summary.csv"):
        write_report([run], tmp_path / "report")
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_report([tmp_path / "nope"], tmp_path / "report")
    with pytest.raises(InvalidInputError, match="at least one run directory"):
        write_report([], tmp_path / "report")
    bad = shutil.copytree(runs["track"], tmp_path / "bad")
    (bad / "steps" / "dls.csv").write_text("step,t,q1\n0,0.1,abc\n")
    with pytest.raises(InvalidInputError, match=r"dls\.csv: line 2, column 'q1': 'abc' is not a"):
        load_run(bad)


def test_convergence_index_matches_a_direct_computation():
    rng = np.random.default_rng(1)
    rows = []
    best = {}
    for step in range(6):
        values = np.sort(rng.uniform(0.0, 1.0, 5))[::-1]
        if step == 2:
            values[:] = 0.3  # already optimal in generation 0: c undefined
        best[step] = values
        rows += [(step, 0.1 * step, g, v) for g, v in enumerate(values)]
    trace = {
        "step": np.array([r[0] for r in rows], dtype=float),
        "t": np.array([r[1] for r in rows]),
        "generation": np.array([r[2] for r in rows], dtype=float),
        "best_fitness": np.array([r[3] for r in rows]),
    }
    result = convergence_index(trace)
    assert result.undefined == 1
    for row, step in enumerate(result.steps):
        values = best[int(step)]
        if step == 2:
            assert np.all(np.isnan(result.index[row]))
            continue
        for g in range(5):
            expected = (values[g] - values[-1]) / (values[0] - values[-1])
            assert result.index[row, g] == pytest.approx(expected, abs=1e-15)
        assert result.index[row, 0] == 1.0 and result.index[row, -1] == 0.0


@pytest.mark.parametrize(
    ("value", "style", "text", "latex"),
    [
        ("0.000123456", "sig4", "1.235e-04", r"$1.235\times 10^{-4}$"),
        ("731.2", "sig4", "731.2", "731.2"),
        ("123456.789", "f1", "123456.8", "123456.8"),
        ("0.5", "pct", "50.0%", r"50.0\%"),
        ("", "sig4", "", "--"),
        ("-0.25", "f3", "-0.250", "$-0.250$"),
        ("inf", "sig4", "inf", r"$\infty$"),
        ("3.0", "int", "3", "3"),
    ],
)
def test_number_formats_are_fixed(value, style, text, latex):
    cell = number_cell(value, style)
    assert cell.text == text
    assert cell.tex == latex
    if text and text not in ("inf",) and not text.endswith("%"):
        assert math.isclose(float(cell.text), float(value), rel_tol=5e-4, abs_tol=5e-2)


@pytest.mark.slow
def test_methods_the_run_skipped_are_named_with_their_reason(runs, tmp_path):
    run = shutil.copytree(runs["track"], tmp_path / "skipped")
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["skipped_methods"] = [
        {"method": "pink", "reason": "the Pink library is not installed"}
    ]
    (run / "manifest.json").write_text(json.dumps(manifest))
    text = write_report([run], tmp_path / "report").read_text()
    assert "*Not run: `pink`: the Pink library is not installed.*" in text


def test_the_not_compared_note_leaves_out_what_a_sweep_ran(tmp_path):
    """reproduce leaves ik-han-printed out of every case and runs it in a sweep: the note under
    the title names only what neither a run nor a sweep ran."""
    from types import SimpleNamespace

    from ssrms_compare.report.sweep_tables import SweepData
    from ssrms_compare.report.write import _never_run_note

    left = [
        {"method": "ik-han-printed", "reason": "left out of reproduce's case runs"},
        {"method": "ikpy", "reason": "left out by reproduce --quick"},
    ]
    runs = [SimpleNamespace(methods=["dls"], manifest={"skipped_methods": left})]
    sweep = SweepData(tmp_path, {}, [{"method": "ik-han-printed", "status": "done"}])
    note = _never_run_note(runs, [sweep])
    assert "`ikpy`: left out by reproduce --quick" in note and "ik-han-printed" not in note
    assert "ik-han-printed" in _never_run_note(runs)


def test_an_empty_cell_is_a_dash_in_markdown_and_latex_alike():
    """table2.tex had an empty cell where table2.md printed a dash (a Cell("", "") of a row)."""
    from ssrms_compare.report.table2 import table2

    table = table2([], None, ())
    for row in table.rows:
        for cell in row:
            assert (cell.markdown == "–") == (cell.tex == "--"), (cell.text, cell.latex)
    assert " &  &" not in table.to_latex() and "& \\\\" not in table.to_latex()


@pytest.mark.slow
def test_a_report_drawn_on_a_pool_is_the_same_file_for_file(runs, report, tmp_path):
    """The cases' sections on two worker processes give the same files as one process."""
    import concurrent.futures
    import multiprocessing

    from ssrms_compare.study.sweep_executors import POOL_START_METHOD

    context = multiprocessing.get_context(POOL_START_METHOD)
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=context) as pool:
        again = write_report(
            [runs["track"], runs["solve"], runs["complexity"]], tmp_path / "pool", executor=pool
        )
    _assert_same_report(again, report)


def _assert_same_report(again, report):
    """The same files, byte for byte (index.json without its render times; GIFs and viewers
    apart: tests/test_animation.py, test_viewer.py)."""
    names = sorted(p.name for p in report.parent.iterdir())
    assert sorted(p.name for p in again.parent.iterdir()) == names

    def untimed(path):  # index.json records the GIF's and viewer's render times
        items = json.loads(path.read_text())
        for item in items["items"]:
            item.pop("render_s", None)
        return items

    assert untimed(again.parent / "index.json") == untimed(report.parent / "index.json")
    for name in names:
        if name.endswith((".gif", ".html")) or name == "index.json":
            continue
        assert (again.parent / name).read_bytes() == (report.parent / name).read_bytes(), name


@pytest.mark.slow
def test_the_tasks_a_pool_has_not_started_are_drawn_here(runs, report, tmp_path):
    """With a pool busy elsewhere, the report draws the cases' tasks it has not started itself
    (a paper case's GIF and viewer are a task of their own): the same files again. The pool
    starts the first task only, so both kinds of task (a case's figures, a GIF and viewer)
    are drawn here and one comes from the pool (each report takes 10 s of CI)."""
    started = 1
    import concurrent.futures

    class BusyPool(concurrent.futures.ThreadPoolExecutor):
        """Runs the first ``started`` tasks at once; the others stay pending (cancellable)."""

        def __init__(self) -> None:
            super().__init__(1)
            self.names: list[str] = []

        def submit(self, fn, /, *args, **kwargs):
            self.names.append(fn.__name__)
            future = concurrent.futures.Future()
            if len(self.names) <= started:
                future.set_result(fn(*args, **kwargs))
            return future

    pool = BusyPool()
    again = write_report(
        [runs["track"], runs["solve"], runs["complexity"]], tmp_path / "busy", executor=pool
    )
    assert pool.names == ["_run_part", "_media_part", "_run_part"]  # the solve run last
    _assert_same_report(again, report)


@pytest.mark.slow
def test_a_pool_whose_futures_stay_pending_while_they_run_keeps_its_tasks(
    runs, report, tmp_path, monkeypatch
):
    """A Dask executor's future can be cancelled while its task runs: no task runs twice."""
    import concurrent.futures
    import threading

    from ssrms_compare.report import write as report_write

    calls: list[str] = []
    for name in ("_run_part", "_media_part"):
        function = getattr(report_write, name)

        def counted(*args, _function=function, _name=name):
            calls.append(_name)
            return _function(*args)

        monkeypatch.setattr(report_write, name, counted)

    class PendingWhileRunning(concurrent.futures.Executor):
        """Runs the tasks one after the other in a thread, after a while; a task's future
        stays pending until it is done (never "running")."""

        def __init__(self) -> None:
            self.tasks: list = []
            self.thread = threading.Thread(target=self._run, daemon=True)
            self.thread.start()

        def _run(self) -> None:
            threading.Event().wait(2.0)  # the report's studies are drawn meanwhile
            for _ in range(2400):  # at most 2 min of waiting for tasks
                if not self.tasks:
                    threading.Event().wait(0.05)
                    continue
                future, fn, args = self.tasks.pop(0)
                future.set_result(fn(*args))

        def submit(self, fn, /, *args, **kwargs):
            future = concurrent.futures.Future()
            self.tasks.append((future, fn, args))
            return future

    again = write_report(
        [runs["track"], runs["solve"], runs["complexity"]],
        tmp_path / "pending",
        executor=PendingWhileRunning(),
    )
    assert sorted(calls) == ["_media_part", "_run_part", "_run_part"]
    _assert_same_report(again, report)


def test_the_report_reads_the_studys_counts_and_does_not_count(runs, tmp_path, monkeypatch):
    """The IK-HAN counts come from the study's han_counts.csv; without it the report says so."""
    from ssrms_compare.study import opcount

    def no_counting(*args, **kwargs):
        raise AssertionError("the report counted IK-HAN's operations itself")

    monkeypatch.setattr(opcount, "han_step_count", no_counting)
    monkeypatch.setattr(opcount, "han_swarm_ops", no_counting)
    study = runs["complexity"]
    counts = {
        (int(r["particles"]), int(r["iterations"])): r
        for r in csv.DictReader((study / "han_counts.csv").open(newline=""))
    }
    report = write_report([study], tmp_path / "with")
    with (report.parent / "complexity_han_counts.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(counts) == 4
    for row in rows:
        count = counts[(int(row["particles"]), int(row["iterations"]))]
        assert row["evaluations"] == count["evaluations"]
        assert row["counted per step [op]"] == number_cell(float(count["step_ops"]), "sig4").text
    old = tmp_path / "old_study"  # a study written before han_counts.csv existed
    shutil.copytree(study, old)
    (old / "han_counts.csv").unlink()
    text = write_report([old], tmp_path / "without").read_text()
    assert not (tmp_path / "without" / "complexity_han_counts.csv").exists()
    line = (
        "complexity: IK-HAN's operation counts (table complexity_han_counts): skipped, the "
        "complexity directory has no han_counts.csv"
    )
    assert f"*{line}" in text and f"- {line}" in text  # in the section and the skipped list
    assert "complexity_swarm.png" in text  # the rest of the section is there


def test_ik_han_counts_stand_beside_eq_59(report):
    """The counted IK-HAN operations per step: the swarm's evaluations times the counted cost."""
    import csv

    with (report.parent / "complexity_han_counts.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert {(int(r["particles"]), int(r["iterations"])) for r in rows} == {
        (5, 5), (5, 10), (10, 5), (10, 10)
    }  # fmt: skip
    for r in rows:
        evaluations = int(r["particles"]) * (1 + int(r["iterations"]))
        assert int(r["evaluations"]) == evaluations
        per_evaluation = float(r["closed form per evaluation [op]"]) + float(
            r["fitness per evaluation [op]"]
        )
        assert 100 < per_evaluation < 1000
        assert float(r["counted per step [op]"]) > evaluations * per_evaluation
