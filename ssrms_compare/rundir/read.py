"""Reading run directories back: the one reader of the files ``docs/results_format.md`` fixes.

:func:`load_run` reads a complete run directory into a :class:`RunData` (the report, the
``table`` command and the studies use it); :func:`read_json`, :func:`read_csv` and
:func:`read_columns` are the file readers it is built on (the complexity study's results
directory is read with them too, :mod:`ssrms_compare.study.results`). Every malformed or
missing file is an :class:`~ssrms_compare.errors.InvalidInputError` naming it.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.errors import InvalidInputError

__all__ = [
    "RunData",
    "check_checksums",
    "check_manifest",
    "check_numeric",
    "check_run_directory",
    "is_run_directory",
    "load_run",
    "read_columns",
    "read_csv",
    "read_json",
    "read_manifest",
    "read_summary",
    "read_table",
    "sha256_file",
    "validate_run",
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
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"{path}: not a JSON object")
    return data


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidInputError(f"{path}: no such file") from None
    except UnicodeDecodeError as exc:
        raise InvalidInputError(
            f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason}); a damaged file?"
        ) from None
    except OSError as exc:
        raise InvalidInputError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def read_table(path: str | Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a CSV file, every row checked to have every column.

    Raises:
        InvalidInputError: the file is missing, not UTF-8, empty (no header row), ends in the
            middle of a row (cut short), or has a row of another length than the header; the
            message names the file, the line and the column.
    """
    path = Path(path)
    text = _read_text(path)
    if not text.strip():
        raise InvalidInputError(f"{path}: empty file (no header row)")
    try:
        lines = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise InvalidInputError(f"{path}: not a valid CSV file ({exc})") from None
    header, rows = lines[0], lines[1:]
    if not text.endswith("\n"):
        cells = len(lines[-1])
        where = f", column {header[cells - 1]!r}" if rows and 0 < cells <= len(header) else ""
        raise InvalidInputError(
            f"{path}: line {len(lines)}{where}: the file ends there without a newline (cut "
            f"short: a damaged or half-copied file?)"
        )
    for number, row in enumerate(rows, start=2):
        if len(row) != len(header):
            if len(row) < len(header):
                detail = f"no column {header[len(row)]!r} (has {len(row)} of {len(header)})"
            else:
                detail = f"{len(row)} cells, the header has {len(header)} columns"
            raise InvalidInputError(f"{path}: line {number}: {detail}")
    return header, rows


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a CSV file as dicts of strings (column -> text, as written).

    Raises:
        InvalidInputError: see :func:`read_table`.
    """
    header, rows = read_table(path)
    return [dict(zip(header, row, strict=True)) for row in rows]


def _number(path: Path, line: int, column: str, cell: str) -> float:
    if cell == "":
        return math.nan
    try:
        return float(cell)
    except ValueError:
        raise InvalidInputError(
            f"{path}: line {line}, column {column!r}: {cell!r} is not a number"
        ) from None


def read_columns(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a numeric CSV file as float arrays (empty cells NaN).

    Raises:
        InvalidInputError: see :func:`read_table`; a cell is not a number (the message names
            the line and the column).
    """
    path = Path(path)
    header, rows = read_table(path)
    return {
        name: np.array([_number(path, k + 2, name, row[i]) for k, row in enumerate(rows)])
        for i, name in enumerate(header)
    }


def check_numeric(path: Path, rows: Sequence[dict[str, str]], text_columns: set[str]) -> None:
    """Raise unless every cell of ``rows`` outside ``text_columns`` is a number or empty."""
    for k, row in enumerate(rows):
        for column, cell in row.items():
            if column not in text_columns:
                _number(path, k + 2, column, cell)


# ---------------------------------------------------------------------- manifests
def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _numbers(value: Any, length: int | None = None) -> bool:
    ok = isinstance(value, list) and all(_is_number(v) for v in value)
    return ok and (length is None or len(value) == length)


def _obstacles(value: Any) -> bool:
    return isinstance(value, list) and all(
        isinstance(ob, dict) and _numbers(ob.get("center_m"), 3) and _is_number(ob.get("radius_m"))
        for ob in value
    )


