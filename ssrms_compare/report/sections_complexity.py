"""The complexity section of the report: the study's tables, figures and verdicts."""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.report import figures
from ssrms_compare.report.document import (
    Document,
)
from ssrms_compare.report.figures.complexity import SPLIT_LABELS
from ssrms_compare.report.table2 import equal_effort_sentence
from ssrms_compare.report.tables import (
    Cell,
    Table,
    number_cell,
)
from ssrms_compare.study.formulas import fit_loglog, flops_eq60, flops_eq61
from ssrms_compare.study.opcount import step_flops
from ssrms_compare.study.results import ComplexityResults, agreement_sentences
from ssrms_compare.study.split import SPLIT_CATEGORIES


def complexity_section(w: Document, results: ComplexityResults) -> None:
    """The complexity study: swarm and DOF tables and figures, and the O() verdicts."""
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
        _han_counts_table(w, results)
    else:
        w.skip_case(
            "complexity", "IK-HAN swarm-size study", "IK-HAN did not run (see the notes above)"
        )
    methods = results.dof_methods()
    if methods:
        dofs = sorted({int(r["dof"]) for r in results.dof})
        by = {(r["method"], int(r["dof"])): r for r in results.dof}
        header = ("n", "eq. (60) [flop]", "eq. (61) [flop]", *(f"{m} median [us]" for m in methods))
        dof_rows = tuple(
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
                dof_rows,
                notes=("Eqs. (60)-(61) with N_c = N_J = 1 and m = 6.",),
            )
        )
        fits = {m: results.dof_fit(m) for m in methods}
        dof = {m: results.dof_series(m)[0] for m in methods}
        dof_t_us = {m: 1e6 * results.dof_series(m)[1] for m in methods}
        n_range = np.array(dofs, dtype=float)
        overheads = {m: results.dof_overhead_fit(m) for m in methods}
        fig = figures.dof_scaling_figure(
            dof,
            dof_t_us,
            {m: (f.slope, f.intercept + math.log(1e6)) for m, f in fits.items() if f},
            flop_counts={
                "eq. (61), IK-JPI [flop]": (n_range, flops_eq61(n_range)),
                "eq. (60), IK-CLO [flop]": (n_range, flops_eq60(n_range)),
            },
            overhead_fits={
                m: (1e6 * o.a, 1e6 * o.b, o.k, o.crossover) for m, o in overheads.items() if o
            },
        )
        slopes = ", ".join(f"{m} {f.slope:.2f}" for m, f in fits.items() if f)
        w.figure(
            fig,
            "complexity_dof",
            f"Median step time against DOF on synthetic chains (log-log; fitted slopes "
            f"{slopes}) with the flop counts of eqs. (60)-(61) on the right axis "
            f"(slopes {fit_loglog(n_range, flops_eq60(n_range)).slope:.2f} and "
            f"{fit_loglog(n_range, flops_eq61(n_range)).slope:.2f} over this range); dotted: "
            "the fits t = a + b n^k, a triangle where the n-dependent part overtakes the "
            "per-step overhead a.",
        )
        _counts_table(w, results, methods, dofs, by)
    else:
        w.skip_case("complexity", "DOF study", "none of its methods ran (see the notes above)")
    if results.split:
        _split_section(w, results)
    sentences = agreement_sentences(results)
    if sentences:
        w.add("### Does the measurement agree with the paper's O() claims?", "")
        for sentence in sentences.values():
            w.add(f"- {sentence}")
        w.add(
            "",
            "A measurement agrees when its log-log slope over the upper half of the "
            "measured range is within 0.3 of the slope of the paper's formula over the same "
            "points; it is undecided when the distance between the two slopes is within 2 "
            "standard errors of the measured slope of that 0.3 (timing noise would decide it). "
            "IK-HAN's is taken on the exponent k of t = a + b (particles x iterations)^k when "
            "that fit puts the end of the per-step overhead a inside the grid.",
            "",
        )


def _han_counts_table(w: Document, results: ComplexityResults) -> None:
    """IK-HAN's operations per step counted on its code path, beside eq. (59) and the times.

    The counts are the study's (``han_counts.csv``); the report does not count. A directory
    without the file (a study written before the counts were part of it) gets a skip note.
    """
    what = "IK-HAN's operation counts (table complexity_han_counts)"
    if results.han_counts is None:
        w.skip_case(
            "complexity",
            what,
            "the complexity directory has no han_counts.csv (a study written before the "
            "counts were part of it); rerun the study (`reproduce`, or "
            "`python benchmarks/complexity_study.py`) to get them",
        )
        return
    rows = []
    counts = []
    for r in results.swarm:
        count = results.han_count(r["particles"], r["iterations"])
        if count is None:
            continue
        counts.append(count)
        rows.append(
            (
                number_cell(r["particles"], "int"),
                number_cell(r["iterations"], "int"),
                number_cell(count["evaluations"], "int"),
                number_cell(r["flops_eq59"], "sig4"),
                number_cell(count["closed_form_per_evaluation"], "f1"),
                number_cell(count["fitness_per_evaluation"], "f1"),
                number_cell(count["step_ops"], "sig4"),
                number_cell(1e6 * r["step_time_median_s"], "f1"),
            )
        )
    if not counts:
        w.skip_case(
            "complexity",
            what,
            "han_counts.csv has no row for the swarm points (it counts ik-han's kernel, and "
            f"the swarm study ran {results.swarm[0]['method']})",
        )
        return
    worst = max(c["max_joint_difference_rad"] for c in counts)
    per_evaluation = [c["ops_per_evaluation"] for c in counts]
    w.table(
        Table(
            "complexity_han_counts",
            "IK-HAN's floating-point operations per step, counted on the code path that runs, "
            "beside eq. (59) and the measured times",
            (
                "particles",
                "iterations",
                "evaluations",
                "eq. (59) [flop]",
                "closed form per evaluation [op]",
                "fitness per evaluation [op]",
                "counted per step [op]",
                "median [us]",
            ),
            tuple(rows),
            notes=(
                "Counted by study/opcount.py: the kernel's own Python sources run on counting "
                "floats (+ - * / sqrt sin cos atan2, one each) for one step of the free-motion "
                "line (tasks X1, X3, X4), which returns the compiled step's joints (largest "
                f"difference {worst:.1g} rad); evaluations: the kernel's own count, "
                "particles x (1 + iterations) (the initial swarm counts as a generation); per "
                "step: the evaluations, the result's report evaluation and the PSO update.",
                "Eq. (59)'s N_Hd N_Hg n_AA term counts one flop per fitness evaluation "
                "(n_AA = 1): the counted work is linear in the swarm work as eq. (59) says, at "
                f"{min(per_evaluation):.0f}-{max(per_evaluation):.0f} operations per evaluation.",
            ),
        )
    )


