"""The report section "Where the paper's results come from", from sweep directories.

Each table is built from the run directories of the sweeps given to the report (their steps
files), so every number is measured; the verdict sentences are derived from the tables:

* ``ik-han-printed`` runs (any sweep whose methods include it): the position and orientation
  errors per phase beside the paper's (Figs. 16, 19);
* the ``hold_swarms`` sweep: joint steps per phase for the swarms and the hold rule (Figs.
  14c-d);
* the ``fig21_seeds`` sweep (or ``seeds``): the correlations of Fig. 21 per window and seed;
* the ``avoidance`` sweep: the X2 counts per reading beside the paper's 182 steps (Fig. 18a).

The phase boundary t_s is the end of the first trajectory segment of each run's config.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.report.analysis import (
    PHASES,
    error_stats,
    fig21_sentence,
    joint_step_stats,
    phase_correlations,
)
from ssrms_compare.report.document import Document
from ssrms_compare.report.sweep_tables import SweepData
from ssrms_compare.report.tables import Cell, Table, number_cell
from ssrms_compare.rundir.read import RunData, load_run

__all__ = ["PAPER_ERRORS", "fig21_phase_text", "paper_section", "readings_note"]

#: The paper's printed errors (Section V-A, Fig. 16; Section V-B, Fig. 19): max |e_p| [mm],
#: its components [mm] and the orientation error [deg].
PAPER_ERRORS: dict[str, dict[str, float]] = {
    "free_motion": {
        "max_mm": 0.257, "x_mm": 0.257, "y_mm": 2e-12, "z_mm": 0.006, "rot_deg": 1.19e-12,
    },
    "dynamic_obstacles": {
        "max_mm": 0.731, "x_mm": 0.691, "y_mm": 0.109, "z_mm": 0.343, "rot_deg": 0.059,
    },
}  # fmt: skip
#: The paper's count of X2 steps (Section V-B, Fig. 18a), of 2,000.
PAPER_X2_STEPS = 182


def readings_note(runs: Sequence[RunData]) -> str:
    """One sentence: the readings of the paper behind the SSRMS runs, from their manifests.

    The frame and c8 of the robot, the obstacle radius and IK-HAN's swarm and X2 model per
    case (docs/model.md, docs/ik_han.md).
    """
    from ssrms_compare.experiment.plan import load_robot

    parts = []
    robots = sorted({r.robot for r in runs if r.robot.startswith("ssrms")})
    for name in robots:
        robot = load_robot(name)
        c8 = robot.ssrms.c(8) if robot.ssrms is not None else math.nan
        frame = "the paper frame" if name == "ssrms" else "Table 1 as printed"
        parts.append(f"robot {name} ({frame}, c8 = {c8:.4g} m; the paper prints 0.6245)")
    for run in runs:
        if not run.robot.startswith("ssrms") or "ik-han" not in run.methods:
            continue
        opts = _options(run, "ik-han")
        obstacles = run.manifest.get("obstacles") or []
        radii = sorted({float(ob.get("radius_m", 0.0)) for ob in obstacles})
        text = f"{run.experiment}: ik-han swarm {_swarm(opts)}"
        if radii:
            text += (
                f", obstacle radius {', '.join(f'{r:g}' for r in radii)} m (never printed), "
                f"X2 model {opts.get('obstacle_model', 'exact')}"
            )
        parts.append(text)
    if not parts:
        return ""
    return (
        "Readings of the paper behind these numbers (docs/model.md, docs/ik_han.md): "
        + "; ".join(parts)
        + "."
    )


def fig21_phase_text(run: RunData, steps: dict[str, np.ndarray]) -> str:
    """The caption's tail of Fig. 21: r per window of one run and the sign verdict per window."""
    t_s = _t_s(run)
    if not math.isfinite(t_s):
        return "."
    r = phase_correlations(
        steps["t"], steps["manipulability"], steps["extra_X3"], steps["extra_X4"], t_s
    )
    parts = []
    for phase in PHASES[1:]:
        r3, r4 = r[phase]
        signs = "the paper's signs" if r3 > 0.0 and r4 < 0.0 else "not the paper's signs"
        parts.append(f"{phase} X3 {r3:.2f}, X4 {r4:.2f} ({signs})")
    return (
        f". By window (t_s = {t_s:g} s; seed {run.manifest.get('seed')}; the spread over seeds "
        "is in 'Where the paper's results come from'): " + "; ".join(parts) + "."
    )


def _base(experiment: str) -> str:
    return experiment.split("/")[-1].removeprefix("quick_")


def _runs(sweep: SweepData, method: str) -> list[tuple[dict[str, str], RunData]]:
    """(sweep row, run) of every done run of ``method`` in the sweep."""
    out = []
    for row in sweep.rows:
        if row.get("method") != method or row.get("status") != "done":
            continue
        path = Path(sweep.path) / "points" / row["run"]
        if path.is_dir():
            out.append((row, load_run(path)))
    return out


