"""Rewrite (or check) the generated number blocks of README.md and docs/*.md from measured data.

Usage::

    python scripts/docs_numbers.py --from paper_figs --check      # exit 1 on a stale block
    python scripts/docs_numbers.py --from runs/reproduce --write  # a reproduce directory

A block is a marked region of a Markdown file::

    <!-- numbers:NAME -->
    ...generated text...
    <!-- /numbers -->

and :data:`BLOCKS` holds the function that writes each NAME from a source: a ``reproduce``
output directory (``reproduce.json``, ``cases.csv``, ``report/table2.csv``, the sweeps'
``report/paper_*.csv``) or the committed ``paper_figs/`` (the same files as ``reproduce
--paper-figs`` copies them; the benchmarks' ``--json`` outputs ``bench_*.json``;
``compile.json`` of ``ssrms-compare compile --json``; ``ci_times.json`` of
``scripts/ci_times.py``). A block whose source file is missing is left as it is and listed.
Every generated block names the machine and the date it was measured on.
``tests/test_docs_numbers.py`` fails when a block disagrees with the committed ``paper_figs/``.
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


def _case_rows(source: Source, column: str, what: str, **match: str) -> list[dict[str, str]]:
    """The rows of ``cases.csv`` whose fields equal ``match`` and whose ``column`` is filled.

    Raises:
        MissingSourceError: no such row (``what`` names them in the message).
    """
    rows = [
        r for r in _cases(source)
        if r[column] and all(r[key] == value for key, value in match.items())
    ]  # fmt: skip
    if not rows:
        raise MissingSourceError(f"{source.root}/cases.csv: no {what}")
    return rows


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


def _han_rows(source: Source, section: str, *keys: str) -> dict[str, dict]:
    """``bench_ik_han.json``'s rows of ``section``, each with ``keys`` (an older file: missing)."""
    rows = _rows(_bench(source, "bench_ik_han"), section)
    if not rows or any(key not in row for row in rows.values() for key in keys):
        raise MissingSourceError(
            f"{source.root}/bench_ik_han.json: no {section} rows with {', '.join(keys)} (an older "
            "file: python benchmarks/bench_ik_han.py --json paper_figs/bench_ik_han.json)"
        )
    return rows


def _percent(fraction: float) -> str:
    return f"{100 * fraction:.1f} %"


def ik_han_steps(source: Source) -> str:
    """``docs/ik_han.md`` section 5: IK-HAN's time per step on the free-motion path, its targets."""
    data = _bench(source, "bench_ik_han")
    rows = _han_rows(source, "free_motion_step", "max_us", "x2_active_rate", "steps")
    versions = data.get("versions") or {}
    pinned = ", ".join(
        f"{name} {versions[name]}" for name in ("numpy", "numba", "pinocchio") if name in versions
    )
    steps = next(iter(rows.values()))["steps"]
    head = (
        f"{_bench_where(data)}; Python {(data.get('machine') or {}).get('python', '?')}, "
        f"{pinned}. {data['settings']['repeats']} timed passes of the path ({steps:,} steps) "
        "after a warm-up pass:"
    )
    lines = [
        "| variant | median [us] | p95 [us] | max [us] | `step()` median [us] | target |",
        "|---|---:|---:|---:|---:|---|",
    ]
    missed = []
    for label, row in rows.items():
        ok = row["step_us"] <= row["target_us"]
        verdict = "ok" if ok else f"**missed** by {row['step_us'] - row['target_us']:.0f} us"
        if not ok:
            missed.append(label)
        name = label.replace(" exact", " `exact`").replace(" paper", " `paper`")
        name = f"`{name.split(' ', 1)[0]}` {name.split(' ', 1)[1]}"
        lines.append(
            f"| {name} | **{_us(row['step_us'])}** | {_us(row['p95_us'])} | {_us(row['max_us'])} "
            f"| {_us(row['call_us'])} | <= {row['target_us']:.0f}: {verdict} |"
        )

    def short(label: str) -> str:
        method, rest = label.split(" ", 1)
        model = " `exact`" if "exact" in rest else " `paper`" if "paper" in rest else ""
        return f"`{method}`{model}"

    with_x2 = [
        f"{_percent(r['x2_active_rate'])} ({short(k)})" for k, r in rows.items() if "X1..X4" in k
    ]
    without = sorted({_percent(r["x2_active_rate"]) for k, r in rows.items() if "X1..X4" not in k})
    tail = f"X2 is active in {', '.join(with_x2)} of the steps"
    if without:
        tail += f"; {' / '.join(without)} without X2"
    tail += ". " + (
        f"{len(missed)} of the {len(rows)} variants missed their target in this run."
        if missed
        else "Every variant met its target in this run."
    )
    found = min(row["found_rate"] for row in rows.values())
    position = max(row["pos_err_max_m"] for row in rows.values())
    rotation = max(row["rot_err_max_rad"] for row in rows.values())
    if found == 1.0:
        tail += " Accuracy: every step of every variant found"
    else:
        tail += f" Accuracy: at least {_percent(found)} of the steps of every variant found"
    tail += (
        f", FK error <= {position:.1e} m and {rotation:.1e} rad (the paper: 0.257 mm in free "
        "motion, 0.731 mm in the dynamic case)."
    )
    return _wrap(head) + "\n\n" + "\n".join(lines) + "\n\n" + _wrap(tail)


