"""The report being written (:class:`Document`) and what its sections share.

The paper's figure numbers and printed case numbers (the only literals beside measured
values), the run labels, and the choice of the method a single-method figure shows.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from ssrms_compare.report import figures
from ssrms_compare.report.tables import Table, case_label, method_label, number_cell
from ssrms_compare.rundir.read import RunData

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
PREFERRED_METHODS = ("ik-han", "ik-han-grid")
N_SNAPSHOTS = 6


def fmt(value: float, style: str = "sig4") -> str:
    """A number in a caption, by the rule of a table column (``n/a`` when missing)."""
    return number_cell(value, style).text or "n/a"


class Document:
    """Collects the Markdown of the report and the files written beside it."""

    def __init__(self, out_dir: Path) -> None:
        self.out = out_dir
        self.lines: list[str] = []
        self.skipped: list[str] = []
        self.index: list[dict[str, object]] = []
        self.label_of: dict[int, str] = {}

    def add(self, *lines: str) -> None:
        """Append Markdown lines."""
        self.lines.extend(lines)

    def table(self, table: Table) -> None:
        """Write a table's CSV, LaTeX and Markdown files and show it, with its notes."""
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
        """Save a figure as ``<name>.png`` and show it with its caption."""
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

    def skip_case(self, case: str, what: str, why: str) -> None:
        """:meth:`skip` for a figure of one case: the line names the case first."""
        self.skip(f"{case}: {what}", why)

    def skip(self, what: str, why: str) -> None:
        """Say that a figure is skipped, and why (also listed at the end of the report)."""
        line = f"{what}: skipped, {why}."
        self.skipped.append(line)
        self.add(f"*{line}*", "")


def run_labels(runs: Sequence[RunData]) -> list[str]:
    """The label of every run: its experiment, with ``-2``, ``-3``... for repeats."""
    labels: list[str] = []
    seen: dict[str, int] = {}
    for run in runs:
        base = case_label(run.experiment)
        seen[base] = seen.get(base, 0) + 1
        labels.append(base if seen[base] == 1 else f"{base}-{seen[base]}")
    return labels


def pick_method(run: RunData, columns: Iterable[str]) -> str | None:
    """The method whose data a single-method figure shows: IK-HAN first, then run order."""
    columns = list(columns)
    order = [m for m in PREFERRED_METHODS if m in run.methods] + [
        m for m in run.methods if m not in PREFERRED_METHODS
    ]
    for method in order:
        if all(run.has(method, c) for c in columns):
            return method
    return None


def paper_figure(w: Document, run: RunData, kind: str, fig, caption: str) -> None:
    """Save a figure of a run as ``<label>_<kind>.png`` with its paper figure number."""
    w.figure(
        fig,
        f"{w.label_of[id(run)]}_{kind}",
        caption,
        PAPER_FIGURES.get(run.experiment, {}).get(kind),
    )


def paper_tag(run: RunData, kind: str) -> str:
    """`` (paper Fig. N)`` when a figure kind of the run reproduces one of the paper's."""
    number = PAPER_FIGURES.get(run.experiment, {}).get(kind)
    return f" (paper Fig. {number})" if number else ""


def method_title(run: RunData, method: str) -> str:
    """The printed name of a method of a run (``qp (daqp)``)."""
    return method_label(method, run.options(method))
