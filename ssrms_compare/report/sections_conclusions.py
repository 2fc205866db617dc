"""Conclusions drawn from the data by written rules: the best method per case, the paper's claims.

:func:`case_conclusions_table` ranks the methods of one run on accuracy, time, clearance and
smoothness (:data:`CRITERIA`); :func:`claims_table` puts each claim of the paper the toolkit
tests beside the measured value with a verdict (:data:`CLAIMS`, one function per claim: add a
row by appending a function). The rules are in ``docs/report.md`` ("Conclusions"); every
sentence here is a template filled from the run data.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ssrms_compare.report.analysis import convergence_index
from ssrms_compare.report.document import Document, fmt, method_title
from ssrms_compare.report.tables import Cell, Table, parse_float
from ssrms_compare.rundir.read import RunData
from ssrms_compare.study.formulas import fit_loglog, flops_eq60, flops_eq61
from ssrms_compare.study.results import (
    NOISE_STANDARD_ERRORS,
    SLOPE_TOLERANCE,
    ComplexityResults,
    slope_undecided,
    swarm_exponent,
)

__all__ = [
    "CLAIMS",
    "CRITERIA",
    "EXACT_FLOOR",
    "Claim",
    "ClaimContext",
    "Criterion",
    "case_conclusions_table",
    "claims_table",
    "conclusions_section",
]

#: Errors below these are "exact to rounding": such methods tie (no method is more exact).
EXACT_FLOOR = {"pos_err_max_mm": 1e-6, "rot_err_max_deg": 1e-6}
HOLDS, FAILS, UNTESTABLE = "holds", "does not hold", "cannot be tested"


@dataclass(frozen=True)
class Criterion:
    """One way to rank the methods of a run.

    Attributes:
        name: What it ranks (``accuracy: position``).
        column: The ``summary.csv`` column.
        lower_is_better: Smaller values win (errors, times, jumps); else larger (clearance).
        unit: The printed unit.
        scale: From the column's unit to the printed one.
        style: Number format (:func:`ssrms_compare.report.tables.number_cell`).
        track_only: Only tracking runs (joint jumps between random poses mean nothing).
        needs_obstacles: Only runs with obstacles.
    """

    name: str
    column: str
    lower_is_better: bool
    unit: str
    scale: float = 1.0
    style: str = "sig4"
    track_only: bool = False
    needs_obstacles: bool = False


CRITERIA: tuple[Criterion, ...] = (
    Criterion("accuracy: max position error", "pos_err_max_mm", True, "mm"),
    Criterion("accuracy: max orientation error", "rot_err_max_deg", True, "deg"),
    Criterion("time: median per step", "step_time_median_us", True, "us", style="f1"),
    Criterion(
        "clearance: minimum", "min_clearance_m", False, "mm", 1e3, "f1", needs_obstacles=True
    ),
    Criterion(
        "smoothness: max joint jump", "max_joint_jump_rad", True, "rad", style="sig3",
        track_only=True,
    ),
)  # fmt: skip


def _margin(criterion: Criterion, best: float, second: float) -> str:
    """How much better the best is than the runner-up (a ratio, or a difference)."""
    if criterion.lower_is_better and best > 0 and second > 0:
        return f"{second / best:.3g}x smaller"
    if criterion.lower_is_better:
        return f"{fmt(second - best, criterion.style)} {criterion.unit} smaller"
    return f"{fmt(best - second, criterion.style)} {criterion.unit} larger"


def case_conclusions_table(run: RunData, label: str) -> Table | None:
    """``<label>_conclusions``: per criterion the best method, the runner-up and the margin.

    Rules: candidates are the methods of ``summary.csv`` with a finite value; errors below
    :data:`EXACT_FLOOR` tie as "exact to rounding"; otherwise the best value wins and values
    equal at the printed precision tie. Returns ``None`` when no criterion has two candidates.
    """
    rows: list[tuple[Cell, ...]] = []
    for criterion in CRITERIA:
        if criterion.track_only and run.mode != "track":
            continue
        if criterion.needs_obstacles and not run.manifest.get("obstacles"):
            continue
        values = {
            method_title(run, row["method"]): parse_float(row.get(criterion.column))
            * criterion.scale
            for row in run.summary
        }
        values = {m: v for m, v in values.items() if math.isfinite(v)}
        if len(values) < 2:
            continue
        order = sorted(values, key=lambda m: values[m], reverse=not criterion.lower_is_better)
        floor = EXACT_FLOOR.get(criterion.column)
        shown = [fmt(values[m], criterion.style) for m in order]
        if floor is not None and values[order[0]] < floor:
            exact = [m for m in order if values[m] < floor]
            rest = [m for m in order if values[m] >= floor]
            best = ", ".join(exact)
            verdict = (
                f"{len(exact)} exact to rounding (< {floor:g} {criterion.unit})"
                if len(exact) > 1
                else "exact to rounding"
            )
            if rest:
                verdict += f"; next {rest[0]} at {fmt(values[rest[0]], criterion.style)}"
        else:
            tied = [m for m, text in zip(order, shown, strict=True) if text == shown[0]]
            best = ", ".join(tied)
            if len(tied) == len(order):
                verdict = "all tie at the printed precision"
            elif len(tied) > 1:
                after = order[len(tied)]
                verdict = (
                    f"tie at the printed precision; next {after} at "
                    f"{fmt(values[after], criterion.style)}"
                )
            else:
                second = order[1]
                verdict = (
                    f"{_margin(criterion, values[order[0]], values[second])} than "
                    f"{second} ({fmt(values[second], criterion.style)})"
                )
        rows.append(
            (
                Cell(criterion.name),
                Cell(best),
                Cell(f"{shown[0]} {criterion.unit}"),
                Cell(verdict),
                Cell(f"{order[-1]} ({shown[-1]})"),
            )
        )
    if not rows:
        return None
    return Table(
        name=f"{label}_conclusions",
        title=f"{label}: the best method per criterion, and by how much (summary.csv)",
        header=("criterion", "best", "value", "margin over the next", "worst"),
        rows=tuple(rows),
        notes=(
            "Rules (docs/report.md, Conclusions): lower is better for errors, times and joint "
            "jumps, higher for clearance; errors below 1e-6 mm / 1e-6 deg are exact to "
            "rounding and tie; values equal at the printed precision tie; the margin is the "
            "runner-up's value over the best's (a difference when one is <= 0).",
        ),
    )


# ---------------------------------------------------------------------- the paper's claims
@dataclass(frozen=True)
class ClaimContext:
    """What the claims are judged on: the report's runs (by experiment) and studies."""

    runs: Mapping[str, RunData]
    complexity: ComplexityResults | None = None

    def run(self, experiment: str) -> RunData | None:
        """The first run of an experiment, if the report has one."""
        return self.runs.get(experiment)