def ik_han_pso_grid(source: Source) -> str:
    """``docs/ik_han.md`` section 5: how far the PSO misses the grid optimum; eq. (52)."""
    keys = ("miss_above_1e-6", "miss_median", "miss_max", "solves", "grid_never_worse")
    rows = _han_rows(source, "pso_vs_grid", *keys)
    data = _bench(source, "bench_ik_han")
    lines = [
        _wrap(f"{_bench_where(data)}:"),
        "",
        "| where | relative miss > 1e-6 | > 1e-3 | > 1e-2 | median | p95 | max |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    names = {
        "free-motion path": "free-motion path, {n:,} steps",
        "random poses": "{n:,} random poses, seeds 0.05 rad away",
    }
    for label, row in rows.items():
        where = names.get(label, label + " ({n:,})").format(n=row["solves"])
        lines.append(
            f"| {where} | {_percent(row['miss_above_1e-6'])} | {_percent(row['miss_above_1e-3'])} "
            f"| {_percent(row['miss_above_1e-2'])} | {row['miss_median']:.2e} | "
            f"{row['miss_p95']:.2e} | {row['miss_max']:.2e} |"
        )
    never = all(row["grid_never_worse"] for row in rows.values())
    text = "The grid is never worse." if never else "The grid is worse in some solves."
    path = rows.get("free-motion path")
    if path is not None and "joint_gap_median_rad" in path:
        text += (
            f" On the path the PSO's configuration differs from the grid's by "
            f"{path['joint_gap_median_rad']:.2e} rad (median, largest joint), "
            f"{path['joint_gap_p95_rad']:.2e} rad (p95), {path['joint_gap_max_rad']:.2e} rad at "
            f"most. Convergence index (52) with the grid optimum as Gamma^opt: median "
            f"{path['convergence_g12_median']:.2e} after generation 12, within 0.2 % in "
            f"{_percent(path['convergence_g12_within_0p2pct'])} of the "
            f"{path['convergence_steps']:,} steps, median {path['convergence_g15_median']:.2e} at "
            "g = 15 (the paper: within 0.2 % after the 12th generation)."
        )
    return "\n".join(lines) + "\n\n" + _wrap(text)


def ik_han_random_poses(source: Source) -> str:
    """``docs/ik_han.md`` section 5: ``solve_batch`` on random reachable poses."""
    keys = ("success_rate", "pos_err_max_m", "rot_err_max_rad", "time_per_pose_us", "poses")
    rows = _han_rows(source, "random_poses", *keys)
    data = _bench(source, "bench_ik_han")
    parts = [
        f"`{label}` solves {100 * row['success_rate']:.2f} % to 1e-9 m / 1e-9 rad (max errors "
        f"{row['pos_err_max_m']:.1e} m, {row['rot_err_max_rad']:.1e} rad) in "
        f"{_us(row['time_per_pose_us'])} us per pose"
        for label, row in rows.items()
    ]
    switch = sorted(
        {row["branch_switch_rate"] for row in rows.values() if "branch_switch_rate" in row}
    )
    poses = next(iter(rows.values()))["poses"]
    text = (
        f"**{poses:,} random reachable poses** (FK of uniform q within the limits, independent "
        f"random seeds, `solve_batch`; {_bench_where(data)}): " + "; ".join(parts) + "."
    )
    if switch:
        shares = " / ".join(f"{100 * rate:.2f} %" for rate in switch)
        text += f" {shares} of the poses need a branch switch (the seed's branch has no feasible "
        text += "azimuth)."
    return _wrap(text)


def ik_han_cases(source: Source) -> str:
    """``docs/ik_han.md`` section 5: IK-HAN in the three paper cases of a ``reproduce``."""
    order = ("free_motion", "static_obstacles", "dynamic_obstacles")
    rows = {r["case"]: r for r in _cases(source) if r["method"] == "ik-han" and r["case"] in order}
    if set(rows) != set(order):
        raise MissingSourceError(f"{source.root}/cases.csv: not every paper case has ik-han")
    cases = [rows[case] for case in order]
    steps = " / ".join(f"{int(float(r['n_steps'])):,}" for r in cases)
    position = max(float(r["pos_err_max_mm"]) for r in cases)
    rotation = max(float(r["rot_err_max_deg"]) for r in cases)
    collisions = sum(int(float(r["collisions"])) for r in cases)
    jumps = ", ".join(f"{r['case']} {float(r['max_joint_jump_rad']):.3f}" for r in cases)
    found = min(float(r["found_rate"]) for r in cases)
    found_text = "every step found" if found == 1.0 else f"at least {_percent(found)} found"
    collided = "no collision" if collisions == 0 else f"{collisions} steps in collision"
    return _wrap(
        f"In the three paper cases of the full `reproduce` of {source.machine()} (`cases.csv`; "
        f"{steps} steps): {found_text}, position error <= {position:.1e} mm, rotation error <= "
        f"{rotation:.1e} deg, {collided}; "
        f"the largest joint jump (`max_joint_jump_rad`: the Euclidean norm of a step's change "
        f"of the 7 joints) {jumps} rad."
    )


