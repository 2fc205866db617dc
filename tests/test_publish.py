"""Publishing is a compare-and-swap (issue 20, deliver 1): ``ssrms_compare.rundir.staging``.

A result is put in place by one rename, only if its destination still holds what it held when
the command started; otherwise exit 2, one line, and the staged result kept beside it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ssrms_compare.cli import main
from ssrms_compare.errors import PublishConflictError
from ssrms_compare.rundir import staging
from ssrms_compare.rundir.staging import snapshot, staged

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "experiments" / "smoke.toml"


def _write_run(directory: Path, tag: str) -> None:
    (directory / "steps").mkdir()
    (directory / "steps" / "dls.csv").write_text(f"step\n{tag}\n")
    (directory / "summary.csv").write_text(f"method\n{tag}\n")
    (directory / "manifest.json").write_text(f'{{"tag": "{tag}"}}\n')


def _names(parent: Path) -> list[str]:
    return sorted(p.name.split("-")[0] for p in parent.iterdir())


def test_absent_destination_published(tmp_path):
    out = tmp_path / "a" / "run"
    with staged(out) as tmp:
        _write_run(tmp, "one")
    assert (out / "summary.csv").read_text() == "method\none\n"
    assert not (out / staging.OWNER_FILE).exists()
    assert _names(tmp_path / "a") == ["run"]


def test_a_run_published_meanwhile_is_not_replaced(tmp_path):
    out = tmp_path / "run"
    with (
        pytest.raises(PublishConflictError, match="changed while this command ran") as caught,
        staged(out) as tmp,
    ):
        _write_run(tmp, "late")
        out.mkdir()
        _write_run(out, "first")  # another command's run, published first
    assert (out / "summary.csv").read_text() == "method\nfirst\n"
    kept = [p for p in tmp_path.iterdir() if ".unpublished-" in p.name]
    assert len(kept) == 1 and str(kept[0]) in str(caught.value)
    assert (kept[0] / "summary.csv").read_text() == "method\nlate\n"
    assert not (kept[0] / staging.OWNER_FILE).exists()


def test_a_user_file_added_during_an_overwrite_is_kept(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    _write_run(out, "old")
    before = snapshot(out)
    with (
        pytest.raises(PublishConflictError, match=r"added notes\.txt"),
        staged(out, expected=before) as tmp,
    ):
        _write_run(tmp, "new")
        (out / "notes.txt").write_text("mine")
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "summary.csv").read_text() == "method\nold\n"
    assert not list(tmp_path.glob(".run.*"))  # no staging or old copy left


def test_an_edited_previous_run_is_not_replaced(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    _write_run(out, "old")
    before = snapshot(out)
    time.sleep(0.01)
    (out / "summary.csv").write_text("method\nedited by hand, longer\n")
    with (
        pytest.raises(PublishConflictError, match=r"changed summary\.csv"),
        staged(out, expected=before) as tmp,
    ):
        _write_run(tmp, "new")
    assert "edited" in (out / "summary.csv").read_text()


def test_unchanged_previous_run_replaced(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    _write_run(out, "old")
    with staged(out, expected=snapshot(out)) as tmp:
        _write_run(tmp, "new")
    assert (out / "summary.csv").read_text() == "method\nnew\n"
    assert _names(tmp_path) == ["run"]


def test_removed_destination_is_a_conflict(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    _write_run(out, "old")
    with (
        pytest.raises(PublishConflictError, match="removed"),
        staged(out, expected=snapshot(out)) as tmp,
    ):
        _write_run(tmp, "new")
        for path in sorted(out.rglob("*"), reverse=True):
            path.rmdir() if path.is_dir() else path.unlink()
        out.rmdir()
    assert not out.exists()


def test_rename_noreplace_refuses_an_existing_target(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    with pytest.raises(FileExistsError):
        staging.rename_noreplace(tmp_path / "a", tmp_path / "b")  # even an empty one
    staging.rename_noreplace(tmp_path / "a", tmp_path / "c")
    assert (tmp_path / "c").is_dir() and not (tmp_path / "a").exists()


_RACER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from ssrms_compare.errors import PublishConflictError
    from ssrms_compare.rundir.staging import staged
    out, tag, ready, go = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3]), Path(sys.argv[4])
    try:
        with staged(out) as tmp:
            (tmp / "summary.csv").write_text("method\\n" + tag + "\\n")
            (tmp / "manifest.json").write_text("{}")
            ready.write_text("")
            while not go.exists():
                time.sleep(0.001)
    except PublishConflictError as exc:
        print(exc)
        sys.exit(2)
    """
)


