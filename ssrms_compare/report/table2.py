"""Table 2 of the paper ("Computational performance"): the printed rows beside the measured.

The only literal numbers of the report's tables are here: the paper's printed values
(:data:`PAPER_TABLE2`) and the one figure its text quotes for the method ``ik-clo`` implements
(:data:`PAPER_TEXT_ROWS`). The measured values come from a run's ``summary.csv`` and steps
files (:class:`MeasuredMethod`, filled by :mod:`ssrms_compare.report.sections_header`).

What the paper's rows are (Section V-C-1, issue 9): only the IK-HAN row is the paper's own
experiment (its dynamic-obstacles case, Fig. 19). The IK-JPI, IK-CLO and RBF-NN rows are
quoted from its refs. [11], [3] and [10], measured on other robots, paths and machines. The
toolkit's ``ik-clo`` implements ref. [1] (eq. 58, Patchaikani's SNAC), not ref. [3]: beside it
the table puts [1]'s own figures as the paper's text quotes them ("the efficiency can be raised
up to 75 % of IK-JPI and the accuracy is 25 mm"; read as 0.75 x 3.6 ms = 2.7 ms, the text may
also mean 75 % faster). The paper's attributions are themselves inconsistent: its categories
are "IK-AI [10], IK-CLO [1], [11], [12], IK-JPI [3], [37]", its numbers give IK-JPI to [11]
and IK-CLO to [3].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ssrms_compare.report.tables import Cell, Table, number_cell

__all__ = [
    "PAPER_TABLE2",
    "PAPER_TEXT_ROWS",
    "TABLE2_HEADER",
    "TABLE2_NOTES",
    "MeasuredMethod",
    "PaperRow",
    "table2",
]


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's Table 2 as printed.

    Attributes:
        label: The paper's name of the method.
        method: The toolkit's method name that implements it.
        position_mm: Printed position accuracy [mm].
        orientation_deg: Printed orientation accuracy [deg] ("" when not printed).
        efficiency_ms: Printed time per step [ms] (may be a bound such as ``>30``).
        complexity: Printed complexity, plain text.
        complexity_latex: The same in LaTeX.
        source: Where the paper took the value from.
        measured: Whether the toolkit's ``method`` implements this row (its measured values
            go beside it); ``False``: the row is only quoted.
    """

    label: str
    method: str
    position_mm: str
    orientation_deg: str
    efficiency_ms: str
    complexity: str
    complexity_latex: str
    source: str
    measured: bool = True


#: Table 2 of the paper, "Computational performance", as printed.
PAPER_TABLE2: tuple[PaperRow, ...] = (
    PaperRow(
        "IK-HAN",
        "ik-han",
        "0.731",
        "0.059",
        "2.917",
        "o(n_H)",
        "$o(n_H)$",
        "own experiment: dynamic obstacles (V-B, Fig. 19)",
    ),
    PaperRow(
        "IK-JPI", "jpi", "29", "", "3.6", "o(n^3)", "$o(n^3)$",
        "quoted: ref. [11], other robot and path",
    ),
    PaperRow(
        "IK-CLO", "ik-clo", "1", "", ">30", "o(n^2)", "$o(n^2)$",
        "quoted: ref. [3], other robot and path; ik-clo implements ref. [1], see next row",
        measured=False,
    ),
    PaperRow(
        "RBF-NN",
        "rbf-nn",
        "3.41",
        "",
        ">100",
        "~ (not compared)",
        r"\textasciitilde{} (not compared)",
        "quoted: ref. [10], other robot and path",
    ),
)  # fmt: skip

#: Rows the paper's text quotes but its Table 2 leaves out, placed after the row they belong to.
PAPER_TEXT_ROWS: dict[str, PaperRow] = {
    "IK-CLO": PaperRow(
        "IK-CLO of ref. [1], text of V-C-1",
        "ik-clo",
        "25",
        "",
        "75 % of IK-JPI (2.7)",
        "",
        "",
        "quoted: ref. [1] (the method ik-clo implements), other robot and path",
    ),
}

#: What every reproduced Table 2 says under it.
TABLE2_NOTES: tuple[str, ...] = (
    "Paper columns: only the IK-HAN row is the paper's own experiment (its dynamic-obstacles "
    "case). The IK-JPI, IK-CLO and RBF-NN rows are quoted by the paper from its refs. [11], "
    "[3] and [10], measured there on other robots, trajectories and machines; they are not "
    "comparable with the measured columns. The toolkit's ik-clo implements ref. [1], not [3]: "
    "the row 'IK-CLO of ref. [1]' gives [1]'s figures as the paper's text quotes them "
    "('up to 75 % of IK-JPI', read as 0.75 x 3.6 ms, and 25 mm).",
)


@dataclass(frozen=True)
class MeasuredMethod:
    """What Table 2 shows of one method of the chosen run.

    Attributes:
        method: Method name.
        label: Printed name (with the solver of ``qp``).
        position_max_mm: Maximum position error [mm] (from ``summary.csv``).
        orientation_max_deg: Maximum orientation error [deg] (from ``summary.csv``).
        time_mean_ms: Mean time per step [ms] (from ``steps/<method>.csv``; nan if absent).
        time_median_ms: Median time per step [ms] (from ``summary.csv``).
        complexity: Measured scaling from the complexity study, plain text ("" if none).
        complexity_latex: The same in LaTeX.
    """

    method: str
    label: str
    position_max_mm: float
    orientation_max_deg: float
    time_mean_ms: float
    time_median_ms: float
    complexity: str = ""
    complexity_latex: str | None = None