@dataclass(frozen=True)
class Claim:
    """One row of the claims table.

    Attributes:
        where: The paper's section or figure.
        words: The paper's words (quoted, shortened with "...").
        measured: The measured value, with the case and method.
        verdict: :data:`HOLDS`, :data:`FAILS` or :data:`UNTESTABLE`.
        why: The rule applied, or why the claim cannot be tested.
    """

    where: str
    words: str
    measured: str
    verdict: str
    why: str


def _summary_value(run: RunData, method: str, column: str) -> float:
    row = next((r for r in run.summary if r["method"] == method), None)
    return parse_float(row.get(column)) if row else math.nan


def _missing(where: str, words: str, what: str) -> Claim:
    return Claim(where, words, "–", UNTESTABLE, what)


def _bound_claim(
    ctx: ClaimContext, experiment: str, where: str, words: str, column: str, paper: float,
    unit: str, half: bool = False,
) -> Claim:  # fmt: skip
    """A printed maximum error of IK-HAN: holds when the measured maximum is at most it."""
    run = ctx.run(experiment)
    if run is None or "ik-han" not in run.methods:
        return _missing(where, words, f"no {experiment} run with ik-han in this report")
    value = _summary_value(run, "ik-han", column) * (0.5 if half else 1.0)
    if not math.isfinite(value):
        return _missing(where, words, f"ik-han recorded no {column}")
    floor = EXACT_FLOOR.get(column, 0.0)
    ok = value <= max(paper, floor)
    what = "half the full angle (eq. 54 as printed)" if half else "maximum over the run"
    ratio = f"{value / paper:.3g} x the paper's" if paper > 0 else ""
    return Claim(
        where,
        words,
        f"{fmt(value)} {unit} ({experiment}, ik-han, {what}; {ratio})",
        HOLDS if ok else FAILS,
        f"holds when the measured maximum is <= the printed {paper:g} {unit} (an error bound; "
        f"both below {floor:g} {unit} count as equal)",
    )


def claim_free_motion_position(ctx: ClaimContext) -> Claim:
    return _bound_claim(
        ctx, "free_motion", "V-A, Fig. 16", "|Δe_p|_max = 0.257 mm", "pos_err_max_mm",
        0.257, "mm",
    )  # fmt: skip