def _t_s(run: RunData) -> float:
    segments = ((run.manifest.get("config") or {}).get("trajectory") or {}).get("segments")
    return float(segments[0]["end_s"]) if segments else math.nan


def _options(run: RunData, method: str) -> dict[str, Any]:
    return dict((run.manifest.get("method_options") or {}).get(method) or {})


def _swarm(options: dict[str, Any]) -> str:
    return f"{options.get('particles', '?')} x {int(options.get('iterations', 0)) + 1}"


def _cell(value: float, style: str = "sig3") -> Cell:
    return number_cell(value, style)


def _errors_subsection(
    w: Document, sweeps: Sequence[SweepData], case_runs: Sequence[RunData]
) -> None:
    rows = []
    method = "ik-han-printed"
    printed_runs = [run for run in case_runs if method in run.methods]
    printed_runs += [run for sweep in sweeps for _, run in _runs(sweep, method)]
    for run in printed_runs:
        steps = run.steps.get(method)
        if not steps:
            continue
        opts = _options(run, method)
        err = np.stack([steps[f"pos_err_{k}_m"] for k in "xyz"], axis=1)
        stats = error_stats(steps["t"], err, steps["rot_err_rad"], _t_s(run))
        for phase, s in stats.items():
            rows.append(
                (
                    Cell(_base(run.experiment)),
                    Cell(str(opts.get("eo", "circle"))),
                    Cell(_swarm(opts)),
                    Cell(str(run.manifest.get("seed"))),
                    Cell(phase),
                    _cell(s["max_mm"]),
                    _cell(s["x_mm"]),
                    _cell(s["y_mm"]),
                    _cell(s["z_mm"]),
                    _cell(s["mean_mm"]),
                    _cell(s["rot_deg"]),
                )
            )
    if not rows:
        return
    for case, paper in PAPER_ERRORS.items():
        rows.append(
            (
                Cell(case), Cell("paper"), Cell(""), Cell(""), Cell("whole"),
                _cell(paper["max_mm"]), _cell(paper["x_mm"]), _cell(paper["y_mm"]),
                _cell(paper["z_mm"]), Cell(""), _cell(paper["rot_deg"]),
            )
        )  # fmt: skip
    w.add("### The paper's errors (Figs. 16, 19) against ik-han-printed", "")
    w.table(
        Table(
            name="paper_errors_printed",
            title="ik-han-printed: position and orientation errors per phase (paper rows last)",
            header=(
                "case",
                "eo reading",
                "swarm",
                "seed",
                "phase",
                "max |e_p| [mm]",
                "max |e_x| [mm]",
                "max |e_y| [mm]",
                "max |e_z| [mm]",
                "mean |e_p| [mm]",
                "max rot. [deg]",
            ),
            rows=tuple(rows),
            notes=(
                "eo = circle: eq. (38)'s e_o put on the target's circle (the closed form is then "
                "exact); stale: on the previous waypoint's circle (eq. 31 violated by the "
                "waypoint's motion); printed: eq. (38) as is. Phases split at t_s, the end of "
                "the approach (35 s free motion and static, 24.9 s dynamic).",
                "Components in the world (the paper's frame); rotation = full rotation angle (the "
                "paper's eq. 54 as printed is half of it).",
            ),
        )
    )


def _moves_worse_than_staying(
    steps: dict[str, np.ndarray], options: dict[str, Any], after: np.ndarray
) -> float:
    """Hold steps that moved the arm with a fitness >= staying put (NaN without the columns)."""
    if "extra_fitness" not in steps or "extra_X3" not in steps:
        return math.nan
    weights = options.get("weights") or (0.09, 0.89, 0.01, 0.009)
    tasks = options.get("tasks") or ("X1", "X3", "X4")
    stay = np.zeros(len(steps["t"]) - 1)
    for k, name in ((2, "X3"), (3, "X4"), (1, "X2")):
        if name in tasks and f"extra_{name}" in steps:
            stay = stay + weights[k] * steps[f"extra_{name}"][:-1]
    q = np.stack([steps[f"q{i}"] for i in range(1, 8)], axis=1)
    moved = np.abs(np.diff(q, axis=0)).max(axis=1) > 1e-9
    worse = moved & after & (steps["extra_fitness"][1:] >= stay - 1e-15)
    return float(worse.sum())


