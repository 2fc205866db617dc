"""The report: ``report.md`` with PNG figures and the tables as CSV and LaTeX, from run data.

:func:`write_report` reads only run directories (the format of ``docs/results_format.md``)
and, optionally, a complexity results directory (:mod:`ssrms_compare.study.complexity`, recognised
by ``"mode": "complexity"`` in its manifest). Every number of the report comes from those
files; the only literal numbers are the paper's printed values, shown beside the measured ones.

Reports diff cleanly: no timestamps, runs in the order given, methods in run order, every
number in a fixed format (:func:`ssrms_compare.report.tables.number_cell`).

Interpretations (also in ``docs/report.md``):

* **Table 2 is measured on the dynamic-obstacles run** when there is one: the paper's IK-HAN
  accuracy (0.731 mm, 0.059 deg) is the maximum error of its dynamic-obstacles case
  (Section V-B, Fig. 19). Without such a run the first tracking run on the SSRMS arm is used,
  and the report says which. Accuracy = maximum error over the run; efficiency = time per
  step between adjacent waypoints, the mean (the paper's "average consuming time") and the
  median. The paper's rows other than IK-HAN are quoted from other papers ([11], [3], [10])
  with other trajectories; only the IK-HAN row is the same experiment.
* **Orientation error.** The tables use the full rotation angle; the paper's eq. (54) as
  printed is half of it (see :mod:`ssrms_compare.model.poses`), so the paper's 0.059 deg is to be
  compared with half the measured value as well; the report prints both.
* **Convergence index (52)** per step: ``c_g = (F_g - F_last) / (F_0 - F_last)`` with F_g the
  swarm's best fitness after generation g; the paper's Gamma^opt, "the global optimal fitness",
  is estimated by the last generation's best. A step whose best fitness did not change
  (``F_0 == F_last``) has no defined c; it is left out of the statistics and counted.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.report import figures
from ssrms_compare.report.tables import (
    Cell,
    MeasuredMethod,
    Table,
    case_table,
    method_label,
    number_cell,
    parse_float,
    table2,
)
from ssrms_compare.study.complexity import (
    ComplexityResults,
    agreement_sentences,
    fit_loglog,
    flops_eq60,
    flops_eq61,
    load_complexity,
)

__all__ = [
    "PAPER_FIGURES",
    "RunData",
    "convergence_index",
    "load_run",
    "write_report",
]

#: Which paper figure a figure kind of a paper case reproduces.
PAPER_FIGURES: dict[str, dict[str, str]] = {
    "free_motion": {
        "configurations": "14a-b",
        "eo_joints": "14c-d",
        "convergence": "15",
        "errors_time": "16",
    },
    "dynamic_obstacles": {
        "configurations": "17a-d",
        "eo_joints": "17e",
        "x2_active": "18a",
        "convergence": "18b",
        "errors_time": "19",
        "error_histograms": "20",
        "manipulability_tasks": "21",
    },
}

#: The paper's printed numbers of its two cases (Section V-A and V-B), to print beside ours.
PAPER_CASE_NUMBERS: dict[str, dict[str, float]] = {
    "free_motion": {
        "e_px_mm": 0.257,
        "e_py_mm": 2e-12,
        "e_pz_mm": 0.006,
        "e_p_mm": 0.257,
        "e_rot_deg": 1.19e-12,
    },
    "dynamic_obstacles": {
        "e_px_mm": -0.691,
        "e_py_mm": 0.109,
        "e_pz_mm": 0.343,
        "e_p_mm": 0.731,
        "e_rot_deg": 0.059,
        "x2_active_steps": 182,
        "steps": 2000,
    },
}

#: Snapshot times of the configuration figures of the paper cases [s] (Fig. 17: t_s0, t_s1,
#: t_s); more snapshots are spread evenly over the run.
PAPER_SNAPSHOT_TIMES_S: dict[str, tuple[float, ...]] = {
    "dynamic_obstacles": (0.5, 10.0, 24.9),
    "free_motion": (35.0,),
}

#: Methods whose data the paper's IK-HAN figures are drawn from, in order of preference.
_PREFERRED = ("ik-han", "ik-han-grid")
_N_SNAPSHOTS = 6


# ---------------------------------------------------------------------- reading
@dataclass(frozen=True)
class RunData:
    """One run directory, read.

    Attributes:
        path: The directory.
        manifest: ``manifest.json``.
        summary: The rows of ``summary.csv`` (column -> text), run order.
        waypoints: Columns of ``waypoints.csv`` as float arrays (empty dict if absent).
        steps: Method -> columns of ``steps/<method>.csv`` (float arrays; empty cells NaN).
        traces: Method -> columns of ``traces/<method>.csv``.
    """

    path: Path
    manifest: dict
    summary: tuple[dict[str, str], ...]
    waypoints: dict[str, np.ndarray] = field(default_factory=dict)
    steps: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    traces: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)

    @property
    def experiment(self) -> str:
        """The config name (``free_motion``...)."""
        return str(self.manifest.get("experiment") or self.path.name)

    @property
    def mode(self) -> str:
        """``track`` or ``solve``."""
        return str(self.manifest.get("mode", "track"))

    @property
    def robot(self) -> str:
        """``ssrms`` or ``panda``."""
        return str(self.manifest.get("robot", "ssrms"))

    @property
    def methods(self) -> list[str]:
        """Methods in run order (those of ``summary.csv``)."""
        return [row["method"] for row in self.summary]

    def options(self, method: str) -> dict:
        """The resolved options of a method (from the manifest)."""
        return dict((self.manifest.get("method_options") or {}).get(method) or {})

    def label(self, method: str) -> str:
        """The printed name of a method (``qp (daqp)``)."""
        return method_label(method, self.options(method))

    def has(self, method: str, column: str) -> bool:
        """Whether ``steps/<method>.csv`` has ``column`` with at least one value."""
        values = self.steps.get(method, {}).get(column)
        return values is not None and bool(np.any(np.isfinite(values)))


def _read_columns(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        try:
            header = next(reader)
        except StopIteration:
            raise InvalidInputError(f"{path}: empty file (no header row)") from None
        rows = list(reader)
    columns: dict[str, np.ndarray] = {}
    for index, name in enumerate(header):
        try:
            columns[name] = np.array(
                [
                    float(row[index]) if index < len(row) and row[index] != "" else math.nan
                    for row in rows
                ]
            )
        except ValueError as exc:
            raise InvalidInputError(f"{path}: column {name!r} is not numeric ({exc})") from None
    return columns


def load_run(run_dir: str | Path) -> RunData:
    """Read a run directory.

    Raises:
        InvalidInputError: the directory, its ``manifest.json`` or ``summary.csv`` is missing
            (an interrupted run has no summary), or a file is malformed; the message names it.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise InvalidInputError(f"run directory {str(path)!r} does not exist")
    manifest_path, summary_path = path / "manifest.json", path / "summary.csv"
    for required in (manifest_path, summary_path):
        if not required.is_file():
            raise InvalidInputError(
                f"{str(path)!r} is not a complete run directory: {required.name} is missing "
                "(an interrupted run?)"
            )
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{manifest_path}: not valid JSON ({exc})") from None
    with summary_path.open(newline="", encoding="utf-8") as handle:
        summary = tuple(dict(row) for row in csv.DictReader(handle))
    if summary and "method" not in summary[0]:
        raise InvalidInputError(f"{summary_path}: no 'method' column")
    waypoints = _read_columns(path / "waypoints.csv") if (path / "waypoints.csv").is_file() else {}
    steps, traces = {}, {}
    for row in summary:
        method = row["method"]
        step_file = path / "steps" / f"{method}.csv"
        if step_file.is_file():
            steps[method] = _read_columns(step_file)
        trace_file = path / "traces" / f"{method}.csv"
        if trace_file.is_file():
            traces[method] = _read_columns(trace_file)
    return RunData(path, manifest, summary, waypoints, steps, traces)


