"""Reliability, round three (issue 20): counted sweeps, validated readers, one-line errors."""

from __future__ import annotations

import concurrent.futures.process
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import pytest
from processes import pool_workers

from ssrms_compare.errors import InvalidInputError


# ---------------------------------------------------------------------- count before validate
def _huge_spec(tmp_path, values_per_axis: int = 100):
    values = ", ".join(str(0.001 * (i + 1)) for i in range(values_per_axis))
    counts = ", ".join(str(i + 1) for i in range(values_per_axis))
    spec = tmp_path / "huge.toml"
    spec.write_text(
        '[sweep]\nbase = "smoke"\nmethods = ["dls"]\nseeds = 1\n[grid]\n'
        f'"options.dls.damping" = [{values}]\n'
        f'"options.dls.max_iterations" = [{counts}]\n'
        f'"options.dls.step_iterations" = [{counts}]\n'
    )
    return spec


def test_a_million_point_sweep_is_refused_at_once_with_flat_memory(tmp_path):
    from ssrms_compare.study.sweep import run_sweep

    spec = _huge_spec(tmp_path)
    tracemalloc.start()
    clock = time.perf_counter()
    with pytest.raises(InvalidInputError, match=r"has 1000000 runs \(1000000 points x 1 seeds\)"):
        run_sweep(spec, tmp_path / "out")
    elapsed = time.perf_counter() - clock
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert elapsed < 1.0
    assert peak < 5e6  # bytes: the grid is counted, never expanded
    assert not (tmp_path / "out").exists()


def test_count_runs_is_the_number_of_expanded_points(tmp_path):
    from ssrms_compare.study.sweep_spec import expand_points, load_spec

    spec = load_spec(_huge_spec(tmp_path, 3))
    assert spec.n_runs == len(expand_points(spec)) * len(spec.seeds) == 27


# ---------------------------------------------------------------------- readers validate
REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.toml"


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    """A real two-method run of the smoke config (with its manifest's checksums)."""
    from ssrms_compare.experiment import run_experiment

    return run_experiment(SMOKE, tmp_path_factory.mktemp("real") / "run", methods=["dls", "jpi"])


def _copy(run: Path, tmp_path: Path) -> Path:
    target = tmp_path / "run"
    shutil.copytree(run, target)
    return target


def _cli(capsys, *argv):
    from ssrms_compare.cli import main

    code = main(list(argv))
    return code, capsys.readouterr().err


def _one_line(code, err, *fragments):
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err


def _cut(path: Path, fraction: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])


def _cut_in_cell(path: Path, column: str) -> None:
    """Cut the file in the middle of ``column``'s cell of the first data row.

    A cut at a byte fraction lands in a column that depends on the widths of the timing cells
    (which vary from run to run), so the expected message is pinned to a cell instead.
    """
    header, first = path.read_text().splitlines()[:2]
    index = header.split(",").index(column)
    cells = first.split(",")
    assert len(cells[index]) >= 2, cells[index]  # a cell that can be cut in its middle
    start = len(header) + 1 + sum(len(cell) + 1 for cell in cells[:index])
    path.write_bytes(path.read_bytes()[: start + len(cells[index]) // 2])


def test_cut_summary_is_refused_by_table_report_and_view(capsys, real_run, tmp_path):
    run = _copy(real_run, tmp_path)
    _cut_in_cell(run / "summary.csv", "max_joint_jump_rad")
    for argv in (
        ["table", str(run)],
        ["report", str(run), "--out", str(tmp_path / "rep")],
        ["view", str(run), "--html", str(tmp_path / "v.html")],
    ):
        code, err = _cli(capsys, *argv)
        _one_line(code, err, "summary.csv: line 2, column 'max_joint_jump_rad'", "cut short")
    assert not (tmp_path / "rep").exists() and not (tmp_path / "v.html").exists()


def test_summary_row_with_a_missing_column(capsys, real_run, tmp_path):
    run = _copy(real_run, tmp_path)
    lines = (run / "summary.csv").read_text().splitlines()
    lines[1] = ",".join(lines[1].split(",")[:5])  # dls: 5 of 17 cells, still a whole line
    (run / "summary.csv").write_text("\n".join(lines) + "\n")
    code, err = _cli(capsys, "table", str(run))
    _one_line(code, err, "summary.csv: line 2: no column 'pos_err_rms_mm' (has 5 of 17)")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "empty file (no header row)"),
        ("header-only", "no row for 'dls'"),
    ],
)
def test_empty_or_header_only_summary(capsys, real_run, tmp_path, text, fragment):
    run = _copy(real_run, tmp_path)
    if text == "header-only":
        text = (run / "summary.csv").read_text().splitlines()[0] + "\n"
    (run / "summary.csv").write_text(text)
    code, err = _cli(capsys, "table", str(run))
    _one_line(code, err, "summary.csv", fragment)