def claim_free_motion_orientation(ctx: ClaimContext) -> Claim:
    return _bound_claim(
        ctx, "free_motion", "V-A, Fig. 16", "Δe_η_max = 1.19 × 10^-12 °", "rot_err_max_deg",
        1.19e-12, "deg", half=True,
    )  # fmt: skip


def claim_dynamic_position(ctx: ClaimContext) -> Claim:
    return _bound_claim(
        ctx, "dynamic_obstacles", "V-B, Fig. 19, Table 2", "|Δe_p|_max = 0.731mm",
        "pos_err_max_mm", 0.731, "mm",
    )  # fmt: skip


def claim_dynamic_orientation(ctx: ClaimContext) -> Claim:
    return _bound_claim(
        ctx, "dynamic_obstacles", "V-B, Fig. 19, Table 2", "Δe_η^max = 0.059°",
        "rot_err_max_deg", 0.059, "deg", half=True,
    )  # fmt: skip


def _c12(run: RunData, method: str, mask_flag: str | None = None) -> dict[str, np.ndarray]:
    """C at generation 12 per step (every step, or split by an X2 flag into fm / oa)."""
    ci = convergence_index(run.traces[method])
    defined = np.all(np.isfinite(ci.index), axis=1)
    if ci.index.shape[1] <= 12:
        return {}
    groups = {"every step": ci.index[defined]}
    if mask_flag and run.has(method, f"extra_{mask_flag}"):
        steps = run.steps[method]
        by_step = dict(zip(steps["step"].astype(int), steps[f"extra_{mask_flag}"], strict=True))
        active = np.array([by_step.get(int(s), np.nan) == 1 for s in ci.steps])
        groups = {"c_fm": ci.index[defined & ~active], "c_oa": ci.index[defined & active]}
    return groups


def claim_convergence_12(ctx: ClaimContext) -> Claim:
    where, words = "V-A, Fig. 15", "the convergence index after the 12th generation is within 0.2%"
    run = ctx.run("free_motion")
    if run is None or "ik-han" not in run.traces:
        return _missing(where, words, "no free_motion run with an ik-han trace")
    groups = _c12(run, "ik-han")
    if not groups or not groups["every step"].size:
        n = int(np.max(run.traces["ik-han"]["generation"])) + 1
        return _missing(
            where, words, f"free_motion's ik-han ran {n} generations (0..{n - 1}); the claim "
            "needs generation 12",
        )  # fmt: skip
    c12 = groups["every step"][:, 12]
    p95 = float(np.percentile(c12, 95))
    return Claim(
        where,
        words,
        f"95th percentile of c_12 = {fmt(100 * p95)} %, median {fmt(100 * float(np.median(c12)))}"
        f" %, {fmt(float(np.mean(c12 <= 0.002)), 'pct')} of {c12.size} steps within 0.2 % "
        "(free_motion, ik-han)",
        HOLDS if p95 <= 0.002 else FAILS,
        "holds when the 95th percentile over the steps of c at generation 12 is <= 0.2 % "
        "(the upper edge of the figure's 5-95 % band)",
    )


def claim_oa_slower(ctx: ClaimContext) -> Claim:
    where = "V-B, Fig. 18b"
    words = "c_oa converges slower than the convergence index of the free motion c_fm"
    run = ctx.run("dynamic_obstacles")
    if run is None or "ik-han" not in run.traces:
        return _missing(where, words, "no dynamic_obstacles run with an ik-han trace")
    flag = next((f for f in ("x2_binding", "x2_active") if run.has("ik-han", f"extra_{f}")), None)
    groups = _c12(run, "ik-han", flag)
    if flag is None or not groups.get("c_oa", np.empty(0)).size or not groups["c_fm"].size:
        return _missing(where, words, "no step with X2 shaping the solution, or none without")
    # slower = a larger area under the median curve (mean over the generations of the median)
    area = {k: float(np.mean(np.median(v, axis=0))) for k, v in groups.items()}
    return Claim(
        where,
        words,
        f"mean over the generations of the median c: c_oa {fmt(area['c_oa'])}, c_fm "
        f"{fmt(area['c_fm'])} ({groups['c_oa'].shape[0]} / {groups['c_fm'].shape[0]} steps "
        f"split by {flag}; dynamic_obstacles, ik-han)",
        HOLDS if area["c_oa"] > area["c_fm"] else FAILS,
        "holds when c_oa's median curve has the larger mean over the generations",
    )


