"""Run directories on disk: atomic writes, the CSV and JSON files, reading them back, tables.

The layout and every column are fixed by ``docs/results_format.md`` (the contract with the
report). CSV: comma separated, header row, floats written with :func:`repr` (the shortest
string that reads back to the same double), booleans ``1``/``0``, missing values empty.
Every file is written to a temporary file in the same directory, then ``os.replace``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import uuid
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "FORMAT_VERSION",
    "SUMMARY_COLUMNS",
    "format_cell",
    "format_table",
    "is_run_directory",
    "read_csv",
    "read_manifest",
    "read_summary",
    "steps_columns",
    "write_csv",
    "write_json",
    "write_text_atomic",
]

#: ``format`` of manifest.json.
FORMAT_VERSION = 1

#: Columns of summary.csv, in order (solve mode appends ``success_rate, iterations_median``).
SUMMARY_COLUMNS: tuple[str, ...] = (
    "method",
    "n_steps",
    "found_rate",
    "pos_err_max_mm",
    "pos_err_mean_mm",
    "pos_err_rms_mm",
    "rot_err_max_deg",
    "rot_err_mean_deg",
    "step_time_median_us",
    "step_time_p95_us",
    "step_time_max_us",
    "collisions",
    "min_clearance_m",
    "max_joint_jump_rad",
    "manipulability_min",
    "limit_margin_min_rad",
    "branch_switches",
)
SOLVE_SUMMARY_COLUMNS: tuple[str, ...] = ("success_rate", "iterations_median")

WAYPOINT_COLUMNS: tuple[str, ...] = ("step", "t", "x", "y", "z", "qw", "qx", "qy", "qz")
TRACE_COLUMNS: tuple[str, ...] = ("step", "t", "generation", "best_fitness")


def steps_columns(n_joints: int, extras: Sequence[str] = (), solve: bool = False) -> list[str]:
    """Columns of ``steps/<method>.csv``: the fixed ones, ``success`` in solve mode, extras."""
    return [
        "step",
        "t",
        *(f"q{i}" for i in range(1, n_joints + 1)),
        "pos_err_x_m",
        "pos_err_y_m",
        "pos_err_z_m",
        "pos_err_m",
        "rot_err_rad",
        "step_time_s",
        "iterations",
        "found",
        "min_clearance_m",
        "manipulability",
        "limit_margin_rad",
        "joint_jump_rad",
        "eo_x",
        "eo_y",
        "eo_z",
        *(["success"] if solve else []),
        *(f"extra_{key}" for key in extras),
    ]


# ---------------------------------------------------------------------- writing
def format_cell(value: Any) -> str:
    """One CSV cell: ``repr`` of a float, ``1``/``0`` for a boolean, empty for None/NaN."""
    kind = type(value)
    if kind is float:  # the common case first: this runs for every cell
        return repr(value) if value == value else ""
    if kind is int:
        return str(value)
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "1" if value else "0"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        number = float(value)
        return "" if math.isnan(number) else repr(number)
    return str(value)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same directory."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:12]}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8", newline="") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_csv(path: Path, columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Write a CSV file atomically (header row, then one row per item)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([format_cell(value) for value in row])
    write_text_atomic(path, buffer.getvalue())


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    return repr(value)


def _finite_json(value: Any) -> Any:
    """JSON has no NaN/inf: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: _finite_json(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_json(item) for item in value]
    return value


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write JSON atomically (indented, NaN and inf as null)."""
    plain = json.loads(json.dumps(data, default=_json_default))
    text = json.dumps(_finite_json(plain), indent=2, allow_nan=False) + "\n"
    write_text_atomic(path, text)


# ---------------------------------------------------------------------- reading
def is_run_directory(path: Path) -> bool:
    """Whether ``path`` looks like a run directory (complete or interrupted)."""
    path = Path(path)
    return (path / "manifest.json").is_file() or (path / "summary.csv").is_file()


def _check_run(run_dir: Path) -> Path:
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InvalidInputError(f"run directory not found: {str(run_dir)!r}")
    for name in ("summary.csv", "manifest.json"):
        if not (run_dir / name).is_file():
            raise InvalidInputError(
                f"{str(run_dir)!r} has no {name}: not a run directory, or an interrupted run"
            )
    return run_dir


def read_manifest(run_dir: Path) -> dict[str, Any]:
    """``manifest.json`` of a run directory."""
    run_dir = _check_run(run_dir)
    try:
        return json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{run_dir / 'manifest.json'}: not valid JSON: {exc}") from None


def read_csv(path: Path) -> list[dict[str, str]]:
    """Rows of a CSV file as dicts of strings."""
    with open(path, encoding="utf-8", newline="") as stream:
        return list(csv.DictReader(stream))


def read_summary(run_dir: Path) -> list[dict[str, str]]:
    """Rows of ``summary.csv`` of a run directory (strings, as written)."""
    return read_csv(_check_run(run_dir) / "summary.csv")


# ---------------------------------------------------------------------- tables
#: Columns of ``ssrms-compare table``: (summary column, header, digits after the point).
TABLE_COLUMNS: tuple[tuple[str, str, int], ...] = (
    ("method", "method", 0),
    ("found_rate", "found", 3),
    ("success_rate", "success", 3),
    ("pos_err_max_mm", "pos err max [mm]", 4),
    ("pos_err_mean_mm", "pos err mean [mm]", 4),
    ("rot_err_max_deg", "rot err max [deg]", 4),
    ("step_time_median_us", "time median [us]", 1),
    ("step_time_p95_us", "time p95 [us]", 1),
    ("collisions", "collisions", 0),
    ("min_clearance_m", "min clearance [m]", 4),
    ("max_joint_jump_rad", "max jump [rad]", 4),
    ("manipulability_min", "min manip.", 4),
)


def _pretty(text: str, digits: int) -> str:
    if text == "" or digits == 0:
        return text
    try:
        number = float(text)
    except ValueError:
        return text
    if number != 0.0 and abs(number) < 10.0 ** (-digits):
        return f"{number:.{max(digits - 2, 1)}e}"
    return f"{number:.{digits}f}"


def format_table(rows: Sequence[dict[str, str]], fmt: str = "md") -> str:
    """The key columns of a summary as Markdown, CSV or LaTeX.

    Args:
        rows: Rows of ``summary.csv`` (:func:`read_summary`).
        fmt: ``md``, ``csv`` (full precision, as in summary.csv) or ``latex``.
    """
    present = [col for col in TABLE_COLUMNS if any(col[0] in row for row in rows)]
    if fmt == "csv":
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow([key for key, _, _ in present])
        for row in rows:
            writer.writerow([row.get(key, "") for key, _, _ in present])
        return buffer.getvalue().rstrip("\n")
    headers = [header for _, header, _ in present]
    body = [[_pretty(row.get(key, ""), digits) for key, _, digits in present] for row in rows]
    if fmt == "md":
        lines = ["| " + " | ".join(headers) + " |"]
        lines.append("|" + "|".join("---" if i == 0 else "---:" for i in range(len(headers))) + "|")
        lines += ["| " + " | ".join(cells) + " |" for cells in body]
        return "\n".join(lines)
    if fmt == "latex":

        def escape(text: str) -> str:
            for char, replacement in (("_", r"\_"), ("%", r"\%"), ("&", r"\&"), ("#", r"\#")):
                text = text.replace(char, replacement)
            return text

        spec = "l" + "r" * (len(headers) - 1)
        lines = [rf"\begin{{tabular}}{{{spec}}}", r"\hline"]
        lines.append(" & ".join(escape(h) for h in headers) + r" \\")
        lines.append(r"\hline")
        lines += [" & ".join(escape(c) for c in cells) + r" \\" for cells in body]
        lines += [r"\hline", r"\end{tabular}"]
        return "\n".join(lines)
    raise InvalidInputError(f"unknown table format {fmt!r}; use md, csv or latex")
