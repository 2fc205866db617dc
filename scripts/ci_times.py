"""How long CI's parts take: run ``bash .ci/run`` with timed traces, or parse a saved log.

Usage::

    python scripts/ci_times.py --run ci.log --json paper_figs/ci_times.json   # run CI, then parse
    python scripts/ci_times.py ci.log --json paper_figs/ci_times.json         # a saved log

``--run`` runs ``.ci/run`` in ``bash`` with ``set -x`` and ``PS4='+ ${EPOCHREALTIME} '``, so
that every command CI runs is traced with its start time [s since the epoch], writes everything
it prints to the log (with a first line naming the machine and the date, a last line with the
end time) and exits with CI's exit code. Parsing takes from the log: the start of each part (the
venv with the install of ``.[test]``, the linters, mypy, the mutation sample, the second
install, ``ssrms-compare compile``, the test suite), the line ``compile`` prints, pytest's
summary line (``1196 passed, 1 skipped in 492.31s``) and, when the suite ran with
``--durations``, its slowest tests. A log without traces (``time bash .ci/run > ci.log 2>&1``)
gives the printed lines only: the total by ``time``'s ``real``, the mutation modules' own times.
The run is added to the JSON's ``runs`` (a run of the same date and machine is replaced), so
that ``scripts/docs_numbers.py`` can give ranges over machines.
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import json
import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HEADER = re.compile(r"^# ci_times: cpu (?P<cpu>.*); cores (?P<cores>\d+); date (?P<date>\S+)$")
END = re.compile(r"^# ci_times: end (?P<t>[\d.]+) exit (?P<code>\d+)$")
TRACE = re.compile(r"^\++ (?P<t>\d+\.\d+) (?P<cmd>.*)$")
#: (part, how its command starts) in the order .ci/run runs them.
PARTS: tuple[tuple[str, str], ...] = (
    ("venv_install", "rm -rf .venv"),
    ("ruff", "ruff check"),
    ("mypy", "mypy"),
    ("mutation", "python scripts/mutation.py"),
    ("reinstall", "pip install -e"),
    ("compile", "ssrms-compare compile"),
    ("pytest", "python -m pytest"),
)
SUMMARY = re.compile(
    r"^=*\s*(?P<counts>(?:\d+ \w+(?:, )?)+) in (?P<s>[\d.]+)s(?: \([\d:]+\))?\s*=*$"
)
COMPILE = re.compile(r"compiled kernels ready in (?P<wall>[\d.]+) s \((?P<cpu>[\d.]+) s of CPU")
#: ``time``'s line (``time bash .ci/run``): the total of an untraced log.
REAL = re.compile(r"^real\s+(?P<m>\d+)m(?P<s>[\d.]+)s$")
#: A module's line of ``scripts/mutation.py``
#: (``poses  ssrms_compare/model/poses.py  37/40  killed  92.5 %  (17 s)``).
MUTANTS = re.compile(r"^\w+\s+\S+\.py\s+\d+/\d+\s+killed\b.*\((?P<s>[\d.]+) s\)$")
DURATION = re.compile(r"^(?P<s>[\d.]+)s (?P<phase>call|setup|teardown)\s+(?P<test>\S+)$")


class LogError(ValueError):
    """The log has no pytest summary line: not a (finished) CI log."""


def machine() -> dict[str, object]:
    """This machine's CPU and core count (read as the package does, without importing it).

    ``--run`` starts before CI has installed anything, so the package (and Pinocchio) need not
    be importable here; the CPU name is ``/proc/cpuinfo``'s ``model name`` where it exists.
    """
    import os
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count() or 1}


def parse(text: str, fallback_machine: dict | None = None, fallback_date: str = "") -> dict:
    """One run's times from a CI log.

    Args:
        text: The log.
        fallback_machine: The machine when the log has no ``# ci_times:`` header.
        fallback_date: The date (ISO, UTC) when the log has no header.

    Returns:
        ``machine``, ``date_utc``, ``parts_s`` (part -> wall time [s], traced logs only),
        ``total_s`` (traced logs with an end line), ``pytest`` (counts and ``seconds``),
        ``compile`` (``wall_s``, ``cpu_s``, when printed) and ``durations`` (slowest tests).

    Raises:
        LogError: no pytest summary line.
    """
    lines = text.splitlines()
    run: dict = {"machine": fallback_machine or {}, "date_utc": fallback_date}
    starts: dict[str, float] = {}
    end = None
    durations = []
    summary = None
    real = None
    mutants = 0.0
    for line in lines:
        if match := HEADER.match(line):
            run["machine"] = {"cpu": match["cpu"], "cores": int(match["cores"])}
            run["date_utc"] = match["date"]
        elif match := END.match(line):
            end = float(match["t"])
            run["exit_code"] = int(match["code"])
        elif match := TRACE.match(line):
            for part, command in PARTS:
                if part not in starts and match["cmd"].startswith(command):
                    starts[part] = float(match["t"])
        elif match := SUMMARY.match(line.strip()):
            summary = match
        elif match := COMPILE.search(line):
            run["compile"] = {"wall_s": float(match["wall"]), "cpu_s": float(match["cpu"])}
        elif match := REAL.match(line.strip()):
            real = 60 * int(match["m"]) + float(match["s"])
        elif match := MUTANTS.match(line.strip()):
            mutants += float(match["s"])
        elif match := DURATION.match(line.strip()):
            durations.append({"seconds": float(match["s"]), "test": match["test"]})
    if summary is None:
        raise LogError("no pytest summary line ('N passed in S s'): not a finished CI log")
    counts = {}
    for item in summary["counts"].split(", "):
        number, word = item.split(" ", 1)
        counts[word] = int(number)
    run["pytest"] = {**counts, "seconds": float(summary["s"])}
    order = [part for part, _ in PARTS if part in starts]
    parts = {}
    for part, following in itertools.pairwise(order):
        parts[part] = round(starts[following] - starts[part], 1)
    if order and end is not None:
        parts[order[-1]] = round(end - starts[order[-1]], 1)
        run["total_s"] = round(end - starts[order[0]], 1)
    if parts:
        run["parts_s"] = parts
    if "total_s" not in run and real is not None:
        run["total_s"] = round(real, 1)
    if "mutation" not in parts and mutants:
        run["mutation_modules_s"] = round(mutants, 1)  # the modules' own times, untraced logs
    if durations:
        run["durations"] = sorted(durations, key=lambda d: -d["seconds"])[:10]
    return run


def run_ci(log: Path, repo: Path = REPO) -> int:
    """``repo``'s ``.ci/run`` with timed traces into ``log``; CI's exit code."""
    info = machine()
    now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    # bash ignores a PS4 from the environment when run as root: set it, then source .ci/run
    # with $0 = .ci/run (the script cds to "$(dirname "$0")/..")
    command = "PS4='+ ${EPOCHREALTIME} '; set -x; . .ci/run"  # expanded per command: quoted
    with log.open("w", encoding="utf-8") as out:
        out.write(f"# ci_times: cpu {info['cpu']}; cores {info['cores']}; date {now}\n")
        out.flush()
        process = subprocess.Popen(
            ["bash", "-c", command, ".ci/run"],
            cwd=repo,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        assert process.stdout is not None
        for line in process.stdout:
            sys.stdout.write(line)
            out.write(line)
        code = process.wait()
        out.write(f"# ci_times: end {datetime.datetime.now().timestamp():.6f} exit {code}\n")
    return code


def add_run(path: Path, run: dict) -> dict:
    """``path``'s runs with ``run`` added (replacing one of the same date and machine)."""
    data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {"runs": []}
    key = (run["date_utc"], run["machine"].get("cpu"))
    data["runs"] = [r for r in data["runs"] if (r["date_utc"], r["machine"].get("cpu")) != key]
    data["runs"].append(run)
    data["runs"].sort(key=lambda r: r["date_utc"])
    return data


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("log", nargs="?", help="a saved CI log to parse")
    parser.add_argument("--run", metavar="LOG", help="run bash .ci/run into LOG, then parse it")
    parser.add_argument("--json", metavar="PATH", help="add the run to this JSON (ci_times.json)")
    args = parser.parse_args(argv)
    if bool(args.log) == bool(args.run):
        parser.error("give a LOG to parse or --run LOG")
    code = 0
    if args.run:
        code = run_ci(Path(args.run))
    log = Path(args.run or args.log)
    if not log.is_file():
        print(f"{log}: no such file", file=sys.stderr)
        return 2
    mtime = datetime.datetime.fromtimestamp(log.stat().st_mtime, datetime.UTC)
    try:
        run = parse(
            log.read_text(encoding="utf-8", errors="replace"),
            fallback_machine=machine(),
            fallback_date=mtime.isoformat(timespec="seconds"),
        )
    except LogError as exc:
        print(f"{log}: {exc}", file=sys.stderr)
        return 2
    run["log"] = log.name
    print(json.dumps(run, indent=1))
    if args.json:
        path = Path(args.json)
        path.write_text(json.dumps(add_run(path, run), indent=1) + "\n", encoding="utf-8")
        print(f"wrote {path}")
    return code


if __name__ == "__main__":
    sys.exit(main())