def claim_x2_count(ctx: ClaimContext) -> Claim:
    where = "V-B, Fig. 18a"
    words = "182 optimal solutions [of 2000] obtained by executing the avoidance obstacle task"
    run = ctx.run("dynamic_obstacles")
    if run is None or not run.has("ik-han", "extra_x2_active"):
        return _missing(where, words, "no dynamic_obstacles run with ik-han's x2_active")
    active = run.steps["ik-han"]["extra_x2_active"]
    share, paper = float(np.nanmean(active)), 182 / 2000
    ok = paper / 2 <= share <= 2 * paper
    return Claim(
        where,
        words,
        f"x2_active in {int(np.nansum(active))} of {active.size} steps = "
        f"{fmt(share, 'pct')} (paper 9.1 %; dynamic_obstacles, ik-han)",
        HOLDS if ok else FAILS,
        "holds when the measured share of steps is within a factor 2 of the paper's 9.1 % "
        "(the counts differ with the step size)",
    )


def claim_avoids_obstacles(ctx: ClaimContext) -> Claim:
    where = "V-B"
    words = "the manipulator tracks the trajectory and avoids obstacles simultaneously"
    run = ctx.run("dynamic_obstacles")
    if run is None or "ik-han" not in run.methods:
        return _missing(where, words, "no dynamic_obstacles run with ik-han")
    collisions = _summary_value(run, "ik-han", "collisions")
    clearance = _summary_value(run, "ik-han", "min_clearance_m")
    if not math.isfinite(collisions):
        return _missing(where, words, "ik-han recorded no collisions count")
    return Claim(
        where,
        words,
        f"{int(collisions)} steps in collision, minimum clearance {fmt(1e3 * clearance)} mm "
        "(dynamic_obstacles, ik-han)",
        HOLDS if collisions == 0 else FAILS,
        "holds when no step has a link capsule within the collision distance of an obstacle",
    )


def claim_efficiency_ms(ctx: ClaimContext) -> Claim:
    where, words = "Table 2", "IK-HAN efficiency 2.917 ms"
    run = ctx.run("dynamic_obstacles")
    measured = "–"
    if run is not None and "ik-han" in run.steps:
        times = run.steps["ik-han"].get("step_time_s")
        if times is not None and times.size:
            cpu = (run.manifest.get("machine") or {}).get("cpu", "?")
            measured = f"mean {fmt(1e3 * float(np.nanmean(times)))} ms on {cpu}"
    return Claim(
        where,
        words,
        measured,
        UNTESTABLE,
        "an absolute time of another machine and language (Intel i5-6300HQ, VS2010); the "
        "ranking below is tested instead",
    )


def claim_hybrid_best(ctx: ClaimContext) -> Claim:
    where = "V-C-1, Table 2"
    words = (
        "the accuracy is opposite to the efficiency and it is difficult to improve them "
        "simultaneously except adopting a hybrid ... method"
    )
    run = ctx.run("dynamic_obstacles")
    others = ("jpi", "ik-clo", "rbf-nn")
    if run is None or "ik-han" not in run.methods:
        return _missing(where, words, "no dynamic_obstacles run with ik-han")
    present = [m for m in others if m in run.methods]
    if not present:
        return _missing(where, words, "none of jpi, ik-clo, rbf-nn ran")

    def mean_ms(method: str) -> float:
        times = run.steps.get(method, {}).get("step_time_s")
        return 1e3 * float(np.nanmean(times)) if times is not None and times.size else math.nan

    pos = {m: _summary_value(run, m, "pos_err_max_mm") for m in ("ik-han", *present)}
    t = {m: mean_ms(m) for m in ("ik-han", *present)}
    beaten = [m for m in present if pos["ik-han"] <= pos[m] and t["ik-han"] <= t[m]]
    parts = ", ".join(f"{m} {fmt(pos[m])} mm / {fmt(t[m])} ms" for m in ("ik-han", *present))
    return Claim(
        where,
        words,
        f"max position error / mean time per step: {parts} (dynamic_obstacles)",
        HOLDS if len(beaten) == len(present) else FAILS,
        "holds when ik-han is both at least as accurate and at least as fast as each of "
        f"{', '.join(present)} on the same run"
        + ("" if len(beaten) == len(present) else f" (it beats {len(beaten)} of them on both)"),
    )