# ---------------------------------------------------------------------- analysis
@dataclass(frozen=True)
class ConvergenceIndex:
    """The convergence index (52) of every step of one method.

    Attributes:
        steps: Step numbers, one per row of ``index``.
        index: (steps, generations) matrix of c_g; NaN rows where c is undefined.
        undefined: Number of steps with ``F_0 == F_last``.
    """

    steps: np.ndarray
    index: np.ndarray
    undefined: int


def convergence_index(trace: Mapping[str, np.ndarray]) -> ConvergenceIndex:
    """Eq. (52) per step from a trace: ``c_g = (F_g - F_last) / (F_0 - F_last)``.

    Args:
        trace: Columns ``step``, ``generation``, ``best_fitness`` of ``traces/<method>.csv``.

    Returns:
        The matrix (rows in step order, columns in generation order; a step with fewer
        generations is padded with NaN and left out of the statistics).
    """
    step = np.asarray(trace["step"], dtype=int)
    generation = np.asarray(trace["generation"], dtype=int)
    fitness = np.asarray(trace["best_fitness"], dtype=float)
    steps, step_rows = np.unique(step, return_inverse=True)
    generations, generation_cols = np.unique(generation, return_inverse=True)
    best = np.full((len(steps), len(generations)), np.nan)
    best[step_rows, generation_cols] = fitness
    first, last = best[:, :1], best[:, -1:]
    span = first - last
    tolerance = 1e-12 * np.maximum(1.0, np.abs(first))
    defined = (np.abs(span) > tolerance)[:, 0] & np.all(np.isfinite(best), axis=1)
    index = np.full_like(best, np.nan)
    index[defined] = (best[defined] - last[defined]) / span[defined]
    return ConvergenceIndex(steps, index, int(np.sum(~defined)))


def _signed_extreme(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values[np.argmax(np.abs(values))]) if values.size else math.nan


def _fmt(value: float, style: str = "sig4") -> str:
    return number_cell(value, style).text or "n/a"


