"""Reading run directories back: the one reader of the files ``docs/results_format.md`` fixes.

:func:`load_run` reads a complete run directory into a :class:`RunData` (the report, the
``table`` command and the studies use it); :func:`read_json`, :func:`read_csv` and
:func:`read_columns` are the file readers it is built on (the complexity study's results
directory is read with them too, :mod:`ssrms_compare.study.results`). Every malformed or
missing file is an :class:`~ssrms_compare.errors.InvalidInputError` naming it.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "RunData",
    "check_run_directory",
    "is_run_directory",
    "load_run",
    "read_columns",
    "read_csv",
    "read_json",
    "read_manifest",
    "read_summary",
]


# ---------------------------------------------------------------------- files
def read_json(path: str | Path) -> dict[str, Any]:
    """A JSON object from a file (``manifest.json``).

    Raises:
        InvalidInputError: the file is missing, unreadable or not a JSON object.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidInputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"{path}: not a JSON object")
    return data


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a CSV file as dicts of strings (column -> text, as written)."""
    with open(path, encoding="utf-8", newline="") as stream:
        return [dict(row) for row in csv.DictReader(stream)]


def read_columns(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a numeric CSV file as float arrays (empty cells NaN).

    Raises:
        InvalidInputError: the file has no header row, or a column is not numeric.
    """
    path = Path(path)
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


# ---------------------------------------------------------------------- run directories
def is_run_directory(path: str | Path) -> bool:
    """Whether ``path`` looks like a run directory (complete or interrupted)."""
    path = Path(path)
    return (path / "manifest.json").is_file() or (path / "summary.csv").is_file()


def check_run_directory(run_dir: str | Path) -> Path:
    """``run_dir`` as a path, after checking it is a complete run directory.

    Raises:
        InvalidInputError: the directory does not exist, or has no ``summary.csv`` (an
            interrupted run) or no ``manifest.json``.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise InvalidInputError(f"run directory not found: {str(path)!r} does not exist")
    for name in ("summary.csv", "manifest.json"):
        if not (path / name).is_file():
            raise InvalidInputError(
                f"{str(path)!r} has no {name}: not a complete run directory (an interrupted run?)"
            )
    return path


def read_manifest(run_dir: str | Path) -> dict[str, Any]:
    """``manifest.json`` of a complete run directory."""
    return read_json(check_run_directory(run_dir) / "manifest.json")


def read_summary(run_dir: str | Path) -> list[dict[str, str]]:
    """Rows of ``summary.csv`` of a complete run directory (strings, as written)."""
    return read_csv(check_run_directory(run_dir) / "summary.csv")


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

    def has(self, method: str, column: str) -> bool:
        """Whether ``steps/<method>.csv`` has ``column`` with at least one value."""
        values = self.steps.get(method, {}).get(column)
        return values is not None and bool(np.any(np.isfinite(values)))


def load_run(run_dir: str | Path, *, steps: bool = True) -> RunData:
    """Read a complete run directory: manifest, summary, waypoints, steps and traces.

    Args:
        run_dir: The directory.
        steps: Also read ``waypoints.csv``, ``steps/`` and ``traces/`` (the per-case table
            needs only the manifest and the summary).

    Raises:
        InvalidInputError: the directory, its ``manifest.json`` or ``summary.csv`` is missing
            (an interrupted run has no summary), or a file is malformed; the message names it.
    """
    path = check_run_directory(run_dir)
    manifest = read_json(path / "manifest.json")
    summary = tuple(read_csv(path / "summary.csv"))
    if summary and "method" not in summary[0]:
        raise InvalidInputError(f"{path / 'summary.csv'}: no 'method' column")
    if not steps:
        return RunData(path, manifest, summary)
    waypoints = read_columns(path / "waypoints.csv") if (path / "waypoints.csv").is_file() else {}
    step_columns, traces = {}, {}
    for row in summary:
        method = row["method"]
        step_file = path / "steps" / f"{method}.csv"
        if step_file.is_file():
            step_columns[method] = read_columns(step_file)
        trace_file = path / "traces" / f"{method}.csv"
        if trace_file.is_file():
            traces[method] = read_columns(trace_file)
    return RunData(path, manifest, summary, waypoints, step_columns, traces)
