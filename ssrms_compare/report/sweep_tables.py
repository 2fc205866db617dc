"""The statistics table of a sweep: per point x method, median and [5 %, 95 %] over seeds.

:func:`sweep_table` turns the rows of a sweep's ``sweep.csv`` into one :class:`Table` (the one
renderer: Markdown, CSV, LaTeX) through
:func:`~ssrms_compare.study.sweep_stats.seed_statistics`: the point's base, label and every
override that varies in the sweep, the method, the number of seeds, then for each metric of
:data:`SWEEP_METRICS` the median and the range ``[p5, p95]`` over the seeds (numpy's linear
interpolation; a point with one seed prints its value alone). :func:`load_sweep` reads a sweep
directory (``manifest.json`` with ``kind = "sweep"`` and ``sweep.csv``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.report.tables import Cell, Column, Table, number_cell
from ssrms_compare.rundir.read import read_csv, read_json
from ssrms_compare.study.sweep_stats import key_columns, seed_statistics

__all__ = [
    "SWEEP_METRICS",
    "SweepData",
    "is_sweep_dir",
    "load_sweep",
    "spread_cell",
    "sweep_table",
    "varying_keys",
]


#: The metrics of the table and of the sensitivity figures.
SWEEP_METRICS: tuple[Column, ...] = (
    Column("pos_err_max_mm", "pos. max [mm]", "sig3"),
    Column("rot_err_max_deg", "rot. max [deg]", "sig3"),
    Column("step_time_median_us", "time median [us]", "f1"),
    Column("min_clearance_m", "min. clearance [mm]", "f1", 1e3),
    Column("fitness_gap", "fitness gap to ik-han-grid", "sig3"),
)


@dataclass(frozen=True)
class SweepData:
    """A sweep directory, read.

    Attributes:
        path: The directory.
        manifest: ``manifest.json``.
        rows: The rows of ``sweep.csv`` (strings).
    """

    path: Path
    manifest: dict[str, Any]
    rows: list[dict[str, str]]

    @property
    def name(self) -> str:
        """The directory's name (the sweep's label in a report)."""
        return self.path.name

    def statistics(self) -> list[dict[str, Any]]:
        """:func:`seed_statistics` of the rows."""
        return seed_statistics(self.rows)


def is_sweep_dir(path: str | Path) -> bool:
    """Whether ``path`` holds a sweep's ``manifest.json`` (``kind = "sweep"``)."""
    manifest = Path(path) / "manifest.json"
    return manifest.is_file() and read_json(manifest).get("kind") == "sweep"


def load_sweep(path: str | Path) -> SweepData:
    """Read a sweep directory.

    Raises:
        InvalidInputError: not a sweep directory, or it has no ``sweep.csv``.
    """
    path = Path(path)
    if not is_sweep_dir(path):
        raise InvalidInputError(f"{str(path)!r} is not a sweep directory (no sweep manifest)")
    csv_path = path / "sweep.csv"
    if not csv_path.is_file():
        raise InvalidInputError(f"sweep {str(path)!r} has no sweep.csv (interrupted early?)")
    return SweepData(path, read_json(path / "manifest.json"), read_csv(csv_path))


def varying_keys(rows: Sequence[Mapping[str, Any]], by_label: bool = False) -> list[str]:
    """The point columns of ``sweep.csv`` (not ``point``) that take more than one value.

    Args:
        rows: Rows of ``sweep.csv``.
        by_label: Leave out the columns that the ``label`` column determines (the members of
            a labelled zip group: the label names them, the table need not print a weight
            vector or a start configuration).
    """
    if not rows:
        return []
    keys = [k for k in key_columns(list(rows[0])) if k != "point"]
    keys = [k for k in keys if len({str(r.get(k, "")) for r in rows}) > 1]
    if by_label and "label" in keys:
        keys = [k for k in keys if k in ("label", "base") or not _determined_by_label(rows, k)]
    return keys


def _determined_by_label(rows: Sequence[Mapping[str, Any]], key: str) -> bool:
    values: dict[str, set[str]] = {}
    for row in rows:
        values.setdefault(str(row.get("label", "")), set()).add(str(row.get(key, "")))
    return all(len(v) == 1 for v in values.values())


def spread_cell(
    median: Any, p5: Any, p95: Any, style: str, scale: float = 1.0, n_seeds: int = 2
) -> Cell:
    """``median [p5, p95]`` in the format of ``style``; the value alone for one seed.

    A missing cell without a median.
    """
    if median is None:
        return Cell("")
    if n_seeds == 1:
        return number_cell(float(median) * scale, style)
    parts = [number_cell(float(v) * scale, style) for v in (median, p5, p95)]
    text = f"{parts[0].text} [{parts[1].text}, {parts[2].text}]"
    latex = f"{parts[0].tex} [{parts[1].tex}, {parts[2].tex}]"
    return Cell(text, latex)


def _key_title(key: str) -> str:
    return key.removeprefix("options.")


def sweep_table(
    name: str,
    title: str,
    rows: Sequence[Mapping[str, Any]],
    notes: Sequence[str] = (),
    metrics: Sequence[Column] = SWEEP_METRICS,
) -> Table:
    """The statistics table of the rows of a ``sweep.csv``.

    Args:
        name: File stem.
        title: Title line.
        rows: Rows of ``sweep.csv``; failed runs are left out.
        notes: Sentences printed under the table.
        metrics: The metric columns.

    Returns:
        One row per point x method: the varying point columns, ``method``, ``seeds``, then
        ``median [p5, p95]`` of every metric.
    """
    stats = seed_statistics([dict(r) for r in rows])
    keys = varying_keys(rows, by_label=True)
    table_rows = []
    for stat in stats:
        cells = [Cell(str(stat.get(k, ""))) for k in keys]
        cells += [Cell(stat["method"]), Cell(str(stat["n_seeds"]))]
        for m in metrics:
            cells.append(
                spread_cell(
                    stat[f"{m.key}_median"],
                    stat[f"{m.key}_p5"],
                    stat[f"{m.key}_p95"],
                    m.style,
                    m.scale,
                    int(stat["n_seeds"]),
                )
            )
        table_rows.append(tuple(cells))
    seeds = sorted({int(s["n_seeds"]) for s in stats})
    if seeds == [1]:
        what = "one seed per point"
    else:
        what = f"median [5 %, 95 %] over {'/'.join(str(s) for s in seeds) or 'no'} seeds"
    return Table(
        name=name,
        title=f"{title} ({what})",
        header=(
            *(_key_title(k) for k in keys),
            "method",
            "seeds",
            *(m.title for m in metrics),
        ),
        rows=tuple(table_rows),
        notes=tuple(notes),
    )
