"""The ``ssrms-compare`` command line: every subcommand, and one line with exit 2 for bad input."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from ssrms_compare import pose_from_paper
from ssrms_compare.cli import build_parser, main
from ssrms_compare.model.paper import THETA_INI

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "ssrms_compare" / "experiments" / "smoke.toml"
X_INI = ["0.5969", "0.4214", "-1.7", "0", "0.53", "-0.848", "0"]


def run_cli(capsys, *argv):
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse: --help, bad arguments
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, *fragments):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("ssrms-compare: error: ")
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def test_run_then_table(capsys, tmp_path):
    """``run`` prints the table that ``table`` prints (the report's, tests/test_cli_report.py)."""
    out_dir = tmp_path / "run"
    code, out, err = run_cli(
        capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(out_dir), "--seed", "3"
    )
    assert code == 0, err
    assert f"run directory: {out_dir}" in out
    printed_by_run = out.split("run directory:")[0].strip()
    assert printed_by_run.splitlines()[0] == "**smoke: one row per method (summary.csv)**"
    assert printed_by_run.splitlines()[2].startswith("| method | found | pos. max [mm]")
    assert json.loads((out_dir / "manifest.json").read_text())["seed"] == 3

    code, out, _ = run_cli(capsys, "table", str(out_dir))
    assert code == 0 and out.strip() == printed_by_run
    with open(out_dir / "summary.csv", newline="") as stream:
        (summary,) = list(csv.DictReader(stream))
    lines = out.strip().splitlines()
    assert lines[4].startswith("| dls | 100.0% |")
    assert f"| {int(summary['collisions'])} |" in lines[4]


def test_run_accepts_an_experiment_name(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(capsys, "run", "smoke", "--methods", "dls")
    assert code == 0, err
    assert (tmp_path / "runs" / "smoke" / "summary.csv").is_file()
    code, _, err = run_cli(capsys, "run", "quick/random_poses", "--methods", "dls")
    assert code == 0, err
    assert (
        json.loads((tmp_path / "runs/quick/random_poses/manifest.json").read_text())["n_steps"]
        == 30
    )


def test_list(capsys):
    code, out, _ = run_cli(capsys, "list")
    assert code == 0
    assert "methods:" in out and "  dls " in out
    assert "free_motion " in out and "Paper V-A" in out
    assert "random_poses " in out and "static_obstacles " in out
    assert "quick/free_motion " in out
    # the sweep specs too, by the name `sweep` takes, with their descriptions
    assert "sweeps (" in out and "  seeds " in out and "  quick/pso_size " in out
    assert "10 seeds of ik-han" in out


def test_fk_matches_the_model(capsys, ssrms):
    q = list(THETA_INI)
    code, out, _ = run_cli(capsys, "fk", *map(str, q), "--json")
    assert code == 0
    pose = json.loads(out)["pose"]
    # the paper frame: FK(theta_ini) is the paper's x_ini to 0.9 mm
    np.testing.assert_allclose(pose[:3], [0.5969, 0.4214, -1.7], atol=1e-3)
    np.testing.assert_allclose(pose_from_paper(pose).homogeneous, ssrms.fk(np.array(q)).homogeneous)


def test_ik_reaches_the_pose(capsys, ssrms):
    code, out, err = run_cli(capsys, "ik", "--pose", *X_INI, "--method", "dls", "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["found"] and result["method"] == "dls"
    target = pose_from_paper([float(v) for v in X_INI], normalize=True)
    reached = ssrms.fk(np.array(result["q"]))
    assert np.linalg.norm(reached.translation - target.translation) < 1e-9
    assert result["pos_err_m"] == pytest.approx(
        np.linalg.norm(target.translation - reached.translation), abs=1e-12
    )
    assert result["rot_err_rad"] < 1e-9
    code, out, _ = run_cli(capsys, "ik", "--pose", *X_INI, "--method", "dls")
    assert "found:             yes" in out and "position error:" in out
    # Out of reach: found is no, exit code 1.
    code, out, _ = run_cli(
        capsys, "ik", "--pose", "9", "9", "9", "1", "0", "0", "0", "--method", "dls"
    )
    assert code == 1 and "found:             no" in out
    # In the user's terms first (the reach), the method's internals after.
    code, out, _ = run_cli(capsys, "ik", "--pose", "9", "9", "9", "1", "0", "0", "0")
    reason = next(line for line in out.splitlines() if line.startswith("reason:"))
    assert reason.split(None, 1)[1].startswith(
        "beyond the arm's reach of 4.179 m: the target is 15.71 m from the first joint"
    )
    assert reason.index("details: no feasible elbow orientation") > reason.index("reach of")
    # IK-HAN says why: the wrist point is too close to the shoulder for eq. (31).
    code, out, _ = run_cli(
        capsys, "ik", "--pose", "0", "0", "0", "1", "0", "0", "0", "--method", "ik-han", "--json"
    )
    result = json.loads(out)
    assert code == 1 and not result["found"]
    assert result["reason"].startswith("within the arm's reach of 4.179 m")
    assert "out of reach" in result["reason"] and "eq. (31)" in result["reason"]


@pytest.mark.parametrize(
    ("argv", "fragments"),
    [
        (("run", "no_such_experiment"), ("no config file or experiment named",)),
        (("run", "missing.toml"), ("missing.toml: config file not found",)),
        (("run", str(SMOKE), "--methods", "dls,foo"), ("--methods: unknown method 'foo'",)),
        (("run", str(SMOKE), "--jobs", "0"), ("--jobs", "must be an integer >= 1, got '0'")),
        (("run", str(SMOKE), "--seed", "x"), ("--seed", "must be an integer >= 0, got 'x'")),
        (("fk", "1", "2", "3"), ("fk",)),
        (("fk", "1", "2", "3", "4", "5", "6", "nan"), ("not a finite number: 'nan'",)),
        (("ik", "--pose", "0", "0", "0", "1", "1", "0", "0"), ("--pose: quaternion", "norm 1.41")),
        (("ik", "--pose", *X_INI, "--method", "nope"), ("unknown method 'nope'",)),
        (("ik", "--pose", *X_INI, "--seed-q", "1", "2"), ("--seed-q",)),
        (("table", "/no/such/run"), ("run directory not found",)),
        (("table", str(REPO)), ("has no summary.csv",)),
        (("table", str(REPO), "--format", "xml"), ("invalid choice: 'xml'",)),
        (("frobnicate",), ("invalid choice: 'frobnicate'",)),
        ((), ("the following arguments are required: COMMAND",)),
    ],
)
def test_bad_input_is_one_line_exit_2(capsys, argv, fragments):
    code, _, err = run_cli(capsys, *argv)
    assert_one_line_error(code, err, *fragments)


def test_bad_config_is_one_line_and_writes_nothing(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMOKE.read_text().replace("dt_s = 0.1", "dt_s = = 0.1"))
    out_dir = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", str(bad), "--out", str(out_dir))
    assert_one_line_error(code, err, f"{bad}: malformed TOML")
    bad.write_text(SMOKE.read_text().replace("dt_s = 0.1", "dt_s = 0.1\nstep = 1"))
    code, _, err = run_cli(capsys, "run", str(bad), "--out", str(out_dir))
    assert_one_line_error(code, err, f"{bad}: unknown key 'trajectory.step'")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_report_and_reproduce_call_their_modules(capsys, tmp_path, monkeypatch):
    calls = []
    report = types.ModuleType("ssrms_compare.report.write")
    report.write_report = lambda runs, out: calls.append(("report", runs, out)) or out / "r.md"
    reproduce = types.ModuleType("ssrms_compare.report.reproduce")
    reproduce.reproduce = lambda out, quick, progress: (
        calls.append(("reproduce", out, quick)) or out
    )
    monkeypatch.setitem(sys.modules, "ssrms_compare.report.write", report)
    monkeypatch.setitem(sys.modules, "ssrms_compare.report.reproduce", reproduce)
    code, out, _ = run_cli(capsys, "report", str(tmp_path), str(tmp_path), "--out", "rep")
    assert code == 0 and out.strip() == str(Path("rep") / "r.md")
    assert calls[-1] == ("report", [tmp_path, tmp_path], Path("rep"))
    code, out, _ = run_cli(capsys, "reproduce", "--quick")
    assert code == 0 and calls[-1] == ("reproduce", Path("reproduction"), True)
    code, _, err = run_cli(capsys, "report", str(tmp_path / "nothing"))
    assert_one_line_error(code, err, "run directory not found")


def test_every_subcommand_has_help(capsys):
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices  # the subcommands argparse knows
    assert set(commands) == {
        "run",
        "table",
        "list",
        "compile",
        "fk",
        "ik",
        "report",
        "reproduce",
        "view",
        "sweep",
        "arm",
    }
    for name in commands:
        code, out, _ = run_cli(capsys, name, "--help")
        assert code == 0 and out.startswith(f"usage: ssrms-compare {name}")


def test_the_installed_entry_point_prints_no_traceback(tmp_path):
    """The real process: exit code 2 and one line on stderr."""
    bad = tmp_path / "bad.toml"
    bad.write_text("[experiment\n")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-m", "ssrms_compare.cli", "run", str(bad)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "malformed TOML" in proc.stderr


# ---------------------------------------------------------------------- issue 12
def _dead_pid() -> int:
    """The pid of a process that has exited."""
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(done.stdout)


def _debris(parent: Path, name: str, pid: int, owner: bool = True, extra: str | None = None):
    staging = parent / f".{name}.partial-{pid}-123"
    (staging / "steps").mkdir(parents=True)
    (staging / "steps" / "dls.csv").write_text("step\n")
    (staging / "waypoints.csv").write_text("step\n")
    if owner:
        record = {"pid": pid, "host": os.uname().nodename, "started_unix_s": 0.0}
        (staging / ".ssrms-compare-owner.json").write_text(json.dumps(record))
    if extra:
        (staging / extra).write_text("mine")
    return staging


def test_the_next_run_removes_debris_of_dead_runs_only(capsys, tmp_path):
    """SIGKILL debris: dead owner -> removed; live owner, foreign file, other name -> kept."""
    dead = _dead_pid()
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        removed = [
            _debris(tmp_path, "x", dead),
            _debris(tmp_path, "x", _dead_pid(), owner=False),  # an older version's debris
        ]
        kept = [
            _debris(tmp_path, "x", sleeper.pid),  # a run still going
            _debris(tmp_path, "x", _dead_pid(), extra="notes.txt"),  # not only run files
            _debris(tmp_path, "y", dead),  # another run's place
        ]
        code, _, err = run_cli(
            capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(tmp_path / "x")
        )
        assert code == 0, err
        assert not any(p.exists() for p in removed)
        assert all(p.exists() for p in kept)
        assert not list((tmp_path / "x").glob(".ssrms-compare-owner*"))  # not published
    finally:
        sleeper.kill()
        sleeper.wait()


def test_run_refuses_a_previous_run_without_overwrite(capsys, tmp_path):
    out = tmp_path / "run"
    assert run_cli(capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(out))[0] == 0
    before = (out / "manifest.json").read_bytes()
    code, _, err = run_cli(capsys, "run", str(SMOKE), "--methods", "jpi", "--out", str(out))
    assert_one_line_error(code, err, "already holds a run", "--overwrite")
    assert (out / "manifest.json").read_bytes() == before
    (out / "notes.txt").write_text("mine")
    code, _, err = run_cli(
        capsys, "run", str(SMOKE), "--methods", "jpi", "--out", str(out), "--overwrite"
    )
    assert_one_line_error(code, err, "files a run did not write (notes.txt)")
    assert (out / "notes.txt").read_text() == "mine" and (out / "steps" / "dls.csv").is_file()
    (out / "notes.txt").unlink()
    code, _, err = run_cli(
        capsys, "run", str(SMOKE), "--methods", "jpi", "--out", str(out), "--overwrite"
    )
    assert code == 0, err
    assert sorted(p.name for p in (out / "steps").iterdir()) == ["jpi.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging left


def test_report_out_rules(capsys, tmp_path, monkeypatch):
    """--out: refused when it holds something else; removed again when the report fails."""
    run = tmp_path / "run"
    assert run_cli(capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(run))[0] == 0
    other = tmp_path / "thesis"
    other.mkdir()
    (other / "thesis.tex").write_text("mine")
    code, _, err = run_cli(capsys, "report", str(run), "--out", str(other))
    assert_one_line_error(code, err, "holds no previous report (no index.json)")
    assert sorted(p.name for p in other.iterdir()) == ["thesis.tex"]

    import ssrms_compare.report.write as report_write
    from ssrms_compare.errors import InvalidInputError

    def broken(*args):
        raise InvalidInputError("a figure failed")

    monkeypatch.setattr(report_write, "run_section", broken)
    code, _, err = run_cli(capsys, "report", str(run), "--out", str(tmp_path / "a" / "b"))
    assert_one_line_error(code, err, "a figure failed")
    assert not (tmp_path / "a").exists()


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["fk", "1", "2", "3", "4", "5", "6"], "has 7 joints: give 7 angles q1..q7 [rad], got 6"),
        (["ik", "--method", "rbf-nn", "--pose", *X_INI], "cannot solve a lone pose; run it"),
        (["ik", "--pose", "1e308", "1e308", "1e308", "1", "0", "0", "0"], "times its reach"),
        (["ik", "--method", "pink", "--pose", "1e50", "0", "0", "1", "0", "0", "0"], "reach"),
    ],
)
def test_issue_12_messages(capsys, argv, fragment):
    code, _, err = run_cli(capsys, *argv)
    assert_one_line_error(code, err, fragment)


def test_version_and_failure_reasons(capsys):
    from ssrms_compare import __version__

    code, out, _ = run_cli(capsys, "--version")
    assert code == 0 and out.strip() == f"ssrms-compare {__version__}"
    for method in ("dls", "jpi"):
        code, out, _ = run_cli(
            capsys, "ik", "--method", method, "--pose", "30", "0", "0", "1", "0", "0", "0"
        )
        assert code == 1
        (reason,) = [line for line in out.splitlines() if line.startswith("reason:")]
        assert "m and" in reason and "from the target" in reason


def _wait_for(
    base: Path, pattern: str, process: subprocess.Popen, timeout_s: float = 120.0
) -> None:
    import time

    start = time.monotonic()
    while not list(base.glob(pattern)):
        assert process.poll() is None, "the run ended before it could be signalled"
        assert time.monotonic() - start < timeout_s
        time.sleep(0.02)


@pytest.mark.slow
def test_sigterm_is_clean_and_sigkill_debris_is_collected(tmp_path):
    """Real processes: SIGTERM -> exit 143, one line, nothing left (parents included);
    SIGKILL -> debris, which the next run into the same place removes."""
    import signal

    env = dict(os.environ, PYTHONPATH=str(REPO))
    command = [sys.executable, "-m", "ssrms_compare.cli", "run", "free_motion", "--no-progress"]
    out = tmp_path / "new" / "deep" / "x"
    process = subprocess.Popen(
        [*command, "--out", str(out)],
        env=env,
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_for(tmp_path, "new/deep/.x.partial-*/steps/*.csv", process)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 128 + signal.SIGTERM
    assert err.strip().splitlines() == ["ssrms-compare: terminated (SIGTERM)"]
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # 'new/deep' removed too

    out = tmp_path / "x"
    process = subprocess.Popen(
        [*command, "--out", str(out)],
        env=env,
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _wait_for(tmp_path, ".x.partial-*/steps/*.csv", process)
    process.kill()
    process.wait(timeout=60)
    (debris,) = tmp_path.glob(".x.partial-*")
    done = subprocess.run(
        [*command[:-2], "smoke", "--methods", "dls", "--no-progress", "--out", str(out)],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert not debris.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x"]


def test_report_says_up_front_what_no_run_compared(capsys, tmp_path):
    run = tmp_path / "run"
    assert run_cli(capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(run))[0] == 0
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["skipped_methods"] = [
        {"method": "pink", "reason": "not installed: pip install 'ssrms_compare[pink]'"},
        {"method": "ik-han", "reason": "method 'ik-han' does not apply to robot 'panda': ..."},
    ]
    (run / "manifest.json").write_text(json.dumps(manifest))
    assert run_cli(capsys, "report", str(run), "--out", str(tmp_path / "rep"))[0] == 0
    lines = (tmp_path / "rep" / "report.md").read_text().splitlines()
    assert lines[2] == (
        "**Not compared in this report** (skipped in every run): `pink`: not installed: "
        "pip install 'ssrms_compare[pink]'."
    )


def test_run_off_a_terminal_prints_one_progress_line_per_method(capsys, tmp_path):
    out = tmp_path / "run"
    code, _, err = run_cli(capsys, "run", str(SMOKE), "--methods", "dls,jpi", "--out", str(out))
    assert code == 0
    lines = [line for line in err.splitlines() if line.startswith("smoke: ")]
    assert [line.split()[1] for line in lines] == ["dls", "jpi"]
    assert lines[0].startswith("smoke: dls done (50/100 steps), ") and "left" in lines[0]
    assert (
        lines[1].startswith("smoke: jpi done (100/100 steps), ") and "about 0.0 s left" in lines[1]
    )
    _, _, err = run_cli(
        capsys, "run", str(SMOKE), "--methods", "dls", "--out", str(out), "--no-progress"
    )
    assert "smoke:" not in err


def test_compile_fills_the_cache_and_says_how_long_it_took():
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "ssrms_compare.cli", "compile"],
        capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    line = out.stdout.strip()
    assert line.startswith("compiled kernels ready in ") and "s of CPU; " in line
    assert "specialisations compiled" in line and line.endswith("cached from now on)")
    seconds = float(line.split("ready in ")[1].split(" s")[0])
    assert 0.0 < seconds < 300.0