#: The type of each manifest field a reader uses: (test, what it must be).
_MANIFEST_FIELDS: dict[str, tuple[Any, str]] = {
    "format": (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    "experiment": (lambda v: isinstance(v, str), "a string"),
    "description": (lambda v: isinstance(v, str), "a string"),
    "mode": (lambda v: v in ("track", "solve"), '"track" or "solve"'),
    "robot": (lambda v: isinstance(v, str), "a string"),
    "config": (lambda v: isinstance(v, dict), "an object"),
    "seed": (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    "methods": (
        lambda v: isinstance(v, list) and all(isinstance(m, str) and m for m in v),
        "a list of method names",
    ),
    "method_options": (
        lambda v: isinstance(v, dict) and all(isinstance(o, dict) for o in v.values()),
        "an object of objects",
    ),
    "skipped_methods": (
        lambda v: isinstance(v, list) and all(isinstance(s, dict) for s in v),
        "a list of objects",
    ),
    "warnings": (
        lambda v: isinstance(v, list) and all(isinstance(w, str) for w in v),
        "a list of strings",
    ),
    "n_steps": (lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0, "a count"),
    "dt_s": (lambda v: v is None or (_is_number(v) and v >= 0), "a number >= 0 or null"),
    "q0": (lambda v: v is None or _numbers(v), "a list of numbers or null"),
    "q_seed": (lambda v: v is None or _numbers(v), "a list of numbers or null"),
    "obstacles": (_obstacles, "a list of {name, center_m: [x, y, z], radius_m}"),
    "safety": (
        lambda v: isinstance(v, dict) and all(_is_number(x) for x in v.values()),
        "an object of numbers",
    ),
    "files": (
        lambda v: isinstance(v, dict) and all(isinstance(h, str) for h in v.values()),
        "an object of SHA-256 strings",
    ),
}


def check_manifest(manifest: dict[str, Any], path: Path) -> None:
    """Raise unless every field a reader uses has its type (``methods`` is required).

    Raises:
        InvalidInputError: naming the file, the key and the value.
    """
    if "methods" not in manifest:
        raise InvalidInputError(f"{path}: no key 'methods'")
    for key, (test, must) in _MANIFEST_FIELDS.items():
        if key in manifest and not test(manifest[key]):
            shown = json.dumps(manifest[key])
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            raise InvalidInputError(f"{path}: key {key!r} must be {must}, got {shown}")


def sha256_file(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_checksums(run_dir: Path, manifest: dict[str, Any], only: Sequence[str] = ()) -> None:
    """Raise unless each file the manifest's ``files`` lists has its recorded SHA-256.

    Args:
        run_dir: The run directory.
        manifest: Its manifest (no ``files`` key: nothing to check, an older run).
        only: Check only these relative paths (default: every listed file).

    Raises:
        InvalidInputError: a listed file is missing or differs (edited or damaged).
    """
    listed = manifest.get("files") or {}
    for relative, digest in listed.items():
        if only and relative not in only:
            continue
        path = run_dir / relative
        if not path.is_file():
            raise InvalidInputError(f"{path}: missing (the manifest lists it)")
        if sha256_file(path) != digest:
            raise InvalidInputError(
                f"{path}: its SHA-256 differs from the one in manifest.json (the file was "
                f"edited or damaged after the run)"
            )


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


def _summary(path: Path, manifest: dict[str, Any]) -> tuple[dict[str, str], ...]:
    """``summary.csv`` read and checked: numbers, one row per method of the manifest."""
    file = path / "summary.csv"
    header, _ = read_table(file)
    if "method" not in header:
        raise InvalidInputError(f"{file}: no 'method' column")
    rows = read_csv(file)
    check_numeric(file, rows, {"method"})
    names = [row["method"] for row in rows]
    expected = list(manifest["methods"])
    if sorted(names) != sorted(expected):
        missing = [m for m in expected if m not in names]
        extra = [m for m in names if m not in expected or names.count(m) > 1]
        what = f"no row for {missing[0]!r}" if missing else f"an unexpected row {extra[0]!r}"
        raise InvalidInputError(
            f"{file}: {what}: it must have one row per method of manifest.json "
            f"({', '.join(expected) or 'none'})"
        )
    return tuple(rows)


def load_run(run_dir: str | Path, *, steps: bool = True) -> RunData:
    """Read a complete run directory, every file checked: manifest, summary, steps, traces.

    Checked: the manifest's fields have their types; ``summary.csv`` has one row per method
    of the manifest, every row every column and every cell a number (``method`` aside);
    ``steps/<method>.csv`` exists for every method, with as many rows as the manifest's
    ``n_steps`` (or ``waypoints.csv``'s rows); every file the manifest's ``files`` lists has
    its SHA-256.

    Args:
        run_dir: The directory.
        steps: Also read ``waypoints.csv``, ``steps/`` and ``traces/`` (the per-case table
            needs only the manifest and the summary).

    Raises:
        InvalidInputError: the directory, its ``manifest.json`` or ``summary.csv`` is missing
            (an interrupted run has no summary), or a file is malformed; the message names the
            file, the line and the column.
    """
    path = check_run_directory(run_dir)
    manifest = read_json(path / "manifest.json")
    check_manifest(manifest, path / "manifest.json")
    summary = _summary(path, manifest)
    if not steps:
        check_checksums(path, manifest, ("summary.csv",))
        return RunData(path, manifest, summary)
    waypoints = read_columns(path / "waypoints.csv") if (path / "waypoints.csv").is_file() else {}
    n_steps = manifest.get("n_steps")
    if n_steps is None and waypoints:
        n_steps = len(next(iter(waypoints.values())))
    step_columns, traces = {}, {}
    for row in summary:
        method = row["method"]
        step_file = path / "steps" / f"{method}.csv"
        if not step_file.is_file():
            raise InvalidInputError(f"{step_file}: missing (summary.csv has a row for {method!r})")
        columns = read_columns(step_file)
        rows = len(next(iter(columns.values()))) if columns else 0
        if n_steps is not None and rows != n_steps:
            raise InvalidInputError(
                f"{step_file}: {rows} rows, the run has {n_steps} steps (manifest.json)"
            )
        step_columns[method] = columns
        trace_file = path / "traces" / f"{method}.csv"
        if trace_file.is_file():
            traces[method] = read_columns(trace_file)
    check_checksums(path, manifest)
    return RunData(path, manifest, summary, waypoints, step_columns, traces)


def validate_run(run_dir: str | Path) -> str | None:
    """Why ``run_dir`` is not a complete, intact run directory (``None``: it is)."""
    try:
        load_run(run_dir)
    except InvalidInputError as exc:
        return str(exc)
    return None