# ---------------------------------------------------------------------- report assembly
class _Writer:
    """Collects the Markdown of the report and the files written beside it."""

    def __init__(self, out_dir: Path) -> None:
        self.out = out_dir
        self.lines: list[str] = []
        self.skipped: list[str] = []
        self.index: list[dict[str, object]] = []
        self.label_of: dict[int, str] = {}

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def table(self, table: Table) -> None:
        paths = table.write(self.out)
        self.index.append(
            {
                "kind": "table",
                "name": table.name,
                "title": table.title,
                "files": [p.name for p in paths.values()],
            }
        )
        self.add(
            f"**{table.title}** (files: `{paths['csv'].name}`, `{paths['tex'].name}`)",
            "",
            table.to_markdown().rstrip("\n"),
            "",
        )
        for note in table.notes:
            self.add(f"- {note}")
        if table.notes:
            self.add("")

    def figure(self, fig, name: str, caption: str, paper_figure: str | None = None) -> None:
        path = figures.save_figure(fig, self.out / f"{name}.png")
        self.index.append(
            {
                "kind": "figure",
                "name": name,
                "file": path.name,
                "caption": caption,
                "paper_figure": paper_figure,
            }
        )
        self.add(f"![{caption}]({path.name})", "", caption, "")

    def skip(self, what: str, why: str) -> None:
        line = f"{what}: skipped, {why}."
        self.skipped.append(line)
        self.add(f"*{line}*", "")


def _labels(runs: Sequence[RunData]) -> list[str]:
    labels, seen = [], {}
    for run in runs:
        base = re.sub(r"[^A-Za-z0-9_.-]+", "_", run.experiment)
        seen[base] = seen.get(base, 0) + 1
        labels.append(base if seen[base] == 1 else f"{base}-{seen[base]}")
    return labels


def _header(
    w: _Writer, runs: Sequence[RunData], labels: Sequence[str], complexity: ComplexityResults | None
) -> None:
    w.add(
        "# ssrms_compare report",
        "",
        "Generated by `ssrms_compare.report.write.write_report` from the directories below; every "
        "number is read from their files (the paper's printed values are marked *paper*). "
        "Errors: position |p_d - p_e| (eq. 53), orientation = full rotation angle (the "
        "paper's eq. 54 as printed is half of it). Times are the method's own work per "
        "step.",
        "",
    )
    rows = []
    for run, label in zip(runs, labels, strict=True):
        rows.append(
            (
                Cell(label),
                Cell(run.path.name),
                Cell(run.mode),
                Cell(run.robot),
                Cell(", ".join(run.label(m) for m in run.methods)),
                Cell(str(run.manifest.get("seed", ""))),
                Cell(str(run.manifest.get("git_commit") or "not a git checkout")),
            )
        )
    if complexity is not None:
        rows.append(
            (
                Cell("complexity"),
                Cell(complexity.path.name),
                Cell("complexity"),
                Cell("ssrms + chains"),
                Cell(", ".join(_complexity_methods(complexity))),
                Cell(str(complexity.manifest.get("seed", ""))),
                Cell(str(complexity.manifest.get("git_commit") or "not a git checkout")),
            )
        )
    w.add("## Runs", "")
    w.add(
        Table(
            "runs",
            "runs",
            ("run", "directory", "mode", "robot", "methods", "seed", "git commit"),
            tuple(rows),
        ).to_markdown()
    )
    sources = [*zip(labels, (r.manifest for r in runs), strict=True)]
    if complexity is not None:
        sources.append(("complexity", complexity.manifest))
    machines = []
    for label, manifest in sources:
        machine = manifest.get("machine") or {}
        machines.append(
            (
                Cell(label),
                Cell(str(machine.get("cpu", ""))),
                Cell(str(machine.get("cores", ""))),
                Cell(str(machine.get("python", ""))),
                Cell(str(machine.get("platform", ""))),
            )
        )
    w.add("## Machine", "")
    w.add(
        Table(
            "machine", "machine", ("run", "CPU", "cores", "python", "platform"), tuple(machines)
        ).to_markdown()
    )
    packages = sorted({p for _, m in sources for p in (m.get("versions") or {})})
    if packages:
        columns = [label for label, _ in sources]
        version_rows = tuple(
            (Cell(p), *(Cell(str((m.get("versions") or {}).get(p, ""))) for _, m in sources))
            for p in packages
        )
        w.add("## Package versions", "")
        w.add(Table("versions", "versions", ("package", *columns), version_rows).to_markdown())


def _complexity_methods(results: ComplexityResults) -> list[str]:
    swarm = list(dict.fromkeys(r["method"] for r in results.swarm))
    return swarm + [m for m in results.dof_methods() if m not in swarm]


def _table2_run(runs: Sequence[RunData]) -> int | None:
    for i, run in enumerate(runs):
        if run.experiment == "dynamic_obstacles" and run.mode == "track":
            return i
    for i, run in enumerate(runs):
        if run.mode == "track" and run.robot == "ssrms":
            return i
    return None


def _measured_complexity(results: ComplexityResults | None) -> dict[str, tuple[str, str]]:
    if results is None:
        return {}
    out = {}
    fit = results.swarm_fit()
    if fit is not None:
        name = results.swarm[0]["method"]
        out[name] = (
            f"(particles x iterations)^{fit.slope:.2f}",
            f"$(N_p N_i)^{{{fit.slope:.2f}}}$",
        )
    for method in results.dof_methods():
        fit = results.dof_fit(method)
        if fit is not None:
            n, _ = results.dof_series(method)
            out[method] = (
                f"n^{fit.slope:.2f} (n = {int(n.min())}-{int(n.max())})",
                f"$n^{{{fit.slope:.2f}}}$ ($n = {int(n.min())}$--${int(n.max())}$)",
            )
    return out