def _hold_subsection(w: Document, sweeps: Sequence[SweepData]) -> None:
    hold = [s for s in sweeps if s.name == "hold_swarms"]
    if not hold:
        return
    rows = []
    for _row, run in _runs(hold[0], "ik-han"):
        steps = run.steps.get("ik-han")
        if not steps:
            continue
        opts = _options(run, "ik-han")
        q = np.stack([steps[f"q{i}"] for i in range(1, 8)], axis=1)
        eo = np.stack([steps[f"eo_{k}"] for k in "xyz"], axis=1)
        t = steps["t"]
        stats = joint_step_stats(t, q, _t_s(run))
        deo = np.linalg.norm(np.diff(eo, axis=0), axis=1)
        after = t[1:] > _t_s(run) + 1e-9
        held = steps.get("extra_held")
        worse = _moves_worse_than_staying(steps, opts, after)
        rows.append(
            (
                Cell(_swarm(opts)),
                Cell(str(opts.get("hold_still", True)).lower()),
                Cell(str(run.manifest.get("seed"))),
                _cell(stats["approach"]["max_rad"]),
                _cell(stats["approach"]["above"], "int"),
                _cell(stats["after t_s"]["max_rad"]),
                _cell(stats["after t_s"]["above"], "int"),
                _cell(stats["after t_s"]["moving"], "int"),
                _cell(stats["after t_s"]["travel_rad"]),
                _cell(float(deo[after].sum()) if after.any() else math.nan),
                _cell(worse, "int"),
                _cell(float(np.nansum(held)) if held is not None else math.nan, "int"),
            )
        )
    if not rows:
        return
    w.add("### The free-motion swarm and the hold rule (Figs. 14c-d, 15)", "")
    w.table(
        Table(
            name="paper_hold_swarms",
            title="ik-han on free_motion: joint steps per phase by swarm and hold rule",
            header=(
                "swarm",
                "hold_still",
                "seed",
                "approach max step [rad]",
                "approach > 0.05 rad",
                "hold max step [rad]",
                "hold > 0.05 rad",
                "hold steps moving",
                "hold travel [rad]",
                "hold EO travel [-]",
                "hold moves not better than staying",
                "steps held",
            ),
            rows=tuple(rows),
            notes=(
                "Hold = t > t_s = 35 s (the target holds still). A step moves a joint by its "
                "largest |dq|; travel = sum of |dq| over joints and steps; EO travel = sum of "
                "|e_o(k) - e_o(k-1)|; a move is not better than staying when its fitness (41) "
                "is >= that of staying put (X1 = 0 and the previous step's X3, X4: the target "
                "is the same); steps held = steps where the hold rule kept q_prev.",
            ),
        )
    )


def _fig21_subsection(w: Document, sweeps: Sequence[SweepData]) -> None:
    chosen = [s for s in sweeps if s.name == "fig21_seeds"] or [
        s for s in sweeps if s.name == "seeds"
    ]
    if not chosen:
        return
    per_case: dict[str, dict[str, list[tuple[float, float]]]] = {}
    for _, run in _runs(chosen[0], "ik-han"):
        steps = run.steps.get("ik-han")
        if not steps or "extra_X3" not in steps:
            continue
        r = phase_correlations(
            steps["t"], steps["manipulability"], steps["extra_X3"], steps["extra_X4"], _t_s(run)
        )
        windows = per_case.setdefault(_base(run.experiment), {p: [] for p in PHASES})
        for phase in PHASES:
            windows[phase].append(r[phase])
    if not per_case:
        return
    rows = []
    for case, phases in per_case.items():
        for phase in PHASES:
            pairs = np.array(phases[phase], dtype=float).reshape(-1, 2)
            rows.append(
                (
                    Cell(case), Cell(phase), _cell(len(pairs), "int"),
                    _cell(float(np.nanmean(pairs[:, 0])), "f2"),
                    _cell(float(np.nanmin(pairs[:, 0])), "f2"),
                    _cell(float(np.nanmax(pairs[:, 0])), "f2"),
                    _cell(float(np.nanmean(pairs[:, 1])), "f2"),
                    _cell(float(np.nanmin(pairs[:, 1])), "f2"),
                    _cell(float(np.nanmax(pairs[:, 1])), "f2"),
                )
            )  # fmt: skip
    w.add("### Fig. 21 by phase", "")
    w.table(
        Table(
            name="paper_fig21_phases",
            title="ik-han: Pearson r of manipulability with X3 and X4 per window, over seeds",
            header=(
                "case",
                "window",
                "seeds",
                "r(m, X3) mean",
                "min",
                "max",
                "r(m, X4) mean",
                "min",
                "max",
            ),
            rows=tuple(rows),
            notes=(
                "The paper: positive with X3, negative with X4. Windows: the whole run, the "
                "approach (t <= t_s), after t_s (hold or circle), and the step-to-step changes "
                "(differences over the whole run). After t_s of the free-motion and static "
                "cases the arm barely moves (the hold rule keeps it): r over a few tiny moves "
                "along one direction is +-1 by linearity and says little.",
            ),
        )
    )
    for case_name, by_phase in per_case.items():
        w.add(f"- {fig21_sentence(case_name, by_phase)}")
    w.add("")