def dynamic_clearances(source: Source) -> str:
    """``docs/ik_han.md`` section 5: every method's minimum clearance in the dynamic case."""
    rows = _case_rows(
        source, "min_clearance_m", "dynamic_obstacles clearances", case="dynamic_obstacles"
    )
    rows.sort(key=lambda r: float(r["min_clearance_m"]))
    each = ", ".join(f"`{r['method']}` {float(r['min_clearance_m']):.4f}" for r in rows)
    collided = [r["method"] for r in rows if int(float(r["collisions"]))]
    tail = f"; in collision: {', '.join(collided)}" if collided else "; no method collided"
    return _wrap(
        f"Minimum clearance [m] of every method in the dynamic case of the full `reproduce` of "
        f"{source.machine()} (`cases.csv`): {each}{tail}."
    )


def reproduce_pool(source: Source) -> str:
    """``docs/sweeps.md``: how long the shared pool of a ``reproduce`` took to start."""
    data = source.reproduce()
    times = data["wall_time_s"]
    if "pool_start" not in times:
        raise MissingSourceError(f"{source.root}/reproduce.json: no pool_start stage")
    what = "`reproduce --quick`" if data.get("quick") else "the full `reproduce`"
    return _wrap(
        f"In {what} ({source.machine()}) its pool of 2 spawned workers was ready, IK-HAN's "
        f"kernels loaded from the cache, after {times['pool_start']:.1f} s (`pool_start` in "
        "`reproduce.json`)."
    )


# ------------------------------------------- the sweeps' report tables (paper_figs/paper_*.csv)
def _table(source: Source, name: str) -> list[dict[str, str]]:
    """A report table's CSV (``paper_figs/paper_hold_swarms.csv`` or ``report/...`` of a run)."""
    path = source.file(f"{name}.csv", f"report/{name}.csv")
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _sig(value: float) -> str:
    """2 significant figures (3 from 10 on), ``0`` for zero."""
    if value == 0:
        return "0"
    return f"{value:.3g}" if abs(value) >= 10 else f"{value:.2g}"


def _spread(values: list[float], fmt: Callable[[float], str] = _sig) -> str:
    """``a-b`` over seeds, one value when they agree."""
    low, high = fmt(min(values)), fmt(max(values))
    return low if low == high else f"{low}-{high}"