def test_non_numeric_summary_cell(capsys, real_run, tmp_path):
    run = _copy(real_run, tmp_path)
    lines = (run / "summary.csv").read_text().splitlines()
    cells = lines[2].split(",")
    cells[4] = "abc"
    lines[2] = ",".join(cells)
    (run / "summary.csv").write_text("\n".join(lines) + "\n")
    for argv in (["table", str(run)], ["report", str(run), "--out", str(tmp_path / "r")]):
        code, err = _cli(capsys, *argv)
        _one_line(code, err, "summary.csv: line 3, column 'pos_err_mean_mm': 'abc' is not a number")


def test_cut_or_non_utf8_steps_file(capsys, real_run, tmp_path):
    run = _copy(real_run, tmp_path)
    steps = run / "steps" / "jpi.csv"
    lines = steps.read_text().splitlines(keepends=True)
    steps.write_text("".join(lines[:12]))  # 11 of 50 rows, whole lines
    code, err = _cli(capsys, "view", str(run), "--method", "jpi", "--html", str(tmp_path / "v"))
    _one_line(code, err, "jpi.csv: 11 rows, the run has 50 steps")
    steps.write_bytes(b"step,t\n\xff\xfe\n")
    for argv in (["report", str(run), "--out", str(tmp_path / "r")], ["view", str(run)]):
        code, err = _cli(capsys, *argv)
        _one_line(code, err, "jpi.csv: not UTF-8 text")


def test_an_edited_but_well_formed_file_fails_its_checksum(capsys, real_run, tmp_path):
    run = _copy(real_run, tmp_path)
    steps = run / "steps" / "dls.csv"
    steps.write_text(steps.read_text().replace(",0.1,", ",0.2,", 1))
    code, err = _cli(capsys, "report", str(run), "--out", str(tmp_path / "r"))
    _one_line(code, err, "dls.csv: its SHA-256 differs from the one in manifest.json")


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("obstacles", 7, "key 'obstacles' must be a list of {name, center_m"),
        ("dt_s", "fast", "key 'dt_s' must be a number >= 0 or null, got \"fast\""),
        ("methods", "dls", "key 'methods' must be a list of method names"),
        ("q0", [1, "a"], "key 'q0' must be a list of numbers"),
    ],
)
def test_manifest_values_of_the_wrong_type(capsys, real_run, tmp_path, key, value, fragment):
    run = _copy(real_run, tmp_path)
    manifest = json.loads((run / "manifest.json").read_text())
    manifest[key] = value
    (run / "manifest.json").write_text(json.dumps(manifest))
    for argv in (["table", str(run)], ["view", str(run), "--html", str(tmp_path / "v")]):
        code, err = _cli(capsys, *argv)
        _one_line(code, err, "manifest.json: " + fragment)


def _dls_spec(tmp_path: Path) -> Path:
    spec = tmp_path / "dls.toml"
    spec.write_text(
        '[sweep]\nbase = "smoke"\nmethods = ["dls", "jpi"]\nseeds = 1\n'
        '[grid]\n"options.dls.damping" = [1e-10, 1e-8]\n'
    )
    return spec