def _table2(
    w: _Writer, runs: Sequence[RunData], labels: Sequence[str], complexity: ComplexityResults | None
) -> None:
    w.add("## Table 2 of the paper, reproduced", "")
    index = _table2_run(runs)
    measured_complexity = _measured_complexity(complexity)
    measured: list[MeasuredMethod] = []
    notes = []
    if index is None:
        notes.append("No tracking run on the SSRMS arm was given: only the paper's values.")
        run_label = None
    else:
        run, run_label = runs[index], labels[index]
        if run.experiment == "dynamic_obstacles":
            notes.append(
                f"Measured on run `{run_label}`: the paper's IK-HAN accuracy (0.731 mm, "
                "0.059 deg) is the maximum error of its dynamic-obstacles case "
                "(Section V-B, Fig. 19), so the measured columns are that case too."
            )
        else:
            notes.append(
                f"Measured on run `{run_label}` (no dynamic-obstacles run was given; "
                "the paper's IK-HAN values are of its dynamic-obstacles case)."
            )
        for row in run.summary:
            method = row["method"]
            times = run.steps.get(method, {}).get("step_time_s")
            mean_ms = (
                float(np.nanmean(times)) * 1e3 if times is not None and times.size else (math.nan)
            )
            text, latex = measured_complexity.get(method, ("", None))
            measured.append(
                MeasuredMethod(
                    method=method,
                    label=run.label(method),
                    position_max_mm=parse_float(row.get("pos_err_max_mm")),
                    orientation_max_deg=parse_float(row.get("rot_err_max_deg")),
                    time_mean_ms=mean_ms,
                    time_median_ms=parse_float(row.get("step_time_median_us")) * 1e-3,
                    complexity=text,
                    complexity_latex=latex,
                )
            )
    notes += [
        "Position and orientation accuracy are the maximum errors over the run; the "
        "orientation is the full rotation angle, whose half is the paper's eq. (54) as "
        "printed: compare the paper's 0.059 deg with half the measured value.",
        "Time per step is the method's own work between adjacent waypoints (the paper's "
        "'efficiency'): the mean (the paper reports an average) and the median.",
        "The paper's IK-JPI, IK-CLO and RBF-NN values are quoted from refs. [11], [3] and [10], "
        "measured on other trajectories and machines; only the IK-HAN row is the same "
        "experiment. The paper's machine: Intel Core i5-6300HQ 2.30 GHz, 4 cores, VS2010.",
    ]
    if complexity is not None:
        notes.append(
            "Measured complexity: the fitted log-log slope of the complexity study "
            "(IK-HAN against particles x iterations; the others against DOF on "
            "synthetic chains); see the complexity section."
        )
    w.table(table2(measured, run_label, notes))


def _steps_table(w: _Writer, run: RunData, label: str) -> None:
    n_steps = {row["method"]: row.get("n_steps", "") for row in run.summary}
    counts = sorted(set(n_steps.values()))
    dt = run.manifest.get("dt_s")
    bits = [f"mode `{run.mode}`", f"robot `{run.robot}`", f"seed {run.manifest.get('seed')}"]
    if counts:
        bits.append(f"{'/'.join(counts)} {'poses' if run.mode == 'solve' else 'steps'}")
    if dt and run.mode == "track":
        bits.append(f"dt = {dt:g} s")
    w.add(f"Run directory `{run.path.name}`: " + ", ".join(bits) + ".", "")
    for skipped in run.manifest.get("skipped_methods") or []:
        w.add(f"*Not run: `{skipped.get('method')}`: {skipped.get('reason')}.*", "")
    obstacles = run.manifest.get("obstacles") or []
    if obstacles:
        safety = run.manifest.get("safety") or {}
        desc = "; ".join(
            f"{o.get('name', 'obstacle')} at [{', '.join(f'{c:.4g}' for c in o['center_m'])}] m, "
            f"radius {o['radius_m']:.4g} m"
            for o in obstacles
        )
        extra = ""
        if safety:
            extra = (
                f" Collision distance xi_0 = {safety.get('collision_distance_m', math.nan):g}"
                f" m (the capsule radius: clearance 0 = the paper's d = xi_0), safety "
                f"margin xi = {safety.get('safety_margin_m', math.nan):g} m."
            )
        w.add(f"Obstacles: {desc}.{extra}", "")
    w.table(
        case_table(
            f"{label}_summary",
            f"{label}: one row per method (summary.csv)",
            run.summary,
            run.mode,
            run.manifest.get("method_options"),
        )
    )


def _pick(run: RunData, columns: Iterable[str]) -> str | None:
    """The method whose data a single-method figure shows: IK-HAN first, then run order."""
    columns = list(columns)
    order = [m for m in _PREFERRED if m in run.methods] + [
        m for m in run.methods if m not in _PREFERRED
    ]
    for method in order:
        if all(run.has(method, c) for c in columns):
            return method
    return None


def _paper_figure(w: _Writer, run: RunData, kind: str, fig, caption: str) -> None:
    """Save a figure of a run as ``<label>_<kind>.png`` with its paper figure number."""
    w.figure(
        fig,
        f"{w.label_of[id(run)]}_{kind}",
        caption,
        PAPER_FIGURES.get(run.experiment, {}).get(kind),
    )