def _counts_table(w: Document, results: ComplexityResults, methods, dofs, by) -> None:
    """Flops of one step counted on the code path (study/opcount.py) beside eqs. (60)-(61)."""
    counted = [m for m in methods if m in ("jpi", "ik-clo", "dls", "qp")]
    rows = []
    for n in dofs:
        cells = [
            number_cell(n, "int"),
            number_cell(float(flops_eq60(n)), "sig4"),
            number_cell(float(flops_eq61(n)), "sig4"),
        ]
        for m in counted:
            iterations = by[(m, n)]["iterations_median"] if (m, n) in by else 1.0
            cells.append(number_cell(step_flops(m, n, dls_iterations=iterations), "sig4"))
            cells.append(
                number_cell(1e6 * by[(m, n)]["step_time_median_s"], "f1")
                if (m, n) in by
                else Cell("")
            )
        rows.append(tuple(cells))
    header = ["n", "eq. (60) [flop]", "eq. (61) [flop]"]
    for m in counted:
        header += [f"{m} counted [flop]", f"{m} [us]"]
    w.table(
        Table(
            "complexity_counts",
            "flops of one step counted on the code path that runs, beside eqs. (60)-(61) "
            "and the measured times",
            tuple(header),
            tuple(rows),
            notes=(
                "Counted by study/opcount.py: matrix products 2pqr, thin SVD 4m^2 n + 22 m^3, "
                "symmetric eigen-decomposition 9 m^3, LU solve 2/3 m^3 + 2 m^2 (m = 6); "
                "Pinocchio's kinematics (linear in n) not counted; dls times its median "
                "iterations per step; qp: the QP's values and OSQP's KKT factorisation "
                "(n^3/3 with the dense Hessian), its ADMM iterations not counted.",
                "jpi and ik-clo never form an n x n matrix (the null-space projection is "
                "applied as V (V' d0)), so their counts grow as n where eqs. (61) and (60) "
                "grow as n^3 and n^2: the paper's formulas count a different implementation.",
            ),
        )
    )
    slopes = []
    n_range = np.array(dofs, dtype=float)
    for m in counted:
        flops = np.array([step_flops(m, int(n)) for n in dofs])
        slopes.append(f"{m} n^{fit_loglog(n_range, flops).slope_upper:.2f}")
    w.add(
        "Counted flops over the upper half of the range grow as "
        + ", ".join(slopes)
        + f"; eq. (61) as n^{fit_loglog(n_range, flops_eq61(n_range)).slope_upper:.2f} and "
        f"eq. (60) as n^{fit_loglog(n_range, flops_eq60(n_range)).slope_upper:.2f}.",
        "",
    )


def _split_section(w: Document, results: ComplexityResults) -> None:
    """Each method's step split into kinematics, collision, linear algebra, search, rest."""
    rows = list(results.split)
    w.table(
        Table(
            "complexity_split",
            "where a tracking step's time goes (SSRMS, free-motion line, obstacles of the "
            "static case), numpy reference against compiled kernels",
            (
                "method",
                "implementation",
                "step median [us]",
                "step mean [us]",
                *(f"{SPLIT_LABELS[c]} [us]" for c in SPLIT_CATEGORIES),
            ),
            tuple(
                (
                    Cell(r["method"]),
                    Cell(r["variant"]),
                    number_cell(1e6 * r["step_time_median_s"], "f1"),
                    number_cell(1e6 * r["step_time_mean_s"], "f1"),
                    *(number_cell(1e6 * r[f"{c}_mean_s"], "f1") for c in SPLIT_CATEGORIES),
                )
                for r in rows
            ),
            notes=(
                "Parts: means over the timed steps without their slowest tenth, which add up "
                "to the step mean; rest = the step's own time minus the timed parts (Python "
                "glue, small numpy). numpy: the reference paths the "
                "methods keep (qp: qpsolvers, a new OSQP set-up per step); compiled: the "
                "numba kernels of methods/_linalg_kernel.py (qp: the kept OSQP instance).",
            ),
        )
    )
    w.figure(
        figures.step_split_figure(rows),
        "complexity_split",
        "Each method's tracking step split into kinematics, collision, linear algebra or "
        "solver, IK-HAN's search and the rest, numpy reference against compiled kernels.",
    )
    sentence = equal_effort_sentence(results)
    if sentence:
        w.add(sentence, "")