@pytest.mark.slow
def test_resume_reruns_a_damaged_point_instead_of_trusting_it(tmp_path):
    from ssrms_compare.rundir.read import read_csv
    from ssrms_compare.study.sweep import run_sweep

    spec, out = _dls_spec(tmp_path), tmp_path / "sweep"
    first = run_sweep(spec, out)
    assert len(first.done) == 2
    truth = {(r["run"], r["method"]): r["pos_err_rms_mm"] for r in read_csv(out / "sweep.csv")}
    damaged = out / "points" / first.done[0]
    _cut(damaged / "summary.csv", 0.7)
    again = run_sweep(spec, out)
    assert again.done == [first.done[0]] and again.skipped == [first.done[1]]
    rows = read_csv(out / "sweep.csv")
    assert len(rows) == 4 and all(r["status"] == "done" for r in rows)
    assert {(r["run"], r["method"]): r["pos_err_rms_mm"] for r in rows} == truth
    # an edit that still parses is caught by the manifest's checksum
    summary = damaged / "summary.csv"
    summary.write_text(summary.read_text().replace("dls,50,", "dls,51,"))
    assert run_sweep(spec, out).done == [first.done[0]]


# ---------------------------------------------------------------------- pools
_ORPHAN_PARENT = textwrap.dedent(
    """
    import os, sys, time
    from ssrms_compare.experiment.pool import LocalPool
    pool = LocalPool(2)
    futures = [pool.submit_tracked(k, time.sleep, 60) for k in range(2)]
    while len(pool._where) < 2:  # both tasks started: both workers set up
        pool._drain()
        time.sleep(0.05)
    print(" ".join(map(str, sorted(pool._where.values()))), flush=True)
    time.sleep(60)
    """
)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with contextlib.suppress(OSError):  # a zombie is dead for us
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    return True


@pytest.mark.slow
def test_pool_workers_exit_when_their_parent_is_killed():
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    parent = subprocess.Popen(
        [sys.executable, "-c", _ORPHAN_PARENT], env=env, stdout=subprocess.PIPE, text=True
    )
    workers = [int(pid) for pid in parent.stdout.readline().split()]
    assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    for pid in workers:  # they ignore Ctrl-C (the parent decides)
        os.kill(pid, signal.SIGINT)
    time.sleep(0.5)
    assert all(_alive(pid) for pid in workers)
    parent.kill()
    parent.wait()
    deadline = time.monotonic() + 5.0
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in workers)


def test_a_dead_worker_is_the_culprit_of_its_task_only():
    """A SIGKILLed worker breaks the pool at once, and only its task is blamed.

    Until 2026-12-17 this failed about 1 run in 5: CPython's ``submit`` wakes the executor's
    manager thread before it spawns the new task's worker, so the manager could wait without
    that worker's sentinel and notice the kill only when the other 30 s task ended (the test
    then saw a normal result). ``LocalPool._wake`` fixes it; each kill below must be noticed
    within 10 s, long before either sleeping task would end, for either worker.
    """
    from ssrms_compare.experiment.pool import LocalPool

    pool = LocalPool(2)
    try:
        for victim_key in ("b", "a"):  # the worker spawned last, then the first
            futures = {pool.submit_tracked(key, time.sleep, 30): key for key in ("a", "b")}
            deadline = time.monotonic() + 60
            while len(pool._where) < 2 and time.monotonic() < deadline:  # both started
                pool._drain()
                time.sleep(0.05)
            os.kill(pool._where[victim_key], signal.SIGKILL)
            killed = time.monotonic()
            for future in futures:
                with pytest.raises(concurrent.futures.process.BrokenProcessPool):
                    future.result(timeout=10)
            assert time.monotonic() - killed < 10
            assert pool.culprits(["a", "b"]) == {victim_key: "killed by SIGKILL"}
            pool.rebuild()
        assert pool.submit(sum, [1, 2]).result(timeout=60) == 3
    finally:
        pool.terminate()