def _paper_tag(run: RunData, kind: str) -> str:
    number = PAPER_FIGURES.get(run.experiment, {}).get(kind)
    return f" (paper Fig. {number})" if number else ""


def _load_robot(name: str):
    from ssrms_compare.model.robot import load_panda, load_ssrms

    loaders = {"ssrms": load_ssrms, "panda": load_panda}
    return loaders[name]() if name in loaders else None


def _snapshot_indices(run: RunData, t: np.ndarray) -> list[int]:
    wanted = list(np.linspace(t[0], t[-1], _N_SNAPSHOTS))
    wanted += [s for s in PAPER_SNAPSHOT_TIMES_S.get(run.experiment, ()) if t[0] <= s <= t[-1]]
    indices = sorted({int(np.argmin(np.abs(t - s))) for s in wanted})
    return indices


def _configuration_figures(w: _Writer, run: RunData, label: str) -> None:
    what = f"configurations{_paper_tag(run, 'configurations')}"
    robot = _load_robot(run.robot)
    if robot is None:
        w.skip(what, f"no model for robot {run.robot!r} (ssrms and panda are known)")
        return
    method = _pick(run, ("t", *(f"q{i + 1}" for i in range(robot.nq))))
    if method is None:
        w.skip(what, f"no method has the {robot.nq} joint columns q1..q{robot.nq}")
        return
    steps = run.steps[method]
    q = np.column_stack([steps[f"q{i + 1}"] for i in range(robot.nq)])
    t = steps["t"]
    indices = _snapshot_indices(run, t)
    points = []
    for k in indices:
        frames = robot.joint_frames(q[k])
        points.append(np.vstack([np.zeros(3), *(f.translation for f in frames)]))
    obstacles = [
        figures.ObstacleSphere(
            tuple(o["center_m"]), float(o["radius_m"]), o.get("name", "obstacle")
        )
        for o in run.manifest.get("obstacles") or []
    ]
    path = None
    if {"x", "y", "z"} <= set(run.waypoints):
        path = np.column_stack([run.waypoints[c] for c in "xyz"])
    fig = figures.configurations_figure(
        points, t[indices], obstacles, target_path_m=path, method=run.label(method)
    )
    _paper_figure(
        w,
        run,
        "configurations",
        fig,
        f"{label}, {run.label(method)}: the arm at {len(indices)} times in two views "
        f"(links as lines through the joint origins, obstacles as red spheres of their "
        f"radius, desired tool path dashed){_paper_tag(run, 'configurations')}.",
    )


def _time_series_figures(w: _Writer, run: RunData, label: str) -> None:
    # e_o and joints (14c-d, 17e)
    method = _pick(run, ("t", "q1"))
    if method is None:
        w.skip("e_o and joint trajectories", "no joint data")
    else:
        steps = run.steps[method]
        nq = sum(1 for c in steps if c.startswith("q") and c[1:].isdigit())
        q = np.column_stack([steps[f"q{i + 1}"] for i in range(nq)])
        eo = np.column_stack([steps[f"eo_{a}"] for a in "xyz"]) if run.has(method, "eo_x") else None
        fig = figures.eo_joints_figure(steps["t"], eo, q, method=run.label(method))
        _paper_figure(
            w,
            run,
            "eo_joints",
            fig,
            f"{label}, {run.label(method)}: "
            + ("elbow orientation e_o and " if eo is not None else "")
            + f"joint trajectories{_paper_tag(run, 'eo_joints')}."
            + ("" if eo is not None else " (e_o exists only on the SSRMS arm.)"),
        )
    # errors over time (16, 19) and histograms (20)
    method = _pick(run, ("pos_err_x_m", "rot_err_rad"))
    if method is None:
        w.skip("errors over time", "no error columns")
        return
    steps = run.steps[method]
    err = np.column_stack([steps[f"pos_err_{a}_m"] for a in "xyz"])
    fig = figures.errors_time_figure(
        steps["t"], err, steps["rot_err_rad"], method=run.label(method)
    )
    extremes = [_signed_extreme(1e3 * err[:, i]) for i in range(3)]
    e_p = 1e3 * float(np.nanmax(np.linalg.norm(err, axis=1)))
    e_rot = math.degrees(float(np.nanmax(steps["rot_err_rad"])))
    caption = (
        f"{label}, {run.label(method)}: position error components and orientation "
        f"error over time{_paper_tag(run, 'errors_time')}. Signed extremes "
        f"e_px = {_fmt(extremes[0])} mm, e_py = {_fmt(extremes[1])} mm, "
        f"e_pz = {_fmt(extremes[2])} mm, max |e_p| = {_fmt(e_p)} mm, max orientation "
        f"error {_fmt(e_rot)} deg (half angle, eq. 54 as printed: {_fmt(e_rot / 2)} deg)."
    )
    paper = PAPER_CASE_NUMBERS.get(run.experiment)
    if paper:
        caption += (
            f" Paper: e_px = {paper['e_px_mm']:g}, e_py = {paper['e_py_mm']:g}, "
            f"e_pz = {paper['e_pz_mm']:g}, |e_p| = {paper['e_p_mm']:g} mm, "
            f"{paper['e_rot_deg']:g} deg."
        )
    _paper_figure(w, run, "errors_time", fig, caption)
    fig = figures.error_histograms_figure(err, steps["rot_err_rad"], method=run.label(method))
    mean_mm = 1e3 * float(np.nanmean(np.linalg.norm(err, axis=1)))
    _paper_figure(
        w,
        run,
        "error_histograms",
        fig,
        f"{label}, {run.label(method)}: distributions of the position error components "
        f"and the orientation error{_paper_tag(run, 'error_histograms')}. Mean |e_p| = "
        f"{_fmt(mean_mm)} mm, mean orientation error "
        f"{_fmt(math.degrees(float(np.nanmean(steps['rot_err_rad']))))} deg"
        + (
            " (paper: 0.1315 mm and -0.011 deg, a signed mean of an angle that cannot be negative)."
            if run.experiment == "dynamic_obstacles"
            else "."
        ),
    )