def _slope_claim(ctx: ClaimContext, method: str) -> Claim:
    where = "V-C-2, Table 2"
    if method == "ik-han":
        words = "approximate linear for IK-HAN (o(n_H))"
    else:
        claim = {"jpi": "o(n^3)", "ik-clo": "o(n^2)"}[method]
        words = f"the computational requirement increases rapidly for IK-CLO and IK-JPI ({claim})"
    results = ctx.complexity
    if results is None:
        return _missing(where, words, "no complexity study in this report")
    if method == "ik-han":
        fit = results.swarm_fit()
        if fit is None:
            return _missing(where, words, "the swarm grid has fewer than two points")
        work = np.array([r["particles"] * r["iterations"] for r in results.swarm])
        predicted = fit_loglog(work, np.array([r["flops_eq59"] for r in results.swarm]))
        axis = "particles x iterations"
    else:
        fit = results.dof_fit(method)
        if fit is None:
            return _missing(where, words, f"{method} was not measured against DOF")
        n, _ = results.dof_series(method)
        predicted = fit_loglog(n, (flops_eq61 if method == "jpi" else flops_eq60)(n))
        axis = f"n = {int(n.min())}..{int(n.max())}"
    rule = (
        f"holds when the log-log slope over the upper half is within {SLOPE_TOLERANCE:g} of "
        "the paper's formula's over the same points (eqs. 59-61), undecided when the slope is "
        f"within {NOISE_STANDARD_ERRORS:g} of its standard errors of that edge"
    )
    measured = (
        f"{method}: slope {fit.slope_upper:.2f} (standard error {fit.slope_upper_se:.2f}) "
        f"against {axis} (upper half), formula {predicted.slope_upper:.2f}"
    )
    overhead = swarm_exponent(results) if method == "ik-han" else None
    if overhead is not None:  # the swarm's part apart from the per-step overhead
        ok = abs(overhead.k - predicted.slope_upper) <= SLOPE_TOLERANCE
        return Claim(
            where,
            words,
            f"{measured}; t = a + b x^k: a = {1e6 * overhead.a:.3g} us, k = {overhead.k:.2f}",
            HOLDS if ok else FAILS,
            f"holds when the exponent k of the swarm's part (t = a + b x^k, the per-step "
            f"overhead a apart) is within {SLOPE_TOLERANCE:g} of the formula's upper-half slope "
            "(eq. 59); without such a fit, the slope rule of the DOF rows",
        )
    ok = abs(fit.slope_upper - predicted.slope_upper) <= SLOPE_TOLERANCE
    undecided = slope_undecided(fit, predicted.slope_upper)
    return Claim(
        where,
        words,
        measured,
        UNTESTABLE if undecided else HOLDS if ok else FAILS,
        rule + (": this one is (timing noise would decide it)" if undecided else ""),
    )


#: The claims, in the order of the table; each is a function of the context. To add a row,
#: append a function returning a :class:`Claim` (e.g. Fig. 21's correlations per phase).
CLAIMS: list[Callable[[ClaimContext], Claim]] = [
    claim_free_motion_position,
    claim_free_motion_orientation,
    claim_convergence_12,
    claim_dynamic_position,
    claim_dynamic_orientation,
    claim_x2_count,
    claim_oa_slower,
    claim_avoids_obstacles,
    claim_efficiency_ms,
    claim_hybrid_best,
    lambda ctx: _slope_claim(ctx, "ik-han"),
    lambda ctx: _slope_claim(ctx, "jpi"),
    lambda ctx: _slope_claim(ctx, "ik-clo"),
]


def claims_table(ctx: ClaimContext) -> Table:
    """``paper_claims``: each claim of the paper tested here, measured value and verdict."""
    claims = [claim(ctx) for claim in CLAIMS]
    return Table(
        name="paper_claims",
        title="The paper's claims the toolkit tests: the paper's words, the measured value, "
        "the verdict",
        header=("where", "the paper's words", "measured", "verdict", "rule / why"),
        rows=tuple(
            (Cell(c.where), Cell(c.words), Cell(c.measured), Cell(c.verdict), Cell(c.why))
            for c in claims
        ),
        notes=(
            f"{sum(c.verdict == HOLDS for c in claims)} hold, "
            f"{sum(c.verdict == FAILS for c in claims)} do not hold, "
            f"{sum(c.verdict == UNTESTABLE for c in claims)} cannot be tested with these "
            "inputs. Every verdict is computed from the data by the rule beside it "
            "(docs/report.md, Conclusions).",
        ),
    )


def conclusions_section(
    w: Document,
    runs: Sequence[RunData],
    labels: Sequence[str],
    complexity: ComplexityResults | None,
) -> None:
    """``## Conclusions``: the claims table, then per case the best method per criterion."""
    w.add("## Conclusions", "")
    by_experiment: dict[str, RunData] = {}
    for run in runs:
        by_experiment.setdefault(run.experiment, run)
    w.table(claims_table(ClaimContext(by_experiment, complexity)))
    for run, label in zip(runs, labels, strict=True):
        table = case_conclusions_table(run, label)
        if table is not None:
            w.table(table)