def hold_swarms(source: Source) -> str:
    """``docs/ik_han.md`` section 5: the free-motion swarm and the hold rule (sweep hold_swarms)."""
    rows = _table(source, "paper_hold_swarms")
    groups: dict[tuple[str, str], list[dict[str, str]]] = {}
    for row in rows:
        groups.setdefault((row["swarm"], row["hold_still"]), []).append(row)
    seeds = sorted({int(r["seed"]) for r in rows})

    def col(group: list[dict[str, str]], name: str) -> list[float]:
        return [float(r[name]) for r in group]

    def count(group: list[dict[str, str]], name: str) -> str:
        return _spread(col(group, name), lambda v: f"{v:.0f}")

    def none(text: str) -> str:
        return "none" if text == "0" else text

    hold_steps = {int(float(r["hold steps moving"]) + float(r["steps held"])) for r in rows}
    steps = "/".join(str(n) for n in sorted(hold_steps))
    lines = [
        _wrap(
            f"From the `hold_swarms` sweep of the full `reproduce` of {source.machine()} "
            f"(`paper_figs/paper_hold_swarms.csv`; ik-han on the full free-motion case, seeds "
            f"{seeds[0]}-{seeds[-1]}; a step's size is its largest single-joint change): ranges "
            "over the seeds, per phase (approach t <= 35 s, hold t > 35 s):"
        ),
        "",
        "| swarm | hold rule | approach: largest step [rad] / steps > 0.05 rad | hold: largest "
        f"step [rad] | hold: steps > 0.05 rad | hold: steps moving (of {steps}) | hold: joint "
        "travel [rad] | hold: e_o travel | hold moves not better than staying |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    order = sorted(groups, key=lambda key: (key[1] == "true", list(groups).index(key)))
    for swarm, hold in order:
        group = groups[(swarm, hold)]
        cells = [
            f"{_spread(col(group, 'approach max step [rad]'))} / "
            f"{count(group, 'approach > 0.05 rad')}",
            _spread(col(group, "hold max step [rad]")),
            count(group, "hold > 0.05 rad"),
            count(group, "hold steps moving"),
            _spread(col(group, "hold travel [rad]")),
            _spread(col(group, "hold EO travel [-]")),
            count(group, "hold moves not better than staying"),
        ]
        default = swarm == "15 x 15" and hold == "true"  # free_motion.toml's
        rule = "on" if hold == "true" else "off"
        if default:
            swarm, rule = f"**{swarm}**", f"**{rule}**"
        lines.append(f"| {swarm} | {rule} | " + " | ".join(cells) + " |")
    off = [r for r in rows if r["hold_still"] == "false"]
    on = [r for r in rows if r["hold_still"] == "true"]
    worse = [float(r["hold moves not better than staying"]) for r in off]
    moving = [float(r["hold steps moving"]) for r in off]
    share = [w / m for w, m in zip(worse, moving, strict=True)]
    text = (
        f"Without the hold rule {count(off, 'hold steps moving')} of the {steps} hold steps move "
        f"the arm, and {_spread(worse, lambda v: f'{v:.0f}')} of those moves "
        f"({_spread(share, lambda v: f'{100 * v:.0f}')} %) are not better than staying put; with "
        f"it {none(count(on, 'hold moves not better than staying'))} is, "
        f"{none(count(on, 'hold > 0.05 rad'))} of the hold steps exceeds 0.05 rad and the arm "
        "travels "
        f"{_spread(col(on, 'hold travel [rad]'))} rad in the whole hold."
    )
    return "\n".join(lines) + "\n\n" + _wrap(text)


def avoidance_count(source: Source) -> str:
    """``docs/ik_han.md`` section 5: X2 step counts per reading against the paper's 182."""
    rows = _table(source, "paper_avoidance_count")
    readings: dict[tuple[str, str, str], dict[str, dict[str, str]]] = {}
    for row in rows:
        key = (row["obstacle model"], row["t_s0 [s]"], row["radius [m]"])
        readings.setdefault(key, {})[row["count"]] = row
    lines = [
        _wrap(
            f"From the `avoidance` sweep of the full `reproduce` of {source.machine()} "
            "(`paper_figs/paper_avoidance_count.csv`; ik-han on the dynamic case, seed 0). Count "
            "/ the time the last counted step ends / minimum clearance:"
        ),
        "",
        "| model | t_s0 [s] | radius [m] | x2_active | x2_binding (last [s]) | eq. (43) "
        "projection | min clearance [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    best = None
    for (model, t_s0, radius), counts in readings.items():
        binding = counts["x2_binding"]
        clearance = float(binding["min clearance [m]"])
        steps = int(binding["steps"])
        if clearance >= 0 and (best is None or abs(steps - 182) < abs(best[0] - 182)):
            best = (steps, model, radius, t_s0, clearance)
        last = f" ({binding['last [s]']})" if binding["last [s]"] else ""
        shown = f"{clearance:.3f}" if clearance >= 0 else f"**{clearance:.3f}** (collision)"
        lines.append(
            f"| {model} | {float(t_s0):g} | {float(radius):g} | {counts['x2_active']['steps']} | "
            f"{steps}{last} | {counts['x2_projection_inside']['steps']} | {shown} |"
        )
    lines.append(
        "| **paper (Fig. 18a)** | 0.5 | ? | | **182** (avoidance t_s0-t_s1 = 0.5-10 s) | | no "
        "collision reported |"
    )
    text = ""
    if best is not None:
        steps, model, radius, t_s0, clearance = best
        text = _wrap(
            f"Closest to the paper's 182 without a collision: x2_binding of the `{model}` model at "
            f"radius {float(radius):g} m with t_s0 = {float(t_s0):g} s, {steps} steps "
            f"({steps - 182:+d}), minimum clearance {clearance:.3f} m."
        )
    return "\n".join(lines) + ("\n\n" + text if text else "")


def fig21_phases(source: Source) -> str:
    """``docs/ik_han.md`` section 5: Fig. 21's correlations per window over seeds."""
    path = source.file("paper_fig21_phases.csv", "report/paper_fig21_phases.csv")
    with path.open(newline="", encoding="utf-8") as handle:
        header, *cells_of = list(csv.reader(handle))  # min, max twice: by position
    first = header.index("r(m, X3) mean") if "r(m, X3) mean" in header else 0
    if header[first : first + 6] != ["r(m, X3) mean", "min", "max", "r(m, X4) mean", "min", "max"]:
        raise MissingSourceError(f"{path}: not the columns of paper_fig21_phases")
    rows = [dict(zip(header[:first], r[:first], strict=True)) | {"r": r[first:]} for r in cells_of]
    seeds = sorted({r["seeds"] for r in rows})
    lines = [
        _wrap(
            f"From the `fig21_seeds` sweep of the full `reproduce` of {source.machine()} "
            f"(`paper_figs/paper_fig21_phases.csv`; ik-han on the three cases, {'/'.join(seeds)} "
            "seeds). Pearson r, mean [min, max] over the seeds:"
        ),
        "",
        "| case | window | r(m, X3) | r(m, X4) | verdict (every seed) |",
        "|---|---|---|---|---|",
    ]
    windows = {
        "approach": "approach (t <= t_s)",
        "after t_s": "after t_s",
        "changes": "step-to-step changes",
    }
    for row in rows:
        values = [float(v) for v in row["r"]]
        x3, x4 = values[:3], values[3:6]
        if x3[1] > 0 and x4[2] < 0:
            verdict = "**the paper's**"
        elif x3[2] < 0 and x4[1] > 0:
            verdict = "opposite"
        else:
            verdict = "mixed"
        cells = [f"{v[0]:+.2f} [{v[1]:+.2f}, {v[2]:+.2f}]" for v in (x3, x4)]
        if verdict.startswith("**"):
            cells = [f"**{c}**" for c in cells]
        lines.append(
            f"| {row['case'].replace('_', ' ')} | {windows.get(row['window'], row['window'])} | "
            f"{cells[0]} | {cells[1]} | {verdict} |"
        )
    return "\n".join(lines)


def printed_errors(source: Source) -> str:
    """``docs/ik_han.md`` section 8: ik-han-printed's errors per phase (sweep printed)."""
    rows = _table(source, "paper_errors_printed")
    runs: dict[tuple[str, str, str, str], dict[str, dict[str, str]]] = {}
    for row in rows:
        key = (row["case"], row["eo reading"], row["swarm"], row["seed"])
        runs.setdefault(key, {})[row["phase"]] = row
    lines = [
        _wrap(
            f"From the `printed` sweep of the full `reproduce` of {source.machine()} "
            "(`paper_figs/paper_errors_printed.csv`; phases split at t_s; the paper's rows last):"
        ),
        "",
        "| case | eo | swarm | seed | approach max \\|e_p\\| [mm] (x, y, z) | approach mean [mm] | "
        "after t_s max [mm] | max rot. [deg] |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def mm(text: str) -> str:
        return "–" if text in ("", "–") else f"{float(text):.3g}"

    for (case, eo, swarm, seed), phases in runs.items():
        if eo == "paper":
            whole = phases["whole"]
            approach, after = whole, None
            case_name = f"paper, {case.replace('_', ' ')}"
            eo = swarm = seed = ""
        else:
            approach, after = phases["approach"], phases.get("after t_s")
            case_name = case.replace("_", " ")
            whole = phases["whole"]
        parts = ", ".join(mm(approach[f"max |e_{a}| [mm]"]) for a in "xyz")
        peak = mm(approach["max |e_p| [mm]"])
        lines.append(
            f"| {case_name} | {eo} | {swarm} | {seed} | {peak} ({parts}) | "
            f"{mm(approach['mean |e_p| [mm]'])} | {mm(after['max |e_p| [mm]']) if after else ''} | "
            f"{mm(whole['max rot. [deg]'])} |"
        )
    return "\n".join(lines)


# ------------------------------------------------- compile and CI times (paper_figs/*.json)
def _where(machine: object, date: object) -> str:
    """``CPU, N cores, date`` of a machine given as a dict (``cpu``, ``cores``) or a string."""
    if isinstance(machine, dict):
        name = f"{machine.get('cpu', 'unknown CPU')}, {machine.get('cores', '?')} cores"
    else:
        name = str(machine or "unknown machine")
    return f"{name}, {str(date or 'date not recorded')[:10]}"


#: Issue 22's budget for the first run's compilation [s].
COMPILE_BUDGET_S = 20.0


def compile_time(source: Source) -> str:
    """The README's compile time: ``paper_figs/compile.json`` (``ssrms-compare compile --json``)."""
    data = _bench(source, "compile")
    where = _where(data.get("machine"), data.get("date_utc"))
    wall, cpu = float(data["wall_s"]), float(data["cpu_s"])
    jobs = int(data.get("jobs") or 1)
    on = f" on {jobs} processes" if jobs > 1 else " on one process"
    if data.get("cold"):
        verdict = "within" if wall <= COMPILE_BUDGET_S else "over"
        count = data.get("compilations")
        what = f"{count} specialisations, " if count else ""
        text = (
            f"With an empty cache `ssrms-compare compile` took {_seconds(wall)}{on} "
            f"({what}{cpu:.1f} s of CPU; {where}): {verdict} issue 22's budget of "
            f"{COMPILE_BUDGET_S:.0f} s for the first run's compilation."
        )
    else:
        text = (
            f"From a filled cache `ssrms-compare compile` took {_seconds(wall)} ({cpu:.1f} s of "
            f"CPU; {where}); the time with an empty cache is not in `paper_figs/compile.json`."
        )
    return _wrap(text)


def _ci_runs(source: Source) -> list[dict]:
    runs = _bench(source, "ci_times").get("runs") or []
    if not runs:
        raise MissingSourceError(f"{source.root}/ci_times.json: no runs")
    return runs


def _span(values: list[float]) -> str:
    """One value, or the range ``a-b`` of several [s]."""
    low, high = min(values), max(values)
    if len(values) == 1 or _seconds(low) == _seconds(high):
        return _seconds(low)
    return f"{_seconds(low)} to {_seconds(high)}"


def _over(runs: list[dict]) -> str:
    """``one run on CPU, N cores, date``, ``2 runs on ...`` or ``3 runs: 2 on ...; 1 on ...``."""
    counts: dict[str, int] = {}
    for run in runs:
        where = _where(run.get("machine"), run.get("date_utc"))
        counts[where] = counts.get(where, 0) + 1
    if len(runs) == 1:
        return f"one run on {next(iter(counts))}"
    if len(counts) == 1:
        return f"{len(runs)} runs on {next(iter(counts))}"
    each = "; ".join(f"{n} on {where}" for where, n in counts.items())
    return f"{len(runs)} runs: {each}"


def ci_install(source: Source) -> str:
    """The README's install time: CI's fresh venv and ``pip install -q -e '.[test]'``."""
    runs = [r for r in _ci_runs(source) if "venv_install" in (r.get("parts_s") or {})]
    if not runs:
        raise MissingSourceError(f"{source.root}/ci_times.json: no run with its install timed")
    return _wrap(
        f"Creating a fresh venv and `pip install -e '.[test]'` took "
        f"{_span([r['parts_s']['venv_install'] for r in runs])} in CI (`scripts/ci_times.py`, "
        f"{_over(runs)}; the package index is a local one); `[test]` holds every optional "
        "backend of `[all]` and the test tools, so `[all]` takes no longer."
    )


def ci_times(source: Source) -> str:
    """The README's CI and suite times: ``paper_figs/ci_times.json`` of ``scripts/ci_times.py``."""
    runs = _ci_runs(source)
    names = {
        "venv_install": "the venv and `pip install -e '.[test]'`",
        "ruff": "ruff",
        "mypy": "mypy",
        "mutation": "the mutation sample",
        "reinstall": "the README's `pip install -e '.[test]'` again",
        "compile": "`ssrms-compare compile` (an empty numba cache)",
    }
    many = len(runs) > 1
    text = f"CI's `bash .ci/run` ({'ranges over ' if many else ''}{_over(runs)}) took "
    totals = [r["total_s"] for r in runs if "total_s" in r]
    text += f"{_span(totals)} in all, of which " if totals else "(total not recorded) "

    def part_time(run: dict, part: str) -> float | None:
        """A part's time: traced, else what an untraced log printed (compile, mutation)."""
        traced = (run.get("parts_s") or {}).get(part)
        if traced is not None:
            return traced
        if part == "compile":
            return (run.get("compile") or {}).get("wall_s")
        return run.get("mutation_modules_s") if part == "mutation" else None

    parts = []
    for part, name in names.items():
        values = [v for r in runs if (v := part_time(r, part)) is not None]
        untraced = part == "mutation" and any(
            "mutation" not in (r.get("parts_s") or {}) for r in runs
        )
        if values:
            name += " (its modules' own times)" if untraced else ""
            parts.append(f"{name} {_span(values)}")
    suites = [r["pytest"] for r in runs]
    counts = []
    for word in ("passed", "failed", "skipped", "error", "errors"):
        values = sorted({s[word] for s in suites if word in s})
        if values:
            counts.append(f"{' / '.join(f'{v:,}' for v in values)} {word}")
    parts.append(
        f"the suite (`python -m pytest -q`, slow tests included) "
        f"{_span([s['seconds'] for s in suites])} by pytest's clock ({', '.join(counts)})"
    )
    text += ", ".join(parts) + "."
    slowest = next((r["durations"] for r in reversed(runs) if r.get("durations")), None)
    if slowest:
        text += (
            " The slowest tests of the last run with `--durations`: "
            + ", ".join(f"`{d['test']}` {_seconds(d['seconds'])}" for d in slowest[:5])
            + "."
        )
    return _wrap(text)


# ------------------------------------- docs/baselines.md, peers.md, ik_locked.md, experiments.md
#: Issue 17's targets: the call's extra time [us], the QP's own overhead [us] and qp-osqp's step
#: over (solve + queries) [-].
CALL_TARGET_US, QP_OVERHEAD_TARGET_US, QP_RATIO_TARGET = 15.0, 30.0, 2.0


def _need(rows: dict[str, dict], *labels: str, where: str) -> list[dict]:
    missing = [label for label in labels if label not in rows]
    if missing:
        raise MissingSourceError(f"{where}: no row {', '.join(missing)}")
    return [rows[label] for label in labels]


def baselines_notes(source: Source) -> str:
    """``docs/baselines.md``: the OSQP encoding, the algebra lookup, issue 17's targets, Pink."""
    data = _bench(source, "bench_baselines")
    where = f"{source.root}/bench_baselines.json"
    line = _rows(data, "ssrms_free_line")
    kept, per_step, lookup = _need(
        line,
        "qp-osqp",
        "qp-osqp (qpsolvers per step)",
        "qp-osqp (algebra looked up per QP)",
        where=where,
    )
    (floor,) = _need(_rows(data, "ssrms_floor"), "bare pinocchio + numpy pinv step", where=where)
    jpi = line["jpi"]
    methods = {k: r for k, r in line.items() if not k.startswith("qp-osqp (")}
    ours = {k: r for k, r in methods.items() if not k.startswith("pink")}
    worst_call = max(ours.items(), key=lambda item: item[1]["overhead_us"])
    pink_call = max(
        (r["overhead_us"] for k, r in methods.items() if k.startswith("pink")), default=None
    )
    qp = {k: r for k, r in methods.items() if "qp_overhead_us" in r}
    worst_qp = max(qp.items(), key=lambda item: item[1]["qp_overhead_us"])

    def verdict(value: float, target: float) -> str:
        return "met" if value <= target else "**missed**"

    call_ok = verdict(worst_call[1]["overhead_us"], CALL_TARGET_US)
    text = [
        f"In the run of the table above ({_bench_where(data)}), on the free-motion line:",
        "",
        f"* **Kept OSQP instance against qpsolvers per step**: qp-osqp's step "
        f"{_us(kept['solve_time_us'])} us against {_us(per_step['solve_time_us'])} us (build "
        f"{_us(kept['qp_build_us'])} against {_us(per_step['qp_build_us'])} us, of which the "
        f"set-up or update {_us(kept['qp_update_us'])} against {_us(per_step['qp_update_us'])} "
        "us).",
        f"* **Algebra lookup**: with osqp's lookup restored in every `OSQP()` the qpsolvers path "
        f"takes {_us(lookup['solve_time_us'])} us a step, "
        f"{_us(lookup['solve_time_us'] - per_step['solve_time_us'])} us more than without.",
        f"* **Issue 17's targets**: the call adds at most {_us(worst_call[1]['overhead_us'])} us "
        f"outside Pink (`{worst_call[0]}`; target <= {CALL_TARGET_US:.0f} us: {call_ok}"
        + (f"; Pink's rows up to {_us(pink_call)} us" if pink_call is not None else "")
        + "); the QP's own "
        f"overhead is {_us(kept['qp_overhead_us'])} us for qp-osqp (target <= "
        f"{QP_OVERHEAD_TARGET_US:.0f} us: {verdict(kept['qp_overhead_us'], QP_OVERHEAD_TARGET_US)}"
        f"; the largest, `{worst_qp[0]}`, {_us(worst_qp[1]['qp_overhead_us'])} us); qp-osqp's "
        f"step is {kept['qp_step_over_solve_and_queries']:.2f} x (solve + queries) (target <= "
        f"{QP_RATIO_TARGET:.0f}: "
        f"{verdict(kept['qp_step_over_solve_and_queries'], QP_RATIO_TARGET)}); its queries are "
        f"{_percent(kept['qp_query_us'] / kept['solve_time_us'])} of its step.",
        f"* **jpi against its floor**: jpi's step {_us(jpi['solve_time_us'])} us, the bare "
        f"Pinocchio + numpy pinv step {_us(floor['solve_time_us'])} us.",
    ]
    panda = _rows(data, "panda_line")
    pinks = [f"pink-{s}" for s in ("osqp", "daqp", "proxqp")]
    if all(p in panda and p in line for p in pinks):
        ssrms = " / ".join(_us(line[p]["solve_time_us"]) for p in pinks)
        bare = " / ".join(_us(panda[p]["solve_time_us"]) for p in pinks)
        text.append(
            f"* **Pink**: {ssrms} us a step (osqp / daqp / proxqp) on the SSRMS line with its "
            f"18 link-obstacle pairs, {bare} us on the Panda without obstacles."
        )
    bullets = [
        textwrap.fill(t, 96, subsequent_indent="  ", break_on_hyphens=False) for t in text[2:]
    ]
    return _wrap(text[0]) + "\n\n" + "\n".join(bullets)


def peers_bench(source: Source) -> str:
    """``docs/peers.md``: the peers' step and solve medians beside ik-han and jpi."""
    data = _bench(source, "bench_peers")
    tracking, solve = _rows(data, "tracking"), _rows(data, "solve")
    if not tracking:
        raise MissingSourceError(f"{source.root}/bench_peers.json: no tracking rows")
    lines = [
        "| method | step [us] | p95 [us] | call - step [us] | solve [us] | solve p95 [us] | "
        "solved | restarts |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for label in list(tracking) + [k for k in solve if k not in tracking]:
        row, sol = tracking.get(label, {}), solve.get(label, {})
        solved = f"{sol['success']}/{sol['steps']}" if sol else ""
        lines.append(
            f"| `{label}` | {_us(row.get('solve_time_us'))} | {_us(row.get('solve_time_p95_us'))} "
            f"| {_us(row.get('overhead_us'))} | {_us(sol.get('solve_time_us'))} | "
            f"{_us(sol.get('solve_time_p95_us'))} | {solved} | {sol.get('restarts', '')} |"
        )
    steps = next(iter(tracking.values()))["steps"]
    note = (
        f"{_bench_where(data)}. Step: medians of {steps:,} tracking steps of the free-motion "
        "line; solve: random reachable poses from theta_ini, solved to 1e-6 m / 1e-6 rad; "
        "restarts: the peers' random restarts over all the solves."
    )
    return "\n".join(lines) + "\n\n" + _wrap(note)


def peers_call(source: Source) -> str:
    """``docs/peers.md``: where a peer's call goes outside the library's clock."""
    data = _bench(source, "bench_peers")
    parts, tracking = _rows(data, "call_parts"), _rows(data, "tracking")
    if not parts:
        raise MissingSourceError(f"{source.root}/bench_peers.json: no call_parts rows")
    lines = [
        "| peer | call - step [us] | found-rule [us] | guard [us] | no-op after the library "
        "[us] | no-op again [us] | SE3 to 4x4 after the library [us] | SE3 to 4x4 again [us] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for label, row in parts.items():
        if "cold_se3_us" not in row:
            raise MissingSourceError(
                f"{source.root}/bench_peers.json: call_parts row {label!r} has no cold_se3_us "
                "(made by a bench_peers.py older than the SE3 timing; run it again)"
            )
        lines.append(
            f"| `{label}` | {_us(tracking.get(label, {}).get('overhead_us'))} | "
            f"{_us(row['judge_us'])} | {_us(row['guard_us'])} | {row['cold_noop_us']:.2f} | "
            f"{row['warm_noop_us']:.2f} | {row['cold_se3_us']:.2f} | {row['warm_se3_us']:.2f} |"
        )
    return (
        "\n".join(lines) + "\n\n" + _wrap(f"{_bench_where(data)}, tracking the free-motion line.")
    )


def peers_call_solve(source: Source) -> str:
    """``docs/peers.md``: what a peer's ``solve`` spends on the guard and the found-rule."""
    data = _bench(source, "bench_peers")
    parts = _rows(data, "call_parts_solve")
    if not parts:
        raise MissingSourceError(
            f"{source.root}/bench_peers.json: no call_parts_solve rows (made by a bench_peers.py "
            "older than its solve section; run it again)"
        )
    lines = [
        "| peer | call - solve [us] | found-rule [us] | guard [us] |",
        "|---|---:|---:|---:|",
    ]
    for label, row in parts.items():
        lines.append(
            f"| `{label}` | {_us(row['overhead_us'])} | {_us(row['judge_us'])} | "
            f"{_us(row['guard_us'])} |"
        )
    return (
        "\n".join(lines)
        + "\n\n"
        + _wrap(
            f"{_bench_where(data)}, solving the random poses from theta_ini (medians per solve; "
            "the found-rule summed over a solve's searches; the timers' own cost included)."
        )
    )


def ikpy_cases(source: Source) -> str:
    """``docs/peers.md``: ikpy's method wall time in every case of a full ``reproduce``."""
    rows = _case_rows(source, "method_wall_time_s", "ikpy rows", method="ikpy")
    each = ", ".join(f"{r['case']} {float(r['method_wall_time_s']):.1f} s" for r in rows)
    return _wrap(
        f"ikpy's runs in the full `reproduce` of {source.machine()} (`cases.csv`, "
        f"`method_wall_time_s`): {each}."
    )


def ik_locked_ratio(source: Source) -> str:
    """``docs/ik_locked.md``: how much slower a locked-joint step is than IK-HAN's."""
    locked = _rows(_bench(source, "bench_ik_locked"), "free_motion_step")
    pairs = [("ik-locked q1", "ik-han"), ("ik-locked-grid q1", "ik-han-grid")]
    pairs += [("ik-locked q7", "ik-han"), ("ik-locked-grid q7", "ik-han-grid")]
    if any(a not in locked or b not in locked for a, b in pairs):
        raise MissingSourceError(f"{source.root}/bench_ik_locked.json: no ik-locked/ik-han rows")
    ratios = [locked[a]["step_us"] / locked[b]["step_us"] for a, b in pairs]
    each = ", ".join(f"`{a}` {r:.0f} x `{b}`" for (a, b), r in zip(pairs, ratios, strict=True))
    return _wrap(
        f"In the benchmark above a locked-joint step takes {min(ratios):.0f} to "
        f"{max(ratios):.0f} times IK-HAN's with the same search ({each})."
    )


def random_poses_cost(source: Source) -> str:
    """``docs/experiments.md``, ``report.md``: what the 500 random poses cost, scaled to 10,000."""
    rows = _case_rows(source, "method_wall_time_s", "random_poses rows", case="random_poses")
    poses = int(float(rows[0]["n_steps"]))
    total = sum(float(r["method_wall_time_s"]) for r in rows)
    rows.sort(key=lambda r: -float(r["step_time_median_us"]))
    slowest = ", ".join(
        f"`{r['method']}` {float(r['step_time_median_us']) / 1000:.1f} ms" for r in rows[:3]
    )
    scale = 10_000 / poses
    longest = max(rows, key=lambda r: float(r["method_wall_time_s"]))
    return _wrap(
        f"In the full `reproduce` of {source.machine()} (`cases.csv`) the {poses:,} random poses "
        f"took {_seconds(total)} of method runs in all; the slowest medians per solve from "
        f"theta_ini: {slowest}. At that rate the 10,000 poses of `random_poses.toml` take about "
        f"{_seconds(total * scale)} of method runs, of which `{longest['method']}` alone "
        f"{_seconds(float(longest['method_wall_time_s']) * scale)} (one method's run is one job "
        "on one worker)."
    )


def ci_mutation(source: Source) -> str:
    """``docs/testing.md``: the mutation sample's time in CI (``paper_figs/ci_times.json``)."""
    runs = _ci_runs(source)
    values = []
    for run in runs:
        traced = (run.get("parts_s") or {}).get("mutation")
        value = traced if traced is not None else run.get("mutation_modules_s")
        if value is not None:
            values.append(value)
    if not values:
        raise MissingSourceError(f"{source.root}/ci_times.json: no mutation time")
    return _wrap(
        f"In CI the sample of both modules took {_span(values)} (`scripts/ci_times.py`, "
        f"{_over(runs)})."
    )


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
    "ik_han_steps": ik_han_steps,
    "ik_han_pso_grid": ik_han_pso_grid,
    "ik_han_random_poses": ik_han_random_poses,
    # cases.csv and reproduce.json of a reproduce
    "ik_han_cases": ik_han_cases,
    "dynamic_clearances": dynamic_clearances,
    "reproduce_pool": reproduce_pool,
    # the sweeps' report tables of a reproduce (paper_figs/paper_*.csv)
    "hold_swarms": hold_swarms,
    "avoidance_count": avoidance_count,
    "fig21_phases": fig21_phases,
    "printed_errors": printed_errors,
    # ssrms-compare compile --json and scripts/ci_times.py (paper_figs/compile.json, ci_times.json)
    "compile_time": compile_time,
    "ci_install": ci_install,
    "ci_times": ci_times,
    # docs/baselines.md, peers.md, ik_locked.md, experiments.md, report.md, testing.md
    "baselines_notes": baselines_notes,
    "peers_bench": peers_bench,
    "peers_call": peers_call,
    "peers_call_solve": peers_call_solve,
    "ikpy_cases": ikpy_cases,
    "ik_locked_ratio": ik_locked_ratio,
    "random_poses_cost": random_poses_cost,
    "ci_mutation": ci_mutation,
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