def _ik_han_figures(w: _Writer, run: RunData, label: str) -> None:
    # convergence index (15, 18b)
    what = f"convergence index (52){_paper_tag(run, 'convergence')}"
    traced = [m for m in run.methods if m in run.traces]
    if not traced:
        w.skip(what, "no method wrote a PSO trace (traces/<method>.csv; IK-HAN did not run)")
    else:
        method = next((m for m in _PREFERRED if m in traced), traced[0])
        ci = convergence_index(run.traces[method])
        groups: dict[str, np.ndarray] = {}
        split = ""
        if run.has(method, "extra_x2_active"):
            steps = run.steps[method]
            active_by_step = dict(
                zip(steps["step"].astype(int), steps["extra_x2_active"], strict=True)
            )
            active = np.array([active_by_step.get(int(s), np.nan) == 1 for s in ci.steps])
            if active.any() and (~active).any():
                groups = {
                    "c_fm (free motion)": ci.index[~active],
                    "c_oa (X2 active, avoiding obstacles)": ci.index[active],
                }
                split = " split by whether X2 was active"
        if not groups:
            groups = {"every step": ci.index}
        fig = figures.convergence_figure(groups, method=run.label(method))
        defined = ci.index[np.all(np.isfinite(ci.index), axis=1)]
        caption = (
            f"{label}, {run.label(method)}: convergence index c_g = (F_g - F_last) / "
            f"(F_0 - F_last) per step over the PSO generations{split}: median and "
            f"25-75 % / 5-95 % bands{_paper_tag(run, 'convergence')}. "
            f"{defined.shape[0]} steps; {ci.undefined} steps whose best fitness did not "
            f"change (F_0 = F_last, c undefined) are left out."
        )
        if defined.shape[1] > 12 and defined.shape[0]:
            c12 = defined[:, 12]
            caption += (
                f" At generation 12: median c = {_fmt(float(np.median(c12)))}, "
                f"95th percentile {_fmt(float(np.percentile(c12, 95)))}; "
                f"{_fmt(float(np.mean(c12 <= 0.002)), 'pct')} of the steps are within "
                f"0.2 % (the paper: within 0.2 % after the 12th generation)."
            )
        _paper_figure(w, run, "convergence", fig, caption)
    # X2 active (18a)
    what = f"X2 activity{_paper_tag(run, 'x2_active')}"
    method = _pick(run, ("extra_x2_active",))
    if method is None:
        w.skip(what, "no method recorded extra_x2_active (IK-HAN did not run)")
    else:
        steps = run.steps[method]
        active = steps["extra_x2_active"]
        fig = figures.x2_active_figure(steps["t"], active, method=run.label(method))
        caption = (
            f"{label}, {run.label(method)}: steps in which the obstacle task X2 was "
            f"active: {int(np.nansum(active))} of {len(active)}"
            f"{_paper_tag(run, 'x2_active')}."
        )
        paper = PAPER_CASE_NUMBERS.get(run.experiment, {})
        if "x2_active_steps" in paper:
            caption += (
                f" Paper: {paper['x2_active_steps']:g} of {paper['steps']:g} (its Fig. "
                "18a codes 0 = avoidance, 1 = free motion; here 1 = X2 active)."
            )
        _paper_figure(w, run, "x2_active", fig, caption)
    # manipulability, X3, X4 (21)
    what = f"manipulability with X3 and X4{_paper_tag(run, 'manipulability_tasks')}"
    method = _pick(run, ("manipulability", "extra_X3", "extra_X4"))
    if method is None:
        w.skip(what, "no method recorded extra_X3 and extra_X4 (IK-HAN did not run)")
    else:
        steps = run.steps[method]
        fig = figures.manipulability_tasks_figure(
            steps["t"],
            steps["manipulability"],
            steps["extra_X3"],
            steps["extra_X4"],
            method=run.label(method),
        )
        r3 = figures.pearson_correlation(steps["manipulability"], steps["extra_X3"])
        r4 = figures.pearson_correlation(steps["manipulability"], steps["extra_X4"])
        _paper_figure(
            w,
            run,
            "manipulability_tasks",
            fig,
            f"{label}, {run.label(method)}: manipulability sqrt(det(J J^T)) and the task "
            f"values X3 (eq. 49) and X4 (eq. 50){_paper_tag(run, 'manipulability_tasks')}. "
            f"Pearson correlation with manipulability: X3 r = {r3:.2f}, X4 r = {r4:.2f} "
            "(the paper: positive with X3, negative with X4).",
        )