def _projection_inside(run: RunData, steps: dict[str, np.ndarray]) -> np.ndarray:
    """Per step: eq. (43)'s projection ``[p34' - p4'5'] . p_b`` of an obstacle below d_s.

    ``p34' = c3 x3`` and ``p4'5' = c5 x4`` (x axes of D-H frames 3, 4, from the joint angles).
    """
    from ssrms_compare.experiment.plan import load_robot

    robot = load_robot(run.robot)
    centres = np.array([ob["center_m"] for ob in run.manifest.get("obstacles") or []])
    safety = run.manifest.get("safety") or {}
    d_s = float(safety.get("collision_distance_m", 0.0)) + float(safety.get("safety_margin_m", 0))
    if robot.ssrms is None or centres.size == 0:
        return np.zeros(len(steps["t"]), dtype=bool)
    c3, c5 = robot.ssrms.c(3), robot.ssrms.c(5)
    q = np.stack([steps[f"q{i}"] for i in range(1, 8)], axis=1)
    inside = np.zeros(len(q), dtype=bool)
    for k, qk in enumerate(q):
        frames = robot.joint_frames(qk)
        u = c3 * frames[2].rotation[:, 0] - c5 * frames[3].rotation[:, 0]
        inside[k] = bool(np.any(centres @ (u / np.linalg.norm(u)) < d_s))
    return inside


def _avoidance_subsection(w: Document, sweeps: Sequence[SweepData]) -> None:
    chosen = [s for s in sweeps if s.name == "avoidance"]
    if not chosen:
        return
    rows = []
    for row, run in _runs(chosen[0], "ik-han"):
        steps = run.steps.get("ik-han")
        if not steps:
            continue
        opts = _options(run, "ik-han")
        t = steps["t"]
        clearance = steps.get("min_clearance_m")
        on = t > float(opts.get("x2_start_s", 0.0)) - 1e-9  # X2 is a task from t_s0 on
        columns: dict[str, np.ndarray] = {
            key: np.nan_to_num(steps[key]) != 0.0
            for key in ("extra_x2_active", "extra_x2_binding")
            if key in steps
        }
        columns["extra_x2_projection_inside"] = _projection_inside(run, steps)
        counts = {}
        for key, flags in columns.items():
            flags = flags & on
            last = float(t[flags].max()) if flags.any() else math.nan
            counts[key] = (float(flags.sum()), last)
        obstacles = run.manifest.get("obstacles") or []
        radius = obstacles[0].get("radius_m", math.nan) if obstacles else math.nan
        for key, (count, last) in counts.items():
            rows.append(
                (
                    Cell(str(row.get("label") or "")),
                    Cell(str(opts.get("obstacle_model", "exact"))),
                    _cell(radius, "f2"),
                    _cell(float(opts.get("x2_start_s", 0.0)), "f1"),
                    Cell(key.removeprefix("extra_")),
                    _cell(count, "int"),
                    _cell(last, "f1"),
                    _cell(float(np.nanmin(clearance)) if clearance is not None else math.nan),
                    _cell(count - PAPER_X2_STEPS, "int"),
                )
            )
    if not rows:
        return
    w.add("### The avoidance count (Fig. 18a: 182 of 2,000 steps)", "")
    w.table(
        Table(
            name="paper_avoidance_count",
            title="ik-han, dynamic case: X2 step counts per reading against the paper's 182",
            header=(
                "reading",
                "obstacle model",
                "radius [m]",
                "t_s0 [s]",
                "count",
                "steps",
                "last [s]",
                "min clearance [m]",
                "minus 182",
            ),
            rows=tuple(rows),
            notes=(
                "x2_active: the arm keeping its elbow orientation, or the solution, inside d_s; "
                "x2_binding: the X2-free solution of the same step inside d_s; "
                "x2_projection_inside: eq. (43)'s projection of an obstacle centre below d_s at "
                "the solution (the paper's d_i, not a distance). Steps before t_s0 (X2 off) are "
                "not counted. Obstacles not moved.",
            ),
        )
    )


def paper_section(w: Document, sweeps: Sequence[SweepData], runs: Sequence[RunData] = ()) -> None:
    """Write the section when any of its sweeps (or a run of ik-han-printed) is given."""
    names = {s.name for s in sweeps}
    has_printed = any("ik-han-printed" in {r.get("method") for r in s.rows} for s in sweeps)
    has_printed |= any("ik-han-printed" in run.methods for run in runs)
    if not (has_printed or names & {"hold_swarms", "fig21_seeds", "avoidance", "seeds"}):
        return
    w.add("## Where the paper's results come from", "")
    _errors_subsection(w, sweeps, runs)
    _hold_subsection(w, sweeps)
    _fig21_subsection(w, sweeps)
    _avoidance_subsection(w, sweeps)