#: Column titles of the reproduced Table 2.
TABLE2_HEADER: tuple[str, ...] = (
    "method",
    "paper's source",
    "position [mm] paper",
    "position [mm] measured",
    "orientation [deg] paper",
    "orientation [deg] measured",
    "time/step [ms] paper",
    "time/step mean [ms] measured",
    "time/step median [ms] measured",
    "complexity paper",
    "complexity measured",
    "measured on",
)


def table2(
    measured: Sequence[MeasuredMethod],
    run_label: str | None,
    notes: Sequence[str] = (),
    measured_on: str = "",
) -> Table:
    """Table 2 of the paper with the measured values beside the printed ones.

    The paper's four rows come first (``not run`` when the method is not in the run; a
    quoted row whose method the toolkit does not implement says so), each followed by the
    rows of :data:`PAPER_TEXT_ROWS` that belong to it, then one row for every other method of
    the run, in run order. :data:`TABLE2_NOTES` are printed under the table.

    Args:
        measured: The methods of the run the table is measured on, in run order.
        run_label: Name of that run (for the title), ``None`` when no run qualified.
        notes: Sentences printed under the table.
        measured_on: What the measured columns are (case, seed, machine), for the title.
    """
    by_method = {m.method: m for m in measured}
    rows = []

    on = Cell(measured_on)

    def measured_cells(m: MeasuredMethod | None) -> list[Cell]:
        if m is None:
            return [Cell("not run"), Cell("not run"), Cell("not run"), Cell("not run")]
        return [
            number_cell(m.position_max_mm, "sig4"),
            number_cell(m.orientation_max_deg, "sig4"),
            number_cell(m.time_mean_ms, "sig4"),
            number_cell(m.time_median_ms, "sig4"),
        ]

    not_implemented = [Cell("not implemented")] * 4
    paper_rows = []
    for paper in PAPER_TABLE2:
        paper_rows.append(paper)
        if paper.label in PAPER_TEXT_ROWS:
            paper_rows.append(PAPER_TEXT_ROWS[paper.label])
    for paper in paper_rows:
        m = by_method.get(paper.method) if paper.measured else None
        pos, rot, mean, median = measured_cells(m) if paper.measured else not_implemented
        label = (
            f"{paper.label} ({m.label if m else paper.method})" if paper.measured else (paper.label)
        )
        rows.append(
            (
                Cell(label),
                Cell(paper.source),
                Cell(paper.position_mm),
                pos,
                Cell(paper.orientation_deg),
                rot,
                Cell(paper.efficiency_ms),
                mean,
                median,
                Cell(paper.complexity, paper.complexity_latex),
                Cell(m.complexity, m.complexity_latex) if m else Cell(""),
                on if m else Cell(""),
            )
        )
    paper_methods = {p.method for p in PAPER_TABLE2}
    for m in measured:
        if m.method in paper_methods:
            continue
        pos, rot, mean, median = measured_cells(m)
        rows.append(
            (
                Cell(m.label),
                Cell(""),
                Cell(""),
                pos,
                Cell(""),
                rot,
                Cell(""),
                mean,
                median,
                Cell(""),
                Cell(m.complexity, m.complexity_latex),
                on,
            )
        )
    title = "Table 2 of the paper (computational performance), printed and measured"
    if run_label:
        title += f" on run {run_label}"
    if measured_on:
        title += f" ({measured_on})"
    return Table(
        name="table2",
        title=title,
        header=TABLE2_HEADER,
        rows=tuple(rows),
        notes=(*notes, *TABLE2_NOTES),
    )


def equal_effort_sentence(complexity) -> str:
    """The per-step cost ratio IK-HAN : IK-JPI at equal implementation effort, as a sentence.

    From the step split of the complexity study (both methods compiled), beside the paper's
    2.917 : 3.6 ms; ``""`` when the split lacks either method.
    """
    han = complexity.split_row("ik-han")
    jpi = complexity.split_row("jpi")
    if han is None or jpi is None:
        return ""
    ratio = han["step_time_median_s"] / jpi["step_time_median_s"]
    paper = 2.917 / 3.6
    numpy_jpi = complexity.split_row("jpi", "numpy")
    before = (
        f" (against jpi's numpy implementation: "
        f"{han['step_time_median_s'] / numpy_jpi['step_time_median_s']:.2f})"
        if numpy_jpi is not None
        else ""
    )
    relation = "cheaper than" if ratio < 1.0 else "dearer than"
    agreement = (
        "the same side of 1 as the paper's"
        if (ratio < 1.0) == (paper < 1.0)
        else "the other side of 1 from the paper's"
    )
    return (
        f"At equal implementation effort (both compiled, Pinocchio's kinematics for IK-JPI), "
        f"an IK-HAN step costs {ratio:.2f} of an IK-JPI step on the SSRMS "
        f"({1e6 * han['step_time_median_s']:.0f} : {1e6 * jpi['step_time_median_s']:.0f} us)"
        f"{before}; the paper's Table 2 gives 2.917 : 3.6 ms = {paper:.2f}, IK-JPI quoted "
        f"from its ref. [11] on another machine. IK-HAN is {relation} IK-JPI here, "
        f"{agreement}; the ratio, unlike the milliseconds, does not depend on the machine's "
        "speed."
    )