def _comparison_figures(w: _Writer, run: RunData, label: str) -> None:
    methods = [m for m in run.methods if run.has(m, "pos_err_m") and run.has(m, "step_time_s")]
    if not methods:
        w.skip("per-method distributions", "no steps files with errors and times")
        return
    colors = figures.method_colors(methods)
    labels = {m: run.label(m) for m in methods}
    colors = {labels[m]: c for m, c in colors.items()}
    pos = {labels[m]: 1e3 * run.steps[m]["pos_err_m"] for m in methods}
    rot = {labels[m]: np.degrees(run.steps[m]["rot_err_rad"]) for m in methods}
    time_ms = {labels[m]: 1e3 * run.steps[m]["step_time_s"] for m in methods}
    per = "solve" if run.mode == "solve" else "step"
    fig = figures.distributions_figure(
        pos, rot, time_ms, colors=colors, time_label=f"time per {per} [ms]"
    )
    _paper_figure(
        w,
        run,
        "distributions",
        fig,
        f"{label}: position error, orientation error and time per {per} of every method "
        "(box 25-75 %, whiskers 5-95 %, line at the median; log scales).",
    )
    if run.mode != "track":
        return
    t = {labels[m]: run.steps[m]["t"] for m in methods}
    fig = figures.errors_time_all_figure(t, pos, rot, colors=colors)
    _paper_figure(
        w,
        run,
        "errors_time_all",
        fig,
        f"{label}: position and orientation error of every method over time (log scale).",
    )
    with_clearance = [m for m in methods if run.has(m, "min_clearance_m")]
    if not run.manifest.get("obstacles") or not with_clearance:
        w.skip("minimum clearance over time", "the run has no obstacles")
        return
    safety = (run.manifest.get("safety") or {}).get("safety_margin_m")
    fig = figures.clearance_figure(
        {labels[m]: run.steps[m]["t"] for m in with_clearance},
        {labels[m]: run.steps[m]["min_clearance_m"] for m in with_clearance},
        safety_margin_m=safety,
        colors=colors,
    )
    minima = ", ".join(
        f"{labels[m]} {_fmt(1e3 * float(np.nanmin(run.steps[m]['min_clearance_m'])))} mm"
        for m in with_clearance
    )
    _paper_figure(
        w,
        run,
        "clearance",
        fig,
        f"{label}: minimum link-obstacle clearance of every method (coal distance between "
        f"the link capsules and the obstacle spheres; 0 = collision). Minima: {minima}.",
    )


def _run_section(w: _Writer, run: RunData, label: str) -> None:
    w.add(f"## Case `{label}`", "")
    _steps_table(w, run, label)
    w.add("### Figures", "")
    if run.mode == "track":
        _configuration_figures(w, run, label)
        _time_series_figures(w, run, label)
        _ik_han_figures(w, run, label)
    _comparison_figures(w, run, label)


