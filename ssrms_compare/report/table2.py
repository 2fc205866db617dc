"""Table 2 of the paper ("Computational performance"): the printed rows beside the measured.

The only literal numbers of the report's tables are here: the paper's printed values
(:data:`PAPER_TABLE2`). The measured values come from a run's ``summary.csv`` and steps files
(:class:`MeasuredMethod`, filled by :mod:`ssrms_compare.report.sections_header`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ssrms_compare.report.tables import Cell, Table, number_cell

__all__ = ["PAPER_TABLE2", "TABLE2_HEADER", "MeasuredMethod", "PaperRow", "table2"]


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
    """

    label: str
    method: str
    position_mm: str
    orientation_deg: str
    efficiency_ms: str
    complexity: str
    complexity_latex: str
    source: str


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
        "the paper's own dynamic-obstacles case (Section V-B, Fig. 19)",
    ),
    PaperRow("IK-JPI", "jpi", "29", "", "3.6", "o(n^3)", "$o(n^3)$", "ref. [11]"),
    PaperRow("IK-CLO", "ik-clo", "1", "", ">30", "o(n^2)", "$o(n^2)$", "ref. [3]"),
    PaperRow(
        "RBF-NN",
        "rbf-nn",
        "3.41",
        "",
        ">100",
        "~ (not compared)",
        r"\textasciitilde{} (not compared)",
        "ref. [10]",
    ),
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
    "position [mm] paper",
    "position [mm] measured",
    "orientation [deg] paper",
    "orientation [deg] measured",
    "time/step [ms] paper",
    "time/step mean [ms] measured",
    "time/step median [ms] measured",
    "complexity paper",
    "complexity measured",
)


def table2(
    measured: Sequence[MeasuredMethod],
    run_label: str | None,
    notes: Sequence[str] = (),
) -> Table:
    """Table 2 of the paper with the measured values beside the printed ones.

    The paper's four rows come first (``not run`` when the method is not in the run), then
    one row for every other method of the run, in run order.

    Args:
        measured: The methods of the run the table is measured on, in run order.
        run_label: Name of that run (for the title), ``None`` when no run qualified.
        notes: Sentences printed under the table.
    """
    by_method = {m.method: m for m in measured}
    rows = []

    def measured_cells(m: MeasuredMethod | None) -> list[Cell]:
        if m is None:
            return [Cell("not run"), Cell("not run"), Cell("not run"), Cell("not run")]
        return [
            number_cell(m.position_max_mm, "sig4"),
            number_cell(m.orientation_max_deg, "sig4"),
            number_cell(m.time_mean_ms, "sig4"),
            number_cell(m.time_median_ms, "sig4"),
        ]

    for paper in PAPER_TABLE2:
        m = by_method.get(paper.method)
        pos, rot, mean, median = measured_cells(m)
        label = f"{paper.label} ({m.label if m else paper.method})"
        rows.append(
            (
                Cell(label),
                Cell(paper.position_mm),
                pos,
                Cell(paper.orientation_deg),
                rot,
                Cell(paper.efficiency_ms),
                mean,
                median,
                Cell(paper.complexity, paper.complexity_latex),
                Cell(m.complexity, m.complexity_latex) if m else Cell(""),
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
                pos,
                Cell(""),
                rot,
                Cell(""),
                mean,
                median,
                Cell(""),
                Cell(m.complexity, m.complexity_latex),
            )
        )
    title = "Table 2 of the paper (computational performance), printed and measured"
    if run_label:
        title += f" on run {run_label}"
    return Table(
        name="table2", title=title, header=TABLE2_HEADER, rows=tuple(rows), notes=tuple(notes)
    )
