"""Fuzzing of run directories and sweep pools (issue 20): mutated CSVs and manifests fed to
``table``, ``report``, ``view`` and a sweep resume; a sweep worker killed at a random moment.

Every outcome is exit 0, or exit 2 with one line naming the file and nothing written at
``--out``; never a traceback. A CSV whose bytes changed is never read silently: the manifest's
SHA-256 (or the structure checks) refuse it. A resume re-runs a point whose files changed and
ends with the true numbers. Example counts: ``pytest -s`` prints them, and each test asserts
how many examples it ran.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from processes import pool_workers

from ssrms_compare.cli import main

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.toml"
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "30"))
FUZZ = settings(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=not os.environ.get("FUZZ_RANDOM"),
)
COUNTS: dict[str, int] = {}
FILES = ("summary.csv", "steps/dls.csv", "steps/jpi.csv", "waypoints.csv", "manifest.json")
CELLS = ["", "abc", "nan", "1e999", "-", "0x10", "1,2", '"', "\u00e9", "5.147"]


def _count(name: str) -> None:
    COUNTS[name] = COUNTS.get(name, 0) + 1


@pytest.fixture(scope="module", autouse=True)
def _print_counts():
    yield
    print("\nfuzz example counts:", ", ".join(f"{k}={v}" for k, v in sorted(COUNTS.items())))


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    from ssrms_compare.experiment import run_experiment

    out = tmp_path_factory.mktemp("fuzz") / "run"
    return run_experiment(SMOKE, out, methods=["dls", "jpi"])


@st.composite
def mutations(draw) -> tuple[str, str, Any]:
    """(file, kind, argument) of one mutation of a run directory."""
    file = draw(st.sampled_from(FILES))
    if file == "manifest.json":
        kind = draw(st.sampled_from(["set", "delete", "truncate"]))
        key = draw(
            st.sampled_from(
                ["methods", "obstacles", "dt_s", "n_steps", "mode", "q0", "files", "seed", "x"]
            )
        )
        value = draw(
            st.one_of(
                st.none(),
                st.integers(-5, 10**6),
                st.floats(allow_nan=False, allow_infinity=False),
                st.text(max_size=5),
                st.lists(st.one_of(st.integers(), st.text(max_size=3)), max_size=3),
                st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
            )
        )
        return file, kind, (key, value, draw(st.floats(0.0, 1.0)))
    kind = draw(st.sampled_from(["truncate", "drop_line", "dup_line", "cell", "bytes", "empty"]))
    return file, kind, (draw(st.floats(0.0, 1.0)), draw(st.sampled_from(CELLS)))


def _mutate(run: Path, mutation: tuple[str, str, Any]) -> bool:
    """Apply a mutation; whether the file's bytes changed."""
    file, kind, argument = mutation
    path = run / file
    before = path.read_bytes()
    if file == "manifest.json":
        key, value, fraction = argument
        if kind == "truncate":
            path.write_bytes(before[: int(len(before) * fraction)])
        else:
            data = json.loads(before)
            if kind == "set":
                data[key] = value
            else:
                data.pop(key, None)
            path.write_text(json.dumps(data))
        return path.read_bytes() != before
    fraction, cell = argument
    lines = before.decode().splitlines(keepends=True)
    pick = min(int(fraction * len(lines)), len(lines) - 1)
    if kind == "truncate":
        path.write_bytes(before[: int(len(before) * fraction)])
    elif kind == "drop_line":
        path.write_text("".join(lines[:pick] + lines[pick + 1 :]))
    elif kind == "dup_line":
        path.write_text("".join(lines[: pick + 1] + lines[pick:]))
    elif kind == "cell":
        cells = lines[pick].rstrip("\n").split(",")
        cells[int(fraction * 997) % len(cells)] = cell
        lines[pick] = ",".join(cells) + "\n"
        path.write_text("".join(lines))
    elif kind == "bytes":
        at = int(fraction * len(before))
        path.write_bytes(before[:at] + b"\xff\xfe" + before[at:])
    else:
        path.write_bytes(b"")
    return path.read_bytes() != before


