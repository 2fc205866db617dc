"""Tables of the report: one :class:`Table` written as Markdown, CSV and a LaTeX ``tabular``.

Every number is formatted by a fixed rule of its column (:func:`number_cell`), so two reports
of two runs diff cleanly. This is the one table renderer: the report's tables and the
``ssrms-compare table`` command both print through :class:`Table`, and :func:`run_table` is the
per-case table of one run in both. The builders take the rows of a run's ``summary.csv``
(strings, as read) and never hard-code a measured value; Table 2 of the paper, with its
printed values, is built in :mod:`ssrms_compare.report.table2`.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.rundir.read import RunData

__all__ = [
    "Cell",
    "Column",
    "Table",
    "case_label",
    "case_table",
    "latex_escape",
    "method_label",
    "number_cell",
    "parse_float",
    "run_table",
]

#: What an empty (missing) cell prints as in Markdown and LaTeX; CSV leaves it empty.
MISSING_MARKDOWN = "–"
MISSING_LATEX = "--"


@dataclass(frozen=True)
class Cell:
    """One table cell.

    Attributes:
        text: The text of Markdown and CSV (``""`` for a missing value).
        latex: The LaTeX text, when it differs from the escaped ``text``.
    """

    text: str
    latex: str | None = None

    @property
    def markdown(self) -> str:
        """Markdown text (a dash for a missing value; ``|`` escaped)."""
        return self.text.replace("|", "\\|") if self.text else MISSING_MARKDOWN

    @property
    def tex(self) -> str:
        """LaTeX text (``--`` for a missing value, as Markdown prints a dash)."""
        if self.latex:
            return self.latex
        return latex_escape(self.text) if self.text else MISSING_LATEX


@dataclass(frozen=True)
class Table:
    """A table with a name (its file stem), a title and notes printed under it.

    Attributes:
        name: File stem of the CSV/LaTeX/Markdown files (``table2``, ``free_motion_summary``).
        title: One line saying what the table is.
        header: Column titles (with units in brackets).
        rows: The cells, row by row.
        notes: Sentences printed under the table in the report (how it was built).
        header_latex: LaTeX column titles, when they differ from the escaped ``header``.
    """

    name: str
    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    notes: tuple[str, ...] = ()
    header_latex: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        for row in self.rows:
            if len(row) != len(self.header):
                raise ValueError(
                    f"table {self.name!r}: a row has {len(row)} cells for {len(self.header)} "
                    "columns"
                )

    def column(self, title: str) -> list[str]:
        """The texts of the column ``title``."""
        index = self.header.index(title)
        return [row[index].text for row in self.rows]

    def to_markdown(self) -> str:
        """A GitHub-flavoured Markdown table (no title, no notes)."""
        lines = [
            "| " + " | ".join(h.replace("|", "\\|") for h in self.header) + " |",
            "|" + "|".join("---" for _ in self.header) + "|",
        ]
        lines += ["| " + " | ".join(c.markdown for c in row) + " |" for row in self.rows]
        return "\n".join(lines) + "\n"

    def to_markdown_file(self) -> str:
        """The Markdown file: the title, the table and the notes (a file read on its own)."""
        notes = "".join(f"- {note}\n" for note in self.notes)
        return f"**{self.title}**\n\n{self.to_markdown()}" + (f"\n{notes}" if notes else "")

    def to_csv(self) -> str:
        """CSV with a header row; the cells are the formatted texts, missing values empty."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.header)
        for row in self.rows:
            writer.writerow([c.text for c in row])
        return buffer.getvalue()

    def to_latex(self) -> str:
        """A LaTeX ``tabular`` (booktabs rules), to paste into a paper."""
        header = self.header_latex or tuple(latex_escape(h) for h in self.header)
        spec = "l" + "r" * (len(self.header) - 1)
        lines = [
            f"% {latex_escape(self.title)}",
            *(f"% {latex_escape(note)}" for note in self.notes),
            f"\\begin{{tabular}}{{{spec}}}",
            "\\toprule",
            " & ".join(header) + " \\\\",
            "\\midrule",
        ]
        lines += [" & ".join(c.tex for c in row) + " \\\\" for row in self.rows]
        lines += ["\\bottomrule", "\\end{tabular}"]
        return "\n".join(lines) + "\n"

    def render(self, fmt: str) -> str:
        """The table as ``md`` (:meth:`to_markdown_file`), ``csv`` or ``latex`` text (its files).

        Raises:
            InvalidInputError: another format.
        """
        renderers = {"md": self.to_markdown_file, "csv": self.to_csv, "latex": self.to_latex}
        if fmt not in renderers:
            raise InvalidInputError(f"unknown table format {fmt!r}; use md, csv or latex")
        return renderers[fmt]()

    def write(self, out_dir: str | Path) -> dict[str, Path]:
        """Write ``<name>.csv``, ``<name>.tex`` and ``<name>.md`` in ``out_dir``."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {}
        for ext, text in (
            ("csv", self.to_csv()),
            ("tex", self.to_latex()),
            ("md", self.to_markdown_file()),
        ):
            path = out / f"{self.name}.{ext}"
            path.write_text(text, encoding="utf-8")
            paths[ext] = path
        return paths


_LATEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "<": r"\textless{}",
    ">": r"\textgreater{}",
    "–": "--",
}


def latex_escape(text: str) -> str:
    """Escape the characters LaTeX treats specially."""
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in text)


# ---------------------------------------------------------------------- numbers
def parse_float(text: str | float | int | None) -> float:
    """A CSV cell as a float; ``nan`` for an empty or missing cell."""
    if text is None:
        return math.nan
    if isinstance(text, int | float):
        return float(text)
    text = text.strip()
    return float(text) if text else math.nan


_SCIENTIFIC = re.compile(r"^(-?[0-9.]+)e([+-])0*([0-9]+)$")


def number_cell(value: float | str | None, style: str) -> Cell:
    r"""Format a number by a fixed rule.

    Args:
        value: The number (a CSV string is parsed; empty or ``nan`` gives a missing cell).
        style: ``"sig3"``/``"sig4"`` (significant digits, scientific below 1e-3),
            ``"f0"``..``"f3"`` (fixed decimals), ``"int"``, ``"pct"`` (a rate in [0, 1] as a
            percentage with one decimal).

    Returns:
        The cell; its LaTeX form writes powers of ten as ``\times 10^{k}``.
    """
    x = parse_float(value)
    if math.isnan(x):
        return Cell("")
    if math.isinf(x):
        return Cell("inf" if x > 0 else "-inf", r"$\infty$" if x > 0 else r"$-\infty$")
    if style.startswith("sig"):
        digits = int(style[3:])
        text = f"{x:.{digits}g}" if x == 0 or abs(x) >= 1e-3 else f"{x:.{digits - 1}e}"
    elif style.startswith("f"):
        text = f"{x:.{int(style[1:])}f}"
    elif style == "int":
        text = str(round(x))
    elif style == "pct":
        text = f"{100.0 * x:.1f}%"
        return Cell(text, latex_escape(text))
    else:
        raise ValueError(f"unknown number style {style!r}")
    match = _SCIENTIFIC.match(text)
    if match:
        mantissa, sign, exponent = match.groups()
        exponent = ("-" if sign == "-" else "") + exponent
        return Cell(text, f"${mantissa}\\times 10^{{{exponent}}}$")
    return Cell(text, f"${text}$" if text.startswith("-") else text)


# ---------------------------------------------------------------------- labels
def method_label(method: str, options: Mapping[str, object] | None = None) -> str:
    """The name a table prints for a method: ``qp (daqp)`` when a solver option is set."""
    solver = (options or {}).get("solver")
    if solver and str(solver) not in method:
        return f"{method} ({solver})"
    return method


# ---------------------------------------------------------------------- per-case tables
@dataclass(frozen=True)
class Column:
    """A column of a results table: its ``summary.csv``/``sweep.csv`` key, title, format, scale.

    Attributes:
        key: The column of the CSV.
        title: The title, with units in brackets.
        style: The format of :func:`number_cell` (``sig4``, ``f1``, ``pct``, ``int``...).
        scale: Factor applied before formatting (1e3: m to mm).
    """

    key: str
    title: str
    style: str
    scale: float = 1.0


_TRACK_COLUMNS = (
    Column("found_rate", "found", "pct"),
    Column("pos_err_max_mm", "pos. max [mm]", "sig4"),
    Column("pos_err_mean_mm", "pos. mean [mm]", "sig4"),
    Column("pos_err_rms_mm", "pos. RMS [mm]", "sig4"),
    Column("rot_err_max_deg", "rot. max [deg]", "sig4"),
    Column("rot_err_mean_deg", "rot. mean [deg]", "sig4"),
    Column("step_time_median_us", "time median [us]", "f1"),
    Column("step_time_p95_us", "time p95 [us]", "f1"),
    Column("step_time_max_us", "time max [us]", "f1"),
    Column("collisions", "collisions", "int"),
    Column("min_clearance_m", "min. clearance [mm]", "f1", 1e3),
    Column("max_joint_jump_rad", "max joint jump (2-norm) [rad]", "sig3"),
    Column("manipulability_min", "min. manipulability", "sig3"),
    Column("limit_margin_min_rad", "min. limit margin [rad]", "f3"),
    Column("branch_switches", "branch switches", "int"),
)
_SOLVE_COLUMNS = (
    Column("success_rate", "success", "pct"),
    Column("iterations_median", "iterations median", "f1"),
)


def case_table(
    name: str,
    title: str,
    summary_rows: Sequence[Mapping[str, str]],
    mode: str = "track",
    method_options: Mapping[str, Mapping[str, object]] | None = None,
    notes: Sequence[str] = (),
) -> Table:
    """The per-case table of one run, one row per method of its ``summary.csv``.

    Args:
        name: File stem.
        title: Title line.
        summary_rows: The rows of ``summary.csv`` (column -> text), in run order.
        mode: ``"track"`` or ``"solve"`` (solve adds success rate and iterations).
        method_options: Resolved options per method (from the manifest), for the labels.
        notes: Sentences printed under the table.
    """
    columns = _TRACK_COLUMNS + (_SOLVE_COLUMNS if mode == "solve" else ())
    present = [c for c in columns if any(c.key in row for row in summary_rows)]
    rows = []
    for row in summary_rows:
        label = method_label(row["method"], (method_options or {}).get(row["method"]))
        cells = [Cell(label)]
        for col in present:
            value = parse_float(row.get(col.key))
            cells.append(number_cell(value * col.scale, col.style))
        rows.append(tuple(cells))
    return Table(
        name=name,
        title=title,
        header=("method", *(c.title for c in present)),
        rows=tuple(rows),
        notes=tuple(notes),
    )


def case_label(experiment: str) -> str:
    """The label of a run in the report and its file names: the experiment, filename-safe."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", experiment)