def _complexity_section(w: _Writer, results: ComplexityResults) -> None:
    settings = results.manifest.get("settings", {})
    w.add(
        "## Complexity study (paper Section V-C-2, measured)",
        "",
        f"Median of the method's own time per tracking step (`StepResult.solve_time_s`) over "
        f"up to {settings.get('timed_steps', '?')} steps after "
        f"{settings.get('warmup_steps', '?')} untimed warm-up steps per point. IK-HAN on the "
        "SSRMS arm for every particles x iterations of the grid; the DOF methods on synthetic "
        "serial chains of revolute joints (axes z, y, x in turn) tracking a 2 cm circle.",
        "",
    )
    for note in results.notes:
        w.add(f"- {note}")
    if results.notes:
        w.add("")
    if results.swarm:
        rows = tuple(
            (
                Cell(r["method"]),
                number_cell(r["particles"], "int"),
                number_cell(r["iterations"], "int"),
                number_cell(r["particles"] * r["iterations"], "int"),
                number_cell(r["flops_eq59"], "sig4"),
                number_cell(1e6 * r["step_time_median_s"], "f1"),
                number_cell(1e6 * r["step_time_p25_s"], "f1"),
                number_cell(1e6 * r["step_time_p75_s"], "f1"),
                number_cell(r["n_steps"], "int"),
            )
            for r in results.swarm
        )
        w.table(
            Table(
                "complexity_swarm",
                "IK-HAN step time against swarm size and iterations",
                (
                    "method",
                    "particles",
                    "iterations",
                    "particles x iterations",
                    "eq. (59) [flop]",
                    "median [us]",
                    "p25 [us]",
                    "p75 [us]",
                    "timed steps",
                ),
                rows,
                notes=(
                    "Eq. (59) with N_H1 = N_H2 = 1, natural log, n_H = 3, "
                    "n_AA = 1 (the paper leaves N_H1, N_H2 open).",
                ),
            )
        )
        fit = results.swarm_fit()
        if fit is not None:
            p = np.array([r["particles"] for r in results.swarm])
            i = np.array([r["iterations"] for r in results.swarm])
            t_us = 1e6 * np.array([r["step_time_median_s"] for r in results.swarm])
            fig = figures.swarm_scaling_figure(
                p,
                i,
                t_us,
                slope=fit.slope,
                intercept=fit.intercept + math.log(1e6),
                flops_eq59=np.array([r["flops_eq59"] for r in results.swarm]),
                method=results.swarm[0]["method"],
            )
            w.figure(
                fig,
                "complexity_swarm",
                "IK-HAN median step time against particles x iterations (log-log, fitted "
                f"slope {fit.slope:.2f}; eq. (59) dashed, scaled) and over the grid.",
            )
    else:
        w.skip("IK-HAN swarm-size study", "IK-HAN did not run (see the notes above)")
    methods = results.dof_methods()
    if methods:
        dofs = sorted({int(r["dof"]) for r in results.dof})
        by = {(r["method"], int(r["dof"])): r for r in results.dof}
        header = ("n", "eq. (60) [flop]", "eq. (61) [flop]", *(f"{m} median [us]" for m in methods))
        rows = tuple(
            (
                number_cell(n, "int"),
                number_cell(float(flops_eq60(n)), "sig4"),
                number_cell(float(flops_eq61(n)), "sig4"),
                *(
                    number_cell(1e6 * by[(m, n)]["step_time_median_s"], "f1")
                    if (m, n) in by
                    else Cell("")
                    for m in methods
                ),
            )
            for n in dofs
        )
        w.table(
            Table(
                "complexity_dof",
                "step time against degrees of freedom, beside the flop counts of eqs. (60)-(61)",
                header,
                rows,
                notes=("Eqs. (60)-(61) with N_c = N_J = 1 and m = 6.",),
            )
        )
        fits = {m: results.dof_fit(m) for m in methods}
        dof = {m: results.dof_series(m)[0] for m in methods}
        t_us = {m: 1e6 * results.dof_series(m)[1] for m in methods}
        n_range = np.array(dofs, dtype=float)
        fig = figures.dof_scaling_figure(
            dof,
            t_us,
            {m: (f.slope, f.intercept + math.log(1e6)) for m, f in fits.items() if f},
            flop_counts={
                "eq. (61), IK-JPI [flop]": (n_range, flops_eq61(n_range)),
                "eq. (60), IK-CLO [flop]": (n_range, flops_eq60(n_range)),
            },
        )
        slopes = ", ".join(f"{m} {f.slope:.2f}" for m, f in fits.items() if f)
        w.figure(
            fig,
            "complexity_dof",
            f"Median step time against DOF on synthetic chains (log-log; fitted slopes "
            f"{slopes}) with the flop counts of eqs. (60)-(61) on the right axis "
            f"(slopes {fit_loglog(n_range, flops_eq60(n_range)).slope:.2f} and "
            f"{fit_loglog(n_range, flops_eq61(n_range)).slope:.2f} over this range).",
        )
    else:
        w.skip("DOF study", "none of its methods ran (see the notes above)")
    sentences = agreement_sentences(results)
    if sentences:
        w.add("### Does the measurement agree with the paper's O() claims?", "")
        for sentence in sentences.values():
            w.add(f"- {sentence}")
        w.add(
            "",
            "A measurement agrees when its log-log slope over the upper half of the "
            "measured range is within 0.3 of the slope of the paper's formula over the same "
            "points.",
            "",
        )


def write_report(run_dirs: Sequence[str | Path], out_dir: str | Path) -> Path:
    """Write ``report.md``, its PNG figures and its tables (CSV, LaTeX, Markdown).

    Args:
        run_dirs: Run directories (and at most one complexity results directory), in the
            order the report shows them.
        out_dir: Where to write (created).

    Returns:
        The path of ``report.md``.

    Raises:
        InvalidInputError: no directory given, or one is not a complete run directory.
    """
    if not run_dirs:
        raise InvalidInputError("write_report needs at least one run directory")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs: list[RunData] = []
    complexity: ComplexityResults | None = None
    for directory in run_dirs:
        manifest_path = Path(directory) / "manifest.json"
        mode = None
        if manifest_path.is_file():
            try:
                mode = json.loads(manifest_path.read_text(encoding="utf-8")).get("mode")
            except json.JSONDecodeError as exc:
                raise InvalidInputError(f"{manifest_path}: not valid JSON ({exc})") from None
        if mode == "complexity":
            if complexity is not None:
                raise InvalidInputError(
                    f"two complexity directories given ({complexity.path}, {directory}); "
                    "a report shows one"
                )
            complexity = load_complexity(directory)
        else:
            runs.append(load_run(directory))
    labels = _labels(runs)
    w = _Writer(out)
    w.label_of = {id(run): label for run, label in zip(runs, labels, strict=True)}
    _header(w, runs, labels, complexity)
    _table2(w, runs, labels, complexity)
    for run, label in zip(runs, labels, strict=True):
        _run_section(w, run, label)
    if complexity is not None:
        _complexity_section(w, complexity)
    if w.skipped:
        w.add("## Skipped figures", "")
        w.add(*(f"- {line}" for line in w.skipped), "")
    index = {
        "runs": [
            {"label": label, "directory": run.path.name, "experiment": run.experiment}
            for run, label in zip(runs, labels, strict=True)
        ],
        "items": w.index,
        "skipped": w.skipped,
    }
    (out / "index.json").write_text(json.dumps(index, indent=2) + "\n", encoding="utf-8")
    path = out / "report.md"
    path.write_text("\n".join(w.lines).rstrip("\n") + "\n", encoding="utf-8")
    return path