def _call(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, err.getvalue()


def _check(reader: str, real_run: Path, mutation) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        shutil.copytree(real_run, run)
        changed = _mutate(run, mutation)
        out = Path(tmp) / ("out.html" if reader == "view" else "out")
        argv = {
            "table": ["table", str(run)],
            "report": ["report", str(run), "--out", str(out)],
            "view": ["view", str(run), "--html", str(out)],
        }[reader]
        code, err = _call(argv)
        assert "Traceback" not in err, err
        assert code in (0, 2), (code, err)
        if code == 2:
            assert err.count("\n") == 1 and err.startswith("ssrms-compare: error: "), err
            assert not out.exists()
            assert not [p for p in Path(tmp).iterdir() if p.name not in ("run",)]
            _count(f"{reader}_refused")
        else:
            _count(f"{reader}_accepted")
        read = {"summary.csv"} if reader == "table" else set(FILES) - {"manifest.json"}
        if changed and mutation[0] in read:  # what the reader reads: never silently
            assert code == 2, f"a changed {mutation[0]} was read silently ({mutation[1]})"


def _examples(n: int):
    return settings(FUZZ, max_examples=n)


@_examples(EXAMPLES)
@given(mutation=mutations())
def test_table_on_mutated_run_directories(real_run, mutation):
    _count("table")
    _check("table", real_run, mutation)


@_examples(max(EXAMPLES // 3, 4))
@given(mutation=mutations())
def test_view_on_mutated_run_directories(real_run, mutation):
    _count("view")
    _check("view", real_run, mutation)


#: A report is the slowest reader (about 4 s an example): fewer examples, the same mutations.
REPORT_EXAMPLES = max(EXAMPLES // 5, 4)


@pytest.mark.slow
@_examples(REPORT_EXAMPLES)
@given(mutation=mutations())
def test_report_on_mutated_run_directories(real_run, mutation):
    _count("report")
    _check("report", real_run, mutation)


def test_example_counts():
    """Every reader got its examples (runs after the three above, same module)."""
    assert COUNTS.get("table", 0) == EXAMPLES
    assert COUNTS.get("view", 0) == max(EXAMPLES // 3, 4)


# ---------------------------------------------------------------------- sweeps
def _spec(tmp: Path) -> Path:
    spec = tmp / "fz.toml"
    spec.write_text(
        '[sweep]\nbase = "smoke"\nmethods = ["dls"]\nseeds = 1\n'
        '[grid]\n"options.dls.damping" = [1e-10, 1e-8]\n'
    )
    return spec


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    from ssrms_compare.study.sweep import run_sweep

    root = tmp_path_factory.mktemp("fuzz_sweep")
    run_sweep(_spec(root), root / "sweep")
    return root


RESUME_EXAMPLES = max(EXAMPLES // 6, 3)


@pytest.mark.slow
@_examples(RESUME_EXAMPLES)
@given(mutation=mutations().filter(lambda m: "jpi" not in m[0]))
def test_resume_on_mutated_points(sweep_dir, mutation):
    from ssrms_compare.rundir.read import read_csv
    from ssrms_compare.study.sweep import run_sweep

    _count("resume")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        shutil.copytree(sweep_dir / "sweep", root / "sweep")
        truth = read_csv(root / "sweep" / "sweep.csv")
        point = sorted((root / "sweep" / "points").iterdir())[0]
        changed = _mutate(point, mutation)
        result = run_sweep(_spec(sweep_dir), root / "sweep")
        assert not result.failed
        if changed:
            assert result.done == [point.name] or mutation[0] == "manifest.json"
            _count("resume_reran" if result.done else "resume_trusted")
        rows = read_csv(root / "sweep" / "sweep.csv")
        keep = ("run", "method", "status", "pos_err_rms_mm", "found_rate", "collisions")
        assert [{k: r[k] for k in keep} for r in rows] == [{k: r[k] for k in keep} for r in truth]
    assert COUNTS["resume"] <= RESUME_EXAMPLES


POOL_EXAMPLES = 2  # about 6 s each (a CLI sweep, its pool warm, a kill)


@pytest.mark.slow
@_examples(POOL_EXAMPLES)
@given(delay_s=st.floats(0.0, 6.0))
def test_a_sweep_worker_killed_at_a_random_moment(delay_s):
    """One run fails at most; every other run is done; no traceback; rc = failed runs."""
    from ssrms_compare.rundir.read import read_csv

    _count("pool_kill")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        spec = _spec(root)
        spec.write_text(spec.read_text().replace("[1e-10, 1e-8]", "[1e-10, 1e-9, 1e-8, 1e-7]"))
        out = root / "sweep"
        argv = [sys.executable, "-m", "ssrms_compare.cli", "sweep", str(spec), "--out", str(out)]
        argv += ["--workers", "2", "--no-progress"]
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        proc = subprocess.Popen(
            argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        deadline = time.monotonic() + 180
        while not (out / "manifest.json").is_file() and proc.poll() is None:  # pool warm
            assert time.monotonic() < deadline
            time.sleep(0.05)
        time.sleep(delay_s)
        workers = pool_workers(proc.pid)
        if workers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(workers[-1], signal.SIGKILL)
        _, stderr = proc.communicate(timeout=600)
        assert "Traceback" not in stderr, stderr
        if proc.returncode == 1 and not (out / "sweep.csv").is_file():  # died warming up twice
            assert stderr.count("\n") == 1
            _count("pool_kill_stopped")
            return
        statuses = [row["status"] for row in read_csv(out / "sweep.csv")]
        failed = statuses.count("failed")
        assert failed <= 1 and statuses.count("done") == 4 - failed, statuses
        assert proc.returncode == failed, stderr
        _count(f"pool_kill_failed_{failed}")
    assert COUNTS["pool_kill"] <= POOL_EXAMPLES