@pytest.mark.slow
def test_a_killed_sweep_worker_fails_only_its_run_and_sigterm_ends_the_workers(tmp_path):
    from ssrms_compare.rundir.read import read_csv

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    spec, out = _dls_spec(tmp_path), tmp_path / "sweep"
    spec.write_text(spec.read_text().replace("[1e-10, 1e-8]", "[1e-10, 1e-9, 1e-8, 1e-7]"))
    argv = [sys.executable, "-m", "ssrms_compare.cli", "sweep", str(spec), "--out", str(out)]
    argv += ["--workers", "2", "--no-progress"]
    proc = subprocess.Popen(
        argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    while not (out / "manifest.json").is_file():
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.1)
    workers = pool_workers(proc.pid)
    while not workers:  # the pool's workers (spawned: they take a few seconds to start)
        assert time.monotonic() < deadline and proc.poll() is None, "the sweep ended first"
        time.sleep(0.05)
        workers = pool_workers(proc.pid)
    # at once: the 8 runs take about 2 s from here (a 0.5 s wait let the sweep end first)
    os.kill(workers[-1], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=300)
    assert "Traceback" not in stderr
    statuses = [row["status"] for row in read_csv(out / "sweep.csv")]
    # the run the worker held fails (2 method rows), or none if it was between runs; the
    # others are run on the rebuilt pool
    failed = statuses.count("failed") // 2
    assert failed <= 1 and statuses.count("done") == 8 - 2 * failed, statuses
    assert proc.returncode == failed, stderr
    assert (f"{failed} failed" in stdout) and (("killed by SIGKILL" in stderr) == bool(failed))
    # SIGTERM: the parent stops, its workers end within 5 s, no traceback
    shutil.rmtree(out)
    proc = subprocess.Popen(
        argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    workers = []
    while not workers:  # with its workers up (else the check below would hold vacuously)
        assert proc.poll() is None
        time.sleep(0.05)
        workers = pool_workers(proc.pid) if (out / "manifest.json").is_file() else []
    proc.send_signal(signal.SIGTERM)
    clock = time.monotonic()
    _, stderr = proc.communicate(timeout=30)
    while any(_alive(pid) for pid in workers) and time.monotonic() - clock < 5.0:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in workers)
    assert proc.returncode == 143 and "Traceback" not in stderr, stderr
    assert json.loads((out / "manifest.json").read_text())["status"] == "interrupted"


# ---------------------------------------------------------------------- one line each
def test_api_misuse_raises_from_the_error_family_naming_the_argument(tmp_path):
    import numpy as np

    from ssrms_compare import load_ssrms, make_method
    from ssrms_compare.errors import SsrmsCompareError
    from ssrms_compare.experiment import load_config, run_experiment
    from ssrms_compare.report.write import write_report

    robot = load_ssrms()
    cases = [
        (lambda: make_method("dls", None), "make_method: robot must be a Robot"),
        (lambda: make_method("dls", robot).solve(robot.fk(np.zeros(7)), "abc"), "q_seed must be"),
        (lambda: load_config(None), "load_config: path must be a file path, got None"),
        (
            lambda: run_experiment(SMOKE, tmp_path / "x", methods="dls"),
            "methods must be a list of method names, got 'dls' (a string: write ['dls'])",
        ),
        (
            lambda: write_report(str(tmp_path), tmp_path / "r"),
            "write_report: run_dirs must be a list of directories",
        ),
    ]
    for call, fragment in cases:
        with pytest.raises(SsrmsCompareError) as caught:
            call()
        assert fragment in str(caught.value)
    assert not (tmp_path / "x").exists() and not (tmp_path / "r").exists()


def test_cli_paths_and_addresses_are_one_line(capsys, real_run, tmp_path):
    (tmp_path / "file").write_text("mine")
    argv = ["run", str(SMOKE), "--methods", "dls", "--out", str(tmp_path / "file" / "sub")]
    _one_line(*_cli(capsys, *argv), "/file' is a file, not a directory")
    (tmp_path / "dir").mkdir()
    code, err = _cli(capsys, "view", str(real_run), "--html", str(tmp_path / "dir"))
    _one_line(code, err, "is a directory: give a file name")
    html = tmp_path / "old.html"
    html.write_text("mine")
    code, err = _cli(capsys, "view", str(real_run), "--html", str(html))
    _one_line(code, err, "already exists; give --overwrite")
    assert html.read_text() == "mine"
    spec = _dls_spec(tmp_path)
    argv = ["sweep", str(spec), "--out", str(tmp_path / "s"), "--executor", "dask"]
    code, err = _cli(capsys, *argv, "--scheduler", "garbage://:::")
    _one_line(code, err, "--scheduler 'garbage://:::' is not a Dask scheduler address")
    assert not (tmp_path / "s").exists()


def test_a_full_disk_names_the_file(capsys, tmp_path, monkeypatch):
    import errno

    from ssrms_compare.rundir import atomic

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", full)
    code, err = _cli(capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(tmp_path / "r"))
    _one_line(code, err, "cannot write ", "waypoints.csv: No space left on device")
    assert not [p for p in tmp_path.iterdir()]  # nothing half-written


