"""Atomic writes of the run-directory files: text, CSV and JSON.

CSV: comma separated, header row, floats written with :func:`repr` (the shortest string that
reads back to the same double), booleans ``1``/``0``, missing values empty. JSON: indented,
NaN and inf as null. Every file is written to a temporary file in the same directory, then
``os.replace``, so a reader never sees half a file.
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

__all__ = ["format_cell", "write_csv", "write_json", "write_text_atomic"]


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
    except OSError as exc:  # a full disk...: name the file
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, f"cannot write {path}: {exc.strerror or exc}") from None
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