def run_table(run: RunData, label: str | None = None) -> Table:
    """The per-case table of a run, as the report writes it (``<label>_summary``).

    Args:
        run: The run directory, read.
        label: The run's label in the report; :func:`case_label` of its experiment by default.
    """
    label = case_label(run.experiment) if label is None else label
    return case_table(
        f"{label}_summary",
        f"{label}: one row per method (summary.csv)",
        run.summary,
        run.mode,
        run.manifest.get("method_options"),
        notes=(JOINT_JUMP_NOTE, *_obstacle_blind_note(run)),
    )


def _obstacle_blind_note(run: RunData) -> tuple[str, ...]:
    """With obstacles: which methods of the run know nothing of them (``IGNORES_OBSTACLES``)."""
    if not run.manifest.get("obstacles"):
        return ()
    from ssrms_compare.errors import SsrmsCompareError
    from ssrms_compare.methods import get_method_class

    blind = []
    for method in run.methods:
        try:
            cls = get_method_class(method)
        except SsrmsCompareError:
            continue
        if getattr(cls, "IGNORES_OBSTACLES", False):
            blind.append(method)
    if not blind:
        return ()
    return (
        f"{', '.join(blind)}: no collision term, they know nothing of the obstacles (their "
        "collisions and clearance are measured, not avoided).",
    )


#: What the joint-jump column is, printed under every per-case table.
JOINT_JUMP_NOTE = (
    "max joint jump (2-norm): the largest |q_k - q_{k-1}| over the steps, the Euclidean norm "
    "over all joints together (the first step from q0; in solve mode the distance from the "
    "seed), so it is at least the largest single-joint step."
)