def test_a_real_two_process_race_has_one_winner(tmp_path):
    """Two processes stage into one absent destination and publish at the same moment."""
    out, go = tmp_path / "runA", tmp_path / "go"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _RACER, str(out), tag, str(tmp_path / f"ready-{tag}"), str(go)],
            env=env,
            stdout=subprocess.PIPE,
            text=True,
        )
        for tag in ("p", "q")
    ]
    deadline = time.monotonic() + 120
    while not all((tmp_path / f"ready-{t}").exists() for t in "pq"):
        assert time.monotonic() < deadline
        time.sleep(0.01)
    go.write_text("")
    results = [(proc.wait(timeout=60), proc.stdout.read()) for proc in procs]
    codes = sorted(code for code, _ in results)
    assert codes == [0, 2], results
    loser = next(text for code, text in results if code == 2)
    winner_tag = (out / "summary.csv").read_text().split()[1]
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("runA.unpublished-")]
    assert len(kept) == 1 and kept[0].name in loser
    assert (kept[0] / "summary.csv").read_text().split()[1] != winner_tag
    assert not list(tmp_path.glob(".runA.*"))


@pytest.mark.slow
def test_run_into_a_directory_that_gets_a_user_file(capsys, tmp_path, monkeypatch):
    """The CLI: a notes.txt put into --out during the run is kept; exit 2, one line."""
    from ssrms_compare.rundir import files

    out = tmp_path / "run"
    out.mkdir()
    write_summary = files.write_summary

    def and_a_user_file(*args, **kwargs):
        (out / "notes.txt").write_text("mine")
        write_summary(*args, **kwargs)

    monkeypatch.setattr(files, "write_summary", and_a_user_file)
    code = main(["run", str(SMOKE), "--methods", "dls", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "changed while this command ran (it now holds notes.txt)" in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    kept = [p for p in tmp_path.iterdir() if p.name.startswith("run.unpublished-")]
    assert len(kept) == 1 and kept[0].name in err and (kept[0] / "manifest.json").is_file()


def test_report_over_a_report_with_a_user_file_is_refused(tmp_path):
    from ssrms_compare.errors import InvalidInputError
    from ssrms_compare.report.write import check_report_dir

    out = tmp_path / "report"
    out.mkdir()
    (out / "index.json").write_text('{"items": [{"files": ["t.csv"]}]}')
    (out / "report.md").write_text("# r\n")
    (out / "t.csv").write_text("a\n")
    check_report_dir(out)  # only its own files: may be replaced
    (out / "thesis.tex").write_text("mine")
    with pytest.raises(InvalidInputError, match=r"did not write \(thesis\.tex\)"):
        check_report_dir(out)


def test_complexity_dir_rules(tmp_path):
    from ssrms_compare.errors import InvalidInputError
    from ssrms_compare.study.complexity import check_complexity_dir

    out = tmp_path / "cx"
    out.mkdir()
    (out / "x.txt").write_text("mine")
    with pytest.raises(InvalidInputError, match="holds no previous complexity study"):
        check_complexity_dir(out)
    (out / "manifest.json").write_text('{"mode": "complexity"}')
    with pytest.raises(InvalidInputError, match=r"did not write \(x\.txt\)"):
        check_complexity_dir(out)
    (out / "x.txt").unlink()
    check_complexity_dir(out)


@pytest.mark.slow
def test_a_failed_report_leaves_the_previous_report_whole(tmp_path, monkeypatch):
    """Probe 2 of issue 20: a report that dies over a previous one leaves it as it was."""
    import json

    from rundir_fixture import write_tiny_run

    import ssrms_compare.report.write as report_write
    from ssrms_compare.errors import InvalidInputError
    from ssrms_compare.report.write import write_report

    run = write_tiny_run(tmp_path / "run", n_steps=12)
    out = tmp_path / "report"
    write_report([run], out)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert out / "index.json" in before and out / "report.md" in before

    def broken(*args):
        raise InvalidInputError("a figure failed")

    monkeypatch.setattr(report_write, "run_section", broken)
    with pytest.raises(InvalidInputError, match="a figure failed"):
        write_report([run], out)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report", "run"]
    # a killed report's staging (dead owner) is removed by the next report
    monkeypatch.undo()
    dead = tmp_path / ".report.partial-999999-1"
    dead.mkdir()
    (dead / "table2.csv").write_text("half")
    record = {"pid": 999999, "host": os.uname().nodename, "started_unix_s": 0.0}
    (dead / staging.OWNER_FILE).write_text(json.dumps(record))
    write_report([run], out)
    assert not dead.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["report", "run"]