# ---------------------------------------------------------------------- start warnings
_START = (
    '[experiment]\nrobot = "ssrms"\nmode = "track"\nmethods = ["dls"]\nseed = 0\n'
    "[start]\npose = [0.5969, 0.4214, -1.7, 0.0, 0.53, -0.848, 0.0]\n"
    "q0 = [0.229788215235, 1.570887965509, 0.661078880681, -2.409917416912, "
    "0.178063645562, -1.341008112542, 0.453503583614]\n"
    '[trajectory]\ndt_s = 0.1\n[[trajectory.segments]]\nkind = "line"\n'
)


def test_start_inside_an_obstacle_is_a_warning_in_the_manifest(tmp_path):
    import numpy as np

    from ssrms_compare.experiment import plan_experiment, run_experiment
    from ssrms_compare.model.collision import ClearanceQuery

    config = tmp_path / "inside.toml"
    config.write_text(
        _START + "end_s = 1.0\nto = [0.625, 0.255, -1.8, 0.0, 0.5299, -0.848, 0.0]\n"
        '[[obstacles]]\nname = "in"\ncenter_m = [0.5969, 0.4214, -1.7]\nradius_m = 0.5\n'
    )
    plan = plan_experiment(config)
    (warning,) = plan.warnings
    task = plan.tasks[0]
    robot = __import__("ssrms_compare").load_ssrms()
    clearance = ClearanceQuery(robot, task.obstacles).min_distance(np.array(task.q_start))
    assert clearance < 0
    assert "inside obstacle 'in'" in warning and f"clearance {clearance * 1e3:.0f} mm" in warning
    run = run_experiment(config, tmp_path / "run")
    assert json.loads((run / "manifest.json").read_text())["warnings"] == [warning]


def test_a_first_waypoint_out_of_speed_is_a_warning(tmp_path):
    import numpy as np

    from ssrms_compare.experiment import plan_experiment

    far = tmp_path / "far.toml"
    far.write_text(_START + "end_s = 0.1\nto = [0.625, 0.255, -3.422, 0.0, 0.5299, -0.848, 0.0]\n")
    plan = plan_experiment(far)
    (warning,) = plan.warnings
    start = np.array([0.5969, 0.4214, -1.7])
    first = np.array(plan.waypoint_poses[0][:3])
    speed = np.linalg.norm(first - start) / 0.1  # the pose as written, not FK: within 1e-6 m
    assert f"the tool would need {speed:.3g} m/s" in warning
    assert "more than the joint velocity limits allow" in warning
    near = tmp_path / "near.toml"  # the same line in 10 s: no warning
    near.write_text(
        _START + "end_s = 10.0\nto = [0.625, 0.255, -3.422, 0.0, 0.5299, -0.848, 0.0]\n"
    )
    assert plan_experiment(near).warnings == ()


def test_a_pool_that_breaks_between_two_submits_fails_no_run_and_is_rebuilt():
    """The sweep's scheduler when the pool refuses a submit (a worker died after the last
    wait): no traceback, the refused run is run on the rebuilt pool, nothing is lost."""
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool
    from types import SimpleNamespace

    from ssrms_compare.experiment.pool import LocalPool
    from ssrms_compare.study import sweep

    class Pool(LocalPool):
        def __init__(self):
            self.workers, self.rebuilds, self.submits = 1, 0, 0

        def submit_tracked(self, key, fn, *args):
            self.submits += 1
            if self.submits == 2 and self.rebuilds == 0:
                raise BrokenProcessPool("A child process terminated abruptly")
            future = Future()
            future.set_result({"run": key})
            return future

        def culprits(self, keys, timeout_s=3.0):
            return {}

        def rebuild(self):
            self.rebuilds += 1

    runs = [SimpleNamespace(run_id=f"r{k}", data={}, where="w", stem="s") for k in range(3)]
    tasks = [sweep._Task(f"0/{run.run_id}", 0, run) for run in runs]
    pool = Pool()
    outcomes = list(sweep._outcomes(pool, tasks))
    assert [(task.run.run_id, files, reason) for task, files, reason in outcomes] == [
        ("r0", {"run": "0/r0"}, ""),
        ("r1", {"run": "0/r1"}, ""),
        ("r2", {"run": "0/r2"}, ""),
    ]
    assert pool.rebuilds == 1
