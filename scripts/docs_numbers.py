"""Rewrite (or check) the generated number blocks of README.md and docs/*.md from measured data.

Usage::

    python scripts/docs_numbers.py --from paper_figs --check      # exit 1 on a stale block
    python scripts/docs_numbers.py --from runs/reproduce --write  # a reproduce directory

A block is a marked region of a Markdown file::

    <!-- numbers:NAME -->
    ...generated text...
    <!-- /numbers -->

and :data:`BLOCKS` holds the function that writes each NAME from a source: a ``reproduce``
output directory (``reproduce.json``, ``report/table2.csv``) or the committed ``paper_figs/``
(``table2.csv`` and, when ``reproduce --paper-figs`` copied it, ``reproduce.json``; the
benchmarks' ``--json`` outputs ``bench_baselines.json`` and ``bench_peers.json``). A block
whose source file is missing is left as it is and listed. Every generated block names the
machine and the date it was measured on. ``tests/test_docs_numbers.py`` fails when a block
disagrees with the committed ``paper_figs/``.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: The Markdown files that may hold blocks.
DOC_FILES: tuple[str, ...] = ("README.md", "docs/*.md")
BLOCK = re.compile(
    r"(?P<open><!-- numbers:(?P<name>[a-z0-9_]+) -->\n)(?P<body>.*?)(?P<close><!-- /numbers -->)",
    re.S,
)


class MissingSourceError(Exception):
    """The source has no file this block is made from."""


@dataclass(frozen=True)
class Source:
    """Where the numbers come from: a reproduce directory or ``paper_figs/``."""

    root: Path

    def file(self, *candidates: str) -> Path:
        """The first of ``candidates`` (paths relative to the root) that exists."""
        for name in candidates:
            path = self.root / name
            if path.is_file():
                return path
        raise MissingSourceError(" or ".join(str(self.root / c) for c in candidates))

    def reproduce(self) -> dict:
        """``reproduce.json``."""
        return json.loads(self.file("reproduce.json").read_text(encoding="utf-8"))

    def table2(self) -> dict[str, dict[str, str]]:
        """``table2.csv`` by its ``method`` column."""
        path = self.file("table2.csv", "report/table2.csv")
        with path.open(newline="", encoding="utf-8") as handle:
            return {row["method"]: row for row in csv.DictReader(handle)}

    def machine(self) -> str:
        """``CPU, N cores, date`` of the reproduce run (from ``reproduce.json``)."""
        data = self.reproduce()
        machine = data.get("machine") or {}
        date = str(data.get("date_utc", "date not recorded"))[:10]
        return f"{machine.get('cpu', 'unknown CPU')}, {machine.get('cores', '?')} cores, {date}"


def _wrap(text: str) -> str:
    """Lines of at most 96 characters (the docs' width)."""
    return textwrap.fill(text, width=96, break_on_hyphens=False, break_long_words=False)


def _seconds(value: float) -> str:
    if value < 60:
        return f"{value:.1f} s"
    minutes, seconds = divmod(round(value), 60)
    return f"{minutes} min {seconds:02d} s"


def _stage_sums(times: dict[str, float]) -> tuple[float, float, float, float]:
    sweeps = sum(v for k, v in times.items() if k.startswith("sweep"))
    other = {"complexity", "report", "total"}
    cases = sum(v for k, v in times.items() if not k.startswith("sweep") and k not in other)
    return cases, times.get("complexity", 0.0), sweeps, times.get("report", 0.0)


def _reproduce_block(source: Source, quick: bool) -> str:
    data = source.reproduce()
    if bool(data.get("quick")) != quick:
        kind = "full" if quick else "quick"
        raise MissingSourceError(f"{source.root}: reproduce.json is of a {kind} run")
    times = data["wall_time_s"]
    cases, complexity, sweeps, report = _stage_sums(times)
    what = "`reproduce --quick`" if quick else "The full `reproduce`"
    return _wrap(
        f"{what} took {_seconds(times['total'])} by the `total` of its `reproduce.json` "
        f"(cases {cases:.1f} s, complexity study {complexity:.1f} s, sweeps {sweeps:.1f} s, "
        f"report {report:.1f} s; {source.machine()})."
    )


def reproduce_full(source: Source) -> str:
    """The stage times of a full ``reproduce``."""
    return _reproduce_block(source, quick=False)


def reproduce_quick(source: Source) -> str:
    """The stage times of ``reproduce --quick``."""
    return _reproduce_block(source, quick=True)


def table2_ik_han(source: Source) -> str:
    """IK-HAN's row of Table 2, measured beside printed."""
    row = source.table2()["IK-HAN (ik-han)"]
    try:
        where = source.machine()
    except MissingSourceError:  # an older paper_figs/: the machine from table2.tex's title
        title = source.file("table2.tex", "report/table2.tex").read_text().splitlines()[0]
        match = re.search(r"seed \d+, (.*)\)$", title.replace("\\_", "_"))
        where = (match[1] if match else "unknown machine") + ", date not recorded"
    return _wrap(
        f"Table 2 reproduced (`paper_figs/table2.md`; {where}): IK-HAN's largest position "
        f"error on the dynamic-obstacles case is {row['position [mm] measured']} mm (paper "
        f"{row['position [mm] paper']} mm), its largest orientation error "
        f"{row['orientation [deg] measured']} deg (paper {row['orientation [deg] paper']} deg), "
        f"its mean time per step {row['time/step mean [ms] measured']} ms (paper "
        f"{row['time/step [ms] paper']} ms on an i5-6300HQ)."
    )


def _cases(source: Source) -> list[dict[str, str]]:
    path = source.file("cases.csv")
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _cell(text: str, spec: str) -> str:
    """A CSV cell in ``spec`` format; empty or NaN cells stay empty."""
    return "" if text in ("", "nan") else format(float(text), spec)


def ik_locked_cases(source: Source) -> str:
    """``docs/ik_locked.md``'s table: ik-han, ik-locked and ik-locked-grid in every case."""
    rows = [r for r in _cases(source) if r["method"] in ("ik-han", "ik-locked", "ik-locked-grid")]
    if not rows:
        raise MissingSourceError(f"{source.root}/cases.csv: no ik-han/ik-locked rows")
    lines = [
        f"Measured in the `reproduce` of {source.machine()} (`cases.csv`; the step median is each "
        "step's own `solve_time_s`, the wall time the method's whole run on the pool):",
        "",
        "| case (steps) | method | found | pos. error max [mm] | step median [us] | max joint "
        "jump, norm [rad] | min clearance [m] | collisions | method wall [s] |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    previous = None
    for r in rows:
        case = f"{r['case']} ({int(float(r['n_steps'])):,})" if r["case"] != previous else ""
        previous = r["case"]
        lines.append(
            f"| {case} | `{r['method']}` | {float(r['found_rate']):.3f} | "
            f"{_cell(r['pos_err_max_mm'], '.1e')} | {_cell(r['step_time_median_us'], ',.0f')} | "
            f"{_cell(r['max_joint_jump_rad'], '.3f')} | {_cell(r['min_clearance_m'], '.4f')} | "
            f"{r['collisions']} | {_cell(r['method_wall_time_s'], '.1f')} |"
        )
    return _wrap(lines[0]) + "\n" + "\n".join(lines[1:])


def sweeps_reproduce(source: Source) -> str:
    """``docs/sweeps.md``: the wall time of every sweep in a ``reproduce``."""
    data = source.reproduce()
    times = data["wall_time_s"]
    sweeps = {k[len("sweep_") :]: v for k, v in times.items() if k.startswith("sweep_")}
    if not sweeps:
        raise MissingSourceError(f"{source.root}/reproduce.json: no sweep stages")
    parts = ", ".join(f"`{name}` {value:.1f} s" for name, value in sweeps.items())
    what = "`reproduce --quick`" if data.get("quick") else "the full `reproduce`"
    return _wrap(
        f"In {what} ({source.machine()}; one pool of 2 workers shared by every sweep) the "
        f"sweeps took {sum(sweeps.values()):.1f} s: {parts}; the whole `reproduce` took "
        f"{_seconds(times['total'])}."
    )


def reproduce_breakdown(source: Source) -> str:
    """``docs/report.md``: where a ``reproduce``'s time went (CPU, cases, the slowest methods)."""
    data = source.reproduce()
    times = data["wall_time_s"]
    cpu = float(data.get("cpu_time_s") or 0.0)
    cores = int((data.get("machine") or {}).get("cores") or 1)
    if not cpu or "cases" not in times:
        raise MissingSourceError(f"{source.root}/reproduce.json: no CPU time or cases stage")
    what = "`reproduce --quick`" if data.get("quick") else "The full `reproduce`"
    cases = data.get("case_wall_time_s") or {}
    each = ", ".join(f"{name} {value:.1f} s" for name, value in cases.items())
    text = (
        f"{what} ({source.machine()}) used {cpu:.0f} s of CPU in {_seconds(times['total'])}: "
        f"on {cores} cores no schedule takes less than {cpu / cores:.0f} s. Its cases ran at "
        f"once in {times['cases']:.1f} s (each case's own time: {each})."
    )
    try:
        rows = [r for r in _cases(source) if r["method_wall_time_s"]]
    except MissingSourceError:
        rows = []
    if rows:
        rows.sort(key=lambda r: -float(r["method_wall_time_s"]))
        total = sum(float(r["method_wall_time_s"]) for r in rows)
        slowest = ", ".join(
            f"`{r['method']}` on {r['case']} {float(r['method_wall_time_s']):.1f} s"
            for r in rows[:5]
        )
        text += f" Of the {total:.0f} s of method runs in the cases, the five longest: {slowest}."
    return _wrap(text)


def viewer_gifs(source: Source) -> str:
    """``docs/viewer.md``'s table of the report's GIFs: frames, size and pixels."""
    from PIL import Image

    rows = []
    for case in ("free_motion", "static_obstacles", "dynamic_obstacles"):
        try:
            path = source.file(f"anim_{case}.gif", f"report/{case}_motion.gif")
        except MissingSourceError:
            continue
        with Image.open(path) as image:
            frames, (width, height) = getattr(image, "n_frames", 1), image.size
        rows.append(
            f"| {case} | {frames} | {path.stat().st_size / 1000:,.0f} kB | {width} x {height} |"
        )
    if not rows:
        raise MissingSourceError(f"{source.root}: no GIF of a paper case")
    head = f"The GIFs of the `reproduce` of {source.machine()}:"
    return head + "\n\n| run | frames | size | pixels |\n|---|---:|---:|---:|\n" + "\n".join(rows)


# ------------------------------------------------------- the benchmarks' --json files
def _bench(source: Source, name: str) -> dict:
    """``<name>.json`` of a benchmark's ``--json`` (``paper_figs/bench_baselines.json``)."""
    return json.loads(source.file(f"{name}.json").read_text(encoding="utf-8"))


#: A 1-minute load average from this on, at the start of a run, is "under load" [-]: on the
#: 2-core machine, another process busy beside the benchmark (a benchmark started right after
#: another one starts near 1: the previous one still counts in the average).
_LOADED = 1.5


def _bench_where(data: dict) -> str:
    machine = data.get("machine") or {}
    load = (data.get("load_average") or {}).get("start") or [None]
    if load[0] is None:
        state = "load not recorded"
    else:
        state = "under load" if load[0] >= _LOADED else "quiet"
        state += f": load average {load[0]} at the start"
    return (
        f"`python benchmarks/{data['benchmark']}.py`, {machine.get('cpu', 'unknown CPU')}, "
        f"{machine.get('cores', '?')} cores, {str(data.get('date_utc', '?'))[:10]} ({state})"
    )


def _rows(data: dict, section: str) -> dict[str, dict]:
    return {row["label"]: row for row in data["rows"] if row["section"] == section}


def _us(value: float | None) -> str:
    """Microseconds with 3 significant figures (thousands grouped)."""
    if value is None:
        return ""
    if abs(value) >= 1000:
        return f"{value:,.0f}"
    return f"{value:.3g}" if abs(value) >= 100 else f"{value:.1f}"


def bench_methods(source: Source) -> str:
    """The README's table of step medians per method, from both benchmarks' ``--json``."""
    baselines, peers = _bench(source, "bench_baselines"), _bench(source, "bench_peers")
    line = _rows(baselines, "ssrms_free_line")
    solve = _rows(baselines, "ssrms_solve")
    tracking, peer_solve = _rows(peers, "tracking"), _rows(peers, "solve")
    lines = [
        "| method | step [us] | call [us] | call - step [us] | solve [us] |",
        "|---|---:|---:|---:|---:|",
    ]
    for label, row in line.items():
        if label.startswith("qp-osqp ("):
            continue  # the reference paths of bench_baselines, not a method's row
        lines.append(
            f"| `{label}` | {_us(row['solve_time_us'])} | {_us(row['call_us'])} | "
            f"{_us(row['overhead_us'])} | {_us(solve.get(label, {}).get('solve_time_us'))} |"
        )
    for label, row in tracking.items():
        # ik-han and jpi in bench_peers: the free-motion tasks, no obstacle, solve from theta_ini
        name = f"`{label}` (bench_peers)" if label in line else f"`{label}`"
        lines.append(
            f"| {name} | {_us(row['solve_time_us'])} | {_us(row['call_us'])} | "
            f"{_us(row['overhead_us'])} | {_us(peer_solve.get(label, {}).get('solve_time_us'))} |"
        )
    floor = _rows(baselines, "ssrms_floor").get("bare pinocchio + numpy pinv step")
    note = (
        f"Medians per tracking step (the method's `solve_time_s`) on the paper's free-motion line "
        f"(350 waypoints; the baselines with the two obstacles), the public call's wall time and "
        f"what it adds (the guard's checks; for the peers also their FK judgement between "
        f"restarts, outside their clock by design); solve: a median `solve` (bench_baselines: "
        f"targets from nearby seeds; bench_peers: random poses from theta_ini, ik-han on tasks "
        f"X1, X3, X4 without obstacles). "
        f"{_bench_where(baselines)}; the peers {_bench_where(peers)}."
    )
    if floor is not None:
        floor_us = _us(floor["solve_time_us"])
        note += f" The floor (a bare Pinocchio + numpy pinv step) was {floor_us} us."
    return "\n".join(lines) + "\n\n" + _wrap(note)


def bench_han_locked(source: Source) -> str:
    """The README's table of IK-HAN's and ik-locked's step and solve medians."""
    han, locked = _bench(source, "bench_ik_han"), _bench(source, "bench_ik_locked")
    lines = [
        "| variant | step [us] | p95 [us] | call [us] | found | solve [us] |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for label, row in _rows(han, "free_motion_step").items():
        lines.append(
            f"| {label} (target {row['target_us']:.0f}) | {_us(row['step_us'])} | "
            f"{_us(row['p95_us'])} | {_us(row['call_us'])} | {row['found_rate']:.3f} | |"
        )
    solve = _rows(locked, "random_solve")
    for label, row in _rows(locked, "free_motion_step").items():
        lines.append(
            f"| {label} | {_us(row['step_us'])} | {_us(row['p95_us'])} | {_us(row['call_us'])} | "
            f"{row['found_rate']:.3f} | {_us(solve.get(label, {}).get('solve_us'))} |"
        )
    note = (
        "Medians per step of the free-motion path (350 waypoints, each step's own "
        "`solve_time_s`; call: the public `step`'s wall time), solve: a median `solve` of random "
        f"poses from seeds 0.05 rad away (bench_ik_locked). IK-HAN: {_bench_where(han)}; "
        f"ik-locked: {_bench_where(locked)}."
    )
    return "\n".join(lines) + "\n\n" + _wrap(note)


def bench_baselines(source: Source) -> str:
    """docs/baselines.md's timing figures: every bench_baselines row, the QP's split."""
    data = _bench(source, "bench_baselines")
    out = [_wrap(f"{_bench_where(data)}; medians over all steps of all repeats [us]:"), ""]
    titles = {
        "ssrms_free_line": "SSRMS, free-motion line, obstacles x_b1, x_b2",
        "ssrms_sphere_on_path": "SSRMS, 5 cm sphere on the tool path (damper rows active)",
        "panda_line": "Panda, 12 cm line, no obstacle",
    }
    for section, title in titles.items():
        rows = _rows(data, section)
        if not rows:
            continue
        out += [
            f"{title}:",
            "",
            "| row | step | p95 | call | call - step | QP build = queries + own | update | solve "
            "| step / (solve + queries) |",
            "|---|---:|---:|---:|---:|---|---:|---:|---:|",
        ]
        for label, row in rows.items():
            qp = update = solve = ratio = ""
            if "qp_build_us" in row:
                qp = (
                    f"{_us(row['qp_build_us'])} = {_us(row['qp_query_us'])} + "
                    f"{_us(row['qp_overhead_us'])}"
                )
                update, solve = _us(row["qp_update_us"]), _us(row["qp_solve_us"])
                ratio = f"{row['qp_step_over_solve_and_queries']:.2f}"
            out.append(
                f"| {label} | {_us(row['solve_time_us'])} | {_us(row['solve_time_p95_us'])} | "
                f"{_us(row.get('call_us'))} | {_us(row.get('overhead_us'))} | {qp} | {update} | "
                f"{solve} | {ratio} |"
            )
        out.append("")
    floor = _rows(data, "ssrms_floor")
    solve_rows = _rows(data, "ssrms_solve")
    parts = [f"{label} {_us(row['solve_time_us'])} us" for label, row in floor.items()]
    if solve_rows:
        steps = next(iter(solve_rows.values()))["steps"]
        solved = ", ".join(
            f"{label} {_us(row['solve_time_us'])} us ({row['found']}/{steps}, call "
            f"+{_us(row['overhead_us'])})"
            for label, row in solve_rows.items()
        )
        parts.append(f"solve mode, {steps} targets from nearby seeds, median per solve: {solved}")
    out.append(_wrap("; ".join(parts) + "."))
    return "\n".join(out)


#: Block name -> the function that writes its text from a source.
BLOCKS: dict[str, Callable[[Source], str]] = {
    "reproduce_full": reproduce_full,
    "reproduce_quick": reproduce_quick,
    "table2_ik_han": table2_ik_han,
    "ik_locked_cases": ik_locked_cases,
    "sweeps_reproduce": sweeps_reproduce,
    "viewer_gifs": viewer_gifs,
    "reproduce_breakdown": reproduce_breakdown,
    # the benchmarks' --json files (paper_figs/bench_*.json)
    "bench_methods": bench_methods,
    "bench_baselines": bench_baselines,
    "bench_han_locked": bench_han_locked,
}


def doc_files(repo: Path = REPO) -> list[Path]:
    """The Markdown files that may hold blocks."""
    files: list[Path] = []
    for pattern in DOC_FILES:
        files += sorted(repo.glob(pattern))
    return files


@dataclass(frozen=True)
class Outcome:
    """What one block gave: ``ok``, ``stale`` (with the new text), ``missing`` (no source)."""

    path: Path
    name: str
    status: str
    detail: str = ""


def process(text: str, path: Path, source: Source) -> tuple[str, list[Outcome]]:
    """The text with every block regenerated, and what each block gave.

    Raises:
        KeyError: a block of an unknown name.
    """
    outcomes: list[Outcome] = []

    def replace(match: re.Match) -> str:
        name = match["name"]
        if name not in BLOCKS:
            raise KeyError(f"{path}: unknown numbers block {name!r}; known: {', '.join(BLOCKS)}")
        try:
            body = BLOCKS[name](source).rstrip("\n") + "\n"
        except MissingSourceError as exc:
            outcomes.append(Outcome(path, name, "missing", str(exc)))
            return match[0]
        status = "ok" if body == match["body"] else "stale"
        outcomes.append(Outcome(path, name, status, body))
        return match["open"] + body + match["close"]

    return BLOCK.sub(replace, text), outcomes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--from", dest="source", required=True, help="reproduce dir or paper_figs")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="rewrite the blocks")
    mode.add_argument("--check", action="store_true", help="exit 1 when a block is stale")
    parser.add_argument("--repo", default=str(REPO), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    source = Source(Path(args.source))
    stale = 0
    for path in doc_files(Path(args.repo)):
        text = path.read_text(encoding="utf-8")
        new, outcomes = process(text, path, source)
        for outcome in outcomes:
            if outcome.status == "stale":
                stale += 1
                print(f"{outcome.path}: block {outcome.name!r} disagrees with {source.root}")
            elif outcome.status == "missing":
                print(f"{outcome.path}: block {outcome.name!r} left as is: no {outcome.detail}")
        if args.write and new != text:
            path.write_text(new, encoding="utf-8")
    if args.check and stale:
        print(
            f"{stale} stale block(s): python scripts/docs_numbers.py --from {args.source} --write"
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
