"""Writing a run directory: staged, every file atomic, published only when complete.

The layout and the columns are those of ``docs/results_format.md``. :func:`staged` (from
:mod:`ssrms_compare.rundir.staging`, which has the rules) builds the directory in a hidden
staging directory beside ``out_dir`` (``summary.csv`` and ``manifest.json`` are written last)
and renames it to ``out_dir`` at the end: an interrupted or failed run leaves nothing
half-written, and a previous run in ``out_dir`` is replaced only by a complete one. The files
themselves are written by
:func:`ssrms_compare.rundir.atomic.write_csv` and ``write_json`` (temporary file, then
``os.replace``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssrms_compare.rundir.atomic import write_csv, write_json
from ssrms_compare.rundir.format import (
    SOLVE_SUMMARY_COLUMNS,
    SUMMARY_COLUMNS,
    TRACE_COLUMNS,
    WAYPOINT_COLUMNS,
)
from ssrms_compare.rundir.read import sha256_file
from ssrms_compare.rundir.staging import OWNER_FILE, check_out_dir, snapshot, staged

__all__ = [
    "check_out_dir",
    "file_checksums",
    "snapshot",
    "staged",
    "write_manifest",
    "write_steps",
    "write_summary",
    "write_traces",
    "write_waypoints",
]


# ---------------------------------------------------------------------- the files
def write_waypoints(directory: Path, times_s: np.ndarray, poses: np.ndarray) -> None:
    """``waypoints.csv``: step, time [s] and ``[x, y, z, qw, qx, qy, qz]`` of every target."""
    write_csv(
        directory / "waypoints.csv",
        WAYPOINT_COLUMNS,
        (
            [k, t, *pose]
            for k, (t, pose) in enumerate(zip(times_s.tolist(), poses.tolist(), strict=True))
        ),
    )


def write_steps(path: Path, columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """``steps/<method>.csv`` from its columns and rows (built by ``experiment.record``)."""
    write_csv(path, list(columns), rows)


def write_traces(
    directory: Path,
    method: str,
    traces: Mapping[str, Sequence[tuple[int, int, float]]],
    times_s: np.ndarray,
) -> None:
    """``traces/<method>.csv``: the per-step arrays a method declared, in long format.

    Args:
        directory: The ``traces`` directory (created when there is something to write).
        method: The method's name.
        traces: Per declared key (``IKMethod.TRACE_EXTRAS``, in order): ``(step, index,
            value)`` rows. The first key goes to ``<method>.csv`` (columns ``step, t,
            generation, best_fitness``), any further key to ``<method>.<key>.csv``; a key
            without rows writes no file.
        times_s: The time of every step [s].
    """
    times = times_s.tolist()
    for position, (key, rows) in enumerate(traces.items()):
        if not rows:
            continue
        name = method if position == 0 else f"{method}.{key}"
        write_csv(
            directory / f"{name}.csv",
            TRACE_COLUMNS,
            ((step, times[step], index, value) for step, index, value in rows),
        )


def write_summary(directory: Path, rows: Sequence[Mapping[str, Any]], solve: bool) -> None:
    """``summary.csv``: one row per method (solve mode adds its two columns)."""
    columns = list(SUMMARY_COLUMNS) + (list(SOLVE_SUMMARY_COLUMNS) if solve else [])
    write_csv(directory / "summary.csv", columns, ([row.get(c) for c in columns] for row in rows))


def file_checksums(directory: Path) -> dict[str, str]:
    """SHA-256 of every file of a run directory but the manifest (relative path -> hex)."""
    directory = Path(directory)
    return {
        path.relative_to(directory).as_posix(): sha256_file(path)
        for path in sorted(directory.rglob("*"))
        if path.is_file()
        and path.name not in ("manifest.json", OWNER_FILE)
        and not path.name.endswith(".tmp")
    }


def write_manifest(directory: Path, data: dict[str, Any]) -> None:
    """``manifest.json`` (written last: its presence marks a complete run).

    Its ``files`` key is set to :func:`file_checksums` of ``directory``: a reader detects a
    file edited or damaged after the run.
    """
    write_json(directory / "manifest.json", {**data, "files": file_checksums(directory)})
